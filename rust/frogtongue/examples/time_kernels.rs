//! Quick minimum-of-N timing of the hot kernels (robust to a loaded machine: the minimum is the
//! run least disturbed). Criterion (benches/plant.rs) is the reference; this is for iterating.
//!
//! `TIME_KERNELS_SCALE=0.01` shrinks every repetition count (e.g. to count instructions under
//! callgrind); the default is 1. `TIME_KERNELS_PARTS=1` also times the derivative's parts.
use frogtongue::integrator::Rk4;
use frogtongue::{simulate, Model, OpenLoop, SimOptions};
use std::hint::black_box;
use std::time::Instant;

/// The benches' mid-strike state and time (benches/plant.rs).
const Y: [f64; 10] = [-0.5, 1.0, 0.3, -0.2, -3.0, 20.0, 4.0, -2.0, 0.2, 0.05];
const T: f64 = 0.02;

/// Minimum over `rounds` of the mean time per call of `reps` calls of `f`, in seconds.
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
    let scale: f64 = std::env::var("TIME_KERNELS_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let n = |k: usize| ((k as f64 * scale).ceil() as usize).max(1);
    let model = Model::preset("litoria-caerulea").unwrap();
    let inputs = OpenLoop::default_strike(&model.params);
    let mut s = model.scratch();

    let mut dy = [0.0; 10];
    let reps = n(200_000);
    let best = min_of(15, reps, || {
        model.derivative(black_box(T), black_box(&Y), &inputs, &mut s, &mut dy);
        black_box(&dy);
    });
    println!("derivative: {:.1} ns (min of 15 x {reps})", best * 1e9);

    if std::env::var_os("TIME_KERNELS_PARTS").is_some() {
        // The derivative's parts in isolation (each repeated on the same state).
        let (q, u) = (&Y[..4], &Y[4..8]);
        let part = |name: &str, t: f64| println!("  {name}: {:.1} ns", t * 1e9);
        let reps = n(200_000);
        let mut kin = s.kin.clone();
        part("kinematics", min_of(15, reps, || model.chain.kinematics(black_box(q), black_box(u), &mut kin)));
        let mut m = [0.0; 16];
        part("mass matrix", min_of(15, reps, || model.chain.mass_matrix(black_box(&kin), &mut m)));
        let mut qg = [0.0; 4];
        part("bias + gravity", min_of(15, reps, || model.chain.add_bias_and_gravity(black_box(&mut kin), &mut qg)));
        part(
            "LDLT solve",
            min_of(15, reps, || {
                let (mut a, mut b) = (m, [1.0, 2.0, 3.0, 4.0]);
                frogtongue::linalg::cholesky_solve_in_place(black_box(&mut a), &mut b, 4);
                black_box(b);
            }),
        );
        let mut g = [0.0; 4];
        for mu in &model.muscles {
            part(&format!("path {}", mu.name), min_of(15, reps, || _ = black_box(mu.path(black_box(&kin), &mut g))));
            let force = || mu.force(black_box(0.2), black_box(0.012), black_box(-0.01)).force_n;
            part(&format!("force {}", mu.name), min_of(15, reps, || _ = black_box(force())));
        }
        let limits =
            || model.limits.iter().map(|l| l.torque_n_m(black_box(q[l.joint]), black_box(u[l.joint]))).sum::<f64>();
        part("limits", min_of(15, reps, || _ = black_box(limits())));
        part("load inputs", min_of(15, reps, || model.load_inputs(black_box(T), &inputs, &mut s)));
        part(
            "forces (all but mass matrix and solve)",
            min_of(15, reps, || model.forces(black_box(T), black_box(&Y), &inputs, &mut s, frogtongue::Forces::ALL)),
        );
    }

    let mut rk = Rk4::new(Y.len());
    let mut f0 = [0.0; 10];
    model.derivative(T, &Y, &inputs, &mut s, &mut f0);
    let (mut y, mut f_end) = (Y, [0.0; 10]);
    let reps = n(50_000);
    let best = min_of(15, reps, || {
        y = Y;
        rk.step(&model, &inputs, &mut s, black_box(T), black_box(1e-4), &mut y, &f0, &mut f_end);
        black_box((&y, &f_end));
    });
    println!("rk4 substep: {:.1} ns (min of 15 x {reps})", best * 1e9);

    let opts = SimOptions::new(model.params.strike.start_time_s, 0.2);
    let y0 = model.initial_state();
    let rounds = n(40);
    let best = min_of(rounds, 1, || {
        let mut ol = OpenLoop::default_strike(&model.params);
        black_box(simulate(&model, &mut ol, &y0, &opts).unwrap());
    });
    println!(
        "rollout 200 ms @ 0.1 ms: {:.3} ms (min of {rounds}) = {:.0} ns per substep",
        best * 1e3,
        best / 2000.0 * 1e9
    );
}
