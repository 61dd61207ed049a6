"""Elastic tire on yielding cohesive soil, Fujimoto (1977), eqs. 17–30 (Fig. 14).

The contact AB is an arc of radius r′ ≥ r about O′: entry B on the undeformed circle at
θ1 ahead of the vertical through the axle O, exit A at θ2 behind it. The tire then acts
as a rigid wheel of radius r′ over the central angle θ0 = θ1 − θ2, so eqs. 19 and 21–23
are eqs. 7–9 and 11 with r′ for r; only the torque about the axle (eq. 28) is new.

The 14.00-24 10PR tire (r = 0.663 m, b = 0.367 m; p0 = 0.5, pi = 1.2 kgf/cm², δ = 7 cm
on rigid ground), towed under 2600 kgf on q = 2.10 kgf/cm²: the critical pressure is
q − p0 = 1.6 kgf/cm² > pi, so the tire deforms; θ2 = θm (1 − x^1.5) with x = 1.7/2.1,
and at s = 0 eq. 19 reads W = b q r (sin θ1 + sin θ2).

>>> import numpy as np
>>> from terra.units import KGF, KGF_CM2
>>> from terra.equations.hard_ground import contact_half_angle
>>> r, b, q, tau_m, K = 0.663, 0.367, 2.10 * KGF_CM2, 1.204 * KGF_CM2, 0.015
>>> round(float(critical_pressure(q, 0.5 * KGF_CM2)) / KGF_CM2, 4)
1.6
>>> x = stiffness_ratio(0.5 * KGF_CM2, 1.2 * KGF_CM2, q)
>>> theta_m = contact_half_angle(0.07, r)
>>> theta2 = exit_angle(theta_m, x)
>>> round(float(theta2 / theta_m), 4), round(float(1 - x ** 1.5), 4)
(0.2716, 0.2716)
>>> theta1, capacity = entry_angle(2600 * KGF, theta2, r, b, q, tau_m, 0.0, K)
>>> round(float(b * q * r * (np.sin(theta1) + np.sin(theta2))) / KGF, 1)
2600.0
>>> r_prime, z0 = deformed_radius(theta1, theta2, r), sinkage(theta1, theta2, r)
>>> round(float(r_prime), 4), round(float(z0), 4)
(1.2771, 0.0454)
"""

import numpy as np

from . import rigid_wheel
from ._solve import increasing_root
from ._tools import HALF_PI, shear_loss, shear_terms, versine

#: The laws g(x) of eqs. 17 and 29, by name; x = (p0 + pi)/q < 1 (g = 0 for x ≥ 1).
#: Both are reconstructions (docs/model.md): the printed forms are illegible in the scan.
LAWS = {
    "1-x^k": lambda x, k: 1.0 - x ** k,
    "(1-x)^k": lambda x, k: (1.0 - x) ** k,
}
DEFAULT_LAW = "1-x^k"
#: The experimental exponent used for the paper's predictions.
DEFAULT_EXPONENT = 1.5


def stiffness_ratio(carcass_pressure, inflation_pressure, radial_stress):
    """x = (p0 + pi)/q [-], tire stiffness over soil strength; x ≥ 1 is a rigid wheel."""
    return (np.asarray(carcass_pressure) + inflation_pressure) / radial_stress


def critical_pressure(radial_stress, carcass_pressure):
    """Critical inflation pressure q − p0 [Pa]: at or above it the tire is rigid."""
    return np.asarray(radial_stress) - carcass_pressure


def deformation_factor(ratio, law=DEFAULT_LAW, k=DEFAULT_EXPONENT):
    r"""g(x) of eqs. 17 and 29: 1 on rigid ground (x → 0), 0 for a rigid wheel (x ≥ 1).

    Parameters
    ----------
    ratio : array_like
        x = (p0 + pi)/q [-].
    law : str or array_like of str
        A key of :data:`LAWS`: ``"1-x^k"`` (default) or ``"(1-x)^k"``; an array of names
        broadcasts against ``ratio`` (one law per case).
    k : array_like
        Experimental exponent [-], 1.5 in the paper.
    """
    x = np.asarray(ratio, dtype=float)
    names = np.asarray(law)
    unknown = sorted(set(np.unique(names).tolist()) - set(LAWS))
    if unknown:
        raise ValueError(f"law = {unknown[0]!r} is not known; allowed: "
                         + ", ".join(map(repr, LAWS)))
    xm = np.minimum(x, 1.0)
    if names.ndim == 0:
        g = LAWS[str(names)](xm, k)
    else:
        g = np.zeros(np.broadcast_shapes(x.shape, names.shape, np.shape(k)))
        for name in np.unique(names):
            g = np.where(names == name, LAWS[str(name)](xm, k), g)
    return np.where(x < 1.0, g, 0.0)


