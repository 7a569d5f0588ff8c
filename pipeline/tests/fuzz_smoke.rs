//! Replays the committed fuzz smoke corpus (`fuzz/corpus-smoke/<target>/`, including crash
//! reproducers) through the parsers, plus a deterministic set of byte mutations of each
//! entry. Any panic fails the test; parse errors are fine, but what parses must write as
//! Parquet.

use freexo_pipeline::Recording;
use freexo_pipeline::parquet_io::{self, WriteOptions};
use freexo_pipeline::recording::SourceFormat;
use freexo_pipeline::text::{self, motive::MotiveUp};
use std::path::{Path, PathBuf};

/// Writes `rec` as the three Parquet tables (markers, analog, rigid bodies) to a sink, as
/// the fuzz targets do; panics naming the table when a writer refuses what a reader returned.
fn writes_as_parquet(rec: &Recording, path: &Path) {
    let opts = WriteOptions::new();
    parquet_io::write_markers_to(rec, std::io::sink(), &opts, path)
        .unwrap_or_else(|e| panic!("{}: markers: {e}", path.display()));
    parquet_io::write_analog_to(rec, std::io::sink(), &opts, path)
        .unwrap_or_else(|e| panic!("{}: analog: {e}", path.display()));
    parquet_io::write_rigid_bodies_to(rec, std::io::sink(), &opts, path)
        .unwrap_or_else(|e| panic!("{}: rigid bodies: {e}", path.display()));
}

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus-smoke")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| {
            d.map(|e| e.unwrap().path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

/// Mutations: byte flips, 16-bit word overwrites with extreme values, truncation.
fn mutants(seed: &[u8], n: usize, rng: &mut Rng) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut m = seed.to_vec();
        if m.is_empty() {
            out.push(m);
            continue;
        }
        for _ in 0..1 + rng.next() % 4 {
            if m.is_empty() {
                break;
            }
            let i = (rng.next() as usize) % m.len();
            match rng.next() % 4 {
                0 => m[i] ^= 1 << (rng.next() % 8),
                1 => m[i] = [0x00, 0xff, 0x7f, 0x80][(rng.next() % 4) as usize],
                2 if i + 1 < m.len() => {
                    let w: u16 = [0, 1, 0x7fff, 0x8000, 0xffff][(rng.next() % 5) as usize];
                    m[i..i + 2].copy_from_slice(&w.to_le_bytes());
                }
                _ => m.truncate(i),
            }
        }
        out.push(m);
    }
    out
}

#[test]
fn c3d_smoke_corpus_never_panics() {
    let files = corpus("c3d");
    assert!(!files.is_empty(), "fuzz/corpus-smoke/c3d is empty");
    let path = Path::new("smoke.c3d");
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut n_ok = 0;
    let mut n = 0;
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        for input in std::iter::once(bytes.clone()).chain(mutants(&bytes, 150, &mut rng)) {
            n += 1;
            if let Ok(rec) = freexo_pipeline::c3d::parse(&input, path) {
                n_ok += 1;
                if let Ok(out) = freexo_pipeline::c3d::to_bytes(&rec, path) {
                    assert!(
                        freexo_pipeline::c3d::parse(&out, path).is_ok(),
                        "{}: rewrite unreadable",
                        f.display()
                    );
                }
            }
        }
    }
    println!(
        "c3d smoke: {n} inputs from {} corpus files, {n_ok} parsed",
        files.len()
    );
    assert!(
        n_ok > 0,
        "no corpus entry parses: the corpus lost its valid seeds"
    );
}

#[test]
fn sniff_smoke_corpus_never_panics() {
    let files = corpus("sniff");
    assert!(!files.is_empty(), "fuzz/corpus-smoke/sniff is empty");
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut n_ok = 0;
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        for input in std::iter::once(bytes.clone()).chain(mutants(&bytes, 100, &mut rng)) {
            if let Ok(rec) = freexo_pipeline::sniff::parse_bytes(&input, f) {
                n_ok += 1;
                // Whatever the readers return writes as Parquet (as in the fuzz target).
                writes_as_parquet(&rec, f);
            }
        }
    }
    println!(
        "sniff smoke: {} corpus files, {n_ok} inputs parsed",
        files.len()
    );
    assert!(n_ok > 0, "no sniff corpus entry parses");
}

