"""Reading a whole file, with the failure as a bad-input error naming it; an input's stem,
which default output names are made of."""
import os

from ..errors import InputError


def input_stem(path):
    """'sky' for sky.hdr, dir/sky.exr and sky_{face}.exr."""
    base = os.path.basename(os.fspath(path).rstrip("/\\"))
    stem = os.path.splitext(base)[0] if "." in base else base
    return stem.replace("{face}", "").strip("_-. ") or "environment"


def read_bytes(path):
    """The bytes of the file at `path`; InputError (missing, a directory, unreadable) otherwise."""
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from None
