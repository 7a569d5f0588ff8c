//! The reusable batch engine behind `freexo convert` (and later stages such as `angles`):
//! input discovery, a rayon pool of `--jobs` workers running one closure per file, a progress
//! bar on a TTY (plain lines otherwise), per-file errors collected into a summary table and
//! `OUT/<stage>-report.json`, atomic writes and the resumability check.
//!
//! ```no_run
//! use freexo_io::batch::{self, BatchConfig, Outcome};
//! # fn main() -> freexo_io::Result<()> {
//! let inputs = batch::discover(&["data".into()], |p| p.extension().is_some_and(|e| e == "parquet"))?;
//! let cfg = BatchConfig::new("angles", "out".into()).jobs(2);
//! let report = batch::run(&cfg, &inputs, |input| {
//!     // … read input.path, write outputs with batch::write_atomic …
//!     Ok(Outcome::Done { outputs: vec![], frames: 0, warnings: vec![] })
//! });
//! eprint!("{}", report.summary_table());
//! report.write_json(&cfg)?;
//! std::process::exit(report.exit_code(batch::MaxFailed::default()).into());
//! # }
//! ```

pub use crate::atomic::{write_atomic, write_atomic_sync, write_bytes};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// One discovered input file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Input {
    /// Path to read.
    pub path: PathBuf,
    /// Path relative to the directory it was found under (the file name for files given
    /// directly); outputs mirror it under `OUT`.
    pub rel: PathBuf,
}

/// Output names of `inputs`, one per input, unique within each relative folder: `stem(rel)`,
/// or the input's whole file name when another input of the same folder has the same stem
/// (the same trial exported as C3D, CSV and TRC → `trial.c3d`, `trial.csv`, `trial.trc`).
/// The one naming rule of `freexo convert` and `freexo angles`: no two inputs of a run write
/// the same file.
pub fn output_names(inputs: &[Input], stem: impl Fn(&Path) -> String) -> Vec<String> {
    let key = |i: &Input| {
        let dir = i.rel.parent().map(Path::to_path_buf).unwrap_or_default();
        (dir, stem(&i.rel))
    };
    let mut count: std::collections::HashMap<(PathBuf, String), usize> =
        std::collections::HashMap::new();
    for i in inputs {
        *count.entry(key(i)).or_default() += 1;
    }
    inputs
        .iter()
        .map(|i| {
            let k = key(i);
            match i.rel.file_name() {
                Some(name) if count[&k] > 1 => name.to_string_lossy().into_owned(),
                _ => k.1,
            }
        })
        .collect()
}

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// A bar when stderr is a terminal, plain lines otherwise.
    Auto,
    /// Always plain lines on stderr (`[3/25] ok path`).
    Plain,
    /// Nothing.
    Quiet,
}

/// Configuration of one batch run.
#[derive(Debug, Clone)]
pub struct BatchConfig {
    /// Stage name (`convert`, `angles`, …): names the report file `<stage>-report.json`.
    pub stage: String,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Progress display.
    pub progress: Progress,
}

impl BatchConfig {
    /// A config with one job per available core and [`Progress::Auto`].
    pub fn new(stage: &str, out_dir: PathBuf) -> Self {
        Self {
            stage: stage.into(),
            out_dir,
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            progress: Progress::Auto,
        }
    }

    /// Sets the number of worker threads (0 → 1).
    pub fn jobs(mut self, jobs: usize) -> Self {
        self.jobs = jobs.max(1);
        self
    }

    /// Sets the progress display.
    pub fn progress(mut self, progress: Progress) -> Self {
        self.progress = progress;
        self
    }

    /// Path of the JSON report: `OUT/<stage>-report.json`.
    pub fn report_path(&self) -> PathBuf {
        self.out_dir.join(format!("{}-report.json", self.stage))
    }
}

/// What the per-file closure did when it succeeded.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Outputs written.
    Done {
        /// Files written.
        outputs: Vec<PathBuf>,
        /// Frames processed (for frames/s figures).
        frames: usize,
        /// The fallbacks and degraded methods taken for this file (`freexo_study::warnings`
        /// messages, as the outputs' `freexo.warnings` hold them): shown on the file's status
        /// line, in the summary and in the JSON report.
        warnings: Vec<String>,
    },
    /// Nothing to do (e.g. outputs up to date).
    Skipped {
        /// Why, e.g. "up to date (same source sha256)".
        reason: String,
        /// The existing outputs.
        outputs: Vec<PathBuf>,
    },
}

