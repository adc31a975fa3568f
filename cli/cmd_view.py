"""envbake view: the bake in one self-contained HTML page, rendered live with WebGL2."""
import os

import click

from .options import environment_options, input_stem, load, output_path, say_written, size_option


@click.command("view")
@click.argument("source", type=click.Path())
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Output page. Default: <name>_view.html in the current directory.")
@size_option(None, "Lower the specular chain to at most SIZE texels a side (level i at most "
                   "SIZE/2^i) for a smaller file.")
@click.option("--ltc", is_flag=True,
              help="For an environment map, or a bake without LTC tables: fit the tables in "
                   "memory (about 20 s) so that the page shows the area light.")
@click.option("--gpu-filter", is_flag=True,
              help="Carry level 0 only and filter the chain on the GPU at load with `envbake "
                   "fastfilter`'s passes (a 256 face, 6 GGX levels; docs/fastfilter.md).")
@click.option("--open", "open_", is_flag=True, help="Open the page in the default browser.")
@environment_options
def command(source, output, size, ltc, gpu_filter, open_, environment):
    """Write one HTML file (WebGL2, no network, every byte inside) that renders a bake (a
    directory or its manifest.json), or an environment map baked in memory with the
    defaults: spheres with roughness, metalness and exposure sliders, the chain's levels as
    background, and, with LTC tables, a rectangular light over a floor.

    \b
      $ envbake bake data_synthetic/sky_sun.hdr -o out/sky --ltc && envbake view out/sky
      $ envbake view sky.hdr -o sky.html --size 128 --open
    """
    import envbake
    name = os.path.dirname(source) if source.lower().endswith(".json") else source
    target = output_path(output, [source], fixed=f"{input_stem(name)}_view.html")
    is_bake = os.path.isdir(source) or source.lower().endswith(".json")
    from envbake.lighting.specular import largest_face
    envbake.view(source if is_bake else load(source, environment, working_size=largest_face()),
                 target, size=size, ltc=ltc, gpu_filter=gpu_filter)
    say_written(output, target)
    if open_:
        import pathlib
        import webbrowser
        webbrowser.open(pathlib.Path(target).resolve().as_uri())
