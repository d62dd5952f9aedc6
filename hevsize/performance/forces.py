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

and keeps the gear of the largest force (ties to the lowest gear). See
``docs/performance.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize.elementwise import find_root

from hevsize.components.masses import ALTERNATOR_EFFICIENCY_FRAC
from hevsize.components.motor import MotorMap
from hevsize.roadload import FloatArray, aero_force_n, grade_force_n, rolling_force_n
from hevsize.sizing.formulas import axle_normal_loads_n
from hevsize.vehicle import Architecture, ElectricAxle, Vehicle

IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

#: Speed at which the resistances are evaluated at standstill [m/s]: the rolling force at
#: the onset of motion (``sgn v = +1``) instead of the zero of a vehicle held by its brakes.
ONSET_SPEED_M_PER_S: float = 1e-6


@dataclass(frozen=True)
class ForceConditions:
    """Operating conditions of a max-effort evaluation.

    Attributes
    ----------
    soc_frac
        Battery state of charge [-] for its discharge power limit.
    include_engine
        Use the engine (and, in a series hybrid, the generator output).
    include_electric
        Use the electric machines.
    engine_path
        ``False`` during a gear shift: nothing passes the gearbox (engine and P2).
    grade_frac
        Road grade [-] (resistance and weight transfer); a float, or an array of the
        speeds' shape to evaluate one grade per speed (vectorised grade sweeps).
    loaded
        Use the gross mass instead of the test mass.
    continuous
        Machines at their continuous instead of peak torque.
    electric_power_limit_w
        Cap on the machines' total electrical power [W] below the battery limit, or None.
    battery_power_limit_w
        Cap on the battery's terminal power [W] below its own limit, or None (the
        auxiliaries draw on it first; a series hybrid's generator output comes on top).
    launch_speed_rad_per_s
        Engine speed held while the clutch slips [rad/s]; None: `default_launch_speed`.
    powertrain_inertia
        Add the rotating inertia of engine, machines and gearbox reflected to the wheels.
    """

    soc_frac: float
    include_engine: bool = True
    include_electric: bool = True
    engine_path: bool = True
    grade_frac: float | FloatArray = 0.0
    loaded: bool = False
    continuous: bool = False
    electric_power_limit_w: float | None = None
    battery_power_limit_w: float | None = None
    launch_speed_rad_per_s: float | None = None
    powertrain_inertia: bool = True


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


def default_launch_speed_rad_per_s(vehicle: Vehicle) -> float:
    """Engine speed of a max-effort clutch launch [rad/s]: the speed of peak WOT torque.

    Bounded below by the engine's lowest running speed.
    """
    engine = vehicle.engine
    if engine is None:
        return 0.0
    speed = engine.speed_grid_rad_per_s
    torque = engine.max_torque_n_m(speed)
    return max(float(speed[int(np.argmax(torque))]), engine.min_speed_rad_per_s)


def vehicle_mass_kg(vehicle: Vehicle, loaded: bool) -> float:
    """Test mass, or gross mass when `loaded` [kg]."""
    glider = vehicle.glider
    return glider.gross_mass_kg if loaded else glider.mass_kg


