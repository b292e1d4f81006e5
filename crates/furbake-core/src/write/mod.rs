//! glTF/GLB writer.
