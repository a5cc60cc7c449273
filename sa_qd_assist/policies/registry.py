"""The table of the named policies and their factory.

A policy name is a row of :data:`POLICY_TABLE`: what to build and one line saying what it
means. The reference policies are rows of four independent switches (:class:`Switches`):
``mode`` (hindsight optimization or a blending mode), ``linear`` (the near-goal linear cost
zone), ``obstacle`` (which obstacle model, or none) and ``semantics`` (which reading of
blending). Today's seven names are aliases of seven switch settings. A new policy is a row
whose ``build`` is its class (a :class:`~sa_qd_assist.policies.base.PolicyBase` subclass
taking ``name=``); see docs/design.md, "Add a policy".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sa_qd_assist.policies.base import AssistancePolicy, PolicyBase
from sa_qd_assist.policies.blending import BLEND_MODES, BLEND_SEMANTICS, BlendingPolicy
from sa_qd_assist.policies.goal_evaluator import OBSTACLE_MODELS
from sa_qd_assist.policies.hindsight import HindsightPolicy

__all__ = ["POLICY_NAMES", "POLICY_TABLE", "AssistancePolicy", "PolicyBase", "PolicyRow", "Switches", "make_policy",
           "register_policy"]

#: Values of :attr:`Switches.mode`: hindsight optimization, or a blending mode.
MODES: tuple[str, ...] = ("ho", *BLEND_MODES)
#: Values of :attr:`Switches.obstacle`: an obstacle model, or ``"ignore"`` (no obstacle term).
OBSTACLES: tuple[str, ...] = (*OBSTACLE_MODELS, "ignore")


@dataclass(frozen=True)
class Switches:
    """The four switches of a reference policy; calling it builds the policy.

    Attributes:
        mode: one of :data:`MODES`: ``"ho"`` (:class:`HindsightPolicy`) or a blending mode
            (:class:`BlendingPolicy`, ``"timid"`` / ``"aggressive"``).
        linear: keep the near-goal linear zone of the cost.
        obstacle: one of :data:`OBSTACLES`: ``"reference"`` (the authors' lateral repair
            point), ``"wrap"`` (the shortest path wrapping the sphere, and the push) or
            ``"ignore"`` (the autonomous command ignores the obstacle).
        semantics: blending only, one of :data:`~sa_qd_assist.policies.blending.BLEND_SEMANTICS`.
    Raises:
        ValueError: an unknown value, or a blending semantics other than the default with HO.
    """

    mode: str
    linear: bool = True
    obstacle: str = "reference"
    semantics: str = "reference"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode: expected one of {', '.join(MODES)}, got {self.mode!r}")
        if self.obstacle not in OBSTACLES:
            raise ValueError(f"obstacle: expected one of {', '.join(OBSTACLES)}, got {self.obstacle!r}")
        if self.semantics not in BLEND_SEMANTICS:
            raise ValueError(f"semantics: expected one of {', '.join(BLEND_SEMANTICS)}, got {self.semantics!r}")
        if self.mode == "ho" and self.semantics != BLEND_SEMANTICS[0]:
            raise ValueError(f"semantics: only for blending, got {self.semantics!r} with mode 'ho'")

    def __call__(self, *, name: str) -> AssistancePolicy:
        """A fresh policy of these switches called ``name``."""
        obstacle: dict[str, Any] = (
            {"obstacle_aware": False} if self.obstacle == "ignore" else {"obstacle_model": self.obstacle})
        if self.mode == "ho":
            return HindsightPolicy(linear=self.linear, name=name, **obstacle)
        return BlendingPolicy(mode=self.mode, linear=self.linear, semantics=self.semantics, name=name, **obstacle)


@dataclass(frozen=True)
class PolicyRow:
    """A row of :data:`POLICY_TABLE`.

    Attributes:
        build: ``build(name=...) -> policy``: :class:`Switches` or a policy class.
        meaning: one line saying what the policy is.
    """

    build: Callable[..., AssistancePolicy]
    meaning: str


#: Every policy by name, in the order of :data:`POLICY_NAMES`.
POLICY_TABLE: dict[str, PolicyRow] = {
    "ho": PolicyRow(Switches("ho"),
                    "hindsight optimization, the authors' obstacle policy (lateral repair point)"),
    "ho-nolinear": PolicyRow(Switches("ho", linear=False),
                             "ho without the near-goal linear cost zone (the paper's 'removing the linear term')"),
    "blend-timid": PolicyRow(Switches("timid"),
                             "the authors' blending, timid arbitration, x-y blended (the reference code)"),
    "blend-aggressive": PolicyRow(Switches("aggressive"),
                                  "the authors' blending, aggressive arbitration (the HO command when confident)"),
    "ho-wrap": PolicyRow(Switches("ho", obstacle="wrap"),
                         "ho going round the sphere on the shortest wrapping path, with the push (sa-qd before "
                         "issue 11)"),
    "blend-timid-paper": PolicyRow(Switches("timid", obstacle="wrap", semantics="paper-text"),
                                   "the paper's text: alpha * robot + (1 - alpha) * user in all six dimensions, "
                                   "wrapping path and push (sa-qd's blend-timid before issue 11)"),
    "blend-timid-direct": PolicyRow(Switches("timid", obstacle="ignore", semantics="paper-text"),
                                    "as blend-timid-paper, but the autonomous command ignores the obstacle "
                                    "(straight at the most probable goal, no wrapping, no push)"),
}

#: Names accepted by :func:`make_policy` (the keys of :data:`POLICY_TABLE`). Modules that
#: copy it at import (CLI choices, request checks) see the policies registered before.
POLICY_NAMES: tuple[str, ...] = tuple(POLICY_TABLE)


def register_policy(name: str, row: PolicyRow) -> None:
    """Add a row to :data:`POLICY_TABLE` from outside this module (a policy kept elsewhere,
    a test) and extend :data:`POLICY_NAMES`; call it before the modules that copy the names
    are imported (e.g. in the launcher of a worker).

    Raises:
        ValueError: the name is empty or taken.
    """
    global POLICY_NAMES
    if not name or name in POLICY_TABLE:
        raise ValueError(f"policy name: expected a new non-empty name (not empty, not taken), got {name!r}")
    POLICY_TABLE[name] = row
    POLICY_NAMES = tuple(POLICY_TABLE)


def make_policy(name: str) -> AssistancePolicy:
    """A fresh policy by name (a row of :data:`POLICY_TABLE`), reference constants.

    Raises:
        ValueError: unknown name (the message lists the valid ones).
    """
    row = POLICY_TABLE.get(name)
    if row is None:
        raise ValueError(f"policy name: expected one of {', '.join(POLICY_TABLE)}, got {name!r}")
    return row.build(name=name)
