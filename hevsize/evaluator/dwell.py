"""Minimum engine on- and off-times for ECMS (engine start/stop hysteresis), and a
minimum time in gear (`GearHold`, shift hysteresis).

Instantaneous ECMS is memoryless: with nothing to pay for a start it switches the engine
on and off from one second to the next wherever the equivalent costs of an engine point
and an engine-off point cross (unconstrained, a P2 hybrid started its engine 42 times on
HWFET, 13 of the runs under 3 s). Real controllers hold the engine state for a minimum
time (drivability, NVH, catalyst temperature); FASTSim holds the engine on at least
``min_fc_time_on`` [s] (Brooker et al., "FASTSim: A Model to Estimate Vehicle Efficiency,
Cost and Performance", SAE 2015-01-0973). `EngineHold` applies the same rule to a choice
over the whole cycle, in one pass over its engine runs (`hold_engine`):

1. a run closer than ``min_off_s`` to the engine's previous run joins it: the stop is not
   made, the engine keeps running through it (``min_off_time``);
2. otherwise the run is a start, and the engine runs at least ``min_on_s`` from it
   (``min_on_time``); a start is timed once, as by a controller's timer;

where a step is held on, its candidate becomes the least-cost engine-on candidate at that
step's ``s`` (at rest and when braking, the engine idling decoupled); a step without a
feasible engine-on candidate ends a hold. The rule only ever adds engine-on steps, so it
never takes away an engine the demand needs. A cycle's first start and its last stop are
free (the engine is off before the cycle and may stop at its end). Adaptive ECMS applies
the times as a controller's timers inside its loop instead, causally
(`hevsize.evaluator.recurrence.adaptive_ecms_loop`): on-time as here, but a stop shorter
than the off-time is kept off (where an engine-off point meets the demand), not bridged.
"""

from __future__ import annotations

import bisect

import numpy as np
from numpy.typing import NDArray

from hevsize.evaluator.candidates import CandidateSet
from hevsize.evaluator.points import EngineOnReason

IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]


