//! Integration tests of the kinematic model, FK, Jacobian, DLS, J-IK and CTPPG-IK (issue 2).
use freexo_core::kinematics::{
    Data, compute_jacobian, forward_kinematics, orientation_error, rotation_vector,
};
use freexo_core::model::{FREE_DEFAULT_TOML, Joints, KinematicModel};
use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PI: f64 = std::f64::consts::PI;

fn model() -> KinematicModel {
    KinematicModel::free_default()
}

fn random_in_limits(m: &KinematicModel, rng: &mut ChaCha8Rng) -> Joints {
    let lo = m.lower_limits_rad();
    let hi = m.upper_limits_rad();
    Joints::from_fn(|i, _| rng.random_range(lo[i]..=hi[i]))
}

fn assert_close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64, what: &str) {
    assert!((a - b).norm() <= tol, "{what}: {a:?} vs {b:?}");
}

#[test]
fn default_model_file_is_valid_and_round_trips() {
    let m = KinematicModel::from_toml_str(FREE_DEFAULT_TOML).unwrap();
    let text = m.to_toml_string();
    let m2 = KinematicModel::from_toml_str(&text).unwrap();
    assert_eq!(m.spec(), m2.spec());
    // The model itself (de)serialises through the validated spec.
    let json = serde_json::to_string(&m).unwrap();
    let m3: KinematicModel = serde_json::from_str(&json).unwrap();
    assert_eq!(m.spec(), m3.spec());
    let bad = json.replace("\"r_cs_m\":0.17", "\"r_cs_m\":-1.0");
    assert!(serde_json::from_str::<KinematicModel>(&bad).is_err());
    assert_eq!(m.joint_names().count(), 7);
    assert!((m.upper_arm_m() - 0.30).abs() < 1e-12);
    assert!((m.forearm_m() - 0.26).abs() < 1e-12);
}

#[test]
fn zero_pose_hangs_at_the_side_elbow_extended() {
    let m = model();
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &Joints::zeros());
    let oc = Vector3::new(0.0, 0.0, 0.02);
    let gh = oc + Vector3::new(0.0, 0.0, 0.17);
    assert_close(&d.oc_m(), &oc, 1e-15, "Oc");
    assert_close(&d.gh_centre_m(), &gh, 1e-15, "GH");
    assert_close(
        &d.elbow_centre_m(),
        &(gh - Vector3::y() * 0.30),
        1e-12,
        "elbow",
    );
    assert_close(
        &d.wrist_centre_m(),
        &(gh - Vector3::y() * 0.56),
        1e-12,
        "wrist",
    );
    // The W frame's axes equal the thorax axes at zero (tool rotation of the default file).
    let r = d.wrist().rotation;
    assert!(
        (r.matrix() - Rotation3::identity().matrix()).norm() < 1e-12,
        "{r:?}"
    );
    // Geometry of the GH block: the three axes meet at GH with 4π/9 between neighbours.
    let z = |j: usize| {
        d.joint_frame(j)
            .unwrap()
            .rotation
            .matrix()
            .column(2)
            .into_owned()
    };
    for (a, b) in [(3, 4), (4, 5)] {
        let ang = z(a).dot(&z(b)).clamp(-1.0, 1.0).acos();
        assert!((ang - 4.0 * PI / 9.0).abs() < 1e-12, "axes {a},{b}: {ang}");
    }
    for j in 3..=5 {
        assert_close(
            &d.joint_frame(j).unwrap().translation.vector,
            &gh,
            1e-15,
            "GH axes",
        );
    }
    // z3 = (1, 2, −2)/3; elbow axis lateral (+Z) so that θ6 > 0 flexes forward.
    assert_close(&z(3), &(Vector3::new(1.0, 2.0, -2.0) / 3.0), 1e-12, "z3");
    assert_close(&z(6), &Vector3::z(), 1e-12, "z6");
    // The π/6 bend: elbow axis at π/6 from the joint-5 axis, both ⊥ humerus.
    let ang56 = z(5).dot(&z(6)).acos();
    assert!((ang56 - PI / 6.0).abs() < 1e-12, "{ang56}");
    assert!(z(5).dot(&Vector3::y()).abs() < 1e-12);
    // Pronation axis along the forearm, pointing to the elbow (up at zero).
    assert_close(&z(7), &Vector3::y(), 1e-12, "z7");
}

