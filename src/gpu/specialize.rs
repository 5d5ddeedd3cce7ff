//! What each pipeline's shader is specialized for: the values of the WGSL's override constants.
//!
//! llvmpipe runs both sides of every branch and unrolls only loops of a known count, so a
//! shader that asks a uniform "is there a normal texture?", "which tone map?" or "how many
//! lights?" pays for every answer on every pixel. A pipeline is built instead for one
//! [`Specialization`]: its scene's lights ([`LightKey`], counts in [`bucket`]s), its draw's
//! material ([`MaterialKey`]) and its view ([`ViewKey`]). Each key holds only what changes the
//! code, the structure of the draw, never the values the code reads (those stay in buffers), so
//! scenes, materials and views that look alike share pipelines: the generic tier (`tier.rs`). A
//! specialization removes only code whose result it knows: the equation, and every pixel, are
//! as before.
//!
//! A scene's baked tier also has values as immediates of its code ([`baked_block`]): llvmpipe
//! reads every uniform lane by lane with a bounds check, so a pipeline that has the scene's
//! lights, its ambient light and a plain draw's coefficients in its code runs without those
//! loads (1.2 to 1.4 times faster a frame: `halfway-bench`, section "tiers"). Their text is the
//! baked room of the WGSL (`shaders/baked.wgsl`, the room `shader.rs` joins last), in a module of
//! the scene's own. The lights and the ambient
//! light are baked while they are as uploaded (a scene whose lights change per view, through
//! `set_lights`, reads them from the buffer instead of compiling a pipeline per view), and only
//! up to a number of lights and materials ([`MAX_BAKED_LIGHTS`], [`MAX_BAKED_MATERIALS`]).
//! Each baked light and material is a WGSL constructor written from its struct's description
//! (`fields.rs`), so its values follow the WGSL struct's members by name; the tests hold one
//! block to its text (`snapshots/baked_block.wgsl`), and `GpuOptions::dump_wgsl` writes every
//! module out to be read.
//!
//! **A baked frame is the generic frame, byte for byte.** A value the driver's compiler sees as
//! a constant it folds and reassociates (measured on llvmpipe: a spot light's constant
//! intensity moved up its chain of products, `pow` of a constant exponent turned into
//! multiplies): other roundings, 1 level apart on a few pixels, so a frame's bytes depended on
//! when the background bake finished. So every baked float reaches the code through the WGSL's
//! `opaque` (its bits xor a uniform zero word the compiler cannot know), and the baked code adds
//! the lights in the generic loops' order: the arithmetic is the generic pipeline's, only the
//! loads go. A whole n_s ([`whole_n_s`]) is raised by squaring in both tiers, the generic one
//! reading its bits and the baked one knowing them: the same multiplies, fewer of them where
//! the bits are known (the baked power used to be squaring against the generic tier's `pow`,
//! which rounds otherwise). `tests/verify.rs` holds the tiers equal over the
//! verification matrix and every Khronos sample.
//!
//! KHR_materials_clearcoat's lobe is a sum over the lights of its own, with its own normal, so
//! a draw of a clearcoated material with baked lights also has its lobe baked: the baked room's
//! `baked_clearcoat_sum`, a sum only for such draws (the `CLEARCOAT` switch of [`MaterialKey`]
//! chooses the code).

use std::num::NonZeroU32;

use crate::render::View;
use crate::scene::{Attenuation, Light, LightKind, Material, Mesh, SpotCone};

use bytemuck::Zeroable;

use super::fields::{opaque_constructor, vec3_literal};
use super::overrides::{Cones, MaterialKind, Output, SpotMaps, Textures, tonemap_constant};
use super::uniforms::{LightRaw, PlainMaterialRaw, specular_constant};
use crate::render::Tonemap;
use crate::scene::SpecularModel;

