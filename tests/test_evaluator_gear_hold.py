"""Minimum time in gear for ECMS (`hevsize.evaluator.dwell.GearHold`): the rule on a
hand-made sequence, and its effect on whole cycles."""

from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import ARCHITECTURES, vehicle

from hevsize.cycles import load_cycle
from hevsize.evaluator import EcmsParams, evaluate
from hevsize.evaluator.candidates import CandidateGrid, candidate_sets
from hevsize.evaluator.dwell import GearHold
from hevsize.evaluator.paths import Powertrain, cycle_steps

INF = 1e12  # an infeasible candidate's penalty (`candidates.INFEASIBLE_COST_W`)


class _Points:
    """The two things `GearHold` reads of a group's candidates."""

    def __init__(self, gears: np.ndarray, engine: np.ndarray) -> None:
        self.gears, self.engine = gears, engine

    def candidate_gears(self) -> np.ndarray:
        return self.gears

    def __getitem__(self, name: str) -> np.ndarray:
        assert name == "engine_on"
        return self.engine


def _group(fuel: np.ndarray, penalty: np.ndarray, index: np.ndarray) -> SimpleNamespace:
    # Candidates: gear 1, 2, 3 with the engine on, gear 2 with it off (e.g. P2 EV in 2nd).
    gears = np.array([1, 2, 3, 2])
    engine = np.tile([True, True, True, False], (fuel.shape[0], 1))
    zero = np.zeros_like(fuel)
    return SimpleNamespace(
        points=_Points(gears, engine),
        index=index,
        fuel_power_w=fuel,
        penalty_w=penalty,
        battery=SimpleNamespace(chemical_power_w=zero),
    )


def test_the_rule_on_a_hand_made_sequence() -> None:
    # 1 s steps. The free choice (least fuel) by row: gears 2 3 2 3 3 2 1 1, the engine on
    # throughout; the engine-off 2nd-gear candidate is always second cheapest, and gear 2
    # is infeasible at row 6. With 2 s in gear:
    # row 1 (1 s after 2nd was engaged at 0): held in 2nd, with the engine on (not the
    #   cheaper engine-off candidate of 2nd);
    # row 3 (3 s after): the shift to 3rd stands; row 5 (2 s after 3rd): to 2nd stands;
    # row 6 (1 s after): 2nd cannot serve, so the shift to 1st stands.
    free = [1, 2, 1, 2, 2, 1, 0, 0]
    fuel = np.full((8, 4), 50.0)
    fuel[np.arange(8), free] = 10.0
    fuel[:, 3] = 20.0
    penalty = np.zeros((8, 4))
    penalty[6, 1] = INF
    group = _group(fuel, penalty, np.arange(8))
    hold = GearHold([group], np.arange(8.0), 2.0)  # type: ignore[list-item]
    choice = hold.apply([np.array(free)], np.zeros(8))[0]
    assert (choice + 1).tolist() == [2, 2, 2, 3, 3, 2, 1, 1]
    # A braking or standstill step between rows 2 and 3 (index 3 -> 10) ends the run:
    # row 3 starts a new one in its own gear, and row 4 (1 s later, same gear) follows.
    index = np.array([0, 1, 2, 10, 11, 12, 13, 14])
    groups = [_group(fuel, penalty, index)]
    broken = GearHold(groups, np.arange(15.0), 5.0)  # type: ignore[arg-type]
    choice = broken.apply([np.array(free)], np.zeros(15))[0]
    # 2nd from 0 (row 1 held); from 10 a new run in 3rd; at 12 (2 s < 5 s) 2nd is
    # refused: held in 3rd; at 13 1st is refused: held in 3rd (2nd infeasible there is no
    # matter); 14 (4 s) held in 3rd.
    assert (choice + 1).tolist() == [2, 2, 2, 3, 3, 3, 3, 3]


