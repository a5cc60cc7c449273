#!/usr/bin/env bash
# Start a master: scripts/master.sh --config FILE | --algorithm A --space S ... (see sa-qd master --help)
# Workers on other hosts must share ROS_DOMAIN_ID and be reachable (see README: scaling out).
set -euo pipefail
# This host only unless asked (README: several hosts): ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET widens it.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[ -x "$ROOT/.venv/bin/sa-qd" ] || "$ROOT/scripts/setup.sh" >/dev/null
exec "$ROOT/.venv/bin/sa-qd" master "$@"
