"""BSFC map figure of an engine (boundary layer: matplotlib, Agg backend, no pyplot).

`draw_engine_map` draws on a given `matplotlib.axes.Axes`, so callers (the design report)
can overlay operating points; `plot_engine_map` writes the map alone to a PNG file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hevsize.errors import InputError, located
from hevsize.units import KW_TO_W, RPM_TO_RAD_PER_S

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: BSFC contour levels [g/kWh] an engine engineer expects to read off a map.
BSFC_LEVELS_G_PER_KWH: tuple[float, ...] = (
    210,
    220,
    230,
    240,
    250,
    260,
    280,
    300,
    325,
    350,
    400,
    450,
    500,
)
#: zlib level of the PNG files: level 1 encodes a map figure in about two thirds of the
#: time of the default 6, for files about 10 % larger (same pixels: PNG is lossless).
PNG_COMPRESS_LEVEL: int = 1
#: Title height [axes fraction]. Given explicitly, so matplotlib does not measure every tick
#: label at draw time to lift the title over top ticks, which no figure here has.
TITLE_Y: float = 1.0


class _Engine(Protocol):
    @property
    def name(self) -> str: ...

    @property
    def min_speed_rad_per_s(self) -> float: ...
    @property
    def max_speed_rad_per_s(self) -> float: ...
    @property
    def max_power_w(self) -> float: ...
    def max_torque_n_m(self, speed_rad_per_s: ArrayLike) -> NDArray[np.float64]: ...
    def closed_throttle_torque_n_m(self, speed_rad_per_s: ArrayLike) -> NDArray[np.float64]: ...
    def bsfc_g_per_kwh(
        self, speed_rad_per_s: ArrayLike, torque_n_m: ArrayLike
    ) -> NDArray[np.float64]: ...


def new_figure(width_in: float, height_in: float, *, dpi: int = 120) -> Figure:
    """A `Figure` bound to an Agg canvas (no pyplot global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write `fig` as PNG to a temporary name beside `path`, then rename it into place."""
    target = Path(path)
    if not target.parent.is_dir():
        raise InputError(located(str(target), None, "its folder does not exist"))
    if target.is_dir():
        raise InputError(located(str(target), None, "is a folder; give a .png file name"))
    if target.suffix.lower() != ".png":
        raise InputError(located(str(target), None, "the plot is a PNG: give a .png file name"))
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, format="png", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
        os.replace(tmp, target)
    except OSError as error:
        raise InputError(located(str(target), None, f"cannot write: {error.strerror}")) from None
    finally:
        # Only what was written: unlinking on a read-only file system fails even for a
        # file that is not there.
        if tmp.exists():
            tmp.unlink()
    return target


def draw_engine_map(
    ax: Axes, engine: _Engine, *, n_grid: int = 200, legend: bool = True, title: bool = True
) -> None:
    """Draw BSFC contours, WOT and closed-throttle curves and power hyperbolas on `ax`.

    Parameters
    ----------
    ax
        The axes to draw on (x: engine speed [rpm], y: brake torque [N·m]).
    engine
        An `EngineMap` or `WillansEngine`.
    n_grid
        Points per axis of the evaluation grid.
    legend, title
        Whether to add the legend and the title.
    """
    speed = np.linspace(engine.min_speed_rad_per_s, engine.max_speed_rad_per_s, n_grid)
    wot = engine.max_torque_n_m(speed)
    ct = engine.closed_throttle_torque_n_m(speed)
    torque = np.linspace(0.0, float(wot.max()) * 1.05, n_grid)
    w, t = np.meshgrid(speed, torque, indexing="xy")
    bsfc = engine.bsfc_g_per_kwh(w, t)
    rpm, rpm_grid = speed / RPM_TO_RAD_PER_S, w / RPM_TO_RAD_PER_S

    finite = bsfc[np.isfinite(bsfc)]
    levels = [lv for lv in BSFC_LEVELS_G_PER_KWH if finite.size and lv >= finite.min()]
    contours = ax.contour(rpm_grid, t, bsfc, levels=levels, cmap="viridis_r", linewidths=1.0)
    ax.clabel(contours, fmt="%.0f", fontsize=7)
    ax.plot(rpm, wot, "k-", lw=2.0, label="WOT (max torque)")
    ax.plot(rpm, ct, "k--", lw=1.2, label="closed throttle")
    for power_kw in np.linspace(0.2, 1.0, 5) * engine.max_power_w / KW_TO_W:
        hyperbola = power_kw * KW_TO_W / speed
        shown = hyperbola <= wot
        ax.plot(rpm[shown], hyperbola[shown], color="0.6", lw=0.6, ls=":")
        if shown.any():
            k = int(np.flatnonzero(shown)[-1])
            ax.annotate(f"{power_kw:.0f} kW", (rpm[k], hyperbola[k]), fontsize=6, color="0.4")
    i = int(np.nanargmin(bsfc))
    ax.plot(rpm_grid.flat[i], t.flat[i], "r*", ms=12, label=f"min BSFC {bsfc.flat[i]:.0f} g/kWh")
    ax.axhline(0.0, color="0.3", lw=0.5)
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("torque [N·m]")
    if title:
        ax.set_title(
            f"{engine.name} — {engine.max_power_w / KW_TO_W:.1f} kW; BSFC [g/kWh]", y=TITLE_Y
        )
    if legend:
        ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, lw=0.3, alpha=0.5)


def plot_engine_map(engine: _Engine, path: str | Path, *, n_grid: int = 200) -> Path:
    """Write a BSFC contour map with WOT and closed-throttle curves to a PNG file.

    Parameters
    ----------
    engine
        An `EngineMap` or `WillansEngine`.
    path
        Output file (PNG). Written to a temporary name, then renamed.
    n_grid
        Points per axis of the evaluation grid.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    fig = new_figure(8.0, 5.5)
    draw_engine_map(fig.add_subplot(1, 1, 1), engine, n_grid=n_grid)
    fig.tight_layout()
    return save_png(fig, path)
