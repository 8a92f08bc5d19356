//! Fitting the paper's open-loop model to an observed strike.
//!
//! The open-loop drive is the paper's: one opening and one closing jaw torque pulse (magnitude
//! and onset each) and, per muscle, the processed EMG C(t) times a scale factor. The parameter
//! vector is `x = [T_o (N·m), t_o (s), T_c (N·m), t_c (s), scale_0, .., scale_{m−1}]`.
//!
//! Objective (maximized): the weighted mean of the five series' r² (gape, jaw tip x, y, tongue
//! tip x, y — the paper's metric), minus `rmse_weight` × the mean of each series' RMSE divided by
//! that series' observed standard deviation. The r² part is the paper's criterion; the small
//! RMSE part breaks its blindness to offset and scale (a tongue path of the right shape but a
//! third of the size has r² = 1), which otherwise leaves the torque magnitudes and EMG scales
//! poorly determined. Weights are equal by default: the paper reports the five series side by
//! side and gives none more importance.
//!
//! The optimizer is seeded differential evolution (rand/1/bin or best/1/bin, bounce-back bounds), its
//! population evaluated in parallel with rayon. All random numbers are drawn on one thread
//! before each generation's parallel evaluation, so a seed gives the same fit on any number of
//! threads.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::actuation::{ExcitationSource, OpenLoop};
use crate::error::InputError;
use crate::metrics::{r2, rmse, std_finite};
use crate::model::Model;
use crate::observables::Trajectory;
use crate::params::PulseParams;
use crate::sim::{simulate, SimOptions};

/// The compared series, in the paper's order.
pub const SERIES: [&str; 5] = ["gape", "jaw_x", "jaw_y", "tongue_x", "tongue_y"];

/// An observed strike: frame times and the five series in SI (rad, m), NaN for gaps.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    pub time_s: Vec<f64>,
    /// `[gape_rad, jaw_x_m, jaw_y_m, tongue_x_m, tongue_y_m]`, each the length of `time_s`.
    pub series: [Vec<f64>; 5],
}

/// Score and per-series metrics of one candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub score: f64,
    pub r2: [Option<f64>; 5],
    pub rmse: [Option<f64>; 5],
    /// The rollout diverged (score is [`DIVERGED_SCORE`]).
    pub diverged: bool,
}

/// Score given to a candidate whose rollout diverges.
pub const DIVERGED_SCORE: f64 = -1e9;

/// The fitting problem: a plant, the muscles' normalized C(t), an observed strike, settings.
#[derive(Debug, Clone)]
pub struct FitProblem {
    pub model: Model,
    /// Per muscle, the unscaled neural input (normalized EMG).
    pub excitation: Vec<ExcitationSource>,
    pub observed: Observed,
    /// Closing pulse duration; `None` holds it to the end of the trial.
    pub closing_duration_s: Option<f64>,
    pub dt_s: f64,
    pub weights: [f64; 5],
    pub rmse_weight: f64,
    observed_std: [f64; 5],
}

impl FitProblem {
    pub fn new(model: Model, excitation: Vec<ExcitationSource>, observed: Observed) -> Result<Self, InputError> {
        if excitation.len() != model.n_muscles() {
            return Err(InputError::new(
                "excitation",
                format!("expected {} muscles, got {}", model.n_muscles(), excitation.len()),
            ));
        }
        let n = observed.time_s.len();
        if n < 3 {
            return Err(InputError::new("observed.time_s", format!("need at least 3 frames, got {n}")));
        }
        if observed.time_s.iter().any(|t| !t.is_finite()) || observed.time_s.windows(2).any(|w| w[1] <= w[0]) {
            return Err(InputError::new("observed.time_s", "must be finite and strictly increasing"));
        }
        for (k, s) in observed.series.iter().enumerate() {
            if s.len() != n {
                return Err(InputError::new(
                    format!("observed.{}", SERIES[k]),
                    format!("has {} values, time has {n}", s.len()),
                ));
            }
        }
        let observed_std = std::array::from_fn(|k| std_finite(&observed.series[k]));
        Ok(Self {
            model,
            excitation,
            observed,
            closing_duration_s: None,
            dt_s: 1e-4,
            weights: [1.0; 5],
            rmse_weight: 0.1,
            observed_std,
        })
    }

    pub fn n_params(&self) -> usize {
        4 + self.model.n_muscles()
    }

    /// The open-loop inputs of a parameter vector.
    pub fn inputs(&self, x: &[f64]) -> OpenLoop {
        let m = self.model.n_muscles();
        let mut ol = OpenLoop::silent(m);
        let (t_o, on_o, t_c, on_c) = (x[0], x[1], x[2], x[3]);
        ol.set_pulses(&[
            PulseParams {
                onset_s: on_o,
                torque_n_m: -t_o,
                duration_s: Some((on_c - on_o).max(0.0)),
                until_closed: false,
            },
            PulseParams { onset_s: on_c, torque_n_m: t_c, duration_s: self.closing_duration_s, until_closed: false },
        ]);
        ol.excitation = self.excitation.clone();
        ol.scale = x[4..4 + m].to_vec();
        ol
    }

    /// Rollout over the observed time span, recorded at four times the mean frame rate (frame
    /// times of a uniform trial land exactly on output samples; others are interpolated).
    pub fn simulate(&self, x: &[f64]) -> Result<Trajectory, crate::error::SimulationError> {
        let t = &self.observed.time_s;
        let (t0, t1) = (t[0], t[t.len() - 1]);
        let mut opts = SimOptions::new(t0, t1 - t0);
        opts.integrator = crate::sim::Integrator::rk4(self.dt_s);
        opts.output_rate_hz = 4.0 * (t.len() - 1) as f64 / (t1 - t0);
        let mut inputs = self.inputs(x);
        simulate(&self.model, &mut inputs, &self.model.initial_state(), &opts)
    }

    /// The five simulated series at the observed frame times.
    pub fn simulated_series(&self, traj: &Trajectory) -> [Vec<f64>; 5] {
        let ts = &traj.time_s;
        let at = |values: &dyn Fn(usize) -> f64, t: f64| -> f64 {
            let i = ts.partition_point(|v| *v <= t).clamp(1, ts.len() - 1);
            let (ta, tb) = (ts[i - 1], ts[i]);
            let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            values(i - 1) * (1.0 - w) + values(i) * w
        };
        let gape = |i: usize| traj.gape_rad[i];
        let jx = |i: usize| traj.jaw_tip_xy_m[2 * i];
        let jy = |i: usize| traj.jaw_tip_xy_m[2 * i + 1];
        let tx = |i: usize| traj.tongue_tip_xy_m[2 * i];
        let ty = |i: usize| traj.tongue_tip_xy_m[2 * i + 1];
        let fns: [&dyn Fn(usize) -> f64; 5] = [&gape, &jx, &jy, &tx, &ty];
        std::array::from_fn(|k| self.observed.time_s.iter().map(|&t| at(fns[k], t)).collect())
    }

