// Writes a copy of a glTF whose PNG and JPEG textures are KTX2 (Basis Universal, UASTC), with
// KHR_texture_basisu, as `gltf-transform uastc` would (that command needs KTX-Software's toktx,
// which Debian does not package; ktx2-encoder runs basis_universal's own encoder in WASM).
// Usage: node ktx2.mjs IN OUT
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { ktx2 } from 'ktx2-encoder/gltf-transform';
import sharp from 'sharp';

const [input, output] = process.argv.slice(2);
const io = new NodeIO().registerExtensions(ALL_EXTENSIONS);
const document = await io.read(input);
const imageDecoder = async (buffer) => {
  const { data, info } = await sharp(buffer).ensureAlpha().raw().toBuffer({ resolveWithObject: true });
  return { data: new Uint8Array(data), width: info.width, height: info.height };
};
await document.transform(ktx2({ isUASTC: true, generateMipmap: false, imageDecoder }));
await io.write(output, document);
