//! The `#[repr(C)]` twins of the WGSL structs, and their conversion from the scene's types.
//!
//! Each `*Raw` type is field for field its struct in `shaders/layout.wgsl`, padding
//! included; `shader_tests.rs` compares sizes and offsets against naga's reflection of the
//! shader, so a drift fails a test instead of shading garbage. The two whose values a baked
//! module has as constants, [`LightRaw`] and [`PlainMaterialRaw`], also have their fields
//! described ([`described!`](super::fields::described), `fields.rs`): the baked WGSL is written
//! from that description, and the test compares it, types included, with the WGSL struct.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Vec3};

use crate::scene::{AlphaMode, Instance, Light, LightKind, Material, SpecularModel, SpotCone, TextureRef};

use super::fields::described;

/// WGSL `ViewUniforms`: the per-view uniform.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ViewUniforms {
    /// `clip_from_world`, column-major.
    pub clip_from_world: [[f32; 4]; 4],
    /// The eye point.
    pub eye: [f32; 3],
    /// 2^EV.
    pub exposure: f32,
    /// The camera's forward axis.
    pub view_forward: [f32; 3],
    /// 0: the word the WGSL's `opaque` xors a baked value with, so that the driver's compiler
    /// computes with the value as with one read from a buffer (`specialize.rs`).
    pub opaque_zero: u32,
    /// I_La.
    pub ambient: [f32; 3],
    /// Padding.
    pub _pad1: f32,
    /// The image's width and height in pixels (points' and lines' quads are sized in pixels).
    pub viewport: [f32; 2],
    /// A point's side, in pixels.
    pub point_size: f32,
    /// A line segment's width, in pixels.
    pub line_width: f32,
}

impl ViewUniforms {
    /// The uniform for `view` (camera, aspect, exposure), with I_La. (The tone map and the
    /// projection's kind are the pipeline's: `specialize.rs`.)
    pub fn new(view: &crate::render::View, ambient: Vec3) -> Self {
        let camera = &view.camera;
        ViewUniforms {
            clip_from_world: camera.clip_from_world(view.aspect()).to_cols_array_2d(),
            eye: camera.eye().into(),
            exposure: view.exposure.exp2(),
            view_forward: camera.forward().into(),
            opaque_zero: 0,
            ambient: ambient.into(),
            _pad1: 0.0,
            viewport: [view.width as f32, view.height as f32],
            point_size: view.point_size,
            line_width: view.line_width,
        }
    }
}

/// WGSL `Instance`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct InstanceRaw {
    /// `world_from_model`, column-major.
    pub world_from_model: [[f32; 4]; 4],
    /// `normal_from_model` as WGSL's mat3x3 (three columns padded to 16 bytes).
    pub normal_from_model: [[f32; 4]; 3],
    /// −1 where the instance mirrors, else 1.
    pub tangent_sign: f32,
    /// Its index in the scene's instances (the `instance` AOV).
    pub instance_index: u32,
    /// Its mesh's material's index in the scene (the `material` AOV).
    pub material_index: u32,
    /// Padding.
    pub _pad: f32,
    /// Its mesh's material's coefficients where the draw is plain (else zero).
    pub plain: PlainMaterialRaw,
}

impl InstanceRaw {
    /// The instance's transforms, its index and its material's (`index`, `material_index`) and,
    /// for a plain draw, its material's coefficients.
    pub fn new(instance: &Instance, (index, material_index): (u32, u32), plain: Option<&Material>) -> Self {
        let n = instance.normal_from_model();
        let col = |c: Vec3| [c.x, c.y, c.z, 0.0];
        InstanceRaw {
            world_from_model: instance.world_from_model.to_cols_array_2d(),
            normal_from_model: [col(n.x_axis), col(n.y_axis), col(n.z_axis)],
            tangent_sign: if instance.is_mirrored() { -1.0 } else { 1.0 },
            instance_index: index,
            material_index,
            _pad: 0.0,
            plain: plain.map_or(PlainMaterialRaw::zeroed(), PlainMaterialRaw::from),
        }
    }
}

