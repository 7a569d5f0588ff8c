//! CTPPG-IK: constrained task-priority, projected-gradient IK (paper §3.2, Eq. 13–14,
//! Algorithm 1) with the CONVENTIONS.md errata 1, 4, 5 and 6.
//!
//! # The default update ([`CtppgUpdate::TaskPriority`], erratum 5)
//! Per iteration, with `J = [J_ω; J_v]` at the current θ (thorax axes, wrist centre):
//! 1. **Orientation first**: `Δθ_r = J_ωr^D† e_ω` on joints 3–7 (`J_ωr` = rows 1–3, columns
//!    3–7; the girdle columns of `J_ω` are zero, paper Eq. 8), DLS with variable damping.
//! 2. **Girdle targets θ̂1, θ̂2 in the null space of orientation**: gradient descent on
//!    `H = ½Σ(θi − θ̂i)²`, `Δθ_{1,2} = −k·∇H = k·(θ̂ − θ)_{1,2}` (erratum 1: the sign is descent;
//!    `k` = [`CtppgParams::girdle_gain`] is the *product* of the two gains the paper prints — the
//!    one inside `∇H = k(θ − θ̂)` and the one outside; the paper fixes both to 1). Because the
//!    girdle columns of `J_ω` vanish, `(I − J_ω†J_ω)` leaves this step untouched: it lies in
//!    the orientation null space exactly, and with `k = 1` it reaches θ̂ in one iteration.
//! 3. **Position in least squares on what is left**: with `Z` (5×2) an orthonormal basis of
//!    `null(J_ωr)` (from a Householder QR of `J_ωrᵀ`), solve
//!    `min |J_vr Z y − (e_v − J_v Δθ_{1..5 so far})|` by DLS and add `Z y` to joints 3–7. This
//!    step changes neither the orientation nor the girdle to first order.
//!
//! The step is scaled so `max|Δθi| ≤ max_step_rad`, then projected onto the joint box.
//! Iteration stops (erratum 5/6: errors to the target, not changes between iterates) when the
//! orientation, girdle and position errors are within tolerance ([`Termination::Converged`]);
//! when orientation and girdle are within tolerance and the step has stalled
//! (`max|Δθ| ≤ step_tol_rad`, [`Termination::PositionStalled`]); when a higher-priority error
//! remains but the step stalled ([`Termination::Stalled`]); or at the iteration cap.
//!
//! # Joint limits and velocity limits
//! Limits are enforced by **clamping plus locking**: after a step, joints that would leave
//! the box `[lower, upper]` (intersected with `q_start ± velocity_limit·tick_s` when
//! [`StopCriteria::tick_s`] is set) are moved onto that bound and locked there (their Jacobian
//! columns zeroed), and the step of the other joints is recomputed once with the locked moves
//! accounted for, so they take over the locked joints' share of the orientation and position
//! tasks; any remaining violation is clamped. The result always
//! lies in the box. A locked girdle joint leaves a girdle error, reported in the solution.
//!
//! # The paper's literal update
//! [`CtppgUpdate::PaperDescent`] is Eq. 13 / Algorithm 1 line 6 as printed but with the descent
//! sign: `Δθ = J_ω^D† Δx_ω + k(I − J_ω^D† J_ω)(−∇H) + J_v^D† Δx_v`, where (erratum 4) `J_ω^D†`
//! and `J_v^D†` are the DLS pseudo-inverses of the angular and linear 3×7 blocks. Its position
//! term is not projected, so it fights the orientation and girdle terms.
//! [`CtppgUpdate::PaperPrinted`] uses the printed `+k∇H`: the girdle term pushes θ1, θ2 away
//! from θ̂ and the girdle error grows (a test shows it). Neither is the default.
use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Vector3};

use crate::dls::{self, DlsParams};
use crate::error::{Error, Result};
use crate::ik::{IkSolution, SolveStart, StopCriteria, Termination};
use crate::kinematics::{Data, compute_jacobian, orientation_error};
use crate::model::{Joints, KinematicModel, N_JOINTS};

/// Which CTPPG update rule to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum CtppgUpdate {
    /// Strict task priority (erratum 5): orientation, then the girdle in the orientation null
    /// space, then position in least squares on what is left. The default.
    #[default]
    TaskPriority,
    /// Eq. 13 as printed with the descent sign `−k∇H` and erratum-4 pseudo-inverses.
    PaperDescent,
    /// Eq. 13 / Algorithm 1 line 6 as printed, `+k∇H` (diverges; for comparison only).
    PaperPrinted,
}

