r"""Mobility limits of the empirical cone-index models, inverted from their own equations.

For Wismer–Luth, Brixius and VTI: the smallest numeric, and so the smallest cone index,
at which the model's net pull ratio reaches a required ratio ρ = P_req/W at some slip
0 < s ≤ s_max. The forward equations are those of :mod:`.cone_index_models`, called
here; this module holds only what inverts them (docs/cross-check.md, "Mobility limits of
the peers").

Why each limit is a threshold: every numeric is CI times a positive factor of the tire,
and each model's best net pull ratio over 0 < s ≤ s_max grows strictly with its numeric
N, so the cone indexes that reach ρ are [CI*, ∞) with CI* = N* / N(CI = 1 Pa). As N → ∞
the best ratio tends to a ceiling (:func:`wismer_luth_ceiling` and the others, the
forward equations at N = ∞), never reached: where ρ is at or above it, N* is NaN.

The 14.00-24 tire of Table 1 at W = 2600 kgf, δ = 7 cm, asked for a pull of 0.1 W at
up to 20 % slip (Brixius's peak lies beyond, at s* = 0.357, so his best is at s = 0.2):

>>> from terra.units import KGF, KGF_CM2
>>> b, d, load, delta, h = 0.367, 1.326, 2600 * KGF, 0.07, 0.3582
>>> cn = wismer_luth_minimum_numeric(0.1, 0.2)
>>> round(float(cn), 4), round(float(cim.wismer_luth_net_pull(cn, 0.2)), 12)
(8.0883, 0.1)
>>> round(float(wismer_luth_minimum_cone_index(0.1, 0.2, b, d, load) / KGF_CM2), 3)
4.321
>>> bn = brixius_minimum_numeric(0.1, 0.2)
>>> round(float(bn), 4), round(float(brixius_peak_slip(bn)), 4)
(5.986, 0.357)
>>> round(float(brixius_best_net_traction(bn, 0.2)), 12)
0.1
>>> round(float(vti_minimum_numeric(0.1, 0.2, b, d)), 4)
7.7726
>>> round(float(vti_minimum_cone_index(0.1, 0.2, b, d, load, delta, h) / KGF_CM2), 3)
3.6
"""

import numpy as np

from . import cone_index_models as cim
from ._solve import geometric_bracket, increasing_root

#: |best ratio − ρ| accepted at the root: a few roundings of ratios of order one.
RATIO_TOLERANCE = 1e-14


def _positive_root(fun, required_ratio, maximum_slip, ceiling):
    """N* > 0 with fun(N*) = 0 for every element where ρ < ceiling, else NaN.

    ``fun(N, s_max, ρ)`` returns (best ratio − ρ, its derivative), increasing in N and
    tending to −∞ as N → 0+. Each element is bracketed and solved on its own
    (:func:`geometric_bracket`, :func:`increasing_root`), so batching does not move it.
    """
    rho, smax, ceiling = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (
        required_ratio, maximum_slip, ceiling)))
    out = np.full(rho.size, np.nan)
    solvable = (rho < ceiling).ravel()
    if solvable.any():
        args = (smax.ravel()[solvable], rho.ravel()[solvable])
        lo, hi = geometric_bracket(fun, 1.0, args)
        found = ~np.isnan(lo)
        args = [a[found] for a in args]
        with np.errstate(all="ignore"):
            root, _ = increasing_root(fun, lo[found], hi[found], lo[found], args,
                                      tol=RATIO_TOLERANCE)
        solved = np.flatnonzero(solvable)[found]
        out[solved] = root
    return out.reshape(rho.shape)


# ---------------------------------------------------------------------- Wismer & Luth

def wismer_luth_ceiling(maximum_slip):
    """The net pull ratio Wismer–Luth approaches as Cn → ∞ at any s_max > 0 [-]: 0.71.

    0.75 (1 − e^(−0.3 Cn s)) − 1.2/Cn − 0.04 → 0.75 − 0.04; no finite CI reaches it.
    """
    return cim.wismer_luth_net_pull(np.inf, maximum_slip)


def _wismer_luth_residual(cn, smax, rho):
    # ∂(P/W)/∂Cn of wismer_luth_net_pull: 0.75·0.3 s e^(−0.3 Cn s) + 1.2/Cn²
    slope = 0.225 * smax * np.exp(-0.3 * cn * smax) + 1.2 / cn ** 2
    return cim.wismer_luth_net_pull(cn, smax) - rho, slope


