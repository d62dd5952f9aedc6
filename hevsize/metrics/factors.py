"""Well-to-wheel GHG and petroleum factors: the table ``hevsize/data/energy_factors.json``.

Each factor in the table carries its value, unit, basis, source and a ``verified`` flag (see
the table's ``notes``). Fuel factors are per MJ of the fuel's lower heating value. Grid
factors are given in the table per kWh generated, with the grid's delivery loss (its
``delivery_loss``, U.S. EIA: ~5 % in transmission and distribution); `EnergyFactors` holds
them per kWh drawn from the grid (AC, at the wall), ``f / (1 - loss)``, as the metrics
count the grid energy there. A grid override is taken as a figure at the wall. Blends (E10, E85,
B20) take the mean of their components' factors weighted by each component's share of the
blend's LHV energy, computed from the volumetric recipe and the `Fuel` table:

.. math::

    s_i = \\frac{x_i \\rho_i \\mathrm{LHV}_i}{\\sum_k x_k \\rho_k \\mathrm{LHV}_k}, \\qquad
    f_\\text{blend} = \\sum_i s_i f_i

A factor the table leaves ``null`` (biodiesel GHG, hence B20) is `None`
here; the metrics that need it come out as NaN until a value is supplied through
``load_energy_factors(overrides=...)``, whose mapping mirrors the JSON layout, in the table's
units::

    {"fuels": {"ethanol": {"wtw_ghg": 55.0}}, "grid": {"ghg": 400.0, "petroleum": 0.01}}
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from importlib.resources import files
from types import MappingProxyType
from typing import Any

from hevsize.components.fuels import get_fuel
from hevsize.errors import InputError, located
from hevsize.units import KWH_TO_J

#: The table's file name inside ``hevsize/data``.
FACTORS_FILE = "energy_factors.json"
#: 1 MJ in J.
MJ_TO_J: float = 1.0e6

#: Accepted units per factor kind -> multiplier to the internal unit (g/kWh or J/J).
_GHG_FUEL_UNITS = {"g CO2e/MJ": KWH_TO_J / MJ_TO_J}
_GHG_GRID_UNITS = {"g CO2/kWh": 1.0, "g CO2e/kWh": 1.0}
_FRAC_UNITS = {"MJ/MJ": 1.0}
_LOSS_UNITS = {"kWh/kWh": 1.0}


@dataclass(frozen=True)
class EnergyFactors:
    """Well-to-wheel factors for one grid and every registered fuel.

    Attributes
    ----------
    grid_name
        Key of the grid entry used (``"us_eia_2022"``, ...) or ``"override"``.
    grid_ghg_g_per_kwh
        GHG per kWh of grid AC electricity [g/kWh], or None.
    grid_petroleum_frac
        Petroleum energy per unit of grid AC electricity [-], or None.
    fuel_ghg_g_per_kwh
        Fuel name -> WTW GHG per kWh of fuel LHV energy [g/kWh] (None: no factor).
    fuel_petroleum_frac
        Fuel name -> petroleum energy per unit of fuel LHV energy [-] (None: no factor).
    """

    grid_name: str
    grid_ghg_g_per_kwh: float | None
    grid_petroleum_frac: float | None
    fuel_ghg_g_per_kwh: Mapping[str, float | None]
    fuel_petroleum_frac: Mapping[str, float | None]


def _read_table() -> dict[str, Any]:
    text = (files("hevsize") / "data" / FACTORS_FILE).read_text("utf-8")
    table: dict[str, Any] = json.loads(text)
    return table


@lru_cache(maxsize=1)
def factor_table() -> Mapping[str, Any]:
    """The parsed ``energy_factors.json`` (read once; treat as read-only)."""
    return MappingProxyType(_read_table())


def _value(entry: Mapping[str, Any], units: Mapping[str, float], where: str) -> float | None:
    """Convert one table entry ``{"value", "unit", ...}`` to the internal unit."""
    unit = entry.get("unit")
    if unit not in units:
        raise InputError(located(FACTORS_FILE, f"{where}.unit", f"unknown unit {unit!r}"))
    value = entry.get("value")
    return None if value is None else float(value) * units[str(unit)]


def _merged(entry: Mapping[str, Any], override: Any) -> Mapping[str, Any]:
    """A table entry with its value replaced by an override given in the table's unit."""
    return entry if override is None else {**entry, "value": float(override)}


def _check_keys(given: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(given) - allowed)
    if unknown:
        known = ", ".join(sorted(allowed))
        raise InputError(located(None, where, f"unknown key(s) {unknown}; known: {known}"))


def _component_factors(
    fuels: Mapping[str, Any], overrides: Mapping[str, Any]
) -> tuple[dict[str, float | None], dict[str, float | None]]:
    """GHG [g/kWh] and petroleum [-] factors of the non-blend fuels, overrides applied."""
    ghg: dict[str, float | None] = {}
    petroleum: dict[str, float | None] = {}
    for name, entry in fuels.items():
        if "blend_vol_frac" in entry:
            continue
        override = overrides.get(name, {})
        _check_keys(override, {"wtw_ghg", "petroleum"}, f"energy_factors.fuels.{name}")
        where = f"fuels.{name}"
        ghg[name] = _value(
            _merged(entry["wtw_ghg"], override.get("wtw_ghg")), _GHG_FUEL_UNITS, where
        )
        petroleum[name] = _value(
            _merged(entry["petroleum"], override.get("petroleum")), _FRAC_UNITS, where
        )
    return ghg, petroleum


