//! The shading equation of docs/shading.md ("The equation") on the CPU, term by term.
//!
//! This file is the twin of the shader's equation room, `shaders/shading.wgsl`: the same
//! functions, in the same order, with the same names and the same operations, so one can be read
//! against the other (`gpu/shader_tests.rs` holds the names and their order, and lists the
//! functions either side has alone). Change one, change both. The equation, per fragment and per channel (⊙ is the per-channel product):
//!
//! ```text
//! I = k_e + k_a ⊙ I_La + Σ_j s_j · I_L,j ⊙ B_j · [ k_d (N·L_j) + k_s · spec_j ]
//! ```
//!
//! with `B_j = 1` where `N·L_j > 0`, else 0; a material with KHR_materials_clearcoat adds its
//! second lobe after the sum ([`clearcoat_sum`]). Every power is taken only of a positive base
//! ([`positive_pow`]): WGSL's `pow` is undefined for a base `<= 0` and lavapipe returns NaN there.

use glam::{Vec2, Vec3, Vec4};

use crate::aov::Aov;
use crate::render::Tonemap;
use crate::shadow::{
    CubeDepth, LightShadow, MAX_RECEIVER_SLOPE, ShadowBias, ShadowFace, Shadows, cube_coordinates, cube_face,
};

use crate::scene::{
    Attenuation, CLEARCOAT_F0, Camera, Clearcoat, GLTF_DIELECTRIC, Light, LightKind, Material, SpecularModel, SpotCone,
    blinn_phong_from_metallic_roughness, blinn_phong_from_specular_glossiness, dielectric_specular, n_s_from_roughness,
};

/// What the textures and the vertex color say at a surface point; 1 where there is none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSamples {
    /// Base color texture × COLOR_0, linear RGBA.
    pub base: Vec4,
    /// The metallicRoughness texture's (roughness, metallic): its G and B channels.
    pub roughness_metallic: Vec2,
    /// The same slot's texel whole, for a specular-glossiness material: specular RGB (decoded
    /// from sRGB), glossiness A.
    pub specular_glossiness: Vec4,
    /// Emissive texture, linear RGB.
    pub emissive: Vec3,
    /// The occlusion texture's red channel.
    pub occlusion: f32,
    /// The normal texture's RGB (linear; (0.5, 0.5, 1) is the unperturbed normal).
    pub normal: Vec3,
    /// The clearcoat texture's red channel.
    pub clearcoat: f32,
    /// The clearcoat roughness texture's green channel.
    pub clearcoat_roughness: f32,
    /// The clearcoat normal texture's RGB, as [`SurfaceSamples::normal`].
    pub clearcoat_normal: Vec3,
    /// KHR_materials_specular's specularTexture's alpha channel.
    pub specular: f32,
    /// KHR_materials_specular's specularColorTexture's RGB (decoded from sRGB).
    pub specular_color: Vec3,
}

impl SurfaceSamples {
    /// No textures, no vertex color.
    pub const NONE: SurfaceSamples = SurfaceSamples {
        base: Vec4::ONE,
        roughness_metallic: Vec2::ONE,
        specular_glossiness: Vec4::ONE,
        emissive: Vec3::ONE,
        occlusion: 1.0,
        normal: Vec3::new(0.5, 0.5, 1.0),
        clearcoat: 1.0,
        clearcoat_roughness: 1.0,
        clearcoat_normal: Vec3::new(0.5, 0.5, 1.0),
        specular: 1.0,
        specular_color: Vec3::ONE,
    };
}

/// Ambient occlusion's factor on the ambient term (glTF's occlusionTexture): o is the texel's
/// red channel, `strength` in [0, 1].
///
/// ```text
/// ao = 1 + strength · (o − 1)
/// ```
pub fn occlusion(o: f32, strength: f32) -> f32 {
    1.0 + strength * (o - 1.0)
}

/// The material's coefficients at one surface point, and its alpha.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// k_e.
    pub k_e: Vec3,
    /// k_a.
    pub k_a: Vec3,
    /// k_d.
    pub k_d: Vec3,
    /// k_s.
    pub k_s: Vec3,
    /// n_s.
    pub n_s: f32,
    /// Coverage, for MASK and BLEND.
    pub alpha: f32,
}

/// The material's coefficients at a surface point: its constants times what the textures and
/// vertex color say there, or, for a converted material (metallic-roughness or
/// specular-glossiness), the conversion of its factors times them. Occlusion darkens k_a alone
/// (so only the ambient term: docs/shading.md, "Occlusion textures"); an unlit material (KHR_materials_unlit) is k_e = base
/// color and nothing else, the lecture's iteration zero.
pub fn coefficients(material: &Material, samples: &SurfaceSamples) -> Coefficients {
    let base = samples.base.truncate();
    let alpha = material.alpha * samples.base.w;
    if material.unlit {
        let factor = match (&material.metallic_roughness, &material.specular_glossiness) {
            (Some(mr), _) => mr.base_color,
            (None, Some(sg)) => sg.diffuse,
            (None, None) => material.k_d,
        };
        return Coefficients { k_e: factor * base, k_a: Vec3::ZERO, k_d: Vec3::ZERO, k_s: Vec3::ZERO, n_s: 1.0, alpha };
    }
    let k_e = material.k_e * samples.emissive;
    let ao = occlusion(samples.occlusion, material.occlusion_strength);
    let converted = if let Some(mr) = &material.metallic_roughness {
        let roughness = mr.roughness * samples.roughness_metallic.x;
        let metallic = mr.metallic * samples.roughness_metallic.y;
        // KHR_materials_specular's textures scale its factors before the dielectric's F0.
        let dielectric = mr.dielectric.map_or(GLTF_DIELECTRIC, |d| {
            dielectric_specular(d.ior, d.specular * samples.specular, d.specular_color * samples.specular_color)
        });
        Some((blinn_phong_from_metallic_roughness(mr.base_color * base, metallic, roughness, dielectric), mr.stated))
    } else if let Some(sg) = &material.specular_glossiness {
        let texel = samples.specular_glossiness;
        let specular = sg.specular * texel.truncate();
        let glossiness = sg.glossiness * texel.w;
        Some((blinn_phong_from_specular_glossiness(sg.diffuse * base, specular, glossiness), sg.stated))
    } else {
        None
    };
    let c = match converted {
        // Stated coefficients win over the conversion (docs/shading.md, "The lecture's parameters").
        Some((r, s)) => Coefficients {
            k_e,
            k_a: if s.k_a { material.k_a * base } else { r.k_a },
            k_d: if s.k_d { material.k_d * base } else { r.k_d },
            k_s: if s.k_s { material.k_s } else { r.k_s },
            n_s: if s.n_s { material.n_s } else { r.n_s },
            alpha,
        },
        None => Coefficients {
            k_e,
            k_a: material.k_a * base,
            k_d: material.k_d * base,
            k_s: material.k_s,
            n_s: material.n_s,
            alpha,
        },
    };
    Coefficients { k_a: c.k_a * ao, ..c }
}