/// Status of one file in a report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Processed.
    Ok,
    /// Skipped (up to date).
    Skipped,
    /// Failed; see the message.
    Failed,
}

/// One file's line of the report.
#[derive(Debug, Clone, Serialize)]
pub struct FileReport {
    /// Input path.
    pub input: PathBuf,
    /// Result.
    pub status: Status,
    /// Outputs written or found up to date.
    pub outputs: Vec<PathBuf>,
    /// Frames processed.
    pub frames: usize,
    /// Wall time spent on this file, s.
    pub seconds: f64,
    /// Error or skip reason; empty when ok.
    pub message: String,
    /// Warnings of an ok file ([`Outcome::Done`]'s).
    pub warnings: Vec<String>,
}

impl FileReport {
    /// The message column of the summary and the tail of the status line: the error or skip
    /// reason, else the warnings ([`warnings_summary`]: `1 warning: …`).
    pub fn note(&self) -> String {
        if self.message.is_empty() {
            warnings_summary(&self.warnings)
        } else {
            self.message.clone()
        }
    }
}

/// Inputs that a stage processed together, for the summary: `freexo angles` lists each
/// session (subject and session, its trials, how `Oc` was obtained), since `Oc` is fitted
/// once per session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputGroup {
    /// What the group is, e.g. `session unknown / session1`.
    pub name: String,
    /// Its members (trial names).
    pub members: Vec<String>,
    /// One line about the group, e.g. how `Oc` was obtained.
    pub note: String,
}

/// The result of a batch run, written to `OUT/<stage>-report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct BatchReport {
    /// Stage name.
    pub stage: String,
    /// Worker threads used.
    pub jobs: usize,
    /// Files processed.
    pub n_ok: usize,
    /// Files skipped.
    pub n_skipped: usize,
    /// Files failed.
    pub n_failed: usize,
    /// Ok files with at least one warning.
    pub n_warned: usize,
    /// Frames processed by the ok files.
    pub frames: usize,
    /// Wall time of the whole batch, s.
    pub elapsed_s: f64,
    /// One entry per input, in input order.
    pub files: Vec<FileReport>,
    /// Inputs processed together (`freexo angles`: one per session), in order; empty for
    /// stages that process each file alone.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<InputGroup>,
}

/// Exit code of a batch whose every input was handled, its failed files (if any) within
/// `--max-failed` ([`MaxFailed::exit_code`]).
pub const EXIT_OK: u8 = 0;
/// Exit code of a job that failed itself: an input path missing, the output not writable, an
/// engine aborted. (Not a count of files: the batch did not finish.)
pub const EXIT_JOB_FAILED: u8 = 1;
/// Exit code of a usage error: a bad option or value (clap's and argparse's code).
pub const EXIT_USAGE: u8 = 2;
/// Exit code of a batch that finished (every input handled, the outputs of the good files
/// complete, every failed file named in the summary and the report) with more failed files
/// than `--max-failed` allows.
pub const EXIT_TOO_MANY_FAILED: u8 = 3;

/// How many failed files a batch tolerates before it exits with [`EXIT_TOO_MANY_FAILED`]:
/// `--max-failed N` (a count) or `--max-failed P%` (a percentage of the inputs, at most six
/// decimals). The default, `0`, tolerates none. One rule for `freexo convert`, `freexo
/// angles` and the Spark and Ray conversions (`freexo._native.exit_status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MaxFailed {
    /// At most this many failed files.
    Count(usize),
    /// At most this share of the inputs, in millionths of a percent (`5%` = 5 000 000):
    /// exact, so `5%` of 120 inputs allows 6 files, not 5.999….
    Percent {
        /// The percentage × 10⁶, 0 to 10⁸.
        micro_percent: u64,
    },
}

impl Default for MaxFailed {
    fn default() -> Self {
        Self::Count(0)
    }
}

/// `--max-failed N|P%`, shared by `freexo convert` and `freexo angles` (flattened into their
/// arguments): how many files may fail before the exit code says so.
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct MaxFailedArg {
    /// How many files may fail before the exit code says so (3): a count (`4`) or a
    /// percentage of the inputs (`5%`). Default 0: any failed file exits 3. The failed files
    /// are in the summary and the report either way (docs/convert.md#exit-status).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_name = "N|P%",
            default_value = "0",
            allow_hyphen_values = true
        )
    )]
    pub max_failed: MaxFailed,
}

