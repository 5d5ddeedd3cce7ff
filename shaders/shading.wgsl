// The shading equation of docs/shading.md ("The equation") on the GPU, term by term.
//
// Twin of src/shading.rs: the same functions in the same order, with the same names and the
// same operations. Change one, change both.
//
//   I = k_e + k_a * I_La + sum_j s_j * I_L,j * B_j * [ k_d (N.L_j) + k_s * spec_j ]
//
// B_j = 1 where N.L_j > 0; a material with KHR_materials_clearcoat adds its second lobe after
// the sum (clearcoat_sum). Every power is taken only of a positive base (positive_pow): WGSL's
// pow is undefined for a base <= 0, and lavapipe returns NaN there.
//
// One room of the shader (src/gpu/shader.rs): the equation, from what the textures say at a
// surface point to what the pass writes there, the shadow maps' visibility included. The
// fragment room samples the surface (fragment.wgsl); a test holds this room's functions in
// shading.rs's order, with the functions either side has alone.

struct SurfaceSamples {
    // Base color texture x COLOR_0, linear RGBA.
    base: vec4<f32>,
    // The metallicRoughness texture's (roughness, metallic): its G and B channels.
    roughness_metallic: vec2<f32>,
    // The same slot's texel whole, for a specular-glossiness material: specular RGB, glossiness A.
    specular_glossiness: vec4<f32>,
    // Emissive texture, linear RGB.
    emissive: vec3<f32>,
    // The occlusion texture's red channel.
    occlusion: f32,
    // The normal texture's RGB.
    normal: vec3<f32>,
    // The clearcoat texture's red channel.
    clearcoat: f32,
    // The clearcoat roughness texture's green channel.
    clearcoat_roughness: f32,
    // The clearcoat normal texture's RGB.
    clearcoat_normal: vec3<f32>,
    // KHR_materials_specular's specularTexture's alpha and specularColorTexture's RGB.
    specular: f32,
    specular_color: vec3<f32>,
}

// ao = 1 + strength (o - 1)
fn occlusion(o: f32, strength: f32) -> f32 {
    return 1.0 + strength * (o - 1.0);
}

// The material's coefficients at one surface point, and its alpha.
struct Coefficients {
    k_e: vec3<f32>,
    k_a: vec3<f32>,
    k_d: vec3<f32>,
    k_s: vec3<f32>,
    n_s: f32,
    alpha: f32,
}

// n_s = clamp(2 / roughness^4 - 2, 1, 1024)
fn n_s_from_roughness(roughness: f32) -> f32 {
    let r = clamp(roughness, 0.0, 1.0);
    let r4 = r * r * r * r;
    if r4 > 0.0 {
        return clamp(2.0 / r4 - 2.0, N_S_MIN, N_S_MAX);
    }
    return N_S_MAX;
}

// What a metallic-roughness material's dielectric part reflects: F0, and the share of its
// diffuse reflectance it keeps.
struct DielectricSpecular {
    f0: vec3<f32>,
    diffuse_share: f32,
}

// Core glTF's dielectric, for a material with neither extension: F0 = 0.04, k_d not scaled.
const GLTF_DIELECTRIC = DielectricSpecular(vec3<f32>(0.04), 1.0);

// KHR_materials_specular and KHR_materials_ior:
//   f0 = min(((ior - 1) / (ior + 1))^2 specularColor, 1); F0 = specular f0;
//   share = 1 - specular max(f0)
fn dielectric_specular(ior: f32, specular: f32, specular_color: vec3<f32>) -> DielectricSpecular {
    let r = (ior - 1.0) / (ior + 1.0);
    let f0 = min(r * r * specular_color, vec3<f32>(1.0));
    return DielectricSpecular(specular * f0, 1.0 - specular * max(f0.r, max(f0.g, f0.b)));
}

// k_d = base (1 - metallic) share, k_s = mix(F0, base, metallic), n_s = n_s(roughness);
// k_a = min(k_d + k_s, 1)
fn blinn_phong_from_metallic_roughness(base: vec3<f32>, metallic: f32, roughness: f32, dielectric: DielectricSpecular) -> Coefficients {
    let m = clamp(metallic, 0.0, 1.0);
    let k_d = base * (1.0 - m) * dielectric.diffuse_share;
    let k_s = dielectric.f0 * (1.0 - m) + base * m;
    return Coefficients(vec3<f32>(0.0), min(k_d + k_s, vec3<f32>(1.0)), k_d, k_s, n_s_from_roughness(roughness), 1.0);
}