/// The most lights a pipeline bakes in; a scene with more reads them from the buffer. Baked
/// lights cost compile time once (measured on lavapipe, 2 k triangles at 1024²: first frame
/// 44 ms at 8 lights, 124 ms at 16, 550 ms at 64, against 28, 76 and 99 ms read from the
/// buffer) and save it on every frame (9.2, 11.6 and 34 ms against 14, 29 and 90 ms).
pub const MAX_BAKED_LIGHTS: usize = 64;

/// `n_s` where it is a whole number in [1, 1024] (roughness 0.5's 30, the presets' and most
/// hand-written ones): the exponents whose power the shader takes by squaring, `whole_power`.
/// x^n_s by squaring is fewer operations than `pow` (exp2(n_s log2 x) on llvmpipe) for the
/// generic pipeline, which reads n's bits from the draw's record, and far fewer for a baked
/// one, which knows them: 4 squarings and 3 multiplies for 30. Both do the same multiplies in
/// the same order (a bit that is clear multiplies by 1, exactly), so their bytes agree.
pub fn whole_n_s(n_s: f32) -> Option<u32> {
    (n_s.fract() == 0.0 && (1.0..=1024.0).contains(&n_s)).then_some(n_s as u32)
}

/// The most distinct plain materials a scene bakes in (a pipeline each); past that they are
/// read from the draw's record.
pub const MAX_BAKED_MATERIALS: usize = 16;

/// A scene's lights as a baked block holds them.
#[derive(Clone, Copy, Debug)]
pub struct BakedLights<'a> {
    /// In shading order, unpadded.
    pub lights: &'a [LightRaw],
    /// How many of each kind (directional, point, spot) there are.
    pub counts: [u32; 3],
    /// How many of each kind the light buffer holds, its padding included ([`bucket`]): where
    /// the generic loops find light `i`, and so its shadow record.
    pub buffer: [u32; 3],
}

impl BakedLights<'_> {
    /// The WGSL lines of baked light `i` in a sum: the light as the code sees it, its sample,
    /// then `term`'s line for it (`light_term` or `clearcoat_term`, whose first arguments are
    /// `arguments`), with its visibility as the generic loop takes it: by its place in the light
    /// buffer, and its kind's maps (a spot's, the scene's `SPOT_MAPS`).
    fn term(&self, i: usize, term: &str, arguments: &str) -> String {
        let [directional, point, _] = self.counts.map(|c| c as usize);
        let [buffer_directional, buffer_point, _] = self.buffer.map(|c| c as usize);
        let (sample, j, maps) = if i < directional {
            (format!("directional_sample(light_{i})"), i, "MAPS_ONE_FACE")
        } else if i < directional + point {
            (format!("point_sample(light_{i}, p)"), buffer_directional + i - directional, "MAPS_CUBE")
        } else {
            let j = buffer_directional + buffer_point + i - directional - point;
            (format!("spot_sample(light_{i}, p)"), j, "SPOT_MAPS")
        };
        format!(
            "    let light_{i} = baked_light_{i}();\n    let sample_{i} = {sample};\n    \
             sum += {term}({arguments}, light_{i}.intensity, shadowed_where_lit({j}u, {maps}, sample_{i}, n, p, n_g));\n"
        )
    }
}

/// The opening of the baked room, `shaders/baked.wgsl`: every block [`baked_block`] writes
/// begins with it, as the room does.
const BAKED_HEADER: &str = "\
// Values a pipeline may bake in (src/gpu/specialize.rs writes this room for each one; this
// is its text for nothing baked). llvmpipe reads every uniform lane by lane, with a bounds
// check each; a value written here is an immediate of the code instead. The scene's lights and
// ambient light are baked while they stay as uploaded, a plain draw's material always. Each
// float passes through `opaque`, so the arithmetic is the generic pipeline's, to the bit.
";

