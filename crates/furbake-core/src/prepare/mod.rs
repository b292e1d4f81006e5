//! Preparation of the base mesh before extrusion.
