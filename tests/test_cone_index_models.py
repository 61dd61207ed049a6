"""Cone-index tire models against their printed formulas (see docs/cross-check.md).

Expected values are recomputed here with plain ``math`` from the published equations,
never by calling terra; terra's vectorised functions must match them to 1e-12.
Inputs: tires of Fujimoto's Table 1 (h = (D − rim)/2, rim in inches), CI from Table 2's
range in kgf/cm², loads in kgf, converted to SI in the test only.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from terra.equations import cone_index_models as cim

from conftest import KGF, KGF_CM2

TIGHT = 1e-12
INCH = 0.0254

# (D [m], b [m], rim [in], CI [kgf/cm²], W [kgf], δ [m]) from Table 1 (D, b, rim, W) and
# Table 2's CI range (2.5–4.7); δ is a plausible hard-ground deflection, not the paper's.
# The first is the 14.00-24 10PR case; the others vary every input so no term can hide.
CASES = [
    (1.326, 0.367, 24, 4.0, 2600.0, 0.07),    # 14.00-24 10PR
    (1.107, 0.463, 20, 2.5, 2600.0, 0.05),    # 18-20 10PR
    (1.636, 0.757, 25, 4.7, 5000.0, 0.11),    # 64×31-25 12PR G29, b/d ≈ 0.46
]
SLIPS = [0.2, 1.0, 0.05]


def si(case):
    """(CI [Pa], b, d, W [N], δ, h [m]) for a case."""
    d, b, rim, ci, w, delta = case
    return ci * KGF_CM2, b, d, w * KGF, delta, (d - rim * INCH) / 2


def all_inputs():
    return [(c, s) for c in CASES for s in SLIPS]


# ------------------------------------------------------------------- hand references

def ref_cn(ci, b, d, w):
    return ci * b * d / w


def ref_wl(ci, b, d, w, s):
    cn = ref_cn(ci, b, d, w)
    tf = 1.2 / cn + 0.04
    q = 0.75 * (1 - math.exp(-0.3 * cn * s))
    return cn, tf, q, q - tf


def ref_brixius(ci, b, d, w, delta, h, s):
    bn = ci * b * d / w * (1 + 5 * delta / h) / (1 + 3 * b / d)
    gt = 0.88 * (1 - math.exp(-0.1 * bn)) * (1 - math.exp(-7.5 * s)) + 0.04
    mr = 1 / bn + 0.04 + 0.5 * s / math.sqrt(bn)
    return bn, gt, mr, gt - mr


def ref_vti(ci, b, d, w, delta, h, s):
    ncz = ci * b * d / (w * (1 - delta / h) ** 1.5)
    nc = ncz / (1 + b / d) ** 0.75
    ssp = 21 / nc ** 2.5 + 0.005
    dp = 0.5 * math.log10(s / ssp) * (1 + b / d) ** 0.25
    mr18 = 5.07 / nc ** 1.71 + 0.011
    mr0 = 12 / nc ** 2 + 0.007
    return ncz, nc, ssp, dp, mr18, mr0


def ref_turnage(ci, b, d, w, delta, h):
    return ci * b * d / w * math.sqrt(delta / h) / (1 + b / (2 * d))


# -------------------------------------------------------------- equations by hand

def test_reference_case_values():
    """The brief's case, pinned to hand arithmetic so the references are sane too."""
    ci, b, d, w, delta, h = si(CASES[0])
    assert h == pytest.approx(0.3582, abs=1e-12)
    assert ref_cn(ci, b, d, w) == pytest.approx(4.0 * 36.7 * 132.6 / 2600, rel=TIGHT)
    assert float(cim.wismer_luth_numeric(ci, b, d, w)) == pytest.approx(7.4868, rel=1e-12)


@pytest.mark.parametrize("case, s", all_inputs())
def test_wismer_luth(case, s):
    ci, b, d, w, _, _ = si(case)
    cn, tf, q, p = ref_wl(ci, b, d, w, s)
    assert_allclose(cim.wismer_luth_numeric(ci, b, d, w), cn, rtol=TIGHT)
    assert_allclose(cim.wismer_luth_towed_force(cn), tf, rtol=TIGHT)
    assert_allclose(cim.wismer_luth_torque(cn, s), q, rtol=TIGHT)
    assert_allclose(cim.wismer_luth_net_pull(cn, s), p, rtol=TIGHT)


