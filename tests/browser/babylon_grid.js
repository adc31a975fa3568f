// What the Babylon.js pages share (babylon_spheres.html, gltf_spheres.html): a scene over the
// 768 x 256 sphere grid, seen along Babylon's +Z through an orthographic camera (envbake's
// preview's view), no tone mapping; and envbake's preview's material model on a PBR material.
const GRID_W = 768, GRID_H = 256;

function gridScene(engine) {
  const scene = new BABYLON.Scene(engine);
  scene.clearColor = new BABYLON.Color4(0, 0, 0, 1);
  scene.imageProcessingConfiguration.toneMappingEnabled = false;
  scene.imageProcessingConfiguration.exposure = 1;
  scene.imageProcessingConfiguration.contrast = 1;
  const camera = new BABYLON.FreeCamera("camera", new BABYLON.Vector3(0, 0, -1000), scene);
  camera.setTarget(BABYLON.Vector3.Zero());
  camera.mode = BABYLON.Camera.ORTHOGRAPHIC_CAMERA;
  camera.orthoLeft = -GRID_W / 2; camera.orthoRight = GRID_W / 2;
  camera.orthoTop = GRID_H / 2; camera.orthoBottom = -GRID_H / 2;
  camera.minZ = 1; camera.maxZ = 5000;
  return scene;
}

function previewMaterial(m) {
  // envbake's preview: single scattering, Lambert, radiance not mixed with irradiance
  m.brdf.useEnergyConservation = false;
  m.brdf.mixIblRadianceWithIrradiance = false;
  m.brdf.baseDiffuseModel = BABYLON.Constants.MATERIAL_DIFFUSE_MODEL_LAMBERT;
  m.useRadianceOcclusion = false;
  m.useHorizonOcclusion = false;
  m.enableSpecularAntiAliasing = false;
  m.environmentIntensity = 1;
}
