"""A callback-driven third-party node under the standard contract: the example node with
``trigger:=user`` publishes from its user-twist callback instead of a timer. It is stepped
(one command per tick, every episode ends), and its results stay within a few ticks of the
timer-driven node's; they are not guaranteed repeatable (docs/topics.md: which ``ee_pose``
the callback has seen is a race between the node's subscriptions), so this test does not
assert identity."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from tests.ros.conftest import SCENARIOS
from tests.ros.test_worker_standard import evaluate_on, start_example

pytestmark = pytest.mark.ros


def test_user_callback_node_is_stepped_like_the_timer_node(ros_group, tmp_path, start_worker):
    from sa_qd_worker.ros.bag import read_messages

    start_worker("--policy", "external", "--contract", "standard", worker_id="timer")
    start_worker("--policy", "external", "--contract", "standard", worker_id="callback")
    start_example(ros_group, tmp_path, "/sa_qd/workers/timer", name="timer")
    start_example(ros_group, tmp_path, "/sa_qd/workers/callback", "-p", "trigger:=user", name="callback")
    for name in ("two_goals", "obstacle", "three_goals"):
        out = evaluate_on(("timer", "callback"), SCENARIOS[name])
        timer, callback = out["timer"], out["callback"]
        assert timer["ticks"] > 10 and callback["policy"] == "external", out
        assert callback["outcome"] == timer["outcome"], (name, out)
        assert abs(callback["ticks"] - timer["ticks"]) <= 3, (name, timer["ticks"], callback["ticks"])
        counts = Counter(t for t, _, _, _ in read_messages(Path(callback["bag_path"]), deserialize=False))
        assert counts["/sa_qd/workers/callback/cmd_vel"] == callback["ticks"], counts  # one command per tick
