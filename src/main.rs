//! The `halfway` command: a thin client of the library.
//!
//! Exit codes: 0 success, 1 a mismatch (`compare`, `golden`), 2 error (with one line on stderr
//! saying what is wrong).

mod cli;

use std::process::ExitCode;

use clap::Parser;
use cli::args::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.command.draws_shadow_maps() {
        // SAFETY: first thing in main, before any thread exists.
        unsafe { cli::huge_pages::ask_for_huge_pages() };
    }
    let gpu = cli.command.adapter().map(|a| a.options()).unwrap_or_default();
    // SAFETY: first thing in main, before any thread exists. A quiet Vulkan loader, and with
    // --no-cache nothing compiled on disk, the driver's cache included; undone when dropped.
    let _driver = unsafe { halfway::DriverEnvironment::prepare(&gpu) };
    if cli.command.few_samples_per_shader() && std::env::var_os("GALLIVM_PERF").is_none() {
        // SAFETY: as above. A suite renders each case once, a batch each file once: llvmpipe's
        // compile is then most of the GPU time. Without LLVM's optimization passes a suite is a
        // quarter faster and a never-seen model's picture half; the frames are bit for bit the
        // same (tests/golden_suite.rs checks that).
        unsafe { std::env::set_var("GALLIVM_PERF", "no_aos_sampling,nopt") };
    }
    // While there is one thread: `render` imports its first scene on a thread of its own while
    // the device is made, and the library's choice of llvmpipe's sampling path writes the
    // environment.
    halfway::choose_llvmpipe_sampling();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("halfway: error: {}", cli::message(&e));
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Render(args) => cli::render::render(*args),
        Command::Probe(args) => cli::probe::probe(*args),
        Command::Golden(args) => cli::golden::golden(args),
        Command::Compare(args) => cli::golden::compare(args),
        Command::Info(args) => {
            let options = halfway::ImportOptions::default()
                .with_scene(args.scene)
                .with_allow_outside(args.allow_outside)
                .with_max_texture_size(args.max_texture_size);
            let imported = halfway::load_gltf(&args.file, &options)?;
            if args.json {
                let mut report = cli::info::json(&args.file, &imported);
                if args.timing {
                    report["timing"] = cli::info::timing_json(&imported.timing);
                }
                println!("{report:#}");
            } else {
                print!("{}", cli::info::text(&args.file, &imported));
                if args.timing {
                    print!("{}", cli::info::timing_text(&imported.timing));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Adapters(args) => {
            let adapters = halfway::list_adapters(args.api.map(Into::into));
            if adapters.is_empty() {
                anyhow::bail!(halfway::GpuError::NoAdapter { api: args.api.map(Into::into) });
            }
            for (i, a) in adapters.iter().enumerate() {
                println!("{} {i}: {a}", if i == 0 { "*" } else { " " });
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
