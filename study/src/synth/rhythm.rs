//! The ground-truth shoulder-girdle rhythm of the synthetic subject.
//!
//! **Published part** — de Groot & Brand (2001), "A three-dimensional regression model of the
//! shoulder rhythm", Clinical Biomechanics 16(9):735–743: linear regression equations of the
//! clavicle (and scapula) orientation on the thoracohumeral angles and the subject's own rest
//! orientation. We use the two clavicle equations (degrees):
//!
//! ```text
//! Cy = −4.983 + 0.120·Hy − 0.242·Hz + 0.851·C0y     clavicle protraction (+) / retraction (−)
//! Cz =  3.917 − 0.046·Hy + 0.123·Hz + 0.493·C0z     clavicle elevation (+) / depression (−)
//! ```
//!
//! with Hy = plane of elevation and Hz = elevation of the humerus (thorax-humerus Y–Z–Y Euler
//! angles), Cy, Cz the clavicle's thorax-clavicle Y–Z–X Euler angles, and C0 = the rest
//! orientation (−28.573324°, 11.679804°) that the source gives as the Delft Shoulder and Elbow
//! Model (DSEM) average. **Where we read the numbers**: the paper itself was not available to
//! us; the coefficients and C0 are the ones in `shoulder_regression` / `C0` of
//! `Code/Model/OptimalControl/ElbowOnly/estimate_shoulder_angles.m` in the GitHub repository
//! `AbdnBiomechEng/TechForParalysis` (commit 261ccc1ac5bf88d8b94f0a6e08ec0271627b5d05; the
//! DAS3 arm-model group's code, comment "regression values from de Groot and Brand 2001 Clin
//! Biomech Nov 16(9):735-43"), not re-checked against the paper's table.
//!
//! **Frames.** The DSEM thorax frame is X lateral (right), Y up, Z dorsal, so the Delft
//! Y–Z–Y humerus angles are exactly ours: Hy = φaz (0 abduction, 90° flexion) and Hz = φpo
//! (the tests below check this on the rotation matrices). The
//! clavicle's long axis is the DSEM clavicle X axis; `Ry(Cy)·Rz(Cz)` in DSEM axes is
//! `Ry(Cy)·Rx(−Cz)` in the ISB thorax axes, and it carries the ISB lateral axis to
//! `(sin Cy cos Cz, sin Cz, cos Cy cos Cz)` — CONVENTIONS' girdle direction with φpr = Cy,
//! φed = Cz.
//!
//! **Mapping to φed, φpr (ours).** GH is taken to move rigidly with the clavicle about Oc
//! (the paper's and CONVENTIONS' girdle model: GH on a sphere about Oc): the girdle vector is
//! `w = R_c(t)·R_c(rest)ᵀ·w_rest`, `R_c = Ry(Cy)·Rx(−Cz)` (ISB axes), `R_c(rest)` the
//! regression with the arm hanging (Hy = Hz = 0), and `w_rest` our subject's rest girdle
//! direction ([`REST_PHI_ED_RAD`], [`REST_PHI_PR_RAD`]: GH lies below and in front of the
//! clavicle's axis). Not used: the scapula equations (the scapula's rotation relative to the
//! clavicle moves GH off the sphere that CONVENTIONS' model assumes) and the clavicle's axial
//! rotation (no effect on the clavicle axis).
//!
//! **Our additions** (not from the paper), all smooth:
//! - the plane-of-elevation term is faded in with the elevation, `Hy·(1 − exp(−(φpo/0.3)²))`:
//!   the plane of elevation is undefined for a hanging arm, where a linear Hy term would make
//!   the girdle jump with the azimuth;
//! - a nonlinear elevation term, faster clavicle elevation above the horizontal:
//!   `+0.18·0.25·softplus((φpo − 1.4)/0.25)` rad on Cz (so the map is not linear);
//! - a per-motion component the predictor cannot see from (φpo, φaz): reaching protraction
//!   with elbow extension `k·(1 − flexion/π)·sin φpo` on Cy and a motion offset on Cy, Cz.
//!
//! In the exoskeleton's terms φed ≡ θ1 and φpr ≡ θ2 (CONVENTIONS.md).

use super::motions::Motion;
use freexo_core::human::{gh_from_girdle_angles, girdle_angles};
use nalgebra::{Rotation3, Vector3};

