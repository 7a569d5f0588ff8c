//! The shoulder-girdle rotation centre `Oc`, per `CONVENTIONS.md`: the centre of the sphere
//! fitted (geometric least squares) to the GH trajectory in the thorax frame, **once per
//! subject and session** (on the calibration trial when there is one, otherwise on all the
//! session's trials pooled — the caller chooses the samples); SC's mean position when the fit
//! is too poorly conditioned and SC exists; or a user-given value.

use super::sphere::{SphereFit, fit_sphere};
use crate::{Error, Result};
use nalgebra::Vector3;

/// Acceptance rules for a fitted `Oc`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OcOptions {
    /// Smallest accepted [`SphereFit::coverage`] (dimensionless); below it the SC fallback is
    /// used when SC exists. Default 0.01 (a uniform cap of half-angle ≈ 0.26 rad ≈ 15°).
    pub min_coverage: f64,
    /// Accepted radius range of the fit, metres. Default 0.05–0.35 m (adult girdle ≈ 0.15–0.2 m).
    pub radius_range_m: (f64, f64),
    /// Fewest GH samples for a fit. Default 30.
    pub min_points: usize,
    /// Largest accepted median distance between the fit's centre and the SC marker, metres
    /// (when SC exists). Default 0.04 m. `Oc` models the sternoclavicular joint, whose centre
    /// lies under the SC skin marker. Issue 31 measured |Oc − SC| of 1–20 mm in the clean
    /// sessions of both bioptim_exo subjects, and 100.7 mm for a pooled fit of takes that
    /// disagree; the synthetic demo sessions' fits lie 22–24 mm from SC. 0.04 m is twice the
    /// largest clean value.
    pub max_sc_distance_m: f64,
}

impl Default for OcOptions {
    fn default() -> Self {
        Self {
            min_coverage: 0.01,
            radius_range_m: (0.05, 0.35),
            min_points: 30,
            max_sc_distance_m: 0.04,
        }
    }
}

/// How `Oc` was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OcSource {
    /// Geometric sphere fit of GH in the thorax frame, accepted by [`OcOptions`].
    SphereFit,
    /// Sphere fit kept although it failed an [`OcOptions`] rule, because no SC marker exists
    /// (see [`OcEstimate::warnings`]).
    SphereFitUnchecked,
    /// The SC marker's mean thorax-frame position (fit rejected; reason in the warnings).
    ScFallback,
    /// Given by the user.
    Explicit,
    /// The kinematic model's default `Oc`, set by the caller (the angles stage) when the fit
    /// is rejected or fails and no SC marker exists (reasons in [`OcEstimate::warnings`]).
    /// [`estimate_oc`] never returns it.
    ModelDefault,
}

/// An `Oc` estimate with everything the output metadata records. Thorax frame, metres.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OcEstimate {
    /// `Oc` in the thorax frame (mirrored for a left arm), metres.
    pub oc_m: [f64; 3],
    /// Girdle radius `r_cs`: the fitted radius when [`OcSource::SphereFit`], otherwise the
    /// median of |GH − Oc| over the samples, metres.
    pub r_cs_m: f64,
    /// How it was obtained.
    pub source: OcSource,
    /// The sphere fit, when one was attempted and succeeded.
    pub fit: Option<SphereFit>,
    /// Median over frames of |Oc − SC|, metres, when SC samples were given.
    pub sc_distance_median_m: Option<f64>,
    /// Why a fit was rejected or kept unchecked, each reason with its numbers (e.g.
    /// `coverage 0.0002 < 0.0100`): data for the caller, which decides how to report it.
    pub warnings: Vec<String>,
}

impl OcEstimate {
    /// `Oc` as a vector, metres (thorax frame).
    pub fn oc(&self) -> Vector3<f64> {
        Vector3::from(self.oc_m)
    }
}