def exit_angle(contact_half_angle, ratio, law=DEFAULT_LAW, k=DEFAULT_EXPONENT):
    r"""Exit angle θ2 behind the vertical through the axle, Fujimoto (1977), eq. 17.

    .. math:: \theta_2 = \theta_m\, g\!\left(\frac{p_0 + p_i}{q}\right)

    Parameters
    ----------
    contact_half_angle : array_like
        θm on rigid ground at the same load [rad].
    ratio, law, k
        As :func:`deformation_factor`.

    Returns
    -------
    ndarray
        θ2 [rad]; 0 when p0 + pi ≥ q.
    """
    return np.asarray(contact_half_angle) * deformation_factor(ratio, law, k)


def deformed_radius(theta1, theta2, radius):
    r"""Radius of the contact arc AB, r′, Fujimoto (1977), eq. 18.

    .. math:: r' = r \frac{\sin\frac{\theta_1 + \theta_2}{2}}{\sin\frac{\theta_1 - \theta_2}{2}}

    Parameters
    ----------
    theta1, theta2 : array_like
        Entry and exit angles at the axle [rad], θ1 > θ2 ≥ 0.
    radius : array_like
        Undeformed radius, r [m].

    Returns
    -------
    ndarray
        r′ [m]; r′ = r when θ2 = 0.
    """
    return np.asarray(radius) * np.sin(0.5 * (np.asarray(theta1) + theta2)) \
        / np.sin(0.5 * (np.asarray(theta1) - theta2))


def contact_angle(theta1, theta2):
    """Central angle of the arc AB seen from O′, θ0 = θ1 − θ2 [rad], eq. 20."""
    return np.asarray(theta1) - theta2


def axle_offset(theta1, theta2, radius):
    r"""Distance between the axle O and the arc's centre O′, Fujimoto (1977), eq. 25.

    .. math:: \overline{OO'} = \frac{r \sin\theta_2}{\sin(\theta_0/2)}

    Returns OO′ [m].
    """
    return np.asarray(radius) * np.sin(theta2) / np.sin(0.5 * contact_angle(theta1, theta2))


def supported_load(theta1, theta2, radius, width, radial_stress, max_shear_stress, slip,
                   shear_modulus):
    r"""Vertical load carried with entry angle θ1, W, Fujimoto (1977), eq. 19.

    .. math::
        W = r' b \tau_m \left[\xi\sin\theta_0 + (1-\cos\theta_0)
            - \frac{\lambda'\sin\theta_0 - \cos\theta_0 + e^{-\lambda'\theta_0}}{1+\lambda'^2}\right],
        \quad \lambda' = s r'/K

    Parameters
    ----------
    theta1, theta2 : array_like
        Entry and exit angles [rad].
    radius, width : array_like
        r, b [m].
    radial_stress, max_shear_stress : array_like
        q, τm [Pa].
    slip : array_like
        s [-].
    shear_modulus : array_like
        K [m].

    Returns
    -------
    ndarray
        W [N]; at s = 0 it equals b q r (sin θ1 + sin θ2).
    """
    return rigid_wheel.supported_load(contact_angle(theta1, theta2),
                                      deformed_radius(theta1, theta2, radius), width,
                                      radial_stress, max_shear_stress, slip, shear_modulus)


def drawbar_pull(theta1, theta2, radius, width, radial_stress, max_shear_stress, slip,
                 shear_modulus):
    r"""Drawbar pull, P′, Fujimoto (1977), eq. 21: eq. 8 with r′ and λ′ = s r′/K.

    .. math::
        P' = r' b \tau_m \left[\sin\theta_0 + \xi(\cos\theta_0 - 1)
            - \frac{\lambda'\cos\theta_0 + \sin\theta_0 - \lambda' e^{-\lambda'\theta_0}}{1+\lambda'^2}\right]

    Parameters as :func:`supported_load`. Returns P′ [N].
    """
    return rigid_wheel.drawbar_pull(contact_angle(theta1, theta2),
                                    deformed_radius(theta1, theta2, radius), width,
                                    radial_stress, max_shear_stress, slip, shear_modulus)


