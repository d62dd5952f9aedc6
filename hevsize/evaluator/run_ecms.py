"""The ECMS strategy run over a cycle: candidate sets, equivalence factor, choices."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from hevsize.components.battery import AH_TO_C
from hevsize.evaluator.assemble import (
    battery_tracer,
    chosen_cost_fields,
    chosen_points,
    delta_charge_c,
    terminal_power_w,
)
from hevsize.evaluator.battery_path import BatteryTrace, limited_powers, within_window
from hevsize.evaluator.candidates import CandidateSet, candidate_sets
from hevsize.evaluator.dwell import EngineHold, GearHold
from hevsize.evaluator.ecms import (
    ChoiceCache,
    EcmsParams,
    choose,
    net_charge_c,
    solve_charge_sustaining,
)
from hevsize.evaluator.limits import (
    Repair,
    candidate_rescale,
    enforce_battery_limits,
    started_by_limits,
)
from hevsize.evaluator.paths import FloatArray, Powertrain, Steps
from hevsize.evaluator.points import OperatingPoints
from hevsize.evaluator.reasons import ev_available
from hevsize.evaluator.recurrence import adaptive_ecms_loop
from hevsize.vehicle import Architecture

IntArray = NDArray[np.intp]
#: Correction passes of the charge-sustaining search on the actual SOC trajectory.
_CORRECTIONS = 4


@dataclass(frozen=True)
class EcmsOutcome:
    """Chosen points and how they were found."""

    points: OperatingPoints
    equivalence_factor: float
    diagnostics: dict[str, object]
    rescale: Repair | None = None
    #: The terminal power of the chosen points and its battery trace, when computed.
    traced: tuple[np.ndarray, BatteryTrace] | None = None
    #: Fuel energy one coulomb drawn from the battery is worth at the margin,
    #: ``s Voc(SOC_ref)`` [J/C], when one equivalence factor held over a charge-sustaining
    #: run (`hevsize.evaluator.assemble.soc_corrected_fuel_kg`); NaN otherwise.
    fuel_per_charge_j_per_c: float = float("nan")
    #: Per step: some engine-off candidate met the demand (`reasons.ev_available`); None
    #: without a battery or an engine.
    ev_available: np.ndarray | None = None
    #: Per step, the `EngineOnReason` of an engine held on by the minimum on/off-times
    #: (`hevsize.evaluator.dwell`; 0 elsewhere); None when no hold applies.
    held: np.ndarray | None = None
    #: Per step: the battery limits started the engine the choice had off (the bottom of
    #: the SOC window, `limits.enforce_battery_limits`); None when not repaired here.
    limits_started: np.ndarray | None = None


def run_ecms(
    pt: Powertrain,
    steps: Steps,
    params: EcmsParams,
    *,
    soc0: float,
    soc_target: float,
    charge_depleting: bool,
    start_energy_j: float,
    sets: list[CandidateSet] | None = None,
) -> EcmsOutcome:
    """Choose every step's operating point by ECMS (see `hevsize.evaluator.ecms`)."""
    if sets is None:
        idle = params.holds_engine
        sets = candidate_sets(pt, steps, params.grid, soc_target, idle_candidates=idle)
    n = steps.n_steps
    if pt.vehicle.battery is None or pt.arch is Architecture.bev:
        # Nothing to trade: least fuel (conventional) or least battery energy (BEV).
        s = np.full(n, 1.0)
        k = choose(sets, s)
        if params.min_gear_s > 0.0:
            k = GearHold(sets, steps.time_s - steps.dt_s, params.min_gear_s).apply(k, s)
        rescale = candidate_rescale(sets, k, keep_gear=params.min_gear_s > 0.0)
        return EcmsOutcome(chosen_points(sets, k, n), float("nan"), {}, rescale)
    ev_ok = ev_available(sets, n)
    hold = (
        EngineHold(
            sets,
            steps.time_s - steps.dt_s,
            params.min_engine_on_s,
            params.min_engine_off_s,
            ev_ok,
            params.min_gear_s,
        )
        if params.holds_engine or params.min_gear_s > 0.0
        else None
    )
    outcome = _hybrid(
        pt, steps, params, sets, hold, soc0, soc_target, charge_depleting, start_energy_j
    )
    # Where the limits started the engine, no engine-off point could serve the step.
    started = outcome.limits_started
    return replace(outcome, ev_available=ev_ok if started is None else ev_ok & ~started)


