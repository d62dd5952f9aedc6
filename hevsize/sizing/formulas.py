"""Analytic sizing formulas: power, torque, ratios, battery energy and mass closure.

Pure functions of the glider (`hevsize.roadload.Glider`), the traction geometry
(`hevsize.vehicle.Traction`) and the target. They give the first-cut component sizes of
the sizing pipeline; the forward model of `hevsize.performance` then verifies them.
Every force is evaluated with the road-load functions of `hevsize.roadload` (one
definition of the road load in the code base); the equations are collected in
``docs/performance.md``.

Conventions: SI throughout; ``efficiency_frac`` is the efficiency of the path from the
source shaft (engine or machine) to the wheels, so a returned power is a *shaft* power
(wheel power / efficiency). Speeds are vehicle speeds; a "base speed" is the vehicle speed
at which the source reaches its corner (end of constant torque) through its ratio.

References
----------
.. [1] M. Ehsani, Y. Gao, S. Longo, K. M. Ebrahimi, *Modern Electric, Hybrid Electric, and
   Fuel Cell Vehicles*, 3rd ed., CRC Press, 2018, ch. 2 (vehicle performance: maximum
   speed, gradeability, acceleration) and ch. 4 (electric vehicles: traction motor power
   rating from the acceleration time, two-regime motor characteristic with base speed).
.. [2] T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, SAE International, 1992,
   ISBN 978-1-56091-199-9, ch. 1 (dynamic axle loads) and ch. 2 (power-limited and
   traction-limited acceleration).
.. [3] R. N. Jazar, *Vehicle Dynamics: Theory and Application*, Springer, 2008,
   doi:10.1007/978-0-387-74244-1, ch. 2, eqs. (2.116)-(2.120) (traction-limited 0-100 km/h
   time of front- and four-wheel drive) and (2.121)-(2.122) (axle loads on a grade).
.. [4] H. Naunheimer, B. Bertsche, J. Ryborz, W. Novak, *Automotive Transmissions*, 2nd ed.,
   Springer, 2011, doi:10.1007/978-3-642-16214-5, ch. 4 (overall ratio spread, top and
   first gear, ratio series).
.. [5] L. Guzzella, A. Sciarretta, *Vehicle Propulsion Systems*, 3rd ed., Springer, 2013,
   doi:10.1007/978-3-642-35913-2, sec. 2.1 (mass closure: component masses feed the road
   load).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike
from scipy import integrate, optimize

from hevsize import units
from hevsize.coastdown import road_load_coefficients
from hevsize.components.transmission import geometric_ratios, progressive_ratios
from hevsize.roadload import (
    FloatArray,
    Floats,
    Glider,
    grade_force_n,
    rolling_force_n,
    tractive_force_n,
)
from hevsize.sizing.mass import MassClosure as MassClosure
from hevsize.sizing.mass import MassVerdict as MassVerdict
from hevsize.sizing.mass import close_mass as close_mass

G = units.STANDARD_GRAVITY_M_PER_S2

#: Names of the driven-axle choices of the traction formulas.
DrivenAxles = Literal["front", "rear", "both"]
_DRIVEN: tuple[str, ...] = ("front", "rear", "both")
_ACCEL_MODELS: tuple[str, ...] = ("ehsani", "exact")


def _floats(x: ArrayLike) -> FloatArray:
    return np.asarray(x, dtype=np.float64)


def _check_model(model: str, valid: tuple[str, ...]) -> None:
    if model not in valid:
        raise ValueError(f"unknown model {model!r}; valid models: {', '.join(valid)}")


# --- acceleration and passing power ------------------------------------------------------


def mean_road_load_power_w(
    glider: Glider, initial_speed_m_per_s: ArrayLike, final_speed_m_per_s: ArrayLike
) -> FloatArray:
    """Time-averaged level-road load power during a constant-power acceleration [W].

    Parameters
    ----------
    glider
        Road-load parameters (test mass, ``crr``, drag area, ``f1``, head wind).
    initial_speed_m_per_s, final_speed_m_per_s
        Speeds at the start and end of the acceleration [m/s], ``v1 < v2``.

    Returns
    -------
    numpy.ndarray
        ``P̄_rl`` [W].

    Notes
    -----
    With the coast-down form ``F_rl = F0 + F1 v + F2 v²`` (`road_load_coefficients`) and
    the zeroth-order constant-power motion, in which the time spent per speed interval is
    ``dt ∝ v dv``, the time average of ``F_rl v`` is

    .. math:: \\bar P_{rl} = \\frac{2}{v_2^2 - v_1^2}
              \\left[\\frac{F_0}{3}\\Delta v^3 + \\frac{F_1}{4}\\Delta v^4
              + \\frac{F_2}{5}\\Delta v^5\\right],
              \\qquad \\Delta v^n = v_2^n - v_1^n.

    For ``v1 = 0`` this is ``(2/3) m g C_rr v_f + (1/2) F_1 v_f² + (1/5) ρ C_d A v_f³``,
    the road-load terms of Ehsani et al. [1]_ ch. 4 (motor power rating).
    """
    v1, v2 = _floats(initial_speed_m_per_s), _floats(final_speed_m_per_s)
    f0, f1, f2 = road_load_coefficients(glider)
    integral = f0 * (v2**3 - v1**3) / 3.0 + f1 * (v2**4 - v1**4) / 4.0 + f2 * (v2**5 - v1**5) / 5.0
    return np.asarray(2.0 * integral / (v2**2 - v1**2), dtype=np.float64)


def acceleration_power_w(
    glider: Glider,
    final_speed_m_per_s: ArrayLike,
    accel_time_s: ArrayLike,
    *,
    base_speed_m_per_s: ArrayLike,
    efficiency_frac: Floats = 1.0,
    model: str = "ehsani",
) -> FloatArray:
    """Source power for a 0-to-`final_speed` time with a two-regime source [W].

    Parameters
    ----------
    glider
        Road-load parameters; the inertia uses ``glider.effective_mass_kg``.
    final_speed_m_per_s
        Target speed v_f [m/s] (27.78 m/s for 0-100 km/h).
    accel_time_s
        Target time t_a [s].
    base_speed_m_per_s
        Vehicle speed v_b at which the source leaves constant torque [m/s],
        ``0 < v_b <= v_f``.
    efficiency_frac
        Source-to-wheel efficiency η [-].
    model
        ``"ehsani"`` (closed form below, default) or ``"exact"`` (root of
        `ideal_acceleration_time_s` = t_a by Brent's method; road load integrated exactly).

    Returns
    -------
    numpy.ndarray
        Peak power of the source [W]; ``inf`` where (model ``"exact"``) no power suffices.

    Notes
    -----
    A source with constant wheel force ``ηP/v_b`` up to ``v_b`` and constant power ``ηP``
    above reaches ``v_f`` without road load in ``t_a = m_e (v_f² + v_b²)/(2ηP)``. Adding
    the time-averaged road-load power (`mean_road_load_power_w`) gives Ehsani et al. [1]_
    ch. 4 (traction motor power rating; the 2/3 and 1/5 factors):

    .. math:: P = \\frac{1}{\\eta}\\left[\\frac{m_e}{2 t_a}(v_f^2 + v_b^2)
              + \\tfrac23 m g C_{rr} v_f + \\tfrac15 \\rho C_d A v_f^3\\right]

    (plus ``F_1 v_f²/2`` when ``f1 != 0``). Ehsani writes the wheel power; dividing
    the whole bracket by η gives the shaft power. Assumptions: level road, the traction
    limit not reached, no gear shifts, the road-load average taken over the constant-power
    motion (the constant-force phase is short for small v_b/v_f). The "exact" model
    removes the last approximation; their difference is a test.
    """
    _check_model(model, _ACCEL_MODELS)
    vf, ta, vb = _floats(final_speed_m_per_s), _floats(accel_time_s), _floats(base_speed_m_per_s)
    if model == "exact":
        exact = np.vectorize(
            lambda v, t, b, eta: _exact_power_w(glider, v, t, b, eta), otypes=[np.float64]
        )
        return np.asarray(exact(vf, ta, vb, efficiency_frac), dtype=np.float64)
    inertia = glider.effective_mass_kg * (vf**2 + vb**2) / (2.0 * ta)
    return np.asarray((inertia + mean_road_load_power_w(glider, 0.0, vf)) / efficiency_frac)


def ideal_acceleration_time_s(
    glider: Glider,
    power_w: float,
    final_speed_m_per_s: float,
    *,
    base_speed_m_per_s: float,
    initial_speed_m_per_s: float = 0.0,
    efficiency_frac: float = 1.0,
    grade_frac: float = 0.0,
) -> float:
    """Acceleration time of an ideal two-regime source against the full road load [s].

    Parameters
    ----------
    glider
        Road-load parameters.
    power_w
        Source peak power P [W].
    final_speed_m_per_s, initial_speed_m_per_s
        End and start speeds [m/s].
    base_speed_m_per_s
        Corner vehicle speed v_b [m/s] (0 or below the start speed: constant power).
    efficiency_frac
        Source-to-wheel efficiency η [-].
    grade_frac
        Constant road grade [-].

    Returns
    -------
    float
        ``t`` [s]; ``inf`` when the wheel force falls to the road load before `final_speed`.

    Notes
    -----
    .. math:: t = \\int_{v_1}^{v_2} \\frac{m_e\\,dv}{F_w(v) - F_{rl}(v)}, \\qquad
              F_w = \\eta P / \\max(v, v_b)

    with ``F_rl`` from `hevsize.roadload.tractive_force_n` at zero acceleration,
    integrated by adaptive Gauss-Kronrod quadrature (`scipy.integrate.quad`) with a
    breakpoint at v_b. The exact counterpart of `acceleration_power_w` and
    `passing_time_s` (Gillespie [2]_ ch. 2, power-limited acceleration).
    """
    v1, v2 = float(initial_speed_m_per_s), float(final_speed_m_per_s)
    corner = max(float(base_speed_m_per_s), 1e-9)

    def net_force_n(v: float) -> float:
        wheel = efficiency_frac * power_w / max(v, corner)
        return wheel - float(tractive_force_n(glider, max(v, 1e-9), 0.0, grade_frac))

    check = np.linspace(v1, v2, 201)
    if min(net_force_n(float(v)) for v in check) <= 0.0:
        return math.inf
    points = [corner] if v1 < corner < v2 else None
    value, _ = integrate.quad(
        lambda v: glider.effective_mass_kg / net_force_n(v), v1, v2, points=points, limit=200
    )
    return float(value)


def _exact_power_w(glider: Glider, vf: float, ta: float, vb: float, eta: float) -> float:
    """Root of ``ideal_acceleration_time_s(P) = ta`` bracketed from the closed form."""
    guess = float(acceleration_power_w(glider, vf, ta, base_speed_m_per_s=vb, efficiency_frac=eta))

    def excess_time_s(power: float) -> float:
        time = ideal_acceleration_time_s(
            glider, power, vf, base_speed_m_per_s=vb, efficiency_frac=eta
        )
        return min(time, 1e6) - ta

    low, high = 0.5 * guess, 2.0 * guess
    while excess_time_s(low) < 0.0:
        low *= 0.5
    while excess_time_s(high) > 0.0:
        high *= 2.0
        if high > 1e3 * guess:
            return math.inf
    return float(optimize.brentq(excess_time_s, low, high, xtol=1e-6, rtol=1e-12))


def passing_power_w(
    glider: Glider,
    initial_speed_m_per_s: ArrayLike,
    final_speed_m_per_s: ArrayLike,
    passing_time_s: ArrayLike,
    *,
    efficiency_frac: Floats = 1.0,
) -> FloatArray:
    """Constant source power for a passing manoeuvre v1 → v2 in a given time [W].

    Parameters
    ----------
    glider
        Road-load parameters.
    initial_speed_m_per_s, final_speed_m_per_s
        v1, v2 [m/s] (22.22 and 33.33 m/s for 80-120 km/h).
    passing_time_s
        Target time t [s].
    efficiency_frac
        Source-to-wheel efficiency η [-].

    Returns
    -------
    numpy.ndarray
        ``P`` [W].

    Notes
    -----
    Constant power over the whole manoeuvre (the source is above its base speed, no gear
    shift), the road load averaged as in `mean_road_load_power_w`:

    .. math:: P = \\frac{1}{\\eta}\\left[\\frac{m_e (v_2^2 - v_1^2)}{2 t}
              + \\bar P_{rl}(v_1, v_2)\\right]

    The inverse of `passing_time_s`; Ehsani et al. [1]_ ch. 4 (same derivation as the
    0-v_f power rating, with v_b <= v1).
    """
    v1, v2, t = (
        _floats(initial_speed_m_per_s),
        _floats(final_speed_m_per_s),
        _floats(passing_time_s),
    )
    inertia = glider.effective_mass_kg * (v2**2 - v1**2) / (2.0 * t)
    return np.asarray((inertia + mean_road_load_power_w(glider, v1, v2)) / efficiency_frac)


def passing_time_s(
    glider: Glider,
    power_w: ArrayLike,
    initial_speed_m_per_s: ArrayLike,
    final_speed_m_per_s: ArrayLike,
    *,
    efficiency_frac: Floats = 1.0,
) -> FloatArray:
    """Passing time v1 → v2 of a constant-power source [s] (closed form).

    Parameters
    ----------
    glider
        Road-load parameters.
    power_w
        Source power P [W].
    initial_speed_m_per_s, final_speed_m_per_s
        v1, v2 [m/s].
    efficiency_frac
        Source-to-wheel efficiency η [-].

    Returns
    -------
    numpy.ndarray
        ``t`` [s]; ``inf`` where the mean road load takes all the power.

    Notes
    -----
    .. math:: t = \\frac{m_e (v_2^2 - v_1^2)}{2\\,(\\eta P - \\bar P_{rl}(v_1, v_2))}

    Without road load this is exact (``½ m_e Δ(v²) = η P t``); the road-load term is the
    first-order correction (the kinetic energy is delivered by the power left after the
    road load averaged over the zeroth-order motion). `ideal_acceleration_time_s` with
    ``base_speed_m_per_s = 0`` gives the exact integral.
    """
    v1, v2 = _floats(initial_speed_m_per_s), _floats(final_speed_m_per_s)
    surplus = efficiency_frac * _floats(power_w) - mean_road_load_power_w(glider, v1, v2)
    with np.errstate(divide="ignore"):
        time = glider.effective_mass_kg * (v2**2 - v1**2) / (2.0 * surplus)
    return np.asarray(np.where(surplus > 0.0, time, np.inf), dtype=np.float64)


# --- top speed, gradeability, start on grade ---------------------------------------------


def top_speed_power_w(
    glider: Glider,
    top_speed_m_per_s: ArrayLike,
    *,
    efficiency_frac: Floats = 1.0,
    grade_frac: ArrayLike = 0.0,
) -> FloatArray:
    """Source power to hold a top speed [W].

    Notes
    -----
    .. math:: P = \\frac{v}{\\eta}\\left(m g C_{rr}\\cos\\theta + F_1 v
              + \\tfrac12 \\rho C_d A v^2 + m g \\sin\\theta\\right)

    the steady road load of `hevsize.roadload.tractive_force_n` (level road by default,
    test mass). Ehsani et al. [1]_ ch. 2 (maximum speed).
    """
    speed = _floats(top_speed_m_per_s)
    force = tractive_force_n(glider, speed, 0.0, grade_frac)
    return np.asarray(force * speed / efficiency_frac, dtype=np.float64)


def grade_power_w(
    glider: Glider,
    speed_m_per_s: ArrayLike,
    grade_frac: ArrayLike,
    *,
    efficiency_frac: Floats = 1.0,
) -> FloatArray:
    """Source power to climb `grade_frac` at a steady speed, at gross mass [W].

    Notes
    -----
    .. math:: P = \\frac{v}{\\eta}\\left(m_{gross} g (C_{rr}\\cos\\theta + \\sin\\theta)
              + F_1 v + \\tfrac12 \\rho C_d A v^2\\right),
              \\qquad \\theta = \\arctan(\\text{grade})

    Gradeability targets are for the loaded vehicle, so the gross mass
    (``glider.gross_mass_kg``) is used. Ehsani et al. [1]_ ch. 2 (gradeability).
    """
    loaded = glider.with_mass(glider.gross_mass_kg)
    speed = _floats(speed_m_per_s)
    force = tractive_force_n(loaded, speed, 0.0, grade_frac)
    return np.asarray(force * speed / efficiency_frac, dtype=np.float64)


def start_grade_force_n(
    glider: Glider, grade_frac: ArrayLike, *, launch_accel_m_per_s2: ArrayLike = 0.0
) -> FloatArray:
    """Wheel force to move off on a grade at gross mass [N].

    Notes
    -----
    .. math:: F = m_{gross} g (C_{rr}\\cos\\theta + \\sin\\theta) + m_e a_{launch}

    The rolling force at the onset of motion (``sgn v = +1``, the speed-linear and drag
    terms vanish at ``v → 0``); a launch acceleration may be asked for on top.
    """
    mass = glider.gross_mass_kg
    effective = mass + glider.rotating_mass_kg
    force = (
        rolling_force_n(mass, glider.crr, grade_frac, 1.0)
        + grade_force_n(mass, grade_frac)
        + effective * _floats(launch_accel_m_per_s2)
    )
    return np.asarray(force, dtype=np.float64)


def start_grade_wheel_torque_n_m(
    glider: Glider, grade_frac: ArrayLike, *, launch_accel_m_per_s2: ArrayLike = 0.0
) -> FloatArray:
    """Total wheel torque to move off on a grade, ``m g (C_rr cosθ + sinθ) r`` [N m].

    See `start_grade_force_n`; the torque is that force times ``glider.tyre_radius_m``.
    """
    force = start_grade_force_n(glider, grade_frac, launch_accel_m_per_s2=launch_accel_m_per_s2)
    return np.asarray(force * glider.tyre_radius_m, dtype=np.float64)


# --- traction limit with weight transfer -------------------------------------------------


class TractionGeometry(Protocol):
    """What the traction formulas read from a `hevsize.vehicle.Traction`."""

    @property
    def wheelbase_m(self) -> float: ...
    @property
    def cg_height_m(self) -> float: ...
    @property
    def front_axle_load_frac(self) -> float: ...
    @property
    def tyre_road_friction(self) -> float: ...


def axle_normal_loads_n(
    mass_kg: Floats,
    traction: TractionGeometry,
    *,
    accel_m_per_s2: ArrayLike = 0.0,
    grade_frac: ArrayLike = 0.0,
    drag_n: ArrayLike = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """Front and rear normal loads with longitudinal weight transfer [N].

    Parameters
    ----------
    mass_kg
        Vehicle mass [kg].
    traction
        `hevsize.vehicle.Traction`: wheelbase L, CG height h, static front load share
        b/L (b: CG to rear axle), friction μ.
    accel_m_per_s2
        Longitudinal acceleration a [m/s²].
    grade_frac
        Road grade [-], uphill positive.
    drag_n
        Aerodynamic drag D [N], taken to act at the CG height (lift neglected).

    Returns
    -------
    tuple of numpy.ndarray
        ``(N_f, N_r)`` [N]; not clipped (``N_f < 0`` means the front wheels lift).

    Notes
    -----
    Moments about the contact patches (Gillespie [2]_ ch. 1, dynamic axle loads; Jazar
    [3]_ eqs. 2.121-2.122):

    .. math:: N_f = m g \\cos\\theta\\,\\frac{b}{L}
              - (m a + m g \\sin\\theta + D)\\,\\frac{h}{L}, \\qquad
              N_r = m g \\cos\\theta\\,\\frac{L-b}{L}
              + (m a + m g \\sin\\theta + D)\\,\\frac{h}{L}

    Rolling resistance acts at the ground and transfers no load.
    """
    grade = _floats(grade_frac)
    cos_theta = 1.0 / np.sqrt(1.0 + grade * grade)
    weight_normal = mass_kg * G * cos_theta
    transfer = (
        mass_kg * _floats(accel_m_per_s2) + grade_force_n(mass_kg, grade) + _floats(drag_n)
    ) * (traction.cg_height_m / traction.wheelbase_m)
    share = traction.front_axle_load_frac
    return weight_normal * share - transfer, weight_normal * (1.0 - share) + transfer


def traction_limited_force_n(
    mass_kg: Floats,
    traction: TractionGeometry,
    driven: str,
    *,
    effective_mass_kg: Floats | None = None,
    grade_frac: ArrayLike = 0.0,
    rolling_n: ArrayLike = 0.0,
    drag_n: ArrayLike = 0.0,
) -> FloatArray:
    """Largest tractive force the driven axle(s) can transmit, with weight transfer [N].

    Parameters
    ----------
    mass_kg
        Vehicle mass m [kg].
    traction
        Axle geometry and friction μ (`hevsize.vehicle.Traction`).
    driven
        ``"front"``, ``"rear"`` or ``"both"`` (ideal force split between the axles).
    effective_mass_kg
        m_e = m + m_r [kg]; ``None`` means ``m``.
    grade_frac, rolling_n, drag_n
        Grade [-], rolling resistance [N] and drag [N] at the operating point.

    Returns
    -------
    numpy.ndarray
        ``F_max`` [N] at the contact patches of the driven axle(s).

    Notes
    -----
    The transfer term depends on the acceleration, which depends on the force:
    ``m_e a = F − R − D − m g sinθ``. Writing ``k = m/m_e``, the transfer force is
    ``m a + m g sinθ + D = k F + c`` with ``c = (1−k)(m g sinθ + D) − k R``, linear in F,
    so ``F = μ N_axle(F)`` has the closed-form solutions

    .. math:: F_{front} = \\frac{\\mu (W_f - c\\,h/L)}{1 + \\mu k h/L}, \\qquad
              F_{rear} = \\frac{\\mu (W_r + c\\,h/L)}{1 - \\mu k h/L}, \\qquad
              F_{both} = \\mu\\, m g \\cos\\theta

    with the static axle loads ``W_f = m g cosθ b/L``, ``W_r = m g cosθ (L−b)/L``. On a
    level road without resistances and ``m_e = m`` these are Gillespie's [2]_ ch. 2
    traction-limited forces ``μ W (b/L)/(1 + μ h/L)`` (front drive) and
    ``μ W ((L−b)/L)/(1 − μ h/L)`` (rear drive); Jazar [3]_ eq. 2.116. A rear-drive force
    is further capped where the front wheels would lift (``N_f = 0``).
    """
    _check_model(driven, _DRIVEN)
    grade = _floats(grade_frac)
    cos_theta = 1.0 / np.sqrt(1.0 + grade * grade)
    mu, h_over_l = traction.tyre_road_friction, traction.cg_height_m / traction.wheelbase_m
    k = 1.0 if effective_mass_kg is None else mass_kg / effective_mass_kg
    weight_normal = mass_kg * G * cos_theta
    if driven == "both":
        return np.asarray(mu * weight_normal, dtype=np.float64)
    c = (1.0 - k) * (grade_force_n(mass_kg, grade) + _floats(drag_n)) - k * _floats(rolling_n)
    share = traction.front_axle_load_frac
    if driven == "front":
        return np.asarray(mu * (weight_normal * share - c * h_over_l) / (1.0 + mu * k * h_over_l))
    wheelie = (weight_normal * share / h_over_l - c) / k
    denominator = 1.0 - mu * k * h_over_l
    with np.errstate(divide="ignore"):
        slip = np.where(
            denominator > 0.0,
            mu * (weight_normal * (1.0 - share) + c * h_over_l) / denominator,
            np.inf,
        )
    return np.asarray(np.minimum(slip, wheelie), dtype=np.float64)


@dataclass(frozen=True)
class TractionCheck:
    """Whether an acceleration target is within the tyres' traction limit.

    Attributes
    ----------
    feasible
        ``target_time_s >= min_time_s``.
    min_time_s
        Shortest time any powertrain could achieve on these tyres [s].
    max_accel_m_per_s2
        Traction-limited acceleration (drag neglected) [m/s²].
    target_time_s
        The target that was checked [s].
    binding_constraint
        ``"traction"`` when infeasible, else ``""``.
    """

    feasible: bool
    min_time_s: float
    max_accel_m_per_s2: float
    target_time_s: float
    binding_constraint: str


def min_acceleration_time_s(
    glider: Glider,
    traction: TractionGeometry,
    driven: str,
    final_speed_m_per_s: float,
    *,
    initial_speed_m_per_s: float = 0.0,
    grade_frac: float = 0.0,
) -> tuple[float, float]:
    """Traction-limited minimum acceleration time and acceleration (drag neglected).

    Returns
    -------
    tuple of float
        ``(t_min [s], a_max [m/s²])``.

    Notes
    -----
    With unlimited power the driven axles transmit `traction_limited_force_n` (constant
    when drag is neglected), so

    .. math:: a_{max} = \\frac{F_{max} - m g C_{rr}\\cos\\theta - m g \\sin\\theta}{m},
              \\qquad t_{min} = \\frac{v_2 - v_1}{a_{max}}

    The contact-patch force accelerates at least the vehicle's mass ``m`` (the rotating
    parts upstream of the driven tyres are spun by the source, not through the tyre), so
    ``m`` and not ``m_e`` (with ``m_e`` the bound was 2-3 % too long, not a bound).
    Neglecting drag makes ``t_min`` a lower bound of every real time (drag only slows
    the vehicle; its load transfer helps a rear drive by less than it costs when
    ``μ h/L < ½``), so a target below it is infeasible. Jazar [3]_ eqs. 2.117-2.120
    (``t = 27.78 / (g μ ...)`` for 0-100 km/h).
    """
    mass = glider.mass_kg
    rolling = float(rolling_force_n(mass, glider.crr, grade_frac, 1.0))
    force = float(
        traction_limited_force_n(
            mass,
            traction,
            driven,
            effective_mass_kg=mass,
            grade_frac=grade_frac,
            rolling_n=rolling,
        )
    )
    accel = (force - rolling - float(grade_force_n(mass, grade_frac))) / mass
    if accel <= 0.0:
        return math.inf, accel
    return (final_speed_m_per_s - initial_speed_m_per_s) / accel, accel


def check_acceleration_traction(
    glider: Glider,
    traction: TractionGeometry,
    driven: str,
    final_speed_m_per_s: float,
    target_time_s: float,
    *,
    initial_speed_m_per_s: float = 0.0,
) -> TractionCheck:
    """Verdict on an acceleration target against the traction limit (never raises).

    A 0-100 km/h target of 2 s asks 13.9 m/s², beyond μ g on any road tyre: the verdict is
    infeasible with the minimum time of `min_acceleration_time_s`.
    """
    t_min, a_max = min_acceleration_time_s(
        glider, traction, driven, final_speed_m_per_s, initial_speed_m_per_s=initial_speed_m_per_s
    )
    feasible = target_time_s >= t_min
    return TractionCheck(
        feasible=feasible,
        min_time_s=t_min,
        max_accel_m_per_s2=a_max,
        target_time_s=target_time_s,
        binding_constraint="" if feasible else "traction",
    )


# --- gear ratios ------------------------------------------------------------------------


def top_overall_ratio(
    source_speed_rad_per_s: Floats,
    tyre_radius_m: Floats,
    top_speed_m_per_s: Floats,
    *,
    overdrive_factor: Floats = 1.0,
) -> Floats:
    """Overall top-gear ratio ``i_top i_fd`` from the top speed [-].

    Parameters
    ----------
    source_speed_rad_per_s
        Engine speed wanted at top speed [rad/s]: the rated speed (speed of maximum power)
        for a top speed limited by power.
    tyre_radius_m
        Tyre dynamic radius r [m].
    top_speed_m_per_s
        v_max [m/s].
    overdrive_factor
        ``f`` [-]: 1 puts v_max at `source_speed` (largest top speed for a power peak
        there); ``f < 1`` is an overdrive (engine below that speed at v_max: lower cruise
        speed, slightly lower top speed), ``f > 1`` an underdrive (engine beyond it).

    Notes
    -----
    .. math:: i_{top}\\,i_{fd} = f\\,\\frac{\\omega_{rated}\\, r}{v_{max}}

    Naunheimer et al. [4]_ ch. 4 (top-gear ratio from the maximum speed); Ehsani et al. [1]_
    ch. 2.
    """
    return overdrive_factor * source_speed_rad_per_s * tyre_radius_m / top_speed_m_per_s


def first_gear_ratio(
    start_force_n: Floats,
    tyre_radius_m: Floats,
    max_torque_n_m: Floats,
    final_drive_ratio: Floats,
    *,
    efficiency_frac: Floats = 1.0,
) -> Floats:
    """First-gear ratio that gives the start-on-grade force [-].

    Notes
    -----
    .. math:: i_1 = \\frac{F_{start}\\, r}{T_{max}\\, i_{fd}\\, \\eta}

    with ``F_start`` from `start_grade_force_n`. Naunheimer et al. [4]_ ch. 4 (first gear
    from the maximum climbing ability).
    """
    return start_force_n * tyre_radius_m / (max_torque_n_m * final_drive_ratio * efficiency_frac)


def gear_ratio_series(
    first: float, top: float, n_gears: int, *, progression: float = 1.0
) -> tuple[float, ...]:
    """Intermediate gears between first and top: geometric (``progression = 1``) or
    progressive, by `hevsize.components.transmission.geometric_ratios` /
    `progressive_ratios` (Naunheimer et al. [4]_ sec. 4.3)."""
    if progression == 1.0:
        return geometric_ratios(first, top, n_gears)
    return progressive_ratios(first, top, n_gears, progression)


def reduction_ratio_for_top_speed(
    max_speed_rad_per_s: Floats, tyre_radius_m: Floats, top_speed_m_per_s: Floats
) -> Floats:
    """Largest e-axle reduction that lets the machine reach the top speed [-].

    Notes
    -----
    .. math:: i = \\frac{\\omega_{max}\\, r}{v_{max}}

    A larger ratio gives more wheel torque but the machine would over-speed before v_max.
    """
    return max_speed_rad_per_s * tyre_radius_m / top_speed_m_per_s


# --- battery ----------------------------------------------------------------------------


def battery_usable_energy_j(range_m: Floats, consumption_j_per_m: Floats) -> Floats:
    """Usable battery energy for an electric range, ``E = d e_EV`` [J].

    Parameters
    ----------
    range_m
        Electric range d [m].
    consumption_j_per_m
        DC energy consumption in EV mode on the named cycle [J/m] (from the cycle
        evaluator; 1 Wh/km = 3.6 J/m, `hevsize.units`).
    """
    return range_m * consumption_j_per_m


def battery_total_energy_j(usable_energy_j: Floats, soc_window_frac: Floats) -> Floats:
    """Nominal battery energy from the usable energy and the SOC window, ``E/ΔSOC`` [J]."""
    return usable_energy_j / soc_window_frac


def battery_power_w(
    machine_peak_power_w: Sequence[float],
    machine_efficiency_frac: Sequence[float] | float,
    *,
    aux_power_w: float = 0.0,
) -> float:
    """Battery discharge power to feed every machine at its peak at once [W].

    Notes
    -----
    .. math:: P_{batt} = \\sum_j P_{mech,peak,j} / \\eta_j + P_{aux}

    ``η_j`` is the machine + inverter efficiency at its peak-power point.
    """
    powers = np.asarray(machine_peak_power_w, dtype=np.float64)
    efficiency = np.broadcast_to(
        np.asarray(machine_efficiency_frac, dtype=np.float64), powers.shape
    )
    return float(np.sum(powers / efficiency) + aux_power_w)
