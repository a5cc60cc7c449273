"""``sa-qd bench eval``: in-process evaluation speed on one core, and where a tick's time goes.

For each simulation mode and control rate it runs the same fixed scenarios (explicit seed)
through the episode loop of :func:`sa_qd_worker.sim.episode.run_episode`, timing each part:
physics (``arm.step_floats``), state read-out (``observe``: the pose), human (``command``),
policy (``act_floats``),
episode bookkeeping (termination checks) and the measures (``result``, incl. rationality).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def add_arguments(p: argparse.ArgumentParser) -> None:
    from sa_qd_assist.core.scenario import N_GOALS_RANGE
    from sa_qd_assist.policies.registry import POLICY_NAMES
    from sa_qd_worker.cli.shared_flags import add_policy_flag
    from sa_qd_worker.sim.sim_modes import SIM_MODES

    p.add_argument("what", choices=("eval",), help="eval: in-process evaluation speed")
    p.add_argument("--n", type=int, default=40, help="scenarios per configuration (default 40)")
    add_policy_flag(p, POLICY_NAMES, default="ho", help="assistance policy (default ho)")
    p.add_argument("--rates", type=float, nargs="+", default=[10.0, 20.0, 40.0], metavar="HZ",
                   help="control rates [Hz] (default 10 20 40)")
    p.add_argument("--modes", nargs="+", choices=SIM_MODES, default=list(SIM_MODES), metavar="SIM",
                   help=f"simulation modes, of: {', '.join(SIM_MODES)} (default both)")
    p.add_argument("--goals", type=int, choices=range(N_GOALS_RANGE[0], N_GOALS_RANGE[1] + 1), default=2,
                   help="goals per random scenario (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random scenarios (default 0)")


def _scenarios(n: int, goals: int, seed: int):
    from sa_qd_assist.core.scenario import Scenario

    rng = np.random.default_rng(seed)
    return [Scenario(goals=tuple((float(rng.uniform(0, 0.25)), float(rng.uniform(0, 0.2))) for _ in range(goals)),
                     human_goal=0, disturbances=tuple(float(v) for v in rng.uniform(-0.05, 0.05, 5)))
            for _ in range(n)]


def time_episodes(scenarios, policy_name: str, *, sim: str, rate_hz: float) -> dict[str, float]:
    """Run the episodes with a timed copy of the in-process loop; seconds per part.

    The loop is :func:`sa_qd_worker.sim.episode._loop_floats` (what :func:`run_episode` runs).
    """
    import math

    from sa_qd_assist.policies.inputs import unit_quat
    from sa_qd_assist.policies.registry import make_policy
    from sa_qd_worker.sim.episode import Episode, shared_arm
    from sa_qd_worker.sim.human_model import SimulatedHuman

    arm = shared_arm(sim)
    parts = dict.fromkeys(("reset", "physics", "observe", "human", "policy", "bookkeeping", "measures"), 0.0)
    ticks = 0
    pc = time.perf_counter
    isfinite = math.isfinite
    t_all = pc()
    for sc in scenarios:
        t = pc()
        policy = make_policy(policy_name)
        ep = Episode(sc, arm=arm, rate_hz=rate_hz)
        human = SimulatedHuman(sc, ep.scene)
        policy.reset(ep.scene)
        parts["reset"] += pc() - t
        step = arm.step_floats

        def timed_step(twist, dt, _step=step):
            t0 = pc()
            _step(twist, dt)
            parts["physics"] += pc() - t0

        arm.step_floats = timed_step
        r = u = None
        try:
            while not ep.done:
                t0 = pc()
                pos, quat = arm.ee_pose_floats()
                if not all(map(isfinite, pos + quat)):
                    raise ValueError(f"ee pose: expected finite values, got {pos} {quat}")
                t1 = pc()
                u = human.command(pos[0], pos[1])
                t2 = pc()
                r = policy.act_floats(pos, unit_quat(quat), u, ep.dt)
                t3 = pc()
                ep.advance_floats(r)
                t4 = pc()
                parts["observe"] += t1 - t0
                parts["human"] += t2 - t1
                parts["policy"] += t3 - t2
                parts["bookkeeping"] += t4 - t3
            if r is not None:
                ep.record_last(r, policy.belief, u)
        finally:
            del arm.step_floats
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
