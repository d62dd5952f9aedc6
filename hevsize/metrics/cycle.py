"""Per-cycle energy metrics: fuel consumption and economy, energy per distance, CO₂, MPGe.

Inputs are the totals of one drive cycle, in SI: distance [m], fuel mass [kg], the
battery's net DC energy at its terminals [J] (discharge positive) and the charger
efficiency. The model functions are vectorised (any broadcastable shapes); `cycle_metrics`
gathers them into one `CycleMetrics` record.

Which battery energy
--------------------
``battery_dc_energy_j`` is the **net DC energy delivered at the pack terminals** over the
cycle, :math:`E_{DC} = \\int V_{term} I \\,dt` (discharge positive): the quantity SAE
J1634 and SAE J1711 measure with a DC energy meter at the RESS terminals (their "DC
discharge energy" and net energy change, NEC). To restore the starting SOC the charger must
replace more than that: the pack's chemical (open-circuit) energy change, which exceeds
:math:`E_{DC}` in discharge by the internal resistive loss, divided by the coulombic
efficiency of the recharge. ``recharge_energy_j`` carries that figure when the cycle model
knows it (`hevsize.energy` passes the audit's chemical energy over the coulombic
efficiency), otherwise :math:`E_{DC}` stands in for it. The grid (AC, wall) energy is

.. math::

    E_{AC} = \\frac{\\max(E_{rech}, 0)}{\\eta_{chg}}

with :math:`\\eta_{chg}` the wall-to-terminal recharge efficiency; fold the pack's charging
loss into :math:`\\eta_{chg}` if it matters (J1634's measured :math:`E_{AC}` includes it).
A cycle that ends with more charge than it started (:math:`E_{DC} < 0`, e.g. a
charge-sustaining cycle ending slightly high) draws nothing from the grid and earns no
credit. For a vehicle that is not charged from the grid pass ``charger_efficiency_frac=None``:
its grid energy is zero and a non-zero :math:`E_{DC}` is only reported, since a hybrid's SOC
imbalance is corrected on the fuel side (SAE J1711; `hevsize.energy.reported_fuel_kg` passes
the corrected fuel), not bought from the grid.

MPGe
----
Miles per gallon of gasoline equivalent, energy-based with the EPA's 33.705 kWh per gallon
for every energy carrier: :math:`\\mathrm{MPGe} = d_{mi} \\cdot 33.705\\,\\mathrm{kWh} /
(E_{fuel,LHV} + E_{AC})`, electricity counted at the wall. For a pure gasoline vehicle this
differs from `mpg_us` by the ratio of the fuel's volumetric LHV to 33.705 kWh/gal (E10:
32.86 kWh/gal). FASTSim's ``mpgge`` uses the same energy-based convention (33.7 kWh/gal).

References
----------
.. [1] SAE J1634 (2017), *Battery Electric Vehicle Energy Consumption and Range Test
   Procedure*: recharge energy :math:`E_{AC}` measured at the wall, DC energy at the RESS.
.. [2] SAE J1711 (2010), *Recommended Practice for Measuring the Exhaust Emissions and Fuel
   Economy of Hybrid-Electric Vehicles, Including Plug-in Hybrid Vehicles*: NEC at the
   RESS terminals.
.. [3] U.S. EPA, 40 CFR 600.116-12 and the fuel economy label (Monroney) definition of MPGe:
   33.705 kWh of electricity per gallon of gasoline (EPA/DOE, fueleconomy.gov; 33.7 kWh
   = 121 MJ on the label).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hevsize.components.fuels import Fuel
from hevsize.errors import InputError, located
from hevsize.metrics.factors import EnergyFactors, default_energy_factors
from hevsize.units import GALLON_US_TO_L, KM_TO_M, KWH_TO_J, L_TO_M3, MILE_TO_M, WH_TO_J

FloatArray = NDArray[np.float64]

#: Energy of one gallon of gasoline equivalent for MPGe [J]: 33.705 kWh (EPA) [3].
GASOLINE_GALLON_EQUIVALENT_J: float = 33.705 * KWH_TO_J
#: 1 Wh/km in J/m.
_WH_PER_KM_TO_J_PER_M: float = WH_TO_J / KM_TO_M


def _ratio(numerator: ArrayLike, denominator: ArrayLike) -> FloatArray:
    """``numerator / denominator`` as float, inf where the denominator is 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.divide(np.asarray(numerator, float), np.asarray(denominator, float))


