// furbake's web viewer (viewer.html): loads a baked file with three.js's GLTFLoader, gives its
// fur furbake's material (applyFur), and shows it the way `furbake view` does: the same
// default camera, sun, sky and tone curve, so the two agree picture for picture.
//
// Query: ?file=URL  size=WxH  camera=AZ,EL[,DIST]  light=AZ,EL  set=NAME=VALUE (repeatable)
//        motion=none|demo|orbit  animation=NAME|none  time=SECONDS  exposure=X  skin=keep|furbake
//        blend=blend|alpha-test|a2c  fins=on|off|only  lod=auto|N  preserve_length=1  test=1
//        blending=linear|srgb (srgb: three.js's default canvas, blending the sRGB bytes)
// With test=1 nothing animates by itself: window.furbakeViewer is driven by the caller
// (tests/three_port.rs through tests/three/run.mjs).
//
// The first picture of ?file= (benches/three.rs) is timed with performance marks, each from the
// navigation's start: furbake:modules (this module runs: three.js and the addons fetched and
// compiled), furbake:gltf (GLTFLoader has the file: fetched, parsed, meshopt-decoded),
// furbake:loaded (the fur applied, its levels of detail assembled, the view framed),
// furbake:first-frame-submitted (the animation loop's first render() after that returned:
// shader compiles, buffer uploads and the draw calls issued) and furbake:first-frame (that
// frame finished: one pixel read back). state.firstFrame keeps that render's calls and triangles.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
// EXT_meshopt_compression (`furbake bake --compress`) decodes with three.js's own decoder.
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import GUI from 'lil-gui';
import {
  applyFur, PARAMS, skyGradientProbe, useFurbakeToneMapping, useLinearBlending, directionFromAngles, VIEWER_LIGHT, technique, THREE_ATTRIBUTES, format,
} from 'furbake-three';

performance.mark('furbake:modules');
const q = new URLSearchParams(location.search);
const TEST = q.get('test') === '1';
const errorBox = document.getElementById('error');

function floats(text, name, min, max) {
  const v = text.split(',').map(Number);
  if (v.length < min || v.length > max || !v.every(Number.isFinite)) throw new Error(`${name}=${text}: expected ${min}..${max} numbers`);
  return v;
}

const fixedSize = q.get('size') ? floats(q.get('size').replace(/x/i, ','), 'size', 2, 2) : null;
// Alpha to coverage needs a multisampled canvas (blend=a2c at load).
const renderer = new THREE.WebGLRenderer({ antialias: q.get('blend') === 'a2c', preserveDrawingBuffer: true, alpha: false });
renderer.setPixelRatio(fixedSize ? 1 : window.devicePixelRatio);
renderer.info.autoReset = false;
document.body.appendChild(renderer.domElement);
// furbake view: clear colour (0.02, 0.02, 0.025) linear, Narkowicz ACES, exposure 1.
renderer.setClearColor(new THREE.Color().setRGB(0.02, 0.02, 0.025, THREE.LinearSRGBColorSpace), 1);
useFurbakeToneMapping(renderer, q.get('exposure') ? Number(q.get('exposure')) : 1);
// furbake view blends in linear light (an sRGB target): so does the page, where the browser can.
// Not for alpha to coverage, which does not blend: Chromium's multisampled sRGB buffer resolved
// further from the viewer's picture (luminance RMSE 0.111 / 0.071 against 0.089 / 0.048).
const linearBlending = q.get('blending') !== 'srgb' && q.get('blend') !== 'a2c' && useLinearBlending(renderer);

const scene = new THREE.Scene();
scene.add(skyGradientProbe());
const sun = new THREE.DirectionalLight(new THREE.Color().setRGB(...VIEWER_LIGHT.colour, THREE.LinearSRGBColorSpace), Math.PI);
scene.add(sun, sun.target);
const lightAngles = q.get('light') ? floats(q.get('light'), 'light', 2, 2) : [VIEWER_LIGHT.azimuth, VIEWER_LIGHT.elevation];

const camera = new THREE.PerspectiveCamera(technique.CAMERA_FOV_Y_DEG, 1, 0.01, 100);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enabled = !TEST;

