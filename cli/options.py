"""Options shared by several commands, defined once, and the default output names."""
import click

from envbake.config import MAX_SIZE
from envbake.io.files import input_stem  # noqa: F401 - the default names' stem


def _power_of_two(ctx, param, value):
    if value is None:
        return value
    if value < 1 or value & (value - 1) or value > MAX_SIZE:
        raise click.BadParameter(f"{value} is not a power of two from 1 to {MAX_SIZE} "
                                 f"(try {1 << max(0, min(14, round(max(value, 1)).bit_length() - 1))})")
    return value


def size_option(default, help_text, name="--size"):
    return click.option(name, type=int, default=default, show_default=default is not None,
                        callback=_power_of_two, help=help_text)


output_option = click.option(
    "-o", "--output", "output", default=None, type=click.Path(dir_okay=False, writable=False),
    help="Output file; the container follows the extension. Default: named after the input, "
         "in the current directory.")
sanitize_option = click.option(
    "--sanitize", is_flag=True,
    help="Replace NaN, Inf and negative texels with 0 (and say how many) instead of failing.")
input_space_option = click.option(
    "--input-space", default=None, metavar="NAME",
    help="RGB colour space of the input (any colour-science name; default linear sRGB/Rec.709).")
input_transfer_option = click.option(
    "--input-transfer", type=click.Choice(["linear", "srgb"]), default=None,
    help="How the input's values become linear radiance: srgb undoes the sRGB curve, linear "
         "takes them as stored. Default: srgb for integer (LDR) files (8/16-bit PNG, JPEG, "
         "TIFF; BC1-BC7), linear for float ones.")
output_space_option = click.option(
    "--output-space", default=None, metavar="NAME",
    help="RGB colour space to work and write in (default linear sRGB/Rec.709).")
dds_header_option = click.option(
    "--dds-header", type=click.Choice(["dx10", "legacy"]), default="dx10", show_default=True,
    help="DDS header: DX10, or the pre-DX10 D3DFMT codes where one exists.")
# envbake.io.formats.CUBE_FORMATS, written out so that --help imports no numpy (a test keeps
# the two equal)
CUBE_FORMATS = ["rgba16f", "rgba32f", "r11g11b10f", "rgb9e5", "bc6h"]
bc6h_quality_option = click.option(
    "--bc6h-quality", type=click.Choice(["veryfast", "fast", "basic", "slow", "veryslow"]),
    default="basic", show_default=True,
    help="BC6H encoder profile (Intel ISPC Texture Compressor), with --pixel-format bc6h.")
# One name for one thing, on every command: --container is the file container (dds, ktx2, exr),
# --pixel-format the texels' format, --format only the text a command prints instead of a
# texture (json, glsl, hlsl, js). The old spellings (--format for either, bake's --cube-format
# and --lut-format) still work, with one line on stderr.
CONTAINERS = ["dds", "ktx2", "exr"]


def deprecated(old, new):
    """The one-line warning an old spelling gets (on stderr, even with -q)."""
    click.echo(f"envbake: {old} is deprecated; use {new}", err=True)


def format_options(pixel_formats, default=None, text_formats=(), text_help=None,
                   containers=CONTAINERS, bc6h=False, container_help=None):
    """--container, --pixel-format and (for commands that can print text) --format; the
    command gets `container` (None: from -o's extension, or the default name's), `pixel_format`
    (`default` when not given) and, with text_formats, `text_format` (None: a texture). An old
    `--format` naming a container or a pixel format is taken as the new option, with a
    deprecation line."""
    import functools

    def decorate(f):
        @functools.wraps(f)
        def wrapper(*args, **kwargs):
            old = kwargs.pop("format_", None)
            container, pixel_format = kwargs.get("container"), kwargs.get("pixel_format")
            text = None
            if old is not None:
                if old in text_formats:
                    text = old
                elif old in containers:
                    deprecated(f"--format {old}", f"--container {old}")
                    container = _agree("--container", container, old)
                else:
                    deprecated(f"--format {old}", f"--pixel-format {old}")
                    pixel_format = _agree("--pixel-format", pixel_format, old)
            kwargs["container"] = container
            kwargs["pixel_format"] = pixel_format if pixel_format is not None else default
            if text_formats:
                kwargs["text_format"] = text
            return f(*args, **kwargs)
        wrapper = click.option(
            "--container", type=click.Choice(list(containers)), default=None,
            help=container_help or "File container: names the default output, and must agree "
                 "with -o's extension (default: -o's extension, else .dds).")(wrapper)
        wrapper = click.option(
            "--pixel-format", type=click.Choice(list(pixel_formats)), default=None,
            help=f"Pixel format{f' (default {default})' if default else ''}"
                 + (" (DDS, KTX2; bc6h: 4x4 blocks, 8x smaller). EXR holds rgba16f as half, "
                    "rgba32f as float." if bc6h else "."))(wrapper)
        old_choices = list(text_formats) + list(pixel_formats) + list(containers)
        wrapper = click.option(
            "--format", "format_", type=click.Choice(old_choices), default=None,
            hidden=not text_formats, metavar=f"[{'|'.join(text_formats)}]" if text_formats else None,
            help=text_help)(wrapper)
        if bc6h:
            wrapper = bc6h_quality_option(wrapper)
        return wrapper
    return decorate


