"""Minimum time in gear for ECMS (`hevsize.evaluator.dwell.GearHold`): the rule on a
hand-made sequence, and its effect on whole cycles."""

from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import ARCHITECTURES, vehicle

from hevsize.cycles import load_cycle
from hevsize.evaluator import EcmsParams, evaluate
from hevsize.evaluator.candidates import CandidateGrid, candidate_sets
from hevsize.evaluator.dwell import GearHold
from hevsize.evaluator.paths import Powertrain, cycle_steps

INF = 1e12  # an infeasible candidate's penalty (`candidates.INFEASIBLE_COST_W`)


class _Points:
    """The two things `GearHold` reads of a group's candidates."""

    def __init__(self, gears: np.ndarray, engine: np.ndarray) -> None:
        self.gears, self.engine = gears, engine

    def candidate_gears(self) -> np.ndarray:
        return self.gears

    def __getitem__(self, name: str) -> np.ndarray:
        assert name == "engine_on"
        return self.engine


def _group(fuel: np.ndarray, penalty: np.ndarray, index: np.ndarray) -> SimpleNamespace:
    # Candidates: gear 1, 2, 3 with the engine on, gear 2 with it off (e.g. P2 EV in 2nd).
    gears = np.array([1, 2, 3, 2])
    engine = np.tile([True, True, True, False], (fuel.shape[0], 1))
    zero = np.zeros_like(fuel)
    return SimpleNamespace(
        points=_Points(gears, engine),
        index=index,
        fuel_power_w=fuel,
        penalty_w=penalty,
        battery=SimpleNamespace(chemical_power_w=zero),
    )


def test_the_rule_on_a_hand_made_sequence() -> None:
    # 1 s steps. The free choice (least fuel) by row: gears 2 3 2 3 3 2 1 1, the engine on
    # throughout; the engine-off 2nd-gear candidate is always second cheapest, and gear 2
    # is infeasible at row 6. With 2 s in gear:
    # row 1 (1 s after 2nd was engaged at 0): held in 2nd, with the engine on (not the
    #   cheaper engine-off candidate of 2nd);
    # row 3 (3 s after): the shift to 3rd stands; row 5 (2 s after 3rd): to 2nd stands;
    # row 6 (1 s after): 2nd cannot serve, so the shift to 1st stands.
    free = [1, 2, 1, 2, 2, 1, 0, 0]
    fuel = np.full((8, 4), 50.0)
    fuel[np.arange(8), free] = 10.0
    fuel[:, 3] = 20.0
    penalty = np.zeros((8, 4))
    penalty[6, 1] = INF
    group = _group(fuel, penalty, np.arange(8))
    hold = GearHold([group], np.arange(8.0), 2.0)  # type: ignore[list-item]
    choice = hold.apply([np.array(free)], np.zeros(8))[0]
    assert (choice + 1).tolist() == [2, 2, 2, 3, 3, 2, 1, 1]
    # A braking or standstill step between rows 2 and 3 (index 3 -> 10) ends the run:
    # row 3 starts a new one in its own gear, and row 4 (1 s later, same gear) follows.
    index = np.array([0, 1, 2, 10, 11, 12, 13, 14])
    groups = [_group(fuel, penalty, index)]
    broken = GearHold(groups, np.arange(15.0), 5.0)  # type: ignore[arg-type]
    choice = broken.apply([np.array(free)], np.zeros(15))[0]
    # 2nd from 0 (row 1 held); from 10 a new run in 3rd; at 12 (2 s < 5 s) 2nd is
    # refused: held in 3rd; at 13 1st is refused: held in 3rd (2nd infeasible there is no
    # matter); 14 (4 s) held in 3rd.
    assert (choice + 1).tolist() == [2, 2, 2, 3, 3, 3, 3, 3]


def test_candidate_gears_are_the_gears_of_the_candidates() -> None:
    # `BlockCandidates.candidate_gears` against the gear field each candidate's block
    # gives when the candidate is evaluated (every architecture, a sample of US06 steps).
    cycle = load_cycle("us06")
    for arch in ARCHITECTURES:
        veh = vehicle(arch)
        pt = Powertrain(veh)
        steps = cycle_steps(veh, cycle, "midpoint")
        traction = candidate_sets(pt, steps, CandidateGrid(), veh.cs_soc_frac or 0.5)[0]
        gears = traction.points.candidate_gears()
        rows = np.arange(0, traction.index.size, 41)
        for k in range(gears.size):
            taken = traction.points.take(np.full(rows.size, k), rows=rows)
            assert np.all(np.asarray(taken["gear"]) == gears[k]), (arch, k)


