"""A worker started with a run token serves only requests that carry it (real worker, real client)."""

from __future__ import annotations

import pytest

from tests.ros.conftest import SCENARIOS

pytestmark = pytest.mark.ros


def test_worker_with_token_refuses_requests_without_it(ros_group, start_worker, monkeypatch):
    from sa_qd_worker.ros.ros_client import WorkerClient

    monkeypatch.setitem(ros_group.env, "SA_QD_RUN_TOKEN", "run-42-token")  # the worker's environment
    start_worker()
    monkeypatch.delenv("SA_QD_RUN_TOKEN", raising=False)
    with WorkerClient(worker_id="w1", discover_timeout_s=20) as client:
        with pytest.raises(RuntimeError, match="run token"):
            client.evaluate(SCENARIOS["two_goals"], policy="ho", options={"record": False}, timeout_s=60)
        monkeypatch.setenv("SA_QD_RUN_TOKEN", "another")
        with pytest.raises(RuntimeError, match="run token"):
            client.evaluate(SCENARIOS["two_goals"], policy="ho", options={"record": False}, timeout_s=60)
        monkeypatch.setenv("SA_QD_RUN_TOKEN", "run-42-token")
        out = client.evaluate(SCENARIOS["two_goals"], policy="ho", options={"record": True}, timeout_s=60)
        assert out["reached"] in (True, False) and out["worker_id"] == "w1"
        meta = (__import__("pathlib").Path(out["bag_path"]) / "metadata.yaml").read_text()
        assert "run-42-token" not in meta  # the token is never recorded
