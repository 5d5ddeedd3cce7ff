//! naga parses and validates every shader; the Rust structs shared with WGSL have the shader's
//! sizes and offsets, and every constant mirrored in Rust has the shader's value (from naga's
//! reflection), so a drift between the twins fails here.

use std::mem::{offset_of, size_of};

use super::pipeline::{SHADER_SOURCE, VertexRaw};
use super::uniforms::{self, InstanceRaw, LightRaw, MAX_LIGHTS, MaterialRaw, TextureSlotRaw, ViewUniforms};

fn module() -> naga::Module {
    naga::front::wgsl::parse_str(SHADER_SOURCE).unwrap_or_else(|e| panic!("{}", e.emit_to_string(SHADER_SOURCE)))
}

#[test]
fn every_shader_parses_and_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let source = std::fs::read_to_string(&path).unwrap();
            let module = naga::front::wgsl::parse_str(&source)
                .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&source)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&source)));
            count += 1;
        }
    }
    assert!(count >= 1);
    // The library embeds the same text it validates here.
    assert!(module().entry_points.iter().any(|e| e.name == "vs_main"));
    assert!(module().entry_points.iter().any(|e| e.name == "fs_main"));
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
        [
            clip_from_world,
            eye,
            orthographic,
            view_forward,
            directional_lights,
            ambient,
            point_lights,
            spot_lights,
            exposure,
            tonemap
        ]
    );
    assert_layout!("Instance", InstanceRaw, [world_from_model, normal_from_model, tangent_sign]);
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
            base_texture,
            metallic_roughness_texture,
            emissive_texture,
            normal_texture,
            occlusion_texture
        ]
    );
    assert_layout!(
        "Light",
        LightRaw,
        [position, range, direction, exponent, intensity, cos_outer, attenuation, cos_inner, cone]
    );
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
    let twins: [(&str, f64); 17] = [
        ("MAX_LIGHTS", MAX_LIGHTS as f64),
        ("SPECULAR_BLINN_PHONG", uniforms::SPECULAR_BLINN_PHONG as f64),
        ("SPECULAR_PHONG", uniforms::SPECULAR_PHONG as f64),
        ("CONE_LECTURE", uniforms::CONE_LECTURE as f64),
        ("CONE_SMOOTH", uniforms::CONE_SMOOTH as f64),
        ("ALPHA_OPAQUE", uniforms::ALPHA_OPAQUE as f64),
        ("ALPHA_MASK", uniforms::ALPHA_MASK as f64),
        ("ALPHA_BLEND", uniforms::ALPHA_BLEND as f64),
        ("TONEMAP_NONE", uniforms::TONEMAP_NONE as f64),
        ("TONEMAP_ACES", uniforms::TONEMAP_ACES as f64),
        ("TONEMAP_KHRONOS_NEUTRAL", uniforms::TONEMAP_KHRONOS_NEUTRAL as f64),
        ("STATED_K_A", uniforms::STATED_K_A as f64),
        ("STATED_K_D", uniforms::STATED_K_D as f64),
        ("STATED_K_S", uniforms::STATED_K_S as f64),
        ("STATED_N_S", uniforms::STATED_N_S as f64),
        ("N_S_MIN", crate::scene::N_S_RANGE.0 as f64),
        ("N_S_MAX", crate::scene::N_S_RANGE.1 as f64),
    ];
    for (name, rust) in twins {
        assert_eq!(wgsl_constant(name), rust, "{name}: WGSL against Rust");
    }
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
