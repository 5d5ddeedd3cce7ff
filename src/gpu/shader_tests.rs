//! naga parses and validates the shader (its rooms joined, and joined with baked blocks), its
//! errors reported at the rooms' lines; the Rust structs shared with WGSL have the shader's sizes
//! and offsets, every constant mirrored in Rust has the shader's value (from naga's reflection),
//! and the equation's room declares `src/shading.rs`'s functions in its order, so a drift between
//! the twins fails here.

use std::mem::{offset_of, size_of};

use super::fields::{Described, Field, Kind};
use super::pipeline::VertexRaw;
use super::shader::{self, BAKED_ROOM, ROOMS, SHADER_SOURCE, baked_source, joined_with};
use super::uniforms::{
    self, InstanceRaw, LightRaw, MAX_LIGHTS, MaterialRaw, PlainMaterialRaw, TextureSlotRaw, ViewUniforms,
};

/// `source` (a module joined from the rooms) parsed and validated, or naga's report of its
/// first error at the rooms' positions (`shaders/ROOM.wgsl:LINE:COLUMN`).
fn checked(source: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| shader::parse_report(&e, source))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| shader::validation_report(&e, source))?;
    Ok(module)
}

fn module() -> naga::Module {
    checked(SHADER_SOURCE).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_joined_shader_parses_and_validates() {
    // The library embeds the same text it validates here.
    let module = module();
    for entry in ["vs_main", "vs_plain", "vs_points", "vs_lines", "fs_main", "fs_plain", "fs_shadow_mask"] {
        assert!(module.entry_points.iter().any(|e| e.name == entry), "no entry point {entry}");
    }
}

#[test]
fn an_error_in_a_room_is_reported_at_its_file_and_line() {
    // A bad copy of one line of a room, joined with the others: the report names the room and
    // the line of the copy, not the joined module's line. A parse error (an unknown name), and
    // two validation errors, past the parser (a call with an argument too many, `arrayLength`
    // of a fixed-size uniform array).
    for (file, line, bad) in [
        ("shading.wgsl", "    return k_d * n_dot_l;", "    return k_d * n_dot_l * no_such_value;"),
        ("fragment.wgsl", "    let samples = surface(in);", "    let samples = surface(in, 1u);"),
        ("shading.wgsl", "    return k_a * i_la;", "    return k_a * i_la * f32(arrayLength(&lights));"),
    ] {
        let room = ROOMS.iter().find(|r| r.file == file).unwrap();
        let at = room.text.lines().position(|l| l == line).unwrap_or_else(|| panic!("{file} has no line {line:?}"));
        let source = joined_with(file, &room.text.replacen(line, bad, 1));
        let report = checked(&source).expect_err("the bad copy is an error");
        assert!(report.contains(&format!("--> shaders/{file}:{}:", at + 1)), "{file}, line {}:\n{report}", at + 1);
    }
}

/// (size, [(member, offset)]) of the WGSL struct `name`, as naga lays it out.
fn wgsl_layout(name: &str) -> (u32, Vec<(String, u32)>) {
    let module = module();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (handle, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name)
            && let naga::TypeInner::Struct { members, .. } = &ty.inner
        {
            let size = layouter[handle].size;
            return (size, members.iter().map(|m| (m.name.clone().unwrap(), m.offset)).collect());
        }
    }
    panic!("no struct {name} in the shader");
}

macro_rules! assert_layout {
    ($wgsl:literal, $rust:ty, [$($field:ident),* $(,)?]) => {{
        let (size, members) = wgsl_layout($wgsl);
        assert_eq!(size as usize, size_of::<$rust>(), "size of {} vs {}", $wgsl, stringify!($rust));
        let rust: Vec<(String, u32)> = vec![$((stringify!($field).to_string(), offset_of!($rust, $field) as u32)),*];
        // Rust folds WGSL's trailing scalar pads into one array; compare the named fields.
        let wgsl: Vec<(String, u32)> = members.into_iter().filter(|(n, _)| !n.starts_with("_pad") || rust.iter().any(|(r, _)| r == n)).collect();
        assert_eq!(wgsl, rust, "members of {} vs {}", $wgsl, stringify!($rust));
    }};
}

