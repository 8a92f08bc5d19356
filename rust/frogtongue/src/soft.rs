//! Soft segments: a length coordinate per tongue segment (a prismatic joint in series with the
//! revolute one) and the tissue that resists it (docs/model.md §8).
//!
//! **Coordinates.** The generalized coordinates of a chain with soft segments `s_0 < s_1 < …`
//! are the n relative joint angles followed by the current lengths `ℓ_{s_i}`; the speeds are
//! their rates (`u`, then `v_i = dℓ_{s_i}/dt`). A rigid segment keeps its length `L`.
//!
//! **The hydrostat.** A soft segment is a muscular hydrostat: its mass m and volume stay
//! constant as it changes length. With stretch `λ = ℓ/L` (L: the reference `length_m`) its mass
//! deforms affinely about the proximal joint: axially by λ, radially by `1/√λ` (constant
//! volume, so it thins). Hence the centre of mass at `λ·a` along the axis (`a` = `com_along_m`),
//! muscle attachments at `λ·x`, and, with `J_a = m·L²/12` and `J_r = m·r²/4` the axial and radial
//! second moments of the reference cylinder (the two terms of the shape's `m(3r² + L²)/12`),
//!
//! * moment of inertia about the centre of mass `I(ℓ) = J_a·λ² + J_r/λ`;
//! * kinetic energy of the deformation itself `½·μ(ℓ)·v²`, `μ(ℓ) = (J_a + J_r/(4λ³))/L²`
//!   (the material points' axial and radial velocities relative to the centre of mass).
//!
//! This is the exact kinetic energy of any mass distribution with these second moments (and no
//! product of inertia) under that affine map; `tests/test_kane_sympy.py` models it as four
//! particles per segment and compares with sympy's KanesMethod.
//!
//! **Equations.** The centre-of-mass part follows Kane's method with the partial velocities
//! `∂ċ_k/∂u_r = perp(c_k − p_r)` (r ≤ k), `∂ċ_k/∂v_j = e_j` (j < k) and `f_k·e_k` (j = k,
//! `f_k = a_k/L_k`); its bias acceleration (at zero generalized accelerations) is
//! `a_k^b = Σ_{j<k} (2 v_j ω_j n_j − ω_j² ℓ_j e_j) + 2 f_k v_k ω_k n_k − ω_k² (c_k − p_k)`.
//! The internal part follows Lagrange from `½ I(ℓ) ω² + ½ μ(ℓ) v²`: the angle rows get
//! `−Σ_{k≥r} I'_k v_k ω_k`, the length row of segment k `+½ I'_k ω_k² − ½ μ'_k v_k²`. Both are
//! the same equations (Kane's and Lagrange's agree for a system of particles), and together
//! they conserve energy and the angular momentum about the jaw joint.

use nalgebra::Vector2;

use crate::chain::{cross, each_down, perp, with_const_n, Chain, Kinematics};
use crate::linalg::F2;
use crate::params::{PlantParams, Shape};
use crate::soft_contact::SoftContact;

/// One soft segment (immutable model data).
#[derive(Debug, Clone, PartialEq)]
pub struct Axial {
    /// The segment's index in the chain.
    pub segment: usize,
    /// Reference length L (where the file's geometry holds).
    pub reference_length_m: f64,
    /// Reference radius of the cylinder.
    pub reference_radius_m: f64,
    /// `com_along_m / L`.
    pub com_fraction: f64,
    /// Axial and radial second moments of the mass about its centre, `m L²/12` and `m r²/4`.
    pub j_axial_kg_m2: f64,
    pub j_radial_kg_m2: f64,
    pub rest_length_m: f64,
    /// `E·A/ℓ_rest` and `η·A/ℓ_rest`.
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
    pub min_length_m: f64,
    pub max_length_m: f64,
    pub stop_stiffness_n_per_m: f64,
    pub stop_damping_n_s_per_m: f64,
    pub stop_damping_ramp_m: f64,
    /// Constants of [`Axial::inertias`]: `1/L`, `2 J_a/L`, `J_r/L`, `J_a/L²`, `J_r/(4L²)`,
    /// `0.75 J_r/L³`.
    pub(crate) inv_reference_length: f64,
    di_axial: f64,
    di_radial: f64,
    mu_axial: f64,
    mu_radial: f64,
    dmu_radial: f64,
}

/// What the tissue of one soft segment does at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxialOutput {
    pub length_m: f64,
    pub rate_m_s: f64,
    /// Tissue tension (Kelvin–Voigt), positive when it resists lengthening.
    pub tissue_force_n: f64,
    /// Force of the length stops, positive when it lengthens the segment.
    pub stop_force_n: f64,
}

/// Which segments are soft, as the kernels look it up: segment i's index among the soft
/// segments (`Soft::index[i]`), or None for a rigid segment.
///
/// The kernels are generic over it so that the common layout, [`TongueSoft`], is known at
/// compile time: its lookups fold away in unrolled loops (no loads, no bounds checks, no
/// branches on the layout); a `&[Option<usize>]` (the `index` of a [`Soft`]) serves any other.
/// Both give the same bits: only where the arithmetic happens changes, never what it is.
pub(crate) trait Layout: Copy {
    fn soft_index(self, segment: usize) -> Option<usize>;
}

impl Layout for &[Option<usize>] {
    #[inline(always)]
    fn soft_index(self, segment: usize) -> Option<usize> {
        self[segment]
    }
}

/// The layout of every soft preset: the jaw (segment 0) rigid, every tongue segment i ≥ 1 soft,
/// soft segment i − 1.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TongueSoft;

impl Layout for TongueSoft {
    #[inline(always)]
    fn soft_index(self, segment: usize) -> Option<usize> {
        segment.checked_sub(1)
    }
}

impl Axial {
    /// Moment of inertia about the centre of mass at stretch `lam`, and its derivative in ℓ.
    #[inline]
    pub fn inertia(&self, lam: f64) -> (f64, f64) {
        let (ja, jr) = (self.j_axial_kg_m2, self.j_radial_kg_m2);
        (ja * lam * lam + jr / lam, (2.0 * ja * lam - jr / (lam * lam)) / self.reference_length_m)
    }

    /// The deformation's inertia μ(ℓ) and its derivative in ℓ.
    #[inline]
    pub fn deformation_inertia(&self, lam: f64) -> (f64, f64) {
        let (ja, jr, l) = (self.j_axial_kg_m2, self.j_radial_kg_m2, self.reference_length_m);
        let l3 = lam * lam * lam;
        ((ja + jr / (4.0 * l3)) / (l * l), -0.75 * jr / (l3 * lam) / (l * l * l))
    }

    /// `[I, dI/dℓ, μ, dμ/dℓ]` of [`Axial::inertia`] and [`Axial::deformation_inertia`] at
    /// `1/λ = inv_stretch`, without divisions (the same values to round-off).
    #[inline(always)]
    pub fn inertias(&self, stretch: f64, inv_stretch: f64) -> [f64; 4] {
        let (lam, il) = (stretch, inv_stretch);
        let il2 = il * il;
        [
            self.j_axial_kg_m2 * lam * lam + self.j_radial_kg_m2 * il,
            self.di_axial * lam - self.di_radial * il2,
            self.mu_axial + self.mu_radial * il2 * il,
            -self.dmu_radial * il2 * il2,
        ]
    }

    /// Tissue tension and stop force at length `len`, rate `rate`.
    #[inline]
    pub fn forces(&self, len: f64, rate: f64) -> AxialOutput {
        let tissue = self.stiffness_n_per_m * (len - self.rest_length_m) + self.damping_n_s_per_m * rate;
        let ramp = |d: f64| self.stop_damping_n_s_per_m * (d / self.stop_damping_ramp_m).min(1.0);
        let stop = if len < self.min_length_m {
            let d = self.min_length_m - len;
            (self.stop_stiffness_n_per_m * d - ramp(d) * rate).max(0.0)
        } else if len > self.max_length_m {
            let d = len - self.max_length_m;
            -(self.stop_stiffness_n_per_m * d + ramp(d) * rate).max(0.0)
        } else {
            0.0
        };
        AxialOutput { length_m: len, rate_m_s: rate, tissue_force_n: tissue, stop_force_n: stop }
    }

    /// Elastic energy in the tissue spring and the stops.
    pub fn elastic_energy_j(&self, len: f64) -> f64 {
        let d = if len < self.min_length_m {
            self.min_length_m - len
        } else if len > self.max_length_m {
            len - self.max_length_m
        } else {
            0.0
        };
        let x = len - self.rest_length_m;
        0.5 * self.stiffness_n_per_m * x * x + 0.5 * self.stop_stiffness_n_per_m * d * d
    }
}