// k_d = diffuse (1 - max(S)), k_s = S, n_s = n_s(1 - glossiness); k_a = min(k_d + k_s, 1)
fn blinn_phong_from_specular_glossiness(diffuse: vec3<f32>, specular: vec3<f32>, glossiness: f32) -> Coefficients {
    let k_s = clamp(specular, vec3<f32>(0.0), vec3<f32>(1.0));
    let k_d = diffuse * (1.0 - max(k_s.r, max(k_s.g, k_s.b)));
    let roughness = 1.0 - clamp(glossiness, 0.0, 1.0);
    return Coefficients(vec3<f32>(0.0), min(k_d + k_s, vec3<f32>(1.0)), k_d, k_s, n_s_from_roughness(roughness), 1.0);
}

// The constants times what the textures and vertex color say, or, for a converted material
// (metallic-roughness or specular-glossiness), the conversion of its factors times them.
// Occlusion darkens k_a alone; an unlit material is k_e = base color and nothing else.
fn coefficients(material: Material, samples: SurfaceSamples) -> Coefficients {
    let base = samples.base.rgb;
    let alpha = material.alpha * samples.base.a;
    if KIND == KIND_UNLIT {
        let factor = select(material.k_d, material.base_color, material.converted == 1u);
        return Coefficients(factor * base, vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), 1.0, alpha);
    }
    let k_e = material.k_e * samples.emissive;
    let ao = occlusion(samples.occlusion, material.occlusion_strength);
    var c: Coefficients;
    if KIND == KIND_CONVERTED || KIND == KIND_SPECULAR_GLOSSINESS {
        if KIND == KIND_CONVERTED {
            let roughness = material.roughness * samples.roughness_metallic.x;
            let metallic = material.metallic * samples.roughness_metallic.y;
            var dielectric = GLTF_DIELECTRIC;
            if material.dielectric == 1u {
                // KHR_materials_specular's textures scale its factors before the dielectric's F0.
                let specular = material.specular_weight * samples.specular;
                dielectric = dielectric_specular(material.ior, specular, material.specular_color * samples.specular_color);
            }
            c = blinn_phong_from_metallic_roughness(material.base_color * base, metallic, roughness, dielectric);
        } else {
            let specular = material.specular * samples.specular_glossiness.rgb;
            let glossiness = material.glossiness * samples.specular_glossiness.a;
            c = blinn_phong_from_specular_glossiness(material.base_color * base, specular, glossiness);
        }
        c.k_e = k_e;
        c.alpha = alpha;
        // Stated coefficients win over the conversion (docs/shading.md, "The lecture's parameters").
        if (material.stated & STATED_K_A) != 0u {
            c.k_a = material.k_a * base;
        }
        if (material.stated & STATED_K_D) != 0u {
            c.k_d = material.k_d * base;
        }
        if (material.stated & STATED_K_S) != 0u {
            c.k_s = material.k_s;
        }
        if (material.stated & STATED_N_S) != 0u {
            c.n_s = material.n_s;
        }
    } else {
        c = Coefficients(k_e, material.k_a * base, material.k_d * base, material.k_s, material.n_s, alpha);
    }
    c.k_a = c.k_a * ao;
    return c;
}

// KHR_materials_clearcoat's coefficients at one surface point: the second lobe's reflectance
// and exponent.
struct ClearcoatCoefficients {
    k_c: f32,
    n_c: f32,
}

// k_c = 0.04 clearcoat texture.r, n_c = n_s(clearcoatRoughness texture.g)
fn clearcoat_coefficients(material: Material, samples: SurfaceSamples) -> ClearcoatCoefficients {
    let k_c = CLEARCOAT_F0 * material.clearcoat_factor * samples.clearcoat;
    let n_c = n_s_from_roughness(material.clearcoat_roughness * samples.clearcoat_roughness);
    return ClearcoatCoefficients(k_c, n_c);
}

// The shading normal of a normal-mapped surface:
//   T = normalize(T - (N_g.T) N_g), B = cross(N_g, T) w,
//   n = (2 texel - 1) * (scale, scale, 1), N = normalize(n.x T + n.y B + n.z N_g);
// N_g where the tangent is parallel to it or the result has no length.
fn mapped_normal(n_g: vec3<f32>, tangent: vec4<f32>, texel: vec3<f32>, scale: f32) -> vec3<f32> {
    let t = tangent.xyz - n_g * dot(n_g, tangent.xyz);
    let len = length(t);
    // Also where the length is NaN (a degenerate tangent).
    if len != len || len <= 0.0 {
        return n_g;
    }
    let t_unit = t / len;
    let b = cross(n_g, t_unit) * tangent.w;
    let n = (2.0 * texel - vec3<f32>(1.0)) * vec3<f32>(scale, scale, 1.0);
    let mapped = n.x * t_unit + n.y * b + n.z * n_g;
    let mapped_len = length(mapped);
    if mapped_len > 0.0 {
        return mapped / mapped_len;
    }
    return n_g;
}

