"""glTF's image-based light, EXT_lights_image_based (KhronosGroup/glTF,
extensions/2.0/Vendor/EXT_lights_image_based): written into a glTF document (a copy of a
model, or a minimal scene) and read back.

    "extensions": {"EXT_lights_image_based": {"lights": [{
        "name", "intensity", "rotation": [x, y, z, w],
        "irradianceCoefficients": 9 x [r, g, b],        rows l00, l1-1, l10, l11, l2-2 ... l22
        "specularImageSize": N,
        "specularImages": L x [+X, -X, +Y, -Y, +Z, -Z image indices]}]}}
    every scene: "extensions": {"EXT_lights_image_based": {"light": index}}
    "extensionsUsed" names it; images are RGBA PNGs holding RGBD

What a face holds is a FaceCodec: Babylon.js's loader (its one implementation) uploads each PNG
bottom row first (flip) and keeps the RGBD texture in gamma space, so its shader raises the
decoded value to 2.2 once more (power 2.2 on Babylon's RGBD, whose rgb bytes carry 1/2.2
themselves); the extension's text describes RGBD as rgb / D, linear (power 1, gamma 1), its
images flipped too. Level l of a face of size n is the PNG of an n >> l square.
"""
import copy
import logging
import os
import tempfile
import urllib.parse
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import gltf
from .babylon_env import RGBD_MAX, png_bytes, png_pixels, rgbd_decode, rgbd_encode

log = logging.getLogger("envbake")

EXTENSION = "EXT_lights_image_based"
FACE_FILES = ("px", "nx", "py", "ny", "pz", "nz")


@dataclass(frozen=True)
class FaceCodec:
    """A face's PNG holds RGBD(L^(1/power)) with RGBD's rgb bytes 255 (v D / 255)^(1/gamma);
    with flip its last row is the face's row 0 (t = 0 of the OpenGL face table)."""
    power: float
    gamma: float
    flip: bool = True

    def encode(self, face):
        face = np.asarray(face, np.float64)
        pixels = rgbd_encode(np.maximum(face, 0.0) ** (1.0 / self.power), self.gamma)
        return pixels[::-1] if self.flip else pixels

    def decode(self, pixels):
        face = rgbd_decode(pixels, self.gamma).astype(np.float64) ** self.power
        return (face[::-1] if self.flip else face).astype(np.float32)

    @property
    def largest(self):
        return RGBD_MAX ** self.power


CODECS = {"babylon": FaceCodec(2.2, 2.2), "spec": FaceCodec(1.0, 1.0)}


def face_pngs(levels, codec, what):
    """[[6 PNG bytes] per level] of a chain (levels (6, n, n, 3), rows top first as envbake
    stores cube faces); values above the codec's largest are clamped with one warning."""
    over = sum(int((np.asarray(level) > codec.largest).sum()) for level in levels)
    if over:
        log.warning("%s: clamped %d values above %.6g, the largest an RGBD PNG of this glTF "
                    "light holds", what, over, codec.largest)
    with tempfile.TemporaryDirectory(prefix="envbake-gltf-") as directory:
        return [[png_bytes(codec.encode(level[face]), directory) for face in range(6)]
                for level in levels]


