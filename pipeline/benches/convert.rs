//! `freexo convert` throughput.
//!
//! Criterion groups (parse and Parquet write of a synthetic recording, sizes swept), then a
//! comparison run printed as a table: the real set in `../shared` and one large synthetic
//! recording converted by `freexo` (1 job) and by `scripts/bench_convert.py` (ezc3d +
//! pyarrow) in the same run, on exactly the files both read, with frames/s, the ratio, a
//! per-stage breakdown of each side and how far freexo's whole conversion is above the zstd
//! encode floor, (total − zstd encode) / total; and the 1 → 2 jobs speed-up on many files.
//!
//! ```sh
//! cargo bench -p freexo-pipeline --bench convert -- --warm-up-time 1 --measurement-time 3
//! # the comparison only (a filter that matches no criterion group):
//! cargo bench -p freexo-pipeline --bench convert -- zzz
//! ```
//! The synthetic recordings are written as C3D when the C3D writer is available, otherwise
//! as Vicon Nexus CSV (said in the output).

use criterion::{BenchmarkId, Criterion, Throughput};
use freexo_pipeline::commands::convert::{Args, Config, convert};
use freexo_pipeline::parquet_io::{self, WriteOptions};
use freexo_pipeline::recording::SourceFormat;
use freexo_pipeline::text::nexus_csv;
use freexo_pipeline::{Recording, c3d, sniff};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// A deterministic synthetic recording: smooth marker paths, 1 % gaps, 100 Hz, metres.
fn synthetic(n_markers: usize, n_frames: usize) -> Recording {
    let mut positions = Vec::with_capacity(n_markers * n_frames);
    for f in 0..n_frames {
        let t = f as f64 / 100.0;
        for m in 0..n_markers {
            let k = m as f64;
            let gap = (f * 31 + m * 17) % 100 == 0;
            positions.push(if gap {
                [f64::NAN; 3]
            } else {
                [
                    0.3 * (t * 0.7 + k).sin() + 0.01 * k,
                    0.2 * (t * 1.3 + 0.5 * k).cos(),
                    1.2 + 0.1 * (t * 0.4 + k).sin(),
                ]
            });
        }
    }
    Recording {
        format: SourceFormat::Synthetic,
        rate_hz: 100.0,
        first_frame: 1,
        original_units: "m".into(),
        subject: Some("Synth".into()),
        trial: Some("synthetic".into()),
        labels: (0..n_markers).map(|m| format!("M{m:03}")).collect(),
        n_frames,
        positions_m: positions,
        residuals: None,
        analog: None,
        rigid_bodies: None,
        events: Vec::new(),
        warnings: Vec::new(),
        extra: BTreeMap::new(),
    }
}

/// Writes `rec` as C3D when the writer is available, else as Nexus CSV; returns the path.
fn write_synthetic(rec: &Recording, dir: &Path, stem: &str) -> PathBuf {
    let c3d_path = dir.join(format!("{stem}.c3d"));
    match c3d::to_bytes(rec, &c3d_path) {
        Ok(bytes) => {
            std::fs::write(&c3d_path, bytes).unwrap();
            c3d_path
        }
        Err(_) => {
            let p = dir.join(format!("{stem}.csv"));
            std::fs::write(&p, nexus_csv::to_string(rec)).unwrap();
            p
        }
    }
}

fn criterion_groups(c: &mut Criterion) {
    let mut g = c.benchmark_group("convert");
    for &(markers, frames) in &[(20usize, 1000usize), (60, 5000)] {
        let rec = synthetic(markers, frames);
        let text = nexus_csv::to_string(&rec);
        g.throughput(Throughput::Elements(frames as u64));
        let id = format!("{markers}x{frames}");
        g.bench_with_input(BenchmarkId::new("parse_nexus_csv", &id), &text, |b, t| {
            b.iter(|| sniff::parse_bytes(black_box(t.as_bytes()), Path::new("s.csv")).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("write_parquet", &id), &rec, |b, r| {
            b.iter(|| {
                let mut buf = Vec::with_capacity(1 << 20);
                parquet_io::write_markers_to(r, &mut buf, &WriteOptions::new(), Path::new("m"))
                    .unwrap();
                buf.len()
            })
        });
        if let Ok(bytes) = c3d::to_bytes(&rec, Path::new("s.c3d")) {
            g.bench_with_input(BenchmarkId::new("parse_c3d", &id), &bytes, |b, bytes| {
                b.iter(|| c3d::parse(black_box(bytes), Path::new("s.c3d")).unwrap())
            });
        }
    }
    g.finish();
}

fn config(out: &Path, jobs: usize) -> Config {
    Config::from_args(&Args {
        inputs: vec![],
        out: out.to_path_buf(),
        jobs: Some(jobs),
        partition: false,
        overwrite: true,
        markers: None,
        quiet: true,
        fsync: false,
        motive_up: Default::default(),
        zstd_level: 3,
        failures: Default::default(),
    })
    .unwrap()
}

/// CPU time (user + system, all threads) of this process so far, s (Linux; 0 elsewhere).
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the `(comm)`: state is field 3, utime 14, stime 15 (clock ticks).
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
            Some(ticks / 100.0)
        })
        .unwrap_or(0.0)
}

