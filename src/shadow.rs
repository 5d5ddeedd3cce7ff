//! Shadows, opt-in: which lights cast them, how their maps are made and read (a view's
//! [`Shadows`]), and each map's projection fitted to what casts — the one rule both renderers
//! build their maps by, so that the reference checks the GPU's shadows as it checks the rest.
//!
//! A light that casts gets a visibility factor V_j in [0, 1] on its term (`docs/shading.md`,
//! "Shadows"). V_j comes from a **shadow map**: the nearest caster's depth, seen from the light,
//! per texel of a square map. A directional light has one orthographic map along its direction,
//! fitted to the casters' bounds; a spot light one perspective map around its axis, covering its
//! cone (or, wider than [`MAX_SPOT_MAP_HALF_ANGLE`], a cube of six 90° maps); a point light a
//! cube of six. The maps are made by each renderer's own rasterizer with its ordinary rules
//! (pixel centers, the top-left rule, reversed depth, `Greater` wins), from every visible
//! triangle whose material is not BLEND (MASK materials with their cutoff), both faces.
//!
//! Reading one: the receiving point P moves towards the light and along its normal by the bias
//! ([`ShadowBias`], in texels of its map at P), is projected into the map (for a cube, into the
//! face its direction from the light points at), and V_j is the share of comparisons "no farther
//! than the stored depth" over a square of `filter × filter` bilinear comparisons one texel apart
//! (percentage-closer filtering; the weights `shading::pcf` states). Emissive and ambient light
//! are never shadowed; points and lines neither cast nor receive.
//!
//! Why fitted to the casters' bounds, not to the view: the maps are then the same for every
//! view, so a renderer keeps them while nothing they see moves (a turntable draws each once), and
//! a receiver outside every caster's reach reads an empty texel: lit.

use glam::{Mat4, Vec3, Vec4};

use crate::scene::{AlphaMode, Bounds, Light, LightKind, Scene, SpotCone, Topology};

/// The default side of a shadow map, in texels (as three.js's `mapSize` in the peers'
/// benchmark).
pub const DEFAULT_MAP_SIZE: u32 = 2048;

/// The largest side of a shadow map a view may ask for.
pub const MAX_MAP_SIZE: u32 = 8192;

/// The largest `filter` (bilinear comparisons per side).
pub const MAX_FILTER: u32 = 8;

/// A spot light whose cone's half-angle is wider than this (radians, 60°) casts through a cube
/// of six maps, as a point light does: one perspective map of so wide a field would spend most
/// of its texels near its edges.
pub const MAX_SPOT_MAP_HALF_ANGLE: f32 = std::f32::consts::FRAC_PI_3;

/// Whether a spot light of `cone` casts through a cube (wider than [`MAX_SPOT_MAP_HALF_ANGLE`])
/// rather than one perspective map: what its plan draws and its pipelines read.
pub fn spot_casts_through_cube(cone: &SpotCone) -> bool {
    cone.half_angle() > MAX_SPOT_MAP_HALF_ANGLE
}

/// Which of a scene's lights cast shadows.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum ShadowLights {
    /// None: the lecture's model, the default.
    #[default]
    None,
    /// Every light.
    All,
    /// The lights of these kinds.
    Kinds {
        /// Directional lights.
        directional: bool,
        /// Point lights.
        point: bool,
        /// Spot lights.
        spot: bool,
    },
    /// The lights at these indices of [`Scene::lights`].
    Indices(Vec<usize>),
}

impl ShadowLights {
    /// Whether `light`, at `index` in the scene's lights, casts.
    pub fn casts(&self, index: usize, light: &Light) -> bool {
        match self {
            ShadowLights::None => false,
            ShadowLights::All => true,
            ShadowLights::Kinds { directional, point, spot } => match light.kind {
                LightKind::Directional { .. } => *directional,
                LightKind::Point { .. } => *point,
                LightKind::Spot { .. } => *spot,
            },
            ShadowLights::Indices(indices) => indices.contains(&index),
        }
    }
}

/// What keeps a lit surface from shadowing itself (acne), in texels of the map at the
/// receiving point: the point moves `constant` texels (their world size there) towards the
/// light and `normal · sin θ` along its normal (θ between the normal and the light) before it is
/// projected; each comparison takes the receiver's depth on its own tangent plane at the
/// compared texel (exact for a flat receiver at any angle), plus `slope` texels of that plane's
/// depth change towards the light (for curved receivers and rasterization). Small, so that a
/// shadow meets its caster and moves little at grazing angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowBias {
    /// Towards the light, in texels.
    pub constant: f32,
    /// Towards the light, in texels of the receiver plane's depth change per texel.
    pub slope: f32,
    /// Along the normal, in texels per unit of sin θ.
    pub normal: f32,
}

