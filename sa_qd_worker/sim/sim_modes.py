"""The simulation modes, named once: every flag, config key and request option reads them here.

``kinematic``: the joint velocities of the commanded twist integrated (the paper's setting;
the default). ``dynamic``: full PyBullet physics, the joints driven by velocity motors.
"""

from __future__ import annotations

__all__ = ["DEFAULT_SIM_MODE", "SIM_MODES"]

SIM_MODES: tuple[str, ...] = ("kinematic", "dynamic")
DEFAULT_SIM_MODE = "kinematic"
