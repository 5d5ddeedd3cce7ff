//! Deliberate mistakes for the verification suite to catch (feature `fault-injection`).
//!
//! Each fault perturbs the reference in one way — a term dropped, the B term missing, b and c of
//! the attenuation swapped, the spot cutoff compared in degrees, n_s off by one, the fill rule
//! reversed; the conversion's metallic input or stated coefficients lost, a texture slot
//! ignored, wrap modes clamped, the mip level off by one, sRGB not decoded, the texture transform
//! ignored — so a test can show that the GPU-versus-reference comparison fails when one side is
//! wrong.

use glam::Vec3;

use crate::scene::{Attenuation, Light, LightKind, Material, Scene, SpecularModel, SpotCone, Stated, Wrap};
use crate::shading::{Coefficients, ambient, diffuse, emissive, light_sample, specular};

/// One deliberate mistake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// k_e dropped.
    NoEmissive,
    /// k_a ⊙ I_La dropped.
    NoAmbient,
    /// The diffuse term dropped.
    NoDiffuse,
    /// The specular term dropped.
    NoSpecular,
    /// B_j missing: light from below the surface is not cut off.
    NoBTerm,
    /// b and c of the attenuation swapped.
    SwappedAttenuation,
    /// The lecture's spot cutoff compared as if its radians were degrees.
    CutoffInDegrees,
    /// n_s one too large.
    ShininessPlusOne,
    /// The fill rule reversed (bottom-right instead of top-left).
    ReversedFillRule,
    /// Converted materials read metallic as 0 (the conversion's metallic input lost).
    MetallicIgnored,
    /// Coefficients a converted material states (`extras.blinn_phong`) are converted instead.
    StatedIgnored,
    /// Base color textures ignored.
    BaseColorTextureIgnored,
    /// Metallic-roughness textures ignored.
    MetallicRoughnessTextureIgnored,
    /// Emissive textures ignored.
    EmissiveTextureIgnored,
    /// Every texture clamps to its edge, whatever its sampler's wrap mode.
    WrapClamps,
    /// Every texture read one mip level too coarse (level 0 dropped).
    MipLevelOffByOne,
    /// sRGB textures read as linear (no decode before filtering).
    SrgbNotDecoded,
    /// KHR_texture_transform ignored.
    TextureTransformIgnored,
    /// KHR_texture_transform's rotation reversed (its README's GLSL listing, the "wrong math").
    TextureRotationReversed,
    /// Normal textures ignored.
    NormalTextureIgnored,
    /// The bitangent's sign flipped (every tangent's w negated).
    BitangentFlipped,
    /// Occlusion applied to the direct light too, not only to the ambient term.
    OcclusionOnDirectLight,
    /// The four sample positions mirrored left to right ((0.625, 0.125), … instead of Vulkan's
    /// (0.375, 0.125), …).
    SamplePatternShifted,
}

