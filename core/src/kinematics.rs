//! Forward kinematics and the geometric Jacobian (pinocchio-style: immutable
//! [`KinematicModel`], preallocated [`Data`] scratch, free functions, then getters).
//!
//! Everything is expressed in the **thorax frame** (X forward, Y up, Z right; metres, radians).
//! The Jacobian is 6×7 with rows `[ω; v]` (angular first), columns θ1..θ7, the linear rows
//! referring to the velocity of the wrist centre `W`:
//! * columns 1–2 (girdle parallelogram): `[0; ∂O_s/∂θi]` — zero angular part (paper Eq. 8),
//!   since the parallelogram translates everything downstream without rotating it;
//! * columns 3–7: `[z_i; z_i × (p_W − o_i)]` with `z_i`, `o_i` the axis and origin of joint `i`.
//!
//! No call allocates.
use nalgebra::{Isometry3, IsometryMatrix3, Matrix3, Rotation3, SMatrix, Translation3, Vector3};

/// The 6×7 geometric Jacobian, rows `[ω; v]`, columns θ1..θ7.
pub type Jacobian = SMatrix<f64, 6, 7>;

use crate::model::{Joints, KinematicModel};

/// Preallocated scratch and results of [`forward_kinematics`] / [`compute_jacobian`].
///
/// Create once per model (`Data::new(&model)`) and reuse; the getters return the results of
/// the last call.
#[derive(Debug, Clone)]
pub struct Data {
    q: Joints,
    oc_m: Vector3<f64>,
    /// Frame at `O_s` (girdle output, mount orientation), then MDH frames 3..7, in thorax frame.
    girdle_out: IsometryMatrix3<f64>,
    frames: [IsometryMatrix3<f64>; 5],
    wrist: IsometryMatrix3<f64>,
    /// `∂O_s/∂θ1`, `∂O_s/∂θ2` in thorax axes.
    dos: [Vector3<f64>; 2],
    jacobian: Jacobian,
    /// Per joint, the last trigonometric argument (θ1, θ2, then θi + offset_i) and its sine
    /// and cosine: an IK iteration moves only some joints (the girdle reaches θ̂ in one step),
    /// and a tick's first solve iterate repeats the humerus FK, so the unchanged joints reuse
    /// their values (the same numbers, bit for bit).
    trig: [SinCos; 7],
}

/// A memoised `sin_cos`: the argument and its sine and cosine.
#[derive(Debug, Clone, Copy)]
struct SinCos {
    arg: f64,
    sin: f64,
    cos: f64,
}

impl SinCos {
    const UNSET: Self = Self {
        arg: f64::NAN,
        sin: f64::NAN,
        cos: f64::NAN,
    };

    /// `(sin arg, cos arg)`, recomputed only when `arg` differs from the stored one (bit for
    /// bit, so −0 and 0 are told apart).
    #[inline]
    fn of(&mut self, arg: f64) -> (f64, f64) {
        if arg.to_bits() != self.arg.to_bits() {
            (self.sin, self.cos) = arg.sin_cos();
            self.arg = arg;
        }
        (self.sin, self.cos)
    }
}

impl Data {
    /// Scratch for `model` (all frames at identity until the first FK call).
    pub fn new(_model: &KinematicModel) -> Self {
        Self {
            q: Joints::zeros(),
            oc_m: Vector3::zeros(),
            girdle_out: IsometryMatrix3::identity(),
            frames: [IsometryMatrix3::identity(); 5],
            wrist: IsometryMatrix3::identity(),
            dos: [Vector3::zeros(); 2],
            jacobian: Jacobian::zeros(),
            trig: [SinCos::UNSET; 7],
        }
    }

    /// The joint vector of the last FK call, radians.
    pub fn q(&self) -> &Joints {
        &self.q
    }

    /// End-effector pose: the wrist-centre frame `W` in the thorax frame (rotation matrix form).
    pub fn wrist(&self) -> &IsometryMatrix3<f64> {
        &self.wrist
    }

