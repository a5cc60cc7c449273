"""The evaluator seam: what the search loop asks of an evaluation pool, and what it gets back.

Two pools implement :class:`Evaluator`: the ROS dispatcher
(:mod:`sa_qd_master.ros.dispatcher`, scenarios to ROS 2 workers over a service) and the
in-process pool (:mod:`sa_qd_master.runs.local_evaluator`, the workers' episode code in
local processes, no ROS). Both return :class:`EvalOutcome` s; the loop never sees which.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from sa_qd_worker.sim.human_model import DEFAULT_ADVANCE_RULE

__all__ = ["EvalOptions", "EvalOutcome", "Evaluator", "eval_seed"]


@dataclass(frozen=True)
class EvalOptions:
    """Per-request options carried with every scenario.

    Attributes:
        run_id: Id of the run; outcomes must echo it.
        policy: Assistance policy name ('ho', 'ho-nolinear', 'blend-timid', 'blend-aggressive').
        sim: 'kinematic' or 'dynamic'.
        rate_hz: Control rate [Hz]; None = the worker's default.
        advance_rule: The simulated user's waypoint-advance rule ('reference', the
            default, or 'proximity'; ``sa_qd_worker.sim.human_model``).
        seed: Per-evaluation seed (:func:`eval_seed` of the run seed and the eval id), for
            any stochastic part of an evaluation, so it can be replayed.
        tick_timeout_s: ROS workers: wall time allowed for one tick's inputs [s]; None =
            the worker's default (``[dispatch] tick_timeout_s``). Never changes a result.
        ready_timeout_s: ROS workers: wall time allowed for connecting and the ready
            signals [s]; None = the worker's default (``[dispatch] ready_timeout_s``).
        study_digest: SHA-256 of the run's resolved study file, None without one; a ROS
            worker serves the request only under the same study (``request_options.check_study``).
        measures: the episode-trace measures the run's study needs (sent only when some).
        stochastic: a stochastic study's user (``Study.stochastic_options``, its seed this
            evaluation's); None: the deterministic user.
    """

    run_id: str
    policy: str = "ho"
    sim: str = "kinematic"
    rate_hz: float | None = None
    seed: int = 0
    advance_rule: str = DEFAULT_ADVANCE_RULE
    tick_timeout_s: float | None = None
    ready_timeout_s: float | None = None
    study_digest: str | None = None
    measures: tuple[str, ...] = ()
    stochastic: Mapping[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return dataclasses.asdict(self)

    def worker_options(self) -> dict[str, Any]:
        """``{"policy", "sim", "rate_hz", "advance_rule"}``: the options
        ``sa_qd_worker.sim.episode.evaluate_scenario`` accepts."""
        out = {"policy": self.policy, "sim": self.sim, "rate_hz": self.rate_hz,
               "advance_rule": self.advance_rule}
        if self.measures:
            out["measures"] = list(self.measures)
        if self.stochastic:
            out["stochastic"] = dict(self.stochastic)
        return out

    def request_options(self) -> dict[str, Any]:
        """The ``options_json`` keys of a ROS request (docs/topics.md, "The service"):
        :meth:`worker_options` without ``policy`` (the request's own field) plus the
        worker time-outs, each only when set."""
        opts = {**self.worker_options(), "tick_timeout_s": self.tick_timeout_s,
                "ready_timeout_s": self.ready_timeout_s, "study_digest": self.study_digest}
        return {k: v for k, v in opts.items() if v is not None and k != "policy"}


@dataclass(frozen=True)
class EvalOutcome:
    """Result of one evaluation attempt, as returned by :meth:`Evaluator.poll`.

    Attributes:
        eval_id: The evaluation id that was submitted.
        run_id: The run id from the request's options.
        ok: True when the evaluation completed and the fields below are valid.
        error: Why it failed (ok=False): transport loss, timeout, worker crash, exception.
        assessment: Time to completion [s] (the objective), capped by the worker.
        measures: ``{measure name: value}``, raw (the run's space clips them); must contain
            the space's measures.
        reached: The end effector reached the human's goal.
        collided: The end effector touched the obstacle.
        bag_path: Recording of the episode, if any.
        worker_id: Which worker evaluated it.
        wall_time: Wall-clock duration of the evaluation on the worker [s].
        outcome: The outcome class (``reached``, ``collision``, ``timeout``,
            ``timeout-wrong-goal``, ``timeout-stall``, ``timeout-deadlock``; "" when unknown).
        stepping: The worker's stepping record (``sa_qd_worker.ros.stepping_record``); empty
            for in-process evaluations.
    """

    eval_id: int
    run_id: str
    ok: bool
    error: str | None = None
    assessment: float | None = None
    measures: Mapping[str, float] = field(default_factory=dict)
    reached: bool = False
    collided: bool = False
    bag_path: str | None = None
    worker_id: str = ""
    wall_time: float = 0.0
    outcome: str = ""
    stepping: Mapping[str, int] = field(default_factory=dict)

    @classmethod
    def from_result(cls, eval_id: int, run_id: str, result: Mapping[str, Any], *,
                    worker_id: str = "", wall_time: float = 0.0) -> EvalOutcome:
        """Successful outcome from an ``evaluate_fn`` result dict.

        ``result`` keys: ``assessment`` [s] and ``measures`` ({name: value}) required;
        ``reached``, ``collided``, ``bag_path``,
        ``wall_time`` optional.
        """
        return cls(
            eval_id=int(eval_id), run_id=run_id, ok=True,
            assessment=float(result["assessment"]),
            measures={str(k): float(v) for k, v in dict(result["measures"]).items()},
            reached=bool(result.get("reached", False)),
            collided=bool(result.get("collided", False)),
            bag_path=result.get("bag_path"),
            worker_id=worker_id,
            wall_time=float(result.get("wall_time", wall_time)),
            outcome=str(result.get("outcome", "")),
            stepping={str(k): int(v) for k, v in dict(result.get("stepping") or {}).items()},
        )

    @classmethod
    def failure(cls, eval_id: int, run_id: str, error: str, *, worker_id: str = "",
                wall_time: float = 0.0) -> EvalOutcome:
        """Failed outcome (``ok=False``)."""
        return cls(eval_id=int(eval_id), run_id=run_id, ok=False, error=error,
                   worker_id=worker_id, wall_time=wall_time)


@runtime_checkable
class Evaluator(Protocol):
    """An asynchronous pool of evaluation slots.

    The loop calls ``capacity()``, then ``submit`` at most that many times, then
    ``poll``. The pool owns transport details (timeouts, per-worker queues, re-sending
    a request it lost, always with the same eval id and scenario); it reports every
    submitted id back exactly once per ``submit`` as an :class:`EvalOutcome`, with
    ``ok=False`` if it gave up. Duplicate or stale outcomes are tolerated (ignored).
    """

    def capacity(self) -> int:
        """Number of submissions the pool accepts right now (>= 0)."""
        ...

    def submit(self, eval_id: int, scenario: Any, options: EvalOptions) -> None:
        """Start evaluating ``scenario`` (a ``sa_qd_assist.core.scenario.Scenario``)."""
        ...

    def poll(self, timeout_s: float) -> list[EvalOutcome]:
        """Wait up to ``timeout_s`` [s] for at least one outcome; return all ready ones."""
        ...


def eval_seed(run_seed: int, eval_id: int) -> int:
    """Per-evaluation seed in [0, 2**32) derived from the run seed and the eval id."""
    return int(np.random.SeedSequence([int(run_seed), int(eval_id)]).generate_state(1)[0])
