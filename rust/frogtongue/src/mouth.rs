//! The buccal cavity [proposed: not in the 2001 model]: bone outlines (the palate and skull in
//! the head frame, the lower jaw and buccal floor moving with the jaw) and smooth dissipative
//! contact between them and the tongue's capsules.
//!
//! **Geometry.** Each tongue segment is a capsule: its axis from its proximal to its distal joint,
//! inflated by its radius r. Each bone is a closed simple polygon in its body's frame, stored
//! counter-clockwise. For shallow penetration the capsule–polygon contact is exact with two
//! feature kinds, each owning its own Voronoi region so that no contact is counted twice:
//!
//! * **endpoint–edge**: a capsule endpoint (a circle of radius r) whose projection falls inside
//!   an edge; signed distance `d = (p − a)·n` along the edge's outward normal, depth `δ = r − d`;
//! * **corner–axis**: a convex vertex v of the polygon against the closest point q of the capsule
//!   axis, counted only while `q − v` lies in the vertex's normal cone; depth `δ = r − |q − v|`.
//!
//! (Against a straight edge the deepest point of a capsule is one of its endpoints, and where the
//! capsule passes a convex corner the corner feature takes over, so every point of the capsule is
//! covered.) Depths beyond r are ignored by the edge feature, so an edge never reaches through a
//! thin bone to the far side; the stiff law keeps real penetrations a small fraction of that.
//!
//! **Law.** Hunt & Crossley (1975): `F_n = k·δⁿ·max(0, 1 + 3/2·c·δ̇)`, smooth at contact, no
//! sticking at separation, energy-conserving for c = 0; regularized Coulomb friction
//! `F_t = −μ·F_n·v_t/√(v_t² + v_s²)`. The contact force acts at the bone's contact point c on both
//! bodies, so through the point Jacobians it gives `Q_r = cross(c − p_r, F)` for the joints r
//! between the bone's body and the capsule's segment (joints that carry both bodies feel nothing:
//! the pair is internal to them).

use nalgebra::Vector2;

use crate::chain::{cross, perp, Kinematics};
use crate::linalg::F2;
use crate::params::{BoneParams, ContactParams, PlantParams};

/// An edge of a counter-clockwise polygon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Edge {
    pub(crate) a: Vector2<f64>,
    /// Unit direction a → b.
    pub(crate) t: Vector2<f64>,
    pub(crate) len: f64,
    /// Outward unit normal (right of the direction of travel).
    pub(crate) n: Vector2<f64>,
    /// The edge's bounding box (broad phase: a feature of this edge, or of the corner at its
    /// start `a`, can touch a capsule only if the capsule's box grown by r overlaps it).
    pub(crate) lo: Vector2<f64>,
    pub(crate) hi: Vector2<f64>,
}

/// A convex vertex with the directions of its incoming and outgoing edges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Corner {
    /// Index of the edge starting at this vertex (whose box contains it).
    pub(crate) edge: usize,
    pub(crate) v: Vector2<f64>,
    pub(crate) t_in: Vector2<f64>,
    pub(crate) t_out: Vector2<f64>,
}

/// One bone outline, fixed in a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    pub name: String,
    /// 0 = ground, i + 1 = segment i.
    pub body: usize,
    /// Vertices in the body frame, counter-clockwise.
    pub outline_m: Vec<Vector2<f64>>,
    pub(crate) edges: Vec<Edge>,
    pub(crate) corners: Vec<Corner>,
    pub(crate) bbox_min: Vector2<f64>,
    pub(crate) bbox_max: Vector2<f64>,
    /// The capsules tested against this bone: (segment index, whether its proximal end is also
    /// tested — only for the first one, so a joint shared by two capsules is tested once).
    pub(crate) pairs: Vec<(usize, bool)>,
    /// The joints whose positions its capsules use: (first, last), first > last without any.
    pub(crate) joints: (usize, usize),
    /// Per segment i, the weight w_i of its orientation's chord in the bound of how far those
    /// joints can have moved in the bone's frame (see [`Snapshot::moved`]).
    bound_weight_m: Vec<f64>,
}

impl Bone {
    fn new(p: &BoneParams, plant: &PlantParams, radii: &[Option<f64>]) -> Self {
        let body = plant.body_index(&p.body).expect("validated bone body");
        let mut pts: Vec<Vector2<f64>> = p.outline_m.iter().map(|v| Vector2::new(v[0], v[1])).collect();
        let area2: f64 = (0..pts.len()).map(|i| cross(pts[i], pts[(i + 1) % pts.len()])).sum();
        if area2 < 0.0 {
            pts.reverse();
        }
        let m = pts.len();
        let edges: Vec<Edge> = (0..m)
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % m]);
                let d = b - a;
                let len = d.norm();
                let t = d / len;
                Edge { a, t, len, n: Vector2::new(t.y, -t.x), lo: a.inf(&b), hi: a.sup(&b) }
            })
            .collect();
        let corners = (0..m)
            .filter_map(|i| {
                let (t_in, t_out) = (edges[(i + m - 1) % m].t, edges[i].t);
                // A left turn of a counter-clockwise outline is a convex (outward-pointing) corner.
                (cross(t_in, t_out) > 0.0).then_some(Corner { edge: i, v: pts[i], t_in, t_out })
            })
            .collect();
        let mut bbox_min = pts[0];
        let mut bbox_max = pts[0];
        for v in &pts {
            bbox_min = bbox_min.inf(v);
            bbox_max = bbox_max.sup(v);
        }
        // Capsules on segments hinged distally of the bone's body, except the one hinged to it.
        let mut pairs = Vec::new();
        for (i, r) in radii.iter().enumerate() {
            if r.is_some() && i > body {
                let first = pairs.is_empty();
                pairs.push((i, first));
            }
        }
        let joints = match (pairs.first(), pairs.last()) {
            (Some(f), Some(l)) => (f.0, l.0 + 1),
            _ => (1, 0),
        };
        // Joint j of a rigid chain is p_j = Σ_{i<j} L_i·e_i (e_i = (cos, sin) of segment i's
        // angle, p_0 the fixed jaw joint); in the frame of body b (segment b − 1's, origin
        // p_{b−1}) it is Σ_{i=b−1}^{j−1} L_i·R_{b−1}ᵀe_i, whose i = b − 1 term is constant. A
        // change of e_i by the chord h_i moves R_{b−1}ᵀe_i by at most h_i + h_{b−1}, so every
        // joint j ≤ J moves at most Σ_{i=b}^{J−1} L_i·(h_i + h_{b−1}) (on the head, b = 0:
        // Σ_{i<J} L_i·h_i): the weights of the h_i.
        let mut bound_weight_m = vec![0.0; plant.segments.len()];
        if joints.0 <= joints.1 {
            for i in body..joints.1 {
                let l = plant.segments[i].length_m;
                bound_weight_m[i] += l;
                if body > 0 {
                    bound_weight_m[body - 1] += l;
                }
            }
        }
        Self {
            name: p.name.clone(),
            body,
            outline_m: pts,
            edges,
            corners,
            bbox_min,
            bbox_max,
            pairs,
            joints,
            bound_weight_m,
        }
    }

    /// Most contacts this bone can have at once (every feature of every paired capsule).
    pub(crate) fn max_features(&self) -> usize {
        self.pairs.iter().map(|&(_, prox)| (1 + prox as usize) * self.edges.len() + self.corners.len()).sum()
    }

    /// Signed distance of a point (body frame) to the outline: negative inside the bone.
    pub fn signed_distance(&self, p: Vector2<f64>) -> f64 {
        let mut best = f64::INFINITY;
        let mut inside = false;
        let m = self.outline_m.len();
        for i in 0..m {
            let (a, b) = (self.outline_m[i], self.outline_m[(i + 1) % m]);
            let e = b - a;
            let s = ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            best = best.min((p - (a + e * s)).norm());
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * e.x / e.y {
                inside = !inside;
            }
        }
        if inside {
            -best
        } else {
            best
        }
    }
}

