//! A certified surrogate of a 2-input, 2-output MLS-SVR model: a piecewise tensor-product
//! Chebyshev table over a box of the input plane, whose largest deviation from the exact
//! prediction is measured on a dense grid when it is built. The 1 ms controller tick uses it in
//! place of the O(n) kernel sum (n = support vectors) whenever the input lies in the certified
//! box, and the exact path otherwise.
//!
//! **Domain.** A box of the input plane: for the controller ([`SurrogateSettings::girdle`]) the
//! whole range of the humerus angles, φpo ∈ [0, π], φaz ∈ [−3π/4, 5π/4] rad
//! ([`HUMERUS_BOX_RAD`]), so every finite input the tick sees is inside, extrapolation far from
//! the training data included (the certificate compares with the exact model there too). By
//! default otherwise, the bounding box of the support vectors widened on every side by
//! [`SurrogateSettings::margin`] times its width (at least [`SurrogateSettings::min_pad`]).
//!
//! **Table.** The box is cut into `c × c` equal cells; on each cell each output is the
//! degree-7 tensor-product Chebyshev interpolant through the exact predictions at the 8 × 8
//! Chebyshev points of the first kind (64 coefficients per output and cell). Evaluation finds
//! the cell, evaluates T₀…T₇ in each local coordinate and sums 64 products per output: about
//! 150 floating-point operations, whatever n is.
//!
//! **Certificate.** The table is compared with the exact model ([`MlsSvrModel::predict_into`],
//! bit for bit the tick's exact path) on a uniform grid of `G × G` points spanning the box,
//! edges and cell boundaries included, with `G = max(97, 16·c + 1)` (at least 12 grid points per
//! Chebyshev node spacing). The build starts at `c = 1` and doubles `c` up to
//! [`SurrogateSettings::max_cells`] until the largest grid error of every output is at most
//! [`SurrogateSettings::tolerance`]; when no `c` passes there is no surrogate and the caller
//! predicts exactly.
//!
//! **Tolerance.** The default, 5e-7 (output units: rad), is half the 1e-6 rad the controller's
//! girdle targets must keep from the exact prediction. The other half is left for what the grid
//! cannot see. The interpolation error of a degree-7 table is smooth on the scale of the node
//! spacing, and the grid is 12 times finer than that. But the exact prediction is not smooth at
//! the 1e-7 level: it sums n kernel values times weights that, for an ill-conditioned fit, are
//! far larger than the result, so its own rounding noise is about ε·Σᵢ|wᵢ|
//! ([`Certificate::rounding_scale`]). For the shipped model (γ = 2¹⁵, λ = 2⁻¹⁰, Σ|wᵢ| ≈ 1e9)
//! that is 2–3e-7 rad, and the certificate's maximum, about 1.3e-7 rad, is this noise: it does
//! not fall when the table is refined. The tests check the 1e-6 rad bound on finer, offset
//! grids and along the ADL trajectory.

use std::fmt;

use super::MlsSvrModel;

/// Chebyshev points per cell and axis (polynomial degree 7).
pub const NODES: usize = 8;
const COEFFS: usize = NODES * NODES;
/// Smallest certificate grid, points per axis.
pub const MIN_CERTIFICATE_POINTS: usize = 97;
/// Certificate grid points per cell and axis (plus one).
pub const CERTIFICATE_POINTS_PER_CELL: usize = 16;

/// How a surrogate is built; [`Default`] gives the controller's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurrogateSettings {
    /// Largest error allowed on the certificate grid, per output (output units; rad for the
    /// girdle predictor). Default 5e-7.
    pub tolerance: f64,
    /// Widening of the support vectors' bounding box on each side, as a fraction of its width
    /// per axis. Default 0.05.
    pub margin: f64,
    /// Smallest widening on each side (input units; rad for the girdle predictor), so a box of
    /// zero width still has an interior. Default 1e-3.
    pub min_pad: f64,
    /// Most cells per axis tried (powers of two from 1). Default 16.
    pub max_cells: usize,
    /// The box to certify, `(lo, hi)` in input units; `None` (the default): the support
    /// vectors' bounding box widened by `margin` and `min_pad`.
    /// [`SurrogateSettings::girdle`] sets the humerus angles' whole range.
    pub domain: Option<([f64; 2], [f64; 2])>,
}