/// Unchecked CTPPG-IK parameters (linfa-style builder); [`CtppgParams::check`] validates them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CtppgParams {
    girdle_gain: f64,
    girdle_tol_rad: f64,
    stop: StopCriteria,
    orientation_dls: DlsParams,
    position_dls: DlsParams,
    update: CtppgUpdate,
}

/// Validated CTPPG-IK parameters (from [`CtppgParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CtppgValidParams(CtppgParams);

impl Default for CtppgParams {
    /// Defaults: `girdle_gain` 1 (paper), `orientation_tol_rad` 1e-9, `girdle_tol_rad` 3.5e-3
    /// (paper §4.3), `position_tol_m` 1e-9, `step_tol_rad` 1e-7, `max_iterations` 50,
    /// `max_step_rad` 0.5, orientation DLS ε = λmax = 0.05 (rad/rad), position DLS
    /// ε = λmax = 0.002 (m/rad), no per-tick velocity window, [`CtppgUpdate::TaskPriority`].
    ///
    /// The tight 1e-9 tolerances cost nothing on smooth 1 ms tracking (quadratic convergence:
    /// 2 iterations) and pin θ near the elbow singularity, where a 1e-6 m tolerance leaves θ
    /// undetermined by ~1e-4 rad; the small position ε keeps the step undamped (and the
    /// convergence quadratic) down to σmin = 2 mm/rad, with `max_step_rad` bounding the rest.
    fn default() -> Self {
        Self {
            girdle_gain: 1.0,
            girdle_tol_rad: 3.5e-3,
            stop: StopCriteria::new(1e-9, 1e-9),
            orientation_dls: DlsParams::new(0.05, 0.05),
            position_dls: DlsParams::new(0.002, 0.002),
            update: CtppgUpdate::TaskPriority,
        }
    }
}

impl CtppgParams {
    /// Girdle gain `k` in `Δθ_{1,2} = k(θ̂ − θ)_{1,2}` per iteration: the product of the gain
    /// inside the paper's `∇H = k(θ − θ̂)` and the one outside (erratum 1). In (0, 2) for the
    /// descent to contract; 1 reaches θ̂ in one step.
    pub fn girdle_gain(mut self, k: f64) -> Self {
        self.girdle_gain = k;
        self
    }
    /// Girdle tolerance on `max|θi − θ̂i|`, radians (> 0; paper: 3.5e-3).
    pub fn girdle_tol_rad(mut self, v: f64) -> Self {
        self.girdle_tol_rad = v;
        self
    }
    /// The stopping criteria, step bound and velocity window, edited from the current ones
    /// (defaults: orientation and position tolerances 1e-9, see [`StopCriteria::new`]), e.g.
    /// `CtppgParams::default().stop(|s| s.max_iterations(10))`.
    pub fn stop(mut self, edit: impl FnOnce(StopCriteria) -> StopCriteria) -> Self {
        self.stop = edit(self.stop);
        self
    }
    /// DLS parameters of the orientation step (units rad/rad).
    pub fn orientation_dls(mut self, p: DlsParams) -> Self {
        self.orientation_dls = p;
        self
    }
    /// DLS parameters of the position step (units m/rad).
    pub fn position_dls(mut self, p: DlsParams) -> Self {
        self.position_dls = p;
        self
    }
    /// The update rule (default [`CtppgUpdate::TaskPriority`]).
    pub fn update(mut self, u: CtppgUpdate) -> Self {
        self.update = u;
        self
    }

    /// Validates the parameters: tolerances, steps and tick finite and > 0, gain finite and
    /// in (0, 2), `max_iterations ≥ 1`, DLS parameters valid.
    pub fn check(self) -> Result<CtppgValidParams> {
        self.stop.check()?;
        if !(self.girdle_tol_rad.is_finite() && self.girdle_tol_rad > 0.0) {
            return Err(Error::InvalidIkParam {
                param: "girdle_tol_rad",
                value: self.girdle_tol_rad,
                reason: "must be finite and > 0",
            });
        }
        if !(self.girdle_gain.is_finite() && self.girdle_gain > 0.0 && self.girdle_gain < 2.0) {
            return Err(Error::InvalidIkParam {
                param: "girdle_gain",
                value: self.girdle_gain,
                reason: "must be in (0, 2) for the girdle descent to contract",
            });
        }
        self.orientation_dls.check()?;
        self.position_dls.check()?;
        Ok(CtppgValidParams(self))
    }
}

