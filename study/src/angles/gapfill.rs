//! Opt-in short-gap filling of marker trajectories (`freexo angles --fill-gaps MAX_FRAMES`).
//!
//! Method: each **interior** gap of at most `MAX_FRAMES` consecutive missing frames of one
//! marker (valid frames on both sides) is filled per coordinate by polynomial (Lagrange)
//! interpolation in the frame index through the two valid frames before and the two after
//! the gap — a cubic, the local form of the cubic-spline fill of mocap software; quadratic or
//! linear when a neighbour of the gap is itself missing. Gaps touching the first or last frame
//! are never filled (that would be extrapolation), nor longer ones. Filling happens in the
//! lab frame, before any segment geometry, and only for the markers the stage uses; the
//! frames where any of them was filled are flagged `gap_filled` in the output.

use freexo_io::Recording;

/// Statistics of one recording's fill (for the metadata).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FillStats {
    /// Gaps filled.
    pub gaps: usize,
    /// Marker samples filled (frames × markers).
    pub samples: usize,
    /// Gaps left open (longer than the limit, or at an end of the trial).
    pub gaps_left: usize,
}

/// Fills the interior gaps of at most `max_frames` frames of one marker's trajectory
/// (`None` = missing, metres). Returns the indices filled, in order, and the number of
/// gaps filled and left.
pub fn fill_trajectory(
    traj: &mut [Option<[f64; 3]>],
    max_frames: usize,
) -> (Vec<usize>, usize, usize) {
    let n = traj.len();
    let mut filled = Vec::new();
    let (mut gaps, mut left) = (0, 0);
    let mut f = 0;
    while f < n {
        if traj[f].is_some() {
            f += 1;
            continue;
        }
        let a = f;
        while f < n && traj[f].is_none() {
            f += 1;
        }
        let b = f; // gap = a..b
        if a == 0 || b == n || b - a > max_frames {
            left += 1;
            continue;
        }
        // support: up to two valid frames on each side (the nearest one always exists)
        let mut support: Vec<(f64, [f64; 3])> = Vec::with_capacity(4);
        for k in [a.checked_sub(2), Some(a - 1), Some(b), Some(b + 1)]
            .into_iter()
            .flatten()
        {
            if let Some(Some(p)) = traj.get(k) {
                support.push((k as f64, *p));
            }
        }
        for (i, slot) in traj.iter_mut().enumerate().take(b).skip(a) {
            *slot = Some(lagrange(&support, i as f64));
            filled.push(i);
        }
        gaps += 1;
    }
    (filled, gaps, left)
}

/// Polynomial through `support` (abscissa, point) evaluated at `x`.
fn lagrange(support: &[(f64, [f64; 3])], x: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (j, (xj, pj)) in support.iter().enumerate() {
        let w: f64 = support
            .iter()
            .enumerate()
            .filter(|(m, _)| *m != j)
            .map(|(_, (xm, _))| (x - xm) / (xj - xm))
            .product();
        for c in 0..3 {
            out[c] += w * pj[c];
        }
    }
    out
}

/// A copy of `rec` with the short gaps of `markers` filled ([`fill_trajectory`]), the
/// per-frame flag "some marker was filled here", and the statistics.
pub fn fill_recording(
    rec: &Recording,
    markers: &[usize],
    max_frames: usize,
) -> (Recording, Vec<bool>, FillStats) {
    let mut out = rec.clone();
    let n = rec.n_frames;
    let nm = rec.n_markers();
    let mut flag = vec![false; n];
    let mut stats = FillStats::default();
    for &m in markers {
        let mut traj: Vec<Option<[f64; 3]>> = (0..n).map(|f| rec.position(f, m)).collect();
        let (idx, gaps, left) = fill_trajectory(&mut traj, max_frames);
        for &f in &idx {
            out.positions_m[f * nm + m] = traj[f].expect("filled");
            flag[f] = true;
        }
        stats.gaps += gaps;
        stats.gaps_left += left;
        stats.samples += idx.len();
    }
    (out, flag, stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cubic(t: f64) -> [f64; 3] {
        [
            0.1 + 0.02 * t - 0.003 * t * t + 1e-4 * t * t * t,
            -0.5 * t,
            2.0,
        ]
    }

    #[test]
    fn cubic_trajectories_are_filled_exactly_and_only_short_interior_gaps() {
        let n = 60;
        let truth: Vec<[f64; 3]> = (0..n).map(|f| cubic(f as f64)).collect();
        let mut traj: Vec<Option<[f64; 3]>> = truth.iter().copied().map(Some).collect();
        for f in (0..3).chain(10..15).chain(30..42).chain(57..60) {
            traj[f] = None;
        }
        let (filled, gaps, left) = fill_trajectory(&mut traj, 5);
        assert_eq!(filled, (10..15).collect::<Vec<_>>());
        assert_eq!(
            (gaps, left),
            (1, 3),
            "start, 12-frame and end gaps stay open"
        );
        for f in 10..15 {
            let p = traj[f].unwrap();
            for c in 0..3 {
                assert!((p[c] - truth[f][c]).abs() < 1e-12, "{f} {c}");
            }
        }
        assert!(traj[0].is_none() && traj[35].is_none() && traj[59].is_none());
    }

    #[test]
    fn neighbouring_gaps_lower_the_order() {
        // one valid frame between two gaps: the second gap's left support is that frame only
        let mut traj: Vec<Option<[f64; 3]>> = (0..20).map(|f| Some([f as f64, 0.0, 0.0])).collect();
        for f in [5, 6, 8, 9] {
            traj[f] = None;
        }
        let (filled, gaps, _) = fill_trajectory(&mut traj, 3);
        assert_eq!((filled, gaps), (vec![5, 6, 8, 9], 2));
        for f in [5, 6, 8, 9] {
            assert!(
                (traj[f].unwrap()[0] - f as f64).abs() < 1e-12,
                "linear stays linear"
            );
        }
    }
}