const state = {
  gltf: null, root: null, fur: null, mixer: null, action: null, clips: [],
  frame: { centre: new THREE.Vector3(), radius: 1 }, motion: q.get('motion') || 'none', time: 0,
  animation: q.get('animation'), gui: null, params: {}, options: {
    skin: q.get('skin') || 'keep', blend: q.get('blend') || 'blend', fins: q.get('fins') || 'on',
    lod: q.get('lod') && q.get('lod') !== 'auto' ? Number(q.get('lod')) : 'auto',
    preserveLength: q.get('preserve_length') === '1', finPower: 4,
  },
  camera: { azimuth: technique.CAMERA_AZIMUTH_DEG, elevation: technique.CAMERA_ELEVATION_DEG, distance: null },
};
for (const s of q.getAll('set')) {
  const i = s.indexOf('=');
  if (i < 0) throw new Error(`set=${s}: expected NAME=VALUE`);
  const name = s.slice(0, i).trim();
  const value = s.slice(i + 1);
  state.params[name] = value.includes(',') ? floats(value, name, 3, 3) : Number(value);
}
if (q.get('camera')) {
  const [az, el, d] = floats(q.get('camera'), 'camera', 2, 3);
  Object.assign(state.camera, { azimuth: az, elevation: el, distance: d ?? null });
}

// Below this page width the panel starts closed: open, it would cover a third of the page.
const NARROW_PAGE_PX = 1000;

function resize() {
  const [w, h] = fixedSize || [window.innerWidth, window.innerHeight];
  renderer.setSize(w, h, !fixedSize);
  camera.aspect = w / h;
  frameBesidePanel();
}

// The open panel sits over the page's right edge: the view is shifted by half its width so the
// model is centred in the part of the page the panel leaves free, and zoomed out (never in)
// where the model, as the page frames it, is wider than that part (a narrow, tall page). The
// field of view stays; the picture keeps its size. Closed, the view is furbake view's.
function frameBesidePanel() {
  const [w, h] = fixedSize || [window.innerWidth, window.innerHeight];
  // What the panel covers: from its left edge to the page's right (it keeps a margin there).
  const panel = state.gui && !state.gui._closed ? w - state.gui.domElement.getBoundingClientRect().left : 0;
  camera.zoom = 1;
  if (panel > 0 && panel < w) camera.setViewOffset(w, h, panel / 2, 0, w, h);
  else camera.clearViewOffset();
  camera.updateProjectionMatrix();
  if (!(panel > 0 && panel < w) || !state.fur) return;
  // Zoom scales the picture about its centre, now at free / 2: fit the model's horizontal
  // extent on screen (its fur's vertices, a sample, as posed now) with a margin.
  const free = w - panel;
  const centre = free / 2;
  const margin = 8;
  const [lo, hi] = screenExtentX(w);
  let zoom = 1;
  if (hi > centre) zoom = Math.min(zoom, (free - margin - centre) / (hi - centre));
  if (lo < centre) zoom = Math.min(zoom, (centre - margin) / (centre - lo));
  camera.zoom = Math.max(zoom, 0.05);
  camera.updateProjectionMatrix();
}

// The leftmost and rightmost screen x (px) of the fur meshes' vertices, at most 4096 a mesh.
function screenExtentX(w) {
  camera.updateMatrixWorld();
  const v = new THREE.Vector3();
  let lo = Infinity;
  let hi = -Infinity;
  for (const m of state.fur.meshes) {
    const n = m.geometry.attributes[THREE_ATTRIBUTES.POSITION].count;
    const step = Math.max(1, Math.floor(n / 4096));
    for (let i = 0; i < n; i += step) {
      m.getVertexPosition(i, v).applyMatrix4(m.matrixWorld).project(camera);
      if (v.z > 1) continue; // behind the camera
      const x = ((v.x + 1) / 2) * w;
      lo = Math.min(lo, x);
      hi = Math.max(hi, x);
    }
  }
  return [lo, hi];
}
window.addEventListener('resize', resize);
resize();

