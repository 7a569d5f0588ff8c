//! The reusable batch engine behind `freexo convert` (and later stages such as `angles`):
//! input discovery, a rayon pool of `--jobs` workers running one closure per file, a progress
//! bar on a TTY (plain lines otherwise), per-file errors collected into a summary table and
//! `OUT/<stage>-report.json`, atomic writes and the resumability check.
//!
//! ```no_run
//! use freexo_pipeline::batch::{self, BatchConfig, Outcome};
//! # fn main() -> freexo_pipeline::Result<()> {
//! let inputs = batch::discover(&["data".into()], |p| p.extension().is_some_and(|e| e == "parquet"))?;
//! let cfg = BatchConfig::new("angles", "out".into()).jobs(2);
//! let report = batch::run(&cfg, &inputs, |input| {
//!     // … read input.path, write outputs with batch::write_atomic …
//!     Ok(Outcome::Done { outputs: vec![], frames: 0 })
//! });
//! eprint!("{}", report.summary_table());
//! report.write_json(&cfg)?;
//! std::process::exit(report.exit_code());
//! # }
//! ```

use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::io::{BufWriter, IsTerminal, Write};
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
    /// Frames processed by the ok files.
    pub frames: usize,
    /// Wall time of the whole batch, s.
    pub elapsed_s: f64,
    /// One entry per input, in input order.
    pub files: Vec<FileReport>,
}

impl BatchReport {
    /// Process exit code: 0 when no file failed, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        i32::from(self.n_failed > 0)
    }

    /// A human-readable table: every failed file with its error, then totals. (All files are
    /// listed when there are at most 40.)
    pub fn summary_table(&self) -> String {
        let mut s = String::new();
        let all = self.files.len() <= 40;
        let rows: Vec<&FileReport> = self
            .files
            .iter()
            .filter(|f| all || f.status == Status::Failed)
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
                    f.message
                );
            }
        }
        s += &format!(
            "{}: {} ok, {} skipped, {} failed; {} frames in {:.2} s ({} jobs)\n",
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
/// directory also given) is kept once, at its first place.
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
    let mut seen = std::collections::HashSet::new();
    Ok(found
        .into_iter()
        .filter(|(_, i)| seen.insert(std::fs::canonicalize(&i.path).unwrap_or(i.path.clone())))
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
        let (status, outputs, frames, message) = match result {
            Ok(Outcome::Done { outputs, frames }) => (Status::Ok, outputs, frames, String::new()),
            Ok(Outcome::Skipped { reason, outputs }) => (Status::Skipped, outputs, 0, reason),
            Err(e) => (Status::Failed, Vec::new(), 0, file_message(&e, &input.path)),
        };
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        let word = match status {
            Status::Ok => "ok",
            Status::Skipped => "skipped",
            Status::Failed => "FAILED",
        };
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(input.path.display().to_string());
            if status == Status::Failed {
                b.println(format!("FAILED {message}"));
            }
        } else if plain {
            let tail = if message.is_empty() {
                String::new()
            } else {
                format!(": {message}")
            };
            eprintln!("[{k}/{n}] {word} {}{tail}", input.path.display());
        }
        FileReport {
            input: input.path.clone(),
            status,
            outputs,
            frames,
            seconds: t0.elapsed().as_secs_f64(),
            message,
        }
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
        frames: files.iter().map(|f| f.frames).sum(),
        elapsed_s: start.elapsed().as_secs_f64(),
        files,
    }
}

/// Writes a file atomically: `write` fills a temporary file (`.freexo-*.part`) in the
/// target's folder (created if needed), which is flushed and renamed over `path`. On error
/// (or a kill of the process) no partial file is left under `path`. No `fsync`: see
/// [`write_atomic_sync`].
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    write_atomic_sync(path, false, write)
}

/// Writes `bytes` (C3D, CSV, JSON, HTML, SVG…) to `path` atomically (see [`write_atomic`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| {
        w.write_all(bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// [`write_atomic`], and with `fsync` also durable: the temporary file is synced before the
/// rename and the folder after it, so the new file survives a power loss or an OS crash
/// (without it, such a crash can leave the old file, no file or, on some file systems, an
/// empty one under `path` — never a partial one from a killed process).
pub fn write_atomic_sync(
    path: &Path,
    fsync: bool,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".freexo-")
        .suffix(".part")
        .tempfile_in(dir)
        .map_err(io)?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        write(&mut w)?;
        w.flush().map_err(io)?;
    }
    if fsync {
        tmp.as_file().sync_all().map_err(io)?;
    }
    tmp.persist(path).map_err(|e| io(e.error))?;
    if fsync {
        std::fs::File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(io)?;
    }
    Ok(())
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
            _ => Ok(Outcome::Done {
                outputs: vec![],
                frames: 10,
            }),
        });
        assert_eq!((report.n_ok, report.n_failed), (4, 2));
        assert_eq!(report.frames, 40);
        assert_eq!(report.exit_code(), 1);
        assert_eq!(report.files[2].status, Status::Failed);
        assert!(report.files[4].message.contains("boom"));
        let p = report.write_json(&cfg).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        assert_eq!(v["n_failed"], 2);
        assert!(report.summary_table().contains("FAILED"));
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
    }
}
