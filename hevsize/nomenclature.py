"""Generate ``docs/nomenclature.md``: every public name of the core modules with its unit.

The unit of a name is read from its suffix (the single vocabulary of docs/design.md), so the
page cannot disagree with the code; ``tests/test_nomenclature.py`` regenerates it and fails
when the committed page is stale. Regenerate with::

    python -m hevsize.nomenclature > docs/nomenclature.md
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import sys
import types
from collections.abc import Iterator

#: Core modules whose public names the page lists, in reading order.
MODULES = (
    "hevsize.units",
    "hevsize.allocator",
    "hevsize.cycles",
    "hevsize.roadload",
    "hevsize.coastdown",
    "hevsize.components.engine",
    "hevsize.components.fuels",
    "hevsize.components.motor",
    "hevsize.components.battery",
    "hevsize.components.transmission",
    "hevsize.components.masses",
    "hevsize.components.maps",
    "hevsize.vehicle",
    "hevsize.evaluator",
    "hevsize.evaluator.results",
    "hevsize.evaluator.audit",
    "hevsize.evaluator.points",
    "hevsize.evaluator.reasons",
    "hevsize.evaluator.dwell",
    "hevsize.evaluator.strategies",
    "hevsize.evaluator.ecms",
    "hevsize.evaluator.rule_based",
    "hevsize.evaluator.candidates",
    "hevsize.performance",
    "hevsize.performance.sources",
    "hevsize.performance.forces",
    "hevsize.performance.acceleration",
    "hevsize.performance.limits",
    "hevsize.sizing",
    "hevsize.sizing.targets",
    "hevsize.sizing.pipeline",
    "hevsize.sizing.verify",
    "hevsize.sizing.trace",
    "hevsize.sizing.components",
    "hevsize.sizing.mass",
    "hevsize.sizing.rules",
    "hevsize.sizing.formulas",
    "hevsize.metrics",
    "hevsize.metrics.cycle",
    "hevsize.metrics.combined",
    "hevsize.metrics.plugin",
    "hevsize.metrics.factors",
    "hevsize.energy",
    "hevsize.design",
)

#: Unit suffixes, longest first so that ``_n_m`` wins over ``_m``.
SUFFIX_UNITS = (
    ("_g_per_kwh", "g/kWh"),
    ("_mpg_us", "mile/US gal"),
    ("_mpge", "mile/US gal gasoline-equivalent (33.705 kWh)"),
    ("_km_per_l", "km/L"),
    ("_wh_per_km", "Wh/km"),
    ("_g_per_km", "g/km"),
    ("_l_per_100km", "L/100 km"),
    ("_kg_per_m3", "kg/m³"),
    ("_kg_per_kg", "kg/kg"),
    ("_kg_per_j", "kg/J"),
    ("_kg_per_w", "kg/W"),
    ("_w_per_kg", "W/kg"),
    ("_j_per_kg", "J/kg"),
    ("_j_per_m3", "J/m³"),
    ("_j_per_m", "J/m"),
    ("_n_per_m2_per_s2", "N/(m/s)²"),
    ("_n_per_m_per_s", "N/(m/s)"),
    ("_n_m_per_rad_per_s", "N·m/(rad/s)"),
    ("_rad_per_s", "rad/s"),
    ("_m_per_s2", "m/s²"),
    ("_m_per_s", "m/s"),
    ("_g_per_s", "g/s"),
    ("_kg_m2", "kg·m²"),
    ("_n_m", "N·m"),
    ("_m2", "m²"),
    ("_m3", "m³"),
    ("_kg", "kg"),
    ("_ohm", "Ω"),
    ("_ah", "A·h"),
    ("_pa", "Pa"),
    ("_kph", "km/h"),
    ("_kw", "kW"),
    ("_kwh", "kWh"),
    ("_bytes", "byte"),
    ("_frac", "– (fraction)"),
    ("_pct", "%"),
    ("_mi", "mile"),
    ("_km", "km"),
    ("_w", "W"),
    ("_j", "J"),
    ("_n", "N"),
    ("_v", "V"),
    ("_a", "A"),
    ("_s", "s"),
    ("_m", "m"),
    ("_c", "°C"),
)


def unit_of(name: str) -> str:
    """The unit a name declares through its suffix, or '' when it declares none."""
    lowered = name.lower()
    for suffix, unit in SUFFIX_UNITS:
        if lowered.endswith(suffix) or lowered == suffix[1:]:
            return unit
    return ""


def _summary(obj: object) -> str:
    doc = inspect.getdoc(obj) or ""
    first = doc.strip().split("\n\n")[0].replace("\n", " ")
    return first.replace("|", "\\|")


def _attribute_docs(cls: type) -> dict[str, str]:
    """First line of each entry of the numpydoc ``Attributes`` / ``Parameters`` sections."""
    lines = (inspect.getdoc(cls) or "").splitlines()
    found: dict[str, str] = {}
    for index, line in enumerate(lines[:-1]):
        if not line or line[0].isspace() or not lines[index + 1].startswith("    "):
            continue
        description = lines[index + 1].strip().replace("|", "\\|")
        for name in line.split(":")[0].split(","):
            found.setdefault(name.strip().strip("`"), description)
    return found


def _field_unit(field: dataclasses.Field[object]) -> str:
    unit = unit_of(field.name)
    if not unit and str(field.type) in {"float", "float | None"}:
        return "–"
    return unit


def _rows_of_class(cls: type) -> Iterator[tuple[str, str, str]]:
    """(name, unit, summary) of a class's public fields and properties."""
    fields = dataclasses.fields(cls) if dataclasses.is_dataclass(cls) else ()
    described = _attribute_docs(cls)
    for field in fields:
        if not field.name.startswith("_"):
            yield (
                f"`{cls.__name__}.{field.name}`",
                _field_unit(field),
                described.get(field.name, ""),
            )
    for name, member in inspect.getmembers(cls):
        if name.startswith("_") or name in {f.name for f in fields}:
            continue
        if isinstance(member, property) or inspect.isfunction(member):
            yield f"`{cls.__name__}.{name}`", unit_of(name), _summary(member)


