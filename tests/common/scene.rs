//! A generated glTF scene with everything a user's asset may carry: a node hierarchy with
//! transforms, several meshes and materials (a textured one whose image is an external file, a
//! factor-only one, one whose image is a data URI, with emissive and an extension), a mesh with
//! a morph target and a morph-weight animation, a node animation, a camera, a light
//! (KHR_lights_punctual), a sampler and a lines primitive (no surface: carried, no fur). The
//! buffer is an external `.bin`.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::colour::{linear_to_srgb8, mean_png};

/// The scene's material colours (linear): what the fur of each should take.
pub const RED_FACTOR: [f32; 4] = [1.0, 1.0, 1.0, 1.0];
pub const BLUE_FACTOR: [f32; 4] = [0.1, 0.2, 0.9, 1.0];

/// Positions, normals, UVs and triangle indices of a generated surface.
type Geometry = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[f32; 2]>, Vec<u16>);

/// An axis-aligned box of half size `h`: 24 vertices (split per face) with normals and UVs.
fn boxed(h: f32) -> Geometry {
    let (mut p, mut n, mut t, mut i) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let base = p.len() as u16;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut q = [0.0; 3];
                q[axis] = sign * h;
                q[u] = a * h;
                q[v] = b * h * sign;
                let mut normal = [0.0; 3];
                normal[axis] = sign;
                p.push(q);
                n.push(normal);
                t.push([(a + 1.0) / 2.0, (b + 1.0) / 2.0]);
            }
            i.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (p, n, t, i)
}

fn png(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba(f(x, y)));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// The red image: red with orange stripes (its mean is red-orange).
pub fn red_png() -> Vec<u8> {
    png(16, 16, |x, _| {
        if x % 4 == 0 {
            [255, 140, 0, 255]
        } else {
            [230, 20, 10, 255]
        }
    })
}

/// The green image, embedded as a data URI.
pub fn green_png() -> Vec<u8> {
    png(8, 8, |_, _| [20, 200, 40, 255])
}

/// Each material's colour as a picture shows its fur (sRGB bytes), by material name: the mean
/// of its texture, or its factor.
pub fn material_srgb() -> [(&'static str, [f64; 3]); 3] {
    let blue = BLUE_FACTOR.map(f64::from);
    [
        ("red", mean_png(&red_png())),
        ("blue", linear_to_srgb8([blue[0], blue[1], blue[2]])),
        ("green", mean_png(&green_png())),
    ]
}

/// Appends byte arrays to one buffer, each 4-aligned, as buffer views and accessors.
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn push(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        let at = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.bin.resize(self.bin.len().div_ceil(4) * 4, 0);
        let mut v = json!({"buffer": 0, "byteOffset": at, "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.views.push(v);
        self.views.len() - 1
    }
    fn vec3(&mut self, v: &[[f32; 3]], bounds: bool) -> usize {
        let view = self.push(&f32_bytes(v.iter().flatten()), Some(34962));
        let mut a =
            json!({"bufferView": view, "componentType": 5126, "count": v.len(), "type": "VEC3"});
        if bounds {
            let lo: Vec<f32> = (0..3)
                .map(|c| v.iter().map(|p| p[c]).fold(f32::INFINITY, f32::min))
                .collect();
            let hi: Vec<f32> = (0..3)
                .map(|c| v.iter().map(|p| p[c]).fold(f32::NEG_INFINITY, f32::max))
                .collect();
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }
    fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        let view = self.push(&f32_bytes(v.iter().flatten()), Some(34962));
        self.accessors.push(
            json!({"bufferView": view, "componentType": 5126, "count": v.len(), "type": "VEC2"}),
        );
        self.accessors.len() - 1
    }
    fn scalars(&mut self, v: &[f32]) -> usize {
        let view = self.push(&f32_bytes(v.iter()), None);
        let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        self.accessors.push(
            json!({"bufferView": view, "componentType": 5126, "count": v.len(),
                                   "type": "SCALAR", "min": [lo], "max": [hi]}),
        );
        self.accessors.len() - 1
    }
    fn indices(&mut self, v: &[u16]) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.push(&bytes, Some(34963));
        self.accessors.push(
            json!({"bufferView": view, "componentType": 5123, "count": v.len(), "type": "SCALAR"}),
        );
        self.accessors.len() - 1
    }
}

fn f32_bytes<'a>(v: impl Iterator<Item = &'a f32>) -> Vec<u8> {
    v.flat_map(|f| f.to_le_bytes()).collect()
}