impl MaxFailedArg {
    /// The end of a batch command: prints the verdict on `report` (stderr) when the limit is
    /// exceeded, and returns the process exit code ([`BatchReport::exit_code`]).
    pub fn finish(&self, report: &BatchReport) -> u8 {
        if let Some(verdict) = report.verdict(self.max_failed) {
            eprintln!("{verdict}");
        }
        report.exit_code(self.max_failed)
    }
}

impl MaxFailed {
    /// Whether `failed` failed files among `inputs` (the files the batch handled) are
    /// within the tolerance: `failed ≤ N`, or `failed ≤ P/100 × inputs`.
    pub fn allows(self, failed: usize, inputs: usize) -> bool {
        match self {
            Self::Count(n) => failed <= n,
            Self::Percent { micro_percent } => {
                failed as u128 * 100_000_000 <= u128::from(micro_percent) * inputs as u128
            }
        }
    }

    /// The exit code of a batch that handled every input: [`EXIT_OK`] when its failed
    /// files are within the tolerance, else [`EXIT_TOO_MANY_FAILED`].
    pub fn exit_code(self, failed: usize, inputs: usize) -> u8 {
        if self.allows(failed, inputs) {
            EXIT_OK
        } else {
            EXIT_TOO_MANY_FAILED
        }
    }

    /// The line a batch command prints after its summary when files failed (`None` when
    /// none did): how many, against the tolerance, and the exit code.
    pub fn verdict(self, failed: usize, inputs: usize) -> Option<String> {
        (failed > 0).then(|| {
            let code = self.exit_code(failed, inputs);
            let against = if code == EXIT_OK {
                format!("within --max-failed {self}")
            } else {
                format!("more than --max-failed {self} allows")
            };
            format!("{failed} of {inputs} files failed, {against}: exit {code}")
        })
    }
}

impl std::fmt::Display for MaxFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Count(n) => write!(f, "{n}"),
            Self::Percent { micro_percent } => {
                let (int, frac) = (micro_percent / 1_000_000, micro_percent % 1_000_000);
                if frac == 0 {
                    write!(f, "{int}%")
                } else {
                    let frac = format!("{frac:06}");
                    write!(f, "{int}.{}%", frac.trim_end_matches('0'))
                }
            }
        }
    }
}

impl std::str::FromStr for MaxFailed {
    type Err = String;

    /// `N` (a count of files: 0, 1, 2, …) or `P%` (0% to 100%, at most six decimals).
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || {
            format!(
                "`{s}`: expected a count of files (0, 1, 2, …) or a percentage of the inputs \
                 from 0% to 100% (e.g. 5% or 2.5%)"
            )
        };
        let digits = |t: &str| t.bytes().all(|b| b.is_ascii_digit());
        let t = s.trim();
        let Some(p) = t.strip_suffix('%') else {
            return match t.parse::<usize>() {
                Ok(n) if digits(t) => Ok(Self::Count(n)),
                _ => Err(bad()),
            };
        };
        let (int, frac) = p.split_once('.').unwrap_or((p, ""));
        if (int.is_empty() && frac.is_empty()) || !digits(int) || !digits(frac) || frac.len() > 6 {
            return Err(bad());
        }
        let int: u64 = if int.is_empty() {
            0
        } else {
            int.parse().map_err(|_| bad())?
        };
        let frac: u64 = format!("{frac:0<6}").parse().map_err(|_| bad())?;
        match int.checked_mul(1_000_000).and_then(|i| i.checked_add(frac)) {
            Some(micro_percent) if micro_percent <= 100_000_000 => {
                Ok(Self::Percent { micro_percent })
            }
            _ => Err(bad()),
        }
    }
}

impl BatchReport {
    /// Process exit code under `max_failed` ([`MaxFailed::exit_code`]; the batch handled
    /// every input, else the command failed before and exits [`EXIT_JOB_FAILED`]).
    pub fn exit_code(&self, max_failed: MaxFailed) -> u8 {
        max_failed.exit_code(self.n_failed, self.files.len())
    }

    /// The line to print after the summary when files failed ([`MaxFailed::verdict`]).
    pub fn verdict(&self, max_failed: MaxFailed) -> Option<String> {
        max_failed.verdict(self.n_failed, self.files.len())
    }

