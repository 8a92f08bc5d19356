//! Minimum-of-N timing of one state derivative of the soft plant (`litoria-caerulea-soft`) at
//! the benches' states (benches/plant.rs: `contact`, the default strike's sample of greatest
//! contact force after peak gape; `in_flight`, its sample of greatest tongue reach), beside the
//! derivative of `mallett-2001` at its own `in_flight` state. For iterating on the soft hot path
//! and counting instructions under callgrind; criterion (benches/plant.rs) is the reference.
//!
//! `cargo run --release -p frogtongue --example time_soft`
//!
//! Environment: `TIME_SOFT_STATE=flight|contact` (default contact), `TIME_SOFT_REPS` (default
//! 200000), `TIME_SOFT_ROUNDS` (default 15), `TIME_SOFT_ONLY=soft|mallett` (time one; the other
//! runs once). Instructions per call under callgrind: run twice with different `TIME_SOFT_REPS`
//! (`TIME_SOFT_ROUNDS=1`), take the difference of the totals over the difference of the reps.
//! `TIME_SOFT_DUMP=path` also writes the soft plant's 200 ms default rollout (every 0.1 ms
//! substep: time, then the state), one line per sample in full precision, for comparing builds.
use frogtongue::{simulate, Forces, Model, OpenLoop, SimOptions, Trajectory};
use std::hint::black_box;
use std::io::Write;
use std::time::Instant;

fn min_of(rounds: usize, reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(t0.elapsed().as_secs_f64() / reps as f64);
    }
    best
}

fn strike(model: &Model) -> Trajectory {
    let mut opts = SimOptions::new(model.params.strike.start_time_s, 0.2);
    opts.output_rate_hz = 1e4;
    simulate(model, &mut OpenLoop::default_strike(&model.params), &model.initial_state(), &opts).unwrap()
}

/// The state (time, y) of sample `i` of a trajectory.
fn state(model: &Model, traj: &Trajectory, i: usize) -> (f64, Vec<f64>) {
    let (n, m, ns) = (model.n_segments(), model.n_muscles(), model.n_soft());
    let mut y = Vec::with_capacity(model.state_len());
    y.extend_from_slice(&traj.q[i * n..(i + 1) * n]);
    y.extend_from_slice(&traj.u[i * n..(i + 1) * n]);
    y.extend_from_slice(&traj.activation[i * m..(i + 1) * m]);
    y.extend_from_slice(&traj.soft_length_m[i * ns..(i + 1) * ns]);
    y.extend_from_slice(&traj.soft_length_rate_m_s[i * ns..(i + 1) * ns]);
    (traj.time_s[i], y)
}

fn argmax(values: impl Iterator<Item = f64>) -> usize {
    values.enumerate().fold((0, f64::NEG_INFINITY), |(bi, bv), (i, v)| if v > bv { (i, v) } else { (bi, bv) }).0
}

fn in_flight(traj: &Trajectory) -> usize {
    argmax(traj.tongue_tip_xy_m.chunks(2).map(|p| p[0]))
}

fn in_contact(traj: &Trajectory) -> usize {
    let b = traj.n_bones;
    let i_peak = argmax(traj.gape_deg.iter().copied());
    argmax(traj.contact_force_n.chunks(b).enumerate().map(|(i, f)| if i > i_peak { f.iter().sum() } else { 0.0 }))
}

fn main() {
    let soft = Model::preset("litoria-caerulea-soft").unwrap();
    let mallett = Model::preset("mallett-2001").unwrap();
    let env = |k: &str, d: usize| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let reps = env("TIME_SOFT_REPS", 200_000);
    let rounds = env("TIME_SOFT_ROUNDS", 15);
    let only = std::env::var("TIME_SOFT_ONLY").unwrap_or_default();
    let reps_of = |k: &str| if only.is_empty() || only == k { reps } else { 1 };
    let flight = std::env::var("TIME_SOFT_STATE").as_deref() == Ok("flight");

    let traj = strike(&soft);
    if let Ok(path) = std::env::var("TIME_SOFT_DUMP") {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        for i in 0..traj.len() {
            let (t, y) = state(&soft, &traj, i);
            let line: Vec<String> = std::iter::once(t).chain(y).map(|v| format!("{v:e}")).collect();
            writeln!(f, "{}", line.join(" ")).unwrap();
        }
        println!("wrote {} samples to {path}", traj.len());
    }
    let i = if flight { in_flight(&traj) } else { in_contact(&traj) };
    let (t, y) = state(&soft, &traj, i);
    let inputs = OpenLoop::default_strike(&soft.params);
    let mut s = soft.scratch();
    soft.forces(t, &y, &inputs, &mut s, Forces::ALL);
    println!(
        "soft {} state t = {:.4} s, {} contact points",
        if flight { "in_flight" } else { "contact" },
        t,
        s.contact.points.len()
    );
    let mut dy = vec![0.0; y.len()];
    let t_soft = min_of(rounds, reps_of("soft"), || {
        soft.derivative(black_box(t), black_box(&y), &inputs, &mut s, &mut dy);
        black_box(&dy);
    });

    let traj_m = strike(&mallett);
    let (t_m, y_m) = state(&mallett, &traj_m, in_flight(&traj_m));
    let inputs_m = OpenLoop::default_strike(&mallett.params);
    let mut sm = mallett.scratch();
    let mut dy_m = vec![0.0; y_m.len()];
    let t_mallett = min_of(rounds, reps_of("mallett"), || {
        mallett.derivative(black_box(t_m), black_box(&y_m), &inputs_m, &mut sm, &mut dy_m);
        black_box(&dy_m);
    });
    println!("derivative (soft)              {:7.1} ns", t_soft * 1e9);
    println!("derivative (mallett in_flight) {:7.1} ns   ratio {:.2}", t_mallett * 1e9, t_soft / t_mallett);
}
