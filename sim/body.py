"""The swimmer of Yang, Laszlo and Singh (2004): 16 boxes, 16 joints, 39 DOF.

Masses follow de Leva (1996) scaled to the paper's 89.57 kg; limb densities
follow Drillis (1968), head Harless (1860), and the trunk takes whatever volume
is left so that the whole body has the paper's density of 1.044 g/mL.

Frames: world z is up, the water surface is z = 0.  At rest the swimmer lies
prone heading +x, so every segment frame starts aligned with the world:
x toward the head (cranial), y to the swimmer's left, z toward the back
(dorsal).  Each body frame sits at the joint to its parent.  Every DOF is a
rotation about a fixed axis of its joint frame, named so that a positive value
is the same anatomical motion on the left and the right.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

REFERENCE = Path(__file__).resolve().parent / "data"

TOTAL_MASS_KG = 89.57
BODY_DENSITY_KG_PER_L = 1.044
HEIGHT_M = 1.80
DELEVA_HEIGHT_M = 1.741
DEFAULT_TORSO_BOOST_L = 3.0
MAX_TORSO_BOOST_L = 3.0


@dataclass(frozen=True)
class Dof:
    """One rotational degree of freedom of a joint, with human limits."""

    name: str
    joint: str
    axis: tuple[float, float, float]
    lower_deg: float
    upper_deg: float


@dataclass(frozen=True)
class Joint:
    """A joint between a segment and its parent; gains are per joint."""

    name: str
    kind: str  # "free", "ball" or "hinge" (an Euler set of hinges)
    segment: str
    dofs: tuple[Dof, ...]
    kp: float  # N m / rad
    kd: float  # N m s / rad, integrated implicitly as joint damping
    max_torque: float  # N m, clamp on the proportional torque


@dataclass(frozen=True)
class Segment:
    """A rigid box: its size, mass and where it hangs off its parent."""

    name: str
    parent: str | None
    joint_pos: tuple[float, float, float]  # joint position in the parent frame
    box_center: tuple[float, float, float]  # box centre in the segment frame
    half_size: tuple[float, float, float]  # box half extents along x, y, z
    mass: float
    hidden_faces: tuple[str, ...]  # faces inside the body: "+x", "-z", ...
    covered: tuple[tuple[str, float], ...] = ()  # (face, share of it hidden by a neighbour)

    @property
    def volume_l(self) -> float:
        return 8.0 * float(np.prod(self.half_size)) * 1000.0


def _deleva_male() -> dict[str, tuple[float, float]]:
    """Mass percent and length (m) of each de Leva male segment."""
    path = REFERENCE / "deleva1996_table4.csv"
    rows = csv.DictReader(line for line in path.open() if not line.startswith("#"))
    return {
        r["segment"]: (float(r["mass_pct"]), float(r["length_mm"]) / 1000.0)
        for r in rows
        if r["sex"] == "M"
    }


# Segment densities in kg/L: Drillis (1968) for the limbs, Harless (1860) for
# the head and neck.  The trunk's is solved for.
LIMB_DENSITY = {
    "upper_arm": 1.086,
    "forearm": 1.127,
    "hand": 1.148,
    "thigh": 1.089,
    "shank": 1.095,
    "foot": 1.107,
    "head": 1.0851,
}

# Our segment -> the de Leva row giving its mass and length.  The head row
# runs vertex to C7 so that it includes the neck; the hand runs to the
# fingertip since the whole hand is the paddle.
DELEVA_ROW = {
    "pelvis": "lower_trunk",
    "abdomen": "middle_trunk",
    "chest": "upper_trunk",
    "head": "head_alt",
    "upper_arm": "upper_arm",
    "forearm": "forearm",
    "hand": "hand_alt",
    "thigh": "thigh",
    "shank": "shank",
    "foot": "foot",
}

TRUNK_WIDTH_M = {"pelvis": 0.33, "abdomen": 0.30, "chest": 0.34}
HAND_THICKNESS_M = 0.025
FOOT_THICKNESS_M = 0.045
SHOULDER_Y_M = 0.185
HIP_Y_M = 0.085

SIDES = ("l", "r")


def _mirror_axis(axis: tuple[float, float, float]) -> tuple[float, float, float]:
    """Axis of the right side's DOF given the left's (reflection y -> -y)."""
    return (-axis[0], axis[1], -axis[2])


def _mirror_pos(pos: tuple[float, float, float]) -> tuple[float, float, float]:
    return (pos[0], -pos[1], pos[2])


# name, axis (left side), lower, upper (degrees).  Positive is flexion,
# abduction, internal rotation, pronation (from thumb-forward), lateral bend
# or twist to the left.
_SPINE = {
    "lumbar": (("flex", (0, 1, 0), -30, 50), ("bend", (0, 0, 1), -25, 25), ("twist", (1, 0, 0), -15, 15)),
    "thorax": (("flex", (0, 1, 0), -25, 40), ("bend", (0, 0, 1), -20, 20), ("twist", (1, 0, 0), -35, 35)),
    "neck": (("flex", (0, 1, 0), -60, 60), ("bend", (0, 0, 1), -40, 40), ("twist", (1, 0, 0), -70, 70)),
}
_LIMB = {
    "shoulder": (("flex", (0, -1, 0), -60, 180), ("abd", (0, 0, -1), -30, 180), ("rot", (-1, 0, 0), -90, 90)),
    "elbow": (("flex", (0, -1, 0), 0, 150), ("pron", (-1, 0, 0), -90, 90)),
    "wrist": (("flex", (0, 0, 1), -70, 80), ("dev", (0, 1, 0), -20, 30)),
    "hip": (("flex", (0, -1, 0), -20, 120), ("abd", (0, 0, -1), -30, 45), ("rot", (-1, 0, 0), -45, 45)),
    "knee": (("flex", (0, 1, 0), 0, 140),),
    "ankle": (("flex", (0, 1, 0), -20, 85),),
}
# kp (N m/rad), kd (N m s/rad), max proportional torque (N m)
_GAINS = {
    "lumbar": (600.0, 30.0, 300.0),
    "thorax": (500.0, 25.0, 250.0),
    "neck": (80.0, 3.0, 60.0),
    "shoulder": (300.0, 6.0, 180.0),
    "elbow": (100.0, 2.0, 100.0),
    "wrist": (15.0, 0.3, 25.0),
    "hip": (600.0, 12.0, 300.0),
    "knee": (300.0, 3.0, 250.0),
    "ankle": (80.0, 1.5, 100.0),
}
# joint -> segment it moves, parent segment
_LIMB_CHAIN = {
    "shoulder": ("upper_arm", "chest"),
    "elbow": ("forearm", "upper_arm"),
    "wrist": ("hand", "forearm"),
    "hip": ("thigh", "pelvis"),
    "knee": ("shank", "thigh"),
    "ankle": ("foot", "shank"),
}
_SPINE_CHAIN = {"lumbar": ("abdomen", "pelvis"), "thorax": ("chest", "abdomen"), "neck": ("head", "chest")}


def _build_segments() -> list[Segment]:
    deleva = _deleva_male()
    scale = HEIGHT_M / DELEVA_HEIGHT_M
    mass = {n: deleva[row][0] / 100.0 * TOTAL_MASS_KG for n, row in DELEVA_ROW.items()}
    length = {n: deleva[row][1] * scale for n, row in DELEVA_ROW.items()}
    pct = sum(deleva[DELEVA_ROW[n]][0] for n in ("pelvis", "abdomen", "chest", "head"))
    pct += 2 * sum(deleva[DELEVA_ROW[n]][0] for n in ("upper_arm", "forearm", "hand", "thigh", "shank", "foot"))
    assert abs(pct - 100.0) < 1e-6, "de Leva mass fractions must sum to 100%"

    volume = {n: mass[n] / LIMB_DENSITY[n] for n in LIMB_DENSITY}  # litres
    limbs = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")
    body_volume = TOTAL_MASS_KG / BODY_DENSITY_KG_PER_L
    trunk_volume = body_volume - volume["head"] - 2 * sum(volume[n] for n in limbs)
    trunk_mass = sum(mass[n] for n in TRUNK_WIDTH_M)
    for n in TRUNK_WIDTH_M:  # one trunk density, shared by its three boxes
        volume[n] = mass[n] * trunk_volume / trunk_mass

    def half(n: str, along: float, width: float | None = None, thick: float | None = None):
        """Half sizes of a box of the segment's volume and length."""
        area = volume[n] / 1000.0 / along
        if width is None and thick is None:
            width = thick = np.sqrt(area)
        elif width is None:
            width = area / thick
        else:
            thick = area / width
        return float(along / 2), float(width / 2), float(thick / 2)

    segs: list[Segment] = []
    Lp, La, Lc, Lh = (length[n] for n in ("pelvis", "abdomen", "chest", "head"))
    segs.append(Segment("pelvis", None, (0, 0, 0), (0, 0, 0), half("pelvis", Lp, TRUNK_WIDTH_M["pelvis"]), mass["pelvis"], ("+x",)))
    segs.append(Segment("abdomen", "pelvis", (Lp / 2, 0, 0), (La / 2, 0, 0), half("abdomen", La, TRUNK_WIDTH_M["abdomen"]), mass["abdomen"], ("+x", "-x")))
    head_half = half("head", Lh)
    chest_half = half("chest", Lc, TRUNK_WIDTH_M["chest"])
    neck_share = head_half[1] * head_half[2] / (chest_half[1] * chest_half[2])
    segs.append(Segment("chest", "abdomen", (La, 0, 0), (Lc / 2, 0, 0), chest_half, mass["chest"], ("-x",), covered=(("+x", neck_share),)))
    segs.append(Segment("head", "chest", (Lc, 0, 0), (Lh / 2, 0, 0), head_half, mass["head"], ("-x",)))
    for side in SIDES:
        y = 1.0 if side == "l" else -1.0
        Lu, Lf, Lw = length["upper_arm"], length["forearm"], length["hand"]
        Lt, Ls, Lk = length["thigh"], length["shank"], length["foot"]
        hx, hw, ht = half("hand", Lw, thick=HAND_THICKNESS_M)
        hand_half = (hx, ht, hw)  # palm faces the thigh (thumb forward) at rest
        fx, fy, fz = half("foot", Lk, thick=FOOT_THICKNESS_M)
        foot_half = (fz, fy, fx)  # thin along x, long along -z (toes ventral)
        heel = 0.05
        segs += [
            Segment(f"upper_arm_{side}", "chest", (Lc - 0.03, y * SHOULDER_Y_M, 0), (-Lu / 2, 0, 0), half("upper_arm", Lu), mass["upper_arm"], ("+x", "-x")),
            Segment(f"forearm_{side}", f"upper_arm_{side}", (-Lu, 0, 0), (-Lf / 2, 0, 0), half("forearm", Lf), mass["forearm"], ("+x", "-x")),
            Segment(f"hand_{side}", f"forearm_{side}", (-Lf, 0, 0), (-Lw / 2, 0, 0), hand_half, mass["hand"], ("+x",)),
            Segment(f"thigh_{side}", "pelvis", (-Lp / 2, y * HIP_Y_M, 0), (-Lt / 2, 0, 0), half("thigh", Lt), mass["thigh"], ("+x", "-x")),
            Segment(f"shank_{side}", f"thigh_{side}", (-Lt, 0, 0), (-Ls / 2, 0, 0), half("shank", Ls), mass["shank"], ("+x",)),
            Segment(f"foot_{side}", f"shank_{side}", (-Ls, 0, 0), (-foot_half[0], 0, heel - foot_half[2]), foot_half, mass["foot"], ()),
        ]
    return segs


