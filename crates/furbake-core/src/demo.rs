//! Procedural demo meshes made by the project.
