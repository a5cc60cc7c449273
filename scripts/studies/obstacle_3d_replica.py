#!/usr/bin/env python3
"""The obstacle study in a 3-D replica of the authors' geometry (an experiment, not a mode).

``BC_obstacle_new.tml`` (icaros-usc/dsas): the end effector starts 14 cm above the grasp
target, the sphere's centre is 5 cm above it, and the centre / target lie 0.08 / 0.19 m in
front of the start. sa-qd's study is planar (start, centre and targets at one height, 12 cm
apart); this script moves the start up (``frame.START_Z``) and the centre up and back for one
process, then runs the in-line case (optimal user, goal straight behind the sphere) and
``--n`` random layouts (goal and obstacle x uniform in [0, 0.25], disturbances in
[-0.05, 0.05], numpy ``default_rng(0)``) with ``ho``, ``blend-timid`` and
``blend-timid-direct``, printing the outcome counts.

Usage: python scripts/obstacle_3d_replica.py [--n 40] [--start-up 0.14] [--centre-up 0.05]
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

    frame.START_Z = frame.TARGET_Z + a.start_up  # read by frame.start_position() (arm, user)
    import sa_qd_assist.core.scenario as scenario_mod
    import sa_qd_worker.sim.episode as episode
    from sa_qd_assist.core.scenario import Obstacle, Scenario
    from sa_qd_assist.core.scene import Scene

    plain = scenario_mod.build_scene

    def raised(sc, **kw):
        s = plain(sc, **kw)
        if s.obstacle_center is None:
            return s
        c = s.obstacle_center.copy()
        c[2] = frame.TARGET_Z + a.centre_up
        return Scene(goals=s.goals, obstacle_center=c, obstacle_radius=s.obstacle_radius)

    episode.build_scene = raised

    def scen(gx: float, ox: float, d) -> Scenario:
        return Scenario(goals=((gx, a.goal_y),), human_goal=0, disturbances=tuple(float(v) for v in d),
                        obstacle=Obstacle(x=ox, y=a.obstacle_y, radius=a.radius))

    policies = ("ho", "blend-timid", "blend-timid-direct")
    x = frame.MID_X
    line = scen(x, x, (0.0,) * 5)
    ep = episode.Episode(line, arm=episode.shared_arm(), rate_hz=40)
    print(f"start {ep.observe().ee_pos.round(3).tolist()}, target {ep.scene.goals[0].targets[0].round(3).tolist()}, "
          f"centre {ep.scene.obstacle_center.round(3).tolist()}")
    res = {pol: episode.run_episode(line, pol) for pol in policies}
    print("in line:", " | ".join(f"{pol} {r.outcome} {r.assessment:.2f} s" for pol, r in res.items()))
    rng = np.random.default_rng(0)
    layouts = []
    for _ in range(a.n):
        gx, ox = rng.uniform(0, 0.25, 2)
        layouts.append(scen(float(gx), float(ox), rng.uniform(-0.05, 0.05, 5)))
    for pol in policies:
        print(f"{pol}: {dict(collections.Counter(episode.run_episode(s, pol).outcome for s in layouts))}")


if __name__ == "__main__":
    main()
