"""envbake irradiance: the diffuse irradiance cube map (E/pi)."""
import click

from .cmd_sh import bands_option, strength_option, window_option
from .options import (check_container, container_extension, cube_format_option, dds_header_option,
                      environment_options, file_attributes, load, output_option, output_path,
                      say_written, size_option)


@click.command("irradiance")
@click.argument("inputs", nargs=-1, type=click.Path(dir_okay=False))
@output_option
@size_option(32, "Face size of the irradiance cube map (a power of two).")
@click.option("--sh", "sh_json", type=click.Path(dir_okay=False), default=None,
              help="Evaluate these SH coefficients (envbake sh JSON) instead of an input.")
@click.option("--method", type=click.Choice(["sh", "exact"]), default="sh", show_default=True,
              help="sh: evaluate SH; exact: convolve the environment with the clamped cosine.")
@bands_option
@window_option
@strength_option
@cube_format_option
@dds_header_option
@environment_options
def command(inputs, output, size, sh_json, method, bands, window, strength, container, pixel_format,
            bc6h_quality, dds_header, environment):
    """Irradiance cube map of IN: E/pi, the outgoing radiance of a white Lambertian surface.

    Without -o, writes <IN's name>_irradiance.dds in the current directory. Several inputs
    make a cube-map array, named with -o.

    \b
      $ envbake irradiance sky.exr
      $ envbake irradiance sky.exr -o out/irradiance.dds --size 32
      $ envbake irradiance --sh sh.json -o irradiance.exr
    """
    import envbake
    from envbake.errors import UsageError
    from envbake.pipeline.outputs import lattice_for, write_cube
    if sh_json and inputs:
        raise UsageError("give either input files or --sh, not both")
    if not sh_json and not inputs:
        raise UsageError("give an input file (or --sh sh.json)")
    target = output_path(output, inputs or (sh_json,), "irradiance", container_extension(container))
    check_container(target, container)
    lattice = lattice_for(target)
    cubes, meta = [], {}
    if sh_json:
        coefficients = envbake.api.SHCoefficients.from_json(sh_json)
        cubes.append([envbake.irradiance(size=size, coefficients=coefficients, lattice=lattice)])
        meta = {"envbake:window": str(coefficients.window)}
    for path in inputs:
        env = load(path, environment, working_size=size)
        cubes.append([envbake.irradiance(env, size=size, method=method, window=window,
                                         strength=strength, bands=bands, lattice=lattice)])
    attributes = {"envbake:version": envbake.__version__, "envbake:kind": "irradiance E/pi",
                  "envbake:method": method, **meta, **file_attributes(environment)}
    write_cube(target, cubes, pixel_format, dds_header, attributes, lattice=lattice,
               bc6h_quality=bc6h_quality)
    say_written(output, target)
