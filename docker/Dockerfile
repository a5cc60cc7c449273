# sa-qd image: Python 3.11 + the pinned environment built by scripts/setup.sh.
# Not built or run on the development machines (no container engine there): kept thin,
# everything it does is scripts/setup.sh, which the test suite exercises.
FROM python:3.11-slim-bookworm
RUN apt-get update && apt-get install -y --no-install-recommends cmake g++ make git iproute2 \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/sa-qd
COPY . /opt/sa-qd
RUN scripts/setup.sh
ENV PATH=/opt/sa-qd/.venv/bin:$PATH
# Containers on one compose network discover each other by multicast on that network.
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
ENTRYPOINT ["sa-qd"]
CMD ["--help"]
