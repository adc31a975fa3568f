"""`bake`: every output for one or more environments, and manifest.json describing them.

Several inputs make cube-map arrays (DDS arraySize = cubes, or one OpenEXR part per cube) in
the order given; the manifest lists that order. No file holds a timestamp or a timing, so a
bake is byte-identical run to run and for any thread count. Each file is written through a
temporary file and a rename; the manifest is written last, so its presence (and its time, for
make) means the bake is complete.
"""
import hashlib
import json
import os

import numpy as np

from .._version import __version__
from ..config import IRRADIANCE_SIZE, LUT_SAMPLES, LUT_SIZE, SH_BANDS, SPECULAR_SIZE
from ..errors import UsageError
from ..io import sh_json
from ..io.atomic import write_bytes
from ..lighting import colour
from ..sphere import frames
from ..lighting.specular import (DEFAULT_SAMPLES, chain_description, default_levels,
                                 default_source_size, largest_face)
from .conventions import CONVENTIONS
from .inputs import load_environment
from .jobs import brdf_lut, irradiance, ltc_tables, prefilter, sh
from .outputs import (LTC_AXES, LTC_TABLE_KINDS, exr_pixel_type, ltc_paths, refuse_inputs,
                      write_cube, write_ltc, write_multitap, write_lut)

def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _source_record(path, env):
    paths = ([path.replace("{face}", s) for s in ("px", "nx", "py", "ny", "pz", "nz")]
             if "{face}" in path else [path])
    record = {"path": path, "sha256": file_sha256(paths[0]) if len(paths) == 1 else
              [file_sha256(p) for p in paths],
              "layout": env.layout, "kind": env.kind,
              "transfer": "sRGB decoded to linear (IEC 61966-2-1)" if env.transfer == "srgb"
              else "linear (as stored)",
              "size": [env.pixels.shape[1] << env.halvings, env.pixels.shape[0] << env.halvings]
              if env.kind == "latlong" else [env.pixels.shape[1]] * 2}
    if env.halvings:
        record["read_as"] = {"size": [env.pixels.shape[1], env.pixels.shape[0]],
                             "by": "exact 2x2 means, as it was read (docs/inputs.md)"}
    return record


