"""Joystick axes/buttons -> twist, the way ``teleop_twist_joy`` maps them (pure, no ROS).

Semantics (teleop_twist_joy's ``TeleopTwistJoy::Impl::joyCallback``):

* with ``require_enable_button`` the twist is only produced while the dead-man button
  ``enable_button`` is held; ``enable_turbo_button`` (>= 0) held instead uses the
  ``*_turbo`` scales;
* each twist component is ``axes[axis] * scale`` (an axis index of -1, or beyond the
  message's axes, gives 0);
* when the dead-man button is released a single zero twist is sent, then nothing until it
  is pressed again (so a stale command never keeps the robot moving);
* without ``require_enable_button`` a twist is produced for every message.

Our addition: ``deadzone``: axis values with ``|a| <= deadzone`` count as 0 (joy drivers
usually do this; a sim or a bag may not).

Twist order: ``[linear x, y, z, angular x (roll), y (pitch), z (yaw)]`` [m/s, rad/s].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from sa_qd_worker.sim.human_model import HUMAN_CLIP_NORM, USER_TRANSLATION_SCALE

__all__ = ["ANGULAR_KEYS", "LINEAR_KEYS", "USER_MAX_SPEED", "JoyMapping", "JoyTeleop", "clip_user_twist"]

#: The simulated user's top speed [m/s] (its clip norm times the reference's input
#: scaling): real user input is clipped to it by default (``sa-qd live --max-speed``).
USER_MAX_SPEED: float = HUMAN_CLIP_NORM * USER_TRANSLATION_SCALE


def clip_user_twist(twist: Sequence[float], max_speed: float = USER_MAX_SPEED) -> np.ndarray:
    """A real user's twist limited like the simulated user's: the translation (linear x, y,
    z) scaled down to norm ``max_speed`` [m/s] if longer, direction kept; rotation zeroed
    (the policies hold the gripper's orientation). Non-finite input gives a zero twist.

    Raises:
        ValueError: ``twist`` is not 6 numbers, or ``max_speed`` is not a finite value >= 0.
    """
    if not (math.isfinite(max_speed) and max_speed >= 0.0):
        raise ValueError(f"max_speed: expected a finite speed >= 0 [m/s], got {max_speed!r}")
    v = np.asarray(twist, dtype=np.float64)
    if v.shape != (6,):
        raise ValueError(f"twist: expected 6 numbers, got shape {v.shape}")
    out = np.zeros(6)
    if not np.all(np.isfinite(v[:3])):
        return out
    out[:3] = v[:3]
    norm = math.sqrt(float(out[:3] @ out[:3]))
    if norm > max_speed:
        out[:3] *= max_speed / norm
    return out


#: Parameter sub-keys of ``axis_linear`` / ``scale_linear`` (-> twist linear x, y, z).
LINEAR_KEYS: tuple[str, str, str] = ("x", "y", "z")
#: Parameter sub-keys of ``axis_angular`` / ``scale_angular`` (-> twist angular x, y, z).
ANGULAR_KEYS: tuple[str, str, str] = ("roll", "pitch", "yaw")


def _int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}: expected an integer, got {value!r}")
    if value < -1:
        raise ValueError(f"{name}: expected an index >= -1 (-1 = unused), got {value}")
    return int(value)


def _float(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name}: expected a finite number, got {out}")
    return out


@dataclass(frozen=True)
class JoyMapping:
    """Axis/button mapping and scales (defaults: ``config/joy_teleop.yaml``).

    Attributes:
        axis_linear (tuple[int, int, int]): joy axis of linear x, y, z (-1 = unused).
        scale_linear (tuple[float, float, float]): [m/s] at full deflection.
        scale_linear_turbo (tuple[float, float, float]): [m/s] with the turbo button.
        axis_angular (tuple[int, int, int]): joy axis of roll, pitch, yaw (-1 = unused).
        scale_angular (tuple[float, float, float]): [rad/s] at full deflection.
        scale_angular_turbo (tuple[float, float, float]): [rad/s] with the turbo button.
        require_enable_button (bool): only move while the dead-man button is held.
        enable_button (int): dead-man button index.
        enable_turbo_button (int): turbo button index, -1 = none.
        deadzone (float): axis values with ``|a| <= deadzone`` count as 0, in [0, 1).

    Raises:
        ValueError: a malformed value (the message names it).
    """

    axis_linear: tuple[int, int, int] = (1, 0, -1)
    scale_linear: tuple[float, float, float] = (0.05, 0.05, 0.0)
    scale_linear_turbo: tuple[float, float, float] = (0.1, 0.1, 0.0)
    axis_angular: tuple[int, int, int] = (-1, -1, -1)
    scale_angular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale_angular_turbo: tuple[float, float, float] = (0.0, 0.0, 0.0)
    require_enable_button: bool = True
    enable_button: int = 4
    enable_turbo_button: int = -1
    deadzone: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name.startswith("axis_"):
                value = tuple(_int(v, f"{f.name}[{i}]") for i, v in enumerate(self._triple(value, f.name)))
            elif f.name.startswith("scale_"):
                value = tuple(_float(v, f"{f.name}[{i}]") for i, v in enumerate(self._triple(value, f.name)))
            elif f.name == "require_enable_button":
                if not isinstance(value, (bool, np.bool_)):
                    raise ValueError(f"require_enable_button: expected a bool, got {value!r}")
                value = bool(value)
            elif f.name in ("enable_button", "enable_turbo_button"):
                value = _int(value, f.name)
            elif f.name == "deadzone":
                value = _float(value, f.name)
                if not 0.0 <= value < 1.0:
                    raise ValueError(f"deadzone: expected a value in [0, 1), got {value}")
            object.__setattr__(self, f.name, value)
        if self.enable_button < 0 and self.require_enable_button:
            raise ValueError("enable_button: expected an index >= 0 when require_enable_button is true, got -1")

    @staticmethod
    def _triple(value: Any, name: str) -> Sequence[Any]:
        if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) or len(value) != 3:
            raise ValueError(f"{name}: expected 3 values, got {value!r}")
        return value

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> JoyMapping:
        """Build from flat ROS parameter names (``axis_linear.x``, ``scale_angular.yaw``, ...).

        Missing names keep the defaults.

        Raises:
            ValueError: an unknown name or a malformed value.
        """
        default = cls()
        kwargs: dict[str, Any] = {}
        known = {f.name for f in fields(cls)}
        groups: dict[str, list[Any]] = {}
        for key, value in params.items():
            if "." in key:
                group, sub = key.split(".", 1)
                keys = LINEAR_KEYS if "linear" in group else ANGULAR_KEYS
                if group not in known or sub not in keys:
                    raise ValueError(f"{key}: unknown joystick parameter")
                arr = groups.setdefault(group, list(getattr(default, group)))
                arr[keys.index(sub)] = value
            elif key in known:
                kwargs[key] = value
            else:
                raise ValueError(f"{key}: unknown joystick parameter")
        kwargs.update({g: tuple(v) for g, v in groups.items()})
        return cls(**kwargs)

    def to_params(self) -> dict[str, Any]:
        """Flat ROS parameter names and values (the inverse of :meth:`from_params`)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                keys = LINEAR_KEYS if "linear" in f.name else ANGULAR_KEYS
                for k, v in zip(keys, value, strict=True):
                    out[f"{f.name}.{k}"] = v
            else:
                out[f.name] = value
        return out


def _pressed(buttons: Sequence[int], index: int) -> bool:
    return 0 <= index < len(buttons) and bool(buttons[index])


class JoyTeleop:
    """The stateful mapper: one call per ``sensor_msgs/Joy`` message.

    Args:
        mapping: the axis/button mapping.
    """

    def __init__(self, mapping: JoyMapping | None = None) -> None:
        self.mapping = mapping or JoyMapping()
        self._sent_disable = True  # nothing to stop before the first enable

    def _axes(self, axes: Sequence[float], index: tuple[int, int, int],
              scale: tuple[float, float, float]) -> np.ndarray:
        out = np.zeros(3)
        for i in range(3):
            a = index[i]
            if 0 <= a < len(axes):
                v = float(axes[a])
                if math.isfinite(v) and abs(v) > self.mapping.deadzone:
                    out[i] = v * scale[i]
        return out

    def update(self, axes: Sequence[float], buttons: Sequence[int]) -> np.ndarray | None:
        """Map one joystick message.

        Args:
            axes (Sequence[float]): (n_axes,) axis values in [-1, 1].
            buttons (Sequence[int]): (n_buttons,) 0/1 button states.
        Returns:
            (6,) twist [m/s, rad/s] to publish, or None (publish nothing).
        """
        m = self.mapping
        turbo = m.enable_turbo_button >= 0 and _pressed(buttons, m.enable_turbo_button)
        enabled = (not m.require_enable_button) or _pressed(buttons, m.enable_button)
        if turbo:
            lin, ang = m.scale_linear_turbo, m.scale_angular_turbo
        elif enabled:
            lin, ang = m.scale_linear, m.scale_angular
        else:
            if not self._sent_disable:
                self._sent_disable = True
                return np.zeros(6)
            return None
        self._sent_disable = False
        twist = np.zeros(6)
        twist[:3] = self._axes(axes, m.axis_linear, lin)
        twist[3:] = self._axes(axes, m.axis_angular, ang)
        return twist