def _plain(
    gears: list[int],
    engine: list[bool],
    fuel: np.ndarray,
    index: np.ndarray,
    battery: np.ndarray | None = None,
) -> SimpleNamespace:
    """A group of candidates with the given gears and engine states (no penalties)."""
    zero = np.zeros_like(fuel)
    return SimpleNamespace(
        points=_Points(np.array(gears), np.tile(engine, (fuel.shape[0], 1))),
        index=index,
        fuel_power_w=fuel,
        penalty_w=zero,
        battery=SimpleNamespace(chemical_power_w=zero if battery is None else battery),
    )


def _held_gears(
    group: SimpleNamespace, free: list[int], n_steps: int, min_s: float, s: float = 0.0
) -> list[int]:
    hold = GearHold([group], np.arange(float(n_steps)), min_s)  # type: ignore[list-item]
    choice = hold.apply([np.array(free)], np.full(n_steps, s))[0]
    return [int(group.points.gears[k]) for k in choice]


def test_a_break_restarts_the_timer_and_a_held_step_does_not() -> None:
    # Candidates: 1st, 2nd, 3rd, engine on. Free gears 2 3 3 | 3 2 2 with a braking step
    # at t = 3 between rows 2 and 3 (index 2 -> 4), 5 s in gear: rows 1-2 held in 2nd;
    # row 3 opens a new run in 3rd (a 1 s break, shorter than the hold, still ends the
    # run); rows 4-5 held in 3rd.
    fuel = np.full((6, 3), 50.0)
    free = [1, 2, 2, 2, 1, 1]
    fuel[np.arange(6), free] = 10.0
    group = _plain([1, 2, 3], [True] * 3, fuel, np.array([0, 1, 2, 4, 5, 6]))
    assert _held_gears(group, free, 7, 5.0) == [2, 2, 2, 3, 3, 3]
    # Contiguous, 3 s in gear, free 2 3 3 3 3: held at 1 and 2, the shift at 3 (3 s after
    # 2nd was engaged: the held steps do not restart the time) stands.
    fuel = np.full((5, 3), 50.0)
    free = [1, 2, 2, 2, 2]
    fuel[np.arange(5), free] = 10.0
    group = _plain([1, 2, 3], [True] * 3, fuel, np.arange(5))
    assert _held_gears(group, free, 5, 3.0) == [2, 2, 2, 3, 3]


def test_neutral_is_not_timed_and_the_held_cost_is_the_equivalent_one() -> None:
    # Candidates: neutral (EV, engine off), 2nd and 3rd (engine off too). Free 3rd, neutral,
    # 2nd within 5 s: a change to or from neutral is not held.
    fuel = np.full((3, 3), 50.0)
    free = [2, 0, 1]
    fuel[np.arange(3), free] = 10.0
    group = _plain([0, 2, 3], [False] * 3, fuel, np.arange(3))
    assert _held_gears(group, free, 3, 5.0) == [3, 0, 2]
    # Two 2nd-gear candidates: A (10 W of fuel, 100 W of battery) and B (12 W, none);
    # free 2nd (A) then 3rd. Held at row 1, the pick is B at s = 1 (112 > 12 W), A at s = 0.
    fuel = np.array([[10.0, 12.0, 50.0], [10.0, 12.0, 5.0]])
    battery = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    group = _plain([2, 2, 3], [True] * 3, fuel, np.arange(2), battery)
    hold = GearHold([group], np.arange(2.0), 2.0)  # type: ignore[list-item]
    assert hold.apply([np.array([0, 2])], np.ones(2))[0].tolist() == [0, 1]
    assert hold.apply([np.array([0, 2])], np.zeros(2))[0].tolist() == [0, 0]


def _quick_shifts_with_the_gear_free(
    gears: np.ndarray,
    engine: np.ndarray,
    penalty: np.ndarray,
    index: np.ndarray,
    start: np.ndarray,
    choice: np.ndarray,
    min_s: float,
) -> list[int]:
    """Rows of a traction group whose choice changes gear within `min_s` of the last change
    in its run although a candidate in the gear in force had the same engine state and no
    more penalty (what the hold must not leave)."""
    bad, in_force, since = [], 0, 0.0
    for j in range(index.size):
        gear = gears[choice[j]]
        if j == 0 or index[j] != index[j - 1] + 1:
            in_force, since = gear, start[j]
            continue
        if gear == in_force:
            continue
        if in_force > 0 and gear > 0 and start[j] - since < min_s:
            alternative = (gears == in_force) & (engine[j] == engine[j, choice[j]])
            alternative &= penalty[j] <= penalty[j, choice[j]] * (1 + 1e-12) + 1e-6
            if np.any(alternative):
                bad.append(j)
        in_force, since = gear, start[j]
    return bad