/// The text of the WGSL's baked room (`shaders/baked.wgsl`, which [`super::shader::baked_source`]
/// replaces with it): `lights` (in shading order) and `ambient` where the scene's are baked,
/// `material` where the draw's is, and, where the draw is `clearcoat`ed and lights are baked,
/// its clearcoat lobe's sum ([`baked_clearcoat_sum`]). For nothing baked, the room's own text.
///
/// Every float of it reaches the code through `opaque` ([`opaque_constructor`]): the compiler
/// may not fold or reassociate what it computes with them, so a baked pipeline does the
/// generic one's arithmetic, in the generic one's order (the lights added to the emissive and
/// ambient terms one by one, as `shade`'s loops add them), and its frames are the generic
/// tier's to the bit. What it saves is the loads.
pub fn baked_block(
    lights: Option<BakedLights>,
    ambient: Option<[f32; 3]>,
    material: Option<&PlainMaterialRaw>,
    clearcoat: bool,
) -> String {
    const SIGNATURE: &str = "fn baked_light_sum(color: vec3<f32>, c: Coefficients, model: u32, n: vec3<f32>, n_g: vec3<f32>, v: vec3<f32>, p: vec3<f32>) -> vec3<f32> {\n";
    let mut block = String::from(BAKED_HEADER);
    match lights {
        Some(baked) if !baked.lights.is_empty() => {
            // One function and one line of the sum per light, in shading order: straight-line
            // code. (A constant array indexed in the light loops compiles 20 times slower on
            // llvmpipe from 6 lights on, where the loops stop being unrolled.)
            block += "const BAKED_LIGHTS: bool = true;\n";
            for (i, l) in baked.lights.iter().enumerate() {
                block += &format!("fn baked_light_{i}() -> Light {{\n    return {};\n}}\n", opaque_constructor(l));
            }
            block += SIGNATURE;
            block += "    var sum = color;\n";
            for i in 0..baked.lights.len() {
                block += &baked.term(i, "light_term", "c, model, n, v");
            }
            block += "    return sum;\n}\n";
        }
        _ => {
            block += "const BAKED_LIGHTS: bool = false;\n";
            block += SIGNATURE;
            block += "    return color;\n}\n";
        }
    }
    block += &format!(
        "const BAKED_AMBIENT: bool = {};\nfn baked_ambient() -> vec3<f32> {{\n    return opaque3({});\n}}\n",
        ambient.is_some(),
        vec3_literal(ambient.unwrap_or_default())
    );
    block += &format!(
        "const BAKED_MATERIAL: bool = {};\nfn baked_material() -> PlainMaterial {{\n    return {};\n}}\n",
        material.is_some(),
        opaque_constructor(&material.copied().unwrap_or_else(PlainMaterialRaw::zeroed))
    );
    // Not through `opaque`: n_s's bits choose which multiplies `whole_power` does.
    let n = material.and_then(|m| whole_n_s(m.n_s)).unwrap_or(0);
    block += &format!("const BAKED_WHOLE_N_S: u32 = {n}u;\n");
    block += &baked_clearcoat_sum(lights.filter(|l| clearcoat && !l.lights.is_empty()));
    block
}

/// The part of the baked room for a draw of a clearcoated material in a scene whose `lights`
/// (in shading order, by kind as [`baked_block`]'s) are baked: the clearcoat lobe's sum as one
/// line per light, as `baked_light_sum` is the base layer's; for `None`, no sum (the generic
/// `clearcoat_sum` loops).
fn baked_clearcoat_sum(lights: Option<BakedLights>) -> String {
    const SIGNATURE: &str = "fn baked_clearcoat_sum(cc: ClearcoatCoefficients, n: vec3<f32>, n_g: vec3<f32>, v: vec3<f32>, p: vec3<f32>) -> vec3<f32> {\n";
    let mut block = String::from(
        "// A clearcoated draw's lobe with the scene's lights baked (specialize.rs, baked_clearcoat_sum).\n",
    );
    let Some(baked) = lights else {
        return block + "const BAKED_CLEARCOAT: bool = false;\n" + SIGNATURE + "    return vec3<f32>(0.0);\n}\n";
    };
    block += "const BAKED_CLEARCOAT: bool = true;\n";
    block += SIGNATURE;
    block += "    var sum = vec3<f32>(0.0);\n";
    for i in 0..baked.lights.len() {
        block += &baked.term(i, "clearcoat_term", "cc, n, v");
    }
    block += "    return sum;\n}\n";
    block
}

