"""The cone-index models engineers use today, beside Fujimoto's prediction.

This layer wires :mod:`terra.equations.cone_index_models` together for a set of cases and
names each model's columns and units; it holds no equation of its own. Every model takes
the same case: cone index CI, section width b, diameter D, load W, slip s, the
rigid-ground deflection δ at this load and pressure (eq. 14, as Fujimoto's model uses it)
and the section height h. The models want the rating cone index RCI; terra passes CI
(RCI = CI is an assumption). Where an input lies outside a model's domain that model's
values are NaN and :attr:`CrossCheck.notes` says why; nothing else is affected.
:func:`minimum_cone_index` gives the three peers' mobility limits the same way.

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
from .equations import cone_index_limits as limits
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
#: The note where VTI's (1 − δ/h)^1.5 has no value.
VTI_DEEP = "VTI: δ ≥ h (deflection at or beyond the section height, outside (1 − δ/h)^1.5)"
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


def _add_note(notes, mask, text):
    """Append ``text`` (a string, or one per element of ``mask``) to ``notes`` where masked."""
    mask = np.broadcast_to(mask, notes.shape)
    text = np.asarray(text, dtype=object)
    notes[mask] = np.where(notes[mask] == "", text, notes[mask] + "; " + text)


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
        _add_note(notes, mask, text)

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
            note(deep, VTI_DEEP)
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


# ----------------------------------------------------------------------- mobility limits

#: {model: (column, SI unit, description)}: each peer's mobility limit
#: (:func:`minimum_cone_index`). Turnage gives no pull, so it has none.
PEER_LIMIT_COLUMNS = {
    "wismer-luth": ("wismer_luth_minimum_cone_index", "Pa",
                    "Wismer–Luth: smallest CI at which the net pull reaches required_pull "
                    "at some slip up to maximum_slip"),
    "brixius": ("brixius_minimum_cone_index", "Pa",
                "Brixius: smallest CI at which the net traction reaches required_pull "
                "at some slip up to maximum_slip"),
    "vti": ("vti_minimum_cone_index", "Pa",
            "VTI: smallest RCI (CI taken for it) at which the capped net pull reaches "
            "required_pull at some slip up to maximum_slip"),
}
#: Each limit's (cone index, ceiling of the ratio) from (ρ, s_max, b, d, W, δ, h).
_LIMITS = {
    "wismer-luth": lambda r, s, b, d, w, delta, h: (
        limits.wismer_luth_minimum_cone_index(r, s, b, d, w), limits.wismer_luth_ceiling(s)),
    "brixius": lambda r, s, b, d, w, delta, h: (
        limits.brixius_minimum_cone_index(r, s, b, d, w, delta, h), limits.brixius_ceiling(s)),
    "vti": lambda r, s, b, d, w, delta, h: (
        limits.vti_minimum_cone_index(r, s, b, d, w, delta, h), limits.vti_ceiling(s, b, d)),
}
_PULL = {"wismer-luth": "net pull", "brixius": "net traction", "vti": "net pull"}


def minimum_cone_index(required_pull, maximum_slip, width, diameter, load, deflection,
                       section_height, models=MODEL_KEYS):
    """Each peer's mobility limit: the smallest CI at which its net pull ratio reaches
    required_pull / W at some slip 0 < s ≤ maximum_slip (:mod:`.equations.cone_index_limits`).

    Where a model never reaches the ratio at any CI (at or above its ceiling at that
    slip), or lacks an input, its value is NaN and the case's note says why; a
    required_pull below 0 or a maximum_slip outside (0, 1] empties every model's value.

    The 14.00-24 10PR tire under 2600 kgf, δ = 7 cm, pulling 0.1 W at up to 20 % slip,
    and pulling 0.7 W, beyond what Brixius gives at 20 % slip:

    >>> from terra.units import KGF, KGF_CM2
    >>> c = minimum_cone_index([0.1, 0.7] * np.array(2600 * KGF), 0.2, 0.367, 1.326,
    ...                        2600 * KGF, 0.07, 0.3582)
    >>> [[round(float(v / KGF_CM2), 2) for v in c.values[k]] for k, _, _ in
    ...  PEER_LIMIT_COLUMNS.values()]
    [[4.32, 66.86], [2.96, nan], [3.6, 13.43]]
    >>> c.notes[1]
    'Brixius: net traction ratio never reaches 0.7 at s ≤ 0.2 (at most 0.684 at any CI)'

    Parameters
    ----------
    required_pull : array_like
        The net pull the tire must make, P_req [N], ≥ 0.
    maximum_slip : array_like
        The most slip counted as moving, s_max [-], in (0, 1].
    width, diameter, load, deflection, section_height : array_like
        b, D [m], W [N], δ [m] and h [m] (NaN where not known), as in :func:`cross_check`.
    models : sequence of str
        Keys of :data:`MODEL_KEYS`; those without a limit contribute nothing.

    Returns
    -------
    CrossCheck
        Values keyed by the columns of :data:`PEER_LIMIT_COLUMNS` [Pa].
    """
    pull, smax, b, d, w, delta, h = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (
        required_pull, maximum_slip, width, diameter, load, deflection, section_height)))
    notes = np.full(pull.shape, "", dtype=object)
    bad_pull, bad_slip = ~(pull >= 0), ~((smax > 0) & (smax <= 1))
    _add_note(notes, bad_pull, [f"required_pull = {v:g} N is not allowed (≥ 0 N)"
                                for v in pull[bad_pull]])
    _add_note(notes, bad_slip, [f"maximum_slip = {v:g} is not allowed (0 < s ≤ 1)"
                                for v in smax[bad_slip]])
    ok = ~bad_pull & ~bad_slip
    rho, smax = np.where(ok, pull / w, np.nan), np.where(ok, smax, np.nan)
    no_h, values = np.isnan(h), {}
    with np.errstate(all="ignore"):
        for key, (column, _, _) in PEER_LIMIT_COLUMNS.items():
            if key not in models:
                continue
            valid = ~np.isnan(rho)
            if key in NEEDS_SECTION_HEIGHT:
                _add_note(notes, no_h, f"{SHORT[key]}: needs section_height")
                valid &= ~no_h
            if key == "vti":
                deep = ~no_h & ~(delta < h)
                _add_note(notes, deep, VTI_DEEP)
                valid &= ~deep
            values[column], ceiling = _LIMITS[key](rho, smax, b, d, w, delta, h)
            ceiling = np.broadcast_to(ceiling, rho.shape)
            never = valid & ~(rho < ceiling)
            _add_note(notes, never, [
                f"{SHORT[key]}: {_PULL[key]} ratio never reaches {r:.3g} at s ≤ {s:.3g} "
                f"(at most {c:.3g} at any CI)"
                for r, s, c in zip(rho[never], smax[never], ceiling[never])])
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
