// Reference player for swimbench stroke files (version 1), for Node and browsers.
//
// Reads a parsed *.stroke.json document and returns the swimmer's desired pose
// at a time with given per-cycle perturbation weights, exactly as
// docs/stroke-format.md specifies (swimbench's Python reference is sim/stroke.py):
// basic(phase) + sum_i w_i * perturbation_i(phase), phase = time / period wrapped
// into [0, 1), degrees, not clamped to the joint limits.
//
//   const stroke = parseStroke(JSON.parse(text));
//   const pose = desiredPose(stroke, 0.3, { yaw_left: 0.5 });   // degrees by DOF name

export const DOF_NAMES = [
  "lumbar_flex", "lumbar_bend", "lumbar_twist", "thorax_flex", "thorax_bend", "thorax_twist",
  "neck_flex", "neck_bend", "neck_twist",
  "shoulder_l_flex", "shoulder_l_abd", "shoulder_l_rot", "elbow_l_flex", "elbow_l_pron", "wrist_l_flex", "wrist_l_dev",
  "hip_l_flex", "hip_l_abd", "hip_l_rot", "knee_l_flex", "ankle_l_flex",
  "shoulder_r_flex", "shoulder_r_abd", "shoulder_r_rot", "elbow_r_flex", "elbow_r_pron", "wrist_r_flex", "wrist_r_dev",
  "hip_r_flex", "hip_r_abd", "hip_r_rot", "knee_r_flex", "ankle_r_flex",
] as const;
export const PERTURBATIONS = ["pitch_up", "pitch_down", "yaw_left", "yaw_right", "roll_left", "roll_right"] as const;
export type Dof = (typeof DOF_NAMES)[number];
export type Perturbation = (typeof PERTURBATIONS)[number];
export type Interp = "step" | "linear" | "smooth";

export interface Key { phase: number; value: number; interp: Interp }
export interface Track { cyclic: boolean; keys: Key[] }
export type TrackSet = Partial<Record<Dof, Track>>;
export interface Stroke { name: string; periodS: number; basic: TrackSet; perturbations: Record<Perturbation, TrackSet> }

export class StrokeError extends Error {}

function fail(field: string, problem: string): never {
  throw new StrokeError(`${field}: ${problem}`);
}

function readTrackSet(value: unknown, field: string): TrackSet {
  if (value === undefined) return {};
  if (typeof value !== "object" || value === null || Array.isArray(value)) fail(field, "expected an object");
  const out: TrackSet = {};
  for (const [dof, raw] of Object.entries(value as Record<string, unknown>)) {
    if (!(DOF_NAMES as readonly string[]).includes(dof)) fail(`${field}.${dof}`, "unknown DOF");
    const track = raw as { cyclic?: unknown; keys?: unknown };
    if (!Array.isArray(track.keys)) fail(`${field}.${dof}.keys`, "expected an array of keys");
    const keys: Key[] = track.keys.map((k: { phase?: unknown; value?: unknown; interp?: unknown }, i: number) => {
      const at = `${field}.${dof}.keys[${i}]`;
      if (typeof k.phase !== "number" || !(k.phase >= 0 && k.phase < 1)) fail(`${at}.phase`, "expected a number in [0, 1)");
      if (typeof k.value !== "number") fail(`${at}.value`, "expected a number (degrees)");
      if (k.interp !== "step" && k.interp !== "linear" && k.interp !== "smooth") fail(`${at}.interp`, "expected step, linear or smooth");
      return { phase: k.phase, value: k.value, interp: k.interp };
    });
    keys.forEach((k, i) => { if (i > 0 && k.phase <= keys[i - 1].phase) fail(`${field}.${dof}.keys[${i}].phase`, "phases must strictly increase"); });
    out[dof as Dof] = { cyclic: track.cyclic === undefined ? true : track.cyclic === true, keys };
  }
  return out;
}

