//! `EXT_meshopt_compression` and `KHR_meshopt_compression` buffer views, decoded with
//! meshoptimizer's own decoders and filters (the meshopt crate's bundled C library, 1.x: codec
//! versions 0 and 1, the COLOR filter; its decoders are safe on untrusted input). Specification: KhronosGroup/glTF, `extensions/2.0/Vendor/
//! EXT_meshopt_compression` and `Khronos/KHR_meshopt_compression`.

use serde_json::Value;

/// The two extensions that compress buffer views this way.
pub const EXTENSIONS: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// A view's compression: its fields as the extension states them.
pub struct Compressed {
    pub extension: &'static str,
    /// The buffer that holds the compressed bytes, and where.
    pub buffer: usize,
    pub byte_offset: usize,
    pub byte_length: usize,
    pub byte_stride: usize,
    pub count: usize,
    mode: String,
    filter: String,
}

/// The compression of a buffer view, if it has any.
pub fn of_view(view: &Value, what: &str) -> Result<Option<Compressed>, String> {
    let Some((extension, ext)) = EXTENSIONS
        .iter()
        .find_map(|&name| Some((name, view.get("extensions")?.get(name)?)))
    else {
        return Ok(None);
    };
    let field = |key: &str| -> Result<usize, String> {
        ext.get(key)
            .and_then(Value::as_u64)
            .map(|v| v as usize)
            .ok_or_else(|| format!("{what}: {extension} has no valid {key}"))
    };
    let text = |key: &str, default: &str| {
        ext.get(key)
            .and_then(Value::as_str)
            .unwrap_or(default)
            .to_string()
    };
    Ok(Some(Compressed {
        extension,
        buffer: field("buffer")?,
        byte_offset: ext.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize,
        byte_length: field("byteLength")?,
        byte_stride: field("byteStride")?,
        count: field("count")?,
        mode: text("mode", ""),
        filter: text("filter", "NONE"),
    }))
}

impl Compressed {
    /// The bytes this view holds once decoded (`count × byteStride`), from the compressed
    /// bytes it names.
    pub fn decode(&self, source: &[u8], what: &str) -> Result<Vec<u8>, String> {
        let (count, stride) = (self.count, self.byte_stride);
        let len = count
            .checked_mul(stride)
            .filter(|&n| n <= 1 << 31)
            .ok_or_else(|| format!("{what}: {count} elements of {stride} bytes are too many"))?;
        self.check_filter(what)?;
        let mut out = vec![0u8; len];
        let fail = |code: i32| {
            let why = if source.first().is_some_and(|b| b & 0x0f > 1) {
                // meshoptimizer decodes codec versions 0 (EXT_ and KHR_) and 1 (KHR_ only).
                format!(
                    "the stream is encoded with codec version {}, newer than furbake decodes (0 and 1)",
                    source[0] & 0x0f
                )
            } else {
                format!("the compressed data is malformed (meshopt error {code})")
            };
            format!("{what} ({}, mode {}): {why}", self.extension, self.mode)
        };
        let code = match self.mode.as_str() {
            "ATTRIBUTES" => {
                if stride % 4 != 0 || stride == 0 || stride > 256 {
                    return Err(format!(
                        "{what}: {} ATTRIBUTES with a byteStride of {stride} (must be a multiple of 4 up to 256)",
                        self.extension
                    ));
                }
                // SAFETY: `out` holds count × stride bytes; meshopt reads only `source`.
                unsafe {
                    ::meshopt::ffi::meshopt_decodeVertexBuffer(
                        out.as_mut_ptr().cast(),
                        count,
                        stride,
                        source.as_ptr(),
                        source.len(),
                    )
                }
            }
            "TRIANGLES" | "INDICES" => {
                if stride != 2 && stride != 4 {
                    return Err(format!(
                        "{what}: {} {} with a byteStride of {stride} (must be 2 or 4)",
                        self.extension, self.mode
                    ));
                }
                if self.mode == "TRIANGLES" && count % 3 != 0 {
                    return Err(format!(
                        "{what}: {} TRIANGLES of {count} indices, not a multiple of 3",
                        self.extension
                    ));
                }
                let decode = if self.mode == "TRIANGLES" {
                    ::meshopt::ffi::meshopt_decodeIndexBuffer
                } else {
                    ::meshopt::ffi::meshopt_decodeIndexSequence
                };
                // SAFETY: as above; index_size is 2 or 4, as the decoders require.
                unsafe {
                    decode(
                        out.as_mut_ptr().cast(),
                        count,
                        stride,
                        source.as_ptr(),
                        source.len(),
                    )
                }
            }
            other => {
                return Err(format!(
                    "{what}: {} mode {other:?} is none of ATTRIBUTES, TRIANGLES, INDICES",
                    self.extension
                ))
            }
        };
        if code != 0 {
            return Err(fail(code));
        }
        self.unfilter(&mut out);
        Ok(out)
    }

