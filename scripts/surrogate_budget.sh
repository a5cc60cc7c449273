#!/usr/bin/env bash
# Issue 21's runs at the lab's budget (10,000 real evaluations per trial), one trial at a
# time, resumable, each finished trial's summary exported as it finishes (committed with
# --commit), in priority order:
#   1. surrogate, BC1 & BC2 with 2 goals (distance-variation-2g), trials 0-4
#   2. cma-mae-lab (the lab's CMA-MAE settings), distance-variation-2g, trials 0-2
#   3. surrogate, distance-rationality-2g and distance-variation-3g, trials 0-2
#   4. cma-mae-lab, distance-rationality-2g and distance-variation-3g, trials 0-2
#   5. distance-variation-2g trials 3-4 of cma-mae-lab, cma-mae and cma-me (trials 0-2 of the
#      last two are results/paper-budget's)
# Run directories go to runs/surrogate (not committed), summaries to
# results/surrogate-budget/ (committed with --commit). Killed at any point, the next call resumes the
# unfinished trial and skips the finished ones (a committed summary counts as finished).
# Usage: [SUMMARY_REPO=DIR] [STEPS="1 2 3 4 5"] scripts/surrogate_budget.sh [--commit]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SAQD="${SAQD:-$ROOT/.venv/bin/sa-qd}"
RUNS="${SURROGATE_RUNS:-runs/surrogate}"
SUMMARY_REPO="${SUMMARY_REPO:-$ROOT}"
SUMMARY="$SUMMARY_REPO/results/surrogate-budget"
COMMIT=0  # --commit: commit each finished trial's summaries in SUMMARY_REPO (opt-in)
case "${1:-}" in
  "") ;;
  --commit) COMMIT=1 ;;
  --no-commit) echo "[surrogate_budget] --no-commit is deprecated: not committing is the default (--commit to commit)" >&2 ;;
  *) echo "surrogate_budget.sh: unknown argument ${1} (expected nothing or --commit)" >&2; exit 2 ;;
esac
PROCS="${PROCS:-2}"
STEPS="${STEPS:-1 2 3 4 5}"

BUDGET_NAME="surrogate budget"
# shellcheck source=export_trials.sh
. "$ROOT/scripts/export_trials.sh"

run_cell() {  # run_cell SPACE ALGORITHM TRIAL
  # A trial whose summary is committed is finished, even when its run directory is gone
  # (a fresh checkout holds results/ but not runs/).
  if [ -d "$SUMMARY/table1/$1/$2/trial-$3" ]; then
    echo "[surrogate_budget] $1 $2 trial-$3: summary committed, skipped"; return 0
  fi
  "$SAQD" experiment table1 --trials 1 --first-trial "$3" --out "$RUNS/table1" --procs "$PROCS" \
    --no-plots --evaluations 10000 --spaces "$1" --algorithms "$2"
  export_trials "$RUNS/table1"
}

for step in $STEPS; do
  case $step in
    1) for t in 0 1 2 3 4; do run_cell distance-variation-2g surrogate $t; done ;;
    2) for t in 0 1 2; do run_cell distance-variation-2g cma-mae-lab $t; done ;;
    3) for t in 0 1 2; do for s in distance-rationality-2g distance-variation-3g; do
         run_cell $s surrogate $t; done; done ;;
    4) for t in 0 1 2; do for s in distance-rationality-2g distance-variation-3g; do
         run_cell $s cma-mae-lab $t; done; done ;;
    5) for t in 3 4; do for a in cma-mae-lab cma-mae cma-me; do
         run_cell distance-variation-2g $a $t; done; done ;;
  esac
done
echo "[surrogate_budget] all trials finished; summaries in $SUMMARY"