/// The range of the humerus angles [φpo, φaz] (rad) that `human::angles` produces: φpo in
/// [0, π], φaz in (−3π/4, 5π/4].
pub const HUMERUS_BOX_RAD: ([f64; 2], [f64; 2]) = (
    [0.0, -0.75 * std::f64::consts::PI],
    [std::f64::consts::PI, 1.25 * std::f64::consts::PI],
);

impl SurrogateSettings {
    /// The controller's settings: the defaults over [`HUMERUS_BOX_RAD`], every input the
    /// tick can see (so the exact path only runs for a non-finite input or when the
    /// certificate fails).
    #[must_use]
    pub fn girdle() -> Self {
        Self {
            domain: Some(HUMERUS_BOX_RAD),
            ..Self::default()
        }
    }
}

impl Default for SurrogateSettings {
    fn default() -> Self {
        Self {
            tolerance: 5e-7,
            margin: 0.05,
            min_pad: 1e-3,
            max_cells: 16,
            domain: None,
        }
    }
}

/// What the load-time check measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
    /// Lower corner of the certified box (input units).
    pub lo: [f64; 2],
    /// Upper corner of the certified box (input units).
    pub hi: [f64; 2],
    /// Cells per axis of the accepted table.
    pub cells: usize,
    /// Certificate grid points per axis (G).
    pub grid_points: usize,
    /// Largest |surrogate − exact| on the grid, per output (output units).
    pub max_error: [f64; 2],
    /// The tolerance it was checked against (output units).
    pub tolerance: f64,
    /// Exact predictions the build made (nodes and grids of every level tried).
    pub exact_evaluations: usize,
    /// ε·Σᵢ|wᵢₜ| per output: the scale of the exact prediction's own rounding noise (wᵢₜ the
    /// folded weights of support vector i, output units).
    pub rounding_scale: [f64; 2],
}

/// The certified table (see the module docs). Built by [`CertifiedSurrogate::build`].
#[derive(Clone)]
pub struct CertifiedSurrogate {
    lo: [f64; 2],
    hi: [f64; 2],
    cells: usize,
    /// cells / width, per axis (1 / input unit).
    inv_h: [f64; 2],
    /// Per cell (row-major: cell (i, j) at i·cells + j), per output, the coefficients c_kl at
    /// k·NODES + l of Σ c_kl·T_k(u)·T_l(v).
    coeffs: Vec<[[f64; COEFFS]; 2]>,
    certificate: Certificate,
}

impl fmt::Debug for CertifiedSurrogate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CertifiedSurrogate")
            .field("certificate", &self.certificate)
            .finish_non_exhaustive()
    }
}

/// Chebyshev points of the first kind on [−1, 1].
fn nodes() -> [f64; NODES] {
    std::array::from_fn(|j| (std::f64::consts::PI * (j as f64 + 0.5) / NODES as f64).cos())
}

/// T₀(u)…T₇(u).
#[inline(always)]
fn chebyshev(u: f64) -> [f64; NODES] {
    let mut t = [0.0; NODES];
    t[0] = 1.0;
    t[1] = u;
    let u2 = 2.0 * u;
    for k in 2..NODES {
        t[k] = u2 * t[k - 1] - t[k - 2];
    }
    t
}

fn exact(model: &MlsSvrModel, x: [f64; 2]) -> [f64; 2] {
    let mut out = [0.0; 2];
    model.fast.predict_one(&x, &mut out);
    out
}

/// The bounding box `(lo, hi)` of a 2-input model's support vectors (input units; rad for the
/// girdle predictor's [φpo, φaz]); `None` when the model has not 2 inputs or no support vectors.
#[must_use]
pub fn support_box(model: &MlsSvrModel) -> Option<([f64; 2], [f64; 2])> {
    let sv = model.support_vectors();
    if sv.ncols() != 2 || sv.nrows() == 0 {
        return None;
    }
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for a in 0..2 {
        for &v in sv.column(a).iter() {
            lo[a] = lo[a].min(v);
            hi[a] = hi[a].max(v);
        }
    }
    Some((lo, hi))
}

