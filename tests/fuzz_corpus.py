"""A corpus of small valid files of every kind envbake reads, and their mutants.

`write_corpus(folder)` writes the valid files (nothing binary is kept in the repository);
`mutants(data, rng, count)` yields corrupted copies: header bytes changed, truncations,
random bytes and overwritten words, the damage a bad download or a wrong tool does.
"""
import json
import os

import numpy as np

from envbake.io import dds, ktx2
from envbake.io.images import write_image
from envbake.io.layouts import layout_from_faces
from envbake.sphere.geometry import FACE_SHORT, cube_directions, latlong_directions


def _direction_coded(d):
    return (0.5 + 0.5 * d).astype(np.float32)


def write_corpus(folder, run_cli=None):
    """Write one small valid file of every kind; returns {kind: path}. A bake directory (for
    the manifest) needs `run_cli`, the test's CLI runner."""
    os.makedirs(folder, exist_ok=True)
    p = lambda name: os.path.join(folder, name)   # noqa: E731
    latlong = _direction_coded(latlong_directions(32, 16))
    faces = _direction_coded(cube_directions(8))
    files = {}
    write_image(p("latlong.exr"), latlong, "half")
    files["exr"] = p("latlong.exr")
    write_image(p("latlong.hdr"), latlong, "float")
    files["hdr"] = p("latlong.hdr")
    write_image(p("latlong.png"), np.clip(latlong, 0, 1), "uint8")
    files["png"] = p("latlong.png")
    write_image(p("cross.exr"), layout_from_faces(faces, "hcross"), "float")
    files["exr-cross"] = p("cross.exr")
    for fmt, cube, legacy in (("rgba16f", True, False), ("r11g11b10f", True, False),
                              ("rgba32f", False, True)):
        name = p(f"{fmt}{'_cube' if cube else ''}.dds")
        levels = [faces, faces[:, ::2, ::2]] if cube else [latlong[None]]
        with open(name, "wb") as f:
            f.write(dds.encode_dds(levels, fmt, cube=cube, legacy=legacy))
        files[f"dds-{fmt}"] = name
    for fmt, cube in (("rgba16f", True), ("rgb9e5", True), ("rg16f", False)):
        name = p(f"{fmt}{'_cube' if cube else ''}.ktx2")
        levels = [faces, faces[:, ::2, ::2]] if cube else [latlong[None, ..., :2]]
        with open(name, "wb") as f:
            f.write(ktx2.encode_ktx2(levels, fmt, cube=cube))
        files[f"ktx2-{fmt}"] = name
    for short, face in zip(FACE_SHORT, faces):
        write_image(p(f"sky_{short}.exr"), face, "half")
    files["faces"] = p("sky_{face}.exr")
    sh_doc = {"envbake": "0.1", "source": "x", "bands": 2, "basis": "...", "window": {"kind": "none"},
              "radiance": np.ones((4, 3)).tolist(), "irradiance": np.ones((4, 3)).tolist()}
    with open(p("sh.json"), "w") as f:
        json.dump(sh_doc, f)
    files["sh-json"] = p("sh.json")
    if run_cli is not None:
        bake = p("bake")
        r = run_cli("bake", p("latlong.exr"), "-o", bake, "--size", 8, "--lut-size", 4,
                    "--lut-samples", 16, "--irradiance-size", 4, "--container", "exr")
        assert r.exit_code == 0, r.stderr
        files["manifest"] = os.path.join(bake, "manifest.json")
        files["exr-cube"] = os.path.join(bake, "specular.exr")
    return files


def mutants(data, rng, count):
    """`count` corrupted copies of the bytes `data`."""
    for _ in range(count):
        b = bytearray(data)
        how = rng.integers(4)
        if how == 0:                                   # a few header bytes
            for _ in range(rng.integers(1, 4)):
                b[rng.integers(min(len(b), 160))] = rng.integers(256)
        elif how == 1:                                 # truncated
            b = b[:rng.integers(len(b))]
        elif how == 2:                                 # random bytes anywhere
            for _ in range(rng.integers(1, 16)):
                b[rng.integers(len(b))] = rng.integers(256)
        else:                                          # a 32-bit word overwritten (a size)
            i = rng.integers(len(b))
            b[i:i + 4] = rng.integers(0, 256, 4, dtype=np.uint8).tobytes()
        yield bytes(b)
