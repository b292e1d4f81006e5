//! The technique's WGSL library (`furbake_technique::wgsl`: the constants prelude, then the
//! pure functions) as the viewer uses it: the render shader (render/fur.wgsl) and the tests'
//! compute shader are built from this very text, which the Bevy port also compiles.

pub use furbake_technique::wgsl::{library as functions_source, FUNCTIONS as FUNCTIONS_WGSL};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_library_parses_alone() {
        // Prelude + functions parse on their own (what an engine port compiles).
        let src = functions_source();
        assert!(src.ends_with(FUNCTIONS_WGSL));
        wgpu::naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    }
}
