"""Internal-combustion engine models: tabulated fuel maps and the Willans line.

Both models share one interface, evaluated on numpy arrays of any broadcastable shape:

- ``fuel_rate_g_per_s(speed_rad_per_s, torque_n_m) -> (fuel_g_per_s, feasible)``
- ``max_torque_n_m(speed)``, ``closed_throttle_torque_n_m(speed)``, ``bsfc_g_per_kwh(...)``

Operating-point conventions (the feasibility mask is the contract; infeasible fuel is NaN):

- running range ``min_speed <= speed <= max_speed`` with ``min_speed = max(idle, lowest map
  speed)``; below it the engine cannot carry load (the caller slips a clutch or idles);
- ``0 <= torque <= WOT(speed)``: fuel from the map (bilinear, never extrapolated);
- ``closed_throttle(speed) <= torque < 0``: overrun fuel cut, fuel 0, feasible;
- ``speed == 0`` and ``torque == 0``: engine off, fuel 0, feasible;
- everything else is infeasible.

See ``docs/components/engine.md`` for the equations, the data clean-up of the shipped maps and
the references.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hevsize.components.fuels import get_fuel
from hevsize.components.maps import map_file, map_info
from hevsize.errors import InputError, located
from hevsize.interp import bilinear, linear
from hevsize.units import KWH_TO_J, RPM_TO_RAD_PER_S

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Relative tolerance when comparing a grid torque with the WOT torque at a node.
_NODE_RTOL = 1e-12


class BsfcPoint(NamedTuple):
    """Minimum brake-specific fuel consumption and where it occurs."""

    bsfc_g_per_kwh: float
    speed_rad_per_s: float
    torque_n_m: float


def _frozen(values: ArrayLike) -> FloatArray:
    """Return a read-only float64 copy."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def _envelope_max_power(
    speed_grid: FloatArray, torque: FloatArray, lo: float, hi: float
) -> tuple[float, float]:
    """Maximum of ``w * T(w)`` for piecewise-linear ``T`` on ``[lo, hi]``; (power, speed).

    On a segment ``T = a + m w`` the power ``a w + m w^2`` peaks at ``w* = -a / (2 m)``
    (``m < 0``), so the candidates are the nodes, the range ends and those interior vertices.
    """
    t0, t1 = torque[:-1], torque[1:]
    w0, w1 = speed_grid[:-1], speed_grid[1:]
    slope = (t1 - t0) / (w1 - w0)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = -(t0 - slope * w0) / (2.0 * slope)
    inside = (slope < 0) & (vertex > w0) & (vertex < w1)
    candidates = np.concatenate([speed_grid, vertex[inside], [lo, hi]])
    candidates = candidates[(candidates >= lo) & (candidates <= hi)]
    power = candidates * linear(speed_grid, torque, candidates)
    best = int(np.argmax(power))
    return float(power[best]), float(candidates[best])


