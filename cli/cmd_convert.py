"""envbake convert: reproject an environment to another layout."""
import os

import click

from .options import (check_container, container_extension, cube_format_option, dds_header_option,
                      environment_options, file_attributes, load, output_option, output_path,
                      say_written, size_option)

LAYOUTS = ["cube", "latlong", "hcross", "vcross", "hstrip", "vstrip"]


@click.command("convert")
@click.argument("input", type=click.Path(dir_okay=False))
@output_option
@click.option("--layout", type=click.Choice(LAYOUTS), default=None,
              help="Target layout (default: cube for .dds, latlong otherwise).")
@size_option(None, "Face size (cube layouts) or width (latlong), a power of two; default keeps "
             "the resolution.")
@cube_format_option
@dds_header_option
@environment_options
def command(input, output, layout, size, container, pixel_format, bc6h_quality, dds_header,
            environment):
    """Reproject IN to any layout, area-filtering when shrinking.

    Without -o, writes <IN's name>_<layout> in the current directory, with IN's extension
    (.dds for a cube).

    \b
      $ envbake convert sky.hdr --layout hcross
      $ envbake convert sky.hdr -o sky.dds --layout cube --size 128
      $ envbake convert sky.dds -o sky_cross.exr --layout hcross
    """
    from envbake.errors import UsageError
    if layout is None and output is None:
        raise UsageError("convert needs --layout (cube, latlong, hcross, vcross, hstrip, vstrip) "
                         "to name its output, or -o OUT")
    if layout is None:
        layout = "cube" if output.lower().endswith(".dds") else "latlong"
    ext = container_extension(container, ".dds" if layout == "cube" else
                              os.path.splitext(input)[1] or ".exr")
    target = output_path(output, [input], layout, ext)
    check_container(target, container)
    env = load(input, environment)
    from envbake.pipeline.outputs import write_environment
    write_environment(target, env, layout, size, pixel_format, dds_header,
                      attributes={"envbake:source": input, "envbake:layout": layout,
                                  **file_attributes(environment)}, bc6h_quality=bc6h_quality)
    say_written(output, target)
