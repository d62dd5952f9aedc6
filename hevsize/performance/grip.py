"""The tyres' grip at a max-effort point, and the allocation of the sources to it.

The traction limit of each axle with dynamic weight transfer, coupled through the
acceleration (`_traction_limited`), and the allocation that keeps battery power out of a
slipping axle: where an axle's sources give more than its tyres pass, its machines are
cut to the torque the grip passes (`_trimmed`) before the battery factor
(`_allocated`). See ``docs/performance.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.optimize.elementwise import find_root

from hevsize.performance.sources import (
    BoolArray,
    ForceConditions,
    IntArray,
    _available_axle_forces,
    _battery_scale,
    _electric_power_w,
    _rows,
    _Sources,
    _wheel_force,
    vehicle_mass_kg,
)
from hevsize.roadload import FloatArray
from hevsize.sizing.formulas import axle_normal_loads_n
from hevsize.vehicle import Vehicle


def _traction_limited(
    vehicle: Vehicle,
    front_available: FloatArray,
    rear_available: FloatArray,
    rolling: FloatArray,
    aero: FloatArray,
    grade: FloatArray,
    effective_mass: FloatArray,
    conditions: ForceConditions,
    rotating_axle: tuple[FloatArray, FloatArray],
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Solve ``F = min(F_f,av, μ N_f(F) + m_f a) + min(F_r,av, μ N_r(F) + m_r a)`` for the
    source force F by a bracketing root search on ``[0, F_f,av + F_r,av]``: the front and
    rear forces, and each axle's grip limit ``μ N + m_axle a`` at the solution [N].

    The grip limit bounds the force at the contact patch. A source's force at the wheel
    also spins up the rotating parts upstream of its tyres (engine, gearbox, machines,
    its axle's wheels: ``m_f``, ``m_r`` reflected to the wheel, `rotating_axle`), which
    never passes through the tyre: the source may give ``μ N + m_axle a`` before the tyre
    slips (free-body balance of each axle's rotating parts, Gillespie, *Fundamentals of
    Vehicle Dynamics*, SAE 1992, ch. 2, "Power-limited" and "traction-limited"
    acceleration). Bounding the source force by ``μ N`` instead made a larger engine (its
    inertia grows with power) launch slower at the grip limit: a conventional car went
    from 8.0 s at 200 kW to 14.4 s at 1999 kW.

    ``N`` and ``a = (F − R)/m_e`` depend on F (`axle_normal_loads_n`); the right side has
    slope ``<= (μ m h/L + m_axle)/m_e < 1``, so ``F − g(F)`` is increasing and its root in
    ``[0, F_f,av + F_r,av]`` unique.
    """
    mass = vehicle_mass_kg(vehicle, conditions.loaded)
    rotating_f, rotating_r = rotating_axle
    grade_frac = np.reshape(
        np.broadcast_to(np.asarray(conditions.grade_frac, dtype=float), rolling.shape[:1]),
        rolling.shape,
    )
    shape = np.broadcast_shapes(front_available.shape, rear_available.shape, effective_mass.shape)

    def flat(values: FloatArray) -> FloatArray:
        return np.broadcast_to(values, shape).ravel()

    terms = [
        flat(x) for x in (rolling + grade, aero, effective_mass, grade_frac, rotating_f, rotating_r)
    ]

    def excess(
        total: FloatArray, f_av: FloatArray, r_av: FloatArray, *args: FloatArray
    ) -> FloatArray:
        """Source force less what the tyres pass at it: increasing, its root the answer."""
        grip_f, grip_r = _grips(vehicle, mass, total, *args)
        return total - (np.minimum(f_av, grip_f) + np.minimum(r_av, grip_r))

    f_av, r_av = flat(front_available), flat(rear_available)
    high = f_av + r_av
    args = (f_av, r_av, *terms)
    # The tyres pass all the sources give (no root below it): the whole force; nothing
    # passes even at rest: none.
    at_high = excess(high, *args)
    total = np.where(at_high <= 0.0, high, 0.0)
    inside = np.flatnonzero((at_high > 0.0) & (excess(np.zeros_like(high), *args) < 0.0))
    if inside.size:
        root = find_root(
            excess, (np.zeros(inside.size), high[inside]), args=tuple(a[inside] for a in args)
        )
        # The side of the final bracket the tyres can pass (Chandrupatla, *Adv. Eng.
        # Softw.* 28 (1997) 145-149, via `scipy.optimize.elementwise.find_root`).
        total[inside] = np.where(root.f_x <= 0.0, root.x, root.bracket[0])
    grip_f, grip_r = (g.reshape(shape) for g in _grips(vehicle, mass, total, *terms))
    return (
        np.minimum(front_available, grip_f),
        np.minimum(rear_available, grip_r),
        grip_f,
        grip_r,
    )


