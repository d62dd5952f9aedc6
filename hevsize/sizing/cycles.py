"""Cycle figures of a sized vehicle from the backward evaluator (`hevsize.evaluator`).

* EV consumption: charge-depleting (EV) run on the named cycle from the top of the window;
* EV range: the cycle repeated until the SOC reaches the bottom of the window;
* charge-sustaining fuel and energy per distance, for the tank and the budgets (fuel
  corrected to zero net energy change, `hevsize.energy.reported_fuel_kg`);
* UF-weighted figures for plug-ins (SAE J2841 fleet utility factor, `hevsize.metrics`).

The cycle evaluations are the expensive part of a sizing run; they are few (one per
cycle and mode, a repeated cycle for the range) and cached per vehicle object.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from functools import cache

import numpy as np

from hevsize.cycles import Cycle, load_cycle
from hevsize.energy import reported_fuel_kg, uses_corrected_fuel
from hevsize.evaluator import CycleResult, evaluate
from hevsize.evaluator.strategies import StrategyParams, configured
from hevsize.metrics import (
    cycle_uf_curve,
    fuel_energy_j,
    utility_factor_frac,
    weighted_per_distance,
)
from hevsize.roadload import Glider, wheel_demand, wheel_energy_summary
from hevsize.sizing.targets import COMBINED_CYCLE, DesignOptions
from hevsize.vehicle import Architecture, Vehicle

#: A strategy by name, or by its parameters (`hevsize.evaluator.strategies`).
Strategy = str | StrategyParams
_CACHE: dict[tuple[int, str, str, Strategy], tuple[Vehicle, CycleResult]] = {}
#: Runs of `ev_range`, each going on from the SOC the one before left, before it
#: extrapolates [-].
_RANGE_RUNS = 8
#: Whether `ev_range` runs a range that outlasts its first trace on to its end (see
#: `estimated_ranges`).
_SIMULATED_TO_END: ContextVar[bool] = ContextVar("simulated_to_end", default=True)


@contextmanager
def estimated_ranges() -> Iterator[None]:
    """Within the block, `ev_range` extrapolates a range that outlasts its first trace
    (linear in SOC, a few per cent long) instead of running it on to its end.

    For the refinement's many evaluations: the first trace covers 1.15 times the target,
    so a range that outlasts it meets its target by more than 15 %, which a few per cent
    cannot change, and running on to the end, where the battery's limits bind, costs
    ~0.3 s a call against 0.04 s (the sized BEV's 40 checks: over 10 s against 2 s).
    The figures a design reports are verified outside it.
    """
    token = _SIMULATED_TO_END.set(False)
    try:
        yield
    finally:
        _SIMULATED_TO_END.reset(token)


def energy_management(options: DesignOptions) -> Strategy:
    """The strategy a design's cycles are evaluated with: `DesignOptions.strategy` with its
    minimum engine on- and off-times and time in gear
    (`hevsize.evaluator.strategies.configured`)."""
    return configured(
        options.strategy, options.min_engine_on_s, options.min_engine_off_s, options.min_gear_s
    )


@cache
def shipped_cycle(name: str) -> Cycle:
    """A shipped cycle by name (cached)."""
    return load_cycle(name)


def positive_wheel_energy_j_per_m(cycle: str, glider: Glider) -> float:
    """Propulsion energy at the wheels per distance on a cycle [J/m]."""
    summary = wheel_energy_summary(wheel_demand(shipped_cycle(cycle), glider))
    return float(summary.positive_energy_j_per_m)


def _run(vehicle: Vehicle, cycle: str, mode: str, strategy: Strategy) -> CycleResult:
    """`_evaluate`, cached per vehicle object. The entry holds the vehicle, and a hit must
    be that same object: a key of ``id(vehicle)`` alone let a vehicle that the garbage
    collector had freed hand its results to a new one at the same address, so that the
    same targets file sized different designs from one run to the next (engine 123.08 or
    123.45 kW for the P2 + P4 plug-in; a review)."""
    key = (id(vehicle), cycle, mode, strategy)
    entry = _CACHE.get(key)
    if entry is None or entry[0] is not vehicle:
        if len(_CACHE) > 64:
            _CACHE.clear()
        entry = (vehicle, _evaluate(vehicle, shipped_cycle(cycle), mode, strategy))
        _CACHE[key] = entry
    return entry[1]


def _evaluate(vehicle: Vehicle, cycle: Cycle, mode: str, strategy: Strategy) -> CycleResult:
    pack = vehicle.battery
    if mode == "ev" and pack is not None:
        return evaluate(
            vehicle,
            cycle,
            strategy=strategy,
            initial_soc_frac=pack.soc_max_frac,
            cs_soc_frac=_range_end_soc(vehicle),
            charge_mode="charge_depleting",
        )
    return evaluate(vehicle, cycle, strategy=strategy, charge_mode="charge_sustaining")


def ev_energy_j_per_m(vehicle: Vehicle, cycle: str, strategy: Strategy = "ecms") -> float:
    """DC battery energy per distance in EV / charge-depleting operation [J/m]."""
    result = _run(vehicle, cycle, "ev", strategy)
    return result.battery_dc_energy_j / result.distance_m


def cs_fuel_m3_per_m(vehicle: Vehicle, cycle: str, strategy: Strategy = "ecms") -> float:
    """Charge-sustaining fuel volume per distance [m³/m], corrected to zero net energy
    change where the strategy allows (`hevsize.energy.reported_fuel_kg`)."""
    result = _run(vehicle, cycle, "cs", strategy)
    fuel_kg = reported_fuel_kg(result, grid=False)
    return fuel_kg / vehicle.fuel.density_kg_per_m3 / result.distance_m


@dataclass(frozen=True)
class RangeRun:
    """EV range from a repeated cycle.

    Attributes
    ----------
    range_m
        Distance at which the SOC reaches the bottom of the window [m], simulated (when
        the repetitions end first, more are run on from the SOC they left; extrapolated
        at the last run's rate only after `_RANGE_RUNS` runs).
    fuel_kg
        Fuel burned before that point [kg] (0 for a pure EV range).
    unmet_energy_j
        Wheel energy the powertrain could not deliver over the run [J].
    """

    range_m: float
    fuel_kg: float
    unmet_energy_j: float


def _range_end_soc(vehicle: Vehicle) -> float:
    """SOC at which the electric range ends: the bottom of a BEV's window, a plug-in's CS
    SOC (`Vehicle.cs_soc_frac`)."""
    pack = vehicle.battery
    assert pack is not None
    if vehicle.architecture is Architecture.bev or vehicle.cs_soc_frac is None:
        return pack.soc_min_frac
    return vehicle.cs_soc_frac


def ev_range(
    vehicle: Vehicle, cycle: str, expected_m: float, strategy: Strategy = "ecms"
) -> RangeRun:
    """All-electric range: the cycle repeated from a full window, up to the first step with
    the engine on, with demand the powertrain cannot meet, or with the SOC at the bottom
    of the window's charge-sustaining point `Vehicle.cs_soc_frac` (SAE J1711's actual
    all-electric range, not a blended range)."""
    pack = vehicle.battery
    if pack is None:
        return RangeRun(0.0, 0.0, 0.0)
    base = shipped_cycle(cycle)
    cs_soc = _range_end_soc(vehicle)
    trace = base.repeat(max(1, math.ceil(1.15 * expected_m / base.distance_m)))
    soc0, done_m, fuel_kg, unmet_j, rest_m = pack.soc_max_frac, 0.0, 0.0, 0.0, 0.0
    for _ in range(_RANGE_RUNS):
        result = evaluate(
            vehicle,
            trace,
            strategy=strategy,
            initial_soc_frac=soc0,
            cs_soc_frac=cs_soc,
            charge_mode="charge_depleting",
        )
        soc = np.asarray(result.steps["soc_frac"], dtype=float)
        dt = np.asarray(result.steps["dt_s"], dtype=float)
        distance = np.cumsum(np.asarray(result.steps["speed_m_per_s"], dtype=float) * dt)
        engine_on = np.asarray(result.steps["engine_on"], dtype=bool)
        deficit = np.asarray(result.steps["deficit_power_w"], dtype=float)
        below = np.flatnonzero((soc <= cs_soc + 1e-4) | engine_on | (deficit > 1.0))
        rate = np.asarray(result.steps.get("fuel_rate_g_per_s", np.zeros_like(dt)))
        fuel = np.cumsum(rate * dt) / 1e3
        # Unmet demand within the range, not beyond its end, where the trace drives on (the
        # note then reported how far the last trace overshot: 82-5506 Wh for one range).
        short = np.cumsum(np.maximum(deficit, 0.0) * dt)
        if below.size:
            i = int(below[0])
            before = float(short[i - 1]) if i > 0 else 0.0  # (the step that ends it not counted)
            return RangeRun(done_m + float(distance[i]), fuel_kg + float(fuel[i]), unmet_j + before)
        unmet_j += float(short[-1])
        used = soc0 - result.soc_final_frac
        if not used > 0:
            return RangeRun(math.inf, fuel_kg + float(fuel[-1]), unmet_j)
        # The trace ended first: the rest is run on from the SOC it left, so that the range
        # is simulated to its end. (It was extrapolated linearly in SOC, too far: the
        # open-circuit voltage falls with the SOC and each per cent of it holds less
        # energy; the sized BEV's 453.3 km were 442.2 km simulated, a review found.) The
        # linear estimate of the rest is long, so whole cycles run on to 97 % of it, and
        # the last piece to 102 %: little of it is driven past the end, where the
        # evaluator's bottom-of-window fixed point is slow.
        # (The SOC after the last step, not at its start: a continuation starts there.)
        soc0 = result.soc_final_frac
        rest_m = float(distance[-1]) * (soc0 - cs_soc) / used
        done_m, fuel_kg = done_m + float(distance[-1]), fuel_kg + float(fuel[-1])
        if not _SIMULATED_TO_END.get():
            break
        if rest_m > 1.5 * base.distance_m:
            trace = base.repeat(max(1, math.floor(0.97 * rest_m / base.distance_m)))
        else:
            trace = _first_metres(base, 1.02 * rest_m)
    return RangeRun(done_m + rest_m, fuel_kg, unmet_j)


def _first_metres(base: Cycle, length_m: float) -> Cycle:
    """The first `length_m` [m] of `base` repeated (trapezoid distance, as
    `Cycle.distance_m`), ended at the sample where it is reached."""
    trace = base.repeat(max(1, math.ceil(length_m / base.distance_m)))
    steps = np.diff(trace.time_s) * 0.5 * (trace.speed_m_per_s[1:] + trace.speed_m_per_s[:-1])
    reached = np.flatnonzero(np.cumsum(steps) >= length_m)
    if not reached.size or reached[0] + 1 >= trace.time_s.size - 1:
        return trace
    return trace.window(float(trace.time_s[0]), float(trace.time_s[reached[0] + 1]))


def _cycles_of(name: str) -> tuple[tuple[str, float], ...]:
    if name == COMBINED_CYCLE:
        return (("udds", 1.0), ("hwfet", 0.0))
    return ((name, 1.0),)


@dataclass(frozen=True)
class Consumption:
    """Per-distance figures on one cycle or the 55/45 combination.

    Attributes
    ----------
    fuel_m3_per_m
        Fuel volume per distance [m³/m].
    energy_j_per_m
        Fuel energy (LHV) + net battery DC energy per distance [J/m] (a charge-sustaining
        run with corrected fuel: its fuel energy alone, see `_figures`).
    utility_factor_frac
        UF weight of the charge-depleting part (0 for non-plug-ins) [-].
    unmet_energy_j
        Demand not delivered on the runs [J].
    """

    fuel_m3_per_m: float
    energy_j_per_m: float
    utility_factor_frac: float
    unmet_energy_j: float


def consumption(vehicle: Vehicle, cycle: str, strategy: Strategy = "ecms") -> Consumption:
    """CS figures, UF-weighted with the CD figures for a plug-in; 55/45 for "combined"."""
    parts = [_one_cycle(vehicle, name, strategy) for name, _ in _cycles_of(cycle)]
    if len(parts) == 1:
        return parts[0]
    city, highway = parts
    return Consumption(
        float(weighted_per_distance(city.fuel_m3_per_m, highway.fuel_m3_per_m)),
        float(weighted_per_distance(city.energy_j_per_m, highway.energy_j_per_m)),
        float(weighted_per_distance(city.utility_factor_frac, highway.utility_factor_frac)),
        city.unmet_energy_j + highway.unmet_energy_j,
    )


def _figures(vehicle: Vehicle, result: CycleResult, *, grid: bool) -> tuple[float, float]:
    """Fuel volume and fuel + battery DC energy per distance of a run; a charge-sustaining
    run (`grid` False) with its fuel corrected to zero net energy change counts no battery
    energy, the correction having priced it in."""
    fuel_kg = reported_fuel_kg(result, grid=grid)
    fuel_j = float(fuel_energy_j(fuel_kg, vehicle.fuel)) if vehicle.engine else 0.0
    battery_j = 0.0 if uses_corrected_fuel(result, grid=grid) else result.battery_dc_energy_j
    energy = (fuel_j + battery_j) / result.distance_m
    return fuel_kg / vehicle.fuel.density_kg_per_m3 / result.distance_m, energy


def _one_cycle(vehicle: Vehicle, cycle: str, strategy: Strategy) -> Consumption:
    bev = vehicle.engine is None
    cs = _run(vehicle, cycle, "ev" if bev else "cs", strategy)
    fuel_cs, energy_cs = _figures(vehicle, cs, grid=bev)
    if not vehicle.plug_in or vehicle.battery is None:
        return Consumption(fuel_cs, energy_cs, 0.0, cs.unmet.energy_j)
    cd = _run(vehicle, cycle, "ev", strategy)
    fuel_cd, energy_cd = _figures(vehicle, cd, grid=True)
    # The CD range draws the window down to the CS SOC (`_range_end_soc`), not all of it.
    pack = vehicle.battery
    reach = (pack.soc_max_frac - _range_end_soc(vehicle)) / (pack.soc_max_frac - pack.soc_min_frac)
    per_m = max(cd.battery_dc_energy_j / cd.distance_m, 1e-9)
    cd_range = reach * pack.usable_energy_j / per_m
    uf = float(utility_factor_frac(cd_range, cycle_uf_curve(cycle)))
    return Consumption(
        uf * fuel_cd + (1.0 - uf) * fuel_cs,
        uf * energy_cd + (1.0 - uf) * energy_cs,
        uf,
        cs.unmet.energy_j + cd.unmet.energy_j,
    )
