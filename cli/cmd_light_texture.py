"""envbake light-texture: the prefiltered chain of a textured area light."""
import click

from .options import (check_container, container_extension, format_options, output_path,
                      say_written)


@click.command("light-texture")
@click.argument("image", type=click.Path())
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Output .dds (with a <file>.json of its metadata beside it), .ktx2 or .exr. "
                   "Default: <name>_light.dds in the current directory.")
@click.option("--levels", type=click.IntRange(1, 64), default=None,
              help="Levels to write (default: every one, down to 1 x 1; an .exr always holds "
                   "the whole chain, as OpenEXR requires).")
@format_options(["rgba16f", "rgba32f"], "rgba16f")
def command(image, output, levels, container, pixel_format):
    """Prefilter IMAGE, the radiance of a textured quad light, into the MIP chain that
    envbakeLtcTexturedSpecular and envbakeTexturedIrradiance (`envbake ltc --format glsl`)
    sample: level 0 the light, level k its clamped-cosine footprint 2^k texels wide,
    normalised over the quad (RGB / A is the light). OpenEXR and HDR images are linear RGB;
    PNG and other integer images are decoded from sRGB. The filter, widths and border are
    written into the file (docs/area-lights.md).

    \b
      $ envbake light-texture screen.png -o screen_light.ktx2
      $ envbake light-texture window.exr -o window_light.dds --levels 8
    """
    import os
    import envbake
    from envbake.pipeline.outputs import table_extension, write_light_texture
    target = output_path(output, [image], suffix="light", ext=container_extension(container))
    check_container(target, container)
    table_extension(target, "a light texture is")          # before the work: nothing half-done
    chain = envbake.light_texture(image, levels=levels)
    for path in write_light_texture(target, chain, pixel_format, os.path.basename(image)):
        say_written(output, path)
