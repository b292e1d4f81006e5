//! Loading a baked file (FORMAT.md version 2) with Bevy's own glTF loader, through its
//! extension hooks (`GltfExtensionHandler`): the skins, materials, textures, skins and
//! animations load as Bevy loads any glTF; only each fur primitive's mesh is built here, from
//! the attribute table (`attributes.rs`), because Bevy's loader drops TEXCOORD_2,
//! TEXCOORD_3 and COLOR_1. Every primitive of a furbake mesh is tagged with its place in the file, so the
//! plugin can find each fur's skin (its colour) in the spawned scene.

use crate::lod::{FurbakeLodIndices, FurbakeLods};
use bevy::asset::{LoadContext, RenderAssetUsages};
use bevy::ecs::world::EntityWorldMut;
use bevy::gltf::extensions::{ErasedGltfExtensionHandler, GltfExtensionHandler};
use bevy::gltf::{GltfLoaderSettings, PrimitiveMorphAttributesIter};
use bevy::mesh::{Indices, Mesh, MeshVertexAttribute, PrimitiveTopology, VertexAttributeValues};
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::tasks::ConditionalSendFuture;
use furbake_core::format::{
    Attribute, FurPrimitive as FurRecord, Primitives, EXT_MESH_GPU_INSTANCING,
};
use furbake_core::inspect::{
    index_list, mesh_extras, node_instances, read_float_attr, read_fur_directions, read_joints,
};
use furbake_core::load::Buffers;
use furbake_core::FurExtras;
use gltf as gltf_types;

use crate::attributes::{mapping, Mapping};

/// Where a primitive of a furbake mesh sits in its file: glTF mesh and primitive index. Every
/// primitive of such a mesh has one (the fur finds its skin among its siblings by it). A scene
/// component, so reflected.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[reflect(Component)]
pub struct FurbakePart {
    pub mesh: usize,
    pub primitive: usize,
}

/// A fur primitive: the file record of its mesh and its own entry in `primitives`. Inserted in
/// the app's world when the scene spawns (`attach_fur`), from the mesh's extras.
#[derive(Component, Debug, Clone)]
pub struct FurPrimitive {
    pub extras: FurExtras,
    pub record: FurRecord,
}

/// The fur record of primitive `primitive` of `mesh`: `Ok(None)` for a primitive that is not a
/// fur primitive (a skin, or a mesh furbake did not bake). The loader hook and the plugin's
/// `attach_fur` decide with [`record_in`], so a primitive built as fur is always drawn as fur.
pub fn fur_record(
    mesh: &gltf_types::Mesh,
    primitive: usize,
) -> Result<Option<FurPrimitive>, String> {
    match mesh_extras(mesh)? {
        Some(extras) => record_in(extras, primitive),
        None => Ok(None),
    }
}

/// The entry of a mesh's file record for its primitive `primitive`, if it is a fur primitive;
/// a version-1 record is an error.
pub fn record_in(extras: FurExtras, primitive: usize) -> Result<Option<FurPrimitive>, String> {
    let record = match &extras.primitives {
        Primitives::List(list) => list.iter().find(|r| r.fur as usize == primitive).cloned(),
        Primitives::Pair(_) => {
            return Err(format!(
                "format version {} (this plugin reads version {}): bake the source again",
                extras.format_version,
                furbake_core::FORMAT_VERSION
            ))
        }
    };
    Ok(record.map(|record| FurPrimitive { extras, record }))
}

/// The glTF loader extension. Register it with [`crate::FurPlugin`] (it does so itself).
#[derive(Debug, Clone)]
pub struct FurGltfExtension {
    /// `GltfPlugin::convert_coordinates.rotate_meshes`, the default for each load.
    pub default_rotate_meshes: bool,
    rotate_meshes: bool,
    usages: RenderAssetUsages,
    /// Each `EXT_mesh_gpu_instancing` node's instance transforms (node index to its list, or
    /// why it cannot be read), read from the buffers with the first primitive: Bevy's loader
    /// ignores the extension, so [`FurGltfExtension::on_gltf_node`] places the copies.
    instances: Option<HashMap<usize, Result<Vec<Mat4>, String>>>,
    /// Each fur primitive's level index lists (glTF mesh and primitive index to them), read
    /// with its mesh and given to its entity when it spawns.
    lods: HashMap<(usize, usize), FurbakeLods>,
}