    /// A human-readable table: every failed file with its error and every file with
    /// warnings, with them (all files when there are at most 40), then the groups (sessions)
    /// and totals.
    pub fn summary_table(&self) -> String {
        let mut s = String::new();
        let all = self.files.len() <= 40;
        let rows: Vec<&FileReport> = self
            .files
            .iter()
            .filter(|f| all || f.status == Status::Failed || !f.warnings.is_empty())
            .collect();
        if !rows.is_empty() {
            let w = rows
                .iter()
                .map(|f| f.input.display().to_string().chars().count())
                .max()
                .unwrap_or(5)
                .clamp(5, 70);
            s += &format!(
                "{:<8} {:<w$} {:>8} {:>8}  message\n",
                "status", "input", "frames", "s"
            );
            for f in rows {
                let status = match f.status {
                    Status::Ok => "ok",
                    Status::Skipped => "skipped",
                    Status::Failed => "FAILED",
                };
                s += &format!(
                    "{:<8} {:<w$} {:>8} {:>8.3}  {}\n",
                    status,
                    f.input.display(),
                    f.frames,
                    f.seconds,
                    f.note()
                );
            }
        }
        for g in &self.groups {
            s += &format!(
                "{}: {} ({}); {}\n",
                g.name,
                match g.members.len() {
                    1 => "1 trial".to_string(),
                    n => format!("{n} trials"),
                },
                g.members.join(", "),
                g.note
            );
        }
        let warned = match self.n_warned {
            0 => String::new(),
            n => format!(", {n} with warnings"),
        };
        s += &format!(
            "{}: {} ok, {} skipped, {} failed{warned}; {} frames in {:.2} s ({} jobs)\n",
            self.stage,
            self.n_ok,
            self.n_skipped,
            self.n_failed,
            self.frames,
            self.elapsed_s,
            self.jobs
        );
        s
    }

    /// Writes the report atomically to [`BatchConfig::report_path`].
    pub fn write_json(&self, cfg: &BatchConfig) -> Result<PathBuf> {
        let path = cfg.report_path();
        write_atomic(&path, |w| {
            serde_json::to_writer_pretty(&mut *w, self).map_err(|e| Error::Io {
                path: path.clone(),
                source: e.into(),
            })?;
            w.write_all(b"\n").map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })
        })?;
        Ok(path)
    }
}

/// Finds the input files: each path that is a file is taken as given; each directory is
/// walked recursively (sorted, hidden entries skipped) and a file is kept when `accept`
/// returns true for it. Errors when a given path does not exist.
///
/// [`Input::rel`] mirrors each file's place below the **common root** of the arguments
/// (the deepest folder holding every directory argument and every file argument's folder),
/// so distinct inputs always get distinct `rel`s: `a/trial.c3d b/trial.c3d` give
/// `a/trial.c3d` and `b/trial.c3d`; one directory argument gives paths relative to it, one
/// file its name. A file reached twice (the same file given twice, or a file inside a
/// directory also given) is kept once, at its first place; a symbolic link to a file in
/// another folder is its own input (the folder names its session).
pub fn discover(paths: &[PathBuf], accept: impl Fn(&Path) -> bool) -> Result<Vec<Input>> {
    let mut found: Vec<(PathBuf, Input)> = Vec::new();
    for p in paths {
        let io = |source| Error::Io {
            path: p.clone(),
            source,
        };
        let meta = std::fs::metadata(p).map_err(io)?;
        let mut here = Vec::new();
        let base_dir = if meta.is_dir() {
            walk(p, p, &accept, &mut here)?;
            p.as_path()
        } else {
            let rel = p
                .file_name()
                .map(PathBuf::from)
                .unwrap_or_else(|| p.clone());
            here.push(Input {
                path: p.clone(),
                rel,
            });
            match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            }
        };
        let base_abs = std::fs::canonicalize(base_dir).map_err(io)?;
        found.extend(here.into_iter().map(|i| (base_abs.clone(), i)));
    }
    let root = common_ancestor(found.iter().map(|(b, _)| b.as_path()));
    // The same place twice: its folder resolved, its own name kept, so that a symbolic link
    // in another folder (the same recording filed into a second session) stays an input of
    // its own.
    let place = |p: &Path| -> PathBuf {
        match (p.parent(), p.file_name()) {
            (Some(d), Some(n)) => std::fs::canonicalize(if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            })
            .map_or_else(|_| p.to_path_buf(), |d| d.join(n)),
            _ => p.to_path_buf(),
        }
    };
    let mut seen = std::collections::HashSet::new();
    Ok(found
        .into_iter()
        .filter(|(_, i)| seen.insert(place(&i.path)))
        .map(|(base, i)| Input {
            rel: base.strip_prefix(&root).unwrap_or(&base).join(&i.rel),
            path: i.path,
        })
        .collect())
}

