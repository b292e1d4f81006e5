//! The glTF JSON that describes a [`BakedAsset`]'s buffer (FORMAT.md): accessors per
//! attribute shared by the skin and fur primitives, the two materials, the noise texture.

use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use json::{accessor, buffer, material, mesh, texture, Index};

use crate::bake::{layout::Range, BakedAsset};
use crate::format::{
    Attribute, Component, ALPHA_CUTOFF, BASE_COLOUR_TEXTURE, FUR_MATERIAL, KHR_MESH_QUANTIZATION,
    NOISE_TEXTURE, SKIN_MATERIAL,
};

/// Where the buffer and the image live.
pub enum Storage<'a> {
    /// GLB: the buffer is the BIN chunk, the image a buffer view.
    Glb,
    /// `.gltf`: external `.bin` and `.png` files, by relative URI.
    External {
        bin_uri: &'a str,
        png_uri: &'a str,
        albedo_uri: &'a str,
    },
}

fn raw(json: String) -> json::Extras {
    Some(json::extras::RawValue::from_string(json).expect("serde_json output is valid JSON"))
}

fn view(
    root: &mut json::Root,
    range: Range,
    target: Option<buffer::Target>,
    name: &str,
) -> Index<buffer::View> {
    root.push(buffer::View {
        buffer: Index::new(0),
        byte_length: USize64(range.len as u64),
        byte_offset: Some(USize64(range.offset as u64)),
        byte_stride: None,
        name: Some(name.to_string()),
        target: target.map(Valid),
        extensions: None,
        extras: None,
    })
}

fn component(c: Component) -> accessor::ComponentType {
    match c {
        Component::F32 => accessor::ComponentType::F32,
        Component::U16 => accessor::ComponentType::U16,
        Component::U32 => accessor::ComponentType::U32,
        Component::I8 => accessor::ComponentType::I8,
        Component::U8 => accessor::ComponentType::U8,
        Component::I16 => accessor::ComponentType::I16,
    }
}

fn dimensions(n: usize) -> accessor::Type {
    match n {
        1 => accessor::Type::Scalar,
        2 => accessor::Type::Vec2,
        3 => accessor::Type::Vec3,
        _ => accessor::Type::Vec4,
    }
}

/// An image (a buffer view of `range`, or an external `uri`), its REPEAT sampler and texture.
fn push_texture(
    root: &mut json::Root,
    name: &str,
    range: Range,
    mime_type: &str,
    uri: Option<&str>,
    min_filter: texture::MinFilter,
) -> Index<json::Texture> {
    let image = json::Image {
        buffer_view: uri.is_none().then(|| view(root, range, None, name)),
        mime_type: uri
            .is_none()
            .then(|| json::image::MimeType(mime_type.into())),
        name: Some(name.into()),
        uri: uri.map(String::from),
        extensions: None,
        extras: None,
    };
    let image = root.push(image);
    let sampler = root.push(texture::Sampler {
        mag_filter: Some(Valid(texture::MagFilter::Linear)),
        min_filter: Some(Valid(min_filter)),
        name: None,
        wrap_s: Valid(texture::WrappingMode::Repeat),
        wrap_t: Valid(texture::WrappingMode::Repeat),
        extensions: None,
        extras: None,
    });
    root.push(json::Texture {
        name: Some(name.into()),
        sampler: Some(sampler),
        source: image,
        extensions: None,
        extras: None,
    })
}

