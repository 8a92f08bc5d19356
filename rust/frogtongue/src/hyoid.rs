//! The hyobranchium (hyoid) [proposed: omitted by the 2001 model, which names it as what matters
//! for retraction]: the hyoglossus originates on it, and it moves — forward during protraction
//! (easing the hyoglossus' stretch), back during retraction (the sternohyoideus; Gans & Gorniak
//! 1982). Here it is a prescribed schedule of the muscle origin's offset in the head frame.
//!
//! Between keyframes `(t_i, d_i)` the offset is `d_i + (d_{i+1} − d_i)·S(s)` with the smoothstep
//! `S(s) = 3s² − 2s³`, `s = (t − t_i)/(t_{i+1} − t_i)`: position and velocity are continuous and
//! the velocity is zero at every keyframe. Before the first and after the last it is held.

use nalgebra::Vector2;

use crate::params::{HyoidParams, PlantParams};

#[derive(Debug, Clone, PartialEq)]
pub struct Hyoid {
    /// Index of the muscle whose origin moves.
    pub muscle: usize,
    pub time_s: Vec<f64>,
    pub offset_m: Vec<Vector2<f64>>,
}

impl Hyoid {
    pub fn from_params(h: &HyoidParams, p: &PlantParams) -> Self {
        Self {
            muscle: p.muscle_index(&h.muscle).expect("validated hyoid muscle"),
            time_s: h.keyframes.iter().map(|k| k.time_s).collect(),
            offset_m: h.keyframes.iter().map(|k| Vector2::new(k.offset_m[0], k.offset_m[1])).collect(),
        }
    }

    /// The origin's offset (m) and its velocity (m/s) at time `t`.
    #[inline]
    pub fn offset(&self, t: f64) -> (Vector2<f64>, Vector2<f64>) {
        let n = self.time_s.len();
        // A NaN time takes the first keyframe: the offset stays finite and nothing panics
        // (a non-finite time makes the state derivative non-finite anyway, reported as divergence).
        if t.is_nan() || t <= self.time_s[0] {
            return (self.offset_m[0], Vector2::zeros());
        }
        if t >= self.time_s[n - 1] {
            return (self.offset_m[n - 1], Vector2::zeros());
        }
        // Few keyframes: a linear scan is faster than a binary search.
        let i = self.time_s.iter().rposition(|&ti| ti <= t).unwrap_or(0);
        let (t0, t1) = (self.time_s[i], self.time_s[i + 1]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let d = self.offset_m[i + 1] - self.offset_m[i];
        let shape = s * s * (3.0 - 2.0 * s);
        let rate = 6.0 * s * (1.0 - s) / h;
        (self.offset_m[i] + d * shape, d * rate)
    }

    /// Times where the schedule's acceleration jumps (for adaptive integrators to land on).
    pub fn next_breakpoint_after(&self, t: f64) -> f64 {
        self.time_s.iter().copied().find(|&ti| ti > t).unwrap_or(f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hyoid() -> Hyoid {
        Hyoid {
            muscle: 0,
            time_s: vec![0.0, 0.04, 0.1],
            offset_m: vec![Vector2::zeros(), Vector2::new(0.003, 0.0), Vector2::new(-0.004, 0.001)],
        }
    }

    #[test]
    fn hyoid_holds_outside_its_keyframes() {
        let h = hyoid();
        assert_eq!(h.offset(-1.0), (Vector2::zeros(), Vector2::zeros()));
        assert_eq!(h.offset(1.0), (Vector2::new(-0.004, 0.001), Vector2::zeros()));
        assert_eq!(h.offset(0.04).0, Vector2::new(0.003, 0.0));
    }

    #[test]
    fn hyoid_velocity_is_the_derivative_of_its_offset() {
        let h = hyoid();
        for &t in &[0.01, 0.03, 0.05, 0.07, 0.0999] {
            let eps = 1e-7;
            let fd = (h.offset(t + eps).0 - h.offset(t - eps).0) / (2.0 * eps);
            assert!((fd - h.offset(t).1).norm() < 1e-6, "t={t}: {fd:?} vs {:?}", h.offset(t).1);
        }
        // Continuous velocity, zero at keyframes.
        assert!(h.offset(0.04 - 1e-9).1.norm() < 1e-5);
        assert!(h.offset(0.04 + 1e-9).1.norm() < 1e-5);
    }

    #[test]
    fn hyoid_offset_of_a_nan_time_is_finite() {
        let (d, v) = hyoid().offset(f64::NAN);
        assert!(d.iter().chain(v.iter()).all(|x| x.is_finite()));
    }
}
