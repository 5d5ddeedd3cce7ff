//! The checks every scene passes before a renderer takes it.
//!
//! One error type with the item and the problem, so the message always says which material,
//! light, mesh or camera is wrong ("light 2 \"lamp\": attenuation (0, 0, 0) is all zero").

use glam::{Mat3, Vec3};
use std::f32::consts::{FRAC_PI_2, PI};

use super::{AlphaMode, Camera, Light, LightKind, Material, Mesh, Projection, Scene, SpotCone, Texture, level_size};

/// A scene that breaks a rule of the model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{item}: {problem}")]
pub struct SceneError {
    /// The offending item, e.g. `light 2 "lamp"`.
    pub item: String,
    /// What is wrong with it.
    pub problem: String,
}

fn label(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("{kind} {index} \"{name}\""),
        None => format!("{kind} {index}"),
    }
}

fn fail(item: &str, problem: impl Into<String>) -> SceneError {
    SceneError { item: item.to_string(), problem: problem.into() }
}

fn is_color(c: Vec3) -> bool {
    c.is_finite() && c.min_element() >= 0.0
}

fn fmt3(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

impl Scene {
    /// Checks the whole scene; the first problem found is the error.
    pub fn validate(&self) -> Result<(), SceneError> {
        validate_ambient(self.ambient)?;
        for (i, t) in self.textures.iter().enumerate() {
            check_texture(t).map_err(|p| fail(&label("texture", i, t.name.as_deref()), p))?;
        }
        for (i, m) in self.materials.iter().enumerate() {
            check_material(m, &self.textures).map_err(|p| fail(&label("material", i, m.name.as_deref()), p))?;
        }
        validate_lights(&self.lights)?;
        for (i, m) in self.meshes.iter().enumerate() {
            check_mesh(m, self.materials.len()).map_err(|p| fail(&label("mesh", i, m.name.as_deref()), p))?;
        }
        for (i, inst) in self.instances.iter().enumerate() {
            let item = label("instance", i, None);
            if inst.mesh >= self.meshes.len() {
                return Err(fail(&item, format!("mesh {} does not exist ({} meshes)", inst.mesh, self.meshes.len())));
            }
            if !inst.world_from_model.is_finite() {
                return Err(fail(&item, "transform is not finite"));
            }
            // A zero determinant (a zero scale) hides the instance; see Instance::is_hidden.
            let det = Mat3::from_mat4(inst.world_from_model).determinant();
            if !det.is_finite() {
                return Err(fail(&item, "transform's determinant is not finite"));
            }
        }
        for (i, c) in self.cameras.iter().enumerate() {
            check_camera(c).map_err(|p| fail(&label("camera", i, c.name.as_deref()), p))?;
        }
        Ok(())
    }
}

/// Checks an ambient intensity on its own (for one set after upload).
pub fn validate_ambient(ambient: Vec3) -> Result<(), SceneError> {
    if is_color(ambient) {
        Ok(())
    } else {
        Err(fail("scene", format!("ambient {} must be finite and >= 0", fmt3(ambient))))
    }
}

/// Checks lights on their own (for lights replaced after upload).
pub fn validate_lights(lights: &[Light]) -> Result<(), SceneError> {
    for (i, l) in lights.iter().enumerate() {
        check_light(l).map_err(|p| fail(&label("light", i, l.name.as_deref()), p))?;
    }
    Ok(())
}

/// Checks a camera on its own (for a view's camera, which need not come from the scene).
pub fn validate_camera(camera: &Camera) -> Result<(), SceneError> {
    let item = match &camera.name {
        Some(name) => format!("camera \"{name}\""),
        None => "camera".to_string(),
    };
    check_camera(camera).map_err(|p| fail(&item, p))
}

fn check_texture(t: &Texture) -> Result<(), String> {
    if t.width == 0 || t.height == 0 {
        return Err(format!("size {}x{} is empty", t.width, t.height));
    }
    if t.levels.is_empty() {
        return Err("has no level 0".into());
    }
    for (level, data) in t.levels.iter().enumerate() {
        let (w, h) = level_size(t.width, t.height, level);
        if data.len() != (w as usize) * (h as usize) * 4 {
            return Err(format!("level {level} holds {} bytes, not {w}x{h}x4", data.len()));
        }
    }
    Ok(())
}

fn check_material(m: &Material, textures: &[Texture]) -> Result<(), String> {
    for (name, k) in [("k_e", m.k_e), ("k_a", m.k_a), ("k_d", m.k_d), ("k_s", m.k_s)] {
        if !is_color(k) {
            return Err(format!("{name} {} must be finite and >= 0", fmt3(k)));
        }
    }
    if !(m.n_s.is_finite() && m.n_s >= 0.0) {
        return Err(format!("n_s {} must be finite and >= 0", m.n_s));
    }
    if !(0.0..=1.0).contains(&m.alpha) {
        return Err(format!("alpha {} must be in [0, 1]", m.alpha));
    }
    if let AlphaMode::Mask { cutoff } = m.alpha_mode
        && !(cutoff.is_finite() && cutoff >= 0.0)
    {
        return Err(format!("alphaCutoff {cutoff} must be finite and >= 0"));
    }
    if let Some(mr) = &m.metallic_roughness
        && !(is_color(mr.base_color) && mr.metallic.is_finite() && mr.roughness.is_finite())
    {
        return Err(format!("metallic-roughness inputs {mr:?} must be finite and >= 0"));
    }
    // KHR_materials_ior's schema: ior is 0 (its special value) or at least 1;
    // KHR_materials_specular's: specularFactor in [0, 1], specularColorFactor >= 0.
    if let Some(d) = m.metallic_roughness.and_then(|mr| mr.dielectric)
        && !(d.ior.is_finite()
            && (d.ior == 0.0 || d.ior >= 1.0)
            && (0.0..=1.0).contains(&d.specular)
            && is_color(d.specular_color))
    {
        return Err(format!(
            "KHR_materials_specular/ior inputs {d:?}: ior must be 0 or at least 1, specular in [0, 1], specular color finite and >= 0"
        ));
    }
    if let Some(sg) = &m.specular_glossiness {
        if m.metallic_roughness.is_some() {
            return Err("converts both from metallic-roughness and from specular-glossiness; it can be only one".into());
        }
        if !(is_color(sg.diffuse) && is_color(sg.specular) && sg.glossiness.is_finite()) {
            return Err(format!("specular-glossiness inputs {sg:?} must be finite and >= 0"));
        }
    }
    if !(m.normal_scale.is_finite() && (0.0..=1.0).contains(&m.occlusion_strength)) {
        return Err(format!(
            "normal scale {} must be finite and occlusion strength {} in [0, 1]",
            m.normal_scale, m.occlusion_strength
        ));
    }
    // KHR_materials_clearcoat's schema: both factors in [0, 1].
    if let Some(cc) = &m.clearcoat
        && !((0.0..=1.0).contains(&cc.factor) && (0.0..=1.0).contains(&cc.roughness) && cc.normal_scale.is_finite())
    {
        return Err(format!("clearcoat {cc:?}: factor and roughness must be in [0, 1], the normal scale finite"));
    }
    let slots = [
        ("base color", m.textures.base_color),
        ("metallic-roughness", m.textures.metallic_roughness),
        ("emissive", m.textures.emissive),
        ("normal", m.textures.normal),
        ("occlusion", m.textures.occlusion),
        ("clearcoat", m.textures.clearcoat),
        ("clearcoat roughness", m.textures.clearcoat_roughness),
        ("clearcoat normal", m.textures.clearcoat_normal),
        ("specular", m.textures.specular),
        ("specular color", m.textures.specular_color),
    ];
    for (slot, r) in slots {
        let Some(r) = r else { continue };
        if r.texture >= textures.len() {
            return Err(format!("{slot} texture {} does not exist ({} textures)", r.texture, textures.len()));
        }
        if r.tex_coord > 1 {
            return Err(format!("{slot} texture uses TEXCOORD_{}; only 0 and 1 are read", r.tex_coord));
        }
        if !r.transform.is_finite() {
            return Err(format!("{slot} texture transform is not finite"));
        }
    }
    Ok(())
}

fn check_direction(d: Vec3) -> Result<(), String> {
    if d.is_finite() && d.length_squared() > 0.0 {
        Ok(())
    } else {
        Err(format!("direction {} must be a finite non-zero vector", fmt3(d)))
    }
}

fn check_light(l: &Light) -> Result<(), String> {
    if !is_color(l.intensity) {
        return Err(format!("intensity {} must be finite and >= 0", fmt3(l.intensity)));
    }
    let check_point = |position: Vec3, att: super::Attenuation, range: Option<f32>| {
        if !position.is_finite() {
            return Err(format!("position {} is not finite", fmt3(position)));
        }
        let abc = Vec3::new(att.a, att.b, att.c);
        if !is_color(abc) {
            return Err(format!("attenuation {} must be finite and >= 0", fmt3(abc)));
        }
        if abc == Vec3::ZERO {
            return Err("attenuation (0, 0, 0) is all zero; a, b, c must be >= 0 and not all zero".into());
        }
        match range {
            Some(r) if !(r.is_finite() && r > 0.0) => Err(format!("range {r} must be finite and > 0")),
            _ => Ok(()),
        }
    };
    match &l.kind {
        LightKind::Directional { direction } => check_direction(*direction),
        LightKind::Point { position, attenuation, range } => check_point(*position, *attenuation, *range),
        LightKind::Spot { position, direction, attenuation, range, cone } => {
            check_point(*position, *attenuation, *range)?;
            check_direction(*direction)?;
            match *cone {
                SpotCone::Lecture { cutoff, exponent } => {
                    // Beyond 90° the "cone" would light points behind the spot, which neither
                    // the lecture's model nor glTF's (outerConeAngle <= π/2) means.
                    if !(cutoff > 0.0 && cutoff <= FRAC_PI_2 + 1e-6) {
                        return Err(format!(
                            "cutoff {cutoff} rad ({:.1}°) must be in (0, π/2], at most 90°",
                            cutoff.to_degrees()
                        ));
                    }
                    if !(exponent.is_finite() && exponent >= 0.0) {
                        return Err(format!("exponent {exponent} must be finite and >= 0"));
                    }
                    Ok(())
                }
                SpotCone::Smooth { inner, outer } => {
                    if !(inner >= 0.0 && inner < outer && outer <= FRAC_PI_2 + 1e-6) {
                        return Err(format!(
                            "cone angles inner {inner}, outer {outer} rad must satisfy 0 <= inner < outer <= π/2"
                        ));
                    }
                    Ok(())
                }
            }
        }
    }
}

fn check_mesh(m: &Mesh, materials: usize) -> Result<(), String> {
    if m.material >= materials {
        return Err(format!("material {} does not exist ({materials} materials)", m.material));
    }
    if m.normals.len() != m.positions.len() {
        return Err(format!("{} normals for {} positions", m.normals.len(), m.positions.len()));
    }
    for (what, len) in [
        ("TEXCOORD_0", m.tex_coords.len()),
        ("TEXCOORD_1", m.tex_coords1.len()),
        ("COLOR_0", m.colors.len()),
        ("TANGENT", m.tangents.len()),
    ] {
        if len != 0 && len != m.positions.len() {
            return Err(format!("{len} {what} values for {} positions", m.positions.len()));
        }
    }
    if let Some((i, c)) = m.tex_coords.iter().chain(&m.tex_coords1).enumerate().find(|(_, c)| !c.is_finite()) {
        return Err(format!("texture coordinate {i} {c} is not finite"));
    }
    if let Some((i, c)) = m.colors.iter().enumerate().find(|(_, c)| !c.is_finite()) {
        return Err(format!("vertex color {i} {c} is not finite"));
    }
    if let Some((i, t)) = m
        .tangents
        .iter()
        .enumerate()
        .find(|(_, t)| !(t.is_finite() && t.truncate().length_squared() > 0.0 && t.w.abs() == 1.0))
    {
        return Err(format!("tangent {i} {t} must be a finite non-zero xyz with w = ±1"));
    }
    let per = m.topology.indices_per_primitive();
    if !m.indices.len().is_multiple_of(per) {
        return Err(format!("{} indices is not a whole number of {}s", m.indices.len(), m.topology.primitive_name()));
    }
    if let Some((i, p)) = m.positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(format!("position {i} {} is not finite", fmt3(*p)));
    }
    if let Some((i, n)) = m.normals.iter().enumerate().find(|(_, n)| !n.is_finite() || n.length_squared() == 0.0) {
        return Err(format!("normal {i} {} is not a finite non-zero vector", fmt3(*n)));
    }
    if let Some((i, &v)) = m.indices.iter().enumerate().find(|&(_, &v)| v as usize >= m.positions.len()) {
        return Err(format!("index {i} is {v}, past the {} vertices", m.positions.len()));
    }
    Ok(())
}