/// Best of `reps` runs of freexo convert: (wall seconds, frames, files ok, CPU seconds of
/// the best run).
fn time_rust(files: &[PathBuf], out: &Path, jobs: usize, reps: usize) -> (f64, usize, usize, f64) {
    let cfg = config(out, jobs);
    let mut best = (f64::INFINITY, 0.0);
    let (mut frames, mut ok) = (0, 0);
    for _ in 0..reps {
        let (t0, c0) = (Instant::now(), cpu_s());
        let r = convert(&cfg, files).unwrap();
        let t = t0.elapsed().as_secs_f64();
        if t < best.0 {
            best = (t, cpu_s() - c0);
        }
        frames = r.frames;
        ok = r.n_ok;
    }
    (best.0, frames, ok, best.1)
}

/// One run of the Python reference (its JSON line), or `None` when the venv is absent.
fn run_python(files: &[PathBuf], out: &Path) -> Option<(serde_json::Value, f64)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let py = root.join(".venv/bin/python");
    if !py.exists() {
        eprintln!("SKIP python comparison: {} absent", py.display());
        return None;
    }
    let t0 = Instant::now();
    let o = Command::new(&py)
        .arg(root.join("scripts/bench_convert.py"))
        .arg("-o")
        .arg(out)
        .args(files)
        .output()
        .ok()?;
    let wall = t0.elapsed().as_secs_f64();
    serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim())
        .ok()
        .map(|v| (v, wall))
}