impl FurGltfExtension {
    pub fn new(default_rotate_meshes: bool) -> Self {
        FurGltfExtension {
            default_rotate_meshes,
            rotate_meshes: default_rotate_meshes,
            usages: RenderAssetUsages::default(),
            instances: None,
            lods: HashMap::new(),
        }
    }
}

/// Every instanced node's transforms, from the document and its buffers.
fn read_instances(
    gltf: &gltf_types::Gltf,
    buffers: &Buffers<'_>,
) -> HashMap<usize, Result<Vec<Mat4>, String>> {
    gltf.nodes()
        .filter_map(|node| {
            let list = match node_instances(gltf, &node, buffers) {
                Ok(None) => return None,
                Ok(Some(list)) => Ok(list.iter().map(Mat4::from_cols_array_2d).collect()),
                Err(e) => Err(e),
            };
            Some((node.index(), list))
        })
        .collect()
}

/// An instance of an `EXT_mesh_gpu_instancing` node: the entity that holds one copy of the
/// node's mesh primitives, placed by the instance's transform in the node's space. A scene
/// component, so reflected.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[reflect(Component)]
pub struct FurbakeInstance {
    pub node: usize,
    pub instance: usize,
}

impl GltfExtensionHandler for FurGltfExtension {
    fn dyn_clone(&self) -> Box<dyn ErasedGltfExtensionHandler> {
        Box::new(self.clone())
    }

    fn on_root(
        &mut self,
        _load_context: &mut LoadContext<'_>,
        _gltf: &gltf_types::Gltf,
        settings: &GltfLoaderSettings,
    ) {
        // Bevy rotates its meshes by these settings; the fur is rotated the same way.
        self.rotate_meshes = settings
            .convert_coordinates
            .map_or(self.default_rotate_meshes, |c| c.rotate_meshes);
        self.usages = settings.load_meshes;
    }

    fn on_gltf_primitive(
        &mut self,
        load_context: &mut LoadContext<'_>,
        gltf_document: &gltf_types::Gltf,
        gltf_mesh: &gltf_types::Mesh,
        gltf_primitive: &gltf_types::Primitive,
        buffer_data: &[Vec<u8>],
        _custom_vertex_attributes: &HashMap<Box<str>, MeshVertexAttribute>,
        gltf_mesh_on_skinned_nodes: bool,
        _gltf_mesh_on_non_skinned_nodes: bool,
        user_mesh: &mut Option<Mesh>,
    ) -> impl ConditionalSendFuture<Output = ()> {
        if self.instances.is_none() {
            self.instances = Some(read_instances(
                gltf_document,
                &Buffers::borrowed(buffer_data),
            ));
        }
        let label = format!(
            "{}: mesh {} primitive {}",
            load_context.path(),
            gltf_mesh.index(),
            gltf_primitive.index()
        );
        match fur_record(gltf_mesh, gltf_primitive.index()) {
            Ok(Some(fur)) => {
                match lod_indices(gltf_document, &fur, buffer_data) {
                    Ok(lods) if !lods.0.is_empty() => {
                        self.lods
                            .insert((gltf_mesh.index(), gltf_primitive.index()), lods);
                    }
                    Ok(_) => {}
                    Err(e) => error!("furbake: {label}: {e}; drawn at level 0 only"),
                }
                match fur_mesh(
                    gltf_primitive,
                    buffer_data,
                    gltf_mesh_on_skinned_nodes,
                    self.rotate_meshes,
                    self.usages,
                ) {
                    Ok(mesh) => *user_mesh = Some(mesh),
                    // Bevy then builds the mesh its own way: the stock look (COLOR_0) shows.
                    Err(e) => error!("furbake: {label}: {e}; drawn as a plain glTF primitive"),
                }
            }
            Ok(None) => {}
            Err(e) => error!("furbake: {label}: {e}"),
        }
        async {}
    }

