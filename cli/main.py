"""`envbake` command group: global options, logging, and the mapping of errors to exit codes.

Exit status: 0 done; 2 bad usage or bad input (one line on stderr); 1 anything else that
failed; 130/143 interrupted. Library modules are imported inside the commands, so `--help`
never imports numba.
"""
import logging
import os
import signal
import sys

import click

from envbake._version import __version__
from envbake.errors import EnvbakeError, InputError, UsageError

log = logging.getLogger("envbake")


class _Interrupted(BaseException):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


_received_signal = []


def _on_signal(signum, frame):
    # Remember the signal as well as raising: when it lands inside a callback from compiled
    # code (numba compiling a kernel), the exception can be swallowed there and surface as
    # some other error; the run was interrupted all the same.
    _received_signal.append(signum)
    raise _Interrupted(signum)


_default_unraisablehook = sys.unraisablehook


def _unraisable(unraisable):
    """Python reports an exception raised inside a ctypes callback (LLVM calling back into
    numba while it compiles) as "Exception ignored in ..." with a traceback, and carries on.
    Our own interruption is not news there: the signal is recorded and the run ends with
    envbake's one line. Anything else goes to Python's default report."""
    if isinstance(unraisable.exc_value, (_Interrupted, KeyboardInterrupt)):
        return
    _default_unraisablehook(unraisable)


class EnvbakeGroup(click.Group):
    """Runs a command and turns envbake errors into one line on stderr and an exit status."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except (click.exceptions.ClickException, click.exceptions.Exit, click.exceptions.Abort,
                SystemExit):
            raise                       # click's own usage errors: exit 2 with its message
        except BaseException as exc:  # noqa: BLE001 - every failure ends in one line
            verbose = (ctx.obj or {}).get("verbose", 0) > 0    # set by the group's callback
            signum = (_received_signal[0] if _received_signal else
                      exc.signum if isinstance(exc, _Interrupted) else
                      signal.SIGINT if isinstance(exc, KeyboardInterrupt) else None)
            if signum is not None:
                click.echo(f"envbake: interrupted by signal {int(signum)}; no output was left "
                           "behind", err=True)
                sys.exit(128 + int(signum))
            if isinstance(exc, (InputError, UsageError)):
                _fail(exc, 2, verbose)
            if isinstance(exc, EnvbakeError):
                _fail(exc, 1, verbose)
            if isinstance(exc, BrokenPipeError):
                # the reader went away (`envbake info x | head`): stop quietly, as SIGPIPE would
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
                sys.exit(141)
            if isinstance(exc, OSError):
                _fail(f"{exc.filename + ': ' if exc.filename else ''}{exc.strerror or exc}", 1,
                      verbose)
            if isinstance(exc, Exception):   # a bug: still one line, traceback with -v
                _fail(f"internal error: {type(exc).__name__}: {exc} (run with -v for the "
                      "traceback and report it)", 1, verbose)
            raise


def _fail(exc, status, verbose):
    if verbose:
        import traceback
        traceback.print_exc()
    click.echo(f"envbake: error: {exc}", err=True)
    sys.exit(status)


class _StderrFormatter(logging.Formatter):
    def format(self, record):
        return f"envbake: {record.levelname.lower()}: {record.getMessage()}"


def _configure_logging(quiet, verbose):
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_StderrFormatter())
    log.handlers[:] = [handler]
    log.propagate = False
    log.setLevel(logging.ERROR if quiet else (logging.DEBUG if verbose > 1 else
                                              logging.INFO if verbose else logging.WARNING))


def set_threads(threads):
    """Cap numba's worker threads (before numba is imported: through its environment variable)."""
    if threads is None:
        return
    from envbake import threads as worker_threads
    worker_threads.set_count(threads)
    if "numba" in sys.modules:
        import numba
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    else:
        os.environ["NUMBA_NUM_THREADS"] = str(threads)


@click.group(cls=EnvbakeGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="envbake")
@click.option("--threads", type=click.IntRange(1, 1024), default=None,
              help="Worker threads for the kernels (default: all cores). Output does not depend on it.")
@click.option("-q", "--quiet", is_flag=True, help="Only errors on stderr, no progress bars.")
@click.option("-v", "--verbose", count=True, help="More messages; tracebacks on errors.")
@click.pass_context
def cli(ctx, threads, quiet, verbose):
    """envbake: precompute image-based lighting from an HDR environment map.

    Diffuse SH irradiance, GGX-prefiltered specular cube maps and the split-sum BRDF LUT, with
    every convention stated (see the README). Example:

    \b
      $ envbake bake data_synthetic/sky_sun.hdr -o out/
    """
    ctx.ensure_object(dict)
    ctx.obj.update(threads=threads, quiet=quiet, verbose=verbose)
    _apply_globals(ctx.obj)
    _received_signal.clear()
    sys.unraisablehook = _unraisable
    for sig in (signal.SIGTERM, signal.SIGINT):
        try:
            signal.signal(sig, _on_signal)
        except ValueError:      # not the main thread (e.g. inside a test runner's thread)
            pass


def _after_command(ctx, param, value):
    """--threads, -q and -v given after the command name (`envbake bake IN -q`): the same as
    before it."""
    root = ctx.find_root()
    root.ensure_object(dict)
    obj = root.obj
    if param.name == "threads" and value is not None:
        obj["threads"] = value
    elif param.name == "quiet" and value:
        obj["quiet"] = True
    elif param.name == "verbose" and value:
        obj["verbose"] = obj.get("verbose", 0) + value
    _apply_globals(obj)


def _apply_globals(obj):
    """The threads cap and the logging level that ctx.obj's --threads, -q and -v ask for."""
    set_threads(obj.get("threads"))
    _configure_logging(obj.get("quiet", False), obj.get("verbose", 0))


GLOBAL_AFTER = [
    click.Option(["--threads"], type=click.IntRange(1, 1024), default=None, expose_value=False,
                 callback=_after_command, help="As before the command: worker threads."),
    click.Option(["-q", "--quiet"], is_flag=True, expose_value=False, callback=_after_command,
                 help="As before the command: only errors on stderr."),
    click.Option(["-v", "--verbose"], count=True, expose_value=False, callback=_after_command,
                 help="As before the command: more messages, tracebacks."),
]


def _register():
    from . import (cmd_bake, cmd_check, cmd_convert, cmd_fastfilter, cmd_info, cmd_irradiance,
                   cmd_light_texture, cmd_ltc, cmd_lut, cmd_prefilter, cmd_preview, cmd_sh, cmd_view,
                   cmd_warmup)
    for module in (cmd_info, cmd_convert, cmd_sh, cmd_irradiance, cmd_prefilter, cmd_lut, cmd_ltc,
                   cmd_light_texture, cmd_bake, cmd_fastfilter, cmd_preview, cmd_view, cmd_check,
                   cmd_warmup):
        names = {opt for p in module.command.params for opt in p.opts}
        module.command.params.extend(o for o in GLOBAL_AFTER if not names & set(o.opts))
        cli.add_command(module.command)


_register()


def main():
    """Console-script entry point. Once the command is done (every output closed and renamed
    into place), leave without interpreter teardown: unloading numba's LLVM and OpenMP
    runtime takes ~0.2 s, a third of a small command's time."""
    try:
        cli.main(prog_name="envbake")
        code = 0
    except SystemExit as exc:
        code = exc.code
    if code is None:
        code = 0
    elif not isinstance(code, int):
        print(code, file=sys.stderr)
        code = 1
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, ValueError):
            pass
    os._exit(code)


if __name__ == "__main__":
    main()
