"""What the engine tests share: a test environment with a direction-coded sky and one small
sun off every axis (so a mirror or a turn of the world shows), envbake's CPU preview of the
sphere grid the engine pages draw (tests/browser/*_spheres.html: 768 x 256, two rows of six),
and per-sphere differences of 8-bit pictures."""
import numpy as np

from envbake.io.images import write_image
from envbake.render.preview import load_bake, render_spheres, sphere_layout

WIDTH, HEIGHT, COLS = 768, 256, 6
SUN = np.array([0.5, 0.6, 0.62]) / np.linalg.norm([0.5, 0.6, 0.62])
SUN_RGB = (200.0, 180.0, 150.0)      # below 255, what a Babylon.js .env can hold


def spot_environment(path, width=256):
    """A latlong .hdr (envbake's latlong convention): 0.6 (0.5 + 0.4 d) and a 4-degree sun."""
    h, w = width // 2, width
    v, u = (np.mgrid[0:h, 0:w] + 0.5) / np.array([h, w])[:, None, None]
    theta, phi = v * np.pi, (2 * u - 1) * np.pi
    x, y, z = np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)
    img = np.stack([0.5 + 0.4 * x, 0.5 + 0.4 * y, 0.5 + 0.4 * z], -1) * 0.6
    img[x * SUN[0] + y * SUN[1] + z * SUN[2] > np.cos(np.radians(4.0))] = SUN_RGB
    write_image(path, img.astype(np.float32), "float")
    return path


def engine_folder(tmp_path_factory, page, package, link):
    """A served folder for an engine page: tests/browser/<page> as index.html, the npm
    package (or a folder inside it) linked as `link`, and spot.hdr; (folder, hdr path)."""
    import os
    import shutil
    from clients import node_package
    folder = tmp_path_factory.mktemp(link)
    here = os.path.dirname(os.path.abspath(__file__))
    shutil.copy(os.path.join(here, "browser", page), folder / "index.html")
    os.symlink(os.path.join(node_package(package[0]), *package[1:]), folder / link)
    return folder, spot_environment(str(folder / "spot.hdr"))


def srgb(linear):
    """The sRGB transfer function of clamp(linear, 0, 1)."""
    x = np.clip(linear, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def sphere_discs():
    """The mask of each sphere's inner 90% disc in the grid's pictures: {(row, col): mask}."""
    lay = sphere_layout(WIDTH, COLS)
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH] + 0.5
    discs = {}
    for row in range(2):
        for col in range(COLS):
            cx, cy = lay["centre"](row, col)
            discs[row, col] = (xx - cx) ** 2 + (yy - cy) ** 2 <= (0.9 * lay["radius"]) ** 2
    return discs


def preview_pixels(bake_dir, encode="gamma"):
    """envbake's preview of the grid, as the pages write it in 8 bits: clamp(linear)^(1/2.2)
    (Babylon.js's toGammaSpace) or sRGB (Filament's output); and sphere_discs()."""
    img, _ = render_spheres(load_bake(bake_dir), width=WIDTH, cols=COLS, supersample=2)
    encoded = srgb(img) if encode == "srgb" else np.clip(img, 0, 1) ** (1 / 2.2)
    return np.round(encoded * 255), sphere_discs()


def sphere_differences(a, b, discs):
    """{(row, col): mean |a - b| over that sphere's disc}, in 8-bit levels."""
    d = np.abs(np.asarray(a, float) - np.asarray(b, float)).mean(axis=2)
    return {k: float(d[m].mean()) for k, m in discs.items()}


CELL = WIDTH // COLS
RADIUS = 0.42 * CELL
GOLD = (1.0, 0.782, 0.344)