/// The largest change of a receiver plane's depth per texel that a comparison takes (in the
/// map's depth, 0 to 1): a plane along the light's direction has no finite one.
pub const MAX_RECEIVER_SLOPE: f32 = 0.01;

impl Default for ShadowBias {
    fn default() -> Self {
        ShadowBias { constant: 0.5, slope: 1.0, normal: 0.5 }
    }
}

/// A view's shadows: which lights cast, and how their maps are made and read.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Shadows {
    /// The lights that cast ([`ShadowLights::None`] by default: no shadows).
    pub lights: ShadowLights,
    /// The side of each map in texels (2048 by default).
    pub map_size: u32,
    /// Percentage-closer filtering over `filter × filter` bilinear comparisons one texel apart,
    /// (`filter` + 1)² texels (3 by default: a soft edge about 4 texels wide).
    pub filter: u32,
    /// The bias ([`ShadowBias::default`]).
    pub bias: ShadowBias,
}

impl Default for Shadows {
    fn default() -> Self {
        Shadows { lights: ShadowLights::None, map_size: DEFAULT_MAP_SIZE, filter: 3, bias: ShadowBias::default() }
    }
}

impl Shadows {
    /// Shadows cast by `lights`, with the default map size, filter and bias.
    pub fn of(lights: ShadowLights) -> Self {
        Shadows { lights, ..Shadows::default() }
    }

    /// Whether any light might cast.
    pub fn any(&self) -> bool {
        self.lights != ShadowLights::None
    }

    /// Checks the options against a scene of `light_count` lights.
    pub fn check(&self, light_count: usize) -> Result<(), ShadowError> {
        if !self.any() {
            return Ok(());
        }
        if !(1..=MAX_MAP_SIZE).contains(&self.map_size) {
            return Err(ShadowError {
                option: "map size",
                problem: format!("{} texels: it must be 1 to {MAX_MAP_SIZE}", self.map_size),
            });
        }
        if !(1..=MAX_FILTER).contains(&self.filter) {
            return Err(ShadowError {
                option: "filter",
                problem: format!("{}: it must be 1 to {MAX_FILTER} comparisons per side", self.filter),
            });
        }
        let ShadowBias { constant, slope, normal } = self.bias;
        for (name, value) in [("constant", constant), ("slope", slope), ("normal", normal)] {
            if !(value.is_finite() && (0.0..=64.0).contains(&value)) {
                return Err(ShadowError {
                    option: "bias",
                    problem: format!("{name} {value}: it must be a number of texels from 0 to 64"),
                });
            }
        }
        if let ShadowLights::Indices(indices) = &self.lights
            && let Some(&i) = indices.iter().find(|&&i| i >= light_count)
        {
            return Err(ShadowError {
                option: "lights",
                problem: format!("light {i}: the scene has {light_count} light(s)"),
            });
        }
        Ok(())
    }
}

/// A shadow option no renderer can take.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("shadows: {option} {problem}")]
pub struct ShadowError {
    /// Which option: "map size", "filter", "bias" or "lights".
    pub option: &'static str,
    /// What is wrong with its value.
    pub problem: String,
}

/// Whether instance `instance` of `scene`, where visible, casts: its mesh is triangles and its
/// material is not BLEND.
fn casts(scene: &Scene, instance: usize) -> bool {
    let mesh = scene.instances.get(instance).and_then(|inst| scene.meshes.get(inst.mesh));
    mesh.is_some_and(|mesh| {
        mesh.topology == Topology::Triangles
            && scene.materials.get(mesh.material).is_some_and(|m| m.alpha_mode != AlphaMode::Blend)
    })
}

/// What the maps are made from of a scene: the bounds of what casts, which every map is fitted
/// to, each caster's own, which say what a cube's faces see ([`Casters::unreached`]), and the
/// flat casters that may be left out of a light's maps (a floor under everything,
/// [`Casters::idle`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Casters {
    /// The bounds of what casts; `None` where nothing does.
    pub bounds: Option<Bounds>,
    /// Each instance that casts, with its world bounds: what a cube's face may see
    /// ([`Casters::unreached`]).
    each: Vec<(usize, Bounds)>,
    /// The flat casters that qualify ([`flat_caster`]).
    flat: Vec<FlatCaster>,
}

