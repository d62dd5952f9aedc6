"""Sizing pipeline: every example spec sizes and verifies, infeasible cases give a verdict,
tighter targets never give smaller components, and analytic agrees with verified where
the formulas' assumptions hold."""

from __future__ import annotations

import dataclasses
import math
from functools import cache
from pathlib import Path

import pytest

from hevsize import units
from hevsize.roadload import Glider
from hevsize.sizing import (
    DesignOptions,
    DesignTargets,
    RangeTarget,
    SizingResult,
    SpeedTimeTarget,
    size,
)
from hevsize.spec.targets import load_targets_file
from hevsize.vehicle import Architecture

SPECS = sorted(Path(__file__).parents[1].joinpath("requirements_specs").glob("targets_*.yaml"))
KPH = units.KPH_TO_M_PER_S


@cache
def sized(path: Path) -> SizingResult:
    return size(load_targets_file(path).to_design_targets())


def test_six_example_specs_are_shipped() -> None:
    assert len(SPECS) == 6


@pytest.mark.parametrize("path", SPECS, ids=[p.stem for p in SPECS])
def test_example_spec_sizes_and_verifies(path: Path) -> None:
    result = sized(path)
    assert result.verdict == "met", result.message
    assert result.vehicle is not None and result.components
    assert all(c.met and c.margin_frac >= c.required_margin_frac - 1e-4 for c in result.checks)
    assert {c.target for c in result.checks} == set(
        load_targets_file(path).to_design_targets().given()
    )
    # the mass closure converged and the breakdown is consistent with the vehicle
    assert result.mass_closure is not None and result.mass_closure.converged
    assert result.mass_kg["test_mass_kg"] == pytest.approx(result.vehicle.glider.mass_kg)
    assert result.mass_kg["gross_mass_kg"] > result.mass_kg["test_mass_kg"]
    # every trace entry names a source and an equation; target entries were verified
    assert all(e.source and e.equation for e in result.trace)
    predicted = [e for e in result.trace if e.target and math.isfinite(e.predicted)]
    assert predicted and all(math.isfinite(e.verified) for e in predicted)


def test_p2_p4_phev_example_components() -> None:
    result = sized(next(p for p in SPECS if "p2_p4" in p.stem))
    v = result.vehicle
    assert v is not None and v.plug_in and v.architecture is Architecture.p2_p4
    assert v.engine is not None and v.p2_motor is not None and v.rear_axle is not None
    assert v.gearbox is not None and v.gearbox.n_gears == 6 and v.battery is not None
    # the battery holds the 50 km UDDS range in its window (with the 2 % margin)
    ev = next(c for c in result.checks if c.target == "ev_range")
    assert ev.verified_value >= 51e3


# --- infeasible targets --------------------------------------------------------------------


@cache
def bev() -> DesignTargets:
    return load_targets_file(next(p for p in SPECS if "bev" in p.stem)).to_design_targets()


def test_acceleration_beyond_traction_is_infeasible_with_minimum_time() -> None:
    targets = dataclasses.replace(
        bev(), acceleration=SpeedTimeTarget(0.0, 100 * KPH, 2.0, "0-100 km/h")
    )
    result = size(targets)
    assert result.verdict == "infeasible" and result.binding_constraint == "traction"
    (row,) = [
        i
        for i in result.infeasibilities
        if (i.target, i.constraint) == ("acceleration", "traction")
    ]
    # rear drive, mu 0.9: a_max below mu g = 8.8 m/s², so t_min > 27.78 / 8.83 = 3.1 s
    assert row.limit > 3.1 and "minimum time" in result.message


def test_range_no_battery_reaches_is_a_mass_spiral() -> None:
    targets = dataclasses.replace(bev(), ev_range=RangeTarget(3000e3, "udds"), energy_budget=None)
    result = size(targets)
    assert result.verdict == "infeasible" and result.binding_constraint == "mass_spiral"
    assert result.vehicle is None and "mass spiral" in result.message
    # The target it comes from: without the EV range the mass closes (a spiral named no
    # target before, a review found).
    (spiral,) = [i for i in result.infeasibilities if i.constraint == "mass_spiral"]
    assert spiral.target == "ev_range" and "it closes without ev_range" in result.message


