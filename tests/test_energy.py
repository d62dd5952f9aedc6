"""The regulatory cycle evaluation per architecture: CS hybrids, BEVs, plug-in CD + CS runs."""

from dataclasses import replace
from functools import cache
from itertools import pairwise
from pathlib import Path

import pytest

from hevsize import api
from hevsize.energy import CS_REACHED_TOLERANCE_FRAC, EnergyEvaluation, _reached_cs, evaluate_energy

SPECS = Path(__file__).resolve().parents[1] / "requirements_specs"


@cache
def _energy(name: str) -> EnergyEvaluation:
    return evaluate_energy(api.load_vehicle(SPECS / f"vehicle_{name}.yaml"), ["udds", "hwfet"])


def test_plugin_depletes_in_steps_to_the_cs_soc_then_sustains() -> None:
    udds = _energy("p2_p4_phev_suv").cycles["udds"]
    socs = [r.soc_final_frac for r in udds.cd_results]
    assert len(socs) >= 2
    assert all(b < a for a, b in pairwise(socs))  # strictly depleting
    vehicle = api.load_vehicle(SPECS / "vehicle_p2_p4_phev_suv.yaml")
    assert vehicle.battery is not None
    # A plug-in depletes its usable window down to its CS SOC, 10 % of the window above
    # the bottom: 0.10 + 0.1 x (0.95 - 0.10) = 0.185.
    cs_soc = vehicle.cs_soc_frac
    assert cs_soc == pytest.approx(0.185, abs=1e-12)
    assert socs[-1] == pytest.approx(cs_soc, abs=2e-3)  # the transitional cycle ends at CS
    assert all(s > cs_soc + 1e-3 for s in socs[:-1])
    assert abs(udds.result.nec_frac) <= 0.01  # the CS run meets SAE J1711's 1 % NEC
    plugin = udds.plugin
    assert plugin is not None
    # The UF-weighted fuel lies between the (nearly fuel-free) CD runs and the CS run.
    cd_fuel = min(m.fuel_l_per_100km for m in udds.cd_metrics)
    assert cd_fuel < plugin.fuel_l_per_100km < udds.metrics.fuel_l_per_100km
    assert 0.0 < plugin.utility_factor_frac < 1.0


def test_the_transitional_cycle_is_the_one_whose_soc_reaches_the_cs_soc() -> None:
    # SAE J1711's transitional cycle is the repetition in which the vehicle changes from
    # charge-depleting to charge-sustaining operation. Its end SOC is no test: held about
    # the CS SOC, the SOC can end above it (a sized plug-in ended WLTC 3b at 0.196 against
    # 0.185, after regenerating in the final deceleration), and a later repetition that
    # starts there would be counted as depleting, inflating the CD range and the UF.
    vehicle = api.load_vehicle(SPECS / "vehicle_p2_p4_phev_suv.yaml")
    cs_soc = vehicle.cs_soc_frac
    assert cs_soc is not None
    for name in ("udds", "hwfet"):
        runs = _energy("p2_p4_phev_suv").cycles[name].cd_results
        assert all(r.soc_min_frac > cs_soc + CS_REACHED_TOLERANCE_FRAC for r in runs[:-1])
        last = runs[-1]
        assert last.soc_min_frac <= cs_soc + CS_REACHED_TOLERANCE_FRAC
        assert last.diagnostics["cd_end_time_s"] is not None  # ECMS switched to CS in it
        assert _reached_cs(vehicle, replace(last, soc_final_frac=cs_soc + 0.011))
        # A repetition ECMS ran charge depleting throughout is not transitional, even where
        # its lowest SOC came within the tolerance of the CS SOC on electricity alone (a
        # sized plug-in's second WLTC 3b: 0.588 -> 0.204, lowest 0.185999, no fuel; taken
        # as transitional, its CD cycle range was 46.5 km instead of 69.8 km).
        first = runs[0]
        assert first.diagnostics["cd_end_time_s"] is None
        assert not _reached_cs(vehicle, replace(first, soc_min_frac=cs_soc + 1e-6))
        # Without a recorded switch (rules, a fixed s): the SOC at the CS SOC, or within
        # the tolerance above it where the engine ran.
        rules = replace(first, diagnostics={}, fuel_mass_kg=0.0)
        assert _reached_cs(vehicle, replace(rules, soc_min_frac=cs_soc))
        assert not _reached_cs(vehicle, replace(rules, soc_min_frac=cs_soc + 1e-6))
        assert _reached_cs(vehicle, replace(rules, soc_min_frac=cs_soc + 1e-6, fuel_mass_kg=0.1))
        assert not _reached_cs(
            vehicle, replace(rules, soc_min_frac=cs_soc + 0.002, fuel_mass_kg=0.1)
        )