def bake(inputs, out_dir, format="dds", size=SPECULAR_SIZE, levels=None, samples=None,
         source_size=None, clamp=None, irradiance_size=IRRADIANCE_SIZE, irradiance_method="sh",
         bands=SH_BANDS, window="auto", strength=None, lut_size=LUT_SIZE, lut_samples=None,
         multiscatter=False, cloth=False, cube_format=None, bc6h_quality="basic",
         lut_format="rg16f", ltc=False, ltc_size=64, ltc_format="rgba32f",
         dds_header="dx10", sanitize=False, input_space=None, output_space=None, rotate=0.0,
         up="y", mirror=None, progress=None, lobe="ggx", phong_exponents=None, multitap=None,
         target=None, supercompress=None, into=None, gltf_convention=None,
         input_transfer=None):
    """Bake inputs into out_dir: sh.json, irradiance.<ext>, specular.<ext>, brdf_lut.<ext>,
    manifest.json; with target ('babylon', 'filament', 'bevy') the engine's own files instead
    (pipeline/targets.py); with target 'gltf' out_dir is the .glb/.gltf written (into a copy
    of the model `into`, as gltf_convention 'babylon' or 'spec' reads it: gltf_target.py).
    cube_format None: rgba16f, or the target's own. Returns the manifest as a dict.
    progress(label, level, done, total)."""
    if target != "gltf" and (into is not None or gltf_convention is not None):
        raise UsageError(f"{'--into' if into is not None else '--gltf-convention'} goes with "
                         "--target gltf")
    if target is not None:
        for name, given in (("--container", format != "dds"), ("--ltc", ltc), ("--multitap", multitap),
                            ("--multiscatter", multiscatter), ("--cloth", cloth),
                            ("--irradiance-method exact", irradiance_method != "sh")):
            if given:
                raise UsageError(f"{name} does not go with --target {target}: the target fixes the "
                                 "files the engine reads; bake the rest without --target")
        return _bake_target(inputs, out_dir, target, size=size, levels=levels, samples=samples,
                            source_size=source_size, clamp=clamp, irradiance_size=irradiance_size,
                            bands=bands, window=window, strength=strength, sanitize=sanitize,
                            input_space=input_space, output_space=output_space, rotate=rotate,
                            up=up, mirror=mirror, progress=progress, cube_format=cube_format,
                            supercompress=supercompress, lobe=lobe, into=into,
                            gltf_convention=gltf_convention, input_transfer=input_transfer)
    if supercompress and format != "ktx2":
        raise UsageError(f"--supercompress {supercompress}: only KTX2 is supercompressed; "
                         "add --container ktx2")
    if format not in ("dds", "ktx2", "exr"):
        raise UsageError(f"--container {format!r}: bake writes dds, ktx2 or exr")
    cube_format = cube_format or "rgba16f"
    if format == "exr" and cube_format not in ("rgba16f", "rgba32f"):
        raise UsageError(f"--pixel-format {cube_format}: OpenEXR holds rgba16f (half) or rgba32f "
                         "(float); use --container dds or ktx2 for GPU formats")
    if not inputs:
        raise UsageError("bake needs at least one input")
    levels = default_levels(size) if levels is None else levels
    multitap_name = _multitap_name(multitap, levels, lobe, f".{format}")
    chain_attributes, level_records = chain_description(levels, lobe, phong_exponents, size)
    ext = f".{format}"
    lut_name = "brdf_lut" + ext
    lattice = "exr" if format == "exr" else "gl"
    ltc_names = [os.path.basename(p) for p in ltc_paths("ltc" + ext)] if ltc else []
    refuse_inputs([os.path.join(out_dir, name) for name in
                   ("sh.json", "irradiance" + ext, "specular" + ext, lut_name, "manifest.json",
                    *ltc_names, *([multitap_name] if multitap else []))], inputs)
    sources, coefficients, irradiance_cubes, specular_cubes, source_sizes = [], [], [], [], []
    for path in inputs:
        path = os.fspath(path)
        env = load_environment(path, sanitize=sanitize, input_space=input_space,
                               working_space=output_space, rotate=rotate, up=up, mirror=mirror,
                               input_transfer=input_transfer,
                               working_size=largest_face(size, source_size))
        sources.append(_source_record(path, env))
        source_sizes.append(source_size or default_source_size(env, size))
        c = sh(env, bands=bands, window=window, strength=strength)
        coefficients.append(c)
        if irradiance_method == "sh":
            irradiance_cubes.append([irradiance(size=irradiance_size, coefficients=c, lattice=lattice)])
        else:
            irradiance_cubes.append([irradiance(env, size=irradiance_size, method=irradiance_method,
                                                lattice=lattice)])
        callback = (lambda level, done, total, p=path: progress(p, level, done, total)) if progress else None
        specular_cubes.append(prefilter(env, size=size, levels=levels, samples=samples,
                                        source_size=source_size, clamp=clamp, progress=callback,
                                        lattice=lattice, lobe=lobe, phong_exponents=phong_exponents))
        del env
    lut = brdf_lut(size=lut_size, samples=lut_samples, multiscatter=multiscatter, cloth=cloth)

    colour_space = colour.canonical_name(output_space)
    sh_docs = [c.to_dict() for c in coefficients]
    os.makedirs(out_dir, exist_ok=True)        # only now: a bad input leaves no folder
    write_bytes(os.path.join(out_dir, "sh.json"), sh_json.encode_many(sh_docs).encode())

    common = {"envbake:version": __version__, "envbake:colour_space": colour_space}
    if not frames.is_identity(rotate, up, mirror):
        common["envbake:frame"] = frames.summary(rotate, up, mirror)
    parts = [{"envbake:source": p} for p in inputs]
    write_cube(os.path.join(out_dir, "irradiance" + ext), irradiance_cubes, cube_format, dds_header,
               dict(common, **{"envbake:kind": "irradiance E/pi"}), parts, lattice, bc6h_quality,
               supercompress)
    write_cube(os.path.join(out_dir, "specular" + ext), specular_cubes, cube_format, dds_header,
               dict(common, **chain_attributes), parts,
               lattice, bc6h_quality, supercompress)
    write_lut(os.path.join(out_dir, lut_name), lut, lut_format, dds_header, multiscatter)
    if ltc:
        write_ltc(os.path.join(out_dir, "ltc" + ext), ltc_tables(ltc_size), ltc_format)
    multitap_record = write_multitap(os.path.join(out_dir, multitap_name), multitap) if multitap else None

    pixel_format = exr_pixel_type(cube_format) if format == "exr" else cube_format
    lut_pixel = ("float" if format == "exr" else
                 lut_format if lut.shape[2] == 2 else lut_format.replace("rg", "rgba"))
    manifest = {
        "envbake": __version__,
        "conventions": dict(CONVENTIONS, frame=frames.describe(rotate, up, mirror)),
        "colour_space": colour_space + (" (linear)" if colour_space == colour.DEFAULT else ""),
        "sources": sources,
        "array_order": [s["path"] for s in sources],
        "outputs": [
            {"file": "sh.json", "kind": "sh", "container": "json", "bands": bands,
             "window_option": window if window != "auto" else "auto (weakest Hann window "
                              "with non-negative irradiance)",
             "window": [d["window"] for d in sh_docs] if len(sh_docs) > 1 else sh_docs[0]["window"],
             "coefficients": [{"radiance": d["radiance"], "irradiance": d["irradiance"]}
                              for d in sh_docs]},
            {"file": "irradiance" + ext, "kind": "irradiance", "container": format,
             "pixel_format": pixel_format, "face_size": irradiance_size, "cubes": len(inputs),
             "levels": [{"level": 0, "face_size": irradiance_size}],
             "method": irradiance_method, "stores": "E/pi",
             "window": sh_docs[0]["window"] if irradiance_method == "sh" else None,
             "colour_space": colour_space},
            {"file": "specular" + ext, "kind": "specular", "container": format,
             "pixel_format": pixel_format, "face_size": size, "cubes": len(inputs),
             "lobe": lobe, "levels": level_records,
             "samples": samples if samples is not None else DEFAULT_SAMPLES,
             "source_size": source_sizes if len(source_sizes) > 1 else source_sizes[0],
             "clamp": clamp, "colour_space": colour_space},
            {"file": lut_name, "kind": "brdf_lut", "container": format, "pixel_format": lut_pixel,
             "size": lut_size, "samples": lut_samples if lut_samples is not None else LUT_SAMPLES,
             "channels": ("R = bias, G = scale + bias" if multiscatter else "R = scale, G = bias")
             + (", B = Charlie sheen DFG" if cloth else ""),
             "multiscatter": bool(multiscatter), "cloth": bool(cloth)},
        ] + ([{"file": ltc_names, "kind": "ltc", "container": format,
               "pixel_format": ltc_format if format != "exr" else exr_pixel_type(ltc_format),
               "size": ltc_size, "tables": dict(zip(ltc_names, LTC_TABLE_KINDS)),
               "axes": LTC_AXES, "brdf": "GGX, height-correlated Smith, cosine included, F = 1",
               "specular": "LTC form factor x (F0 t2.x + (F90 - F0) t2.y)"}] if ltc else [])
        + ([dict(multitap_record, container=format)] if multitap else []),
    }
    write_bytes(os.path.join(out_dir, "manifest.json"),
                (json.dumps(manifest, indent=2, default=_json_default) + "\n").encode())
    return manifest


