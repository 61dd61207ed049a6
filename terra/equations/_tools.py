"""Private helpers shared by the equation modules (and only by them).

Numerically careful forms of expressions that several equations share.
"""

import numpy as np

HALF_PI = 0.5 * np.pi


def versine(theta):
    """1 − cos θ without cancellation."""
    return 2.0 * np.sin(0.5 * theta) ** 2


def shear_loss(x):
    """1 − (1 − e^(−x))/x, the deficit of mobilised shear; 0 at x = 0, series near it."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    direct = (xs + np.expm1(-xs)) / xs
    series = x * (0.5 - x * (1 / 6 - x * (1 / 24 - x / 120)))
    return np.where(small, series, direct)


def shear_terms(theta0, lam, sin=None, vers=None):
    """The shear's share of eq. 7's bracket and its derivatives in θ0 and λ.

    share = (1 − cos θ0) − (λ sin θ0 − cos θ0 + e^(−λθ0))/(1 + λ²), written as
    (λ² (1 − cos θ0) − λ sin θ0 − expm1(−λθ0))/(1 + λ²) so that small λ keeps its digits;
    W = r b (q sin θ0 + τm share). Its θ0-derivative is also the shear's share of eq. 8:
    P = r b (τm d_theta − q (1 − cos θ0)). ``sin`` and ``vers`` (sin θ0, 1 − cos θ0) may
    be passed in when already known. No division by τm, so τm = 0 is allowed.
    """
    sin = np.sin(theta0) if sin is None else sin
    vers = versine(theta0) if vers is None else vers
    em1 = np.expm1(-lam * theta0)
    lam2 = lam * lam
    d = 1.0 + lam2
    share = (lam2 * vers - lam * sin - em1) / d
    d_theta = (lam2 * sin + lam * (vers + em1)) / d
    g = lam * sin + em1 + vers                      # λ sin θ0 − cos θ0 + e^(−λθ0)
    d_lam = -((sin - theta0 * (1.0 + em1)) * d - 2.0 * lam * g) / (d * d)
    return share, d_theta, d_lam