    pub fn evaluate(&self, x: &[f64]) -> Evaluation {
        let Ok(traj) = self.simulate(x) else {
            return Evaluation { score: DIVERGED_SCORE, r2: [None; 5], rmse: [None; 5], diverged: true };
        };
        let sim = self.simulated_series(&traj);
        let r2s: [Option<f64>; 5] = std::array::from_fn(|k| r2(&sim[k], &self.observed.series[k]));
        let rmses: [Option<f64>; 5] = std::array::from_fn(|k| rmse(&sim[k], &self.observed.series[k]));
        let wsum: f64 = self.weights.iter().sum();
        let r2_part: f64 = (0..5).map(|k| self.weights[k] * r2s[k].unwrap_or(0.0)).sum::<f64>() / wsum;
        let rmse_part: f64 = (0..5)
            .map(|k| {
                let sd = self.observed_std[k];
                if sd > 0.0 {
                    self.weights[k] * rmses[k].map_or(1.0, |e| e / sd)
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            / wsum;
        Evaluation { score: r2_part - self.rmse_weight * rmse_part, r2: r2s, rmse: rmses, diverged: false }
    }
}

/// How a differential-evolution trial vector's base is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeStrategy {
    /// rand/1/bin: base and difference from three random members.
    Rand1Bin,
    /// best/1/bin: the population's best plus one random difference (greedier; what
    /// `scipy.optimize.differential_evolution` does by default).
    Best1Bin,
    /// JADE's current-to-pbest/1/bin with an archive (Zhang & Sanderson 2009, IEEE Trans. Evol.
    /// Comput. 13(5)): member i's trial is `x_i + F_i (x_pbest − x_i) + F_i (x_r1 − x̃_r2)`, with
    /// x_pbest a random one of the best [`JADE_P`] fraction, x_r1 a random member and x̃_r2 a
    /// random member or archived (replaced) parent. Each member draws its own F_i (Cauchy around
    /// μ_F, scale 0.1, redrawn until > 0, capped at 1) and CR_i (normal around μ_CR, sd 0.1,
    /// clipped to 0–1); after each generation μ_F moves a tenth of the way to the Lehmer mean of
    /// the successful F_i and μ_CR to the mean of the successful CR_i. `mutation` and
    /// `crossover` are μ_F's and μ_CR's starting values; `mutation_max` is not used.
    CurrentToPBest1Bin,
}

/// The fraction of the population [`DeStrategy::CurrentToPBest1Bin`]'s x_pbest is drawn from
/// (at least two members).
pub const JADE_P: f64 = 0.25;
/// How far μ_F and μ_CR move toward each generation's successful values (JADE's c).
pub const JADE_C: f64 = 0.1;

/// Differential-evolution settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeOptions {
    pub population: usize,
    pub generations: usize,
    pub seed: u64,
    /// Differential weight F (the lower end of the dither range when `mutation_max > mutation`).
    pub mutation: f64,
    /// Crossover probability CR.
    pub crossover: f64,
    /// Dither: when above `mutation`, each generation draws F uniformly from
    /// `[mutation, mutation_max)`; equal to `mutation` for a fixed F (no extra random draw).
    pub mutation_max: f64,
    pub strategy: DeStrategy,
}

impl Default for DeOptions {
    fn default() -> Self {
        Self {
            population: 32,
            generations: 60,
            seed: 0,
            mutation: 0.7,
            crossover: 0.9,
            mutation_max: 0.7,
            strategy: DeStrategy::Rand1Bin,
        }
    }
}

impl DeOptions {
    /// Fixed-F rand/1/bin (the settings every caller used before dithering and best/1/bin).
    pub fn rand1bin(population: usize, generations: usize, seed: u64, mutation: f64, crossover: f64) -> Self {
        Self {
            population,
            generations,
            seed,
            mutation,
            crossover,
            mutation_max: mutation,
            strategy: DeStrategy::Rand1Bin,
        }
    }
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOutcome {
    pub best_x: Vec<f64>,
    pub best: Evaluation,
    /// Best score after each generation (index 0: the initial population).
    pub history: Vec<f64>,
    pub evaluations: usize,
    /// The final population and its evaluations (what [`polish`] continues from).
    pub population: Vec<Vec<f64>>,
    pub population_evals: Vec<Evaluation>,
}

/// Check DE bounds (`d` finite pairs with lower <= upper) and settings.
fn check_de(d: usize, lower: &[f64], upper: &[f64], opts: &DeOptions) -> Result<(), InputError> {
    if lower.len() != d || upper.len() != d {
        return Err(InputError::new(
            "bounds",
            format!("expected {d} lower and upper bounds, got {} and {}", lower.len(), upper.len()),
        ));
    }
    for i in 0..d {
        if !(lower[i].is_finite() && upper[i].is_finite() && lower[i] <= upper[i]) {
            return Err(InputError::new(
                format!("bounds[{i}]"),
                format!("need finite lower <= upper, got [{}, {}]", lower[i], upper[i]),
            ));
        }
    }
    if opts.population < 4 {
        return Err(InputError::new("population", format!("must be >= 4, got {}", opts.population)));
    }
    if !(opts.mutation > 0.0 && opts.mutation <= 2.0 && (0.0..=1.0).contains(&opts.crossover)) {
        return Err(InputError::new("mutation", "need 0 < F <= 2 and 0 <= CR <= 1"));
    }
    if !(opts.mutation_max >= opts.mutation && opts.mutation_max <= 2.0) {
        return Err(InputError::new(
            "mutation",
            format!("dither range [{}, {}] needs lower <= upper <= 2", opts.mutation, opts.mutation_max),
        ));
    }
    Ok(())
}

/// The outcome of one differential-evolution run of [`de_maximize`].
#[derive(Debug, Clone, PartialEq)]
pub struct DeOutcome<E> {
    pub best_x: Vec<f64>,
    pub best: E,
    /// Best score after each generation (index 0: the initial population).
    pub history: Vec<f64>,
    pub evaluations: usize,
    /// The final population and its evaluations, in member order.
    pub population: Vec<Vec<f64>>,
    pub population_evals: Vec<E>,
}

/// Maximize `score(evaluate_all(xs)[i])` within `[lower, upper]` by differential evolution
/// (`opts.strategy`, binomial crossover, bounce-back bounds, F dithered per generation when
/// `opts.mutation_max > opts.mutation`). `evaluate_all` scores a whole population at once (in
/// parallel, or as one batch of environments); every random number is drawn on this thread
/// before it is called, so the result does not depend on how it parallelizes. `progress` is
/// called after each generation with (generation, best score) and may return false to stop.
pub fn de_maximize<E: Clone>(
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    evaluate_all: &mut dyn FnMut(&[Vec<f64>]) -> Vec<E>,
    score: &dyn Fn(&E) -> f64,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<DeOutcome<E>, InputError> {
    de_maximize_from(lower, upper, opts, DeStart::Uniform, evaluate_all, score, progress)
}

/// Where a [`de_maximize_from`] run starts.
pub enum DeStart<'a, E> {
    /// `opts.population` members uniform within the bounds (what [`de_maximize`] does).
    Uniform,
    /// `opts.population` members by Latin hypercube sampling within the bounds: along each
    /// parameter, exactly one member in each of `population` equal strata (drawn per parameter
    /// as a random permutation of the strata, then a uniform point within each; the initial
    /// population `scipy.optimize.differential_evolution` uses by default). The lowest stratum
    /// of each parameter (where the fit's HG scale lies: about 1 % of its range) always holds a
    /// member; a uniform draw of 32 leaves that thirty-second empty a third of the time
    /// ((31/32)^32 ≈ 0.36).
    LatinHypercube,
    /// `opts.population` members drawn by the closure from the run's own generator (seeded
    /// `opts.seed`, before any other draw), within the bounds, then evaluated: e.g. a known
    /// good point among random ones (DE's selection is elitist, so the result never scores
    /// below the best initial member).
    Drawn(&'a mut dyn FnMut(&mut ChaCha8Rng) -> Vec<Vec<f64>>),
    /// A given, already evaluated population (at least 4 members; `opts.population` is then
    /// ignored); the outcome's `evaluations` count only the new rollouts.
    Evaluated(Vec<Vec<f64>>, Vec<E>),
}

/// [`de_maximize`] from the start `start` instead of always a uniform random population.
pub fn de_maximize_from<E: Clone>(
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    start: DeStart<'_, E>,
    evaluate_all: &mut dyn FnMut(&[Vec<f64>]) -> Vec<E>,
    score: &dyn Fn(&E) -> f64,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<DeOutcome<E>, InputError> {
    let d = lower.len();
    check_de(d, lower, upper, opts)?;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let (mut pop, mut evals, mut n_evals) = match start {
        DeStart::Evaluated(pop, evals) => {
            if pop.len() < 4 || evals.len() != pop.len() || pop.iter().any(|x| x.len() != d) {
                return Err(InputError::new("population", format!("a start population needs >= 4 members of {d}")));
            }
            (pop, evals, 0)
        }
        DeStart::Uniform => {
            let pop: Vec<Vec<f64>> = (0..opts.population)
                .map(|_| (0..d).map(|i| lower[i] + rng.random::<f64>() * (upper[i] - lower[i])).collect())
                .collect();
            let evals = evaluate_all(&pop);
            (pop, evals, opts.population)
        }
        DeStart::LatinHypercube => {
            let np = opts.population;
            let mut pop = vec![vec![0.0; d]; np];
            let mut strata: Vec<usize> = (0..np).collect();
            for i in 0..d {
                for k in (1..np).rev() {
                    strata.swap(k, rng.random_range(0..=k));
                }
                for (m, x) in pop.iter_mut().enumerate() {
                    let u = (strata[m] as f64 + rng.random::<f64>()) / np as f64;
                    x[i] = (lower[i] + u * (upper[i] - lower[i])).min(upper[i]);
                }
            }
            let evals = evaluate_all(&pop);
            (pop, evals, np)
        }
        DeStart::Drawn(initial) => {
            let pop = initial(&mut rng);
            let np = opts.population;
            if pop.len() != np {
                return Err(InputError::new("initial", format!("expected {np} initial members, got {}", pop.len())));
            }
            if let Some(i) =
                pop.iter().position(|x| x.len() != d || (0..d).any(|j| !(x[j] >= lower[j] && x[j] <= upper[j])))
            {
                return Err(InputError::new(format!("initial[{i}]"), format!("expected {d} values within the bounds")));
            }
            let evals = evaluate_all(&pop);
            (pop, evals, np)
        }
    };
    let np = pop.len();
    let mut scores: Vec<f64> = evals.iter().map(score).collect();
    let mut history = vec![scores[best_of(&scores)]];
    let mut archive: Vec<Vec<f64>> = Vec::new();
    let mut jade_mu = (opts.mutation, opts.crossover);
    for generation in 1..=opts.generations {
        if !progress(generation - 1, history[history.len() - 1]) {
            break;
        }
        let (trials, jade_f, jade_cr) = if opts.strategy == DeStrategy::CurrentToPBest1Bin {
            jade_trials(&mut rng, &pop, &scores, &archive, jade_mu, lower, upper)
        } else {
            (classic_trials(&mut rng, &pop, &scores, lower, upper, opts), vec![], vec![])
        };
        let trial_evals: Vec<E> = evaluate_all(&trials);
        n_evals += np;
        let (mut ok_f, mut ok_cr) = (vec![], vec![]);
        for (i, (x, e)) in trials.into_iter().zip(trial_evals).enumerate() {
            let s = score(&e);
            if s >= scores[i] {
                if !jade_f.is_empty() {
                    if s > scores[i] {
                        ok_f.push(jade_f[i]);
                        ok_cr.push(jade_cr[i]);
                    }
                    archive.push(std::mem::replace(&mut pop[i], x));
                } else {
                    pop[i] = x;
                }
                evals[i] = e;
                scores[i] = s;
            }
        }
        if opts.strategy == DeStrategy::CurrentToPBest1Bin {
            // The archive keeps at most np parents: random ones leave (drawn on this thread).
            while archive.len() > np {
                let k = rng.random_range(0..archive.len());
                archive.swap_remove(k);
            }
            if !ok_f.is_empty() {
                let lehmer = ok_f.iter().map(|f| f * f).sum::<f64>() / ok_f.iter().sum::<f64>();
                let mean_cr = ok_cr.iter().sum::<f64>() / ok_cr.len() as f64;
                jade_mu = ((1.0 - JADE_C) * jade_mu.0 + JADE_C * lehmer, (1.0 - JADE_C) * jade_mu.1 + JADE_C * mean_cr);
            }
        }
        history.push(scores[best_of(&scores)]);
    }
    progress(history.len() - 1, history[history.len() - 1]);
    let b = best_of(&scores);
    Ok(DeOutcome {
        best_x: pop[b].clone(),
        best: evals[b].clone(),
        history,
        evaluations: n_evals,
        population: pop,
        population_evals: evals,
    })
}

/// The first of the highest scores.
fn best_of(s: &[f64]) -> usize {
    (0..s.len()).fold(0, |b, i| if s[i] > s[b] { i } else { b })
}

/// A random member index not in `not`.
fn pick(rng: &mut ChaCha8Rng, n: usize, not: &[usize]) -> usize {
    loop {
        let k = rng.random_range(0..n);
        if !not.contains(&k) {
            break k;
        }
    }
}

/// Bounce a mutant's coordinate `v` back inside `[lo, hi]`, between the base `base` and the violated bound.
fn bounce(rng: &mut ChaCha8Rng, v: f64, base: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo + rng.random::<f64>() * (base - lo)
    } else if v > hi {
        hi - rng.random::<f64>() * (hi - base)
    } else {
        v
    }
}

/// One generation's trial vectors of rand/1/bin or best/1/bin (F dithered per generation).
fn classic_trials(
    rng: &mut ChaCha8Rng,
    pop: &[Vec<f64>],
    scores: &[f64],
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
) -> Vec<Vec<f64>> {
    let (np, d) = (pop.len(), lower.len());
    let f = if opts.mutation_max > opts.mutation {
        opts.mutation + rng.random::<f64>() * (opts.mutation_max - opts.mutation)
    } else {
        opts.mutation
    };
    let best = best_of(scores);
    (0..np)
        .map(|i| {
            let (a, b, c) = match opts.strategy {
                DeStrategy::Best1Bin => {
                    let b = pick(rng, np, &[i, best]);
                    (best, b, pick(rng, np, &[i, best, b]))
                }
                _ => {
                    let a = pick(rng, np, &[i]);
                    let b = pick(rng, np, &[i, a]);
                    (a, b, pick(rng, np, &[i, a, b]))
                }
            };
            let forced = rng.random_range(0..d);
            (0..d)
                .map(|j| {
                    if j == forced || rng.random::<f64>() < opts.crossover {
                        let v = pop[a][j] + f * (pop[b][j] - pop[c][j]);
                        bounce(rng, v, pop[a][j], lower[j], upper[j])
                    } else {
                        pop[i][j]
                    }
                })
                .collect()
        })
        .collect()
}

/// One generation's trial vectors of [`DeStrategy::CurrentToPBest1Bin`] at means `mu` = (μ_F,
/// μ_CR), with each member's F_i and CR_i.
fn jade_trials(
    rng: &mut ChaCha8Rng,
    pop: &[Vec<f64>],
    scores: &[f64],
    archive: &[Vec<f64>],
    mu: (f64, f64),
    lower: &[f64],
    upper: &[f64],
) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
    let (np, d) = (pop.len(), lower.len());
    let mut order: Vec<usize> = (0..np).collect();
    // Best first; ties keep member order.
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let top = ((JADE_P * np as f64).ceil() as usize).clamp(2, np);
    let (mut fs, mut crs) = (Vec::with_capacity(np), Vec::with_capacity(np));
    let trials = (0..np)
        .map(|i| {
            let f = loop {
                let u: f64 = rng.random();
                let f = mu.0 + 0.1 * (std::f64::consts::PI * (u - 0.5)).tan();
                if f > 0.0 {
                    break f.min(1.0);
                }
            };
            // Box-Muller: one normal deviate from two uniforms (1 − u avoids ln 0).
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            let cr = (mu.1 + 0.1 * z).clamp(0.0, 1.0);
            let pbest = order[rng.random_range(0..top)];
            let r1 = pick(rng, np, &[i]);
            let r2 = loop {
                let k = rng.random_range(0..np + archive.len());
                if k != i && k != r1 {
                    break k;
                }
            };
            let x2 = if r2 < np { &pop[r2] } else { &archive[r2 - np] };
            let forced = rng.random_range(0..d);
            let x: Vec<f64> = (0..d)
                .map(|j| {
                    if j == forced || rng.random::<f64>() < cr {
                        let v = pop[i][j] + f * (pop[pbest][j] - pop[i][j]) + f * (pop[r1][j] - x2[j]);
                        bounce(rng, v, pop[i][j], lower[j], upper[j])
                    } else {
                        pop[i][j]
                    }
                })
                .collect();
            fs.push(f);
            crs.push(cr);
            x
        })
        .collect();
    (trials, fs, crs)
}

/// Maximize `problem.evaluate` within `[lower, upper]` by differential evolution. `progress`
/// is called after each generation with (generation, best score) and may return false to stop.
pub fn fit_de(
    problem: &FitProblem,
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<FitOutcome, InputError> {
    fit_de_init(problem, lower, upper, opts, false, progress)
}

/// [`fit_de`] from a uniform or Latin-hypercube initial population (`latin_hypercube`).
pub fn fit_de_init(
    problem: &FitProblem,
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    latin_hypercube: bool,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<FitOutcome, InputError> {
    let d = problem.n_params();
    check_de(d, lower, upper, opts)?;
    let mut eval_all = |xs: &[Vec<f64>]| -> Vec<Evaluation> { xs.par_iter().map(|x| problem.evaluate(x)).collect() };
    let start = if latin_hypercube { DeStart::LatinHypercube } else { DeStart::Uniform };
    let o = de_maximize_from(lower, upper, opts, start, &mut eval_all, &|e: &Evaluation| e.score, progress)?;
    Ok(outcome(o))
}

fn outcome(o: DeOutcome<Evaluation>) -> FitOutcome {
    FitOutcome {
        best_x: o.best_x,
        best: o.best,
        history: o.history,
        evaluations: o.evaluations,
        population: o.population,
        population_evals: o.population_evals,
    }
}

/// The seed of restart `r` of a run seeded `seed`: restart 0 is `seed` itself, so one restart
/// is the plain [`fit_de`] run; the others are spread by the golden-ratio increment (SplitMix64's).
pub fn restart_seed(seed: u64, r: usize) -> u64 {
    seed.wrapping_add((r as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// A fit with restarts: every run, the index of the best, and the best after the polish.
#[derive(Debug, Clone, PartialEq)]
pub struct RestartOutcome {
    /// One outcome per restart, in order (restart r seeded [`restart_seed`]`(seed, r)`).
    pub runs: Vec<FitOutcome>,
    /// The run the result comes from: the highest-scoring run (the first of equals) or, with a
    /// polish of several runs ([`PolishOptions::runs`]), the one whose first polish stage scored
    /// highest.
    pub best: usize,
    /// Per run, its score after the first polish stage (`None`: not polished in it). Empty
    /// without a polish of several runs.
    pub first_stage_scores: Vec<Option<f64>>,
    /// The best run after [`polish`] (its history continues with the polish's iterations,
    /// its evaluations include them); the best run itself when there was no polish.
    pub polished: FitOutcome,
    /// Rollouts of all the polish stages together.
    pub polish_evaluations: usize,
}

impl RestartOutcome {
    pub fn best_run(&self) -> &FitOutcome {
        &self.polished
    }
    pub fn evaluations(&self) -> usize {
        self.runs.iter().map(|r| r.evaluations).sum::<usize>() + self.polish_evaluations
    }
}

/// Settings of [`polish`]: a small-population differential evolution that continues the best
/// run from its best `members` (a narrow population whose difference vectors lie along the
/// ridge the run has reached, so each generation of few rollouts climbs it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolishOptions {
    /// Rollouts at most (0: no polish); whole generations of `members` rollouts are run.
    pub evaluations: usize,
    /// Members kept from the best run (at least 4; fewer if the run had fewer).
    pub members: usize,
    /// The polish's DE strategy; `None`: the runs' own.
    pub strategy: Option<DeStrategy>,
    /// How many of the best runs are polished (successive halving: with more than one, each of
    /// the best `runs` runs gets `first_stage` rollouts of polish, then the one that scores
    /// highest after it continues with the rest of `evaluations`). 1: only the best run.
    pub runs: usize,
    /// Rollouts of each run's first polish stage when `runs` > 1.
    pub first_stage: usize,
}

impl Default for PolishOptions {
    fn default() -> Self {
        Self { evaluations: 0, members: 8, strategy: None, runs: 1, first_stage: 0 }
    }
}

impl PolishOptions {
    /// Progress calls of a [`fit_de_restarts`] of `restarts` runs with these settings after its
    /// runs: one per generation of each polish stage plus its start.
    pub fn progress_steps(&self, restarts: usize) -> usize {
        if self.evaluations == 0 {
            return 0;
        }
        let m = self.members.max(1);
        let k = self.runs.min(restarts);
        if k > 1 {
            k * (self.first_stage / m + 1) + (self.evaluations.saturating_sub(k * self.first_stage)) / m + 1
        } else {
            self.evaluations / m + 1
        }
    }
}

/// Polish `start` (a run of [`fit_de`]): its best `polish.members` members by score continue as
/// a population of their own for `polish.evaluations / members` generations of `opts`'s DE
/// (strategy, F and its dither, CR; seeded `opts.seed`). Elitist, so it never loses the run's
/// best; its history continues the run's, its evaluations add to the run's. Deterministic.
pub fn polish(
    problem: &FitProblem,
    start: &FitOutcome,
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    polish: &PolishOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<FitOutcome, InputError> {
    if polish.members < 4 {
        return Err(InputError::new("polish_members", format!("must be >= 4, got {}", polish.members)));
    }
    let mut order: Vec<usize> = (0..start.population.len()).collect();
    // Best first; ties keep member order (a stable sort), so the result is deterministic.
    order.sort_by(|&a, &b| start.population_evals[b].score.total_cmp(&start.population_evals[a].score));
    order.truncate(polish.members.min(order.len()));
    let members = order.len();
    let pop: Vec<Vec<f64>> = order.iter().map(|&i| start.population[i].clone()).collect();
    let evals: Vec<Evaluation> = order.iter().map(|&i| start.population_evals[i].clone()).collect();
    let o = DeOptions {
        generations: polish.evaluations / members,
        strategy: polish.strategy.unwrap_or(opts.strategy),
        ..*opts
    };
    let mut eval_all = |xs: &[Vec<f64>]| -> Vec<Evaluation> { xs.par_iter().map(|x| problem.evaluate(x)).collect() };
    let d = de_maximize_from(
        lower,
        upper,
        &o,
        DeStart::Evaluated(pop, evals),
        &mut eval_all,
        &|e: &Evaluation| e.score,
        progress,
    )?;
    let mut history = start.history.clone();
    history.extend_from_slice(&d.history[1..]);
    let evaluations = start.evaluations + d.evaluations;
    // The start's best is a member and the DE is elitist, so the polish never loses it.
    Ok(FitOutcome { history, evaluations, ..outcome(d) })
}

/// `restarts` independent seeded runs of [`fit_de`] (restart r seeded [`restart_seed`]`(opts.seed,
/// r)`), one after another, each evaluating its population in parallel; the best by score wins
/// and is refined by [`polish`] (seeded `restart_seed(opts.seed, restarts)`; none when
/// `polish.evaluations` is 0). `progress` gets (generation counted over all restarts and the
/// polish, best score so far) and may stop the fit.
pub fn fit_de_restarts(
    problem: &FitProblem,
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    restarts: usize,
    polish_opts: &PolishOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<RestartOutcome, InputError> {
    fit_de_raced_restarts(problem, lower, upper, opts, restarts, &RaceOptions::default(), polish_opts, progress)
}

/// A race of the restarts (successive halving at the level of whole runs): every run first gets
/// `generations` generations; then only the best `keep` of them (by score, the first of equals
/// first) continue, each from its own population, to the runs' full `opts.generations`. A run
/// that has settled in a poor basin (a missed tongue flip scores about 0.57 against 0.95) is
/// plain after a few generations, and its remaining rollouts go to the runs still worth them.
/// Also how each run starts (`latin_hypercube`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RaceOptions {
    /// Each run's initial population by Latin hypercube sampling ([`DeStart::LatinHypercube`])
    /// instead of uniform.
    pub latin_hypercube: bool,
    /// Generations of every run before the cut; 0 (or `opts.generations` or more): no race.
    pub generations: usize,
    /// Runs that continue after the cut (at least 1; all of them when `restarts` or more).
    pub keep: usize,
}

impl RaceOptions {
    /// Whether these settings cut any run of `restarts` runs of `generations` generations.
    pub fn cuts(&self, restarts: usize, generations: usize) -> bool {
        self.generations > 0 && self.generations < generations && self.keep < restarts
    }

    /// Progress calls of the runs of a [`fit_de_raced_restarts`] (before the polish): each run's
    /// start and first-stage generations, then the continued runs' remaining generations.
    pub fn progress_steps(&self, restarts: usize, generations: usize) -> usize {
        if self.cuts(restarts, generations) {
            restarts * (self.generations + 1) + self.keep * (generations - self.generations)
        } else {
            restarts * (generations + 1)
        }
    }

    /// Rollouts of the runs (before the polish) at population `population`.
    pub fn evaluations(&self, restarts: usize, generations: usize, population: usize) -> usize {
        population * self.progress_steps(restarts, generations)
    }
}

/// The seed of run `r`'s continuation after a race's cut (another stream than [`restart_seed`]'s,
/// which also seeds the polish stages).
pub fn race_seed(seed: u64, r: usize) -> u64 {
    restart_seed(seed ^ 0xD1B5_4A32_D192_ED03, r)
}

/// [`fit_de_restarts`] with a [`RaceOptions`] race of the runs before the polish. Without a cut
/// (`race.generations` 0, or `race.keep` >= `restarts`) and with uniform starts it is
/// [`fit_de_restarts`] exactly. A run
/// cut by the race keeps its first-stage outcome in `runs`; a continued run's history and
/// evaluations go on from its first stage. The polish then ranks all runs by score as before.
#[allow(clippy::too_many_arguments)]
pub fn fit_de_raced_restarts(
    problem: &FitProblem,
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    restarts: usize,
    race: &RaceOptions,
    polish_opts: &PolishOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<RestartOutcome, InputError> {
    if race.generations > 0 && race.keep == 0 {
        return Err(InputError::new("race_keep", "must be >= 1 when the runs race"));
    }
    if restarts == 0 {
        return Err(InputError::new("restarts", "must be >= 1"));
    }
    if polish_opts.evaluations > 0 && polish_opts.members < 4 {
        return Err(InputError::new("polish_members", format!("must be >= 4, got {}", polish_opts.members)));
    }
    if polish_opts.evaluations > 0
        && polish_opts.runs > 1
        && polish_opts.runs.min(restarts) * polish_opts.first_stage > polish_opts.evaluations
    {
        return Err(InputError::new(
            "polish_first_stage",
            format!(
                "{} runs x {} first-stage rollouts exceed the polish's {}",
                polish_opts.runs.min(restarts),
                polish_opts.first_stage,
                polish_opts.evaluations
            ),
        ));
    }
    let raced = race.cuts(restarts, opts.generations);
    let first_generations = if raced { race.generations } else { opts.generations };
    let mut runs: Vec<FitOutcome> = Vec::with_capacity(restarts);
    let mut stopped = false;
    for r in 0..restarts {
        let o = DeOptions { seed: restart_seed(opts.seed, r), generations: first_generations, ..*opts };
        let before = runs.iter().map(|f| f.best.score).fold(f64::NEG_INFINITY, f64::max);
        let offset = r * (first_generations + 1);
        let mut inner = |g: usize, best: f64| {
            let go = progress(offset + g, before.max(best));
            stopped |= !go;
            go
        };
        runs.push(fit_de_init(problem, lower, upper, &o, race.latin_hypercube, &mut inner)?);
        if stopped {
            break;
        }
    }
    if raced && !stopped {
        let mut order: Vec<usize> = (0..runs.len()).collect();
        order.sort_by(|&a, &b| runs[b].best.score.total_cmp(&runs[a].best.score));
        order.truncate(race.keep);
        // The continued runs in restart order (the order does not change what each one does).
        order.sort_unstable();
        let rest = opts.generations - race.generations;
        let mut off = restarts * (first_generations + 1);
        for &r in &order {
            let o = DeOptions { seed: race_seed(opts.seed, r), generations: rest, ..*opts };
            let before = runs.iter().map(|f| f.best.score).fold(f64::NEG_INFINITY, f64::max);
            let mut inner = |g: usize, best: f64| {
                // g = 0 is the continued run's start, already reported as its first stage's end
                let go = if g == 0 { true } else { progress(off + g - 1, before.max(best)) };
                stopped |= !go;
                go
            };
            let start = DeStart::Evaluated(runs[r].population.clone(), runs[r].population_evals.clone());
            let mut eval_all =
                |xs: &[Vec<f64>]| -> Vec<Evaluation> { xs.par_iter().map(|x| problem.evaluate(x)).collect() };
            let d = de_maximize_from(lower, upper, &o, start, &mut eval_all, &|e: &Evaluation| e.score, &mut inner)?;
            let run = &runs[r];
            let mut history = run.history.clone();
            history.extend_from_slice(&d.history[1..]);
            let evaluations = run.evaluations + d.evaluations;
            runs[r] = FitOutcome { history, evaluations, ..outcome(d) };
            off += rest;
            if stopped {
                break;
            }
        }
    }
    let best = (0..runs.len()).fold(0, |b, i| if runs[i].best.score > runs[b].best.score { i } else { b });
    let offset = race.progress_steps(restarts, opts.generations);
    if polish_opts.evaluations == 0 || stopped {
        let polished = runs[best].clone();
        return Ok(RestartOutcome { runs, best, first_stage_scores: vec![], polished, polish_evaluations: 0 });
    }
    if polish_opts.runs.min(runs.len()) <= 1 {
        let o = DeOptions { seed: restart_seed(opts.seed, restarts), ..*opts };
        let mut inner = |g: usize, best: f64| progress(offset + g, best);
        let polished = polish(problem, &runs[best], lower, upper, &o, polish_opts, &mut inner)?;
        let polish_evaluations = polished.evaluations - runs[best].evaluations;
        return Ok(RestartOutcome { runs, best, first_stage_scores: vec![], polished, polish_evaluations });
    }
    // Successive halving: the best `k` runs get a first polish stage each, the best of those the rest.
    let k = polish_opts.runs.min(runs.len());
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| runs[b].best.score.total_cmp(&runs[a].best.score));
    order.truncate(k);
    let first = PolishOptions { evaluations: polish_opts.first_stage, ..*polish_opts };
    let mut first_stage_scores = vec![None; runs.len()];
    let mut staged: Vec<(usize, FitOutcome)> = Vec::with_capacity(k);
    let mut off = offset;
    let mut so_far = f64::NEG_INFINITY;
    for (n, &r) in order.iter().enumerate() {
        let o = DeOptions { seed: restart_seed(opts.seed, restarts + n), ..*opts };
        let mut inner = |g: usize, best: f64| {
            let go = progress(off + g, so_far.max(best));
            stopped |= !go;
            go
        };
        let q = polish(problem, &runs[r], lower, upper, &o, &first, &mut inner)?;
        off += first.progress_steps(1);
        so_far = so_far.max(q.best.score);
        first_stage_scores[r] = Some(q.best.score);
        staged.push((r, q));
        if stopped {
            break;
        }
    }
    let w = (0..staged.len()).fold(0, |b, i| if staged[i].1.best.score > staged[b].1.best.score { i } else { b });
    let spent: usize = staged.iter().map(|(r, q)| q.evaluations - runs[*r].evaluations).sum();
    let (best, start) = staged.swap_remove(w);
    let rest = polish_opts.evaluations - k * polish_opts.first_stage;
    let polished = if rest > 0 && !stopped {
        let o = DeOptions { seed: restart_seed(opts.seed, restarts + k), ..*opts };
        let second = PolishOptions { evaluations: rest, ..*polish_opts };
        let mut inner = |g: usize, b: f64| progress(off + g, so_far.max(b));
        polish(problem, &start, lower, upper, &o, &second, &mut inner)?
    } else {
        start.clone()
    };
    let polish_evaluations = spent + (polished.evaluations - start.evaluations);
    Ok(RestartOutcome { runs, best, first_stage_scores, polished, polish_evaluations })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::SampledSignal;

    /// The self-made problem's true parameters (T_o, t_o, T_c, t_c, s_gg, s_hg) and the bounds the
    /// tests search within.
    const X_TRUE: [f64; 6] = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
    const LO: [f64; 6] = [3.45e-5, 0.0004, 2.71e-5, 0.015, 0.0, 0.0];
    const HI: [f64; 6] = [5.85e-5, 0.010, 5.49e-5, 0.035, 1.0, 0.2];

    /// A trial generated by the model itself from known parameters.
    fn self_generated(x_true: &[f64]) -> FitProblem {
        let model = Model::preset("litoria-caerulea").unwrap();
        let rate = 1000.0;
        let gg: Vec<f64> = (0..300).map(|k| if (10..30).contains(&k) { 1.0 } else { 0.0 }).collect();
        let hg: Vec<f64> = (0..300).map(|k| if (80..160).contains(&k) { 1.0 } else { 0.0 }).collect();
        let exc = vec![
            ExcitationSource::Sampled(SampledSignal::new("gg", -0.02, rate, gg).unwrap()),
            ExcitationSource::Sampled(SampledSignal::new("hg", -0.02, rate, hg).unwrap()),
        ];
        let time_s: Vec<f64> = (0..30).map(|k| -0.02 + k as f64 / 120.0).collect();
        let blank = Observed { time_s: time_s.clone(), series: std::array::from_fn(|_| vec![0.0; 30]) };
        let mut p = FitProblem::new(model.clone(), exc.clone(), blank).unwrap();
        let traj = p.simulate(x_true).unwrap();
        let series = p.simulated_series(&traj);
        p = FitProblem::new(model, exc, Observed { time_s, series }).unwrap();
        p
    }

    #[test]
    fn true_parameters_score_perfectly() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let e = p.evaluate(&x);
        for k in 0..5 {
            assert!((e.r2[k].unwrap() - 1.0).abs() < 1e-12, "{k}: {:?}", e.r2[k]);
            assert!(e.rmse[k].unwrap() < 1e-12);
        }
    }

    #[test]
    fn fit_is_deterministic_for_a_seed() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let lo = LO;
        let hi = HI;
        let opts = DeOptions { population: 8, generations: 3, seed: 7, ..DeOptions::default() };
        let a = fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap();
        let b = fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.evaluations, 8 * 4);
        assert!(a.history.windows(2).all(|w| w[1] >= w[0]), "elitist DE never loses its best");
    }

    #[test]
    fn restarts_keep_the_best_run_and_restart_zero_is_the_plain_run() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let lo = LO;
        let hi = HI;
        let opts = DeOptions { population: 4, generations: 1, seed: 11, ..DeOptions::default() };
        let mut calls = vec![];
        let r = fit_de_restarts(&p, &lo, &hi, &opts, 3, &PolishOptions::default(), &mut |g, _| {
            calls.push(g);
            true
        })
        .unwrap();
        assert_eq!(r.runs.len(), 3);
        assert_eq!(r.runs[0], fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap());
        let o2 = DeOptions { seed: restart_seed(11, 2), ..opts };
        assert_eq!(r.runs[2], fit_de(&p, &lo, &hi, &o2, &mut |_, _| true).unwrap());
        let top = r.runs.iter().map(|f| f.best.score).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(r.best_run().best.score, top);
        assert_eq!(r.evaluations(), 3 * 4 * 2);
        assert_eq!(calls, (0..6).collect::<Vec<_>>(), "progress counts generations over all restarts");
        assert_eq!(r.best_run(), &r.runs[r.best], "no polish asked for");
        assert!(fit_de_restarts(&p, &lo, &hi, &opts, 0, &PolishOptions::default(), &mut |_, _| true).is_err());
        let po = PolishOptions { evaluations: 24, members: 8, strategy: None, ..PolishOptions::default() };
        let q = fit_de_restarts(&p, &lo, &hi, &opts, 3, &po, &mut |_, _| true).unwrap();
        assert!(q.best_run().best.score >= q.runs[q.best].best.score, "the polish never loses");
        assert_eq!(q.evaluations(), 3 * 4 * 2 + 24);
    }

    #[test]
    fn a_race_continues_only_the_best_runs_and_without_a_cut_is_the_plain_restarts() {
        // Small (each rollout is a whole strike, slow in a debug build): 3 runs of 5 x 3 generations.
        let p = self_generated(&X_TRUE);
        let (lo, hi) = (LO, HI);
        let opts = DeOptions {
            population: 5,
            generations: 3,
            seed: 3,
            strategy: DeStrategy::Best1Bin,
            ..DeOptions::default()
        };
        let po = PolishOptions { evaluations: 8, members: 4, strategy: None, ..PolishOptions::default() };
        let plain = fit_de_restarts(&p, &lo, &hi, &opts, 3, &po, &mut |_, _| true).unwrap();
        for no_cut in [
            RaceOptions { generations: 1, keep: 3, ..RaceOptions::default() },
            RaceOptions { generations: 3, keep: 1, ..RaceOptions::default() },
        ] {
            assert!(!no_cut.cuts(3, 3) && !RaceOptions::default().cuts(3, 3));
            let q = fit_de_raced_restarts(&p, &lo, &hi, &opts, 3, &no_cut, &po, &mut |_, _| true).unwrap();
            assert_eq!(q, plain, "{no_cut:?}");
        }
        let race = RaceOptions { generations: 1, keep: 1, ..RaceOptions::default() };
        let mut calls = vec![];
        let q = fit_de_raced_restarts(&p, &lo, &hi, &opts, 3, &race, &PolishOptions::default(), &mut |g, _| {
            calls.push(g);
            true
        })
        .unwrap();
        assert_eq!(q.evaluations(), race.evaluations(3, 3, 5));
        assert_eq!(q.evaluations(), 5 * (3 * 2 + 2));
        assert_eq!(calls, (0..race.progress_steps(3, 3)).collect::<Vec<_>>(), "one progress call per generation");
        // Every run's first stage is the plain run of 1 generation; the best of them goes on.
        let first: Vec<FitOutcome> = (0..3)
            .map(|r| {
                let o = DeOptions { seed: restart_seed(3, r), generations: 1, ..opts };
                fit_de(&p, &lo, &hi, &o, &mut |_, _| true).unwrap()
            })
            .collect();
        let top = (0..3).fold(0, |b, i| if first[i].best.score > first[b].best.score { i } else { b });
        for (r, (run, f)) in q.runs.iter().zip(&first).enumerate() {
            if r == top {
                assert_eq!(run.history.len(), 4, "run {r} continued to 3 generations");
                assert_eq!(run.history[..2], f.history[..], "run {r} goes on from its first stage");
                assert_eq!(run.evaluations, 5 * 4);
                assert!(run.best.score >= f.best.score);
            } else {
                assert_eq!(run, f, "run {r} was cut after its first stage");
            }
        }
        let bad = RaceOptions { generations: 1, keep: 0, ..RaceOptions::default() };
        assert!(fit_de_raced_restarts(&p, &lo, &hi, &opts, 3, &bad, &po, &mut |_, _| true).is_err());
    }

    #[test]
    fn a_latin_hypercube_start_puts_one_member_in_each_stratum_of_every_parameter() {
        let p = self_generated(&X_TRUE);
        let (lo, hi) = (LO, HI);
        let opts = DeOptions { population: 16, generations: 0, seed: 9, ..DeOptions::default() };
        let a = fit_de_init(&p, &lo, &hi, &opts, true, &mut |_, _| true).unwrap();
        assert_eq!(a, fit_de_init(&p, &lo, &hi, &opts, true, &mut |_, _| true).unwrap(), "deterministic");
        assert_eq!(a.population.len(), 16);
        for i in 0..6 {
            let mut strata: Vec<usize> = a
                .population
                .iter()
                .map(|x| {
                    assert!(x[i] >= lo[i] && x[i] <= hi[i]);
                    (((x[i] - lo[i]) / (hi[i] - lo[i])) * 16.0).floor().min(15.0) as usize
                })
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..16).collect::<Vec<_>>(), "parameter {i}");
        }
        let u = fit_de_init(&p, &lo, &hi, &opts, false, &mut |_, _| true).unwrap();
        assert_eq!(u, fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap(), "false: the uniform start");
        assert_ne!(u.population, a.population);
    }