def _bake_target(inputs, out_dir, name, *, size, levels, samples, source_size, clamp,
                 irradiance_size, bands, window, strength, sanitize, input_space, output_space,
                 rotate, up, mirror, progress, cube_format, supercompress, lobe, into=None,
                 gltf_convention=None, input_transfer=None):
    """bake --target: one environment into the engine's files and manifest.json (gltf: one
    glTF, the manifest inside its light)."""
    from . import gltf_target, targets
    from ..io.files import input_stem
    target = targets.target_for(name, gltf_convention)
    if len(inputs) != 1:
        raise UsageError(f"--target {name} bakes one environment, not {len(inputs)}; run one "
                         "bake per input")
    if lobe != "ggx":
        raise UsageError(f"--target {name}: engines read GGX chains, not --lobe {lobe}")
    if bands != 3:
        raise UsageError(f"--target {name}: engines read 3 SH bands, not --bands {bands}")
    if supercompress and name != "bevy":
        raise UsageError("--supercompress: only the bevy target writes KTX2")
    if name == "filament" and cube_format not in (None, "r11g11b10f", "rgba32f"):
        raise UsageError(f"--pixel-format {cube_format}: Filament's KTX1 loader reads r11g11b10f "
                         "(the default) or rgba32f (written as RGB32F)")
    if name == "filament" and cube_format == "rgba32f":
        cube_format = "rgb32f"
    if name == "gltf" and cube_format is not None:
        raise UsageError(f"--pixel-format {cube_format}: a glTF light's faces are RGBD PNGs; "
                         "leave --pixel-format out")
    if name == "playcanvas":
        _refuse_for_playcanvas(size, cube_format, window, strength, irradiance_size)
    if name == "cesium" and cube_format not in (None, "rgba16f", "rgba32f"):
        raise UsageError(f"--pixel-format {cube_format}: Cesium's KTX2 loader reads uncompressed "
                         "rgba16f (the default) or rgba32f")
    path = os.fspath(inputs[0])
    stem = input_stem(path)
    levels = targets.levels_for(target, size, levels)
    roughness = targets.roughness_for(target, size, levels)
    if name == "gltf":
        gltf_target.check_output(out_dir)
        model = gltf_target.read_model(into)
        refuse_inputs(gltf_target.output_paths(out_dir, model, levels),
                      list(inputs) + ([into] if into is not None else []))
    else:
        names = targets.file_names(target, stem)
        refuse_inputs([os.path.join(out_dir, n) for n in names + ["manifest.json"]], inputs)
    env = load_environment(path, sanitize=sanitize, input_space=input_space,
                           working_space=output_space, rotate=rotate, up=up, mirror=mirror,
                           input_transfer=input_transfer,
                           working_size=largest_face(size, source_size))
    frame = np.asarray(target.frame, float)
    env.frame = frame @ env.frame
    source = _source_record(path, env)
    c = sh(env, bands=bands, window=window, strength=strength)
    callback = (lambda level, done, total: progress(path, level, done, total)) if progress else None
    if name == "playcanvas":
        os.makedirs(out_dir, exist_ok=True)
        records = targets.write_playcanvas(env, out_dir, stem, samples=samples,
                                           source_size=source_size, clamp=clamp, progress=callback)
        manifest = _target_manifest(name, target, levels, frame, rotate, up, mirror,
                                    output_space, source, path, c, bands, records, roughness)
        _write_manifest(out_dir, manifest)
        return manifest
    chain = prefilter(env, size=size, levels=levels, samples=samples, source_size=source_size,
                      clamp=clamp, progress=callback, roughness=roughness)
    irradiance_cube = (irradiance(size=irradiance_size, coefficients=c) if name == "bevy" else None)
    del env
    if name == "gltf":
        records = [gltf_target.record(out_dir, model, chain, target.convention, into)]
    else:
        os.makedirs(out_dir, exist_ok=True)
        records = targets.write_target_files(target, out_dir, stem, chain, irradiance_cube,
                                             c.irradiance, chain[0], cube_format,
                                             "zstd" if supercompress is None else supercompress,
                                             source=path, window=c.window)
    for record in records:
        if record["kind"] == "irradiance":
            record.update(method="sh", bands=bands, window=c.window)
    manifest = _target_manifest(name, target, levels, frame, rotate, up, mirror, output_space,
                                source, path, c, bands, records, roughness)
    if name == "gltf":      # the manifest goes inside the light (gltf_target.py)
        gltf_target.write(out_dir, model, stem, chain, c.irradiance, target.convention,
                          json.loads(json.dumps(manifest, default=_json_default)))
    else:
        _write_manifest(out_dir, manifest)
    return manifest


