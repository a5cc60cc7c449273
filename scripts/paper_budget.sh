#!/usr/bin/env bash
# The paper's experiments at the paper's budget (issue 12), one trial at a time, resumable,
# each finished trial's summary exported as it finishes (and committed with --commit):
#   table1: 3 spaces x MAP-Elites, CMA-ES, random (5 trials) + CMA-ME, CMA-MAE (3 trials), 10,000 each;
#   obstacle: MAP-Elites, 20,000 evaluations per policy.
# Run directories (logs, checkpoints, bags) go to runs/paper (not committed); the summaries
# (sa_qd_master/runs/summary.py: config, progress, archive, elites, per-cell counts) to
# results/paper-budget/ (committed with --commit); `sa-qd report results/paper-budget/*` reads them.
# Killed at any point, the next call resumes the unfinished trial (sa-qd experiment resumes)
# and skips the finished ones. Usage: [PARTS="table1 obstacle"] [SUMMARY_REPO=DIR] scripts/paper_budget.sh [--commit]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SAQD="${SAQD:-$ROOT/.venv/bin/sa-qd}"
RUNS="${PAPER_RUNS:-runs/paper}"
# Summaries go into the checkout SUMMARY_REPO (default: this one), e.g. the main checkout while
# the runs execute a frozen copy of the code.
SUMMARY_REPO="${SUMMARY_REPO:-$ROOT}"
SUMMARY="$SUMMARY_REPO/results/paper-budget"
COMMIT=0  # --commit: commit each finished trial's summaries in SUMMARY_REPO (opt-in)
case "${1:-}" in
  "") ;;
  --commit) COMMIT=1 ;;
  --no-commit) echo "[paper_budget] --no-commit is deprecated: not committing is the default (--commit to commit)" >&2 ;;
  *) echo "paper_budget.sh: unknown argument ${1} (expected nothing or --commit)" >&2; exit 2 ;;
esac
PROCS="${PROCS:-2}"

BUDGET_NAME="paper budget"
# shellcheck source=export_trials.sh
. "$ROOT/scripts/export_trials.sh"

run_cell() {  # run_cell EXPERIMENT OUT TRIAL ARGS...
  local exp=$1 out=$2 trial=$3; shift 3
  "$SAQD" experiment "$exp" --trials 1 --first-trial "$trial" --out "$out" --procs "$PROCS" --no-plots "$@"
  export_trials "$out"
}

PARTS="${PARTS:-table1 obstacle}"  # which experiments, in order
case " $PARTS " in *" table1 "*)
for trial in 0 1 2 3 4; do
  run_cell table1 "$RUNS/table1" "$trial" --evaluations 10000 --algorithms map-elites cma-es random
  if [ "$trial" -lt 3 ]; then
    run_cell table1 "$RUNS/table1" "$trial" --evaluations 10000 --algorithms cma-me cma-mae
  fi
done ;;
esac
case " $PARTS " in *" obstacle "*) run_cell obstacle "$RUNS/obstacle" 0 --evaluations 20000 ;; esac
echo "[paper_budget] all trials finished; summaries in $SUMMARY"
