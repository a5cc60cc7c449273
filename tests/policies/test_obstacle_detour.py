"""The robot's repair point: the batched side search equals the reference's step-by-step loop."""

from __future__ import annotations

import numpy as np
import pytest

from sa_qd_assist.policies import obstacle_detour as od


def _repair_point_stepwise(robot, point, target, c, radius, padding=od.PADDING):
    """The reference's loop (HuberAssistancePolicyObstacle.repair_point), one step at a time."""
    r = radius if od._dist(robot, c) < radius + padding else radius + padding
    sides = []
    for sign in (1.0, -1.0):
        q = point
        for _ in range(od._ROBOT_MAX_STEPS):
            q = od._shift(q, sign * od.STEP)
            if not od._blocked(robot, q, c, r):
                break
        q = od._shift(q, sign * od.ROBOT_EXTRA_STEP)
        sides.append((od._dist(robot, q) + od._dist(q, target), q))
    return sides[0][1] if sides[0][0] <= sides[1][0] else sides[1][1]


def _cases(n: int, seed: int):
    """End effectors round the sphere (beside it, where one side never clears, and inside the
    padding), targets behind it, crossing points as detour_target finds them."""
    rng = np.random.default_rng(seed)
    c, radius = (0.0, 0.0, 0.0), 0.07
    out = []
    while len(out) < n:
        robot = tuple(float(v) for v in (rng.uniform(-0.25, 0.25), rng.uniform(-0.25, 0.25), rng.uniform(-0.03, 0.03)))
        target = tuple(float(v) for v in (rng.uniform(-0.15, 0.15), rng.uniform(-0.3, 0.3), rng.uniform(-0.03, 0.03)))
        hits = od.segment_hits(robot, target, c, radius + od.PADDING)
        if hits:
            out.append((robot, hits[-1], target, c, radius))
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_repair_point_equals_the_stepwise_loop_to_the_bit(seed):
    cases = _cases(1500, seed)
    long_searches = 0
    for robot, point, target, c, radius in cases:
        fast = od.repair_point(robot, point, target, c, radius)
        slow = _repair_point_stepwise(robot, point, target, c, radius)
        assert [v.hex() for v in fast] == [v.hex() for v in slow], (robot, point, target)
        # how many of the cases took the batched path on some side (beyond the scalar steps)
        r = radius if od._dist(robot, c) < radius + od.PADDING else radius + od.PADDING
        long_searches += any(od._blocked(robot, od._shift(point, s * od.STEP * od._SCALAR_STEPS), c, r)
                             for s in (1.0, -1.0))
    assert long_searches > 100  # the batched path is exercised, not only the scalar steps


def test_a_side_facing_the_sphere_runs_all_steps():
    """End effector and target in line along the lateral axis through the sphere: no lateral
    shift clears, so the point ends 1000 steps away (3 cm more in repair_point), as in the
    reference."""
    c, radius = (0.0, 0.0, 0.0), 0.07
    robot = (0.0, 0.2, 0.0)
    target = (0.0, -0.2, 0.0)
    point = od.segment_hits(robot, target, c, radius + od.PADDING)[-1]
    q = od.repair_point(robot, point, target, c, radius)
    assert q == _repair_point_stepwise(robot, point, target, c, radius)
    far = od._clear_side(robot, point, -od.STEP, c, radius + od.PADDING)
    assert far[1] == pytest.approx(point[1] - od._ROBOT_MAX_STEPS * od.STEP, abs=1e-9)