/// The soft segments of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Soft {
    pub axial: Vec<Axial>,
    /// Per segment: its index in `axial`, if soft.
    pub index: Vec<Option<usize>>,
    /// The mouth's contacts for soft kinematics (None without a mouth).
    pub contact: Option<SoftContact>,
    /// Whether `index` is the [`TongueSoft`] layout (every soft preset's).
    tongue_soft: bool,
}

impl Soft {
    /// The soft segments of a parameter set, or None for a rigid chain.
    pub fn from_params(p: &PlantParams) -> Option<Self> {
        let mut index = vec![None; p.segments.len()];
        let mut axial = Vec::new();
        for (i, s) in p.segments.iter().enumerate() {
            let Some(ax) = &s.axial else { continue };
            let r = match s.shape {
                Some(Shape::Cylinder { radius_m }) => radius_m,
                _ => f64::NAN, // validated: soft segments are cylinders
            };
            let rest = ax.rest_length(s);
            let area = std::f64::consts::PI * r * r * s.length_m / rest;
            index[i] = Some(axial.len());
            let (l, ja, jr) = (s.length_m, s.mass_kg * s.length_m * s.length_m / 12.0, s.mass_kg * r * r / 4.0);
            axial.push(Axial {
                inv_reference_length: 1.0 / l,
                di_axial: 2.0 * ja / l,
                di_radial: jr / l,
                mu_axial: ja / (l * l),
                mu_radial: jr / (4.0 * l * l),
                dmu_radial: 0.75 * jr / (l * l * l),
                segment: i,
                reference_length_m: s.length_m,
                reference_radius_m: r,
                com_fraction: s.com_along_m / s.length_m,
                j_axial_kg_m2: s.mass_kg * s.length_m * s.length_m / 12.0,
                j_radial_kg_m2: s.mass_kg * r * r / 4.0,
                rest_length_m: rest,
                stiffness_n_per_m: ax.youngs_modulus_pa * area / rest,
                damping_n_s_per_m: ax.viscosity_pa_s * area / rest,
                min_length_m: ax.min_length_m,
                max_length_m: ax.max_length_m,
                stop_stiffness_n_per_m: ax.stop_stiffness_n_per_m,
                stop_damping_n_s_per_m: ax.stop_damping_n_s_per_m,
                stop_damping_ramp_m: ax.stop_damping_ramp_m,
            });
        }
        let contact = crate::mouth::Mouth::from_params(p).map(|m| SoftContact::new(&m));
        let tongue_soft = index.iter().enumerate().all(|(i, j)| *j == TongueSoft.soft_index(i));
        (!axial.is_empty()).then_some(Self { axial, index, contact, tongue_soft })
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.axial.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.axial.is_empty()
    }

    /// Whether the segments are soft as [`TongueSoft`] says (the jaw rigid, the tongue soft).
    #[inline]
    pub(crate) fn is_tongue_soft(&self) -> bool {
        self.tongue_soft
    }

    /// Kinematics of the mixed chain: angles `q`, rates `u` (n each), soft lengths `len` and
    /// their rates `rate` (one per soft segment). Fills every field of `k`, the soft ones
    /// included.
    pub fn kinematics(&self, chain: &Chain, q: &[f64], u: &[f64], len: &[f64], rate: &[f64], k: &mut Kinematics) {
        with_const_n!(chain.n(), |n| self.kinematics_n::<true, _>(chain, n, &self.index[..n], q, u, len, rate, k))
    }