@pytest.mark.parametrize("case, s", all_inputs())
def test_brixius(case, s):
    ci, b, d, w, delta, h = si(case)
    bn, gt, mr, nt = ref_brixius(ci, b, d, w, delta, h, s)
    assert_allclose(cim.brixius_numeric(ci, b, d, w, delta, h), bn, rtol=TIGHT)
    assert_allclose(cim.brixius_gross_traction(bn, s), gt, rtol=TIGHT)
    assert_allclose(cim.brixius_motion_resistance(bn, s), mr, rtol=TIGHT)
    assert_allclose(cim.brixius_net_traction(bn, s), nt, rtol=TIGHT)


@pytest.mark.parametrize("case, s", all_inputs())
def test_vti(case, s):
    ci, b, d, w, delta, h = si(case)
    ncz, nc, ssp, dp, mr18, mr0 = ref_vti(ci, b, d, w, delta, h, s)
    assert_allclose(cim.vti_numeric_zero_slip(ci, b, d, w, delta, h), ncz, rtol=TIGHT)
    assert_allclose(cim.vti_numeric(ncz, b, d), nc, rtol=TIGHT)
    assert_allclose(cim.vti_zero_pull_slip(nc), ssp, rtol=TIGHT)
    assert_allclose(cim.vti_net_pull(nc, s, b, d), dp, rtol=TIGHT)
    assert_allclose(cim.vti_motion_resistance(nc), mr18, rtol=TIGHT)
    assert_allclose(cim.vti_original_motion_resistance(nc), mr0, rtol=TIGHT)


@pytest.mark.parametrize("case", CASES)
def test_turnage(case):
    ci, b, d, w, delta, h = si(case)
    assert_allclose(cim.turnage_numeric(ci, b, d, w, delta, h),
                    ref_turnage(ci, b, d, w, delta, h), rtol=TIGHT)


# ------------------------------------------------------------ units and identities

@pytest.mark.parametrize("case", CASES)
def test_numerics_are_dimensionless(case):
    """kgf/cm² with cm and kgf gives the same numerics as Pa with m and N."""
    d, b, rim, ci, w, delta = case
    h = (d - rim * INCH) / 2
    cgs = (ci, 100 * b, 100 * d, w, 100 * delta, 100 * h)
    mks = si(case)
    for f in (cim.brixius_numeric, cim.vti_numeric_zero_slip, cim.turnage_numeric):
        assert_allclose(f(*cgs), f(*mks), rtol=TIGHT)
    assert_allclose(cim.wismer_luth_numeric(*cgs[:4]), cim.wismer_luth_numeric(*mks[:4]),
                    rtol=TIGHT)
    # and not by accident: mixing units changes the numeric by the factor
    assert_allclose(cim.wismer_luth_numeric(ci, b, d, w),
                    cim.wismer_luth_numeric(*cgs[:4]) * 1e-4, rtol=TIGHT)


def test_broadcasting_shapes():
    ci, b, d, w, delta, h = si(CASES[0])
    cis = ci * np.linspace(0.5, 1.5, 4)[:, None]           # (4, 1)
    slips = np.array([0.05, 0.2, 0.5, 1.0, 0.1])           # (5,)
    ws = w * np.array([[0.8, 1.0, 1.2, 1.4, 1.6]])         # (1, 5)
    cn = cim.wismer_luth_numeric(cis, b, d, ws)
    bn = cim.brixius_numeric(cis, b, d, ws, delta, h)
    nc = cim.vti_numeric(cim.vti_numeric_zero_slip(cis, b, d, ws, delta, h), b, d)
    outs = [cn, cim.wismer_luth_towed_force(cn), cim.wismer_luth_torque(cn, slips),
            cim.wismer_luth_net_pull(cn, slips), bn, cim.brixius_gross_traction(bn, slips),
            cim.brixius_motion_resistance(bn, slips), cim.brixius_net_traction(bn, slips),
            nc, cim.vti_zero_pull_slip(nc), cim.vti_net_pull(nc, slips, b, d),
            cim.vti_motion_resistance(nc), cim.vti_original_motion_resistance(nc),
            cim.vti_gross_traction_cap(cim.vti_net_pull(nc, slips, b, d),
                                       cim.vti_motion_resistance(nc)),
            cim.turnage_numeric(cis, b, d, ws, delta, h)]
    for out in outs:
        assert np.shape(out) == (4, 5)
    # every element equals its scalar computation
    i, j = 2, 3
    _, _, _, p = ref_wl(float(cis[i, 0]), b, d, float(ws[0, j]), slips[j])
    assert_allclose(cim.wismer_luth_net_pull(cn, slips)[i, j], p, rtol=TIGHT)
    # list inputs work too
    assert cim.wismer_luth_numeric([ci, ci], [b, b], d, w).shape == (2,)


