"""A robot's URDF for viewers and renderers (pure, no ROS, no PyBullet).

Viewers (RViz's RobotModel, Foxglove's 3-D panel, PyBullet's renderer) draw ``<visual>``
elements and need resolvable mesh paths, so :func:`visual_urdf` returns the robot's URDF
(:class:`~sa_qd_worker.sim.robots.RobotSpec`, default the JACO2) with a ``<visual>`` copy of
the ``<collision>`` elements of every link that has no visual (grey), and each mesh filename
turned into ``<mesh_prefix><name>`` (default: a ``file://`` URI of the URDF's folder; a
``package://`` prefix, which PyBullet reads relative to the URDF, is dropped first).
Kinematics and collision geometry are unchanged.

The shipped JACO2 description (``sa_qd_worker/assets/j2s6s200/j2s6s200.urdf``) has collision
hulls only, with mesh paths relative to its folder; the Panda of ``pybullet_data`` has visual
meshes of its own (``package://meshes/...``).
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from pathlib import Path

from sa_qd_worker.sim.robots import RobotSpec, resolve_robot

__all__ = ["default_mesh_prefix", "visual_urdf"]

#: RGBA of the added visuals (JACO2 carbon grey).
ARM_RGBA = "0.35 0.37 0.40 1"
_PACKAGE = "package://"


def default_mesh_prefix(robot: RobotSpec | str | None = None) -> str:
    """``file:///.../`` of the folder of the robot's URDF (default the JACO2's
    ``assets/j2s6s200/``) in this installation."""
    return Path(resolve_robot(robot).urdf).parent.resolve().as_uri() + "/"


def _mesh_name(filename: str) -> str:
    return filename[len(_PACKAGE):] if filename.startswith(_PACKAGE) else filename


def visual_urdf(mesh_prefix: str | None = None, robot: RobotSpec | str | None = None) -> str:
    """URDF text of the robot with visuals (see the module doc).

    Args:
        mesh_prefix: put before each mesh's path relative to the URDF's folder
            (``meshes/link_1_0.obj``); ``None`` = :func:`default_mesh_prefix`, ``""`` keeps
            the relative paths.
        robot: a spec or a robot name (default jaco2).
    """
    return _visual_urdf(mesh_prefix, resolve_robot(robot))


@functools.cache
def _visual_urdf(mesh_prefix: str | None, spec: RobotSpec) -> str:
    prefix = default_mesh_prefix(spec) if mesh_prefix is None else mesh_prefix
    root = ET.parse(spec.urdf).getroot()
    for link in root.iter("link"):
        for vis in link.findall("visual"):
            for mesh in vis.iter("mesh"):
                mesh.set("filename", prefix + _mesh_name(mesh.get("filename", "")))
        has_visual = link.find("visual") is not None
        for coll in list(link.findall("collision")):
            for mesh in coll.iter("mesh"):
                mesh.set("filename", prefix + _mesh_name(mesh.get("filename", "")))
            if has_visual:
                continue
            visual = ET.SubElement(link, "visual")
            for child in coll:
                visual.append(child)
            material = ET.SubElement(visual, "material", name="jaco_grey")
            ET.SubElement(material, "color", rgba=ARM_RGBA)
    return ET.tostring(root, encoding="unicode", xml_declaration=True)
