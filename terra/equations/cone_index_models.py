r"""Empirical cone-index tire models, the established peers of Fujimoto (1977).

Each published equation is one pure function of dimensionless numerics (CI b d / W in SI)
and force ratios to the wheel load. Wismer & Luth (1973), Brixius (1987), the ERDC VTI
fine-grained equations as recalibrated by Dettwiller et al. (2018), and the Turnage (1972)
clay numeric; each was fitted on its own tires, soils and slips (``MODELS``), none on the
paper's. What is left out, and why: docs/cross-check.md.

The 14.00-24 tire of Table 1 (D = 1.326 m, b = 0.367 m, rim 24 in so h = 0.3582 m) at
W = 2600 kgf on CI = 4.0 kgf/cm² gives Cn = 4.0 × 36.7 × 132.6 / 2600 = 7.4868 in the
paper's own units, and the same in SI. At δ = 7 cm and 20 % slip:

>>> from terra.units import KGF, KGF_CM2
>>> ci, b, d, load, delta, h = 4.0 * KGF_CM2, 0.367, 1.326, 2600 * KGF, 0.07, 0.3582
>>> cn = wismer_luth_numeric(ci, b, d, load)
>>> round(float(cn), 4)
7.4868
>>> round(float(wismer_luth_net_pull(cn, 0.2)), 4)
0.0711
>>> bn = brixius_numeric(ci, b, d, load, delta, h)
>>> round(float(bn), 4), round(float(brixius_net_traction(bn, 0.2)), 4)
(8.0872, 0.2203)
>>> nc = vti_numeric(vti_numeric_zero_slip(ci, b, d, load, delta, h), b, d)
>>> round(float(nc), 4), round(float(vti_zero_pull_slip(nc)), 4)
(8.6369, 0.1008)
>>> round(float(vti_net_pull(nc, 0.2, b, d)), 4)
0.1582
>>> round(float(turnage_numeric(ci, b, d, load, delta, h)), 4)
2.9073
"""

from dataclasses import dataclass

import numpy as np

# ---------------------------------------------------------------------------- sources

WISMER_LUTH_1973 = ("Wismer, R.D. & Luth, H.J. (1973). Off-road traction prediction for "
                    "wheeled vehicles. Journal of Terramechanics 10(2), 49–61.")
BRIXIUS_1987 = ("Brixius, W.W. (1987). Traction prediction equations for bias ply tires. "
                "ASAE Paper No. 87-1622.")
DETTWILLER_2018 = ("Dettwiller, Vahedifard, Rais-Rohani, Mason & Priddy (2018). Improving "
                   "accuracy of vehicle-terrain interface algorithms for wheeled vehicles on "
                   "fine-grained soils through Bayesian calibration. Journal of "
                   "Terramechanics 77, 59–68.")
TURNAGE_1972 = ("Turnage, G.W. (1972). Performance of soils under tire loads; Report 8. "
                "USAE Waterways Experiment Station, Technical Report 3-666.")


@dataclass(frozen=True)
class ConeIndexModel:
    """What a reader needs to know about one cone-index model before using it."""

    label: str                 #: short name for legends and tables
    source: str                #: full citation
    needs_section_height: bool #: whether the numeric needs δ and h
    fitted_slip: tuple | None  #: (low, high) slip fraction of the fit; None if not known
    fitted_note: str           #: one sentence on the range the model was fitted on