/// Text mutations: whole lines deleted, duplicated or swapped; a cell (between tabs or
/// commas) replaced by an extreme or malformed value; a separator, a quote or a byte that is
/// not UTF-8 inserted; and, one time in four, the byte mutations of [`mutants`].
fn text_mutant(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    const CELLS: [&[u8]; 14] = [
        b"",
        b"nan",
        b"NaN",
        b"inf",
        b"-inf",
        b"1e309",
        b"-0",
        b"0",
        b"-1",
        b"4294967296",
        b"18446744073709551616",
        b"abc",
        b"\"",
        b"1,2",
    ];
    if rng.next() % 4 == 0 {
        return mutants(seed, 1, rng).pop().unwrap();
    }
    let mut lines: Vec<Vec<u8>> = seed
        .split_inclusive(|&b| b == b'\n')
        .map(<[u8]>::to_vec)
        .collect();
    for _ in 0..1 + rng.next() % 3 {
        if lines.is_empty() {
            lines.push(Vec::new());
        }
        let i = (rng.next() as usize) % lines.len();
        match rng.next() % 7 {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            2 => {
                let j = (rng.next() as usize) % lines.len();
                lines.swap(i, j);
            }
            3 | 4 => {
                // Replace the k-th cell of line i.
                let line = &lines[i];
                let seps: Vec<usize> = (0..line.len())
                    .filter(|&k| matches!(line[k], b'\t' | b','))
                    .collect();
                let k = (rng.next() as usize) % (seps.len() + 1);
                let from = if k == 0 { 0 } else { seps[k - 1] + 1 };
                let to = seps
                    .get(k)
                    .copied()
                    .unwrap_or_else(|| line.len() - usize::from(line.ends_with(b"\n")));
                let cell = CELLS[(rng.next() as usize) % CELLS.len()];
                let mut l = line[..from].to_vec();
                l.extend_from_slice(cell);
                l.extend_from_slice(&line[to.max(from)..]);
                lines[i] = l;
            }
            5 => {
                let at = (rng.next() as usize) % (lines[i].len() + 1);
                let b = [b'\t', b',', b'"', b'\r', 0xff][(rng.next() % 5) as usize];
                lines[i].insert(at, b);
            }
            _ => {
                let at = (rng.next() as usize) % (lines[i].len() + 1);
                lines[i].truncate(at);
                lines.truncate(i + 1);
            }
        }
    }
    lines.concat()
}

/// The committed seeds of `fuzz/corpus-smoke/<target>/` and, when it exists, the local
/// seed corpus `fuzz/corpus-local/<target>/` (git-ignored; `fuzz/make_local_corpus.py`),
/// each with its format as [`freexo_pipeline::sniff::detect`] finds it (unrecognised
/// files are left out).
fn soak_pool(targets: &[&str]) -> Vec<(SourceFormat, Vec<u8>)> {
    let local = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus-local");
    let mut files: Vec<PathBuf> = Vec::new();
    for t in targets {
        files.extend(corpus(t));
        if let Ok(d) = std::fs::read_dir(local.join(t)) {
            let mut more: Vec<PathBuf> = d
                .map(|e| e.unwrap().path())
                .filter(|p| p.is_file())
                .collect();
            more.sort();
            files.extend(more);
        }
    }
    files
        .iter()
        // A running libFuzzer may delete a corpus-local file between listing and reading.
        .filter_map(|f| {
            let b = std::fs::read(f).ok()?;
            freexo_pipeline::sniff::detect(&b).map(|format| (format, b))
        })
        .collect()
}

/// A deterministic, coverage-blind mutation soak: `iters` mutants of seeds drawn from
/// `pool`, each given to `run` with its seed's format; mutants that `run` accepts join the
/// pool (a crude evolution, capped at 2000 entries). A panicking input is written to
/// `fuzz/artifacts/soak-crash-<name>-<n>.bin` and counted. Returns (parsed, crashes).
fn soak(
    name: &str,
    iters: usize,
    mut pool: Vec<(SourceFormat, Vec<u8>)>,
    mutate: fn(&[u8], &mut Rng) -> Vec<u8>,
    run: fn(SourceFormat, &[u8]) -> bool,
) -> (usize, usize) {
    assert!(!pool.is_empty(), "{name} soak: no seeds");
    let seeds = pool.len();
    let mut rng = Rng(0x2545_f491_4f6c_dd1d ^ iters as u64);
    let (mut n_ok, mut crashes) = (0usize, 0usize);
    // The hook keeps the last panic's message and location (printed with its input's name)
    // instead of printing every one.
    static LAST_PANIC: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(|info| {
        *LAST_PANIC.lock().unwrap() = info.to_string()
    }));
    let t0 = std::time::Instant::now();
    for i in 0..iters {
        let (format, seed) = &pool[(rng.next() as usize) % pool.len()];
        let format = *format;
        let input = mutate(seed, &mut rng);
        match std::panic::catch_unwind(|| run(format, &input)) {
            Ok(true) => {
                n_ok += 1;
                if pool.len() < 2000 && rng.next() % 8 == 0 {
                    pool.push((format, input));
                }
            }
            Ok(false) => {}
            Err(_) => {
                crashes += 1;
                let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/artifacts");
                std::fs::create_dir_all(&dir).unwrap();
                let file = dir.join(format!("soak-crash-{name}-{i}.bin"));
                std::fs::write(&file, &input).unwrap();
                println!("{}: {}", file.display(), LAST_PANIC.lock().unwrap());
            }
        }
    }
    std::panic::set_hook(prev);
    println!(
        "{name} soak: {iters} executions in {:.1} s from {seeds} seeds, {n_ok} parsed, \
         pool {}, {crashes} crashes",
        t0.elapsed().as_secs_f64(),
        pool.len()
    );
    (n_ok, crashes)
}

