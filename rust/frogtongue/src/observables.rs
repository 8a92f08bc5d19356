//! Observables of DESIGN §3, recorded at the output rate: a column store of named series.

use crate::actuation::Inputs;
use crate::model::{Forces, Model, Scratch};

/// The recorded run. Every series is flat, row-major with the shape given by [`Trajectory::columns`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub n_segments: usize,
    pub n_muscles: usize,
    pub time_s: Vec<f64>,
    /// Relative joint angles (rad), [N, n].
    pub q: Vec<f64>,
    /// Relative joint rates (rad/s), [N, n].
    pub u: Vec<f64>,
    /// Absolute segment angles (rad), [N, n].
    pub theta_rad: Vec<f64>,
    /// Absolute angular velocities (rad/s), [N, n].
    pub omega_rad_s: Vec<f64>,
    /// Joint positions incl. the jaw joint and the tongue tip, [N, n+1, 2].
    pub joint_xy_m: Vec<f64>,
    /// Centres of mass, [N, n, 2].
    pub com_xy_m: Vec<f64>,
    pub gape_rad: Vec<f64>,
    pub gape_deg: Vec<f64>,
    pub jaw_tip_xy_m: Vec<f64>,
    pub tongue_tip_xy_m: Vec<f64>,
    /// Per muscle, [N, m].
    pub muscle_length_m: Vec<f64>,
    pub muscle_velocity_m_s: Vec<f64>,
    pub excitation: Vec<f64>,
    pub activation: Vec<f64>,
    pub muscle_force_n: Vec<f64>,
    pub muscle_force_ce_n: Vec<f64>,
    pub muscle_force_pe_n: Vec<f64>,
    pub muscle_force_damping_n: Vec<f64>,
    /// Each muscle's generalized force on each joint coordinate, `−F_j ∂L_j/∂q_r` (N·m),
    /// [N, m, n]: entry r is the moment the muscle exerts about joint r on the segments it carries.
    pub muscle_generalized_force_n_m: Vec<f64>,
    pub jaw_torque_n_m: Vec<f64>,
    /// Torque of the joint limits on each joint, [N, n].
    pub limit_torque_n_m: Vec<f64>,
    pub kinetic_energy_j: Vec<f64>,
    /// Gravitational potential energy (zero at the jaw joint's height).
    pub potential_energy_j: Vec<f64>,
    /// Energy stored in penetrated joint limits.
    pub limit_energy_j: Vec<f64>,
    /// Angular momentum of the whole chain about the jaw joint.
    pub angular_momentum_jaw_joint_kg_m2_s: Vec<f64>,
    /// Angular momentum of the tongue about the (moving) symphysis.
    pub angular_momentum_tongue_symphysis_kg_m2_s: Vec<f64>,
    /// Number of bones of the mouth (0 for the 2001 model).
    pub n_bones: usize,
    /// Per bone, the summed normal force of its contacts with the tongue (N), [N, b].
    pub contact_force_n: Vec<f64>,
    /// Per bone, the deepest penetration of a tongue capsule into it (m), [N, b].
    pub contact_depth_m: Vec<f64>,
    /// The contacts' generalized force on each joint coordinate (N·m), [N, n].
    pub contact_generalized_force_n_m: Vec<f64>,
    /// Elastic energy stored in the contacts.
    pub contact_energy_j: Vec<f64>,
    /// The hyoid's offset of the hyoglossus origin (m), [N, 2] (zero without a hyoid).
    pub hyoid_offset_m: Vec<f64>,
    /// Number of soft segments (0 for a rigid chain: the three series below are then empty and
    /// not among the columns).
    pub n_soft: usize,
    /// Soft segment lengths (m), their rates (m/s) and tissue tension (N), [N, ns].
    pub soft_length_m: Vec<f64>,
    pub soft_length_rate_m_s: Vec<f64>,
    pub soft_tissue_force_n: Vec<f64>,
}

