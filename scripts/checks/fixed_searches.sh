#!/usr/bin/env bash
# Fixed-seed searches, one per algorithm (plus the rationality and obstacle spaces), in-process
# on one process, so two code versions can be compared with scripts/checks/compare_runs.py.
# Usage: [FIXED_SEARCHES_EVALUATIONS=N] scripts/checks/fixed_searches.sh OUTDIR [SA_QD_COMMAND]
#   (default command .venv/bin/sa-qd; N: every search's budget instead of 200 / 150, e.g. a smoke test's)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OUT=${1:?usage: fixed_searches.sh OUTDIR [SA_QD_COMMAND]}
SAQD=${2:-$ROOT/.venv/bin/sa-qd}
mkdir -p "$OUT"
run() { name=$1; shift; $SAQD master "$@" --transport local --procs 1 --out "$OUT/$name" --no-progress --no-plots; }
for a in map-elites cma-es random cma-me cma-mae; do
  run "$a" --algorithm "$a" --space distance-variation --goals 2 --evaluations "${FIXED_SEARCHES_EVALUATIONS:-200}" --seed 7
done
run me-rat --algorithm map-elites --space distance-rationality --goals 2 --evaluations "${FIXED_SEARCHES_EVALUATIONS:-150}" --seed 3
run obst --algorithm map-elites --space obstacle --goals 1 --policy blend-timid --evaluations "${FIXED_SEARCHES_EVALUATIONS:-150}" --seed 5
