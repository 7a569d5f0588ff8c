//! Segment masses, centres of mass and inertias of the wearer's arm, from de Leva (1996).
//!
//! Source: P. de Leva (1996), "Adjustments to Zatsiorsky–Seluyanov's segment inertia
//! parameters", *Journal of Biomechanics* 29(9):1223–1230, Table 4, **male** columns (the
//! default kinematic model is an adult male; the values were transcribed for this project and
//! not re-checked against the printed table, so the docs say "after de Leva"):
//!
//! | segment (endpoints) | mass / body mass | CoM from proximal / length | r sagittal | r transverse | r longitudinal |
//! |---|---|---|---|---|---|
//! | upper arm (shoulder JC → elbow JC) | 2.71 % | 57.72 % | 28.5 % | 26.9 % | 15.8 % |
//! | forearm (elbow JC → wrist JC) | 1.62 % | 45.74 % | 27.6 % | 26.5 % | 12.1 % |
//! | hand (wrist JC → 3rd metacarpale) | 0.61 % | 79.00 % | 62.8 % | 51.3 % | 40.1 % |
//!
//! The radii of gyration are fractions of the segment length, about the segment's centre of
//! mass. Mean stature of de Leva's male sample: 1.741 m; hand length 86.2 mm.
//!
//! # Scaling rule
//! * masses: fraction × `mass_kg`;
//! * **lengths of the upper arm and forearm: the kinematic model's** (`upper_arm_m()`,
//!   `forearm_m()`), so the dynamics and the kinematics share one geometry (scale the model
//!   with `KinematicModel::with_subject` for another subject);
//! * the hand is not in the kinematic model: its length is 86.2 mm × `height_m` / 1.741 m;
//! * every segment is taken as **axisymmetric** about its long axis, with the transverse radius
//!   of gyration `√((r_sag² + r_trans²)/2)` (the two differ by < 6 % for the arm segments; which
//!   anatomical axis is "sagittal" in the exoskeleton's frames changes with the pose);
//! * the hand is rigid with the forearm and in line with it (the FREE exoskeleton has no wrist
//!   joint; neutral wrist).
//!
//! The exoskeleton's own link masses are not modelled (not published); the joint drives add a
//! small constant reflected inertia (`ARMATURE_KG_M2` in the dynamics), which also keeps the
//! mass matrix positive definite at the shoulder singularities.
use serde::{Deserialize, Serialize};

use crate::model::KinematicModel;

/// One row of an anthropometric table (fractions, dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentFractions {
    /// Segment mass / body mass.
    pub mass: f64,
    /// Distance of the centre of mass from the proximal endpoint / segment length.
    pub com: f64,
    /// Radius of gyration about the sagittal axis through the CoM / segment length.
    pub r_sagittal: f64,
    /// Radius of gyration about the transverse axis through the CoM / segment length.
    pub r_transverse: f64,
    /// Radius of gyration about the longitudinal axis through the CoM / segment length.
    pub r_longitudinal: f64,
}

/// de Leva (1996) Table 4, male upper arm (shoulder joint centre → elbow joint centre).
pub const DE_LEVA_MALE_UPPER_ARM: SegmentFractions = SegmentFractions {
    mass: 0.0271,
    com: 0.5772,
    r_sagittal: 0.285,
    r_transverse: 0.269,
    r_longitudinal: 0.158,
};

/// de Leva (1996) Table 4, male forearm (elbow joint centre → wrist joint centre).
pub const DE_LEVA_MALE_FOREARM: SegmentFractions = SegmentFractions {
    mass: 0.0162,
    com: 0.4574,
    r_sagittal: 0.276,
    r_transverse: 0.265,
    r_longitudinal: 0.121,
};

/// de Leva (1996) Table 4, male hand (wrist joint centre → third metacarpale).
pub const DE_LEVA_MALE_HAND: SegmentFractions = SegmentFractions {
    mass: 0.0061,
    com: 0.7900,
    r_sagittal: 0.628,
    r_transverse: 0.513,
    r_longitudinal: 0.401,
};

/// Mean stature of de Leva's (1996) male sample, metres.
pub const DE_LEVA_MALE_STATURE_M: f64 = 1.741;

/// Mean hand length (wrist joint centre → third metacarpale) of that sample, metres.
pub const DE_LEVA_MALE_HAND_LENGTH_M: f64 = 0.0862;

/// Inertial parameters of one axisymmetric segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentInertia {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Segment length (proximal → distal endpoint), m.
    pub length_m: f64,
    /// CoM distance from the proximal endpoint along the long axis, m.
    pub com_m: f64,
    /// Moment of inertia about a transverse axis through the CoM, kg·m².
    pub transverse_kg_m2: f64,
    /// Moment of inertia about the long axis, kg·m².
    pub longitudinal_kg_m2: f64,
}

impl SegmentInertia {
    /// A segment of `length_m` of a body of `body_mass_kg` from a table row (see the module
    /// docs for the axisymmetric transverse radius).
    pub fn from_fractions(f: &SegmentFractions, body_mass_kg: f64, length_m: f64) -> Self {
        let mass_kg = f.mass * body_mass_kg;
        let r_t2 = 0.5 * (f.r_sagittal.powi(2) + f.r_transverse.powi(2));
        Self {
            mass_kg,
            length_m,
            com_m: f.com * length_m,
            transverse_kg_m2: mass_kg * r_t2 * length_m.powi(2),
            longitudinal_kg_m2: mass_kg * (f.r_longitudinal * length_m).powi(2),
        }
    }
}

/// The three segments the exoskeleton moves: upper arm (after joint 5), forearm and hand
/// (after joint 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArmInertia {
    /// Upper arm, GH centre → elbow centre.
    pub upper_arm: SegmentInertia,
    /// Forearm, elbow centre → wrist centre.
    pub forearm: SegmentInertia,
    /// Hand, wrist centre → third metacarpale, in line with the forearm.
    pub hand: SegmentInertia,
}

impl ArmInertia {
    /// The arm of a male subject of `height_m` and `mass_kg` on `model` (scaling rule in the
    /// module docs). Preconditions (checked by `PlantConfig::validate`): both finite and > 0.
    pub fn de_leva_male(model: &KinematicModel, height_m: f64, mass_kg: f64) -> Self {
        Self {
            upper_arm: SegmentInertia::from_fractions(
                &DE_LEVA_MALE_UPPER_ARM,
                mass_kg,
                model.upper_arm_m(),
            ),
            forearm: SegmentInertia::from_fractions(
                &DE_LEVA_MALE_FOREARM,
                mass_kg,
                model.forearm_m(),
            ),
            hand: SegmentInertia::from_fractions(
                &DE_LEVA_MALE_HAND,
                mass_kg,
                DE_LEVA_MALE_HAND_LENGTH_M * height_m / DE_LEVA_MALE_STATURE_M,
            ),
        }
    }

    /// Total mass of the three segments, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.upper_arm.mass_kg + self.forearm.mass_kg + self.hand.mass_kg
    }
}
