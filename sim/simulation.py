"""Physics + fluid + control, stepped inside one compiled loop.

The loop calls MuJoCo's C API (mj_step1 / mj_step2) through ctypes from a
numba kernel, so no Python runs between physics steps: kinematics at the new
state, then our fluid and PD forces, then integration.  The kernels hold no
GIL, which lets a batch of swimmers run on threads, one per core.
"""

from __future__ import annotations

import ctypes
import math
import os
import time
from dataclasses import dataclass, field

import mujoco
import numba
import numpy as np

from . import control, fluid
from .body import DOFS, SEGMENTS, BodyModel
from .errors import SwimbenchError
from .stroke import Stroke

_LIB = ctypes.CDLL(os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))
_mj_step1 = _LIB.mj_step1
_mj_step2 = _LIB.mj_step2
for _f in (_mj_step1, _mj_step2):
    _f.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    _f.restype = None

MAX_LINEAR_SPEED = 30.0  # m/s: faster than this is a blown-up simulation
MAX_ANGULAR_SPEED = 300.0  # rad/s
OK = -1


# Not cached: numba cannot cache a function that calls ctypes pointers.
@numba.njit(nogil=True)
def _advance(
    mptr, dptr, nsteps, dt, t0, period, weights, tow_speed,
    qpos, qvel, qfrc, xfrc, xpos, xmat, xipos, cvel, subtree_com, geom_xpos,
    tracks, pd, fl, sub_frac, q_des,
    seg_geom, record_every, step_index, rec, rec_cursor,
):  # fmt: skip
    """Run nsteps closed-loop steps; return OK or the index of the step that diverged."""
    nkeys, kphase, kvalue, ktan, kinterp, kcyclic = tracks
    kind, qadr, vadr, first, kp, tmax, axis, lower, upper = pd
    seg_body, face_seg, face_c, face_n, face_f, face_a, ell_c, ell_s, vol, cl, cd, tstep, params, prims = fl
    rec_t, rec_qpos, rec_qvel, rec_geom, rec_root, rec_frc = rec
    for k in range(nsteps):
        if tow_speed >= 0.0:
            qvel[0] = tow_speed
        _mj_step1(mptr, dptr)
        now = t0 + k * dt
        control.desired_pose(nkeys, kphase, kvalue, ktan, kinterp, kcyclic, weights, now / period, lower, upper, q_des)
        fluid.fluid_forces(
            xpos, xmat, xipos, cvel, subtree_com, seg_body, face_seg, face_c, face_n, face_f, face_a,
            ell_c, ell_s, vol, cl, cd, tstep, params, prims, xfrc, sub_frac,
        )  # fmt: skip
        control.pd_torques(qpos, q_des, kind, qadr, vadr, first, kp, tmax, axis, qfrc)
        _mj_step2(mptr, dptr)
        for i in range(qvel.shape[0]):
            limit = MAX_LINEAR_SPEED if i < 3 else MAX_ANGULAR_SPEED
            if not (abs(qvel[i]) < limit):
                return k
        if (step_index + k + 1) % record_every == 0 and rec_cursor[0] < rec_t.shape[0]:
            r = rec_cursor[0]
            rec_t[r] = now + dt
            rec_qpos[r] = qpos
            rec_qvel[r] = qvel
            for s in range(seg_body.shape[0]):
                rec_geom[r, s] = geom_xpos[seg_geom[s]]
                rec_frc[r, s] = xfrc[seg_body[s]]
            rec_root[r] = xmat[seg_body[0]]
            rec_cursor[0] = r + 1
    return OK


@dataclass
class Record:
    """What happened, sampled every few steps: the time series behind metrics and plots."""

    time: np.ndarray  # (N,)
    qpos: np.ndarray  # (N, nq)
    qvel: np.ndarray  # (N, nv)
    segment_pos: np.ndarray  # (N, 16, 3) box centres
    root_mat: np.ndarray  # (N, 9) pelvis orientation, row-major
    segment_force: np.ndarray  # (N, 16, 6) fluid + buoyancy force, torque on each segment

    def save(self, path) -> None:
        np.savez_compressed(path, segments=np.array([s.name for s in SEGMENTS]), dofs=np.array([d.name for d in DOFS]), **self.__dict__)


@dataclass
class Divergence:
    step: int
    time: float
    body: str

    def message(self) -> str:
        return f"simulation diverged at step {self.step} (t = {self.time:.3f} s): body '{self.body}' ran away; try a smaller time step or gentler gains"


