//! The planar serial chain: kinematics and Kane's equations of motion.
//!
//! Frame: head-fixed, origin at the jaw joint, +x anterior, +y dorsal, angles counter-clockwise
//! positive. Segment 0 is the lower jaw, hinged to the ground (the fixed upper jaw); segment i
//! is hinged at the distal end of segment i−1. Generalized coordinates are relative joint angles
//! `q[i]` (q[0] = jaw angle from +x), generalized speeds `u[i] = dq[i]/dt`.
//!
//! With joints `p_r`, centres of mass `c_k` and absolute rates `ω_k = Σ_{r≤k} u_r`, the partial
//! velocity of `c_k` with respect to `u_r` is `perp(c_k − p_r)` for r ≤ k (a rotation about joint
//! r carries everything distal to it), and the partial angular velocity of segment k is 1 for
//! r ≤ k. Kane's equations `F_r + F_r* = 0` then give `M(q) u̇ = Q − h(q, u)` with
//!
//! * `M_rs = Σ_{k ≥ max(r,s)} [ m_k (c_k − p_r)·(c_k − p_s) + I_k ]`
//! * `h_r  = Σ_{k ≥ r} m_k perp(c_k − p_r) · a_k^b`, where `a_k^b = −Σ_{j<k} ω_j² (p_{j+1} − p_j)
//!   − ω_k² (c_k − p_k)` is the COM acceleration at u̇ = 0;
//! * a joint torque τ_r acting on segment r with its reaction on r−1 gives `Q_r = τ_r`;
//! * gravity gives `Q_r = Σ_{k ≥ r} m_k perp(c_k − p_r)·g`.

use nalgebra::Vector2;

use crate::linalg::F2;
use crate::params::PlantParams;

/// Run `$body` with `$c` bound to the chain size as a compile-time constant for the common small
/// sizes (so the `#[inline(always)]` kernels below are unrolled and lose their bounds checks),
/// and as the runtime value otherwise. Every size is supported; small ones are just faster.
macro_rules! with_const_n {
    ($n:expr, |$c:ident| $body:expr) => {
        match $n {
            1 => {
                let $c = 1;
                $body
            }
            2 => {
                let $c = 2;
                $body
            }
            3 => {
                let $c = 3;
                $body
            }
            4 => {
                let $c = 4;
                $body
            }
            5 => {
                let $c = 5;
                $body
            }
            6 => {
                let $c = 6;
                $body
            }
            n => {
                let $c = n;
                $body
            }
        }
    };
}
pub(crate) use with_const_n;

/// Run `$body` with `$i` bound to each of 0, 1, …, `$n` − 1 in turn, as straight-line code (up
/// to 12: the caller makes sure of it), so each copy sees its index as a constant when `$n` is
/// one. For loops LLVM leaves rolled: nested triangular ones, whose inner trip counts depend on
/// the outer index.
macro_rules! each_below_12 {
    ($n:expr, |$i:ident| $body:expr) => {{
        $crate::chain::each_below_12!(@ $n, $i, $body, 0 1 2 3 4 5 6 7 8 9 10 11)
    }};
    (@ $n:expr, $i:ident, $body:expr, $($k:literal)*) => {{
        $(
            let $i: usize = $k;
            if $i < $n {
                $body
            }
        )*
    }};
}
pub(crate) use each_below_12;

/// Run `$body` with `$i` bound to `$n` − 1, `$n` − 2, …, 0 in turn: straight-line code for
/// `$n` ≤ 12 ([`each_below_12`]; every chain size [`with_const_n`] makes a constant), a loop
/// beyond. A macro, not a function taking a closure: LLVM does not inline a closure called
/// from a dozen places, and the point is the inlined, unrolled body.
macro_rules! each_down {
    ($n:expr, |$i:ident| $body:expr) => {{
        let n: usize = $n;
        if n <= 12 {
            $crate::chain::each_below_12!(n, |r| {
                let $i = n - 1 - r;
                $body
            });
        } else {
            for $i in (0..n).rev() {
                $body
            }
        }
    }};
}
pub(crate) use each_down;

/// `perp(v)`: v rotated by +90°.
#[inline(always)]
pub fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// z-component of the planar cross product.
#[inline(always)]
pub fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// One rigid segment (immutable model data).
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub length_m: f64,
    pub mass_kg: f64,
    /// Centre of mass in the segment frame (along, perpendicular), from the proximal joint.
    pub com_local_m: Vector2<f64>,
    /// Moment of inertia about the centre of mass.
    pub inertia_kg_m2: f64,
}