def _rescale(sets: list[CandidateSet], choices: list[IntArray], hold: EngineHold | None) -> Repair:
    """`candidate_rescale` keeping what `hold` holds: the engine state (minimum engine
    times), the gear (minimum time in gear)."""
    return candidate_rescale(
        sets,
        choices,
        keep_engine=hold is not None and hold.holds_engine,
        keep_gear=hold is not None and hold.gears is not None,
    )


def _held(
    hold: EngineHold | None, choices: list[IntArray], s_per_step: NDArray[np.float64]
) -> tuple[list[IntArray], IntArray | None]:
    """`EngineHold.apply` when there is a hold."""
    return (choices, None) if hold is None else hold.apply(choices, s_per_step)


def _hybrid(
    pt: Powertrain,
    steps: Steps,
    params: EcmsParams,
    sets: list[CandidateSet],
    hold: EngineHold | None,
    soc0: float,
    soc_target: float,
    charge_depleting: bool,
    start_energy_j: float,
) -> EcmsOutcome:
    """`run_ecms` of a vehicle with an engine and a battery: adaptive, fixed ``s``,
    charge depleting, or the charge-sustaining search; the engine held by `hold`."""
    assert pt.vehicle.battery is not None
    n = steps.n_steps
    if params.adaptive_gain_p or params.adaptive_gain_i_per_s:
        s0 = 2.5 if params.equivalence_factor is None else params.equivalence_factor
        choices, timed = adaptive_ecms_loop(
            sets,
            n,
            s0,
            params.adaptive_gain_p,
            params.adaptive_gain_i_per_s,
            soc0,
            soc_target,
            pt.vehicle.battery.capacity_ah * AH_TO_C,
            hold,
        )
        return EcmsOutcome(
            chosen_points(sets, choices, n),
            s0,
            {"adaptive": True},
            _rescale(sets, choices, hold),
            held=timed if hold is not None else None,
        )
    voc_ref_v = float(pt.vehicle.battery.voc_v(soc_target))
    if params.equivalence_factor is not None:
        s = np.full(n, params.equivalence_factor)
        k, why = _held(hold, choose(sets, s), s)
        marginal = float("nan") if charge_depleting else params.equivalence_factor * voc_ref_v
        return EcmsOutcome(
            chosen_points(sets, k, n),
            params.equivalence_factor,
            {},
            _rescale(sets, k, hold),
            fuel_per_charge_j_per_c=marginal,
            held=why,
        )
    window = np.ones(n)
    base = np.full(n, params.cd_equivalence_factor)
    diagnostics: dict[str, object] = {}
    if charge_depleting:
        depleting, why = _held(hold, choose(sets, base), base)
        light = chosen_cost_fields(sets, depleting, n)
        soc = _limited_soc(pt, terminal_power_w(pt, light, steps, start_energy_j), steps, soc0)
        below = np.flatnonzero(soc[:-1] <= soc_target)
        diagnostics["cd_end_time_s"] = float(steps.time_s[below[0]]) if below.size else None
        if not below.size:
            points = chosen_points(sets, depleting, n)
            rescale = _rescale(sets, depleting, hold)
            return EcmsOutcome(points, params.cd_equivalence_factor, diagnostics, rescale, held=why)
        window = (np.arange(n) >= below[0]).astype(float)
    outcome = _charge_sustaining(
        pt, steps, params, sets, hold, base, window, soc0, start_energy_j, diagnostics
    )
    if charge_depleting or outcome.diagnostics["window_guard"]:
        return outcome  # s changed during the run: no single marginal value
    marginal = outcome.equivalence_factor * voc_ref_v
    return replace(outcome, fuel_per_charge_j_per_c=marginal)


