"""Forward max-effort performance of a `hevsize.vehicle.Vehicle`.

Modules: `forces` (maximum wheel force per speed: the gear choice and tractive-effort
curves), `sources` (source torques per speed and gear, the battery's factor on the
machines), `grip` (traction limit and the allocation of the sources to it),
`acceleration` (forward integration with shifts and clutch launch), `limits` (top speed,
gradeability, start on grade). `evaluate_performance` is the orchestrator: it lists the
checks and holds no equations. See ``docs/performance.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hevsize import units
from hevsize.performance.acceleration import AccelerationRun, accelerate
from hevsize.performance.forces import (
    ForceConditions,
    GearTable,
    TractiveEffortCurves,
    WheelForce,
    default_launch_speed_rad_per_s,
    gear_table,
    max_wheel_force_n,
    tractive_effort_curves,
    wheel_force,
)
from hevsize.performance.limits import (
    PeakGrade,
    TopSpeed,
    max_grade_frac,
    max_speed_on_grade_m_per_s,
    peak_grade,
    start_grade_frac,
    top_speed,
)
from hevsize.vehicle import Vehicle

#: Target speeds of the report [m/s], each named exactly: 97 km/h is not 60 mph.
SPEED_100_KPH_M_PER_S: float = 100.0 * units.KPH_TO_M_PER_S
SPEED_97_KPH_M_PER_S: float = 97.0 * units.KPH_TO_M_PER_S
SPEED_60_MPH_M_PER_S: float = 60.0 * units.MPH_TO_M_PER_S  # 26.8224 m/s = 96.56064 km/h
SPEED_80_KPH_M_PER_S: float = 80.0 * units.KPH_TO_M_PER_S
SPEED_120_KPH_M_PER_S: float = 120.0 * units.KPH_TO_M_PER_S


@dataclass(frozen=True)
class PerformanceReport:
    """Every forward performance figure of one vehicle at one SOC.

    Attributes
    ----------
    soc_frac
        SOC of the evaluation [-].
    accel_0_100_kph_s, accel_0_97_kph_s, accel_0_60_mph_s
        Times from standstill to 100 km/h, 97 km/h and 60 mph (96.56064 km/h) [s].
    passing_80_120_kph_s
        80-120 km/h, starting at 80 km/h in the best gear (no kick-down time) [s].
    launch
        The 0-120 km/h run (speed-time curve).
    top_speed, engine_top_speed, ev_top_speed
        Top speed with all sources, engine only and electric only (None when the
        vehicle has no such source) on a level road at test mass.
    grade_speed_m_per_s
        Speed of the gradeability checks [m/s].
    sustained_grade_engine_frac
        Largest grade the engine alone holds at that speed, gross mass [-] (nan: no
        engine driving the wheels).
    sustained_grade_continuous_frac
        Largest grade with the engine and the machines at continuous torque [-].
    peak_grade
        Peak grade with battery assist for `peak_grade_duration_s` (None without battery).
    start_grade_frac
        Largest grade to move off on at gross mass [-].
    grade_for_speed_frac, max_speed_on_grade
        A grade [-] and the top speed on it at gross mass.
    """

    soc_frac: float
    accel_0_100_kph_s: float
    accel_0_97_kph_s: float
    accel_0_60_mph_s: float
    passing_80_120_kph_s: float
    launch: AccelerationRun
    top_speed: TopSpeed
    engine_top_speed: TopSpeed | None
    ev_top_speed: TopSpeed | None
    grade_speed_m_per_s: float
    sustained_grade_engine_frac: float
    sustained_grade_continuous_frac: float
    peak_grade: PeakGrade | None
    start_grade_frac: float
    grade_for_speed_frac: float
    max_speed_on_grade: TopSpeed


def default_soc_frac(vehicle: Vehicle) -> float:
    """Middle of the battery's SOC window (0.5 without a battery) [-]."""
    battery = vehicle.battery
    return 0.5 if battery is None else battery.mid_window_soc_frac


