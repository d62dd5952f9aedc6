"""Strategy-level checks: hybrid vs conventional, ECMS vs rule-based, plug-in, batch, API."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import GEARBOX, GLIDER, engine, p2_p4_design, vehicle

from hevsize.cycles import load_cycle
from hevsize.errors import HevsizeError, InputError
from hevsize.evaluator import (
    STEP_FIELDS,
    EcmsParams,
    Mode,
    UnmetDemandError,
    evaluate,
    evaluate_batch,
)
from hevsize.vehicle import Architecture, Vehicle

UDDS = load_cycle("udds")


@pytest.mark.parametrize("arch", ["p2", "p4", "p2_p4", "series", "mild48"])
def test_hybrid_uses_less_fuel_than_conventional_on_udds(arch: str) -> None:
    conventional = evaluate(vehicle("conventional"), UDDS)
    hybrid = evaluate(vehicle(arch), UDDS)
    assert abs(hybrid.nec_frac) <= 0.01  # charge sustained, so the comparison is fair
    assert hybrid.fuel_mass_kg < conventional.fuel_mass_kg


@pytest.mark.parametrize("arch", ["p2", "p4", "p2_p4", "series"])
def test_ecms_uses_no_more_fuel_than_rule_based(arch: str) -> None:
    ecms = evaluate(vehicle(arch), UDDS, strategy="ecms")
    rules = evaluate(vehicle(arch), UDDS, strategy="rule_based")
    # The rule-based run is not exactly charge sustaining, so the comparison is on the
    # equivalent fuel: fuel + s * battery chemical energy / LHV, with ECMS's own s (what
    # ECMS minimises; Paganelli et al. 2002). Raw fuel is compared too where the
    # rule-based run did not discharge the battery.
    lhv, s = vehicle(arch).fuel.lhv_j_per_kg, ecms.equivalence_factor

    def equivalent_kg(r: object) -> float:
        return r.fuel_mass_kg + s * r.audit.battery_chemical_j / lhv  # type: ignore[attr-defined]

    assert equivalent_kg(ecms) <= equivalent_kg(rules)
    if rules.nec_frac <= 0.0:
        assert ecms.fuel_mass_kg <= rules.fuel_mass_kg


def test_plug_in_depletes_then_sustains() -> None:
    phev = vehicle("phev")
    cycle = UDDS.repeat(8)
    result = evaluate(phev, cycle)
    assert result.soc_initial_frac == pytest.approx(phev.battery.soc_max_frac)
    cs = phev.cs_soc_frac  # near the bottom of the window for a plug-in
    assert cs is not None and cs < 0.5 * (phev.battery.soc_min_frac + phev.battery.soc_max_frac)
    switch = result.diagnostics["cd_end_time_s"]
    assert switch is not None
    # Electric only while depleting (no fuel before the switch); sustained after it.
    before = result.steps["time_s"] < switch
    assert np.sum(result.steps["fuel_rate_g_per_s"][before]) == 0.0
    assert result.fuel_mass_kg > 0.0
    assert result.soc_final_frac == pytest.approx(cs, abs=0.01)
    assert result.audit.relative_residual <= 1e-9


def test_unmet_demand_is_reported_or_raised() -> None:
    weak = Vehicle(
        name="weak",
        architecture=Architecture.conventional,
        glider=GLIDER,
        engine=engine(25e3),
        gearbox=GEARBOX,
    )
    us06 = load_cycle("us06")
    result = evaluate(weak, us06)
    assert result.unmet.n_steps > 0 and result.unmet.energy_j > 0.0
    worst = int(np.argmax(result.steps["deficit_power_w"]))
    assert result.unmet.time_of_max_s == result.steps["time_s"][worst]
    assert result.audit.relative_residual <= 1e-9
    with pytest.raises(UnmetDemandError, match="us06") as info:
        evaluate(weak, us06, on_unmet="error")
    assert isinstance(info.value, HevsizeError)


def test_batch_equals_single_designs() -> None:
    """Five designs of different engine, P2 and P4 sizes, in chunks of 2 (a chunk boundary
    inside the batch): every summary number and audit term equals the single run."""
    sizes = [(90e3, 20e3, 40e3), (110e3, 30e3, 50e3), (130e3, 15e3, 70e3), (80e3, 35e3, 30e3)]
    sizes.append((120e3, 25e3, 60e3))
    designs = [p2_p4_design(f"d{k}", p, m, r) for k, (p, m, r) in enumerate(sizes)]
    batch = evaluate_batch(designs, UDDS, chunk_size=2)
    assert len({round(r.fuel_mass_kg, 9) for r in batch}) == len(designs)  # sizes matter
    for design, got in zip(designs, batch, strict=True):
        single = evaluate(design, UDDS)
        assert got.fuel_mass_kg == pytest.approx(single.fuel_mass_kg, rel=1e-12)
        assert got.delta_soc_frac == pytest.approx(single.delta_soc_frac, abs=1e-12)
        assert got.battery_dc_energy_j == pytest.approx(single.battery_dc_energy_j, rel=1e-12)
        assert got.engine_starts == single.engine_starts
        assert got.audit.as_dict() == pytest.approx(single.audit.as_dict(), rel=1e-12)


def test_batch_rejects_mixed_architectures() -> None:
    with pytest.raises(InputError):
        evaluate_batch([vehicle("p2"), vehicle("conventional")], UDDS)


def test_fixed_equivalence_factor_orders_battery_use() -> None:
    cheap = evaluate(vehicle("p2_p4"), UDDS, strategy=EcmsParams(equivalence_factor=1.0))
    dear = evaluate(vehicle("p2_p4"), UDDS, strategy=EcmsParams(equivalence_factor=5.0))
    assert cheap.battery_dc_energy_j > dear.battery_dc_energy_j
    assert cheap.fuel_mass_kg < dear.fuel_mass_kg


def test_dataframe_has_every_step_field_and_unknown_strategy_is_an_input_error() -> None:
    result = evaluate(vehicle("p2_p4"), UDDS)
    frame = result.to_dataframe()
    assert len(frame) == UDDS.time_s.size - 1
    assert set(STEP_FIELDS) <= set(frame.columns)
    with pytest.raises(InputError, match="valid: ecms, rule_based"):
        evaluate(vehicle("p2"), UDDS, strategy="dp")


def test_engine_start_energy_enters_the_audit() -> None:
    result = evaluate(vehicle("p2"), UDDS, engine_start_energy_j=2000.0)
    assert result.audit.engine_start_j == pytest.approx(2000.0 * result.engine_starts)
    assert result.audit.relative_residual <= 1e-9


def test_choice_cache_equals_the_plain_argmin() -> None:
    """The memoised ECMS choice (argmin only where the bracketing choices differ) equals
    the argmin over every candidate at any s, in any query order."""
    from hevsize.evaluator.candidates import candidate_sets
    from hevsize.evaluator.ecms import ChoiceCache, choose
    from hevsize.evaluator.paths import Powertrain, cycle_steps

    veh = vehicle("p2_p4")
    steps = cycle_steps(veh, UDDS)
    sets = candidate_sets(Powertrain(veh), steps, EcmsParams().grid, 0.55)
    n = steps.n_steps
    window = (np.arange(n) >= n // 3).astype(float)
    base = np.full(n, 0.05)
    cache = ChoiceCache(sets, window, base)
    for s in (0.0, 8.0, 4.0, 2.0, 3.0, 2.5, 2.75, 7.9, 0.01, 2.6):
        expected = choose(sets, np.where(window > 0, s, base))
        for got, want in zip(cache.get(s), expected, strict=True):
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("arch", ["p2", "mild48", "p4", "p2_p4", "series"])
def test_rule_based_is_charge_sustaining(arch: str) -> None:
    result = evaluate(vehicle(arch), UDDS, strategy="rule_based")
    # SAE J1711: |NEC| <= 1 % of the fuel energy, by the SOC-threshold offset search.
    assert abs(result.nec_frac) <= 0.01
    assert result.diagnostics["converged"] is True
    assert abs(result.nec_frac - result.diagnostics["nec_frac"]) <= 1e-3
    assert result.audit.relative_residual <= 1e-9


@pytest.mark.parametrize("arch", ["p2", "mild48", "p2_p4"])
def test_rule_based_parallel_hybrids_sustain_charge_on_the_highway(arch: str) -> None:
    # Above the 60 km/h EV speed limit the engine runs, held in its torque band (>= 45 %
    # of WOT): its surplus charged the test P2 to NEC -6.6 % on HWFET whatever the SOC
    # thresholds. Above the SOC breakpoint the band's lower edge is 0 (load following).
    result = evaluate(vehicle(arch), load_cycle("hwfet"), strategy="rule_based")
    assert abs(result.nec_frac) <= 0.01 and result.diagnostics["converged"] is True
    assert result.soc_in_window


@pytest.mark.parametrize("cycle", ["hwfet", "us06", "wltc3b"])
def test_rule_based_series_follows_the_load_and_sustains_charge(cycle: str) -> None:
    # With its engine on (above the 60 km/h EV speed limit on most of HWFET) the series
    # car ran one fixed generator point: the test vehicle charged to NEC -7.6 % on HWFET
    # (-5.0 % on WLTC 3b) whatever the thresholds. The load follower's SOC-stepped bias
    # lets the threshold search sustain the charge.
    result = evaluate(vehicle("series"), load_cycle(cycle), strategy="rule_based")
    assert abs(result.nec_frac) <= 0.01 and result.diagnostics["converged"] is True
    assert result.soc_in_window and result.unmet.energy_j == 0.0
    steps = result.steps
    cap_w = 70e3  # the smaller of the 80 kW engine and the 70 kW generator
    # Engine on below 60 % of the cap at the wheels, the battery covers only the
    # follower's half grid step (2.5 %), its bias (5 %) or the latch's charge (10 %) and
    # the accessories, never the demand: |P| <= 20 % of the cap + 2 kW.
    light = (steps["mode"] == Mode.series) & (steps["wheel_power_w"] < 0.6 * cap_w)
    assert light.sum() > 100
    assert np.all(np.abs(steps["battery_power_w"][light]) <= 0.2 * cap_w + 2e3)


def test_the_window_guard_judges_the_trace_within_the_limits() -> None:
    # From 0.78 (window top 0.80) the raw trace, with braking at the window's loosest
    # charge limit, overshot the top (0.822) where the limited one, which the result
    # follows, stays inside (0.795): the guard took over, the NEC went to 7.45 %, the
    # corrected fuel to NaN.
    result = evaluate(vehicle("p2_p4"), load_cycle("hwfet"), initial_soc_frac=0.78)
    assert result.diagnostics["window_guard"] is False
    assert abs(result.nec_frac) <= 0.01 and result.soc_in_window
    assert np.isfinite(result.fuel_soc_corrected_kg)


@pytest.mark.parametrize(("arch", "soc0"), [("p2", 0.79), ("series", 0.795), ("mild48", 0.78)])
def test_converged_is_the_nec_of_the_reported_points(arch: str, soc0: float) -> None:
    # Started near the top of the window, the limit repair's discrete candidates charge
    # less than the clipped trace the search aimed at: `converged` is judged on the
    # repaired points (it had said True at NEC 41.6 % for the series car from 0.795).
    result = evaluate(vehicle(arch), UDDS, initial_soc_frac=soc0)
    assert result.diagnostics["converged"] == (abs(result.nec_frac) <= 0.01)
    assert result.soc_in_window and abs(result.audit.relative_residual) <= 1e-9


def test_the_top_of_the_soc_window_ends_charging() -> None:
    # A plug-in starting full (0.95) on HWFET: regeneration and engine charging stop at the
    # window's top, as a battery management does (the rules had charged it to 0.960).
    veh = vehicle("phev")
    pack = veh.battery
    assert pack is not None
    for strategy in ("rule_based", "ecms"):
        result = evaluate(veh, load_cycle("hwfet"), strategy=strategy)
        assert result.soc_max_frac <= pack.soc_max_frac + 1e-9, strategy
        assert result.soc_in_window and result.battery_limit_steps == 0
        assert abs(result.audit.relative_residual) <= 1e-9
    # The window limit by hand: from SOC 0.9499 over 1 s, the charge that ends at 0.95.
    soc, dt = 0.9499, 1.0
    limit = float(pack.max_charge_power_in_window_w(soc, dt))
    current, _ = pack.current_a(limit, soc)
    assert float(pack.soc_step(soc, current, dt)) == pytest.approx(0.95, abs=1e-12)
    assert limit > float(pack.max_charge_power_w(soc))  # tighter than the cells' limit here
    assert float(pack.max_charge_power_in_window_w(0.95, dt)) == 0.0
    assert float(pack.max_charge_power_in_window_w(0.5, dt)) == float(pack.max_charge_power_w(0.5))


def test_fixed_equivalence_factor_zero_is_used() -> None:
    # 0.0 is a value (battery energy free), not "unset".
    free = evaluate(
        vehicle("p2"),
        UDDS,
        strategy=EcmsParams(equivalence_factor=0.0, adaptive_gain_p=1.0),
    )
    assert free.equivalence_factor == 0.0


SHIPPED_HYBRIDS = ("p2_mild48_compact", "series_compact", "p2_p4_hybrid_suv")


@pytest.mark.parametrize("name", SHIPPED_HYBRIDS)
def test_rule_based_keeps_the_shipped_hybrids_inside_their_soc_window(name: str) -> None:
    # The limit repair used to swap the rules' engine-on charging points for engine-off
    # ones (the least fuel within the charge limit) and the rules steered by a SOC that
    # ignored the battery limits: the 48 V mild hybrid ended HWFET at SOC 0.10 (window
    # 0.30-0.80), the series compact at 0.15, the P2+P4 SUV fell to 0.18 on US06.
    from hevsize import api

    vehicle = api.load_vehicle(
        Path(__file__).resolve().parents[1] / "requirements_specs" / f"vehicle_{name}.yaml"
    )
    for cycle in ("udds", "hwfet", "us06", "wltc3b"):
        result = evaluate(vehicle, load_cycle(cycle), strategy="rule_based")
        assert result.soc_in_window, (cycle, result.soc_min_frac, result.soc_max_frac)
        # SAE J1711's 1 % on all 12 (before the engine band stepped down at a high SOC and
        # the series car followed the load, its engine surplus charged the mild hybrid and
        # the series car on HWFET whatever the thresholds: -1.4 %, -1.3 % on US06).
        assert abs(result.nec_frac) <= 0.01, (cycle, result.nec_frac)


def test_rule_based_series_charging_of_a_p2_p4_charges() -> None:
    # Series charging at its fixed generator point discharged the pack whenever the rear
    # machine needed more than the generator gave (+30.6 kW on US06, labelled 'charging');
    # where it would, the rules now charge in parallel.
    from hevsize import api
    from hevsize.evaluator.points import Mode

    suv = api.load_vehicle(
        Path(__file__).resolve().parents[1] / "requirements_specs" / "vehicle_p2_p4_hybrid_suv.yaml"
    )
    result = evaluate(suv, load_cycle("us06"), strategy="rule_based")
    series = (result.steps["mode"] == Mode.series) & (result.steps["speed_m_per_s"] > 0.0)
    assert series.any()  # still where it charges and meets the demand
    assert np.all(result.steps["battery_power_w"][series] < 0.0)
    assert result.unmet.energy_j == 0.0  # was 270 kJ, 22 of 23 steps series launches


@pytest.mark.parametrize("arch", ["mild48", "p2_p4", "series"])
def test_series_charge_points_lie_inside_the_generator_envelope(arch: str) -> None:
    # Under the engine's WOT only, the mild hybrid's first point asked its P2 for 64.5 N m
    # at 83.8 rad/s against a 41.65 N m generating limit (0.45 x 12 kW / 83.78 rad/s).
    from hevsize.evaluator.paths import Powertrain

    pt = Powertrain(vehicle(arch))
    assert pt.generator is not None
    machine, ratio = pt.generator
    speed, torque = pt.series_operating_points
    assert np.all(torque / ratio <= -machine.max_gen_torque_n_m(ratio * speed))
    assert np.all(torque <= pt.engine.max_torque_n_m(speed))


def test_the_rules_start_the_engine_where_ev_is_over_the_battery_limit() -> None:
    """The shipped P2 + P4 plug-in on US06 with the rules: near the top of its window the
    pack gives ~27 kW, and the rules chose EV points drawing 27-39 kW; the battery-limit
    repair then ran the engine for one step, so 4 engine runs lasted 1 s where the minimum
    on-time is 5 s (a review). An EV option over the discharge limit at the rules' SOC
    now starts the engine as the rules do: every run lasts the minimum on-time (a run the
    cycle's end cuts short aside)."""
    from hevsize.api import load_vehicle
    from hevsize.evaluator import RuleBasedParams

    root = Path(__file__).resolve().parents[1] / "requirements_specs"
    phev = load_vehicle(root / "vehicle_p2_p4_phev_suv.yaml")
    frame = evaluate(phev, load_cycle("us06"), strategy="rule_based").to_dataframe()
    on = frame["engine_on"].to_numpy().astype(int)
    dt = frame["dt_s"].to_numpy()
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on, [0]])))
    runs = [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if b < on.size]
    assert len(runs) > 10
    minimum = RuleBasedParams().min_engine_on_s
    assert min(float(dt[a:b].sum()) for a, b in runs) >= minimum - 1e-9
