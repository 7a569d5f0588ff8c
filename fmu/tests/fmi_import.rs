//! Loads the built FMU shared library through the `fmi` crate's importer (rust-fmi), the way a
//! Rust co-simulation master would: an `.fmu` is assembled in a temp dir from the rendered
//! model description, the cdylib cargo built beside this test binary and the default
//! resources, then imported, instantiated twice and stepped.

use std::io::Write as _;
use std::path::PathBuf;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use freexo_fmu::model::Spec;
use freexo_fmu::models::controller::{self, vr};
use freexo_fmu::{engine, render_model_description};

/// The cdylib cargo built for this test run (same profile, `deps/` or its parent).
fn built_library() -> PathBuf {
    let exe = std::env::current_exe().expect("test exe path");
    let deps = exe.parent().expect("deps dir").to_path_buf();
    for dir in [
        deps.clone(),
        deps.parent().expect("profile dir").to_path_buf(),
    ] {
        let p = dir.join("libfreexo_fmu.so");
        if p.exists() {
            return p;
        }
    }
    panic!("libfreexo_fmu.so not found beside {}", exe.display());
}

/// Packs the FMU of `spec` as `cargo xtask fmu` does (the cdylib under the model identifier).
fn pack(spec: &Spec) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join(format!("{}.fmu", spec.model_identifier));
    let file = std::fs::File::create(&path).expect("create fmu");
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default();
    let mut add = |name: &str, bytes: &[u8]| {
        zip.start_file(name, opts).expect("zip entry");
        zip.write_all(bytes).expect("zip write");
    };
    add(
        "modelDescription.xml",
        render_model_description(spec).as_bytes(),
    );
    let so = std::fs::read(built_library()).expect("read cdylib");
    add(
        &format!("binaries/linux64/{}.so", spec.model_identifier),
        &so,
    );
    for (name, text) in (spec.resources)() {
        add(&format!("resources/{name}"), text.as_bytes());
    }
    zip.finish().expect("zip finish");
    (dir, path)
}

fn step_trajectory(inst: &mut InstanceCS, rows: &[[f64; 7]]) -> Vec<[f64; 7]> {
    (0..rows.len()).map(|k| step_at(inst, rows, k)).collect()
}

#[test]
fn fmi_crate_imports_instantiates_and_steps_two_independent_instances() {
    let (_dir, path) = pack(&controller::SPEC);
    let import: Fmi2Import = fmi::import::from_path(&path).expect("fmi import");
    let rows: Vec<[f64; 7]> = engine::adl_trajectory_rows(0.3);

    let mut a = import
        .instantiate_cs("a", false, true)
        .expect("instantiate a");
    let mut b = import
        .instantiate_cs("b", false, true)
        .expect("instantiate b");
    for i in [&mut a, &mut b] {
        i.setup_experiment(None, 0.0, None).expect("setup");
        i.enter_initialization_mode().expect("enter init");
        i.exit_initialization_mode().expect("exit init");
    }
    // b runs a different trajectory, interleaved with a.
    let reversed: Vec<[f64; 7]> = rows.iter().rev().copied().collect();
    let mut out_a = Vec::new();
    for k in 0..rows.len() {
        out_a.push(step_at(&mut a, &rows, k));
        step_at(&mut b, &reversed, k);
    }

    let mut c = import
        .instantiate_cs("c", false, true)
        .expect("instantiate c");
    c.setup_experiment(None, 0.0, None).expect("setup");
    c.enter_initialization_mode().expect("enter init");
    c.exit_initialization_mode().expect("exit init");
    let alone = step_trajectory(&mut c, &rows);
    assert_eq!(out_a, alone, "instance a was disturbed by instance b");
    assert!(alone.iter().flatten().all(|x| x.is_finite()));

    // One code path: the FMU's θ equals the in-process controller's on the same targets.
    let mut ctl = engine::default_controller().expect("controller");
    let poses: Vec<_> = rows
        .iter()
        .map(|r| {
            nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::new(r[0], r[1], r[2]),
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    r[3], r[4], r[5], r[6],
                )),
            )
        })
        .collect();
    let direct = ctl.run(&poses).expect("controller run");
    let worst = direct
        .iter()
        .zip(&alone)
        .flat_map(|(d, f)| (0..7).map(move |j| (d.solution.q[j] - f[j]).abs()))
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-12,
        "FMU and in-process controller differ by {worst} rad"
    );

    // Misuse through the importer: a step of 1.5 ms is refused.
    assert!(c.do_step(rows.len() as f64 * 0.001, 0.0015, true).is_err());
}