def wismer_luth_minimum_numeric(required_ratio, maximum_slip):
    r"""Smallest Cn at which the Wismer–Luth net pull ratio reaches ρ at some s ≤ s_max.

    P/W = 0.75 (1 − e^(−0.3 Cn s)) − 1.2/Cn − 0.04 grows with s (∂/∂s = 0.225 Cn
    e^(−0.3 Cn s) > 0), so the best slip is s_max, and with Cn; Cn* is the root of

    .. math:: 0.75 \left(1 - e^{-0.3\, C_n s_{max}}\right) - \frac{1.2}{C_n} - 0.04 = \rho

    (transcendental: no closed form), found by safeguarded Newton on a bracket.

    Parameters
    ----------
    required_ratio : array_like
        ρ = required pull / W [-].
    maximum_slip : array_like
        s_max [-], in (0, 1].

    Returns
    -------
    ndarray
        Cn* [-]; NaN where ρ ≥ 0.71 (:func:`wismer_luth_ceiling`).
    """
    return _positive_root(_wismer_luth_residual, required_ratio, maximum_slip,
                          wismer_luth_ceiling(maximum_slip))


def wismer_luth_minimum_cone_index(required_ratio, maximum_slip, width, diameter, load):
    """CI* [Pa] of :func:`wismer_luth_minimum_numeric` for a tire: Cn* / Cn(CI = 1 Pa)."""
    return (wismer_luth_minimum_numeric(required_ratio, maximum_slip)
            / cim.wismer_luth_numeric(1.0, width, diameter, load))


# ---------------------------------------------------------------------------- Brixius

def brixius_peak_slip(numeric):
    r"""Slip at which the Brixius net traction ratio peaks.

    With A = 0.88 (1 − e^(−0.1 Bn)), NT/W = A (1 − e^(−7.5 s)) − 1/Bn − 0.5 s/√Bn, so
    ∂/∂s = 7.5 A e^(−7.5 s) − 0.5/√Bn and ∂²/∂s² = −56.25 A e^(−7.5 s) < 0: concave in
    s, its maximum where ∂/∂s = 0,

    .. math:: s^* = \frac{1}{7.5} \ln\!\left(13.2 \left(1 - e^{-0.1 B_n}\right)
              \sqrt{B_n}\right)

    Parameters
    ----------
    numeric : array_like
        Bn [-].

    Returns
    -------
    ndarray
        s* [-]; ≤ 0 where the net traction falls with slip from s = 0 on.
    """
    bn = np.asarray(numeric, dtype=float)
    return np.log(-13.2 * np.expm1(-0.1 * bn) * np.sqrt(bn)) / 7.5


