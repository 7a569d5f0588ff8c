//! The FMU does not compile the training path: `freexo-fmu`'s normal dependency tree (what
//! `cargo build -p freexo-fmu --lib`, and so `cargo xtask fmu`, compiles into the cdylib) holds
//! neither faer nor freexo-core's `training` feature. The tick only predicts, on nalgebra.

use std::process::Command;

/// `cargo tree -p freexo-fmu -e <edges>` from the workspace, offline (nothing downloads at test
/// time: the lock file and the registry cache of the build that ran this test suffice).
fn tree(edges: &str) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml");
    let out = Command::new(cargo)
        .args(["tree", "--offline", "--manifest-path", manifest])
        .args(["-p", "freexo-fmu", "-e", edges, "--prefix", "none"])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 tree")
}

#[test]
fn the_fmu_compiles_neither_faer_nor_the_training_feature() {
    let normal = tree("normal");
    assert!(
        normal.lines().any(|l| l.starts_with("freexo-core ")),
        "freexo-core missing from the FMU's tree:\n{normal}"
    );
    // Crate names only (a checkout's path may itself contain "faer").
    let faer: Vec<&str> = normal
        .lines()
        .filter(|l| {
            l.split_whitespace()
                .next()
                .is_some_and(|c| c.contains("faer"))
        })
        .collect();
    assert!(faer.is_empty(), "faer in the FMU's tree: {faer:?}");
    let features = tree("normal,features");
    let training: Vec<&str> = features
        .lines()
        .filter(|l| l.starts_with("freexo-core feature \"training\""))
        .collect();
    assert!(
        training.is_empty(),
        "freexo-core's training feature on in the FMU: {training:?}"
    );
}
