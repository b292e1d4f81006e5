//! Reading a baked file back ([`read`]) and checking it against the format contract in
//! FORMAT.md ([`check`], one function per rule). The viewer renders what [`read_baked`]
//! returns; tests and `furbake inspect` report what [`check()`] finds.

pub(crate) mod check;
mod instances;
pub(crate) mod kept;
pub(crate) mod read;
mod read_v2;
mod version;

pub use check::{check, check_baked, Report};
pub use instances::node_instances;
pub use kept::kept;
pub use read::{
    index_list, mesh_extras, read_float_attr, read_fur_directions, read_joints, AlphaMode,
    BakedFile, ColourImage, DrawPart, FurView, MaterialLook, PartKind,
};
pub use version::read_baked;
