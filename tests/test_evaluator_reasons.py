"""Why the engine runs (`EngineOnReason`): every step labelled, consistently with the engine
state, with the rules of the strategy that chose it, and with limits computed by hand."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import vehicle

from hevsize.cycles import Cycle, load_cycle
from hevsize.evaluator import CycleResult, EcmsParams, RuleBasedParams, evaluate
from hevsize.evaluator.points import EngineOnReason as Why
from hevsize.units import KPH_TO_M_PER_S

ECMS_LABELS = {
    Why.off,
    Why.demand,
    Why.charging,
    Why.least_cost,
    Why.min_on_time,
    Why.min_off_time,
}
RULE_LABELS = {
    Why.off,
    Why.demand,
    Why.charging,
    Why.power_threshold,
    Why.speed_threshold,
    Why.low_soc,
    Why.min_on_time,
}
ARCHS = ("conventional", "bev", "p2", "mild48", "p4", "p2_p4", "series", "phev")


def reasons(result: CycleResult) -> np.ndarray:
    return np.asarray(result.steps["engine_on_reason"])


@pytest.mark.parametrize("strategy", ["ecms", "rule_based"])
@pytest.mark.parametrize("arch", ARCHS)
def test_every_step_is_labelled_consistently_with_the_engine(arch: str, strategy: str) -> None:
    r = evaluate(vehicle(arch), load_cycle("udds"), strategy=strategy)
    why, on = reasons(r), np.asarray(r.steps["engine_on"])
    np.testing.assert_array_equal(why != Why.off, on)
    # The time per reason adds up to the engine-on time (a partition of the steps).
    total = sum(r.engine_on_time_by_reason_s().values())
    assert total == pytest.approx(r.engine_on_frac * r.duration_s, rel=1e-12, abs=1e-9)
    labels = set(np.unique(why).tolist())
    if arch == "conventional":
        assert labels == {Why.no_stop_start}  # no battery: the engine idles throughout
    elif arch == "bev":
        assert labels == {Why.off}
    else:
        assert labels <= (ECMS_LABELS if strategy == "ecms" else RULE_LABELS)
    modes = r.time_by_mode_s()  # a partition of the cycle time, too
    assert sum(modes.values()) == pytest.approx(r.duration_s, rel=1e-12)
    ev = np.asarray(r.steps["mode"]) == 1
    assert modes["ev"] == pytest.approx(float(np.sum(r.steps["dt_s"][ev])), rel=1e-12)
    assert not np.any(on[ev])  # EV mode: engine off
    frame = r.to_dataframe()
    assert set(frame.loc[frame["engine_on"], "engine_on_reason_name"]) <= {w.name for w in Why}


@pytest.mark.parametrize("arch", ["p2", "p2_p4", "series"])
def test_ecms_charging_label_means_net_charging(arch: str) -> None:
    r = evaluate(vehicle(arch), load_cycle("udds"))
    why, power = reasons(r), np.asarray(r.steps["battery_power_w"])
    assert np.any(why == Why.charging) and np.any(why == Why.least_cost)
    assert np.all(power[why == Why.charging] < 0.0)
    assert np.all(power[why == Why.least_cost] >= 0.0)


def _machines_peak_w(arch: str) -> float:
    v = vehicle(arch)
    motors = [v.p2_motor, *(a.motor for a in (v.front_axle, v.rear_axle) if a is not None)]
    return sum(m.peak_power_w for m in motors if m is not None)


@pytest.mark.parametrize("strategy", ["ecms", "rule_based"])
@pytest.mark.parametrize("arch", ["mild48", "p4", "p2"])
def test_the_engine_is_needed_where_the_demand_exceeds_the_machines(
    arch: str, strategy: str
) -> None:
    """Electric-only wheel power cannot exceed the sum of the machines' peak (shaft) powers,
    losses only reduce it: wherever the demand is above that sum (12 kW mild hybrid, 80 kW
    rear e-axle of the P4, 30 kW P2: US06 has 40 to 299 such steps) the engine must run
    and the label must be ``demand``, whatever the strategy would have preferred."""
    r = evaluate(vehicle(arch), load_cycle("us06"), strategy=strategy)
    over = np.asarray(r.steps["wheel_power_w"]) > _machines_peak_w(arch)
    assert over.sum() >= 40
    assert np.all(reasons(r)[over] == Why.demand)


@pytest.mark.parametrize("arch", ["p2", "mild48", "p2_p4"])
def test_a_nearly_free_battery_runs_the_engine_only_for_demand(arch: str) -> None:
    """At s = 0.05 a joule from the battery costs 1/20 of a joule of fuel, while any engine
    point burns at least its shaft power / 0.4 in fuel: ECMS then picks an engine-off point
    wherever one is available, so every engine-on step must be ``demand``. A wrong EV
    availability (an infeasible or deficient engine-off candidate counted) shows here as
    ``least_cost`` or ``charging`` steps."""
    r = evaluate(vehicle(arch), load_cycle("us06"), strategy=EcmsParams(equivalence_factor=0.05))
    why = reasons(r)
    assert np.any(why == Why.demand)
    assert set(np.unique(why[why != Why.off]).tolist()) == {Why.demand}


@pytest.mark.parametrize("cycle", ["udds", "us06"])
@pytest.mark.parametrize("arch", ["p2", "p2_p4", "p4", "mild48"])
def test_rule_labels_follow_the_rules(arch: str, cycle: str) -> None:
    """Each rule-based label checked against its rule from the reported steps (defaults of
    `RuleBasedParams`: EV below 12 kW, 9 kW while the engine runs, and below 60 km/h; EV
    minimum CS - 3 %, charge latch released above CS - 1 %; engine on at least 5 s). The
    SOC thresholds move with the charge-sustaining offset the rules were run at. The SOC
    checked is the reported trace, which the rules' own estimate equals except where the
    battery limits cut regeneration: 1e-3 of tolerance (measured gap: none)."""
    p, v = RuleBasedParams(), vehicle(arch)
    r = evaluate(v, load_cycle(cycle), strategy="rule_based")
    why, st = reasons(r), r.steps
    assert v.cs_soc_frac is not None
    cs = v.cs_soc_frac + float(r.diagnostics.get("soc_offset_frac", 0.0))
    power, speed, soc = st["wheel_power_w"], st["speed_m_per_s"], st["soc_frac"]
    assert np.all(power[why == Why.power_threshold] >= p.ev_power_max_w - p.ev_power_hysteresis_w)
    assert np.all(speed[why == Why.speed_threshold] >= p.ev_speed_max_m_per_s)
    assert np.all(soc[why == Why.low_soc] <= cs + p.soc_ev_min_offset_frac + 1e-3)
    assert np.all(soc[why == Why.charging] <= cs + p.soc_charge_off_offset_frac + 1e-3)
    # Held on: within the minimum on-time of the last start.
    on = np.asarray(st["engine_on"])
    start = np.flatnonzero(on & ~np.concatenate(([False], on[:-1])))
    held = np.flatnonzero(why == Why.min_on_time)
    last_start = start[np.searchsorted(start, held, side="right") - 1]
    since = st["time_s"][held] - st["time_s"][last_start] + st["dt_s"][last_start]
    assert np.all(since <= p.min_engine_on_s + 1e-9)
    assert held.size and np.any(why == Why.power_threshold)


def test_a_cruise_above_the_ev_speed_limit_is_labelled_speed() -> None:
    """P2 + P4 hybrid, rule-based: up to 80 km/h in 20 s, 60 s at 80 km/h, down to 40 km/h
    and 60 s there. Road load at 80 km/h by hand (test glider: 1600 kg, c_rr 0.009,
    c_d A = 0.30 x 2.3 m^2, air 1.225 kg/m^3):
    1600 x 9.80665 x 0.009 = 141.22 N rolling, 0.5 x 1.225 x 0.69 x 22.222^2 = 208.72 N
    aero, 349.94 N x 22.222 m/s = 7.776 kW: below both EV power limits (9 and 12 kW), so
    the engine runs for the speed alone (> 60 km/h). At 40 km/h (2.2 kW) it is off."""
    fast, slow = 80.0 * KPH_TO_M_PER_S, 40.0 * KPH_TO_M_PER_S
    time = np.arange(0.0, 181.0)
    speed = np.interp(time, [0, 20, 80, 90, 180], [0.0, fast, fast, slow, slow])
    r = evaluate(vehicle("p2_p4"), Cycle("cruise", time, speed), strategy="rule_based")
    cruise = (r.steps["time_s"] > 40.0) & (r.steps["time_s"] <= 80.0)
    expected_w = (1600 * 9.80665 * 0.009 + 0.5 * 1.225 * 0.30 * 2.3 * fast**2) * fast
    # Exact up to the discretisation: the midpoint speed of a steady step is the speed.
    np.testing.assert_allclose(r.steps["wheel_power_w"][cruise], expected_w, rtol=1e-9)
    assert np.all(reasons(r)[cruise] == Why.speed_threshold)
    assert np.all(reasons(r)[r.steps["time_s"] > 120.0] == Why.off)


def test_a_small_pack_is_held_to_its_limits_and_labelled_consistently() -> None:
    """The series test car with one string of cells (7 Ah, charge limit ~22 kW): the
    rule-based strategy's series charging at rest (28.6 kW) is repaired to the charge
    limit (26 steps over it on US06 before), and where the battery limits at the actual
    SOC turn the engine on after the rules chose EV, the label is ``demand``."""
    from dataclasses import replace

    from evaluator_vehicles import hybrid_pack

    small = replace(vehicle("series"), battery=hybrid_pack(0.3e6, 300.0))
    for name in ("us06", "wltc3b"):
        r = evaluate(small, load_cycle(name), strategy="rule_based")
        assert r.battery_limit_steps == 0
        assert r.audit.relative_residual <= 1e-9
        np.testing.assert_array_equal(reasons(r) != Why.off, np.asarray(r.steps["engine_on"]))