#[test]
fn hand_computed_poses() {
    let m = model();
    let mut d = Data::new(&m);
    // Girdle only: O_s = Oc + r (sin θ2 cos θ1, sin θ1, cos θ2 cos θ1); orientation unchanged,
    // so the arm still hangs from the moved GH.
    let (t1, t2) = (0.3_f64, -0.2_f64);
    let q = Joints::from_column_slice(&[t1, t2, 0.0, 0.0, 0.0, 0.0, 0.0]);
    forward_kinematics(&m, &mut d, &q);
    let gh = Vector3::new(0.0, 0.0, 0.02)
        + 0.17 * Vector3::new(t2.sin() * t1.cos(), t1.sin(), t2.cos() * t1.cos());
    assert_close(&d.gh_centre_m(), &gh, 1e-15, "GH girdle");
    assert_close(
        &d.wrist_centre_m(),
        &(gh - Vector3::y() * 0.56),
        1e-12,
        "W girdle",
    );
    assert!((d.wrist().rotation.matrix() - Rotation3::identity().matrix()).norm() < 1e-12);
    // Elbow flexed by π/2: forearm points forward (+X), hand frame rotated by π/2 about +Z.
    let q = Joints::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, PI / 2.0, 0.0]);
    forward_kinematics(&m, &mut d, &q);
    let gh = Vector3::new(0.0, 0.0, 0.19);
    let e = gh - Vector3::y() * 0.30;
    assert_close(&d.elbow_centre_m(), &e, 1e-12, "E flexed");
    assert_close(
        &d.wrist_centre_m(),
        &(e + Vector3::x() * 0.26),
        1e-12,
        "W flexed",
    );
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), PI / 2.0);
    assert!((d.wrist().rotation.matrix() - rz.matrix()).norm() < 1e-12);
    // Pronation θ7 turns the hand about the forearm axis (pointing to the elbow) without
    // moving the wrist centre.
    let q = Joints::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7]);
    forward_kinematics(&m, &mut d, &q);
    assert_close(
        &d.wrist_centre_m(),
        &(gh - Vector3::y() * 0.56),
        1e-12,
        "W pron",
    );
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7);
    assert!((d.wrist().rotation.matrix() - ry.matrix()).norm() < 1e-12);
    // Joint 3 rotates the whole arm about z3 through GH: W = GH + R(z3, θ3)(W0 − GH).
    let q = Joints::from_column_slice(&[0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 0.0]);
    forward_kinematics(&m, &mut d, &q);
    let z3 = nalgebra::Unit::new_normalize(Vector3::new(1.0, 2.0, -2.0));
    let r3 = Rotation3::from_axis_angle(&z3, 0.9);
    assert_close(
        &d.wrist_centre_m(),
        &(gh + r3 * (-Vector3::y() * 0.56)),
        1e-12,
        "W j3",
    );
}

#[test]
fn jacobian_matches_central_differences_1000_configs() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let h = 1e-6;
    let mut worst = 0.0_f64;
    for _ in 0..1000 {
        let q = random_in_limits(&m, &mut rng);
        compute_jacobian(&m, &mut d, &q);
        let jac = *d.jacobian();
        for c in 0..7 {
            let mut qp = q;
            qp[c] += h;
            forward_kinematics(&m, &mut d, &qp);
            let (pp, rp) = (d.wrist_centre_m(), d.wrist().rotation);
            let mut qm = q;
            qm[c] -= h;
            forward_kinematics(&m, &mut d, &qm);
            let (pm, rm) = (d.wrist_centre_m(), d.wrist().rotation);
            let v = (pp - pm) / (2.0 * h);
            // Angular velocity (thorax axes): rotation vector of R(+h)·R(−h)ᵀ over 2h.
            let w = orientation_error(&rp, &rm) / (2.0 * h);
            let err_w = (jac.fixed_view::<3, 1>(0, c) - w).amax();
            let err_v = (jac.fixed_view::<3, 1>(3, c) - v).amax();
            worst = worst.max(err_w).max(err_v);
        }
    }
    eprintln!("jacobian vs central differences: worst abs error {worst:.2e} over 1000 configs");
    assert!(worst <= 1e-7, "worst {worst:e}");
}

#[test]
fn girdle_columns_have_zero_angular_part() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..100 {
        let q = random_in_limits(&m, &mut rng);
        compute_jacobian(&m, &mut d, &q);
        assert_eq!(d.jacobian().fixed_view::<3, 2>(0, 0).amax(), 0.0);
        assert!(d.jacobian().fixed_view::<3, 2>(3, 0).amax() > 0.0);
    }
}

#[test]
fn malformed_model_names_field_and_value() {
    let bad = FREE_DEFAULT_TOML.replace("r_cs_m = 0.17", "r_cs_m = -0.17");
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("girdle.r_cs_m") && e.contains("-0.17"), "{e}");
    let bad = FREE_DEFAULT_TOML.replace("upper_rad = 2.50", "upper_rad = -2.50");
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("joint[5].upper_rad") && e.contains("-2.5"),
        "{e}"
    );
    let bad = FREE_DEFAULT_TOML.replace(
        "velocity_rad_s = 3.0\n\n[[joint]]\nname = \"gh_1\"",
        "velocity_rad_s = 0.0\n\n[[joint]]\nname = \"gh_1\"",
    );
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("joint[1].velocity_rad_s") && e.contains('0'),
        "{e}"
    );
    let bad = FREE_DEFAULT_TOML.replace("name = \"gh_3\"", "name = \"gh_1\"");
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("joint[4].name") && e.contains("gh_1"), "{e}");
    let bad = FREE_DEFAULT_TOML.replace("a_m = 0.30", "a_m = nan");
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("mdh[3].a_m") && e.contains("NaN"), "{e}");
    let bad = FREE_DEFAULT_TOML.replace("d_m = -0.26", "d_m = -0.26\nbogus = 1");
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
    // Four MDH rows instead of five.
    let idx = FREE_DEFAULT_TOML.find("[[mdh]] # joint 7").unwrap();
    let end = FREE_DEFAULT_TOML.find("[tool]").unwrap();
    let bad = format!("{}{}", &FREE_DEFAULT_TOML[..idx], &FREE_DEFAULT_TOML[end..]);
    let e = KinematicModel::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("mdh") && e.contains("4 rows"), "{e}");
}

