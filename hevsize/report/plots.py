"""Design-report figures (matplotlib `Figure` on an Agg canvas, no pyplot global state).

Each ``plot_*`` function writes one PNG and returns its path; `write_plots` writes all of
them for a `DesignOutcome` into a folder. Axes are in engineering units converted through
`hevsize.units`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hevsize import units
from hevsize.components.engine import EngineMap
from hevsize.components.motor import MotorMap
from hevsize.performance import PerformanceReport, tractive_effort_curves
from hevsize.plots.engine import TITLE_Y, draw_engine_map, new_figure, save_png
from hevsize.plots.motor import EfficiencyGrid, draw_motor_map, efficiency_grid
from hevsize.report.tables import MACHINE_POSITIONS
from hevsize.vehicle import Vehicle

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from hevsize.evaluator import CycleResult
    from hevsize.report import DesignOutcome

#: Points of the speed axis of the tractive-effort diagram.
TRACTIVE_EFFORT_POINTS: int = 300
#: Largest marker area of the operating-point scatter [pt²].
MAX_MARKER_AREA_PT2: float = 120.0
#: Bins per axis in which operating points are gathered before the time-weighted scatter.
OPERATING_POINT_BINS: int = 60
#: Speed × torque points of the efficiency grid behind the machine operating points,
#: evaluated once per figure; as fine as the engine panels' grid, and at panel size the
#: fills and lines match those of the 200 × 201 grid of `plot_motor_map` (labels sit elsewhere).
MACHINE_GRID_POINTS: tuple[int, int] = (120, 121)
_N_PER_KN = 1000.0  # N in one kN (SI prefix)


def slug(name: str) -> str:
    """A file-name-safe form of a cycle or machine name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "cycle"


def plot_tractive_effort(vehicle: Vehicle, perf: PerformanceReport, path: Path) -> Path:
    """Maximum wheel force per gear and per machine vs speed, with road loads at 0-30 %."""
    top = max(perf.top_speed.speed_m_per_s, 10.0)
    speed = np.linspace(0.0, 1.15 * top, TRACTIVE_EFFORT_POINTS)
    curves = tractive_effort_curves(vehicle, speed, soc_frac=perf.soc_frac)
    kph = speed / units.KPH_TO_M_PER_S
    fig = new_figure(9.0, 6.0)
    ax = fig.add_subplot()
    for gear, force in enumerate(curves.engine_per_gear_n, start=1):
        shown = force > 0.0
        ax.plot(kph[shown], force[shown] / _N_PER_KN, lw=1.2, label=f"engine, gear {gear}")
    for position, force in curves.machine_n.items():
        force = np.where(force > 0.0, force, np.nan)  # beyond the machine's maximum speed
        ax.plot(
            kph,
            force / _N_PER_KN,
            ls="--",
            lw=1.5,
            label=f"{MACHINE_POSITIONS[position][0]} (peak)",
        )
    ax.plot(
        kph,
        curves.total_n / _N_PER_KN,
        "k-",
        lw=2.5,
        label="all sources (battery + traction limits)",
    )
    for grade, load in curves.road_load_n.items():
        ax.plot(kph, load / _N_PER_KN, color="0.45", lw=1.0, ls=":")
        ax.annotate(
            f"{grade / units.PERCENT_TO_FRAC:.0f} %",
            (kph[-1], load[-1] / _N_PER_KN),
            fontsize=8,
            color="0.3",
            ha="right",
            va="bottom",
        )
    ax.plot([], [], color="0.45", lw=1.0, ls=":", label="road load at 0/10/20/30 % grade")
    top_kph = perf.top_speed.speed_m_per_s / units.KPH_TO_M_PER_S
    ax.axvline(top_kph, color="r", lw=0.8, ls="-.", label=f"top speed {top_kph:.0f} km/h")
    ax.set_xlim(0.0, kph[-1])
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("vehicle speed [km/h]")
    ax.set_ylabel("wheel force [kN]")
    ax.set_title(
        f"{vehicle.name}: tractive effort at {perf.soc_frac / units.PERCENT_TO_FRAC:.0f}"
        " % SOC, test mass",
        y=TITLE_Y,
    )
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    ax.grid(True, lw=0.3, alpha=0.6)
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.1, top=0.93)
    return save_png(fig, path)


