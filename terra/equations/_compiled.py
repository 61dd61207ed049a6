"""Compiled engine of :func:`terra.predict`: one fused numba kernel per case.

It holds no equation of its own: each line is the scalar form of a function of the
equation modules, in the same order of operations, so that the two engines agree to
rounding (tests/test_equations_compiled.py). Serial below :data:`PARALLEL_MIN_CASES` cases,
``prange`` over numba's threads above; compiled once into numba's on-disk cache; no
fast-math. How and why, with measurements: docs/model.md, "The compiled engine".
"""

import math
import os
import threading
import warnings

import numpy as np
from numba import config, njit as _njit, prange

# numba's default threading layer here is GNU OpenMP, which kills a child forked after it
# started (multiprocessing's default on Linux). Unless the user chose a layer, take a
# fork-safe one (tbb where installed, else numba's own workqueue: not safe for threads
# entering parallel code at once, which _parallel_lock prevents).
if "NUMBA_THREADING_LAYER" not in os.environ and config.THREADING_LAYER == "default":
    config.THREADING_LAYER = "forksafe"


def njit(**options):
    """numba.njit with its on-disk cache, or without it where no cache directory is
    writable (numba refuses cache=True there): then each process compiles."""
    def decorate(function):
        try:
            return _njit(cache=True, **options)(function)
        except RuntimeError as error:
            if "no locator available" not in str(error):
                raise
            if not _uncached:
                warnings.warn("numba cannot cache terra's compiled kernels here (no "
                              "writable cache directory; set NUMBA_CACHE_DIR): each process "
                              "compiles them, a few seconds on its first predict", stacklevel=3)
            _uncached.append(function.__name__)
            return _njit(**options)(function)
    return decorate


_uncached = []              # names of the kernels compiled without the cache

#: The float fields a kernel returns, one row each of its output, in this order.
FIELDS = ("sinkage", "rut_resistance", "tire_resistance", "rolling_resistance",
          "drawbar_pull", "net_drawbar_pull", "torque", "theta0", "theta1", "theta2",
          "deformed_radius", "contact_half_angle", "deflection",
          "tire_resistance_coefficient", "stiffness_ratio", "critical_pressure",
          "load_capacity", "k")
#: Inputs of a kernel, in this order: the Tire fields, the Soil fields, load, slip, k.
INPUTS = ("diameter", "width", "inflation_pressure", "carcass_pressure",
          "deflection_offset", "deflection_coefficient", "deflection_exponent",
          "hysteresis", "deflection", "rigid_rolling_resistance_coefficient",
          "radial_stress", "adhesion", "friction_angle", "shear_modulus",
          "load", "slip", "k")
#: State codes: indices into :data:`STATES` (terra.model.STATES); TOO_DEEP marks δ ≥ r
#: (refused).
RIGID, ELASTIC, FIRM, IMMOBILISED, TOO_DEEP = 0, 1, 2, 3, -1
STATES = ("rigid", "elastic", "firm", "immobilised")
#: The states as numpy's fixed-width text ('<U11', one UTF-32 code unit per character).
_STATE_TEXT = np.array(STATES)
_STATE_UNITS = _STATE_TEXT.view(np.uint32).reshape(len(STATES), -1).copy()
#: Law codes: indices into terra.equations.elastic_tire.LAWS ("1-x^k", "(1-x)^k").
LAW_POWER, LAW_COMPLEMENT = 0, 1
#: Cases from which the multi-threaded kernel is used (see the module docstring).
PARALLEL_MIN_CASES = 250_000

HALF_PI = 0.5 * np.pi
TOLERANCE = 1e-12           # _solve.RESIDUAL_TOLERANCE
MAX_ITERATIONS = 100        # _solve.MAX_ITERATIONS
BRACKET = 4 * np.finfo(float).eps
NAN = np.nan
INF = np.inf
# sin(π/4) and sin(π/2) from the C library numba and numpy call: where θ2 = 0 (a rigid
# wheel) the capacity's three sines are these, bitwise.
SIN_QUARTER_PI = math.sin(0.5 * HALF_PI)
SIN_HALF_PI = math.sin(HALF_PI)
_N_FIELDS = len(FIELDS)