/// WGSL `PlainMaterial`: a material's coefficients where they are the same at every point.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct PlainMaterialRaw {
    /// k_e.
    pub k_e: [f32; 3],
    /// n_s.
    pub n_s: f32,
    /// k_a.
    pub k_a: [f32; 3],
    /// `SPECULAR_*`.
    pub model: u32,
    /// k_d.
    pub k_d: [f32; 3],
    /// 1 for KHR_materials_unlit.
    pub unlit: u32,
    /// k_s.
    pub k_s: [f32; 3],
    /// The alpha written: the base color's alpha for BLEND, else 1.
    pub alpha: f32,
}

described!(PlainMaterialRaw as "PlainMaterial" {
    k_e: [f32; 3],
    n_s: f32,
    k_a: [f32; 3],
    model: u32,
    k_d: [f32; 3],
    unlit: u32,
    k_s: [f32; 3],
    alpha: f32,
});

impl From<&Material> for PlainMaterialRaw {
    /// The coefficients with no texture and no vertex color: the reference's own function,
    /// evaluated once.
    fn from(m: &Material) -> Self {
        let c = crate::shading::coefficients(m, &crate::shading::SurfaceSamples::NONE);
        PlainMaterialRaw {
            k_e: c.k_e.into(),
            n_s: c.n_s,
            k_a: c.k_a.into(),
            model: specular_constant(m.model),
            k_d: c.k_d.into(),
            unlit: m.unlit as u32,
            k_s: c.k_s.into(),
            alpha: if m.alpha_mode == AlphaMode::Blend { m.alpha } else { 1.0 },
        }
    }
}

/// The WGSL `SPECULAR_*` of a model.
pub(crate) fn specular_constant(model: SpecularModel) -> u32 {
    match model {
        SpecularModel::BlinnPhong => SPECULAR_BLINN_PHONG,
        SpecularModel::Phong => SPECULAR_PHONG,
    }
}

/// WGSL `SPECULAR_*`.
pub(crate) const SPECULAR_BLINN_PHONG: u32 = 0;
pub(crate) const SPECULAR_PHONG: u32 = 1;
/// WGSL `STATED_*`.
pub(crate) const STATED_K_A: u32 = 1;
pub(crate) const STATED_K_D: u32 = 2;
pub(crate) const STATED_K_S: u32 = 4;
pub(crate) const STATED_N_S: u32 = 8;
/// WGSL `ALPHA_*`.
pub(crate) const ALPHA_OPAQUE: u32 = 0;
pub(crate) const ALPHA_MASK: u32 = 1;
pub(crate) const ALPHA_BLEND: u32 = 2;

/// WGSL `TextureSlot`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct TextureSlotRaw {
    /// First row of the UV transform (m00, m01, m02, unused).
    pub row0: [f32; 4],
    /// Second row (m10, m11, m12, unused).
    pub row1: [f32; 4],
    /// 0 or 1: TEXCOORD_0 or TEXCOORD_1.
    pub tex_coord: u32,
    /// Padding.
    pub _pad: [u32; 3],
}

impl TextureSlotRaw {
    /// The slot for a texture reference; the identity on TEXCOORD_0 where there is none.
    pub fn new(r: Option<&TextureRef>) -> Self {
        let (m, tex_coord) = r.map_or((Mat3::IDENTITY, 0), |r| (r.transform, r.tex_coord));
        TextureSlotRaw {
            row0: [m.x_axis.x, m.y_axis.x, m.z_axis.x, 0.0],
            row1: [m.x_axis.y, m.y_axis.y, m.z_axis.y, 0.0],
            tex_coord,
            _pad: [0; 3],
        }
    }
}

