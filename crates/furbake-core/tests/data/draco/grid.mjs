// A 20 x 15 vertex grid with every attribute kind glTF's Draco extension carries; the Rust
// test (crates/furbake-core/src/load/draco.rs, `grid`) rebuilds the same mesh from the same formulas.
import { Document, NodeIO } from '@gltf-transform/core';
const W = 20, H = 15, f = Math.fround;
const n = W * H;
const pos = new Float32Array(n * 3), nor = new Float32Array(n * 3), uv = new Float32Array(n * 2);
const col = new Uint8Array(n * 4), jnt = new Uint8Array(n * 4), wgt = new Float32Array(n * 4);
const heat = new Float32Array(n);
for (let j = 0; j < H; j++) for (let i = 0; i < W; i++) {
  const v = j * W + i;
  pos.set([i / (W - 1), j / (H - 1), ((i * j) % 5) / 8], v * 3);
  const [a, b, c] = [i - 9.5, j - 7, 10], l = Math.sqrt(a * a + b * b + c * c);
  nor.set([a / l, b / l, c / l], v * 3);
  uv.set([i / (W - 1), 1 - j / (H - 1)], v * 2);
  col.set([i * 13, j * 17, (i + j) * 5, 255], v * 4);
  jnt.set([i % 4, j % 5, (i + j) % 7, 9], v * 4);
  wgt.set([i / 38, 0.5 - i / 38, 0.25, 0.25], v * 4);
  heat[v] = (i * j) / 100;
}
const idx = [];
for (let j = 0; j + 1 < H; j++) for (let i = 0; i + 1 < W; i++) {
  const a = j * W + i, b = a + 1, c = a + W, d = c + 1;
  idx.push(a, b, c, b, d, c);
}
const doc = new Document();
const buf = doc.createBuffer();
const acc = (type, array, normalized = false) =>
  doc.createAccessor().setType(type).setArray(array).setNormalized(normalized).setBuffer(buf);
const prim = doc.createPrimitive()
  .setAttribute('POSITION', acc('VEC3', pos))
  .setAttribute('NORMAL', acc('VEC3', nor))
  .setAttribute('TEXCOORD_0', acc('VEC2', uv))
  .setAttribute('COLOR_0', acc('VEC4', col, true))
  .setAttribute('JOINTS_0', acc('VEC4', jnt))
  .setAttribute('WEIGHTS_0', acc('VEC4', wgt))
  .setAttribute('_HEAT', acc('SCALAR', heat))
  .setIndices(acc('SCALAR', new Uint16Array(idx)));
const mesh = doc.createMesh('grid').addPrimitive(prim);
doc.createScene().addChild(doc.createNode('grid').setMesh(mesh));
await new NodeIO().write(process.argv[2], doc);
