#!/usr/bin/env bash
# Build the sa-qd image and check a scaled-out search in containers (docker/compose.yaml):
# a master and N worker containers on one network; mid-run one worker container is killed and a
# new one added; then the run must hold exactly the budget's evaluation ids, once each, every
# elite's bag must open, and the evaluations must be spread over the workers.
#   scripts/docker_check.sh [--workers N] [--evaluations N] [--no-kill]
# Environment: SA_QD_BASE (base image; default python:3.11-slim-bookworm if present or pullable,
# else a Debian bookworm image made here with debootstrap: sa-qd-base:bookworm), SA_QD_VENV (the
# Python whose pip downloads the wheelhouse; default .venv), DEBIAN_MIRROR. Ends every container
# and network it started; images (and docker/wheelhouse) stay cached.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORKERS=3
EVALS=300
KILL=1
while [ $# -gt 0 ]; do
  case "$1" in
    --workers) WORKERS="$2"; shift ;;
    --evaluations) EVALS="$2"; shift ;;
    --no-kill) KILL=0 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "docker_check.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
say() { echo "[docker-check $(date +%H:%M:%S)] $*"; }
die() { echo "docker_check.sh: $*" >&2; exit 1; }
now() { date +%s.%N; }
since() { python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$1" "$(now)"; }

command -v docker >/dev/null && docker info >/dev/null 2>&1 || die "no container engine (docker info failed)"
if docker compose version >/dev/null 2>&1; then COMPOSE=(docker compose); elif command -v docker-compose >/dev/null; then
  COMPOSE=(docker-compose); else die "neither 'docker compose' nor docker-compose found"; fi

# 1. the wheelhouse: the pinned wheels, downloaded (built, for sdists) by the host's pip and its config
PY="${SA_QD_VENV:-$ROOT/.venv}/bin/python"
[ -x "$PY" ] || PY="$(command -v python3.11 || command -v python3)"
WHEELS="$ROOT/docker/wheelhouse"
LOCK_HASH="$(sha256sum "$ROOT/requirements.lock" | cut -d' ' -f1)"
if [ "$(cat "$WHEELS/.lock-hash" 2>/dev/null)" != "$LOCK_HASH" ]; then
  say "wheelhouse: $PY -m pip wheel -r requirements.lock -w docker/wheelhouse"
  t0=$(now)
  "$PY" -m pip wheel -q --disable-pip-version-check -r "$ROOT/requirements.lock" -w "$WHEELS" 2>&1 \
    | grep -v "is ignored: it is neither a file nor a directory" || true
  [ "$(ls "$WHEELS"/*.whl 2>/dev/null | wc -l)" -ge "$(grep -c '==' "$ROOT/requirements.lock")" ] \
    || die "wheelhouse incomplete (see pip's output above)"
  echo "$LOCK_HASH" > "$WHEELS/.lock-hash"
  say "wheelhouse ready in $(since "$t0") s ($(du -sh "$WHEELS" | cut -f1))"
fi

# 2. the base image: the public Python image when it is there or can be pulled, else Debian's packages
BASE="${SA_QD_BASE:-}"
if [ -z "$BASE" ]; then
  if docker image inspect python:3.11-slim-bookworm >/dev/null 2>&1 || \
      timeout 60 docker pull -q python:3.11-slim-bookworm >/dev/null 2>&1; then
    BASE=python:3.11-slim-bookworm
  else
    BASE=sa-qd-base:bookworm
  fi
fi
if [ "$BASE" = sa-qd-base:bookworm ] && ! docker image inspect "$BASE" >/dev/null 2>&1; then
  command -v debootstrap >/dev/null || die "no base image: install debootstrap (apt-get install debootstrap) or set SA_QD_BASE"
  MIRROR="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
  say "base image: debootstrap --variant=minbase bookworm ($MIRROR) | docker import"
  t0=$(now)
  DIR="$(mktemp -d)"
  debootstrap --variant=minbase bookworm "$DIR" "$MIRROR" > "$DIR.log" 2>&1 || { tail "$DIR.log" >&2; die "debootstrap failed"; }
  rm -rf "$DIR"/var/cache/apt/archives/*.deb "$DIR"/var/lib/apt/lists/*
  tar -C "$DIR" -c . | docker import - "$BASE" >/dev/null
  rm -rf "$DIR" "$DIR.log"
  say "base image $BASE made in $(since "$t0") s"
fi

# 3. the image
IMAGE="${SA_QD_IMAGE:-sa-qd:latest}"
say "docker build -f docker/Dockerfile --build-arg BASE=$BASE --network host -t $IMAGE ."
t0=$(now)
BUILD_LOG="$(mktemp)"
docker build -f "$ROOT/docker/Dockerfile" --build-arg "BASE=$BASE" --network host -t "$IMAGE" "$ROOT" > "$BUILD_LOG" 2>&1 \
  || { tail -30 "$BUILD_LOG" >&2; die "docker build failed (log: $BUILD_LOG)"; }
rm -f "$BUILD_LOG"
say "built in $(since "$t0") s; image size $(docker image inspect -f '{{.Size}}' "$IMAGE" | awk '{printf "%.2f GB", $1/1e9}')"

# 4. the run: a master and N workers (docker/compose.yaml), one killed and one added mid-run
PROJECT="sa-qd-check-$$"
RUNS="${SA_QD_RUNS:-$ROOT/runs/docker-check-$(date +%Y%m%d-%H%M%S)}"
mkdir -p "$RUNS"
[ "$(id -u)" = 0 ] && chown 10001:10001 "$RUNS"
export SA_QD_RUNS="$RUNS" SA_QD_IMAGE="$IMAGE" SA_QD_BASE="$BASE" SA_QD_RUN=run
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 101 ))}" SA_QD_WAIT_WORKERS="$WORKERS"
[ "$(id -u)" = 0 ] || export SA_QD_USER="$(id -u):$(id -g)"
export SA_QD_MASTER_ARGS="--evaluations $EVALS --progress-every 10"
DC=("${COMPOSE[@]}" -p "$PROJECT" -f "$ROOT/docker/compose.yaml")
LOGS="$RUNS/logs"
mkdir -p "$LOGS"
cleanup() {
  "${DC[@]}" logs --no-color -t > "$LOGS/compose.log" 2>&1 || true
  "${DC[@]}" down -v --remove-orphans -t 5 >/dev/null 2>&1 || true
  for c in $(docker ps -aq --filter "label=com.docker.compose.project=$PROJECT"); do docker rm -f "$c" >/dev/null 2>&1 || true; done
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
RUN="$RUNS/run"
say "${DC[*]} up -d --scale worker=$WORKERS (ROS_DOMAIN_ID=$ROS_DOMAIN_ID, runs: $RUNS)"
"${DC[@]}" up -d --no-build --scale "worker=$WORKERS" >/dev/null 2>&1 || { "${DC[@]}" up -d --no-build --scale "worker=$WORKERS"; die "compose up failed"; }
T_START=$(now)
count() { [ -f "$RUN/evaluations.jsonl" ] && grep -c . "$RUN/evaluations.jsonl" || echo 0; }
master_id() { "${DC[@]}" ps -q master; }
running() { [ "$(docker inspect -f '{{.State.Running}}' "$(master_id)" 2>/dev/null)" = true ]; }
wait_for() {  # wait_for N TIMEOUT: until N evaluations are recorded (or the master ends)
  local deadline=$((SECONDS + $2))
  while [ "$(count)" -lt "$1" ] && running; do
    [ $SECONDS -lt $deadline ] || die "fewer than $1 evaluations after $2 s"
    sleep 1
  done
}
if [ "$KILL" = 1 ]; then
  wait_for $((EVALS / 3)) 900
  VICTIM="$(docker ps -q --filter "label=com.docker.compose.project=$PROJECT" \
    --filter "label=com.docker.compose.service=worker" | head -1)"
  VICTIM_HOST="$(docker inspect -f '{{.Config.Hostname}}' "$VICTIM")"
  say "$(count) evaluations recorded; docker kill worker container $VICTIM_HOST"
  T_KILL_ISO="$(date -u +%Y-%m-%dT%H:%M:%S.%NZ)"
  T_KILL=$(now)
  docker kill "$VICTIM" >/dev/null
  docker logs "$VICTIM" > "$LOGS/killed-worker-$VICTIM_HOST.log" 2>&1 || true
  docker rm "$VICTIM" >/dev/null
  "${DC[@]}" up -d --no-build --no-recreate --scale "worker=$WORKERS" >/dev/null 2>&1
  say "a new worker container added ($(since "$T_KILL") s after the kill)"
fi
docker wait "$(master_id)" > "$LOGS/master.rc"
RC="$(cat "$LOGS/master.rc")"
WALL="$(since "$T_START")"
docker logs -t "$(master_id)" > "$LOGS/master.log" 2>&1 || true
[ "$RC" = 0 ] || { tail -30 "$LOGS/master.log" >&2; die "the master exited with $RC"; }
say "master done in $WALL s (up to its exit, including start-up): $(grep -o 'map-elites on .*' "$LOGS/master.log" | tail -1)"
if [ "$KILL" = 1 ]; then
  # The master's line "worker <id> left the graph; re-sending ..." (docker log time stamps) minus the kill.
  DROP_LINE="$(grep -E "worker [^ ]*$VICTIM_HOST[^ ]* (left the graph|not ready for)" "$LOGS/master.log" | head -1)"
  T_DROP_ISO="$(echo "$DROP_LINE" | cut -d' ' -f1)"
  [ -n "$T_DROP_ISO" ] || die "the master never noticed the killed worker"
  say "kill-to-re-send: $(python3 -c "import sys, datetime as d
p = lambda s: d.datetime.fromisoformat(s.rstrip('Z')[:26])
print(f'{(p(sys.argv[2]) - p(sys.argv[1])).total_seconds():.2f} s')" "$T_KILL_ISO" "$T_DROP_ISO") \
($(echo "$DROP_LINE" | cut -d' ' -f2-))"
fi

# 5. the checks, inside the image (rosbags is there): ids, bags, spread over the workers
docker run --rm -i --user "${SA_QD_USER:-10001:10001}" -v "$RUNS:/runs" --entrypoint python "$IMAGE" - "$EVALS" "$WORKERS" "$KILL" <<'PY'
import csv, json, sys
from collections import Counter
from pathlib import Path

from rosbags.highlevel import AnyReader

n, workers, killed = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1"
run = Path("/runs/run")
recs = [json.loads(line) for line in (run / "evaluations.jsonl").read_text().splitlines() if line.strip()]
ids = [r["id"] for r in recs]
assert len(ids) == n and sorted(ids) == list(range(n)), f"ids: {len(ids)} lines, {len(set(ids))} unique, expected {n}"
print(f"[check] {n} evaluation ids, each exactly once")
elites = list(csv.DictReader((run / "elites.csv").open()))
counts = []
for e in elites:
    with AnyReader([Path(e["bag_path"])]) as reader:
        counts.append(reader.message_count)
        assert counts[-1] > 0 and reader.topics, e["bag_path"]
print(f"[check] all {len(elites)} elite bags open (rosbags AnyReader; {min(counts)}-{max(counts)} messages each)")
per = Counter(r["worker"] for r in recs)
print("[check] evaluations per worker: " + ", ".join(f"{w} {k}" for w, k in sorted(per.items())))
expect = workers + (1 if killed else 0)
assert len(per) == expect, f"{len(per)} workers answered, expected {expect}"
assert min(per.values()) >= 1
print(f"[check] spread over {len(per)} workers" + (" (one killed mid-run, one added)" if killed else ""))
import re
m = re.findall(r"(\d+) evaluations, coverage .*?, ([\d.]+) s, \d+ retries", Path("/runs/logs/master.log").read_text())
if m:
    print(f"[check] {int(m[-1][0]) / float(m[-1][1]):.2f} evaluations/s with {workers} worker container(s) "
          f"({m[-1][0]} in {m[-1][1]} s, the master's search time)")
PY
say "OK: $RUN (logs: $LOGS)"
