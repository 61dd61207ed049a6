"""The rules for a run's parameters that are not inputs of a case: samples, seed, slip range.

One home for ``terra predict`` (``--uncertainty``, ``--seed``), the design notebook's
parameters (``uncertainty_samples``, ``uncertainty_seed``, ``slip_range``, checked by
:func:`check_report` in the cell after the parameters cell) and the what-if panel: the
same value is refused everywhere with the same allowed text.

>>> check_samples(0, "uncertainty_samples")
Traceback (most recent call last):
...
terra.io.errors.ParameterError: uncertainty_samples = 0 is not allowed; allowed: a number of samples from 1 to 1,000,000 (e.g. 1000): a case's samples are computed together, for exact percentiles
>>> check_slip_range([0, "50 %"])
(0.0, 0.5)
"""

import numbers

from .errors import InputError, ParameterError
from .values import to_si

#: Samples per case at most. Percentiles are exact: every sample of a case is computed at
#: once (terra.uncertainty's chunks of case × sample pairs hold one case at least).
MAX_SAMPLES = 1_000_000


def samples_allowed():
    """What a number of samples may be (the text of the refusal)."""
    return (f"a number of samples from 1 to {MAX_SAMPLES:,} (e.g. 1000): a case's samples "
            "are computed together, for exact percentiles")
SEED_MAX = 2**32 - 1
SLIP_RANGE = "[low, high] with 0 ≤ low < high ≤ 1"


def _integer(value):
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_samples(value, name="uncertainty_samples"):
    """A number of uncertainty samples (an integer, 1 to :data:`MAX_SAMPLES`), or a
    ParameterError: the one rule for the command line, the notebooks and the library."""
    if not _integer(value) or not 1 <= value <= MAX_SAMPLES:
        raise ParameterError(samples_allowed(), column=name, value=value)
    return int(value)


def check_seed(value, name="uncertainty_seed", condition="", usable=True):
    """A seed of the uncertainty sample (an integer 0 to 2³² − 1), or a ParameterError.

    ``condition`` is added to the allowed text (``terra predict``: ", with --uncertainty N");
    ``usable`` False, when that condition does not hold, refuses any seed.
    """
    if not usable or not _integer(value) or not 0 <= value <= SEED_MAX:
        raise ParameterError(f"an integer 0 to {SEED_MAX}{condition}", column=name,
                             value=value)
    return int(value)


def check_slip_range(value, name="slip_range"):
    """``(low, high)`` slips [-] of a slip plot, 0 ≤ low < high ≤ 1, or a ParameterError.

    Each end is a number or a text with a unit of slip (``"50 %"``).
    """
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ParameterError(SLIP_RANGE, column=name, value=value)
    try:
        lo, hi = (to_si("slip", v) for v in value)
    except InputError:
        raise ParameterError(SLIP_RANGE, column=name, value=list(value)) from None
    if not 0.0 <= lo < hi <= 1.0:
        raise ParameterError(SLIP_RANGE, column=name, value=list(value))
    return lo, hi


def check_report(slip_range=(0.0, 1.0), uncertainty_samples=4000, uncertainty_seed=1977):
    """Check the design notebook's run parameters; the case's inputs are checked when the
    case is resolved (:func:`terra.io.cases.resolve_case`). Raises ParameterError."""
    check_slip_range(slip_range, "slip_range")
    check_samples(uncertainty_samples, "uncertainty_samples")
    check_seed(uncertainty_seed, "uncertainty_seed")


#: Pressures a selection tries at most (per axle, with per-axle pressures).
MAX_PRESSURES = 200
PRESSURE_RANGE = ("LOW:HIGH:STEP with a unit, 0 < LOW ≤ HIGH, STEP > 0, e.g. "
                  f"'0.8:2.4:0.2 kgf/cm**2' or '80kPa:240kPa:20kPa' (at most {MAX_PRESSURES} "
                  "pressures)")


def check_pressures(text, name="--pressures"):
    """The pressures [Pa] of ``LOW:HIGH:STEP`` (ends included), each end with its unit or
    one unit after the step; a ParameterError naming ``name`` otherwise."""
    return check_range(text, "inflation_pressure", name, PRESSURE_RANGE, MAX_PRESSURES,
                       positive=True)


def check_range(text, field, name, allowed, maximum, positive=False):
    """The SI values of input ``field`` that ``LOW:HIGH:STEP`` gives (ends included; each
    end with its unit, or one unit after the step), at most ``maximum`` of them, LOW > 0
    when ``positive``; a ParameterError naming ``name`` with ``allowed`` otherwise."""
    import numpy as np

    parts = str(text).split(":")
    if len(parts) != 3:
        raise ParameterError(allowed, column=name, value=text)
    last = parts[2].strip()
    number = last.split()[0] if last.split() else ""
    unit = last[len(number):].strip()
    try:
        float(number)
    except ValueError:              # the step has its unit attached ("20kPa"): each its own
        unit = ""
    try:
        lo, hi, step = (to_si(field, p.strip(), unit) for p in parts)
    except InputError:
        raise ParameterError(allowed, column=name, value=text) from None
    if not ((0 < lo if positive else 0 <= lo) and lo <= hi and step > 0 and np.isfinite(hi)):
        raise ParameterError(allowed, column=name, value=text)
    count = int(np.floor((hi - lo) / step * (1 + 1e-9))) + 1
    if count > maximum:
        raise ParameterError(allowed, column=name, value=text,
                             problem=f"{text!r} gives {count} values")
    return lo + step * np.arange(count)
