//! Butterworth low-pass design, zero-phase `filtfilt` and a causal streaming filter.
//!
//! - [`Butterworth::low_pass`] equals `scipy.signal.butter(order, cutoff_hz, fs=sample_rate_hz)`
//!   (analog prototype poles, `lp2lp_zpk` with the bilinear pre-warp, `bilinear_zpk`,
//!   `zpk2tf`), checked to ≤ 1e−12 against committed scipy vectors.
//! - [`filtfilt`] equals `scipy.signal.filtfilt(b, a, x)` with its defaults: odd extension of
//!   padlen = 3·max(len(a), len(b)) samples at each end, `lfilter_zi`-scaled initial
//!   conditions, forward then backward pass. Offline only (CONVENTIONS erratum 7): it needs
//!   the future.
//! - [`StreamingFilter`] is the causal form for the FMU: one sample at a time, preallocated,
//!   resettable, with a serialisable state; it has the filter's phase lag (no zero-phase).

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Transfer-function coefficients of a digital Butterworth low-pass filter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Butterworth {
    /// Filter order (number of poles).
    pub order: usize,
    /// −3 dB cutoff frequency (Hz).
    pub cutoff_hz: f64,
    /// Sample rate (Hz).
    pub sample_rate_hz: f64,
    /// Numerator coefficients b (order + 1), `a[0] = 1` normalisation.
    pub b: Vec<f64>,
    /// Denominator coefficients a (order + 1), `a[0] = 1`.
    pub a: Vec<f64>,
}

/// Polynomial with the given roots, highest power first (numpy.poly's convolution order).
fn poly(roots: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, v) in c.iter().enumerate() {
            next[i] += v;
            next[i + 1] -= v * r;
        }
        c = next;
    }
    c
}

impl Butterworth {
    /// Largest supported order.
    pub const MAX_ORDER: usize = 12;

    /// Designs a low-pass Butterworth filter as `scipy.signal.butter(order, cutoff_hz,
    /// btype='low', fs=sample_rate_hz)`.
    ///
    /// # Errors
    /// [`Error::InvalidHyperParameter`] when `order` is not in 1..=[`MAX_ORDER`](Self::MAX_ORDER),
    /// the sample rate is not finite and > 0, or the cutoff is not in (0, fs/2).
    pub fn low_pass(order: usize, cutoff_hz: f64, sample_rate_hz: f64) -> Result<Self> {
        if !(1..=Self::MAX_ORDER).contains(&order) {
            return Err(Error::InvalidHyperParameter {
                name: "order",
                value: order as f64,
                reason: "must be in 1..=12",
            });
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(Error::InvalidHyperParameter {
                name: "sample_rate_hz",
                value: sample_rate_hz,
                reason: "must be finite and > 0",
            });
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < sample_rate_hz / 2.0) {
            return Err(Error::InvalidHyperParameter {
                name: "cutoff_hz",
                value: cutoff_hz,
                reason: "must be in (0, sample_rate_hz / 2)",
            });
        }
        let n = order as f64;
        // Normalised frequency (Nyquist = 1) and the bilinear pre-warp with fs = 2.
        let wn = 2.0 * cutoff_hz / sample_rate_hz;
        let fs = 2.0;
        let warped = 2.0 * fs * (std::f64::consts::PI * wn / fs).tan();
        // Analog prototype poles −exp(jπm/(2N)), m = −N+1, −N+3, …, N−1, scaled by `warped`.
        let poles: Vec<Complex<f64>> = (0..order)
            .map(|i| {
                let m = -(n - 1.0) + 2.0 * i as f64;
                let e = Complex::new(0.0, std::f64::consts::PI * m / (2.0 * n)).exp();
                -e * warped
            })
            .collect();
        let k_lp = warped.powi(order as i32);
        let fs2 = 2.0 * fs;
        let pz: Vec<Complex<f64>> = poles.iter().map(|p| (fs2 + p) / (fs2 - p)).collect();
        let prod = poles
            .iter()
            .fold(Complex::new(1.0, 0.0), |acc, p| acc * (fs2 - p));
        let k = k_lp * (Complex::new(1.0, 0.0) / prod).re;
        let zeros = vec![Complex::new(-1.0, 0.0); order];
        let b = poly(&zeros).iter().map(|c| k * c.re).collect();
        let a = poly(&pz).iter().map(|c| c.re).collect();
        Ok(Self {
            order,
            cutoff_hz,
            sample_rate_hz,
            b,
            a,
        })
    }