@pytest.mark.parametrize("arch", ["p2", "mild48", "p2_p4"])
def test_held_hybrid_choices_leave_no_quick_shift_the_gear_in_force_could_serve(arch: str) -> None:
    # The hold on real candidate sets (US06, ECMS at s = 2.5), checked by an independent
    # pass over its result; the free choice does have such shifts.
    from hevsize.evaluator.ecms import choose

    veh = vehicle(arch)
    pt = Powertrain(veh)
    steps = cycle_steps(veh, load_cycle("us06"), "midpoint")
    sets = candidate_sets(pt, steps, CandidateGrid(), veh.cs_soc_frac or 0.5)
    s = np.full(steps.n_steps, 2.5)
    free = choose(sets, s)
    start = steps.time_s - steps.dt_s
    held = GearHold(sets, start, 2.0).apply(free, s)
    c = sets[0]
    args = (
        c.points.candidate_gears(),
        np.asarray(c.points["engine_on"]),
        c.penalty_w,
        c.index,
        start[c.index],
    )
    assert _quick_shifts_with_the_gear_free(*args, free[0], 2.0)
    assert _quick_shifts_with_the_gear_free(*args, held[0], 2.0) == []
    assert all(np.array_equal(a, b) for a, b in zip(free[1:], held[1:], strict=True))


def test_candidate_gears_are_the_gears_of_the_candidates() -> None:
    # `BlockCandidates.candidate_gears` against the gear field each candidate's block
    # gives when the candidate is evaluated (every architecture, a sample of US06 steps).
    cycle = load_cycle("us06")
    for arch in ARCHITECTURES:
        veh = vehicle(arch)
        pt = Powertrain(veh)
        steps = cycle_steps(veh, cycle, "midpoint")
        traction = candidate_sets(pt, steps, CandidateGrid(), veh.cs_soc_frac or 0.5)[0]
        gears = traction.points.candidate_gears()
        rows = np.arange(0, traction.index.size, 41)
        for k in range(gears.size):
            taken = traction.points.take(np.full(rows.size, k), rows=rows)
            assert np.all(np.asarray(taken["gear"]) == gears[k]), (arch, k)


@pytest.mark.parametrize("cycle", ["udds", "us06"])
def test_a_conventional_car_held_in_gear_uses_no_less_fuel(cycle: str) -> None:
    # The conventional car's choice is each step's least fuel, so a constraint on it can
    # only add fuel, step by step; and no shift comes within 2 s of the last one in a run
    # of traction steps where the gear in force could still serve the step.
    veh = vehicle("conventional")
    trace = load_cycle(cycle)
    free = evaluate(veh, trace)
    held = evaluate(veh, trace, strategy=EcmsParams(min_gear_s=2.0))
    assert abs(held.audit.relative_residual) <= 1e-9
    fuel_free = np.asarray(free.steps["fuel_rate_g_per_s"])
    fuel_held = np.asarray(held.steps["fuel_rate_g_per_s"])
    assert np.all(fuel_held >= fuel_free - 1e-12)
    assert held.fuel_mass_kg >= free.fuel_mass_kg
    assert held.gear_shifts <= free.gear_shifts
    assert held.unmet.n_steps == free.unmet.n_steps
    # Every shift within 2 s of the last one: the gear in force was infeasible there.
    pt = Powertrain(veh)
    steps = cycle_steps(veh, trace, "midpoint")
    traction = candidate_sets(pt, steps, CandidateGrid(), 0.5)[0]
    gears = traction.points.candidate_gears()
    gear = np.asarray(held.steps["gear"])[traction.index]
    start = (steps.time_s - steps.dt_s)[traction.index]
    in_force, since, quick = 0, 0.0, 0
    for j in range(traction.index.size):
        if j == 0 or traction.index[j] != traction.index[j - 1] + 1:
            in_force, since = gear[j], start[j]
        elif gear[j] != in_force:
            if start[j] - since < 2.0:
                quick += 1
                ok = traction.penalty_w[j, gears == in_force] <= 1e-6
                chosen = traction.penalty_w[j, gears == gear[j]]
                assert not np.any(ok & (chosen <= 1e-6)), (j, in_force, gear[j])
            in_force, since = gear[j], start[j]
    assert quick > 0  # the accelerations through the gears' speed ranges


