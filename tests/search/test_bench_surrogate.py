"""scripts/benchmarks/bench_surrogate.py at a tiny size, on a real (small) run directory."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_bench_surrogate_prints_a_row_per_size(tmp_path):
    run = tmp_path / "run"
    small = ["--set", "surrogate.inner_iterations=3", "--set", "surrogate.n_emitters=2",
             "--set", "surrogate.batch_size=4", "--set", "surrogate.n_trees=4", "--set", "surrogate.round_size=10"]
    subprocess.run([sys.executable, "-m", "sa_qd_master.cli.main", "master", "--transport", "local", "--procs", "0",
                    "--algorithm", "random", "--space", "distance-variation", "--evaluations", "120", "--seed", "1",
                    "--rate", "10", "--out", str(run), "--no-progress", "--no-plots", *small],
                   check=True, timeout=600)
    bench = [sys.executable, str(ROOT / "scripts" / "benchmarks" / "bench_surrogate.py"), str(run),
             "--rows", "50", "120"]
    out = subprocess.run(bench, check=True, capture_output=True, text=True, timeout=600).stdout
    rows = [line.split() for line in out.splitlines() if line[:1].isdigit()]
    assert [r[0] for r in rows] == ["50", "120"]
    for r in rows:
        train, search, predict, queries, select, total = (float(r[1]), float(r[2]), float(r[3]), int(r[4]),
                                                         float(r[6]), float(r[7]))
        # the model search asks 3 iterations x 2 emitters x 4; the selection re-predicts its elites
        assert queries >= 3 * 2 * 4
        assert min(train, search, predict, select) >= 0 and predict <= search + 1e-3
        assert total == pytest.approx(train + search + select, abs=2e-3)
