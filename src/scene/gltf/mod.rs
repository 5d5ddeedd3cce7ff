//! glTF 2.0 import: `.gltf` (with external or `data:` buffers) and `.glb`, into a [`Scene`].
//!
//! This is the only code that knows the gltf crate. The crate parses the JSON and checks its
//! indices; our code decides which required extensions halfway supports (the crate's own list
//! refuses valid files), reads every buffer itself (confined to the file's folder, see
//! `source.rs`) and every accessor itself (range-checked, see `accessor.rs`).
//!
//! What is imported, and how:
//! - the default scene (`"scene"`, else the first; with no scenes, every root node), or the one
//!   [`ImportOptions::scene`] names; nodes with TRS or matrix at any depth;
//! - every primitive of mode triangles, strips or fans (points and lines are skipped with a
//!   warning), indexed (u8/u16/u32, widened) or not; POSITION, NORMAL (flat normals where
//!   absent, glTF's rule; zero-length ones repaired with a warning), TEXCOORD_0;
//! - materials through [`Material::from_metallic_roughness`], converted per fragment where
//!   textures or vertex colors vary the base color, metallic or roughness; then
//!   `extras.blinn_phong`: each stated kd, ka, ks or ns wins over the conversion (k_a and k_d still
//!   multiplied by the base color texture and COLOR_0), the others are converted (per fragment
//!   where textures vary them); stating all four makes the material the lecture's alone;
//! - cameras (perspective and orthographic; scale is stripped from their nodes), in the order
//!   of the file's `cameras` array;
//! - KHR_lights_punctual lights at their nodes, pointing down the node's −Z; I_L = color ×
//!   intensity; attenuation (0, 0, 1) unless `extras.blinn_phong.attenuation`; a spot uses glTF's
//!   smooth cone unless `extras.blinn_phong.exponent` selects the lecture's model with
//!   β = outerConeAngle;
//! - I_La from the scene's `extras.blinn_phong.ambient`, else [`defaults::AMBIENT`].
//!
//! - COLOR_0 (vec3 or vec4, float or normalized integers) and TEXCOORD_0/1; base color,
//!   metallic-roughness and emissive textures (PNG or JPEG, in a bufferView, a `data:` URI or a
//!   file beside the glTF) with their samplers and KHR_texture_transform, mip chains built on
//!   import where the sampler filters between levels; alphaMode OPAQUE, MASK and BLEND.
//!
//! Not supported, and reported as warnings rather than drawn wrong in silence: normal and
//! occlusion textures, skins, morph targets, animations, points and lines.

mod accessor;
mod extras;
mod images;
mod source;
mod write;

pub use write::{WriteError, write_gltf};

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::accessor::Dimensions;
use gltf::mesh::Mode;

use super::{
    AlphaMode, Attenuation, Camera, Light, LightKind, Material, MaterialTextures, Mesh, Projection, Scene, SpotCone,
    TextureRef, defaults, texture_transform,
};

/// Required extensions halfway implements. Any other entry of `extensionsRequired` refuses the file.
pub const SUPPORTED_REQUIRED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_mesh_quantization", "KHR_texture_transform"];

/// A glTF file that could not be imported: the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct ImportError {
    /// The glTF file.
    pub path: PathBuf,
    /// What is wrong.
    pub problem: String,
}

/// How to import, and the budgets that keep a small file from taking a large machine.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct ImportOptions {
    /// The scene to import, by index or name; `None` is the file's default scene.
    pub scene: Option<String>,
    /// Let URIs reach files outside the glTF file's folder.
    pub allow_outside: bool,
    /// The largest texture side kept, in texels ([`Self::MAX_TEXTURE_SIZE`] by default). A larger
    /// image is halved (box-filtered, as its mips are) until it fits, with a warning; one more
    /// than twice as large on a side is refused before it is decoded, so a small file that
    /// decompresses to gigabytes (a PNG of 16384² zeros is 782 KB) is an error, not an
    /// allocation.
    pub max_texture_size: u32,
    /// The most bytes all of a file's images may take decoded, as their headers state
    /// ([`Self::MAX_TEXTURE_BYTES`] by default); more is refused before anything is decoded.
    pub max_texture_bytes: u64,
    /// The most triangles the scene may draw, over all its instances ([`Self::MAX_TRIANGLES`]
    /// by default): a file of a few kilobytes can place one large mesh at thousands of nodes.
    pub max_triangles: usize,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            scene: None,
            allow_outside: false,
            max_texture_size: Self::MAX_TEXTURE_SIZE,
            max_texture_bytes: Self::MAX_TEXTURE_BYTES,
            max_triangles: Self::MAX_TRIANGLES,
        }
    }
}

