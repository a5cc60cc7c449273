"""The flags several ``sa-qd`` commands share: one spelling, one meaning, in every command.

Here (the CLI layer of the worker) so that the worker's commands and the master's both use
them (docs/design.md: a master module may import a worker module, never the other way).

The vocabulary (docs/design.md, layer 7):

* ``--policy NAME``: the assistance policy (``external``: the worker drives whatever node
  serves its namespace). ``--sim kinematic|dynamic``. ``--rate HZ``: always a control rate.
  ``--robot NAME``: the simulated robot (``jaco2``, the default, or ``panda``).
* ``--transport local|ros``: ``local`` = the workers' episode code in local processes, no
  ROS; ``ros`` = through ROS 2 workers. ``--procs N`` (local), ``--wait-workers N`` (ros).
* ``--wait-timeout S``: how long a command waits for the ROS peers it needs before it starts
  (the master: its workers; a worker or ``live``: its nodes).
  ``--request-timeout S``: how long one evaluation request may take.
* ``--namespace NS``: the ROS namespace of the command's nodes (a worker's nodes are in
  ``<NS>/<id>``). ``--bag-dir DIR``, ``--no-bags``. ``--progress`` / ``--no-progress``.

Old spellings stay accepted, each with one deprecation line on stderr
(:func:`add_deprecated_spelling`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from sa_qd_worker.cli.flag_types import count, seconds
from sa_qd_worker.sim.robots import DEFAULT_ROBOT, ROBOT_NAMES
from sa_qd_worker.sim.sim_modes import DEFAULT_SIM_MODE, SIM_MODES

__all__ = ["TRANSPORTS", "DeprecatedSpelling", "add_bag_flags", "add_deprecated_spelling", "add_namespace_flag",
           "add_policy_flag", "add_progress_flag", "add_robot_flag", "add_sim_flag", "add_transport_arguments",
           "add_transport_flag", "add_wait_timeout", "deprecated_spellings"]

TRANSPORTS: tuple[str, ...] = ("local", "ros")


class DeprecatedSpelling(argparse.Action):
    """An old spelling of a flag: one warning line on stderr, then the new flag's action.

    Hidden from ``--help`` (the new flag's help names the old spelling)."""

    def __init__(self, option_strings: Sequence[str], dest: str, *, target: argparse.Action, new: str,
                 **kwargs: Any) -> None:
        super().__init__(option_strings, dest, **kwargs)
        self.target = target
        self.new = new

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        print(f"{parser.prog}: warning: {option_string} is deprecated, use {self.new}", file=sys.stderr)
        self.target(parser, namespace, values, self.new)


def add_deprecated_spelling(p: argparse.ArgumentParser, old: str, target: argparse.Action,
                            new: str | None = None) -> None:
    """Accept ``old`` for the flag ``target`` (its ``new`` spelling, default its first),
    with the same type, choices and number of values."""
    new = new or target.option_strings[0]
    p.add_argument(old, action=DeprecatedSpelling, target=target, new=new, dest=target.dest, nargs=target.nargs,
                   type=target.type, choices=target.choices, metavar=target.metavar, default=argparse.SUPPRESS,
                   help=argparse.SUPPRESS)
    target.help = f"{target.help} (old spelling {old}: deprecated)"


def deprecated_spellings(p: argparse.ArgumentParser) -> dict[str, str]:
    """``{old: new}`` of the deprecated spellings ``p`` accepts (not its sub-commands')."""
    return {opt: a.new for a in p._actions if isinstance(a, DeprecatedSpelling) for opt in a.option_strings}


def add_policy_flag(p: argparse.ArgumentParser, choices: Sequence[str], *, default: str | None, help: str,
                    old: str | None = None) -> argparse.Action:
    """``--policy NAME`` (``old``: a deprecated spelling of it)."""
    action = p.add_argument("--policy", choices=tuple(choices), default=default, metavar="POLICY",
                            help=f"{help}; one of: {', '.join(choices)}")
    if old:
        add_deprecated_spelling(p, old, action)
    return action


def add_sim_flag(p: argparse.ArgumentParser, *, default: str | None = DEFAULT_SIM_MODE,
                 help: str = "simulation mode") -> argparse.Action:
    """``--sim kinematic|dynamic`` (:data:`~sa_qd_worker.sim.sim_modes.SIM_MODES`)."""
    shown = f"default {default}" if default else "default: the configuration's"
    return p.add_argument("--sim", choices=SIM_MODES, default=default,
                          help=f"{help}: kinematic (joint velocities integrated) or dynamic (full physics) "
                               f"({shown})")


def add_robot_flag(p: argparse.ArgumentParser, *, default: str | None = DEFAULT_ROBOT,
                   help: str = "the simulated robot") -> argparse.Action:
    """``--robot NAME`` (:data:`~sa_qd_worker.sim.robots.ROBOTS`)."""
    shown = f"default {default}" if default else f"default {DEFAULT_ROBOT}"
    return p.add_argument("--robot", choices=ROBOT_NAMES, default=default, metavar="ROBOT",
                          help=f"{help}: jaco2 (Kinova JACO2, 6 joints) or panda (Franka Panda, 7 joints, "
                               f"from pybullet_data) ({shown})")


def add_transport_flag(p: argparse.ArgumentParser, *, default: str, why: str) -> argparse.Action:
    """``--transport local|ros`` with this command's ``default`` and ``why`` it is that one."""
    other = "ros" if default == "local" else "local"
    return p.add_argument("--transport", choices=TRANSPORTS, default=default,
                          help=f"{default} (default: {why}) or {other}; local: the episode code in this "
                               "machine's processes, no ROS; ros: ROS 2 workers on this domain")


def add_wait_timeout(p: argparse.ArgumentParser, *, default: float, what: str,
                     old: str | None = None) -> argparse.Action:
    """``--wait-timeout S``: how long to wait for ``what`` before starting [s]."""
    action = p.add_argument("--wait-timeout", type=seconds(lo_open=True), default=default, metavar="S",
                            help=f"how long to wait for {what} before starting [s] (default {default:g})")
    if old:
        add_deprecated_spelling(p, old, action)
    return action


def add_transport_arguments(p: argparse.ArgumentParser, *, default: str, why: str) -> None:
    """``--transport``, ``--procs``, ``--wait-workers``, ``--wait-timeout`` (a search's evaluator)."""
    add_transport_flag(p, default=default, why=why)
    p.add_argument("--procs", type=count(0, 1024), default=None,
                   help="local transport: processes (default: cores; 0 = serial)")
    p.add_argument("--wait-workers", type=count(0, 10000), default=1, metavar="N",
                   help="ros transport: wait for N workers before starting (default 1)")
    p.add_argument("--wait-timeout", type=seconds(), default=60.0, metavar="S",
                   help="ros transport: how long to wait for them before starting [s] (default 60)")


def add_namespace_flag(p: argparse.ArgumentParser, *, default: str | None, help: str,
                       old: str | None = None) -> argparse.Action:
    """``--namespace NS`` (``old``: a deprecated spelling of it)."""
    action = p.add_argument("--namespace", default=default, metavar="NS", help=help)
    if old:
        add_deprecated_spelling(p, old, action)
    return action


def add_bag_flags(p: argparse.ArgumentParser, *, what: str, old_no_bags: str | None = None) -> None:
    """``--bag-dir DIR`` and ``--no-bags``."""
    p.add_argument("--bag-dir", default=None, metavar="DIR",
                   help="where evaluation bags go (default $SA_QD_BAG_DIR, else the data directory's bags/: "
                        "$SA_QD_DATA_DIR, $XDG_DATA_HOME/sa-qd or ~/.local/share/sa-qd)")
    action = p.add_argument("--no-bags", action="store_true", help=f"write no bag ({what})")
    if old_no_bags:
        add_deprecated_spelling(p, old_no_bags, action)


def add_progress_flag(p: argparse.ArgumentParser, *, default: bool, what: str, why: str,
                      old_quiet: bool = False) -> argparse.Action:
    """``--progress`` / ``--no-progress`` (``old_quiet``: ``--quiet``, a deprecated ``--no-progress``)."""
    action = p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=default,
                            help=f"{what}; {why}")
    if old_quiet:
        add_deprecated_spelling(p, "--quiet", action, "--no-progress")
    return action


