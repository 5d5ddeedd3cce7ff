//! Writing files so that a failure never leaves a half-written or clobbered one.
//!
//! The bytes go to a temporary file in the destination's folder (so the rename cannot cross
//! file systems), are flushed to disk, and the file is then renamed over the destination in one
//! step. A failure removes the temporary file and leaves any earlier file as it was. The folders
//! a destination names are created first, so an output pattern such as `out/{scene}/{view}.png`
//! works in an empty folder.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Creating, writing or renaming a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The folder for a file could not be created.
    #[error("{}: cannot create this folder: {source}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The content could not be encoded.
    #[error("{}: {reason}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// Writes `bytes` to `path` atomically (temporary file, flush, rename), creating the folders it
/// names where they are missing.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    create_parent(path)?;
    let tmp = temporary_path(path);
    let io = |source| OutputError::Io { path: path.to_path_buf(), source };
    let result = (|| {
        let mut file = File::create(&tmp).map_err(io)?;
        file.write_all(bytes).map_err(io)?;
        file.sync_all().map_err(io)?;
        fs::rename(&tmp, path).map_err(io)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Creates the folder that will hold `path` (and the folders above it), where missing. An error
/// names the folder that could not be made.
fn create_parent(path: &Path) -> Result<(), OutputError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            fs::create_dir_all(dir).map_err(|source| OutputError::Folder { path: dir.to_path_buf(), source })
        }
        _ => Ok(()),
    }
}

/// `dir/.name.<pid>.tmp` beside the destination.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}
