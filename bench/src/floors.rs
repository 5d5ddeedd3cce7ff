//! A frame's floors, what it would cost without its lighting and without anything drawn, made
//! of ordinary scenes through the public API: a ratio to them says how much of a frame is the
//! shading, and how much the fixed cost of a frame (the clear, the pass, the readback).
//!
//! - *flat*: the same scene with every material unlit (KHR_materials_unlit, `I = base color`).
//!   The same meshes, instances, vertex stage, rasterization, depth test, target and readback
//!   as the frame, drawn by the same renderer's pipelines (baked for it, as the frame's are);
//!   the fragment stage reads one color and evaluates no light, no ambient and no specular.
//! - *clear*: the same scene with no instances, rendered from the frame's own view: the
//!   uniforms written, the pass begun and cleared, nothing drawn, the frame read back.

use halfway::Scene;

/// `scene` with every material unlit.
pub fn flat(scene: &Scene) -> Scene {
    let mut flat = scene.clone();
    for material in &mut flat.materials {
        material.unlit = true;
    }
    flat
}

/// `scene` with no instances: nothing to draw.
pub fn clear(scene: &Scene) -> Scene {
    let mut clear = scene.clone();
    clear.instances.clear();
    clear
}
