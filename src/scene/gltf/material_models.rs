//! The glTF material extensions read from their JSON rather than through the gltf crate:
//! KHR_materials_pbrSpecularGlossiness, KHR_materials_specular, KHR_materials_ior and
//! KHR_materials_clearcoat.
//!
//! The crate is built without their features, so the schemas' ranges are ours to check, each
//! value with a message that names the field: a value outside its schema's range is an error,
//! not clamped, since the extensions state ranges and no clamp (KHR_materials_specular's color
//! factor alone may exceed 1; F0 is clamped after it, as that extension's own formula does).

use glam::{Vec3, Vec4};
use serde_json::Value;

use crate::scene::Dielectric;

/// KHR_materials_pbrSpecularGlossiness's name.
pub(super) const SPECULAR_GLOSSINESS: &str = "KHR_materials_pbrSpecularGlossiness";
/// KHR_materials_specular's name.
pub(super) const SPECULAR: &str = "KHR_materials_specular";
/// KHR_materials_ior's name.
pub(super) const IOR: &str = "KHR_materials_ior";
/// KHR_materials_clearcoat's name.
pub(super) const CLEARCOAT: &str = "KHR_materials_clearcoat";

/// A texture reference of an extension's JSON (glTF's textureInfo): the texture's index, its
/// texCoord, and its own KHR_texture_transform object, if any.
#[derive(Debug)]
pub(super) struct TextureInfo {
    pub index: usize,
    pub tex_coord: u32,
    pub transform: Option<Value>,
}

/// KHR_materials_pbrSpecularGlossiness's fields, each checked (the schema's defaults where
/// absent).
pub(super) struct SpecularGlossinessJson {
    /// `diffuseFactor`, RGBA in [0, 1]; default 1.
    pub diffuse: Vec4,
    /// `specularFactor`, in [0, 1]; default 1.
    pub specular: Vec3,
    /// `glossinessFactor`, in [0, 1]; default 1.
    pub glossiness: f32,
    /// `diffuseTexture` (sRGB RGBA).
    pub diffuse_texture: Option<TextureInfo>,
    /// `specularGlossinessTexture` (specular RGB in sRGB, glossiness A linear).
    pub specular_glossiness_texture: Option<TextureInfo>,
}

/// A material's KHR_materials_pbrSpecularGlossiness, if it has one.
pub(super) fn specular_glossiness(m: &gltf::Material) -> Result<Option<SpecularGlossinessJson>, String> {
    let Some(v) = m.extension_value(SPECULAR_GLOSSINESS) else { return Ok(None) };
    let at = |key: &str| format!("{SPECULAR_GLOSSINESS}.{key}");
    let diffuse = match v.get("diffuseFactor") {
        None => Vec4::ONE,
        Some(f) => Vec4::from_array(
            unit_numbers::<4>(f)
                .ok_or_else(|| format!("{} must be four numbers in [0, 1], got {f}", at("diffuseFactor")))?,
        ),
    };
    let specular = match v.get("specularFactor") {
        None => Vec3::ONE,
        Some(f) => Vec3::from_array(
            unit_numbers::<3>(f)
                .ok_or_else(|| format!("{} must be three numbers in [0, 1], got {f}", at("specularFactor")))?,
        ),
    };
    let glossiness = match v.get("glossinessFactor") {
        None => 1.0,
        Some(f) => {
            unit_number(f).ok_or_else(|| format!("{} must be a number in [0, 1], got {f}", at("glossinessFactor")))?
        }
    };
    Ok(Some(SpecularGlossinessJson {
        diffuse,
        specular,
        glossiness,
        diffuse_texture: texture_info(v.get("diffuseTexture"), &at("diffuseTexture"))?,
        specular_glossiness_texture: texture_info(
            v.get("specularGlossinessTexture"),
            &at("specularGlossinessTexture"),
        )?,
    }))
}

/// A metallic-roughness material's KHR_materials_specular and KHR_materials_ior factors, if it
/// has either (the other's defaults fill in). KHR_materials_specular's textures are
/// [`specular_textures`]'.
pub(super) fn dielectric(m: &gltf::Material) -> Result<Option<Dielectric>, String> {
    let (specular, ior) = (m.extension_value(SPECULAR), m.extension_value(IOR));
    if specular.is_none() && ior.is_none() {
        return Ok(None);
    }
    let mut d = Dielectric::default();
    if let Some(v) = ior
        && let Some(i) = v.get("ior")
    {
        // The schema: exactly 0 (a Fresnel term of 1) or at least 1.
        d.ior = i
            .as_f64()
            .map(|i| i as f32)
            .filter(|i| i.is_finite() && (*i == 0.0 || *i >= 1.0))
            .ok_or_else(|| format!("{IOR}.ior must be 0 or a number of at least 1, got {i}"))?;
    }
    if let Some(v) = specular {
        if let Some(f) = v.get("specularFactor") {
            d.specular = unit_number(f)
                .ok_or_else(|| format!("{SPECULAR}.specularFactor must be a number in [0, 1], got {f}"))?;
        }
        if let Some(f) = v.get("specularColorFactor") {
            d.specular_color = numbers::<3>(f)
                .filter(|c| c.iter().all(|x| *x >= 0.0))
                .map(Vec3::from_array)
                .ok_or_else(|| format!("{SPECULAR}.specularColorFactor must be three numbers >= 0, got {f}"))?;
        }
    }
    Ok(Some(d))
}

