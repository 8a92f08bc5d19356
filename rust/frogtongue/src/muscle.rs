//! Hill-type muscles: force curves, straight-line paths with via points and several insertion
//! heads, activation dynamics, and the generalized force from virtual work.
//!
//! Muscle length is the share-weighted mean of the head path lengths, `L_M = Σ_h w_h L_h`, so
//! that applying `w_h·F_M` along each head is exactly `Q_r = −F_M ∂L_M/∂q_r` (virtual work) and
//! the muscle's power is `F_M·V_M`. The tendon is rigid and very short [paper]: L_M is the path.

use nalgebra::Vector2;

use crate::chain::{cross, Kinematics};
use crate::linalg::F2;
use crate::params::{Activation, ForceLength, ForceVelocity, MuscleParams, Passive, PlantParams, Side};
use crate::soft::{Layout, Soft, TongueSoft};

/// Adds `share · ∂|b − a|/∂q` to `dl_dq` for the span a→b (bodies and places) of length `len`
/// and unit vector `e` (nothing for a degenerate span). `∂|b − a|/∂q_r = e·(perp(b − p_r)[r <
/// body_b] − perp(a − p_r)[r < body_a])`; joints that carry both ends move the span rigidly (the
/// terms cancel), so only joints between the two bodies contribute.
///
/// The loop runs over every joint and skips those outside the span: with the chain size a
/// constant it unrolls into straight-line code, where a loop over the span's own (run-time)
/// range is vectorized with alias checks and remainder handling that cost more than the few
/// joints it visits. The same joints in the same order either way, so the same bits.
#[inline(always)]
fn add_span_gradient(
    joint: &[Vector2<f64>],
    a: (usize, Vector2<f64>),
    b: (usize, Vector2<f64>),
    len: f64,
    e: Vector2<f64>,
    share: f64,
    dl_dq: &mut [f64],
) {
    if len > 1e-12 {
        let n = dl_dq.len();
        let (lo, hi) = (a.0.min(b.0), a.0.max(b.0));
        let moving = if b.0 > a.0 { b.1 } else { a.1 };
        let sign = if b.0 > a.0 { share } else { -share };
        for (r, (g, p)) in dl_dq.iter_mut().zip(&joint[..n]).enumerate() {
            if lo <= r && r < hi {
                *g += sign * cross(moving - p, e);
            }
        }
    }
}

/// Adds `share · ∂|b − a|/∂ℓ_j` for every soft segment j to `dl_dlen`, for the span a→b
/// (bodies and reference positions along their axes) of length `len` and unit vector `e`
/// (nothing for a degenerate span), as [`Muscle::length_gradient`] does; `layout` says which
/// of the `n` segments are soft. Over every segment, skipping those outside the span, as
/// [`add_span_gradient`] does and for the same reason.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn add_span_length_gradient<L: Layout>(
    n: usize,
    k: &Kinematics,
    (soft, layout): (&Soft, L),
    a: (usize, f64),
    b: (usize, f64),
    len: f64,
    e: Vector2<f64>,
    share: f64,
    dl_dlen: &mut [f64],
) {
    if len > 1e-12 {
        // Only the segments up to the span's more distal body move either end (`∂P/∂ℓ_s` of a
        // point of body B is 0 for s ≥ B), and the segments proximal to both bodies move both
        // ends alike (e_s − e_s = 0 exactly, as the sum over every segment adds there).
        let (lo, hi) = (a.0.min(b.0).saturating_sub(1), a.0.max(b.0));
        let (cos, sin, axial) = (&k.cos[..n], &k.sin[..n], &soft.axial[..dl_dlen.len()]);
        for s in 0..n {
            if !(lo <= s && s < hi) {
                continue;
            }
            if let Some(j) = layout.soft_index(s) {
                let (e_s, f) = (Vector2::new(cos[s], sin[s]), axial[j].inv_reference_length);
                let db = Soft::segment_length_partial(b.0, b.1, s, e_s, f);
                let da = Soft::segment_length_partial(a.0, a.1, s, e_s, f);
                dl_dlen[j] += share * e.dot(&(db - da));
            }
        }
    }
}

/// A point fixed in a body (0 = ground, i + 1 = segment i).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    pub body: usize,
    pub local_m: Vector2<f64>,
    /// For a conditional via point: the side of the chord it must lie on to be in the path.
    pub wrap: Option<Side>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Head {
    pub share: f64,
    pub insertion: PathPoint,
}