impl ImportOptions {
    /// The default [`Self::max_texture_size`]: 4096 texels, twice the largest texture of the
    /// Khronos samples (2048²), more than a frame of 1024² can show.
    pub const MAX_TEXTURE_SIZE: u32 = 4096;
    /// The default [`Self::max_texture_bytes`]: 2 GiB (the samples' largest, DamagedHelmet,
    /// decodes to 80 MiB).
    pub const MAX_TEXTURE_BYTES: u64 = 2 << 30;
    /// The default [`Self::max_triangles`]: 2²⁸ (268 million; the samples' largest draws 1 M).
    pub const MAX_TRIANGLES: usize = 1 << 28;

    /// The same options with the texture budget `max_side` texels per side (at least 1).
    pub fn with_max_texture_size(mut self, max_side: u32) -> Self {
        self.max_texture_size = max_side.max(1);
        self
    }

    /// The same options for the scene `scene` (an index or a name; `None`: the default scene).
    pub fn with_scene(mut self, scene: Option<String>) -> Self {
        self.scene = scene;
        self
    }

    /// The same options, letting URIs reach outside the file's folder or not.
    pub fn with_allow_outside(mut self, allow: bool) -> Self {
        self.allow_outside = allow;
        self
    }
}

/// An imported scene and what the importer had to say about it.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The scene, validated.
    pub scene: Scene,
    /// Things that were ignored or repaired, one line each.
    pub warnings: Vec<String>,
    /// How many nodes the chosen scene's hierarchy has.
    pub nodes: usize,
}

/// Imports the glTF file at `path`.
pub fn load_gltf(path: impl AsRef<Path>, options: &ImportOptions) -> Result<Imported, ImportError> {
    let path = path.as_ref();
    let err = |problem: String| ImportError { path: path.to_path_buf(), problem };
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read the file: {e}")))?;
    load_gltf_bytes(&bytes, path, options)
}

/// Imports glTF or GLB bytes already in memory (a download, an archive member). `path` says
/// where they came from: errors name it, and relative URIs resolve against its folder as for
/// [`load_gltf`] (the file itself need not exist).
pub fn load_gltf_bytes(bytes: &[u8], path: &Path, options: &ImportOptions) -> Result<Imported, ImportError> {
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    import_slice(bytes, folder, options).map_err(|problem| ImportError { path: path.to_path_buf(), problem })
}

/// Imports glTF or GLB bytes; relative URIs resolve against `folder`. `Err` is the problem,
/// without the file's name.
fn import_slice(bytes: &[u8], folder: &Path, options: &ImportOptions) -> Result<Imported, String> {
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| describe_parse_error(bytes, e))?;
    // Extensions first: a file that needs one halfway lacks is refused by its name, not by the
    // missing data its extension would have supplied.
    let mut warnings = Vec::new();
    check_extensions(&gltf.document, &mut warnings)?;
    validate(&gltf.document)?;
    let buffers = load_buffers(&gltf, folder, options.allow_outside)?;
    let mut importer = Importer {
        doc: &gltf.document,
        folder,
        allow_outside: options.allow_outside,
        max_texture_size: options.max_texture_size,
        buffers,
        images: (0..gltf.document.images().len()).map(|_| None).collect(),
        textures: HashMap::new(),
        warnings,
        scene: Scene::new(),
        meshes: HashMap::new(),
        default_material: None,
        material_warned: vec![false; gltf.document.materials().len()],
        nodes: 0,
    };
    importer.decode_images(options)?;
    importer.materials()?;
    images::add_mips(&mut importer.scene.textures);
    importer.nodes(options.scene.as_deref())?;
    let Importer { scene, mut warnings, nodes, .. } = importer;
    let triangles = scene.triangle_count();
    if triangles > options.max_triangles {
        return Err(format!(
            "the scene draws {triangles} triangles over its instances, more than the budget of {} (ImportOptions::max_triangles)",
            options.max_triangles
        ));
    }
    scene.validate().map_err(|e| e.to_string())?;
    warnings.dedup();
    Ok(Imported { scene, warnings, nodes })
}

