//! The platforms the FMU can carry and how `cargo xtask fmu` builds each one's binary.
//!
//! - `linux64` (`binaries/linux64/<model>.so`) and `win64` (`binaries/win64/<model>.dll`) are
//!   built on a Linux host (one shared library serves every model: it is packed once per FMU
//!   under the model's identifier): the host's release cdylib, and a cross build for
//!   `x86_64-pc-windows-gnu` with the mingw-w64 linker (`scripts/setup.sh` installs the target,
//!   `gcc-mingw-w64-x86-64` and the Cargo linker setting in `.cargo/config.toml`).
//! - `darwin64` is built only on a macOS host (the Apple SDK is not available elsewhere); see
//!   `docs/fmu.md` for merging it into an FMU built on Linux.
//!
//! A platform that cannot be built is reported with the reason and left out, so local work
//! goes on with the others; with `CI=true` every platform this host can build is required.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The mingw-w64 C compiler that links the win64 DLL (also named in `.cargo/config.toml`).
pub const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";
const WIN64_TRIPLE: &str = "x86_64-pc-windows-gnu";

/// One FMI 2.0 platform folder under `binaries/`.
#[derive(Debug, Clone, Copy)]
pub struct Platform {
    /// FMI 2.0 folder name: `linux64`, `win64`, `darwin64`.
    pub folder: &'static str,
    /// The file cargo writes for the `freexo-fmu` cdylib.
    cargo_file: &'static str,
    /// The extension FMI 2.0 prescribes for the binary (`binaries/<folder>/<model>.<ext>`).
    ext: &'static str,
}

const LINUX64: Platform = Platform {
    folder: "linux64",
    cargo_file: "libfreexo_fmu.so",
    ext: "so",
};
const WIN64: Platform = Platform {
    folder: "win64",
    cargo_file: "freexo_fmu.dll",
    ext: "dll",
};
const DARWIN64: Platform = Platform {
    folder: "darwin64",
    cargo_file: "libfreexo_fmu.dylib",
    ext: "dylib",
};

impl Platform {
    /// The binary's path inside the FMU of the model `model_identifier`.
    pub fn entry(&self, model_identifier: &str) -> String {
        format!("binaries/{}/{model_identifier}.{}", self.folder, self.ext)
    }
}

/// How one platform's binary is obtained on this host.
enum Build {
    /// `cargo build` for the host (the same `target/release` the tests use).
    Host,
    /// `cargo build --target <triple>` after a check of the tool chain.
    Cross(&'static str),
    /// Not buildable here; the reason.
    Never(&'static str),
}

/// The platforms and how this host builds each (the host's own one first).
fn plan() -> Vec<(Platform, Build)> {
    let host = if cfg!(target_os = "windows") {
        WIN64.folder
    } else if cfg!(target_os = "macos") {
        DARWIN64.folder
    } else {
        LINUX64.folder
    };
    let mut plan: Vec<(Platform, Build)> = [LINUX64, WIN64, DARWIN64]
        .into_iter()
        .map(|p| {
            let how = match p.folder {
                f if f == host => Build::Host,
                "win64" => Build::Cross(WIN64_TRIPLE),
                "darwin64" => Build::Never("needs the Apple SDK: build it on a Mac (docs/fmu.md)"),
                _ => Build::Never("build it on Linux and merge it (docs/fmu.md)"),
            };
            (p, how)
        })
        .collect();
    plan.sort_by_key(|(_, how)| !matches!(how, Build::Host));
    plan
}

/// A built binary: its platform and bytes.
pub struct Binary {
    /// The platform it is for.
    pub platform: Platform,
    /// The shared library.
    pub bytes: Vec<u8>,
}

/// Builds every platform this host can build. Returns the binaries and one note per platform
/// left out (`"win64 NOT built: …reason…"`). Fails when the host's own platform fails, and in CI
/// (`CI=true`) when any platform this host should build fails.
pub fn build_all(root: &Path, target_dir: &Path) -> anyhow::Result<(Vec<Binary>, Vec<String>)> {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    let mut built = Vec::new();
    let mut missing = Vec::new();
    for (platform, how) in plan() {
        // The host's own binary is always required (the tests load it); with CI, all are.
        let required = ci || matches!(how, Build::Host);
        let result = match how {
            Build::Never(why) => {
                missing.push(format!("{}: not built: {why}", platform.folder));
                continue;
            }
            Build::Host => cargo_build(root, None, &[]).map(|()| target_dir.join("release")),
            Build::Cross(triple) => cross_env(triple, MINGW_GCC).and_then(|env| {
                cargo_build(root, Some(triple), &env)
                    .map(|()| target_dir.join(triple).join("release"))
            }),
        };
        let bytes = result
            .map(|dir| dir.join(platform.cargo_file))
            .and_then(|f| std::fs::read(&f).map_err(|e| format!("reading {}: {e}", f.display())));
        match settle(platform, bytes, required)? {
            Ok(binary) => {
                println!(
                    "xtask: built {} ({} bytes)",
                    platform.folder,
                    binary.bytes.len()
                );
                built.push(binary);
            }
            Err(note) => {
                eprintln!("xtask: WARNING: {note}; the FMU leaves it out");
                missing.push(note);
            }
        }
    }
    if built.is_empty() {
        anyhow::bail!("no platform could be built:\n  {}", missing.join("\n  "));
    }
    Ok((built, missing))
}

/// What one platform's build outcome means: its binary; or, for an optional platform, a note
/// that it was left out (`Ok(Err(note))`); or, for a `required` one (the host's, or every one
/// with `CI=true`), an error that stops the packing.
fn settle(
    platform: Platform,
    bytes: Result<Vec<u8>, String>,
    required: bool,
) -> anyhow::Result<Result<Binary, String>> {
    match bytes {
        Ok(bytes) => Ok(Ok(Binary { platform, bytes })),
        Err(why) if required => anyhow::bail!(
            "{} NOT built: {why} (required: the host's platform always, and with CI=true every \
             platform this host can build)",
            platform.folder
        ),
        Err(why) => Ok(Err(format!("{} NOT built: {why}", platform.folder))),
    }
}

fn cargo_build(root: &Path, triple: Option<&str>, env: &[(String, String)]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root)
        .args(["build", "--release", "--lib", "-p", "freexo-fmu"]);
    if let Some(t) = triple {
        cmd.args(["--target", t]);
    }
    cmd.envs(env.iter().map(|(k, v)| (k, v)));
    let what = match triple {
        Some(t) => format!("cargo build --release -p freexo-fmu --target {t}"),
        None => "cargo build --release -p freexo-fmu".to_string(),
    };
    match cmd.status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(format!("`{what}` failed ({s}; its errors are above)")),
        Err(e) => Err(format!("cannot run `{what}`: {e}")),
    }
}