    /// Zero-phase filtering of `x` with this filter (see [`filtfilt`]).
    ///
    /// # Errors
    /// As [`filtfilt`].
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>> {
        filtfilt(&self.b, &self.a, x)
    }

    /// A causal streaming form of this filter, state zeroed.
    ///
    /// # Errors
    /// As [`StreamingFilter::new`] (not for a designed filter).
    pub fn streaming(&self) -> Result<StreamingFilter> {
        StreamingFilter::new(&self.b, &self.a)
    }
}

/// Normalises (b, a) by a[0] and pads both to the same length.
fn normalise(b: &[f64], a: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
    if b.is_empty() || a.is_empty() {
        return Err(Error::InvalidInput {
            field: "b/a".into(),
            value: format!("{} / {} coefficients", b.len(), a.len()),
            reason: "need at least one coefficient each".into(),
        });
    }
    if let Some(v) = b.iter().chain(a).find(|v| !v.is_finite()) {
        return Err(Error::InvalidInput {
            field: "b/a".into(),
            value: v.to_string(),
            reason: "coefficients must be finite".into(),
        });
    }
    if a[0] == 0.0 {
        return Err(Error::InvalidInput {
            field: "a[0]".into(),
            value: "0".into(),
            reason: "leading denominator coefficient must be non-zero".into(),
        });
    }
    let n = a.len().max(b.len());
    let mut bb: Vec<f64> = b.iter().map(|v| v / a[0]).collect();
    let mut aa: Vec<f64> = a.iter().map(|v| v / a[0]).collect();
    bb.resize(n, 0.0);
    aa.resize(n, 0.0);
    Ok((bb, aa))
}

/// One step of the direct form II transposed filter (as `scipy.signal.lfilter`); `b`, `a`
/// normalised and of equal length n, `z` of length n − 1.
#[inline]
fn lfilter_step(b: &[f64], a: &[f64], z: &mut [f64], x: f64) -> f64 {
    let n = b.len();
    if n == 1 {
        return b[0] * x;
    }
    let y = z[0] + b[0] * x;
    for i in 0..n - 2 {
        z[i] = z[i + 1] + x * b[i + 1] - y * a[i + 1];
    }
    z[n - 2] = x * b[n - 1] - y * a[n - 1];
    y
}

/// Steady-state initial conditions for a unit step, as `scipy.signal.lfilter_zi`: solves
/// `(I − companion(a)ᵀ)·zi = b[1:] − a[1:]·b[0]` by LU with partial pivoting. Inputs
/// normalised, equal lengths.
fn lfilter_zi(b: &[f64], a: &[f64]) -> Result<Vec<f64>> {
    let n = b.len();
    if n == 1 {
        return Ok(Vec::new());
    }
    let k = n - 1;
    // companion(a) has first row −a[1:] and ones on the subdiagonal, so its transpose has
    // first column −a[1:] and ones on the superdiagonal.
    let m = DMatrix::from_fn(k, k, |i, j| {
        let eye = if i == j { 1.0 } else { 0.0 };
        let first_col = if j == 0 { -a[i + 1] } else { 0.0 };
        let superdiag = if j == i + 1 { 1.0 } else { 0.0 };
        eye - first_col - superdiag
    });
    let rhs = DVector::from_fn(k, |i, _| b[i + 1] - a[i + 1] * b[0]);
    m.lu()
        .solve(&rhs)
        .map(|v| v.iter().copied().collect())
        .ok_or(Error::InvalidInput {
            field: "a".into(),
            value: format!("{a:?}"),
            reason: "lfilter_zi system is singular (filter has a pole at z = 1)".into(),
        })
}