def rut_resistance(theta1, theta2, radius, width, radial_stress):
    r"""Rolling resistance from rut formation, R′1, Fujimoto (1977), eq. 22.

    .. math:: R'_1 = r' b q (1 - \cos\theta_0)

    Returns R′1 [N].
    """
    return rigid_wheel.rut_resistance(contact_angle(theta1, theta2),
                                      deformed_radius(theta1, theta2, radius), width,
                                      radial_stress)


def sinkage(theta1, theta2, radius):
    r"""Rut depth, z′0, Fujimoto (1977), eq. 23.

    .. math:: z'_0 = r' (1 - \cos\theta_0) = r (\cos\theta_2 - \cos\theta_1)

    Returns z′0 [m].
    """
    return rigid_wheel.sinkage(contact_angle(theta1, theta2),
                               deformed_radius(theta1, theta2, radius))


def axle_torque(theta1, theta2, radius, width, max_shear_stress, slip, shear_modulus):
    r"""Driving torque about the axle O, T′, Fujimoto (1977), eq. 28 (integral 24).

    .. math::
        T' = b r' \tau_m \Big[ r'\theta_0 - r\sin\theta_2 \sin\theta_0 \cot\tfrac{\theta_0}{2}
             + r\sin\theta_2(\cos\theta_0 - 1) - \tfrac{r'}{\lambda'}(1 - e^{-\lambda'\theta_0})
             + r\sin\theta_2\cot\tfrac{\theta_0}{2}
               \frac{\lambda'\cos\theta_0 + \sin\theta_0 - \lambda' e^{-\lambda'\theta_0}}{1+\lambda'^2}
             + r\sin\theta_2 \frac{\lambda'\sin\theta_0 - \cos\theta_0 + e^{-\lambda'\theta_0}}{1+\lambda'^2}
             \Big]

    The first two and third terms are summed exactly as −2 r sin θ2 (sin θ0 cot(θ0/2) =
    1 + cos θ0) to avoid a cancellation. With θ2 = 0 this is eq. 10.

    Parameters
    ----------
    theta1, theta2 : array_like
        Entry and exit angles [rad].
    radius, width : array_like
        r, b [m].
    max_shear_stress : array_like
        τm [Pa].
    slip : array_like
        s [-].
    shear_modulus : array_like
        K [m].

    Returns
    -------
    ndarray
        T′ [N·m]; 0 at s = 0.
    """
    theta0 = contact_angle(theta1, theta2)
    return _axle_torque(theta0, deformed_radius(theta1, theta2, radius),
                        np.asarray(radius) * np.sin(theta2), width, max_shear_stress, slip,
                        shear_modulus)


def _axle_torque(theta0, r_prime, arm, width, max_shear_stress, slip, shear_modulus):
    """Eq. 28 from θ0, r′ and arm = r sin θ2.

    The terms in r sin θ2 are summed exactly into
    r sin θ2 [e^(−λ′θ0) − 1 + λ′ sin θ0 − λ′(e^(−λ′θ0) − cos θ0) cot(θ0/2) − 2λ′²]/(1 + λ′²),
    using sin θ0 cot(θ0/2) = 1 + cos θ0, so T′ = 0 exactly at s = 0.
    """
    lam = rigid_wheel.slip_number(slip, r_prime, shear_modulus)
    theta0 = np.asarray(theta0, dtype=float)
    em1 = np.expm1(-lam * theta0)
    vers = versine(theta0)
    with np.errstate(divide="ignore", invalid="ignore"):
        arm_terms = np.where(
            arm == 0.0, 0.0,
            arm * (em1 + lam * np.sin(theta0) - lam * (vers + em1) / np.tan(0.5 * theta0)
                   - 2.0 * lam * lam) / (1.0 + lam * lam))
    bracket = r_prime * theta0 * shear_loss(lam * theta0) + arm_terms
    return np.asarray(width) * r_prime * max_shear_stress * bracket


