#!/usr/bin/env python3
"""Convert the Kinova JACO2 j2s6s200 description to a light PyBullet description (one-off).

Source: the ``example-robot-data`` wheel's ``robots/kinova_description`` (URDF + COLLADA
meshes, BSD, from Kinovarobotics/kinova-ros). Output (``sa_qd_worker/assets/j2s6s200/``):

* ``j2s6s200.urdf``: the same kinematic chain, joint limits and inertials; no visuals; each
  link's collision geometry replaced by a few simplified convex hulls (``meshes/*.obj``).
  The finger links are *fixed* in the source, so they are merged into ``j2s6s200_link_6``
  (their hulls become extra collision elements of link 6 and their inertia is added to it).
  A fixed, massless ``j2s6s200_grasp_point`` link is added: the grasp point between the
  fingers (see ``GRASP_POINT_IN_LINK6``), with z along the approach direction and y along the
  finger (closing) axis.
* ``LICENSE`` (copied from the wheel + the upstream notice) and ``README.md`` are written by hand.

Hull construction per collision mesh (all deterministic):

1. Parse the COLLADA XML (``xml.etree``), apply node matrices and ``<unit meter>``.
2. Optionally split the mesh by one or two axis-aligned planes if that reduces the total hull
   volume by at least ``--split-gain`` (L-shaped wrist links); triangle edges cut by a plane
   add their intersection points to both sides, so the union of the pieces' hulls still
   covers the mesh.
3. Per piece: the exact hull (``scipy.spatial.ConvexHull``), then a greedy inner
   simplification to at most ``--max-vertices`` hull vertices (start from the axis and
   diagonal extremes, repeatedly add the vertex farthest outside the current hull). The
   remaining error (largest plane distance of an exact hull vertex outside the simplified
   hull) is printed and is a few millimetres at most.

Usage: ``.venv/bin/python scripts/convert_jaco_description.py [--src DIR] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import sysconfig
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

COLLADA_NS = {"c": "http://www.collada.org/2005/11/COLLADASchema"}
ROBOT = "j2s6s200"
#: Links kept as PyBullet links (others, joined by fixed joints, are merged into their parent).
KEPT_LINKS = (
    "base",
    f"{ROBOT}_link_base",
    *(f"{ROBOT}_link_{i}" for i in range(1, 7)),
    f"{ROBOT}_end_effector",
)
#: Source links merged into one hull group each: the proximal and distal phalanx of a finger.
MERGE_GROUPS = {
    f"{ROBOT}_link_finger_tip_1": f"{ROBOT}_link_finger_1",
    f"{ROBOT}_link_finger_tip_2": f"{ROBOT}_link_finger_2",
}
#: Grasp point in the j2s6s200_link_6 frame [m]: on the hand axis, 2 cm behind the source's
#: j2s6s200_end_effector (0, 0, -0.16, fingertip level), i.e. the middle of the distal finger
#: pads (z in [-0.162, -0.124]) in the (open) finger configuration of the source.
GRASP_POINT_IN_LINK6 = (0.0, 0.0, -0.14)
#: Grasp frame axes in link 6: x = x6, y = -y6 (finger axis), z = -z6 (approach): rpy (pi, 0, 0).
GRASP_RPY_IN_LINK6 = (np.pi, 0.0, 0.0)


def default_source() -> Path:
    """Path of kinova_description inside the installed example-robot-data wheel."""
    purelib = Path(sysconfig.get_paths()["purelib"])
    return purelib / "cmeel.prefix/share/example-robot-data/robots/kinova_description"


# ----------------------------------------------------------------------------- geometry
def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """(3, 3) rotation of URDF roll-pitch-yaw [rad]: Rz(y) @ Ry(p) @ Rx(r)."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw [rad] of a (3, 3) rotation (inverse of ``rpy_matrix``)."""
    pitch = float(np.arcsin(-np.clip(rot[2, 0], -1.0, 1.0)))
    if abs(rot[2, 0]) < 1.0 - 1e-12:
        roll = float(np.arctan2(rot[2, 1], rot[2, 2]))
        yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = float(np.arctan2(-rot[0, 1], rot[1, 1]))
    return roll, pitch, yaw