def _limited_soc(pt: Powertrain, power_w: FloatArray, steps: Steps, soc0: float) -> FloatArray:
    """The SOC trace once every step is held within the battery's limits at its actual
    SOC (`battery_path.limited_powers`).

    `hevsize.evaluator.limits` does the same to the points afterwards (a braking step
    re-evaluated at its limit draws the limit); the charge-sustaining correction aims at
    this trace, else the regeneration cut there (braking points are built at the window's
    loosest charge limit) would leave the NEC outside its band.
    """
    pack = pt.vehicle.battery
    assert pack is not None
    return limited_powers(pack, power_w, steps.dt_s, soc0)[1]


def _charge_sustaining(
    pt: Powertrain,
    steps: Steps,
    params: EcmsParams,
    sets: list[CandidateSet],
    hold: EngineHold | None,
    base: NDArray[np.float64],
    window: NDArray[np.float64],
    soc0: float,
    start_energy_j: float,
    diagnostics: dict[str, object],
) -> EcmsOutcome:
    """Root search on ``s``, then up to `_CORRECTIONS` passes on the true SOC trace.

    A pass aims at the trace with every step's power clipped to its limits
    (`_limited_soc`); one that meets the NEC band there is checked on the points the
    result reports, within the limits by `limits.enforce_battery_limits` (whose discrete
    candidates can charge less than the clip: near the top of the window, much less), and
    corrected from that trace if it misses. Convergence, the window guard and the
    returned points are those of the repaired points.
    """
    pack = pt.vehicle.battery
    assert pack is not None
    n, target, iterations = steps.n_steps, 0.0, 0
    start = int(np.argmax(window > 0))
    q_c = pack.capacity_ah * AH_TO_C
    cache = ChoiceCache(sets, window, base, hold)
    final: _Repaired | None = None
    for _ in range(_CORRECTIONS + 1):
        root = solve_charge_sustaining(
            sets, params, pack.nominal_voltage_v, base, window, target, cache
        )
        iterations += root.iterations
        choices, why = root.choices, root.held
        points = chosen_cost_fields(sets, choices, n)
        limited = _limited_soc(pt, terminal_power_w(pt, points, steps, start_energy_j), steps, soc0)
        actual = (limited[start] - limited[-1]) * q_c
        sustained = _sustains(pt, params, actual, points["fuel_rate_g_per_s"], steps)
        if sustained:
            final = _repaired(pt, steps, sets, choices, hold, soc0, start_energy_j)
            actual, sustained = _judged(pt, params, steps, final, start)
            if sustained:
                break
        target = net_charge_c(sets, choices, window) - actual
    if final is None or final.choices is not choices:
        final = _repaired(pt, steps, sets, choices, hold, soc0, start_energy_j)
        # Judged on the run reported (the last pass missed on the clipped trace, which
        # the repaired run may still meet: review finding, 5 of 280 runs).
        _, sustained = _judged(pt, params, steps, final, start)
    s_found = root.equivalence_factor
    fallback = 0
    if not sustained:
        s_found, final, why, sustained, fallback = _search_repaired(
            pt,
            steps,
            params,
            sets,
            cache,
            hold,
            soc0,
            start_energy_j,
            start,
            (s_found, final, why),
        )
        choices = final.choices
    diagnostics.update(
        iterations=iterations + fallback,
        repaired_search_evaluations=fallback,
        # J1711's criterion on the reported points (the search's own is on the reference
        # SOC)
        converged=sustained,
        reference_charge_c=net_charge_c(sets, choices, window),
        actual_charge_c=delta_charge_c(pt, final.traced[1]),
        window_guard=False,
        battery_limit_passes=final.passes,
    )
    # (Within the rounding margin `CycleResult.soc_in_window` allows: the limits hold a
    # trace at the bottom of the window there, and the guard redid such runs from scratch.)
    inside = within_window(pack, final.soc)
    if not inside and params.window_guard_gain_p > 0.0 and not np.any(window == 0):
        soc_target = pack.mid_window_soc_frac
        choices, timed = adaptive_ecms_loop(
            sets,
            n,
            s_found,
            params.window_guard_gain_p,
            0.0,
            soc0,
            soc_target,
            q_c,
            hold,
        )
        why = timed if hold is not None else None
        # The guard's adaptive law is not a root search: recheck the NEC it leaves.
        final = _repaired(pt, steps, sets, choices, hold, soc0, start_energy_j)
        charge_c = delta_charge_c(pt, final.traced[1])
        diagnostics.update(
            window_guard=True,
            converged=_sustains(pt, params, charge_c, final.points["fuel_rate_g_per_s"], steps),
            actual_charge_c=charge_c,
            battery_limit_passes=final.passes,
        )
    return EcmsOutcome(
        final.points,
        s_found,
        diagnostics,
        final.rescale,
        final.traced,
        held=why,
        limits_started=final.started,
    )