def test_hybrids_held_in_gear_still_sustain_charge_and_shift_less() -> None:
    # P2 and 48 V hybrids, UDDS and US06: charge sustaining within 1 % NEC and the audit
    # closed with 2 s in gear, fewer shifts; at a fixed s and in the adaptive loop too.
    for arch in ("p2", "mild48"):
        veh = vehicle(arch)
        for cycle in ("udds", "us06"):
            trace = load_cycle(cycle)
            free = evaluate(veh, trace)
            held = evaluate(veh, trace, strategy=EcmsParams(min_gear_s=2.0))
            assert held.diagnostics["converged"] and abs(held.nec_frac) <= 0.01
            assert abs(held.audit.relative_residual) <= 1e-9
            assert held.gear_shifts < free.gear_shifts
    veh, trace = vehicle("p2"), load_cycle("udds")
    for params in (
        EcmsParams(equivalence_factor=2.5),
        EcmsParams(adaptive_gain_p=20.0, adaptive_gain_i_per_s=0.01),
    ):
        free = evaluate(veh, trace, strategy=params)
        held = evaluate(veh, trace, strategy=EcmsParams(**{**params.__dict__, "min_gear_s": 2.0}))
        assert abs(held.audit.relative_residual) <= 1e-9
        assert held.gear_shifts < free.gear_shifts


def test_negative_time_in_gear_is_rejected() -> None:
    with pytest.raises(ValueError, match="min_gear_s"):
        EcmsParams(min_gear_s=-1.0)


def test_gear_shifts_counts_changes_between_engaged_gears() -> None:
    # By hand on the conventional car's UDDS gears: the changes where both gears are
    # engaged (a stop in neutral between 2nd and 1st is not a shift).
    result = evaluate(vehicle("conventional"), load_cycle("udds"))
    gear = np.asarray(result.steps["gear"]).tolist()
    by_hand = sum(1 for a, b in itertools.pairwise(gear) if a != b and a and b)
    assert result.gear_shifts == by_hand > 100


def test_the_command_line_and_the_vehicle_file_take_a_minimum_time_in_gear(
    tmp_path: Path,
) -> None:
    from typer.testing import CliRunner

    from hevsize.cli import app

    runner = CliRunner()
    specs = Path(__file__).resolve().parents[1] / "requirements_specs"
    spec = str(specs / "vehicle_conventional_compact.yaml")
    args = ["evaluate", spec, "-c", "us06", "--format", "json"]
    free = json.loads(runner.invoke(app, args).stdout)[0]
    held = json.loads(runner.invoke(app, [*args, "--min-gear", "2"]).stdout)[0]
    assert held["gear_shifts"] < free["gear_shifts"]
    assert held["fuel_kg"] >= free["fuel_kg"]
    text = (specs / "vehicle_conventional_compact.yaml").read_text(encoding="utf-8")
    own = tmp_path / "v.yaml"
    own.write_text(text + "energy_management: {min_gear_s: 2}\n")
    filed = json.loads(
        runner.invoke(app, ["evaluate", str(own), "-c", "us06", "--format", "json"]).stdout
    )[0]
    assert filed["gear_shifts"] == held["gear_shifts"]
    # Bad input: one line, exit 2 (a negative time, a time in gear for the rules).
    bad = runner.invoke(app, [*args, "--min-gear", "-1"])
    assert bad.exit_code == 2
    rules = runner.invoke(app, [*args, "--min-gear", "2", "--strategy", "rule"])
    assert rules.exit_code == 2 and "ECMS only" in rules.stderr
    # The file's time in gear belongs to its ECMS: --strategy rule drops it.
    switched = runner.invoke(app, ["evaluate", str(own), "-c", "us06", "--strategy", "rule"])
    assert switched.exit_code == 0, switched.output
    own.write_text(text + "energy_management: {strategy: rule_based, min_gear_s: 2}\n")
    refused = runner.invoke(app, ["evaluate", str(own)])
    assert refused.exit_code == 2 and "energy_management" in refused.stderr
    assert "ECMS only" in refused.stderr and len(refused.stderr.strip().splitlines()) == 1
    own.write_text(text + "energy_management: {min_gear_s: -2}\n")
    filed_bad = runner.invoke(app, ["evaluate", str(own)])
    assert filed_bad.exit_code == 2 and "energy_management.min_gear_s" in filed_bad.stderr


