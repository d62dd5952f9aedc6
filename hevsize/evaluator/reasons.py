"""Why the engine runs, step by step (a diagnostic output, as FASTSim records it).

A backward model's fuel figure is only as credible as the engine-on decisions behind it, and
"engine on 38 % of UDDS" does not say whether the machines were too small, the battery too
weak, the strategy chose to charge, or a minimum on-time held the engine on. Every run
therefore labels each step with one `EngineOnReason`:

- the rule-based strategy labels the rule that switched or kept the engine on, in the order
  of precedence of `EngineOnReason` (`hevsize.evaluator.recurrence.rule_recurrence`);
- ECMS has one rule, the least equivalent fuel power, so its label says what the choice
  rested on: no engine-off candidate met the demand (``demand``), the engine point charges
  the battery (``charging``), or an engine-off point was possible but dearer
  (``least_cost``) — `ecms_reasons`, from `ev_available` — or its minimum on/off-times
  held the engine on (``min_on_time``, ``min_off_time``; `hevsize.evaluator.dwell`);
- a vehicle without a battery never stops its engine (``no_stop_start``); one without an
  engine is always ``off``.

The labels are of the final points (after the battery limits), so the engine is on exactly
where the reason is not ``off``; the time per reason adds up to the engine-on time
(`CycleResult.engine_on_time_by_reason_s`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hevsize.evaluator.candidates import CandidateSet
from hevsize.evaluator.points import EngineOnReason, meets_demand

IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


def ev_available(sets: list[CandidateSet], n_steps: int) -> BoolArray:
    """Per step: some engine-off candidate is feasible (components and battery at the
    reference SOC) and meets the demand (`points.meets_demand`)."""
    out = np.zeros(n_steps, dtype=bool)
    for c in sets:
        meets = meets_demand(c.points, c.points.steps.speed_m_per_s[:, np.newaxis])
        out[c.index] = np.any(~np.asarray(c.points["engine_on"]) & meets, axis=1)
    return out


def ecms_reasons(engine_on: ArrayLike, battery_power_w: ArrayLike, ev_ok: ArrayLike) -> IntArray:
    """`EngineOnReason` of ECMS choices: ``demand`` where no engine-off point was
    available (`ev_available`), else ``charging`` where the battery power is negative
    (net charging), else ``least_cost``; ``off`` where the engine is off."""
    on = np.asarray(engine_on, dtype=bool)
    reason = np.select(
        [~on, ~np.asarray(ev_ok, dtype=bool), np.asarray(battery_power_w) < 0.0],
        [EngineOnReason.off, EngineOnReason.demand, EngineOnReason.charging],
        EngineOnReason.least_cost,
    )
    return np.asarray(reason, dtype=np.intp)


def final_reasons(
    engine_on: ArrayLike,
    battery_power_w: ArrayLike,
    *,
    has_engine: bool,
    has_battery: bool,
    rules: ArrayLike | None = None,
    ev_ok: ArrayLike | None = None,
    held: ArrayLike | None = None,
) -> IntArray:
    """The reasons of the final points: the strategy's (`rules`, or ECMS's from `ev_ok`
    and, where its minimum on/off-times held the engine on, `held`) where the engine
    runs, ``off`` where it does not."""
    on = np.asarray(engine_on, dtype=bool)
    if not has_engine:
        return np.zeros(on.shape, dtype=np.intp)
    if not has_battery:
        return np.where(on, EngineOnReason.no_stop_start, EngineOnReason.off).astype(np.intp)
    if rules is not None:
        # The rules had the engine off where the battery limits at the actual SOC then
        # turned it on (`limits`: the EV point drew more than the pack could give).
        labels = np.asarray(rules, dtype=np.intp)
        labels = np.where(labels == EngineOnReason.off, EngineOnReason.demand, labels)
        return np.where(on, labels, EngineOnReason.off)
    if ev_ok is None:
        raise ValueError("a hybrid's reasons need the rules' labels or the EV availability")
    reason = ecms_reasons(on, battery_power_w, ev_ok)
    if held is None:
        return reason
    held = np.asarray(held, dtype=np.intp)
    return np.where(on & (held != EngineOnReason.off), held, reason)