def add_light(model, out_path, light, pngs):
    """(doc, binary, files) of `model` (a gltf.Gltf, or None for a minimal scene) with `light`
    (the light's fields but specularImages) appended to the extension's lights, its images
    `pngs` ([[6 PNG bytes] per level]) added, every scene referring to it and the extension in
    extensionsUsed; nothing else of the model changed. For a .glb the images go at the end of
    the binary chunk (buffers[0]: a .gltf model's first buffer moves into it); for a .gltf
    they are files OUT_ibl/m{level}_{face}.png, a .glb model's binary chunk OUT.bin."""
    out_folder = os.path.dirname(os.path.abspath(out_path))
    stem = os.path.splitext(os.path.basename(out_path))[0]
    if model is None:
        from .._version import __version__
        doc, binary = {"asset": {"version": "2.0", "generator": f"envbake {__version__}"},
                       "scene": 0, "scenes": [{"name": light.get("name", "light")}]}, None
        folder = out_folder
    else:
        doc, binary, folder = copy.deepcopy(model.doc), model.binary, model.folder
    gltf.relocate_uris(doc, folder, out_folder)
    files = {}
    images = doc.setdefault("images", [])
    first = len(images)
    if gltf.container(out_path) == ".glb":
        buffers = doc.setdefault("buffers", [])
        if not buffers:
            buffers.append({"byteLength": 0})
        if "uri" in buffers[0]:                       # the BIN chunk is buffers[0]'s bytes
            binary = gltf.buffer_bytes(model, 0, out_path)
            del buffers[0]["uri"]
        data = bytearray(binary or b"")[:buffers[0]["byteLength"]]
        views = doc.setdefault("bufferViews", [])
        for png in (p for level in pngs for p in level):
            data += b"\0" * (-len(data) % 4)
            images.append({"bufferView": len(views), "mimeType": "image/png"})
            views.append({"buffer": 0, "byteOffset": len(data), "byteLength": len(png)})
            data += png
        buffers[0]["byteLength"] = len(data)
        binary = bytes(data)
    else:
        if binary is not None and doc.get("buffers") and "uri" not in doc["buffers"][0]:
            files[f"{stem}.bin"] = binary[:doc["buffers"][0]["byteLength"]]
            doc["buffers"][0]["uri"] = urllib.parse.quote(f"{stem}.bin")
        for level, faces in enumerate(pngs):
            for face, png in enumerate(faces):
                name = f"{stem}_ibl/m{level}_{FACE_FILES[face]}.png"
                files[name] = png
                images.append({"uri": urllib.parse.quote(name), "mimeType": "image/png"})
        binary = None
    lights = doc.setdefault("extensions", {}).setdefault(EXTENSION, {}).setdefault("lights", [])
    index = len(lights)
    lights.append(dict(light, specularImages=[[first + 6 * level + face for face in range(6)]
                                              for level in range(len(pngs))]))
    scenes = doc.setdefault("scenes", [])
    if not scenes:
        scenes.append({})
        doc.setdefault("scene", 0)
    for scene in scenes:
        scene.setdefault("extensions", {})[EXTENSION] = {"light": index}
    used = doc.setdefault("extensionsUsed", [])
    if EXTENSION not in used:
        used.append(EXTENSION)
    return doc, binary, files


def find_light(doc, path):
    """(index, light) of the light to read: the one envbake wrote (extras.envbake), else the
    default scene's, else the first."""
    lights = doc.get("extensions", {}).get(EXTENSION, {}).get("lights")
    if not isinstance(lights, list) or not lights:
        raise InputError(f"{path}: a glTF without {EXTENSION} lights; bake one with "
                         "`envbake bake IN --target gltf`")
    for index, light in enumerate(lights):
        if isinstance(light, dict) and isinstance(light.get("extras", {}).get("envbake"), dict):
            return index, light
    scenes = doc.get("scenes", [])
    scene = doc.get("scene", 0)
    try:
        index = scenes[scene]["extensions"][EXTENSION]["light"]
        return index, lights[index]
    except (IndexError, KeyError, TypeError):
        return 0, lights[0]


def read_light(path, codec=None):
    """(light dict, levels [(6, n, n, 3) float32, rows top first], convention name) of a glTF's
    light; its faces decoded by `codec`, else the one its envbake record names, else
    Babylon.js's."""
    model = gltf.read(path)
    index, light = find_light(model.doc, path)
    record = light.get("extras", {}).get("envbake", {})
    convention = record.get("target", {}).get("convention", "babylon")
    if codec is None:
        if convention not in CODECS:
            raise InputError(f"{path}: light {index}'s envbake record names convention "
                             f"{convention!r}; envbake writes {', '.join(CODECS)}")
        codec = CODECS[convention]
    try:
        size = int(light["specularImageSize"])
        indices = light["specularImages"]
        if size < 1 or size & (size - 1) or not indices or any(len(f) != 6 for f in indices):
            raise ValueError
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: light {index} needs specularImageSize (a power of two) and "
                         "specularImages (levels of 6 faces)") from None
    levels = []
    with tempfile.TemporaryDirectory(prefix="envbake-gltf-") as directory:
        for level, faces in enumerate(indices):
            n = max(1, size >> level)
            out = np.empty((6, n, n, 3), np.float32)
            for face, image in enumerate(faces):
                what = f"{path}: light {index} level {level} face {FACE_FILES[face]}"
                out[face] = codec.decode(png_pixels(gltf.image_bytes(model, image, what),
                                                    directory, what, n))
            levels.append(out)
    return light, levels, convention
