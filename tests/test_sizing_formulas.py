"""Analytic sizing formulas against hand calculations (numbers written out below).

Common glider unless stated: m = 1500 kg, no rotating mass, C_rr = 0.01, C_d A = 0.3 x 2.2
= 0.66 m², ρ = 1.225 kg/m³, g = 9.80665 m/s².
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hevsize import units
from hevsize.roadload import Glider
from hevsize.sizing import formulas as f
from hevsize.vehicle import Traction

KPH = units.KPH_TO_M_PER_S
G = units.STANDARD_GRAVITY_M_PER_S2


@pytest.fixture
def glider() -> Glider:
    return Glider(mass_kg=1500.0, tyre_radius_m=0.3, crr=0.01, cd=0.3, frontal_area_m2=2.2)


def drag_free(mass_kg: float = 1500.0, gross_mass_kg: float | None = None) -> Glider:
    return Glider(
        mass_kg=mass_kg,
        gross_mass_kg=gross_mass_kg,
        tyre_radius_m=0.3,
        crr=0.0,
        cd=0.0,
        frontal_area_m2=2.2,
    )


TRACTION = Traction(
    wheelbase_m=2.7, cg_height_m=0.55, front_axle_load_frac=0.6, tyre_road_friction=0.9
)


def test_acceleration_power_hand_calculation(glider: Glider) -> None:
    # v_f = 100 km/h = 27.7778 m/s, v_b = 40 km/h = 11.1111 m/s, t_a = 10 s, eta = 0.9:
    # inertia  1500 (27.7778² + 11.1111²) / (2·10) = 1500 · 895.062 / 20 = 67 129.6 W
    # rolling  (2/3) 1500 · 9.80665 · 0.01 · 27.7778               =  2 724.1 W
    # aero     (1/5) 1.225 · 0.66 · 27.7778³ = 0.1617 · 21 433.5     =  3 465.8 W
    # P = (67 129.6 + 2 724.1 + 3 465.8) / 0.9 = 73 319.5 / 0.9      = 81 466 W
    power = f.acceleration_power_w(
        glider, 100 * KPH, 10.0, base_speed_m_per_s=40 * KPH, efficiency_frac=0.9
    )
    assert float(power) == pytest.approx(81_466.1, abs=0.5)


def test_ehsani_power_close_to_exact_two_regime_integral(glider: Glider) -> None:
    # The closed form averages the road load over a pure constant-power motion; the exact
    # integral differs by < 1 % for a car (here 81 466 W vs 81 083 W, 0.47 %).
    kwargs = dict(base_speed_m_per_s=40 * KPH, efficiency_frac=0.9)
    closed = float(f.acceleration_power_w(glider, 100 * KPH, 10.0, **kwargs))
    exact = float(f.acceleration_power_w(glider, 100 * KPH, 10.0, model="exact", **kwargs))
    assert exact == pytest.approx(closed, rel=0.01)
    assert exact != pytest.approx(closed, rel=1e-4)  # the two models really differ
    time = f.ideal_acceleration_time_s(glider, exact, 100 * KPH, **kwargs)
    assert time == pytest.approx(10.0, abs=1e-4)


def test_acceleration_power_without_road_load_is_kinematic() -> None:
    # No road load, eta = 1: P = m (v_f² + v_b²) / (2 t) = 1500 (400 + 100)/(2·8) = 46 875 W
    power = f.acceleration_power_w(drag_free(), 20.0, 8.0, base_speed_m_per_s=10.0)
    assert float(power) == pytest.approx(46_875.0, rel=1e-12)


def test_tighter_acceleration_target_never_needs_less_power(glider: Glider) -> None:
    times = np.linspace(4.0, 20.0, 33)
    power = f.acceleration_power_w(glider, 100 * KPH, times, base_speed_m_per_s=40 * KPH)
    assert np.all(np.diff(power) < 0.0)  # longer time -> less power
    speeds = np.linspace(60.0, 160.0, 21) * KPH
    power = f.acceleration_power_w(glider, speeds, 10.0, base_speed_m_per_s=40 * KPH)
    assert np.all(np.diff(power) > 0.0)  # higher target speed -> more power


def test_unknown_model_lists_valid_names(glider: Glider) -> None:
    with pytest.raises(ValueError, match="ehsani, exact"):
        f.acceleration_power_w(glider, 27.0, 10.0, base_speed_m_per_s=10.0, model="bogus")


def test_passing_time_without_road_load_is_energy_balance() -> None:
    # 80-120 km/h with 60 kW at eta 0.9: ½ m (33.333² − 22.222²) = 750 · 617.284 = 462 963 J
    # t = 462 963 / (0.9 · 60 000) = 8.5734 s
    time = f.passing_time_s(drag_free(), 60_000.0, 80 * KPH, 120 * KPH, efficiency_frac=0.9)
    assert float(time) == pytest.approx(8.5734, abs=1e-4)
    power = f.passing_power_w(drag_free(), 80 * KPH, 120 * KPH, 8.5734, efficiency_frac=0.9)
    assert float(power) == pytest.approx(60_000.0, rel=1e-4)


def test_passing_time_road_load_correction_against_exact(glider: Glider) -> None:
    closed = float(f.passing_time_s(glider, 60_000.0, 80 * KPH, 120 * KPH, efficiency_frac=0.9))
    exact = f.ideal_acceleration_time_s(
        glider,
        60_000.0,
        120 * KPH,
        initial_speed_m_per_s=80 * KPH,
        base_speed_m_per_s=0.0,
        efficiency_frac=0.9,
    )
    assert closed == pytest.approx(exact, rel=0.01)  # 11.43 s vs 11.52 s
    assert float(f.passing_time_s(glider, 1_000.0, 80 * KPH, 120 * KPH)) == math.inf


def test_top_speed_power_hand_calculation(glider: Glider) -> None:
    # v = 50 m/s: rolling 1500·9.80665·0.01 = 147.100 N; aero ½·1.225·0.66·2500 = 1010.625 N
    # P = (147.100 + 1010.625) · 50 / 0.9 = 64 318.0 W
    power = f.top_speed_power_w(glider, 50.0, efficiency_frac=0.9)
    assert float(power) == pytest.approx((147.09975 + 1010.625) * 50.0 / 0.9, rel=1e-12)


def test_grade_power_uses_gross_mass() -> None:
    g = Glider(
        mass_kg=1500.0,
        gross_mass_kg=1800.0,
        tyre_radius_m=0.3,
        crr=0.01,
        cd=0.3,
        frontal_area_m2=2.2,
    )
    # 6 % at 20 m/s: cos = 1/√1.0036 = 0.998205, sin = 0.059892
    # 1800·9.80665·(0.01·0.998205 + 0.059892) = 17 651.97 · 0.0698741 = 1 233.42 N
    # aero ½·1.225·0.66·400 = 161.70 N;  P = (1 233.42 + 161.70)·20 / 0.95 = 29 371 W
    power = f.grade_power_w(g, 20.0, 0.06, efficiency_frac=0.95)
    assert float(power) == pytest.approx(29_371.0, rel=2e-4)


def test_start_grade_wheel_torque_hand_calculation() -> None:
    g = Glider(
        mass_kg=1500.0,
        gross_mass_kg=1800.0,
        tyre_radius_m=0.3,
        crr=0.01,
        cd=0.3,
        frontal_area_m2=2.2,
    )
    # 30 %: cos = 0.957826, sin = 0.287348; 1800·9.80665·(0.00957826 + 0.287348)
    # = 17 651.97 · 0.296926 = 5 241.33 N; × 0.3 m = 1 572.4 N m
    torque = f.start_grade_wheel_torque_n_m(g, 0.3)
    assert float(torque) == pytest.approx(1_572.4, abs=0.1)


@pytest.mark.parametrize(
    ("driven", "expected_n"),
    [
        # FWD: μ m g (b/L)/(1 + μ h/L) = 0.9·14 709.975·0.6/(1 + 0.9·0.55/2.7)
        #    = 7 943.39/1.183333 = 6 712.7 N
        ("front", 6_712.7),
        # RWD: μ m g (1 − b/L)/(1 − μ h/L) = 5 295.59/0.816667 = 6 484.4 N
        ("rear", 6_484.4),
        # AWD: μ m g = 13 239.0 N
        ("both", 13_239.0),
    ],
)
def test_traction_limit_with_weight_transfer_hand(driven: str, expected_n: float) -> None:
    force = float(f.traction_limited_force_n(1500.0, TRACTION, driven))
    assert force == pytest.approx(expected_n, abs=0.1)
    # consistency: at a = F/m the driven axle sits exactly at μ N
    front, rear = f.axle_normal_loads_n(1500.0, TRACTION, accel_m_per_s2=force / 1500.0)
    limit = {"front": front, "rear": rear, "both": front + rear}[driven]
    assert force == pytest.approx(0.9 * float(limit), rel=1e-12)


def test_infeasible_0_100_in_2_s_reports_minimum_time() -> None:
    # AWD on μ = 0.9: a_max = 0.9 · 9.80665 = 8.826 m/s²; t_min = 27.778/8.826 = 3.147 s
    check = f.check_acceleration_traction(drag_free(), TRACTION, "both", 100 * KPH, 2.0)
    assert not check.feasible
    assert check.binding_constraint == "traction"
    assert check.min_time_s == pytest.approx(27.7778 / 8.82599, abs=1e-3)
    assert f.check_acceleration_traction(drag_free(), TRACTION, "both", 100 * KPH, 6.0).feasible


def test_gear_ratio_formulas_hand() -> None:
    # top: 600 rad/s · 0.3 m / 55.556 m/s = 3.24
    assert f.top_overall_ratio(600.0, 0.3, 200 * KPH) == pytest.approx(3.24, rel=1e-12)
    # first: 5 241.33 N · 0.3 / (200 N m · 3.9 · 0.95) = 1 572.40 / 741 = 2.1220
    assert f.first_gear_ratio(5241.33, 0.3, 200.0, 3.9, efficiency_frac=0.95) == pytest.approx(
        2.1220, abs=1e-4
    )
    # e-axle: 1200 rad/s · 0.3 / 50 m/s = 7.2
    assert f.reduction_ratio_for_top_speed(1200.0, 0.3, 50.0) == pytest.approx(7.2)
    # geometric 3.5 -> 0.8 in 5 gears: step 4.375^(1/4) = 1.44626
    series = f.gear_ratio_series(3.5, 0.8, 5)
    assert series[1] == pytest.approx(3.5 / 1.44626, rel=1e-5)
    assert f.gear_ratio_series(3.5, 0.8, 5, progression=1.1)[1] != pytest.approx(series[1])


def test_battery_energy_and_power_hand() -> None:
    # 50 km at 150 Wh/km = 7.5 kWh = 27.0 MJ usable; window 0.8 -> 33.75 MJ
    usable = f.battery_usable_energy_j(50_000.0, 150.0 * units.WH_TO_J / units.KM_TO_M)
    assert usable == pytest.approx(27.0e6)
    assert f.battery_total_energy_j(usable, 0.8) == pytest.approx(33.75e6)
    # 50 kW/0.90 + 80 kW/0.95 + 0.7 kW = 55 555.6 + 84 210.5 + 700 = 140 466.1 W
    power = f.battery_power_w([50e3, 80e3], [0.90, 0.95], aux_power_w=700.0)
    assert power == pytest.approx(140_466.1, abs=0.1)


def test_mass_closure_converges_to_hand_fixed_point() -> None:
    # m = 1200 + 0.2 m + 100  ->  m = 1300/0.8 = 1625 kg
    result = f.close_mass(1200.0, lambda m: 0.2 * m + 100.0, tol_kg=1e-6)
    assert result.converged
    assert result.mass_kg == pytest.approx(1625.0, abs=1e-5)
    assert result.gain == pytest.approx(0.2, rel=1e-6)


def test_mass_spiral_is_a_verdict_not_an_exception() -> None:
    result = f.close_mass(1200.0, lambda m: 1.1 * m)
    assert result.verdict is f.MassVerdict.mass_spiral
    assert "spiral" in result.message
    infeasible = f.close_mass(1200.0, lambda m: math.nan)
    assert infeasible.verdict is f.MassVerdict.component_infeasible
    # Past the limit (10 x the glider) in the first step: no gain estimate yet, and the
    # message read "gain nan kg/kg".
    at_once = f.close_mass(1200.0, lambda m: 20.0 * m)
    assert at_once.verdict is f.MassVerdict.mass_spiral
    assert "nan" not in at_once.message and "past the mass limit at once" in at_once.message


# --- allocation and storage formulas (hevsize.sizing.allocation, .storage) ----------------

from hevsize.components.battery import BatteryPack, load_cell  # noqa: E402
from hevsize.sizing import allocation as al  # noqa: E402
from hevsize.sizing import storage as st  # noqa: E402


def test_traction_limited_acceleration_power_hand_calculation() -> None:
    # Drag-free 1500 kg, 0-100 km/h (27.778 m/s) in 10 s, tyre limit 6000 N, eta = 1:
    # A = 1500 * 771.605 / 20 = 57 870.4 W;  B = 1500 / (2 * 10 * 6000²) = 2.08333e-6 1/W
    # P = (1 - sqrt(1 - 4 A B)) / (2 B) = (1 - sqrt(0.517747)) / 4.16667e-6 = 67 309 W
    # check: v_b = P / F = 11.218 m/s; t = m (v_f² + v_b²) / (2 P) = 10.000 s
    power = al.acceleration_power_traction_w(drag_free(), 100 * KPH, 10.0, traction_force_n=6000.0)
    assert power == pytest.approx(67_309.0, rel=2e-4)
    v_b = power / 6000.0
    assert 1500.0 * ((100 * KPH) ** 2 + v_b**2) / (2.0 * power) == pytest.approx(10.0, rel=1e-9)


def test_traction_limited_power_source_corner_and_full_traction() -> None:
    # A source whose own corner (20 m/s) lies above eta P / F gives the plain two-regime form.
    glider = drag_free()
    plain = float(f.acceleration_power_w(glider, 100 * KPH, 10.0, base_speed_m_per_s=20.0))
    assert al.acceleration_power_traction_w(
        glider, 100 * KPH, 10.0, traction_force_n=20_000.0, source_base_speed_m_per_s=20.0
    ) == pytest.approx(plain)
    # 0-100 km/h in 4 s on 6000 N: no real root, the whole run is at the tyre limit:
    # P = F v_f = 6000 * 27.778 = 166 667 W
    assert al.acceleration_power_traction_w(
        glider, 100 * KPH, 4.0, traction_force_n=6000.0
    ) == pytest.approx(166_666.7, rel=1e-6)


def test_start_grade_machine_power_hand_calculation() -> None:
    # F = 5000 N, v_max = 50 m/s, base/max = 1/3, eta = 0.97: P = 5000 * 50 / 3 / 0.97
    power = al.start_grade_machine_power_w(5000.0, 50.0, 1.0 / 3.0, efficiency_frac=0.97)
    assert power == pytest.approx(85_910.65, rel=1e-6)


def test_hybrid_power_split() -> None:
    # h = 0.4 of 200 kW peak: engine max(100, 120) = 120 kW, electric max(80, 80, 0) = 80 kW
    assert al.hybrid_power_split_w(200e3, 100e3, 0.4) == pytest.approx((120e3, 80e3))
    # a 150 kW sustained load sets the engine; the machines keep h P_peak = 80 kW
    assert al.hybrid_power_split_w(200e3, 150e3, 0.4) == pytest.approx((150e3, 80e3))
    # an EV top speed needing 90 kW raises the machines
    assert al.hybrid_power_split_w(200e3, 100e3, 0.4, ev_power_w=90e3)[1] == 90e3


def test_series_engine_power_hand_calculation() -> None:
    # (40 000 / (0.97 * 0.92) + 700) / 0.92 = (44 822.5 + 700) / 0.92 = 49 481.0 W
    power = al.series_engine_power_w(
        40e3,
        reduction_efficiency_frac=0.97,
        traction_efficiency_frac=0.92,
        generator_efficiency_frac=0.92,
        aux_power_w=700.0,
    )
    assert power == pytest.approx(49_481.0, rel=1e-4)


def test_effective_base_speed() -> None:
    # sqrt((100 * 10² + 50 * 20²) / 150) = sqrt(200) = 14.142 m/s
    speed = al.effective_base_speed_m_per_s((100.0, 50.0), (10.0, 20.0))
    assert speed == pytest.approx(math.sqrt(200.0))


def test_storage_formulas() -> None:
    cell = load_cell("li7")
    one = float(BatteryPack(cell, 10, 1).max_discharge_power_w(0.5))
    assert st.parallel_strings_for_power(cell, 10, 2.5 * one, 0.5) == 3
    assert st.parallel_strings_for_power(cell, 10, 2.0 * one, 0.5) == 2
    assert st.assist_energy_j(1000.0, 60.0) == 60_000.0
    assert st.window_share_frac(0.5, 0.2, 0.8) == pytest.approx(0.5)
    # 100 km at 5 L/100 km = 5e-8 m³/m: 5 L
    assert st.fuel_tank_volume_m3(100e3, 5e-8) == pytest.approx(5e-3)
