// The shader's layout: its override constants (what a pipeline is specialized for), the
// structs shared with Rust, its constants, and every bind group's bindings.
//
// One room of the shader (src/gpu/shader.rs joins the rooms, in its stated order, into the one
// module naga sees). Struct layouts are mirrored field for field by the #[repr(C)] *Raw types
// of src/gpu/uniforms.rs; a test reflects the module with naga and compares sizes and offsets.
//
// Each pipeline is specialized (the override constants below; src/gpu/specialize.rs) for its
// scene's lights, its draw's material and its view: llvmpipe runs both sides of every branch
// and cannot unroll a loop over a uniform count, so a branch decided here is code it never
// runs. A specialization only removes code whose result it knows; the equation is unchanged.

// The lights: how many of each kind (the light buffer holds the directional ones first, then
// the point and the spot ones: scene::shading_order), whether any point or spot light has a
// range or an attenuation other than glTF's (0, 0, 1), and which spot cones there are.
override DIRECTIONAL_LIGHTS: u32;
override POINT_LIGHTS: u32;
override SPOT_LIGHTS: u32;
override RANGED_LIGHTS: bool;
override GENERAL_ATTENUATION: bool;
// CONES_LECTURE, CONES_SMOOTH or CONES_BOTH.
override SPOT_CONES: u32;
// The spot lights' maps where they cast: MAPS_ONE_FACE, MAPS_CUBE or MAPS_EITHER (overrides.rs, SpotMaps).
override SPOT_MAPS: u32;
// The material: which textures it has (TEXTURE_* bits), how its coefficients come about
// (KIND_*), its specular model (SPECULAR_*), whether the mesh has vertex colors, and whether it
// has KHR_materials_clearcoat's lobe.
override TEXTURES: u32;
override KIND: u32;
override SPECULAR_MODEL: u32;
override VERTEX_COLOR: bool;
override CLEARCOAT: bool;
// The draw's n_s is one whole number in [1, 1024] (specialize.rs, whole_n_s).
override WHOLE_N_S: bool;
// The view: its tone map (TONEMAP_*) and whether its camera is orthographic.
override TONEMAP: u32;
override ORTHOGRAPHIC: bool;
// What the pass writes (AOV_*): the picture, one term of the equation, or a surface AOV.
override AOV: u32;
// Shadows: 0 where no light of the pass casts, else the filter's comparisons per side (pcf).
override SHADOW_FILTER: u32;

// Per view: written once before each render.
struct ViewUniforms {
    clip_from_world: mat4x4<f32>,
    eye: vec3<f32>,
    // 2^EV, the view's exposure.
    exposure: f32,
    // V = -view_forward everywhere for an orthographic camera.
    view_forward: vec3<f32>,
    // 0, always; its value is the one thing about it the compiler cannot know (opaque).
    opaque_zero: u32,
    // I_La, the scene's ambient intensity.
    ambient: vec3<f32>,
    _pad1: f32,
    // The image's size in pixels, and the sizes of points and lines in pixels.
    viewport: vec2<f32>,
    point_size: f32,
    line_width: f32,
}

// One face of a light's shadow maps (ShadowFaceRaw in Rust).
struct ShadowFace {
    clip_from_world: mat4x4<f32>,
    // Its inverse: a receiver's plane into the map's clip space.
    world_from_clip: mat4x4<f32>,
    // Where it looks; a perspective face's distance is measured along it.
    axis: vec3<f32>,
    // An orthographic face's texel in world units; a perspective one's at distance 1.
    texel: f32,
    // 1 for a perspective face.
    perspective: u32,
    // Its layer of shadow_maps.
    layer: u32,
    _pad0: u32,
    _pad1: u32,
}

// A light's maps: none (faces 0), one face, or a cube of six (ShadowLightRaw in Rust).
struct ShadowLight {
    // The light's position (a cube's center).
    eye: vec3<f32>,
    // Its first map's layer (its record's index in Shadows.faces).
    first_face: u32,
    // A cube's depth, (a, b): ndc.z = (b - a m) / m at distance m along a face's axis.
    cube_depth: vec2<f32>,
    // A cube's texel at distance 1 (its faces are 90 degrees).
    cube_texel: f32,
    // Which maps it has: 0 none; ONE_FACE_MAP one; else a cube's faces that have one, bit k
    // for face k (the others no caster reaches: they read as the far plane, 0).
    faces: u32,
}