impl CtppgValidParams {
    /// The validated parameters.
    pub fn params(&self) -> &CtppgParams {
        &self.0
    }
}

impl CtppgParams {
    /// The girdle gain `k` (see [`CtppgParams::girdle_gain`]).
    pub fn get_girdle_gain(&self) -> f64 {
        self.girdle_gain
    }
    /// The update rule.
    pub fn get_update(&self) -> CtppgUpdate {
        self.update
    }
    /// The stopping criteria (tolerances, step bound, velocity window).
    pub fn get_stop(&self) -> &StopCriteria {
        &self.stop
    }
}

/// The CTPPG-IK solver: validated parameters; all scratch is fixed-size on the stack, so a
/// solve never allocates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CtppgSolver {
    p: CtppgParams,
}

/// Residuals at one configuration.
struct Residuals {
    e_w: Vector3<f64>,
    e_g: [f64; 2],
    e_v: Vector3<f64>,
}

impl CtppgSolver {
    /// A solver with validated parameters.
    pub fn new(params: CtppgValidParams) -> Self {
        Self { p: params.0 }
    }

    /// The solver's parameters.
    pub fn params(&self) -> &CtppgParams {
        &self.p
    }

    /// Solves for θ so that the wrist frame reaches `target` (thorax frame) with orientation
    /// first, the girdle joints at `girdle_target_rad` = [θ̂1, θ̂2] (= predicted [φed, φpr],
    /// radians) in its null space, and the position in least squares on what is left.
    ///
    /// `q_start` is the warm start (the previous tick's solution); it is clamped into the
    /// position limits first. `data` is scratch; on return it holds FK and the Jacobian at
    /// `solution.q`. Errors: [`Error::InvalidInput`] for a non-finite target, girdle target or
    /// start (never a panic). Not converging is reported in [`IkSolution::termination`].
    pub fn solve(
        &self,
        model: &KinematicModel,
        data: &mut Data,
        target: &Isometry3<f64>,
        girdle_target_rad: [f64; 2],
        q_start: &Joints,
    ) -> Result<IkSolution> {
        let p = &self.p;
        let start = SolveStart::new(model, target, &girdle_target_rad, q_start, &p.stop)?;
        let (lo, hi) = (&start.lo, &start.hi);
        let mut q = start.q0;
        let mut last_step = f64::INFINITY;
        let mut it: u32 = 0;
        loop {
            compute_jacobian(model, data, &q);
            let res = Residuals {
                e_w: orientation_error(&start.r_target, &data.wrist().rotation),
                e_g: [girdle_target_rad[0] - q[0], girdle_target_rad[1] - q[1]],
                e_v: start.p_target_m - data.wrist().translation.vector,
            };
            let ori = res.e_w.norm();
            let gir = res.e_g[0].abs().max(res.e_g[1].abs());
            let pos = res.e_v.norm();
            let mut termination =
                p.stop
                    .termination(ori, pos, gir <= p.girdle_tol_rad, last_step, it);
            let mut step = Joints::zeros();
            if termination.is_none() {
                step = self.locked_step(data, &res, &q, lo, hi);
                if !step.iter().all(|v| v.is_finite()) {
                    termination = Some(Termination::NumericalFailure);
                }
            }
            if let Some(termination) = termination {
                let girdle_error_rad = [-res.e_g[0], -res.e_g[1]];
                return Ok(start.solution(q, it, ori, girdle_error_rad, pos, termination));
            }
            let q_new = Joints::from_fn(|i, _| (q[i] + step[i]).clamp(lo[i], hi[i]));
            last_step = (q_new - q).amax();
            q = q_new;
            it += 1;
        }
    }

