//! The synthetic subject's skeleton and marker placement.
//!
//! The arm is a kinematic chain in the ISB thorax frame (X forward, Y up, Z right), metres:
//! - girdle: `GH = Oc + r_cs·(sin φpr cos φed, sin φed, cos φpr cos φed)` (CONVENTIONS.md),
//!   with the girdle orientation `R_g = Ry(φpr)·Rx(−φed)` carrying AC and the scapula markers;
//! - humerus: `R_h = Ry(φaz)·Rx(−φpo)·Ry(−φaz + ψ)` (ψ = humeral axial rotation), so the
//!   upper-arm vector `R_h·(0, −1, 0)` has exactly the polar/azimuth angles (φpo, φaz) and the
//!   epicondyle axis stays lateral near the hanging arm; `E = GH + R_h·(0, −L_ua, 0)`,
//!   `EL/EM = E ± R_h·(0, 0, w_e/2)` (so the ISB option-1 humerus frame equals `R_h`);
//! - forearm: `R_f = R_h·Rz(flexion)·Ry(pronation)`, `W = E + R_f·(0, −L_fa, 0)`,
//!   `RS/US = W ± R_f·(0, 0, w_w/2)`.
//!
//! The thorax landmarks lie in the sagittal plane z = 0 so that the ISB thorax frame built
//! from them is exactly the frame they are given in.

use super::motions::ArmPose;
use freexo_core::human::{gh_from_girdle_angles, upper_arm_direction};
use nalgebra::{Rotation3, Vector3};

/// Marker labels written by the generator, in storage order (ISB landmark names; GH is the
/// virtual glenohumeral centre).
pub const MARKERS: [&str; 14] = [
    "IJ", "PX", "C7", "T8", "SC", "AC", "AA", "TS", "AI", "GH", "EL", "EM", "RS", "US",
];

/// Geometry of the synthetic subject, metres, thorax frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Subject {
    /// Subject name written to the recordings.
    pub name: String,
    /// Thorax landmarks IJ, PX, C7, T8 in the thorax frame (z = 0).
    pub thorax_landmarks_m: [[f64; 3]; 4],
    /// SC marker, thorax frame.
    pub sc_m: [f64; 3],
    /// Girdle rotation centre Oc, thorax frame.
    pub oc_m: [f64; 3],
    /// Girdle radius |GH − Oc|.
    pub r_cs_m: f64,
    /// Upper-arm length |E − GH|.
    pub upper_arm_m: f64,
    /// Forearm length |W − E|.
    pub forearm_m: f64,
    /// Epicondyle distance |EL − EM|.
    pub epicondyle_width_m: f64,
    /// Styloid distance |RS − US|.
    pub wrist_width_m: f64,
}

impl Default for Subject {
    /// An adult male like the paper's (177 cm): upper arm 0.30 m, forearm 0.26 m,
    /// girdle radius 0.165 m.
    fn default() -> Self {
        Self {
            name: "synth01".into(),
            thorax_landmarks_m: [
                [0.0, 0.0, 0.0],
                [0.02, -0.18, 0.0],
                [-0.12, 0.05, 0.0],
                [-0.14, -0.15, 0.0],
            ],
            sc_m: [0.01, -0.01, 0.025],
            oc_m: [-0.01, -0.015, 0.035],
            r_cs_m: 0.165,
            upper_arm_m: 0.30,
            forearm_m: 0.26,
            epicondyle_width_m: 0.065,
            wrist_width_m: 0.055,
        }
    }
}

/// Exact segment points and frames of one pose, thorax frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGeometry {
    /// GH centre.
    pub gh: Vector3<f64>,
    /// Elbow centre.
    pub e: Vector3<f64>,
    /// Wrist centre.
    pub w: Vector3<f64>,
    /// Humerus frame (ISB option 1 axes).
    pub r_humerus: Rotation3<f64>,
    /// Forearm frame at W (axes of `freexo_core::human::forearm_frame`).
    pub r_forearm: Rotation3<f64>,
    /// Girdle frame `Ry(φpr)·Rx(−φed)`.
    pub r_girdle: Rotation3<f64>,
}

impl Subject {
    /// Segment points and frames for a pose.
    pub fn geometry(&self, p: &ArmPose) -> PoseGeometry {
        let oc = Vector3::from(self.oc_m);
        let gh = gh_from_girdle_angles(oc, self.r_cs_m, p.phi_ed_rad, p.phi_pr_rad);
        let r_girdle = Rotation3::from_axis_angle(&Vector3::y_axis(), p.phi_pr_rad)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), -p.phi_ed_rad);
        let r_humerus = Rotation3::from_axis_angle(&Vector3::y_axis(), p.phi_az_rad)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), -p.phi_po_rad)
            * Rotation3::from_axis_angle(
                &Vector3::y_axis(),
                -p.phi_az_rad + p.humeral_rotation_rad,
            );
        debug_assert!(
            ((r_humerus * -Vector3::y()) - upper_arm_direction(p.phi_po_rad, p.phi_az_rad)).norm()
                < 1e-12
        );
        let e = gh + r_humerus * Vector3::new(0.0, -self.upper_arm_m, 0.0);
        let r_forearm = r_humerus
            * Rotation3::from_axis_angle(&Vector3::z_axis(), p.elbow_flexion_rad)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), p.pronation_rad);
        let w = e + r_forearm * Vector3::new(0.0, -self.forearm_m, 0.0);
        PoseGeometry {
            gh,
            e,
            w,
            r_humerus,
            r_forearm,
            r_girdle,
        }
    }

    /// All [`MARKERS`] for a pose, thorax frame, metres (same order).
    pub fn markers_thorax(&self, g: &PoseGeometry) -> [Vector3<f64>; 14] {
        let t = self.thorax_landmarks_m.map(Vector3::from);
        let girdle = |v: [f64; 3]| g.gh + g.r_girdle * Vector3::from(v);
        let he = g.r_humerus * Vector3::new(0.0, 0.0, 0.5 * self.epicondyle_width_m);
        let fw = g.r_forearm * Vector3::new(0.0, 0.0, 0.5 * self.wrist_width_m);
        [
            t[0],
            t[1],
            t[2],
            t[3],
            Vector3::from(self.sc_m),
            girdle([-0.01, 0.045, 0.005]),
            girdle([-0.06, 0.035, 0.01]),
            girdle([-0.11, 0.02, -0.10]),
            girdle([-0.10, -0.10, -0.08]),
            g.gh,
            g.e + he,
            g.e - he,
            g.w + fw,
            g.w - fw,
        ]
    }
}