def transform(xyz, rpy) -> np.ndarray:
    """(4, 4) homogeneous transform of a URDF origin."""
    out = np.eye(4)
    out[:3, :3] = rpy_matrix(*rpy)
    out[:3, 3] = xyz
    return out


def apply(tf: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) transform to (n, 3) points."""
    return points @ tf[:3, :3].T + tf[:3, 3]


def load_collada(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) [m] and triangles (m, 3) int of all triangle meshes in a .dae file."""
    root = ET.parse(path).getroot()
    unit = root.find("c:asset/c:unit", COLLADA_NS)
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    # Node transforms of the visual scene, by geometry id (identity if absent).
    node_tf: dict[str, np.ndarray] = {}
    for node in root.iter(f"{{{COLLADA_NS['c']}}}node"):
        mat = node.find("c:matrix", COLLADA_NS)
        tf = np.eye(4) if mat is None else np.array(mat.text.split(), float).reshape(4, 4)
        for inst in node.findall("c:instance_geometry", COLLADA_NS):
            node_tf[inst.get("url").lstrip("#")] = tf
    verts_all, tris_all, offset = [], [], 0
    for geom in root.findall(".//c:library_geometries/c:geometry", COLLADA_NS):
        mesh = geom.find("c:mesh", COLLADA_NS)
        src_id = mesh.find('c:vertices/c:input[@semantic="POSITION"]', COLLADA_NS).get("source")[1:]
        arr = mesh.find(f'c:source[@id="{src_id}"]/c:float_array', COLLADA_NS)
        verts = np.array(arr.text.split(), float).reshape(-1, 3)
        verts = apply(node_tf.get(geom.get("id"), np.eye(4)), verts) * scale
        for prim in mesh:
            tag = prim.tag.split("}")[1]
            if tag in ("polylist", "polygons", "lines", "linestrips", "trifans", "tristrips"):
                raise ValueError(f"{path.name}: expected <triangles>, got <{tag}>")
            if tag != "triangles":
                continue
            inputs = prim.findall("c:input", COLLADA_NS)
            stride = 1 + max(int(i.get("offset", "0")) for i in inputs)
            voff = next(int(i.get("offset", "0")) for i in inputs if i.get("semantic") == "VERTEX")
            idx = np.array(prim.find("c:p", COLLADA_NS).text.split(), int)
            tris_all.append(idx.reshape(-1, stride)[:, voff].reshape(-1, 3) + offset)
        verts_all.append(verts)
        offset += len(verts)
    return np.concatenate(verts_all), np.concatenate(tris_all)


def split_mesh(
    verts: np.ndarray, tris: np.ndarray, axis: int, cut: float
) -> tuple[np.ndarray, np.ndarray]:
    """Point sets (n, 3) of the two sides of a plane ``x[axis] = cut``, with edge crossings."""
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    a, b = verts[edges[:, 0]], verts[edges[:, 1]]
    da, db = a[:, axis] - cut, b[:, axis] - cut
    crossing = (da * db) < 0
    t = (da[crossing] / (da[crossing] - db[crossing]))[:, None]
    cuts = a[crossing] + t * (b[crossing] - a[crossing])
    low = np.concatenate([verts[verts[:, axis] <= cut], cuts])
    high = np.concatenate([verts[verts[:, axis] >= cut], cuts])
    return low, high


def hull_volume(points: np.ndarray) -> float:
    """Volume [m^3] of the convex hull of (n, 3) points (0 if degenerate)."""
    if len(points) < 4:
        return 0.0
    try:
        return float(ConvexHull(points).volume)
    except Exception:
        return 0.0


@dataclass
class Piece:
    """A mesh piece: its vertices (n, 3) and triangles (m, 3) (triangles may be empty)."""

    verts: np.ndarray
    tris: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), int))