def fuel_l_per_100km(fuel_mass_kg: ArrayLike, distance_m: ArrayLike, fuel: Fuel) -> FloatArray:
    """Fuel consumption [L/100 km] from fuel mass through the fuel's density.

    .. math:: FC = \\frac{m_f / \\rho_f}{d} \\cdot \\frac{100\\,\\mathrm{km}}{1\\,\\mathrm{L}}
    """
    volume_l = np.asarray(fuel_mass_kg, float) / fuel.density_kg_per_m3 / L_TO_M3
    return _ratio(volume_l, np.asarray(distance_m, float) / (100.0 * KM_TO_M))


def mpg_us(fuel_mass_kg: ArrayLike, distance_m: ArrayLike, fuel: Fuel) -> FloatArray:
    """Fuel economy [miles per US gallon]; inf for a cycle that burns no fuel."""
    gallons = np.asarray(fuel_mass_kg, float) / fuel.density_kg_per_m3 / L_TO_M3 / GALLON_US_TO_L
    return _ratio(np.asarray(distance_m, float) / MILE_TO_M, gallons)


def l_per_100km_to_mpg_us(fuel_l_per_100km: ArrayLike) -> FloatArray:
    """Convert a consumption [L/100 km] to an economy [mpg US] (exact constants)."""
    km_per_l = _ratio(100.0, fuel_l_per_100km)
    return km_per_l * KM_TO_M / MILE_TO_M * GALLON_US_TO_L


def energy_wh_per_km(energy_j: ArrayLike, distance_m: ArrayLike) -> FloatArray:
    """Energy per distance [Wh/km] from an energy [J] over a distance [m]."""
    return _ratio(energy_j, distance_m) / _WH_PER_KM_TO_J_PER_M


def fuel_energy_j(fuel_mass_kg: ArrayLike, fuel: Fuel) -> FloatArray:
    """Fuel energy through the lower heating value [J]: :math:`E = m_f \\mathrm{LHV}`."""
    return np.asarray(fuel_mass_kg, float) * fuel.lhv_j_per_kg


def co2_g_per_km(fuel_mass_kg: ArrayLike, distance_m: ArrayLike, fuel: Fuel) -> FloatArray:
    """Tailpipe CO₂ [g/km] by carbon balance, all fuel carbon oxidised to CO₂.

    .. math:: \\mathrm{CO_2} = m_f \\, w_C \\, \\frac{M_{CO_2}}{M_C} \\Big/ d
    """
    co2_g = np.asarray(fuel_mass_kg, float) * fuel.co2_kg_per_kg * 1000.0
    return _ratio(co2_g, np.asarray(distance_m, float) / KM_TO_M)


def grid_ac_energy_j(
    battery_dc_energy_j: ArrayLike, charger_efficiency_frac: float | None
) -> FloatArray:
    """Grid (AC, wall) energy to restore the pack [J]: :math:`\\max(E_{DC}, 0)/\\eta_{chg}`.

    ``charger_efficiency_frac=None`` marks a vehicle not charged from the grid (returns 0).
    """
    dc = np.asarray(battery_dc_energy_j, float)
    if charger_efficiency_frac is None:
        return np.zeros_like(dc)
    if not 0.0 < charger_efficiency_frac <= 1.0:
        where = "metrics.charger_efficiency_frac"
        raise InputError(located(None, where, "must be in (0, 1]"))
    return np.maximum(dc, 0.0) / charger_efficiency_frac


def mpge(energy_wh_per_km: ArrayLike) -> FloatArray:
    """Miles per gallon of gasoline equivalent from energy per distance [Wh/km].

    .. math:: \\mathrm{MPGe} = \\frac{33{,}705\\,\\mathrm{Wh/gal}}
              {e\\,[\\mathrm{Wh/km}] \\times 1.609344\\,\\mathrm{km/mi}}

    >>> round(float(mpge(200.0)), 2)  # a BEV at 200 Wh/km from the wall
    104.72
    """
    j_per_m = np.asarray(energy_wh_per_km, float) * _WH_PER_KM_TO_J_PER_M
    return _ratio(GASOLINE_GALLON_EQUIVALENT_J, j_per_m * MILE_TO_M)


def wtw_ghg_g_per_km(
    fuel_energy_wh_per_km: ArrayLike,
    grid_ac_wh_per_km: ArrayLike,
    fuel_name: str,
    factors: EnergyFactors | None = None,
) -> FloatArray:
    """Well-to-wheel GHG [g CO₂e/km] from fuel LHV energy and grid AC energy per distance.

    .. math:: GHG = e_{fuel} f_{GHG,fuel} + e_{AC} f_{GHG,grid}

    NaN where a needed factor is missing from the table (see `hevsize.metrics.factors`);
    a zero energy needs no factor.
    """
    factors = factors or default_energy_factors()
    fuel_factor = factors.fuel_ghg_g_per_kwh.get(fuel_name)
    fuel_g_per_km = _weighted(fuel_energy_wh_per_km, fuel_factor) / 1000.0
    return fuel_g_per_km + _weighted(grid_ac_wh_per_km, factors.grid_ghg_g_per_kwh) / 1000.0