    /// The filter is one of the extension's, on a stride it allows.
    fn check_filter(&self, what: &str) -> Result<(), String> {
        let stride = self.byte_stride;
        let ok = match self.filter.as_str() {
            "NONE" => return Ok(()),
            "OCTAHEDRAL" => stride == 4 || stride == 8,
            "QUATERNION" => stride == 8,
            "EXPONENTIAL" => stride % 4 == 0,
            // KHR_meshopt_compression's YCoCg colours.
            "COLOR" if self.extension == EXTENSIONS[1] => stride == 4 || stride == 8,
            other => {
                return Err(format!(
                    "{what}: {} filter {other:?} is not one of its filters (OCTAHEDRAL, \
                     QUATERNION, EXPONENTIAL, and COLOR for {})",
                    self.extension, EXTENSIONS[1]
                ))
            }
        };
        if !ok || (self.filter != "NONE" && self.mode != "ATTRIBUTES") {
            return Err(format!(
                "{what}: {} filter {} on {} with a byteStride of {stride}, which the filter does not allow",
                self.extension, self.filter, self.mode
            ));
        }
        Ok(())
    }

    /// Undo the filter the encoder applied before compressing (checked by `check_filter`).
    fn unfilter(&self, out: &mut [u8]) {
        let (count, stride) = (self.count, self.byte_stride);
        let filter = match self.filter.as_str() {
            "NONE" => return,
            "OCTAHEDRAL" => ::meshopt::ffi::meshopt_decodeFilterOct,
            "QUATERNION" => ::meshopt::ffi::meshopt_decodeFilterQuat,
            "COLOR" => ::meshopt::ffi::meshopt_decodeFilterColor,
            _ => ::meshopt::ffi::meshopt_decodeFilterExp,
        };
        // SAFETY: `out` holds count × stride bytes and the stride suits the filter (checked).
        unsafe { filter(out.as_mut_ptr().cast(), count, stride) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn view(mode: &str, filter: &str, stride: usize, count: usize, len: usize) -> Compressed {
        let v = json!({"buffer": 1, "byteLength": stride * count, "extensions": {
            "EXT_meshopt_compression": {"buffer": 0, "byteLength": len, "byteStride": stride,
                "count": count, "mode": mode, "filter": filter}}});
        of_view(&v, "bufferViews[0]").unwrap().unwrap()
    }

    #[test]
    fn attributes_decode_to_what_was_encoded() {
        let vertices: Vec<[f32; 3]> = (0..100)
            .map(|i| [i as f32 * 0.5, (i % 7) as f32, -(i as f32)])
            .collect();
        let encoded = ::meshopt::encode_vertex_buffer(&vertices).unwrap();
        let c = view("ATTRIBUTES", "NONE", 12, 100, encoded.len());
        let decoded = c.decode(&encoded, "v").unwrap();
        assert_eq!(decoded, bytemuck::cast_slice::<_, u8>(&vertices));
    }

    #[test]
    fn triangles_and_sequences_decode_to_what_was_encoded() {
        let indices: Vec<u32> = vec![0, 1, 2, 2, 1, 3, 3, 1, 4, 4, 5, 3];
        // The triangle codec may rotate a triangle's corners (same triangle, same winding).
        let rotated = |t: &[u32]| {
            let k = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        };
        let canonical = |v: &[u32]| v.chunks(3).map(rotated).collect::<Vec<_>>();
        let encoded = ::meshopt::encode_index_buffer(&indices, 6).unwrap();
        let c = view("TRIANGLES", "NONE", 4, indices.len(), encoded.len());
        let decoded: Vec<u32> = bytemuck::pod_collect_to_vec(&c.decode(&encoded, "i").unwrap());
        assert_eq!(canonical(&decoded), canonical(&indices));
        // 16-bit output of the same stream.
        let c = view("TRIANGLES", "NONE", 2, indices.len(), encoded.len());
        let short: Vec<u16> = bytemuck::pod_collect_to_vec(&c.decode(&encoded, "i").unwrap());
        let short: Vec<u32> = short.into_iter().map(u32::from).collect();
        assert_eq!(short, decoded);
        // A sequence keeps the order exactly.
        let mut sequence = vec![0u8; 64];
        // SAFETY: the bound sizes the output.
        let n = unsafe {
            sequence.resize(
                ::meshopt::ffi::meshopt_encodeIndexSequenceBound(indices.len(), 6),
                0,
            );
            ::meshopt::ffi::meshopt_encodeIndexSequence(
                sequence.as_mut_ptr(),
                sequence.len(),
                indices.as_ptr(),
                indices.len(),
            )
        };
        let c = view("INDICES", "NONE", 4, indices.len(), n);
        let decoded: Vec<u32> =
            bytemuck::pod_collect_to_vec(&c.decode(&sequence[..n], "i").unwrap());
        assert_eq!(decoded, indices);
    }

    #[test]
    fn the_octahedral_filter_is_undone() {
        // Unit normals through meshopt's own encoder filter (8-bit), then decoded back.
        let normals: Vec<[f32; 4]> = vec![[0.0, 0.0, 1.0, 0.0], [0.6, 0.8, 0.0, 0.0]];
        let mut packed = vec![0u8; 4 * normals.len()];
        // SAFETY: 4 floats in per vector, 4 bytes out per vector.
        unsafe {
            ::meshopt::ffi::meshopt_encodeFilterOct(
                packed.as_mut_ptr().cast(),
                normals.len(),
                4,
                8,
                normals.as_ptr().cast(),
            )
        };
        let encoded =
            ::meshopt::encode_vertex_buffer(bytemuck::cast_slice::<u8, [u8; 4]>(&packed)).unwrap();
        let c = view("ATTRIBUTES", "OCTAHEDRAL", 4, 2, encoded.len());
        let decoded = c.decode(&encoded, "n").unwrap();
        for (n, d) in normals.iter().zip(decoded.chunks_exact(4)) {
            for k in 0..3 {
                let got = d[k] as i8 as f32 / 127.0;
                assert!((got - n[k]).abs() < 0.02, "{got} vs {}", n[k]);
            }
        }
    }

    #[test]
    fn broken_streams_are_errors_that_say_why() {
        let c = view("ATTRIBUTES", "NONE", 12, 100, 10);
        let e = c
            .decode(&[0xa0, 1, 2, 3, 4, 5, 6, 7, 8, 9], "bufferViews[3]")
            .unwrap_err();
        assert!(
            e.contains("bufferViews[3]") && e.contains("malformed"),
            "{e}"
        );
        let e = c.decode(&[0xa5; 40], "bufferViews[3]").unwrap_err();
        assert!(e.contains("codec version 5"), "{e}");
        let c = view("ATTRIBUTES", "COLOR", 4, 1, 10);
        let e = c.decode(&[0xa0; 10], "v").unwrap_err();
        assert!(e.contains("COLOR"), "{e}");
        let c = view("SPIRAL", "NONE", 4, 1, 10);
        assert!(c.decode(&[0; 10], "v").unwrap_err().contains("SPIRAL"));
    }
}
