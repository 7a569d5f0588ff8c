//! Unit tests of the plant: dynamics consistency, servo behaviour, limits, sensors, state.
use super::*;

fn model() -> KinematicModel {
    KinematicModel::free_default()
}

/// A mid-range pose: girdle slightly elevated, arm away from the body, elbow flexed.
fn pose() -> Joints {
    Joints::from([0.15, 0.05, 0.4, 0.6, 0.3, 1.0, 0.2])
}

fn plant(config: PlantConfig) -> Plant {
    Plant::new(model(), config).expect("valid plant")
}

fn run(p: &mut Plant, cmd: &Joints, steps: usize) -> Vec<PlantOutput> {
    (0..steps)
        .map(|_| {
            p.step(cmd, 1e-3).expect("step");
            p.output()
        })
        .collect()
}

#[test]
fn anthropometry_follows_de_leva_fractions() {
    let m = model();
    let arm = ArmInertia::de_leva_male(&m, 1.741, 73.0);
    assert!((arm.total_mass_kg() - 73.0 * (0.0271 + 0.0162 + 0.0061)).abs() < 1e-12);
    assert!((arm.upper_arm.com_m - 0.5772 * 0.30).abs() < 1e-12);
    assert!((arm.hand.length_m - 0.0862).abs() < 1e-12);
    // Axisymmetric transverse radius: mean square of the sagittal and transverse radii.
    let r2 = 0.5 * (0.285f64.powi(2) + 0.269f64.powi(2));
    let expected = 73.0 * 0.0271 * r2 * 0.09;
    assert!((arm.upper_arm.transverse_kg_m2 - expected).abs() < 1e-12);
    // Inertias scale with mass; the hand with height.
    let heavy = ArmInertia::de_leva_male(&m, 1.741, 146.0);
    assert!(
        (heavy.forearm.longitudinal_kg_m2 / arm.forearm.longitudinal_kg_m2 - 2.0).abs() < 1e-12
    );
    let tall = ArmInertia::de_leva_male(&m, 2.0 * 1.741, 73.0);
    assert!((tall.hand.length_m - 2.0 * 0.0862).abs() < 1e-12);
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut d = ArmDynamics::new(model(), ArmInertia::de_leva_male(&model(), 1.77, 73.0));
    for q in [
        pose(),
        home_of(&model()),
        Joints::from([0.3, -0.2, 1.0, 1.2, -0.8, 2.0, -1.0]),
    ] {
        let m = d.mass_matrix(&q);
        assert_eq!(m, m.transpose());
        let eig = m.symmetric_eigenvalues();
        assert!(eig.min() >= dynamics::ARMATURE_KG_M2 * 0.999, "{eig}");
        // The girdle elevation translates the whole arm on the r_cs lever: M_11 = m_arm r_cs².
        let arm = d.inertia().total_mass_kg();
        let m11 = arm * 0.17 * 0.17 + dynamics::ARMATURE_KG_M2;
        assert!((m[(0, 0)] - m11).abs() < 1e-12, "{} vs {m11}", m[(0, 0)]);
    }
}

#[test]
fn gravity_torque_is_the_gradient_of_potential_energy() {
    let mut d = ArmDynamics::new(model(), ArmInertia::de_leva_male(&model(), 1.77, 73.0));
    let q = pose();
    let g = d.gravity_torque(&q);
    for i in 0..N_JOINTS {
        let h = 1e-6;
        let mut qp = q;
        let mut qm = q;
        qp[i] += h;
        qm[i] -= h;
        let fd = (d.potential_energy_j(&qp) - d.potential_energy_j(&qm)) / (2.0 * h);
        assert!(
            (fd - g[i]).abs() < 1e-6,
            "joint {}: {fd} vs {}",
            i + 1,
            g[i]
        );
    }
    // Hanging arm, girdle level: only the girdle elevation carries a load, the whole arm on
    // the r_cs lever; every CoM hangs below the other joints' axes.
    let g0 = d.gravity_torque(&Joints::zeros());
    let arm = d.inertia().total_mass_kg();
    assert!(
        (g0[0] - arm * dynamics::GRAVITY_M_S2 * 0.17).abs() < 1e-9,
        "{g0}"
    );
    assert!(g0.rows(1, 6).amax() < 1e-12, "{g0}");
}

