"""``sa-qd master``: run (or resume) a quality-diversity search over the workers."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import time
from pathlib import Path

from sa_qd_master.cli.shared_flags import add_transport_arguments, make_evaluator
from sa_qd_master.search.registry import ALGORITHM_NAMES
from sa_qd_worker.cli.flag_types import seconds


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="run configuration (TOML); flags below override it")
    p.add_argument("--algorithm", help=" | ".join(ALGORITHM_NAMES))
    p.add_argument("--space", help="distance-rationality | distance-variation | obstacle")
    p.add_argument("--goals", type=int, help="number of goals (2 or 3; 1 for obstacle)")
    p.add_argument("--evaluations", type=int, help="evaluation budget")
    p.add_argument("--seed", type=int, help="run seed")
    p.add_argument("--policy", help="ho | ho-nolinear | blend-timid | blend-aggressive | ... | external (the "
                                    "workers' own node: workers with --assist external, --transport ros)")
    p.add_argument("--rate", dest="rate_hz", type=float, help="control rate [Hz] (default: the worker's)")
    p.add_argument("--sim", help="kinematic | dynamic")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", default=None,
                   help="override any config key, e.g. --set map_elites.n_init=50 (repeatable)")
    p.add_argument("--out", metavar="DIR", help="run directory (default runs/<algorithm>-<space>-...)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its checkpoint")
    add_transport_arguments(p, default="ros")
    p.add_argument("--no-plots", action="store_true", help="skip heatmap.png / qd_score.png")
    p.add_argument("--quiet", action="store_true", help="no progress line or summary")
    p.add_argument("--progress-every", type=seconds(lo_open=True), default=10.0, metavar="S",
                   help="a progress line every S seconds when stderr is not a terminal (and on /rosout) "
                        "(default 10)")


def _default_out(cfg) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{cfg.algorithm}-{cfg.space}-{cfg.goals}g-s{cfg.seed}-{stamp}"


def run(args: argparse.Namespace) -> int:
    from sa_qd_master.runs.config import ConfigError, from_args, load_config

    values = {k: getattr(args, k) for k in ("config", "algorithm", "space", "goals", "evaluations",
                                             "seed", "policy", "rate_hz", "sim", "set")}
    try:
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
        if cfg.policy == "external" and args.transport == "local":
            raise ConfigError("policy external: the workers' own assistance node needs --transport ros "
                              "(workers started with --assist external)")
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
    stderr_handler.setLevel(logging.WARNING if args.quiet else logging.INFO)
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
                             resume=bool(args.resume), progress=not args.quiet, plots=not args.no_plots,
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
