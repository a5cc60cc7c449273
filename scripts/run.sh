#!/usr/bin/env bash
# The main job: a master and two workers on this machine, a small default search.
#   scripts/run.sh [OUT_DIR] [extra sa-qd master flags, e.g. --evaluations 1000]
# Sets up on first use, starts 2 workers (bags under OUT_DIR/bags), runs the master with
# examples/configs/demo.toml, prints where the results are and ends every process it started.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >/dev/null || { echo "run.sh: set-up failed; run scripts/setup.sh to see why" >&2; exit 1; }
SA_QD="$ROOT/.venv/bin/sa-qd"
OUT="${1:-$ROOT/runs/demo-$(date +%Y%m%d-%H%M%S)}"
[ $# -gt 0 ] && shift
if [ -e "$OUT/config.toml" ]; then
  echo "run.sh: $OUT already holds files; pick another directory or resume with: $SA_QD master --resume $OUT" >&2
  exit 2
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 1 ))}"
LOGS="$(mktemp -d)"
export ROS_LOG_DIR="$LOGS/ros"
PIDS=()
cleanup() {
  # End every process started here, by pid: SIGTERM (workers shut down cleanly; the master's
  # log and checkpoint are crash-safe, so a killed run resumes), then SIGKILL after 5 s.
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  "$ROOT/.venv/bin/python" -m sa_qd_worker.ros.processes --clean-shm >/dev/null 2>&1 || true
  rm -rf "$LOGS"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
for i in 1 2; do
  "$SA_QD" worker --id "run$i" --bag-dir "$OUT/bags/w$i" > "$LOGS/worker$i.log" 2>&1 &
  PIDS+=("$!")
done
echo "[run] 2 workers starting (ROS_DOMAIN_ID=$ROS_DOMAIN_ID); master: examples/configs/demo.toml"
# The master runs in the background so that a signal to this script is handled at once
# (bash runs traps only between foreground commands).
"$SA_QD" master --config "$ROOT/examples/configs/demo.toml" --out "$OUT" --wait-workers 2 "$@" &
MASTER=$!
PIDS+=("$MASTER")
set +e
wait "$MASTER"
rc=$?
set -e
if [ $rc -gt 128 ]; then
  echo "[run] interrupted; continue the search with: $SA_QD master --resume $OUT (and workers: scripts/worker.sh)" >&2
  exit $rc
fi
if [ $rc -ne 0 ]; then
  echo "[run] the master failed (exit $rc); worker logs:" >&2
  tail -n 20 "$LOGS"/worker*.log >&2 || true
  exit $rc
fi
echo "[run] results in $OUT"
echo "[run]   archive heatmap: $OUT/heatmap.png   QD-score curve: $OUT/qd_score.png"
echo "[run]   elites and their bags: $OUT/elites.csv   every evaluation: $OUT/evaluations.jsonl"
echo "[run]   bags (one per evaluation): $OUT/bags/   replay one: $SA_QD replay BAG"