/// The chain: segments and gravity.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub segments: Vec<Segment>,
    /// Effective gravity (zero when disabled).
    pub gravity_m_s2: Vector2<f64>,
}

/// Per-evaluation kinematic scratch, allocated once per chain size.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// Absolute segment angles.
    pub theta_rad: Vec<f64>,
    /// Absolute angular velocities.
    pub omega_rad_s: Vec<f64>,
    pub cos: Vec<f64>,
    pub sin: Vec<f64>,
    /// Joint positions: `joint[0]` the jaw joint (origin), `joint[i]` the proximal joint of
    /// segment i, `joint[n]` the distal tip of the last segment.
    pub joint_m: Vec<Vector2<f64>>,
    /// Centres of mass.
    pub com_m: Vec<Vector2<f64>>,
    /// Centre-of-mass velocities.
    pub com_vel_m_s: Vec<Vector2<f64>>,
    /// Effective force m_k (g − a_k^b) on each segment (bias-term workspace).
    pub force_n: Vec<Vector2<f64>>,
    /// Whether the soft fields below were filled by [`crate::soft::Soft::kinematics`]; for a rigid
    /// chain they keep their neutral values (stretch 1, rates 0) and are not read.
    pub soft: bool,
    /// Current segment lengths (soft kinematics only).
    pub length_m: Vec<f64>,
    /// Length rates (0 for rigid segments).
    pub length_rate_m_s: Vec<f64>,
    /// Stretch ℓ/L (1 for rigid segments): points fixed in a segment sit at `stretch·x` along it.
    pub stretch: Vec<f64>,
    /// Radius factor 1/√stretch of the constant-volume segment.
    pub thinning: Vec<f64>,
    /// `Σ_{j<i} v_j e_j`: the velocity the length rates of segments before i give its joint.
    pub axial_vel_m_s: Vec<Vector2<f64>>,
    /// Per segment `[I, dI/dℓ, μ, dμ/dℓ]` at the current length: the moment of inertia about
    /// the centre of mass and the deformation's inertia (`crate::soft`; the rigid segment's
    /// inertia and zeros for a rigid segment; soft kinematics only).
    pub soft_inertia: Vec<[f64; 4]>,
}

impl Kinematics {
    pub fn new(n: usize) -> Self {
        Self {
            theta_rad: vec![0.0; n],
            omega_rad_s: vec![0.0; n],
            cos: vec![1.0; n],
            sin: vec![0.0; n],
            joint_m: vec![Vector2::zeros(); n + 1],
            com_m: vec![Vector2::zeros(); n],
            com_vel_m_s: vec![Vector2::zeros(); n],
            force_n: vec![Vector2::zeros(); n],
            soft: false,
            length_m: vec![0.0; n],
            length_rate_m_s: vec![0.0; n],
            stretch: vec![1.0; n],
            thinning: vec![1.0; n],
            axial_vel_m_s: vec![Vector2::zeros(); n + 1],
            soft_inertia: vec![[0.0; 4]; n],
        }
    }

    /// The velocity the length rates give a point `p` of segment `seg` (zero for a rigid chain):
    /// the joints' `Σ_{j<seg} v_j e_j` plus the segment's own affine stretch.
    #[inline]
    pub fn axial_point_velocity(&self, seg: usize, p: Vector2<f64>) -> Vector2<f64> {
        let e = Vector2::new(self.cos[seg], self.sin[seg]);
        self.axial_vel_m_s[seg] + e * ((p - self.joint_m[seg]).dot(&e) * self.length_rate_m_s[seg] / self.length_m[seg])
    }

    /// World position of a point fixed in `body` (0 = ground, i + 1 = segment i).
    #[inline]
    pub fn point(&self, body: usize, local_m: Vector2<f64>) -> Vector2<f64> {
        if body == 0 {
            return local_m;
        }
        let k = body - 1;
        let (c, s) = (self.cos[k], self.sin[k]);
        // stretch is exactly 1 for a rigid segment, so x·1 leaves the rigid chain's bits alone.
        let x = local_m.x * self.stretch[k];
        self.joint_m[k] + Vector2::new(c * x - s * local_m.y, s * x + c * local_m.y)
    }

    /// `∂P/∂q_r` for a point P fixed in `body`: `perp(P − p_r)` if joint r moves the body.
    #[inline]
    pub fn point_partial(&self, body: usize, p: Vector2<f64>, r: usize) -> Vector2<f64> {
        if r < body {
            perp(p - self.joint_m[r])
        } else {
            Vector2::zeros()
        }
    }
}