#[test]
fn with_subject_rescales_segments() {
    let m = model();
    let oc = Vector3::new(-0.01, 0.005, 0.025);
    let s = m.with_subject(oc, 0.16, 0.28, 0.24).unwrap();
    assert!((s.upper_arm_m() - 0.28).abs() < 1e-12);
    assert!((s.forearm_m() - 0.24).abs() < 1e-12);
    let mut d = Data::new(&s);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..50 {
        let q = random_in_limits(&s, &mut rng);
        forward_kinematics(&s, &mut d, &q);
        assert!(((d.gh_centre_m() - oc).norm() - 0.16).abs() < 1e-12);
        assert!(((d.elbow_centre_m() - d.gh_centre_m()).norm() - 0.28).abs() < 1e-12);
        assert!(((d.wrist_centre_m() - d.elbow_centre_m()).norm() - 0.24).abs() < 1e-12);
        // θ1 ≡ φed, θ2 ≡ φpr (CONVENTIONS.md) for the scaled model too.
        let w = d.gh_centre_m() - oc;
        assert!(((w.y / w.norm()).asin() - q[0]).abs() < 1e-12);
        assert!((w.x.atan2(w.z) - q[1]).abs() < 1e-12);
    }
    assert!(m.with_subject(oc, 0.0, 0.3, 0.26).is_err());
    assert!(m.with_subject(oc, 0.17, f64::NAN, 0.26).is_err());
}

#[test]
fn rotation_vector_is_accurate_small_and_near_pi() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..2000 {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ));
        // 5e-4 and 9.99e-4: the small-angle series; 1.001e-3: atan2 again.
        for ang in [
            1e-9,
            1e-5,
            5e-4,
            9.99e-4,
            1.001e-3,
            0.3,
            2.0,
            PI - 1e-3,
            PI - 1e-9,
        ] {
            let r = Rotation3::from_axis_angle(&axis, ang);
            let v = rotation_vector(&r);
            let tol = if ang > 3.0 {
                1e-6
            } else {
                1e-12 * ang.max(1e-3)
            };
            assert!(
                (v - axis.into_inner() * ang).norm() <= tol,
                "{ang}: {v:?} vs {axis:?}"
            );
        }
    }
}

// ---------------------------------------------------------------- DLS, J-IK, CTPPG-IK

use freexo_core::dls::{self, DlsParams};
use freexo_core::ik::ctppg::{orientation_sigma_min, position_sigma_min, shoulder_sigma_min};
use freexo_core::ik::{CtppgParams, CtppgSolver, CtppgUpdate, JikParams, JikSolver, Termination};
use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Translation3, UnitQuaternion};

fn ctppg() -> CtppgSolver {
    CtppgSolver::new(CtppgParams::default().check().unwrap())
}

fn fk_pose(m: &KinematicModel, d: &mut Data, q: &Joints) -> Isometry3<f64> {
    forward_kinematics(m, d, q);
    d.wrist_pose()
}

fn percentile(sorted: &[u32], p: f64) -> u32 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

#[test]
fn dls_is_exact_away_from_singularities_and_bounded_near_them() {
    let p = DlsParams::default();
    // Well conditioned: equals the exact solution of a square system.
    let j = Matrix3::new(1.0, 0.2, 0.0, 0.0, 0.8, 0.1, 0.3, 0.0, 1.2);
    let e = Vector3::new(0.1, -0.2, 0.3);
    let s = dls::solve(&j, &e, &p);
    assert_eq!(s.lambda_sq, 0.0);
    assert!((j * s.delta - e).norm() < 1e-12);
    // Nearly singular: the step is bounded by |e| / (2 λ), not |e| / σmin.
    let j = SMatrix::<f64, 2, 3>::new(1.0, 0.0, 0.0, 0.0, 1e-9, 0.0);
    let e = nalgebra::Vector2::new(0.0, 0.01);
    let s = dls::solve(&j, &e, &p);
    assert!(s.sigma_min < 1e-8 && s.lambda_sq > 0.99 * p.lambda_max * p.lambda_max);
    assert!(
        s.delta.norm() <= 0.01 / (2.0 * p.lambda_max * 0.99),
        "{:?}",
        s.delta
    );
    // Tall and wide forms agree with the pseudo-inverse.
    let a = SMatrix::<f64, 3, 2>::new(0.3, 0.1, 0.0, 0.2, 0.1, 0.4);
    let r = Vector3::new(0.01, 0.02, -0.01);
    let (pinv, _, _) = dls::pseudo_inverse(&a, &p);
    assert!((pinv * r - dls::solve(&a, &r, &p).delta).norm() < 1e-14);
    let expect = (a.transpose() * a).try_inverse().unwrap() * a.transpose() * r;
    assert!((expect - dls::solve(&a, &r, &p).delta).norm() < 1e-12);
    // σmin (closed form for 3×3 Gram matrices) agrees with the SVD.
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..1000 {
        let j = SMatrix::<f64, 3, 5>::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let svd = j.svd(false, false).singular_values.min();
        assert!(
            (dls::sigma_min(&j) - svd).abs() < 1e-7,
            "{} vs {svd}",
            dls::sigma_min(&j)
        );
        let a = SMatrix::<f64, 6, 7>::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let svd = a.svd(false, false).singular_values.min();
        assert!((dls::sigma_min(&a) - svd).abs() < 1e-7);
    }
    assert!(DlsParams::new(f64::NAN, 0.1).check().is_err());
    assert!(DlsParams::new(0.1, -1.0).check().is_err());
}