/// Immutable muscle model.
#[derive(Debug, Clone, PartialEq)]
pub struct Muscle {
    pub name: String,
    pub max_isometric_force_n: f64,
    pub optimal_length_m: f64,
    /// Maximum shortening velocity in m/s (Vmax·L_opt).
    pub max_velocity_m_s: f64,
    pub cos_pennation: f64,
    pub origin: PathPoint,
    pub via: Vec<PathPoint>,
    pub heads: Vec<Head>,
    pub force_length: ForceLength,
    pub force_velocity: ForceVelocity,
    pub passive: Passive,
    pub damping_beta: f64,
    pub damping_scaled_by_activation: bool,
    pub activation: Activation,
    /// 1/L_opt and 1/(Vmax·L_opt), so the hot loop multiplies instead of dividing.
    inv_optimal_length: f64,
    inv_max_velocity: f64,
}

/// What a muscle does at one instant (forces along the path, pennation applied).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MuscleOutput {
    pub length_m: f64,
    /// dL_M/dt, lengthening positive.
    pub velocity_m_s: f64,
    pub excitation: f64,
    pub activation: f64,
    pub force_n: f64,
    pub force_ce_n: f64,
    pub force_pe_n: f64,
    pub force_damping_n: f64,
}

/// ISOM(x): the active force–length factor.
#[inline]
pub fn force_length(curve: &ForceLength, x: f64) -> f64 {
    match *curve {
        ForceLength::Parabola { ap, bp, cp, pt1, pt2 } => {
            if (pt1..=pt2).contains(&x) {
                (ap * x * x + bp * x + cp).max(0.0)
            } else {
                0.0
            }
        }
        ForceLength::Gaussian { gamma } => (-(x - 1.0) * (x - 1.0) / gamma).exp(),
    }
}

/// ISOT(v): the force–velocity factor, v = V/(Vmax·L_opt) with shortening positive.
#[inline]
pub fn force_velocity(curve: &ForceVelocity, v: f64) -> f64 {
    match *curve {
        ForceVelocity::HillFitzhugh { a, b, c } => {
            if v >= 0.0 {
                ((1.0 - v) / (1.0 + v / a)).max(0.0)
            } else {
                b - (b - 1.0) * (1.0 + v) / (1.0 - c * v / a)
            }
        }
        ForceVelocity::Isometric => 1.0,
    }
}

/// F_PE/F0 as a function of x = L/L_opt.
#[inline]
pub fn passive_force(curve: &Passive, x: f64) -> f64 {
    match *curve {
        Passive::Exponential { ppo, lpo } => {
            if x > lpo {
                (ppo * (x - lpo)).exp() - 1.0
            } else {
                0.0
            }
        }
        Passive::Thelen2003 { k_pe, strain_at_one_norm_force } => {
            if x > 1.0 {
                ((k_pe * (x - 1.0) / strain_at_one_norm_force).exp() - 1.0) / (k_pe.exp() - 1.0)
            } else {
                0.0
            }
        }
        Passive::None => 0.0,
    }
}

/// dA/dt for excitation `c` and activation `a`. The excitation is floored at `a_min` first, so
/// an activation that starts at or above `a_min` stays there and the ODE remains smooth.
#[inline]
pub fn activation_rate(model: &Activation, c: f64, a: f64) -> f64 {
    match *model {
        Activation::TwoRate { k1_per_s, k2_per_s, a_min } => {
            let c = c.max(a_min);
            (c - a) * (k1_per_s * c + k2_per_s)
        }
        Activation::Winters { tau_act_s, tau_deact_s, a_min } => {
            let c = c.max(a_min);
            let tau = if c > a { tau_act_s } else { tau_deact_s };
            (c - a) / tau
        }
    }
}

