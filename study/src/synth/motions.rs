//! The paper's four ADL motions (§4.1: reaching to the mouth, cleaning the table, touching
//! the head, arm cycling) and the girdle calibration trial, as smooth joint-space trajectories
//! of one repetition (phase s ∈ [0, 1)).

use std::f64::consts::{PI, TAU};

/// A synthetic motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Reaching to the mouth (drinking/eating).
    ReachToMouth,
    /// Cleaning the table (circular wiping in front of the body).
    CleanTable,
    /// Touching the head.
    TouchHead,
    /// Arm cycling (large circles, the widest range of motion).
    ArmCycling,
    /// Girdle calibration: shoulder shrugs and girdle circumduction with the arm relaxed.
    Calibration,
}

impl Motion {
    /// The four ADL motions in the paper's order.
    pub const ADL: [Motion; 4] = [
        Motion::ReachToMouth,
        Motion::CleanTable,
        Motion::TouchHead,
        Motion::ArmCycling,
    ];

    /// snake_case name used in trial names and Parquet columns.
    pub fn as_str(self) -> &'static str {
        match self {
            Motion::ReachToMouth => "reach_to_mouth",
            Motion::CleanTable => "clean_table",
            Motion::TouchHead => "touch_head",
            Motion::ArmCycling => "arm_cycling",
            Motion::Calibration => "calibration",
        }
    }

    /// Parses [`Motion::as_str`] names.
    pub fn from_name(s: &str) -> Option<Motion> {
        [Motion::Calibration]
            .into_iter()
            .chain(Motion::ADL)
            .find(|m| m.as_str() == s)
    }
}

/// Arm configuration of the synthetic subject at one instant (radians).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmPose {
    /// Humerus polar angle φpo.
    pub phi_po_rad: f64,
    /// Humerus azimuth φaz.
    pub phi_az_rad: f64,
    /// Humeral axial rotation beyond the "elbow axis stays lateral" neutral (+ internal).
    pub humeral_rotation_rad: f64,
    /// Elbow flexion (0 = extended).
    pub elbow_flexion_rad: f64,
    /// Forearm pronation (0 = supinated, palm forward with the arm hanging).
    pub pronation_rad: f64,
    /// Girdle elevation φed (set by the rhythm, or directly in the calibration trial).
    pub phi_ed_rad: f64,
    /// Girdle protraction φpr.
    pub phi_pr_rad: f64,
}

/// Per-repetition variability (scales of amplitude and offsets), drawn once per repetition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepVariation {
    /// Amplitude scale (≈1).
    pub amplitude: f64,
    /// Offset added to φaz, rad.
    pub az_offset_rad: f64,
    /// Offset added to φpo, rad.
    pub po_offset_rad: f64,
}

impl Default for RepVariation {
    fn default() -> Self {
        Self {
            amplitude: 1.0,
            az_offset_rad: 0.0,
            po_offset_rad: 0.0,
        }
    }
}

/// Smooth out-and-back profile: 0 at s = 0 and s = 1, 1 at s = 0.5 (raised cosine).
fn bump(s: f64) -> f64 {
    0.5 - 0.5 * (TAU * s).cos()
}

/// The humerus/elbow/forearm pose of `motion` at phase `s` ∈ [0, 1) of one repetition.
/// For [`Motion::Calibration`] the girdle angles are set here too (the rhythm is not used).
pub fn pose_at(motion: Motion, s: f64, v: &RepVariation) -> ArmPose {
    let a = v.amplitude;
    let b = bump(s);
    let mut p = match motion {
        Motion::ReachToMouth => ArmPose {
            phi_po_rad: 0.25 + 0.55 * a * b,
            phi_az_rad: 0.55 + 0.75 * b,
            humeral_rotation_rad: 0.1 + 0.35 * b,
            elbow_flexion_rad: 0.35 + 1.95 * a * b,
            pronation_rad: 0.9 + 0.5 * b,
            ..Default::default()
        },
        Motion::CleanTable => {
            // circular wiping: the hand goes round an ellipse on the table
            let th = TAU * s;
            ArmPose {
                phi_po_rad: 0.75 + 0.22 * a * th.sin(),
                phi_az_rad: 1.15 + 0.45 * a * th.cos(),
                humeral_rotation_rad: 0.3 + 0.1 * th.cos(),
                elbow_flexion_rad: 1.25 - 0.35 * a * th.sin(),
                pronation_rad: 1.5 + 0.15 * th.cos(),
                ..Default::default()
            }
        }
        Motion::TouchHead => ArmPose {
            phi_po_rad: 0.3 + 1.35 * a * b,
            phi_az_rad: 0.5 + 0.35 * b,
            humeral_rotation_rad: 0.1 - 0.6 * b,
            elbow_flexion_rad: 0.3 + 1.9 * a * b,
            pronation_rad: 1.0 + 0.3 * b,
            ..Default::default()
        },
        Motion::ArmCycling => {
            let th = TAU * s;
            ArmPose {
                phi_po_rad: 1.05 + 0.55 * a * th.sin(),
                phi_az_rad: 1.05 + 0.6 * a * th.cos(),
                humeral_rotation_rad: 0.2 + 0.2 * th.sin(),
                elbow_flexion_rad: 0.9 - 0.5 * a * th.cos(),
                pronation_rad: 1.3,
                ..Default::default()
            }
        }
        Motion::Calibration => {
            // first half: shrugs (elevation/depression); second half: circumduction on a
            // spiral so the GH samples fill a patch of the girdle sphere, not a ring
            let (ed, pr) = if s < 0.5 {
                let t = s / 0.5;
                (
                    0.05 + 0.25 * (TAU * 2.0 * t).sin(),
                    -0.08 + 0.03 * (TAU * t).sin(),
                )
            } else {
                let t = (s - 0.5) / 0.5;
                let rad = 0.25 + 0.75 * t;
                let th = TAU * 3.0 * t;
                (0.05 + 0.3 * rad * th.sin(), -0.08 + 0.35 * rad * th.cos())
            };
            ArmPose {
                phi_po_rad: 0.15 + 0.05 * (PI * s).sin(),
                phi_az_rad: 0.4,
                humeral_rotation_rad: 0.0,
                elbow_flexion_rad: 0.3,
                pronation_rad: 0.8,
                phi_ed_rad: ed,
                phi_pr_rad: pr,
            }
        }
    };
    p.phi_po_rad += v.po_offset_rad;
    p.phi_az_rad += v.az_offset_rad;
    p
}
