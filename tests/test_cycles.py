"""Tests of hevsize.cycles: shipped cycles against their published figures, CSV reading."""

from __future__ import annotations

import re
import warnings
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from hevsize.cycles import (
    Cycle,
    CycleWarning,
    load_cycle,
    shipped_cycle_info,
    shipped_cycle_names,
)
from hevsize.errors import InputError
from hevsize.units import KM_TO_M, KPH_TO_M_PER_S, MPH_TO_M_PER_S

DATA = files("hevsize") / "data" / "cycles"

# --- shipped cycles against the published figures -------------------------------------

# (name, duration [s], distance [km], tolerance [km], source of the published figures).
# Tolerance: half a unit in the last published digit (the figure is a rounding of the
# exact schedule), except NEDC: see the comment on its row.
PUBLISHED = [
    ("udds", 1369, 11.99, 0.005, "40 CFR 86 App. I: 7.45 mi / 11.99 km"),
    ("hwfet", 765, 16.51, 0.005, "40 CFR 600 App. I: 10.26 mi / 16.51 km"),
    ("us06", 596, 12.89, 0.005, "40 CFR 86 App. I: 8.01 mi / 12.89 km"),
    ("wltc1", 1611, 11.428, 0.0005, "UN GTR 15 Annex 1, class 1"),
    ("wltc2", 1800, 22.649, 0.0005, "UN GTR 15 Annex 1, class 2"),
    ("wltc3b", 1800, 23.266, 0.0005, "UN GTR 15 Annex 1, class 3b"),
    # R83 quotes 11.007 km (4 x 1.013 + 6.955); the 1 Hz rendering of the ECE ramps gives
    # 4.058 km instead of 4.052 km for the urban part, +0.056 % in all: allow 0.1 %.
    ("nedc", 1180, 11.007, 11.007e-3, "UNECE R83 Annex 4: 11.007 km"),
]


@pytest.mark.parametrize(("name", "duration_s", "distance_km", "tol_km", "ref"), PUBLISHED)
def test_shipped_duration_and_distance_match_published(
    name: str, duration_s: int, distance_km: float, tol_km: float, ref: str
) -> None:
    cycle = load_cycle(name)
    assert cycle.duration_s == duration_s, ref
    assert cycle.distance_m == pytest.approx(distance_km * KM_TO_M, abs=tol_km * KM_TO_M), ref


def test_nedc_distance_also_within_0p1_percent_of_the_other_quoted_figure() -> None:
    # 11.023 km is also quoted for the NEDC; the trace lies between the two figures.
    assert load_cycle("nedc").distance_m == pytest.approx(11.023 * KM_TO_M, rel=1e-3)


# (name, max speed [km/h], tolerance [km/h]). EPA publishes km/h to 0.1 km/h, rounded from
# mph (56.7 mph = 91.25 km/h is quoted as 91.2): allow one unit of the last digit.
# WLTC and NEDC are defined in km/h at 0.1 km/h: exact to float rounding.
MAX_SPEEDS = [
    ("udds", 91.2, 0.1),
    ("hwfet", 96.4, 0.1),
    ("us06", 129.2, 0.1),
    ("wltc1", 64.4, 1e-9),
    ("wltc2", 123.1, 1e-9),
    ("wltc3a", 131.3, 1e-9),
    ("wltc3b", 131.3, 1e-9),
    ("nedc", 120.0, 1e-9),
]


@pytest.mark.parametrize(("name", "max_kph", "tol_kph"), MAX_SPEEDS)
def test_shipped_max_speed_matches_published(name: str, max_kph: float, tol_kph: float) -> None:
    max_speed_m_per_s = load_cycle(name).max_speed_m_per_s
    assert max_speed_m_per_s == pytest.approx(
        max_kph * KPH_TO_M_PER_S, abs=tol_kph * KPH_TO_M_PER_S
    )


