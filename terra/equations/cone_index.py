"""Radial stress q from the cone index, Fujimoto (1977), eq. 31.

CI = 4.0 kgf/cm² gives q = 0.7 × 4.0 − 0.6 = 2.2 kgf/cm²:

>>> from terra.units import KGF_CM2
>>> round(float(radial_stress_from_cone_index(4.0 * KGF_CM2)) / KGF_CM2, 4)
2.2
"""

import numpy as np

from ..units import KGF_CM2

#: Eq. 31 in the paper's units: q = 0.7 CI − 0.6 [kgf/cm²].
PAPER_SLOPE = 0.7
PAPER_INTERCEPT_KGF_CM2 = -0.6
#: The cone indices of the soils the fit was made on (Table 2) [kgf/cm²].
FIT_RANGE_KGF_CM2 = (2.5, 4.7)


def radial_stress_from_cone_index(cone_index, slope=PAPER_SLOPE,
                                  intercept=PAPER_INTERCEPT_KGF_CM2 * KGF_CM2, check=True):
    r"""Radial stress on the contact from the cone index, Fujimoto (1977), eq. 31.

    .. math:: q = 0.7\,\mathrm{CI} - 0.6 \quad [\mathrm{kgf/cm^2}]

    Parameters
    ----------
    cone_index : array_like
        Cone index, CI [Pa].
    slope : float
        Slope of the fit [-]; the paper's 0.7 by default.
    intercept : float
        Intercept of the fit [Pa]; the paper's −0.6 kgf/cm² by default.
    check : bool
        Raise for q ≤ 0 (default); with False, q ≤ 0 is returned as NaN.

    Returns
    -------
    ndarray
        q [Pa].

    Raises
    ------
    ValueError
        If any q ≤ 0 (CI ≤ 0.857 kgf/cm² with the paper's fit): outside the fit.
    """
    cone_index = np.asarray(cone_index, dtype=float)
    q = slope * cone_index + intercept
    bad = ~(q > 0)
    if not check:
        return np.where(bad, np.nan, q)
    if np.any(bad):
        ci = cone_index[bad].flat[0] if cone_index.ndim else float(cone_index)
        limit = -intercept / slope / KGF_CM2
        raise ValueError(
            f"cone_index = {ci / KGF_CM2:.4g} kgf/cm² gives q ≤ 0 through eq. (31); "
            f"allowed: cone_index > {limit:.4g} kgf/cm² "
            f"(the fit was made on {FIT_RANGE_KGF_CM2[0]}–{FIT_RANGE_KGF_CM2[1]} kgf/cm²)")
    return q


def cone_index_from_radial_stress(radial_stress, slope=PAPER_SLOPE,
                                  intercept=PAPER_INTERCEPT_KGF_CM2 * KGF_CM2):
    r"""Cone index from the radial stress: eq. 31 inverted.

    .. math:: \mathrm{CI} = (q + 0.6)/0.7 \quad [\mathrm{kgf/cm^2}]

    An estimate, for models that take CI when only q is known; it carries the scatter of
    the fit (Table 2's soils lie up to about 0.5 kgf/cm² of CI off the line).

    Parameters
    ----------
    radial_stress : array_like
        q [Pa].
    slope, intercept : float
        As :func:`radial_stress_from_cone_index`.

    Returns
    -------
    ndarray
        CI [Pa].

    Examples
    --------
    >>> round(float(cone_index_from_radial_stress(2.2 * KGF_CM2)) / KGF_CM2, 4)
    4.0
    """
    return (np.asarray(radial_stress, dtype=float) - intercept) / slope
