"""Top speed and gradeability: balances of the max-effort force against the road load.

* top speed: the largest speed where ``F_max(v) = F_resist(v)``, bracketed on a speed
  sweep up to the highest speed any source reaches through its ratio, refined with
  `scipy.optimize.brentq`;
* gradeability: the largest grade where ``F_max(v; θ) = F_resist(v; θ)`` at gross mass
  (the traction limit moves with the grade), same bracketing over grades;
* peak gradeability for a duration: battery power capped so that the energy between
  the present SOC and the bottom of the window lasts the duration;
* start on grade: the grade balance at standstill (clutch-slip launch, machines at zero
  speed, rolling at the onset of motion, weight transfer of the grade).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from hevsize.components.battery import AH_TO_C, BatteryPack
from hevsize.performance.forces import ForceConditions, generator_output_w, wheel_force
from hevsize.roadload import FloatArray
from hevsize.vehicle import Vehicle

_SWEEP_POINTS: int = 241
#: Grades searched by the gradeability balances [-] (-50 % to 150 %).
GRADE_SEARCH_FRAC: tuple[float, float] = (-0.5, 1.5)


def speed_limit_m_per_s(vehicle: Vehicle, conditions: ForceConditions) -> float:
    """Highest vehicle speed any included source reaches through its ratio [m/s]."""
    radius, limits = vehicle.glider.tyre_radius_m, [0.0]
    box = vehicle.gearbox
    if box is not None and vehicle.architecture.engine_drives_wheels:
        top_ratio = float(box.total_ratios[-1])
        if conditions.include_engine and vehicle.engine is not None:
            limits.append(vehicle.engine.max_speed_rad_per_s * radius / top_ratio)
        if conditions.include_electric and vehicle.p2_motor is not None:
            limits.append(
                vehicle.p2_motor.max_speed_rad_per_s * radius / (top_ratio * vehicle.p2_ratio)
            )
    if conditions.include_electric:
        for axle in (vehicle.front_axle, vehicle.rear_axle):
            if axle is not None:
                limits.append(axle.motor.max_speed_rad_per_s * radius / axle.reduction.ratio)
    return max(limits)


def _excess_force_n(vehicle: Vehicle, conditions: ForceConditions) -> Callable[[float], float]:
    def excess(speed: float) -> float:
        point = wheel_force(vehicle, speed, conditions)
        return float(point.force_n - point.resistance_n)

    return excess


def _last_root(
    fn: Callable[[float], float], grid: FloatArray, values: FloatArray
) -> tuple[float, bool]:
    """Largest root of `fn` on `grid` given its `values` there (brentq in the last + → −
    bracket).

    Returns ``(root, bounded)``; ``bounded`` is False when `fn` is still > 0 at the end
    (root = last grid point) and the root is nan when `fn` <= 0 everywhere.
    """
    positive = np.flatnonzero(values > 0.0)
    if positive.size == 0:
        return math.nan, True
    last = int(positive[-1])
    if last == grid.size - 1:
        return float(grid[-1]), False
    return float(brentq(fn, grid[last], grid[last + 1], xtol=1e-6)), True


@dataclass(frozen=True)
class TopSpeed:
    """Top speed and what limits it.

    Attributes
    ----------
    speed_m_per_s
        Top speed [m/s] (0 when the vehicle cannot move off).
    binding
        ``"power"`` (force = road load) or ``"speed_limit"`` (a source reaches its maximum
        speed through its ratio first).
    gear
        Engine-path gear at top speed (0: none).
    """

    speed_m_per_s: float
    binding: str
    gear: int


def top_speed(vehicle: Vehicle, conditions: ForceConditions) -> TopSpeed:
    """Largest speed where the max-effort force equals the road load."""
    limit = speed_limit_m_per_s(vehicle, conditions)
    if limit <= 0.0:
        return TopSpeed(0.0, "no_source", 0)
    excess = _excess_force_n(vehicle, conditions)
    grid = np.linspace(0.1, limit * 1.001, _SWEEP_POINTS)
    sweep = wheel_force(vehicle, grid, conditions)
    speed, _ = _last_root(excess, grid, sweep.force_n - sweep.resistance_n)
    if math.isnan(speed):
        return TopSpeed(0.0, "power", 0)
    below = excess(speed * (1.0 - 1e-4))
    resistance = float(wheel_force(vehicle, speed, conditions).resistance_n)
    binding = "speed_limit" if below > 0.01 * resistance else "power"
    gear = int(wheel_force(vehicle, speed * (1.0 - 1e-4), conditions).gear)
    return TopSpeed(speed, binding, gear)


def max_grade_frac(vehicle: Vehicle, speed_m_per_s: float, conditions: ForceConditions) -> float:
    """Largest grade [-] whose road load the max-effort force holds at `speed`.

    ``nan`` when even the lowest searched grade (-50 %) cannot be held.
    """

    def excess(grade: float) -> float:
        at_grade = dataclasses.replace(conditions, grade_frac=grade)
        point = wheel_force(vehicle, speed_m_per_s, at_grade)
        return float(point.force_n - point.resistance_n)

    low, high = GRADE_SEARCH_FRAC
    grades = np.linspace(low, high, 81)
    sweep = wheel_force(
        vehicle,
        np.full(grades.shape, speed_m_per_s),
        dataclasses.replace(conditions, grade_frac=grades),
    )
    grade, _ = _last_root(excess, grades, sweep.force_n - sweep.resistance_n)
    return grade


def max_speed_on_grade_m_per_s(
    vehicle: Vehicle, grade_frac: float, conditions: ForceConditions
) -> TopSpeed:
    """Top speed on `grade_frac` (at the mass chosen by ``conditions.loaded``)."""
    return top_speed(vehicle, dataclasses.replace(conditions, grade_frac=grade_frac))


def window_energy_j(battery: BatteryPack, soc_frac: float) -> float:
    """Open-circuit energy between ``soc_min_frac`` and `soc_frac` [J] (0 below the window)."""
    return max(battery.open_circuit_energy_j(battery.soc_min_frac, soc_frac), 0.0)


def soc_after_j(battery: BatteryPack, soc_frac: float, energy_j: float) -> float:
    """SOC after drawing `energy_j` of open-circuit energy from `soc_frac` [-]."""
    per_soc = battery.n_cells * battery.cell.capacity_ah * AH_TO_C
    target = float(battery.cell.ocv_integral_v(soc_frac)) - energy_j / per_soc
    if target <= 0.0:
        return 0.0
    return float(brentq(lambda s: float(battery.cell.ocv_integral_v(s)) - target, 0.0, soc_frac))


@dataclass(frozen=True)
class PeakGrade:
    """Peak gradeability with battery assist over a duration.

    Attributes
    ----------
    grade_frac
        Largest grade held for the whole duration [-].
    speed_m_per_s, duration_s
        The speed and duration of the check [m/s], [s].
    electric_power_w
        Machines' electrical power on that grade [W].
    energy_j
        Energy drawn over the duration [J] (open-circuit basis).
    soc_end_frac
        SOC at the end [-].
    energy_limited
        Whether the window energy, not the battery power, capped the assist.
    binding
        What held the grade: ``"window energy"``; ``"traction"`` (a tyre at its grip);
        ``"battery power"`` (its discharge limit); else ``"torque"`` (the sources at
        their torque). (Anything not energy limited was reported as power limited: the
        P2 + P4 plug-in's 30 km/h grade, held by its front tyres with 100 of 312 kW
        drawn, read "limited by power"; a review.)
    """

    grade_frac: float
    speed_m_per_s: float
    duration_s: float
    electric_power_w: float
    energy_j: float
    soc_end_frac: float
    energy_limited: bool
    binding: str = "torque"


def peak_grade(
    vehicle: Vehicle, speed_m_per_s: float, duration_s: float, conditions: ForceConditions
) -> PeakGrade:
    """Peak grade at `speed` with the battery assisting for `duration_s`.

    The battery may give at most the terminal power whose open-circuit (chemical) power
    is ``E_window / duration`` (`window_energy_j`, `terminal_power_for_chemical_w`), so
    the SOC stays in the window over the duration; the auxiliaries draw on it first, and
    a series hybrid's generator output comes on top. The grade is then `max_grade_frac`.
    (Before, the cap ``E_window / duration`` was put on the machines' terminal power: it
    counted a series hybrid's generator output as battery energy, so the test series car's
    60 s grade at 50 km/h read 9.05 %, below the 15.5 % its engine holds alone, and
    negative at 600 s; and it left out the pack's I²R loss and the auxiliaries, so the
    P2 + P4 SUV's 60 s check ended at SOC 0.203 where it reported 0.30: review findings.)
    """
    battery = vehicle.battery
    cond = conditions
    cap_w = math.inf
    soc = conditions.soc_frac
    if battery is not None:
        chemical_w = window_energy_j(battery, soc) / duration_s
        cap_w = terminal_power_for_chemical_w(battery, soc, chemical_w)
        if conditions.battery_power_limit_w is not None:
            cap_w = min(cap_w, conditions.battery_power_limit_w)
        cond = dataclasses.replace(conditions, battery_power_limit_w=cap_w)
    grade = max_grade_frac(vehicle, speed_m_per_s, cond)
    at_grade = dataclasses.replace(cond, grade_frac=0.0 if math.isnan(grade) else grade)
    force = wheel_force(vehicle, speed_m_per_s, at_grade)
    power = float(force.electric_power_w)
    energy, soc_end, drawn_w = 0.0, soc, 0.0
    if battery is not None:
        # The battery's terminal power: the machines and the auxiliaries, less what a
        # series hybrid's generator gives; its chemical power Voc I over the duration.
        drawn_w = power + vehicle.aux.electrical_power_w - generator_output_w(vehicle, cond)
        drawn_w = min(max(drawn_w, 0.0), cap_w)
        current, _ = battery.current_a(drawn_w, soc)
        energy = float(battery.voc_v(soc)) * float(current) * duration_s
        soc_end = soc_after_j(battery, soc, energy)
    energy_limited = drawn_w >= cap_w * (1.0 - 1e-6)
    if energy_limited:
        binding = "window energy"
    elif bool(np.any(force.traction_limited)):
        binding = "traction"
    elif bool(np.any(force.battery_limited)):
        binding = "battery power"
    else:
        binding = "torque"
    return PeakGrade(
        grade_frac=grade,
        speed_m_per_s=speed_m_per_s,
        duration_s=duration_s,
        electric_power_w=power,
        energy_j=energy,
        soc_end_frac=soc_end,
        energy_limited=energy_limited,
        binding=binding,
    )


def terminal_power_for_chemical_w(
    battery: BatteryPack, soc_frac: float, chemical_w: float
) -> float:
    """Terminal power [W] of the R-int pack at `soc_frac` whose chemical power ``Voc I``
    is `chemical_w`: ``P = Voc I - R I²`` with ``I = P_chem / Voc``, at most the largest
    terminal power ``Voc² / 4R`` (the R-int model of `hevsize.components.battery`: Johnson,
    *J. Power Sources* 110 (2002) 321-329, eq. 1). ``Voc`` and ``R`` are those of
    `soc_frac`, the check's start: a first-order figure over the duration."""
    voc = float(battery.voc_v(soc_frac))
    r = float(battery.resistance_ohm(soc_frac, False))
    current = min(chemical_w / voc, voc / (2.0 * r)) if r > 0.0 else chemical_w / voc
    return voc * current - r * current**2


def start_grade_frac(vehicle: Vehicle, conditions: ForceConditions) -> float:
    """Largest grade the vehicle can move off on (speed 0, gross mass by the caller)."""
    return max_grade_frac(vehicle, 0.0, conditions)