/// WGSL `Material`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MaterialRaw {
    /// k_e.
    pub k_e: [f32; 3],
    /// n_s.
    pub n_s: f32,
    /// k_a.
    pub k_a: [f32; 3],
    /// `SPECULAR_*`.
    pub model: u32,
    /// k_d.
    pub k_d: [f32; 3],
    /// The base color's alpha factor.
    pub alpha: f32,
    /// k_s.
    pub k_s: [f32; 3],
    /// `ALPHA_*`.
    pub alpha_mode: u32,
    /// glTF's base color factor, or a specular-glossiness material's diffuse factor (converted
    /// materials).
    pub base_color: [f32; 3],
    /// glTF's metallic factor.
    pub metallic: f32,
    /// glTF's roughness factor.
    pub roughness: f32,
    /// 1 for a material converted per fragment (from metallic-roughness or
    /// specular-glossiness; the pipeline's `KIND` says which).
    pub converted: u32,
    /// glTF's alphaCutoff (MASK).
    pub alpha_cutoff: f32,
    /// `STATED_*` bits: a converted material's coefficients stated instead.
    pub stated: u32,
    /// glTF's normalTexture.scale.
    pub normal_scale: f32,
    /// glTF's occlusionTexture.strength.
    pub occlusion_strength: f32,
    /// 1 for KHR_materials_unlit.
    pub unlit: u32,
    /// 1 where the material has a normal texture.
    pub normal_mapped: u32,
    /// KHR_materials_pbrSpecularGlossiness's specularFactor (its diffuseFactor is `base_color`).
    pub specular: [f32; 3],
    /// KHR_materials_pbrSpecularGlossiness's glossinessFactor.
    pub glossiness: f32,
    /// KHR_materials_specular's specularColorFactor.
    pub specular_color: [f32; 3],
    /// KHR_materials_specular's specularFactor.
    pub specular_weight: f32,
    /// KHR_materials_ior's ior.
    pub ior: f32,
    /// 1 for a metallic-roughness material with KHR_materials_specular or KHR_materials_ior.
    pub dielectric: u32,
    /// KHR_materials_clearcoat's clearcoatFactor (0 without a clearcoat; the pipeline's
    /// `CLEARCOAT` says whether there is one).
    pub clearcoat_factor: f32,
    /// KHR_materials_clearcoat's clearcoatRoughnessFactor.
    pub clearcoat_roughness: f32,
    /// KHR_materials_clearcoat's clearcoatNormalTexture.scale.
    pub clearcoat_normal_scale: f32,
    /// Padding.
    pub _pad: [u32; 3],
    /// Base color texture.
    pub base_texture: TextureSlotRaw,
    /// Metallic-roughness texture.
    pub metallic_roughness_texture: TextureSlotRaw,
    /// Emissive texture.
    pub emissive_texture: TextureSlotRaw,
    /// Normal texture.
    pub normal_texture: TextureSlotRaw,
    /// Occlusion texture.
    pub occlusion_texture: TextureSlotRaw,
    /// KHR_materials_clearcoat's clearcoatTexture.
    pub clearcoat_texture: TextureSlotRaw,
    /// KHR_materials_clearcoat's clearcoatRoughnessTexture.
    pub clearcoat_roughness_texture: TextureSlotRaw,
    /// KHR_materials_clearcoat's clearcoatNormalTexture.
    pub clearcoat_normal_texture: TextureSlotRaw,
    /// KHR_materials_specular's specularTexture.
    pub specular_texture: TextureSlotRaw,
    /// KHR_materials_specular's specularColorTexture.
    pub specular_color_texture: TextureSlotRaw,
}