/// Normal-force power law δⁿ, with the common exponents evaluated without `powf`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Power {
    One,
    ThreeHalves,
    Two,
    General(f64),
}

impl Power {
    #[inline(always)]
    fn of(self, d: f64) -> f64 {
        // The default exponent inline (one compare); the others out of line, so that the
        // match does not become a jump table in the hot path.
        if let Power::ThreeHalves = self {
            d * d.sqrt()
        } else {
            self.of_other(d)
        }
    }

    /// [`Power::of`] of each lane (the same operations lane-wise).
    #[inline(always)]
    fn of2(self, d: F2) -> F2 {
        if let Power::ThreeHalves = self {
            d * d.sqrt()
        } else {
            F2::new(self.of_other(d.lo()), self.of_other(d.hi()))
        }
    }

    #[inline(never)]
    fn of_other(self, d: f64) -> f64 {
        match self {
            Power::One => d,
            Power::ThreeHalves => d * d.sqrt(),
            Power::Two => d * d,
            Power::General(n) => d.powf(n),
        }
    }
}

/// The Hunt–Crossley law with regularized friction.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLaw {
    /// k in F_n = k·δⁿ (N/mⁿ).
    pub stiffness: f64,
    pub exponent: f64,
    power: Power,
    pub damping_s_per_m: f64,
    pub friction_coefficient: f64,
    pub friction_velocity_m_s: f64,
    /// 3/2·c, −μ and v_s² (the hot path's constants, formed as the law's formulas form them).
    damping_3_2: f64,
    neg_friction: f64,
    friction_velocity2: f64,
    /// The same constants in both lanes (the two-contact path's operands, loaded as they are).
    splat: LawSplat,
}

/// [`ContactLaw`]'s hot-path constants, each in both lanes of an [`F2`].
#[derive(Debug, Clone, Copy)]
struct LawSplat {
    stiffness: F2,
    damping_3_2: F2,
    neg_friction: F2,
    friction_velocity2: F2,
}

impl PartialEq for LawSplat {
    fn eq(&self, o: &Self) -> bool {
        let lanes = |v: F2| v.to_array();
        lanes(self.stiffness) == lanes(o.stiffness)
            && lanes(self.damping_3_2) == lanes(o.damping_3_2)
            && lanes(self.neg_friction) == lanes(o.neg_friction)
            && lanes(self.friction_velocity2) == lanes(o.friction_velocity2)
    }
}

impl ContactLaw {
    pub fn from_params(c: &ContactParams) -> Self {
        let n = c.exponent;
        let power = if n == 1.0 {
            Power::One
        } else if n == 1.5 {
            Power::ThreeHalves
        } else if n == 2.0 {
            Power::Two
        } else {
            Power::General(n)
        };
        let stiffness = c.force_at_reference_depth_n / c.reference_depth_m.powf(n);
        let (damping_3_2, neg_friction) = (1.5 * c.damping_s_per_m, -c.friction_coefficient);
        let friction_velocity2 = c.friction_velocity_m_s * c.friction_velocity_m_s;
        let splat = LawSplat {
            stiffness: F2::splat(stiffness),
            damping_3_2: F2::splat(damping_3_2),
            neg_friction: F2::splat(neg_friction),
            friction_velocity2: F2::splat(friction_velocity2),
        };
        Self {
            stiffness,
            exponent: n,
            power,
            damping_s_per_m: c.damping_s_per_m,
            friction_coefficient: c.friction_coefficient,
            friction_velocity_m_s: c.friction_velocity_m_s,
            damping_3_2,
            neg_friction,
            friction_velocity2,
            splat,
        }
    }

    /// Normal force (≥ 0) at depth `d` > 0 closing at `d_rate` (m/s, positive = deeper).
    #[inline(always)]
    pub fn normal_force_n(&self, d: f64, d_rate: f64) -> f64 {
        self.stiffness * self.power.of(d) * (1.0 + self.damping_3_2 * d_rate).max(0.0)
    }

    /// Regularized Coulomb friction along the tangent at slip velocity `vt` under normal force
    /// `fnorm`: `−μ·F_n·v_t/√(v_t² + v_s²)`.
    #[inline(always)]
    pub fn friction_force_n(&self, fnorm: f64, vt: f64) -> f64 {
        self.neg_friction * fnorm * vt / (vt * vt + self.friction_velocity2).sqrt()
    }

    /// [`ContactLaw::normal_force_n`] of two contacts at once (the same operations lane-wise,
    /// so the same bits).
    #[inline(always)]
    fn normal_force_n2(&self, d: F2, d_rate: F2) -> F2 {
        let c = &self.splat;
        c.stiffness * self.power.of2(d) * (F2::splat(1.0) + c.damping_3_2 * d_rate).max_zero()
    }

    /// [`ContactLaw::friction_force_n`] of two contacts at once (lane-wise, the same bits).
    #[inline(always)]
    fn friction_force_n2(&self, fnorm: F2, vt: F2) -> F2 {
        let c = &self.splat;
        c.neg_friction * fnorm * vt / (vt * vt + c.friction_velocity2).sqrt()
    }

    /// Elastic energy stored at depth `d`: k·δⁿ⁺¹/(n + 1).
    pub fn elastic_energy_j(&self, d: f64) -> f64 {
        if d > 0.0 {
            self.stiffness * self.power.of(d) * d / (self.exponent + 1.0)
        } else {
            0.0
        }
    }
}

/// One active contact (world frame), for the observables and the renderer.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactPoint {
    /// Index of the bone.
    pub bone: usize,
    /// Tongue segment index of the capsule.
    pub segment: usize,
    /// Contact point on the bone surface.
    pub point_m: Vector2<f64>,
    /// Unit normal out of the bone, toward the tongue.
    pub normal: Vector2<f64>,
    pub depth_m: f64,
    pub normal_force_n: f64,
    pub friction_force_n: f64,
}

/// The endpoint `p` of a capsule of radius `r` against the edge from `a` (unit direction `t`,
/// length `len`, outward normal `n`), all in the bone's frame: the contact point on the edge,
/// the normal out of the bone and the depth; None when the endpoint's projection falls outside
/// the edge or it does not touch.
#[inline(always)]
pub(crate) fn end_edge_touch(
    p: Vector2<f64>,
    a: Vector2<f64>,
    t: Vector2<f64>,
    n: Vector2<f64>,
    len: f64,
    r: f64,
) -> Option<(Vector2<f64>, Vector2<f64>, f64)> {
    let w = p - a;
    let along = w.dot(&t);
    if !(0.0..=len).contains(&along) {
        return None;
    }
    let d = w.dot(&n);
    if d >= r || d <= -r {
        return None;
    }
    Some((a + t * along, n, r - d))
}

