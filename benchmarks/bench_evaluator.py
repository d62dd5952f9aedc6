"""Benchmark of the backward evaluator (issue 4): median of >= 20 runs per case.

Run: ``python benchmarks/bench_evaluator.py [--runs 20] [--designs 1000]``.
Budgets (2-core development machine): (1) <= 1 ms, (2) <= 10 ms, (3) <= 2 ms per design.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from evaluator_vehicles import p2_p4_design, vehicle

from hevsize.cycles import load_cycle
from hevsize.evaluator import EcmsParams, evaluate, evaluate_batch
from hevsize.evaluator.candidates import CandidateGrid
from hevsize.vehicle import Vehicle


def median_s(func: Callable[[], object], runs: int) -> float:
    """Median wall time of `runs` calls [s] (one warm-up call first)."""
    func()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def designs(n: int) -> list[Vehicle]:
    """`n` P2 + P4 designs of different engine, P2 and P4 sizes."""
    return [
        p2_p4_design(
            f"d{k}",
            80e3 + 40e3 * (k % 10) / 9,
            15e3 + 20e3 * ((k // 10) % 10) / 9,
            30e3 + 40e3 * ((k // 100) % 10) / 9,
        )
        for k in range(n)
    ]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--designs", type=int, default=1000)
    parser.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="processes for (3)"
    )
    args = parser.parse_args()
    udds = load_cycle("udds")
    conv, hybrid = vehicle("conventional"), vehicle("p2_p4")
    rows = [
        ("(1) conventional, UDDS", median_s(lambda: evaluate(conv, udds), args.runs), 1e-3),
        ("(2) P2+P4, UDDS, CS ECMS", median_s(lambda: evaluate(hybrid, udds), args.runs), 10e-3),
    ]
    batch = designs(args.designs)
    for workers in sorted({1, args.workers}):
        start = time.perf_counter()
        evaluate_batch(batch, udds, workers=workers)
        per_design = (time.perf_counter() - start) / len(batch)
        label = f"(3) {len(batch)} P2+P4 designs, UDDS, per design, {workers} process"
        rows.append((label + ("es" if workers > 1 else ""), per_design, 2e-3))
    rows.append(
        (
            "(4) P2+P4, UDDS, rule-based",
            median_s(lambda: evaluate(hybrid, udds, strategy="rule_based"), args.runs),
            float("nan"),
        )
    )
    # Not an issue case: the coarse grid of docs/validation.md (3 shares x 5 levels), which
    # costs 0.06-0.17 % of corrected fuel against the default.
    coarse = EcmsParams(
        grid=CandidateGrid(
            front_share_frac=(0.0, 0.5, 1.0), engine_torque_frac=(0.2, 0.4, 0.6, 0.8, 1.0)
        )
    )
    rows.append(
        (
            "(2) with the coarse grid (3 shares x 5 levels)",
            median_s(lambda: evaluate(hybrid, udds, strategy=coarse), args.runs),
            float("nan"),
        )
    )
    # Not an issue case: the optional minimum engine on/off-times (hevsize.evaluator.dwell).
    held = EcmsParams(min_engine_on_s=5.0, min_engine_off_s=3.0)
    rows.append(
        (
            "(2) with minimum engine times 5 s on / 3 s off",
            median_s(lambda: evaluate(hybrid, udds, strategy=held), args.runs),
            float("nan"),
        )
    )
    print(f"{'case':<64} {'median [ms]':>12} {'budget [ms]':>12}")
    for name, seconds, budget in rows:
        print(f"{name:<64} {seconds * 1e3:>12.2f} {budget * 1e3:>12.1f}")
    print("(3) is one pass over all designs (each design's time is the mean of that pass).")


if __name__ == "__main__":
    main()
