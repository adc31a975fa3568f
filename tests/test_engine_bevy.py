"""bake --target bevy: the two KTX2 cube maps Bevy's EnvironmentMapLight takes, as Bevy's loader
reads them (bevyengine/bevy crates/bevy_image/src/ktx2.rs, ktx2_buffer_to_image: each level
Zstandard-decoded when supercompressionScheme is Zstandard; faceCount 6 -> a Cube view;
mip_level_count = levelCount, the data level-major; ktx2_get_texture_format:
E5B9G9R9_UFLOAT_PACK32 -> Rgb9e5Ufloat). Khronos' ktx-parse reads every header field, the level
index and the DFD; PyPI zstandard (libzstd) decompresses each level, whose bytes are envbake's
uncompressed KTX2's; envbake reads the files back and check passes them."""
import json

import numpy as np
import pytest
import zstandard

from envbake.io import ktx2

from conftest import DATA, invoke
from test_ktx2 import ktx_parse

RGB9E5 = 123                  # VK_FORMAT_E5B9G9R9_UFLOAT_PACK32
ZSTANDARD = 2


@pytest.fixture(scope="module")
def bakes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bevy")
    src = f"{DATA}/sky_sun.hdr"
    assert invoke("bake", src, "-o", folder / "bevy", "--target", "bevy", "--size", 64, "-q").exit_code == 0
    assert invoke("bake", src, "-o", folder / "plain", "--container", "ktx2", "--pixel-format", "rgb9e5",
                  "--size", 64, "--rotate", 0, "--mirror", "z", "-q").exit_code == 0
    return folder


def test_ktx_parse_and_envbake_agree_on_every_field(bakes):
    from envbake.lighting.specular import default_levels
    pairs = ((bakes / "bevy" / "sky_sun_diffuse.ktx2", bakes / "plain" / "irradiance.ktx2", 1),
             (bakes / "bevy" / "sky_sun_specular.ktx2", bakes / "plain" / "specular.ktx2",
              default_levels(64)))
    for path, uncompressed_path, levels in pairs:
        c, = ktx_parse(path)
        ours = ktx2.read_ktx2(path)
        assert c["vkFormat"] == RGB9E5 and ours.format == "rgb9e5"
        assert c["supercompressionScheme"] == ZSTANDARD and ours.supercompression == "zstd"
        assert c["faceCount"] == 6 and ours.cube and c["layerCount"] == 0 == ours.layers
        assert c["levelCount"] == levels == len(ours.levels) and c["pixelDepth"] == 0
        assert c["pixelWidth"] == ours.width and c["pixelHeight"] == ours.height
        assert c["dfd"]["bytesPlane"] == [0] * 8               # KTX 2.0 section 3.10.1
        raw, plain = path.read_bytes(), uncompressed_path.read_bytes()
        p, = ktx_parse(uncompressed_path)
        assert p["supercompressionScheme"] == 0 and p["levelCount"] == levels
        for m, ((offset, length, size), (p_offset, p_length, _)) in enumerate(zip(c["levels"], p["levels"])):
            data = zstandard.ZstdDecompressor().decompress(raw[offset:offset + length])
            n = ours.width >> m
            assert len(data) == size == p_length == 6 * n * n * 4
            assert data == plain[p_offset:p_offset + p_length]        # the same texels


def test_the_specular_map_is_envbakes_chain_in_bevys_frame(bakes):
    """Bevy samples at (x, y, -z): the target is envbake's chain mirrored in z, bit for bit."""
    ours = ktx2.read_ktx2(bakes / "bevy" / "sky_sun_specular.ktx2")
    plain = ktx2.read_ktx2(bakes / "plain" / "specular.ktx2")
    assert len(ours.levels) == len(plain.levels)
    for a, b in zip(ours.levels, plain.levels):
        assert np.array_equal(a, b)
    manifest = json.loads((bakes / "bevy" / "manifest.json").read_text())
    assert manifest["target"]["name"] == "bevy"
    assert np.allclose(manifest["target"]["frame"], np.diag([1, 1, -1]))


def test_check_passes_the_target_bake(bakes):
    r = invoke("check", bakes / "bevy", "-s", f"{DATA}/sky_sun.hdr")
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "sky_sun_diffuse.ktx2" in r.stdout and "sky_sun_specular.ktx2" in r.stdout
