//! The noise kinds the technique shades: each has its coverage rule in [`crate::reference`] and
//! its branch in the WGSL (`NOISE_<NAME>`). `furbake_core::format` re-exports the enum as the
//! FORMAT.md mirror of `extras.furbake.noise_kind`.

/// The noise kinds: `extras.furbake.noise_kind` holds [`NoiseKind::name`]. Adding one means
/// `noise/<kind>.rs` in the core, its coverage rule in [`crate::reference`] and one WGSL
/// branch (ARCHITECTURE.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NoiseKind {
    /// The technique's per-texel noise map: RGBA = n.
    #[default]
    Classic,
    /// Cellular, round tapering strands: RGB = strand height h, A = h * (1 - dist).
    Strands,
}

impl NoiseKind {
    pub const ALL: [NoiseKind; 2] = [NoiseKind::Classic, NoiseKind::Strands];

    pub fn name(self) -> &'static str {
        match self {
            NoiseKind::Classic => "classic",
            NoiseKind::Strands => "strands",
        }
    }
    pub fn from_name(name: &str) -> Option<Self> {
        NoiseKind::ALL.into_iter().find(|k| k.name() == name)
    }
    /// Every name, for help texts and argument parsers.
    pub fn names() -> [&'static str; 2] {
        NoiseKind::ALL.map(NoiseKind::name)
    }
}
