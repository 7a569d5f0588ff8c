//! Rigid-body dynamics of the 7-joint chain carrying the wearer's arm.
//!
//! Equation of motion in joint space (θ in rad, torques in N·m):
//! `M(q) q̈ + c(q, q̇) + G(q) = τ`, built from the segment Jacobians of
//! [`crate::kinematics`] (thorax frame, metres):
//!
//! * bodies: the upper arm (moved by joints 1–5), the forearm and the hand (joints 1–7), each
//!   axisymmetric about its long axis `a` (GH → elbow; elbow → wrist), with the inertias of
//!   [`super::anthropometry`]; world inertia `I = I_t (𝟙 − a aᵀ) + I_l a aᵀ` about the CoM;
//! * segment Jacobians at the CoM `p`: joints 1–2 (the girdle parallelogram) translate
//!   everything downstream without rotating it, so their columns are `[Jv; Jω] = [∂O_s/∂θ; 0]`;
//!   a revolute joint `j` upstream of the body gives `[z_j × (p − o_j); z_j]`; downstream
//!   joints give zero columns;
//! * `M(q) = Σ m Jvᵀ Jv + Jωᵀ I Jω + ARMATURE_KG_M2 · 𝟙`;
//! * `G(q) = Σ Jvᵀ m g ŷ` with gravity `−g ŷ` along −Y of the thorax frame, g = 9.81 m/s²
//!   (so the potential energy is `V = Σ m g y_CoM` and `G = ∂V/∂q`);
//! * Coriolis and centrifugal terms by Kane's method (the Newton–Euler equations of each body
//!   projected on its Jacobians): `c = Σ m Jvᵀ (J̇v q̇) + Jωᵀ (I J̇ω q̇ + ω × I ω)`, `ω = Jω q̇`.
//!   The velocity products `J̇ q̇` are the central difference of `J(q ± h q̇) q̇` over `2h`,
//!   with `h · max|q̇| = 1e-5 rad` (relative error ≈ 1e-10). The unit tests check the
//!   assembly by energy conservation of the unactuated chain.
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::anthropometry::{ArmInertia, SegmentInertia};
use crate::kinematics::{Data, compute_jacobian};
use crate::model::{Joints, KinematicModel, N_JOINTS};

/// Joint-space matrix (7×7), e.g. the mass matrix in kg·m².
pub type JointMatrix = SMatrix<f64, N_JOINTS, N_JOINTS>;

/// Standard gravity, m/s², acting along −Y of the thorax frame.
pub const GRAVITY_M_S2: f64 = 9.81;

/// Reflected inertia of each joint drive, kg·m², added to the diagonal of `M` (the
/// exoskeleton's own inertia is not published; this small value keeps `M` positive definite
/// at the shoulder singularities, where the three GH axes become coplanar).
pub const ARMATURE_KG_M2: f64 = 1e-4;

/// Position step of the central difference for `J̇ q̇`, rad (see the module docs).
const VELOCITY_PRODUCT_STEP_RAD: f64 = 1e-5;

type Jac3 = SMatrix<f64, 3, N_JOINTS>;

/// One body at a configuration: CoM, long axis, CoM Jacobians, inertia.
#[derive(Debug, Clone, Copy)]
struct Body {
    mass_kg: f64,
    /// World inertia about the CoM (thorax axes), kg·m².
    inertia: Matrix3<f64>,
    /// CoM position, thorax frame, m.
    com_m: Vector3<f64>,
    jv: Jac3,
    jw: Jac3,
}

/// The joint-space terms at one state `(q, q̇)`.
#[derive(Debug, Clone, Copy)]
pub struct DynamicsTerms {
    /// Mass matrix `M(q)`, kg·m² (symmetric positive definite).
    pub mass: JointMatrix,
    /// Coriolis and centrifugal torques `c(q, q̇)`, N·m.
    pub bias_n_m: Joints,
    /// Gravity torques `G(q)`, N·m: the joint torques that hold `q` still.
    pub gravity_n_m: Joints,
}

/// The arm dynamics: the kinematic model, the segment inertias and an FK scratch.
#[derive(Debug, Clone)]
pub struct ArmDynamics {
    model: KinematicModel,
    inertia: ArmInertia,
    data: Data,
}

fn world_inertia(seg: &SegmentInertia, axis: &Vector3<f64>) -> Matrix3<f64> {
    let aat = axis * axis.transpose();
    (Matrix3::identity() - aat) * seg.transverse_kg_m2 + aat * seg.longitudinal_kg_m2
}

impl ArmDynamics {
    /// Dynamics of `model` carrying `inertia`.
    pub fn new(model: KinematicModel, inertia: ArmInertia) -> Self {
        Self {
            data: Data::new(&model),
            model,
            inertia,
        }
    }

    /// The kinematic model.
    pub fn model(&self) -> &KinematicModel {
        &self.model
    }