impl From<&Material> for MaterialRaw {
    fn from(m: &Material) -> Self {
        let (alpha_mode, alpha_cutoff) = match m.alpha_mode {
            AlphaMode::Opaque => (ALPHA_OPAQUE, 0.0),
            AlphaMode::Mask { cutoff } => (ALPHA_MASK, cutoff),
            AlphaMode::Blend => (ALPHA_BLEND, 0.0),
        };
        let mr = m.metallic_roughness;
        let sg = m.specular_glossiness;
        let stated = mr.map(|mr| mr.stated).or(sg.map(|sg| sg.stated));
        let dielectric = mr.and_then(|mr| mr.dielectric);
        MaterialRaw {
            k_e: m.k_e.into(),
            n_s: m.n_s,
            k_a: m.k_a.into(),
            model: specular_constant(m.model),
            k_d: m.k_d.into(),
            alpha: m.alpha,
            k_s: m.k_s.into(),
            alpha_mode,
            base_color: mr.map(|mr| mr.base_color).or(sg.map(|sg| sg.diffuse)).map_or([0.0; 3], Into::into),
            metallic: mr.map_or(0.0, |mr| mr.metallic),
            roughness: mr.map_or(0.0, |mr| mr.roughness),
            converted: stated.is_some() as u32,
            alpha_cutoff,
            stated: stated.map_or(0, |s| {
                [(s.k_a, STATED_K_A), (s.k_d, STATED_K_D), (s.k_s, STATED_K_S), (s.n_s, STATED_N_S)]
                    .iter()
                    .filter(|(on, _)| *on)
                    .fold(0, |bits, (_, bit)| bits | bit)
            }),
            normal_scale: m.normal_scale,
            occlusion_strength: m.occlusion_strength,
            unlit: m.unlit as u32,
            normal_mapped: m.textures.normal.is_some() as u32,
            specular: sg.map_or([0.0; 3], |sg| sg.specular.into()),
            glossiness: sg.map_or(0.0, |sg| sg.glossiness),
            specular_color: dielectric.map_or([0.0; 3], |d| d.specular_color.into()),
            specular_weight: dielectric.map_or(0.0, |d| d.specular),
            ior: dielectric.map_or(0.0, |d| d.ior),
            dielectric: dielectric.is_some() as u32,
            clearcoat_factor: m.clearcoat.map_or(0.0, |c| c.factor),
            clearcoat_roughness: m.clearcoat.map_or(0.0, |c| c.roughness),
            clearcoat_normal_scale: m.clearcoat.map_or(1.0, |c| c.normal_scale),
            _pad: [0; 3],
            base_texture: TextureSlotRaw::new(m.textures.base_color.as_ref()),
            metallic_roughness_texture: TextureSlotRaw::new(m.textures.metallic_roughness.as_ref()),
            emissive_texture: TextureSlotRaw::new(m.textures.emissive.as_ref()),
            normal_texture: TextureSlotRaw::new(m.textures.normal.as_ref()),
            occlusion_texture: TextureSlotRaw::new(m.textures.occlusion.as_ref()),
            clearcoat_texture: TextureSlotRaw::new(m.textures.clearcoat.as_ref()),
            clearcoat_roughness_texture: TextureSlotRaw::new(m.textures.clearcoat_roughness.as_ref()),
            clearcoat_normal_texture: TextureSlotRaw::new(m.textures.clearcoat_normal.as_ref()),
            specular_texture: TextureSlotRaw::new(m.textures.specular.as_ref()),
            specular_color_texture: TextureSlotRaw::new(m.textures.specular_color.as_ref()),
        }
    }
}

/// WGSL `LIGHT_*` and `CONE_*`.
pub(crate) const CONE_LECTURE: u32 = 0;
pub(crate) const CONE_SMOOTH: u32 = 1;

/// The most lights the GPU renderer shades (WGSL `MAX_LIGHTS`): the light buffer is a uniform
/// array of this many records, 40 KiB.
pub const MAX_LIGHTS: usize = 512;

/// WGSL `Light`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LightRaw {
    /// Q.
    pub position: [f32; 3],
    /// glTF's range; 0 for none.
    pub range: f32,
    /// Travel direction (directional) or axis S (spot).
    pub direction: [f32; 3],
    /// The lecture's spot exponent e.
    pub exponent: f32,
    /// I_L.
    pub intensity: [f32; 3],
    /// cos β (lecture) or cos of the outer cone (smooth).
    pub cos_outer: f32,
    /// (a, b, c).
    pub attenuation: [f32; 3],
    /// cos of the inner cone (smooth).
    pub cos_inner: f32,
    /// `CONE_*`.
    pub cone: u32,
    /// Padding (three members, as WGSL's, so that each is a field of the description).
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

described!(LightRaw as "Light" {
    position: [f32; 3],
    range: f32,
    direction: [f32; 3],
    exponent: f32,
    intensity: [f32; 3],
    cos_outer: f32,
    attenuation: [f32; 3],
    cos_inner: f32,
    cone: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
});

impl LightRaw {
    /// A light the generic tier's loops pad a kind's count with (`specialize::bucket`): no
    /// intensity, and every other factor finite, so that its term is an exact zero: towards
    /// −Z, far away (r = 10¹⁸, so 1/r² stays a normal f32), attenuation (1, 0, 0), and a
    /// cone nothing is inside (cos β = 2).
    pub fn padding() -> Self {
        LightRaw {
            position: [1e18, 0.0, 0.0],
            direction: [0.0, 0.0, -1.0],
            attenuation: [1.0, 0.0, 0.0],
            cos_outer: 2.0,
            cos_inner: 1.0,
            cone: CONE_LECTURE,
            ..LightRaw::zeroed()
        }
    }
}

