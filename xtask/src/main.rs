//! `cargo xtask <task>`: project automation.
//!
//! - `cargo xtask fmu [--model model.json] [-o target/fmu/freexo.fmu]`: builds the release
//!   cdylib of `freexo-fmu` once for every platform this host can build ([`platforms`]: linux64
//!   and win64 on Linux; a platform that cannot be built is named and left out, except with
//!   `CI=true`), renders every model's `modelDescription.xml` (and refreshes the committed
//!   copies in `modelDescription/`), and packs one FMU per model of `freexo_fmu::models`, each
//!   carrying the same shared library under its model identifier: the controller at `-o`
//!   (default `target/fmu/freexo.fmu`; resources: kinematic model + MLS-SVR model, `--model` — a
//!   `freexo train`/`freexo demo` model file or a bare MLS-SVR document — or by default the
//!   shipped demo model `fmu/resources/girdle-model.json`), the plant beside it
//!   (`freexo_plant.fmu`; resources: the kinematic model). Each FMU gets its
//!   `documentation/index.html` and the licences in `documentation/licenses/` (FMI 2.0 §2.3;
//!   see [`documentation_entries`]); each is zipped to a temp file and renamed (never a partial
//!   output). Then the fmpy tests' inputs beside them (`adl_wrist.csv`, `adl_theta.csv`) and
//!   the closed loop's system files `freexo_closed_loop.ssp` and `freexo_closed_loop.fmu`
//!   (`scripts/closed_loop.py build`, run with the Python of `FREEXO_PYTHON` or `.venv/`; see
//!   [`closed_loop`]).
//! - `cargo xtask render`: only refreshes the committed model descriptions.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use freexo_fmu::model::Spec;
use freexo_fmu::vars::Causality;
use freexo_fmu::{docs, engine, models, render_documentation, render_model_description};

mod platforms;

const USAGE: &str = "usage: cargo xtask fmu [--model model.json] [-o target/fmu/freexo.fmu]\n       cargo xtask render";

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let rest: Vec<String> = args.collect();
    match task.as_str() {
        "fmu" => fmu(&rest),
        "render" => {
            for path in render()? {
                println!("xtask: wrote {}", path.display());
            }
            Ok(())
        }
        _ => bail!("unknown task `{task}`\n{USAGE}"),
    }
}

/// Writes every model's committed model description (`modelDescription/modelDescription.xml`,
/// `modelDescription/freexo_plant.xml`) when it differs; returns their paths.
fn render() -> anyhow::Result<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for spec in models::SPECS {
        let path = workspace_root().join(spec.model_description_path);
        let xml = render_model_description(spec);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(xml.as_str()) {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)?;
            }
            write_atomic(&path, xml.as_bytes())?;
            println!("xtask: updated {} (commit it)", path.display());
        }
        paths.push(path);
    }
    Ok(paths)
}

fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp-xtask");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// The `documentation/` entries of the FMU of `spec` as (archive path, bytes): `index.html`, the licence
/// entry point `licenses/license.html` and the licence files of
/// [`freexo_fmu::docs::LICENSE_FILES`], read from the workspace `root`. A missing licence file
/// is an error naming it (run `scripts/licences.sh` to generate the third-party list).
fn documentation_entries(
    root: &Path,
    spec: &Spec,
    notes: &[(String, String)],
) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
    let mut entries = vec![
        (
            "documentation/index.html".to_string(),
            render_documentation(spec, notes).into_bytes(),
        ),
        (
            format!("documentation/{}", docs::LICENSE_ENTRY),
            docs::render_license_index().into_bytes(),
        ),
    ];
    for f in docs::LICENSE_FILES {
        let path = root.join(f.source);
        let bytes = std::fs::read(&path).with_context(|| {
            format!(
                "reading licence file {} (scripts/licences.sh generates the third-party list)",
                path.display()
            )
        })?;
        entries.push((format!("documentation/licenses/{}", f.name), bytes));
    }
    Ok(entries)
}

