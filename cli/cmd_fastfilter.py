"""envbake fastfilter: the runtime probe filter's GPU passes and tables, for an engine."""
import click


@click.command("fastfilter")
@click.option("--format", "format_", type=click.Choice(["glsl", "glsl450", "hlsl", "js", "json"]),
              default="glsl", show_default=True,
              help="glsl: GLSL ES 3.00 (WebGL2); glsl450: GLSL 4.50; hlsl: Shader Model 5; js: an ES "
                   "module with the WebGL2 driver; json: everything in one JSON file.")
@click.option("-o", "--output", "out_dir", default="fastfilter", show_default=True,
              type=click.Path(file_okay=False), help="Output directory (made if missing).")
@click.option("--output-space", default=None, metavar="SPACE",
              help="Colour space of the probes the engine filters (the hot pass's luminance "
                   "weights; default linear sRGB).")
def command(format_, out_dir, output_space):
    """Write the shaders and tables that filter a probe's chain on the GPU every frame (the
    passes `prefilter --method fast` runs on the CPU): build the B-spline pyramid of level 0,
    then one draw per face and level (docs/fastfilter.md).

    \b
      $ envbake fastfilter --format glsl -o shaders/
      $ envbake fastfilter --format hlsl -o shaders/
      $ envbake fastfilter --format js -o web/
    """
    import os
    from envbake.io.atomic import write_bytes
    from envbake.render.fastfilter_files import engine_files
    files = engine_files(format_, output_space)
    os.makedirs(out_dir, exist_ok=True)
    for name, data in files.items():
        write_bytes(os.path.join(out_dir, name), data)
