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
from .options import BakeOptions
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


def bake(inputs, out_dir, options=None, progress=None, **keywords):
    """Bake inputs into out_dir: sh.json, irradiance.<ext>, specular.<ext>, brdf_lut.<ext>,
    manifest.json; with options.target ('babylon', 'filament', 'bevy', 'cesium', 'playcanvas')
    the engine's own files instead (pipeline/targets.py); with target 'gltf' out_dir is the
    .glb/.gltf written (into a copy of the model `into`, as gltf_convention 'babylon' or 'spec'
    reads it: gltf_target.py). `options` is a BakeOptions (pipeline/options.py; None: the
    defaults) and `keywords` replace its fields (`bake(IN, OUT, size=128)`); pixel_format None:
    rgba16f, or the target's own. Returns the manifest as a dict, which records the options.
    progress(label, level, done, total)."""
    o = BakeOptions.of(options, **keywords)
    if o.target != "gltf" and (o.into is not None or o.gltf_convention is not None):
        raise UsageError(f"{'--into' if o.into is not None else '--gltf-convention'} goes with "
                         "--target gltf")
    if o.method == "fast":
        from ..lighting.fastfilter import check_chain
        if o.target is not None:
            raise UsageError(f"--method fast does not go with --target {o.target}: the engine's roughness "
                             "mapping is not the one the fast filter's taps hold; use --method accurate")
        if o.container == "exr":
            raise UsageError("--method fast makes the GPU's cube lattice (DDS, KTX2), not OpenEXR's: "
                             "use --container dds or ktx2, or --method accurate")
        check_chain(o.size, default_levels(o.size) if o.levels is None else o.levels)
    if o.target is not None:
        for name, given in (("--container", o.container != "dds"), ("--ltc", o.ltc), ("--multitap", o.multitap),
                            ("--multiscatter", o.multiscatter), ("--cloth", o.cloth),
                            ("--irradiance-method exact", o.irradiance_method != "sh")):
            if given:
                raise UsageError(f"{name} does not go with --target {o.target}: the target fixes the "
                                 "files the engine reads; bake the rest without --target")
        return _bake_target(inputs, out_dir, o, progress)
    if o.supercompress and o.container != "ktx2":
        raise UsageError(f"--supercompress {o.supercompress}: only KTX2 is supercompressed; "
                         "add --container ktx2")
    if o.container not in ("dds", "ktx2", "exr"):
        raise UsageError(f"--container {o.container!r}: bake writes dds, ktx2 or exr")
    pixel_format = o.pixel_format or "rgba16f"
    if o.container == "exr" and pixel_format not in ("rgba16f", "rgba32f"):
        raise UsageError(f"--pixel-format {pixel_format}: OpenEXR holds rgba16f (half) or rgba32f "
                         "(float); use --container dds or ktx2 for GPU formats")
    if not inputs:
        raise UsageError("bake needs at least one input")
    levels = default_levels(o.size) if o.levels is None else o.levels
    multitap_name = _multitap_name(o.multitap, levels, o.lobe, f".{o.container}")
    chain_attributes, level_records = chain_description(levels, o.lobe, o.phong_exponents, o.size)
    ext = f".{o.container}"
    lut_name = "brdf_lut" + ext
    lattice = "exr" if o.container == "exr" else "gl"
    ltc_names = [os.path.basename(p) for p in ltc_paths("ltc" + ext)] if o.ltc else []
    refuse_inputs([os.path.join(out_dir, name) for name in
                   ("sh.json", "irradiance" + ext, "specular" + ext, lut_name, "manifest.json",
                    *ltc_names, *([multitap_name] if o.multitap else []))], inputs)
    sources, coefficients, irradiance_cubes, specular_cubes, source_sizes = [], [], [], [], []
    for path in inputs:
        path = os.fspath(path)
        env = load_environment(path, **o.environment(),
                               working_size=largest_face(o.size, o.source_size))
        sources.append(_source_record(path, env))
        source_sizes.append(o.source_size or default_source_size(env, o.size))
        c = sh(env, bands=o.bands, window=o.window, strength=o.strength)
        coefficients.append(c)
        if o.irradiance_method == "sh":
            irradiance_cubes.append([irradiance(size=o.irradiance_size, coefficients=c, lattice=lattice)])
        else:
            irradiance_cubes.append([irradiance(env, size=o.irradiance_size, method=o.irradiance_method,
                                                lattice=lattice)])
        callback = (lambda level, done, total, p=path: progress(p, level, done, total)) if progress else None
        specular_cubes.append(prefilter(env, size=o.size, levels=levels, samples=o.samples,
                                        source_size=o.source_size, clamp=o.clamp, progress=callback,
                                        lattice=lattice, lobe=o.lobe, phong_exponents=o.phong_exponents,
                                        method=o.method))
        del env
    lut = brdf_lut(size=o.lut_size, samples=o.lut_samples, multiscatter=o.multiscatter, cloth=o.cloth)

    colour_space = colour.canonical_name(o.output_space)
    sh_docs = [c.to_dict() for c in coefficients]
    os.makedirs(out_dir, exist_ok=True)        # only now: a bad input leaves no folder
    write_bytes(os.path.join(out_dir, "sh.json"), sh_json.encode_many(sh_docs).encode())

    common = {"envbake:version": __version__, "envbake:colour_space": colour_space}
    if not frames.is_identity(o.rotate, o.up, o.mirror):
        common["envbake:frame"] = frames.summary(o.rotate, o.up, o.mirror)
    parts = [{"envbake:source": p} for p in inputs]
    write_cube(os.path.join(out_dir, "irradiance" + ext), irradiance_cubes, pixel_format, o.dds_header,
               dict(common, **{"envbake:kind": "irradiance E/pi"}), parts, lattice, o.bc6h_quality,
               o.supercompress)
    write_cube(os.path.join(out_dir, "specular" + ext), specular_cubes, pixel_format, o.dds_header,
               dict(common, **chain_attributes), parts,
               lattice, o.bc6h_quality, o.supercompress)
    write_lut(os.path.join(out_dir, lut_name), lut, o.lut_format, o.dds_header, o.multiscatter)
    if o.ltc:
        write_ltc(os.path.join(out_dir, "ltc" + ext), ltc_tables(o.ltc_size), o.ltc_format)
    multitap_record = write_multitap(os.path.join(out_dir, multitap_name), o.multitap) if o.multitap else None

    pixel_format = exr_pixel_type(pixel_format) if o.container == "exr" else pixel_format
    lut_pixel = ("float" if o.container == "exr" else
                 o.lut_format if lut.shape[2] == 2 else o.lut_format.replace("rg", "rgba"))
    manifest = {
        "envbake": __version__,
        "conventions": dict(CONVENTIONS, frame=frames.describe(o.rotate, o.up, o.mirror)),
        "colour_space": colour_space + (" (linear)" if colour_space == colour.DEFAULT else ""),
        "sources": sources,
        "array_order": [s["path"] for s in sources],
        "outputs": [
            {"file": "sh.json", "kind": "sh", "container": "json", "bands": o.bands,
             "window_option": o.window if o.window != "auto" else "auto (weakest Hann window "
                              "with non-negative irradiance)",
             "window": [d["window"] for d in sh_docs] if len(sh_docs) > 1 else sh_docs[0]["window"],
             "coefficients": [{"radiance": d["radiance"], "irradiance": d["irradiance"]}
                              for d in sh_docs]},
            {"file": "irradiance" + ext, "kind": "irradiance", "container": o.container,
             "pixel_format": pixel_format, "face_size": o.irradiance_size, "cubes": len(inputs),
             "levels": [{"level": 0, "face_size": o.irradiance_size}],
             "method": o.irradiance_method, "stores": "E/pi",
             "window": sh_docs[0]["window"] if o.irradiance_method == "sh" else None,
             "colour_space": colour_space},
            {"file": "specular" + ext, "kind": "specular", "container": o.container,
             "pixel_format": pixel_format, "face_size": o.size, "cubes": len(inputs),
             "lobe": o.lobe, "levels": level_records, "method": o.method,
             "samples": None if o.method == "fast" else
             o.samples if o.samples is not None else DEFAULT_SAMPLES,
             "source_size": None if o.method == "fast" else
             source_sizes if len(source_sizes) > 1 else source_sizes[0],
             "clamp": o.clamp, "colour_space": colour_space},
            {"file": lut_name, "kind": "brdf_lut", "container": o.container, "pixel_format": lut_pixel,
             "size": o.lut_size, "samples": o.lut_samples if o.lut_samples is not None else LUT_SAMPLES,
             "channels": ("R = bias, G = scale + bias" if o.multiscatter else "R = scale, G = bias")
             + (", B = Charlie sheen DFG" if o.cloth else ""),
             "multiscatter": bool(o.multiscatter), "cloth": bool(o.cloth)},
        ] + ([{"file": ltc_names, "kind": "ltc", "container": o.container,
               "pixel_format": o.ltc_format if o.container != "exr" else exr_pixel_type(o.ltc_format),
               "size": o.ltc_size, "tables": dict(zip(ltc_names, LTC_TABLE_KINDS)),
               "axes": LTC_AXES, "brdf": "GGX, height-correlated Smith, cosine included, F = 1",
               "specular": "LTC form factor x (F0 t2.x + (F90 - F0) t2.y)"}] if o.ltc else [])
        + ([dict(multitap_record, container=o.container)] if o.multitap else []),
        "options": o.record(),
    }
    write_bytes(os.path.join(out_dir, "manifest.json"),
                (json.dumps(manifest, indent=2, default=_json_default) + "\n").encode())
    return manifest