@pytest.mark.parametrize("cycle", ["udds", "us06"])
def test_a_conventional_car_held_in_gear_uses_no_less_fuel(cycle: str) -> None:
    # The conventional car's choice is each step's least fuel, so a constraint on it can
    # only add fuel, step by step; and no shift comes within 2 s of the last one in a run
    # of traction steps where the gear in force could still serve the step.
    veh = vehicle("conventional")
    trace = load_cycle(cycle)
    free = evaluate(veh, trace)
    held = evaluate(veh, trace, strategy=EcmsParams(min_gear_s=2.0))
    assert abs(held.audit.relative_residual) <= 1e-9
    fuel_free = np.asarray(free.steps["fuel_rate_g_per_s"])
    fuel_held = np.asarray(held.steps["fuel_rate_g_per_s"])
    assert np.all(fuel_held >= fuel_free - 1e-12)
    assert held.fuel_mass_kg >= free.fuel_mass_kg
    assert held.gear_shifts <= free.gear_shifts
    assert held.unmet.n_steps == free.unmet.n_steps
    # Every shift within 2 s of the last one: the gear in force was infeasible there.
    pt = Powertrain(veh)
    steps = cycle_steps(veh, trace, "midpoint")
    traction = candidate_sets(pt, steps, CandidateGrid(), 0.5)[0]
    gears = traction.points.candidate_gears()
    gear = np.asarray(held.steps["gear"])[traction.index]
    start = (steps.time_s - steps.dt_s)[traction.index]
    in_force, since, quick = 0, 0.0, 0
    for j in range(traction.index.size):
        if j == 0 or traction.index[j] != traction.index[j - 1] + 1:
            in_force, since = gear[j], start[j]
        elif gear[j] != in_force:
            if start[j] - since < 2.0:
                quick += 1
                ok = traction.penalty_w[j, gears == in_force] <= 1e-6
                chosen = traction.penalty_w[j, gears == gear[j]]
                assert not np.any(ok & (chosen <= 1e-6)), (j, in_force, gear[j])
            in_force, since = gear[j], start[j]
    assert quick > 0  # the accelerations through the gears' speed ranges


def test_hybrids_held_in_gear_still_sustain_charge_and_shift_less() -> None:
    # P2 and 48 V hybrids, UDDS and US06: charge sustaining within 1 % NEC and the audit
    # closed with 2 s in gear, fewer shifts; at a fixed s and in the adaptive loop too.
    for arch in ("p2", "mild48"):
        veh = vehicle(arch)
        for cycle in ("udds", "us06"):
            trace = load_cycle(cycle)
            free = evaluate(veh, trace)
            held = evaluate(veh, trace, strategy=EcmsParams(min_gear_s=2.0))
            assert held.diagnostics["converged"] and abs(held.nec_frac) <= 0.01
            assert abs(held.audit.relative_residual) <= 1e-9
            assert held.gear_shifts < free.gear_shifts
    veh, trace = vehicle("p2"), load_cycle("udds")
    for params in (
        EcmsParams(equivalence_factor=2.5),
        EcmsParams(adaptive_gain_p=20.0, adaptive_gain_i_per_s=0.01),
    ):
        free = evaluate(veh, trace, strategy=params)
        held = evaluate(veh, trace, strategy=EcmsParams(**{**params.__dict__, "min_gear_s": 2.0}))
        assert abs(held.audit.relative_residual) <= 1e-9
        assert held.gear_shifts < free.gear_shifts


def test_negative_time_in_gear_is_rejected() -> None:
    with pytest.raises(ValueError, match="min_gear_s"):
        EcmsParams(min_gear_s=-1.0)


def test_gear_shifts_counts_changes_between_engaged_gears() -> None:
    # By hand on the conventional car's UDDS gears: the changes where both gears are
    # engaged (a stop in neutral between 2nd and 1st is not a shift).
    result = evaluate(vehicle("conventional"), load_cycle("udds"))
    gear = np.asarray(result.steps["gear"]).tolist()
    by_hand = sum(1 for a, b in itertools.pairwise(gear) if a != b and a and b)
    assert result.gear_shifts == by_hand > 100


def test_the_command_line_and_the_vehicle_file_take_a_minimum_time_in_gear(
    tmp_path: Path,
) -> None:
    from typer.testing import CliRunner

    from hevsize.cli import app

    runner = CliRunner()
    specs = Path(__file__).resolve().parents[1] / "requirements_specs"
    spec = str(specs / "vehicle_conventional_compact.yaml")
    args = ["evaluate", spec, "-c", "us06", "--format", "json"]
    free = json.loads(runner.invoke(app, args).stdout)[0]
    held = json.loads(runner.invoke(app, [*args, "--min-gear", "2"]).stdout)[0]
    assert held["gear_shifts"] < free["gear_shifts"]
    assert held["fuel_kg"] >= free["fuel_kg"]
    text = (specs / "vehicle_conventional_compact.yaml").read_text(encoding="utf-8")
    own = tmp_path / "v.yaml"
    own.write_text(text + "energy_management: {min_gear_s: 2}\n")
    filed = json.loads(
        runner.invoke(app, ["evaluate", str(own), "-c", "us06", "--format", "json"]).stdout
    )[0]
    assert filed["gear_shifts"] == held["gear_shifts"]
    # Bad input: one line, exit 2 (a negative time, a time in gear for the rules).
    bad = runner.invoke(app, [*args, "--min-gear", "-1"])
    assert bad.exit_code == 2
    rules = runner.invoke(app, [*args, "--min-gear", "2", "--strategy", "rule"])
    assert rules.exit_code == 2 and "ECMS only" in rules.stderr
    own.write_text(text + "energy_management: {min_gear_s: -2}\n")
    filed_bad = runner.invoke(app, ["evaluate", str(own)])
    assert filed_bad.exit_code == 2 and "energy_management.min_gear_s" in filed_bad.stderr