/// Write the scene into `dir` (`scene.gltf`, `scene.bin`, `red.png`); returns the `.gltf`.
pub fn write_textured_scene(dir: &Path) -> PathBuf {
    let mut b = Builder {
        bin: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let (p, n, t, i) = boxed(0.5);
    let (pos, nor, uv, idx) = (
        b.vec3(&p, true),
        b.vec3(&n, false),
        b.vec2(&t),
        b.indices(&i),
    );
    // The morph target of the blue mesh: the top rises.
    let lift: Vec<[f32; 3]> = p
        .iter()
        .map(|q| [0.0, if q[1] > 0.0 { 0.3 } else { 0.0 }, 0.0])
        .collect();
    let target = b.vec3(&lift, true);
    let times = b.scalars(&[0.0, 1.0]);
    let bob = {
        let v: Vec<[f32; 3]> = vec![[1.5, 0.0, 0.0], [1.5, 0.5, 0.0]];
        b.vec3(&v, false)
    };
    let weights = b.scalars(&[0.0, 1.0]);
    let line = b.vec3(&[[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]], true);
    let attributes = json!({"POSITION": pos, "NORMAL": nor, "TEXCOORD_0": uv});
    let green = format!("data:image/png;base64,{}", base64::encode(green_png()));
    let json = json!({
        "asset": {"version": "2.0", "generator": "furbake tests", "copyright": "CC0"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1.0, 0.9, 0.8], "intensity": 20.0, "name": "lamp"}]}},
        "scene": 0,
        "scenes": [{"name": "world", "nodes": [0]}],
        "nodes": [
            {"name": "root", "translation": [0.0, 1.0, 0.0], "children": [1, 2, 3, 4, 5]},
            {"name": "red", "mesh": 0, "translation": [-1.5, 0.0, 0.0], "scale": [0.5, 0.5, 0.5]},
            {"name": "blue", "mesh": 1, "translation": [1.5, 0.0, 0.0],
             "rotation": [0.0, 0.3826834, 0.0, 0.9238795], "weights": [0.0]},
            {"name": "eye", "camera": 0, "translation": [0.0, 0.5, 6.0]},
            {"name": "lamp", "translation": [2.0, 3.0, 2.0],
             "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "guide", "mesh": 2}
        ],
        "cameras": [{"type": "perspective", "name": "eye",
                     "perspective": {"yfov": 0.7, "znear": 0.1, "zfar": 100.0, "aspectRatio": 1.5}}],
        "meshes": [
            {"name": "red_box", "primitives": [{"attributes": attributes, "indices": idx, "material": 0}],
             "extras": {"author": "tests"}},
            {"name": "blue_box", "weights": [0.0], "primitives": [
                {"attributes": attributes, "indices": idx, "material": 1, "targets": [{"POSITION": target}]},
                {"attributes": attributes, "indices": idx, "material": 2, "targets": [{"POSITION": target}]}
            ]},
            {"name": "guide", "primitives": [{"attributes": {"POSITION": line}, "mode": 1}]}
        ],
        "materials": [
            {"name": "red", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                "baseColorFactor": RED_FACTOR, "metallicFactor": 0.0, "roughnessFactor": 0.7},
             "emissiveFactor": [0.1, 0.0, 0.0],
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}},
             "doubleSided": true},
            {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": BLUE_FACTOR,
                "metallicFactor": 0.3}},
            {"name": "green", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}},
             "alphaMode": "MASK", "alphaCutoff": 0.4}
        ],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}],
        "images": [{"uri": "red.png", "name": "red"}, {"uri": green, "name": "green"}],
        "animations": [
            {"name": "bob", "channels": [{"sampler": 0, "target": {"node": 2, "path": "translation"}}],
             "samplers": [{"input": times, "output": bob, "interpolation": "LINEAR"}]},
            {"name": "grow", "channels": [{"sampler": 0, "target": {"node": 2, "path": "weights"}}],
             "samplers": [{"input": times, "output": weights, "interpolation": "LINEAR"}]}
        ],
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"uri": "scene.bin", "byteLength": b.bin.len()}]
    });
    std::fs::write(dir.join("scene.bin"), &b.bin).unwrap();
    std::fs::write(dir.join("red.png"), red_png()).unwrap();
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&json).unwrap()).unwrap();
    path
}

/// The four surfaces of "the fur's colour is what the surface shows" (issue 21): each a glTF
/// whose surface colour comes from somewhere else.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// A white-material box coloured by `COLOR_0`, one colour per face, turned so three
    /// faces face the front camera.
    ColourBox,
    /// A quad whose texture (left half red, right half blue) is shifted half a repeat by
    /// `KHR_texture_transform`: it shows blue on the left, red on the right.
    TransformedQuad,
    /// A quad (MASK, cutoff 0.5) whose texture's alpha is 0 in a central disc of radius
    /// `HOLE_RADIUS`: a hole.
    CutOutPlane,
    /// A white sphere.
    WhiteSphere,
}

/// The cut-out plane's hole radius (the plane is 1 × 1, centred on the origin, facing +Z).
pub const HOLE_RADIUS: f32 = 0.25;

/// The per-face colours of the box (linear), in face order (-X, +X, -Y, +Y, -Z, +Z).
pub const BOX_COLOURS: [[f32; 4]; 6] = [
    [0.8, 0.05, 0.05, 1.0],
    [0.05, 0.6, 0.05, 1.0],
    [0.05, 0.05, 0.8, 1.0],
    [0.7, 0.6, 0.02, 1.0],
    [0.02, 0.5, 0.6, 1.0],
    [0.6, 0.05, 0.6, 1.0],
];