fn describe_parse_error(bytes: &[u8], e: gltf::Error) -> String {
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    if bytes.starts_with(b"glTF") {
        format!("not a valid GLB file: {e}")
    } else if first.is_some_and(|b| *b != b'{' && *b != b'[') {
        format!("not a glTF file (neither JSON nor GLB): {e}")
    } else {
        format!("not a valid glTF file: {e}")
    }
}

/// The crate's index and value checks, minus its verdict on extensions (ours is below).
fn validate(doc: &gltf::Document) -> Result<(), String> {
    use gltf::json::validation::{Error, Validate};
    let root = doc.as_json();
    // gltf 1.4's `Image::source` unwraps a missing uri (with no bufferView) and a missing
    // mimeType (with one), and its validation checks neither: refuse both here.
    for (i, image) in root.images.iter().enumerate() {
        match (&image.uri, &image.buffer_view, &image.mime_type) {
            (Some(_), None, _) | (None, Some(_), Some(_)) => {}
            (None, Some(_), None) => {
                return Err(format!(
                    "invalid glTF: images[{i}] has a bufferView but no mimeType (glTF 2.0 requires one)"
                ));
            }
            _ => return Err(format!("invalid glTF: images[{i}] must have exactly one of uri and bufferView")),
        }
    }
    // gltf-json 1.4's check of POSITION's min and max indexes the accessors without a bounds
    // check (mesh.rs, primitive_validate_hook): check that index first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position)
                && index.value() >= root.accessors.len()
            {
                return Err(format!(
                    "invalid glTF: meshes[{m}].primitives[{p}].attributes.POSITION names accessor {}, but the file has {} accessors",
                    index.value(),
                    root.accessors.len()
                ));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        let path = path().to_string();
        if !(error == Error::Unsupported && path.starts_with("extensionsRequired")) {
            errors.push(format!("{path}: {error}"));
        }
    });
    if errors.is_empty() {
        Ok(())
    } else {
        let more = if errors.len() > 3 { format!(" (and {} more)", errors.len() - 3) } else { String::new() };
        Err(format!("invalid glTF: {}{more}", errors[..errors.len().min(3)].join("; ")))
    }
}

fn check_extensions(doc: &gltf::Document, warnings: &mut Vec<String>) -> Result<(), String> {
    for ext in doc.extensions_required() {
        if !SUPPORTED_REQUIRED_EXTENSIONS.contains(&ext) {
            return Err(format!(
                "the file requires extension {ext}, which halfway does not support (supported: {})",
                SUPPORTED_REQUIRED_EXTENSIONS.join(", ")
            ));
        }
    }
    for ext in doc.extensions_used() {
        if !SUPPORTED_REQUIRED_EXTENSIONS.contains(&ext) {
            warnings.push(format!("extension {ext} is not supported; its data is ignored"));
        }
    }
    Ok(())
}

fn load_buffers(gltf: &gltf::Gltf, folder: &Path, allow_outside: bool) -> Result<Vec<Vec<u8>>, String> {
    let mut blob = gltf.blob.clone();
    gltf.document
        .buffers()
        .map(|buffer| {
            let what = format!("buffer {}", buffer.index());
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => {
                    blob.take().ok_or_else(|| format!("{what} refers to the GLB binary chunk, which is missing"))?
                }
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    source::data_uri(uri).map_err(|e| format!("{what}: {e}"))?
                }
                gltf::buffer::Source::Uri(uri) => {
                    let path = source::resolve(folder, uri, allow_outside).map_err(|e| format!("{what}: {e}"))?;
                    std::fs::read(&path).map_err(|e| format!("{what}: cannot read '{}': {e}", path.display()))?
                }
            };
            if data.len() < buffer.length() {
                return Err(format!(
                    "{what} declares byteLength {} but its data has {} bytes",
                    buffer.length(),
                    data.len()
                ));
            }
            Ok(data)
        })
        .collect()
}

fn item_label(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("{kind} {index} \"{name}\""),
        None => format!("{kind} {index}"),
    }
}

