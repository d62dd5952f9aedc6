"""Turn the chosen operating points of every step into a `CycleResult`."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from hevsize.components.battery import AH_TO_C
from hevsize.evaluator.audit import EnergyAudit, energy_audit
from hevsize.evaluator.axes import COST_FIELDS
from hevsize.evaluator.battery_path import BatteryTrace, battery_trace, within_window
from hevsize.evaluator.candidates import CandidateSet
from hevsize.evaluator.limits import Repair, Tracer, enforce_battery_limits, started_by_limits
from hevsize.evaluator.paths import Powertrain, Steps
from hevsize.evaluator.points import DEFICIT_THRESHOLD_W, Mode, OperatingPoints, scatter_points
from hevsize.evaluator.reasons import final_reasons
from hevsize.evaluator.results import CycleResult, UnmetDemand, UnmetDemandError
from hevsize.vehicle import Architecture


def chosen_points(
    sets: list[CandidateSet], choices: list[NDArray[np.intp]], n_steps: int
) -> OperatingPoints:
    """The chosen candidate of every step, as flat per-step arrays."""
    parts = [(c.index, c.points.take(k)) for c, k in zip(sets, choices, strict=True)]
    return scatter_points((n_steps,), parts)


def chosen_cost_fields(
    sets: list[CandidateSet], choices: list[NDArray[np.intp]], n_steps: int
) -> dict[str, np.ndarray]:
    """Only the `axes.COST_FIELDS` of the chosen candidates (no re-evaluation), per step."""
    out: dict[str, np.ndarray] = {}
    for name in COST_FIELDS:
        values = np.zeros(n_steps, dtype=sets[0].points[name].dtype)
        for c, k in zip(sets, choices, strict=True):
            values[c.index] = np.take_along_axis(c.points[name], k[:, np.newaxis], axis=1)[:, 0]
        out[name] = values
    return out


def engine_start_steps(pt: Powertrain, engine_on: np.ndarray) -> np.ndarray:
    """Steps in which the engine starts (a hybrid's engine is off before the cycle)."""
    before = np.concatenate(([pt.arch is Architecture.conventional], engine_on[:-1]))
    return np.asarray(engine_on & ~before)


def terminal_power_w(
    pt: Powertrain,
    points: Mapping[str, np.ndarray] | OperatingPoints,
    steps: Steps,
    start_energy_j: float,
) -> np.ndarray:
    """Battery terminal power per step, the engine's cranking energy included [W]."""
    starts = engine_start_steps(pt, np.asarray(points["engine_on"]))
    return np.asarray(points["battery_power_w"] + starts * start_energy_j / steps.dt_s)


def trace(pt: Powertrain, power_w: np.ndarray, steps: Steps, soc0: float) -> BatteryTrace:
    """Battery trace; a vehicle without a battery gets zeros (and NaN SOC)."""
    pack = pt.vehicle.battery
    if pack is not None:
        return battery_trace(pack, power_w, steps.dt_s, soc0)
    zero = np.zeros_like(power_w)
    return BatteryTrace(
        np.full(power_w.size + 1, np.nan),
        zero,
        zero,
        zero,
        zero,
        power_w,
        np.ones(power_w.size, bool),
    )


def battery_tracer(
    pt: Powertrain,
    steps: Steps,
    soc0: float,
    start_energy_j: float,
    seed: tuple[np.ndarray, BatteryTrace] | None = None,
) -> Tracer:
    """Terminal power (`terminal_power_w`) and battery trace (`trace`) of chosen points,
    the last points traced remembered: `limits.enforce_battery_limits` traces the points
    it returns, and its callers trace them once more. `seed` is a terminal power and its
    trace already computed (by the strategy): reused when the power is the same."""
    last: list[tuple[OperatingPoints, tuple[np.ndarray, BatteryTrace]]] = []

    def tracer(points: OperatingPoints) -> tuple[np.ndarray, BatteryTrace]:
        if not last or last[0][0] is not points:
            power = terminal_power_w(pt, points, steps, start_energy_j)
            # The trace is a function of the terminal power alone (given steps and SOC0).
            if seed is not None and np.array_equal(power, seed[0]):
                tr = seed[1]
            else:
                tr = trace(pt, power, steps, soc0)
            last[:] = [(points, (power, tr))]
        return last[0][1]

    return tracer


def delta_charge_c(pt: Powertrain, tr: BatteryTrace) -> float:
    """Net charge drawn over the cycle from the SOC change [C] (+ discharge)."""
    pack = pt.vehicle.battery
    if pack is None:
        return 0.0
    return float((tr.soc_frac[0] - tr.soc_frac[-1]) * pack.capacity_ah * AH_TO_C)


#: Largest |NEC| / fuel energy at which the zero-NEC correction is given [-]: the window
#: SAE J1711-2023 allows with its S-factor correction (±2 %, SAE paper 2026-01-0422). Inside
#: it the correction agrees with the charge-sustaining one to ≤ 0.3 % (measured on runs at
#: fixed equivalence factors, docs/validation.md); beyond, on the charging side, the SOC
#: window's charge limits bend the fuel-NEC front (+1.1 % at -4.3 %, +4.7 % at -5.4 %).
SOC_CORRECTION_MAX_NEC_FRAC: float = 0.02


def soc_corrected_fuel_kg(
    fuel_kg: float, charge_drawn_c: float, fuel_per_charge_j_per_c: float, lhv_j_per_kg: float
) -> float:
    """Fuel of a charge-sustaining run corrected to zero net battery energy change.

    Parameters
    ----------
    fuel_kg
        Fuel burned over the run [kg].
    charge_drawn_c
        Net charge drawn from the battery, ``ΔQ`` [C] (+ discharge).
    fuel_per_charge_j_per_c
        Fuel energy a coulomb is worth at the margin, ``s Voc(SOC_ref)`` [J/C].
    lhv_j_per_kg
        Lower heating value of the fuel [J/kg].

    Returns
    -------
    float
        ``m_corr = m_f + s Voc(SOC_ref) ΔQ / LHV`` [kg].

    Notes
    -----
    The S-factor correction of SAE J1711 (2023 revision): charge-sustaining results are
    corrected to zero NEC by a dimensionless S, the ratio of marginal fuel energy to
    marginal NEC ([2] puts practical values near 3). Here S is the vehicle's own: the ECMS
    equivalence factor ``s`` is the co-state of Pontryagin's minimum principle, the marginal
    fuel energy per unit of battery (chemical) energy at the optimum [3], [4]. The
    correction is first order: fuel against NEC is convex (a Pareto front), so the tangent
    undershoots it slightly, by ~0.1 % for |NEC| up to ~2 % of the fuel energy
    (docs/validation.md); `_result` gives it only within `SOC_CORRECTION_MAX_NEC_FRAC`.

    References
    ----------
    .. [1] SAE J1711 (2023), *Recommended Practice for Measuring the Exhaust Emissions and
       Fuel Economy of Hybrid-Electric Vehicles, Including Plug-in Hybrid Vehicles*.
    .. [2] SAE technical paper 2026-01-0422, *Establishing a Standard S-Factor: Improving
       Accuracy and Flexibility in SOC Corrections for HEV Testing* (abstract).
    .. [3] Onori, S., Serrao, L., Rizzoni, G., *Hybrid Electric Vehicles: Energy Management
       Strategies*, Springer 2016, ch. 5.
    .. [4] Serrao, L., Onori, S., Rizzoni, G., "A comparative analysis of energy management
       strategies for hybrid electric vehicles", J. Dyn. Syst. Meas. Control 133(3),
       031012, 2011.
    """
    return fuel_kg + fuel_per_charge_j_per_c * charge_drawn_c / lhv_j_per_kg


def _unmet(steps: Steps, deficit_w: np.ndarray, aux_shed_w: np.ndarray) -> UnmetDemand:
    over = deficit_w > DEFICIT_THRESHOLD_W
    accessories_j = float(np.sum(aux_shed_w * steps.dt_s))
    if not np.any(over):
        energy_j = float(np.sum(deficit_w * steps.dt_s))
        return UnmetDemand(energy_j, 0.0, float("nan"), 0, accessories_j)
    worst = int(np.argmax(deficit_w))
    return UnmetDemand(
        float(np.sum(deficit_w * steps.dt_s)),
        float(deficit_w[worst]),
        float(steps.time_s[worst]),
        int(np.sum(over)),
        accessories_j,
    )


def step_arrays(
    steps: Steps, points: OperatingPoints, tr: BatteryTrace, engine_on_reason: NDArray[np.intp]
) -> dict[str, np.ndarray]:
    """The `STEP_FIELDS` arrays (read-only)."""
    v = steps.speed_m_per_s
    arrays = {name: np.array(values) for name, values in points.arrays.items()}
    arrays.update(
        engine_on_reason=engine_on_reason,
        time_s=steps.time_s,
        dt_s=steps.dt_s,
        speed_m_per_s=v,
        wheel_force_n=steps.force_n,
        wheel_power_w=steps.power_w,
        front_wheel_power_w=arrays["front_force_n"] * v,
        rear_wheel_power_w=arrays["rear_force_n"] * v,
        friction_brake_power_w=-arrays["friction_brake_force_n"] * v,
        deficit_power_w=arrays["deficit_force_n"] * v,
        battery_current_a=tr.current_a,
        battery_voc_v=tr.voc_v,
        battery_voltage_v=tr.terminal_voltage_v,
        battery_resistance_ohm=tr.resistance_ohm,
        soc_frac=tr.soc_frac[:-1],
        battery_power_w=tr.power_w,
    )
    for values in arrays.values():
        values.setflags(write=False)
    return arrays


def assemble(
    pt: Powertrain,
    steps: Steps,
    points: OperatingPoints,
    *,
    strategy: str,
    soc0: float,
    start_energy_j: float,
    equivalence_factor: float = float("nan"),
    diagnostics: dict[str, object] | None = None,
    on_unmet: str = "report",
    rescale: Repair | None = None,
    traced: tuple[np.ndarray, BatteryTrace] | None = None,
    fuel_per_charge_j_per_c: float = float("nan"),
    rule_reasons: NDArray[np.intp] | None = None,
    ev_available: NDArray[np.bool_] | None = None,
    held: NDArray[np.intp] | None = None,
    within_limits: bool = False,
) -> CycleResult:
    """Battery limits at the actual SOC (`limits.enforce_battery_limits`), battery trace,
    audit and summary of the chosen points (`traced`: a terminal power and its trace the
    strategy computed, see `battery_tracer`; `fuel_per_charge_j_per_c`: the marginal value
    of charge for `soc_corrected_fuel_kg`, NaN where the strategy has none). The engine-on
    reasons (`reasons.final_reasons`) come from the rules' labels (`rule_reasons`) or, for
    ECMS, from where an engine-off point was available (`ev_available`) and where the
    minimum on/off-times held the engine on (`held`). With `within_limits`, the points
    are already `enforce_battery_limits`' output on this trace (ECMS's charge-sustaining
    search, which masks its own `ev_available`), and the limits are not applied again."""
    veh = pt.vehicle
    tracer = battery_tracer(pt, steps, soc0, start_energy_j, traced)
    passes = 0
    if not within_limits:
        chosen = points
        points, passes = enforce_battery_limits(pt, steps, points, tracer, rescale)
        if ev_available is not None:
            ev_available = ev_available & ~started_by_limits(chosen, points)
    # A strategy that brought its points within the limits itself reports its passes.
    own = (diagnostics or {}).get("battery_limit_passes", 0)
    passes = max(passes, own if isinstance(own, int) else 0)
    diagnostics = {**(diagnostics or {}), "battery_limit_passes": passes}
    _, tr = tracer(points)
    reasons = final_reasons(
        points["engine_on"],
        points["battery_power_w"],
        has_engine=veh.engine is not None,
        has_battery=veh.battery is not None,
        rules=rule_reasons,
        ev_ok=ev_available,
        held=held,
    )
    arrays = step_arrays(steps, points, tr, reasons)
    n_starts = int(np.sum(engine_start_steps(pt, arrays["engine_on"])))
    eta = veh.battery.cell.coulombic_efficiency_frac if veh.battery is not None else 1.0
    audit = energy_audit(arrays, veh.fuel.lhv_j_per_kg, n_starts * start_energy_j, eta)
    # Every block gives the accessories their full demand: less is what the limits shed.
    shed_w = veh.aux.electrical_power_w - arrays["aux_electrical_w"]
    unmet = _unmet(steps, arrays["deficit_power_w"], shed_w)
    if on_unmet == "error" and unmet.n_steps:
        raise UnmetDemandError(
            f"cycle {steps.cycle_name}: vehicle {veh.name} cannot deliver the demanded wheel "
            f"power: worst deficit {unmet.max_power_w / 1e3:.3g} kW at t = "
            f"{unmet.time_of_max_s:g} s, {unmet.n_steps} steps, "
            f"{unmet.energy_j / 1e3:.4g} kJ in total"
        )
    if on_unmet == "error" and unmet.accessory_energy_j > 0.0:
        first = float(steps.time_s[int(np.argmax(shed_w > 0.0))])
        raise UnmetDemandError(
            f"cycle {steps.cycle_name}: vehicle {veh.name}'s battery reached the bottom of "
            f"its SOC window and could not carry the electrical accessories from t = "
            f"{first:g} s ({unmet.accessory_energy_j / 1e3:.4g} kJ not served)"
        )
    return _result(
        pt,
        steps,
        arrays,
        tr,
        audit,
        unmet,
        strategy,
        n_starts,
        equivalence_factor,
        fuel_per_charge_j_per_c,
        diagnostics or {},
    )


def _result(
    pt: Powertrain,
    steps: Steps,
    arrays: dict[str, np.ndarray],
    tr: BatteryTrace,
    audit: EnergyAudit,
    unmet: UnmetDemand,
    strategy: str,
    n_starts: int,
    equivalence_factor: float,
    fuel_per_charge_j_per_c: float,
    diagnostics: dict[str, object],
) -> CycleResult:
    veh, dt, v = pt.vehicle, steps.dt_s, steps.speed_m_per_s
    fuel_kg = float(np.sum(arrays["fuel_rate_g_per_s"] * dt)) * 1e-3
    pack = veh.battery
    soc = tr.soc_frac
    charge_c = delta_charge_c(pt, tr)
    nec_j = charge_c * (pack.nominal_voltage_v if pack else 0.0)
    fuel_j = fuel_kg * veh.fuel.lhv_j_per_kg
    nec_frac = nec_j / fuel_j if fuel_j > 0 else float("nan")
    if pack is None or veh.engine is None:
        corrected_kg = fuel_kg  # nothing to trade: no battery, or no engine to make up for it
    elif abs(nec_frac) <= SOC_CORRECTION_MAX_NEC_FRAC:
        lhv = veh.fuel.lhv_j_per_kg
        corrected_kg = soc_corrected_fuel_kg(fuel_kg, charge_c, fuel_per_charge_j_per_c, lhv)
    else:
        corrected_kg = float("nan")  # too far from charge sustaining for a first-order fix
    braking = np.maximum(-steps.power_w, 0.0)
    # Braking on the machines: the front force of a conventional vehicle's braking step is
    # the engine's overrun torque (`braking._overrun_fields`), not recovered energy.
    braking_mode = (arrays["mode"] == Mode.braking) & (pack is not None)
    regen = np.where(
        braking_mode, np.maximum(-(arrays["front_force_n"] + arrays["rear_force_n"]) * v, 0.0), 0.0
    )
    braking_j = float(np.sum(braking * dt))
    in_window = True if pack is None else within_window(pack, soc)
    return CycleResult(
        cycle_name=steps.cycle_name,
        vehicle_name=veh.name,
        architecture=veh.architecture.value,
        strategy=strategy,
        duration_s=float(dt.sum()),
        distance_m=float(np.sum(v * dt)),
        fuel_mass_kg=fuel_kg,
        fuel_volume_m3=fuel_kg / veh.fuel.density_kg_per_m3,
        fuel_soc_corrected_kg=corrected_kg,
        soc_initial_frac=float(soc[0]),
        soc_final_frac=float(soc[-1]),
        delta_soc_frac=float(soc[-1] - soc[0]) if pack else 0.0,
        soc_min_frac=float(np.min(soc)),
        soc_max_frac=float(np.max(soc)),
        soc_in_window=in_window,
        battery_dc_energy_j=float(np.sum(tr.power_w * dt)),
        nec_frac=nec_frac,
        engine_on_frac=float(np.sum(dt[arrays["engine_on"]]) / dt.sum()),
        engine_starts=n_starts,
        braking_energy_j=braking_j,
        regen_recovered_frac=float(np.sum(regen * dt) / braking_j) if braking_j > 0 else 0.0,
        infeasible_steps=int(np.sum(~arrays["feasible"])),
        battery_limit_steps=int(np.sum(~tr.feasible)),
        equivalence_factor=equivalence_factor,
        unmet=unmet,
        audit=audit,
        steps=MappingProxyType(arrays),
        diagnostics=MappingProxyType(diagnostics),
    )
