//! Deliberate mistakes for the verification suite to catch (feature `fault-injection`).
//!
//! Each fault perturbs the reference in one way the issue names — a term dropped, the B term
//! missing, b and c of the attenuation swapped, the spot cutoff compared in degrees, n_s off by
//! one, the fill rule reversed — so a test can show that the GPU-versus-reference comparison
//! fails when one side is wrong.

use glam::Vec3;

use crate::scene::{Attenuation, Light, LightKind, Material, Scene, SpecularModel, SpotCone};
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
            Fault::NoBTerm | Fault::ReversedFillRule => {}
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
