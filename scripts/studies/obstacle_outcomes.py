#!/usr/bin/env python3
"""Outcome classes of the obstacle study's policies on random layouts (and the in-line case).

Usage: python scripts/studies/obstacle_outcomes.py [--n 100] [--seed 0] [--policies P ...]
                                                  [--near-line [--radius R]]

Layouts: the study's geometry (sa_qd_master.search.spaces.OBSTACLE_*), goal x and obstacle x
uniform in [0, 0.25], disturbances uniform in [-0.05, 0.05], from numpy default_rng(seed);
plus the goal straight behind the sphere, in line with the start, with an optimal user.

``--near-line``: instead, the optimal user with the goal, or the sphere, moved sideways off
the line through the start by -3 .. +3 cm in 2.5 mm steps (48 layouts; sphere radius
``--radius``, default the study's), each policy's outcome counts.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.scenario import Obstacle, Scenario
from sa_qd_master.search import spaces
from sa_qd_worker.sim.episode import run_episode


def layouts(n: int, seed: int) -> list[Scenario]:
    """``n`` layouts as random search draws them in the obstacle space from ``default_rng(seed)``:
    uniform in its parameter box (the scenario ranges of sa_qd_assist.core.scenario)."""
    rng = np.random.default_rng(seed)
    enc = spaces.ObstacleEncoding()
    return [enc.to_scenario(rng.uniform(enc.lower, enc.upper)) for _ in range(n)]


def in_line(goal_dx: float = 0.0, sphere_dx: float = 0.0,
            radius: float = spaces.OBSTACLE_RADIUS) -> Scenario:
    """The optimal user, goal and sphere on the line through the start, each moved sideways
    by its ``*_dx`` [m]."""
    x = frame.MID_X
    return Scenario(goals=((x + goal_dx, spaces.OBSTACLE_GOAL_Y),), human_goal=0,
                    disturbances=(0.0,) * 5,
                    obstacle=Obstacle(x=x + sphere_dx, y=spaces.OBSTACLE_Y, radius=radius))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policies", nargs="+", default=["ho", "blend-timid", "blend-aggressive", "ho-wrap",
                                                     "blend-timid-paper", "blend-timid-direct"])
    p.add_argument("--near-line", action="store_true")
    p.add_argument("--radius", type=float, default=spaces.OBSTACLE_RADIUS)
    args = p.parse_args()
    if args.near_line:
        offsets = [k * 0.0025 for k in range(-12, 13) if k]
        near = ([in_line(goal_dx=d, radius=args.radius) for d in offsets]
                + [in_line(sphere_dx=d, radius=args.radius) for d in offsets])
        for pol in args.policies:
            counts = collections.Counter(run_episode(s, pol).outcome for s in near)
            print(f"{pol:20s} {len(near)} near-line layouts (r {args.radius}): {dict(counts)}")
        return
    behind = in_line()
    scs = layouts(args.n, args.seed)
    for pol in args.policies:
        b = run_episode(behind, pol)
        counts = collections.Counter(run_episode(s, pol).outcome for s in scs)
        print(f"{pol:20s} in line: {b.outcome} ({b.assessment:.2f} s) | {args.n} random: {dict(counts)}")


if __name__ == "__main__":
    main()
