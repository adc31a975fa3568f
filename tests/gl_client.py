"""A real OpenGL driver as a client of envbake's files: a headless EGL context (Mesa's
llvmpipe in CI) through moderngl, raw texture uploads through PyOpenGL, and a compute shader
that samples with textureLod / texture exactly as a renderer would.

Files are walked here independently of envbake's readers: a DDS by its header (DX10 or not,
face-major surfaces), so that what is uploaded is the bytes on disk, face i of a cube to
GL_TEXTURE_CUBE_MAP_POSITIVE_X + i, level m to mip level m.
"""
import ctypes
import os
import struct

import numpy as np

from clients import unavailable

GL_COMPRESSED_RGB_BPTC_UNSIGNED_FLOAT = 0x8E8F

_SAMPLE_CUBE = """
#version 430
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Queries { vec4 query[]; };
layout(std430, binding = 1) buffer Results { vec4 result[]; };
uniform samplerCube cube;
uniform int count;
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(count)) return;
    result[i] = textureLod(cube, query[i].xyz, query[i].w);
}
"""
_SAMPLE_2D = _SAMPLE_CUBE.replace("samplerCube cube", "sampler2D image").replace(
    "textureLod(cube, query[i].xyz, query[i].w)", "texture(image, query[i].xy)")


class GL:
    """One headless context; `upload_*` return GL texture names, `sample_*` sample them."""

    def __init__(self):
        os.environ["PYOPENGL_PLATFORM"] = "egl"
        try:
            import moderngl
            self.ctx = moderngl.create_standalone_context(backend="egl", require=430)
            from OpenGL import GL as gl
        except Exception as exc:     # noqa: BLE001 - no driver, no EGL, no package
            unavailable("an OpenGL 4.3 context (EGL)", f"{type(exc).__name__}: {exc}; install "
                        "moderngl and PyOpenGL, and Mesa's libegl1 libgl1-mesa-dri")
        self.gl = gl
        self.renderer = self.ctx.info["GL_RENDERER"]
        self.cube_program = self.ctx.compute_shader(_SAMPLE_CUBE)
        self.image_program = self.ctx.compute_shader(_SAMPLE_2D)

    def _image(self, target, level, internal_format, width, height, pixel_format, pixel_type, data):
        """glTexImage2D / glCompressedTexImage2D (compressed when pixel_format is None) from
        raw bytes, through PyOpenGL's unwrapped entry points (its wrappers do not know the
        packed pixel types)."""
        from OpenGL.raw.GL.VERSION.GL_1_0 import glTexImage2D
        from OpenGL.raw.GL.VERSION.GL_1_3 import glCompressedTexImage2D
        buf = (ctypes.c_ubyte * len(data)).from_buffer_copy(data)
        if pixel_format is None:
            glCompressedTexImage2D(target, level, internal_format, width, height, 0, len(data), buf)
        else:
            glTexImage2D(target, level, internal_format, width, height, 0, pixel_format, pixel_type, buf)

    def upload_cube(self, levels, internal_format, pixel_format=None, pixel_type=None):
        """levels[m][face] = bytes of that surface; compressed when pixel_format is None."""
        gl = self.gl
        tex = gl.glGenTextures(1)
        gl.glBindTexture(gl.GL_TEXTURE_CUBE_MAP, tex)
        gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
        for m, faces in enumerate(levels):
            for face, data in enumerate(faces):
                size = faces.size(m)
                self._image(gl.GL_TEXTURE_CUBE_MAP_POSITIVE_X + face, m, internal_format, size, size,
                            pixel_format, pixel_type, data)
        for name, value in ((gl.GL_TEXTURE_MIN_FILTER, gl.GL_LINEAR_MIPMAP_LINEAR),
                            (gl.GL_TEXTURE_MAG_FILTER, gl.GL_LINEAR),
                            (gl.GL_TEXTURE_BASE_LEVEL, 0),
                            (gl.GL_TEXTURE_MAX_LEVEL, len(levels) - 1)):
            gl.glTexParameteri(gl.GL_TEXTURE_CUBE_MAP, name, value)
        gl.glEnable(gl.GL_TEXTURE_CUBE_MAP_SEAMLESS)
        assert gl.glGetError() == gl.GL_NO_ERROR
        return tex

    def upload_2d(self, data, width, height, internal_format, pixel_format, pixel_type):
        gl = self.gl
        tex = gl.glGenTextures(1)
        gl.glBindTexture(gl.GL_TEXTURE_2D, tex)
        gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
        self._image(gl.GL_TEXTURE_2D, 0, internal_format, width, height, pixel_format, pixel_type, data)
        for name, value in ((gl.GL_TEXTURE_MIN_FILTER, gl.GL_LINEAR), (gl.GL_TEXTURE_MAG_FILTER, gl.GL_LINEAR),
                            (gl.GL_TEXTURE_MAX_LEVEL, 0), (gl.GL_TEXTURE_WRAP_S, gl.GL_CLAMP_TO_EDGE),
                            (gl.GL_TEXTURE_WRAP_T, gl.GL_CLAMP_TO_EDGE)):
            gl.glTexParameteri(gl.GL_TEXTURE_2D, name, value)
        assert gl.glGetError() == gl.GL_NO_ERROR
        return tex

    def _run(self, program, uniform, target, tex, queries):
        queries = np.ascontiguousarray(queries, np.float32)
        inp = self.ctx.buffer(queries.tobytes())
        out = self.ctx.buffer(reserve=queries.nbytes)
        inp.bind_to_storage_buffer(0)
        out.bind_to_storage_buffer(1)
        program[uniform] = 0
        program["count"] = len(queries)
        self.gl.glActiveTexture(self.gl.GL_TEXTURE0)
        self.gl.glBindTexture(target, tex)
        program.run((len(queries) + 63) // 64)
        self.ctx.finish()
        result = np.frombuffer(out.read(), np.float32).reshape(-1, 4).copy()
        inp.release()
        out.release()
        return result

    def sample_cube(self, tex, dirs, lods):
        """textureLod(cube, dir, lod) at every (dir, lod): (N, 4)."""
        q = np.concatenate([dirs, np.asarray(lods, np.float64).reshape(-1, 1)], 1)
        return self._run(self.cube_program, "cube", self.gl.GL_TEXTURE_CUBE_MAP, tex, q)

    def sample_2d(self, tex, uv):
        q = np.zeros((len(uv), 4))
        q[:, :2] = uv
        return self._run(self.image_program, "image", self.gl.GL_TEXTURE_2D, tex, q)

    def delete(self, tex):
        self.gl.glDeleteTextures([tex])


# --------------------------------------------------------------------------- DDS, walked by hand

DDS_FORMATS = {   # DXGI -> (bytes per texel or None for 4x4 blocks of 16 bytes, GL formats)
    10: (8, "GL_RGBA16F", "GL_RGBA", "GL_HALF_FLOAT"),
    2: (16, "GL_RGBA32F", "GL_RGBA", "GL_FLOAT"),
    26: (4, "GL_R11F_G11F_B10F", "GL_RGB", "GL_UNSIGNED_INT_10F_11F_11F_REV"),
    67: (4, "GL_RGB9_E5", "GL_RGB", "GL_UNSIGNED_INT_5_9_9_9_REV"),
    34: (4, "GL_RG16F", "GL_RG", "GL_HALF_FLOAT"),
    16: (8, "GL_RG32F", "GL_RG", "GL_FLOAT"),
    95: (None, GL_COMPRESSED_RGB_BPTC_UNSIGNED_FLOAT, None, None),
}
LEGACY = {113: 10, 116: 2, 112: 34, 115: 16}


class Surfaces(list):
    """One mip level's faces as bytes, knowing the level's face size."""

    def __init__(self, faces, size):
        super().__init__(faces)
        self._size = size

    def size(self, _m):
        return self._size


def surface_bytes(size, texel_bytes, height=None):
    """Bytes of a size x size surface (size x height for a 2D texture)."""
    height = size if height is None else height
    if texel_bytes is None:                     # BC6H: whole 4 x 4 blocks of 16 bytes
        return max(1, (size + 3) // 4) * max(1, (height + 3) // 4) * 16
    return size * height * texel_bytes


def walk_dds(data, cube_index=0):
    """(dxgi, width, height, levels [Surfaces per level], cube) of the bytes of a DDS file,
    from its header alone; for an array, cube `cube_index`."""
    assert data[:4] == b"DDS "
    height, width, _, _, mips = struct.unpack("<5I", data[12:32])
    fourcc = data[84:88]
    caps2 = struct.unpack("<I", data[112:116])[0]
    offset = 128
    array_size = 1
    if fourcc == b"DX10":
        dxgi, _, misc, array_size, _ = struct.unpack("<5I", data[128:148])
        offset = 148
        cube = bool(misc & 4)
    else:
        dxgi = LEGACY[struct.unpack("<I", fourcc)[0]]
        cube = bool(caps2 & 0x200)
    mips = max(1, mips)
    texel = DDS_FORMATS[dxgi][0]
    sizes = [max(1, width >> m) for m in range(mips)]
    per_face = [surface_bytes(s, texel, None if cube else max(1, height >> m))
                for m, s in enumerate(sizes)]
    faces = 6 if cube else 1
    pos = offset + cube_index * faces * sum(per_face)
    table = [[None] * faces for _ in range(mips)]
    for face in range(faces):
        for m in range(mips):
            table[m][face] = data[pos:pos + per_face[m]]
            pos += per_face[m]
    return dxgi, width, height, [Surfaces(t, s) for t, s in zip(table, sizes)], cube


VK_FORMATS = {97: 10, 109: 2, 122: 26, 123: 67, 143: 95, 83: 34, 103: 16}   # VkFormat -> DXGI


def walk_ktx2(data, cube_index=0):
    """(dxgi, width, height, levels [Surfaces per level], cube) of a KTX2 file's bytes, from
    its header and level index alone (KTX 2.0: level data per level, layer-major then face)."""
    assert data[:12] == b"\xabKTX 20\xbb\r\n\x1a\n"
    vk, _, width, height, _, layers, faces, levels = struct.unpack("<8I", data[12:44])
    texel = DDS_FORMATS[VK_FORMATS[vk]][0]
    table = []
    for m in range(max(1, levels)):
        offset, length, _ = struct.unpack("<3Q", data[80 + 24 * m:104 + 24 * m])
        size = max(1, width >> m)
        per_face = surface_bytes(size, texel, None if faces == 6 else max(1, height >> m))
        assert length == per_face * faces * max(1, layers)
        start = offset + cube_index * faces * per_face
        table.append(Surfaces([data[start + f * per_face:start + (f + 1) * per_face]
                               for f in range(faces)], size))
    return VK_FORMATS[vk], width, height, table, faces == 6


def upload_file(gl, path, cube_index=0):
    """The GL texture of a DDS or KTX2 file's bytes, uploaded as they are."""
    walk = walk_ktx2 if str(path).endswith(".ktx2") else walk_dds
    dxgi, width, height, levels, cube = walk(open(path, "rb").read(), cube_index)
    _, internal, fmt, typ = DDS_FORMATS[dxgi]
    g = gl.gl
    internal = getattr(g, internal) if isinstance(internal, str) else internal
    if cube:
        return gl.upload_cube(levels, internal, fmt and getattr(g, fmt), typ and getattr(g, typ))
    return gl.upload_2d(levels[0][0], width, height, internal, getattr(g, fmt), getattr(g, typ))
