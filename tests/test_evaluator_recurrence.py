"""The rule machine's scalar battery step equals the array one it replaced."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import ev_pack, hybrid_pack

from hevsize.evaluator.recurrence import PackTable, _PackCurves


def test_scalar_soc_change_equals_pack_table() -> None:
    """`_PackCurves.soc_change` (Python floats, per design) gives the bits of
    `PackTable.soc_change` (arrays over designs) at random powers (charge and discharge,
    beyond the matched load) and SOCs (inside, at and outside the grid, at its nodes)."""
    table = PackTable.from_packs([hybrid_pack(), ev_pack()])
    rng = np.random.default_rng(3)
    socs = np.concatenate((rng.uniform(-0.1, 1.1, 300), table.soc_grid, [0.0, 1.0]))
    for d in range(2):
        curves = _PackCurves.of(table, d)
        voc = float(table.voc_v[d].max())
        r = float(table.r_dis_ohm[d].min())
        limit_w = voc * voc / (4.0 * r)
        powers = rng.uniform(-1.5 * limit_w, 1.5 * limit_w, socs.size)
        for soc, power in zip(socs, powers, strict=True):
            rows_soc = np.full(2, soc)
            rows_power = np.full(2, power)
            want = table.soc_change(rows_power, rows_soc, 1.0)[d]
            assert curves.soc_change(float(power), float(soc), 1.0) == want


def test_limited_soc_change_stops_at_both_ends_of_the_window() -> None:
    """The rules' SOC estimate (`_PackCurves.limited_soc_change`) moves the SOC no further
    than the pack's limits let it (`limits.enforce_battery_limits`): discharge ends at the
    window's bottom and charging at its top, mid-window the step is `soc_change` of the
    power held to the cells' limits."""
    pack = hybrid_pack()
    curves = _PackCurves.of(PackTable.from_packs([pack]), 0)
    lo, hi, dt = pack.soc_min_frac, pack.soc_max_frac, 1.0
    big = 1e6  # [W], far beyond either of the cells' limits
    # By hand: one step of the cells' maximum discharge from 1e-4 above the bottom would
    # take the SOC below it; the estimate stops at the bottom, and moves nothing from it.
    assert lo + 1e-4 + curves.soc_change(float(pack.max_discharge_power_w(lo)), lo, dt) < lo
    assert lo + 1e-4 + curves.limited_soc_change(big, lo + 1e-4, dt) == pytest.approx(lo, abs=1e-15)
    assert curves.limited_soc_change(big, lo, dt) == 0.0
    assert curves.limited_soc_change(big, lo - 0.01, dt) == 0.0
    assert hi - 1e-4 + curves.limited_soc_change(-big, hi - 1e-4, dt) <= hi
    mid = 0.5 * (lo + hi)
    held = float(pack.max_discharge_power_w(mid))
    # (The pack's and the table's own expressions of the limit: equal to rounding.)
    want = curves.soc_change(held, mid, dt)
    assert curves.limited_soc_change(big, mid, dt) == pytest.approx(want, rel=1e-12)
