//! Least-squares sphere fit: the algebraic (linear) fit, then the geometric fit
//! `min Σ(|p_i − c| − r)²` by Levenberg–Marquardt started from it, with a coverage figure.

use crate::{Error, Result};
use nalgebra::{Matrix3, Matrix4, SymmetricEigen, Vector3, Vector4};

/// Result of [`fit_sphere`]. All lengths in metres, in the frame of the input points.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SphereFit {
    /// Centre, metres.
    pub centre_m: [f64; 3],
    /// Radius, metres.
    pub radius_m: f64,
    /// RMS geometric residual `sqrt(mean((|p_i − c| − r)²))`, metres.
    pub rms_residual_m: f64,
    /// Coverage of the sphere by the samples (see [`direction_coverage`]), dimensionless in
    /// [0, 1/√3]: ≈0.577 for directions spread over the whole sphere, → 0 for a thin arc or a
    /// tiny cap (then the centre is poorly determined along the cap's normal).
    pub coverage: f64,
    /// Number of points used.
    pub n_points: usize,
    /// Levenberg–Marquardt iterations taken by the geometric refinement.
    pub iterations: usize,
}

impl SphereFit {
    /// The centre as a vector, metres.
    pub fn centre(&self) -> Vector3<f64> {
        Vector3::from(self.centre_m)
    }

    /// RMS geometric residual `sqrt(mean((|p_i − c| − r)²))` of other `points` (same frame
    /// and unit as the fit, metres) about this sphere: how well a subset, e.g. one take of a
    /// pooled fit, agrees with it. NaN for no points.
    pub fn rms_residual_of(&self, points: &[Vector3<f64>]) -> f64 {
        let c = self.centre();
        let ss: f64 = points
            .iter()
            .map(|p| ((p - c).norm() - self.radius_m).powi(2))
            .sum();
        (ss / points.len() as f64).sqrt()
    }
}

/// Smallest number of points either fit accepts.
pub const MIN_SPHERE_POINTS: usize = 4;