    #[test]
    fn best1bin_with_dither_is_deterministic_and_rand1bin_without_dither_is_unchanged() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let lo = LO;
        let hi = HI;
        let best = DeOptions {
            population: 8,
            generations: 3,
            seed: 7,
            mutation: 0.5,
            mutation_max: 1.0,
            crossover: 0.7,
            strategy: DeStrategy::Best1Bin,
        };
        let a = fit_de(&p, &lo, &hi, &best, &mut |_, _| true).unwrap();
        assert_eq!(a, fit_de(&p, &lo, &hi, &best, &mut |_, _| true).unwrap());
        assert!(a.history.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(a.population.len(), 8);
        assert!(a.population.iter().all(|m| (0..6).all(|j| lo[j] <= m[j] && m[j] <= hi[j])));
        let fixed = DeOptions { mutation_max: 0.5, ..best };
        assert_ne!(a, fit_de(&p, &lo, &hi, &fixed, &mut |_, _| true).unwrap(), "the dither draws F");
        // The plain constructor is rand/1/bin with a fixed F, as DeOptions was before dithering.
        let r = DeOptions::rand1bin(8, 3, 7, 0.7, 0.9);
        assert_eq!(r, DeOptions { population: 8, generations: 3, seed: 7, ..DeOptions::default() });
        let bad = DeOptions { mutation_max: 0.4, ..best };
        assert!(fit_de(&p, &lo, &hi, &bad, &mut |_, _| true).unwrap_err().to_string().contains("dither"));
    }

