#!/usr/bin/env bash
# The paper's experiments at the paper's budget (issue 12), one trial at a time, resumable,
# each finished trial's summary committed as it finishes:
#   table1: 3 spaces x MAP-Elites, CMA-ES, random (5 trials) + CMA-ME, CMA-MAE (3 trials), 10,000 each;
#   obstacle: MAP-Elites, 20,000 evaluations per policy.
# Run directories (logs, checkpoints, bags) go to runs/paper (not committed); the summaries
# (config.toml, progress.csv, archive.csv, elites.csv) to results/paper-budget/, committed.
# Killed at any point, the next call resumes the unfinished trial (sa-qd experiment resumes)
# and skips the finished ones. Usage: [PARTS="table1 obstacle"] [SUMMARY_REPO=DIR] scripts/paper_budget.sh [--no-commit]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SAQD="${SAQD:-$ROOT/.venv/bin/sa-qd}"
RUNS="${PAPER_RUNS:-runs/paper}"
# Summaries go into the checkout SUMMARY_REPO (default: this one), e.g. the main checkout while
# the runs execute a frozen copy of the code.
SUMMARY_REPO="${SUMMARY_REPO:-$ROOT}"
SUMMARY="$SUMMARY_REPO/results/paper-budget"
COMMIT=1
[ "${1:-}" = "--no-commit" ] && COMMIT=0
PROCS="${PROCS:-2}"

export_trial() {  # export_trial EXPERIMENT_DIR RELATIVE_TRIAL_DIR
  local src="$1/$2" dst="$SUMMARY/$(basename "$1")/$2"
  [ -f "$src/archive.csv" ] || return 0            # written only when the trial finished
  [ -f "$dst/archive.csv" ] && cmp -s "$src/archive.csv" "$dst/archive.csv" && return 0
  mkdir -p "$dst"
  cp "$src/config.toml" "$src/progress.csv" "$src/archive.csv" "$src/elites.csv" "$dst/"
  if [ "$COMMIT" = 1 ]; then
    for _ in 1 2 3 4 5; do
      git -C "$SUMMARY_REPO" add "$dst" && git -C "$SUMMARY_REPO" commit -q -m "paper budget: $(basename "$1") $2 finished (summary)" -- "$dst" && break
      sleep 2  # another git process holds the index lock
    done
  fi
  echo "[paper_budget] exported $dst"
}

run_cell() {  # run_cell EXPERIMENT OUT TRIAL ARGS...
  local exp=$1 out=$2 trial=$3; shift 3
  "$SAQD" experiment "$exp" --trials 1 --first-trial "$trial" --out "$out" --procs "$PROCS" --no-plots "$@"
  for d in "$out"/*/*/trial-"$trial"; do
    [ -d "$d" ] && export_trial "$out" "${d#"$out"/}"
  done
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
