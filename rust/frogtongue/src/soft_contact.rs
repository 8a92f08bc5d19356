//! The mouth's contacts for a chain with soft segments: [`crate::mouth`]'s capsule–bone
//! contacts and law, evaluated with feature lists that stay valid while the capsules thin, and
//! the contacts' generalized forces on the length coordinates added in the same pass.
//!
//! [`crate::mouth::Mouth::apply`] followed by [`crate::soft::Soft::add_contact_forces`] is the
//! definition: for soft kinematics it scans every feature at every evaluation (a soft capsule's
//! radius `r₀/√λ` changes with its length, which its feature lists do not allow for). Here the
//! lists allow for it. A feature's distance from contact (an endpoint's distance from an edge,
//! a corner's from the capsule axis, or a box gap, less the radius r) is 1-Lipschitz in the
//! capsule's endpoints and decreases by exactly as much as r grows, so while every joint has
//! moved less than `reach − max(0, r − r_built)` in the bone's frame since the list was built,
//! no feature left out can touch: the listed features give exactly the full scan's contacts, in
//! its order, with the same arithmetic, and so the same bits (a test pins this). The quiet path
//! (no bone with a feature near) allows for the radii in the same way.

use nalgebra::Vector2;

use crate::chain::{cross, perp, Kinematics};
use crate::mouth::{corner_touch, end_edge_touch, Bone, ContactLaw, ContactPoint, ContactScratch, Frame, Mouth, Near};
use crate::soft::Soft;

/// One bone's feature list, how far the tongue may move before it must be rebuilt, and where
/// the joints and radii were when it was built.
#[derive(Debug, Clone, Default)]
struct FeatureCache {
    /// The features [`Bone::scan`] kept, in its order.
    features: Vec<Near>,
    /// −∞ = no valid list.
    reach_m: f64,
    built_m: Vec<Vector2<f64>>,
    /// Capsule radius per segment when the list was built.
    built_radius_m: Vec<f64>,
}

/// Where the tongue was when no bone had a feature within reach.
#[derive(Debug, Clone, Default)]
struct Anchor {
    joint_m: Vec<Vector2<f64>>,
    frame: Vec<(f64, f64, Vector2<f64>, f64)>,
    radius_m: Vec<f64>,
    /// −∞ = not anchored.
    reach_m: f64,
}

/// Per-evaluation work buffers and the feature lists carried between evaluations.
#[derive(Debug, Clone, Default)]
pub struct SoftContactScratch {
    sum_u: Vec<f64>,
    sum_up: Vec<Vector2<f64>>,
    local_m: Vec<Vector2<f64>>,
    /// Capsule radius per segment now (0 without a capsule).
    radius_m: Vec<f64>,
    cache: Vec<FeatureCache>,
    anchor: Anchor,
}

/// Largest growth of the capsule radius of the segments in `pairs` since `then`.
#[inline(always)]
fn radius_growth(pairs: &[(usize, bool)], now: &[f64], then: &[f64]) -> f64 {
    let mut g: f64 = 0.0;
    for &(seg, _) in pairs {
        let d = now[seg] - then[seg];
        g = if d > g { d } else { g };
    }
    g
}

/// The mouth's geometry and law for soft kinematics.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftContact {
    bones: Vec<Bone>,
    radius_m: Vec<Option<f64>>,
    law: ContactLaw,
    max_contacts: usize,
    skin_m: f64,
}

impl SoftContact {
    pub fn new(mouth: &Mouth) -> Self {
        let bones = mouth.bones.clone();
        let max_contacts = bones.iter().map(Bone::max_features).sum();
        // The mouth's skin (5 % of the largest radius); any skin gives the same contacts.
        let skin_m = mouth.radius_m.iter().flatten().cloned().fold(0.0, f64::max) * 0.05;
        Self { bones, radius_m: mouth.radius_m.clone(), law: mouth.law.clone(), max_contacts, skin_m }
    }