def _refuse_for_playcanvas(size, cube_format, window, strength, irradiance_size):
    fixed = [("--size", size != SPECULAR_SIZE), ("--pixel-format", cube_format is not None),
             ("--irradiance-size", irradiance_size != IRRADIANCE_SIZE)]
    for name, given in fixed:
        if given:
            raise UsageError(f"{name} does not go with --target playcanvas: its envAtlas is one "
                             "512 x 512 RGBP PNG whose rects PlayCanvas's shaders fix")
    if window != "auto" or strength is not None:
        raise UsageError("--window/--strength do not go with --target playcanvas: the envAtlas's "
                         "ambient rect holds exact E/pi, not SH")


def _target_manifest(name, target, levels, frame, rotate, up, mirror, output_space, source, path,
                     c, bands, records, roughness):
    """The manifest of a target bake (written last, by the caller)."""
    for record in records:
        if record["kind"] in ("specular", "babylon_env", "gltf_light", "playcanvas_atlas"):
            record["roughness_per_level"] = roughness
            record["alpha_per_level"] = [r * r for r in roughness]
    colour_space = colour.canonical_name(output_space)
    manifest = {
        "envbake": __version__,
        "target": {"name": name, **({"convention": target.convention} if target.convention else {}),
                   "frame": frame.tolist(),
                   "frame_meaning": "engine direction = frame @ envbake world direction",
                   "roughness_mapping": target.mapping, "levels": levels},
        "conventions": dict(CONVENTIONS, frame=frames.describe(rotate, up, mirror),
                            world=target.world or f"{name}'s: engine direction = target.frame @ "
                                  "envbake's (right-handed, +Y up) direction; cube faces as below, in it",
                            specular=f"level l of {levels}: {target.mapping}; n = v = r; GGX "
                                     "D(h) (r.l) weighted mean of the radiance"),
        "colour_space": colour_space + (" (linear)" if colour_space == colour.DEFAULT else ""),
        "sources": [source],
        "array_order": [path],
        "outputs": [{"file": None, "kind": "sh", "container": "none", "bands": bands,
                     "window": c.window,
                     "coefficients": [{"radiance": c.radiance.tolist(),
                                       "irradiance": c.irradiance.tolist()}],
                     "note": "in the engine's frame; " + ("not in the engine's files (its ambient "
                                                          "is a map)" if name == "playcanvas" else
                                                          "carried in the engine's files")}] + records,
    }
    return manifest