def _label_gears(ax: Axes, time_s: np.ndarray, kph: np.ndarray, gear: np.ndarray) -> None:
    """Write the gear number beside the middle of each constant-gear stretch."""
    starts = np.flatnonzero(np.diff(gear, prepend=-1) != 0)
    ends = np.append(starts[1:], gear.size)
    for start, end in zip(starts, ends, strict=True):
        if gear[start] > 0 and end - start > 1:
            mid = (start + end - 1) // 2
            ax.annotate(
                f"gear {gear[start]}",
                (time_s[mid], kph[mid]),
                xytext=(6, -10),
                textcoords="offset points",
                fontsize=8,
                color="0.3",
            )


def plot_acceleration(vehicle: Vehicle, perf: PerformanceReport, path: Path) -> Path:
    """Speed-time curve of the max-effort launch with the 0-100 km/h time and the shifts."""
    run = perf.launch
    kph = run.speed_m_per_s / units.KPH_TO_M_PER_S
    fig = new_figure(8.0, 5.5)
    ax = fig.add_subplot()
    ax.plot(run.time_s, kph, "b-", lw=2.0, label="max-effort launch")
    for k, shift in enumerate(run.shift_speeds_m_per_s):
        ax.axhline(
            shift / units.KPH_TO_M_PER_S,
            color="0.6",
            lw=0.6,
            ls=":",
            label="upshift" if k == 0 else None,
        )
    _label_gears(ax, run.time_s, kph, run.gear)
    t100 = perf.accel_0_100_kph_s
    if math.isfinite(t100):
        ax.plot([t100], [100.0], "ro", label=f"0-100 km/h in {t100:.2f} s")
        ax.axvline(t100, color="r", lw=0.6, ls="--")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vehicle speed [km/h]")
    ax.set_title(
        f"{vehicle.name}: acceleration (level road, test mass, "
        f"{perf.soc_frac / units.PERCENT_TO_FRAC:.0f} % SOC)",
        y=TITLE_Y,
    )
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, lw=0.3, alpha=0.6)
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.1, top=0.93)
    return save_png(fig, path)


def _soc_axes(ax: Axes, name: str, result: CycleResult, vehicle: Vehicle) -> None:
    steps = result.steps
    time = np.asarray(steps["time_s"])
    speed = ax.twinx()
    speed.fill_between(
        time, np.asarray(steps["speed_m_per_s"]) / units.KPH_TO_M_PER_S, color="0.85", lw=0.0
    )
    speed.set_ylabel("speed [km/h]", color="0.4")
    ax.set_zorder(speed.get_zorder() + 1)
    ax.patch.set_visible(False)
    soc_pct = np.asarray(steps["soc_frac"]) / units.PERCENT_TO_FRAC
    ax.plot(time, soc_pct, "b-", lw=1.4, label="SOC")
    pack = vehicle.battery
    if pack is not None:
        for bound in (pack.soc_min_frac, pack.soc_max_frac):
            ax.axhline(bound / units.PERCENT_TO_FRAC, color="r", lw=0.8, ls="--")
    ax.set_ylabel("SOC [%]", color="b")
    ax.set_title(
        f"{name}: ΔSOC {result.delta_soc_frac / units.PERCENT_TO_FRAC:+.2f} %, "
        f"engine on {result.engine_on_frac / units.PERCENT_TO_FRAC:.0f} % of the time",
        fontsize=9,
        y=TITLE_Y,
    )
    ax.grid(True, lw=0.3, alpha=0.6)


