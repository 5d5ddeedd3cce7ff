//! The `halfway` command line: argument types, value parsers and the render job.

pub mod args;
pub mod render;
pub mod values;