    /// The update at `q`: a step, then the joints that would leave the box `[lo, hi]` locked at
    /// that bound and the others recomputed with the locked joints' moves accounted for.
    fn locked_step(
        &self,
        data: &Data,
        res: &Residuals,
        q: &Joints,
        lo: &Joints,
        hi: &Joints,
    ) -> Joints {
        let mut free = [true; N_JOINTS];
        let mut fixed = Joints::zeros();
        let step = self.step(data, res, &free, &fixed);
        let mut any_locked = false;
        for i in 0..N_JOINTS {
            let v = q[i] + step[i];
            if v < lo[i] || v > hi[i] {
                free[i] = false;
                fixed[i] = v.clamp(lo[i], hi[i]) - q[i];
                any_locked = true;
            }
        }
        if any_locked {
            self.step(data, res, &free, &fixed)
        } else {
            step
        }
    }

    /// One update Δθ (scaled to [`StopCriteria::max_step_rad`]) for the residuals at the
    /// configuration whose
    /// Jacobian is in `data`. Joints with `free[i] == false` are locked: they move by exactly
    /// `fixed[i]` (onto their bound), and the tasks of the free joints account for that move.
    fn step(
        &self,
        data: &Data,
        res0: &Residuals,
        free: &[bool; N_JOINTS],
        fixed: &Joints,
    ) -> Joints {
        let p = &self.p;
        let jac = data.jacobian();
        let all_free = free.iter().all(|&f| f);
        let locked_res;
        let res = if all_free {
            res0
        } else {
            let fixed_twist = jac * fixed;
            locked_res = Residuals {
                e_w: res0.e_w - fixed_twist.fixed_rows::<3>(0),
                e_g: res0.e_g,
                e_v: res0.e_v - fixed_twist.fixed_rows::<3>(3),
            };
            &locked_res
        };
        let w = Joints::from_fn(|i, _| if free[i] { 1.0 } else { 0.0 });
        let mut step = Joints::zeros();
        match p.update {
            CtppgUpdate::TaskPriority => {
                let w5 = SVector::<f64, 5>::from_fn(|i, _| w[i + 2]);
                // Orientation on joints 3–7 (girdle columns of J_ω are zero).
                let mut jw: SMatrix<f64, 3, 5> = jac.fixed_view::<3, 5>(0, 2).into_owned();
                let mut jvr: SMatrix<f64, 3, 5> = jac.fixed_view::<3, 5>(3, 2).into_owned();
                if !all_free {
                    for c in 0..5 {
                        if w5[c] == 0.0 {
                            jw.column_mut(c).fill(0.0);
                            jvr.column_mut(c).fill(0.0);
                        }
                    }
                }
                // One factorisation J_ωrᵀ = QR gives the orientation step (undamped when
                // σmin ≥ ε, as DLS is there) and the null-space basis.
                let qr = RowSpaceQr::new(&jw);
                let dr = qr
                    .min_norm_solve(&res.e_w, p.orientation_dls.epsilon)
                    .unwrap_or_else(|| dls::solve(&jw, &res.e_w, &p.orientation_dls).delta);
                // Girdle descent, in the orientation null space exactly.
                let dg = [
                    p.girdle_gain * res.e_g[0] * w[0],
                    p.girdle_gain * res.e_g[1] * w[1],
                ];
                // Null-space basis of J_ωr: last two columns of Q in J_ωrᵀ = QR.
                let mut z = qr.null_space_basis();
                if !all_free {
                    for c in 0..5 {
                        if w5[c] == 0.0 {
                            z.row_mut(c).fill(0.0);
                        }
                    }
                }
                // Position on what is left.
                let jv12 = jac.fixed_view::<3, 2>(3, 0);
                let r = res.e_v - jv12 * nalgebra::Vector2::new(dg[0], dg[1]) - jvr * dr;
                let a: SMatrix<f64, 3, 2> = jvr * z;
                let y = dls::solve(&a, &r, &p.position_dls).delta;
                let dp = z * y;
                step[0] = dg[0];
                step[1] = dg[1];
                for c in 0..5 {
                    step[c + 2] = (dr[c] + dp[c]) * w5[c];
                }
            }
            CtppgUpdate::PaperDescent | CtppgUpdate::PaperPrinted => {
                let sign = if p.update == CtppgUpdate::PaperPrinted {
                    1.0
                } else {
                    -1.0
                };
                let mut jw: SMatrix<f64, 3, 7> = jac.fixed_view::<3, 7>(0, 0).into_owned();
                let mut jv: SMatrix<f64, 3, 7> = jac.fixed_view::<3, 7>(3, 0).into_owned();
                for c in 0..N_JOINTS {
                    if w[c] == 0.0 {
                        jw.column_mut(c).fill(0.0);
                        jv.column_mut(c).fill(0.0);
                    }
                }
                let (jw_pinv, _, _) = dls::pseudo_inverse(&jw, &p.orientation_dls);
                let (jv_pinv, _, _) = dls::pseudo_inverse(&jv, &p.position_dls);
                // ∇H = k_in (θ − θ̂) on joints 1–2; the outer k multiplies; k = k_in·k_out.
                let mut grad = Joints::zeros();
                grad[0] = -res.e_g[0];
                grad[1] = -res.e_g[1];
                let proj = SMatrix::<f64, 7, 7>::identity() - jw_pinv * jw;
                step = jw_pinv * res.e_w + proj * grad * (sign * p.girdle_gain) + jv_pinv * res.e_v;
                step.component_mul_assign(&w);
            }
        }
        p.stop.limit_step(&mut step);
        if all_free { step } else { step + fixed }
    }
}