/// Sets the inputs of row `k`, steps from `k` ms by 1 ms and returns θ1..θ7.
fn step_at(inst: &mut InstanceCS, rows: &[[f64; 7]], k: usize) -> [f64; 7] {
    let inputs = [
        vr::TARGET_PX,
        vr::TARGET_PY,
        vr::TARGET_PZ,
        vr::TARGET_QW,
        vr::TARGET_QX,
        vr::TARGET_QY,
        vr::TARGET_QZ,
    ];
    let thetas: Vec<u32> = (0..7).map(|j| vr::THETA_1 + j).collect();
    inst.set_real(&inputs, &rows[k]).expect("set inputs");
    inst.do_step(k as f64 * 0.001, 0.001, true)
        .expect("do_step");
    let mut th = [0.0; 7];
    inst.get_real(&thetas, &mut th).expect("get theta");
    th
}

/// The plant FMU alone through the `fmi` crate: two interleaved instances stepped on the ADL
/// joint motion as commands give the same measured θ as one alone, and as the in-process
/// `freexo_core::plant::Plant` on the same commands (one code path, ≤ 1e-12 rad).
#[test]
fn fmi_crate_imports_and_steps_the_plant_fmu() {
    use freexo_core::plant::{Plant, PlantConfig};
    use freexo_fmu::models::plant::{self as plant_fmu, vr as pvr};

    let (_dir, path) = pack(&plant_fmu::SPEC);
    let import: Fmi2Import = fmi::import::from_path(&path).expect("fmi import");
    let rows = engine::adl_theta_rows(0.3);
    let cmd: Vec<u32> = (0..7).map(|j| pvr::THETA_CMD_1 + j).collect();
    let measured: Vec<u32> = (0..7).map(|j| pvr::MEASURED_THETA_1 + j).collect();
    let step = |inst: &mut InstanceCS, k: usize, row: &[f64; 7]| -> [f64; 7] {
        inst.set_real(&cmd, row).expect("set commands");
        inst.do_step(k as f64 * 0.001, 0.001, true)
            .expect("do_step");
        let mut m = [0.0; 7];
        inst.get_real(&measured, &mut m).expect("get measured");
        m
    };
    let mut insts: Vec<InstanceCS> = ["p", "q", "alone"]
        .iter()
        .map(|n| {
            let mut i = import.instantiate_cs(n, false, true).expect("instantiate");
            i.setup_experiment(None, 0.0, None).expect("setup");
            i.enter_initialization_mode().expect("enter init");
            i.exit_initialization_mode().expect("exit init");
            i
        })
        .collect();
    let mut alone_inst = insts.pop().expect("alone");
    let (mut p, mut q) = (insts.remove(0), insts.remove(0));
    let mut out_p = Vec::new();
    for (k, row) in rows.iter().enumerate() {
        out_p.push(step(&mut p, k, row));
        let mut other = *row;
        other[5] -= 0.3;
        step(&mut q, k, &other);
    }
    let alone: Vec<[f64; 7]> = rows
        .iter()
        .enumerate()
        .map(|(k, row)| step(&mut alone_inst, k, row))
        .collect();
    assert_eq!(out_p, alone, "instance p was disturbed by instance q");
    assert!(alone.iter().flatten().all(|x| x.is_finite()));

    let model = freexo_core::KinematicModel::free_default();
    let mut direct = Plant::new(model, PlantConfig::default()).expect("plant");
    direct.reset(&freexo_core::Joints::from_column_slice(
        &engine::defaults().home_theta_rad,
    ));
    let mut worst = 0.0f64;
    for (row, f) in rows.iter().zip(&alone) {
        direct
            .step(&freexo_core::Joints::from_column_slice(row), 0.001)
            .expect("plant step");
        let m = direct.output().measured_theta_rad;
        for j in 0..7 {
            worst = worst.max((m[j] - f[j]).abs());
        }
    }
    assert!(
        worst <= 1e-12,
        "FMU and in-process plant differ by {worst} rad"
    );
    // Misuse through the importer: a step of 1.5 ms is refused.
    assert!(
        alone_inst
            .do_step(rows.len() as f64 * 0.001, 0.0015, true)
            .is_err()
    );
}
