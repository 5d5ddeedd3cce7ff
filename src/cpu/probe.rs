//! One pixel's shading, term by term: where its color came from.
//!
//! [`CpuRenderer::probe`] finds the surface at a pixel center as the surface AOVs do (the
//! nearest surface of any alpha mode) and evaluates docs/shading.md's equation there with the
//! reference's own functions (`shading.rs`), keeping every intermediate value:
//!
//! ```text
//! I = k_e + k_a ⊙ I_La + Σ_j s_j · I_L,j ⊙ B_j · [ k_d (N·L_j) + k_s · spec_j ]
//! s_j = spot_j · falloff_j,   falloff_j = window(r) / (a + b r + c r²)   (1 for directional)
//! ```

use glam::Vec3;

use super::{CpuRenderer, CpuScene};
use crate::error::Error;
use crate::render::{View, ViewError};
use crate::scene::{LightKind, SpotCone};
use crate::shading::{self, Terms};

/// One light's share of a probed pixel.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct LightProbe {
    /// The light's index in the scene's lights (what [`crate::ShadowLights::Indices`] names;
    /// [`Probe::lights`] are in shading order).
    pub index: usize,
    /// `directional`, `point` or `spot`.
    pub kind: &'static str,
    /// The light's name, if it has one.
    pub name: Option<String>,
    /// I_L,j.
    pub intensity: Vec3,
    /// L_j: unit, towards the light.
    pub l: Vec3,
    /// N·L_j.
    pub n_dot_l: f32,
    /// B_j: whether the light is above the surface (N·L_j > 0).
    pub b: bool,
    /// The distance to the light (0 for a directional light).
    pub distance: f32,
    /// The attenuation times the range window, `window(r) / (a + b r + c r²)` (1 for a
    /// directional light).
    pub falloff: f32,
    /// The spot factor (1 for other lights).
    pub spot: f32,
    /// s_j = spot · falloff.
    pub s: f32,
    /// V_j: the share of the light that its shadow map lets through (1 where it casts none).
    pub visibility: f32,
    /// spec_j: (N·H)₊^n_s or (R·V)₊^n_s.
    pub spec: f32,
    /// V_j · s_j · I_L,j · B_j · k_d (N·L_j).
    pub diffuse: Vec3,
    /// V_j · s_j · I_L,j · B_j · k_s · spec_j.
    pub specular: Vec3,
}

/// A pixel's shading, term by term ([`CpuRenderer::probe`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Probe {
    /// The pixel.
    pub pixel: (u32, u32),
    /// The instance hit (an index into the scene's instances).
    pub instance: u32,
    /// Its material (an index into the scene's materials) and that material's name.
    pub material: u32,
    /// The material's name, if it has one.
    pub material_name: Option<String>,
    /// The world position P.
    pub position: Vec3,
    /// The shading normal N (mapped, turned to the viewer on a back face).
    pub n: Vec3,
    /// V: towards the eye.
    pub v: Vec3,
    /// The depth along the camera's forward axis, meters.
    pub depth: f32,
    /// The coefficients there (after textures and the metallic-roughness conversion).
    pub k_e: Vec3,
    /// k_a.
    pub k_a: Vec3,
    /// k_d.
    pub k_d: Vec3,
    /// k_s.
    pub k_s: Vec3,
    /// n_s.
    pub n_s: f32,
    /// I_La.
    pub i_la: Vec3,
    /// k_e (the emissive term).
    pub emissive: Vec3,
    /// k_a ⊙ I_La.
    pub ambient: Vec3,
    /// Each light, in the order the renderers sum them (directional, point, spot).
    pub lights: Vec<LightProbe>,
    /// I, the sum of the terms (and of a clearcoat's lobe, which `lights` leaves out).
    pub sum: Vec3,
    /// What the view stores of I before encoding: exposed and tone mapped.
    pub output: Vec3,
}

