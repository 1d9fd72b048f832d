"""Physics + fluid + control, stepped inside one compiled loop.

The loop calls MuJoCo's C API (mj_step1 / mj_step2, see sim.mujoco_c) from a
numba kernel, so no Python runs between physics steps: kinematics at the new
state, then our fluid and PD forces, then integration.  The kernels hold no
GIL, which lets a batch of swimmers run on threads, one per core.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numba
import numpy as np

from . import control, fluid, mujoco_c, steering
from .metrics import orientation_deg, run_metrics
from .body import DOFS, SEGMENTS, BodyModel
from .errors import NotCalibrated, SwimbenchError
from .stroke import PERTURBATIONS, POLICIES, Stroke
from .targets import Target

MAX_LINEAR_SPEED = 30.0  # m/s: faster than this is a blown-up simulation
MAX_ANGULAR_SPEED = 300.0  # rad/s
OK = -1


# The C functions come in as arguments: numba caches no function that holds
# ctypes pointers as globals.
@numba.njit(cache=True, nogil=True)
def _advance(
    step1, step2, mptr, dptr, nsteps, dt, t0, phase0, dphase, weights, tow_speed,
    qpos, qvel, qfrc, xfrc, xpos, xmat, xipos, cvel, subtree_com, geom_xpos, xaxis,
    tracks, pd, fl, steer, sub_frac, q_des, follow,
    seg_geom, record_every, step_index, rec, rec_cursor,
):  # fmt: skip
    """Run nsteps closed-loop steps; return OK or the index of the step that diverged.

    The stroke phase (in cycles) is phase0 + k * dphase at step k: the per-cycle
    layer sets dphase through the cycle's tempo.
    """
    nkeys, kphase, kvalue, ktan, kinterp, kcyclic = tracks
    kind, qadr, vadr, first, kp, tmax, axis, lower, upper = pd
    seg_body, face_seg, face_c, face_n, face_f, face_a, ell_c, ell_s, vol, cl, cd, tstep, params, prims = fl
    rules, target, target_vel, hand_body, pron_joint, pron_qpos, pron_dof, elbow_dof, palm = steer
    rec_t, rec_phase, rec_qpos, rec_qvel, rec_geom, rec_root, rec_frc = rec
    root = seg_body[0]
    hand_vel = np.zeros((2, 3))
    wanted = np.zeros(3)
    for k in range(nsteps):
        if tow_speed >= 0.0:
            qvel[0] = tow_speed
        step1(mptr, dptr)
        now = t0 + k * dt
        control.desired_pose(nkeys, kphase, kvalue, ktan, kinterp, kcyclic, weights, phase0 + k * dphase, lower, upper, q_des)
        fluid.fluid_forces(
            xpos, xmat, xipos, cvel, subtree_com, seg_body, face_seg, face_c, face_n, face_f, face_a,
            ell_c, ell_s, vol, cl, cd, tstep, params, prims, xfrc, sub_frac, follow,
        )  # fmt: skip
        if rules[0] > 0.0 or rules[2] > 0.0:
            behind = steering.wanted_force(cvel, xpos, subtree_com, root, target, target_vel, wanted)
            for h in range(2):
                fluid.relative_velocity(cvel, hand_body[h], subtree_com[root], xipos[hand_body[h]], params, prims, follow, hand_vel[h])
            steering.continuous_rules(q_des, qpos, xmat, xaxis, hand_vel, wanted, behind, rules, hand_body, pron_joint, pron_qpos, pron_dof, elbow_dof, palm, lower, upper)
        control.pd_torques(qpos, q_des, kind, qadr, vadr, first, kp, tmax, axis, qfrc)
        step2(mptr, dptr)
        for i in range(qvel.shape[0]):
            limit = MAX_LINEAR_SPEED if i < 3 else MAX_ANGULAR_SPEED
            if not (abs(qvel[i]) < limit):
                return k
        if (step_index + k + 1) % record_every == 0 and rec_cursor[0] < rec_t.shape[0]:
            r = rec_cursor[0]
            rec_t[r] = now + dt
            rec_phase[r] = phase0 + (k + 1) * dphase
            rec_qpos[r] = qpos
            rec_qvel[r] = qvel
            for s in range(seg_body.shape[0]):
                rec_geom[r, s] = geom_xpos[seg_geom[s]]
                rec_frc[r, s] = xfrc[seg_body[s]]
            rec_root[r] = xmat[root]
            rec_cursor[0] = r + 1
    return OK


@dataclass
class Record:
    """What happened, sampled every few steps: the time series behind metrics and plots."""

    time: np.ndarray  # (N,)
    phase: np.ndarray  # (N,) stroke phase in cycles: the cycle's index plus its phase
    qpos: np.ndarray  # (N, nq)
    qvel: np.ndarray  # (N, nv)
    segment_pos: np.ndarray  # (N, 16, 3) box centres
    root_mat: np.ndarray  # (N, 9) pelvis orientation, row-major
    segment_force: np.ndarray  # (N, 16, 6) fluid + buoyancy force, torque on each segment
    target: np.ndarray  # (N, 3) the target's position, NaN without one
    weights: np.ndarray  # (N, 6) per-cycle weights in force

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
    """One swimmer performing a stroke in a fluid, steered by the paper's layers.

    ``layers``: "basic" (the stroke alone), "cycle" (plus per-cycle weights
    toward the target) or "full" (plus the continuous rules in ``rules`` that
    the stroke enables).  ``fixed_weights`` overrides the per-cycle policy
    every cycle.  ``policy`` ("calibration", "model" or "fixed"; default the
    stroke's ``per_cycle.policy``) is how the per-cycle layer chooses them: a
    fixed policy uses the stroke's tuned weights every cycle, target or not.
    Writing ``fluid_params`` (see ``sim.fluid.P_*``) or moving an
    interactive target changes a running simulation.
    """

    stroke: Stroke
    fluid: fluid.FluidParams = field(default_factory=fluid.FluidParams)
    torso_boost_l: float = 3.0
    timestep: float = 0.002
    record_every: int = 10
    target: Target | None = None
    layers: str = "full"
    rules: tuple[str, ...] = steering.RULES
    fixed_weights: dict[str, float] | None = None
    policy_name: str | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.torso_boost_l <= 3.0:
            raise SwimbenchError(f"torso boost must be between 0 and 3 L, got {self.torso_boost_l}")
        if self.policy_name is not None and self.policy_name not in POLICIES:
            raise SwimbenchError(f"policy must be one of {', '.join(POLICIES)}, got '{self.policy_name}'")
        if self.layers not in steering.LAYERS:
            raise SwimbenchError(f"layers must be one of {', '.join(steering.LAYERS)}, got '{self.layers}'")
        self.body = BodyModel.build(self.timestep)
        self.model = self.body.model
        self.data = mujoco.MjData(self.model)
        self.geometry = fluid.FluidGeometry.of(torso_boost_l=self.torso_boost_l)
        self.fluid_params = self.fluid.packed()
        self.primitives = self.fluid.packed_primitives()
        self.pd = control.PdTables.of(self.model)
        self.hands = steering.HandTables.of(self.model)
        self.weights = np.zeros(len(PERTURBATIONS))
        self.q_des = np.zeros(len(DOFS))
        self.sub_frac = np.zeros(len(SEGMENTS))
        self.follow = np.zeros(3)
        self.target_pos = np.zeros(3)
        self.target_vel = np.zeros(3)
        self.steps = 0
        self.cycle = 0
        self._mark_clock(0.0, 1.0)
        self.set_stroke(self.stroke)
        self.reset()

    def set_stroke(self, stroke: Stroke) -> None:
        """Use a (possibly edited) stroke from the next step on."""
        self.stroke = stroke
        self.tracks = control.pack_tracks([stroke.basic] + [stroke.perturbations[n] for n in PERTURBATIONS])
        self.r0 = steering.initial_rotation(stroke.initial["pitch_deg"])
        self._mark_clock(self.phase, self.tempo)  # a new period applies from this step on
        self.policy = None
        self.policy_in_use = self.policy_name or stroke.per_cycle["policy"]
        travel = {"travel_pitch_deg": stroke.per_cycle["travel_pitch_deg"], "travel_roll_deg": stroke.per_cycle["travel_roll_deg"]}
        if self.policy_in_use == "model":
            if stroke.per_cycle["model"] is None:
                raise SwimbenchError(f"stroke '{stroke.name}' has no identified model for the per-cycle layer; run `swimbench identify {stroke.name}`")
            self.policy = steering.CyclePolicy(steering.TurningModel.from_dict(stroke.per_cycle["model"]), self.r0, **travel)
        elif self.policy_in_use == "calibration" and stroke.calibration is not None:
            self.policy = steering.CyclePolicy(steering.Calibration.from_dict(stroke.calibration), self.r0, **travel)

    def reset(self) -> None:
        """Back to rest at the stroke's starting pose, depth and pitch."""
        mujoco.mj_resetData(self.model, self.data)
        self.time = 0.0
        self.steps = 0
        self.cycle = 0
        self._cycle_due = True
        self._mark_clock(0.0, 1.0)
        self.divergence: Divergence | None = None
        self.weights[:] = 0.0
        self._cycle_angles: np.ndarray | None = None
        self.data.qpos[0:3] = (0.0, 0.0, -self.stroke.initial["depth_m"])
        self.data.qpos[3:7] = steering.quaternion_of(self.r0)
        self.pose_to_qpos(self.desired_pose(0.0), self.data.qpos)
        mujoco.mj_forward(self.model, self.data)
        self._records: list[Record] = []
        self._cycle_attitude_sum = np.zeros(3)  # pitch and roll (deg) summed over this cycle's samples, and their count

    @property
    def phase(self) -> float:
        """Stroke phase in cycles since the reset: the cycle's index plus its phase."""
        return self._phase_mark + (self.steps - self._step_mark) * self._dphase

    def _mark_clock(self, phase: float, tempo: float) -> None:
        """From this step on the stroke runs from `phase` at `tempo` times its own rate."""
        self.tempo = tempo
        self._phase_mark = phase
        self._step_mark = self.steps
        self._dphase = self.timestep * tempo / self.stroke.period_s

    def desired_pose(self, time_s: float) -> np.ndarray:
        """Desired DOF angles (radians) at a stroke time with the current weights, before the rules."""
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

    def rule_params(self) -> np.ndarray:
        """[palm on, strength, reach on, strength, palm brake, reach brake]: the continuous layer steers toward a target."""
        on = self.layers == "full" and self.target is not None
        palm, reach = (self.stroke.rules[r] for r in steering.RULES)
        return np.array([
            float(on and "palm" in self.rules and palm["enabled"]), palm["strength"],
            float(on and "reach" in self.rules and reach["enabled"]), reach["strength"],
            palm["brake"], reach["brake"],
        ])  # fmt: skip

    def com_velocity(self) -> np.ndarray:
        """Velocity of the whole body's centre of mass (after kinematics, e.g. mj_forward).

        MuJoCo fills subtree_linvel only on request: mj_subtreeVel does it.
        """
        mujoco.mj_subtreeVel(self.model, self.data)
        return self.data.subtree_linvel[self.body.body_ids[0]].copy()

    def horizontal_speed(self) -> float:
        """The centre of mass's speed across the water, as the per-cycle layer reads it (kinematics brought up to date first)."""
        mujoco.mj_forward(self.model, self.data)
        return float(np.linalg.norm(self.com_velocity()[:2]))

    def _start_cycle(self) -> None:
        """The per-cycle layer: choose this cycle's weights and tempo."""
        self._cycle_due = False
        last_cycle = self._cycle_attitude_sum
        self._cycle_attitude_sum = np.zeros(3)
        self._mark_clock(self.phase, self._choose_weights(last_cycle))

    def _choose_weights(self, last_cycle: np.ndarray) -> float:
        """Set this cycle's weights; return its tempo (1 unless the policy steers toward a target)."""
        if self.fixed_weights is not None:
            self.weights[:] = [self.fixed_weights.get(n, 0.0) for n in PERTURBATIONS]
            return 1.0
        self.weights[:] = 0.0
        if self.layers == "basic":
            return 1.0
        if self.policy_in_use == "fixed":
            self.weights[:] = [self.stroke.per_cycle["weights"].get(n, 0.0) for n in PERTURBATIONS]
            return 1.0
        if self.target is None:
            return 1.0
        if self.policy is None:
            raise NotCalibrated(f"stroke '{self.stroke.name}' has no calibration for the per-cycle layer; run `swimbench calibrate {self.stroke.name}`")
        speed = self.horizontal_speed()
        root = self.body.body_ids[0]
        com = self.data.subtree_com[root].copy()
        if last_cycle[2]:
            pitch, roll = last_cycle[:2] / last_cycle[2]  # the means over the last cycle
        else:  # no last cycle yet: nothing to correct
            pitch, roll = self.policy.response.reference["pitch_deg"], self.policy.response.reference["roll_deg"]
        target_pos, target_vel = self._target_state()
        ahead = target_pos + self.stroke.period_s * target_vel  # where the target will be when this cycle ends
        self.weights[:] = self.policy.weights(self.data.xmat[root], com, speed, ahead, pitch, roll, self.cycle_state())
        return self.policy.tempo(com, target_pos, target_vel, self.stroke.per_cycle["tempo_min"])

    def cycle_state(self) -> np.ndarray:
        """The turning model's state (steering.MODEL_STATE) now; call once per cycle start."""
        angles = np.array([a[0] for a in orientation_deg(self.data.xmat[self.body.body_ids[0]].reshape(1, 9), self.r0)])
        last = (angles - self._cycle_angles + 180.0) % 360.0 - 180.0 if self._cycle_angles is not None else np.zeros(3)
        self._cycle_angles = angles
        return np.concatenate([angles[1:], last])

    def _target_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The target's position and velocity now (central difference over 0.1 s)."""
        h, t = 0.05, self.time
        before = max(0.0, t - h)
        return self.target.position(t), (self.target.position(t + h) - self.target.position(before)) / (t + h - before)

    def _kernel_args(self):
        d, g, pd, t, h = self.data, self.geometry, self.pd, self.tracks, self.hands
        tracks = (t.nkeys, t.phase, t.value, t.tangent, t.interp, t.cyclic)
        pdt = (pd.kind, pd.qpos_adr, pd.dof_adr, pd.first_dof, pd.kp, pd.max_torque, pd.axis, pd.lower, pd.upper)
        fl = (
            self.body.body_ids, g.face_seg, g.face_center, g.face_normal, g.face_long, g.face_area,
            g.ellipsoid_center, g.ellipsoid_semi, g.volume,
            fluid.CL_TABLE, fluid.CD_TABLE, fluid.TABLE_STEP_RAD, self.fluid_params, self.primitives,
        )  # fmt: skip
        steer = (self.rule_params(), self.target_pos, self.target_vel,
                 h.hand_body, h.pron_joint, h.pron_qpos, h.pron_dof, h.elbow_dof, h.palm)  # fmt: skip
        state = (d.qpos, d.qvel, d.qfrc_applied, d.xfrc_applied, d.xpos, d.xmat, d.xipos, d.cvel, d.subtree_com, d.geom_xpos, d.xaxis)
        return state, tracks, pdt, fl, steer

    def _new_record(self, n: int) -> Record:
        m = self.model
        return Record(
            time=np.zeros(n), phase=np.zeros(n), qpos=np.zeros((n, m.nq)), qvel=np.zeros((n, m.nv)),
            segment_pos=np.zeros((n, len(SEGMENTS), 3)), root_mat=np.zeros((n, 9)),
            segment_force=np.zeros((n, len(SEGMENTS), 6)), target=np.full((n, 3), np.nan),
            weights=np.zeros((n, len(PERTURBATIONS))),
        )  # fmt: skip

    def _steps_to_next_cycle(self) -> int:
        end = self._step_mark + max(1, int(round((self.cycle + 1 - self._phase_mark) / self._dphase)))
        return end - self.steps

    def advance(self, nsteps: int, tow_speed: float = -1.0) -> bool:
        """Step nsteps times, choosing weights and tempo at each cycle start; False if it diverged."""
        while nsteps > 0:
            if self.divergence is not None:
                return False
            if self._cycle_due:
                self._start_cycle()
            n = min(nsteps, self._steps_to_next_cycle())
            self._advance_chunk(n, tow_speed)
            nsteps -= n
            if self._steps_to_next_cycle() <= 0:
                self.cycle += 1
                self._cycle_due = True
        return self.divergence is None

    def advance_cycle(self) -> bool:
        """Step to the start of the next stroke cycle (whatever its tempo); False if it diverged."""
        if self._cycle_due:
            self._start_cycle()
        return self.advance(self._steps_to_next_cycle())

    def _advance_chunk(self, nsteps: int, tow_speed: float) -> None:
        if self.target is not None:
            self.target_pos[:], self.target_vel[:] = self._target_state()
        nrec = (self.steps + nsteps) // self.record_every - self.steps // self.record_every
        rec = self._new_record(nrec)
        cursor = np.zeros(1, dtype=np.int64)
        state, tracks, pdt, fl, steer = self._kernel_args()
        rec_arrays = (rec.time, rec.phase, rec.qpos, rec.qvel, rec.segment_pos, rec.root_mat, rec.segment_force)
        result = _advance(
            mujoco_c.mj_step1, mujoco_c.mj_step2, self.model._address, self.data._address, nsteps, self.timestep, self.time, self.phase, self._dphase,
            self.weights, tow_speed, *state, tracks, pdt, fl, steer, self.sub_frac, self.q_des, self.follow,
            self.body.geom_ids, self.record_every, self.steps, rec_arrays, cursor,
        )  # fmt: skip
        done = nsteps if result == OK else result + 1
        n = int(cursor[0])
        part = Record(*(a[:n] for a in rec_arrays), target=rec.target[:n], weights=rec.weights[:n])
        part.weights[:] = self.weights
        if self.target is not None and n:
            part.target[:] = [self.target.position(t) for t in part.time]
        self._records.append(part)
        if n:
            _, pitches, rolls = orientation_deg(part.root_mat, self.r0)
            self._cycle_attitude_sum += (pitches.sum(), rolls.sum(), n)
        self.steps += done
        self.time = self.steps * self.timestep
        if result != OK or self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            self.divergence = self._diagnose(self.steps)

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

    def metrics(self, wall_seconds: float = 0.0) -> dict:
        """What this run measured (`swimbench simulate`'s keys)."""
        return run_metrics(self.record(), self.stroke.period_s, wall_seconds, self.divergence is not None, self.r0)

    def record(self) -> Record:
        """Everything recorded since the last reset, as one time series."""
        parts = self._records
        if len(parts) != 1:
            merged = Record(*(np.concatenate([getattr(p, f) for p in parts]) for f in Record.__dataclass_fields__))
            self._records = [merged]
        return self._records[0]
