"""BRDF terms (scalar @njit), named as in Filament's and Karis' notes.

alpha is always perceptual roughness squared (the glTF / UE4 convention).
"""
import math

from numba import njit

from ..config import NJIT


@njit(**NJIT)
def d_ggx(NoH, alpha):
    """GGX / Trowbridge-Reitz normal distribution: a^2 / (pi ((NoH^2 (a^2 - 1) + 1)^2))."""
    a2 = alpha * alpha
    f = NoH * NoH * (a2 - 1.0) + 1.0
    return a2 / (math.pi * f * f)


@njit(**NJIT)
def smith_correlated_term(NoX, a2):
    """sqrt(NoX^2 (1 - a^2) + a^2), one direction's part of the height-correlated Smith V."""
    return math.sqrt(NoX * NoX * (1.0 - a2) + a2)


@njit(**NJIT)
def v_smith_ggx_correlated(NoV, NoL, alpha):
    """Height-correlated Smith visibility V = G / (4 NoV NoL) (Heitz 2014, eq. 99):
    0.5 / (NoL sqrt(NoV^2 (1 - a^2) + a^2) + NoV sqrt(NoL^2 (1 - a^2) + a^2))."""
    a2 = alpha * alpha
    return 0.5 / (NoL * smith_correlated_term(NoV, a2) + NoV * smith_correlated_term(NoL, a2))


@njit(**NJIT)
def fresnel_schlick_weight(VoH):
    """Fc = (1 - VoH)^5, so that F = F0 (1 - Fc) + Fc."""
    x = 1.0 - VoH
    x2 = x * x
    return x2 * x2 * x


@njit(**NJIT)
def d_charlie(NoH, alpha):
    """Charlie sheen distribution (Estevez & Kulla 2017): (2 + 1/a) sin(theta)^(1/a) / (2 pi)."""
    inv_alpha = 1.0 / alpha
    sin2h = max(1.0 - NoH * NoH, 0.0)
    return (2.0 + inv_alpha) * sin2h ** (0.5 * inv_alpha) / (2.0 * math.pi)


@njit(**NJIT)
def v_neubelt(NoV, NoL):
    """Neubelt & Pettineo 2013 cloth visibility: 1 / (4 (NoL + NoV - NoL NoV))."""
    return 1.0 / (4.0 * (NoL + NoV - NoL * NoV))


@njit(**NJIT)
def smith_lambda(NoX, alpha):
    """Lambda of GGX: (-1 + sqrt(1 + alpha^2 tan^2 theta)) / 2."""
    if NoX >= 1.0:
        return 0.0
    t2 = (1.0 - NoX * NoX) / (NoX * NoX)
    return 0.5 * (-1.0 + math.sqrt(1.0 + alpha * alpha * t2))
