"""``sa-qd experiment``: run the paper's experiments as resumable trials (see sa_qd_master.runs.experiments).

    sa-qd experiment table1   [--trials 5] [--evaluations 10000] [--algorithms ...] [--spaces ...]
    sa-qd experiment obstacle [--evaluations 20000] [--policies ho blend-timid blend-timid-direct]
    sa-qd experiment resume DIR        # the trials recorded in DIR/experiment.toml

Common: ``--out DIR --transport local|ros --procs P --seed S --rate HZ --sim MODE --set K=V
--first-trial K --dry-run --progress``. Finished trials are skipped, unfinished ones resumed.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from sa_qd_master.cli.evaluators import make_evaluator
from sa_qd_worker.cli.shared_flags import add_policy_flag, add_progress_flag, add_sim_flag, add_transport_arguments

#: Why ``experiment`` defaults to ``--transport local`` (``master``: ``ros``; see sa_qd_master/cli/master.py).
TRANSPORT_WHY = "the paper's trials on this machine's cores, no ROS needed; scripts/paper_budget.sh relies on it"


def _common(p: argparse.ArgumentParser, experiment: str | None) -> None:
    from sa_qd_master.runs.experiments import DEFAULTS

    d = DEFAULTS.get(experiment or "", {})
    if experiment is not None:
        p.add_argument("--trials", type=int, default=d["trials"],
                       help=f"independent trials per cell, seeds seed..seed+N-1 (default {d['trials']})")
        p.add_argument("--first-trial", type=int, default=0, metavar="K",
                       help="run trials K..K+N-1 (to spread trials over hosts; default 0)")
        p.add_argument("--evaluations", type=int, default=d["evaluations"],
                       help=f"evaluations per trial (default {d['evaluations']})")
        p.add_argument("--out", default=d["out"], metavar="DIR", help=f"experiment directory (default {d['out']})")
        p.add_argument("--seed", type=int, default=0, help="base seed; trial i uses seed + i (default 0)")
        p.add_argument("--rate", dest="rate_hz", type=float, default=None,
                       help="control rate [Hz] (default: the worker's)")
        add_sim_flag(p)
        p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="config override for every trial, e.g. --set map_elites.n_init=50 (repeatable)")
    add_transport_arguments(p, default="local", why=TRANSPORT_WHY)
    p.add_argument("--dry-run", action="store_true", help="print the plan and each trial's state, run nothing")
    p.add_argument("--no-plots", action="store_true", help="no heatmap.png / qd_score.png per trial")
    add_progress_flag(p, default=False, what="each trial's progress line and summary (as sa-qd master's)",
                      why="off by default, the trial lines and the results table are the output")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from sa_qd_master.runs.config import ALGORITHMS, POLICIES
    from sa_qd_master.runs.experiment_plan import space_choices
    from sa_qd_master.runs.experiments import OBSTACLE_POLICIES, TABLE1_ALGORITHMS, TABLE1_SPACES

    sub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    t = sub.add_parser("table1", help="the main experiment: spaces x algorithms x trials",
                       description="The paper's Table 1: 3 behaviour spaces x MAP-Elites, CMA-ES, random "
                                   "(+ CMA-ME, CMA-MAE), 5 trials of 10,000 evaluations.")
    _common(t, "table1")
    t.add_argument("--algorithms", nargs="+", choices=ALGORITHMS, default=list(TABLE1_ALGORITHMS), metavar="ALG",
                   help=f"search algorithms, of: {', '.join(ALGORITHMS)} (default: {' '.join(TABLE1_ALGORITHMS)})")
    t.add_argument("--spaces", nargs="+", choices=space_choices(), default=list(TABLE1_SPACES),
                   metavar="SPACE[-Ng]",
                   help=f"behaviour spaces with their number of goals, as sa-qd master --space takes them "
                        f"(a bare name: its default goals; default: {' '.join(TABLE1_SPACES)})")
    add_policy_flag(t, POLICIES, default="ho", help="assistance policy (default ho)")
    t.add_argument("--study", metavar="FILE", default=None,
                   help="a study file (docs/studies.md) instead of --spaces: its space, policy and rate for "
                        "every trial; each run directory keeps a copy")
    o = sub.add_parser("obstacle", help="the appendix: HO vs blending around an obstacle",
                       description="The appendix: space obstacle (1 goal + sphere), MAP-Elites, one run "
                                   "of 20,000 evaluations per policy.")
    _common(o, "obstacle")
    o.add_argument("--policies", nargs="+", choices=POLICIES, default=list(OBSTACLE_POLICIES), metavar="POLICY",
                   help=f"assistance policies, of: {', '.join(POLICIES)} (default: {' '.join(OBSTACLE_POLICIES)})")
    o.add_argument("--algorithm", choices=ALGORITHMS, default="map-elites", metavar="ALGORITHM",
                   help=f"search algorithm, one of: {', '.join(ALGORITHMS)} (default map-elites)")
    r = sub.add_parser("resume", help="run the trials recorded in DIR/experiment.toml",
                       description="Run exactly the trials recorded in DIR/experiment.toml (finished "
                                   "ones are skipped).")
    r.add_argument("dir", metavar="DIR", help="an experiment directory (holding experiment.toml)")
    _common(r, None)


def run(args: argparse.Namespace) -> int:
    from sa_qd_master.runs import experiments as ex
    from sa_qd_master.runs.config import ConfigError

    if args.experiment is None:
        print("sa-qd experiment: choose table1, obstacle or resume (see --help)", file=sys.stderr)
        return 2
    try:
        if args.procs is not None and args.procs < 0:
            raise ConfigError(f"--procs: expected >= 0, got {args.procs}")
        if args.experiment == "resume":
            stored = ex.read_plan_file(args.dir)
            if not stored:
                raise ConfigError(f"{args.dir}: no {ex.PLAN_FILE}")
            plans = [ex.plan_from_file(args.dir, name) for name in ex.EXPERIMENTS if name in stored]
        else:
            common = {"out": args.out, "trials": args.trials, "first_trial": args.first_trial,
                      "evaluations": args.evaluations, "seed": args.seed, "rate_hz": args.rate_hz,
                      "sim": args.sim, "overrides": list(args.set)}
            if args.experiment == "table1":
                plan = ex.plan_table1(**common, algorithms=args.algorithms, spaces=args.spaces,
                                      policy=args.policy, study=args.study)
            else:
                plan = ex.plan_obstacle(**common, policies=args.policies, algorithm=args.algorithm)
            ex.check_plan_file(plan)
            plans = [plan]
    except (ConfigError, ValueError, OSError) as exc:
        print(f"sa-qd experiment: {exc}", file=sys.stderr)
        return 2

    if args.dry_run:
        for plan in plans:
            print("\n".join(ex.plan_lines(plan)))
            print(f"  command: {ex.command_line(plan)}")
        return 0

    evaluators: list[Any] = []

    def factory_for(plan: ex.Plan):
        def factory() -> Any:
            if not evaluators:
                evaluators.append(make_evaluator(args, plan.trials[0].config))
            return evaluators[0]
        return factory

    results: list[ex.TrialResult] = []
    rc = 0
    try:
        for plan in plans:
            if args.experiment != "resume":
                path = ex.write_plan(plan)
                print(f"{plan.experiment}: {len(plan.trials)} trial(s); plan in {path}", flush=True)
            else:
                print(f"{plan.experiment}: {len(plan.trials)} trial(s) from {plan.out / ex.PLAN_FILE}", flush=True)
            results += ex.run_plan(plan, factory_for(plan), progress=args.progress, plots=not args.no_plots)
    except KeyboardInterrupt:
        print("sa-qd experiment: interrupted; rerun the same command to resume", file=sys.stderr)
        rc = 130
    except RuntimeError as exc:  # no ROS workers
        print(f"sa-qd experiment: {exc}", file=sys.stderr)
        rc = 1
    finally:
        for ev in evaluators:
            close = getattr(ev, "close", None)
            if close is not None:
                close()
    if results:
        print()
        print(ex.format_results(results))
    bad = [r for r in results if r.action in ("conflict", "busy", "failed")]
    if bad and rc == 0:
        print(f"sa-qd experiment: {len(bad)} trial(s) not finished: "
              + ", ".join(f"{r.trial.label} ({r.action})" for r in bad), file=sys.stderr)
        rc = 1
    return rc