/// The deepest path that every one of `paths` starts with (empty for no paths).
fn common_ancestor<'a>(mut paths: impl Iterator<Item = &'a Path>) -> PathBuf {
    let Some(first) = paths.next() else {
        return PathBuf::new();
    };
    let mut root = first.to_path_buf();
    for p in paths {
        while !p.starts_with(&root) {
            if !root.pop() {
                break;
            }
        }
    }
    root
}

fn walk(
    root: &Path,
    dir: &Path,
    accept: &impl Fn(&Path) -> bool,
    out: &mut Vec<Input>,
) -> Result<()> {
    let io = |source| Error::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(io)?
        .collect::<std::io::Result<Vec<_>>>()
        .map_err(io)?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        if e.file_name().to_string_lossy().starts_with('.') {
            continue;
        }
        let path = e.path();
        let ft = e.file_type().map_err(io)?;
        let ft_is_dir = ft.is_dir() || (ft.is_symlink() && path.is_dir());
        if ft_is_dir {
            walk(root, &path, accept, out)?;
        } else if accept(&path) {
            let rel = path.strip_prefix(root).unwrap_or(&path).to_path_buf();
            out.push(Input { path, rel });
        }
    }
    Ok(())
}

/// The progress bar: indicatif's with the `cli` feature; without it there is none (the plain
/// lines stand in, as when stderr is not a terminal).
mod bar {
    #[cfg(feature = "cli")]
    pub(super) fn new(n: usize) -> Option<indicatif::ProgressBar> {
        let b = indicatif::ProgressBar::new(n as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} {wide_msg}",
        ) {
            b.set_style(style);
        }
        Some(b)
    }

    /// Stands in for indicatif's bar without the `cli` feature (never built).
    #[cfg(not(feature = "cli"))]
    pub(super) enum NoBar {}

    #[cfg(not(feature = "cli"))]
    impl NoBar {
        pub(super) fn inc(&self, _: u64) {}
        pub(super) fn set_message(&self, _: String) {}
        pub(super) fn println(&self, _: String) {}
        pub(super) fn finish_and_clear(&self) {}
    }

    #[cfg(not(feature = "cli"))]
    pub(super) fn new(_n: usize) -> Option<NoBar> {
        None
    }
}

/// The message a batch reports for a failed input: the error's text without its leading
/// `"<path>: "` (the report names the input already).
pub fn file_message(e: &Error, path: &Path) -> String {
    let full = e.to_string();
    let prefix = format!("{}: ", path.display());
    full.strip_prefix(&prefix)
        .map(str::to_owned)
        .unwrap_or(full)
}