/// The Householder factorisation `Jᵀ = Q·[R; 0]` of a 3×5 `J` (`Q = H0·H1·H2` orthogonal 5×5,
/// `R` upper-triangular 3×3): from one factorisation, the null-space basis of `J` (the last two
/// columns of `Q`) and, when `J` is well conditioned, its minimum-norm solution
/// `J⁺e = Q·[R⁻ᵀe; 0]` (= `Jᵀ(JJᵀ)⁻¹e`, since `JJᵀ = RᵀR`). Hand-rolled (3 reflectors) because
/// nalgebra's general `QR` plus `q()` was measured to dominate the IK tick.
struct RowSpaceQr {
    /// Unit Householder vectors: `H_k = I − 2·v_k·v_kᵀ`, zero above row `k`.
    v: [SVector<f64, 5>; 3],
    /// `false` where column `k` was already zero (no reflector; `H_k = I`).
    active: [bool; 3],
    /// The upper triangle holds `R` (the strict lower triangle is round-off, unused).
    r: Matrix3<f64>,
}

impl RowSpaceQr {
    fn new(j: &SMatrix<f64, 3, 5>) -> Self {
        let mut a: SMatrix<f64, 5, 3> = j.transpose();
        let mut vs = [SVector::<f64, 5>::zeros(); 3];
        let mut active = [false; 3];
        for k in 0..3 {
            // Householder vector v (zero above row k) with (I − 2vvᵀ/vᵀv) a_k = ∓|a_k| e_k.
            let mut v = SVector::<f64, 5>::zeros();
            for r in k..5 {
                v[r] = a[(r, k)];
            }
            let norm = v.norm();
            if norm <= 1e-300 {
                continue;
            }
            v[k] += norm.copysign(v[k]);
            let vv = v.norm_squared();
            for c in k..3 {
                let s = 2.0 * v.dot(&a.column(c)) / vv;
                for r in k..5 {
                    a[(r, c)] -= s * v[r];
                }
            }
            vs[k] = v / vv.sqrt();
            active[k] = true;
        }
        Self {
            v: vs,
            active,
            r: a.fixed_view::<3, 3>(0, 0).into_owned(),
        }
    }

    /// `Q·x` (apply H2, H1, H0 in turn).
    fn apply_q(&self, mut x: SVector<f64, 5>) -> SVector<f64, 5> {
        for k in (0..3).rev() {
            if self.active[k] {
                let v = &self.v[k];
                x -= v * (2.0 * v.dot(&x));
            }
        }
        x
    }

    /// Orthonormal 5×2 `Z` with `J·Z = 0`: `Q·e3`, `Q·e4`. They are orthogonal to the row
    /// space of `J` whatever its rank (at a rank loss they span only part of the larger null
    /// space).
    fn null_space_basis(&self) -> SMatrix<f64, 5, 2> {
        let mut z = SMatrix::<f64, 5, 2>::zeros();
        for c in 0..2 {
            let mut e = SVector::<f64, 5>::zeros();
            e[3 + c] = 1.0;
            z.set_column(c, &self.apply_q(e));
        }
        z
    }

