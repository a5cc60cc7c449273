#!/usr/bin/env python3
"""Reach of each robot over the goal region, measured with the arm's own controller.

For every robot of :data:`sa_qd_worker.sim.robots.ROBOTS` (or those named), from the start
pose the grasp point is commanded in a straight line at SPEED m/s (40 Hz, kinematic mode,
orientation held at ``frame.EE_QUAT_XYZW``) to each corner of the grasp-target region (the
goal region's corners at the target height, ``GRASP_OFFSET`` in front of the bottles) and to
each corner of the box the JACO2's ``frame.BASE_X_OFFSET`` was checked on (X from the start
- 0.05 to the farthest bottle + 0.05, |Y| <= 0.175, Z in [0.05, 0.2]). Printed per target:
arrived (within 1 mm, held orientation within 1 mrad), the largest tracking error on the way,
the smallest joint-limit margin and the smallest Jacobian singular value seen.

``--base X,Y,Z`` puts the robots' URDF root there instead (to compare base placements).

Usage: PYTHONPATH=. .venv/bin/python scripts/robot_reach.py [ROBOT ...] [--base X,Y,Z]
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.quaternion import quat_angle_of_dot
from sa_qd_worker.sim.arm import JacoArm
from sa_qd_worker.sim.robots import ROBOTS

RATE_HZ = 40.0
SPEED = 0.05
ARRIVED_M = 0.001


class _Empty:
    goals: tuple = ()
    obstacle_center = None
    obstacle_radius = 0.0


def targets() -> dict[str, np.ndarray]:
    """name -> (3,) base-frame target [m]."""
    out = {}
    for gx in frame.X_RANGE:
        for gy in frame.Y_RANGE:
            t = frame.paper_to_base(gx, gy, frame.TARGET_Z)
            t[0] -= frame.GRASP_OFFSET
            out[f"grasp target corner x={gx:g} y={gy:g}"] = t
    s = frame.start_position()
    far = frame.paper_to_base(frame.MID_X, frame.Y_RANGE[1])[0]
    for x in (s[0] - 0.05, far + 0.05):
        for y in (-0.175, 0.175):
            for z in (0.05, 0.2):
                out[f"box corner ({x:.2f}, {y:+.3f}, {z:.2f})"] = np.array([x, y, z])
    return out


def drive(arm: JacoArm, target: np.ndarray) -> tuple[bool, float, float, float]:
    """(arrived, max tracking error [m], min joint-limit margin [rad], min singular value)."""
    arm.reset(_Empty())
    dt = 1.0 / RATE_HZ
    lower, upper = arm.joint_limits
    max_err, min_margin, min_sv = 0.0, math.inf, math.inf
    for _ in range(int(2.0 * RATE_HZ / SPEED)):  # 2 m of travel at most
        pos, quat = arm.ee_pose()
        ref, _ = arm.reference_pose()
        max_err = max(max_err, float(np.linalg.norm(ref - pos)))
        q, _ = arm.joint_state()
        min_margin = min(min_margin, float(np.min(np.minimum(q - lower, upper - q))))
        min_sv = min(min_sv, float(np.linalg.svd(arm._jacobian(q.tolist()), compute_uv=False).min()))
        err = target - pos
        d = float(np.linalg.norm(err))
        if d <= ARRIVED_M:
            angle = quat_angle_of_dot(quat, np.array(frame.EE_QUAT_XYZW))
            return angle <= 1e-3, max_err, min_margin, min_sv
        v = err / d * min(SPEED, d / dt)
        arm.step(np.array([*v, 0.0, 0.0, 0.0]), dt)
    return False, max_err, min_margin, min_sv


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robots", nargs="*", metavar="ROBOT", help=f"default all: {', '.join(ROBOTS)}")
    p.add_argument("--base", type=lambda t: tuple(float(v) for v in t.split(",")), default=None, metavar="X,Y,Z",
                   help="the URDF root's position in the scene frame [m] (default: each robot's own)")
    args = p.parse_args()
    if args.base is not None and len(args.base) != 3:
        p.error("--base: expected X,Y,Z")
    unknown = [r for r in args.robots if r not in ROBOTS]
    if unknown:
        p.error(f"unknown robot {unknown[0]!r}; expected one of {', '.join(ROBOTS)}")
    for name in args.robots or list(ROBOTS):
        spec = ROBOTS[name] if args.base is None else dataclasses.replace(ROBOTS[name], base_position=args.base)
        try:
            arm = JacoArm(robot=spec)
        except RuntimeError as exc:
            print(f"{name}: {exc}")
            continue
        with arm:
            print(f"{name}: base at {arm.base_pose[0]}, start joints "
                  f"{np.round(arm.start_joint_positions, 3).tolist()}")
            for label, t in targets().items():
                ok, err, margin, sv = drive(arm, t)
                print(f"  {label:40s} arrived {ok!s:5s} max tracking error {err * 1e3:6.3f} mm  "
                      f"min limit margin {margin:6.3f} rad  min singular value {sv:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
