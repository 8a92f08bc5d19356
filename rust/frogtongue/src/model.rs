//! The assembled plant: chain + muscles + limits, and the state derivative.
//!
//! State layout (length 2n + m): `[q_0..q_{n−1}, u_0..u_{n−1}, a_0..a_{m−1}]` — relative joint
//! angles (rad), their rates (rad/s), muscle activations. A plant with ns soft segments
//! ([`crate::soft`]) appends their lengths and length rates: `[…, ℓ_0..ℓ_{ns−1}, v_0..v_{ns−1}]`
//! (length 2n + m + 2ns), so a rigid plant's state is exactly as before. The model is immutable;
//! every evaluation writes into a preallocated [`Scratch`].

use nalgebra::Vector2;

use crate::actuation::Inputs;
use crate::chain::{with_const_n, Chain, Kinematics};
use crate::contact::Limit;
use crate::error::{InputError, ParameterError};
use crate::hyoid::Hyoid;
use crate::linalg::{
    cholesky_solve_in_place, ldlt_factor_fixed, ldlt_factor_n, ldlt_solve_fixed, ldlt_solve_n, square_mut,
};
use crate::mouth::{ContactScratch, Mouth};
use crate::muscle::{activation_rate, Muscle, MuscleOutput};
use crate::params::PlantParams;
use crate::soft::{AxialOutput, Layout, Soft, TongueSoft};
use crate::soft_contact::SoftContactScratch;

#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub params: PlantParams,
    pub chain: Chain,
    pub muscles: Vec<Muscle>,
    pub limits: Vec<Limit>,
    /// The buccal cavity and its contacts (None: the 2001 model's open head).
    pub mouth: Option<Mouth>,
    /// The moving hyoid (None: a fixed hyoglossus origin).
    pub hyoid: Option<Hyoid>,
    /// The soft segments' axial coordinates and tissue (None: a rigid chain).
    pub soft: Option<Soft>,
}

/// Work buffers for one derivative evaluation (allocated once per model size). After
/// [`Model::forces`] they describe the evaluated state completely; [`Model::derivative`] leaves
/// `kin.theta_rad` and `kin.com_vel_m_s` as they were (the equations of motion do not use them).
#[derive(Debug, Clone)]
pub struct Scratch {
    pub kin: Kinematics,
    pub mass: Vec<f64>,
    pub gen_force: Vec<f64>,
    pub dl_dq: Vec<f64>,
    pub muscle: Vec<MuscleOutput>,
    pub limit_torque: Vec<f64>,
    pub jaw_torque_n_m: f64,
    /// Contacts of the last evaluation (empty without a mouth).
    pub contact: ContactScratch,
    /// The hyoid's offset and velocity at the loaded time (zero without a hyoid).
    pub hyoid_offset_m: Vector2<f64>,
    pub hyoid_velocity_m_s: Vector2<f64>,
    /// `∂L_M/∂ℓ` per muscle and soft segment (row-major m × ns; empty for a rigid chain).
    pub dl_dlen: Vec<f64>,
    /// The soft segments' tissue at the last evaluation (empty for a rigid chain).
    pub axial: Vec<AxialOutput>,
    /// The soft contacts' feature lists (empty for a rigid chain or one without a mouth).
    pub soft_contact: SoftContactScratch,
}

/// Which force groups act (all on for the plant; the bare chain for verification).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forces {
    pub muscles: bool,
    pub limits: bool,
    pub contacts: bool,
}

impl Forces {
    pub const ALL: Forces = Forces { muscles: true, limits: true, contacts: true };
    pub const BARE: Forces = Forces { muscles: false, limits: false, contacts: false };
}

impl Model {
    pub fn new(params: PlantParams) -> Result<Self, ParameterError> {
        params.validate()?;
        let chain = Chain::from_params(&params);
        let muscles = params.muscles.iter().map(|m| Muscle::from_params(m, &params)).collect();
        let limits = params.limits.iter().map(|l| Limit::from_params(l, &params)).collect();
        let mouth = Mouth::from_params(&params);
        let hyoid = params.hyoid.as_ref().map(|h| Hyoid::from_params(h, &params));
        let soft = Soft::from_params(&params);
        Ok(Self { params, chain, muscles, limits, mouth, hyoid, soft })
    }

    pub fn preset(name: &str) -> Result<Self, ParameterError> {
        Self::new(PlantParams::preset(name)?)
    }

