#!/usr/bin/env python3
"""Diagnostic for the obstacle study: which obstacle handling lets timid blending collide?

Two scenario sets, one goal and a sphere (goal y 0.15, sphere at y 0.05 with radius 0.03, as in
the ``obstacle`` space), half of each with small disturbances (x 0.2):
  * ``random``: 120 layouts, goal x and sphere x uniform in [0, 0.25] (seed 0);
  * ``behind``: 60 layouts with the goal within 3 cm of straight behind the sphere (seed 1),
    where the human's and the robot's shortest paths may go round opposite sides.
Each policy variant runs every scenario in-process (40 Hz, kinematic arm); the script prints
the outcome counts per variant and set.

Usage: scripts/blend_obstacle_check.py   (about a minute on one core)
"""

from __future__ import annotations

import collections
from collections.abc import Callable

import numpy as np

from sa_qd_assist.core.scenario import Obstacle, Scenario
from sa_qd_assist.policies.blending import BlendingPolicy
from sa_qd_assist.policies.hindsight import HindsightPolicy
from sa_qd_worker.sim.episode import Episode, shared_arm
from sa_qd_worker.sim.human_model import SimulatedHuman


def outcome(scenario: Scenario, policy) -> str:
    ep = Episode(scenario, arm=shared_arm(), rate_hz=40)
    human = SimulatedHuman(scenario, ep.scene)
    policy.reset(ep.scene)
    while not ep.done:
        obs = ep.observe()
        u = human.act(obs.ee_pos)
        r = policy.act(obs.ee_pos, obs.ee_quat, u, ep.dt)
        ep.advance(r, belief=policy.belief, user_twist=u)
    return ep.result().outcome


def _scenario(i: int, gx: float, ox: float, rng: np.random.Generator) -> Scenario:
    d = tuple(float(v) for v in rng.uniform(-0.05, 0.05, 5) * (0.2 if i % 2 else 1.0))
    return Scenario(goals=((float(gx), 0.15),), human_goal=0, disturbances=d,
                    obstacle=Obstacle(float(ox), 0.05, 0.03))


def scenario_sets() -> dict[str, list[Scenario]]:
    rng = np.random.default_rng(0)
    random_set = []
    for i in range(120):
        gx, ox = rng.uniform(0, 0.25, 2)
        random_set.append(_scenario(i, gx, ox, rng))
    rng = np.random.default_rng(1)
    behind = []
    for i in range(60):
        ox = rng.uniform(0.05, 0.2)
        gx = min(0.25, max(0.0, ox + rng.uniform(-0.03, 0.03)))
        behind.append(_scenario(i, gx, ox, rng))
    return {"random": random_set, "behind": behind}


VARIANTS: dict[str, Callable[[], object]] = {
    "blend-timid (default: obstacle-aware, path margin 0.02 m, push from 0.02 m)":
        lambda: BlendingPolicy(mode="timid"),
    "blend-timid, push from 0.001 m": lambda: BlendingPolicy(mode="timid", obstacle_margin=0.001),
    "blend-timid, path margin 0 (wraps the sphere itself)": lambda: BlendingPolicy(mode="timid", path_margin=0.0),
    "blend-timid, path margin 0, push from 0.001 m":
        lambda: BlendingPolicy(mode="timid", path_margin=0.0, obstacle_margin=0.001),
    "blend-timid, path margin 0, no push":
        lambda: BlendingPolicy(mode="timid", path_margin=0.0, obstacle_push_speed=0.0),
    "blend-timid-direct (robot command not obstacle-aware)": lambda: BlendingPolicy(mode="timid", obstacle_aware=False),
    "ho (default)": lambda: HindsightPolicy(),
    "ho, path margin 0, no push": lambda: HindsightPolicy(path_margin=0.0, obstacle_push_speed=0.0),
}


def main() -> None:
    sets = scenario_sets()
    for name, make in VARIANTS.items():
        parts = []
        for set_name, scenarios in sets.items():
            counts = collections.Counter(outcome(s, make()) for s in scenarios)
            parts.append(f"{set_name} ({len(scenarios)}): {dict(sorted(counts.items()))}")
        print(f"{name}: " + "; ".join(parts), flush=True)


if __name__ == "__main__":
    main()