/// How many lights of one kind a pipeline's loop shades, for `n` in the scene: `n` up to 2,
/// then the next power of two, the light buffer padding the rest with lights of no intensity
/// (each adds an exact zero), so that scenes of 3 and 4 point lights share their pipelines.
pub fn bucket(n: u32) -> u32 {
    if n <= 2 { n } else { n.next_power_of_two() }
}

/// What the shader needs to know of a scene's lights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LightKey {
    /// How many directional, point and spot lights the loops shade (in the light buffer in that
    /// order): the scene's, in [`bucket`]s where they fit the buffer.
    pub counts: [u32; 3],
    /// Some point or spot light has a range.
    pub ranged: bool,
    /// Some point or spot light's attenuation is not glTF's (0, 0, 1).
    pub general_attenuation: bool,
    /// The spot lights' cones.
    pub cones: Cones,
    /// The spot lights' maps, where they cast: so that a pipeline builds only the lookup its
    /// spots' maps need ([`SpotMaps`]).
    pub spot_maps: SpotMaps,
}

impl LightKey {
    /// The key of `lights` (in any order).
    pub fn of(lights: &[Light]) -> Self {
        let mut key = LightKey::default();
        let (mut lecture, mut smooth) = (false, false);
        let (mut one_face, mut cube) = (false, false);
        let falloff = |key: &mut LightKey, attenuation: &Attenuation, range: &Option<f32>| {
            key.ranged |= range.is_some();
            key.general_attenuation |= *attenuation != Attenuation::INVERSE_SQUARE;
        };
        for light in lights {
            key.counts[light.kind_rank() as usize] += 1;
            match &light.kind {
                LightKind::Directional { .. } => {}
                LightKind::Point { attenuation, range, .. } => falloff(&mut key, attenuation, range),
                LightKind::Spot { attenuation, range, cone, .. } => {
                    falloff(&mut key, attenuation, range);
                    match cone {
                        SpotCone::Lecture { .. } => lecture = true,
                        SpotCone::Smooth { .. } => smooth = true,
                    }
                    if crate::shadow::spot_casts_through_cube(cone) {
                        cube = true;
                    } else {
                        one_face = true;
                    }
                }
            }
        }
        key.cones = Cones::of(lecture, smooth);
        key.spot_maps = SpotMaps::of(one_face, cube);
        key
    }

    /// This key for a pass of `view`: without shadows no map is read, so the spots' maps are
    /// left at their default (a cone crossing 60° then builds no pipeline of the same code).
    pub fn for_view(self, view: &ViewKey) -> Self {
        let spot_maps = if view.shadow_filter.is_some() { self.spot_maps } else { SpotMaps::default() };
        LightKey { spot_maps, ..self }
    }
}

/// What the shader needs to know of a draw's material (and its mesh).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialKey {
    /// The textures it has.
    pub textures: Textures,
    /// Where its coefficients come from.
    pub kind: MaterialKind,
    /// Its specular term.
    pub specular: SpecularModel,
    /// The mesh has COLOR_0.
    pub vertex_color: bool,
    /// The material has KHR_materials_clearcoat's lobe (and is lit).
    pub clearcoat: bool,
    /// The draw's n_s is one whole number in [1, 1024] (a plain draw's, [`whole_n_s`]): its
    /// power is taken by squaring (the WGSL's `whole_power`), not by `pow`.
    pub whole_n_s: bool,
}

