"""envbake prefilter: the GGX-prefiltered specular mip chain."""
import click

from .options import (cube_format_option, dds_header_option, environment_options,
                      file_attributes, load, output_option, output_path, say_written, size_option)


def prefilter_options(f):
    for opt in reversed([
        size_option(256, "Face size of level 0 (a power of two)."),
        click.option("--levels", type=click.IntRange(1, 15), default=None,
                     help="Roughness levels (default: down to an 8x8 face; 6 at 256)."),
        click.option("--samples", type=click.IntRange(1, 1 << 20), default=None,
                     help="GGX samples per texel for the sampled (narrow-lobe) levels (default 128)."),
        size_option(None, "Face size of the source pyramid (default: from the input, at most 512).",
                    name="--source-size"),
        click.option("--clamp", type=click.FloatRange(min=0, min_open=True), default=None,
                     metavar="LUMINANCE", help="Clamp source luminance first (opt-in; off by default)."),
    ]):
        f = opt(f)
    return f


@click.command("prefilter")
@click.argument("inputs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@output_option
@prefilter_options
@cube_format_option
@dds_header_option
@environment_options
def command(inputs, output, size, levels, samples, source_size, clamp, format_, bc6h_quality,
            dds_header,
            environment):
    """Prefilter IN for GGX specular: level i of L holds roughness i/(L-1), alpha = r^2.

    Without -o, writes <IN's name>_specular.dds in the current directory. Several inputs make
    a cube-map array (DDS) or a multi-part OpenEXR file, named with -o.

    \b
      $ envbake prefilter --levels 5 sky.exr
      $ envbake prefilter sky.exr -o out/specular.dds
      $ envbake prefilter a.exr b.exr -o probes.dds --size 128 --format rgb9e5
    """
    import envbake
    from envbake.pipeline.outputs import lattice_for, write_cube
    from envbake.lighting.specular import default_levels, roughness_of_levels
    from .progress import level_progress
    levels = default_levels(size) if levels is None else levels
    target = output_path(output, inputs, "specular", ".dds")
    cubes = []
    for path in inputs:
        env = load(path, environment)
        bar = level_progress(levels, f"prefilter {path}")
        try:
            cubes.append(envbake.prefilter(env, size=size, levels=levels, samples=samples,
                                           source_size=source_size, clamp=clamp, progress=bar,
                                           lattice=lattice_for(target)))
        finally:
            if bar:
                bar.close()
    roughness = roughness_of_levels(levels)
    attributes = {"envbake:version": envbake.__version__,
                  "envbake:kind": "GGX prefiltered specular (split-sum first factor)",
                  "envbake:roughness": ",".join(f"{r:.6g}" for r in roughness),
                  "envbake:alpha": "perceptual roughness squared", **file_attributes(environment)}
    write_cube(target, cubes, format_, dds_header, attributes,
               [{"envbake:source": p} for p in inputs], lattice=lattice_for(target),
               bc6h_quality=bc6h_quality)
    say_written(output, target)