def test_vti_nan_outside_domain():
    ci, b, d, w, _, h = si(CASES[0])
    ncz = cim.vti_numeric_zero_slip(ci, b, d, w, np.array([0.5 * h, h, 1.2 * h]), h)
    assert np.isfinite(ncz[0]) and np.isnan(ncz[1]) and np.isnan(ncz[2])
    nc = float(cim.vti_numeric(ncz[0], b, d))
    dp = cim.vti_net_pull(nc, np.array([0.0, -0.1, 0.2]), b, d)
    assert np.isnan(dp[0]) and np.isnan(dp[1]) and np.isfinite(dp[2])
    assert np.isnan(cim.vti_net_pull(float(cim.vti_numeric(ncz[1], b, d)), 0.2, b, d))


@pytest.mark.parametrize("case", CASES)
def test_brixius_plus_004_in_both(case):
    """NT/W at s = 0 is −1/Bn exactly: the +0.04 cancels; a dropped 0.04 would not."""
    ci, b, d, w, delta, h = si(case)
    bn = float(cim.brixius_numeric(ci, b, d, w, delta, h))
    assert_allclose(cim.brixius_net_traction(bn, 0.0), -1.0 / bn, rtol=TIGHT)
    assert_allclose(cim.brixius_gross_traction(bn, 0.0), 0.04, rtol=TIGHT)
    s = 0.3
    assert_allclose(cim.brixius_net_traction(bn, s),
                    cim.brixius_gross_traction(bn, s) - cim.brixius_motion_resistance(bn, s),
                    rtol=TIGHT)


@pytest.mark.parametrize("case", CASES)
def test_wismer_luth_net_pull_at_zero_slip(case):
    ci, b, d, w, _, _ = si(case)
    cn = float(cim.wismer_luth_numeric(ci, b, d, w))
    assert cim.wismer_luth_torque(cn, 0.0) == 0.0
    assert_allclose(cim.wismer_luth_net_pull(cn, 0.0), -(1.2 / cn + 0.04), rtol=TIGHT)


@pytest.mark.parametrize("case", CASES)
def test_vti_net_pull_zero_at_ssp(case):
    ci, b, d, w, delta, h = si(case)
    nc = float(cim.vti_numeric(cim.vti_numeric_zero_slip(ci, b, d, w, delta, h), b, d))
    ssp = float(cim.vti_zero_pull_slip(nc))
    assert abs(float(cim.vti_net_pull(nc, ssp, b, d))) < 1e-15
    assert cim.vti_net_pull(nc, 0.5 * ssp, b, d) < 0 < cim.vti_net_pull(nc, 2 * ssp, b, d)
    # one decade of slip above Ssp adds 0.5 (1 + b/d)^0.25
    assert_allclose(cim.vti_net_pull(nc, 10 * ssp, b, d), 0.5 * (1 + b / d) ** 0.25,
                    rtol=TIGHT)


def test_vti_gross_traction_cap():
    dp = np.array([0.3, 0.9, 1.5, np.nan, 0.2])
    mr = np.array([0.1, 0.2, 0.1, 0.1, np.nan])
    capped = cim.vti_gross_traction_cap(dp, mr)
    assert_allclose(capped[:3], [0.3, 0.8, 0.9], rtol=TIGHT)
    assert np.isnan(capped[3]) and np.isnan(capped[4])
    # the capped gross traction DP + MR never exceeds 1
    assert np.all((capped + mr)[:3] <= 1.0 + 1e-15)


def test_registry():
    assert set(cim.MODELS) == {"wismer-luth", "brixius", "vti", "turnage"}
    for key, model in cim.MODELS.items():
        assert model.label and model.source and model.fitted_note
        assert model.fitted_slip is None or (
            len(model.fitted_slip) == 2 and 0 <= model.fitted_slip[0] < model.fitted_slip[1])
        if model.fitted_slip is None:
            assert "not stated in the sources at hand" in model.fitted_note
    assert cim.MODELS["wismer-luth"].needs_section_height is False
    assert all(cim.MODELS[k].needs_section_height for k in ("brixius", "vti", "turnage"))
    with pytest.raises(Exception):
        cim.MODELS["vti"].label = "x"                    # frozen