/// Seconds of freexo's stages over `files` (one thread, each stage over every file in turn,
/// best of 3): read, sha256, parse, Arrow batches, Parquet encode (markers and analog, into
/// memory), of which zstd, file write + rename, and the extra cost of `--fsync`.
fn stages(files: &[PathBuf], tmp: &Path) -> Vec<(&'static str, f64)> {
    let best = |f: &mut dyn FnMut()| {
        (0..3)
            .map(|_| {
                let t0 = Instant::now();
                f();
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut bytes = Vec::new();
    let read = best(&mut || bytes = files.iter().map(|f| std::fs::read(f).unwrap()).collect());
    let sha = best(&mut || {
        for b in &bytes {
            black_box(freexo_pipeline::batch::sha256_hex(b));
        }
    });
    let mut recs = Vec::new();
    let parse = best(&mut || {
        recs = bytes
            .iter()
            .zip(files)
            .map(|(b, f)| sniff::parse_bytes(b, f).unwrap())
            .collect::<Vec<Recording>>()
    });
    let build = best(&mut || {
        for r in &recs {
            for b in parquet_io::marker_batches(r, Path::new("m")).unwrap() {
                black_box(b.unwrap());
            }
        }
    });
    let encode_with = |opts: &WriteOptions| {
        let mut out = Vec::new();
        for r in &recs {
            for analog in [true, false] {
                let mut buf = Vec::with_capacity(1 << 20);
                if analog {
                    parquet_io::write_analog_to(r, &mut buf, opts, Path::new("a")).unwrap();
                } else {
                    parquet_io::write_markers_to(r, &mut buf, opts, Path::new("m")).unwrap();
                }
                out.push(buf);
            }
        }
        out
    };
    let mut encoded = Vec::new();
    let encode = best(&mut || encoded = encode_with(&WriteOptions::new()));
    let plain = best(&mut || {
        black_box(encode_with(&WriteOptions::new().uncompressed()));
    });
    let write = |fsync: bool| {
        best(&mut || {
            for (i, b) in encoded.iter().filter(|b| !b.is_empty()).enumerate() {
                let p = tmp.join(format!("stage{i}.parquet"));
                freexo_pipeline::batch::write_atomic_sync(&p, fsync, |w| {
                    std::io::Write::write_all(w, b).map_err(|source| freexo_pipeline::Error::Io {
                        path: p.clone(),
                        source,
                    })
                })
                .unwrap();
            }
        })
    };
    let (written, synced) = (write(false), write(true));
    vec![
        ("read", read),
        ("sha256", sha),
        ("parse", parse),
        ("batches", build),
        ("encode", encode),
        ("of which zstd", encode - plain),
        ("write+rename", written),
        ("fsync (opt-in)", synced - written),
    ]
}

fn compare_row(name: &str, files: &[PathBuf], tmp: &Path) {
    // The Python side first, once, to learn which files it reads (ezc3d reads no SGI/MIPS
    // C3D): both sides are then timed on exactly those.
    let probe = run_python(files, &tmp.join("py"));
    let files: Vec<PathBuf> = match &probe {
        Some((v, _)) => v["ok"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|p| p.as_str().map(PathBuf::from))
                    .collect()
            })
            .unwrap_or_default(),
        None => files.to_vec(),
    };
    let (rs, rframes, ok, _) = time_rust(&files, &tmp.join("rust"), 1, 3);
    println!(
        "{name}: {ok}/{} files, {rframes} frames\n  freexo (1 job):      {rs:.3} s, {:>8.0} frames/s",
        files.len(),
        rframes as f64 / rs
    );
    let py = (0..2)
        .filter_map(|_| run_python(&files, &tmp.join("py")))
        .min_by(|a, b| {
            a.0["seconds"]
                .as_f64()
                .partial_cmp(&b.0["seconds"].as_f64())
                .unwrap()
        });
    if let Some((v, wall)) = py {
        let ps = v["seconds"].as_f64().unwrap_or(f64::NAN);
        let pframes = v["frames"].as_u64().unwrap_or(0);
        println!(
            "  bench_convert.py:    {ps:.3} s, {:>8.0} frames/s ({pframes} frames; {wall:.2} s wall with interpreter start-up)",
            pframes as f64 / ps
        );
        println!("  ratio: {:.1}x (wall: {:.1}x)", ps / rs, wall / rs);
        let st: Vec<String> = v["stages"]
            .as_object()
            .map(|m| {
                m.iter()
                    .map(|(k, s)| format!("{k} {:.3}", s.as_f64().unwrap_or(0.0)))
                    .collect()
            })
            .unwrap_or_default();
        println!("  python stages, s:    {}", st.join(", "));
    }
    let stages = stages(&files, tmp);
    let st: Vec<String> = stages.iter().map(|(k, s)| format!("{k} {s:.3}")).collect();
    println!("  freexo stages, s:    {}", st.join(", "));
    // The zstd encode is a floor both sides share at equal compression: how far the whole
    // conversion is above it.
    let zstd = stages
        .iter()
        .find(|(k, _)| *k == "of which zstd")
        .map_or(f64::NAN, |(_, s)| *s);
    println!(
        "  above the zstd floor: (total - zstd encode) / total = ({rs:.3} - {zstd:.3}) / {rs:.3} = {:.0} %",
        100.0 * (rs - zstd) / rs
    );
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn comparison() {
    let tmp = tempfile::tempdir().unwrap();
    println!(
        "\n== freexo convert vs scripts/bench_convert.py (ezc3d + pyarrow), 1 job each; load average {} ==",
        load_average()
    );
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/datasets/real");
    if real.exists() {
        let cfg = config(&tmp.path().join("probe"), 2);
        let probe = convert(&cfg, std::slice::from_ref(&real)).unwrap();
        let ok: Vec<PathBuf> = probe
            .files
            .iter()
            .filter(|f| f.status == freexo_pipeline::batch::Status::Ok)
            .map(|f| f.input.clone())
            .collect();
        let (c3d, text): (Vec<PathBuf>, Vec<PathBuf>) = ok
            .into_iter()
            .partition(|p| p.extension().is_some_and(|e| e == "c3d"));
        compare_row("real C3D set", &c3d, tmp.path());
        compare_row("real text exports (CSV, TRC)", &text, tmp.path());
    } else {
        println!("SKIP real set: {} absent", real.display());
    }
    let big = synthetic(100, 30_000);
    let big_path = write_synthetic(&big, tmp.path(), "synthetic_large");
    let label = format!(
        "synthetic 100 markers x 30000 frames ({})",
        big_path.extension().unwrap().to_string_lossy()
    );
    compare_row(&label, &[big_path], tmp.path());

    // 1 vs 2 jobs on many files.
    let many = tmp.path().join("many");
    std::fs::create_dir_all(&many).unwrap();
    let files: Vec<PathBuf> = (0..16)
        .map(|i| write_synthetic(&synthetic(40, 3000), &many, &format!("trial{i:02}")))
        .collect();
    let (t1, frames, _, c1) = time_rust(&files, &tmp.path().join("j1"), 1, 5);
    let (t2, _, _, c2) = time_rust(&files, &tmp.path().join("j2"), 2, 5);
    println!(
        "jobs: 16 files x 40 markers x 3000 frames ({frames} frames): 1 job {t1:.3} s ({c1:.2} s CPU), 2 jobs {t2:.3} s ({c2:.2} s CPU), speed-up {:.2}x (cores available: {}; load average {})",
        t1 / t2,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        load_average()
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    criterion_groups(&mut c);
    c.final_summary();
    // `cargo test --benches` runs benches in test mode: skip the long comparison there.
    if !std::env::args().any(|a| a == "--test" || a == "--list") {
        comparison();
    }
}
