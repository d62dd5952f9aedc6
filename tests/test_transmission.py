"""Tests of the driveline models: hand calculations, energy conservation, shift hysteresis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hevsize.components.transmission import (
    Clutch,
    Gearbox,
    Reduction,
    ShiftMap,
    geometric_ratios,
    progressive_ratios,
)
from hevsize.errors import InputError
from hevsize.units import RPM_TO_RAD_PER_S

# A five-speed manual with a 4.0 final drive, constant efficiency 0.95.
RATIOS = (3.5, 2.1, 1.4, 1.0, 0.8)
BOX = Gearbox(RATIOS, final_drive_ratio=4.0, efficiency_frac=0.95)
# Same box with a spin loss: 2 N m + 0.01 N m/(rad/s) at the input.
SPIN_BOX = Gearbox(
    RATIOS,
    final_drive_ratio=4.0,
    efficiency_frac=0.95,
    spin_loss_n_m=2.0,
    spin_loss_n_m_per_rad_per_s=0.01,
)


# --- speeds and ratios -------------------------------------------------------------------
def test_total_ratio_table_has_neutral_first() -> None:
    # 0 for neutral, then 3.5*4 = 14, 2.1*4 = 8.4, 1.4*4 = 5.6, 1*4 = 4, 0.8*4 = 3.2.
    np.testing.assert_allclose(BOX.total_ratios, [0.0, 14.0, 8.4, 5.6, 4.0, 3.2], rtol=1e-15)
    np.testing.assert_array_equal(BOX.gear_numbers, [1, 2, 3, 4, 5])


def test_input_speed_is_vectorised_over_gears() -> None:
    # 20 rad/s at the wheel: neutral 0; first 14*20 = 280; top 3.2*20 = 64 rad/s.
    speed = BOX.input_speed_rad_per_s(20.0, np.array([0, 1, 5]))
    np.testing.assert_allclose(speed, [0.0, 280.0, 64.0], rtol=1e-15)


def test_gear_out_of_range_is_an_error() -> None:
    with pytest.raises(IndexError):
        BOX.input_speed_rad_per_s(1.0, 6)
    with pytest.raises(IndexError):
        BOX.input_speed_rad_per_s(1.0, -1)


# --- torques: drive and overrun ------------------------------------------------------------
def test_input_torque_drive_hand_calculation() -> None:
    # Drive, 3rd gear (i = 5.6), T_w = 560 N m: T_in = 560 / (5.6 * 0.95) = 105.263 N m.
    torque = BOX.input_torque_n_m(560.0, 30.0, 3)
    assert float(torque) == pytest.approx(560.0 / (5.6 * 0.95), rel=1e-14)


def test_input_torque_overrun_hand_calculation() -> None:
    # Overrun, 3rd gear, T_w = -560 N m: T_in = -560 * 0.95 / 5.6 = -95.0 N m (the losses
    # reduce the torque recovered at the input).
    torque = BOX.input_torque_n_m(-560.0, 30.0, 3)
    assert float(torque) == pytest.approx(-95.0, rel=1e-14)


def test_input_torque_with_spin_loss_hand_calculation() -> None:
    # 1st gear (i = 14), wheel 10 rad/s -> input 140 rad/s; spin = 2 + 0.01*140 = 3.4 N m.
    # Drive 1400 N m: 1400/(14*0.95) + 3.4 = 105.263 + 3.4 = 108.663 N m.
    # Overrun -1400 N m: -1400*0.95/14 + 3.4 = -95 + 3.4 = -91.6 N m.
    torque = SPIN_BOX.input_torque_n_m(np.array([1400.0, -1400.0, 0.0]), 10.0, 1)
    expected = [1400.0 / (14 * 0.95) + 3.4, -91.6, 3.4]
    np.testing.assert_allclose(torque, expected, rtol=1e-13)


def test_spin_loss_is_zero_at_standstill() -> None:
    assert float(SPIN_BOX.input_torque_n_m(0.0, 0.0, 1)) == 0.0


def test_neutral_transmits_nothing() -> None:
    assert float(SPIN_BOX.input_torque_n_m(500.0, 10.0, 0)) == 0.0
    assert float(SPIN_BOX.loss_power_w(500.0, 10.0, 0)) == 0.0


def test_loss_power_hand_calculation() -> None:
    # Spin box, 1st gear, wheel 10 rad/s, T_w = 1400 N m -> P_w = 14 kW.
    # Drive loss: (1/0.95 - 1) * 14000 + 3.4 * 140 = 736.842 + 476 = 1212.842 W.
    # Overrun loss: (1 - 0.95) * 14000 + 476 = 700 + 476 = 1176 W.
    loss = SPIN_BOX.loss_power_w(np.array([1400.0, -1400.0]), 10.0, 1)
    np.testing.assert_allclose(loss, [14000.0 / 0.95 - 14000.0 + 476.0, 1176.0], rtol=1e-12)


@settings(max_examples=300, deadline=None)
@given(
    torque=st.floats(-3000.0, 3000.0, allow_nan=False),
    speed=st.floats(0.0, 250.0, allow_nan=False),
    gear=st.integers(0, len(RATIOS)),
)
def test_energy_audit_closes(torque: float, speed: float, gear: int) -> None:
    # Energy conservation: loss is exactly input power - wheel power, and never negative.
    p_in = SPIN_BOX.input_torque_n_m(torque, speed, gear) * SPIN_BOX.input_speed_rad_per_s(
        speed, gear
    )
    p_out = torque * speed if gear else 0.0
    loss = SPIN_BOX.loss_power_w(torque, speed, gear)
    assert float(loss) == float(p_in - p_out)
    assert float(loss) >= -1e-9 * (abs(p_out) + 1.0)


@settings(max_examples=200, deadline=None)
@given(
    torque=st.floats(-3000.0, 3000.0, allow_nan=False),
    speed=st.floats(0.1, 250.0, allow_nan=False),
    gear=st.integers(1, len(RATIOS)),
)
def test_loss_matches_closed_form(torque: float, speed: float, gear: int) -> None:
    # (1/eta - 1) P_w in drive, (1 - eta) |P_w| in overrun, plus T_spin * omega_in.
    p_w = torque * speed
    omega_in = SPIN_BOX.total_ratios[gear] * speed
    spin = (2.0 + 0.01 * omega_in) * omega_in
    mesh = (1 / 0.95 - 1) * p_w if p_w >= 0 else (1 - 0.95) * -p_w
    loss = float(SPIN_BOX.loss_power_w(torque, speed, gear))
    assert loss == pytest.approx(mesh + spin, rel=1e-9, abs=1e-6)


def test_reflected_inertia_per_gear() -> None:
    box = Gearbox((3.0, 1.0), input_inertia_kg_m2=(0.02, 0.01))
    np.testing.assert_array_equal(box.reflected_inertia_kg_m2(np.array([0, 1, 2])), [0, 0.02, 0.01])
    np.testing.assert_array_equal(BOX.reflected_inertia_kg_m2(np.array([1, 2])), [0.0, 0.0])


def test_min_drive_speeds_follow_gtr15_annex2() -> None:
    # UN GTR No. 15, Annex 2, 2(k), idle 800 rpm, rated 6000 rpm: 800 in first, 0.9 * 800 =
    # 720 in second, 800 + 0.125 * (6000 - 800) = 1450 rpm above second; neutral 0.
    idle, rated = 800.0 * RPM_TO_RAD_PER_S, 6000.0 * RPM_TO_RAD_PER_S
    table = BOX.min_drive_speeds_rad_per_s(idle, rated) / RPM_TO_RAD_PER_S
    np.testing.assert_allclose(table, [0.0, 800.0, 720.0, 1450.0, 1450.0, 1450.0], rtol=1e-12)
    # A given value replaces the GTR's above second ("higher values may be used").
    own = Gearbox(RATIOS, min_drive_speed_rad_per_s=1700.0 * RPM_TO_RAD_PER_S)
    np.testing.assert_allclose(
        own.min_drive_speeds_rad_per_s(idle, rated)[2:] / RPM_TO_RAD_PER_S,
        [720.0, 1700.0, 1700.0, 1700.0],
        rtol=1e-12,
    )
    # A one-speed box has only first gear's entry.
    np.testing.assert_allclose(
        Gearbox((2.0,)).min_drive_speeds_rad_per_s(idle, rated), [0.0, idle], rtol=1e-12
    )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"gear_ratios": (2.0, 3.0)}, "gear_ratios"),
        ({"gear_ratios": (2.0, 2.0)}, "gear_ratios"),
        ({"gear_ratios": (2.0, -1.0)}, "gear_ratios"),
        ({"gear_ratios": ()}, "gear_ratios"),
        ({"gear_ratios": (2.0,), "efficiency_frac": 1.2}, "efficiency_frac"),
        ({"gear_ratios": (2.0,), "final_drive_ratio": 0.0}, "final_drive_ratio"),
        ({"gear_ratios": (2.0,), "input_inertia_kg_m2": (0.1, 0.1)}, "input_inertia_kg_m2"),
        ({"gear_ratios": (2.0,), "min_drive_speed_rad_per_s": -1.0}, "min_drive_speed_rad_per_s"),
        (
            {"gear_ratios": (2.0,), "min_drive_speed_rad_per_s": math.inf},
            "min_drive_speed_rad_per_s",
        ),
    ],
)
def test_invalid_gearbox_names_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(InputError, match=field):
        Gearbox(**kwargs)  # type: ignore[arg-type]


# --- reduction ---------------------------------------------------------------------------
def test_reduction_is_a_one_gear_gearbox() -> None:
    # Ratio 9, eta 0.97: wheel 90 rad/s -> machine 810 rad/s; T_w = 900 N m ->
    # T_m = 900/(9*0.97) = 103.093 N m; regen -900 N m -> -900*0.97/9 = -97 N m.
    red = Reduction(9.0, efficiency_frac=0.97)
    assert float(red.input_speed_rad_per_s(90.0)) == pytest.approx(810.0)
    torque = red.input_torque_n_m(np.array([900.0, -900.0]), 90.0)
    np.testing.assert_allclose(torque, [900.0 / (9 * 0.97), -97.0], rtol=1e-14)
    # Loss in drive: P_w (1/0.97 - 1) = 81 kW * 0.030928 = 2505.15 W.
    assert float(red.loss_power_w(900.0, 90.0)) == pytest.approx(81000.0 * (1 / 0.97 - 1))


def test_invalid_reduction_is_an_error() -> None:
    with pytest.raises(InputError, match="gear_ratios"):
        Reduction(0.0)


# --- clutch --------------------------------------------------------------------------------
def test_clutch_slip_launch_hand_calculation() -> None:
    # Launch speed 1000 rpm = 104.72 rad/s. Gearbox input at 50 rad/s, 120 N m: the engine
    # stays at 104.72 rad/s, slip loss = 120 * (104.72 - 50) = 6566.4 W.
    launch = 1000.0 * RPM_TO_RAD_PER_S
    state = Clutch(launch).couple(np.array([50.0, 200.0]), np.array([120.0, 120.0]))
    np.testing.assert_allclose(state.engine_speed_rad_per_s, [launch, 200.0])
    np.testing.assert_allclose(state.slip_loss_power_w, [120.0 * (launch - 50.0), 0.0])
    # Energy: engine power = input power + slip loss.
    engine_power = state.engine_torque_n_m * state.engine_speed_rad_per_s
    np.testing.assert_allclose(engine_power, [120.0 * 50.0 + 120.0 * (launch - 50), 24000.0])
    assert state.feasible.all()


def test_slipping_clutch_cannot_brake() -> None:
    state = Clutch(100.0).couple(np.array([50.0, 150.0]), -30.0)
    np.testing.assert_array_equal(state.feasible, [False, True])


def test_open_clutch_transmits_nothing() -> None:
    state = Clutch(100.0).couple(150.0, 40.0, engaged=False)
    assert float(state.engine_torque_n_m) == 0.0
    assert float(state.slip_loss_power_w) == 0.0


# --- ratio series --------------------------------------------------------------------------
def test_geometric_series_by_hand() -> None:
    # 3.5 -> 0.8 in 5 gears: step = (3.5/0.8)^(1/4) = 4.375^0.25 = 1.446260.
    step = 4.375**0.25
    expected = [3.5, 3.5 / step, 3.5 / step**2, 3.5 / step**3, 0.8]
    np.testing.assert_allclose(geometric_ratios(3.5, 0.8, 5), expected, rtol=1e-14)
    assert 3.5 / step == pytest.approx(2.42005, rel=1e-5)


def test_progressive_series_against_published_formula() -> None:
    # Naunheimer et al. (2011) sec. 4.3: i_k = i_n phi1^(n-k) phi2^((n-k)(n-k-1)/2),
    # phi1 = (i_1/i_n / phi2^((n-1)(n-2)/2))^(1/(n-1)). 3.5 -> 0.8, n = 5, phi2 = 1.1:
    # phi1 = (4.375 / 1.1^6)^(1/4) = (4.375 / 1.771561)^0.25 = 1.253590.
    phi1 = (4.375 / 1.1**6) ** 0.25
    assert phi1 == pytest.approx(1.253590, rel=1e-6)
    expected = [0.8 * phi1 ** (5 - k) * 1.1 ** ((5 - k) * (4 - k) / 2) for k in range(1, 6)]
    ratios = progressive_ratios(3.5, 0.8, 5, 1.1)
    np.testing.assert_allclose(ratios, expected, rtol=1e-13)
    steps = np.array(ratios[:-1]) / np.array(ratios[1:])
    # Steps from the top: phi1, phi1*phi2, phi1*phi2^2, phi1*phi2^3.
    np.testing.assert_allclose(steps[::-1], phi1 * 1.1 ** np.arange(4), rtol=1e-13)


def test_progressive_with_unit_factor_is_geometric() -> None:
    np.testing.assert_allclose(
        progressive_ratios(3.5, 0.8, 5, 1.0), geometric_ratios(3.5, 0.8, 5), rtol=1e-14
    )


def test_series_reject_bad_input() -> None:
    with pytest.raises(InputError):
        geometric_ratios(0.8, 3.5, 5)
    with pytest.raises(InputError, match="progression"):
        progressive_ratios(3.5, 0.8, 5, 0.9)
    with pytest.raises(InputError, match="progression"):
        progressive_ratios(1.2, 1.0, 6, 1.3)  # spread too small for that progression


def test_feasible_gears_mask() -> None:
    # Wheel 20 rad/s: input speeds 280, 168, 112, 80, 64 rad/s; window [70, 200].
    mask = BOX.feasible_gears(np.array([20.0, 0.0]), 70.0, 200.0)
    assert mask.shape == (2, 5)
    np.testing.assert_array_equal(mask[0], [False, True, True, True, False])
    assert not mask[1].any()


# --- shift map -----------------------------------------------------------------------------
UP = 3000.0 * RPM_TO_RAD_PER_S
DOWN = 1500.0 * RPM_TO_RAD_PER_S
FLAT_MAP = ShiftMap((0.0, 1.0), (UP, UP), (DOWN, DOWN))


def test_shift_map_hysteresis_up_then_down() -> None:
    # Wheel speed ramps 0 -> 110 -> 0 rad/s in 0.01 rad/s steps at constant load.
    # Upshift g -> g+1 when omega_w * i_{g+1} > 314.16 rad/s: at omega_w > UP / i_{g+1}.
    # Downshift g -> g-1 when omega_w * i_g < 157.08 rad/s: at omega_w < DOWN / i_g.
    rising = np.arange(0.0, 110.0, 0.01)
    speed = np.concatenate((rising, rising[::-1]))
    gears = FLAT_MAP.select_gears(speed, 0.5, BOX)
    changes = np.flatnonzero(np.diff(gears)) + 1
    # Four upshifts then four downshifts, no chattering.
    np.testing.assert_array_equal(np.diff(gears)[changes - 1], [1, 1, 1, 1, -1, -1, -1, -1])
    ratios = BOX.total_ratios
    # Up: 314.159/8.4 = 37.40, /5.6 = 56.10, /4.0 = 78.54, /3.2 = 98.17 rad/s.
    # Down: 157.080/3.2 = 49.09, /4.0 = 39.27, /5.6 = 28.05, /8.4 = 18.70 rad/s.
    up_at = [UP / ratios[g + 1] for g in (1, 2, 3, 4)]
    down_at = [DOWN / ratios[g] for g in (5, 4, 3, 2)]
    np.testing.assert_allclose(up_at, [37.3999, 56.0999, 78.5398, 98.1748], rtol=1e-5)
    np.testing.assert_allclose(down_at, [49.0874, 39.2699, 28.0499, 18.6999], rtol=1e-5)
    for index, threshold in enumerate(up_at):
        assert speed[changes[index]] == pytest.approx(threshold, abs=0.011)
        assert speed[changes[index] - 1] <= threshold
    for index, threshold in enumerate(down_at):
        assert speed[changes[4 + index]] == pytest.approx(threshold, abs=0.011)
    # Hysteresis: each upshift g -> g+1 happens above the speed of the g+1 -> g downshift.
    assert all(u > d for u, d in zip(up_at, down_at[::-1], strict=True))


def test_shift_map_load_raises_shift_speed() -> None:
    # Upshift line 2000 rpm at no load, 4000 rpm at full load; halfway = 3000 rpm.
    sm = ShiftMap(
        (0.0, 1.0),
        (2000 * RPM_TO_RAD_PER_S, 4000 * RPM_TO_RAD_PER_S),
        (1000 * RPM_TO_RAD_PER_S, 2000 * RPM_TO_RAD_PER_S),
    )
    assert float(sm.upshift_speed(0.5)) == pytest.approx(3000 * RPM_TO_RAD_PER_S)
    speed = np.linspace(0.0, 40.0, 4001)
    light = sm.select_gears(speed, 0.0, BOX)
    heavy = sm.select_gears(speed, 1.0, BOX)
    first_upshift_light = speed[np.argmax(light > 1)]
    first_upshift_heavy = speed[np.argmax(heavy > 1)]
    # 2->: light at 209.44/8.4 = 24.93 rad/s; heavy at 418.88/8.4 = 49.87 (beyond 40: none).
    assert first_upshift_light == pytest.approx(2000 * RPM_TO_RAD_PER_S / 8.4, abs=0.011)
    assert (heavy == 1).all() and first_upshift_heavy == 0.0


def test_select_gears_batches_designs() -> None:
    speed = np.linspace(0.0, 50.0, 500)
    batch = FLAT_MAP.select_gears(np.stack((speed, speed[::-1])), 0.5, BOX)
    assert batch.shape == (2, 500)
    np.testing.assert_array_equal(batch[0], FLAT_MAP.select_gears(speed, 0.5, BOX))


def test_standstill_returns_to_first_gear() -> None:
    speed = np.array([0.0, 40.0, 40.0, 0.0, 5.0])
    gears = FLAT_MAP.select_gears(speed, 0.5, BOX, initial_gear=3)
    assert gears[0] == 1 and gears[3] == 1


def test_shift_map_requires_hysteresis() -> None:
    with pytest.raises(InputError):
        ShiftMap((0.0, 1.0), (300.0, 300.0), (300.0, 200.0))


def test_geometric_step_value() -> None:
    # Sanity check of the reference number used in the docs.
    assert math.isclose((3.5 / 0.8) ** 0.25, 1.44626, rel_tol=1e-5)
