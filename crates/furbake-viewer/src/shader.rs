//! The WGSL sources. fur_functions.wgsl holds only pure functions, so the render shader and
//! the tests' compute shader are built from the very same text.

/// The technique's pure functions (no bindings).
pub const FUNCTIONS_WGSL: &str = include_str!("fur_functions.wgsl");
/// Bindings and entry points of the render shader.
pub const ENTRY_WGSL: &str = include_str!("fur.wgsl");

/// The full render shader: functions, then entry points.
pub fn render_source() -> String {
    format!("{FUNCTIONS_WGSL}\n{ENTRY_WGSL}")
}
