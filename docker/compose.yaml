# A master and N workers on one network (Debian's docker-compose v1 or the compose plugin):
#   SA_QD_RUNS=$PWD/runs docker-compose -f docker/compose.yaml up --scale worker=3
# DDS discovery stays on the compose network (each container's only interface besides lo);
# ROS_DOMAIN_ID separates searches. Results and bags go to $SA_QD_RUNS (mounted at /runs,
# writable by uid 10001, or set SA_QD_USER=$(id -u):$(id -g)); each `up` starts a new run
# directory /runs/<SA_QD_RUN, default demo-<UTC time>>. Scripted, with a kill: scripts/docker_check.sh
x-sa-qd: &sa-qd
  image: "${SA_QD_IMAGE:-sa-qd:latest}"
  user: "${SA_QD_USER:-10001:10001}"
  environment:
    ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-17}"
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
    SA_QD_RUN: "${SA_QD_RUN:-}"
    SA_QD_CONFIG: "${SA_QD_CONFIG:-/opt/sa-qd/examples/configs/demo.toml}"
    SA_QD_WAIT_WORKERS: "${SA_QD_WAIT_WORKERS:-1}"
    SA_QD_MASTER_ARGS: "${SA_QD_MASTER_ARGS:-}"
  volumes: ["${SA_QD_RUNS:-../runs}:/runs"]
  networks: [sa_qd]

services:
  worker:
    <<: *sa-qd
    build:
      context: ..
      dockerfile: docker/Dockerfile
      network: host  # apt in a plain Debian base image
      args: { BASE: "${SA_QD_BASE:-python:3.11-slim-bookworm}" }
    command: ["worker", "--bag-dir", "/runs/bags"]
  master:
    <<: *sa-qd
    entrypoint:
      - /usr/bin/tini
      - "--"
      - sh
      - "-c"
      - >-
        exec sa-qd master --config "$$SA_QD_CONFIG" --wait-workers "$$SA_QD_WAIT_WORKERS" --wait-timeout 120
        --out "/runs/$${SA_QD_RUN:-demo-$$(date -u +%Y%m%d-%H%M%S)}" $$SA_QD_MASTER_ARGS

networks:
  sa_qd: {}
