"""The authors' detours round a sphere: the robot's repair point and the user's waypoints.

The obstacle study of the paper's own code (icaros-usc/dsas) does not wrap a shortest path
round the sphere; it moves one point sideways, along the lateral axis (base ``Y`` here, its
world ``y``), in 1 cm steps until the straight line to it clears the padded sphere:

* the robot (``HuberAssistancePolicyObstacle.repair_point``, every tick, from the end
  effector): the point where the line end effector → target enters the padded sphere (its
  far intersection when there are two) is moved to ``+Y`` and to ``-Y`` until the line from
  the end effector clears it, then 3 cm further; the side with the shorter path end effector
  → point → target wins, **ties to +Y**. When the end effector is itself inside the padded
  sphere the unpadded sphere is used for the clearing test.
* the user (``scenario_generator.scenario_generate_1point_obstacle``, once): the
  equidistant straight-line waypoints are repaired in order; a waypoint whose segment from the
  previous (repaired) one meets the padded sphere is moved to ``-Y`` and to ``+Y`` until that
  segment clears it (at most 100 steps), and the side with the shorter path previous → it →
  goal wins, **ties to -Y**. Disturbances are added after the repair.

With the goal straight behind the sphere, in line with the start, both ties happen and the
two inputs go round on opposite sides: the paper's "while both the human and robot inputs
were collision free, sometimes they pointed towards opposite sides of the obstacle".

``segment_hits`` is the reference's ``line_sphere_intersection``. Positions are 3-tuples of
floats [m] in one frame (the base frame); radii [m].
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["PADDING", "ROBOT_EXTRA_STEP", "STEP", "detour_target", "repair_point", "segment_hits",
           "user_waypoints"]

Vec3 = tuple[float, float, float]

#: Padding added to the sphere's radius by the detours [m] (the study's ``obstacle_padding``).
PADDING: float = 0.02
#: Lateral step of the repairs [m].
STEP: float = 0.01
#: Extra lateral shift of the robot's repair point once clear [m].
ROBOT_EXTRA_STEP: float = 0.03
_ROBOT_MAX_STEPS = 1000
_USER_MAX_STEPS = 100
#: Steps of a robot-side search tried one by one before the rest is tested at once (most
#: sides clear within ~10 steps; a side facing the sphere beside the end effector never does).
_SCALAR_STEPS = 16


def _dist(a: Vec3, b: Vec3) -> float:
    dx, dy, dz = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def segment_hits(p1: Vec3, p2: Vec3, c: Vec3, r: float) -> list[Vec3] | None:
    """Where the segment ``p1 -> p2`` crosses the sphere (centre ``c``, radius ``r``).

    Returns:
        None when both ends are inside the sphere; else the crossing points within the
        segment, in order from ``p1`` (empty: the segment is clear).
    """
    d = _dist(p2, p1)
    if d == 0.0:
        return None if _dist(p1, c) < r else []
    lx, ly, lz = (p2[0] - p1[0]) / d, (p2[1] - p1[1]) / d, (p2[2] - p1[2]) / d
    ox, oy, oz = p1[0] - c[0], p1[1] - c[1], p1[2] - c[2]
    b = lx * ox + ly * oy + lz * oz
    inside1 = ox * ox + oy * oy + oz * oz - r * r
    ex, ey, ez = p2[0] - c[0], p2[1] - c[1], p2[2] - c[2]
    if inside1 < 0.0 and ex * ex + ey * ey + ez * ez - r * r < 0.0:
        return None
    disc = b * b - inside1
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    out = []
    for s in (-b - root, -b + root):
        if 0.0 <= s <= d:
            out.append((p1[0] + lx * s, p1[1] + ly * s, p1[2] + lz * s))
    return out


def _blocked(a: Vec3, b: Vec3, c: Vec3, r: float) -> bool:
    hits = segment_hits(a, b, c, r)
    return hits is None or len(hits) > 0


def _shift(p: Vec3, dy: float) -> Vec3:
    return (p[0], p[1] + dy, p[2])


def repair_point(robot: Vec3, point: Vec3, target: Vec3, c: Vec3, radius: float,
                 padding: float = PADDING) -> Vec3:
    """The robot's detour point for ``point`` (on the padded sphere) towards ``target``."""
    r = radius if _dist(robot, c) < radius + padding else radius + padding
    sides = []
    for sign in (1.0, -1.0):  # +Y first: it wins ties
        q = _shift(_clear_side(robot, point, sign * STEP, c, r), sign * ROBOT_EXTRA_STEP)
        sides.append((_dist(robot, q) + _dist(q, target), q))
    return sides[0][1] if sides[0][0] <= sides[1][0] else sides[1][1]