    /// [`Soft::kinematics`] for `n` segments soft as `layout` says (constants in the specialized
    /// derivative). With `ALL = false` it skips what the equations of motion do not use
    /// (absolute angles and centre-of-mass velocities, left as they were).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn kinematics_n<const ALL: bool, L: Layout>(
        &self,
        chain: &Chain,
        n: usize,
        layout: L,
        q: &[f64],
        u: &[f64],
        len: &[f64],
        rate: &[f64],
        k: &mut Kinematics,
    ) {
        let (q, u, segs, axial) = (&q[..n], &u[..n], &chain.segments[..n], &self.axial[..len.len()]);
        let theta_out = &mut k.theta_rad[..n];
        let omega_out = &mut k.omega_rad_s[..n];
        let cos_out = &mut k.cos[..n];
        let sin_out = &mut k.sin[..n];
        let joint = &mut k.joint_m[..n + 1];
        let com = &mut k.com_m[..n];
        let com_vel = &mut k.com_vel_m_s[..n];
        let length = &mut k.length_m[..n];
        let length_rate = &mut k.length_rate_m_s[..n];
        let stretch = &mut k.stretch[..n];
        let thinning = &mut k.thinning[..n];
        let axial_vel = &mut k.axial_vel_m_s[..n + 1];
        let soft_inertia = &mut k.soft_inertia[..n];
        k.soft = true;
        joint[0] = Vector2::zeros();
        axial_vel[0] = Vector2::zeros();
        // The relative (sin, cos) two per SIMD pair (bit-identical to one at a time, see
        // `trig::sin_cos2`), composed below.
        for i in (0..n - n % 2).step_by(2) {
            let (sq, cq) = crate::trig::sin_cos2(F2::new(q[i], q[i + 1]));
            [sin_out[i], sin_out[i + 1]] = sq.to_array();
            [cos_out[i], cos_out[i + 1]] = cq.to_array();
        }
        if n % 2 == 1 {
            (sin_out[n - 1], cos_out[n - 1]) = crate::trig::sin_cos(q[n - 1]);
        }
        let (mut theta, mut omega) = (0.0, 0.0);
        let (mut c, mut s) = (1.0, 0.0);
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
            let e = Vector2::new(c, s);
            let (l, v, lam, thin) = match layout.soft_index(i) {
                Some(j) => {
                    let ax = &axial[j];
                    let lam = len[j] * ax.inv_reference_length;
                    let il = 1.0 / lam;
                    soft_inertia[i] = ax.inertias(lam, il);
                    (len[j], rate[j], lam, il.sqrt())
                }
                None => {
                    soft_inertia[i] = [seg.inertia_kg_m2, 0.0, 0.0, 0.0];
                    (seg.length_m, 0.0, 1.0, 1.0)
                }
            };
            length[i] = l;
            length_rate[i] = v;
            stretch[i] = lam;
            thinning[i] = thin;
            let lc = Vector2::new(seg.com_local_m.x * lam, seg.com_local_m.y);
            let p = joint[i];
            com[i] = p + Vector2::new(c * lc.x - s * lc.y, s * lc.x + c * lc.y);
            joint[i + 1] = p + e * l;
            if ALL {
                // ċ_k = perp(ω_k c_k − Σ_{r≤k} u_r p_r) + Σ_{j<k} v_j e_j + f_k v_k e_k.
                moment += p * u[i];
                let own = if layout.soft_index(i).is_some() { e * (v * lc.x / l) } else { Vector2::zeros() };
                com_vel[i] = perp(com[i] * omega - moment) + axial_vel[i] + own;
            }
            axial_vel[i + 1] = axial_vel[i] + e * v;
        }
    }

    /// Moment of inertia of segment `i` about its centre of mass at the kinematics in `k`.
    #[inline]
    fn inertia_now(&self, chain: &Chain, i: usize, k: &Kinematics) -> (f64, f64) {
        match self.index[i] {
            Some(j) => self.axial[j].inertia(k.stretch[i]),
            None => (chain.segments[i].inertia_kg_m2, 0.0),
        }
    }

    /// The mass matrix, row-major N×N with N = n + (soft segments), coordinates ordered as the
    /// speeds (angles, then lengths).
    ///
    /// With the suffix sums over the segments a joint carries, `S_t = Σ_{k≥t} m_k`,
    /// `A_s = Σ_{k≥s} m_k |c_k − p_s|² + I_k` and `B_s = Σ_{k≥s} m_k (c_k − p_s)`, and the
    /// partial velocities of the module doc, every entry is O(1) from them (for r ≤ s, angle
    /// coordinates r, s; `L_a`, `L_b` the lengths of soft segments a ≤ b):
    ///
    /// * `M_{r,s} = A_s + (p_s − p_r)·B_s` (as for the rigid chain, with the current lengths
    ///   and inertias);
    /// * `M_{r,L_a} = cross(B_{a+1} + S_{a+1} (p_{a+1} − p_r), e_a) + m_a f_a cross(c_a − p_r, e_a)`
    ///   for r ≤ a, and `cross(B_r, e_a)` for r > a;
    /// * `M_{L_a,L_b} = e_a·e_b (S_{b+1} + m_b f_b)` for a < b, `S_{b+1} + m_b f_b² + μ_b` on
    ///   the diagonal.
    ///
    /// O(N²), allocation-free; [`Soft::mass_matrix_reference`] (the partial velocities summed
    /// segment by segment) is what tests compare it with.
    pub fn mass_matrix(&self, chain: &Chain, k: &Kinematics, m: &mut [f64]) {
        with_const_n!(chain.n(), |n| self.mass_matrix_n::<true, _>(chain, n, self.len(), &self.index[..n], k, m))
    }

    /// [`Soft::mass_matrix`] for `n` segments, `ns` of them soft (`self.len()`) as `layout` says
    /// (constants in the specialized derivative); without `FULL` only the lower triangle is
    /// written (what the factorization reads).
    #[inline(always)]
    #[allow(unused_assignments)] // each_down!'s copy for column 0 updates the running sums unread
    pub(crate) fn mass_matrix_n<const FULL: bool, L: Layout>(
        &self,
        chain: &Chain,
        n: usize,
        ns: usize,
        layout: L,
        k: &Kinematics,
        m: &mut [f64],
    ) {
        let nc = n + ns;
        let (segs, axial) = (&chain.segments[..n], &self.axial[..ns]);
        let (joint, com, inertias) = (&k.joint_m[..n + 1], &k.com_m[..n], &k.soft_inertia[..n]);
        let (cos, sin) = (&k.cos[..n], &k.sin[..n]);
        let m = &mut m[..nc * nc];
        // S, A and B of the previous (more distal) column, t = s + 1.
        let (mut s_next, mut a_next, mut b_next) = (0.0, 0.0, Vector2::zeros());
        // Column by column from the tip, unrolled (the inner loops' trip counts are then constant).
        each_down!(n, |s| {
            let ps = joint[s];
            let mass = segs[s].mass_kg;
            // A_s, B_s from A_{s+1}, B_{s+1} with d = p_{s+1} − p_s:
            // Σ_{k>s} m_k |c_k − p_s|² = A'_{s+1} + 2 d·B_{s+1} + S_{s+1} |d|².
            let d = joint[s + 1] - ps;
            let dc = com[s] - ps;
            let a =
                a_next + 2.0 * d.dot(&b_next) + s_next * d.norm_squared() + mass * dc.norm_squared() + inertias[s][0];
            let b = b_next + d * s_next + dc * mass;
            for r in 0..=s {
                let v = a + (ps - joint[r]).dot(&b);
                if FULL {
                    m[r * nc + s] = v;
                }
                m[s * nc + r] = v;
            }
            // Angle s against the lengths of the soft segments before it: cross(B_s, e_t).
            for t in 0..s {
                if let Some(jt) = layout.soft_index(t) {
                    let v = cross(b, Vector2::new(cos[t], sin[t]));
                    if FULL {
                        m[s * nc + n + jt] = v;
                    }
                    m[(n + jt) * nc + s] = v;
                }
            }
            if let Some(j) = layout.soft_index(s) {
                let (col, f, e) = (n + j, axial[j].com_fraction, Vector2::new(cos[s], sin[s]));
                let mf = mass * f;
                // The angles r ≤ s against this length.
                for r in 0..=s {
                    let v = cross(b_next + (joint[s + 1] - joint[r]) * s_next, e) + mf * cross(com[s] - joint[r], e);
                    if FULL {
                        m[r * nc + col] = v;
                    }
                    m[col * nc + r] = v;
                }
                // This length against those of the soft segments before it (jt < j), and itself.
                let w = s_next + mf;
                for t in 0..s {
                    if let Some(jt) = layout.soft_index(t) {
                        let v = Vector2::new(cos[t], sin[t]).dot(&e) * w;
                        if FULL {
                            m[(n + jt) * nc + col] = v;
                        }
                        m[col * nc + n + jt] = v;
                    }
                }
                m[col * nc + col] = s_next + mf * f + inertias[s][2];
            }
            s_next += mass;
            (a_next, b_next) = (a, b);
        });
    }

    /// The mass matrix from the partial velocities, summed segment by segment: O(n·N²), the
    /// definition [`Soft::mass_matrix`] is checked against.
    #[cfg(test)]
    pub(crate) fn mass_matrix_reference(&self, chain: &Chain, k: &Kinematics, m: &mut [f64]) {
        let n = chain.n();
        let nn = n + self.len();
        m[..nn * nn].fill(0.0);
        // Partial velocities of one segment's centre of mass, per coordinate (zero where the
        // coordinate does not move it).
        let mut pv = [Vector2::zeros(); 32];
        let mut pv_vec;
        let pv: &mut [Vector2<f64>] = if nn <= 32 {
            &mut pv[..nn]
        } else {
            pv_vec = vec![Vector2::zeros(); nn];
            &mut pv_vec
        };
        for kk in 0..n {
            let mass = chain.segments[kk].mass_kg;
            let ck = k.com_m[kk];
            pv.fill(Vector2::zeros());
            for (r, pvr) in pv.iter_mut().enumerate().take(kk + 1) {
                *pvr = perp(ck - k.joint_m[r]);
            }
            for (j, ax) in self.axial.iter().enumerate() {
                let s = ax.segment;
                let e = Vector2::new(k.cos[s], k.sin[s]);
                if s < kk {
                    pv[n + j] = e;
                } else if s == kk {
                    pv[n + j] = e * ax.com_fraction;
                }
            }
            let (inertia, _) = self.inertia_now(chain, kk, k);
            for a in 0..nn {
                if pv[a] == Vector2::zeros() && a > kk {
                    continue;
                }
                for b in a..nn {
                    let mut v = mass * pv[a].dot(&pv[b]);
                    if a <= kk && b <= kk {
                        v += inertia;
                    }
                    m[a * nn + b] += v;
                }
            }
        }
        for (j, ax) in self.axial.iter().enumerate() {
            let (mu, _) = ax.deformation_inertia(k.stretch[ax.segment]);
            m[(n + j) * nn + n + j] += mu;
        }
        for a in 0..nn {
            for b in 0..a {
                m[a * nn + b] = m[b * nn + a];
            }
        }
    }

    /// Adds the generalized inertia forces at zero generalized accelerations and gravity to
    /// `q_gen` (length N).
    pub fn add_bias_and_gravity(&self, chain: &Chain, k: &mut Kinematics, q_gen: &mut [f64]) {
        with_const_n!(chain.n(), |n| self.add_bias_and_gravity_n(chain, n, self.len(), &self.index[..n], k, q_gen))
    }

    /// [`Soft::add_bias_and_gravity`] for `n` segments, `ns` of them soft as `layout` says
    /// (constants in the specialized derivative).
    #[inline(always)]
    pub(crate) fn add_bias_and_gravity_n<L: Layout>(
        &self,
        chain: &Chain,
        n: usize,
        ns: usize,
        layout: L,
        k: &mut Kinematics,
        q_gen: &mut [f64],
    ) {
        let g = chain.gravity_m_s2;
        let (segs, axial, q_gen) = (&chain.segments[..n], &self.axial[..ns], &mut q_gen[..n + ns]);
        let (omega, cos, sin) = (&k.omega_rad_s[..n], &k.cos[..n], &k.sin[..n]);
        let (joint, com, rate, inertias) =
            (&k.joint_m[..n + 1], &k.com_m[..n], &k.length_rate_m_s[..n], &k.soft_inertia[..n]);
        let force = &mut k.force_n[..n];
        let mut a_prox = Vector2::zeros();
        for b in 0..n {
            let w = omega[b];
            let e = Vector2::new(cos[b], sin[b]);
            let v = rate[b];
            let mut a_b = a_prox - (com[b] - joint[b]) * (w * w);
            if let Some(j) = layout.soft_index(b) {
                a_b += perp(e) * (2.0 * axial[j].com_fraction * v * w);
            }
            force[b] = (g - a_b) * segs[b].mass_kg;
            a_prox += perp(e) * (2.0 * v * w) - (joint[b + 1] - joint[b]) * (w * w);
        }
        let mut f_sum = Vector2::zeros();
        let mut moment_sum = 0.0;
        let mut internal = 0.0;
        for r in (0..n).rev() {
            let f_r = force[r];
            if let Some(j) = layout.soft_index(r) {
                let ax = &axial[j];
                let e = Vector2::new(cos[r], sin[r]);
                let (w, v) = (omega[r], rate[r]);
                let [_, di, _, dmu] = inertias[r];
                q_gen[n + j] += e.dot(&(f_sum + f_r * ax.com_fraction)) + 0.5 * di * w * w - 0.5 * dmu * v * v;
                internal += di * v * w;
            }
            f_sum += f_r;
            moment_sum += cross(com[r], f_r);
            q_gen[r] += moment_sum - cross(joint[r], f_sum) - internal;
        }
    }

    pub fn kinetic_energy_j(&self, chain: &Chain, k: &Kinematics) -> f64 {
        let mut e = 0.0;
        for (i, s) in chain.segments.iter().enumerate() {
            let (inertia, _) = self.inertia_now(chain, i, k);
            e += 0.5 * (s.mass_kg * k.com_vel_m_s[i].norm_squared() + inertia * k.omega_rad_s[i].powi(2));
            if let Some(j) = self.index[i] {
                let (mu, _) = self.axial[j].deformation_inertia(k.stretch[i]);
                e += 0.5 * mu * k.length_rate_m_s[i].powi(2);
            }
        }
        e
    }

    /// Angular momentum of the whole chain about the (fixed) jaw joint.
    pub fn angular_momentum_about_jaw_joint(&self, chain: &Chain, k: &Kinematics) -> f64 {
        chain
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| {
                s.mass_kg * cross(k.com_m[i], k.com_vel_m_s[i]) + self.inertia_now(chain, i, k).0 * k.omega_rad_s[i]
            })
            .sum()
    }

    /// Angular momentum of segments 1.. (the tongue) about the moving symphysis (joint 1), with
    /// velocities relative to it: `Σ m_i (c_i − S) × (v_i − v_S) + I_i(λ_i) ω_i`, each inertia at
    /// the segment's current stretch. A segment's axial deformation adds nothing: its mass
    /// elements move along the axis through its centre of mass. `v_S` includes the jaw's own
    /// length rate when the jaw is soft.
    pub fn angular_momentum_tongue_about_symphysis(&self, chain: &Chain, k: &Kinematics) -> f64 {
        if chain.n() < 2 {
            return 0.0;
        }
        let s_pos = k.joint_m[1];
        let s_vel = perp(s_pos) * k.omega_rad_s[0] + k.axial_point_velocity(0, s_pos);
        chain
            .segments
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, s)| {
                s.mass_kg * cross(k.com_m[i] - s_pos, k.com_vel_m_s[i] - s_vel)
                    + self.inertia_now(chain, i, k).0 * k.omega_rad_s[i]
            })
            .sum()
    }

    /// `∂P/∂ℓ` of a point P of `body` (0 = ground) for the soft coordinate `j`, where P sits at
    /// `x_ref` along the body's axis at its reference length.
    #[inline]
    pub fn point_length_partial(&self, k: &Kinematics, body: usize, x_ref: f64, j: usize) -> Vector2<f64> {
        let (s, f) = (self.axial[j].segment, self.axial[j].inv_reference_length);
        Self::segment_length_partial(body, x_ref, s, Vector2::new(k.cos[s], k.sin[s]), f)
    }

    /// [`Soft::point_length_partial`] for the soft segment `s`, given its axis `e` and
    /// `inv_reference_length` (what the caller already has at hand).
    #[inline(always)]
    pub(crate) fn segment_length_partial(
        body: usize,
        x_ref: f64,
        s: usize,
        e: Vector2<f64>,
        inv_reference_length: f64,
    ) -> Vector2<f64> {
        if body == 0 || s + 1 > body {
            return Vector2::zeros();
        }
        if s + 1 < body {
            e
        } else {
            e * (x_ref * inv_reference_length)
        }
    }

    /// Adds the length-coordinate generalized forces of the contacts recorded in `cs` (forces
    /// on the tongue's capsules; the bones ride on rigid bodies proximal to every soft segment,
    /// so only the capsule's side of each pair moves with a length). Besides moving the capsule
    /// axis, a length thins the capsule (`r = r₀/√λ`, `∂r/∂ℓ = −r/(2ℓ)`), so a squeezed segment
    /// is also pushed to lengthen by `F_n·r/(2ℓ)`: the hydrostat's response to compression.
    pub fn add_contact_forces(
        &self,
        k: &Kinematics,
        mouth: &crate::mouth::Mouth,
        cs: &crate::mouth::ContactScratch,
        q_len: &mut [f64],
    ) {
        for p in &cs.points {
            let f = p.normal * p.normal_force_n + perp(p.normal) * p.friction_force_n;
            let seg = p.segment;
            if let (Some(j), Some(r0)) = (self.index[seg], mouth.radius_m[seg]) {
                q_len[j] += p.normal_force_n * r0 * k.thinning[seg] / (2.0 * k.length_m[seg]);
            }
            for (j, ax) in self.axial.iter().enumerate() {
                let s = ax.segment;
                if s < seg {
                    q_len[j] += f.dot(&Vector2::new(k.cos[s], k.sin[s]));
                } else if s == seg {
                    let e = Vector2::new(k.cos[s], k.sin[s]);
                    // The capsule's material point under the contact: on its axis, r − δ from
                    // the bone's contact point along the normal (an endpoint for an
                    // endpoint–edge feature, the closest axis point for a corner).
                    let r = mouth.radius_m[seg].unwrap_or(0.0) * k.thinning[seg];
                    let axis = p.point_m + p.normal * (r - p.depth_m);
                    q_len[j] += f.dot(&e) * ((axis - k.joint_m[s]).dot(&e) / k.length_m[s]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::HeldInputs;
    use crate::model::Model;
    use crate::params::AxialParams;

    /// The litoria chain with its three tongue segments soft, nothing else acting but the
    /// tissue (undamped unless `viscosity`), gravity as given.
    fn bare_soft(viscosity: f64, gravity: bool) -> Model {
        let mut p = PlantParams::preset("mallett-2001").unwrap();
        for s in p.segments.iter_mut().skip(1) {
            s.axial = Some(AxialParams {
                youngs_modulus_pa: 4200.0,
                viscosity_pa_s: viscosity,
                rest_length_m: None,
                min_length_m: 0.2 * s.length_m,
                max_length_m: 5.0 * s.length_m,
                stop_stiffness_n_per_m: 200.0,
                stop_damping_n_s_per_m: 0.0,
                stop_damping_ramp_m: 1e-5,
            });
        }
        p.muscles.clear();
        p.limits.clear();
        p.hyoid = None;
        p.strike.excitations.clear();
        p.gravity.enabled = gravity;
        Model::new(p).unwrap()
    }

    fn start_state(model: &Model) -> Vec<f64> {
        // Tongue everted and bent, lengths off rest, everything moving.
        let mut y = model.initial_state();
        y[..4].copy_from_slice(&[-0.6, 0.4, 0.3, -0.25]);
        y[4..8].copy_from_slice(&[-20.0, 35.0, -15.0, 25.0]);
        let l0 = 2 * 4 + model.n_muscles();
        for j in 0..3 {
            y[l0 + j] *= [1.2, 0.9, 1.3][j];
            y[l0 + 3 + j] = [0.1, -0.05, 0.2][j];
        }
        y
    }

    fn energy(model: &Model, y: &[f64], s: &mut crate::model::Scratch) -> (f64, f64) {
        let (n, nc) = (4, model.n_coordinates());
        let l0 = 2 * n + model.n_muscles();
        let q: Vec<f64> = y[..n].iter().chain(&y[l0..l0 + 3]).copied().collect();
        let u: Vec<f64> = y[n..2 * n].iter().chain(&y[l0 + 3..l0 + 6]).copied().collect();
        assert_eq!(q.len(), nc);
        model.coordinate_kinematics(&q, &u, s);
        let soft = model.soft.as_ref().unwrap();
        let ke = model.kinetic_energy_j(s);
        let pe_g = model.chain.potential_energy_j(&s.kin);
        let pe_t: f64 = soft.axial.iter().zip(&y[l0..l0 + 3]).map(|(a, l)| a.elastic_energy_j(*l)).sum();
        (ke + pe_g + pe_t, model.angular_momentum_about_jaw_joint(s))
    }

    fn rk4(model: &Model, y: &mut [f64], dt: f64, steps: usize) {
        let inputs = HeldInputs { jaw_torque_n_m: 0.0, excitation: vec![] };
        let mut s = model.scratch();
        let len = y.len();
        let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; len], vec![0.0; len], vec![0.0; len], vec![0.0; len]);
        let mut tmp = vec![0.0; len];
        for _ in 0..steps {
            model.derivative(0.0, y, &inputs, &mut s, &mut k1);
            tmp.iter_mut().zip(y.iter()).zip(&k1).for_each(|((t, a), k)| *t = a + 0.5 * dt * k);
            model.derivative(0.0, &tmp, &inputs, &mut s, &mut k2);
            tmp.iter_mut().zip(y.iter()).zip(&k2).for_each(|((t, a), k)| *t = a + 0.5 * dt * k);
            model.derivative(0.0, &tmp, &inputs, &mut s, &mut k3);
            tmp.iter_mut().zip(y.iter()).zip(&k3).for_each(|((t, a), k)| *t = a + dt * k);
            model.derivative(0.0, &tmp, &inputs, &mut s, &mut k4);
            for i in 0..len {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }

    #[test]
    fn soft_kinetic_energy_equals_half_u_m_u() {
        let model = bare_soft(0.0, false);
        let mut s = model.scratch();
        let q = [-0.3, 2.5, 0.4, -0.2, 0.005, 0.004, 0.007];
        let u = [-10.0, 30.0, -5.0, 12.0, 0.3, -0.2, 0.5];
        model.coordinate_kinematics(&q, &u, &mut s);
        let m = model.mass_matrix(&q, &mut s);
        model.coordinate_kinematics(&q, &u, &mut s);
        let e: f64 =
            (0..7).flat_map(|r| (0..7).map(move |c| (r, c))).map(|(r, c)| 0.5 * u[r] * m[r * 7 + c] * u[c]).sum();
        let ke = model.kinetic_energy_j(&s);
        assert!((e - ke).abs() < 1e-12 * ke, "{e} vs {ke}");
    }

    #[test]
    fn undamped_soft_chain_conserves_energy_under_gravity() {
        let model = bare_soft(0.0, true);
        let mut s = model.scratch();
        let mut y = start_state(&model);
        let (e0, _) = energy(&model, &y, &mut s);
        rk4(&model, &mut y, 5e-6, 4_000);
        let (e1, _) = energy(&model, &y, &mut s);
        assert!(((e1 - e0) / e0).abs() < 1e-7, "{e0} -> {e1}");
    }

    #[test]
    fn tongue_angular_momentum_about_the_symphysis_uses_the_stretched_inertia() {
        // H_S(tongue) = H_O(chain) − H_O(jaw) − S × Σ m_i v_i − (Σ m_i c_i) × v_S + m_T S × v_S
        // (i ≥ 1), with H_O the chain's momentum about the jaw joint (conserved: test below).
        let model = Model::new(soft_litoria(4.2e3)).unwrap();
        let soft = model.soft.as_ref().unwrap();
        let mut s = model.scratch();
        let mut y = model.initial_state();
        let n = model.n_segments();
        let ns = soft.len();
        let l0 = 2 * n + model.n_muscles();
        for (j, v) in [0.3, 2.0, -1.5, 0.8].iter().enumerate() {
            y[n + j] = *v;
        }
        for j in 0..ns {
            y[l0 + j] *= 1.0 + 0.15 * (j as f64 + 1.0); // stretched 15-45 %
            y[l0 + ns + j] = 0.02 * (j as f64 - 1.0);
        }
        model.forces(
            0.0,
            &y,
            &crate::actuation::OpenLoop::default_strike(&model.params),
            &mut s,
            crate::model::Forces::ALL,
        );
        let (k, chain) = (&s.kin, &model.chain);
        let h_s = soft.angular_momentum_tongue_about_symphysis(chain, k);
        let h_o = soft.angular_momentum_about_jaw_joint(chain, k);
        let jaw = chain.segments[0].mass_kg * cross(k.com_m[0], k.com_vel_m_s[0])
            + chain.segments[0].inertia_kg_m2 * k.omega_rad_s[0];
        let sp = k.joint_m[1];
        let sv = perp(sp) * k.omega_rad_s[0];
        let (mut m_t, mut p_t, mut mc_t) = (0.0, Vector2::zeros(), Vector2::zeros());
        for i in 1..n {
            let m = chain.segments[i].mass_kg;
            m_t += m;
            p_t += k.com_vel_m_s[i] * m;
            mc_t += k.com_m[i] * m;
        }
        let want = h_o - jaw - cross(sp, p_t) - cross(mc_t, sv) + m_t * cross(sp, sv);
        assert!((h_s - want).abs() <= 1e-12 * want.abs().max(1e-12), "{h_s} vs {want}");
        // The rigid chain's formula (reference-length inertia) gives another number here.
        let rigid = chain.angular_momentum_tongue_about_symphysis(k);
        assert!((rigid - want).abs() > 1e-6 * want.abs(), "{rigid} vs {want}");
    }

    #[test]
    fn free_soft_chain_conserves_angular_momentum_about_the_jaw_joint() {
        // Internal tissue damping dissipates energy but cannot change the angular momentum.
        let model = bare_soft(50.0, false);
        let mut s = model.scratch();
        let mut y = start_state(&model);
        let (e0, h0) = energy(&model, &y, &mut s);
        rk4(&model, &mut y, 5e-6, 4_000);
        let (e1, h1) = energy(&model, &y, &mut s);
        assert!(((h1 - h0) / h0).abs() < 1e-9, "{h0} -> {h1}");
        assert!(e1 < e0, "damping must dissipate: {e0} -> {e1}");
    }

    /// The litoria plant (mouth, muscles, hyoid) with its tongue segments soft.
    fn soft_litoria(youngs_modulus_pa: f64) -> PlantParams {
        let mut p = PlantParams::preset("litoria-caerulea").unwrap();
        for s in p.segments.iter_mut().skip(1) {
            s.axial = Some(AxialParams {
                youngs_modulus_pa,
                viscosity_pa_s: 5.0,
                rest_length_m: None,
                min_length_m: 0.5 * s.length_m,
                max_length_m: 2.0 * s.length_m,
                stop_stiffness_n_per_m: 200.0,
                stop_damping_n_s_per_m: 0.05,
                stop_damping_ramp_m: 1e-5,
            });
        }
        p
    }

    #[test]
    fn muscle_length_gradient_matches_finite_differences() {
        let model = Model::new(soft_litoria(4200.0)).unwrap();
        let soft = model.soft.as_ref().unwrap();
        let mut s = model.scratch();
        let shift = Vector2::new(0.002, -0.001);
        // Mouth shut and tongue folded (GG straight, HG not wrapped); everted (HG over the jaw tip).
        for q in [[0.0, 3.0, 0.1, -0.1], [-0.9, -0.8, 0.3, 0.2]] {
            let lens = [0.0045, 0.0042, 0.0061];
            let len_at = |lens: &[f64], s: &mut crate::model::Scratch, mus: &crate::muscle::Muscle| {
                let qq: Vec<f64> = q.iter().chain(lens).copied().collect();
                model.coordinate_kinematics(&qq, &[0.0; 7], s);
                let mut g = [0.0; 4];
                let mut dir = Vector2::zeros();
                mus.path_shifted_n(4, &s.kin, shift, &mut g, &mut dir)
            };
            for mus in &model.muscles {
                len_at(&lens, &mut s, mus);
                let mut gl = [0.0; 3];
                mus.length_gradient(&s.kin, soft, shift, &mut gl);
                for j in 0..3 {
                    let h = 1e-8;
                    let (mut lp, mut lm) = (lens, lens);
                    lp[j] += h;
                    lm[j] -= h;
                    let fd = (len_at(&lp, &mut s, mus) - len_at(&lm, &mut s, mus)) / (2.0 * h);
                    assert!((fd - gl[j]).abs() < 1e-6, "{} q={q:?} j={j}: {fd} vs {}", mus.name, gl[j]);
                }
            }
        }
    }

    #[test]
    fn contact_length_force_is_minus_the_gradient_of_its_energy() {
        let mut p = soft_litoria(4200.0);
        p.muscles.clear();
        p.strike.excitations.clear();
        p.hyoid = None;
        let c = p.contact.as_mut().unwrap();
        c.damping_s_per_m = 0.0;
        c.friction_coefficient = 0.0;
        let model = Model::new(p).unwrap();
        let soft = model.soft.as_ref().unwrap();
        let mouth = model.mouth.as_ref().unwrap();
        let mut s = model.scratch();
        let pi = std::f64::consts::PI;
        let energy_and_force = |q: &[f64], s: &mut crate::model::Scratch| {
            model.coordinate_kinematics(q, &[0.0; 7], s);
            let mut g = vec![0.0; 4];
            mouth.apply(&s.kin, &[0.0; 4], &mut s.contact, &mut g);
            let mut gl = vec![0.0; 3];
            soft.add_contact_forces(&s.kin, mouth, &s.contact, &mut gl);
            (mouth.elastic_energy_j(&s.contact), gl, s.contact.points.len())
        };
        let mut tested = 0;
        // Pressed into the floor; raised into the palate (both with stretched segments).
        for q in [[-0.5, pi, 0.02, -0.01, 0.0046, 0.0055, 0.006], [0.0, 3.0, -0.25, 0.0, 0.0044, 0.0047, 0.0058]] {
            let (_, gl, count) = energy_and_force(&q, &mut s);
            if count == 0 {
                continue;
            }
            tested += 1;
            let scale = gl.iter().map(|v| v.abs()).fold(1e-9, f64::max);
            for j in 0..3 {
                let h = 1e-9;
                let (mut qp, mut qm) = (q, q);
                qp[4 + j] += h;
                qm[4 + j] -= h;
                let fd = -(energy_and_force(&qp, &mut s).0 - energy_and_force(&qm, &mut s).0) / (2.0 * h);
                assert!((fd - gl[j]).abs() < 1e-4 * scale, "q={q:?} j={j}: {fd} vs {}", gl[j]);
            }
        }
        assert_eq!(tested, 2);
    }

    #[test]
    fn a_soft_plant_too_stiff_for_the_step_diverges() {
        use crate::sim::{simulate, SimOptions};
        // 1 GPa tongue tissue: an axial period far below the 0.1 ms RK4 step.
        let model = Model::new(soft_litoria(1e9)).unwrap();
        let mut inputs = crate::actuation::OpenLoop::default_strike(&model.params);
        let opts = SimOptions::new(model.params.strike.start_time_s, 0.05);
        match simulate(&model, &mut inputs, &model.initial_state(), &opts) {
            Err(crate::error::SimulationError::Diverged { .. }) => {}
            other => panic!("expected divergence, got {:?}", other.map(|t| t.time_s.len())),
        }
    }

    #[test]
    fn bad_axial_parameters_name_the_field_and_the_bound() {
        let check = |edit: &dyn Fn(&mut AxialParams), field: &str, bound: &str| {
            let mut p = soft_litoria(4200.0);
            edit(p.segments[2].axial.as_mut().unwrap());
            let e = p.validate().unwrap_err();
            assert_eq!(e.field(), field, "{e}");
            assert!(e.to_string().contains(bound), "{e}");
        };
        check(&|a| a.youngs_modulus_pa = 0.0, "segment[2].axial.youngs_modulus_pa", "> 0");
        check(&|a| a.youngs_modulus_pa = -4200.0, "segment[2].axial.youngs_modulus_pa", "> 0");
        check(&|a| a.rest_length_m = Some(0.02), "segment[2].axial.rest_length_m", "in [min_length_m, max_length_m]");
        check(&|a| a.rest_length_m = Some(0.001), "segment[2].axial.rest_length_m", "in [min_length_m, max_length_m]");
        check(&|a| a.min_length_m = -0.001, "segment[2].axial.min_length_m", "> 0");
        check(&|a| a.min_length_m = 0.0, "segment[2].axial.min_length_m", "> 0");
        check(&|a| a.max_length_m = 0.001, "segment[2].axial.max_length_m", "> min_length_m");
        check(&|a| a.viscosity_pa_s = -1.0, "segment[2].axial.viscosity_pa_s", ">= 0");
        let mut p = soft_litoria(4200.0);
        p.segments[2].shape = None;
        p.segments[2].inertia_kg_m2 = Some(1e-10);
        assert_eq!(p.validate().unwrap_err().field(), "segment[2].shape");
    }

    #[test]
    fn litoria_soft_genioglossus_shortens_the_tongue_before_it_passes_the_symphysis() {
        // The mechanical puller's target (issue 11): at least 10 % shorter than at rest before
        // the tip passes over the symphysis; the mouth's targets are tested in tests/test_mouth.py.
        let model = Model::preset("litoria-caerulea-soft").unwrap();
        let m = strike_metrics(&model, 0.12).unwrap();
        assert!(m.passes_symphysis_s.is_finite() && m.passes_symphysis_s < 0.08, "{m:?}");
        assert!(m.min_length_before_symphysis <= 0.90, "{m:?}");
        assert!(m.min_length_s < m.passes_symphysis_s, "{m:?}");
    }

    /// dy/dt of a soft plant by the general path the specialized one replaces: the mass matrix
    /// from the partial velocities, nalgebra-checked Cholesky, each muscle's length gradient from
    /// a second walk of its path, and the mouth's full contact scan with the length forces
    /// added from its recorded points.
    fn reference_derivative(model: &Model, y: &[f64], s: &mut crate::model::Scratch, dy: &mut [f64]) {
        let soft = model.soft.as_ref().unwrap();
        let (n, m, ns) = (model.n_segments(), model.n_muscles(), soft.len());
        let (l0, nc) = (2 * n + m, n + ns);
        let (q, u, act) = (&y[..n], &y[n..2 * n], &y[2 * n..l0]);
        let (len, rate) = (&y[l0..l0 + ns], &y[l0 + ns..l0 + 2 * ns]);
        soft.kinematics(&model.chain, q, u, len, rate, &mut s.kin);
        let mut g = vec![0.0; nc];
        g[0] += s.jaw_torque_n_m;
        for l in &model.limits {
            g[l.joint] += l.torque_n_m(q[l.joint], u[l.joint]);
        }
        for (j, ax) in soft.axial.iter().enumerate() {
            let out = ax.forces(len[j], rate[j]);
            g[n + j] += out.stop_force_n - out.tissue_force_n;
        }
        let hyoid_muscle = model.hyoid.as_ref().map(|h| h.muscle);
        for (j, mus) in model.muscles.iter().enumerate() {
            let (mut dq, mut dl) = (vec![0.0; n], vec![0.0; ns]);
            let shift = if hyoid_muscle == Some(j) { s.hyoid_offset_m } else { Vector2::zeros() };
            let mut dir = Vector2::zeros();
            let length = mus.path_shifted_n(n, &s.kin, shift, &mut dq, &mut dir);
            mus.length_gradient(&s.kin, soft, shift, &mut dl);
            let mut velocity: f64 = dq.iter().zip(u).map(|(a, b)| a * b).sum::<f64>()
                + dl.iter().zip(rate).map(|(a, b)| a * b).sum::<f64>();
            if hyoid_muscle == Some(j) {
                velocity -= dir.dot(&s.hyoid_velocity_m_s);
            }
            let f = mus.force(act[j], length, velocity).force_n;
            g.iter_mut().zip(dq.iter().chain(&dl)).for_each(|(gr, d)| *gr -= f * d);
            dy[2 * n + j] = crate::muscle::activation_rate(&mus.activation, s.muscle[j].excitation, act[j]);
        }
        if let Some(mouth) = &model.mouth {
            mouth.apply(&s.kin, u, &mut s.contact, &mut g[..n]);
            soft.add_contact_forces(&s.kin, mouth, &s.contact, &mut g[n..]);
        }
        soft.add_bias_and_gravity(&model.chain, &mut s.kin, &mut g);
        let mut mass = vec![0.0; nc * nc];
        soft.mass_matrix_reference(&model.chain, &s.kin, &mut mass);
        assert!(crate::linalg::cholesky_solve_in_place(&mut mass, &mut g, nc));
        dy[..n].copy_from_slice(u);
        dy[n..2 * n].copy_from_slice(&g[..n]);
        dy[l0..l0 + ns].copy_from_slice(rate);
        dy[l0 + ns..l0 + 2 * ns].copy_from_slice(&g[n..]);
    }

    /// The largest deviation of the specialized derivative from [`reference_derivative`] over
    /// the states `ys` (taken in order, so the contacts' feature lists carry over), each
    /// component relative to its largest magnitude over the states; and how many states touched.
    fn deviation_from_reference(model: &Model, ys: &[(f64, Vec<f64>)]) -> (f64, usize) {
        let inputs = crate::actuation::OpenLoop::default_strike(&model.params);
        let (mut fast, mut general) = (model.scratch(), model.scratch());
        let len = model.state_len();
        let mut rows = Vec::new();
        let mut touched = 0;
        for (t, y) in ys {
            let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
            model.derivative(*t, y, &inputs, &mut fast, &mut a);
            model.load_inputs(*t, &inputs, &mut general);
            reference_derivative(model, y, &mut general, &mut b);
            touched += usize::from(!general.contact.points.is_empty());
            rows.push((a, b));
        }
        let scale: Vec<f64> =
            (0..len).map(|c| rows.iter().map(|(_, b)| b[c].abs()).fold(f64::MIN_POSITIVE, f64::max)).collect();
        let worst = rows
            .iter()
            .flat_map(|(a, b)| (0..len).map(move |c| (a[c] - b[c]).abs()))
            .zip((0..ys.len()).flat_map(|_| scale.iter()))
            .map(|(d, sc)| d / sc)
            .fold(0.0, f64::max);
        (worst, touched)
    }

    /// Every state of a preset's default strike (RK4 at 0.1 ms, every substep), in order.
    fn strike_states(model: &Model, duration_s: f64) -> Vec<(f64, Vec<f64>)> {
        use crate::sim::{simulate, SimOptions};
        let mut opts = SimOptions::new(model.params.strike.start_time_s, duration_s);
        opts.output_rate_hz = 1e4;
        let mut inputs = crate::actuation::OpenLoop::default_strike(&model.params);
        let t = simulate(model, &mut inputs, &model.initial_state(), &opts).unwrap();
        let (n, m, ns) = (model.n_segments(), model.n_muscles(), model.n_soft());
        (0..t.len())
            .map(|i| {
                let mut y = Vec::with_capacity(model.state_len());
                y.extend_from_slice(&t.q[i * n..(i + 1) * n]);
                y.extend_from_slice(&t.u[i * n..(i + 1) * n]);
                y.extend_from_slice(&t.activation[i * m..(i + 1) * m]);
                y.extend_from_slice(&t.soft_length_m[i * ns..(i + 1) * ns]);
                y.extend_from_slice(&t.soft_length_rate_m_s[i * ns..(i + 1) * ns]);
                (t.time_s[i], y)
            })
            .collect()
    }

    #[test]
    fn specialized_soft_derivative_matches_the_general_path_over_a_strike() {
        let model = Model::preset("litoria-caerulea-soft").unwrap();
        let (worst, touched) = deviation_from_reference(&model, &strike_states(&model, 0.2));
        assert!(worst < 1e-12, "largest relative deviation {worst:e}");
        assert!(touched > 100, "only {touched} states in contact");
        // A layout the specialization does not cover (one soft segment of three), through
        // contacts with a stiffer tissue.
        let mut p = soft_litoria(4200.0);
        p.segments[1].axial = None;
        p.segments[3].axial = None;
        let model = Model::new(p).unwrap();
        let (worst, touched) = deviation_from_reference(&model, &strike_states(&model, 0.2));
        assert!(worst < 1e-12, "one soft segment: largest relative deviation {worst:e}");
        assert!(touched > 100, "one soft segment: only {touched} states in contact");
    }

    #[test]
    fn soft_contacts_with_feature_lists_give_the_full_scans_forces_bit_for_bit() {
        let model = Model::preset("litoria-caerulea-soft").unwrap();
        let (soft, mouth) = (model.soft.as_ref().unwrap(), model.mouth.as_ref().unwrap());
        let contact = soft.contact.as_ref().unwrap();
        let (n, nc) = (model.n_segments(), model.n_coordinates());
        let (mut s, mut fast, mut fast_rec) = (model.scratch(), model.scratch(), model.scratch());
        let (mut touching, mut quiet) = (0, 0);
        for (_, y) in strike_states(&model, 0.2) {
            let l0 = 2 * n + model.n_muscles();
            let u = &y[n..2 * n];
            soft.kinematics(&model.chain, &y[..n], u, &y[l0..l0 + 3], &y[l0 + 3..l0 + 6], &mut s.kin);
            let mut want = vec![0.0; nc];
            mouth.apply(&s.kin, u, &mut s.contact, &mut want[..n]);
            soft.add_contact_forces(&s.kin, mouth, &s.contact, &mut want[n..]);
            let (mut got, mut got_rec) = (vec![0.0; nc], vec![0.0; nc]);
            contact.apply::<false>(&s.kin, u, soft, &mut fast.soft_contact, &mut fast.contact, &mut got);
            contact.apply::<true>(&s.kin, u, soft, &mut fast_rec.soft_contact, &mut fast_rec.contact, &mut got_rec);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want));
            assert_eq!(bits(&got_rec), bits(&want));
            assert_eq!(fast_rec.contact.points, s.contact.points);
            assert_eq!(fast_rec.contact.bone_force_n, s.contact.bone_force_n);
            assert_eq!(fast_rec.contact.bone_depth_m, s.contact.bone_depth_m);
            assert_eq!(fast_rec.contact.generalized_force_n_m, s.contact.generalized_force_n_m);
            if s.contact.points.is_empty() {
                quiet += 1;
            } else {
                touching += 1;
            }
        }
        assert!(touching > 100 && quiet > 100, "{touching} states touching, {quiet} quiet");
    }

    #[test]
    fn fused_muscle_path_gives_the_separate_length_gradient_bit_for_bit() {
        let model = Model::new(soft_litoria(4200.0)).unwrap();
        let soft = model.soft.as_ref().unwrap();
        let mut s = model.scratch();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..5_000 {
            let q: Vec<f64> = (0..4).map(|_| (2.0 * next() - 1.0) * 3.5).collect();
            let lens: Vec<f64> = [0.004, 0.005, 0.005].iter().map(|l| l * (0.5 + next())).collect();
            let shift = Vector2::new(next() - 0.5, next() - 0.5) * 0.004;
            soft.kinematics(&model.chain, &q, &[0.0; 4], &lens, &[0.0; 3], &mut s.kin);
            for mus in &model.muscles {
                let (mut g, mut g2, mut gl, mut gl2) = ([0.0; 4], [0.0; 4], [0.0; 3], [0.0; 3]);
                let (mut dir, mut dir2) = (Vector2::zeros(), Vector2::zeros());
                let l = mus.path_soft_n(4, &s.kin, soft, &soft.index[..], shift, &mut g, &mut gl, &mut dir);
                // The compile-time layout (this plant's) gives the same bits.
                let (mut g3, mut gl3, mut dir3) = ([0.0; 4], [0.0; 3], Vector2::zeros());
                let l3 = mus.path_soft_n(4, &s.kin, soft, TongueSoft, shift, &mut g3, &mut gl3, &mut dir3);
                assert!(soft.is_tongue_soft());
                assert_eq!(l.to_bits(), l3.to_bits());
                assert_eq!(g.map(f64::to_bits), g3.map(f64::to_bits));
                assert_eq!(gl.map(f64::to_bits), gl3.map(f64::to_bits));
                assert_eq!((dir.x.to_bits(), dir.y.to_bits()), (dir3.x.to_bits(), dir3.y.to_bits()));
                let l2 = mus.path_shifted_n(4, &s.kin, shift, &mut g2, &mut dir2);
                mus.length_gradient(&s.kin, soft, shift, &mut gl2);
                assert_eq!(l.to_bits(), l2.to_bits());
                assert_eq!(g.map(f64::to_bits), g2.map(f64::to_bits));
                assert_eq!(gl.map(f64::to_bits), gl2.map(f64::to_bits), "{} q={q:?}", mus.name);
                assert_eq!((dir.x.to_bits(), dir.y.to_bits()), (dir2.x.to_bits(), dir2.y.to_bits()));
            }
        }
    }

    #[test]
    fn mass_matrix_matches_the_partial_velocity_sums_for_every_layout() {
        // Every subset of the four segments soft (the jaw too, without a mouth).
        for mask in 1..16u32 {
            let mut p = PlantParams::preset("mallett-2001").unwrap();
            for (i, s) in p.segments.iter_mut().enumerate() {
                if mask & (1 << i) != 0 {
                    s.shape = Some(Shape::Cylinder { radius_m: 0.0015 });
                    s.inertia_kg_m2 = None;
                    s.axial = Some(AxialParams {
                        youngs_modulus_pa: 4200.0,
                        viscosity_pa_s: 0.0,
                        rest_length_m: None,
                        min_length_m: 0.2 * s.length_m,
                        max_length_m: 5.0 * s.length_m,
                        stop_stiffness_n_per_m: 200.0,
                        stop_damping_n_s_per_m: 0.0,
                        stop_damping_ramp_m: 1e-5,
                    });
                }
            }
            let model = Model::new(p).unwrap();
            let soft = model.soft.as_ref().unwrap();
            let (n, ns) = (4, soft.len());
            let nc = n + ns;
            let mut s = model.scratch();
            for trial in 0..50 {
                let x = trial as f64;
                let q: Vec<f64> = (0..n).map(|i| (1.3 * x + 0.7 * i as f64).sin() * 3.0).collect();
                let lens: Vec<f64> = soft
                    .axial
                    .iter()
                    .map(|a| a.reference_length_m * (1.0 + 0.6 * (x + a.segment as f64).cos()))
                    .collect();
                soft.kinematics(&model.chain, &q, &[0.0; 4], &lens, &vec![0.0; ns], &mut s.kin);
                let (mut fast, mut reference) = (vec![0.0; nc * nc], vec![0.0; nc * nc]);
                soft.mass_matrix(&model.chain, &s.kin, &mut fast);
                soft.mass_matrix_reference(&model.chain, &s.kin, &mut reference);
                let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
                for (a, b) in fast.iter().zip(&reference) {
                    assert!((a - b).abs() < 1e-13 * scale, "mask {mask:b}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn inertias_without_divisions_match_the_definitions() {
        let model = bare_soft(0.0, false);
        for ax in &model.soft.as_ref().unwrap().axial {
            for lam in [0.2, 0.5, 0.9, 1.0, 1.3, 2.0, 4.7] {
                let [i, di, mu, dmu] = ax.inertias(lam, 1.0 / lam);
                let ((i0, di0), (mu0, dmu0)) = (ax.inertia(lam), ax.deformation_inertia(lam));
                for (a, b) in [(i, i0), (di, di0), (mu, mu0), (dmu, dmu0)] {
                    assert!((a - b).abs() <= 1e-14 * b.abs(), "λ = {lam}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn tissue_force_and_stops_push_back_toward_the_allowed_range() {
        let model = bare_soft(0.0, false);
        let ax = &model.soft.as_ref().unwrap().axial[0];
        assert_eq!(ax.forces(ax.rest_length_m, 0.0).tissue_force_n, 0.0);
        assert!(ax.forces(1.1 * ax.rest_length_m, 0.0).tissue_force_n > 0.0);
        assert!(ax.forces(0.5 * ax.min_length_m, 0.0).stop_force_n > 0.0);
        assert!(ax.forces(1.5 * ax.max_length_m, 0.0).stop_force_n < 0.0);
        // E·A/ℓ: 4.2 kPa on a 1.5 mm radius, 4 mm segment.
        let k = 4200.0 * std::f64::consts::PI * 0.0015f64.powi(2) / 0.004;
        assert!((ax.stiffness_n_per_m - k).abs() < 1e-12 * k);
    }
}

/// The soft-tongue numbers of a strike (the species presets' calibration targets).
#[derive(Debug, Clone, PartialEq)]
pub struct StrikeMetrics {
    /// Rest length of the tongue (segments 1..): tissue rest lengths, rigid segments' lengths.
    pub rest_length_m: f64,
    /// Time the tongue tip first passes over the symphysis (its coordinate along the jaw beyond
    /// the jaw's length); NaN if it never does.
    pub passes_symphysis_s: f64,
    /// Shortest tongue before that time, as a fraction of the rest length, and when.
    pub min_length_before_symphysis: f64,
    pub min_length_s: f64,
    /// Longest tongue over the strike, as a fraction of the rest length, and when.
    pub peak_length: f64,
    pub peak_length_s: f64,
    /// Largest distance of the tongue tip from the jaw tip (the symphysis).
    pub reach_m: f64,
    /// Protraction distance: how far the tip gets in front of the resting jaw tip, along the
    /// head's x axis (the capture cycle's reach, docs/model.md §7.4).
    pub protraction_m: f64,
    /// Peak tongue-tip acceleration in the head frame (second differences at the 0.1 ms step), in g.
    pub peak_tip_acceleration_g: f64,
    pub peak_gape_deg: f64,
    /// Time of the peak gape.
    pub peak_gape_s: f64,
    /// Deepest geometric penetration of any tongue capsule into bone over the strike (0 without
    /// a mouth), sampled at every step.
    pub max_depth_m: f64,
    /// First time after the peak gape that the mouth is shut (gape ≤ 1°) with every tongue joint
    /// behind the resting jaw tip (+0.1 mm) and above the lower jaw's lowest bone outline point
    /// (the chin): the tongue back in the mouth; NaN if never.
    pub shut_inside_s: f64,
    /// Whether the mouth is shut with the tongue inside (as for `shut_inside_s`) at the end of the run.
    pub inside_at_end: bool,
}

/// Simulate the preset's default strike for `duration_s` (RK4 at the default step, every step
/// recorded) and measure it.
pub fn strike_metrics(model: &crate::model::Model, duration_s: f64) -> Result<StrikeMetrics, crate::error::Error> {
    use crate::sim::{simulate, SimOptions};
    let mut inputs = crate::actuation::OpenLoop::default_strike(&model.params);
    let mut opts = SimOptions::new(model.params.strike.start_time_s, duration_s);
    let dt = crate::sim::Integrator::DEFAULT_DT_S;
    opts.output_rate_hz = 1.0 / dt;
    let t = simulate(model, &mut inputs, &model.initial_state(), &opts)?;
    let n = model.n_segments();
    let rest: f64 =
        model.params.segments[1..].iter().map(|s| s.axial.as_ref().map_or(s.length_m, |a| a.rest_length(s))).sum();
    let ns = model.n_soft();
    let soft_index: Vec<Option<usize>> = model.soft.as_ref().map_or(vec![None; n], |s| s.index.clone());
    let length = |i: usize| -> f64 {
        (1..n)
            .map(|k| match soft_index[k] {
                Some(j) => t.soft_length_m[i * ns + j],
                None => model.params.segments[k].length_m,
            })
            .sum()
    };
    let jaw_len = model.params.segments[0].length_m;
    let (mut passes, mut min_l, mut min_t, mut peak_l, mut peak_t) = (f64::NAN, f64::INFINITY, f64::NAN, 0.0, f64::NAN);
    let (mut reach, mut acc, mut gape, mut gape_t): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, f64::NAN);
    let (mut depth, mut protraction, mut shut) = (0.0f64, 0.0f64, Vec::with_capacity(t.len()));
    let mut scratch = model.scratch();
    // Inside the closed mouth: behind the resting jaw tip and above the lower jaw's lowest
    // outline point (the chin), in the jaw frame (= head frame at gape 0).
    let floor_m = model
        .params
        .bones
        .iter()
        .filter(|b| b.body == model.params.segments[0].name)
        .flat_map(|b| b.outline_m.iter().map(|v| v[1]))
        .fold(f64::INFINITY, f64::min);
    let floor_m = if floor_m.is_finite() { floor_m } else { f64::NEG_INFINITY };
    for i in 0..t.len() {
        if let Some(mouth) = &model.mouth {
            let q: Vec<f64> = t.row(&t.q, i).iter().chain(t.row(&t.soft_length_m, i)).copied().collect();
            let u: Vec<f64> = t.row(&t.u, i).iter().chain(t.row(&t.soft_length_rate_m_s, i)).copied().collect();
            model.coordinate_kinematics(&q, &u, &mut scratch);
            depth = depth.max(mouth.deepest_penetration_m(&scratch.kin, 1e-4));
        }
        let j = t.row(&t.joint_xy_m, i);
        shut.push(t.gape_deg[i] <= 1.0 && (2..=n).all(|p| j[2 * p] < jaw_len + 1e-4 && j[2 * p + 1] > floor_m));
        let tip = t.row(&t.tongue_tip_xy_m, i);
        let jaw_tip = t.row(&t.jaw_tip_xy_m, i);
        let th = t.row(&t.theta_rad, i)[0];
        let along = tip[0] * th.cos() + tip[1] * th.sin();
        if passes.is_nan() && along > jaw_len {
            passes = t.time_s[i];
        }
        let l = length(i);
        if passes.is_nan() && l < min_l {
            (min_l, min_t) = (l, t.time_s[i]);
        }
        if l > peak_l {
            (peak_l, peak_t) = (l, t.time_s[i]);
        }
        reach = reach.max(((tip[0] - jaw_tip[0]).powi(2) + (tip[1] - jaw_tip[1]).powi(2)).sqrt());
        protraction = protraction.max(tip[0] - jaw_len);
        if t.gape_deg[i] > gape {
            (gape, gape_t) = (t.gape_deg[i], t.time_s[i]);
        }
        if i > 0 && i + 1 < t.len() {
            let (a, b) = (t.row(&t.tongue_tip_xy_m, i - 1), t.row(&t.tongue_tip_xy_m, i + 1));
            let ax = (b[0] - 2.0 * tip[0] + a[0]) / (dt * dt);
            let ay = (b[1] - 2.0 * tip[1] + a[1]) / (dt * dt);
            acc = acc.max((ax * ax + ay * ay).sqrt() / 9.81);
        }
    }
    let shut_inside = (0..t.len()).find(|&i| t.time_s[i] > gape_t && shut[i]).map_or(f64::NAN, |i| t.time_s[i]);
    let inside_at_end = shut.last().copied().unwrap_or(false);
    Ok(StrikeMetrics {
        rest_length_m: rest,
        passes_symphysis_s: passes,
        min_length_before_symphysis: min_l / rest,
        min_length_s: min_t,
        peak_length: peak_l / rest,
        peak_length_s: peak_t,
        reach_m: reach,
        protraction_m: protraction,
        peak_tip_acceleration_g: acc,
        peak_gape_deg: gape,
        peak_gape_s: gape_t,
        max_depth_m: depth,
        shut_inside_s: shut_inside,
        inside_at_end,
    })
}
