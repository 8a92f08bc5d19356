//! Instruction counting for the soft-tongue plant: one derivative or one RK4 substep of a preset
//! (default `litoria-caerulea-soft`) repeated at a state of its default strike, as
//! benches/plant.rs picks them. For callgrind (the difference of two repetition counts is the
//! cost of one call); criterion (benches/plant.rs) is the reference for time.
//!
//! `TIME_SOFT_PRESET=NAME TIME_SOFT_STATE=flight|contact TIME_SOFT_KERNEL=derivative|substep
//! TIME_SOFT_REPS=N TIME_SOFT_STRIP=mouth|hyoid cargo run --release -p frogtongue --example time_soft`
use frogtongue::integrator::Rk4;
use frogtongue::{simulate, Model, OpenLoop, SimOptions};
use std::hint::black_box;

fn main() {
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let preset = var("TIME_SOFT_PRESET", "litoria-caerulea-soft");
    let full = Model::preset(&preset).unwrap();
    let mut opts = SimOptions::new(full.params.strike.start_time_s, 0.2);
    opts.output_rate_hz = 1e4;
    let traj = simulate(&full, &mut OpenLoop::default_strike(&full.params), &full.initial_state(), &opts).unwrap();
    let argmax = |v: Vec<f64>| (0..v.len()).max_by(|&i, &j| v[i].total_cmp(&v[j])).unwrap();
    let i = if var("TIME_SOFT_STATE", "flight") == "contact" {
        let b = traj.n_bones;
        let i_peak = argmax(traj.gape_deg.clone());
        argmax(
            (0..traj.len())
                .map(|i| if i > i_peak { traj.contact_force_n[i * b..(i + 1) * b].iter().sum() } else { 0.0 })
                .collect(),
        )
    } else {
        argmax((0..traj.len()).map(|i| traj.tongue_tip_xy_m[2 * i]).collect())
    };
    let (n, m, ns) = (full.n_segments(), full.n_muscles(), full.n_soft());
    let mut y = Vec::new();
    y.extend_from_slice(&traj.q[i * n..(i + 1) * n]);
    y.extend_from_slice(&traj.u[i * n..(i + 1) * n]);
    y.extend_from_slice(&traj.activation[i * m..(i + 1) * m]);
    y.extend_from_slice(&traj.soft_length_m[i * ns..(i + 1) * ns]);
    y.extend_from_slice(&traj.soft_length_rate_m_s[i * ns..(i + 1) * ns]);
    let t = traj.time_s[i];
    let mut p = full.params.clone();
    match var("TIME_SOFT_STRIP", "").as_str() {
        "mouth" => {
            p.bones.clear();
            p.contact = None;
        }
        "hyoid" => p.hyoid = None,
        _ => {}
    }
    let model = Model::new(p).unwrap();
    let inputs = OpenLoop::default_strike(&model.params);
    let mut s = model.scratch();
    let reps: usize = var("TIME_SOFT_REPS", "100000").parse().unwrap();
    let len = model.state_len();
    let (mut dy, mut f0, mut f_end) = (vec![0.0; len], vec![0.0; len], vec![0.0; len]);
    model.derivative(t, &y, &inputs, &mut s, &mut f0);
    let mut rk = Rk4::new(len);
    let mut yy = y.clone();
    let substep = var("TIME_SOFT_KERNEL", "derivative") == "substep";
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        if substep {
            yy.copy_from_slice(&y);
            rk.step(&model, &inputs, &mut s, black_box(t), black_box(1e-4), &mut yy, &f0, &mut f_end);
            black_box((&yy, &f_end));
        } else {
            model.derivative(black_box(t), black_box(&y), &inputs, &mut s, &mut dy);
            black_box(&dy);
        }
    }
    println!("{preset} t = {t:.4} s: {:.1} ns per call", t0.elapsed().as_secs_f64() / reps as f64 * 1e9);
}
