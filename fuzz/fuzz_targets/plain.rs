#![no_main]
//! Fuzz target: the shipped-file decoders (`load::plain`: meshopt-compressed buffer views and
//! sparse accessors) through the loader and through `decompress` (the plain GLB they encode).
//! The target builds a one-primitive GLB whose POSITION is a meshopt view (mode, filter,
//! stride, count and extension from the first bytes) over the fuzzed bytes, with a sparse
//! substitution whose indices and values are fuzzed too. Random bytes alone would almost never
//! reach these decoders. Any panic, abort or timeout is a finding; an error is not.

use std::path::Path;

const MODES: [&str; 4] = ["ATTRIBUTES", "TRIANGLES", "INDICES", "SPIRAL"];
const FILTERS: [&str; 6] = ["NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL", "COLOR", "X"];
const EXTENSIONS: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if data.len() < 8 {
        return;
    }
    let mode = MODES[data[0] as usize % MODES.len()];
    let filter = FILTERS[data[1] as usize % FILTERS.len()];
    let stride = data[2] as usize;
    let count = u16::from_le_bytes([data[3], data[4]]) as usize % 4096;
    let extension = EXTENSIONS[data[5] as usize % 2];
    let sparse = data[6] as usize % 8;
    let payload = &data[8..];
    // The meshopt data, then the sparse indices (u16) and values (VEC3 float).
    let tail = (sparse * 14).min(payload.len());
    let (compressed, extra) = payload.split_at(payload.len() - tail);
    let values_at = compressed.len() + 2 * sparse;
    let sparse_json = if sparse > 0 && tail == sparse * 14 {
        format!(
            r#", "sparse": {{"count": {sparse}, "indices": {{"bufferView": 1, "componentType": 5123}}, "values": {{"bufferView": 2}}}}"#
        )
    } else {
        String::new()
    };
    let _ = extra;
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["{extension}"], "extensionsRequired": ["{extension}"],
        "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
        "buffers": [{{"byteLength": {bin}}}, {{"byteLength": {fallback}, "extensions": {{"{extension}": {{"fallback": true}}}}}}],
        "bufferViews": [
            {{"buffer": 1, "byteLength": {fallback}, "byteStride": {stride}, "extensions": {{"{extension}": {{
                "buffer": 0, "byteLength": {clen}, "byteStride": {stride}, "count": {count}, "mode": "{mode}", "filter": "{filter}"}}}}}},
            {{"buffer": 0, "byteOffset": {clen}, "byteLength": {ilen}}},
            {{"buffer": 0, "byteOffset": {values_at}, "byteLength": {vlen}}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": {count}, "type": "VEC3",
            "min": [-1, -1, -1], "max": [1, 1, 1] {sparse_json}}}]}}"#,
        bin = payload.len(),
        fallback = count * stride,
        clen = compressed.len(),
        ilen = 2 * sparse,
        vlen = 12 * sparse,
    );
    let bytes = furbake_core::format::glb_container(json.as_bytes(), payload.to_vec());
    let _ = furbake_core::load::load_bytes(
        Path::new("fuzz.glb"),
        &bytes,
        &furbake_core::load::LoadOptions::default(),
    );
    // The same file through `furbake decompress` (and the Bevy plugin's loader).
    let _ = furbake_core::load::decompress(
        &bytes,
        Path::new("fuzz.glb"),
        None,
        1 << 26,
    );
});
