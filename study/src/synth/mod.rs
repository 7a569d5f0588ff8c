//! The synthetic ADL generator behind `freexo synth`: a right-arm subject performing the
//! paper's four motions (§4.1) ten times each, in two sessions (train / test), each session
//! with a short girdle calibration trial (shrugs + circumduction) for the `Oc` fit.
//!
//! Deterministic by seed (ChaCha8). Each trial is a [`Recording`] (ISB markers in a Z-up lab,
//! metres) plus its exact ground truth ([`Truth`]). The subject stands rotated and offset in
//! the lab with slight trunk sway (a rigid motion of the whole body, so thorax-frame
//! quantities are unchanged by it); marker noise and gaps are configurable and can be off.
//!
//! Skeleton and marker placement: [`subject`]; motions: [`motions`]; the girdle rhythm
//! (after de Groot & Brand 2001): [`rhythm`].

pub mod motions;
pub mod rhythm;
pub mod subject;

use freexo_io::recording::{Recording, SourceFormat};
use motions::{Motion, RepVariation, pose_at};
use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
pub use subject::{MARKERS, Subject};

/// Generator settings. Lengths in metres, angles in radians, times in seconds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SynthConfig {
    /// RNG seed; the same seed gives byte-identical output.
    pub seed: u64,
    /// Marker rate, Hz (the paper's Nokov system: 60 Hz).
    pub rate_hz: f64,
    /// Repetitions per ADL motion trial (paper: 10).
    pub repetitions: u32,
    /// Mean duration of one repetition, s (10 × 3 s × 4 motions ≈ 2 min per session).
    pub repetition_s: f64,
    /// Calibration trial duration, s (0 = no calibration trial).
    pub calibration_s: f64,
    /// Session names; the first trains, the others test.
    pub sessions: Vec<String>,
    /// Gaussian marker noise σ per coordinate, metres (0 = noise-free).
    pub noise_m: f64,
    /// Mean number of gaps per minute of recording (0 = none).
    pub gaps_per_min: f64,
    /// Gap length range, frames (inclusive).
    pub gap_frames: (u32, u32),
    /// Subject heading in the lab (rotation about the lab's vertical Z), rad.
    pub heading_rad: f64,
    /// IJ position in the lab at rest, metres.
    pub offset_m: [f64; 3],
    /// Trunk sway: rotation amplitude about each thorax axis, rad.
    pub sway_rad: f64,
    /// Trunk sway: translation amplitude per axis, metres.
    pub sway_m: f64,
    /// The subject's skeleton.
    pub subject: Subject,
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            rate_hz: 60.0,
            repetitions: 10,
            repetition_s: 3.0,
            calibration_s: 20.0,
            sessions: vec!["session1".into(), "session2".into()],
            noise_m: 0.0005,
            gaps_per_min: 2.0,
            gap_frames: (3, 20),
            heading_rad: 0.6,
            offset_m: [1.5, -0.8, 1.4],
            sway_rad: 0.02,
            sway_m: 0.005,
            subject: Subject::default(),
        }
    }
}

impl SynthConfig {
    /// The same data without marker noise and gaps (placement and sway kept).
    pub fn noise_free(mut self) -> Self {
        self.noise_m = 0.0;
        self.gaps_per_min = 0.0;
        self
    }
}

/// Exact per-frame ground truth of one trial. Angles in radians, points in the thorax frame
/// (metres), one entry per frame.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Truth {
    /// Source frame numbers (first = 1).
    pub frame: Vec<u32>,
    /// Time from the first frame, s.
    pub time_s: Vec<f64>,
    /// Repetition index (0-based).
    pub repetition: Vec<u32>,
    /// Humerus polar angle φpo.
    pub phi_po: Vec<f64>,
    /// Humerus azimuth φaz (branch (−3π/4, 5π/4]).
    pub phi_az: Vec<f64>,
    /// Girdle elevation φed.
    pub phi_ed: Vec<f64>,
    /// Girdle protraction φpr.
    pub phi_pr: Vec<f64>,
    /// Humeral axial rotation ψ of the generator (see [`subject`]).
    pub humeral_rotation: Vec<f64>,
    /// Elbow flexion.
    pub elbow_flexion: Vec<f64>,
    /// Forearm pronation.
    pub pronation: Vec<f64>,
    /// GH centre, thorax frame, m.
    pub gh_m: Vec<[f64; 3]>,
    /// Elbow centre, thorax frame, m.
    pub e_m: Vec<[f64; 3]>,
    /// Wrist centre, thorax frame, m.
    pub w_m: Vec<[f64; 3]>,
    /// Forearm frame at W as a unit quaternion (w, x, y, z), thorax frame.
    pub forearm_q: Vec<[f64; 4]>,
}