def brixius_best_slip(numeric, maximum_slip):
    """The slip of the best Brixius net traction over 0 < s ≤ s_max: s* within [0, s_max].

    0 where s* ≤ 0: the best is then approached as s → 0+, where NT/W → −1/Bn < 0.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        peak = brixius_peak_slip(numeric)
    return np.clip(np.nan_to_num(peak, nan=0.0, neginf=0.0), 0.0, maximum_slip)


def brixius_best_net_traction(numeric, maximum_slip):
    """The best Brixius net traction ratio over 0 < s ≤ s_max [-] (its supremum)."""
    return cim.brixius_net_traction(numeric, brixius_best_slip(numeric, maximum_slip))


def brixius_ceiling(maximum_slip):
    """The best net traction ratio Brixius approaches as Bn → ∞ at s ≤ s_max [-].

    0.88 (1 − e^(−7.5 s_max)), the gross traction's; no finite CI reaches it.
    """
    return cim.brixius_net_traction(np.inf, maximum_slip)


def _brixius_residual(bn, smax, rho):
    s = brixius_best_slip(bn, smax)
    # d/dBn of the best NT/W is ∂(NT/W)/∂Bn at the best slip, where ∂/∂s = 0 or s is
    # held at s_max or 0: 0.088 e^(−0.1 Bn)(1 − e^(−7.5 s)) + 1/Bn² + 0.25 s Bn^(−3/2)
    slope = (-0.088 * np.exp(-0.1 * bn) * np.expm1(-7.5 * s) + 1.0 / bn ** 2
             + 0.25 * s / bn ** 1.5)
    return cim.brixius_net_traction(bn, s) - rho, slope


def brixius_minimum_numeric(required_ratio, maximum_slip):
    r"""Smallest Bn whose best net traction ratio over 0 < s ≤ s_max reaches ρ.

    The best is at min(s*, s_max) (:func:`brixius_peak_slip`); it grows with Bn, since
    NT/W does at every slip (∂/∂Bn = 0.088 e^(−0.1 Bn)(1 − e^(−7.5 s)) + 1/Bn²
    + 0.25 s Bn^(−3/2) > 0). Bn* is the root of best NT/W = ρ, by safeguarded Newton on
    a bracket; no slip reaches ρ ≥ 0 where s* ≤ 0 (NT/W < 0 there).

    ρ and s_max as for :func:`wismer_luth_minimum_numeric`. Returns Bn* [-]; NaN where
    ρ ≥ 0.88 (1 − e^(−7.5 s_max)) (:func:`brixius_ceiling`).
    """
    return _positive_root(_brixius_residual, required_ratio, maximum_slip,
                          brixius_ceiling(maximum_slip))


def brixius_minimum_cone_index(required_ratio, maximum_slip, width, diameter, load,
                               deflection, section_height):
    """CI* [Pa] of :func:`brixius_minimum_numeric` for a tire: Bn* / Bn(CI = 1 Pa)."""
    return (brixius_minimum_numeric(required_ratio, maximum_slip)
            / cim.brixius_numeric(1.0, width, diameter, load, deflection, section_height))


# -------------------------------------------------------------------------------- VTI

def vti_ceiling(maximum_slip, width, diameter):
    r"""The capped net pull ratio VTI approaches at s_max as Nc → ∞.

    .. math:: \min\!\left(0.5 \log_{10}\frac{s_{max}}{0.005}\, (1 + b/d)^{0.25},\;
              1 - 0.011\right)

    Parameters
    ----------
    maximum_slip : array_like
        s_max [-], > 0.
    width, diameter : array_like
        b, d [m].

    Returns
    -------
    ndarray
        The ceiling of the capped DP/W [-] (not reached at any finite RCI).
    """
    return cim.vti_gross_traction_cap(cim.vti_net_pull(np.inf, maximum_slip, width, diameter),
                                      cim.vti_motion_resistance(np.inf))


def vti_minimum_numeric(required_ratio, maximum_slip, width, diameter):
    r"""Smallest Nc at which the capped VTI net pull ratio reaches ρ at some s ≤ s_max.

    min(0.5 log10(s/Ssp) k, 1 − MR/W), k = (1 + b/d)^0.25, does not fall with s, so the
    best slip is s_max; both terms grow with Nc, and it reaches ρ where both do:

    .. math:: N_c^* = \max\!\left(
              \left(\frac{21}{s_{max}\, 10^{-2\rho/k} - 0.005}\right)^{0.4},\;
              \left(\frac{5.07}{0.989 - \rho}\right)^{1/1.71}\right)

    the first from Ssp = 21/Nc^2.5 + 0.005 ≤ s_max 10^(−2ρ/k), the second from
    MR/W = 5.07/Nc^1.71 + 0.011 ≤ 1 − ρ (the 2018 recalibration, as the cap uses).

    ρ and s_max as for :func:`wismer_luth_minimum_numeric`, b and d [m]. Returns Nc* [-];
    NaN where ρ is at or above :func:`vti_ceiling` (a denominator ≤ 0).
    """
    rho = np.asarray(required_ratio, dtype=float)
    k = (1.0 + np.asarray(width, dtype=float) / diameter) ** 0.25
    slip_room = np.asarray(maximum_slip, dtype=float) * 10.0 ** (-2.0 * rho / k) - 0.005
    cap_room = 0.989 - rho
    with np.errstate(divide="ignore", invalid="ignore"):
        pull = np.where(slip_room > 0, (21.0 / slip_room) ** 0.4, np.nan)
        cap = np.where(cap_room > 0, (5.07 / cap_room) ** (1.0 / 1.71), np.nan)
    return np.maximum(pull, cap)


def vti_minimum_cone_index(required_ratio, maximum_slip, width, diameter, load, deflection,
                           section_height):
    """RCI* [Pa] of :func:`vti_minimum_numeric` for a tire: Nc* / Nc(RCI = 1 Pa).

    NaN where δ ≥ h, as :func:`.cone_index_models.vti_numeric_zero_slip`.
    """
    per_pascal = cim.vti_numeric(cim.vti_numeric_zero_slip(
        1.0, width, diameter, load, deflection, section_height), width, diameter)
    return vti_minimum_numeric(required_ratio, maximum_slip, width, diameter) / per_pascal