    /// The minimum-norm solution `J⁺e = Jᵀ(JJᵀ)⁻¹e` — the undamped DLS step — when
    /// `σmin(J) ≥ epsilon` is certified by the bound `σmin(J) = σmin(R) ≥ 1/‖R⁻¹‖_F`; `None`
    /// otherwise (near a singularity, where the caller damps, or for non-finite input).
    fn min_norm_solve(&self, e: &Vector3<f64>, epsilon: f64) -> Option<SVector<f64, 5>> {
        let r = &self.r;
        let (u00, u11, u22) = (1.0 / r[(0, 0)], 1.0 / r[(1, 1)], 1.0 / r[(2, 2)]);
        let u01 = -r[(0, 1)] * u00 * u11;
        let u12 = -r[(1, 2)] * u11 * u22;
        let u02 = (r[(0, 1)] * r[(1, 2)] - r[(0, 2)] * r[(1, 1)]) * u00 * u11 * u22;
        let inv_frobenius_sq =
            u00 * u00 + u11 * u11 + u22 * u22 + u01 * u01 + u12 * u12 + u02 * u02;
        let ratio_sq = inv_frobenius_sq * epsilon * epsilon;
        if !ratio_sq.is_finite() || ratio_sq > 1.0 {
            return None;
        }
        // Rᵀ y = e by forward substitution, then J⁺e = Q [y; 0].
        let y0 = e[0] * u00;
        let y1 = (e[1] - r[(0, 1)] * y0) * u11;
        let y2 = (e[2] - r[(0, 2)] * y0 - r[(1, 2)] * y1) * u22;
        Some(self.apply_q(SVector::<f64, 5>::new(y0, y1, y2, 0.0, 0.0)))
    }
}

/// Orthonormal 5×2 matrix `Z` with `J Z = 0` for a 3×5 `J` (see
/// [`RowSpaceQr::null_space_basis`]).
fn null_space_basis(j: &SMatrix<f64, 3, 5>) -> SMatrix<f64, 5, 2> {
    RowSpaceQr::new(j).null_space_basis()
}

/// The orientation (rows 1–3) block of the Jacobian restricted to joints 3–7 and its smallest
/// singular value — the conditioning of CTPPG's first-priority task at `data`'s last
/// Jacobian (rad/rad). Used to check distances from singularities.
pub fn orientation_sigma_min(data: &Data) -> f64 {
    let jw: SMatrix<f64, 3, 5> = data.jacobian().fixed_view::<3, 5>(0, 2).into_owned();
    dls::sigma_min(&jw)
}

/// Smallest singular value (m/rad) of CTPPG's position subproblem `J_vr·Z` (the linear block
/// on joints 3–7 restricted to the null space of the orientation block) at `data`'s last
/// Jacobian: how well the wrist position can still be corrected with orientation and girdle
/// held.
pub fn position_sigma_min(data: &Data) -> f64 {
    let jac = data.jacobian();
    let jw: SMatrix<f64, 3, 5> = jac.fixed_view::<3, 5>(0, 2).into_owned();
    let jvr: SMatrix<f64, 3, 5> = jac.fixed_view::<3, 5>(3, 2).into_owned();
    dls::sigma_min(&(jvr * null_space_basis(&jw)))
}

/// Smallest singular value (rad/rad) of the three GH axes `[z3 z4 z5]` at `data`'s last FK:
/// 0 at the shoulder singularity (coplanar axes).
pub fn shoulder_sigma_min(data: &Data) -> f64 {
    let z = |j: usize| {
        data.joint_frame(j)
            .map(|f| f.rotation.matrix().column(2).into_owned())
            .unwrap_or_else(Vector3::zeros)
    };
    let m = Matrix3::from_columns(&[z(3), z(4), z(5)]);
    dls::sigma_min(&m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn null_space_basis_is_orthonormal_and_annihilated() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for trial in 0..500 {
            let mut j = SMatrix::<f64, 3, 5>::from_fn(|_, _| rng.random_range(-1.0..1.0));
            if trial % 5 == 0 {
                // Rank 2: third row a combination of the first two.
                let r = j.row(0) * 0.3 - j.row(1) * 1.7;
                j.set_row(2, &r);
            }
            let z = null_space_basis(&j);
            assert!((j * z).amax() < 1e-13, "{}", (j * z).amax());
            assert!((z.transpose() * z - nalgebra::Matrix2::identity()).amax() < 1e-13);
        }
    }
}