impl Muscle {
    pub fn from_params(p: &MuscleParams, plant: &PlantParams) -> Self {
        let point = |body: &str, pt: [f64; 2], wrap: Option<Side>| PathPoint {
            body: plant.body_index(body).expect("validated body name"),
            local_m: Vector2::new(pt[0], pt[1]),
            wrap,
        };
        Self {
            name: p.name.clone(),
            max_isometric_force_n: p.max_isometric_force_n(),
            optimal_length_m: p.optimal_length_m,
            max_velocity_m_s: p.max_velocity_lopt_per_s * p.optimal_length_m,
            cos_pennation: p.pennation_rad.cos(),
            origin: point(&p.origin.body, p.origin.point_m, None),
            via: p.via.iter().map(|v| point(&v.body, v.point_m, v.wrap)).collect(),
            heads: p
                .insertion
                .iter()
                .map(|i| Head { share: i.share, insertion: point(&i.body, i.point_m, None) })
                .collect(),
            force_length: p.force_length,
            force_velocity: p.force_velocity,
            passive: p.passive,
            damping_beta: p.damping.beta,
            damping_scaled_by_activation: p.damping.scaled_by_activation,
            activation: p.activation,
            inv_optimal_length: 1.0 / p.optimal_length_m,
            inv_max_velocity: 1.0 / (p.max_velocity_lopt_per_s * p.optimal_length_m),
        }
    }

    pub fn a_min(&self) -> f64 {
        self.activation.a_min()
    }

    /// Path length `L_M` and its gradient `∂L_M/∂q` (written into `dl_dq`, length n).
    pub fn path(&self, k: &Kinematics, dl_dq: &mut [f64]) -> f64 {
        self.path_n(dl_dq.len(), k, dl_dq)
    }

    /// [`Muscle::path`] for a chain of `n` joints (a constant in the specialized hot loop).
    ///
    /// Muscles with at most one via point and one to four heads (every preset) take
    /// [`Muscle::path_fixed`], the others [`Muscle::path_reference`]; both give the same bits.
    #[inline(always)]
    pub(crate) fn path_n(&self, n: usize, k: &Kinematics, dl_dq: &mut [f64]) -> f64 {
        let mut unused = Vector2::zeros();
        self.path_any::<false>(n, k, Vector2::zeros(), dl_dq, &mut unused)
    }

    /// [`Muscle::path_n`] with the origin displaced by `shift` (the hyoid). Also returns, in
    /// `origin_dir`, `Σ_h share_h·e_h` over the heads' first spans (unit vectors away from the
    /// origin), so that `∂L_M/∂origin = −origin_dir`: a moving origin lengthens the muscle at
    /// `−origin_dir·v_origin`.
    #[inline(always)]
    pub(crate) fn path_shifted_n(
        &self,
        n: usize,
        k: &Kinematics,
        shift: Vector2<f64>,
        dl_dq: &mut [f64],
        origin_dir: &mut Vector2<f64>,
    ) -> f64 {
        self.path_any::<true>(n, k, shift, dl_dq, origin_dir)
    }

    #[inline(always)]
    fn path_any<const SHIFT: bool>(
        &self,
        n: usize,
        k: &Kinematics,
        shift: Vector2<f64>,
        dl_dq: &mut [f64],
        origin_dir: &mut Vector2<f64>,
    ) -> f64 {
        if self.via.len() > 1 {
            return self.path_reference_any::<SHIFT>(n, k, shift, dl_dq, origin_dir);
        }
        // No soft segments (`SOFT` false): the layout's type is only a placeholder.
        let none = (None::<(&Soft, TongueSoft)>, &mut [][..]);
        match self.heads.len() {
            1 => self.path_fixed::<1, SHIFT, false, _>(n, k, shift, dl_dq, origin_dir, none),
            2 => self.path_fixed::<2, SHIFT, false, _>(n, k, shift, dl_dq, origin_dir, none),
            3 => self.path_fixed::<3, SHIFT, false, _>(n, k, shift, dl_dq, origin_dir, none),
            4 => self.path_fixed::<4, SHIFT, false, _>(n, k, shift, dl_dq, origin_dir, none),
            _ => self.path_reference_any::<SHIFT>(n, k, shift, dl_dq, origin_dir),
        }
    }

