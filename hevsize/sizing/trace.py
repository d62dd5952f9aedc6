"""The sizing trace: every formula applied, with its inputs, result and source.

Each `TraceEntry` is one row of the report's sizing table: plain floats in SI with their
unit, so a renderer converts them once. Entries that predict a target (the analytic
acceleration power promises a time) carry the target name and the predicted value; the
verification fills in the verified figure and the relative gap.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

#: Unit of a fraction in the trace (grades, shares): reported in %.
FRACTION_UNIT = "frac"
#: Unit of a distance travelled (ranges) in the trace, metres: reported in km (a length
#: such as a tyre radius keeps "m").
DISTANCE_UNIT = "m (distance)"


@dataclass(frozen=True)
class TraceInput:
    """One input of a formula: name, value and SI unit."""

    name: str
    value: float
    unit: str


@dataclass(frozen=True)
class TraceEntry:
    """One applied formula.

    Attributes
    ----------
    name
        What is sized (``"acceleration power"``).
    equation
        The equation in plain text.
    source
        Reference (book and chapter, standard, or the hevsize function).
    inputs
        Its inputs with units.
    result, unit
        The result and its SI unit.
    target
        Target name (`hevsize.sizing.targets.TARGET_SENSES`) the entry is sized for, or "".
    predicted, predicted_unit
        The figure the formula promises for that target (the design value: a time, a
        speed, a grade) in SI; nan when the entry predicts none.
    verified
        The forward (or cycle) figure of the same quantity on the analytic design; nan
        until verified.
    deviation_frac
        ``(verified − predicted) / predicted`` [-]; nan until verified.
    binding
        Whether this entry set the component size it feeds (the max of the candidates).
    """

    name: str
    equation: str
    source: str
    inputs: tuple[TraceInput, ...]
    result: float
    unit: str
    target: str = ""
    predicted: float = math.nan
    predicted_unit: str = ""
    verified: float = math.nan
    deviation_frac: float = math.nan
    binding: bool = False

    def with_verified(self, verified: float) -> TraceEntry:
        """The entry with its verified figure and deviation filled in."""
        deviation = (
            (verified - self.predicted) / self.predicted
            if math.isfinite(verified) and self.predicted not in (0.0,)
            else math.nan
        )
        return dataclasses.replace(self, verified=verified, deviation_frac=deviation)


class Trace:
    """Collects `TraceEntry` rows while a sizing step runs (a mutable builder)."""

    def __init__(self) -> None:
        self.entries: list[TraceEntry] = []

    def add(
        self,
        name: str,
        equation: str,
        source: str,
        inputs: Iterable[tuple[str, float, str]],
        result: float,
        unit: str,
        **extra: object,
    ) -> float:
        """Record one formula and return its result (so a call reads as the assignment)."""
        rows = tuple(TraceInput(n, float(v), u) for n, v, u in inputs)
        entry = TraceEntry(name, equation, source, rows, float(result), unit, **extra)  # type: ignore[arg-type]
        self.entries.append(entry)
        return float(result)

    def mark_binding(self, names: Iterable[str], chosen: float) -> None:
        """Flag the entries among `names` whose result equals the chosen size."""
        wanted = set(names)
        self.entries = [
            dataclasses.replace(e, binding=True)
            if e.name in wanted and math.isclose(e.result, chosen, rel_tol=1e-9)
            else e
            for e in self.entries
        ]


class NullTrace(Trace):
    """A trace that records nothing (the mass-closure iterations)."""

    def add(
        self,
        name: str,
        equation: str,
        source: str,
        inputs: Iterable[tuple[str, float, str]],
        result: float,
        unit: str,
        **extra: object,
    ) -> float:
        """Return the result without recording it."""
        return float(result)