// k_e
fn emissive(k_e: vec3<f32>) -> vec3<f32> {
    return k_e;
}

// k_a * I_La
fn ambient(k_a: vec3<f32>, i_la: vec3<f32>) -> vec3<f32> {
    return k_a * i_la;
}

// k_d (N.L), for N.L > 0 (the caller applies B)
fn diffuse(k_d: vec3<f32>, n_dot_l: f32) -> vec3<f32> {
    return k_d * n_dot_l;
}

// (x)_+^e: x^e for x > 0, else 0; defined for e = 0 too.
fn positive_pow(x: f32, e: f32) -> f32 {
    if x > 0.0 {
        return pow(x, e);
    }
    return 0.0;
}

// H = normalize(L + V); zero if they cancel. (A multiply by 1/|L + V| rather than three
// divides: llvmpipe divides at a fraction of the rate it multiplies.)
fn halfway(l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let sum = l + v;
    let len2 = dot(sum, sum);
    if len2 > 0.0 {
        return sum * inverseSqrt(len2);
    }
    return vec3<f32>(0.0);
}

// N.H, the cosine Blinn-Phong raises to n_s (Blinn 1977)
fn blinn_phong_cosine(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    return dot(n, halfway(l, v));
}

// R.V, the cosine Phong raises to n_s; R = 2 (N.L) N - L (Phong 1975)
fn phong_cosine(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    let r = 2.0 * dot(n, l) * n - l;
    return dot(r, v);
}

// x^n for a whole n in [1, 1024]: the product of x^(2^k) over the bits k of n, in increasing
// k. A bit that is clear multiplies by 1, exactly, so a pipeline that knows n (a baked
// material's: BAKED_WHOLE_N_S) does only its set bits' multiplies and gets the same bits as one
// that reads n. Fewer operations than pow's exp2(n log2 x) either way. (GPU only: the
// reference takes powf, within the suite's tolerance.)
fn whole_power(x: f32, n: u32) -> f32 {
    var p = x;
    var power = select(1.0, p, (n & 1u) != 0u);
    for (var k = 1u; k <= 10u; k++) {
        p = p * p;
        power = power * select(1.0, p, ((n >> k) & 1u) != 0u);
    }
    return power;
}

// spec = (N.H)_+^n_s or (R.V)_+^n_s: the model's cosine, then one power.
fn specular(model: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, n_s: f32) -> f32 {
    var cosine: f32;
    if model == SPECULAR_PHONG {
        cosine = phong_cosine(n, l, v);
    } else {
        cosine = blinn_phong_cosine(n, l, v);
    }
    if WHOLE_N_S {
        let whole = select(u32(n_s), BAKED_WHOLE_N_S, BAKED_MATERIAL);
        return select(0.0, whole_power(cosine, whole), cosine > 0.0);
    }
    return positive_pow(cosine, n_s);
}

// 1 / (a + b r + c r^2)
fn attenuation(abc: vec3<f32>, r: f32) -> f32 {
    return 1.0 / (abc.x + abc.y * r + abc.z * r * r);
}

// clamp(1 - (r / range)^4, 0, 1)^2; 1 without a range (range = 0).
fn range_window(r: f32, range: f32) -> f32 {
    if range > 0.0 {
        let q = r / range;
        let w = clamp(1.0 - q * q * q * q, 0.0, 1.0);
        return w * w;
    }
    return 1.0;
}

// (cos alpha)_+^e if cos alpha >= cos beta, else 0
fn spot_lecture(cos_alpha: f32, cos_cutoff: f32, exponent: f32) -> f32 {
    if cos_alpha >= cos_cutoff {
        return positive_pow(cos_alpha, exponent);
    }
    return 0.0;
}

// t = clamp((cos alpha - cos outer) / max(cos inner - cos outer, 0.001), 0, 1); t^2
fn spot_smooth(cos_alpha: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let scale = 1.0 / max(cos_inner - cos_outer, 0.001);
    let t = clamp((cos_alpha - cos_outer) * scale, 0.0, 1.0);
    return t * t;
}

struct LightSample {
    // L_j, unit, towards the light.
    l: vec3<f32>,
    // s_j
    s: f32,
}

