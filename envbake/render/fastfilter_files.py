"""`envbake fastfilter --format ...`: the files an engine drops in to run the runtime probe
filter on its GPU (lighting/fastfilter.py is the method, lighting/fastfilter_shaders.py the
passes' source, fastfilter.js the WebGL2 driver), as {file name: bytes}.

  glsl, glsl450  fastfilter.vert, fastfilter_<pass>.frag (one per pass), fastfilter_taps.bin
                 (the RGBA32UI tap texture, little-endian, row-major), fastfilter.json
  hlsl           fastfilter.hlsl (every pass, entry points in fastfilter.json), the same .bin
                 and .json
  js             fastfilter.js: an ES module exporting EnvbakeFastFilter and its data
  json           fastfilter.json with the GLSL ES sources and the taps (base64) inside

fastfilter.json (every format) holds what the draws need: sizes, each level's table row, tap
count, alpha and normalisation, the hot pass's constants and the reads per texel.
"""
import base64
import json
from importlib import resources

import numpy as np

from ..lighting import fastfilter
from ..lighting.colour import luminance_weights
from ..lighting.fastfilter_shaders import HLSL_ENTRY, PASSES, hlsl_library, pass_source, vertex_source
from ..lighting.specular import roughness_of_levels

FORMATS = ("glsl", "glsl450", "hlsl", "js", "json")
TAPS_FILE = "fastfilter_taps.bin"


def description(tables, colour_space=None):
    """gpu_data without the tap words, plus the roughness each level holds (JSON-ready)."""
    data = fastfilter.gpu_data(tables, luminance_weights(colour_space))
    data.pop("taps")
    data["roughness"] = roughness_of_levels(tables.levels)
    data["tapFormat"] = ("RGBA32UI texture tableWidth x tableHeight: per word, the pyramid "
                         "atlas address << 16 | the half-float weight")
    return data


def engine_files(language, colour_space=None):
    """{file name: bytes} of `envbake fastfilter --format language`."""
    if language not in FORMATS:
        raise ValueError(f"no format {language!r}: {', '.join(FORMATS)}")
    tables = fastfilter.load_tables()
    words = fastfilter.table_texture(tables)[0]
    data = description(tables, colour_space)
    taps = np.ascontiguousarray(words, "<u4").tobytes()
    if language == "js":
        return {"fastfilter.js": js_module(data, taps).encode()}
    if language == "json":
        return {"fastfilter.json": to_json(gpu_filter_data(colour_space))}
    files = {TAPS_FILE: taps}
    data["taps"] = TAPS_FILE
    if language == "hlsl":
        files["fastfilter.hlsl"] = hlsl_library().encode()
        data["entryPoints"] = dict(HLSL_ENTRY, vertex="envbakeFastVertex")
    else:
        files.update({name: source.encode() for name, source in glsl_files(language).items()})
    files["fastfilter.json"] = to_json(data)
    return files


def gpu_filter_data(colour_space=None):
    """What fastfilter.js's EnvbakeFastFilter takes, JSON-ready: description() with the GLSL
    ES passes and the tap words (base64 of little-endian uint32)."""
    tables = fastfilter.load_tables()
    words = np.ascontiguousarray(fastfilter.table_texture(tables)[0], "<u4")
    return dict(description(tables, colour_space), shaders=glsl_sources("glsl"),
                taps=base64.b64encode(words.tobytes()).decode("ascii"))


def glsl_sources(language):
    """{'vertex': source, pass: source} in `language` ('glsl' or 'glsl450')."""
    return {"vertex": vertex_source(language), **{name: pass_source(name, language) for name in PASSES}}


def glsl_files(language):
    sources = glsl_sources(language)
    return {("fastfilter.vert" if name == "vertex" else f"fastfilter_{name}.frag"): text
            for name, text in sources.items()}


def to_json(data):
    return (json.dumps(data, indent=1, sort_keys=True) + "\n").encode()


def js_module(data, taps):
    """The ES module: the WebGL2 driver class and its data (the GLSL ES 3.00 passes, the taps)."""
    driver = resources.files(__package__).joinpath("fastfilter.js").read_text("utf-8")
    data = dict(data, shaders=glsl_sources("glsl"), taps="@TAPS@")
    words = base64.b64encode(taps).decode("ascii")
    text = json.dumps(data, indent=1, sort_keys=True).replace(
        '"@TAPS@"', f'new Uint32Array(Uint8Array.from(atob("{words}"), (c) => c.charCodeAt(0)).buffer)')
    return (driver + "\nexport const ENVBAKE_FAST_FILTER = " + text + ";\n"
            "export { EnvbakeFastFilter };\n")
