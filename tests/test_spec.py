"""YAML specification files: validation messages and conversion to SI core objects."""

import math
from pathlib import Path

import pytest
import yaml

from hevsize import spec, units
from hevsize.errors import InputError

SPECS = Path(__file__).resolve().parents[1] / "requirements_specs"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "car.yaml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD = """\
name: test car
glider:
  mass_kg: 1500
  tyre_radius_m: 0.3
  cd: 0.3
  frontal_area_m2: 2.2
  crr: 0.01
"""


def _problems(path: Path) -> tuple[str, ...]:
    with pytest.raises(InputError) as caught:
        spec.load_glider_file(path)
    return caught.value.problems


def test_good_file_converts_to_si(tmp_path: Path) -> None:
    glider = spec.load_glider_file(_write(tmp_path, GOOD + "  head_wind_kph: 36\n  grade_pct: 5\n"))
    g = glider.glider.to_glider()
    assert g.mass_kg == 1500 and g.gross_mass_kg == 1500
    assert g.air_density_kg_per_m3 == units.STANDARD_AIR_DENSITY_KG_PER_M3
    assert math.isclose(g.head_wind_m_per_s, 10.0, rel_tol=1e-15)  # 36 km/h = 10 m/s
    assert g.grade_frac == pytest.approx(0.05, rel=1e-15)


def test_nonpositive_mass_names_file_field_and_bound(tmp_path: Path) -> None:
    path = _write(tmp_path, GOOD.replace("mass_kg: 1500", "mass_kg: -3"))
    assert _problems(path) == (f"{path}: glider.mass_kg: must be at least 100",)


def test_misspelt_key_is_an_error_with_a_suggestion(tmp_path: Path) -> None:
    path = _write(
        tmp_path, GOOD.replace("crr:", "ccr:").replace("ccr: 0.01", "ccr: 0.01\n  crr: 0.01")
    )
    problems = _problems(path)
    assert problems == (f"{path}: glider.ccr: unknown field (did you mean 'crr'?)",)


def test_two_road_load_forms_are_rejected(tmp_path: Path) -> None:
    path = _write(tmp_path, GOOD + "  f0_n: 150\n  f2_n_per_m2_per_s2: 0.4\n")
    (problem,) = _problems(path)
    assert problem.startswith(f"{path}: glider: give the road load in exactly one form")


def test_incomplete_road_load_form_names_the_missing_field(tmp_path: Path) -> None:
    path = _write(tmp_path, GOOD.replace("  crr: 0.01\n", ""))
    (problem,) = _problems(path)
    assert "is missing crr" in problem


def test_missing_field_and_non_number(tmp_path: Path) -> None:
    path = _write(tmp_path, GOOD.replace("  tyre_radius_m: 0.3\n", "").replace("1500", "heavy"))
    assert set(_problems(path)) == {
        f"{path}: glider.tyre_radius_m: required field is missing",
        f"{path}: glider.mass_kg: must be a number (got 'heavy')",
    }


def test_yaml_syntax_error_names_the_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "name: x\nglider: [1, 2\n")
    (problem,) = _problems(path)
    assert problem.startswith(f"{path}: line ") and "YAML syntax error" in problem


def test_a_key_given_twice_is_an_error_not_the_last_value(tmp_path: Path) -> None:
    # PyYAML keeps the last of two equal keys: this glider ran at 2000 kg, silently, and a
    # targets file with two `targets:` blocks was sized for the second block's alone.
    path = _write(tmp_path, GOOD + "  mass_kg: 2000\n")
    assert _problems(path) == (
        f"{path}: line 8, column 3: duplicate key 'mass_kg' (first given on line 3)",
    )
    flow = _write(tmp_path, "name: x\nglider: {cd: 0.3, cd: 0.3}\n")
    (problem,) = _problems(flow)
    assert "duplicate key 'cd' (first given on line 2)" in problem
    # A merge key's values may be overridden, as YAML allows (no duplicate there).
    merged = _write(
        tmp_path,
        "base: &b {mass_kg: 1, tyre_radius_m: 0.3, cd: 0.3, frontal_area_m2: 2.2, crr: 0.01}\n"
        "name: x\nglider:\n  <<: *b\n  mass_kg: 1500\n",
    )
    (problem,) = _problems(merged)
    assert problem == f"{merged}: base: unknown field"
    # A mapping merged into one built before it (review finding: building the outer merge
    # rewrites the inner mapping in place, which then held `k` twice): loads as PyYAML does.
    from hevsize.spec.common import read_yaml

    nested = _write(
        tmp_path, "base: &b {k: 1}\na:\n  x: &m\n    <<: *b\n    k: 2\nleaf:\n  <<: *m\n"
    )
    assert read_yaml(nested) == {"base": {"k": 1}, "a": {"x": {"k": 2}}, "leaf": {"k": 1}}
    # Keys of different types are different keys; equal text of one type is a duplicate.
    assert read_yaml(_write(tmp_path, '1: x\n"1": y\n')) == {1: "x", "1": "y"}
    quoted = _write(tmp_path, 'a: 1\n"a": 2\n')
    with pytest.raises(InputError, match="duplicate key 'a'"):
        read_yaml(quoted)


def test_a_file_nested_too_deeply_is_bad_input(tmp_path: Path) -> None:
    # 3000 levels raised RecursionError in the loader: an internal error, exit 3.
    deep = "a:\n" + "".join("  " * i + "b:\n" for i in range(1, 3000))
    path = _write(tmp_path, deep)
    assert _problems(path) == (f"{path}: nested too deeply to read",)


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    assert _problems(path) == (f"{path}: file not found",)


def test_ambient_conditions_give_ideal_gas_density(tmp_path: Path) -> None:
    # rho = p / (R T) = 101325 / (287.05287 x 293.15) = 1.20411 kg/m^3
    g = spec.load_glider_file(SPECS / "compact_car_glider.yaml").glider.to_glider()
    assert g.air_density_kg_per_m3 == pytest.approx(101325 / (287.05287 * 293.15), rel=1e-12)


def test_us_abc_coefficients_convert_to_si() -> None:
    g = spec.load_glider_file(SPECS / "pickup_glider_us_abc.yaml").glider.to_glider()
    # F0 = A = 48 lbf = 48 x 4.4482216152605 N = 213.5146 N, i.e. crr = F0/(m g).
    assert g.crr * g.mass_kg * units.STANDARD_GRAVITY_M_PER_S2 == pytest.approx(
        48 * 4.4482216152605, rel=1e-12
    )


@pytest.mark.parametrize("path", sorted(SPECS.glob("*_glider*.yaml")), ids=lambda p: p.name)
def test_every_example_glider_spec_loads(path: Path) -> None:
    glider = spec.load_glider_file(path).glider.to_glider()
    assert glider.mass_kg > 0


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("true", "glider.mass_kg: must be a number (got true)"),  # YAML bool, an int in Python
        ("'1500'", "glider.mass_kg: must be a number (got '1500')"),  # quoted: text
        ("1e9", "glider.mass_kg: must be at most 60000"),  # above the heaviest road vehicle
    ],
)
def test_mass_must_be_a_plausible_number(tmp_path: Path, value: str, message: str) -> None:
    path = _write(tmp_path, GOOD.replace("mass_kg: 1500", f"mass_kg: {value}"))
    assert _problems(path) == (f"{path}: {message}",)


def test_ints_and_exponent_floats_are_numbers(tmp_path: Path) -> None:
    # PyYAML reads 1.5e3 as text (YAML 1.1 needs a signed exponent); the loader does not.
    text = GOOD.replace("mass_kg: 1500", "mass_kg: 1.5e3\n  gross_mass_kg: 1900")
    glider = spec.load_glider_file(_write(tmp_path, text)).glider
    assert (glider.mass_kg, glider.gross_mass_kg) == (1500.0, 1900.0)


def test_gross_mass_has_the_same_upper_bound(tmp_path: Path) -> None:
    path = _write(tmp_path, GOOD + "  gross_mass_kg: 80000\n")
    assert _problems(path) == (f"{path}: glider.gross_mass_kg: must be at most 60000",)


def test_a_section_that_is_not_a_mapping(tmp_path: Path) -> None:
    path = _write(tmp_path, "name: x\nglider: 5\n")
    assert _problems(path) == (f"{path}: glider: must be a mapping of glider fields",)


COASTDOWN = "name: x\nglider: {mass_kg: 1950, tyre_radius_m: 0.355, %s}\n"


@pytest.mark.parametrize(
    ("road_load", "speed_kph"),
    [
        # F0 + F1 v + F2 v^2 = 175 - 50 v + 0.47 v^2 first reaches 0 at
        # v = (50 - sqrt(50^2 - 4 x 175 x 0.47)) / (2 x 0.47) = 3.6234 m/s = 13.04 km/h.
        ("f0_n: 175, f1_n_per_m_per_s: -50, f2_n_per_m2_per_s2: 0.47", "13.0"),
        # A + B v + C v^2 = 48 - 5 v + 0.038 v^2 [lbf, mph] first reaches 0 at
        # v = (5 - sqrt(25 - 4 x 48 x 0.038)) / (2 x 0.038) = 10.426 mph = 16.78 km/h.
        ("a_lbf: 48, b_lbf_per_mph: -5, c_lbf_per_mph2: 0.038", "16.8"),
    ],
)
def test_road_load_that_turns_negative_names_the_speed(
    tmp_path: Path, road_load: str, speed_kph: str
) -> None:
    (problem,) = _problems(_write(tmp_path, COASTDOWN % road_load))
    assert problem.startswith(f"{tmp_path / 'car.yaml'}: glider: road load ")
    assert f"is not positive at {speed_kph} km/h: it must stay > 0 from 0 to 250 km/h" in problem


@pytest.mark.parametrize(
    "road_load",
    [
        "f0_n: 175, f1_n_per_m_per_s: -1.1, f2_n_per_m2_per_s2: 0.47",  # minimum F > 0
        "a_lbf: 48, b_lbf_per_mph: -0.2, c_lbf_per_mph2: 0.038",
        # 75 - 1.75 v + 0.01 v^2 = 0 first at 75 m/s = 270 km/h: above the checked range.
        "f0_n: 75, f1_n_per_m_per_s: -1.75, f2_n_per_m2_per_s2: 0.01",
    ],
)
def test_small_negative_linear_terms_of_a_fit_are_accepted(tmp_path: Path, road_load: str) -> None:
    glider = spec.load_glider_file(_write(tmp_path, COASTDOWN % road_load)).glider
    assert glider.to_glider().mass_kg == 1950


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mass_kg", 1e-6, "glider.mass_kg: must be at least 100"),
        ("tyre_radius_m", 1e-6, "glider.tyre_radius_m: must be at least 0.15"),
    ],
)
def test_implausible_masses_and_tyres_are_bad_input(
    tmp_path: Path, field: str, value: float, message: str
) -> None:
    # A review sized a 1e-6 kg car and one on 1e-6 m tyres (overall ratios of 1e-5), both
    # reported as meeting their targets.
    glider = {"mass_kg": 1200, "tyre_radius_m": 0.3, "cd": 0.3, "frontal_area_m2": 2.2}
    glider["crr"] = 0.01
    glider[field] = value
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump({"name": "x", "glider": glider}), encoding="utf-8")
    with pytest.raises(InputError) as error:
        spec.load_glider_file(path)
    assert str(error.value) == f"{path}: {message}"
