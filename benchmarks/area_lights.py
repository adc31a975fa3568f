"""Shaped and textured area lights against brute force, and what they cost.
`python benchmarks/area_lights.py [--output FILE] [--count N] [--grid G]` (docs/area-lights.md
quotes its tables).

Accuracy (tests/area_cases.py: 200 random lights per shape, n = +Z; tests/naive.py: the GGX
integral over the shape by the visible-normal warp on a G x G lattice, sharing no code with
envbake): error = |value - reference| / the directional albedo, mean per roughness band.
- disks (some ellipses), spheres, tubes: the LTC of the shape against the LTC polygon
  integral (the same tables, polygon.ltc_terms) of a 64-gon of the same area (a sphere: its
  cap's rim), or of the rectangle a tube shows the shading point; the reference integrates the
  shape itself (a tube: its side, ends dark).
- Lambert: disks and spheres against Gauss-Legendre cubature and Snyder's closed form
  (max relative error); tubes and textured quads against the midpoint rule over the light.
- textured quads: 200 rectangles (sides in the texture's ratio) x three textures (a smooth
  gradient, a photograph: a crop of a @pmndrs/assets HDRI tone-mapped, fine 3 x 5 text), the
  error as % of the (untextured) albedo beside the untextured LTC's on the same lights.
Cost: per call of the Python API (numba, after compilation), the first call's compilation in
a fresh process with an empty cache, the light-texture chain of 512^2, 2048^2 and 4096^2
images (wall time and peak memory, each in a fresh process).
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "tests"))

import area_cases  # noqa: E402
import naive  # noqa: E402

N = np.array([0.0, 0.0, 1.0])
HEMISPHERE = np.array([[1e5, 1e5, 1], [-1e5, 1e5, 1], [-1e5, -1e5, 1], [1e5, -1e5, 1]], float)
TEXTURE_SIZE = 128


def albedo(r, NoV, grid, cache={}):
    key = (r, NoV, grid)
    if key not in cache:
        cache[key] = naive.polygon_ggx(N, area_cases.view(NoV), r * r, HEMISPHERE, grid=grid)
    return cache[key]


def shape_rows(kind, tables, count, grid):
    """[(roughness, shape's error, polygon's error)] as fractions of the albedo."""
    import envbake
    from envbake.lighting.polygon import ltc_terms
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in tables)
    hits = {"disk": lambda s: (lambda d: naive.ray_hits_ellipse(d, *s)),
            "sphere": lambda s: (lambda d: naive.ray_hits_sphere(d, *s)),
            "tube": lambda s: (lambda d: naive.ray_hits_tube_side(d, *s))}[kind]
    shade = {"disk": envbake.ltc_disk_shade, "sphere": envbake.ltc_sphere_shade,
             "tube": envbake.ltc_line_shade}[kind]
    rows = []
    for r, NoV, shape in area_cases.shape_cases(kind, count):
        v = area_cases.view(NoV)
        ref = naive.shape_ggx(N, v, r * r, hits(shape), grid=grid)
        got = float(shade(tables, N, v, r, *shape))
        ff, magnitude, _ = ltc_terms(t1, t2, N, v, np.zeros(3), r, area_cases.polygon_of(kind, shape))
        a = albedo(r, NoV, grid)
        rows.append((r, abs(got - ref) / a, abs(ff * magnitude - ref) / a))
    return rows


def lambert_rows(count):
    """{kind: max relative error} of the Lambert counterparts against their references."""
    import envbake
    out = {}
    worst = 0.0
    for r, NoV, (c, u, v) in area_cases.shape_cases("disk", count):
        ref = naive.disk_lambert(N, c, u, v)
        worst = max(worst, abs(envbake.disk_irradiance(N, c, u, v) - ref) / max(ref, 1e-3))
    out["disk (Gauss-Legendre cubature)"] = worst
    worst = 0.0
    for r, NoV, (c, radius) in area_cases.shape_cases("sphere", count):
        ref = naive.sphere_lambert_snyder(N, c, radius)
        worst = max(worst, abs(envbake.sphere_irradiance(N, c, radius) - ref) / max(ref, 1e-3))
    out["sphere (Snyder's closed form)"] = worst
    errors = []
    for r, NoV, (p0, p1, radius) in area_cases.shape_cases("tube", count):
        ref = tube_lambert(p0, p1, radius)
        if ref > 1e-4:
            errors.append(abs(envbake.line_irradiance(N, p0, p1, radius) - ref) / ref)
    out["tube (midpoint rule over its side), mean"] = float(np.mean(errors))
    return out


def tube_lambert(p0, p1, radius, along=400, around=200):
    """E/pi of a tube's side seen from the origin by the midpoint rule over it (the part facing
    the origin and above the horizon)."""
    w = (p1 - p0) / np.linalg.norm(p1 - p0)
    e = np.cross(w, [1.0, 0, 0] if abs(w[0]) < 0.9 else [0, 1.0, 0])
    e /= np.linalg.norm(e)
    f = np.cross(w, e)
    length = np.linalg.norm(p1 - p0)
    s = (np.arange(along) + 0.5) / along * length
    phi = (np.arange(around) + 0.5) / around * 2 * math.pi
    S, PHI = np.meshgrid(s, phi)
    m = np.cos(PHI)[..., None] * e + np.sin(PHI)[..., None] * f
    P = p0 + S[..., None] * w + radius * m
    r2 = (P * P).sum(-1)
    facing = np.maximum(-(P * m).sum(-1), 0)
    cos_n = np.maximum(P @ N, 0)
    cell = length / along * 2 * math.pi * radius / around
    return float((cos_n * facing / (math.pi * r2 * r2)).sum() * cell)


def textures(hdri):
    size = TEXTURE_SIZE
    return {"gradient": area_cases.gradient(size, size),
            "photograph": area_cases.photograph(hdri, size, size),
            "fine text": area_cases.fine_text(size, size)}


def ltc_model(tables, NoV, r, quad, texture):
    """RGB: the LTC's own distribution times the texture integrated over the quad (the
    midpoint rule in the LTC's space, finer where the distribution is narrow): what a textured
    LTC would give with the texture integrated exactly instead of fetched once."""
    from envbake.lighting.ellipse import ltc_basis
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in tables)
    R, magnitude, _ = ltc_basis(t1, t2, N, area_cases.view(NoV), r)
    local = quad @ R.T
    nl = np.cross(local[1] - local[0], local[3] - local[0])
    area = np.linalg.norm(nl)
    nl /= area
    h = abs(nl @ local[0]) / math.sqrt(area) * texture.shape[0]
    sub = int(np.clip(math.ceil(4 / max(h, 1e-3)), 2, 12))
    n = texture.shape[0] * sub
    u = (np.arange(n) + 0.5) / n
    U, V = [a.ravel() for a in np.meshgrid(u, u)]
    P = local[0] + U[:, None] * (local[1] - local[0]) + V[:, None] * (local[3] - local[0])
    d = np.linalg.norm(P, axis=1)
    weight = np.maximum(P[:, 2], 0) / d * np.abs(P @ nl) / (math.pi * d ** 3) * area / U.size
    return magnitude * (weight[:, None] * naive.bilinear_texture(texture, U, V)).sum(0)


def textured_rows(tables, texs, count, grid):
    """{texture: [(roughness, textured error, untextured error, the LTC model's error)]}
    (fractions of the albedo; the model's on every fourth light), and [Lambert's textured
    relative error]."""
    import envbake
    chains = {name: envbake.light_texture(t) for name, t in texs.items()}
    out = {name: [] for name in texs}
    lambert = []
    for k, (r, NoV, quad) in enumerate(area_cases.quad_cases(count)):
        v = area_cases.view(NoV)
        a = albedo(r, NoV, grid)
        plain = naive.polygon_ggx(N, v, r * r, quad, grid=grid)
        untextured = abs(float(envbake.ltc_shade(tables, N, v, r, quad)) - plain) / a
        for name, tex in texs.items():
            ref = naive.textured_quad_ggx(N, v, r * r, quad, tex, grid=grid)
            got = envbake.ltc_textured_shade(tables, chains[name], N, v, r, quad)
            model = (float(np.abs(ltc_model(tables, NoV, r, quad, tex) - ref).mean()) / a
                     if k % 4 == 0 else None)
            out[name].append((r, float(np.abs(got - ref).mean()) / a, untextured, model))
            if name == "photograph":
                ref = naive.textured_quad_lambert(N, quad, tex, sub=2)
                if ref.mean() > 1e-4:
                    got = envbake.textured_irradiance(chains[name], N, quad)
                    lambert.append(float(np.abs(got - ref).mean() / ref.mean()))
    return out, lambert


# --------------------------------------------------------------------------- cost

_CALLS = """
import time, numpy as np, envbake
tables = (np.load({t1!r}), np.load({t2!r}))
n, v = np.array([0, 0, 1.0]), np.array([0.6, 0, 0.8])
quad = np.array([[-1, -0.5, 2], [1, -0.5, 2], [1, 0.5, 2], [-1, 0.5, 2.0]])
chain = envbake.light_texture(np.random.default_rng(0).uniform(0, 1, (64, 64, 3)))
calls = {{"ltc_shade (quad)": lambda: envbake.ltc_shade(tables, n, v, 0.5, quad),
         "ltc_disk_shade": lambda: envbake.ltc_disk_shade(tables, n, v, 0.5, [0, 0, 2], [0.5, 0, 0], [0, 0.5, 0]),
         "ltc_sphere_shade": lambda: envbake.ltc_sphere_shade(tables, n, v, 0.5, [0, 0, 2], 0.5),
         "ltc_line_shade": lambda: envbake.ltc_line_shade(tables, n, v, 0.5, [-1, 0, 2], [1, 0, 2], 0.05),
         "ltc_textured_shade": lambda: envbake.ltc_textured_shade(tables, chain, n, v, 0.5, quad)}}
for name, f in calls.items():
    t0 = time.perf_counter(); f(); first = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(2000):
        f()
    print(f"{{name}}\\t{{first:.3f}}\\t{{(time.perf_counter() - t0) / 2000 * 1e6:.1f}}")
"""

_CHAIN = """
import resource, time, numpy as np, envbake
img = np.random.default_rng(0).uniform(0, 1, ({n}, {n}, 3)).astype(np.float32)
t0 = time.perf_counter(); chain = envbake.light_texture(img); wall = time.perf_counter() - t0
print(f"{{wall:.2f}}\\t{{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f}}")
"""


def cost(tables):
    """(rows of per-call costs [(name, first call s, per call us)], [(size, s, MiB)])."""
    with tempfile.TemporaryDirectory() as tmp:
        paths = [os.path.join(tmp, f"t{k}.npy") for k in (1, 2)]
        for p, t in zip(paths, tables):
            np.save(p, t)
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba"))
        out = subprocess.run([sys.executable, "-c", _CALLS.format(t1=paths[0], t2=paths[1])],
                             capture_output=True, text=True, env=env, check=True).stdout
        calls = [line.split("\t") for line in out.strip().splitlines()]
        chains = []
        for n in (512, 2048, 4096):
            out = subprocess.run([sys.executable, "-c", _CHAIN.format(n=n)], capture_output=True,
                                 text=True, env=env, check=True).stdout
            chains.append((n, *out.split()))
    return calls, chains


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=None, help="write the tables here (markdown)")
    parser.add_argument("--count", type=int, default=area_cases.COUNT)
    parser.add_argument("--grid", type=int, default=512, help="the reference's lattice side")
    parser.add_argument("--ltc", default=None, help="LTC tables to use (default: fit them)")
    args = parser.parse_args()
    import envbake
    sys.path.insert(0, os.path.join(REPO, "tests"))
    from clients import decode_hdris, node_modules
    hdri = decode_hdris(os.path.join(node_modules(), "@pmndrs", "assets"),
                        os.path.join(tempfile.gettempdir(), "envbake-hdri"))["city"]
    start = time.time()
    if args.ltc:
        from envbake.pipeline.inputs import read_ltc_tables
        tables = read_ltc_tables(args.ltc)
    else:
        tables = envbake.ltc_tables(64)
    lines = [f"`python benchmarks/area_lights.py --count {args.count} --grid {args.grid}` "
             f"(references on {args.grid}^2 visible-normal samples)", ""]
    lines += ["| light | roughness | cases | LTC of the shape | LTC of its polygon |",
              "|---|---|---:|---:|---:|"]
    for kind, polygon in (("disk", "64-gon"), ("sphere", "64-gon of the cap's rim"),
                          ("tube", "rectangle it shows")):
        rows = shape_rows(kind, tables, args.count, args.grid)
        shape = area_cases.band_means([(r, e) for r, e, _ in rows])
        poly = area_cases.band_means([(r, p) for r, _, p in rows])
        for band in shape:
            lines.append(f"| {kind} | {band} | {shape[band][1]} | {100 * shape[band][0]:.3f}% | "
                         f"{100 * poly[band][0]:.3f}% ({polygon}) |")
        lines.append(f"| {kind} | all | {len(rows)} | {100 * np.mean([e for _, e, _ in rows]):.3f}% | "
                     f"{100 * np.mean([p for _, _, p in rows]):.3f}% |")
        print(f"{kind} done ({time.time() - start:.0f} s)", file=sys.stderr)
    lines += ["", "| Lambert | max relative error |", "|---|---:|"]
    lines += [f"| {k} | {v:.2e} |" for k, v in lambert_rows(args.count).items()]
    texs = textures(hdri)
    rows, lambert = textured_rows(tables, texs, args.count, args.grid)
    lines += ["", f"Textured quads ({TEXTURE_SIZE}^2 textures; error as % of the albedo, mean):", "",
              "| texture | roughness | cases | textured LTC | untextured LTC | ratio | "
              "the LTC's distribution x the texture, integrated (every 4th light) |",
              "|---|---|---:|---:|---:|---:|---:|"]
    for name, r in rows.items():
        tex = area_cases.band_means([(a, b) for a, b, _, _ in r])
        plain = area_cases.band_means([(a, c) for a, _, c, _ in r])
        model = area_cases.band_means([(a, m) for a, _, _, m in r if m is not None])
        for band in tex:
            lines.append(f"| {name} | {band} | {tex[band][1]} | {100 * tex[band][0]:.3f}% | "
                         f"{100 * plain[band][0]:.3f}% | {tex[band][0] / plain[band][0]:.2f} | "
                         f"{100 * model[band][0]:.3f}% |")
    lines += ["", f"textured_irradiance (photograph) against the midpoint rule: mean relative "
              f"error {100 * np.mean(lambert):.2f}%, p95 {100 * np.percentile(lambert, 95):.2f}% "
              f"({len(lambert)} lights)"]
    print(f"textured done ({time.time() - start:.0f} s)", file=sys.stderr)
    calls, chains = cost(tables)
    lines += ["", "| call | first call (compiles, empty cache) | per call |", "|---|---:|---:|"]
    lines += [f"| {name} | {float(first):.2f} s | {float(per):.1f} us |" for name, first, per in calls]
    lines += ["", "| light texture | chain (whole process excluded) | peak memory (process) |",
              "|---|---:|---:|"]
    lines += [f"| {n}^2 | {wall} s | {mem} MiB |" for n, wall, mem in chains]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.output:
        with open(args.output, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
