"""Verification of each target on a built vehicle: forward max-effort and cycle runs.

Each target maps to one check of `hevsize.performance` (acceleration and passing runs,
top speed, gradeability, start on grade) or of `hevsize.sizing.cycles` (EV range, total
range, budgets). `verify` returns one `TargetCheck` per given target; `achieved_margin`
is the signed relative distance to the target (positive: better than the target).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from hevsize.performance import (
    ForceConditions,
    accelerate,
    default_soc_frac,
    max_grade_frac,
    peak_grade,
    start_grade_frac,
    top_speed,
)
from hevsize.performance.forces import generator_output_w
from hevsize.sizing import cycles as cy
from hevsize.sizing.components import Design
from hevsize.sizing.targets import TARGET_SENSES, DesignTargets, GradeTarget
from hevsize.units import KPH_TO_M_PER_S, WH_TO_J
from hevsize.vehicle import Architecture, Vehicle

#: SI unit of each target's value.
TARGET_UNITS: Mapping[str, str] = MappingProxyType(
    {
        "acceleration": "s",
        "passing": "s",
        "top_speed": "m/s",
        "ev_top_speed": "m/s",
        "grade_sustained": "-",
        "grade_peak": "-",
        "start_grade": "-",
        "ev_range": "m",
        "total_range": "m",
        "fuel_budget": "m3/m",
        "energy_budget": "J/m",
    }
)
#: Tolerance on a required margin [-] (the forward checks solve to about 1e-6).
MARGIN_TOL_FRAC: float = 1e-4


@dataclass(frozen=True)
class TargetCheck:
    """One target against the verified design.

    Attributes
    ----------
    target
        Target name (`hevsize.sizing.targets.TARGET_SENSES`).
    label
        Human-readable description.
    sense
        ``"max"`` (value must not exceed the target) or ``"min"``.
    target_value, verified_value, unit
        Target and verified figure, SI, with their unit.
    margin_frac
        Achieved margin: ``1 − verified/target`` for "max", ``verified/target − 1`` for
        "min" [-].
    required_margin_frac
        The margin the design must have [-].
    met
        ``margin_frac >= required_margin_frac`` (within `MARGIN_TOL_FRAC`).
    note
        What limited the figure, or a remark on the run.
    """

    target: str
    label: str
    sense: str
    target_value: float
    verified_value: float
    unit: str
    margin_frac: float
    required_margin_frac: float
    met: bool
    note: str = ""


def achieved_margin(sense: str, target_value: float, verified: float) -> float:
    """Signed relative margin (positive: better than the target); -inf when not reached."""
    if not math.isfinite(verified):
        return -math.inf if (sense == "max") == (verified > 0) else math.inf
    return 1.0 - verified / target_value if sense == "max" else verified / target_value - 1.0


def _conditions(vehicle: Vehicle, **kwargs: object) -> ForceConditions:
    return ForceConditions(soc_frac=default_soc_frac(vehicle), **kwargs)  # type: ignore[arg-type]


def _battery_neutral(vehicle: Vehicle, base: ForceConditions) -> ForceConditions:
    """Engine alone: no electric path for a parallel hybrid; for a series hybrid the
    machines may draw only the generator output less the auxiliaries."""
    if vehicle.architecture is Architecture.series:
        generator = generator_output_w(vehicle, base)
        limit = max(generator - vehicle.aux.electrical_power_w, 0.0)
        return dataclasses.replace(base, electric_power_limit_w=limit)
    return dataclasses.replace(base, include_electric=False)


def _engine_only_possible(vehicle: Vehicle) -> bool:
    return vehicle.engine is not None and (
        vehicle.architecture.engine_drives_wheels or vehicle.architecture is Architecture.series
    )


def check_acceleration(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """0-v time with every source at the middle of the SOC window [s]."""
    vehicle = design.vehicle
    target = targets.acceleration
    assert target is not None
    run = accelerate(
        vehicle,
        _conditions(vehicle),
        final_speed_m_per_s=target.final_speed_m_per_s,
        targets_m_per_s=(target.final_speed_m_per_s,),
    )
    return run.crossing_time_s[target.final_speed_m_per_s], ""


def check_passing(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """v1-v2 time from the best gear at v1 [s]."""
    vehicle = design.vehicle
    target = targets.passing
    assert target is not None
    run = accelerate(
        vehicle,
        _conditions(vehicle),
        final_speed_m_per_s=target.final_speed_m_per_s,
        initial_speed_m_per_s=target.initial_speed_m_per_s,
    )
    return run.crossing_time_s[target.final_speed_m_per_s], ""


def check_top_speed(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Sustained top speed [m/s]: battery-neutral for hybrids, all sources otherwise."""
    vehicle = design.vehicle
    cond = _conditions(vehicle)
    note = "all sources"
    if vehicle.architecture.is_hybrid and _engine_only_possible(vehicle):
        cond, note = _battery_neutral(vehicle, cond), "battery-neutral (engine alone)"
    result = top_speed(vehicle, cond)
    return result.speed_m_per_s, f"{note}; limited by {_label(result.binding)}"


