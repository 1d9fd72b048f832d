"""A joint's rotation read back as its DOF angles.

Every DOF axis of the swimmer is a signed frame axis (see sim.body), and a
joint's rotation is the product of its DOFs' rotations in order,
R = R(a0, q0) R(a1, q1) R(a2, q2) (intrinsic).  Reading R back is a
Tait-Bryan decomposition; it has two solutions (and a whole family at 90
degrees of the middle DOF), so along a clip each frame takes the solution
nearest the previous frame's, and the first frame the one inside the joint's
limits.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from sim.body import Joint

AXIS_LETTER = "XYZ"


def signed_axes(joint: Joint) -> tuple[list[int], list[float]]:
    """The frame axis index and sign of each of the joint's DOFs."""
    index, sign = [], []
    for dof in joint.dofs:
        i = int(np.argmax(np.abs(dof.axis)))
        if abs(abs(dof.axis[i]) - 1.0) > 1e-12:
            raise ValueError(f"{dof.name}: axis {dof.axis} is not a frame axis")
        index.append(i)
        sign.append(float(np.sign(dof.axis[i])))
    return index, sign


def _sequence(index: list[int]) -> str:
    """Three distinct axes, the joint's own first, as scipy's intrinsic sequence."""
    full = index + [i for i in range(3) if i not in index]
    return "".join(AXIS_LETTER[i] for i in full[:3])


def _nearest(angles: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The same angles shifted by whole turns to lie within pi of reference."""
    return reference + (angles - reference + math.pi) % (2.0 * math.pi) - math.pi


def joint_angles(rotations: Rotation, joint: Joint) -> np.ndarray:
    """(N, n) DOF angles in radians of N rotations of `joint`, continuous along N."""
    index, sign = signed_axes(joint)
    n = len(index)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: scipy still returns one valid solution
        phi = rotations.as_euler(_sequence(index))
    sign3 = np.array(sign + [1.0] * (3 - n))
    lower = np.radians([d.lower_deg for d in joint.dofs] + [-180.0] * (3 - n))
    upper = np.radians([d.upper_deg for d in joint.dofs] + [180.0] * (3 - n))
    middle = 0.5 * (lower + upper)
    out = np.zeros((len(phi), n))
    previous = None
    for k, p in enumerate(phi):
        other = np.array([p[0] + math.pi, math.pi - p[1], p[2] + math.pi])
        candidates = [c * sign3 for c in (p, other)]  # DOF angles, before choosing turns
        if previous is None:
            candidates = [_nearest(c, middle) for c in candidates]
            cost = [float(np.sum(np.maximum(lower - c, 0) + np.maximum(c - upper, 0))) + 1e-3 * float(np.abs(c[n:]).sum()) for c in candidates]
        else:
            candidates = [_nearest(c, previous) for c in candidates]
            cost = [float(np.sum((c - previous) ** 2)) for c in candidates]
        best = candidates[int(np.argmin(cost))]
        out[k] = best[:n]
        previous = best
    return out


def joint_angles_from_quats(quats_wxyz: np.ndarray, joint: Joint) -> np.ndarray:
    """joint_angles of MuJoCo quaternions (N, 4), w x y z."""
    q = np.asarray(quats_wxyz, dtype=float)
    return joint_angles(Rotation.from_quat(q[:, [1, 2, 3, 0]]), joint)