#: The models by key. ``fitted_slip`` is None wherever no source at hand states the
#: slip range of the fit; at the time of writing that is every model.
MODELS = {
    "wismer-luth": ConeIndexModel(
        label="Wismer–Luth (1973)",
        source=WISMER_LUTH_1973,
        needs_section_height=False,
        fitted_slip=None,
        fitted_note=("Agricultural tires on cohesive-frictional soils with b/d ≈ 0.3, "
                     "δ/h ≈ 0.2 and CI averaged over 0–15 cm; the slip range of the "
                     "traction tests is not stated in the sources at hand."),
    ),
    "brixius": ConeIndexModel(
        label="Brixius (1987)",
        source=BRIXIUS_1987,
        needs_section_height=True,
        fitted_slip=None,
        fitted_note=("Bias-ply agricultural tires; the ranges of Bn and of slip the "
                     "equations were fitted on are not stated in the sources at hand."),
    ),
    "vti": ConeIndexModel(
        label="VTI fine-grained (Dettwiller et al. 2018)",
        source=DETTWILLER_2018,
        needs_section_height=True,
        fitted_slip=None,
        fitted_note=("Wheeled vehicles on fine-grained soils with the rating cone index "
                     "RCI of the critical layer as input (CI is passed for RCI here, an "
                     "assumption); the slip range of the calibration data is not stated "
                     "in the sources at hand."),
    ),
    "turnage": ConeIndexModel(
        label="Turnage clay numeric (1972)",
        source=TURNAGE_1972,
        needs_section_height=True,
        fitted_slip=None,
        fitted_note=("Only the clay numeric is given (no pull or resistance equation is "
                     "implemented, so no slip range applies); the tire and soil ranges "
                     "of the WES tests are not stated in the sources at hand."),
    ),
}


def _cone_index_ratio(cone_index, width, diameter, load):
    """CI b d / W, the dimensionless core shared by every numeric here."""
    return np.asarray(cone_index, dtype=float) * width * diameter / np.asarray(load)


# ---------------------------------------------------------------------- Wismer & Luth

def wismer_luth_numeric(cone_index, width, diameter, load):
    r"""Wheel numeric of Wismer & Luth (1973).

    .. math:: C_n = \frac{\mathrm{CI}\, b\, d}{W}

    Source: Wismer & Luth (1973), J. Terramechanics 10(2), 49–61. Fitted for
    b/d ≈ 0.3, δ/h ≈ 0.2, CI averaged over 0–15 cm.

    Parameters
    ----------
    cone_index : array_like
        Cone index, CI [Pa].
    width : array_like
        Section width, b [m].
    diameter : array_like
        Unloaded overall diameter, d [m].
    load : array_like
        Wheel load, W [N].

    Returns
    -------
    ndarray
        Cn [-].
    """
    return _cone_index_ratio(cone_index, width, diameter, load)


def wismer_luth_towed_force(numeric):
    r"""Towed force (motion resistance) ratio of Wismer & Luth (1973).

    .. math:: \frac{TF}{W} = \frac{1.2}{C_n} + 0.04

    Source: Wismer & Luth (1973), J. Terramechanics 10(2), 49–61. Fitted for
    b/d ≈ 0.3, δ/h ≈ 0.2, CI averaged over 0–15 cm; slip range not stated in the
    sources at hand.

    Parameters
    ----------
    numeric : array_like
        Cn, from :func:`wismer_luth_numeric` [-].

    Returns
    -------
    ndarray
        TF/W [-].
    """
    return 1.2 / np.asarray(numeric, dtype=float) + 0.04


def wismer_luth_torque(numeric, slip):
    r"""Wheel torque ratio of Wismer & Luth (1973).

    .. math:: \frac{Q}{W r} = 0.75 \left(1 - e^{-0.3\, C_n s}\right)

    with r the rolling radius. Source: Wismer & Luth (1973), J. Terramechanics 10(2),
    49–61. Fitted for b/d ≈ 0.3, δ/h ≈ 0.2, CI averaged over 0–15 cm; slip range not
    stated in the sources at hand.

    Parameters
    ----------
    numeric : array_like
        Cn [-].
    slip : array_like
        Slip, s [-] (fraction).

    Returns
    -------
    ndarray
        Q/(W r) [-].
    """
    return -0.75 * np.expm1(-0.3 * np.asarray(numeric, dtype=float) * slip)