// The object's path (crates/furbake-viewer/src/motion.rs object_state), sized to the model.
function objectPosition(mode, t, scale) {
  if (mode === 'demo') {
    const s = ((1 - Math.cos(0.5 * Math.PI * t)) / Math.PI) * scale;
    return new THREE.Vector3(s, s, 0);
  }
  if (mode === 'orbit') {
    const w = (2 * Math.PI) / 4;
    const r = 0.5 * scale;
    return new THREE.Vector3(r * Math.cos(w * t) - r, 0, r * Math.sin(w * t));
  }
  return new THREE.Vector3();
}

// camera.rs OrbitCamera: framing (technique.js's CAMERA_*: furbake-technique's scene.rs), the camera
// following the object. Placed from state.camera unless the user has orbited.
function placeCamera() {
  const { centre, radius } = state.frame;
  const d = state.camera.distance ?? technique.CAMERA_DISTANCE_RADII * Math.max(radius, 1e-3);
  const target = centre.clone().add(objectPosition(state.motion, state.time, radius));
  camera.up.set(0, Math.abs(state.camera.elevation) > 89 ? 0 : 1, Math.abs(state.camera.elevation) > 89 ? 1 : 0);
  camera.position.copy(target).addScaledVector(directionFromAngles(state.camera.azimuth, state.camera.elevation), d);
  camera.near = Math.max(d * 0.01, 1e-4);
  camera.far = d * 10 + 1;
  camera.updateProjectionMatrix();
  camera.lookAt(target);
  controls.target.copy(target);
  sun.position.copy(target).addScaledVector(directionFromAngles(...lightAngles), d);
  sun.target.position.copy(target);
}

function applyOptions() {
  if (state.fur) state.fur.dispose();
  state.fur = applyFur(state.root, { gltf: state.gltf, params: state.params, ...state.options });
  return state.fur.ready;
}

async function load(url) {
  errorBox.textContent = '';
  if (state.root) {
    scene.remove(state.root);
    state.fur?.dispose();
  }
  const gltf = await new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).loadAsync(url);
  performance.mark('furbake:gltf');
  state.gltf = gltf;
  state.root = gltf.scene;
  state.base = gltf.scene.position.clone();
  scene.add(gltf.scene);
  gltf.scene.updateMatrixWorld(true);
  await applyOptions();
  if (state.fur.materials.length === 0) throw new Error(`${url}: no furbake fur primitive (no material with extras.${format.EXTRAS_KEY})`);
  // The viewer frames the fur primitive's vertices (every shell) where the scene puts them: a
  // skinned one posed by its skeleton at rest (three's skinned bounding box), so a file whose
  // mesh units differ from the scene's (gltfpack's quantized skins) is framed as it is drawn.
  const box = new THREE.Box3();
  for (const m of state.fur.meshes) {
    m.geometry.computeBoundingBox();
    if (m.isSkinnedMesh) m.computeBoundingBox();
    box.union((m.isSkinnedMesh ? m.boundingBox : m.geometry.boundingBox).clone().applyMatrix4(m.matrixWorld));
  }
  state.frame = { centre: box.getCenter(new THREE.Vector3()), radius: box.getSize(new THREE.Vector3()).length() * 0.5 };
  state.clips = gltf.animations;
  state.mixer = state.clips.length ? new THREE.AnimationMixer(gltf.scene) : null;
  // Like furbake view: the first animation unless animation=none or a name is given.
  const wanted = state.animation ?? (state.clips[0] ? state.clips[0].name : 'none');
  setAnimation(wanted);
  state.time = 0;
  placeCamera();
  if (!TEST) buildGui();
  frameBesidePanel();
  return describe();
}

function setAnimation(name) {
  state.animation = name;
  if (!state.mixer) return;
  state.mixer.stopAllAction();
  state.action = null;
  if (name === 'none') return;
  const clip = state.clips.find((c) => c.name === name) || state.clips.find((c) => c.name.toLowerCase() === String(name).toLowerCase()) || state.clips[Number(name)];
  if (!clip) throw new Error(`no animation \`${name}\`; this file has ${state.clips.map((c) => c.name).join(', ') || 'none'}`);
  state.action = state.mixer.clipAction(clip).play();
}