#[test]
fn uniform_structs_match_the_shader() {
    assert_layout!(
        "ViewUniforms",
        ViewUniforms,
        [clip_from_world, eye, exposure, view_forward, opaque_zero, ambient, viewport, point_size, line_width]
    );
    assert_layout!(
        "Instance",
        InstanceRaw,
        [world_from_model, normal_from_model, tangent_sign, instance_index, material_index, plain]
    );
    assert_layout!("TextureSlot", TextureSlotRaw, [row0, row1, tex_coord]);
    assert_layout!(
        "Material",
        MaterialRaw,
        [
            k_e,
            n_s,
            k_a,
            model,
            k_d,
            alpha,
            k_s,
            alpha_mode,
            base_color,
            metallic,
            roughness,
            converted,
            alpha_cutoff,
            stated,
            normal_scale,
            occlusion_strength,
            unlit,
            normal_mapped,
            specular,
            glossiness,
            specular_color,
            specular_weight,
            ior,
            dielectric,
            clearcoat_factor,
            clearcoat_roughness,
            clearcoat_normal_scale,
            base_texture,
            metallic_roughness_texture,
            emissive_texture,
            normal_texture,
            occlusion_texture,
            clearcoat_texture,
            clearcoat_roughness_texture,
            clearcoat_normal_texture,
            specular_texture,
            specular_color_texture
        ]
    );
}

#[test]
fn shadow_records_match_the_shader() {
    use uniforms::{ShadowFaceRaw, ShadowLightRaw, ShadowsRaw};
    assert_layout!(
        "ShadowFace",
        ShadowFaceRaw,
        [clip_from_world, world_from_clip, axis, texel, perspective, layer, _pad0, _pad1]
    );
    assert_layout!("ShadowLight", ShadowLightRaw, [eye, first_face, cube_depth, cube_texel, faces]);
    assert_layout!("Shadows", ShadowsRaw, [bias_constant, bias_slope, bias_normal, map_size, lights, faces]);
}

