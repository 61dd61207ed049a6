"""Rigid wheel on yielding cohesive soil, Fujimoto (1977), eqs. 7–11.

Constant radial stress q on the contact and Janosi–Hanamoto shear with the
small-sinkage shear displacement j = s r (θ0 − θ) (eq. 6). The elastic tire reuses
eqs. 7–9 and 11 with the deformed radius r′ in place of r (eqs. 19, 21–23).
"""

import numpy as np

from ._solve import increasing_root

HALF_PI = 0.5 * np.pi


def slip_number(slip, radius, shear_modulus):
    """λ = s r / K [-], the slip in units of the soil's shear modulus."""
    return np.asarray(slip) * np.asarray(radius) / np.asarray(shear_modulus)


def _versine(theta):
    """1 − cos θ without cancellation."""
    return 2.0 * np.sin(0.5 * theta) ** 2


def _shear_loss(x):
    """1 − (1 − e^(−x))/x, the deficit of mobilised shear; 0 at x = 0, series near it."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    direct = (xs + np.expm1(-xs)) / xs
    series = x * (0.5 - x * (1 / 6 - x * (1 / 24 - x / 120)))
    return np.where(small, series, direct)


def _shear_terms(theta0, lam, sin=None, vers=None):
    """The shear's share of eq. 7's bracket and its derivatives in θ0 and λ.

    share = (1 − cos θ0) − (λ sin θ0 − cos θ0 + e^(−λθ0))/(1 + λ²), written as
    (λ² (1 − cos θ0) − λ sin θ0 − expm1(−λθ0))/(1 + λ²) so that small λ keeps its digits;
    W = r b (q sin θ0 + τm share). Its θ0-derivative is also the shear's share of eq. 8:
    P = r b (τm d_theta − q (1 − cos θ0)). ``sin`` and ``vers`` (sin θ0, 1 − cos θ0) may
    be passed in when already known. No division by τm, so τm = 0 is allowed.
    """
    sin = np.sin(theta0) if sin is None else sin
    vers = _versine(theta0) if vers is None else vers
    em1 = np.expm1(-lam * theta0)
    lam2 = lam * lam
    d = 1.0 + lam2
    share = (lam2 * vers - lam * sin - em1) / d
    d_theta = (lam2 * sin + lam * (vers + em1)) / d
    g = lam * sin + em1 + vers                      # λ sin θ0 − cos θ0 + e^(−λθ0)
    d_lam = -((sin - theta0 * (1.0 + em1)) * d - 2.0 * lam * g) / (d * d)
    return share, d_theta, d_lam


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
    share = _shear_terms(theta0, lam)[0]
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
    shear = _shear_terms(theta0, lam)[1]
    return np.asarray(radius) * width * (np.asarray(max_shear_stress) * shear
                                         - np.asarray(radial_stress) * _versine(theta0))


def rut_resistance(theta0, radius, width, radial_stress):
    r"""Rolling resistance from rut formation, R, Fujimoto (1977), eq. 9.

    .. math:: R = r b q (1 - \cos\theta_0) = b q z_0

    Returns R [N].
    """
    return np.asarray(radius) * width * radial_stress * _versine(theta0)


def driving_torque(theta0, radius, width, max_shear_stress, slip, shear_modulus):
    r"""Driving torque, T, Fujimoto (1977), eq. 10.

    .. math:: T = r^2 b \tau_m \left[\theta_0 - \frac{1 - e^{-\lambda\theta_0}}{\lambda}\right]

    Returns T [N·m]; T = 0 at s = 0.
    """
    lam = slip_number(slip, radius, shear_modulus)
    theta0 = np.asarray(theta0)
    return np.asarray(radius) ** 2 * width * max_shear_stress * theta0 * _shear_loss(lam * theta0)


def sinkage(theta0, radius):
    r"""Sinkage (rut depth), z0, Fujimoto (1977), eq. 11.

    .. math:: z_0 = r (1 - \cos\theta_0)

    Returns z0 [m].
    """
    return np.asarray(radius) * _versine(theta0)


def _residual(theta0, radial_stress, max_shear_stress, lam, load_scale):
    """W(θ0)/W − 1 and its slope, with load_scale = W / (r b)."""
    share, d_theta, _ = _shear_terms(theta0, lam)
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
