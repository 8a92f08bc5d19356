//! Criterion benchmarks of the plant, the 2001 model (`mallett-2001`, no mouth), the default
//! plant with the mouth (`litoria-caerulea`) and its soft-tongue variant
//! (`litoria-caerulea-soft`: three axial coordinates, docs/model.md §8) side by side: one
//! derivative, one RK4 substep, and full 200 ms rollouts.
//!
//! Run (one group per filter, every plant of a group in the same run):
//! `cargo bench -p frogtongue --bench plant -- --warm-up-time 2 --measurement-time 5 rk4_substep`
//! (results and the mouth/2001 ratios are in `docs/benchmarks.md`).
//!
//! States. Each plant is timed at states of its own default strike (RK4 at 0.1 ms, every
//! substep recorded), at the time of the state:
//! * `in_flight`: the sample of greatest tongue reach (the tongue everted, out of the mouth; for
//!   the mouth plant no contact, asserted);
//! * `contact` (mouth plant only): the sample of greatest total contact force after the peak
//!   gape, where the retracting tongue presses on bone (contacts asserted);
//! * `at_mouth_in_flight`, `at_mouth_contact` (mallett-2001 only): the 2001 model at the mouth
//!   plant's two states (same state layout), the cost of the same state without mouth and hyoid;
//! * `reference_state` (mallett-2001 only): the fixed state these benches used before the mouth
//!   existed, so older numbers stay comparable.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use frogtongue::integrator::Rk4;
use frogtongue::{simulate, Forces, Integrator, Model, OpenLoop, SimOptions};

const MALLETT: &str = "mallett-2001";
const MOUTH: &str = "litoria-caerulea";
const SOFT: &str = "litoria-caerulea-soft";
/// The benches' former mid-strike state: `[q (rad), u (rad/s), activations]`, t = 20 ms (inside
/// the opening jaw pulse of the default strike, 2 ms .. 30 ms).
const REFERENCE_STATE: [f64; 10] = [-0.5, 1.0, 0.3, -0.2, -3.0, 20.0, 4.0, -2.0, 0.2, 0.05];
const REFERENCE_TIME_S: f64 = 0.02;
const DT_S: f64 = 1e-4;
const ROLLOUT_S: f64 = 0.2;

/// A named benchmark state of a plant: (label, model, time, state).
struct Case {
    label: String,
    model: Model,
    t: f64,
    y: Vec<f64>,
}

fn model(preset: &str) -> Model {
    Model::preset(preset).expect("preset loads")
}

/// Number of contact points at `(t, y)`.
fn contacts(model: &Model, t: f64, y: &[f64]) -> usize {
    let mut s = model.scratch();
    model.forces(t, y, &OpenLoop::default_strike(&model.params), &mut s, Forces::ALL);
    s.contact.points.len()
}

