//! The technique's pure WGSL functions (fur_functions.wgsl, no bindings) with the constants
//! they share with Rust in front (`furbake_core::wgsl_prelude`). The render shader
//! (render/fur.wgsl) and the tests' compute shader are built from this very text; an engine
//! port prepends the same prelude to the same file.

/// The technique's pure functions (no bindings); needs [`furbake_core::wgsl_prelude::source`]
/// in front.
pub const FUNCTIONS_WGSL: &str = include_str!("fur_functions.wgsl");

/// The prelude's constants, then the functions: a WGSL source that stands on its own.
pub fn functions_source() -> String {
    format!("{}\n{FUNCTIONS_WGSL}", furbake_core::wgsl_prelude::source())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_functions_define_none_of_the_shared_constants_themselves() {
        use furbake_core::wgsl_prelude::{F32_CONSTS, U32_CONSTS};
        for name in F32_CONSTS
            .iter()
            .map(|c| c.0)
            .chain(U32_CONSTS.iter().map(|c| c.0))
        {
            assert!(
                !FUNCTIONS_WGSL.contains(&format!("const {name}")),
                "fur_functions.wgsl defines {name}: it comes from the prelude"
            );
        }
        // Prelude + functions parse alone (what an engine port compiles).
        let src = functions_source();
        wgpu::naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    }
}
