//! `halfway info`: what the importer made of a file, for a person or (`--json`) a program, and
//! (`--timing`) where the import's time went.

use std::fmt::Write;
use std::path::Path;

use glam::Vec3;
use halfway::{
    AlphaMode, Camera, Filter, ImportTiming, Imported, Light, LightKind, Material, PhaseTime, Projection,
    SpecularModel, SpotCone, Texture, TextureRef, Wrap,
};
use serde_json::{Value, json};

fn v3(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

fn name(n: &Option<String>) -> String {
    n.as_deref().map(|n| format!(" \"{n}\"")).unwrap_or_default()
}

fn alpha_mode(m: &Material) -> String {
    match m.alpha_mode {
        AlphaMode::Opaque => "opaque".into(),
        AlphaMode::Mask { cutoff } => format!("mask (cutoff {cutoff})"),
        AlphaMode::Blend => "blend".into(),
    }
}

fn model(m: SpecularModel) -> &'static str {
    match m {
        SpecularModel::BlinnPhong => "blinn-phong",
        SpecularModel::Phong => "phong",
    }
}

fn texture_refs(m: &Material) -> Vec<(&'static str, TextureRef)> {
    let t = &m.textures;
    [
        ("base color", t.base_color),
        (
            if m.specular_glossiness.is_some() { "specular-glossiness" } else { "metallic-roughness" },
            t.metallic_roughness,
        ),
        ("emissive", t.emissive),
        ("normal", t.normal),
        ("occlusion", t.occlusion),
        ("clearcoat", t.clearcoat),
        ("clearcoat roughness", t.clearcoat_roughness),
        ("clearcoat normal", t.clearcoat_normal),
        ("specular", t.specular),
        ("specular color", t.specular_color),
    ]
    .into_iter()
    .filter_map(|(slot, r)| r.map(|r| (slot, r)))
    .collect()
}

fn light_kind(l: &Light) -> String {
    let att = |a: &halfway::Attenuation| format!("attenuation ({}, {}, {})", a.a, a.b, a.c);
    let range = |r: Option<f32>| r.map(|r| format!(", range {r}")).unwrap_or_default();
    match &l.kind {
        LightKind::Directional { direction } => format!("directional, travelling {}", v3(*direction)),
        LightKind::Point { position, attenuation, range: r } => {
            format!("point at {}, {}{}", v3(*position), att(attenuation), range(*r))
        }
        LightKind::Spot { position, direction, attenuation, range: r, cone } => {
            let cone = match cone {
                SpotCone::Lecture { cutoff, exponent } => {
                    format!("lecture cone: cutoff {:.2}°, exponent {exponent}", cutoff.to_degrees())
                }
                SpotCone::Smooth { inner, outer } => {
                    format!("glTF cone: inner {:.2}°, outer {:.2}°", inner.to_degrees(), outer.to_degrees())
                }
            };
            format!("spot at {} towards {}, {}{}, {cone}", v3(*position), v3(*direction), att(attenuation), range(*r))
        }
    }
}

fn projection(c: &Camera) -> String {
    match c.projection {
        Projection::Perspective { yfov, aspect_ratio, znear, zfar } => format!(
            "perspective, yfov {:.2}°{}, znear {znear}, zfar {}",
            yfov.to_degrees(),
            aspect_ratio.map(|a| format!(", aspect {a}")).unwrap_or_default(),
            zfar.map_or("infinite".to_string(), |f| f.to_string())
        ),
        Projection::Orthographic { xmag, ymag, znear, zfar } => {
            format!("orthographic, xmag {xmag}, ymag {ymag}, znear {znear}, zfar {zfar}")
        }
        Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, distortion } => format!(
            "intrinsics fx {fx}, fy {fy}, cx {cx}, cy {cy} px for {width}x{height}, znear {znear}, zfar {}{}",
            zfar.map_or("infinite".to_string(), |f| f.to_string()),
            distortion.map_or(String::new(), |lens| {
                let named: Vec<String> = lens.coefficients().iter().map(|(n, v)| format!("{n} {v}")).collect();
                format!(", {} {}", lens.model(), named.join(", "))
            })
        ),
    }
}