#: Evaluations of `_search_repaired` (each one run within the battery limits) [-].
_REPAIRED_SEARCH_EVALUATIONS = 8
#: Bracket width at which `_search_repaired` stops, relative to the missed s [-]: the
#: kept s is then within 2 % of the largest (or smallest) that sustains. Near the bottom
#: the fuel falls steeply with s (a review measured 3 % of fuel over a 4 % gap); finer
#: costs a repair, up to ~1 s at the bottom of the window, per halving.
_REPAIRED_SEARCH_S_RESOLUTION_FRAC = 0.02


def _search_repaired(
    pt: Powertrain,
    steps: Steps,
    params: EcmsParams,
    sets: list[CandidateSet],
    cache: ChoiceCache,
    hold: EngineHold | None,
    soc0: float,
    start_energy_j: float,
    start: int,
    missed: tuple[float, _Repaired, IntArray | None],
) -> tuple[float, _Repaired, IntArray | None, bool, int]:
    """Bisection on ``s`` of the net charge of the *repaired* points, where the correction
    passes missed the J1711 band: (``s``, repaired run, hold reasons, sustained,
    evaluations).

    The passes correct the search's target by the offset between the reference-SOC net
    charge and the actual one, a fixed-point iteration that needs that offset to change
    slowly with ``s``. At the bottom of the window it does not: the discharge the pack
    cannot give is made up by engine points that charge, so the actual charge falls with
    ``s`` in a way the reference charge does not show (the test P2 car on US06 from SOC
    0.305: every ``s`` from 1.0 to 2.3 sustains within -0.75 % NEC, the passes ended at
    ``s`` = 2.61 with -2.0 %). Here each ``s`` is judged on the run the result would
    report (`_repaired`), which costs a repair per evaluation: ``s`` is bisected between
    the end of `EcmsParams.equivalence_bracket` on the side that moves the NEC towards
    zero and the missed ``s`` (the net charge being non-increasing in ``s``, as in
    `ecms.solve_charge_sustaining`), to `_REPAIRED_SEARCH_S_RESOLUTION_FRAC` of the
    missed ``s`` or `_REPAIRED_SEARCH_EVALUATIONS` evaluations; the sustaining ``s``
    nearest the missed one is kept; where none sustains, the missed run.
    """
    s_missed, run_missed, why_missed = missed
    charge_missed, _ = _judged(pt, params, steps, run_missed, start)

    def judged(s: float) -> tuple[float, bool, _Repaired, IntArray | None]:
        choices, why = cache.with_reasons(s)
        run = _repaired(pt, steps, sets, choices, hold, soc0, start_energy_j)
        return (*_judged(pt, params, steps, run, start), run, why)

    # Net charge > 0 is net discharge: a larger s (dearer battery energy) lowers it. `near`
    # misses on the side of the missed run, `far` is taken not to (it sustains, or misses
    # on the other side); the sustaining s nearest the missed one is kept (the least change to
    # the search's choices: at the bottom of the window any s below a bound sustains, down
    # to s = 0 and a pack held at the bottom throughout).
    lo, hi = params.equivalence_bracket
    near, far = s_missed, hi if charge_missed > 0.0 else lo
    same_side = charge_missed > 0.0
    kept: tuple[float, _Repaired, IntArray | None] | None = None
    evaluations = 0
    while evaluations < _REPAIRED_SEARCH_EVALUATIONS:
        evaluations += 1
        # The far end itself is not run: at the bottom of the window it is the dearest
        # repair (every step at the bottom), and a bisection that never leaves the
        # missed side ends next to it anyway.
        s = 0.5 * (near + far)
        charge, ok, run, why = judged(s)
        if ok:
            kept = (s, run, why)
        if not ok and (charge > 0.0) == same_side:
            near = s
        else:
            far = s
        if abs(far - near) <= _REPAIRED_SEARCH_S_RESOLUTION_FRAC * max(s_missed, 0.25):
            break
    if kept is not None:
        return *kept, True, evaluations
    # Nothing sustains: the missed run stands. (The run closest to zero NEC was returned
    # instead: at the bottom, where every s misses on the charging side, a bisection
    # towards s = 0 ends at a pack held there, with more fuel and unmet demand, and a
    # marginal value of charge near 0 for the SOC correction: review finding.)
    return s_missed, run_missed, why_missed, False, evaluations


