//! `freexo convert <files or dirs>... -o OUT [--jobs N] [--partition] [--overwrite]
//! [--markers PRESET|FILE] [--motive-up y|z] [--zstd-level N] [--fsync] [--max-failed N|P%]`:
//! mocap files (any
//! supported format, detected by content) to the
//! long Parquet layout of [`crate::schema`].
//!
//! Output names: `OUT/<relative dir>/<trial>.parquet` (markers),
//! `<trial>.analog.parquet` (analog, when the source has channels) and
//! `<trial>.rigid_bodies.parquet` (rigid-body poses, when the source has bodies), where
//! `<relative dir>` is the input's folder below the common root of all inputs
//! ([`batch::discover`]) and `<trial>` is the file stem; when several inputs of one folder
//! share a stem (the same trial exported as C3D, CSV and TRC) the extension is kept:
//! `<trial>.<ext>.parquet`. With `--partition`: `OUT/markers/subject=<s>/trial=<t>/<name>.parquet`,
//! `OUT/analog/subject=<s>/trial=<t>/<name>.parquet` and
//! `OUT/rigid_bodies/subject=<s>/trial=<t>/<name>.parquet` (Hive style; one dataset per
//! table), where a name that inputs of several folders share is prefixed with the relative
//! folder (`session1__walk`). The markers file is always written, with zero rows when the
//! source holds rigid bodies and no markers (it carries the trial's metadata and the
//! resumability check).
//!
//! Nothing is lost or mixed: every output path is claimed by one input of the run (a second
//! claimant is a per-file error and writes nothing); an existing output is skipped only when
//! it was written from the same source path, bytes and settings, and one written from
//! another source (or not by freexo) is never overwritten without `--overwrite`.

use crate::batch::{self, BatchConfig, Input, Outcome};
use crate::convert::ConvertSettings;
use crate::parquet_io::{self, WriteOptions};
use crate::presets::Preset;
use crate::sniff::ReadOptions;
use crate::text::motive::MotiveUp;
use crate::{Error, Result, sniff};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Command-line arguments of `freexo convert`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Input files or directories (searched recursively; files are recognised by content).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(short = 'j', long)]
    pub jobs: Option<usize>,
    /// Write Hive-style `subject=…/trial=…/` folders.
    #[arg(long)]
    pub partition: bool,
    /// Rewrite outputs even when they are up to date (same source sha256 and settings).
    #[arg(long)]
    pub overwrite: bool,
    /// Marker preset recorded in the metadata: a built-in name (`isb`,
    /// `plug_in_gait_upper`) or a TOML file.
    #[arg(long, value_name = "PRESET|FILE")]
    pub markers: Option<String>,
    /// No progress output (the summary table is still printed).
    #[arg(short, long)]
    pub quiet: bool,
    /// `fsync` every output file and its folder (survives a power loss or an OS crash; a
    /// killed process never leaves a partial file even without it).
    #[arg(long)]
    pub fsync: bool,
    /// Up axis of OptiTrack Motive CSV exports, which their header does not record: `y`
    /// (Motive's default; rotated to the lab's Z-up) or `z` (an export already Z-up, e.g.
    /// Motive's Measurement axis convention; kept as is).
    #[arg(long, value_enum, value_name = "AXIS", default_value = "y")]
    pub motive_up: MotiveUp,
    /// Zstd level of the Parquet files, 1 (fastest) to 22 (smallest). The data are the same
    /// at every level, so a changed level alone does not redo up-to-date files (use
    /// `--overwrite`).
    #[arg(long, value_name = "LEVEL", default_value_t = 3,
          value_parser = clap::value_parser!(i32).range(1..=22))]
    pub zstd_level: i32,
    /// `--max-failed N|P%`: how many files may fail before the exit code says so.
    #[command(flatten)]
    pub failures: batch::MaxFailedArg,
}

/// A validated convert configuration.
#[derive(Debug, Clone)]
pub struct Config {
    /// Batch settings (`stage = "convert"`).
    pub batch: BatchConfig,
    /// Hive partitioning.
    pub partition: bool,
    /// Ignore up-to-date outputs.
    pub overwrite: bool,
    /// Preset to resolve against every recording.
    pub preset: Option<Preset>,
    /// Parquet writer options (source and preset are filled per file).
    pub write: WriteOptions,
    /// Reader options (the Motive up axis).
    pub read: ReadOptions,
    /// The options that change an output, as JSON (recorded under
    /// [`crate::schema::keys::CONVERT_SETTINGS`] and compared by the resumability check).
    pub settings: String,
}

impl Config {
    /// Validates the arguments (loads the preset).
    pub fn from_args(args: &Args) -> Result<Self> {
        let mut batch = BatchConfig::new("convert", args.out.clone());
        if let Some(j) = args.jobs {
            batch = batch.jobs(j);
        }
        if args.quiet {
            batch = batch.progress(batch::Progress::Quiet);
        }
        let conv = ConvertSettings::new(args.motive_up, args.markers.as_deref())?;
        Ok(Self {
            batch,
            partition: args.partition,
            overwrite: args.overwrite,
            write: conv
                .write_options()
                .zstd_level(args.zstd_level)
                .fsync(args.fsync),
            read: conv.read_options(),
            settings: conv.json(),
            preset: conv.preset,
        })
    }
}