/// de Groot & Brand (2001) clavicle protraction equation `Cy = a + b·Hy + c·Hz + d·C0y`
/// (degrees): `[a, b, c, d]`. Source: see the module documentation.
pub const DE_GROOT_BRAND_CY: [f64; 4] = [-4.983, 0.120, -0.242, 0.851];
/// de Groot & Brand (2001) clavicle elevation equation `Cz = a + b·Hy + c·Hz + d·C0z`
/// (degrees): `[a, b, c, d]`. Source: see the module documentation.
pub const DE_GROOT_BRAND_CZ: [f64; 4] = [3.917, -0.046, 0.123, 0.493];
/// Clavicle rest orientation (C0y, C0z), degrees: the DSEM average given beside the
/// regression in the source (see the module documentation).
pub const DSEM_CLAVICLE_REST_DEG: [f64; 2] = [-28.573324, 11.679804];
/// Our subject's girdle elevation φed with the arm hanging, rad (ours).
pub const REST_PHI_ED_RAD: f64 = -0.10;
/// Our subject's girdle protraction φpr with the arm hanging, rad (ours).
pub const REST_PHI_PR_RAD: f64 = -0.12;

/// The published clavicle regression: (Cy, Cz) in radians for the humerus plane of
/// elevation `hy_rad` (= φaz) and elevation `hz_rad` (= φpo), with the DSEM rest
/// orientation. Linear; evaluated in degrees as published.
pub fn de_groot_brand_clavicle(hy_rad: f64, hz_rad: f64) -> (f64, f64) {
    let (hy, hz) = (hy_rad.to_degrees(), hz_rad.to_degrees());
    let [c0y, c0z] = DSEM_CLAVICLE_REST_DEG;
    let [a, b, c, d] = DE_GROOT_BRAND_CY;
    let cy = a + b * hy + c * hz + d * c0y;
    let [a, b, c, d] = DE_GROOT_BRAND_CZ;
    let cz = a + b * hy + c * hz + d * c0z;
    (cy.to_radians(), cz.to_radians())
}

/// The clavicle rotation `Ry(Cy)·Rx(−Cz)` in ISB thorax axes (DSEM `Ry(Cy)·Rz(Cz)`).
fn clavicle_rotation(cy_rad: f64, cz_rad: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), cy_rad)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), -cz_rad)
}

/// Girdle angles (φed, φpr, rad) for a humerus direction (φpo, φaz, rad), an elbow flexion
/// (rad) and a motion. Smooth in all arguments; see the module documentation for which parts
/// are published and which are ours.
pub fn girdle_rhythm(
    phi_po_rad: f64,
    phi_az_rad: f64,
    elbow_flexion_rad: f64,
    motion: Motion,
) -> (f64, f64) {
    let po = phi_po_rad;
    // published clavicle regression, the plane-of-elevation term faded in with elevation (ours)
    let fade = 1.0 - (-(po / 0.3).powi(2)).exp();
    let (mut cy, mut cz) = de_groot_brand_clavicle(phi_az_rad * fade, po);
    // ours: faster clavicle elevation above the horizontal (smooth softplus)
    cz += 0.18 * 0.25 * softplus((po - 1.4) / 0.25);
    // ours: per-motion component — reaching (elbow extension) protracts; motion offset
    let reach = 1.0 - (elbow_flexion_rad / std::f64::consts::PI).clamp(0.0, 1.0);
    let (k_reach, d_ed, d_pr) = match motion {
        Motion::ReachToMouth => (0.02, 0.01, 0.00),
        Motion::CleanTable => (0.06, -0.01, 0.02),
        Motion::TouchHead => (0.02, 0.03, -0.02),
        Motion::ArmCycling => (0.05, 0.00, 0.01),
        Motion::Calibration => (0.0, 0.0, 0.0),
    };
    cy += k_reach * reach * po.sin() + d_pr;
    cz += d_ed;
    // GH rotates rigidly with the clavicle about Oc, from our subject's rest direction
    let (cy0, cz0) = de_groot_brand_clavicle(0.0, 0.0);
    let w_rest = gh_from_girdle_angles(Vector3::zeros(), 1.0, REST_PHI_ED_RAD, REST_PHI_PR_RAD);
    let w = clavicle_rotation(cy, cz) * clavicle_rotation(cy0, cz0).inverse() * w_rest;
    let g = girdle_angles(w, Vector3::zeros()).expect("w is a unit vector");
    (g.phi_ed_rad, g.phi_pr_rad)
}