/// One generated trial.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTrial {
    /// Session name.
    pub session: String,
    /// The motion.
    pub motion: Motion,
    /// The markers.
    pub recording: Recording,
    /// The exact ground truth.
    pub truth: Truth,
}

/// Generates every trial of every session: per session the calibration trial (when
/// `calibration_s` > 0) then the four ADL motions.
pub fn generate(cfg: &SynthConfig) -> Vec<SynthTrial> {
    let mut out = Vec::new();
    for (si, session) in cfg.sessions.iter().enumerate() {
        let motions: Vec<Motion> = (cfg.calibration_s > 0.0)
            .then_some(Motion::Calibration)
            .into_iter()
            .chain(Motion::ADL)
            .collect();
        for (mi, motion) in motions.into_iter().enumerate() {
            let seed = cfg
                .seed
                .wrapping_mul(1_000_003)
                .wrapping_add((si as u64) * 101 + mi as u64);
            out.push(generate_trial(cfg, si, session, motion, seed));
        }
    }
    out
}

/// Smooth random signal: a sum of two sinusoids with random phases, amplitude ≈ `amp`.
struct Wobble {
    phases: [f64; 2],
    periods_s: [f64; 2],
    amp: f64,
}

impl Wobble {
    fn new(rng: &mut ChaCha8Rng, amp: f64, base_period_s: f64) -> Self {
        Self {
            phases: [rng.random::<f64>() * TAU, rng.random::<f64>() * TAU],
            periods_s: [
                base_period_s * (0.8 + 0.4 * rng.random::<f64>()),
                base_period_s * 2.3 * (0.8 + 0.4 * rng.random::<f64>()),
            ],
            amp,
        }
    }
    fn at(&self, t: f64) -> f64 {
        self.amp
            * (0.7 * (TAU * t / self.periods_s[0] + self.phases[0]).sin()
                + 0.3 * (TAU * t / self.periods_s[1] + self.phases[1]).sin())
    }
}

