//! Read a baked file back and check it against FORMAT.md.