/// Median of a non-empty slice (NaN-free), by sorting a copy.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Estimates `Oc` from GH samples (thorax frame, metres; missing samples already removed),
/// optional SC samples (thorax frame) and an optional explicit value.
///
/// Order: `explicit` when given; otherwise the sphere fit, accepted when it has ≥
/// `min_points` samples, coverage ≥ `min_coverage`, a radius in `radius_range_m` and (with SC)
/// a centre within `max_sc_distance_m` of SC (median over the SC samples); a
/// rejected (or failed) fit falls back to mean(SC) when SC samples exist, is kept as
/// [`OcSource::SphereFitUnchecked`] when it succeeded without SC, and is an error otherwise.
pub fn estimate_oc(
    gh_thorax_m: &[Vector3<f64>],
    sc_thorax_m: Option<&[Vector3<f64>]>,
    explicit_m: Option<Vector3<f64>>,
    opts: &OcOptions,
) -> Result<OcEstimate> {
    let sc = sc_thorax_m.filter(|s| !s.is_empty());
    let sc_dist = |oc: Vector3<f64>| {
        sc.map(|s| median(&s.iter().map(|p| (p - oc).norm()).collect::<Vec<_>>()))
    };
    let radius_about = |oc: Vector3<f64>| {
        median(
            &gh_thorax_m
                .iter()
                .map(|p| (p - oc).norm())
                .collect::<Vec<_>>(),
        )
    };
    if let Some(oc) = explicit_m {
        if !oc.iter().all(|c| c.is_finite()) {
            return Err(Error::InvalidInput {
                field: "oc".into(),
                value: format!("{:?}", oc.as_slice()),
                reason: "explicit Oc must be finite (thorax frame, metres)".into(),
            });
        }
        return Ok(OcEstimate {
            oc_m: oc.into(),
            r_cs_m: radius_about(oc),
            source: OcSource::Explicit,
            fit: None,
            sc_distance_median_m: sc_dist(oc),
            warnings: vec![],
        });
    }
    let mut warnings = Vec::new();
    let fit = if gh_thorax_m.len() < opts.min_points {
        warnings.push(format!(
            "only {} GH samples (needs ≥ {})",
            gh_thorax_m.len(),
            opts.min_points
        ));
        fit_sphere(gh_thorax_m).ok()
    } else {
        match fit_sphere(gh_thorax_m) {
            Ok(f) => Some(f),
            Err(e) => {
                // "sphere fit over N points failed: …"
                warnings.push(e.to_string());
                None
            }
        }
    };
    if let Some(f) = &fit {
        if f.coverage < opts.min_coverage {
            // The GH samples span too small a patch of the sphere.
            warnings.push(format!(
                "coverage {:.4} < {:.4}",
                f.coverage, opts.min_coverage
            ));
        }
        let (lo, hi) = opts.radius_range_m;
        if !(f.radius_m >= lo && f.radius_m <= hi) {
            warnings.push(format!("radius {:.4} m outside {lo}–{hi} m", f.radius_m));
        }
        if let Some(d) = sc_dist(f.centre())
            && (d.is_nan() || d > opts.max_sc_distance_m)
        {
            warnings.push(format!(
                "|Oc − SC| {:.4} m > {} m",
                d, opts.max_sc_distance_m
            ));
        }
    }
    match (fit, sc) {
        (Some(f), _) if warnings.is_empty() => Ok(OcEstimate {
            oc_m: f.centre_m,
            r_cs_m: f.radius_m,
            source: OcSource::SphereFit,
            fit: Some(f),
            sc_distance_median_m: sc_dist(f.centre()),
            warnings,
        }),
        (fit, Some(s)) => {
            let oc = s.iter().sum::<Vector3<f64>>() / s.len() as f64;
            Ok(OcEstimate {
                oc_m: oc.into(),
                r_cs_m: radius_about(oc),
                source: OcSource::ScFallback,
                fit,
                sc_distance_median_m: sc_dist(oc),
                warnings,
            })
        }
        (Some(f), None) => Ok(OcEstimate {
            oc_m: f.centre_m,
            r_cs_m: f.radius_m,
            source: OcSource::SphereFitUnchecked,
            fit: Some(f),
            sc_distance_median_m: None,
            warnings,
        }),
        (None, None) => Err(Error::SphereFitFailed {
            n_points: gh_thorax_m.len(),
            reason: format!("no usable Oc fit and no SC marker: {}", warnings.join("; ")),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::human::angles::gh_from_girdle_angles;

    fn girdle_samples(oc: Vector3<f64>, r: f64, amp: f64, n: usize) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                gh_from_girdle_angles(oc, r, amp * t.sin(), amp * (2.0 * t).cos() - 0.1)
            })
            .collect()
    }

    #[test]
    fn calibration_like_samples_are_fitted_exactly() {
        let oc = Vector3::new(-0.005, -0.005, 0.03);
        let gh = girdle_samples(oc, 0.165, 0.4, 400);
        let sc: Vec<_> = (0..10).map(|_| Vector3::new(0.012, 0.002, 0.022)).collect();
        let e = estimate_oc(&gh, Some(&sc), None, &OcOptions::default()).unwrap();
        assert_eq!(e.source, OcSource::SphereFit, "{:?}", e.warnings);
        assert!((e.oc() - oc).norm() < 1e-10);
        assert!((e.r_cs_m - 0.165).abs() < 1e-10);
        let d = (oc - sc[0]).norm();
        assert!((e.sc_distance_median_m.unwrap() - d).abs() < 1e-10);
    }

    #[test]
    fn tiny_patch_falls_back_to_sc_or_is_flagged() {
        let oc = Vector3::new(0.0, 0.0, 0.03);
        let gh = girdle_samples(oc, 0.165, 0.03, 200);
        let sc: Vec<_> = (0..5)
            .map(|i| Vector3::new(0.01, 0.0, 0.02 + 0.001 * i as f64))
            .collect();
        let e = estimate_oc(&gh, Some(&sc), None, &OcOptions::default()).unwrap();
        assert_eq!(e.source, OcSource::ScFallback);
        assert!((e.oc() - Vector3::new(0.01, 0.0, 0.022)).norm() < 1e-12);
        assert!(!e.warnings.is_empty());
        let e = estimate_oc(&gh, None, None, &OcOptions::default()).unwrap();
        assert_eq!(e.source, OcSource::SphereFitUnchecked);
    }

    /// A fit made to fail the anatomy gate: exact, covering, a plausible radius, but its
    /// centre 0.1 m from the SC marker (as a pooled fit of disagreeing takes was): rejected,
    /// SC used, and the reason names the distance.
    #[test]
    fn a_centre_far_from_sc_is_rejected() {
        let oc = Vector3::new(-0.005, -0.005, 0.03);
        let gh = girdle_samples(oc, 0.165, 0.4, 400);
        let sc: Vec<_> = (0..10).map(|_| oc + Vector3::new(0.1, 0.0, 0.0)).collect();
        let e = estimate_oc(&gh, Some(&sc), None, &OcOptions::default()).unwrap();
        assert_eq!(e.source, OcSource::ScFallback);
        assert_eq!(e.warnings, vec!["|Oc − SC| 0.1000 m > 0.04 m".to_string()]);
        // 0.03 m passes.
        let sc: Vec<_> = (0..10).map(|_| oc + Vector3::new(0.03, 0.0, 0.0)).collect();
        let e = estimate_oc(&gh, Some(&sc), None, &OcOptions::default()).unwrap();
        assert_eq!(e.source, OcSource::SphereFit, "{:?}", e.warnings);
    }

    #[test]
    fn explicit_oc_wins_and_reports_radius() {
        let oc = Vector3::new(0.0, 0.0, 0.03);
        let gh = girdle_samples(oc, 0.17, 0.3, 100);
        let e = estimate_oc(&gh, None, Some(oc), &OcOptions::default()).unwrap();
        assert_eq!(e.source, OcSource::Explicit);
        assert!((e.r_cs_m - 0.17).abs() < 1e-12);
        assert!(
            estimate_oc(
                &gh,
                None,
                Some(Vector3::new(f64::NAN, 0.0, 0.0)),
                &OcOptions::default()
            )
            .is_err()
        );
    }

    #[test]
    fn median_odd_even() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