    pub fn scratch(&self, n: usize) -> SoftContactScratch {
        SoftContactScratch {
            sum_u: vec![0.0; n + 1],
            sum_up: vec![Vector2::zeros(); n + 1],
            local_m: vec![Vector2::zeros(); n + 1],
            radius_m: vec![0.0; n],
            cache: self
                .bones
                .iter()
                .map(|b| FeatureCache {
                    features: Vec::with_capacity(b.max_features()),
                    reach_m: f64::NEG_INFINITY,
                    built_m: vec![Vector2::zeros(); n + 1],
                    built_radius_m: vec![0.0; n],
                })
                .collect(),
            anchor: Anchor {
                joint_m: vec![Vector2::zeros(); n + 1],
                frame: vec![(1.0, 0.0, Vector2::zeros(), 0.0); self.bones.len()],
                radius_m: vec![0.0; n],
                reach_m: f64::NEG_INFINITY,
            },
        }
    }

    /// Most contacts at once (the capacity of [`ContactScratch::points`] it records into).
    pub fn max_contacts(&self) -> usize {
        self.max_contacts
    }

    /// Every contact for the soft kinematics in `k` and the joint rates `u` (n): adds the
    /// generalized forces on the angles to `gen_force[..n]` and on the lengths to
    /// `gen_force[n..]`, exactly as [`Mouth::apply`] and [`Soft::add_contact_forces`] do.
    /// `RECORD`: also record the contacts in `rec` as [`Mouth::apply`] does (the observables'
    /// path; the equations of motion need only the generalized forces).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn apply<const RECORD: bool>(
        &self,
        k: &Kinematics,
        u: &[f64],
        soft: &Soft,
        cs: &mut SoftContactScratch,
        rec: &mut ContactScratch,
        gen_force: &mut [f64],
    ) {
        let n = u.len();
        let (gen_force, q_len) = gen_force.split_at_mut(n);
        let SoftContactScratch { sum_u, sum_up, local_m, radius_m, cache, anchor } = cs;
        if RECORD {
            rec.points.clear();
            rec.bone_force_n.fill(0.0);
            rec.bone_depth_m.fill(0.0);
            rec.generalized_force_n_m[..n].fill(0.0);
        }
        // Every slice of length n (a constant in the specialized derivative: unrolled loops).
        let radius_now = &mut radius_m[..n];
        for (r, (r0, thin)) in radius_now.iter_mut().zip(self.radius_m[..n].iter().zip(&k.thinning[..n])) {
            *r = r0.map_or(0.0, |r0| r0 * thin);
        }
        if anchor.reach_m > 0.0 {
            if self.still_clear(anchor, k, radius_now) {
                return;
            }
            anchor.reach_m = f64::NEG_INFINITY;
        }
        let mut sums_ready = false;
        let mut clear_reach = f64::INFINITY;
        for (bi, (bone, fc)) in self.bones.iter().zip(cache.iter_mut()).enumerate() {
            let (j_lo, j_hi) = bone.joints;
            if j_lo > j_hi {
                continue;
            }
            let frame = Frame::of(k, bone.body);
            // The list holds while every joint has moved less than the reach less the growth of
            // the radii (strict, and false for NaN).
            let grow = radius_growth(&bone.pairs, radius_m, &fc.built_radius_m);
            let lim = fc.reach_m - grow;
            let lim2 = lim * lim;
            let mut within = lim > 0.0;
            let (world, local, built) = (&k.joint_m[j_lo..=j_hi], &mut local_m[j_lo..=j_hi], &fc.built_m[j_lo..=j_hi]);
            let mut moved2: f64 = 0.0;
            for ((w, l), b) in world.iter().zip(local.iter_mut()).zip(built) {
                *l = frame.to_local(*w);
                let d2 = (*l - b).norm_squared();
                within &= d2 < lim2;
                moved2 = if d2 > moved2 { d2 } else { moved2 };
            }
            let mut margin = lim - moved2.sqrt();
            if !within {
                self.rebuild(bone, &local_m[..=j_hi], radius_m, fc);
                margin = fc.reach_m;
            }
            clear_reach = if fc.features.is_empty() { clear_reach.min(margin) } else { 0.0 };
            for f in &fc.features {
                let (seg, touch) = match *f {
                    Near::EndEdge { pair, joint, edge } => {
                        let seg = bone.pairs[pair].0;
                        let e = &bone.edges[edge];
                        (seg, end_edge_touch(local_m[joint], e.a, e.t, e.n, e.len, radius_m[seg]))
                    }
                    Near::Corner { pair, corner } => {
                        let seg = bone.pairs[pair].0;
                        let cr = &bone.corners[corner];
                        (seg, corner_touch(local_m[seg], local_m[seg + 1], cr.v, cr.t_in, cr.t_out, radius_m[seg]))
                    }
                };
                let Some((c_l, n_l, depth)) = touch else {
                    continue;
                };
                if !sums_ready {
                    sum_u[0] = 0.0;
                    sum_up[0] = Vector2::zeros();
                    for (r, (&ur, p)) in u.iter().zip(&k.joint_m[..n]).enumerate() {
                        sum_u[r + 1] = sum_u[r] + ur;
                        sum_up[r + 1] = sum_up[r] + p * ur;
                    }
                    sums_ready = true;
                }
                let cw = frame.rotate(c_l) + frame.o;
                let nw = frame.rotate(n_l);
                // Velocity of c as a point of the capsule's segment relative to the bone: the
                // joint rates, then the length rates at the capsule's material point (on its
                // axis, r − δ from c along n; the bone rides on a rigid body proximal to every
                // soft segment: validated).
                let (j0, j1) = (bone.body, seg + 1);
                let w = sum_u[j1] - sum_u[j0];
                let m = sum_up[j1] - sum_up[j0];
                let mut v_rel = perp(cw * w - m);
                let r = radius_m[seg];
                v_rel += k.axial_point_velocity(seg, cw + nw * (r - depth));
                let mut depth_rate = -nw.dot(&v_rel);
                // The thinning radius r/√λ changes the depth at ṙ = −r·v/(2ℓ).
                depth_rate -= r * k.length_rate_m_s[seg] / (2.0 * k.length_m[seg]);
                let fnorm = self.law.normal_force_n(depth, depth_rate);
                let tw = perp(nw);
                let vt = tw.dot(&v_rel);
                let ft = self.law.friction_force_n(fnorm, vt);
                let f = nw * fnorm + tw * ft;
                let joints = k.joint_m[j0..j1].iter();
                if RECORD {
                    let (g, gc) = (&mut gen_force[j0..j1], &mut rec.generalized_force_n_m[j0..j1]);
                    for ((p, gr), gcr) in joints.zip(g.iter_mut()).zip(gc.iter_mut()) {
                        let q = cross(cw - p, f);
                        *gr += q;
                        *gcr += q;
                    }
                    rec.bone_force_n[bi] += fnorm;
                    rec.bone_depth_m[bi] = rec.bone_depth_m[bi].max(depth);
                    rec.points.push(ContactPoint {
                        bone: bi,
                        segment: seg,
                        point_m: cw,
                        normal: nw,
                        depth_m: depth,
                        normal_force_n: fnorm,
                        friction_force_n: ft,
                    });
                } else {
                    for (p, gr) in joints.zip(gen_force[j0..j1].iter_mut()) {
                        *gr += cross(cw - p, f);
                    }
                }
                // The length coordinates, as `Soft::add_contact_forces` (the same force, formed
                // the same way): the capsule's thinning, then the axis moving with the lengths
                // of its own and the proximal soft segments.
                let f = nw * fnorm + perp(nw) * ft;
                if let (Some(j), Some(r0)) = (soft.index[seg], self.radius_m[seg]) {
                    q_len[j] += fnorm * r0 * k.thinning[seg] / (2.0 * k.length_m[seg]);
                }
                for (j, ax) in soft.axial.iter().enumerate() {
                    let s = ax.segment;
                    if s < seg {
                        q_len[j] += f.dot(&Vector2::new(k.cos[s], k.sin[s]));
                    } else if s == seg {
                        let e = Vector2::new(k.cos[s], k.sin[s]);
                        let r = self.radius_m[seg].unwrap_or(0.0) * k.thinning[seg];
                        let axis = cw + nw * (r - depth);
                        q_len[j] += f.dot(&e) * ((axis - k.joint_m[s]).dot(&e) / k.length_m[s]);
                    }
                }
            }
        }
        if clear_reach > 0.0 {
            self.set_anchor(anchor, k, radius_m, clear_reach);
        }
    }

    fn set_anchor(&self, anchor: &mut Anchor, k: &Kinematics, radius_m: &[f64], reach_m: f64) {
        let n1 = anchor.joint_m.len();
        anchor.joint_m.copy_from_slice(&k.joint_m[..n1]);
        anchor.radius_m.copy_from_slice(radius_m);
        for (f, bone) in anchor.frame.iter_mut().zip(&self.bones) {
            let frame = Frame::of(k, bone.body);
            let (lo, hi) = bone.joints;
            let far = k.joint_m[lo..=hi.max(lo).min(n1 - 1)].iter().map(|p| (p - frame.o).norm()).fold(0.0, f64::max);
            *f = (frame.c, frame.s, frame.o, far);
        }
        anchor.reach_m = reach_m - 1e-12;
    }

    /// Whether every joint is still provably closer than the anchor's reach, less the growth of
    /// every capsule radius, to where it was, in every bone's frame (as the mouth's quiet path).
    /// `radius_m`: one per segment.
    #[inline(always)]
    fn still_clear(&self, anchor: &Anchor, k: &Kinematics, radius_m: &[f64]) -> bool {
        let n1 = radius_m.len() + 1;
        let mut moved2: f64 = 0.0;
        for (p, a) in k.joint_m[..n1].iter().zip(&anchor.joint_m[..n1]) {
            let d2 = (p - a).norm_squared();
            moved2 = if d2 > moved2 { d2 } else { moved2 };
        }
        let mut turn: f64 = 0.0;
        let mut grow: f64 = 0.0;
        for (&(c, s, o, far), bone) in anchor.frame.iter().zip(&self.bones) {
            if bone.body != 0 {
                let f = Frame::of(k, bone.body);
                let d = (f.c - c).abs() + (f.s - s).abs();
                let t = (f.o - o).abs().sum() + d * far;
                turn = if t > turn { t } else { turn };
            }
            let g = radius_growth(&bone.pairs, radius_m, &anchor.radius_m);
            grow = if g > grow { g } else { grow };
        }
        moved2.sqrt() + turn + grow < anchor.reach_m
    }

    /// Rebuild a bone's feature list from the joints in its frame (`local[j]`) and the radii
    /// now, as [`crate::mouth`]'s rebuild does.
    fn rebuild(&self, bone: &Bone, local: &[Vector2<f64>], radius_m: &[f64], fc: &mut FeatureCache) {
        fc.features.clear();
        let features = &mut fc.features;
        let reach = bone.scan(local, |seg| radius_m[seg], self.skin_m, |near| features.push(near));
        let finite = local.iter().all(|p| p.x.is_finite() && p.y.is_finite())
            && bone.pairs.iter().all(|&(seg, _)| radius_m[seg].is_finite());
        fc.reach_m = if finite { reach - 1e-12 } else { f64::NEG_INFINITY };
        fc.built_m[..local.len()].copy_from_slice(local);
        fc.built_radius_m.copy_from_slice(radius_m);
    }
}
