"""envbake preview: spheres lit by a bake, or a floor lit by an area light, as a PNG."""
import os

import click

from .options import environment_options, input_stem, load, output_path, say_written


@click.command("preview")
@click.argument("source", type=click.Path(), required=False)
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Output PNG (8-bit sRGB). Default: <name>_preview.png in the current directory.")
@click.option("--exposure", type=float, default=0.0, show_default=True, help="Exposure in EV.")
@click.option("--width", type=click.IntRange(96, 8192), default=None,
              help="Image width in pixels (default 1024; 768 for --area-light).")
@click.option("--area-light", is_flag=True,
              help="A floor lit by an area light, LTC against brute force (SOURCE: LTC tables or "
                   "a bake with them; none: fit them in memory).")
@click.option("--light", type=click.Choice(["quad", "textured", "disk", "sphere", "tube"]),
              default=None, help="The area light's shape (default quad; textured: the bundled "
                                 "test texture, or --light-texture).")
@click.option("--light-texture", type=click.Path(), default=None,
              help="An image for the textured quad (linear EXR/HDR, or sRGB PNG).")
@click.option("--light-size", type=float, default=1.0, show_default=True,
              help="Scale of the light's size.")
@click.option("--lobe", type=click.Choice(["ggx", "phong"]), default="ggx", show_default=True,
              help="For an environment map baked in memory: GGX, or Phong's lobes (cmft's "
                   "phongbrdf exponents, one column per level).")
@click.option("--specular-method", type=click.Choice(["split-sum", "dominant", "multitap"]),
              default="split-sum", show_default=True,
              help="How the spheres read the chain: one lookup at r, Frostbite's dominant "
                   "direction, or envbake's multi-tap table.")
@click.option("--taps", type=click.Choice(["2", "3", "4"]), default="4", show_default=True,
              help="Taps of the multi-tap table (--specular-method multitap, --compare-methods).")
@click.option("--compare-methods", is_flag=True,
              help="Instead: one sphere (roughness 0.5, specular only) by split-sum, dominant, "
                   "multitap and the brute force over the source, with error maps (needs the "
                   "source: an environment map, or a bake whose source file is there).")
@environment_options
def command(source, output, exposure, width, area_light, light, light_texture, light_size, lobe,
            specular_method, taps, compare_methods, environment):
    """Render spheres lit by a bake (a directory or its manifest.json), or by an environment
    map baked in memory with the defaults; or, for LTC tables (`envbake ltc`'s output) or
    with --area-light, a floor lit by a rectangular light, the LTC on the left and the brute
    force on the right.

    \b
      $ envbake preview sky.hdr --exposure -1
      $ envbake preview sky.hdr --lobe phong
      $ envbake bake data_synthetic/sky_sun.hdr -o out/sky && envbake preview out/sky -o sky.png
      $ envbake ltc -o ltc.exr && envbake preview ltc.exr -o area.png
      $ envbake preview --area-light --light textured --light-texture screen.png
      $ envbake preview sky.hdr --compare-methods -o methods.png
    """
    from envbake.errors import UsageError
    from envbake.io.images import write_image
    from envbake.pipeline.inputs import is_ltc_path, read_ltc_tables
    if source is None and not area_light:
        raise UsageError("preview needs a bake, an environment map or LTC tables (or --area-light)")
    name = (os.path.dirname(source) if source and source.lower().endswith(".json") else
            source or "area")
    target = output_path(output, [source] if source else [],
                         fixed=f"{input_stem(name)}_preview.png")
    if (light or light_texture) and not (area_light or is_ltc_path(source)):
        raise UsageError("--light and --light-texture are for the area light: add --area-light")
    if light_texture and light not in (None, "textured"):
        raise UsageError(f"--light-texture is the textured quad's; it does not go with --light {light}")
    if area_light or is_ltc_path(source):
        from envbake.render.area_preview import SceneLight, area_preview_image
        from envbake.pipeline.jobs import read_light
        scene = SceneLight("textured" if light_texture else light or "quad",
                           read_light(light_texture) if light_texture else None, light_size)
        if source is None:
            import envbake
            tables, shown = envbake.ltc_tables(64), "envbake.ltc_tables()"
        else:
            tables, shown = read_ltc_tables(_ltc_of(source)), source
        image = area_preview_image(tables, width or 768, exposure, shown, scene)
    else:
        from envbake.lighting.specular import largest_face
        from envbake.render.preview import bake_in_memory, load_bake, preview_image
        env = None
        if os.path.isdir(source) or source.lower().endswith(".json"):
            data = load_bake(source)
        else:
            env = load(source, environment, working_size=largest_face())
            data = bake_in_memory(env, lobe)
        if compare_methods:
            from envbake.render.methods_preview import compare_methods_image
            if env is None:
                if not os.path.exists(data.source):
                    raise UsageError(f"--compare-methods needs the bake's source for the brute "
                                     f"force, and {data.source} is not there; give the "
                                     "environment map instead")
                env = load(data.source, environment, working_size=largest_face())
            image = compare_methods_image(env, data, width or 1024, taps=int(taps),
                                          exposure=exposure)
        else:
            image = preview_image(data, width or 1024, exposure, specular_method, int(taps))
    write_image(target, image, "uint8")
    say_written(output, target)


def _ltc_of(source):
    """The LTC tables a source names: the tables themselves, or those of a bake."""
    manifest = os.path.join(source, "manifest.json") if os.path.isdir(source) else source
    if manifest.lower().endswith(".json"):
        import json
        from envbake.errors import InputError
        try:
            with open(manifest, "rb") as f:
                outputs = json.loads(f.read().decode("utf-8"))["outputs"]
            first = [o for o in outputs if o["kind"] == "ltc"][0]["file"][0]
        except (OSError, ValueError, KeyError, IndexError, TypeError):
            raise InputError(f"{manifest}: no LTC tables in this bake; bake with --ltc or give "
                             "the tables") from None
        return os.path.join(os.path.dirname(manifest), first)
    return source
