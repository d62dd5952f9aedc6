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
    # 1 s steps from t = 0; minimum on 3 s, off 3 s. Starts at 1 and 6 last 1 s each:
    # extended to 1-3 and 6-8; the stop 4-5 (2 s) between them is then bridged. The start
    # at 13 runs 13-15 (already 3 s); the stop 9-12 (4 s) stays; the end is free.
    on = pattern(".#....#......###....")
    by_on, by_off = hold_engine(on, np.arange(on.size, dtype=float), 3.0, 3.0)
    assert "".join("#" if x else "." for x in by_on) == "..##...##..........."
    assert "".join("#" if x else "." for x in by_off) == "....##.............."
    assert not np.any(by_on & on) and not np.any(by_off & on)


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
    correction is good for (the hold only removes choices; measured +0.2 to +4.4 %)."""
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


def test_default_is_the_instantaneous_ecms() -> None:
    free = evaluate(vehicle("p2_p4"), load_cycle("udds"))
    zero = evaluate(
        vehicle("p2_p4"),
        load_cycle("udds"),
        strategy=EcmsParams(min_engine_on_s=0.0, min_engine_off_s=0.0),
    )
    assert free.fuel_mass_kg == zero.fuel_mass_kg
    assert not np.any(np.isin(free.steps["engine_on_reason"], [Why.min_on_time, Why.min_off_time]))


def test_negative_times_are_rejected() -> None:
    with pytest.raises(ValueError, match="min_engine_on_s"):
        EcmsParams(min_engine_on_s=-1.0)
