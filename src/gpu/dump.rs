//! The WGSL the GPU renderer compiles, written to a folder to be read
//! ([`GpuOptions::dump_wgsl`](super::GpuOptions::dump_wgsl), `HALFWAY_DUMP_WGSL`).
//!
//! The generic module is the shader as written; a baked one is generated per scene
//! (`specialize.rs`), and this is the way to see it. Each module is one file,
//! `<label>-<hash>.wgsl` (the hash is of its text, so a module compiled again, by this process
//! or the next, is the same file), written atomically and once per process. Failing to write is a warning, once: a
//! dump is for reading, and no frame depends on it.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use super::cache::fnv1a;

/// The files this process has written (or is writing), for every dump: each is written once,
/// where two renderers (or a renderer and its bake) compile the same module at the same time.
static WRITTEN: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);

/// Where the modules go.
#[derive(Debug)]
pub(crate) struct WgslDump {
    folder: PathBuf,
    warned: AtomicBool,
}

impl WgslDump {
    /// Dumping into `folder` (made where missing).
    pub fn new(folder: PathBuf) -> Self {
        WgslDump { folder, warned: AtomicBool::new(false) }
    }

    /// The file `source` is written to: `<label>-<hash>.wgsl`.
    pub fn file_name(label: &str, source: &str) -> String {
        format!("{label}-{:016x}.wgsl", fnv1a(source.as_bytes()))
    }

    /// Writes `source`, a module about to be compiled, unless this process wrote it already;
    /// says on stderr (the first time) where it cannot.
    pub fn write(&self, label: &str, source: &str) {
        let path = self.folder.join(WgslDump::file_name(label, source));
        let mut written = WRITTEN.lock().unwrap_or_else(|e| e.into_inner());
        if !written.get_or_insert_default().insert(path.clone()) {
            return;
        }
        drop(written);
        if let Err(e) = crate::output::write_atomic(&path, source.as_bytes())
            && !self.warned.swap(true, Ordering::Relaxed)
        {
            eprintln!("halfway: warning: the WGSL dump (HALFWAY_DUMP_WGSL) is not written: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_module_is_written_once_under_its_label_and_hash_and_a_failure_is_no_error() {
        let folder = std::env::temp_dir().join(format!("halfway-dump-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&folder);
        let dump = WgslDump::new(folder.join("modules"));
        dump.write("blinn_phong", "const A = 1u;\n");
        dump.write("blinn_phong", "const A = 1u;\n");
        dump.write("blinn_phong", "const A = 2u;\n");
        let mut names: Vec<String> = std::fs::read_dir(folder.join("modules"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        let mut expected = [
            WgslDump::file_name("blinn_phong", "const A = 1u;\n"),
            WgslDump::file_name("blinn_phong", "const A = 2u;\n"),
        ];
        expected.sort();
        assert_eq!(names, expected);
        assert_ne!(expected[0], expected[1]);
        assert!(expected[0].starts_with("blinn_phong-") && expected[0].ends_with(".wgsl"));
        let text = std::fs::read_to_string(folder.join("modules").join(&expected[0])).unwrap();
        assert!(text.starts_with("const A = "));
        // A folder that cannot be made (under a file): the write returns, with a warning.
        std::fs::write(folder.join("file"), b"").unwrap();
        let blocked = WgslDump::new(folder.join("file").join("modules"));
        blocked.write("blinn_phong", "const A = 1u;\n");
        assert!(blocked.warned.load(Ordering::Relaxed));
        let _ = std::fs::remove_dir_all(&folder);
    }
}
