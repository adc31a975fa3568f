"""Our multi-part OpenEXR writer, read back by OpenImageIO (the OpenEXR library)."""
import numpy as np
import OpenImageIO as oiio
import pytest

from envbake.pipeline.outputs import write_cube
from envbake.io.images import read_image


@pytest.mark.parametrize("fmt,dtype", [("rgba16f", np.float16), ("rgba32f", np.float32)])
@pytest.mark.parametrize("n,cubes", [(128, 2), (8, 3)])
def test_multipart_cube_arrays_read_back_exactly(tmp_path, fmt, dtype, n, cubes):
    rng = np.random.default_rng(n)
    chains = [[rng.uniform(0, 100, (6, n >> m, n >> m, 3)).astype(np.float32) for m in range(3)]
              for _ in range(cubes)]
    path = tmp_path / "a.exr"
    write_cube(path, chains, fmt, "dx10", {"envbake:kind": "test"},
               [{"envbake:source": f"in{k}.exr"} for k in range(cubes)], lattice="exr")
    img = read_image(path, all_levels=True)
    assert len(img.mips) == cubes and img.cube_env
    inp = oiio.ImageInput.open(str(path))
    for k in range(cubes):
        assert inp.seek_subimage(k, 0)
        spec = inp.spec()
        assert spec.get_string_attribute("textureformat") == "CubeFace Environment"
        assert spec.get_int_attribute("envbake:levels") == 3
        assert spec.get_string_attribute("envbake:source") == f"in{k}.exr"
        assert spec.tile_width == min(64, n)
        for m in range(3):
            got = img.mips[k][m].reshape(6, n >> m, n >> m, 3)
            np.testing.assert_array_equal(got, chains[k][m].astype(dtype).astype(np.float32))
        # the chain runs on to 1x1 as OpenEXR requires
        assert img.mips[k][-1].shape[:2] == (1, 1)
    inp.close()