/// The convex corner `v` (incoming and outgoing edge directions `t_in`, `t_out`) against the
/// axis `a`–`b` of a capsule of radius `r`, in the bone's frame: the corner, the normal from it
/// toward the axis's closest point and the depth; None outside the corner's normal cone or
/// without touching.
#[inline(always)]
pub(crate) fn corner_touch(
    a: Vector2<f64>,
    b: Vector2<f64>,
    v: Vector2<f64>,
    t_in: Vector2<f64>,
    t_out: Vector2<f64>,
    r: f64,
) -> Option<(Vector2<f64>, Vector2<f64>, f64)> {
    let ab = b - a;
    let inv_len2 = 1.0 / ab.norm_squared();
    let t = ((v - a).dot(&ab) * inv_len2).clamp(0.0, 1.0);
    let w = a + ab * t - v;
    let d2 = w.norm_squared();
    if d2 >= r * r || w.dot(&t_in) < 0.0 || w.dot(&t_out) > 0.0 {
        return None;
    }
    let d = d2.sqrt();
    if d <= 0.0 {
        return None;
    }
    Some((v, w / d, r - d))
}

/// A feature that [`Bone::scan`] keeps, by index into the bone's tables: the endpoint at joint
/// `joint` of the capsule of `pairs[pair]` against `edges[edge]`, or `corners[corner]` against
/// the axis of `pairs[pair]`'s capsule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Near {
    EndEdge { pair: usize, joint: usize, edge: usize },
    Corner { pair: usize, corner: usize },
}

impl Bone {
    /// The full scan of a feature-list rebuild, from the joints in the bone's frame (`local[j]`)
    /// and the capsule radius of each paired segment (`radius(seg)`): hands `keep` every
    /// feature less than `skin` from contact (or NaN), in the order its contacts are summed —
    /// broad phase on the bone's box, then each edge's box, then the feature — and returns the
    /// least distance from contact of any feature left out (the list's reach, before the
    /// allowance for rounding).
    #[inline(always)]
    pub(crate) fn scan(
        &self,
        local: &[Vector2<f64>],
        radius: impl Fn(usize) -> f64,
        skin: f64,
        mut keep: impl FnMut(Near),
    ) -> f64 {
        let mut reach = f64::INFINITY;
        for (pi, &(seg, proximal)) in self.pairs.iter().enumerate() {
            let r = radius(seg);
            let (a, b) = (local[seg], local[seg + 1]);
            let (lo, hi) = (a.inf(&b), b.sup(&a));
            // Broad phase: the capsule's box against the bone's (which holds every edge's).
            let gap = box_gap(lo, hi, self.bbox_min, self.bbox_max) - r;
            if gap >= skin {
                reach = reach.min(gap);
                continue;
            }
            // Mid phase: per edge (its endpoint features and the corner at its start).
            let ends: &[(Vector2<f64>, usize)] = if proximal { &[(b, seg + 1), (a, seg)] } else { &[(b, seg + 1)] };
            let near = |e: &Edge| box_gap(lo, hi, e.lo, e.hi) - r;
            for &(p, joint) in ends {
                for (i, e) in self.edges.iter().enumerate() {
                    let gap = near(e);
                    let slack = if gap >= skin {
                        gap
                    } else {
                        let w = p - e.a;
                        let along = w.dot(&e.t);
                        (-along).max(along - e.len).max(w.dot(&e.n).abs() - r)
                    };
                    if slack < skin || slack.is_nan() {
                        keep(Near::EndEdge { pair: pi, joint, edge: i });
                    } else {
                        reach = reach.min(slack);
                    }
                }
            }
            let ab = b - a;
            let inv_len2 = 1.0 / ab.norm_squared();
            for (ci, cr) in self.corners.iter().enumerate() {
                let gap = near(&self.edges[cr.edge]);
                let slack = if gap >= skin {
                    gap
                } else {
                    let t = ((cr.v - a).dot(&ab) * inv_len2).clamp(0.0, 1.0);
                    (a + ab * t - cr.v).norm() - r
                };
                if slack < skin || slack.is_nan() {
                    keep(Near::Corner { pair: pi, corner: ci });
                } else {
                    reach = reach.min(slack);
                }
            }
        }
        reach
    }
}

/// A contact feature that a rebuild of a bone's feature list found within reach of a capsule,
/// with the bone geometry its test reads and the capsule's radius at the rebuild copied in (the
/// hot path touches no other table; a rigid capsule's radius is a constant, and a soft one's
/// list is rebuilt at every evaluation).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Feature {
    /// The capsule endpoint at joint `joint` of segment `seg`'s capsule (radius `r`) against an
    /// edge (from `a`, unit direction `t`, length `len`, outward normal `n`).
    EndEdge { seg: u16, joint: u16, r: f64, a: Vector2<f64>, t: Vector2<f64>, n: Vector2<f64>, len: f64 },
    /// A convex corner `v` (incoming and outgoing edge directions `t_in`, `t_out`) against the
    /// axis of segment `seg`'s capsule (radius `r`).
    Corner { seg: u16, r: f64, v: Vector2<f64>, t_in: Vector2<f64>, t_out: Vector2<f64> },
}

impl Feature {
    fn end_edge(seg: usize, joint: usize, r: f64, e: &Edge) -> Self {
        Feature::EndEdge { seg: seg as u16, joint: joint as u16, r, a: e.a, t: e.t, n: e.n, len: e.len }
    }

    fn corner(seg: usize, r: f64, c: &Corner) -> Self {
        Feature::Corner { seg: seg as u16, r, v: c.v, t_in: c.t_in, t_out: c.t_out }
    }

    /// The contact of this feature against its capsule, from the world joint positions
    /// `joint`, each joint it reads moved into the bone's frame `frame` here (the same values
    /// as the exact check's) unless the bone is on the head (`ground`: the world's frame): the
    /// contact point on the bone and the normal out of it (bone frame), and the depth; None
    /// when it does not touch.
    #[inline(always)]
    fn touch_in(
        &self,
        joint: &[Vector2<f64>],
        frame: Frame,
        ground: bool,
    ) -> Option<(Vector2<f64>, Vector2<f64>, f64)> {
        let at = |j: usize| if ground { joint[j] } else { frame.to_local(joint[j]) };
        match *self {
            Feature::EndEdge { joint, r, a, t, n, len, .. } => end_edge_touch(at(joint as usize), a, t, n, len, r),
            Feature::Corner { seg, r, v, t_in, t_out } => {
                let seg = seg as usize;
                corner_touch(at(seg), at(seg + 1), v, t_in, t_out, r)
            }
        }
    }

    #[inline(always)]
    fn seg(&self) -> usize {
        match *self {
            Feature::EndEdge { seg, .. } | Feature::Corner { seg, .. } => seg as usize,
        }
    }

    #[inline(always)]
    fn radius_m(&self) -> f64 {
        match *self {
            Feature::EndEdge { r, .. } | Feature::Corner { r, .. } => r,
        }
    }
}