/// Iterations of each soak: `FREEXO_SOAK_ITERS`, default 100 000.
fn soak_iters() -> usize {
    std::env::var("FREEXO_SOAK_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000)
}

/// Long deterministic mutation soak of the C3D reader (not run by default):
/// `FREEXO_SOAK_ITERS=N cargo test -p freexo-pipeline --release --test fuzz_smoke --
/// --ignored --nocapture`. What parses is rewritten with `to_bytes` and must parse again.
#[test]
#[ignore]
fn c3d_mutation_soak() {
    let pool = soak_pool(&["c3d"]);
    let mutate = |seed: &[u8], rng: &mut Rng| mutants(seed, 1, rng).pop().unwrap();
    let (_, crashes) = soak("c3d", soak_iters(), pool, mutate, |_, input| {
        let path = Path::new("soak.c3d");
        freexo_pipeline::c3d::parse(input, path)
            .map(|rec| {
                if let Ok(out) = freexo_pipeline::c3d::to_bytes(&rec, path) {
                    assert!(
                        freexo_pipeline::c3d::parse(&out, path).is_ok(),
                        "rewrite unreadable"
                    );
                }
            })
            .is_ok()
    });
    assert_eq!(crashes, 0, "crash inputs in fuzz/artifacts/");
}

/// Long deterministic mutation soak of the text readers (QTM TSV, Motive CSV with rigid
/// bodies, Nexus CSV, TRC; not run by default), run as [`c3d_mutation_soak`] is. Each
/// mutant ([`text_mutant`]) goes to the reader of its seed's format, called directly (so a
/// mutated first line still reaches it); what parses must write as Parquet.
#[test]
#[ignore]
fn text_mutation_soak() {
    let pool: Vec<(SourceFormat, Vec<u8>)> =
        soak_pool(&["sniff", "qtm", "motive", "nexus_csv", "trc"])
            .into_iter()
            .filter(|(format, _)| *format != SourceFormat::C3d)
            .collect();
    let (n_ok, crashes) = soak("text", soak_iters(), pool, text_mutant, |format, input| {
        let path = Path::new("soak.txt");
        let (txt, _) = text::decode(input);
        let rec = match format {
            SourceFormat::QualisysTsv => text::qtm::parse(&txt, path),
            SourceFormat::MotiveCsv => text::motive::parse(&txt, path, MotiveUp::Y),
            SourceFormat::NexusCsv => text::nexus_csv::parse(&txt, path),
            SourceFormat::Trc => text::trc::parse(&txt, path),
            other => unreachable!("{other:?} is no text format"),
        };
        rec.map(|mut rec| {
            // As `sniff::parse_bytes` does after every reader.
            rec.make_labels_unique();
            writes_as_parquet(&rec, path)
        })
        .is_ok()
    });
    assert_eq!(crashes, 0, "crash inputs in fuzz/artifacts/");
    assert!(
        n_ok > 0,
        "no text mutant parses: the soak lost its valid seeds"
    );
}

/// Regression (text soak, 2026-12-23): a QTM header's NO_OF_MARKERS of 2³² made the reader
/// allocate 103 GB of trajectory names and abort; a count above the file's size in bytes is
/// now refused, naming the field.
#[test]
fn qtm_marker_count_beyond_the_file_is_refused() {
    let tsv = "NO_OF_FRAMES\t1\nNO_OF_MARKERS\t4294967296\nFREQUENCY\t100\n1\t2\t3\n";
    let err = text::qtm::parse(tsv, Path::new("huge.tsv"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("NO_OF_MARKERS"), "{err}");
    assert!(err.contains("4294967296"), "{err}");
}

/// Regression (text soak, 2026-12-23): the frame count of a QTM (NO_OF_FRAMES) or TRC
/// (NumFrames) header sized the sample buffer unchecked, so a huge count overflowed or
/// exhausted memory before the first row was read; it is now only a hint bounded by the
/// file's size, and the file reads (with the count mismatch as a warning).
#[test]
fn huge_header_frame_counts_are_only_a_hint() {
    let tsv = "NO_OF_FRAMES\t4611686018427387904\nNO_OF_MARKERS\t2\nFREQUENCY\t100\n\
               MARKER_NAMES\tA\tB\n1\t2\t3\t4\t5\t6\n";
    let rec = text::qtm::parse(tsv, Path::new("frames.tsv")).unwrap();
    assert_eq!((rec.n_frames, rec.n_markers()), (1, 2));
    assert!(
        rec.warnings.iter().any(|w| w.contains("NO_OF_FRAMES")),
        "{:?}",
        rec.warnings
    );
    let trc = "PathFileType\t4\t(X/Y/Z)\tf.trc\n\
               DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
               100\t100\t4611686018427387904\t2\tm\n\
               Frame#\tTime\tA\t\t\tB\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n\
               1\t0\t1\t2\t3\t4\t5\t6\n";
    let rec = text::trc::parse(trc, Path::new("frames.trc")).unwrap();
    assert_eq!((rec.n_frames, rec.n_markers()), (1, 2));
}
