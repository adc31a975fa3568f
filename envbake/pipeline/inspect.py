"""What `envbake info` reports about a file: container, layout, format, levels, statistics."""
import os

import numpy as np

from ..errors import InputError
from ..io import dds, images, ktx1, ktx2, layouts
from .inputs import ENGINE_CUBES, extension, read_raw


def statistics(arr):
    """Per-channel min/max/mean over finite values, and NaN/Inf/negative counts."""
    flat = arr.reshape(-1, arr.shape[-1]).astype(np.float64)
    finite = np.isfinite(flat)
    channels = []
    for c in range(flat.shape[1]):
        v = flat[finite[:, c], c]
        channels.append({
            "min": float(v.min()) if v.size else None,
            "max": float(v.max()) if v.size else None,
            "mean": float(v.mean()) if v.size else None,
        })
    return {"channels": channels, "nan": int(np.isnan(flat).sum()),
            "inf": int(np.isinf(flat).sum()), "negative": int((flat < 0).sum())}


def inspect_file(path):
    """What `envbake info` reports about one file, as a dict."""
    path = os.fspath(path)
    info = {"file": path}
    if extension(path) in (".dds", ".ktx2") and "{face}" not in path:
        is_dds = extension(path) == ".dds"
        d = (dds.read_dds if is_dds else ktx2.read_ktx2)(path)
        info.update(container=extension(path)[1:], format=d.format,
                    layout="cube" if d.cube else "2d", width=d.width, height=d.height,
                    levels=len(d.level_sizes), level_sizes=[[w, h] for h, w in d.level_sizes])
        if is_dds:
            info.update(header="legacy" if d.legacy_header else "dx10", array_size=d.array_size)
        else:
            info.update(array_size=max(1, d.layers), layer_count=d.layers,
                        faces=6 if d.cube else 1, key_values=d.key_values)
        info["decoded"] = bool(d.levels)
        if d.levels:
            info.update(statistics(d.levels[0]))
        if not d.cube and info["array_size"] == 1:
            try:
                info["environment_layout"] = layouts.detect_layout(d.width, d.height, path)
            except InputError:
                pass
        return info
    if extension(path) in ENGINE_CUBES:
        if extension(path) == ".ktx":
            k = ktx1.read_ktx1(path)
            levels = k.levels
            info.update(format=k.format, key_values=k.key_values)
        else:
            levels = ENGINE_CUBES[extension(path)](path)
            info.update(format="rgbd png")
        info.update(container=extension(path)[1:], layout="cube", width=levels[0].shape[1],
                    height=levels[0].shape[1], levels=len(levels),
                    level_sizes=[[lv.shape[1]] * 2 for lv in levels])
        info.update(statistics(levels[0]))
        return info
    if "{face}" in path:
        kind, pixels, layout, *_ = read_raw(path)
        info.update(container="faces", format="float", layout=layout, width=pixels.shape[2],
                    height=pixels.shape[1], levels=1)
        info.update(statistics(pixels))
        return info
    img = images.read_image(path, all_levels=True)
    top = img.pixels
    info.update(container=img.format, format=img.pixel_type, channels=list(img.channels),
                width=top.shape[1], height=top.shape[0], parts=len(img.mips),
                levels=len(img.mips[0]),
                level_sizes=[[lv.shape[1], lv.shape[0]] for lv in img.mips[0]])
    if img.envmap == "cube":
        info["layout"] = "exr-cube"
        if isinstance(img.attributes.get("envbake:levels"), int):
            info["roughness_levels"] = img.attributes["envbake:levels"]
    elif img.envmap == "latlong":
        info["layout"] = "exr-latlong"
    else:
        try:
            info["layout"] = layouts.detect_layout(top.shape[1], top.shape[0], path)
        except InputError:
            info["layout"] = "image"
    info.update(statistics(np.concatenate([m[0].reshape(-1, top.shape[-1]) for m in img.mips])))
    envbake_attrs = {k: v for k, v in img.attributes.items() if k.startswith("envbake:")}
    if envbake_attrs:
        info["envbake"] = {k: (list(v) if isinstance(v, tuple) else v)
                           for k, v in envbake_attrs.items()}
    return info
