#!/usr/bin/env python3
"""The obstacle study in a 3-D replica of the authors' geometry (an experiment, not a mode).

``BC_obstacle_new.tml`` (icaros-usc/dsas): the end effector starts 14 cm above the grasp
target, the sphere's centre is 5 cm above it, and the centre / target lie 0.08 / 0.19 m in
front of the start. sa-qd's study is planar (start, centre and targets at one height, 12 cm
apart); this script builds the arm and the simulated user with the start moved up
(``JacoArm(start_position=...)``, ``run_episode(start=...)``) and each scene with the centre
up and back (``run_episode(scene=...)``), then runs the in-line case (optimal user, goal
straight behind the sphere) and ``--n`` random layouts (goal and obstacle x uniform in
[0, 0.25], disturbances in [-0.05, 0.05]: the obstacle space's parameter box, numpy
``default_rng(0)``) with ``ho``, ``blend-timid`` and ``blend-timid-direct``, printing the
outcome counts. (The rationality measure, not printed, is the planar start's.)

Usage: python scripts/studies/obstacle_3d_replica.py [--n 40] [--start-up 0.14] [--centre-up 0.05]
       [--obstacle-y -0.07] [--goal-y 0.10] [--radius 0.07]
"""

from __future__ import annotations

import argparse
import collections

import numpy as np


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=40)
    p.add_argument("--start-up", type=float, default=0.14, help="start height above the targets [m]")
    p.add_argument("--centre-up", type=float, default=0.05, help="sphere centre above the targets [m]")
    p.add_argument("--obstacle-y", type=float, default=-0.07, help="paper-frame depth of the centre [m]")
    p.add_argument("--goal-y", type=float, default=0.10, help="paper-frame depth of the goal [m]")
    p.add_argument("--radius", type=float, default=0.07)
    a = p.parse_args()

    from sa_qd_assist.core import frame
    from sa_qd_assist.core.scenario import build_scene
    from sa_qd_assist.core.scene import Scene
    from sa_qd_master.search.spaces import ObstacleEncoding
    from sa_qd_worker.sim.arm import JacoArm
    from sa_qd_worker.sim.episode import Episode, run_episode

    # The replica's geometry, passed as parameters: the arm and the user start a.start_up
    # above the targets, and the sphere's centre is a.centre_up above them.
    start = frame.paper_to_base(frame.START_X, frame.START_Y, frame.TARGET_Z + a.start_up)
    arm = JacoArm(start_position=start)

    def raised(sc) -> Scene:
        s = build_scene(sc)
        c = s.obstacle_center.copy()
        c[2] = frame.TARGET_Z + a.centre_up
        return Scene(goals=s.goals, obstacle_center=c, obstacle_radius=s.obstacle_radius)

    def run(sc, pol: str):
        return run_episode(sc, pol, arm=arm, start=start, scene=raised(sc))

    # goal x and sphere x uniform in the goal x range, disturbances in theirs: the obstacle
    # space's parameter box (the scenario ranges of sa_qd_assist.core.scenario)
    enc = ObstacleEncoding(goal_y=a.goal_y, obstacle_y=a.obstacle_y, obstacle_radius=a.radius)
    policies = ("ho", "blend-timid", "blend-timid-direct")
    x = frame.MID_X
    line = enc.to_scenario(np.array([x, x, *(0.0,) * 5]))
    ep = Episode(line, arm=arm, rate_hz=40, scene=raised(line))
    print(f"start {ep.observe().ee_pos.round(3).tolist()}, target {ep.scene.goals[0].targets[0].round(3).tolist()}, "
          f"centre {ep.scene.obstacle_center.round(3).tolist()}")
    res = {pol: run(line, pol) for pol in policies}
    print("in line:", " | ".join(f"{pol} {r.outcome} {r.assessment:.2f} s" for pol, r in res.items()))
    rng = np.random.default_rng(0)
    layouts = [enc.to_scenario(rng.uniform(enc.lower, enc.upper)) for _ in range(a.n)]
    for pol in policies:
        print(f"{pol}: {dict(collections.Counter(run(s, pol).outcome for s in layouts))}")
    arm.close()

if __name__ == "__main__":
    main()