/// KHR_materials_clearcoat's coefficients at one surface point: the second lobe's reflectance
/// and exponent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearcoatCoefficients {
    /// k_c, the same in every channel.
    pub k_c: f32,
    /// n_c.
    pub n_c: f32,
}

/// The clearcoat's coefficients at a surface point: its factors times what its textures say
/// there (docs/shading.md, "KHR_materials_clearcoat").
///
/// ```text
/// k_c = 0.04 × clearcoat × texture.r        n_c = n_s(clearcoatRoughness × texture.g)
/// ```
///
/// n_s is the metal-rough conversion's rule, with its clamp ([`crate::scene::Material`]'s
/// `from_metallic_roughness`).
pub fn clearcoat_coefficients(clearcoat: &Clearcoat, samples: &SurfaceSamples) -> ClearcoatCoefficients {
    let k_c = CLEARCOAT_F0 * clearcoat.factor * samples.clearcoat;
    let n_c = n_s_from_roughness(clearcoat.roughness * samples.clearcoat_roughness);
    ClearcoatCoefficients { k_c, n_c }
}

/// The shading normal N of a normal-mapped surface (docs/shading.md, "Normal textures"): `n_g`
/// the unit interpolated normal, `tangent` the interpolated tangent (xyz, w the bitangent's
/// sign), `texel` the normal texture's RGB, `scale` glTF's normalTexture.scale.
///
/// ```text
/// T = normalize(T − (N_g·T) N_g)        (re-orthogonalized against N_g)
/// B = cross(N_g, T) · w
/// n = (2·texel − 1) ⊙ (scale, scale, 1)
/// N = normalize(n.x T + n.y B + n.z N_g)
/// ```
///
/// N_g itself where the tangent is parallel to it or the result has no length.
pub fn mapped_normal(n_g: Vec3, tangent: Vec4, texel: Vec3, scale: f32) -> Vec3 {
    let t = tangent.truncate() - n_g * n_g.dot(tangent.truncate());
    let len = t.length();
    // Also where the length is NaN (a degenerate tangent).
    if len.is_nan() || len <= 0.0 {
        return n_g;
    }
    let t = t / len;
    let b = n_g.cross(t) * tangent.w;
    let n = (2.0 * texel - Vec3::ONE) * Vec3::new(scale, scale, 1.0);
    let mapped = n.x * t + n.y * b + n.z * n_g;
    let len = mapped.length();
    if len > 0.0 { mapped / len } else { n_g }
}

/// The emissive term.
///
/// ```text
/// I_e = k_e
/// ```
pub fn emissive(k_e: Vec3) -> Vec3 {
    k_e
}

/// The ambient term: the material's ambient reflectance times the scene's ambient light.
///
/// ```text
/// I_a = k_a ⊙ I_La
/// ```
pub fn ambient(k_a: Vec3, i_la: Vec3) -> Vec3 {
    k_a * i_la
}

/// Lambert's diffuse term for one light, before the light's color and `s_j`.
///
/// ```text
/// I_d = k_d (N·L)        for N·L > 0 (the caller applies B)
/// ```
pub fn diffuse(k_d: Vec3, n_dot_l: f32) -> Vec3 {
    k_d * n_dot_l
}

/// `(x)_+^e`: `x^e` for `x > 0`, else 0. Defined for `e = 0` too (1 where `x > 0`).
pub fn positive_pow(x: f32, e: f32) -> f32 {
    if x > 0.0 { x.powf(e) } else { 0.0 }
}

/// Blinn's halfway vector between the light and view directions; zero if they cancel.
///
/// ```text
/// H = normalize(L + V) = (L + V) · 1/|L + V|
/// ```
pub fn halfway(l: Vec3, v: Vec3) -> Vec3 {
    let sum = l + v;
    let len2 = sum.dot(sum);
    if len2 > 0.0 { sum * (1.0 / len2.sqrt()) } else { Vec3::ZERO }
}

/// The cosine Blinn-Phong raises to `n_s` (Blinn 1977).
///
/// ```text
/// N·H,   H = normalize(L + V)
/// ```
pub fn blinn_phong_cosine(n: Vec3, l: Vec3, v: Vec3) -> f32 {
    n.dot(halfway(l, v))
}

/// The cosine Phong raises to `n_s` (Phong 1975).
///
/// ```text
/// R·V,   R = 2 (N·L) N − L
/// ```
pub fn phong_cosine(n: Vec3, l: Vec3, v: Vec3) -> f32 {
    let r = 2.0 * n.dot(l) * n - l;
    r.dot(v)
}

/// The specular factor, by the material's model: the model's cosine, then one power.
///
/// ```text
/// spec = (N·H)_+^n_s (Blinn-Phong)   or   (R·V)_+^n_s (Phong)
/// ```
pub fn specular(model: SpecularModel, n: Vec3, l: Vec3, v: Vec3, n_s: f32) -> f32 {
    let cosine = match model {
        SpecularModel::BlinnPhong => blinn_phong_cosine(n, l, v),
        SpecularModel::Phong => phong_cosine(n, l, v),
    };
    positive_pow(cosine, n_s)
}

/// Distance attenuation of point and spot lights.
///
/// ```text
/// att = 1 / (a + b r + c r²)
/// ```
pub fn attenuation(abc: Attenuation, r: f32) -> f32 {
    1.0 / (abc.a + abc.b * r + abc.c * r * r)
}