def _write_manifest(out_dir, manifest):
    write_bytes(os.path.join(out_dir, "manifest.json"),
                (json.dumps(manifest, indent=2, default=_json_default) + "\n").encode())


def _multitap_name(taps, levels, lobe, ext):
    """multitap<K><ext>, after checking that envbake has a table for this chain."""
    if not taps:
        return None
    from ..lighting.multitap import table_for
    table_for(levels, taps, lobe, f"--multitap {taps}")
    return f"multitap{taps}{ext}"


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def bake_each(inputs, out_dir, jobs=None, done=None, **options):
    """`bake --each`: every input into its own folder out_dir/<input's stem>/, byte for byte
    what `bake(input, out_dir/<stem>)` writes, in one process and `jobs` inputs at a time
    (threads; default the worker-thread count). An input that fails (a bad file, a failed
    write) does not stop the others. done(input) is
    called as each one finishes. Returns [(input, folder, error or None)] in the order given."""
    from concurrent.futures import ThreadPoolExecutor
    from .. import threads
    from ..errors import EnvbakeError
    from ..io.files import input_stem
    inputs = [os.fspath(p) for p in inputs]
    folders = [os.path.join(out_dir, input_stem(p)) for p in inputs]
    seen = {}
    for path, folder in zip(inputs, folders):
        if folder in seen:
            raise UsageError(f"--each: {seen[folder]} and {path} would both bake into {folder}; "
                             "rename one, or bake them separately")
        seen[folder] = path

    def one(path, folder):
        try:
            bake([path], folder, **options)
            error = None
        except (EnvbakeError, OSError) as exc:
            error = exc
        if done:
            done(path)
        return path, folder, error

    os.makedirs(out_dir, exist_ok=True)
    jobs = max(1, min(len(inputs), jobs or threads.count()))
    if jobs == 1:
        return [one(p, f) for p, f in zip(inputs, folders)]
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="envbake-each") as pool:
        return list(pool.map(one, inputs, folders))
