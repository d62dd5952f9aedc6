"""Minimum engine on- and off-times for ECMS (engine start/stop hysteresis).

Instantaneous ECMS is memoryless: with nothing to pay for a start it switches the engine
on and off from one second to the next wherever the equivalent costs of an engine point
and an engine-off point cross (unconstrained, a P2 hybrid started its engine 42 times on
HWFET, 13 of the runs under 3 s). Real controllers hold the engine state for a minimum
time (drivability, NVH, catalyst temperature); FASTSim holds the engine on at least
``min_fc_time_on`` [s] (Brooker et al., "FASTSim: A Model to Estimate Vehicle Efficiency,
Cost and Performance", SAE 2015-01-0973). `EngineHold` applies the same rule to a choice
over the whole cycle, on arrays (no loop over time):

1. every engine run lasts at least ``min_on_s``: from each start, the steps that begin
   within ``min_on_s`` of it run the engine (``min_on_time``);
2. a stop shorter than ``min_off_s`` between two runs is not made: the engine keeps
   running through it (``min_off_time``);

where a step is held on, its candidate becomes the least-cost engine-on candidate at that
step's ``s`` (at rest and when braking, the engine idling decoupled). The rule only ever
adds engine-on steps, so it never takes away an engine the demand needs. A cycle's first
start and its last stop are free (the engine is off before the cycle and may stop at its
end).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hevsize.evaluator.candidates import CandidateSet
from hevsize.evaluator.points import EngineOnReason

IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]


def _ranges(starts: IntArray, stops: IntArray, n: int) -> BoolArray:
    """Mask of the union of the index ranges ``[starts[j], stops[j])`` over ``0..n-1``."""
    edges = np.bincount(starts, minlength=n + 1) - np.bincount(stops, minlength=n + 1)
    return np.asarray(np.cumsum(edges[:n]) > 0)


def hold_engine(
    on: BoolArray, start_time_s: FloatArray, min_on_s: float, min_off_s: float
) -> tuple[BoolArray, BoolArray]:
    """Steps to hold on by the minimum on-time and by the minimum off-time.

    Parameters
    ----------
    on
        Engine state per step (steps in time order).
    start_time_s
        Time at which each step begins [s].
    min_on_s, min_off_s
        Minimum engine on- and off-times [s].

    Returns
    -------
    by_on_time, by_off_time
        Engine-off steps of `on` that the minimum on-time (rule 1 of the module), and then
        the minimum off-time (rule 2), turn on.
    """
    n = on.size
    before = np.concatenate(([False], on[:-1]))
    starts = np.flatnonzero(on & ~before)
    ends = np.searchsorted(start_time_s, start_time_s[starts] + min_on_s, side="left")
    running = on | _ranges(starts, np.maximum(ends, starts + 1), n)
    before = np.concatenate(([False], running[:-1]))
    after = np.concatenate((running[1:], [False]))
    gap_first = np.flatnonzero(~running & before)  # a stop after a run
    restart = np.flatnonzero(~running & after) + 1  # the first step of the next run
    nxt = np.searchsorted(restart, gap_first, side="right")
    internal = nxt < restart.size
    gap_first, gap_end = gap_first[internal], restart[nxt[internal]]
    short = start_time_s[gap_end] - start_time_s[gap_first] < min_off_s
    through = _ranges(gap_first[short], gap_end[short], n)
    return running & ~on, through


class EngineHold:
    """`hold_engine` on ECMS choices, re-choosing the candidate of each step it holds on.

    Parameters
    ----------
    sets
        The candidate groups the choices index (`hevsize.evaluator.candidates`).
    start_time_s
        Start time of every step of the cycle [s].
    min_on_s, min_off_s
        Minimum engine on- and off-times [s].
    """

    def __init__(
        self, sets: list[CandidateSet], start_time_s: FloatArray, min_on_s: float, min_off_s: float
    ) -> None:
        self.sets, self.start_time_s = sets, start_time_s
        self.min_on_s, self.min_off_s = min_on_s, min_off_s
        #: Per set, the engine state of every candidate, ``(k, C)``.
        self.engine = [np.array(np.asarray(c.points["engine_on"]), dtype=bool) for c in sets]
        #: Per step: some feasible candidate runs the engine (the hold is possible).
        self.can = np.zeros(start_time_s.size, dtype=bool)
        for c, engine in zip(sets, self.engine, strict=True):
            self.can[c.index] = np.any(engine & np.asarray(c.points["feasible"]), axis=1)

    def apply(
        self, choices: list[IntArray], s_per_step: FloatArray
    ) -> tuple[list[IntArray], IntArray]:
        """The choices with the engine held on (`hold_engine`), and per step the
        `EngineOnReason` of a hold (``min_on_time``, ``min_off_time``; 0 elsewhere)."""
        on = np.zeros(self.start_time_s.size, dtype=bool)
        for c, engine, k in zip(self.sets, self.engine, choices, strict=True):
            on[c.index] = engine[np.arange(k.size), k]
        by_on, by_off = hold_engine(on, self.start_time_s, self.min_on_s, self.min_off_s)
        why = np.where(by_on, EngineOnReason.min_on_time, 0)
        why = np.where(by_off, EngineOnReason.min_off_time, why) * self.can
        out = []
        for c, engine, k in zip(self.sets, self.engine, choices, strict=True):
            rows = np.flatnonzero(why[c.index])
            if rows.size:
                k = k.copy()
                k[rows] = _least_cost_on(c, engine[rows], rows, s_per_step[c.index[rows]])
            out.append(k)
        return out, np.asarray(why, dtype=np.intp)


def _least_cost_on(c: CandidateSet, engine: BoolArray, rows: IntArray, s: FloatArray) -> IntArray:
    """Per row, the engine-on candidate (`engine`) of least equivalent fuel power at its
    ``s``."""
    cost = c.fuel_power_w[rows] + s[:, np.newaxis] * c.battery.chemical_power_w[rows]
    cost += c.penalty_w[rows]
    return np.asarray(np.argmin(np.where(engine, cost, np.inf), axis=1))