struct Importer<'a> {
    doc: &'a gltf::Document,
    folder: &'a Path,
    allow_outside: bool,
    /// Textures are halved down to this many texels per side.
    max_texture_size: u32,
    buffers: Vec<Vec<u8>>,
    /// Decoded images, by glTF index, decoded on first use.
    images: Vec<Option<images::Decoded>>,
    /// (glTF texture, sRGB) → our texture.
    textures: HashMap<(usize, bool), usize>,
    warnings: Vec<String>,
    scene: Scene,
    /// (glTF mesh, primitive) → our mesh (`None`: skipped), so shared meshes upload once.
    meshes: HashMap<(usize, usize), Option<usize>>,
    default_material: Option<usize>,
    material_warned: Vec<bool>,
    /// Nodes visited in the chosen scene.
    nodes: usize,
}

impl Importer<'_> {
    /// Converts every material, keeping glTF's indices.
    fn materials(&mut self) -> Result<(), String> {
        for m in self.doc.materials() {
            let index = m.index().expect("materials() yields indexed materials");
            let item = item_label("material", index, m.name());
            let pbr = m.pbr_metallic_roughness();
            let [r, g, b, alpha] = pbr.base_color_factor();
            let emissive = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
            let mut material = Material::from_metallic_roughness(
                Vec3::new(r, g, b),
                pbr.metallic_factor(),
                pbr.roughness_factor(),
                emissive,
            );
            let stated = extras::material(m.extras(), &item, &mut self.warnings).map_err(|e| format!("{item}: {e}"))?;
            // Stated reflectances win, the others are converted from glTF's factors (per
            // fragment, where textures vary them); a material that states all four is the
            // lecture's alone.
            if let Some(mr) = &mut material.metallic_roughness {
                mr.stated = crate::scene::Stated {
                    k_a: stated.ka.is_some(),
                    k_d: stated.kd.is_some(),
                    k_s: stated.ks.is_some(),
                    n_s: stated.ns.is_some(),
                };
                if mr.stated.all() {
                    material.metallic_roughness = None;
                }
            }
            if let Some(kd) = stated.kd {
                material.k_d = kd;
            }
            if let Some(ka) = stated.ka {
                material.k_a = ka;
            }
            if let Some(ks) = stated.ks {
                material.k_s = ks;
            }
            if let Some(ke) = stated.ke {
                material.k_e = ke;
            }
            if let Some(ns) = stated.ns {
                material.n_s = ns;
            }
            if let Some(model) = stated.model {
                material.model = model;
            }
            material.double_sided = m.double_sided();
            material.name = m.name().map(str::to_string);
            material.alpha = alpha.clamp(0.0, 1.0);
            material.alpha_mode = match m.alpha_mode() {
                gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                gltf::material::AlphaMode::Mask => AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) },
                gltf::material::AlphaMode::Blend => AlphaMode::Blend,
            };
            let slot = |this: &mut Self,
                        info: Option<gltf::texture::Info>,
                        srgb: bool|
             -> Result<Option<TextureRef>, String> {
                info.map(|info| this.texture_ref(&info.texture(), info.tex_coord(), info.texture_transform(), srgb))
                    .transpose()
                    .map_err(|e| format!("{item}: {e}"))
            };
            material.textures = MaterialTextures {
                base_color: slot(self, pbr.base_color_texture(), true)?,
                metallic_roughness: slot(self, pbr.metallic_roughness_texture(), false)?,
                emissive: slot(self, m.emissive_texture(), true)?,
            };
            self.scene.materials.push(material);
        }
        Ok(())
    }

    /// Decodes, on every core, each image a material's texture uses.
    fn decode_images(&mut self, options: &ImportOptions) -> Result<(), String> {
        let mut used = vec![false; self.doc.images().len()];
        for m in self.doc.materials() {
            let pbr = m.pbr_metallic_roughness();
            let infos = [pbr.base_color_texture(), pbr.metallic_roughness_texture(), m.emissive_texture()];
            for info in infos.into_iter().flatten() {
                used[info.texture().source().index()] = true;
            }
        }
        let wanted: Vec<gltf::Image> = self.doc.images().filter(|i| used[i.index()]).collect();
        let (buffers, folder, allow) = (&self.buffers, self.folder, self.allow_outside);
        // Headers first, and the budgets checked on them, before anything is decoded.
        let encoded =
            wanted.iter().map(|image| images::read(image, buffers, folder, allow)).collect::<Result<Vec<_>, _>>()?;
        let limit = options.max_texture_size as u64 * 2;
        if let Some(e) = encoded.iter().find(|e| e.width as u64 > limit || e.height as u64 > limit) {
            return Err(format!(
                "{} is {}x{}, more than twice the texture budget of {} texels per side; refused before decoding (raise it with --max-texture-size)",
                e.what, e.width, e.height, options.max_texture_size
            ));
        }
        let total: u64 = encoded.iter().map(images::Encoded::decoded_bytes).sum();
        if total > options.max_texture_bytes {
            return Err(format!(
                "the file's {} images would take {total} bytes decoded, more than the budget of {} bytes; refused before decoding",
                encoded.len(),
                options.max_texture_bytes
            ));
        }
        let decoded = images::parallel_map(&encoded, images::decode);
        for (image, result) in wanted.iter().zip(decoded) {
            let result = result?;
            if result.width > options.max_texture_size || result.height > options.max_texture_size {
                self.warnings.push(format!(
                    "{}: {}x{} is larger than the texture budget of {} texels per side; downscaled (see --max-texture-size)",
                    item_label("image", image.index(), image.name()),
                    result.width,
                    result.height,
                    options.max_texture_size
                ));
            }
            self.images[image.index()] = Some(result);
        }
        Ok(())
    }

    /// Our texture for a glTF texture in one color space, made once.
    fn texture_ref(
        &mut self,
        texture: &gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        srgb: bool,
    ) -> Result<TextureRef, String> {
        let key = (texture.index(), srgb);
        let index = match self.textures.get(&key) {
            Some(&i) => i,
            None => {
                let image = texture.source();
                let decoded = self.images[image.index()]
                    .as_ref()
                    .expect("decode_images decodes every image a material's texture uses");
                let name = texture.name().or(image.name());
                let sampler = images::sampler(&texture.sampler());
                self.scene.textures.push(images::texture(name, decoded, srgb, sampler, self.max_texture_size));
                self.textures.insert(key, self.scene.textures.len() - 1);
                self.scene.textures.len() - 1
            }
        };
        let (tex_coord, matrix) = match transform {
            Some(t) => (
                t.tex_coord().unwrap_or(tex_coord),
                texture_transform(Vec2::from(t.offset()), t.rotation(), Vec2::from(t.scale())),
            ),
            None => (tex_coord, Mat3::IDENTITY),
        };
        if tex_coord > 1 {
            return Err(format!(
                "texture {} uses TEXCOORD_{tex_coord}; halfway reads TEXCOORD_0 and TEXCOORD_1",
                texture.index()
            ));
        }
        Ok(TextureRef { texture: index, tex_coord, transform: matrix })
    }

    fn warn_material_features(&mut self, index: usize) {
        if std::mem::replace(&mut self.material_warned[index], true) {
            return;
        }
        let m = self.doc.materials().nth(index).expect("validated index");
        let item = item_label("material", index, m.name());
        let ignored: Vec<&str> =
            [("normalTexture", m.normal_texture().is_some()), ("occlusionTexture", m.occlusion_texture().is_some())]
                .iter()
                .filter(|t| t.1)
                .map(|t| t.0)
                .collect();
        if !ignored.is_empty() {
            self.warnings.push(format!(
                "{item}: {} ignored (the Blinn-Phong model here shades with the geometric normals, without occlusion)",
                ignored.join(" and ")
            ));
        }
    }

    fn default_material(&mut self) -> usize {
        *self.default_material.get_or_insert_with(|| {
            self.scene.materials.push(Material::default().named("glTF default"));
            self.scene.materials.len() - 1
        })
    }

    /// Walks the chosen scene's node trees, placing meshes, cameras and lights.
    fn nodes(&mut self, choice: Option<&str>) -> Result<(), String> {
        let doc = self.doc;
        let (roots, scene_extras): (Vec<gltf::Node>, Option<(String, &gltf::json::Extras)>) =
            match choose_scene(doc, choice)? {
                Some(s) => (s.nodes().collect(), Some((item_label("scene", s.index(), s.name()), s.extras()))),
                None => {
                    let mut is_child = vec![false; doc.nodes().len()];
                    for n in doc.nodes() {
                        for c in n.children() {
                            is_child[c.index()] = true;
                        }
                    }
                    (doc.nodes().filter(|n| !is_child[n.index()]).collect(), None)
                }
            };
        self.scene.ambient = match scene_extras {
            Some((item, extras)) => {
                let stated = extras::scene(extras, &item, &mut self.warnings).map_err(|e| format!("{item}: {e}"))?;
                stated.ambient.unwrap_or(defaults::AMBIENT)
            }
            None => defaults::AMBIENT,
        };
        if doc.animations().len() > 0 {
            self.warnings
                .push(format!("{} animations are not supported; the scene is drawn at rest", doc.animations().len()));
        }

        let mut cameras: Vec<(usize, Camera)> = Vec::new();
        let mut seen = vec![false; doc.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY)).collect();
        while let Some((node, parent)) = stack.pop() {
            let item = item_label("node", node.index(), node.name());
            if std::mem::replace(&mut seen[node.index()], true) {
                return Err(format!("{item} is reached twice; the node hierarchy must be a tree"));
            }
            self.nodes += 1;
            let world = parent * local_transform(&node).map_err(|e| format!("{item}: {e}"))?;
            if !world.is_finite() {
                return Err(format!("{item}: its global transform is not finite"));
            }
            if let Some(mesh) = node.mesh() {
                if node.skin().is_some() {
                    self.warnings.push(format!("{item}: skinning is not supported; drawn in bind pose"));
                }
                self.place_mesh(&mesh, world)?;
            }
            if let Some(camera) = node.camera()
                && !cameras.iter().any(|(i, _)| *i == camera.index())
            {
                cameras.push((camera.index(), convert_camera(&camera, world)));
            }
            if let Some(light) = node.light() {
                let light = self.convert_light(&light, world)?;
                self.scene.lights.push(light);
            }
            for child in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((child, world));
            }
        }
        cameras.sort_by_key(|(i, _)| *i);
        self.scene.cameras = cameras.into_iter().map(|(_, c)| c).collect();
        Ok(())
    }

    fn place_mesh(&mut self, mesh: &gltf::Mesh, world: Mat4) -> Result<(), String> {
        // A zero scale hides a node (glTF allows it); it has no area and no defined normals.
        if glam::Mat3::from_mat4(world).determinant() == 0.0 {
            return Ok(());
        }
        for primitive in mesh.primitives() {
            let key = (mesh.index(), primitive.index());
            let ours = match self.meshes.get(&key) {
                Some(&ours) => ours,
                None => {
                    let ours = self.convert_primitive(mesh, &primitive)?.map(|m| self.scene.add_mesh(m));
                    self.meshes.insert(key, ours);
                    ours
                }
            };
            if let Some(ours) = ours {
                self.scene.add_instance(ours, world);
            }
        }
        Ok(())
    }

    fn convert_primitive(&mut self, mesh: &gltf::Mesh, primitive: &gltf::Primitive) -> Result<Option<Mesh>, String> {
        // A one-primitive mesh keeps its name; several primitives are told apart by index.
        let name = match (mesh.name(), mesh.primitives().len()) {
            (Some(n), 1) => Some(n.to_string()),
            (Some(n), _) => Some(format!("{n}/{}", primitive.index())),
            (None, _) => None,
        };
        let item = format!("mesh {} \"{}\" primitive {}", mesh.index(), mesh.name().unwrap_or(""), primitive.index());
        let item = item.replace(" \"\"", "");
        let fail = |e: String| format!("{item}: {e}");
        if matches!(primitive.mode(), Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
            self.warnings
                .push(format!("{item}: mode {:?} is not drawn (halfway draws triangles); skipped", primitive.mode()));
            return Ok(None);
        }
        let Some(positions_acc) = primitive.get(&gltf::Semantic::Positions) else {
            self.warnings.push(format!("{item}: no POSITION attribute; skipped"));
            return Ok(None);
        };
        let (flat, _) = accessor::read_f32(&positions_acc, &self.buffers, &[Dimensions::Vec3]).map_err(fail)?;
        let positions: Vec<Vec3> = flat.chunks_exact(3).map(Vec3::from_slice).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(fail(format!("POSITION {i} is not finite")));
        }
        let count = positions.len();
        let attribute = |semantic: gltf::Semantic, dims: &[Dimensions]| -> Result<Option<(Vec<f32>, usize)>, String> {
            match primitive.get(&semantic) {
                None => Ok(None),
                Some(acc) => {
                    // COLOR_0's integers are normalized by definition (glTF 2.0 §3.7.2.1).
                    let normalized = acc.normalized() || matches!(semantic, gltf::Semantic::Colors(_));
                    let (values, n) = accessor::read_f32_as(&acc, &self.buffers, dims, normalized).map_err(fail)?;
                    if values.len() / n != count {
                        return Err(fail(format!(
                            "{semantic:?} has {} elements but POSITION has {count}",
                            values.len() / n
                        )));
                    }
                    Ok(Some((values, n)))
                }
            }
        };
        let normals = attribute(gltf::Semantic::Normals, &[Dimensions::Vec3])?
            .map(|(v, _)| v.chunks_exact(3).map(Vec3::from_slice).collect::<Vec<_>>());
        let uv = |set: u32| -> Result<Vec<Vec2>, String> {
            Ok(attribute(gltf::Semantic::TexCoords(set), &[Dimensions::Vec2])?
                .map(|(v, _)| v.chunks_exact(2).map(Vec2::from_slice).collect())
                .unwrap_or_default())
        };
        let (tex_coords, tex_coords1) = (uv(0)?, uv(1)?);
        let colors: Vec<Vec4> = match attribute(gltf::Semantic::Colors(0), &[Dimensions::Vec3, Dimensions::Vec4])? {
            Some((v, 3)) => v.chunks_exact(3).map(|c| Vec3::from_slice(c).extend(1.0)).collect(),
            Some((v, _)) => v.chunks_exact(4).map(Vec4::from_slice).collect(),
            None => Vec::new(),
        };
        if primitive.morph_targets().len() > 0 {
            self.warnings.push(format!("{item}: morph targets are not supported; drawn at rest"));
        }

        let vertex_order: Vec<u32> = match primitive.indices() {
            Some(acc) => accessor::read_indices(&acc, &self.buffers).map_err(fail)?,
            None => (0..count as u32).collect(),
        };
        if let Some((k, &i)) = vertex_order.iter().enumerate().find(|&(_, &i)| i as usize >= count) {
            return Err(fail(format!("index {k} is {i}, past the {count} vertices")));
        }
        let indices = triangulate(primitive.mode(), &vertex_order);
        if primitive.mode() == Mode::Triangles && !vertex_order.len().is_multiple_of(3) {
            self.warnings.push(format!(
                "{item}: {} indices is not a multiple of 3; the last {} dropped",
                vertex_order.len(),
                vertex_order.len() % 3
            ));
        }

        let material = match primitive.material().index() {
            Some(i) => {
                self.warn_material_features(i);
                i
            }
            None => self.default_material(),
        };
        let mesh = Mesh { name, positions, normals: Vec::new(), tex_coords, tex_coords1, colors, indices, material };
        let mesh = match normals {
            None => Mesh::flat(&mesh),
            Some(normals) => {
                let mut mesh = Mesh { normals, ..mesh };
                let repaired = mesh.repair_normals();
                if repaired > 0 {
                    self.warnings.push(format!("{item}: {repaired} zero-length or non-finite normals replaced by the normals of their triangles"));
                }
                mesh
            }
        };
        Ok(Some(mesh))
    }

    fn convert_light(&mut self, light: &gltf::khr_lights_punctual::Light, world: Mat4) -> Result<Light, String> {
        let item = item_label("light", light.index(), light.name());
        let stated = extras::light(light.extras(), &item, &mut self.warnings).map_err(|e| format!("{item}: {e}"))?;
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let attenuation = stated.attenuation.unwrap_or(Attenuation::INVERSE_SQUARE);
        let kind = match light.kind() {
            gltf::khr_lights_punctual::Kind::Directional => {
                if stated.attenuation.is_some() {
                    self.warnings.push(format!("{item}: attenuation has no effect on a directional light"));
                }
                LightKind::Directional { direction }
            }
            gltf::khr_lights_punctual::Kind::Point => LightKind::Point { position, attenuation, range: light.range() },
            gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => LightKind::Spot {
                position,
                direction,
                attenuation,
                range: light.range(),
                cone: match stated.exponent {
                    Some(exponent) => SpotCone::Lecture { cutoff: outer_cone_angle, exponent },
                    None => SpotCone::Smooth { inner: inner_cone_angle, outer: outer_cone_angle },
                },
            },
        };
        if stated.exponent.is_some() && !matches!(kind, LightKind::Spot { .. }) {
            self.warnings.push(format!("{item}: exponent has an effect on spot lights only"));
        }
        Ok(Light {
            name: light.name().map(str::to_string),
            intensity: Vec3::from(light.color()) * light.intensity(),
            kind,
        })
    }
}

