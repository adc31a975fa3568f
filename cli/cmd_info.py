"""envbake info: what a file holds."""
import json

import click


def _fmt(v):
    return "-" if v is None else f"{v:.6g}"


@click.command("info")
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="One JSON object per file, in a list.")
def command(files, as_json):
    """Size, layout, format, levels, per-channel min/max/mean and NaN/Inf/negative counts.

    \b
      $ envbake info data_synthetic/sky_sun.hdr out/specular.dds --json
    """
    from envbake.pipeline.inspect import inspect_file
    infos = [inspect_file(f) for f in files]
    if as_json:
        click.echo(json.dumps(infos, indent=2))
        return
    for info in infos:
        click.echo(f"{info['file']}:")
        click.echo(f"  container {info['container']}, format {info['format']}, layout {info['layout']}")
        extra = ""
        if info.get("array_size", 1) > 1:
            extra = f", array of {info['array_size']}"
        if info.get("parts", 1) > 1:
            extra = f", {info['parts']} parts"
        click.echo(f"  size {info['width']}x{info['height']}, {info['levels']} level(s){extra}")
        if "roughness_levels" in info:
            click.echo(f"  roughness levels {info['roughness_levels']}")
        for key, value in info.get("key_values", {}).items():
            value = " / ".join(value.split("\n")).strip(" /")       # Filament's sh: 9 lines
            shown = value if len(value) <= 100 else value[:97] + "..."
            click.echo(f"  {key}: {shown}")
        names = "RGBA" if len(info["channels"]) > 1 else "Y"
        for name, ch in zip(names, info["channels"]):
            click.echo(f"  {name}: min {_fmt(ch['min'])}  max {_fmt(ch['max'])}  mean {_fmt(ch['mean'])}")
        click.echo(f"  NaN {info['nan']}, Inf {info['inf']}, negative {info['negative']}")