impl MaterialKey {
    /// The key of a draw of `mesh` with `material`, on the full path.
    pub fn of(material: &Material, mesh: &Mesh) -> Self {
        let t = &material.textures;
        let has = [
            t.base_color.is_some(),
            t.metallic_roughness.is_some(),
            t.emissive.is_some(),
            t.normal.is_some(),
            t.occlusion.is_some(),
            t.clearcoat.is_some(),
            t.clearcoat_roughness.is_some(),
            t.clearcoat_normal.is_some(),
            t.specular.is_some(),
            t.specular_color.is_some(),
        ];
        let textures = (Textures::ALL.iter().zip(has))
            .filter(|(_, has)| *has)
            .fold(Textures::NONE, |set, ((bit, _), _)| set.with(*bit));
        let kind = if material.unlit {
            MaterialKind::Unlit
        } else if material.metallic_roughness.is_some() {
            MaterialKind::Converted
        } else if material.specular_glossiness.is_some() {
            MaterialKind::SpecularGlossiness
        } else {
            MaterialKind::Constant
        };
        MaterialKey {
            textures,
            kind,
            specular: material.model,
            vertex_color: !mesh.colors.is_empty(),
            clearcoat: material.clearcoat.is_some() && !material.unlit,
            whole_n_s: false,
        }
    }

    /// Whether a draw with this key is plain: no textures, no vertex colors and no clearcoat,
    /// so the material's coefficients are the same everywhere (they are worked out on upload),
    /// and the draw needs only positions and normals.
    pub fn is_plain(&self) -> bool {
        self.textures.is_empty() && !self.vertex_color && !self.clearcoat
    }

    /// The key of the plain path, whose material's n_s is `n_s`: the coefficients are
    /// constants (unlit stays unlit).
    pub fn plain(self, n_s: f32) -> Self {
        let kind = if self.kind == MaterialKind::Unlit { MaterialKind::Unlit } else { MaterialKind::Constant };
        MaterialKey { kind, whole_n_s: whole_n_s(n_s).is_some(), ..self }
    }
}

/// What the shader needs to know of a view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ViewKey {
    /// The tone map.
    pub tonemap: Tonemap,
    /// The camera is orthographic.
    pub orthographic: bool,
    /// What the pass writes.
    pub output: Output,
    /// The shadow filter's comparisons per side, where some light of the pass casts.
    pub shadow_filter: Option<NonZeroU32>,
}

impl ViewKey {
    /// The key of a pass of `view` that writes `aov` (the picture for `None`), `shadowed` where
    /// some light of it casts.
    pub fn of(view: &View, aov: Option<crate::aov::Aov>, shadowed: bool) -> Self {
        ViewKey {
            tonemap: view.tonemap,
            orthographic: view.camera.is_orthographic(),
            output: Output::of(aov),
            shadow_filter: NonZeroU32::new(view.shadows.filter).filter(|_| shadowed),
        }
    }

    /// The same view without shadows (points and lines neither cast nor receive them).
    pub fn unshadowed(self) -> Self {
        ViewKey { shadow_filter: None, ..self }
    }
}

/// One pipeline's override constants: the structure of its draw, never a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Specialization {
    /// The scene's lights.
    pub lights: LightKey,
    /// The draw's material.
    pub material: MaterialKey,
    /// The view.
    pub view: ViewKey,
}

