"""Forward max-effort performance against closed forms and hand calculations."""

from __future__ import annotations

import dataclasses
import math
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from hevsize import units
from hevsize.components.battery import BatteryPack, load_cell, size_pack
from hevsize.components.engine import load_engine
from hevsize.components.motor import MotorMap, load_motor
from hevsize.components.transmission import Gearbox, Reduction
from hevsize.performance import (
    SPEED_60_MPH_M_PER_S,
    SPEED_100_KPH_M_PER_S,
    ForceConditions,
    accelerate,
    evaluate_performance,
    max_grade_frac,
    max_wheel_force_n,
    peak_grade,
    top_speed,
    tractive_effort_curves,
)
from hevsize.roadload import Glider
from hevsize.sizing import formulas
from hevsize.vehicle import Architecture, ElectricAxle, Traction, Vehicle

KPH = units.KPH_TO_M_PER_S
G = units.STANDARD_GRAVITY_M_PER_S2
TRACTION = Traction(
    wheelbase_m=2.7, cg_height_m=0.55, front_axle_load_frac=0.6, tyre_road_friction=0.9
)
BIG_PACK = size_pack(load_cell("lgm50"), 100 * units.KWH_TO_J, 400.0)


def glider(crr: float = 0.0, cd: float = 0.0, gross: float | None = None) -> Glider:
    return Glider(
        mass_kg=1500.0, gross_mass_kg=gross, tyre_radius_m=0.3, crr=crr, cd=cd, frontal_area_m2=2.2
    )


def bev(
    g: Glider,
    *,
    power_w: float,
    base_rad_per_s: float,
    max_rad_per_s: float,
    ratio: float = 9.0,
    axle: str = "front",
    traction: Traction = TRACTION,
    efficiency: float = 1.0,
    battery: BatteryPack = BIG_PACK,
    inertia_kg_m2: float = 0.0,
) -> Vehicle:
    motor = MotorMap.from_envelope(
        power_w, base_rad_per_s, max_rad_per_s, inertia_kg_m2=inertia_kg_m2
    )
    e_axle = ElectricAxle(motor, Reduction(ratio=ratio, efficiency_frac=efficiency))
    return Vehicle(
        name="bev",
        architecture=Architecture.bev,
        glider=g,
        battery=battery,
        traction=traction,
        **{f"{axle}_axle": e_axle},
    )


def test_constant_force_acceleration_is_kinematic() -> None:
    # Constant torque 100 N m (100 kW up to 1000 rad/s), i = 9, r = 0.3, η = 1:
    # F = 100·9/0.3 = 3000 N; no road load; a = 3000/1500 = 2 m/s²; t = 27.7778/2 = 13.889 s
    vehicle = bev(glider(), power_w=100e3, base_rad_per_s=1000.0, max_rad_per_s=1000.0)
    point = max_wheel_force_n(vehicle, [0.0, 10.0, 25.0], soc_frac=0.5)
    np.testing.assert_allclose(point.force_n, 3000.0, rtol=1e-9)
    assert not point.battery_limited.any() and not point.traction_limited.any()
    run = accelerate(vehicle, ForceConditions(0.5), final_speed_m_per_s=100 * KPH)
    assert run.crossing_time_s[100 * KPH] == pytest.approx(100 * KPH / 2.0, abs=1e-6)