def plot_soc(vehicle: Vehicle, cycles: Mapping[str, CycleResult], path: Path) -> Path:
    """SOC over each cycle (one panel per cycle) on the speed trace, with the SOC window."""
    fig = new_figure(9.0, 2.4 * len(cycles) + 0.6)
    axes = fig.subplots(len(cycles), 1, squeeze=False)[:, 0]
    for ax, (name, result) in zip(axes, cycles.items(), strict=True):
        _soc_axes(ax, name, result, vehicle)
    axes[-1].set_xlabel("time [s]")
    axes[0].plot([], [], "r--", lw=0.8, label="SOC window")
    axes[0].legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{vehicle.name}: battery state of charge")
    fig.subplots_adjust(
        left=0.08,
        right=0.92,
        bottom=0.6 / fig.get_figheight(),
        top=1.0 - 0.55 / fig.get_figheight(),
        hspace=0.45,
    )
    return save_png(fig, path)


def time_weighted_points(
    x: np.ndarray, y: np.ndarray, dt_s: np.ndarray, bins: int = OPERATING_POINT_BINS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gather points into a ``bins × bins`` grid: bin-centre x, y and the time in each [s]."""
    if x.size == 0:
        return x, y, dt_s
    time, x_edges, y_edges = np.histogram2d(x, y, bins=bins, weights=dt_s)
    i, j = np.nonzero(time)
    x_mid = 0.5 * (x_edges[:-1] + x_edges[1:])
    y_mid = 0.5 * (y_edges[:-1] + y_edges[1:])
    return x_mid[i], y_mid[j], time[i, j]


def _scatter(ax: Axes, x: np.ndarray, y: np.ndarray, time_s: np.ndarray) -> None:
    if time_s.size == 0:
        ax.text(0.5, 0.5, "not used on this cycle", transform=ax.transAxes, ha="center")
        return
    area = 6.0 + MAX_MARKER_AREA_PT2 * time_s / time_s.max()
    ax.scatter(
        x,
        y,
        s=area,
        c="crimson",
        alpha=0.55,
        edgecolors="k",
        linewidths=0.3,
        label=f"operating points (area ∝ time, max {time_s.max():.0f} s)",
        zorder=5,
    )


def _grid_shape(n: int) -> tuple[int, int]:
    cols = 1 if n == 1 else 2
    return math.ceil(n / cols), cols


def _panels(n: int, width_in: float, height_in: float) -> tuple[Figure, list[Axes]]:
    rows, cols = _grid_shape(n)
    fig = new_figure(width_in * cols, height_in * rows)
    axes = list(fig.subplots(rows, cols, squeeze=False).flat)
    for extra in axes[n:]:
        extra.set_visible(False)
    return fig, axes[:n]


def _adjust_panels(fig: Figure) -> None:
    """Fixed margins for a grid of map panels (tight_layout costs a second per figure)."""
    height = fig.get_figheight()
    fig.subplots_adjust(
        left=0.07,
        right=0.98,
        bottom=0.75 / height,
        top=1.0 - 0.55 / height,
        hspace=0.35,
        wspace=0.18,
    )


def _engine_panel(ax: Axes, engine: EngineMap, name: str, result: CycleResult) -> None:
    steps = result.steps
    on = np.asarray(steps["engine_on"], dtype=bool)
    speed = np.asarray(steps["engine_speed_rad_per_s"])[on]
    torque = np.asarray(steps["engine_torque_n_m"])[on]
    dt = np.asarray(steps["dt_s"])[on]
    draw_engine_map(ax, engine, n_grid=120, legend=False, title=False)
    x, y, time = time_weighted_points(speed / units.RPM_TO_RAD_PER_S, torque, dt)
    _scatter(ax, x, y, time)
    # the closed-throttle half of the map holds no fired point; show only a sliver of it
    ax.set_ylim(
        bottom=min(-0.1 * float(np.max(engine.max_torque_grid_n_m)), float(np.min(y, initial=0.0)))
    )
    fuel_g = float(np.sum(np.asarray(steps["fuel_rate_g_per_s"])[on] * dt))
    work_j = float(np.sum(np.maximum(speed * torque, 0.0) * dt))
    mean = f", mean BSFC {fuel_g / work_j * units.KWH_TO_J:.0f} g/kWh" if work_j > 0 else ""
    ax.set_title(
        f"{name}: engine on {result.engine_on_frac / units.PERCENT_TO_FRAC:.0f} %{mean}",
        fontsize=9,
        y=TITLE_Y,
    )


def plot_engine_points(
    vehicle: Vehicle, cycles: Mapping[str, CycleResult], path: Path
) -> Path | None:
    """Engine operating points on its BSFC map, one panel per cycle (None: no engine)."""
    engine = vehicle.engine
    if not isinstance(engine, EngineMap):
        return None
    fig, axes = _panels(len(cycles), 6.5, 4.8)
    for ax, (name, result) in zip(axes, cycles.items(), strict=True):
        _engine_panel(ax, engine, name, result)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(f"{engine.name}: operating points on the BSFC map [g/kWh]")
    _adjust_panels(fig)
    return save_png(fig, path)


def _machine_panel(
    ax: Axes, motor: MotorMap, grid: EfficiencyGrid, prefix: str, name: str, result: CycleResult
) -> None:
    steps = result.steps
    torque = np.asarray(steps[f"{prefix}_torque_n_m"])
    used = torque != 0.0
    speed = np.asarray(steps[f"{prefix}_speed_rad_per_s"])[used]
    dt = np.asarray(steps["dt_s"])[used]
    draw_motor_map(ax, motor, grid=grid, colorbar=False, legend=False, title=False)
    x, y, time = time_weighted_points(speed / units.RPM_TO_RAD_PER_S, torque[used], dt)
    _scatter(ax, x, y, time)
    power = np.asarray(steps[f"{prefix}_electrical_power_w"])[used]
    drive = float(np.sum(np.maximum(power, 0.0) * dt)) / units.KWH_TO_J
    regen = float(np.sum(np.maximum(-power, 0.0) * dt)) / units.KWH_TO_J
    ax.set_title(
        f"{name}: {drive:.2f} kWh drawn, {regen:.2f} kWh regenerated (electrical)",
        fontsize=9,
        y=TITLE_Y,
    )


def plot_machine_points(
    vehicle: Vehicle, position: str, cycles: Mapping[str, CycleResult], path: Path
) -> Path:
    """Operating points of one machine on its efficiency map, one panel per cycle."""
    motor = vehicle.machines[position]
    label, prefix = MACHINE_POSITIONS[position]
    grid = efficiency_grid(motor, *MACHINE_GRID_POINTS)
    fig, axes = _panels(len(cycles), 6.5, 4.8)
    for ax, (name, result) in zip(axes, cycles.items(), strict=True):
        _machine_panel(ax, motor, grid, prefix, name, result)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle(
        f"{label} ({motor.name}): operating points on the efficiency map "
        "(shaded: efficiency, red: peak and continuous envelopes)"
    )
    _adjust_panels(fig)
    return save_png(fig, path)


def write_plots(outcome: DesignOutcome, folder: Path) -> dict[str, Path]:
    """Write every design figure into `folder`; returns figure key -> file path."""
    folder.mkdir(parents=True, exist_ok=True)
    vehicle, perf = outcome.vehicle, outcome.performance
    written = {
        "tractive_effort": plot_tractive_effort(vehicle, perf, folder / "tractive_effort.png"),
        "acceleration": plot_acceleration(vehicle, perf, folder / "acceleration.png"),
    }
    if not outcome.cycles:
        return written
    if vehicle.battery is not None:
        written["soc"] = plot_soc(vehicle, outcome.cycles, folder / "soc.png")
    engine = plot_engine_points(vehicle, outcome.cycles, folder / "engine_operating_points.png")
    if engine is not None:
        written["engine_points"] = engine
    for position in vehicle.machines:
        written[f"machine_{position}_points"] = plot_machine_points(
            vehicle, position, outcome.cycles, folder / f"machine_{slug(position)}_points.png"
        )
    return written
