"""Soil strength on the tire–soil contact (Fujimoto 1977, assumptions (a)–(b))."""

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