@dataclass(frozen=True, eq=False)
class EngineMap:
    """A tabulated engine: fuel-rate table, WOT and closed-throttle curves, idle, inertia.

    Attributes
    ----------
    name
        Human-readable name.
    fuel_name
        Registered fuel (`hevsize.components.fuels.get_fuel`).
    speed_grid_rad_per_s
        Strictly increasing speed breakpoints [rad/s], shape ``(n_s,)``.
    torque_grid_n_m
        Strictly increasing torque breakpoints [N·m] starting at 0, shape ``(n_t,)``.
    fuel_table_g_per_s
        Fuel rate [g/s] at ``(speed_grid[i], torque_grid[j])``, shape ``(n_s, n_t)``; nodes
        above the WOT curve hold the cleaned-up values described in the docs.
    max_torque_grid_n_m
        Wide-open-throttle torque [N·m] at each speed breakpoint.
    closed_throttle_grid_n_m
        Closed-throttle (motoring) torque [N·m, <= 0] at each speed breakpoint.
    idle_speed_rad_per_s
        Idle speed [rad/s].
    idle_fuel_g_per_s
        Fuel rate at idle [g/s] (map at ``min_speed_rad_per_s`` and zero torque).
    inertia_kg_m2
        Rotational inertia of the crank train [kg·m²].
    mass_kg
        Engine plus accessories mass [kg] (no fuel or tank).
    rated_power_w, rated_speed_rad_per_s
        Rated (maximum) power [W] and the speed where it occurs [rad/s].
    displacement_m3
        Swept volume [m³].
    source_id
        Id of the shipped map this engine derives from (``""`` if none).
    """

    name: str
    fuel_name: str
    speed_grid_rad_per_s: FloatArray
    torque_grid_n_m: FloatArray
    fuel_table_g_per_s: FloatArray
    max_torque_grid_n_m: FloatArray
    closed_throttle_grid_n_m: FloatArray
    idle_speed_rad_per_s: float
    idle_fuel_g_per_s: float
    inertia_kg_m2: float
    mass_kg: float
    rated_power_w: float
    rated_speed_rad_per_s: float
    displacement_m3: float
    source_id: str = ""

    def __post_init__(self) -> None:
        for field in (
            "speed_grid_rad_per_s",
            "torque_grid_n_m",
            "fuel_table_g_per_s",
            "max_torque_grid_n_m",
            "closed_throttle_grid_n_m",
        ):
            object.__setattr__(self, field, _frozen(getattr(self, field)))
        problems = self._problems()
        if problems:
            raise InputError(*(located(None, f"engine {self.name}", p) for p in problems))

    def _problems(self) -> list[str]:
        """Consistency checks of the tables (empty list when valid)."""
        speed, torque = self.speed_grid_rad_per_s, self.torque_grid_n_m
        problems = []
        if speed.size < 2 or np.any(np.diff(speed) <= 0):
            problems.append("speed grid must be strictly increasing with >= 2 points")
        if torque.size < 2 or np.any(np.diff(torque) <= 0) or torque[0] != 0.0:
            problems.append("torque grid must start at 0 and increase strictly")
        if self.fuel_table_g_per_s.shape != (speed.size, torque.size):
            problems.append("fuel table shape must be (speed grid, torque grid)")
        elif not np.all(np.isfinite(self.fuel_table_g_per_s)):
            problems.append("fuel table must be finite")
        for curve in (self.max_torque_grid_n_m, self.closed_throttle_grid_n_m):
            if curve.shape != speed.shape:
                problems.append("torque curves must have one value per speed breakpoint")
                return problems
        if np.any(self.max_torque_grid_n_m > torque[-1] * (1 + _NODE_RTOL)):
            problems.append("WOT torque exceeds the fuel map's torque range")
        if np.any(self.closed_throttle_grid_n_m > 0):
            problems.append("closed-throttle torque must be <= 0")
        return problems

    # --- envelope ----------------------------------------------------------------------
    @property
    def min_speed_rad_per_s(self) -> float:
        """Lowest running speed [rad/s]: ``max(idle speed, lowest map speed)``."""
        return max(self.idle_speed_rad_per_s, float(self.speed_grid_rad_per_s[0]))

    @property
    def max_speed_rad_per_s(self) -> float:
        """Highest running speed [rad/s] (the last map speed)."""
        return float(self.speed_grid_rad_per_s[-1])

    def _running(self, speed: FloatArray) -> BoolArray:
        return (speed >= self.min_speed_rad_per_s) & (speed <= self.max_speed_rad_per_s)

    def max_torque_n_m(self, speed_rad_per_s: ArrayLike) -> FloatArray:
        """WOT torque [N·m] at speed [rad/s]; 0 outside the running range."""
        speed = np.asarray(speed_rad_per_s, dtype=float)
        wot = linear(self.speed_grid_rad_per_s, self.max_torque_grid_n_m, speed)
        return np.where(self._running(speed), wot, 0.0)

    def closed_throttle_torque_n_m(self, speed_rad_per_s: ArrayLike) -> FloatArray:
        """Closed-throttle (motoring) torque [N·m, <= 0]; 0 outside the running range."""
        speed = np.asarray(speed_rad_per_s, dtype=float)
        ct = linear(self.speed_grid_rad_per_s, self.closed_throttle_grid_n_m, speed)
        return np.where(self._running(speed), ct, 0.0)

    @property
    def max_power_w(self) -> float:
        """Maximum of speed x WOT torque over the running range [W] (exact for linear WOT)."""
        return _envelope_max_power(
            self.speed_grid_rad_per_s,
            self.max_torque_grid_n_m,
            self.min_speed_rad_per_s,
            self.max_speed_rad_per_s,
        )[0]

    # --- fuel (hot path) ---------------------------------------------------------------
    def fuel_rate_g_per_s(
        self, speed_rad_per_s: ArrayLike, torque_n_m: ArrayLike
    ) -> tuple[FloatArray, BoolArray]:
        """Fuel mass flow [g/s] and feasibility at brake speed [rad/s] and torque [N·m].

        Parameters
        ----------
        speed_rad_per_s, torque_n_m
            Operating points, broadcast against each other.

        Returns
        -------
        fuel_g_per_s
            Bilinear interpolation of the fuel table for ``0 <= T <= WOT``; 0 for overrun
            (``closed_throttle <= T < 0``) and for engine off (``w = 0, T = 0``); NaN where
            infeasible.
        feasible
            True where the point is inside the envelope (see the module docstring).
        """
        # The speed-only quantities (WOT, closed throttle, running range) are evaluated on
        # the speed's own shape and broadcast by the comparisons: the same values.
        speed = np.asarray(speed_rad_per_s, dtype=float)
        torque = np.asarray(torque_n_m, dtype=float)
        grid = self.speed_grid_rad_per_s
        wot = linear(grid, self.max_torque_grid_n_m, speed)
        ct = linear(grid, self.closed_throttle_grid_n_m, speed)
        feasible = self._running(speed) & (torque <= wot) & (torque >= ct)
        fuel = bilinear(
            grid, self.torque_grid_n_m, self.fuel_table_g_per_s, speed, np.maximum(torque, 0.0)
        )
        fuel = np.where(torque < 0.0, 0.0, fuel)
        off = (speed == 0.0) & (torque == 0.0)
        fuel = np.where(feasible, fuel, np.where(off, 0.0, np.nan))
        return fuel, feasible | off

    def bsfc_g_per_kwh(self, speed_rad_per_s: ArrayLike, torque_n_m: ArrayLike) -> FloatArray:
        """Brake-specific fuel consumption [g/kWh]; NaN where infeasible or ``T·w <= 0``."""
        fuel, feasible = self.fuel_rate_g_per_s(speed_rad_per_s, torque_n_m)
        power_w = np.asarray(speed_rad_per_s, dtype=float) * np.asarray(torque_n_m, dtype=float)
        valid = feasible & (power_w > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            bsfc = fuel * KWH_TO_J / power_w
        return np.where(valid, bsfc, np.nan)

    def min_bsfc(self, n_speed: int = 241, n_torque: int = 241) -> BsfcPoint:
        """Minimum BSFC inside the WOT envelope, searched on a dense speed x load grid.

        Torques run from 2 % to 100 % of WOT at each speed (zero torque has infinite BSFC).
        """
        speed = np.linspace(self.min_speed_rad_per_s, self.max_speed_rad_per_s, n_speed)
        load = np.linspace(0.02, 1.0, n_torque)
        w, x = np.meshgrid(speed, load, indexing="ij")
        torque = x * self.max_torque_n_m(w)
        bsfc = self.bsfc_g_per_kwh(w, torque)
        i = int(np.nanargmin(bsfc))
        return BsfcPoint(float(bsfc.flat[i]), float(w.flat[i]), float(torque.flat[i]))

    # --- scaling -----------------------------------------------------------------------
    def scaled(
        self,
        rated_power_w: float,
        *,
        scale_speed: bool = False,
        speed_exponent: float = -0.5,
        mass_kg: float | None = None,
    ) -> EngineMap:
        """Return the engine scaled to a new rated power, BSFC map preserved.

        Parameters
        ----------
        rated_power_w
            Target rated power [W]; the result reports exactly this value.
        scale_speed
            False: torque scaled by ``k = P_new / P_rated`` at unchanged speeds. True: speeds
            scaled by ``k**speed_exponent`` and torque by ``k**(1 - speed_exponent)``.
        speed_exponent
            Speed-scaling exponent; the default -1/2 is geometric similarity at constant
            mean piston speed and BMEP (``P = p_me A_p c_m / 4``, so ``P ∝ bore²``).
        mass_kg
            Override of the scaled mass [kg] (e.g. from `hevsize.components.masses`); by
            default the mass scales linearly with power (ADVISOR's default).

        Notes
        -----
        Fuel rate scales by ``k`` at corresponding points, so BSFC is unchanged; inertia and
        mass scale by ``k`` (ADVISOR ``fc_inertia = ... * fc_pwr_scale`` and
        ``fc_mass_scale_coef = [1 0 1 0]``); displacement and closed-throttle torque scale
        with torque (constant BMEP and friction mep).
        """
        if not rated_power_w > 0:
            raise InputError(located(None, "rated_power_w", "must be greater than 0"))
        k = rated_power_w / self.rated_power_w
        k_speed = k**speed_exponent if scale_speed else 1.0
        k_torque = k / k_speed
        return EngineMap(
            name=f"{self.name} scaled to {rated_power_w / 1e3:.4g} kW",
            fuel_name=self.fuel_name,
            speed_grid_rad_per_s=self.speed_grid_rad_per_s * k_speed,
            torque_grid_n_m=self.torque_grid_n_m * k_torque,
            fuel_table_g_per_s=self.fuel_table_g_per_s * k,
            max_torque_grid_n_m=self.max_torque_grid_n_m * k_torque,
            closed_throttle_grid_n_m=self.closed_throttle_grid_n_m * k_torque,
            idle_speed_rad_per_s=self.idle_speed_rad_per_s * k_speed,
            idle_fuel_g_per_s=self.idle_fuel_g_per_s * k,
            inertia_kg_m2=self.inertia_kg_m2 * k,
            mass_kg=self.mass_kg * k if mass_kg is None else mass_kg,
            rated_power_w=rated_power_w,
            rated_speed_rad_per_s=self.rated_speed_rad_per_s * k_speed,
            displacement_m3=self.displacement_m3 * k_torque,
            source_id=self.source_id,
        )


# --- building a model table from measured data -----------------------------------------
def _valid_nodes(
    torque_grid: FloatArray,
    fuel: FloatArray,
    max_torque: FloatArray,
    plateau_slope_frac: float | None,
) -> BoolArray:
    """Nodes that hold usable data: at or under WOT and before any fuel plateau.

    A plateau (the Prius model holds fuel constant above its own WOT torque) starts at the
    first node whose slope dF/dT drops below ``plateau_slope_frac`` x the previous slope.
    """
    valid = torque_grid[None, :] <= max_torque[:, None] * (1 + _NODE_RTOL)
    if plateau_slope_frac is not None:
        slope = np.diff(fuel, axis=1) / np.diff(torque_grid)
        drop = slope[:, 1:] < plateau_slope_frac * slope[:, :-1]
        for i in range(fuel.shape[0]):
            hits = np.flatnonzero(drop[i])
            if hits.size:
                valid[i, hits[0] + 2 :] = False
    return valid


def _extend_rows(torque_grid: FloatArray, fuel: FloatArray, valid: BoolArray) -> FloatArray:
    """Replace unusable nodes by linear extrapolation in torque of the last two valid ones.

    If that slope is not positive (rounded data), the row's mean slope is used instead.
    """
    table = fuel.copy()
    for i in range(fuel.shape[0]):
        n_valid = int(valid[i].sum())
        if n_valid < 2 or not valid[i, :n_valid].all():
            raise InputError(located(None, f"fuel map row {i}", "needs >= 2 nodes under WOT"))
        last = n_valid - 1
        t, f = torque_grid, fuel[i]
        slope = (f[last] - f[last - 1]) / (t[last] - t[last - 1])
        if slope <= 0:
            slope = (f[last] - f[0]) / (t[last] - t[0])
        table[i, n_valid:] = f[last] + slope * (t[n_valid:] - t[last])
    return table


def _with_zero_torque(torque_grid: FloatArray, table: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Prepend a zero-torque column extrapolated linearly from the first two, if missing."""
    if torque_grid[0] == 0.0:
        return torque_grid, table
    slope = (table[:, 1] - table[:, 0]) / (torque_grid[1] - torque_grid[0])
    zero = np.maximum(table[:, 0] - slope * torque_grid[0], 0.0)
    return np.concatenate([[0.0], torque_grid]), np.column_stack([zero, table])


def model_fuel_table(
    torque_grid_n_m: ArrayLike,
    fuel_g_per_s: ArrayLike,
    max_torque_n_m: ArrayLike,
    plateau_slope_frac: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Turn a measured fuel table into the model table used by `EngineMap`.

    Nodes above WOT (padding or artefacts in the source data) and plateau nodes are replaced
    by linear extrapolation in torque from the data under WOT, and a zero-torque column is
    added by linear extrapolation when the data has none. Nodes with data are unchanged.

    Returns
    -------
    torque_grid_n_m, fuel_table_g_per_s
        The grid starting at 0 N·m and the table on it.
    """
    torque = np.asarray(torque_grid_n_m, dtype=float)
    fuel = np.asarray(fuel_g_per_s, dtype=float)
    valid = _valid_nodes(torque, fuel, np.asarray(max_torque_n_m, dtype=float), plateau_slope_frac)
    return _with_zero_torque(torque, _extend_rows(torque, fuel, valid))


def _read_csv(map_id: str, filename: str, header: str) -> FloatArray:
    """Read one registered engine CSV, checking its header."""
    with map_file(map_id, filename, kind="engine").open("r", encoding="utf-8") as handle:
        first = handle.readline().strip()
        if first != header:
            raise InputError(located(filename, "header", f"expected {header!r}, got {first!r}"))
        return np.loadtxt(handle, delimiter=",", ndmin=2)


def _fuel_grid(long: FloatArray, filename: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Long (speed-major, torque-minor) rows -> speed grid, torque grid, table."""
    speed, torque = np.unique(long[:, 0]), np.unique(long[:, 1])
    expected = np.column_stack([np.repeat(speed, torque.size), np.tile(torque, speed.size)])
    if long.shape[0] != expected.shape[0] or not np.array_equal(long[:, :2], expected):
        raise InputError(located(filename, None, "rows must be a full speed-major grid"))
    return speed, torque, long[:, 2].reshape(speed.size, torque.size)


@cache
def load_engine(map_id: str) -> EngineMap:
    """Load a shipped engine map by id (``"si95"``, ``"prius_jpn"``, ``"ci67"``, ...).

    The metadata keys read besides the registry keys are ``fuel``, ``idle_speed_rad_per_s``,
    ``inertia_kg_m2``, ``mass_kg``, ``displacement_m3`` and ``fuel_plateau_slope_frac``.
    """
    info = map_info(map_id, kind="engine")
    meta = info.metadata
    fuel_csv, wot_csv = info.files
    speed, torque, fuel = _fuel_grid(
        _read_csv(map_id, fuel_csv, "speed_rad_per_s,torque_n_m,fuel_g_per_s"), fuel_csv
    )
    curves = _read_csv(map_id, wot_csv, "speed_rad_per_s,max_torque_n_m,closed_throttle_torque_n_m")
    if not np.array_equal(curves[:, 0], speed):
        raise InputError(located(wot_csv, "speed_rad_per_s", "must equal the fuel map speeds"))
    max_torque, closed_throttle = curves[:, 1], curves[:, 2]
    torque_model, table = model_fuel_table(
        torque, fuel, max_torque, meta.get("fuel_plateau_slope_frac")
    )
    idle = float(meta["idle_speed_rad_per_s"])
    idle_fuel = float(bilinear(speed, torque_model, table, max(idle, speed[0]), 0.0))
    figures = info.key_figures
    return EngineMap(
        name=f"{info.id}: {info.description}",
        fuel_name=str(meta["fuel"]),
        speed_grid_rad_per_s=speed,
        torque_grid_n_m=torque_model,
        fuel_table_g_per_s=table,
        max_torque_grid_n_m=max_torque,
        closed_throttle_grid_n_m=closed_throttle,
        idle_speed_rad_per_s=idle,
        idle_fuel_g_per_s=idle_fuel,
        inertia_kg_m2=float(meta["inertia_kg_m2"]),
        mass_kg=float(meta["mass_kg"]),
        rated_power_w=figures["rated_power_w"],
        rated_speed_rad_per_s=figures["rated_speed_rad_per_s"],
        displacement_m3=float(meta["displacement_m3"]),
        source_id=info.id,
    )


# --- Willans line ----------------------------------------------------------------------
#: Default friction mep coefficients (k0 [Pa], k1 [Pa·s/m], k2 [Pa·s²/m²]) of
#: ``p_me0 = k0 + k1 c_m + k2 c_m²``: the Barnes-Moss SI correlation
#: ``fmep[bar] = 0.97 + 0.15 (N/1000) + 0.05 (N/1000)²`` (N in rpm; Heywood 1988, ch. 13)
#: rewritten with ``N = 30 c_m / S`` for the default stroke S = 0.09 m (N/1000 = c_m/3).
BARNES_MOSS_FMEP_COEFFS: tuple[float, float, float] = (0.97e5, 0.15e5 / 3.0, 0.05e5 / 9.0)
#: Default stroke [m] for which `BARNES_MOSS_FMEP_COEFFS` are written.
DEFAULT_STROKE_M: float = 0.09


@dataclass(frozen=True)
class WillansEngine:
    """Willans-line engine: fuel power affine in brake power at each speed.

    ``P_fuel = (P_brake + P_friction) / e`` with ``P_friction = p_me0(c_m) V_d w / (4 pi)``
    (four-stroke), mean piston speed ``c_m = S w / pi`` and fuel rate ``P_fuel / LHV``.
    WOT: constant BMEP ``bmep_max_pa`` capped by ``rated_power_w / w``.

    Attributes
    ----------
    name, fuel_name
        Name and registered fuel.
    displacement_m3, stroke_m
        Swept volume [m³] and stroke [m].
    indicated_efficiency_frac
        Willans slope ``e`` (indicated efficiency, fuel -> indicated work) [-].
    friction_coeffs
        ``(k0 [Pa], k1 [Pa·s/m], k2 [Pa·s²/m²])`` of ``p_me0(c_m)``.
    bmep_max_pa
        Full-load brake mean effective pressure [Pa].
    rated_power_w
        Power cap of the WOT curve [W].
    idle_speed_rad_per_s, max_speed_rad_per_s
        Running range [rad/s].
    inertia_kg_m2, mass_kg
        Rotational inertia [kg·m²] and engine + accessories mass [kg].
    """

    name: str
    fuel_name: str
    displacement_m3: float
    stroke_m: float
    indicated_efficiency_frac: float
    friction_coeffs: tuple[float, float, float]
    bmep_max_pa: float
    rated_power_w: float
    idle_speed_rad_per_s: float
    max_speed_rad_per_s: float
    inertia_kg_m2: float
    mass_kg: float

    def __post_init__(self) -> None:
        if not 0 < self.indicated_efficiency_frac < 1:
            raise InputError(located(None, "indicated_efficiency_frac", "must be in (0, 1)"))
        if self.max_speed_rad_per_s < self.rated_speed_rad_per_s * (1 - 1e-12):
            raise InputError(
                located(None, "max_speed_rad_per_s", "must be >= the rated-power speed")
            )

    @property
    def min_speed_rad_per_s(self) -> float:
        """Lowest running speed [rad/s] (the idle speed)."""
        return self.idle_speed_rad_per_s

    @property
    def rated_speed_rad_per_s(self) -> float:
        """Speed [rad/s] where the constant-BMEP line meets the power cap."""
        return self.rated_power_w / self._bmep_torque_n_m

    @property
    def _bmep_torque_n_m(self) -> float:
        return self.bmep_max_pa * self.displacement_m3 / (4.0 * math.pi)

    @property
    def lhv_j_per_kg(self) -> float:
        """Lower heating value of the fuel [J/kg]."""
        return get_fuel(self.fuel_name).lhv_j_per_kg

    def friction_torque_n_m(self, speed_rad_per_s: ArrayLike) -> FloatArray:
        """Friction torque ``p_me0(c_m) V_d / (4 pi)`` [N·m, >= 0]."""
        c_m = self.stroke_m * np.asarray(speed_rad_per_s, dtype=float) / math.pi
        k0, k1, k2 = self.friction_coeffs
        return np.asarray((k0 + c_m * (k1 + k2 * c_m)) * self.displacement_m3 / (4.0 * math.pi))

    def _running(self, speed: FloatArray) -> BoolArray:
        return (speed >= self.min_speed_rad_per_s) & (speed <= self.max_speed_rad_per_s)

    def max_torque_n_m(self, speed_rad_per_s: ArrayLike) -> FloatArray:
        """WOT torque [N·m]: ``min(bmep V_d / 4 pi, P_rated / w)``; 0 outside the range."""
        speed = np.asarray(speed_rad_per_s, dtype=float)
        with np.errstate(divide="ignore"):
            cap = self.rated_power_w / speed
        return np.where(self._running(speed), np.minimum(self._bmep_torque_n_m, cap), 0.0)

    def closed_throttle_torque_n_m(self, speed_rad_per_s: ArrayLike) -> FloatArray:
        """Motoring torque = minus the friction torque [N·m]; 0 outside the range."""
        speed = np.asarray(speed_rad_per_s, dtype=float)
        return np.where(self._running(speed), -self.friction_torque_n_m(speed), 0.0)

    @property
    def max_power_w(self) -> float:
        """Maximum power [W] (the rated power)."""
        return self.rated_power_w

    def fuel_rate_g_per_s(
        self, speed_rad_per_s: ArrayLike, torque_n_m: ArrayLike
    ) -> tuple[FloatArray, BoolArray]:
        """Fuel mass flow [g/s] and feasibility; same conventions as `EngineMap`."""
        speed, torque = np.broadcast_arrays(
            np.asarray(speed_rad_per_s, dtype=float), np.asarray(torque_n_m, dtype=float)
        )
        friction = self.friction_torque_n_m(speed)
        feasible = self._running(speed) & (torque <= self.max_torque_n_m(speed))
        feasible &= torque >= -friction
        fuel_power_w = (np.maximum(torque, 0.0) + friction) * speed / self.indicated_efficiency_frac
        fuel = np.where(torque < 0.0, 0.0, fuel_power_w / self.lhv_j_per_kg * 1e3)
        off = (speed == 0.0) & (torque == 0.0)
        fuel = np.where(feasible, fuel, np.where(off, 0.0, np.nan))
        return fuel, feasible | off

    def bsfc_g_per_kwh(self, speed_rad_per_s: ArrayLike, torque_n_m: ArrayLike) -> FloatArray:
        """Brake-specific fuel consumption [g/kWh]; NaN where infeasible or ``T·w <= 0``."""
        fuel, feasible = self.fuel_rate_g_per_s(speed_rad_per_s, torque_n_m)
        power_w = np.asarray(speed_rad_per_s, dtype=float) * np.asarray(torque_n_m, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            bsfc = fuel * KWH_TO_J / power_w
        return np.where(feasible & (power_w > 0), bsfc, np.nan)

    @property
    def idle_fuel_g_per_s(self) -> float:
        """Fuel rate at idle speed and zero brake torque [g/s]."""
        return float(self.fuel_rate_g_per_s(self.idle_speed_rad_per_s, 0.0)[0])

    @classmethod
    def from_rated_power(
        cls,
        rated_power_w: float,
        *,
        rated_speed_rad_per_s: float = 6000.0 * RPM_TO_RAD_PER_S,
        fuel_name: str = "gasoline_e0",
        bmep_max_pa: float = 1.0e6,
        stroke_m: float = DEFAULT_STROKE_M,
        indicated_efficiency_frac: float = 0.40,
        friction_coeffs: tuple[float, float, float] = BARNES_MOSS_FMEP_COEFFS,
        idle_speed_rad_per_s: float = 800.0 * RPM_TO_RAD_PER_S,
        max_speed_rad_per_s: float | None = None,
        specific_mass_kg_per_w: float = 2.6e-3,
        specific_inertia_kg_m2_per_w: float = 0.1 / 95_077.16,
        name: str | None = None,
    ) -> WillansEngine:
        """Size a Willans engine for a rated power at a rated speed.

        Displacement from the rated point on the constant-BMEP line:
        ``V_d = 4 pi P_rated / (bmep_max w_rated)``.

        Defaults: ``bmep_max = 10 bar`` (Heywood 1988 §2.7: 850-1050 kPa for naturally
        aspirated SI engines); ``e = 0.40`` (assumed, see the docs); Barnes-Moss friction;
        idle 800 rpm (ADVISOR PTC_CONVCVT.m minimum); mass 2.6 kg/kW (OTA 1994 engine 1.8 +
        accessories 0.8 kg/kW, as in ADVISOR); inertia scaled from ADVISOR FC_SI95
        (0.1 kg·m² at 95.08 kW).
        """
        if not rated_power_w > 0:
            raise InputError(located(None, "rated_power_w", "must be greater than 0"))
        displacement = 4.0 * math.pi * rated_power_w / (bmep_max_pa * rated_speed_rad_per_s)
        return cls(
            name=name or f"Willans {rated_power_w / 1e3:.4g} kW",
            fuel_name=fuel_name,
            displacement_m3=displacement,
            stroke_m=stroke_m,
            indicated_efficiency_frac=indicated_efficiency_frac,
            friction_coeffs=friction_coeffs,
            bmep_max_pa=bmep_max_pa,
            rated_power_w=rated_power_w,
            idle_speed_rad_per_s=idle_speed_rad_per_s,
            max_speed_rad_per_s=max_speed_rad_per_s or rated_speed_rad_per_s,
            inertia_kg_m2=specific_inertia_kg_m2_per_w * rated_power_w,
            mass_kg=specific_mass_kg_per_w * rated_power_w,
        )