def test_battery_that_cannot_fit() -> None:
    options = dataclasses.replace(bev().options, max_battery_energy_j=40 * units.KWH_TO_J)
    result = size(dataclasses.replace(bev(), options=options))
    assert result.binding_constraint == "battery_cannot_fit" and "40.0 kWh" in result.message


def test_machine_speed_limit() -> None:
    options = dataclasses.replace(
        bev().options, machine_max_speed_rad_per_s=1200 * units.RPM_TO_RAD_PER_S
    )
    result = size(dataclasses.replace(bev(), options=options))
    assert result.binding_constraint == "machine_speed_limit"


def test_start_grade_beyond_traction() -> None:
    result = size(dataclasses.replace(bev(), start_grade_frac=0.8))
    assert result.binding_constraint == "traction"
    (row,) = [i for i in result.infeasibilities if i.target == "start_grade"]
    assert 0.3 < row.limit < 0.8


# --- monotonicity and analytic vs verified ------------------------------------------------

GLIDER = Glider(mass_kg=1200.0, tyre_radius_m=0.32, crr=0.009, cd=0.28, frontal_area_m2=2.3)


def _analytic(targets: DesignTargets) -> SizingResult:
    return size(targets, refine=False)


@pytest.mark.parametrize(
    ("arch", "field", "loose", "tight", "size_of"),
    [
        (Architecture.bev, "acceleration", 10.0, 8.0, "rear_power_w"),
        (Architecture.conventional, "top_speed_m_per_s", 160 * KPH, 190 * KPH, "engine_power_w"),
        (Architecture.series, "top_speed_m_per_s", 140 * KPH, 170 * KPH, "engine_power_w"),
        (Architecture.p2, "acceleration", 11.0, 9.0, "p2_power_w"),
    ],
)
def test_tighter_target_never_gives_a_smaller_component(
    arch: Architecture, field: str, loose: float, tight: float, size_of: str
) -> None:
    def targets(value: float) -> DesignTargets:
        base = DesignTargets(
            "m",
            arch,
            GLIDER,
            top_speed_m_per_s=150 * KPH,
            acceleration=SpeedTimeTarget(0.0, 100 * KPH, 10.0, "0-100"),
        )
        if field == "acceleration":
            return dataclasses.replace(
                base, acceleration=SpeedTimeTarget(0.0, 100 * KPH, value, "0-100")
            )
        return dataclasses.replace(base, **{field: value})

    loose_size = getattr(_analytic(targets(loose)).analytic_sizes, size_of)
    tight_size = getattr(_analytic(targets(tight)).analytic_sizes, size_of)
    assert tight_size > loose_size > 0.0


def test_longer_ev_range_never_gives_a_smaller_battery() -> None:
    def battery_j(km: float) -> float:
        targets = DesignTargets(
            "r", Architecture.p2, GLIDER, plug_in=True, ev_range=RangeTarget(km * 1e3, "udds")
        )
        sizes = _analytic(targets).analytic_sizes
        assert sizes is not None
        return sizes.battery_usable_energy_j

    assert battery_j(60.0) > battery_j(40.0) > 0.0


def test_analytic_and_verified_agree_where_assumptions_hold() -> None:
    # A single-speed BEV with a generic two-regime machine, no gear shifts, the launch not
    # traction limited: the closed-form acceleration power is within 5 % of the forward
    # run (rotating inertia of the machine and the road-load average are the difference),
    # and the power-limited top speed of a conventional car within 3 %.
    targets = DesignTargets(
        "a",
        Architecture.bev,
        GLIDER,
        acceleration=SpeedTimeTarget(0.0, 100 * KPH, 11.0, "0-100"),
        top_speed_m_per_s=150 * KPH,
        options=DesignOptions(margins_frac={}),
    )
    entry = next(e for e in _analytic(targets).trace if e.name == "acceleration power")
    assert abs(entry.deviation_frac) < 0.05
    conventional = DesignTargets(
        "c", Architecture.conventional, GLIDER, top_speed_m_per_s=180 * KPH
    )
    top = next(e for e in _analytic(conventional).trace if e.name == "top speed power")
    assert top.binding and abs(top.deviation_frac) < 0.03


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.name)
def test_vehicle_components_carry_the_masses_of_the_closure(path: Path) -> None:
    # One mass per component everywhere: the mass closure's breakdown (which sets the
    # test mass the road load sees) equals the masses the built components report.
    result = sized(path)
    vehicle = result.vehicle
    assert vehicle is not None
    if vehicle.engine is not None:
        assert vehicle.engine.mass_kg == pytest.approx(result.mass_kg["engine_kg"], rel=1e-12)
    machines = sum(m.mass_kg for m in vehicle.machines.values())
    assert machines == pytest.approx(result.mass_kg.get("machines_kg", 0.0), rel=1e-12)
    if vehicle.battery is not None:
        assert vehicle.battery.mass_kg == pytest.approx(result.mass_kg["battery_kg"], rel=1e-12)