pub fn document(asset: &BakedAsset, storage: Storage<'_>) -> json::Root {
    let layout = &asset.layout;
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("furbake {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    root.push(json::Buffer {
        byte_length: USize64(match storage {
            Storage::Glb => layout.total as u64,
            // The image is its own file; the .bin stops where the image range would start.
            Storage::External { .. } => layout.image.offset as u64,
        }),
        name: None,
        uri: match storage {
            Storage::Glb => None,
            Storage::External { bin_uri, .. } => Some(bin_uri.to_string()),
        },
        extensions: None,
        extras: None,
    });

    let mut attributes = std::collections::BTreeMap::new();
    for (&(attribute, range), format) in layout.attributes.iter().zip(&layout.formats) {
        let v = view(
            &mut root,
            range,
            Some(buffer::Target::ArrayBuffer),
            attribute.name(),
        );
        if format.padded() {
            root.buffer_views[v.value()].byte_stride = Some(buffer::Stride(format.stride));
        }
        let (c, n, normalized) = (format.component, format.count, format.normalized);
        let (min, max) = match (attribute, &asset.quantization) {
            (Attribute::Position, Some(q)) if q.positions => (
                Some(serde_json::json!(q.position_min)),
                Some(serde_json::json!(q.position_max)),
            ),
            (Attribute::Position, _) => {
                let (lo, hi) = asset.position_bounds;
                (
                    Some(serde_json::json!(lo.to_array())),
                    Some(serde_json::json!(hi.to_array())),
                )
            }
            _ => (None, None),
        };
        let a = root.push(json::Accessor {
            buffer_view: Some(v),
            byte_offset: None,
            count: USize64(layout.vertex_count as u64),
            component_type: Valid(accessor::GenericComponentType(component(c))),
            extensions: None,
            extras: None,
            type_: Valid(dimensions(n)),
            min,
            max,
            name: Some(attribute.name().to_string()),
            normalized,
            sparse: None,
        });
        attributes.insert(Valid(attribute.semantic()), a);
    }

    let indices = |root: &mut json::Root, range: Range, count: usize, name: &str| {
        let v = view(root, range, Some(buffer::Target::ElementArrayBuffer), name);
        root.push(json::Accessor {
            buffer_view: Some(v),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(accessor::GenericComponentType(component(
                layout.index_component,
            ))),
            extensions: None,
            extras: None,
            type_: Valid(accessor::Type::Scalar),
            min: None,
            max: None,
            name: Some(name.to_string()),
            normalized: false,
            sparse: None,
        })
    };
    let skin_indices = indices(
        &mut root,
        layout.skin_indices,
        layout.skin_index_count,
        "skin_indices",
    );
    let fur_indices = indices(
        &mut root,
        layout.fur_indices,
        layout.fur_index_count,
        "fur_indices",
    );
    // Level 0 is the fur primitive's own index list; deeper levels get their own accessors.
    let mut extras = asset.extras.clone();
    let lod_accessors: Vec<u32> = layout
        .lod_indices
        .iter()
        .enumerate()
        .map(|(i, &(_, count, range))| {
            indices(
                &mut root,
                range,
                count,
                &format!("fur_indices_lod{}", i + 1),
            )
            .value() as u32
        })
        .collect();
    for lod in &mut extras.lods {
        lod.accessor = match lod.level {
            0 => fur_indices.value() as u32,
            k => lod_accessors[k as usize - 1],
        };
    }
    let extras_json = extras.to_extras_json();

    // No mipmaps on the noise: averaging sparse strands lowers alpha below the cutoff at
    // silhouettes, the classic alpha-test-and-mipmaps failure; stock viewers would lose the tips.
    let noise_uri = match storage {
        Storage::Glb => None,
        Storage::External { png_uri, .. } => Some(png_uri),
    };
    let texture = push_texture(
        &mut root,
        NOISE_TEXTURE,
        layout.image,
        "image/png",
        noise_uri,
        texture::MinFilter::Linear,
    );
    // The input's own base colour texture, on the skin (which then is not tinted).
    let albedo = asset.base_colour_texture.as_ref().map(|t| {
        let uri = match storage {
            Storage::Glb => None,
            Storage::External { albedo_uri, .. } => Some(albedo_uri),
        };
        push_texture(
            &mut root,
            BASE_COLOUR_TEXTURE,
            layout.albedo,
            &t.mime_type,
            uri,
            texture::MinFilter::LinearMipmapLinear,
        )
    });
    let colour = asset.base_colour;
    let base_color_factor = [colour[0], colour[1], colour[2], 1.0];
    // The skin is not tinted when it carries the input's own texture.
    let skin_material = root.push(material(
        SKIN_MATERIAL,
        material::AlphaMode::Opaque,
        if albedo.is_some() {
            [1.0; 4]
        } else {
            base_color_factor
        },
        albedo,
        None,
    ));
    let fur_material = root.push(material(
        FUR_MATERIAL,
        material::AlphaMode::Mask,
        base_color_factor,
        Some(texture),
        Some(extras_json.clone()),
    ));

    let primitive = |indices, material| mesh::Primitive {
        attributes: attributes.clone(),
        extensions: None,
        extras: None,
        indices: Some(indices),
        material: Some(material),
        mode: Valid(mesh::Mode::Triangles),
        targets: None,
    };
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: raw(extras_json.clone()),
        name: Some(asset.name.clone()),
        primitives: vec![
            primitive(skin_indices, skin_material),
            primitive(fur_indices, fur_material),
        ],
        weights: None,
    });
    match &asset.rig {
        None => {
            // Quantised positions are dequantised by the node's transform (KHR_mesh_quantization).
            let q = asset.quantization.as_ref().filter(|q| q.positions);
            let node = root.push(json::Node {
                mesh: Some(mesh),
                name: Some(asset.name.clone()),
                translation: q.map(|q| q.translation),
                scale: q.map(|q| [q.scale; 3]),
                ..Default::default()
            });
            let scene = root.push(json::Scene {
                extensions: None,
                extras: None,
                name: None,
                nodes: vec![node],
            });
            root.scene = Some(scene);
        }
        Some(rig) => write_rig(&mut root, rig, asset.layout.rig, mesh),
    }
    if asset.quantization.is_some() {
        root.extensions_used.push(KHR_MESH_QUANTIZATION.into());
        root.extensions_required.push(KHR_MESH_QUANTIZATION.into());
    }
    root
}

