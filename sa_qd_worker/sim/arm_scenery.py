"""The scenery of the arm's PyBullet world: a table, a pool of bottles, the obstacle probe.

Scenery never collides (collision group and mask 0: it never blocks or pushes the arm), but
PyBullet's ``getClosestPoints`` ignores the masks, so contacts can still be queried: the
obstacle sphere is represented by a small probe sphere at its centre and a contact is a
robot hull within ``R - PROBE_RADIUS - HULL_MARGIN`` of it (:meth:`Scenery.obstacle_contact`).
Bodies are made in a fixed order (the table before the robot, the bottles and the probe
after it), which fixes their PyBullet ids and so the world's saved state.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet

from sa_qd_assist.core import frame

#: Table: box [m], top at z = 0, under the robot base and the goal region.
TABLE_HALF_EXTENTS: tuple[float, float, float] = (0.6, 0.6, 0.025)
TABLE_CENTER: tuple[float, float, float] = (0.45, 0.0, -0.025)
#: Where unused bottles (and nothing else) wait: far from everything [m].
PARK_POSITIONS: tuple[tuple[float, float, float], ...] = (
    (50.0, 0.0, -50.0),
    (52.0, 0.0, -50.0),
    (54.0, 0.0, -50.0),
)
#: Number of bottle bodies.
MAX_GOALS: int = 3
#: Radius [m] of the probe sphere standing for the obstacle, and where it waits without one.
PROBE_RADIUS: float = 0.001
PROBE_PARK: tuple[float, float, float] = (60.0, 0.0, -50.0)
#: Collision margin [m] PyBullet gives the URDF's convex hulls (measured in tests/sim/test_arm.py).
HULL_MARGIN: float = 0.001

IDENTITY_QUAT = (0.0, 0.0, 0.0, 1.0)

#: Bottle positions (bottle centres, 3-tuples [m]), obstacle centre (3-tuple [m] or None) and radius [m].
Placement = tuple[list[tuple[float, float, float]], "tuple[float, float, float] | None", float]


def make_scenery(cid: int, body: int) -> None:
    """Collision group/mask 0: the body never collides (queries still work)."""
    pybullet.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=cid)


def add_table(cid: int) -> int:
    """The table body (scenery) of client ``cid``."""
    table_shape = pybullet.createCollisionShape(
        pybullet.GEOM_BOX, halfExtents=TABLE_HALF_EXTENTS, physicsClientId=cid
    )
    table = pybullet.createMultiBody(0.0, table_shape, basePosition=TABLE_CENTER, physicsClientId=cid)
    make_scenery(cid, table)
    return table


def placement_of(scene: Any) -> Placement:
    """Where a scene puts the bottles and the obstacle (see :meth:`Scenery.place`).

    Args:
        scene: a :class:`sa_qd_assist.core.scene.Scene` (duck-typed): ``goals`` (1..3 objects
            with ``position`` (3,) = bottle base on the table [m], base frame),
            ``obstacle_center`` ((3,) sphere centre [m] or None), ``obstacle_radius`` [m].
    Raises:
        ValueError: more than 3 goals, bad shapes, or a non-positive obstacle radius.
    """
    goals = tuple(scene.goals)
    if len(goals) > MAX_GOALS:
        raise ValueError(f"scene.goals: expected at most {MAX_GOALS} goals, got {len(goals)}")
    bottle_pos = []
    for i, goal in enumerate(goals):
        p = np.asarray(goal.position, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(
                f"scene.goals[{i}].position: expected a finite (3,) array, got {p!r}"
            )
        bottle_pos.append((float(p[0]), float(p[1]), float(p[2]) + 0.5 * frame.BOTTLE_HEIGHT))
    center = getattr(scene, "obstacle_center", None)
    radius = 0.0
    if center is not None:
        c = np.asarray(center, dtype=np.float64)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(
                f"scene.obstacle_center: expected a finite (3,) array or None, got {c!r}"
            )
        radius = float(scene.obstacle_radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(
                f"scene.obstacle_radius: expected a finite value > 0, got {radius}"
            )
        center = (float(c[0]), float(c[1]), float(c[2]))
    return bottle_pos, center, radius


class Scenery:
    """The bottle pool and the obstacle probe of client ``cid`` (made after the robot).

    Attributes:
        bottles: the bottle body ids (:data:`MAX_GOALS`). probe: the probe body id.
        obstacle_center: the current obstacle centre (3-tuple [m]) or None.
        obstacle_radius: its radius [m] (0 without one).
    """

    def __init__(self, cid: int) -> None:
        self._cid = cid
        bottle_shape = pybullet.createCollisionShape(
            pybullet.GEOM_CYLINDER,
            radius=frame.BOTTLE_RADIUS,
            height=frame.BOTTLE_HEIGHT,
            physicsClientId=cid,
        )
        self.bottles: list[int] = []
        for park in PARK_POSITIONS[:MAX_GOALS]:
            body = pybullet.createMultiBody(
                0.0, bottle_shape, basePosition=park, physicsClientId=cid
            )
            make_scenery(cid, body)
            self.bottles.append(body)
        # The obstacle is represented by a small probe sphere at its centre (see
        # obstacle_contact): one body for any radius, part of the saved state, only moved.
        probe_shape = pybullet.createCollisionShape(
            pybullet.GEOM_SPHERE, radius=PROBE_RADIUS, physicsClientId=cid
        )
        self.probe = pybullet.createMultiBody(
            0.0, probe_shape, basePosition=PROBE_PARK, physicsClientId=cid
        )
        make_scenery(cid, self.probe)
        self.obstacle_center: tuple[float, float, float] | None = None
        self.obstacle_radius = 0.0
        self._contact_distance = 0.0

    def place(self, placement: Placement) -> None:
        """Move the bottles and the probe to a :func:`placement_of` (unused bottles parked)."""
        bottle_pos, center, radius = placement
        for k, body in enumerate(self.bottles):
            pos = bottle_pos[k] if k < len(bottle_pos) else PARK_POSITIONS[k]
            pybullet.resetBasePositionAndOrientation(
                body, pos, IDENTITY_QUAT, physicsClientId=self._cid
            )
        self.obstacle_center = center
        self.obstacle_radius = radius
        self._contact_distance = self.obstacle_radius - PROBE_RADIUS - HULL_MARGIN
        pybullet.resetBasePositionAndOrientation(
            self.probe,
            center if center is not None else PROBE_PARK,
            IDENTITY_QUAT,
            physicsClientId=self._cid,
        )

    def obstacle_contact(self, robot: int, pos: tuple[float, ...], *, ee_only: bool = False) -> bool:
        """True if the grasp point at ``pos`` (3-tuple [m]) or, unless ``ee_only``, a hull of
        ``robot`` touches the obstacle sphere (False without one).

        Contact = some link's collision hulls (fingers included) come within the obstacle
        radius R of its centre, or the grasp point itself does (it lies between the open
        fingers, outside every hull). The hull test is PyBullet ``getClosestPoints`` between
        the robot and a probe sphere of ``PROBE_RADIUS`` at the centre with the threshold
        ``R - PROBE_RADIUS - HULL_MARGIN`` (PyBullet reports hull distances less the hulls'
        collision margin), i.e. exact for the convex hulls. Note the open fingertips stand
        0.10 m either side of the hand axis, 2.5 cm ahead of the grasp point, so a sphere
        passed closely is often touched by a finger first.
        """
        c = self.obstacle_center
        if c is None:
            return False
        d2 = (pos[0] - c[0]) ** 2 + (pos[1] - c[1]) ** 2 + (pos[2] - c[2]) ** 2
        if d2 <= self.obstacle_radius * self.obstacle_radius:
            return True
        if ee_only:
            return False
        return bool(
            pybullet.getClosestPoints(
                robot, self.probe, self._contact_distance, physicsClientId=self._cid
            )
        )
