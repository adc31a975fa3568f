"""KTX2 files checked by Khronos' own parser (npm ktx-parse, in node): header, level index,
Data Format Descriptor and key/values are what envbake meant to write; the faces hold the
same bytes as the DDS; envbake reads them back; bad KTX2 inputs are named."""
import json
import os
import struct
import subprocess

import numpy as np
import pytest

from envbake.io import dds, ktx2
from envbake.io.formats import FORMATS
from envbake.pipeline.conventions import CONVENTIONS

from clients import node_package
from conftest import DATA, invoke

PARSE = r"""
import { read } from '%(module)s';
import { readFileSync } from 'fs';
const out = [];
for (const path of process.argv.slice(1)) {
  const c = read(new Uint8Array(readFileSync(path)));
  const text = (v) => typeof v === 'string' ? v : Buffer.from(v).toString('utf8').replace(/\0$/, '');
  out.push({vkFormat: c.vkFormat, typeSize: c.typeSize, pixelWidth: c.pixelWidth,
            pixelHeight: c.pixelHeight, pixelDepth: c.pixelDepth, layerCount: c.layerCount,
            faceCount: c.faceCount, levelCount: c.levelCount,
            supercompressionScheme: c.supercompressionScheme,
            levels: c.levels.map(l => [l.levelData.byteOffset, l.levelData.byteLength, l.uncompressedByteLength]),
            dfd: c.dataFormatDescriptor[0],
            keyValue: Object.fromEntries(Object.entries(c.keyValue).map(([k, v]) => [k, text(v)]))});
}
console.log(JSON.stringify(out));
"""