impl Chain {
    pub fn from_params(p: &PlantParams) -> Self {
        let segments = p
            .segments
            .iter()
            .map(|s| Segment {
                length_m: s.length_m,
                mass_kg: s.mass_kg,
                com_local_m: Vector2::new(s.com_along_m, s.com_perp_m),
                inertia_kg_m2: s.inertia_about_com_kg_m2(),
            })
            .collect();
        let g = p.gravity_m_s2();
        Self { segments, gravity_m_s2: Vector2::new(g[0], g[1]) }
    }

    #[inline]
    pub fn n(&self) -> usize {
        self.segments.len()
    }

    /// Positions, orientations and velocities for the configuration `q` and speeds `u`.
    pub fn kinematics(&self, q: &[f64], u: &[f64], k: &mut Kinematics) {
        with_const_n!(self.n(), |n| self.kinematics_n::<true>(n, q, u, k))
    }

    /// [`Chain::kinematics`] for `n` segments. With `ALL = false` it skips what the equations of
    /// motion do not use (absolute angles `theta_rad` and centre-of-mass velocities
    /// `com_vel_m_s`, left as they were); the state derivative takes that form.
    #[inline(always)]
    pub(crate) fn kinematics_n<const ALL: bool>(&self, n: usize, q: &[f64], u: &[f64], k: &mut Kinematics) {
        let (q, u, segs) = (&q[..n], &u[..n], &self.segments[..n]);
        let theta_out = &mut k.theta_rad[..n];
        let omega_out = &mut k.omega_rad_s[..n];
        let cos_out = &mut k.cos[..n];
        let sin_out = &mut k.sin[..n];
        let joint = &mut k.joint_m[..n + 1];
        let com = &mut k.com_m[..n];
        let com_vel = &mut k.com_vel_m_s[..n];
        let mut theta = 0.0;
        let mut omega = 0.0;
        joint[0] = Vector2::zeros();
        // Orientation by composing the relative rotations: the sin_cos of the relative angles
        // are independent of each other (no serial chain through the running sum), so they go
        // two per SIMD pair (bit-identical to one at a time, see `trig::sin_cos2`). The relative
        // (sin, cos) wait in `sin_out`/`cos_out` until the composition below overwrites them.
        for i in (0..n - n % 2).step_by(2) {
            let (sq, cq) = crate::trig::sin_cos2(F2::new(q[i], q[i + 1]));
            [sin_out[i], sin_out[i + 1]] = sq.to_array();
            [cos_out[i], cos_out[i + 1]] = cq.to_array();
        }
        if n % 2 == 1 {
            (sin_out[n - 1], cos_out[n - 1]) = crate::trig::sin_cos(q[n - 1]);
        }
        let (mut c, mut s) = (1.0, 0.0);
        // v_k = Σ_{r≤k} u_r perp(c_k − p_r) = perp(ω_k c_k − Σ_{r≤k} u_r p_r): O(n).
        let mut moment = Vector2::zeros();
        for i in 0..n {
            if ALL {
                theta += q[i];
                theta_out[i] = theta;
            }
            omega += u[i];
            omega_out[i] = omega;
            let (sq, cq) = (sin_out[i], cos_out[i]);
            (c, s) = (c * cq - s * sq, s * cq + c * sq);
            cos_out[i] = c;
            sin_out[i] = s;
            let seg = &segs[i];
            let lc = seg.com_local_m;
            let p = joint[i];
            com[i] = p + Vector2::new(c * lc.x - s * lc.y, s * lc.x + c * lc.y);
            joint[i + 1] = p + Vector2::new(c, s) * seg.length_m;
            if ALL {
                moment += p * u[i];
                com_vel[i] = perp(com[i] * omega - moment);
            }
        }
    }

    /// The mass matrix, row-major n×n, for the kinematics in `k`.
    ///
    /// With `c_k − p_r = (c_k − p_s) + (p_s − p_r)`, for r ≤ s:
    /// `M_rs = A_s + (p_s − p_r)·B_s`, `A_s = Σ_{k≥s} m_k |c_k − p_s|² + I_k`,
    /// `B_s = Σ_{k≥s} m_k (c_k − p_s)` — O(n²) and free of large cancellations.
    pub fn mass_matrix(&self, k: &Kinematics, m: &mut [f64]) {
        with_const_n!(self.n(), |n| self.mass_matrix_n(n, k, m))
    }

