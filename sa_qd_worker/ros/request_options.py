"""Validation of an EvaluateScenario request's ``policy`` and ``options_json`` (pure, no ROS).

``options_json`` is a JSON object (``""`` = all defaults) with the keys

=================  ==========  =======================================================
key                default     meaning
=================  ==========  =======================================================
rate_hz            40          control rate [Hz], in [1, 1000]
sim                kinematic   ``kinematic`` or ``dynamic``
record             true        write the evaluation's bag
compression        zstd        MCAP chunk compression of the bag: ``zstd`` or ``none``
record_viz         true        also record ``/tf``, ``/tf_static``, ``/robot_description``,
                               ``/scene_markers`` (sa_qd_worker/ros/viz.py)
tick_timeout_s     5           lockstep: max wall time waiting for one tick's inputs [s]
ready_timeout_s    10          max wall time waiting for the nodes' ready signals [s]
policy             ""          same as the request's ``policy`` field (which wins)
advance_rule       reference-near  the simulated user's waypoint-advance rule (sent to the human
                               node in ``EpisodeStart``)
measures           []          episode-trace measures to report too (a study's; names of
                               ``sa_qd_assist.core.measures.EPISODE_TRACE_MEASURES``)
study_digest       ""          SHA-256 of the master's resolved study (``sa_qd_worker.sim.study``); a
                               worker started with ``--study FILE`` serves only requests carrying
                               its study's digest, one started without serves only requests
                               without one (:func:`check_study`)
token              ""          the run token (``$SA_QD_RUN_TOKEN`` of the client); a worker started
                               with one serves only requests that carry it (never recorded)
=================  ==========  =======================================================
"""

from __future__ import annotations

import hmac
import math
import os
import re
from dataclasses import dataclass, field
from typing import Any

from sa_qd_assist.core.bounded_json import loads_bounded
from sa_qd_assist.core.measures import EPISODE_TRACE_MEASURES
from sa_qd_assist.policies.registry import POLICY_NAMES
from sa_qd_worker.ros.bag import COMPRESSIONS
from sa_qd_worker.sim.episode import DEFAULT_RATE_HZ, RATE_LIMITS_HZ, SIM_MODES
from sa_qd_worker.sim.human_model import ADVANCE_RULES, DEFAULT_ADVANCE_RULE

__all__ = ["ASSIST_CHOICES", "CONTRACTS", "MAX_OPTIONS_CHARS", "MAX_RUN_ID_CHARS", "MAX_TOKEN_CHARS", "STEPPING",
           "TOKEN_ENV", "EvaluationOptions", "check_run_id", "check_study", "check_token", "env_token", "parse_options",
           "resolve_policy"]

#: Longest ``options_json`` accepted (the full set of options is ~200 characters).
MAX_OPTIONS_CHARS = 4096
#: Longest run token accepted.
MAX_TOKEN_CHARS = 256
#: Environment variable holding the run token on the master's and the workers' side.
TOKEN_ENV = "SA_QD_RUN_TOKEN"
#: Longest ``run_id`` accepted (the master's are 12 hex digits).
MAX_RUN_ID_CHARS = 64

#: What a worker can run: one of the policies in its own assistance node, or ``external``.
ASSIST_CHOICES: tuple[str, ...] = (*POLICY_NAMES, "external")
#: How a worker talks to its assistance node: ``sa_qd`` (Scene, Belief per tick, k-th pose
#: paired with k-th twist) or ``standard`` (standard messages only; docs/topics.md).
CONTRACTS: tuple[str, ...] = ("sa_qd", "standard")
#: How the standard contract steps: ``sim-time`` (lockstep on /clock, bit-identical) or
#: ``wall-clock`` (the arm advances every dt of wall time; not bit-identical).
STEPPING: tuple[str, ...] = ("sim-time", "wall-clock")


@dataclass(frozen=True)
class EvaluationOptions:
    """Validated options (see the module table)."""

    rate_hz: float = DEFAULT_RATE_HZ
    sim: str = "kinematic"
    record: bool = True
    compression: str = "zstd"
    record_viz: bool = True
    tick_timeout_s: float = 5.0
    ready_timeout_s: float = 10.0
    policy: str = ""
    advance_rule: str = DEFAULT_ADVANCE_RULE
    study_digest: str = ""
    measures: tuple[str, ...] = ()
    token: str = field(default="", repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every option but the token (this dict goes into bags); the study
        digest only when given (a request without a study records what it did before)."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__
                if k != "token" and not (k in ("study_digest", "measures") and not getattr(self, k))}


def _positive(d: dict[str, Any], key: str, lo: float = 0.0, hi: float = math.inf, *, lo_open: bool = True) -> None:
    if key not in d:
        return
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ValueError(f"options_json.{key}: expected a finite number, got {_short(v)}")
    if v > hi or v < lo or (lo_open and v == lo):
        raise ValueError(f"options_json.{key}: {v:g} outside {'(' if lo_open else '['}{lo:g}, {hi:g}]")
    d[key] = float(v)


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"


def check_run_id(run_id: str) -> str:
    """A request's ``run_id``: at most :data:`MAX_RUN_ID_CHARS` of ``A-Z a-z 0-9 _ . -``
    (it names the bag folder), not starting with ``.``.

    Raises:
        ValueError: anything else (names the field).
    """
    if len(run_id) > MAX_RUN_ID_CHARS:
        raise ValueError(f"run_id: {len(run_id)} characters (at most {MAX_RUN_ID_CHARS})")
    if run_id.startswith(".") or not all(c.isascii() and (c.isalnum() or c in "_.-") for c in run_id):
        raise ValueError(f"run_id: expected letters, digits, '_', '.', '-' (not starting with '.'), "
                         f"got {_short(run_id)}")
    return run_id