// The light samples take the whole record, where Rust's take the fields of their kind.
fn directional_sample(light: Light) -> LightSample {
    return LightSample(-light.direction, 1.0);
}

// s_j's distance falloff: attenuation times the range window. With no light of the scene
// ranged, the window is 1; with every attenuation glTF's (0, 0, 1), it is 1 / r^2 exactly.
fn falloff(light: Light, r: f32) -> f32 {
    var s = 1.0 / (r * r);
    if GENERAL_ATTENUATION {
        s = attenuation(light.attenuation, r);
    }
    if RANGED_LIGHTS {
        s *= range_window(r, light.range);
    }
    return s;
}

// L = (Q - P) / r with 1/r once, r = |Q - P|.
fn point_sample(light: Light, p: vec3<f32>) -> LightSample {
    let to_light = light.position - p;
    let r2 = dot(to_light, to_light);
    let inv_r = inverseSqrt(r2);
    return LightSample(to_light * inv_r, falloff(light, r2 * inv_r));
}

fn spot_sample(light: Light, p: vec3<f32>) -> LightSample {
    let to_light = light.position - p;
    let r2 = dot(to_light, to_light);
    let inv_r = inverseSqrt(r2);
    let r = r2 * inv_r;
    let l = to_light * inv_r;
    let cos_alpha = dot(-l, light.direction);
    let lecture = SPOT_CONES == CONES_LECTURE || (SPOT_CONES == CONES_BOTH && light.cone == CONE_LECTURE);
    var spot: f32;
    if lecture {
        spot = spot_lecture(cos_alpha, light.cos_outer, light.exponent);
    } else {
        spot = spot_smooth(cos_alpha, light.cos_inner, light.cos_outer);
    }
    return LightSample(l, spot * falloff(light, r));
}

// A light's sample with its visibility V_j: s_j * V_j, and L_j as it is (V_j = 1: no shadow).
fn shadowed(sample: LightSample, v_j: f32) -> LightSample {
    return LightSample(sample.l, sample.s * v_j);
}

// Which maps visibility may find for a light of a kind: a directional light's are one face, a
// point light's a cube, a spot light's either (a cube past MAX_SPOT_MAP_HALF_ANGLE), or the
// scene's SPOT_MAPS where its spots are all of one way. Every call names its kind, so the
// compiler drops the other way's code, which llvmpipe would run masked.
const MAPS_ONE_FACE: u32 = 1u;
const MAPS_CUBE: u32 = 6u;
const MAPS_EITHER: u32 = 0u;

// shadowed(sample, V_j) where light j reaches the side n faces (s_j > 0 and N.L_j > 0), the
// sample as it is elsewhere: there the term is 0 whatever V_j, so its maps are not read.
fn shadowed_where_lit(j: u32, maps: u32, sample: LightSample, n: vec3<f32>, p: vec3<f32>, n_g: vec3<f32>) -> LightSample {
    if sample.s > 0.0 && dot(n, sample.l) > 0.0 {
        return shadowed(sample, visibility(j, maps, p, n_g, sample.l));
    }
    return sample;
}

// P' = P + texel * (b_c L + b_n sin theta N_g), cos theta = clamp(N_g.L, 0, 1)
fn shadow_biased(p: vec3<f32>, n_g: vec3<f32>, l: vec3<f32>, texel: f32) -> vec3<f32> {
    let cos_theta = clamp(dot(n_g, l), 0.0, 1.0);
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return p + (l * shadows.bias_constant + n_g * (shadows.bias_normal * sin_theta)) * texel;
}

// One rate of receiver_slope: k / c per NDC unit, times 2 / size per texel, at most
// MAX_RECEIVER_SLOPE; 0 where c is 0.
fn slope_rate(k: f32, c: f32, per_texel: f32) -> f32 {
    return select(0.0, clamp(k / c * per_texel, -MAX_RECEIVER_SLOPE, MAX_RECEIVER_SLOPE), c != 0.0);
}

// (a, b, c, d) = world_from_clip^T (N_g, -N_g.P'): the receiver's plane in the map's clip space
fn receiver_slope(world_from_clip: mat4x4<f32>, p: vec3<f32>, n_g: vec3<f32>, size: f32) -> vec2<f32> {
    let plane = vec4<f32>(n_g, -dot(n_g, p));
    return plane_slope(dot(world_from_clip[0], plane), dot(world_from_clip[1], plane), dot(world_from_clip[2], plane), size);
}

// dz/du = -(a / c) 2 / size, dz/dv = (b / c) 2 / size of the plane a x + b y + c z + d = 0 in clip space
fn plane_slope(a: f32, b: f32, c: f32, size: f32) -> vec2<f32> {
    let per_texel = 2.0 / size;
    return vec2<f32>(-slope_rate(a, c, per_texel), slope_rate(b, c, per_texel));
}