    #[inline]
    pub fn n_segments(&self) -> usize {
        self.chain.n()
    }
    #[inline]
    pub fn n_muscles(&self) -> usize {
        self.muscles.len()
    }
    /// Number of soft segments (axial coordinates).
    #[inline]
    pub fn n_soft(&self) -> usize {
        self.soft.as_ref().map_or(0, Soft::len)
    }
    /// Number of generalized coordinates: n joint angles and the soft segments' lengths.
    #[inline]
    pub fn n_coordinates(&self) -> usize {
        self.n_segments() + self.n_soft()
    }
    #[inline]
    pub fn state_len(&self) -> usize {
        2 * self.n_segments() + self.n_muscles() + 2 * self.n_soft()
    }

    pub fn scratch(&self) -> Scratch {
        let n = self.n_segments();
        let m = self.n_muscles();
        let (ns, nc) = (self.n_soft(), self.n_coordinates());
        Scratch {
            kin: Kinematics::new(n),
            mass: vec![0.0; nc * nc],
            gen_force: vec![0.0; nc],
            dl_dq: vec![0.0; n * m],
            muscle: vec![MuscleOutput::default(); m],
            limit_torque: vec![0.0; n],
            jaw_torque_n_m: 0.0,
            contact: self.mouth.as_ref().map(|m| m.scratch(n)).unwrap_or_default(),
            hyoid_offset_m: Vector2::zeros(),
            hyoid_velocity_m_s: Vector2::zeros(),
            dl_dlen: vec![0.0; m * ns],
            axial: vec![AxialOutput::default(); ns],
            soft_contact: self.soft.as_ref().and_then(|s| s.contact.as_ref()).map(|c| c.scratch(n)).unwrap_or_default(),
        }
    }

    /// The preset's initial state (speeds 0 and activations `a_min` unless given).
    pub fn initial_state(&self) -> Vec<f64> {
        let n = self.n_segments();
        let mut y = Vec::with_capacity(self.state_len());
        y.extend_from_slice(&self.params.initial.q_rad);
        match &self.params.initial.u_rad_s {
            Some(u) => y.extend_from_slice(u),
            None => y.extend(std::iter::repeat_n(0.0, n)),
        }
        match &self.params.initial.activation {
            Some(a) => y.extend_from_slice(a),
            None => y.extend(self.muscles.iter().map(Muscle::a_min)),
        }
        if let Some(soft) = &self.soft {
            y.extend(soft.axial.iter().map(|a| a.reference_length_m));
            y.extend(std::iter::repeat_n(0.0, soft.len()));
        }
        y
    }

    /// Check a full state vector given from outside (length, finiteness, activation floor).
    pub fn check_state(&self, argument: &str, y: &[f64]) -> Result<(), InputError> {
        if y.len() != self.state_len() {
            return Err(InputError::new(
                argument,
                format!(
                    "expected {} values (q, u, activation{}), got {}",
                    self.state_len(),
                    if self.soft.is_some() { ", soft lengths, length rates" } else { "" },
                    y.len()
                ),
            ));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(InputError::new(argument, format!("entry {i} is {}; must be finite", y[i])));
        }
        let n2 = 2 * self.n_segments();
        for (j, m) in self.muscles.iter().enumerate() {
            if y[n2 + j] < m.a_min() {
                return Err(InputError::new(
                    argument,
                    format!("activation of {} is {} < a_min = {}", m.name, y[n2 + j], m.a_min()),
                ));
            }
        }
        let l0 = n2 + self.n_muscles();
        for (j, len) in y[l0..l0 + self.n_soft()].iter().enumerate() {
            if *len <= 0.0 {
                return Err(InputError::new(argument, format!("length of soft segment {j} is {len}; must be > 0")));
            }
        }
        Ok(())
    }

