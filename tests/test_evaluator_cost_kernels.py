"""The cost-only kernels of the candidate blocks against the blocks themselves.

A kernel (`AxisBlock.cost`) re-states a block's expressions for the fields a strategy's
cost needs, so that the choice can be made without evaluating every field of every
candidate; the chosen candidate is then evaluated by the block. Both must agree: every
cost field equal bit for bit, except the battery power of an infeasible candidate, which
the parallel kernel does not evaluate (0, masked by the strategy's infeasibility cost).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import ARCHITECTURES, GLIDER, engine, vehicle

from hevsize.components.transmission import Gearbox
from hevsize.cycles import load_cycle
from hevsize.evaluator.axes import COST_FIELDS
from hevsize.evaluator.candidates import CandidateGrid, step_groups, traction_blocks
from hevsize.evaluator.paths import Powertrain, cycle_steps
from hevsize.vehicle import Architecture, Vehicle


def _compare(v: Vehicle, cycle: str) -> int:
    pt = Powertrain(v)
    steps = cycle_steps(v, load_cycle(cycle), "midpoint")
    traction, _, _ = step_groups(steps)
    s = steps.subset(traction, column=False)
    checked = 0
    for block in traction_blocks(pt, CandidateGrid()):
        if block.cost is None:
            continue
        kernel = block.cost_fields(pt, s, {})
        full = block.all_fields(pt, s)
        feasible = np.asarray(full["feasible"])
        np.testing.assert_array_equal(kernel["feasible"], feasible)
        for name in COST_FIELDS:
            got, want = np.asarray(kernel[name]), np.asarray(full[name])
            if name == "battery_power_w":
                got, want = got[feasible], want[feasible]
            np.testing.assert_array_equal(got, want, err_msg=f"{v.name}: {name}")
        checked += 1
    return checked


@pytest.mark.parametrize("arch", ARCHITECTURES)
@pytest.mark.parametrize("cycle", ["udds", "us06"])
def test_kernels_equal_blocks(arch: str, cycle: str) -> None:
    """Every architecture whose blocks have kernels, on a city and an aggressive cycle
    (US06 drives the P2 and the engine to saturation: the shortfall branches)."""
    checked = _compare(vehicle(arch), cycle)
    has_kernel = arch in ("conventional", "p2", "mild48", "p4", "p2_p4", "phev")
    assert (checked > 0) == has_kernel


def test_conventional_kernel_with_many_gears() -> None:
    """A 10-speed conventional has more candidates than the all-fields shortcut allows,
    so its gear choice goes through the kernel; it must agree with the block."""
    box = Gearbox(
        gear_ratios=(4.7, 3.0, 2.1, 1.7, 1.3, 1.0, 0.85, 0.7, 0.6, 0.5),
        final_drive_ratio=3.2,
        efficiency_frac=0.95,
    )
    v = Vehicle(
        name="ten_speed",
        architecture=Architecture.conventional,
        glider=GLIDER,
        engine=engine(),
        gearbox=box,
    )
    assert _compare(v, "udds") == 1