fn filter(f: Filter) -> &'static str {
    match f {
        Filter::Nearest => "nearest",
        Filter::Linear => "linear",
    }
}

fn wrap(w: Wrap) -> &'static str {
    match w {
        Wrap::Repeat => "repeat",
        Wrap::ClampToEdge => "clamp-to-edge",
        Wrap::MirroredRepeat => "mirrored-repeat",
    }
}

fn sampler(t: &Texture) -> String {
    let s = &t.sampler;
    format!(
        "mag {}, min {}{}, wrap {}/{}",
        filter(s.mag_filter),
        filter(s.min_filter),
        s.mipmap_filter.map(|m| format!(" (mipmap {})", filter(m))).unwrap_or_default(),
        wrap(s.wrap_s),
        wrap(s.wrap_t)
    )
}

/// The report as text.
pub fn text(path: &Path, imported: &Imported) -> String {
    let s = &imported.scene;
    let mut out = String::new();
    let _ = writeln!(out, "{}", path.display());
    let instanced = match imported.instanced {
        0 => String::new(),
        n => format!(" ({n} of them by EXT_mesh_gpu_instancing)"),
    };
    let (points, lines) = s.point_and_line_counts();
    let points_and_lines = match (points, lines) {
        (0, 0) => String::new(),
        _ => format!(", {points} points and {lines} line segments"),
    };
    let _ = writeln!(
        out,
        "  {} nodes, {} instances{instanced} of {} meshes, {} triangles{points_and_lines} drawn",
        imported.nodes,
        s.instances.len(),
        s.meshes.len(),
        s.triangle_count()
    );
    let _ = writeln!(out, "  ambient I_La {}", v3(s.ambient));
    let _ = writeln!(out, "materials ({}):", s.materials.len());
    for (i, m) in s.materials.iter().enumerate() {
        let _ = writeln!(
            out,
            "  {i}{}: k_e {} k_a {} k_d {} k_s {} n_s {}, {}, {}, {}-sided",
            name(&m.name),
            v3(m.k_e),
            v3(m.k_a),
            v3(m.k_d),
            v3(m.k_s),
            m.n_s,
            model(m.model),
            alpha_mode(m),
            if m.double_sided { "double" } else { "single" }
        );
        if m.unlit {
            let _ = writeln!(out, "      unlit (KHR_materials_unlit): I = base color");
        }
        let stated_instead = |s: halfway::Stated| {
            let stated: Vec<&str> = [("k_a", s.k_a), ("k_d", s.k_d), ("k_s", s.k_s), ("n_s", s.n_s)]
                .into_iter()
                .filter_map(|(n, on)| on.then_some(n))
                .collect();
            if stated.is_empty() { String::new() } else { format!("; stated instead: {}", stated.join(", ")) }
        };
        if let Some(mr) = &m.metallic_roughness {
            let dielectric = mr.dielectric.map_or(String::new(), |d| {
                format!(", ior {}, specular {}, specular color {}", d.ior, d.specular, v3(d.specular_color))
            });
            let _ = writeln!(
                out,
                "      from metallic-roughness: base {}, metallic {}, roughness {}{dielectric}, alpha {}{}",
                v3(mr.base_color),
                mr.metallic,
                mr.roughness,
                m.alpha,
                stated_instead(mr.stated)
            );
        }
        if let Some(sg) = &m.specular_glossiness {
            let _ = writeln!(
                out,
                "      from specular-glossiness: diffuse {}, specular {}, glossiness {}, alpha {}{}",
                v3(sg.diffuse),
                v3(sg.specular),
                sg.glossiness,
                m.alpha,
                stated_instead(sg.stated)
            );
        }
        if m.textures.normal.is_some() {
            let _ = writeln!(out, "      normal scale {}", m.normal_scale);
        }
        if m.textures.occlusion.is_some() {
            let _ = writeln!(out, "      occlusion strength {}", m.occlusion_strength);
        }
        if let Some(cc) = &m.clearcoat {
            let _ = writeln!(
                out,
                "      clearcoat {}, roughness {}, normal scale {}",
                cc.factor, cc.roughness, cc.normal_scale
            );
        }
        for (slot, r) in texture_refs(m) {
            let _ = writeln!(out, "      {slot} texture {} (TEXCOORD_{})", r.texture, r.tex_coord);
        }
    }
    let _ = writeln!(out, "textures ({}):", s.textures.len());
    for (i, t) in s.textures.iter().enumerate() {
        let _ = writeln!(
            out,
            "  {i}{}: {}x{}, {} levels, {}, {}",
            name(&t.name),
            t.width,
            t.height,
            t.levels.len(),
            if t.srgb { "sRGB" } else { "linear" },
            sampler(t)
        );
    }
    let _ = writeln!(out, "lights ({}):", s.lights.len());
    for (i, l) in s.lights.iter().enumerate() {
        let _ = writeln!(out, "  {i}{}: I_L {}, {}", name(&l.name), v3(l.intensity), light_kind(l));
    }
    let _ = writeln!(out, "cameras ({}):", s.cameras.len());
    for (i, c) in s.cameras.iter().enumerate() {
        let _ =
            writeln!(out, "  {i}{}: {}, at {} looking {}", name(&c.name), projection(c), v3(c.eye()), v3(c.forward()));
    }
    let motion = &imported.motion;
    let _ = writeln!(out, "animations ({}):", motion.animations().len());
    for (i, a) in motion.animations().iter().enumerate() {
        let _ = writeln!(out, "  {i}{}: {} channels, {} s", name(&a.name), a.channel_count(), a.duration());
    }
    let joints = motion.skin_joints();
    let _ = writeln!(out, "skins ({}):", joints.len());
    for (i, j) in joints.iter().enumerate() {
        let _ = writeln!(out, "  {i}: {j} joints");
    }
    let deformations = motion.deformations();
    let _ = writeln!(out, "deforming meshes ({}):", deformations.len());
    for d in &deformations {
        let skin = d.skin.map_or("not skinned".to_string(), |k| format!("skin {k}"));
        let _ = writeln!(
            out,
            "  mesh {}{}: {skin}, {} morph targets",
            d.mesh,
            name(&s.meshes[d.mesh].name),
            d.morph_targets
        );
    }
    let _ = writeln!(out, "compressed geometry ({}):", imported.compression.len());
    for c in &imported.compression {
        let _ = writeln!(out, "  {c}");
    }
    let _ = writeln!(out, "warnings ({}):", imported.warnings.len());
    for w in &imported.warnings {
        let _ = writeln!(out, "  {w}");
    }
    out
}

