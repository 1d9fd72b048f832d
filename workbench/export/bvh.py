"""BVH export: the swimmer's hierarchy with offsets and channels, then the motion.

Offsets are the joint positions in each parent segment's frame, in metres.
Every joint's rotation channels are its DOFs, in the swimmer's order, about
its own frame axes, so a channel value is a DOF angle in degrees (negated
where the DOF's axis points down a frame axis, e.g. a left shoulder's flexion
is about -y).  Channels compose in the order listed (R = R1 R2 R3), as BVH
readers do.  The root's channels carry the pelvis position and orientation in
a y-up world (heading +x becomes +Z), so the clip stands the right way up in
BVH tools.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sim.body import JOINTS, SEGMENTS

from .euler import AXIS_LETTER, signed_axes
from .motion import Z_UP_TO_Y_UP, Motion

ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_OF_SEGMENT = {j.segment: j for j in JOINTS}


def joint_channels(segment: str) -> tuple[list[str], list[float]]:
    """The BVH rotation channels of a segment's joint and the sign that turns each DOF angle into its value."""
    joint = JOINT_OF_SEGMENT[segment]
    index, sign = signed_axes(joint)
    return [f"{AXIS_LETTER[i]}rotation" for i in index], sign


def _fmt(values) -> str:
    return " ".join(f"{v:.6f}" for v in values)


def hierarchy_text() -> str:
    """The HIERARCHY section."""
    children: dict[str | None, list] = {}
    for seg in SEGMENTS:
        children.setdefault(seg.parent, []).append(seg)
    lines: list[str] = []

    def write(seg, depth: int) -> None:
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if seg.parent is None else 'JOINT'} {seg.name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {_fmt(seg.joint_pos if seg.parent else (0, 0, 0))}")
        channels = list(ROOT_CHANNELS) if seg.parent is None else joint_channels(seg.name)[0]
        lines.append(f"{pad}  CHANNELS {len(channels)} {' '.join(channels)}")
        for child in children.get(seg.name, []):
            write(child, depth + 1)
        if seg.name not in children:  # a leaf ends at the far end of its box
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {_fmt(2 * np.asarray(seg.box_center))}", f"{pad}  }}"])
        lines.append(f"{pad}}}")

    write(SEGMENTS[0], 0)
    return "HIERARCHY\n" + "\n".join(lines) + "\n"


def frame_rows(motion: Motion) -> np.ndarray:
    """The MOTION values, (frames, channels), in the hierarchy's channel order."""
    dof_first = {}
    first = 0
    for joint in JOINTS:
        dof_first[joint.segment] = first
        first += len(joint.dofs)
    root_pos = motion.qpos[:, 0:3] @ Z_UP_TO_Y_UP.T
    root_rot = Rotation.from_matrix(Z_UP_TO_Y_UP) * Rotation.from_quat(motion.qpos[:, [4, 5, 6, 3]])
    zxy = np.degrees(np.unwrap(root_rot.as_euler("ZXY"), axis=0))
    columns = [root_pos, zxy]
    for name in segment_order()[1:]:
        _, sign = joint_channels(name)
        start = dof_first[name]
        columns.append(np.degrees(motion.angles[:, start : start + len(sign)]) * np.array(sign))
    return np.hstack(columns)


def write_bvh(motion: Motion, path: str | Path) -> None:
    rows = frame_rows(motion)
    with open(path, "w", encoding="ascii", newline="\n") as f:
        f.write(hierarchy_text())
        f.write(f"MOTION\nFrames: {len(rows)}\nFrame Time: {1.0 / motion.fps:.9f}\n")
        for row in rows:
            f.write(_fmt(row) + "\n")


def segment_order() -> list[str]:
    """Segments in the order the hierarchy (and so each frame's channels) lists them."""
    out: list[str] = []

    def visit(name: str) -> None:
        out.append(name)
        for seg in SEGMENTS:
            if seg.parent == name:
                visit(seg.name)

    visit(SEGMENTS[0].name)
    return out

