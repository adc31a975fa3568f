"""envbake sh: spherical-harmonic coefficients."""
import click

from .options import emit_text, environment_options, load

window_option = click.option(
    "--window", type=click.Choice(["auto", "none", "hann", "lanczos", "sinc4"]), default="auto",
    show_default=True,
    help="Deringing window; auto: the weakest Hann window with non-negative irradiance.")
strength_option = click.option(
    "--window-strength", "strength", type=click.FloatRange(0, 8), default=None,
    help="Window strength s: band l is weighted at x = s*l/bands (default 1).")
bands_option = click.option("--bands", type=click.IntRange(1, 8), default=3, show_default=True,
                            help="SH bands (coefficients: bands^2).")


@click.command("sh")
@click.argument("input", type=click.Path(dir_okay=False))
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Output file (default: standard output).")
@bands_option
@window_option
@strength_option
@click.option("--format", "format_", type=click.Choice(["json", "glsl", "hlsl"]), default="json",
              show_default=True, help="JSON coefficients, or a shader function evaluating E/pi.")
@environment_options
def command(input, output, bands, window, strength, format_, environment):
    """Spherical-harmonic radiance and irradiance coefficients of IN.

    \b
      $ envbake sh data_synthetic/sky_sun.hdr -o sh.json
      $ envbake sh data_synthetic/sky_sun.hdr --format glsl > irradiance.glsl
    """
    import envbake
    env = load(input, environment, working_size=1)
    coefficients = envbake.sh(env, bands=bands, window=window, strength=strength)
    if format_ == "json":
        text = coefficients.to_json()
    else:
        from envbake.lighting.shaders import irradiance_function
        text = irradiance_function(coefficients.irradiance, format_)
    emit_text(output, text)
