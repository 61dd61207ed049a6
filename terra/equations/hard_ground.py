"""Pneumatic tire on rigid ground, Fujimoto (1977), eqs. 12–16.

The 14.00-24 10PR tire of Table 1 (D = 1.326 m, b = 0.367 m) with the torus estimate
a1 = 1/(π √(D b)) = 0.4563 1/m, α = 1, δ0 = 0, at W = 2600 kgf and p0 + pi =
0.5 + 1.2 kgf/cm²: eq. 14 gives δ = a1 W/(p0 + pi) = 6.98 cm, and cos θm = 1 − δ/r.

>>> import numpy as np
>>> from terra.units import KGF, KGF_CM2
>>> est = torus_estimate(1.326, 0.367)
>>> round(float(est["coefficient"]), 4)
0.4563
>>> delta = deflection(2600 * KGF, est["offset"], est["coefficient"], est["exponent"],
...                    0.5 * KGF_CM2, 1.2 * KGF_CM2)
>>> round(float(delta), 4), round(float(np.degrees(contact_half_angle(delta, 0.663))), 2)
(0.0698, 26.52)
"""

import numpy as np


def deflection_coefficient(coefficient, exponent, carcass_pressure, inflation_pressure):
    r"""Deflection per unit load, k1, Fujimoto (1977), eq. 13.

    .. math:: k_1 = \frac{a_1}{(p_0 + p_i)^\alpha}

    Parameters
    ----------
    coefficient : array_like
        a1 [m·Pa^α/N].
    exponent : array_like
        α [-].
    carcass_pressure : array_like
        Carcass stiffness as an equivalent inflation pressure, p0 [Pa].
    inflation_pressure : array_like
        pi [Pa].

    Returns
    -------
    ndarray
        k1 [m/N].
    """
    return np.asarray(coefficient) / (np.asarray(carcass_pressure) + inflation_pressure) ** exponent


def deflection(load, offset, coefficient, exponent, carcass_pressure, inflation_pressure):
    r"""Vertical deflection on rigid ground, δ, Fujimoto (1977), eqs. 12 and 14.

    .. math:: \delta = \delta_0 + \frac{a_1 W}{(p_0 + p_i)^\alpha}

    Parameters
    ----------
    load : array_like
        W [N].
    offset : array_like
        δ0 [m].
    coefficient, exponent, carcass_pressure, inflation_pressure
        As :func:`deflection_coefficient`.

    Returns
    -------
    ndarray
        δ [m].
    """
    k1 = deflection_coefficient(coefficient, exponent, carcass_pressure, inflation_pressure)
    return np.asarray(offset) + k1 * load


def rolling_resistance(load, coefficient, exponent, carcass_pressure, inflation_pressure,
                       hysteresis):
    r"""Rolling resistance on rigid ground, R0, Fujimoto (1977), eqs. 15–16.

    .. math:: R_0 = a_2 \frac{(\delta - \delta_0) W}{2} = \frac{a_1 a_2 W^2}{2 (p_0 + p_i)^\alpha}

    Parameters
    ----------
    load : array_like
        W [N].
    coefficient, exponent, carcass_pressure, inflation_pressure
        As :func:`deflection_coefficient`.
    hysteresis : array_like
        a2 [1/m], the share of the deflection energy lost per unit length rolled.

    Returns
    -------
    ndarray
        R0 [N].
    """
    k1 = deflection_coefficient(coefficient, exponent, carcass_pressure, inflation_pressure)
    return 0.5 * np.asarray(hysteresis) * k1 * np.asarray(load) ** 2


def hysteresis_from_coefficient(resistance_coefficient, load, coefficient, exponent,
                                carcass_pressure, inflation_pressure):
    """a2 [1/m] that gives the rigid-ground coefficient R0/W at this load: eq. 16 inverted."""
    k1 = deflection_coefficient(coefficient, exponent, carcass_pressure, inflation_pressure)
    return 2.0 * np.asarray(resistance_coefficient) / (k1 * load)


def contact_half_angle(deflection, radius):
    r"""Half the central angle of the flat contact on rigid ground, θm.

    .. math:: \cos\theta_m = 1 - \delta / r, \qquad L = 2 r \sin\theta_m

    Parameters
    ----------
    deflection : array_like
        δ [m], 0 ≤ δ < r.
    radius : array_like
        Undeformed radius, r [m].

    Returns
    -------
    ndarray
        θm [rad].
    """
    return np.arccos(1.0 - np.asarray(deflection) / radius)


def torus_estimate(diameter, width):
    """Hard-ground constants estimated from the tire's size alone (docs/model.md).

    A torus pressed flat by δ has a contact area ≈ π δ √(D b); at a contact pressure
    of p0 + pi this gives α = 1, a1 = 1/(π √(D b)), δ0 = 0.

    Parameters
    ----------
    diameter, width : array_like
        D, b [m].

    Returns
    -------
    dict
        ``offset`` δ0 [m], ``coefficient`` a1 [1/m] (α = 1), ``exponent`` α [-].
    """
    diameter, width = np.broadcast_arrays(np.asarray(diameter, float), np.asarray(width, float))
    return {"offset": np.zeros_like(diameter),
            "coefficient": 1.0 / (np.pi * np.sqrt(diameter * width)),
            "exponent": np.ones_like(diameter)}
