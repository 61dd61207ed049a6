"""The cone-index models engineers use today, beside Fujimoto's prediction.

This layer wires :mod:`terra.equations.cone_index_models` together for a set of cases and
names each model's columns and units; it holds no equation of its own. Every model takes
the same case: cone index CI, section width b, diameter D, load W, slip s, the
rigid-ground deflection δ at this load and pressure (eq. 14, as Fujimoto's model uses it)
and the section height h. The models want the rating cone index RCI; terra passes CI
(RCI = CI is an assumption). Where an input lies outside a model's domain that model's
values are NaN and :attr:`CrossCheck.notes` says why; nothing else is affected.

The 14.00-24 10PR tire under 2600 kgf on CI = 4.0 kgf/cm², δ = 7 cm, at 20 % slip:

>>> from terra.units import KGF, KGF_CM2
>>> c = cross_check(4.0 * KGF_CM2, 0.367, 1.326, 2600 * KGF, 0.2, 0.07, 0.3582)
>>> round(float(c.values["wismer_luth_numeric"]), 3), round(float(c.values["brixius_numeric"]), 3)
(7.487, 8.087)
>>> round(float(c.values["vti_motion_resistance"] / KGF), 1)
358.8
>>> c.notes.item()
''
"""

from dataclasses import dataclass, replace

import numpy as np

from .equations import cone_index as eq31
from .equations import cone_index_models as cim
from .units import KGF_CM2

#: Model keys in the order outputs list them (``--models all``).
MODEL_KEYS = tuple(cim.MODELS)

#: {model: ((column, SI unit, description), ...)}: every value a model gives.
COLUMNS = {
    "wismer-luth": (
        ("wismer_luth_numeric", "", "Wismer–Luth cone-index numeric Cn = CI b d / W"),
        ("wismer_luth_motion_resistance", "N", "Wismer–Luth towed force TF"),
        ("wismer_luth_net_pull", "N", "Wismer–Luth net pull at this slip"),
        ("wismer_luth_torque", "N*m", "Wismer–Luth wheel torque, r = D/2 − δ"),
    ),
    "brixius": (
        ("brixius_numeric", "", "Brixius mobility number Bn"),
        ("brixius_gross_traction", "N", "Brixius gross traction at this slip"),
        ("brixius_motion_resistance", "N", "Brixius motion resistance at this slip"),
        ("brixius_net_traction", "N", "Brixius net traction at this slip"),
    ),
    "vti": (
        ("vti_numeric", "", "VTI wheel numeric for fine-grained soil Nc"),
        ("vti_motion_resistance", "N", "VTI towed motion resistance (2018 recalibration)"),
        ("vti_original_motion_resistance", "N", "VTI towed motion resistance (original)"),
        ("vti_net_pull", "N", "VTI net pull at this slip"),
    ),
    "turnage": (
        ("turnage_numeric", "", "Turnage clay numeric (no published pull or resistance)"),
    ),
}

#: The slip range drawn as each model's own where its source states none [-]: an
#: assumption (ordinary working slips of field traction tests), labelled where shown.
ASSUMED_FITTED_SLIP = (0.0, 0.4)


def fitted_slip(model):
    """``(low, high, stated)``: the slip range a model was fitted on, or the assumed one."""
    stated = cim.MODELS[model].fitted_slip
    return (*(stated or ASSUMED_FITTED_SLIP), stated is not None)


#: The note where VTI has no net pull: its logarithm needs s > 0.
VTI_NO_PULL_TOWED = "VTI: no net pull at s = 0 (log10 of the slip)"
#: Short names for notes and legends.
SHORT = {"wismer-luth": "Wismer–Luth", "brixius": "Brixius", "vti": "VTI", "turnage": "Turnage"}
#: What compares with Fujimoto's towed R′ and net pull P′ − f′W: (model, label, towed
#: resistance column, net pull column or None), one row per comparable pair.
COMPARABLE = (
    ("wismer-luth", "Wismer–Luth (1973)", "wismer_luth_motion_resistance", "wismer_luth_net_pull"),
    ("brixius", "Brixius (1987)", "brixius_motion_resistance", "brixius_net_traction"),
    ("vti", "VTI (2018 recalibration)", "vti_motion_resistance", "vti_net_pull"),
    ("vti", "VTI (original resistance)", "vti_original_motion_resistance", None),
)
#: Each model's dimensionless numeric.
NUMERICS = {"wismer-luth": ("wismer_luth_numeric", "Cn"), "brixius": ("brixius_numeric", "Bn"),
            "vti": ("vti_numeric", "Nc"), "turnage": ("turnage_numeric", "Nc")}
#: Which models need the section height h.
NEEDS_SECTION_HEIGHT = tuple(k for k, m in cim.MODELS.items() if m.needs_section_height)


def parse_models(text):
    """Model keys from ``"all"`` or a comma-separated list; ValueError naming the bad one."""
    names = [n.strip().lower() for n in str(text).split(",") if n.strip()]
    if "all" in names and all(n in MODEL_KEYS + ("all",) for n in names):
        return MODEL_KEYS
    bad = [n for n in names if n not in MODEL_KEYS]
    if bad or not names:
        raise ValueError(f"--models = {text!r} is not allowed; allowed: all, or a "
                         f"comma-separated list of {', '.join(MODEL_KEYS)}")
    return tuple(k for k in MODEL_KEYS if k in names)


@dataclass(frozen=True)
class CrossCheck:
    """Each model's values (SI, broadcast shape of the inputs) and a note per case."""

    values: dict          #: column → ndarray
    notes: np.ndarray     #: per case, why a model's cells are empty ("" when none)

    @staticmethod
    def units(models=MODEL_KEYS):
        return {name: unit for key in models for name, unit, _ in COLUMNS[key]}