/// A touching feature found by the first pass of [`Mouth::apply`], in world coordinates: its
/// force is evaluated by the second pass, in the same order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Hit {
    bone: u32,
    /// The bone's body (the first joint between it and the capsule).
    body: u32,
    seg: u32,
    /// Contact point on the bone surface and the unit normal out of the bone.
    c: Vector2<f64>,
    n: Vector2<f64>,
    depth_m: f64,
    /// The capsule's radius (its feature's).
    r: f64,
}

/// One bone's feature list and how far the tongue may move before it must be rebuilt.
#[derive(Debug, Clone, Default)]
struct FeatureCache {
    /// The features within `skin` of contact when the list was built, in the order the full
    /// scan visits them (so contacts are emitted, and summed, in the same order either way).
    features: Vec<Feature>,
    /// Every feature left out needs every capsule point to move at least this far (in the
    /// bone's frame) to come into contact; −∞ = no valid list.
    reach_m: f64,
    /// Joint positions in the bone's frame when the list was built.
    built_m: Vec<Vector2<f64>>,
    /// How far (in the bone's frame) its joints may still move from the snapshot before the
    /// list could miss a feature; −∞ = no snapshot.
    slack_m: f64,
    /// The bound of [`Snapshot::moved`] (scratch).
    bound_m: f64,
}

/// Per-evaluation contact results (preallocated; pushing never reallocates), and the bones'
/// feature lists carried from one evaluation to the next.
#[derive(Debug, Clone, Default)]
pub struct ContactScratch {
    pub points: Vec<ContactPoint>,
    /// Per bone: summed normal force and deepest penetration.
    pub bone_force_n: Vec<f64>,
    pub bone_depth_m: Vec<f64>,
    /// The contacts' generalized force on each joint coordinate.
    pub generalized_force_n_m: Vec<f64>,
    /// Joint positions in the current bone's frame.
    local_m: Vec<Vector2<f64>>,
    cache: Vec<FeatureCache>,
    snapshot: Snapshot,
    /// Per segment: the chord of its orientation's change since the snapshot (scratch).
    chord: Vec<f64>,
    /// Σ_{r<j} u_r and Σ_{r<j} u_r·p_r for j = 0..=n (scratch: the contact velocities).
    rate_sum: Vec<f64>,
    moment_sum_m: Vec<Vector2<f64>>,
    /// The touching features of the evaluation (scratch: one entry per possible contact).
    hits: Vec<Hit>,
}

/// Where the tongue was when every bone's list was last checked exactly (the cheap first check
/// of [`Mouth::apply`]).
#[derive(Debug, Clone, Default)]
struct Snapshot {
    /// Per segment: the cosine and sine of its angle then.
    cos: Vec<f64>,
    sin: Vec<f64>,
    /// Whether every list was empty then (each bone's slack is in its [`FeatureCache`]).
    quiet: bool,
}

impl Snapshot {
    /// Take the snapshot at `k`, after every bone's list was checked there.
    fn take(&mut self, k: &Kinematics, quiet: bool) {
        self.quiet = quiet;
        let n = self.cos.len();
        self.cos.copy_from_slice(&k.cos[..n]);
        self.sin.copy_from_slice(&k.sin[..n]);
    }

    /// How far each bone's joints have at most moved, in its frame, since the snapshot, into
    /// its list's `bound_m` (NaN for a NaN state): Σ_i w_i·h_i with the bone's weights w_i (see
    /// [`Bone::new`]) and h_i the chord between segment i's orientations (cos, sin) now and
    /// then (rigid segments: the soft ones take the full scan). The positions' own rounding
    /// (~1e-17 m) is far inside the reach's allowance (1e-12 m).
    #[inline(always)]
    fn moved(&self, n: usize, k: &Kinematics, bones: &[Bone], chord: &mut [f64], lists: &mut [FeatureCache]) {
        let (cos, sin, chord) = (&k.cos[..n], &k.sin[..n], &mut chord[..n]);
        let (cos0, sin0) = (&self.cos[..n], &self.sin[..n]);
        for i in 0..n {
            let (dc, ds) = (cos[i] - cos0[i], sin[i] - sin0[i]);
            chord[i] = (dc * dc + ds * ds).sqrt();
        }
        for (fc, bone) in lists.iter_mut().zip(bones) {
            let w = &bone.bound_weight_m[..n];
            let mut sum = 0.0;
            for i in 0..n {
                sum += w[i] * chord[i];
            }
            fc.bound_m = sum;
        }
    }
}

/// Where a contact is emitted: the world transform of the bone's body.
#[derive(Clone, Copy)]
pub(crate) struct Frame {
    pub(crate) o: Vector2<f64>,
    pub(crate) c: f64,
    pub(crate) s: f64,
}

impl Frame {
    #[inline(always)]
    pub(crate) fn of(k: &Kinematics, body: usize) -> Self {
        if body == 0 {
            Self { o: Vector2::zeros(), c: 1.0, s: 0.0 }
        } else {
            Self { o: k.joint_m[body - 1], c: k.cos[body - 1], s: k.sin[body - 1] }
        }
    }

    /// [`Frame::of`] from the kinematics' joint positions, cosines and sines sliced once (the
    /// hot loops' form: no per-call reload of the vectors).
    #[inline(always)]
    pub(crate) fn of_slices(joint: &[Vector2<f64>], cos: &[f64], sin: &[f64], body: usize) -> Self {
        if body == 0 {
            Self { o: Vector2::zeros(), c: 1.0, s: 0.0 }
        } else {
            Self { o: joint[body - 1], c: cos[body - 1], s: sin[body - 1] }
        }
    }

    /// World → body frame: p_l = Rᵀ (p − o).
    #[inline(always)]
    pub(crate) fn to_local(self, p: Vector2<f64>) -> Vector2<f64> {
        let d = p - self.o;
        Vector2::new(self.c * d.x + self.s * d.y, -self.s * d.x + self.c * d.y)
    }

    /// Body → world rotation of a vector.
    #[inline(always)]
    pub(crate) fn rotate(self, v: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.c * v.x - self.s * v.y, self.s * v.x + self.c * v.y)
    }
}

/// A set of joints `j0..j1` that a contact force acts on, tested one joint at a time: a bit
/// mask for the first 64 joints (one bit test each), the range itself beyond.
#[derive(Clone, Copy)]
struct Joints {
    mask: u64,
    j0: usize,
    j1: usize,
}

impl Joints {
    const NONE: Joints = Joints { mask: 0, j0: 0, j1: 0 };

    #[inline(always)]
    fn between(j0: usize, j1: usize) -> Self {
        let below = |j: usize| if j >= 64 { u64::MAX } else { (1u64 << j) - 1 };
        Joints { mask: below(j1) & !below(j0), j0, j1 }
    }

    #[inline(always)]
    fn has(self, r: usize) -> bool {
        if r < 64 {
            self.mask >> r & 1 != 0
        } else {
            r >= self.j0 && r < self.j1
        }
    }
}

/// Separation of two axis-aligned boxes (≤ 0 when they overlap): a lower bound on the distance
/// between any point of one and any point of the other.
#[inline(always)]
pub(crate) fn box_gap(lo: Vector2<f64>, hi: Vector2<f64>, olo: Vector2<f64>, ohi: Vector2<f64>) -> f64 {
    (olo.x - hi.x).max(olo.y - hi.y).max(lo.x - ohi.x).max(lo.y - ohi.y)
}