def _grips(
    vehicle: Vehicle,
    mass_kg: float,
    total_n: FloatArray,
    resisting_n: FloatArray,
    drag_n: FloatArray,
    effective_mass_kg: FloatArray,
    grade_frac: FloatArray,
    front_rotating_kg: FloatArray,
    rear_rotating_kg: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Each axle's grip limit ``μ N + m_axle a`` [N] at source force `total_n`, with
    ``a = (F − R_roll+grade − D) / m_e`` and the normal loads of `axle_normal_loads_n`
    (weight transfer; a lifted axle passes nothing but what spins its own parts)."""
    accel = (total_n - resisting_n - drag_n) / effective_mass_kg
    normal_f, normal_r = axle_normal_loads_n(
        mass_kg, vehicle.traction, accel_m_per_s2=accel, grade_frac=grade_frac, drag_n=drag_n
    )
    mu = vehicle.traction.tyre_road_friction
    return (
        mu * np.maximum(normal_f, 0.0) + front_rotating_kg * accel,
        mu * np.maximum(normal_r, 0.0) + rear_rotating_kg * accel,
    )


def _trimmed(
    vehicle: Vehicle,
    src: _Sources,
    full: tuple[FloatArray, FloatArray],
    grip_front: FloatArray,
    grip_rear: FloatArray,
) -> _Sources:
    """`src` with each machine's torque cut to what its axle's grip passes [N m]
    (`full`: the front and rear forces of `src` uncut, `_available_axle_forces` at 1).

    On the front axle the engine goes first (it draws no battery power and is never
    cut), then the P2 on the gearbox input, then a front e-axle; on the rear the rear
    e-axle. An axle whose sources give no more than its grip keeps its torques. The
    cut torques give the grip force exactly (the drive-direction input torque of the
    transmission, `Gearbox.input_torque_n_m`, 0 where no force is asked), so the axle still
    transmits its grip while the battery power the slipping torque would have drawn is
    left to the other axle (`_allocated`).
    """
    radius = vehicle.glider.tyre_radius_m
    full_front, full_rear = full
    p2_torque = src.p2_torque
    axle_torque = dict(src.axle_torque)
    front_need = np.maximum(grip_front, 0.0)
    gearbox_force = np.zeros_like(src.input_speed)
    gearbox = vehicle.gearbox
    if gearbox is not None and np.any(src.gear_ratio > 0.0):
        spin = gearbox.spin_loss_torque_n_m(src.input_speed)
        args = (src.input_speed, src.gear_ratio, spin, gearbox.efficiency_frac, radius)
        engine_force = _wheel_force(src.engine_torque, *args)
        gearbox_full = _wheel_force(src.engine_torque + src.p2_torque * vehicle.p2_ratio, *args)
        target = np.clip(front_need, engine_force, gearbox_full)
        grip_in = gearbox.input_torque_n_m(target * radius, src.wheel_speed, gearbox.gear_numbers)
        needed = (np.where(target > 0.0, grip_in, 0.0) - src.engine_torque) / vehicle.p2_ratio
        # Where the engine alone fills the grip the P2 is cut to exactly 0: the inverse
        # leaves ~3e-14 N m there, which would be charged the machine's no-load loss
        # (`_electric_power_w` counts a machine at any torque above 0; review finding:
        # up to 0.5 % of force short of the best split where battery and tyres bind).
        cut = np.where(target <= engine_force, 0.0, np.clip(needed, 0.0, src.p2_torque))
        p2_torque = np.where(full_front > grip_front, cut, src.p2_torque)
        gearbox_force = _wheel_force(src.engine_torque + p2_torque * vehicle.p2_ratio, *args)
    for name, axle in (("front", vehicle.front_axle), ("rear", vehicle.rear_axle)):
        if name not in src.axle_torque or axle is None:
            continue
        if name == "front":
            need, binds = np.maximum(front_need - gearbox_force, 0.0), full_front > grip_front
        else:
            need, binds = np.maximum(grip_rear, 0.0), full_rear > grip_rear
        grip_in = axle.reduction.input_torque_n_m(need * radius, src.wheel_speed)
        needed = np.where(need > 0.0, grip_in, 0.0)
        peak = src.axle_torque[name]
        axle_torque[name] = np.where(binds, np.clip(needed, 0.0, peak), peak)
    return dataclasses.replace(src, p2_torque=p2_torque, axle_torque=axle_torque)


#: Most rounds of `_allocated` after the plain battery factor: trim to the grip of the
#: last solution, battery factor, traction limit. The grip moves with the total force
#: only through the weight transfer (slope <= μ m h / (L m_e) ~ 0.2 per unit of force),
#: so the rounds settle quickly: they stop once no force moves by more than
#: `_ALLOCATION_TOL` (relative). On the shipped P2 + P4 vehicles one round gives the
#: 0-100 km/h time within 1.4 ms of five, two within 0.1 ms.
_ALLOCATION_ROUNDS: int = 4
_ALLOCATION_TOL: float = 1e-6


@dataclass(frozen=True)
class _Allocation:
    """Forces of one allocation of the sources, per (speed, gear) [N], [W], [-]."""

    front: FloatArray
    rear: FloatArray
    front_available: FloatArray
    rear_available: FloatArray
    electric_power: FloatArray
    battery_scale: FloatArray
    traction_limited: BoolArray

    def at(self, rows: IntArray) -> _Allocation:
        """The allocation at the speeds `rows`."""
        return _Allocation(*(getattr(self, f.name)[rows] for f in dataclasses.fields(self)))

    def where(self, take: BoolArray, other: _Allocation) -> _Allocation:
        """This allocation where `take`, `other` elsewhere."""
        fields = dataclasses.fields(self)
        return _Allocation(
            *(np.where(take, getattr(self, f.name), getattr(other, f.name)) for f in fields)
        )


def _allocated(problem: _Problem, src: _Sources) -> _Allocation:
    """The sources' largest traction-limited force within the battery limit.

    First every machine at its torque limit, scaled by one battery factor
    (`_battery_scale`), then the traction limit (`_traction_limited`). Where an axle
    cannot pass what its sources give, that allocation spends battery power on torque
    the tyre cannot use while the factor also cuts the other axle, so
    `_ALLOCATION_ROUNDS` rounds trim the machines to the grip of the last solution
    (`_trimmed`) before the battery factor (`_rounds`). The round of the largest force is
    kept per (speed, gear); at equal force (to 1e-12) the trimmed one, which draws less.
    The result is a feasible allocation (machine envelopes, battery, grip), not proved
    the optimum: one factor still scales both axles where the trimmed torques exceed the
    battery limit. Traction control holding each axle at its grip is the max-effort
    behaviour of Gillespie, *Fundamentals of Vehicle Dynamics*, SAE 1992, ch. 2
    ("traction-limited" acceleration); the allocation under a power limit is this
    module's own.
    """
    vehicle = problem.vehicle
    best, grip_f, grip_r = problem.solve(src)
    full_front, full_rear = _available_axle_forces(vehicle, src, np.ones_like(src.input_speed))
    # Only speeds where some gear's machines give an axle more than its grip: elsewhere
    # the cut changes nothing.
    over_grip = np.any((full_front > grip_f) | (full_rear > grip_r), axis=1)
    if not np.any(over_grip) or not (vehicle.p2_motor is not None or src.axle_torque):
        return best
    limited = np.any(best.battery_scale < 1.0, axis=1)
    merged = {f.name: np.array(getattr(best, f.name)) for f in dataclasses.fields(_Allocation)}
    # Where the battery does not bind, the cut changes no force (with each axle's sources
    # cut to its grip, the traction relation has the same root): only what the machines
    # draw and what the sources give.
    cheap = np.flatnonzero(over_grip & ~limited)
    if cheap.size:
        uncut = (full_front[cheap], full_rear[cheap])
        cut = _trimmed(vehicle, _rows(src, cheap), uncut, grip_f[cheap], grip_r[cheap])
        ones = np.ones_like(cut.input_speed)
        merged["electric_power"][cheap] = _electric_power_w(vehicle, cut, ones)
        front_av, rear_av = _available_axle_forces(vehicle, cut, ones)
        merged["front_available"][cheap], merged["rear_available"][cheap] = front_av, rear_av
    rows = np.flatnonzero(over_grip & limited)
    if rows.size:
        uncut = (full_front[rows], full_rear[rows])
        kept = _rounds(
            problem.at(rows), _rows(src, rows), uncut, best.at(rows), grip_f[rows], grip_r[rows]
        )
        for f in dataclasses.fields(_Allocation):
            merged[f.name][rows] = getattr(kept, f.name)
    return _Allocation(**merged)


def _rounds(
    problem: _Problem,
    src: _Sources,
    full: tuple[FloatArray, FloatArray],
    kept: _Allocation,
    grip_f: FloatArray,
    grip_r: FloatArray,
) -> _Allocation:
    """Up to `_ALLOCATION_ROUNDS` rounds of `_allocated` from `kept` (the one-factor
    allocation) and its grips: cut to the grip of the last round, battery factor,
    traction limit; the largest force per (speed, gear) kept, the rounds stopped once no
    force moves by more than `_ALLOCATION_TOL`. `full`: the uncut forces of `src`, the
    same every round."""
    last = kept.front + kept.rear
    for _ in range(_ALLOCATION_ROUNDS):
        trial, grip_f, grip_r = problem.solve(_trimmed(problem.vehicle, src, full, grip_f, grip_r))
        total, kept_total = trial.front + trial.rear, kept.front + kept.rear
        settled = np.all(np.abs(total - last) <= _ALLOCATION_TOL * np.abs(last))
        last = total
        # At equal force the trimmed round, which draws less.
        kept = trial.where(total >= kept_total - 1e-12 * np.abs(kept_total), kept)
        if settled:
            break
    return kept


@dataclass(frozen=True)
class _Problem:
    """What an allocation is solved against besides the sources, per (speed, gear):
    the battery power the machines may draw [W], the resistances (rolling, aero,
    grade) [N], the effective mass [kg], the conditions and the rotating masses upstream
    of each axle's tyres [kg]."""

    vehicle: Vehicle
    available_w: float
    resistances: tuple[FloatArray, FloatArray, FloatArray]
    effective_mass: FloatArray
    cond: ForceConditions
    rotating_axle: tuple[FloatArray, FloatArray]

    def at(self, rows: IntArray) -> _Problem:
        """The problem at the speeds `rows`."""
        rolling, aero, grade = self.resistances
        return _Problem(
            self.vehicle,
            self.available_w,
            (rolling[rows], aero[rows], grade[rows]),
            self.effective_mass[rows],
            _rows_of_conditions(self.cond, rows, self.effective_mass.shape[0]),
            (self.rotating_axle[0][rows], self.rotating_axle[1][rows]),
        )

    def solve(self, sources: _Sources) -> tuple[_Allocation, FloatArray, FloatArray]:
        """One allocation of `sources`: the battery factor, the traction limit, and each
        axle's grip at the solution [N] (`_allocated`)."""
        vehicle = self.vehicle
        scale, electric = _battery_scale(vehicle, sources, self.available_w)
        front_av, rear_av = _available_axle_forces(vehicle, sources, scale)
        front, rear, grip_f, grip_r = _traction_limited(
            vehicle,
            front_av,
            rear_av,
            *self.resistances,
            self.effective_mass,
            self.cond,
            self.rotating_axle,
        )
        at_grip = ((front >= grip_f * (1.0 - 1e-9)) & (front_av > 0.0)) | (
            (rear >= grip_r * (1.0 - 1e-9)) & (rear_av > 0.0)
        )
        slipping = (front < front_av * (1.0 - 1e-9)) | (rear < rear_av * (1.0 - 1e-9))
        traction = at_grip | slipping
        return (
            _Allocation(front, rear, front_av, rear_av, electric, scale, traction),
            grip_f,
            grip_r,
        )


def _rows_of_conditions(cond: ForceConditions, rows: IntArray, n: int) -> ForceConditions:
    """`cond` at the speeds `rows` of `n` (a grade per speed is taken at those rows)."""
    if np.ndim(cond.grade_frac) == 0:
        return cond
    grade = np.broadcast_to(np.asarray(cond.grade_frac, dtype=float).reshape(-1), (n,))
    return dataclasses.replace(cond, grade_frac=grade[rows])