def performance(theta1, theta2, radius, width, radial_stress, max_shear_stress, slip,
                shear_modulus, firm_shear_strength):
    """Eqs. 18, 20–23 and 28 at once, the arc's geometry computed once.

    Returns a dict: ``theta0`` [rad], ``deformed_radius`` [m], ``sinkage`` [m],
    ``rut_resistance`` [N], ``drawbar_pull`` [N], ``torque`` [N·m]. Where θ1 = θ2
    (the firm-ground limit) no rut forms: r′ = inf, and P′ and T′ come from
    :func:`firm_drawbar_pull` and :func:`firm_axle_torque` with the Coulomb strength
    ``firm_shear_strength`` τf [Pa] at the contact's mean normal stress
    (:func:`firm_normal_stress`); elsewhere τf is not used.
    """
    theta0 = contact_angle(theta1, theta2)
    firm = theta0 == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        r_prime = deformed_radius(theta1, theta2, radius)
        shear = (max_shear_stress, slip, shear_modulus)
        pull = rigid_wheel.drawbar_pull(theta0, r_prime, width, radial_stress, *shear)
        torque = _axle_torque(theta0, r_prime, np.asarray(radius) * np.sin(theta2), width,
                              *shear)
        sinkage = rigid_wheel.sinkage(theta0, r_prime)
        rut = rigid_wheel.rut_resistance(theta0, r_prime, width, radial_stress)
        firm_shear = (firm_shear_strength, slip, shear_modulus)
        firm_pull = firm_drawbar_pull(theta2, radius, width, *firm_shear)
        firm_torque = firm_axle_torque(theta2, radius, width, *firm_shear)
    return {
        "theta0": theta0,
        "deformed_radius": np.where(firm, np.inf, r_prime),
        "sinkage": np.where(firm, 0.0, sinkage),
        "rut_resistance": np.where(firm, 0.0, rut),
        "drawbar_pull": np.where(firm, firm_pull, pull),
        "torque": np.where(firm, firm_torque, torque),
    }


def firm_load(theta2, radius, width, radial_stress):
    """Load 2 r b q sin θ2 [N] below which no rut forms (firm-ground limit, θ1 → θ2)."""
    return 2.0 * np.asarray(radius) * width * radial_stress * np.sin(theta2)


def firm_contact_length(theta2, radius):
    """Length L = 2 r sin θ2 [m] of the flat contact on firm ground (no rut)."""
    return 2.0 * np.asarray(radius) * np.sin(theta2)


def firm_normal_stress(load, theta2, radius, width):
    r"""Mean normal stress on the flat contact on firm ground, σ = W/(b L) [Pa].

    At or below :func:`firm_load` the soil does not yield, so σ ≤ q; at the firm-ground
    limit σ = q. Infinite where θ2 = 0 (no flat contact: never firm).
    """
    with np.errstate(divide="ignore"):
        return np.asarray(load) / (np.asarray(width) * firm_contact_length(theta2, radius))


def firm_drawbar_pull(theta2, radius, width, shear_strength, slip, shear_modulus):
    r"""Drawbar pull on firm ground: Janosi–Hanamoto shear along the flat contact.

    .. math:: P' = b L \tau_f \left[1 - \frac{K}{sL}\left(1 - e^{-sL/K}\right)\right],
              \quad L = 2 r \sin\theta_2, \quad \tau_f = c' + \sigma \tan\varphi'

    with j = s x from the front of the contact. The soil does not yield, so its strength
    is Coulomb's at the mean normal stress σ = W/(b L) (:func:`firm_normal_stress`), not τm;
    P′ ≤ b L τf = c′ b L + W tan φ′. At W = :func:`firm_load`, σ = q and τf = τm, and P′
    is the θ0 → 0 limit of eq. 21: continuous across the boundary.

    Parameters
    ----------
    theta2 : array_like
        θ2 [rad].
    radius, width : array_like
        r, b [m].
    shear_strength : array_like
        τf [Pa] (:func:`terra.equations.soil.max_shear_stress` at σ).
    slip : array_like
        s [-].
    shear_modulus : array_like
        K [m].

    Returns
    -------
    ndarray
        P′ [N]; 0 at s = 0.
    """
    length = firm_contact_length(theta2, radius)
    x = np.asarray(slip) * length / shear_modulus
    return np.asarray(width) * shear_strength * length * shear_loss(x)


def firm_axle_torque(theta2, radius, width, shear_strength, slip, shear_modulus):
    r"""Torque about the axle on firm ground.

    .. math:: T' = r \cos\theta_2 \, P'

    The tangential stress acts along the flat chord at depth r cos θ2 below the axle;
    arguments as :func:`firm_drawbar_pull`. Returns T′ [N·m].
    """
    return np.asarray(radius) * np.cos(theta2) * firm_drawbar_pull(
        theta2, radius, width, shear_strength, slip, shear_modulus)