/// CTPPG-IK recovers θ from FK(θ) with θ̂ = (θ1, θ2), warm-started 1 ms of motion away.
#[test]
fn ctppg_recovers_theta_from_fk_10000_configs() {
    let m = model();
    let mut d = Data::new(&m);
    let solver = ctppg();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 10_000;
    let mut iters = Vec::with_capacity(n);
    let mut ok = 0usize;
    let mut worst_q = 0.0_f64;
    let mut fails = Vec::new();
    let (mut n_fail, mut max_fail_theta6) = (0usize, 0.0_f64);
    for _ in 0..n {
        let theta = random_in_limits(&m, &mut rng);
        let target = fk_pose(&m, &mut d, &theta);
        // 1 ms of motion at 1–2 rad/s per joint, random signs.
        let q_start = Joints::from_fn(|_, _| {
            let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            s * rng.random_range(1.0..2.0) * 1e-3
        }) + theta;
        let sol = solver
            .solve(&m, &mut d, &target, [theta[0], theta[1]], &q_start)
            .unwrap();
        let dq = (sol.q - theta).amax();
        iters.push(sol.iterations);
        if sol.termination == Termination::Converged && dq <= 1e-4 {
            ok += 1;
            worst_q = worst_q.max(dq);
        } else {
            n_fail += 1;
            max_fail_theta6 = max_fail_theta6.max(theta[5]);
            if fails.len() < 3 {
                fails.push((theta, sol));
            }
        }
    }
    iters.sort_unstable();
    let rate = ok as f64 / n as f64;
    eprintln!(
        "CTPPG recovery: success {ok}/{n} = {:.2} %, iterations median {} p99 {} max {}, worst |q-θ|∞ of successes {worst_q:.1e} rad",
        100.0 * rate,
        percentile(&iters, 0.5),
        percentile(&iters, 0.99),
        iters[n - 1]
    );
    eprintln!("  {n_fail} failures, all with θ6 ≤ {max_fail_theta6:.4} rad (elbow extension)");
    for (theta, sol) in &fails {
        eprintln!("  failure: θ = {:?} → {:?}", theta.as_slice(), sol);
    }
    assert!(rate >= 0.995, "success rate {rate}");
    assert!(percentile(&iters, 0.5) <= 5);
}

#[test]
fn printed_plus_gradient_sign_diverges() {
    let m = model();
    let mut d = Data::new(&m);
    let theta = Joints::from_column_slice(&[0.1, -0.1, 0.3, 0.4, -0.5, 1.2, 0.2]);
    let target = fk_pose(&m, &mut d, &theta);
    let girdle = [theta[0] + 0.01, theta[1] - 0.01];
    let run = |update: CtppgUpdate, iters: u32, d: &mut Data| {
        let p = CtppgParams::default()
            .update(update)
            .stop(|s| s.max_iterations(iters))
            .check()
            .unwrap();
        CtppgSolver::new(p)
            .solve(&m, d, &target, girdle, &theta)
            .unwrap()
    };
    let g = |s: &freexo_core::ik::IkSolution| s.girdle_error_rad[0].hypot(s.girdle_error_rad[1]);
    let e0 = 0.01_f64.hypot(0.01);
    let mut prev = e0;
    for k in 1..=4 {
        let s = run(CtppgUpdate::PaperPrinted, k, &mut d);
        eprintln!("printed +k∇H: iteration {k}: girdle error {:.4} rad", g(&s));
        assert!(g(&s) > prev, "girdle error must grow: {} after {k}", g(&s));
        prev = g(&s);
    }
    assert!(prev > 4.0 * e0, "{prev}");
    // The descent sign (default, strict priority) reaches θ̂ and the pose.
    let s = run(CtppgUpdate::TaskPriority, 50, &mut d);
    assert!(g(&s) < 1e-9 && s.termination.is_success(), "{s:?}");
    // The literal formula with the descent sign reduces the girdle error too.
    let s = run(CtppgUpdate::PaperDescent, 50, &mut d);
    eprintln!("paper formula with −k∇H: {s:?}");
    assert!(g(&s) < e0, "{s:?}");
}

