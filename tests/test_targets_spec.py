"""The targets file: examples load, units convert, mistakes become one-line errors."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from hevsize import units
from hevsize.errors import InputError
from hevsize.spec.targets import load_targets_file
from hevsize.vehicle import Architecture

SPECS = Path(__file__).parents[1] / "requirements_specs"
EXAMPLE = {
    "name": "x",
    "architecture": "p2_p4_phev",
    "glider": {
        "mass_kg": 1600,
        "cd": 0.3,
        "frontal_area_m2": 2.5,
        "crr": 0.01,
        "tyre_radius_m": 0.35,
    },
    "targets": {
        "accel_0_100_kph_s": 7.0,
        "top_speed_kph": 200,
        "grade_sustained": {"percent": 6, "speed_kph": 90},
        "grade_peak": {"percent": 20, "speed_kph": 30, "duration_s": 60},
        "start_grade_percent": 30,
        "ev_range": {"km": 50, "cycle": "udds"},
    },
}


def write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_issue_example_converts_to_si(tmp_path: Path) -> None:
    t = load_targets_file(write(tmp_path, EXAMPLE)).to_design_targets()
    assert t.architecture is Architecture.p2_p4 and t.plug_in
    assert t.acceleration is not None and t.acceleration.final_speed_m_per_s == 100 / 3.6
    assert t.top_speed_m_per_s == pytest.approx(200 / 3.6)
    assert t.grade_sustained is not None and t.grade_sustained.engine_only
    assert math.isinf(t.grade_sustained.duration_s) and t.grade_sustained.loaded
    assert t.grade_peak is not None and t.grade_peak.grade_frac == pytest.approx(0.20)
    assert not t.grade_peak.engine_only and t.grade_peak.duration_s == 60.0
    assert t.start_grade_frac == pytest.approx(0.30)
    assert t.ev_range is not None and t.ev_range.range_m == 50e3
    assert t.glider.mass_kg == 1600 and t.traction.tyre_road_friction == 0.9


@pytest.mark.parametrize(
    ("key", "speed_m_per_s"),
    [("accel_0_97_kph_s", 97 * units.KPH_TO_M_PER_S), ("accel_0_60_mph_s", 26.8224)],
)
def test_other_acceleration_speeds(tmp_path: Path, key: str, speed_m_per_s: float) -> None:
    data = {**EXAMPLE, "targets": {key: 9.0}}
    t = load_targets_file(write(tmp_path, data)).to_design_targets()
    assert t.acceleration is not None
    assert t.acceleration.final_speed_m_per_s == pytest.approx(speed_m_per_s, rel=1e-12)


def test_budget_and_window_units(tmp_path: Path) -> None:
    data = {
        **EXAMPLE,
        "targets": {
            "ev_range": {"km": 40, "cycle": "udds", "soc_window_pct": [15, 90]},
            "energy_budget": {"wh_per_km": 370},
            "fuel_budget": {"l_per_100km": 5, "cycle": "hwfet"},
        },
    }
    t = load_targets_file(write(tmp_path, data)).to_design_targets()
    assert t.energy_budget is not None and t.energy_budget.limit == pytest.approx(1332.0)
    assert t.energy_budget.cycle == "combined"
    assert t.fuel_budget is not None and t.fuel_budget.limit == pytest.approx(5e-8)
    assert (t.options.soc_min_frac, t.options.soc_max_frac) == pytest.approx((0.15, 0.90))


def test_min_drive_speed_reaches_the_options(tmp_path: Path) -> None:
    data = {**EXAMPLE, "design": {"min_drive_speed_rpm": 1200}}
    t = load_targets_file(write(tmp_path, data)).to_design_targets()
    assert t.options.min_drive_speed_rad_per_s == pytest.approx(1200 * units.RPM_TO_RAD_PER_S)
    default = load_targets_file(write(tmp_path, EXAMPLE)).to_design_targets()
    assert default.options.min_drive_speed_rad_per_s is None


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"targets": {"acel_0_100_kph_s": 7}}, "targets.acel_0_100_kph_s: unknown field"),
        ({"targets": {"accel_0_100_kph_s": 7, "accel_0_97_kph_s": 7}}, "at most one of"),
        ({"targets": {"accel_0_100_kph_s": -1}}, "must be greater than 0"),
        ({"targets": {"ev_range": {"km": 50, "cycle": "nyc"}}}, "unknown cycle 'nyc'"),
        ({"architecture": "p3"}, "architecture"),
        ({"design": {"margins_pct": {"accel": 2}}}, "unknown target accel"),
    ],
)
def test_errors_are_one_line_per_problem(tmp_path: Path, change: dict, message: str) -> None:
    with pytest.raises(InputError) as error:
        load_targets_file(write(tmp_path, {**EXAMPLE, **change}))
    assert message in str(error.value)
    assert all(line.startswith(str(tmp_path)) for line in error.value.problems)


def test_gross_mass_is_rejected(tmp_path: Path) -> None:
    glider = {**EXAMPLE["glider"], "gross_mass_kg": 2500}
    with pytest.raises(InputError, match=r"design\.payload_kg"):
        load_targets_file(write(tmp_path, {**EXAMPLE, "glider": glider}))


@pytest.mark.parametrize("path", sorted(SPECS.glob("targets_*.yaml")), ids=lambda p: p.stem)
def test_example_files_load(path: Path) -> None:
    assert load_targets_file(path).to_design_targets().given()


def _targets_problem(tmp_path, text: str) -> str:  # type: ignore[no-untyped-def]
    import pytest as _pytest

    from hevsize.errors import InputError
    from hevsize.spec.targets import load_targets_file

    path = tmp_path / "t.yaml"
    path.write_text(text, encoding="utf-8")
    with _pytest.raises(InputError) as caught:
        load_targets_file(path)
    (problem,) = caught.value.problems
    return problem


GLIDER_LINE = (
    "glider: {mass_kg: 1200, cd: 0.3, frontal_area_m2: 2.2, crr: 0.01, tyre_radius_m: 0.3}\n"
)


def test_targets_that_do_not_fit_the_architecture_are_rejected(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bev = "name: x\narchitecture: bev\n" + GLIDER_LINE
    assert "a BEV burns no fuel" in _targets_problem(
        tmp_path, bev + "targets: {fuel_budget: {l_per_100km: 3, cycle: combined}}\n"
    )
    conventional = "name: x\narchitecture: conventional\n" + GLIDER_LINE
    assert "has no traction battery" in _targets_problem(
        tmp_path, conventional + "targets: {ev_range: {km: 40, cycle: udds}}\n"
    )
    assert "give at least one target" in _targets_problem(tmp_path, bev + "targets: {}\n")


def test_design_shares_that_leave_a_machine_without_power_are_bad_input(tmp_path) -> None:  # type: ignore[no-untyped-def]
    # They passed validation and came back as an "infeasible" verdict (exit 1) quoting an
    # internal name: "architecture p2 needs a 'p2_motor' section".
    top = "targets: {top_speed_kph: 150}\n"
    p2 = "name: x\narchitecture: p2\n" + GLIDER_LINE + top
    problem = _targets_problem(tmp_path, p2 + "design: {electric_power_pct: 0}\n")
    assert problem.endswith(
        "design.electric_power_pct: a p2 hybrid needs electric power; "
        "give a share above 0 (or a conventional architecture)"
    )
    both = "name: x\narchitecture: p2_p4\n" + GLIDER_LINE + top
    for pct in (0, 100):
        problem = _targets_problem(tmp_path, both + f"design: {{rear_machine_pct: {pct}}}\n")
        assert "design.rear_machine_pct: a P2 + P4 hybrid has a machine on each axle" in problem


def test_margins_must_lie_in_0_to_100_percent(tmp_path) -> None:  # type: ignore[no-untyped-def]
    text = (
        "name: x\narchitecture: bev\n" + GLIDER_LINE + "targets: {top_speed_kph: 150}\n"
        "design: {margins_pct: {acceleration: -60}}\n"
    )
    assert "acceleration must be >= 0 and < 100" in _targets_problem(tmp_path, text)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"targets": {"accel_0_100_kph_s": True}}, "must be a number (got true)"),
        (
            {"targets": {"grade_sustained": {"percnt": 6, "speed_kph": 90}}},
            "targets.grade_sustained.percnt: unknown field (did you mean 'percent'?)",
        ),
        (
            {"targets": {"top_speed_kph": 150}, "design": {"margins_pct": {"top_speed_kph": -50}}},
            "design: margins_pct: unknown target top_speed_kph (did you mean 'top_speed'?); valid",
        ),
        (
            {"design": {"soc_window_pct": [True, 90]}},
            "design.soc_window_pct.0: must be a number (got true)",
        ),
        ({"design": {"nominal_voltage_v": 3}}, "design.nominal_voltage_v: must be greater than 10"),
    ],
)
def test_types_names_and_bounds(tmp_path: Path, change: dict, message: str) -> None:
    with pytest.raises(InputError) as error:
        load_targets_file(write(tmp_path, {**EXAMPLE, **change}))
    assert all(line.startswith(f"{tmp_path / 't.yaml'}: ") for line in error.value.problems)
    assert any(message in line for line in error.value.problems)


def test_soc_windows_are_lists_in_yaml(tmp_path: Path) -> None:
    data = {**EXAMPLE, "design": {"soc_window_pct": [20, 85]}, "targets": {"top_speed_kph": 180}}
    options = load_targets_file(write(tmp_path, data)).to_design_targets().options
    assert (options.soc_min_frac, options.soc_max_frac) == pytest.approx((0.20, 0.85))


def test_road_load_stays_positive_up_to_the_top_speed_target(tmp_path: Path) -> None:
    # 75 - 1.75 v + 0.01 v^2 [N, m/s] first reaches 0 at v = (1.75 - sqrt(1.75^2 - 4 x 75
    # x 0.01)) / 0.02 = 75 m/s = 270 km/h: fine for a 200 km/h target, not a 300 km/h one.
    glider = {
        "mass_kg": 1600,
        "tyre_radius_m": 0.35,
        "f0_n": 75,
        "f1_n_per_m_per_s": -1.75,
        "f2_n_per_m2_per_s2": 0.01,
    }
    data = {**EXAMPLE, "glider": glider, "targets": {"top_speed_kph": 200}}
    assert load_targets_file(write(tmp_path, data)).targets.top_speed_kph == 200
    data["targets"] = {"top_speed_kph": 300}
    with pytest.raises(InputError) as error:
        load_targets_file(write(tmp_path, data))
    assert error.value.problems == (
        f"{tmp_path / 't.yaml'}: glider: road load F0 + F1 v + F2 v^2 is not positive at "
        "270.0 km/h: it must stay > 0 from 0 to 300 km/h (targets.top_speed_kph); "
        "check f1_n_per_m_per_s",
    )


def test_a_vehicle_file_is_named_as_such() -> None:
    path = SPECS / "vehicle_p2_mild48_compact.yaml"
    with pytest.raises(InputError) as error:
        load_targets_file(path)
    assert error.value.problems == (
        f"{path}: this is a vehicle file; use `hevsize evaluate`, `performance` or `design`",
    )


def test_a_diesel_engine_map_burns_diesel_unless_told_otherwise(tmp_path: Path) -> None:
    # The default fuel was E10 whatever the map: a diesel map then gave the verdict
    # "infeasible" from deep in the sizing instead of a bad-input line.
    data = yaml.safe_load((SPECS / "targets_p2_hybrid_sedan.yaml").read_text())
    data["design"] = {"engine_map": "ci67"}
    path = tmp_path / "diesel.yaml"
    path.write_text(yaml.safe_dump(data))
    assert load_targets_file(path).to_design_targets().options.fuel_name == "diesel_ulsd"
    data["design"] = {"engine_map": "si95"}
    path.write_text(yaml.safe_dump(data))
    assert load_targets_file(path).to_design_targets().options.fuel_name == "gasoline_e10"
    data["design"] = {"engine_map": "ci67", "fuel": "gasoline_e10"}
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError, match="design: fuel 'gasoline_e10' does not suit engine_map"):
        load_targets_file(path)