/// An n × n grid quad of size 1 in the XY plane facing +Z: positions, normals, UVs, indices.
fn grid(n: u16) -> Geometry {
    let (mut p, mut nor, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..=n {
        for x in 0..=n {
            let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
            p.push([u - 0.5, 0.5 - v, 0.0]);
            nor.push([0.0, 0.0, 1.0]);
            t.push([u, v]);
        }
    }
    (p, nor, t, grid_triangles(n, n))
}

/// The triangles of a grid of `cols` × `rows` quads whose `(cols + 1) × (rows + 1)` vertices
/// go row by row.
fn grid_triangles(cols: u16, rows: u16) -> Vec<u16> {
    let w = cols + 1;
    let mut i = Vec::new();
    for y in 0..rows {
        for x in 0..cols {
            let a = y * w + x;
            i.extend([a, a + w, a + 1, a + 1, a + w, a + w + 1]);
        }
    }
    i
}

/// A UV sphere of radius 0.5.
fn sphere(seg: u16, rings: u16) -> Geometry {
    let (mut p, mut n, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=seg {
            let phi = 2.0 * std::f32::consts::PI * s as f32 / seg as f32;
            let d = [
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            ];
            p.push(d.map(|c| 0.5 * c));
            n.push(d);
            t.push([s as f32 / seg as f32, r as f32 / rings as f32]);
        }
    }
    (p, n, t, grid_triangles(seg, rings))
}

/// Writes `surface` as `DIR/<name>.glb`-free `.gltf` with an embedded buffer; returns its path.
pub fn write_surface(dir: &Path, surface: Surface) -> PathBuf {
    let mut b = Builder {
        bin: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let (p, n, t, i) = match surface {
        Surface::ColourBox => boxed(0.5),
        Surface::TransformedQuad | Surface::CutOutPlane => grid(24),
        Surface::WhiteSphere => sphere(32, 16),
    };
    let mut attributes = json!({
        "POSITION": b.vec3(&p, true), "NORMAL": b.vec3(&n, false), "TEXCOORD_0": b.vec2(&t)
    });
    let idx = b.indices(&i);
    let mut json = json!({
        "asset": {"version": "2.0", "generator": "furbake tests"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "surface", "mesh": 0}],
        "meshes": [{"name": "surface", "primitives": [{"indices": idx, "material": 0}]}],
        "materials": [{"name": "surface", "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8}}],
    });
    let texture = |json: &mut Value, png: Vec<u8>| {
        let uri = format!("data:image/png;base64,{}", base64::encode(png));
        json["images"] = json!([{"uri": uri, "name": "surface.png"}]);
        json["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728}]);
        json["textures"] = json!([{"source": 0, "sampler": 0}]);
    };
    match surface {
        Surface::ColourBox => {
            // 4 vertices per face, faces in BOX_COLOURS order.
            let colours: Vec<u8> = (0..p.len())
                .flat_map(|v| BOX_COLOURS[v / 4])
                .flat_map(|c| c.to_le_bytes())
                .collect();
            let view = b.push(&colours, Some(34962));
            b.accessors.push(
                json!({"bufferView": view, "componentType": 5126, "count": p.len(), "type": "VEC4"}),
            );
            attributes["COLOR_0"] = json!(b.accessors.len() - 1);
            json["nodes"][0]["rotation"] = json!([0.239118, 0.369644, -0.099046, 0.892399]);
        }
        Surface::TransformedQuad => {
            texture(
                &mut json,
                png(16, 16, |x, _| {
                    if x < 8 {
                        [230, 20, 20, 255]
                    } else {
                        [20, 20, 230, 255]
                    }
                }),
            );
            json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({
                "index": 0,
                "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0]}}
            });
            json["extensionsUsed"] = json!(["KHR_texture_transform"]);
        }
        Surface::CutOutPlane => {
            let size = 64u32;
            texture(
                &mut json,
                png(size, size, |x, y| {
                    let (u, v) = (
                        (x as f32 + 0.5) / size as f32,
                        (y as f32 + 0.5) / size as f32,
                    );
                    let inside = (u - 0.5).hypot(v - 0.5) < HOLE_RADIUS;
                    [200, 200, 200, if inside { 0 } else { 255 }]
                }),
            );
            json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0});
            json["materials"][0]["alphaMode"] = json!("MASK");
            json["materials"][0]["alphaCutoff"] = json!(0.5);
            json["materials"][0]["doubleSided"] = json!(true);
        }
        Surface::WhiteSphere => {}
    }
    json["meshes"][0]["primitives"][0]["attributes"] = attributes;
    json["accessors"] = json!(b.accessors);
    json["bufferViews"] = json!(b.views);
    json["buffers"] = json!([{
        "uri": format!("data:application/octet-stream;base64,{}", base64::encode(&b.bin)),
        "byteLength": b.bin.len()
    }]);
    let path = dir.join(format!("{surface:?}.gltf"));
    std::fs::write(&path, serde_json::to_vec_pretty(&json).unwrap()).unwrap();
    path
}