fn fmu(args: &[String]) -> anyhow::Result<()> {
    let root = workspace_root();
    let mut model: Option<PathBuf> = None;
    let mut out = root.join("target/fmu/freexo.fmu");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--model" => model = Some(PathBuf::from(it.next().context("--model needs a file")?)),
            "-o" | "--output" => out = PathBuf::from(it.next().context("-o needs a file")?),
            _ => bail!("unknown argument `{a}`\n{USAGE}"),
        }
    }

    // 1. The release cdylib of every platform this host can build.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let (binaries, left_out) = platforms::build_all(&root, &target)?;

    // 2. The model descriptions (and the committed copies).
    render()?;

    // 3. One FMU per model, each with the same binaries under its own identifier; the
    //    controller at `out`, the others beside it.
    for spec in models::SPECS {
        let path = if spec.model_identifier == models::controller::MODEL_IDENTIFIER {
            out.clone()
        } else {
            out.with_file_name(format!("{}.fmu", spec.model_identifier))
        };
        let model_arg = model
            .as_deref()
            .filter(|_| spec.model_identifier == models::controller::MODEL_IDENTIFIER);
        pack(&root, spec, &binaries, model_arg, &path)?;
    }
    for note in &left_out {
        println!("  left out: {note}");
    }
    // 4. The fmpy tests' input: a synthetic ADL wrist trajectory (10 s at 1 ms) ...
    let csv = out.with_file_name("adl_wrist.csv");
    write_atomic(&csv, engine::adl_trajectory_csv(10.0).as_bytes())?;
    println!("xtask: wrote {}", csv.display());
    // ... and the plant tests' input: the joint angles of the same motion as commands.
    let commands: Vec<&str> = models::plant::table()
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name)
        .collect();
    let csv = out.with_file_name("adl_theta.csv");
    let rows = engine::adl_theta_rows(10.0);
    write_atomic(&csv, engine::rows_csv(&commands, &rows).as_bytes())?;
    println!("xtask: wrote {}", csv.display());
    // 5. The closed loop's SSP and container FMU, from the FMUs and the ADL trajectory.
    closed_loop(&root, out.parent().unwrap_or(Path::new(".")))
}

/// Builds `dir/freexo_closed_loop.ssp` and `dir/freexo_closed_loop.fmu` with
/// `scripts/closed_loop.py build dir` (fmpy's SSP and container tooling), run by the Python of
/// `FREEXO_PYTHON` or else `.venv/bin/python` (what `scripts/setup.sh` makes). Without either
/// they are named and left out, except with `CI=true`; a Python that fails is an error.
fn closed_loop(root: &Path, dir: &Path) -> anyhow::Result<()> {
    let python = std::env::var_os("FREEXO_PYTHON")
        .map(PathBuf::from)
        .or_else(|| Some(root.join(".venv/bin/python")).filter(|p| p.exists()));
    let Some(python) = python else {
        let why = "no Python with fmpy (set FREEXO_PYTHON or run scripts/setup.sh)";
        if std::env::var("CI").is_ok_and(|v| v == "true" || v == "1") {
            bail!("freexo_closed_loop.ssp/.fmu NOT built: {why} (required with CI=true)");
        }
        println!("  left out: freexo_closed_loop.ssp and .fmu: {why}");
        return Ok(());
    };
    let status = std::process::Command::new(&python)
        .arg(root.join("scripts/closed_loop.py"))
        .arg("build")
        .arg(dir)
        .status()
        .with_context(|| format!("running {}", python.display()))?;
    if !status.success() {
        bail!(
            "{} scripts/closed_loop.py build {} failed ({status})",
            python.display(),
            dir.display()
        );
    }
    println!(
        "xtask: wrote {} and {}",
        dir.join("freexo_closed_loop.ssp").display(),
        dir.join("freexo_closed_loop.fmu").display()
    );
    Ok(())
}

