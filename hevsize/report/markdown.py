"""The ``report.md`` of a design: sections in a fixed order, tables, links to the plots.

The Markdown only formats: every number comes from `hevsize.report.tables` (already in
engineering units) and is rounded here for reading; the CSV files keep full precision.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from hevsize import __version__, units
from hevsize.report.tables import MACHINE_POSITIONS, ReportTables

if TYPE_CHECKING:
    from hevsize.report import DesignOutcome

#: Section headings of every report, in order (tests check each is present).
SECTION_TITLES: tuple[str, ...] = (
    "Summary",
    "Targets versus achieved",
    "Performance",
    "Component specifications",
    "Sizing trace",
    "Cycle results",
    "Combined metrics",
    "Energy audit",
    "Operating points",
    "Notes",
    "Files",
)

#: Figure key (`hevsize.report.plots.write_plots`) -> caption.
FIGURE_CAPTIONS: Mapping[str, str] = {
    "tractive_effort": "Tractive-effort diagram",
    "acceleration": "Acceleration, speed versus time",
    "soc": "State of charge over each cycle",
    "engine_points": "Engine operating points on the BSFC map",
}


def figure_caption(key: str) -> str:
    """Caption of a figure key of `hevsize.report.plots.write_plots`."""
    if key in FIGURE_CAPTIONS:
        return FIGURE_CAPTIONS[key]
    position = key.removeprefix("machine_").removesuffix("_points")
    name = MACHINE_POSITIONS[position][0] if position in MACHINE_POSITIONS else position
    return f"{name[0].upper()}{name[1:]} operating points on its efficiency map"


def format_value(value: Any) -> str:
    """A table cell: rounded to what an engineer reads, empty for a missing value."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "**no**"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if math.isinf(x):
            return "∞" if x > 0 else "-∞"
        magnitude = abs(x)
        if magnitude >= 100.0 or x == 0.0:
            return f"{x:.0f}" if magnitude < 1e6 else f"{x:.3g}"
        if magnitude >= 10.0:
            return f"{x:.1f}"
        if magnitude >= 1.0:
            return f"{x:.2f}"
        return f"{x:.3g}"
    return str(value).replace("|", "\\|")


def markdown_table(frame: pd.DataFrame, columns: list[str] | None = None) -> str:
    """A pipe table of `frame` (numbers right-aligned); "(none)" when empty."""
    columns = list(frame.columns) if columns is None else columns
    if frame.empty:
        return "(none)\n"
    numeric = [
        pd.api.types.is_numeric_dtype(frame[c]) and not pd.api.types.is_bool_dtype(frame[c])
        for c in columns
    ]
    head = "| " + " | ".join(str(c) for c in columns) + " |"
    rule = "|" + "|".join("---:" if n else "---" for n in numeric) + "|"
    # records keep each column's dtype (iterrows would turn an int column into floats)
    body = [
        "| " + " | ".join(format_value(row[c]) for c in columns) + " |"
        for row in frame[columns].to_dict("records")
    ]
    return "\n".join([head, rule, *body]) + "\n"


def _figure(figures: Mapping[str, Path], key: str, caption: str, root: Path) -> str:
    if key not in figures:
        return ""
    return f"![{caption}]({figures[key].relative_to(root).as_posix()})\n\n*{caption}.*\n"