/// Integrates the unactuated chain (τ = 0, gravity on) for 0.2 s by RK4 at 0.1 ms from
/// [`pose`] with joint speeds up to 1 rad/s; returns the largest |ΔE| (J), the initial kinetic
/// energy (J) and how far the joints moved (rad). `with_bias = false` drops `c(q, q̇)`.
fn free_motion(with_bias: bool) -> (f64, f64, f64) {
    let mut d = ArmDynamics::new(model(), ArmInertia::de_leva_male(&model(), 1.77, 73.0));
    let mut q = pose();
    let mut qd = Joints::from([0.5, -0.4, 1.0, -0.8, 0.7, -1.0, 1.0]);
    let energy = |d: &mut ArmDynamics, q: &Joints, qd: &Joints| {
        d.kinetic_energy_j(q, qd) + d.potential_energy_j(q)
    };
    let acc = |d: &mut ArmDynamics, q: &Joints, qd: &Joints| {
        let t = d.terms(q, qd);
        let bias = if with_bias {
            t.bias_n_m
        } else {
            Joints::zeros()
        };
        t.mass.cholesky().unwrap().solve(&(-bias - t.gravity_n_m))
    };
    let t0 = d.kinetic_energy_j(&q, &qd);
    let e0 = energy(&mut d, &q, &qd);
    let h = 1e-4;
    let mut drift: f64 = 0.0;
    for _ in 0..2000 {
        let a1 = acc(&mut d, &q, &qd);
        let (q2, v2) = (q + qd * (h / 2.0), qd + a1 * (h / 2.0));
        let a2 = acc(&mut d, &q2, &v2);
        let (q3, v3) = (q + v2 * (h / 2.0), qd + a2 * (h / 2.0));
        let a3 = acc(&mut d, &q3, &v3);
        let (q4, v4) = (q + v3 * h, qd + a3 * h);
        let a4 = acc(&mut d, &q4, &v4);
        q += (qd + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        qd += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        drift = drift.max((energy(&mut d, &q, &qd) - e0).abs());
    }
    (drift, t0, (q - pose()).amax())
}

/// The unactuated chain conserves T + V: checks M, c (Kane, velocity products by central
/// differences) and G against each other.
#[test]
fn unactuated_chain_conserves_energy() {
    let (drift, t0, moved) = free_motion(true);
    assert!(moved > 0.1, "the chain must move: {moved} rad");
    assert!(drift < 1e-6 * t0, "energy drift {drift} J of T0 = {t0} J");
    // Without the Coriolis/centrifugal terms the energy drifts (the test can fail).
    let (drift_no_bias, _, _) = free_motion(false);
    assert!(
        drift_no_bias > 100.0 * drift.max(1e-9 * t0),
        "{drift_no_bias} J vs {drift} J"
    );
}

#[test]
fn gravity_compensation_holds_a_pose() {
    let mut p = plant(PlantConfig::default());
    p.reset(&pose());
    let g = p.dynamics().gravity_torque(&pose());
    assert!(g.amax() > 1.0, "the pose must load the joints: {g}");
    let out = run(&mut p, &pose(), 2000);
    assert_eq!(p.theta_rad(), pose(), "held exactly");
    let last = out.last().unwrap();
    assert_eq!(last.velocity_rad_s, Joints::zeros());
    assert!((last.torque_n_m - g).amax() < 1e-12);
}

#[test]
fn released_motion_is_damped_and_settles() {
    let mut p = plant(PlantConfig::default());
    p.reset(&pose());
    let mut s = p.state();
    s.velocity_rad_s = [1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 2.5];
    p.set_state(s).unwrap();
    let out = run(&mut p, &pose(), 1000);
    let err = (p.theta_rad() - pose()).amax();
    let last = out.last().unwrap();
    assert!(err < 1e-6, "settled to the command: {err} rad");
    assert!(last.velocity_rad_s.amax() < 1e-4);
    // Damped: the speed decays (no growth between the first and the last 100 ms).
    let early = out[..100]
        .iter()
        .map(|o| o.velocity_rad_s.amax())
        .fold(0.0, f64::max);
    let late = out[900..]
        .iter()
        .map(|o| o.velocity_rad_s.amax())
        .fold(0.0, f64::max);
    assert!(late < 1e-3 * early, "{early} → {late}");
}

/// 10–90 % rise time of the second-order step response, s (by scanning the closed form).
fn second_order_rise_time_s(wn: f64, zeta: f64) -> f64 {
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let y = |t: f64| {
        1.0 - (-zeta * wn * t).exp()
            * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
    };
    let dt = 1e-6;
    let t10 = (0..).map(|k| k as f64 * dt).find(|&t| y(t) >= 0.1).unwrap();
    let t90 = (0..).map(|k| k as f64 * dt).find(|&t| y(t) >= 0.9).unwrap();
    t90 - t10
}

#[test]
fn step_response_rise_time_matches_bandwidth() {
    for (bw, joint) in [
        (5.0, 5),
        (10.0, 0),
        (10.0, 1),
        (10.0, 2),
        (10.0, 3),
        (10.0, 4),
        (10.0, 5),
        (10.0, 6),
        (20.0, 5),
    ] {
        let config = PlantConfig {
            bandwidth_hz: bw,
            ..PlantConfig::default()
        };
        let wn = config.natural_frequency_rad_s();
        let mut p = plant(config);
        p.reset(&pose());
        let step = 0.02;
        let mut cmd = pose();
        cmd[joint] += step;
        let out = run(&mut p, &cmd, 1000);
        let frac = |o: &PlantOutput| (o.measured_theta_rad[joint] - pose()[joint]) / step;
        let t10 = out.iter().position(|o| frac(o) >= 0.1).unwrap() as f64 * 1e-3;
        let t90 = out.iter().position(|o| frac(o) >= 0.9).unwrap() as f64 * 1e-3;
        let expected = second_order_rise_time_s(wn, 0.7);
        let rise = t90 - t10;
        // 1 ms sampling of the outputs (and the Coriolis terms, not compensated).
        assert!(
            (rise - expected).abs() < 0.05 * expected + 1e-3,
            "bw {bw} Hz joint {}: rise {rise} s, second order {expected} s",
            joint + 1
        );
        assert!((frac(out.last().unwrap()) - 1.0).abs() < 1e-6);
    }
    // β(1/√2) = 1: ωn = 2π f at the Butterworth damping.
    let c = PlantConfig {
        damping_ratio: std::f64::consts::FRAC_1_SQRT_2,
        ..PlantConfig::default()
    };
    assert!((c.natural_frequency_rad_s() - 2.0 * std::f64::consts::PI * 10.0).abs() < 1e-9);
}

#[test]
fn torque_limit_is_respected_and_slows_the_motion() {
    let mut cmd = pose();
    cmd[5] += 1.0;
    // No velocity limit, so that the servo's torque decides how fast the elbow gets there; a
    // torque limit above every gravity load on the way (the arm does not sag), below what the
    // unlimited servo uses to accelerate.
    let unlimited = PlantConfig {
        velocity_limit_scale: f64::INFINITY,
        torque_limit_n_m: f64::INFINITY,
        ..PlantConfig::default()
    };
    let mut free = plant(unlimited.clone());
    let gravity_max = (0..=10)
        .map(|k| {
            let q = pose() + (cmd - pose()) * (k as f64 / 10.0);
            free.dynamics().gravity_torque(&q).amax()
        })
        .fold(0.0, f64::max);
    let limit = 1.2 * gravity_max + 0.5;
    free.reset(&pose());
    let out_free = run(&mut free, &cmd, 1500);
    let free_peak = out_free
        .iter()
        .map(|o| o.torque_n_m.amax())
        .fold(0.0, f64::max);
    assert!(
        free_peak > 1.5 * limit,
        "the limit must bind: {free_peak} vs {limit} N·m"
    );
    let mut p = plant(PlantConfig {
        torque_limit_n_m: limit,
        ..unlimited
    });
    p.reset(&pose());
    let out = run(&mut p, &cmd, 1500);
    let peak = out.iter().map(|o| o.torque_n_m.amax()).fold(0.0, f64::max);
    assert!(peak <= limit, "peak |τ| {peak} N·m > limit {limit}");
    assert!(peak == limit, "the limit must be active");
    let arrival = |out: &[PlantOutput]| {
        out.iter()
            .position(|o| (o.measured_theta_rad[5] - cmd[5]).abs() < 0.01)
            .expect("arrives within 1.5 s")
    };
    let (slow, fast) = (arrival(&out), arrival(&out_free));
    assert!(slow as f64 > 2.0 * fast as f64, "{slow} ms vs {fast} ms");
    assert!(
        out.iter()
            .all(|o| o.measured_theta_rad.iter().all(|v| v.is_finite()))
    );
}

#[test]
fn velocity_limit_is_respected() {
    let config = PlantConfig {
        velocity_limit_scale: 0.5,
        ..PlantConfig::default()
    };
    let v_max = model().velocity_limits_rad_s()[5] * 0.5;
    let mut p = plant(config);
    p.reset(&pose());
    let mut cmd = pose();
    cmd[5] += 1.2;
    let out = run(&mut p, &cmd, 1500);
    let peak = out
        .iter()
        .map(|o| o.velocity_rad_s[5].abs())
        .fold(0.0, f64::max);
    assert!(
        peak < 1.02 * v_max && peak > 0.95 * v_max,
        "peak {peak} rad/s, limit {v_max}"
    );
    assert!((p.theta_rad()[5] - cmd[5]).abs() < 1e-6, "it still arrives");
}

#[test]
fn end_stops_hold() {
    let m = model();
    let upper = m.upper_limits_rad()[5];
    let lower = m.lower_limits_rad()[3];
    let mut p = plant(PlantConfig::default());
    p.reset(&pose());
    let mut cmd = pose();
    cmd[5] = upper + 0.5;
    cmd[3] = lower - 0.5;
    let out = run(&mut p, &cmd, 1500);
    let th = p.theta_rad();
    assert!(
        th[5] > upper && th[5] < upper + 0.01,
        "elbow {} vs limit {upper}",
        th[5]
    );
    assert!(
        th[3] < lower && th[3] > lower - 0.01,
        "gh_2 {} vs limit {lower}",
        th[3]
    );
    // Nearly at rest the stop carries what the servo pushes beyond gravity: pen = (τ − G) / k.
    let g = p.dynamics().gravity_torque(&th);
    let tau = out.last().unwrap().torque_n_m;
    let k = PlantConfig::default().end_stop_stiffness_n_m_per_rad;
    for (j, limit) in [(5, upper), (3, lower)] {
        let pen = th[j] - limit;
        let expected = (tau[j] - g[j]) / k;
        assert!(
            (pen - expected).abs() < 0.02 * pen.abs(),
            "joint {}: {pen} vs {expected}",
            j + 1
        );
    }
    let max_pen = out
        .iter()
        .map(|o| o.measured_theta_rad[5] - upper)
        .fold(f64::MIN, f64::max);
    assert!(max_pen < 0.01, "overshoot into the stop {max_pen} rad");
    // The stopped joints are at rest (the others settle slowly off their commands, module docs).
    let v = out.last().unwrap().velocity_rad_s;
    assert!(v[5].abs() < 1e-3 && v[3].abs() < 1e-3, "{v}");
}

#[test]
fn ideal_mode_equals_the_command_exactly() {
    let mut p = plant(PlantConfig {
        ideal: true,
        ..PlantConfig::default()
    });
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut prev = p.theta_rad();
    for _ in 0..200 {
        let cmd = Joints::from_fn(|_, _| rng.random_range(-1.0..1.0));
        p.step(&cmd, 1e-3).unwrap();
        let o = p.output();
        assert_eq!(o.measured_theta_rad, cmd);
        assert_eq!(o.velocity_rad_s, (cmd - prev) / 1e-3);
        prev = cmd;
    }
}

#[test]
fn noise_and_quantisation_apply_to_the_measurement_only() {
    let config = PlantConfig {
        noise_std_rad: 1e-3,
        seed: 42,
        ..PlantConfig::default()
    };
    let mut p = plant(config.clone());
    p.reset(&pose());
    let out = run(&mut p, &pose(), 2000);
    assert_eq!(p.theta_rad(), pose(), "noise does not enter the dynamics");
    let errs: Vec<f64> = out
        .iter()
        .flat_map(|o| {
            (o.measured_theta_rad - pose())
                .iter()
                .copied()
                .collect::<Vec<_>>()
        })
        .collect();
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let std = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(
        mean.abs() < 1e-4 && (std / 1e-3 - 1.0).abs() < 0.05,
        "{mean} {std}"
    );
    // Same seed, same stream; another seed, another stream.
    let mut again = plant(config.clone());
    again.reset(&pose());
    assert_eq!(run(&mut again, &pose(), 2000), out);
    let mut other = plant(PlantConfig { seed: 43, ..config });
    other.reset(&pose());
    assert_ne!(run(&mut other, &pose(), 10), out[..10].to_vec());
    // Quantisation: multiples of the resolution, within half of it.
    let q = 2.0 * std::f64::consts::PI / 4096.0;
    let mut enc = plant(PlantConfig {
        quantisation_rad: q,
        ..PlantConfig::default()
    });
    enc.reset(&pose());
    let m = enc.output().measured_theta_rad;
    for i in 0..N_JOINTS {
        let k = m[i] / q;
        assert!((k - k.round()).abs() < 1e-9 && (m[i] - pose()[i]).abs() <= 0.5 * q + 1e-15);
    }
}

#[test]
fn state_round_trip_resumes_bit_exactly() {
    let config = PlantConfig {
        noise_std_rad: 5e-4,
        quantisation_rad: 1e-4,
        seed: 3,
        ..PlantConfig::default()
    };
    let cmds: Vec<Joints> = (0..400)
        .map(|k| {
            let t = k as f64 * 1e-3;
            pose() + Joints::from_fn(|i, _| 0.3 * (3.0 * t + i as f64).sin())
        })
        .collect();
    let mut a = plant(config.clone());
    a.reset(&pose());
    for c in &cmds[..200] {
        a.step(c, 1e-3).unwrap();
    }
    let saved = a.state();
    let json = serde_json::to_string(&saved).unwrap();
    let follow = |p: &mut Plant| -> Vec<PlantOutput> {
        cmds[200..]
            .iter()
            .map(|c| {
                p.step(c, 1e-3).unwrap();
                p.output()
            })
            .collect()
    };
    let tail_a = follow(&mut a);
    let mut b = plant(config);
    b.set_state(serde_json::from_str(&json).unwrap()).unwrap();
    assert_eq!(b.state(), saved);
    assert_eq!(tail_a, follow(&mut b));
    assert_eq!(a.state(), b.state());
}

#[test]
fn invalid_config_and_input_name_the_field_and_value() {
    let with = |edit: fn(&mut PlantConfig)| {
        let mut c = PlantConfig::default();
        edit(&mut c);
        c
    };
    let cases: Vec<(PlantConfig, &str, &str)> = vec![
        (with(|c| c.height_m = 177.0), "height_m", "177"),
        (with(|c| c.mass_kg = f64::NAN), "mass_kg", "NaN"),
        (with(|c| c.bandwidth_hz = 0.0), "bandwidth_hz", "0"),
        (with(|c| c.damping_ratio = -0.5), "damping_ratio", "-0.5"),
        (
            with(|c| c.torque_limit_n_m = -1.0),
            "torque_limit_n_m",
            "-1",
        ),
        (
            with(|c| c.velocity_limit_scale = 0.0),
            "velocity_limit_scale",
            "0",
        ),
        (
            with(|c| c.end_stop_stiffness_n_m_per_rad = f64::INFINITY),
            "end_stop_stiffness_n_m_per_rad",
            "inf",
        ),
        (with(|c| c.substep_s = 0.0), "substep_s", "0"),
        (with(|c| c.noise_std_rad = -1e-3), "noise_std_rad", "-0.001"),
        (
            with(|c| c.quantisation_rad = f64::NAN),
            "quantisation_rad",
            "NaN",
        ),
        // Valid on its own, but too coarse for a 10 Hz servo with 1e4 N·m/rad stops.
        (with(|c| c.substep_s = 5e-3), "substep_s", "0.005"),
    ];
    for (config, field, value) in cases {
        let msg = Plant::new(model(), config).unwrap_err().to_string();
        assert!(msg.contains(field) && msg.contains(value), "{field}: {msg}");
    }
    assert!(PlantConfig::default().validate().is_ok());
    // Unlimited torque and velocity are allowed.
    plant(PlantConfig {
        torque_limit_n_m: f64::INFINITY,
        velocity_limit_scale: f64::INFINITY,
        ..Default::default()
    });

    let mut p = plant(PlantConfig::default());
    let before = p.state();
    let mut cmd = pose();
    cmd[2] = f64::NAN;
    let msg = p.step(&cmd, 1e-3).unwrap_err().to_string();
    assert!(
        msg.contains("theta_cmd_rad[2]") && msg.contains("NaN"),
        "{msg}"
    );
    for dt in [0.0, -1e-3, f64::INFINITY] {
        let msg = p.step(&pose(), dt).unwrap_err().to_string();
        assert!(
            msg.contains("dt_s") && msg.contains(&dt.to_string()),
            "{msg}"
        );
    }
    assert_eq!(p.state(), before, "errors leave the state unchanged");
    let mut s = p.state();
    s.velocity_rad_s[6] = f64::INFINITY;
    let msg = p.set_state(s).unwrap_err().to_string();
    assert!(
        msg.contains("state.velocity_rad_s[6]") && msg.contains("inf"),
        "{msg}"
    );
    assert_eq!(p.state(), before);
}

#[test]
fn uneven_step_lengths_are_split_into_equal_substeps() {
    // 1 ms in 10 sub-steps equals 0.5 ms twice (5 + 5 sub-steps of the same length).
    let mut a = plant(PlantConfig::default());
    let mut b = plant(PlantConfig::default());
    let mut cmd = pose();
    cmd[5] = 1.2;
    a.step(&cmd, 1e-3).unwrap();
    b.step(&cmd, 0.5e-3).unwrap();
    b.step(&cmd, 0.5e-3).unwrap();
    assert!((a.theta_rad() - b.theta_rad()).amax() < 1e-13);
    assert!((a.state().time_s - 1e-3).abs() < 1e-18);
    // A step shorter than the sub-step is one sub-step of its own length.
    a.step(&cmd, 1e-5).unwrap();
    assert!(a.output().velocity_rad_s.iter().all(|v| v.is_finite()));
}