    /// Evaluate muscles (lengths, velocities, forces) for the kinematics already in `s.kin` and
    /// the excitations loaded into `s.muscle[j].excitation`, adding their generalized forces to
    /// `s.gen_force`.
    #[inline(always)]
    fn apply_muscles_n(&self, n: usize, u: &[f64], act: &[f64], s: &mut Scratch) {
        let u = &u[..n];
        let hyoid_muscle = self.hyoid.as_ref().map(|h| h.muscle);
        for (j, m) in self.muscles.iter().enumerate() {
            let g = &mut s.dl_dq[j * n..(j + 1) * n];
            let (length, velocity) = if hyoid_muscle == Some(j) {
                let mut dir = Vector2::zeros();
                let length = m.path_shifted_n(n, &s.kin, s.hyoid_offset_m, g, &mut dir);
                let velocity: f64 = g.iter().zip(u).map(|(a, b)| a * b).sum();
                (length, velocity - dir.dot(&s.hyoid_velocity_m_s))
            } else {
                let length = m.path_n(n, &s.kin, g);
                (length, g.iter().zip(u).map(|(a, b)| a * b).sum())
            };
            let mut out = m.force(act[j], length, velocity);
            out.excitation = s.muscle[j].excitation;
            for (qr, gr) in s.gen_force[..n].iter_mut().zip(g.iter()) {
                *qr -= out.force_n * gr;
            }
            s.muscle[j] = out;
        }
    }

    /// Load the inputs at time `t` (jaw torque, excitations) into `s`, where the `*_loaded`
    /// evaluations read them. RK4 evaluates two stages at each of two times, so it loads each
    /// time once (the inputs are pure functions of time, so the values are the same).
    #[inline]
    pub fn load_inputs<I: Inputs + ?Sized>(&self, t: f64, inputs: &I, s: &mut Scratch) {
        s.jaw_torque_n_m = inputs.jaw_torque_n_m(t);
        for (j, out) in s.muscle.iter_mut().enumerate() {
            out.excitation = inputs.excitation(t, j);
        }
        if let Some(h) = &self.hyoid {
            (s.hyoid_offset_m, s.hyoid_velocity_m_s) = h.offset(t);
        }
    }

    /// Everything but the mass-matrix solve: kinematics, forces, and `s.gen_force = Q − h`.
    pub fn forces<I: Inputs + ?Sized>(&self, t: f64, y: &[f64], inputs: &I, s: &mut Scratch, which: Forces) {
        self.load_inputs(t, inputs, s);
        if let Some(soft) = &self.soft {
            let n = self.n_segments();
            let (l0, ns) = (2 * n + self.n_muscles(), soft.len());
            soft.kinematics(&self.chain, &y[..n], &y[n..2 * n], &y[l0..l0 + ns], &y[l0 + ns..l0 + 2 * ns], &mut s.kin);
            return self.soft_forces_after_kinematics(soft, y, s, which);
        }
        with_const_n!(self.n_segments(), |n| {
            self.chain.kinematics_n::<true>(n, &y[..n], &y[n..2 * n], &mut s.kin);
            self.forces_after_kinematics_n::<true>(n, y, s, which)
        })
    }

    /// [`Model::forces`] for loaded inputs and the kinematics of `y` already in `s.kin`.
    /// `RECORD`: also record the contacts in `s.contact` (the observables' path; the equations of
    /// motion need only the generalized forces).
    #[inline(always)]
    fn forces_after_kinematics_n<const RECORD: bool>(&self, n: usize, y: &[f64], s: &mut Scratch, which: Forces) {
        let (q, rest) = y.split_at(n);
        let (u, act) = rest.split_at(n);
        // Fill exactly n entries (a constant here: stores, not a memset call).
        s.gen_force[..n].fill(0.0);
        s.gen_force[0] += s.jaw_torque_n_m;
        s.limit_torque[..n].fill(0.0);
        if which.limits {
            for l in &self.limits {
                let tau = l.torque_n_m(q[l.joint], u[l.joint]);
                s.limit_torque[l.joint] += tau;
                s.gen_force[l.joint] += tau;
            }
        }
        if which.muscles {
            self.apply_muscles_n(n, u, act, s);
        }
        if which.contacts {
            if let Some(mouth) = &self.mouth {
                mouth.apply_to::<RECORD>(&s.kin, u, &mut s.contact, &mut s.gen_force[..n]);
            }
        }
        self.chain.add_bias_and_gravity_n(n, &mut s.kin, &mut s.gen_force);
    }

    /// dy/dt. A mass matrix that is not positive definite (only possible for a broken state)
    /// yields NaN accelerations, which the integrator reports as divergence.
    pub fn derivative<I: Inputs + ?Sized>(&self, t: f64, y: &[f64], inputs: &I, s: &mut Scratch, dy: &mut [f64]) {
        self.load_inputs(t, inputs, s);
        self.derivative_loaded(y, s, dy);
    }

