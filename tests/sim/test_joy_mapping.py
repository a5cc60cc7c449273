"""sa_qd_worker.sim.joy_mapping: teleop_twist_joy semantics, parameters, the YAML default."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from sa_qd_worker.sim.joy_mapping import JoyMapping, JoyTeleop

CONFIG = Path(__file__).resolve().parents[2] / "sa_qd_worker" / "config" / "joy_teleop.yaml"
AXES = [0.5, -1.0, 0.0, 0.2, 0.0, 0.0]  # left stick half left, fully back; right stick 0.2
LB = [0, 0, 0, 0, 1, 0]
NONE = [0] * 6


def test_enabled_maps_axes_times_scales():
    tele = JoyTeleop(JoyMapping())
    twist = tele.update(AXES, LB)
    # x = axes[1] * 0.05 = -0.05, y = axes[0] * 0.05 = 0.025, no z, no rotation
    np.testing.assert_array_equal(twist, [-0.05, 0.025, 0.0, 0.0, 0.0, 0.0])


def test_dead_man_released_sends_one_zero_then_nothing():
    tele = JoyTeleop(JoyMapping())
    assert tele.update(AXES, NONE) is None  # never enabled: nothing to stop
    assert tele.update(AXES, LB) is not None
    np.testing.assert_array_equal(tele.update(AXES, NONE), np.zeros(6))
    assert tele.update(AXES, NONE) is None
    assert tele.update(AXES, LB) is not None


def test_turbo_button_uses_turbo_scales():
    m = JoyMapping(enable_turbo_button=5)
    twist = JoyTeleop(m).update(AXES, [0, 0, 0, 0, 0, 1])
    np.testing.assert_allclose(twist[:2], [-0.1, 0.05])


def test_without_enable_button_always_maps():
    m = JoyMapping(require_enable_button=False)
    assert JoyTeleop(m).update(AXES, NONE) is not None


def test_deadzone_and_missing_axes():
    m = JoyMapping(axis_linear=(1, 0, 9), scale_linear=(1.0, 1.0, 1.0), deadzone=0.1)
    twist = JoyTeleop(m).update([0.05, 0.5], LB)  # axis 0 inside the deadzone, axis 9 absent
    np.testing.assert_array_equal(twist[:3], [0.5, 0.0, 0.0])
    assert JoyTeleop(m).update([0.5, 0.5], [0]) is None  # button index beyond the message


def test_angular_axes_roll_pitch_yaw():
    m = JoyMapping(axis_angular=(-1, -1, 3), scale_angular=(0.0, 0.0, 2.0))
    twist = JoyTeleop(m).update(AXES, LB)
    assert twist[5] == pytest.approx(0.4) and twist[3] == twist[4] == 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [({"axis_linear": (1, 0)}, "axis_linear: expected 3 values"),
     ({"axis_linear": (1, 0, -2)}, r"axis_linear\[2\]: expected an index >= -1"),
     ({"scale_linear": (0.1, float("nan"), 0.0)}, r"scale_linear\[1\]: expected a finite number"),
     ({"deadzone": 1.0}, r"deadzone: expected a value in \[0, 1\)"),
     ({"enable_button": -1}, "enable_button: expected an index >= 0"),
     ({"require_enable_button": 1}, "require_enable_button: expected a bool")],
    ids=["short", "bad-index", "nan-scale", "deadzone", "no-enable", "bool"],
)
def test_bad_mapping_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        JoyMapping(**kwargs)


def test_params_round_trip_and_unknown_name():
    m = JoyMapping(axis_linear=(3, 2, -1), scale_angular_turbo=(0.1, 0.2, 0.3), enable_button=1)
    assert JoyMapping.from_params(m.to_params()) == m
    with pytest.raises(ValueError, match=r"axis_linear\.w: unknown"):
        JoyMapping.from_params({"axis_linear.w": 1})
    with pytest.raises(ValueError, match="speed: unknown"):
        JoyMapping.from_params({"speed": 1})


def test_yaml_default_config_matches_defaults_and_comments_every_value():
    text = CONFIG.read_text()
    params = yaml.safe_load(text)["/**"]["ros__parameters"]
    flat = {}
    for key, value in params.items():
        if isinstance(value, dict):
            flat.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            flat[key] = value
    assert JoyMapping.from_params(flat) == JoyMapping()
    assert set(flat) == set(JoyMapping().to_params())
    value_lines = [ln for ln in text.splitlines() if ":" in ln and not ln.lstrip().startswith("#")
                   and not ln.strip().endswith(":") and "ros__parameters" not in ln]
    assert value_lines and all("#" in ln for ln in value_lines)


def test_clip_user_twist_limits_translation_keeps_direction():
    import numpy as np

    from sa_qd_worker.sim.joy_mapping import USER_MAX_SPEED, clip_user_twist

    assert USER_MAX_SPEED == pytest.approx(0.05)
    keyboard = clip_user_twist([0.5, 0.0, 0.0, 0.0, 0.0, 1.0])  # teleop_twist_keyboard's default 'i'
    assert keyboard.tolist() == pytest.approx([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    diag = clip_user_twist([0.3, -0.4, 0.0, 0.1, 0.0, 0.0])
    assert np.linalg.norm(diag[:3]) == pytest.approx(0.05) and diag[:2].tolist() == pytest.approx([0.03, -0.04])
    slow = clip_user_twist([0.01, 0.02, 0.0, 0.0, 0.0, 0.0])
    assert slow.tolist() == [0.01, 0.02, 0.0, 0.0, 0.0, 0.0]  # below the limit: unchanged
    assert clip_user_twist([0.5, 0, 0, 0, 0, 0], 0.1)[0] == pytest.approx(0.1)
    assert clip_user_twist([float("nan"), 0, 0, 0, 0, 0]).tolist() == [0.0] * 6
    with pytest.raises(ValueError, match="max_speed"):
        clip_user_twist([0.0] * 6, -1.0)
    with pytest.raises(ValueError, match="6 numbers"):
        clip_user_twist([0.0] * 3)
