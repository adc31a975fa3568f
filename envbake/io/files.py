"""Reading a whole file, with the failure as a bad-input error naming it."""
from ..errors import InputError


def read_bytes(path):
    """The bytes of the file at `path`; InputError (missing, a directory, unreadable) otherwise."""
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from None
