"""The loops over time: true recurrences, isolated (docs/evaluator.md, "Vectorisation").

Everything else in the evaluator is vectorised over time. What remains here depends on its
own past: the SOC of coulomb counting (fallback of `battery_path.battery_trace`) and the
rule-based mode machine with its hysteresis and minimum on/off times, which runs on Python
floats, design after design (`PackTable.soc_change` is its SOC step as arrays over designs).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hevsize.components.battery import AH_TO_C, BatteryPack
from hevsize.evaluator.points import EngineOnReason, meets_demand

if TYPE_CHECKING:
    from hevsize.evaluator.dwell import EngineHold

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def soc_recurrence(
    pack: BatteryPack, power_w: FloatArray, dt_s: FloatArray, soc0: float
) -> FloatArray:
    """Explicit coulomb counting ``SOC_{k+1} = soc_step(SOC_k, I(P_k, SOC_k), dt_k)``."""
    soc = np.empty(power_w.size + 1)
    soc[0] = soc0
    for k in range(power_w.size):
        current, _ = pack.current_a(power_w[k], soc[k])
        soc[k + 1] = pack.soc_step(soc[k], current, dt_s[k])
    return soc


@dataclass(frozen=True)
class PackTable:
    """Per-design battery curves on a shared SOC grid, for the rule-based loop.

    ``voc_v``, ``r_dis_ohm``, ``r_chg_ohm`` have shape ``(designs, grid)``; piecewise
    linear on the union of the cells' breakpoints, so they equal the packs' own curves.
    """

    soc_grid: FloatArray
    voc_v: FloatArray
    r_dis_ohm: FloatArray
    r_chg_ohm: FloatArray
    capacity_c: FloatArray
    coulombic_frac: FloatArray
    #: Pack current limits [A] (inf: none) and terminal-voltage limits [V], per design.
    max_discharge_a: FloatArray
    max_charge_a: FloatArray
    min_voltage_v: FloatArray
    max_voltage_v: FloatArray
    #: Top of the usable SOC window [-], per design (no charging past it).
    soc_max_frac: FloatArray
    #: Bottom of the usable SOC window [-], per design (no discharge past it).
    soc_min_frac: FloatArray

    @classmethod
    def from_packs(cls, packs: list[BatteryPack]) -> PackTable:
        """Tabulate the packs (one per design)."""
        grid = np.unique(np.concatenate([p.cell.soc_frac for p in packs]))
        return cls(
            soc_grid=grid,
            voc_v=np.stack([p.voc_v(grid) for p in packs]),
            r_dis_ohm=np.stack([p.resistance_ohm(grid, False) for p in packs]),
            r_chg_ohm=np.stack([p.resistance_ohm(grid, True) for p in packs]),
            capacity_c=np.array([AH_TO_C * p.capacity_ah for p in packs]),
            coulombic_frac=np.array([p.cell.coulombic_efficiency_frac for p in packs]),
            max_discharge_a=np.array(
                [p.cell.max_discharge_current_a * p.n_parallel for p in packs]
            ),
            max_charge_a=np.array([p.cell.max_charge_current_a * p.n_parallel for p in packs]),
            min_voltage_v=np.array([p.cell.min_voltage_v * p.n_series for p in packs]),
            max_voltage_v=np.array([p.cell.max_voltage_v * p.n_series for p in packs]),
            soc_max_frac=np.array([p.soc_max_frac for p in packs]),
            soc_min_frac=np.array([p.soc_min_frac for p in packs]),
        )

    def soc_change(self, power_w: FloatArray, soc: FloatArray, dt_s: float) -> FloatArray:
        """SOC change over one step for each design (R-int current, coulomb counting)."""
        # (min/max rather than np.clip: the same numbers without its per-call overhead in
        # this per-step loop.)
        found = np.searchsorted(self.soc_grid, soc, side="right") - 1
        i = np.minimum(np.maximum(found, 0), self.soc_grid.size - 2)
        lo, hi = self.soc_grid[i], self.soc_grid[i + 1]
        w = np.minimum(np.maximum((soc - lo) / (hi - lo), 0.0), 1.0)
        rows = np.arange(soc.size)
        voc = (1 - w) * self.voc_v[rows, i] + w * self.voc_v[rows, i + 1]
        charging = power_w < 0.0
        r_lo = np.where(charging, self.r_chg_ohm[rows, i], self.r_dis_ohm[rows, i])
        r_hi = np.where(charging, self.r_chg_ohm[rows, i + 1], self.r_dis_ohm[rows, i + 1])
        r = (1 - w) * r_lo + w * r_hi
        # As `BatteryPack.current_a`: beyond the matched load, the current at maximum power.
        disc = voc * voc - 4.0 * r * power_w
        real = disc >= 0.0
        current = np.where(
            real, 2.0 * power_w / (voc + np.sqrt(np.maximum(disc, 0.0))), voc / (2.0 * r)
        )
        moved = np.where(current < 0.0, self.coulombic_frac * current, current)
        return np.asarray(-moved * dt_s / self.capacity_c, dtype=float)


def adaptive_ecms_loop(
    sets: list[Any],
    n_steps: int,
    s0: float,
    gain_p: float,
    gain_i_per_s: float,
    soc0: float,
    soc_target: float,
    capacity_c: float,
    hold: EngineHold | None = None,
) -> tuple[list[IntArray], IntArray]:
    """Adaptive ECMS: ``s = s0 + Kp e + Ki ∫ e dt`` with ``e = SOC_target - SOC``.

    Per step, the argmin over that step's candidates (vectorised over the candidates); the
    SOC estimate in the loop uses the reference-SOC charge of the choice (the reported SOC
    comes from the exact trace afterwards). Onori, Serrao & Rizzoni 2016, sec. 5.4.

    With `hold` (`hevsize.evaluator.dwell.EngineHold`) the minimum engine times act as a
    controller's timers inside the loop, so the SOC feedback sees them: within the on-time
    of a start the step's least-cost engine-on candidate is taken (where one is feasible),
    within the off-time of a stop the least-cost engine-off one (where an engine-off point
    meets the demand, `EngineHold.off_ok`). Also returns, per step, the `EngineOnReason` of an
    engine held on (``min_on_time``; 0 elsewhere). Its gear hold (`EngineHold.gears`) acts
    in the loop too, after the engine's timers (it keeps the engine state they leave).
    """
    where_set = np.empty(n_steps, dtype=np.intp)
    where_row = np.empty(n_steps, dtype=np.intp)
    for k, c in enumerate(sets):
        where_set[c.index] = k
        where_row[c.index] = np.arange(c.index.size)
    choices = [np.zeros(c.index.size, dtype=np.intp) for c in sets]
    held = np.zeros(n_steps, dtype=np.intp)
    soc, integral = soc0, 0.0
    on, timer = False, math.inf
    gears = None if hold is None else hold.gears
    in_gear = (0, 0.0)  # the gear hold's state (`GearHold.step`)
    for t in range(n_steps):
        c, row = sets[where_set[t]], where_row[t]
        error = soc_target - soc
        s = s0 + gain_p * error + gain_i_per_s * integral
        cost = c.fuel_power_w[row] + s * c.battery.chemical_power_w[row] + c.penalty_w[row]
        pick = int(np.argmin(cost))
        dt = float(c.dt_s[row, 0])
        if hold is not None:
            engine = hold.engine[where_set[t]][row]
            if on and not engine[pick] and timer < hold.min_on_s and hold.can[t]:
                pick = int(np.argmin(np.where(engine, cost, np.inf)))
                held[t] = EngineOnReason.min_on_time
            elif not on and engine[pick] and timer < hold.min_off_s and hold.off_ok[t]:
                pick = int(np.argmin(np.where(engine, np.inf, cost)))
            timer = dt if bool(engine[pick]) != on else timer + dt
            on = bool(engine[pick])
            if gears is not None and where_set[t] == gears.group:
                pick, in_gear = gears.step(int(row), pick, in_gear, s)
        choices[where_set[t]][row] = pick
        soc -= float(c.battery.charge_rate_a[row, pick]) * dt / capacity_c
        integral += error * dt
    return choices, held


@dataclass(frozen=True)
class RuleInputs:
    """What the rule recurrence needs, precomputed over time (designs on axis 0).

    ``power_w[d, t, o]`` is the battery terminal power of option ``o`` (0 off/EV,
    1 charge, 2.. parallel by rear-share level); ``ev_ok[d, t]`` says the EV option meets
    the demand; the SOC thresholds are absolute.
    """

    power_w: FloatArray
    ev_ok: NDArray[np.bool_]
    wheel_power_w: FloatArray
    speed_m_per_s: FloatArray
    dt_s: FloatArray
    traction: NDArray[np.bool_]
    standstill: NDArray[np.bool_]
    charge_at_rest: bool
    ev_power_max_w: float
    ev_power_hysteresis_w: float
    ev_speed_max_m_per_s: float
    soc_ev_min_frac: float
    soc_charge_on_frac: float
    soc_charge_off_frac: float
    rear_share_soc_frac: FloatArray
    min_on_s: float
    min_off_s: float

    @classmethod
    def build(cls, pt, steps, options, params, soc_target):  # type: ignore[no-untyped-def]
        """Collect the inputs of one design from its options (see `rule_based`)."""
        speed = steps.speed_m_per_s
        ev = options[0]
        ev_ok = meets_demand(ev, speed)
        moving = speed > 0.0
        return cls(
            power_w=np.stack([o["battery_power_w"] for o in options], axis=-1)[np.newaxis],
            ev_ok=ev_ok[np.newaxis],
            wheel_power_w=steps.power_w,
            speed_m_per_s=speed,
            dt_s=steps.dt_s,
            traction=moving & (steps.force_n > 0.0),
            standstill=~moving,
            charge_at_rest=pt.generator is not None,
            ev_power_max_w=params.ev_power_max_w,
            ev_power_hysteresis_w=params.ev_power_hysteresis_w,
            ev_speed_max_m_per_s=params.ev_speed_max_m_per_s,
            soc_ev_min_frac=soc_target + params.soc_ev_min_offset_frac,
            soc_charge_on_frac=soc_target + params.soc_charge_on_offset_frac,
            soc_charge_off_frac=soc_target + params.soc_charge_off_offset_frac,
            rear_share_soc_frac=soc_target + np.asarray(params.rear_share_soc_offset_frac),
            min_on_s=params.min_engine_on_s,
            min_off_s=params.min_engine_off_s,
        )


def rule_recurrence(
    inp: RuleInputs, table: PackTable, soc0: FloatArray
) -> tuple[IntArray, IntArray]:
    """The rule-based mode machine over time, for each design: option and engine-on
    reason (`hevsize.evaluator.reasons.EngineOnReason`) per step, shape (designs, steps).

    State per design: engine on/off, time in that state, charge latch, SOC. Hysteresis on
    the EV power threshold and the charge latch; minimum on/off times, overridden only when
    EV cannot meet the demand (the engine must start). The designs run one after the
    other on Python floats (`_rule_machine`): at the few designs of a call, one numpy call
    per operation and step costs far more than the arithmetic.
    """
    n_designs, n_steps = inp.ev_ok.shape
    start = np.broadcast_to(np.asarray(soc0, dtype=float), (n_designs,))
    options = np.empty((n_designs, n_steps), dtype=np.intp)
    reasons = np.empty((n_designs, n_steps), dtype=np.intp)
    for d in range(n_designs):
        options[d], reasons[d] = _rule_machine(inp, d, _PackCurves.of(table, d), float(start[d]))
    return options, reasons


def _rule_machine(
    inp: RuleInputs, d: int, pack: _PackCurves, soc: float
) -> tuple[list[int], list[int]]:
    """`rule_recurrence` of design `d` from SOC `soc`: the same comparisons and float
    operations as the array form (`PackTable.soc_change`), one step at a time."""
    # The SOC-independent parts of the rules, over time (the EV power limit with the
    # engine on and off: the array form's boolean factor as 1.0 and 0.0).
    ev_ok = inp.ev_ok[d]
    ev_allowed = ((inp.speed_m_per_s < inp.ev_speed_max_m_per_s) & ev_ok).tolist()
    limit_on = inp.ev_power_max_w - inp.ev_power_hysteresis_w * 1.0
    limit_off = inp.ev_power_max_w - inp.ev_power_hysteresis_w * 0.0
    below_on = (inp.wheel_power_w < limit_on).tolist()
    below_off = (inp.wheel_power_w < limit_off).tolist()
    charge_here = (inp.charge_at_rest & inp.standstill).tolist()
    must_start = (inp.traction & ~ev_ok).tolist()
    power = inp.power_w[d].tolist()
    # The EV option's battery power: over the pack's discharge limit at the rules' SOC the
    # engine must start too. (Else the rules chose EV and the battery-limit repair started
    # the engine for single steps: on the shipped plug-in's US06, 4 engine runs of 1 s
    # against the 5 s minimum on-time; a review.)
    ev_power = [row[0] for row in power]
    breakpoints = inp.rear_share_soc_frac.tolist()
    on, latch, timer = False, False, float("inf")
    out, reasons = [], []
    for t, (dt, traction) in enumerate(zip(inp.dt_s.tolist(), inp.traction.tolist(), strict=True)):
        latch = soc < inp.soc_charge_on_frac or (latch and soc <= inp.soc_charge_off_frac)
        must = must_start[t] or (traction and ev_power[t] > pack.discharge_limit_w(soc))
        below = below_on[t] if on else below_off[t]
        if traction:
            want = not (below and ev_allowed[t] and soc > inp.soc_ev_min_frac and not latch)
        else:
            want = latch and charge_here[t]
        stay_on = on and timer < inp.min_on_s
        stay_off = not on and timer < inp.min_off_s and not must
        new = bool((want or stay_on or must) and not stay_off)
        timer = dt if new != on else timer + dt
        on = new
        option = (1 if latch else 2 + _count_below(breakpoints, soc)) if on else 0
        out.append(option)
        reasons.append(_rule_reason(on, must, want, latch, below, ev_allowed[t]))
        soc = soc + pack.limited_soc_change(power[t][option], soc, dt)
    return out, reasons


def _rule_reason(on: bool, must: bool, want: bool, latch: bool, below: bool, ev: bool) -> int:
    """The `EngineOnReason` of one step of `_rule_machine`: the first rule that holds, in
    the order of the enum. A traction step's `want` without the latch is the negation of
    ``below and ev and SOC > soc_ev_min``, and ``not ev`` there means the speed (the EV
    point meets the demand, else `must`); at rest or braking `want` is the latch."""
    if not on:
        return EngineOnReason.off
    if must:
        return EngineOnReason.demand
    if not want:
        return EngineOnReason.min_on_time
    if latch:
        return EngineOnReason.charging
    if not below:
        return EngineOnReason.power_threshold
    return EngineOnReason.speed_threshold if not ev else EngineOnReason.low_soc


def _count_below(breakpoints: list[float], soc: float) -> int:
    """``np.searchsorted(breakpoints, soc)``: the same binary search (NaN sorts last)."""
    return len(breakpoints) if soc != soc else bisect.bisect_left(breakpoints, soc)


@dataclass(frozen=True)
class _PackCurves:
    """One design's row of a `PackTable` as Python floats, for `_rule_machine`."""

    soc_grid: list[float]
    voc_v: list[float]
    r_dis_ohm: list[float]
    r_chg_ohm: list[float]
    capacity_c: float
    coulombic_frac: float
    max_discharge_a: float
    max_charge_a: float
    min_voltage_v: float
    max_voltage_v: float
    soc_max_frac: float
    soc_min_frac: float

    @classmethod
    def of(cls, table: PackTable, d: int) -> _PackCurves:
        """Design `d` of `table`."""
        return cls(
            table.soc_grid.tolist(),
            table.voc_v[d].tolist(),
            table.r_dis_ohm[d].tolist(),
            table.r_chg_ohm[d].tolist(),
            float(table.capacity_c[d]),
            float(table.coulombic_frac[d]),
            float(table.max_discharge_a[d]),
            float(table.max_charge_a[d]),
            float(table.min_voltage_v[d]),
            float(table.max_voltage_v[d]),
            float(table.soc_max_frac[d]),
            float(table.soc_min_frac[d]),
        )

    def _cell(self, soc: float) -> tuple[int, float]:
        """Grid cell of `soc` and the position in it, as `PackTable.soc_change` finds them."""
        grid = self.soc_grid
        i = min(max(bisect.bisect_right(grid, soc) - 1, 0), len(grid) - 2)
        lo, hi = grid[i], grid[i + 1]
        return i, min(max((soc - lo) / (hi - lo), 0.0), 1.0)

    def soc_change(self, power_w: float, soc: float, dt_s: float) -> float:
        """`PackTable.soc_change` of this design: each expression as there, in the same
        order (only the branch `np.where` would keep is evaluated)."""
        i, w = self._cell(soc)
        voc = (1 - w) * self.voc_v[i] + w * self.voc_v[i + 1]
        r_ohm = self.r_chg_ohm if power_w < 0.0 else self.r_dis_ohm
        return self._change(power_w, voc, (1 - w) * r_ohm[i] + w * r_ohm[i + 1], dt_s)

    def discharge_limit_w(self, soc: float) -> float:
        """Largest terminal power at `soc` [W] (`_max_discharge_w`; without the window's
        bottom, which the rules' EV threshold keeps away from)."""
        i, w = self._cell(soc)
        voc = (1 - w) * self.voc_v[i] + w * self.voc_v[i + 1]
        return self._max_discharge_w(voc, (1 - w) * self.r_dis_ohm[i] + w * self.r_dis_ohm[i + 1])

    def _max_discharge_w(self, voc: float, r: float) -> float:
        """Largest terminal power at `voc` and `r` [W]: the current limit, the minimum
        voltage and the matched load (`BatteryPack.max_discharge_power_w`'s expressions)."""
        current = max(min(self.max_discharge_a, (voc - self.min_voltage_v) / r, voc / (2 * r)), 0.0)
        return voc * current - r * current**2

    def limited_soc_change(self, power_w: float, soc: float, dt_s: float) -> float:
        """`soc_change` of `power_w` clipped to ``[max_charge_power_in_window_w(soc, dt),
        max_discharge_power_in_window_w(soc, dt)]`` (`BatteryPack`'s expressions on this
        table's Voc and R; the window's top and bottom as the SOC change they leave: no
        change past them, none at all from outside the window): the power the limits leave a
        step, which `limits.enforce_battery_limits` then gives the chosen point, so that
        the rules steer by the SOC the pack will have."""
        # `_cell`, inlined: this runs once per step and rule run.
        grid = self.soc_grid
        i = min(max(bisect.bisect_right(grid, soc) - 1, 0), len(grid) - 2)
        w = min(max((soc - grid[i]) / (grid[i + 1] - grid[i]), 0.0), 1.0)
        voc = (1 - w) * self.voc_v[i] + w * self.voc_v[i + 1]
        if power_w >= 0.0:
            r = (1 - w) * self.r_dis_ohm[i] + w * self.r_dis_ohm[i + 1]
            power_w = min(power_w, self._max_discharge_w(voc, r))
            return max(self._change(power_w, voc, r, dt_s), min(self.soc_min_frac - soc, 0.0))
        else:
            r = (1 - w) * self.r_chg_ohm[i] + w * self.r_chg_ohm[i + 1]
            current = max(min(self.max_charge_a, (self.max_voltage_v - voc) / r), 0.0)
            power_w = max(power_w, -(voc * current + r * current**2))
            return min(self._change(power_w, voc, r, dt_s), max(self.soc_max_frac - soc, 0.0))

    def _change(self, power_w: float, voc: float, r: float, dt_s: float) -> float:
        """SOC change of one step at terminal power `power_w` (R-int current, beyond the
        matched load the current at maximum power, coulomb counting)."""
        disc = voc * voc - 4.0 * r * power_w
        if disc >= 0.0:
            current = 2.0 * power_w / (voc + math.sqrt(max(disc, 0.0)))
        else:
            current = voc / (2.0 * r)
        moved = self.coulombic_frac * current if current < 0.0 else current
        return -moved * dt_s / self.capacity_c