// The filter's weight of texel column (or row) i of SHADOW_FILTER + 1, f the samples' fraction.
fn pcf_weight(i: u32, f: f32) -> f32 {
    if i == 0u {
        return 1.0 - f;
    } else if i == SHADOW_FILTER {
        return f;
    }
    return 1.0;
}

// The row sum of texel i of a row: wx_i where d_ij >= the stored depth, 0 past the filter.
fn pcf_tap(i: u32, f: f32, d_ij: f32, stored: f32) -> f32 {
    return select(0.0, pcf_weight(i, f), i <= SHADOW_FILTER && d_ij >= stored);
}

// V = sum_ij wx_i wy_j [d_ij >= stored(x0 + i, y0 + j)] / filter^2 about map point uv (texels),
// d_ij = d + s_u (x0 + i + 1/2 - u) + s_v (y0 + j + 1/2 - v) + b_s (|s_u| + |s_v|)
//
// The texels are read four at a time: textureGather at the shared corner of the 2x2 block whose
// top-left texel is (x, y) gives (x, y + 1), (x + 1, y + 1), (x + 1, y), (x, y) in .xyzw (the
// corner is half a texel from every boundary, so no rounding picks another block; the sampler
// clamps to the edge as the indices are clamped). Rows j and j + 1 are summed side by side,
// each in the order of i, as one row at a time would be.
fn pcf(uv: vec2<f32>, d: f32, slope: vec2<f32>, layer: u32) -> f32 {
    // A face with no map (NO_LAYER) reads as the far plane, 0, as its cleared map would.
    let drawn = layer != NO_LAYER;
    let t = uv - vec2<f32>(f32(SHADOW_FILTER) * 0.5);
    let origin = floor(t);
    let f = t - origin;
    let nearer = d + shadows.bias_slope * (abs(slope.x) + abs(slope.y));
    var lit = 0.0;
    for (var j = 0u; j <= SHADOW_FILTER; j += 2u) {
        var row = 0.0;
        var next = 0.0;
        let dv = origin.y + f32(j) + 0.5 - uv.y;
        let dv_next = origin.y + f32(j + 1u) + 0.5 - uv.y;
        for (var i = 0u; i <= SHADOW_FILTER; i += 2u) {
            let du = origin.x + f32(i) + 0.5 - uv.x;
            let du_next = origin.x + f32(i + 1u) + 0.5 - uv.x;
            // Clamped to [-1, size - 1]: the same texels, and a corner the sampler can hold.
            let corner = clamp(origin + vec2<f32>(f32(i), f32(j)), vec2<f32>(-1.0), vec2<f32>(shadows.map_size - 1.0));
            let gathered = textureGather(shadow_maps, shadow_sampler, (corner + 1.0) / shadows.map_size, select(0u, layer, drawn));
            let texels = select(vec4<f32>(0.0), gathered, drawn);
            row += pcf_tap(i, f.x, nearer + slope.x * du + slope.y * dv, texels.w);
            row += pcf_tap(i + 1u, f.x, nearer + slope.x * du_next + slope.y * dv, texels.z);
            next += pcf_tap(i, f.x, nearer + slope.x * du + slope.y * dv_next, texels.x);
            next += pcf_tap(i + 1u, f.x, nearer + slope.x * du_next + slope.y * dv_next, texels.y);
        }
        lit += row * pcf_weight(j, f.y);
        if j + 1u <= SHADOW_FILTER {
            lit += next * pcf_weight(j + 1u, f.y);
        }
    }
    return lit / f32(SHADOW_FILTER * SHADOW_FILTER);
}

// The face of a cube that d (from the light) looks through: +X, -X, +Y, -Y, +Z, -Z as 0..5.
fn cube_face(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        return select(0u, 1u, d.x < 0.0);
    } else if a.y >= a.z {
        return select(2u, 3u, d.y < 0.0);
    }
    return select(4u, 5u, d.z < 0.0);
}

// The coordinates of v along cube face `face`'s right, up and axis (v.r, v.u, v.a): the face's
// view, whose axes are signed unit vectors (Rust's cube_coordinates, src/shadow.rs, holds them
// to the faces' matrices).
fn cube_coordinates(face: u32, v: vec3<f32>) -> vec3<f32> {
    let s = select(1.0, -1.0, (face & 1u) == 1u);
    if face < 2u {
        return vec3<f32>(s * v.z, v.y, s * v.x);
    } else if face < 4u {
        return vec3<f32>(s * v.x, v.z, s * v.y);
    }
    return vec3<f32>(-s * v.x, v.y, s * v.z);
}

