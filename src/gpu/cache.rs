//! The pipeline cache on disk: what the driver compiled, kept from one process to the next.
//!
//! One file per adapter, driver and version of halfway, `<folder>/pipelines-<key>.bin`, read when
//! a renderer is made and written when it is dropped, atomically (a temporary file renamed over
//! the old one), so that two processes writing at once leave one whole file, and a crash none
//! half-written. A file is trusted only if its header names this version of halfway, this
//! adapter and this driver, and its checksum holds: anything else (a corrupt, truncated or
//! foreign file) is ignored with a warning and replaced at the next write. The driver checks its
//! own part of the data again. The folder is [`PipelineCache`]'s.

use std::path::PathBuf;

use wgpu::AdapterInfo;

use super::context::PipelineCache;
use crate::output::{OutputError, write_atomic};

/// The first bytes of every cache file.
const MAGIC: &[u8; 8] = b"halfway\x01";

/// FNV-1a, 64 bits: the checksum of the data and the file's key (not a defence against
/// tampering: a file in the user's own cache folder is the user's).
pub(super) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// The cache file of one adapter and driver.
#[derive(Clone, Debug)]
pub struct DiskCache {
    /// The file.
    pub path: PathBuf,
    /// What the file must have been written for: halfway's version, the adapter, its driver.
    identity: String,
}

/// The folder [`PipelineCache::Default`] means: `$XDG_CACHE_HOME/halfway`, else
/// `$HOME/.cache/halfway`.
fn default_folder() -> Option<PathBuf> {
    let nonempty = |name| std::env::var_os(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    nonempty("XDG_CACHE_HOME").or_else(|| nonempty("HOME").map(|h| h.join(".cache"))).map(|c| c.join("halfway"))
}

impl DiskCache {
    /// The cache file for `adapter` where `setting` keeps one.
    pub fn locate(setting: &PipelineCache, adapter: &AdapterInfo) -> Option<DiskCache> {
        let folder = match setting {
            PipelineCache::Off => return None,
            PipelineCache::At(folder) => folder.clone(),
            PipelineCache::Default => default_folder()?,
        };
        let identity = format!(
            "halfway {}\n{}\n{:?} {:04x}:{:04x}\n{}\n{}",
            env!("CARGO_PKG_VERSION"),
            adapter.name,
            adapter.backend,
            adapter.vendor,
            adapter.device,
            adapter.driver,
            adapter.driver_info
        );
        let path = folder.join(format!("pipelines-{:016x}.bin", fnv1a(identity.as_bytes())));
        Some(DiskCache { path, identity })
    }

    /// The driver's data the file holds: `Ok(None)` where there is no file yet, `Err` with
    /// why where the file cannot be trusted (it is then ignored).
    pub fn load(&self) -> Result<Option<Vec<u8>>, String> {
        let bytes = match std::fs::read(&self.path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("{}: {e}", self.path.display())),
        };
        self.parse(&bytes).map(Some).map_err(|why| format!("{}: {why}; ignored", self.path.display()))
    }

    fn parse(&self, bytes: &[u8]) -> Result<Vec<u8>, &'static str> {
        let rest = bytes.strip_prefix(MAGIC).ok_or("not a halfway pipeline cache")?;
        let (identity, rest) = take_sized(rest).ok_or("truncated")?;
        if identity != self.identity.as_bytes() {
            return Err("written for another adapter, driver or version of halfway");
        }
        let (checksum, data) = rest.split_first_chunk::<8>().ok_or("truncated")?;
        let (length, data) = data.split_first_chunk::<8>().ok_or("truncated")?;
        if u64::from_le_bytes(*length) != data.len() as u64 {
            return Err("truncated");
        }
        if u64::from_le_bytes(*checksum) != fnv1a(data) {
            return Err("its checksum does not hold");
        }
        Ok(data.to_vec())
    }

    /// Writes `data` (the driver's) as the file, atomically, making its folder if needed.
    pub fn store(&self, data: &[u8]) -> Result<(), OutputError> {
        let mut bytes = Vec::with_capacity(data.len() + self.identity.len() + 32);
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&(self.identity.len() as u64).to_le_bytes());
        bytes.extend_from_slice(self.identity.as_bytes());
        bytes.extend_from_slice(&fnv1a(data).to_le_bytes());
        bytes.extend_from_slice(&(data.len() as u64).to_le_bytes());
        bytes.extend_from_slice(data);
        write_atomic(&self.path, &bytes)
    }
}

/// A length-prefixed (u64, little-endian) field and what follows it.
fn take_sized(bytes: &[u8]) -> Option<(&[u8], &[u8])> {
    let (length, rest) = bytes.split_first_chunk::<8>()?;
    let length = usize::try_from(u64::from_le_bytes(*length)).ok()?;
    (rest.len() >= length).then(|| rest.split_at(length))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn adapter(name: &str) -> AdapterInfo {
        AdapterInfo {
            name: name.into(),
            driver: "llvmpipe".into(),
            driver_info: "Mesa 22.3.6".into(),
            ..AdapterInfo::new(wgpu::DeviceType::Cpu, wgpu::Backend::Vulkan)
        }
    }

    #[test]
    fn a_stored_cache_loads_back_and_anything_else_is_refused_with_a_reason() {
        let dir = std::env::temp_dir().join(format!("halfway-cache-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cache = DiskCache::locate(&PipelineCache::At(dir.join("deeper")), &adapter("llvmpipe")).unwrap();
        assert_eq!(cache.load(), Ok(None), "no file yet");
        cache.store(b"the driver's bytes").unwrap();
        assert_eq!(cache.load(), Ok(Some(b"the driver's bytes".to_vec())));
        // Another adapter has a file of its own, and would refuse this one.
        let other = DiskCache::locate(&PipelineCache::At(dir.join("deeper")), &adapter("a GPU")).unwrap();
        assert_ne!(other.path, cache.path);
        std::fs::copy(&cache.path, &other.path).unwrap();
        assert!(other.load().unwrap_err().contains("another adapter"));
        // A flipped byte, a truncation, a file of another program.
        let mut bytes = std::fs::read(&cache.path).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 1;
        std::fs::write(&cache.path, &bytes).unwrap();
        assert!(cache.load().unwrap_err().contains("checksum"));
        std::fs::write(&cache.path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(cache.load().unwrap_err().contains("truncated"));
        std::fs::write(&cache.path, b"\x89PNG...").unwrap();
        assert!(cache.load().unwrap_err().contains("not a halfway pipeline cache"));
        assert!(DiskCache::locate(&PipelineCache::Off, &adapter("llvmpipe")).is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