/// Zero-phase forward–backward filtering, equal to `scipy.signal.filtfilt(b, a, x)` with its
/// defaults (padtype 'odd', padlen = 3·max(len(a), len(b)), method 'pad'). `x` is a uniformly
/// sampled signal (any unit; the output has the same unit and length).
///
/// # Errors
/// [`Error::SignalTooShort`] when `x.len() ≤ padlen` (as scipy), [`Error::InvalidInput`] for
/// non-finite samples or coefficients.
pub fn filtfilt(b: &[f64], a: &[f64], x: &[f64]) -> Result<Vec<f64>> {
    let padlen = 3 * a.len().max(b.len());
    let (b, a) = normalise(b, a)?;
    if x.len() <= padlen {
        return Err(Error::SignalTooShort {
            len: x.len(),
            padlen,
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidInput {
            field: format!("x[{i}]"),
            value: x[i].to_string(),
            reason: "filtfilt needs finite samples (split the signal at gaps)".into(),
        });
    }
    let zi = lfilter_zi(&b, &a)?;
    let n = x.len();
    let mut ext = Vec::with_capacity(n + 2 * padlen);
    ext.extend((1..=padlen).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=padlen).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    let run = |signal: &mut [f64]| {
        let x0 = signal[0];
        let mut z: Vec<f64> = zi.iter().map(|v| v * x0).collect();
        for s in signal.iter_mut() {
            *s = lfilter_step(&b, &a, &mut z, *s);
        }
    };
    run(&mut ext);
    ext.reverse();
    run(&mut ext);
    ext.reverse();
    Ok(ext[padlen..padlen + n].to_vec())
}

/// Serialisable state of a [`StreamingFilter`] (the direct form II transposed delay line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StreamingFilterState {
    /// Delay-line values (signal unit), length max(len(a), len(b)) − 1.
    pub z: Vec<f64>,
}

/// Causal IIR filter processing one sample at a time (direct form II transposed, as
/// `scipy.signal.lfilter`). Allocates only at construction; [`step`](Self::step) never
/// allocates. Serialisable as a whole (coefficients and state). `clone_from` onto a filter of
/// the same order reuses its buffers (no allocation).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct StreamingFilter {
    b: Vec<f64>,
    a: Vec<f64>,
    zi: Vec<f64>,
    z: Vec<f64>,
}

impl Clone for StreamingFilter {
    fn clone(&self) -> Self {
        Self {
            b: self.b.clone(),
            a: self.a.clone(),
            zi: self.zi.clone(),
            z: self.z.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.b.clone_from(&source.b);
        self.a.clone_from(&source.a);
        self.zi.clone_from(&source.zi);
        self.z.clone_from(&source.z);
    }
}

impl StreamingFilter {
    /// A filter from transfer-function coefficients (normalised by `a[0]`), state zeroed.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for empty or non-finite coefficients or `a[0] = 0`.
    pub fn new(b: &[f64], a: &[f64]) -> Result<Self> {
        let (b, a) = normalise(b, a)?;
        let zi = lfilter_zi(&b, &a)?;
        let z = vec![0.0; zi.len()];
        Ok(Self { b, a, zi, z })
    }

    /// Filters one sample (signal unit) and returns the output sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        lfilter_step(&self.b, &self.a, &mut self.z, x)
    }

    /// Zeroes the state (the output then starts from 0, with the step response).
    pub fn reset(&mut self) {
        self.z.fill(0.0);
    }

    /// Sets the steady state of a constant input `x0`, so that feeding `x0` outputs `x0`
    /// (`lfilter_zi·x0`; no start-up transient).
    pub fn reset_to(&mut self, x0: f64) {
        for (z, zi) in self.z.iter_mut().zip(&self.zi) {
            *z = zi * x0;
        }
    }

    /// A copy of the current state.
    #[must_use]
    pub fn state(&self) -> StreamingFilterState {
        StreamingFilterState { z: self.z.clone() }
    }

    /// Restores a state saved by [`state`](Self::state) (no allocation).
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when the state length differs; [`Error::InvalidInput`] for a
    /// non-finite value.
    pub fn set_state(&mut self, state: &StreamingFilterState) -> Result<()> {
        if state.z.len() != self.z.len() {
            return Err(Error::ShapeMismatch {
                field: "filter state z".into(),
                expected: self.z.len().to_string(),
                found: state.z.len().to_string(),
            });
        }
        if let Some(v) = state.z.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidInput {
                field: "filter state z".into(),
                value: v.to_string(),
                reason: "must be finite".into(),
            });
        }
        self.z.copy_from_slice(&state.z);
        Ok(())
    }
}