def test_formula_power_reproduces_target_time_in_forward_model() -> None:
    # BEV sized by the Ehsani closed form for 0-100 km/h in 10 s, v_b = 40 km/h, η = 0.97,
    # rear drive on μ = 1.2 so the tyres never bind; constant-power machine, one ratio.
    g = glider(crr=0.01, cd=0.3)
    eta, ratio, radius = 0.97, 9.0, 0.3
    power = float(
        formulas.acceleration_power_w(
            g, 100 * KPH, 10.0, base_speed_m_per_s=40 * KPH, efficiency_frac=eta
        )
    )
    vehicle = bev(
        g,
        power_w=power,
        base_rad_per_s=40 * KPH / radius * ratio,
        max_rad_per_s=200 * KPH / radius * ratio,
        ratio=ratio,
        axle="rear",
        efficiency=eta,
        traction=Traction(front_axle_load_frac=0.6, tyre_road_friction=1.2),
    )
    run = accelerate(vehicle, ForceConditions(0.5), final_speed_m_per_s=100 * KPH)
    t_forward = run.crossing_time_s[100 * KPH]
    # Closed form vs forward: the Ehsani road-load average is the only approximation:
    # 9.95 s forward for a 10 s target (0.5 %); tolerance 1 %.
    assert t_forward == pytest.approx(10.0, rel=0.01)
    exact = formulas.ideal_acceleration_time_s(
        g, power, 100 * KPH, base_speed_m_per_s=40 * KPH, efficiency_frac=eta
    )
    # Forward vs the exact two-regime integral of the same power: same physics; the gap
    # (7 ms) is the machine envelope tabulated on 33 nodes above base speed, whose
    # chords lie slightly above the constant-power hyperbola.
    assert t_forward == pytest.approx(exact, abs=0.01)
    assert not max_wheel_force_n(vehicle, run.speed_m_per_s, soc_frac=0.5).battery_limited.any()


def test_traction_limited_launch_matches_gillespie_fwd() -> None:
    # Huge torque on the front: F = μ m g (b/L)/(1 + μ h/L) = 6 712.7 N (no road load)
    vehicle = bev(glider(), power_w=400e3, base_rad_per_s=1000.0, max_rad_per_s=1200.0)
    point = max_wheel_force_n(vehicle, 0.0, soc_frac=0.5)
    assert bool(point.traction_limited)
    assert float(point.force_n) == pytest.approx(6_712.7, abs=0.1)
    assert float(point.rear_force_n) == 0.0


def test_the_grip_limit_bounds_the_contact_force_not_what_spins_the_machine() -> None:
    # Front drive, huge torque, a machine of inertia J through i = 9: at the grip limit the
    # contact force is still mu m g (b/L)/(1 + mu h/L) = 6712.7 N (weight transfer from the
    # body's m a), so a = 6712.7/1500 = 4.475 m/s^2; the machine gives that plus what spins
    # itself up, J i^2 / r^2 a = 0.05 x 81 / 0.09 x 4.475 = 201.4 N. Bounding the machine's
    # force by the grip instead gave a = 6712.7 / (1500 + 45) (and a bigger engine, whose
    # inertia grows with power, a slower launch).
    vehicle = bev(
        glider(), power_w=400e3, base_rad_per_s=1000.0, max_rad_per_s=1200.0, inertia_kg_m2=0.05
    )
    point = max_wheel_force_n(vehicle, 0.0, soc_frac=0.5)
    accel = 6_712.7 / 1500.0
    assert float(point.accel_m_per_s2) == pytest.approx(accel, abs=1e-4)
    assert float(point.force_n) == pytest.approx(6_712.7 + 0.05 * 81 / 0.09 * accel, abs=0.1)


def test_a_bigger_engine_never_launches_slower() -> None:
    # The review's sweep: 8.0 s at 200 kW, 14.4 s at 1999 kW before; by hand at the grip
    # limit 7.10 s from 300 kW on.
    import yaml

    from hevsize.spec.vehicle import VehicleFile

    data = yaml.safe_load(
        (
            Path(__file__).parents[1] / "requirements_specs" / "vehicle_conventional_compact.yaml"
        ).read_text()
    )
    times = []
    for power_kw in (95, 200, 500, 1999):
        data["engine"]["rated_power_kw"] = power_kw
        car = VehicleFile.model_validate(data).build("sweep")
        times.append(evaluate_performance(car).accel_0_100_kph_s)
    assert all(later <= earlier + 1e-9 for earlier, later in pairwise(times))
    assert times[-1] == pytest.approx(times[-2], rel=1e-3)
    assert times[-1] == pytest.approx(7.10, abs=0.02)


