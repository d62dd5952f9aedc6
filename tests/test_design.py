"""`hevsize design` end to end: every shipped example, the exit codes, the report folder."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from hevsize.cli import app
from hevsize.outputs import MARKER

SPECS = Path(__file__).resolve().parents[1] / "requirements_specs"
DESIGNABLE = sorted(SPECS.glob("targets_*.yaml")) + sorted(SPECS.glob("vehicle_*.yaml"))
GLIDER_ONLY = sorted(p for p in SPECS.glob("*_glider*.yaml"))
runner = CliRunner()


def _design(spec: Path, out: Path, *extra: str) -> tuple[int, str, str]:
    args = ["design", str(spec), "-o", str(out), "--cycles", "udds,hwfet", "--no-plots"]
    result = runner.invoke(app, [*args, *extra])
    return result.exit_code, result.stdout, result.stderr


@pytest.mark.parametrize("spec", DESIGNABLE, ids=lambda p: p.name)
def test_every_shipped_example_designs_and_writes_its_report(spec: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    code, stdout, stderr = _design(spec, out)
    assert code in (0, 1), stderr
    report = (out / "report.md").read_text(encoding="utf-8")
    assert (out / MARKER).exists() and (out / "cycles.csv").exists()
    assert "Combined" in report or "combined" in report
    # Exit code 0 exactly when the console verdict says every target holds.
    verdict = next(line for line in stdout.splitlines() if line.startswith("verdict: "))
    assert (code == 0) == (verdict.startswith(("verdict: met", "verdict: verified"))), verdict


def test_the_headline_example_meets_every_target(tmp_path: Path) -> None:
    code, stdout, _ = _design(SPECS / "targets_p2_p4_phev_suv.yaml", tmp_path / "r")
    assert code == 0
    assert "verdict: met" in stdout


def test_an_unmet_target_is_exit_1_with_the_report_written(tmp_path: Path) -> None:
    # A 2.2 s 0-100 km/h target for the SUV is beyond its tyres' traction (mu = 0.9 gives
    # at best about 3.1 s): the design completes, the verdict says so, the report exists.
    text = (SPECS / "targets_p2_p4_phev_suv.yaml").read_text(encoding="utf-8")
    assert "accel_0_100_kph_s: 7.0" in text
    spec = tmp_path / "too_fast.yaml"
    spec.write_text(text.replace("accel_0_100_kph_s: 7.0", "accel_0_100_kph_s: 2.2"), "utf-8")
    code, stdout, _ = _design(spec, tmp_path / "r")
    assert code == 1
    verdict = next(line for line in stdout.splitlines() if line.startswith("verdict: "))
    assert verdict.startswith("verdict: infeasible") and "minimum time" in verdict
    assert (tmp_path / "r" / "report.md").exists()


@pytest.mark.parametrize("spec", GLIDER_ONLY, ids=lambda p: p.name)
def test_a_glider_file_is_bad_input_for_design(spec: Path, tmp_path: Path) -> None:
    code, _, stderr = _design(spec, tmp_path / "r")
    assert code == 2
    assert stderr.strip().startswith(f"error: {spec}: a glider file has nothing to design")
    assert not (tmp_path / "r").exists()


def test_bad_targets_field_is_exit_2_and_writes_nothing(tmp_path: Path) -> None:
    text = (SPECS / "targets_p2_p4_phev_suv.yaml").read_text(encoding="utf-8")
    spec = tmp_path / "bad.yaml"
    spec.write_text(text.replace("top_speed_kph: 200", "top_speed_kph: -5"), "utf-8")
    code, _, stderr = _design(spec, tmp_path / "r")
    assert code == 2
    assert f"error: {spec}: targets.top_speed_kph: must be greater than 20" in stderr
    assert not (tmp_path / "r").exists()


def test_a_foreign_output_folder_is_kept_without_force(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("do not lose", encoding="utf-8")
    code, _, stderr = _design(SPECS / "vehicle_conventional_compact.yaml", out)
    assert code == 2 and "--force" in stderr
    assert (out / "thesis.tex").read_text(encoding="utf-8") == "do not lose"
    code, _, _ = _design(SPECS / "vehicle_conventional_compact.yaml", out, "--force")
    assert code == 0 and not (out / "thesis.tex").exists()


def test_unknown_map_or_cycle_is_bad_input_before_any_sizing(tmp_path: Path) -> None:
    text = (SPECS / "targets_p2_p4_phev_suv.yaml").read_text(encoding="utf-8")
    assert "design:" not in text
    spec = tmp_path / "v12.yaml"
    spec.write_text(text + "design: {engine_map: v12}\n", "utf-8")
    code, _, stderr = _design(spec, tmp_path / "r")
    assert code == 2
    assert f"{spec}: design.engine_map: unknown engine map 'v12'; known: ci67" in stderr
    args = ["design", str(SPECS / "targets_p2_p4_phev_suv.yaml"), "--cycles", "udds,mars"]
    result = runner.invoke(app, [*args, "-o", str(tmp_path / "r2")])
    assert result.exit_code == 2
    assert "unknown cycle 'mars'" in result.stderr
    assert not (tmp_path / "r").exists() and not (tmp_path / "r2").exists()


@pytest.mark.parametrize(
    ("outdir", "problem"),
    [("afile/sub", "a parent of the folder is a file"), ("afile", "is a file, not a folder")],
)
def test_an_impossible_output_folder_is_bad_input_before_any_work(
    tmp_path: Path, outdir: str, problem: str
) -> None:
    (tmp_path / "afile").write_text("x", encoding="utf-8")
    code, _, stderr = _design(SPECS / "vehicle_conventional_compact.yaml", tmp_path / outdir)
    assert code == 2 and problem in stderr


def test_an_empty_cycle_list_is_bad_input(tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["design", str(SPECS / "vehicle_conventional_compact.yaml"), "--cycles", ""]
    )
    assert result.exit_code == 2
    assert "--cycles: give at least one cycle" in result.stderr


def test_a_budget_is_judged_on_the_figure_the_report_shows(tmp_path: Path) -> None:
    # Plug-in: the fuel budget is checked against the UF-weighted 55/45 figure of the
    # regulatory runs, the same number the report's summary and combined table print.
    text = (SPECS / "targets_p2_p4_phev_suv.yaml").read_text(encoding="utf-8")
    spec = tmp_path / "budget.yaml"
    budget = "targets:\n  fuel_budget: {l_per_100km: 2.0, cycle: combined}"
    spec.write_text(text.replace("targets:", budget, 1), "utf-8")
    code, stdout, _ = _design(spec, tmp_path / "r")
    assert code == 1 and "fuel budget on combined" in stdout
    import pandas as pd

    targets = pd.read_csv(tmp_path / "r" / "targets.csv").set_index("quantity")
    combined = pd.read_csv(tmp_path / "r" / "combined.csv").set_index(["quantity", "unit"])
    uf_fuel = float(combined.loc[("fuel", "L/100 km"), "UF-weighted combined"])
    reported = float(targets.loc["fuel budget on combined", "value"])
    assert reported == pytest.approx(uf_fuel, rel=1e-9)
    assert reported > 2.0  # the budget is missed, as the verdict says


#: The last --cycles given wins: one cycle where the test is about the energy management.
UDDS = ("--cycles", "udds")


def _cycles_csv(out: Path):  # type: ignore[no-untyped-def]
    import pandas as pd

    return pd.read_csv(out / "cycles.csv").set_index("cycle")


def test_the_energy_management_of_the_targets_file_runs_every_cycle(tmp_path: Path) -> None:
    """``design.strategy`` and the minimum engine times of a targets file are what the
    report's cycles ran with (sizing included); ``--strategy`` overrides the name."""
    text = (SPECS / "targets_p2_hybrid_sedan.yaml").read_text(encoding="utf-8")
    held = tmp_path / "held.yaml"
    held.write_text(text + "design: {min_engine_on_s: 5, min_engine_off_s: 3}\n", "utf-8")
    rules = tmp_path / "rules.yaml"
    rules.write_text(text + "design: {strategy: rule_based}\n", "utf-8")
    for spec, out in ((SPECS / "targets_p2_hybrid_sedan.yaml", "free"), (held, "held")):
        code, _, stderr = _design(spec, tmp_path / out, *UDDS)
        assert code == 0, stderr
    free, hold = _cycles_csv(tmp_path / "free"), _cycles_csv(tmp_path / "held")
    assert set(free["strategy"]) == {"ecms"}
    assert set(hold["strategy"]) == {"ecms, engine on >= 5 s, off >= 3 s"}
    assert all(hold["engine starts [-]"] < free["engine starts [-]"])
    assert _design(rules, tmp_path / "rules", *UDDS)[0] in (0, 1)
    assert set(_cycles_csv(tmp_path / "rules")["strategy"]) == {
        "rule_based, engine on >= 5 s, off >= 3 s"
    }
    _design(rules, tmp_path / "override", "--strategy", "ecms", *UDDS)
    assert set(_cycles_csv(tmp_path / "override")["strategy"]) == {"ecms"}
    vehicle = SPECS / "vehicle_p2_p4_hybrid_suv.yaml"
    assert _design(vehicle, tmp_path / "v", "--min-engine-on", "5", *UDDS)[0] == 0
    assert set(_cycles_csv(tmp_path / "v")["strategy"]) == {"ecms, engine on >= 5 s, off >= 0 s"}


def test_a_negative_minimum_engine_time_is_exit_2(tmp_path: Path) -> None:
    text = (SPECS / "targets_p2_hybrid_sedan.yaml").read_text(encoding="utf-8")
    spec = tmp_path / "bad.yaml"
    spec.write_text(text + "design: {min_engine_off_s: -1}\n", "utf-8")
    code, _, stderr = _design(spec, tmp_path / "r")
    assert code == 2
    assert "design.min_engine_off_s" in stderr and len(stderr.strip().splitlines()) == 1
