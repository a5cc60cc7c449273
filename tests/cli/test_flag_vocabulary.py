"""Issue 20.5: one CLI vocabulary. Every option of every ``sa-qd`` sub-command has help,
every flag with a fixed set of values has choices, one thing has one spelling in every
command, and the old spellings still work with one deprecation line on stderr."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from sa_qd_master.cli.main import SUBCOMMANDS, build_parser, main
from sa_qd_worker.cli.shared_flags import TRANSPORTS, DeprecatedSpelling, deprecated_spellings
from sa_qd_worker.sim.sim_modes import SIM_MODES

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = str(ROOT / "examples" / "scenarios" / "column.json")

#: Destinations whose values are a fixed set, in whichever command they appear.
ENUMERATED = {"policy", "policies", "sim", "modes", "transport", "algorithm", "algorithms", "space", "spaces",
              "goals", "contract", "stepping", "nodes", "executor", "advance_rule", "what", "robot"}
#: The old spellings, each of which must only be a deprecated alias now.
OLD_SPELLINGS = {"--assist", "--prefix", "--no-bag", "--startup-timeout", "--ready-timeout", "--quiet", "--timeout"}


def _parsers() -> list[tuple[str, argparse.ArgumentParser]]:
    """(prog, parser) of every sub-command, nested ones (``experiment table1``) included."""
    out, todo = [], [build_parser()]
    while todo:
        parser = todo.pop()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                todo.extend(action.choices.values())
        out.append((parser.prog, parser))
    return out


def _options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions
            if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))]


def test_the_walk_sees_every_sub_command():
    progs = {prog for prog, _ in _parsers()}
    assert {f"sa-qd {name}" for name in SUBCOMMANDS} <= progs
    assert {"sa-qd experiment table1", "sa-qd experiment obstacle", "sa-qd experiment resume"} <= progs


@pytest.mark.parametrize("prog,parser", _parsers(), ids=[p for p, _ in _parsers()])
def test_every_option_has_help(prog, parser):
    for action in _options(parser):
        if isinstance(action, DeprecatedSpelling):
            assert action.help == argparse.SUPPRESS and set(action.option_strings) <= OLD_SPELLINGS, action
            continue
        name = "/".join(action.option_strings) or action.dest
        assert action.help and action.help != argparse.SUPPRESS, f"{prog} {name}: no help"


@pytest.mark.parametrize("prog,parser", _parsers(), ids=[p for p, _ in _parsers()])
def test_every_enumerated_flag_has_choices(prog, parser):
    for action in _options(parser):
        name = "/".join(action.option_strings) or action.dest
        inline_list = " | " in (action.help or "")  # "a | b | c" in a help text: a list without choices
        if action.dest in ENUMERATED or inline_list:
            assert action.choices, f"{prog} {name}: a fixed set of values without choices="
        if action.choices and action.default not in (None, argparse.SUPPRESS):
            defaults = action.default if isinstance(action.default, list) else [action.default]
            assert all(d in action.choices for d in defaults), f"{prog} {name}: default {action.default!r}"


def test_one_spelling_and_one_set_of_values_per_thing():
    seen_sim, seen_transport, seen_space = set(), set(), []
    for prog, parser in _parsers():
        for action in _options(parser):
            if not isinstance(action, DeprecatedSpelling):
                assert not set(action.option_strings) & OLD_SPELLINGS, f"{prog}: {action.option_strings}"
            if action.dest == "sim":
                seen_sim.add(tuple(action.choices))
            if action.dest == "transport":
                seen_transport.add(tuple(action.choices))
            if action.dest in ("space", "spaces"):
                seen_space.append(tuple(action.choices))
    assert seen_sim == {SIM_MODES} and seen_transport == {TRANSPORTS}
    assert len(seen_space) == 2 and seen_space[0] == seen_space[1]  # master --space, experiment --spaces
    assert "distance-variation-3g" in seen_space[0] and "obstacle" in seen_space[0]


def _sub(name: str) -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


OLD_AND_NEW = [
    ("worker", ["--assist", "external"], ["--policy", "external"]),
    ("worker", ["--prefix", "/lab/workers"], ["--namespace", "/lab/workers"]),
    ("worker", ["--startup-timeout", "5"], ["--wait-timeout", "5"]),
    ("live", [SCENARIO, "--no-bag"], [SCENARIO, "--no-bags"]),
    ("live", [SCENARIO, "--ready-timeout", "3"], [SCENARIO, "--wait-timeout", "3"]),
    ("master", ["--quiet"], ["--no-progress"]),
    ("evaluate", [SCENARIO, "--timeout", "9"], [SCENARIO, "--request-timeout", "9"]),
]


@pytest.mark.parametrize("command,old,new", OLD_AND_NEW,
                         ids=[f"{c} {next(a for a in o if a.startswith('--'))}" for c, o, _ in OLD_AND_NEW])
def test_old_spelling_parses_as_the_new_one_and_warns(capsys, command, old, new):
    with_new = build_parser().parse_args([command, *new])
    assert capsys.readouterr().err == ""
    with_old = build_parser().parse_args([command, *old])
    assert vars(with_old) == vars(with_new)
    err = capsys.readouterr().err.splitlines()
    old_flag = next(a for a in old if a.startswith("--"))
    assert len(err) == 1 and old_flag in err[0] and "deprecated" in err[0], err
    assert deprecated_spellings(_sub(command))[old_flag] in err[0]


def test_old_spelling_keeps_the_new_flags_checks(capsys):
    with pytest.raises(SystemExit) as info:
        build_parser().parse_args(["worker", "--assist", "no-such-policy"])
    assert info.value.code == 2 and "invalid choice" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        build_parser().parse_args(["live", SCENARIO, "--ready-timeout", "nan"])
    assert "argument --ready-timeout" in capsys.readouterr().err


def test_help_names_the_old_spelling():
    text = _sub("worker").format_help()
    assert "--policy" in text and "old spelling --assist" in text


def test_evaluate_with_the_old_timeout_flag_runs_the_same_episode(capsys):
    assert main(["evaluate", SCENARIO, "--request-timeout", "9"]) == 0
    new = json.loads(capsys.readouterr().out)
    assert main(["evaluate", SCENARIO, "--timeout", "9"]) == 0
    captured = capsys.readouterr()
    old = json.loads(captured.out)
    assert "--timeout is deprecated, use --request-timeout" in captured.err
    new.pop("wall_time"), old.pop("wall_time")
    assert old == new


def test_master_space_with_its_goals(tmp_path, capsys):
    from sa_qd_master.cli.master import split_space

    assert split_space("distance-variation-3g", None) == ("distance-variation", 3)
    assert split_space("distance-variation-3g", 3) == ("distance-variation", 3)
    assert split_space("obstacle", None) == ("obstacle", None)
    assert main(["master", "--space", "distance-variation-3g", "--goals", "2", "--transport", "local",
                 "--out", str(tmp_path / "run")]) == 2
    assert "--space distance-variation-3g has 3 goals, --goals says 2" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()