def ktx_parse(*paths):
    module = os.path.join(node_package("ktx-parse"), "dist", "index.mjs")
    r = subprocess.run(["node", "--input-type=module", "-e", PARSE % {"module": module}, "--",
                        *map(str, paths)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


# (bit offset, bit length, channel type) of every sample, as the Khronos Data Format
# Specification (and KTX-Software's dfdutils) describe each format, written out here
SAMPLES = {
    "rgba16f": [(0, 16, 0xC0), (16, 16, 0xC1), (32, 16, 0xC2), (48, 16, 0xCF)],
    "rgba32f": [(0, 32, 0xC0), (32, 32, 0xC1), (64, 32, 0xC2), (96, 32, 0xCF)],
    "r11g11b10f": [(0, 11, 0x80), (11, 11, 0x81), (22, 10, 0x82)],
    "rgb9e5": [(0, 9, 0x00), (27, 5, 0x20), (9, 9, 0x01), (27, 5, 0x21), (18, 9, 0x02), (27, 5, 0x22)],
    "bc6h": [(0, 128, 0x80)],
    "rg16f": [(0, 16, 0xC0), (16, 16, 0xC1)],
    "rg32f": [(0, 32, 0xC0), (32, 32, 0xC1)],
}
VK = {"rgba16f": 97, "rgba32f": 109, "r11g11b10f": 122, "rgb9e5": 123, "bc6h": 143, "rg16f": 83,
      "rg32f": 103}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ktx2")
    src = f"{DATA}/sky_sun.hdr"
    out = {}
    for fmt in ("rgba16f", "rgba32f", "r11g11b10f", "rgb9e5", "bc6h"):
        out[f"specular-{fmt}"] = (folder / f"spec_{fmt}.ktx2", fmt, 6, 0, 4)
        assert invoke("prefilter", src, "-o", out[f"specular-{fmt}"][0], "--size", 32, "--levels", 4,
                      "--pixel-format", fmt).exit_code == 0
    out["array"] = (folder / "array.ktx2", "rgba16f", 6, 2, 2)
    assert invoke("prefilter", src, f"{DATA}/direction.exr", "-o", out["array"][0], "--size", 16).exit_code == 0
    out["irradiance"] = (folder / "irr.ktx2", "rgba16f", 6, 0, 1)
    assert invoke("irradiance", src, "-o", out["irradiance"][0], "--size", 8).exit_code == 0
    out["latlong"] = (folder / "latlong.ktx2", "rgba32f", 1, 0, 1)
    assert invoke("convert", src, "-o", out["latlong"][0], "--layout", "latlong", "--size", 64,
                  "--pixel-format", "rgba32f").exit_code == 0
    for fmt, cloth in (("rg16f", False), ("rg32f", False), ("rg16f", True)):
        key = f"lut-{fmt}{'-cloth' if cloth else ''}"
        out[key] = (folder / f"{key}.ktx2", fmt.replace("rg", "rgba") if cloth else fmt, 1, 0, 1)
        assert invoke("lut", "-o", out[key][0], "--size", 16, "--samples", 64, "--pixel-format", fmt,
                      *(["--cloth"] if cloth else [])).exit_code == 0
    return out


def test_ktx_parse_reads_what_envbake_meant(files):
    parsed = ktx_parse(*(f[0] for f in files.values()))
    for (kind, (path, fmt, faces, layers, levels)), c in zip(files.items(), parsed):
        f = FORMATS[fmt]
        assert c["vkFormat"] == VK[fmt] and c["typeSize"] == f.type_size, kind
        assert (c["faceCount"], c["layerCount"], c["levelCount"], c["pixelDepth"]) == (faces, layers, levels, 0), kind
        assert c["supercompressionScheme"] == 0
        w, h = c["pixelWidth"], c["pixelHeight"]
        assert (w == h) if faces == 6 else (w == 2 * h or w == h)
        offsets = []
        for m, (offset, length, uncompressed) in enumerate(c["levels"]):
            assert length == uncompressed == faces * max(1, layers) * f.surface_bytes(max(1, w >> m), max(1, h >> m))
            assert offset % max(4, f.bytes) == 0               # mipPadding: lcm(block size, 4)
            offsets.append(offset)
        assert offsets == sorted(offsets, reverse=True)         # the smallest level first
        d = c["dfd"]
        assert (d["vendorId"], d["descriptorType"], d["versionNumber"]) == (0, 0, 2)
        assert d["colorModel"] == (133 if fmt == "bc6h" else 1) and d["transferFunction"] == 1
        assert d["texelBlockDimension"] == ([3, 3, 0, 0] if fmt == "bc6h" else [0, 0, 0, 0])
        assert d["bytesPlane"] == [f.bytes, 0, 0, 0, 0, 0, 0, 0]
        assert [(s["bitOffset"], s["bitLength"] + 1, s["channelType"]) for s in d["samples"]] == SAMPLES[fmt], kind
        kv = c["keyValue"]
        assert kv["KTXorientation"] == "rd" and kv["KTXwriter"].startswith("envbake ")
        assert json.loads(kv["envbake:conventions"]) == CONVENTIONS
        if kind.startswith("specular"):
            assert kv["envbake:kind"].startswith("GGX prefiltered specular")
            assert kv["envbake:roughness"] == "0,0.333333,0.666667,1" and kv["envbake:levels"] == "4"
            assert kv["envbake:source"] == f"{DATA}/sky_sun.hdr"
        if not kind.startswith("lut"):
            assert kv["envbake:colour_space"] == "sRGB" and d["colorPrimaries"] == 1
        if kind.startswith("lut"):
            assert kv["envbake:kind"] == "split-sum BRDF LUT" and d["colorPrimaries"] == 0


@pytest.mark.parametrize("fmt", ["rgba16f", "rgba32f", "r11g11b10f", "rgb9e5", "bc6h"])
def test_faces_are_the_bytes_of_the_dds(fmt):
    rng = np.random.default_rng(3)
    levels = [rng.uniform(0, 50, (12, n, n, 3)).astype(np.float32) for n in (8, 4, 2, 1)]
    a = ktx2.encode_ktx2(levels, fmt, cube=True, array=True)
    b = dds.encode_dds(levels, fmt, cube=True)
    per = [FORMATS[fmt].surface_bytes(n, n) for n in (8, 4, 2, 1)]
    dds_surfaces = {}
    pos = 148
    for e in range(12):
        for m in range(4):
            dds_surfaces[e, m] = b[pos:pos + per[m]]
            pos += per[m]
    for m in range(4):
        offset, length, _ = struct.unpack_from("<3Q", a, 80 + 24 * m)
        for e in range(12):               # layer-major, then face: cube k's faces at 6k .. 6k+5
            assert a[offset + e * per[m]:offset + (e + 1) * per[m]] == dds_surfaces[e, m]
    if fmt != "bc6h":
        back = ktx2.decode_ktx2(a)
        assert back.cube and back.layers == 2
        for lv, want in zip(back.levels, dds.decode_dds(b).levels):
            np.testing.assert_array_equal(lv, want)


def test_ktx2_inputs_and_info(run, files, tmp_path):
    import envbake
    env = envbake.load_environment(files["specular-rgba32f"][0])
    assert env.kind == "cube" and env.layout == "ktx2-cube" and env.pixels.shape == (6, 32, 32, 3)
    flat = envbake.load_environment(files["latlong"][0])
    assert flat.kind == "latlong" and flat.pixels.shape == (32, 64, 3)
    r = run("info", files["array"][0], files["specular-bc6h"][0], "--json")
    assert r.exit_code == 0, r.stderr
    a, b = json.loads(r.stdout)
    assert a["container"] == "ktx2" and a["layout"] == "cube" and a["array_size"] == 2 and a["levels"] == 2
    assert a["key_values"]["KTXorientation"] == "rd" and a["channels"][0]["max"] > 1
    assert b["format"] == "bc6h" and b["decoded"] is True and b["channels"][0]["max"] > 1
    r = run("sh", files["specular-bc6h"][0])      # BC6H is read back (test_bc_decode.py)
    assert r.exit_code == 0, r.stderr


def _broken(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(bytes(data))
    return path


def test_bad_ktx2_inputs_are_named(run, files, tmp_path):
    good = bytearray(files["specular-rgba16f"][0].read_bytes())
    cases = []
    zstd = bytearray(good)
    zstd[44:48] = struct.pack("<I", 2)
    cases.append((_broken(tmp_path, "zstd.ktx2", zstd), "Zstandard"))
    unknown = bytearray(good)
    unknown[12:16] = struct.pack("<I", 37)                # R8G8B8A8_UNORM
    cases.append((_broken(tmp_path, "unorm.ktx2", unknown), "vkFormat 37"))
    cases.append((_broken(tmp_path, "short.ktx2", good[:-100]), "truncated"))
    wrong_dfd = bytearray(good)
    (dfd_offset,) = struct.unpack_from("<I", good, 48)
    wrong_dfd[dfd_offset + 28:dfd_offset + 32] = struct.pack("<I", 0 | 15 << 16 | 0x40 << 24)
    cases.append((_broken(tmp_path, "dfd.ktx2", wrong_dfd), "Data Format Descriptor"))
    for path, needle in cases:
        r = run("info", path)
        assert r.exit_code == 2 and needle in r.stderr and str(path) in r.stderr, (needle, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1