def test_awd_traction_limited_time_equals_minimum_time_formula() -> None:
    # AWD, unlimited torque and battery, no road load: a = μ g = 8.826 m/s²; to 50 km/h
    # t = 13.889/8.826 = 1.5737 s, the minimum time of the traction check (formulas).
    motor = MotorMap.from_envelope(400e3, 1000.0, 1400.0, inertia_kg_m2=0.0)
    axle = ElectricAxle(motor, Reduction(ratio=9.0, efficiency_frac=1.0))
    vehicle = Vehicle(
        name="awd",
        architecture=Architecture.bev,
        glider=glider(),
        front_axle=axle,
        rear_axle=axle,
        traction=TRACTION,
        battery=BatteryPack(load_cell("lgm50"), n_series=111, n_parallel=300),
    )
    run = accelerate(vehicle, ForceConditions(0.5), final_speed_m_per_s=50 * KPH)
    check = formulas.check_acceleration_traction(glider(), TRACTION, "both", 50 * KPH, 1.0)
    assert not check.feasible
    assert check.min_time_s == pytest.approx(13.8889 / 8.82599, abs=1e-4)
    assert run.crossing_time_s[50 * KPH] == pytest.approx(check.min_time_s, rel=1e-4)


def lossless_axle(power_w: float) -> ElectricAxle:
    """A lossless machine (constant torque to 1000 rad/s) through a lossless i = 9."""
    motor = MotorMap.from_envelope(
        power_w,
        1000.0,
        1400.0,
        copper_loss_frac=0.0,
        iron_loss_frac=0.0,
        windage_loss_frac=0.0,
        constant_loss_frac=0.0,
        inertia_kg_m2=0.0,
    )
    return ElectricAxle(motor, Reduction(ratio=9.0, efficiency_frac=1.0))


def test_battery_power_goes_to_the_axle_that_can_use_it() -> None:
    # Dual-axle BEV, lossless machines and reductions, no road load, machines capped at
    # 50 kW, at 6 m/s (wheel 20 rad/s, machines 180 rad/s, below their corner speed).
    # Front: 400 N m x 9 / 0.3 m = 12 000 N from 72 kW; rear 60 N m -> 1 800 N from 10.8 kW.
    # Front grip with weight transfer (a = F/m): mu (m g b/L - F h/L).
    # By hand, rear at its full 1 800 N and front at its grip:
    #   F = (mu m g b/L + 1800) / (1 + mu h/L) = (7 943.39 + 1 800) / 1.183333 = 8 233.85 N,
    #   drawing (F - 1800) x 6 + 10 800 = 49 403 W < 50 kW: the battery does not bind.
    # One factor on both machines (72 + 10.8 kW -> 50 kW: 0.604) cut the rear to 1 087 N
    # while the front slipped: F = (7 943.39 + 1 087) / 1.183333 = 7 631 N before.
    vehicle = Vehicle(
        name="awd",
        architecture=Architecture.bev,
        glider=glider(),
        front_axle=lossless_axle(400e3),
        rear_axle=lossless_axle(60e3),
        traction=TRACTION,
        battery=BIG_PACK,
    )
    point = max_wheel_force_n(
        vehicle, 6.0, soc_frac=0.5, electric_power_limit_w=50e3, powertrain_inertia=False
    )
    mu_m_g_b = 0.9 * 1500.0 * G * 0.6
    transfer = 1.0 + 0.9 * 0.55 / 2.7
    force = (mu_m_g_b + 1800.0) / transfer
    # The hand result is the rounds' fixed point, and here they reach it: from the second
    # round the cut torques fit the battery (factor 1), so the front is cut to its own
    # grip; 1e-9 is rounding with room.
    assert float(point.rear_force_n) == pytest.approx(1800.0, rel=1e-9)
    assert float(point.force_n) == pytest.approx(force, rel=1e-9)
    assert float(point.front_force_n) == pytest.approx(force - 1800.0, rel=1e-9)
    drawn = (force - 1800.0) * 6.0 + 10_800.0
    assert float(point.electric_power_w) == pytest.approx(drawn, rel=1e-9)
    assert float(point.electric_power_w) <= 50e3
    assert bool(point.traction_limited) and not bool(point.battery_limited)
    assert float(point.force_n) > (mu_m_g_b + 1087.0) / transfer + 500.0


