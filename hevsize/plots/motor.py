"""Figures of electric machines and battery cells (matplotlib Agg, no pyplot state).

`draw_motor_map` draws on a given `matplotlib.axes.Axes`, so callers (the design report)
can overlay operating points; `plot_motor_map` writes the map alone to a PNG file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hevsize.components.battery import CellModel
from hevsize.components.motor import MotorMap
from hevsize.plots.engine import TITLE_Y, new_figure, save_png
from hevsize.units import KW_TO_W, RPM_TO_RAD_PER_S

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Efficiency contour levels of `plot_motor_map`.
EFFICIENCY_LEVELS_FRAC: tuple[float, ...] = (0.70, 0.75, 0.80, 0.85, 0.88, 0.90, 0.92, 0.94, 0.96)


@dataclass(frozen=True)
class EfficiencyGrid:
    """Efficiency of a machine on a speed × torque grid, the background of its map.

    Attributes
    ----------
    speed_rad_per_s
        Grid speeds [rad/s], shape ``(n_speed,)``.
    torque_n_m
        Grid torques [N·m], shape ``(n_torque,)``, generating limit to motoring limit.
    efficiency_frac
        Efficiency [-], shape ``(n_torque, n_speed)``; NaN outside the peak envelope, at
        zero speed and at zero torque.
    """

    speed_rad_per_s: NDArray[np.float64]
    torque_n_m: NDArray[np.float64]
    efficiency_frac: NDArray[np.float64]


def efficiency_grid(motor: MotorMap, n_speed: int = 200, n_torque: int = 201) -> EfficiencyGrid:
    """Evaluate `motor`'s efficiency on a grid over both quadrants of its envelope."""
    speed = np.linspace(0.0, motor.max_speed_rad_per_s, n_speed)
    torque = np.linspace(
        float(np.min(motor.envelope_gen_torque_n_m)), motor.max_peak_torque_n_m, n_torque
    )
    t, w = np.meshgrid(torque, speed, indexing="ij")
    _, feasible = motor.electrical_power_w(w, t)
    eta = np.where(feasible & (w > 0) & (t != 0), motor.efficiency_frac(w, t), np.nan)
    return EfficiencyGrid(speed, torque, eta)


def draw_motor_map(
    ax: Axes,
    motor: MotorMap,
    *,
    grid: EfficiencyGrid | None = None,
    colorbar: bool = True,
    legend: bool = True,
    title: bool = True,
) -> None:
    """Draw efficiency contours over both quadrants and the peak/continuous envelopes.

    Parameters
    ----------
    ax
        The axes to draw on (x: machine speed [rpm], y: shaft torque [N·m]); points
        outside the peak envelope stay blank.
    motor
        The machine.
    grid
        `motor`'s `efficiency_grid`; evaluated here when None. Figures with one panel per
        cycle evaluate it once and pass it to every panel.
    colorbar, legend, title
        Whether to add a colour bar (beside `ax`), the legend and the title.
    """
    if grid is None:
        grid = efficiency_grid(motor)
    speed, torque, eta = grid.speed_rad_per_s, grid.torque_n_m, grid.efficiency_frac
    rpm = speed / RPM_TO_RAD_PER_S
    filled = ax.contourf(rpm, torque, eta, levels=[*EFFICIENCY_LEVELS_FRAC, 1.0], cmap="viridis")
    lines = ax.contour(rpm, torque, eta, levels=EFFICIENCY_LEVELS_FRAC, colors="k", linewidths=0.5)
    ax.clabel(lines, fmt="%.2f", fontsize=7)
    if colorbar:
        ax.figure.colorbar(
            filled, ax=ax, label="efficiency (mech/elec motoring, elec/mech generating)"
        )
    ax.plot(rpm, motor.max_torque_n_m(speed), "r-", lw=2, label="peak")
    ax.plot(rpm, motor.max_gen_torque_n_m(speed), "r-", lw=2)
    ax.plot(rpm, motor.continuous_torque_n_m(speed), "r--", lw=1.5, label="continuous")
    # the continuous generating limit mirrors the motoring one, capped by the peak
    cont_gen = np.maximum(-motor.continuous_torque_n_m(speed), motor.max_gen_torque_n_m(speed))
    ax.plot(rpm, cont_gen, "r--", lw=1.5)
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("torque [N·m]")
    if title:
        ax.set_title(
            f"{motor.name}: peak {motor.peak_power_w / KW_TO_W:.1f} kW, "
            f"continuous {motor.continuous_power_w / KW_TO_W:.1f} kW",
            y=TITLE_Y,
        )
    if legend:
        ax.legend(loc="upper right")


def plot_motor_map(motor: MotorMap, path: str | os.PathLike[str]) -> Path:
    """Efficiency contours over both quadrants with the peak and continuous envelopes.

    Parameters
    ----------
    motor
        The machine.
    path
        PNG file to write.

    Returns
    -------
    pathlib.Path
        The file written. Axes in rpm and N m; points outside the peak envelope blank.
    """
    fig = new_figure(8.0, 6.0)
    draw_motor_map(fig.add_subplot(), motor)
    return save_png(fig, path)


def plot_cell(cell: CellModel, path: str | os.PathLike[str]) -> Path:
    """Open-circuit voltage and discharge/charge resistance of a cell vs SOC."""
    soc = np.linspace(0.0, 1.0, 201)
    fig = new_figure(7.0, 5.0)
    ax = fig.add_subplot()
    ax.plot(soc, cell.voc_v(soc), "b-", label="OCV")
    ax.plot(cell.soc_frac, cell.ocv_v, "b.", ms=4)
    ax.set_xlabel("SOC [-]")
    ax.set_ylabel("open-circuit voltage [V]", color="b")
    right = ax.twinx()
    right.plot(soc, 1000.0 * cell.resistance_ohm(soc, False), "r-", label="R discharge")
    right.plot(soc, 1000.0 * cell.resistance_ohm(soc, True), "r--", label="R charge")
    right.set_ylabel("resistance [mΩ]", color="r")
    right.legend(loc="upper center")
    ax.set_title(
        f"{cell.name} ({cell.chemistry}), {cell.capacity_ah:g} A·h, {cell.temperature_c:g} °C",
        y=TITLE_Y,
    )
    return save_png(fig, path)