/// What is wrong between `fields`, the description of the Rust twin `T` of the WGSL struct
/// `wgsl` (empty where nothing is): the fields must cover `T`'s bytes in order, and be the WGSL
/// struct's members, in order, with the same names, offsets and types, and the same size.
fn description_mismatches<T>(wgsl: &str, fields: &[Field]) -> Vec<String> {
    let mut wrong = Vec::new();
    let mut end = 0;
    for f in fields {
        if f.offset != end {
            wrong.push(format!("Rust: {} is at {}, after fields ending at {end}", f.name, f.offset));
        }
        end = f.offset + f.kind.size();
    }
    if end != size_of::<T>() {
        wrong.push(format!("Rust: the fields end at {end}, the struct at {}", size_of::<T>()));
    }
    let module = module();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, members) = module
        .types
        .iter()
        .find_map(|(handle, ty)| match &ty.inner {
            naga::TypeInner::Struct { members, .. } if ty.name.as_deref() == Some(wgsl) => Some((handle, members)),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no struct {wgsl} in the shader"));
    if layouter[handle].size as usize != size_of::<T>() {
        wrong.push(format!("WGSL: {wgsl} is {} bytes, the Rust struct {}", layouter[handle].size, size_of::<T>()));
    }
    if members.len() != fields.len() {
        wrong.push(format!("WGSL: {wgsl} has {} members, the description {} fields", members.len(), fields.len()));
    }
    let scalar = |kind: Kind| match kind {
        Kind::F32 | Kind::Vec3F32 => naga::Scalar::F32,
        Kind::U32 => naga::Scalar::U32,
    };
    for (m, f) in members.iter().zip(fields) {
        let ty = &module.types[m.ty].inner;
        let expected = match f.kind {
            Kind::F32 | Kind::U32 => naga::TypeInner::Scalar(scalar(f.kind)),
            Kind::Vec3F32 => naga::TypeInner::Vector { size: naga::VectorSize::Tri, scalar: scalar(f.kind) },
        };
        let name = m.name.as_deref().unwrap_or_default();
        if (name, m.offset as usize, ty) != (f.name, f.offset, &expected) {
            wrong.push(format!(
                "WGSL: {wgsl}.{name} at {} is {ty:?}, the description's field is {} at {}, {:?}",
                m.offset, f.name, f.offset, f.kind
            ));
        }
    }
    wrong
}

#[test]
fn the_baked_structs_descriptions_are_both_twins() {
    fn check<T: Described>() {
        let wrong = description_mismatches::<T>(T::WGSL_NAME, T::FIELDS);
        assert!(wrong.is_empty(), "{}:\n{}", T::WGSL_NAME, wrong.join("\n"));
    }
    check::<LightRaw>();
    check::<PlainMaterialRaw>();
    // A description in another order than the twins', or with a field of another type, fails.
    let mut swapped = LightRaw::FIELDS.to_vec();
    swapped.swap(0, 2);
    assert!(!description_mismatches::<LightRaw>("Light", &swapped).is_empty());
    let mut retyped = PlainMaterialRaw::FIELDS.to_vec();
    retyped[3].kind = Kind::F32;
    assert!(!description_mismatches::<PlainMaterialRaw>("PlainMaterial", &retyped).is_empty());
    let short = &LightRaw::FIELDS[..LightRaw::FIELDS.len() - 1];
    assert!(!description_mismatches::<LightRaw>("Light", short).is_empty());
}

/// The value of the WGSL constant `name`, as f64.
fn wgsl_constant(name: &str) -> f64 {
    let module = module();
    let init = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .map(|(_, c)| c.init)
        .unwrap_or_else(|| panic!("no constant {name} in the shader"));
    match module.global_expressions[init] {
        naga::Expression::Literal(naga::Literal::U32(n)) => n as f64,
        naga::Expression::Literal(naga::Literal::F32(x)) => x as f64,
        ref other => panic!("{name} is {other:?}"),
    }
}

#[test]
fn every_mirrored_constant_has_the_shaders_value() {
    let twins: [(&str, f64); 19] = [
        ("MAX_LIGHTS", MAX_LIGHTS as f64),
        ("MAX_SHADOW_FACES", uniforms::MAX_SHADOW_FACES as f64),
        ("ONE_FACE_MAP", uniforms::ONE_FACE_MAP as f64),
        ("MAX_RECEIVER_SLOPE", crate::shadow::MAX_RECEIVER_SLOPE as f64),
        ("SPECULAR_BLINN_PHONG", uniforms::SPECULAR_BLINN_PHONG as f64),
        ("SPECULAR_PHONG", uniforms::SPECULAR_PHONG as f64),
        ("CONE_LECTURE", uniforms::CONE_LECTURE as f64),
        ("CONE_SMOOTH", uniforms::CONE_SMOOTH as f64),
        ("ALPHA_OPAQUE", uniforms::ALPHA_OPAQUE as f64),
        ("ALPHA_MASK", uniforms::ALPHA_MASK as f64),
        ("ALPHA_BLEND", uniforms::ALPHA_BLEND as f64),
        ("STATED_K_A", uniforms::STATED_K_A as f64),
        ("STATED_K_D", uniforms::STATED_K_D as f64),
        ("STATED_K_S", uniforms::STATED_K_S as f64),
        ("STATED_N_S", uniforms::STATED_N_S as f64),
        ("N_S_MIN", crate::scene::N_S_RANGE.0 as f64),
        ("N_S_MAX", crate::scene::N_S_RANGE.1 as f64),
        ("CLEARCOAT_F0", crate::scene::CLEARCOAT_F0 as f64),
        // Points and lines pull their vertices as floats.
        ("VERTEX_FLOATS", (size_of::<super::pipeline::VertexRaw>() / 4) as f64),
    ];
    for (name, rust) in twins {
        assert_eq!(wgsl_constant(name), rust, "{name}: WGSL against Rust");
    }
}

#[test]
fn every_value_of_the_keys_is_the_number_of_its_wgsl_constant() {
    // The keys' enums and flags (`overrides.rs`) against the shader's constants of the same
    // names: a variant renumbered, or a bit moved, on one side only fails here.
    use super::overrides::{Cones, MaterialKind, Output, SpotMaps, Textures, tonemap_constant, tonemap_wgsl_name};
    let mut twins: Vec<(&str, u32)> = Vec::new();
    twins.extend(MaterialKind::ALL.map(|k| (k.wgsl_name(), k as u32)));
    twins.extend(Cones::ALL.map(|c| (c.wgsl_name(), c as u32)));
    twins.extend(SpotMaps::ALL.map(|m| (m.wgsl_name(), m as u32)));
    twins.extend(Output::ALL.map(|o| (o.wgsl_name(), o as u32)));
    twins.extend(Textures::ALL.map(|(bit, name)| (name, bit.bits())));
    use crate::render::Tonemap;
    twins.extend(
        [Tonemap::None, Tonemap::Aces, Tonemap::KhronosNeutral].map(|t| (tonemap_wgsl_name(t), tonemap_constant(t))),
    );
    use crate::scene::SpecularModel;
    twins.extend([
        ("SPECULAR_BLINN_PHONG", uniforms::specular_constant(SpecularModel::BlinnPhong)),
        ("SPECULAR_PHONG", uniforms::specular_constant(SpecularModel::Phong)),
    ]);
    assert_eq!(twins.len(), 4 + 3 + 3 + 11 + 10 + 3 + 2);
    for (name, rust) in twins {
        assert_eq!(wgsl_constant(name), f64::from(rust), "{name}: WGSL against Rust");
    }
    // And every such constant of the shader has its value here (a WGSL constant added to a
    // family without its Rust value fails).
    let module = module();
    let families = ["KIND_", "CONES_", "MAPS_", "AOV_", "TEXTURE_", "TONEMAP_", "SPECULAR_"];
    let in_wgsl = module
        .constants
        .iter()
        .filter_map(|(_, c)| c.name.as_deref())
        .filter(|n| families.iter().any(|f| n.starts_with(f)))
        .count();
    assert_eq!(in_wgsl, 36, "the shader's KIND_, CONES_, MAPS_, AOV_, TEXTURE_, TONEMAP_ and SPECULAR_ constants");
}

#[test]
fn every_override_is_specialized_and_nothing_else() {
    // The pipeline gives each of the shader's override constants a value (none has a default
    // to fall back on), and no constant the shader lacks.
    let module = module();
    let mut wgsl: Vec<String> = module.overrides.iter().map(|(_, o)| o.name.clone().unwrap()).collect();
    assert!(module.overrides.iter().all(|(_, o)| o.init.is_none()), "an override has a default");
    let key = super::specialize::Specialization {
        lights: super::specialize::LightKey::default(),
        material: super::specialize::MaterialKey::of(
            &crate::scene::Material::default(),
            &crate::scene::Mesh::default(),
        ),
        view: super::specialize::ViewKey::default(),
    };
    let mut rust: Vec<String> = key.constants().iter().map(|(n, _)| n.to_string()).collect();
    wgsl.sort();
    rust.sort();
    assert_eq!(wgsl, rust);
}

#[test]
fn a_shader_with_values_baked_in_validates_and_holds_them() {
    use super::specialize::{BakedLights, baked_block};
    let lights: Vec<LightRaw> = [
        crate::scene::Light::directional(glam::Vec3::new(-0.4, -0.6, -0.7).normalize(), glam::Vec3::splat(1.5)),
        crate::scene::Light::point(
            glam::Vec3::new(2.5, 1.5, 2.0),
            glam::Vec3::new(3.0, 2.7, 2.4),
            crate::scene::Attenuation::INVERSE_SQUARE,
        ),
    ]
    .iter()
    .map(LightRaw::from)
    .collect();
    let material = PlainMaterialRaw::from(&crate::scene::Material::plastic(glam::Vec3::new(0.8, 0.3, 0.2)));
    let spot = LightRaw::from(&crate::scene::Light::spot(
        glam::Vec3::new(0.0, 3.0, 0.0),
        glam::Vec3::NEG_Y,
        glam::Vec3::ONE,
        crate::scene::Attenuation::INVERSE_SQUARE,
        crate::scene::SpotCone::Smooth { inner: 0.2, outer: 0.4 },
    ));
    let with_spot = [lights.clone(), vec![spot]].concat();
    let baked = |lights, counts, buffer| Some(BakedLights { lights, counts, buffer });
    for (lights, ambient, material) in [
        (baked(&lights[..], [1, 1, 0], [1, 1, 0]), Some([0.03, 0.03, 0.03]), Some(&material)),
        (None, None, None),
        (baked(&lights[..1], [1, 0, 0], [1, 0, 0]), None, Some(&material)),
        (baked(&with_spot[..], [1, 1, 1], [1, 2, 1]), None, None),
    ] {
        let source = baked_source(&baked_block(lights, ambient, material, false));
        checked(&source).unwrap_or_else(|e| panic!("{e}"));
        // The baked values are in the module, bit for bit, each through `opaque`.
        if let Some(BakedLights { lights, counts: [directional, point, spot], buffer }) = lights {
            let x = lights[0].direction[0];
            assert!(source.contains(&format!("{x:?}f")), "{x} is not in the baked block");
            // One term per light, each with its kind's sample.
            assert_eq!(source.matches("directional_sample(light_").count() as u32, directional);
            assert_eq!(source.matches("point_sample(light_").count() as u32, point);
            assert_eq!(source.matches("spot_sample(light_").count() as u32, spot);
            assert_eq!(source.matches(" = baked_light_").count(), lights.len());
            // Each light's visibility by its place in the light buffer, as the loops take it:
            // the spot after the point lights' bucket.
            if spot == 1 {
                let at = buffer[0] + buffer[1];
                assert!(
                    source.contains(&format!("shadowed_where_lit({at}u, SPOT_MAPS, sample_2, n, p, n_g)")),
                    "the spot's shadow record"
                );
            }
            // No float of a baked light reaches the code as a bare constant.
            for line in source.lines().filter(|l| l.trim_start().starts_with("return Light(")) {
                assert_eq!(line.matches("vec3<f32>(").count(), line.matches("opaque3(vec3<f32>(").count(), "{line}");
            }
        }
    }
    // The shader's own baked room is what the generator writes for nothing baked.
    let room = ROOMS.iter().find(|r| r.file == BAKED_ROOM).unwrap();
    assert_eq!(baked_block(None, None, None, false), room.text);
    assert_eq!(baked_block(None, None, None, true), room.text, "a clearcoat bakes nothing without baked lights");
    // A clearcoated draw's block goes on with its lobe's sum, one term per light; the rest is as
    // for any other draw.
    let three = BakedLights { lights: &with_spot, counts: [1, 1, 1], buffer: [1, 1, 1] };
    let block = baked_block(Some(three), None, None, false);
    let coated = baked_block(Some(three), None, None, true);
    let source = baked_source(&coated);
    checked(&source).unwrap_or_else(|e| panic!("{e}"));
    assert!(source.contains("const BAKED_CLEARCOAT: bool = true;"));
    assert_eq!(source.matches("sum += clearcoat_term(cc, n, v, light_").count(), 3);
    let at = |b: &str| b.find("// A clearcoated draw's lobe").unwrap();
    assert_eq!(coated[..at(&coated)], block[..at(&block)]);
    let plain = baked_source(&block);
    assert!(plain.contains("const BAKED_CLEARCOAT: bool = false;") && plain.contains(&block));
}

#[test]
fn vertex_layout_matches_the_shader_inputs() {
    let (_, members) = wgsl_layout("VertexInput");
    let names: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["position", "normal", "tex_coord0", "tex_coord1", "color", "tangent"]);
    // The pipeline's vertex_attr_array packs them in this order, without padding.
    assert_eq!(size_of::<VertexRaw>(), 72);
    assert_eq!(offset_of!(VertexRaw, tangent), 56);
    assert_eq!(offset_of!(VertexRaw, normal), 12);
    assert_eq!(offset_of!(VertexRaw, tex_coord0), 24);
    assert_eq!(offset_of!(VertexRaw, tex_coord1), 32);
    assert_eq!(offset_of!(VertexRaw, color), 40);
}

