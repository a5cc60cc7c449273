#!/usr/bin/env python3
"""Print the lock file: every distribution pip installed in this environment, pinned.

Distributions that pip did not install are left out: the ros-jazzy wheels ship the
egg-info of the ROS packages inside them (``rclpy``, ``std_msgs``, ...), and the
``sa_qd_msgs`` build installs one; none of those exist on the package index.
"""

from __future__ import annotations

from importlib import metadata

EXCLUDE = {"sa-qd", "sa_qd", "pip"}

lines = set()
for dist in metadata.distributions():
    name = dist.metadata["Name"]
    if name is None or name.lower().replace("_", "-") in EXCLUDE:
        continue
    if (dist.read_text("INSTALLER") or "").strip() != "pip":
        continue
    if dist.read_text("direct_url.json"):  # editable / local installs
        continue
    lines.add(f"{name}=={dist.version}")
print("# Exact versions of every package in the sa-qd environment, installed by scripts/setup.sh.")
print("# Regenerate after changing pyproject.toml: scripts/setup.sh --relock")
for line in sorted(lines, key=str.lower):
    print(line)