/// A caster whose triangles lie in one plane, and where the rest of the scene lies from it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FlatCaster {
    /// Its index in the scene.
    instance: usize,
    /// Its plane `(n, c)`, `n·x + c = 0` for a unit `n`.
    plane: Vec4,
    /// How far from the plane still counts as on it: a hundred-thousandth of its extent.
    tolerance: f32,
    /// The least and the greatest `n·x + c` over the corners of every other visible instance's
    /// world bounds (0 and 0 where there is none).
    others: (f32, f32),
}

/// The most flat casters [`Casters::of`] keeps: a scene of many flat parts draws the rest into
/// its maps as ever.
const MOST_FLAT_CASTERS: usize = 16;

impl Casters {
    /// What the maps of `scene` are made from.
    pub fn of(scene: &Scene) -> Self {
        let visible: Vec<(usize, Bounds)> = scene
            .instances
            .iter()
            .enumerate()
            .filter(|(_, inst)| !inst.is_hidden())
            .filter_map(|(i, inst)| {
                Some((i, scene.meshes.get(inst.mesh)?.bounds()?.transformed(inst.world_from_model)))
            })
            .collect();
        let mut flat = Vec::new();
        for &(instance, bounds) in &visible {
            if flat.len() == MOST_FLAT_CASTERS {
                break;
            }
            let tolerance = 1e-5 * (bounds.max - bounds.min).length();
            let Some(plane) = flat_caster(scene, instance, tolerance) else { continue };
            let n = plane.truncate();
            let others = visible
                .iter()
                .filter(|(i, _)| *i != instance)
                .flat_map(|(_, b)| corners(*b))
                .map(|c| n.dot(c) + plane.w)
                .fold(None, |range: Option<(f32, f32)>, d| {
                    Some(range.map_or((d, d), |(lo, hi)| (lo.min(d), hi.max(d))))
                })
                .unwrap_or((0.0, 0.0));
            flat.push(FlatCaster { instance, plane, tolerance, others });
        }
        let each: Vec<(usize, Bounds)> = visible.into_iter().filter(|(i, _)| casts(scene, *i)).collect();
        let bounds = each.iter().map(|(_, b)| *b).reduce(Bounds::union);
        Casters { bounds, each, flat }
    }

    /// The faces of a cube at `eye` (bit k for face k, [`cube_face`]'s order) that none of the
    /// casters but the `idle` ones reaches: their maps would hold nothing (the cleared far
    /// plane, 0), so they are not drawn and read as 0. A caster reaches a face unless its
    /// bounds lie wholly outside one of the four planes through the eye that bound the face's
    /// 90° view, widened by a thousandth of each corner's distance, so that no triangle a
    /// rasterizer draws onto a face's texels is missed for a rounding.
    pub fn unreached(&self, eye: Vec3, idle: &[usize]) -> u8 {
        let mut reached = 0u8;
        for (_, bounds) in self.each.iter().filter(|(i, _)| !idle.contains(i)) {
            let corners = corners(*bounds);
            for face in 0..6 {
                let mut outside = [true; 4];
                for c in &corners {
                    let v = *c - eye;
                    let d = cube_coordinates(face, v);
                    let m = d.z + 1e-3 * v.length();
                    for (out, side) in outside.iter_mut().zip([m - d.x, m + d.x, m - d.y, m + d.y]) {
                        *out &= side < 0.0;
                    }
                }
                if !outside.contains(&true) {
                    reached |= 1 << face;
                }
            }
            if reached == 0b11_1111 {
                break;
            }
        }
        !reached & 0b11_1111
    }

    /// The instances that draw into none of `light`'s maps: flat casters that can shadow
    /// nothing it lights. A flat caster shadows a point only where the point lies beyond its
    /// plane from the light (its own lit side lies before it, and its other side receives no
    /// light from there: [`flat_caster`]). Where the light is off the plane and every other
    /// instance lies on the light's side of it (or on it), it shadows nothing, and its texels
    /// would only ever pass their comparisons.
    pub fn idle(&self, light: &Light) -> Vec<usize> {
        self.flat
            .iter()
            .filter(|f| {
                let n = f.plane.truncate();
                let side = match light.kind {
                    // The light travels along `direction`, so it arrives from −direction.
                    LightKind::Directional { direction } => -n.dot(direction.normalize()),
                    LightKind::Point { position, .. } | LightKind::Spot { position, .. } => n.dot(position) + f.plane.w,
                };
                let (lo, hi) = f.others;
                (side > f.tolerance && lo >= -f.tolerance) || (side < -f.tolerance && hi <= f.tolerance)
            })
            .map(|f| f.instance)
            .collect()
    }
}