def _summary(outcome: DesignOutcome, tables: ReportTables) -> str:
    v, perf = outcome.vehicle, outcome.performance
    kind = "plug-in " if v.plug_in else ""
    lines = [
        f"- Vehicle **{v.name}**, architecture `{v.architecture.value}` ({kind}"
        f"{'hybrid' if v.architecture.is_hybrid else 'powertrain'}), fuel `{v.fuel_name}`.",
        f"- Test mass {format_value(v.glider.mass_kg)} kg, gross mass "
        f"{format_value(v.glider.gross_mass_kg)} kg.",
        f"- 0-100 km/h {format_value(perf.accel_0_100_kph_s)} s; top speed "
        f"{format_value(units.m_per_s_to_kph(perf.top_speed.speed_m_per_s))} km/h.",
    ]
    if outcome.sizing is None:
        lines.append("- Not sized: the vehicle was given fully specified; this report verifies it.")
    else:
        sizing = outcome.sizing
        binding = (
            f"; binding constraint: {sizing.binding_constraint}"
            if (sizing.binding_constraint)
            else ""
        )
        lines.append(f"- Sizing verdict: **{sizing.verdict}**{binding}. {sizing.message}")
        lines += [
            f"- Infeasible target `{item.target}` ({item.constraint}): {item.message}"
            for item in sizing.infeasibilities
        ]
        met = tables.targets["met"]
        lines.append(f"- Targets met: {int(met.sum())} of {len(met)}.")
    if outcome.plugin_combined is not None:
        c = outcome.plugin_combined
        city_pct = c.city_weight_frac / units.PERCENT_TO_FRAC
        lines.append(
            f"- Combined {city_pct:.0f}/{100.0 - city_pct:.0f} city/highway, utility-factor "
            f"weighted (SAE J2841): {format_value(c.fuel_l_per_100km)} L/100 km, "
            f"{format_value(c.grid_ac_wh_per_km)} Wh/km from the grid, "
            f"{format_value(c.total_energy_wh_per_km)} Wh/km fuel + grid."
        )
    if outcome.combined is not None:
        c = outcome.combined
        city_pct = c.city_weight_frac / units.PERCENT_TO_FRAC
        mode = " charge-sustaining" if outcome.plugin_combined is not None else ""
        lines.append(
            f"- Combined {city_pct:.0f}/{100.0 - city_pct:.0f} city/highway{mode}: "
            f"{format_value(c.fuel_l_per_100km)} L/100 km, "
            f"{format_value(c.total_energy_wh_per_km)} Wh/km."
        )
    return "\n".join(lines) + "\n"


def _targets(outcome: DesignOutcome, tables: ReportTables) -> str:
    if outcome.sizing is None:
        intro = (
            "No targets: the vehicle was fully specified. The achieved figures are in "
            "*Performance* below; `targets.csv` lists them with empty targets.\n"
        )
        return intro
    return (
        "Each target with the value the verification achieved, the margin "
        "(positive: better than the target) and whether it is met.\n\n"
        + markdown_table(tables.targets)
    )


def _performance(tables: ReportTables, figures: Mapping[str, Path], root: Path) -> str:
    return (
        "Forward max-effort simulation of the vehicle (shifts, clutch launch, battery "
        "and tyre-traction limits).\n\n"
        + markdown_table(tables.performance)
        + "\n"
        + _figure(figures, "tractive_effort", FIGURE_CAPTIONS["tractive_effort"], root)
        + "\n"
        + _figure(figures, "acceleration", FIGURE_CAPTIONS["acceleration"], root)
    )


def _components(tables: ReportTables) -> str:
    parts = []
    frame = tables.components
    for component in dict.fromkeys(frame["component"]):
        rows = frame[frame["component"] == component]
        parts.append(
            f"### {component[0].upper()}{component[1:]}\n\n"
            + markdown_table(rows, ["quantity", "unit", "value"])
        )
    if not tables.gears.empty:
        parts.append("### Gear ratios\n\n" + markdown_table(tables.gears))
    parts.append("### Mass\n\n" + markdown_table(tables.mass))
    return "\n".join(parts)


def _trace_item(number: int, row: Mapping[Any, Any]) -> str:
    unit = "" if row["unit"] == "-" else f" {row['unit']}"
    head = f"{number}. **{row['step']}**" + (" (binding)" if row["binding"] else "")
    lines = [f"{head}: `{row['equation']}` = **{format_value(row['result'])}{unit}**"]
    if row["inputs"]:
        lines.append(f"   - inputs: {row['inputs']}")
    predicted = row["predicted"]
    if row["target"] and not (isinstance(predicted, float) and math.isfinite(predicted)):
        lines.append(f"   - sized for target `{row['target']}`")
    elif row["target"]:
        p_unit = "" if row["predicted unit"] == "-" else f" {row['predicted unit']}"
        check = f"   - target `{row['target']}`: predicts {format_value(predicted)}{p_unit}"
        if isinstance(row["verified"], float) and math.isfinite(row["verified"]):
            check += (
                f", verified {format_value(row['verified'])}{p_unit} "
                f"({row['deviation [%]']:+.1f} %)"
            )
        lines.append(check)
    if row["source"]:
        lines.append(f"   - source: {row['source']}")
    return "\n".join(lines)