def _clear_side(robot: Vec3, point: Vec3, dy: float, c: Vec3, r: float) -> Vec3:
    """``point`` shifted by ``dy`` until the segment from ``robot`` clears the sphere, at most
    ``_ROBOT_MAX_STEPS`` times: the first ``_SCALAR_STEPS`` one by one, the rest in one numpy
    pass (:func:`_blocked_along_y`, the same float operations in the same order, so the
    same point to the bit as the step-by-step loop)."""
    q = point
    for _ in range(_SCALAR_STEPS):
        q = _shift(q, dy)
        if not _blocked(robot, q, c, r):
            return q
    ys = np.full(_ROBOT_MAX_STEPS - _SCALAR_STEPS + 1, dy)
    ys[0] = q[1]
    ys = np.add.accumulate(ys)[1:]  # sequential sums: q[1] + dy + dy + ...
    clear = ~_blocked_along_y(robot, q[0], ys, q[2], c, r)
    k = int(np.argmax(clear)) if clear.any() else len(ys) - 1
    return (q[0], float(ys[k]), q[2])


def _blocked_along_y(p1: Vec3, x: float, ys: np.ndarray, z: float, c: Vec3, r: float) -> np.ndarray:
    """``_blocked(p1, (x, y, z), c, r)`` for every ``y`` of ``ys`` (shape (n,)): the float
    operations of :func:`segment_hits`, element-wise, in its order."""
    dx, dz = x - p1[0], z - p1[2]
    dy = ys - p1[1]
    d = np.sqrt(dx * dx + dy * dy + dz * dz)
    ox, oy, oz = p1[0] - c[0], p1[1] - c[1], p1[2] - c[2]
    inside1 = ox * ox + oy * oy + oz * oz - r * r
    ex, ez = x - c[0], z - c[2]
    ey = ys - c[1]
    both_inside = (inside1 < 0.0) & (ex * ex + ey * ey + ez * ez - r * r < 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lx, ly, lz = dx / d, dy / d, dz / d
        b = lx * ox + ly * oy + lz * oz
        disc = b * b - inside1
        root = np.sqrt(np.where(disc < 0.0, 0.0, disc))
        s1, s2 = -b - root, -b + root
    crosses = (disc >= 0.0) & (((0.0 <= s1) & (s1 <= d)) | ((0.0 <= s2) & (s2 <= d)))
    at_p1 = d == 0.0  # segment_hits' zero-length case
    return np.where(at_p1, math.sqrt(ox * ox + oy * oy + oz * oz) < r, both_inside | crosses)


def detour_target(robot: Vec3, target: Vec3, c: Vec3, radius: float,
                  padding: float = PADDING) -> tuple[Vec3, float]:
    """Where the robot heads for ``target`` and the length of its path [m].

    Returns:
        ``(target, |robot - target|)`` when the straight line clears the padded sphere (or
        both ends are inside it), else ``(repair point, |robot - point| + |point - target|)``.
    """
    hits = segment_hits(robot, target, c, radius + padding)
    if not hits:
        return target, _dist(robot, target)
    q = repair_point(robot, hits[-1], target, c, radius, padding)
    return q, _dist(robot, q) + _dist(q, target)


def user_waypoints(start: Vec3, goal: Vec3, c: Vec3, radius: float, n: int,
                   padding: float = PADDING) -> list[Vec3]:
    """The user's ``n + 2`` undisturbed waypoints: start, ``n`` equidistant repaired, goal."""
    pts = [start]
    for i in range(1, n + 1):
        f = i / (n + 1)
        pts.append(tuple(s + f * (g - s) for s, g in zip(start, goal, strict=True)))  # type: ignore[arg-type]
    pts.append(goal)
    r = radius + padding
    for i in range(n):
        prev, w = pts[i], pts[i + 1]
        if not _blocked(prev, w, c, r):
            continue
        sides = []
        for sign in (-1.0, 1.0):  # -Y first: it wins ties
            q = w
            for _ in range(_USER_MAX_STEPS):
                if not _blocked(prev, q, c, r):
                    break
                q = _shift(q, sign * STEP)
            sides.append((_dist(q, prev) + _dist(goal, q), q))
        pts[i + 1] = sides[0][1] if sides[0][0] <= sides[1][0] else sides[1][1]
    return pts
