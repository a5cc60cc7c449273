"""Shortest path between two points around a spherical obstacle (3-D).

The paper's appendix models the obstacle as a sphere and, when the straight segment to
the goal intersects it, uses the length of the shortest path that wraps around it. Used
by the obstacle-aware value and by the simulated human's waypoints.

Geometry (exact, any 3-D configuration). Let ``R = radius + margin`` (the *inflated*
sphere) and ``c`` its centre. For points ``a``, ``b`` outside it the shortest path avoiding
the open ball lies in the plane through ``a``, ``b`` and ``c``. In that plane, with
``ra = |a - c|``, ``rb = |b - c|`` and ``theta`` the angle a-c-b:

* ``alpha = arccos(R / ra)``, ``beta = arccos(R / rb)`` are the angles, seen from ``c``,
  between each point and its tangent point on the circle;
* if ``theta <= alpha + beta`` the straight segment is clear: length ``|b - a|``;
* otherwise the path is tangent - arc - tangent with length
  ``sqrt(ra^2 - R^2) + R * (theta - alpha - beta) + sqrt(rb^2 - R^2)``.

The two formulas agree at ``theta = alpha + beta`` (the segment just grazes), so the
length is continuous. When ``a``, ``b`` and ``c`` are collinear with ``c`` between them, the
plane is not unique; we take the one containing the horizontal direction
``z_hat x (a - c)`` and go round on that side (deterministic, and it keeps a path between
two points at the sphere centre's height horizontal).

In sa-qd the start, the grasp targets and the obstacle centre are all at height
``frame.TARGET_Z``, so every plane used is horizontal and the paths stay at that height.

Points inside the inflated sphere (an end effector touching the obstacle, or a target
within the margin) are first moved radially onto its surface; the radial segment is part
of the path and of its length, and the direction there points radially outwards.

All positions are (3,) arrays [m] in one common frame (the base frame in sa-qd).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_MARGIN",
    "next_direction",
    "points_along_path",
    "shortest_path",
    "shortest_path_length",
]

#: Safety margin added to the sphere radius [m]. The simulated human flies straight
#: between waypoints on the arc (chord sag R * (1 - cos(phi / 2)), a few mm) and turns
#: towards the next one up to 2 cm early (its advance radius), which cuts corners. With a
#: point-mass end effector driven by the undisturbed human, 1 cm still touched the sphere
#: (4 of 1,009 random layouts, -0.4 mm); 2 cm kept >= 9 mm clearance in all 925 layouts.
DEFAULT_MARGIN: float = 0.02

#: Tolerance for "on the surface" and for degenerate directions [m].
_EPS: float = 1e-9


def _vec3(value: object, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite values, got {arr.tolist()}")
    return arr


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perpendicular(e1: np.ndarray) -> np.ndarray:
    """Unit vector perpendicular to unit ``e1``: ``z_hat x e1`` (horizontal) or ``x_hat x e1``."""
    p = np.cross(np.array([0.0, 0.0, 1.0]), e1)
    if np.linalg.norm(p) < 1e-6:
        p = np.cross(np.array([1.0, 0.0, 0.0]), e1)
    return _unit(p)


@dataclass(frozen=True)
class _Plan:
    """Resolved path: a -> a_s (radial, maybe empty) -> [tangent, arc, tangent] -> b_s -> b."""

    a: np.ndarray
    b: np.ndarray
    a_s: np.ndarray  # a moved out of the inflated sphere (== a when outside)
    b_s: np.ndarray
    wraps: bool
    center: np.ndarray
    r: float  # inflated radius
    e1: np.ndarray  # in-plane basis: a_s - c along e1, b_s at angle theta towards e2
    e2: np.ndarray
    phi_a: float  # angle of the tangent point from a_s
    phi_b: float  # angle of the tangent point from b_s (phi_b > phi_a when wrapping)

    def arc_point(self, phi: float | np.ndarray) -> np.ndarray:
        phi = np.asarray(phi, dtype=np.float64)[..., None]
        return self.center + self.r * (np.cos(phi) * self.e1 + np.sin(phi) * self.e2)

    @property
    def tangent_a(self) -> np.ndarray:
        return self.arc_point(self.phi_a)

    @property
    def tangent_b(self) -> np.ndarray:
        return self.arc_point(self.phi_b)

    def pieces(self) -> list[tuple[str, float]]:
        """Ordered (kind, length) pieces: 'rad_a', 'seg_a', 'arc', 'seg_b', 'rad_b' or 'line'."""
        out = [("rad_a", float(np.linalg.norm(self.a_s - self.a)))]
        if self.wraps:
            out += [
                ("seg_a", float(np.linalg.norm(self.tangent_a - self.a_s))),
                ("arc", self.r * (self.phi_b - self.phi_a)),
                ("seg_b", float(np.linalg.norm(self.b_s - self.tangent_b))),
            ]
        else:
            out.append(("line", float(np.linalg.norm(self.b_s - self.a_s))))
        out.append(("rad_b", float(np.linalg.norm(self.b - self.b_s))))
        return out

    def point_at(self, s: float) -> np.ndarray:
        """Point at arc length ``s`` [m] from ``a`` (clamped to [0, length])."""
        ends = {
            "rad_a": (self.a, self.a_s),
            "line": (self.a_s, self.b_s),
            "seg_a": (self.a_s, self.tangent_a),
            "seg_b": (self.tangent_b, self.b_s),
            "rad_b": (self.b_s, self.b),
        }
        remaining = max(float(s), 0.0)
        pieces = self.pieces()
        for kind, length in pieces:
            if remaining <= length and length > 0.0:
                t = remaining / length
                if kind == "arc":
                    return self.arc_point(self.phi_a + t * (self.phi_b - self.phi_a))
                p0, p1 = ends[kind]
                return p0 + t * (p1 - p0)
            remaining -= length
        return self.b.copy()


def _project_out(p: np.ndarray, toward: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """``p`` moved radially onto the sphere (c, r) if it lies inside, else ``p``."""
    v = p - c
    dist = float(np.linalg.norm(v))
    if dist >= r - _EPS:
        return p
    if dist < _EPS:  # at the centre: leave towards the other end (or along +x)
        w = toward - c
        v = w if np.linalg.norm(w) > _EPS else np.array([1.0, 0.0, 0.0])
    return c + r * _unit(v)


def _plan(a: object, b: object, center: object, radius: float, margin: float) -> _Plan:
    a = _vec3(a, "a")
    b = _vec3(b, "b")
    c = _vec3(center, "center")
    radius = float(radius)
    margin = float(margin)
    if not (np.isfinite(radius) and radius > 0.0):
        raise ValueError(f"radius: expected a finite value > 0, got {radius}")
    if not (np.isfinite(margin) and margin >= 0.0):
        raise ValueError(f"margin: expected a finite value >= 0, got {margin}")
    r = radius + margin
    a_s = _project_out(a, b, c, r)
    b_s = _project_out(b, a_s, c, r)
    va, vb = a_s - c, b_s - c
    ra, rb = float(np.linalg.norm(va)), float(np.linalg.norm(vb))
    e1 = va / ra
    perp = vb - np.dot(vb, e1) * e1
    cos_theta = float(np.clip(np.dot(vb, e1) / rb, -1.0, 1.0))
    theta = float(np.arccos(cos_theta))
    e2 = _unit(perp) if np.linalg.norm(perp) > _EPS * max(rb, 1.0) else _perpendicular(e1)
    alpha = float(np.arccos(min(r / ra, 1.0)))
    beta = float(np.arccos(min(r / rb, 1.0)))
    wraps = theta > alpha + beta + 1e-12
    return _Plan(a, b, a_s, b_s, wraps, c, r, e1, e2, alpha, theta - beta)


def shortest_path_length(
    a: np.ndarray,
    b: np.ndarray,
    center: np.ndarray,
    radius: float,
    *,
    margin: float = DEFAULT_MARGIN,
) -> float:
    """Length of the shortest path from ``a`` to ``b`` outside the inflated sphere.

    Args:
        a (np.ndarray): (3,) start point [m].
        b (np.ndarray): (3,) end point [m].
        center (np.ndarray): (3,) sphere centre [m].
        radius (float): sphere radius [m], > 0.
        margin (float): safety margin added to the radius [m], >= 0.
    Returns:
        Path length [m]; ``|b - a|`` when the straight segment is clear.
    Raises:
        ValueError: bad shapes, non-finite values, radius <= 0 or margin < 0.
    """
    return float(sum(length for _, length in _plan(a, b, center, radius, margin).pieces()))


def shortest_path(
    a: np.ndarray,
    b: np.ndarray,
    center: np.ndarray,
    radius: float,
    *,
    n_points: int = 16,
    margin: float = DEFAULT_MARGIN,
) -> np.ndarray:
    """The shortest path as a polyline.

    Args:
        a, b, center, radius, margin: as in :func:`shortest_path_length`.
        n_points (int): number of samples on the arc (including both tangent points), >= 2.
    Returns:
        (k,3) vertices [m], first ``a`` and last ``b``: ``[a, b]`` when the segment is
        clear; ``[a, arc samples..., b]`` (straight - arc - straight) when it wraps; with
        the radial exit / entry point added when ``a`` / ``b`` lie inside the inflated sphere.
        Every vertex other than such an inside endpoint is at distance >= radius + margin
        from the centre (up to rounding).
    Raises:
        ValueError: as :func:`shortest_path_length`, or ``n_points < 2``.
    """
    if int(n_points) != n_points or n_points < 2:
        raise ValueError(f"n_points: expected an integer >= 2, got {n_points}")
    plan = _plan(a, b, center, radius, margin)
    pts = [plan.a]
    if np.linalg.norm(plan.a_s - plan.a) > 0.0:
        pts.append(plan.a_s)
    if plan.wraps:
        pts.extend(plan.arc_point(np.linspace(plan.phi_a, plan.phi_b, int(n_points))))
    if np.linalg.norm(plan.b_s - plan.b) > 0.0:
        pts.append(plan.b_s)
    pts.append(plan.b)
    out = np.vstack(pts)
    # drop consecutive duplicates (e.g. a tangent point equal to a point on the surface)
    keep = np.ones(len(out), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(out, axis=0), axis=1) > 1e-12
    keep[-1] = True
    return out[keep]


def points_along_path(
    a: np.ndarray,
    b: np.ndarray,
    center: np.ndarray,
    radius: float,
    fractions: np.ndarray,
    *,
    margin: float = DEFAULT_MARGIN,
) -> np.ndarray:
    """Exact points of the shortest path at given fractions of its length.

    Args:
        a, b, center, radius, margin: as in :func:`shortest_path_length`.
        fractions (np.ndarray): (n,) fractions of the path length in [0, 1]
            (0 -> ``a``, 1 -> ``b``); points are equidistant by arc length for
            equidistant fractions.
    Returns:
        (n,3) points [m].
    Raises:
        ValueError: as :func:`shortest_path_length`, or fractions outside [0, 1].
    """
    fr = np.atleast_1d(np.asarray(fractions, dtype=np.float64))
    if fr.ndim != 1 or not np.all((fr >= 0.0) & (fr <= 1.0)):
        raise ValueError(f"fractions: expected a (n,) array in [0, 1], got {fr.tolist()}")
    plan = _plan(a, b, center, radius, margin)
    total = sum(length for _, length in plan.pieces())
    return np.vstack([plan.point_at(f * total) for f in fr]).reshape(len(fr), 3)


def next_direction(
    a: np.ndarray,
    b: np.ndarray,
    center: np.ndarray,
    radius: float,
    *,
    margin: float = DEFAULT_MARGIN,
) -> np.ndarray:
    """Unit direction of the shortest path at ``a`` (the way to head now).

    Args:
        a, b, center, radius, margin: as in :func:`shortest_path_length`.
    Returns:
        (3,) unit vector: towards ``b`` when the segment is clear; towards the tangent
        point when it wraps; along the arc's tangent when ``a`` is on the inflated
        surface; radially outwards when ``a`` is inside it. Zeros (3,) when ``a == b``
        (within 1e-9 m), the only case without a direction.
    Raises:
        ValueError: as :func:`shortest_path_length`.
    """
    plan = _plan(a, b, center, radius, margin)
    if np.linalg.norm(plan.a_s - plan.a) > _EPS:
        return _unit(plan.a_s - plan.a)
    if plan.wraps:
        to_tangent = plan.tangent_a - plan.a_s
        if np.linalg.norm(to_tangent) > _EPS:
            return _unit(to_tangent)
        return -np.sin(plan.phi_a) * plan.e1 + np.cos(plan.phi_a) * plan.e2
    d = plan.b_s - plan.a  # clear segment (to b's radial entry point if b is inside)
    if np.linalg.norm(d) <= _EPS:
        d = plan.b - plan.a
    n = float(np.linalg.norm(d))
    return d / n if n > _EPS else np.zeros(3)
