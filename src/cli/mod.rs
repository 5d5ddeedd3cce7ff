//! The `halfway` command line: argument types, value parsers and the render job.

pub mod args;
pub mod batch;
#[cfg(feature = "bench")]
pub mod bench;
pub mod cameras;
pub mod golden;
pub mod info;
pub mod probe;
pub mod progress;
pub mod render;
pub mod sidecar;
pub mod values;