@pytest.mark.parametrize(("name", "max_mph"), [("udds", 56.7), ("hwfet", 59.9), ("us06", 80.3)])
def test_epa_max_speed_is_the_published_mph_value(name: str, max_mph: float) -> None:
    # The EPA schedules are defined at 0.1 mph; fastsim's UDDS/HWFET use 0.44704725 m/s per
    # mph instead of 0.44704 (1.6e-5 relative, PROVENANCE.md), hence rtol 1e-4.
    assert load_cycle(name).max_speed_m_per_s == pytest.approx(max_mph * MPH_TO_M_PER_S, rel=1e-4)


@pytest.mark.parametrize(
    ("phase", "distance_km"),
    [("low", 3.095), ("medium", 4.756), ("high", 7.162), ("extra_high", 8.254)],
)
def test_wltc3b_phase_distances_match_gtr15(phase: str, distance_km: float) -> None:
    # UN GTR 15 Annex 1 publishes phase distances to 1 m: tolerance 0.5 m (rounding).
    cycle = load_cycle("wltc3b")
    assert cycle.phase(phase).distance_m == pytest.approx(distance_km * KM_TO_M, abs=0.5)
    published = shipped_cycle_info("wltc3b").published_phase_distance_m[phase]
    assert published == pytest.approx(distance_km * KM_TO_M)


@pytest.mark.parametrize("name", ["udds", "wltc1", "wltc2", "wltc3a", "wltc3b", "nedc"])
def test_phases_tile_the_cycle(name: str) -> None:
    cycle = load_cycle(name)
    phases = [cycle.phase(phase) for phase in cycle.phases]
    assert sum(p.duration_s for p in phases) == cycle.duration_s
    assert sum(p.distance_m for p in phases) == pytest.approx(cycle.distance_m, rel=1e-12)


def test_registry_matches_the_published_figures_used_in_the_tests() -> None:
    for name, duration_s, distance_km, _, _ in PUBLISHED:
        info = shipped_cycle_info(name)
        assert info.published_duration_s == duration_s
        assert info.published_distance_m == pytest.approx(distance_km * KM_TO_M)
    for name, max_kph, _ in MAX_SPEEDS:
        expected = max_kph * KPH_TO_M_PER_S
        assert shipped_cycle_info(name).published_max_speed_m_per_s == pytest.approx(expected)


def test_shipped_names_and_alias() -> None:
    names = shipped_cycle_names()
    assert names == ["udds", "hwfet", "us06", "wltc1", "wltc2", "wltc3a", "wltc3b", "wltc", "nedc"]
    assert shipped_cycle_info("wltc").alias_of == "wltc3b"
    assert shipped_cycle_info("wltc3b").alias_of is None
    alias, target = load_cycle("WLTC"), load_cycle("wltc3b")
    assert (alias.name, alias.source) == ("wltc", target.source)
    assert alias.phases == target.phases
    np.testing.assert_array_equal(alias.speed_m_per_s, target.speed_m_per_s)


def test_every_data_file_is_registered_and_every_entry_has_its_file() -> None:
    csv_files = {entry.name for entry in DATA.iterdir() if entry.name.endswith(".csv")}
    registered = {shipped_cycle_info(name).file for name in shipped_cycle_names()}
    assert csv_files == registered
    provenance = (DATA / "PROVENANCE.md").read_text("utf-8")
    for name in shipped_cycle_names():
        info = shipped_cycle_info(name)
        assert f"`{info.file}`" in provenance
        assert info.source and info.licence and info.title
    assert "Licensed under the Apache License, Version 2.0" in provenance
    assert "Licensed under the EUPL" in provenance


def test_us06_is_trimmed_and_nedc_has_r83_timing() -> None:
    us06, nedc = load_cycle("us06"), load_cycle("nedc")
    assert us06.time_s.size == 597 and us06.time_s[-1] == 596.0
    assert nedc.time_s.size == 1181 and nedc.time_s[-1] == 1180.0
    # R83: 11 s idle, then the first 0-15 km/h ramp over t = 11..15 s.
    assert np.all(nedc.speed_m_per_s[:12] == 0.0) and nedc.speed_m_per_s[12] > 0.0
    assert nedc.speed_m_per_s[15] == pytest.approx(15.0 * KPH_TO_M_PER_S)


def test_unknown_cycle_names_the_known_ones() -> None:
    with pytest.raises(InputError, match=re.escape("unknown cycle 'udds2' (known: udds, hwfet,")):
        load_cycle("udds2")


