//! What a batch tells its user: a progress bar on a terminal, one plain line per job
//! otherwise, errors always, a summary at the end, and `--log`'s JSON lines.

use std::fs::File;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{Value, json};

/// How one job ended.
pub enum Outcome {
    Rendered,
    /// Its outputs were all there already.
    Skipped,
    Failed(String),
}

/// One job's line in the log.
pub struct Record {
    pub scene: PathBuf,
    pub view: usize,
    pub outputs: Vec<PathBuf>,
    /// The camera used (name and world_from_camera), where the job got that far.
    pub camera: Option<Value>,
    pub ms: f64,
    pub outcome: Outcome,
}

/// How many jobs ended each way.
#[derive(Default)]
pub struct Summary {
    pub rendered: usize,
    pub skipped: usize,
    pub failed: usize,
    /// Jobs left when the batch stopped.
    pub not_run: usize,
}

/// Reports jobs as they end.
pub struct Reporter {
    /// A batch (more than one job) reports each job and a summary; a single picture only its
    /// errors, as a plain command does.
    batch: bool,
    quiet: bool,
    bar: Option<ProgressBar>,
    log: Option<(PathBuf, File)>,
    total: usize,
    summary: Summary,
}

impl Reporter {
    /// A reporter for `total` jobs; `log` is opened for appending.
    pub fn new(total: usize, batch: bool, quiet: bool, log: Option<&Path>) -> anyhow::Result<Reporter> {
        let log = match log {
            Some(path) => {
                let fail = |e: std::io::Error, at: &Path| anyhow::anyhow!("--log {}: {e}", at.display());
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| fail(e, dir))?;
                }
                let file =
                    std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| fail(e, path))?;
                Some((path.to_path_buf(), file))
            }
            None => None,
        };
        let bar = (batch && !quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{bar:32} {pos}/{len} jobs  {per_sec}  {elapsed} elapsed, {eta} left  {msg}",
            )
            .expect("a valid template");
            bar.set_style(style);
            bar.enable_steady_tick(Duration::from_millis(200));
            bar
        });
        Ok(Reporter { batch, quiet, bar, log, total, summary: Summary::default() })
    }

    /// Prints a line (a warning, a note) unless quiet, above the bar if there is one.
    pub fn note(&self, line: &str) {
        if !self.quiet {
            self.print(line);
        }
    }

    fn print(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// One job has ended.
    pub fn report(&mut self, record: Record) {
        let done = self.summary.rendered + self.summary.skipped + self.summary.failed + 1;
        let what = format!("{} view {}", record.scene.display(), record.view);
        match &record.outcome {
            Outcome::Rendered => {
                self.summary.rendered += 1;
                if self.batch && !self.quiet && self.bar.is_none() {
                    eprintln!(
                        "halfway: [{done}/{}] {what}: {} ({:.0} ms)",
                        self.total,
                        record.outputs[0].display(),
                        record.ms
                    );
                }
            }
            Outcome::Skipped => {
                self.summary.skipped += 1;
                if self.batch && !self.quiet && self.bar.is_none() {
                    eprintln!(
                        "halfway: [{done}/{}] {what}: {} exists, skipped",
                        self.total,
                        record.outputs[0].display()
                    );
                }
            }
            Outcome::Failed(error) => {
                self.summary.failed += 1;
                let line = if self.batch {
                    format!("halfway: error: {what}: {error}")
                } else {
                    format!("halfway: error: {error}")
                };
                self.print(&line);
            }
        }
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
        self.log(&record);
    }

    fn log(&mut self, record: &Record) {
        let Some((path, file)) = &mut self.log else { return };
        let (status, error) = match &record.outcome {
            Outcome::Rendered => ("rendered", None),
            Outcome::Skipped => ("skipped", None),
            Outcome::Failed(e) => ("failed", Some(e.as_str())),
        };
        let line = json!({
            "scene": record.scene.display().to_string(),
            "view": record.view,
            "outputs": record.outputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "camera": record.camera,
            "ms": (record.ms * 1000.0).round() / 1000.0,
            "status": status,
            "error": error,
        });
        if let Err(e) = writeln!(file, "{line}") {
            let message = format!("halfway: error: --log {}: {e}", path.display());
            self.log = None;
            self.print(&message);
        }
    }

    /// The batch stops before its end, for `reason`: said once, whatever `quiet` says; the jobs
    /// not run are counted in the summary.
    pub fn stop(&self, reason: &str) {
        self.print(&format!("halfway: error: stopping the batch: {reason}"));
    }

    /// Ends the batch: clears the bar and prints the summary line (a batch's, unless quiet).
    pub fn finish(self) -> Summary {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        let s = &self.summary;
        let not_run = self.total - (s.rendered + s.skipped + s.failed);
        if self.batch && !self.quiet {
            let stopped = if not_run > 0 { format!(", {not_run} not run (stopped)") } else { String::new() };
            eprintln!(
                "halfway: {} job{}: {} rendered, {} skipped (outputs exist), {} failed{stopped}",
                self.total,
                if self.total == 1 { "" } else { "s" },
                s.rendered,
                s.skipped,
                s.failed
            );
        }
        let mut summary = self.summary;
        summary.not_run = not_run;
        summary
    }
}
