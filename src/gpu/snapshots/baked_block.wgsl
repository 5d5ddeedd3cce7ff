// Values a pipeline may bake in (src/gpu/specialize.rs writes this room for each one; this
// is its text for nothing baked). llvmpipe reads every uniform lane by lane, with a bounds
// check each; a value written here is an immediate of the code instead. The scene's lights and
// ambient light are baked while they stay as uploaded, a plain draw's material always. Each
// float passes through `opaque`, so the arithmetic is the generic pipeline's, to the bit.
const BAKED_LIGHTS: bool = true;
fn baked_light_0() -> Light {
    return Light(opaque3(vec3<f32>(0.0f, 0.0f, 0.0f)), opaque(0.0f), opaque3(vec3<f32>(-0.39801493f, -0.59702235f, -0.69652605f)), opaque(0.0f), opaque3(vec3<f32>(1.5f, 1.5f, 1.5f)), opaque(0.0f), opaque3(vec3<f32>(0.0f, 0.0f, 0.0f)), opaque(0.0f), 0u, 0u, 0u, 0u);
}
fn baked_light_1() -> Light {
    return Light(opaque3(vec3<f32>(2.5f, 1.5f, -2.0f)), opaque(12.0f), opaque3(vec3<f32>(0.0f, 0.0f, 0.0f)), opaque(0.0f), opaque3(vec3<f32>(3.0f, 2.7f, 2.4f)), opaque(0.0f), opaque3(vec3<f32>(1.0f, 0.09f, 0.032f)), opaque(0.0f), 0u, 0u, 0u, 0u);
}
fn baked_light_sum(color: vec3<f32>, c: Coefficients, model: u32, n: vec3<f32>, n_g: vec3<f32>, v: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    var sum = color;
    let light_0 = baked_light_0();
    let sample_0 = directional_sample(light_0);
    sum += light_term(c, model, n, v, light_0.intensity, shadowed_where_lit(0u, MAPS_ONE_FACE, sample_0, n, p, n_g));
    let light_1 = baked_light_1();
    let sample_1 = point_sample(light_1, p);
    sum += light_term(c, model, n, v, light_1.intensity, shadowed_where_lit(1u, MAPS_CUBE, sample_1, n, p, n_g));
    return sum;
}
const BAKED_AMBIENT: bool = true;
fn baked_ambient() -> vec3<f32> {
    return opaque3(vec3<f32>(0.03f, 0.02f, 0.01f));
}
const BAKED_MATERIAL: bool = true;
fn baked_material() -> PlainMaterial {
    return PlainMaterial(opaque3(vec3<f32>(0.0f, 0.0f, 0.0f)), opaque(32.0f), opaque3(vec3<f32>(0.48000002f, 0.18f, 0.120000005f)), 0u, opaque3(vec3<f32>(0.48000002f, 0.18f, 0.120000005f)), 0u, opaque3(vec3<f32>(0.5f, 0.5f, 0.5f)), opaque(1.0f));
}
const BAKED_WHOLE_N_S: u32 = 32u;
// A clearcoated draw's lobe with the scene's lights baked (specialize.rs, baked_clearcoat_sum).
const BAKED_CLEARCOAT: bool = false;
fn baked_clearcoat_sum(cc: ClearcoatCoefficients, n: vec3<f32>, n_g: vec3<f32>, v: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(0.0);
}
