//! The values the pipeline keys (`specialize.rs`) hold, as types: which material kind, which
//! cones, which output, which textures. Each is a closed enum or a set of flags, so a key holds
//! only what the shader has a branch for; its number is the WGSL's constant of the same name
//! (`shaders/layout.wgsl`), and appears only where it becomes an override constant
//! (`Specialization::constants`). `shader_tests.rs` holds each number to the shader's.
//!
//! The scene's own enums stand for themselves where the key's choice is theirs
//! ([`SpecularModel`](crate::SpecularModel), [`Tonemap`]); their
//! numbers are [`specular_constant`](super::uniforms::specular_constant) and [`tonemap_constant`].

use crate::aov::Aov;
use crate::render::Tonemap;

/// `KIND`: where a draw's coefficients come from (WGSL `KIND_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum MaterialKind {
    /// `KIND_CONSTANT`: the lecture's coefficients as stated (and every plain draw's).
    Constant = 0,
    /// `KIND_CONVERTED`: converted from glTF's metallic-roughness.
    Converted = 1,
    /// `KIND_UNLIT`: KHR_materials_unlit, the base color alone.
    Unlit = 2,
    /// `KIND_SPECULAR_GLOSSINESS`: converted from KHR_materials_pbrSpecularGlossiness.
    SpecularGlossiness = 3,
}

impl MaterialKind {
    /// Every kind, in the order of their numbers.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub const ALL: [MaterialKind; 4] =
        [MaterialKind::Constant, MaterialKind::Converted, MaterialKind::Unlit, MaterialKind::SpecularGlossiness];

    /// The WGSL constant it is.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub fn wgsl_name(self) -> &'static str {
        match self {
            MaterialKind::Constant => "KIND_CONSTANT",
            MaterialKind::Converted => "KIND_CONVERTED",
            MaterialKind::Unlit => "KIND_UNLIT",
            MaterialKind::SpecularGlossiness => "KIND_SPECULAR_GLOSSINESS",
        }
    }
}

/// `SPOT_CONES`: which cone models the spot lights of a scene use (WGSL `CONES_*`). A scene of
/// no spot light is [`Cones::Lecture`], whose loop then runs no times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Cones {
    /// `CONES_LECTURE`: the lecture's cones alone.
    #[default]
    Lecture = 0,
    /// `CONES_SMOOTH`: glTF's smooth cones alone.
    Smooth = 1,
    /// `CONES_BOTH`: some of each, chosen per light.
    Both = 2,
}

impl Cones {
    /// Every value, in the order of their numbers.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub const ALL: [Cones; 3] = [Cones::Lecture, Cones::Smooth, Cones::Both];

    /// The value for spot lights of which some are the lecture's (`lecture`) and some glTF's
    /// smooth ones (`smooth`).
    pub fn of(lecture: bool, smooth: bool) -> Self {
        match (lecture, smooth) {
            (true, true) => Cones::Both,
            (false, true) => Cones::Smooth,
            _ => Cones::Lecture,
        }
    }

    /// The WGSL constant it is.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub fn wgsl_name(self) -> &'static str {
        match self {
            Cones::Lecture => "CONES_LECTURE",
            Cones::Smooth => "CONES_SMOOTH",
            Cones::Both => "CONES_BOTH",
        }
    }
}

/// `SPOT_MAPS`: the maps that a scene's spot lights cast (WGSL `MAPS_*`), by their cones
/// ([`spot_casts_through_cube`](crate::shadow::spot_casts_through_cube)), so that a pipeline
/// whose spots are all of one way has the other way's code dropped (llvmpipe would run both,
/// masked, and build both into every pipeline). A scene of no spot light is
/// [`SpotMaps::OneFace`], whose loop then runs no times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum SpotMaps {
    /// `MAPS_EITHER`: some of each, chosen per light by its record.
    Either = 0,
    /// `MAPS_ONE_FACE`: one perspective map each.
    #[default]
    OneFace = 1,
    /// `MAPS_CUBE`: a cube each.
    Cube = 6,
}

impl SpotMaps {
    /// Every value.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub const ALL: [SpotMaps; 3] = [SpotMaps::Either, SpotMaps::OneFace, SpotMaps::Cube];

