"""envbake check: a bake's error against the definitions, and the conventions it follows."""
import json

import click

from .options import environment_options


@click.command("check")
@click.argument("bake", type=click.Path())
@click.option("-s", "--source", required=True, type=click.Path(dir_okay=False),
              help="The environment the bake was made from (any input envbake reads).")
@click.option("--kind", type=click.Choice(["specular", "irradiance", "sh", "lut"]), default=None,
              help="What BAKE holds (default: the manifest's kinds, or guessed from the file).")
@click.option("--samples", type=click.IntRange(1, 1 << 20), default=512, show_default=True,
              help="Texels checked per level (all of a smaller level).")
@click.option("--tolerance", type=click.FloatRange(min=0.0, min_open=True), default=3.0,
              show_default=True, help="Largest mean error per level that passes, in percent.")
@click.option("--detect", is_flag=True,
              help="Detect the conventions of every file, not only of those that fail.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@environment_options
def command(bake, source, kind, samples, tolerance, detect, as_json, environment):
    """Check BAKE (a bake folder, or one DDS/KTX2/EXR cube map, six '{face}' files with a
    '{level}' too, an SH JSON or a LUT image) against the definitions evaluated by brute
    force on the source. Exit 0 when every level's mean error is within --tolerance (level 0,
    the source resampled, within 0.25%), 1 when not; a failing file's conventions are detected
    and named as envbake options.

    \b
      $ envbake check out/sky -s data_synthetic/sky_sun.hdr
      $ envbake check cmgen/m{level}_{face}.exr -s sky.hdr --detect
      $ envbake check brdf.png -s sky.hdr --kind lut --json
    """
    import envbake
    o = environment
    result = envbake.check(bake, source, kind=kind, samples=samples, tolerance=tolerance,
                           detect=detect, sanitize=o["sanitize"], input_space=o["input_space"],
                           working_space=o["output_space"], rotate=o["rotate"], up=o["up"],
                           mirror=o["mirror"], input_transfer=o["input_transfer"])
    if as_json:
        click.echo(json.dumps(result.to_dict(), indent=2))
    else:
        click.echo(report(result), nl=False)
    raise SystemExit(0 if result.passed else 1)


def report(result):
    """The table, the conventions found and the verdict, as printed."""
    level0 = [f.tolerance for f in result.figures if f.kind == "specular" and f.level == 0]
    held = f", level 0 {min(level0):g}%" if level0 and min(level0) < result.tolerance else ""
    lines = [f"{result.bake} against {result.source} ({result.samples} texels per level, "
             f"tolerance {result.tolerance:g}%{held})", ""]
    rows = [("file", "level", "face", "holds", "mean", "p99", "")]
    for f in result.figures:
        unit = "%" if f.measure != "absolute" else "% abs"
        rows.append((f.file, "-" if f.level is None else str(f.level),
                     str(f.face_size) if f.kind != "sh" else f"{f.face_size} bands",
                     (f"r = {f.label}" if f.kind == "specular" else f.label),
                     f"{f.mean:.2f}{unit}", f"{f.p99:.2f}{unit}", "ok" if f.passed else "FAIL"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    if result.findings:
        lines += ["", "conventions found:"]
        for f in result.findings:
            if f.options:
                how = f" -> `{f.options}`"
            elif f.options == "":
                how = " (envbake's)"
            else:
                how = ""
            lines.append(f"  {f.file}: {f.description}{how}; error under it {f.error:.2f}%")
    failed = [f for f in result.figures if not f.passed]
    lines.append("")
    lines.append("pass: every mean error is within the tolerance" if not failed else
                 f"FAIL: {len(failed)} of {len(result.figures)} rows above the tolerance")
    return "\n".join(lines) + "\n"
