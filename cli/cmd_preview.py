"""envbake preview: spheres lit by a bake, as a PNG."""
import os

import click

from .options import environment_options, input_stem, load, output_path, say_written


@click.command("preview")
@click.argument("source", type=click.Path())
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Output PNG (8-bit sRGB). Default: <name>_preview.png in the current directory.")
@click.option("--exposure", type=float, default=0.0, show_default=True, help="Exposure in EV.")
@click.option("--width", type=click.IntRange(96, 8192), default=1024, show_default=True,
              help="Image width in pixels.")
@environment_options
def command(source, output, exposure, width, environment):
    """Render spheres lit by a bake (a directory or its manifest.json), or by an environment
    map baked in memory with the defaults.

    \b
      $ envbake preview sky.hdr --exposure -1
      $ envbake bake data_synthetic/sky_sun.hdr -o out/sky && envbake preview out/sky -o sky.png
    """
    from envbake.io.images import write_image
    from envbake.pipeline.preview import bake_in_memory, load_bake, preview_image
    name = os.path.dirname(source) if source.lower().endswith(".json") else source
    target = output_path(output, [source], fixed=f"{input_stem(name)}_preview.png")
    if os.path.isdir(source) or source.lower().endswith(".json"):
        data = load_bake(source)
    else:
        data = bake_in_memory(load(source, environment))
    write_image(target, preview_image(data, width, exposure), "uint8")
    say_written(output, target)