/// The plane of instance `instance` of `scene` where it is a flat caster that [`Casters::idle`]
/// may leave out: triangles, not BLEND, every vertex within `tolerance` of the plane of its
/// first clear triangle; and either one-sided (its far side is never drawn) or shaded by its
/// plane's own normal (no normal texture, every vertex normal along the plane's), so that its
/// far side, turned to a viewer there, faces away from a light before it and receives nothing
/// of it whatever its visibility.
fn flat_caster(scene: &Scene, instance: usize, tolerance: f32) -> Option<Vec4> {
    if !casts(scene, instance) {
        return None;
    }
    let inst = scene.instances.get(instance)?;
    let mesh = scene.meshes.get(inst.mesh)?;
    let material = scene.materials.get(mesh.material)?;
    let world = |i: usize| mesh.positions.get(i).map(|p| inst.world_from_model.transform_point3(*p));
    let corners: Box<dyn Iterator<Item = [usize; 3]>> = if mesh.indices.is_empty() {
        Box::new((0..mesh.positions.len() / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]))
    } else {
        Box::new(mesh.indices.chunks_exact(3).map(|t| [t[0] as usize, t[1] as usize, t[2] as usize]))
    };
    let (n, origin) = corners.take(64).find_map(|[a, b, c]| {
        let (a, b, c) = (world(a)?, world(b)?, world(c)?);
        let n = (b - a).cross(c - a);
        (n.length() > 1e-12).then(|| (n.normalize(), a))
    })?;
    let plane = n.extend(-n.dot(origin));
    let on_plane =
        |p: &Vec3| (plane.truncate().dot(inst.world_from_model.transform_point3(*p)) + plane.w).abs() <= tolerance;
    if !mesh.positions.iter().all(on_plane) {
        return None;
    }
    let normal_matrix = inst.world_from_model.inverse().transpose();
    let along_plane = |v: &Vec3| normal_matrix.transform_vector3(*v).normalize_or_zero().dot(n).abs() >= 0.9999;
    let plain = material.textures.normal.is_none()
        && material.textures.clearcoat_normal.is_none()
        && mesh.normals.iter().all(along_plane);
    (!material.double_sided || plain).then_some(plane)
}

/// One square map of a light: its projection of the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFace {
    /// The map's clip space, as a camera's (wgpu's, with reversed depth: the near plane 1, the
    /// far one 0); x right and y up over the map, whose texel rows run top to bottom.
    pub clip_from_world: Mat4,
    /// Its inverse (a receiver's plane into the map's clip space: `shading::receiver_slope`).
    pub world_from_clip: Mat4,
    /// For an orthographic face, the world size of one texel; for a perspective one, its size
    /// at distance 1 along the face's axis (it grows with the distance).
    pub texel: f32,
    /// Whether the face is a perspective one.
    pub perspective: bool,
    /// The face's axis: where it looks (a perspective face's distance is measured along it).
    pub axis: Vec3,
}

impl ShadowFace {
    /// The world size of one texel of this face at `p` (`eye` the light's position).
    pub fn texel_at(&self, p: Vec3, eye: Vec3) -> f32 {
        if self.perspective { self.texel * (p - eye).dot(self.axis).max(0.0) } else { self.texel }
    }
}

/// One light's maps: one face (an orthographic or a perspective map) or six (a cube, indexed
/// by [`cube_face`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LightShadow {
    /// The faces.
    pub faces: Vec<ShadowFace>,
    /// The instances (by their index in the scene) that draw into none of the faces
    /// ([`Casters::idle`]).
    pub idle: Vec<usize>,
    /// Where the light is (a point or spot light's position; unused for a directional one).
    pub eye: Vec3,
    /// A cube's projection, the same on its six faces; `None` for one face.
    pub cube: Option<CubeDepth>,
    /// A cube's faces that no caster reaches (bit k for face k, [`Casters::unreached`]): they
    /// have no map and read as the far plane, 0, everywhere. 0 for one face.
    pub unreached: u8,
}

impl LightShadow {
    /// The faces that have a map, with their index among the light's faces.
    pub fn drawn(&self) -> impl Iterator<Item = (usize, &ShadowFace)> {
        self.faces.iter().enumerate().filter(|(k, _)| self.unreached & (1 << k) == 0)
    }
}

/// The depth of a cube's faces, which are 90° (x and y are `d·r / m` and `d·u / m` at distance
/// `m` along a face's axis, [`cube_coordinates`]): reversed, from the near distance (1) to the
/// far one (0), as the faces' matrices have it,
///
/// ```text
/// ndc.z = (b − a·m) / m,   a = near / (far − near),   b = near·far / (far − near)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubeDepth {
    /// near / (far − near).
    pub a: f32,
    /// near · far / (far − near).
    pub b: f32,
}

