"""`evaluate_batch` across processes: the same results as in this process."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from evaluator_vehicles import p2_p4_design

from hevsize.cycles import load_cycle
from hevsize.errors import InputError
from hevsize.evaluator import evaluate_batch
from hevsize.vehicle import Vehicle

UDDS = load_cycle("udds")


def _designs() -> list[Vehicle]:
    sizes = [(80e3, 15e3, 30e3), (100e3, 25e3, 50e3), (120e3, 35e3, 70e3)]
    return [p2_p4_design(f"d{k}", p, m, r) for k, (p, m, r) in enumerate(sizes)]


def test_worker_processes_give_the_in_process_results() -> None:
    """Two processes, one design per chunk: every summary number, audit term and per-step
    array equals the serial evaluation's bit for bit (pickling moves arrays exactly)."""
    designs = _designs()
    serial = evaluate_batch(designs, UDDS, chunk_size=1)
    parallel = evaluate_batch(designs, UDDS, chunk_size=1, workers=2)
    assert [r.vehicle_name for r in parallel] == [d.name for d in designs]
    for a, b in zip(serial, parallel, strict=True):
        assert a.summary() == b.summary()
        assert a.audit.as_dict() == b.audit.as_dict()
        assert a.steps.keys() == b.steps.keys()
        for name in a.steps:
            np.testing.assert_array_equal(a.steps[name], b.steps[name])
            assert not b.steps[name].flags.writeable
        assert dict(a.diagnostics) == dict(b.diagnostics)


def test_workers_below_one_rejected() -> None:
    with pytest.raises(InputError, match="workers"):
        evaluate_batch(_designs(), UDDS, workers=0)