/// Packs the FMU of `spec` at `out`: its rendered model description, `binaries` under the
/// model's identifier, its resources (for the controller, `model` replaces the MLS-SVR model),
/// `documentation/` with the licences; zipped to a temp file, then renamed.
fn pack(
    root: &Path,
    spec: &Spec,
    binaries: &[platforms::Binary],
    model: Option<&Path>,
    out: &Path,
) -> anyhow::Result<()> {
    let xml = render_model_description(spec);
    let mut resources = (spec.resources)();
    let mut notes: Vec<(String, String)> = Vec::new();
    if let Some(m) = model {
        let file_text = std::fs::read_to_string(m)
            .with_context(|| format!("reading --model {}", m.display()))?;
        let text = engine::mlssvr_text(&file_text)
            .map_err(|e| anyhow::anyhow!("--model {}: {e}", m.display()))?;
        let n_sv = engine::check_model(&text)
            .map_err(|e| anyhow::anyhow!("--model {}: {e}", m.display()))?;
        resources.retain(|(n, _)| n != engine::MODEL_FILE);
        resources.push((engine::MODEL_FILE.into(), text));
        notes.push((
            engine::MODEL_FILE.into(),
            format!(
                "MLS-SVR model from {} ({n_sv} support vectors)",
                m.display()
            ),
        ));
    }
    for (name, text) in &resources {
        if !notes.iter().any(|(n, _)| n == name) {
            notes.push((name.clone(), engine::describe_resource(name, text)));
        }
    }
    let documentation = documentation_entries(root, spec, &notes)?;

    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = out.with_extension("fmu.tmp");
    {
        let file =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let mut add = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
            zip.start_file(name, opts)?;
            zip.write_all(bytes)?;
            Ok(())
        };
        add("modelDescription.xml", xml.as_bytes())?;
        for b in binaries {
            add(&b.platform.entry(spec.model_identifier), &b.bytes)?;
        }
        for (name, text) in &resources {
            add(&format!("resources/{name}"), text.as_bytes())?;
        }
        for (name, bytes) in &documentation {
            add(name, bytes)?;
        }
        zip.finish()?;
    }
    std::fs::rename(&tmp, out).with_context(|| format!("renaming to {}", out.display()))?;
    println!("xtask: wrote {}", out.display());
    for b in binaries {
        println!("  {}", b.platform.entry(spec.model_identifier));
    }
    for (n, note) in &notes {
        println!("  resources/{n}: {note}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative link targets (`href="..."`) of an HTML page, without fragments.
    fn links(html: &str) -> Vec<String> {
        html.split("href=\"")
            .skip(1)
            .filter_map(|rest| rest.split('"').next())
            .map(|l| l.split('#').next().unwrap_or(l).to_string())
            .filter(|l| !l.is_empty() && !l.contains("://"))
            .collect()
    }

    /// Resolves `link` relative to the archive folder `dir` (handles `..`).
    fn resolve(dir: &str, link: &str) -> String {
        let mut parts: Vec<&str> = dir.split('/').filter(|p| !p.is_empty()).collect();
        for p in link.split('/') {
            match p {
                ".." => {
                    parts.pop();
                }
                "." | "" => {}
                p => parts.push(p),
            }
        }
        parts.join("/")
    }

    #[test]
    fn documentation_carries_the_licences_and_every_link_resolves_inside_the_archive() {
        let entries = documentation_entries(&workspace_root(), &models::controller::SPEC, &[])
            .expect("licence files present");
        let names: Vec<&str> = entries.iter().map(|(n, _)| n.as_str()).collect();
        for want in [
            "documentation/index.html",
            "documentation/licenses/license.html",
            "documentation/licenses/LICENSE-MIT.txt",
            "documentation/licenses/LICENSE-APACHE.txt",
            "documentation/licenses/THIRD-PARTY-fmu.html",
            "documentation/licenses/FMI-headers-BSD-2-Clause.txt",
            "documentation/licenses/mingw-w64-runtime.txt",
        ] {
            assert!(names.contains(&want), "{want} missing from {names:?}");
        }
        let text = |name: &str| {
            let (_, b) = entries.iter().find(|(n, _)| n == name).expect(name);
            String::from_utf8(b.clone()).expect("utf-8")
        };
        assert!(text("documentation/licenses/LICENSE-MIT.txt").contains("the freexo developers"));
        assert!(
            text("documentation/licenses/LICENSE-APACHE.txt").contains("Version 2.0, January 2004")
        );
        // The third-party list names crates the FMU really links.
        let third = text("documentation/licenses/THIRD-PARTY-fmu.html");
        for krate in ["nalgebra", "serde_json", "fmi-sys"] {
            assert!(
                third.contains(krate),
                "THIRD-PARTY-fmu.html does not name {krate}"
            );
        }
        // index.html links the entry point; every relative link of both pages is in the archive.
        let index = text("documentation/index.html");
        assert!(links(&index).iter().any(|l| l == docs::LICENSE_ENTRY));
        for (page, dir) in [
            ("documentation/index.html", "documentation"),
            (
                "documentation/licenses/license.html",
                "documentation/licenses",
            ),
        ] {
            let found = links(&text(page));
            assert!(!found.is_empty(), "{page} has no links");
            for l in found {
                let target = resolve(dir, &l);
                assert!(
                    names.contains(&target.as_str()),
                    "{page} links {l} ({target}), not packed"
                );
            }
        }
    }

    #[test]
    fn a_missing_licence_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().expect("temp dir");
        let err = documentation_entries(dir.path(), &models::controller::SPEC, &[]).unwrap_err();
        assert!(format!("{err:#}").contains("LICENSE-MIT"), "{err:#}");
    }
}