/// Runs `f` on every input on a pool of `cfg.jobs` threads. One failing (or panicking) file
/// never stops the batch: its error goes into the report. Results are in input order.
pub fn run<F>(cfg: &BatchConfig, inputs: &[Input], f: F) -> BatchReport
where
    F: Fn(&Input) -> Result<Outcome> + Sync,
{
    let start = Instant::now();
    let n = inputs.len();
    let bar = match cfg.progress {
        Progress::Auto if std::io::stderr().is_terminal() => bar::new(n),
        _ => None,
    };
    let plain = bar.is_none() && cfg.progress != Progress::Quiet;
    let done = AtomicUsize::new(0);
    let one = |input: &Input| -> FileReport {
        let t0 = Instant::now();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(input)))
            .unwrap_or_else(|p| {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                Err(Error::Malformed {
                    path: input.path.clone(),
                    field: "internal".into(),
                    value: "panic".into(),
                    reason: format!("internal error, please report: {msg}"),
                })
            });
        let (status, outputs, frames, message, warnings) = match result {
            Ok(Outcome::Done {
                outputs,
                frames,
                warnings,
            }) => (Status::Ok, outputs, frames, String::new(), warnings),
            Ok(Outcome::Skipped { reason, outputs }) => {
                (Status::Skipped, outputs, 0, reason, Vec::new())
            }
            Err(e) => (
                Status::Failed,
                Vec::new(),
                0,
                file_message(&e, &input.path),
                Vec::new(),
            ),
        };
        let report = FileReport {
            input: input.path.clone(),
            status,
            outputs,
            frames,
            seconds: t0.elapsed().as_secs_f64(),
            message,
            warnings,
        };
        let note = report.note();
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        let word = match status {
            Status::Ok => "ok",
            Status::Skipped => "skipped",
            Status::Failed => "FAILED",
        };
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(input.path.display().to_string());
            if status == Status::Failed || !report.warnings.is_empty() {
                b.println(format!("{word} {}: {note}", input.path.display()));
            }
        } else if plain {
            let tail = if note.is_empty() {
                String::new()
            } else {
                format!(": {note}")
            };
            eprintln!("[{k}/{n}] {word} {}{tail}", input.path.display());
        }
        report
    };
    let files: Vec<FileReport> = match rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.jobs)
        .build()
    {
        Ok(pool) => pool.install(|| inputs.par_iter().map(one).collect()),
        Err(_) => inputs.iter().map(one).collect(),
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let count = |s: Status| files.iter().filter(|f| f.status == s).count();
    BatchReport {
        stage: cfg.stage.clone(),
        jobs: cfg.jobs,
        n_ok: count(Status::Ok),
        n_skipped: count(Status::Skipped),
        n_failed: count(Status::Failed),
        n_warned: files
            .iter()
            .filter(|f| f.status == Status::Ok && !f.warnings.is_empty())
            .count(),
        frames: files.iter().map(|f| f.frames).sum(),
        elapsed_s: start.elapsed().as_secs_f64(),
        files,
        groups: Vec::new(),
    }
}

/// `1 gap`, `3 gaps`: a count and its noun, for messages.
pub fn plural(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("{n} {one}")
    } else {
        format!("{n} {many}")
    }
}

/// A file's warnings as its status line and summary show them: empty for none,
/// `1 warning: …`, or `3 warnings: …; …; …`.
pub fn warnings_summary(warnings: &[String]) -> String {
    match warnings.len() {
        0 => String::new(),
        n => format!(
            "{}: {}",
            plural(n, "warning", "warnings"),
            warnings.join("; ")
        ),
    }
}

/// Hex sha256 of a byte string.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

/// What already stands at an output path, seen from the input about to be written there
/// ([`existing_output`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Existing {
    /// Nothing: write.
    Absent,
    /// A file written from this very source (same path, same sha256) with the same
    /// settings: the resumable batch skips it.
    UpToDate,
    /// A file written from this source path, but from other bytes or with other settings:
    /// redo it.
    Stale,
    /// A file that is not this source's output (another source path, or not a freexo
    /// Parquet file): never overwritten without `--overwrite`. Holds what it is.
    Foreign(String),
}