/// glTF's `range` as a window that reaches zero at the range (KHR_lights_punctual's recommended
/// falloff without its 1/r², which [`attenuation`] already provides); 1 without a range.
///
/// ```text
/// window = clamp(1 − (r / range)⁴, 0, 1)²
/// ```
pub fn range_window(r: f32, range: Option<f32>) -> f32 {
    match range {
        Some(range) => {
            let q = r / range;
            let w = (1.0 - q * q * q * q).clamp(0.0, 1.0);
            w * w
        }
        None => 1.0,
    }
}

/// The lecture's spot factor: a hard cutoff β and an exponent e.
///
/// ```text
/// spot = (cos α)_+^e   if cos α ≥ cos β, else 0;   cos α = (−L)·S
/// ```
pub fn spot_lecture(cos_alpha: f32, cos_cutoff: f32, exponent: f32) -> f32 {
    if cos_alpha >= cos_cutoff { positive_pow(cos_alpha, exponent) } else { 0.0 }
}

/// glTF's smooth spot factor (KHR_lights_punctual), full inside the inner cone, zero outside
/// the outer one.
///
/// ```text
/// t = clamp((cos α − cos outer) / max(cos inner − cos outer, 0.001), 0, 1);   spot = t²
/// ```
pub fn spot_smooth(cos_alpha: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let scale = 1.0 / (cos_inner - cos_outer).max(0.001);
    let t = ((cos_alpha - cos_outer) * scale).clamp(0.0, 1.0);
    t * t
}

/// One light as seen from a surface point: the unit direction towards it and its factor `s_j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// `L_j`, unit, from the point towards the light.
    pub l: Vec3,
    /// `s_j`: attenuation × spot factor × range window (1 for directional lights).
    pub s: f32,
}

/// `L_j` and `s_j` of a directional light travelling along `direction`.
pub fn directional_sample(direction: Vec3) -> LightSample {
    LightSample { l: -direction, s: 1.0 }
}

/// `L_j` and `s_j` of a point light at `position`, seen from `p`: `L = (Q − P) · 1/r`.
pub fn point_sample(position: Vec3, abc: Attenuation, range: Option<f32>, p: Vec3) -> LightSample {
    let to_light = position - p;
    let r2 = to_light.dot(to_light);
    let inv_r = 1.0 / r2.sqrt();
    let r = r2 * inv_r;
    LightSample { l: to_light * inv_r, s: attenuation(abc, r) * range_window(r, range) }
}

/// `L_j` and `s_j` of a spot light at `position` with axis `direction`, seen from `p`.
pub fn spot_sample(
    position: Vec3,
    direction: Vec3,
    abc: Attenuation,
    range: Option<f32>,
    cone: SpotCone,
    p: Vec3,
) -> LightSample {
    let to_light = position - p;
    let r2 = to_light.dot(to_light);
    let inv_r = 1.0 / r2.sqrt();
    let r = r2 * inv_r;
    let l = to_light * inv_r;
    let cos_alpha = (-l).dot(direction);
    let spot = match cone {
        SpotCone::Lecture { cutoff, exponent } => spot_lecture(cos_alpha, cutoff.cos(), exponent),
        SpotCone::Smooth { inner, outer } => spot_smooth(cos_alpha, inner.cos(), outer.cos()),
    };
    LightSample { l, s: spot * attenuation(abc, r) * range_window(r, range) }
}

/// `L_j` and `s_j` for any light at the surface point `p` (docs/shading.md's table, "Lights").
pub fn light_sample(light: &Light, p: Vec3) -> LightSample {
    match light.kind {
        LightKind::Directional { direction } => directional_sample(direction),
        LightKind::Point { position, attenuation, range } => point_sample(position, attenuation, range, p),
        LightKind::Spot { position, direction, attenuation, range, cone } => {
            spot_sample(position, direction, attenuation, range, cone, p)
        }
    }
}

/// A light's sample with its visibility V_j (docs/shading.md, "Shadows"): `s_j · V_j`, and L_j
/// as it is. V_j is 1 for a light that casts no shadow, so its term is the lecture's.
pub fn shadowed(sample: LightSample, v_j: f32) -> LightSample {
    LightSample { l: sample.l, s: sample.s * v_j }
}

/// [`shadowed`]`(sample, V_j)` where the light reaches the side `n` faces (s_j > 0 and
/// N·L_j > 0), the sample as it is elsewhere: there the term is 0 whatever V_j, so `v_j` (the
/// maps' lookup) is not called.
pub fn shadowed_where_lit(sample: LightSample, n: Vec3, v_j: impl FnOnce() -> f32) -> LightSample {
    if sample.s > 0.0 && n.dot(sample.l) > 0.0 {
        return shadowed(sample, v_j());
    }
    sample
}

