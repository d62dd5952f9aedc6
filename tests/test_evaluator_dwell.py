"""Minimum engine on- and off-times for ECMS (`hevsize.evaluator.dwell`): the rule on hand-made
engine sequences, and its effect on whole cycles."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import vehicle

from hevsize.cycles import load_cycle
from hevsize.evaluator import EcmsParams, evaluate
from hevsize.evaluator.dwell import hold_engine
from hevsize.evaluator.points import EngineOnReason as Why

HOLD = EcmsParams(min_engine_on_s=5.0, min_engine_off_s=3.0)


def pattern(text: str) -> np.ndarray:
    return np.array([c == "#" for c in text])


def test_short_runs_are_extended_and_short_stops_bridged() -> None:
    # 1 s steps from t = 0; minimum on 3 s, off 3 s. The start at 1 holds the engine on
    # to 3; the run at 6 comes 2 s after that (4-5 off): the stop is bridged and the
    # engine runs on from 1 to 6 (already > 3 s, no new timing). The run 13-15 comes 6 s
    # later: a start, already 3 s long. The end is free.
    on = pattern(".#....#......###....")
    by_on, by_off = hold_engine(on, np.arange(on.size, dtype=float), 3.0, 3.0)
    assert "".join("#" if x else "." for x in by_on) == "..##................"
    assert "".join("#" if x else "." for x in by_off) == "....##.............."
    assert not np.any(by_on & on) and not np.any(by_off & on)


def test_a_start_is_timed_once() -> None:
    # Flicker under a minimum on-time of 3 s and no minimum off-time: the start at 1
    # holds to 3; the raw start at 3 falls inside that hold and does not restart the
    # timer, so the engine stops at 4 (a controller's timer); the start at 5 is a new one.
    on = pattern(".#.#.#.#.#.....")
    by_on, by_off = hold_engine(on, np.arange(on.size, dtype=float), 3.0, 0.0)
    held = on | by_on
    assert "".join("#" if x else "." for x in held) == ".###.###.###..."
    assert not by_off.any()


def test_a_start_keeps_its_timer_through_a_step_it_cannot_hold() -> None:
    # The engine cannot be held at step 3, but it runs there anyway (raw on): the 5 s
    # from the start at 0 go on past it, as they would without the start at 0 (times
    # 0..9, minimum on 5 s). Holding twice changes nothing.
    start = np.arange(10, dtype=float)
    can = ~pattern("...#......")
    by_on, _ = hold_engine(pattern("#..#......"), start, 5.0, 0.0, can)
    assert (pattern("#..#......") | by_on).tolist() == pattern("#####.....").tolist()
    rng = np.random.default_rng(7)
    for _ in range(300):
        on, can = rng.random(30) < 0.3, rng.random(30) < 0.9
        t = np.cumsum(rng.uniform(0.5, 2.0, 30))
        a, b = hold_engine(on, t, 4.0, 3.0, can)
        once = on | a | b
        a2, b2 = hold_engine(once, t, 4.0, 3.0, can)
        assert not a2.any() and not b2.any()


def test_a_hold_ends_where_the_engine_cannot_run() -> None:
    # No feasible engine-on candidate at step 2: the 4 s hold after the start at 0 ends
    # there (no second start is made by holding past it), and a stop containing such a
    # step is made even when shorter than the minimum off-time.
    start = np.arange(6, dtype=float)
    by_on, _ = hold_engine(pattern("#....."), start, 4.0, 0.0, pattern("##.###"))
    assert by_on.tolist() == pattern(".#....").tolist()
    _, by_off = hold_engine(pattern("#...#."), start, 0.0, 5.0, pattern("###.##"))
    assert not by_off.any()
    _, by_off = hold_engine(pattern("#...#."), start, 0.0, 5.0)
    assert by_off.tolist() == pattern(".###..").tolist()


def test_uneven_steps_count_time_not_steps() -> None:
    # Steps starting at 0, 0.5, 1, 3, 4, 10: a start at 0.5 with min on 2 s holds the steps
    # starting before 2.5 s (0.5 and 1), not the one at 3.
    start = np.array([0.0, 0.5, 1.0, 3.0, 4.0, 10.0])
    by_on, by_off = hold_engine(pattern(".#...."), start, 2.0, 0.0)
    np.testing.assert_array_equal(by_on, pattern("..#..."))
    assert not by_off.any()
    # A stop from 0.5 s (the second step begins) to 3 s (the run resumes), 2.5 s long:
    # bridged against a minimum off-time of 3 s, kept against one of 2.5 s.
    on = pattern("#..##.")
    assert hold_engine(on, start, 0.0, 3.0)[1].tolist() == pattern(".##...").tolist()
    assert not hold_engine(on, start, 0.0, 2.5)[1].any()


def test_zero_times_change_nothing() -> None:
    on = pattern("#.#..##.#")
    by_on, by_off = hold_engine(on, np.arange(on.size, dtype=float), 0.0, 0.0)
    assert not by_on.any() and not by_off.any()


def _runs(on: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """On-run lengths [s] (runs that reach the cycle's end left out) and the internal
    off-gaps [s]."""
    edges = np.diff(np.concatenate(([0], on.astype(int), [0])))
    first, stop = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    end = np.append(start, np.inf)
    inside = stop < on.size
    lengths = end[stop[inside]] - start[first[inside]]
    gaps = start[first[1:]] - start[stop[:-1]]
    return lengths, gaps, first


@pytest.mark.parametrize("cycle", ["udds", "hwfet", "us06"])
@pytest.mark.parametrize("arch", ["p2", "p2_p4", "p4", "series", "mild48"])
def test_held_ecms_keeps_every_run_and_stop_long_enough(arch: str, cycle: str) -> None:
    """With 5 s / 3 s every engine run lasts >= 5 s and every stop >= 3 s, the run stays
    charge sustaining with a closed audit, it starts the engine less often, and its fuel
    (corrected to zero NEC) is not below the unconstrained ECMS's, within the 0.3 % the
    correction is good for (the hold only removes choices; measured +0.2 to +3.2 %)."""
    free = evaluate(vehicle(arch), load_cycle(cycle))
    held = evaluate(vehicle(arch), load_cycle(cycle), strategy=HOLD)
    st = held.steps
    lengths, gaps, _ = _runs(np.asarray(st["engine_on"]), st["time_s"] - st["dt_s"])
    assert np.all(lengths >= 5.0 - 1e-9) and np.all(gaps >= 3.0 - 1e-9)
    assert held.engine_starts < free.engine_starts
    assert held.audit.relative_residual <= 1e-9 and held.soc_in_window
    assert abs(held.nec_frac) <= 0.01 and held.diagnostics["converged"]
    assert held.fuel_soc_corrected_kg >= free.fuel_soc_corrected_kg * (1.0 - 3e-3)
    why = np.asarray(st["engine_on_reason"])
    assert np.any(why == Why.min_on_time)


def test_default_is_the_instantaneous_ecms_and_idling_candidates_come_last() -> None:
    """No hold by default; under a hold the standstill and braking groups gain one idling
    candidate each, after the others, which keep their indices and values (so the plain
    argmin picks the same ones: ties resolve to the first)."""
    from hevsize.evaluator.candidates import candidate_sets
    from hevsize.evaluator.paths import Powertrain, cycle_steps

    assert not EcmsParams().holds_engine and HOLD.holds_engine
    free = evaluate(vehicle("p2_p4"), load_cycle("udds"))
    assert not np.any(np.isin(free.steps["engine_on_reason"], [Why.min_on_time, Why.min_off_time]))
    v = vehicle("p2_p4")
    pt, steps = Powertrain(v), cycle_steps(v, load_cycle("udds"), "midpoint")
    plain = candidate_sets(pt, steps, EcmsParams().grid, 0.55)
    idle = candidate_sets(pt, steps, EcmsParams().grid, 0.55, idle_candidates=True)
    pairs = list(zip(plain, idle, strict=True))
    added = [b.fuel_power_w.shape[1] - a.fuel_power_w.shape[1] for a, b in pairs]
    assert added == [0, 1, 1]  # traction, standstill, braking
    for a, b in pairs:
        width = a.fuel_power_w.shape[1]
        np.testing.assert_array_equal(b.fuel_power_w[:, :width], a.fuel_power_w)
        np.testing.assert_array_equal(b.penalty_w[:, :width], a.penalty_w)
        assert np.all(np.asarray(b.points["engine_on"])[:, width:])


def test_negative_times_are_rejected() -> None:
    with pytest.raises(ValueError, match="min_engine_on_s"):
        EcmsParams(min_engine_on_s=-1.0)


@pytest.mark.parametrize(
    "params",
    [
        # s = 2.8 keeps every run off the bottom of the SOC window, where the engine
        # starts when the pack cannot carry the step, whatever the hold (at 2.5 the P2's
        # SOC reaches it: `test_the_engine_starts_at_the_bottom_of_the_window`).
        EcmsParams(min_engine_on_s=5.0, min_engine_off_s=3.0, equivalence_factor=2.8),
        EcmsParams(min_engine_on_s=5.0, min_engine_off_s=3.0, adaptive_gain_p=5.0),
    ],
    ids=["fixed_s", "adaptive"],
)
@pytest.mark.parametrize("arch", ["p2", "p2_p4", "mild48"])
def test_the_hold_applies_at_a_fixed_s_and_inside_the_adaptive_loop(
    arch: str, params: EcmsParams
) -> None:
    """Fixed s: the array rule as in the search. Adaptive ECMS: the times act as timers
    inside the PI loop, so its SOC feedback sees them: the run ends near the free adaptive
    run's SOC (0.02; before, holding after the loop left it 0.15 higher) and every run lasts
    the minimum on-time."""
    free_params = EcmsParams(
        equivalence_factor=params.equivalence_factor, adaptive_gain_p=params.adaptive_gain_p
    )
    free = evaluate(vehicle(arch), load_cycle("us06"), strategy=free_params)
    held = evaluate(vehicle(arch), load_cycle("us06"), strategy=params)
    st = held.steps
    lengths, _, _ = _runs(np.asarray(st["engine_on"]), st["time_s"] - st["dt_s"])
    assert np.all(lengths >= 5.0 - 1e-9)
    assert held.engine_starts < free.engine_starts
    assert held.audit.relative_residual <= 1e-9
    if params.adaptive_gain_p:
        assert held.soc_final_frac == pytest.approx(free.soc_final_frac, abs=0.02)


def test_braking_blocks_equal_braking_block_for_each_engine_state() -> None:
    from hevsize.evaluator.braking import braking_block, braking_blocks
    from hevsize.evaluator.candidates import step_groups
    from hevsize.evaluator.paths import Powertrain, cycle_steps

    v = vehicle("p2_p4")
    pt, steps = Powertrain(v), cycle_steps(v, load_cycle("us06"), "midpoint")
    s = steps.subset(step_groups(steps)[2], column=False)
    off, idle = braking_blocks(pt, s, -20e3, False, True)
    for state, block in ((False, off), (True, idle)):
        single = braking_block(pt, s, -20e3, state)
        for name, values in single.arrays.items():
            np.testing.assert_array_equal(block[name], values, err_msg=name)
    assert np.all(idle["engine_on"]) and not np.any(off["engine_on"])


def test_series_charging_at_rest_stays_within_the_battery_limits() -> None:
    """A battery made nearly free to charge (s = 6) from near the top of the window: the
    series generator at rest is held to the charge limit like charging on the move (the
    SOC once reached 1.06 here, the charge at rest unrepaired)."""
    v = vehicle("series")
    r = evaluate(
        v,
        load_cycle("udds"),
        strategy=EcmsParams(equivalence_factor=6.0),
        initial_soc_frac=0.78,
        charge_mode="charge_sustaining",
    )
    assert r.battery_limit_steps == 0
    assert r.soc_max_frac < 1.0
    assert r.audit.relative_residual <= 1e-9