def _bake_target(inputs, out_dir, o, progress=None):
    """bake --target (o.target, o a BakeOptions): one environment into the engine's files and
    manifest.json (gltf: one glTF, the manifest inside its light)."""
    name, cube_format = o.target, o.pixel_format
    from . import gltf_target, targets
    from ..io.files import input_stem
    target = targets.target_for(name, o.gltf_convention)
    if len(inputs) != 1:
        raise UsageError(f"--target {name} bakes one environment, not {len(inputs)}; run one "
                         "bake per input")
    if o.lobe != "ggx":
        raise UsageError(f"--target {name}: engines read GGX chains, not --lobe {o.lobe}")
    if o.bands != 3:
        raise UsageError(f"--target {name}: engines read 3 SH bands, not --bands {o.bands}")
    if o.supercompress and name != "bevy":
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
        _refuse_for_playcanvas(o.size, cube_format, o.window, o.strength, o.irradiance_size)
    if name == "cesium" and cube_format not in (None, "rgba16f", "rgba32f"):
        raise UsageError(f"--pixel-format {cube_format}: Cesium's KTX2 loader reads uncompressed "
                         "rgba16f (the default) or rgba32f")
    path = os.fspath(inputs[0])
    stem = input_stem(path)
    levels = targets.levels_for(target, o.size, o.levels)
    roughness = targets.roughness_for(target, o.size, levels)
    if name == "gltf":
        gltf_target.check_output(out_dir)
        model = gltf_target.read_model(o.into)
        refuse_inputs(gltf_target.output_paths(out_dir, model, levels),
                      list(inputs) + ([o.into] if o.into is not None else []))
    else:
        names = targets.file_names(target, stem)
        refuse_inputs([os.path.join(out_dir, n) for n in names + ["manifest.json"]], inputs)
    env = load_environment(path, **o.environment(),
                           working_size=largest_face(o.size, o.source_size))
    frame = np.asarray(target.frame, float)
    env.frame = frame @ env.frame
    source = _source_record(path, env)
    c = sh(env, bands=o.bands, window=o.window, strength=o.strength)
    callback = (lambda level, done, total: progress(path, level, done, total)) if progress else None
    if name == "playcanvas":
        os.makedirs(out_dir, exist_ok=True)
        records = targets.write_playcanvas(env, out_dir, stem, samples=o.samples,
                                           source_size=o.source_size, clamp=o.clamp,
                                           progress=callback)
        manifest = _target_manifest(o, target, levels, frame, source, path, c, records, roughness)
        _write_manifest(out_dir, manifest)
        return manifest
    chain = prefilter(env, size=o.size, levels=levels, samples=o.samples,
                      source_size=o.source_size, clamp=o.clamp, progress=callback,
                      roughness=roughness)
    irradiance_cube = (irradiance(size=o.irradiance_size, coefficients=c) if name == "bevy"
                       else None)
    del env
    if name == "gltf":
        records = [gltf_target.record(out_dir, model, chain, target.convention, o.into)]
    else:
        os.makedirs(out_dir, exist_ok=True)
        records = targets.write_target_files(target, out_dir, stem, chain, irradiance_cube,
                                             c.irradiance, chain[0], cube_format,
                                             "zstd" if o.supercompress is None else o.supercompress,
                                             source=path, window=c.window)
    for record in records:
        if record["kind"] == "irradiance":
            record.update(method="sh", bands=o.bands, window=c.window)
    manifest = _target_manifest(o, target, levels, frame, source, path, c, records, roughness)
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