/// One of the two materials (FORMAT.md, "Materials"): unlit-looking PBR (metallic 0,
/// roughness 0.8), `MASK` ones with the format's alpha cutoff.
fn material(
    name: &str,
    alpha_mode: material::AlphaMode,
    base_color_factor: [f32; 4],
    colour_texture: Option<Index<json::Texture>>,
    extras: Option<String>,
) -> json::Material {
    json::Material {
        name: Some(name.into()),
        alpha_mode: Valid(alpha_mode),
        alpha_cutoff: (alpha_mode == material::AlphaMode::Mask)
            .then_some(material::AlphaCutoff(ALPHA_CUTOFF)),
        pbr_metallic_roughness: material::PbrMetallicRoughness {
            base_color_factor: material::PbrBaseColorFactor(base_color_factor),
            base_color_texture: colour_texture.map(|index| texture::Info {
                index,
                tex_coord: 0,
                extensions: None,
                extras: None,
            }),
            metallic_factor: material::StrengthFactor(0.0),
            roughness_factor: material::StrengthFactor(0.8),
            ..Default::default()
        },
        extras: extras.and_then(raw),
        ..Default::default()
    }
}

/// A float accessor over `count` elements of `n` components at `offset` in the buffer.
fn float_accessor(
    root: &mut json::Root,
    offset: usize,
    count: usize,
    type_: accessor::Type,
    components: usize,
    min_max: Option<(f32, f32)>,
) -> Index<json::Accessor> {
    let v = view(
        root,
        Range {
            offset,
            len: count * components * 4,
        },
        None,
        "rig",
    );
    root.push(json::Accessor {
        buffer_view: Some(v),
        byte_offset: None,
        count: USize64(count as u64),
        component_type: Valid(accessor::GenericComponentType(accessor::ComponentType::F32)),
        extensions: None,
        extras: None,
        type_: Valid(type_),
        min: min_max.map(|(lo, _)| serde_json::json!([lo])),
        max: min_max.map(|(_, hi)| serde_json::json!([hi])),
        name: None,
        normalized: false,
        sparse: None,
    })
}

/// The input's node hierarchy, skin and animations, with the fur mesh on the skinned node.
fn write_rig(root: &mut json::Root, rig: &crate::rig::Rig, range: Range, mesh: Index<json::Mesh>) {
    use json::animation;
    let mut at = range.offset;
    let ibm = float_accessor(
        root,
        at,
        rig.inverse_bind_matrices.len(),
        accessor::Type::Mat4,
        16,
        None,
    );
    at += 64 * rig.inverse_bind_matrices.len();
    let skin = root.push(json::Skin {
        extensions: None,
        extras: None,
        inverse_bind_matrices: Some(ibm),
        joints: rig.joints.iter().map(|&j| Index::new(j)).collect(),
        name: rig.skin_name.clone(),
        skeleton: rig.skeleton.map(Index::new),
    });
    for (i, n) in rig.nodes.iter().enumerate() {
        let carries = i as u32 == rig.mesh_node;
        root.push(json::Node {
            name: n.name.clone(),
            children: (!n.children.is_empty())
                .then(|| n.children.iter().map(|&c| Index::new(c)).collect()),
            translation: (n.translation != [0.0; 3]).then_some(n.translation),
            rotation: (n.rotation != [0.0, 0.0, 0.0, 1.0])
                .then_some(json::scene::UnitQuaternion(n.rotation)),
            scale: (n.scale != [1.0; 3]).then_some(n.scale),
            mesh: carries.then_some(mesh),
            skin: carries.then_some(skin),
            ..Default::default()
        });
    }
    for a in &rig.animations {
        let mut samplers = Vec::new();
        for s in &a.samplers {
            let (lo, hi) = s
                .input
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &t| {
                    (l.min(t), h.max(t))
                });
            let input = float_accessor(
                root,
                at,
                s.input.len(),
                accessor::Type::Scalar,
                1,
                Some((lo, hi)),
            );
            at += 4 * s.input.len();
            let type_ = if s.components == 4 {
                accessor::Type::Vec4
            } else {
                accessor::Type::Vec3
            };
            let output = float_accessor(
                root,
                at,
                s.output.len() / s.components,
                type_,
                s.components,
                None,
            );
            at += 4 * s.output.len();
            samplers.push(animation::Sampler {
                extensions: None,
                extras: None,
                input,
                interpolation: Valid(match s.interpolation.as_str() {
                    "STEP" => animation::Interpolation::Step,
                    "CUBICSPLINE" => animation::Interpolation::CubicSpline,
                    _ => animation::Interpolation::Linear,
                }),
                output,
            });
        }
        let channels = a
            .channels
            .iter()
            .map(|c| animation::Channel {
                sampler: Index::new(c.sampler),
                target: animation::Target {
                    extensions: None,
                    extras: None,
                    node: Index::new(c.node),
                    path: Valid(match c.path.as_str() {
                        "translation" => animation::Property::Translation,
                        "rotation" => animation::Property::Rotation,
                        _ => animation::Property::Scale,
                    }),
                },
                extensions: None,
                extras: None,
            })
            .collect();
        root.push(json::Animation {
            extensions: None,
            extras: None,
            channels,
            name: a.name.clone(),
            samplers,
        });
    }
    let scene = root.push(json::Scene {
        extensions: None,
        extras: None,
        name: None,
        nodes: rig.roots.iter().map(|&r| Index::new(r)).collect(),
    });
    root.scene = Some(scene);
}