    fn on_spawn_mesh_and_material(
        &mut self,
        _load_context: &mut LoadContext<'_>,
        primitive: &gltf_types::Primitive,
        mesh: &gltf_types::Mesh,
        _material: &gltf_types::Material,
        entity: &mut EntityWorldMut,
        _material_label: &str,
    ) {
        // Errors were said when the mesh was built.
        if let Ok(Some(_)) = mesh_extras(mesh) {
            entity.insert(FurbakePart {
                mesh: mesh.index(),
                primitive: primitive.index(),
            });
            if let Some(lods) = self.lods.get(&(mesh.index(), primitive.index())) {
                entity.insert(lods.clone());
            }
        }
    }

    /// An `EXT_mesh_gpu_instancing` node: its mesh primitives (children with a `Mesh3d`,
    /// spawned by now) go under one child per instance, placed by the instance's transform,
    /// so the node shows every copy (skins and fur alike) as the file does. A skinned node is
    /// placed by its joints, not its transform: drawn once, said.
    fn on_gltf_node(
        &mut self,
        load_context: &mut LoadContext<'_>,
        gltf_node: &gltf_types::Node,
        entity: &mut EntityWorldMut,
    ) {
        let Some(list) = self
            .instances
            .as_ref()
            .and_then(|m| m.get(&gltf_node.index()))
        else {
            return;
        };
        let label = format!(
            "{}: node {} {EXT_MESH_GPU_INSTANCING}",
            load_context.path(),
            gltf_node.index()
        );
        let list = match list {
            Ok(l) => l.clone(),
            Err(e) => {
                error!("furbake: {label}: {e}; the mesh is drawn once, at the node");
                return;
            }
        };
        if gltf_node.skin().is_some() {
            warn!(
                "furbake: {label}: the node is skinned (its joints place the mesh): drawn \
                 once, not at its {} instances",
                list.len()
            );
            return;
        }
        if list.iter().any(|m| m.determinant() < 0.0) {
            warn!(
                "furbake: {label}: an instance mirrors the mesh; Bevy culls its faces as the \
                 node's, so its back faces may show"
            );
        }
        let node = entity.id();
        entity.world_scope(|world| {
            let parts: Vec<Entity> = world
                .get::<Children>(node)
                .into_iter()
                .flat_map(|c| c.iter())
                .filter(|&e| world.get::<Mesh3d>(e).is_some())
                .collect();
            for (i, m) in list.iter().enumerate() {
                let holder = world
                    .spawn((
                        Transform::from_matrix(*m),
                        Visibility::default(),
                        Name::new(format!(
                            "{} instance {i}",
                            gltf_node.name().unwrap_or("node")
                        )),
                        FurbakeInstance {
                            node: gltf_node.index(),
                            instance: i,
                        },
                        ChildOf(node),
                    ))
                    .id();
                for &part in &parts {
                    // The first instance takes the loader's own entities; the others clones.
                    let placed = if i == 0 {
                        part
                    } else {
                        world.entity_mut(part).clone_and_spawn()
                    };
                    world.entity_mut(placed).insert(ChildOf(holder));
                }
            }
        });
    }
}

/// The index list of each level past 0 of a fur primitive's record (`lods`), from the level's
/// index accessor.
fn lod_indices(
    gltf: &gltf_types::Gltf,
    fur: &FurPrimitive,
    buffer_data: &[Vec<u8>],
) -> Result<FurbakeLods, String> {
    let buffers = &Buffers::borrowed(buffer_data);
    let mut out = Vec::new();
    for l in fur.record.lods.iter().filter(|l| l.level > 0) {
        let accessor = gltf.accessors().nth(l.accessor as usize).ok_or_else(|| {
            format!(
                "level {}'s index accessor {} is missing",
                l.level, l.accessor
            )
        })?;
        let indices = index_list(accessor, buffers, &format!("level {} indices", l.level))?;
        out.push(FurbakeLodIndices {
            level: l.level,
            indices,
        });
    }
    Ok(FurbakeLods(out))
}

