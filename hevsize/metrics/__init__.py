"""Regulatory and EcoCAR-style energy arithmetic over plain numbers (layer 1, pure).

Per cycle (`cycle`): fuel mass to L/100 km, mpg and fuel Wh/km (LHV), tailpipe CO₂ by
carbon balance, battery DC and grid AC Wh/km, MPGe, well-to-wheel GHG and petroleum energy.
City/highway (`combined`): the EPA 55/45 weighting. Plug-ins (`plugin`): charge-depleting
range, SAE J2841 utility factor and SAE J1711 cycle-specific UF weighting. Factors
(`factors`): the sourced table ``hevsize/data/energy_factors.json``. See ``docs/metrics.md``.
"""

from hevsize.metrics.combined import (
    CITY_WEIGHT_FRAC,
    CombinedMetrics,
    combined_metrics,
    harmonic_per_quantity,
    weighted_per_distance,
)
from hevsize.metrics.cycle import (
    GASOLINE_GALLON_EQUIVALENT_J,
    CycleMetrics,
    co2_g_per_km,
    cycle_metrics,
    energy_wh_per_km,
    fuel_energy_j,
    fuel_l_per_100km,
    grid_ac_energy_j,
    l_per_100km_to_mpg_us,
    mpg_us,
    mpge,
    petroleum_wh_per_km,
    range_m,
    wtw_ghg_g_per_km,
)
from hevsize.metrics.factors import (
    EnergyFactors,
    blend_energy_shares,
    default_energy_factors,
    factor_table,
    load_energy_factors,
)
from hevsize.metrics.plugin import (
    CYCLE_UF_CURVES,
    UF_CURVES,
    ChargeDepletingRange,
    PluginMetrics,
    UtilityFactorCurve,
    charge_depleting_range,
    cycle_uf_curve,
    equivalent_all_electric_range_m,
    plugin_metrics,
    uf_curve,
    uf_increments_frac,
    utility_factor_frac,
    utility_factor_weighted,
)

__all__ = [
    "CITY_WEIGHT_FRAC",
    "CYCLE_UF_CURVES",
    "GASOLINE_GALLON_EQUIVALENT_J",
    "UF_CURVES",
    "ChargeDepletingRange",
    "CombinedMetrics",
    "CycleMetrics",
    "EnergyFactors",
    "PluginMetrics",
    "UtilityFactorCurve",
    "blend_energy_shares",
    "charge_depleting_range",
    "co2_g_per_km",
    "combined_metrics",
    "cycle_metrics",
    "cycle_uf_curve",
    "default_energy_factors",
    "energy_wh_per_km",
    "equivalent_all_electric_range_m",
    "factor_table",
    "fuel_energy_j",
    "fuel_l_per_100km",
    "grid_ac_energy_j",
    "harmonic_per_quantity",
    "l_per_100km_to_mpg_us",
    "load_energy_factors",
    "mpg_us",
    "mpge",
    "petroleum_wh_per_km",
    "plugin_metrics",
    "range_m",
    "uf_curve",
    "uf_increments_frac",
    "utility_factor_frac",
    "utility_factor_weighted",
    "weighted_per_distance",
    "wtw_ghg_g_per_km",
]
