# A master and N workers:  docker compose -f docker/compose.yaml up --scale worker=4
# Results land in ./runs (mounted). ROS_DOMAIN_ID isolates this search from others.
services:
  worker:
    build: { context: .., dockerfile: docker/Dockerfile }
    command: ["worker", "--bag-dir", "/runs/bags"]
    environment: { ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-17}" }
    volumes: ["../runs:/runs"]
  master:
    build: { context: .., dockerfile: docker/Dockerfile }
    command: ["master", "--config", "/opt/sa-qd/examples/configs/demo.toml",
              "--out", "/runs/compose-demo", "--wait-workers", "1"]
    environment: { ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-17}" }
    volumes: ["../runs:/runs"]
    depends_on: [worker]