/// The receiving point P as a shadow map compares it: moved towards the light by the
/// constant bias and along its normal N_g by the normal bias, in texels of the map at P
/// (`texel`, their world size there):
///
/// ```text
/// P' = P + texel · ( b_c · L + b_n · sin θ · N_g ),   cos θ = clamp(N_g·L, 0, 1)
/// ```
///
/// N_g is the interpolated normal (turned to the viewer on a back face), not a normal map's.
pub fn shadow_biased(p: Vec3, n_g: Vec3, l: Vec3, texel: f32, bias: &ShadowBias) -> Vec3 {
    let cos = n_g.dot(l).clamp(0.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    p + (l * bias.constant + n_g * (bias.normal * sin)) * texel
}

/// How the receiving surface's depth in a map changes per texel (along u, then v): its tangent
/// plane through P' with normal N_g, taken into the map's clip space (`world_from_clip`, the
/// face's inverse projection; a plane stays a plane there, in a perspective map too), whose
/// depth `z = −(a x + b y + d) / c` over NDC x and y; a texel is 2 / size of NDC, v down. Each
/// rate at most [`MAX_RECEIVER_SLOPE`] (a plane along the light's direction has none).
///
/// ```text
/// (a, b, c, d) = world_from_clipᵀ · (N_g, −N_g·P'),   ∂z/∂u = −(a / c) · 2 / size,   ∂z/∂v = (b / c) · 2 / size
/// ```
pub fn receiver_slope(world_from_clip: glam::Mat4, p: Vec3, n_g: Vec3, size: f32) -> (f32, f32) {
    let plane = n_g.extend(-n_g.dot(p));
    plane_slope(
        world_from_clip.x_axis.dot(plane),
        world_from_clip.y_axis.dot(plane),
        world_from_clip.z_axis.dot(plane),
        size,
    )
}

/// The rates of [`receiver_slope`] of the plane `a x + b y + c z + d = 0` of a map's clip space.
///
/// ```text
/// ∂z/∂u = −(a / c) · 2 / size,   ∂z/∂v = (b / c) · 2 / size
/// ```
pub fn plane_slope(a: f32, b: f32, c: f32, size: f32) -> (f32, f32) {
    let per_texel = 2.0 / size;
    let rate = |k: f32| if c != 0.0 { (k / c * per_texel).clamp(-MAX_RECEIVER_SLOPE, MAX_RECEIVER_SLOPE) } else { 0.0 };
    (-rate(a), rate(b))
}

/// Percentage-closer filtering: the share of `filter × filter` bilinear comparisons, one texel
/// apart and centered on map point (u, v) (in texels; texel centers at half-integers), that find
/// the receiver no farther than the caster `stored` at texel (x, y). The receiver's depth at a
/// texel is its plane's there (`d` at (u, v), `slope` per texel along u and v:
/// [`receiver_slope`]) plus the slope bias, `b_s` texels of that slope towards the light, so that
/// a flat receiver never shadows itself at any angle (reversed depth: larger is nearer). The
/// bilinear weights of the samples add up per texel, (`filter` + 1)² texels in all:
///
/// ```text
/// x0 = ⌊u − filter/2⌋, fx = u − filter/2 − x0   (y0, fy likewise)
/// wx = (1 − fx, 1, …, 1, fx),  wy likewise                           (filter + 1 weights each)
/// d_ij = d + s_u (x0 + i + ½ − u) + s_v (y0 + j + ½ − v) + b_s (|s_u| + |s_v|)
/// V = Σ_i Σ_j wx_i · wy_j · [d_ij ≥ stored(x0 + i, y0 + j)] / filter²
/// ```
///
/// Texels beyond the map's edge read the edge's.
pub fn pcf(
    (filter, size): (u32, u32),
    (u, v): (f32, f32),
    (d, (s_u, s_v), b_s): (f32, (f32, f32), f32),
    stored: impl Fn(u32, u32) -> f32,
) -> f32 {
    let half = filter as f32 * 0.5;
    let (tx, ty) = (u - half, v - half);
    let (x0, y0) = (tx.floor(), ty.floor());
    let (fx, fy) = (tx - x0, ty - y0);
    let weight = |i: u32, f: f32| {
        if i == 0 {
            1.0 - f
        } else if i == filter {
            f
        } else {
            1.0
        }
    };
    let texel = |origin: f32, i: u32| (origin + i as f32).clamp(0.0, (size - 1) as f32) as u32;
    let nearer = d + b_s * (s_u.abs() + s_v.abs());
    let mut lit = 0.0;
    for j in 0..=filter {
        let mut row = 0.0;
        let dv = y0 + j as f32 + 0.5 - v;
        for i in 0..=filter {
            let du = x0 + i as f32 + 0.5 - u;
            if nearer + s_u * du + s_v * dv >= stored(texel(x0, i), texel(y0, j)) {
                row += weight(i, fx);
            }
        }
        lit += row * weight(j, fy);
    }
    lit / (filter * filter) as f32
}

/// Where a receiver falls on a light's map ([`on_face`], [`on_cube`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// (u, v) in texels, x right and y down.
    pub uv: (f32, f32),
    /// Its depth there (reversed: 1 at the near plane, 0 at the far one).
    pub depth: f32,
    /// The depth's rates per texel along u and v ([`receiver_slope`]).
    pub slope: (f32, f32),
    /// The face, of the light's own: 0 for a one-face map, else the cube's face. (The WGSL's
    /// `MapPoint` holds `layer` here instead, the same face's layer in the one array of every
    /// light's maps, which is what the GPU reads; the reference keeps each light's maps apart.)
    pub face: usize,
    /// The clip w: 0 or less behind a perspective map's eye, where nothing is shadowed.
    pub w: f32,
}

/// NDC x and y to texels of a map of `size`, their rows top to bottom.
///
/// ```text
/// (u, v) = ((x / 2 + ½) · size, (½ − y / 2) · size)
/// ```
pub fn map_texels((x, y): (f32, f32), size: f32) -> (f32, f32) {
    ((x * 0.5 + 0.5) * size, (0.5 - y * 0.5) * size)
}

/// P on face `face` of a light at `eye`: P' ([`shadow_biased`], with the face's texel at P)
/// through the face's projection, and the receiver's plane ([`receiver_slope`]) through its
/// inverse.
pub fn on_face(
    map: &ShadowFace,
    face: usize,
    eye: Vec3,
    (p, n_g, l): (Vec3, Vec3, Vec3),
    shadows: &Shadows,
) -> MapPoint {
    let biased = shadow_biased(p, n_g, l, map.texel_at(p, eye), &shadows.bias);
    let clip = map.clip_from_world * biased.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let size = shadows.map_size as f32;
    let slope = receiver_slope(map.world_from_clip, biased, n_g, size);
    MapPoint { uv: map_texels((ndc.x, ndc.y), size), depth: ndc.z, slope, face, w: clip.w }
}