impl CubeDepth {
    /// The depth of distances `near` to `far`.
    fn new(near: f32, far: f32) -> Self {
        CubeDepth { a: near / (far - near), b: near * far / (far - near) }
    }
}

/// The face of a cube that direction `d` (from the light to the point) looks through:
/// +X, −X, +Y, −Y, +Z, −Z as 0 to 5, by the largest component (ties to x, then y).
pub fn cube_face(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        usize::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + usize::from(d.y < 0.0)
    } else {
        4 + usize::from(d.z < 0.0)
    }
}

/// The coordinates of `v` along cube face `face`'s right, up and axis, `(v·r, v·u, v·a)`: the
/// face's view (its camera looks along a, −Z), whose axes are signed unit vectors, so each is a
/// component of `v`, signed. The shader finds a point on a cube's face by them rather than by the
/// face's matrices, which are these and [`CubeDepth`].
pub fn cube_coordinates(face: usize, v: Vec3) -> Vec3 {
    let s = if face & 1 == 1 { -1.0 } else { 1.0 };
    match face {
        0 | 1 => Vec3::new(s * v.z, v.y, s * v.x),
        2 | 3 => Vec3::new(s * v.x, v.z, s * v.y),
        _ => Vec3::new(-s * v.x, v.y, s * v.z),
    }
}

/// The axes of a cube's faces, in [`cube_face`]'s order.
const CUBE_AXES: [Vec3; 6] = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];

/// The maps of each light of `lights` (in the renderer's order) that casts, `casts[i]`, fitted
/// to `casters`' bounds (the idle casters' among them), for maps of `shadows.map_size` texels. `None` for a
/// light that does not cast, or that nothing can shadow (nothing casts, every caster is
/// behind a spot light, or no caster reaches any face of a cube).
pub fn plan(lights: &[Light], casts: &[bool], casters: &Casters, shadows: &Shadows) -> Vec<Option<LightShadow>> {
    let size = shadows.map_size as f32;
    // Empty texels around the casters, so that the filter's footprint of a receiver at their
    // edge never reaches beyond the map.
    let margin = (shadows.filter + 2) as f32;
    lights
        .iter()
        .zip(casts)
        .map(|(light, &casts)| {
            let bounds = casters.bounds.filter(|_| casts)?;
            match light.kind {
                LightKind::Directional { direction } => Some(LightShadow {
                    faces: vec![orthographic_face(direction.normalize(), bounds, size, margin)],
                    idle: casters.idle(light),
                    eye: Vec3::ZERO,
                    cube: None,
                    unreached: 0,
                }),
                LightKind::Point { position, .. } => cube(position, casters, bounds, size, casters.idle(light)),
                LightKind::Spot { position, direction, cone, .. } => {
                    if spot_casts_through_cube(&cone) {
                        return cube(position, casters, bounds, size, casters.idle(light));
                    }
                    let face = spot_face(position, direction.normalize(), cone.half_angle(), bounds, size, margin)?;
                    Some(LightShadow {
                        faces: vec![face],
                        idle: casters.idle(light),
                        eye: position,
                        cube: None,
                        unreached: 0,
                    })
                }
            }
        })
        .collect()
}

/// The eight corners of `b`.
fn corners(b: Bounds) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        let pick = |bit: usize, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
        Vec3::new(pick(1, b.min.x, b.max.x), pick(2, b.min.y, b.max.y), pick(4, b.min.z, b.max.z))
    })
}

/// The view from `eye` looking along unit `axis` (its −Z), with +Y as its up, or +Z for an
/// axis close to ±Y: a camera's `view_from_world`, the inverse of [right | up | −axis | eye].
fn view_along(eye: Vec3, axis: Vec3) -> Mat4 {
    let up = if axis.y.abs() < 0.99 { Vec3::Y } else { Vec3::Z };
    let right = axis.cross(up).normalize();
    let up = right.cross(axis);
    Mat4::from_cols(
        Vec4::new(right.x, up.x, -axis.x, 0.0),
        Vec4::new(right.y, up.y, -axis.y, 0.0),
        Vec4::new(right.z, up.z, -axis.z, 0.0),
        Vec4::new(-right.dot(eye), -up.dot(eye), axis.dot(eye), 1.0),
    )
}

