#!/usr/bin/env node
// Render a GLB with three.js's stock GLTFLoader in headless Chromium (WebGL on SwiftShader) and
// write one PNG per mode. Chromium is driven by puppeteer-core (as tests/three/run.mjs drives it),
// and the page, three.js and the model are served by a tiny static server on 127.0.0.1 only.
//
//   node tests/stock/render.mjs MODEL.glb --out DIR [--size 512] [--modes stock,skin,opaque]
//        [--view front|back|side|left|top] [--chromium PATH] [--timeout SECONDS] [--verbose]
//
// Writes DIR/<mode>.png and DIR/render.json (camera, fur material, timings; everything the page
// reported except the images) and prints render.json's path. Exit 0 on success, 1 on a page or
// browser error, 2 on timeout.
import http from 'node:http';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import puppeteer from 'puppeteer-core';

const here = path.dirname(fileURLToPath(import.meta.url));

function parseArgs(argv) {
  const o = { size: 512, modes: 'stock,skin,opaque', view: 'front', timeout: 240, verbose: false,
    chromium: process.env.FURBAKE_CHROMIUM || '/usr/bin/chromium', out: null, model: null };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const next = () => { if (i + 1 >= argv.length) throw new Error(`${a} needs a value`); return argv[++i]; };
    if (a === '--out') o.out = next();
    else if (a === '--size') o.size = parseInt(next(), 10);
    else if (a === '--modes') o.modes = next();
    else if (a === '--view') o.view = next();
    else if (a === '--chromium') o.chromium = next();
    else if (a === '--timeout') o.timeout = parseFloat(next());
    else if (a === '--verbose') o.verbose = true;
    else if (a.startsWith('--')) throw new Error(`unknown option ${a}`);
    else if (!o.model) o.model = a;
    else throw new Error(`unexpected argument ${a}`);
  }
  if (!o.model || !o.out) throw new Error('usage: render.mjs MODEL.glb --out DIR [--size N] [--modes a,b] [--view V]');
  if (!(o.size >= 16 && o.size <= 4096)) throw new Error('--size must be 16..4096');
  return o;
}

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.glb': 'model/gltf-binary' };

// Serves exactly: the page, viewer.js, files under node_modules/three, and the one model.
function startServer(modelPath) {
  const threeRoot = path.join(here, 'node_modules', 'three');
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    let file = null;
    if (url.pathname === '/' || url.pathname === '/index.html') file = path.join(here, 'page.html');
    else if (url.pathname === '/viewer.js') file = path.join(here, 'viewer.js');
    else if (url.pathname === '/model.glb') file = modelPath;
    else if (url.pathname.startsWith('/three/')) {
      const rel = decodeURIComponent(url.pathname.slice('/three/'.length));
      const p = path.resolve(threeRoot, rel);
      if (p.startsWith(threeRoot + path.sep)) file = p;
    }
    if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404, { 'content-type': 'text/plain' });
      res.end('not found');
      return;
    }
    res.writeHead(200, { 'content-type': TYPES[path.extname(file)] || 'application/octet-stream', 'cache-control': 'no-store' });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function main() {
  const opt = parseArgs(process.argv.slice(2));
  const model = path.resolve(opt.model);
  if (!fs.existsSync(model)) throw new Error(`no such model: ${model}`);
  if (!fs.existsSync(path.join(here, 'node_modules', 'three', 'build', 'three.module.js')))
    throw new Error(`three.js not installed: run \`npm ci\` in ${here}`);
  if (!fs.existsSync(opt.chromium)) throw new Error(`no Chromium at ${opt.chromium} (set FURBAKE_CHROMIUM or --chromium)`);
  await fsp.mkdir(opt.out, { recursive: true });

  const server = await startServer(model);
  const port = server.address().port;
  const profile = await fsp.mkdtemp(path.join(os.tmpdir(), 'furbake-chromium-'));
  const consoleLines = [];
  const started = Date.now();
  let status = 0;
  let browser = null;
  let timer;
  const deadline = new Promise((_, reject) => { timer = setTimeout(() => reject(Object.assign(new Error(`timed out after ${opt.timeout} s`), { timeout: true })), opt.timeout * 1000); });
  try {
    browser = await puppeteer.launch({
      executablePath: opt.chromium,
      headless: true,
      userDataDir: profile,
      dumpio: opt.verbose,
      defaultViewport: { width: opt.size, height: opt.size },
      args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-sandbox',
        '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic',
        '--disable-dev-shm-usage', '--disable-extensions', '--disable-default-apps', '--no-default-browser-check',
        '--mute-audio', '--hide-scrollbars', '--disable-features=Translate,MediaRouter,OptimizationHints',
        // Every host name but 127.0.0.1 resolves to nothing: the page can reach nothing else.
        '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1',
        `--window-size=${opt.size},${opt.size}`],
    });
    const page = await browser.newPage();
    page.on('console', (m) => {
      const line = `[console.${m.type()}] ${m.text()}`;
      consoleLines.push(line);
      if (opt.verbose) process.stderr.write(line + '\n');
    });
    page.on('pageerror', (e) => {
      const line = `[exception] ${e && e.message ? e.message : e}`;
      consoleLines.push(line);
      if (opt.verbose) process.stderr.write(line + '\n');
    });
    const result = await Promise.race([deadline, (async () => {
      const url = `http://127.0.0.1:${port}/?file=/model.glb&size=${opt.size}&modes=${encodeURIComponent(opt.modes)}&view=${encodeURIComponent(opt.view)}`;
      await page.goto(url);
      for (;;) {
        const r = await page.evaluate('window.__furbake ? JSON.stringify(window.__furbake) : ""').catch(() => '');
        if (r) return JSON.parse(r);
        await sleep(250);
      }
    })()]);
    if (!result.ok) throw new Error(`page error: ${result.error}`);
    const images = result.images;
    delete result.images;
    result.files = {};
    for (const [mode, dataUrl] of Object.entries(images)) {
      const file = path.join(opt.out, `${mode.replace(/[^\w-]/g, "_")}.png`);
      await fsp.writeFile(file, Buffer.from(dataUrl.slice(dataUrl.indexOf(',') + 1), 'base64'));
      result.files[mode] = file;
    }
    result.model = model;
    result.wall_ms = Date.now() - started;
    result.chromium_version = await browser.version().catch(() => null);
    result.console = consoleLines;
    const json = path.join(opt.out, 'render.json');
    await fsp.writeFile(json, JSON.stringify(result, null, 2) + '\n');
    process.stdout.write(json + '\n');
  } catch (e) {
    status = e.timeout ? 2 : 1;
    process.stderr.write(`render.mjs: ${e.message}\n`);
    if (consoleLines.length) process.stderr.write(consoleLines.join('\n') + '\n');
  } finally {
    clearTimeout(timer);
    if (browser) await browser.close().catch(() => {});
    server.close();
    server.closeAllConnections?.();
    await fsp.rm(profile, { recursive: true, force: true }).catch(() => {});
  }
  process.exit(status);
}

main().catch((e) => { process.stderr.write(`render.mjs: ${e.message}\n`); process.exit(1); });
