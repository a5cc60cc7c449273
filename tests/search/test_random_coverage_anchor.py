"""scripts/studies/random_coverage_anchor.py at a tiny size: its no-episode random search reproduces
the committed episode trial's coverage (the script fails otherwise) and prints both regions."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_random_coverage_anchor_matches_the_committed_trial_and_prints_both_regions():
    script = ROOT / "scripts" / "studies" / "random_coverage_anchor.py"
    out = subprocess.run([sys.executable, str(script), "--trials", "1", "--evaluations", "1000"],
                         check=True, capture_output=True, text=True, timeout=600).stdout
    assert "seeds 0-0: equal to the committed episode trials' coverage at every checkpoint up to 1,000" in out
    # committed trial 0 covers 562 of 2,500 cells after 1,000 evaluations (its progress.csv)
    assert re.search(r"^sa-qd region, random, 1 seeds: 1,000: 22\.5 %$", out, re.M), out
    lab = re.search(r"^lab region, random, 1 seeds: 1,000: (\d+\.\d) %$", out, re.M)
    assert lab and 10.0 < float(lab.group(1)) < 40.0, out


def test_random_coverage_anchor_refuses_an_out_of_range_size():
    script = ROOT / "scripts" / "studies" / "random_coverage_anchor.py"
    proc = subprocess.run([sys.executable, str(script), "--trials", "0"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--trials in [1, 100]" in proc.stderr
