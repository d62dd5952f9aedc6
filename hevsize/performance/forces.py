"""Maximum wheel force of a `Vehicle`: every source at its limit, best gear, traction.

For each vehicle speed the module enumerates the gears of the engine path and, per gear,

1. the **engine path** (engine WOT + P2 machine on the gearbox input) through the gear,
   with a clutch-slip launch below the launch speed;
2. the **e-axles** (front and/or rear machine through its reduction);
3. the **battery limit**: the electrical power of all machines together may not exceed
   the pack's maximum discharge power at `soc_frac` less the electrical auxiliaries (plus,
   for a series hybrid, the generator output); above it every machine torque is scaled
   by one common factor (a bracketing root search, `_battery_scale`);
4. the **traction limit** of each axle with dynamic weight transfer (a coupled relation
   solved for the total force by a bracketing root search, `_traction_limited`);
5. the **allocation to the grip** (`_allocated`): on an axle whose tyres cannot pass what
   its sources give, the machines are cut to the torque the grip passes (the engine
   first) before the battery limit is applied, so no battery power goes into a slipping
   axle while the other axle is cut for want of it;

and keeps the gear of the largest force (ties to the lowest gear). Steps 1-3 are in
`hevsize.performance.sources`, 4-5 in `hevsize.performance.grip`. See
``docs/performance.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hevsize.performance.grip import _allocated, _Problem
from hevsize.performance.sources import (
    ONSET_SPEED_M_PER_S,
    BoolArray,
    ForceConditions,
    IntArray,
    _available_axle_forces,
    _electric_axles,
    _gearbox_path,
    _sources,
    _wheel_force,
    default_launch_speed_rad_per_s,
    electric_power_available_w,
    generator_output_w,
    machine_torque_n_m,
    resistance_n,
    vehicle_mass_kg,
)
from hevsize.roadload import FloatArray
from hevsize.vehicle import Vehicle

__all__ = [
    "DIAGRAM_GRADES_FRAC",
    "ONSET_SPEED_M_PER_S",
    "ForceConditions",
    "GearTable",
    "TractiveEffortCurves",
    "WheelForce",
    "default_launch_speed_rad_per_s",
    "electric_power_available_w",
    "gear_table",
    "generator_output_w",
    "machine_torque_n_m",
    "max_wheel_force_n",
    "resistance_n",
    "tractive_effort_curves",
    "vehicle_mass_kg",
    "wheel_force",
]


@dataclass(frozen=True)
class WheelForce:
    """Max-effort operating point per speed (arrays of the speed's shape).

    Attributes
    ----------
    speed_m_per_s
        Vehicle speed [m/s].
    force_n, front_force_n, rear_force_n
        Tractive force at the contact patches after traction limits [N], total and per axle.
    front_available_n, rear_available_n
        Force the sources give before the traction limit [N], as allocated: where an
        axle's sources exceed its grip their machines are cut to it (`_allocated`).
    resistance_n
        Road load (rolling + aero + grade) at the speed [N].
    effective_mass_kg
        Vehicle mass + glider rotating mass + reflected powertrain inertia [kg].
    accel_m_per_s2
        ``(force − resistance)/effective_mass`` [m/s²].
    gear
        Gear of the engine path (0 when none is used).
    electric_power_w
        Electrical power drawn by the machines [W].
    battery_limited, traction_limited
        Whether the battery power or a tyre limit binds.
    """

    speed_m_per_s: FloatArray
    force_n: FloatArray
    front_force_n: FloatArray
    rear_force_n: FloatArray
    front_available_n: FloatArray
    rear_available_n: FloatArray
    resistance_n: FloatArray
    effective_mass_kg: FloatArray
    accel_m_per_s2: FloatArray
    gear: IntArray
    electric_power_w: FloatArray
    battery_limited: BoolArray
    traction_limited: BoolArray


def max_wheel_force_n(
    vehicle: Vehicle,
    speed_m_per_s: ArrayLike,
    *,
    soc_frac: float,
    include_engine: bool = True,
    include_electric: bool = True,
    **conditions: object,
) -> WheelForce:
    """Maximum tractive force at each speed, every source at its limit [N].

    Parameters
    ----------
    vehicle
        The vehicle.
    speed_m_per_s
        Vehicle speeds [m/s], any shape (evaluated flat, returned in this shape).
    soc_frac
        Battery SOC for the discharge power limit [-].
    include_engine, include_electric
        Which sources may push.
    **conditions
        Further fields of `ForceConditions` (``grade_frac``, ``loaded``, ``continuous``,
        ``engine_path``, ``electric_power_limit_w``, ``launch_speed_rad_per_s``,
        ``powertrain_inertia``).

    Returns
    -------
    WheelForce
        Forces, chosen gear, acceleration and the binding limits.
    """
    cond = ForceConditions(
        soc_frac=soc_frac,
        include_engine=include_engine,
        include_electric=include_electric,
        **conditions,  # type: ignore[arg-type]
    )
    return wheel_force(vehicle, speed_m_per_s, cond)


@dataclass(frozen=True)
class GearTable:
    """Max-effort quantities per (speed, gear) before the gear choice, shape ``(n, G)``.

    ``G`` is the number of gears of the engine path (1 when there is none).
    """

    speed_m_per_s: FloatArray
    front_n: FloatArray
    rear_n: FloatArray
    front_available_n: FloatArray
    rear_available_n: FloatArray
    resistance_n: FloatArray
    effective_mass_kg: FloatArray
    electric_power_w: FloatArray
    battery_scale: FloatArray
    traction_limited: BoolArray
    has_gears: bool

    @property
    def force_n(self) -> FloatArray:
        """Traction-limited total force [N]."""
        return np.asarray(self.front_n + self.rear_n, dtype=float)

    @property
    def accel_m_per_s2(self) -> FloatArray:
        """``(F − R)/m_e`` [m/s²]."""
        return np.asarray((self.force_n - self.resistance_n) / self.effective_mass_kg)

    def best_gear_index(self) -> IntArray:
        """Column of the largest force per speed; ties go to the lowest gear."""
        force = self.force_n
        top = np.max(force, axis=1, keepdims=True)
        return np.asarray(np.argmax(force >= top * (1.0 - 1e-9), axis=1), dtype=np.intp)


def gear_table(vehicle: Vehicle, speed_m_per_s: ArrayLike, cond: ForceConditions) -> GearTable:
    """Evaluate every source in every gear at the (flattened) speeds (a grade per speed
    flattened with them)."""
    if np.ndim(cond.grade_frac) > 0:
        grade = np.broadcast_to(np.asarray(cond.grade_frac, dtype=float), np.shape(speed_m_per_s))
        cond = dataclasses.replace(cond, grade_frac=grade.reshape(-1))
    speed = np.maximum(np.asarray(speed_m_per_s, dtype=float).reshape(-1), 0.0)
    src = _sources(vehicle, speed / vehicle.glider.tyre_radius_m, cond)
    rolling, aero, grade = (x[:, None] for x in resistance_n(vehicle, speed, cond))
    mass = vehicle_mass_kg(vehicle, cond.loaded)
    effective = mass + vehicle.glider.rotating_mass_kg + src.rotating_mass
    # The wheels' rotating mass in equal halves per axle (four alike wheels).
    wheels = 0.5 * vehicle.glider.rotating_mass_kg
    rotating_axle = (
        wheels + src.rotating_front,
        wheels + src.rotating_mass - src.rotating_front,
    )
    available = electric_power_available_w(vehicle, cond)
    problem = _Problem(vehicle, available, (rolling, aero, grade), effective, cond, rotating_axle)
    alloc = _allocated(problem, src)
    shape = alloc.front.shape
    return GearTable(
        speed_m_per_s=speed,
        front_n=alloc.front,
        rear_n=alloc.rear,
        front_available_n=alloc.front_available,
        rear_available_n=alloc.rear_available,
        resistance_n=np.broadcast_to(rolling + aero + grade, shape),
        effective_mass_kg=np.broadcast_to(effective, shape),
        electric_power_w=np.broadcast_to(alloc.electric_power, shape),
        battery_scale=np.broadcast_to(alloc.battery_scale, shape),
        traction_limited=np.broadcast_to(alloc.traction_limited, shape),
        has_gears=_gearbox_path(vehicle, cond),
    )


def wheel_force(vehicle: Vehicle, speed_m_per_s: ArrayLike, cond: ForceConditions) -> WheelForce:
    """`max_wheel_force_n` with the conditions as one `ForceConditions` object."""
    shape = np.shape(speed_m_per_s)
    table = gear_table(vehicle, speed_m_per_s, cond)
    best = table.best_gear_index()
    rows = np.arange(best.size)

    def pick(array: FloatArray) -> FloatArray:
        return np.asarray(array[rows, best].reshape(shape), dtype=float)

    force = pick(table.force_n)
    gear = (best + 1 if table.has_gears else np.zeros_like(best)).reshape(shape)
    return WheelForce(
        speed_m_per_s=table.speed_m_per_s.reshape(shape),
        force_n=force,
        front_force_n=pick(table.front_n),
        rear_force_n=pick(table.rear_n),
        front_available_n=pick(table.front_available_n),
        rear_available_n=pick(table.rear_available_n),
        resistance_n=pick(table.resistance_n),
        effective_mass_kg=pick(table.effective_mass_kg),
        accel_m_per_s2=pick(table.accel_m_per_s2),
        gear=np.asarray(gear, dtype=np.intp),
        electric_power_w=pick(table.electric_power_w),
        battery_limited=pick(table.battery_scale) < 1.0,
        traction_limited=np.asarray(table.traction_limited[rows, best].reshape(shape)),
    )


#: Grades of the road-load curves of a tractive-effort diagram [-].
DIAGRAM_GRADES_FRAC: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3)


@dataclass(frozen=True)
class TractiveEffortCurves:
    """Curves of a tractive-effort diagram over `speed_m_per_s`.

    Attributes
    ----------
    speed_m_per_s
        Vehicle speeds [m/s], shape ``(n,)``.
    engine_per_gear_n
        Engine WOT force through each gear [N], shape ``(n_gears, n)`` (0 beyond the
        engine's speed range; empty when the engine does not drive the wheels).
    machine_n
        Peak-torque force of each machine alone [N] by position (``"p2"`` through its best
        gear, ``"front"``, ``"rear"`` through their reductions).
    total_n
        `max_wheel_force_n` (all sources, battery and traction limits) [N].
    road_load_n
        Steady road load at the test mass [N] per grade [-] of `DIAGRAM_GRADES_FRAC`.

    The per-source curves are envelopes (no battery or traction limit); ``total_n`` has
    both.
    """

    speed_m_per_s: FloatArray
    engine_per_gear_n: FloatArray
    machine_n: dict[str, FloatArray]
    total_n: FloatArray
    road_load_n: dict[float, FloatArray]


def tractive_effort_curves(
    vehicle: Vehicle, speeds_m_per_s: ArrayLike, *, soc_frac: float
) -> TractiveEffortCurves:
    """Per-gear, per-machine and total wheel force, and road loads at 0-30 % grade."""
    speed = np.maximum(np.asarray(speeds_m_per_s, dtype=float).reshape(-1), 0.0)
    radius = vehicle.glider.tyre_radius_m
    wheel_speed = speed / radius
    engine_only = ForceConditions(soc_frac=soc_frac, include_electric=False)
    src = _sources(vehicle, wheel_speed, engine_only)
    per_gear = np.zeros((0, speed.size))
    if vehicle.architecture.engine_drives_wheels and vehicle.engine is not None:
        front, _ = _available_axle_forces(vehicle, src, np.zeros_like(src.input_speed))
        per_gear = front.T
    electric = _sources(vehicle, wheel_speed, ForceConditions(soc_frac, include_engine=False))
    machines: dict[str, FloatArray] = {}
    gearbox = vehicle.gearbox
    if vehicle.p2_motor is not None and gearbox is not None:
        spin = gearbox.spin_loss_torque_n_m(electric.input_speed)
        force = _wheel_force(
            electric.p2_torque * vehicle.p2_ratio,
            electric.input_speed,
            electric.gear_ratio,
            spin,
            gearbox.efficiency_frac,
            radius,
        )
        machines["p2"] = np.max(force, axis=1)
    for name, axle in _electric_axles(vehicle, ForceConditions(soc_frac)).items():
        red, axle_speed = axle.reduction, electric.axle_speed[name]
        machines[name] = _wheel_force(
            electric.axle_torque[name],
            axle_speed,
            red.ratio,
            red.as_gearbox.spin_loss_torque_n_m(axle_speed),
            red.efficiency_frac,
            radius,
        )[:, 0]
    total = max_wheel_force_n(vehicle, speed, soc_frac=soc_frac).force_n
    road = {
        g: np.sum(resistance_n(vehicle, speed, ForceConditions(soc_frac, grade_frac=g)), axis=0)
        for g in DIAGRAM_GRADES_FRAC
    }
    return TractiveEffortCurves(speed, per_gear, machines, total, road)