/// The functions a file declares at its top level, in order: each line that begins with
/// `prefix` followed by `NAME(` (a scan of the text, not a parser).
fn declared<'a>(text: &'a str, prefix: &str) -> Vec<&'a str> {
    text.lines()
        .filter_map(|l| l.strip_prefix(prefix))
        .filter_map(|rest| rest.split_once('(').map(|(name, _)| name))
        .filter(|name| !name.is_empty() && name.chars().all(|c| c.is_alphanumeric() || c == '_'))
        .collect()
}

#[test]
fn the_equation_room_and_shading_rs_are_twins_in_order() {
    // Functions of the equation room with no twin in src/shading.rs, each for its reason.
    const GPU_ONLY: [&str; 13] = [
        // The glTF conversions: their twins are scene/material.rs's, where the CPU converts a
        // material once; the GPU converts per fragment, its factors times the textures.
        "n_s_from_roughness",
        "dielectric_specular",
        "blinn_phong_from_metallic_roughness",
        "blinn_phong_from_specular_glossiness",
        // x^n by squaring for a whole n_s; the reference takes powf (within the suite's tolerance).
        "whole_power",
        // The distance falloff with the overrides' shortcuts (no range, glTF's attenuation);
        // Rust's point_sample and spot_sample write attenuation * range_window in line.
        "falloff",
        // receiver_slope's and pcf's closures in Rust (`rate`, `weight`), and pcf's comparison
        // of one texel, which Rust writes in its loop.
        "slope_rate",
        "pcf_weight",
        "pcf_tap",
        // The cube's faces are the shadow maps' own: src/shadow.rs on the CPU.
        "cube_face",
        "cube_coordinates",
        // Which layer holds a cube's face: the GPU's array; the CPU keeps a map per face.
        "cube_layer",
        // I_La baked or the view's; the CPU reads the scene's.
        "ambient_light",
    ];
    // Functions of src/shading.rs with no twin in the equation room.
    const CPU_ONLY: [&str; 1] = [
        // Asks each light its kind; the GPU has one loop per kind instead (shade), where
        // lavapipe would pay for all three kinds on every light.
        "light_sample",
    ];
    let room = ROOMS.iter().find(|r| r.file == "shading.wgsl").unwrap().text;
    let rust = include_str!("../shading.rs");
    // The top-level functions only, before the tests.
    let rust = &rust[..rust.find("#[cfg(test)]").unwrap_or(rust.len())];
    let (wgsl, rust) = (declared(room, "fn "), declared(rust, "pub fn "));
    for (list, side, other, name_of) in [(&GPU_ONLY[..], &wgsl, &rust, "GPU"), (&CPU_ONLY[..], &rust, &wgsl, "CPU")] {
        for f in list {
            // A stale entry of a list (gone, or now twinned) fails too.
            assert!(side.contains(f) && !other.contains(f), "{f}, listed as {name_of}-only, is not that");
        }
    }
    let wgsl: Vec<&str> = wgsl.into_iter().filter(|f| !GPU_ONLY.contains(f)).collect();
    let rust: Vec<&str> = rust.into_iter().filter(|f| !CPU_ONLY.contains(f)).collect();
    assert!(wgsl.len() >= 30, "the scan found {} functions", wgsl.len());
    assert_eq!(wgsl, rust, "the equation's functions: shaders/shading.wgsl against src/shading.rs");
}