def resistance_n(
    vehicle: Vehicle, speed_m_per_s: ArrayLike, conditions: ForceConditions
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rolling (with F1), aero and grade forces [N] at `speed` (onset speed at rest)."""
    glider = vehicle.glider
    mass = vehicle_mass_kg(vehicle, conditions.loaded)
    speed = np.maximum(np.asarray(speed_m_per_s, dtype=float), ONSET_SPEED_M_PER_S)
    grade_frac = np.broadcast_to(np.asarray(conditions.grade_frac, dtype=float), speed.shape)
    rolling = rolling_force_n(mass, glider.crr, grade_frac, speed, glider.f1_n_per_m_per_s)
    aero = aero_force_n(
        speed,
        glider.cd,
        glider.frontal_area_m2,
        glider.air_density_kg_per_m3,
        glider.head_wind_m_per_s,
    )
    return rolling, aero, grade_force_n(mass, grade_frac)


def machine_torque_n_m(
    motor: MotorMap, speed_rad_per_s: FloatArray, continuous: bool
) -> FloatArray:
    """Peak (or continuous) motoring torque, 0 beyond the maximum speed [N m]."""
    envelope = motor.continuous_torque_n_m if continuous else motor.max_torque_n_m
    torque = envelope(speed_rad_per_s)
    return np.where(speed_rad_per_s <= motor.max_speed_rad_per_s, torque, 0.0)


@dataclass(frozen=True)
class _Sources:
    """Per (speed, gear) source torques, speeds and reflected masses."""

    gear_ratio: FloatArray  # (G,) overall ratio of the gearbox path, or (1,) of zeros
    input_speed: FloatArray  # (n, G) gearbox input speed
    engine_torque: FloatArray  # (n, G) at the gearbox input
    p2_speed: FloatArray  # (n, G)
    p2_torque: FloatArray  # (n, G) at the machine shaft
    axle_speed: dict[str, FloatArray]  # (n, 1) per e-axle
    axle_torque: dict[str, FloatArray]  # (n, 1)
    rotating_mass: FloatArray  # (n, G) reflected powertrain inertia [kg]
    rotating_front: FloatArray  # (n, G) its part upstream of the front tyres [kg]


def _gearbox_path(vehicle: Vehicle, conditions: ForceConditions) -> bool:
    return (
        vehicle.gearbox is not None
        and vehicle.architecture.engine_drives_wheels
        and conditions.engine_path
    )


def _sources(vehicle: Vehicle, wheel_speed: FloatArray, conditions: ForceConditions) -> _Sources:
    n = wheel_speed.size
    radius = vehicle.glider.tyre_radius_m
    use_path = _gearbox_path(vehicle, conditions)
    ratio = vehicle.gearbox.total_ratios[1:] if (use_path and vehicle.gearbox) else np.zeros(1)
    input_speed = wheel_speed[:, None] * ratio[None, :]
    engine_torque = np.zeros_like(input_speed)
    rotating = np.zeros_like(input_speed)
    engine = vehicle.engine
    if use_path and engine is not None and conditions.include_engine:
        launch = conditions.launch_speed_rad_per_s
        launch = default_launch_speed_rad_per_s(vehicle) if launch is None else launch
        locked = input_speed >= launch
        engine_speed = np.maximum(input_speed, launch)
        # As in the cycle evaluator: without a traction battery the alternator serves the
        # electrical accessories from the engine shaft.
        alternator = ALTERNATOR_EFFICIENCY_FRAC if vehicle.battery is None else None
        aux = vehicle.aux.engine_torque_n_m(engine_speed, alternator_efficiency_frac=alternator)
        wot = engine.max_torque_n_m(engine_speed) - aux
        engine_torque = np.where(input_speed <= engine.max_speed_rad_per_s, wot, 0.0)
        engine_torque = np.maximum(engine_torque, 0.0)
        rotating = rotating + np.where(locked, engine.inertia_kg_m2, 0.0) * ratio**2
    p2 = vehicle.p2_motor if (use_path and conditions.include_electric) else None
    p2_speed = input_speed * vehicle.p2_ratio
    p2_torque = np.zeros_like(input_speed)
    if p2 is not None:
        p2_torque = machine_torque_n_m(p2, p2_speed, conditions.continuous)
        rotating = rotating + p2.inertia_kg_m2 * (vehicle.p2_ratio * ratio) ** 2
    if use_path and vehicle.gearbox is not None:
        gearbox_inertia = vehicle.gearbox.reflected_inertia_kg_m2(vehicle.gearbox.gear_numbers)
        rotating = rotating + gearbox_inertia * ratio**2
    front_rotating = rotating.copy()  # the gearbox path drives the front wheels
    axle_speed: dict[str, FloatArray] = {}
    axle_torque: dict[str, FloatArray] = {}
    for name, axle in _electric_axles(vehicle, conditions).items():
        speed = axle.reduction.input_speed_rad_per_s(wheel_speed)[:, None]
        axle_speed[name] = speed
        axle_torque[name] = machine_torque_n_m(axle.motor, speed, conditions.continuous)
        inertia = axle.motor.inertia_kg_m2 + axle.reduction.input_inertia_kg_m2
        rotating = rotating + inertia * axle.reduction.ratio**2
        if name == "front":
            front_rotating = front_rotating + inertia * axle.reduction.ratio**2
    scale = 1.0 if conditions.powertrain_inertia else 0.0
    return _Sources(
        gear_ratio=ratio,
        input_speed=input_speed,
        engine_torque=engine_torque,
        p2_speed=p2_speed,
        p2_torque=p2_torque,
        axle_speed=axle_speed,
        axle_torque=axle_torque,
        rotating_mass=scale * rotating / radius**2 + np.zeros((n, ratio.size)),
        rotating_front=scale * front_rotating / radius**2 + np.zeros((n, ratio.size)),
    )


def _electric_axles(vehicle: Vehicle, conditions: ForceConditions) -> dict[str, ElectricAxle]:
    if not conditions.include_electric:
        return {}
    axles = {"front": vehicle.front_axle, "rear": vehicle.rear_axle}
    return {name: axle for name, axle in axles.items() if axle is not None}


def generator_output_w(vehicle: Vehicle, conditions: ForceConditions) -> float:
    """A series hybrid's generator output at its peak [W] (0 for the others, or with the
    engine off): engine power through the machine, taken at the generator's peak
    efficiency (a first-order figure; the series hybrid's engine does not drive the
    wheels)."""
    if (
        vehicle.architecture is Architecture.series
        and conditions.include_engine
        and vehicle.engine is not None
        and vehicle.generator is not None
    ):
        shaft = min(vehicle.engine.max_power_w, vehicle.generator.peak_power_w)
        return float(shaft * vehicle.generator.peak_efficiency_frac(generating=True))
    return 0.0


def electric_power_available_w(vehicle: Vehicle, conditions: ForceConditions) -> float:
    """Electrical power the machines may draw [W]: battery limit (or the lower
    `ForceConditions.battery_power_limit_w`) − aux (+ generator)."""
    battery = vehicle.battery
    if battery is None:
        return 0.0
    power = float(battery.max_discharge_power_w(conditions.soc_frac))
    if conditions.battery_power_limit_w is not None:
        power = min(power, conditions.battery_power_limit_w)
    power -= vehicle.aux.electrical_power_w
    power += generator_output_w(vehicle, conditions)
    if conditions.electric_power_limit_w is not None:
        power = min(power, conditions.electric_power_limit_w)
    return max(power, 0.0)


def _electric_power_w(vehicle: Vehicle, src: _Sources, scale: FloatArray) -> FloatArray:
    """Electrical power of all machines at ``scale`` × their torque limits [W], (n, G)."""
    total = np.zeros_like(src.input_speed)
    if vehicle.p2_motor is not None:
        power, _ = vehicle.p2_motor.electrical_power_w(src.p2_speed, scale * src.p2_torque)
        total = total + np.where(src.p2_torque > 0.0, power, 0.0)
    for name, axle in (("front", vehicle.front_axle), ("rear", vehicle.rear_axle)):
        if name in src.axle_torque and axle is not None:
            power, _ = axle.motor.electrical_power_w(
                src.axle_speed[name], scale * src.axle_torque[name]
            )
            total = total + np.where(src.axle_torque[name] > 0.0, power, 0.0)
    return total


def _battery_scale(
    vehicle: Vehicle, src: _Sources, available_w: float
) -> tuple[FloatArray, FloatArray]:
    """Common torque factor of the machines so their power fits `available_w`.

    The machines' power rises with the factor, so on the (speed, gear) elements over the
    limit the factor is the root of ``P(k) - P_avail`` in [0, 1], found elementwise by
    Chandrupatla's bracketing method (`scipy.optimize.elementwise.find_root`; Chandrupatla,
    *Adv. Eng. Softw.* 28 (1997) 145-149) to 4 machine epsilons; the side of the final
    bracket that fits is kept, so the power does not exceed the limit wherever some factor
    fits. (A machine at a factor of 0 still counts its no-load loss: where that alone
    exceeds the limit, the factor is 0 and the power reported is that loss.)
    """
    full = _electric_power_w(vehicle, src, np.ones_like(src.input_speed))
    over = np.flatnonzero(full > available_w)
    if not over.size:
        return np.ones_like(full), full
    sub = _elements(src, over)
    names = list(sub.axle_torque)

    def excess(k: FloatArray, *fields: FloatArray) -> FloatArray:
        # `find_root` hands over the elements still searched: every field as an argument.
        column = dataclasses.replace(
            sub,
            input_speed=fields[0],
            p2_speed=fields[1],
            p2_torque=fields[2],
            axle_speed=dict(zip(names, fields[3::2], strict=True)),
            axle_torque=dict(zip(names, fields[4::2], strict=True)),
        )
        return _electric_power_w(vehicle, column, k) - available_w

    fields = [sub.input_speed[:, 0], sub.p2_speed[:, 0], sub.p2_torque[:, 0]]
    for n in names:
        fields += [sub.axle_speed[n][:, 0], sub.axle_torque[n][:, 0]]
    if available_w > 0.0:
        root = find_root(excess, (np.zeros(over.size), np.ones(over.size)), args=tuple(fields))
        scale_over = np.where(root.f_x <= 0.0, root.x, root.bracket[0])
        # A power that is not a number fits nowhere: no assist.
        scale_over = np.where(np.isfinite(scale_over), scale_over, 0.0)
    else:
        scale_over = np.zeros(over.size)
    scale = np.ones_like(full)
    scale.flat[over] = scale_over
    power = full.copy()
    power.flat[over] = _electric_power_w(vehicle, sub, scale_over[:, np.newaxis])[:, 0]
    return scale, power


def _elements(src: _Sources, flat: IntArray) -> _Sources:
    """The (speed, gear) elements `flat` (indices into the ``(n, G)`` arrays) of `src`
    as a column ``(m, 1)`` of one gear each (the machines' fields only)."""
    shape = src.input_speed.shape

    def pick(values: FloatArray) -> FloatArray:
        return np.broadcast_to(values, shape).ravel()[flat][:, np.newaxis]

    return dataclasses.replace(
        src,
        input_speed=pick(src.input_speed),
        p2_speed=pick(src.p2_speed),
        p2_torque=pick(src.p2_torque),
        axle_speed={n: pick(v) for n, v in src.axle_speed.items()},
        axle_torque={n: pick(v) for n, v in src.axle_torque.items()},
    )


def _wheel_force(
    torque_in: FloatArray,
    speed_in: FloatArray,
    ratio: FloatArray | float,
    spin: FloatArray,
    efficiency: float,
    radius: float,
) -> FloatArray:
    """Wheel force of an input torque through a ratio: ``(T − T_spin) i η / r`` (>= 0)."""
    return np.maximum(torque_in - np.where(speed_in > 0.0, spin, 0.0), 0.0) * (
        ratio * efficiency / radius
    )


def _available_axle_forces(
    vehicle: Vehicle, src: _Sources, scale: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Source-limited front and rear forces per (speed, gear) [N]."""
    radius = vehicle.glider.tyre_radius_m
    front = np.zeros_like(src.input_speed)
    rear = np.zeros_like(src.input_speed)
    gearbox = vehicle.gearbox
    if gearbox is not None and np.any(src.gear_ratio > 0.0):
        torque_in = src.engine_torque + scale * src.p2_torque * vehicle.p2_ratio
        spin = gearbox.spin_loss_torque_n_m(src.input_speed)
        front = front + _wheel_force(
            torque_in, src.input_speed, src.gear_ratio, spin, gearbox.efficiency_frac, radius
        )
    for name, axle in (("front", vehicle.front_axle), ("rear", vehicle.rear_axle)):
        if name not in src.axle_torque or axle is None:
            continue
        red = axle.reduction
        speed = src.axle_speed[name]
        force = _wheel_force(
            scale * src.axle_torque[name],
            speed,
            red.ratio,
            red.as_gearbox.spin_loss_torque_n_m(speed),
            red.efficiency_frac,
            radius,
        )
        if name == "front":
            front = front + force
        else:
            rear = rear + force
    return front, rear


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
    mu = vehicle.traction.tyre_road_friction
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

    def grips(
        total: FloatArray,
        resisting: FloatArray,
        drag: FloatArray,
        m_e: FloatArray,
        theta: FloatArray,
        m_f: FloatArray,
        m_r: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        accel = (total - resisting - drag) / m_e
        normal_f, normal_r = axle_normal_loads_n(
            mass, vehicle.traction, accel_m_per_s2=accel, grade_frac=theta, drag_n=drag
        )
        return mu * np.maximum(normal_f, 0.0) + m_f * accel, mu * np.maximum(
            normal_r, 0.0
        ) + m_r * accel

    def excess(
        total: FloatArray, f_av: FloatArray, r_av: FloatArray, *args: FloatArray
    ) -> FloatArray:
        """Source force less what the tyres pass at it: increasing, its root the answer."""
        grip_f, grip_r = grips(total, *args)
        return total - (np.minimum(f_av, grip_f) + np.minimum(r_av, grip_r))

    f_av, r_av = flat(front_available), flat(rear_available)
    high = f_av + r_av
    args = (f_av, r_av, *terms)
    # The tyres pass all the sources give (no root below it): the whole force; nothing
    # passes even at rest: none.
    total = np.where(excess(high, *args) <= 0.0, high, 0.0)
    inside = np.flatnonzero(
        (excess(high, *args) > 0.0) & (excess(np.zeros_like(high), *args) < 0.0)
    )
    if inside.size:
        root = find_root(
            excess,
            (np.zeros(inside.size), high[inside]),
            args=tuple(a[inside] for a in args),
        )
        # The side of the final bracket the tyres can pass (Chandrupatla, *Adv. Eng.
        # Softw.* 28 (1997) 145-149, via `scipy.optimize.elementwise.find_root`).
        total[inside] = np.where(root.f_x <= 0.0, root.x, root.bracket[0])
    grip_f, grip_r = (g.reshape(shape) for g in grips(total, *terms))
    return (
        np.minimum(front_available, grip_f),
        np.minimum(rear_available, grip_r),
        grip_f,
        grip_r,
    )


def _input_torque_n_m(
    force_n: FloatArray,
    speed_in: FloatArray,
    ratio: FloatArray | float,
    spin: FloatArray,
    efficiency: float,
    radius: float,
) -> FloatArray:
    """Input torque whose `_wheel_force` is `force_n` (>= 0): ``F r / (i η) + T_spin``,
    0 where the force is 0 (the inverse of `_wheel_force` on its rising part)."""
    ratio_arr = np.asarray(ratio, dtype=float)
    safe = np.where(ratio_arr > 0.0, ratio_arr, 1.0)
    torque = force_n * radius / (safe * efficiency) + np.where(speed_in > 0.0, spin, 0.0)
    return np.where((force_n > 0.0) & (ratio_arr > 0.0), torque, 0.0)


def _trimmed(
    vehicle: Vehicle, src: _Sources, grip_front: FloatArray, grip_rear: FloatArray
) -> _Sources:
    """`src` with each machine's torque cut to what its axle's grip passes [N m].

    On the front axle the engine goes first (it draws no battery power and is never
    cut), then the P2 on the gearbox input, then a front e-axle; on the rear the rear
    e-axle. An axle whose sources give no more than its grip keeps its torques. The
    cut torques give the grip force exactly (`_input_torque_n_m`), so the axle still
    transmits its grip while the battery power the slipping torque would have drawn is
    left to the other axle (`_allocated`).
    """
    radius = vehicle.glider.tyre_radius_m
    full_front, full_rear = _available_axle_forces(vehicle, src, np.ones_like(src.input_speed))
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
        needed = (_input_torque_n_m(target, *args) - src.engine_torque) / vehicle.p2_ratio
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
        red, speed = axle.reduction, src.axle_speed[name]
        spin = red.as_gearbox.spin_loss_torque_n_m(speed)
        if name == "front":
            need, binds = np.maximum(front_need - gearbox_force, 0.0), full_front > grip_front
        else:
            need, binds = np.maximum(grip_rear, 0.0), full_rear > grip_rear
        needed = _input_torque_n_m(need, speed, red.ratio, spin, red.efficiency_frac, radius)
        full = src.axle_torque[name]
        axle_torque[name] = np.where(binds, np.clip(needed, 0.0, full), full)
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


def _allocated(
    vehicle: Vehicle,
    src: _Sources,
    available_w: float,
    resistances: tuple[FloatArray, FloatArray, FloatArray],
    effective_mass: FloatArray,
    cond: ForceConditions,
    rotating_axle: tuple[FloatArray, FloatArray],
) -> _Allocation:
    """The sources' largest traction-limited force within the battery limit.

    First every machine at its torque limit, scaled by one battery factor
    (`_battery_scale`), then the traction limit (`_traction_limited`). Where an axle
    cannot pass what its sources give, that allocation spends battery power on torque
    the tyre cannot use while the factor also cuts the other axle, so
    `_ALLOCATION_ROUNDS` rounds trim the machines to the grip of the last solution
    (`_trimmed`) before the battery factor. The round of the largest force is kept per
    (speed, gear); at equal force (to 1e-12) the trimmed one, which draws less. The
    result is a feasible allocation (machine envelopes, battery, grip), not proved the
    optimum: one factor still scales both axles where the trimmed torques exceed the
    battery limit. Traction control holding each axle at its grip is the max-effort
    behaviour of Gillespie, *Fundamentals of Vehicle Dynamics*, SAE 1992, ch. 2
    ("traction-limited" acceleration); the allocation under a power limit is this
    module's own.
    """
    best, grip_f, grip_r = _solve_allocation(
        vehicle, src, available_w, resistances, effective_mass, cond, rotating_axle
    )
    full_front, full_rear = _available_axle_forces(vehicle, src, np.ones_like(src.input_speed))
    # Only speeds where some gear's machines give an axle more than its grip: elsewhere
    # the cut changes nothing.
    over_grip = np.any((full_front > grip_f) | (full_rear > grip_r), axis=1)
    if not np.any(over_grip) or not (vehicle.p2_motor is not None or src.axle_torque):
        return best
    merged = {f.name: np.array(getattr(best, f.name)) for f in dataclasses.fields(_Allocation)}
    limited = np.any(best.battery_scale < 1.0, axis=1)
    # Where the battery does not bind, the cut changes no force (with each axle's sources
    # cut to its grip, the traction relation has the same root): only what the machines
    # draw and what the sources give.
    cheap = np.flatnonzero(over_grip & ~limited)
    if cheap.size:
        cut = _trimmed(vehicle, _rows(src, cheap), grip_f[cheap], grip_r[cheap])
        ones = np.ones_like(cut.input_speed)
        merged["electric_power"][cheap] = _electric_power_w(vehicle, cut, ones)
        front_av, rear_av = _available_axle_forces(vehicle, cut, ones)
        merged["front_available"][cheap], merged["rear_available"][cheap] = front_av, rear_av
    rows = np.flatnonzero(over_grip & limited)
    if not rows.size:
        return _Allocation(**merged)
    sub = _rows(src, rows)
    rolling, aero, grade = resistances
    sub_resistances = (rolling[rows], aero[rows], grade[rows])
    sub_cond = _rows_of_conditions(cond, rows, src.input_speed.shape[0])
    sub_rotating = (rotating_axle[0][rows], rotating_axle[1][rows])
    grip_f, grip_r = grip_f[rows], grip_r[rows]
    kept = _Allocation(*(getattr(best, f.name)[rows] for f in dataclasses.fields(_Allocation)))
    last = kept.front + kept.rear
    for _ in range(_ALLOCATION_ROUNDS):
        trial, grip_f, grip_r = _solve_allocation(
            vehicle,
            _trimmed(vehicle, sub, grip_f, grip_r),
            available_w,
            sub_resistances,
            effective_mass[rows],
            sub_cond,
            sub_rotating,
        )
        total, kept_total = trial.front + trial.rear, kept.front + kept.rear
        settled = np.all(np.abs(total - last) <= _ALLOCATION_TOL * np.abs(last))
        last = total
        take = total >= kept_total - 1e-12 * np.abs(kept_total)
        kept = _Allocation(
            *(
                np.where(take, getattr(trial, f.name), getattr(kept, f.name))
                for f in dataclasses.fields(_Allocation)
            )
        )
        if settled:
            break
    for f in dataclasses.fields(_Allocation):
        merged[f.name][rows] = getattr(kept, f.name)
    return _Allocation(**merged)


def _rows(src: _Sources, rows: IntArray) -> _Sources:
    """The speeds `rows` of `src` (every per-speed array; the gear ratios as they are)."""
    return _Sources(
        gear_ratio=src.gear_ratio,
        input_speed=src.input_speed[rows],
        engine_torque=src.engine_torque[rows],
        p2_speed=src.p2_speed[rows],
        p2_torque=src.p2_torque[rows],
        axle_speed={n: v[rows] for n, v in src.axle_speed.items()},
        axle_torque={n: v[rows] for n, v in src.axle_torque.items()},
        rotating_mass=src.rotating_mass[rows],
        rotating_front=src.rotating_front[rows],
    )


def _rows_of_conditions(cond: ForceConditions, rows: IntArray, n: int) -> ForceConditions:
    """`cond` at the speeds `rows` of `n` (a grade per speed is taken at those rows)."""
    if np.ndim(cond.grade_frac) == 0:
        return cond
    grade = np.broadcast_to(np.asarray(cond.grade_frac, dtype=float).reshape(-1), (n,))
    return dataclasses.replace(cond, grade_frac=grade[rows])


def _solve_allocation(
    vehicle: Vehicle,
    sources: _Sources,
    available_w: float,
    resistances: tuple[FloatArray, FloatArray, FloatArray],
    effective_mass: FloatArray,
    cond: ForceConditions,
    rotating_axle: tuple[FloatArray, FloatArray],
) -> tuple[_Allocation, FloatArray, FloatArray]:
    """One allocation of `sources`: the battery factor, the traction limit, and each
    axle's grip at the solution [N] (`_allocated`)."""
    rolling, aero, grade = resistances
    scale, electric = _battery_scale(vehicle, sources, available_w)
    front_av, rear_av = _available_axle_forces(vehicle, sources, scale)
    front, rear, grip_f, grip_r = _traction_limited(
        vehicle, front_av, rear_av, rolling, aero, grade, effective_mass, cond, rotating_axle
    )
    at_grip = ((front >= grip_f * (1.0 - 1e-9)) & (front_av > 0.0)) | (
        (rear >= grip_r * (1.0 - 1e-9)) & (rear_av > 0.0)
    )
    slipping = (front < front_av * (1.0 - 1e-9)) | (rear < rear_av * (1.0 - 1e-9))
    allocation = _Allocation(front, rear, front_av, rear_av, electric, scale, at_grip | slipping)
    return allocation, grip_f, grip_r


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
    """Evaluate every source in every gear at the (flattened) speeds."""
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
    alloc = _allocated(
        vehicle,
        src,
        electric_power_available_w(vehicle, cond),
        (rolling, aero, grade),
        effective,
        cond,
        rotating_axle,
    )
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
