"""``sa-qd evaluate SCENARIO.json``: one evaluation, one JSON object on stdout."""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_worker.cli.flag_types import seconds
from sa_qd_worker.cli.shared_flags import (
    add_deprecated_spelling,
    add_policy_flag,
    add_robot_flag,
    add_sim_flag,
    add_study_flag,
    add_transport_flag,
    apply_study,
)
from sa_qd_worker.sim.human_model import ADVANCE_RULES, DEFAULT_ADVANCE_RULE

POLICIES = POLICY_NAMES


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario JSON file (see README: goals, human_goal, disturbances, obstacle)")
    add_policy_flag(p, POLICIES, default="ho", help="assistance policy (default ho)")
    add_sim_flag(p)
    add_robot_flag(p, default=None, help="the simulated robot (local transport; over ROS: the worker's "
                                         "sa-qd worker --robot)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ", help="control rate [Hz]")
    p.add_argument("--advance-rule", choices=ADVANCE_RULES, default=DEFAULT_ADVANCE_RULE,
                   help=f"the simulated user's waypoint-advance rule (default {DEFAULT_ADVANCE_RULE}: the "
                        "authors' rule plus a 2 cm reach radius; reference: the authors' rule exactly; "
                        "proximity: sa-qd's rule before issue 11)")
    add_study_flag(p, what="the episode (the scenario must be one the study can make)")
    p.add_argument("--trace", metavar="OUT.json", help="write the per-tick trace here")
    p.add_argument("--plot", metavar="OUT.png", help="draw the scenario figure here")
    add_transport_flag(p, default="local", why="one episode in this process; ros: through a running sa-qd worker")
    timeout = p.add_argument("--request-timeout", type=seconds(lo_open=True), default=120.0, metavar="S",
                             help="ros transport: how long the evaluation request may take [s] (default 120)")
    add_deprecated_spelling(p, "--timeout", timeout)


def _write_atomic(path: str, text: str) -> None:
    out = Path(path)
    fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, out)


def run(args: argparse.Namespace) -> int:
    from sa_qd_assist.core.scenario import ScenarioError, load_scenario
    from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, run_episode

    try:
        scenario = load_scenario(args.scenario)
        study = apply_study(args, {"policy": "ho", "rate": None, "advance_rule": DEFAULT_ADVANCE_RULE})
        if study is not None:
            from sa_qd_worker.sim.study_params import check_scenario_fits

            check_scenario_fits(study, scenario)
        rate = DEFAULT_RATE_HZ if args.rate is None else args.rate
        if not 1.0 <= rate <= 1000.0:
            raise ValueError(f"--rate: expected a rate in [1, 1000] Hz, got {rate}")
        for opt in ("trace", "plot"):
            target = getattr(args, opt)
            if target and not Path(target).resolve().parent.is_dir():
                raise ValueError(f"--{opt}: directory of {target} does not exist")
    except (ScenarioError, ValueError) as exc:
        print(f"sa-qd evaluate: {exc}", file=sys.stderr)
        return 2
    want_trace = bool(args.trace or args.plot)
    t0 = time.perf_counter()
    if args.transport == "ros":
        if args.robot is not None:
            print("sa-qd evaluate: --robot needs --transport local (over ROS the worker's robot runs: "
                  "sa-qd worker --robot NAME)", file=sys.stderr)
            return 2
        if want_trace:
            print("sa-qd evaluate: --trace/--plot need --transport local (the bag holds the "
                  "ROS run; use sa-qd replay BAG --plot)", file=sys.stderr)
            return 2
        from sa_qd_worker.ros.ros_client import evaluate_over_ros

        try:
            out = evaluate_over_ros(scenario, policy=args.policy,
                                    options={"rate_hz": rate, "sim": args.sim,
                                             "advance_rule": args.advance_rule,
                                             **({"study_digest": study.digest()} if study is not None else {})},
                                    timeout_s=args.request_timeout)
        except (RuntimeError, TimeoutError) as exc:
            print(f"sa-qd evaluate: {exc}", file=sys.stderr)
            return 1
    else:
        res = run_episode(scenario, args.policy, sim=args.sim, rate_hz=rate, trace=want_trace,
                          advance_rule=args.advance_rule, robot=args.robot)
        out = res.to_dict()
        out["policy"] = args.policy
        out["wall_time"] = time.perf_counter() - t0
        if args.trace:
            _write_atomic(args.trace, json.dumps({"scenario": scenario.to_dict(), "result": out,
                                                  "trace": res.trace}))
        if args.plot:
            from sa_qd_worker.sim.scenario_plot import plot_episode

            plot_episode(scenario, res.trace, out, args.plot)
    print(json.dumps(out))
    return 0
