"""The coverage ceiling: reachable cells from the parameter box alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sa_qd_master.search.reachable_cells import axis_extent, reachable_cells, reachable_share
from sa_qd_master.search.spaces import make_space


def test_extents_are_the_analytic_ones():
    space = make_space("distance-variation", goals=2)
    lo, hi = axis_extent(space, 0)
    assert lo == pytest.approx(0.0, abs=1e-9) and hi == pytest.approx(math.hypot(0.25, 0.2), abs=1e-9)
    lo, hi = axis_extent(space, 1)
    assert lo == pytest.approx(0.0, abs=1e-6) and hi == pytest.approx(0.05 * math.sqrt(5), abs=1e-9)


def test_wider_ranges_leave_unreachable_bins():
    # goal distance up to 0.5 m in 10 bins: at most 0.320 m -> bins 0..6; variation up to
    # 0.2 m in 4 bins: at most 0.1118 m -> bins 0..2.
    space = make_space("distance-variation", goals=2, ranges={"goal_distance": (0.0, 0.5),
                                                              "human_variation": (0.0, 0.2)},
                       bins={"goal_distance": 10, "human_variation": 4})
    mask = reachable_cells(space).reshape(10, 4)
    expected = np.zeros((10, 4), dtype=bool)
    expected[:7, :3] = True
    assert np.array_equal(mask, expected)
    assert reachable_share(space) == pytest.approx(21 / 40)


def test_spaces_with_an_episode_measure_have_no_ceiling():
    assert reachable_cells(make_space("distance-rationality", goals=2)) is None
    assert reachable_cells(make_space("obstacle")) is None
