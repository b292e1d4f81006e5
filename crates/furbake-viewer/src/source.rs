//! Where a mesh comes from: a baked file, or a `demo:` spec baked on the spot.

use std::path::{Path, PathBuf};

use furbake_core::bake::scene::BakedScene;
use furbake_core::format::NoiseKind;
use furbake_core::pipeline::{self, Input};
use furbake_core::{demo, params::UvMode, BakeParams, FurExtras, Length};

use crate::error::{Result, ViewerError};
use crate::mesh::{self, ViewMesh};

/// Loads what `furbake view FILE` names: a baked .glb/.gltf, or `demo:sphere` /
/// `demo:cube` / `demo:torus`, baked with the core's default parameters.
pub fn load_source(path: &Path) -> Result<ViewMesh> {
    let text = path.to_string_lossy();
    if text.starts_with("demo:") {
        return bake_source(
            &text,
            &BakeParams {
                source: text.to_string(),
                ..BakeParams::default()
            },
        );
    }
    if !path.exists() {
        return Err(ViewerError::File {
            path: path.to_path_buf(),
            message: "no such file".into(),
        });
    }
    let m = mesh::load_view_mesh(path)?;
    m.validate().map_err(|e| ViewerError::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(m)
}

fn file_err(source: &str, message: impl std::fmt::Display) -> ViewerError {
    ViewerError::File {
        path: PathBuf::from(source),
        message: message.to_string(),
    }
}

/// Bakes the source (a `demo:` spec or a mesh file) with `params` through the core's one
/// pipeline ([`bake`]).
pub fn bake_source(source: &str, params: &BakeParams) -> Result<ViewMesh> {
    let input = match source {
        "demo:sphere" => Input::Demo,
        "demo:cube" => Input::Mesh(demo::cube(1.0)),
        "demo:torus" => Input::Mesh(demo::torus(1.0, 0.4, 64, 32)),
        s if s.starts_with("demo:") => {
            return Err(file_err(
                s,
                "unknown demo mesh (expected demo:sphere, demo:cube or demo:torus)",
            ))
        }
        path => Input::File(PathBuf::from(path)),
    };
    // A mesh without UVs needs a generated projection; the file does not record which one
    // it was baked with, so the box projection stands in.
    let mut params = params.clone();
    if params.uv == UvMode::Input {
        params.uv = UvMode::InputOrBox;
    }
    bake(input, &params).map_err(|e| file_err(source, e))
}

/// Bakes `input` with `params` through the core's one pipeline and reads the result back as
/// its file ([`read_back`]), checked ([`ViewMesh::validate`]). The viewer's re-bake, its tests
/// and its benches draw what the baker writes, so none can drift from the format.
pub fn bake(input: Input, params: &BakeParams) -> Result<ViewMesh> {
    let named = match &input {
        Input::File(p) | Input::Bytes { path: p, .. } => p.display().to_string(),
        Input::Demo | Input::Mesh(_) => params.source.clone(),
    };
    let asset = pipeline::run(input, params, &mut pipeline::Silent)
        .map_err(|e| file_err(&named, e))?
        .scene;
    let (m, _) = read_back(&asset)?;
    m.validate().map_err(|e| file_err(&named, e))?;
    Ok(m)
}

/// A baked scene as the viewer sees its file: written as a GLB by the core's writer into a
/// fresh temporary folder (callers bake in parallel) and read back through the core's reader
/// ([`mesh::load_view_mesh`]). Returns the mesh and the file's size in bytes.
pub fn read_back(asset: &BakedScene) -> Result<(ViewMesh, u64)> {
    let dir = tempfile::tempdir().map_err(|e| file_err("temporary folder", e))?;
    let path = dir.path().join("baked.glb");
    furbake_core::write::write_glb(asset, &path)
        .map_err(|e| file_err(&path.display().to_string(), e))?;
    let bytes = std::fs::metadata(&path)
        .map_err(|e| file_err(&path.display().to_string(), e))?
        .len();
    Ok((mesh::load_view_mesh(&path)?, bytes))
}

/// The bake parameters a file was made with, from its extras (for re-baking).
pub fn params_from_extras(x: &FurExtras) -> BakeParams {
    BakeParams {
        shells: furbake_core::Shells::Fixed(x.shells),
        length: Length::Absolute(x.length),
        density: x.noise_density,
        seed: x.seed,
        noise_kind: NoiseKind::from_name(&x.noise_kind).unwrap_or(NoiseKind::Classic),
        noise_size: Some(x.noise_size),
        noise_frequency: x.noise_frequency,
        shader: x.shader_defaults,
        // The file's own gravity and movement, not the length-scaled defaults: a re-bake keeps
        // what the file records, a custom `--gravity` included.
        gravity_force: Some(x.shader_defaults.gravity_force),
        movement_scale: Some(x.shader_defaults.movement_scale),
        fur_colour: x
            .fur_colour_override
            .then_some(x.shader_defaults.base_colour),
        source: x.source.clone(),
        // The comb as recorded (a flow map image read again from its path; `None` when it
        // no longer reads: see `reload`).
        comb: x.comb.as_ref().and_then(|c| {
            Some(furbake_core::params::Comb {
                source: furbake_core::params::CombSource::parse(&c.source).ok()?,
                strength: c.strength,
                label: c.source.clone(),
            })
        }),
        clump: x.clump,
        ..BakeParams::default()
    }
}

/// The window's reload key: re-bakes from `extras.source` when it is a `demo:` spec or an
/// existing mesh path (with the file's own bake parameters), otherwise re-reads the file the
/// viewer was opened with (which picks up a bake done outside the viewer).
pub fn reload(opened: &Path, current: &ViewMesh) -> Result<ViewMesh> {
    let src = current.extras.source.as_str();
    let params = params_from_extras(&current.extras);
    // A comb whose flow map no longer reads cannot be re-baked: the file is re-read instead.
    let combable = current.extras.comb.is_none() || params.comb.is_some();
    if combable && (src.starts_with("demo:") || (!src.is_empty() && Path::new(src).is_file())) {
        return bake_source(src, &params);
    }
    load_source(opened)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record as a bake writes it.
    fn extras() -> FurExtras {
        FurExtras {
            format_version: furbake_core::FORMAT_VERSION,
            primitives: Default::default(),
            shells: 8,
            reference_shells: 32,
            length: 0.2,
            shell_spacing: 0.025,
            noise_kind: "classic".into(),
            noise_size: 64,
            noise_frequency: 8.0,
            noise_density: 1.5,
            seed: 3,
            base_vertex_count: 0,
            vertex_count: 0,
            source: "demo:sphere".into(),
            shader_defaults: Default::default(),
            fins: None,
            lods: Vec::new(),
            fur_base_triangles: None,
            strand_width: None,
            fur_colour_override: false,
            comb: None,
            clump: 0.0,
        }
    }

    #[test]
    fn a_re_bake_keeps_the_files_gravity_movement_and_colour() {
        let mut x = extras();
        x.shader_defaults.density = 1.5;
        x.shader_defaults.gravity_force = 0.123;
        x.shader_defaults.movement_scale = -0.5;
        x.shader_defaults.base_colour = [0.1, 0.2, 0.3];
        x.fur_colour_override = true;
        let p = params_from_extras(&x);
        let again = furbake_core::bake::shader_defaults(x.length, &p);
        assert_eq!(again.gravity_force, 0.123, "not 0.3 x length");
        assert_eq!(again.movement_scale, -0.5);
        assert_eq!(again.base_colour, [0.1, 0.2, 0.3]);
        assert_eq!(again, x.shader_defaults);
        assert_eq!(p.comb, None);
    }

    #[test]
    fn a_re_bake_keeps_the_files_comb() {
        let mut x = extras();
        x.comb = Some(furbake_core::format::CombRecord {
            source: "down".into(),
            strength: 0.7,
        });
        let c = params_from_extras(&x).comb.expect("the comb is re-baked");
        assert_eq!(
            c.source,
            furbake_core::params::CombSource::Direction([0.0, -1.0, 0.0])
        );
        assert_eq!((c.strength, c.label.as_str()), (0.7, "down"));
        // A flow map that no longer reads is no comb to re-bake (reload re-reads the file).
        x.comb.as_mut().unwrap().source = "/nonexistent/flow.png".into();
        assert_eq!(params_from_extras(&x).comb, None);
    }

    #[test]
    fn a_re_bake_keeps_the_files_clump() {
        let mut x = extras();
        assert_eq!(params_from_extras(&x).clump, 0.0);
        x.noise_kind = "strands".into();
        x.clump = 0.8;
        let p = params_from_extras(&x);
        assert_eq!(p.clump, 0.8);
        p.check()
            .expect("a clumped strands bake is a valid re-bake");
    }
}