#[test]
fn non_finite_inputs_are_errors() {
    let m = model();
    let mut d = Data::new(&m);
    let q = Joints::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let good = fk_pose(&m, &mut d, &q);
    let jik = JikSolver::new(JikParams::default().check().unwrap());
    let c = ctppg();
    let mut bad_t = good;
    bad_t.translation.vector.x = f64::NAN;
    let mut bad_r = good;
    bad_r.rotation =
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::INFINITY, 0.0, 0.0, 0.0));
    let mut bad_q = q;
    bad_q[3] = f64::NEG_INFINITY;
    for (t, g, qs) in [
        (bad_t, [0.0, 0.0], q),
        (bad_r, [0.0, 0.0], q),
        (good, [f64::NAN, 0.0], q),
        (good, [0.0, 0.0], bad_q),
    ] {
        let e = c.solve(&m, &mut d, &t, g, &qs).unwrap_err();
        assert!(matches!(e, freexo_core::Error::InvalidInput { .. }), "{e}");
        assert!(jik.solve(&m, &mut d, &t, g, &qs).is_err());
    }
    assert!(c.solve(&m, &mut d, &good, [0.0, 0.0], &q).is_ok());
}

#[test]
fn params_are_checked() {
    assert!(
        CtppgParams::default()
            .girdle_gain(f64::NAN)
            .check()
            .is_err()
    );
    assert!(CtppgParams::default().girdle_gain(2.0).check().is_err());
    assert!(
        CtppgParams::default()
            .stop(|s| s.position_tol_m(0.0))
            .check()
            .is_err()
    );
    assert!(
        CtppgParams::default()
            .stop(|s| s.max_iterations(0))
            .check()
            .is_err()
    );
    assert!(
        CtppgParams::default()
            .stop(|s| s.tick_s(Some(-1e-3)))
            .check()
            .is_err()
    );
    assert!(
        CtppgParams::default()
            .orientation_dls(DlsParams::new(0.0, 0.1))
            .check()
            .is_err()
    );
    assert!(
        JikParams::default()
            .stop(|s| s.max_step_rad(f64::INFINITY))
            .check()
            .is_err()
    );
    assert!(
        JikParams::default()
            .stop(|s| s.max_iterations(0))
            .check()
            .is_err()
    );
    assert!(CtppgParams::default().girdle_tol_rad(0.0).check().is_err());
    let e = CtppgParams::default()
        .girdle_gain(-1.0)
        .check()
        .unwrap_err()
        .to_string();
    assert!(e.contains("girdle_gain") && e.contains("-1"), "{e}");
}

/// Near the elbow singularity (arm straight) a target that asks for radial motion gives a
/// bounded joint step (DLS), not a blow-up, for both solvers.
#[test]
fn near_singular_targets_give_bounded_steps() {
    let m = model();
    let mut d = Data::new(&m);
    for theta6 in [0.0, 1e-6, 1e-3] {
        let q = Joints::from_column_slice(&[0.1, 0.0, 0.2, 0.3, 0.1, theta6, 0.0]);
        let pose = fk_pose(&m, &mut d, &q);
        let outward = (d.wrist_centre_m() - d.gh_centre_m()).normalize();
        let target = Isometry3::from_parts(
            Translation3::from(pose.translation.vector + outward * 0.005),
            pose.rotation,
        );
        let c = CtppgSolver::new(
            CtppgParams::default()
                .stop(|s| s.max_iterations(1).max_step_rad(1e3))
                .check()
                .unwrap(),
        );
        let s = c.solve(&m, &mut d, &target, [q[0], q[1]], &q).unwrap();
        let step = (s.q - q).amax();
        assert!(
            step.is_finite() && step < 0.6,
            "ctppg θ6={theta6}: step {step}"
        );
        let j = JikSolver::new(
            JikParams::default()
                .stop(|s| s.max_iterations(1).max_step_rad(1e3))
                .check()
                .unwrap(),
        );
        let s = j.solve(&m, &mut d, &target, [q[0], q[1]], &q).unwrap();
        let step = (s.q - q).amax();
        assert!(
            step.is_finite() && step < 0.6,
            "jik θ6={theta6}: step {step}"
        );
    }
    // Many iterations at the singular point stay finite and inside the limits.
    let q = Joints::from_column_slice(&[0.1, 0.0, 0.2, 0.3, 0.1, 0.0, 0.0]);
    let pose = fk_pose(&m, &mut d, &q);
    let target = Isometry3::from_parts(
        Translation3::from(pose.translation.vector + Vector3::new(0.0, -0.05, 0.0)),
        pose.rotation,
    );
    let s = ctppg()
        .solve(&m, &mut d, &target, [q[0], q[1]], &q)
        .unwrap();
    assert!(m.within_limits(&s.q), "{s:?}");
}

#[test]
fn joint_and_velocity_limits_are_enforced() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let tick = 1e-3;
    let c = CtppgSolver::new(
        CtppgParams::default()
            .stop(|s| s.tick_s(Some(tick)))
            .check()
            .unwrap(),
    );
    for _ in 0..200 {
        let a = random_in_limits(&m, &mut rng);
        let b = random_in_limits(&m, &mut rng);
        let target = fk_pose(&m, &mut d, &b);
        let s = c.solve(&m, &mut d, &target, [b[0], b[1]], &a).unwrap();
        assert!(m.within_limits(&s.q));
        let v = m.velocity_limits_rad_s();
        for i in 0..7 {
            assert!(
                (s.q[i] - a[i]).abs() <= v[i] * tick + 1e-12,
                "joint {i}: {s:?}"
            );
        }
        // Girdle target outside the limits: the girdle joint ends on its bound.
        let s = ctppg().solve(&m, &mut d, &target, [2.0, b[1]], &b).unwrap();
        assert!(m.within_limits(&s.q));
        assert_eq!(s.q[0], m.upper_limits_rad()[0]);
        assert!(s.saturated_mask & 1 == 1);
        assert!(!s.termination.is_success());
    }
}

