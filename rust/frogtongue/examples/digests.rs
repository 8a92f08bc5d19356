//! Bit-level digests of every preset's results, to show that a speed change leaves them
//! unchanged: the default strike (0.3 s, RK4 and Dormand–Prince, 10 kHz output: q, u,
//! activations, muscle forces, contact forces, depths and generalized forces, energies) and the
//! derivative at random states (dy and the contact generalized forces, with one scratch carried
//! through all states so the contact feature lists are exercised as in a rollout). Run it on two
//! builds and compare the output line by line.
//!
//! `cargo run --release -p frogtongue --example digests`
use frogtongue::sim::Integrator;
use frogtongue::{simulate, Forces, Model, OpenLoop, SimOptions};
use rand::{RngExt, SeedableRng};

/// FNV-1a over the bit patterns.
fn digest<'a>(parts: impl IntoIterator<Item = &'a [f64]>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for x in part {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

fn main() {
    let presets = [
        "mallett-2001",
        "mallett-2001-L-1",
        "mallett-2001-L-2",
        "mallett-2001-L-3",
        "litoria-caerulea",
        "L-1",
        "L-2",
        "L-3",
        "bufo-marinus",
        "rana-pipiens",
        "litoria-caerulea-soft",
    ];
    for name in presets {
        let model = Model::preset(name).unwrap();
        for (label, integrator) in [("rk4", None), ("dopri5", Some(Integrator::dopri5(1e-8, 1e-10)))] {
            let mut opts = SimOptions::new(model.params.strike.start_time_s, 0.3);
            opts.output_rate_hz = 1e4;
            if let Some(i) = integrator {
                opts.integrator = i;
            }
            let traj =
                simulate(&model, &mut OpenLoop::default_strike(&model.params), &model.initial_state(), &opts).unwrap();
            let d = digest([
                &traj.q[..],
                &traj.u,
                &traj.activation,
                &traj.muscle_force_n,
                &traj.contact_force_n,
                &traj.contact_depth_m,
                &traj.contact_generalized_force_n_m,
                &traj.contact_energy_j,
                &traj.kinetic_energy_j,
                &traj.limit_torque_n_m,
            ]);
            println!("{name:24} {label:7} {} samples  {d:016x}", traj.len());
        }
        // Random states around the default strike's, one scratch carried through all of them.
        let n = model.n_segments();
        let len = model.state_len();
        let inputs = OpenLoop::default_strike(&model.params);
        let mut s = model.scratch();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let y0 = model.initial_state();
        let mut y = y0.clone();
        let mut dy = vec![0.0; len];
        let mut all = Vec::new();
        for i in 0..20_000 {
            let step = [1e-5, 1e-4, 1e-3, 1e-2, 0.1][i % 5];
            for (j, v) in y[..2 * n].iter_mut().enumerate() {
                *v += step * rng.random_range(-1.0..1.0) * if j < n { 1.0 } else { 100.0 };
            }
            y[0] = y[0].clamp(-1.2, 0.05);
            if i % 1000 == 999 {
                y.copy_from_slice(&y0);
            }
            let t = model.params.strike.start_time_s + 0.3 * rng.random_range(0.0..1.0);
            model.derivative(t, &y, &inputs, &mut s, &mut dy);
            all.extend_from_slice(&dy);
            model.forces(t, &y, &inputs, &mut s, Forces::ALL);
            all.extend_from_slice(&s.gen_force[..n]);
            all.extend_from_slice(&s.contact.generalized_force_n_m);
            all.extend_from_slice(&s.contact.bone_force_n);
            all.extend_from_slice(&s.contact.bone_depth_m);
        }
        println!("{name:24} random  {:>7} values   {:016x}", all.len(), digest([&all[..]]));
    }
}
