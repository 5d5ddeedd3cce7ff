//! The `halfway` command line: argument types, value parsers and the render job.

pub mod args;
#[cfg(feature = "bench")]
pub mod bench;
pub mod golden;
pub mod info;
pub mod render;
pub mod values;