#[test]
fn jik_reaches_pose_but_ignores_girdle() {
    let m = model();
    let mut d = Data::new(&m);
    let j = JikSolver::new(JikParams::default().check().unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut ok = 0;
    for _ in 0..200 {
        let theta = random_in_limits(&m, &mut rng);
        let target = fk_pose(&m, &mut d, &theta);
        let q_start = theta + Joints::repeat(0.01);
        let s = j
            .solve(&m, &mut d, &target, [theta[0], theta[1]], &q_start)
            .unwrap();
        if s.termination == Termination::Converged {
            ok += 1;
            let pose = fk_pose(&m, &mut d, &s.q);
            assert!((pose.translation.vector - target.translation.vector).norm() < 1e-5);
        }
    }
    assert!(ok >= 190, "{ok}");
}

/// A human arm pose as a wrist target: girdle angles, humerus direction `u`, elbow axis `e`
/// (made ⊥ `u`), elbow flexion `flex` (rad; forearm `f = cos·u + sin·(e × u)`), pronation
/// `psi` (rad), thorax axes.
#[derive(Clone)]
struct ArmPose {
    ed: f64,
    pr: f64,
    u: Vector3<f64>,
    e: Vector3<f64>,
    flex: f64,
    psi: f64,
}

impl ArmPose {
    /// From humerus and forearm directions.
    fn from_uf(ed: f64, pr: f64, u: Vector3<f64>, f: Vector3<f64>, psi: f64) -> Self {
        let (u, f) = (u.normalize(), f.normalize());
        Self {
            ed,
            pr,
            u,
            e: u.cross(&f).normalize(),
            flex: u.dot(&f).acos(),
            psi,
        }
    }
    fn forearm(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let u = self.u.normalize();
        let e = (self.e - u * u.dot(&self.e)).normalize();
        (u, e, u * self.flex.cos() + e.cross(&u) * self.flex.sin())
    }
}

fn arm_target(m: &KinematicModel, a: &ArmPose) -> Isometry3<f64> {
    let oc = m.oc_thorax_m();
    let gh = oc
        + m.r_cs_m() * Vector3::new(a.pr.sin() * a.ed.cos(), a.ed.sin(), a.pr.cos() * a.ed.cos());
    let (u, e, f) = a.forearm();
    let w = gh + u * m.upper_arm_m() + f * m.forearm_m();
    let (f0, e0) = (-Vector3::y(), Vector3::z());
    let r = Matrix3::from_columns(&[f, e, f.cross(&e)])
        * Matrix3::from_columns(&[f0, e0, f0.cross(&e0)]).transpose();
    let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(-f), a.psi)
        * Rotation3::from_matrix_unchecked(r);
    Isometry3::from_parts(
        Translation3::from(w),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn lerp_pose(a: &ArmPose, b: &ArmPose, s: f64) -> ArmPose {
    ArmPose {
        ed: a.ed + (b.ed - a.ed) * s,
        pr: a.pr + (b.pr - a.pr) * s,
        u: (a.u.normalize() * (1.0 - s) + b.u.normalize() * s).normalize(),
        e: (a.e.normalize() * (1.0 - s) + b.e.normalize() * s).normalize(),
        flex: a.flex + (b.flex - a.flex) * s,
        psi: a.psi + (b.psi - a.psi) * s,
    }
}

fn rest_pose() -> ArmPose {
    ArmPose {
        ed: 0.0,
        pr: 0.0,
        u: -Vector3::y(),
        e: Vector3::z(),
        flex: 0.3,
        psi: 0.0,
    }
}

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// Typical keyframes of the paper's four ADL motions (right arm, thorax axes).
fn adl_keyframes() -> Vec<(&'static str, Vec<ArmPose>)> {
    let p = ArmPose::from_uf;
    vec![
        (
            "reach to mouth",
            vec![
                p(0.02, -0.05, v(0.1, -1.0, 0.1), v(1.0, -0.1, -0.1), 0.3),
                p(0.08, 0.02, v(0.45, -0.85, 0.25), v(0.55, 0.7, -0.45), 0.6),
                p(0.12, 0.05, v(0.6, -0.6, 0.4), v(0.3, 0.8, -0.5), 0.8),
            ],
        ),
        (
            "clean table",
            vec![
                p(0.03, 0.05, v(0.5, -0.8, 0.1), v(1.0, -0.3, -0.3), 1.0),
                p(0.06, 0.15, v(0.7, -0.6, 0.5), v(1.0, -0.3, 0.3), 1.2),
                p(0.04, 0.20, v(0.5, -0.75, -0.2), v(0.7, -0.3, -0.7), 1.2),
                p(0.08, 0.25, v(0.8, -0.5, 0.2), v(1.0, -0.2, 0.0), 1.0),
            ],
        ),
        (
            "touch head",
            vec![
                p(0.25, -0.10, v(0.5, 0.3, 0.8), v(0.1, 0.5, -0.9), 0.5),
                p(0.22, -0.05, v(0.6, 0.1, 0.75), v(0.2, 0.6, -0.8), 0.4),
                p(0.30, -0.12, v(0.3, 0.5, 0.8), v(-0.3, 0.6, -0.7), 0.6),
            ],
        ),
        (
            "arm cycling",
            vec![
                p(0.02, 0.00, v(0.3, -0.9, 0.15), v(1.0, 0.1, 0.0), 0.0),
                p(0.08, 0.10, v(0.9, -0.3, 0.15), v(1.0, 0.3, 0.0), 0.0),
                p(0.25, 0.15, v(0.8, 0.45, 0.15), v(0.6, 0.8, 0.0), 0.0),
                p(0.10, 0.05, v(0.9, -0.1, 0.15), v(0.95, 0.25, 0.0), 0.0),
                p(0.03, -0.02, v(0.2, -0.5, 0.15), v(1.0, 0.4, 0.0), 0.0),
            ],
        ),
    ]
}

/// The four ADL motions, tracked at 1 ms-like steps from a rest pose by warm-started CTPPG,
/// stay away from the model's singularities: the GH axes, the orientation block and the
/// position subproblem keep their smallest singular values above thresholds, no joint hits a
/// limit, and the exoskeleton reproduces the arm (errors ~0).
#[test]
fn adl_poses_stay_away_from_singularities() {
    let m = model();
    let mut d = Data::new(&m);
    let c = ctppg();
    let rest = rest_pose();
    for (name, kfs) in adl_keyframes() {
        let mut path = vec![&rest];
        path.extend(kfs.iter());
        path.push(&rest);
        let mut q = Joints::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0]);
        let (mut s_sh, mut s_or, mut s_po) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let (mut worst_pos, mut max_it) = (0.0_f64, 0u32);
        let (mut qmin, mut qmax) = (
            Joints::repeat(f64::INFINITY),
            Joints::repeat(f64::NEG_INFINITY),
        );
        for w in path.windows(2) {
            let flex = w[1].flex;
            assert!(
                (0.3..=2.4).contains(&flex),
                "{name}: keyframe flexion {flex}"
            );
            for k in 1..=300 {
                let a = lerp_pose(w[0], w[1], k as f64 / 300.0);
                let target = arm_target(&m, &a);
                let s = c.solve(&m, &mut d, &target, [a.ed, a.pr], &q).unwrap();
                assert!(
                    s.termination.is_success() && s.saturated_mask == 0,
                    "{name}: {s:?}"
                );
                q = s.q;
                qmin = qmin.inf(&q);
                qmax = qmax.sup(&q);
                s_sh = s_sh.min(shoulder_sigma_min(&d));
                s_or = s_or.min(orientation_sigma_min(&d));
                s_po = s_po.min(position_sigma_min(&d));
                worst_pos = worst_pos.max(s.position_error_m);
                max_it = max_it.max(s.iterations);
            }
        }
        eprintln!(
            "{name}: min σ shoulder {s_sh:.3}, orientation {s_or:.3} rad/rad, position {s_po:.3} m/rad; worst position error {worst_pos:.1e} m, max iterations {max_it}"
        );
        eprintln!(
            "  joint ranges (rad): {:?}",
            (0..7)
                .map(|i| format!("[{:.2}, {:.2}]", qmin[i], qmax[i]))
                .collect::<Vec<_>>()
        );
        assert!(s_sh >= 0.5, "{name}: shoulder σmin {s_sh}");
        assert!(s_or >= 0.4, "{name}: orientation σmin {s_or}");
        assert!(s_po >= 0.03, "{name}: position σmin {s_po}");
        assert!(worst_pos <= 1e-6);
    }
}