def blend_energy_shares(parts_vol_frac: Mapping[str, float]) -> dict[str, float]:
    """Share of each component in a blend's LHV energy [-], from volume fractions.

    >>> shares = blend_energy_shares({"gasoline_e0": 0.9, "ethanol": 0.1})
    >>> round(shares["gasoline_e0"], 4)
    0.9319
    """
    energy = {p: x * get_fuel(p).lhv_j_per_m3 for p, x in parts_vol_frac.items()}
    total = sum(energy.values())
    return {p: e / total for p, e in energy.items()}


def _blend(shares: Mapping[str, float], factors: Mapping[str, float | None]) -> float | None:
    """Energy-weighted mean of component factors; None if any component has none."""
    values = [factors.get(part) for part in shares]
    if any(v is None for v in values):
        return None
    return sum(shares[p] * float(factors[p] or 0.0) for p in shares)


def _grid_factors(
    grid_name: str | None, override: Mapping[str, Any]
) -> tuple[str, float | None, float | None]:
    table = factor_table()
    name = grid_name or str(table["default_grid"])
    if name not in table["grids"]:
        known = ", ".join(sorted(table["grids"]))
        raise InputError(
            located(None, "energy_factors.grid", f"unknown grid {name!r}; known: {known}")
        )
    _check_keys(override, {"ghg", "petroleum"}, "energy_factors.grid")
    entry = table["grids"][name]
    where = f"grids.{name}"
    # The table's grid factors are per kWh generated; the metrics count kWh at the wall.
    loss = _value(entry["delivery_loss"], _LOSS_UNITS, f"{where}.delivery_loss")
    if loss is None or not 0.0 <= loss < 1.0:
        raise InputError(located(FACTORS_FILE, f"{where}.delivery_loss", "must be in [0, 1)"))

    def at_wall(kind: str, units: Mapping[str, float]) -> float | None:
        if override.get(kind) is None:  # as for the fuels: a null override keeps the table's
            return _delivered(entry[kind], units, loss, where)
        # An override is a figure at the wall, in the table's unit.
        return _value(_merged(entry[kind], override[kind]), units, where)

    label = name if not override else f"{name} (overridden)"
    return label, at_wall("ghg", _GHG_GRID_UNITS), at_wall("petroleum", _FRAC_UNITS)


def _delivered(
    entry: Mapping[str, Any], units: Mapping[str, float], loss: float, where: str
) -> float | None:
    """A grid factor per kWh generated, per kWh delivered at the wall: ``f / (1 - loss)``
    (the share ``loss`` of the electricity transmitted is lost on its way; U.S. EIA,
    FAQ "How much electricity is lost in electricity transmission and distribution in the
    United States?", 2023: about 5 %)."""
    value = _value(entry, units, where)
    return None if value is None else value / (1.0 - loss)


def load_energy_factors(
    grid: str | None = None, overrides: Mapping[str, Any] | None = None
) -> EnergyFactors:
    """Build the factor set for one grid, with optional overrides in the table's units.

    Parameters
    ----------
    grid
        Key of ``grids`` in the table; None takes its ``default_grid``.
    overrides
        ``{"fuels": {name: {"wtw_ghg": g CO2e/MJ, "petroleum": MJ/MJ}},
        "grid": {"ghg": g/kWh, "petroleum": MJ/MJ}}``; any part may be left out. Blends
        follow overridden components.

    Raises
    ------
    InputError
        Unknown grid, fuel or key.

    >>> factors = load_energy_factors()
    >>> round(factors.fuel_ghg_g_per_kwh["gasoline_e0"], 2)  # 93.3 g/MJ x 3.6 MJ/kWh
    335.88
    """
    overrides = overrides or {}
    _check_keys(overrides, {"fuels", "grid"}, "energy_factors")
    fuels = factor_table()["fuels"]
    fuel_overrides = overrides.get("fuels", {})
    _check_keys(fuel_overrides, set(fuels), "energy_factors.fuels")
    ghg, petroleum = _component_factors(fuels, fuel_overrides)
    for name, entry in fuels.items():
        if "blend_vol_frac" in entry:
            shares = blend_energy_shares(entry["blend_vol_frac"])
            ghg[name], petroleum[name] = _blend(shares, ghg), _blend(shares, petroleum)
    name, grid_ghg, grid_petroleum = _grid_factors(grid, overrides.get("grid", {}))
    return EnergyFactors(
        grid_name=name,
        grid_ghg_g_per_kwh=grid_ghg,
        grid_petroleum_frac=grid_petroleum,
        fuel_ghg_g_per_kwh=MappingProxyType(ghg),
        fuel_petroleum_frac=MappingProxyType(petroleum),
    )


@lru_cache(maxsize=1)
def default_energy_factors() -> EnergyFactors:
    """The shipped factors for the default grid, no overrides (cached)."""
    return load_energy_factors()
