#!/usr/bin/env bash
# Start a master: scripts/master.sh --config FILE | --algorithm A --space S ... (see sa-qd master --help)
# Workers on other hosts must share ROS_DOMAIN_ID and be reachable (see README: scaling out).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[ -x "$ROOT/.venv/bin/sa-qd" ] || "$ROOT/scripts/setup.sh" >/dev/null
exec "$ROOT/.venv/bin/sa-qd" master "$@"
