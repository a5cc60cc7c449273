#!/usr/bin/env bash
# The paper's full experiments with the local transport on all cores, then the report:
#   table1:   3 behaviour spaces x 5 algorithms (MAP-Elites, CMA-ES, random, CMA-ME, CMA-MAE)
#             x 5 trials x 10,000 evaluations (75 runs, 750,000 evaluations)
#   obstacle: MAP-Elites, 20,000 evaluations per policy (ho, blend-timid, blend-timid-direct)
# Usage: scripts/experiment_full.sh [OUT_DIR]      (default runs/full; SA_QD_PROCS=N to set processes)
# Rerunning the same command skips finished trials and resumes an interrupted one.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[ -x "$ROOT/.venv/bin/sa-qd" ] || "$ROOT/scripts/setup.sh" >/dev/null
SA_QD="$ROOT/.venv/bin/sa-qd"
OUT="${1:-$ROOT/runs/full}"
PROCS="${SA_QD_PROCS:-$(nproc)}"
"$SA_QD" experiment table1 --trials 5 --evaluations 10000 --out "$OUT/table1" --transport local --procs "$PROCS"
"$SA_QD" experiment obstacle --evaluations 20000 --policies ho blend-timid blend-timid-direct --out "$OUT/obstacle" \
  --transport local --procs "$PROCS"
"$SA_QD" report "$OUT/table1" "$OUT/obstacle" --out "$OUT/report"