def _sizing(outcome: DesignOutcome, tables: ReportTables) -> str:
    if outcome.sizing is None:
        return "Not sized: the components were given in the vehicle file.\n"
    rows = tables.sizing_trace.to_dict("records")
    items = [_trace_item(k, row) for k, row in enumerate(rows, start=1)]
    return (
        "Each sizing formula with its inputs and result; where it predicts a target, the "
        "figure the verification found and how far it is from the prediction "
        "(`sizing_trace.csv` has the same rows). This is the **analytic design, before "
        "refinement**: its masses, sizes and verified figures are not those of sections 2-4 "
        "wherever the refinement below scaled a size.\n\n"
        + _refinement(outcome)
        + "\n".join(items)
        + "\n"
    )


def _refinement(outcome: DesignOutcome) -> str:
    """The refinement of the analytic sizes: each lever's scale, as a table."""
    assert outcome.sizing is not None
    steps = outcome.sizing.refinement
    if not steps:
        return "No refinement: the analytic design was kept as it is.\n\n"
    frame = pd.DataFrame(
        {
            "size": [s.lever for s in steps],
            "targets": [", ".join(s.targets) for s in steps],
            "refined / analytic [-]": [s.scale for s in steps],
            "designs verified": [s.evaluations for s in steps],
            "targets met": ["yes" if s.met else "no" for s in steps],
        }
    )
    return (
        "Refinement (docs/sizing.md): each size scaled until its targets hold with their "
        "margin, the whole design verified again at every trial.\n\n" + markdown_table(frame) + "\n"
    )


def _cycles(tables: ReportTables) -> str:
    frame = tables.cycles
    if frame.empty:
        return "No cycle was evaluated.\n"
    main = [
        "cycle",
        "distance [km]",
        "fuel [L/100 km]",
        "fuel [mpg US]",
        "CO2 [g/km]",
        "battery DC [Wh/km]",
        "grid AC [Wh/km]",
        "total energy [Wh/km]",
    ]
    soc = [
        "cycle",
        "strategy",
        "SOC start [%]",
        "SOC end [%]",
        "ΔSOC [%]",
        "NEC [%]",
        "ECMS s [-]",
        "fuel as run [L/100 km]",
        "engine on [%]",
        "engine starts [-]",
        "regen recovered [%]",
        "unmet demand [Wh]",
    ]
    why = [c for c in frame.columns if c.startswith("engine on, ") and frame[c].any()]
    modes = [c for c in frame.columns if c.startswith("time ") and frame[c].any()]
    return (
        "Backward (quasi-static) evaluation of each cycle; `cycles.csv` has every "
        "column. The fuel of a charge-sustaining ECMS run is corrected to zero net energy "
        "change (SAE J1711-2023 S-factor correction, with the run's equivalence factor as "
        "S); *fuel as run* is the uncorrected figure, whose NEC the charge-sustaining search "
        "only brings inside ±1 %.\n\n"
        + markdown_table(frame, main)
        + "\n"
        + markdown_table(frame, soc)
        + _why_engine_runs(frame, why)
        + "\nTime in each operating mode, in % of the cycle time (`Mode`, docs/evaluator.md):"
        "\n\n" + markdown_table(frame, ["cycle", *modes])
    )


def _why_engine_runs(frame: pd.DataFrame, columns: list[str]) -> str:
    """The engine-on time split by reason (`EngineOnReason`), where the engine ran."""
    if not columns:
        return ""
    return (
        "\nWhy the engine runs, in % of the cycle time (the shares add up to *engine on*): "
        "*demand*, no engine-off point meets the wheel demand within the machines' and "
        "battery's limits; *charging*, the engine charges the battery; *least cost*, ECMS "
        "found the engine point cheaper than an available engine-off point; the *power "
        "threshold*, *speed threshold* and *low SOC* reasons are the rule-based strategy's "
        "rules; *min on time* and *min off time*, a minimum engine on- or off-time held the "
        "engine on; *no stop start*, a vehicle without a battery idles its engine.\n\n"
        + markdown_table(frame, ["cycle", *columns])
    )