fn choose_scene<'a>(doc: &'a gltf::Document, choice: Option<&str>) -> Result<Option<gltf::Scene<'a>>, String> {
    match choice {
        Some(key) => {
            let found = match key.parse::<usize>() {
                Ok(i) => doc.scenes().nth(i),
                Err(_) => doc.scenes().find(|s| s.name() == Some(key)),
            };
            let names: Vec<String> = doc.scenes().map(|s| item_label("scene", s.index(), s.name())).collect();
            found.map(Some).ok_or_else(|| {
                format!(
                    "no scene '{key}' in the file (it has {})",
                    if names.is_empty() { "none".to_string() } else { names.join(", ") }
                )
            })
        }
        None => Ok(doc.default_scene().or_else(|| doc.scenes().next())),
    }
}

fn local_transform(node: &gltf::Node) -> Result<Mat4, String> {
    let m = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let q = Quat::from_array(rotation);
            if !(q.is_finite() && q.length_squared() > 0.0) {
                return Err(format!("rotation {rotation:?} is not a usable quaternion"));
            }
            Mat4::from_scale_rotation_translation(Vec3::from(scale), q.normalize(), Vec3::from(translation))
        }
    };
    if m.is_finite() { Ok(m) } else { Err("its transform is not finite".into()) }
}

