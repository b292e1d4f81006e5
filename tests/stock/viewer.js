// furbake stock viewer: loads a GLB with three.js's stock GLTFLoader and renders it with the
// materials the loader makes (MeshStandardMaterial; MASK = alphaTest, COLOR_0 = vertex colours),
// no custom shader. Renders one PNG per mode and publishes them as window.__furbake:
//   stock   the file as any three.js app would show it
//   skin    the fur primitive hidden (the skin silhouette)
//   opaque  the fur material forced to alphaMode OPAQUE (every shell a solid sheet: the control)
//   nofade  control: COLOR_0 ignored (vertexColors off), i.e. a bake without the per-shell alpha fade
//   nomip   diagnostic, not stock: the fur's noise texture sampled without mipmaps (LINEAR)
//   only:M  the fur primitives whose skin material is named M, alone (skins and other fur hidden)
// The camera is orthographic, so distances in pixels are mesh distances times px_per_unit.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
// three.js's own decoder for EXT_meshopt_compression (`furbake bake --compress`), registered as
// a three.js user registers it.
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';

// Background: pure blue, far from every fur / skin colour, so coverage is "pixel != background".
const BACKGROUND = [0, 0, 255];

const VIEWS = {
  front: { dir: [0, 0, 1], up: [0, 1, 0] },
  back: { dir: [0, 0, -1], up: [0, 1, 0] },
  side: { dir: [1, 0, 0], up: [0, 1, 0] },
  left: { dir: [-1, 0, 0], up: [0, 1, 0] },
  top: { dir: [0, 1, 0], up: [0, 0, -1] },
};

