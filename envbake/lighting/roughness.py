"""Which perceptual roughness a specular mip level holds, under envbake's mapping and the ones
other bakers use. Level i of L, lod = i/(L-1):

    +---------------------------------------------------------------------------+
    |  envbake, glTF-IBL-Sampler:  r = lod                                      |
    |  Filament (cmgen):           r = 1 - sqrt(1 - lod)                        |
    |                              (lodToPerceptualRoughness, inverse of        |
    |                               lod = r (2 - r))                            |
    |  linear alpha:               alpha = lod, r = sqrt(lod)                   |
    |  cmft (Phong gloss):         n = 2^(glossScale g + glossBias), g = 1-lod, |
    |                              scale 10, bias 1; alpha^2 = 2 / (4 n + 2)    |
    +---------------------------------------------------------------------------+

cmft's lobe is Phong's (r.l)^n; near its peak (r.l)^n ~ exp(-2 n theta_h^2), the Blinn-Phong
lobe (n.h)^(4n), and Walter et al. 2007 match Blinn-Phong exponent m to alpha^2 = 2/(m + 2).
alpha = r^2 throughout.
"""
import math

MAPPINGS = {
    "envbake": "linear perceptual roughness, r = i/(L-1) (envbake, glTF-IBL-Sampler)",
    "filament": "Filament's lodToPerceptualRoughness, r = 1 - sqrt(1 - i/(L-1)) (cmgen)",
    "linear-alpha": "linear alpha, alpha = i/(L-1)",
    "cmft": "cmft's Phong gloss, n = 2^(10 (1 - i/(L-1)) + 1), alpha^2 = 2/(4n + 2)",
}
CMFT_GLOSS_SCALE = 10.0
CMFT_GLOSS_BIAS = 1.0


def level_roughness(mapping, level, levels):
    """Perceptual roughness of mip `level` of `levels` under `mapping` (a key of MAPPINGS)."""
    lod = level / (levels - 1) if levels > 1 else 0.0
    if mapping == "envbake":
        return lod
    if mapping == "filament":
        return 1.0 - math.sqrt(max(0.0, 1.0 - lod))
    if mapping == "linear-alpha":
        return math.sqrt(lod)
    if mapping == "cmft":
        power = 2.0 ** (CMFT_GLOSS_SCALE * (1.0 - lod) + CMFT_GLOSS_BIAS)
        return (2.0 / (4.0 * power + 2.0)) ** 0.25
    raise ValueError(f"unknown roughness mapping {mapping!r}; use one of {sorted(MAPPINGS)}")
