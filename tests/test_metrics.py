"""hevsize.metrics against hand calculations written out here (docs/metrics.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from hevsize.components.fuels import FUELS, get_fuel
from hevsize.errors import InputError
from hevsize.metrics import (
    UF_CURVES,
    CycleMetrics,
    charge_depleting_range,
    combined_metrics,
    cycle_metrics,
    equivalent_all_electric_range_m,
    grid_ac_energy_j,
    harmonic_per_quantity,
    load_energy_factors,
    mpge,
    plugin_metrics,
    range_m,
    uf_increments_frac,
    utility_factor_frac,
    utility_factor_weighted,
    weighted_per_distance,
)
from hevsize.units import GALLON_US_TO_L, KWH_TO_J, MILE_TO_M

MI = MILE_TO_M
E0 = get_fuel("gasoline_e0")  # GREET E0: rho = 744.7010 kg/m3, LHV = 43.44854 MJ/kg, wC 0.863
E10 = get_fuel("gasoline_e10")  # rho = 749.1655 kg/m3
UDDS_M = 11_990.0  # published UDDS distance, 11.99 km
HWFET_M = 16_510.0  # published HWFET distance, 16.51 km

# --- SAE J2841 fleet utility factor ------------------------------------------------------
# UF(d) = 1 - exp(-sum_j C_j x^j), x = d / 399.9 mi, C = 10.52, -7.282, -26.37, 79.08,
# -77.36, 26.07. Terms C_j x^j worked by hand (8 decimals):
#  20 mi: x = 0.05001250  -> 0.52613153 -0.01821411 -0.00329872 +0.00049474 -0.00002421
#                            +0.00000041 = 0.50508964  -> UF = 1 - e^-0.50508964 = 0.396549
#  40 mi: x = 0.10002501  -> 1.05226307 -0.07285642 -0.02638979 +0.00791591 -0.00077457
#                            +0.00002611 = 0.96018431  -> UF = 0.617178
#  60 mi: x = 0.15003751  -> 1.57839460 -0.16392695 -0.08906553 +0.04007431 -0.00588187
#                            +0.00029740 = 1.35989196  -> UF = 0.743311
# The published J2841 FUF table could not be reached to compare (the brief's recollection of
# about 0.41 / 0.63 / 0.75 is 0.01 above this fit; the EPA OMEGA code with ND = 399 mi gives
# 0.397 / 0.618 / 0.744, consistent with the hand values here).
UF_HAND = [
    (20.0, [0.52613153, -0.01821411, -0.00329872, 0.00049474, -0.00002421, 0.00000041]),
    (40.0, [1.05226307, -0.07285642, -0.02638979, 0.00791591, -0.00077457, 0.00002611]),
    (60.0, [1.57839460, -0.16392695, -0.08906553, 0.04007431, -0.00588187, 0.00029740]),
]


@pytest.mark.parametrize(("miles", "terms"), UF_HAND)
def test_fleet_uf_matches_hand_calculation(miles: float, terms: list[float]) -> None:
    expected = 1.0 - math.exp(-sum(terms))
    # atol 1e-6: the hand terms are rounded to 1e-8, six of them, so the sum is good to 5e-8.
    assert float(utility_factor_frac(miles * MI)) == pytest.approx(expected, abs=1e-6)


def test_uf_values_to_six_decimals() -> None:
    uf = utility_factor_frac(np.array([20.0, 40.0, 60.0]) * MI)
    np.testing.assert_allclose(uf, [0.396549, 0.617178, 0.743311], atol=1e-6)


# City and highway fleet UFs (J2841 Table 5), 40 mi: x = 40/399 = 0.10025063,
#  city    14.86x +2.965x^2 -84.05x^3 +153.7x^4 -43.59x^5 -96.94x^6 +14.47x^7 +91.70x^8
#          -46.36x^9 = 1.48972431 +0.02979881 -0.08468354 +0.01552467 -0.00044139
#          -0.00009841 +0.00000147 +0.00000094 -0.00000005 = 1.44982681 -> UF = 0.765389
#  highway 4.8x +13x^2 -65x^3 +120x^4 -100x^5 +31x^6 = 0.48120301 +0.13065245 -0.06548995
#          +0.01212075 -0.00101259 +0.00003147 = 0.55750513 -> UF = 0.427364
# (the fleet curve at 40 mi, 0.617, lies between: the highway miles are the longer trips).
UF_TABLE5_HAND = [
    (
        "city_fleet",
        1.48972431
        + 0.02979881
        - 0.08468354
        + 0.01552467
        - 0.00044139
        - 0.00009841
        + 0.00000147
        + 0.00000094
        - 0.00000005,
    ),
    ("highway_fleet", 0.48120301 + 0.13065245 - 0.06548995 + 0.01212075 - 0.00101259 + 0.00003147),
]


@pytest.mark.parametrize(("curve", "exponent"), UF_TABLE5_HAND)
def test_city_and_highway_fleet_uf_match_hand_calculation(curve: str, exponent: float) -> None:
    expected = 1.0 - math.exp(-exponent)
    assert float(utility_factor_frac(40.0 * MI, curve)) == pytest.approx(expected, abs=1e-6)


def test_the_55_45_cycles_take_the_city_and_highway_curves() -> None:
    from hevsize.metrics import cycle_uf_curve

    assert [cycle_uf_curve(c) for c in ("udds", "HWFET", "us06", "wltc3b")] == [
        "city_fleet",
        "highway_fleet",
        "fleet",
        "fleet",
    ]


@pytest.mark.parametrize("curve", sorted(UF_CURVES))
def test_uf_is_monotonic_and_saturates_at_one(curve: str) -> None:
    spec = UF_CURVES[curve]
    distance = np.linspace(0.0, 3.0 * spec.norm_distance_m, 30_001)
    uf = utility_factor_frac(distance, curve)
    assert uf[0] == 0.0
    assert np.all(np.diff(uf) >= 0.0)
    with np.errstate(all="raise"):  # no overflow, however far
        far = utility_factor_frac([2.0 * spec.norm_distance_m, 1e300], curve)
    np.testing.assert_array_equal(far, [1.0, 1.0])


def test_uf_rejects_negative_distance_and_unknown_curve() -> None:
    with pytest.raises(InputError, match="must be >= 0"):
        utility_factor_frac(-1.0)
    with pytest.raises(InputError, match="known: city_fleet, fleet, highway_fleet, mdiuf"):
        utility_factor_frac(1.0, "city")


# --- per-cycle conversions ---------------------------------------------------------------


def test_litres_per_100km_and_mpg_hand_case() -> None:
    # 0.5 kg E0 over 11.99 km: V = 0.5 / 744.7010 = 0.67141039 L -> 5.599753 L/100 km;
    # 0.67141039 L / 3.785411784 = 0.17736786 gal; 11.99 / 1.609344 = 7.45024059 mi;
    # 7.45024059 / 0.17736786 = 42.00446 mpg.
    m = cycle_metrics(UDDS_M, 0.5, E0)
    assert m.fuel_l_per_100km == pytest.approx(5.599753, rel=1e-6)
    assert m.mpg_us == pytest.approx(42.00446, rel=1e-6)
    assert m.km_per_l == pytest.approx(100.0 / 5.599753, rel=1e-6)
    assert m.fuel_volume_m3 == pytest.approx(0.67141039e-3, rel=1e-7)


def test_fuel_energy_through_lhv() -> None:
    # 0.5 kg x 43.448540 MJ/kg = 21.724270 MJ = 6034.52 Wh over 11.99 km = 503.2960 Wh/km.
    m = cycle_metrics(UDDS_M, 0.5, E0)
    assert m.fuel_energy_j == pytest.approx(21.724270e6, rel=1e-7)
    assert m.fuel_energy_wh_per_km == pytest.approx(503.2960, rel=1e-6)


def test_co2_by_carbon_balance() -> None:
    # 0.5 kg x 0.863 x 44.0095 / 12.011 = 1.581059 kg CO2 over 11.99 km = 131.8648 g/km.
    m = cycle_metrics(UDDS_M, 0.5, E0)
    assert m.co2_kg == pytest.approx(1.581059, rel=1e-6)
    assert m.co2_g_per_km == pytest.approx(131.8648, rel=1e-6)
    # EPA 8,887 g/gal over the same 0.17736786 gal: 131.4652 g/km; GREET E0 is 0.3 % above.
    epa_g_per_km = 0.17736786 * 8887.0 / 11.99
    assert m.co2_g_per_km == pytest.approx(epa_g_per_km, rel=0.005)


def test_bev_mpge_at_200_wh_per_km() -> None:
    # 33,705 Wh/gal / (200 Wh/km x 1.609344 km/mi) = 104.7166 MPGe.
    assert float(mpge(200.0)) == pytest.approx(104.7166, rel=1e-6)
    # A BEV drawing 1.8 kWh DC over 10 km through a 90 % charger: 2.0 kWh AC, 200 Wh/km.
    bev = cycle_metrics(10_000.0, 0.0, E10, 1.8 * KWH_TO_J, charger_efficiency_frac=0.9)
    assert bev.battery_dc_wh_per_km == pytest.approx(180.0, rel=1e-12)
    assert bev.grid_ac_wh_per_km == pytest.approx(200.0, rel=1e-12)
    assert bev.mpge == pytest.approx(104.7166, rel=1e-6)
    assert bev.mpg_us == math.inf and bev.fuel_l_per_100km == 0.0


def test_grid_energy_rules() -> None:
    assert float(grid_ac_energy_j(-5.0e5, 0.9)) == 0.0  # net charge: nothing from the grid
    assert float(grid_ac_energy_j(9.0e5, None)) == 0.0  # not a plug-in
    assert float(grid_ac_energy_j(9.0e5, 0.9)) == pytest.approx(1.0e6, rel=1e-12)
    with pytest.raises(InputError, match="charger_efficiency_frac: must be in"):
        grid_ac_energy_j(1.0, 0.0)


def test_hybrid_battery_energy_is_reported_not_bought() -> None:
    m = cycle_metrics(UDDS_M, 0.3, E10, 0.2 * KWH_TO_J, delta_soc_frac=-0.01, engine_on_frac=0.4)
    assert m.battery_dc_wh_per_km == pytest.approx(200.0 / 11.99, rel=1e-9)
    assert m.grid_ac_wh_per_km == 0.0
    assert m.total_energy_wh_per_km == m.fuel_energy_wh_per_km
    assert (m.delta_soc_frac, m.engine_on_frac) == (-0.01, 0.4)


def test_cycle_inputs_are_checked_all_at_once() -> None:
    with pytest.raises(InputError) as error:
        cycle_metrics(0.0, -1.0, E0, engine_on_frac=1.5)
    assert len(error.value.problems) == 3


def test_ranges_on_tank_and_battery() -> None:
    # 45 L tank at 0.67141039 L per 11.99 km: 67.02321 x 11.99 km = 803.6069 km.
    m = cycle_metrics(UDDS_M, 0.5, E0)
    assert float(range_m(45e-3, m.fuel_volume_m3, m.distance_m)) == pytest.approx(
        803.6069e3, rel=1e-6
    )
    # 10 kWh usable at 3 kWh per 11.99 km: 39.9667 km.
    assert float(range_m(10.0, 3.0, UDDS_M)) == pytest.approx(39_966.67, rel=1e-6)


# --- well-to-wheel factors ---------------------------------------------------------------


def test_wtw_ghg_and_petroleum_gasoline_hand_case() -> None:
    # 21.724270 MJ / 11.99 km = 1.8118657 MJ/km x 93.3 g/MJ = 169.0471 g CO2e/km.
    m = cycle_metrics(UDDS_M, 0.5, E0)
    assert m.wtw_ghg_g_per_km == pytest.approx(169.0471, rel=1e-6)
    assert m.petroleum_wh_per_km == pytest.approx(m.fuel_energy_wh_per_km, rel=1e-12)


def test_wtw_for_grid_electricity() -> None:
    # 200 Wh/km AC at the wall. EIA 2022: 390.0 g CO2 and 0.00542 petroleum per kWh
    # generated, 5 % lost in transmission and distribution, so per kWh at the wall
    # 390.0 / 0.95 = 410.526 g/kWh and 0.00542 / 0.95 = 0.0057053: 82.105 g/km and
    # 1.14105 Wh/km.
    bev = cycle_metrics(10_000.0, 0.0, E10, 1.8 * KWH_TO_J, charger_efficiency_frac=0.9)
    assert bev.wtw_ghg_g_per_km == pytest.approx(82.10526, rel=1e-6)
    assert bev.petroleum_wh_per_km == pytest.approx(1.141053, rel=1e-6)


def test_e10_ghg_blends_gasoline_and_corn_ethanol_by_energy() -> None:
    # E10 energy shares: 0.9 x 116,090 = 104,481 of 112,114 Btu/gal = 0.9319175 gasoline,
    # 0.0680825 ethanol. Default factors: gasoline 93.3 g/MJ, corn ethanol 51.4 g/MJ
    # (Scully et al. 2021): (0.9319175 x 93.3 + 0.0680825 x 51.4) x 3.6 MJ/kWh
    # = (86.947903 + 3.499441) x 3.6 = 325.610438 g/kWh.
    default = load_energy_factors()
    assert default.fuel_ghg_g_per_kwh["gasoline_e10"] == pytest.approx(325.610438, rel=1e-6)
    m = cycle_metrics(UDDS_M, 0.5, E10)
    assert m.wtw_ghg_g_per_km == pytest.approx(
        m.fuel_energy_wh_per_km * 325.610438 / 1000.0, rel=1e-6
    )
    # An override replaces the ethanol pathway: (86.947903 + 0.0680825 x 50) x 3.6
    # = 325.2673 g/kWh.
    factors = load_energy_factors(overrides={"fuels": {"ethanol": {"wtw_ghg": 50.0}}})
    g_per_kwh = factors.fuel_ghg_g_per_kwh["gasoline_e10"]
    assert g_per_kwh == pytest.approx(325.2673, rel=1e-6)
    assert factors.fuel_petroleum_frac["gasoline_e10"] == pytest.approx(0.9319175, rel=1e-6)
    with_factor = cycle_metrics(UDDS_M, 0.5, E10, factors=factors)
    assert with_factor.wtw_ghg_g_per_km == pytest.approx(
        with_factor.fuel_energy_wh_per_km * g_per_kwh / 1000.0, rel=1e-12
    )


def test_factor_overrides_and_errors() -> None:
    factors = load_energy_factors(overrides={"grid": {"ghg": 100.0, "petroleum": 0.0}})
    assert (factors.grid_ghg_g_per_kwh, factors.grid_petroleum_frac) == (100.0, 0.0)
    # eGRID2021: 386.6 g/kWh generated / 0.95 delivered.
    egrid = load_energy_factors("us_egrid2021").grid_ghg_g_per_kwh
    assert egrid == pytest.approx(386.6 / 0.95, rel=1e-12)
    # An override is a figure at the wall, the other grid factor keeps its delivery loss.
    only_ghg = load_energy_factors(overrides={"grid": {"ghg": 100.0}})
    assert only_ghg.grid_ghg_g_per_kwh == 100.0
    assert only_ghg.grid_petroleum_frac == pytest.approx(0.00542 / 0.95, rel=1e-12)
    # A null override keeps the table's value, as for the fuels.
    kept = load_energy_factors(overrides={"grid": {"ghg": None}}).grid_ghg_g_per_kwh
    assert kept == pytest.approx(390.0 / 0.95, rel=1e-12)
    with pytest.raises(InputError, match="unknown grid 'mars'"):
        load_energy_factors("mars")
    with pytest.raises(InputError, match="unknown key"):
        load_energy_factors(overrides={"fuels": {"gasoline_e0": {"ghg": 1.0}}})
    with pytest.raises(InputError, match="unknown key"):
        load_energy_factors(overrides={"fuels": {"kerosene": {}}})


def _factor_table() -> dict[str, object]:
    return json.loads((files("hevsize") / "data" / "energy_factors.json").read_text("utf-8"))


def test_energy_factor_registry_every_factor_has_unit_and_source() -> None:
    table = _factor_table()
    fuels, grids = table["fuels"], table["grids"]
    assert isinstance(fuels, dict) and isinstance(grids, dict)
    assert set(fuels) == set(FUELS), "every registered fuel has factors and no more"
    assert table["default_grid"] in grids
    entries = [fuels[f][k] for f in fuels if "blend_vol_frac" not in fuels[f] for k in fuels[f]]
    entries += [grids[g][k] for g in grids for k in ("ghg", "petroleum", "delivery_loss")]
    for entry in entries:
        assert entry["unit"] and entry["source"] and entry["basis"], entry
        assert isinstance(entry["verified"], bool) and "note" in entry
        assert entry["value"] is None or isinstance(entry["value"], float | int)
    docs = (Path(__file__).parents[1] / "docs" / "metrics.md").read_text("utf-8")
    for key in [*fuels, *grids]:
        assert f"`{key}`" in docs, f"docs/metrics.md does not list {key}"


def test_blend_recipes_match_the_fuel_table() -> None:
    # The recipe must be the one hevsize.components.fuels mixes: same density.
    for name, entry in _factor_table()["fuels"].items():  # type: ignore[attr-defined]
        if "blend_vol_frac" in entry:
            parts = entry["blend_vol_frac"]
            rho = sum(x * get_fuel(p).density_kg_per_m3 for p, x in parts.items())
            assert rho == pytest.approx(get_fuel(name).density_kg_per_m3, rel=1e-12), name


# --- 55/45 city/highway ------------------------------------------------------------------


def test_55_45_arithmetic_on_wh_per_km() -> None:
    # 10 CFR 474 App. A: 0.55 x 265 + 0.45 x 220 = 145.75 + 99.0 = 244.75 Wh/mi.
    assert float(weighted_per_distance(265.0, 220.0)) == pytest.approx(244.75, rel=1e-12)
    # 0.55 x 200 + 0.45 x 150 = 110 + 67.5 = 177.5 Wh/km.
    assert float(weighted_per_distance(200.0, 150.0)) == pytest.approx(177.5, rel=1e-12)


def test_harmonic_combined_fuel_economy() -> None:
    # 1 / (0.55/30 + 0.45/40) = 1 / (0.0183333 + 0.01125) = 1 / 0.0295833 = 33.80282 mpg.
    assert float(harmonic_per_quantity(30.0, 40.0)) == pytest.approx(33.80282, rel=1e-6)
    # A city cycle without fuel: 1 / (0 + 0.45/40) = 88.8889.
    assert float(harmonic_per_quantity(math.inf, 40.0)) == pytest.approx(88.88889, rel=1e-6)


def test_combined_metrics_of_two_cycles() -> None:
    # City 0.5 kg E10 / 11.99 km: 0.5/749.1655 = 0.6674092 L -> 5.566382 L/100 km.
    # Highway 0.6 kg / 16.51 km: 0.6/749.1655 = 0.8008911 L -> 4.850945 L/100 km.
    # Combined: 0.55 x 5.566382 + 0.45 x 4.850945 = 3.061510 + 2.182925 = 5.244436 L/100 km.
    city, highway = cycle_metrics(UDDS_M, 0.5, E10), cycle_metrics(HWFET_M, 0.6, E10)
    combined = combined_metrics(city, highway)
    assert combined.fuel_l_per_100km == pytest.approx(5.244436, rel=1e-6)
    assert combined.mpg_us == pytest.approx(
        float(harmonic_per_quantity(city.mpg_us, highway.mpg_us)), rel=1e-12
    )
    # 5.244436 L/100 km -> 19.06783 km/L x 3.785411784 / 1.609344 = 44.85031 mpg.
    assert combined.mpg_us == pytest.approx(44.85031, rel=1e-6)
    expected_wh = 0.55 * city.total_energy_wh_per_km + 0.45 * highway.total_energy_wh_per_km
    assert combined.total_energy_wh_per_km == pytest.approx(expected_wh, rel=1e-12)
    assert combined.mpge == pytest.approx(
        float(harmonic_per_quantity(city.mpge, highway.mpge)), rel=1e-12
    )


# --- charge-depleting range --------------------------------------------------------------


def test_cd_range_with_transitional_fraction() -> None:
    # 10 kWh usable, 3 kWh per UDDS: 3 full cycles (9 kWh), transitional 1/3;
    # R_cd = 3.3333 x 11.99 = 39.9667 km, R_cdc = 4 x 11.99 = 47.96 km.
    r = charge_depleting_range(
        UDDS_M, usable_energy_j=10.0 * KWH_TO_J, energy_per_cycle_j=3.0 * KWH_TO_J
    )
    assert (r.n_full_cycles, r.n_cd_cycles) == (3, 4)
    assert r.transitional_frac == pytest.approx(1.0 / 3.0, rel=1e-12)
    assert r.cd_range_m == pytest.approx(39_966.667, rel=1e-7)
    assert r.cycle_range_m == pytest.approx(47_960.0, rel=1e-12)


def test_cd_range_from_a_per_repetition_sequence_and_from_soc() -> None:
    # 3.2 + 3.0 + 2.9 = 9.1 kWh after 3 cycles; transitional (10 - 9.1) / 2.8 = 0.3214286.
    per_cycle = np.array([3.2, 3.0, 2.9, 2.8]) * KWH_TO_J
    r = charge_depleting_range(
        UDDS_M, usable_energy_j=10.0 * KWH_TO_J, energy_per_cycle_j=per_cycle
    )
    assert r.n_full_cycles == 3
    assert r.transitional_frac == pytest.approx(0.9 / 2.8, rel=1e-9)
    # SOC window 0.6, 0.25 per cycle: 2 full cycles, transitional 0.1 / 0.25 = 0.4.
    s = charge_depleting_range(HWFET_M, usable_soc_frac=0.6, soc_drop_per_cycle_frac=0.25)
    assert (s.n_full_cycles, s.transitional_frac) == (2, pytest.approx(0.4, rel=1e-9))


def test_cd_range_on_a_cycle_boundary_has_no_transitional_cycle() -> None:
    r = charge_depleting_range(UDDS_M, usable_soc_frac=0.9, soc_drop_per_cycle_frac=0.3)
    assert (r.n_full_cycles, r.transitional_frac, r.n_cd_cycles) == (3, 0.0, 3)
    assert r.cycle_range_m == pytest.approx(r.cd_range_m, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"usable_energy_j": 1.0}, "give either"),
        ({"usable_energy_j": 1.0, "energy_per_cycle_j": 1.0, "usable_soc_frac": 0.5}, "give"),
        ({"usable_energy_j": 5.0, "energy_per_cycle_j": [1.0, 1.0]}, "simulate more"),
        ({"usable_energy_j": 5.0, "energy_per_cycle_j": 0.0}, "must be > 0"),
    ],
)
def test_cd_range_errors(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InputError, match=message):
        charge_depleting_range(UDDS_M, **kwargs)  # type: ignore[arg-type]


# --- UF weighting ------------------------------------------------------------------------


def test_uf_weighting_hand_case() -> None:
    # Two 20-mi CD cycles, 0 and 1.0 L/100 km, CS 5.0 L/100 km:
    # dUF1 = UF(20) = 0.3965485, dUF2 = UF(40) - UF(20) = 0.6171777 - 0.3965485 = 0.2206292,
    # 0.3965485 x 0 + 0.2206292 x 1.0 + (1 - 0.6171777) x 5.0 = 2.1347407.
    distances = [20.0 * MI, 20.0 * MI]
    np.testing.assert_allclose(uf_increments_frac(distances), [0.3965485, 0.2206292], atol=1e-7)
    weighted = utility_factor_weighted([0.0, 1.0], distances, 5.0)
    assert weighted == pytest.approx(2.1347407, abs=1e-6)


def test_uf_weighting_limits() -> None:
    # No CD range: the CS result.
    assert utility_factor_weighted([], [], 5.0) == 5.0
    # UF(R_cdc) = 1 (3 x 500 mi, beyond 2 ND): the CD result alone.
    assert utility_factor_weighted([2.0, 2.0, 2.0], [500.0 * MI] * 3, 5.0) == pytest.approx(2.0)


def _phev_cd_cycle(dc_kwh: float, fuel_kg: float) -> CycleMetrics:
    return cycle_metrics(
        UDDS_M, fuel_kg, E0, dc_kwh * KWH_TO_J, charger_efficiency_frac=0.88, delta_soc_frac=-0.2
    )


def test_plugin_metrics_weight_fuel_and_grid_energy() -> None:
    cd = [_phev_cd_cycle(2.0, 0.0), _phev_cd_cycle(2.0, 0.0), _phev_cd_cycle(0.7, 0.3)]
    cs = cycle_metrics(UDDS_M, 0.45, E0, 0.0, charger_efficiency_frac=0.88)
    phev = plugin_metrics(cd, cs)
    increments = uf_increments_frac([UDDS_M] * 3)
    uf = float(utility_factor_frac(3 * UDDS_M))
    assert phev.utility_factor_frac == pytest.approx(uf, rel=1e-12)
    assert phev.cd_cycle_range_m == pytest.approx(3 * UDDS_M)
    grid = sum(i * c.grid_ac_wh_per_km for i, c in zip(increments, cd, strict=True))
    assert phev.grid_ac_wh_per_km == pytest.approx(grid, rel=1e-12)  # CS draws nothing
    fuel = increments[2] * cd[2].fuel_l_per_100km + (1.0 - uf) * cs.fuel_l_per_100km
    assert phev.fuel_l_per_100km == pytest.approx(fuel, rel=1e-12)
    assert phev.cd_grid_ac_energy_j == pytest.approx(4.7 * KWH_TO_J / 0.88, rel=1e-12)
    assert phev.cs_fuel_l_per_100km == cs.fuel_l_per_100km
    # A UF-weighted city and highway result combine 55/45 like any other.
    assert combined_metrics(phev, phev).fuel_l_per_100km == pytest.approx(phev.fuel_l_per_100km)


def test_equivalent_all_electric_range_by_hand() -> None:
    # Three UDDS CD cycles (R_cdc = 3 x 11 990 m = 35 970 m) burning 0 + 0 + 0.3 kg; the CS
    # cycle burns 0.45 kg over 11 990 m. FC_CD / FC_CS = (0.3 / 35 970) / (0.45 / 11 990)
    # = 0.2222, so R_eaer = 35 970 x (1 - 0.2222) = 35 970 - 0.3 x 11 990 / 0.45 = 27 976.7 m:
    # the transitional cycle's fuel is worth 2/3 of a UDDS at the CS consumption.
    cd = [_phev_cd_cycle(2.0, 0.0), _phev_cd_cycle(2.0, 0.0), _phev_cd_cycle(0.7, 0.3)]
    cs = cycle_metrics(UDDS_M, 0.45, E0, 0.0, charger_efficiency_frac=0.88)
    phev = plugin_metrics(cd, cs)
    assert abs(UDDS_M - 11_990.0) < 15.0  # the trace's own distance, 11.99 km
    expected = 3 * UDDS_M - 0.3 * UDDS_M / 0.45
    assert phev.equivalent_all_electric_range_m == pytest.approx(expected, rel=1e-12)
    assert phev.equivalent_all_electric_range_m < phev.cd_cycle_range_m
    # Limits: all-electric CD cycles give R_cdc; CD fuel beyond the CS rate gives 0; no CS
    # fuel (nothing to compare with) NaN.
    assert equivalent_all_electric_range_m(5e4, 0.0, 0.45, UDDS_M) == 5e4
    assert equivalent_all_electric_range_m(5e4, 5.0, 0.45, UDDS_M) == 0.0
    assert math.isnan(equivalent_all_electric_range_m(5e4, 0.0, 0.0, UDDS_M))


def test_plugin_metrics_without_cd_cycles_is_the_cs_result() -> None:
    cs = cycle_metrics(UDDS_M, 0.45, E0)
    phev = plugin_metrics([], cs)
    assert phev.utility_factor_frac == 0.0 and phev.n_cd_cycles == 0
    assert phev.fuel_l_per_100km == cs.fuel_l_per_100km
    assert phev.mpg_us == pytest.approx(cs.mpg_us, rel=1e-12)
    with pytest.raises(InputError, match="use one fuel"):
        plugin_metrics([cycle_metrics(UDDS_M, 0.1, E10)], cs)


def test_mpg_us_per_litre_constant() -> None:
    # Guard on the unit chain: 100 km/L... 1 L/100 km = 100 km/L = 235.2146 mpg.
    from hevsize.metrics import l_per_100km_to_mpg_us

    assert float(l_per_100km_to_mpg_us(1.0)) == pytest.approx(
        100.0 * 1000.0 / MILE_TO_M * GALLON_US_TO_L, rel=1e-15
    )
    assert float(l_per_100km_to_mpg_us(1.0)) == pytest.approx(235.2146, rel=1e-6)


def test_metrics_import_no_boundary_library() -> None:
    code = (
        "import sys, hevsize.metrics; "
        "print(','.join(m for m in ('typer','rich','pydantic','yaml','matplotlib') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