/// The near and far distances of `corners` along `axis` from `eye` (`None` where every corner
/// is behind `eye`): the far one a hair beyond the farthest, the near one short of the
/// nearest but at least a thousandth of the far one (a map's depth precision).
fn depth_range(eye: Vec3, axis: Vec3, corners: &[Vec3]) -> Option<(f32, f32)> {
    let (mut near, mut far) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in corners {
        let z = (*c - eye).dot(axis);
        near = near.min(z);
        far = far.max(z);
    }
    if far <= 0.0 {
        return None;
    }
    let pad = 1e-3 * far.max(1e-3);
    Some(((near - pad).max(far * 1e-3), far + pad))
}

/// A directional light's map along unit `d`: an orthographic projection whose square holds the
/// casters' bounds as the light sees them, with `margin` empty texels on each side.
fn orthographic_face(d: Vec3, casters: Bounds, size: f32, margin: f32) -> ShadowFace {
    let center = casters.center();
    let view_from_world = view_along(center, d);
    let seen: Vec<Vec3> = corners(casters).iter().map(|c| view_from_world.transform_point3(*c)).collect();
    let (min, max) = seen
        .iter()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    // Square texels: the larger side, widened by the margin; at least a thousandth of a unit.
    let span = (max.x - min.x).max(max.y - min.y).max(1e-3);
    let half = 0.5 * span * size / (size - 2.0 * margin).max(1.0);
    let (cx, cy) = (0.5 * (min.x + max.x), 0.5 * (min.y + max.y));
    // Distances along d: −z of the view. A flat receiver alone still gets a slab of depth.
    let pad = 1e-3 * span.max(max.z - min.z);
    let (near, far) = (-max.z - pad, -min.z + pad);
    // x, y to [−1, 1] about the square's center; z from the near plane (1) to the far one (0).
    let clip_from_view = Mat4::from_cols(
        Vec4::new(1.0 / half, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0 / half, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0 / (far - near), 0.0),
        Vec4::new(-cx / half, -cy / half, far / (far - near), 1.0),
    );
    face(clip_from_view * view_from_world, 2.0 * half / size, false, d)
}

/// A face of projection `clip_from_world`, its inverse with it.
fn face(clip_from_world: Mat4, texel: f32, perspective: bool, axis: Vec3) -> ShadowFace {
    ShadowFace { clip_from_world, world_from_clip: clip_from_world.inverse(), texel, perspective, axis }
}

/// A perspective map from `eye` along unit `axis`, of half-angle `half` (widened by `margin`
/// texels), with reversed depth from the casters' nearest to their farthest distance.
fn perspective_face(eye: Vec3, axis: Vec3, half: f32, near: f32, far: f32, size: f32, margin: f32) -> ShadowFace {
    let view_from_world = view_along(eye, axis);
    let t = half.tan() * size / (size - 2.0 * margin).max(1.0);
    // clip.w = −z_view, the distance along the axis; ndc.z = n (f − z) / (z (f − n)).
    let clip_from_view = Mat4::from_cols(
        Vec4::new(1.0 / t, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0 / t, 0.0, 0.0),
        Vec4::new(0.0, 0.0, near / (far - near), -1.0),
        Vec4::new(0.0, 0.0, near * far / (far - near), 0.0),
    );
    face(clip_from_view * view_from_world, 2.0 * t / size, true, axis)
}

/// A spot light's map: its cone, as far as the casters in front of it reach.
fn spot_face(eye: Vec3, axis: Vec3, half: f32, casters: Bounds, size: f32, margin: f32) -> Option<ShadowFace> {
    let (near, far) = depth_range(eye, axis, &corners(casters))?;
    Some(perspective_face(eye, axis, half, near, far, size, margin))
}