def evaluate_performance(
    vehicle: Vehicle,
    *,
    soc_frac: float | None = None,
    grade_speed_m_per_s: float = 50.0 * units.KPH_TO_M_PER_S,
    peak_grade_duration_s: float = 20.0,
    grade_for_speed_frac: float = 0.06,
    shift_time_s: float | None = None,
) -> PerformanceReport:
    """Run every forward check on `vehicle` (level road at test mass unless noted).

    Parameters
    ----------
    vehicle
        The vehicle.
    soc_frac
        SOC for the battery power limit [-]; None: middle of the window.
    grade_speed_m_per_s
        Speed of the sustained and peak gradeability checks [m/s] (default 50 km/h).
    peak_grade_duration_s
        Duration of the battery-assisted peak grade [s].
    grade_for_speed_frac
        Grade of the top-speed-on-grade check [-].
    shift_time_s
        Torque interruption per upshift [s]; None: the gearbox's.
    """
    soc = default_soc_frac(vehicle) if soc_frac is None else soc_frac
    base = ForceConditions(soc_frac=soc)
    launch = accelerate(
        vehicle,
        base,
        final_speed_m_per_s=SPEED_120_KPH_M_PER_S,
        shift_time_s=shift_time_s,
        targets_m_per_s=(SPEED_60_MPH_M_PER_S, SPEED_97_KPH_M_PER_S, SPEED_100_KPH_M_PER_S),
    )
    passing = accelerate(
        vehicle,
        base,
        final_speed_m_per_s=SPEED_120_KPH_M_PER_S,
        initial_speed_m_per_s=SPEED_80_KPH_M_PER_S,
        shift_time_s=shift_time_s,
    )
    loaded = ForceConditions(soc_frac=soc, loaded=True)
    drives = vehicle.architecture.engine_drives_wheels and vehicle.engine is not None
    has_electric = bool(vehicle.front_axle or vehicle.rear_axle or vehicle.p2_motor)
    engine_only = ForceConditions(soc_frac=soc, loaded=True, include_electric=False)
    continuous = ForceConditions(soc_frac=soc, loaded=True, continuous=True)
    return PerformanceReport(
        soc_frac=soc,
        accel_0_100_kph_s=launch.crossing_time_s[SPEED_100_KPH_M_PER_S],
        accel_0_97_kph_s=launch.crossing_time_s[SPEED_97_KPH_M_PER_S],
        accel_0_60_mph_s=launch.crossing_time_s[SPEED_60_MPH_M_PER_S],
        passing_80_120_kph_s=passing.crossing_time_s[SPEED_120_KPH_M_PER_S],
        launch=launch,
        top_speed=top_speed(vehicle, base),
        engine_top_speed=(
            top_speed(vehicle, ForceConditions(soc, include_electric=False)) if drives else None
        ),
        ev_top_speed=(
            top_speed(vehicle, ForceConditions(soc, include_engine=False)) if has_electric else None
        ),
        grade_speed_m_per_s=grade_speed_m_per_s,
        sustained_grade_engine_frac=(
            max_grade_frac(vehicle, grade_speed_m_per_s, engine_only) if drives else math.nan
        ),
        sustained_grade_continuous_frac=max_grade_frac(vehicle, grade_speed_m_per_s, continuous),
        peak_grade=(
            peak_grade(vehicle, grade_speed_m_per_s, peak_grade_duration_s, loaded)
            if vehicle.battery is not None and has_electric
            else None
        ),
        start_grade_frac=start_grade_frac(vehicle, loaded),
        grade_for_speed_frac=grade_for_speed_frac,
        max_speed_on_grade=max_speed_on_grade_m_per_s(vehicle, grade_for_speed_frac, loaded),
    )


__all__ = [
    "SPEED_60_MPH_M_PER_S",
    "SPEED_80_KPH_M_PER_S",
    "SPEED_97_KPH_M_PER_S",
    "SPEED_100_KPH_M_PER_S",
    "SPEED_120_KPH_M_PER_S",
    "AccelerationRun",
    "ForceConditions",
    "GearTable",
    "PeakGrade",
    "PerformanceReport",
    "TopSpeed",
    "TractiveEffortCurves",
    "WheelForce",
    "accelerate",
    "default_launch_speed_rad_per_s",
    "default_soc_frac",
    "evaluate_performance",
    "gear_table",
    "max_grade_frac",
    "max_speed_on_grade_m_per_s",
    "max_wheel_force_n",
    "peak_grade",
    "start_grade_frac",
    "top_speed",
    "tractive_effort_curves",
    "wheel_force",
]