def test_no_battery_power_is_spent_on_a_slipping_axle() -> None:
    # Front drive only, 400 N m through i = 9 (12 000 N) at 6 m/s, grip-limited at
    # mu m g (b/L) / (1 + mu h/L) = 6 712.7 N: the machine is held at the torque the grip
    # passes, drawing 6 712.7 N x 6 m/s = 40.3 kW (lossless), not the 72 kW of its full
    # torque.
    vehicle = Vehicle(
        name="fwd",
        architecture=Architecture.bev,
        glider=glider(),
        front_axle=lossless_axle(400e3),
        traction=TRACTION,
        battery=BIG_PACK,
    )
    point = max_wheel_force_n(vehicle, 6.0, soc_frac=0.5, powertrain_inertia=False)
    grip = 0.9 * 1500.0 * G * 0.6 / (1.0 + 0.9 * 0.55 / 2.7)
    assert float(point.force_n) == pytest.approx(grip, rel=1e-9)
    assert float(point.electric_power_w) == pytest.approx(grip * 6.0, rel=1e-9)
    assert bool(point.traction_limited)


def test_a_p2_the_engine_leaves_no_grip_to_draws_nothing() -> None:
    # The shipped P2 + P4 SUV at 12 m/s on a 50 % grade, SOC 0.2 (battery and front tyres
    # both bind; first gear): the engine alone fills the front grip, so the P2 is cut to
    # 0 N m and all the battery power goes to the rear e-axle. The electrical power is
    # then exactly the rear machine's at the torque of its delivered force. A review found
    # the cut leaving ~3e-14 N m, charged the P2's no-load loss (741 W): 9598.73 N, where
    # its brute-force best split (rear torque on 8001 points, the P2 given the rest of the
    # power, traction limit with weight transfer) was 9645.11 N.
    from hevsize.spec.common import load_file
    from hevsize.spec.vehicle import VehicleFile

    path = Path(__file__).parents[1] / "requirements_specs" / "vehicle_p2_p4_hybrid_suv.yaml"
    suv = load_file(VehicleFile, path).build()
    point = max_wheel_force_n(suv, 12.0, soc_frac=0.2, grade_frac=0.5)
    assert bool(point.battery_limited) and bool(point.traction_limited)
    axle, radius = suv.rear_axle, suv.glider.tyre_radius_m
    assert axle is not None
    wheel = 12.0 / radius
    torque = axle.reduction.input_torque_n_m(float(point.rear_force_n) * radius, wheel)
    rear_w, _ = axle.motor.electrical_power_w(axle.reduction.input_speed_rad_per_s(wheel), torque)
    assert float(point.electric_power_w) == pytest.approx(float(rear_w), rel=1e-9)
    # Within the brute force's grid resolution of its best (8001 points: 1e-4).
    assert float(point.force_n) == pytest.approx(9645.11, rel=1e-4)


def test_a_grade_per_speed_of_any_shape_is_each_points_own() -> None:
    # `max_wheel_force_n` with 2-D speeds and grades of that shape (the docstring's "an
    # array of the speeds' shape"): each point equals its own scalar evaluation. A review
    # found the 2-D grade refused (a numpy broadcast error) though the speeds were flattened.
    vehicle = bev(glider(), power_w=150e3, base_rad_per_s=400.0, max_rad_per_s=1400.0)
    speed = np.array([[0.0, 6.0], [15.0, 30.0]])
    grade = np.array([[0.3, 0.1], [0.05, 0.0]])
    grid = max_wheel_force_n(vehicle, speed, soc_frac=0.5, grade_frac=grade)
    assert grid.force_n.shape == speed.shape
    for v, g, f in zip(speed.ravel(), grade.ravel(), grid.force_n.ravel(), strict=True):
        alone = max_wheel_force_n(vehicle, float(v), soc_frac=0.5, grade_frac=float(g))
        assert float(f) == pytest.approx(float(alone.force_n), rel=1e-12)


