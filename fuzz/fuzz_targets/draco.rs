#![no_main]
//! Fuzz target: bytes as the bufferView of a `KHR_draco_mesh_compression` primitive through
//! `load::draco::decode`. The first byte picks the accessors: 0 is those of the fixtures in
//! `crates/furbake-core/tests/data/draco/` (so their streams, prefixed by a 0, are the seeds),
//! anything else varies the component types and the normalized flags. Any panic, abort or
//! timeout is a finding; an error is not.

use furbake_core::load::{decode_draco, DracoWanted};
use gltf_json::accessor::ComponentType as C;

/// The fixtures' map: (semantic, Draco id, components, accessor componentType, normalized).
const FIXTURE: [(&str, u32, usize, C, bool); 7] = [
    ("POSITION", 0, 3, C::F32, false),
    ("NORMAL", 1, 3, C::F32, false),
    ("TEXCOORD_0", 2, 2, C::F32, false),
    ("COLOR_0", 3, 4, C::U8, true),
    ("JOINTS_0", 4, 4, C::U8, false),
    ("WEIGHTS_0", 5, 4, C::F32, false),
    ("_HEAT", 6, 1, C::F32, false),
];
const TYPES: [C; 6] = [C::I8, C::U8, C::I16, C::U16, C::U32, C::F32];

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&mode, stream)) = data.split_first() else {
        return;
    };
    let wanted: Vec<DracoWanted> = FIXTURE
        .iter()
        .enumerate()
        .map(
            |(k, &(semantic, id, components, ty, normalized))| match mode {
                0 => DracoWanted {
                    semantic,
                    id,
                    components,
                    component_type: ty,
                    normalized,
                },
                m => DracoWanted {
                    semantic,
                    id: (id + (m as u32 >> 4)) % 8,
                    components,
                    component_type: TYPES[(m as usize + k) % TYPES.len()],
                    normalized: m & 8 != 0,
                },
            },
        )
        .collect();
    // 64 MiB: far above what a 4 KiB stream legitimately decodes to.
    let _ = decode_draco(stream, &wanted, 64 << 20);
});
