"""Max-effort acceleration: ``m_e dv/dt = F_max(v) − F_resist(v)`` integrated forward.

The forces come from `hevsize.performance.forces.gear_table`, tabulated once per run on a
fine speed grid (the right-hand side is then an interpolation, so `solve_ivp` costs
microseconds per step). The gear schedule is the force-optimal gear at each speed made
non-decreasing (a max-effort run never shifts down); each upshift interrupts the engine
path (engine and P2, which sit on the gearbox input) for the shift time, during which
only the e-axles push. See ``docs/performance.md``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from hevsize.performance.forces import ForceConditions, GearTable, gear_table
from hevsize.roadload import FloatArray
from hevsize.vehicle import Vehicle

#: Spacing of the speed grid on which the forces are tabulated [m/s]: 0.1 km/h, from 0
#: to 1 m/s past the run's final speed. A fixed spacing, so that runs to different final
#: speeds share their nodes and agree where they overlap (1201 points over each run's own
#: range gave the 0-100 km/h time of a run to 120 km/h 1.2e-4 away from that of a run to
#: 100 km/h: the report's two tables disagreed, a review found).
GRID_STEP_M_PER_S: float = 0.1 / 3.6
#: Acceleration below which the vehicle counts as stalled (top speed reached) [m/s²].
STALL_ACCEL_M_PER_S2: float = 1e-3
_MAX_STEP_S: float = 0.05


@dataclass(frozen=True)
class AccelerationRun:
    """Speed-time history of a max-effort run.

    Attributes
    ----------
    time_s, speed_m_per_s
        The trajectory [s], [m/s].
    gear
        Engine-path gear per sample (0 during a shift or without a gearbox path).
    crossing_time_s
        Time at which each requested speed [m/s] was first reached [s] (``inf`` if never).
    shift_speeds_m_per_s
        Speeds at which upshifts start [m/s].
    """

    time_s: FloatArray
    speed_m_per_s: FloatArray
    gear: NDArray[np.intp]
    crossing_time_s: dict[float, float]
    shift_speeds_m_per_s: tuple[float, ...]

    def time_between_s(self, low_m_per_s: float, high_m_per_s: float) -> float:
        """Time from first reaching `low` to first reaching `high` [s]."""
        return self.crossing_time_s[high_m_per_s] - self.crossing_time_s[low_m_per_s]


def _schedule(table: GearTable, start: int) -> NDArray[np.intp]:
    """Non-decreasing gear index per grid speed from the force-optimal gear."""
    best = table.best_gear_index()
    best[:start] = best[start]
    return np.maximum.accumulate(best)


def _integrate(
    rhs: Callable[[float], float],
    t0: float,
    v0: float,
    t_end: float,
    stop_speed: float | None,
    targets: Sequence[float],
) -> tuple[FloatArray, FloatArray, dict[float, float], bool]:
    """Integrate ``dv/dt = rhs(v)``; stop at `stop_speed`, on stall or at `t_end`."""
    events: list[Callable[[float, FloatArray], float]] = []
    for target in targets:
        events.append(_event(_offset(target), terminal=False))
    events.append(_event(_stall(rhs), terminal=True, direction=-1.0))
    if stop_speed is not None:
        events.append(_event(_offset(stop_speed), terminal=True))
    sol = solve_ivp(
        lambda _t, y: [rhs(float(y[0]))],
        (t0, t_end),
        [v0],
        events=events,
        max_step=_MAX_STEP_S,
        rtol=1e-8,
        atol=1e-9,
    )
    crossings = {
        target: float(times[0])
        for target, times in zip(targets, sol.t_events[: len(targets)], strict=True)
        if times.size
    }
    stalled = bool(sol.t_events[len(targets)].size)
    return np.asarray(sol.t), np.asarray(sol.y[0]), crossings, stalled


def _offset(speed: float) -> Callable[[float], float]:
    def crossing(v: float) -> float:
        return v - speed

    return crossing


def _stall(rhs: Callable[[float], float]) -> Callable[[float], float]:
    def margin(v: float) -> float:
        return rhs(v) - STALL_ACCEL_M_PER_S2

    return margin


def _interpolated(grid: FloatArray, values: FloatArray) -> Callable[[float], float]:
    def rhs(v: float) -> float:
        return float(np.interp(v, grid, values))

    return rhs


def _event(
    fn: Callable[[float], float], *, terminal: bool, direction: float = 1.0
) -> Callable[[float, FloatArray], float]:
    def event(_t: float, y: FloatArray) -> float:
        return fn(float(y[0]))

    event.terminal = terminal  # type: ignore[attr-defined]
    event.direction = direction  # type: ignore[attr-defined]
    return event


def accelerate(
    vehicle: Vehicle,
    conditions: ForceConditions,
    *,
    final_speed_m_per_s: float,
    initial_speed_m_per_s: float = 0.0,
    targets_m_per_s: Sequence[float] = (),
    shift_time_s: float | None = None,
    max_time_s: float = 120.0,
) -> AccelerationRun:
    """Max-effort acceleration from `initial_speed` to `final_speed`.

    Parameters
    ----------
    vehicle
        The vehicle.
    conditions
        Sources, SOC, grade and mass (`ForceConditions`).
    final_speed_m_per_s, initial_speed_m_per_s
        End and start speeds [m/s]; the run starts in the best gear at the start speed.
    targets_m_per_s
        Speeds whose first crossing time is recorded [m/s].
    shift_time_s
        Torque interruption per upshift [s]; None: ``vehicle.gearbox.shift_time_s``.
    max_time_s
        Time limit [s].
    """
    if shift_time_s is None:
        shift_time_s = vehicle.gearbox.shift_time_s if vehicle.gearbox is not None else 0.0
    nodes = math.ceil((final_speed_m_per_s + 1.0) / GRID_STEP_M_PER_S)
    grid = np.arange(nodes + 1, dtype=np.float64) * GRID_STEP_M_PER_S
    table = gear_table(vehicle, grid, conditions)
    shifting = gear_table(vehicle, grid, dataclasses.replace(conditions, engine_path=False))
    accel, accel_shift = table.accel_m_per_s2, shifting.accel_m_per_s2[:, 0]
    start = int(np.searchsorted(grid, initial_speed_m_per_s))
    schedule = _schedule(table, min(start, grid.size - 1))
    change = np.flatnonzero(np.diff(schedule) > 0) + 1
    shift_speeds = [float(0.5 * (grid[i - 1] + grid[i])) for i in change]
    shift_speeds = [v for v in shift_speeds if v > initial_speed_m_per_s]
    gears = [int(schedule[min(start, grid.size - 1)])] + [int(schedule[i]) for i in change]
    gears = gears[-len(shift_speeds) - 1 :]
    targets = sorted(set(targets_m_per_s) | {final_speed_m_per_s})
    times, speeds, gear_log = [np.array([0.0])], [np.array([initial_speed_m_per_s])], [[0]]
    crossings: dict[float, float] = {}
    t, v = 0.0, initial_speed_m_per_s
    for k, gear in enumerate(gears):
        column = np.asarray(accel[:, gear], dtype=float)
        stop = shift_speeds[k] if k < len(shift_speeds) else final_speed_m_per_s
        pending = [x for x in targets if x not in crossings]
        seg_t, seg_v, found, stalled = _integrate(
            _interpolated(grid, column), t, v, max_time_s, stop, pending
        )
        crossings.update(found)
        times.append(seg_t[1:])
        speeds.append(seg_v[1:])
        gear_label = gear + 1 if table.has_gears else 0
        gear_log.append([gear_label] * (seg_t.size - 1))
        t, v = float(seg_t[-1]), float(seg_v[-1])
        if stalled or t >= max_time_s or k == len(gears) - 1 or shift_time_s <= 0.0:
            if stalled or t >= max_time_s or k == len(gears) - 1:
                break
            continue
        pending = [x for x in targets if x not in crossings]
        seg_t, seg_v, found, _ = _integrate(
            _interpolated(grid, accel_shift),
            t,
            v,
            t + shift_time_s,
            None,
            pending,
        )
        crossings.update(found)
        times.append(seg_t[1:])
        speeds.append(seg_v[1:])
        gear_log.append([0] * (seg_t.size - 1))
        t, v = float(seg_t[-1]), float(seg_v[-1])
    return AccelerationRun(
        time_s=np.concatenate(times),
        speed_m_per_s=np.concatenate(speeds),
        gear=np.asarray([g for seg in gear_log for g in seg], dtype=np.intp),
        crossing_time_s={x: crossings.get(x, math.inf) for x in targets},
        shift_speeds_m_per_s=tuple(shift_speeds),
    )