    /// End-effector pose as a quaternion isometry (converted on call).
    pub fn wrist_pose(&self) -> Isometry3<f64> {
        to_isometry3(&self.wrist)
    }

    /// Wrist centre `W` in the thorax frame, metres.
    pub fn wrist_centre_m(&self) -> Vector3<f64> {
        self.wrist.translation.vector
    }

    /// The girdle rotation centre `Oc` in the thorax frame, metres.
    pub fn oc_m(&self) -> Vector3<f64> {
        self.oc_m
    }

    /// The GH centre `O_s` (origin of frames 3, 4, 5) in the thorax frame, metres.
    pub fn gh_centre_m(&self) -> Vector3<f64> {
        self.girdle_out.translation.vector
    }

    /// The elbow centre `O_e` (origin of frame 6) in the thorax frame, metres.
    pub fn elbow_centre_m(&self) -> Vector3<f64> {
        self.frames[3].translation.vector
    }

    /// Unit upper-arm vector `unit(O_e − O_s)` of the exoskeleton in thorax axes — the `u` of
    /// CONVENTIONS.md's humerus angles, so `φpo = acos(−u_y)`, `φaz = atan2(u_x, u_z)` (wrapped
    /// into (−3π/4, 5π/4]) give the exoskeleton's own humerus angles.
    pub fn upper_arm_dir(&self) -> Vector3<f64> {
        (self.elbow_centre_m() - self.gh_centre_m()).normalize()
    }

    /// Frame at the GH centre `O_s` with the constant mount orientation (the parallelogram's
    /// output, the MDH base of joint 3), thorax frame.
    pub fn girdle_output(&self) -> &IsometryMatrix3<f64> {
        &self.girdle_out
    }

    /// MDH frame of joint `j` (3..=7: origin on the axis, z along the axis), thorax frame.
    /// `None` for other `j` (joints 1–2 are the parallelogram; see [`Data::girdle_output`]).
    pub fn joint_frame(&self, j: usize) -> Option<&IsometryMatrix3<f64>> {
        if (3..=7).contains(&j) {
            Some(&self.frames[j - 3])
        } else {
            None
        }
    }

    /// The 6×7 geometric Jacobian of the last [`compute_jacobian`] call: rows `[ω; v]` in thorax
    /// axes (rad/s and m/s of the wrist centre per rad/s of each joint).
    pub fn jacobian(&self) -> &Jacobian {
        &self.jacobian
    }
}

/// Converts a rotation-matrix isometry into a quaternion isometry.
pub fn to_isometry3(iso: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        iso.translation,
        nalgebra::UnitQuaternion::from_rotation_matrix(&iso.rotation),
    )
}

/// Converts a quaternion isometry into a rotation-matrix isometry.
pub fn to_isometry_matrix3(iso: &Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(iso.translation, iso.rotation.to_rotation_matrix())
}

/// Computes every joint frame and the wrist pose for `q` (radians) into `data`.
///
/// `q` is not checked against the limits (FK is defined everywhere); non-finite `q` gives
/// non-finite frames. No allocation.
pub fn forward_kinematics(model: &KinematicModel, data: &mut Data, q: &Joints) {
    data.q = *q;
    let (s1, c1) = data.trig[0].of(q[0]);
    let (s2, c2) = data.trig[1].of(q[1]);
    let r = model.r_cs_m;
    let br = &model.base_rot;
    let oc = br * model.oc_base_m + model.base_trans;
    let w = Vector3::new(s2 * c1, s1, c2 * c1) * r;
    data.oc_m = oc;
    data.dos = [
        br * Vector3::new(-s2 * s1, c1, -c2 * s1) * r,
        br * Vector3::new(c2 * c1, 0.0, -s2 * c1) * r,
    ];
    let mut rot: Matrix3<f64> = *model.mount_rot.matrix();
    let mut pos = oc + br * w;
    data.girdle_out = IsometryMatrix3::from_parts(
        Translation3::from(pos),
        Rotation3::from_matrix_unchecked(rot),
    );
    for k in 0..5 {
        let m = &model.mdh[k];
        let x = rot.column(0).into_owned();
        let y = rot.column(1).into_owned();
        let z = rot.column(2).into_owned();
        // RotX(α): y' = c y + s z, z' = −s y + c z; TransX(a) along the old x.
        let y1 = y * m.cos_alpha + z * m.sin_alpha;
        let z1 = z * m.cos_alpha - y * m.sin_alpha;
        let (st, ct) = data.trig[k + 2].of(q[k + 2] + m.offset_rad);
        let xn = x * ct + y1 * st;
        let yn = y1 * ct - x * st;
        pos += x * m.a_m + z1 * m.d_m;
        rot = Matrix3::from_columns(&[xn, yn, z1]);
        data.frames[k] = IsometryMatrix3::from_parts(
            Translation3::from(pos),
            Rotation3::from_matrix_unchecked(rot),
        );
    }
    let wpos = pos + rot * model.tool_trans;
    let wrot = rot * model.tool_rot.matrix();
    data.wrist = IsometryMatrix3::from_parts(
        Translation3::from(wpos),
        Rotation3::from_matrix_unchecked(wrot),
    );
}

