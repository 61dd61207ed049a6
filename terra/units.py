"""The one home of units: the pint registry, the paper's unit system, and conversions.

The core works in plain SI base units (m, N, Pa, rad). Units are attached and checked at
the edges only (data files, the command line, notebook parameters), through this module.

>>> round(KGF, 5), KGF_CM2
(9.80665, 98066.5)
>>> round(to_paper(98066.5, "Pa")[0], 12), to_paper(98066.5, "Pa")[1]
(1.0, 'kgf/cm**2')
>>> convert([1.0, 2.0], "kgf", "N")
array([ 9.80665, 19.6133 ])
"""

import os

import numpy as np
import pint

# Parsing pint's definitions costs ~0.6 s per process (every report kernel pays it);
# the on-disk cache brings that to ~0.02 s. Without a writable home for the cache
# (no HOME, read-only file system) the definitions are parsed every time.
_cache = ":auto:" if os.access(os.path.expanduser("~"), os.W_OK) else None
try:
    ureg = pint.UnitRegistry(cache_folder=_cache)
except OSError:
    ureg = pint.UnitRegistry()
Q_ = ureg.Quantity

#: One kilogram-force [N] and one kgf/cm² [Pa], the paper's force and stress units.
KGF = float(Q_(1.0, "kgf").to("N").magnitude)
KGF_CM2 = float(Q_(1.0, "kgf/cm**2").to("Pa").magnitude)

#: SI unit → the paper's unit (kgf, cm, kgf/cm², kgf·m, degrees).
PAPER_UNITS = {"m": "cm", "N": "kgf", "N*m": "kgf*m", "Pa": "kgf/cm**2", "rad": "deg",
               "1/m": "1/cm"}
#: SI units as shown in report tables (prefixed so that the numbers read easily).
SI_DISPLAY = {"Pa": "kPa", "N": "kN", "N*m": "kN*m"}


def paper_unit(si_unit):
    """The paper's unit for an SI unit (unchanged when the paper has none of its own)."""
    return PAPER_UNITS.get(si_unit, si_unit)


def convert(values, unit, target):
    """Values from ``unit`` to ``target`` as floats (arrays stay arrays)."""
    values = np.asarray(values, dtype=float)
    if not unit or unit == target:
        return values
    return Q_(values, unit).to(target).magnitude


def to_paper(value, si_unit):
    """An SI value in the paper's unit: ``(number, unit)``."""
    target = paper_unit(si_unit)
    return float(convert(value, si_unit, target)), target


def pretty(unit):
    """A pint unit string as a reader writes it: ``kgf/cm**2`` → ``kgf/cm²``."""
    if not unit:
        return "–"
    return (unit.replace("**2", "²").replace("**3", "³").replace("*", "·")
            .replace("deg", "°").replace("**1", ""))