    /// The segment inertias.
    pub fn inertia(&self) -> &ArmInertia {
        &self.inertia
    }

    /// CoM Jacobian of a point `p_m` (thorax frame) on a body moved by joints `1..=last`.
    fn point_jacobians(&self, p_m: &Vector3<f64>, last: usize) -> (Jac3, Jac3) {
        let j = self.data.jacobian();
        let mut jv = Jac3::zeros();
        let mut jw = Jac3::zeros();
        for c in 0..2 {
            jv.set_column(c, &j.fixed_view::<3, 1>(3, c));
        }
        for joint in 3..=last {
            if let Some(f) = self.data.joint_frame(joint) {
                let z = f.rotation.matrix().column(2).into_owned();
                jv.set_column(joint - 1, &z.cross(&(p_m - f.translation.vector)));
                jw.set_column(joint - 1, &z);
            }
        }
        (jv, jw)
    }

    fn bodies(&mut self, q: &Joints) -> [Body; 3] {
        compute_jacobian(&self.model, &mut self.data, q);
        let gh = self.data.gh_centre_m();
        let elbow = self.data.elbow_centre_m();
        let wrist = self.data.wrist_centre_m();
        let ua_axis = (elbow - gh).normalize();
        let fa_axis = (wrist - elbow).normalize();
        let ua = &self.inertia.upper_arm;
        let fa = &self.inertia.forearm;
        let hand = &self.inertia.hand;
        let specs = [
            (ua, gh + ua_axis * ua.com_m, ua_axis, 5),
            (fa, elbow + fa_axis * fa.com_m, fa_axis, 7),
            (hand, wrist + fa_axis * hand.com_m, fa_axis, 7),
        ];
        specs.map(|(seg, com_m, axis, last)| {
            let (jv, jw) = self.point_jacobians(&com_m, last);
            Body {
                mass_kg: seg.mass_kg,
                inertia: world_inertia(seg, &axis),
                com_m,
                jv,
                jw,
            }
        })
    }

    /// Mass matrix `M(q)`, kg·m².
    pub fn mass_matrix(&mut self, q: &Joints) -> JointMatrix {
        let bodies = self.bodies(q);
        mass_of(&bodies)
    }

    /// Gravity torques `G(q)`, N·m (the torques that hold `q` still).
    pub fn gravity_torque(&mut self, q: &Joints) -> Joints {
        let bodies = self.bodies(q);
        gravity_of(&bodies)
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇`, J.
    pub fn kinetic_energy_j(&mut self, q: &Joints, qd: &Joints) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy `Σ m g y_CoM` (thorax frame origin as reference), J.
    pub fn potential_energy_j(&mut self, q: &Joints) -> f64 {
        self.bodies(q)
            .iter()
            .map(|b| b.mass_kg * GRAVITY_M_S2 * b.com_m.y)
            .sum()
    }

    /// `M`, `c` and `G` at `(q, q̇)` (three Jacobian evaluations: at `q` and at `q ± h q̇`).
    pub fn terms(&mut self, q: &Joints, qd: &Joints) -> DynamicsTerms {
        let bodies = self.bodies(q);
        let mass = mass_of(&bodies);
        let gravity_n_m = gravity_of(&bodies);
        let speed = qd.amax();
        let mut bias_n_m = Joints::zeros();
        if speed > 0.0 && speed.is_finite() {
            let h = VELOCITY_PRODUCT_STEP_RAD / speed;
            let plus = self.bodies(&(q + qd * h));
            let minus = self.bodies(&(q - qd * h));
            for ((b, p), m) in bodies.iter().zip(&plus).zip(&minus) {
                let av: Vector3<f64> = (p.jv * qd - m.jv * qd) / (2.0 * h);
                let aw: Vector3<f64> = (p.jw * qd - m.jw * qd) / (2.0 * h);
                let w: Vector3<f64> = b.jw * qd;
                let force = av * b.mass_kg;
                let moment = b.inertia * aw + w.cross(&(b.inertia * w));
                bias_n_m += b.jv.transpose() * force + b.jw.transpose() * moment;
            }
        }
        DynamicsTerms {
            mass,
            bias_n_m,
            gravity_n_m,
        }
    }
}

fn mass_of(bodies: &[Body; 3]) -> JointMatrix {
    let mut m = JointMatrix::identity() * ARMATURE_KG_M2;
    for b in bodies {
        m += b.jv.transpose() * b.jv * b.mass_kg + b.jw.transpose() * b.inertia * b.jw;
    }
    // Exact symmetry (the sum is symmetric up to rounding).
    (m + m.transpose()) * 0.5
}

fn gravity_of(bodies: &[Body; 3]) -> Joints {
    let up = Vector3::new(0.0, GRAVITY_M_S2, 0.0);
    bodies.iter().fold(SVector::zeros(), |acc, b| {
        acc + b.jv.transpose() * (up * b.mass_kg)
    })
}
