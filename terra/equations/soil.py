"""Soil strength on the tire–soil contact (Fujimoto 1977, assumptions (a)–(b)).

τm for the volcanic clay of Table 2 with w = 98.2 % (q = 2.10 kgf/cm², c′ = 0.04 kgf/cm²,
φ′ = 29°): 0.04 + 2.10 tan 29° = 1.2040 kgf/cm²; at j = K, τ = (1 − 1/e) τm.

>>> import numpy as np
>>> from terra.units import KGF_CM2
>>> tau_m = max_shear_stress(2.10 * KGF_CM2, 0.04 * KGF_CM2, np.radians(29.0))
>>> round(float(tau_m) / KGF_CM2, 4)
1.204
>>> round(float(tangential_stress(0.015, tau_m, 0.015) / tau_m), 4)
0.6321
"""

import numpy as np


def max_shear_stress(radial_stress, adhesion, friction_angle):
    r"""Maximum tangential stress on the contact, τm (Mohr–Coulomb at normal stress q).

    .. math:: \tau_m = c' + q \tan\varphi'

    Parameters
    ----------
    radial_stress : array_like
        Radial stress on the contact, q [Pa].
    adhesion : array_like
        Soil–rubber adhesion, c′ [Pa].
    friction_angle : array_like
        Soil–rubber friction angle, φ′ [rad].

    Returns
    -------
    ndarray
        τm [Pa].
    """
    return np.asarray(adhesion) + np.asarray(radial_stress) * np.tan(friction_angle)


def tangential_stress(shear_displacement, max_shear_stress, shear_modulus):
    r"""Janosi–Hanamoto tangential stress, Fujimoto (1977), eq. 1.

    .. math:: \tau = \tau_m \left(1 - e^{-j/K}\right)

    Parameters
    ----------
    shear_displacement : array_like
        j [m].
    max_shear_stress : array_like
        τm [Pa].
    shear_modulus : array_like
        Shear deformation modulus, K [m].
    """
    return np.asarray(max_shear_stress) * -np.expm1(-np.asarray(shear_displacement) / shear_modulus)