fn convert_camera(camera: &gltf::Camera, world: Mat4) -> Camera {
    // A camera's placement is rigid: strip any scale (glTF leaves scaled cameras undefined),
    // but keep an already rigid matrix bit for bit.
    let (scale, rotation, translation) = world.to_scale_rotation_translation();
    let rigid = (scale - Vec3::ONE).abs().max_element() <= 1e-5;
    let projection = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => {
            Projection::Perspective { yfov: p.yfov(), aspect_ratio: p.aspect_ratio(), znear: p.znear(), zfar: p.zfar() }
        }
        gltf::camera::Projection::Orthographic(o) => {
            Projection::Orthographic { xmag: o.xmag(), ymag: o.ymag(), znear: o.znear(), zfar: o.zfar() }
        }
    };
    Camera {
        name: camera.name().map(str::to_string),
        projection,
        world_from_view: if rigid { world } else { Mat4::from_rotation_translation(rotation.normalize(), translation) },
    }
}

/// Triangle lists from the vertex order of a triangle, strip or fan primitive (glTF 2.0 §3.7.2.1).
fn triangulate(mode: Mode, order: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => (0..order.len().saturating_sub(2))
            .flat_map(|i| {
                if i % 2 == 0 { [order[i], order[i + 1], order[i + 2]] } else { [order[i], order[i + 2], order[i + 1]] }
            })
            .collect(),
        Mode::TriangleFan => {
            (1..order.len().saturating_sub(1)).flat_map(|i| [order[i], order[i + 1], order[0]]).collect()
        }
        _ => order[..order.len() - order.len() % 3].to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_counter_clockwise_winding() {
        assert_eq!(triangulate(Mode::TriangleStrip, &[0, 1, 2, 3]), vec![0, 1, 2, 1, 3, 2]);
        assert_eq!(triangulate(Mode::TriangleFan, &[0, 1, 2, 3]), vec![1, 2, 0, 2, 3, 0]);
        assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3]), vec![0, 1, 2]);
        assert!(triangulate(Mode::TriangleStrip, &[0, 1]).is_empty());
    }
}