def _build_joints() -> list[Joint]:
    joints = [Joint("root", "free", "pelvis", (), 0.0, 0.0, 0.0)]

    def make(name: str, kind: str, segment: str, table, axis_map) -> Joint:
        dofs = tuple(Dof(f"{name}_{d}", name, tuple(float(a) for a in axis_map(ax)), lo, hi) for d, ax, lo, hi in table)
        kp, kd, tmax = _GAINS[name.split("_")[0]]
        return Joint(name, kind, segment, dofs, kp, kd, tmax)

    for name, table in _SPINE.items():
        joints.append(make(name, "ball", _SPINE_CHAIN[name][0], table, lambda a: a))
    for side in SIDES:
        mirror = (lambda a: a) if side == "l" else _mirror_axis
        for name, table in _LIMB.items():
            kind = "ball" if len(table) == 3 else "hinge"
            joints.append(make(f"{name}_{side}", kind, f"{_LIMB_CHAIN[name][0]}_{side}", table, mirror))
    return joints


SEGMENTS: tuple[Segment, ...] = tuple(_build_segments())
JOINTS: tuple[Joint, ...] = tuple(_build_joints())
DOFS: tuple[Dof, ...] = tuple(d for j in JOINTS for d in j.dofs)
DOF_NAMES: tuple[str, ...] = tuple(d.name for d in DOFS)
SEGMENT_NAMES: tuple[str, ...] = tuple(s.name for s in SEGMENTS)
JOINT_OF_SEGMENT: dict[str, Joint] = {j.segment: j for j in JOINTS}
HEAD = "head"
PELVIS = "pelvis"
CHEST = "chest"
# The RGBA colours the swimmer is drawn in (the model's boxes, exported meshes), and the one each segment wears.
COLOURS: dict[str, tuple[float, float, float, float]] = {"skin": (0.93, 0.72, 0.58, 1.0), "swimsuit": (0.15, 0.15, 0.2, 1.0)}
COLOUR_OF_SEGMENT: dict[str, str] = {s.name: "swimsuit" if s.name == PELVIS else "skin" for s in SEGMENTS}