/// (time, state) of the default strike's sample chosen by `pick(trajectory) -> index`.
fn strike_state(model: &Model, pick: impl Fn(&frogtongue::Trajectory) -> usize) -> (f64, Vec<f64>) {
    let mut opts = SimOptions::new(model.params.strike.start_time_s, ROLLOUT_S);
    opts.output_rate_hz = 1.0 / DT_S;
    let traj = simulate(model, &mut OpenLoop::default_strike(&model.params), &model.initial_state(), &opts)
        .expect("default strike runs");
    let (n, m, ns) = (model.n_segments(), model.n_muscles(), model.n_soft());
    let i = pick(&traj);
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

fn in_flight(model: &Model) -> (f64, Vec<f64>) {
    strike_state(model, |tr| argmax(tr.tongue_tip_xy_m.chunks(2).map(|p| p[0])))
}

fn in_contact(model: &Model) -> (f64, Vec<f64>) {
    strike_state(model, |tr| {
        let b = tr.n_bones;
        let i_peak = argmax(tr.gape_deg.iter().copied());
        let force =
            tr.contact_force_n.chunks(b).enumerate().map(|(i, f)| if i > i_peak { f.iter().sum() } else { 0.0 });
        argmax(force)
    })
}

fn cases() -> Vec<Case> {
    let mallett = model(MALLETT);
    let mouth = model(MOUTH);
    assert!(mallett.mouth.is_none() && mouth.mouth.is_some(), "mallett-2001 has no mouth, the default has one");
    assert_eq!(mallett.state_len(), REFERENCE_STATE.len(), "benchmark state does not match the preset");
    let (t_mf, y_mf) = in_flight(&mallett);
    let mallett2 = mallett.clone();
    let (t_free, y_free) = in_flight(&mouth);
    let (t_contact, y_contact) = in_contact(&mouth);
    assert_eq!(contacts(&mouth, t_free, &y_free), 0, "the in-flight state must touch no bone");
    assert!(contacts(&mouth, t_contact, &y_contact) > 0, "the contact state must touch bone");
    let soft = model(SOFT);
    let (t_soft_free, y_soft_free) = in_flight(&soft);
    let (t_soft_contact, y_soft_contact) = in_contact(&soft);
    assert_eq!(contacts(&soft, t_soft_free, &y_soft_free), 0, "the soft in-flight state must touch no bone");
    assert!(contacts(&soft, t_soft_contact, &y_soft_contact) > 0, "the soft contact state must touch bone");
    vec![
        Case {
            label: format!("{MALLETT}/reference_state"),
            model: mallett.clone(),
            t: REFERENCE_TIME_S,
            y: REFERENCE_STATE.to_vec(),
        },
        Case { label: format!("{MALLETT}/in_flight"), model: mallett, t: t_mf, y: y_mf },
        // The 2001 model at the mouth plant's states: what the same state costs without the
        // mouth and hyoid (the strikes differ, so their own states differ in cost too).
        Case { label: format!("{MALLETT}/at_mouth_in_flight"), model: mallett2.clone(), t: t_free, y: y_free.clone() },
        Case { label: format!("{MALLETT}/at_mouth_contact"), model: mallett2, t: t_contact, y: y_contact.clone() },
        Case { label: format!("{MOUTH}/in_flight"), model: mouth.clone(), t: t_free, y: y_free },
        Case { label: format!("{MOUTH}/contact"), model: mouth, t: t_contact, y: y_contact },
        Case { label: format!("{SOFT}/in_flight"), model: soft.clone(), t: t_soft_free, y: y_soft_free },
        Case { label: format!("{SOFT}/contact"), model: soft, t: t_soft_contact, y: y_soft_contact },
    ]
}

fn bench_derivative(c: &mut Criterion) {
    let mut g = c.benchmark_group("derivative");
    for case in cases() {
        let inputs = OpenLoop::default_strike(&case.model.params);
        let mut s = case.model.scratch();
        let mut dy = vec![0.0; case.y.len()];
        g.bench_function(BenchmarkId::from_parameter(&case.label), |b| {
            b.iter(|| {
                case.model.derivative(black_box(case.t), black_box(&case.y[..]), &inputs, &mut s, &mut dy);
                black_box(&dy);
            })
        });
    }
    g.finish();
}

fn bench_rk4_substep(c: &mut Criterion) {
    let mut g = c.benchmark_group("rk4_substep");
    for case in cases() {
        let model = &case.model;
        let inputs = OpenLoop::default_strike(&model.params);
        let len = model.state_len();
        let mut s = model.scratch();
        let mut rk = Rk4::new(len);
        let mut f0 = vec![0.0; len];
        model.derivative(case.t, &case.y, &inputs, &mut s, &mut f0);
        let mut y = case.y.clone();
        let mut f_end = vec![0.0; len];
        g.bench_function(BenchmarkId::from_parameter(&case.label), |b| {
            b.iter(|| {
                // Restart from the same state each time so every iteration does identical work.
                y.copy_from_slice(&case.y);
                rk.step(model, &inputs, &mut s, black_box(case.t), black_box(DT_S), &mut y, &f0, &mut f_end);
                black_box((&y, &f_end));
            })
        });
    }
    g.finish();
}

fn rollout(c: &mut Criterion, group: &str, integrator: Integrator) {
    let mut g = c.benchmark_group(group);
    for preset in [MALLETT, MOUTH, SOFT] {
        let model = model(preset);
        let y0 = model.initial_state();
        let mut opts = SimOptions::new(model.params.strike.start_time_s, ROLLOUT_S);
        opts.integrator = integrator;
        // Sanity check outside the timed loop: the rollout succeeds.
        let traj =
            simulate(&model, &mut OpenLoop::default_strike(&model.params), &y0, &opts).expect("rollout succeeds");
        assert!(!traj.is_empty());
        g.bench_function(BenchmarkId::from_parameter(preset), |b| {
            b.iter(|| {
                let mut inputs = OpenLoop::default_strike(&model.params);
                let traj = simulate(&model, &mut inputs, black_box(&y0), black_box(&opts)).unwrap();
                black_box(traj)
            })
        });
    }
    g.finish();
}

fn bench_rollout_rk4(c: &mut Criterion) {
    rollout(c, "rollout_200ms", Integrator::rk4(DT_S));
}

fn bench_rollout_dopri5(c: &mut Criterion) {
    rollout(c, "rollout_200ms_dopri5", Integrator::dopri5(1e-8, 1e-10));
}

criterion_group!(benches, bench_derivative, bench_rk4_substep, bench_rollout_rk4, bench_rollout_dopri5);
criterion_main!(benches);
