//! Minimum-of-N timing of the mouth's contact evaluation at the benches' contact state (the
//! default strike's sample of greatest contact force after peak gape), beside the whole
//! derivative of the mouth plant and of `mallett-2001` at the same state. For iterating on the
//! contact hot path; criterion (benches/plant.rs) is the reference.
//!
//! `cargo run --release -p frogtongue --example time_contacts`
use frogtongue::chain::Kinematics;
use frogtongue::integrator::Rk4;
use frogtongue::{simulate, Forces, Model, OpenLoop, SimOptions};
use std::hint::black_box;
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

fn main() {
    let mouth_model = Model::preset("litoria-caerulea").unwrap();
    let mut mallett = Model::preset("mallett-2001").unwrap();
    // TIME_CONTACTS_STRIP=hyoid|mouth: the "mallett" kernels time the mouth plant without its
    // hyoid or without its bones instead (what each costs).
    if let Ok(strip) = std::env::var("TIME_CONTACTS_STRIP") {
        let mut p = mouth_model.params.clone();
        if strip == "hyoid" {
            p.hyoid = None;
        } else {
            p.bones.clear();
            p.contact = None;
        }
        mallett = Model::new(p).unwrap();
    }
    let mut opts = SimOptions::new(mouth_model.params.strike.start_time_s, 0.2);
    opts.output_rate_hz = 1e4;
    let traj =
        simulate(&mouth_model, &mut OpenLoop::default_strike(&mouth_model.params), &mouth_model.initial_state(), &opts)
            .unwrap();
    let b = traj.n_bones;
    let i_peak = (0..traj.len()).max_by(|&i, &j| traj.gape_deg[i].total_cmp(&traj.gape_deg[j])).unwrap();
    let force = |i: usize| traj.contact_force_n[i * b..(i + 1) * b].iter().sum::<f64>();
    // TIME_CONTACTS_STATE=flight: the sample of greatest tongue reach instead (no contact).
    let i = if std::env::var("TIME_CONTACTS_STATE").as_deref() == Ok("flight") {
        let x = |i: usize| traj.tongue_tip_xy_m[2 * i];
        (0..traj.len()).max_by(|&i, &j| x(i).total_cmp(&x(j))).unwrap()
    } else {
        (i_peak + 1..traj.len()).max_by(|&i, &j| force(i).total_cmp(&force(j))).unwrap()
    };
    let n = 4;
    let mut y = Vec::new();
    y.extend_from_slice(&traj.q[i * n..(i + 1) * n]);
    y.extend_from_slice(&traj.u[i * n..(i + 1) * n]);
    y.extend_from_slice(&traj.activation[i * 2..(i + 1) * 2]);
    let t = traj.time_s[i];
    let mut s = mouth_model.scratch();
    let inputs = OpenLoop::default_strike(&mouth_model.params);
    mouth_model.forces(t, &y, &inputs, &mut s, Forces::ALL);
    println!("contact state t = {:.4} s, {} contact points:", t, s.contact.points.len());
    for p in &s.contact.points {
        println!(
            "  bone {} segment {} depth {:.4} mm normal force {:.4} N friction {:.4} N",
            p.bone,
            p.segment,
            p.depth_m * 1e3,
            p.normal_force_n,
            p.friction_force_n
        );
    }
    let mouth = mouth_model.mouth.as_ref().unwrap();
    let mut k = Kinematics::new(n);
    mouth_model.chain.kinematics(&y[..n], &y[n..2 * n], &mut k);
    let mut cs = mouth.scratch(n);
    let mut g = [0.0; 4];
    // TIME_CONTACTS_REPS (default 200000) and TIME_CONTACTS_ROUNDS (default 15): e.g. few
    // repetitions to count instructions under callgrind.
    let env = |k: &str, d: usize| std::env::var(k).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let reps = env("TIME_CONTACTS_REPS", 200_000);
    let rounds = env("TIME_CONTACTS_ROUNDS", 15);
    // TIME_CONTACTS_ONLY=apply|forces|mouth|mallett|substep_mouth|substep_mallett|rollout_mouth|rollout_mallett times one kernel (the others run once).
    let only = std::env::var("TIME_CONTACTS_ONLY").unwrap_or_default();
    let reps_of = |k: &str| if only.is_empty() || only == k { reps } else { 1 };
    let t_apply = min_of(rounds, reps_of("apply"), || {
        mouth.apply(black_box(&k), black_box(&y[n..2 * n]), &mut cs, &mut g);
        black_box(&g);
    });
    let t_forces = min_of(rounds, reps_of("forces"), || {
        mouth.add_generalized_forces(black_box(&k), black_box(&y[n..2 * n]), &mut cs, &mut g);
        black_box(&g);
    });
    let mut dy = vec![0.0; y.len()];
    let t_mouth = min_of(rounds, reps_of("mouth"), || {
        mouth_model.derivative(black_box(t), black_box(&y), &inputs, &mut s, &mut dy);
        black_box(&dy);
    });
    let mut sm = mallett.scratch();
    let inputs_m = OpenLoop::default_strike(&mallett.params);
    let t_mallett = min_of(rounds, reps_of("mallett"), || {
        mallett.derivative(black_box(t), black_box(&y), &inputs_m, &mut sm, &mut dy);
        black_box(&dy);
    });
    // One RK4 substep of 0.1 ms from the state (as benches/plant.rs `rk4_substep` times it).
    let substep = |model: &Model, s: &mut frogtongue::model::Scratch, which: &str| {
        let inputs = OpenLoop::default_strike(&model.params);
        let len = model.state_len();
        let mut rk = Rk4::new(len);
        let mut f0 = vec![0.0; len];
        model.derivative(t, &y, &inputs, s, &mut f0);
        let (mut y1, mut f_end) = (y.clone(), vec![0.0; len]);
        min_of(rounds, reps_of(which), || {
            y1.copy_from_slice(&y);
            rk.step(model, &inputs, s, black_box(t), black_box(1e-4), &mut y1, &f0, &mut f_end);
            black_box((&y1, &f_end));
        })
    };
    let t_sub_mouth = substep(&mouth_model, &mut s, "substep_mouth");
    let t_sub_mallett = substep(&mallett, &mut sm, "substep_mallett");
    // The 200 ms default-strike rollout (as benches/plant.rs `rollout_200ms` times it).
    let rollout = |model: &Model, which: &str| {
        let y0 = model.initial_state();
        let opts = SimOptions::new(model.params.strike.start_time_s, 0.2);
        // One rollout per round unless timed alone (TIME_CONTACTS_ONLY=rollout_*: REPS rollouts).
        min_of(rounds, if only == which { reps } else { 1 }, || {
            let mut inputs = OpenLoop::default_strike(&model.params);
            black_box(simulate(model, &mut inputs, black_box(&y0), black_box(&opts)).unwrap());
        })
    };
    let t_roll_mouth = rollout(&mouth_model, "rollout_mouth");
    let t_roll_mallett = rollout(&mallett, "rollout_mallett");
    println!("listed features per bone: {:?}", mouth.listed_features(&cs));
    println!("Mouth::apply           {:7.1} ns", t_apply * 1e9);
    println!("generalized forces     {:7.1} ns", t_forces * 1e9);
    println!("derivative (mouth)     {:7.1} ns", t_mouth * 1e9);
    println!("derivative (mallett)   {:7.1} ns   ratio {:.2}", t_mallett * 1e9, t_mouth / t_mallett);
    println!("RK4 substep (mouth)    {:7.1} ns", t_sub_mouth * 1e9);
    println!("RK4 substep (mallett)  {:7.1} ns   ratio {:.2}", t_sub_mallett * 1e9, t_sub_mouth / t_sub_mallett);
    println!("rollout 200 ms (mouth)   {:7.3} ms", t_roll_mouth * 1e3);
    println!("rollout 200 ms (mallett) {:7.3} ms   ratio {:.2}", t_roll_mallett * 1e3, t_roll_mouth / t_roll_mallett);
}