/// The mouth: bones, capsule radii and the contact law.
#[derive(Debug, Clone, PartialEq)]
pub struct Mouth {
    pub bones: Vec<Bone>,
    /// Capsule radius per segment (None: the segment takes part in no contact).
    pub radius_m: Vec<Option<f64>>,
    pub law: ContactLaw,
    max_contacts: usize,
    /// `radius_m` with 0 for the segments without a capsule (which no bone pairs).
    capsule_r_m: Vec<f64>,
    /// A rebuilt feature list keeps every feature less than this far from contact.
    skin_m: f64,
}

impl Mouth {
    /// The mouth of a parameter set, or None without bones (the 2001 model).
    pub fn from_params(p: &PlantParams) -> Option<Self> {
        if p.bones.is_empty() {
            return None;
        }
        let radius_m: Vec<Option<f64>> = p.segments.iter().map(|s| s.capsule_radius()).collect();
        let bones: Vec<Bone> = p.bones.iter().map(|b| Bone::new(b, p, &radius_m)).collect();
        let max_contacts = bones.iter().map(Bone::max_features).sum();
        let law = ContactLaw::from_params(p.contact.as_ref().expect("validated: bones come with a contact law"));
        // 5 % of the largest radius: measured fastest over the default rollout (callgrind: fewer
        // instructions than 25 % or 50 %; lists stay short, rebuilds stay rare).
        let skin_m = radius_m.iter().flatten().cloned().fold(0.0, f64::max) * 0.05;
        let capsule_r_m = radius_m.iter().map(|r| r.unwrap_or(0.0)).collect();
        Some(Self { bones, radius_m, law, max_contacts, capsule_r_m, skin_m })
    }

    pub fn scratch(&self, n: usize) -> ContactScratch {
        ContactScratch {
            points: Vec::with_capacity(self.max_contacts),
            bone_force_n: vec![0.0; self.bones.len()],
            bone_depth_m: vec![0.0; self.bones.len()],
            generalized_force_n_m: vec![0.0; n],
            local_m: vec![Vector2::zeros(); n + 1],
            cache: self
                .bones
                .iter()
                .map(|b| FeatureCache {
                    features: Vec::with_capacity(b.max_features()),
                    reach_m: f64::NEG_INFINITY,
                    built_m: vec![Vector2::zeros(); n + 1],
                    // A bone that no capsule can touch never needs a check (+∞); the others
                    // start unchecked (−∞).
                    slack_m: if b.joints.0 > b.joints.1 { f64::INFINITY } else { f64::NEG_INFINITY },
                    bound_m: 0.0,
                })
                .collect(),
            snapshot: Snapshot { cos: vec![1.0; n], sin: vec![0.0; n], quiet: false },
            chord: vec![0.0; n],
            rate_sum: vec![0.0; n + 1],
            moment_sum_m: vec![Vector2::zeros(); n + 1],
            hits: vec![Hit::default(); self.max_contacts],
        }
    }

    /// Evaluate every contact for the kinematics in `k` (joint positions, orientations) and the
    /// joint rates `u`; adds the generalized forces to `gen_force` and records them in `cs`.
    ///
    /// **Feature lists.** Each bone keeps, in `cs`, the features (endpoint–edge, corner–axis)
    /// that were within a skin (5 % of the largest capsule radius) of contact when it was built,
    /// and the least distance any feature left out was from contact (its reach). The
    /// distances of both feature kinds are 1-Lipschitz in the capsule endpoints, so while no
    /// joint has moved as far as the reach in the bone's frame since the build, no feature left
    /// out can touch, and testing the listed ones gives exactly the full scan's contacts, in
    /// its order, with the same arithmetic (a test pins this bit for bit). Past the reach the
    /// list is rebuilt by a full scan: bone box, then edge boxes, then features.
    ///
    /// **Two checks.** Where every list was last checked exactly, `cs` keeps a snapshot of the
    /// segments' orientations (cos, sin) and each bone's slack (its reach less how far its
    /// joints had already moved). A bound on how far the joints can have moved in each bone's
    /// frame since then, from the chords of the orientation changes weighted by the segment
    /// lengths (a few operations, no transform; see [`Bone`]'s weights), is tested against that
    /// slack first; only a bone that fails it is checked exactly in its own frame (and rebuilt
    /// if that fails too). When no list holds a feature and every bone passes, nothing else is
    /// evaluated (the tongue away from bone).
    ///
    /// **Forces.** The listed features that touch are found first, then their forces are
    /// evaluated in the same order; on the equations-of-motion path two contacts at a time,
    /// one per [`F2`] lane, each lane with the scalar path's operations in its order (the same
    /// bits as [`Mouth::apply`]'s one-by-one evaluation).
    pub fn apply(&self, k: &Kinematics, u: &[f64], cs: &mut ContactScratch, gen_force: &mut [f64]) {
        self.apply_to::<true>(k, u, cs, gen_force)
    }

    /// [`Mouth::apply`] for the equations of motion: only the generalized forces, added to
    /// `gen_force` (the points, per-bone sums and energy in `cs` are left as they were).
    pub fn add_generalized_forces(&self, k: &Kinematics, u: &[f64], cs: &mut ContactScratch, gen_force: &mut [f64]) {
        self.apply_to::<false>(k, u, cs, gen_force)
    }

    /// [`Mouth::apply`]; without `RECORD` only the generalized forces (what the equations of
    /// motion need: the points, per-bone sums and energy in `cs` are left as they were).
    #[inline(always)]
    pub(crate) fn apply_to<const RECORD: bool>(
        &self,
        k: &Kinematics,
        u: &[f64],
        cs: &mut ContactScratch,
        gen_force: &mut [f64],
    ) {
        if k.soft {
            self.apply_kind::<RECORD, true>(k, u, cs, gen_force)
        } else {
            self.apply_kind::<RECORD, false>(k, u, cs, gen_force)
        }
    }

