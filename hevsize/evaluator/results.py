"""Results of a cycle evaluation: per-step arrays, per-cycle summary, energy audit.

Every number is SI with its unit in the name (docs/design.md, "Conventions"); report units
appear only in the explicitly named ``fuel_l_per_100km``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from enum import IntEnum
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from hevsize.errors import HevsizeError
from hevsize.evaluator.audit import EnergyAudit
from hevsize.evaluator.points import FIELDS, EngineOnReason, Mode
from hevsize.units import KM_TO_M, L_TO_M3

if TYPE_CHECKING:
    import pandas as pd

#: The per-step arrays of `CycleResult.steps`: name -> unit (and meaning).
STEP_FIELDS: Mapping[str, str] = MappingProxyType(
    {
        "time_s": "s (end of the step)",
        "dt_s": "s",
        "speed_m_per_s": "m/s (representative speed of the step)",
        "wheel_force_n": "N (total demand, + propulsion)",
        "wheel_power_w": "W (demand F v)",
        "front_wheel_power_w": "W (powertrain, front axle)",
        "rear_wheel_power_w": "W (powertrain, rear axle)",
        "mode": "Mode code (0 standstill, 1 ev, 2 parallel, 3 engine_only, 4 series, 5 braking)",
        "gear": "- (0 neutral)",
        "engine_on": "bool",
        "engine_on_reason": (
            "EngineOnReason code (0 off, 1 demand, 2 charging, 3 least_cost, 4 power_threshold,"
            " 5 speed_threshold, 6 low_soc, 7 min_on_time, 8 no_stop_start, 9 min_off_time)"
        ),
        **FIELDS,
        "friction_brake_power_w": "W (>= 0, dissipated)",
        "deficit_power_w": "W (>= 0, demand not delivered)",
        "battery_current_a": "A (+ discharge)",
        "battery_voc_v": "V (open-circuit)",
        "battery_voltage_v": "V (terminal)",
        "battery_resistance_ohm": "ohm",
        "soc_frac": "- (at the start of the step)",
        "feasible": "bool (every component inside its envelope)",
    }
)


class UnmetDemandError(HevsizeError):
    """The powertrain could not deliver the demanded wheel power (``on_unmet="error"``)."""


@dataclass(frozen=True)
class UnmetDemand:
    """Where the powertrain could not follow the trace.

    Attributes
    ----------
    energy_j
        Total wheel energy demanded but not delivered [J].
    max_power_w
        Largest deficit power [W] (0 when every step was met).
    time_of_max_s
        End time of the step with the largest deficit [s] (NaN when none).
    n_steps
        Number of steps with a deficit above 1 W.
    accessory_energy_j
        Electrical accessory energy shed at the bottom of the SOC window [J].
        (Where the pack could not carry it: `hevsize.evaluator.limits`.)
    """

    energy_j: float
    max_power_w: float
    time_of_max_s: float
    n_steps: int
    accessory_energy_j: float = 0.0


@dataclass(frozen=True, eq=False)
class CycleResult:
    """Outcome of `hevsize.evaluator.evaluate` on one cycle (SI units).

    Attributes
    ----------
    cycle_name, vehicle_name, architecture, strategy
        What was evaluated and how.
    duration_s, distance_m
        Cycle time [s] and distance [m].
    fuel_mass_kg
        Fuel burned [kg].
    fuel_volume_m3
        Fuel burned [m^3] (mass / density).
    fuel_soc_corrected_kg
        Fuel corrected to zero net battery energy change, SAE J1711-2023 [kg].
        The S-factor correction with the ECMS equivalence factor as S
        (`hevsize.evaluator.assemble.soc_corrected_fuel_kg`): the figure to compare
        charge-sustaining designs by. Equal to `fuel_mass_kg` without a battery or an
        engine; NaN where no single equivalence factor held (rule-based or adaptive
        strategy, a charge-depleting part, the SOC-window guard) or |NEC| exceeds
        `hevsize.evaluator.assemble.SOC_CORRECTION_MAX_NEC_FRAC` (2 %).
    soc_initial_frac, soc_final_frac, delta_soc_frac
        SOC at the start, at the end, and the change [-].
    soc_min_frac, soc_max_frac
        Extremes of the SOC trajectory [-].
    soc_in_window
        The trajectory stayed inside the pack's ``[soc_min_frac, soc_max_frac]``.
    battery_dc_energy_j
        Net terminal energy drawn from the battery ``sum P dt`` [J] (+ discharge).
    nec_frac
        SAE J1711 net energy change ``-ΔAh V_nom`` over the fuel energy [-] (signed,
        + net discharge; NaN without fuel).
    engine_on_frac
        Share of the cycle time the engine runs [-].
    engine_starts
        Number of engine starts.
    braking_energy_j, regen_recovered_frac
        Braking energy demanded at the wheels [J], and the share of it taken by the
        machines (the rest went to the friction brakes or the engine) [-].
    infeasible_steps
        Steps whose chosen point lies outside a component envelope (none feasible).
    battery_limit_steps
        Steps violating the battery current or voltage limits at the actual SOC.
    equivalence_factor
        ECMS equivalence factor of the charge-sustaining part (NaN otherwise) [-].
    unmet
        `UnmetDemand` summary.
    audit
        `EnergyAudit`.
    steps
        Read-only per-step arrays, names and units in `STEP_FIELDS`.
    diagnostics
        Strategy details (iterations, convergence, phase switch time...).
    """

    cycle_name: str
    vehicle_name: str
    architecture: str
    strategy: str
    duration_s: float
    distance_m: float
    fuel_mass_kg: float
    fuel_volume_m3: float
    fuel_soc_corrected_kg: float
    soc_initial_frac: float
    soc_final_frac: float
    delta_soc_frac: float
    soc_min_frac: float
    soc_max_frac: float
    soc_in_window: bool
    battery_dc_energy_j: float
    nec_frac: float
    engine_on_frac: float
    engine_starts: int
    braking_energy_j: float
    regen_recovered_frac: float
    infeasible_steps: int
    battery_limit_steps: int
    equivalence_factor: float
    unmet: UnmetDemand
    audit: EnergyAudit
    steps: Mapping[str, np.ndarray]
    diagnostics: Mapping[str, Any] = field(default_factory=dict)

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickle (e.g. back from a worker process of `evaluate_batch`) with plain dicts
        for the read-only mappings, which cannot be pickled themselves."""
        state = {f.name: getattr(self, f.name) for f in fields(self)}
        state["steps"] = dict(self.steps)
        state["diagnostics"] = dict(self.diagnostics)
        return (_cycle_result, (state,))

    @property
    def fuel_l_per_100km(self) -> float:
        """Fuel consumption in the report unit L/100 km (NaN for a zero distance)."""
        if self.distance_m <= 0.0:
            return float("nan")
        return self.fuel_volume_m3 / L_TO_M3 / (self.distance_m / (100.0 * KM_TO_M))

    @property
    def fuel_soc_corrected_l_per_100km(self) -> float:
        """`fuel_soc_corrected_kg` in L/100 km, through the density of the fuel burned (NaN
        where it is NaN, the distance is zero, or no fuel was burned to give the density)."""
        if self.fuel_soc_corrected_kg == self.fuel_mass_kg:
            return self.fuel_l_per_100km
        if self.fuel_mass_kg <= 0.0:
            return float("nan")
        return self.fuel_l_per_100km * (self.fuel_soc_corrected_kg / self.fuel_mass_kg)

    @property
    def gear_shifts(self) -> int:
        """Number of changes from one engaged gear to another (gear > 0 before and after;
        to and from neutral, e.g. at rest or in EV with the gearbox in neutral, not
        counted)."""
        gear = np.asarray(self.steps["gear"])
        return int(np.sum((gear[1:] != gear[:-1]) & (gear[1:] > 0) & (gear[:-1] > 0)))

    @property
    def modes(self) -> list[str]:
        """Mode name of each step."""
        return [Mode(int(m)).name for m in self.steps["mode"]]

    @property
    def engine_on_reasons(self) -> list[str]:
        """`EngineOnReason` name of each step (``off`` where the engine is off)."""
        return [EngineOnReason(int(r)).name for r in self.steps["engine_on_reason"]]

    def engine_on_time_by_reason_s(self) -> dict[str, float]:
        """Engine-on time per `EngineOnReason` [s] (every reason but ``off``, zeros
        included); the values add up to ``engine_on_frac * duration_s``."""
        times = self._time_by("engine_on_reason", EngineOnReason)
        del times[EngineOnReason.off.name]
        return times

    def time_by_mode_s(self) -> dict[str, float]:
        """Time per `Mode` [s], by name (zeros included); the values add up to
        `duration_s`."""
        return self._time_by("mode", Mode)

    def _time_by(self, name: str, codes: type[IntEnum]) -> dict[str, float]:
        """Time per code of the per-step array `name` [s], by code name (zeros included)."""
        totals = np.bincount(self.steps[name], weights=self.steps["dt_s"], minlength=len(codes))
        return {c.name: float(totals[c]) for c in codes}

    def to_dataframe(self) -> pd.DataFrame:
        """The per-step arrays as a pandas DataFrame (one row per step, `STEP_FIELDS`),
        with the names of the modes and engine-on reasons."""
        import pandas as pd

        frame = pd.DataFrame({name: np.asarray(self.steps[name]) for name in STEP_FIELDS})
        frame["mode_name"] = self.modes
        frame["engine_on_reason_name"] = self.engine_on_reasons
        return frame

    def summary(self) -> dict[str, float]:
        """Per-cycle numbers as a flat dict (SI, plus ``fuel_l_per_100km``)."""
        return {
            "duration_s": self.duration_s,
            "distance_m": self.distance_m,
            "fuel_mass_kg": self.fuel_mass_kg,
            "fuel_l_per_100km": self.fuel_l_per_100km,
            "fuel_soc_corrected_l_per_100km": self.fuel_soc_corrected_l_per_100km,
            "delta_soc_frac": self.delta_soc_frac,
            "battery_dc_energy_j": self.battery_dc_energy_j,
            "nec_frac": self.nec_frac,
            "engine_on_frac": self.engine_on_frac,
            "engine_starts": float(self.engine_starts),
            "regen_recovered_frac": self.regen_recovered_frac,
            "unmet_energy_j": self.unmet.energy_j,
            "unmet_accessory_energy_j": self.unmet.accessory_energy_j,
            "infeasible_steps": float(self.infeasible_steps),
            "audit_relative_residual": self.audit.relative_residual,
        }


def _cycle_result(state: dict[str, Any]) -> CycleResult:
    """A `CycleResult` from its pickled state: the per-step arrays read-only again."""
    for values in state["steps"].values():
        values.setflags(write=False)
    steps = MappingProxyType(state["steps"])
    diagnostics = MappingProxyType(state["diagnostics"])
    return CycleResult(**{**state, "steps": steps, "diagnostics": diagnostics})
