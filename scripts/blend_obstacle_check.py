#!/usr/bin/env python3
"""Diagnostic for the obstacle study: which obstacle handling lets timid blending collide?

Runs 120 random one-goal obstacle scenarios (seed 0; goal y 0.15, sphere at y 0.05 with
radius 0.03, as in the `obstacle` space; every other scenario with small disturbances) under
policy variants and prints the outcome counts of each.
"""

from __future__ import annotations

import collections

import numpy as np

from sa_qd_assist.blending import BlendingPolicy
from sa_qd_assist.hindsight import HindsightPolicy
from sa_qd_worker.episode import Episode, shared_arm
from sa_qd_worker.human_model import SimulatedHuman
from sa_qd_worker.scenario import Obstacle, Scenario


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


def main() -> None:
    rng = np.random.default_rng(0)
    scenarios = []
    for i in range(120):
        gx, ox = rng.uniform(0, 0.25, 2)
        d = tuple(float(v) for v in rng.uniform(-0.05, 0.05, 5) * (0.2 if i % 2 else 1.0))
        scenarios.append(Scenario(goals=((float(gx), 0.15),), human_goal=0, disturbances=d,
                                  obstacle=Obstacle(float(ox), 0.05, 0.03)))
    variants = {
        "blend-timid (default: obstacle-aware, push margin 0.02 m)": lambda: BlendingPolicy(mode="timid"),
        "blend-timid, push margin 0.001 m": lambda: BlendingPolicy(mode="timid", obstacle_margin=0.001),
        "ho, push margin 0.001 m": lambda: HindsightPolicy(obstacle_margin=0.001),
        "blend-timid, robot not obstacle-aware": lambda: BlendingPolicy(mode="timid", obstacle_aware=False),
    }
    for name, make in variants.items():
        counts = collections.Counter(outcome(s, make()) for s in scenarios)
        print(f"{name}: {dict(counts)}")


if __name__ == "__main__":
    main()
