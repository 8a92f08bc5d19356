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

use crate::chain::{cross, perp, Chain, Kinematics};
use crate::params::{PlantParams, Shape};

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
            axial.push(Axial {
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
        (!axial.is_empty()).then_some(Self { axial, index })
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.axial.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.axial.is_empty()
    }

    /// Kinematics of the mixed chain: angles `q`, rates `u` (n each), soft lengths `len` and
    /// their rates `rate` (one per soft segment). Fills every field of `k`, the soft ones
    /// included.
    pub fn kinematics(&self, chain: &Chain, q: &[f64], u: &[f64], len: &[f64], rate: &[f64], k: &mut Kinematics) {
        let n = chain.n();
        let (mut theta, mut omega) = (0.0, 0.0);
        let (mut c, mut s) = (1.0, 0.0);
        k.soft = true;
        k.joint_m[0] = Vector2::zeros();
        k.axial_vel_m_s[0] = Vector2::zeros();
        let mut moment = Vector2::zeros();
        for i in 0..n {
            theta += q[i];
            omega += u[i];
            k.theta_rad[i] = theta;
            k.omega_rad_s[i] = omega;
            let (sq, cq) = crate::trig::sin_cos(q[i]);
            (c, s) = (c * cq - s * sq, s * cq + c * sq);
            k.cos[i] = c;
            k.sin[i] = s;
            let seg = &chain.segments[i];
            let e = Vector2::new(c, s);
            let (l, v, lam) = match self.index[i] {
                Some(j) => (len[j], rate[j], len[j] / self.axial[j].reference_length_m),
                None => (seg.length_m, 0.0, 1.0),
            };
            k.length_m[i] = l;
            k.length_rate_m_s[i] = v;
            k.stretch[i] = lam;
            k.thinning[i] = 1.0 / lam.sqrt();
            let lc = Vector2::new(seg.com_local_m.x * lam, seg.com_local_m.y);
            let p = k.joint_m[i];
            k.com_m[i] = p + Vector2::new(c * lc.x - s * lc.y, s * lc.x + c * lc.y);
            k.joint_m[i + 1] = p + e * l;
            // ċ_k = perp(ω_k c_k − Σ_{r≤k} u_r p_r) + Σ_{j<k} v_j e_j + f_k v_k e_k.
            moment += p * u[i];
            let own = if self.index[i].is_some() { e * (v * lc.x / l) } else { Vector2::zeros() };
            k.com_vel_m_s[i] = perp(k.com_m[i] * omega - moment) + k.axial_vel_m_s[i] + own;
            k.axial_vel_m_s[i + 1] = k.axial_vel_m_s[i] + e * v;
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
    pub fn mass_matrix(&self, chain: &Chain, k: &Kinematics, m: &mut [f64]) {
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
        let n = chain.n();
        let g = chain.gravity_m_s2;
        let mut a_prox = Vector2::zeros();
        for b in 0..n {
            let w = k.omega_rad_s[b];
            let e = Vector2::new(k.cos[b], k.sin[b]);
            let v = k.length_rate_m_s[b];
            let mut a_b = a_prox - (k.com_m[b] - k.joint_m[b]) * (w * w);
            if let Some(j) = self.index[b] {
                a_b += perp(e) * (2.0 * self.axial[j].com_fraction * v * w);
            }
            k.force_n[b] = (g - a_b) * chain.segments[b].mass_kg;
            a_prox += perp(e) * (2.0 * v * w) - (k.joint_m[b + 1] - k.joint_m[b]) * (w * w);
        }
        let mut f_sum = Vector2::zeros();
        let mut moment_sum = 0.0;
        let mut internal = 0.0;
        for r in (0..n).rev() {
            let f_r = k.force_n[r];
            if let Some(j) = self.index[r] {
                let ax = &self.axial[j];
                let e = Vector2::new(k.cos[r], k.sin[r]);
                let (w, v) = (k.omega_rad_s[r], k.length_rate_m_s[r]);
                let (_, di) = ax.inertia(k.stretch[r]);
                let (_, dmu) = ax.deformation_inertia(k.stretch[r]);
                q_gen[n + j] += e.dot(&(f_sum + f_r * ax.com_fraction)) + 0.5 * di * w * w - 0.5 * dmu * v * v;
                internal += di * v * w;
            }
            f_sum += f_r;
            moment_sum += cross(k.com_m[r], f_r);
            q_gen[r] += moment_sum - cross(k.joint_m[r], f_sum) - internal;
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

    /// `∂P/∂ℓ` of a point P of `body` (0 = ground) for the soft coordinate `j`, where P sits at
    /// `x_ref` along the body's axis at its reference length.
    #[inline]
    pub fn point_length_partial(&self, k: &Kinematics, body: usize, x_ref: f64, j: usize) -> Vector2<f64> {
        let s = self.axial[j].segment;
        if body == 0 || s + 1 > body {
            return Vector2::zeros();
        }
        let e = Vector2::new(k.cos[s], k.sin[s]);
        if s + 1 < body {
            e
        } else {
            e * (x_ref / self.axial[j].reference_length_m)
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
