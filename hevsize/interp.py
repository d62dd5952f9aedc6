"""Fast vectorised interpolation on rectilinear grids (the hot path of every map look-up).

`scipy.interpolate.RegularGridInterpolator` does the same bilinear interpolation, with more
generality and per-call overhead (argument checking, object construction). The cycle
evaluator calls a map look-up on ~10^5-10^6 candidate points per design and per cycle, so
this module keeps one small, exactly equivalent kernel: index by `numpy.searchsorted`,
then the bilinear weights. The test suite checks it against `RegularGridInterpolator`.

Points outside the grid are clamped to its edge; callers that must not extrapolate
(engine and machine maps) compute and return their own feasibility mask.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


#: Largest look-up table of `_CellTable` [entries]; finer grids use `numpy.searchsorted`.
_MAX_TABLE_SIZE = 4096
#: Grids whose cell tables are kept (read-only grids only), by identity.
_TABLES: dict[int, tuple[FloatArray, _CellTable]] = {}


class _CellTable:
    """Cell search on a uniform sub-grid: the same cells as a binary search, cheaper.

    The range of the grid is cut into ``M`` equal bins of width ``h`` at most a third of
    the smallest grid spacing, so two adjacent bins hold at most one node. ``lower[m]`` is
    the node index found by a binary search at the left edge of bin ``m``; a query in bin
    ``m`` (rounding may put it one bin off) lies in that cell or a neighbour, which one
    comparison with each bounding node decides. The result equals
    ``clip(searchsorted(grid, x, "right") - 1, 0, n - 2)`` for every non-NaN ``x``.
    """

    def __init__(self, grid: FloatArray) -> None:
        spacing = float(np.min(np.diff(grid)))
        self.origin = float(grid[0])
        self.inverse_width = 3.0 / spacing
        bins = int(np.ceil((float(grid[-1]) - self.origin) * self.inverse_width)) + 1
        edges = self.origin + np.arange(bins) / self.inverse_width
        padded = np.concatenate(([-np.inf], grid, [np.inf]))
        self.lower = np.searchsorted(grid, edges, side="right") - 1
        self.below = padded[self.lower + 1]
        self.above = padded[self.lower + 2]
        self.last_bin = float(bins - 1)
        self.last_cell = grid.size - 2
        self.width = np.diff(grid)

    def index(self, x: FloatArray) -> NDArray[np.intp]:
        """Lower cell index of every `x`, clamped to ``0 .. n - 2`` (NaN: some cell)."""
        z = (x - self.origin) * self.inverse_width
        np.fmax(z, 0.0, out=z)
        np.fmin(z, self.last_bin, out=z)
        m = z.astype(np.intp)
        index = self.lower.take(m)
        index += x >= self.above.take(m)
        index -= x < self.below.take(m)
        # The ufuncs, not np.clip: the same result with less overhead per call.
        np.maximum(index, 0, out=index)
        np.minimum(index, self.last_cell, out=index)
        return index


def _cell_table(grid: FloatArray) -> _CellTable | None:
    """The cached `_CellTable` of a read-only grid (None: use a binary search)."""
    entry = _TABLES.get(id(grid))
    if entry is not None and entry[0] is grid:
        return entry[1]
    if grid.flags.writeable or grid.size < 2:
        return None
    spacing = float(np.min(np.diff(grid)))
    if not spacing > 0.0 or (float(grid[-1]) - float(grid[0])) * 3.0 / spacing > _MAX_TABLE_SIZE:
        return None
    if len(_TABLES) > 1024:
        _TABLES.clear()
    table = _CellTable(grid)
    _TABLES[id(grid)] = (grid, table)
    return table


def cell_index(grid: FloatArray, x: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
    """Return the lower cell index and the fractional position in it, clamped to the grid.

    The index is that of a binary search (`numpy.searchsorted`), found through a cached
    `_CellTable` for read-only grids of moderate resolution (every map grid).
    """
    x = np.asarray(x, dtype=float)
    table = _cell_table(grid)
    if table is None or x.ndim == 0:
        index = np.searchsorted(grid, x, side="right")
        index -= 1
        np.clip(index, 0, grid.size - 2, out=index)
        width = np.diff(grid)
    else:
        index, width = table.index(x), table.width
    frac = x - grid.take(index)
    frac /= width.take(index)
    # Clamped to [0, 1] by the ufuncs (NaN stays NaN, as with np.clip).
    np.maximum(frac, 0.0, out=frac)
    np.minimum(frac, 1.0, out=frac)
    return index, frac


def bilinear(
    x_grid: FloatArray, y_grid: FloatArray, values: FloatArray, x: ArrayLike, y: ArrayLike
) -> FloatArray:
    """Bilinear interpolation of a table ``values[i, j] = f(x_grid[i], y_grid[j])``.

    Parameters
    ----------
    x_grid, y_grid
        Strictly increasing breakpoints, each of length >= 2.
    values
        Table of shape ``(x_grid.size, y_grid.size)``.
    x, y
        Query points, broadcast against each other; any shape.

    Returns
    -------
    numpy.ndarray
        Interpolated values, shape of ``broadcast(x, y)``; queries outside the grid take
        the value at the nearest edge (clamped, never extrapolated).

    Notes
    -----
    On the cell ``[x_i, x_{i+1}] x [y_j, y_{j+1}]`` with fractions ``u, w`` in [0, 1]:
    ``f = (1-u)(1-w) f_ij + u(1-w) f_{i+1,j} + (1-u) w f_{i,j+1} + u w f_{i+1,j+1}``
    (Press et al., *Numerical Recipes*, 3rd ed., 2007, eq. 3.6.5), evaluated as two
    linear interpolations in ``y`` followed by one in ``x``, each in the ``(1-t) a + t b``
    form that is exact at the nodes. The four corner values are
    gathered from the flattened table with one index array (``take`` is several times
    faster than two-dimensional fancy indexing). Broadcasting arguments are not expanded
    before the cell search (`_compact`).
    """
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    shape = np.broadcast_shapes(xa.shape, ya.shape)
    # The cell search runs on each argument's own (un-broadcast) shape: a speed shared by
    # all candidates of a step is searched once. Everything is elementwise, so the result
    # is the same bit for bit as on the broadcast arrays.
    out = bilinear_in_cells(
        values,
        cell_index(x_grid, np.atleast_1d(_compact(xa))),
        cell_index(y_grid, np.atleast_1d(_compact(ya))),
    )
    if out.shape == shape:
        return out
    if out.size == int(np.prod(shape)):
        return out.reshape(shape)
    return np.array(np.broadcast_to(out, shape))


def bilinear_in_cells(
    values: FloatArray,
    x_cell: tuple[NDArray[np.intp], FloatArray],
    y_cell: tuple[NDArray[np.intp], FloatArray],
) -> FloatArray:
    """`bilinear` from the cells of its arguments (`cell_index`), broadcast together.

    For callers that search one argument's cells once and gather them for many queries
    (elementwise the same expressions as `bilinear`, so the same bits).
    """
    (i, u), (j, w) = x_cell, y_cell
    flat = np.ascontiguousarray(values, dtype=float).ravel()
    n_y = values.shape[1]
    k = i * n_y + j
    f00 = flat.take(k)
    f01 = flat.take(k + 1)
    k += n_y
    f10 = flat.take(k)
    f11 = flat.take(k + 1)
    # The (1 - t) a + t b form is exact at both ends (t = 0 or 1), so nodes reproduce the
    # table bit for bit.
    w_low = 1.0 - w
    low = w_low * f00 + w * f01
    high = w_low * f10 + w * f11
    return np.asarray((1.0 - u) * low + u * high)


def _compact(a: FloatArray) -> FloatArray:
    """The smallest array broadcasting to `a`: axes of stride 0 (broadcast views) taken once."""
    if a.ndim == 0 or 0 not in a.strides:
        return a
    index = tuple(
        slice(0, 1) if stride == 0 and n > 1 else slice(None)
        for stride, n in zip(a.strides, a.shape, strict=True)
    )
    return a[index]


def linear(x_grid: FloatArray, values: FloatArray, x: ArrayLike) -> FloatArray:
    """Piecewise-linear interpolation of ``values = f(x_grid)``, clamped at the ends.

    A thin wrapper over `numpy.interp` so that 1-D and 2-D look-ups read alike; like
    `bilinear`, it looks up a broadcast argument once per distinct element.
    """
    xa = np.asarray(x, dtype=float)
    compact = _compact(xa)
    out = np.asarray(np.interp(compact, x_grid, values), dtype=float)
    # A broadcast argument is interpolated once per distinct element (same values).
    return out if compact is xa else np.array(np.broadcast_to(out, xa.shape))
