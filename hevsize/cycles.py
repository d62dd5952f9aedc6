"""Drive cycles: speed traces imposed on the vehicle by the backward evaluator.

A `Cycle` is an immutable speed trace ``(t_i, v_i)`` with an optional road grade, in SI
units. `load_cycle` returns one of the regulatory schedules shipped with the package
(UDDS, HWFET, US06, WLTC classes 1, 2, 3a and 3b, NEDC) or reads a user CSV file.

The shipped traces are the published 1 Hz schedules; their origin, licences and the two
corrections applied (US06 trimmed to 596 s, NEDC restored to R83 timing) are recorded in
``hevsize/data/cycles/PROVENANCE.md`` and in the registry ``cycles.json`` beside them.
How the samples become evaluation steps (midpoint vs backward scheme) is described in
``docs/design.md``, section "Discretisation of a drive cycle".

References
----------
.. [1] 40 CFR Part 86, Appendix I: EPA Urban Dynamometer Driving Schedule (UDDS) and
   US06 Driving Schedule.
.. [2] 40 CFR Part 600, Appendix I: Highway Fuel Economy Driving Schedule (HWFET).
.. [3] UN GTR No. 15, *Worldwide harmonized Light vehicles Test Procedure (WLTP)*,
   Annex 1: Worldwide Light-duty Test Cycles (WLTC).
.. [4] UNECE Regulation No. 83, Annex 4: type I test operating cycle (NEDC).
"""

from __future__ import annotations

import functools
import io
import json
import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from hevsize.errors import InputError, located
from hevsize.interp import FloatArray
from hevsize.units import KM_TO_M, KPH_TO_M_PER_S, MPH_TO_M_PER_S, PERCENT_TO_FRAC

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "IDLE_SPEED_M_PER_S",
    "PLAUSIBLE_ACCEL_M_PER_S2",
    "Cycle",
    "CycleStats",
    "CycleWarning",
    "ShippedCycleInfo",
    "load_cycle",
    "shipped_cycle_info",
    "shipped_cycle_names",
]

#: A sample counts as idle (vehicle at rest) below this speed [m/s].
IDLE_SPEED_M_PER_S: float = 0.1
#: Accelerations beyond this magnitude [m/s^2] in a CSV trace raise a `CycleWarning`
#: (about 0.5 g: beyond any regulatory schedule, US06 peaks near 3.8 m/s^2).
PLAUSIBLE_ACCEL_M_PER_S2: float = 5.0
#: Longest CSV trace accepted [s]: one day. The regulatory schedules last 10-30 min and a
#: logged day of driving fits; beyond it the time column is most likely in ms, and a 1 s
#: resampling would need memory beyond the machine (1e8 s took 11 GB to show).
MAX_CYCLE_DURATION_S: float = 86_400.0
#: Most samples a resampling may give [-]: a day at 0.1 s. (A step of 1e-6 s on UDDS asked
#: for 1.4e9 samples and the process was killed for memory; 1e-4 s took 850 MB.)
MAX_RESAMPLED_SAMPLES: int = 864_001

PhaseBounds = Mapping[str, tuple[float, float]]


class CycleWarning(UserWarning):
    """A cycle file that loads but looks wrong (e.g. an implausible acceleration)."""


@dataclass(frozen=True)
class CycleStats:
    """Summary statistics of a `Cycle` (see the properties of `Cycle` for definitions)."""

    name: str
    duration_s: float
    distance_m: float
    max_speed_m_per_s: float
    mean_speed_m_per_s: float
    idle_frac: float
    max_accel_m_per_s2: float
    max_decel_m_per_s2: float


def _first_bad(mask: np.ndarray) -> tuple[int, int] | None:
    """Return (first index, count) of the True entries of `mask`, or None if there are none."""
    bad = np.flatnonzero(mask)
    return (int(bad[0]), int(bad.size)) if bad.size else None


def _more(count: int) -> str:
    return f" ({count - 1} more such rows)" if count > 1 else ""


