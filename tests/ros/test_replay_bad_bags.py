"""Issue 15.6: ``sa-qd replay`` of a damaged bag is a one-line message and exit 2, never a
traceback (truncated, halved, empty or missing .mcap; bad metadata YAML)."""

from __future__ import annotations

import shutil

import pytest
from test_bag_writer import _write

from sa_qd_master.cli.main import main
from sa_qd_worker.ros.bag import choose_bag_path


def _damage(path, how):
    mcap = path / f"{path.name}.mcap"
    data = mcap.read_bytes()
    if how == "truncated":
        mcap.write_bytes(data[: len(data) - 30])
    elif how == "halved":
        mcap.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        mcap.write_bytes(b"")
    elif how == "missing-mcap":
        mcap.unlink()
    elif how == "garbage-mcap":
        mcap.write_bytes(b"\x89MCAP0\r\n" + b"\xff" * 500)
    elif how == "bad-yaml":
        (path / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n  : :")
    elif how == "yaml-wrong-shape":
        (path / "metadata.yaml").write_text("- just\n- a list\n")


@pytest.mark.parametrize("how", ["truncated", "halved", "empty", "missing-mcap", "garbage-mcap", "bad-yaml",
                                 "yaml-wrong-shape"])
def test_damaged_bag_is_a_message(tmp_path, capsys, how):
    path = choose_bag_path(tmp_path, "run", 1, "w1")
    _write(path).close()
    _damage(path, how)
    rc = main(["replay", str(path), "--resimulate"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "sa-qd replay:" in err


def test_missing_bag_folder(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "nope")]) == 2
    shutil.rmtree(tmp_path, ignore_errors=True)
    assert "not a complete rosbag2 folder" in capsys.readouterr().err
