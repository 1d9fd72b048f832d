// node --test: the player against the shared vectors written by swimbench's Python reference.
// SWIMBENCH_VECTORS names vectors.json (default: workbench/players/vectors/vectors.json relative to the current directory, so run it from the repository root).
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { test } from "node:test";
import { DOF_NAMES, PERTURBATIONS, StrokeError, desiredPose, parseStroke } from "./stroke_player.js";

const vectorsPath = process.env.SWIMBENCH_VECTORS ?? join(process.cwd(), "workbench/players/vectors/vectors.json");
const vectors = JSON.parse(readFileSync(vectorsPath, "utf8"));

for (const group of vectors.groups) {
  test(`desired pose of ${group.stroke} matches the Python reference`, () => {
    const stroke = parseStroke(JSON.parse(readFileSync(join(dirname(vectorsPath), group.stroke), "utf8")));
    for (const c of group.cases) {
      const weights = Object.fromEntries(PERTURBATIONS.map((p, i) => [p, c.weights[i]]));
      const pose = desiredPose(stroke, c.time_s, weights);
      DOF_NAMES.forEach((dof, d) => {
        const error = Math.abs(pose[dof] - c.pose_deg[d]);
        assert.ok(error <= vectors.tolerance_deg, `${dof} at t=${c.time_s}: ${pose[dof]} vs ${c.pose_deg[d]}`);
      });
    }
  });
}

test("a newer version is refused with a message", () => {
  assert.throws(() => parseStroke({ format: "swimbench.stroke", version: 99, angles: "degrees", period_s: 1, basic: {} }), StrokeError);
});