#[test]
fn helpers_give_gh_and_elbow_for_humerus_angles() {
    let m = model();
    let mut d = Data::new(&m);
    let a = &adl_keyframes()[1].1[1];
    let target = arm_target(&m, a);
    let rest = Joints::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0]);
    // Walk there (cold solves from rest may pick another branch; warm-started path is unique).
    let mut q = rest;
    let r0 = rest_pose();
    for k in 1..=200 {
        let p = lerp_pose(&r0, a, k as f64 / 200.0);
        q = ctppg()
            .solve(&m, &mut d, &arm_target(&m, &p), [p.ed, p.pr], &q)
            .unwrap()
            .q;
    }
    let s = ctppg()
        .solve(&m, &mut d, &target, [a.ed, a.pr], &q)
        .unwrap();
    forward_kinematics(&m, &mut d, &s.q);
    let u = d.upper_arm_dir();
    assert!((u - a.u.normalize()).norm() < 1e-6, "{u:?}");
    let phi_po = (-u.y).acos();
    assert!(phi_po > 0.5);
    let _ = SVector::<f64, 1>::zeros();
}

/// The singularities are where the model file's documentation says: the GH axes become
/// coplanar at MDH angle θ4 + offset4 ∈ {0, π} (outside the joint-4 limits), and CTPPG's
/// position subproblem loses rank at full elbow extension (θ6 = 0).
#[test]
fn singularities_lie_where_documented() {
    let m = model();
    let mut d = Data::new(&m);
    let off4 = m.spec().mdh[1].theta_offset_rad;
    let base = Joints::from_column_slice(&[0.1, 0.0, 0.4, 0.0, 0.2, 1.0, 0.1]);
    let at = |t4: f64, t6: f64, d: &mut Data| {
        let mut q = base;
        q[3] = t4;
        q[5] = t6;
        compute_jacobian(&m, d, &q);
        (shoulder_sigma_min(d), position_sigma_min(d))
    };
    for singular in [-off4, PI - off4] {
        let (s, _) = at(singular, 1.0, &mut d);
        assert!(s < 1e-12, "shoulder σmin {s} at θ4 = {singular}");
        assert!(singular < m.lower_limits_rad()[3] || singular > m.upper_limits_rad()[3]);
    }
    let (lo, hi) = (m.lower_limits_rad()[3], m.upper_limits_rad()[3]);
    let s_lo = at(lo, 1.0, &mut d).0;
    let s_hi = at(hi, 1.0, &mut d).0;
    eprintln!("shoulder σmin at the joint-4 limits: {s_lo:.3} (lower), {s_hi:.3} (upper)");
    assert!(s_lo > 0.05 && s_hi > 0.05);
    let (_, p0) = at(0.5, 0.0, &mut d);
    let (_, p1) = at(0.5, 1.0, &mut d);
    eprintln!("position-subproblem σmin: {p0:.2e} m/rad at θ6 = 0, {p1:.3} at θ6 = 1");
    assert!(p0 < 1e-9 && p1 > 0.03);
}

