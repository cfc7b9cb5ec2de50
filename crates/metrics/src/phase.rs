//! Phase portraits: a DOF's velocity against its displacement.

/// The trajectory `(u(t), v(t))` of one DOF, with its bounding box and turning points.
#[derive(Clone, Debug, PartialEq)]
pub struct PhasePortrait {
    /// Displacements.
    pub u: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// `[u_min, u_max]`.
    pub u_range: [f64; 2],
    /// `[v_min, v_max]`.
    pub v_range: [f64; 2],
    /// Indices `k` where the velocity changes sign between samples `k` and `k + 1` (the
    /// displacement turns back): the extremes of the motion.
    pub turning_points: Vec<usize>,
}

impl PhasePortrait {
    /// The portrait of the samples `(u_k, v_k)`.
    ///
    /// # Panics
    /// If `u` and `v` differ in length.
    #[track_caller]
    #[must_use]
    pub fn new(u: Vec<f64>, v: Vec<f64>) -> Self {
        assert_eq!(u.len(), v.len(), "u and v differ in length");
        let range = |x: &[f64]| {
            x.iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &y| {
                    [lo.min(y), hi.max(y)]
                })
        };
        let turning_points = v
            .windows(2)
            .enumerate()
            .filter(|(_, w)| (w[0] > 0.0 && w[1] <= 0.0) || (w[0] < 0.0 && w[1] >= 0.0))
            .map(|(k, _)| k)
            .collect();
        Self {
            u_range: range(&u),
            v_range: range(&v),
            u,
            v,
            turning_points,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_orbit_by_hand() {
        // (u, v): (1, 0) -> (0, -1) -> (-1, 0) -> (0, 1) -> (1, 0). The velocity goes negative
        // to zero between samples 1 and 2 (u at its minimum -1), positive to zero between 3
        // and 4 (u at its maximum 1); leaving zero is not a turn.
        let p = PhasePortrait::new(
            vec![1.0, 0.0, -1.0, 0.0, 1.0],
            vec![0.0, -1.0, 0.0, 1.0, 0.0],
        );
        assert_eq!(p.u_range, [-1.0, 1.0]);
        assert_eq!(p.v_range, [-1.0, 1.0]);
        assert_eq!(p.turning_points, vec![1, 3]);
    }
}
