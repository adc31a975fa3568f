"""Bake every HDRI in a folder on a dask.distributed cluster: one `envbake.bake` task per file.

    pip install "envbake[dask]"
    python examples/dask_bake.py HDRI_DIR OUT_DIR                       # a LocalCluster here
    python examples/dask_bake.py HDRI_DIR OUT_DIR --scheduler tcp://head:8786 --size 512

Each task bakes one input into OUT_DIR/<name>/, byte for byte what `envbake bake IN -o
OUT_DIR/<name>` writes (same input path, same options). The workers read the inputs and write
the outputs themselves, so HDRI_DIR and OUT_DIR must be paths every worker sees (a shared
mount), and every worker needs envbake installed, ideally with `envbake warmup` run once per
machine (or its numba cache in the image) so that no task compiles kernels. A task that fails
(a bad input) is reported and the others go on; the exit status is 1 if any failed.

docs/pipelines.md says how to start a scheduler and workers on a farm.
"""
import argparse
import os
import sys

SUFFIXES = (".exr", ".hdr", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".dds", ".ktx2")


def bake_one(path, folder, threads, options):
    """One task, on a worker: bake `path` into `folder`; (path, folder, error or None)."""
    import envbake
    from envbake.errors import EnvbakeError
    envbake.set_threads(threads)
    try:
        envbake.bake(path, folder, **options)
        return path, folder, None
    except (EnvbakeError, OSError) as exc:
        return path, folder, str(exc)


def bake_folder(client, hdri_dir, out_dir, threads=1, **options):
    """Submit one task per HDRI of `hdri_dir` (sorted by name) and wait for them all:
    [(input, folder, error or None)]."""
    names = sorted(n for n in os.listdir(hdri_dir) if n.lower().endswith(SUFFIXES))
    futures = [client.submit(bake_one, os.path.join(hdri_dir, name),
                             os.path.join(out_dir, os.path.splitext(name)[0]), threads, options,
                             key=f"envbake-bake-{name}", pure=False)
               for name in names]
    return client.gather(futures)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("hdri_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--scheduler", default=None,
                    help="address of a running dask scheduler (tcp://host:8786); default: a "
                         "LocalCluster on this machine, one worker per core")
    ap.add_argument("--threads", type=int, default=1,
                    help="envbake's worker threads per task (default 1: dask runs one task per "
                         "worker thread, so the cores are busy already)")
    ap.add_argument("--size", type=int, default=256, help="specular face size (default 256)")
    ap.add_argument("--container", default=None, choices=["dds", "ktx2", "exr"],
                    help="file container (default dds)")
    ap.add_argument("--format", dest="old_format", default=None, choices=["dds", "ktx2", "exr"],
                    help=argparse.SUPPRESS)         # the old spelling of --container
    args = ap.parse_args(argv)
    if args.old_format:
        print(f"envbake: --format {args.old_format} is deprecated; use --container "
              f"{args.old_format}", file=sys.stderr)
    container = args.container or args.old_format or "dds"
    from dask.distributed import Client, LocalCluster
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
    try:
        results = bake_folder(client, args.hdri_dir, args.out_dir, args.threads,
                              size=args.size, format=container)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    failed = [(path, error) for path, _, error in results if error]
    for path, folder, error in results:
        print(f"{path}: {'failed: ' + error if error else 'baked into ' + folder}",
              file=sys.stderr if error else sys.stdout)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