@njit(error_model="numpy", inline="always")
def _shear_loss(x, em1):
    """_tools.shear_loss(x) with em1 = expm1(−x) already known (used only when |x| ≥ 1e-3)."""
    if abs(x) < 1e-3:
        return x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0)))
    return (x + em1) / x


@njit(error_model="numpy", inline="always")
def _entry_angle(load, theta2, sin2, cos2, radius, width, q, tau_m, slip, modulus):
    """θ1 solving eq. 19 on (θ2, π/2], and sin((θ1 − θ2)/2) there.

    elastic_tire.entry_angle's solve for one case: increasing_root's iteration on
    elastic_tire._residual, operation for operation. Like increasing_root it returns the
    last angle evaluated (after MAX_ITERATIONS, not the untried next step)."""
    load_scale = load / width
    v = load / (width * q * radius) - sin2
    v = min(max(v, 0.0), 1.0)
    lo = np.nextafter(theta2, INF)
    hi = HALF_PI
    x = min(max(math.asin(v), lo), hi)
    sin_half = NAN
    for iteration in range(MAX_ITERATIONS):
        # elastic_tire._residual
        sin_half = math.sin(0.5 * (x - theta2))
        cos_half = math.sqrt(1.0 - sin_half * sin_half)
        r_prime = radius * (sin2 * cos_half / sin_half + cos2)
        dr = -0.5 * radius * sin2 / (sin_half * sin_half)
        lam = slip * r_prime / modulus
        theta0 = x - theta2
        sin0 = 2.0 * sin_half * cos_half
        vers = 2.0 * sin_half * sin_half
        # _tools.shear_terms
        em1 = math.expm1(-lam * theta0)
        lam2 = lam * lam
        d = 1.0 + lam2
        share = (lam2 * vers - lam * sin0 - em1) / d
        d_theta = (lam2 * sin0 + lam * (vers + em1)) / d
        g = lam * sin0 + em1 + vers
        d_lam = -((sin0 - theta0 * (1.0 + em1)) * d - 2.0 * lam * g) / (d * d)
        value = q * sin0 + tau_m * share
        slope = dr * value + r_prime * (q * (1.0 - vers) + tau_m * (
            d_theta + d_lam * slip * dr / modulus))
        f = r_prime * value / load_scale - 1.0
        df = slope / load_scale
        # _solve.increasing_root
        if f > 0:
            hi = x
        if f < 0:
            lo = x
        if abs(f) <= TOLERANCE or (hi - lo) <= BRACKET * max(abs(hi), 1e-300) \
                or iteration == MAX_ITERATIONS - 1:
            return x, sin_half
        step = x - f / df
        if step > lo and step < hi:
            x = step
        else:
            x = 0.5 * (lo + hi)
    return x, sin_half