def body_volume_l(torso_boost_l: float = 0.0) -> float:
    """Volume of the whole swimmer, with lung air added to the chest."""
    return sum(s.volume_l for s in SEGMENTS) + torso_boost_l


def build_spec(timestep: float = 0.002) -> mujoco.MjSpec:
    """The swimmer as an MjSpec: boxes, joints, no contacts, no MuJoCo fluid."""
    spec = mujoco.MjSpec()
    spec.modelname = "swimbench_swimmer"
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.option.density = 0.0
    spec.option.viscosity = 0.0
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1080
    spec.visual.quality.offsamples = 0  # no multisampling: software rendering stays above 30 fps
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.worldbody.add_light(pos=[0, 0, 6], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.5, 0.5, 0.5], castshadow=False)
    bodies = {None: spec.worldbody}
    for seg in SEGMENTS:
        body = bodies[seg.parent].add_body(name=seg.name, pos=list(seg.joint_pos))
        bodies[seg.name] = body
        joint = JOINT_OF_SEGMENT[seg.name]
        if joint.kind == "free":
            body.add_freejoint(name="root")
        elif joint.kind == "ball":
            body.add_joint(name=joint.name, type=mujoco.mjtJoint.mjJNT_BALL, damping=joint.kd, armature=0.002)
        else:
            for dof in joint.dofs:
                body.add_joint(
                    name=dof.name,
                    type=mujoco.mjtJoint.mjJNT_HINGE,
                    axis=list(dof.axis),
                    damping=joint.kd,
                    armature=0.002,
                    limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                    range=[dof.lower_deg, dof.upper_deg],  # MjSpec angles are degrees
                )
        body.add_geom(
            name=seg.name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(seg.half_size),
            pos=list(seg.box_center),
            mass=seg.mass,
            rgba=list(COLOURS[COLOUR_OF_SEGMENT[seg.name]]),
        )
    return spec


@dataclass(frozen=True)
class BodyModel:
    """The compiled swimmer and the index tables the kernels need."""

    model: mujoco.MjModel

    @classmethod
    def build(cls, timestep: float = 0.002) -> "BodyModel":
        return cls(build_spec(timestep).compile())

    @cached_property
    def body_ids(self) -> np.ndarray:
        """MuJoCo body id of each segment, in SEGMENTS order."""
        return np.array([self.model.body(s.name).id for s in SEGMENTS], dtype=np.int64)

    @cached_property
    def geom_ids(self) -> np.ndarray:
        """MuJoCo geom id of each segment's box, in SEGMENTS order."""
        return np.array([self.model.geom(s.name).id for s in SEGMENTS], dtype=np.int64)

