"""Issue 15.1: a flood of invalid requests never wedges a worker.

Each refusal used to take the next queued request by calling itself (``_reply -> _poll ->
_validate -> _refuse -> _reply``): ~250 queued refusals hit the recursion limit, the error
was swallowed, the poll timer stayed cancelled and the worker never answered again. The
request loop is now iterative and takes at most ``MAX_REQUESTS_PER_POLL`` per tick.
"""

from __future__ import annotations

import time

import pytest

from tests.ros.conftest import SCENARIOS

pytestmark = pytest.mark.ros

#: Bad requests queued at once (several times the old ~250 limit and the poll batch).
FLOOD = 3000
#: Outstanding at any time (below the service queue's depth, 1000, so DDS drops none).
WINDOW = 900


def test_flood_of_bad_requests_all_refused_then_served(start_worker):
    from sa_qd_worker.ros.ros_client import WorkerClient, make_request

    start_worker()
    good = SCENARIOS["two_goals"]
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        t0 = time.monotonic()
        pending, answers, sent = [], [], 0
        while sent < FLOOD or pending:
            while sent < FLOOD and len(pending) < WINDOW:
                pending.append(client.client.call_async(make_request(good, policy="nope", run_id="flood",
                                                                     evaluation_id=sent)))
                sent += 1
            client.executor.spin_once(timeout_sec=0.01)
            answers += [f.result() for f in pending if f.done()]
            pending = [f for f in pending if not f.done()]
            assert time.monotonic() - t0 < 25, f"{len(answers)} of {FLOOD} answered in 25 s"
        assert len(answers) == FLOOD
        assert all(not a.result.ok and "policy: expected one of" in a.result.error for a in answers)
        assert sorted(a.result.evaluation_id for a in answers) == list(range(FLOOD))
        res = client.call(make_request(good, run_id="r", evaluation_id=1), timeout_s=60).result
        assert res.ok and res.ticks > 0, res.error
