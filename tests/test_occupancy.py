"""Controller.decide reads occupancy grids of every integer dtype and layout alike."""

from __future__ import annotations

import numpy as np
import pytest

import discoverage as dc

REGION = [[0.0, 0.0], [8.0, 0.5], [9.0, 6.0], [1.0, 7.5]]
POSITIONS = [[2.0, 2.0], [6.0, 3.0]]


def occupancy(unknown: int = -1) -> np.ndarray:
    """A 20 x 24 grid (resolution 0.4): a free patch, a wall, the rest unknown."""
    occ = np.full((20, 24), unknown, dtype=np.int64)
    occ[2:9, 2:12] = 10
    occ[3:6, 14:17] = 0
    occ[10, 4:9] = 100
    occ[12, 3:7] = 50  # uncertain: unknown
    return occ


def decide(grid: np.ndarray) -> dc.ControlDecision:
    # Convex cells: robot 1 stands in an unknown cell, which geodesic cells (the default on
    # this grid with its wall) refuse; reading the grid is the same for both.
    ctrl = dc.Controller(REGION, partition="convex")
    return ctrl.decide(grid, (0.0, 0.0), 0.4, POSITIONS, [0.0, 0.5])


def assert_same(a: dc.ControlDecision, b: dc.ControlDecision) -> None:
    np.testing.assert_array_equal(a.frontier, b.frontier)
    np.testing.assert_array_equal(a.frontier_owners, b.frontier_owners)
    np.testing.assert_array_equal(a.headings, b.headings)
    np.testing.assert_array_equal(a.next_positions, b.next_positions)


@pytest.mark.parametrize("dtype", ["int8", "int16", "int32", "int64"])
def test_every_signed_dtype_decides_as_int8(dtype: str) -> None:
    reference = decide(occupancy().astype(np.int8))
    assert len(reference.frontier) > 0
    assert_same(decide(occupancy().astype(dtype)), reference)


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "uint32", "uint64"])
def test_unsigned_dtypes_decide_as_signed_ones(dtype: str) -> None:
    # Unsigned grids cannot hold -1; 50 (between the thresholds) is unknown too.
    assert_same(decide(occupancy(50).astype(dtype)), decide(occupancy(-1).astype(np.int8)))


@pytest.mark.parametrize(
    "layout",
    [
        pytest.param(lambda a: np.flipud(np.flipud(a).copy()), id="negative-row-stride"),
        pytest.param(lambda a: np.asfortranarray(a), id="fortran-order"),
        pytest.param(lambda a: np.repeat(a, 3, axis=1)[:, ::3], id="column-step"),
        pytest.param(lambda a: np.repeat(a, 2, axis=0)[::2], id="row-step"),
        pytest.param(lambda a: a.astype(">i2"), id="big-endian"),
        pytest.param(lambda a: a.tolist(), id="nested-list"),
    ],
)
def test_any_layout_decides_as_a_c_ordered_array(layout: object) -> None:
    grid = occupancy().astype(np.int8)
    assert callable(layout)
    assert_same(decide(layout(grid)), decide(grid))


def test_a_read_only_grid_is_read_and_left_unchanged() -> None:
    grid = occupancy().astype(np.int8)
    before = grid.copy()
    grid.flags.writeable = False
    assert_same(decide(grid), decide(before))
    np.testing.assert_array_equal(grid, before)


def test_a_bad_value_in_the_region_names_its_row_and_column() -> None:
    grid = occupancy().astype(np.int16)
    grid[7, 5] = 101
    grid[9, 3] = -5
    with pytest.raises(dc.ParameterError, match=r"value 101 at row 7, column 5") as e:
        decide(grid)
    assert e.value.parameter == "occupancy"


def test_a_huge_unsigned_value_is_reported_as_it_is() -> None:
    grid = occupancy(50).astype(np.uint64)
    grid[4, 4] = 2**64 - 1
    with pytest.raises(dc.ParameterError, match=r"value 18446744073709551615 at row 4, column 4"):
        decide(grid)


def test_values_outside_the_region_are_not_checked() -> None:
    # Cell (row 19, column 0) has its centre at (0.2, 7.8), outside the region.
    grid = occupancy().astype(np.int16)
    grid[19, 0] = 555
    assert_same(decide(grid), decide(occupancy().astype(np.int16)))


@pytest.mark.parametrize("dtype", ["bool", "float32", "complex128", "U1"])
def test_non_integer_grids_are_rejected(dtype: str) -> None:
    with pytest.raises(dc.ParameterError, match="integer array") as e:
        decide(np.zeros((20, 24), dtype=dtype))
    assert e.value.parameter == "occupancy"


@pytest.mark.parametrize(
    ("free", "occupied", "parameter"),
    [
        (-1, 65, "free_threshold"),
        (101, 102, "free_threshold"),
        (40, 40, "occupied_threshold"),
        (40, 101, "occupied_threshold"),
    ],
)
def test_thresholds_out_of_order_are_rejected(free: int, occupied: int, parameter: str) -> None:
    with pytest.raises(dc.ParameterError) as e:
        dc.Controller(REGION, free_threshold=free, occupied_threshold=occupied)
    assert e.value.parameter == parameter