def _target_manifest(o, target, levels, frame, source, path, c, records, roughness):
    """The manifest of a target bake (written last, by the caller)."""
    name, bands = o.target, o.bands
    for record in records:
        if record["kind"] in ("specular", "babylon_env", "gltf_light", "playcanvas_atlas"):
            record["roughness_per_level"] = roughness
            record["alpha_per_level"] = [r * r for r in roughness]
    colour_space = colour.canonical_name(o.output_space)
    manifest = {
        "envbake": __version__,
        "target": {"name": name, **({"convention": target.convention} if target.convention else {}),
                   "frame": frame.tolist(),
                   "frame_meaning": "engine direction = frame @ envbake world direction",
                   "roughness_mapping": target.mapping, "levels": levels},
        "conventions": dict(CONVENTIONS, frame=frames.describe(o.rotate, o.up, o.mirror),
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
        "options": o.record(),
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


def bake_each(inputs, out_dir, options=None, jobs=None, done=None, **keywords):
    """`bake --each`: every input into its own folder out_dir/<input's stem>/, byte for byte
    what `bake(input, out_dir/<stem>)` writes, in one process and `jobs` inputs at a time
    (threads; default the worker-thread count), with `options` (a BakeOptions) and `keywords`
    as bake takes them. An input that fails (a bad file, a failed write) does not stop the
    others. done(input) is
    called as each one finishes. Returns [(input, folder, error or None)] in the order given."""
    from concurrent.futures import ThreadPoolExecutor
    from .. import threads
    from ..errors import EnvbakeError
    from ..io.files import input_stem
    o = BakeOptions.of(options, **keywords)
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
            bake([path], folder, o)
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
