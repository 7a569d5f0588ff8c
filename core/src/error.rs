//! The crate's one error type.

/// Result alias for `freexo-core`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every error `freexo-core` returns. Messages name the field and the offending value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    // --- model / kinematics / IK (issue 2) ---
    /// A kinematic model file could not be parsed (TOML syntax, missing or unknown key).
    #[error("kinematic model file: {message}")]
    ModelParse {
        /// The parser's message (names the key and line).
        message: String,
    },
    /// A kinematic model field holds an invalid value.
    #[error("kinematic model field `{field}` = {value}: {reason}")]
    InvalidModel {
        /// Dotted field path, e.g. `joint[3].upper_rad`.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// What was expected.
        reason: String,
    },
    /// An IK parameter failed its check (`…Params::check`).
    #[error("invalid IK parameter `{param}` = {value}: {reason}")]
    InvalidIkParam {
        /// Parameter name.
        param: &'static str,
        /// The offending value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// The IK did not reach its tolerances (see `ik::IkSolution::require_converged`).
    #[error(
        "IK not converged ({termination}) after {iterations} iterations: orientation error {orientation_error_rad} rad, girdle error {girdle_error_rad} rad, position error {position_error_m} m"
    )]
    IkNotConverged {
        /// The termination reason, formatted.
        termination: String,
        /// Iterations performed.
        iterations: u32,
        /// Remaining orientation error (rotation-vector norm), rad.
        orientation_error_rad: f64,
        /// Largest remaining girdle joint error |θi − θ̂i|, rad.
        girdle_error_rad: f64,
        /// Remaining wrist-centre position error norm, m.
        position_error_m: f64,
    },

    // --- MLS-SVR / polynomial / filters / metrics (issue 3) ---
    /// A hyper-parameter (MLS-SVR γ, λ, p; filter order or cutoff) was NaN, infinite or out of range.
    #[error("invalid hyper-parameter `{name}` = {value}: {reason}")]
    InvalidHyperParameter {
        /// Name of the hyper-parameter (`gamma`, `lambda`, `p`, `cutoff_hz`, ...).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// Two arrays that must agree in shape do not.
    #[error("shape mismatch in `{field}`: expected {expected}, found {found}")]
    ShapeMismatch {
        /// Name of the argument or model field.
        field: String,
        /// The expected shape or length, formatted.
        expected: String,
        /// The shape or length found, formatted.
        found: String,
    },
    /// A zero-phase filter needs more samples than the signal has.
    #[error("signal of {len} samples is too short for filtfilt: needs more than padlen = {padlen}")]
    SignalTooShort {
        /// Number of samples in the signal.
        len: usize,
        /// Padding length required on each side (3·max(len(a), len(b)) by default).
        padlen: usize,
    },
    /// The MLS-SVR linear system could not be solved (not positive definite even after fallback).
    #[error("MLS-SVR solve failed ({route}) with condition estimate {condition_estimate:e}")]
    SolveFailed {
        /// Which route failed (`eigen`, `cholesky`, `dense`).
        route: &'static str,
        /// Estimated 2-norm condition number of the system matrix.
        condition_estimate: f64,
    },
    /// A serialised model has an unsupported format version.
    #[error("model format version {found} is not supported (this build reads version {supported})")]
    UnsupportedModelVersion {
        /// The version found in the document.
        found: u32,
        /// The version this build reads and writes.
        supported: u32,
    },
    /// A serialised model could not be parsed or is inconsistent.
    #[error("invalid model document at `{field}`: {reason}")]
    ModelFormat {
        /// The field (JSON path) at fault.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Cross-validation could not be set up (too few samples or groups for the fold scheme).
    #[error("cross-validation scheme `{scheme}`: {reason}")]
    InvalidFolds {
        /// The fold scheme, formatted.
        scheme: String,
        /// What is wrong (numbers included).
        reason: String,
    },

    // --- human kinematics (issue 5) ---
    /// Landmarks too close together (or collinear) to define a frame or a direction.
    #[error("degenerate geometry for {what}: {value_m:.3e} m (needs > {min_m:.3e} m)")]
    DegenerateGeometry {
        /// What was being built, e.g. `"thorax Y axis (mid(IJ,C7) − mid(PX,T8))"`.
        what: String,
        /// The offending length (or cross-product norm), metres.
        value_m: f64,
        /// The smallest accepted value, metres.
        min_m: f64,
    },
    /// Too few usable samples for an estimate.
    #[error("not enough samples for {what}: {got} (needs ≥ {needed})")]
    NotEnoughSamples {
        /// What was being estimated.
        what: String,
        /// Usable samples found.
        got: usize,
        /// Samples required.
        needed: usize,
    },
    /// The sphere fit could not produce a finite centre (coplanar points, no convergence).
    #[error("sphere fit over {n_points} points failed: {reason}")]
    SphereFitFailed {
        /// Number of points given to the fit.
        n_points: usize,
        /// Why.
        reason: String,
    },
    /// An input value was not finite or out of its documented domain.
    #[error("invalid input `{field}` = {value}: {reason}")]
    InvalidInput {
        /// Name of the field or argument.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// What was expected.
        reason: String,
    },

    // --- plant (issue 15) ---
    /// The plant's integration left the finite numbers (a too coarse sub-step or a
    /// pathological command); the plant state is unchanged.
    #[error(
        "plant diverged at t = {time_s} s: {quantity} of joint {joint} = {value} (lower substep_s or end_stop_stiffness_n_m_per_rad)"
    )]
    PlantDiverged {
        /// Simulated time at the end of the failed step, s.
        time_s: f64,
        /// Which output (`theta_rad`, `velocity_rad_s`, `torque_n_m`).
        quantity: &'static str,
        /// Joint number, 1..=7.
        joint: usize,
        /// The non-finite value.
        value: f64,
    },
}