def petroleum_wh_per_km(
    fuel_energy_wh_per_km: ArrayLike,
    grid_ac_wh_per_km: ArrayLike,
    fuel_name: str,
    factors: EnergyFactors | None = None,
) -> FloatArray:
    """Petroleum energy use [Wh/km]: :math:`e_{fuel} p_{fuel} + e_{AC} p_{grid}`.

    NaN where a needed factor is missing from the table.
    """
    factors = factors or default_energy_factors()
    fuel_part = _weighted(fuel_energy_wh_per_km, factors.fuel_petroleum_frac.get(fuel_name))
    return fuel_part + _weighted(grid_ac_wh_per_km, factors.grid_petroleum_frac)


def _weighted(energy_wh_per_km: ArrayLike, factor: float | None) -> FloatArray:
    """``energy x factor``; 0 for zero energy, NaN where the factor is missing."""
    energy = np.asarray(energy_wh_per_km, float)
    if factor is None:
        return np.where(energy == 0.0, 0.0, np.nan)
    return energy * factor


def range_m(usable: ArrayLike, used_per_cycle: ArrayLike, distance_m: ArrayLike) -> FloatArray:
    """Range at a cycle's consumption [m]: :math:`R = d \\cdot Q_{usable} / Q_{cycle}`.

    ``usable`` and ``used_per_cycle`` share one unit: fuel volume [m³] or mass [kg] for the
    range on the tank, usable DC energy [J] for the range on the battery. inf when nothing
    is used.
    """
    return np.asarray(distance_m, float) * _ratio(usable, used_per_cycle)


@dataclass(frozen=True)
class CycleMetrics:
    """Energy metrics of one drive cycle (SI totals, then engineering-unit intensities).

    Attributes
    ----------
    fuel_name
        Registered fuel name.
    distance_m, fuel_mass_kg, fuel_volume_m3, fuel_energy_j
        Cycle totals [m, kg, m³, J (LHV)].
    co2_kg
        Tailpipe CO₂ by carbon balance [kg].
    battery_dc_energy_j
        Net DC energy at the pack terminals, discharge positive [J].
    grid_ac_energy_j
        Wall energy to restore the pack [J] (0 for a vehicle not charged from the grid).
    charger_efficiency_frac
        Wall-to-terminal recharge efficiency [-], None when not charged from the grid.
    delta_soc_frac
        SOC at the end minus SOC at the start [-] (pass-through).
    engine_on_frac
        Share of the cycle time with the engine on [-] (pass-through).
    fuel_l_per_100km, mpg_us, km_per_l
        Fuel consumption [L/100 km] and economy [mpg US, km/L] (inf without fuel).
    fuel_energy_wh_per_km, battery_dc_wh_per_km, grid_ac_wh_per_km
        Energy per distance [Wh/km]: fuel (LHV), battery DC, grid AC.
    total_energy_wh_per_km
        Fuel LHV energy plus grid AC energy [Wh/km] (the EcoCAR energy consumption).
    co2_g_per_km
        Tailpipe CO₂ [g/km].
    wtw_ghg_g_per_km, petroleum_wh_per_km
        Well-to-wheel GHG [g CO₂e/km] and petroleum energy [Wh/km] (NaN without a factor).
    mpge
        Miles per gallon gasoline equivalent of the total energy [mi/gal].
    """

    fuel_name: str
    distance_m: float
    fuel_mass_kg: float
    fuel_volume_m3: float
    fuel_energy_j: float
    co2_kg: float
    battery_dc_energy_j: float
    grid_ac_energy_j: float
    charger_efficiency_frac: float | None
    delta_soc_frac: float
    engine_on_frac: float
    fuel_l_per_100km: float
    mpg_us: float
    km_per_l: float
    fuel_energy_wh_per_km: float
    battery_dc_wh_per_km: float
    grid_ac_wh_per_km: float
    total_energy_wh_per_km: float
    co2_g_per_km: float
    wtw_ghg_g_per_km: float
    petroleum_wh_per_km: float
    mpge: float


