//! glTF materials into Blinn-Phong ones: the conversion of metallic-roughness (with
//! KHR_materials_specular and KHR_materials_ior) or of KHR_materials_pbrSpecularGlossiness, the
//! stated `extras.blinn_phong` coefficients, alpha modes, KHR_materials_unlit and
//! KHR_materials_emissive_strength, KHR_materials_clearcoat, and the ten texture slots (base
//! color, metallic-roughness, emissive, normal, occlusion, the clearcoat's three and
//! KHR_materials_specular's two; a specular-glossiness material's diffuse and
//! specular-glossiness textures take the first two) with their samplers, texture coordinates and
//! KHR_texture_transform. Images are decoded once for every slot that uses them
//! (KHR_texture_basisu's KTX2, else EXT_texture_webp's WebP, preferred where a texture has one,
//! with `source` as their fallback).

use glam::{Mat3, Vec2, Vec3};
use serde_json::Value;

use super::material_models::{self, ClearcoatJson, SpecularGlossinessJson, TextureInfo};
use super::{ImportOptions, Importer, extras, images, item_label, ktx2};
use crate::scene::{
    AlphaMode, Clearcoat, Material, MaterialTextures, Stated, TEXTURE_SLOTS, TextureRef, texture_transform,
};

/// One use of a texture by a material: which texture, which coordinates, which transform.
struct Slot<'a> {
    texture: gltf::Texture<'a>,
    tex_coord: u32,
    /// KHR_texture_transform as (offset, rotation, scale, texCoord override), if present.
    transform: Option<(Vec2, f32, Vec2, Option<u32>)>,
}

impl<'a> Slot<'a> {
    /// A base color, metallic-roughness or emissive texture (the crate reads their transform).
    fn of_info(info: gltf::texture::Info<'a>) -> Self {
        let transform = info
            .texture_transform()
            .map(|t| (Vec2::from(t.offset()), t.rotation(), Vec2::from(t.scale()), t.tex_coord()));
        Slot { texture: info.texture(), tex_coord: info.tex_coord(), transform }
    }

    /// A normal or occlusion texture, whose KHR_texture_transform the crate leaves as JSON.
    fn of_raw(texture: gltf::Texture<'a>, tex_coord: u32, extension: Option<&Value>) -> Result<Self, String> {
        let transform = extension.map(raw_transform).transpose()?;
        Ok(Slot { texture, tex_coord, transform })
    }
}

/// KHR_texture_transform's fields from its JSON: `offset` [0, 0], `rotation` 0, `scale` [1, 1],
/// `texCoord` (an override) — each checked.
fn raw_transform(v: &Value) -> Result<(Vec2, f32, Vec2, Option<u32>), String> {
    let pair = |key: &str, default: Vec2| -> Result<Vec2, String> {
        match v.get(key) {
            None => Ok(default),
            Some(a) => a
                .as_array()
                .filter(|a| a.len() == 2)
                .and_then(|a| Some(Vec2::new(a[0].as_f64()? as f32, a[1].as_f64()? as f32)))
                .filter(|p| p.is_finite())
                .ok_or_else(|| format!("KHR_texture_transform.{key} must be two finite numbers, got {a}")),
        }
    };
    let rotation = match v.get("rotation") {
        None => 0.0,
        Some(r) => r
            .as_f64()
            .map(|r| r as f32)
            .filter(|r| r.is_finite())
            .ok_or_else(|| format!("KHR_texture_transform.rotation must be a finite number, got {r}"))?,
    };
    let tex_coord = match v.get("texCoord") {
        None => None,
        Some(t) => Some(
            t.as_u64()
                .and_then(|t| u32::try_from(t).ok())
                .ok_or_else(|| format!("KHR_texture_transform.texCoord must be a whole number, got {t}"))?,
        ),
    };
    Ok((pair("offset", Vec2::ZERO)?, rotation, pair("scale", Vec2::ONE)?, tex_coord))
}

/// The images a texture may sample, best first: KHR_texture_basisu's KTX2, then
/// EXT_texture_webp's WebP, then `source` (glTF 2.0 makes `source` the fallback of both), each
/// once. The importer samples the first that decodes ([`Importer::decode_images`]).
fn images_of<'a>(texture: &gltf::Texture<'a>, doc: &'a gltf::Document) -> Result<Vec<gltf::Image<'a>>, String> {
    let mut images = Vec::new();
    for extension in [ktx2::EXTENSION, "EXT_texture_webp"] {
        if let Some(source) = texture.extension_value(extension).and_then(|e| e.get("source")) {
            let index = source.as_u64().map(|i| i as usize).filter(|&i| i < doc.images().len()).ok_or_else(|| {
                format!("texture {}: {extension}.source {source} is not an image of the file", texture.index())
            })?;
            images.push(doc.images().nth(index).expect("index checked"));
        }
    }
    let source = texture.source();
    if !images.iter().any(|i| i.index() == source.index()) {
        images.push(source);
    }
    Ok(images)
}

