"""The arm's URDF for viewers and renderers (pure, no ROS, no PyBullet).

The shipped description (``sa_qd_worker/assets/j2s6s200/j2s6s200.urdf``) has collision
hulls only and mesh paths relative to its folder. Viewers (RViz's RobotModel, Foxglove's
3-D panel, PyBullet's renderer) draw ``<visual>`` elements and need resolvable mesh
paths, so :func:`visual_urdf` returns the same robot with a ``<visual>`` copy of every
``<collision>`` (grey) and each mesh filename turned into ``<mesh_prefix><name>``
(default: a ``file://`` URI of the installed meshes). Kinematics and collision geometry
are unchanged.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET

from sa_qd_worker.sim.arm import ASSET_DIR, URDF_PATH

__all__ = ["default_mesh_prefix", "visual_urdf"]

#: RGBA of the arm's visuals (JACO2 carbon grey).
ARM_RGBA = "0.35 0.37 0.40 1"


def default_mesh_prefix() -> str:
    """``file:///.../assets/j2s6s200/`` of this installation."""
    return (ASSET_DIR.resolve().as_uri()) + "/"


@functools.cache
def visual_urdf(mesh_prefix: str | None = None) -> str:
    """URDF text of the shipped arm with visuals (see the module doc).

    Args:
        mesh_prefix: put before each mesh's path relative to the asset folder
            (``meshes/link_1_0.obj``); ``None`` = :func:`default_mesh_prefix`, ``""`` keeps
            the relative paths.
    """
    prefix = default_mesh_prefix() if mesh_prefix is None else mesh_prefix
    root = ET.parse(URDF_PATH).getroot()
    for link in root.iter("link"):
        for coll in list(link.findall("collision")):
            for mesh in coll.iter("mesh"):
                mesh.set("filename", prefix + mesh.get("filename", ""))
            visual = ET.SubElement(link, "visual")
            for child in coll:
                visual.append(child)
            material = ET.SubElement(visual, "material", name="jaco_grey")
            ET.SubElement(material, "color", rgba=ARM_RGBA)
    return ET.tostring(root, encoding="unicode", xml_declaration=True)