async function main() {
  const q = new URLSearchParams(location.search);
  const file = q.get('file');
  if (!file) throw new Error('no ?file=');
  const size = parseInt(q.get('size') || '512', 10);
  const modes = (q.get('modes') || 'stock').split(',').filter(Boolean);
  const viewName = q.get('view') || 'front';
  const view = VIEWS[viewName];
  if (!view) throw new Error(`unknown view ${viewName}`);
  const margin = parseFloat(q.get('margin') || '1.05');

  const canvas = document.createElement('canvas');
  document.body.appendChild(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, alpha: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(size, size, false);
  renderer.setClearColor(new THREE.Color().setRGB(...BACKGROUND.map((c) => c / 255), THREE.SRGBColorSpace), 1);
  const gl = renderer.getContext();
  const glInfo = {
    webgl2: renderer.capabilities.isWebGL2 !== false,
    renderer: gl.getParameter(gl.RENDERER),
    version: gl.getParameter(gl.VERSION),
  };

  const gltf = await new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).loadAsync(file);
  const scene = new THREE.Scene();
  scene.add(gltf.scene);
  scene.updateMatrixWorld(true);

  // The fur primitives: those whose material carries extras.furbake (FORMAT.md; version 2 names
  // them furbake_fur_<skin material>, version 1 furbake_fur).
  const fur = [];
  const skin = [];
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    if (o.material && o.material.userData && o.material.userData.furbake) fur.push(o);
    else skin.push(o);
  });
  if (fur.length === 0) throw new Error('no mesh whose material has extras.furbake');
  // Version 2: each fur material names its skin's material (extras.furbake.skin_material).
  const materialDefs = gltf.parser.json.materials || [];
  const skinMaterialOf = (m) => {
    const i = m.material.userData.furbake.skin_material;
    return Number.isInteger(i) && materialDefs[i] ? materialDefs[i].name ?? String(i) : null;
  };
  const furMaterials = [...new Set(fur.map((m) => m.material))];
  const materialInfo = furMaterials.map((m) => ({
    name: m.name, colour: m.color.toArray(), type: m.type, alphaTest: m.alphaTest, transparent: m.transparent, side: m.side,
    vertexColors: m.vertexColors, hasMap: !!m.map, isShaderMaterial: !!m.isShaderMaterial,
    mapMinFilter: m.map ? m.map.minFilter : null, mapMipmaps: m.map ? m.map.generateMipmaps : null,
  }));
  const skinInfo = [...new Set(skin.map((m) => m.material))].map((m) => ({ type: m.type, name: m.name }));

  // furbake extras of the first baked mesh: version 2's `length` is in scene units (each
  // primitive entry has its own in mesh units), version 1's in mesh units.
  const meshDefs = gltf.parser.json.meshes || [];
  const extras = (meshDefs.find((m) => m.extras && m.extras.furbake) || {}).extras;
  const furbake = extras ? extras.furbake : null;
  const version = furbake ? furbake.format_version ?? 1 : null;
  const worldScale = version >= 2 ? 1 : fur[0].matrixWorld.getMaxScaleOnAxis();

  // Orthographic camera along the view direction, framing the whole bake (fur included).
  const box = new THREE.Box3().setFromObject(gltf.scene, true);
  const center = box.getCenter(new THREE.Vector3());
  const dir = new THREE.Vector3(...view.dir).normalize();
  const up = new THREE.Vector3(...view.up);
  const radius = box.getSize(new THREE.Vector3()).length() / 2;
  const camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.001, 1);
  camera.position.copy(center).addScaledVector(dir, radius * 3);
  camera.up.copy(up);
  camera.lookAt(center);
  camera.updateMatrixWorld(true);
  let half = 0;
  const inv = camera.matrixWorldInverse;
  for (let i = 0; i < 8; i++) {
    const p = new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z);
    p.applyMatrix4(inv);
    half = Math.max(half, Math.abs(p.x), Math.abs(p.y));
  }
  half *= margin;
  Object.assign(camera, { left: -half, right: half, top: half, bottom: -half, near: radius * 0.5, far: radius * 6 });
  camera.updateProjectionMatrix();
  const pxPerUnit = size / (2 * half);

  // Simple lighting: ambient plus one directional light from the camera's upper left.
  scene.add(new THREE.AmbientLight(0xffffff, 1.0));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  const right = new THREE.Vector3().crossVectors(up, dir).normalize();
  sun.position.copy(center).addScaledVector(dir, radius * 3).addScaledVector(up, radius * 2).addScaledVector(right, -radius * 2);
  sun.target.position.copy(center);
  scene.add(sun, sun.target);

  const saved = furMaterials.map((m) => ({
    m, alphaTest: m.alphaTest, transparent: m.transparent, map: m.map, vertexColors: m.vertexColors,
    minFilter: m.map && m.map.minFilter, generateMipmaps: m.map && m.map.generateMipmaps,
  }));
  let noMip = null;
  const apply = (mode) => {
    for (const s of saved) {
      Object.assign(s.m, {
        alphaTest: s.alphaTest, transparent: s.transparent, map: s.map, vertexColors: s.vertexColors, needsUpdate: true,
      });
    }
    for (const m of fur) m.visible = true;
    for (const m of skin) m.visible = true;
    if (mode === 'skin') for (const m of fur) m.visible = false;
    else if (mode.startsWith('only:')) {
      const name = mode.slice('only:'.length);
      for (const m of skin) m.visible = false;
      for (const m of fur) m.visible = skinMaterialOf(m) === name;
      if (!fur.some((m) => m.visible)) throw new Error(`${mode}: no fur primitive whose skin material is ${name}`);
    }
    else if (mode === 'opaque') for (const s of saved) Object.assign(s.m, { alphaTest: 0, transparent: false, needsUpdate: true });
    else if (mode === 'nofade') for (const s of saved) Object.assign(s.m, { vertexColors: false, needsUpdate: true });
    else if (mode === 'nomip') {
      for (const s of saved) {
        if (!s.map) continue;
        noMip = noMip || s.map.clone();
        Object.assign(noMip, { minFilter: THREE.LinearFilter, generateMipmaps: false, needsUpdate: true });
        Object.assign(s.m, { map: noMip, needsUpdate: true });
      }
    } else if (mode !== 'stock') throw new Error(`unknown mode ${mode}`);
  };

  const images = {};
  const timings = {};
  for (const mode of modes) {
    apply(mode);
    const t0 = performance.now();
    renderer.render(scene, camera);
    gl.finish();
    timings[mode] = Math.round(performance.now() - t0);
    images[mode] = canvas.toDataURL('image/png');
  }
  apply('stock');
  const parts = fur.map((m) => ({ name: m.name, material: m.material.name, skin_material: skinMaterialOf(m) }));

  return {
    ok: true,
    size, modes, view: viewName, background: BACKGROUND, gl: glInfo, timings_ms: timings,
    camera: {
      type: 'orthographic', center: center.toArray(), dir: dir.toArray(), up: up.toArray(),
      half_extent: half, px_per_unit: pxPerUnit,
      // world point -> pixel: centre at (size/2, size/2), x along `right`, y down along -up.
      right: right.toArray(),
    },
    fur_materials: materialInfo,
    fur_parts: parts,
    skin_materials: skinInfo,
    furbake,
    world_scale: worldScale,
    fur_length_px: furbake ? furbake.length * worldScale * pxPerUnit : null,
    images,
  };
}

main().then(
  (r) => { window.__furbake = r; },
  (e) => { window.__furbake = { ok: false, error: String(e && e.stack || e) }; },
);
