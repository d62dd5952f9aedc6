"""Energy results of a vehicle over the test cycles, the way the regulations run them.

Orchestration only (no equations): for each cycle,

- conventional vehicles and charge-sustaining hybrids: one charge-sustaining run;
- battery-electric vehicles: one run, its DC energy recharged from the grid through the
  charger;
- plug-in hybrids: the cycle repeated from full charge, each repetition starting at the SOC
  the previous one ended with, until a repetition reaches the charge-sustaining SOC (the
  transitional cycle of SAE J1711: the one in which the vehicle changes from charge-
  depleting to charge-sustaining operation); then one charge-sustaining run; the results
  are utility-factor weighted (SAE J2841; UDDS and HWFET on its city and highway fleet
  curves, `hevsize.metrics.cycle_uf_curve`) by `hevsize.metrics.plugin_metrics`.

The fuel of a charge-sustaining run is corrected to zero net energy change
(`reported_fuel_kg`).

Then the city/highway combination (55 % UDDS / 45 % HWFET) when both cycles were run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from hevsize import cycles as cycle_lib
from hevsize import units
from hevsize.evaluator import CycleResult, evaluate
from hevsize.evaluator.strategies import StrategyParams
from hevsize.metrics import (
    CombinedMetrics,
    CycleMetrics,
    PluginMetrics,
    combined_metrics,
    cycle_metrics,
    cycle_uf_curve,
    plugin_metrics,
)
from hevsize.vehicle import Architecture, Vehicle

#: Largest number of charge-depleting repetitions before giving up [-]: 60 UDDS
#: repetitions are 720 km, beyond any plug-in hybrid's electric range.
MAX_CD_REPETITIONS = 60
#: SOC margin above the CS SOC that still counts as "reached" by a strategy without a
#: recorded switch, where the engine ran [-] (the SOC-window check's order of magnitude).
CS_REACHED_TOLERANCE_FRAC = 1e-3
#: The cycles of the city/highway combination.
CITY_CYCLE, HIGHWAY_CYCLE = "udds", "hwfet"


@dataclass(frozen=True)
class CycleEnergy:
    """Everything known about one cycle of the energy evaluation.

    Attributes
    ----------
    name
        Cycle name.
    result
        The charge-sustaining (or, for a BEV, the only) run.
    metrics
        Metrics of that run.
    cd_results
        Plug-ins: the charge-depleting repetitions, the transitional one last.
    cd_metrics
        Metrics of each charge-depleting repetition.
    plugin
        Plug-ins: the utility-factor weighted metrics, else None.
    """

    name: str
    result: CycleResult
    metrics: CycleMetrics
    cd_results: tuple[CycleResult, ...] = ()
    cd_metrics: tuple[CycleMetrics, ...] = ()
    plugin: PluginMetrics | None = None

    @property
    def headline(self) -> CycleMetrics | PluginMetrics:
        """The figure a label would show: UF-weighted for plug-ins, else the run itself."""
        return self.plugin if self.plugin is not None else self.metrics


@dataclass(frozen=True)
class EnergyEvaluation:
    """Energy results over a set of cycles, and their 55/45 combinations when available.

    Attributes
    ----------
    cycles
        Per cycle, in the order asked for.
    combined
        55/45 UDDS/HWFET of the charge-sustaining (BEV: the only) runs.
    plugin_combined
        Plug-ins: 55/45 of the utility-factor weighted results (the EcoCAR figure).
    strategy
        Energy-management strategy used: a name, or the parameters with which it ran.
    notes
        Diagnostics worth a reader's attention (unmet demand).
    """

    cycles: Mapping[str, CycleEnergy]
    combined: CombinedMetrics | None
    plugin_combined: CombinedMetrics | None
    strategy: str | StrategyParams
    notes: tuple[str, ...] = field(default=())

    @property
    def headline_combined(self) -> CombinedMetrics | None:
        """The combined figure of the vehicle: UF-weighted for plug-ins."""
        return self.plugin_combined if self.plugin_combined is not None else self.combined


def evaluate_energy(
    vehicle: Vehicle, cycle_names: Sequence[str], *, strategy: str | StrategyParams = "ecms"
) -> EnergyEvaluation:
    """Run the regulatory cycle evaluation of `vehicle` (see the module docstring)."""
    found = {name: _cycle_energy(vehicle, name, strategy) for name in cycle_names}
    combined = plugin_combined = None
    if CITY_CYCLE in found and HIGHWAY_CYCLE in found:
        city, highway = found[CITY_CYCLE], found[HIGHWAY_CYCLE]
        combined = combined_metrics(city.metrics, highway.metrics)
        if city.plugin is not None and highway.plugin is not None:
            plugin_combined = combined_metrics(city.plugin, highway.plugin)
    notes = tuple(
        f"{name}: the powertrain missed {energy.result.unmet.energy_j / units.WH_TO_J:.1f} Wh of "
        f"the demanded wheel energy (worst at t = {energy.result.unmet.time_of_max_s:.0f} s)"
        for name, energy in found.items()
        if energy.result.unmet.energy_j > 0.0
    ) + tuple(
        f"{name}: {len(energy.cd_results)} charge-depleting repetitions did not reach the "
        "charge-sustaining SOC; the utility-factor weighting has no transitional cycle"
        for name, energy in found.items()
        if energy.cd_results and not _reached_cs(vehicle, energy.cd_results[-1])
    )
    return EnergyEvaluation(
        cycles=found,
        combined=combined,
        plugin_combined=plugin_combined,
        strategy=strategy,
        notes=notes,
    )


def _cycle_energy(vehicle: Vehicle, name: str, strategy: str | StrategyParams) -> CycleEnergy:
    cycle = cycle_lib.load_cycle(name)
    if vehicle.architecture is Architecture.bev:
        result = evaluate(vehicle, cycle, strategy=strategy)
        return CycleEnergy(name, result, _metrics(vehicle, result, grid=True))
    if not vehicle.plug_in:
        result = evaluate(vehicle, cycle, strategy=strategy, charge_mode="charge_sustaining")
        return CycleEnergy(name, result, _metrics(vehicle, result, grid=False))
    cd_results = _charge_depleting_runs(vehicle, cycle, strategy)
    cs_result = evaluate(vehicle, cycle, strategy=strategy, charge_mode="charge_sustaining")
    cd_metrics = tuple(_metrics(vehicle, r, grid=True) for r in cd_results)
    cs_metrics = _metrics(vehicle, cs_result, grid=False)
    return CycleEnergy(
        name,
        cs_result,
        cs_metrics,
        cd_results=cd_results,
        cd_metrics=cd_metrics,
        plugin=plugin_metrics(cd_metrics, cs_metrics, cycle_uf_curve(name)),
    )


def _reached_cs(vehicle: Vehicle, run: CycleResult) -> bool:
    """The repetition `run` is the transitional cycle: charge sustaining began in it (SAE
    J1711: the cycle in which the vehicle changes from charge-depleting to charge-sustaining
    operation).

    ECMS records its switch (``diagnostics["cd_end_time_s"]``, None where the SOC never
    came down to the CS SOC). Otherwise (the rules, a fixed ``s``) the SOC decides: its
    lowest value, not its last (once charge sustaining, the SOC is held about the target
    and may end a few tenths of a per cent above it), at the CS SOC, or within
    `CS_REACHED_TOLERANCE_FRAC` above it where the engine ran in the repetition. (A
    repetition whose lowest SOC came within the tolerance on electricity alone is charge
    depleting: a sized plug-in's second WLTC 3b, from 0.588 down to 0.185999 against the CS
    SOC 0.185 and ending at 0.204 without fuel, was taken as transitional, which gave a CD
    cycle range of 46.5 km instead of 69.8 km and a UF of 51 % instead of 64 %.)
    """
    cs_soc = vehicle.cs_soc_frac
    if cs_soc is None:
        return False
    if "cd_end_time_s" in run.diagnostics:
        return run.diagnostics["cd_end_time_s"] is not None
    if run.soc_min_frac <= cs_soc:
        return True
    return run.soc_min_frac <= cs_soc + CS_REACHED_TOLERANCE_FRAC and run.fuel_mass_kg > 0.0


def _charge_depleting_runs(
    vehicle: Vehicle, cycle: cycle_lib.Cycle, strategy: str | StrategyParams
) -> tuple[CycleResult, ...]:
    """Repeat `cycle` from full charge until a repetition reaches the CS SOC."""
    assert vehicle.battery is not None
    soc = vehicle.battery.soc_max_frac  # a plug-in starts fully charged
    runs: list[CycleResult] = []
    for _ in range(MAX_CD_REPETITIONS):
        run = evaluate(
            vehicle, cycle, strategy=strategy, charge_mode="charge_depleting", initial_soc_frac=soc
        )
        runs.append(run)
        if _reached_cs(vehicle, run) or run.soc_final_frac >= soc:
            break
        soc = run.soc_final_frac
    return tuple(runs)


def recharge_energy_j(vehicle: Vehicle, result: CycleResult) -> float:
    """DC energy that restores the SOC a run started with [J] (0 without a battery).

    The chemical energy drawn, ``sum Voc I dt`` from the energy audit, divided by the
    coulombic efficiency of the recharge (a charge of Q ampere-hours stores eta_c Q). The
    pack's ohmic loss while recharging at the wall (a few tenths of a per cent at the C/5
    or so of a Level 2 charger) is neglected.
    """
    if vehicle.battery is None:
        return 0.0
    efficiency = vehicle.battery.cell.coulombic_efficiency_frac
    return result.audit.battery_chemical_j / efficiency


def uses_corrected_fuel(result: CycleResult, *, grid: bool) -> bool:
    """Whether a run's metrics use its fuel corrected to zero net energy change: a
    charge-sustaining run (`grid` False) whose strategy gives the marginal value of charge
    (ECMS, `CycleResult.fuel_soc_corrected_kg` not NaN). A run charged from the grid
    (`grid`: charge-depleting, BEV) keeps its own fuel: its battery energy is bought."""
    return not grid and not math.isnan(result.fuel_soc_corrected_kg)


def reported_fuel_kg(result: CycleResult, *, grid: bool) -> float:
    """The fuel a cycle's metrics use [kg]: corrected to zero net energy change (SAE
    J1711-2023 S-factor correction) where `uses_corrected_fuel`, else the fuel as run
    (inside the ±1 % J1711 band)."""
    if uses_corrected_fuel(result, grid=grid):
        return result.fuel_soc_corrected_kg
    return result.fuel_mass_kg


def _metrics(vehicle: Vehicle, result: CycleResult, *, grid: bool) -> CycleMetrics:
    return cycle_metrics(
        result.distance_m,
        reported_fuel_kg(result, grid=grid),
        vehicle.fuel,
        result.battery_dc_energy_j,
        charger_efficiency_frac=vehicle.charger_efficiency_frac if grid else None,
        recharge_energy_j=recharge_energy_j(vehicle, result),
        delta_soc_frac=result.delta_soc_frac,
        engine_on_frac=result.engine_on_frac,
    )