/// Classifies the file at `output` against the input `source` (as given; compared after
/// canonicalisation when both paths exist) with hex `sha256` and `settings` (JSON of
/// [`crate::schema::keys::CONVERT_SETTINGS`]). The resumability check: a changed source or
/// changed options redo the file, and a file from another source is never taken for up to
/// date, even with equal bytes.
pub fn existing_output(output: &Path, source: &Path, sha256: &str, settings: &str) -> Existing {
    use crate::schema::keys;
    if !output.exists() {
        return Existing::Absent;
    }
    let Ok(meta) = crate::parquet_io::read_metadata(output) else {
        return Existing::Foreign("a file that is not a freexo Parquet output".into());
    };
    let recorded = meta
        .get(keys::SOURCE_PATH)
        .map(String::as_str)
        .unwrap_or("");
    let same_source = recorded == source.to_string_lossy()
        || matches!(
            (std::fs::canonicalize(recorded), std::fs::canonicalize(source)),
            (Ok(a), Ok(b)) if a == b
        );
    if !same_source {
        return Existing::Foreign(format!("the output of `{recorded}`"));
    }
    let same = |k: &str, v: &str| meta.get(k).is_some_and(|s| s == v);
    if same(keys::SOURCE_SHA256, sha256) && same(keys::CONVERT_SETTINGS, settings) {
        Existing::UpToDate
    } else {
        Existing::Stale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_failure_does_not_stop_the_batch() {
        let dir = tempfile::tempdir().unwrap();
        let inputs: Vec<Input> = (0..6)
            .map(|i| Input {
                path: PathBuf::from(format!("f{i}")),
                rel: PathBuf::from(format!("f{i}")),
            })
            .collect();
        let cfg = BatchConfig::new("test", dir.path().into())
            .jobs(2)
            .progress(Progress::Quiet);
        let report = run(&cfg, &inputs, |i| match i.path.to_str() {
            Some("f2") => Err(Error::Malformed {
                path: i.path.clone(),
                field: "x".into(),
                value: "1".into(),
                reason: "bad".into(),
            }),
            Some("f4") => panic!("boom"),
            Some("f5") => Ok(Outcome::Done {
                outputs: vec![],
                frames: 10,
                warnings: vec![
                    "Oc: sphere fit rejected (coverage 0.0002 < 0.0100), SC used".into(),
                ],
            }),
            _ => Ok(Outcome::Done {
                outputs: vec![],
                frames: 10,
                warnings: vec![],
            }),
        });
        assert_eq!((report.n_ok, report.n_failed), (4, 2));
        assert_eq!(report.frames, 40);
        assert_eq!(report.exit_code(MaxFailed::default()), EXIT_TOO_MANY_FAILED);
        assert_eq!(report.exit_code(MaxFailed::Count(2)), EXIT_OK);
        assert_eq!(report.exit_code("33.4%".parse().unwrap()), EXIT_OK);
        assert_eq!(
            report.exit_code("33.3%".parse().unwrap()),
            EXIT_TOO_MANY_FAILED
        );
        assert_eq!(report.files[2].status, Status::Failed);
        assert!(report.files[4].message.contains("boom"));
        let p = report.write_json(&cfg).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        assert_eq!(v["n_failed"], 2);
        assert!(report.summary_table().contains("FAILED"));
        // A file's warnings: in its report line, the summary table, the totals, the JSON.
        assert_eq!(report.n_warned, 1);
        assert_eq!(
            report.files[5].note(),
            "1 warning: Oc: sphere fit rejected (coverage 0.0002 < 0.0100), SC used"
        );
        let table = report.summary_table();
        assert!(
            table
                .contains("1 warning: Oc: sphere fit rejected (coverage 0.0002 < 0.0100), SC used")
                && table.contains("4 ok, 0 skipped, 2 failed, 1 with warnings;"),
            "{table}"
        );
        assert_eq!(
            v["files"][5]["warnings"][0],
            "Oc: sphere fit rejected (coverage 0.0002 < 0.0100), SC used"
        );
    }

    #[test]
    fn max_failed_parses_counts_and_percentages_and_rejects_the_rest() {
        let p = |s: &str| s.parse::<MaxFailed>();
        assert_eq!(p("0"), Ok(MaxFailed::Count(0)));
        assert_eq!(p("12"), Ok(MaxFailed::Count(12)));
        assert_eq!(
            p("5%"),
            Ok(MaxFailed::Percent {
                micro_percent: 5_000_000
            })
        );
        assert_eq!(
            p("2.5%"),
            Ok(MaxFailed::Percent {
                micro_percent: 2_500_000
            })
        );
        assert_eq!(
            p("100%"),
            Ok(MaxFailed::Percent {
                micro_percent: 100_000_000
            })
        );
        assert_eq!(p("0.000001%"), Ok(MaxFailed::Percent { micro_percent: 1 }));
        for s in ["5%", "2.5%", "0%", "100%", "0.57%", "7"] {
            assert_eq!(p(s).unwrap().to_string(), s);
        }
        for bad in [
            "-1",
            "abc",
            "150%",
            "100.1%",
            "",
            "%",
            "1.5",
            "+3",
            "5 %x",
            "nan%",
            "inf%",
            "-5%",
            "1e2%",
            "0.0000001%",
            "99999999999999999999%",
        ] {
            let e = p(bad).unwrap_err();
            assert!(
                e.starts_with(&format!("`{bad}`: expected a count")),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn max_failed_is_exact_at_the_boundary() {
        let pct = |s: &str| s.parse::<MaxFailed>().unwrap();
        // 0.57 × 100 is 56.99999999999999 in f64: the rule counts in integers.
        assert!(pct("0.57%").allows(57, 10_000));
        assert!(!pct("0.57%").allows(58, 10_000));
        assert!(pct("5%").allows(6, 120) && !pct("5%").allows(7, 120));
        assert!(pct("5%").allows(6, 126) && !pct("5%").allows(7, 126));
        assert!(pct("0%").allows(0, 0) && !pct("0%").allows(1, 1000));
        assert!(MaxFailed::Count(4).allows(4, 126) && !MaxFailed::Count(3).allows(4, 126));
        assert_eq!(MaxFailed::default().exit_code(0, 10), EXIT_OK);
        assert_eq!(MaxFailed::default().exit_code(1, 10), EXIT_TOO_MANY_FAILED);
        assert_eq!(MaxFailed::default().verdict(0, 10), None);
        assert_eq!(
            pct("5%").verdict(4, 126).as_deref(),
            Some("4 of 126 files failed, within --max-failed 5%: exit 0")
        );
        assert_eq!(
            MaxFailed::Count(3).verdict(4, 126).as_deref(),
            Some("4 of 126 files failed, more than --max-failed 3 allows: exit 3")
        );
    }

    #[test]
    fn failed_atomic_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("sub/out.bin");
        let r = write_atomic(&target, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::Malformed {
                path: target.clone(),
                field: "f".into(),
                value: "v".into(),
                reason: "r".into(),
            })
        });
        assert!(r.is_err());
        assert!(!target.exists());
        assert_eq!(
            std::fs::read_dir(dir.path().join("sub")).unwrap().count(),
            0
        );
        write_atomic(&target, |w| {
            w.write_all(b"ok").map_err(|e| Error::Io {
                path: target.clone(),
                source: e,
            })
        })
        .unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"ok");
    }

    #[test]
    fn discovery_recurses_sorted_and_skips_hidden() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("b/c")).unwrap();
        for f in ["b/c/z.trc", "a.trc", "b/x.txt", ".hidden.trc"] {
            std::fs::write(dir.path().join(f), "").unwrap();
        }
        let got = discover(&[dir.path().into()], |p| {
            p.extension().is_some_and(|e| e == "trc")
        })
        .unwrap();
        let rels: Vec<_> = got
            .iter()
            .map(|i| i.rel.to_string_lossy().into_owned())
            .collect();
        assert_eq!(rels, ["a.trc", "b/c/z.trc"]);
        assert!(discover(&[dir.path().join("nope")], |_| true).is_err());
    }

    #[test]
    fn discovery_mirrors_folders_below_the_common_root_and_keeps_each_file_once() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for f in ["a/trial.c3d", "b/trial.c3d", "b/deep/x.c3d"] {
            std::fs::create_dir_all(d.join(f).parent().unwrap()).unwrap();
            std::fs::write(d.join(f), "").unwrap();
        }
        let rels = |paths: &[PathBuf]| -> Vec<String> {
            discover(paths, |_| true)
                .unwrap()
                .iter()
                .map(|i| i.rel.to_string_lossy().into_owned())
                .collect()
        };
        assert_eq!(
            rels(&[d.join("a/trial.c3d"), d.join("b/trial.c3d")]),
            ["a/trial.c3d", "b/trial.c3d"]
        );
        assert_eq!(rels(&[d.join("a/trial.c3d")]), ["trial.c3d"]);
        assert_eq!(rels(&[d.join("b")]), ["deep/x.c3d", "trial.c3d"]);
        assert_eq!(
            rels(&[d.join("b"), d.join("a")]),
            ["b/deep/x.c3d", "b/trial.c3d", "a/trial.c3d"]
        );
        // The same file twice, or inside a folder also given: once, at its first place.
        assert_eq!(
            rels(&[d.join("b"), d.join("b/trial.c3d"), d.join("b/./trial.c3d")]),
            ["deep/x.c3d", "trial.c3d"]
        );
        // A link in another folder to the same file: an input of its own.
        #[cfg(unix)]
        {
            std::fs::create_dir_all(d.join("c")).unwrap();
            std::os::unix::fs::symlink(d.join("b/trial.c3d"), d.join("c/trial.c3d")).unwrap();
            assert_eq!(
                rels(&[d.join("b"), d.join("c")]),
                ["b/deep/x.c3d", "b/trial.c3d", "c/trial.c3d"]
            );
        }
    }
}