    /// [`Model::derivative`] for the inputs loaded into `s` by [`Model::load_inputs`] (or left
    /// there by the last evaluation).
    pub fn derivative_loaded(&self, y: &[f64], s: &mut Scratch, dy: &mut [f64]) {
        if let Some(soft) = &self.soft {
            return self.soft_derivative(soft, y, s, dy);
        }
        with_const_n!(self.n_segments(), |n| self.derivative_n(n, y, s, dy))
    }

    #[inline(always)]
    fn derivative_n(&self, n: usize, y: &[f64], s: &mut Scratch, dy: &mut [f64]) {
        // Only what the equations of motion use (no absolute angles or COM velocities).
        self.chain.kinematics_n::<false>(n, &y[..n], &y[n..2 * n], &mut s.kin);
        // The mass matrix and its factorization (a serial chain of divisions) depend on the
        // kinematics only: computed first, they overlap with the force evaluation below in the
        // out-of-order core instead of waiting for it.
        self.chain.mass_matrix_n(n, &s.kin, &mut s.mass);
        let ok = ldlt_factor_n(&mut s.mass, n);
        self.forces_after_kinematics_n::<false>(n, y, s, Forces::ALL);
        dy[..n].copy_from_slice(&y[n..2 * n]);
        if ok {
            ldlt_solve_n(&s.mass, &mut s.gen_force, n);
            dy[n..2 * n].copy_from_slice(&s.gen_force[..n]);
        } else {
            dy[n..2 * n].iter_mut().for_each(|v| *v = f64::NAN);
        }
        for (j, m) in self.muscles.iter().enumerate() {
            dy[2 * n + j] = activation_rate(&m.activation, s.muscle[j].excitation, y[2 * n + j]);
        }
    }

    /// The forces of a plant with soft segments, for the soft kinematics already in `s.kin`.
    fn soft_forces_after_kinematics(&self, soft: &Soft, y: &[f64], s: &mut Scratch, which: Forces) {
        with_const_n!(self.n_segments(), |n| self.soft_forces_after_kinematics_n::<true, _>(
            n,
            soft.len(),
            &soft.index[..n],
            soft,
            y,
            s,
            which
        ))
    }

