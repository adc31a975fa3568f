"""envbake lut: the split-sum BRDF lookup table."""
import click

from .options import (check_container, dds_header_option, emit_text, format_options, output_option,
                      output_path, say_written)


@click.command("lut")
@output_option
@click.option("--size", type=click.IntRange(1, 4096), default=128, show_default=True,
              help="Width and height of the LUT.")
@click.option("--samples", type=click.IntRange(1, 1 << 20), default=None,
              help="Samples per texel (default 2048).")
@click.option("--multiscatter", is_flag=True,
              help="Store R = bias, G = scale + bias for multiple-scattering compensation.")
@click.option("--cloth", is_flag=True, help="Add B = the Charlie sheen DFG term.")
@format_options(["rg16f", "rg32f"], "rg16f", text_formats=("glsl", "hlsl"),
                text_help="Print shader functions instead of a LUT: the three specular lookups "
                          "(envbakeSpecular, ...Dominant, ...Multitap), to -o or standard output.",
                container_help="File container of the LUT: names the default output "
                               "(brdf_lut.<container>) and must agree with -o's extension.")
@click.option("--multitap", type=click.Choice(["2", "3", "4"]), default=None,
              help="Also write envbake's K-tap table beside the LUT (<stem>_multitapK.<ext>, "
                   ".dds/.ktx2/.exr): the taps of envbakeSpecularMultitap.")
@dds_header_option
def command(output, size, samples, multiscatter, cloth, container, pixel_format, text_format,
            multitap, dds_header):
    """Write the split-sum BRDF LUT: column NoV = (c+.5)/N, row 0 first = roughness (r+.5)/N.

    R = scale, G = bias: specular = prefiltered * (F0 * R + G). Written as .exr (float32),
    .dds or .png (16-bit); without -o, brdf_lut.dds in the current directory.

    \b
      $ envbake lut
      $ envbake lut -o out/brdf_lut.dds --size 128
      $ envbake lut -o brdf_lut_ms.exr --multiscatter --cloth
      $ envbake lut --format glsl > specular.glsl
    """
    if text_format is not None:
        from envbake.lighting.shaders import specular_function
        emit_text(output, specular_function(text_format))
        return
    import envbake
    from envbake.pipeline.outputs import multitap_path, table_extension, write_lut, write_multitap
    target = output_path(output, [], fixed=f"brdf_lut.{container or 'dds'}")
    check_container(target, container)
    taps = multitap_path(target, int(multitap)) if multitap else None
    if taps:                                # before the LUT is written: nothing half-done
        table_extension(taps, "--multitap: the table beside the LUT is")
    lut = envbake.brdf_lut(size=size, samples=samples, multiscatter=multiscatter, cloth=cloth)
    write_lut(target, lut, pixel_format, dds_header, multiscatter=multiscatter)
    say_written(output, target)
    if taps:
        write_multitap(taps, int(multitap))
        say_written(output, taps)