fn generate_trial(
    cfg: &SynthConfig,
    session_index: usize,
    session: &str,
    motion: Motion,
    seed: u64,
) -> SynthTrial {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let subj = &cfg.subject;
    // Repetition variability, smooth in time so repetitions join continuously.
    let amp = Wobble::new(&mut rng, 0.08, 7.0);
    let daz = Wobble::new(&mut rng, 0.06, 11.0);
    let dpo = Wobble::new(&mut rng, 0.04, 9.0);
    // Phase time-warp: phase(t) = t/d + ε sin(ωt + φ0), monotonic because εω < 1/d.
    let d = cfg.repetition_s;
    let warp_eps = 0.12;
    let warp_omega = TAU / (3.1 * d);
    let warp_phase = rng.random::<f64>() * TAU;
    let sway: Vec<Wobble> = (0..6)
        .map(|k| {
            let a = if k < 3 { cfg.sway_rad } else { cfg.sway_m };
            Wobble::new(&mut rng, a, 5.0 + k as f64)
        })
        .collect();
    // Placement: per session a slightly different spot in the lab.
    let heading = cfg.heading_rad + 0.15 * session_index as f64;
    let (sh, ch) = heading.sin_cos();
    // thorax axes in lab (Z up): X_t = (cos h, sin h, 0), Y_t = (0, 0, 1), Z_t = X_t × Y_t
    let base = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
        Vector3::new(ch, sh, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(sh, -ch, 0.0),
    ]));
    let offset = Vector3::from(cfg.offset_m) + Vector3::new(0.1, 0.05, 0.0) * session_index as f64;

    let reps = if motion == Motion::Calibration {
        1
    } else {
        cfg.repetitions
    };
    let total_s = if motion == Motion::Calibration {
        cfg.calibration_s
    } else {
        reps as f64 * d
    };
    let mut truth = Truth::default();
    let mut positions = Vec::new();
    let mut f = 0usize;
    loop {
        let t = f as f64 / cfg.rate_hz;
        let phase = if motion == Motion::Calibration {
            t / total_s
        } else {
            t / d + warp_eps * ((warp_omega * t + warp_phase).sin() - warp_phase.sin())
        };
        if phase >= reps as f64 {
            break;
        }
        let rep = phase.floor();
        let s = phase - rep;
        let var = if motion == Motion::Calibration {
            RepVariation::default()
        } else {
            RepVariation {
                amplitude: 1.0 + amp.at(t),
                az_offset_rad: daz.at(t),
                po_offset_rad: dpo.at(t),
            }
        };
        let mut pose = pose_at(motion, s, &var);
        if motion != Motion::Calibration {
            let (ed, pr) = rhythm::girdle_rhythm(
                pose.phi_po_rad,
                pose.phi_az_rad,
                pose.elbow_flexion_rad,
                motion,
            );
            pose.phi_ed_rad = ed;
            pose.phi_pr_rad = pr;
        }
        let g = subj.geometry(&pose);
        let markers = subj.markers_thorax(&g);
        // body pose in the lab at t: base heading, offset and sway
        let sway_rot = Rotation3::new(Vector3::new(sway[0].at(t), sway[1].at(t), sway[2].at(t)));
        let sway_tr = Vector3::new(sway[3].at(t), sway[4].at(t), sway[5].at(t));
        let rot = base * sway_rot;
        for m in markers {
            positions.push((offset + sway_tr + rot * m).into());
        }
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&g.r_forearm);
        truth.frame.push(f as u32 + 1);
        truth.time_s.push(t);
        truth.repetition.push(rep as u32);
        truth.phi_po.push(pose.phi_po_rad);
        truth
            .phi_az
            .push(freexo_core::human::wrap_azimuth(pose.phi_az_rad));
        truth.phi_ed.push(pose.phi_ed_rad);
        truth.phi_pr.push(pose.phi_pr_rad);
        truth.humeral_rotation.push(pose.humeral_rotation_rad);
        truth.elbow_flexion.push(pose.elbow_flexion_rad);
        truth.pronation.push(pose.pronation_rad);
        truth.gh_m.push(g.gh.into());
        truth.e_m.push(g.e.into());
        truth.w_m.push(g.w.into());
        truth.forearm_q.push([q.w, q.i, q.j, q.k]);
        f += 1;
    }
    let n_frames = f;
    let n_markers = MARKERS.len();
    // noise and gaps
    if cfg.noise_m > 0.0 {
        let normal = Normal::new(0.0, cfg.noise_m).expect("noise σ is finite and ≥ 0");
        for p in positions.iter_mut() {
            let p: &mut [f64; 3] = p;
            for c in p.iter_mut() {
                *c += normal.sample(&mut rng);
            }
        }
    }
    if cfg.gaps_per_min > 0.0 && n_frames > 0 {
        let expected = cfg.gaps_per_min * n_frames as f64 / cfg.rate_hz / 60.0;
        let n_gaps =
            expected.floor() as usize + usize::from(rng.random::<f64>() < expected.fract());
        let gap_markers: Vec<usize> = (4..n_markers).filter(|&m| MARKERS[m] != "GH").collect();
        for _ in 0..n_gaps {
            let m = gap_markers[rng.random_range(0..gap_markers.len())];
            let len = rng.random_range(cfg.gap_frames.0..=cfg.gap_frames.1.max(cfg.gap_frames.0))
                as usize;
            let start = rng.random_range(0..n_frames);
            for fr in start..(start + len).min(n_frames) {
                positions[fr * n_markers + m] = [f64::NAN; 3];
            }
        }
    }
    let trial = format!("{session}_{}", motion.as_str());
    let mut extra = BTreeMap::new();
    extra.insert("session".into(), session.to_string());
    extra.insert("motion".into(), motion.as_str().to_string());
    extra.insert("seed".into(), cfg.seed.to_string());
    extra.insert(
        "generator".into(),
        format!("freexo synth {}", env!("CARGO_PKG_VERSION")),
    );
    let recording = Recording {
        format: SourceFormat::Synthetic,
        rate_hz: cfg.rate_hz,
        first_frame: 1,
        original_units: "m".into(),
        subject: Some(subj.name.clone()),
        trial: Some(trial),
        labels: MARKERS.iter().map(|s| s.to_string()).collect(),
        n_frames,
        positions_m: positions,
        residuals: None,
        analog: None,
        rigid_bodies: None,
        events: vec![],
        warnings: vec![],
        extra,
    };
    SynthTrial {
        session: session.to_string(),
        motion,
        recording,
        truth,
    }
}