@dataclass(frozen=True)
class _Repaired:
    """ECMS choices as the result reports them: within the battery limits at the actual
    SOC, with their trace."""

    choices: list[IntArray]
    points: OperatingPoints
    chosen: OperatingPoints
    passes: int
    traced: tuple[np.ndarray, BatteryTrace]
    rescale: Repair

    @property
    def soc(self) -> FloatArray:
        return self.traced[1].soc_frac

    @property
    def started(self) -> NDArray[np.bool_]:
        """Steps whose engine the limits started (the choice had it off)."""
        return started_by_limits(self.chosen, self.points)


def _repaired(
    pt: Powertrain,
    steps: Steps,
    sets: list[CandidateSet],
    choices: list[IntArray],
    hold: EngineHold | None,
    soc0: float,
    start_energy_j: float,
) -> _Repaired:
    """`choices` within the battery limits (`limits.enforce_battery_limits`, as
    `assemble` applies them to the points of the other strategies)."""
    tracer = battery_tracer(pt, steps, soc0, start_energy_j)
    rescale = _rescale(sets, choices, hold)
    chosen = chosen_points(sets, choices, steps.n_steps)
    points, passes = enforce_battery_limits(pt, steps, chosen, tracer, rescale)
    return _Repaired(choices, points, chosen, passes, tracer(points), rescale)


def _judged(
    pt: Powertrain, params: EcmsParams, steps: Steps, run: _Repaired, start: int
) -> tuple[float, bool]:
    """A repaired run's net charge from step `start` to the end [C] (+ net discharge) and
    whether it meets SAE J1711's band (`_sustains`)."""
    pack = pt.vehicle.battery
    assert pack is not None
    charge = (run.soc[start] - run.soc[-1]) * pack.capacity_ah * AH_TO_C
    return charge, _sustains(pt, params, charge, run.points["fuel_rate_g_per_s"], steps)


def _sustains(
    pt: Powertrain, params: EcmsParams, charge_c: float, fuel_g_per_s: FloatArray, steps: Steps
) -> bool:
    """SAE J1711's criterion: |NEC| (net charge x nominal voltage) within
    `EcmsParams.nec_tolerance_frac` of the fuel energy of the fuel rates per step."""
    pack = pt.vehicle.battery
    assert pack is not None
    fuel_j = float(np.sum(fuel_g_per_s * steps.dt_s)) * 1e-3
    fuel_j *= pt.vehicle.fuel.lhv_j_per_kg
    return abs(charge_c) * pack.nominal_voltage_v <= params.nec_tolerance_frac * fuel_j
