//! Lights: directional, point and spot, with the lecture's attenuation and both spot models.
//!
//! Every light is stated in world space. The two spot models live in one enum ([`SpotCone`]) so a
//! spot light is always exactly one of them: the lecture's `(cos α)^e` with a hard cutoff β, or
//! glTF's smooth falloff between an inner and an outer cone. `range` (glTF's) is a window that
//! multiplies the attenuation and reaches zero at the range.

use glam::Vec3;

/// A light source: its RGB intensity `I_L` and where and how it shines.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// A name for messages (glTF's light name, or one given in code).
    pub name: Option<String>,
    /// `I_L`, linear RGB. For glTF lights this is `color × intensity`.
    pub intensity: Vec3,
    /// The kind of light and its placement.
    pub kind: LightKind,
}

/// Where a light is and how its contribution falls off.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Parallel light travelling along `direction` (unit, world space); `L = −direction`, `s = 1`.
    Directional {
        /// The direction the light travels in.
        direction: Vec3,
    },
    /// A point light at `position`; `s = window(r) / (a + b·r + c·r²)`.
    Point {
        /// World-space position Q.
        position: Vec3,
        /// The coefficients (a, b, c).
        attenuation: Attenuation,
        /// glTF's `range`: the distance at which the light's window reaches zero; `None` is unbounded.
        range: Option<f32>,
    },
    /// A spot light at `position` pointing along `direction`.
    Spot {
        /// World-space position Q.
        position: Vec3,
        /// The unit axis S, where the spot points.
        direction: Vec3,
        /// The coefficients (a, b, c).
        attenuation: Attenuation,
        /// glTF's `range`, as for point lights.
        range: Option<f32>,
        /// The angular falloff model.
        cone: SpotCone,
    },
}

/// Distance attenuation `1 / (a + b·r + c·r²)`: constant, linear and quadratic coefficients.
///
/// All three are `>= 0` and not all zero (checked by [`crate::Scene::validate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// Constant coefficient a.
    pub a: f32,
    /// Linear coefficient b.
    pub b: f32,
    /// Quadratic coefficient c.
    pub c: f32,
}

impl Attenuation {
    /// The physical inverse-square law, `(0, 0, 1)`; glTF lights import with it.
    pub const INVERSE_SQUARE: Attenuation = Attenuation { a: 0.0, b: 0.0, c: 1.0 };
    /// No attenuation at all, `(1, 0, 0)`.
    pub const NONE: Attenuation = Attenuation { a: 1.0, b: 0.0, c: 0.0 };

    /// The coefficients `(a, b, c)`.
    pub const fn new(a: f32, b: f32, c: f32) -> Self {
        Attenuation { a, b, c }
    }
}

/// The angular falloff of a spot light. Angles are in radians, measured from the axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpotCone {
    /// The lecture's model: `s = (cos α)^e` where `cos α ≥ cos β`, else 0.
    Lecture {
        /// The cutoff angle β.
        cutoff: f32,
        /// The exponent e (`>= 0`).
        exponent: f32,
    },
    /// glTF's KHR_lights_punctual model: full inside `inner`, zero outside `outer`, and
    /// `t²` between them with `t = (cos α − cos outer) / (cos inner − cos outer)`.
    Smooth {
        /// The inner cone angle (`0 <= inner < outer`).
        inner: f32,
        /// The outer cone angle (`<= π/2`).
        outer: f32,
    },
}

impl SpotCone {
    /// The angle from the axis past which the spot gives no light: the lecture's cutoff, glTF's
    /// outer angle. What its shadow map must cover.
    pub(crate) fn half_angle(&self) -> f32 {
        match *self {
            SpotCone::Lecture { cutoff, .. } => cutoff,
            SpotCone::Smooth { outer, .. } => outer,
        }
    }
}

impl Light {
    /// A white-or-colored directional light travelling along `direction` (normalized here).
    pub fn directional(direction: Vec3, intensity: Vec3) -> Self {
        Light { name: None, intensity, kind: LightKind::Directional { direction: direction.normalize_or_zero() } }
    }

    /// A point light at `position` with the given attenuation and no range.
    pub fn point(position: Vec3, intensity: Vec3, attenuation: Attenuation) -> Self {
        Light { name: None, intensity, kind: LightKind::Point { position, attenuation, range: None } }
    }

    /// A spot light at `position` pointing along `direction` (normalized here), with no range.
    pub fn spot(position: Vec3, direction: Vec3, intensity: Vec3, attenuation: Attenuation, cone: SpotCone) -> Self {
        Light {
            name: None,
            intensity,
            kind: LightKind::Spot {
                position,
                direction: direction.normalize_or_zero(),
                attenuation,
                range: None,
                cone,
            },
        }
    }

    /// Where the light's kind comes in [`shading_order`]: directional 0, point 1, spot 2.
    pub(crate) fn kind_rank(&self) -> u8 {
        match self.kind {
            LightKind::Directional { .. } => 0,
            LightKind::Point { .. } => 1,
            LightKind::Spot { .. } => 2,
        }
    }

    /// The same light with a name.
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }
}

/// The lights as both renderers shade them, made in this one place:
///
/// - in the order both sum them: directional, then point, then spot lights, each kind in scene
///   order. The GPU shades each kind in a loop of its own (a software rasterizer pays for every
///   side of a branch), and the CPU reference adds in the same order so the sums round alike;
/// - with every direction normalized: the public enum lets a light state a direction of any
///   length (validation refuses only zero and non-finite ones), and both renderers must read
///   the same unit vector.
pub fn shading_order(lights: &[Light]) -> Vec<Light> {
    let mut sorted: Vec<Light> = shading_order_indices(lights).into_iter().map(|i| lights[i].clone()).collect();
    for light in &mut sorted {
        if let LightKind::Directional { direction } | LightKind::Spot { direction, .. } = &mut light.kind {
            *direction = direction.normalize();
        }
    }
    sorted
}

/// The index in `lights` of each light of [`shading_order`]`(lights)`, in that order.
pub fn shading_order_indices(lights: &[Light]) -> Vec<usize> {
    let mut indices: Vec<usize> = (0..lights.len()).collect();
    indices.sort_by_key(|&i| lights[i].kind_rank()); // stable: scene order within a kind
    indices
}
