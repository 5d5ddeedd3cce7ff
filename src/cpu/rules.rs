//! The rules the reference renders by, where a deliberate fault may bend them: one plain value
//! that the normal code path reads. The product build only ever holds [`Rules::STANDARD`]; the
//! `fault-injection` feature's `fault.rs` makes the others, so a faulty reference runs the same
//! code as the real one (the one `shading::shade`, the one rasterizer) with one rule changed.

use std::borrow::Cow;

use crate::scene::{Material, Scene};
use crate::shading::{self, Coefficients, SurfaceSamples, Terms};

use super::raster;

/// The reference's rules (see the module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rules {
    /// The parts of the equation evaluated (a term AOV narrows them further).
    pub terms: Terms,
    /// Whether coverage ties go to bottom-right edges instead of top-left ones.
    pub reversed_fill_rule: bool,
    /// Where the samples of a 4-sample pixel lie, in 1/256 of a pixel.
    pub four_samples: [[i64; 2]; 4],
    /// Rewrites a scene's inputs before it is read (`None`: the scene as given).
    pub inputs: Option<fn(&mut Scene)>,
    /// Rewrites the coefficients of a surface point, given its material and samples (`None`:
    /// [`shading::coefficients`] as they are).
    pub coefficients: Option<fn(Coefficients, &Material, &SurfaceSamples) -> Coefficients>,
}

impl Rules {
    /// The rules: the whole equation, the top-left rule, Vulkan's sample positions, the inputs as
    /// given.
    pub const STANDARD: Rules = Rules {
        terms: Terms::ALL,
        reversed_fill_rule: false,
        four_samples: raster::FOUR_SAMPLES,
        inputs: None,
        coefficients: None,
    };

    /// `scene` as the reference reads it.
    pub fn scene<'a>(&self, scene: &'a Scene) -> Cow<'a, Scene> {
        match self.inputs {
            Some(rewrite) => {
                let mut scene = scene.clone();
                rewrite(&mut scene);
                Cow::Owned(scene)
            }
            None => Cow::Borrowed(scene),
        }
    }

    /// The coefficients of a surface point of `material` where the textures and vertex color say
    /// `samples`.
    pub fn coefficients(&self, material: &Material, samples: &SurfaceSamples) -> Coefficients {
        let c = shading::coefficients(material, samples);
        match self.coefficients {
            Some(rewrite) => rewrite(c, material, samples),
            None => c,
        }
    }

    /// Where the samples of a pixel lie for `samples` per pixel (1 or 4), in 1/256 of a pixel.
    pub fn sample_offsets(&self, samples: u32) -> &[[i64; 2]] {
        if samples == 4 { &self.four_samples } else { &raster::CENTER }
    }
}
