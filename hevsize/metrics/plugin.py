"""Plug-in hybrids: charge-depleting range, SAE J2841 utility factor, UF-weighted results.

Charge-depleting range (SAE J1711 terms)
----------------------------------------
The cycle is repeated from full charge; repetition :math:`k` draws :math:`E_k > 0` from the
pack (net DC energy, or SOC drop). With usable energy :math:`E_u` (full charge to the
charge-sustaining SOC), :math:`n` full CD cycles fit, :math:`\\sum_{k \\le n} E_k \\le E_u`,
and the **transitional cycle** :math:`n+1` reaches the CS SOC part-way, at the fraction

.. math:: f = \\frac{E_u - \\sum_{k \\le n} E_k}{E_{n+1}} \\in [0, 1).

The **charge-depleting cycle range** :math:`R_{cdc}` (J1711) is the distance of all CD
cycles including the transitional one, :math:`(n + \\lceil f \\rceil) D`; the
energy-interpolated CD range is :math:`R_{cd} = (n + f) D`.

Utility factor (SAE J2841)
--------------------------
.. math:: UF(d) = 1 - \\exp\\Big(-\\sum_{j=1}^{J} C_j \\big(d / ND\\big)^j\\Big)

Fleet UF (FUF, J2841 Table 2): :math:`ND` = 399.9 mi, :math:`C` = 10.52, −7.282, −26.37,
79.08, −77.36, 26.07. City and highway fleet UFs for a 55/45 city/highway weighting (J2841
Table 5, `CYCLE_UF_CURVES`: UDDS and HWFET; other cycles take the FUF). The fits are used
for :math:`d/ND \\le 2` (the city fit up to 1, where it stops rising), where they rise
monotonically to 1 within double precision; beyond it UF = 1 exactly (no overflow).

Cycle-specific UF weighting (SAE J1711)
---------------------------------------
With cumulative distances :math:`d_k` at the end of CD cycle :math:`k = 1..N` (the
transitional cycle last, :math:`d_N = R_{cdc}`), any per-distance result :math:`q`
(L/100 km, Wh/km, g/km) is weighted

.. math:: q_{UF} = \\sum_{k=1}^{N} \\big[UF(d_k) - UF(d_{k-1})\\big]\\, q_{CD,k}
          + \\big[1 - UF(R_{cdc})\\big]\\, q_{CS}, \\qquad d_0 = 0,

which is J1711's UF-weighted fuel and AC electric energy consumption. With no CD cycles it
is the CS result; when UF(:math:`R_{cdc}`) → 1 it is the UF-weighted CD result alone.

References
----------
.. [1] SAE J2841 (2010-09), *Utility Factor Definitions for Plug-In Hybrid Electric
   Vehicles Using Travel Survey Data*, Table 2 (FUF and MDIUF fits) and Table 5 (city and
   highway FUF), doi:10.4271/J2841_201009. Coefficients as also transcribed in U.S. EPA
   OMEGA, ``omega_model/policy/utility_factors.py`` (``FUF``, ``labelUF``, ``cityFUF``,
   ``highwayFUF``), which uses ND = 399 mi (FUF, city, highway) and 400 mi (MDIUF) and
   clips d/ND at 2.
.. [2] SAE J1711 (2010-06), *Recommended Practice for Measuring the Exhaust Emissions and
   Fuel Economy of Hybrid-Electric Vehicles, Including Plug-in Hybrid Vehicles*:
   charge-depleting cycle range, transitional cycle, cycle-specific UF weighting.
.. [3] 40 CFR 600.116-12: EPA use of SAE J1711 with the SAE J2841 utility factors.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hevsize.errors import InputError, located
from hevsize.metrics.cycle import CycleMetrics, FloatArray, l_per_100km_to_mpg_us, mpge
from hevsize.units import MILE_TO_M


@dataclass(frozen=True)
class UtilityFactorCurve:
    """One SAE J2841 utility-factor fit.

    Attributes
    ----------
    name
        Registry name.
    norm_distance_m
        Normalising distance ND [m].
    coefficients
        :math:`C_1 .. C_J` [-].
    max_distance_ratio
        Largest :math:`d/ND` [-] at which the fit is evaluated; UF = 1 beyond.
    source
        Table and document.
    """

    name: str
    norm_distance_m: float
    coefficients: tuple[float, ...]
    max_distance_ratio: float
    source: str


#: The shipped curves by name; ``"fleet"`` is the default (J1711 fleet-weighted results).
UF_CURVES: dict[str, UtilityFactorCurve] = {
    "fleet": UtilityFactorCurve(
        "fleet",
        399.9 * MILE_TO_M,
        (10.52, -7.282, -26.37, 79.08, -77.36, 26.07),
        2.0,
        "SAE J2841 (2010-09) Table 2, fleet utility factor (FUF), ND = 399.9 mi",
    ),
    "mdiuf": UtilityFactorCurve(
        "mdiuf",
        400.0 * MILE_TO_M,
        (13.1, -18.7, 5.22, 8.15, 3.53, -1.34, -4.01, -3.90, -1.15, 3.88),
        2.0,
        "SAE J2841 (2010-09) Table 2, multi-day individual UF (MDIUF, the EPA label UF), "
        "ND = 400 mi as in EPA OMEGA labelUF",
    ),
    # The fleet UF split into city and highway driving for a 55/45 city/highway weighting
    # (J2841 Table 5). The city fit turns down beyond d/ND = 1.036 (UF 0.99887) and
    # diverges by 2, so it is used up to d = ND only (UF 0.99883 there, 1 beyond).
    "city_fleet": UtilityFactorCurve(
        "city_fleet",
        399.0 * MILE_TO_M,
        (14.86, 2.965, -84.05, 153.7, -43.59, -96.94, 14.47, 91.70, -46.36),
        1.0,
        "SAE J2841 (2010-09) Table 5, city fleet UF (55/45 city/highway split), ND = 399 mi "
        "as in EPA OMEGA cityFUF",
    ),
    "highway_fleet": UtilityFactorCurve(
        "highway_fleet",
        399.0 * MILE_TO_M,
        (4.8, 13.0, -65.0, 120.0, -100.0, 31.0),
        2.0,
        "SAE J2841 (2010-09) Table 5, highway fleet UF (55/45 city/highway split), "
        "ND = 399 mi as in EPA OMEGA highwayFUF",
    ),
}
#: The curve each cycle's charge-depleting runs are weighted with: the city and highway
#: fleet curves for the cycles of the 55/45 combination, the fleet UF for any other.
CYCLE_UF_CURVES: dict[str, str] = {"udds": "city_fleet", "hwfet": "highway_fleet"}


def cycle_uf_curve(cycle_name: str) -> str:
    """The utility-factor curve for the charge-depleting runs of `cycle_name`."""
    return CYCLE_UF_CURVES.get(cycle_name.lower(), "fleet")


def uf_curve(name: str) -> UtilityFactorCurve:
    """Return a shipped utility-factor curve; the error lists the valid names."""
    try:
        return UF_CURVES[name]
    except KeyError:
        known = ", ".join(sorted(UF_CURVES))
        raise InputError(
            located(None, "metrics.uf_curve", f"unknown curve {name!r}; known: {known}")
        ) from None


def utility_factor_frac(distance_m: ArrayLike, curve: str = "fleet") -> FloatArray:
    """SAE J2841 utility factor [-] at a charge-depleting distance [m].

    >>> round(float(utility_factor_frac(40 * 1609.344)), 6)  # 40 mi, fleet UF
    0.617178
    """
    spec = uf_curve(curve)
    distance = np.asarray(distance_m, float)
    if np.any(distance < 0.0) or np.any(np.isnan(distance)):
        raise InputError(located(None, "metrics.distance_m", "must be >= 0"))
    x = distance / spec.norm_distance_m
    x_fit = np.minimum(x, spec.max_distance_ratio)
    exponent = np.polynomial.polynomial.polyval(x_fit, (0.0, *spec.coefficients))
    uf = -np.expm1(-exponent)
    return np.where(x >= spec.max_distance_ratio, 1.0, np.clip(uf, 0.0, 1.0))


@dataclass(frozen=True)
class ChargeDepletingRange:
    """Charge-depleting range from repeated cycles (SAE J1711 terms).

    Attributes
    ----------
    n_full_cycles
        Full CD cycles :math:`n` before the transitional cycle.
    transitional_frac
        Part of the transitional cycle driven before the CS SOC is reached, :math:`f` [-].
    cycle_distance_m
        Distance of one cycle :math:`D` [m].
    cd_range_m
        :math:`(n + f) D` [m].
    cycle_range_m
        :math:`R_{cdc} = (n + \\lceil f \\rceil) D` [m]: all CD cycles incl. the transitional.
    """

    n_full_cycles: int
    transitional_frac: float
    cycle_distance_m: float
    cd_range_m: float
    cycle_range_m: float

    @property
    def n_cd_cycles(self) -> int:
        """CD cycles including the transitional one, :math:`n + \\lceil f \\rceil`."""
        return self.n_full_cycles + (1 if self.transitional_frac > 0.0 else 0)


#: Relative tolerance below which a transitional fraction counts as a cycle boundary.
_BOUNDARY_REL_TOL = 1e-9


def _depletion_pair(
    usable_energy_j: float | None,
    energy_per_cycle_j: ArrayLike | None,
    usable_soc_frac: float | None,
    soc_drop_per_cycle_frac: ArrayLike | None,
) -> tuple[float, FloatArray]:
    """Pick the one given (usable, per-cycle) pair, energy or SOC."""
    pairs = ((usable_energy_j, energy_per_cycle_j), (usable_soc_frac, soc_drop_per_cycle_frac))
    complete = [pair for pair in pairs if pair[0] is not None and pair[1] is not None]
    n_given = sum(value is not None for pair in pairs for value in pair)
    if len(complete) != 1 or n_given != 2:
        problem = (
            "give either usable_energy_j with energy_per_cycle_j, "
            "or usable_soc_frac with soc_drop_per_cycle_frac"
        )
        raise InputError(located(None, "metrics.cd_range", problem))
    usable, per_cycle = complete[0]
    return float(usable or 0.0), np.atleast_1d(np.asarray(per_cycle, float))


def _full_cycles_and_fraction(usable: float, per_cycle: FloatArray) -> tuple[int, float]:
    """``n`` and ``f`` for per-repetition depletions; a single value repeats forever."""
    if per_cycle.size == 1:
        ratio = usable / float(per_cycle[0])
        n = int(np.floor(ratio + _BOUNDARY_REL_TOL * max(ratio, 1.0)))
        fraction = ratio - n
        return n, 0.0 if fraction < _BOUNDARY_REL_TOL else fraction
    cumulative = np.concatenate(([0.0], np.cumsum(per_cycle)))
    n = int(np.searchsorted(cumulative, usable * (1.0 + _BOUNDARY_REL_TOL), side="right")) - 1
    if n >= per_cycle.size:
        if cumulative[-1] >= usable * (1.0 - _BOUNDARY_REL_TOL):
            return per_cycle.size, 0.0
        problem = (
            f"the {per_cycle.size} repetitions deplete {cumulative[-1]:.6g} of the usable "
            f"{usable:.6g}; simulate more repetitions"
        )
        raise InputError(located(None, "metrics.cd_range", problem))
    fraction = (usable - cumulative[n]) / per_cycle[n]
    return n, 0.0 if fraction < _BOUNDARY_REL_TOL else float(fraction)


def charge_depleting_range(
    cycle_distance_m: float,
    *,
    usable_energy_j: float | None = None,
    energy_per_cycle_j: ArrayLike | None = None,
    usable_soc_frac: float | None = None,
    soc_drop_per_cycle_frac: ArrayLike | None = None,
) -> ChargeDepletingRange:
    """Charge-depleting range of a cycle repeated from full charge to the CS SOC.

    Parameters
    ----------
    cycle_distance_m
        Distance of one cycle [m].
    usable_energy_j, energy_per_cycle_j
        Usable DC energy from full charge to the CS SOC [J], and the net DC energy drawn in
        each repetition [J]: one value (every repetition alike) or one per repetition.
    usable_soc_frac, soc_drop_per_cycle_frac
        The same in SOC (give this pair instead of the energy pair) [-].

    Raises
    ------
    InputError
        Not exactly one pair given, a non-positive depletion, or a per-repetition
        sequence that ends before the CS SOC is reached.

    >>> r = charge_depleting_range(10_000.0, usable_energy_j=9.0e6, energy_per_cycle_j=4.0e6)
    >>> r.n_full_cycles, r.transitional_frac, r.cd_range_m, r.cycle_range_m
    (2, 0.25, 22500.0, 30000.0)
    """
    usable, per_cycle = _depletion_pair(
        usable_energy_j, energy_per_cycle_j, usable_soc_frac, soc_drop_per_cycle_frac
    )
    problems = []
    if not cycle_distance_m > 0.0:
        problems.append(located(None, "metrics.cycle_distance_m", "must be > 0"))
    if not usable >= 0.0:
        problems.append(located(None, "metrics.cd_range", "usable depletion must be >= 0"))
    if per_cycle.size == 0 or np.any(~(per_cycle > 0.0)):
        problems.append(located(None, "metrics.cd_range", "depletion per cycle must be > 0"))
    if problems:
        raise InputError(*problems)
    n, fraction = _full_cycles_and_fraction(usable, per_cycle)
    n_cd = n + (1 if fraction > 0.0 else 0)
    return ChargeDepletingRange(
        n_full_cycles=n,
        transitional_frac=fraction,
        cycle_distance_m=float(cycle_distance_m),
        cd_range_m=(n + fraction) * cycle_distance_m,
        cycle_range_m=n_cd * cycle_distance_m,
    )


def uf_increments_frac(cd_distances_m: ArrayLike, curve: str = "fleet") -> FloatArray:
    """Per-cycle UF increments :math:`UF(d_k) - UF(d_{k-1})` [-] of consecutive CD cycles."""
    distances = np.atleast_1d(np.asarray(cd_distances_m, float))
    cumulative = np.concatenate(([0.0], np.cumsum(distances)))
    return np.diff(utility_factor_frac(cumulative, curve))


def utility_factor_weighted(
    cd_values: ArrayLike, cd_distances_m: ArrayLike, cs_value: float, curve: str = "fleet"
) -> float:
    """SAE J1711 cycle-specific UF weighting of a per-distance result.

    Parameters
    ----------
    cd_values
        The result of each CD cycle, transitional cycle last (any per-distance unit).
    cd_distances_m
        Distance of each CD cycle [m].
    cs_value
        The charge-sustaining result, same unit.
    curve
        Utility-factor curve name (`UF_CURVES`).
    """
    values = np.atleast_1d(np.asarray(cd_values, float))
    distances = np.atleast_1d(np.asarray(cd_distances_m, float))
    if values.shape != distances.shape:
        where = "metrics.cd_values"
        raise InputError(located(None, where, "needs one distance per CD cycle value"))
    increments = uf_increments_frac(distances, curve)
    uf_at_range = float(increments.sum())
    return float(increments @ values) + (1.0 - uf_at_range) * cs_value


@dataclass(frozen=True)
class PluginMetrics:
    """UF-weighted plug-in hybrid results from a CD cycle sequence and a CS cycle.

    Attributes
    ----------
    uf_curve
        Utility-factor curve name.
    n_cd_cycles
        CD cycles including the transitional one, :math:`N`.
    cd_cycle_range_m
        :math:`R_{cdc}`, the distance of the CD cycles [m], the transitional one included
        (it burns fuel once charge sustaining: not an electric range).
    equivalent_all_electric_range_m
        :math:`R_{eaer} = R_{cdc} (1 - FC_{CD} / FC_{CS})` [m] (`equivalent_all_electric_range_m`
        the function): the part of :math:`R_{cdc}` the battery's energy stands for.
    utility_factor_frac
        :math:`UF(R_{cdc})` [-].
    uf_increments_frac
        :math:`UF(d_k) - UF(d_{k-1})` per CD cycle [-].
    cd_fuel_mass_kg, cd_grid_ac_energy_j
        Fuel [kg] and grid recharge energy [J] of the whole CD sequence.
    cs_fuel_l_per_100km, cs_mpg_us
        Charge-sustaining fuel consumption [L/100 km] and economy [mpg US].
    fuel_l_per_100km, fuel_energy_wh_per_km, battery_dc_wh_per_km, grid_ac_wh_per_km,
    total_energy_wh_per_km, co2_g_per_km, wtw_ghg_g_per_km, petroleum_wh_per_km
        UF-weighted per-distance results [as named].
    mpg_us, km_per_l, mpge
        Economies of the UF-weighted fuel and total energy [mpg US, km/L, MPGe].
    """

    uf_curve: str
    n_cd_cycles: int
    cd_cycle_range_m: float
    equivalent_all_electric_range_m: float
    utility_factor_frac: float
    uf_increments_frac: tuple[float, ...]
    cd_fuel_mass_kg: float
    cd_grid_ac_energy_j: float
    cs_fuel_l_per_100km: float
    cs_mpg_us: float
    fuel_l_per_100km: float
    fuel_energy_wh_per_km: float
    battery_dc_wh_per_km: float
    grid_ac_wh_per_km: float
    total_energy_wh_per_km: float
    co2_g_per_km: float
    wtw_ghg_g_per_km: float
    petroleum_wh_per_km: float
    mpg_us: float
    km_per_l: float
    mpge: float


def equivalent_all_electric_range_m(
    cd_cycle_range_m: float, cd_fuel_mass_kg: float, cs_fuel_mass_kg: float, cs_distance_m: float
) -> float:
    """Equivalent all-electric range of a blended plug-in [m].

    ``R_eaer = R_cdc (1 - FC_CD / FC_CS)`` with ``FC_CD`` the fuel per distance of the whole
    CD sequence (``m_CD / R_cdc``) and ``FC_CS`` that of the charge-sustaining cycle: the
    distance the CD sequence's fuel saving is worth at the CS consumption: the equivalent
    all-electric range of SAE J1711 (2010) for blended plug-ins, in the form of Duoba,
    Carlson and Wu, "Test procedure development for 'blended type' plug-in hybrid
    vehicles", SAE 2008-01-0457 (J1711's own text not reached to compare). Fuel mass or
    volume give the same ratio for one fuel. Clamped to ``[0, R_cdc]``; NaN where the CS
    cycle burns no fuel.
    """
    if not cs_fuel_mass_kg > 0.0 or not cs_distance_m > 0.0:
        return float("nan")
    saved_m = cd_fuel_mass_kg * cs_distance_m / cs_fuel_mass_kg  # CS distance of the CD fuel
    return float(min(max(cd_cycle_range_m - saved_m, 0.0), cd_cycle_range_m))


def _check_same_fuel(cd_cycles: Sequence[CycleMetrics], cs: CycleMetrics) -> None:
    others = sorted({c.fuel_name for c in cd_cycles} - {cs.fuel_name})
    if others:
        problem = f"CD cycles burn {others}, the CS cycle {cs.fuel_name!r}; use one fuel"
        raise InputError(located(None, "metrics.plugin", problem))


def plugin_metrics(
    cd_cycles: Sequence[CycleMetrics], cs: CycleMetrics, curve: str = "fleet"
) -> PluginMetrics:
    """UF-weight a charge-depleting cycle sequence (transitional cycle last) with a CS cycle.

    An empty ``cd_cycles`` (no CD range) gives the CS result.
    """
    _check_same_fuel(cd_cycles, cs)
    distances = [c.distance_m for c in cd_cycles]
    increments = uf_increments_frac(distances, curve) if cd_cycles else np.zeros(0)

    def weigh(name: str) -> float:
        values = [getattr(c, name) for c in cd_cycles]
        return utility_factor_weighted(values, distances, getattr(cs, name), curve)

    l_per_100km = weigh("fuel_l_per_100km")
    fuel_wh, grid_wh = weigh("fuel_energy_wh_per_km"), weigh("grid_ac_wh_per_km")
    with np.errstate(divide="ignore"):
        km_per_l = float(np.divide(100.0, l_per_100km))
    cd_range_m, cd_fuel_kg = float(sum(distances)), float(sum(c.fuel_mass_kg for c in cd_cycles))
    return PluginMetrics(
        uf_curve=curve,
        n_cd_cycles=len(cd_cycles),
        cd_cycle_range_m=cd_range_m,
        equivalent_all_electric_range_m=equivalent_all_electric_range_m(
            cd_range_m, cd_fuel_kg, cs.fuel_mass_kg, cs.distance_m
        ),
        utility_factor_frac=float(increments.sum()),
        uf_increments_frac=tuple(float(i) for i in increments),
        cd_fuel_mass_kg=cd_fuel_kg,
        cd_grid_ac_energy_j=float(sum(c.grid_ac_energy_j for c in cd_cycles)),
        cs_fuel_l_per_100km=cs.fuel_l_per_100km,
        cs_mpg_us=cs.mpg_us,
        fuel_l_per_100km=l_per_100km,
        fuel_energy_wh_per_km=fuel_wh,
        battery_dc_wh_per_km=weigh("battery_dc_wh_per_km"),
        grid_ac_wh_per_km=grid_wh,
        total_energy_wh_per_km=fuel_wh + grid_wh,
        co2_g_per_km=weigh("co2_g_per_km"),
        wtw_ghg_g_per_km=weigh("wtw_ghg_g_per_km"),
        petroleum_wh_per_km=weigh("petroleum_wh_per_km"),
        mpg_us=float(l_per_100km_to_mpg_us(l_per_100km)),
        km_per_l=km_per_l,
        mpge=float(mpge(fuel_wh + grid_wh)),
    )