/// P on the face of the cube `shadow` (of `depth`) that P's direction from the light looks through
/// ([`cube_face`]), by the face's axes rather than its matrices: with d = P' − eye along them
/// ([`cube_coordinates`]) = (x, y, m) and the cube's [`CubeDepth`] (a, b),
///
/// ```text
/// ndc = (x / m, y / m, (b − a·m) / m),   the plane's (a, b, c) = (N_g·r, N_g·u, −N_g·d / b)
/// ```
pub fn on_cube(shadow: &LightShadow, depth: CubeDepth, (p, n_g, l): (Vec3, Vec3, Vec3), shadows: &Shadows) -> MapPoint {
    let face = cube_face(p - shadow.eye);
    let texel = shadow.faces[0].texel * cube_coordinates(face, p - shadow.eye).z.max(0.0);
    let biased = shadow_biased(p, n_g, l, texel, &shadows.bias);
    let d = cube_coordinates(face, biased - shadow.eye);
    let ndc = Vec3::new(d.x / d.z, d.y / d.z, (depth.b - depth.a * d.z) / d.z);
    let plane = cube_coordinates(face, n_g);
    let size = shadows.map_size as f32;
    let slope = plane_slope(plane.x, plane.y, -n_g.dot(biased - shadow.eye) / depth.b, size);
    MapPoint { uv: map_texels((ndc.x, ndc.y), size), depth: ndc.z, slope, face, w: d.z }
}

/// V_j of a light with the maps `shadow` (of `shadows`' size, filter and bias), at the point
/// `p` with normal `n_g` and direction to the light `l`; `stored(face, x, y)` reads a map.
///
/// P falls on the map by [`on_face`], or [`on_cube`] for a cube: (u, v) on the map and its
/// depth, clamped to [0, 1] (a point beyond the far plane, farther than every caster, compares
/// as the far plane); the comparisons are [`pcf`]'s, with the receiver's plane. Behind a
/// perspective map's eye: 1. (The shader is told each light's kind, so that llvmpipe, which
/// runs both ways of a branch, runs one.)
pub fn visibility(
    shadow: &LightShadow,
    shadows: &Shadows,
    (p, n_g, l): (Vec3, Vec3, Vec3),
    stored: impl Fn(usize, u32, u32) -> f32,
) -> f32 {
    let at = match shadow.cube {
        Some(depth) => on_cube(shadow, depth, (p, n_g, l), shadows),
        None => on_face(&shadow.faces[0], 0, shadow.eye, (p, n_g, l), shadows),
    };
    if at.w <= 0.0 {
        return 1.0;
    }
    let depth = (at.depth.clamp(0.0, 1.0), at.slope, shadows.bias.slope);
    pcf((shadows.filter, shadows.map_size), at.uv, depth, |x, y| stored(at.face, x, y))
}

/// The [`Aov::Shadow`] of a surface point: the share of the casting lights' direct light that
/// arrives, `casts(j)` for the lights that cast (and `v_j` their V_j); 1 where none reaches.
///
/// ```text
/// Σ_j V_j w_j / Σ_j w_j over casting lights,   w_j = s_j · (I_L,j.r + I_L,j.g + I_L,j.b) · (N·L_j)_+
/// ```
pub fn shadow_share(
    n: Vec3,
    p: Vec3,
    lights: &[Light],
    casts: &dyn Fn(usize) -> bool,
    v_j: &dyn Fn(usize, Vec3) -> f32,
) -> f32 {
    let (mut arrives, mut total) = (0.0, 0.0);
    for (j, light) in lights.iter().enumerate() {
        let sample = light_sample(light, p);
        let w = sample.s * light.intensity.element_sum() * n.dot(sample.l).max(0.0);
        if casts(j) {
            total += w;
            arrives += w * v_j(j, sample.l);
        }
    }
    if total > 0.0 { arrives / total } else { 1.0 }
}

/// Whether a render of `aov` (the picture for `None`) sums `term`: the picture sums all four.
pub fn keeps(aov: Option<Aov>, term: Aov) -> bool {
    aov.is_none() || aov == Some(term)
}

/// The parts of the equation a render evaluates: [`Terms::of`] its AOV. (The CPU reference's
/// deliberate faults, feature `fault-injection`, leave out one more, B_j among them; nothing else
/// does, and the WGSL has only its AOV's `keeps`.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    /// k_e.
    pub emissive: bool,
    /// k_a ⊙ I_La.
    pub ambient: bool,
    /// k_d (N·L_j).
    pub diffuse: bool,
    /// k_s · spec_j.
    pub specular: bool,
    /// B_j: no light from below the surface.
    pub b: bool,
}

impl Terms {
    /// The whole equation.
    pub const ALL: Terms = Terms { emissive: true, ambient: true, diffuse: true, specular: true, b: true };

    /// What a render of `aov` (the picture for `None`) evaluates: the terms it [`keeps`], and B_j.
    pub fn of(aov: Option<Aov>) -> Terms {
        Terms {
            emissive: keeps(aov, Aov::Emissive),
            ambient: keeps(aov, Aov::Ambient),
            diffuse: keeps(aov, Aov::Diffuse),
            specular: keeps(aov, Aov::Specular),
            b: true,
        }
    }

    /// What both evaluate.
    pub fn and(self, other: Terms) -> Terms {
        Terms {
            emissive: self.emissive && other.emissive,
            ambient: self.ambient && other.ambient,
            diffuse: self.diffuse && other.diffuse,
            specular: self.specular && other.specular,
            b: self.b && other.b,
        }
    }
}

/// One light's share of the sum, with `i_l` its intensity, of the terms `keep` evaluates:
///
/// ```text
/// s_j · I_L,j · B_j · [k_d (N·L_j) + k_s · spec_j],   B_j = 1 where N·L_j > 0, else 0
/// ```
pub fn light_term(
    c: &Coefficients,
    model: SpecularModel,
    n: Vec3,
    v: Vec3,
    i_l: Vec3,
    sample: LightSample,
    keep: Terms,
) -> Vec3 {
    let n_dot_l = n.dot(sample.l);
    // B_j: no light from below the surface, on both terms.
    if n_dot_l > 0.0 || !keep.b {
        let mut terms = Vec3::ZERO;
        if keep.diffuse {
            terms += diffuse(c.k_d, n_dot_l);
        }
        if keep.specular {
            terms += c.k_s * specular(model, n, sample.l, v, c.n_s);
        }
        return sample.s * i_l * terms;
    }
    Vec3::ZERO
}

