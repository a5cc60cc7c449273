"""Issue 15.5: inputs that used to be accepted (or gave a traceback) are refused with a
one-line message naming the field: configs, flags, scenario files, service requests."""

from __future__ import annotations

import json

import pytest

from sa_qd_master.cli.main import main
from sa_qd_master.runs.config import ConfigError, load_config

CONFIG_CASES = [
    ("rate_hz = 5000", "rate_hz"),
    ("rate_hz = inf", "rate_hz"),
    ("rate_hz = nan", "rate_hz"),
    ("rate_hz = 0.001", "rate_hz"),
    ("[measures.goal_distance]\nbins = 1000000\n[measures.rationality]\nbins = 1000000", "measures.*.bins"),
    ("[dispatch]\nrequest_timeout_s = inf", "dispatch.request_timeout_s"),
    ("[dispatch]\nrequest_timeout_s = nan", "dispatch.request_timeout_s"),
    ("[dispatch]\nin_flight_per_worker = 100000", "dispatch.in_flight_per_worker"),
]


@pytest.mark.parametrize("toml,key", CONFIG_CASES, ids=[c[0].replace("\n", " ") for c in CONFIG_CASES])
def test_config_bounds(tmp_path, toml, key):
    path = tmp_path / "bad.toml"
    path.write_text('space = "distance-rationality"\n' + toml + "\n" if toml.startswith("[") else toml + "\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(key), str(info.value)


def test_rate_limits_are_the_workers():
    from sa_qd_master.runs.config import RunConfig
    from sa_qd_worker.sim.episode import RATE_LIMITS_HZ

    assert RunConfig(rate_hz=RATE_LIMITS_HZ[0]).rate_hz == 1.0
    assert RunConfig(rate_hz=RATE_LIMITS_HZ[1]).rate_hz == 1000.0


FLAG_CASES = [
    (["master", "--transport", "ros", "--wait-workers", "-1"], "--wait-workers"),
    (["master", "--transport", "ros", "--wait-timeout", "nan"], "--wait-timeout"),
    (["master", "--wait-timeout", "inf"], "--wait-timeout"),
    (["master", "--procs", "-3"], "--procs"),
    (["master", "--progress-every", "0"], "--progress-every"),
    (["worker", "--wait-timeout", "-1"], "--wait-timeout"),
    (["worker", "--wait-timeout", "nan"], "--wait-timeout"),
    (["worker", "--id-check", "inf"], "--id-check"),
]


@pytest.mark.parametrize("argv,flag", FLAG_CASES, ids=[" ".join(a) for a, _ in FLAG_CASES])
def test_numeric_flags_refused_by_argparse(capsys, argv, flag):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {flag}" in err and "Traceback" not in err


@pytest.fixture
def no_lease(monkeypatch):
    import sa_qd_worker.cli.worker as worker

    monkeypatch.setattr(worker, "use_short_lease", lambda: None)


@pytest.mark.parametrize("extra,message", [
    (["--id", "wörker"], "worker id: expected ASCII letters"),
    (["--id", "w1", "--namespace", "/sa qd/workers"], "prefix: expected an absolute ROS namespace"),
    (["--id", "w1", "--namespace", "relative"], "prefix: expected an absolute ROS namespace"),
], ids=["non-ascii-id", "prefix-with-space", "relative-prefix"])
def test_worker_names_refused_before_ros(tmp_path, capsys, no_lease, extra, message):
    assert main(["worker", *extra, "--bag-dir", str(tmp_path / "bags")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_unwritable_bag_dir_refused(tmp_path, capsys, no_lease):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["worker", "--id", "w1", "--bag-dir", str(blocker / "bags")]) == 2
    err = capsys.readouterr().err
    assert "--bag-dir" in err and "not a writable directory" in err


def test_deep_and_huge_scenario_files_refused(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    assert main(["evaluate", str(deep)]) == 2
    assert "nested 100000 levels deep" in capsys.readouterr().err
    huge = tmp_path / "huge.json"
    with open(huge, "wb") as fh:  # sparse: refused by its size, never read
        fh.truncate(60 * 1024 * 1024)
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert main(["evaluate", str(huge)]) == 2
    assert "62914560 bytes (at most 1048576)" in capsys.readouterr().err
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 50 * 1024  # KiB: nothing read


@pytest.mark.parametrize("options,message", [
    ('{"rate_hz": 1' + "0" * 400 + "}", "options_json: an integer of 401 digits"),
    ('{"rate_hz": 1e400}', "options_json.rate_hz: expected a finite number"),
    ('{"rate_hz": NaN}', "options_json.rate_hz: expected a finite number"),
    ("[" * 100_000 + "]" * 100_000, "options_json: 200000 characters"),
    ('{"policy": ' + "[" * 1000 + "]" * 1000 + "}", "options_json: nested 1001 levels deep"),
], ids=["int-10^400", "float-overflow", "nan", "100k-deep", "1000-deep"])
def test_request_options_bounds(options, message):
    from sa_qd_worker.ros.request_options import parse_options

    with pytest.raises(ValueError) as info:
        parse_options(options)
    assert str(info.value).startswith(message), str(info.value)
    assert len(str(info.value)) < 200


def test_run_id_bounds():
    from sa_qd_worker.ros.request_options import check_run_id

    assert check_run_id("a1b2c3d4e5f6") == "a1b2c3d4e5f6" and check_run_id("") == ""
    with pytest.raises(ValueError, match=r"run_id: 300 characters \(at most 64\)"):
        check_run_id("r" * 300)
    for bad in ("../../etc", "a/b", "ü", ".hidden"):
        with pytest.raises(ValueError, match="run_id: expected letters"):
            check_run_id(bad)


def test_scenario_json_text_bounded():
    from sa_qd_assist.core.scenario import Scenario, ScenarioError

    with pytest.raises(ScenarioError, match="nested"):
        Scenario.from_json("[" * 100_000 + "]" * 100_000)
    d = {"goals": [[10**400, 0.1]], "human_goal": 0, "disturbances": [0] * 5, "obstacle": None}
    with pytest.raises(ScenarioError, match="goals"):
        Scenario.from_dict(d)
    with pytest.raises(ScenarioError, match="integer of 401 digits"):
        Scenario.from_json(json.dumps(d))


def test_discovery_is_localhost_unless_asked():
    """Issue 15.7: every sa-qd command and script is localhost-only by default."""
    from sa_qd_master.cli.main import localhost_discovery_by_default

    env: dict[str, str] = {}
    assert localhost_discovery_by_default(env) == "LOCALHOST" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert localhost_discovery_by_default(env) == "SUBNET"
    from pathlib import Path

    for script in ("worker.sh", "master.sh"):
        text = (Path(__file__).resolve().parents[2] / "scripts" / script).read_text()
        assert 'ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"' in text