def test_shipped_cycles_are_cached_and_resampled_on_request() -> None:
    assert load_cycle("udds") is load_cycle("Udds ")
    half = load_cycle("udds", dt_s=0.5)
    assert half.time_s.size == 2 * 1369 + 1
    # Linear interpolation of a piecewise-linear trace at a divisor step is exact.
    assert half.distance_m == pytest.approx(load_cycle("udds").distance_m, rel=1e-12)


# --- Cycle arithmetic on hand-made traces ------------------------------------------------


def test_stats_by_hand() -> None:
    # distance = 0 + (0+2)/2 + (2+4)/2 + (4+0)/2 = 6 m over 4 s; idle: 3 of 5 samples.
    stats = Cycle("hand", [0, 1, 2, 3, 4], [0, 0, 2, 4, 0]).stats()
    assert (stats.duration_s, stats.distance_m, stats.mean_speed_m_per_s) == (4.0, 6.0, 1.5)
    assert stats.idle_frac == pytest.approx(0.6)
    assert (stats.max_accel_m_per_s2, stats.max_decel_m_per_s2) == (2.0, 4.0)


def test_repeat_and_concat_add_duration_and_distance() -> None:
    udds, hwfet = load_cycle("udds"), load_cycle("hwfet")
    tripled = udds.repeat(3)
    assert tripled.duration_s == 3 * udds.duration_s
    assert tripled.distance_m == pytest.approx(3 * udds.distance_m, rel=1e-12)
    both = udds.concat(hwfet)  # at rest at the junction: samples merged
    assert both.time_s.size == udds.time_s.size + hwfet.time_s.size - 1
    assert both.duration_s == udds.duration_s + hwfet.duration_s
    assert both.distance_m == pytest.approx(udds.distance_m + hwfet.distance_m, rel=1e-12)


def test_concat_moving_junction_appends_with_the_next_step() -> None:
    first = Cycle("a", [0, 2], [0, 10])  # ends moving at 10 m/s
    second = Cycle("b", [0, 0.5, 1.5], [10, 10, 0])  # first step 0.5 s
    joined = first.concat(second)
    np.testing.assert_array_equal(joined.time_s, [0, 2, 2.5, 3, 4])
    # The joining step at 10 m/s for 0.5 s adds 5 m.
    assert joined.distance_m == pytest.approx(first.distance_m + second.distance_m + 5.0)


def test_window_interpolates_bounds_and_rezeroes_time() -> None:
    ramp = Cycle("ramp", [0, 10, 20], [0, 10, 0])
    part = ramp.window(5.0, 12.0)
    np.testing.assert_allclose(part.time_s, [0, 5, 7])
    np.testing.assert_allclose(part.speed_m_per_s, [5, 10, 8])
    assert part.distance_m + ramp.window(0, 5).distance_m + ramp.window(12, 20).distance_m == (
        pytest.approx(ramp.distance_m)
    )
    with pytest.raises(InputError, match="not within 0-20 s"):
        ramp.window(5.0, 25.0)


def test_unknown_phase_lists_the_known_ones() -> None:
    with pytest.raises(InputError, match=re.escape("unknown phase 'city' (known: ece, eudc)")):
        load_cycle("nedc").phase("city")


def test_resample_of_non_uniform_trace_preserves_distance() -> None:
    # Samples of v = 15 sin^2(pi t / 300) m/s at random steps of 0.2-2 s. The resampled
    # trace at 1 s differs only where the original corners fall between the new samples;
    # that error is O(dt^2 v'') per step, ~1e-6 of the distance here: allow 1e-5.
    rng = np.random.default_rng(1)
    time_s = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 2.0, 400))])
    speed_m_per_s = 15.0 * np.sin(np.pi * time_s / 300.0) ** 2
    native = Cycle("wavy", time_s, speed_m_per_s)
    resampled = native.resample(1.0)
    assert np.allclose(np.diff(resampled.time_s)[:-1], 1.0)
    assert resampled.duration_s == native.duration_s
    assert resampled.distance_m == pytest.approx(native.distance_m, rel=1e-5)