fn check_camera(c: &Camera) -> Result<(), String> {
    if !c.world_from_view.is_finite() {
        return Err("placement is not finite".into());
    }
    match c.projection {
        Projection::Perspective { yfov, aspect_ratio, znear, zfar } => {
            if !(yfov > 0.0 && yfov < PI) {
                return Err(format!("yfov {yfov} rad must be in (0, π)"));
            }
            if let Some(a) = aspect_ratio.filter(|a| !(a.is_finite() && *a > 0.0)) {
                return Err(format!("aspectRatio {a} must be finite and > 0"));
            }
            if !(znear.is_finite() && znear > 0.0) {
                return Err(format!("znear {znear} must be finite and > 0"));
            }
            if let Some(f) = zfar.filter(|f| !(f.is_finite() && *f > znear)) {
                return Err(format!("zfar {f} must be finite and > znear {znear}"));
            }
        }
        Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, distortion } => {
            let bad = distortion.and_then(|lens| lens.coefficients().into_iter().find(|(_, v)| !v.is_finite()));
            if let Some((name, value)) = bad {
                return Err(format!("distortion coefficient {name} = {value} must be finite"));
            }
            if width == 0 || height == 0 {
                return Err(format!("intrinsics stated for an empty {width}x{height} image"));
            }
            if !(fx.is_finite() && fx > 0.0 && fy.is_finite() && fy > 0.0) {
                return Err(format!("fx {fx} and fy {fy} must be finite and > 0 (pixels)"));
            }
            // A principal point more than an image's size outside the image is a mistake (a K
            // for another resolution, or normalized units), not a lens.
            let (w, h) = (width as f32, height as f32);
            if !(cx >= -w && cx <= 2.0 * w && cy >= -h && cy <= 2.0 * h) {
                return Err(format!(
                    "principal point ({cx}, {cy}) is far outside the {width}x{height} image (allowed: within one image's size of it)"
                ));
            }
            if !(znear.is_finite() && znear > 0.0) {
                return Err(format!("znear {znear} must be finite and > 0"));
            }
            if let Some(f) = zfar.filter(|f| !(f.is_finite() && *f > znear)) {
                return Err(format!("zfar {f} must be finite and > znear {znear}"));
            }
        }
        Projection::Orthographic { xmag, ymag, znear, zfar } => {
            if !(xmag.is_finite() && xmag != 0.0 && ymag.is_finite() && ymag != 0.0) {
                return Err(format!("xmag {xmag} and ymag {ymag} must be finite and non-zero"));
            }
            if !(znear.is_finite() && znear >= 0.0 && zfar.is_finite() && zfar > znear) {
                return Err(format!("znear {znear}, zfar {zfar} must satisfy 0 <= znear < zfar"));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Attenuation;
    use crate::scene::shapes;

    #[test]
    fn names_the_light_with_zero_attenuation() {
        let mut scene = Scene::new();
        scene.lights.push(Light::directional(Vec3::NEG_Z, Vec3::ONE));
        scene.lights.push(Light::point(Vec3::ZERO, Vec3::ONE, Attenuation::new(0.0, 0.0, 0.0)).named("lamp"));
        let err = scene.validate().unwrap_err();
        assert_eq!(err.item, "light 1 \"lamp\"");
        assert!(err.to_string().contains("all zero"), "{err}");
    }

    #[test]
    fn catches_index_past_the_vertices_and_missing_material() {
        let mut scene = Scene::new();
        let mut mesh = shapes::quad(1.0, 0.0, 0);
        scene.add_mesh(mesh.clone());
        assert!(scene.validate().unwrap_err().problem.contains("material 0 does not exist"));
        scene.add_material(Material::default());
        mesh.indices[4] = 9;
        scene.meshes[0] = mesh;
        let err = scene.validate().unwrap_err();
        assert!(err.to_string().starts_with("mesh 0 \"quad\": index 4 is 9"), "{err}");
    }

    #[test]
    fn rejects_negative_coefficients_and_bad_cones() {
        let mut scene = Scene::new();
        scene.add_material(Material::new(Vec3::new(0.5, -0.1, 0.5), Vec3::ZERO, 1.0));
        assert!(scene.validate().unwrap_err().problem.starts_with("k_a"));
        scene.materials[0] = Material::default();
        let cone = SpotCone::Smooth { inner: 0.5, outer: 0.4 };
        scene.lights.push(Light::spot(Vec3::ZERO, Vec3::NEG_Y, Vec3::ONE, Attenuation::NONE, cone));
        assert!(scene.validate().unwrap_err().problem.contains("inner"));
    }
}