// A pass's shadows: the bias in texels, the maps' side, each light's maps (in shading order)
// and the faces (ShadowsRaw in Rust).
struct Shadows {
    bias_constant: f32,
    bias_slope: f32,
    bias_normal: f32,
    map_size: f32,
    lights: array<ShadowLight, MAX_LIGHTS>,
    faces: array<ShadowFace, MAX_SHADOW_FACES>,
}

// A plain material: no textures and no vertex colors, so its coefficients are the same at
// every surface point and are worked out once, on the CPU (shading::coefficients).
struct PlainMaterial {
    k_e: vec3<f32>,
    n_s: f32,
    k_a: vec3<f32>,
    // SPECULAR_BLINN_PHONG or SPECULAR_PHONG.
    model: u32,
    k_d: vec3<f32>,
    // 1 for KHR_materials_unlit: I = k_e.
    unlit: u32,
    k_s: vec3<f32>,
    // The alpha written: the base color's alpha for BLEND, else 1.
    alpha: f32,
}

struct Instance {
    world_from_model: mat4x4<f32>,
    // Inverse-transpose of the upper 3x3 of world_from_model.
    normal_from_model: mat3x3<f32>,
    // -1 where world_from_model mirrors (the bitangent's sign flips with it), else 1.
    tangent_sign: f32,
    // Its index in the scene's instances, and its material's (the instance and material AOVs).
    instance_index: u32,
    material_index: u32,
    _pad0: f32,
    // Its mesh's material's coefficients, for a plain draw (unless the pipeline bakes them in).
    plain: PlainMaterial,
}