def best_split(piece: Piece, min_gain: float) -> tuple[Piece, Piece] | None:
    """The axis-aligned cut of ``piece`` that most reduces total hull volume, if >= min_gain."""
    full = hull_volume(piece.verts)
    lo, hi = piece.verts.min(0), piece.verts.max(0)
    best = None
    for axis in range(3):
        for frac in np.linspace(0.15, 0.85, 15):
            cut = lo[axis] + frac * (hi[axis] - lo[axis])
            low, high = split_mesh(piece.verts, piece.tris, axis, cut)
            if len(low) < 4 or len(high) < 4:
                continue
            vol = hull_volume(low) + hull_volume(high)
            if best is None or vol < best[0]:
                best = (vol, axis, cut, low, high)
    if best is None or best[0] > (1.0 - min_gain) * full:
        return None
    vol, axis, cut, low, high = best
    # Re-attach triangles wholly on one side so a second cut can still add crossings.
    side = piece.verts[:, axis][piece.tris]
    low_tris = piece.tris[(side <= cut).all(1)]
    high_tris = piece.tris[(side >= cut).all(1)]

    def sub(points: np.ndarray, tris: np.ndarray) -> Piece:
        used = np.unique(tris)
        remap = -np.ones(len(piece.verts), int)
        remap[used] = np.arange(len(used))
        return Piece(np.concatenate([piece.verts[used], points]), remap[tris])

    print(
        f"    split axis {'xyz'[axis]} at {cut:+.4f}: "
        f"hull volume {full * 1e6:.0f} -> {vol * 1e6:.0f} cm^3"
    )
    return sub(low, low_tris), sub(high, high_tris)


def simplify_hull(points: np.ndarray, max_vertices: int) -> tuple[np.ndarray, float]:
    """Greedy inner simplification of the hull of (n, 3) points to <= max_vertices vertices.

    Returns the kept vertices (k, 3) and the error [m]: the largest distance of an exact hull
    vertex outside the simplified hull's facet planes.
    """
    exact = points[ConvexHull(points).vertices]
    dirs = [np.eye(3)[i] * s for i in range(3) for s in (1, -1)]
    dirs += [np.array([sx, sy, sz]) for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)]
    chosen: list[int] = []
    for d in dirs:
        i = int(np.argmax(exact @ d))
        if i not in chosen:
            chosen.append(i)
    while True:
        hull = ConvexHull(exact[chosen])
        dist = (exact @ hull.equations[:, :3].T + hull.equations[:, 3]).max(1)
        worst = int(np.argmax(dist))
        if dist[worst] <= 1e-6 or len(chosen) >= max_vertices:
            kept = exact[chosen][hull.vertices]
            return kept, float(max(dist[worst], 0.0))
        chosen.append(worst)


