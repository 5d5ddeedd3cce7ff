const BAKED_LIGHTS: bool = true;
const baked_light_0 = Light(vec3<f32>(0.0f, 0.0f, 0.0f), 0.0f, vec3<f32>(-0.39801493f, -0.59702235f, -0.69652605f), 0.0f, vec3<f32>(1.5f, 1.5f, 1.5f), 0.0f, vec3<f32>(0.0f, 0.0f, 0.0f), 0.0f, 0u, 0u, 0u, 0u);
const baked_light_1 = Light(vec3<f32>(2.5f, 1.5f, -2.0f), 12.0f, vec3<f32>(0.0f, 0.0f, 0.0f), 0.0f, vec3<f32>(3.0f, 2.7f, 2.4f), 0.0f, vec3<f32>(1.0f, 0.09f, 0.032f), 0.0f, 0u, 0u, 0u, 0u);
fn baked_light_sum(c: Coefficients, model: u32, n: vec3<f32>, v: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    sum += light_term(c, model, n, v, baked_light_0.intensity, directional_sample(baked_light_0));
    sum += light_term(c, model, n, v, baked_light_1.intensity, point_sample(baked_light_1, p));
    return sum;
}
const BAKED_AMBIENT: bool = true;
const baked_ambient = vec3<f32>(0.03f, 0.02f, 0.01f);
const BAKED_MATERIAL: bool = true;
const baked_material = PlainMaterial(vec3<f32>(0.0f, 0.0f, 0.0f), 32.0f, vec3<f32>(0.48000002f, 0.18f, 0.120000005f), 0u, vec3<f32>(0.48000002f, 0.18f, 0.120000005f), 0u, vec3<f32>(0.5f, 0.5f, 0.5f), 1.0f);
const BAKED_POWER: bool = true;
// x^32
fn baked_power(x: f32) -> f32 {
    let p0 = x;
    let p1 = p0 * p0;
    let p2 = p1 * p1;
    let p3 = p2 * p2;
    let p4 = p3 * p3;
    let p5 = p4 * p4;
    return p5;
}
