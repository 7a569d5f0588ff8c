//! The shipped controller on the synthetic ADL trajectory the FMU tests use (10 s at 1 ms, open
//! loop: each tick warm-started from its own last solution) does not chatter: no two
//! consecutive ticks command a joint faster than its velocity limit (core/models/free.toml),
//! and at most 0.1 % of the ticks do at all, after the start-up from the home pose.
//!
//! Before the girdle target's extension outside the training data (core/src/controller.rs,
//! module docs, `freexo_core::controller::RhythmExtension`) the controller chattered wherever
//! the hanging arm crossed the azimuth branch cut (−3π/4 ≡ 5π/4): 16 795 joint-ticks over the
//! limit, up to 17 rad/s against 3 rad/s, in 0–3 s and 5–9 s, φaz flipping between −2.36 and
//! 3.93 rad. With it: one tick (6662) over the limit, 4.1 rad/s on joint 3, where the CTPPG-IK
//! takes one more iteration (5 instead of 4) in the position least squares of an unreachable
//! target (2 cm residual: the model's girdle targets are not the trajectory's rhythm), with
//! smooth girdle targets on both sides. Run with `--nocapture` to see the per-second figures.
use freexo_core::controller::TickInput;
use freexo_fmu::engine;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

const TICK_S: f64 = 1e-3;
/// Ticks given to the start-up: the first solve starts at the home pose, away from the
/// trajectory's first wrist target, and converges over a few ticks.
const START_UP_TICKS: usize = 100;

#[test]
fn no_joint_moves_faster_than_its_velocity_limit_along_the_adl_trajectory() {
    let rows = engine::adl_trajectory_rows(10.0);
    let mut c = engine::default_controller().expect("the default resources load");
    let limits: Vec<f64> = c.model().velocity_limits_rad_s().iter().copied().collect();
    let mut last = c.theta_rad();
    let mut worst = vec![(0.0f64, 0usize, f64::INFINITY, f64::NEG_INFINITY); 10];
    let mut over = Vec::new();
    for (k, r) in rows.iter().enumerate() {
        let target = Isometry3::from_parts(
            Translation3::new(r[0], r[1], r[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[4], r[5], r[6])),
        );
        let out = c
            .tick(&TickInput {
                target,
                warm_start_rad: None,
                humerus_rad: None,
            })
            .unwrap_or_else(|e| panic!("tick {k}: {e}"));
        let q = out.solution.q;
        let w = &mut worst[(k / 1000).min(9)];
        w.2 = w.2.min(out.humerus_rad[1]);
        w.3 = w.3.max(out.humerus_rad[1]);
        if k >= START_UP_TICKS {
            for (i, limit) in limits.iter().enumerate() {
                let speed = (q[i] - last[i]).abs() / TICK_S;
                if speed > w.0 {
                    *w = (speed, i + 1, w.2, w.3);
                }
                if speed > *limit {
                    over.push((k, i + 1, speed));
                }
            }
        }
        last = q;
    }
    for (s, w) in worst.iter().enumerate() {
        println!(
            "{s}-{} s: fastest joint {} at {:.3} rad/s, phi_az in [{:.2}, {:.2}] rad",
            s + 1,
            w.1,
            w.0,
            w.2,
            w.3
        );
    }
    let ticks: Vec<usize> = {
        let mut t: Vec<usize> = over.iter().map(|o| o.0).collect();
        t.dedup();
        t
    };
    println!(
        "{} joint-ticks over the velocity limit: {:?}",
        over.len(),
        over
    );
    assert!(
        ticks.windows(2).all(|w| w[1] > w[0] + 1),
        "consecutive ticks over the velocity limit (chatter): {:?}",
        &over[..over.len().min(8)]
    );
    assert!(
        ticks.len() * 1000 <= rows.len() - START_UP_TICKS,
        "{} of {} ticks over the velocity limit, first: {:?}",
        ticks.len(),
        rows.len() - START_UP_TICKS,
        &over[..over.len().min(8)]
    );
}