def _assigned_names(module: types.ModuleType) -> set[str]:
    """Names the module's own source assigns at top level (not the constants it imports)."""
    tree = ast.parse(inspect.getsource(module))
    names: set[str] = set()
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else []
        if isinstance(node, ast.AnnAssign):
            targets = [node.target]
        names.update(t.id for t in targets if isinstance(t, ast.Name))
    return names


def _rows_of_module(module: types.ModuleType) -> Iterator[tuple[str, str, str]]:
    names = getattr(module, "__all__", None) or [
        name for name in vars(module) if not name.startswith("_")
    ]
    assigned = _assigned_names(module)
    for name in names:
        obj = getattr(module, name)
        defined_elsewhere = getattr(obj, "__module__", None) != module.__name__
        if (inspect.ismodule(obj) or defined_elsewhere) and not isinstance(obj, int | float):
            continue
        if inspect.isclass(obj):
            yield f"`{name}`", "", _summary(obj)
            yield from _rows_of_class(obj)
        elif inspect.isfunction(obj):
            yield f"`{name}()`", unit_of(name), _summary(obj)
        elif isinstance(obj, int | float) and name.isupper() and name in assigned:
            yield f"`{name}`", unit_of(name), f"= {obj!r}"


def render() -> str:
    """The whole nomenclature page as Markdown."""
    lines = [
        "# Nomenclature",
        "",
        "Every public name of the core modules and its unit. Inside hevsize all quantities",
        "are SI; the unit of a name is its suffix (see the vocabulary in",
        "[design notes](design.md)). Engineering units (km/h, kW, kWh, Wh/km, %, rpm) appear",
        "only in YAML files and reports, named in the field (`speed_kph`, `power_kw`), and are",
        "converted once through `hevsize.units`.",
        "",
        "This page is generated from the code (`python -m hevsize.nomenclature >",
        "docs/nomenclature.md`); a test fails when it is out of date.",
        "",
        "## Unit suffixes",
        "",
        "| suffix | unit |",
        "|---|---|",
        *(f"| `{suffix}` | {unit} |" for suffix, unit in SUFFIX_UNITS),
    ]
    for module_name in MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError:
            continue
        rows = list(_rows_of_module(module))
        if not rows:
            continue
        lines += ["", f"## `{module_name}`", "", _summary(module), ""]
        lines += ["| name | unit | meaning |", "|---|---|---|"]
        lines += [f"| {name} | {unit} | {summary} |" for name, unit, summary in rows]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(render())