@dataclass
class Simulation:
    """One swimmer performing a stroke in a fluid.

    ``weights`` are the per-cycle perturbation weights in
    ``control.PERTURBATIONS`` order; writing ``fluid_params`` (see
    ``sim.fluid.P_*``) changes the water of a running simulation.
    """

    stroke: Stroke
    fluid: fluid.FluidParams = field(default_factory=fluid.FluidParams)
    torso_boost_l: float = 3.0
    timestep: float = 0.002
    record_every: int = 10

    def __post_init__(self) -> None:
        if not 0.0 <= self.torso_boost_l <= 3.0:
            raise SwimbenchError(f"torso boost must be between 0 and 3 L, got {self.torso_boost_l}")
        self.body = BodyModel.build(self.timestep)
        self.model = self.body.model
        self.data = mujoco.MjData(self.model)
        self.geometry = fluid.FluidGeometry.of(torso_boost_l=self.torso_boost_l)
        self.fluid_params = self.fluid.packed()
        self.primitives = self.fluid.packed_primitives()
        self.pd = control.PdTables.of(self.model)
        self.weights = np.zeros(len(control.PERTURBATIONS))
        self.q_des = np.zeros(len(DOFS))
        self.sub_frac = np.zeros(len(SEGMENTS))
        self.set_stroke(self.stroke)
        self.reset()

    def set_stroke(self, stroke: Stroke) -> None:
        """Use a (possibly edited) stroke from the next step on."""
        self.stroke = stroke
        self.tracks = control.pack_tracks([stroke.basic] + [stroke.perturbations[n] for n in control.PERTURBATIONS])

    def reset(self) -> None:
        """Back to rest at the stroke's starting pose, depth and pitch."""
        mujoco.mj_resetData(self.model, self.data)
        self.time = 0.0
        self.steps = 0
        self.divergence: Divergence | None = None
        init = self.stroke.initial
        pitch = math.radians(init["pitch_deg"])
        self.data.qpos[0:3] = (0.0, 0.0, -init["depth_m"])
        self.data.qpos[3:7] = (math.cos(pitch / 2), 0.0, -math.sin(pitch / 2), 0.0)
        self.pose_to_qpos(self.desired_pose(0.0), self.data.qpos)
        mujoco.mj_forward(self.model, self.data)
        self._records: list[Record] = []

    def desired_pose(self, time_s: float) -> np.ndarray:
        """Desired DOF angles (radians) at a stroke time, with the current weights."""
        t = self.tracks
        out = np.zeros(len(DOFS))
        control.desired_pose(t.nkeys, t.phase, t.value, t.tangent, t.interp, t.cyclic, self.weights, time_s / self.stroke.period_s, self.pd.lower, self.pd.upper, out)
        return out

    def pose_to_qpos(self, pose: np.ndarray, qpos: np.ndarray) -> None:
        """Write DOF angles into a qpos vector's joint part (the root is left)."""
        pd = self.pd
        for j in range(len(pd.kind)):
            a, d = pd.qpos_adr[j], pd.first_dof[j]
            if pd.kind[j] == control.JOINT_HINGE:
                qpos[a] = pose[d]
            else:
                qpos[a : a + 4] = control.ball_target(pd.axis, pose, d)

    def _kernel_args(self):
        d, g, pd, t = self.data, self.geometry, self.pd, self.tracks
        tracks = (t.nkeys, t.phase, t.value, t.tangent, t.interp, t.cyclic)
        pdt = (pd.kind, pd.qpos_adr, pd.dof_adr, pd.first_dof, pd.kp, pd.max_torque, pd.axis, pd.lower, pd.upper)
        fl = (
            self.body.body_ids, g.face_seg, g.face_center, g.face_normal, g.face_long, g.face_area,
            g.ellipsoid_center, g.ellipsoid_semi, g.volume,
            fluid.CL_TABLE, fluid.CD_TABLE, fluid.TABLE_STEP_RAD, self.fluid_params, self.primitives,
        )  # fmt: skip
        state = (d.qpos, d.qvel, d.qfrc_applied, d.xfrc_applied, d.xpos, d.xmat, d.xipos, d.cvel, d.subtree_com, d.geom_xpos)
        return state, tracks, pdt, fl

    def _new_record(self, n: int) -> Record:
        m = self.model
        return Record(
            time=np.zeros(n), qpos=np.zeros((n, m.nq)), qvel=np.zeros((n, m.nv)),
            segment_pos=np.zeros((n, len(SEGMENTS), 3)), root_mat=np.zeros((n, 9)),
            segment_force=np.zeros((n, len(SEGMENTS), 6)),
        )  # fmt: skip

    def advance(self, nsteps: int, tow_speed: float = -1.0) -> bool:
        """Step nsteps times, recording; False if the simulation diverged."""
        if self.divergence is not None:
            return False
        nrec = (self.steps + nsteps) // self.record_every - self.steps // self.record_every
        rec = self._new_record(nrec)
        cursor = np.zeros(1, dtype=np.int64)
        state, tracks, pdt, fl = self._kernel_args()
        rec_arrays = (rec.time, rec.qpos, rec.qvel, rec.segment_pos, rec.root_mat, rec.segment_force)
        result = _advance(
            self.model._address, self.data._address, nsteps, self.timestep, self.time, self.stroke.period_s,
            self.weights, tow_speed, *state, tracks, pdt, fl, self.sub_frac, self.q_des,
            self.body.geom_ids, self.record_every, self.steps, rec_arrays, cursor,
        )  # fmt: skip
        done = nsteps if result == OK else result + 1
        n = int(cursor[0])
        self._records.append(Record(*(a[:n] for a in rec_arrays)))
        self.steps += done
        self.time = self.steps * self.timestep
        if result != OK or self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            self.divergence = self._diagnose(self.steps)
            return False
        return True

    def _diagnose(self, step: int) -> Divergence:
        qvel = np.nan_to_num(np.abs(self.data.qvel), nan=np.inf)
        dof = int(np.argmax(qvel))
        body = self.model.body(self.model.dof_bodyid[dof]).name
        return Divergence(step, step * self.timestep, body)

    def run(self, seconds: float, chunk_s: float = 1.0, progress=None) -> "Record":
        """Simulate for `seconds`; stop early if it diverges."""
        if not seconds > 0:
            raise SwimbenchError(f"duration must be positive, got {seconds} s")
        total = int(round(seconds / self.timestep))
        chunk = max(1, int(round(chunk_s / self.timestep)))
        done = 0
        while done < total:
            n = min(chunk, total - done)
            if not self.advance(n):
                break
            done += n
            if progress is not None:
                progress(done / total)
        return self.record()

    def record(self) -> Record:
        """Everything recorded since the last reset, as one time series."""
        parts = self._records
        if len(parts) != 1:
            merged = Record(*(np.concatenate([getattr(p, f) for p in parts]) for f in Record.__dataclass_fields__))
            self._records = [merged]
        return self._records[0]