def cross_check(cone_index, width, diameter, load, slip, deflection, section_height,
                models=MODEL_KEYS):
    """Every chosen cone-index model for the cases given.

    Parameters
    ----------
    cone_index : array_like
        CI [Pa], taken as the models' RCI.
    width, diameter : array_like
        b, D [m].
    load : array_like
        W [N].
    slip : array_like
        s [-].
    deflection : array_like
        δ on rigid ground at this load and pressure [m].
    section_height : array_like
        h [m]; NaN where not known (Brixius, VTI and Turnage are then empty).
    models : sequence of str
        Keys of :data:`MODEL_KEYS`.

    Returns
    -------
    CrossCheck
    """
    ci, b, d, w, s, delta, h = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (
        cone_index, width, diameter, load, slip, deflection, section_height)))
    notes = np.full(ci.shape, "", dtype=object)

    def note(mask, text):
        mask = np.broadcast_to(mask, ci.shape)
        notes[mask] = np.where(notes[mask] == "", text, notes[mask] + "; " + text)

    values = {}
    with np.errstate(all="ignore"):
        if "wismer-luth" in models:
            cn = cim.wismer_luth_numeric(ci, b, d, w)
            values["wismer_luth_numeric"] = cn
            values["wismer_luth_motion_resistance"] = cim.wismer_luth_towed_force(cn) * w
            values["wismer_luth_net_pull"] = cim.wismer_luth_net_pull(cn, s) * w
            values["wismer_luth_torque"] = cim.wismer_luth_torque(cn, s) * w * (0.5 * d - delta)
        no_h = np.isnan(h)
        for key in NEEDS_SECTION_HEIGHT:
            if key in models:
                note(no_h, f"{SHORT[key]}: needs section_height")
        if "brixius" in models:
            bn = cim.brixius_numeric(ci, b, d, w, delta, h)
            values["brixius_numeric"] = bn
            values["brixius_gross_traction"] = cim.brixius_gross_traction(bn, s) * w
            values["brixius_motion_resistance"] = cim.brixius_motion_resistance(bn, s) * w
            values["brixius_net_traction"] = cim.brixius_net_traction(bn, s) * w
        if "vti" in models:
            deep = ~no_h & ~(delta < h)
            note(deep, f"VTI: δ ≥ h (deflection at or beyond the "
                       "section height, outside (1 − δ/h)^1.5)")
            nc = cim.vti_numeric(cim.vti_numeric_zero_slip(ci, b, d, w, delta, h), b, d)
            values["vti_numeric"] = nc
            mr = cim.vti_motion_resistance(nc)
            values["vti_motion_resistance"] = mr * w
            values["vti_original_motion_resistance"] = cim.vti_original_motion_resistance(nc) * w
            values["vti_net_pull"] = cim.vti_gross_traction_cap(
                cim.vti_net_pull(nc, s, b, d), mr) * w
            note(~(s > 0) & ~np.isnan(nc), VTI_NO_PULL_TOWED)
        if "turnage" in models:
            values["turnage_numeric"] = cim.turnage_numeric(ci, b, d, w, delta, h)
    return CrossCheck(values, notes)


# --------------------------------------------------------------------------- case tables

#: The note on a cone index that was not given but inverted from q for the models.
CI_FROM_Q = "cross-check: CI = (q + 0.6)/0.7 kgf/cm² from eq. 31 inverted (an estimate)"
CI_OUTSIDE_FIT = "that CI lies outside 2.5–4.7 kgf/cm², the range eq. 31 was fitted on"
#: What every cross-check value assumes, for the ``cross_check_assumptions`` column.
CROSS_CHECK_ASSUMPTIONS = ("RCI = CI (the models take the rating cone index); Wismer–Luth "
                           "torque with r = D/2 − δ")


def cross_check_cone_index(table):
    """The CI the cone-index models use [Pa] and where it was inverted from q (eq. 31).

    The row's own CI where given (the row, an override or Table 2); else eq. 31
    inverted from its q, an estimate. NaN for rows with an error.
    """
    v = table.values
    inverted = np.isnan(v["cone_index"]) & table.ok
    ci = np.where(inverted, eq31.cone_index_from_radial_stress(v["q"]), v["cone_index"])
    ci[~table.ok] = np.nan
    return ci, inverted


def cross_check_cases(table, result, models, slip=None):
    """The cone-index models (:func:`cross_check`) for every row.

    CI from :func:`cross_check_cone_index`; δ from ``result`` (eq. 14 at this load and
    pressure); ``slip`` [-], if given, replaces the rows' slip (an array broadcasting
    against them, e.g. a sweep for a one-row table).
    Returns ``(check, cone_index)``: the :class:`CrossCheck` with
    :data:`CI_FROM_Q` among the notes where CI was inverted (and a note where that CI
    lies outside the range eq. 31 was fitted on), and the CI used [Pa]. Rows with an
    error give NaN.
    """
    v = table.values
    ci, inverted = cross_check_cone_index(table)
    check = cross_check(ci, v["width"], v["diameter"], v["load"],
                        v["slip"] if slip is None else slip,
                        np.asarray(result.deflection, dtype=float), v["section_height"], models)
    notes = check.notes.copy()
    lo, hi = (c * KGF_CM2 for c in eq31.FIT_RANGE_KGF_CM2)
    for mask, text in ((inverted & ((ci < lo) | (ci > hi)), CI_OUTSIDE_FIT), (inverted, CI_FROM_Q)):
        mask = np.broadcast_to(mask, notes.shape)
        notes[mask] = np.where(notes[mask] == "", text, text + "; " + notes[mask])
    notes[np.broadcast_to(~table.ok, notes.shape)] = ""
    return replace(check, notes=notes), ci