impl From<&Light> for LightRaw {
    fn from(light: &Light) -> Self {
        let mut raw = LightRaw::zeroed();
        raw.intensity = light.intensity.into();
        let point = |raw: &mut LightRaw, position: Vec3, att: crate::scene::Attenuation, range: Option<f32>| {
            raw.position = position.into();
            raw.attenuation = [att.a, att.b, att.c];
            raw.range = range.unwrap_or(0.0);
        };
        match &light.kind {
            // Directions arrive normalized (scene::shading_order, for both renderers).
            LightKind::Directional { direction } => {
                raw.direction = (*direction).into();
            }
            LightKind::Point { position, attenuation, range } => {
                point(&mut raw, *position, *attenuation, *range);
            }
            LightKind::Spot { position, direction, attenuation, range, cone } => {
                point(&mut raw, *position, *attenuation, *range);
                raw.direction = (*direction).into();
                match *cone {
                    SpotCone::Lecture { cutoff, exponent } => {
                        raw.cone = CONE_LECTURE;
                        raw.cos_outer = cutoff.cos();
                        raw.exponent = exponent;
                    }
                    SpotCone::Smooth { inner, outer } => {
                        raw.cone = CONE_SMOOTH;
                        raw.cos_inner = inner.cos();
                        raw.cos_outer = outer.cos();
                    }
                }
            }
        }
        raw
    }
}

/// The most shadow map faces a pass reads (WGSL `MAX_SHADOW_FACES`): a texture array's layers
/// (wgpu's default limit of 256), a cube taking six.
pub const MAX_SHADOW_FACES: usize = 256;

/// WGSL `ShadowFace`: one face of a light's maps (`shadow::ShadowFace`).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowFaceRaw {
    /// The face's clip space, column-major.
    pub clip_from_world: [[f32; 4]; 4],
    /// Its inverse.
    pub world_from_clip: [[f32; 4]; 4],
    /// Where the face looks.
    pub axis: [f32; 3],
    /// Its texel's world size (orthographic), or that at distance 1 (perspective).
    pub texel: f32,
    /// 1 for a perspective face.
    pub perspective: u32,
    /// Its layer of the map array.
    pub layer: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
}

/// WGSL `ShadowLight`: a light's maps (`faces`), which take the layers from `first_face` on,
/// and a cube's projection (`shadow::CubeDepth`), which the shader computes without the faces.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowLightRaw {
    /// The light's position.
    pub eye: [f32; 3],
    /// Its first face in [`ShadowsRaw::faces`], which is its first layer.
    pub first_face: u32,
    /// A cube's depth, `(a, b)` of [`crate::shadow::CubeDepth`]; 0 for one face.
    pub cube_depth: [f32; 2],
    /// A cube's texel at distance 1; 0 for one face.
    pub cube_texel: f32,
    /// Which maps it has: 0 none; [`ONE_FACE_MAP`] one; else a cube's faces that have one,
    /// bit k for face k (the others, `LightShadow::unreached`, read as the far plane).
    pub faces: u32,
}

/// [`ShadowLightRaw::faces`] of a light with one map (WGSL `ONE_FACE_MAP`).
pub const ONE_FACE_MAP: u32 = 1 << 6;

/// WGSL `Shadows`: a pass's bias, map size, each light's maps (by its place in the light
/// buffer) and the faces.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowsRaw {
    /// The bias towards the light, in texels.
    pub bias_constant: f32,
    /// The bias towards the light per unit of tan θ, in texels.
    pub bias_slope: f32,
    /// The bias along the normal per unit of sin θ, in texels.
    pub bias_normal: f32,
    /// The maps' side, in texels.
    pub map_size: f32,
    /// Each light's maps, by its index in the light buffer.
    pub lights: [ShadowLightRaw; MAX_LIGHTS],
    /// Every face.
    pub faces: [ShadowFaceRaw; MAX_SHADOW_FACES],
}

impl ShadowFaceRaw {
    /// The record of `face`, drawn into `layer`.
    pub fn new(face: &crate::shadow::ShadowFace, layer: u32) -> Self {
        ShadowFaceRaw {
            clip_from_world: face.clip_from_world.to_cols_array_2d(),
            world_from_clip: face.world_from_clip.to_cols_array_2d(),
            axis: face.axis.into(),
            texel: face.texel,
            perspective: face.perspective.into(),
            layer,
            _pad0: 0,
            _pad1: 0,
        }
    }
}