def _agree(name, given, old):
    if given is not None and given != old:
        from envbake.errors import UsageError
        raise UsageError(f"{name} {given} and the old --format {old} disagree: give {name} only")
    return old


def cube_format_option(f):
    """--container, --pixel-format (of a cube map or image) and --bc6h-quality."""
    return format_options(CUBE_FORMATS, "rgba16f", bc6h=True)(f)


def container_extension(container, default=".dds"):
    """The default output's extension: the --container's, else `default`."""
    return f".{container}" if container else default


def check_container(path, container):
    """-o's extension must be the --container's, when both are given."""
    if container is None:
        return
    import os
    from envbake.errors import UsageError
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext != f".{container}":
        raise UsageError(f"{path}: the extension says {ext or 'nothing'} but "
                         f"--container says {container}; change one (or leave --container out)")


frame_options = [
    click.option("--rotate", type=float, default=0.0, show_default=True, metavar="DEG",
                 help="Turn the environment DEG degrees about its up axis (right-handed: +90 "
                      "takes +X to -Z). Exact: no resampling."),
    click.option("--up", type=click.Choice(["y", "z"]), default="y", show_default=True,
                 help="The world's up axis: z puts the sky's up on the +Z face (Z-up engines)."),
    click.option("--mirror", type=click.Choice(["x", "z"]), default=None,
                 help="Negate the environment's x or z axis (a left-handed world)."),
]


def environment_options(f):
    """--sanitize, --input-space, --input-transfer, --output-space and the frame options (--rotate, --up,
    --mirror), for every command that reads an environment; the command gets them as one
    `environment` dict for `load`."""
    import functools
    names = ("sanitize", "input_space", "input_transfer", "output_space", "rotate", "up", "mirror")

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        kwargs["environment"] = {name: kwargs.pop(name) for name in names}
        return f(*args, **kwargs)
    for opt in reversed([sanitize_option, input_space_option, input_transfer_option,
                         output_space_option, *frame_options]):
        wrapper = opt(wrapper)
    return wrapper


def load(path, environment, working_size=None):
    """The environment at `path`, read with the environment options (working_size: the
    largest cube face the command makes, see load_environment; None: the whole image)."""
    from envbake.pipeline.inputs import load_environment
    o = environment
    env = load_environment(path, sanitize=o["sanitize"], input_space=o["input_space"],
                           working_space=o["output_space"], rotate=o["rotate"], up=o["up"],
                           mirror=o["mirror"], input_transfer=o["input_transfer"],
                           working_size=working_size)
    o["decoded_transfer"] = env.transfer        # for file_attributes
    return env


def file_attributes(environment):
    """File metadata (EXR attributes, KTX2 key/values) recording the colour space the texels
    are in and the frame options (when they are not the identity)."""
    from envbake.lighting.colour import canonical_name
    from envbake.sphere import frames
    o = (environment["rotate"], environment["up"], environment["mirror"])
    attributes = {"envbake:colour_space": canonical_name(environment["output_space"])}
    if environment.get("decoded_transfer") == "srgb":
        attributes["envbake:input_transfer"] = "sRGB decoded to linear (IEC 61966-2-1)"
    if not frames.is_identity(*o):
        attributes["envbake:frame"] = frames.summary(*o)
    return attributes


# --------------------------------------------------------------------------- default outputs

def output_path(output, inputs, suffix=None, ext=".dds", fixed=None):
    """`output` when given, else the default in the current directory: `fixed`, or
    <stem of the only input>_<suffix><ext>; never one of the inputs."""
    from envbake.errors import UsageError
    path = output
    if path is None:
        if fixed is not None:
            path = fixed
        elif len(inputs) != 1:
            raise UsageError(f"{len(inputs)} inputs make a cube-map array, which has no default "
                             "name: give it one with -o/--output")
        else:
            path = f"{input_stem(inputs[0])}{'_' + suffix if suffix else ''}{ext}"
    from envbake.pipeline.outputs import refuse_inputs
    refuse_inputs([path], inputs)
    return path


def emit_text(output, text):
    """Shader source or JSON: to standard output, or written to `output` (atomically)."""
    if output is None:
        click.echo(text, nl=False)
        return
    from envbake.io.atomic import write_bytes
    write_bytes(output, text.encode())


def say_written(output_given, path):
    """One line on stderr naming what was written when envbake chose the name (not with -q)."""
    ctx = click.get_current_context(silent=True)
    quiet = bool(ctx and ctx.find_root().obj and ctx.find_root().obj.get("quiet"))
    if output_given is None and not quiet:
        click.echo(f"envbake: wrote {path}", err=True)