def test_top_speed_power_balance_by_hand() -> None:
    # Drag only: η P = ½ ρ C_d A v³ -> v = (2·60 000/(1.225·0.66))^(1/3) = 52.94 m/s
    g = Glider(mass_kg=1500.0, tyre_radius_m=0.3, crr=0.0, cd=0.3, frontal_area_m2=2.2)
    vehicle = bev(g, power_w=60e3, base_rad_per_s=100.0, max_rad_per_s=2000.0)
    expected = (2 * 60e3 / (1.225 * 0.66)) ** (1 / 3)
    result = top_speed(vehicle, ForceConditions(0.5))
    assert result.binding == "power"
    # rel 1e-4: the machine's constant-power envelope is tabulated (chords, +3e-5 here)
    assert result.speed_m_per_s == pytest.approx(expected, rel=1e-4)
    # Machine speed limit 1500 rad/s through 9:1 -> 1500·0.3/9 = 50.0 m/s
    limited = bev(g, power_w=60e3, base_rad_per_s=100.0, max_rad_per_s=1500.0)
    result = top_speed(limited, ForceConditions(0.5))
    assert result.binding == "speed_limit"
    assert result.speed_m_per_s == pytest.approx(50.0, rel=1e-4)


def test_start_on_grade_torque_limited_by_hand() -> None:
    # F0 = 100 N m · 9 / 0.3 = 3000 N at gross 1800 kg, C_rr = 0: sinθ = 3000/(1800 g)
    # = 0.169964 -> grade tanθ = 0.17247; μ = 2 so the tyres do not bind.
    vehicle = bev(
        glider(gross=1800.0),
        power_w=100e3,
        base_rad_per_s=1000.0,
        max_rad_per_s=1000.0,
        traction=Traction(front_axle_load_frac=0.6, tyre_road_friction=2.0),
    )
    grade = max_grade_frac(vehicle, 0.0, ForceConditions(0.5, loaded=True))
    assert grade == pytest.approx(math.tan(math.asin(3000.0 / (1800.0 * G))), rel=1e-5)


def test_start_on_grade_traction_limited_by_hand() -> None:
    # FWD at a = 0 on the grade: m g sinθ = μ (m g cosθ b/L − m g sinθ h/L)
    # -> tanθ = μ (b/L)/(1 + μ h/L) = 0.54/1.183333 = 0.456338
    vehicle = bev(glider(), power_w=400e3, base_rad_per_s=1000.0, max_rad_per_s=1200.0)
    grade = max_grade_frac(vehicle, 0.0, ForceConditions(0.5))
    assert grade == pytest.approx(0.456338, rel=1e-5)


def test_battery_power_limits_the_machine() -> None:
    small = size_pack(load_cell("lgm50"), 2 * units.KWH_TO_J, 350.0)
    vehicle = bev(
        glider(), power_w=150e3, base_rad_per_s=400.0, max_rad_per_s=1400.0, battery=small
    )
    point = max_wheel_force_n(vehicle, 30.0, soc_frac=0.5)
    available = float(small.max_discharge_power_w(0.5)) - vehicle.aux.electrical_power_w
    assert bool(point.battery_limited)
    assert float(point.electric_power_w) == pytest.approx(available, rel=1e-6)


def conventional(shift_time_s: float = 0.3) -> Vehicle:
    g = Glider(
        mass_kg=1500.0,
        tyre_radius_m=0.3,
        crr=0.01,
        cd=0.3,
        frontal_area_m2=2.2,
        rotating_mass_kg=40.0,
    )
    box = Gearbox(
        gear_ratios=(3.5, 2.1, 1.4, 1.0, 0.8), final_drive_ratio=3.9, shift_time_s=shift_time_s
    )
    return Vehicle(
        name="conv",
        architecture=Architecture.conventional,
        glider=g,
        engine=load_engine("si95"),
        gearbox=box,
    )