def spheres_glb(path, mirror_x=False, stacks=64, slices=128, column=None):
    """A glTF 2.0 binary of the grid's 12 spheres (metallic-roughness materials: white
    dielectric row, gold row; roughness col/5), in pixel units centred on the origin, rows
    down -y; the columns run along +x, with mirror_x along -x (a camera looking down +Z sees
    them left to right), or along the glTF axis `column` (a unit vector) when given."""
    import json
    import struct
    theta = np.linspace(0, np.pi, stacks + 1)[:, None]
    phi = np.linspace(0, 2 * np.pi, slices + 1)[None, :]
    n = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta) * np.ones_like(phi),
                  np.sin(theta) * np.sin(phi)], -1).reshape(-1, 3).astype(np.float32)
    pos = (n * RADIUS).astype(np.float32)
    idx = []
    for i in range(stacks):
        for j in range(slices):
            a, b = i * (slices + 1) + j, (i + 1) * (slices + 1) + j
            idx += [a, a + 1, b, a + 1, b + 1, b]
    idx = np.asarray(idx, np.uint32)
    blob = pos.tobytes() + n.tobytes() + idx.tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": pos.nbytes, "target": 34962},
             {"buffer": 0, "byteOffset": pos.nbytes, "byteLength": n.nbytes, "target": 34962},
             {"buffer": 0, "byteOffset": 2 * pos.nbytes, "byteLength": idx.nbytes, "target": 34963}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
                  "min": [-RADIUS] * 3, "max": [RADIUS] * 3},
                 {"bufferView": 1, "componentType": 5126, "count": len(n), "type": "VEC3"},
                 {"bufferView": 2, "componentType": 5125, "count": len(idx), "type": "SCALAR"}]
    materials, meshes, nodes = [], [], []
    for row in range(2):
        for col in range(COLS):
            k = len(materials)
            colour = [1.0, 1.0, 1.0] if row == 0 else list(GOLD)
            materials.append({"name": f"m{row}{col}", "pbrMetallicRoughness": {
                "baseColorFactor": colour + [1.0], "metallicFactor": float(row),
                "roughnessFactor": col / (COLS - 1)}})
            meshes.append({"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1},
                                           "indices": 2, "material": k}]})
            x = (col + 0.5) * CELL - WIDTH / 2
            axis = np.array(column if column is not None else (-1.0 if mirror_x else 1.0, 0, 0), float)
            offset = x * axis + np.array([0.0, HEIGHT / 2 - (row + 0.5) * CELL, 0.0])
            nodes.append({"mesh": k, "name": f"s{row}{col}", "translation": offset.tolist()})
    doc = {"asset": {"version": "2.0", "generator": "envbake tests"}, "scene": 0,
           "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes, "meshes": meshes,
           "materials": materials, "accessors": accessors, "bufferViews": views,
           "buffers": [{"byteLength": len(blob)}]}
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    body = (struct.pack("<II", len(text), 0x4E4F534A) + text
            + struct.pack("<II", len(blob), 0x004E4942) + blob)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    return path



def preview_terms(data):
    """The terms envbake's preview shades the grid with (data: a BakeData), per pixel centre
    (no supersampling, as an engine without MSAA): P, the chain read at R = reflect(-v, n) at
    lod = roughness (L - 1) (trilinear); E/pi from the SH (row 0's, for both rows: their normals
    are the same); n.v; each pixel's roughness; and the LUT's (scale, bias) there, bilinear."""
    import dataclasses
    unit = np.tile(np.array([0.0, 1.0], np.float32), (2, 2, 1))      # scale 0, bias 1
    chain, lay = render_spheres(dataclasses.replace(data, irradiance_sh=0 * data.irradiance_sh,
                                                    lut=unit), width=WIDTH, cols=COLS, supersample=1)
    dark = [np.zeros_like(level) for level in data.specular]
    diffuse, _ = render_spheres(dataclasses.replace(data, specular=dark, lut=0 * unit),
                                width=WIDTH, cols=COLS, supersample=1)
    cell = lay["cell"]
    diffuse[cell:2 * cell] = diffuse[:cell]
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH] + 0.5
    lx = (xx % cell - 0.5 * cell) / lay["radius"]
    ly = (yy % cell - 0.5 * cell) / lay["radius"]
    NoV = np.sqrt(np.clip(1.0 - lx * lx - ly * ly, 1e-8, 1.0))
    roughness = lay["roughness"][np.minimum(xx // cell, COLS - 1).astype(int)]
    lut = np.asarray(data.lut, np.float64)[..., :2]
    fx = np.clip(NoV * lut.shape[1] - 0.5, 0, lut.shape[1] - 1)
    fy = np.clip(roughness * lut.shape[0] - 0.5, 0, lut.shape[0] - 1)
    x0 = np.minimum(fx.astype(int), lut.shape[1] - 2)
    y0 = np.minimum(fy.astype(int), lut.shape[0] - 2)
    ax, ay = (fx - x0)[..., None], (fy - y0)[..., None]
    top = lut[y0, x0] * (1 - ax) + lut[y0, x0 + 1] * ax
    bottom = lut[y0 + 1, x0] * (1 - ax) + lut[y0 + 1, x0 + 1] * ax
    return {"chain": chain, "irradiance": diffuse, "NoV": NoV, "roughness": roughness,
            "lut": top * (1 - ay) + bottom * ay, "inside": lx * lx + ly * ly <= 1.0}
