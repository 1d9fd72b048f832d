// Validate .gltf/.glb files with the Khronos glTF validator; print each report as one JSON line.
import { readFile } from "node:fs/promises";
import validator from "gltf-validator";

for (const path of process.argv.slice(2)) {
  const bytes = new Uint8Array(await readFile(path));
  const report = await validator.validateBytes(bytes, { uri: path, maxIssues: 50 });
  console.log(JSON.stringify({ path, issues: report.issues }));
}
