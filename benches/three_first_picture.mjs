#!/usr/bin/env node
// The time until the three.js port (engines/three/viewer.html) shows a baked file in headless
// Chromium (Debian's, WebGL 2 on SwiftShader), for benches/three.rs.
//
//   node benches/three_first_picture.mjs PLAN.json --out RESULT.json [--chromium PATH] [--timeout SECONDS]
//
// PLAN.json: { "runs": 3, "files": [ { "name": "Fox.glb plain", "path": "/abs/file.glb" }, ... ] }
// Each load is a first visit: a fresh Chromium with a fresh profile (no HTTP, code or shader
// cache) opens viewer.html?file=/models/N.glb (the interactive page, 800 × 600, its animation
// loop running) from a local HTTP server that serves everything with no-store, so the bytes
// cross a socket. The times are the viewer's performance marks (viewer.js) and the file's
// resource timing, all in ms from the navigation's start; the launch is not timed.
// Rounds: every file once per round, the order rotated by one each round. RESULT.json: per file,
// per run, the marks, the file's fetch (start, response end, bytes), the first frame's draw
// calls and triangles, and a later frame's time (render() and one pixel read back, the GPU
// queue drained first: the frame with nothing left to compile or upload). Exit 0 when every load drew its first frame with a clean console.
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { planArgs, serve } from '../tests/three/serve.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..');
const engine = path.join(root, 'engines', 'three');
// puppeteer-core is installed for the port's tests (tests/three/setup.sh).
const require = createRequire(path.join(root, 'tests', 'three', 'package.json'));
const puppeteer = (await import(pathToFileURL(require.resolve('puppeteer-core')).href)).default;

const MARKS = ['furbake:modules', 'furbake:gltf', 'furbake:loaded', 'furbake:first-frame-submitted', 'furbake:first-frame'];

async function once(opt, port, index, name) {
  const profile = await fsp.mkdtemp(path.join(os.tmpdir(), 'furbake-bench-three-'));
  const browser = await puppeteer.launch({
    executablePath: opt.chromium,
    headless: true,
    userDataDir: profile,
    defaultViewport: { width: 800, height: 600, deviceScaleFactor: 1 },
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-sandbox',
      '--disable-background-networking', '--disable-component-update', '--no-first-run', '--disable-dev-shm-usage',
      '--disable-extensions', '--mute-audio', '--hide-scrollbars',
      '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1'],
  });
  try {
    const page = await browser.newPage();
    const consoleLines = [];
    page.on('console', (m) => consoleLines.push({ type: m.type(), text: m.text() }));
    page.on('pageerror', (e) => consoleLines.push({ type: 'pageerror', text: String(e && e.message ? e.message : e) }));
    const model = `/models/${index}.glb`;
    await page.goto(`http://127.0.0.1:${port}/viewer.html?file=${encodeURIComponent(model)}`, { timeout: opt.timeout * 1000 });
    await page.waitForFunction(
      "performance.getEntriesByName('furbake:first-frame').length > 0 || (window.furbakeReady !== undefined && window.furbakeReady !== true)",
      { timeout: opt.timeout * 1000, polling: 100 },
    );
    const r = await page.evaluate((marks, model) => {
      const at = {};
      for (const m of marks) at[m] = performance.getEntriesByName(m)[0]?.startTime ?? null;
      const fetch = performance.getEntriesByType('resource').find((e) => new URL(e.name).pathname === model);
      const v = window.furbakeViewer;
      // A later frame, once the queue is drained: its render and raster alone, with nothing
      // left to compile or upload.
      const gl = v.renderer.getContext();
      const pixel = new Uint8Array(4);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      const t0 = performance.now();
      v.render();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      const steadyFrame = performance.now() - t0;
      return {
        steadyFrame,
        ready: window.furbakeReady ?? null,
        marks: at,
        fetch: fetch ? { start: fetch.fetchStart, responseEnd: fetch.responseEnd, bytes: fetch.encodedBodySize } : null,
        firstFrame: v.state.firstFrame,
        furPrimitives: v.state.fur ? v.state.fur.materials.length : 0,
      };
    }, MARKS, model);
    if (r.ready !== true) throw new Error(`${name}: the page failed: ${r.ready}\n${consoleLines.map((l) => l.text).join('\n')}`);
    if (consoleLines.length) throw new Error(`${name}: the console is not clean: ${JSON.stringify(consoleLines, null, 2)}`);
    if (!r.fetch) throw new Error(`${name}: no resource timing for ${model}`);
    await page.close();
    return r;
  } finally {
    await browser.close().catch(() => {});
    await fsp.rm(profile, { recursive: true, force: true }).catch(() => {});
  }
}

async function main() {
  const opt = planArgs(process.argv.slice(2), 600, 'three_first_picture.mjs PLAN.json --out RESULT.json');
  const plan = JSON.parse(await fsp.readFile(opt.plan, 'utf8'));
  if (!fs.existsSync(path.join(engine, 'node_modules', 'three', 'build', 'three.module.js')))
    throw new Error(`three.js not installed for ${engine}: run \`bash tests/three/setup.sh\``);
  if (!fs.existsSync(opt.chromium)) throw new Error(`no Chromium at ${opt.chromium} (set FURBAKE_CHROMIUM)`);
  const models = plan.files.map((f) => path.resolve(f.path));
  const server = await serve(models);
  const port = server.address().port;
  const results = { files: plan.files.map((f) => ({ ...f, runs: [] })) };
  try {
    for (let round = 0; round < plan.runs; round++) {
      for (let k = 0; k < models.length; k++) {
        const i = (k + round) % models.length;
        const name = plan.files[i].name;
        const r = await once(opt, port, i, name);
        results.files[i].runs.push(r);
        process.stderr.write(`round ${round + 1}/${plan.runs} ${name}: ${r.marks['furbake:first-frame'].toFixed(0)} ms\n`);
      }
    }
  } finally {
    server.close();
    server.closeAllConnections?.();
  }
  await fsp.writeFile(opt.out, JSON.stringify(results, null, 2) + '\n');
}

main().catch((e) => { process.stderr.write(`three_first_picture.mjs: ${e.stack || e.message}\n`); process.exit(1); });
