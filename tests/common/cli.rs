//! Running the `halfway` binary from the tests.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `halfway` with `args` and waits for it.
pub fn halfway(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_halfway")).args(args).output().expect("run halfway")
}

/// The path of a bundled asset, `assets/<name>`.
pub fn asset(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets").join(name).to_string_lossy().into_owned()
}

/// A run's stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}