def test_shift_time_slows_the_launch_and_targets_are_ordered() -> None:
    slow = evaluate_performance(conventional(0.5))
    fast = evaluate_performance(conventional(0.0))
    assert slow.accel_0_100_kph_s > fast.accel_0_100_kph_s
    assert slow.accel_0_60_mph_s < slow.accel_0_97_kph_s < slow.accel_0_100_kph_s
    assert math.isclose(SPEED_60_MPH_M_PER_S, 96.56064 * KPH, rel_tol=1e-12)
    assert slow.ev_top_speed is None and slow.peak_grade is None
    assert 5.0 < slow.accel_0_100_kph_s < 20.0
    # sustained grade at 50 km/h: the engine alone and with (absent) machines agree
    assert slow.sustained_grade_engine_frac == slow.sustained_grade_continuous_frac


def test_tractive_effort_diagram_curves() -> None:
    vehicle = conventional()
    speeds = np.linspace(0.0, 60.0, 61)
    curves = tractive_effort_curves(vehicle, speeds, soc_frac=0.5)
    assert curves.engine_per_gear_n.shape == (5, speeds.size)
    # first gear pulls harder than top gear wherever both run, total never above the
    # best gear's envelope, and road load grows with grade
    both = curves.engine_per_gear_n[4] > 0.0
    assert np.all(
        curves.engine_per_gear_n[0][both & (curves.engine_per_gear_n[0] > 0)]
        > curves.engine_per_gear_n[4][both & (curves.engine_per_gear_n[0] > 0)]
    )
    assert np.all(curves.total_n <= curves.engine_per_gear_n.max(axis=0) + 1e-9)
    assert np.all(np.diff(np.stack(list(curves.road_load_n.values())), axis=0) > 0.0)


def test_a_series_hybrids_peak_grade_counts_only_the_packs_energy() -> None:
    # Review finding: the cap E_window / duration was put on the machines' power, which in
    # a series hybrid includes the generator's output. The shipped series car at 50 km/h
    # (gross mass) read 9.05 % for 60 s, below the 15.5 % its engine and generator hold
    # alone, and -0.51 % for 600 s. The battery's cap now comes on top of the generator:
    # every duration holds at least the battery-neutral grade, and the grade falls towards
    # it as the duration grows.
    from hevsize import api
    from hevsize.performance.forces import electric_power_available_w

    veh = api.load_vehicle(
        Path(__file__).parents[1] / "requirements_specs" / "vehicle_series_compact.yaml"
    )
    base = ForceConditions(0.55, loaded=True)
    generator = electric_power_available_w(veh, base) - electric_power_available_w(
        veh, ForceConditions(0.55, loaded=True, include_engine=False)
    )
    neutral_cond = ForceConditions(
        0.55, loaded=True, electric_power_limit_w=generator - veh.aux.electrical_power_w
    )
    neutral = max_grade_frac(veh, 50 * KPH, neutral_cond)
    assert 0.14 < neutral < 0.17
    grades = [peak_grade(veh, 50 * KPH, t, base).grade_frac for t in (20.0, 60.0, 600.0, 1e7)]
    assert all(b <= a + 1e-9 for a, b in pairwise(grades))
    assert grades[-1] >= neutral - 1e-6 and grades[1] > 0.2


def test_peak_grade_energy_is_the_packs_chemical_energy() -> None:
    # The energy drawn over the check is Voc I t of the battery's terminal power (the
    # machines and the accessories): the P2 + P4 SUV's 60 s check, capped by its window,
    # ends at the bottom of the window (0.30); before, its terminal power was counted as
    # open-circuit energy, without the I^2 R loss (80 % of it at that power) or the
    # accessories, and it reported the bottom where the pack went to ~0.20.
    from hevsize import api

    veh = api.load_vehicle(
        Path(__file__).parents[1] / "requirements_specs" / "vehicle_p2_p4_hybrid_suv.yaml"
    )
    pack = veh.battery
    assert pack is not None
    check = peak_grade(veh, 50 * KPH, 60.0, ForceConditions(0.55, loaded=True))
    assert check.energy_limited
    assert check.soc_end_frac == pytest.approx(pack.soc_min_frac, abs=1e-6)
    drawn = check.electric_power_w + veh.aux.electrical_power_w
    current, _ = pack.current_a(drawn, 0.55)
    chemical = float(pack.voc_v(0.55)) * float(current) * 60.0
    assert check.energy_j == pytest.approx(chemical, rel=1e-9)
    assert check.energy_j > drawn * 60.0  # the I^2 R loss is counted


