"""The traction battery seen by the evaluator: R-int chemical power and the SOC trajectory.

Two uses, one model (`hevsize.components.battery.BatteryPack`, Johnson 2002, eq. 1):

- while a strategy chooses, every candidate's terminal power ``P`` is converted at a fixed
  *reference* SOC (the charge-sustaining target) into the current
  ``I = 2P / (Voc + sqrt(Voc² - 4RP))``, the chemical power ``Voc I`` and the charge drawn
  (coulombic efficiency on charge), so the choice does not depend on the SOC history;
- the chosen terminal powers then go through the true SOC recurrence (forward Euler coulomb
  counting, `BatteryPack.soc_step`) with ``Voc(SOC)`` and ``R(SOC)``. The energy audit uses
  these numbers: chemical ``sum Voc I dt`` = terminal ``sum P dt`` + ohmic ``sum I² R dt``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hevsize.components.battery import _LIMIT_RTOL, AH_TO_C, BatteryPack
from hevsize.evaluator.paths import BoolArray, FloatArray
from hevsize.evaluator.recurrence import soc_recurrence

#: Picard sweeps of the SOC fixed point before falling back to the explicit time loop
#: (`battery_trace`) or to windows of steps (`limited_powers`, `_limited_windows`).
_MAX_SWEEPS = 40
#: Steps per window of `_limited_windows` (the first, and the least when they adapt).
_WINDOW = 32
#: Longest window of an adaptive `_limited_windows` [steps], and the sweeps a window of it
#: gets before the steps it settled are kept and the window halves.
_MAX_WINDOW = 4096
_WINDOW_SWEEPS = 16
#: SOC a charging step may end above the top of the window, or a discharging step below
#: its bottom (rounding) [-].
WINDOW_TOL_FRAC = 1e-9


def within_window(pack: BatteryPack, soc_frac: FloatArray) -> bool:
    """Whether a SOC trace stays in the pack's window, to the rounding margin
    `WINDOW_TOL_FRAC` (`CycleResult.soc_in_window`)."""
    return bool(
        np.min(soc_frac) >= pack.soc_min_frac - WINDOW_TOL_FRAC
        and np.max(soc_frac) <= pack.soc_max_frac + WINDOW_TOL_FRAC
    )


@dataclass(frozen=True)
class ReferenceBattery:
    """Battery quantities of candidate terminal powers at the reference SOC."""

    chemical_power_w: FloatArray
    charge_rate_a: FloatArray
    feasible: BoolArray


def at_reference(
    pack: BatteryPack | None, power_w: FloatArray, soc_frac: float
) -> ReferenceBattery:
    """Chemical power ``Voc I`` [W], SOC-weighted current [A] and feasibility at `soc_frac`.

    ``charge_rate_a`` is the current that moves the SOC: ``I`` on discharge, ``eta_c I`` on
    charge (`BatteryPack.soc_step`). Without a pack everything is zero and feasible only
    where no power is drawn.
    """
    if pack is None:
        zero = np.zeros_like(power_w)
        return ReferenceBattery(zero, zero, np.abs(power_w) <= 1e-9)
    current, feasible = _current_at(pack, power_w, soc_frac)
    chemical = float(pack.voc_v(soc_frac)) * current
    # The current array becomes the charge rate (in place: fresh memory is the cost).
    eta = pack.cell.coulombic_efficiency_frac
    rate = np.multiply(current, eta, out=current, where=current < 0.0)
    return ReferenceBattery(chemical, rate, feasible)


def _by_resistance(
    factor_charge: ArrayLike,
    factor_discharge: ArrayLike,
    values: FloatArray,
    charging: BoolArray,
    out: FloatArray | None = None,
) -> FloatArray:
    """``factor * values`` with the charge factor where `charging`, else the discharge one,
    into `out` if given (the candidate arrays are large: fresh memory is the cost)."""
    out = np.multiply(factor_discharge, values, out=np.empty(values.shape) if out is None else out)
    np.multiply(factor_charge, values, out=out, where=charging)
    return out


def _current_at(
    pack: BatteryPack, power_w: FloatArray, soc_frac: float
) -> tuple[FloatArray, BoolArray]:
    """`BatteryPack.current_a` at one SOC: the same expressions, elementwise, with ``Voc``
    and both resistances evaluated once instead of once per candidate, ``4 R`` and
    ``Voc / (2 R)`` once per resistance, and the temporaries computed in place (so the
    results are bit-identical; the clamp ``max(Voc² - 4RP, 0)`` is skipped when no
    discriminant is negative, where it changes nothing)."""
    power_w = np.asarray(power_w, dtype=float)
    soc = np.asarray(soc_frac, dtype=float)
    voc = pack.voc_v(soc)
    r_chg, r_dis = pack.resistance_ohm(soc, True), pack.resistance_ohm(soc, False)
    charging = np.asarray(power_w < 0.0)
    work = _by_resistance(4.0 * r_chg, 4.0 * r_dis, power_w, charging)
    discriminant = np.subtract(voc**2, work, out=work)
    real = np.greater_equal(discriminant, 0.0, out=np.empty(power_w.shape, dtype=bool))
    all_real = bool(real.all())
    if not all_real:
        np.maximum(discriminant, 0.0, out=work)
    root = np.sqrt(work, out=work)
    current = np.multiply(2.0, power_w, out=np.empty(power_w.shape))
    current /= np.add(voc, root, out=root)
    if not all_real:
        at_max = np.where(charging, voc / (2.0 * r_chg), voc / (2.0 * r_dis))
        np.copyto(current, at_max, where=~real)
    v_t = np.subtract(voc, _by_resistance(r_chg, r_dis, current, charging, out=work), out=work)
    feasible = _within_limits(pack, current, v_t)
    feasible &= real
    return current, feasible


def _within_limits(pack: BatteryPack, current_a: FloatArray, v_t: FloatArray) -> BoolArray:
    """`BatteryPack._within_limits` given the terminal voltage ``v_t = Voc - I R`` [V], in
    place, ``-I <= I_chg`` as the equivalent ``I >= -I_chg``. An infinite current limit
    (a cell without one) fails only for a NaN current, whose ``v_t`` fails the voltage
    limits as well, so its test is left out."""
    cell, tol = pack.cell, 1.0 + _LIMIT_RTOL
    shape = np.shape(v_t)
    v_min, v_max = (
        cell.min_voltage_v * pack.n_series / tol,
        cell.max_voltage_v * pack.n_series * tol,
    )
    feasible = np.greater_equal(v_t, v_min, out=np.empty(shape, dtype=bool))
    test = np.less_equal(v_t, v_max, out=np.empty(shape, dtype=bool))
    feasible &= test
    i_dis = cell.max_discharge_current_a * pack.n_parallel * tol
    if np.isfinite(i_dis):
        feasible &= np.less_equal(current_a, i_dis, out=test)
    i_chg = cell.max_charge_current_a * pack.n_parallel * tol
    if np.isfinite(i_chg):
        feasible &= np.greater_equal(current_a, -i_chg, out=test)
    return feasible


@dataclass(frozen=True)
class BatteryTrace:
    """Battery state per step from the SOC recurrence (arrays of the steps).

    Attributes
    ----------
    soc_frac
        SOC at the start of each step and after the last: ``steps + 1`` values [-].
    current_a
        Pack current [A], + discharge.
    voc_v
        Open-circuit voltage during the step [V].
    terminal_voltage_v
        ``Voc - I R`` [V].
    resistance_ohm
        Internal resistance used [Ω].
    power_w
        Terminal power [W] (the input), + discharge.
    feasible
        Current and voltage limits held at the actual SOC.
    """

    soc_frac: FloatArray
    current_a: FloatArray
    voc_v: FloatArray
    terminal_voltage_v: FloatArray
    resistance_ohm: FloatArray
    power_w: FloatArray
    feasible: BoolArray


def _current(
    power_w: FloatArray, voc_v: FloatArray, r_ohm: FloatArray
) -> tuple[FloatArray, BoolArray]:
    """Pack current [A] of `BatteryPack.current_a` given ``Voc`` [V] and ``R`` [Ω] per step,
    and where ``Voc² >= 4RP``: the same expressions (bit-identical), without the limits."""
    discriminant = voc_v**2 - 4.0 * r_ohm * power_w
    current = 2.0 * power_w / (voc_v + np.sqrt(np.maximum(discriminant, 0.0)))
    real = discriminant >= 0.0
    if real.all():
        return current, real
    return np.where(real, current, voc_v / (2.0 * r_ohm)), real


def _sweep(
    pack: BatteryPack,
    power_w: FloatArray,
    dt_s: FloatArray,
    soc0: float,
    soc_start: FloatArray,
    charging: BoolArray,
) -> FloatArray:
    """One Picard sweep: SOC at the start of each step from currents at `soc_start`
    (`charging`: ``power_w < 0``, the same in every sweep)."""
    current, _ = _current(power_w, pack.voc_v(soc_start), pack.resistance_ohm(soc_start, charging))
    eta = pack.cell.coulombic_efficiency_frac
    moved = np.where(current < 0.0, eta * current, current) * dt_s / (AH_TO_C * pack.capacity_ah)
    return np.concatenate(([soc0], soc0 - np.cumsum(moved)))


def battery_trace(
    pack: BatteryPack, power_w: FloatArray, dt_s: FloatArray, soc0: float
) -> BatteryTrace:
    """Solve the coulomb-counting recurrence ``SOC_{k+1} = SOC_k - I(P_k, SOC_k) dt_k / Q``.

    The recurrence is causal (lower triangular), so its Picard iteration, vectorised over
    time, reaches the exact forward-Euler solution; it stops when a sweep changes no SOC by
    more than 1e-15 (typically 3-5 sweeps). If it does not within `_MAX_SWEEPS`, the
    explicit loop `hevsize.evaluator.recurrence.soc_recurrence` is used.
    """
    soc = np.full(power_w.size + 1, soc0)
    charging = power_w < 0.0
    for _ in range(_MAX_SWEEPS):
        new = _sweep(pack, power_w, dt_s, soc0, soc[:-1], charging)
        done = np.max(np.abs(new - soc)) <= 1e-15
        soc = new
        if done:
            break
    else:
        soc = soc_recurrence(pack, power_w, dt_s, soc0)
    start = soc[:-1]
    # `BatteryPack.current_a` at the solution, with its Voc and R kept for the trace.
    voc, resistance = pack.voc_v(start), pack.resistance_ohm(start, charging)
    current, real = _current(power_w, voc, resistance)
    feasible = real & pack._within_limits(current, voc, resistance)
    # The battery management ends charging at the top of the window and discharge at its
    # bottom (to a 1e-9 SOC rounding margin, as `CycleResult.soc_in_window`).
    feasible &= (current >= 0.0) | (soc[1:] <= pack.soc_max_frac + WINDOW_TOL_FRAC)
    feasible &= (current <= 0.0) | (soc[1:] >= pack.soc_min_frac - WINDOW_TOL_FRAC)
    return BatteryTrace(
        soc, current, voc, voc - current * resistance, resistance, power_w, feasible
    )


def limited_powers(
    pack: BatteryPack,
    power_w: FloatArray,
    dt_s: FloatArray,
    soc0: float,
    rows: NDArray[np.intp] | None = None,
    *,
    side: str = "charge",
    settle: Callable[[NDArray[np.intp], FloatArray], FloatArray] | None = None,
    charge_rows: NDArray[np.intp] | None = None,
    soc_guess: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Terminal powers held within the pack's limits at their own actual SOC, and that SOC
    trace (``steps + 1`` values).

    ``P'_k = clip(P_k, max_charge_power_in_window_w(SOC_k, dt_k),
    max_discharge_power_in_window_w(SOC_k, dt_k))`` with ``SOC`` from ``P'``
    (`battery_trace`'s recurrence): a fixed point, solved by the same causal Picard sweeps
    with the clip inside each sweep; if they do not settle within `_MAX_SWEEPS`, the rest
    of the cycle window by window (`_limited_windows`). With `rows`, only those steps are
    clipped, and only on one `side`:
    ``"charge"`` (braking steps, `hevsize.evaluator.limits`) or ``"discharge"`` (traction
    steps).

    With `settle`, a step whose clip binds takes ``settle(steps, limit)`` instead of the
    limit itself: the power of the point a discrete repair would choose there (at or
    above the charge limit, at or below the discharge limit), so that the SOC the later
    steps see is the one that point leaves them; where it gives NaN (no such point), the
    step takes the limit itself (discharge side). `charge_rows` (with
    ``side="discharge"``) are held to the charge limit in the same fixed point
    (regenerating steps, whose cut depends on the SOC the discharge limits leave them).

    `soc_guess` (``steps + 1`` values from `soc0`), where given, starts the sweeps instead
    of a flat trace: e.g. the trace of the unclipped powers, which the clip changes only
    after the first step it binds. Without `settle` the clip is continuous in the SOC and
    the fixed point is the one the flat start reaches (to the sweeps' 1e-15); with
    `settle` a discrete choice could settle elsewhere, so the guess is for the clip alone.
    """
    if side not in ("charge", "discharge"):
        raise ValueError(f"side must be 'charge' or 'discharge', got {side!r}")

    selected = np.zeros(power_w.size, dtype=bool)
    charged = np.zeros(power_w.size, dtype=bool)
    if charge_rows is not None:
        charged[charge_rows] = True
    if rows is not None:
        selected[rows] = True

    def clip(power: FloatArray, soc: FloatArray, at: slice | None = None) -> FloatArray:
        """`power` clipped at `soc` (the steps `at`, default all)."""
        dt = dt_s if at is None else dt_s[at]
        if rows is None:
            lo = pack.max_charge_power_in_window_w(soc, dt)
            return np.clip(power, lo, pack.max_discharge_power_in_window_w(soc, dt))
        pick = rows if at is None else np.flatnonzero(selected[at])
        offset = 0 if at is None or at.start is None else at.start
        out = power.copy()
        if charge_rows is not None:
            both = np.flatnonzero(charged if at is None else charged[at])
            if both.size:
                lo = pack.max_charge_power_in_window_w(soc[both], dt[both])
                out[both] = np.maximum(power[both], lo)
        if not pick.size:
            return out
        if side == "charge":
            lo = pack.max_charge_power_in_window_w(soc[pick], dt[pick])
            own = power[pick]
            if settle is None:
                out[pick] = np.maximum(own, lo)
                return out
            over = own < lo
            if np.any(over):
                steps = pick[over] + offset
                own[over] = settle(steps, lo[over])
            out[pick] = own
            return out
        limit = pack.max_discharge_power_in_window_w(soc[pick], dt[pick])
        own = power[pick]
        over = own > limit
        if settle is not None and np.any(over):
            steps = pick[over] + offset
            taken = settle(steps, limit[over])
            own[over] = np.where(np.isnan(taken), limit[over], taken)
        else:
            own = np.minimum(own, limit)
        out[pick] = own
        return out

    if soc_guess is not None:
        if settle is not None:
            raise ValueError("soc_guess is for a clip without settle")
        if np.shape(soc_guess) != (power_w.size + 1,) or not np.all(np.isfinite(soc_guess)):
            raise ValueError(f"soc_guess must be {power_w.size + 1} finite SOCs")
    soc = np.full(power_w.size + 1, soc0) if soc_guess is None else np.array(soc_guess)
    soc[0] = soc0
    for _ in range(_MAX_SWEEPS):
        clipped = clip(power_w, soc[:-1])
        new = _sweep(pack, clipped, dt_s, soc0, soc[:-1], clipped < 0.0)
        moved = np.abs(new - soc) > 1e-15
        soc = new
        if not np.any(moved):
            return clip(power_w, soc[:-1]), soc
    # The sweeps are causal: the SOC up to the first step still moving is final.
    first = int(np.argmax(moved))
    return _limited_windows(pack, power_w, dt_s, soc, first, clip, adaptive=settle is None)