impl CertifiedSurrogate {
    /// The box [`build`](Self::build) certifies for `model` under `settings`: the settings'
    /// `domain`, else the support vectors' bounding box ([`support_box`]) widened by the margin
    /// (input units).
    #[must_use]
    pub fn domain(model: &MlsSvrModel, settings: &SurrogateSettings) -> ([f64; 2], [f64; 2]) {
        if let Some(d) = settings.domain {
            return d;
        }
        let (mut lo, mut hi) = support_box(model).unwrap_or(([0.0; 2], [0.0; 2]));
        for a in 0..2 {
            let pad = (settings.margin * (hi[a] - lo[a])).max(settings.min_pad);
            lo[a] -= pad;
            hi[a] += pad;
        }
        (lo, hi)
    }

    /// Builds and certifies the table for a 2 → 2 `model` over [`domain`](Self::domain) (see
    /// the module docs). `None` when the model is not 2 → 2, the settings are not finite and
    /// positive, or no table of up to `max_cells` per axis meets the tolerance.
    #[must_use]
    pub fn build(model: &MlsSvrModel, settings: &SurrogateSettings) -> Option<Self> {
        Self::try_build(model, settings).ok().flatten()
    }

    /// [`build`](Self::build), saying why not: `Ok(None)` when the model or the settings do
    /// not qualify, `Err(certificate)` with the finest table's measurement when none meets the
    /// tolerance (its `max_error` covers the whole grid).
    pub fn try_build(
        model: &MlsSvrModel,
        settings: &SurrogateSettings,
    ) -> Result<Option<Self>, Certificate> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if model.dim_in() != 2
            || model.dim_out() != 2
            || !ok(settings.tolerance)
            || !(settings.margin.is_finite() && settings.margin >= 0.0)
            || !ok(settings.min_pad)
            || settings.max_cells == 0
        {
            return Ok(None);
        }
        let (lo, hi) = Self::domain(model, settings);
        if !(lo.iter().chain(&hi).all(|v| v.is_finite()) && lo[0] < hi[0] && lo[1] < hi[1]) {
            return Ok(None);
        }
        let mut rounding_scale = [0.0; 2];
        for blk in model.fast.blocks.chunks_exact(4) {
            for t in 0..2 {
                rounding_scale[t] += blk[2 + t].iter().map(|w| w.abs()).sum::<f64>();
            }
        }
        let rounding_scale = rounding_scale.map(|s| s * f64::EPSILON);
        let mut evaluations = 0;
        let mut cells = 1;
        while cells <= settings.max_cells {
            let mut s = Self::table(model, lo, hi, cells);
            evaluations += cells * cells * COEFFS;
            let last = cells * 2 > settings.max_cells;
            // Early exit on failure, except at the finest level (a full report).
            let stop_at = if last {
                f64::INFINITY
            } else {
                settings.tolerance
            };
            let (max_error, grid_points, n_eval) = s.check(model, stop_at);
            evaluations += n_eval;
            let certificate = Certificate {
                lo,
                hi,
                cells,
                grid_points,
                max_error,
                tolerance: settings.tolerance,
                exact_evaluations: evaluations,
                rounding_scale,
            };
            if max_error.iter().all(|e| *e <= settings.tolerance) {
                s.certificate = certificate;
                return Ok(Some(s));
            }
            if last {
                return Err(certificate);
            }
            cells *= 2;
        }
        Ok(None)
    }

    /// The uncertified table with `cells` per axis.
    fn table(model: &MlsSvrModel, lo: [f64; 2], hi: [f64; 2], cells: usize) -> Self {
        let u = nodes();
        // tk[k][j] = T_k(u_j)·(2/N), halved for k = 0: the discrete Chebyshev transform.
        let tk: [[f64; NODES]; NODES] = std::array::from_fn(|k| {
            std::array::from_fn(|j| {
                let w = if k == 0 { 1.0 } else { 2.0 } / NODES as f64;
                w * chebyshev(u[j])[k]
            })
        });
        let h = [
            (hi[0] - lo[0]) / cells as f64,
            (hi[1] - lo[1]) / cells as f64,
        ];
        let mut coeffs = Vec::with_capacity(cells * cells);
        for ci in 0..cells {
            for cj in 0..cells {
                let (x0, y0) = (lo[0] + ci as f64 * h[0], lo[1] + cj as f64 * h[1]);
                // Values at the nodes: f[t][i][j] at (x_i, y_j).
                let mut f = [[[0.0; NODES]; NODES]; 2];
                for i in 0..NODES {
                    for j in 0..NODES {
                        let x = [
                            x0 + 0.5 * (u[i] + 1.0) * h[0],
                            y0 + 0.5 * (u[j] + 1.0) * h[1],
                        ];
                        let y = exact(model, x);
                        f[0][i][j] = y[0];
                        f[1][i][j] = y[1];
                    }
                }
                let mut c = [[0.0; COEFFS]; 2];
                for t in 0..2 {
                    // Transform along y, then along x.
                    let mut g = [[0.0; NODES]; NODES]; // g[i][l]
                    for i in 0..NODES {
                        for l in 0..NODES {
                            g[i][l] = (0..NODES).map(|j| tk[l][j] * f[t][i][j]).sum();
                        }
                    }
                    for k in 0..NODES {
                        for l in 0..NODES {
                            c[t][k * NODES + l] = (0..NODES).map(|i| tk[k][i] * g[i][l]).sum();
                        }
                    }
                }
                coeffs.push(c);
            }
        }
        Self {
            lo,
            hi,
            cells,
            inv_h: [1.0 / h[0], 1.0 / h[1]],
            coeffs,
            certificate: Certificate {
                lo,
                hi,
                cells,
                grid_points: 0,
                max_error: [f64::INFINITY; 2],
                tolerance: 0.0,
                exact_evaluations: 0,
                rounding_scale: [0.0; 2],
            },
        }
    }

    /// Largest grid error per output, the grid size and the exact evaluations made; stops at
    /// the first point beyond `tolerance`.
    fn check(&self, model: &MlsSvrModel, tolerance: f64) -> ([f64; 2], usize, usize) {
        let g = MIN_CERTIFICATE_POINTS.max(CERTIFICATE_POINTS_PER_CELL * self.cells + 1);
        let mut max_error = [0.0f64; 2];
        let mut n = 0;
        for i in 0..g {
            let x = self.lo[0] + (self.hi[0] - self.lo[0]) * i as f64 / (g - 1) as f64;
            for j in 0..g {
                let y = self.lo[1] + (self.hi[1] - self.lo[1]) * j as f64 / (g - 1) as f64;
                let p = [x.min(self.hi[0]), y.min(self.hi[1])];
                let e = exact(model, p);
                n += 1;
                let s = self.eval_inside(p);
                for t in 0..2 {
                    let d = (s[t] - e[t]).abs();
                    // A NaN difference fails the certificate.
                    max_error[t] = if d.is_nan() {
                        f64::INFINITY
                    } else {
                        max_error[t].max(d)
                    };
                }
                if max_error.iter().any(|v| *v > tolerance) {
                    return (max_error, g, n);
                }
            }
        }
        (max_error, g, n)
    }

    /// What the load-time check measured.
    #[must_use]
    pub fn certificate(&self) -> &Certificate {
        &self.certificate
    }

    /// Whether `x` (input units) lies in the certified box (false for non-finite inputs).
    #[inline]
    #[must_use]
    pub fn contains(&self, x: [f64; 2]) -> bool {
        x[0] >= self.lo[0] && x[0] <= self.hi[0] && x[1] >= self.lo[1] && x[1] <= self.hi[1]
    }

    /// The surrogate prediction at `x` (input units → output units) when `x` lies in the
    /// certified box, else `None` (the caller predicts exactly). No allocation.
    #[inline]
    #[must_use]
    pub fn predict(&self, x: [f64; 2]) -> Option<[f64; 2]> {
        self.contains(x).then(|| self.eval_inside(x))
    }

    #[inline]
    fn eval_inside(&self, x: [f64; 2]) -> [f64; 2] {
        let last = (self.cells - 1) as f64;
        let tx = (x[0] - self.lo[0]) * self.inv_h[0];
        let ty = (x[1] - self.lo[1]) * self.inv_h[1];
        let (fx, fy) = (tx.floor().clamp(0.0, last), ty.floor().clamp(0.0, last));
        let cell = &self.coeffs[fx as usize * self.cells + fy as usize];
        let bx = chebyshev(2.0 * (tx - fx) - 1.0);
        let by = chebyshev(2.0 * (ty - fy) - 1.0);
        let mut out = [0.0; 2];
        for (o, c) in out.iter_mut().zip(cell) {
            let mut acc = 0.0;
            for (k, row) in c.chunks_exact(NODES).enumerate() {
                let mut r = 0.0;
                for (cl, tl) in row.iter().zip(&by) {
                    r += cl * tl;
                }
                acc += bx[k] * r;
            }
            *o = acc;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlssvr::{MlsSvr, synthetic};

    fn model(p: f64) -> MlsSvrModel {
        let d = synthetic::girdle_trials(4, 60, 10.0, 0.002, 3);
        MlsSvr::params()
            .gamma(100.0)
            .lambda(1.0)
            .p(p)
            .fit(&d.x, &d.y)
            .unwrap()
    }

    fn exact_of(m: &MlsSvrModel, x: [f64; 2]) -> [f64; 2] {
        let mut o = [0.0; 2];
        m.predict_into(&x, &mut o).unwrap();
        o
    }

    #[test]
    fn certified_table_meets_its_tolerance_between_the_certificate_grid_points() {
        let m = model(0.5);
        let s = CertifiedSurrogate::build(&m, &SurrogateSettings::default()).expect("certifies");
        let c = *s.certificate();
        println!("{c:?}");
        assert!(c.max_error.iter().all(|e| *e <= c.tolerance));
        // A finer grid offset from the certificate's: within twice the tolerance (the
        // controller's 1e-6 rad).
        let g = 401;
        let mut worst = 0.0f64;
        for i in 0..g {
            for j in 0..g {
                let x = [
                    c.lo[0] + (c.hi[0] - c.lo[0]) * (i as f64 + 0.43) / g as f64,
                    c.lo[1] + (c.hi[1] - c.lo[1]) * (j as f64 + 0.17) / g as f64,
                ];
                let (y, e) = (s.predict(x).unwrap(), exact_of(&m, x));
                worst = worst.max((y[0] - e[0]).abs()).max((y[1] - e[1]).abs());
            }
        }
        println!("worst on the 401x401 grid: {worst:.3e}");
        assert!(worst <= 2.0 * c.tolerance, "{worst}");
    }

    #[test]
    fn outside_the_box_and_for_non_finite_inputs_the_model_predicts_exactly() {
        let m = model(0.5);
        let s = m.girdle_surrogate().expect("certifies");
        let c = *s.certificate();
        let (lo, hi) = CertifiedSurrogate::domain(&m, &SurrogateSettings::girdle());
        assert_eq!((c.lo, c.hi), (lo, hi));
        for x in [
            [c.lo[0] - 1e-9, c.lo[1]],
            [c.hi[0], c.hi[1] + 1e-9],
            [c.hi[0] + 0.3, 0.5 * (c.lo[1] + c.hi[1])],
        ] {
            assert!(s.predict(x).is_none());
            assert_eq!(m.predict_girdle_certified(x).unwrap(), exact_of(&m, x));
        }
        assert!(s.predict([f64::NAN, 0.0]).is_none());
        assert!(
            m.predict_girdle_certified([f64::NAN, 0.0])
                .unwrap()
                .iter()
                .all(|v| v.is_nan())
        );
        // Corners are inside.
        assert!(s.predict(c.lo).is_some() && s.predict(c.hi).is_some());
    }

    #[test]
    fn a_table_that_cannot_meet_the_tolerance_gives_no_surrogate() {
        // A narrow kernel (p = 200 rad⁻²: width ~0.07 rad) is far from degree 7 on one cell.
        let m = model(200.0);
        let settings = SurrogateSettings {
            max_cells: 1,
            ..SurrogateSettings::default()
        };
        assert!(CertifiedSurrogate::build(&m, &settings).is_none());
        // A 3-input model has no girdle surrogate.
        let x = nalgebra::DMatrix::from_fn(20, 3, |i, j| (i * (j + 1)) as f64 * 0.1);
        let y = nalgebra::DMatrix::from_fn(20, 2, |i, j| (i + j) as f64 * 0.01);
        let m3 = MlsSvr::params()
            .fit_matrix(&x, &y, crate::mlssvr::SolverRoute::Cholesky)
            .unwrap();
        assert!(m3.girdle_surrogate().is_none());
    }

    #[test]
    fn clones_share_one_build() {
        let m = model(0.5);
        let c = m.clone();
        let a = m.girdle_surrogate().unwrap() as *const CertifiedSurrogate;
        let b = c.girdle_surrogate().unwrap() as *const CertifiedSurrogate;
        assert_eq!(a, b);
    }
}