def wismer_luth_net_pull(numeric, slip):
    r"""Net pull ratio of Wismer & Luth (1973): torque ratio less towed force ratio.

    .. math:: \frac{P}{W} = 0.75 \left(1 - e^{-0.3\, C_n s}\right)
              - \left(\frac{1.2}{C_n} + 0.04\right)

    At s = 0 it is −TF/W. Source: Wismer & Luth (1973), J. Terramechanics 10(2),
    49–61. Fitted for b/d ≈ 0.3, δ/h ≈ 0.2, CI averaged over 0–15 cm; slip range not
    stated in the sources at hand.

    Parameters
    ----------
    numeric : array_like
        Cn [-].
    slip : array_like
        Slip, s [-].

    Returns
    -------
    ndarray
        P/W [-].
    """
    return wismer_luth_torque(numeric, slip) - wismer_luth_towed_force(numeric)


# ---------------------------------------------------------------------------- Brixius

def brixius_numeric(cone_index, width, diameter, load, deflection, section_height):
    r"""Mobility number of Brixius (1987).

    .. math:: B_n = \frac{\mathrm{CI}\, b\, d}{W}\,
              \frac{1 + 5\,\delta/h}{1 + 3\, b/d}

    Source: Brixius (1987), ASAE Paper No. 87-1622, bias-ply tires. Fitted range of
    Bn not stated in the sources at hand.

    Parameters
    ----------
    cone_index, width, diameter, load : array_like
        CI [Pa], b [m], d [m] and W [N], as in :func:`wismer_luth_numeric`.
    deflection : array_like
        Tire deflection on hard ground at this load and pressure, δ [m].
    section_height : array_like
        Section height, h [m].

    Returns
    -------
    ndarray
        Bn [-].
    """
    delta_h = np.asarray(deflection, dtype=float) / section_height
    b_d = np.asarray(width, dtype=float) / diameter
    return (_cone_index_ratio(cone_index, width, diameter, load)
            * (1.0 + 5.0 * delta_h) / (1.0 + 3.0 * b_d))


def brixius_gross_traction(numeric, slip):
    r"""Gross traction ratio of Brixius (1987), bias-ply constants.

    .. math:: \frac{GT}{W} = 0.88 \left(1 - e^{-0.1 B_n}\right)
              \left(1 - e^{-7.5 s}\right) + 0.04

    The +0.04 is Brixius's; it also stands in :func:`brixius_motion_resistance`, so
    that the two cancel in the net traction. (The radial-ply constants seen in some
    code come from a later paper, not this one.) Source: Brixius (1987), ASAE Paper
    No. 87-1622. Slip range of the fit not stated in the sources at hand.

    Parameters
    ----------
    numeric : array_like
        Bn, from :func:`brixius_numeric` [-].
    slip : array_like
        Slip, s [-].

    Returns
    -------
    ndarray
        GT/W [-].
    """
    bn = np.asarray(numeric, dtype=float)
    return 0.88 * np.expm1(-0.1 * bn) * np.expm1(-7.5 * np.asarray(slip, dtype=float)) + 0.04


def brixius_motion_resistance(numeric, slip):
    r"""Motion resistance ratio of Brixius (1987).

    .. math:: \frac{MR}{W} = \frac{1}{B_n} + 0.04 + \frac{0.5\, s}{\sqrt{B_n}}

    Source: Brixius (1987), ASAE Paper No. 87-1622. Slip range of the fit not stated
    in the sources at hand.

    Parameters
    ----------
    numeric : array_like
        Bn [-].
    slip : array_like
        Slip, s [-].

    Returns
    -------
    ndarray
        MR/W [-].
    """
    bn = np.asarray(numeric, dtype=float)
    return 1.0 / bn + 0.04 + 0.5 * np.asarray(slip, dtype=float) / np.sqrt(bn)