// The layer of a face that has no map (a cube's face that no caster reaches).
const NO_LAYER: u32 = 0xffffffffu;

// The layer of face `face` of a cube: the light's first plus its drawn faces before it;
// NO_LAYER where the face itself has no map.
fn cube_layer(light: ShadowLight, face: u32) -> u32 {
    let drawn_before = countOneBits(light.faces & ((1u << face) - 1u));
    return select(NO_LAYER, light.first_face + drawn_before, (light.faces & (1u << face)) != 0u);
}

// Where a receiver falls on a map: (u, v) in texels, its depth there, the depth's slope per
// texel, the layer (NO_LAYER: none), and w (<= 0 behind a perspective map, where nothing is
// shadowed).
struct MapPoint {
    uv: vec2<f32>,
    depth: f32,
    slope: vec2<f32>,
    layer: u32,
    w: f32,
}

// (u, v) = ((x / 2 + 1/2) size, (1/2 - y / 2) size): NDC to texels, their rows top to bottom
fn map_texels(ndc: vec2<f32>) -> vec2<f32> {
    return vec2<f32>((ndc.x * 0.5 + 0.5) * shadows.map_size, (0.5 - ndc.y * 0.5) * shadows.map_size);
}

// P on one face `map` of a light at `eye`: P' (shadow_biased, the face's texel at P) through the
// face's projection, and the receiver's slope through its inverse.
fn on_face(map: ShadowFace, eye: vec3<f32>, p: vec3<f32>, n_g: vec3<f32>, l: vec3<f32>) -> MapPoint {
    var texel = map.texel;
    if map.perspective != 0u {
        texel = map.texel * max(dot(p - eye, map.axis), 0.0);
    }
    let biased = shadow_biased(p, n_g, l, texel);
    let clip = map.clip_from_world * vec4<f32>(biased, 1.0);
    let ndc = clip.xyz / clip.w;
    let slope = receiver_slope(map.world_from_clip, biased, n_g, shadows.map_size);
    return MapPoint(map_texels(ndc.xy), ndc.z, slope, map.layer, clip.w);
}

// P on the face of a cube that P - eye looks through, with no matrix: d = P' - eye along the
// face's axes (cube_coordinates) is (x, y, m), so ndc = (x / m, y / m, (b - a m) / m), and the
// receiver's plane in its clip space has (a, b, c) = (N_g.r, N_g.u, -N_g.d / b).
fn on_cube(light: ShadowLight, p: vec3<f32>, n_g: vec3<f32>, l: vec3<f32>) -> MapPoint {
    let face = cube_face(p - light.eye);
    let texel = light.cube_texel * max(cube_coordinates(face, p - light.eye).z, 0.0);
    let biased = shadow_biased(p, n_g, l, texel);
    let d = cube_coordinates(face, biased - light.eye);
    let ndc = vec3<f32>(d.x / d.z, d.y / d.z, (light.cube_depth.y - light.cube_depth.x * d.z) / d.z);
    let plane = cube_coordinates(face, n_g);
    let slope = plane_slope(plane.x, plane.y, -dot(n_g, biased - light.eye) / light.cube_depth.y, shadows.map_size);
    return MapPoint(map_texels(ndc.xy), ndc.z, slope, cube_layer(light, face), d.z);
}

// V_j of light j (in shading order) at p, normal n_g, towards the light l; 1 without maps.
// `maps` is the light kind's (MAPS_ONE_FACE, MAPS_CUBE or MAPS_EITHER; a spot's, the scene's SPOT_MAPS).
fn visibility(j: u32, maps: u32, p: vec3<f32>, n_g: vec3<f32>, l: vec3<f32>) -> f32 {
    if SHADOW_FILTER == 0u {
        return 1.0;
    }
    let light = shadows.lights[j];
    if light.faces == 0u {
        return 1.0;
    }
    var at: MapPoint;
    if maps == MAPS_CUBE || (maps == MAPS_EITHER && light.faces != ONE_FACE_MAP) {
        at = on_cube(light, p, n_g, l);
    } else {
        at = on_face(shadows.faces[light.first_face], light.eye, p, n_g, l);
    }
    if at.w <= 0.0 {
        return 1.0;
    }
    return pcf(at.uv, clamp(at.depth, 0.0, 1.0), at.slope, at.layer);
}