impl Trajectory {
    pub fn new(model: &Model, capacity: usize) -> Self {
        let (n, m) = (model.n_segments(), model.n_muscles());
        let v = |w: usize| Vec::with_capacity(capacity * w);
        Self {
            n_segments: n,
            n_muscles: m,
            time_s: v(1),
            q: v(n),
            u: v(n),
            theta_rad: v(n),
            omega_rad_s: v(n),
            joint_xy_m: v(2 * (n + 1)),
            com_xy_m: v(2 * n),
            gape_rad: v(1),
            gape_deg: v(1),
            jaw_tip_xy_m: v(2),
            tongue_tip_xy_m: v(2),
            muscle_length_m: v(m),
            muscle_velocity_m_s: v(m),
            excitation: v(m),
            activation: v(m),
            muscle_force_n: v(m),
            muscle_force_ce_n: v(m),
            muscle_force_pe_n: v(m),
            muscle_force_damping_n: v(m),
            muscle_generalized_force_n_m: v(m * n),
            jaw_torque_n_m: v(1),
            limit_torque_n_m: v(n),
            kinetic_energy_j: v(1),
            potential_energy_j: v(1),
            limit_energy_j: v(1),
            angular_momentum_jaw_joint_kg_m2_s: v(1),
            angular_momentum_tongue_symphysis_kg_m2_s: v(1),
            n_bones: model.mouth.as_ref().map_or(0, |m| m.bones.len()),
            contact_force_n: v(model.mouth.as_ref().map_or(0, |m| m.bones.len())),
            contact_depth_m: v(model.mouth.as_ref().map_or(0, |m| m.bones.len())),
            contact_generalized_force_n_m: v(n),
            contact_energy_j: v(1),
            hyoid_offset_m: v(2),
            n_soft: model.n_soft(),
            soft_length_m: v(model.n_soft()),
            soft_length_rate_m_s: v(model.n_soft()),
            soft_tissue_force_n: v(model.n_soft()),
        }
    }

    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Record the state `y` at time `t`.
    pub fn record<I: Inputs + ?Sized>(&mut self, model: &Model, t: f64, y: &[f64], inputs: &I, s: &mut Scratch) {
        let n = model.n_segments();
        model.forces(t, y, inputs, s, Forces::ALL);
        let k = &s.kin;
        self.time_s.push(t);
        self.q.extend_from_slice(&y[..n]);
        self.u.extend_from_slice(&y[n..2 * n]);
        self.theta_rad.extend_from_slice(&k.theta_rad);
        self.omega_rad_s.extend_from_slice(&k.omega_rad_s);
        for p in &k.joint_m {
            self.joint_xy_m.extend_from_slice(&[p.x, p.y]);
        }
        for p in &k.com_m {
            self.com_xy_m.extend_from_slice(&[p.x, p.y]);
        }
        let gape = Model::gape_rad(y);
        self.gape_rad.push(gape);
        self.gape_deg.push(gape.to_degrees());
        let jaw_tip = k.joint_m[1.min(n)];
        self.jaw_tip_xy_m.extend_from_slice(&[jaw_tip.x, jaw_tip.y]);
        let tip = k.joint_m[n];
        self.tongue_tip_xy_m.extend_from_slice(&[tip.x, tip.y]);
        for mo in &s.muscle {
            self.muscle_length_m.push(mo.length_m);
            self.muscle_velocity_m_s.push(mo.velocity_m_s);
            self.excitation.push(mo.excitation);
            self.activation.push(mo.activation);
            self.muscle_force_n.push(mo.force_n);
            self.muscle_force_ce_n.push(mo.force_ce_n);
            self.muscle_force_pe_n.push(mo.force_pe_n);
            self.muscle_force_damping_n.push(mo.force_damping_n);
        }
        for (j, mo) in s.muscle.iter().enumerate() {
            self.muscle_generalized_force_n_m.extend(s.dl_dq[j * n..(j + 1) * n].iter().map(|g| -mo.force_n * g));
        }
        self.jaw_torque_n_m.push(s.jaw_torque_n_m);
        self.limit_torque_n_m.extend_from_slice(&s.limit_torque);
        self.kinetic_energy_j.push(model.kinetic_energy_j(s));
        self.potential_energy_j.push(model.chain.potential_energy_j(k));
        self.limit_energy_j.push(model.limits.iter().map(|l| l.elastic_energy_j(y[l.joint])).sum());
        self.angular_momentum_jaw_joint_kg_m2_s.push(model.angular_momentum_about_jaw_joint(s));
        self.angular_momentum_tongue_symphysis_kg_m2_s.push(model.angular_momentum_tongue_about_symphysis(s));
        match &model.mouth {
            Some(mouth) => {
                self.contact_force_n.extend_from_slice(&s.contact.bone_force_n);
                self.contact_depth_m.extend_from_slice(&s.contact.bone_depth_m);
                self.contact_generalized_force_n_m.extend_from_slice(&s.contact.generalized_force_n_m[..n]);
                self.contact_energy_j.push(mouth.elastic_energy_j(&s.contact));
            }
            None => {
                self.contact_generalized_force_n_m.extend(std::iter::repeat_n(0.0, n));
                self.contact_energy_j.push(0.0);
            }
        }
        self.hyoid_offset_m.extend_from_slice(&[s.hyoid_offset_m.x, s.hyoid_offset_m.y]);
        for a in &s.axial {
            self.soft_length_m.push(a.length_m);
            self.soft_length_rate_m_s.push(a.rate_m_s);
            self.soft_tissue_force_n.push(a.tissue_force_n);
        }
    }

