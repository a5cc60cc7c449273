"""Tests for sa_qd_assist.policies.obstacle_path."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from sa_qd_assist.policies.obstacle_path import (
    DEFAULT_MARGIN,
    next_direction,
    points_along_path,
    shortest_path,
    shortest_path_length,
)

C0 = np.zeros(3)


def _polyline_length(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def _densify(p: np.ndarray, n: int = 50) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.vstack([a + t * (b - a) for a, b in itertools.pairwise(p)])


# ---------------------------------------------------------------- clear segment


def test_clear_segment_is_straight():
    a, b = np.array([0.0, 0.2, 0.1]), np.array([0.3, 0.25, 0.1])
    c = np.array([0.15, 0.0, 0.1])  # segment passes 0.2 m away, radius + margin = 0.06
    assert shortest_path_length(a, b, c, 0.05) == pytest.approx(np.linalg.norm(b - a), abs=1e-15)
    np.testing.assert_array_equal(shortest_path(a, b, c, 0.05), np.vstack([a, b]))
    np.testing.assert_allclose(next_direction(a, b, c, 0.05), (b - a) / np.linalg.norm(b - a))


def test_segment_behind_both_points_is_clear():
    # c lies beyond b on the line through a and b: the segment does not reach the sphere
    a, b, c = np.array([-0.3, 0.0, 0.0]), np.array([-0.15, 0.0, 0.0]), C0
    assert shortest_path_length(a, b, c, 0.05) == pytest.approx(0.15)


# ---------------------------------------------------------------- wrapping


def test_symmetric_case_tangent_arc_tangent_formula():
    # a, b at distance d = 0.2 on either side of the centre, R = 0.09 + 0.01 = 0.1:
    # tangents 2 * sqrt(0.2^2 - 0.1^2) = 0.346410, alpha = beta = arccos(0.5) = pi / 3,
    # arc 0.1 * (pi - 2 pi / 3) = 0.104720  -> 0.451130
    a, b = np.array([-0.2, 0.0, 0.0]), np.array([0.2, 0.0, 0.0])
    expected = 2.0 * math.sqrt(0.2**2 - 0.1**2) + 0.1 * (math.pi - 2.0 * math.pi / 3.0)
    assert expected == pytest.approx(0.451130, abs=1e-6)
    assert shortest_path_length(a, b, C0, 0.09, margin=0.01) == pytest.approx(expected, rel=1e-12)


def test_symmetric_case_invariant_under_rigid_motion():
    rng = np.random.default_rng(3)
    a, b = np.array([-0.2, 0.0, 0.0]), np.array([0.2, 0.0, 0.0])
    expected = shortest_path_length(a, b, C0, 0.09, margin=0.01)
    for _ in range(20):
        rot, shift = _random_rotation(rng), rng.normal(size=3)
        got = shortest_path_length(rot @ a + shift, rot @ b + shift, shift, 0.09, margin=0.01)
        assert got == pytest.approx(expected, rel=1e-10)


def test_asymmetric_case_formula():
    # a at distance 0.3 on -x, b at distance 0.15 at 120 degrees from a, R = 0.1
    r = 0.1
    a = np.array([-0.3, 0.0, 0.0])
    b = 0.15 * np.array(
        [math.cos(math.pi - 2 * math.pi / 3), math.sin(math.pi - 2 * math.pi / 3), 0.0]
    )
    theta = 2 * math.pi / 3
    alpha, beta = math.acos(r / 0.3), math.acos(r / 0.15)
    assert theta > alpha + beta  # wraps
    expected = math.sqrt(0.09 - r * r) + r * (theta - alpha - beta) + math.sqrt(0.0225 - r * r)
    assert shortest_path_length(a, b, C0, r, margin=0.0) == pytest.approx(expected, rel=1e-12)


def test_wrapping_is_shorter_than_the_other_side():
    a, b = np.array([-0.3, 0.02, 0.0]), np.array([0.2, -0.05, 0.0])
    r = 0.1
    ra, rb = np.linalg.norm(a), np.linalg.norm(b)
    theta = math.acos(np.dot(a, b) / (ra * rb))
    alpha, beta = math.acos(r / ra), math.acos(r / rb)
    other_side = (
        math.sqrt(ra**2 - r**2) + r * (2 * math.pi - theta - alpha - beta) + math.sqrt(rb**2 - r**2)
    )
    length = shortest_path_length(a, b, C0, r, margin=0.0)
    assert np.linalg.norm(b - a) < length < other_side


def test_length_continuous_at_grazing():
    # b slides so that the segment goes from clear to intersecting; the length is continuous
    a = np.array([-0.3, 0.1, 0.0])
    ys = np.linspace(0.2, 0.0, 401)
    lengths = np.array(
        [shortest_path_length(a, np.array([0.3, y, 0.0]), C0, 0.1, margin=0.0) for y in ys]
    )
    assert np.max(np.abs(np.diff(lengths))) < 2e-3  # steps of 0.5 mm in y
    straight = np.array([np.linalg.norm(np.array([0.3, y, 0.0]) - a) for y in ys])
    assert np.all(lengths >= straight - 1e-12)
    assert lengths[-1] > straight[-1] + 1e-3  # wraps at the end


def test_polyline_matches_length_and_stays_outside():
    rng = np.random.default_rng(7)
    for _ in range(50):
        c = rng.uniform(-0.1, 0.1, 3)
        radius = rng.uniform(0.02, 0.1)
        a = c + rng.normal(size=3)
        a = c + (a - c) / np.linalg.norm(a - c) * rng.uniform(radius + 0.03, 0.4)
        b = c + rng.normal(size=3)
        b = c + (b - c) / np.linalg.norm(b - c) * rng.uniform(radius + 0.03, 0.4)
        length = shortest_path_length(a, b, c, radius)
        path = shortest_path(a, b, c, radius, n_points=400)
        np.testing.assert_array_equal(path[0], a)
        np.testing.assert_array_equal(path[-1], b)
        assert _polyline_length(path) == pytest.approx(length, rel=1e-4)
        assert length >= np.linalg.norm(b - a) - 1e-12
        # vertices at >= R, every point of the polyline outside the real sphere
        assert np.all(np.linalg.norm(path - c, axis=1) >= radius + DEFAULT_MARGIN - 1e-12)
        assert np.all(np.linalg.norm(_densify(shortest_path(a, b, c, radius)) - c, axis=1) > radius)


def test_wrapping_polyline_shape():
    a, b = np.array([-0.2, 0.0, 0.1]), np.array([0.2, 0.0, 0.1])
    path = shortest_path(a, b, np.array([0.0, 0.0, 0.1]), 0.05, n_points=10, margin=0.01)
    assert path.shape == (12, 3)  # a, 10 arc samples (tangent point to tangent point), b
    np.testing.assert_allclose(path[:, 2], 0.1)  # collinear case: goes round horizontally
    np.testing.assert_allclose(np.linalg.norm(path[1:-1, :2], axis=1), 0.06)


def test_points_along_path_equidistant_by_arc_length():
    a, b, c = np.array([-0.2, 0.01, 0.1]), np.array([0.25, -0.02, 0.1]), np.array([0.0, 0.0, 0.1])
    fr = np.linspace(0.0, 1.0, 7)
    pts = points_along_path(a, b, c, 0.06, fr)
    np.testing.assert_allclose(pts[0], a)
    np.testing.assert_allclose(pts[-1], b)
    total = shortest_path_length(a, b, c, 0.06)
    # sub-paths of a shortest path are shortest paths: each piece is total / 6
    pieces = [shortest_path_length(p, q, c, 0.06) for p, q in itertools.pairwise(pts)]
    np.testing.assert_allclose(pieces, total / 6.0, rtol=1e-9)
    assert np.all(np.linalg.norm(pts - c, axis=1) >= 0.06 + DEFAULT_MARGIN - 1e-12)


def test_points_along_path_bad_fractions():
    with pytest.raises(ValueError, match=r"fractions: expected a \(n,\) array in \[0, 1\]"):
        points_along_path(np.ones(3), -np.ones(3), C0, 0.1, [0.0, 1.5])


# ---------------------------------------------------------------- direction


def test_next_direction_points_at_the_tangent_point():
    a, b = np.array([-0.2, 0.0, 0.0]), np.array([0.2, 0.0, 0.0])
    d = next_direction(a, b, C0, 0.09, margin=0.01)
    assert np.linalg.norm(d) == pytest.approx(1.0)
    # tangent point T = a + t * d with t = sqrt(0.2^2 - 0.1^2): |T| = R and d perpendicular to T
    t = a + math.sqrt(0.03) * d
    assert np.linalg.norm(t) == pytest.approx(0.1)
    assert np.dot(d, t) == pytest.approx(0.0, abs=1e-12)
    assert d[2] == pytest.approx(0.0)  # horizontal side chosen in the collinear case


def test_next_direction_on_surface_is_tangent():
    a, b = np.array([0.0, -0.1, 0.0]), np.array([0.0, 0.3, 0.0])  # a on the inflated surface
    d = next_direction(a, b, C0, 0.1, margin=0.0)
    assert np.linalg.norm(d) == pytest.approx(1.0)
    assert np.dot(d, a) == pytest.approx(0.0, abs=1e-12)


def test_inside_point_goes_radially_out():
    a, b = np.array([0.0, -0.05, 0.0]), np.array([0.0, -0.3, 0.0])
    np.testing.assert_allclose(next_direction(a, b, C0, 0.1, margin=0.0), [0.0, -1.0, 0.0])
    # length = radial exit 0.05 + straight 0.2
    assert shortest_path_length(a, b, C0, 0.1, margin=0.0) == pytest.approx(0.25)
    path = shortest_path(a, b, C0, 0.1, margin=0.0)
    np.testing.assert_allclose(path, [[0.0, -0.05, 0.0], [0.0, -0.1, 0.0], [0.0, -0.3, 0.0]])


def test_next_direction_same_point_is_zero():
    a = np.array([0.3, 0.0, 0.0])
    np.testing.assert_array_equal(next_direction(a, a.copy(), C0, 0.1), np.zeros(3))


def test_next_direction_consistent_with_length_gradient():
    # -grad_a L = the direction of the path at a (first-order variation of the length)
    rng = np.random.default_rng(11)
    for _ in range(20):
        a = np.append(rng.uniform(-0.4, -0.15, 1), rng.uniform(-0.05, 0.05, 2))
        b = np.append(rng.uniform(0.15, 0.4, 1), rng.uniform(-0.05, 0.05, 2))
        h = 1e-7
        grad = np.array(
            [
                (
                    shortest_path_length(a + h * e, b, C0, 0.1)
                    - shortest_path_length(a - h * e, b, C0, 0.1)
                )
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(-grad, next_direction(a, b, C0, 0.1), atol=1e-6)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        ((np.zeros(2), np.ones(3), C0, 0.1), {}, r"a: expected shape \(3,\), got \(2,\)"),
        ((np.ones(3), np.full(3, np.nan), C0, 0.1), {}, r"b: expected finite values"),
        ((np.ones(3), -np.ones(3), C0, 0.0), {}, r"radius: expected a finite value > 0, got 0.0"),
        (
            (np.ones(3), -np.ones(3), C0, 0.1),
            {"margin": -0.01},
            r"margin: expected a finite value >= 0",
        ),
    ],
    ids=["a-shape", "b-nan", "radius-zero", "margin-negative"],
)
def test_bad_input(args, kwargs, message):
    for fn in (shortest_path_length, next_direction, shortest_path):
        with pytest.raises(ValueError, match=message):
            fn(*args, **kwargs)


def test_bad_n_points():
    with pytest.raises(ValueError, match=r"n_points: expected an integer >= 2, got 1"):
        shortest_path(np.ones(3), -np.ones(3), C0, 0.1, n_points=1)


def test_split_path_bit_identical_to_whole_path():
    # the per-tick split (start half, end half) must give _Path's lengths and directions exactly,
    # for points outside, on and inside the inflated sphere (the centre falls back to _Path)
    from sa_qd_assist.policies import obstacle_path as op

    rng = np.random.default_rng(11)
    c, r = (0.7, 0.05, 0.1), 0.06

    def point() -> tuple[float, float, float]:
        s = r * rng.choice([rng.uniform(0, 1), 1.0, 1.0 + 1e-12, rng.uniform(1, 4), 0.0])
        th = rng.uniform(0, 2 * math.pi)
        return (c[0] + s * math.cos(th), c[1] + s * math.sin(th), c[2] + rng.choice([0.0, rng.uniform(-s, s)]))

    for _ in range(3000):
        a, b = point(), point()
        ref = op._Path(a, b, c, r)
        got = op.split_path(op.path_start(a, c, r), op.path_end(b, c, r), a, b, c, r)
        assert got.length().hex() == ref.length().hex()
        assert [v.hex() for v in got.direction()] == [v.hex() for v in ref.direction()]
    pts = np.array([point() for _ in range(50)])
    b = np.array(point())
    lengths = op.shortest_path_lengths(pts, b, np.array(c), 0.04, margin=0.02)
    assert lengths.tolist() == [shortest_path_length(p, b, np.array(c), 0.04, margin=0.02) for p in pts]