impl CpuRenderer {
    /// The shading of pixel (x, y) of `view`, term by term; `None` where nothing is drawn there.
    pub fn probe(&self, scene: &CpuScene, view: &View, x: u32, y: u32) -> Result<Option<Probe>, Error> {
        view.check_size(super::MAX_SIDE, "CPU renderer")?;
        crate::scene::validate_camera(&view.camera)?;
        if x >= view.width || y >= view.height {
            return Err(ViewError::PixelOutside { x, y, width: view.width, height: view.height }.into());
        }
        view.shadows.check(scene.lights.len()).map_err(ViewError::from)?;
        // A distorted view's pixel looks at the wide view's pixel nearest its ray (`lens.rs`).
        if let Some(lens) = crate::lens::Lens::of(view, super::MAX_SIDE, "CPU renderer")? {
            let (wx, wy) = lens.nearest_pixel(x, y);
            let probe = self.probe(scene, &lens.wide, wx, wy)?;
            return Ok(probe.map(|p| Probe { pixel: (x, y), ..p }));
        }
        let Some((instance, material, surface)) = self.surface_at(scene, view, x, y) else { return Ok(None) };
        let m = &scene.materials[material as usize];
        let (c, n, v, p) = (&surface.c, surface.n, surface.v, surface.p);
        let maps = super::shadow::ShadowMaps::build(self, scene, &view.shadows);
        let v_j = |j: usize, l: Vec3| maps.as_ref().map_or(1.0, |maps| maps.visibility(j, (p, surface.n_g, l)));
        let lights: Vec<LightProbe> = scene
            .lights
            .iter()
            .enumerate()
            .map(|(j, light)| {
                let sample = shading::light_sample(light, p);
                let visibility = v_j(j, sample.l);
                let (kind, distance, spot) = match light.kind {
                    LightKind::Directional { .. } => ("directional", 0.0, 1.0),
                    LightKind::Point { position, .. } => ("point", (position - p).length(), 1.0),
                    LightKind::Spot { position, direction, cone, .. } => {
                        let cos_alpha = (-sample.l).dot(direction);
                        let spot = match cone {
                            SpotCone::Lecture { cutoff, exponent } => {
                                shading::spot_lecture(cos_alpha, cutoff.cos(), exponent)
                            }
                            SpotCone::Smooth { inner, outer } => {
                                shading::spot_smooth(cos_alpha, inner.cos(), outer.cos())
                            }
                        };
                        ("spot", (position - p).length(), spot)
                    }
                };
                let falloff = falloff(light, distance);
                let n_dot_l = n.dot(sample.l);
                let b = n_dot_l > 0.0;
                let spec = shading::specular(m.model, n, sample.l, v, c.n_s);
                let shadowed = shading::shadowed(sample, visibility);
                let only = |aov| shading::light_term(c, m.model, n, v, light.intensity, shadowed, Terms::of(Some(aov)));
                LightProbe {
                    index: scene.light_indices[j],
                    kind,
                    name: light.name.clone(),
                    intensity: light.intensity,
                    l: sample.l,
                    n_dot_l,
                    b,
                    distance,
                    falloff,
                    spot,
                    s: sample.s,
                    visibility,
                    spec: if b { spec } else { 0.0 },
                    diffuse: only(crate::aov::Aov::Diffuse),
                    specular: only(crate::aov::Aov::Specular),
                }
            })
            .collect();
        let mut sum = shading::shade(c, m.model, n, v, p, &scene.lights, scene.ambient, Terms::ALL, &v_j);
        if let Some((cc, n_c)) = &surface.clearcoat {
            sum += shading::clearcoat_sum(cc, (*n_c, v, p), &scene.lights, Terms::ALL, &v_j);
        }
        let camera = &view.camera;
        Ok(Some(Probe {
            pixel: (x, y),
            instance,
            material,
            material_name: m.name.clone(),
            position: p,
            n,
            v,
            depth: (p - camera.eye()).dot(camera.forward()),
            k_e: c.k_e,
            k_a: c.k_a,
            k_d: c.k_d,
            k_s: c.k_s,
            n_s: c.n_s,
            i_la: scene.ambient,
            emissive: shading::emissive(c.k_e),
            ambient: shading::ambient(c.k_a, scene.ambient),
            lights,
            sum,
            output: shading::exposed(sum, view.exposure.exp2(), view.tonemap),
        }))
    }
}

/// A light's distance falloff, window(r) / (a + b r + c r²); 1 for a directional light.
fn falloff(light: &crate::scene::Light, r: f32) -> f32 {
    match light.kind {
        LightKind::Directional { .. } => 1.0,
        LightKind::Point { attenuation, range, .. } | LightKind::Spot { attenuation, range, .. } => {
            shading::attenuation(attenuation, r) * shading::range_window(r, range)
        }
    }
}
