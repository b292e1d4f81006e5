// The local HTTP server the three.js port's pages load from, for the tests (run.mjs) and the
// first-picture bench (benches/three_first_picture.mjs): engines/three (the page, furbake.js,
// its node_modules) and the given models only, as /models/<index>.glb, never cached. Also the
// command line both take: PLAN.json --out PATH [--chromium PATH] [--timeout SECONDS].

import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const engine = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..', 'engines', 'three');

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.glb': 'model/gltf-binary', '.css': 'text/css' };

/** The plan, `--out`, `--chromium` (default $FURBAKE_CHROMIUM or Debian's) and `--timeout`
 * (seconds, default `timeout`) of a command line; throws with `usage` when the plan or the
 * output is missing. */
export function planArgs(argv, timeout, usage) {
  const o = { plan: null, out: null, timeout, chromium: process.env.FURBAKE_CHROMIUM || '/usr/bin/chromium' };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const next = () => { if (i + 1 >= argv.length) throw new Error(`${a} needs a value`); return argv[++i]; };
    if (a === '--out') o.out = next();
    else if (a === '--chromium') o.chromium = next();
    else if (a === '--timeout') o.timeout = Number(next());
    else if (a.startsWith('--')) throw new Error(`unknown option ${a}`);
    else o.plan = a;
  }
  if (!o.plan || !o.out) throw new Error(`usage: ${usage}`);
  return o;
}

/** Listens on a free port of 127.0.0.1; resolves to the server (its `address().port`). */
export function serve(models) {
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    let file = null;
    const m = url.pathname.match(/^\/models\/(\d+)\.glb$/);
    if (m) file = models[Number(m[1])];
    else {
      const p = path.resolve(engine, '.' + decodeURIComponent(url.pathname));
      if (p.startsWith(engine + path.sep)) file = p;
    }
    if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404, { 'content-type': 'text/plain' });
      res.end('not found');
      return;
    }
    res.writeHead(200, {
      'content-type': TYPES[path.extname(file)] || 'application/octet-stream',
      'content-length': fs.statSync(file).size,
      'cache-control': 'no-store',
    });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
}
