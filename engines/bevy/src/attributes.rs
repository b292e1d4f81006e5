//! The format's fur vertex attributes (FORMAT.md "Fur vertex attributes",
//! `furbake_core::format::Attribute`) as Bevy mesh attributes: the one table from glTF
//! attribute to Bevy attribute and to the location `fur.wgsl`'s `FurVertex` reads it at.
//!
//! Bevy's glTF loader knows POSITION, NORMAL, TEXCOORD_0/1, COLOR_0, JOINTS_0 and WEIGHTS_0,
//! and `_`-named attributes registered with it, but drops TEXCOORD_2, TEXCOORD_3 and COLOR_1. So the
//! plugin builds each fur primitive's mesh itself from this table (`load.rs`).

use bevy::mesh::{Mesh, MeshVertexAttribute, VertexFormat};
use furbake_core::format::Attribute;

/// `_FUR`: the unit fur direction (its name from the format mirror). The layer is
/// `TEXCOORD_1.x` (Bevy's UV_1).
pub const ATTRIBUTE_FUR: MeshVertexAttribute = MeshVertexAttribute::new(
    Attribute::Fur.name(),
    0x6675_7262_616b_0011,
    VertexFormat::Float32x3,
);
/// `TEXCOORD_2`: (length factor, density factor).
pub const ATTRIBUTE_FUR_FACTORS: MeshVertexAttribute = MeshVertexAttribute::new(
    "FUR_FACTORS",
    0x6675_7262_616b_0012,
    VertexFormat::Float32x2,
);
/// `TEXCOORD_3`: the skin's UV for its base colour texture.
pub const ATTRIBUTE_COLOUR_UV: MeshVertexAttribute = MeshVertexAttribute::new(
    "FUR_COLOUR_UV",
    0x6675_7262_616b_0013,
    VertexFormat::Float32x2,
);

/// `COLOR_1`: the skin's vertex colour (its `COLOR_0`, linear rgba) at the base vertex.
pub const ATTRIBUTE_SKIN_COLOUR: MeshVertexAttribute = MeshVertexAttribute::new(
    "FUR_SKIN_COLOUR",
    0x6675_7262_616b_0014,
    VertexFormat::Float32x4,
);

/// How a fur attribute reaches Bevy: the Bevy attribute and the shader location, or why the
/// plugin leaves it out.
#[derive(Debug, Clone, Copy)]
pub enum Mapping {
    Vertex(MeshVertexAttribute, u32),
    /// Not uploaded; the reason is what the docs say.
    Unused(&'static str),
}

/// Every fur attribute of the format, mapped. `fur.wgsl`'s `FurVertex` has these locations.
pub fn mapping(attribute: Attribute) -> Mapping {
    use Mapping::*;
    match attribute {
        Attribute::Position => Vertex(Mesh::ATTRIBUTE_POSITION, 0),
        Attribute::Normal => Vertex(Mesh::ATTRIBUTE_NORMAL, 1),
        Attribute::Texcoord0 => Vertex(Mesh::ATTRIBUTE_UV_0, 2),
        Attribute::Texcoord1 => Vertex(Mesh::ATTRIBUTE_UV_1, 3),
        Attribute::FurFactors => Vertex(ATTRIBUTE_FUR_FACTORS, 4),
        Attribute::Fur => Vertex(ATTRIBUTE_FUR, 5),
        Attribute::Joints0 => Vertex(Mesh::ATTRIBUTE_JOINT_INDEX, 6),
        Attribute::Weights0 => Vertex(Mesh::ATTRIBUTE_JOINT_WEIGHT, 7),
        Attribute::ColourUv => Vertex(ATTRIBUTE_COLOUR_UV, 8),
        Attribute::Color0 => Unused(
            "COLOR_0 is the stock viewers' colour; the shader takes the skin material's colour",
        ),
        Attribute::SkinColour => Vertex(ATTRIBUTE_SKIN_COLOUR, 9),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_attribute_is_mapped_to_its_own_location_and_a_format_that_holds_it() {
        let mut locations = Vec::new();
        for a in Attribute::ALL {
            if let Mapping::Vertex(bevy_attribute, location) = mapping(a) {
                assert!(
                    !locations.contains(&location),
                    "{a:?}: location {location} twice"
                );
                locations.push(location);
                let (_, count, _) = a.storage();
                let components = match bevy_attribute.format {
                    VertexFormat::Float32x2 => 2,
                    VertexFormat::Float32x3 => 3,
                    VertexFormat::Float32x4 | VertexFormat::Uint16x4 => 4,
                    other => panic!("{a:?}: unexpected Bevy format {other:?}"),
                };
                assert_eq!(components, count, "{a:?}");
            }
        }
        for location in locations {
            let wgsl = include_str!("fur.wgsl");
            assert!(
                wgsl.contains(&format!("@location({location})")),
                "location {location}"
            );
        }
    }
}
