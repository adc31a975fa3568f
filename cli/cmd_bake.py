"""envbake bake: everything, and manifest.json."""
import os

import click

from .cmd_prefilter import prefilter_options
from .cmd_sh import bands_option, strength_option, window_option
from .options import (CUBE_FORMATS, dds_header_option, deprecated, environment_options,
                      format_options, input_stem, say_written, size_option)
from .progress import level_progress


@click.command("bake")
@click.argument("inputs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", default=None, type=click.Path(),
              help="Output directory (made if missing); with --target gltf the .glb or .gltf "
                   "file. Default: <IN's name>/ (gltf: <IN's name>.glb) in the current "
                   "directory.")
@format_options(CUBE_FORMATS, None, bc6h=True,
                container_help="Container of the cube maps and the LUT (default dds).")
@click.option("--cube-format", "old_cube_format", type=click.Choice(CUBE_FORMATS), default=None,
              hidden=True, help="Deprecated: --pixel-format.")
@prefilter_options
@size_option(32, "Face size of the irradiance map.", name="--irradiance-size")
@click.option("--irradiance-method", type=click.Choice(["sh", "exact"]), default="sh",
              show_default=True, help="Irradiance from SH, or by direct cosine convolution.")
@bands_option
@window_option
@strength_option
@click.option("--lut-size", type=click.IntRange(1, 4096), default=128, show_default=True)
@click.option("--lut-samples", type=click.IntRange(1, 1 << 20), default=None)
@click.option("--lut-pixel-format", "lut_format", type=click.Choice(["rg16f", "rg32f"]), default=None,
              help="Pixel format of the LUT (default rg16f).")
@click.option("--lut-format", "old_lut_format", type=click.Choice(["rg16f", "rg32f"]), default=None,
              hidden=True, help="Deprecated: --lut-pixel-format.")
@click.option("--multiscatter", is_flag=True, help="LUT for multiple-scattering compensation.")
@click.option("--cloth", is_flag=True, help="Add the Charlie sheen term to the LUT.")
@click.option("--ltc", is_flag=True, help="Add the LTC tables for polygonal lights (ltc_1, ltc_2).")
@click.option("--ltc-size", type=click.IntRange(2, 1024), default=64, show_default=True,
              help="Size of the LTC tables.")
@click.option("--ltc-pixel-format", "ltc_format", type=click.Choice(["rgba32f", "rgba16f"]),
              default="rgba32f", show_default=True, help="Pixel format of the LTC tables.")
@click.option("--multitap", type=click.Choice(["2", "3", "4"]), default=None,
              help="Add envbake's K-tap table (multitapK.<ext>) for envbakeSpecularMultitap.")
@click.option("--target", "target", default=None, type=click.Choice(
                  ["babylon", "filament", "bevy", "gltf", "cesium", "playcanvas"]),
              help="Write the engine's own files instead: babylon (NAME.env + NAME.dds), "
                   "filament (NAME_ibl.ktx + NAME_skybox.ktx), bevy (NAME_diffuse.ktx2 + "
                   "NAME_specular.ktx2), cesium (NAME_specular.ktx2 + NAME_sh.json + "
                   "NAME_sh.js), playcanvas (NAME_envAtlas.png + NAME_skybox.png), in its "
                   "frame, roughness mapping and pixel format; gltf: -o OUT.glb|.gltf with an "
                   "EXT_lights_image_based light.")
@click.option("--into", "into", default=None, type=click.Path(dir_okay=False),
              help="--target gltf: add the light to a copy of this .glb/.gltf model (its "
                   "scenes refer to it; nothing else changed).")
@click.option("--gltf-convention", type=click.Choice(["babylon", "spec"]), default=None,
              help="--target gltf: write what Babylon.js's loader reads (default), or what "
                   "EXT_lights_image_based's text says (docs/engines-gltf.md).")
@click.option("--supercompress", type=click.Choice(["zstd"]), default=None,
              help="Zstandard-supercompress KTX2 levels (--container ktx2; the bevy target does "
                   "by default).")
@click.option("--each", is_flag=True,
              help="Bake every input into its own folder DIR/<name>/ (one process, inputs in "
                   "parallel) instead of one cube-map array; an input that fails is reported "
                   "and the others are still baked (exit status 1).")