    #[inline(always)]
    pub(crate) fn mass_matrix_n(&self, n: usize, k: &Kinematics, m: &mut [f64]) {
        let (segs, joint, com, m) = (&self.segments[..n], &k.joint_m[..n], &k.com_m[..n], &mut m[..n * n]);
        for s in 0..n {
            let ps = joint[s];
            let mut a = 0.0;
            let mut b = Vector2::zeros();
            for j in s..n {
                let d = com[j] - ps;
                a += segs[j].mass_kg * d.norm_squared() + segs[j].inertia_kg_m2;
                b += d * segs[j].mass_kg;
            }
            for r in 0..=s {
                let v = a + (ps - joint[r]).dot(&b);
                m[r * n + s] = v;
                m[s * n + r] = v;
            }
        }
    }

    /// Adds the generalized inertia forces at u̇ = 0 (Coriolis and centripetal terms) and
    /// gravity to `q_gen`: `q_gen_r += Σ_{k≥r} cross(c_k − p_r, m_k (g − a_k^b))`, the moment
    /// about joint r of the effective forces on the segments it carries (suffix sums, O(n)).
    pub fn add_bias_and_gravity(&self, k: &mut Kinematics, q_gen: &mut [f64]) {
        with_const_n!(self.n(), |n| self.add_bias_and_gravity_n(n, k, q_gen))
    }

    #[inline(always)]
    pub(crate) fn add_bias_and_gravity_n(&self, n: usize, k: &mut Kinematics, q_gen: &mut [f64]) {
        let g = self.gravity_m_s2;
        let (segs, omega, joint, com) = (&self.segments[..n], &k.omega_rad_s[..n], &k.joint_m[..n + 1], &k.com_m[..n]);
        let (force, q_gen) = (&mut k.force_n[..n], &mut q_gen[..n]);
        // Running sum −Σ_{j<k} ω_j² (p_{j+1} − p_j).
        let mut a_prox = Vector2::zeros();
        for b in 0..n {
            let w2 = omega[b] * omega[b];
            let a_b = a_prox - (com[b] - joint[b]) * w2;
            force[b] = (g - a_b) * segs[b].mass_kg;
            a_prox -= (joint[b + 1] - joint[b]) * w2;
        }
        let mut f_sum = Vector2::zeros();
        let mut moment_sum = 0.0;
        for r in (0..n).rev() {
            f_sum += force[r];
            moment_sum += cross(com[r], force[r]);
            q_gen[r] += moment_sum - cross(joint[r], f_sum);
        }
    }

    pub fn kinetic_energy_j(&self, k: &Kinematics) -> f64 {
        self.segments
            .iter()
            .enumerate()
            .map(|(i, s)| {
                0.5 * (s.mass_kg * k.com_vel_m_s[i].norm_squared() + s.inertia_kg_m2 * k.omega_rad_s[i].powi(2))
            })
            .sum()
    }

    /// Gravitational potential energy, zero at the origin height.
    pub fn potential_energy_j(&self, k: &Kinematics) -> f64 {
        -self.segments.iter().enumerate().map(|(i, s)| s.mass_kg * self.gravity_m_s2.dot(&k.com_m[i])).sum::<f64>()
    }

    /// Angular momentum of the whole chain about the (fixed) jaw joint.
    pub fn angular_momentum_about_jaw_joint(&self, k: &Kinematics) -> f64 {
        self.segments
            .iter()
            .enumerate()
            .map(|(i, s)| s.mass_kg * cross(k.com_m[i], k.com_vel_m_s[i]) + s.inertia_kg_m2 * k.omega_rad_s[i])
            .sum()
    }