def _combined(outcome: DesignOutcome, tables: ReportTables) -> str:
    if tables.combined.shape[1] <= 2:
        text = "No combined figures (they need a city `udds` and a highway `hwfet` cycle).\n"
    else:
        pct = tables.combined.attrs.get("city_weight_pct", math.nan)
        text = (
            f"City (UDDS) {pct:.0f} % / highway (HWFET) {100.0 - pct:.0f} % weighting "
            "(49 U.S.C. 32904(c), 40 CFR 600.210; the EcoCAR-style energy consumption takes "
            "the same split, not checked against a current EcoCAR rules text). The "
            "well-to-wheel GHG of grid electricity is the grid's CO2 at generation with its "
            "delivery loss, without the power plants' upstream fuel cycle or CH4/N2O: a "
            "lower bound (docs/metrics.md).\n\n" + markdown_table(tables.combined)
        )
    if not tables.plugin.empty:
        text += "\n### Plug-in, UF-weighted (SAE J1711 / J2841)\n\n" + markdown_table(tables.plugin)
    return text


def _audit(outcome: DesignOutcome, tables: ReportTables) -> str:
    frame = tables.audit
    if frame.empty:
        return "No cycle was evaluated.\n"
    parts = [
        "Where the energy went: the inputs (fuel and net battery chemical energy) "
        "against the wheel energy and every loss; the residual closes the balance.\n"
    ]
    for cycle in outcome.cycles:
        rows = frame[frame["cycle"] == cycle]
        rows = rows[(rows["energy [kWh]"] != 0.0) | rows["group"].isin(["wheels", "residual"])]
        parts.append(
            f"### {cycle}\n\n"
            + markdown_table(
                rows,
                [
                    "group",
                    "term",
                    "energy [kWh]",
                    "energy per distance [Wh/km]",
                    "share of input [%]",
                ],
            )
        )
    return "\n".join(parts)


def _operating_points(outcome: DesignOutcome, figures: Mapping[str, Path], root: Path) -> str:
    if not figures:
        return "Plots were not written (`--no-plots`).\n"
    parts = [
        _figure(figures, "soc", FIGURE_CAPTIONS["soc"], root),
        _figure(figures, "engine_points", FIGURE_CAPTIONS["engine_points"], root),
    ]
    for position in outcome.vehicle.machines:
        key = f"machine_{position}_points"
        parts.append(_figure(figures, key, figure_caption(key), root))
    return "\n".join(p for p in parts if p)


def _notes(outcome: DesignOutcome) -> str:
    if not outcome.notes:
        return "(none)\n"
    return "\n".join(f"- {note}" for note in outcome.notes) + "\n"


def _files(files: Mapping[str, str]) -> str:
    return "\n".join(f"- [`{name}`]({name}): {what}" for name, what in files.items()) + "\n"


def render_markdown(
    outcome: DesignOutcome,
    tables: ReportTables,
    figures: Mapping[str, Path],
    files: Mapping[str, str],
    root: Path,
) -> str:
    """The whole ``report.md``.

    Parameters
    ----------
    outcome, tables
        The design and its tables.
    figures
        Figure key -> written PNG (empty without plots).
    files
        Relative file name -> what it holds (the *Files* section).
    root
        The report folder; links are relative to it.
    """
    sections: dict[str, Callable[[], str]] = {
        "Summary": lambda: _summary(outcome, tables),
        "Targets versus achieved": lambda: _targets(outcome, tables),
        "Performance": lambda: _performance(tables, figures, root),
        "Component specifications": lambda: _components(tables),
        "Sizing trace": lambda: _sizing(outcome, tables),
        "Cycle results": lambda: _cycles(tables),
        "Combined metrics": lambda: _combined(outcome, tables),
        "Energy audit": lambda: _audit(outcome, tables),
        "Operating points": lambda: _operating_points(outcome, figures, root),
        "Notes": lambda: _notes(outcome),
        "Files": lambda: _files(files),
    }
    head = f"# Design report: {outcome.name}\n\nWritten by hevsize {__version__}.\n"
    body = [
        f"## {number}. {title}\n\n{sections[title]()}"
        for number, title in enumerate(SECTION_TITLES, start=1)
    ]
    return "\n".join([head, *body])
