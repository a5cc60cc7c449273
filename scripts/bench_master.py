#!/usr/bin/env python3
"""Master benchmarks, measured side by side in one run.

1. master overhead per evaluation: the search loop (archive, log with fsync, progress,
   checkpoints) driven by an evaluator that answers at once with the measures of a real
   scenario computed beforehand, so only the master's own work is timed;
2. evaluations/s with 1 and 2 ROS workers (real `sa-qd worker` processes, lockstep topics,
   no bags) and, for reference, the in-process pool with 1 and 2 processes;
3. optionally (--full K) the wall time, coverage and QD-score of one K-evaluation MAP-Elites
   trial (paper: 10,000), over the transport given by --full-transport.

Usage: scripts/bench_master.py [--n 120] [--rate 40] [--full 10000 --full-transport local]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sa_qd_worker.ros.processes import RosProcessGroup  # noqa: E402

SA_QD = [sys.executable, "-m", "sa_qd_master.cli.main"]


class _InstantEvaluator:
    """Answers every submission immediately (for the master-overhead figure)."""

    def __init__(self, results: list[dict]) -> None:
        self._results, self._ready, self._i = results, [], 0

    def capacity(self) -> int:
        return 4

    def submit(self, eval_id, scenario, options) -> None:
        from sa_qd_master.runs.evaluator import EvalOutcome

        res = self._results[self._i % len(self._results)]
        self._i += 1
        self._ready.append(EvalOutcome.from_result(eval_id, options.run_id, res, worker_id="instant"))

    def poll(self, timeout_s: float):
        out, self._ready = self._ready, []
        return out


def master_overhead(n: int, tmp: Path) -> float:
    from sa_qd_master.runs.config import RunConfig
    from sa_qd_master.runs.search_loop import run_search
    from sa_qd_worker.sim.episode import evaluate_scenario

    sample = [evaluate_scenario({"goals": [[0.05 + 0.01 * i, 0.1], [0.2, 0.15]], "human_goal": 0,
                                 "disturbances": [0.01 * (i % 5 - 2)] * 5, "obstacle": None}, {"rate_hz": 10})
              for i in range(10)]
    cfg = RunConfig(algorithm="map-elites", space="distance-variation", goals=2, evaluations=n, seed=0)
    t0 = time.perf_counter()
    run_search(cfg, _InstantEvaluator(sample), tmp / "overhead", progress=False, plots=False)
    return (time.perf_counter() - t0) / n


def run_master(args: list[str], env_group: RosProcessGroup | None) -> tuple[float, dict]:
    t0 = time.perf_counter()
    if env_group is None:
        subprocess.run([*SA_QD, "master", *args], check=True, capture_output=True)
    else:
        p = env_group.python("-m", "sa_qd_master.cli.main", "master", *args, name="master")
        out, _ = p.communicate()
        if p.returncode != 0:
            raise RuntimeError(out.decode(errors="replace"))
    wall = time.perf_counter() - t0
    out_dir = Path(args[args.index("--out") + 1])
    recs = [json.loads(x) for x in (out_dir / "evaluations.jsonl").read_text().splitlines() if x.strip()]
    return wall, {"n": len(recs)}


def ros_rate(n_workers: int, n: int, rate: float, tmp: Path) -> float:
    with RosProcessGroup(log_dir=tmp / f"log{n_workers}") as group:
        for i in range(n_workers):
            group.python("-m", "sa_qd_master.cli.main", "worker", "--id", f"b{i}", "--no-bags", name=f"w{i}",
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        out = tmp / f"ros{n_workers}"
        p = group.python("-m", "sa_qd_master.cli.main", "master", "--algorithm", "random", "--space",
                         "distance-variation", "--evaluations", str(n), "--seed", "0", "--rate", str(rate),
                         "--out", str(out), "--quiet", "--no-plots", "--wait-workers", str(n_workers), name="m")
        text, _ = p.communicate()
        if p.returncode != 0:
            raise RuntimeError(text.decode(errors="replace"))
        prog = (out / "progress.csv").read_text().splitlines()
        header = prog[0].split(",")
        last = dict(zip(header, prog[-1].split(","), strict=True))
        return n / float(last.get("elapsed_s", last.get("wall_time_s", "nan")))


def local_rate(procs: int, n: int, rate: float, tmp: Path) -> float:
    out = tmp / f"local{procs}"
    t0 = time.perf_counter()
    subprocess.run([*SA_QD, "master", "--transport", "local", "--procs", str(procs), "--algorithm", "random",
                    "--space", "distance-variation", "--evaluations", str(n), "--seed", "0", "--rate", str(rate),
                    "--out", str(out), "--quiet", "--no-plots"], check=True, capture_output=True)
    return n / (time.perf_counter() - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=120, help="evaluations per throughput run")
    ap.add_argument("--rate", type=float, default=40.0, help="control rate [Hz]")
    ap.add_argument("--full", type=int, default=0, help="also run one MAP-Elites trial of this many evaluations")
    ap.add_argument("--full-transport", choices=("local", "ros"), default="local")
    ap.add_argument("--full-out", default=None, help="run directory of the full trial (default: temporary)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="sa-qd-bench-") as d:
        tmp = Path(d)
        ov = master_overhead(1000, tmp)
        print(f"master overhead per evaluation (1,000 evaluations, instant answers): {ov * 1e3:.2f} ms")
        print(f"throughput, random search, {args.n} evaluations at {args.rate:g} Hz, no bags (eval/s):")
        r1, r2 = ros_rate(1, args.n, args.rate, tmp), ros_rate(2, args.n, args.rate, tmp)
        l1, l2 = local_rate(1, args.n, args.rate, tmp), local_rate(2, args.n, args.rate, tmp)
        print(f"  ROS workers (lockstep topics): 1 worker {r1:6.2f}   2 workers {r2:6.2f}   (x{r2 / r1:.2f})")
        print(f"  in-process pool:               1 proc   {l1:6.2f}   2 procs   {l2:6.2f}   (x{l2 / l1:.2f})")
        print(f"  ROS / in-process with 2:       {r2 / l2:.3f}")
        if args.full:
            out = Path(args.full_out) if args.full_out else tmp / "full"
            cmd = ["--algorithm", "map-elites", "--space", "distance-variation", "--goals", "2", "--evaluations",
                   str(args.full), "--seed", "0", "--rate", str(args.rate), "--out", str(out), "--quiet"]
            t0 = time.perf_counter()
            if args.full_transport == "local":
                subprocess.run([*SA_QD, "master", "--transport", "local", *cmd], check=True, capture_output=True)
            else:
                with RosProcessGroup(log_dir=tmp / "logfull") as group:
                    for i in range(2):
                        group.python("-m", "sa_qd_master.cli.main", "worker", "--id", f"f{i}", "--no-bags",
                                     name=f"fw{i}", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    p = group.python("-m", "sa_qd_master.cli.main", "master", *cmd, "--wait-workers", "2", name="fm")
                    text, _ = p.communicate()
                    if p.returncode != 0:
                        raise RuntimeError(text.decode(errors="replace"))
            wall = time.perf_counter() - t0
            prog = (out / "progress.csv").read_text().splitlines()
            last = dict(zip(prog[0].split(","), prog[-1].split(","), strict=True))
            print(f"full MAP-Elites trial ({args.full_transport}, distance-variation, 2 goals, {args.full} "
                  f"evaluations, {os.cpu_count()} cores): {wall / 60:.1f} min, coverage "
                  f"{float(last['coverage']):.1%}, QD-score {float(last['qd_score']):.0f} "
                  f"(paper: 63.0% / 11216)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