/// The texture a textureInfo of an extension's JSON names, with its coordinates and transform.
fn slot_of_json<'a>(info: &TextureInfo, doc: &'a gltf::Document) -> Result<Slot<'a>, String> {
    let texture = doc
        .textures()
        .nth(info.index)
        .ok_or_else(|| format!("texture {} does not exist ({} textures)", info.index, doc.textures().len()))?;
    Slot::of_raw(texture, info.tex_coord, info.transform.as_ref())
}

/// The eight slots of a material, in the order of [`MaterialTextures`]' fields, with whether
/// each is sRGB-encoded (base color and emissive, and a specular-glossiness texture, whose RGB
/// is sRGB and whose alpha is linear, as an sRGB texture's is) or linear. A specular-glossiness
/// material (`sg`) puts its diffuse texture in the base color's slot and its
/// specular-glossiness texture in the metallic-roughness one; a clearcoat (`cc`) fills the
/// three after occlusion, and a metallic-roughness material's KHR_materials_specular the last
/// two.
fn slots<'a>(
    m: &gltf::Material<'a>,
    sg: Option<&SpecularGlossinessJson>,
    cc: Option<&ClearcoatJson>,
    doc: &'a gltf::Document,
) -> Result<[(Option<Slot<'a>>, bool); TEXTURE_SLOTS], String> {
    let pbr = m.pbr_metallic_roughness();
    let normal = match m.normal_texture() {
        Some(n) => Some(Slot::of_raw(n.texture(), n.tex_coord(), n.extension_value("KHR_texture_transform"))?),
        None => None,
    };
    let occlusion = match m.occlusion_texture() {
        Some(o) => Some(Slot::of_raw(o.texture(), o.tex_coord(), o.extension_value("KHR_texture_transform"))?),
        None => None,
    };
    let (base, conversion) = match sg {
        Some(sg) => (
            sg.diffuse_texture.as_ref().map(|t| slot_of_json(t, doc)).transpose()?,
            (sg.specular_glossiness_texture.as_ref().map(|t| slot_of_json(t, doc)).transpose()?, true),
        ),
        None => {
            (pbr.base_color_texture().map(Slot::of_info), (pbr.metallic_roughness_texture().map(Slot::of_info), false))
        }
    };
    let coat = |t: Option<&TextureInfo>| t.map(|t| slot_of_json(t, doc)).transpose();
    // KHR_materials_specular must not be used with specular-glossiness (the importer warns).
    let [specular, specular_color] = match sg {
        Some(_) => [None, None],
        None => material_models::specular_textures(m)?,
    };
    Ok([
        (base, true),
        conversion,
        (m.emissive_texture().map(Slot::of_info), true),
        (normal, false),
        (occlusion, false),
        (coat(cc.and_then(|c| c.texture.as_ref()))?, false),
        (coat(cc.and_then(|c| c.roughness_texture.as_ref()))?, false),
        (coat(cc.and_then(|c| c.normal_texture.as_ref()))?, false),
        (coat(specular.as_ref())?, false),
        (coat(specular_color.as_ref())?, true),
    ])
}

impl Importer<'_> {
    /// Converts every material, keeping glTF's indices.
    pub(super) fn materials(&mut self) -> Result<(), String> {
        for m in self.doc.materials() {
            let index = m.index().expect("materials() yields indexed materials");
            let item = item_label("material", index, m.name());
            let material = self.material(&m, &item).map_err(|e| format!("{item}: {e}"))?;
            self.scene.materials.push(material);
        }
        Ok(())
    }

    fn material(&mut self, m: &gltf::Material, item: &str) -> Result<Material, String> {
        let pbr = m.pbr_metallic_roughness();
        let emissive = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
        let sg = material_models::specular_glossiness(m)?;
        // KHR_materials_pbrSpecularGlossiness replaces pbrMetallicRoughness (which is its
        // fallback); KHR_materials_specular and _ior must not be used with it (their specs).
        let (mut material, alpha) = match &sg {
            Some(sg) => {
                for ext in [material_models::SPECULAR, material_models::IOR] {
                    if m.extension_value(ext).is_some() {
                        self.warnings.push(format!(
                            "{item}: {ext} is ignored beside {} (the extensions exclude each other)",
                            material_models::SPECULAR_GLOSSINESS
                        ));
                    }
                }
                let d = sg.diffuse;
                (Material::from_specular_glossiness(d.truncate(), sg.specular, sg.glossiness, emissive), d.w)
            }
            None => {
                let [r, g, b, alpha] = pbr.base_color_factor();
                let converted = Material::from_metallic_roughness(
                    Vec3::new(r, g, b),
                    pbr.metallic_factor(),
                    pbr.roughness_factor(),
                    emissive,
                );
                let dielectric = material_models::dielectric(m)?;
                (
                    match dielectric {
                        Some(d) => converted.with_dielectric(d),
                        None => converted,
                    },
                    alpha,
                )
            }
        };
        let stated = extras::material(m.extras(), item, &mut self.warnings)?;
        // Stated reflectances win, the others are converted from glTF's factors (per fragment,
        // where textures vary them); a material that states all four is the lecture's alone.
        let stated_fields = Stated {
            k_a: stated.ka.is_some(),
            k_d: stated.kd.is_some(),
            k_s: stated.ks.is_some(),
            n_s: stated.ns.is_some(),
        };
        if let Some(mr) = &mut material.metallic_roughness {
            mr.stated = stated_fields;
        }
        if let Some(sg) = &mut material.specular_glossiness {
            sg.stated = stated_fields;
        }
        if stated_fields.all() {
            (material.metallic_roughness, material.specular_glossiness) = (None, None);
        }
        material.k_d = stated.kd.unwrap_or(material.k_d);
        material.k_a = stated.ka.unwrap_or(material.k_a);
        material.k_s = stated.ks.unwrap_or(material.k_s);
        material.k_e = stated.ke.unwrap_or(material.k_e);
        material.n_s = stated.ns.unwrap_or(material.n_s);
        material.model = stated.model.unwrap_or(material.model);
        material.double_sided = m.double_sided();
        material.name = m.name().map(str::to_string);
        material.alpha = alpha.clamp(0.0, 1.0);
        material.alpha_mode = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) },
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        material.unlit = m.unlit();
        if let Some(n) = m.normal_texture() {
            material.normal_scale = n.scale();
        }
        if let Some(o) = m.occlusion_texture() {
            material.occlusion_strength = o.strength().clamp(0.0, 1.0);
        }
        // KHR_materials_clearcoat: its lobe over whichever model the material converts from.
        let cc = material_models::clearcoat(m)?;
        material.clearcoat = cc.as_ref().map(|cc| Clearcoat {
            factor: cc.factor,
            roughness: cc.roughness,
            normal_scale: cc.normal_scale,
        });
        let mut refs = [None; TEXTURE_SLOTS];
        for (r, (slot, srgb)) in refs.iter_mut().zip(slots(m, sg.as_ref(), cc.as_ref(), self.doc)?) {
            *r = slot.map(|s| self.texture_ref(&s, srgb)).transpose()?;
        }
        material.textures = MaterialTextures::from_slots(refs);
        Ok(material)
    }

    /// Decodes, on every core, the image each material's texture samples: its first image
    /// ([`images_of`]) that can be read and decoded. A texture whose KTX2 or WebP image fails
    /// falls back to its next one with a warning, as the extensions' fallback `source` is meant
    /// to be used; a texture with no image left is an error naming the last one's problem.
    pub(super) fn decode_images(&mut self, options: &ImportOptions) -> Result<(), String> {
        // glTF texture → its candidate images and which one is being tried.
        let doc = self.doc;
        let mut candidates: Vec<(usize, Vec<gltf::Image>, usize)> = Vec::new();
        for m in doc.materials() {
            let item = item_label("material", m.index().unwrap_or(0), m.name());
            let sg = material_models::specular_glossiness(&m).map_err(|e| format!("{item}: {e}"))?;
            let cc = material_models::clearcoat(&m).map_err(|e| format!("{item}: {e}"))?;
            for (slot, _) in slots(&m, sg.as_ref(), cc.as_ref(), doc).map_err(|e| format!("{item}: {e}"))? {
                if let Some(slot) = slot
                    && !candidates.iter().any(|(t, _, _)| *t == slot.texture.index())
                {
                    candidates.push((slot.texture.index(), images_of(&slot.texture, doc)?, 0));
                }
            }
        }
        // Rounds: each decodes the images being tried that are not decoded yet; a texture whose
        // image failed moves on to its next one for the round after.
        let mut failed: Vec<Option<String>> = vec![None; doc.images().len()];
        loop {
            let mut wanted: Vec<gltf::Image> = Vec::new();
            for (_, images, at) in &candidates {
                let image = &images[*at];
                if self.images[image.index()].is_none()
                    && failed[image.index()].is_none()
                    && !wanted.iter().any(|w| w.index() == image.index())
                {
                    wanted.push(image.clone());
                }
            }
            if wanted.is_empty() {
                break;
            }
            for (image, result) in wanted.iter().zip(self.decode_round(&wanted, options)?) {
                match result {
                    Ok(decoded) => self.images[image.index()] = Some(decoded),
                    Err(problem) => failed[image.index()] = Some(problem),
                }
            }
            for (texture, images, at) in &mut candidates {
                let Some(problem) = &failed[images[*at].index()] else { continue };
                if *at + 1 == images.len() {
                    return Err(problem.clone());
                }
                *at += 1;
                self.warnings.push(format!(
                    "texture {texture}: {problem}; {} used instead",
                    item_label("image", images[*at].index(), images[*at].name())
                ));
            }
        }
        self.texture_images = candidates.into_iter().map(|(t, images, at)| (t, images[at].index())).collect();
        Ok(())
    }

    /// Reads and decodes `wanted` on every core, one result each. The budgets are checked on
    /// the headers before anything is decoded, and exceeding one is an error of the file, not a
    /// reason to fall back.
    fn decode_round(
        &mut self,
        wanted: &[gltf::Image],
        options: &ImportOptions,
    ) -> Result<Vec<Result<images::Decoded, String>>, String> {
        let (buffers, folder, allow) = (&self.buffers, self.folder, self.allow_outside);
        let read: Vec<Result<images::Encoded, String>> =
            wanted.iter().map(|image| images::read(image, buffers, folder, allow)).collect();
        let encoded: Vec<&images::Encoded> = read.iter().filter_map(|r| r.as_ref().ok()).collect();
        let limit = options.max_texture_size as u64 * 2;
        if let Some(e) = encoded.iter().find(|e| e.width as u64 > limit || e.height as u64 > limit) {
            return Err(format!(
                "{} is {}x{}, more than twice the texture budget of {} texels per side; refused before decoding (raise it with --max-texture-size)",
                e.what, e.width, e.height, options.max_texture_size
            ));
        }
        self.decoded_bytes += encoded.iter().map(|e| e.decoded_bytes()).sum::<u64>();
        if self.decoded_bytes > options.max_texture_bytes {
            return Err(format!(
                "the file's images would take {} bytes decoded, more than the budget of {} bytes; refused before decoding",
                self.decoded_bytes, options.max_texture_bytes
            ));
        }
        let decoded = images::parallel_map(&read, |r| r.as_ref().map_err(String::clone).and_then(images::decode));
        for (image, result) in wanted.iter().zip(&decoded) {
            if let Ok(d) = result
                && (d.width > options.max_texture_size || d.height > options.max_texture_size)
            {
                self.warnings.push(format!(
                    "{}: {}x{} is larger than the texture budget of {} texels per side; downscaled (see --max-texture-size)",
                    item_label("image", image.index(), image.name()),
                    d.width,
                    d.height,
                    options.max_texture_size
                ));
            }
        }
        Ok(decoded)
    }

    /// Our texture for a glTF texture in one color space, made once, and the reference to it
    /// with its coordinates and transform.
    fn texture_ref(&mut self, slot: &Slot, srgb: bool) -> Result<TextureRef, String> {
        let texture = &slot.texture;
        let key = (texture.index(), srgb);
        let index = match self.textures.get(&key) {
            Some(&i) => i,
            None => {
                let image = self.texture_images[&texture.index()];
                let image = self.doc.images().nth(image).expect("decode_images chose an image of the file");
                let decoded = self.images[image.index()]
                    .as_ref()
                    .expect("decode_images decodes the image every material's texture samples");
                let name = texture.name().or(image.name());
                let sampler = images::sampler(&texture.sampler());
                self.scene.textures.push(images::texture(name, decoded, srgb, sampler, self.max_texture_size));
                self.textures.insert(key, self.scene.textures.len() - 1);
                self.scene.textures.len() - 1
            }
        };
        let (tex_coord, matrix) = match slot.transform {
            Some((offset, rotation, scale, tex_coord)) => {
                (tex_coord.unwrap_or(slot.tex_coord), texture_transform(offset, rotation, scale))
            }
            None => (slot.tex_coord, Mat3::IDENTITY),
        };
        if tex_coord > 1 {
            return Err(format!(
                "texture {} uses TEXCOORD_{tex_coord}; halfway reads TEXCOORD_0 and TEXCOORD_1",
                texture.index()
            ));
        }
        Ok(TextureRef { texture: index, tex_coord, transform: matrix })
    }

    pub(super) fn default_material(&mut self) -> usize {
        *self.default_material.get_or_insert_with(|| {
            self.scene.materials.push(Material::default().named("glTF default"));
            self.scene.materials.len() - 1
        })
    }
}
