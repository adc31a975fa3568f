"""envbake prefilter: the GGX-prefiltered specular mip chain."""
import click


def exponent_list(text):
    """--phong-exponents: comma-separated positive numbers."""
    try:
        values = [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise click.BadParameter(f"{text!r}: give numbers separated by commas, e.g. 2048,512,128")
    if not values or not all(v > 0 for v in values):
        raise click.BadParameter(f"{text!r}: exponents are above 0")
    return values

from .options import (check_container, container_extension, cube_format_option, dds_header_option,
                      environment_options, file_attributes, load, output_option, output_path,
                      say_written, size_option)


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
        click.option("--lobe", type=click.Choice(["ggx", "phong"]), default="ggx", show_default=True,
                     help="ggx: level i holds roughness i/(L-1); phong: the normalised Phong lobe "
                          "(r.l)^n of exponent n_i, every level (cmft's phongbrdf mapping)."),
        click.option("--phong-exponents", type=exponent_list, default=None, metavar="N0,N1,...",
                     help="With --lobe phong: one exponent per level (default 2^(10 (1 - i/(L-1)) + 1): "
                          "2048, 512, ... 2 at 6 levels)."),
        click.option("--method", type=click.Choice(["accurate", "fast"]), default="accurate",
                     show_default=True,
                     help="fast: the runtime probe filter's CPU twin (what `envbake fastfilter`'s GPU "
                          "passes compute; --size 256 --levels 6, docs/fastfilter.md)."),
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
def command(inputs, output, size, levels, samples, source_size, clamp, lobe, phong_exponents,
            method, container, pixel_format, bc6h_quality, dds_header, environment):
    """Prefilter IN for GGX specular: level i of L holds roughness i/(L-1), alpha = r^2
    (--lobe phong: Phong's normalised (r.l)^n, n_i per level).

    Without -o, writes <IN's name>_specular.dds in the current directory. Several inputs make
    a cube-map array (DDS) or a multi-part OpenEXR file, named with -o.

    \b
      $ envbake prefilter --levels 5 sky.exr
      $ envbake prefilter sky.exr -o out/specular.dds
      $ envbake prefilter a.exr b.exr -o probes.dds --size 128 --pixel-format rgb9e5
      $ envbake prefilter sky.exr --lobe phong --phong-exponents 1024,256,64,16,4,1
      $ envbake prefilter sky.exr --method fast -o specular_fast.dds
    """
    import envbake
    from envbake.pipeline.outputs import lattice_for, write_cube
    from envbake.lighting.specular import chain_description, default_levels, largest_face
    from .progress import level_progress
    levels = default_levels(size) if levels is None else levels
    target = output_path(output, inputs, "specular", container_extension(container))
    check_container(target, container)
    cubes = []
    for path in inputs:
        env = load(path, environment, working_size=largest_face(size, source_size))
        bar = level_progress(levels, f"prefilter {path}")
        try:
            cubes.append(envbake.prefilter(env, size=size, levels=levels, samples=samples,
                                           source_size=source_size, clamp=clamp, progress=bar,
                                           lattice=lattice_for(target), lobe=lobe,
                                           phong_exponents=phong_exponents, method=method))
        finally:
            if bar:
                bar.close()
    described, _ = chain_description(levels, lobe, phong_exponents, size)
    attributes = {"envbake:version": envbake.__version__, **described,
                  **({"envbake:method": "fast (runtime probe filter)"} if method == "fast" else {}),
                  **file_attributes(environment)}
    write_cube(target, cubes, pixel_format, dds_header, attributes,
               [{"envbake:source": p} for p in inputs], lattice=lattice_for(target),
               bc6h_quality=bc6h_quality)
    say_written(output, target)
