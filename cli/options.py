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
    help="BC6H encoder profile (Intel ISPC Texture Compressor), with --format bc6h.")


def cube_format_option(f):
    """--format (the pixel format of a cube map or image) and --bc6h-quality."""
    f = bc6h_quality_option(f)
    return click.option(
        "--format", "format_", type=click.Choice(CUBE_FORMATS), default="rgba16f",
        show_default=True,
        help="Pixel format (DDS, KTX2; bc6h: 4x4 blocks, 8x smaller). EXR holds rgba16f as "
             "half, rgba32f as float.")(f)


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
