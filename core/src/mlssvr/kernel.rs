//! The RBF kernel `exp(−p·‖x − z‖²)` and the branch-free exponential it is evaluated with.
//!
//! Every kernel value in this crate (training kernel matrices, cross-validation, prediction)
//! goes through [`rbf`], so training and prediction see the same numbers.

// The constants below are kept digit for digit as published (fdlibm e_exp.c).
#![allow(clippy::excessive_precision)]

use nalgebra::DMatrix;

const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// 1.5·2⁵²: adding it rounds a double of magnitude < 2⁵¹ to the nearest integer (ties to even)
/// and leaves that integer in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// ln 2 split Cody–Waite style: `LN2_HI` has trailing zero bits so `k·LN2_HI` is exact for
/// |k| ≤ 2¹¹.
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
// Remez coefficients of the rational form R(r²) used by fdlibm's e_exp.c (public domain),
// with exp(r) = 1 + r + r·c/(2 − c), c = r − r²·(P1 + r²·(P2 + …)) on |r| ≤ ln2/2.
const P1: f64 = 1.666_666_666_666_660_190_37e-1;
const P2: f64 = -2.777_777_777_701_559_338_42e-3;
const P3: f64 = 6.613_756_321_437_934_361_17e-5;
const P4: f64 = -1.653_390_220_546_525_153_90e-6;
const P5: f64 = 4.138_136_797_057_238_460_39e-8;

/// Lower clamp of [`exp_fast`]'s argument: `exp(−708)` ≈ 3.3e−308 is still a normal double.
pub const EXP_FAST_MIN: f64 = -708.0;
/// Upper clamp of [`exp_fast`]'s argument (`exp(709)` ≈ 8.2e307).
pub const EXP_FAST_MAX: f64 = 709.0;

/// Branch-free `eˣ` for `x` in [[`EXP_FAST_MIN`], [`EXP_FAST_MAX`]] (arguments outside are
/// clamped; a NaN argument gives an unspecified finite value). Relative error ≤ 1e−15 against
/// `f64::exp` on that range (tested).
///
/// Cody–Waite range reduction `x = k·ln2 + r`, |r| ≤ ln2/2, a rational approximation of `eʳ`,
/// and `2ᵏ` assembled from its exponent bits. No branches, no table look-ups and no calls, so
/// loops over arrays of arguments vectorise.
#[inline(always)]
#[must_use]
pub fn exp_fast(x: f64) -> f64 {
    let x = x.clamp(EXP_FAST_MIN, EXP_FAST_MAX);
    let t = x * LOG2_E + ROUND_MAGIC;
    let kf = t - ROUND_MAGIC;
    // The integer k sits in the low mantissa bits of t.
    let k = (t.to_bits() as i64).wrapping_sub(ROUND_MAGIC.to_bits() as i64);
    let hi = x - kf * LN2_HI;
    let lo = kf * LN2_LO;
    let r = hi - lo;
    let rr = r * r;
    let c = r - rr * (P1 + rr * (P2 + rr * (P3 + rr * (P4 + rr * P5))));
    let er = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    let scale = f64::from_bits(((k + 1023) as u64) << 52);
    er * scale
}

/// RBF kernel `exp(−p·‖x − z‖²)` between two points of equal dimension (input units; `p` in
/// (input unit)⁻²). The squared distance is summed from differences (not expanded as
/// `x·x + z·z − 2x·z`), so it is never negative.
#[inline(always)]
#[must_use]
pub fn rbf(p: f64, x: &[f64], z: &[f64]) -> f64 {
    let mut d2 = 0.0;
    for (a, b) in x.iter().zip(z) {
        let d = a - b;
        d2 += d * d;
    }
    exp_fast(-p * d2)
}

/// Kernel matrix `K[i, j] = rbf(p, a_i, b_j)` for row sets `a` (n_a×d) and `b` (n_b×d): the
/// same numbers as [`rbf`] (same summation order), filled column by column so the loops
/// vectorise.
#[must_use]
pub fn kernel_matrix(p: f64, a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    debug_assert_eq!(a.ncols(), b.ncols());
    let mut k = DMatrix::<f64>::zeros(a.nrows(), b.nrows());
    for (j, mut col) in k.column_iter_mut().enumerate() {
        for dim in 0..a.ncols() {
            let bj = b[(j, dim)];
            for (v, x) in col.iter_mut().zip(a.column(dim).iter()) {
                let t = x - bj;
                *v += t * t;
            }
        }
        for v in col.iter_mut() {
            *v = exp_fast(-p * *v);
        }
    }
    k
}
