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
}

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
    let best_of = |s: &[f64]| (0..s.len()).fold(0, |b, i| if s[i] > s[b] { i } else { b });
    let mut history = vec![scores[best_of(&scores)]];
    for generation in 1..=opts.generations {
        if !progress(generation - 1, history[history.len() - 1]) {
            break;
        }
        let f = if opts.mutation_max > opts.mutation {
            opts.mutation + rng.random::<f64>() * (opts.mutation_max - opts.mutation)
        } else {
            opts.mutation
        };
        let best = best_of(&scores);
        // Draw every trial vector first (sequential RNG), then evaluate them together.
        let trials: Vec<Vec<f64>> = (0..np)
            .map(|i| {
                let pick = |rng: &mut ChaCha8Rng, not: &[usize]| loop {
                    let k = rng.random_range(0..np);
                    if !not.contains(&k) {
                        break k;
                    }
                };
                let (a, b, c) = match opts.strategy {
                    DeStrategy::Rand1Bin => {
                        let a = pick(&mut rng, &[i]);
                        let b = pick(&mut rng, &[i, a]);
                        (a, b, pick(&mut rng, &[i, a, b]))
                    }
                    DeStrategy::Best1Bin => {
                        let b = pick(&mut rng, &[i, best]);
                        (best, b, pick(&mut rng, &[i, best, b]))
                    }
                };
                let forced = rng.random_range(0..d);
                (0..d)
                    .map(|j| {
                        if j == forced || rng.random::<f64>() < opts.crossover {
                            let v = pop[a][j] + f * (pop[b][j] - pop[c][j]);
                            // Bounce back inside the bounds, between the base and the violated bound.
                            if v < lower[j] {
                                lower[j] + rng.random::<f64>() * (pop[a][j] - lower[j])
                            } else if v > upper[j] {
                                upper[j] - rng.random::<f64>() * (upper[j] - pop[a][j])
                            } else {
                                v
                            }
                        } else {
                            pop[i][j]
                        }
                    })
                    .collect()
            })
            .collect();
        let trial_evals: Vec<E> = evaluate_all(&trials);
        n_evals += np;
        for (i, (x, e)) in trials.into_iter().zip(trial_evals).enumerate() {
            let s = score(&e);
            if s >= scores[i] {
                pop[i] = x;
                evals[i] = e;
                scores[i] = s;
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

/// Maximize `problem.evaluate` within `[lower, upper]` by differential evolution. `progress`
/// is called after each generation with (generation, best score) and may return false to stop.
pub fn fit_de(
    problem: &FitProblem,
    lower: &[f64],
    upper: &[f64],
    opts: &DeOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<FitOutcome, InputError> {
    let d = problem.n_params();
    check_de(d, lower, upper, opts)?;
    let mut eval_all = |xs: &[Vec<f64>]| -> Vec<Evaluation> { xs.par_iter().map(|x| problem.evaluate(x)).collect() };
    let o = de_maximize(lower, upper, opts, &mut eval_all, &|e: &Evaluation| e.score, progress)?;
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
    /// The run with the highest score (the first of equals).
    pub best: usize,
    /// The best run after [`polish`] (its history continues with the polish's iterations,
    /// its evaluations include them); the best run itself when there was no polish.
    pub polished: FitOutcome,
}

impl RestartOutcome {
    pub fn best_run(&self) -> &FitOutcome {
        &self.polished
    }
    pub fn evaluations(&self) -> usize {
        self.runs.iter().map(|r| r.evaluations).sum::<usize>() + self.polished.evaluations
            - self.runs[self.best].evaluations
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
}

impl Default for PolishOptions {
    fn default() -> Self {
        Self { evaluations: 0, members: 8 }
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
    let o = DeOptions { generations: polish.evaluations / members, ..*opts };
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
    if restarts == 0 {
        return Err(InputError::new("restarts", "must be >= 1"));
    }
    if polish_opts.evaluations > 0 && polish_opts.members < 4 {
        return Err(InputError::new("polish_members", format!("must be >= 4, got {}", polish_opts.members)));
    }
    let mut runs: Vec<FitOutcome> = Vec::with_capacity(restarts);
    let mut stopped = false;
    for r in 0..restarts {
        let o = DeOptions { seed: restart_seed(opts.seed, r), ..*opts };
        let before = runs.iter().map(|f| f.best.score).fold(f64::NEG_INFINITY, f64::max);
        let offset = r * (opts.generations + 1);
        let mut inner = |g: usize, best: f64| {
            let go = progress(offset + g, before.max(best));
            stopped |= !go;
            go
        };
        runs.push(fit_de(problem, lower, upper, &o, &mut inner)?);
        if stopped {
            break;
        }
    }
    let best = (0..runs.len()).fold(0, |b, i| if runs[i].best.score > runs[b].best.score { i } else { b });
    let polished = if polish_opts.evaluations > 0 && !stopped {
        let o = DeOptions { seed: restart_seed(opts.seed, restarts), ..*opts };
        let offset = restarts * (opts.generations + 1);
        let mut inner = |g: usize, best: f64| progress(offset + g, best);
        polish(problem, &runs[best], lower, upper, &o, polish_opts, &mut inner)?
    } else {
        runs[best].clone()
    };
    Ok(RestartOutcome { runs, best, polished })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::SampledSignal;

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
        let x = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
        let p = self_generated(&x);
        let e = p.evaluate(&x);
        for k in 0..5 {
            assert!((e.r2[k].unwrap() - 1.0).abs() < 1e-12, "{k}: {:?}", e.r2[k]);
            assert!(e.rmse[k].unwrap() < 1e-12);
        }
    }

    #[test]
    fn fit_is_deterministic_for_a_seed() {
        let x = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
        let p = self_generated(&x);
        let lo = [3.45e-5, 0.0004, 2.71e-5, 0.015, 0.0, 0.0];
        let hi = [5.85e-5, 0.010, 5.49e-5, 0.035, 1.0, 0.2];
        let opts = DeOptions { population: 8, generations: 3, seed: 7, ..DeOptions::default() };
        let a = fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap();
        let b = fit_de(&p, &lo, &hi, &opts, &mut |_, _| true).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.evaluations, 8 * 4);
        assert!(a.history.windows(2).all(|w| w[1] >= w[0]), "elitist DE never loses its best");
    }

    #[test]
    fn restarts_keep_the_best_run_and_restart_zero_is_the_plain_run() {
        let x = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
        let p = self_generated(&x);
        let lo = [3.45e-5, 0.0004, 2.71e-5, 0.015, 0.0, 0.0];
        let hi = [5.85e-5, 0.010, 5.49e-5, 0.035, 1.0, 0.2];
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
        let po = PolishOptions { evaluations: 24, members: 8 };
        let q = fit_de_restarts(&p, &lo, &hi, &opts, 3, &po, &mut |_, _| true).unwrap();
        assert!(q.best_run().best.score >= q.runs[q.best].best.score, "the polish never loses");
        assert_eq!(q.evaluations(), 3 * 4 * 2 + 24);
    }

    #[test]
    fn best1bin_with_dither_is_deterministic_and_rand1bin_without_dither_is_unchanged() {
        let x = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
        let p = self_generated(&x);
        let lo = [3.45e-5, 0.0004, 2.71e-5, 0.015, 0.0, 0.0];
        let hi = [5.85e-5, 0.010, 5.49e-5, 0.035, 1.0, 0.2];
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
        let x = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
        let p = self_generated(&x);
        let lo = [3.45e-5, 0.0004, 2.71e-5, 0.015, 0.0, 0.0];
        let hi = [5.85e-5, 0.010, 5.49e-5, 0.035, 1.0, 0.2];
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
        let po = PolishOptions { evaluations: 20, members: 5 };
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
        let few = PolishOptions { evaluations: 20, members: 3 };
        assert!(polish(&p, &run, &lo, &hi, &opts, &few, &mut |_, _| true).is_err());
        assert!(fit_de_restarts(&p, &lo, &hi, &opts, 1, &few, &mut |_, _| true).is_err());
    }

    #[test]
    fn bad_bounds_are_rejected() {
        let x = [4.65e-5, 0.002, 4.1e-5, 0.03, 0.2, 0.05];
        let p = self_generated(&x);
        let e = fit_de(&p, &[0.0; 5], &[1.0; 5], &DeOptions::default(), &mut |_, _| true).unwrap_err();
        assert!(e.to_string().contains("bounds"));
    }
}
