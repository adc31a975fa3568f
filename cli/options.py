"""Options shared by several commands, defined once."""
import click

from envbake.config import MAX_SIZE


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


output_option = click.option("-o", "--output", "output", required=True,
                             type=click.Path(dir_okay=False, writable=False),
                             help="Output file; the container follows the extension.")
sanitize_option = click.option(
    "--sanitize", is_flag=True,
    help="Replace NaN, Inf and negative texels with 0 (and say how many) instead of failing.")
input_space_option = click.option(
    "--input-space", default=None, metavar="NAME",
    help="RGB colour space of the input (any colour-science name; default linear sRGB/Rec.709).")
output_space_option = click.option(
    "--output-space", default=None, metavar="NAME",
    help="RGB colour space to work and write in (default linear sRGB/Rec.709).")
dds_header_option = click.option(
    "--dds-header", type=click.Choice(["dx10", "legacy"]), default="dx10", show_default=True,
    help="DDS header: DX10, or the pre-DX10 D3DFMT codes where one exists.")
cube_format_option = click.option(
    "--format", "format_", type=click.Choice(["rgba16f", "rgba32f", "r11g11b10f", "rgb9e5"]),
    default="rgba16f", show_default=True,
    help="Pixel format (DDS). EXR holds rgba16f as half, rgba32f as float.")


def environment_options(f):
    """--sanitize, --input-space and --output-space, for every command that reads an environment."""
    for opt in (output_space_option, input_space_option, sanitize_option):
        f = opt(f)
    return f


def load(path, sanitize, input_space, output_space):
    from envbake.pipeline.inputs import load_environment
    return load_environment(path, sanitize=sanitize, input_space=input_space,
                            working_space=output_space)