/// The report as JSON.
pub fn json(path: &Path, imported: &Imported) -> Value {
    let s = &imported.scene;
    let (points, lines) = s.point_and_line_counts();
    let arr = |v: Vec3| json!([v.x, v.y, v.z]);
    json!({
        "file": path.display().to_string(),
        "nodes": imported.nodes,
        "instances": s.instances.len(),
        "instanced": imported.instanced,
        "meshes": s.meshes.len(),
        "triangles": s.triangle_count(),
        "points": points,
        "lines": lines,
        "ambient": arr(s.ambient),
        "materials": s.materials.iter().map(|m| json!({
            "name": m.name,
            "k_e": arr(m.k_e), "k_a": arr(m.k_a), "k_d": arr(m.k_d), "k_s": arr(m.k_s), "n_s": m.n_s,
            "model": model(m.model),
            "alpha_mode": alpha_mode(m),
            "alpha": m.alpha,
            "double_sided": m.double_sided,
            "unlit": m.unlit,
            "normal_scale": m.normal_scale,
            "occlusion_strength": m.occlusion_strength,
            "metallic_roughness": m.metallic_roughness.map(|mr| json!({
                "base_color": arr(mr.base_color), "metallic": mr.metallic, "roughness": mr.roughness,
                "dielectric": mr.dielectric.map(|d| json!({
                    "ior": d.ior, "specular": d.specular, "specular_color": arr(d.specular_color),
                })),
                "stated": {"k_a": mr.stated.k_a, "k_d": mr.stated.k_d, "k_s": mr.stated.k_s, "n_s": mr.stated.n_s},
            })),
            "specular_glossiness": m.specular_glossiness.map(|sg| json!({
                "diffuse": arr(sg.diffuse), "specular": arr(sg.specular), "glossiness": sg.glossiness,
                "stated": {"k_a": sg.stated.k_a, "k_d": sg.stated.k_d, "k_s": sg.stated.k_s, "n_s": sg.stated.n_s},
            })),
            "textures": texture_refs(m).into_iter().map(|(slot, r)| json!({
                "slot": slot, "texture": r.texture, "tex_coord": r.tex_coord,
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "textures": s.textures.iter().map(|t| json!({
            "name": t.name, "width": t.width, "height": t.height, "levels": t.levels.len(),
            "srgb": t.srgb, "sampler": sampler(t),
        })).collect::<Vec<_>>(),
        "lights": s.lights.iter().map(|l| json!({
            "name": l.name, "intensity": arr(l.intensity), "kind": light_kind(l),
        })).collect::<Vec<_>>(),
        "cameras": s.cameras.iter().map(|c| json!({
            "name": c.name, "projection": projection(c), "eye": arr(c.eye()), "forward": arr(c.forward()),
        })).collect::<Vec<_>>(),
        "animations": imported.motion.animations().iter().map(|a| json!({
            "name": a.name, "channels": a.channel_count(), "duration": a.duration(),
        })).collect::<Vec<_>>(),
        "skins": imported.motion.skin_joints().iter().map(|j| json!({"joints": j})).collect::<Vec<_>>(),
        "deforming_meshes": imported.motion.deformations().iter().map(|d| json!({
            "mesh": d.mesh, "skin": d.skin, "morph_targets": d.morph_targets,
        })).collect::<Vec<_>>(),
        "compression": imported.compression,
        "warnings": imported.warnings,
    })
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Where a phase's work ran: nowhere, on one thread, or on several at once.
fn spread(p: &PhaseTime) -> String {
    let items = if p.items == 1 { "1 item".to_string() } else { format!("{} items", p.items) };
    match p.threads {
        0 => String::new(),
        1 => items,
        n => format!("{items} on {n} threads"),
    }
}

/// `--timing`: where the import's time went, as text. A phase's time is its work summed over
/// the threads that did it, so the phases can add up to more than the wall time: their sum over
/// the wall time is how parallel the import was.
pub fn timing_text(t: &ImportTiming) -> String {
    let mut out = String::new();
    let busy = t.busy();
    let _ = writeln!(
        out,
        "import timing: {:.1} ms wall on {} threads; {:.1} ms of work summed across them ({:.2}x the wall time)",
        ms(t.wall),
        t.threads,
        ms(busy),
        busy.as_secs_f64() / t.wall.as_secs_f64().max(1e-9)
    );
    for (name, p) in t.phases() {
        let _ = writeln!(out, "  {name:<14}{:>9.1} ms  {}", ms(p.busy), spread(&p));
    }
    let _ =
        writeln!(out, "  {:<14}{:>9.1} ms  materials, nodes, accessors, posing, validation", "the rest", ms(t.rest));
    let _ =
        writeln!(out, "  {:<14}{:>9.1} ms  the calling thread, for the workers' last jobs", "waiting", ms(t.waiting));
    out
}

/// `--timing --json`: the same figures, in milliseconds.
pub fn timing_json(t: &ImportTiming) -> Value {
    let phases: serde_json::Map<String, Value> = t
        .phases()
        .into_iter()
        .map(|(name, p)| (name.to_string(), json!({"ms": ms(p.busy), "threads": p.threads, "items": p.items})))
        .collect();
    json!({
        "wall_ms": ms(t.wall),
        "threads": t.threads,
        "busy_ms": ms(t.busy()),
        "phases": phases,
        "rest_ms": ms(t.rest),
        "waiting_ms": ms(t.waiting),
    })
}