    /// The value for spot lights of which some cast through one map (`one_face`) and some
    /// through a cube (`cube`).
    pub fn of(one_face: bool, cube: bool) -> Self {
        match (one_face, cube) {
            (true, true) => SpotMaps::Either,
            (false, true) => SpotMaps::Cube,
            _ => SpotMaps::OneFace,
        }
    }

    /// The WGSL constant it is.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub fn wgsl_name(self) -> &'static str {
        match self {
            SpotMaps::Either => "MAPS_EITHER",
            SpotMaps::OneFace => "MAPS_ONE_FACE",
            SpotMaps::Cube => "MAPS_CUBE",
        }
    }
}

/// `AOV`: what a pass writes, the picture, one of its terms or a surface AOV (WGSL `AOV_*`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Output {
    /// `AOV_COLOR`: the picture.
    #[default]
    Color = 0,
    /// `AOV_EMISSIVE`.
    Emissive = 1,
    /// `AOV_AMBIENT`.
    Ambient = 2,
    /// `AOV_DIFFUSE`.
    Diffuse = 3,
    /// `AOV_SPECULAR`.
    Specular = 4,
    /// `AOV_DEPTH`.
    Depth = 5,
    /// `AOV_NORMAL`.
    Normal = 6,
    /// `AOV_POSITION`: world positions (a flow's pass writes the moved ones).
    Position = 7,
    /// `AOV_INSTANCE`.
    Instance = 8,
    /// `AOV_MATERIAL`.
    Material = 9,
    /// `AOV_SHADOW`.
    Shadow = 10,
}

impl Output {
    /// Every output, in the order of their numbers.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub const ALL: [Output; 11] = [
        Output::Color,
        Output::Emissive,
        Output::Ambient,
        Output::Diffuse,
        Output::Specular,
        Output::Depth,
        Output::Normal,
        Output::Position,
        Output::Instance,
        Output::Material,
        Output::Shadow,
    ];

    /// What a pass that writes `aov` writes (the picture for `None`).
    pub fn of(aov: Option<Aov>) -> Self {
        match aov {
            None => Output::Color,
            Some(Aov::Emissive) => Output::Emissive,
            Some(Aov::Ambient) => Output::Ambient,
            Some(Aov::Diffuse) => Output::Diffuse,
            Some(Aov::Specular) => Output::Specular,
            // The distance AOV is made from the depth pass (`aov/distance.rs`).
            Some(Aov::Depth | Aov::Distance) => Output::Depth,
            Some(Aov::Normal) => Output::Normal,
            // A flow's pass writes the moved positions (`aov/flow.rs`).
            Some(Aov::Position | Aov::Flow | Aov::BackwardFlow) => Output::Position,
            Some(Aov::Instance) => Output::Instance,
            Some(Aov::Material) => Output::Material,
            Some(Aov::Shadow) => Output::Shadow,
        }
    }

    /// The WGSL constant it is.
    #[cfg(test)] // what `shader_tests.rs` walks
    pub fn wgsl_name(self) -> &'static str {
        match self {
            Output::Color => "AOV_COLOR",
            Output::Emissive => "AOV_EMISSIVE",
            Output::Ambient => "AOV_AMBIENT",
            Output::Diffuse => "AOV_DIFFUSE",
            Output::Specular => "AOV_SPECULAR",
            Output::Depth => "AOV_DEPTH",
            Output::Normal => "AOV_NORMAL",
            Output::Position => "AOV_POSITION",
            Output::Instance => "AOV_INSTANCE",
            Output::Material => "AOV_MATERIAL",
            Output::Shadow => "AOV_SHADOW",
        }
    }
}

/// `TEXTURES`: which of a material's texture slots hold a texture, as the WGSL's `TEXTURE_*`
/// bits. Made only from its constants, so it holds no bit the shader has no slot for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Textures(u32);

impl Textures {
    /// None.
    pub const NONE: Textures = Textures(0);
    /// `TEXTURE_BASE`.
    pub const BASE: Textures = Textures(1);
    /// `TEXTURE_METALLIC_ROUGHNESS`.
    pub const METALLIC_ROUGHNESS: Textures = Textures(2);
    /// `TEXTURE_EMISSIVE`.
    pub const EMISSIVE: Textures = Textures(4);
    /// `TEXTURE_NORMAL`.
    pub const NORMAL: Textures = Textures(8);
    /// `TEXTURE_OCCLUSION`.
    pub const OCCLUSION: Textures = Textures(16);
    /// `TEXTURE_CLEARCOAT`.
    pub const CLEARCOAT: Textures = Textures(32);
    /// `TEXTURE_CLEARCOAT_ROUGHNESS`.
    pub const CLEARCOAT_ROUGHNESS: Textures = Textures(64);
    /// `TEXTURE_CLEARCOAT_NORMAL`.
    pub const CLEARCOAT_NORMAL: Textures = Textures(128);
    /// `TEXTURE_SPECULAR`.
    pub const SPECULAR: Textures = Textures(256);
    /// `TEXTURE_SPECULAR_COLOR`.
    pub const SPECULAR_COLOR: Textures = Textures(512);