// One frame of motion: the path, the animation, then the fur's springs.
function step(dt) {
  state.time += dt;
  state.root.position.copy(state.base).add(objectPosition(state.motion, state.time, state.frame.radius));
  if (state.mixer) state.mixer.update(dt);
  state.root.updateMatrixWorld(true);
  state.fur.update(dt);
}

// Advances to absolute time t in 1/60 s steps (as `furbake view --time T`).
function advanceTo(t) {
  const FRAME = 1 / 60;
  while (state.time + FRAME <= t + 1e-9) step(FRAME);
  if (t > state.time) step(t - state.time);
}

function render() {
  renderer.info.reset();
  renderer.render(scene, camera);
  return { calls: renderer.info.render.calls, triangles: renderer.info.render.triangles };
}

function describe() {
  return {
    furPrimitives: state.fur.materials.length,
    linearBlending,
    meshes: state.fur.parts.map(({ mesh: m, skinMaterial, colour }) => ({
      name: m.name, skinned: !!m.isSkinnedMesh, vertices: m.geometry.attributes[THREE_ATTRIBUTES.POSITION].count, indices: m.geometry.index?.count,
      skinMaterial: skinMaterial ? skinMaterial.name : null, colour,
    })),
    animations: state.clips.map((c) => c.name),
    levels: state.fur.levels(),
    frame: { centre: state.frame.centre.toArray(), radius: state.frame.radius },
  };
}

function buildGui() {
  state.gui?.destroy();
  const gui = new GUI({ title: 'furbake' });
  state.gui = gui;
  if (window.innerWidth < NARROW_PAGE_PX) gui.close();
  gui.onOpenClose((changed) => { if (changed === gui) frameBesidePanel(); });
  const m0 = state.fur.materials[0];
  const params = gui.addFolder('shader_defaults');
  const values = {};
  // The fur's colour: each part's material (version 2) or base_colour for all.
  const colour = { source: state.params.base_colour === undefined && state.fur.parts.some((p) => p.colour === 'material') ? 'material' : 'base_colour' };
  let sourceControl = null;
  for (const [name, p] of Object.entries(PARAMS)) {
    const v = m0.getParam(name);
    if (p.type === 'f') {
      values[name] = v;
      const len = m0.uniforms.fb_fur_length.value || 1;
      let [lo, hi] = p.range;
      if (p.scale === 'length') [lo, hi] = [lo * 10 * len, hi * 10 * len];
      lo = Math.min(lo, v);
      hi = Math.max(hi, v);
      params.add(values, name, lo, hi).onChange((x) => { state.params[name] = x; state.fur.setParam(name, x); });
    } else if (p.type === 'c') {
      // The parameter is linear; the swatch shows (and takes) it as an sRGB hex colour.
      values[name] = `#${new THREE.Color().setRGB(...v, THREE.LinearSRGBColorSpace).getHexString()}`;
      params.addColor(values, name).onChange((hex) => {
        const c = new THREE.Color(hex);
        state.params[name] = [c.r, c.g, c.b];
        state.fur.setParam(name, state.params[name]);
        // Choosing base_colour overrides the parts' material colours.
        if (name === 'base_colour') { colour.source = 'base_colour'; sourceControl?.updateDisplay(); }
      });

    } else {
      const folder = params.addFolder(name).close();
      values[name] = { x: v[0], y: v[1], z: v[2] };
      for (const axis of ['x', 'y', 'z']) {
        folder.add(values[name], axis, -1, 1, 2).onChange(() => {
          const w = values[name];
          state.params[name] = [w.x, w.y, w.z];
          state.fur.setParam(name, state.params[name]);
        });
      }
    }
  }
  const view = gui.addFolder('view');
  const o = state.options;
  sourceControl = view.add(colour, 'source', ['material', 'base_colour']).name('fur colour').onChange((s) => {
    if (s === 'base_colour' && state.params.base_colour === undefined) state.params.base_colour = m0.getParam('base_colour');
    if (s === 'material') delete state.params.base_colour;
    state.fur.setColourSource(s);
  });
  const reapply = () => applyOptions().catch(showError);
  view.add(o, 'blend', ['blend', 'alpha-test', 'a2c']).onChange(reapply);
  view.add(o, 'fins', ['on', 'off', 'only']).onChange(reapply);
  view.add(o, 'finPower', 0.5, 16).onChange(reapply);
  // Levels: version 2 lists them per fur primitive, version 1 per file.
  const levels = new Set([0]);
  for (const m of state.gltf.parser.json.meshes || []) {
    const f = m.extras?.furbake;
    const lists = Array.isArray(f?.primitives) ? f.primitives.map((p) => p.lods) : [f?.lods];
    for (const l of lists) for (const x of l || []) levels.add(x.level);
  }
  view.add(o, 'lod', ['auto', ...[...levels].sort((a, b) => a - b)]).onChange(reapply);
  view.add(o, 'preserveLength').onChange(reapply);
  view.add(o, 'skin', ['keep', 'furbake']).onChange(reapply);
  const tone = { exposure: renderer.toneMappingExposure };
  view.add(tone, 'exposure', 0.1, 4).onChange((x) => { renderer.toneMappingExposure = x; });
  const motion = { path: state.motion, animation: state.animation ?? 'none', paused: false };
  view.add(motion, 'path', ['none', 'demo', 'orbit']).name('motion path').onChange((m) => { state.motion = m; state.time = 0; });
  if (state.clips.length) view.add(motion, 'animation', ['none', ...state.clips.map((c) => c.name)]).onChange((a) => setAnimation(a));
  view.add(motion, 'paused');
  state.motionUi = motion;
}

