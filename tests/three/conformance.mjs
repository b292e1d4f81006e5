#!/usr/bin/env node
// Evaluates the three.js port's maths on given inputs, for crates/furbake-technique/tests/
// conformance.rs, which compares the results with the technique's CPU reference.
//
//   node tests/three/conformance.mjs glsl PLAN.json OUT.json [--chromium PATH]
//   node tests/three/conformance.mjs js PLAN.json OUT.json
//
// glsl: the port's GLSL library (furbake.js GLSL_FUNCTIONS, with technique.js's defines and
// uniforms, after three's own `common` chunk, exactly as FurbakeMaterial compiles it) plus the
// plan's `entry` (a `vec4 fb_eval(int k)` reading input slots with `fb_slot(i)`), compiled in
// headless Chromium's WebGL 2 (SwiftShader). One texel per (sample, output): the inputs are an
// RGBA32F texture of `slots` texels a sample, the outputs an RGBA32F target (EXT_color_buffer_float)
// of `outs` texels a sample, read back with readPixels.
// PLAN: { slots, outs, entry, inputs: [f32; samples * slots * 4], uniforms: { fb_name: number |
//   [x, y, z] }, variants: [ { name, defines: [..], replace: [[from, to], ..] } ] }
// Each variant is one program: `defines` are `#define`d first; every `replace` pair is applied
// to the port's GLSL text (a control: the port with one constant or formula changed), and
// must occur in it. OUT: { chromium, variants: { name: [f32; samples * outs * 4] } }.
//
// js: the port's plain-JS maths in node. Its SpringDamper stepped through the plan's sequence,
// and skyGradientProbe's SH coefficients (the viewer sky projected for three's LightProbe).
// PLAN: { steps: [[tx, ty, tz, dt], ..], spring: [ { name, hz?, ratio? } ], sky: [ { name,
// args? } ] } (hz / ratio: the spring constructor's, args: skyGradientProbe's, for a control;
// the port's own constants and defaults when absent).
// OUT: { spring: { name: [[vx, vy, vz, rx, ry, rz] per step] }, sky: { name: [27 floats] } }.
import fs from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const engine = path.resolve(here, '..', '..', 'engines', 'three');