def brixius_net_traction(numeric, slip):
    r"""Net traction ratio of Brixius (1987): gross traction less motion resistance.

    .. math:: \frac{NT}{W} = \frac{GT}{W} - \frac{MR}{W}

    With the +0.04 in both terms, NT/W = −1/Bn at s = 0. Source: Brixius (1987),
    ASAE Paper No. 87-1622. Slip range of the fit not stated in the sources at hand.

    Parameters
    ----------
    numeric : array_like
        Bn [-].
    slip : array_like
        Slip, s [-].

    Returns
    -------
    ndarray
        NT/W [-].
    """
    return brixius_gross_traction(numeric, slip) - brixius_motion_resistance(numeric, slip)


# -------------------------------------------------------------------------------- VTI

def vti_numeric_zero_slip(cone_index, width, diameter, load, deflection, section_height):
    r"""Zero-slip clay numeric of the VTI fine-grained soil model.

    .. math:: N_{cz} = \frac{\mathrm{RCI}\, b\, d}{W\, (1 - \delta/h)^{1.5}}

    The model's input is the rating cone index RCI (cone index × remolding index) of
    the critical layer. Fujimoto gives CI only; the caller passes CI for RCI, which is
    an assumption to be labelled as such. Source: Dettwiller et al. (2018),
    J. Terramechanics 77, 59–68. Fitted ranges not stated in the sources at hand.

    Parameters
    ----------
    cone_index : array_like
        Rating cone index, RCI [Pa] (CI when no remolding index is known).
    width, diameter, load, deflection, section_height : array_like
        b, d, W, δ and h, as in :func:`brixius_numeric`.

    Returns
    -------
    ndarray
        Ncz [-]; NaN where δ ≥ h (the tire would be flat, 1 − δ/h ≤ 0).
    """
    rest = 1.0 - np.asarray(deflection, dtype=float) / section_height
    rest = np.where(rest > 0, rest, np.nan)
    return _cone_index_ratio(cone_index, width, diameter, load) / rest ** 1.5


def vti_numeric(numeric_zero_slip, width, diameter):
    r"""Clay numeric of the VTI fine-grained soil model.

    .. math:: N_c = \frac{N_{cz}}{(1 + b/d)^{0.75}}

    Source: Dettwiller et al. (2018), J. Terramechanics 77, 59–68.

    Parameters
    ----------
    numeric_zero_slip : array_like
        Ncz, from :func:`vti_numeric_zero_slip` [-].
    width : array_like
        Section width, b [m].
    diameter : array_like
        Unloaded overall diameter, d [m].

    Returns
    -------
    ndarray
        Nc [-] (NaN where Ncz is NaN).
    """
    b_d = np.asarray(width, dtype=float) / diameter
    return np.asarray(numeric_zero_slip, dtype=float) / (1.0 + b_d) ** 0.75


def vti_zero_pull_slip(numeric):
    r"""Slip at zero net pull (self-propelled slip) of the VTI fine-grained model.

    .. math:: S_{sp} = \frac{21}{N_c^{2.5}} + 0.005

    Source: Dettwiller et al. (2018), J. Terramechanics 77, 59–68.

    Parameters
    ----------
    numeric : array_like
        Nc, from :func:`vti_numeric` [-].

    Returns
    -------
    ndarray
        Ssp [-] (fraction).
    """
    return 21.0 / np.asarray(numeric, dtype=float) ** 2.5 + 0.005


def vti_net_pull(numeric, slip, width, diameter):
    r"""Net pull (drawbar pull) ratio of the VTI fine-grained soil model.

    .. math:: \frac{DP}{W} = 0.5 \log_{10}\!\left(\frac{s}{S_{sp}}\right)
              (1 + b/d)^{0.25}

    It is zero at s = Ssp (:func:`vti_zero_pull_slip`) and grows without bound in
    log s, so apply :func:`vti_gross_traction_cap`. Source: Dettwiller et al. (2018),
    J. Terramechanics 77, 59–68; the sign conventions are unchecked against the paper.
    Slip range of the calibration data not stated in the sources at hand.

    Parameters
    ----------
    numeric : array_like
        Nc [-].
    slip : array_like
        Slip, s [-].
    width : array_like
        Section width, b [m].
    diameter : array_like
        Unloaded overall diameter, d [m].

    Returns
    -------
    ndarray
        DP/W [-]; NaN where s ≤ 0 (outside the logarithm's domain).
    """
    slip = np.asarray(slip, dtype=float)
    slip = np.where(slip > 0, slip, np.nan)
    b_d = np.asarray(width, dtype=float) / diameter
    return 0.5 * np.log10(slip / vti_zero_pull_slip(numeric)) * (1.0 + b_d) ** 0.25