    /// Angular momentum of segments 1.. (the tongue) about the symphysis (joint 1), with
    /// velocities taken relative to the moving symphysis.
    pub fn angular_momentum_tongue_about_symphysis(&self, k: &Kinematics) -> f64 {
        if self.n() < 2 {
            return 0.0;
        }
        let s_pos = k.joint_m[1];
        let s_vel = perp(s_pos) * k.omega_rad_s[0];
        self.segments
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, s)| {
                s.mass_kg * cross(k.com_m[i] - s_pos, k.com_vel_m_s[i] - s_vel) + s.inertia_kg_m2 * k.omega_rad_s[i]
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_link(m1: f64, m2: f64, l1: f64, l2: f64) -> Chain {
        // Point masses at the distal ends: the textbook double pendulum.
        Chain {
            segments: vec![
                Segment { length_m: l1, mass_kg: m1, com_local_m: Vector2::new(l1, 0.0), inertia_kg_m2: 0.0 },
                Segment { length_m: l2, mass_kg: m2, com_local_m: Vector2::new(l2, 0.0), inertia_kg_m2: 0.0 },
            ],
            gravity_m_s2: Vector2::new(0.0, -9.81),
        }
    }

    #[test]
    fn double_pendulum_mass_matrix_matches_textbook() {
        let (m1, m2, l1, l2) = (0.7, 0.3, 1.1, 0.6);
        let c = two_link(m1, m2, l1, l2);
        let q = [0.4, -1.3];
        let mut k = Kinematics::new(2);
        c.kinematics(&q, &[0.0, 0.0], &mut k);
        let mut m = [0.0; 4];
        c.mass_matrix(&k, &mut m);
        // Relative coordinates: M11 = (m1+m2) l1² + m2 l2² + 2 m2 l1 l2 cos q2, M12 = m2 l2² + m2 l1 l2 cos q2, M22 = m2 l2².
        let c2 = q[1].cos();
        let m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        let m22 = m2 * l2 * l2;
        for (got, want) in m.iter().zip([m11, m12, m12, m22]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn double_pendulum_bias_matches_textbook() {
        let (m1, m2, l1, l2) = (0.7, 0.3, 1.1, 0.6);
        let mut c = two_link(m1, m2, l1, l2);
        c.gravity_m_s2 = Vector2::zeros();
        let q = [0.4, -1.3];
        let u = [2.0, -0.7];
        let mut k = Kinematics::new(2);
        c.kinematics(&q, &u, &mut k);
        let mut qg = [0.0; 2];
        c.add_bias_and_gravity(&mut k, &mut qg);
        // Textbook Coriolis terms (relative coordinates): h1 = -m2 l1 l2 sin q2 (2 u1 u2 + u2²), h2 = m2 l1 l2 sin q2 u1².
        let s2 = q[1].sin();
        let h1 = -m2 * l1 * l2 * s2 * (2.0 * u[0] * u[1] + u[1] * u[1]);
        let h2 = m2 * l1 * l2 * s2 * u[0] * u[0];
        assert!((qg[0] + h1).abs() < 1e-12, "{} vs {}", qg[0], -h1);
        assert!((qg[1] + h2).abs() < 1e-12, "{} vs {}", qg[1], -h2);
    }

    #[test]
    fn kinetic_energy_equals_half_u_m_u() {
        let c = Chain::from_params(&PlantParams::preset("litoria-caerulea").unwrap());
        let q = [-0.3, 2.5, 0.4, -0.2];
        let u = [-10.0, 30.0, -5.0, 12.0];
        let mut k = Kinematics::new(4);
        c.kinematics(&q, &u, &mut k);
        let mut m = [0.0; 16];
        c.mass_matrix(&k, &mut m);
        let mut e = 0.0;
        for r in 0..4 {
            for s in 0..4 {
                e += 0.5 * u[r] * m[r * 4 + s] * u[s];
            }
        }
        assert!((e - c.kinetic_energy_j(&k)).abs() < 1e-12 * e.abs().max(1e-30) + 1e-20);
    }

    #[test]
    fn resting_posture_puts_tongue_tip_on_the_jaw() {
        let c = Chain::from_params(&PlantParams::preset("litoria-caerulea").unwrap());
        let mut k = Kinematics::new(4);
        c.kinematics(&[0.0, std::f64::consts::PI, 0.0, 0.0], &[0.0; 4], &mut k);
        assert!((k.joint_m[1] - Vector2::new(0.021, 0.0)).norm() < 1e-15);
        assert!((k.joint_m[4] - Vector2::new(0.007, 0.0)).norm() < 1e-12);
    }
    #[test]
    fn orientations_match_scalar_composition_for_every_size() {
        // The paired sin_cos (even and odd chain sizes, incl. the runtime-size path for n > 6)
        // must give exactly the one-angle-at-a-time composition.
        for n in 1..=8 {
            let c = Chain {
                segments: (0..n)
                    .map(|i| Segment {
                        length_m: 0.01,
                        mass_kg: 1e-4,
                        com_local_m: Vector2::new(0.005, 0.0),
                        inertia_kg_m2: 1e-9 * i as f64,
                    })
                    .collect(),
                gravity_m_s2: Vector2::zeros(),
            };
            let q: Vec<f64> = (0..n).map(|i| 0.7 * i as f64 - 1.9).collect();
            let mut k = Kinematics::new(n);
            c.kinematics(&q, &vec![0.0; n], &mut k);
            let (mut cc, mut ss) = (1.0f64, 0.0f64);
            for (i, &qi) in q.iter().enumerate() {
                let (sq, cq) = crate::trig::sin_cos(qi);
                (cc, ss) = (cc * cq - ss * sq, ss * cq + cc * sq);
                assert_eq!((k.cos[i].to_bits(), k.sin[i].to_bits()), (cc.to_bits(), ss.to_bits()), "n={n} i={i}");
            }
        }
    }
}
