"""Every numba flag and numeric default in one place."""

# Flags for every kernel. cache=True keeps compiled machine code next to the module so a
# second run only loads it; fastmath stays off so results do not depend on reassociation.
NJIT = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
NJIT_PARALLEL = dict(NJIT, parallel=True)
# For inner loops over samples whose data are finite by construction: fastmath lets LLVM
# vectorise the accumulation. Each texel is still computed by one and the same piece of code
# whatever the thread count, so outputs stay byte-identical for any --threads.
NJIT_FAST = dict(NJIT, fastmath=True)

# Defaults of the commands (SPEC.md).
SPECULAR_SIZE = 256
SPECULAR_MIN_FACE = 8          # default levels run down to an 8x8 face
IRRADIANCE_SIZE = 32
LUT_SIZE = 128
LUT_SAMPLES = 2048
SH_BANDS = 3
SH_MAX_BANDS = 8

# Largest power-of-two --size accepted.
MAX_SIZE = 16384
# Largest input a reader accepts, checked against the header before anything is allocated:
# 32768 texels a side, 2^28 texels (a 16384 x 16384 image; 3 GiB as float RGB).
MAX_DIMENSION = 32768
MAX_TEXELS = 1 << 28
# A latlong read in strips and halved as it comes (pipeline/inputs.py) may be larger: 2^29
# texels (32768 x 16384), STRIP_ROWS rows at a time, halved no narrower than MIN_WORKING_WIDTH.
MAX_STRIP_TEXELS = 1 << 29
STRIP_ROWS = 256
MIN_WORKING_WIDTH = 4096