    /// [`Muscle::path_shifted_n`] for soft kinematics, with the length gradient of
    /// [`Muscle::length_gradient`] (`∂L_M/∂ℓ`, one per soft segment, into `dl_dlen`) from the
    /// same pass over the path: the same spans, unit vectors and sums as the two calls give, so
    /// the same bits. `layout` says which segments are soft (`&soft.index`, or [`TongueSoft`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn path_soft_n<L: Layout>(
        &self,
        n: usize,
        k: &Kinematics,
        soft: &Soft,
        layout: L,
        shift: Vector2<f64>,
        dl_dq: &mut [f64],
        dl_dlen: &mut [f64],
        origin_dir: &mut Vector2<f64>,
    ) -> f64 {
        let with = (Some((soft, layout)), dl_dlen);
        match (self.via.len(), self.heads.len()) {
            (0 | 1, 1) => self.path_fixed::<1, true, true, _>(n, k, shift, dl_dq, origin_dir, with),
            (0 | 1, 2) => self.path_fixed::<2, true, true, _>(n, k, shift, dl_dq, origin_dir, with),
            (0 | 1, 3) => self.path_fixed::<3, true, true, _>(n, k, shift, dl_dq, origin_dir, with),
            (0 | 1, 4) => self.path_fixed::<4, true, true, _>(n, k, shift, dl_dq, origin_dir, with),
            _ => {
                let length = self.path_reference_any::<true>(n, k, shift, dl_dq, origin_dir);
                self.length_gradient(k, soft, shift, with.1);
                length
            }
        }
    }

    /// The path of a muscle with `NH` heads and at most one via point, straight-line code.
    ///
    /// Each point is placed once; head h's route is origin → ins_h, or origin → via → ins_h when
    /// the via is active for it (the reference's side test, on the same values). The shared span
    /// origin → via is computed once, and the heads' last spans start_h → ins_h two per SIMD pair
    /// (square root and division packed). Lengths and gradients are then summed in the
    /// reference's order, head by head and span by span, so every result is bit-identical to
    /// [`Muscle::path_reference`].
    ///
    /// With `SOFT` (soft kinematics; `soft` = the chain's soft segments and the buffer for the
    /// length gradient) it also adds each span's `∂/∂ℓ` as [`Muscle::length_gradient`] does, in
    /// the same order.
    #[inline(always)]
    fn path_fixed<const NH: usize, const SHIFT: bool, const SOFT: bool, L: Layout>(
        &self,
        n: usize,
        k: &Kinematics,
        shift: Vector2<f64>,
        dl_dq: &mut [f64],
        origin_dir: &mut Vector2<f64>,
        soft: (Option<(&Soft, L)>, &mut [f64]),
    ) -> f64 {
        let dl_dq = &mut dl_dq[..n];
        let joint = &k.joint_m[..n];
        dl_dq.fill(0.0);
        let (soft, dl_dlen) = soft;
        if SOFT {
            dl_dlen.fill(0.0);
        }
        let heads: &[Head; NH] = self.heads[..NH].try_into().expect("NH heads");
        let (ob, mut op) = (self.origin.body, k.point(self.origin.body, self.origin.local_m));
        if SHIFT {
            op += shift;
        }
        let via = self.via.first();
        let (vb, vp) = via.map_or((ob, op), |v| (v.body, k.point(v.body, v.local_m)));
        // Each head's insertion, and whether the via (if any) is in its path; heads that skip the
        // via start their last span at the origin.
        let mut ins_body = [0usize; NH];
        let mut ins = [Vector2::zeros(); NH];
        let mut active = [false; NH];
        let mut start_body = [ob; NH];
        let mut start = [op; NH];
        let (ox, vx) = (self.origin.local_m.x, via.map_or(0.0, |v| v.local_m.x));
        let mut start_x = [ox; NH];
        for h in 0..NH {
            ins_body[h] = heads[h].insertion.body;
            ins[h] = k.point(ins_body[h], heads[h].insertion.local_m);
            active[h] = match via {
                None => false,
                Some(PathPoint { wrap: None, .. }) => true,
                Some(PathPoint { wrap: Some(side), .. }) => {
                    let c = cross(ins[h] - op, vp - op);
                    match side {
                        Side::Left => c > 0.0,
                        Side::Right => c < 0.0,
                    }
                }
            };
            if active[h] {
                (start_body[h], start[h], start_x[h]) = (vb, vp, vx);
            }
        }
        // Shared span origin → via.
        let (len_a, e_a) = if active.iter().any(|&a| a) {
            let d = vp - op;
            let len = d.norm();
            (len, d * (1.0 / len))
        } else {
            (0.0, Vector2::zeros())
        };
        // Last spans start_h → ins_h, two heads per SIMD pair.
        let (mut len, mut e) = ([0.0; NH], [Vector2::zeros(); NH]);
        for h in (0..NH).step_by(2) {
            let h1 = (h + 1).min(NH - 1);
            let (d0, d1) = (ins[h] - start[h], ins[h1] - start[h1]);
            let (x, y) = (F2::new(d0.x, d1.x), F2::new(d0.y, d1.y));
            // |d| as nalgebra's `norm` forms it: √(x·x + y·y); then e = d·(1/|d|).
            let l = (x * x + y * y).sqrt();
            let inv = F2::splat(1.0) / l;
            let (ex, ey) = ((x * inv).to_array(), (y * inv).to_array());
            len[h] = l.lo();
            e[h] = Vector2::new(ex[0], ey[0]);
            if h + 1 < NH {
                len[h + 1] = l.hi();
                e[h + 1] = Vector2::new(ex[1], ey[1]);
            }
        }
        let mut length = 0.0;
        if SHIFT {
            *origin_dir = Vector2::zeros();
            for h in 0..NH {
                *origin_dir += if active[h] { e_a } else { e[h] } * heads[h].share;
            }
        }
        for h in 0..NH {
            let share = heads[h].share;
            let mut head_len = 0.0;
            if active[h] {
                head_len += len_a;
                add_span_gradient(joint, (ob, op), (vb, vp), len_a, e_a, share, dl_dq);
                if let (true, Some(soft)) = (SOFT, soft) {
                    add_span_length_gradient(n, k, soft, (ob, ox), (vb, vx), len_a, e_a, share, dl_dlen);
                }
            }
            head_len += len[h];
            add_span_gradient(joint, (start_body[h], start[h]), (ins_body[h], ins[h]), len[h], e[h], share, dl_dq);
            if let (true, Some(soft)) = (SOFT, soft) {
                let (a, b) = ((start_body[h], start_x[h]), (ins_body[h], heads[h].insertion.local_m.x));
                add_span_length_gradient(n, k, soft, a, b, len[h], e[h], share, dl_dlen);
            }
            length += share * head_len;
        }
        length
    }

    /// The path as defined: head by head, each span computed where it is met. The reference
    /// for [`Muscle::path_n`] (and its fallback for very large muscles).
    #[cfg(test)]
    pub(crate) fn path_reference(&self, n: usize, k: &Kinematics, dl_dq: &mut [f64]) -> f64 {
        let mut unused = Vector2::zeros();
        self.path_reference_any::<false>(n, k, Vector2::zeros(), dl_dq, &mut unused)
    }

    fn path_reference_any<const SHIFT: bool>(
        &self,
        n: usize,
        k: &Kinematics,
        shift: Vector2<f64>,
        dl_dq: &mut [f64],
        origin_dir: &mut Vector2<f64>,
    ) -> f64 {
        let dl_dq = &mut dl_dq[..n];
        dl_dq.fill(0.0);
        let mut length = 0.0;
        let mut origin = (self.origin.body, k.point(self.origin.body, self.origin.local_m));
        if SHIFT {
            origin.1 += shift;
            *origin_dir = Vector2::zeros();
        }
        for head in &self.heads {
            let ins = (head.insertion.body, k.point(head.insertion.body, head.insertion.local_m));
            let mut prev = origin;
            let mut head_len = 0.0;
            for (j, via) in self.via.iter().enumerate() {
                let here = (via.body, k.point(via.body, via.local_m));
                if let Some(side) = via.wrap {
                    let next = self.via.get(j + 1).map_or(ins.1, |v| k.point(v.body, v.local_m));
                    let c = cross(next - prev.1, here.1 - prev.1);
                    let on_side = match side {
                        Side::Left => c > 0.0,
                        Side::Right => c < 0.0,
                    };
                    if !on_side {
                        continue;
                    }
                }
                if SHIFT && prev == origin {
                    *origin_dir += (here.1 - origin.1).normalize() * head.share;
                }
                head_len += Self::add_span(k, prev, here, head.share, dl_dq);
                prev = here;
            }
            if SHIFT && prev == origin {
                *origin_dir += (ins.1 - origin.1).normalize() * head.share;
            }
            head_len += Self::add_span(k, prev, ins, head.share, dl_dq);
            length += head.share * head_len;
        }
        length
    }

    /// `∂L_M/∂ℓ_j` for the length coordinates of the soft segments (written into `dl_dlen`, one
    /// per soft segment), for the soft kinematics in `k` and the origin displaced by `shift`.
    /// The route (which conditional via points are in the path) is decided as in the length.
    pub fn length_gradient(&self, k: &Kinematics, soft: &Soft, shift: Vector2<f64>, dl_dlen: &mut [f64]) {
        dl_dlen.fill(0.0);
        fn place<'a>(k: &Kinematics, p: &'a PathPoint) -> (&'a PathPoint, Vector2<f64>) {
            (p, k.point(p.body, p.local_m))
        }
        let origin = (&self.origin, k.point(self.origin.body, self.origin.local_m) + shift);
        for head in &self.heads {
            let ins = place(k, &head.insertion);
            let mut prev = origin;
            for (j, via) in self.via.iter().enumerate() {
                let here = place(k, via);
                if let Some(side) = via.wrap {
                    let next = self.via.get(j + 1).map_or(ins.1, |v| k.point(v.body, v.local_m));
                    let c = cross(next - prev.1, here.1 - prev.1);
                    let on_side = match side {
                        Side::Left => c > 0.0,
                        Side::Right => c < 0.0,
                    };
                    if !on_side {
                        continue;
                    }
                }
                Self::add_span_length_gradient(k, soft, prev, here, head.share, dl_dlen);
                prev = here;
            }
            Self::add_span_length_gradient(k, soft, prev, ins, head.share, dl_dlen);
        }
    }

    #[inline]
    fn add_span_length_gradient(
        k: &Kinematics,
        soft: &Soft,
        a: (&PathPoint, Vector2<f64>),
        b: (&PathPoint, Vector2<f64>),
        share: f64,
        dl_dlen: &mut [f64],
    ) {
        let d = b.1 - a.1;
        let len = d.norm();
        if len <= 1e-12 {
            return;
        }
        let e = d * (1.0 / len);
        for (j, g) in dl_dlen.iter_mut().enumerate() {
            let db = soft.point_length_partial(k, b.0.body, b.0.local_m.x, j);
            let da = soft.point_length_partial(k, a.0.body, a.0.local_m.x, j);
            *g += share * e.dot(&(db - da));
        }
    }

    /// Share-weighted length with every via point ignored (tests: tells whether a path wraps).
    #[cfg(test)]
    fn path_reference_straight(&self, k: &Kinematics) -> f64 {
        let origin = k.point(self.origin.body, self.origin.local_m);
        self.heads.iter().map(|h| h.share * (k.point(h.insertion.body, h.insertion.local_m) - origin).norm()).sum()
    }

    /// Length of the straight span a→b; adds `share · ∂|b − a|/∂q` to `dl_dq`.
    #[inline(always)]
    fn add_span(
        k: &Kinematics,
        a: (usize, Vector2<f64>),
        b: (usize, Vector2<f64>),
        share: f64,
        dl_dq: &mut [f64],
    ) -> f64 {
        let d = b.1 - a.1;
        let len = d.norm();
        if len > 1e-12 {
            add_span_gradient(&k.joint_m[..dl_dq.len()], a, b, len, d * (1.0 / len), share, dl_dq);
        }
        len
    }

    /// Force along the path for activation `a`, length `length_m` and lengthening rate
    /// `velocity_m_s`: `F_M = max(0, F_CE + F_PE + F_D)·cos α`.
    #[inline(always)]
    pub fn force(&self, activation: f64, length_m: f64, velocity_m_s: f64) -> MuscleOutput {
        let f0 = self.max_isometric_force_n;
        let x = length_m * self.inv_optimal_length;
        let v_len = velocity_m_s * self.inv_max_velocity;
        let ce = activation * f0 * force_length(&self.force_length, x) * force_velocity(&self.force_velocity, -v_len);
        let pe = f0 * passive_force(&self.passive, x);
        let scale = if self.damping_scaled_by_activation { activation } else { 1.0 };
        let d = self.damping_beta * scale * f0 * v_len;
        let cp = self.cos_pennation;
        MuscleOutput {
            length_m,
            velocity_m_s,
            excitation: f64::NAN,
            activation,
            force_n: (ce + pe + d).max(0.0) * cp,
            force_ce_n: ce * cp,
            force_pe_n: pe * cp,
            force_damping_n: d * cp,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Chain;

    const FL: ForceLength = ForceLength::Parabola { ap: -4.0, bp: 8.0, cp: -3.0, pt1: 0.5, pt2: 1.5 };
    const FV: ForceVelocity = ForceVelocity::HillFitzhugh { a: 0.25, b: 1.8, c: 7.56 };

    #[test]
    fn isom_peaks_at_one_at_optimal_length() {
        assert!((force_length(&FL, 1.0) - 1.0).abs() < 1e-15);
        for x in [0.6, 0.9, 0.99, 1.01, 1.2, 1.4] {
            assert!(force_length(&FL, x) < 1.0);
        }
        let g = ForceLength::Gaussian { gamma: 0.45 };
        assert!((force_length(&g, 1.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn isom_is_zero_outside_pt1_pt2() {
        for x in [0.0, 0.2, 0.499, 1.501, 2.0, 5.0] {
            assert_eq!(force_length(&FL, x), 0.0);
        }
    }

    #[test]
    fn isot_endpoints_and_continuity() {
        assert!((force_velocity(&FV, 0.0) - 1.0).abs() < 1e-15);
        assert!(force_velocity(&FV, 1.0).abs() < 1e-15);
        assert_eq!(force_velocity(&FV, 1.5), 0.0);
        let eps = 1e-9;
        assert!((force_velocity(&FV, eps) - force_velocity(&FV, -eps)).abs() < 1e-7);
        // Lengthening plateau approaches B + (B-1)A/C.
        let plateau = 1.8 + 0.8 * 0.25 / 7.56;
        assert!((force_velocity(&FV, -1e6) - plateau).abs() < 1e-4);

        let s_short = (force_velocity(&FV, 1e-6) - 1.0) / 1e-6;
        let s_len = (1.0 - force_velocity(&FV, -1e-6)) / 1e-6;
        // (B - 1)(1 + C/A) / (1 + 1/A) = 0.8 * 31.24 / 5 = 5.0 (Katz 1939 measured ~6x).
        assert!((s_len / s_short - 5.0).abs() < 0.01, "{}", s_len / s_short);
    }

    #[test]
    fn passive_is_zero_below_lpo() {
        let pe = Passive::Exponential { ppo: 2.0, lpo: 1.3 };
        for x in [0.0, 0.5, 1.0, 1.29, 1.3] {
            assert_eq!(passive_force(&pe, x), 0.0);
        }
        assert!(passive_force(&pe, 1.4) > 0.0);
        let th = Passive::Thelen2003 { k_pe: 4.0, strain_at_one_norm_force: 0.6 };
        assert_eq!(passive_force(&th, 0.9), 0.0);
        assert!((passive_force(&th, 1.6) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn activation_never_drops_below_a_min() {
        let act = Activation::TwoRate { k1_per_s: 46.7, k2_per_s: 20.0, a_min: 0.001 };
        assert!(activation_rate(&act, 0.0, 0.001).abs() < 1e-18);
        assert!(activation_rate(&act, 0.0, 0.5) < 0.0);
        assert!(activation_rate(&act, 1.0, 0.5) > 0.0);
    }

    fn model_muscle(name: &str) -> (Chain, Muscle, PlantParams) {
        let p = PlantParams::preset("litoria-caerulea").unwrap();
        let c = Chain::from_params(&p);
        let m = Muscle::from_params(&p.muscles[p.muscle_index(name).unwrap()], &p);
        (c, m, p)
    }

    #[test]
    fn path_gradient_matches_finite_differences() {
        for name in ["gg", "hg"] {
            let (c, m, _) = model_muscle(name);
            let mut k = Kinematics::new(4);
            for q in [[0.0, 3.0, 0.1, -0.1], [-0.6, 1.2, 0.4, 0.3], [-0.3, -0.5, 0.6, 0.2], [-0.8, 0.2, -0.3, 0.5]] {
                let mut g = [0.0; 4];
                c.kinematics(&q, &[0.0; 4], &mut k);
                m.path(&k, &mut g);
                for r in 0..4 {
                    let h = 1e-7;
                    let mut qp = q;
                    let mut qm = q;
                    qp[r] += h;
                    qm[r] -= h;
                    let mut scratch = [0.0; 4];
                    c.kinematics(&qp, &[0.0; 4], &mut k);
                    let lp = m.path(&k, &mut scratch);
                    c.kinematics(&qm, &[0.0; 4], &mut k);
                    let lm = m.path(&k, &mut scratch);
                    let fd = (lp - lm) / (2.0 * h);
                    assert!((fd - g[r]).abs() < 1e-7, "{name} q={q:?} r={r}: fd {fd} vs {}", g[r]);
                }
            }
        }
    }

    #[test]
    fn hg_is_slack_at_rest() {
        let (c, m, _) = model_muscle("hg");
        let mut k = Kinematics::new(4);
        c.kinematics(&[0.0, std::f64::consts::PI, 0.0, 0.0], &[0.0; 4], &mut k);
        let mut g = [0.0; 4];
        let l = m.path(&k, &mut g);
        let x = l / m.optimal_length_m;
        assert!(x < 0.5, "HG x at rest = {x}");
        assert_eq!(m.force(1.0, l, 0.0).force_n, 0.0);
    }

    #[test]
    fn hg_wraps_over_the_symphysis_when_the_tongue_hangs_below_the_jaw() {
        let (c, m, _) = model_muscle("hg");
        let mut k = Kinematics::new(4);
        // Gape 20 deg, tongue pointing down in front of the jaw tip.
        let q = [-0.35, -1.2, 0.0, 0.0];
        c.kinematics(&q, &[0.0; 4], &mut k);
        let mut g = [0.0; 4];
        let l = m.path(&k, &mut g);
        let origin = k.point(0, m.origin.local_m);
        let tip = k.joint_m[1];
        let straight: f64 =
            m.heads.iter().map(|h| h.share * (k.point(h.insertion.body, h.insertion.local_m) - origin).norm()).sum();
        let wrapped: f64 = m
            .heads
            .iter()
            .map(|h| h.share * ((tip - origin).norm() + (k.point(h.insertion.body, h.insertion.local_m) - tip).norm()))
            .sum();
        assert!((l - wrapped).abs() < 1e-15, "{l} vs wrapped {wrapped}");
        assert!(wrapped > straight);
    }
    #[test]
    fn fast_path_is_bit_identical_to_the_reference() {
        // Random configurations of the preset muscles and of variants with other via points
        // (unconditional, wrapping left or right, on other bodies), 1-4 heads on bodies before
        // and after the origin: length and gradient must match the reference bit for bit.
        let p = PlantParams::preset("litoria-caerulea").unwrap();
        let c = Chain::from_params(&p);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let base: Vec<Muscle> = p.muscles.iter().map(|m| Muscle::from_params(m, &p)).collect();
        let mut muscles = base.clone();
        for (i, m) in base.iter().enumerate() {
            for (via_body, wrap) in [(1, Some(Side::Right)), (2, None), (0, Some(Side::Left)), (3, Some(Side::Left))] {
                let mut v = m.clone();
                v.via = vec![PathPoint { body: via_body, local_m: Vector2::new(0.002, 0.001 * i as f64), wrap }];
                for n_heads in 1..=4 {
                    let mut w = v.clone();
                    w.heads = (0..n_heads)
                        .map(|h| Head {
                            share: 1.0 / n_heads as f64,
                            insertion: PathPoint {
                                body: (h + 1 + i) % 5,
                                local_m: Vector2::new(0.001 * h as f64, 0.0005),
                                wrap: None,
                            },
                        })
                        .collect();
                    w.origin.body = (i + n_heads) % 5;
                    muscles.push(w.clone());
                    w.via.clear();
                    muscles.push(w);
                }
            }
        }
        let mut k = Kinematics::new(4);
        let (mut g_fast, mut g_ref) = ([0.0; 4], [0.0; 4]);
        let mut wrapped = 0;
        for trial in 0..20_000 {
            let q: [f64; 4] = std::array::from_fn(|_| (2.0 * next() - 1.0) * 3.5);
            c.kinematics(&q, &[0.0; 4], &mut k);
            let m = &muscles[trial % muscles.len()];
            let l_fast = m.path_n(4, &k, &mut g_fast);
            let l_ref = m.path_reference(4, &k, &mut g_ref);
            assert_eq!(l_fast.to_bits(), l_ref.to_bits(), "length, muscle {} q={q:?}", trial % muscles.len());
            for r in 0..4 {
                assert_eq!(
                    g_fast[r].to_bits(),
                    g_ref[r].to_bits(),
                    "dL/dq_{r}, muscle {} q={q:?}",
                    trial % muscles.len()
                );
            }
            if m.name == "hg" && m.via == base[1].via && (l_ref - m.path_reference_straight(&k)).abs() > 1e-12 {
                wrapped += 1;
            }
        }
        assert!(wrapped > 100, "the wrapping branch was exercised only {wrapped} times");
    }
}