def _quick_traction_shifts(result, min_s: float = 2.0) -> int:  # type: ignore[no-untyped-def]
    """Shifts between engaged gears within `min_s` of the last one in a run of traction
    steps (a braking or standstill step ends the run), in a result."""
    from hevsize.evaluator.points import Mode

    gear = np.asarray(result.steps["gear"])
    time = np.asarray(result.steps["time_s"])
    traction = (np.asarray(result.steps["mode"]) != Mode.braking) & (
        np.asarray(result.steps["speed_m_per_s"]) > 0.0
    )
    quick, last = 0, -np.inf
    for i in range(1, gear.size):
        if not (traction[i] and traction[i - 1]):
            last = time[i]
        elif gear[i] != gear[i - 1] and gear[i] > 0 and gear[i - 1] > 0:
            quick += int(time[i] - last < min_s)
            last = time[i]
    return quick


def test_the_charge_limit_repair_keeps_the_held_gear_and_low_starts_still_sustain() -> None:
    # Started near the top of the window, the charge limit re-chooses many steps; with
    # the gear kept there (`candidate_rescale(keep_gear=True)`), no quick shift is left
    # (without it: 81 on the 48 V car's UDDS from 0.79, 41 on the P2's). Started just
    # above the bottom (0.305), the discharge repair picks its gear freely and the runs
    # sustain charge within 1 % NEC (keeping the gear there had them at -2.9 %/-1.5 %).
    udds = load_cycle("udds")
    hold = EcmsParams(min_gear_s=2.0)
    for arch in ("mild48", "p2"):
        veh = vehicle(arch)
        assert (
            _quick_traction_shifts(evaluate(veh, udds, initial_soc_frac=0.79, strategy=hold)) == 0
        )
    for arch in ("mild48", "p2", "p2_p4"):
        low = evaluate(vehicle(arch), udds, initial_soc_frac=0.305, strategy=hold)
        assert low.diagnostics["converged"] and abs(low.nec_frac) <= 0.01, arch


def test_a_gear_hold_alone_does_not_keep_the_engine_state_in_repairs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # What `run_ecms` asks of the battery-limit repair: the engine state kept only with
    # minimum engine times, the gear only with a time in gear.
    import hevsize.evaluator.run_ecms as run_ecms

    asked: list[tuple[bool, bool]] = []
    real = run_ecms.candidate_rescale

    def spy(sets, choices, keep_engine=False, keep_gear=False):  # type: ignore[no-untyped-def]
        asked.append((keep_engine, keep_gear))
        return real(sets, choices, keep_engine=keep_engine, keep_gear=keep_gear)

    monkeypatch.setattr(run_ecms, "candidate_rescale", spy)
    veh, trace = vehicle("p2"), load_cycle("udds")
    for params, want in (
        (EcmsParams(min_gear_s=2.0), (False, True)),
        (EcmsParams(min_engine_on_s=5.0, min_engine_off_s=3.0), (True, False)),
        (EcmsParams(min_engine_on_s=5.0, min_gear_s=2.0), (True, True)),
        (EcmsParams(), (False, False)),
    ):
        asked.clear()
        evaluate(veh, trace, strategy=params)
        assert asked and set(asked) == {want}, (params, asked)