/// Checks the tool chain of a cross target and returns the environment its build needs:
/// the installed Rust target, the mingw-w64 linker, and `BINDGEN_EXTRA_CLANG_ARGS_<triple>`
/// pointing clang (bindgen, for fmi-sys) at the mingw gcc's own include folder (`mm_malloc.h`),
/// found with `-print-file-name=include` (unless the variable is already set).
fn cross_env(triple: &str, gcc: &str) -> Result<Vec<(String, String)>, String> {
    let hint = "run `bash scripts/setup.sh`";
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let sysroot = Command::new(&rustc)
        .args(["--print", "sysroot"])
        .output()
        .map_err(|e| format!("cannot run {rustc}: {e}"))?;
    let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
    if !sysroot
        .join("lib/rustlib")
        .join(triple)
        .join("lib")
        .is_dir()
    {
        return Err(format!(
            "the Rust target {triple} is not installed (`rustup target add {triple}`; {hint})"
        ));
    }
    let mut env = Vec::new();
    let var = format!("BINDGEN_EXTRA_CLANG_ARGS_{}", triple.replace('-', "_"));
    let include = Command::new(gcc)
        .arg("-print-file-name=include")
        .output()
        .map_err(|e| {
            format!("the linker {gcc} cannot be run ({e}): apt gcc-mingw-w64-x86-64; {hint}")
        })?;
    let include = PathBuf::from(String::from_utf8_lossy(&include.stdout).trim());
    if std::env::var_os(&var).is_none() {
        if !include.join("mm_malloc.h").is_file() {
            return Err(format!(
                "{gcc} -print-file-name=include gave {}, which has no mm_malloc.h: set {var}=-I<dir>",
                include.display()
            ));
        }
        env.push((var, format!("-I{}", include.display())));
    }
    Ok(env)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_platform_is_built_first_and_darwin64_only_on_a_mac() {
        let plan = plan();
        assert!(matches!(plan[0].1, Build::Host), "host first");
        let folders: Vec<&str> = plan.iter().map(|(p, _)| p.folder).collect();
        assert_eq!(folders.len(), 3);
        for f in ["linux64", "win64", "darwin64"] {
            assert!(folders.contains(&f), "{folders:?}");
        }
        let darwin = plan.iter().find(|(p, _)| p.folder == "darwin64").unwrap();
        assert_eq!(
            matches!(darwin.1, Build::Never(_)),
            !cfg!(target_os = "macos")
        );
        if cfg!(target_os = "linux") {
            let win = plan.iter().find(|(p, _)| p.folder == "win64").unwrap();
            assert!(matches!(win.1, Build::Cross(WIN64_TRIPLE)));
        }
    }

    #[test]
    fn entries_follow_fmi2_platform_folders() {
        assert_eq!(LINUX64.entry("freexo"), "binaries/linux64/freexo.so");
        assert_eq!(WIN64.entry("freexo"), "binaries/win64/freexo.dll");
        assert_eq!(DARWIN64.entry("freexo"), "binaries/darwin64/freexo.dylib");
        assert_eq!(
            WIN64.entry("freexo_plant"),
            "binaries/win64/freexo_plant.dll"
        );
    }

    #[test]
    fn a_missing_tool_chain_is_named_with_the_fix() {
        let e = cross_env("x86_64-unknown-no-such-os", MINGW_GCC).unwrap_err();
        assert!(e.contains("is not installed"), "{e}");
        assert!(
            e.contains("rustup target add x86_64-unknown-no-such-os"),
            "{e}"
        );
        // The target the host has (always installed) passes that check and fails on the linker.
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let vv = Command::new(rustc).arg("-vV").output().expect("rustc -vV");
        let vv = String::from_utf8_lossy(&vv.stdout).into_owned();
        let host = vv
            .lines()
            .find_map(|l| l.strip_prefix("host: "))
            .expect("rustc -vV names the host");
        let e = cross_env(host, "no-such-mingw-gcc").unwrap_err();
        assert!(e.contains("no-such-mingw-gcc cannot be run"), "{e}");
        assert!(e.contains("gcc-mingw-w64-x86-64"), "{e}");
    }

    #[test]
    fn outside_ci_a_failed_platform_is_a_note_and_in_ci_an_error() {
        let ok = settle(WIN64, Ok(vec![1, 2]), true).unwrap().unwrap();
        assert_eq!(ok.bytes, [1, 2]);
        let note = settle(WIN64, Err("no linker".into()), false)
            .unwrap()
            .err()
            .unwrap();
        assert!(note.starts_with("win64 NOT built: no linker"), "{note}");
        let err = settle(WIN64, Err("no linker".into()), true).err().unwrap();
        assert!(format!("{err}").contains("required"), "{err}");
    }
}