pub use crate::convert::looks_like_mocap;

/// Output file names (without `.parquet`) per input: the stem, or `stem.ext` when another
/// input of the same relative folder has the same stem. With `partition` the folders are not
/// mirrored (the files go to `subject=…/trial=…/`), so a name that inputs of several folders
/// share is prefixed with the input's relative folder, its components joined by `__`
/// (`session1__walk`).
fn output_names(inputs: &[Input], partition: bool) -> Vec<String> {
    let dir = |i: &Input| i.rel.parent().map(Path::to_path_buf).unwrap_or_default();
    let names = batch::output_names(inputs, |rel| {
        rel.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    if !partition {
        return names;
    }
    let mut dirs: HashMap<&str, std::collections::HashSet<PathBuf>> = HashMap::new();
    for (i, n) in inputs.iter().zip(&names) {
        dirs.entry(n).or_default().insert(dir(i));
    }
    inputs
        .iter()
        .zip(&names)
        .map(|(i, n)| {
            if dirs[n.as_str()].len() < 2 {
                return n.clone();
            }
            let mut parts: Vec<String> = dir(i)
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            parts.push(n.clone());
            parts.join("__")
        })
        .collect()
}

/// Output paths claimed by the inputs of one run. The first input to claim a path owns it;
/// a later claim is a per-file error, so no run ever writes one output from two inputs.
#[derive(Debug, Default)]
struct Claims(std::sync::Mutex<HashMap<PathBuf, PathBuf>>);

/// An output path another input of the run already owns.
#[derive(Debug, Clone)]
struct Clash {
    output: PathBuf,
    owner: PathBuf,
}

impl Clash {
    /// The per-file error of `input`, naming the output and its owner.
    fn error(&self, input: &Path) -> Error {
        Error::Malformed {
            path: input.to_path_buf(),
            field: "output".into(),
            value: self.output.display().to_string(),
            reason: format!(
                "is also the output of {}; this input is not converted (rename one of them, \
                 or convert them to separate folders)",
                self.owner.display()
            ),
        }
    }
}

impl Claims {
    /// Claims every path of `outputs` for `input`, or none of them.
    fn claim(&self, input: &Path, outputs: &[&Path]) -> std::result::Result<(), Clash> {
        let mut owners = self.0.lock().unwrap_or_else(|e| e.into_inner());
        for &o in outputs {
            if let Some(owner) = owners.get(o).filter(|owner| owner.as_path() != input) {
                return Err(Clash {
                    output: o.to_path_buf(),
                    owner: owner.clone(),
                });
            }
        }
        for &o in outputs {
            owners.insert(o.to_path_buf(), input.to_path_buf());
        }
        Ok(())
    }
}

/// The flat layout's output `OUT/<rel folder>/<name><suffix>`.
fn flat_output(out: &Path, input: &Input, name: &str, suffix: &str) -> PathBuf {
    out.join(&input.rel)
        .with_file_name(format!("{name}{suffix}"))
}

/// Why a file is skipped without `--overwrite`.
const UP_TO_DATE: &str = "up to date (same source, sha256 and settings)";

/// Where one input's outputs go, planned before anything is converted.
#[derive(Debug)]
struct Plan {
    /// Output file name without extension ([`output_names`]).
    name: String,
    /// The flat layout's claim (`Err` when another input of the run owns a path).
    claim: std::result::Result<(), Clash>,
}

/// The existing-file checks before writing `outputs` from `input` (sha256 `sha`): `Some`
/// skip when the markers file (the first output) is up to date, an error when any output
/// belongs to another source (unless `--overwrite`).
fn check_existing(
    cfg: &Config,
    input: &Input,
    sha: &str,
    outputs: &[&Path],
) -> Result<Option<Outcome>> {
    if cfg.overwrite {
        return Ok(None);
    }
    let mut skip = false;
    for (k, &o) in outputs.iter().enumerate() {
        match batch::existing_output(o, &input.path, sha, &cfg.settings) {
            batch::Existing::Foreign(what) => {
                return Err(Error::Malformed {
                    path: input.path.clone(),
                    field: "output".into(),
                    value: o.display().to_string(),
                    reason: format!(
                        "already exists and holds {what}; not overwritten (use --overwrite \
                         to replace it, or another -o)"
                    ),
                });
            }
            batch::Existing::UpToDate if k == 0 => skip = true,
            _ => {}
        }
    }
    Ok(skip.then(|| Outcome::Skipped {
        reason: UP_TO_DATE.into(),
        outputs: vec![outputs[0].to_path_buf()],
    }))
}

/// The flat layout's output suffixes: markers, analog, rigid bodies.
const FLAT_SUFFIXES: [&str; 3] = [".parquet", ".analog.parquet", ".rigid_bodies.parquet"];

/// Converts one input under its plan (see [`convert`]).
fn convert_one(cfg: &Config, input: &Input, plan: &Plan, claims: &Claims) -> Result<Outcome> {
    if let Err(clash) = &plan.claim {
        return Err(clash.error(&input.path));
    }
    let name = plan.name.as_str();
    let bytes = std::fs::read(&input.path).map_err(|source| Error::Io {
        path: input.path.clone(),
        source,
    })?;
    let sha = batch::sha256_hex(&bytes);
    let out = &cfg.batch.out_dir;
    let flat = |suffix: &str| flat_output(out, input, name, suffix);
    // Flat layout: outputs known before parsing, so an up-to-date file is not even parsed.
    if !cfg.partition
        && let Some(skip) = check_existing(
            cfg,
            input,
            &sha,
            &FLAT_SUFFIXES.map(flat).each_ref().map(PathBuf::as_path),
        )?
    {
        return Ok(skip);
    }
    let rec = sniff::parse_bytes_with(&bytes, &input.path, &cfg.read)?;
    let (markers_path, analog_path, bodies_path) = if cfg.partition {
        let part = crate::convert::partition_dir(&rec);
        let table = |t: &str| out.join(t).join(&part).join(format!("{name}.parquet"));
        let (m, a, r) = (table("markers"), table("analog"), table("rigid_bodies"));
        claims
            .claim(&input.path, &[&m, &a, &r])
            .map_err(|c| c.error(&input.path))?;
        if let Some(skip) = check_existing(cfg, input, &sha, &[&m, &a, &r])? {
            return Ok(skip);
        }
        (m, a, r)
    } else {
        let [m, a, r] = FLAT_SUFFIXES.map(flat);
        (m, a, r)
    };
    let opts =
        crate::convert::source_options(&cfg.write, &input.path, sha, cfg.preset.as_ref(), &rec)?;
    // Analog and rigid bodies first: the markers file (the one the sha check looks at) lands
    // last, so an interrupted file is redone on the next run.
    let mut outputs = Vec::new();
    for (written, path) in [
        (
            parquet_io::write_analog(&rec, &analog_path, &opts)?,
            analog_path,
        ),
        (
            parquet_io::write_rigid_bodies(&rec, &bodies_path, &opts)?,
            bodies_path,
        ),
    ] {
        if written {
            outputs.push(path);
        } else if path.exists() {
            // A table of an earlier conversion of this source (checked above) that this
            // source no longer has: it would not belong to the markers written now.
            std::fs::remove_file(&path).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
        }
    }
    parquet_io::write_markers(&rec, &markers_path, &opts)?;
    outputs.insert(0, markers_path);
    Ok(Outcome::Done {
        outputs,
        frames: rec.n_frames,
        warnings: rec.warnings.clone(),
    })
}

/// Runs a validated conversion over the given inputs and returns the report (also written to
/// `OUT/convert-report.json`).
pub fn convert(cfg: &Config, inputs: &[PathBuf]) -> Result<batch::BatchReport> {
    let out_abs = std::fs::canonicalize(&cfg.batch.out_dir).ok();
    let found = batch::discover(inputs, |p| {
        let inside_out = out_abs
            .as_ref()
            .is_some_and(|o| std::fs::canonicalize(p).is_ok_and(|p| p.starts_with(o)));
        !inside_out && looks_like_mocap(p)
    })?;
    // Every output path is decided here, before anything is written: the flat layout's are
    // claimed now, in input order (the first input keeps a contested path); the
    // partitioned ones depend on the content and are claimed once each file is parsed.
    let claims = Claims::default();
    let plans: HashMap<&Path, Plan> = found
        .iter()
        .zip(output_names(&found, cfg.partition))
        .map(|(i, name)| {
            let claim = if cfg.partition {
                Ok(())
            } else {
                let at = |suffix: &str| flat_output(&cfg.batch.out_dir, i, &name, suffix);
                claims.claim(
                    &i.path,
                    &FLAT_SUFFIXES.map(at).each_ref().map(PathBuf::as_path),
                )
            };
            (i.path.as_path(), Plan { name, claim })
        })
        .collect();
    let report = batch::run(&cfg.batch, &found, |input| {
        convert_one(cfg, input, &plans[input.path.as_path()], &claims)
    });
    report.write_json(&cfg.batch)?;
    Ok(report)
}

/// `freexo convert` entry point.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let cfg = Config::from_args(&args)?;
    std::fs::create_dir_all(&cfg.batch.out_dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", cfg.batch.out_dir.display()))?;
    let report = convert(&cfg, &args.inputs)?;
    eprint!("{}", report.summary_table());
    eprintln!("report: {}", cfg.batch.report_path().display());
    Ok(ExitCode::from(args.failures.finish(&report)))
}
