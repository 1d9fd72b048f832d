// Render one frame of a .glb/.gltf with three.js in headless Chromium: node render_gltf.mjs CLIP SECONDS OUT.png
// Serves this folder and the clip on a loopback port only while Chromium takes its screenshot.
import { spawn } from "node:child_process";
import { createReadStream } from "node:fs";
import { createServer } from "node:http";
import { basename, dirname, extname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const [clip, seconds, out] = process.argv.slice(2);
const here = dirname(fileURLToPath(import.meta.url));
const types = { ".html": "text/html", ".js": "text/javascript", ".glb": "model/gltf-binary", ".gltf": "model/gltf+json" };
const server = createServer((req, res) => {
  const path = new URL(req.url, "http://127.0.0.1").pathname;
  const file = path === `/${basename(clip)}` ? resolve(clip) : join(here, path);
  res.setHeader("Content-Type", types[extname(file)] ?? "application/octet-stream");
  createReadStream(file).on("error", () => { res.statusCode = 404; res.end(); }).pipe(res);
});
server.listen(0, "127.0.0.1", () => {
  const url = `http://127.0.0.1:${server.address().port}/render_gltf.html?clip=/${basename(clip)}&t=${seconds}`;
  const chromium = spawn("chromium", ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--hide-scrollbars", "--window-size=1200,700", "--virtual-time-budget=20000", `--screenshot=${resolve(out)}`, url], { stdio: "inherit" });
  chromium.on("exit", (code) => { server.close(); process.exit(code ?? 1); });
});