def _limited_windows(
    pack: BatteryPack,
    power_w: FloatArray,
    dt_s: FloatArray,
    soc: FloatArray,
    first: int,
    clip: Callable[[FloatArray, FloatArray, slice], FloatArray],
    *,
    adaptive: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """`limited_powers` from step `first` on (`soc` final up to it), over windows of
    `_WINDOW` steps in turn.

    A long run at a limit couples every step to the one before (at the bottom of the
    window each step may draw what the one before left; at the top a repaired point's
    charge depends on the SOC the last one left), and sweeps over the whole rest of the
    cycle then settle a few steps each, their SOC swinging between far too high and far
    too low behind those. The recurrence is causal, so a window's SOC depends only on the
    steps before it: its sweeps, from the SOC it starts at (a flat first guess), settle at
    least one more of its steps each, so at most ``_WINDOW + 1`` sweeps solve it. (The
    explicit time loop this replaces took 0.25 ms a step; a window's sweep costs about as
    much as one step of it, and settles several steps.)

    `adaptive` (a clip without a discrete `settle`, whose fixed point does not depend on
    the path): a window that settles in at most 4 sweeps doubles the next (up to
    `_MAX_WINDOW`: away from the limits a long trace settles in a few sweeps whatever its
    length, and a window's sweep costs mostly its overhead); one that has not settled
    after `_WINDOW_SWEEPS` keeps the steps it settled (causal: those before the first
    step still moving are final, and each sweep settles at least one more), and the next
    window starts there, half as long (at least `_WINDOW`).
    """
    soc = soc.copy()
    n = power_w.size
    a, width = max(first - 1, 0), _WINDOW
    while a < n:
        b = min(a + width, n)
        at = slice(a, b)
        local = np.full(b - a + 1, soc[a])
        # At least 2 sweeps: the first settles the window's first step, the second shows
        # it (with 1, a window could keep only its start and never move on).
        sweeps = (b - a + 1) if not adaptive else min(b - a + 1, max(_WINDOW_SWEEPS, 2))
        settled, done = False, 0
        moving = np.zeros(b - a + 1, dtype=bool)
        while not settled and done < sweeps:
            clipped = clip(power_w[at], local[:-1], at)
            new = _sweep(pack, clipped, dt_s[at], float(soc[a]), local[:-1], clipped < 0.0)
            moving = np.abs(new - local) > 1e-15
            settled, done, local = not np.any(moving), done + 1, new
        if settled or not adaptive:
            soc[a : b + 1] = local
            if adaptive and done <= 4:
                width = min(2 * width, _MAX_WINDOW)
            a = b
            continue
        # Entries before the first one still moving are final (local[0] is soc[a]).
        keep = int(np.argmax(moving))
        soc[a : a + keep] = local[:keep]
        a, width = a + keep - 1, max(width // 2, _WINDOW)
    return clip(power_w, soc[:-1], slice(None)), soc