impl Specialization {
    /// The constants, by their WGSL names: the one place the keys become numbers.
    pub fn constants(&self) -> [(&'static str, f64); 17] {
        let (l, m, v) = (&self.lights, &self.material, &self.view);
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [
            ("DIRECTIONAL_LIGHTS", l.counts[0].into()),
            ("POINT_LIGHTS", l.counts[1].into()),
            ("SPOT_LIGHTS", l.counts[2].into()),
            ("RANGED_LIGHTS", flag(l.ranged)),
            ("GENERAL_ATTENUATION", flag(l.general_attenuation)),
            ("SPOT_CONES", (l.cones as u32).into()),
            ("SPOT_MAPS", (l.spot_maps as u32).into()),
            ("TEXTURES", m.textures.bits().into()),
            ("KIND", (m.kind as u32).into()),
            ("SPECULAR_MODEL", specular_constant(m.specular).into()),
            ("VERTEX_COLOR", flag(m.vertex_color)),
            ("CLEARCOAT", flag(m.clearcoat)),
            ("WHOLE_N_S", flag(m.whole_n_s)),
            ("TONEMAP", tonemap_constant(v.tonemap).into()),
            ("ORTHOGRAPHIC", flag(v.orthographic)),
            ("AOV", (v.output as u32).into()),
            // 0: no shadow (the WGSL's `SHADOW_FILTER == 0u`).
            ("SHADOW_FILTER", v.shadow_filter.map_or(0, NonZeroU32::get).into()),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// `actual` is the text of `snapshots/<name>`, or (with `HALFWAY_UPDATE_SNAPSHOTS=1`) is
    /// written there.
    fn assert_snapshot(name: &str, actual: &str) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/gpu/snapshots").join(name);
        if std::env::var_os("HALFWAY_UPDATE_SNAPSHOTS").is_some_and(|v| v == "1") {
            crate::output::write_atomic(&path, actual.as_bytes()).unwrap();
            return;
        }
        let expected = std::fs::read_to_string(&path).unwrap_or_default();
        if actual != expected {
            let (a, e): (Vec<&str>, Vec<&str>) = (actual.lines().collect(), expected.lines().collect());
            let line = (0..a.len().max(e.len())).find(|&i| a.get(i) != e.get(i)).unwrap_or(0);
            panic!(
                "the generated WGSL is not {}: first difference at line {}\n  expected: {}\n  actual:   {}\n\
                 Where the change is intended, write it there with\n    \
                 HALFWAY_UPDATE_SNAPSHOTS=1 cargo test --lib snapshot\nand review its diff. The generated text:\n{actual}",
                path.display(),
                line + 1,
                e.get(line).unwrap_or(&"(the end)"),
                a.get(line).unwrap_or(&"(the end)"),
            );
        }
    }

    #[test]
    fn the_baked_block_of_a_fixed_scene_is_its_snapshot() {
        // One directional light, one point light (with the lecture's attenuation and a range),
        // I_La and a plain material, their values distinct from field to field: a field moved or
        // dropped, or a value written otherwise, changes the text. (The order against the WGSL
        // struct is `shader_tests.rs`'s.)
        let point = Light {
            kind: LightKind::Point {
                position: Vec3::new(2.5, 1.5, -2.0),
                attenuation: Attenuation::new(1.0, 0.09, 0.032),
                range: Some(12.0),
            },
            ..Light::point(Vec3::ZERO, Vec3::new(3.0, 2.7, 2.4), Attenuation::INVERSE_SQUARE)
        };
        let lights: Vec<LightRaw> =
            [Light::directional(Vec3::new(-0.4, -0.6, -0.7).normalize(), Vec3::splat(1.5)), point]
                .iter()
                .map(LightRaw::from)
                .collect();
        let material = PlainMaterialRaw::from(&Material::plastic(Vec3::new(0.8, 0.3, 0.2)));
        let baked = BakedLights { lights: &lights, counts: [1, 1, 0], buffer: [1, 1, 0] };
        let block = baked_block(Some(baked), Some([0.03, 0.02, 0.01]), Some(&material), false);
        assert_snapshot("baked_block.wgsl", &block);
    }

    #[test]
    fn only_a_lit_clearcoated_material_switches_its_lobe_on() {
        let mesh = Mesh::default();
        let plain = Material::plastic(Vec3::ONE);
        let key = MaterialKey::of(&plain, &mesh);
        assert!(!key.clearcoat && key.is_plain());
        let coated = plain.clone().with_clearcoat(crate::scene::Clearcoat::new(1.0, 0.5));
        let key = MaterialKey::of(&coated, &mesh);
        // Never plain: the plain path has no lobe.
        assert!(key.clearcoat && !key.is_plain());
        let constants =
            Specialization { lights: LightKey::default(), material: key, view: ViewKey::default() }.constants();
        assert!(constants.contains(&("CLEARCOAT", 1.0)));
        // Unlit is the base color and nothing else.
        assert!(!MaterialKey::of(&Material { unlit: true, ..coated }, &mesh).clearcoat);
    }

    #[test]
    fn light_counts_go_in_buckets_past_two() {
        let buckets: Vec<u32> = (0..10).map(bucket).collect();
        assert_eq!(buckets, [0, 1, 2, 4, 4, 8, 8, 8, 8, 16]);
        assert_eq!(bucket(300), 512);
    }

    #[test]
    fn a_light_key_holds_what_changes_the_code_not_the_values() {
        let a =
            [Light::directional(Vec3::NEG_Y, Vec3::ONE), Light::point(Vec3::Y, Vec3::ONE, Attenuation::INVERSE_SQUARE)];
        let b = [
            Light::point(Vec3::X, Vec3::splat(3.0), Attenuation::INVERSE_SQUARE),
            Light::directional(Vec3::X, Vec3::ONE),
        ];
        assert_eq!(LightKey::of(&a), LightKey::of(&b));
        assert_eq!(LightKey::of(&a).counts, [1, 1, 0]);
        assert!(!LightKey::of(&a).general_attenuation && !LightKey::of(&a).ranged);
        let lecture = Light::point(Vec3::Y, Vec3::ONE, Attenuation::new(1.0, 0.0, 0.0));
        assert!(LightKey::of(&[lecture]).general_attenuation);
    }

    #[test]
    fn the_spot_maps_of_a_key_are_those_its_spots_cones_cast_through() {
        // The plan's rule (shadow.rs): a half-angle past 60° casts through a cube.
        let spot = |half: f32| {
            let cone = SpotCone::Smooth { inner: 0.0, outer: half.to_radians() };
            Light::spot(Vec3::Y, Vec3::NEG_Y, Vec3::ONE, Attenuation::INVERSE_SQUARE, cone)
        };
        let lecture = Light::spot(
            Vec3::Y,
            Vec3::NEG_Y,
            Vec3::ONE,
            Attenuation::INVERSE_SQUARE,
            SpotCone::Lecture { cutoff: 75f32.to_radians(), exponent: 1.0 },
        );
        let maps = |lights: &[Light]| LightKey::of(lights).spot_maps;
        assert_eq!(maps(&[]), SpotMaps::OneFace);
        assert_eq!(maps(&[spot(30.0), spot(59.0)]), SpotMaps::OneFace);
        assert_eq!(maps(&[spot(61.0), lecture.clone()]), SpotMaps::Cube);
        assert_eq!(maps(&[spot(30.0), lecture]), SpotMaps::Either);
        // 60° itself is one map; the next angle up, a cube.
        assert_eq!(maps(&[spot(60.0)]), SpotMaps::OneFace);
        let past = crate::shadow::MAX_SPOT_MAP_HALF_ANGLE.next_up();
        assert!(crate::shadow::spot_casts_through_cube(&SpotCone::Smooth { inner: 0.0, outer: past }));
        // A pass without shadows reads no map: its key leaves them at the default.
        let wide = LightKey::of(&[spot(75.0)]);
        assert_eq!(wide.for_view(&ViewKey::default()).spot_maps, SpotMaps::OneFace);
        let shadowed = ViewKey { shadow_filter: NonZeroU32::new(3), ..ViewKey::default() };
        assert_eq!(wide.for_view(&shadowed).spot_maps, SpotMaps::Cube);
    }
}