/// Computes FK for `q` and the 6×7 geometric Jacobian (rows `[ω; v]`, thorax axes, linear rows
/// at the wrist centre) into `data`. No allocation.
pub fn compute_jacobian(model: &KinematicModel, data: &mut Data, q: &Joints) {
    forward_kinematics(model, data, q);
    let pw = data.wrist.translation.vector;
    let j = &mut data.jacobian;
    for c in 0..2 {
        j.fixed_view_mut::<3, 1>(0, c).fill(0.0);
        j.fixed_view_mut::<3, 1>(3, c).copy_from(&data.dos[c]);
    }
    for k in 0..5 {
        let f = &data.frames[k];
        let z = f.rotation.matrix().column(2).into_owned();
        let v = z.cross(&(pw - f.translation.vector));
        j.fixed_view_mut::<3, 1>(0, k + 2).copy_from(&z);
        j.fixed_view_mut::<3, 1>(3, k + 2).copy_from(&v);
    }
}

/// Rotation vector (axis · angle, angle in [0, π]) of a rotation matrix, accurate both for
/// tiny angles (no `acos` of a value near 1) and near π.
pub fn rotation_vector(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let s = 0.5
        * Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let c = 0.5 * (m.trace() - 1.0);
    let sn = s.norm();
    if c > -0.5 {
        // sin θ is well conditioned here (θ < 2π/3): axis·θ = s·θ/sin θ.
        if sn < 1e-300 {
            s
        } else if sn < 1e-3 && c > 0.0 {
            // Small angles (every IK iteration after the first): θ/sin θ = asin(x)/x with
            // x = sin θ, by its series 1 + x²/6 + 3x⁴/40 (truncation < 5e-20 relative, far
            // below round-off), instead of an atan2.
            let x2 = sn * sn;
            s * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0)))
        } else {
            s * (sn.atan2(c) / sn)
        }
    } else {
        let theta = sn.atan2(c);
        // Near π: (R + Rᵀ)/2 − cI = (1 − c)·a·aᵀ; take the best-conditioned column.
        let sym = 0.5 * (m + m.transpose()) - Matrix3::identity() * c;
        let k = (0..3)
            .max_by(|&i, &j| sym[(i, i)].total_cmp(&sym[(j, j)]))
            .unwrap_or(0);
        let mut a = sym.column(k).into_owned();
        let n = a.norm();
        if n > 0.0 {
            a /= n;
        }
        if a.dot(&s) < 0.0 {
            a = -a;
        }
        a * theta
    }
}

/// Orientation error of CONVENTIONS.md: the rotation vector of `R_target · R_currentᵀ`
/// (thorax axes, radians). Its norm is the angle between the two frames.
pub fn orientation_error(target: &Rotation3<f64>, current: &Rotation3<f64>) -> Vector3<f64> {
    rotation_vector(&(target * current.inverse()))
}
