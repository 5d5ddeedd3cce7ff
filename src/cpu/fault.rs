//! Deliberate mistakes for the verification suite to catch (feature `fault-injection`).
//!
//! Each fault perturbs the reference in one way — a term dropped, the B term missing, b and c of
//! the attenuation swapped, the spot cutoff compared in degrees, n_s off by one, the fill rule
//! reversed; the conversion's metallic input or stated coefficients lost, a texture slot
//! ignored, wrap modes clamped, the mip level off by one, sRGB not decoded, the texture transform
//! ignored — so a test can show that the GPU-versus-reference comparison fails when one side is
//! wrong.
//!
//! A fault is nothing but other [`Rules`]: the terms the equation evaluates, the raster's rules,
//! or a rewrite of the inputs (the scene before it is prepared, or a surface point's
//! coefficients). The faulty reference runs the same code as the real one; this module is the
//! only code the feature adds.

use glam::{Mat3, Vec3};

use super::CpuRenderer;
use super::rules::Rules;
use crate::scene::{Attenuation, LightKind, Material, Scene, SpotCone, Stated, TextureRef, Wrap};
use crate::shading::{Coefficients, SurfaceSamples, Terms, occlusion};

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

impl CpuRenderer {
    /// The same renderer with a deliberate mistake, to prove that the verification suite notices
    /// it. Only with the `fault-injection` feature: the product build has neither this method nor
    /// the behavior.
    pub fn with_fault(mut self, fault: Fault) -> Self {
        self.rules = fault.rules();
        self
    }
}

impl Fault {
    /// The reference's rules with this mistake in them.
    fn rules(self) -> Rules {
        let standard = Rules::STANDARD;
        let all = Terms::ALL;
        let without = |terms| Rules { terms, ..standard };
        let inputs = |rewrite| Rules { inputs: Some(rewrite), ..standard };
        match self {
            Fault::NoEmissive => without(Terms { emissive: false, ..all }),
            Fault::NoAmbient => without(Terms { ambient: false, ..all }),
            Fault::NoDiffuse => without(Terms { diffuse: false, ..all }),
            Fault::NoSpecular => without(Terms { specular: false, ..all }),
            Fault::NoBTerm => without(Terms { b: false, ..all }),
            Fault::ReversedFillRule => Rules { reversed_fill_rule: true, ..standard },
            Fault::SamplePatternShifted => {
                Rules { four_samples: [[160, 32], [32, 96], [224, 160], [96, 224]], ..standard }
            }
            Fault::OcclusionOnDirectLight => Rules { coefficients: Some(occluded_direct_light), ..standard },
            Fault::SwappedAttenuation => inputs(|scene| {
                for light in &mut scene.lights {
                    if let LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } = &mut light.kind
                    {
                        *attenuation = Attenuation::new(attenuation.a, attenuation.c, attenuation.b);
                    }
                }
            }),
            Fault::CutoffInDegrees => inputs(|scene| {
                for light in &mut scene.lights {
                    if let LightKind::Spot { cone: SpotCone::Lecture { cutoff, .. }, .. } = &mut light.kind {
                        *cutoff = cutoff.to_degrees();
                    }
                }
            }),
            Fault::ShininessPlusOne => inputs(|scene| materials(scene, |m| m.n_s += 1.0)),
            Fault::MetallicIgnored => {
                inputs(|scene| materials(scene, |m| m.metallic_roughness.iter_mut().for_each(|mr| mr.metallic = 0.0)))
            }
            Fault::StatedIgnored => inputs(|scene| {
                materials(scene, |m| m.metallic_roughness.iter_mut().for_each(|mr| mr.stated = Stated::default()))
            }),
            Fault::BaseColorTextureIgnored => inputs(|scene| materials(scene, |m| m.textures.base_color = None)),
            Fault::MetallicRoughnessTextureIgnored => {
                inputs(|scene| materials(scene, |m| m.textures.metallic_roughness = None))
            }
            Fault::EmissiveTextureIgnored => inputs(|scene| materials(scene, |m| m.textures.emissive = None)),
            Fault::NormalTextureIgnored => inputs(|scene| materials(scene, |m| m.textures.normal = None)),
            Fault::WrapClamps => inputs(|scene| {
                for t in &mut scene.textures {
                    (t.sampler.wrap_s, t.sampler.wrap_t) = (Wrap::ClampToEdge, Wrap::ClampToEdge);
                }
            }),
            Fault::MipLevelOffByOne => inputs(|scene| {
                for t in scene.textures.iter_mut().filter(|t| t.levels.len() > 1) {
                    t.levels.remove(0);
                    (t.width, t.height) = ((t.width / 2).max(1), (t.height / 2).max(1));
                }
            }),
            Fault::SrgbNotDecoded => inputs(|scene| scene.textures.iter_mut().for_each(|t| t.srgb = false)),
            Fault::TextureTransformIgnored => inputs(|scene| {
                materials(scene, |m| {
                    let t = &mut m.textures;
                    let slots = [&mut t.base_color, &mut t.metallic_roughness, &mut t.emissive];
                    slots.into_iter().flatten().for_each(|r| r.transform = Mat3::IDENTITY);
                })
            }),
            Fault::TextureRotationReversed => inputs(|scene| {
                materials(scene, |m| {
                    let t = &mut m.textures;
                    let slots = [
                        &mut t.base_color,
                        &mut t.metallic_roughness,
                        &mut t.emissive,
                        &mut t.normal,
                        &mut t.occlusion,
                    ];
                    slots.into_iter().flatten().for_each(reverse_rotation);
                })
            }),
            Fault::BitangentFlipped => {
                inputs(|scene| scene.meshes.iter_mut().for_each(|m| m.tangents.iter_mut().for_each(|t| t.w = -t.w)))
            }
        }
    }
}

/// Applies `f` to every material of `scene`.
fn materials(scene: &mut Scene, f: impl Fn(&mut Material)) {
    scene.materials.iter_mut().for_each(f);
}

/// The texture transform T · R(r) · S made T · R(−r) · S: its 2×2 has columns
/// (sx cos, −sx sin), (sy sin, sy cos), and the transpose of that is the reversed rotation.
fn reverse_rotation(r: &mut TextureRef) {
    let (c0, c1) = (r.transform.x_axis, r.transform.y_axis);
    let (sx, sy) = (c0.truncate().length(), c1.truncate().length());
    let (cos, sin) = (c0.x / sx.max(1e-30), -c0.y / sx.max(1e-30));
    r.transform.x_axis = Vec3::new(sx * cos, sx * sin, 0.0);
    r.transform.y_axis = Vec3::new(-sy * sin, sy * cos, 0.0);
}

/// [`Fault::OcclusionOnDirectLight`]: the occlusion factor, which darkens k_a only, darkens k_d
/// and k_s too (so every light's term; k_e stays).
fn occluded_direct_light(c: Coefficients, material: &Material, samples: &SurfaceSamples) -> Coefficients {
    let ao = occlusion(samples.occlusion, material.occlusion_strength);
    Coefficients { k_d: c.k_d * ao, k_s: c.k_s * ao, ..c }
}