/// KHR_materials_clearcoat's lobe for one light, with `n` the clearcoat normal N_c, of the
/// terms `keep` evaluates (the lobe is part of the specular term):
///
/// ```text
/// s_j · I_L,j · B_c,j · k_c · (N_c·H_j)_+^n_c,   B_c,j = 1 where N_c·L_j > 0, else 0
/// ```
///
/// Always Blinn's cosine, whichever model the base layer uses (docs/shading.md, "KHR_materials_clearcoat").
pub fn clearcoat_term(
    cc: &ClearcoatCoefficients,
    n: Vec3,
    v: Vec3,
    i_l: Vec3,
    sample: LightSample,
    keep: Terms,
) -> Vec3 {
    let n_dot_l = n.dot(sample.l);
    if keep.specular && (n_dot_l > 0.0 || !keep.b) {
        let lobe = cc.k_c * positive_pow(blinn_phong_cosine(n, sample.l, v), cc.n_c);
        return sample.s * i_l * lobe;
    }
    Vec3::ZERO
}

/// KHR_materials_clearcoat's second lobe summed over `lights` (in the order [`shade`] sums
/// them), added after the base layer's whole equation: `n` is N_c, the other arguments as
/// [`shade`]'s.
///
/// ```text
/// Σ_j s_j · I_L,j · B_c,j · k_c · (N_c·H_j)_+^n_c
/// ```
pub fn clearcoat_sum(
    cc: &ClearcoatCoefficients,
    (n, v, p): (Vec3, Vec3, Vec3),
    lights: &[Light],
    keep: Terms,
    v_j: &dyn Fn(usize, Vec3) -> f32,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for (j, light) in lights.iter().enumerate() {
        let sample = light_sample(light, p);
        sum += clearcoat_term(cc, n, v, light.intensity, shadowed_where_lit(sample, n, || v_j(j, sample.l)), keep);
    }
    sum
}

/// The whole equation at one surface point: `c` the coefficients there, `n` the unit normal
/// (already turned to the viewer on a back face), `v` the unit direction to the eye, `p` the
/// world position. `lights` are summed in the order given; the renderers give them in
/// [`shading_order`](crate::scene::shading_order), as the WGSL's three loops (one per kind) do.
/// `keep` names the parts evaluated ([`Terms::of`] the render's AOV). `v_j(j, L_j)` is light
/// j's visibility ([`visibility`], or 1 without shadows).
#[allow(clippy::too_many_arguments)]
pub fn shade(
    c: &Coefficients,
    model: SpecularModel,
    n: Vec3,
    v: Vec3,
    p: Vec3,
    lights: &[Light],
    i_la: Vec3,
    keep: Terms,
    v_j: &dyn Fn(usize, Vec3) -> f32,
) -> Vec3 {
    let mut color = Vec3::ZERO;
    if keep.emissive {
        color += emissive(c.k_e);
    }
    if keep.ambient {
        color += ambient(c.k_a, i_la);
    }
    for (j, light) in lights.iter().enumerate() {
        let sample = light_sample(light, p);
        color += light_term(c, model, n, v, light.intensity, shadowed_where_lit(sample, n, || v_j(j, sample.l)), keep);
    }
    color
}

/// What a render stores of I: the picture exposed and tone mapped ([`exposed`]), a term of it
/// as it is.
pub fn output(i: Vec3, aov: Option<Aov>, scale: f32, tonemap: Tonemap) -> Vec3 {
    match aov {
        None => exposed(i, scale, tonemap),
        Some(_) => i,
    }
}

/// What the output stores of I: exposed by `2^EV` (`scale` = 2^EV), then tone mapped. The
/// output encoding (clamp, sRGB) comes after, in the frame's format.
///
/// ```text
/// out = tonemap(scale · I)
/// ```
pub fn exposed(i: Vec3, scale: f32, tonemap: Tonemap) -> Vec3 {
    let x = i * scale;
    match tonemap {
        Tonemap::None => x,
        Tonemap::Aces => x.map(aces),
        Tonemap::KhronosNeutral => khronos_neutral(x),
    }
}