#[test]
fn joints_from_arm_recovers_theta_from_fk_segments() {
    use freexo_core::ik::{ArmPose as Arm, joints_from_arm};
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut worst = 0.0_f64;
    for _ in 0..2000 {
        let theta = random_in_limits(&m, &mut rng);
        forward_kinematics(&m, &mut d, &theta);
        let arm = Arm {
            girdle_rad: [theta[0], theta[1]],
            upper_arm_dir: d.upper_arm_dir(),
            elbow_axis: d
                .joint_frame(6)
                .unwrap()
                .rotation
                .matrix()
                .column(2)
                .into_owned(),
            forearm_dir: (d.wrist_centre_m() - d.elbow_centre_m()).normalize(),
            wrist_rotation: Some(d.wrist().rotation),
        };
        let q_ref = theta + Joints::repeat(0.05);
        let q = joints_from_arm(&m, &mut d, &arm, &q_ref).unwrap();
        worst = worst.max((q - theta).amax());
    }
    eprintln!("joints_from_arm: worst |q − θ|∞ = {worst:.1e} rad over 2000 configs");
    assert!(worst < 1e-8, "{worst}");
    let bad = Arm {
        girdle_rad: [0.0, 0.0],
        upper_arm_dir: -Vector3::y(),
        elbow_axis: -Vector3::y(),
        forearm_dir: -Vector3::y(),
        wrist_rotation: None,
    };
    assert!(joints_from_arm(&m, &mut d, &bad, &Joints::zeros()).is_err());
    let nan = Arm {
        upper_arm_dir: Vector3::new(f64::NAN, 0.0, 0.0),
        ..bad
    };
    assert!(joints_from_arm(&m, &mut d, &nan, &Joints::zeros()).is_err());
}

/// On an inconsistent task (girdle targets off the pose's θ1, θ2 by a predictor-like error of
/// 0.02 rad) orientation and girdle are met exactly and the position ends in least squares
/// (`PositionStalled`) within a few iterations.
#[test]
fn inconsistent_girdle_target_ends_position_stalled_quickly() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let c = ctppg();
    let mut iters = Vec::new();
    let mut ok = 0;
    let n = 2000;
    for _ in 0..n {
        let mut theta = random_in_limits(&m, &mut rng);
        theta[5] = theta[5].max(0.3);
        theta[0] = theta[0].clamp(-0.3, 0.6);
        theta[1] = theta[1].clamp(-0.5, 0.4);
        let target = fk_pose(&m, &mut d, &theta);
        let g = [theta[0] + 0.02, theta[1] - 0.02];
        let s = c.solve(&m, &mut d, &target, g, &theta).unwrap();
        iters.push(s.iterations);
        if s.termination == Termination::PositionStalled
            && s.orientation_error_rad <= 1e-9
            && s.girdle_error_rad[0].abs() < 1e-12
            && s.position_error_m < 0.02
        {
            ok += 1;
        }
    }
    iters.sort_unstable();
    eprintln!(
        "inconsistent girdle target (0.02 rad): {ok}/{n} PositionStalled, iterations median {} p99 {} max {}",
        percentile(&iters, 0.5),
        percentile(&iters, 0.99),
        iters[n - 1]
    );
    assert!(ok as f64 >= 0.99 * n as f64, "{ok}");
    assert!(percentile(&iters, 0.5) <= 10);
}
