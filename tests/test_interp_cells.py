"""The table cell search of `hevsize.interp.cell_index` against a binary search."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hevsize.interp import _CellTable, bilinear, cell_index, linear


def _grid(nodes: list[float]) -> np.ndarray:
    grid = np.unique(np.asarray(nodes, dtype=float))
    grid.setflags(write=False)
    return grid


@settings(max_examples=200, deadline=None)
@given(
    nodes=st.lists(
        st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False), min_size=2, max_size=40
    ),
    queries=st.lists(st.floats(-2e3, 2e3, allow_nan=False), min_size=1, max_size=50),
)
def test_cell_index_equals_binary_search(nodes: list[float], queries: list[float]) -> None:
    """Same cell as ``clip(searchsorted(grid, x, "right") - 1, 0, n - 2)``, also at the
    nodes, one ulp either side of them and at +-inf (the table is a shortcut, not a model)."""
    grid = _grid(nodes)
    if grid.size < 2 or np.min(np.diff(grid)) < 1e-6:
        return
    x = np.concatenate(
        (
            queries,
            grid,
            np.nextafter(grid, np.inf),
            np.nextafter(grid, -np.inf),
            [np.inf, -np.inf],
        )
    )
    expected = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    if (grid[-1] - grid[0]) * 3.0 / np.min(np.diff(grid)) < 1e6:
        # The table itself, also where `cell_index` would fall back on the binary search.
        np.testing.assert_array_equal(_CellTable(grid).index(x), expected)
    index, frac = cell_index(grid, x)
    np.testing.assert_array_equal(index, expected)
    assert np.all((frac >= 0.0) & (frac <= 1.0))


def test_writeable_grid_uses_binary_search_and_agrees() -> None:
    """A writeable grid is not cached (it could change); both paths give the same cells."""
    grid = np.array([0.0, 1.0, 2.5, 7.0])
    frozen = grid.copy()
    frozen.setflags(write=False)
    x = np.linspace(-1.0, 8.0, 101)
    np.testing.assert_array_equal(cell_index(grid, x)[0], cell_index(frozen, x)[0])


def test_nan_query_gives_nan() -> None:
    """A NaN query interpolates to NaN whichever cell it is put in."""
    grid = _grid([0.0, 1.0, 2.0])
    table = np.arange(9.0).reshape(3, 3)
    assert np.isnan(bilinear(grid, grid, table, np.array([np.nan]), np.array([0.5]))[0])


def test_linear_on_broadcast_argument_is_writeable_and_equal() -> None:
    """`linear` of a broadcast view looks up each distinct value once; same numbers."""
    grid = _grid([0.0, 1.0, 3.0])
    values = np.array([0.0, 2.0, 3.0])
    column = np.array([[0.5], [2.0]])
    view = np.broadcast_to(column, (2, 4))
    out = linear(grid, values, view)
    np.testing.assert_array_equal(out, np.interp(np.array(view), grid, values))
    assert out.flags.writeable


def test_cell_index_on_grids_with_inexact_spacing() -> None:
    """Grids whose spacing is not a binary fraction (0.1, 1/7 steps) put queries one ulp
    below a node into the next bin by rounding: the downward correction is exercised."""
    rng = np.random.default_rng(0)
    for step in (0.1, 0.3, 1.0 / 7.0, 2.5):
        for _ in range(50):
            grid = _grid(list(np.cumsum(rng.integers(1, 5, rng.integers(2, 30))) * step))
            if grid.size < 2:
                continue
            x = np.concatenate((grid, np.nextafter(grid, -np.inf), np.nextafter(grid, np.inf)))
            expected = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
            np.testing.assert_array_equal(_CellTable(grid).index(x), expected)