    /// Each slot's bit with the name of its WGSL constant, in the order of the material's slots
    /// (`MaterialTextures::slots`).
    pub const ALL: [(Textures, &'static str); 10] = [
        (Textures::BASE, "TEXTURE_BASE"),
        (Textures::METALLIC_ROUGHNESS, "TEXTURE_METALLIC_ROUGHNESS"),
        (Textures::EMISSIVE, "TEXTURE_EMISSIVE"),
        (Textures::NORMAL, "TEXTURE_NORMAL"),
        (Textures::OCCLUSION, "TEXTURE_OCCLUSION"),
        (Textures::CLEARCOAT, "TEXTURE_CLEARCOAT"),
        (Textures::CLEARCOAT_ROUGHNESS, "TEXTURE_CLEARCOAT_ROUGHNESS"),
        (Textures::CLEARCOAT_NORMAL, "TEXTURE_CLEARCOAT_NORMAL"),
        (Textures::SPECULAR, "TEXTURE_SPECULAR"),
        (Textures::SPECULAR_COLOR, "TEXTURE_SPECULAR_COLOR"),
    ];

    /// The slots of both.
    pub const fn with(self, other: Textures) -> Textures {
        Textures(self.0 | other.0)
    }

    /// Whether it has no slot.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Its bits, as the override constant takes them.
    pub fn bits(self) -> u32 {
        self.0
    }
}

/// The WGSL `TONEMAP_*` of a tone map.
pub fn tonemap_constant(tonemap: Tonemap) -> u32 {
    match tonemap {
        Tonemap::None => 0,
        Tonemap::Aces => 1,
        Tonemap::KhronosNeutral => 2,
    }
}

/// The WGSL constant a tone map's number is.
#[cfg(test)] // what `shader_tests.rs` walks
pub fn tonemap_wgsl_name(tonemap: Tonemap) -> &'static str {
    match tonemap {
        Tonemap::None => "TONEMAP_NONE",
        Tonemap::Aces => "TONEMAP_ACES",
        Tonemap::KhronosNeutral => "TONEMAP_KHRONOS_NEUTRAL",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_enum_numbers_its_values_in_order_and_each_texture_bit_is_its_own() {
        // `ALL` is what the shader test walks: a value left out of it, or two of one number,
        // would go unchecked.
        assert!(MaterialKind::ALL.iter().enumerate().all(|(i, k)| *k as usize == i));
        assert!(Cones::ALL.iter().enumerate().all(|(i, c)| *c as usize == i));
        assert!(Output::ALL.iter().enumerate().all(|(i, o)| *o as usize == i));
        for (i, (bit, _)) in Textures::ALL.iter().enumerate() {
            assert_eq!(bit.bits(), 1 << i, "slot {i}");
        }
        let all = Textures::ALL.iter().fold(Textures::NONE, |set, (bit, _)| set.with(*bit));
        assert_eq!(all.bits(), (1 << 10) - 1);
        assert!(Textures::NONE.is_empty() && !Textures::BASE.is_empty());
    }

    #[test]
    fn cones_and_outputs_come_from_what_the_scene_and_pass_have() {
        assert_eq!(Cones::of(false, false), Cones::Lecture);
        assert_eq!(Cones::of(true, false), Cones::Lecture);
        assert_eq!(Cones::of(false, true), Cones::Smooth);
        assert_eq!(Cones::of(true, true), Cones::Both);
        assert_eq!(Output::of(None), Output::Color);
        // The flows are the position pass of moved vertices.
        for aov in [Aov::Position, Aov::Flow, Aov::BackwardFlow] {
            assert_eq!(Output::of(Some(aov)), Output::Position);
        }
        assert_eq!(Output::of(Some(Aov::Shadow)), Output::Shadow);
    }
}