def _trace_problems(
    columns: Mapping[str, np.ndarray], where: Callable[[int], str], *, nonneg: str
) -> list[str]:
    """Check numeric trace columns; return one message per kind of problem found.

    `columns` maps a display name to its values, the first being time; `nonneg` names the
    column that must not be negative (speed); `where(i)` locates sample `i`.
    """
    problems = []
    for name, values in columns.items():
        if found := _first_bad(~np.isfinite(values)):
            problems.append(f"{where(found[0])}: {name} = {values[found[0]]} is not finite")
    if problems:
        return problems
    time_name, time = next(iter(columns.items()))
    if found := _first_bad(np.diff(time) <= 0.0):
        i = found[0] + 1
        problems.append(
            f"{where(i)}: {time_name} = {time[i]:g} is not greater than the previous "
            f"{time[i - 1]:g} (time must increase strictly){_more(found[1])}"
        )
    if found := _first_bad(columns[nonneg] < 0.0):
        i = found[0]
        problems.append(
            f"{where(i)}: {nonneg} = {columns[nonneg][i]:g} is negative{_more(found[1])}"
        )
    return problems


def _frozen_array(values: ArrayLike, size: int | None = None) -> FloatArray:
    array = np.array(values, dtype=np.float64, copy=True)
    if array.ndim != 1 or (size is not None and array.size != size):
        raise ValueError(f"expected a 1-D array of {size or 'N'} samples, got shape {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False, init=False, repr=False)
class Cycle:
    """A drive cycle: an imposed speed trace and road grade, sampled at times `time_s`.

    Parameters
    ----------
    name
        Short name, e.g. ``"udds"`` or the stem of the CSV file.
    time_s
        Sample times [s], strictly increasing (need not be uniform or start at 0).
    speed_m_per_s
        Vehicle speed at each sample [m/s], non-negative.
    grade_frac
        Road grade at each sample [-] (rise over run, 0.05 = 5 %); zeros when None.
    source
        Where the trace comes from (citation or file).
    phases
        Named sub-intervals ``{name: (start_s, end_s)}`` [s], e.g. the WLTC phases.

    Notes
    -----
    All arrays are copied and made read-only. Invalid samples (fewer than two, not
    finite, time not strictly increasing, negative speed) raise `InputError`, which
    locates each problem by 0-based sample index.

    Examples
    --------
    >>> c = Cycle("ramp", [0.0, 10.0, 20.0], [0.0, 10.0, 0.0])
    >>> c.distance_m, c.mean_speed_m_per_s, c.max_accel_m_per_s2
    (100.0, 5.0, 1.0)
    """

    name: str
    time_s: FloatArray
    speed_m_per_s: FloatArray
    grade_frac: FloatArray
    source: str
    phases: PhaseBounds = field(default_factory=dict)

    def __init__(
        self,
        name: str,
        time_s: ArrayLike,
        speed_m_per_s: ArrayLike,
        grade_frac: ArrayLike | None = None,
        source: str = "",
        phases: PhaseBounds | None = None,
    ) -> None:
        time = _frozen_array(time_s)
        speed = _frozen_array(speed_m_per_s, time.size)
        grade = _frozen_array(np.zeros(time.size) if grade_frac is None else grade_frac, time.size)
        columns = {"time_s": time, "speed_m_per_s": speed, "grade_frac": grade}
        problems = [] if time.size >= 2 else [f"needs at least two samples, got {time.size}"]
        problems += _trace_problems(columns, lambda i: f"sample {i}", nonneg="speed_m_per_s")
        if problems:
            raise InputError(*(located(name, None, problem) for problem in problems))
        bounds = {key: (float(a), float(b)) for key, (a, b) in (phases or {}).items()}
        for attribute, value in (
            ("name", name),
            ("time_s", time),
            ("speed_m_per_s", speed),
            ("grade_frac", grade),
            ("source", source),
            ("phases", MappingProxyType(bounds)),
        ):
            object.__setattr__(self, attribute, value)

    def __reduce__(self) -> tuple[type[Cycle], tuple[object, ...]]:
        """Pickle through the constructor (the phases mapping is a read-only view)."""
        args = (self.name, self.time_s, self.speed_m_per_s, self.grade_frac, self.source)
        return (Cycle, (*args, dict(self.phases)))

    def __repr__(self) -> str:
        return (
            f"Cycle(name={self.name!r}, samples={self.time_s.size}, "
            f"duration_s={self.duration_s:g}, distance_m={self.distance_m:.1f})"
        )

    # --- statistics ----------------------------------------------------------------------
    @property
    def duration_s(self) -> float:
        """Duration ``t_end - t_0`` [s]."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Distance [m] by the trapezoid rule, ``sum((v_{i-1} + v_i)/2 * dt_i)``."""
        step_speed_m_per_s = 0.5 * (self.speed_m_per_s[1:] + self.speed_m_per_s[:-1])
        return float(np.sum(step_speed_m_per_s * np.diff(self.time_s)))

    @property
    def max_speed_m_per_s(self) -> float:
        """Highest sample speed [m/s]."""
        return float(self.speed_m_per_s.max())

    @property
    def mean_speed_m_per_s(self) -> float:
        """Mean speed including stops [m/s]: `distance_m` / `duration_s`."""
        return self.distance_m / self.duration_s

    @property
    def idle_frac(self) -> float:
        """Share of *samples* (not of time) with speed below `IDLE_SPEED_M_PER_S` [-]."""
        return float(np.mean(self.speed_m_per_s < IDLE_SPEED_M_PER_S))

    def _accel_m_per_s2(self) -> FloatArray:
        """Backward-difference acceleration of each step, ``(v_i - v_{i-1}) / dt_i`` [m/s^2]."""
        return np.diff(self.speed_m_per_s) / np.diff(self.time_s)

    @property
    def max_accel_m_per_s2(self) -> float:
        """Largest step acceleration from backward differences [m/s^2] (0 if none)."""
        return max(float(self._accel_m_per_s2().max()), 0.0)

    @property
    def max_decel_m_per_s2(self) -> float:
        """Largest step deceleration from backward differences, as a positive magnitude
        [m/s^2] (0 if the trace never slows down)."""
        return max(float(-self._accel_m_per_s2().min()), 0.0)

    def stats(self) -> CycleStats:
        """Return the summary statistics as a `CycleStats`."""
        return CycleStats(
            name=self.name,
            duration_s=self.duration_s,
            distance_m=self.distance_m,
            max_speed_m_per_s=self.max_speed_m_per_s,
            mean_speed_m_per_s=self.mean_speed_m_per_s,
            idle_frac=self.idle_frac,
            max_accel_m_per_s2=self.max_accel_m_per_s2,
            max_decel_m_per_s2=self.max_decel_m_per_s2,
        )

    # --- derived cycles ------------------------------------------------------------------
    def concat(self, other: Cycle) -> Cycle:
        """Return this cycle followed by `other`, time continuing.

        If the last sample of this cycle and the first of `other` are both at rest
        (below `IDLE_SPEED_M_PER_S`) at exactly the same speed, they are merged into one
        sample, so two cycles that start and end at rest join with duration and distance
        adding exactly. Otherwise every sample of `other` is kept and its first sample
        follows this cycle's last after `other`'s first time step; that joining step adds
        its own (trapezoid) distance. Phases are dropped.
        """
        v_end, v_start = self.speed_m_per_s[-1], other.speed_m_per_s[0]
        merge = bool(v_end == v_start and v_end < IDLE_SPEED_M_PER_S)
        first = 1 if merge else 0
        gap_s = 0.0 if merge else float(other.time_s[1] - other.time_s[0])
        shift_s = self.time_s[-1] + gap_s - other.time_s[0]
        source = self.source if other.source == self.source else f"{self.source}; {other.source}"
        return Cycle(
            f"{self.name}+{other.name}",
            np.concatenate([self.time_s, other.time_s[first:] + shift_s]),
            np.concatenate([self.speed_m_per_s, other.speed_m_per_s[first:]]),
            np.concatenate([self.grade_frac, other.grade_frac[first:]]),
            source,
        )

    def repeat(self, n: int) -> Cycle:
        """Return `n` >= 1 back-to-back copies of this cycle, joined as in `concat`."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InputError(located(self.name, "repeat", f"n must be an integer >= 1, got {n!r}"))
        result = functools.reduce(lambda acc, _: acc.concat(self), range(n - 1), self)
        return replace(result, name=f"{self.name}*{n}", source=self.source)

    def window(self, start_s: float, end_s: float) -> Cycle:
        """Return the part of the trace between `start_s` and `end_s` [s], time re-zeroed.

        The bounds are on this cycle's time axis and must satisfy
        ``time_s[0] <= start_s < end_s <= time_s[-1]``. A bound between two samples gets
        a sample linearly interpolated there, so windows that tile a cycle add up to its
        distance exactly. Phases are dropped.
        """
        t0, t1 = float(self.time_s[0]), float(self.time_s[-1])
        if not (t0 <= start_s < end_s <= t1):
            raise InputError(
                located(
                    self.name, "window", f"{start_s:g}-{end_s:g} s is not within {t0:g}-{t1:g} s"
                )
            )
        inside = (self.time_s > start_s) & (self.time_s < end_s)
        time = np.concatenate([[start_s], self.time_s[inside], [end_s]])
        return Cycle(
            f"{self.name}[{start_s:g}-{end_s:g} s]",
            time - start_s,
            np.interp(time, self.time_s, self.speed_m_per_s),
            np.interp(time, self.time_s, self.grade_frac),
            self.source,
        )

    def phase(self, name: str) -> Cycle:
        """Return the named phase (case-insensitive, e.g. ``"extra_high"``) as a `window`."""
        key = name.strip().lower()
        if key not in self.phases:
            known = ", ".join(self.phases) or "none"
            raise InputError(
                located(self.name, "phase", f"unknown phase {name!r} (known: {known})")
            )
        return replace(self.window(*self.phases[key]), name=f"{self.name}:{key}")

    def resample(self, dt_s: float) -> Cycle:
        """Return the trace linearly interpolated onto a uniform step `dt_s` [s].

        The new samples are ``time_s[0] + k * dt_s``; when the duration is not a multiple
        of `dt_s` the last sample stays at ``time_s[-1]`` (a shorter final step), so the
        duration is kept. Distance changes only where the original corners fall between
        new samples. Phases are kept.
        """
        dt_s = _checked_dt(dt_s)
        t0, t1 = float(self.time_s[0]), float(self.time_s[-1])
        tol_s = 1e-9 * dt_s
        n = math.floor((t1 - t0 + tol_s) / dt_s) + 1
        if n > MAX_RESAMPLED_SAMPLES:
            # Rounded up to 3 significant digits, so that the step suggested is allowed.
            exact = (t1 - t0) / (MAX_RESAMPLED_SAMPLES - 1)
            unit = 10.0 ** (math.floor(math.log10(exact)) - 2)
            shortest = math.ceil(exact / unit) * unit
            raise InputError(
                located(
                    None,
                    "dt_s",
                    f"{dt_s:g} s over {self.name}'s {t1 - t0:g} s gives {n:,} samples, more "
                    f"than {MAX_RESAMPLED_SAMPLES:,}; use a step of at least {shortest:.3g} s",
                )
            )
        time = t0 + dt_s * np.arange(n)
        if t1 - time[-1] > tol_s:
            time = np.append(time, t1)
        time[-1] = t1
        return Cycle(
            self.name,
            time,
            np.interp(time, self.time_s, self.speed_m_per_s),
            np.interp(time, self.time_s, self.grade_frac),
            self.source,
            self.phases,
        )

    def has_uniform_step(self, dt_s: float) -> bool:
        """True if every step of the trace is `dt_s` [s] (to 1e-9 relative)."""
        return bool(np.allclose(np.diff(self.time_s), dt_s, rtol=0.0, atol=1e-9 * dt_s))


def _checked_dt(dt_s: float) -> float:
    if isinstance(dt_s, bool) or not isinstance(dt_s, int | float) or not 0.0 < dt_s < math.inf:
        raise InputError(located(None, "dt_s", f"must be a finite number > 0, got {dt_s!r}"))
    return float(dt_s)


# --- shipped cycles --------------------------------------------------------------------


@dataclass(frozen=True)
class ShippedCycleInfo:
    """Registry entry of a shipped cycle (``hevsize/data/cycles/cycles.json``), in SI.

    ``published_*`` fields are the figures of the regulation (None when not published in
    the sources used); `alias_of` names the cycle an alias stands for (else None).
    """

    name: str
    file: str
    title: str
    source: str
    data_from: str
    licence: str
    published_duration_s: float
    published_distance_m: float | None
    published_max_speed_m_per_s: float
    phases: PhaseBounds
    published_phase_distance_m: Mapping[str, float]
    corrections: tuple[str, ...]
    notes: tuple[str, ...]
    alias_of: str | None = None


def _data_dir() -> Traversable:
    return files("hevsize") / "data" / "cycles"


@functools.cache
def _registry() -> dict[str, Any]:
    registry: dict[str, Any] = json.loads((_data_dir() / "cycles.json").read_text("utf-8"))
    return registry


def shipped_cycle_names() -> list[str]:
    """Return the names `load_cycle` accepts, in registry order, each alias after its target.

    >>> shipped_cycle_names()
    ['udds', 'hwfet', 'us06', 'wltc1', 'wltc2', 'wltc3a', 'wltc3b', 'wltc', 'nedc']
    """
    aliases = _registry()["aliases"]
    names = []
    for name in _registry()["cycles"]:
        names.append(name)
        names.extend(alias for alias, target in aliases.items() if target == name)
    return names


def cycle_files(names: Sequence[str]) -> list[str]:
    """The cycles of `names` given as files, not by a shipped cycle's name (the inputs an
    output folder must not hold, `hevsize.outputs.check_output_dir`)."""
    shipped = set(shipped_cycle_names())
    return [name for name in names if name.strip().lower() not in shipped]


def _unknown_cycle(name: object) -> InputError:
    known = ", ".join(shipped_cycle_names())
    return InputError(f"unknown cycle {str(name)!r} (known: {known}) and no such file")


def shipped_cycle_info(name: str) -> ShippedCycleInfo:
    """Return the registry entry of a shipped cycle or alias (case-insensitive).

    Raises
    ------
    InputError
        If `name` is not a shipped cycle name or alias.
    """
    key = name.strip().lower()
    alias_of = _registry()["aliases"].get(key)
    entry = _registry()["cycles"].get(alias_of or key)
    if entry is None:
        raise _unknown_cycle(name)
    distance_km = entry["published_distance_km"]
    return ShippedCycleInfo(
        name=key,
        file=entry["file"],
        title=entry["title"],
        source=entry["source"],
        data_from=entry["data_from"],
        licence=entry["licence"],
        published_duration_s=float(entry["published_duration_s"]),
        published_distance_m=None if distance_km is None else distance_km * KM_TO_M,
        published_max_speed_m_per_s=entry["published_max_kph"] * KPH_TO_M_PER_S,
        phases=MappingProxyType({k: (float(a), float(b)) for k, (a, b) in entry["phases"].items()}),
        published_phase_distance_m=MappingProxyType(
            {k: d * KM_TO_M for k, d in entry.get("published_phase_distance_km", {}).items()}
        ),
        corrections=tuple(entry["corrections"]),
        notes=tuple(entry.get("notes", ())),
        alias_of=alias_of,
    )


@functools.lru_cache(maxsize=64)
def _load_shipped(name: str, dt_s: float | None) -> Cycle:
    """Read a shipped cycle (immutable, hence cached) and bring it to step `dt_s`."""
    info = shipped_cycle_info(name)
    label = f"hevsize/data/cycles/{info.file}"
    text = (_data_dir() / info.file).read_text("utf-8")
    native = _cycle_from_csv(io.StringIO(text), label)
    cycle = Cycle(
        info.name,
        native.time_s,
        native.speed_m_per_s,
        native.grade_frac,
        f"{info.title}; {info.source} (data: {info.data_from})",
        info.phases,
    )
    return _with_step(cycle, dt_s)


def _with_step(cycle: Cycle, dt_s: float | None) -> Cycle:
    if dt_s is None or cycle.has_uniform_step(dt_s):
        return cycle
    return cycle.resample(dt_s)


def load_distinct_cycles(names: Sequence[str], option: str = "--cycle") -> list[Cycle]:
    """`load_cycle` of each name, refusing two that load as the same cycle name (``udds``
    and ``UDDS``, or two files named alike): results and output files are kept by name.
    `option` names the command-line option in the message."""
    loaded = [load_cycle(name) for name in names]
    named: dict[str, list[str]] = {}
    for name, cycle in zip(names, loaded, strict=True):
        named.setdefault(cycle.name, []).append(str(name))
    twice = {k: v for k, v in named.items() if len(v) > 1}
    if twice:
        same = "; ".join(f"{', '.join(v)} are all named {k!r}" for k, v in twice.items())
        raise InputError(located(None, option, f"{same}: one result per name (rename a file)"))
    return loaded


def load_cycle(name_or_path: str | os.PathLike[str], *, dt_s: float | None = 1.0) -> Cycle:
    """Load a shipped drive cycle by name, or a user cycle from a CSV file.

    Parameters
    ----------
    name_or_path
        A shipped cycle name or alias (case-insensitive, see `shipped_cycle_names`), or
        the path of a CSV file (format in ``docs/cycles.md``). A shipped name wins over a
        file of the same name in the working directory; write ``./udds`` for the file.
    dt_s
        Time step [s] to resample to by linear interpolation (`Cycle.resample`); a trace
        already at that uniform step is returned unchanged. None keeps the native steps.

    Returns
    -------
    Cycle
        Named by its lower-case shipped name; an alias keeps its own name with its
        target's data and title (``"wltc"`` is the class 3b trace, named ``"wltc"``).

    Raises
    ------
    InputError
        Unknown name that is not an existing file, or an invalid CSV file (each problem
        names the file, the row and what is wrong).

    Warns
    -----
    CycleWarning
        A CSV step accelerates or decelerates beyond `PLAUSIBLE_ACCEL_M_PER_S2`.

    Examples
    --------
    >>> udds = load_cycle("UDDS")
    >>> round(udds.duration_s), round(udds.distance_m)
    (1369, 11990)
    """
    if not str(name_or_path).strip():
        # (An empty name is the current folder as a path: "'.': is a folder".)
        raise InputError(located(None, "cycle", "empty name; give a shipped cycle or a CSV file"))
    dt_s = None if dt_s is None else _checked_dt(dt_s)
    if isinstance(name_or_path, str):
        key = name_or_path.strip().lower()
        if key in shipped_cycle_names():
            return _moving(_load_shipped(key, dt_s), key, dt_s)
    path = Path(name_or_path)
    try:
        is_dir, is_file = path.is_dir(), path.is_file()
    except OSError as error:  # e.g. a name too long to look up
        raise InputError(located(str(path), None, f"cannot read: {error.strerror}")) from None
    if is_dir:
        raise InputError(located(str(path), None, "is a folder, not a cycle CSV file"))
    if not is_file:
        raise _unknown_cycle(name_or_path)
    return _moving(_with_step(_cycle_from_csv(path, str(path)), dt_s), str(path), dt_s)


def _moving(cycle: Cycle, label: str, dt_s: float | None) -> Cycle:
    """`cycle`, refused when it covers no distance (all at rest, or resampled to a step
    longer than its motion): every per-km result would divide by zero."""
    if not cycle.distance_m > 0.0:
        step = "" if dt_s is None else f" at a {dt_s:g} s time step"
        raise InputError(located(label, None, f"the trace covers no distance{step}"))
    return cycle


# --- CSV reading -----------------------------------------------------------------------

#: Accepted column spellings (lower-case) and their factor to SI. Bare speed is in m/s.
_TIME_COLUMNS = {"time_s": 1.0, "time": 1.0, "t": 1.0}
_SPEED_COLUMNS = {
    "speed_m_per_s": 1.0,
    "speed_kph": KPH_TO_M_PER_S,
    "speed_kmh": KPH_TO_M_PER_S,
    "speed_mph": MPH_TO_M_PER_S,
    "speed": 1.0,
    "v": 1.0,
}
_GRADE_COLUMNS = {"grade_frac": 1.0, "grade_pct": PERCENT_TO_FRAC}


def _row(i: int) -> str:
    """Locate data row `i` (0-based index): 1-based data row, header not counted."""
    return f"row {i + 1} (line {i + 2})"


def _pick_column(
    header: list[str], spellings: Mapping[str, float], quantity: str, required: bool
) -> tuple[str | None, list[str]]:
    """Find the one column of `quantity`; return (column or None, problems)."""
    normalised = [column.strip().lower() for column in header]
    found = [col for col, norm in zip(header, normalised, strict=True) if norm in spellings]
    unknown = [
        col
        for col, norm in zip(header, normalised, strict=True)
        if norm.startswith(quantity) and norm not in spellings
    ]
    accepted = ", ".join(spellings)
    listing = ", ".join(repr(col) for col in header)
    problems = [
        f"column {col!r}: unknown {quantity} unit (accepted: {accepted})" for col in unknown
    ]
    if len(found) > 1:
        problems.append(f"ambiguous {quantity} columns: {listing} (give exactly one of {accepted})")
    elif not found and required and not unknown:
        problems.append(f"no {quantity} column (accepted: {accepted}; found: {listing})")
    return (found[0] if len(found) == 1 else None), problems


def _read_table(source: Path | io.StringIO, label: str) -> pd.DataFrame:
    import pandas as pd  # file reading only: keeps the physics import light

    try:
        with warnings.catch_warnings():
            # a row longer than the header: an error, never a silently dropped field
            warnings.simplefilter("error", pd.errors.ParserWarning)
            table = pd.read_csv(
                source, dtype=str, keep_default_na=False, skip_blank_lines=False, index_col=False
            )
    except (OSError, UnicodeDecodeError, ValueError, pd.errors.ParserWarning) as exc:
        raise InputError(located(label, None, f"cannot read as CSV: {exc}")) from exc
    table = table.fillna("")  # rows with fewer fields than the header
    blank = table.apply(lambda column: column.str.strip() == "").all(axis=1).to_numpy()
    filled = np.flatnonzero(~blank)
    return table.iloc[: filled[-1] + 1 if filled.size else 0]  # drop trailing blank lines


def _numeric(table: pd.DataFrame, column: str, label: str) -> tuple[FloatArray, list[str]]:
    """Parse one text column; report the first entry that is not a finite number."""
    import pandas as pd

    raw = table[column].str.strip()
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
    found = _first_bad(~np.isfinite(values))
    if found is None:
        return values, []
    text = raw.iloc[found[0]]
    what = "is empty" if text == "" else f"= {text!r} is not a finite number"
    return values, [located(label, _row(found[0]), f"{column} {what}{_more(found[1])}")]


def _cycle_from_csv(source: Path | io.StringIO, label: str) -> Cycle:
    """Read and validate a cycle CSV (format: `load_cycle`); raise one `InputError`."""
    table = _read_table(source, label)
    header = [str(column) for column in table.columns]
    picked: dict[str, tuple[str, float]] = {}
    problems: list[str] = []
    for quantity, spellings, required in (
        ("time", _TIME_COLUMNS, True),
        ("speed", _SPEED_COLUMNS, True),
        ("grade", _GRADE_COLUMNS, False),
    ):
        column, found = _pick_column(header, spellings, quantity, required)
        problems += [located(label, None, problem) for problem in found]
        if column is not None:
            picked[quantity] = (column, spellings[column.strip().lower()])
    if len(table) < 2 and not problems:
        problems.append(located(label, None, f"needs at least two data rows, found {len(table)}"))
    if problems:
        raise InputError(*problems)
    raw: dict[str, FloatArray] = {}
    for column, _ in picked.values():
        raw[column], found = _numeric(table, column, label)
        problems += found
    if not problems:
        problems = [
            located(label, None, problem)
            for problem in _trace_problems(raw, _row, nonneg=picked["speed"][0])
        ]
    if not problems:
        time = raw[picked["time"][0]] * picked["time"][1]
        if time[-1] - time[0] > MAX_CYCLE_DURATION_S:
            problems.append(
                located(
                    label,
                    picked["time"][0],
                    f"the trace lasts {time[-1] - time[0]:.3g} s, more than a day "
                    f"({MAX_CYCLE_DURATION_S:g} s): is the time in milliseconds?",
                )
            )
    if problems:
        raise InputError(*problems)
    si = {quantity: raw[column] * factor for quantity, (column, factor) in picked.items()}
    _warn_implausible(si["time"], si["speed"], label, picked["speed"][0])
    return Cycle(Path(label).stem, si["time"], si["speed"], si.get("grade"), f"file {label}")


def _warn_implausible(
    time_s: FloatArray, speed_m_per_s: FloatArray, label: str, column: str
) -> None:
    accel = np.diff(speed_m_per_s) / np.diff(time_s)
    found = _first_bad(np.abs(accel) > PLAUSIBLE_ACCEL_M_PER_S2)
    if found is None:
        return
    message = (
        f"acceleration {accel[found[0]]:+.3g} m/s^2 in the step ending here exceeds the "
        f"plausible {PLAUSIBLE_ACCEL_M_PER_S2:g} m/s^2 in magnitude{_more(found[1])}; "
        f"check the unit of column {column!r}"
    )
    warnings.warn(located(label, _row(found[0] + 1), message), CycleWarning, stacklevel=4)
