"""Rigid wheel on yielding cohesive soil, Fujimoto (1977), eqs. 7–11.

Constant radial stress q on the contact and Janosi–Hanamoto shear with the
small-sinkage shear displacement j = s r (θ0 − θ) (eq. 6). The elastic tire reuses
eqs. 7–9 and 11 with the deformed radius r′ in place of r (eqs. 19, 21–23).

A towed rigid wheel (s = 0) of r = 0.663 m, b = 0.367 m under W = 2600 kgf on
q = 2.10 kgf/cm²: eq. 7 gives sin θ0 = W/(r b q) = 2600/5109.7, and R = b q z0, P = −R.

>>> import numpy as np
>>> from terra.units import KGF, KGF_CM2
>>> r, b, q, tau_m, K = 0.663, 0.367, 2.10 * KGF_CM2, 1.204 * KGF_CM2, 0.015
>>> theta0, capacity = entry_angle(2600 * KGF, r, b, q, tau_m, 0.0, K)
>>> round(float(np.sin(theta0)), 4), round(float(capacity) / KGF, 1)
(0.5088, 5109.7)
>>> z0 = sinkage(theta0, r)
>>> R = rut_resistance(theta0, r, b, q)
>>> P = drawbar_pull(theta0, r, b, q, tau_m, 0.0, K)
>>> round(float(z0), 4), round(float(R) / KGF, 1), round(float(b * q * z0) / KGF, 1)
(0.0922, 710.9, 710.9)
>>> round(float(P) / KGF, 1)
-710.9
"""

import numpy as np

from ._solve import increasing_root
from ._tools import HALF_PI, shear_loss, shear_terms, versine


def slip_number(slip, radius, shear_modulus):
    """λ = s r / K [-], the slip in units of the soil's shear modulus."""
    return np.asarray(slip) * np.asarray(radius) / np.asarray(shear_modulus)


def supported_load(theta0, radius, width, radial_stress, max_shear_stress, slip, shear_modulus):
    r"""Vertical load carried at entry angle θ0, W, Fujimoto (1977), eq. 7.

    .. math::
        W = r b \tau_m \left[\xi\sin\theta_0 + (1-\cos\theta_0)
            - \frac{\lambda\sin\theta_0 - \cos\theta_0 + e^{-\lambda\theta_0}}{1+\lambda^2}\right],
        \quad \xi = q/\tau_m,\ \lambda = s r/K

    Parameters
    ----------
    theta0 : array_like
        Entry angle, θ0 [rad].
    radius : array_like
        Wheel radius, r [m].
    width : array_like
        Wheel width, b [m].
    radial_stress : array_like
        q [Pa].
    max_shear_stress : array_like
        τm [Pa].
    slip : array_like
        s [-], 0 ≤ s ≤ 1.
    shear_modulus : array_like
        K [m].

    Returns
    -------
    ndarray
        W [N].
    """
    theta0 = np.asarray(theta0, dtype=float)
    lam = slip_number(slip, radius, shear_modulus)
    share = shear_terms(theta0, lam)[0]
    return np.asarray(radius) * width * (np.asarray(radial_stress) * np.sin(theta0)
                                         + np.asarray(max_shear_stress) * share)


def drawbar_pull(theta0, radius, width, radial_stress, max_shear_stress, slip, shear_modulus):
    r"""Drawbar pull, P, Fujimoto (1977), eq. 8.

    .. math::
        P = r b \tau_m \left[\sin\theta_0 + \xi(\cos\theta_0 - 1)
            - \frac{\lambda\cos\theta_0 + \sin\theta_0 - \lambda e^{-\lambda\theta_0}}{1+\lambda^2}\right]

    Parameters as :func:`supported_load`. Returns P [N]; at s = 0, P = −R.
    """
    theta0 = np.asarray(theta0, dtype=float)
    lam = slip_number(slip, radius, shear_modulus)
    shear = shear_terms(theta0, lam)[1]
    # written as shear − R so that P = −R exactly (not to rounding) at s = 0
    return (np.asarray(radius) * width * np.asarray(max_shear_stress) * shear
            - rut_resistance(theta0, radius, width, radial_stress))


def rut_resistance(theta0, radius, width, radial_stress):
    r"""Rolling resistance from rut formation, R, Fujimoto (1977), eq. 9.

    .. math:: R = r b q (1 - \cos\theta_0) = b q z_0

    Returns R [N].
    """
    return np.asarray(radius) * width * radial_stress * versine(theta0)


def driving_torque(theta0, radius, width, max_shear_stress, slip, shear_modulus):
    r"""Driving torque, T, Fujimoto (1977), eq. 10.

    .. math:: T = r^2 b \tau_m \left[\theta_0 - \frac{1 - e^{-\lambda\theta_0}}{\lambda}\right]

    Returns T [N·m]; T = 0 at s = 0.
    """
    lam = slip_number(slip, radius, shear_modulus)
    theta0 = np.asarray(theta0)
    return np.asarray(radius) ** 2 * width * max_shear_stress * theta0 * shear_loss(lam * theta0)


def sinkage(theta0, radius):
    r"""Sinkage (rut depth), z0, Fujimoto (1977), eq. 11.

    .. math:: z_0 = r (1 - \cos\theta_0)

    Returns z0 [m].
    """
    return np.asarray(radius) * versine(theta0)


def _residual(theta0, radial_stress, max_shear_stress, lam, load_scale):
    """W(θ0)/W − 1 and its slope, with load_scale = W / (r b)."""
    share, d_theta, _ = shear_terms(theta0, lam)
    value = radial_stress * np.sin(theta0) + max_shear_stress * share
    slope = radial_stress * np.cos(theta0) + max_shear_stress * d_theta
    return value / load_scale - 1.0, slope / load_scale


def entry_angle(load, radius, width, radial_stress, max_shear_stress, slip, shear_modulus):
    """Entry angle θ0 carrying ``load``: eq. 7 solved on 0 < θ0 ≤ π/2.

    Returns
    -------
    theta0 : ndarray
        θ0 [rad], NaN where the load exceeds W(π/2) (the wheel is immobilised).
    capacity : ndarray
        W(π/2) [N], the largest load the soil carries within the model.
    """
    args = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (
        load, radius, width, radial_stress, max_shear_stress, slip, shear_modulus)))
    load, radius, width, radial_stress, max_shear_stress, slip, shear_modulus = args
    lam = slip_number(slip, radius, shear_modulus)
    capacity = supported_load(HALF_PI, radius, width, radial_stress, max_shear_stress, slip,
                              shear_modulus)
    load_scale = load / (radius * width)
    # The towed wheel's exact root (sin θ0 = W / (r b q)) bounds the slipping one from above.
    guess = np.arcsin(np.clip(load_scale / radial_stress, 0.0, 1.0))
    theta0, _ = increasing_root(_residual, 0.0, HALF_PI, guess,
                                args=(radial_stress, max_shear_stress, lam, load_scale))
    theta0 = theta0.reshape(load.shape)
    return np.where(load <= capacity, theta0, np.nan), capacity