// One texture of a material: which texture coordinates, and KHR_texture_transform's matrix as
// two rows (u' = dot(row0.xyz, (u, v, 1)), v' = dot(row1.xyz, (u, v, 1))).
struct TextureSlot {
    row0: vec4<f32>,
    row1: vec4<f32>,
    tex_coord: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Material {
    k_e: vec3<f32>,
    n_s: f32,
    k_a: vec3<f32>,
    // SPECULAR_BLINN_PHONG or SPECULAR_PHONG.
    model: u32,
    k_d: vec3<f32>,
    alpha: f32,
    k_s: vec3<f32>,
    // ALPHA_OPAQUE, ALPHA_MASK or ALPHA_BLEND.
    alpha_mode: u32,
    // glTF's factors, for a converted material (converted = 1; KIND says which model): the base
    // color factor, or a specular-glossiness material's diffuseFactor.rgb.
    base_color: vec3<f32>,
    metallic: f32,
    roughness: f32,
    converted: u32,
    alpha_cutoff: f32,
    // For a converted material, which coefficients are stated instead (STATED_* bits).
    stated: u32,
    // glTF's normalTexture.scale and occlusionTexture.strength.
    normal_scale: f32,
    occlusion_strength: f32,
    // 1 for KHR_materials_unlit: I = base color.
    unlit: u32,
    // 1 where the material has a normal texture (and its meshes have tangents).
    normal_mapped: u32,
    // KHR_materials_pbrSpecularGlossiness's specularFactor and glossinessFactor
    // (KIND_SPECULAR_GLOSSINESS; its diffuseFactor is base_color).
    specular: vec3<f32>,
    glossiness: f32,
    // KHR_materials_specular's specularColorFactor and specularFactor and KHR_materials_ior's
    // ior, for a metallic-roughness material with either extension (dielectric = 1).
    specular_color: vec3<f32>,
    specular_weight: f32,
    ior: f32,
    dielectric: u32,
    // KHR_materials_clearcoat's clearcoatFactor, clearcoatRoughnessFactor and
    // clearcoatNormalTexture.scale (CLEARCOAT says whether the material has one).
    clearcoat_factor: f32,
    clearcoat_roughness: f32,
    clearcoat_normal_scale: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    base_texture: TextureSlot,
    metallic_roughness_texture: TextureSlot,
    emissive_texture: TextureSlot,
    normal_texture: TextureSlot,
    occlusion_texture: TextureSlot,
    clearcoat_texture: TextureSlot,
    clearcoat_roughness_texture: TextureSlot,
    clearcoat_normal_texture: TextureSlot,
    specular_texture: TextureSlot,
    specular_color_texture: TextureSlot,
}

struct Light {
    position: vec3<f32>,
    // glTF's range; 0 means none.
    range: f32,
    // Directional: where the light travels. Spot: the axis S.
    direction: vec3<f32>,
    exponent: f32,
    // I_L.
    intensity: vec3<f32>,
    // Spot: cos of the lecture's cutoff beta, or of glTF's outer cone.
    cos_outer: f32,
    // (a, b, c) of 1 / (a + b r + c r^2).
    attenuation: vec3<f32>,
    cos_inner: f32,
    // CONE_LECTURE or CONE_SMOOTH.
    cone: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

const SPECULAR_BLINN_PHONG: u32 = 0u;
const SPECULAR_PHONG: u32 = 1u;
const CONES_LECTURE: u32 = 0u;
const CONES_SMOOTH: u32 = 1u;
const CONES_BOTH: u32 = 2u;
const TEXTURE_BASE: u32 = 1u;
const TEXTURE_METALLIC_ROUGHNESS: u32 = 2u;
const TEXTURE_EMISSIVE: u32 = 4u;
const TEXTURE_NORMAL: u32 = 8u;
const TEXTURE_OCCLUSION: u32 = 16u;
const TEXTURE_CLEARCOAT: u32 = 32u;
const TEXTURE_CLEARCOAT_ROUGHNESS: u32 = 64u;
const TEXTURE_CLEARCOAT_NORMAL: u32 = 128u;
const TEXTURE_SPECULAR: u32 = 256u;
const TEXTURE_SPECULAR_COLOR: u32 = 512u;
// The stated constants times what the textures say; the metallic-roughness conversion per
// fragment; KHR_materials_unlit; the specular-glossiness conversion per fragment.
const KIND_CONSTANT: u32 = 0u;
const KIND_CONVERTED: u32 = 1u;
const KIND_UNLIT: u32 = 2u;
const KIND_SPECULAR_GLOSSINESS: u32 = 3u;
const CONE_LECTURE: u32 = 0u;
const CONE_SMOOTH: u32 = 1u;
const ALPHA_OPAQUE: u32 = 0u;
const ALPHA_MASK: u32 = 1u;
const ALPHA_BLEND: u32 = 2u;
const TONEMAP_NONE: u32 = 0u;
const TONEMAP_ACES: u32 = 1u;
const TONEMAP_KHRONOS_NEUTRAL: u32 = 2u;
// The picture; the terms of its sum (before exposure); the surface at the pixel center.
const AOV_COLOR: u32 = 0u;
const AOV_EMISSIVE: u32 = 1u;
const AOV_AMBIENT: u32 = 2u;
const AOV_DIFFUSE: u32 = 3u;
const AOV_SPECULAR: u32 = 4u;
const AOV_DEPTH: u32 = 5u;
const AOV_NORMAL: u32 = 6u;
const AOV_POSITION: u32 = 7u;
const AOV_INSTANCE: u32 = 8u;
const AOV_MATERIAL: u32 = 9u;
const AOV_SHADOW: u32 = 10u;
const STATED_K_A: u32 = 1u;
const STATED_K_D: u32 = 2u;
const STATED_K_S: u32 = 4u;
const STATED_N_S: u32 = 8u;
// n_s range of the roughness conversion (N_S_RANGE in Rust).
const N_S_MIN: f32 = 1.0;
const N_S_MAX: f32 = 1024.0;
// The clearcoat's F0: k_c = CLEARCOAT_F0 * clearcoatFactor (CLEARCOAT_F0 in Rust).
const CLEARCOAT_F0: f32 = 0.04;
// The most lights a scene may have on the GPU (MAX_LIGHTS in Rust): 40 KiB of uniforms.
const MAX_LIGHTS: u32 = 512u;
// The most shadow map faces a pass reads (MAX_SHADOW_FACES in Rust): a cube is six.
const MAX_SHADOW_FACES: u32 = 256u;
// ShadowLight.faces of a light with one map (ONE_FACE_MAP in Rust); a cube's are bits 0 to 5.
const ONE_FACE_MAP: u32 = 64u;
// The largest change of a receiver plane's map depth per texel (MAX_RECEIVER_SLOPE in Rust).
const MAX_RECEIVER_SLOPE: f32 = 0.01;

// Uniform buffers only: lavapipe reads a storage buffer with a bounds check per lane, where a
// uniform costs one load per draw.
@group(0) @binding(0) var<uniform> view: ViewUniforms;
// This draw's instance (a dynamic offset into every instance's record).
@group(0) @binding(1) var<uniform> instance: Instance;
@group(0) @binding(2) var<uniform> lights: array<Light, MAX_LIGHTS>;
// The lights' shadow maps (src/shadow.rs): every face a layer, depth reversed (0: no caster).
@group(0) @binding(3) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(4) var<uniform> shadows: Shadows;
// Nearest, clamped to the edge: shading.wgsl's pcf gathers the maps' texels four at a time.
@group(0) @binding(5) var shadow_sampler: sampler;

// A baked value as the code computes with it: its bits xor the view's zero word, which the
// compiler cannot know. With a constant, the driver's compiler folds and reassociates (it moves
// a constant intensity up a chain of products, turns pow(x, 2) into x * x): other roundings,
// other bytes than the generic pipeline's, which reads the same value from a buffer. With
// `opaque`, both do the same arithmetic in the same order, and only the loads differ.
fn opaque(x: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) ^ view.opaque_zero);
}

