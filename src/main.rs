//! The `halfway` command: a thin client of the library.
//!
//! Exit codes: 0 success, 1 a mismatch (`compare`, `golden`), 2 error (with one line on stderr
//! saying what is wrong).

mod cli;

use std::process::ExitCode;

use clap::Parser;
use cli::args::{Cli, Command};

fn main() -> ExitCode {
    keep_freed_memory();
    let runtime_dir = quiet_vulkan_loader();
    let result = run(Cli::parse());
    if let Some(dir) = runtime_dir {
        let _ = std::fs::remove_dir(dir);
    }
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("halfway: error: {}", cli::message(&e));
            ExitCode::from(2)
        }
    }
}

/// Tells glibc's allocator to keep freed memory for reuse instead of handing it back to the
/// kernel at once. llvmpipe allocates and frees its binning memory (tens of MB for a large
/// mesh) every frame; returned to the kernel, every page of it faults in again on the next
/// frame (measured: 13% of a 1M-triangle frame in page faults; `halfway bench
/// --peer-turntable`). The process keeps its peak, which a renderer reaches on its first frame
/// anyway. Environment variables (`MALLOC_TRIM_THRESHOLD_`, `MALLOC_MMAP_THRESHOLD_`) do the same
/// for any program that embeds halfway.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
        }
        // glibc's <malloc.h>: M_TRIM_THRESHOLD -1, M_MMAP_THRESHOLD -3.
        const M_TRIM_THRESHOLD: std::ffi::c_int = -1;
        const M_MMAP_THRESHOLD: std::ffi::c_int = -3;
        // SAFETY: mallopt only sets allocator parameters; it is called before any thread exists.
        unsafe {
            mallopt(M_TRIM_THRESHOLD, 1 << 30);
            mallopt(M_MMAP_THRESHOLD, 64 << 20);
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Render(args) => cli::render::render(*args),
        Command::Probe(args) => cli::probe::probe(*args),
        Command::Golden(args) => cli::golden::golden(args),
        Command::Compare(args) => cli::golden::compare(args),
        #[cfg(feature = "bench")]
        Command::Bench(args) => cli::bench::bench(args).map(|()| ExitCode::SUCCESS),
        Command::Info(args) => {
            let options = halfway::ImportOptions::default()
                .with_scene(args.scene)
                .with_allow_outside(args.allow_outside)
                .with_max_texture_size(args.max_texture_size);
            let imported = halfway::load_gltf(&args.file, &options)?;
            if args.json {
                println!("{:#}", cli::info::json(&args.file, &imported));
            } else {
                print!("{}", cli::info::text(&args.file, &imported));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Adapters(args) => {
            let adapters = halfway::list_adapters(args.api.map(Into::into));
            if adapters.is_empty() {
                anyhow::bail!(halfway::GpuError::NoAdapter { api: args.api.map(Into::into) });
            }
            for (i, a) in adapters.iter().enumerate() {
                println!("{} {a}", if i == 0 { "*" } else { " " });
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Mesa's Vulkan driver prints "XDG_RUNTIME_DIR is invalid or not set" when it is unset; give it
/// a private, empty folder for the life of the process so the only lines on stderr are ours.
#[cfg(unix)]
fn quiet_vulkan_loader() -> Option<std::path::PathBuf> {
    use std::os::unix::fs::DirBuilderExt;
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return None;
    }
    let dir = std::env::temp_dir().join(format!("halfway-runtime-{}", std::process::id()));
    std::fs::DirBuilder::new().mode(0o700).create(&dir).ok()?;
    // SAFETY: called first thing in main, before any thread exists.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    Some(dir)
}

#[cfg(not(unix))]
fn quiet_vulkan_loader() -> Option<std::path::PathBuf> {
    None
}