def test_bev_grid_energy_restores_the_chemical_energy_drawn() -> None:
    # E_AC = (sum Voc I dt / eta_coulombic) / eta_charger: more than the terminal energy,
    # by the discharge's own ohmic loss and the coulombic loss of the recharge.
    energy = _energy("bev_compact")
    vehicle = api.load_vehicle(SPECS / "vehicle_bev_compact.yaml")
    assert vehicle.battery is not None
    eta_c = vehicle.battery.cell.coulombic_efficiency_frac
    for cycle in energy.cycles.values():
        chemical_j = cycle.result.audit.battery_chemical_j
        assert cycle.metrics.grid_ac_energy_j == pytest.approx(
            chemical_j / eta_c / vehicle.charger_efficiency_frac, rel=1e-12
        )
        assert chemical_j > cycle.result.battery_dc_energy_j > 0.0
        assert cycle.metrics.fuel_mass_kg == 0.0


def test_cs_hybrid_draws_nothing_from_the_grid_and_combines_55_45() -> None:
    energy = _energy("p2_p4_hybrid_suv")
    city, highway = energy.cycles["udds"].metrics, energy.cycles["hwfet"].metrics
    assert city.grid_ac_energy_j == 0.0
    assert energy.combined is not None
    assert energy.combined.total_energy_wh_per_km == pytest.approx(
        0.55 * city.total_energy_wh_per_km + 0.45 * highway.total_energy_wh_per_km, rel=1e-12
    )


def test_hybrid_beats_the_conventional_car_on_udds_per_tonne() -> None:
    # Different gliders, so compare fuel energy per tonne-km: the hybrid recovers braking
    # energy and runs its engine at better points; on UDDS it must do clearly better.
    hybrid = _energy("p2_p4_hybrid_suv").cycles["udds"].metrics
    conventional = _energy("conventional_compact").cycles["udds"].metrics
    hybrid_mass = api.load_vehicle(SPECS / "vehicle_p2_p4_hybrid_suv.yaml").glider.mass_kg
    conv_mass = api.load_vehicle(SPECS / "vehicle_conventional_compact.yaml").glider.mass_kg
    assert hybrid.fuel_energy_wh_per_km / hybrid_mass < 0.8 * (
        conventional.fuel_energy_wh_per_km / conv_mass
    )


VEHICLES = sorted(SPECS.glob("vehicle_*.yaml"))


@pytest.mark.parametrize("spec", VEHICLES, ids=lambda p: p.stem)
def test_every_example_vehicle_closes_its_energy_audit(spec: Path) -> None:
    # Conservation of energy on the shipped vehicles over the urban, highway and aggressive
    # cycles, including US06 where some powertrains reach their limits: inputs (fuel LHV +
    # battery chemical) equal the wheel energy delivered plus every loss, to 1e-9.
    from hevsize import cycles
    from hevsize.evaluator import evaluate

    vehicle = api.load_vehicle(spec)
    for name in ("udds", "hwfet", "us06"):
        result = evaluate(vehicle, cycles.load_cycle(name))
        assert result.audit.relative_residual <= 1e-9, (name, result.audit.relative_residual)
        assert result.soc_in_window, name
