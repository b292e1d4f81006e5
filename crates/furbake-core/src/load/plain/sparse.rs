//! Sparse accessors (glTF 2.0, 3.6.2.3) made dense: the base elements (its buffer view's, or
//! zeros when it has none) with the substituted elements written over them.

use serde_json::Value;

/// Bytes per component of a glTF component type.
pub fn component_size(component_type: u64) -> Option<usize> {
    match component_type {
        5120 | 5121 => Some(1),
        5122 | 5123 => Some(2),
        5125 | 5126 => Some(4),
        _ => None,
    }
}

/// Components per element of a glTF accessor type.
pub fn components(kind: &str) -> Option<usize> {
    match kind {
        "SCALAR" => Some(1),
        "VEC2" => Some(2),
        "VEC3" => Some(3),
        "VEC4" => Some(4),
        "MAT2" => Some(4),
        "MAT3" => Some(9),
        "MAT4" => Some(16),
        _ => None,
    }
}

/// The bytes of one tightly packed element of an accessor, and its size. Matrices whose
/// columns glTF pads (MAT2/MAT3 of 1- or 2-byte components) are refused.
pub fn element_size(accessor: &Value, what: &str) -> Result<usize, String> {
    let ct = accessor["componentType"].as_u64().unwrap_or(0);
    let kind = accessor["type"].as_str().unwrap_or("");
    let (Some(size), Some(n)) = (component_size(ct), components(kind)) else {
        return Err(format!(
            "{what}: componentType {ct} / type {kind:?} is not a glTF accessor"
        ));
    };
    if size < 4 && matches!(kind, "MAT2" | "MAT3") {
        return Err(format!(
            "{what}: a sparse {kind} of {size}-byte components (padded columns), which furbake does not read"
        ));
    }
    Ok(size * n)
}

/// Where one of a document's buffer views lies, resolved by the caller.
pub type ViewBytes<'a> = dyn Fn(usize) -> Result<&'a [u8], String> + 'a;

/// The dense bytes of sparse accessor `accessor` (tightly packed, `count × element`).
/// `base_stride`: the byte stride of the accessor's own buffer view, when it has one.
pub fn densify(
    accessor: &Value,
    view: &ViewBytes<'_>,
    base_stride: Option<usize>,
    what: &str,
) -> Result<Vec<u8>, String> {
    let element = element_size(accessor, what)?;
    let count = accessor["count"].as_u64().unwrap_or(0) as usize;
    let len = count
        .checked_mul(element)
        .filter(|&n| n <= 1 << 31)
        .ok_or_else(|| format!("{what}: {count} elements are too many"))?;
    let mut out = vec![0u8; len];
    if let Some(v) = accessor.get("bufferView").and_then(Value::as_u64) {
        let base = view(v as usize)?;
        let offset = accessor["byteOffset"].as_u64().unwrap_or(0) as usize;
        let stride = base_stride.unwrap_or(element);
        for (i, e) in out.chunks_exact_mut(element).enumerate() {
            let at = offset + i * stride;
            let src = base.get(at..at + element).ok_or_else(|| {
                format!("{what}: element {i} runs past the end of buffer view {v}")
            })?;
            e.copy_from_slice(src);
        }
    }
    let sparse = &accessor["sparse"];
    let n = sparse["count"].as_u64().unwrap_or(0) as usize;
    if n == 0 || n > count {
        return Err(format!(
            "{what}: sparse count {n} must be 1 to the accessor's {count}"
        ));
    }
    let (indices, values) = (&sparse["indices"], &sparse["values"]);
    let index_size = match indices["componentType"].as_u64() {
        Some(5121) => 1,
        Some(5123) => 2,
        Some(5125) => 4,
        other => {
            return Err(format!(
                "{what}: sparse indices of componentType {other:?}, not an unsigned integer"
            ))
        }
    };
    let part = |of: &Value, size: usize, name: &str| -> Result<&[u8], String> {
        let v = of["bufferView"]
            .as_u64()
            .ok_or_else(|| format!("{what}: sparse {name} have no bufferView"))?;
        let bytes = view(v as usize)?;
        let at = of["byteOffset"].as_u64().unwrap_or(0) as usize;
        bytes
            .get(at..at.saturating_add(n.saturating_mul(size)))
            .ok_or_else(|| format!("{what}: sparse {name} run past the end of buffer view {v}"))
    };
    let idx = part(indices, index_size, "indices")?;
    let vals = part(values, element, "values")?;
    let mut previous = None;
    for (k, value) in vals.chunks_exact(element).enumerate() {
        let b = &idx[k * index_size..(k + 1) * index_size];
        let i = match index_size {
            1 => b[0] as usize,
            2 => u16::from_le_bytes([b[0], b[1]]) as usize,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
        };
        // glTF: strictly increasing, inside the accessor.
        if i >= count || previous.is_some_and(|p| i <= p) {
            return Err(format!(
                "{what}: sparse index {i} (entry {k}) is out of order or past the accessor's {count} elements"
            ));
        }
        previous = Some(i);
        out[i * element..(i + 1) * element].copy_from_slice(value);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn substitutions_land_on_the_base_or_on_zeros() {
        let base: Vec<u8> = [1.0f32, 2.0, 3.0, 4.0]
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        let indices: Vec<u8> = vec![1, 3];
        let values: Vec<u8> = [9.0f32, 8.0].iter().flat_map(|f| f.to_le_bytes()).collect();
        let views = [base, indices, values];
        let view = |i: usize| -> Result<&[u8], String> { Ok(views[i].as_slice()) };
        let sparse = json!({"count": 2, "indices": {"bufferView": 1, "componentType": 5121},
            "values": {"bufferView": 2}});
        let floats = |b: Vec<u8>| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let with_base = json!({"bufferView": 0, "componentType": 5126, "type": "SCALAR",
            "count": 4, "sparse": sparse});
        assert_eq!(
            floats(densify(&with_base, &view, None, "a").unwrap()),
            [1.0, 9.0, 3.0, 8.0]
        );
        let zeros = json!({"componentType": 5126, "type": "SCALAR", "count": 4, "sparse": sparse});
        assert_eq!(
            floats(densify(&zeros, &view, None, "a").unwrap()),
            [0.0, 9.0, 0.0, 8.0]
        );
        // Out-of-order indices are the file's error, named.
        let views2 = [views[0].clone(), vec![3, 1], views[2].clone()];
        let view2 = |i: usize| -> Result<&[u8], String> { Ok(views2[i].as_slice()) };
        let e = densify(&zeros, &view2, None, "accessors[4]").unwrap_err();
        assert!(
            e.contains("accessors[4]") && e.contains("out of order"),
            "{e}"
        );
    }
}