    /// [`Mouth::apply_to`] for rigid (`SOFT` false: feature lists, the snapshot) or soft
    /// kinematics (every evaluation a full scan).
    #[inline(always)]
    fn apply_kind<const RECORD: bool, const SOFT: bool>(
        &self,
        k: &Kinematics,
        u: &[f64],
        cs: &mut ContactScratch,
        gen_force: &mut [f64],
    ) {
        let n = u.len();
        let ContactScratch {
            points,
            bone_force_n,
            bone_depth_m,
            generalized_force_n_m,
            local_m,
            cache,
            snapshot,
            chord,
            rate_sum,
            moment_sum_m,
            hits,
        } = cs;
        if RECORD {
            points.clear();
            bone_force_n.fill(0.0);
            bone_depth_m.fill(0.0);
            generalized_force_n_m[..n].fill(0.0);
        }
        // Soft segments thin as they stretch: their radius changes, so they take the full scan.
        if !SOFT {
            snapshot.moved(n, k, &self.bones, chord, cache);
            // The quiet path: no bone had a feature near at the snapshot, and none can have
            // come near one since.
            if snapshot.quiet && cache.iter().all(|fc| fc.bound_m < fc.slack_m) {
                return;
            }
        }
        // Loops below run over every joint (a trip count the compiler knows where n is a
        // constant), skipping those a bone or contact does not involve.
        let joint = &k.joint_m[..n + 1];
        let (cos, sin) = (&k.cos[..n], &k.sin[..n]);
        let (u, gen_force) = (&u[..n], &mut gen_force[..n]);
        let (rate_sum, moment_sum_m) = (&mut rate_sum[..n + 1], &mut moment_sum_m[..n + 1]);
        // Touching features found so far (the first entries of `hits`).
        let mut n_hits = 0;
        // Whether a bone's list was checked exactly here (then the snapshot moves here).
        let mut retake = false;
        for (bi, (bone, fc)) in self.bones.iter().zip(cache.iter_mut()).enumerate() {
            let (j_lo, j_hi) = bone.joints;
            if j_lo > j_hi {
                continue;
            }
            // A bone on the head (the ground body) has the world's frame: its joints need no
            // transform, and its contacts are already in world coordinates.
            let ground = bone.body == 0;
            let frame = Frame::of_slices(joint, cos, sin, bone.body);
            // The cheap check first: the snapshot's bound against the slack the list had there
            // (strict, and false for NaN); else the exact check in the bone's frame.
            let cheap = !SOFT && fc.bound_m < fc.slack_m;
            let exact = !cheap;
            // The exact check moves every joint into the bone's frame; past the cheap check the
            // feature tests below move only the joints they read.
            let local = &mut local_m[..n + 1];
            if !ground && exact {
                for j in 1..=n {
                    local[j] = frame.to_local(joint[j]);
                }
            }
            let pts: &[Vector2<f64>] = if ground { joint } else { local };
            if exact {
                // Strict, and false for NaN: a list is reused only while provably complete.
                let reach2 = fc.reach_m * fc.reach_m;
                let mut within = fc.reach_m > 0.0 && !SOFT;
                let mut moved2: f64 = 0.0;
                let built = &fc.built_m[..n + 1];
                for j in 1..=n {
                    if j < j_lo {
                        continue;
                    }
                    let d2 = (pts[j] - built[j]).norm_squared();
                    within &= d2 < reach2;
                    moved2 = if d2 > moved2 { d2 } else { moved2 };
                }
                if !within {
                    self.rebuild(k, bone, pts, fc);
                    moved2 = 0.0;
                }
                fc.slack_m = fc.reach_m - moved2.sqrt();
                fc.bound_m = 0.0;
                retake = true;
            }
            // First pass: which listed features touch, in world coordinates (their forces are
            // evaluated below, in the same order, so they are summed in the same order).
            for f in &fc.features {
                let Some((c_l, n_l, depth)) = f.touch_in(joint, frame, ground) else {
                    continue;
                };
                let (c, nw) = if ground { (c_l, n_l) } else { (frame.rotate(c_l) + frame.o, frame.rotate(n_l)) };
                let (body, seg) = (bone.body as u32, f.seg() as u32);
                hits[n_hits] = Hit { bone: bi as u32, body, seg, c, n: nw, depth_m: depth, r: f.radius_m() };
                n_hits += 1;
            }
        }
        // Second pass: the touching features' forces.
        if n_hits > 0 {
            // Velocity of c as a point of the capsule's segment relative to the bone:
            // v = Σ_r u_r·perp(c − p_r) over the joints r between the bone's body and the segment
            // (those that move one relative to the other), as differences of the sums from the
            // jaw joint: Σ_{r<j1} − Σ_{r<j0}.
            let (mut w, mut m) = (0.0, Vector2::zeros());
            for r in 0..n {
                rate_sum[r] = w;
                moment_sum_m[r] = m;
                w += u[r];
                // Joint 0 is the origin: its term is zero.
                if r > 0 {
                    m += joint[r] * u[r];
                }
            }
            rate_sum[n] = w;
            moment_sum_m[n] = m;
            let hits = &hits[..n_hits];
            if !SOFT && !RECORD {
                // The equations of motion's path: two contacts at a time, one per F2 lane, with
                // each lane's operations those of the scalar path below (so the same bits); a
                // lone last contact fills both lanes and only its first counts.
                let minus = F2::splat(-0.0);
                for pair in hits.chunks(2) {
                    let (a, b) = (&pair[0], &pair[pair.len() - 1]);
                    let (a0, a1) = (a.body as usize, a.seg as usize + 1);
                    let (b0, b1) = (b.body as usize, b.seg as usize + 1);
                    let w = F2::new(rate_sum[a1] - rate_sum[a0], rate_sum[b1] - rate_sum[b0]);
                    let (ma, mb) = (moment_sum_m[a1] - moment_sum_m[a0], moment_sum_m[b1] - moment_sum_m[b0]);
                    let (cx, cy) = (F2::new(a.c.x, b.c.x), F2::new(a.c.y, b.c.y));
                    let (nx, ny) = (F2::new(a.n.x, b.n.x), F2::new(a.n.y, b.n.y));
                    // v_rel = perp(c·w − m) = (−(c_y·w − m_y), c_x·w − m_x).
                    let vx = (cy * w - F2::new(ma.y, mb.y)).flip_sign(minus);
                    let vy = cx * w - F2::new(ma.x, mb.x);
                    let depth_rate = (nx * vx + ny * vy).flip_sign(minus);
                    let fnorm = self.law.normal_force_n2(F2::new(a.depth_m, b.depth_m), depth_rate);
                    // The tangent perp(n) = (−n_y, n_x).
                    let (tx, ty) = (ny.flip_sign(minus), nx);
                    let ft = self.law.friction_force_n2(fnorm, tx * vx + ty * vy);
                    let (fx, fy) = (nx * fnorm + tx * ft, ny * fnorm + ty * ft);
                    // The joints each lane's force acts on, as bit masks (the loop below tests
                    // one bit per joint; a lone last contact's second lane acts on none).
                    let (in_a, in_b) = (Joints::between(a0, a1), Joints::between(b0, b1));
                    let in_b = if pair.len() == 2 { in_b } else { Joints::NONE };
                    for r in 0..n {
                        // cross(c − p_r, f).
                        let q = (cx - F2::splat(joint[r].x)) * fy - (cy - F2::splat(joint[r].y)) * fx;
                        if in_a.has(r) {
                            gen_force[r] += q.lo();
                        }
                        if in_b.has(r) {
                            gen_force[r] += q.hi();
                        }
                    }
                }
            } else {
                for h in hits.iter() {
                    let (cw, nw, depth, seg) = (h.c, h.n, h.depth_m, h.seg as usize);
                    let (j0, j1) = (h.body as usize, seg + 1);
                    let mut v_rel = perp(cw * (rate_sum[j1] - rate_sum[j0]) - (moment_sum_m[j1] - moment_sum_m[j0]));
                    let mut depth_rate = -nw.dot(&v_rel);
                    if SOFT {
                        // Length rates move the capsule's material point too (the bone rides on a
                        // rigid body proximal to every soft segment: validated). The material point
                        // is on the capsule's axis, r − δ from c along n.
                        let r = h.r;
                        v_rel += k.axial_point_velocity(seg, cw + nw * (r - depth));
                        depth_rate = -nw.dot(&v_rel);
                        // The thinning radius r/√λ changes the depth at ṙ = −r·v/(2ℓ).
                        depth_rate -= r * k.length_rate_m_s[seg] / (2.0 * k.length_m[seg]);
                    }
                    let fnorm = self.law.normal_force_n(depth, depth_rate);
                    let tw = perp(nw);
                    let vt = tw.dot(&v_rel);
                    let ft = self.law.friction_force_n(fnorm, vt);
                    let f = nw * fnorm + tw * ft;
                    if RECORD {
                        let bi = h.bone as usize;
                        let gc = &mut generalized_force_n_m[..n];
                        for r in 0..n {
                            if r >= j0 && r < j1 {
                                let q = cross(cw - joint[r], f);
                                gen_force[r] += q;
                                gc[r] += q;
                            }
                        }
                        bone_force_n[bi] += fnorm;
                        bone_depth_m[bi] = bone_depth_m[bi].max(depth);
                        points.push(ContactPoint {
                            bone: bi,
                            segment: seg,
                            point_m: cw,
                            normal: nw,
                            depth_m: depth,
                            normal_force_n: fnorm,
                            friction_force_n: ft,
                        });
                    } else {
                        for r in 0..n {
                            if r >= j0 && r < j1 {
                                gen_force[r] += cross(cw - joint[r], f);
                            }
                        }
                    }
                }
            }
        }
        if retake && !SOFT {
            // Bones that passed the cheap check keep the slack left after their bound.
            for fc in cache.iter_mut() {
                fc.slack_m -= fc.bound_m;
            }
            snapshot.take(k, cache.iter().all(|fc| fc.features.is_empty()));
        }
    }