@njit(error_model="numpy", inline="always")
def _case(out, i, diameter, width, inflation, carcass, offset, coefficient, exponent,
          hysteresis, direct_deflection, direct_coefficient, q, adhesion, friction,
          modulus, load, slip, k, law):
    """Every Result field of one case into out[:, i]; returns the state code."""
    radius = 0.5 * diameter
    tan_phi = math.tan(friction)
    tau_m = adhesion + q * tan_phi                           # soil.max_shear_stress
    # model.rigid_ground: hard_ground eqs. 14 and 16 unless given directly
    k1 = NAN
    if math.isnan(direct_deflection) or math.isnan(direct_coefficient):
        # numpy's x ** 1.0 is x exactly: skip the pow of the torus estimate's α = 1
        stiffness = carcass + inflation
        k1 = coefficient / (stiffness if exponent == 1.0 else stiffness ** exponent)
    deflection = direct_deflection
    if math.isnan(direct_deflection):
        deflection = offset + k1 * load
    rigid_coefficient = direct_coefficient
    if math.isnan(direct_coefficient):
        rigid_coefficient = 0.5 * hysteresis * k1 * load ** 2 / load
    half_angle = math.acos(1.0 - deflection / radius)      # hard_ground.contact_half_angle
    ratio = (carcass + inflation) / q                      # elastic_tire.stiffness_ratio
    factor = 0.0                                           # elastic_tire.deformation_factor
    if ratio < 1.0:
        if law == LAW_POWER:
            factor = 1.0 - ratio ** k
        else:
            factor = (1.0 - ratio) ** k
    theta2 = half_angle * factor                           # eq. 17
    f_prime = rigid_coefficient * factor                   # eq. 29

    # capacity: eq. 19 at θ1 = π/2 (elastic_tire.supported_load)
    t0 = HALF_PI - theta2
    if theta2 == 0.0:
        sin2, cos2 = 0.0, 1.0
        h0 = SIN_QUARTER_PI
        rp = radius * SIN_QUARTER_PI / h0
        s0 = SIN_HALF_PI
    else:
        sin2 = math.sin(theta2)
        cos2 = math.cos(theta2)
        h0 = math.sin(0.5 * t0)
        rp = radius * math.sin(0.5 * (HALF_PI + theta2)) / h0
        s0 = math.sin(t0)
    lam = slip * rp / modulus
    vers = 2.0 * (h0 * h0)
    em1 = math.expm1(-lam * t0)
    lam2 = lam * lam
    share = (lam2 * vers - lam * s0 - em1) / (1.0 + lam2)
    capacity = rp * width * (q * s0 + tau_m * share)

    firm = load <= 2.0 * radius * width * q * sin2           # elastic_tire.firm_load
    h = NAN                                                  # sin(θ0/2) once solved
    if firm:
        theta1 = theta2
    elif load <= capacity:
        theta1, h = _entry_angle(load, theta2, sin2, cos2, radius, width, q, tau_m, slip,
                                 modulus)
    else:
        theta1 = NAN

    f_load = f_prime * load
    if math.isnan(theta1):
        state = IMMOBILISED
    elif ratio >= 1.0:
        state = RIGID
    elif theta1 == theta2:
        state = FIRM
    else:
        state = ELASTIC
    if not (deflection < radius):
        state = TOO_DEEP

    theta0 = theta1 - theta2                                  # eq. 20
    if math.isnan(theta1):
        r_prime = sinkage = rut = pull = torque = NAN
    elif theta0 == 0.0:
        # firm ground: Janosi–Hanamoto shear along the chord at Coulomb's τf (σ = W/(bL))
        length = 2.0 * radius * sin2                       # elastic_tire.firm_contact_length
        sigma = load / (width * length)                    # elastic_tire.firm_normal_stress
        tau_f = adhesion + sigma * tan_phi
        x = slip * length / modulus
        pull = width * tau_f * length * _shear_loss(x, math.expm1(-x))
        torque = radius * cos2 * pull                      # elastic_tire.firm_axle_torque
        r_prime = INF
        sinkage = rut = 0.0
    else:
        # elastic_tire.performance: eqs. 18, 21–23 and 28; h = sin(0.5 (θ1 − θ2)) is the
        # solver's last, and sin(0.5 (θ1 + θ2)) is h again for a rigid wheel (θ2 = 0)
        r_prime = radius * (h if theta2 == 0.0 else math.sin(0.5 * (theta1 + theta2))) / h
        lam = slip * r_prime / modulus
        s0 = math.sin(theta0)
        vers = 2.0 * (h * h)
        em1 = math.expm1(-lam * theta0)
        lam2 = lam * lam
        d_theta = (lam2 * s0 + lam * (vers + em1)) / (1.0 + lam2)
        pull = r_prime * width * tau_m * d_theta - r_prime * width * q * vers
        arm = radius * sin2
        arm_terms = 0.0
        if arm != 0.0:
            arm_terms = arm * (em1 + lam * s0 - lam * (vers + em1) / math.tan(0.5 * theta0)
                               - 2.0 * lam * lam) / (1.0 + lam * lam)
        x = lam * theta0
        bracket = r_prime * theta0 * _shear_loss(x, em1) + arm_terms
        torque = width * r_prime * tau_m * bracket
        sinkage = r_prime * vers
        rut = r_prime * width * q * vers

    out[0, i] = sinkage
    out[1, i] = rut
    out[2, i] = 0.0 + f_load                                 # f′W
    out[3, i] = rut + f_load                                 # eq. 30
    out[4, i] = pull
    out[5, i] = pull - f_load
    out[6, i] = torque
    out[7, i] = theta0
    out[8, i] = theta1
    out[9, i] = theta2
    out[10, i] = r_prime
    out[11, i] = half_angle
    out[12, i] = deflection
    out[13, i] = f_prime
    out[14, i] = ratio
    out[15, i] = q - carcass                                 # elastic_tire.critical_pressure
    out[16, i] = capacity
    out[17, i] = k
    return state