/// A cube of six 90° maps about `eye`, reaching from the casters' nearest point to their
/// farthest corner (the same range on every face, so a point's depth is comparable on any).
fn cube(eye: Vec3, casters: &Casters, bounds: Bounds, size: f32, idle: Vec<usize>) -> Option<LightShadow> {
    let far_corner = corners(bounds).iter().map(|c| (*c - eye).length()).fold(0.0, f32::max);
    if far_corner <= 0.0 {
        return None;
    }
    let far = far_corner * (1.0 + 1e-3);
    let nearest = (eye.clamp(bounds.min, bounds.max) - eye).length();
    let near = nearest.max(far * 1e-3);
    // A cube's faces meet at their edges: no margin (the filter clamps at a face's edge). The
    // tangent of the half-angle is 1 exactly in f32, as cube_coordinates' projection takes it.
    let quarter = std::f32::consts::FRAC_PI_4;
    let faces = CUBE_AXES.iter().map(|&axis| perspective_face(eye, axis, quarter, near, far, size, 0.0)).collect();
    // No caster reaches any face: nothing is shadowed, no map (V = 1).
    let unreached = Some(casters.unreached(eye, &idle)).filter(|&u| u != 0b11_1111)?;
    Some(LightShadow { faces, idle, eye, cube: Some(CubeDepth::new(near, far)), unreached })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Attenuation, Material, shapes};

    /// A floor (a 4 m square at y = `floor_y`, turned to face up) and a unit sphere at the
    /// origin, or a cube of half 0.5 at `below` where given.
    fn floor_scene(floor_y: f32, below: Option<Vec3>) -> Scene {
        let mut scene = Scene::new();
        let material = scene.add_material(Material::default());
        let floor = scene.add_mesh(shapes::quad(2.0, 0.0, material));
        let turned =
            Mat4::from_translation(Vec3::new(0.0, floor_y, 0.0)) * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        scene.add_instance(floor, turned);
        let sphere = scene.add_mesh(shapes::uv_sphere(1.0, 16, 8, material));
        scene.add_instance(sphere, Mat4::IDENTITY);
        if let Some(at) = below {
            let cube = scene.add_mesh(shapes::cuboid(at, Vec3::splat(0.5), material));
            scene.add_instance(cube, Mat4::IDENTITY);
        }
        scene
    }

    #[test]
    fn a_floor_under_everything_casts_into_no_map_of_a_light_above_it() {
        let point = |y: f32| Light::point(Vec3::new(0.5, y, 0.3), Vec3::ONE, Attenuation::new(1.0, 0.0, 0.0));
        let casters = Casters::of(&floor_scene(-1.0, None));
        assert!((casters.bounds.unwrap().min.y + 1.0).abs() < 1e-6);
        // From above: the floor (instance 0) shadows nothing; the sphere stays.
        assert_eq!(casters.idle(&point(3.0)), [0]);
        assert_eq!(casters.idle(&Light::directional(Vec3::new(0.3, -1.0, 0.2), Vec3::ONE)), [0]);
        // From below, or in its plane, it shadows (or may): kept.
        assert!(casters.idle(&point(-3.0)).is_empty());
        assert!(casters.idle(&point(-1.0)).is_empty());
        assert!(casters.idle(&Light::directional(Vec3::new(0.3, 1.0, 0.2), Vec3::ONE)).is_empty());
        assert!(casters.idle(&Light::directional(Vec3::X, Vec3::ONE)).is_empty());
        // A cube reaching below the floor can be shadowed by it.
        let casters = Casters::of(&floor_scene(-1.0, Some(Vec3::new(1.5, -1.2, 0.0))));
        assert!(casters.idle(&point(3.0)).is_empty());
        // One resting on it cannot.
        let casters = Casters::of(&floor_scene(-1.0, Some(Vec3::new(1.5, -0.5, 0.0))));
        assert_eq!(casters.idle(&point(3.0)), [0]);
        // The sphere is not flat, so it is never idle, whatever the light.
        let casters = Casters::of(&floor_scene(-5.0, None));
        assert_eq!(casters.flat.len(), 1);
        assert_eq!(casters.flat[0].instance, 0);
    }

    #[test]
    fn a_cube_draws_only_the_faces_a_caster_reaches() {
        let scene = floor_scene(-1.0, None);
        let casters = Casters::of(&scene);
        // Above the sphere and the floor: only −Y (face 3) sees either.
        let above = Vec3::new(0.5, 3.0, 0.3);
        assert_eq!(casters.unreached(above, &[]), 0b11_0111);
        assert_eq!(casters.unreached(above, &[0]), 0b11_0111);
        // Beside the sphere, level with it, the floor idle: −X alone; with the floor, −Y too.
        let beside = Vec3::new(3.0, 0.0, 0.0);
        assert_eq!(casters.unreached(beside, &[0]), 0b11_1101);
        assert_eq!(casters.unreached(beside, &[0, 1]), 0b11_1111, "no caster at all");
        assert_eq!(casters.unreached(beside, &[]) & 0b1010, 0);
        // Inside a caster's bounds: every face.
        assert_eq!(casters.unreached(Vec3::new(0.1, 0.2, 0.0), &[0]), 0);
        // Every vertex of every caster falls on a face that is drawn, wherever the light.
        for k in 0..200 {
            let t = k as f32;
            let eye = Vec3::new(3.0 * (0.37 * t).sin(), 2.5 * (0.23 * t).cos(), 3.0 * (0.71 * t).sin());
            let unreached = casters.unreached(eye, &[]);
            for inst in &scene.instances {
                for p in &scene.meshes[inst.mesh].positions {
                    let face = cube_face(inst.world_from_model.transform_point3(*p) - eye);
                    assert_eq!(unreached & (1 << face), 0, "eye {eye}, vertex {p}");
                }
            }
        }
    }

    #[test]
    fn a_tilted_plane_is_flat_and_a_bent_one_is_not() {
        let mut scene = Scene::new();
        let material = scene.add_material(Material::default());
        let tilt = Mat4::from_rotation_z(0.4) * Mat4::from_rotation_x(0.9);
        let quad = scene.add_mesh(shapes::quad(1.0, 0.0, material));
        scene.add_instance(quad, tilt);
        let plane = flat_caster(&scene, 0, 1e-5).unwrap();
        let n = tilt.transform_vector3(Vec3::Z);
        assert!(plane.truncate().dot(n).abs() > 0.99999, "{plane}");
        scene.meshes[quad].positions[0].z += 0.01;
        assert_eq!(flat_caster(&scene, 0, 1e-5), None);
    }

    #[test]
    fn a_two_sided_flat_caster_qualifies_only_shaded_by_its_own_normal() {
        let mut scene = Scene::new();
        let two_sided = scene.add_material(Material { double_sided: true, ..Material::default() });
        let quad = scene.add_mesh(shapes::quad(1.0, 0.0, two_sided));
        scene.add_instance(quad, Mat4::IDENTITY);
        assert!(flat_caster(&scene, 0, 1e-5).is_some(), "normals along its plane");
        // A bent vertex normal could turn its far side to a light before it: kept in the maps.
        scene.meshes[quad].normals[0] = Vec3::new(0.3, 0.0, 1.0).normalize();
        assert_eq!(flat_caster(&scene, 0, 1e-5), None);
        // One-sided, its far side is never drawn.
        scene.materials[two_sided].double_sided = false;
        assert!(flat_caster(&scene, 0, 1e-5).is_some());
    }

    #[test]
    fn a_cube_face_projects_by_its_coordinates_as_by_its_matrix() {
        let eye = Vec3::new(0.3, 2.0, -0.7);
        let casters = Bounds { min: Vec3::splat(-1.5), max: Vec3::splat(1.5) };
        let shadows = Shadows::default();
        let each = Casters { bounds: Some(casters), each: vec![(0, casters)], flat: Vec::new() };
        let cube = cube(eye, &each, casters, shadows.map_size as f32, Vec::new()).unwrap();
        assert_eq!(cube.unreached, 0, "the eye is inside the bounds");
        let depth = cube.cube.unwrap();
        assert_eq!(std::f32::consts::FRAC_PI_4.tan(), 1.0, "the faces' tangent");
        for (face, map) in cube.faces.iter().enumerate() {
            // The axes are the view's rows.
            let view = view_along(eye, CUBE_AXES[face]);
            let v = Vec3::new(0.25, -0.5, 2.0);
            assert_eq!(
                cube_coordinates(face, v),
                (view.transform_vector3(v) * Vec3::new(1.0, 1.0, -1.0)),
                "face {face}"
            );
            // A point through the face: its NDC by the matrix and by the coordinates.
            let d = 1.2 * CUBE_AXES[face] + 0.4 * view.row(0).truncate() - 0.3 * view.row(1).truncate();
            let clip = map.clip_from_world * (eye + d).extend(1.0);
            let c = cube_coordinates(face, d);
            let ndc = Vec3::new(c.x / c.z, c.y / c.z, (depth.b - depth.a * c.z) / c.z);
            assert!((clip.truncate() / clip.w - ndc).abs().max_element() < 1e-6, "face {face}: {clip} {ndc}");
            assert_eq!(cube_face(d), face);
        }
    }

    #[test]
    fn a_cube_face_is_the_largest_component_with_ties_to_x_then_y() {
        assert_eq!(cube_face(Vec3::new(2.0, 1.0, -1.0)), 0);
        assert_eq!(cube_face(Vec3::new(-2.0, 1.0, -1.0)), 1);
        assert_eq!(cube_face(Vec3::new(0.1, 3.0, -1.0)), 2);
        assert_eq!(cube_face(Vec3::new(0.1, -3.0, -1.0)), 3);
        assert_eq!(cube_face(Vec3::new(0.1, 0.2, 1.0)), 4);
        assert_eq!(cube_face(Vec3::new(0.1, 0.2, -1.0)), 5);
        assert_eq!(cube_face(Vec3::new(1.0, 1.0, 1.0)), 0);
        assert_eq!(cube_face(Vec3::new(0.0, -1.0, 1.0)), 3);
    }
}