def _check_cycle_inputs(
    distance_m: float, fuel_mass_kg: float, delta_soc_frac: float, engine_on_frac: float
) -> None:
    problems = []
    if not distance_m > 0.0:
        problems.append(located(None, "metrics.distance_m", "must be > 0"))
    if not fuel_mass_kg >= 0.0:
        problems.append(located(None, "metrics.fuel_mass_kg", "must be >= 0"))
    if not -1.0 <= delta_soc_frac <= 1.0:
        problems.append(located(None, "metrics.delta_soc_frac", "must be in [-1, 1]"))
    if not 0.0 <= engine_on_frac <= 1.0:
        problems.append(located(None, "metrics.engine_on_frac", "must be in [0, 1]"))
    if problems:
        raise InputError(*problems)


def cycle_metrics(
    distance_m: float,
    fuel_mass_kg: float,
    fuel: Fuel,
    battery_dc_energy_j: float = 0.0,
    *,
    charger_efficiency_frac: float | None = None,
    recharge_energy_j: float | None = None,
    delta_soc_frac: float = 0.0,
    engine_on_frac: float = 0.0,
    factors: EnergyFactors | None = None,
) -> CycleMetrics:
    """Gather the metrics of one cycle from its totals.

    Parameters
    ----------
    distance_m
        Distance driven [m] (> 0).
    fuel_mass_kg
        Fuel burnt [kg].
    fuel
        The fuel (`hevsize.components.fuels.get_fuel`).
    battery_dc_energy_j
        Net DC energy at the pack terminals, discharge positive [J] (module docstring).
    charger_efficiency_frac
        Wall-to-terminal recharge efficiency [-]; None for a vehicle not charged from the
        grid (no grid energy).
    recharge_energy_j
        DC energy the charger must deliver at the terminals to restore the starting SOC
        [J]; default `battery_dc_energy_j`. A cycle model that knows the pack's chemical
        energy change should pass it (divided by the coulombic efficiency): the terminal
        energy of a discharge is smaller than the chemical energy by the discharge's own
        ohmic loss, which the recharge must also replace.
    delta_soc_frac, engine_on_frac
        Passed through [-].
    factors
        Well-to-wheel factors; None uses `default_energy_factors`.

    >>> from hevsize.components.fuels import get_fuel
    >>> m = cycle_metrics(11_990.0, 0.5, get_fuel("gasoline_e10"))
    >>> round(m.fuel_l_per_100km, 3), round(m.mpg_us, 2)
    (5.566, 42.26)
    """
    _check_cycle_inputs(distance_m, fuel_mass_kg, delta_soc_frac, engine_on_frac)
    fuel_j = float(fuel_energy_j(fuel_mass_kg, fuel))
    recharge_j = battery_dc_energy_j if recharge_energy_j is None else recharge_energy_j
    grid_j = float(grid_ac_energy_j(recharge_j, charger_efficiency_frac))
    fuel_wh_per_km = float(energy_wh_per_km(fuel_j, distance_m))
    grid_wh_per_km = float(energy_wh_per_km(grid_j, distance_m))
    l_per_100km = float(fuel_l_per_100km(fuel_mass_kg, distance_m, fuel))
    return CycleMetrics(
        fuel_name=fuel.name,
        distance_m=float(distance_m),
        fuel_mass_kg=float(fuel_mass_kg),
        fuel_volume_m3=fuel_mass_kg / fuel.density_kg_per_m3,
        fuel_energy_j=fuel_j,
        co2_kg=fuel_mass_kg * fuel.co2_kg_per_kg,
        battery_dc_energy_j=float(battery_dc_energy_j),
        grid_ac_energy_j=grid_j,
        charger_efficiency_frac=charger_efficiency_frac,
        delta_soc_frac=float(delta_soc_frac),
        engine_on_frac=float(engine_on_frac),
        fuel_l_per_100km=l_per_100km,
        mpg_us=float(mpg_us(fuel_mass_kg, distance_m, fuel)),
        km_per_l=float(_ratio(100.0, l_per_100km)),
        fuel_energy_wh_per_km=fuel_wh_per_km,
        battery_dc_wh_per_km=float(energy_wh_per_km(battery_dc_energy_j, distance_m)),
        grid_ac_wh_per_km=grid_wh_per_km,
        total_energy_wh_per_km=fuel_wh_per_km + grid_wh_per_km,
        co2_g_per_km=float(co2_g_per_km(fuel_mass_kg, distance_m, fuel)),
        wtw_ghg_g_per_km=float(
            wtw_ghg_g_per_km(fuel_wh_per_km, grid_wh_per_km, fuel.name, factors)
        ),
        petroleum_wh_per_km=float(
            petroleum_wh_per_km(fuel_wh_per_km, grid_wh_per_km, fuel.name, factors)
        ),
        mpge=float(mpge(fuel_wh_per_km + grid_wh_per_km)),
    )