    #[test]
    fn polish_continues_the_best_members_and_never_loses() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let lo = LO;
        let hi = HI;
        let opts = DeOptions {
            population: 12,
            generations: 2,
            seed: 3,
            mutation: 0.5,
            mutation_max: 1.0,
            crossover: 0.7,
            strategy: DeStrategy::Best1Bin,
        };
        let run = fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap();
        let po = PolishOptions { evaluations: 20, members: 5, strategy: None, ..PolishOptions::default() };
        let mut calls = 0;
        let q = polish(&p, &run, &lo, &hi, &opts, &po, &mut |_, _| {
            calls += 1;
            true
        })
        .unwrap();
        assert_eq!(q.population.len(), 5, "the best 5 members continue");
        assert_eq!(q.evaluations, run.evaluations + 20, "4 generations of 5");
        assert_eq!(q.history.len(), run.history.len() + 4);
        assert_eq!(calls, 5);
        assert!(q.best.score >= run.best.score);
        assert!(q.history.windows(2).all(|w| w[1] >= w[0]));
        // Its start is the run's best members: their worst is no better than any member dropped.
        let mut s: Vec<f64> = run.population_evals.iter().map(|e| e.score).collect();
        s.sort_by(|a, b| b.total_cmp(a));
        assert!(q.population_evals.iter().all(|e| e.score >= s[4]));
        let few = PolishOptions { evaluations: 20, members: 3, strategy: None, ..PolishOptions::default() };
        assert!(polish(&p, &run, &lo, &hi, &opts, &few, &mut |_, _| true).is_err());
        assert!(fit_de_restarts(&p, &lo, &hi, &opts, 1, &few, &mut |_, _| true).is_err());
    }

