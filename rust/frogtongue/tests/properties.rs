//! Property tests of the core (proptest).
//!
//! - For random valid states and parameter sets within the documented ranges (every preset, each
//!   segment's mass and inertia and each muscle's strength scaled by the environments' domain
//!   randomization at its extremes, 0.5–2) the mass matrix is symmetric positive definite, and
//!   the derivative is finite or a step from that state reports divergence.
//! - No public function panics on any f64 input (NaN, ±inf, subnormals, ±f64::MAX included):
//!   every input either gives a value or an `Err`.
//!
//! Case counts: `PROPTEST_CASES` (default 64 per property, what CI runs); a longer local run is
//! `PROPTEST_CASES=2000 cargo test --release -p frogtongue --test properties`. Presets come from
//! `PRESET_NAMES` and parameter fields from the serialized preset, so new presets and fields are
//! covered without editing this file.

use frogtongue::actuation::{ExcitationSource, HeldInputs, Inputs, OpenLoop, SampledSignal};
use frogtongue::batch::{ActionMode, EnvBatch, EnvConfig, EpisodeSpec, PreyTask, Reference, Task, TrackTask};
use frogtongue::params::{PlantParams, PRESET_NAMES};
use frogtongue::{emg, metrics, muscle, trig, units};
use frogtongue::{simulate, Error, Integrator, Model, SimOptions, SimulationError, Stepper};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64);
    Config { cases, ..Config::default() }
}

/// Any f64, with the special values drawn often: NaN, ±inf, ±0, subnormals, ±MAX, huge and tiny.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => proptest::num::f64::ANY,
        1 => prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::MIN,
            1e300,
            -1e300,
            1e-300,
            1.0,
            -1.0,
        ]),
        2 => -1e3..1e3f64,
    ]
}

fn preset() -> impl Strategy<Value = &'static str> {
    prop::sample::select(PRESET_NAMES.to_vec())
}

/// A preset with every segment's mass (and inertia) and every muscle's strength scaled by a
/// factor in [0.5, 2], as the environments' domain randomization does.
fn scaled_model() -> impl Strategy<Value = Model> {
    (preset(), prop::collection::vec(0.5..2.0f64, 16), prop::collection::vec(0.5..2.0f64, 16)).prop_map(
        |(name, mass, strength)| {
            let mut p = PlantParams::preset(name).unwrap();
            for (s, f) in p.segments.iter_mut().zip(mass.iter().cycle()) {
                s.mass_kg *= f;
                if let Some(i) = s.inertia_kg_m2.as_mut() {
                    *i *= f;
                }
            }
            for (m, f) in p.muscles.iter_mut().zip(strength.iter().cycle()) {
                m.pcsa_m2 *= f;
            }
            Model::new(p).expect("a scaled preset is valid")
        },
    )
}

