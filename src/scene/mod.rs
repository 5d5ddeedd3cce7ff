//! The renderer-neutral scene: meshes placed by instances, Blinn-Phong materials, lights,
//! cameras and the ambient intensity I_La.
//!
//! `scene` knows nothing of pixels or GPUs. A [`Scene`] is plain data with public fields, so
//! code can build one directly; [`Scene::validate`] checks it, and both renderers call it before
//! they accept a scene, so an ill-formed scene is an error that names the item, never a
//! wrong picture.

mod camera;
pub mod defaults;
mod distortion;
pub mod gltf;
mod light;
mod material;
mod mesh;
pub(crate) mod mips;
mod motion;
pub mod shapes;
mod tangents;
mod texture;
mod validate;

pub use camera::{Camera, Convention, ConventionError, IntrinsicsError, IntrinsicsInput, Projection, ZNEAR};
pub use distortion::{Distortion, DistortionError, OPENCV, OPENCV_FISHEYE, PINHOLE};
pub use light::{Attenuation, Light, LightKind, SpotCone, shading_order, shading_order_indices};
#[cfg(test)]
pub(crate) use material::N_S_RANGE;
pub use material::{
    AlphaMode, CLEARCOAT_F0, Clearcoat, Dielectric, Material, MaterialTextures, MetallicRoughness, Preset,
    SpecularGlossiness, SpecularModel, Stated, TEXTURE_SLOTS,
};
pub(crate) use material::{
    GLTF_DIELECTRIC, blinn_phong_from_metallic_roughness, blinn_phong_from_specular_glossiness, dielectric_specular,
    n_s_from_roughness,
};
pub use mesh::{Bounds, Instance, Mesh, Topology};
pub use motion::{Animation, Deformation, Interpolation, Motion};
pub(crate) use texture::halve_rgba8;
pub use texture::{Filter, Levels, Sampler, Texture, TextureRef, Wrap, level_size, texture_transform};
pub use validate::{SceneError, validate_ambient, validate_camera, validate_lights};

use glam::Vec3;

/// Everything a renderer draws.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Geometry, each with one material.
    pub meshes: Vec<Mesh>,
    /// Materials, referred to by [`Mesh::material`].
    pub materials: Vec<Material>,
    /// Textures, referred to by materials' [`TextureRef`]s.
    pub textures: Vec<Texture>,
    /// Placements of meshes in the world.
    pub instances: Vec<Instance>,
    /// Light sources; when empty, a renderer's caller usually adds [`defaults::headlight`].
    pub lights: Vec<Light>,
    /// Cameras from the file; [`defaults::framing_camera`] when there are none.
    pub cameras: Vec<Camera>,
    /// The ambient light intensity I_La, linear RGB.
    pub ambient: Vec3,
}

impl Scene {
    /// An empty scene with no ambient light.
    pub fn new() -> Self {
        Scene::default()
    }

    /// Adds a material and returns its index.
    pub fn add_material(&mut self, material: Material) -> usize {
        self.materials.push(material);
        self.materials.len() - 1
    }

    /// Adds a mesh and returns its index.
    pub fn add_mesh(&mut self, mesh: Mesh) -> usize {
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }

    /// Places mesh `mesh` in the world with `world_from_model`.
    pub fn add_instance(&mut self, mesh: usize, world_from_model: glam::Mat4) {
        self.instances.push(Instance { mesh, world_from_model });
    }

    /// The world-space bounds of every instance not hidden, or `None` for a scene with no
    /// geometry.
    pub fn bounds(&self) -> Option<Bounds> {
        self.instances
            .iter()
            .filter(|inst| !inst.is_hidden())
            .filter_map(|inst| {
                let mesh = self.meshes.get(inst.mesh)?;
                Some(mesh.bounds()?.transformed(inst.world_from_model))
            })
            .reduce(Bounds::union)
    }

    /// The number of triangles drawn (over all instances not hidden).
    pub fn triangle_count(&self) -> usize {
        self.instances
            .iter()
            .filter(|inst| !inst.is_hidden())
            .filter_map(|inst| self.meshes.get(inst.mesh))
            .map(Mesh::triangle_count)
            .sum()
    }

    /// The number of points and of line segments drawn (over all instances not hidden).
    pub fn point_and_line_counts(&self) -> (usize, usize) {
        let drawn =
            self.instances.iter().filter(|inst| !inst.is_hidden()).filter_map(|inst| self.meshes.get(inst.mesh));
        drawn.fold((0, 0), |(points, lines), m| match m.topology {
            Topology::Points => (points + m.primitive_count(), lines),
            Topology::Lines => (points, lines + m.primitive_count()),
            Topology::Triangles => (points, lines),
        })
    }

    /// Finds a camera by index (`"0"`, `"1"`, …) or by name.
    pub fn find_camera(&self, key: &str) -> Option<&Camera> {
        if let Ok(i) = key.parse::<usize>() {
            return self.cameras.get(i);
        }
        self.cameras.iter().find(|c| c.name.as_deref() == Some(key))
    }
}