    /// The capsule radius of segment `seg` in the kinematics `k` (a soft segment thins as it
    /// stretches, at constant volume).
    #[inline(always)]
    fn capsule_radius_m(&self, k: &Kinematics, seg: usize) -> f64 {
        let r = self.capsule_r_m[seg];
        if k.soft {
            r * k.thinning[seg]
        } else {
            r
        }
    }

    /// Rebuild a bone's feature list from the joints in its frame (`local[j]`): keep the
    /// features less than the skin from contact, in the full scan's order, and record the
    /// reach (how far the least close feature left out is from contact).
    fn rebuild(&self, k: &Kinematics, bone: &Bone, local: &[Vector2<f64>], fc: &mut FeatureCache) {
        fc.features.clear();
        let features = &mut fc.features;
        let reach = bone.scan(
            local,
            |seg| self.capsule_radius_m(k, seg),
            self.skin_m,
            |near| {
                features.push(match near {
                    Near::EndEdge { pair, joint, edge } => {
                        let seg = bone.pairs[pair].0;
                        Feature::end_edge(seg, joint, self.capsule_radius_m(k, seg), &bone.edges[edge])
                    }
                    Near::Corner { pair, corner } => {
                        let seg = bone.pairs[pair].0;
                        Feature::corner(seg, self.capsule_radius_m(k, seg), &bone.corners[corner])
                    }
                })
            },
        );
        let finite = local.iter().all(|p| p.x.is_finite() && p.y.is_finite());
        // A hair less than measured, for the rounding of the distances themselves.
        fc.reach_m = if finite { reach - 1e-12 } else { f64::NEG_INFINITY };
        fc.built_m[..local.len()].copy_from_slice(local);
    }

    /// Features the last [`Mouth::apply`] tested, per bone (the lists it kept or rebuilt).
    pub fn listed_features(&self, cs: &ContactScratch) -> Vec<usize> {
        cs.cache.iter().map(|c| c.features.len()).collect()
    }

    /// Elastic energy stored in the contacts of the last [`Mouth::apply`].
    pub fn elastic_energy_j(&self, cs: &ContactScratch) -> f64 {
        cs.points.iter().map(|p| self.law.elastic_energy_j(p.depth_m)).sum()
    }