def parse_options(text: str) -> EvaluationOptions:
    """Parse and validate ``options_json``.

    Raises:
        ValueError: not a JSON object, an unknown key, or a bad value (the message names
            the key as ``options_json.<key>``).
    """
    if not text.strip():
        return EvaluationOptions()
    d = loads_bounded(text, what="options_json", max_chars=MAX_OPTIONS_CHARS)
    if not isinstance(d, dict):
        raise ValueError(f"options_json: expected a JSON object, got {type(d).__name__}")
    known = EvaluationOptions.__dataclass_fields__
    unknown = sorted(k for k in d if k not in known)
    if unknown:
        raise ValueError(f"options_json: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(known)}")
    if d.get("rate_hz") is None:
        d.pop("rate_hz", None)
    _positive(d, "rate_hz", *RATE_LIMITS_HZ, lo_open=False)
    _positive(d, "tick_timeout_s")
    _positive(d, "ready_timeout_s")
    if "sim" in d and d["sim"] not in SIM_MODES:
        raise ValueError(f"options_json.sim: expected one of {', '.join(SIM_MODES)}, got {d['sim']!r}")
    if "record" in d and not isinstance(d["record"], bool):
        raise ValueError(f"options_json.record: expected true or false, got {d['record']!r}")
    if "record_viz" in d and not isinstance(d["record_viz"], bool):
        raise ValueError(f"options_json.record_viz: expected true or false, got {d['record_viz']!r}")
    if "compression" in d and d["compression"] not in COMPRESSIONS:
        raise ValueError(f"options_json.compression: expected one of {', '.join(COMPRESSIONS)}, "
                         f"got {d['compression']!r}")
    if d.get("advance_rule") is None:
        d.pop("advance_rule", None)
    if "advance_rule" in d and d["advance_rule"] not in ADVANCE_RULES:
        raise ValueError(f"options_json.advance_rule: expected one of {', '.join(ADVANCE_RULES)}, "
                         f"got {d['advance_rule']!r}")
    if "token" in d and (not isinstance(d["token"], str) or len(d["token"]) > MAX_TOKEN_CHARS):
        raise ValueError(f"options_json.token: expected a string of at most {MAX_TOKEN_CHARS} characters")
    if "policy" in d and not isinstance(d["policy"], str):
        raise ValueError(f"options_json.policy: expected a string, got {_short(d['policy'])}")
    if "study_digest" in d and not (isinstance(d["study_digest"], str) and _DIGEST_RE.match(d["study_digest"])):
        raise ValueError(f"options_json.study_digest: expected 64 lowercase hex digits (SHA-256), "
                         f"got {_short(d['study_digest'])}")
    if "measures" in d:
        m = d["measures"]
        if not (isinstance(m, list) and len(m) <= len(EPISODE_TRACE_MEASURES)
                and all(isinstance(x, str) and x in EPISODE_TRACE_MEASURES for x in m)):
            raise ValueError(f"options_json.measures: expected a list of {', '.join(EPISODE_TRACE_MEASURES)}, "
                             f"got {_short(m)}")
        d["measures"] = tuple(m)
    return EvaluationOptions(**d)


_DIGEST_RE = re.compile(r"^[0-9a-f]{64}$")


def check_study(given: str, expected: str | None, *, study_name: str = "") -> None:
    """Refuse a request made under another study than the worker's.

    Args:
        given: the request's ``study_digest`` ("" = made without a study file).
        expected: the digest of the worker's ``--study`` (None: started without one).
        study_name: the worker's study name, for the message.
    Raises:
        ValueError: the digests differ (one line, both digests' first 12 digits).
    """
    if expected is None:
        if given:
            raise ValueError(f"study: the request was made under study {given[:12]}; this worker was started "
                             "without --study (start it with the master's study file: sa-qd worker --study FILE)")
        return
    if given != expected:
        made = f"study {given[:12]}" if given else "no study file"
        raise ValueError(f"study: the request was made under {made}; this worker runs study {study_name!r} "
                         f"{expected[:12]} (start the worker with the master's --study file)")


def check_token(given: str, expected: str) -> None:
    """Refuse a request whose token is not the worker's (a worker without one serves any).

    Raises:
        ValueError: the tokens differ (compared in constant time; neither is echoed).
    """
    if expected and not hmac.compare_digest(given.encode(), expected.encode()):
        raise ValueError(f"token: this worker serves only requests carrying its run token (${TOKEN_ENV})")


def env_token() -> str:
    """The run token of this process's environment (``$SA_QD_RUN_TOKEN``; "" without one)."""
    return os.environ.get(TOKEN_ENV, "")


def resolve_policy(requested: str, *, worker_assist: str) -> str:
    """The policy a request runs with on a worker started with ``--policy worker_assist``.

    Args:
        requested: the request's policy (``""`` = the worker's default).
        worker_assist: one of :data:`ASSIST_CHOICES`.
    Raises:
        ValueError: an unknown policy, ``external`` on a worker with its own assistance
            node, or a named policy on an ``external`` worker.
    """
    if not requested:
        return worker_assist
    if requested not in ASSIST_CHOICES:
        raise ValueError(f"policy: expected one of {', '.join(ASSIST_CHOICES)} (or '' for the "
                         f"worker default {worker_assist!r}), got {_short(requested)}")
    if worker_assist == "external" and requested != "external":
        raise ValueError(f"policy: this worker drives an external assistance node (--policy external); "
                         f"request 'external' or '', got {_short(requested)}")
    if worker_assist != "external" and requested == "external":
        raise ValueError("policy: 'external' needs a worker started with --policy external; this one runs "
                         f"its own assistance node (default {worker_assist!r})")
    return requested
