"""``hevsize design``: targets in, a verified design and its report out.

The pipeline is a list of steps and holds no equations (docs/design.md, "Layers"):

1. read and validate the file: a targets file, or a fully specified vehicle file (then
   step 2 is skipped and the report verifies the given vehicle);
2. size the powertrain (`hevsize.sizing.size`: analytic formulas, mass closure,
   verification, refinement);
3. forward performance of the sized vehicle (`hevsize.performance`);
4. the regulatory cycle runs and their metrics (`hevsize.energy`);
5. the report (`hevsize.report.write_report`), written atomically.

When sizing finds no vehicle at all (a mass spiral, a battery that cannot fit), steps 3-4
are skipped and the report holds the verdict and the binding constraint only.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hevsize import units
from hevsize.cycles import cycle_files, load_distinct_cycles
from hevsize.energy import EnergyEvaluation, evaluate_energy
from hevsize.errors import InputError, located
from hevsize.evaluator.strategies import configured
from hevsize.outputs import atomic_output_dir, check_output_dir
from hevsize.performance import evaluate_performance
from hevsize.report import DesignOutcome, write_report
from hevsize.sizing import SizingResult, size
from hevsize.sizing.cycles import energy_management
from hevsize.sizing.targets import COMBINED_CYCLE, DesignTargets
from hevsize.sizing.verify import MARGIN_TOL_FRAC, achieved_margin
from hevsize.spec.common import building, read_yaml
from hevsize.spec.targets import load_targets_file
from hevsize.spec.vehicle import load_vehicle_spec

#: The cycles of a design run unless the user chooses others.
DEFAULT_CYCLES = ("udds", "hwfet", "wltc3b", "us06")

Progress = Callable[[str], None]


@dataclass(frozen=True)
class DesignRun:
    """What one ``hevsize design`` run produced.

    Attributes
    ----------
    sizing
        The sizing result (verdict, checks, trace; its vehicle is None when infeasible),
        or None when the file specified the vehicle.
    energy
        The cycle runs and metrics, or None when there was no vehicle to run.
    outcome
        What the report was written from, or None for a verdict-only report.
    report_dir
        Where the report was written, or None when no output folder was asked for.
    """

    sizing: SizingResult | None
    energy: EnergyEvaluation | None
    outcome: DesignOutcome | None
    report_dir: Path | None

    @property
    def all_targets_met(self) -> bool:
        """Whether the design holds every target (the command's exit code 0).

        A fully specified vehicle has no targets: it passes when every cycle was followed.
        """
        if self.sizing is not None:
            return self.sizing.met
        return self.energy is not None and not self.energy.notes

    @property
    def verdict(self) -> str:
        """One line for the console."""
        if self.sizing is not None:
            return f"{self.sizing.verdict}. {self.sizing.message}"
        if self.energy is not None and self.energy.notes:
            return "unmet. " + "; ".join(self.energy.notes)
        return "verified. every cycle followed (no targets in a vehicle file)"


def load_design_targets(path: str | Path) -> tuple[str, DesignTargets]:
    """Read a targets file: its name and the core `DesignTargets` (SI)."""
    spec = load_targets_file(path)
    with building(str(path)):
        return spec.name, spec.to_design_targets()


def run_design(
    targets_path: str | Path,
    *,
    outdir: str | Path | None,
    cycle_names: Sequence[str] = DEFAULT_CYCLES,
    strategy: str | None = None,
    min_engine_on_s: float | None = None,
    min_engine_off_s: float | None = None,
    min_gear_s: float | None = None,
    plots: bool = True,
    force: bool = False,
    refine: bool = True,
    progress: Progress | None = None,
) -> DesignRun:
    """Run the design pipeline on `targets_path` (see the module docstring).

    `strategy` names the energy management of every cycle run, sizing included, and
    `min_engine_on_s` / `min_engine_off_s` its minimum engine times and `min_gear_s` its
    minimum time in gear (ECMS) [s]; None takes the
    targets file's (``design.strategy``, ``design.min_engine_on_s``, ...) or the vehicle
    file's (``energy_management``), else ECMS with the strategy's own times.
    """
    say = progress or (lambda _message: None)
    if not cycle_names:
        raise InputError(located(None, "--cycles", "give at least one cycle"))
    # Bad or repeated cycle names are bad input: found before any work.
    load_distinct_cycles(cycle_names, "--cycles")
    # The input first: an unreadable file is named as such, not through its report folder.
    vehicle_file = is_vehicle_file(targets_path)
    if outdir is not None:
        check_output_dir(outdir, force=force, inputs=[targets_path, *cycle_files(cycle_names)])
    say("reading the specification")
    sizing: SizingResult | None = None
    given: dict[str, Any] = {
        "strategy": strategy,
        "min_engine_on_s": min_engine_on_s,
        "min_engine_off_s": min_engine_off_s,
        "min_gear_s": min_gear_s,
    }
    chosen: dict[str, Any] = {k: v for k, v in given.items() if v is not None}
    if strategy == "rule_based" and min_gear_s is None:
        chosen["min_gear_s"] = None  # the file's time in gear belongs to its ECMS
    if vehicle_file:
        spec = load_vehicle_spec(targets_path)
        vehicle = spec.build(str(targets_path))
        name = vehicle.name
        management = configured(
            *spec.energy_management.overridden(
                strategy, min_engine_on_s, min_engine_off_s, min_gear_s
            )
        )
    else:
        name, targets = load_design_targets(targets_path)
        options = dataclasses.replace(targets.options, **chosen)
        targets = dataclasses.replace(targets, options=options)
        management = energy_management(targets.options)
        say("sizing the powertrain")
        sizing = size(targets, refine=refine)
        if sizing.vehicle is None:
            report_dir = _write_verdict(name, sizing, outdir, force) if outdir else None
            return DesignRun(sizing=sizing, energy=None, outcome=None, report_dir=report_dir)
        vehicle = sizing.vehicle
    say("forward performance")
    performance = evaluate_performance(vehicle)
    say(f"cycles: {', '.join(cycle_names)}")
    energy = evaluate_energy(vehicle, cycle_names, strategy=management)
    if sizing is not None:
        sizing = budgets_as_reported(sizing, targets, energy)
    outcome = DesignOutcome(
        name=name,
        sizing=sizing,
        vehicle=vehicle,
        performance=performance,
        cycles={n: c.result for n, c in energy.cycles.items()},
        cycle_metrics={n: c.metrics for n, c in energy.cycles.items()},
        combined=energy.combined,
        plugin={n: c.plugin for n, c in energy.cycles.items() if c.plugin is not None},
        plugin_combined=energy.plugin_combined,
        notes=energy.notes,
    )
    report_dir = None
    if outdir is not None:
        say("writing the report")
        report_dir = write_report(outcome, outdir, plots=plots, force=force)
    return DesignRun(sizing=sizing, energy=energy, outcome=outcome, report_dir=report_dir)


def budgets_as_reported(
    sizing: SizingResult, targets: DesignTargets, energy: EnergyEvaluation
) -> SizingResult:
    """Re-verify the fuel and energy budgets with the figures the report shows.

    The sizing checks a budget with a fast estimate (one charge-depleting pass for a
    plug-in, battery DC energy for a BEV). The report shows the regulatory figures
    (`hevsize.energy`: utility-factor weighted CD repetitions for a plug-in, grid AC energy
    for a BEV), so a budget is judged on those when the cycles it names were run.
    """
    figures = {
        "fuel_budget": (targets.fuel_budget, _fuel_m3_per_m),
        "energy_budget": (targets.energy_budget, _energy_j_per_m),
    }
    checks = []
    for check in sizing.checks:
        budget, figure = figures.get(check.target, (None, None))
        metrics = _budget_metrics(energy, budget.cycle) if budget and figure else None
        if metrics is None or figure is None:
            checks.append(check)
            continue
        value = figure(metrics)
        margin = achieved_margin(check.sense, check.target_value, value)
        checks.append(
            dataclasses.replace(
                check,
                verified_value=value,
                margin_frac=margin,
                met=margin >= check.required_margin_frac - MARGIN_TOL_FRAC,
                note="as reported (regulatory cycle runs)",
            )
        )
    missed = [c.label for c in checks if not c.met]
    if sizing.verdict != "met" or not missed:
        return dataclasses.replace(sizing, checks=tuple(checks))
    message = f"{len(missed)} of {len(checks)} targets not met: {', '.join(missed)}"
    return dataclasses.replace(sizing, checks=tuple(checks), verdict="unmet", message=message)


def _budget_metrics(energy: EnergyEvaluation, cycle: str) -> Any:
    if cycle == COMBINED_CYCLE:
        return energy.headline_combined
    found = energy.cycles.get(cycle)
    return None if found is None else found.headline


def _fuel_m3_per_m(metrics: Any) -> float:
    """L/100 km -> m^3/m."""
    return float(metrics.fuel_l_per_100km) * units.L_TO_M3 / (100.0 * units.KM_TO_M)


def _energy_j_per_m(metrics: Any) -> float:
    """Fuel LHV + grid AC energy [Wh/km] -> J/m."""
    return float(metrics.total_energy_wh_per_km) * units.WH_TO_J / units.KM_TO_M


def is_vehicle_file(path: str | Path) -> bool:
    """Whether `path` describes a fully specified vehicle rather than targets.

    A targets file has a ``targets`` section; a file with a glider but no architecture is
    a glider file, which has nothing to design (an `InputError` says what to add); anything
    else is read, and validated, as a vehicle file.
    """
    data = read_yaml(Path(path))
    if isinstance(data, dict) and "targets" in data:
        return False
    if isinstance(data, dict) and "glider" in data and "architecture" not in data:
        raise InputError(
            located(
                str(path),
                None,
                "a glider file has nothing to design: add 'targets' (a targets file) or an "
                "'architecture' with its components (a vehicle file); "
                "`hevsize roadload` reads a glider file",
            )
        )
    return True


def _write_verdict(name: str, sizing: SizingResult, outdir: str | Path, force: bool) -> Path:
    """A report holding only the verdict, when sizing found no vehicle."""
    lines = [
        f"# {name}: no feasible design",
        "",
        f"**Verdict:** {sizing.verdict}. **Binding constraint:** {sizing.binding_constraint}.",
        "",
        sizing.message,
        "",
    ]
    lines += [f"- {item.constraint}: {item.message}" for item in sizing.infeasibilities]
    with atomic_output_dir(outdir, force=force) as staging:
        (staging / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Path(outdir)