    /// Every series with its name and per-sample shape (empty for scalars).
    pub fn columns(&self) -> Vec<(&'static str, Vec<usize>, &[f64])> {
        let (n, m) = (self.n_segments, self.n_muscles);
        let mut cols: Vec<(&'static str, Vec<usize>, &[f64])> = vec![
            ("time_s", vec![], &self.time_s),
            ("q", vec![n], &self.q),
            ("u", vec![n], &self.u),
            ("theta_rad", vec![n], &self.theta_rad),
            ("omega_rad_s", vec![n], &self.omega_rad_s),
            ("joint_xy_m", vec![n + 1, 2], &self.joint_xy_m),
            ("com_xy_m", vec![n, 2], &self.com_xy_m),
            ("gape_rad", vec![], &self.gape_rad),
            ("gape_deg", vec![], &self.gape_deg),
            ("jaw_tip_xy_m", vec![2], &self.jaw_tip_xy_m),
            ("tongue_tip_xy_m", vec![2], &self.tongue_tip_xy_m),
            ("muscle_length_m", vec![m], &self.muscle_length_m),
            ("muscle_velocity_m_s", vec![m], &self.muscle_velocity_m_s),
            ("excitation", vec![m], &self.excitation),
            ("activation", vec![m], &self.activation),
            ("muscle_force_n", vec![m], &self.muscle_force_n),
            ("muscle_force_ce_n", vec![m], &self.muscle_force_ce_n),
            ("muscle_force_pe_n", vec![m], &self.muscle_force_pe_n),
            ("muscle_force_damping_n", vec![m], &self.muscle_force_damping_n),
            ("muscle_generalized_force_n_m", vec![m, n], &self.muscle_generalized_force_n_m),
            ("jaw_torque_n_m", vec![], &self.jaw_torque_n_m),
            ("limit_torque_n_m", vec![n], &self.limit_torque_n_m),
            ("kinetic_energy_j", vec![], &self.kinetic_energy_j),
            ("potential_energy_j", vec![], &self.potential_energy_j),
            ("limit_energy_j", vec![], &self.limit_energy_j),
            ("angular_momentum_jaw_joint_kg_m2_s", vec![], &self.angular_momentum_jaw_joint_kg_m2_s),
            ("angular_momentum_tongue_symphysis_kg_m2_s", vec![], &self.angular_momentum_tongue_symphysis_kg_m2_s),
            ("contact_force_n", vec![self.n_bones], &self.contact_force_n),
            ("contact_depth_m", vec![self.n_bones], &self.contact_depth_m),
            ("contact_generalized_force_n_m", vec![n], &self.contact_generalized_force_n_m),
            ("contact_energy_j", vec![], &self.contact_energy_j),
            ("hyoid_offset_m", vec![2], &self.hyoid_offset_m),
        ];
        if self.n_soft > 0 {
            let ns = self.n_soft;
            cols.push(("soft_length_m", vec![ns], &self.soft_length_m));
            cols.push(("soft_length_rate_m_s", vec![ns], &self.soft_length_rate_m_s));
            cols.push(("soft_tissue_force_n", vec![ns], &self.soft_tissue_force_n));
        }
        cols
    }

    /// Row `i` of a [N, w] series.
    pub fn row<'a>(&self, series: &'a [f64], i: usize) -> &'a [f64] {
        let w = series.len() / self.len().max(1);
        &series[i * w..(i + 1) * w]
    }
}