@njit(error_model="numpy", inline="always")
def _at(a, i):
    """a[i], or a[0] for an input given once for every case."""
    return a[0] if a.shape[0] == 1 else a[i]


@njit(error_model="numpy", inline="always")
def _run_case(out, state, text, i, D, b, pi, p0, d0, a1, al, a2, dl, rw, q, c, phi, K, W, s,
              k, law):
    code = _case(out, i, _at(D, i), _at(b, i), _at(pi, i), _at(p0, i), _at(d0, i),
                 _at(a1, i), _at(al, i), _at(a2, i), _at(dl, i), _at(rw, i), _at(q, i),
                 _at(c, i), _at(phi, i), _at(K, i), _at(W, i), _at(s, i), _at(k, i),
                 _at(law, i))
    state[i] = code
    if code >= 0:
        for j in range(_STATE_UNITS.shape[1]):
            text[i, j] = _STATE_UNITS[code, j]


# nogil: two threads computing parts (terra.partitioned.on_threads) run their kernels at
# once; the kernels touch only the arrays they are given
@njit(error_model="numpy", nogil=True)
def _serial(out, state, text, D, b, pi, p0, d0, a1, al, a2, dl, rw, q, c, phi, K, W, s, k,
            law):
    for i in range(state.shape[0]):
        _run_case(out, state, text, i, D, b, pi, p0, d0, a1, al, a2, dl, rw, q, c, phi, K, W,
                  s, k, law)


@njit(error_model="numpy", parallel=True, nogil=True)
def _parallel(out, state, text, D, b, pi, p0, d0, a1, al, a2, dl, rw, q, c, phi, K, W, s, k,
              law):
    for i in prange(state.shape[0]):
        _run_case(out, state, text, i, D, b, pi, p0, d0, a1, al, a2, dl, rw, q, c, phi, K, W,
                  s, k, law)


_parallel_lock = threading.Lock()


def _flat(value, size):
    """A C-contiguous float64 1-D array: length 1 (one value for all) or ``size``."""
    value = np.asarray(value, dtype=float)
    if value.size == 1:
        return np.array([value.flat[0]])
    flat = np.ravel(value)
    if flat.size != size:
        raise ValueError("inputs must be broadcast to one shape first")
    if not flat.flags.writeable or not flat.flags.c_contiguous:
        flat = flat.copy()
    return flat


def evaluate(shape, inputs, law_codes, parallel=None):
    """Every float field and the state code of each case.

    Parameters
    ----------
    shape : tuple
        The broadcast shape of the cases.
    inputs : sequence of array_like
        The :data:`INPUTS` in order, each of ``shape`` or a single value (array_like of
        size 1); NaN in the optional Tire fields means "not given", as in predict.
    law_codes : array_like of int
        :data:`LAW_POWER` or :data:`LAW_COMPLEMENT`, of ``shape`` or one code.
    parallel : bool, optional
        Force the multi-threaded (True) or serial (False) kernel; by default it is used
        from :data:`PARALLEL_MIN_CASES` cases on.

    Returns
    -------
    values : ndarray
        ``(len(FIELDS), n)`` floats, row j for ``FIELDS[j]``, n = prod(shape).
    state : ndarray
        n int8 codes (RIGID, ELASTIC, FIRM, IMMOBILISED or TOO_DEEP).
    text : ndarray
        The n states by name, as ``np.array(STATES)[state]`` (empty where TOO_DEEP).
    """
    size = int(np.prod(shape, dtype=np.int64))
    args = [_flat(v, size) for v in inputs]
    codes = np.asarray(law_codes, dtype=np.int64)
    codes = np.array([codes.flat[0]]) if codes.size == 1 else np.ascontiguousarray(codes.ravel())
    args.append(codes)
    values = np.empty((_N_FIELDS, size))
    state = np.empty(size, dtype=np.int8)
    text = np.zeros((size, _STATE_UNITS.shape[1]), dtype=np.uint32)
    if parallel is None:
        parallel = size >= PARALLEL_MIN_CASES
    if parallel and _parallel_lock.acquire(blocking=False):
        try:
            _parallel(values, state, text, *args)
        finally:
            _parallel_lock.release()
    else:
        _serial(values, state, text, *args)
    return values, state, text.view(_STATE_TEXT.dtype).reshape(size)
