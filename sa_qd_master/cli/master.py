"""``sa-qd master``: run (or resume) a quality-diversity search over the workers."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import time
from pathlib import Path

from sa_qd_master.cli.evaluators import make_evaluator
from sa_qd_master.search.registry import ALGORITHM_NAMES
from sa_qd_worker.cli.flag_types import seconds
from sa_qd_worker.cli.shared_flags import add_policy_flag, add_progress_flag, add_sim_flag, add_transport_arguments

#: Why ``master`` defaults to ``--transport ros`` while ``experiment`` and ``evaluate`` default to
#: ``local`` (kept: scripts/master.sh and docker/compose.yaml start a master for ROS workers).
TRANSPORT_WHY = "the master drives ROS workers, e.g. scripts/master.sh, docker compose"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from sa_qd_master.runs.config import POLICIES
    from sa_qd_master.runs.experiment_plan import space_choices
    from sa_qd_master.search import spaces

    goal_counts = sorted({g for name in spaces.SPACE_NAMES for g in spaces.allowed_goals(name)})
    p.add_argument("--config", metavar="FILE", help="run configuration (TOML); flags below override it")
    p.add_argument("--study", metavar="FILE",
                   help="study file (TOML, docs/studies.md): the scene, user, measures and assessment; it sets "
                        "the space, goals, policy and rate (the run directory keeps a copy as study.toml)")
    p.add_argument("--algorithm", choices=ALGORITHM_NAMES, metavar="ALGORITHM",
                   help=f"search algorithm; one of: {', '.join(ALGORITHM_NAMES)}")
    p.add_argument("--space", choices=space_choices(), metavar="SPACE[-Ng]",
                   help=f"behaviour space: {', '.join(spaces.SPACE_NAMES)}, alone or with its number of goals "
                        "as in sa-qd experiment --spaces (distance-variation-3g = --space distance-variation "
                        "--goals 3)")
    p.add_argument("--goals", type=int, choices=goal_counts,
                   help="number of goals (2 or 3 for distance-*; 1 for obstacle; default the space's first)")
    p.add_argument("--evaluations", type=int, help="evaluation budget")
    p.add_argument("--seed", type=int, help="run seed")
    add_policy_flag(p, POLICIES, default=None,
                    help="assistance policy (external: the workers' own node; workers started with --policy "
                         "external, --transport ros)")
    p.add_argument("--rate", dest="rate_hz", type=float, help="control rate [Hz] (default: the worker's)")
    add_sim_flag(p, default=None)
    p.add_argument("--set", action="append", metavar="KEY=VALUE", default=None,
                   help="override any config key, e.g. --set map_elites.n_init=50 (repeatable)")
    p.add_argument("--out", metavar="DIR", help="run directory (default runs/<algorithm>-<space>-...)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its checkpoint")
    add_transport_arguments(p, default="ros", why=TRANSPORT_WHY)
    p.add_argument("--no-plots", action="store_true", help="skip heatmap.png / qd_score.png")
    add_progress_flag(p, default=True, what="progress line and summary (--no-progress: only warnings on stderr)",
                      why="one run, watched", old_quiet=True)
    p.add_argument("--progress-every", type=seconds(lo_open=True), default=10.0, metavar="S",
                   help="a progress line every S seconds when stderr is not a terminal (and on /rosout) "
                        "(default 10)")


def split_space(space: str | None, goals: int | None) -> tuple[str | None, int | None]:
    """``--space`` and ``--goals`` as (space, goals): ``distance-variation-3g`` is
    (``distance-variation``, 3).

    Raises:
        ValueError: the label's number of goals and ``--goals`` disagree.
    """
    from sa_qd_master.runs.experiment_plan import parse_space_label
    from sa_qd_master.search import spaces

    if space is None or space in spaces.SPACE_NAMES:
        return space, goals
    name, label_goals = parse_space_label(space, "--space")
    if goals is not None and goals != label_goals:
        raise ValueError(f"--space {space} has {label_goals} goals, --goals says {goals}")
    return name, label_goals


def _default_out(cfg) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{cfg.algorithm}-{cfg.space}-{cfg.goals}g-s{cfg.seed}-{stamp}"


def run(args: argparse.Namespace) -> int:
    from sa_qd_master.runs.config import ConfigError, from_args, load_config

    values = {k: getattr(args, k) for k in ("config", "study", "algorithm", "space", "goals", "evaluations",
                                             "seed", "policy", "rate_hz", "sim", "set")}
    try:
        values["space"], values["goals"] = split_space(args.space, args.goals)
        if args.resume:
            run_dir = Path(args.resume)
            if not (run_dir / "config.toml").is_file():
                raise ConfigError(f"--resume {run_dir}: not a run directory (no config.toml)")
            stored = load_config(run_dir / "config.toml")
            cfg = from_args(values, base=stored) if any(v is not None for v in values.values()) else stored
        else:
            cfg = from_args(values)
            run_dir = Path(args.out) if args.out else _default_out(cfg)
            if (run_dir / "config.toml").exists() or (run_dir / "evaluations.jsonl").exists():
                raise ConfigError(f"--out {run_dir}: already holds a run (use --resume {run_dir} to continue)")
        if args.procs is not None and args.procs < 0:
            raise ConfigError(f"--procs: expected >= 0, got {args.procs}")
        if cfg.study_spec is not None and args.transport == "ros":
            cfg.study_spec.check_runnable("ros")
        if cfg.policy == "external" and args.transport == "local":
            raise ConfigError("policy external: the workers' own assistance node needs --transport ros "
                              "(workers started with --policy external)")
    except (ConfigError, ValueError, OSError) as exc:
        print(f"sa-qd master: {exc}", file=sys.stderr)
        return 2

    from sa_qd_master.runs.run_dir import RunDirLockedError, RunDirWriteError
    from sa_qd_master.runs.search_loop import run_search

    # Messages of the master (workers joining / leaving, re-sends) on stderr, and over ROS on /rosout.
    log = logging.getLogger("sa_qd_master")
    log.setLevel(logging.INFO)
    stderr_handler = logging.StreamHandler(sys.stderr)
    stderr_handler.setFormatter(logging.Formatter("[sa-qd master %(asctime)s] %(levelname)s: %(message)s",
                                                  "%H:%M:%S"))
    stderr_handler.setLevel(logging.INFO if args.progress else logging.WARNING)
    handlers: list[logging.Handler] = [stderr_handler]
    log.addHandler(stderr_handler)
    try:
        evaluator = make_evaluator(args, cfg)
    except RuntimeError as exc:
        log.removeHandler(stderr_handler)
        print(f"sa-qd master: {exc}", file=sys.stderr)
        return 1
    sink = None
    if hasattr(evaluator, "rosout_handler"):  # the ROS transport: also on /rosout
        handlers.append(evaluator.rosout_handler())
        log.addHandler(handlers[-1])
        sink = evaluator.rosout
    # SIGTERM (docker stop, tini) ends the search like Ctrl-C: resumable, with the message below.
    previous_term = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        summary = run_search(None if args.resume and cfg is None else cfg, evaluator, run_dir,
                             resume=bool(args.resume), progress=args.progress, plots=not args.no_plots,
                             progress_every_s=args.progress_every, progress_sink=sink)
    except KeyboardInterrupt:
        print(f"sa-qd master: interrupted; continue with: sa-qd master --resume {run_dir}", file=sys.stderr)
        return 130
    except (RunDirLockedError, OSError) as exc:  # another writer; a full disk (the run stays resumable)
        hint = f"; continue with: sa-qd master --resume {run_dir}" if isinstance(exc, RunDirWriteError) else ""
        print(f"sa-qd master: {exc}{hint}", file=sys.stderr)
        return 2
    except (ValueError, FileExistsError, FileNotFoundError, RuntimeError) as exc:
        print(f"sa-qd master: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous_term)
        for handler in handlers:
            log.removeHandler(handler)
        close = getattr(evaluator, "close", None)
        if close is not None:
            close()
    print(f"results: {summary.run_dir}  (evaluations.jsonl, archive.csv, elites.csv, heatmap.png, qd_score.png)")
    return 0
