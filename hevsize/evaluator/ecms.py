"""Equivalent consumption minimisation strategy (ECMS).

Per step, the feasible candidate minimising the equivalent fuel power

.. math:: P_{eq} = \\dot m_f \\, \\mathrm{LHV} + s \\, P_{batt,chem}

(Paganelli et al., "Equivalent consumption minimization strategy for parallel hybrid
powertrains", IEEE VTC 2002; Serrao, Onori & Rizzoni, J. Dyn. Sys. Meas. Control 133,
031012, 2011; Guzzella & Sciarretta 2013, sec. 7.3.2), where ``P_batt,chem = Voc I`` is
taken at the reference SOC (`battery_path`). With a fixed equivalence factor ``s`` the
choice does not depend on SOC, so the whole cycle is one masked argmin over the candidate
axis. Charge sustaining: ``s`` is found by bisection on the net battery charge over the cycle
until the SAE J1711 (2010) net-energy-change criterion holds,
``|NEC| <= tolerance * E_fuel`` with ``NEC = -ΔAh * V_nominal`` (J1711 sec. 3.8 and
C.1: 1 % of the fuel energy). Plug-ins: charge depleting with a small ``s`` until the SOC
reaches the charge-sustaining SOC, then charge sustaining on the rest of the cycle.
Adaptive ECMS (``s`` corrected by a PI law on SOC, Onori, Serrao & Rizzoni, *Hybrid Electric
Vehicles: Energy Management Strategies*, Springer 2016, sec. 5.4) runs the time recurrence
`hevsize.evaluator.recurrence.adaptive_ecms_loop`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hevsize.evaluator.candidates import CandidateGrid, CandidateSet
from hevsize.evaluator.dwell import EngineHold

IntArray = NDArray[np.intp]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EcmsParams:
    """Parameters of the ECMS strategy.

    Attributes
    ----------
    equivalence_factor
        Fixed ``s`` [-] (J of fuel per J of battery chemical energy); ``None`` (default)
        finds the charge-sustaining ``s`` by bisection.
    equivalence_bracket
        Search interval of ``s`` [-].
    nec_tolerance_frac
        Charge-sustaining criterion ``|NEC| / E_fuel`` [-]; 0.01 is SAE J1711's 1 %.
    max_iterations
        Bisection iterations at most.
    cd_equivalence_factor
        ``s`` of the charge-depleting phase of a plug-in [-] (small: electric preferred).
    adaptive_gain_p, adaptive_gain_i_per_s
        PI gains of the adaptive ECMS on ``SOC_target - SOC`` [-], [1/s]; both 0 = off.
    window_guard_gain_p
        When the constant-``s`` solution leaves the pack's SOC window, the run is redone
        as adaptive ECMS from the found ``s`` with this proportional gain [-]
        (0 = no guard; the result then reports ``soc_in_window = False``).
    min_engine_on_s, min_engine_off_s
        Minimum engine on- and off-times [s], default 0 (`hevsize.evaluator.dwell`).
        0 and 0 is the instantaneous ECMS of the literature, free to start the engine at
        any step: the near-optimal benchmark, and the run the zero-NEC fuel correction is
        validated on. The rule-based strategy's 5 s and 3 s give drivability-constrained
        figures (measured: 0.2-3.2 % more fuel, 19-71 % fewer starts; docs/evaluator.md).
    min_gear_s
        Minimum time in gear after a shift [s], default 0 (`dwell.GearHold`).
        0 picks each step's gear afresh (the instantaneous optimum); UN GTR No. 15,
        Annex 2, 4(a) uses 2 s for manual gearboxes (measured effect: docs/evaluator.md).
    grid
        The sampled continuous choices (`CandidateGrid`).
    """

    equivalence_factor: float | None = None
    equivalence_bracket: tuple[float, float] = (0.0, 8.0)
    nec_tolerance_frac: float = 0.01
    max_iterations: int = 40
    cd_equivalence_factor: float = 0.05
    adaptive_gain_p: float = 0.0
    adaptive_gain_i_per_s: float = 0.0
    window_guard_gain_p: float = 40.0
    min_engine_on_s: float = 0.0
    min_engine_off_s: float = 0.0
    min_gear_s: float = 0.0
    grid: CandidateGrid = field(default_factory=CandidateGrid)

    def __post_init__(self) -> None:
        lo, hi = self.equivalence_bracket
        if not 0.0 <= lo < hi:
            raise ValueError("equivalence_bracket must satisfy 0 <= low < high")
        if not 0.0 < self.nec_tolerance_frac < 1.0:
            raise ValueError("nec_tolerance_frac must lie in (0, 1)")
        if not (self.min_engine_on_s >= 0.0 and self.min_engine_off_s >= 0.0):
            raise ValueError("min_engine_on_s and min_engine_off_s must be >= 0")
        if not self.min_gear_s >= 0.0:
            raise ValueError("min_gear_s must be >= 0")

    @property
    def holds_engine(self) -> bool:
        """Whether a minimum engine on- or off-time applies (`hevsize.evaluator.dwell`)."""
        return self.min_engine_on_s > 0.0 or self.min_engine_off_s > 0.0


def choose(sets: list[CandidateSet], s_per_step: FloatArray) -> list[IntArray]:
    """The candidate of least equivalent fuel power in each step of every set."""
    choices = []
    for c in sets:
        s = s_per_step[c.index][:, np.newaxis]
        cost = c.fuel_power_w + s * c.battery.chemical_power_w + c.penalty_w
        choices.append(np.argmin(cost, axis=1))
    return choices


def _picked(values: FloatArray, choice: IntArray) -> FloatArray:
    return values[np.arange(choice.size), choice]


def net_charge_c(sets: list[CandidateSet], choices: list[IntArray], weight: FloatArray) -> float:
    """Charge drawn from the battery at the reference SOC, ``sum w I dt`` [C]."""
    return float(
        sum(
            np.sum(_picked(c.battery.charge_rate_a, k) * c.dt_s[:, 0] * weight[c.index])
            for c, k in zip(sets, choices, strict=True)
        )
    )


def fuel_energy_j(sets: list[CandidateSet], choices: list[IntArray]) -> float:
    """Fuel chemical energy of the choices [J]."""
    return float(
        sum(
            np.sum(_picked(c.fuel_power_w, k) * c.dt_s[:, 0])
            for c, k in zip(sets, choices, strict=True)
        )
    )


def step_charge_c(
    sets: list[CandidateSet], choices: list[IntArray], n_steps: int, weight: FloatArray
) -> FloatArray:
    """Charge drawn in each step at the reference SOC [C] (0 where `weight` is 0)."""
    out = np.zeros(n_steps)
    for c, k in zip(sets, choices, strict=True):
        out[c.index] = _picked(c.battery.charge_rate_a, k) * c.dt_s[:, 0]
    return out * weight


#: Steps per block of `_least_cost`: the cost temporaries of a block (x the candidates,
#: a few hundred) stay in the processor cache instead of streaming through memory.
_ROW_BLOCK = 128
#: Share of a block's steps asked for above which `_least_cost` evaluates the whole block
#: (slices) rather than copying out the rows asked for [-].
_DENSE_BLOCK_FRAC = 0.5


def _least_cost(c: CandidateSet, rows: IntArray, s: float) -> IntArray:
    """`choose` at scalar ``s`` on the set's steps `rows` (sorted): the same cost, element
    for element, and the same argmin, computed a block of consecutive steps at a time."""
    fuel, chem, penalty = c.fuel_power_w, c.battery.chemical_power_w, c.penalty_w
    out = np.empty(rows.size, dtype=np.intp)
    starts = range(0, c.index.size, _ROW_BLOCK)
    bounds = np.searchsorted(rows, [*starts, c.index.size]).tolist()
    for start, first, end in zip(starts, bounds[:-1], bounds[1:], strict=True):
        asked = rows[first:end]
        stop = min(start + _ROW_BLOCK, c.index.size)
        dense = asked.size > _DENSE_BLOCK_FRAC * (stop - start)
        block = slice(start, stop) if dense else asked
        if asked.size:
            cost = s * chem[block]
            np.add(fuel[block], cost, out=cost)
            np.add(cost, penalty[block], out=cost)
            least = np.argmin(cost, axis=1)
            out[first:end] = least[asked - start] if dense else least
    return out


class ChoiceCache:
    """ECMS choices at scalar ``s`` (where `window` is 1; `base_s` elsewhere), memoised.

    For fixed candidates the cost of each is a line in ``s``, so the chosen candidate of a
    step is piecewise constant in ``s`` and moves monotonically along the lower envelope
    of those lines: if it is the same at two values of ``s`` it is the same in between.
    A query therefore runs the argmin only on the steps whose choices at the nearest
    evaluated ``s`` below and above differ; a bisection touches fewer steps each time.
    """

    def __init__(
        self,
        sets: list[CandidateSet],
        window: FloatArray,
        base_s: FloatArray,
        hold: EngineHold | None = None,
    ) -> None:
        self.sets = sets
        self.window, self.base_s, self.hold = window, base_s, hold
        self.held: dict[float, tuple[list[IntArray], IntArray | None]] = {}
        self.inside = [np.flatnonzero(window[c.index] > 0) for c in sets]
        self.base = []
        for c in sets:
            outside = np.flatnonzero(window[c.index] <= 0)
            pick = np.zeros(c.index.size, dtype=np.intp)
            if outside.size:
                s = base_s[c.index[outside]][:, np.newaxis]
                cost = (
                    c.fuel_power_w[outside]
                    + s * c.battery.chemical_power_w[outside]
                    + c.penalty_w[outside]
                )
                pick[outside] = np.argmin(cost, axis=1)
            self.base.append(pick)
        self.memo: dict[float, list[IntArray]] = {}
        self.rows_evaluated = 0

    def get(self, s: float) -> list[IntArray]:
        """The choices of every set at ``s``, the engine held by `hold` (when given)."""
        return self.with_reasons(s)[0]

    def with_reasons(self, s: float) -> tuple[list[IntArray], IntArray | None]:
        """`get` and, with a `hold`, its `EngineOnReason` per step (`EngineHold.apply`)."""
        if s not in self.held:
            raw = self.unheld(s)
            if self.hold is None:
                self.held[s] = (raw, None)
            else:
                self.held[s] = self.hold.apply(raw, np.where(self.window > 0, s, self.base_s))
        return self.held[s]

    def unheld(self, s: float) -> list[IntArray]:
        """The plain argmin choices at ``s`` (memoised; the lower envelope's monotony in
        ``s`` holds for these)."""
        if s in self.memo:
            return self.memo[s]
        below = max((x for x in self.memo if x < s), default=None)
        above = min((x for x in self.memo if x > s), default=None)
        out = []
        for k, c in enumerate(self.sets):
            rows = self.inside[k]
            pick = self.base[k].copy()
            if below is not None and above is not None:
                lo, hi = self.memo[below][k], self.memo[above][k]
                pick[rows] = lo[rows]
                rows = rows[lo[rows] != hi[rows]]
            if rows.size:
                pick[rows] = _least_cost(c, rows, s)
                self.rows_evaluated += rows.size
            out.append(pick)
        self.memo[s] = out
        return out


@dataclass(frozen=True)
class RootResult:
    """Outcome of the charge-sustaining search: ``s`` per step and the bracket found."""

    s_per_step: FloatArray
    equivalence_factor: float
    iterations: int
    converged: bool
    choices: list[IntArray]
    #: Per step, the `EngineOnReason` of an engine held on by the cache's `EngineHold`.
    held: IntArray | None = None


def _split_bracket(
    sets: list[CandidateSet],
    cache: ChoiceCache,
    lo: float,
    hi: float,
    per_step: Callable[[float], FloatArray],
    window: FloatArray,
    target_c: float,
) -> tuple[FloatArray, list[IntArray], IntArray | None]:
    """``s`` per step switching once from `lo` to `hi` where the net charge is closest
    to the target: resolves the jump of the piecewise-constant ΔQ(s) when many steps are
    indifferent at the same ``s`` (repeated cycle segments). Also the choices, joined at
    the switch (with the cache's hold: the plain choices joined, then held, so the split
    point is chosen on the held charges of either side), and their hold reasons."""
    n = window.size
    c_lo, c_hi = cache.get(lo), cache.get(hi)
    q_lo = step_charge_c(sets, c_lo, n, window)
    q_hi = step_charge_c(sets, c_hi, n, window)
    prefix = np.concatenate(([0.0], np.cumsum(q_lo)))
    suffix = np.concatenate((np.cumsum(q_hi[::-1])[::-1], [0.0]))
    k = int(np.argmin(np.abs(prefix + suffix - target_c)))
    early = np.arange(n) < k
    s_steps = np.where(early, per_step(lo), per_step(hi))
    if cache.hold is None:
        joined = [np.where(early[c.index], a, b) for c, a, b in zip(sets, c_lo, c_hi, strict=True)]
        return s_steps, joined, None
    # One hold over the joined plain choices (holding held ones again would carry a hold
    # across the seam whose start lies on the other side).
    lo_raw, hi_raw = cache.unheld(lo), cache.unheld(hi)
    joined = [np.where(early[c.index], a, b) for c, a, b in zip(sets, lo_raw, hi_raw, strict=True)]
    held, why = cache.hold.apply(joined, s_steps)
    return s_steps, held, why


def solve_charge_sustaining(
    sets: list[CandidateSet],
    params: EcmsParams,
    nominal_voltage_v: float,
    base_s: FloatArray,
    window: FloatArray,
    target_c: float = 0.0,
    cache: ChoiceCache | None = None,
) -> RootResult:
    """Bisection on ``s`` (applied where `window` is 1) for net charge `target_c` there.

    The net charge is non-increasing in ``s`` (a larger ``s`` makes battery energy dearer),
    so the bisection brackets the root; it stops as soon as
    ``|ΔQ - target| V_nom <= tolerance/2 * E_fuel`` (half the J1711 tolerance, leaving room
    for the SOC dependence the reference SOC neglects). If ΔQ jumps across the tolerance
    band, the final bracket is split in time (`_split_bracket`). The choices come from a
    `ChoiceCache` (pass one to share it between searches on the same candidates).

    With the cache's `EngineHold` the monotony holds only roughly: a hold can add engine
    time (or, a gear hold, keep a gear) where a step's plain choice changes, so the held
    ΔQ(s) may rise by small steps (up to ~40 % of the band measured, mild 48 V on HWFET;
    a gear hold alone up to ~10 %, P4 on UDDS). The bisection then still ends
    on a bracket of a sign change, not necessarily the only one; the caller's correction
    passes and J1711 check on the actual trace decide whether the run is sustained.
    """
    lo, hi = params.equivalence_bracket
    tol = 0.5 * params.nec_tolerance_frac
    cache = ChoiceCache(sets, window, base_s) if cache is None else cache

    def per_step(s: float) -> FloatArray:
        return np.where(window > 0, s, base_s)

    def excess(s: float) -> tuple[float, bool]:
        choices = cache.get(s)
        q = net_charge_c(sets, choices, window) - target_c
        return q, abs(q) * nominal_voltage_v <= tol * fuel_energy_j(sets, choices)

    def found(s: float, iterations: int, ok: bool) -> RootResult:
        choices, why = cache.with_reasons(s)
        return RootResult(per_step(s), s, iterations, ok, choices, why)

    for s_end in (lo, hi):
        q, ok = excess(s_end)
        if ok or (s_end == lo and q < 0.0) or (s_end == hi and q > 0.0):
            return found(s_end, 1, ok)
    for iteration in range(1, params.max_iterations + 1):
        mid = 0.5 * (lo + hi)
        q, ok = excess(mid)
        if ok:
            return found(mid, iteration, True)
        lo, hi = (mid, hi) if q > 0.0 else (lo, mid)
        if hi - lo <= 1e-6 * max(hi, 1.0):
            break
    s_steps, choices, why = _split_bracket(sets, cache, lo, hi, per_step, window, target_c)
    return RootResult(s_steps, 0.5 * (lo + hi), iteration, False, choices, why)
