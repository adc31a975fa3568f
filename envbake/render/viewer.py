"""`view`: one self-contained HTML file that renders a bake live with WebGL2.

Everything is inside the file: the page (viewer.html), its script (viewer.js), the shaders
(envbake's published GLSL: `envbakeIrradiance` from the SH rows, `envbakeSpecular`, and the
polygonal-light functions of `envbake ltc --format glsl` when the bake has LTC tables) and
the data, base64-encoded:

    +--------------------------------------------------------------------------+
    |  chain   every level, face-major within a level, face rows top first,    |
    |          RGB half floats (IEEE binary16, little-endian), |x| <= 65504     |
    |  lut     the BRDF LUT's (scale, bias), RG half floats, row 0 first       |
    |  taps    the 4-tap table of envbakeSpecularMultitap, RGBA half floats     |
    |          (a 6-level GGX chain only)                                      |
    |  ltc     the two LTC tables, RGBA half floats, row 0 first (optional)    |
    |  areaLights.texture  the textured light's chain (area_preview's test    |
    |          texture through `envbake light-texture`), RGBA half floats     |
    +--------------------------------------------------------------------------+

The "row" scene is `preview`'s sphere grid, pixel for pixel (same layout, 2x2 samples per
pixel, the same ACES fit and sRGB encoding), so the browser test can hold the GPU to the CPU.
"""
import base64
import html
import json
import os
import re
from importlib import resources

import numpy as np

from ..errors import UsageError
from ..io.atomic import write_bytes
from ..io.ranges import fit_levels
from ..lighting.multitap import LEVELS, load_table, taps_texture
from ..lighting.shaders import irradiance_function, ltc_functions, specular_function
from ..sphere.resample import downsample_cube
from .preview import DIELECTRIC_F0, FOV_DEGREES, GOLD_F0, TONEMAP

def _half_base64(array, target):
    """base64 of float32 values as little-endian binary16, clamped into the half range (with
    io/ranges.py's warning: a texel above it would otherwise be written as Inf)."""
    half = fit_levels([array], "half", target, "the page holds half floats")[0].astype("<f2")
    return base64.b64encode(half.tobytes()).decode("ascii")


def reduced_chain(levels, size):
    """The chain with level i at most size >> i texels a side (halved by exact solid-angle
    means), keeping every level and so the roughness of each; size None: unchanged."""
    if size is None:
        return list(levels)
    if size < 1 << (len(levels) - 1):
        raise UsageError(f"--size {size} is too small for a chain of {len(levels)} levels: a cube "
                         f"map's mip chain needs at least {1 << (len(levels) - 1)} texels a side")
    out = []
    for i, level in enumerate(levels):
        target = max(1, size >> i)
        level = np.ascontiguousarray(level, np.float32)
        while level.shape[1] > target:
            level = downsample_cube(level)
        out.append(level)
    return out


def _caption(bake):
    """(title, [lines]) describing the bake: source, settings and the conventions it follows."""
    title = f"envbake view of {os.path.basename(bake.source)}"
    lines = [f"source: {bake.source}", f"bake: {bake.settings}"]
    c = bake.conventions or {}
    if bake.exponents is not None:
        lines.append("levels: Phong lobes, n = " + ", ".join(f"{n:g}" for n in bake.exponents)
                     + " (specular = F0 x the level, no LUT)")
    elif "specular" in c:
        lines.append(f"levels: {c['specular']}")
    if "irradiance" in c:
        lines.append(f"diffuse: {c['irradiance']}")
    frame = c.get("frame")
    if isinstance(frame, dict):
        lines.append(f"frame: rotate {frame.get('rotate_degrees', 0):g} deg, up {frame.get('up')}, "
                     f"mirror {frame.get('mirror')} ({frame.get('meaning', '')})")
    if "world" in c:
        lines.append(f"world: {c['world']}")
    lines.append(f"tone mapping: {TONEMAP}, then sRGB")
    return title, lines