def vti_gross_traction_cap(net_pull, motion_resistance):
    r"""VTI net pull with the gross traction DP/W + MR/W capped at 1.

    .. math:: \frac{DP}{W}\Big|_\mathrm{capped}
              = \min\!\left(\frac{DP}{W},\; 1 - \frac{MR}{W}\right)

    Source: the VTI rule GT/W = DP/W + MR/W ≤ 1, as used with the equations of
    Dettwiller et al. (2018), J. Terramechanics 77, 59–68.

    Parameters
    ----------
    net_pull : array_like
        DP/W, from :func:`vti_net_pull` [-].
    motion_resistance : array_like
        MR/W, from :func:`vti_motion_resistance` or
        :func:`vti_original_motion_resistance` [-].

    Returns
    -------
    ndarray
        Capped DP/W [-]; NaN wherever either input is NaN.
    """
    return np.minimum(np.asarray(net_pull, dtype=float),
                      1.0 - np.asarray(motion_resistance, dtype=float))


def vti_motion_resistance(numeric):
    r"""Towed motion resistance ratio of the VTI fine-grained model, 2018 recalibration.

    .. math:: \frac{MR}{W} = \frac{5.07}{N_c^{1.71}} + 0.011

    Source: Dettwiller et al. (2018), J. Terramechanics 77, 59–68 (Bayesian
    recalibration of the original VTI equation, see
    :func:`vti_original_motion_resistance`).

    Parameters
    ----------
    numeric : array_like
        Nc [-].

    Returns
    -------
    ndarray
        MR/W [-].
    """
    return 5.07 / np.asarray(numeric, dtype=float) ** 1.71 + 0.011


def vti_original_motion_resistance(numeric):
    r"""Towed motion resistance ratio of the original VTI fine-grained equation.

    .. math:: \frac{MR}{W} = \frac{12}{N_c^{2}} + 0.007

    Source: the original ERDC VTI equation as given by Dettwiller et al. (2018),
    J. Terramechanics 77, 59–68.

    Parameters
    ----------
    numeric : array_like
        Nc [-].

    Returns
    -------
    ndarray
        MR/W [-].
    """
    return 12.0 / np.asarray(numeric, dtype=float) ** 2 + 0.007


# ---------------------------------------------------------------------------- Turnage

def turnage_numeric(cone_index, width, diameter, load, deflection, section_height):
    r"""Clay numeric of Turnage (1972), WES.

    .. math:: N_c = \frac{\mathrm{CI}\, b\, d}{W}\,
              \frac{(\delta/h)^{1/2}}{1 + b/(2 d)}

    Only the numeric is given: the WES equations that turn it into pull, motion
    resistance or sinkage were not found in a public source. Source: Turnage (1972),
    *Performance of soils under tire loads*, Report 8, USAE WES Technical Report
    3-666. Fitted ranges not stated in the sources at hand.

    Parameters
    ----------
    cone_index, width, diameter, load, deflection, section_height : array_like
        CI, b, d, W, δ (≥ 0) and h, as in :func:`brixius_numeric`.

    Returns
    -------
    ndarray
        Nc [-].
    """
    delta_h = np.asarray(deflection, dtype=float) / section_height
    b_d = np.asarray(width, dtype=float) / diameter
    return (_cone_index_ratio(cone_index, width, diameter, load)
            * np.sqrt(delta_h) / (1.0 + 0.5 * b_d))
