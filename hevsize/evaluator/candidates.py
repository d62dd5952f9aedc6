"""Candidate operating points: the discrete choices a strategy picks from, per step.

Steps fall in three groups, each evaluated as arrays over (steps, candidates):

- **traction** (``F > 0``, ``v > 0``): gear x mode x engine-torque level x axle split, by
  architecture (table in docs/evaluator.md);
- **standstill** (``v = 0``): engine off, or series charging where the engine can drive a
  generator with the wheels decoupled; a conventional engine idles;
- **braking** (``F <= 0``, ``v > 0``): one deterministic point (`braking.braking_block`).

Infeasible candidates stay in the arrays with ``feasible = False``; the strategy masks them
(`INFEASIBLE_COST_W`), except those only over the battery's discharge limit, which cost
their excess as a deficit (`BATTERY_EXCESS_COST_W`) and are scaled down to the limit
afterwards (`hevsize.evaluator.limits`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hevsize.components.battery import BatteryPack
from hevsize.evaluator.axes import AxisBlock, BlockCandidates, BlockFunction
from hevsize.evaluator.battery_path import ReferenceBattery, at_reference
from hevsize.evaluator.blocks import (
    engine_block,
    engine_only_cost_fields,
    ev_block,
    ev_cost_fields,
    parallel_cost_fields,
    series_block,
    standstill_block,
)
from hevsize.evaluator.braking import braking_blocks
from hevsize.evaluator.paths import FloatArray, Powertrain, Steps
from hevsize.evaluator.points import OperatingPoints
from hevsize.vehicle import Architecture

IntArray = NDArray[np.intp]

#: Penalty on undelivered wheel power in a strategy's cost [W per W]: any candidate that
#: meets the demand beats every candidate that does not.
DEFICIT_PENALTY: float = 1.0e3
#: Cost added to an infeasible candidate [W]: chosen only when nothing is feasible.
INFEASIBLE_COST_W: float = 1.0e12
#: Cost added to a candidate over the battery's discharge limit [W], plus `DEFICIT_PENALTY`
#: x the excess: it is then scaled down to the limit (`limits`), so it competes, as the
#: deficit it will have, with feasible candidates that leave more than ~10 kW undelivered.
BATTERY_EXCESS_COST_W: float = 1.0e7


@dataclass(frozen=True)
class CandidateGrid:
    """The continuous choices sampled as candidates (all dimensionless shares).

    Attributes
    ----------
    front_share_frac
        Shares of the wheel force on the front axle (AWD split) [-].
    engine_torque_frac
        Engine brake torque levels in parallel mode, as shares of WOT at its speed [-].
    through_road_front_share_frac
        Extra front shares above 1 for P4 through-the-road charging (rear generates) [-].
    """

    front_share_frac: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)
    engine_torque_frac: tuple[float, ...] = (0.15, 0.3, 0.45, 0.6, 0.75, 0.9, 1.0)
    through_road_front_share_frac: tuple[float, ...] = (1.2, 1.5)


@dataclass(frozen=True)
class CandidateSet:
    """Candidates of one group of steps with what a strategy's cost needs.

    Attributes
    ----------
    index
        Step indices of the group, shape ``(k,)``.
    points
        The candidates: cost fields of shape ``(k, C)``; ``points.take(choice)`` gives
        every field of the chosen ones (`hevsize.evaluator.axes.BlockCandidates`).
    fuel_power_w
        ``m_f LHV`` [W].
    battery
        Chemical power and SOC-moving current at the reference SOC; feasibility there too,
        except for braking (at the SOC of the window's loosest charge limit, `make_set`).
    penalty_w
        `DEFICIT_PENALTY` x undelivered power + `INFEASIBLE_COST_W` where infeasible, or
        `DEFICIT_PENALTY` x (undelivered + excess battery power) + `BATTERY_EXCESS_COST_W`
        where only over the discharge limit [W].
    dt_s
        Step durations, shape ``(k, 1)`` [s].
    """

    index: IntArray
    points: BlockCandidates
    fuel_power_w: FloatArray
    battery: ReferenceBattery
    penalty_w: FloatArray
    dt_s: FloatArray


def _p2_ev(shares: tuple[float, ...], gears: np.ndarray) -> list[AxisBlock]:
    """EV candidates with a P2: share 0 in neutral, each positive share in every gear."""
    positive = np.asarray([x for x in shares if x > 0.0])
    blocks = [AxisBlock(_ev_in(0), (np.zeros(1),))] if 0.0 in shares else []
    return [*blocks, AxisBlock(ev_block, (positive, gears), ev_cost_fields, gear_axis=1)]


def _ev_in(gear: int) -> BlockFunction:
    def block(pt: Powertrain, s: Steps, share: np.ndarray) -> OperatingPoints:
        return ev_block(pt, s, share, gear)

    return block


def _engine_only(pt: Powertrain, s: Steps, share: np.ndarray, gear: np.ndarray) -> OperatingPoints:
    return engine_block(pt, s, share, gear, 1.0, engine_only=True)


def _parallel(
    pt: Powertrain, s: Steps, share: np.ndarray, gear: np.ndarray, frac: np.ndarray
) -> OperatingPoints:
    return engine_block(pt, s, share, gear, frac, engine_only=False)


def _series_front(share: float) -> BlockFunction:
    def block(pt: Powertrain, s: Steps, point: np.ndarray) -> OperatingPoints:
        return series_block(pt, s, share, point)

    return block


def _conventional(pt: Powertrain, s: Steps, gear: np.ndarray) -> OperatingPoints:
    return engine_block(pt, s, 1.0, gear, 1.0, engine_only=True)


def _conventional_cost(
    pt: Powertrain, s: Steps, gear: np.ndarray, memo: dict[object, Any]
) -> dict[str, Any]:
    return engine_only_cost_fields(pt, s, np.ones((1, 1)), gear, memo)


def traction_blocks(pt: Powertrain, grid: CandidateGrid) -> list[AxisBlock]:
    """All traction candidates of the architecture, as blocks over their control axes."""
    arch, veh = pt.arch, pt.vehicle
    gears = pt.gearbox.gear_numbers if veh.gearbox is not None else np.zeros(1, np.intp)
    both = (0.0, 0.5, 1.0) if arch is Architecture.bev else grid.front_share_frac
    if arch is Architecture.conventional:
        return [AxisBlock(_conventional, (gears,), _conventional_cost, gear_axis=0)]
    points = np.arange(pt.series_operating_points[0].size)
    if arch in (Architecture.bev, Architecture.series):
        shares = (
            both if veh.front_axle and veh.rear_axle else ((1.0,) if veh.front_axle else (0.0,))
        )
        ev = AxisBlock(_ev_in(0), (np.asarray(shares, dtype=float),))
        if arch is Architecture.bev:
            return [ev]
        return [ev, AxisBlock(series_block, (np.asarray(shares, dtype=float), points))]
    if arch is Architecture.p4:
        share = np.asarray((*grid.front_share_frac[1:], *grid.through_road_front_share_frac))
        return [
            AxisBlock(_ev_in(0), (np.zeros(1),)),
            AxisBlock(_engine_only, (share, gears), engine_only_cost_fields, gear_axis=1),
        ]
    shares = grid.front_share_frac if arch is Architecture.p2_p4 else (1.0,)
    coupled = np.asarray(shares[1:] if shares[0] == 0.0 else shares, dtype=float)
    blocks = [
        *_p2_ev(shares, gears),
        AxisBlock(_engine_only, (coupled, gears), engine_only_cost_fields, gear_axis=1),
        AxisBlock(
            _parallel,
            (coupled, gears, np.asarray(grid.engine_torque_frac)),
            parallel_cost_fields if veh.p2_motor is not None else None,
            gear_axis=1,
        ),
    ]
    if arch is Architecture.p2_p4:
        blocks.append(AxisBlock(_series_front(0.0), (points,)))
    return blocks


def _standstill(pt: Powertrain, s: Steps, idle: np.ndarray) -> OperatingPoints:
    return standstill_block(pt, s, idle)


def standstill_blocks(pt: Powertrain, idle: bool = False) -> list[AxisBlock]:
    """Standstill candidates: engine off (idling for a conventional), series charging, and
    with `idle` a hybrid's engine idling (for `hevsize.evaluator.dwell`; last, so that
    the other candidates keep their indices)."""
    conventional = pt.arch is Architecture.conventional
    blocks = [AxisBlock(_standstill, (np.array([conventional]),))]
    if pt.generator is not None and pt.arch is not Architecture.conventional:
        points = np.arange(pt.series_operating_points[0].size)
        blocks.append(AxisBlock(_series_front(0.0), (points,)))
    if idle and not conventional and pt.vehicle.engine is not None:
        blocks.append(AxisBlock(_standstill, (np.array([True]),)))
    return blocks


def make_set(
    pt: Powertrain,
    index: IntArray,
    s: Steps,
    points: BlockCandidates,
    soc_ref: float,
    soc_feasible: float | None = None,
) -> CandidateSet:
    """Attach the cost ingredients to a group's candidates (`s` flat, `points` (k, C)).

    The battery's feasibility is judged at `soc_feasible` where given (braking: the SOC of
    the loosest charge limit, see `candidate_sets`), else at `soc_ref`."""
    pack: BatteryPack | None = pt.vehicle.battery
    lhv = pt.vehicle.fuel.lhv_j_per_kg
    power = np.asarray(points["battery_power_w"])
    battery = at_reference(pack, power, soc_ref)
    components = np.asarray(points["feasible"])
    if soc_feasible is not None and pack is not None:
        battery = replace(battery, feasible=at_reference(pack, power, soc_feasible).feasible)
    feasible = components & battery.feasible
    points = points.with_feasible(feasible)
    deficit_w = np.asarray(points["deficit_force_n"]) * s.speed_m_per_s[:, np.newaxis]
    penalty = DEFICIT_PENALTY * deficit_w + np.where(feasible, 0.0, INFEASIBLE_COST_W)
    if pack is not None and not np.all(feasible == components):
        # Over the discharge limit only: scaled down afterwards, costed as that deficit.
        excess = power - float(pack.max_discharge_power_w(soc_ref))
        scalable = components & ~battery.feasible & (excess > 0.0)
        penalty = np.where(
            scalable,
            DEFICIT_PENALTY * (deficit_w + excess) + BATTERY_EXCESS_COST_W,
            penalty,
        )
    return CandidateSet(
        index,
        points,
        np.asarray(points["fuel_rate_g_per_s"]) * 1e-3 * lhv,
        battery,
        penalty,
        s.dt_s[:, np.newaxis],
    )


def step_groups(steps: Steps) -> tuple[IntArray, IntArray, IntArray]:
    """Indices of the traction, standstill and braking steps."""
    moving = steps.speed_m_per_s > 0.0
    traction = np.flatnonzero(moving & (steps.force_n > 0.0))
    standstill = np.flatnonzero(~moving)
    braking = np.flatnonzero(moving & (steps.force_n <= 0.0))
    return traction, standstill, braking


def candidate_sets(
    pt: Powertrain,
    steps: Steps,
    grid: CandidateGrid,
    soc_ref: float,
    *,
    engine_idle_braking: bool | None = None,
    idle_candidates: bool = False,
) -> list[CandidateSet]:
    """The three candidate groups of a cycle (empty groups left out). With
    `idle_candidates`, a hybrid's standstill and braking steps also get a candidate with
    the engine idling decoupled, for the minimum on-times of `hevsize.evaluator.dwell`."""
    traction, standstill, braking = step_groups(steps)
    sets = []
    if traction.size:
        s = steps.subset(traction, column=False)
        points = BlockCandidates.build(pt, s, traction_blocks(pt, grid))
        sets.append(make_set(pt, traction, s, points, soc_ref))
    if standstill.size:
        s = steps.subset(standstill, column=False)
        points = BlockCandidates.build(pt, s, standstill_blocks(pt, idle_candidates))
        sets.append(make_set(pt, standstill, s, points, soc_ref))
    if braking.size:
        conventional = pt.arch is Architecture.conventional
        idle = conventional if engine_idle_braking is None else engine_idle_braking
        soc_loose, limit = regen_charge_limit(pt.vehicle.battery)
        s = steps.subset(braking, column=False)
        both = idle_candidates and not idle and pt.vehicle.engine is not None
        states = (idle, True) if both else (idle,)
        points = BlockCandidates.single(pt, s, *braking_blocks(pt, s, limit, *states))
        sets.append(make_set(pt, braking, s, points, soc_ref, soc_loose))
    return sets


def regen_charge_limit(pack: BatteryPack | None) -> tuple[float | None, float]:
    """(SOC, charge power limit [W, <= 0]) the braking points are built with: the loosest
    of the SOC window (`BatteryPack.loosest_charge_limit`); (None, 0) without a battery.

    Braking has no choice to make, so it regenerates as much as the pack could take at
    any SOC of its window, and `hevsize.evaluator.limits` cuts each step back to the
    limit at its actual SOC. (At the reference SOC instead, a 48 V pack whose actual SOC
    ran below it lost up to ~6 % of the braking energy to the friction brakes.)
    """
    if pack is None:
        return None, 0.0
    return pack.loosest_charge_limit
