//! Loaders: GLB/glTF and OBJ into a Mesh.