def test_p2_hybrid_report_and_peak_grade_energy_check() -> None:
    base = conventional()
    pack = size_pack(
        load_cell("lgm50"), 10 * units.KWH_TO_J, 350.0, soc_min_frac=0.3, soc_max_frac=0.8
    )
    hybrid = Vehicle(
        name="p2",
        architecture=Architecture.p2,
        glider=base.glider,
        engine=base.engine,
        gearbox=base.gearbox,
        p2_motor=load_motor("pm49"),
        battery=pack,
    )
    report = evaluate_performance(hybrid)
    conv_report = evaluate_performance(base)
    assert report.accel_0_100_kph_s < conv_report.accel_0_100_kph_s
    assert report.ev_top_speed is not None and report.ev_top_speed.speed_m_per_s > 0.0
    assert report.sustained_grade_continuous_frac > report.sustained_grade_engine_frac
    # a one-hour assist would empty the window (5 kWh at ~14 kW): the power is capped by
    # the energy and the SOC ends at the bottom of the window
    long = peak_grade(hybrid, 50 * KPH, 3600.0, ForceConditions(0.55, loaded=True))
    assert long.energy_limited
    assert long.soc_end_frac == pytest.approx(0.3, abs=2e-3)
    short = peak_grade(hybrid, 50 * KPH, 5.0, ForceConditions(0.55, loaded=True))
    assert short.grade_frac > long.grade_frac
    assert report.launch.crossing_time_s[SPEED_100_KPH_M_PER_S] == report.accel_0_100_kph_s


def test_peak_grade_names_what_holds_it() -> None:
    # The shipped P2 + P4 SUV for 5 s at 30 km/h: the tyres hold it (42 kW drawn, below the
    # battery's limit): more friction gives a steeper grade. For 60 s the window's energy
    # caps the assist. Anything not energy limited was called "power" (a review).
    from hevsize import api

    veh = api.load_vehicle(
        Path(__file__).parents[1] / "requirements_specs" / "vehicle_p2_p4_hybrid_suv.yaml"
    )
    cond = ForceConditions(0.55, loaded=True)
    short = peak_grade(veh, 30 * KPH, 5.0, cond)
    assert short.binding == "traction" and not short.energy_limited
    grippier = dataclasses.replace(
        veh, traction=dataclasses.replace(veh.traction, tyre_road_friction=1.0)
    )
    assert peak_grade(grippier, 30 * KPH, 5.0, cond).grade_frac > short.grade_frac + 0.01
    assert peak_grade(veh, 30 * KPH, 60.0, cond).binding == "window energy"


def test_runs_to_different_final_speeds_agree_where_they_overlap() -> None:
    # The report's 0-100 km/h (a run to 120 km/h) and the target check's (a run to 100
    # km/h) were 1.2e-4 apart, each run tabulating its forces on 1201 points over its own
    # range (a review). On one fixed spacing they share their nodes: the same time.
    from hevsize import api
    from hevsize.performance.acceleration import accelerate

    veh = api.load_vehicle(
        Path(__file__).parents[1] / "requirements_specs" / "vehicle_p2_p4_hybrid_suv.yaml"
    )
    cond = ForceConditions(0.55)
    times = [
        accelerate(veh, cond, final_speed_m_per_s=end, targets_m_per_s=[100 * KPH])
        for end in (100 * KPH, 120 * KPH, 150 * KPH)
    ]
    first = times[0].crossing_time_s[100 * KPH]
    assert 7.0 < first < 9.0
    for run in times[1:]:
        assert run.crossing_time_s[100 * KPH] == pytest.approx(first, rel=1e-12)
