#!/usr/bin/env python3
"""Write tests/data/box.glb: a unit box of 24 vertices (4 per face: split normals, one UV
square per face) with a 4x4 base colour texture, embedded: a ~1.6 KB input, the "tiny model"
of issue 22 (the noise texture must not dwarf it). Run from anywhere; deterministic bytes.

    python3 tests/data/make_box.py
"""
import json
import os
import struct
import zlib


def png_rgb(w, h, pixels):
    """An 8-bit RGB PNG, unfiltered rows, zlib level 9."""
    raw = b"".join(b"\0" + bytes(c for p in pixels[y * w:(y + 1) * w] for c in p) for y in range(h))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def box():
    pos, nrm, uv, idx = [], [], [], []
    # Each face: its normal axis and sign, and two in-plane axes (right-handed, outward).
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = [0.0, 0.0, 0.0]
            n[axis] = sign
            a, b = (axis + 1) % 3, (axis + 2) % 3
            if sign < 0:
                a, b = b, a
            base = len(pos)
            for (s, t) in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis] = 0.5 * sign
                p[a] = s - 0.5
                p[b] = t - 0.5
                pos.append(p)
                nrm.append(n)
                uv.append([float(s), float(1 - t)])
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return pos, nrm, uv, idx


def main():
    pos, nrm, uv, idx = box()
    tex = png_rgb(4, 4, [((x * 60 + 40) % 256, (y * 50 + 90) % 256, 120) for y in range(4) for x in range(4)])
    parts = [
        b"".join(struct.pack("<3f", *p) for p in pos),
        b"".join(struct.pack("<3f", *n) for n in nrm),
        b"".join(struct.pack("<2f", *t) for t in uv),
        b"".join(struct.pack("<H", i) for i in idx),
        tex,
    ]
    blob, views = b"", []
    for i, data in enumerate(parts):
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
        if i < 3:
            view["target"] = 34962
        elif i == 3:
            view["target"] = 34963
        views.append(view)
        blob += data + b"\0" * (-len(data) % 4)
    doc = {
        "asset": {"version": "2.0", "generator": "furbake tests/data/make_box.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "box"}],
        "meshes": [{"name": "box", "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
            "indices": 3, "material": 0}]}],
        "materials": [{"name": "box", "pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 4, "mimeType": "image/png"}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3",
             "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": 24, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 24, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 36, "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(js) + 8 + len(blob))
    glb += struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(blob), b"BIN\0") + blob
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "box.glb")
    with open(out, "wb") as f:
        f.write(glb)
    print(out, len(glb), "bytes")


if __name__ == "__main__":
    main()