// sum_j V_j w_j / sum_j w_j over casting lights, w_j = s_j (I_L,j.r + .g + .b) (N.L_j)_+; 1 where none reaches
fn shadow_share(n: vec3<f32>, n_g: vec3<f32>, p: vec3<f32>) -> f32 {
    var arrives = 0.0;
    var total = 0.0;
    let points = DIRECTIONAL_LIGHTS;
    let spots = points + POINT_LIGHTS;
    let end = spots + SPOT_LIGHTS;
    for (var j = 0u; j < end; j++) {
        let light = lights[j];
        var sample: LightSample;
        if j < points {
            sample = directional_sample(light);
        } else if j < spots {
            sample = point_sample(light, p);
        } else {
            sample = spot_sample(light, p);
        }
        let w = sample.s * (light.intensity.x + light.intensity.y + light.intensity.z) * max(dot(n, sample.l), 0.0);
        if shadows.lights[j].faces != 0u {
            total += w;
            arrives += w * visibility(j, MAPS_EITHER, p, n_g, sample.l);
        }
    }
    return select(1.0, arrives / total, total > 0.0);
}

// Whether the pass sums this term (AOV_EMISSIVE ... AOV_SPECULAR): the picture sums all four.
fn keeps(term: u32) -> bool {
    return AOV == AOV_COLOR || AOV == term;
}

// s_j * I_L,j * B_j * [k_d (N.L_j) + k_s * spec_j], of the terms the pass keeps
fn light_term(c: Coefficients, model: u32, n: vec3<f32>, v: vec3<f32>, i_l: vec3<f32>, sample: LightSample) -> vec3<f32> {
    let n_dot_l = dot(n, sample.l);
    // B_j: no light from below the surface, on both terms.
    if n_dot_l > 0.0 {
        var terms = vec3<f32>(0.0);
        if keeps(AOV_DIFFUSE) {
            terms += diffuse(c.k_d, n_dot_l);
        }
        if keeps(AOV_SPECULAR) {
            terms += c.k_s * specular(model, n, sample.l, v, c.n_s);
        }
        return sample.s * i_l * terms;
    }
    return vec3<f32>(0.0);
}

// s_j * I_L,j * B_c,j * k_c * (N_c.H_j)_+^n_c with n = N_c, B_c,j = 1 where N_c.L_j > 0: the
// clearcoat's lobe for one light, part of the specular term; always Blinn's cosine.
fn clearcoat_term(cc: ClearcoatCoefficients, n: vec3<f32>, v: vec3<f32>, i_l: vec3<f32>, sample: LightSample) -> vec3<f32> {
    let n_dot_l = dot(n, sample.l);
    if keeps(AOV_SPECULAR) && n_dot_l > 0.0 {
        let lobe = cc.k_c * positive_pow(blinn_phong_cosine(n, sample.l, v), cc.n_c);
        return sample.s * i_l * lobe;
    }
    return vec3<f32>(0.0);
}

// The clearcoat's lobe summed over the lights, in shade's order (one loop per kind, or the
// baked sum), added after the base layer's equation; n is N_c.
fn clearcoat_sum(cc: ClearcoatCoefficients, n: vec3<f32>, n_g: vec3<f32>, v: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    if BAKED_CLEARCOAT {
        return baked_clearcoat_sum(cc, n, n_g, v, p);
    }
    var sum = vec3<f32>(0.0);
    let points = DIRECTIONAL_LIGHTS;
    let spots = points + POINT_LIGHTS;
    let end = spots + SPOT_LIGHTS;
    for (var j = 0u; j < points; j++) {
        let light = lights[j];
        let sample = directional_sample(light);
        sum += clearcoat_term(cc, n, v, light.intensity, shadowed_where_lit(j, MAPS_ONE_FACE, sample, n, p, n_g));
    }
    for (var j = points; j < spots; j++) {
        let light = lights[j];
        let sample = point_sample(light, p);
        sum += clearcoat_term(cc, n, v, light.intensity, shadowed_where_lit(j, MAPS_CUBE, sample, n, p, n_g));
    }
    for (var j = spots; j < end; j++) {
        let light = lights[j];
        let sample = spot_sample(light, p);
        sum += clearcoat_term(cc, n, v, light.intensity, shadowed_where_lit(j, SPOT_MAPS, sample, n, p, n_g));
    }
    return sum;
}

// I_La: baked, or the view's.
fn ambient_light() -> vec3<f32> {
    if BAKED_AMBIENT {
        return baked_ambient();
    }
    return view.ambient;
}