def hold_engine(
    on: BoolArray,
    start_time_s: FloatArray,
    min_on_s: float,
    min_off_s: float,
    can: BoolArray | None = None,
) -> tuple[BoolArray, BoolArray]:
    """Steps to hold on by the minimum on-time and by the minimum off-time.

    A pass over the engine runs of `on` (a few dozen per cycle, not the steps): a run
    closer than ``min_off_s`` to the engine's previous one joins it (the stop is bridged);
    otherwise it is a start, and the engine runs at least until ``min_on_s`` after it.
    A start is timed once: a run that joins one already held does not restart the
    on-time (as a controller's timer). Steps where `can` is False (no feasible engine-on
    candidate) are never held: a hold ends there, and a stop containing one is made.

    Parameters
    ----------
    on
        Engine state per step (steps in time order).
    start_time_s
        Time at which each step begins [s].
    min_on_s, min_off_s
        Minimum engine on- and off-times [s].
    can
        Per step, whether the engine can be held on there (default: everywhere).

    Returns
    -------
    by_on_time, by_off_time
        Engine-off steps of `on` turned on by the minimum on-time, and by the minimum
        off-time.
    """
    n = on.size
    edges = np.diff(np.concatenate(([0], on.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()
    blocked = [] if can is None else np.flatnonzero(~can).tolist()
    times = start_time_s.tolist()
    by_on, by_off = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    end = -1  # the first step after the current (held) run; -1 before the first start
    timed = 0.0  # the time of the current run's start
    for first, stop in zip(starts, stops, strict=True):
        near = end >= 0 and (first <= end or times[first] - times[end] < min_off_s)
        if near and _next_blocked(blocked, end, n) >= first:
            by_off[end:first] = True  # bridged (empty when the run starts inside the hold)
        else:
            timed = times[first]
        held = bisect.bisect_left(times, timed + min_on_s)
        end = max(end, stop, min(held, _next_blocked(blocked, stop, n)))
        by_on[stop:end] = True
    return by_on & ~on, by_off & ~on & ~by_on


def _next_blocked(blocked: list[int], index: int, n: int) -> int:
    """The first entry of the sorted `blocked` at or after `index` (`n` when none)."""
    i = bisect.bisect_left(blocked, index)
    return blocked[i] if i < len(blocked) else n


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
    off_ok
        Per step, some engine-off candidate meets the demand
        (`hevsize.evaluator.reasons.ev_available`; the adaptive loop's off-timer).
    min_gear_s
        Minimum time in gear [s] (`GearHold`, applied after the engine hold); 0: none.
    """

    def __init__(
        self,
        sets: list[CandidateSet],
        start_time_s: FloatArray,
        min_on_s: float,
        min_off_s: float,
        off_ok: BoolArray,
        min_gear_s: float = 0.0,
    ) -> None:
        self.sets, self.start_time_s = sets, start_time_s
        self.min_on_s, self.min_off_s, self.off_ok = min_on_s, min_off_s, off_ok
        #: The gear hold applied after the engine's, or None.
        self.gears = GearHold(sets, start_time_s, min_gear_s) if min_gear_s > 0.0 else None
        #: Per set, the engine state of every candidate, ``(k, C)``.
        self.engine = [np.array(np.asarray(c.points["engine_on"]), dtype=bool) for c in sets]
        #: Per step: some feasible candidate runs the engine (the hold is possible).
        self.can = np.zeros(start_time_s.size, dtype=bool)
        for c, engine in zip(sets, self.engine, strict=True):
            self.can[c.index] = np.any(engine & np.asarray(c.points["feasible"]), axis=1)

    def apply(
        self, choices: list[IntArray], s_per_step: FloatArray
    ) -> tuple[list[IntArray], IntArray]:
        """The choices with the engine held on (`hold_engine`), then the gear
        (`GearHold`), and per step the `EngineOnReason` of an engine hold
        (``min_on_time``, ``min_off_time``; 0 elsewhere)."""
        if not self.holds_engine:
            out, why = choices, np.zeros(self.start_time_s.size, dtype=np.intp)
        else:
            out, why = self._engine(choices, s_per_step)
        return (out if self.gears is None else self.gears.apply(out, s_per_step)), why

    @property
    def holds_engine(self) -> bool:
        """Whether a minimum engine on- or off-time applies (not only a gear hold)."""
        return self.min_on_s > 0.0 or self.min_off_s > 0.0

    def _engine(
        self, choices: list[IntArray], s_per_step: FloatArray
    ) -> tuple[list[IntArray], IntArray]:
        """`apply`'s engine hold."""
        on = np.zeros(self.start_time_s.size, dtype=bool)
        for c, engine, k in zip(self.sets, self.engine, choices, strict=True):
            on[c.index] = engine[np.arange(k.size), k]
        by_on, by_off = hold_engine(on, self.start_time_s, self.min_on_s, self.min_off_s, self.can)
        why = np.where(by_on, EngineOnReason.min_on_time, 0)
        why = np.where(by_off, EngineOnReason.min_off_time, why)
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


class GearHold:
    """A minimum time in gear on ECMS choices: after a shift, the gear is kept for
    ``min_gear_s`` where a candidate in it serves the step as well.

    Instantaneous ECMS picks each step's gear afresh, so it shifts wherever the costs of
    two gears cross, and back a second later. A gearbox controller holds a gear for a
    minimum time after a shift (shift hysteresis); UN GTR No. 15, Annex 2, paragraph 4(a)
    makes the same rule for the WLTP gear-shift calculation of manual gearboxes: a gear is
    used for at least 2 s. Rule, over each run of consecutive traction steps (a braking or
    standstill step ends the run: those have their own gear, or none):

    - a step whose choice is in another gear than the one in force, both gears engaged
      (> 0), less than ``min_gear_s`` after that gear was engaged, takes instead the
      least-cost candidate in the gear in force with the chosen candidate's engine state,
      where one has no more deficit and infeasibility penalty than the choice (so the hold
      never leaves demand unmet, nor undoes an `EngineHold`);
    - otherwise the choice stands, and a change of gear starts a new minimum time (a change
      from or to neutral, e.g. EV with the gearbox in neutral, is not timed).

    Parameters
    ----------
    sets
        The candidate groups the choices index (`hevsize.evaluator.candidates`).
    start_time_s
        Start time of every step of the cycle [s].
    min_gear_s
        Minimum time in gear [s] (> 0).
    """

    def __init__(self, sets: list[CandidateSet], start_time_s: FloatArray, min_gear_s: float):
        self.min_gear_s = min_gear_s
        gears = [c.points.candidate_gears() for c in sets]
        #: The one group whose candidates have gears (traction), or None.
        self.group = next((i for i, g in enumerate(gears) if np.any(g > 0)), None)
        if self.group is None:
            return
        c = sets[self.group]
        self.set, self.gear_of = c, gears[self.group]
        self.engine = np.asarray(c.points["engine_on"], dtype=bool)
        self.start_s = start_time_s[c.index]
        #: Per row: the step before it is a traction step too (the run goes on).
        self.follows = np.concatenate(([False], np.diff(c.index) == 1))
        # (As Python lists for the per-row loop.)
        self._gears: list[int] = self.gear_of.tolist()
        self._start: list[float] = self.start_s.tolist()
        self._follows: list[bool] = self.follows.tolist()

    def apply(self, choices: list[IntArray], s_per_step: FloatArray) -> list[IntArray]:
        """The choices with the gear held (the traction group re-chosen where held)."""
        if self.group is None:
            return choices
        c, k = self.set, choices[self.group].copy()
        s = s_per_step[c.index]
        state = (0, 0.0)
        gears, follows = self.gear_of[k].tolist(), self._follows
        for j, gear in enumerate(gears):
            if follows[j] and gear == state[0]:
                continue  # the gear in force goes on (`step` would keep it)
            k[j], state = self.step(j, int(k[j]), state, float(s[j]))
        out = list(choices)
        out[self.group] = k
        return out

    def step(
        self, j: int, pick: int, state: tuple[int, float], s: float
    ) -> tuple[int, tuple[int, float]]:
        """One traction row `j` of the rule: the candidate to take instead of `pick` (or
        `pick`) at equivalence factor `s`, and the new ``(gear in force, time it was
        engaged)`` from `state`. (A causal loop, `recurrence.adaptive_ecms_loop`, calls it
        row by row too.)"""
        gear = self._gears[pick]
        in_force, since = state
        start = self._start[j]
        if not self._follows[j]:
            return pick, (gear, start)
        if gear == in_force:
            return pick, state
        if in_force > 0 and gear > 0 and start - since < self.min_gear_s:
            c, engine, penalty = self.set, self.engine, self.set.penalty_w
            ok = (self.gear_of == in_force) & (engine[j] == engine[j, pick])
            ok &= penalty[j] <= penalty[j, pick] * (1.0 + 1e-12) + 1e-6
            if np.any(ok):
                cost = c.fuel_power_w[j] + s * c.battery.chemical_power_w[j] + penalty[j]
                return int(np.argmin(np.where(ok, cost, np.inf))), state
        return pick, (gear, start)
