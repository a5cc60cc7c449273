#!/usr/bin/env python3
"""Benchmark JacoArm: wall time per 10 s episode and tracking error, per mode and control rate.

An episode = ``reset(scene)`` then, per control tick, ``step(twist, dt)``, ``ee_pose()``,
``joint_state()`` and ``obstacle_contact()`` (what ``sa_qd_worker.sim.episode`` calls), with a
smooth varying command (0.02-0.1 m/s) and an obstacle sphere off the path. Tracking error =
distance of the grasp point from the integrated reference after each tick. The last row,
kinematic at the physics rate (240 Hz), is the "Jacobian re-evaluated every physics
substep" variant, for comparison with holding qdot over a control period.

Usage: ``.venv/bin/python scripts/benchmarks/bench_arm.py [--repeats 5] [--seconds 10]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from sa_qd_assist.core import frame
from sa_qd_assist.core.scene import Goal, Scene
from sa_qd_worker.sim.arm import JacoArm


def bench_scene() -> Scene:
    """Two goals and an obstacle beside the path."""
    goals = []
    for x in (0.05, 0.2):
        pos = frame.paper_to_base(x, 0.15, 0.0)
        target = pos + np.array([-frame.GRASP_OFFSET, 0.0, frame.TARGET_Z])
        goals.append(
            Goal(position=pos, targets=target[None], target_quats=np.array([frame.EE_QUAT_XYZW]))
        )
    return Scene(
        goals=tuple(goals),
        obstacle_center=frame.start_position() + np.array([0.1, 0.2, 0.0]),
        obstacle_radius=0.05,
    )


def command(t: float) -> np.ndarray:
    """(6,) twist [m/s] at time t [s]: forward with lateral and vertical weaving."""
    return np.array(
        [
            0.03 + 0.02 * math.sin(0.7 * t),
            0.06 * math.sin(0.9 * t),
            0.02 * math.cos(1.7 * t),
            0,
            0,
            0,
        ]
    )


def episode(
    arm: JacoArm, scene: Scene, rate_hz: float, seconds: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """One episode: (wall time [s], (n, 3) positions, (n,) tracking errors [m])."""
    dt = 1.0 / rate_hz
    n = round(seconds * rate_hz)
    twists = [command(k * dt) for k in range(n)]
    pos_log = np.empty((n, 3))
    err = np.empty(n)
    t0 = time.perf_counter()
    arm.reset(scene)
    for k in range(n):
        arm.step(twists[k], dt)
        pos, _ = arm.ee_pose()
        arm.joint_state()
        arm.obstacle_contact()
        pos_log[k] = pos
    wall = time.perf_counter() - t0
    # Tracking error (not timed): replay and compare with the reference.
    arm.reset(scene)
    for k in range(n):
        arm.step(twists[k], dt)
        err[k] = np.linalg.norm(arm.ee_pose()[0] - arm.reference_pose()[0])
    return wall, pos_log, err


def benchmark_arm(
    modes=("kinematic", "dynamic"), rates=(10, 20, 40), seconds: float = 10.0, repeats: int = 5
) -> list[dict]:
    """Rows {mode, rate_hz, ms_per_episode (best of repeats), track_max_mm, track_rms_mm,
    kin_dyn_mm} (tracking errors [mm])."""
    scene = bench_scene()
    arms = {m: JacoArm(mode=m) for m in modes}
    rows = []
    try:
        for rate in rates:
            logs = {}
            for mode in modes:
                walls = []
                for _ in range(repeats):
                    wall, pos, err = episode(arms[mode], scene, rate, seconds)
                    walls.append(wall)
                logs[mode] = pos
                rows.append(
                    dict(
                        mode=mode,
                        rate_hz=rate,
                        ms_per_episode=1e3 * min(walls),
                        track_max_mm=1e3 * float(err.max()),
                        track_rms_mm=1e3 * float(np.sqrt(np.mean(err**2))),
                    )
                )
            if len(logs) == 2:
                diff = 1e3 * float(
                    np.max(np.linalg.norm(logs["kinematic"] - logs["dynamic"], axis=1))
                )
                for row in rows[-2:]:
                    row["kin_dyn_mm"] = diff
        if "kinematic" in modes:
            wall, _, err = episode(arms["kinematic"], scene, arms["kinematic"].physics_hz, seconds)
            rows.append(
                dict(
                    mode="kinematic",
                    rate_hz=arms["kinematic"].physics_hz,
                    ms_per_episode=1e3 * wall,
                    track_max_mm=1e3 * float(err.max()),
                    track_rms_mm=1e3 * float(np.sqrt(np.mean(err**2))),
                )
            )
    finally:
        for a in arms.values():
            a.close()
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    with JacoArm() as _:
        ctor_ms = 1e3 * (time.perf_counter() - t0)
    print(f"JacoArm() construction: {ctor_ms:.1f} ms")
    print(
        f"{'mode':<10} {'rate':>6} {'ms/episode':>11} {'track max':>10} "
        f"{'track rms':>10} {'kin-dyn':>8}"
    )
    for r in benchmark_arm(seconds=args.seconds, repeats=args.repeats):
        kd = f"{r['kin_dyn_mm']:.4f}" if "kin_dyn_mm" in r else "-"
        print(
            f"{r['mode']:<10} {r['rate_hz']:>4}Hz {r['ms_per_episode']:>11.1f} "
            f"{r['track_max_mm']:>8.4f}mm "
            f"{r['track_rms_mm']:>8.4f}mm {kd:>8}"
        )
    print(
        f"(episode = {args.seconds:g} s sim; best of {args.repeats}; track = |p - p_ref|; "
        "kin-dyn = max "
        "distance between the modes' paths [mm])"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