/** Validate a parsed stroke file (version 1) into a Stroke. */
export function parseStroke(document: unknown): Stroke {
  const d = document as Record<string, unknown>;
  if (typeof d !== "object" || d === null || d.format !== "swimbench.stroke") fail("format", 'expected "swimbench.stroke"');
  if (d.version !== 1) fail("version", "this player reads version 1 only; load and save the file with swimbench to upgrade it");
  if (d.angles !== "degrees") fail("angles", 'expected "degrees"');
  if (typeof d.period_s !== "number" || !(d.period_s > 0)) fail("period_s", "expected a positive number of seconds");
  const perturbations = (d.perturbations ?? {}) as Record<string, unknown>;
  return {
    name: String(d.name),
    periodS: d.period_s,
    basic: readTrackSet(d.basic, "basic"),
    perturbations: Object.fromEntries(
      PERTURBATIONS.map((p) => [p, readTrackSet(perturbations[p], `perturbations.${p}`)]),
    ) as Record<Perturbation, TrackSet>,
  };
}

/** phase - floor(phase), with 1.0 from rounding taken as 0. */
export function wrapPhase(phase: number): number {
  const p = phase - Math.floor(phase);
  return p >= 1.0 ? 0.0 : p;
}

function tangent(track: Track, k: number): number {
  const keys = track.keys;
  const last = keys.length - 1;
  if (!track.cyclic && k === 0) return (keys[1].value - keys[0].value) / (keys[1].phase - keys[0].phase);
  if (!track.cyclic && k === last) return (keys[last].value - keys[last - 1].value) / (keys[last].phase - keys[last - 1].phase);
  const prev = keys[k === 0 ? last : k - 1];
  const next = keys[k === last ? 0 : k + 1];
  const tPrev = prev.phase - (k === 0 ? 1.0 : 0.0);
  const tNext = next.phase + (k === last ? 1.0 : 0.0);
  const v = keys[k].value;
  if ((v >= prev.value && v >= next.value) || (v <= prev.value && v <= next.value)) return 0.0;
  return (next.value - prev.value) / (tNext - tPrev);
}

/** A track's value in degrees at a phase. */
export function evaluateTrack(track: Track | undefined, phase: number): number {
  if (track === undefined || track.keys.length === 0) return 0.0;
  const keys = track.keys;
  const n = keys.length;
  if (n === 1) return keys[0].value;
  let p: number;
  if (track.cyclic) {
    p = wrapPhase(phase);
    if (p < keys[0].phase) p += 1.0; // the wrap segment, after the last key
  } else {
    p = phase;
    if (p <= keys[0].phase) return keys[0].value;
    if (p >= keys[n - 1].phase) return keys[n - 1].value;
  }
  let k = n - 1;
  while (k > 0 && keys[k].phase > p) k--; // the last key at or before p
  const next = (k + 1) % n;
  const tN = keys[next].phase + (next === 0 ? 1.0 : 0.0);
  const vN = keys[next].value;
  const start = keys[k];
  if (start.interp === "step") return start.value;
  const h = tN - start.phase;
  const s = (p - start.phase) / h;
  if (start.interp === "linear") return start.value + s * (vN - start.value);
  const s2 = s * s;
  const s3 = s2 * s;
  return (2.0 * s3 - 3.0 * s2 + 1.0) * start.value + (s3 - 2.0 * s2 + s) * h * tangent(track, k)
    + (-2.0 * s3 + 3.0 * s2) * vN + (s3 - s2) * h * tangent(track, next);
}

/** Desired pose in degrees of every DOF at timeS seconds; weights default to 0. */
export function desiredPose(stroke: Stroke, timeS: number, weights: Partial<Record<Perturbation, number>> = {}): Record<Dof, number> {
  const phase = wrapPhase(timeS / stroke.periodS);
  const pose = {} as Record<Dof, number>;
  for (const dof of DOF_NAMES) {
    let q = evaluateTrack(stroke.basic[dof], phase);
    for (const p of PERTURBATIONS) q += (weights[p] ?? 0.0) * evaluateTrack(stroke.perturbations[p][dof], phase);
    pose[dof] = q;
  }
  return pose;
}