    #[test]
    fn current_to_pbest_is_deterministic_elitist_within_bounds_and_leaves_best1bin_alone() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let lo = LO;
        let hi = HI;
        let opts = DeOptions {
            population: 8,
            generations: 6,
            seed: 5,
            mutation: 0.5,
            mutation_max: 0.5,
            crossover: 0.5,
            strategy: DeStrategy::CurrentToPBest1Bin,
        };
        let a = fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap();
        assert_eq!(a, fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap());
        assert_eq!(a.evaluations, 8 * 7);
        assert!(a.history.windows(2).all(|w| w[1] >= w[0]), "elitist");
        assert!(a.history[6] > a.history[0], "it climbs on the self-made problem");
        assert!(a.population.iter().all(|m| (0..6).all(|j| lo[j] <= m[j] && m[j] <= hi[j])));
        // Its uniform start is the other strategies' (same seed), the trials are its own.
        let b = fit_de(&p, &lo, &hi, &DeOptions { strategy: DeStrategy::Best1Bin, ..opts }, &mut |_, _| true).unwrap();
        assert_eq!(a.history[0], b.history[0]);
        assert_ne!(a.population, b.population);
        // A polish may use it while the runs stay best/1/bin: the runs are unchanged.
        let best = DeOptions { strategy: DeStrategy::Best1Bin, ..opts };
        let po = PolishOptions {
            evaluations: 40,
            members: 5,
            strategy: Some(DeStrategy::CurrentToPBest1Bin),
            ..PolishOptions::default()
        };
        let q = fit_de_restarts(&p, &lo, &hi, &best, 2, &po, &mut |_, _| true).unwrap();
        let plain = fit_de_restarts(&p, &lo, &hi, &best, 2, &PolishOptions::default(), &mut |_, _| true).unwrap();
        assert_eq!(q.runs, plain.runs);
        assert!(q.best_run().best.score >= q.runs[q.best].best.score);
        let r = fit_de_restarts(&p, &lo, &hi, &best, 2, &PolishOptions { strategy: None, ..po }, &mut |_, _| true);
        assert_ne!(q.polished, r.unwrap().polished, "the polish's strategy is used");
    }

    #[test]
    fn a_polish_of_several_runs_continues_the_best_after_its_first_stage() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let lo = LO;
        let hi = HI;
        let opts = DeOptions {
            population: 8,
            generations: 2,
            seed: 9,
            mutation: 0.5,
            mutation_max: 1.0,
            crossover: 0.7,
            strategy: DeStrategy::Best1Bin,
        };
        let po = PolishOptions {
            evaluations: 40,
            members: 4,
            strategy: Some(DeStrategy::CurrentToPBest1Bin),
            runs: 2,
            first_stage: 12,
        };
        let mut calls = 0;
        let q = fit_de_restarts(&p, &lo, &hi, &opts, 3, &po, &mut |_, _| {
            calls += 1;
            true
        })
        .unwrap();
        assert_eq!(q, fit_de_restarts(&p, &lo, &hi, &opts, 3, &po, &mut |_, _| true).unwrap(), "deterministic");
        assert_eq!(q.evaluations(), 3 * 8 * 3 + 40, "2 first stages of 12, then 16");
        assert_eq!(calls, 3 * 3 + po.progress_steps(3));
        assert_eq!(po.progress_steps(3), 2 * 4 + 5);
        // The two best runs got a first stage, the other none; the winner of it continued.
        let mut by_score: Vec<usize> = (0..3).collect();
        by_score.sort_by(|&a, &b| q.runs[b].best.score.total_cmp(&q.runs[a].best.score));
        assert!(q.first_stage_scores[by_score[2]].is_none());
        let staged: Vec<f64> = by_score[..2].iter().map(|&r| q.first_stage_scores[r].unwrap()).collect();
        assert_eq!(q.first_stage_scores[q.best], Some(staged[0].max(staged[1])));
        // The first stage of the best run is the single-run polish of it for 12 rollouts.
        let one = PolishOptions { evaluations: 12, runs: 1, ..po };
        let single = fit_de_restarts(&p, &lo, &hi, &opts, 3, &one, &mut |_, _| true).unwrap();
        assert_eq!(q.first_stage_scores[by_score[0]], Some(single.best_run().best.score));
        assert!(q.best_run().best.score >= staged[0].max(staged[1]), "the second stage never loses");
        assert!(q.best_run().history.windows(2).all(|w| w[1] >= w[0]));
        let over = PolishOptions { first_stage: 24, ..po };
        let e = fit_de_restarts(&p, &lo, &hi, &opts, 3, &over, &mut |_, _| true).unwrap_err();
        assert!(e.to_string().contains("polish_first_stage"), "{e}");
    }

    #[test]
    fn bad_bounds_are_rejected() {
        let x = X_TRUE;
        let p = self_generated(&x);
        let e = fit_de(&p, &[0.0; 5], &[1.0; 5], &DeOptions::default(), &mut |_, _| true).unwrap_err();
        assert!(e.to_string().contains("bounds"));
    }
}