def add_study_flag(p: argparse.ArgumentParser, *, what: str) -> argparse.Action:
    """``--study FILE``: a study file (docs/studies.md) that sets the policy, rate and user of ``what``."""
    return p.add_argument("--study", metavar="FILE", default=None,
                          help=f"study file (TOML, docs/studies.md): its policy, control rate and simulated user "
                               f"set those of {what} (a different --policy / --rate beside it is an error)")


def apply_study(args: argparse.Namespace, defaults: dict[str, Any]) -> Any:
    """Read ``args.study`` and put its ``policy``, ``rate`` and ``advance_rule`` into ``args``.

    Args:
        defaults: ``{attribute: the flag's default}`` of the attributes ``args`` has of
            ``policy``, ``rate``, ``advance_rule``; a value other than its default and the
            study's is refused.
    Returns:
        the :class:`sa_qd_worker.sim.study.Study`, or None without ``--study``.
    Raises:
        ValueError: an invalid study, one the episode cannot run, or a conflicting flag (one line).
    """
    if getattr(args, "study", None) is None:
        return None
    from sa_qd_worker.sim.study import load_study

    study = load_study(args.study)
    study.check_runnable()
    wanted = {"policy": study.policy, "rate": study.rate_hz, "advance_rule": study.user.advance_rule}
    for attr, default in defaults.items():
        given = getattr(args, attr)
        if given != default and given != wanted[attr]:
            raise ValueError(f"--{attr.replace('_', '-')} {given}: the study {args.study} sets {wanted[attr]!r}")
        setattr(args, attr, wanted[attr])
    return study
