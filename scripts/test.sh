#!/usr/bin/env bash
# The sa-qd test command: set up if needed, lint, then the whole test suite (what CI runs).
# --fast (first argument): the edit-run loop, without the tests marked slow and the ROS
# process tests (marked ros). Other arguments go to pytest (e.g. scripts/test.sh -k arm -x).
set -euo pipefail
SELECT=()
if [ "${1:-}" = "--fast" ]; then
  shift
  SELECT=(-m "not slow and not ros")
fi
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SA_QD_VENV:-$ROOT/.venv}"
"$ROOT/scripts/setup.sh"
cd "$ROOT"
echo "[test] ruff"
"$VENV/bin/ruff" check .
REPORT="$(mktemp -d)/junit.xml"
echo "[test] pytest"
set +e
"$VENV/bin/python" -m pytest -p no:cacheprovider --junitxml="$REPORT" ${SELECT[@]+"${SELECT[@]}"} "$@"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  [ $rc -eq 5 ] && echo "[test] pytest collected no tests: failing" >&2
  exit $rc
fi
# A green run must have executed tests: count them from the JUnit report.
"$VENV/bin/python" - "$REPORT" <<'PY'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
suites = [root] if root.tag == "testsuite" else list(root)
tests = sum(int(s.get("tests", 0)) for s in suites)
skipped = sum(int(s.get("skipped", 0)) for s in suites)
failed = sum(int(s.get("failures", 0)) + int(s.get("errors", 0)) for s in suites)
ran = tests - skipped
print(f"[test] {ran} tests ran, {skipped} skipped, {failed} failed")
if ran == 0 or failed:
    sys.exit("[test] no test executed: failing" if ran == 0 else "[test] failures")
PY