/// A model and a valid state of it: joint angles inside the joint limits (within ±π where a joint
/// has none), rates up to ±`max_rate` rad/s, activations in [a_min, 1]; plus excitations in [0, 1]
/// and a jaw torque within ±1e-3 N·m (about twice the paper's pulses).
fn model_and_state(max_rate: f64) -> impl Strategy<Value = (Model, Vec<f64>, HeldInputs)> {
    scaled_model().prop_flat_map(move |model| {
        let n = model.n_segments();
        let m = model.n_muscles();
        let fractions = prop::collection::vec(0.0..=1.0f64, n);
        let rates = prop::collection::vec(-max_rate..=max_rate, n);
        let acts = prop::collection::vec(0.0..=1.0f64, m);
        let exc = prop::collection::vec(0.0..=1.0f64, m);
        (Just(model), fractions, rates, acts, exc, -1e-3..=1e-3f64).prop_map(|(model, fr, u, a, exc, torque)| {
            let n = model.n_segments();
            let mut y: Vec<f64> = (0..n)
                .map(|j| {
                    let (mut lo, mut hi) = (-std::f64::consts::PI, std::f64::consts::PI);
                    for l in model.limits.iter().filter(|l| l.joint == j) {
                        if l.lower_rad.is_finite() {
                            lo = l.lower_rad;
                        }
                        if l.upper_rad.is_finite() {
                            hi = l.upper_rad;
                        }
                    }
                    lo + fr[j] * (hi - lo)
                })
                .collect();
            y.extend(u);
            y.extend(model.muscles.iter().zip(&a).map(|(mu, f)| mu.a_min() + f * (1.0 - mu.a_min())));
            (model, y, HeldInputs { jaw_torque_n_m: torque, excitation: exc })
        })
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite((model, y, _inputs) in model_and_state(100.0)) {
        let n = model.n_segments();
        let mut s = model.scratch();
        let m = model.mass_matrix(&y[..n], &mut s);
        let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for r in 0..n {
            for c in 0..n {
                prop_assert!((m[r * n + c] - m[c * n + r]).abs() <= 1e-12 * scale, "M not symmetric: {m:?}");
            }
        }
        let mat = DMatrix::from_row_slice(n, n, &m);
        prop_assert!(mat.clone().cholesky().is_some(), "M not positive definite: {mat}");
        let eig = mat.symmetric_eigenvalues();
        prop_assert!(eig.iter().all(|&l| l > 0.0), "eigenvalues {eig}");
    }

    #[test]
    fn derivative_is_finite_or_the_step_reports_divergence((model, y, inputs) in model_and_state(100.0)) {
        let mut s = model.scratch();
        let mut dy = vec![0.0; y.len()];
        model.derivative(0.0, &y, &inputs, &mut s, &mut dy);
        let mut y1 = y.clone();
        let mut inputs = inputs;
        let mut k = 0;
        let stepped = Stepper::new(&model).advance(&model, &mut inputs, 0.0, &mut k, &mut y1, 1e-4, 10, 1e5);
        match stepped {
            Ok(()) => {
                prop_assert!(dy.iter().all(|v| v.is_finite()), "non-finite derivative {dy:?} at {y:?}");
                prop_assert!(y1.iter().all(|v| v.is_finite()));
            }
            Err(SimulationError::Diverged { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn simulate_from_a_valid_state_completes_or_reports_divergence((model, y, inputs) in model_and_state(100.0)) {
        let mut opts = SimOptions::new(0.0, 5e-3);
        opts.integrator = Integrator::rk4(1e-4);
        let mut inputs = inputs;
        match simulate(&model, &mut inputs, &y, &opts) {
            Ok(traj) => prop_assert!(traj.gape_deg.iter().all(|v| v.is_finite())),
            Err(SimulationError::Diverged { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    // ---- no public function panics on any f64 input ----------------------------------------

    #[test]
    fn scalar_functions_never_panic(x in any_f64(), y in any_f64()) {
        let (s, c) = trig::sin_cos(x);
        prop_assert!(x.is_finite() || (s.is_nan() && c.is_nan()));
        let pair = trig::sin_cos2(frogtongue::linalg::F2::new(x, y));
        prop_assert_eq!(pair.0.lo().to_bits(), s.to_bits());
        for f in [units::dyn_cm_to_n_m, units::n_m_to_dyn_cm, units::dyn_to_n, units::n_to_dyn, units::g_to_kg,
                  units::kg_to_g, units::cm_to_m, units::m_to_cm, units::mm_to_m, units::m_to_mm,
                  units::g_cm2_to_kg_m2, units::kg_m2_to_g_cm2] {
            let _ = f(x);
        }
        for name in PRESET_NAMES {
            let model = Model::preset(name).unwrap();
            for (mp, mu) in model.params.muscles.iter().zip(&model.muscles) {
                let _ = muscle::force_length(&mp.force_length, x);
                let _ = muscle::force_velocity(&mp.force_velocity, x);
                let _ = muscle::passive_force(&mp.passive, x);
                let _ = muscle::activation_rate(&mp.activation, x, y);
                let _ = mu.force(x, y, x);
            }
            for l in &model.limits {
                let _ = l.torque_n_m(x, y);
            }
            let inputs = OpenLoop::default_strike(&model.params);
            let _ = inputs.jaw_torque_n_m(x);
            for j in 0..model.n_muscles() {
                let _ = inputs.excitation(x, j);
            }
            let _ = inputs.next_breakpoint_after(x);
        }
    }

    #[test]
    fn model_functions_never_panic(name in preset(), v in prop::collection::vec(any_f64(), 32), t in any_f64()) {
        let model = Model::preset(name).unwrap();
        let (n, len) = (model.n_segments(), model.state_len());
        let y: Vec<f64> = v.iter().cycle().take(len).cloned().collect();
        let mut s = model.scratch();
        let mut dy = vec![0.0; len];
        let inputs = HeldInputs { jaw_torque_n_m: v[0], excitation: v[1..=model.n_muscles()].to_vec() };
        model.derivative(t, &y, &inputs, &mut s, &mut dy);
        let _ = model.mass_matrix(&y[..n], &mut s);
        let _ = model.rigid_body_accelerations(&y[..n], &y[n..2 * n], &y[..n], &mut s);
        let _ = model.check_state("y", &y);
        let _ = frogtongue::sim::check_state(&model, t, &y, v[2]);
        let mut inputs = inputs;
        let mut k = 0;
        let mut y1 = y.clone();
        let _ = Stepper::new(&model).advance(&model, &mut inputs, t, &mut k, &mut y1, 1e-4, 2, 1e5);
        // simulate with arbitrary state, start time and options (durations kept short: a run is
        // allowed to take duration / dt steps).
        let mut opts = SimOptions::new(t, 2e-3);
        // The step: |v[3]| up to 1 s when it is at least 1e-4 s; a smaller positive step that
        // the options accept (at most SimOptions::MAX_STEPS over the duration) becomes 1e-4 s, so
        // a case never runs millions of steps of a debug build; any other value (not positive,
        // not finite, or refused as too small) goes in as drawn.
        let dt = v[3];
        let dt = if dt.is_finite() && dt.abs() >= 1e-4 {
            dt.abs().min(1.0)
        } else if dt > 0.0 && 2e-3 / dt <= SimOptions::MAX_STEPS {
            1e-4
        } else {
            dt
        };
        opts.integrator = Integrator::rk4(dt);
        // The output rate likewise: one the options refuse goes in as drawn, an accepted one is
        // kept to at most 10,000 samples over the 2 ms (5e7 would be gigabytes of trajectory).
        let rate = v[4];
        opts.output_rate_hz = if rate > 0.0 && 2e-3 * rate <= SimOptions::MAX_STEPS { rate.min(5e6) } else { rate };
        opts.max_speed_rad_s = v[5];
        let _ = simulate(&model, &mut inputs, &y, &opts);
        let mut opts = SimOptions::new(t, 2e-3);
        opts.integrator = Integrator::dopri5(v[6].abs().max(1e-6), v[7].abs().max(1e-8));
        let mut open = OpenLoop::default_strike(&model.params);
        let _ = simulate(&model, &mut open, &model.initial_state(), &opts);
    }

    #[test]
    fn parameter_sets_with_any_number_in_any_field_never_panic(name in preset(), pick in any::<prop::sample::Index>(),
                                                              value in any_f64()) {
        // Every float of the serialized preset is a candidate field; set one to `value`.
        let base = PlantParams::preset(name).unwrap();
        let mut tree = toml::Value::try_from(&base).unwrap();
        let mut floats = Vec::new();
        collect_floats(&tree, String::new(), &mut floats);
        let path = pick.get(&floats).clone();
        set_float(&mut tree, &path, value);
        let text = toml::to_string(&tree).unwrap();
        match PlantParams::from_toml_str(&text) {
            Err(e) => {
                prop_assert!(!e.field().is_empty(), "{e}");
                if !value.is_finite() {
                    prop_assert!(e.to_string().contains("must be finite"), "{path} = {value}: {e}");
                }
            }
            Ok(p) => {
                let model = Model::new(p).unwrap();
                let mut open = OpenLoop::default_strike(&model.params);
                let opts = SimOptions::new(model.params.strike.start_time_s, 5e-3);
                match simulate(&model, &mut open, &model.initial_state(), &opts) {
                    Ok(_) | Err(SimulationError::Diverged { .. }) => {}
                    Err(e) => prop_assert!(false, "{path} = {value}: unexpected {e}"),
                }
            }
        }
    }

    #[test]
    fn signal_emg_and_metric_functions_never_panic(v in prop::collection::vec(any_f64(), 1..40), a in any_f64(),
                                                   b in any_f64(), c in any_f64()) {
        if let Ok(sig) = SampledSignal::new("x", a, b, v.clone()) {
            let _ = sig.value(c);
            let _ = ExcitationSource::Sampled(sig);
        }
        let _ = metrics::r2(&v, &v.iter().rev().cloned().collect::<Vec<_>>());
        let _ = metrics::rmse(&v, &v);
        let _ = metrics::std_finite(&v);
        for bt in ["lowpass", "highpass", "bandpass", "bandstop"] {
            let bt = emg::BandType::parse(bt).unwrap();
            let _ = emg::butter_ba(2, &[a], b, bt);
            let _ = emg::butter_sos(2, &[a, c], b, bt);
        }
        let x: Vec<f64> = (0..64).map(|k| v[k % v.len()]).collect();
        let _ = emg::filtfilt(&[a, b], &[1.0, c], &x);
        let _ = emg::sosfiltfilt(&[[a, b, c, 1.0, a, b]], &x);
        let _ = emg::resample_linear(&v, a, b, c);
        let opts = emg::EmgOptions {
            band_hz: (a, b),
            band_order: 2,
            lowpass_hz: c,
            lowpass_order: 2,
            start_s: a,
            baseline_window_s: Some((a, c)),
            out_rate_hz: Some(b),
            allow_silent: true,
        };
        let raw: Vec<f64> = (0..256).map(|k| v[k % v.len()] * (k as f64).sin()).collect();
        let _ = emg::process(&raw, b, &opts);
        // A valid pipeline with an arbitrary start, baseline window and output rate.
        let valid = emg::EmgOptions {
            band_hz: (300.0, 3000.0),
            lowpass_hz: 5.0,
            baseline_window_s: Some((a, b)),
            out_rate_hz: Some(c),
            ..opts.clone()
        };
        let long: Vec<f64> = (0..2000).map(|k| v[k % v.len()] * (0.37 * k as f64).sin()).collect();
        let _ = emg::process(&long, 10_000.0, &valid);
        let _ = emg::process(&long, 10_000.0, &emg::EmgOptions { baseline_window_s: None, ..valid });
    }

    #[test]
    fn env_batches_never_panic_on_any_action_or_episode_spec(prey in any::<bool>(),
                                                            actions in prop::collection::vec(any::<f32>(), 6),
                                                            spec in prop::collection::vec(any_f64(), 12)) {
        let model = Model::preset("litoria-caerulea").unwrap();
        let task = if prey {
            Task::Prey(PreyTask {
                distance_weight: 1.0,
                success_bonus: 1.0,
                effort_weight: 0.1,
                torque_weight: 0.1,
                contact_radius_m: 2e-3,
                episode_steps: 20,
                start_time_s: 0.0,
                prey_box_m: [-0.05, 0.05, -0.05, 0.05],
            })
        } else {
            Task::Track(TrackTask {
                tongue_weight: 1.0,
                jaw_weight: 1.0,
                gape_weight: 1.0,
                effort_weight: 0.1,
                torque_weight: 0.1,
                lookahead_steps: vec![5],
                terminate_at_end: false,
            })
        };
        let cfg = EnvConfig {
            physics_dt_s: 1e-4,
            n_substeps: 10,
            action_mode: if spec[0] > 0.0 { ActionMode::Normalized } else { ActionMode::Raw },
            max_jaw_torque_n_m: 1e-3,
            max_excitation: [1.0, 0.5],
            max_speed_rad_s: 1e5,
            task,
        };
        let reference = Reference {
            start_time_s: 0.0,
            targets: (0..=20).map(|k| [0.01 * k as f64, 0.02, 0.0, 0.006, 0.0]).collect(),
            model: 0,
        };
        let mut batch = EnvBatch::new(cfg, vec![model], vec![reference], 2, Some(1)).unwrap();
        let (n, d, w) = (batch.n_envs(), batch.obs_len(), batch.info_len());
        let mut obs = vec![0.0f32; n * d];
        let (mut reward, mut term, mut trunc, mut info) = (vec![0.0; n], vec![false; n], vec![false; n], vec![0.0; n * w]);
        let nominal = EpisodeSpec {
            reference: 0,
            prey_xy_m: [0.01, 0.0],
            muscle_strength: vec![],
            segment_mass: vec![],
            q_offset_rad: vec![],
            u_offset_rad_s: vec![],
            prey_mass_kg: 0.0,
        };
        let random = EpisodeSpec {
            reference: 0,
            prey_xy_m: [spec[0], spec[1]],
            muscle_strength: spec[2..4].to_vec(),
            segment_mass: spec[4..8].to_vec(),
            q_offset_rad: spec[8..12].to_vec(),
            u_offset_rad_s: spec[0..4].to_vec(),
            prey_mass_kg: 0.0,
        };
        batch.reset(0, nominal, &mut obs[..d]).unwrap();
        let random_ok = batch.reset(1, random, &mut obs[d..]).is_ok();
        let active = [true, random_ok];
        for _ in 0..3 {
            let r = batch.step(&actions, Some(&active), &mut obs, &mut reward, &mut term, &mut trunc, &mut info);
            match r {
                Ok(()) => {
                    prop_assert!(obs[..d].iter().all(|v| v.is_finite()), "non-finite observation {obs:?}");
                    prop_assert!(reward[0].is_finite());
                }
                Err(e) => {
                    let e: Error = e.into();
                    prop_assert!(actions.iter().any(|a| a.is_nan()), "{e}");
                }
            }
        }
        let _ = batch.get_state(1);
        let _ = batch.geometry(0);
    }
}

fn collect_floats(v: &toml::Value, path: String, out: &mut Vec<String>) {
    match v {
        toml::Value::Float(_) => out.push(path),
        toml::Value::Table(t) => {
            for (k, x) in t {
                collect_floats(x, if path.is_empty() { k.clone() } else { format!("{path}.{k}") }, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                collect_floats(x, format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

fn set_float(v: &mut toml::Value, path: &str, value: f64) {
    let mut cur = v;
    for part in path.split('.') {
        let (key, indices) = match part.find('[') {
            Some(k) => (&part[..k], &part[k..]),
            None => (part, ""),
        };
        cur = cur.get_mut(key).unwrap();
        for idx in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            cur = cur.get_mut(idx.parse::<usize>().unwrap()).unwrap();
        }
    }
    *cur = toml::Value::Float(value);
}
