"""Many designs of one architecture over one cycle.

The designs are processed in chunks of `chunk_size`; within a design everything is
vectorised over time and candidates. With ``workers > 1`` the chunks are shared among that
many processes (`concurrent.futures.ProcessPoolExecutor`): the work per design is array
arithmetic on ~10^5 candidates, so the cores of the machine add up (the results are sent
back pickled). A leading design axis inside the candidate arrays, exploiting that
scaled maps are affine in their scale factors, would remove the per-design Python overhead
but not the arithmetic (docs/evaluator.md, "Speed").
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from itertools import repeat
from typing import Any

from hevsize.cycles import Cycle
from hevsize.errors import InputError, located
from hevsize.evaluator.results import CycleResult
from hevsize.evaluator.run import evaluate
from hevsize.vehicle import Vehicle


def _chunks(items: Sequence[Vehicle], size: int) -> Iterator[Sequence[Vehicle]]:
    for start in range(0, len(items), size):
        yield items[start : start + size]


def _evaluate_chunk(
    chunk: Sequence[Vehicle], cycle: Cycle, options: dict[str, Any]
) -> list[CycleResult]:
    """Worker: evaluate one chunk (the results are pickled back, `CycleResult.__reduce__`)."""
    return [evaluate(v, cycle, **options) for v in chunk]


def evaluate_batch(
    vehicles: Sequence[Vehicle],
    cycle: Cycle,
    *,
    chunk_size: int = 64,
    workers: int = 1,
    **options: Any,
) -> list[CycleResult]:
    """Evaluate designs of one architecture; `options` as for `evaluate`.

    Parameters
    ----------
    vehicles
        The designs (one architecture).
    cycle
        The drive cycle.
    chunk_size
        Designs per chunk at most (the unit of work of a process; smaller when needed to
        give every process at least four).
    workers
        Processes to share the chunks among; 1 (default) evaluates in this process. With
        more, a script that calls this must guard its entry point
        (``if __name__ == "__main__":``) on platforms that spawn processes.
    options
        Keyword arguments of `evaluate` (strategy, SOC settings, ...).

    Returns
    -------
    list of CycleResult
        One result per design, in order; identical to `evaluate` on each design.

    Raises
    ------
    InputError
        When the designs do not share one architecture, or `workers` is below 1.
    """
    architectures = {v.architecture for v in vehicles}
    if len(architectures) > 1:
        raise InputError(located(None, "evaluate_batch", "designs must share one architecture"))
    if workers < 1:
        raise InputError(located(None, "evaluate_batch", "workers must be at least 1"))
    results: list[CycleResult] = []
    if workers == 1 or len(vehicles) < 2:
        for chunk in _chunks(vehicles, max(1, chunk_size)):
            results.extend(evaluate(v, cycle, **options) for v in chunk)
        return results
    # At least four chunks per process, so that the processes finish together.
    size = max(1, min(chunk_size, -(-len(vehicles) // (4 * workers))))
    chunks = list(_chunks(vehicles, size))
    with ProcessPoolExecutor(max_workers=min(workers, len(chunks))) as pool:
        for part in pool.map(_evaluate_chunk, chunks, repeat(cycle), repeat(options)):
            results.extend(part)
    return results