impl Fault {
    /// The scene as the faulty renderer sees it (faults of inputs; the others act in code).
    pub(crate) fn perturb_scene(self, scene: &Scene) -> Scene {
        let mut scene = scene.clone();
        let materials = |f: &dyn Fn(&mut Material), scene: &mut Scene| scene.materials.iter_mut().for_each(f);
        match self {
            Fault::NoEmissive => materials(&|m| m.k_e = Vec3::ZERO, &mut scene),
            Fault::NoAmbient => materials(&|m| m.k_a = Vec3::ZERO, &mut scene),
            Fault::NoDiffuse => materials(&|m| m.k_d = Vec3::ZERO, &mut scene),
            Fault::NoSpecular => materials(&|m| m.k_s = Vec3::ZERO, &mut scene),
            Fault::ShininessPlusOne => materials(&|m| m.n_s += 1.0, &mut scene),
            Fault::SwappedAttenuation => scene.lights.iter_mut().for_each(|l| {
                if let LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } = &mut l.kind {
                    *attenuation = Attenuation::new(attenuation.a, attenuation.c, attenuation.b);
                }
            }),
            Fault::CutoffInDegrees => scene.lights.iter_mut().for_each(|l| {
                if let LightKind::Spot { cone: SpotCone::Lecture { cutoff, .. }, .. } = &mut l.kind {
                    *cutoff = cutoff.to_degrees();
                }
            }),
            Fault::MetallicIgnored => materials(
                &|m| {
                    if let Some(mr) = &mut m.metallic_roughness {
                        mr.metallic = 0.0;
                    }
                },
                &mut scene,
            ),
            Fault::StatedIgnored => materials(
                &|m| {
                    if let Some(mr) = &mut m.metallic_roughness {
                        mr.stated = Stated::default();
                    }
                },
                &mut scene,
            ),
            Fault::BaseColorTextureIgnored => materials(&|m| m.textures.base_color = None, &mut scene),
            Fault::MetallicRoughnessTextureIgnored => materials(&|m| m.textures.metallic_roughness = None, &mut scene),
            Fault::EmissiveTextureIgnored => materials(&|m| m.textures.emissive = None, &mut scene),
            Fault::WrapClamps => scene.textures.iter_mut().for_each(|t| {
                t.sampler.wrap_s = Wrap::ClampToEdge;
                t.sampler.wrap_t = Wrap::ClampToEdge;
            }),
            Fault::MipLevelOffByOne => scene.textures.iter_mut().for_each(|t| {
                if t.levels.len() > 1 {
                    t.levels.remove(0);
                    (t.width, t.height) = ((t.width / 2).max(1), (t.height / 2).max(1));
                }
            }),
            Fault::SrgbNotDecoded => scene.textures.iter_mut().for_each(|t| t.srgb = false),
            Fault::TextureTransformIgnored => materials(
                &|m| {
                    for r in [&mut m.textures.base_color, &mut m.textures.metallic_roughness, &mut m.textures.emissive]
                        .into_iter()
                        .flatten()
                    {
                        r.transform = glam::Mat3::IDENTITY;
                    }
                },
                &mut scene,
            ),
            Fault::TextureRotationReversed => materials(
                &|m| {
                    let t = &mut m.textures;
                    for r in
                        [&mut t.base_color, &mut t.metallic_roughness, &mut t.emissive, &mut t.normal, &mut t.occlusion]
                            .into_iter()
                            .flatten()
                    {
                        // T · R(r) · S has columns (sx cos, −sx sin), (sy sin, sy cos): the
                        // transpose of its 2×2 is T · R(−r) · S.
                        let (c0, c1) = (r.transform.x_axis, r.transform.y_axis);
                        let (sx, sy) = (c0.truncate().length(), c1.truncate().length());
                        let (cos, sin) = (c0.x / sx.max(1e-30), -c0.y / sx.max(1e-30));
                        r.transform.x_axis = glam::Vec3::new(sx * cos, sx * sin, 0.0);
                        r.transform.y_axis = glam::Vec3::new(-sy * sin, sy * cos, 0.0);
                    }
                },
                &mut scene,
            ),
            Fault::NormalTextureIgnored => materials(&|m| m.textures.normal = None, &mut scene),
            Fault::BitangentFlipped => {
                scene.meshes.iter_mut().for_each(|m| m.tangents.iter_mut().for_each(|t| t.w = -t.w))
            }
            Fault::NoBTerm | Fault::ReversedFillRule | Fault::OcclusionOnDirectLight | Fault::SamplePatternShifted => {}
        }
        scene
    }
}

/// `shading::shade` with the B test removed (the fault [`Fault::NoBTerm`]).
pub(crate) fn shade_without_b(
    c: &Coefficients,
    model: SpecularModel,
    n: Vec3,
    v: Vec3,
    p: Vec3,
    lights: &[Light],
    i_la: Vec3,
) -> Vec3 {
    let mut color = emissive(c.k_e) + ambient(c.k_a, i_la);
    for light in lights {
        let sample = light_sample(light, p);
        let n_dot_l = n.dot(sample.l);
        let spec = specular(model, n, sample.l, v, c.n_s);
        color += sample.s * light.intensity * (diffuse(c.k_d, n_dot_l) + c.k_s * spec);
    }
    color
}
