"""bake --target gltf as a pipeline sees it: the light goes into a copy of the model with
nothing else of it changed (GLB and glTF + files, either way round), byte-identical for any
--threads, one clear line for what it cannot honour (nothing written then), `check` in the
target's frame and mapping; the coefficients as Babylon.js evaluates them."""
import base64
import json
import logging
import math
import os
import struct

import numpy as np
import pytest

from envbake.io import gltf, gltf_ibl
from envbake.lighting.harmonics import sh_basis
from envbake.pipeline import gltf_target

from conftest import DATA, invoke

SKY = f"{DATA}/sky_sun.hdr"
DIRECTION = f"{DATA}/direction.exr"        # no sun: within what 8-bit RGBD faces hold
KEPT = ("asset", "extras", "materials", "meshes", "nodes", "accessors", "samplers", "textures")


def tiny_model(folder):
    """A .gltf with what a model may carry: two external buffers, a data: image, a texture, an
    extension, two scenes and a light of its own."""
    folder.mkdir(exist_ok=True)
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    (folder / "tri.bin").write_bytes(positions)
    (folder / "more.bin").write_bytes(b"\x01\x02\x03\x04")
    png = base64.b64encode(b"\x89PNG not decoded here").decode()
    doc = {"asset": {"version": "2.0", "generator": "a modeller", "copyright": "someone"},
           "extensionsUsed": ["KHR_materials_emissive_strength", gltf_ibl.EXTENSION],
           "extensions": {gltf_ibl.EXTENSION: {"lights": [{"name": "theirs",
                                                           "irradianceCoefficients": [[0, 0, 0]] * 9,
                                                           "specularImageSize": 1,
                                                           "specularImages": [[0] * 6]}]}},
           "extras": {"note": "kept"},
           "buffers": [{"uri": "tri.bin", "byteLength": len(positions)},
                       {"uri": "more.bin", "byteLength": 4}],
           "bufferViews": [{"buffer": 0, "byteLength": len(positions)}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                          "min": [0, 0, 0], "max": [1, 1, 0]}],
           "images": [{"uri": "data:image/png;base64," + png}],
           "samplers": [{}], "textures": [{"source": 0, "sampler": 0}],
           "materials": [{"emissiveTexture": {"index": 0},
                          "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2}}}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
           "nodes": [{"mesh": 0, "name": "é"}],
           "scenes": [{"nodes": [0], "name": "a"}, {"nodes": [0], "name": "b",
                                                    "extensions": {gltf_ibl.EXTENSION: {"light": 0}}}],
           "scene": 1}
    (folder / "model.gltf").write_text(json.dumps(doc, indent=1), encoding="utf-8")
    return folder / "model.gltf"


def assert_kept(model, out):
    """Everything of `model` is in `out`, unchanged: the light appended, scenes referring to it."""
    before, after = gltf.read(model), gltf.read(out)
    a, b = before.doc, after.doc
    for key in KEPT + ("scene",):
        assert a.get(key) == b.get(key), key
    for key in ("images", "bufferViews"):
        assert b[key][:len(a.get(key, []))] == a.get(key, []), key
    for index in range(len(a.get("buffers", []))):
        old = gltf.buffer_bytes(before, index, "model")[:a["buffers"][index]["byteLength"]]
        assert gltf.buffer_bytes(after, index, "out")[:len(old)] == old, index
    assert [{k: v for k, v in s.items() if k != "extensions"} for s in b["scenes"]] == \
        [{k: v for k, v in s.items() if k != "extensions"} for s in a["scenes"]]
    lights = b["extensions"][gltf_ibl.EXTENSION]["lights"]
    old_lights = a.get("extensions", {}).get(gltf_ibl.EXTENSION, {}).get("lights", [])
    assert lights[:len(old_lights)] == old_lights
    assert all(s["extensions"][gltf_ibl.EXTENSION] == {"light": len(old_lights)} for s in b["scenes"])
    assert b["extensionsUsed"][:len(a.get("extensionsUsed", []))] == a.get("extensionsUsed", [])
    assert b["extensionsUsed"].count(gltf_ibl.EXTENSION) == 1
    return after


@pytest.mark.parametrize("model_out", [("model.gltf", "out/lit.glb"), ("model.gltf", "lit.gltf"),
                                       ("lit.glb", "again/lit.gltf")])
def test_the_light_goes_into_a_copy_of_the_model(tmp_path, model_out):
    model = tiny_model(tmp_path / "model")
    if model_out[0] == "lit.glb":                    # a GLB model with a binary chunk
        r = invoke("bake", SKY, "--target", "gltf", "--into", model, "-o", tmp_path / "lit.glb",
                   "--size", 16, "-q")
        assert r.exit_code == 0, r.stderr
        model = tmp_path / "lit.glb"
    out = tmp_path / model_out[1]
    r = invoke("bake", SKY, "--target", "gltf", "--into", model, "-o", out, "--size", 16, "-q")
    assert r.exit_code == 0, r.stderr
    after = assert_kept(model, out)
    light = after.doc["extensions"][gltf_ibl.EXTENSION]["lights"][-1]
    assert light["specularImageSize"] == 16 and len(light["specularImages"]) == 3    # 16 .. 4
    assert light["intensity"] == 1.0 and light["rotation"] == [0, 0, 0, 1]
    record = light["extras"]["envbake"]
    assert record["target"]["name"] == "gltf" and record["target"]["convention"] == "babylon"
    assert record["target"]["frame"] == [[1, 0, 0], [0, 1, 0], [0, 0, -1]]
    if out.suffix == ".glb":
        assert after.binary is not None and "uri" not in after.doc["buffers"][0]
    else:
        assert after.binary is None and all("uri" in b for b in after.doc["buffers"])
        assert (out.parent / f"{out.stem}_ibl" / "m2_nz.png").exists()
    alone = tmp_path / "alone.glb"
    assert invoke("bake", SKY, "--target", "gltf", "-o", alone, "--size", 16, "-q").exit_code == 0
    for mine, same in zip(gltf_ibl.read_light(str(out))[1], gltf_ibl.read_light(str(alone))[1]):
        assert (mine == same).all()                  # the images, found where they were put


def test_a_minimal_scene_without_a_model(tmp_path):
    r = invoke("bake", SKY, "--target", "gltf", "-o", tmp_path / "sky.glb", "--size", 16, "-q")
    assert r.exit_code == 0, r.stderr
    doc = gltf.read(tmp_path / "sky.glb").doc
    assert doc["asset"]["version"] == "2.0" and doc["extensionsUsed"] == [gltf_ibl.EXTENSION]
    assert doc["scenes"][doc["scene"]]["extensions"] == {gltf_ibl.EXTENSION: {"light": 0}}
    assert len(doc["images"]) == 18 and "nodes" not in doc


def test_gltf_bakes_are_byte_identical_for_any_thread_count(tmp_path):
    outs = []
    for threads in (1, 2):
        r = invoke("--threads", threads, "bake", SKY, "-o", tmp_path / f"t{threads}" / "sky.gltf",
                   "--size", 16, "--target", "gltf", "-q")
        assert r.exit_code == 0, r.stderr
        outs.append({str(p.relative_to(tmp_path / f"t{threads}")): p.read_bytes()
                     for p in sorted((tmp_path / f"t{threads}").rglob("*")) if p.is_file()})
    assert outs[0] == outs[1] and len(outs[0]) == 1 + 18


def test_the_default_output_is_a_glb_named_after_the_input(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = invoke("bake", SKY, "--target", "gltf", "--size", 8)
    assert r.exit_code == 0 and "wrote sky_sun.glb" in r.stderr, r.stderr
    assert (tmp_path / "sky_sun.glb").read_bytes()[:4] == b"glTF"


@pytest.mark.parametrize("options, needle", [
    (("--target", "gltf", "--container", "ktx2"), "--container"),
    (("--target", "gltf", "--pixel-format", "rgba16f"), "RGBD PNGs"),
    (("--target", "gltf", "--supercompress", "zstd"), "only the bevy target"),
    (("--target", "gltf", "--levels", "1"), "2 to 5 levels"),
    (("--target", "gltf", "--levels", "6"), "2 to 5 levels"),
    (("--target", "babylon", "--into", "m.glb"), "--into goes with --target gltf"),
    (("--target", "filament", "--gltf-convention", "spec"), "--gltf-convention goes with"),
    (("--gltf-convention", "spec"), "--gltf-convention goes with"),
])
def test_options_the_gltf_target_cannot_honour_are_refused(tmp_path, options, needle):
    r = invoke("bake", SKY, "-o", tmp_path / "out.glb", "--size", 16, *options)
    assert r.exit_code == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_bad_outputs_and_models_are_refused(tmp_path):
    (tmp_path / "bad.glb").write_bytes(b"glTF" + struct.pack("<II", 3, 20) + b"\0" * 8)
    (tmp_path / "v1.gltf").write_text('{"asset": {"version": "1.0"}}')
    text = b'{"asset":{"version":"2.0"},"buffers":[{"byteLength":100}]}'
    (tmp_path / "short.glb").write_bytes(struct.pack("<III", 0x46546C67, 2, 20 + len(text))
                                         + struct.pack("<II", len(text), 0x4E4F534A) + text)
    (tmp_path / "folder.glb").mkdir()
    for options, needle in ((("-o", tmp_path / "out.png"), "writes OUT.glb"),
                            (("-o", tmp_path / "folder.glb"), "is a folder"),
                            (("--into", tmp_path / "bad.glb", "-o", tmp_path / "o.glb"), "GLB version 3"),
                            (("--into", tmp_path / "v1.gltf", "-o", tmp_path / "o.glb"), "not a glTF 2.0"),
                            (("--into", tmp_path / "none.glb", "-o", tmp_path / "o.glb"), "cannot read"),
                            (("--into", tmp_path / "short.glb", "-o", tmp_path / "o.glb"), "chunk is missing"),
                            (("--into", SKY, "-o", tmp_path / "o.glb"), "a .glb or .gltf")):
        r = invoke("bake", SKY, "--target", "gltf", "--size", 16, *options)
        assert r.exit_code == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.glb", "folder.glb", "short.glb", "v1.gltf"]
    r = invoke("bake", SKY, "--target", "gltf", "--into", tmp_path / "bad.glb", "-o", tmp_path / "bad.glb")
    assert r.exit_code == 2


@pytest.fixture(scope="module")
def lights(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gltf_lights")
    for name, options in (("babylon.glb", ()), ("spec.gltf", ("--gltf-convention", "spec"))):
        r = invoke("bake", DIRECTION, "--target", "gltf", "-o", folder / name, "--size", 128, "-q",
                   *options)
        assert r.exit_code == 0, r.stderr
    return folder


def test_check_reads_each_convention_in_its_frame_and_mapping(lights):
    for name, first_level in (("babylon.glb", 128 ** (1 / 5 - 1)), ("spec.gltf", 1 / 25)):
        r = invoke("check", lights / name, "-s", DIRECTION, "--json")
        result = json.loads(r.stdout)
        assert r.exit_code == 0, r.stdout
        specular = [f for f in result["figures"] if f["kind"] == "specular"]
        assert len(specular) == 6 and float(specular[1]["label"]) == pytest.approx(math.sqrt(first_level), rel=5e-3)
        assert [f["label"] for f in result["figures"] if f["kind"] == "sh"] == ["irradiance"]


def test_check_fails_a_light_in_the_wrong_frame_and_names_it(lights, tmp_path):
    light, levels, _ = gltf_ibl.read_light(str(lights / "babylon.glb"))
    mirrored = [np.ascontiguousarray(level[[0, 1, 2, 3, 5, 4]][:, :, ::-1]) for level in levels]
    fields = {k: v for k, v in light.items() if k != "specularImages"}
    out = str(tmp_path / "mirrored.glb")
    doc, binary, files = gltf_ibl.add_light(None, out, fields, gltf_ibl.face_pngs(
        mirrored, gltf_ibl.CODECS["babylon"], out))
    gltf.write(out, doc, binary, files)
    r = invoke("check", out, "-s", DIRECTION)
    assert r.exit_code == 1 and "FAIL" in r.stdout and "conventions found" in r.stdout, r.stdout


def test_a_light_envbake_did_not_write_is_checked_as_babylon_reads_it(lights, tmp_path):
    light, levels, _ = gltf_ibl.read_light(str(lights / "babylon.glb"))
    fields = {k: v for k, v in light.items() if k not in ("specularImages", "extras")}
    out = str(tmp_path / "foreign.glb")
    doc, binary, files = gltf_ibl.add_light(None, out, fields, gltf_ibl.face_pngs(
        levels, gltf_ibl.CODECS["babylon"], out))
    gltf.write(out, doc, binary, files)
    assert invoke("check", out, "-s", DIRECTION).exit_code == 0
    r = invoke("check", lights / "spec.gltf", "-s", DIRECTION, "--kind", "sh")
    assert r.exit_code == 0


def test_every_command_reads_the_light_as_a_cube(lights):
    r = invoke("info", lights / "babylon.glb", lights / "spec.gltf")
    assert r.exit_code == 0 and r.stdout.count("format rgbd png, layout cube") == 2, r.stdout
    assert r.stdout.count("6 level(s)") == 2
    assert invoke("sh", lights / "spec.gltf").exit_code == 0


def test_the_coefficients_are_what_babylon_evaluates():
    """Babylon's SphericalHarmonics (Maths/sphericalPolynomial.ts, transcribed here): the loader
    scales irradianceCoefficients by intensity, then by 1/pi, and the shader evaluates sum c_k
    SH3ylmBasisConstants_k SH3ylmBasisTrigonometricTerms_k(n): that must be envbake's E/pi."""
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(9, 3))                    # envbake's E/pi rows
    coefficients = gltf_target.coefficients(rows, "babylon") / math.pi
    k = [math.sqrt(1 / (4 * math.pi)), -math.sqrt(3 / (4 * math.pi)), math.sqrt(3 / (4 * math.pi)),
         -math.sqrt(3 / (4 * math.pi)), math.sqrt(15 / (4 * math.pi)), -math.sqrt(15 / (4 * math.pi)),
         math.sqrt(5 / (16 * math.pi)), -math.sqrt(15 / (4 * math.pi)), math.sqrt(15 / (16 * math.pi))]
    n = rng.normal(size=(50, 3))
    x, y, z = (n / np.linalg.norm(n, axis=1, keepdims=True)).T
    terms = np.stack([np.ones_like(x), y, z, x, x * y, y * z, 3 * z * z - 1, x * z, x * x - y * y], 1)
    babylon = (terms * k) @ coefficients
    envbake = sh_basis(3, np.stack([x, y, z], 1)) @ rows
    assert np.allclose(babylon, envbake, rtol=1e-12, atol=1e-12)
    for convention in ("babylon", "spec"):
        back = gltf_target.irradiance_rows(gltf_target.coefficients(rows, convention), convention)
        assert np.allclose(back, rows, rtol=1e-14)


def test_face_codecs_round_trip_and_clamp(caplog):
    face = np.array([[[0.0, 0.0, 0.0], [0.5, 0.25, 0.125]], [[3.0, 200.0, 1.0], [1e6, 1.0, 1.0]]])
    for name, codec in gltf_ibl.CODECS.items():
        pixels = codec.encode(face)
        unflipped = gltf_ibl.FaceCodec(codec.power, codec.gamma, flip=False).encode(face)
        assert pixels.dtype == np.uint8 and (pixels == unflipped[::-1]).all()   # last row first
        back = codec.decode(pixels)
        held, big = face.max(-1) <= codec.largest, face.max(-1)
        err = np.abs(back - face).max(-1)             # 8 bits a channel, one scale a texel
        assert (err[held] <= 0.03 * big[held] + 1e-6).all(), (name, err)
        assert back.max() == pytest.approx(codec.largest, rel=1e-5)        # clamped, not wrapped
    assert gltf_ibl.CODECS["babylon"].largest == pytest.approx(255 ** 2.2)
    levels = [np.full((6, n, n, 3), 0.5, np.float32) for n in (2, 1)]
    levels[0][0, 0, 0] = 1e7
    with caplog.at_level(logging.WARNING, logger="envbake"):
        pngs = gltf_ibl.face_pngs(levels, gltf_ibl.CODECS["babylon"], "t.glb")
    assert len(pngs) == 2 and len(pngs[0]) == 6
    assert any("clamped 3 values above 196965" in r.getMessage() for r in caplog.records)
