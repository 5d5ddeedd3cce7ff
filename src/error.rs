//! The library's error type: one enum over the errors of each stage.

use crate::gpu::GpuError;
use crate::output::OutputError;
use crate::scene::SceneError;

/// Anything the library can fail with. Each variant's message names the file, item or option at
/// fault.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene breaks a rule of the model.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A glTF file could not be imported.
    #[error(transparent)]
    Import(#[from] crate::scene::gltf::ImportError),
    /// The view cannot be rendered.
    #[error(transparent)]
    View(#[from] crate::render::ViewError),
    /// The GPU side failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// Writing an output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}
