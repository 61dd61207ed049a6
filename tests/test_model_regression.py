"""Regression pins: every Table 1 tire on every Table 2 soil, towed (s = 0) and at s = 1.

These are not physics checks (see test_equations.py): they pin terra's current answers,
with the bundled estimates for what the paper does not give, so that any change to them
is seen and made on purpose. The pins are in tests/data/regression_paper_matrix.csv.

After a deliberate change, regenerate the file from the repository root with::

    .venv/bin/python -m tests.test_regression --regenerate

and commit it with the change that moved the numbers, saying why.
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from terra.io import paper
from terra.io.cases import predict_case

PINS = Path(__file__).with_name("data") / "regression_paper_matrix.csv"
SLIPS = (0.0, 1.0)
FIELDS = ("sinkage", "rut_resistance", "tire_resistance", "rolling_resistance", "drawbar_pull",
          "net_drawbar_pull",
          "torque", "theta0", "theta1", "theta2", "deformed_radius", "contact_half_angle",
          "deflection", "tire_resistance_coefficient", "stiffness_ratio", "critical_pressure",
          "load_capacity")
RTOL = 1e-9
#: Absolute floor, far below any printed digit (N, N·m, m): the towed tire's torque is
#: a rounding-level remainder of eq. 28 (±1e-11 N·m) that any refactor may move.
ATOL = {"torque": 1e-6, "drawbar_pull": 1e-6}


def current():
    """The matrix as terra computes it now, one row per (tire, soil, slip), SI units."""
    rows = []
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            for slip in SLIPS:
                res = predict_case({"tire": tire, "soil": soil, "slip": slip})
                rows.append({"tire": tire, "soil": soil, "slip": slip, "state": res.state,
                             "law": res.law, **{name: getattr(res, name) for name in FIELDS}})
    return pd.DataFrame(rows)


def _read_pins():
    return pd.read_csv(PINS, dtype={"tire": str, "soil": str, "state": str, "law": str})


# One xdist worker: the module's fixtures computed once.
pytestmark = pytest.mark.xdist_group("regression")


@pytest.fixture(scope="module")
def frames():
    return _read_pins(), current()


def test_matrix_covers_every_combination(frames):
    pinned, _ = frames
    assert len(pinned) == len(paper.tire_ids()) * len(paper.soil_ids()) * len(SLIPS) == 208
    keys = set(zip(pinned.tire, pinned.soil, pinned.slip))
    assert keys == {(t, s, x) for t in paper.tire_ids() for s in paper.soil_ids() for x in SLIPS}


def test_states_unchanged(frames):
    pinned, now = frames
    changed = pinned.state.values != now.state.values
    assert not changed.any(), pinned[changed][["tire", "soil", "slip", "state"]].assign(
        now=now.state[changed]).to_string()
    assert (pinned.law == now.law).all()


@pytest.mark.parametrize("name", FIELDS)
def test_values_unchanged(frames, name):
    pinned, now = frames
    np.testing.assert_allclose(now[name].to_numpy(float), pinned[name].to_numpy(float),
                               rtol=RTOL, atol=ATOL.get(name, 0.0), equal_nan=True, err_msg=name)


def regenerate():
    PINS.parent.mkdir(exist_ok=True)
    current().to_csv(PINS, index=False, float_format="%.17g")
    print(f"wrote {PINS} ({len(_read_pins())} rows)")


if __name__ == "__main__":
    if sys.argv[1:] != ["--regenerate"]:
        sys.exit("usage: python -m tests.test_regression --regenerate")
    regenerate()