async function glsl(plan, chromium) {
  // The port as it ships: furbake.js (its `three` import resolves in engines/three/node_modules)
  // and three's own `common` chunk, which the material includes before the library.
  const port = await import(pathToFileURL(path.join(engine, 'furbake.js')).href);
  const { ShaderChunk } = await import(pathToFileURL(path.join(engine, 'node_modules', 'three', 'build', 'three.module.js')).href);
  const library = port.GLSL_FUNCTIONS;
  if (typeof library !== 'string') throw new Error('furbake.js exports no GLSL_FUNCTIONS');
  const sources = {};
  for (const v of plan.variants) {
    let text = library;
    for (const [from, to] of v.replace || []) {
      if (!text.includes(from)) throw new Error(`variant ${v.name}: \`${from}\` is not in the port's GLSL`);
      text = text.split(from).join(to);
    }
    sources[v.name] = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
${(v.defines || []).map((d) => `#define ${d}`).join('\n')}
${ShaderChunk.common}
${text}
uniform highp sampler2D fb_cases;
int fb_case;
vec4 fb_slot(int i) { return texelFetch(fb_cases, ivec2(i, fb_case), 0); }
${plan.entry}
out vec4 fb_out;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  fb_case = p.y;
  fb_out = fb_eval(p.x);
}
`;
  }
  const puppeteer = (await import('puppeteer-core')).default;
  const profile = await fs.mkdtemp(path.join(os.tmpdir(), 'furbake-conformance-'));
  const browser = await puppeteer.launch({
    executablePath: chromium,
    headless: true,
    userDataDir: profile,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-sandbox',
      '--disable-background-networking', '--disable-component-update', '--no-first-run', '--disable-dev-shm-usage',
      '--disable-extensions', '--mute-audio', '--host-resolver-rules=MAP * ~NOTFOUND'],
  });
  try {
    const page = await browser.newPage();
    const out = await page.evaluate((plan, sources) => {
      const samples = plan.inputs.length / (plan.slots * 4);
      const canvas = document.createElement('canvas');
      const gl = canvas.getContext('webgl2');
      if (!gl) throw new Error('no WebGL 2');
      if (!gl.getExtension('EXT_color_buffer_float')) throw new Error('no EXT_color_buffer_float');
      const shader = (type, src) => {
        const s = gl.createShader(type);
        gl.shaderSource(s, src);
        gl.compileShader(s);
        if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`compile: ${gl.getShaderInfoLog(s)}`);
        return s;
      };
      // One triangle covering the target.
      const vs = shader(gl.VERTEX_SHADER, `#version 300 es
void main() { vec2 p = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1)) - 1.0; gl_Position = vec4(p, 0.0, 1.0); }`);
      const input = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, input);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, plan.slots, samples, 0, gl.RGBA, gl.FLOAT, new Float32Array(plan.inputs));
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      const target = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, target);
      gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, plan.outs, samples);
      const fbo = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, target, 0);
      if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new Error('float target incomplete');
      gl.viewport(0, 0, plan.outs, samples);
      const results = {};
      for (const [name, fsSource] of Object.entries(sources)) {
        const prog = gl.createProgram();
        gl.attachShader(prog, vs);
        gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, fsSource));
        gl.linkProgram(prog);
        if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(`${name}: link: ${gl.getProgramInfoLog(prog)}`);
        gl.useProgram(prog);
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, input);
        gl.uniform1i(gl.getUniformLocation(prog, 'fb_cases'), 0);
        for (const [u, value] of Object.entries(plan.uniforms)) {
          const at = gl.getUniformLocation(prog, u);
          if (at === null) continue; // declared by the port but unused by this program
          if (Array.isArray(value)) gl.uniform3fv(at, value);
          else gl.uniform1f(at, value);
        }
        gl.drawArrays(gl.TRIANGLES, 0, 3);
        const pixels = new Float32Array(plan.outs * samples * 4);
        gl.readPixels(0, 0, plan.outs, samples, gl.RGBA, gl.FLOAT, pixels);
        const err = gl.getError();
        if (err !== gl.NO_ERROR) throw new Error(`${name}: GL error ${err}`);
        results[name] = Array.from(pixels);
      }
      return results;
    }, plan, sources);
    return { chromium: await browser.version(), variants: out };
  } finally {
    await browser.close().catch(() => {});
    await fs.rm(profile, { recursive: true, force: true }).catch(() => {});
  }
}

async function js(plan) {
  const { SpringDamper, skyGradientProbe } = await import(pathToFileURL(path.join(engine, 'furbake.js')).href);
  const spring = {};
  for (const v of plan.spring) {
    const s = new SpringDamper(3, ...(v.hz !== undefined ? [v.hz, v.ratio] : []));
    spring[v.name] = plan.steps.map(([x, y, z, dt]) => {
      s.step([x, y, z], dt);
      return [...s.value, ...s.rate];
    });
  }
  const sky = {};
  for (const v of plan.sky) {
    const probe = v.args ? skyGradientProbe(v.args) : skyGradientProbe();
    sky[v.name] = probe.sh.coefficients.flatMap((c) => [c.x, c.y, c.z]);
  }
  return { spring, sky };
}

async function main() {
  const args = process.argv.slice(2);
  let chromium = process.env.FURBAKE_CHROMIUM || '/usr/bin/chromium';
  const positional = [];
  for (let i = 0; i < args.length; i++) {
    if (args[i] === '--chromium' && i + 1 < args.length) chromium = args[++i];
    else if (args[i].startsWith('--')) throw new Error(`unknown option ${args[i]}`);
    else positional.push(args[i]);
  }
  const [mode, planFile, outFile] = positional;
  if (!planFile || !outFile) throw new Error('usage: conformance.mjs glsl|js PLAN.json OUT.json');
  const plan = JSON.parse(await fs.readFile(planFile, 'utf8'));
  let result;
  if (mode === 'glsl') result = await glsl(plan, chromium);
  else if (mode === 'js') result = await js(plan);
  else throw new Error(`unknown mode ${mode} (glsl or js)`);
  await fs.writeFile(outFile, JSON.stringify(result));
}

const timer = setTimeout(() => { process.stderr.write('conformance.mjs: timed out after 120 s\n'); process.exit(2); }, 120000);
main().then(() => clearTimeout(timer), (e) => { process.stderr.write(`conformance.mjs: ${e.stack || e.message}\n`); process.exit(1); });
