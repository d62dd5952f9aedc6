"""Figure helpers: the shared efficiency grid of a machine map, lossless PNG writing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hevsize.components.motor import load_motor
from hevsize.plots.engine import new_figure, save_png
from hevsize.plots.motor import draw_motor_map, efficiency_grid
from hevsize.units import RPM_TO_RAD_PER_S


def test_efficiency_grid_is_blank_outside_the_peak_envelope() -> None:
    motor = load_motor("prius_jpn")
    grid = efficiency_grid(motor, 40, 41)
    assert grid.efficiency_frac.shape == (41, 40)
    t, w = np.meshgrid(grid.torque_n_m, grid.speed_rad_per_s, indexing="ij")
    _, feasible = motor.electrical_power_w(w, t)
    shown = np.isfinite(grid.efficiency_frac)
    assert not np.any(shown & ~feasible)
    assert not np.any(shown[:, 0])  # zero speed: no efficiency
    inside = shown & (w > 0.0)
    assert np.all((grid.efficiency_frac[inside] >= 0.0) & (grid.efficiency_frac[inside] < 1.0))


def test_a_passed_grid_draws_the_map_it_describes() -> None:
    motor = load_motor("prius_jpn")
    grid = efficiency_grid(motor, 60, 61)
    ax = new_figure(6.0, 4.0).add_subplot()
    draw_motor_map(ax, motor, grid=grid, colorbar=False, legend=False, title=False)
    x_min, x_max = ax.get_xlim()
    assert x_max == pytest.approx(motor.max_speed_rad_per_s / RPM_TO_RAD_PER_S)
    assert x_min == 0.0


def test_save_png_is_lossless(tmp_path: Path) -> None:
    from PIL import Image

    fig = new_figure(3.0, 2.0)
    fig.add_subplot().plot([0.0, 1.0], [1.0, 0.0], "r-")
    fig.canvas.draw()
    drawn = np.asarray(fig.canvas.buffer_rgba()).copy()
    path = save_png(fig, tmp_path / "line.png")
    with Image.open(path) as image:
        assert np.array_equal(np.asarray(image.convert("RGBA")), drawn)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["line.png"]  # no temporary left
