//! Test support: the render shader's structs as naga parses them, so the Rust mirrors are
//! checked against the WGSL compiler's own layout rather than against numbers typed twice.

use wgpu::naga;

/// A member's type, as far as the layout tests care.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    F32(u32),
    U32(u32),
    Other,
}

/// The render shader (prelude, functions, entry points), parsed.
pub fn render_module() -> naga::Module {
    let src = crate::render::pipelines::render_source();
    naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)))
}

fn find_struct<'m>(module: &'m naga::Module, name: &str) -> (&'m [naga::StructMember], u32) {
    module
        .types
        .iter()
        .find_map(|(_, t)| match &t.inner {
            naga::TypeInner::Struct { members, span } if t.name.as_deref() == Some(name) => {
                Some((members.as_slice(), *span))
            }
            _ => None,
        })
        .unwrap_or_else(|| panic!("no WGSL struct `{name}`"))
}

/// `(member name, byte offset)` of every member of WGSL struct `name`, and its size.
pub fn struct_layout(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let (members, span) = find_struct(module, name);
    let m = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (m, span)
}

/// `(member name, @location, type)` of the vertex-input struct `name`.
pub fn vertex_inputs(module: &naga::Module, name: &str) -> Vec<(String, u32, Ty)> {
    let (members, _) = find_struct(module, name);
    members
        .iter()
        .map(|m| {
            let location = match m.binding {
                Some(naga::Binding::Location { location, .. }) => location,
                ref b => panic!("{:?} has binding {b:?}", m.name),
            };
            let scalar_ty = |s: naga::Scalar, n: u32| match s.kind {
                naga::ScalarKind::Float if s.width == 4 => Ty::F32(n),
                naga::ScalarKind::Uint if s.width == 4 => Ty::U32(n),
                _ => Ty::Other,
            };
            let ty = match module.types[m.ty].inner {
                naga::TypeInner::Scalar(s) => scalar_ty(s, 1),
                naga::TypeInner::Vector { size, scalar } => scalar_ty(scalar, size as u32),
                _ => Ty::Other,
            };
            (m.name.clone().unwrap_or_default(), location, ty)
        })
        .collect()
}