    /// Deepest penetration of any capsule into any bone, measured geometrically (not through
    /// the contact features): the capsule axis sampled every `step_m`, depth `r − sd`.
    pub fn deepest_penetration_m(&self, k: &Kinematics, step_m: f64) -> f64 {
        let mut worst: f64 = 0.0;
        for bone in &self.bones {
            let (o, c, s) = if bone.body == 0 {
                (Vector2::zeros(), 1.0, 0.0)
            } else {
                (k.joint_m[bone.body - 1], k.cos[bone.body - 1], k.sin[bone.body - 1])
            };
            for &(seg, _) in &bone.pairs {
                let r = self.radius_m[seg].expect("radius") * if k.soft { k.thinning[seg] } else { 1.0 };
                let (a, b) = (k.joint_m[seg], k.joint_m[seg + 1]);
                let steps = (((b - a).norm() / step_m).ceil() as usize).max(1);
                for j in 0..=steps {
                    let p = a + (b - a) * (j as f64 / steps as f64) - o;
                    let pl = Vector2::new(c * p.x + s * p.y, -s * p.x + c * p.y);
                    worst = worst.max(r - bone.signed_distance(pl));
                }
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::OpenLoop;
    use crate::chain::Kinematics;
    use crate::model::Model;
    use crate::sim::{simulate, Integrator, SimOptions};

    /// The default mouth with a conservative law (no damping, no friction), no muscles or hyoid,
    /// and undamped (elastic) joint limits: only conservative forces act.
    fn conservative_plant() -> Model {
        let mut p = PlantParams::preset("litoria-caerulea").unwrap();
        p.muscles.clear();
        p.strike.excitations.clear();
        p.strike.jaw = None;
        p.hyoid = None;
        for l in &mut p.limits {
            l.damping_n_m_s_per_rad = 0.0;
        }
        let c = p.contact.as_mut().unwrap();
        c.damping_s_per_m = 0.0;
        c.friction_coefficient = 0.0;
        Model::new(p).unwrap()
    }

    fn contact_energy(model: &Model, q: &[f64]) -> (f64, Vec<f64>, usize) {
        let n = q.len();
        let mouth = model.mouth.as_ref().unwrap();
        let mut k = Kinematics::new(n);
        model.chain.kinematics(q, &vec![0.0; n], &mut k);
        let mut cs = mouth.scratch(n);
        let mut g = vec![0.0; n];
        mouth.apply(&k, &vec![0.0; n], &mut cs, &mut g);
        (mouth.elastic_energy_j(&cs), g, cs.points.len())
    }

    #[test]
    fn contact_generalized_force_is_minus_the_gradient_of_its_energy() {
        // Through the point Jacobians Q = −∂V/∂q for the conservative law: checked against central
        // finite differences of the contact energy, in postures pressing the tongue into the
        // floor, over the symphysis corner and up into the palate.
        let model = conservative_plant();
        let pi = std::f64::consts::PI;
        let postures: [[f64; 4]; 6] = [
            [0.0, pi, 0.01, 0.01],   // pressed into the floor of the shut mouth
            [-0.5, pi, 0.02, -0.01], // pressed into the floor, mouth open
            [0.0, 3.0, -0.25, 0.0],  // raised into the palate, mouth shut
            [-0.6, -1.2, 0.5, 0.5],  // everted, curling back under the chin
            [0.0, 0.0, 0.35, 0.0],   // caught across the shut jaws, bent up at the snout
            [-0.2, 0.05, 0.0, 0.0],  // pointing out under the upper-jaw tip
        ];
        let mut tested = 0;
        let mut counts = Vec::new();
        for q in postures {
            let (_, g, n_contacts) = contact_energy(&model, &q);
            counts.push(n_contacts);
            if n_contacts == 0 {
                continue;
            }
            tested += 1;
            for r in 0..4 {
                let h = 1e-8;
                let (mut qp, mut qm) = (q, q);
                qp[r] += h;
                qm[r] -= h;
                let fd = -(contact_energy(&model, &qp).0 - contact_energy(&model, &qm).0) / (2.0 * h);
                let scale = g.iter().map(|v| v.abs()).fold(1e-9, f64::max);
                assert!((fd - g[r]).abs() < 1e-5 * scale, "q={q:?} r={r}: FD {fd} vs {}", g[r]);
            }
        }
        assert!(tested >= 4, "only {tested} postures touched bone: contacts per posture {counts:?}");
    }

    #[test]
    fn undamped_contact_conserves_energy_through_a_bounce() {
        let model = conservative_plant();
        let mut y = model.initial_state();
        // Mouth open 29 deg, the tongue raised 0.24 rad off the floor and swinging down onto it.
        y[..4].copy_from_slice(&[-0.5, 2.9, 0.0, 0.0]);
        y[5] = 20.0;
        let mut opts = SimOptions::new(0.0, 0.03);
        opts.integrator = Integrator::dopri5(1e-11, 1e-14);
        opts.output_rate_hz = 20_000.0;
        let mut inputs = OpenLoop::silent(0);
        let traj = simulate(&model, &mut inputs, &y, &opts).unwrap();
        let energy: Vec<f64> = (0..traj.len())
            .map(|i| traj.kinetic_energy_j[i] + traj.contact_energy_j[i] + traj.limit_energy_j[i])
            .collect();
        let peak_force = traj.contact_force_n.iter().cloned().fold(0.0, f64::max);
        assert!(peak_force > 1e-3, "the tongue must hit bone (peak contact force {peak_force} N)");
        let e0 = energy[0];
        let drift = energy.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max) / e0;
        assert!(drift < 1e-6, "relative energy drift {drift}");
    }

    #[test]
    fn damped_contact_only_dissipates() {
        let mut p = conservative_plant().params.clone();
        p.contact.as_mut().unwrap().damping_s_per_m = 0.5;
        p.contact.as_mut().unwrap().friction_coefficient = 0.1;
        let model = Model::new(p).unwrap();
        let mut y = model.initial_state();
        y[..4].copy_from_slice(&[-0.5, 2.9, 0.0, 0.0]);
        y[5] = 20.0;
        let mut opts = SimOptions::new(0.0, 0.03);
        opts.integrator = Integrator::dopri5(1e-10, 1e-13);
        opts.output_rate_hz = 20_000.0;
        let traj = simulate(&model, &mut OpenLoop::silent(0), &y, &opts).unwrap();
        let e: Vec<f64> = (0..traj.len())
            .map(|i| traj.kinetic_energy_j[i] + traj.contact_energy_j[i] + traj.limit_energy_j[i])
            .collect();
        for w in e.windows(2) {
            assert!(w[1] <= w[0] * (1.0 + 1e-9), "energy rose: {} -> {}", w[0], w[1]);
        }
        assert!(e[e.len() - 1] < 0.99 * e[0], "the bounce must lose energy");
    }

    /// Contacts with the scratch carried over from evaluation to evaluation (feature lists and
    /// the quiet path in use) and with a fresh scratch (a full scan), compared bit for bit.
    fn assert_lists_change_nothing(model: &Model, states: &[Vec<f64>]) -> usize {
        let n = model.n_segments();
        let mouth = model.mouth.as_ref().unwrap();
        let mut kept = mouth.scratch(n);
        let mut k = Kinematics::new(n);
        let mut touching = 0;
        for y in states {
            model.chain.kinematics(&y[..n], &y[n..2 * n], &mut k);
            let (mut g_kept, mut g_fresh) = (vec![0.0; n], vec![0.0; n]);
            mouth.apply(&k, &y[n..2 * n], &mut kept, &mut g_kept);
            let mut fresh = mouth.scratch(n);
            mouth.apply(&k, &y[n..2 * n], &mut fresh, &mut g_fresh);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&g_kept), bits(&g_fresh), "state {y:?}");
            assert_eq!(kept.points, fresh.points, "state {y:?}");
            assert_eq!(bits(&kept.bone_depth_m), bits(&fresh.bone_depth_m));
            touching += !fresh.points.is_empty() as usize;
        }
        touching
    }

    #[test]
    fn feature_lists_give_the_full_scans_contacts_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        for preset in ["litoria-caerulea", "L-1", "L-3"] {
            let model = Model::preset(preset).unwrap();
            let n = model.n_segments();
            // Every substep of the default capture cycle (in flight, pressing on bone, shut).
            let mut opts = SimOptions::new(model.params.strike.start_time_s, 0.3);
            opts.output_rate_hz = 1e4;
            let traj =
                simulate(&model, &mut OpenLoop::default_strike(&model.params), &model.initial_state(), &opts).unwrap();
            let states: Vec<Vec<f64>> =
                (0..traj.len()).map(|i| [&traj.q[i * n..(i + 1) * n], &traj.u[i * n..(i + 1) * n]].concat()).collect();
            let touching = assert_lists_change_nothing(&model, &states);
            assert!(touching > 100, "{preset}: only {touching} samples touch bone");
            // A random walk with steps from tiny to large, and jumps, through the whole mouth.
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let mut y = model.initial_state()[..2 * n].to_vec();
            let mut walk = Vec::new();
            for i in 0..4000 {
                let step = [1e-5, 1e-4, 1e-3, 1e-2, 0.1][i % 5];
                for (j, v) in y.iter_mut().enumerate() {
                    *v += step * rng.random_range(-1.0..1.0) * if j < n { 1.0 } else { 100.0 };
                }
                y[0] = y[0].clamp(-1.2, 0.05);
                if i % 500 == 499 {
                    y[..n].copy_from_slice(&model.initial_state()[..n]);
                }
                walk.push(y.clone());
            }
            assert_lists_change_nothing(&model, &walk);
        }
    }

    #[test]
    fn resting_tongue_touches_the_floor_without_force() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let q = model.initial_state();
        let (energy, g, _) = contact_energy(&model, &q[..4]);
        assert!(energy < 1e-15 && g.iter().all(|v| v.abs() < 1e-12), "{energy} {g:?}");
    }

    #[test]
    fn signed_distance_is_negative_inside_the_bone() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let skull = &model.mouth.as_ref().unwrap().bones[0];
        assert!(skull.signed_distance(Vector2::new(0.010, 0.005)) < 0.0); // in the skull
        let d = skull.signed_distance(Vector2::new(0.010, 0.0));
        assert!((d - 0.0026).abs() < 1e-4, "{d}"); // 2.6 mm below the palate vertex at x = 10 mm
        assert!(skull.signed_distance(Vector2::new(0.030, 0.0)) > 0.005); // in front of the snout
    }
}
