"""Pictures of an episode: the arm, the bottles, the obstacle and the user's waypoints drawn
by PyBullet's CPU renderer (``ER_TINY_RENDERER``, headless), the belief as bars on top
(pure, no ROS; ``sa-qd replay BAG --video OUT`` feeds it the recorded joint states).

:class:`EpisodeRenderer` owns its own ``pybullet.DIRECT`` client (never the simulation's):
the arm from :func:`sa_qd_worker.sim.robot_description.visual_urdf`, visual-only bodies
for the rest. :func:`write_video` writes frames as GIF (Pillow) or MP4 (``ffmpeg``, which
must be on ``PATH``).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pybullet

from sa_qd_assist.core import frame
from sa_qd_worker.sim import arm_scenery
from sa_qd_worker.sim.robot_description import visual_urdf
from sa_qd_worker.sim.robots import RobotSpec, resolve_robot

__all__ = ["VIDEO_FORMATS", "EpisodeRenderer", "VideoError", "write_video"]

#: Output suffixes: GIF (Pillow), MP4 (ffmpeg), PNG (one frame).
VIDEO_FORMATS: tuple[str, ...] = (".gif", ".mp4", ".png")
#: Colours of the goals (bars and bottles), RGB 0..255.
GOAL_COLOURS: tuple[tuple[int, int, int], ...] = ((46, 134, 222), (230, 126, 34), (39, 174, 96))


class VideoError(ValueError):
    """The video cannot be written (unknown format, no ffmpeg for MP4)."""


class EpisodeRenderer:
    """Renders the scene of ``scene`` with the arm at given joint angles.

    Args:
        scene: :class:`sa_qd_assist.core.scene.Scene` (base frame).
        waypoints: (k, 3) the simulated user's waypoints [m] or None.
        human_goal: index of the user's goal (marked in the overlay) or None.
        width, height: image size [px].
        robot: a :class:`~sa_qd_worker.sim.robots.RobotSpec` or a robot name (default jaco2).
    """

    def __init__(self, scene: Any, *, waypoints: Any = None, human_goal: int | None = None,
                 width: int = 320, height: int = 240, robot: RobotSpec | str | None = None) -> None:
        self.scene, self.human_goal = scene, human_goal
        self.width, self.height = int(width), int(height)
        self._cid = cid = pybullet.connect(pybullet.DIRECT)
        with tempfile.TemporaryDirectory() as tmp:
            urdf = Path(tmp) / "arm.urdf"
            spec = resolve_robot(robot)
            urdf.write_text(visual_urdf(str(Path(spec.urdf).parent.resolve()) + "/", spec))
            self._robot = pybullet.loadURDF(str(urdf), basePosition=spec.base_position, useFixedBase=True,
                                            physicsClientId=cid)
        joints = {pybullet.getJointInfo(self._robot, j, physicsClientId=cid)[1].decode(): j
                  for j in range(pybullet.getNumJoints(self._robot, physicsClientId=cid))}
        self._joint_ids = joints

        def body(shape: int, pos: Sequence[float], rgba: Sequence[float], **kw: Any) -> int:
            vis = pybullet.createVisualShape(shape, rgbaColor=list(rgba), physicsClientId=cid, **kw)
            return pybullet.createMultiBody(0.0, -1, vis, basePosition=list(pos), physicsClientId=cid)

        body(pybullet.GEOM_BOX, arm_scenery.TABLE_CENTER, (0.75, 0.62, 0.45, 1),
             halfExtents=arm_scenery.TABLE_HALF_EXTENTS)
        self._bottles = []
        for i, goal in enumerate(scene.goals):
            x, y, z = (float(v) for v in goal.position)
            rgb = [c / 255 for c in GOAL_COLOURS[i % len(GOAL_COLOURS)]]
            self._bottles.append(body(pybullet.GEOM_CYLINDER, (x, y, z + 0.5 * frame.BOTTLE_HEIGHT), (*rgb, 1.0),
                                      radius=frame.BOTTLE_RADIUS, length=frame.BOTTLE_HEIGHT))
        if scene.obstacle_center is not None:
            body(pybullet.GEOM_SPHERE, scene.obstacle_center, (0.85, 0.15, 0.1, 0.8), radius=scene.obstacle_radius)
        for p in ([] if waypoints is None else np.asarray(waypoints).tolist()):
            body(pybullet.GEOM_SPHERE, p, (1.0, 0.8, 0.1, 1.0), radius=0.006)
        self._view = pybullet.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[0.42, 0.0, 0.08], distance=1.05, yaw=15.0, pitch=-28.0, roll=0.0,
            upAxisIndex=2, physicsClientId=cid)
        self._proj = pybullet.computeProjectionMatrixFOV(fov=50.0, aspect=self.width / self.height,
                                                         nearVal=0.05, farVal=5.0, physicsClientId=cid)

    def render(self, joints: dict[str, float], *, belief: Sequence[float] | None = None,
               caption: str = "") -> np.ndarray:
        """(height, width, 3) uint8 image with the arm at ``joints`` (name -> angle [rad])
        and the belief bars (one per goal) and ``caption`` drawn on top."""
        cid = self._cid
        for name, q in joints.items():
            if name in self._joint_ids:
                pybullet.resetJointState(self._robot, self._joint_ids[name], float(q), physicsClientId=cid)
        _, _, rgba, _, _ = pybullet.getCameraImage(self.width, self.height, self._view, self._proj,
                                                   renderer=pybullet.ER_TINY_RENDERER, physicsClientId=cid)
        img = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
        return self._overlay(img, belief, caption)

    def _overlay(self, img: np.ndarray, belief: Sequence[float] | None, caption: str) -> np.ndarray:
        from PIL import Image, ImageDraw

        im = Image.fromarray(img)
        draw = ImageDraw.Draw(im)
        if caption:
            draw.text((6, 4), caption, fill=(0, 0, 0))
        if belief is not None:  # bottom left, over the table
            bar_w, x0, y0 = 90, 6, self.height - 6 - 14 * len(belief)
            for i, p in enumerate(belief):
                y = y0 + 14 * i
                colour = GOAL_COLOURS[i % len(GOAL_COLOURS)]
                draw.rectangle((x0, y, x0 + bar_w, y + 10), outline=(60, 60, 60), fill=(255, 255, 255))
                draw.rectangle((x0, y, x0 + round(bar_w * min(1.0, max(0.0, float(p)))), y + 10), fill=colour)
                mark = " user" if i == self.human_goal else ""
                draw.text((x0 + bar_w + 4, y - 1), f"g{i} {float(p):.2f}{mark}", fill=(0, 0, 0))
        return np.asarray(im)

    def close(self) -> None:
        """Disconnect the renderer's PyBullet client (idempotent)."""
        if self._cid is not None:
            pybullet.disconnect(physicsClientId=self._cid)
            self._cid = None

    def __enter__(self) -> EpisodeRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_video(frames: Sequence[np.ndarray], out: str | Path, *, fps: float) -> Path:
    """Write ``frames`` (uint8 (h, w, 3)) to ``out``: ``.gif`` (Pillow), ``.mp4`` (ffmpeg,
    H.264) or ``.png`` (the last frame). Returns the path.

    Raises:
        VideoError: another suffix, no frames, or ``.mp4`` without ``ffmpeg`` on ``PATH``.
    """
    from PIL import Image

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in VIDEO_FORMATS:
        raise VideoError(f"--video: expected a file ending in {', '.join(VIDEO_FORMATS)}, got {out.name}")
    if not frames:
        raise VideoError("--video: the bag holds no joint states to draw")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise VideoError("--video: MP4 needs ffmpeg on PATH, which is not installed; write a .gif instead "
                         "(or install ffmpeg, e.g. apt-get install ffmpeg)")
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".png":
        Image.fromarray(frames[-1]).save(out)
    elif suffix == ".gif":
        images = [Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in frames]
        images[0].save(out, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0,
                       optimize=False)
    else:
        h, w, _ = frames[0].shape
        cmd = ["ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
               "-r", f"{fps:g}", "-i", "-", "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(out)]
        subprocess.run(cmd, input=b"".join(np.ascontiguousarray(f).tobytes() for f in frames), check=True)
    return out
