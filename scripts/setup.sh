#!/usr/bin/env bash
# Idempotent set-up of the sa-qd environment from a machine with only Python 3.11 on it.
#   1. create the virtual environment (.venv, or $SA_QD_VENV)
#   2. install the pinned packages (requirements.lock) and sa-qd itself (editable)
#   3. build the sa_qd_msgs (and tf2_msgs) rosidl interfaces from the wheels into the environment
#   4. check: import rclpy and the interfaces, one service call between two processes
#   5. Debian's chromium + chromium-driver for the explorer's browser test (root with apt only;
#      SA_QD_NO_BROWSER=1 skips)
# Each step is skipped when its inputs have not changed (stamp files in the venv).
# Usage: scripts/setup.sh [--force] [--relock]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SA_QD_VENV:-$ROOT/.venv}"
PY="$VENV/bin/python"
STAMPS="$VENV/.sa-qd-stamps"
FORCE=0
RELOCK=0
for arg in "$@"; do
  case "$arg" in
    --force) FORCE=1 ;;
    --relock) RELOCK=1 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (expected --force or --relock)" >&2; exit 2 ;;
  esac
done

STEP=""
fail() { echo "setup.sh: step '$STEP' failed: $*" >&2; exit 1; }
trap 'rc=$?; if [ $rc -ne 0 ] && [ -n "$STEP" ]; then echo "setup.sh: step \"$STEP\" failed (exit $rc); see the output above" >&2; fi' EXIT
say() { echo "[setup] $*"; }
hash_of() { cat "$@" | sha256sum | cut -d' ' -f1; }
up_to_date() { [ "$FORCE" = 0 ] && [ -f "$STAMPS/$1" ] && [ "$(cat "$STAMPS/$1")" = "$2" ]; }
stamp() { mkdir -p "$STAMPS"; echo "$2" > "$STAMPS/$1"; }

STEP="python"
PYTHON311="${PYTHON:-}"
if [ -z "$PYTHON311" ]; then
  for cand in python3.11 python3; do
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
      PYTHON311="$(command -v "$cand")"; break
    fi
  done
fi
[ -n "$PYTHON311" ] || fail "Python 3.11 not found (set PYTHON=/path/to/python3.11)"
command -v cmake >/dev/null 2>&1 || fail "cmake not found (needed to build sa_qd_msgs)"
command -v g++ >/dev/null 2>&1 || command -v c++ >/dev/null 2>&1 || fail "a C++ compiler (g++) is needed to build sa_qd_msgs"

STEP="venv"
if [ ! -x "$PY" ] || ! "$PY" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
  say "creating virtual environment $VENV"
  rm -rf "$VENV"
  "$PYTHON311" -m venv "$VENV" || fail "python -m venv $VENV"
fi

STEP="packages"
if [ "$RELOCK" = 1 ]; then
  say "re-resolving dependencies from pyproject.toml and rewriting requirements.lock"
  "$PY" -m pip install -q "$ROOT[build,dev]" >/dev/null || fail "pip install from pyproject.toml"
  "$PY" -m pip uninstall -q -y sa-qd
  "$PY" "$ROOT/scripts/write_lock.py" > "$ROOT/requirements.lock.tmp" || fail "writing requirements.lock"
  mv "$ROOT/requirements.lock.tmp" "$ROOT/requirements.lock"
  rm -f "$STAMPS/packages"
fi
PKG_HASH="$(hash_of "$ROOT/requirements.lock" "$ROOT/pyproject.toml")"
if up_to_date packages "$PKG_HASH" && "$PY" -c 'import sa_qd_master' 2>/dev/null; then
  say "packages up to date"
else
  say "installing pinned packages (requirements.lock)"
  "$PY" -m pip install -q --disable-pip-version-check -r "$ROOT/requirements.lock" \
    || fail "pip install -r requirements.lock"
  say "installing sa-qd (editable)"
  "$PY" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e "$ROOT" \
    || fail "pip install -e ."
  stamp packages "$PKG_HASH"
fi

STEP="interfaces"
# build_interfaces STAMP NAME SRC IMPORT: build the rosidl package NAME in SRC into the venv
# unless its sources and the packages are unchanged (stamp STAMP) and IMPORT works.
build_interfaces() {
  local stamp_name="$1" name="$2" src="$3" probe="$4"
  local hash
  hash="$(cd "$src" && find . -type f | sort | xargs cat | sha256sum | cut -d' ' -f1)-$PKG_HASH"
  if up_to_date "$stamp_name" "$hash" && (cd / && "$PY" -c "$probe" 2>/dev/null); then
    say "$name up to date"
    return
  fi
  say "building $name (rosidl) into $VENV"
  local build="$ROOT/build/$name" log="$ROOT/build/$name.log"
  rm -rf "$build"
  mkdir -p "$ROOT/build"
  { AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" cmake -S "$src" -B "$build" -DCMAKE_INSTALL_PREFIX="$VENV" \
      -DPython3_EXECUTABLE="$PY" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release \
    && cmake --build "$build" -j "$(nproc)" \
    && cmake --install "$build"; } > "$log" 2>&1 \
    || { tail -30 "$log" >&2; fail "cmake build of $name (full log: $log)"; }
  stamp "$stamp_name" "$hash"
}
build_interfaces interfaces sa_qd_msgs "$ROOT/sa_qd_msgs" 'from sa_qd_msgs.srv import EvaluateScenario'
# tf2_msgs has no pip wheel: its standard messages, built under their real name (same type hashes)
build_interfaces tf2_msgs tf2_msgs "$ROOT/interfaces/tf2_msgs" 'from tf2_msgs.msg import TFMessage'

STEP="check"
(cd / && "$PY" -c 'import rclpy, sa_qd_master, sa_qd_worker, sa_qd_assist
from sa_qd_msgs.srv import EvaluateScenario
from sa_qd_msgs.msg import Scenario, Scene, Belief, EvaluationResult
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray') \
  || fail "importing rclpy / sa_qd_msgs / the sa-qd packages"
"$PY" "$ROOT/scripts/checks/ros_selfcheck.py" || fail "a service call between two processes"

STEP="browser"
# The explorer's browser test (tests/report/test_explorer_browser.py) needs Debian's chromium and
# chromium-driver: installed here when missing, as root with apt; otherwise that test skips, saying why.
if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then
  say "chromium and chromedriver present"
elif [ "${SA_QD_NO_BROWSER:-0}" = 1 ]; then
  say "SA_QD_NO_BROWSER=1: chromium not installed (the browser test will skip)"
elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  say "installing chromium and chromium-driver (apt) for the explorer's browser test"
  mkdir -p "$ROOT/build"
  if ! { DEBIAN_FRONTEND=noninteractive apt-get update -qq \
         && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver; } \
       > "$ROOT/build/apt-browser.log" 2>&1; then
    say "apt could not install chromium (build/apt-browser.log): the browser test will skip"
  fi
else
  say "chromium or chromedriver missing and not root with apt: the browser test will skip"
fi
STEP=""
say "ready: $VENV (activate with: . $VENV/bin/activate)"