@dds_header_option
@environment_options
def command(inputs, out_dir, each, old_cube_format, old_lut_format, environment, **fields):
    """Bake IN into DIR: sh.json, irradiance, specular, brdf_lut and manifest.json.

    Without -o, bakes into <IN's name>/ in the current directory. Several inputs make
    cube-map arrays in the order given, into the directory named with -o.

    \b
      $ envbake bake sky.hdr
      $ envbake bake data_synthetic/sky_sun.hdr -o out/sky
      $ envbake bake a.exr b.exr -o out/probes --container exr --size 128
      $ envbake bake sky.hdr -o out/sky --container ktx2 --pixel-format bc6h
      $ envbake bake sky.hdr -o out/babylon --target babylon
      $ envbake bake sky.hdr --target gltf --into helmet.glb -o helmet_lit.glb
      $ envbake bake hdri/*.exr --each -o out/probes
    """
    import envbake
    from envbake.errors import UsageError
    from envbake.pipeline.options import BakeOptions
    fields["pixel_format"] = _renamed("--cube-format", old_cube_format, "--pixel-format",
                                      fields["pixel_format"])
    fields["lut_format"] = _renamed("--lut-format", old_lut_format, "--lut-pixel-format",
                                    fields["lut_format"]) or "rg16f"
    environment.pop("decoded_transfer", None)
    fields["container"] = fields["container"] or "dds"
    options = BakeOptions.of(**fields, **environment)
    engine, size, levels = options.target, options.size, options.levels
    target = out_dir
    if each and out_dir is None:
        raise UsageError("--each bakes every input into DIR/<name>/: give DIR with -o/--output")
    if each and engine == "gltf":
        raise UsageError("--each bakes folders; --target gltf writes one .glb/.gltf file: run one "
                         "bake per input with -o NAME.glb")
    if target is None:
        if len(inputs) != 1:
            raise UsageError(f"{len(inputs)} inputs make cube-map arrays, which have no default "
                             "name: give the directory with -o/--output")
        target = input_stem(inputs[0]) + (".glb" if engine == "gltf" else "")
    if engine != "gltf" and os.path.isfile(target):
        raise UsageError(f"{target}: is a file; bake writes into a folder (-o DIR)")
    from envbake.lighting.specular import default_levels
    n_levels = default_levels(size) if levels is None else levels
    if engine is not None:
        from envbake.pipeline.targets import levels_for, target_for
        n_levels = levels_for(target_for(engine), size, levels)
    bars = {}

    def progress(path, level, done, total):
        if path not in bars:
            for bar in bars.values():
                if bar:
                    bar.close()
            bars[path] = level_progress(n_levels, f"bake {path}")
        if bars[path]:
            bars[path](level, done, total)

    if each:
        return _bake_each(inputs, out_dir, options)
    try:
        envbake.bake(list(inputs), target, options, progress)
    finally:
        for bar in bars.values():
            if bar:
                bar.close()
    say_written(out_dir, target if engine == "gltf" else target + "/")


def _renamed(old_name, old, new_name, new):
    """The value of an option under its new name, or under its old one (with a deprecation line)."""
    if old is None:
        return new
    from envbake.errors import UsageError
    deprecated(f"{old_name} {old}", f"{new_name} {old}")
    if new is not None and new != old:
        raise UsageError(f"{new_name} {new} and the old {old_name} {old} disagree: give "
                         f"{new_name} only")
    return old


def _bake_each(inputs, out_dir, options):
    """bake --each: one folder per input; a failed input is one line on stderr (naming it)
    and exit status 1 once the others are done."""
    import logging
    import sys
    from envbake.pipeline.baking import bake_each
    bar = None
    ctx = click.get_current_context()
    if not ctx.find_root().obj.get("quiet") and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=len(inputs), desc="bake --each", unit="input", file=sys.stderr, leave=False)
    try:
        results = bake_each(inputs, out_dir, options,
                            done=(lambda path: bar.update(1)) if bar else None)
    finally:
        if bar:
            bar.close()
    failed = [(path, error) for path, _, error in results if error is not None]
    log = logging.getLogger("envbake")
    for path, error in failed:
        text = str(error) if getattr(error, "filename", None) is None else \
            f"{error.filename}: {error.strerror or error}"
        log.error(text if text.startswith(path) else f"{path}: {text}")
    if failed:
        log.error(f"bake --each: {len(failed)} of {len(inputs)} inputs failed; the others are "
                  f"in {out_dir}/")
        sys.exit(1)
