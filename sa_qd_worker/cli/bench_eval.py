"""``sa-qd bench eval``: in-process evaluation speed on one core, and where a tick's time goes.

For each simulation mode and control rate it runs the same fixed scenarios (explicit seed)
through the episode loop of :func:`sa_qd_worker.sim.episode.run_episode`, timing each part:
physics (``arm.step``), state read-out (``observe``), human (``act``), policy (``act``),
episode bookkeeping (termination checks) and the measures (``result``, incl. rationality).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("what", choices=("eval",), help="eval: in-process evaluation speed")
    p.add_argument("--n", type=int, default=40, help="scenarios per configuration")
    p.add_argument("--policy", default="ho")
    p.add_argument("--rates", type=float, nargs="+", default=[10.0, 20.0, 40.0])
    p.add_argument("--modes", nargs="+", default=["kinematic", "dynamic"])
    p.add_argument("--goals", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)


def _scenarios(n: int, goals: int, seed: int):
    from sa_qd_assist.core.scenario import Scenario

    rng = np.random.default_rng(seed)
    return [Scenario(goals=tuple((float(rng.uniform(0, 0.25)), float(rng.uniform(0, 0.2))) for _ in range(goals)),
                     human_goal=0, disturbances=tuple(float(v) for v in rng.uniform(-0.05, 0.05, 5)))
            for _ in range(n)]


def time_episodes(scenarios, policy_name: str, *, sim: str, rate_hz: float) -> dict[str, float]:
    """Run the episodes with a timed copy of the in-process loop; seconds per part."""
    from sa_qd_assist.policies.registry import make_policy
    from sa_qd_worker.sim.episode import Episode, shared_arm
    from sa_qd_worker.sim.human_model import SimulatedHuman

    arm = shared_arm(sim)
    parts = dict.fromkeys(("reset", "physics", "observe", "human", "policy", "bookkeeping", "measures"), 0.0)
    ticks = 0
    pc = time.perf_counter
    t_all = pc()
    for sc in scenarios:
        t = pc()
        policy = make_policy(policy_name)
        ep = Episode(sc, arm=arm, rate_hz=rate_hz)
        human = SimulatedHuman(sc, ep.scene)
        policy.reset(ep.scene)
        parts["reset"] += pc() - t
        step = arm.step

        def timed_step(twist, dt, _step=step):
            t0 = pc()
            _step(twist, dt)
            parts["physics"] += pc() - t0

        arm.step = timed_step
        try:
            while not ep.done:
                t0 = pc()
                obs = ep.observe()
                t1 = pc()
                u = human.act(obs.ee_pos)
                t2 = pc()
                r = policy.act(obs.ee_pos, obs.ee_quat, u, ep.dt)
                t3 = pc()
                ep.advance(r, belief=policy.belief, user_twist=u)
                t4 = pc()
                parts["observe"] += t1 - t0
                parts["human"] += t2 - t1
                parts["policy"] += t3 - t2
                parts["bookkeeping"] += t4 - t3
        finally:
            del arm.step
        t = pc()
        ep.result()
        parts["measures"] += pc() - t
        ticks += ep.tick
    parts["bookkeeping"] -= parts["physics"]
    parts["total"] = pc() - t_all
    parts["ticks"] = ticks
    return parts


def run(args: argparse.Namespace) -> int:
    scenarios = _scenarios(args.n, args.goals, args.seed)
    print(f"in-process evaluation, one core: {args.n} scenarios ({args.goals} goals, seed {args.seed}), "
          f"policy {args.policy}")
    print(f"{'mode':>9} {'rate':>5} {'eval/s':>7} {'ms/eval':>8} {'us/tick':>8} | per tick [us]: "
          f"{'physics':>7} {'observe':>7} {'human':>6} {'policy':>6} {'other':>6} | per eval [ms]: "
          f"{'reset':>5} {'measures':>8}")
    for mode in args.modes:
        for rate in args.rates:
            time_episodes(scenarios[:2], args.policy, sim=mode, rate_hz=rate)  # warm-up
            p = time_episodes(scenarios, args.policy, sim=mode, rate_hz=rate)
            n, ticks = len(scenarios), p["ticks"]
            us = {k: p[k] / ticks * 1e6 for k in ("physics", "observe", "human", "policy", "bookkeeping")}
            print(f"{mode:>9} {rate:5.0f} {n / p['total']:7.1f} {p['total'] / n * 1e3:8.1f} "
                  f"{p['total'] / ticks * 1e6:8.1f} | {'':>14}{us['physics']:7.1f} {us['observe']:7.1f} "
                  f"{us['human']:6.1f} {us['policy']:6.1f} {us['bookkeeping']:6.1f} | {'':>14} "
                  f"{p['reset'] / n * 1e3:5.2f} {p['measures'] / n * 1e3:8.2f}")
    return 0
