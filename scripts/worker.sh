#!/usr/bin/env bash
# Start an sa-qd ROS 2 worker: scripts/worker.sh [--id ID] [--policy ho|...|external] [...]
# (all arguments go to `sa-qd worker`; see `sa-qd worker --help` and docs/topics.md).
# Runs scripts/setup.sh (quietly) first when the virtual environment is missing.
set -euo pipefail
# This host only unless asked (README: several hosts): ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET widens it.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SA_QD_VENV:-$ROOT/.venv}"
if [ ! -x "$VENV/bin/sa-qd" ]; then
  "$ROOT/scripts/setup.sh" >/dev/null || { echo "worker.sh: scripts/setup.sh failed" >&2; exit 1; }
fi
exec "$VENV/bin/sa-qd" worker "$@"