def tire_resistance_coefficient(rigid_ground_coefficient, ratio, law=DEFAULT_LAW,
                                k=DEFAULT_EXPONENT):
    r"""Coefficient of rolling resistance from tire deformation, f′, Fujimoto (1977), eq. 29.

    .. math:: f' = \frac{a_1 a_2 W}{2 (p_0 + p_i)^\alpha}\, g\!\left(\frac{p_0+p_i}{q}\right)
              = \frac{R_0}{W}\, g(x)

    Parameters
    ----------
    rigid_ground_coefficient : array_like
        R0/W on rigid ground at this load and pressure (eq. 16) [-].
    ratio, law, k
        As :func:`deformation_factor`.

    Returns
    -------
    ndarray
        f′ [-]; 0 when p0 + pi ≥ q, R0/W as q → ∞.
    """
    return np.asarray(rigid_ground_coefficient) * deformation_factor(ratio, law, k)


def rolling_resistance(rut_resistance, tire_resistance_coefficient, load):
    r"""Total rolling resistance, R′, Fujimoto (1977), eq. 30.

    .. math:: R' = R'_1 + f' W

    Returns R′ [N].
    """
    return np.asarray(rut_resistance) + np.asarray(tire_resistance_coefficient) * load


def net_drawbar_pull(drawbar_pull, tire_resistance_coefficient, load):
    r"""Pull left after the tire's own deformation resistance.

    .. math:: P'_{net} = P' - f' W

    The paper's P′ (eq. 21) balances the soil forces only: towed it is −R′1, not −R′
    (eq. 30). P′ − f′W is −R′ exactly at s = 0. Returns [N].
    """
    return np.asarray(drawbar_pull) - np.asarray(tire_resistance_coefficient) * load


def _residual(theta1, theta2, radius, sin2, cos2, radial_stress, max_shear_stress, slip,
              shear_modulus, load_scale):
    """W(θ1)/W − 1 and its slope in θ1, with load_scale = W / b.

    Written for speed: one sine, one square root and one exponential per evaluation,
    using r′ = r (sin θ2 cot(θ0/2) + cos θ2), which is eq. 18 expanded.
    """
    sin_half = np.sin(0.5 * (theta1 - theta2))
    cos_half = np.sqrt(1.0 - sin_half * sin_half)
    r_prime = radius * (sin2 * cos_half / sin_half + cos2)
    dr = -0.5 * radius * sin2 / (sin_half * sin_half)
    lam = slip * r_prime / shear_modulus
    theta0 = theta1 - theta2
    sin0 = 2.0 * sin_half * cos_half
    vers = 2.0 * sin_half * sin_half
    share, d_theta, d_lam = shear_terms(theta0, lam, sin0, vers)
    value = radial_stress * sin0 + max_shear_stress * share
    slope = dr * value + r_prime * (radial_stress * (1.0 - vers) + max_shear_stress * (
        d_theta + d_lam * slip * dr / shear_modulus))
    return r_prime * value / load_scale - 1.0, slope / load_scale


def entry_angle(load, theta2, radius, width, radial_stress, max_shear_stress, slip,
                shear_modulus):
    """Entry angle θ1 carrying ``load``: eq. 19 solved on θ2 < θ1 ≤ π/2.

    Returns
    -------
    theta1 : ndarray
        θ1 [rad]; θ2 where the load is at or below :func:`firm_load` (no rut), NaN
        where it exceeds the capacity (immobilised).
    capacity : ndarray
        W(θ1 = π/2) [N], the largest load the soil carries within the model.
    """
    args = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (
        load, theta2, radius, width, radial_stress, max_shear_stress, slip, shear_modulus)))
    load, theta2, radius, width, radial_stress, max_shear_stress, slip, shear_modulus = args
    capacity = supported_load(HALF_PI, theta2, radius, width, radial_stress, max_shear_stress,
                              slip, shear_modulus)
    firm = load <= firm_load(theta2, radius, width, radial_stress)
    solvable = ~firm & (load <= capacity)
    theta1 = np.where(firm, theta2, np.nan)
    if solvable.any():
        # only the cases with a rut go to the solver; the others are settled already
        w, t2, r, b, q, tau, s, k = (a[solvable] for a in (
            load, theta2, radius, width, radial_stress, max_shear_stress, slip, shear_modulus))
        # the towed tire's exact root (sin θ1 = W/(b q r) − sin θ2) bounds the slipping one above
        guess = np.arcsin(np.clip(w / (b * q * r) - np.sin(t2), 0.0, 1.0))
        theta1[solvable], _ = increasing_root(
            _residual, np.nextafter(t2, np.inf), HALF_PI, guess,
            args=(t2, r, np.sin(t2), np.cos(t2), q, tau, s, k, w / b))
    return theta1, capacity
