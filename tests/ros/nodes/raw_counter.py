"""Subscribe raw to the given topics and write, on SIGINT, {topic: [sha256 of each message]}
to a JSON file: what a replay must reproduce byte for byte.

    python raw_counter.py OUT.json TOPIC:TYPE [TOPIC:TYPE ...]   (TYPE like geometry_msgs/msg/Twist)
"""

from __future__ import annotations

import hashlib
import importlib
import json
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def main() -> None:
    out, specs = sys.argv[1], sys.argv[2:]
    rclpy.init()
    node = rclpy.create_node("raw_counter")
    seen: dict[str, list[str]] = {}
    for spec in specs:
        topic, msgtype, durability = [*spec.split(":"), "volatile"][:3]
        pkg, kind, name = msgtype.split("/")
        cls = getattr(importlib.import_module(f"{pkg}.{kind}"), name)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if durability == "latched"
                         else DurabilityPolicy.VOLATILE)
        seen[topic] = []
        node.create_subscription(cls, topic, lambda data, t=topic: seen[t].append(hashlib.sha256(data).hexdigest()),
                                 qos, raw=True)
    print("counter ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        with open(out, "w") as f:
            json.dump(seen, f)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