def test_mass_loop_that_does_not_converge_is_named_so(monkeypatch: pytest.MonkeyPatch) -> None:
    """A closure that neither closes nor spirals (here: capped at 2 iterations) is the
    binding constraint `mass_not_converged`, not a component that cannot be built."""
    from hevsize.sizing import mass as mass_module
    from hevsize.sizing import pipeline

    def capped(glider_kg: float, fn, **kw):  # type: ignore[no-untyped-def]
        return mass_module.close_mass(glider_kg, fn, max_iter=2, **kw)

    monkeypatch.setattr(pipeline, "close_mass", capped)
    result = size(bev())
    assert result.verdict == "infeasible"
    assert result.binding_constraint == "mass_not_converged"
    assert "did not converge" in result.message and result.vehicle is None


def test_designed_gearbox_takes_the_minimum_drive_speed_option() -> None:
    from hevsize.sizing.components import build_design

    path = next(p for p in SPECS if "p2_hybrid_sedan" in p.name)
    first = sized(path)
    targets = load_targets_file(path).to_design_targets()
    floor = 1200 * units.RPM_TO_RAD_PER_S
    own = dataclasses.replace(
        targets, options=dataclasses.replace(targets.options, min_drive_speed_rad_per_s=floor)
    )
    design = build_design(own, first.sizes)
    assert design.vehicle.gearbox is not None
    assert design.vehicle.gearbox.min_drive_speed_rad_per_s == floor
    assert first.vehicle is not None and first.vehicle.gearbox is not None
    assert first.vehicle.gearbox.min_drive_speed_rad_per_s is None  # GTR 15 default


def test_ev_range_is_simulated_to_the_bottom_of_the_window() -> None:
    """The shipped BEV compact (a 400 km class range) asked with an expected 50 km: the 5
    UDDS repetitions that covers end with charge left, and the range must be the same as
    when the run is long enough from the start (to 1e-12: the rest is run on from the SOC
    the repetitions left, one floating-point sum apart). A linear
    extrapolation in SOC from the short run overstates it, as the open-circuit voltage
    falls with the SOC (the sized BEV's range was 453.3 km that way, 442.2 km simulated):
    the range must fall short of the linear estimate from one UDDS by more than 0.5 %."""
    from hevsize.api import load_vehicle
    from hevsize.evaluator import evaluate
    from hevsize.sizing.cycles import estimated_ranges, ev_range, shipped_cycle

    root = Path(__file__).resolve().parents[1]
    v = load_vehicle(root / "requirements_specs" / "vehicle_bev_compact.yaml")
    short = ev_range(v, "udds", 50e3).range_m
    # One trace long enough from the start (1.15 x the expected covers 1.02 x the range).
    assert short == pytest.approx(ev_range(v, "udds", short / 1.15 * 1.02).range_m, rel=1e-12)
    # No unmet demand within the range (it ends at the first step with any): the trace's
    # drive past the end is not counted (it made 82-5506 Wh of one range, a review found).
    assert ev_range(v, "udds", 50e3).unmet_energy_j == 0.0
    pack = v.battery
    assert pack is not None
    run = evaluate(v, shipped_cycle("udds"), initial_soc_frac=pack.soc_max_frac)
    used = pack.soc_max_frac - float(run.steps["soc_frac"][-1])
    linear = run.distance_m * (pack.soc_max_frac - pack.soc_min_frac) / used
    assert short < linear * 0.995
    # The refinement's estimate (`estimated_ranges`): that of the 5 repetitions, too long.
    with estimated_ranges():
        assert ev_range(v, "udds", 50e3).range_m > short * 1.005