fn opaque3(x: vec3<f32>) -> vec3<f32> {
    return bitcast<vec3<f32>>(bitcast<vec3<u32>>(x) ^ vec3<u32>(view.opaque_zero));
}

// Per material (a bind group each); a 1x1 white texture stands in for an absent one.
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_texture: texture_2d<f32>;
@group(1) @binding(2) var base_sampler: sampler;
@group(1) @binding(3) var metallic_roughness_texture: texture_2d<f32>;
@group(1) @binding(4) var metallic_roughness_sampler: sampler;
@group(1) @binding(5) var emissive_texture: texture_2d<f32>;
@group(1) @binding(6) var emissive_sampler: sampler;
@group(1) @binding(7) var normal_texture: texture_2d<f32>;
@group(1) @binding(8) var normal_sampler: sampler;
@group(1) @binding(9) var occlusion_texture: texture_2d<f32>;
@group(1) @binding(10) var occlusion_sampler: sampler;
@group(1) @binding(11) var clearcoat_texture: texture_2d<f32>;
@group(1) @binding(12) var clearcoat_sampler: sampler;
@group(1) @binding(13) var clearcoat_roughness_texture: texture_2d<f32>;
@group(1) @binding(14) var clearcoat_roughness_sampler: sampler;
@group(1) @binding(15) var clearcoat_normal_texture: texture_2d<f32>;
@group(1) @binding(16) var clearcoat_normal_sampler: sampler;
@group(1) @binding(17) var specular_texture: texture_2d<f32>;
@group(1) @binding(18) var specular_sampler: sampler;
@group(1) @binding(19) var specular_color_texture: texture_2d<f32>;
@group(1) @binding(20) var specular_color_sampler: sampler;

// Points and lines (points_lines.wgsl): their vertices and indices are pulled from the mesh's
// buffers, since a segment's corner needs both ends.
@group(2) @binding(0) var<storage, read> pulled_vertices: array<f32>;
@group(2) @binding(1) var<storage, read> pulled_indices: array<u32>;
// A flow's pass: each vertex's world position at the other moment (else unread).
@group(2) @binding(2) var<storage, read> pulled_moved: array<f32>;

// src/gpu/pipeline.rs, VertexRaw: 18 floats.
const VERTEX_FLOATS: u32 = 18u;
