"""The rule machine's scalar battery step equals the array one it replaced."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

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