/// The ACES filmic curve, Narkowicz's fit, on one channel.
///
/// ```text
/// aces(x) = clamp(x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), 0, 1)
/// ```
pub fn aces(x: f32) -> f32 {
    let x = x.max(0.0);
    (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// Khronos PBR Neutral, on a color (Khronos's reference formulation).
///
/// ```text
/// x = min(r, g, b);  offset = x − 6.25 x² if x < 0.08, else 0.04;  c = c − offset
/// peak = max(r, g, b); if peak < 0.76: c
/// d = 0.24;  new = 1 − d² / (peak + d − 0.76);  c = c · new / peak
/// g = 1 − 1 / (0.15 (peak − new) + 1);  mix(c, (new, new, new), g)
/// ```
pub fn khronos_neutral(c: Vec3) -> Vec3 {
    const START: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = c.min_element();
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c - Vec3::splat(offset);
    let peak = c.max_element();
    if peak < START {
        return c;
    }
    let d = 1.0 - START;
    let new_peak = 1.0 - d * d / (peak + d - START);
    let c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.lerp(Vec3::splat(new_peak), g)
}

/// V at `p`: the unit direction towards the eye, or against the view direction for an
/// orthographic camera (docs/shading.md, "The equation").
pub fn view_direction(camera: &Camera, p: Vec3) -> Vec3 {
    if camera.is_orthographic() {
        return -camera.forward();
    }
    (camera.eye() - p).normalize()
}

/// The surface point a render of a surface AOV writes about: where, its unit normal N (as the
/// equation used it), and whose it is.
pub struct SurfacePoint {
    /// World position.
    pub p: Vec3,
    /// The shading normal.
    pub n: Vec3,
    /// Its instance's index in the scene.
    pub instance: u32,
    /// Its material's index in the scene.
    pub material: u32,
}

/// What a render writes at a surface point: `color` (the picture or a term, as stored) with
/// its alpha, or one of the point's surface AOVs with alpha 1 (the coverage; 0 is the
/// background). Depth is along the camera's forward axis, for both projections.
pub fn written(color: Vec4, aov: Option<Aov>, point: &SurfacePoint, camera: &Camera) -> Vec4 {
    let at = |x: f32| Vec4::new(x, 0.0, 0.0, 1.0);
    match aov {
        Some(Aov::Depth) => at((point.p - camera.eye()).dot(camera.forward())),
        Some(Aov::Normal) => point.n.extend(1.0),
        Some(Aov::Position) => point.p.extend(1.0),
        Some(Aov::Instance) => at(point.instance as f32),
        Some(Aov::Material) => at(point.material as f32),
        _ => color,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f32 = 1e-6;

    #[test]
    fn worked_check_of_shading_md() {
        // Directional light along −Z, N = V = +Z, k_d = 0.5, k_s = 0: I = 0.5 → sRGB 187.5.
        let m = Material::new(Vec3::splat(0.5), Vec3::ZERO, 1.0);
        let light = Light::directional(Vec3::NEG_Z, Vec3::ONE);
        let c = coefficients(&m, &SurfaceSamples::NONE);
        let i = shade(&c, m.model, Vec3::Z, Vec3::Z, Vec3::Z, &[light], Vec3::ZERO, Terms::ALL, &|_, _| 1.0);
        assert!((i - Vec3::splat(0.5)).abs().max_element() < EPS);
        assert!((crate::color::srgb_encode(0.5) * 255.0 - 187.516).abs() < 1e-2);
    }

    #[test]
    fn no_light_from_below_and_no_nan_at_the_edges() {
        let m = Material::new(Vec3::ONE, Vec3::ONE, 0.0);
        let below = Light::directional(Vec3::Z, Vec3::ONE);
        let c = coefficients(&m, &SurfaceSamples::NONE);
        assert_eq!(
            shade(&c, m.model, Vec3::Z, Vec3::Z, Vec3::ZERO, &[below], Vec3::ZERO, Terms::ALL, &|_, _| 1.0),
            Vec3::ZERO
        );
        // n_s = 0: spec is 1 where the dot product is positive and 0 elsewhere, never pow(0, 0).
        assert_eq!(positive_pow(0.0, 0.0), 0.0);
        assert_eq!(positive_pow(-0.5, 3.0), 0.0);
        assert_eq!(positive_pow(0.25, 0.0), 1.0);
        // Grazing light with L = −V: the halfway vector is zero, not NaN.
        assert_eq!(halfway(Vec3::X, Vec3::NEG_X), Vec3::ZERO);
    }

    #[test]
    fn terms_follow_the_aov_and_b_cuts_light_from_below() {
        assert_eq!(Terms::of(None), Terms::ALL);
        let diffuse = Terms::of(Some(Aov::Diffuse));
        assert_eq!(diffuse, Terms { emissive: false, ambient: false, specular: false, ..Terms::ALL });
        assert_eq!(diffuse.and(Terms { diffuse: false, ..Terms::ALL }), Terms { diffuse: false, ..diffuse });
        // Light from below: nothing with B_j, −k_d (N·L) without it.
        let m = Material::new(Vec3::splat(0.5), Vec3::ZERO, 1.0);
        let c = coefficients(&m, &SurfaceSamples::NONE);
        let below = directional_sample(Vec3::Z);
        assert_eq!(light_term(&c, m.model, Vec3::Z, Vec3::Z, Vec3::ONE, below, Terms::ALL), Vec3::ZERO);
        let without_b = Terms { b: false, ..Terms::ALL };
        assert_eq!(light_term(&c, m.model, Vec3::Z, Vec3::Z, Vec3::ONE, below, without_b), Vec3::splat(-0.5));
    }

    #[test]
    fn specular_invariants() {
        let n = Vec3::Z;
        let l = Vec3::new(0.6, 0.0, 0.8);
        let v = Vec3::new(-0.28, 0.0, 0.96);
        // Blinn's H is symmetric in L and V.
        assert_eq!(halfway(l, v), halfway(v, l));
        // The specular factor never exceeds 1, so the term never exceeds k_s.
        for n_s in [0.0, 1.0, 7.5, 100.0] {
            assert!(specular(SpecularModel::BlinnPhong, n, l, v, n_s) <= 1.0);
            assert!(specular(SpecularModel::Phong, n, l, v, n_s) <= 1.0);
        }
        // Phong at the mirror direction is exactly 1: R = (−0.6, 0, 0.8).
        assert!((specular(SpecularModel::Phong, n, l, Vec3::new(-0.6, 0.0, 0.8), 50.0) - 1.0).abs() < 1e-5);
        assert!((phong_cosine(n, l, Vec3::new(-0.6, 0.0, 0.8)) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn point_and_spot_factors() {
        // r = 2: 1 / (1 + 0.5·2 + 0.25·4) = 1/3.
        assert!((attenuation(Attenuation::new(1.0, 0.5, 0.25), 2.0) - 1.0 / 3.0).abs() < EPS);
        // cos α = 0.9 inside a 30° cutoff (cos β = 0.866), e = 2: 0.81.
        assert!((spot_lecture(0.9, 30f32.to_radians().cos(), 2.0) - 0.81).abs() < EPS);
        assert_eq!(spot_lecture(0.8, 30f32.to_radians().cos(), 2.0), 0.0);
        // Halfway between cos inner and cos outer: t = 0.5, spot = 0.25.
        assert!((spot_smooth(0.85, 0.9, 0.8) - 0.25).abs() < 1e-5);
        assert_eq!(range_window(3.0, Some(3.0)), 0.0);
        // r = range/2: (1 − 1/16)² = 0.87890625.
        assert!((range_window(1.0, Some(2.0)) - 0.878_906_25).abs() < EPS);
    }

    #[test]
    fn textures_multiply_constants_or_the_conversions_inputs() {
        // Stated: base texture 0.5 halves k_d and k_a, leaves k_s.
        let m = Material::new(Vec3::splat(0.8), Vec3::splat(0.3), 10.0);
        let half = SurfaceSamples { base: Vec4::new(0.5, 0.5, 0.5, 0.25), ..SurfaceSamples::NONE };
        let c = coefficients(&m, &half);
        assert_eq!((c.k_d, c.k_a, c.k_s, c.alpha), (Vec3::splat(0.4), Vec3::splat(0.4), Vec3::splat(0.3), 0.25));
        // Converted metal: the base texture reaches k_s too (k_s = base for metallic 1).
        let metal = Material::from_metallic_roughness(Vec3::ONE, 1.0, 0.5, Vec3::ZERO);
        let c = coefficients(&metal, &half);
        assert_eq!((c.k_d, c.k_s), (Vec3::ZERO, Vec3::splat(0.5)));
        // The metallicRoughness texture scales the factors: metallic 1 × 0 = 0 gives a dielectric,
        // roughness 0.5 × 1: n_s = 2 / 0.0625 − 2 = 30.
        let mr = SurfaceSamples { roughness_metallic: Vec2::new(1.0, 0.0), ..SurfaceSamples::NONE };
        let c = coefficients(&metal, &mr);
        assert_eq!(c.k_d, Vec3::ONE);
        assert!((c.n_s - 30.0).abs() < 1e-4);
        // Untextured, the per-fragment conversion equals the importer's constants.
        let c = coefficients(&metal, &SurfaceSamples::NONE);
        assert_eq!((c.k_d, c.k_a, c.k_s, c.n_s), (metal.k_d, metal.k_a, metal.k_s, metal.n_s));
    }

    #[test]
    fn specular_texels_scale_the_dielectric_per_fragment() {
        // Base 1, metallic 0, the extensions' defaults (ior 1.5: 0.04) with specular 1 × texel
        // 0.5 and color 1 × texel (1, 0.5, 0): F0 = 0.5 × 0.04 × (1, 0.5, 0), k_d = 1 − 0.5 × 0.04.
        let m = Material::from_metallic_roughness(Vec3::ONE, 0.0, 0.5, Vec3::ZERO)
            .with_dielectric(crate::scene::Dielectric::default());
        let texel = SurfaceSamples { specular: 0.5, specular_color: Vec3::new(1.0, 0.5, 0.0), ..SurfaceSamples::NONE };
        let c = coefficients(&m, &texel);
        assert!((c.k_s - Vec3::new(0.02, 0.01, 0.0)).abs().max_element() < 1e-7, "{}", c.k_s);
        assert!((c.k_d - Vec3::splat(0.98)).abs().max_element() < 1e-7, "{}", c.k_d);
        // Without the extensions the texels change nothing: core glTF's 0.04.
        let plain = Material::from_metallic_roughness(Vec3::ONE, 0.0, 0.5, Vec3::ZERO);
        assert_eq!(coefficients(&plain, &texel).k_s, Vec3::splat(0.04));
    }

    #[test]
    fn the_clearcoat_lobe_by_hand() {
        // Factor 0.5 × texel 0.5, roughness 0.5 × texel 1: k_c = 0.04 × 0.25 = 0.01,
        // n_c = 2 / 0.5⁴ − 2 = 30.
        let cc = crate::scene::Clearcoat::new(0.5, 0.5);
        let samples = SurfaceSamples { clearcoat: 0.5, ..SurfaceSamples::NONE };
        let c = clearcoat_coefficients(&cc, &samples);
        assert!((c.k_c - 0.01).abs() < 1e-7 && (c.n_c - 30.0).abs() < 1e-4, "{c:?}");
        // N_c = V = +Z, L = (0.6, 0, 0.8), I_L = 2: 2 × 0.01 × (N_c·H)^30, H = normalize(0.6, 0, 1.8).
        let lights = [Light::directional(Vec3::new(-0.6, 0.0, -0.8), Vec3::splat(2.0))];
        let n_dot_h = 1.8 / 3.6f32.sqrt();
        let expected = 2.0 * 0.01 * n_dot_h.powf(30.0);
        let sum = clearcoat_sum(&c, (Vec3::Z, Vec3::Z, Vec3::ZERO), &lights, Terms::ALL, &|_, _| 1.0);
        assert!((sum - Vec3::splat(expected)).abs().max_element() < 1e-7, "{sum}");
        // B_c is the clearcoat normal's: nothing from below N_c; and the lobe is specular.
        assert_eq!(clearcoat_sum(&c, (Vec3::NEG_Z, Vec3::Z, Vec3::ZERO), &lights, Terms::ALL, &|_, _| 1.0), Vec3::ZERO);
        let diffuse_only = Terms::of(Some(Aov::Diffuse));
        assert_eq!(clearcoat_sum(&c, (Vec3::Z, Vec3::Z, Vec3::ZERO), &lights, diffuse_only, &|_, _| 1.0), Vec3::ZERO);
        // Roughness 1 is the broadest lobe, n_c = 1 (the n_s rule's clamp).
        assert_eq!(clearcoat_coefficients(&crate::scene::Clearcoat::new(1.0, 1.0), &SurfaceSamples::NONE).n_c, 1.0);
    }

    #[test]
    fn the_specular_glossiness_texel_scales_specular_and_glossiness() {
        // D = 0.5, S = 1, g = 1 times the texel (S = (0.5, 0.25, 0), g = 0.5): k_s = (0.5, 0.25, 0),
        // k_d = 0.5 × (1 − 0.5), n_s = 2 / 0.5⁴ − 2 = 30; a base texel of 0.5 halves D only.
        let sg = Material::from_specular_glossiness(Vec3::splat(0.5), Vec3::ONE, 1.0, Vec3::ZERO);
        let texel = SurfaceSamples {
            base: Vec4::new(0.5, 0.5, 0.5, 1.0),
            specular_glossiness: Vec4::new(0.5, 0.25, 0.0, 0.5),
            ..SurfaceSamples::NONE
        };
        let c = coefficients(&sg, &texel);
        assert_eq!((c.k_s, c.k_d), (Vec3::new(0.5, 0.25, 0.0), Vec3::splat(0.125)));
        assert!((c.n_s - 30.0).abs() < 1e-4);
        // Untextured, the per-fragment conversion equals the importer's constants; unlit, it is
        // the diffuse color.
        let c = coefficients(&sg, &SurfaceSamples::NONE);
        assert_eq!((c.k_d, c.k_a, c.k_s, c.n_s), (sg.k_d, sg.k_a, sg.k_s, sg.n_s));
        let unlit = Material { unlit: true, ..sg };
        assert_eq!(coefficients(&unlit, &texel).k_e, Vec3::splat(0.25));
    }
}
