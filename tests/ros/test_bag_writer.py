"""sa_qd_worker.ros.bag: MCAP rosbag2 folders, written partial then renamed, read by both readers."""

from __future__ import annotations

import io

import pytest

from sa_qd_assist.ros import conversions as cv
from sa_qd_worker.ros.bag import BagRecorder, choose_bag_path, read_messages

SC = {"goals": [[0.05, 0.1]], "human_goal": 0, "disturbances": [0.0] * 5, "obstacle": None}


def _write(path, compression="zstd"):
    from rclpy.serialization import serialize_message

    rec = BagRecorder(path, start_wall_ns=1_000_000_000, compression=compression,
                      custom_data={"sa_qd.policy": "ho"})
    rec.add_topic("/w/ee_pose", "geometry_msgs/msg/PoseStamped")
    rec.add_topic("/w/scenario", "sa_qd_msgs/msg/Scenario", latched=True)
    rec.write("/w/scenario", 0, serialize_message(cv.scenario_msg(SC)))
    for k in range(50):
        rec.write("/w/ee_pose", cv.tick_ns(k, 0.025), serialize_message(cv.pose_msg([k, 0, 0], [0, 0, 0, 1],
                                                                                    cv.tick_ns(k, 0.025))))
    return rec


def test_partial_then_renamed(tmp_path):
    path = choose_bag_path(tmp_path, "run", 4, "w1")
    assert path == tmp_path / "run" / "eval_4_w1"
    rec = _write(path)
    assert not path.exists() and (tmp_path / "run" / "eval_4_w1.partial" / "eval_4_w1").is_dir()
    assert not (tmp_path / "run" / "eval_4_w1.partial" / "eval_4_w1" / "metadata.yaml").exists()
    assert choose_bag_path(tmp_path, "run", 4, "w1").name == "eval_4_w1-2"  # the partial one is taken
    assert rec.close() == path
    assert (path / "metadata.yaml").is_file() and (path / "eval_4_w1.mcap").is_file()
    assert not (tmp_path / "run" / "eval_4_w1.partial").exists()
    msgs = list(read_messages(path))
    assert [m[0] for m in msgs] == ["/w/scenario"] + ["/w/ee_pose"] * 50
    assert msgs[0][2] == 1_000_000_000 and msgs[-1][2] == 1_000_000_000 + 49 * 25_000_000
    assert msgs[-1][3].pose.position.x == 49.0


def test_abort_leaves_partial(tmp_path):
    path = tmp_path / "b"
    rec = _write(path)
    rec.abort()
    assert not path.exists() and (tmp_path / "b.partial").is_dir()
    rec2 = _write(tmp_path / "c")
    rec2.abort(remove=True)
    assert not (tmp_path / "c.partial").exists()


def test_mcap_reader_with_ros2_decoder(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = tmp_path / "d"
    _write(path, compression="none").close()
    with (path / "d.mcap").open("rb") as f:
        out = [(c.topic, m) for _, c, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
               .iter_decoded_messages()]
    assert len(out) == 51 and out[0][1].goal_x == [0.05]


def test_zstd_is_smaller(tmp_path):
    a, b = _write(tmp_path / "z"), _write(tmp_path / "n", compression="none")
    a.close()
    b.close()
    assert a.size_bytes < b.size_bytes
    with pytest.raises(ValueError, match="compression"):
        BagRecorder(tmp_path / "x", start_wall_ns=0, compression="lz4")


def test_metadata_yaml_is_pyyamls(tmp_path):
    """The bag's YAML (metadata.yaml, the QoS profiles) is the text PyYAML's safe dumper
    writes for the same data: plain scalars of every kind a metadata holds (strings that
    need quotes, JSON, multi-line, unicode, ints, bools, None), containers and aliases."""
    import random

    import yaml

    from sa_qd_worker.ros.bag import _dumper, _LibYaml

    words = ["a", "true", "no", "null", "~", "1", "1.5", "0x10", "-", "- x", "a: b", "#x", "'q'", '"dq"', "{j}",
             "/sa_qd/workers/w1/ee_pose", "RIHS01_" + "ab" * 32, "é ü", "line\nbreak", " lead", "trail ", "",
             "x" * 150, '{"goals": [[0.05, 0.1]], "human_goal": 0, "obstacle": null}', "2001-12-14", "yes", "1e5",
             ".inf", "<<", "%x", "@x", "!x", "&x", "*x", "|", ">", "?", ":"]
    rng = random.Random(3)

    def value(depth: int = 0):
        k = rng.random()
        if depth > 3 or k < 0.4:
            return rng.choice([rng.choice(words), rng.randrange(-10**12, 10**12), rng.random() < 0.5, None])
        if k < 0.7:
            return [value(depth + 1) for _ in range(rng.randrange(0, 4))]
        return {rng.choice(words): value(depth + 1) for _ in range(rng.randrange(0, 4))}

    shared = {"a": 1}
    samples = [value() for _ in range(1500)] + [{"p": shared, "q": shared, "l": [shared, shared]}]
    rec = _write(tmp_path / "bag")
    rec.close()
    samples.append(yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text()))
    ref = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    for data in samples:
        text = yaml.dump(data, Dumper=ref, default_flow_style=False, sort_keys=False, allow_unicode=True)
        assert yaml.dump(data, Dumper=_dumper(), default_flow_style=False, sort_keys=False, allow_unicode=True) == text
        for _ in range(2):  # the second time from the memo (lists)
            out = io.StringIO()
            _LibYaml().dump(data, out)
            assert out.getvalue() == text