def test_arrays_are_read_only_and_copied() -> None:
    speed_m_per_s = np.array([0.0, 1.0, 0.0])
    cycle = Cycle("x", [0, 1, 2], speed_m_per_s)
    speed_m_per_s[1] = 5.0  # the caller's array stays writable and is not shared
    assert cycle.speed_m_per_s[1] == 1.0
    for array in (cycle.time_s, cycle.speed_m_per_s, cycle.grade_frac):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        load_cycle("udds").speed_m_per_s[0] = 1.0


def test_cycle_constructor_rejects_negative_speed() -> None:
    with pytest.raises(InputError, match="x: sample 1: speed_m_per_s = -1 is negative"):
        Cycle("x", [0, 1, 2], [0, -1, 0])


# --- custom CSV files --------------------------------------------------------------------


def write_csv(tmp_path: Path, text: str, name: str = "trace.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("time_column", ["time_s", "time", "t", " Time_S "])
@pytest.mark.parametrize(
    ("speed_column", "factor"),
    [
        ("speed_m_per_s", 1.0),
        ("speed_kph", KPH_TO_M_PER_S),
        ("speed_kmh", KPH_TO_M_PER_S),
        ("speed_mph", MPH_TO_M_PER_S),
        ("speed", 1.0),  # documented default unit: m/s
        ("v", 1.0),
    ],
)
def test_csv_column_spellings(
    tmp_path: Path, time_column: str, speed_column: str, factor: float
) -> None:
    # 10 s steps keep every spelling below the plausible acceleration (36 mph / 10 s).
    path = write_csv(tmp_path, f"{time_column},{speed_column}\n0,0\n10,36\n20,0\n")
    cycle = load_cycle(path, dt_s=None)
    assert cycle.name == "trace"
    np.testing.assert_allclose(cycle.speed_m_per_s, [0.0, 36.0 * factor, 0.0], rtol=1e-15)
    np.testing.assert_array_equal(cycle.grade_frac, 0.0)


@pytest.mark.parametrize(
    ("column", "value", "grade"), [("grade_pct", "5", 0.05), ("grade_frac", "0.05", 0.05)]
)
def test_csv_grade_columns(tmp_path: Path, column: str, value: str, grade: float) -> None:
    path = write_csv(tmp_path, f"time_s,speed_kph,{column}\n0,0,{value}\n1,10,{value}\n")
    np.testing.assert_allclose(load_cycle(path).grade_frac, grade)


def test_csv_non_uniform_steps_resampled_unless_dt_none(tmp_path: Path) -> None:
    path = write_csv(tmp_path, "time_s,speed_m_per_s\n0,0\n0.5,1\n2,4\n3,0\n\n\n")  # blank tail
    native = load_cycle(path, dt_s=None)
    np.testing.assert_array_equal(native.time_s, [0, 0.5, 2, 3])
    uniform = load_cycle(path)
    np.testing.assert_array_equal(uniform.time_s, [0, 1, 2, 3])
    np.testing.assert_allclose(uniform.speed_m_per_s, [0, 2, 4, 0])


ROW_ERRORS = [
    ("time_s,speed_kph\n0,0\n1,abc\n2,0\n", "row 2 (line 3): speed_kph = 'abc' is not a finite"),
    ("time_s,speed_kph\n0,0\n1,\n2,0\n", "row 2 (line 3): speed_kph is empty"),
    ("time_s,speed_kph\n0,0\n1,inf\n2,0\n", "row 2 (line 3): speed_kph = 'inf' is not a finite"),
    ("time_s,speed_kph\n0,0\n2,5\n2,0\n", "row 3 (line 4): time_s = 2 is not greater than"),
    ("time_s,speed_kph\n0,0\n1,-5\n2,0\n", "row 2 (line 3): speed_kph = -5 is negative"),
    ("t,v\n0,0\n\n2,0\n", "row 2 (line 3): t is empty"),
]


@pytest.mark.parametrize(("text", "message"), ROW_ERRORS)
def test_csv_row_errors_name_file_and_row(tmp_path: Path, text: str, message: str) -> None:
    path = write_csv(tmp_path, text)
    with pytest.raises(InputError) as error:
        load_cycle(path)
    assert str(error.value).startswith(f"{path}: ")
    assert message in str(error.value)


FILE_ERRORS = [
    ("time_s,speed_kph\n0,0\n", "needs at least two data rows, found 1"),
    ("", "cannot read as CSV"),
    ("time_s,speed\n0,0,5\n1,0\n", "cannot read as CSV"),  # a row longer than the header
    ("time_s,velocity\n0,0\n1,0\n", "no speed column (accepted: speed_m_per_s, speed_kph"),
    ("time_s,velocity\n0,0\n1,0\n", "found: 'time_s', 'velocity'"),
    ("secs,speed\n0,0\n1,0\n", "no time column (accepted: time_s, time, t; found: 'secs'"),
    ("time_s,speed_kph,speed_mph\n0,0,0\n1,0,0\n", "ambiguous speed columns"),
    ("time_s,speed_kmph\n0,0\n1,0\n", "column 'speed_kmph': unknown speed unit"),
    ("time_s,speed,grade\n0,0,0\n1,0,0\n", "column 'grade': unknown grade unit"),
]


@pytest.mark.parametrize(("text", "message"), FILE_ERRORS)
def test_csv_file_errors_name_file_and_problem(tmp_path: Path, text: str, message: str) -> None:
    path = write_csv(tmp_path, text)
    with pytest.raises(InputError) as error:
        load_cycle(path)
    assert str(error.value).startswith(f"{path}: ")
    assert message in str(error.value)


def test_missing_file_is_an_unknown_cycle(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"unknown cycle '.*nope\.csv' \(known: udds,"):
        load_cycle(tmp_path / "nope.csv")


def test_implausible_acceleration_warns_with_file_row_and_value(tmp_path: Path) -> None:
    # 0 -> 36 mph in 1 s = 16.1 m/s^2: a file in mph labelled as m/s would look like this.
    path = write_csv(tmp_path, "time_s,speed_mph\n0,0\n1,0\n2,36\n3,36\n")
    with pytest.warns(CycleWarning) as record:
        load_cycle(path)
    message = str(record[0].message)
    assert message.startswith(f"{path}: row 3 (line 4): acceleration +16.1 m/s^2")
    assert record[0].filename == __file__  # points at the caller


def test_plausible_trace_does_not_warn(tmp_path: Path) -> None:
    path = write_csv(tmp_path, "time_s,speed_m_per_s\n0,0\n1,4.9\n2,0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_cycle(path)


@pytest.mark.parametrize(
    ("rows", "dt_s", "problem"),
    [
        ("0,0\n1,0\n2,0\n", 1.0, "the trace covers no distance at a 1 s time step"),
        # 10 km/h for 2 ms: resampled to 1 s, nothing of the motion is left.
        ("0,0\n0.001,10\n0.002,0\n", 1.0, "the trace covers no distance at a 1 s time step"),
        ("0,0\n100000000,10\n200000000,0\n", 1.0, "more than a day (86400 s)"),
    ],
)
def test_a_trace_that_goes_nowhere_or_lasts_years_is_bad_input(
    tmp_path: Path, rows: str, dt_s: float, problem: str
) -> None:
    # Before: the zero-distance trace crashed `hevsize evaluate` (ZeroDivisionError in the
    # per-km figures); the millisecond one took 11 GB to show and killed the evaluator.
    path = tmp_path / "trace.csv"
    path.write_text("time_s,speed_kph\n" + rows)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CycleWarning)
        with pytest.raises(InputError, match=re.escape(problem)) as caught:
            load_cycle(path, dt_s=dt_s)
    assert str(path) in str(caught.value)


def test_a_shipped_cycle_resampled_past_its_motion_or_a_folder_is_bad_input(
    tmp_path: Path,
) -> None:
    with pytest.raises(InputError, match="udds: the trace covers no distance at a 1e"):
        load_cycle("udds", dt_s=1e6)
    folder = tmp_path / "trace.csv"
    folder.mkdir()
    with pytest.raises(InputError, match="is a folder, not a cycle CSV file"):
        load_cycle(folder)
