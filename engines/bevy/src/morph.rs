//! Morph targets drawn from the first frame (a workaround for Bevy 0.19.1).
//!
//! With GPU mesh building and storage buffers, Bevy writes a mesh instance's morph descriptor
//! index into its `MeshInputUniform` once, when the instance is prepared
//! (`collect_meshes_for_gpu_building`), and only prepares it again when one of its extracted
//! components changes. `prepare_morph_descriptors` runs before that and only describes
//! entities that already have a render mesh instance, so an instance's first preparation
//! never has its descriptor: a still morphed mesh (no transform change) draws unmorphed,
//! whatever its weights or its animation (the skin and the fur alike). Here each morphed
//! instance is prepared once more, the frame after its descriptor exists, through Bevy's own
//! re-extraction list.

use bevy::pbr::{MeshesToReextractNextFrame, MorphIndices, RenderMeshInstances};
use bevy::prelude::*;
use bevy::render::sync_world::MainEntityHashSet;

/// Render world, after the mesh instances are collected: queues each morphed instance that
/// has not been prepared with its descriptor for re-extraction next frame.
pub(crate) fn reextract_morphed_instances(
    morphs: Option<Res<MorphIndices>>,
    instances: Option<Res<RenderMeshInstances>>,
    reextract: Option<ResMut<MeshesToReextractNextFrame>>,
    mut described: Local<MainEntityHashSet>,
) {
    let (Some(morphs), Some(instances), Some(mut reextract)) = (morphs, instances, reextract)
    else {
        return;
    };
    // The uniform-buffer path binds the weights per draw: nothing is captured.
    let MorphIndices::Storage {
        morph_weights_info,
        gpu_descriptor_indices,
        ..
    } = &*morphs
    else {
        return;
    };
    // An instance that went (invisible, despawned) is prepared anew when it comes back.
    described
        .retain(|e| morph_weights_info.contains_key(e) && instances.mesh_asset_id(*e).is_some());
    for &entity in morph_weights_info.keys() {
        if described.contains(&entity) || instances.mesh_asset_id(entity).is_none() {
            continue;
        }
        reextract.insert(entity);
        // Next frame's preparation reads this descriptor (its index is kept while it lives).
        if gpu_descriptor_indices.contains_key(&entity) {
            described.insert(entity);
        }
    }
}