def _label(binding: str) -> str:
    """A `TopSpeed.binding` as the report's words (``speed_limit``: "speed limit", as the
    performance table has it)."""
    return binding.replace("_", " ")


def check_ev_top_speed(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Top speed on the machines alone [m/s]."""
    vehicle = design.vehicle
    result = top_speed(vehicle, _conditions(vehicle, include_engine=False))
    return result.speed_m_per_s, f"limited by {_label(result.binding)}"


def _grade(vehicle: Vehicle, target: GradeTarget, sustained: bool) -> tuple[float, str]:
    cond = _conditions(vehicle, loaded=target.loaded)
    if (
        sustained
        and _engine_only_possible(vehicle)
        and (target.engine_only or not math.isfinite(target.duration_s))
    ):
        grade = max_grade_frac(vehicle, target.speed_m_per_s, _battery_neutral(vehicle, cond))
        return grade, "engine alone (battery-neutral)"
    if sustained:
        cond = dataclasses.replace(cond, continuous=True)
    if vehicle.battery is None or not math.isfinite(target.duration_s):
        note = "continuous torque" if sustained else ""
        return max_grade_frac(vehicle, target.speed_m_per_s, cond), note
    result = peak_grade(vehicle, target.speed_m_per_s, target.duration_s, cond)
    return result.grade_frac, (
        f"battery assist for {target.duration_s:g} s, limited by {result.binding}"
    )


def check_grade_sustained(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Sustained grade [-]."""
    vehicle = design.vehicle
    assert targets.grade_sustained is not None
    return _grade(vehicle, targets.grade_sustained, True)


def check_grade_peak(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Peak grade with battery assist for the duration [-]."""
    vehicle = design.vehicle
    assert targets.grade_peak is not None
    return _grade(vehicle, targets.grade_peak, False)


def check_start_grade(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Largest grade to move off on at gross mass [-]."""
    vehicle = design.vehicle
    return start_grade_frac(vehicle, _conditions(vehicle, loaded=True)), "gross mass"


def check_ev_range(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """EV range on the repeated cycle [m]."""
    vehicle = design.vehicle
    target = targets.ev_range
    assert target is not None
    run = cy.ev_range(vehicle, target.cycle, target.range_m, cy.energy_management(targets.options))
    note = f"{target.cycle} repeated"
    if run.fuel_kg > 1e-3:
        note += f"; blended: {run.fuel_kg:.2f} kg fuel"
    if run.unmet_energy_j > 1.0:
        note += f"; unmet demand {run.unmet_energy_j / WH_TO_J:.0f} Wh"
    return run.range_m, note


def check_total_range(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """EV range + tank capacity / CS fuel consumption [m]."""
    vehicle = design.vehicle
    target = targets.total_range
    assert target is not None
    strategy = cy.energy_management(targets.options)
    ev = 0.0
    if vehicle.plug_in or vehicle.engine is None:
        ev = cy.ev_range(vehicle, target.cycle, target.range_m, strategy).range_m
    if vehicle.engine is None:
        return ev, "battery only"
    per_m = cy.cs_fuel_m3_per_m(vehicle, target.cycle, strategy)
    tank = design.sizes.fuel_tank_m3
    return ev + tank / per_m, f"EV {ev / 1e3:.0f} km + tank {tank * 1e3:.1f} L"


def check_fuel_budget(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Fuel per distance on the cycle (UF-weighted for plug-ins) [m³/m]."""
    vehicle = design.vehicle
    assert targets.fuel_budget is not None
    result = cy.consumption(
        vehicle, targets.fuel_budget.cycle, cy.energy_management(targets.options)
    )
    return result.fuel_m3_per_m, _budget_note(result)


def check_energy_budget(design: Design, targets: DesignTargets) -> tuple[float, str]:
    """Fuel (LHV) + battery DC energy per distance (UF-weighted for plug-ins) [J/m]."""
    vehicle = design.vehicle
    assert targets.energy_budget is not None
    result = cy.consumption(
        vehicle, targets.energy_budget.cycle, cy.energy_management(targets.options)
    )
    return result.energy_j_per_m, _budget_note(result)


def _budget_note(result: cy.Consumption) -> str:
    note = "charge-sustaining"
    if result.utility_factor_frac > 0.0:
        note = f"UF-weighted CD/CS (UF {result.utility_factor_frac:.2f})"
    if result.unmet_energy_j > 1.0:
        note += f"; unmet demand {result.unmet_energy_j / WH_TO_J:.0f} Wh"
    return note


CHECKS: Mapping[str, Callable[[Design, DesignTargets], tuple[float, str]]] = MappingProxyType(
    {
        "acceleration": check_acceleration,
        "passing": check_passing,
        "top_speed": check_top_speed,
        "ev_top_speed": check_ev_top_speed,
        "grade_sustained": check_grade_sustained,
        "grade_peak": check_grade_peak,
        "start_grade": check_start_grade,
        "ev_range": check_ev_range,
        "total_range": check_total_range,
        "fuel_budget": check_fuel_budget,
        "energy_budget": check_energy_budget,
    }
)


def target_value(targets: DesignTargets, name: str) -> tuple[float, str]:
    """Target value (SI) and a label."""
    t = targets
    if name in ("acceleration", "passing"):
        st = t.acceleration if name == "acceleration" else t.passing
        assert st is not None
        return st.time_s, st.label
    if name in ("top_speed", "ev_top_speed"):
        speed = t.top_speed_m_per_s if name == "top_speed" else t.ev_top_speed_m_per_s
        assert speed is not None
        return speed, name.replace("_", " ")
    if name in ("grade_sustained", "grade_peak"):
        grade = t.grade_sustained if name == "grade_sustained" else t.grade_peak
        assert grade is not None
        mass = "gross" if grade.loaded else "test"
        speed_kph = grade.speed_m_per_s / KPH_TO_M_PER_S
        label = f"{name.replace('_', ' ')} at {speed_kph:.0f} km/h, {mass} mass"
        return grade.grade_frac, label
    if name == "start_grade":
        assert t.start_grade_frac is not None
        return t.start_grade_frac, "start on grade, gross mass"
    if name in ("ev_range", "total_range"):
        rng = t.ev_range if name == "ev_range" else t.total_range
        assert rng is not None
        return rng.range_m, f"{name.replace('_', ' ')} on {rng.cycle}"
    budget = t.fuel_budget if name == "fuel_budget" else t.energy_budget
    assert budget is not None
    return budget.limit, f"{name.replace('_', ' ')} on {budget.cycle}"


def check_one(design: Design, targets: DesignTargets, name: str) -> TargetCheck:
    """Verify one target (never raises for a physically poor design: inf/nan values)."""
    value, label = target_value(targets, name)
    sense = TARGET_SENSES[name]
    verified, note = CHECKS[name](design, targets)
    if math.isnan(verified):
        verified = math.inf if sense == "max" else 0.0
    margin = achieved_margin(sense, value, verified)
    required = targets.options.margin_frac(name)
    return TargetCheck(
        target=name,
        label=label,
        sense=sense,
        target_value=value,
        verified_value=verified,
        unit=TARGET_UNITS[name],
        margin_frac=margin,
        required_margin_frac=required,
        met=margin >= required - MARGIN_TOL_FRAC,
        note=note,
    )


def verify(
    design: Design, targets: DesignTargets, names: tuple[str, ...] | None = None
) -> tuple[TargetCheck, ...]:
    """Check every given target (or `names`) on the built design."""
    chosen = targets.given() if names is None else names
    return tuple(check_one(design, targets, name) for name in chosen)