/// KHR_materials_specular's `specularTexture` (its alpha scales specularFactor, linear) and
/// `specularColorTexture` (its RGB scales specularColorFactor, sRGB), where the material has
/// them.
pub(super) fn specular_textures(m: &gltf::Material) -> Result<[Option<TextureInfo>; 2], String> {
    let Some(v) = m.extension_value(SPECULAR) else { return Ok([None, None]) };
    let info = |key: &str| texture_info(v.get(key), &format!("{SPECULAR}.{key}"));
    Ok([info("specularTexture")?, info("specularColorTexture")?])
}

/// KHR_materials_clearcoat's fields, each checked (the schema's defaults where absent).
pub(super) struct ClearcoatJson {
    /// `clearcoatFactor`, in [0, 1]; default 0.
    pub factor: f32,
    /// `clearcoatRoughnessFactor`, in [0, 1]; default 0.
    pub roughness: f32,
    /// `clearcoatTexture` (linear, R).
    pub texture: Option<TextureInfo>,
    /// `clearcoatRoughnessTexture` (linear, G).
    pub roughness_texture: Option<TextureInfo>,
    /// `clearcoatNormalTexture` (linear, tangent space).
    pub normal_texture: Option<TextureInfo>,
    /// `clearcoatNormalTexture.scale`, finite; default 1.
    pub normal_scale: f32,
}

/// A material's KHR_materials_clearcoat, if it has one that shows: a clearcoatFactor of 0 (the
/// schema's default) disables the layer (the extension's spec), and is read as no clearcoat.
pub(super) fn clearcoat(m: &gltf::Material) -> Result<Option<ClearcoatJson>, String> {
    let Some(v) = m.extension_value(CLEARCOAT) else { return Ok(None) };
    let at = |key: &str| format!("{CLEARCOAT}.{key}");
    let factor = |key: &str| match v.get(key) {
        None => Ok(0.0),
        Some(f) => unit_number(f).ok_or_else(|| format!("{} must be a number in [0, 1], got {f}", at(key))),
    };
    let (factor, roughness) = (factor("clearcoatFactor")?, factor("clearcoatRoughnessFactor")?);
    if factor == 0.0 {
        return Ok(None);
    }
    let normal = v.get("clearcoatNormalTexture");
    let normal_scale = match normal.and_then(|n| n.get("scale")) {
        None => 1.0,
        Some(s) => s
            .as_f64()
            .map(|s| s as f32)
            .filter(|s| s.is_finite())
            .ok_or_else(|| format!("{} must be a finite number, got {s}", at("clearcoatNormalTexture.scale")))?,
    };
    Ok(Some(ClearcoatJson {
        factor,
        roughness,
        texture: texture_info(v.get("clearcoatTexture"), &at("clearcoatTexture"))?,
        roughness_texture: texture_info(v.get("clearcoatRoughnessTexture"), &at("clearcoatRoughnessTexture"))?,
        normal_texture: texture_info(normal, &at("clearcoatNormalTexture"))?,
        normal_scale,
    }))
}

/// A textureInfo object: `index` (required), `texCoord` (0 unless stated) and its extensions'
/// KHR_texture_transform.
fn texture_info(v: Option<&Value>, at: &str) -> Result<Option<TextureInfo>, String> {
    let Some(v) = v else { return Ok(None) };
    let whole = |key: &str| v.get(key).map(|i| i.as_u64().and_then(|i| u32::try_from(i).ok()).ok_or(i));
    let index = match whole("index") {
        Some(Ok(i)) => i as usize,
        Some(Err(i)) => return Err(format!("{at}.index must be a whole number, got {i}")),
        None => return Err(format!("{at} has no index")),
    };
    let tex_coord = match whole("texCoord") {
        None => 0,
        Some(Ok(t)) => t,
        Some(Err(t)) => return Err(format!("{at}.texCoord must be a whole number, got {t}")),
    };
    let transform = v.get("extensions").and_then(|e| e.get("KHR_texture_transform")).cloned();
    Ok(Some(TextureInfo { index, tex_coord, transform }))
}

/// `N` finite numbers.
fn numbers<const N: usize>(v: &Value) -> Option<[f32; N]> {
    let a = v.as_array().filter(|a| a.len() == N)?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64().map(|x| x as f32).filter(|x| x.is_finite())?;
    }
    Some(out)
}

/// `N` numbers in [0, 1].
fn unit_numbers<const N: usize>(v: &Value) -> Option<[f32; N]> {
    numbers::<N>(v).filter(|a| a.iter().all(|x| (0.0..=1.0).contains(x)))
}

/// One number in [0, 1].
fn unit_number(v: &Value) -> Option<f32> {
    v.as_f64().map(|x| x as f32).filter(|x| (0.0..=1.0).contains(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn factors_are_checked_against_their_ranges() {
        assert_eq!(unit_numbers::<3>(&json!([0.0, 0.5, 1.0])), Some([0.0, 0.5, 1.0]));
        assert_eq!(unit_numbers::<3>(&json!([0.0, 0.5, 1.5])), None);
        assert_eq!(unit_numbers::<3>(&json!([0.0, 0.5])), None);
        assert_eq!(unit_number(&json!(-0.1)), None);
        assert_eq!(numbers::<3>(&json!([2.0, 0.0, "x"])), None);
        let info = json!({"index": 3, "texCoord": 1, "extensions": {"KHR_texture_transform": {"rotation": 1.0}}});
        let t = texture_info(Some(&info), "t").unwrap().unwrap();
        assert_eq!((t.index, t.tex_coord, t.transform.is_some()), (3, 1, true));
        assert!(texture_info(Some(&json!({"texCoord": 0})), "t").unwrap_err().contains("no index"));
        assert!(texture_info(Some(&json!({"index": -1})), "t").unwrap_err().contains("whole number"));
    }
}