// One loop per kind of light, where Rust's light_sample asks each light its kind: lavapipe
// would pay for all three kinds on every light. The counts are the pipeline's, so the loops
// unroll where they are short. Baked lights are a generated sum of the same terms instead
// (baked_light_sum, in the #baked block).
fn shade(c: Coefficients, model: u32, n: vec3<f32>, n_g: vec3<f32>, v: vec3<f32>, p: vec3<f32>, i_la: vec3<f32>) -> vec3<f32> {
    var color = vec3<f32>(0.0);
    if keeps(AOV_EMISSIVE) {
        color += emissive(c.k_e);
    }
    if keeps(AOV_AMBIENT) {
        color += ambient(c.k_a, i_la);
    }
    if BAKED_LIGHTS {
        return baked_light_sum(color, c, model, n, n_g, v, p);
    }
    let points = DIRECTIONAL_LIGHTS;
    let spots = points + POINT_LIGHTS;
    let end = spots + SPOT_LIGHTS;
    for (var j = 0u; j < points; j++) {
        let light = lights[j];
        let sample = directional_sample(light);
        color += light_term(c, model, n, v, light.intensity, shadowed_where_lit(j, MAPS_ONE_FACE, sample, n, p, n_g));
    }
    for (var j = points; j < spots; j++) {
        let light = lights[j];
        let sample = point_sample(light, p);
        color += light_term(c, model, n, v, light.intensity, shadowed_where_lit(j, MAPS_CUBE, sample, n, p, n_g));
    }
    for (var j = spots; j < end; j++) {
        let light = lights[j];
        let sample = spot_sample(light, p);
        color += light_term(c, model, n, v, light.intensity, shadowed_where_lit(j, SPOT_MAPS, sample, n, p, n_g));
    }
    return color;
}

// What the pass stores of I: the picture exposed, a term of it as it is.
fn output(i: vec3<f32>) -> vec3<f32> {
    if AOV == AOV_COLOR {
        return exposed(i, view.exposure);
    }
    return i;
}

// out = tonemap(scale * I): the exposure 2^EV, then the tone map; the target's encoding after.
fn exposed(i: vec3<f32>, scale: f32) -> vec3<f32> {
    let x = i * scale;
    var out = x;
    if TONEMAP == TONEMAP_ACES {
        out = vec3<f32>(aces(x.r), aces(x.g), aces(x.b));
    } else if TONEMAP == TONEMAP_KHRONOS_NEUTRAL {
        out = khronos_neutral(x);
    }
    return out;
}

// clamp(x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), 0, 1)
fn aces(x_in: f32) -> f32 {
    let x = max(x_in, 0.0);
    return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

// Khronos PBR Neutral, as src/shading.rs's twin, with both sides of its two tests computed and
// one selected: llvmpipe (Mesa 22.3) aborts the process ("stack smashing detected") drawing the
// general path's fragment shader when a branch of this size follows the light loops (seen on
// every textured Khronos sample with --tonemap khronos-neutral; tests/shading_pixels.rs draws it).
fn khronos_neutral(c_in: vec3<f32>) -> vec3<f32> {
    let start = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = min(c_in.r, min(c_in.g, c_in.b));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    let c = c_in - vec3<f32>(offset);
    let peak = max(c.r, max(c.g, c.b));
    let d = 1.0 - start;
    let new_peak = 1.0 - d * d / (peak + d - start);
    let compressed = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return select(mix(compressed, vec3<f32>(new_peak), g), c, peak < start);
}

// V: towards the eye, or against the view direction for an orthographic camera.
fn view_direction(p: vec3<f32>) -> vec3<f32> {
    if ORTHOGRAPHIC {
        return -view.view_forward;
    }
    return normalize(view.eye - p);
}

// What a pass writes at a surface point: the color it stores (the picture or a term) and its
// alpha, or one of the point's surface AOVs with alpha 1 (the coverage; 0 is the background).
// Depth is along the camera's forward axis, for both projections.
fn written(color: vec3<f32>, alpha: f32, n: vec3<f32>, p: vec3<f32>) -> vec4<f32> {
    if AOV == AOV_DEPTH {
        return vec4<f32>(dot(p - view.eye, view.view_forward), 0.0, 0.0, 1.0);
    } else if AOV == AOV_NORMAL {
        return vec4<f32>(n, 1.0);
    } else if AOV == AOV_POSITION {
        return vec4<f32>(p, 1.0);
    } else if AOV == AOV_INSTANCE {
        return vec4<f32>(f32(instance.instance_index), 0.0, 0.0, 1.0);
    } else if AOV == AOV_MATERIAL {
        return vec4<f32>(f32(instance.material_index), 0.0, 0.0, 1.0);
    }
    return vec4<f32>(color, alpha);
}