    /// [`Model::soft_forces_after_kinematics`] for `n` segments, `ns` of them soft as `layout`
    /// says; `RECORD` as for the rigid chain's [`Model::forces_after_kinematics_n`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn soft_forces_after_kinematics_n<const RECORD: bool, L: Layout>(
        &self,
        n: usize,
        ns: usize,
        layout: L,
        soft: &Soft,
        y: &[f64],
        s: &mut Scratch,
        which: Forces,
    ) {
        let m = self.n_muscles();
        let (q, u, act) = (&y[..n], &y[n..2 * n], &y[2 * n..2 * n + m]);
        let (len, rate) = (&y[2 * n + m..2 * n + m + ns], &y[2 * n + m + ns..2 * n + m + 2 * ns]);
        let nc = n + ns;
        s.gen_force[..nc].fill(0.0);
        s.gen_force[0] += s.jaw_torque_n_m;
        s.limit_torque[..n].fill(0.0);
        if which.limits {
            for l in &self.limits {
                let tau = l.torque_n_m(q[l.joint], u[l.joint]);
                s.limit_torque[l.joint] += tau;
                s.gen_force[l.joint] += tau;
            }
        }
        for (j, ax) in soft.axial[..ns].iter().enumerate() {
            let out = ax.forces(len[j], rate[j]);
            s.axial[j] = out;
            s.gen_force[n + j] -= out.tissue_force_n;
            if which.limits {
                s.gen_force[n + j] += out.stop_force_n;
            }
        }
        if which.muscles {
            let hyoid_muscle = self.hyoid.as_ref().map(|h| h.muscle);
            for (j, mus) in self.muscles.iter().enumerate() {
                let g = &mut s.dl_dq[j * n..(j + 1) * n];
                let gl = &mut s.dl_dlen[j * ns..(j + 1) * ns];
                let shift = if hyoid_muscle == Some(j) { s.hyoid_offset_m } else { Vector2::zeros() };
                let mut dir = Vector2::zeros();
                let length = mus.path_soft_n(n, &s.kin, soft, layout, shift, g, gl, &mut dir);
                let mut velocity: f64 = g.iter().zip(u).map(|(a, b)| a * b).sum::<f64>()
                    + gl.iter().zip(rate).map(|(a, b)| a * b).sum::<f64>();
                if hyoid_muscle == Some(j) {
                    velocity -= dir.dot(&s.hyoid_velocity_m_s);
                }
                let mut out = mus.force(act[j], length, velocity);
                out.excitation = s.muscle[j].excitation;
                for (qr, gr) in s.gen_force[..n].iter_mut().zip(g.iter()) {
                    *qr -= out.force_n * gr;
                }
                for (qr, gr) in s.gen_force[n..nc].iter_mut().zip(gl.iter()) {
                    *qr -= out.force_n * gr;
                }
                s.muscle[j] = out;
            }
        }
        if which.contacts {
            if let Some(contact) = &soft.contact {
                contact.apply::<RECORD>(&s.kin, u, soft, &mut s.soft_contact, &mut s.contact, &mut s.gen_force[..nc]);
            }
        }
        soft.add_bias_and_gravity_n(&self.chain, n, ns, layout, &mut s.kin, &mut s.gen_force[..nc]);
    }

    /// dy/dt of a plant with soft segments (the loaded inputs).
    ///
    /// Where every segment but the jaw is soft (every soft preset: the [`TongueSoft`] layout),
    /// specialized on the chain size with the layout and every size a compile-time constant
    /// ([`Model::soft_derivative_fixed`]); other layouts take the chain size as a constant and
    /// look the layout up at run time.
    fn soft_derivative(&self, soft: &Soft, y: &[f64], s: &mut Scratch, dy: &mut [f64]) {
        let n = self.n_segments();
        if soft.is_tongue_soft() {
            match n {
                2 => return self.soft_derivative_fixed::<2, 1, 3>(soft, y, s, dy),
                3 => return self.soft_derivative_fixed::<3, 2, 5>(soft, y, s, dy),
                4 => return self.soft_derivative_fixed::<4, 3, 7>(soft, y, s, dy),
                5 => return self.soft_derivative_fixed::<5, 4, 9>(soft, y, s, dy),
                6 => return self.soft_derivative_fixed::<6, 5, 11>(soft, y, s, dy),
                _ => {}
            }
        }
        let ns = soft.len();
        with_const_n!(n, |n| self.soft_derivative_n(n, ns, soft, y, s, dy))
    }

    /// [`Model::soft_derivative`] for the [`TongueSoft`] layout of `N` segments, `NS` = N − 1 of
    /// them soft, `NC` = N + NS coordinates: the same steps as [`Model::soft_derivative_n`] with
    /// every size and the layout known, the mass matrix (`s.mass`) as a fixed-size array,
    /// factored and solved by straight-line code ([`ldlt_factor_fixed`]).
    #[inline(always)]
    fn soft_derivative_fixed<const N: usize, const NS: usize, const NC: usize>(
        &self,
        soft: &Soft,
        y: &[f64],
        s: &mut Scratch,
        dy: &mut [f64],
    ) {
        const { assert!(NS + 1 == N && NC == N + NS) };
        let m = self.n_muscles();
        let l0 = 2 * N + m;
        let (len, rate) = (&y[l0..l0 + NS], &y[l0 + NS..l0 + 2 * NS]);
        soft.kinematics_n::<false, _>(&self.chain, N, TongueSoft, &y[..N], &y[N..2 * N], len, rate, &mut s.kin);
        // The lower triangle only (what the factorization reads).
        soft.mass_matrix_n::<false, _>(&self.chain, N, NS, TongueSoft, &s.kin, &mut s.mass);
        let ok = ldlt_factor_fixed(square_mut::<NC>(&mut s.mass));
        self.soft_forces_after_kinematics_n::<false, _>(N, NS, TongueSoft, soft, y, s, Forces::ALL);
        dy[..N].copy_from_slice(&y[N..2 * N]);
        dy[l0..l0 + NS].copy_from_slice(rate);
        let acc: &mut [f64; NC] = (&mut s.gen_force[..NC]).try_into().expect("NC generalized forces");
        if ok {
            ldlt_solve_fixed(square_mut::<NC>(&mut s.mass), acc);
            dy[N..2 * N].copy_from_slice(&acc[..N]);
            dy[l0 + NS..l0 + 2 * NS].copy_from_slice(&acc[N..]);
        } else {
            dy[N..2 * N].iter_mut().for_each(|v| *v = f64::NAN);
            dy[l0 + NS..l0 + 2 * NS].iter_mut().for_each(|v| *v = f64::NAN);
        }
        for (j, mus) in self.muscles.iter().enumerate() {
            dy[2 * N + j] = activation_rate(&mus.activation, s.muscle[j].excitation, y[2 * N + j]);
        }
    }

    /// [`Model::soft_derivative`] for `n` segments, `ns` of them soft, any layout.
    #[inline(always)]
    fn soft_derivative_n(&self, n: usize, ns: usize, soft: &Soft, y: &[f64], s: &mut Scratch, dy: &mut [f64]) {
        let m = self.n_muscles();
        let (l0, nc) = (2 * n + m, n + ns);
        let (len, rate) = (&y[l0..l0 + ns], &y[l0 + ns..l0 + 2 * ns]);
        let layout = &soft.index[..n];
        soft.kinematics_n::<false, _>(&self.chain, n, layout, &y[..n], &y[n..2 * n], len, rate, &mut s.kin);
        // As for the rigid chain: the mass matrix and its factorization first, to overlap with
        // the force evaluation.
        soft.mass_matrix_n::<false, _>(&self.chain, n, ns, layout, &s.kin, &mut s.mass);
        let ok = ldlt_factor_n(&mut s.mass, nc);
        self.soft_forces_after_kinematics_n::<false, _>(n, ns, layout, soft, y, s, Forces::ALL);
        dy[..n].copy_from_slice(&y[n..2 * n]);
        dy[l0..l0 + ns].copy_from_slice(rate);
        if ok {
            ldlt_solve_n(&s.mass, &mut s.gen_force, nc);
            dy[n..2 * n].copy_from_slice(&s.gen_force[..n]);
            dy[l0 + ns..l0 + 2 * ns].copy_from_slice(&s.gen_force[n..nc]);
        } else {
            dy[n..2 * n].iter_mut().for_each(|v| *v = f64::NAN);
            dy[l0 + ns..l0 + 2 * ns].iter_mut().for_each(|v| *v = f64::NAN);
        }
        for (j, mus) in self.muscles.iter().enumerate() {
            dy[2 * n + j] = activation_rate(&mus.activation, s.muscle[j].excitation, y[2 * n + j]);
        }
    }

    /// Kinematics for generalized coordinates `q` and speeds `u` of length
    /// [`Model::n_coordinates`] (angles, then soft lengths), into `s.kin`.
    pub fn coordinate_kinematics(&self, q: &[f64], u: &[f64], s: &mut Scratch) {
        let n = self.n_segments();
        match &self.soft {
            Some(soft) => soft.kinematics(&self.chain, &q[..n], &u[..n], &q[n..], &u[n..], &mut s.kin),
            None => self.chain.kinematics(q, u, &mut s.kin),
        }
    }

    /// Kinetic energy of the chain for the kinematics in `s.kin` (soft deformation included).
    pub fn kinetic_energy_j(&self, s: &Scratch) -> f64 {
        match &self.soft {
            Some(soft) => soft.kinetic_energy_j(&self.chain, &s.kin),
            None => self.chain.kinetic_energy_j(&s.kin),
        }
    }

    /// Angular momentum about the jaw joint for the kinematics in `s.kin`.
    pub fn angular_momentum_about_jaw_joint(&self, s: &Scratch) -> f64 {
        match &self.soft {
            Some(soft) => soft.angular_momentum_about_jaw_joint(&self.chain, &s.kin),
            None => self.chain.angular_momentum_about_jaw_joint(&s.kin),
        }
    }

    /// Angular momentum of the tongue (segments 1..) about the moving symphysis for the
    /// kinematics in `s.kin` (a soft segment's inertia at its current stretch).
    pub fn angular_momentum_tongue_about_symphysis(&self, s: &Scratch) -> f64 {
        match &self.soft {
            Some(soft) => soft.angular_momentum_tongue_about_symphysis(&self.chain, &s.kin),
            None => self.chain.angular_momentum_tongue_about_symphysis(&s.kin),
        }
    }

    /// u̇ of the bare chain (no muscles, no limits, no tissue) under gravity as configured and
    /// the generalized forces `tau` (τ_i acts on segment i, its reaction on segment i−1; for a
    /// soft segment's length, a force pair along the segment between its two joints). `q`, `u`
    /// and `tau` have [`Model::n_coordinates`] entries: joint angles, then soft lengths.
    pub fn rigid_body_accelerations(&self, q: &[f64], u: &[f64], tau: &[f64], s: &mut Scratch) -> Vec<f64> {
        if let Some(soft) = &self.soft {
            let nc = self.n_coordinates();
            self.coordinate_kinematics(q, u, s);
            let mut rhs = tau.to_vec();
            soft.add_bias_and_gravity(&self.chain, &mut s.kin, &mut rhs);
            soft.mass_matrix(&self.chain, &s.kin, &mut s.mass);
            if !cholesky_solve_in_place(&mut s.mass, &mut rhs, nc) {
                rhs.iter_mut().for_each(|v| *v = f64::NAN);
            }
            return rhs;
        }
        let n = self.n_segments();
        self.chain.kinematics(q, u, &mut s.kin);
        let mut rhs = tau.to_vec();
        self.chain.add_bias_and_gravity(&mut s.kin, &mut rhs);
        self.chain.mass_matrix(&s.kin, &mut s.mass);
        if !cholesky_solve_in_place(&mut s.mass, &mut rhs, n) {
            rhs.iter_mut().for_each(|v| *v = f64::NAN);
        }
        rhs
    }

    /// The mass matrix at `q` (row-major).
    pub fn mass_matrix(&self, q: &[f64], s: &mut Scratch) -> Vec<f64> {
        if let Some(soft) = &self.soft {
            let nc = self.n_coordinates();
            self.coordinate_kinematics(q, &vec![0.0; nc], s);
            soft.mass_matrix(&self.chain, &s.kin, &mut s.mass);
            return s.mass.clone();
        }
        let n = self.n_segments();
        self.chain.kinematics(q, &vec![0.0; n], &mut s.kin);
        self.chain.mass_matrix(&s.kin, &mut s.mass);
        s.mass.clone()
    }

    /// Gape angle (rad) of a state: −(absolute jaw angle).
    #[inline]
    pub fn gape_rad(y: &[f64]) -> f64 {
        -y[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::{HeldInputs, OpenLoop};

    #[test]
    fn muscle_generalized_force_is_minus_f_dl_dq() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let mut s = model.scratch();
        let y = [-0.5, 1.0, 0.3, -0.2, -3.0, 20.0, 4.0, -2.0, 0.7, 0.4];
        let inputs = HeldInputs { jaw_torque_n_m: 0.0, excitation: vec![0.7, 0.4] };
        model.forces(0.0, &y, &inputs, &mut s, Forces { muscles: true, limits: false, contacts: false });
        let with = s.gen_force.clone();
        let forces: Vec<f64> = s.muscle.iter().map(|m| m.force_n).collect();
        let grads = s.dl_dq.clone();
        model.forces(0.0, &y, &inputs, &mut s, Forces::BARE);
        // Finite-difference the path lengths independently of the analytic gradient.
        let n = 4;
        for (j, mus) in model.muscles.iter().enumerate() {
            for r in 0..n {
                let h = 1e-7;
                let mut kin = crate::chain::Kinematics::new(n);
                let mut tmp = vec![0.0; n];
                let mut qp = y[..n].to_vec();
                qp[r] += h;
                model.chain.kinematics(&qp, &[0.0; 4], &mut kin);
                let lp = mus.path(&kin, &mut tmp);
                let mut qm = y[..n].to_vec();
                qm[r] -= h;
                model.chain.kinematics(&qm, &[0.0; 4], &mut kin);
                let lm = mus.path(&kin, &mut tmp);
                assert!(((lp - lm) / (2.0 * h) - grads[j * n + r]).abs() < 1e-7);
            }
        }
        for r in 0..n {
            let expected: f64 = s.gen_force[r] - (0..2).map(|j| forces[j] * grads[j * n + r]).sum::<f64>();
            assert!((with[r] - expected).abs() < 1e-15, "r={r}");
        }
        assert!(forces.iter().any(|f| *f > 0.0));
    }

    #[test]
    fn plant_at_rest_with_inactive_muscles_stays_at_rest() {
        // Zero activation: no active force; HG is slack and GG below its passive onset, and the
        // tongue rests exactly on its floor limit, so nothing moves.
        let model = Model::preset("litoria-caerulea").unwrap();
        let mut s = model.scratch();
        let mut y = model.initial_state();
        y[8] = 0.0;
        y[9] = 0.0;
        let mut dy = vec![0.0; y.len()];
        model.derivative(0.0, &y, &OpenLoop::silent(2), &mut s, &mut dy);
        assert!(dy[..8].iter().all(|v| v.abs() < 1e-12), "{dy:?}");
    }
}
