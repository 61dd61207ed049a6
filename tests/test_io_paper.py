"""The bundled estimates agree with the methods their `method` column names."""

import numpy as np
from numpy.testing import assert_allclose

from terra.equations import hard_ground
from terra.io import paper


def test_torus_estimates_follow_from_table1():
    for tire in paper.tire_ids():
        v = paper.tire_values(tire)
        est = hard_ground.torus_estimate(v["diameter"].value, v["width"].value)
        assert v["deflection_coefficient"].source == "estimate"
        assert_allclose(v["deflection_coefficient"].value, est["coefficient"], rtol=1e-5)
        assert v["deflection_offset"].value == est["offset"] == 0.0
        assert v["deflection_exponent"].value == est["exponent"] == 1.0


def test_hysteresis_gives_the_assumed_rigid_ground_coefficient():
    """a2 was chosen for R0/W = 0.03 at the Table 1 load and pressure (eq. 16)."""
    for tire in paper.tire_ids():
        v = {n: x.value for n, x in paper.tire_values(tire).items()}
        consts = (v["deflection_coefficient"], v["deflection_exponent"],
                  v["carcass_pressure"], v["inflation_pressure"])
        r0 = hard_ground.rolling_resistance(v["load"], *consts, v["hysteresis"])
        assert_allclose(r0 / v["load"], 0.03, rtol=1e-5)
        a2 = hard_ground.hysteresis_from_coefficient(0.03, v["load"], *consts)
        assert_allclose(a2, v["hysteresis"], rtol=1e-5)


def test_every_id_has_its_estimates():
    est = paper.estimates()
    assert set(est["source"]) <= {"estimate", "assumption"}
    assert np.all(est["method"].str.len() > 10)
    for tire in paper.tire_ids():
        assert {"carcass_pressure", "hysteresis"} <= set(paper.tire_values(tire))
    for soil in paper.soil_ids():
        assert paper.soil_values(soil)["shear_modulus"].source == "assumption"
