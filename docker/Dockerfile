# sa-qd image: Python 3.11, the pinned environment (requirements.lock) installed offline from a
# wheelhouse, sa_qd_msgs and tf2_msgs built inside, tini as PID 1, a non-root user.
#
#   scripts/docker_check.sh makes the wheelhouse and builds; by hand:
#   python -m pip wheel -r requirements.lock -w docker/wheelhouse        # on the host, with its pip config
#   docker build -f docker/Dockerfile -t sa-qd .                         # BASE: python:3.11-slim-bookworm
#   docker build -f docker/Dockerfile --build-arg BASE=sa-qd-base:bookworm --network host -t sa-qd .
#       (BASE: any Debian bookworm image, e.g. one made with debootstrap where Docker Hub is unreachable;
#        apt then installs python3 3.11 in it.)
# Layers: apt, then the wheels (requirements.lock), then sa_qd_msgs, then the sources: a source change
# rebuilds only the last, small layers. The wheelhouse stays in the build stage (not in the image).
ARG BASE=python:3.11-slim-bookworm

FROM ${BASE} AS build
ARG DEBIAN_FRONTEND=noninteractive
# The public Python image has python3.11 in /usr/local; a plain Debian image gets Debian's 3.11.
RUN apt-get update \
    && apt-get install -y --no-install-recommends cmake g++ make \
       $(command -v python3.11 >/dev/null || echo python3 python3-dev python3-venv) \
    && rm -rf /var/lib/apt/lists/*
ENV VENV=/opt/sa-qd/.venv
RUN python3 -m venv "$VENV"
COPY requirements.lock /opt/sa-qd/requirements.lock
COPY docker/wheelhouse /wheelhouse
# scripts/setup.sh's "packages" step, offline.
RUN "$VENV/bin/pip" install -q --no-cache-dir --disable-pip-version-check --no-index --find-links /wheelhouse \
    -r /opt/sa-qd/requirements.lock
# scripts/setup.sh's "interfaces" step: sa_qd_msgs (rosidl) into the environment.
COPY sa_qd_msgs /opt/sa-qd/sa_qd_msgs
RUN export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" \
    && cmake -S /opt/sa-qd/sa_qd_msgs -B /tmp/build -DCMAKE_INSTALL_PREFIX="$VENV" \
       -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release > /tmp/cmake.log \
    && cmake --build /tmp/build -j "$(nproc)" >> /tmp/cmake.log \
    && cmake --install /tmp/build >> /tmp/cmake.log \
    || { tail -40 /tmp/cmake.log; exit 1; }
# ... and tf2_msgs (no wheel; built from its definition, as scripts/setup.sh does).
COPY interfaces /opt/sa-qd/interfaces
RUN export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" \
    && cmake -S /opt/sa-qd/interfaces/tf2_msgs -B /tmp/build-tf2 -DCMAKE_INSTALL_PREFIX="$VENV" \
       -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release > /tmp/cmake-tf2.log \
    && cmake --build /tmp/build-tf2 -j "$(nproc)" >> /tmp/cmake-tf2.log \
    && cmake --install /tmp/build-tf2 >> /tmp/cmake-tf2.log \
    || { tail -40 /tmp/cmake-tf2.log; exit 1; }

FROM ${BASE}
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update \
    && apt-get install -y --no-install-recommends tini $(command -v python3.11 >/dev/null || echo python3) \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 10001 --user-group sa-qd \
    && mkdir -p /runs && chown sa-qd:sa-qd /runs
COPY --from=build /opt/sa-qd/.venv /opt/sa-qd/.venv
WORKDIR /opt/sa-qd
COPY pyproject.toml README.md ./
COPY sa_qd_assist sa_qd_assist
COPY sa_qd_worker sa_qd_worker
COPY sa_qd_master sa_qd_master
COPY scripts scripts
COPY examples examples
# scripts/setup.sh's editable install and "check" step (the service-call check: scripts/docker_check.sh).
RUN .venv/bin/pip install -q --no-cache-dir --disable-pip-version-check --no-deps --no-build-isolation -e . \
    && cd / && /opt/sa-qd/.venv/bin/python -c 'import rclpy, sa_qd_master, sa_qd_worker, sa_qd_assist; \
from sa_qd_msgs.srv import EvaluateScenario; from sa_qd_msgs.msg import Scenario, Scene, Belief, EvaluationResult; \
from tf2_msgs.msg import TFMessage; from visualization_msgs.msg import MarkerArray'
ENV PATH=/opt/sa-qd/.venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    ROS_LOG_DIR=/tmp/ros-log \
    MPLCONFIGDIR=/tmp/matplotlib \
    SA_QD_BAG_DIR=/runs/bags \
    ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
# ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET: containers on one network find each other by multicast on it;
# set ROS_DOMAIN_ID per search. Any uid works (logs and caches go to /tmp); /runs is the results volume.
USER sa-qd
WORKDIR /runs
ENTRYPOINT ["/usr/bin/tini", "--", "sa-qd"]
CMD ["--help"]
