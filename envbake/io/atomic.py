"""Write-then-rename, so an interrupted or failed write leaves the old file or none."""
import contextlib
import os
import tempfile

from ..errors import OutputError


@contextlib.contextmanager
def atomic_target(path):
    """Yield a unique temporary path beside `path` (same extension, so writers that choose the
    container by extension still do); rename it over `path` when the block succeeds, delete it
    when it fails or is interrupted."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    base = os.path.basename(path)
    ext = os.path.splitext(base)[1]
    try:
        os.makedirs(directory, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=f".tmp{ext}", dir=directory)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write here: {exc.strerror}") from None
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path, data):
    with atomic_target(path) as tmp:
        try:
            with open(tmp, "wb") as f:
                f.write(data)
        except OSError as exc:
            raise OutputError(f"{path}: write failed: {exc.strerror}") from None


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask
