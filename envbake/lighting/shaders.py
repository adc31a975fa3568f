"""GLSL / HLSL source that evaluates stored SH irradiance (E/pi) from a unit normal.

The basis is written out as straight-line code following the recurrences in sh.py, and each
coefficient is pre-multiplied by its normalisation (sqrt(2) K_lm), so the shader does one
multiply-add per coefficient.
"""
import math

from .harmonics import normalisation


def _basis_lines(bands):
    """Lines computing float y_k = Q_l^m(z) Re/Im (x + iy)^m (no K); returns (lines, factors)
    with factors[k] the constant that multiplies y_k."""
    K = normalisation(bands)
    lines, factor = [], {}
    for m in range(bands):
        if m == 1:
            lines += ["float c1 = n.x;", "float s1 = n.y;"]
        elif m > 1:
            lines += [f"float c{m} = c{m-1} * n.x - s{m-1} * n.y;",
                      f"float s{m} = c{m-1} * n.y + s{m-1} * n.x;"]
        qmm = math.prod(range(1, 2 * m, 2)) if m else 1
        for l in range(m, bands):
            if l == m:
                lines.append(f"float q{l}_{m} = {float(qmm)!r};")
            elif l == m + 1:
                lines.append(f"float q{l}_{m} = {float(2 * m + 1)!r} * n.z * q{m}_{m};")
            else:
                a = (2 * l - 1) / (l - m)
                b = (l + m - 1) / (l - m)
                lines.append(f"float q{l}_{m} = {a!r} * n.z * q{l-1}_{m} - {b!r} * q{l-2}_{m};")
            base = l * l + l
            if m == 0:
                lines.append(f"float y{base} = q{l}_0;")
                factor[base] = float(K[l, 0])
            else:
                lines.append(f"float y{base + m} = q{l}_{m} * c{m};")
                lines.append(f"float y{base - m} = q{l}_{m} * s{m};")
                factor[base + m] = factor[base - m] = math.sqrt(2.0) * float(K[l, m])
    return lines, factor


def irradiance_function(coefficients, language="glsl", name="envbakeIrradiance"):
    """Source of `vec3 name(vec3 n)` (GLSL) / `float3 name(float3 n)` (HLSL) returning E/pi."""
    bands = int(round(math.sqrt(len(coefficients))))
    vec = "vec3" if language == "glsl" else "float3"
    lines, factor = _basis_lines(bands)
    terms = []
    for k in range(bands * bands):
        c = [float(v) * factor[k] for v in coefficients[k]]
        terms.append(f"{vec}({c[0]!r}, {c[1]!r}, {c[2]!r}) * y{k}")
    body = "\n".join("    " + ln for ln in lines)
    total = "\n        + ".join(terms)
    return (f"// envbake: irradiance E/pi (outgoing radiance of a white Lambertian surface) from\n"
            f"// {bands} SH bands; n is a unit world-space normal (right-handed, +Y up).\n"
            f"{vec} {name}({vec} n)\n{{\n{body}\n    return max({vec}(0.0, 0.0, 0.0),\n"
            f"        {total});\n}}\n")
