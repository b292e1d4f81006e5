#!/usr/bin/env node
// Renders shots of engines/three/viewer.html (furbake.js's applyFur) in headless Chromium
// (Debian's, WebGL 2 on SwiftShader) with puppeteer-core, for tests/three_port.rs.
//
//   node tests/three/run.mjs PLAN.json --out DIR [--chromium PATH] [--timeout SECONDS]
//
// PLAN.json: { "shots": [ { "name": "demo", "model": "/abs/file.glb", "query": { "size": "512x384",
//   "camera": "30,15", "set": ["density=1"], ... }, "script": "JS run in the page after load",
//   "viewport": { "width": 800, "height": 600 } (optional; puppeteer's default is 800 x 600) } ] }
// Every shot loads viewer.html?test=1&file=<model>&<query> afresh, runs its script (an async
// function body; `v` is window.furbakeViewer; its return value is kept), renders and writes
// DIR/<name>.png. DIR/result.json holds per shot: the script's value, the draw calls of the
// frame, gl.getError() after it, and every console message and page error. Exit 0 when all ran.
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import puppeteer from 'puppeteer-core';
import { planArgs, serve } from './serve.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const engine = path.resolve(here, '..', '..', 'engines', 'three');

async function main() {
  const opt = planArgs(process.argv.slice(2), 300, 'run.mjs PLAN.json --out DIR');
  const plan = JSON.parse(await fsp.readFile(opt.plan, 'utf8'));
  if (!fs.existsSync(path.join(engine, 'node_modules', 'three', 'build', 'three.module.js')))
    throw new Error(`three.js not installed for ${engine}: run \`npm ci\` there (tests/three/setup.sh)`);
  if (!fs.existsSync(opt.chromium)) throw new Error(`no Chromium at ${opt.chromium} (set FURBAKE_CHROMIUM)`);
  await fsp.mkdir(opt.out, { recursive: true });
  const models = [...new Set(plan.shots.map((s) => path.resolve(s.model)))];
  const server = await serve(models);
  const port = server.address().port;
  const profile = await fsp.mkdtemp(path.join(os.tmpdir(), 'furbake-three-'));
  const browser = await puppeteer.launch({
    executablePath: opt.chromium,
    headless: true,
    userDataDir: profile,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-sandbox',
      '--disable-background-networking', '--disable-component-update', '--no-first-run', '--disable-dev-shm-usage',
      '--disable-extensions', '--mute-audio', '--hide-scrollbars',
      // Every host but 127.0.0.1 resolves to nothing: the page reaches nothing else.
      '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1'],
  });
  const timer = setTimeout(() => { process.stderr.write(`run.mjs: timed out after ${opt.timeout} s\n`); process.exit(2); }, opt.timeout * 1000);
  const results = { chromium: await browser.version(), shots: {} };
  try {
    for (const shot of plan.shots) {
      const started = Date.now();
      const page = await browser.newPage();
      if (shot.viewport) await page.setViewport(shot.viewport);
      const consoleLines = [];
      page.on('console', (m) => consoleLines.push({ type: m.type(), text: m.text() }));
      page.on('pageerror', (e) => consoleLines.push({ type: 'pageerror', text: String(e && e.message ? e.message : e) }));
      const query = new URLSearchParams({ test: '1', file: `/models/${models.indexOf(path.resolve(shot.model))}.glb` });
      for (const [k, v] of Object.entries(shot.query || {})) {
        query.delete(k); // a shot's own value replaces the default (test=0: the interactive page)
        for (const x of Array.isArray(v) ? v : [v]) query.append(k, String(x));
      }
      await page.goto(`http://127.0.0.1:${port}/viewer.html?${query}`);
      await page.waitForFunction('window.furbakeReady !== undefined', { timeout: opt.timeout * 1000 });
      const ready = await page.evaluate('window.furbakeReady');
      if (ready !== true) throw new Error(`${shot.name}: page failed: ${ready}\n${consoleLines.map((l) => l.text).join('\n')}`);
      const out = await page.evaluate(async (script) => { try {
        const v = window.furbakeViewer;
        const value = script ? await (new Function('v', `return (async () => { ${script} })();`))(v) : null;
        const frame = v.render();
        const gl = v.renderer.getContext();
        const glError = gl.getError();
        return { value, frame, glError, image: v.renderer.domElement.toDataURL("image/png"), describe: v.describe() }; } catch (e) { throw new Error(e.stack); }
      }, shot.script || '');
      const file = path.join(opt.out, `${shot.name}.png`);
      await fsp.writeFile(file, Buffer.from(out.image.slice(out.image.indexOf(',') + 1), 'base64'));
      delete out.image;
      results.shots[shot.name] = { ...out, console: consoleLines, file, ms: Date.now() - started };
      await page.close();
    }
  } finally {
    clearTimeout(timer);
    await browser.close().catch(() => {});
    server.close();
    server.closeAllConnections?.();
    await fsp.rm(profile, { recursive: true, force: true }).catch(() => {});
  }
  const json = path.join(opt.out, 'result.json');
  await fsp.writeFile(json, JSON.stringify(results, null, 2) + '\n');
  process.stdout.write(json + '\n');
}

main().catch((e) => { process.stderr.write(`run.mjs: ${e.stack || e.message}\n`); process.exit(1); });
