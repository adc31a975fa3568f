"""Worker threads for envbake's kernels: explicit threads over `nogil` numba functions.

A kernel that fills rows is compiled as a plain `@njit(nogil=True)` function of a range of
rows, `kernel(row0, row1, ..., out)`, and `for_rows` runs chunks of rows on a pool of Python
threads, which run at once because the compiled code releases the GIL. numba's `prange`
does the same at run time, but compiling one parallel loop costs about a second (its parfor
lowering, once per kernel and first run), which is what a fresh venv, a CI job or a container
waits for; the plain kernels compile in a fraction of that (benchmarks/coldstart.py).

Each row is written by the same code whatever the chunks and the thread count, so results
are byte-identical for any `--threads`.
"""
import os
import threading
from concurrent.futures import ThreadPoolExecutor

_count = None              # set_count's cap; None: numba's NUMBA_NUM_THREADS (all cores)
_pool = None
_pool_size = 0
_lock = threading.Lock()
_local = threading.local()  # .worker: this thread is one of the pool's


def count():
    """Worker threads the kernels use: set_count's value, else default_count()."""
    return _count if _count is not None else default_count()


def default_count():
    """NUMBA_NUM_THREADS when set (envbake --threads sets it), else every core."""
    value = os.environ.get("NUMBA_NUM_THREADS")
    if value and value.strip().isdigit() and int(value) > 0:
        return int(value)
    return os.cpu_count() or 1


def set_count(threads):
    """Cap the worker threads (results do not depend on it)."""
    global _count
    _count = max(1, int(threads))


def _executor(workers):
    """The shared pool, with at least `workers` threads. A bigger one replaces it without a
    shutdown (another thread may still be submitting to the old one, whose idle threads end
    once it is collected)."""
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size < workers:
            _pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="envbake",
                                       initializer=_mark_worker)
            _pool_size = workers
        return _pool


def _mark_worker():
    _local.worker = True


def for_rows(kernel, rows, *args, chunks_per_thread=4):
    """kernel(row0, row1, *args) over rows 0 .. rows - 1 in chunks, on count() threads (the
    calling thread one of them); the kernel writes its rows into an output among args. The
    first chunk runs alone, so that a kernel compiles (or loads from the cache) once. Called
    from one of the pool's threads, it runs in that thread."""
    if rows <= 0:
        return
    threads = 1 if getattr(_local, "worker", False) else min(count(), rows)
    step = max(1, -(-rows // (threads * chunks_per_thread)))
    if threads == 1:            # in chunks all the same, so that an interrupt gets a turn
        for row0 in range(0, rows, step):
            kernel(row0, min(row0 + step, rows), *args)
        return
    kernel(0, step, *args)
    starts = iter(range(step, rows, step))
    lock = threading.Lock()
    stop = []

    def drain():
        while not stop:
            with lock:
                row0 = next(starts, None)
            if row0 is None:
                return
            kernel(row0, min(row0 + step, rows), *args)

    pool = _executor(threads - 1)
    futures = [pool.submit(drain) for _ in range(threads - 1)]
    try:
        drain()
        for f in futures:
            f.result()
    except BaseException:
        stop.append(True)
        raise