/// glTF's frame to Bevy's when the loader rotates meshes: a half turn about +Y.
fn rotate([x, y, z]: [f32; 3]) -> [f32; 3] {
    [-x, y, -z]
}

/// A fur primitive as a Bevy mesh: the table's attributes (any storage, quantised included,
/// decoded to float), the indices, and the morph targets.
pub fn fur_mesh(
    primitive: &gltf_types::Primitive,
    buffers: &[Vec<u8>],
    skinned: bool,
    rotate_meshes: bool,
    usages: RenderAssetUsages,
) -> Result<Mesh, String> {
    if primitive.mode() != gltf_types::mesh::Mode::Triangles {
        return Err(format!(
            "a fur primitive is TRIANGLES, not {:?}",
            primitive.mode()
        ));
    }
    let mut mesh = Mesh::new(PrimitiveTopology::TriangleList, usages);
    let raw = buffers;
    let buffers = &Buffers::borrowed(raw);
    for attribute in Attribute::ALL {
        let Mapping::Vertex(bevy_attribute, _) = mapping(attribute) else {
            continue;
        };
        if matches!(attribute, Attribute::Joints0 | Attribute::Weights0) && !skinned {
            // As Bevy's loader does: joints on an unskinned node do nothing.
            continue;
        }
        let name = attribute.name();
        let semantic = attribute.semantic();
        let values = match attribute {
            Attribute::Joints0 => read_joints(primitive, buffers)
                .map_err(|e| format!("{name}: {e}"))?
                .map(VertexAttributeValues::Uint16x4),
            Attribute::Position | Attribute::Normal => {
                read_float_attr::<3>(primitive, semantic, buffers)
                    .map_err(|e| format!("{name}: {e}"))?
                    .map(|(mut v, _)| {
                        if rotate_meshes {
                            v.iter_mut().for_each(|p| *p = rotate(*p));
                        }
                        VertexAttributeValues::Float32x3(v)
                    })
            }
            // Version 2's VEC4 or version 3's VEC3: the direction either way.
            Attribute::Fur => read_fur_directions(primitive, buffers)
                .map_err(|e| format!("{name}: {e}"))?
                .map(|(mut v, _)| {
                    if rotate_meshes {
                        v.iter_mut().for_each(|d| *d = rotate(*d));
                    }
                    VertexAttributeValues::Float32x3(v)
                }),
            Attribute::Weights0 | Attribute::SkinColour => {
                read_float_attr::<4>(primitive, semantic, buffers)
                    .map_err(|e| format!("{name}: {e}"))?
                    .map(|(v, _)| VertexAttributeValues::Float32x4(v))
            }
            _ => read_float_attr::<2>(primitive, semantic, buffers)
                .map_err(|e| format!("{name}: {e}"))?
                .map(|(v, _)| VertexAttributeValues::Float32x2(v)),
        };
        match values {
            Some(v) => mesh.insert_attribute(bevy_attribute, v),
            None if Attribute::REQUIRED.contains(&attribute) => {
                return Err(format!(
                    "no {name} (FORMAT.md requires it on every fur primitive)"
                ))
            }
            None => {}
        }
    }
    let indices = match primitive.indices() {
        Some(a) => index_list(a, buffers, "fur indices")?,
        None => (0..mesh.count_vertices() as u32).collect(),
    };
    mesh.insert_indices(Indices::U32(indices));
    let reader = primitive.reader(|b| raw.get(b.index()).map(Vec::as_slice));
    let targets = reader.read_morph_targets();
    if targets.len() != 0 {
        mesh.set_morph_targets(
            targets
                .flat_map(
                    |(positions, normals, tangents)| PrimitiveMorphAttributesIter {
                        convert_coordinates: rotate_meshes,
                        positions,
                        normals,
                        tangents,
                    },
                )
                .collect(),
        );
    }
    Ok(mesh)
}
