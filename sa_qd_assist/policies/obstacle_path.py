"""Shortest path between two points around a spherical obstacle (3-D).

(Over 500 lines on purpose: the path geometry and its bit-identical per-tick split live
together, tested against each other.)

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

The geometry is computed once, on tuples of Python floats (:class:`_Path`; numpy's per-call
overhead dominates for single 3-vectors). The public functions validate their arguments and
use it; :func:`fast_path` is the unchecked entry the policies call at every control tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_MARGIN",
    "fast_path",
    "next_direction",
    "points_along_path",
    "shortest_path",
    "shortest_path_length",
    "shortest_path_lengths",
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


# --------------------------------------------------------------------------- scalar 3-vectors
# The geometry works on tuples of 3 Python floats: much faster than numpy for single points,
# which is what the policies evaluate at every control tick.

Vec3 = tuple[float, float, float]


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _norm(v: Vec3) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def _scaled_unit(v: Vec3, scale: float = 1.0) -> Vec3:
    """``scale * v / |v|`` (v non-zero)."""
    n = _norm(v)
    return (scale * (v[0] / n), scale * (v[1] / n), scale * (v[2] / n))


def _perpendicular(e1: Vec3) -> Vec3:
    """Unit vector perpendicular to unit ``e1``: ``z_hat x e1`` (horizontal) or ``x_hat x e1``."""
    p = (-e1[1], e1[0], 0.0)
    if _norm(p) < 1e-6:
        p = (0.0, -e1[2], e1[1])
    return _scaled_unit(p)


def _project_out(p: Vec3, toward: Vec3, c: Vec3, r: float) -> Vec3:
    """``p`` moved radially onto the sphere (c, r) if it lies inside, else ``p``."""
    v = _sub(p, c)
    if _norm(v) >= r - _EPS:
        return p
    if _norm(v) < _EPS:  # at the centre: leave towards the other end (or along +x)
        w = _sub(toward, c)
        v = w if _norm(w) > _EPS else (1.0, 0.0, 0.0)
    u = _scaled_unit(v, r)
    return (c[0] + u[0], c[1] + u[1], c[2] + u[2])


class _Path:
    """Resolved path (scalar): a -> a_s (radial, maybe empty) -> [tangent, arc, tangent] -> b_s -> b.

    Args:
        a, b: (3,) end points [m]; c: (3,) sphere centre [m]; r: inflated radius [m], > 0.
            Not checked (see :func:`_plan` for the checked entry).
    Attributes:
        a_s, b_s: the end points moved out of the inflated sphere (== a, b when outside).
        wraps: the straight segment a_s - b_s is blocked.
        e1, e2: in-plane unit basis, a_s - c along e1, b_s at angle theta towards e2.
        phi_a, phi_b: angles of the tangent points from e1 (phi_b > phi_a when wrapping).
    """

    __slots__ = ("a", "a_s", "b", "b_s", "c", "e1", "e2", "phi_a", "phi_b", "r", "wraps")

    def __init__(self, a: Vec3, b: Vec3, c: Vec3, r: float) -> None:
        a_s = _project_out(a, b, c, r)
        b_s = _project_out(b, a_s, c, r)
        va, vb = _sub(a_s, c), _sub(b_s, c)
        ra, rb = _norm(va), _norm(vb)
        e1 = (va[0] / ra, va[1] / ra, va[2] / ra)
        along = vb[0] * e1[0] + vb[1] * e1[1] + vb[2] * e1[2]
        perp = (vb[0] - along * e1[0], vb[1] - along * e1[1], vb[2] - along * e1[2])
        theta = math.acos(min(max(along / rb, -1.0), 1.0))
        self.e2 = _scaled_unit(perp) if _norm(perp) > _EPS * max(rb, 1.0) else _perpendicular(e1)
        alpha = math.acos(min(r / ra, 1.0))
        beta = math.acos(min(r / rb, 1.0))
        self.a, self.b, self.c, self.r = a, b, c, r
        self.a_s, self.b_s, self.e1 = a_s, b_s, e1
        self.wraps = theta > alpha + beta + 1e-12
        self.phi_a, self.phi_b = alpha, theta - beta

    def arc_point(self, phi: float) -> Vec3:
        """Point of the inflated circle at angle ``phi`` [rad] from e1 towards e2."""
        cp, sp = math.cos(phi), math.sin(phi)
        c, r, e1, e2 = self.c, self.r, self.e1, self.e2
        return (
            c[0] + r * (cp * e1[0] + sp * e2[0]),
            c[1] + r * (cp * e1[1] + sp * e2[1]),
            c[2] + r * (cp * e1[2] + sp * e2[2]),
        )

    def length(self) -> float:
        """Total length [m]: radial pieces + (line | tangent + arc + tangent)."""
        total = _norm(_sub(self.a_s, self.a))
        if self.wraps:
            total += _norm(_sub(self.arc_point(self.phi_a), self.a_s))
            total += self.r * (self.phi_b - self.phi_a)
            total += _norm(_sub(self.b_s, self.arc_point(self.phi_b)))
        else:
            total += _norm(_sub(self.b_s, self.a_s))
        return total + _norm(_sub(self.b, self.b_s))

    def direction(self) -> Vec3:
        """Unit direction of the path at ``a`` (see :func:`next_direction`)."""
        radial = _sub(self.a_s, self.a)
        if _norm(radial) > _EPS:
            return _scaled_unit(radial)
        if self.wraps:
            to_tangent = _sub(self.arc_point(self.phi_a), self.a_s)
            if _norm(to_tangent) > _EPS:
                return _scaled_unit(to_tangent)
            s, c = -math.sin(self.phi_a), math.cos(self.phi_a)
            e1, e2 = self.e1, self.e2
            return (s * e1[0] + c * e2[0], s * e1[1] + c * e2[1], s * e1[2] + c * e2[2])
        d = _sub(self.b_s, self.a)  # clear segment (to b's radial entry point if b is inside)
        if _norm(d) <= _EPS:
            d = _sub(self.b, self.a)
        return _scaled_unit(d) if _norm(d) > _EPS else (0.0, 0.0, 0.0)


def fast_path(a: Vec3, b: Vec3, center: Vec3, inflated_radius: float) -> _Path:
    """Unchecked scalar entry for per-tick callers (the policies).

    Args:
        a, b, center: 3-tuples of finite floats [m].
        inflated_radius: ``radius + margin`` [m], > 0.
    Returns:
        the resolved path; ``.length()`` is :func:`shortest_path_length`, ``.direction()``
        :func:`next_direction` (as 3-tuples / floats).
    """
    return _Path(a, b, center, inflated_radius)


# --------------------------------------------------------------------------- split fast path
# The policies resolve paths from 1 or 2 points per tick to every target (up to 9): the half
# of :class:`_Path` that depends on the start only (its radial exit, e1, alpha) is computed
# once per point (:class:`PathStart`), the half that depends on the end only once per episode
# (:class:`PathEnd`), and :class:`SplitPath` combines them with the same operations in the
# same order as :class:`_Path`, so lengths and directions are bit-identical to it.


class PathStart:
    """Start-point half of :class:`_Path`: a (3-tuple [m]) and its radial exit from (c, r).

    Build with :func:`path_start` (None when ``a`` is at the centre: its exit then depends on
    the end point).
    """

    __slots__ = ("a", "a_s", "alpha", "c", "cos_a", "e1", "r", "rad", "radial_dir", "sin_a")

    def __init__(self, a: Vec3, a_s: Vec3, c: Vec3, r: float) -> None:
        va = _sub(a_s, c)
        ra = _norm(va)
        self.a, self.a_s, self.c, self.r = a, a_s, c, r
        self.e1 = (va[0] / ra, va[1] / ra, va[2] / ra)
        self.alpha = alpha = math.acos(min(r / ra, 1.0))
        self.cos_a, self.sin_a = math.cos(alpha), math.sin(alpha)
        radial = _sub(a_s, a)
        self.rad = _norm(radial)
        self.radial_dir = _scaled_unit(radial) if _norm(radial) > _EPS else None


class PathEnd:
    """End-point half of :class:`_Path`: b (3-tuple [m]) and its radial entry into (c, r).

    Build with :func:`path_end` (None when ``b`` is at the centre).
    """

    __slots__ = ("b", "b_s", "beta", "rad", "rb", "vb")

    def __init__(self, b: Vec3, b_s: Vec3, c: Vec3, r: float) -> None:
        self.b, self.b_s = b, b_s
        self.vb = vb = _sub(b_s, c)
        self.rb = rb = _norm(vb)
        self.beta = math.acos(min(r / rb, 1.0))
        self.rad = _norm(_sub(b, b_s))


def _project_out_alone(p: Vec3, c: Vec3, r: float) -> Vec3 | None:
    """:func:`_project_out` when it does not depend on ``toward``; None when it does."""
    v = _sub(p, c)
    if _norm(v) >= r - _EPS:
        return p
    if _norm(v) < _EPS:
        return None
    u = _scaled_unit(v, r)
    return (c[0] + u[0], c[1] + u[1], c[2] + u[2])


def path_start(a: Vec3, center: Vec3, inflated_radius: float) -> PathStart | None:
    """The start half of the path from ``a`` (3-tuples [m], unchecked); None at the centre."""
    a_s = _project_out_alone(a, center, inflated_radius)
    return None if a_s is None else PathStart(a, a_s, center, inflated_radius)


def path_end(b: Vec3, center: Vec3, inflated_radius: float) -> PathEnd | None:
    """The end half of the path to ``b`` (3-tuples [m], unchecked); None at the centre."""
    b_s = _project_out_alone(b, center, inflated_radius)
    return None if b_s is None else PathEnd(b, b_s, center, inflated_radius)


class SplitPath:
    """The path from ``start`` to ``end``: :class:`_Path`'s ``length`` and ``direction``.

    The vector helpers (``_sub``, ``_norm``, ``_scaled_unit``) are written out: the same
    operations in the same order, without their call overhead (this runs ~10 times a tick).
    """

    __slots__ = ("_e2", "end", "perp", "start", "theta", "wraps")

    def __init__(self, start: PathStart, end: PathEnd) -> None:
        e1, vb = start.e1, end.vb
        along = vb[0] * e1[0] + vb[1] * e1[1] + vb[2] * e1[2]
        self.perp = (vb[0] - along * e1[0], vb[1] - along * e1[1], vb[2] - along * e1[2])
        self.theta = math.acos(min(max(along / end.rb, -1.0), 1.0))
        self.start, self.end = start, end
        self.wraps = self.theta > start.alpha + end.beta + 1e-12
        self._e2: Vec3 | None = None

    def e2(self) -> Vec3:
        """In-plane unit vector perpendicular to e1, towards the end (:class:`_Path` ``e2``)."""
        if self._e2 is None:
            px, py, pz = self.perp
            n = math.sqrt(px * px + py * py + pz * pz)
            self._e2 = (px / n, py / n, pz / n) if n > _EPS * max(self.end.rb, 1.0) else \
                _perpendicular(self.start.e1)
        return self._e2

    def _tangent_a(self, e2: Vec3) -> Vec3:
        """The tangent point from the start, ``arc_point(phi_a)``."""
        st = self.start
        c, r, (e1x, e1y, e1z), cp, sp = st.c, st.r, st.e1, st.cos_a, st.sin_a
        return (c[0] + r * (cp * e1x + sp * e2[0]), c[1] + r * (cp * e1y + sp * e2[1]),
                c[2] + r * (cp * e1z + sp * e2[2]))

    def length(self) -> float:
        """Total length [m] (:meth:`_Path.length`)."""
        st, end = self.start, self.end
        ax, ay, az = st.a_s
        bx, by, bz = end.b_s
        total = st.rad
        if self.wraps:
            e2 = self.e2()
            tx, ty, tz = self._tangent_a(e2)
            dx, dy, dz = tx - ax, ty - ay, tz - az
            total += math.sqrt(dx * dx + dy * dy + dz * dz)
            phi_b = self.theta - end.beta
            total += st.r * (phi_b - st.alpha)
            c, r, (e1x, e1y, e1z) = st.c, st.r, st.e1
            cp, sp = math.cos(phi_b), math.sin(phi_b)
            dx = bx - (c[0] + r * (cp * e1x + sp * e2[0]))
            dy = by - (c[1] + r * (cp * e1y + sp * e2[1]))
            dz = bz - (c[2] + r * (cp * e1z + sp * e2[2]))
            total += math.sqrt(dx * dx + dy * dy + dz * dz)
        else:
            dx, dy, dz = bx - ax, by - ay, bz - az
            total += math.sqrt(dx * dx + dy * dy + dz * dz)
        return total + end.rad

    def direction(self) -> Vec3:
        """Unit direction of the path at the start (:meth:`_Path.direction`)."""
        st, end = self.start, self.end
        if st.radial_dir is not None:
            return st.radial_dir
        if self.wraps:
            e2 = self.e2()
            to_tangent = _sub(self._tangent_a(e2), st.a_s)
            if _norm(to_tangent) > _EPS:
                return _scaled_unit(to_tangent)
            s, c = -st.sin_a, st.cos_a
            e1 = st.e1
            return (s * e1[0] + c * e2[0], s * e1[1] + c * e2[1], s * e1[2] + c * e2[2])
        d = _sub(end.b_s, st.a)
        if _norm(d) <= _EPS:
            d = _sub(end.b, st.a)
        return _scaled_unit(d) if _norm(d) > _EPS else (0.0, 0.0, 0.0)


def split_path(start: PathStart | None, end: PathEnd | None, a: Vec3, b: Vec3, center: Vec3,
               inflated_radius: float) -> SplitPath | _Path:
    """The path from ``a`` to ``b`` from its halves (:func:`fast_path` when one is None)."""
    if start is None or end is None:
        return _Path(a, b, center, inflated_radius)
    return SplitPath(start, end)


# --------------------------------------------------------------------------- array plan


@dataclass(frozen=True)
class _Plan:
    """Resolved path as arrays: a -> a_s (radial, maybe empty) -> [tangent, arc, tangent] -> b_s -> b."""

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


def _checked_path(a: object, b: object, center: object, radius: float, margin: float) -> _Path:
    """Validate the public arguments and resolve the path (scalar)."""
    a = _vec3(a, "a")
    b = _vec3(b, "b")
    c = _vec3(center, "center")
    radius = float(radius)
    margin = float(margin)
    if not (np.isfinite(radius) and radius > 0.0):
        raise ValueError(f"radius: expected a finite value > 0, got {radius}")
    if not (np.isfinite(margin) and margin >= 0.0):
        raise ValueError(f"margin: expected a finite value >= 0, got {margin}")
    return _Path(tuple(a.tolist()), tuple(b.tolist()), tuple(c.tolist()), radius + margin)


def _plan(a: object, b: object, center: object, radius: float, margin: float) -> _Plan:
    p = _checked_path(a, b, center, radius, margin)
    arr = np.array
    return _Plan(arr(p.a), arr(p.b), arr(p.a_s), arr(p.b_s), p.wraps, arr(p.c), p.r, arr(p.e1), arr(p.e2),
                 p.phi_a, p.phi_b)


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
    return _checked_path(a, b, center, radius, margin).length()


def shortest_path_lengths(
    points: np.ndarray,
    b: np.ndarray,
    center: np.ndarray,
    radius: float,
    *,
    margin: float = DEFAULT_MARGIN,
) -> np.ndarray:
    """:func:`shortest_path_length` from each of many start points to one end (same values).

    Args:
        points (np.ndarray): (n,3) start points [m], n >= 1.
        b, center, radius, margin: as in :func:`shortest_path_length`.
    Returns:
        (n,) path lengths [m].
    Raises:
        ValueError: as :func:`shortest_path_length`, or ``points`` not a finite (n,3) array.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points: expected a finite (n,3) array with n >= 1, got shape {pts.shape}")
    first = _checked_path(pts[0], b, center, radius, margin)  # validates b, center, radius, margin
    bt, c, r = first.b, first.c, first.r
    end = path_end(bt, c, r)
    return np.array([split_path(path_start(a, c, r), end, a, bt, c, r).length() for a in map(tuple, pts.tolist())])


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
    return np.array(_checked_path(a, b, center, radius, margin).direction())