fn softplus(x: f64) -> f64 {
    if x > 30.0 { x } else { x.exp().ln_1p() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use freexo_core::human::upper_arm_direction;

    /// DSEM axes (X lateral, Y up, Z dorsal) → ISB thorax axes (X forward, Y up, Z right).
    fn dsem_to_isb(v: Vector3<f64>) -> Vector3<f64> {
        Vector3::new(-v.z, v.y, v.x)
    }

    #[test]
    fn delft_humerus_angles_are_phi_az_and_phi_po() {
        // DSEM thorax→humerus Ry(Hy)·Rz(Hz)·Ry(Hyy); the humerus Y axis points elbow→GH,
        // so the upper-arm vector (GH→E) is −Y_h
        for &(hy, hz) in &[(0.0, 0.5), (1.2, 0.8), (-0.7, 1.9), (2.5, 0.3)] {
            let r = Rotation3::from_axis_angle(&Vector3::y_axis(), hy)
                * Rotation3::from_axis_angle(&Vector3::z_axis(), hz);
            let u = dsem_to_isb(r * -Vector3::y());
            assert!(
                (u - upper_arm_direction(hz, hy)).norm() < 1e-14,
                "{hy} {hz}"
            );
        }
    }

    #[test]
    fn delft_clavicle_angles_are_phi_pr_and_phi_ed() {
        for &(cy, cz) in &[(-0.5, 0.17), (0.3, -0.2), (-0.9, 0.6)] {
            let r = Rotation3::from_axis_angle(&Vector3::y_axis(), cy)
                * Rotation3::from_axis_angle(&Vector3::z_axis(), cz);
            let axis = dsem_to_isb(r * Vector3::x());
            let g = girdle_angles(axis, Vector3::zeros()).unwrap();
            assert!((g.phi_pr_rad - cy).abs() < 1e-14 && (g.phi_ed_rad - cz).abs() < 1e-14);
            // and the ISB form of the same rotation
            let isb = clavicle_rotation(cy, cz) * Vector3::z();
            assert!((isb - axis).norm() < 1e-14);
        }
    }

    #[test]
    fn published_equations_and_rest() {
        // arm hanging: constants + rest terms (degrees, from the published equations)
        let (cy0, cz0) = de_groot_brand_clavicle(0.0, 0.0);
        assert!((cy0.to_degrees() - (-4.983 + 0.851 * -28.573324)).abs() < 1e-12);
        assert!((cz0.to_degrees() - (3.917 + 0.493 * 11.679804)).abs() < 1e-12);
        // 90° abduction: clavicle retracts 0.242·90° and elevates 0.123·90°
        let (cy, cz) = de_groot_brand_clavicle(0.0, 90f64.to_radians());
        assert!(((cy - cy0).to_degrees() + 0.242 * 90.0).abs() < 1e-10);
        assert!(((cz - cz0).to_degrees() - 0.123 * 90.0).abs() < 1e-10);
    }

    #[test]
    fn rhythm_is_the_rest_direction_at_rest_and_follows_the_clavicle() {
        // (the softplus term adds 1.7e-4 rad at φpo = 0)
        let (ed, pr) = girdle_rhythm(0.0, 0.7, std::f64::consts::PI, Motion::Calibration);
        assert!(
            (ed - REST_PHI_ED_RAD).abs() < 3e-4 && (pr - REST_PHI_PR_RAD).abs() < 3e-4,
            "{ed} {pr}"
        );
        // abduction to the horizontal: the girdle elevates and retracts (published signs)
        let (ed1, pr1) = girdle_rhythm(1.5, 0.0, std::f64::consts::PI, Motion::Calibration);
        assert!(
            ed1 > REST_PHI_ED_RAD + 0.15 && pr1 < REST_PHI_PR_RAD - 0.2,
            "{ed1} {pr1}"
        );
        // flexion protracts relative to abduction at the same elevation
        let (_, pr2) = girdle_rhythm(1.5, 1.5, std::f64::consts::PI, Motion::Calibration);
        assert!(pr2 > pr1 + 0.1, "{pr2} {pr1}");
        // smooth near the hanging arm: the azimuth barely matters at φpo = 0.05
        let a = girdle_rhythm(0.05, -1.0, 1.0, Motion::CleanTable);
        let b = girdle_rhythm(0.05, 2.0, 1.0, Motion::CleanTable);
        assert!(
            (a.0 - b.0).abs() < 0.015 && (a.1 - b.1).abs() < 0.015,
            "{a:?} {b:?}"
        );
    }
}