def view_html(bake, ltc=None, size=None, target="the page", gpu_filter=False):
    """The page (str) of a preview.BakeData, with the LTC tables (t1, t2) when given; `size`
    lowers the chain (see reduced_chain); `target` names the page in warnings. gpu_filter:
    the page holds level 0 only and makes the others at load with `envbake fastfilter`'s
    WebGL2 passes (a GGX chain of the fast filter's size and levels)."""
    chain = reduced_chain(bake.specular, size)
    levels = [np.ascontiguousarray(lv[..., :3], np.float32) for lv in chain]
    sizes = [int(lv.shape[1]) for lv in levels]
    if gpu_filter:
        from ..lighting.fastfilter import check_chain
        if bake.exponents is not None:
            raise UsageError("--gpu-filter makes GGX levels; this bake holds Phong lobes")
        check_chain(sizes[0], len(levels), "--gpu-filter", "a page without it")
        levels = levels[:1]
    lut = np.ascontiguousarray(bake.lut[..., :2], np.float32)
    title, lines = _caption(bake)
    shaders = irradiance_function(bake.irradiance_sh.tolist(), "glsl") + "\n" + specular_function("glsl")
    payload = {
        "title": title,
        "caption": lines,
        "chain": {"sizes": sizes,
                  "data": _half_base64(np.concatenate([lv.ravel() for lv in levels]), target)},
        "lut": {"size": [int(lut.shape[1]), int(lut.shape[0])], "data": _half_base64(lut, target)},
        "columns": [float(r) for r in np.linspace(0.0, 1.0, 6)],
        "f0": [list(DIELECTRIC_F0), list(GOLD_F0)],
        "fovDegrees": FOV_DEGREES,
        "shaders": shaders,
    }
    if bake.exponents is None and len(sizes) == LEVELS:
        taps = taps_texture(load_table(4)[0])
        payload["taps"] = {"size": [int(taps.shape[1]), int(taps.shape[0])], "data": _half_base64(taps, target)}
    if ltc is not None:
        t1, t2 = (np.ascontiguousarray(t[..., :4], np.float32) for t in ltc)
        payload["ltc"] = {"size": [int(t1.shape[1]), int(t1.shape[0])],
                          "data": [_half_base64(t1, target), _half_base64(t2, target)]}
        payload["shaders"] += "\n" + ltc_functions("glsl", int(t1.shape[0]))
        payload["areaLights"] = _area_lights(target)
    script = resources.files(__package__).joinpath("viewer.js").read_text("utf-8")
    if gpu_filter:
        from .fastfilter_files import gpu_filter_data
        payload["gpuFilter"] = gpu_filter_data()
        script = resources.files(__package__).joinpath("fastfilter.js").read_text("utf-8") + "\n" + script
    page = resources.files(__package__).joinpath("viewer.html").read_text("utf-8")
    # JSON inside <script>: no "<" at all, so nothing in it can close or comment the element
    data = json.dumps(payload, separators=(",", ":")).replace("<", "\\u003c")
    parts = {"title": html.escape(title), "data": data, "script": script}
    return re.sub(r"\{\{(title|data|script)\}\}", lambda m: parts[m.group(1)], page)


def _area_lights(target):
    """The "Area light" scene's shapes (area_preview.py's): their frame sizes, and the bundled
    test texture's chain (`envbake light-texture`'s levels, RGBA half floats, level by level)."""
    from .area_preview import LIGHT_SIZES, LIGHT_TILT, LIGHTS, SceneLight
    chain = SceneLight("textured").chain
    return {"shapes": list(LIGHTS), "sizes": {k: list(v) for k, v in LIGHT_SIZES.items()},
            "tiltDegrees": LIGHT_TILT,
            "texture": {"sizes": [[int(lv.shape[1]), int(lv.shape[0])] for lv in chain],
                        "data": _half_base64(np.concatenate([lv.ravel() for lv in chain]), target)}}


def write_view(target, bake, ltc=None, size=None, gpu_filter=False):
    """Write the page for `bake` to `target` (a temporary file, then renamed)."""
    write_bytes(target, view_html(bake, ltc, size, target, gpu_filter).encode("utf-8"))