function showError(e) {
  errorBox.textContent = String(e && e.message ? e.message : e);
  console.error(e);
}

// Drag and drop: a .glb (or a self-contained .gltf) from the desktop.
window.addEventListener('dragover', (e) => { e.preventDefault(); document.body.classList.add('dragging'); });
window.addEventListener('dragleave', () => document.body.classList.remove('dragging'));
window.addEventListener('drop', (e) => {
  e.preventDefault();
  document.body.classList.remove('dragging');
  const file = e.dataTransfer.files[0];
  if (!file) return;
  const url = URL.createObjectURL(file);
  load(url).catch(showError).finally(() => URL.revokeObjectURL(url));
});

// The test interface (and a console handle for users).
window.furbakeViewer = {
  THREE, scene, camera, renderer, state, load, step, advanceTo, render, describe, placeCamera, setAnimation,
  setCamera(az, el, dist = null) { Object.assign(state.camera, { azimuth: az, elevation: el, distance: dist }); placeCamera(); },
  setParam(name, value) { state.params[name] = value; state.fur.setParam(name, value); },
  setMotion(mode) { state.motion = mode; },
  /** Shows or hides the fur primitives (the skin-only reference). */
  showFur(on) { for (const m of state.fur.meshes) m.visible = on; },
  async reapply(options) { Object.assign(state.options, options); await applyOptions(); },
  capture() { render(); return renderer.domElement.toDataURL('image/png'); },
};

const file = q.get('file');
const loaded = file ? load(file) : Promise.resolve(null);
loaded.then(() => {
  if (file && q.get('time')) advanceTo(Number(q.get('time')));
  if (file) placeCamera();
  if (file) {
    performance.mark('furbake:loaded');
    state.firstFrame = 'pending';
  }
  window.furbakeReady = true;
}).catch((e) => { showError(e); window.furbakeReady = `error: ${e.message}`; });

if (!TEST) {
  const timer = new THREE.Timer();
  timer.connect(document);
  controls.addEventListener('start', () => { state.userCamera = true; });
  renderer.setAnimationLoop(() => {
    timer.update();
    const dt = Math.min(timer.getDelta(), 0.1);
    if (state.root && !(state.motionUi && state.motionUi.paused)) {
      const before = objectPosition(state.motion, state.time, state.frame.radius);
      step(dt);
      // The camera travels with the object, as in furbake view.
      const moved = objectPosition(state.motion, state.time, state.frame.radius).sub(before);
      camera.position.add(moved);
      controls.target.add(moved);
    }
    controls.update();
    const frame = render();
    if (state.firstFrame === 'pending') {
      performance.mark('furbake:first-frame-submitted');
      const gl = renderer.getContext();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      performance.mark('furbake:first-frame');
      state.firstFrame = frame;
    }
  });
}
