"""envbake ltc: the LTC tables of GGX for polygonal lights, or the shader code that uses them."""
import click

from .options import check_container, emit_text, format_options, output_path, say_written


@click.command("ltc")
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Output: X.dds/.ktx2/.exr writes X_1 and X_2 (tables 1 and 2); with "
                   "--format glsl/hlsl, the shader file (default: standard output).")
@click.option("--size", type=click.IntRange(2, 1024), default=64, show_default=True,
              help="Width and height of the tables (64: what existing shaders expect).")
@format_options(["rgba32f", "rgba16f"], "rgba32f", text_formats=("glsl", "hlsl", "js"),
                text_help="Print text instead of the tables: glsl/hlsl the shader functions, js an "
                          "ES module with the tables for three.js (RectAreaLightTexturesLib's "
                          "layout).",
                container_help="File container of the tables: names the default output "
                               "(ltc_1/ltc_2.<container>) and must agree with -o's extension.")
def command(output, size, container, pixel_format, text_format):
    """Fit the linearly transformed cosines of GGX (Heitz et al. 2016) and write their two
    tables, drop-in for Heitz's ltc_1/ltc_2 and three.js's LTC_MAT_1/2; without -o,
    ltc_1.dds and ltc_2.dds in the current directory.

    \b
      $ envbake ltc
      $ envbake ltc -o out/ltc.exr --size 64
      $ envbake ltc --format glsl > ltc.glsl
      $ envbake ltc --format js -o ltc.js
    """
    if text_format in ("glsl", "hlsl"):
        from envbake.lighting.shaders import ltc_functions
        emit_text(output, ltc_functions(text_format, size))
        return
    import envbake
    if text_format == "js":
        import os
        from envbake._version import __version__
        from envbake.io.js_module import encode_ltc_module
        name = os.path.basename(output) if output else "ltc.js"
        emit_text(output, encode_ltc_module(envbake.ltc_tables(size), __version__, name))
        return
    from envbake.pipeline.outputs import write_ltc
    target = output_path(output, [], fixed=f"ltc.{container or 'dds'}")
    check_container(target, container)
    paths = write_ltc(target, envbake.ltc_tables(size), pixel_format)
    for path in paths:
        say_written(output, path)