fn check_points(points: &[Vector3<f64>]) -> Result<()> {
    if points.len() < MIN_SPHERE_POINTS {
        return Err(Error::NotEnoughSamples {
            what: "sphere fit".into(),
            got: points.len(),
            needed: MIN_SPHERE_POINTS,
        });
    }
    if let Some((i, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
    {
        return Err(Error::InvalidInput {
            field: format!("sphere point {i}"),
            value: format!("{:?}", p.as_slice()),
            reason: "points must be finite (filter missing samples first)".into(),
        });
    }
    Ok(())
}

fn mean(points: &[Vector3<f64>]) -> Vector3<f64> {
    points.iter().sum::<Vector3<f64>>() / points.len() as f64
}

/// Algebraic sphere fit: least squares on `|p|² = 2 c·p + k` (k = r² − |c|²), solved on points
/// centred at their mean for conditioning. Returns `(centre_m, radius_m)`.
///
/// Errors: fewer than [`MIN_SPHERE_POINTS`], non-finite points, or coplanar/collinear points
/// ([`Error::SphereFitFailed`]).
pub fn fit_sphere_algebraic(points: &[Vector3<f64>]) -> Result<(Vector3<f64>, f64)> {
    check_points(points)?;
    let m = mean(points);
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    for p in points {
        let q = p - m;
        let row = Vector4::new(2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0);
        ata += row * row.transpose();
        atb += row * q.norm_squared();
    }
    let fail = |reason: &str| Error::SphereFitFailed {
        n_points: points.len(),
        reason: reason.into(),
    };
    // Reject (near-)coplanar samples: the smallest eigenvalue of the 3×3 scatter block is the
    // spread along the best-fit plane's normal.
    let scatter = ata.fixed_view::<3, 3>(0, 0).into_owned() / (4.0 * points.len() as f64);
    let eig = SymmetricEigen::new(scatter);
    let spread = eig.eigenvalues.min().max(0.0).sqrt();
    let size = eig.eigenvalues.max().max(0.0).sqrt();
    if spread.is_nan() || spread <= 1e-9 * size.max(1e-12) {
        return Err(fail("points are coplanar (no curvature to fit)"));
    }
    let sol = ata
        .cholesky()
        .map(|c| c.solve(&atb))
        .ok_or_else(|| fail("singular normal equations"))?;
    let cq = Vector3::new(sol[0], sol[1], sol[2]);
    let r2 = sol[3] + cq.norm_squared();
    if r2.is_nan() || r2 <= 0.0 || !r2.is_finite() {
        return Err(fail("non-positive squared radius"));
    }
    Ok((cq + m, r2.sqrt()))
}

/// Coverage of a sphere by points: the smallest singular value of the matrix of centred unit
/// directions `d_i − mean(d)` (`d_i` = unit(p_i − centre)), divided by √n — i.e. the RMS
/// spread of the directions along their least-spread axis. Dimensionless in [0, 1/√3].
/// For a uniform cap of half-angle α (small) it is ≈ α²/7.
pub fn direction_coverage(points: &[Vector3<f64>], centre_m: Vector3<f64>) -> f64 {
    let dirs: Vec<Vector3<f64>> = points
        .iter()
        .filter_map(|p| (p - centre_m).try_normalize(0.0))
        .collect();
    if dirs.len() < 2 {
        return 0.0;
    }
    let md = mean(&dirs);
    let mut cov = Matrix3::<f64>::zeros();
    for d in &dirs {
        let q = d - md;
        cov += q * q.transpose();
    }
    cov /= dirs.len() as f64;
    SymmetricEigen::new(cov).eigenvalues.min().max(0.0).sqrt()
}

/// Maximum Levenberg–Marquardt iterations of [`fit_sphere`].
pub const MAX_SPHERE_ITERATIONS: usize = 200;

/// Geometric least-squares sphere fit (`min Σ(|p_i − c| − r)²`), Levenberg–Marquardt on
/// (c, r) started from [`fit_sphere_algebraic`]; stops when the step is below 1e-13 of the
/// radius (or after [`MAX_SPHERE_ITERATIONS`]). Points in any one frame, metres.
pub fn fit_sphere(points: &[Vector3<f64>]) -> Result<SphereFit> {
    let (c0, r0) = fit_sphere_algebraic(points)?;
    let m = mean(points);
    // Work relative to the mean for conditioning.
    let pts: Vec<Vector3<f64>> = points.iter().map(|p| p - m).collect();
    let cost_of = |c: &Vector3<f64>, r: f64| -> f64 {
        pts.iter().map(|p| ((p - c).norm() - r).powi(2)).sum()
    };
    let mut c = c0 - m;
    let mut r = r0;
    let mut cost = cost_of(&c, r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for it in 1..=MAX_SPHERE_ITERATIONS {
        iterations = it;
        let mut jtj = Matrix4::<f64>::zeros();
        let mut jtr = Vector4::<f64>::zeros();
        for p in &pts {
            let d = p - c;
            let n = d.norm();
            if n == 0.0 {
                continue;
            }
            let res = n - r;
            let j = Vector4::new(-d.x / n, -d.y / n, -d.z / n, -1.0);
            jtj += j * j.transpose();
            jtr += j * res;
        }
        let mut accepted = false;
        let mut step_norm = 0.0;
        for _ in 0..30 {
            let mut a = jtj;
            for k in 0..4 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|ch| ch.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let cn = c + Vector3::new(step[0], step[1], step[2]);
            let rn = r + step[3];
            let new_cost = cost_of(&cn, rn);
            if new_cost <= cost {
                c = cn;
                r = rn;
                cost = new_cost;
                lambda = (lambda * 0.1).max(1e-12);
                accepted = true;
                step_norm = step.norm();
                break;
            }
            lambda *= 10.0;
        }
        if !accepted || step_norm <= 1e-13 * r.abs().max(1e-3) {
            break;
        }
    }
    if !c.iter().all(|v| v.is_finite()) || r.is_nan() || r <= 0.0 {
        return Err(Error::SphereFitFailed {
            n_points: points.len(),
            reason: format!("geometric refinement diverged (radius {r})"),
        });
    }
    let centre = c + m;
    Ok(SphereFit {
        centre_m: centre.into(),
        radius_m: r,
        rms_residual_m: (cost / pts.len() as f64).sqrt(),
        coverage: direction_coverage(points, centre),
        n_points: points.len(),
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn cap(
        n: usize,
        half_angle: f64,
        c: Vector3<f64>,
        r: f64,
        noise: f64,
        seed: u64,
    ) -> Vec<Vector3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                // uniform on the cap around +Z (area-uniform polar angle)
                let u: f64 = rng.random();
                let th = (1.0 - u * (1.0 - half_angle.cos())).acos();
                let ph = rng.random::<f64>() * std::f64::consts::TAU;
                let d = Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                let e = Vector3::new(rng.random(), rng.random(), rng.random()) * 2.0
                    - Vector3::repeat(1.0);
                c + d * r + e * noise
            })
            .collect()
    }

    #[test]
    fn a_shifted_subset_has_a_larger_residual_about_the_pooled_sphere() {
        let c = Vector3::new(0.0, 0.0, 0.0);
        let a = cap(300, 1.2, c, 0.25, 0.001, 1);
        let fit = fit_sphere(&a).unwrap();
        let same = cap(100, 1.2, c, 0.25, 0.001, 2);
        let moved = cap(100, 1.2, c + Vector3::new(0.0, 0.0, 0.03), 0.25, 0.001, 3);
        let rms_same = fit.rms_residual_of(&same);
        let rms_moved = fit.rms_residual_of(&moved);
        assert!(rms_same < 0.0015, "{rms_same}");
        assert!(rms_moved > 0.01, "{rms_moved}");
        assert!(fit.rms_residual_of(&[]).is_nan());
    }

    #[test]
    fn exact_points_give_exact_sphere() {
        let c = Vector3::new(0.01, -0.02, 0.03);
        let pts = cap(200, 0.8, c, 0.17, 0.0, 1);
        let f = fit_sphere(&pts).unwrap();
        assert!((f.centre() - c).norm() < 1e-12, "{:?}", f);
        assert!((f.radius_m - 0.17).abs() < 1e-12);
        assert!(f.rms_residual_m < 1e-12);
    }

    #[test]
    fn noisy_cap_geometric_beats_or_matches_algebraic_and_is_close() {
        let c = Vector3::new(-0.005, -0.005, 0.03);
        let pts = cap(2000, 0.6, c, 0.165, 0.002, 7);
        let (ca, _) = fit_sphere_algebraic(&pts).unwrap();
        let f = fit_sphere(&pts).unwrap();
        let geo_cost: f64 = pts
            .iter()
            .map(|p| ((p - f.centre()).norm() - f.radius_m).powi(2))
            .sum();
        let alg_r = pts.iter().map(|p| (p - ca).norm()).sum::<f64>() / pts.len() as f64;
        let alg_cost: f64 = pts.iter().map(|p| ((p - ca).norm() - alg_r).powi(2)).sum();
        assert!(geo_cost <= alg_cost * (1.0 + 1e-12));
        assert!(
            (f.centre() - c).norm() < 0.01,
            "centre off by {}",
            (f.centre() - c).norm()
        );
        assert!((f.radius_m - 0.165).abs() < 0.01);
        // uniform noise in a ±2 mm cube: per-axis std 1.15 mm → radial RMS ≈ 1.15 mm
        assert!(
            f.rms_residual_m > 0.0008 && f.rms_residual_m < 0.0016,
            "{}",
            f.rms_residual_m
        );
    }

    #[test]
    fn coverage_orders_caps_and_full_sphere() {
        let c = Vector3::zeros();
        let small = fit_sphere(&cap(500, 0.2, c, 0.2, 0.0, 3)).unwrap().coverage;
        let large = fit_sphere(&cap(500, 1.0, c, 0.2, 0.0, 3)).unwrap().coverage;
        let full = direction_coverage(&cap(5000, std::f64::consts::PI, c, 0.2, 0.0, 3), c);
        assert!(small < large && large < full, "{small} {large} {full}");
        assert!((small - 0.2f64.powi(2) / 7.0).abs() < 0.002, "{small}");
        assert!((full - 1.0 / 3f64.sqrt()).abs() < 0.02, "{full}");
    }

    #[test]
    fn coplanar_and_short_inputs_are_errors() {
        let ring: Vec<_> = (0..20)
            .map(|i| {
                let a = i as f64 * 0.3;
                Vector3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        assert!(matches!(
            fit_sphere(&ring),
            Err(Error::SphereFitFailed { .. })
        ));
        assert!(matches!(
            fit_sphere(&ring[..3]),
            Err(Error::NotEnoughSamples { .. })
        ));
        let mut bad = cap(10, 0.5, Vector3::zeros(), 0.2, 0.0, 1);
        bad[4].y = f64::NAN;
        assert!(matches!(fit_sphere(&bad), Err(Error::InvalidInput { .. })));
    }
}
