//! What of the input the bake does not carry yet, said out loud: the loader merges every
//! primitive into one mesh with one skin material, so the user is told exactly which materials,
//! material properties, morph targets, cameras and lights are left behind (nothing is lost
//! silently). One warning per kind of loss.

use super::scene::Job;

/// The warnings for what a bake of `jobs` (the primitives read) drops from `gltf`.
pub fn dropped(gltf: &gltf::Gltf, jobs: &[Job]) -> Vec<String> {
    let mut out = Vec::new();
    let name = |m: &gltf::Material| match (m.index(), m.name()) {
        (Some(_), Some(n)) => format!("'{n}'"),
        (Some(i), None) => format!("#{i}"),
        (None, _) => "the default material".to_string(),
    };
    let mut materials: Vec<gltf::Material> = Vec::new();
    for job in jobs {
        let m = job.primitive.material();
        if !materials.iter().any(|k| k.index() == m.index()) {
            materials.push(m);
        }
    }
    if materials.len() > 1 {
        let names: Vec<String> = materials.iter().map(name).collect();
        out.push(format!(
            "{} materials ({}) are merged into one: every part takes the base colour texture of {} \
             (or the fur colour); the other materials are dropped",
            materials.len(),
            names.join(", "),
            names[0]
        ));
    }
    if let Some(first) = materials.first().filter(|m| m.index().is_some()) {
        let pbr = first.pbr_metallic_roughness();
        let mut lost = Vec::new();
        if pbr.base_color_factor() != [1.0; 4] {
            lost.push("baseColorFactor");
        }
        if pbr.metallic_roughness_texture().is_some() {
            lost.push("metallicRoughnessTexture");
        }
        if first.normal_texture().is_some() {
            lost.push("normalTexture");
        }
        if first.occlusion_texture().is_some() {
            lost.push("occlusionTexture");
        }
        if first.emissive_texture().is_some() || first.emissive_factor() != [0.0; 3] {
            lost.push("emissive");
        }
        if first.alpha_mode() != gltf::material::AlphaMode::Opaque {
            lost.push("alphaMode");
        }
        if first.double_sided() {
            lost.push("doubleSided");
        }
        let json = &gltf.document.as_json().materials[first.index().expect("checked")];
        let extensions = json
            .extensions
            .as_ref()
            .and_then(|e| serde_json::to_value(e).ok())
            .and_then(|v| v.as_object().map(|o| !o.is_empty()))
            .unwrap_or(false);
        if extensions {
            lost.push("extensions");
        }
        if !lost.is_empty() {
            out.push(format!(
                "material {}: {} not carried (the skin keeps only the base colour texture)",
                name(first),
                lost.join(", ")
            ));
        }
    }
    if jobs.len() > 1 {
        out.push(format!(
            "{} primitives are merged into one mesh (node hierarchy and names flattened)",
            jobs.len()
        ));
    }
    let targets = jobs
        .iter()
        .filter(|j| j.primitive.morph_targets().next().is_some())
        .count();
    if targets > 0 {
        out.push(format!(
            "{targets} primitive(s) have morph targets: they are dropped (the fur does not follow blend shapes)"
        ));
    }
    let cameras = gltf.document.cameras().count();
    if cameras > 0 {
        out.push(format!("{cameras} camera(s) dropped"));
    }
    if let Some(lights) = gltf
        .document
        .as_json()
        .extensions
        .as_ref()
        .and_then(|e| serde_json::to_value(e).ok())
        .and_then(|v| v.get("KHR_lights_punctual").cloned())
    {
        let n = lights
            .get("lights")
            .and_then(|l| l.as_array())
            .map_or(0, Vec::len);
        if n > 0 {
            out.push(format!("{n} light(s) (KHR_lights_punctual) dropped"));
        }
    }
    out
}