def write_obj(path: Path, verts: np.ndarray, header: str) -> None:
    """Write the convex hull of (k, 3) vertices as a Wavefront .obj with outward triangles."""
    verts = np.round(verts, 6)
    hull = ConvexHull(verts)
    centre = verts.mean(0)
    lines = [f"# {header}", f"# {len(verts)} vertices, {len(hull.simplices)} faces, units m"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    for tri in hull.simplices:
        a, b, c = verts[tri]
        if np.dot(np.cross(b - a, c - a), a - centre) < 0:
            tri = tri[[0, 2, 1]]
        lines.append("f " + " ".join(str(int(i) + 1) for i in tri))
    path.write_text("\n".join(lines) + "\n")


# ----------------------------------------------------------------------------- URDF
def fmt(values) -> str:
    """Space-separated compact floats for URDF attributes."""
    return " ".join(f"{float(v):.12g}" for v in values)


@dataclass
class Inertial:
    """Mass [kg], centre of mass (3,) and inertia (3, 3) about the COM, in a link frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @staticmethod
    def parse(elem: ET.Element | None) -> Inertial:
        if elem is None:
            return Inertial(0.0, np.zeros(3), np.zeros((3, 3)))
        mass = float(elem.find("mass").get("value"))
        origin = elem.find("origin")
        xyz = np.array(
            (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split(), float
        )
        rpy = np.array(
            (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split(), float
        )
        i = {k: float(v) for k, v in elem.find("inertia").attrib.items()}
        mat = np.array(
            [
                [i["ixx"], i["ixy"], i["ixz"]],
                [i["ixy"], i["iyy"], i["iyz"]],
                [i["ixz"], i["iyz"], i["izz"]],
            ]
        )
        rot = rpy_matrix(*rpy)
        return Inertial(mass, xyz, rot @ mat @ rot.T)

    def moved(self, tf: np.ndarray) -> Inertial:
        """The same body expressed in a parent frame, ``tf`` = parent_T_link (4, 4)."""
        rot = tf[:3, :3]
        return Inertial(self.mass, apply(tf, self.com[None])[0], rot @ self.inertia @ rot.T)

    def __add__(self, other: Inertial) -> Inertial:
        mass = self.mass + other.mass
        if mass == 0.0:
            return Inertial(0.0, np.zeros(3), np.zeros((3, 3)))
        com = (self.mass * self.com + other.mass * other.com) / mass

        def shifted(b: Inertial) -> np.ndarray:
            d = b.com - com
            return b.inertia + b.mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

        return Inertial(mass, com, shifted(self) + shifted(other))

    def xml(self, indent: str) -> str:
        i = self.inertia
        return (
            f"{indent}<inertial>\n"
            f'{indent}  <mass value="{self.mass:.12g}"/>\n'
            f'{indent}  <origin xyz="{fmt(self.com)}" rpy="0 0 0"/>\n'
            f'{indent}  <inertia ixx="{i[0, 0]:.12g}" ixy="{i[0, 1]:.12g}" ixz="{i[0, 2]:.12g}" '
            f'iyy="{i[1, 1]:.12g}" iyz="{i[1, 2]:.12g}" izz="{i[2, 2]:.12g}"/>\n'
            f"{indent}</inertial>\n"
        )


def origin_tf(elem: ET.Element | None) -> np.ndarray:
    """(4, 4) transform of an <origin> element (identity if absent)."""
    if elem is None:
        return np.eye(4)
    return transform(
        np.array(elem.get("xyz", "0 0 0").split(), float),
        np.array(elem.get("rpy", "0 0 0").split(), float),
    )


def convert(src: Path, out: Path, max_vertices: int, split_gain: float) -> None:
    """Write the light description of ``src`` (kinova_description dir) into ``out``."""
    urdf = ET.parse(src / "robots" / "kinova.urdf").getroot()
    links = {link.get("name"): link for link in urdf.findall("link")}
    joints = urdf.findall("joint")
    parent_of = {j.find("child").get("link"): j for j in joints}

    # Each source link -> (kept link it is merged into, kept_T_link).
    owner: dict[str, tuple[str, np.ndarray]] = {}

    def resolve(name: str) -> tuple[str, np.ndarray]:
        if name in KEPT_LINKS:
            return name, np.eye(4)
        if name not in owner:
            joint = parent_of[name]
            if joint.get("type") != "fixed":
                raise ValueError(
                    f"{name}: expected a fixed joint to merge, got {joint.get('type')}"
                )
            kept, tf = resolve(joint.find("parent").get("link"))
            owner[name] = (kept, tf @ origin_tf(joint.find("origin")))
        return owner[name]

    (out / "meshes").mkdir(parents=True, exist_ok=True)
    for old in (out / "meshes").glob("*.obj"):
        old.unlink()

    collisions: dict[str, list[str]] = {name: [] for name in KEPT_LINKS}
    inertials: dict[str, Inertial] = {
        name: Inertial.parse(links[name].find("inertial")) for name in KEPT_LINKS
    }
    groups: dict[tuple[str, str], list[Piece]] = {}
    for name, link in links.items():
        kept, tf = resolve(name)
        if name not in KEPT_LINKS:
            inertials[kept] = inertials[kept] + Inertial.parse(link.find("inertial")).moved(tf)
        for col in link.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is None:
                raise ValueError(f"{name}: expected a mesh collision geometry")
            verts, tris = load_collada(src / "meshes" / Path(mesh.get("filename")).name)
            verts = apply(tf @ origin_tf(col.find("origin")), verts)
            group = MERGE_GROUPS.get(name, name)
            groups.setdefault((kept, group), []).append(Piece(verts, tris))

    total_bytes = 0
    for (kept, group), pieces in groups.items():
        merged = Piece(
            np.concatenate([p.verts for p in pieces]),
            np.concatenate(
                [p.tris + sum(len(q.verts) for q in pieces[:k]) for k, p in enumerate(pieces)]
            ),
        )
        print(f"{group} -> {kept}: {len(merged.verts)} vertices")
        parts = [merged]
        for _ in range(2):  # at most two cuts (<= 4 pieces)
            nxt: list[Piece] = []
            for part in parts:
                split = best_split(part, split_gain)
                nxt.extend(split if split is not None else [part])
            if len(nxt) == len(parts):
                break
            parts = nxt
        short = group.replace(f"{ROBOT}_", "")
        for k, part in enumerate(parts):
            kept_verts, err = simplify_hull(part.verts, max_vertices)
            fname = f"{short}_{k}.obj"
            write_obj(
                out / "meshes" / fname,
                kept_verts,
                f"convex hull piece {k} of {group} in the {kept} frame",
            )
            total_bytes += (out / "meshes" / fname).stat().st_size
            print(
                f"    {fname}: {len(kept_verts)} vertices, simplification error {err * 1e3:.2f} mm"
            )
            collisions[kept].append(fname)

    # Write the URDF.
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- Kinova JACO2 6-DOF spherical wrist, 2 fingers (j2s6s200), "
        "light PyBullet description.",
        "     Generated by scripts/convert_jaco_description.py from example-robot-data's",
        "     kinova_description (BSD, Kinova Robotics, from Kinovarobotics/kinova-ros); "
        "see LICENSE",
        "     and README.md. Collision geometry: simplified convex hulls; no visuals; the fixed",
        "     finger links are merged into j2s6s200_link_6; j2s6s200_grasp_point added. -->",
        f'<robot name="{ROBOT}">',
    ]
    for name in KEPT_LINKS:
        lines.append(f'  <link name="{name}">')
        lines.append(inertials[name].xml("    ").rstrip("\n"))
        for fname in collisions[name]:
            lines.append(
                f'    <collision><geometry><mesh filename="meshes/{fname}"/></geometry></collision>'
            )
        lines.append("  </link>")
    for joint in joints:
        child = joint.find("child").get("link")
        if child not in KEPT_LINKS:
            continue
        origin = joint.find("origin")
        lines.append(f'  <joint name="{joint.get("name")}" type="{joint.get("type")}">')
        lines.append(f'    <parent link="{joint.find("parent").get("link")}"/>')
        lines.append(f'    <child link="{child}"/>')
        lines.append(
            f'    <origin xyz="{origin.get("xyz", "0 0 0")}" rpy="{origin.get("rpy", "0 0 0")}"/>'
        )
        if joint.get("type") != "fixed":
            axis, limit, dyn = joint.find("axis"), joint.find("limit"), joint.find("dynamics")
            lines.append(f'    <axis xyz="{axis.get("xyz")}"/>')
            lines.append(
                f'    <limit effort="{limit.get("effort")}" lower="{limit.get("lower")}" '
                f'upper="{limit.get("upper")}" velocity="{limit.get("velocity")}"/>'
            )
            if dyn is not None:
                lines.append(
                    f'    <dynamics damping="{dyn.get("damping", "0")}" '
                    f'friction="{dyn.get("friction", "0")}"/>'
                )
        lines.append("  </joint>")
    grasp = f"{ROBOT}_grasp_point"
    lines += [
        f'  <link name="{grasp}">',
        Inertial(0.0, np.zeros(3), np.zeros((3, 3))).xml("    ").rstrip("\n"),
        "  </link>",
        "  <!-- Grasp point between the fingers: z = approach direction, y = finger axis. -->",
        f'  <joint name="{ROBOT}_joint_grasp_point" type="fixed">',
        f'    <parent link="{ROBOT}_link_6"/>',
        f'    <child link="{grasp}"/>',
        f'    <origin xyz="{fmt(GRASP_POINT_IN_LINK6)}" rpy="{fmt(GRASP_RPY_IN_LINK6)}"/>',
        "  </joint>",
        "</robot>",
    ]
    (out / f"{ROBOT}.urdf").write_text("\n".join(lines) + "\n")
    total_bytes += (out / f"{ROBOT}.urdf").stat().st_size
    print(f"wrote {out / (ROBOT + '.urdf')}; urdf + meshes {total_bytes / 1024:.1f} KiB")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--src", type=Path, default=default_source(), help="kinova_description directory"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(__file__).resolve().parents[1] / "sa_qd_worker" / "assets" / ROBOT,
    )
    parser.add_argument("--max-vertices", type=int, default=48, help="vertices per hull piece")
    parser.add_argument(
        "--split-gain", type=float, default=0.2, help="min relative hull-volume gain of a cut"
    )
    args = parser.parse_args(argv)
    if not (args.src / "robots" / "kinova.urdf").is_file():
        parser.error(f"--src: expected {args.src}/robots/kinova.urdf to exist")
    convert(args.src, args.out, args.max_vertices, args.split_gain)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
