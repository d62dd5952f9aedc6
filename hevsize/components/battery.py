"""Battery cells and packs: the internal-resistance (R-int) model.

A cell is an open-circuit voltage ``Voc(SOC)`` in series with a resistance ``R(SOC)``
(one value for discharge, one for charge), at one temperature. A pack is ``n_series``
cells in series times ``n_parallel`` strings, so ``Voc_pack = n_s Voc`` and
``R_pack = R n_s / n_p``. For a terminal power ``P`` (+ discharge, − charge)

    P = Voc I − R I²   ⇒   I = (Voc − sqrt(Voc² − 4 R P)) / (2 R)                  (1)

with ``R = R_dis`` for ``P > 0`` and ``R = R_chg`` for ``P < 0``; a discharge power above
``Voc² / (4 R)`` has no real solution. Current is + on discharge. SOC follows coulomb
counting with the coulombic efficiency applied to charge.

References
----------
.. [1] Johnson, V.H. (2002). "Battery performance models in ADVISOR." J. Power Sources
   110(2), 321-329. doi:10.1016/S0378-7753(02)00194-5 (the R-int model, eq. 1).
.. [2] Chen, C.-H., Brosa Planella, F., O'Regan, K., Gastol, D., Widanage, W.D.,
   Kendrick, E. (2020). "Development of experimental techniques for parameterization of
   multi-scale lithium-ion battery models." J. Electrochem. Soc. 167, 080534.
   doi:10.1149/1945-7111/ab9050.
.. [3] Löbberding, H., et al. (2020). "From cell to battery system in BEVs: analysis of
   system packing efficiency and cell types." World Electr. Veh. J. 11(4), 77.
   doi:10.3390/wevj11040077.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from hevsize.components.maps import map_info, read_columns
from hevsize.errors import InputError, located
from hevsize.interp import FloatArray, linear

#: Cell mass / pack mass (cells, modules, housing, BMS, cooling). A representative mid value
#: of the BEV packs surveyed by Löbberding et al. [3] (about 0.5-0.75 for 2010-2019 packs).
DEFAULT_CELL_TO_PACK_MASS_FRAC: float = 0.65

#: Relative tolerance on current and voltage limits, so that a power computed by
#: `BatteryPack.max_discharge_power_w` and passed back is feasible despite round-off.
_LIMIT_RTOL: float = 1e-9

AH_TO_C: float = 3600.0  # 1 A h in coulomb (exact)


def _frozen(values: ArrayLike) -> FloatArray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class CellModel:
    """One cell: OCV and resistance tables vs SOC, capacity and limits (one temperature).

    Parameters
    ----------
    name, chemistry
        Identifier and chemistry text (e.g. ``"NMC811/graphite"``).
    soc_frac
        Strictly increasing SOC breakpoints covering [0, 1].
    ocv_v, r_discharge_ohm, r_charge_ohm
        Open-circuit voltage [V] and discharge/charge resistance [Ω] at the breakpoints.
    capacity_ah
        Capacity [A h] between SOC 0 and 1.
    coulombic_efficiency_frac
        Charge accepted / charge supplied on charge (1 on discharge).
    min_voltage_v, max_voltage_v
        Terminal voltage limits [V].
    max_discharge_current_a, max_charge_current_a
        Current limits [A], positive magnitudes; ``math.inf`` when the source has none.
    mass_kg
        Cell mass [kg].
    nominal_voltage_v
        Nominal voltage [V] used to choose the series count.
    temperature_c
        Temperature of the tables [°C] (a report value; no thermal model).
    source
        One-line provenance.
    """

    name: str
    chemistry: str
    soc_frac: FloatArray
    ocv_v: FloatArray
    r_discharge_ohm: FloatArray
    r_charge_ohm: FloatArray
    capacity_ah: float
    coulombic_efficiency_frac: float
    min_voltage_v: float
    max_voltage_v: float
    max_discharge_current_a: float
    max_charge_current_a: float
    mass_kg: float
    nominal_voltage_v: float
    temperature_c: float = 25.0
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("soc_frac", "ocv_v", "r_discharge_ohm", "r_charge_ohm"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        soc = self.soc_frac
        problems = []
        if soc.ndim != 1 or soc.size < 2 or np.any(np.diff(soc) <= 0):
            problems.append(("soc_frac", "must be strictly increasing with >= 2 points"))
        elif soc[0] > 0.0 or soc[-1] < 1.0:
            problems.append(("soc_frac", "must cover 0 to 1"))
        for name in ("ocv_v", "r_discharge_ohm", "r_charge_ohm"):
            values = getattr(self, name)
            if values.shape != soc.shape or np.any(values <= 0):
                problems.append((name, "must be > 0 with one value per SOC breakpoint"))
        if not 0.0 < self.coulombic_efficiency_frac <= 1.0:
            problems.append(("coulombic_efficiency_frac", "must be in (0, 1]"))
        if not 0.0 <= self.min_voltage_v < self.max_voltage_v:
            problems.append(("min_voltage_v/max_voltage_v", "need 0 <= min < max"))
        positive = (
            "capacity_ah",
            "mass_kg",
            "nominal_voltage_v",
            "max_discharge_current_a",
            "max_charge_current_a",
        )
        problems += [(n, "must be greater than 0") for n in positive if getattr(self, n) <= 0]
        if problems:
            raise InputError(*(located(f"cell {self.name}", w, p) for w, p in problems))

    def voc_v(self, soc_frac: ArrayLike) -> FloatArray:
        """Open-circuit voltage [V], linear in SOC between breakpoints, clamped."""
        return linear(self.soc_frac, self.ocv_v, soc_frac)

    def resistance_ohm(self, soc_frac: ArrayLike, charging: ArrayLike) -> FloatArray:
        """Internal resistance [Ω]: charge table where ``charging`` is true."""
        r_dis = linear(self.soc_frac, self.r_discharge_ohm, soc_frac)
        r_chg = linear(self.soc_frac, self.r_charge_ohm, soc_frac)
        return np.asarray(np.where(charging, r_chg, r_dis), dtype=float)

    def ocv_integral_v(self, soc_frac: ArrayLike) -> FloatArray:
        """``∫_0^soc Voc dSOC`` [V] (exact for the piecewise-linear OCV)."""
        soc = np.clip(np.asarray(soc_frac, dtype=float), 0.0, 1.0)
        cumulative = np.concatenate(
            [[0.0], np.cumsum(np.diff(self.soc_frac) * (self.ocv_v[1:] + self.ocv_v[:-1]) / 2)]
        )
        i = np.clip(
            np.searchsorted(self.soc_frac, soc, side="right") - 1, 0, self.soc_frac.size - 2
        )
        lower = self.soc_frac[i]
        return np.asarray(
            cumulative[i] + (soc - lower) * (self.ocv_v[i] + self.voc_v(soc)) / 2.0, dtype=float
        )

    @cached_property
    def energy_j(self) -> float:
        """Nominal cell energy, capacity x ∫_0^1 Voc dSOC [J]."""
        return self.capacity_ah * AH_TO_C * float(self.ocv_integral_v(1.0))


@dataclass(frozen=True, eq=False)
class BatteryPack:
    """``n_series`` x ``n_parallel`` identical cells with a usable SOC window.

    Parameters
    ----------
    cell
        The cell model.
    n_series, n_parallel
        Cells in series per string, and strings in parallel (each >= 1).
    soc_min_frac, soc_max_frac
        Usable SOC window (the strategy keeps SOC inside it; not enforced here).
    cell_to_pack_mass_frac
        Mass of the cells / mass of the pack, default `DEFAULT_CELL_TO_PACK_MASS_FRAC`.
    """

    cell: CellModel
    n_series: int
    n_parallel: int
    soc_min_frac: float = 0.0
    soc_max_frac: float = 1.0
    cell_to_pack_mass_frac: float = DEFAULT_CELL_TO_PACK_MASS_FRAC

    def __post_init__(self) -> None:
        problems = []
        if self.n_series < 1 or self.n_parallel < 1:
            problems.append(("n_series/n_parallel", "must be at least 1"))
        if not 0.0 <= self.soc_min_frac < self.soc_max_frac <= 1.0:
            problems.append(("soc window", "need 0 <= soc_min_frac < soc_max_frac <= 1"))
        if not 0.0 < self.cell_to_pack_mass_frac <= 1.0:
            problems.append(("cell_to_pack_mass_frac", "must be in (0, 1]"))
        if problems:
            raise InputError(*(located("battery pack", w, p) for w, p in problems))

    # --- derived figures --------------------------------------------------------------
    @property
    def n_cells(self) -> int:
        """Number of cells."""
        return self.n_series * self.n_parallel

    @property
    def nominal_voltage_v(self) -> float:
        """Nominal pack voltage, ``n_s`` x cell nominal voltage [V]."""
        return self.n_series * self.cell.nominal_voltage_v

    @property
    def capacity_ah(self) -> float:
        """Pack capacity, ``n_p`` x cell capacity [A h]."""
        return self.n_parallel * self.cell.capacity_ah

    @property
    def energy_j(self) -> float:
        """Nominal pack energy, cells x capacity x ∫_0^1 Voc dSOC [J]."""
        return self.n_cells * self.cell.energy_j

    @property
    def mid_window_soc_frac(self) -> float:
        """Middle of the usable SOC window [-]: a charge-sustaining hybrid's operating point,
        and the SOC at which power limits are quoted."""
        return 0.5 * (self.soc_min_frac + self.soc_max_frac)

    @cached_property
    def loosest_charge_limit(self) -> tuple[float, float]:
        """(SOC [-], `max_charge_power_w` [W, < 0]) where the window accepts the most
        charge power: the most negative limit over 201 SOCs evenly spaced from
        ``soc_min_frac`` to ``soc_max_frac`` (ends included) and the cell's breakpoints
        inside the window. The current-limited branch rises with ``Voc``, the
        voltage-limited one falls, so the extreme can be inside."""
        lo, hi, nodes = self.soc_min_frac, self.soc_max_frac, self.cell.soc_frac
        soc = np.union1d(np.linspace(lo, hi, 201), nodes[(nodes > lo) & (nodes < hi)])
        limit = self.max_charge_power_w(soc)
        best = int(np.argmin(limit))
        return float(soc[best]), float(limit[best])

    @property
    def usable_energy_j(self) -> float:
        """Open-circuit energy inside the SOC window [J]."""
        return self.open_circuit_energy_j(self.soc_min_frac, self.soc_max_frac)

    def open_circuit_energy_j(self, low_soc_frac: float, high_soc_frac: float) -> float:
        """Open-circuit energy between two SOCs, ``N_cells Q ∫ Voc dSOC`` [J] (negative
        when `high_soc_frac` is the lower)."""
        cell = self.cell
        window = cell.ocv_integral_v(high_soc_frac) - cell.ocv_integral_v(low_soc_frac)
        return self.n_cells * cell.capacity_ah * AH_TO_C * float(window)

    @property
    def mass_kg(self) -> float:
        """Pack mass, cells x cell mass / cell-to-pack mass fraction [kg]."""
        return self.n_cells * self.cell.mass_kg / self.cell_to_pack_mass_frac

    # --- electrical model (vectorised) ------------------------------------------------
    def voc_v(self, soc_frac: ArrayLike) -> FloatArray:
        """Pack open-circuit voltage [V]."""
        return self.n_series * self.cell.voc_v(soc_frac)

    def resistance_ohm(self, soc_frac: ArrayLike, charging: ArrayLike) -> FloatArray:
        """Pack resistance ``R_cell n_s / n_p`` [Ω]; charge table where ``charging``."""
        return self.cell.resistance_ohm(soc_frac, charging) * (self.n_series / self.n_parallel)

    def current_a(
        self, power_w: ArrayLike, soc_frac: ArrayLike
    ) -> tuple[FloatArray, np.ndarray[Any, np.dtype[np.bool_]]]:
        """Pack current for a terminal power, eq. (1), and its feasibility.

        Parameters
        ----------
        power_w
            Terminal power [W], + discharge, − charge.
        soc_frac
            State of charge, broadcast against ``power_w``.

        Returns
        -------
        current_a : numpy.ndarray
            Current [A], + discharge. Computed as ``2P / (Voc + sqrt(Voc² − 4RP))``,
            algebraically equal to eq. (1) and free of cancellation at small ``P``.
            Where ``Voc² < 4RP`` the current at maximum power, ``Voc / (2R)``.
        feasible : numpy.ndarray of bool
            ``Voc² ≥ 4RP`` and the current and terminal-voltage limits hold, i.e.
            ``max_charge_power_w ≤ P ≤ max_discharge_power_w``.
        """
        p, soc = np.broadcast_arrays(
            np.asarray(power_w, dtype=float), np.asarray(soc_frac, dtype=float)
        )
        voc = self.voc_v(soc)
        r = self.resistance_ohm(soc, p < 0.0)
        discriminant = voc**2 - 4.0 * r * p
        real = discriminant >= 0.0
        current = np.where(
            real, 2.0 * p / (voc + np.sqrt(np.maximum(discriminant, 0.0))), voc / (2.0 * r)
        )
        return current, real & self._within_limits(current, voc, r)

    def _within_limits(
        self, current_a: FloatArray, voc_v: FloatArray, r_ohm: FloatArray
    ) -> np.ndarray[Any, np.dtype[np.bool_]]:
        """Current and terminal-voltage limits (with a round-off tolerance)."""
        cell, tol = self.cell, 1.0 + _LIMIT_RTOL
        v_t = voc_v - current_a * r_ohm
        return (
            (current_a <= cell.max_discharge_current_a * self.n_parallel * tol)
            & (-current_a <= cell.max_charge_current_a * self.n_parallel * tol)
            & (v_t >= cell.min_voltage_v * self.n_series / tol)
            & (v_t <= cell.max_voltage_v * self.n_series * tol)
        )

    def max_discharge_power_w(self, soc_frac: ArrayLike) -> FloatArray:
        """Maximum discharge power [W] (positive).

        ``I* = min(I_max, (Voc − V_min)/R, Voc/(2R))`` and ``P = Voc I* − R I*²``:
        the current limit, the minimum terminal voltage and the matched-load bound
        ``Voc²/(4R)``, whichever binds first (P rises with I up to ``Voc/(2R)``).
        """
        voc = self.voc_v(soc_frac)
        r = self.resistance_ohm(soc_frac, False)
        current = self._max_discharge_current_a(voc, r)
        return np.asarray(voc * current - r * current**2, dtype=float)

    def _max_discharge_current_a(self, voc_v: FloatArray, r_ohm: FloatArray) -> FloatArray:
        """``I* = min(I_max, (Voc − V_min)/R, Voc/(2R))``, at least 0 [A]."""
        i_max = self.cell.max_discharge_current_a * self.n_parallel
        v_min = self.cell.min_voltage_v * self.n_series
        return np.asarray(
            np.maximum(
                np.minimum(np.minimum(i_max, (voc_v - v_min) / r_ohm), voc_v / (2 * r_ohm)), 0
            )
        )

    def max_discharge_power_in_window_w(self, soc_frac: ArrayLike, dt_s: ArrayLike) -> FloatArray:
        """`max_discharge_power_w`, and no more than brings the SOC down to ``soc_min_frac``
        over a step of ``dt_s`` [W, >= 0]: the battery management ends discharge at the
        bottom of the usable window (0 at or below it). The mirror of
        `max_charge_power_in_window_w`.

        The window current ``I_w = (SOC - soc_min) Q / dt`` (`soc_step` solved for
        ``SOC' = soc_min``; no coulombic loss on discharge), ``I = min(I*, I_w)`` and the
        terminal power ``Voc I - R_dis I²``, which rises with ``I`` up to ``I*``.
        """
        soc = np.asarray(soc_frac, dtype=float)
        voc = self.voc_v(soc)
        r = self.resistance_ohm(soc, False)
        room = np.maximum(soc - self.soc_min_frac, 0.0)
        window = room * AH_TO_C * self.capacity_ah / np.asarray(dt_s, dtype=float)
        current = np.minimum(self._max_discharge_current_a(voc, r), window)
        return np.asarray(voc * current - r * current**2, dtype=float)

    def max_charge_power_w(self, soc_frac: ArrayLike) -> FloatArray:
        """Maximum charge power [W], returned **negative** (the sign of charge power).

        ``I* = min(I_chg,max, (V_max − Voc)/R_chg)`` and ``P = −(Voc I* + R_chg I*²)``,
        so ``max_charge_power_w(soc) ≤ P ≤ max_discharge_power_w(soc)`` is the feasible
        band.
        """
        voc = self.voc_v(soc_frac)
        r = self.resistance_ohm(soc_frac, True)
        i_max = self.cell.max_charge_current_a * self.n_parallel
        v_max = self.cell.max_voltage_v * self.n_series
        current = np.maximum(np.minimum(i_max, (v_max - voc) / r), 0.0)
        return np.asarray(-(voc * current + r * current**2), dtype=float)

    def max_charge_power_in_window_w(self, soc_frac: ArrayLike, dt_s: ArrayLike) -> FloatArray:
        """`max_charge_power_w`, and no more than brings the SOC to ``soc_max_frac`` over a
        step of ``dt_s`` [W, <= 0]: the battery management ends charging at the top of the
        usable window (0 at or above it).

        The window current ``I_w = (soc_max - SOC) Q / (eta_c dt)`` (`soc_step` solved for
        ``SOC' = soc_max``) at the terminal power ``-(Voc I_w + R_chg I_w²)``.
        """
        soc = np.asarray(soc_frac, dtype=float)
        room = np.maximum(self.soc_max_frac - soc, 0.0)
        current = room * AH_TO_C * self.capacity_ah
        current = current / (self.cell.coulombic_efficiency_frac * np.asarray(dt_s, dtype=float))
        window = -(self.voc_v(soc) * current + self.resistance_ohm(soc, True) * current**2)
        return np.asarray(np.maximum(self.max_charge_power_w(soc), window), dtype=float)

    def terminal_voltage_v(self, current_a: ArrayLike, soc_frac: ArrayLike) -> FloatArray:
        """Terminal voltage ``Voc − I R`` [V] (R by the sign of the current)."""
        i = np.asarray(current_a, dtype=float)
        return np.asarray(self.voc_v(soc_frac) - i * self.resistance_ohm(soc_frac, i < 0), float)

    def loss_w(self, current_a: ArrayLike, soc_frac: ArrayLike) -> FloatArray:
        """Ohmic loss ``I² R`` [W] (R by the sign of the current)."""
        i = np.asarray(current_a, dtype=float)
        return np.asarray(i**2 * self.resistance_ohm(soc_frac, i < 0), dtype=float)

    def soc_step(self, soc_frac: ArrayLike, current_a: ArrayLike, dt_s: ArrayLike) -> FloatArray:
        """SOC after ``dt_s`` at constant current (coulomb counting).

        ``SOC' = SOC − I Δt / (3600 C_pack)`` on discharge and
        ``SOC' = SOC − η_c I Δt / (3600 C_pack)`` on charge (``I < 0``).
        """
        i = np.asarray(current_a, dtype=float)
        charge_c = np.where(i < 0.0, self.cell.coulombic_efficiency_frac * i, i) * np.asarray(
            dt_s, dtype=float
        )
        return np.asarray(
            np.asarray(soc_frac, dtype=float) - charge_c / (AH_TO_C * self.capacity_ah), float
        )


_ENERGY_BASES = ("total", "usable")


def size_pack(
    cell: CellModel,
    energy_j: float,
    nominal_voltage_v: float,
    *,
    soc_min_frac: float = 0.0,
    soc_max_frac: float = 1.0,
    energy_basis: str = "total",
    cell_to_pack_mass_frac: float = DEFAULT_CELL_TO_PACK_MASS_FRAC,
) -> BatteryPack:
    """Smallest pack of ``cell`` with at least the requested voltage and energy.

    Parameters
    ----------
    cell
        Cell model.
    energy_j
        Required energy [J], on the ``energy_basis``.
    nominal_voltage_v
        Required nominal bus voltage [V].
    soc_min_frac, soc_max_frac
        Usable SOC window of the pack.
    energy_basis
        ``"total"`` (nominal energy, SOC 0-1) or ``"usable"`` (inside the window).
    cell_to_pack_mass_frac
        See `BatteryPack`.

    Returns
    -------
    BatteryPack
        ``n_series = ceil(V / V_cell,nom)`` (rounded up so the nominal voltage is at least
        the request) and ``n_parallel = ceil(E / (n_series E_cell))``; the energy actually
        obtained is ``pack.energy_j`` / ``pack.usable_energy_j`` (≥ the request).
    """
    if energy_basis not in _ENERGY_BASES:
        raise InputError(
            located(None, "energy_basis", f"{energy_basis!r}; valid: {', '.join(_ENERGY_BASES)}")
        )
    if energy_j <= 0.0 or nominal_voltage_v <= 0.0:
        raise InputError(located(None, "size_pack", "energy_j and voltage must be > 0"))
    n_series = max(1, math.ceil(nominal_voltage_v / cell.nominal_voltage_v - 1e-9))
    one_string = BatteryPack(cell, n_series, 1, soc_min_frac, soc_max_frac, cell_to_pack_mass_frac)
    string_energy = one_string.energy_j if energy_basis == "total" else one_string.usable_energy_j
    n_parallel = max(1, math.ceil(energy_j / string_energy - 1e-9))
    return BatteryPack(
        cell, n_series, n_parallel, soc_min_frac, soc_max_frac, cell_to_pack_mass_frac
    )


def _limit(value: Any) -> float:
    """A json current limit: ``null`` means none (``math.inf``)."""
    return math.inf if value is None else float(value)


@cache
def load_cell(map_id: str) -> CellModel:
    """Load a shipped cell (``hevsize/maps/batteries/<id>.json`` + ``<id>_cell.csv``).

    The CSV has ``soc_frac, ocv_v, r_discharge_ohm, r_charge_ohm`` per cell; the json
    gives ``chemistry``, ``capacity_ah``, ``coulombic_efficiency_frac``,
    ``min_voltage_v``, ``max_voltage_v``, ``max_discharge_current_a`` and
    ``max_charge_current_a`` (``null`` = no limit), ``mass_kg``, ``nominal_voltage_v``,
    ``temperature_c``.

    >>> round(load_cell("li7").voc_v(1.0).item(), 3)
    3.898
    """
    info = map_info(map_id, kind="battery_cell")
    meta = info.metadata
    table = read_columns(map_id, f"{map_id}_cell.csv", "battery_cell")
    return CellModel(
        name=map_id,
        chemistry=str(meta["chemistry"]),
        soc_frac=table["soc_frac"],
        ocv_v=table["ocv_v"],
        r_discharge_ohm=table["r_discharge_ohm"],
        r_charge_ohm=table["r_charge_ohm"],
        capacity_ah=float(meta["capacity_ah"]),
        coulombic_efficiency_frac=float(meta["coulombic_efficiency_frac"]),
        min_voltage_v=float(meta["min_voltage_v"]),
        max_voltage_v=float(meta["max_voltage_v"]),
        max_discharge_current_a=_limit(meta["max_discharge_current_a"]),
        max_charge_current_a=_limit(meta["max_charge_current_a"]),
        mass_kg=float(meta["mass_kg"]),
        nominal_voltage_v=float(meta["nominal_voltage_v"]),
        temperature_c=float(meta["temperature_c"]),
        source=info.source,
    )