def test_a_plug_in_pack_is_sized_for_the_window_its_range_draws() -> None:
    """A plug-in's EV range ends at its CS SOC, 10 % of the window above the bottom
    (`Vehicle.cs_soc_frac`), so the analytic pack must hold the range's energy in 0.9 of
    its window. The shipped P2 + P4 plug-in's analytic design verified 46.46 km against the
    51.0 km the trace predicted (-8.9 %, 0.9 of it the window; a review). Now the verified
    range is at least the prediction less 3 % (the evaluator's consumption is carried to
    the closed mass by the wheel-energy ratio; whole strings round the pack up)."""
    from hevsize.sizing.components import range_window_frac

    path = Path(__file__).parents[1] / "requirements_specs" / "targets_p2_p4_phev_suv.yaml"
    targets = load_targets_file(path).to_design_targets()
    assert range_window_frac(targets) == pytest.approx(0.9, rel=1e-15)
    result = size(targets, refine=False)
    entry = next(e for e in result.trace if e.name == "EV-range usable energy")
    assert entry.verified >= 0.97 * entry.predicted
    reach = next(i.value for i in entry.inputs if i.name == "share of the window the range draws")
    assert reach == pytest.approx(0.9, rel=1e-15)


def test_tyres_that_cannot_overcome_rolling_resistance_are_a_traction_verdict() -> None:
    """Front tyres at mu 0.013 on the P2 sedan (crr 0.008; with the weight on the front
    axle their grip is below the rolling resistance): no launch at all. The sizing divided
    the acceleration power by the infinite minimum time and reported "no component fits
    at 1286.1 kg" (a review); it is the acceleration target's traction limit."""
    path = Path(__file__).parents[1] / "requirements_specs" / "targets_p2_hybrid_sedan.yaml"
    targets = load_targets_file(path).to_design_targets()
    slippery = dataclasses.replace(
        targets, traction=dataclasses.replace(targets.traction, tyre_road_friction=0.013)
    )
    result = size(slippery, refine=False)
    assert result.verdict == "infeasible" and result.binding_constraint == "traction"
    assert "does not overcome the rolling resistance" in result.message


def test_every_target_name_has_its_field() -> None:
    from hevsize.sizing.targets import TARGET_FIELDS, TARGET_SENSES

    assert list(TARGET_FIELDS) == list(TARGET_SENSES)
    fields = {f.name for f in dataclasses.fields(DesignTargets)}
    assert set(TARGET_FIELDS.values()) <= fields


def test_top_speed_notes_read_as_the_performance_table() -> None:
    # "limited by speed_limit" in the targets table beside "limited by speed limit" in the
    # performance table of the same report.
    path = next(p for p in SPECS if p.stem == "targets_p2_p4_phev_suv")
    (check,) = [c for c in sized(path).checks if c.target == "top_speed"]
    assert check.note.endswith("limited by speed limit")


def test_the_cycle_cache_never_hands_one_vehicles_run_to_another() -> None:
    """`sizing.cycles` caches cycle runs per vehicle object. Keyed by ``id(vehicle)`` alone,
    a vehicle freed by the garbage collector handed its results to a new one at the same
    address: the same targets file sized different designs from run to run (engine 123.08
    or 123.45 kW for the P2 + P4 plug-in, 3 designs in 5 runs; a review). An entry at the
    vehicle's address that belongs to another object is not a hit."""
    from hevsize.api import load_vehicle
    from hevsize.sizing import cycles as cy

    root = Path(__file__).resolve().parents[1] / "requirements_specs"
    vehicle = load_vehicle(root / "vehicle_bev_compact.yaml")
    other = load_vehicle(root / "vehicle_bev_compact.yaml")
    key = (id(vehicle), "udds", "ev", "ecms")
    stale = cy._run(other, "udds", "ev", "ecms")
    cy._CACHE[key] = cy._CACHE[(id(other), "udds", "ev", "ecms")]
    try:
        fresh = cy._run(vehicle, "udds", "ev", "ecms")
    finally:
        cy._CACHE.clear()
    assert fresh is not stale
    assert fresh.fuel_mass_kg == stale.fuel_mass_kg  # the same physics, run again
