//! Trajectory optimization: the best open-loop control of one tracking episode.
//!
//! The controls are free-form open-loop profiles of the three actions (jaw torque, GG and HG
//! excitation, in the environment's normalized action space): per channel `knots` free knots,
//! each a time (a fraction of the episode, in [0, 1]) and a value within the channel's bounds;
//! the profile runs linearly through the knots in time order and holds the first and last value
//! before and after them. Every action so lies within the bounds (and the action box), and knots
//! that come close in time make a step: the paper's torque pulses are such profiles, a smooth EMG
//! envelope another. The parameter vector is channel-major, per channel `[t_0.., v_0..]`.
//!
//! The objective is the episode return of the tracking environment itself: every candidate is
//! rolled out through [`EnvBatch::step`], the same Rust step, reward and action mapping the
//! learned controllers meet. A whole differential-evolution population is one batch of
//! environments stepped in parallel; the batch is bit-identical on any number of threads and all
//! random numbers are drawn on one thread ([`crate::fit::de_maximize`]), so a seed gives the
//! same controls everywhere. A candidate whose rollout diverges scores [`DIVERGED_SCORE`]: the
//! environment ends a diverged episode early, which would otherwise save it the later costs.
//!
//! **Residual mode** ([`TrajoptProblem::with_base`]): given a base action sequence (e.g. the
//! open-loop EMG fit's inputs, in the env's normalized or raw action space), the knot profiles
//! are residuals added to it: the action of step k in channel c is `base[k][c] + r_c(t_k) · w_c`
//! (`w_c` the width of the channel's action box, the knot values fractions of it within
//! `[lower, upper]`), clipped to the box; where the residual is exactly zero the base action
//! passes unchanged, so the zero residual replays the base to the bit. Every restart's initial
//! population holds the zero residual and DE's selection is elitist, so the optimized return is
//! never below the base's.

use crate::batch::{ActionMode, EnvBatch, EpisodeSpec, Task, ACTION_LEN};
use crate::error::{Error, InputError};
use crate::fit::{de_maximize_from, restart_seed, DeOptions, DeStart, DIVERGED_SCORE};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// The actions of knot vector `x` (channel-major; per channel `knots` times in [0, 1] then
/// `knots` values) over `n_steps` control steps: step k sits at time `k / (n_steps − 1)`; knots
/// are taken in time order (ties in index order, the later one wins: a step).
pub fn knot_actions(x: &[f64], knots: usize, n_steps: usize) -> Vec<[f32; ACTION_LEN]> {
    knot_profile(x, knots, n_steps).into_iter().map(|v| v.map(|c| c as f32)).collect()
}

/// The profile values of knot vector `x` per control step (as [`knot_actions`], in f64).
pub fn knot_profile(x: &[f64], knots: usize, n_steps: usize) -> Vec<[f64; ACTION_LEN]> {
    debug_assert!(knots >= 1 && x.len() == 2 * ACTION_LEN * knots);
    let span = (n_steps.max(2) - 1) as f64;
    let sorted: Vec<Vec<(f64, f64)>> = (0..ACTION_LEN)
        .map(|c| {
            let base = 2 * knots * c;
            let mut k: Vec<(f64, f64)> = (0..knots).map(|j| (x[base + j], x[base + knots + j])).collect();
            k.sort_by(|a, b| a.0.total_cmp(&b.0));
            k
        })
        .collect();
    (0..n_steps)
        .map(|k| {
            let t = k as f64 / span;
            std::array::from_fn(|c| {
                let ks = &sorted[c];
                // The last knot at or before t, and the next one.
                let i = ks.partition_point(|p| p.0 <= t);
                if i == 0 {
                    ks[0].1
                } else if i == ks.len() {
                    ks[ks.len() - 1].1
                } else {
                    let ((ta, va), (tb, vb)) = (ks[i - 1], ks[i]);
                    va + (t - ta) / (tb - ta) * (vb - va)
                }
            })
        })
        .collect()
}

/// The action box of a configuration, per channel `[torque, GG, HG]`: normalized `[-1, 1]`; raw
/// `[-T_max, T_max]`, `[0, e_max]`.
fn action_box(cfg: &crate::batch::EnvConfig) -> ([f64; ACTION_LEN], [f64; ACTION_LEN]) {
    match cfg.action_mode {
        ActionMode::Normalized => ([-1.0; ACTION_LEN], [1.0; ACTION_LEN]),
        ActionMode::Raw => {
            let [g, h] = cfg.max_excitation;
            ([-cfg.max_jaw_torque_n_m, 0.0, 0.0], [cfg.max_jaw_torque_n_m, g, h])
        }
    }
}

/// The f32 interval inside `[lo, hi]`: the smallest f32 >= lo and the largest <= hi (so the
/// env's own clipping of a clipped action is a no-op).
fn inner_f32(lo: f64, hi: f64) -> (f32, f32) {
    let (mut a, mut b) = (lo as f32, hi as f32);
    if (a as f64) < lo {
        a = a.next_up();
    }
    if (b as f64) > hi {
        b = b.next_down();
    }
    (a, b)
}

/// The base's actions plus the residual profile of `x` (fractions of `width`), clipped to the
/// f32 interior of the box; a zero residual leaves the base action as it is.
pub fn residual_actions(
    base: &[[f32; ACTION_LEN]],
    x: &[f64],
    knots: usize,
    width: [f64; ACTION_LEN],
    inner: [(f32, f32); ACTION_LEN],
) -> Vec<[f32; ACTION_LEN]> {
    knot_profile(x, knots, base.len())
        .iter()
        .zip(base)
        .map(|(r, b)| {
            std::array::from_fn(|c| {
                let delta = r[c] * width[c];
                if delta == 0.0 {
                    b[c]
                } else {
                    ((b[c] as f64 + delta) as f32).clamp(inner[c].0, inner[c].1)
                }
            })
        })
        .collect()
}

/// The result of one episode's optimization.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajoptOutcome {
    /// The best knot vector (channel-major).
    pub best_x: Vec<f64>,
    /// Its episode return (the environment's summed reward).
    pub best_return: f64,
    /// Its action per control step (what a policy replays).
    pub actions: Vec<[f32; ACTION_LEN]>,
    /// Best return after each generation of the winning restart.
    pub history: Vec<f64>,
    /// The best return of every restart, in order.
    pub restart_returns: Vec<f64>,
    /// Rollouts over all restarts (and the base's own, in residual mode).
    pub evaluations: usize,
    /// Residual mode: the return of the base itself (the zero residual).
    pub base_return: Option<f64>,
}

/// The optimization problem: a tracking batch (its configuration, plants and references), the
/// reference to track, the knot count and, in residual mode, the base actions.
pub struct TrajoptProblem {
    batch: EnvBatch,
    reference: usize,
    knots: usize,
    n_steps: usize,
    /// Residual mode: the base action per control step.
    base: Option<Vec<[f32; ACTION_LEN]>>,
}

impl TrajoptProblem {
    /// `template`: a tracking-task batch with normalized actions (any size; its configuration and
    /// references are shared, its plants untouched). `knots` >= 1 per channel.
    pub fn new(template: &EnvBatch, reference: usize, knots: usize) -> Result<Self, InputError> {
        if template.config().action_mode != ActionMode::Normalized {
            return Err(InputError::new("action_mode", "trajectory optimization needs action_mode=\"normalized\""));
        }
        Self::build(template, reference, knots, None)
    }

    /// Residual mode: the knot profiles are added to `base` (one action per control step of the
    /// reference, in the template's action space, normalized or raw).
    pub fn with_base(
        template: &EnvBatch,
        reference: usize,
        knots: usize,
        base: Vec<[f32; ACTION_LEN]>,
    ) -> Result<Self, InputError> {
        let p = Self::build(template, reference, knots, None)?;
        if base.len() != p.n_steps {
            return Err(InputError::new(
                "base",
                format!("expected {} actions (one per control step), got {}", p.n_steps, base.len()),
            ));
        }
        if let Some(k) = base.iter().position(|a| a.iter().any(|v| !v.is_finite())) {
            return Err(InputError::new(format!("base[{k}]"), "must be finite"));
        }
        Ok(Self { base: Some(base), ..p })
    }

    fn build(
        template: &EnvBatch,
        reference: usize,
        knots: usize,
        base: Option<Vec<[f32; ACTION_LEN]>>,
    ) -> Result<Self, InputError> {
        if !matches!(template.config().task, Task::Track(_)) {
            return Err(InputError::new("env", "trajectory optimization needs the tracking task (TongueTrack)"));
        }
        if knots < 1 {
            return Err(InputError::new("knots", format!("must be >= 1, got {knots}")));
        }
        let n_steps = template
            .reference(reference)
            .ok_or_else(|| {
                InputError::new(
                    "reference",
                    format!("index {reference} out of range ({} references)", template.n_references()),
                )
            })?
            .n_steps();
        Ok(Self { batch: template.resized(1)?, reference, knots, n_steps, base })
    }

    /// Whether the knots are residuals added to a base.
    pub fn is_residual(&self) -> bool {
        self.base.is_some()
    }

    /// The actions of knot vector `x`: the profile itself, or the base plus it (residual mode).
    pub fn actions(&self, x: &[f64]) -> Vec<[f32; ACTION_LEN]> {
        match &self.base {
            None => knot_actions(x, self.knots, self.n_steps),
            Some(base) => {
                let (lo, hi) = action_box(self.batch.config());
                let width = std::array::from_fn(|c| hi[c] - lo[c]);
                let inner = std::array::from_fn(|c| inner_f32(lo[c], hi[c]));
                residual_actions(base, x, self.knots, width, inner)
            }
        }
    }

    pub fn n_params(&self) -> usize {
        2 * ACTION_LEN * self.knots
    }

    pub fn n_steps(&self) -> usize {
        self.n_steps
    }

    /// The episode return of each knot vector (one environment each, stepped together);
    /// [`DIVERGED_SCORE`] for a rollout that diverged.
    pub fn returns(&mut self, xs: &[Vec<f64>]) -> Result<Vec<f64>, Error> {
        let n = xs.len();
        if n == 0 {
            return Ok(vec![]);
        }
        if let Some(i) = xs.iter().position(|x| x.len() != self.n_params() || x.iter().any(|v| !v.is_finite())) {
            return Err(
                InputError::new(format!("x[{i}]"), format!("expected {} finite knot values", self.n_params())).into()
            );
        }
        if self.batch.n_envs() != n {
            self.batch = self.batch.resized(n)?;
        }
        let (d, w) = (self.batch.obs_len(), self.batch.info_len());
        let diverged_col = self.batch.config().info_names().iter().position(|k| *k == "diverged").expect("track info");
        let mut obs = vec![0.0f32; n * d];
        for i in 0..n {
            let spec = EpisodeSpec::nominal(self.reference);
            self.batch.reset(i, spec, &mut obs[i * d..(i + 1) * d])?;
        }
        let profiles: Vec<Vec<[f32; ACTION_LEN]>> = xs.iter().map(|x| self.actions(x)).collect();
        let mut actions = vec![0.0f32; n * ACTION_LEN];
        let (mut reward, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let mut info = vec![0.0; n * w];
        let mut active = vec![true; n];
        let mut ret = vec![0.0; n];
        let mut diverged = vec![false; n];
        for k in 0..self.n_steps {
            for (i, p) in profiles.iter().enumerate() {
                actions[i * ACTION_LEN..(i + 1) * ACTION_LEN].copy_from_slice(&p[k]);
            }
            self.batch.step(&actions, Some(&active), &mut obs, &mut reward, &mut term, &mut trunc, &mut info)?;
            for i in 0..n {
                if !active[i] {
                    continue;
                }
                // Summed left to right from 0.0, as a Python loop over the steps does.
                ret[i] += reward[i];
                diverged[i] |= info[i * w + diverged_col] != 0.0;
                if term[i] || trunc[i] {
                    active[i] = false;
                }
            }
            if active.iter().all(|a| !a) {
                break;
            }
        }
        Ok((0..n).map(|i| if diverged[i] { DIVERGED_SCORE } else { ret[i] }).collect())
    }

    /// Maximize the episode return over knot vectors within `[lower, upper]` per channel
    /// (`[torque, GG, HG]`, each within [−1, 1]: knot values, or in residual mode fractions of
    /// the channel's action-box width) by differential evolution with `restarts` independent
    /// runs (restart r seeded [`restart_seed`]`(opts.seed, r)`). The initial population is
    /// uniform; in residual mode it is the zero residual plus members with uniform knot times
    /// and values uniform in `init_spread` × `[lower, upper]` (`init_spread` in (0, 1]), so the
    /// search starts around the base and never returns less than it. `progress` gets
    /// (generation over all restarts, best return so far) and may return false to stop.
    pub fn optimize(
        &mut self,
        lower: [f64; ACTION_LEN],
        upper: [f64; ACTION_LEN],
        opts: &DeOptions,
        restarts: usize,
        init_spread: f64,
        progress: &mut dyn FnMut(usize, f64) -> bool,
    ) -> Result<TrajoptOutcome, Error> {
        if restarts == 0 {
            return Err(InputError::new("restarts", "must be >= 1").into());
        }
        if !(init_spread > 0.0 && init_spread <= 1.0) {
            return Err(InputError::new("init_spread", format!("must be in (0, 1], got {init_spread}")).into());
        }
        for c in 0..ACTION_LEN {
            if !(lower[c] >= -1.0 && upper[c] <= 1.0 && lower[c] <= upper[c]) {
                return Err(InputError::new(
                    format!("bounds[{c}]"),
                    format!("need -1 <= lower <= upper <= 1, got [{}, {}]", lower[c], upper[c]),
                )
                .into());
            }
        }
        let kn = self.knots;
        // Per channel: knot times in [0, 1], then knot values within the channel's bounds.
        let is_time = |p: usize| (p % (2 * kn)) < kn;
        let lo: Vec<f64> = (0..self.n_params()).map(|p| if is_time(p) { 0.0 } else { lower[p / (2 * kn)] }).collect();
        let hi: Vec<f64> = (0..self.n_params()).map(|p| if is_time(p) { 1.0 } else { upper[p / (2 * kn)] }).collect();
        let residual = self.is_residual();
        if residual && !(0..ACTION_LEN).all(|c| lower[c] <= 0.0 && upper[c] >= 0.0) {
            return Err(InputError::new("bounds", "residual bounds must contain 0 (the base itself)").into());
        }
        let np = opts.population;
        let mut initial = |rng: &mut ChaCha8Rng| -> Vec<Vec<f64>> {
            (0..np)
                .map(|m| {
                    (0..lo.len())
                        .map(|p| {
                            let (a, b) = if is_time(p) || !residual {
                                (lo[p], hi[p])
                            } else if m == 0 {
                                (0.0, 0.0)
                            } else {
                                (init_spread * lo[p], init_spread * hi[p])
                            };
                            let u = rng.random::<f64>();
                            if m == 0 && residual && is_time(p) {
                                (p % kn) as f64 / (kn.max(2) - 1) as f64
                            } else {
                                a + u * (b - a)
                            }
                        })
                        .collect()
                })
                .collect()
        };
        let base_return = if residual { Some(self.returns(&[vec![0.0; self.n_params()]])?[0]) } else { None };
        let mut best: Option<(Vec<f64>, f64, Vec<f64>)> = None;
        let mut restart_returns = Vec::with_capacity(restarts);
        let mut evaluations = usize::from(residual);
        let mut failure: Option<Error> = None;
        let mut stopped = false;
        for r in 0..restarts {
            let o = DeOptions { seed: restart_seed(opts.seed, r), ..*opts };
            let so_far = best.as_ref().map_or(f64::NEG_INFINITY, |b| b.1);
            let offset = r * (opts.generations + 1);
            let mut eval_all = |xs: &[Vec<f64>]| -> Vec<f64> {
                if failure.is_some() {
                    return vec![DIVERGED_SCORE; xs.len()];
                }
                match self.returns(xs) {
                    Ok(v) => v,
                    Err(e) => {
                        failure = Some(e);
                        vec![DIVERGED_SCORE; xs.len()]
                    }
                }
            };
            let mut inner = |g: usize, b: f64| {
                let go = progress(offset + g, so_far.max(b));
                stopped |= !go;
                go
            };
            let out =
                de_maximize_from(&lo, &hi, &o, DeStart::Drawn(&mut initial), &mut eval_all, &|s: &f64| *s, &mut inner)?;
            if let Some(e) = failure.take() {
                return Err(e);
            }
            evaluations += out.evaluations;
            restart_returns.push(out.best);
            if best.as_ref().is_none_or(|b| out.best > b.1) {
                best = Some((out.best_x, out.best, out.history));
            }
            if stopped {
                break;
            }
        }
        let (best_x, best_return, history) = best.expect("at least one restart");
        let actions = self.actions(&best_x);
        Ok(TrajoptOutcome { best_x, best_return, actions, history, restart_returns, evaluations, base_return })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::{EnvConfig, Reference, TrackTask};
    use crate::model::Model;

    fn track_batch(targets: Vec<[f64; 5]>) -> EnvBatch {
        let cfg = EnvConfig {
            physics_dt_s: 1e-4,
            n_substeps: 10,
            action_mode: ActionMode::Normalized,
            max_jaw_torque_n_m: 1e-4,
            max_excitation: [1.0, 1.0],
            max_speed_rad_s: 1e4,
            task: Task::Track(TrackTask {
                tongue_weight: 1.0,
                jaw_weight: 1.0,
                gape_weight: 1.0,
                effort_weight: 0.01,
                torque_weight: 0.01,
                lookahead_steps: vec![10],
                terminate_at_end: false,
            }),
        };
        let model = Model::preset("mallett-2001").unwrap();
        let reference = Reference { start_time_s: 0.0, targets, model: 0 };
        EnvBatch::new(cfg, vec![model], vec![reference], 1, None).unwrap()
    }

    /// The reference: the passive plant's own path under a constant action (so that action's
    /// knot vector scores the best possible tracking return, minus only its effort costs).
    fn reachable_reference(action: [f32; 3], n_steps: usize) -> Vec<[f64; 5]> {
        let mut b = track_batch(vec![[0.0; 5]; n_steps + 1]);
        let (d, w) = (b.obs_len(), b.info_len());
        let mut obs = vec![0.0f32; d];
        let spec = EpisodeSpec::nominal(0);
        b.reset(0, spec, &mut obs).unwrap();
        // gape, jaw tip x, y, tongue tip x, y from the observation layout.
        let l = b.obs_layout();
        let ix = ["gape", "jaw_tip_x", "jaw_tip_y", "tongue_tip_x", "tongue_tip_y"]
            .map(|k| l.iter().position(|e| e.0 == k).unwrap());
        let at = |o: &[f32]| -> [f64; 5] { ix.map(|j| o[j] as f64) };
        let mut out = vec![at(&obs)];
        let (mut r, mut te, mut tr, mut info) = (vec![0.0], vec![false], vec![false], vec![0.0; w]);
        for _ in 0..n_steps {
            b.step(&action, None, &mut obs, &mut r, &mut te, &mut tr, &mut info).unwrap();
            out.push(at(&obs));
        }
        out
    }

    #[test]
    fn knot_actions_run_linearly_through_the_knots_in_time_order_and_hold_outside() {
        // 5 steps at t = 0, 0.25, 0.5, 0.75, 1. Torque: knots (0.75, 1) and (0.25, -1) given out
        // of order; GG: one knot, constant; HG: two knots at the same time, a step.
        let x = [0.75, 0.25, 1.0, -1.0, 0.5, 0.5, 0.3, 0.3, 0.5, 0.5, -1.0, 1.0];
        let a = knot_actions(&x, 2, 5);
        assert_eq!(a.len(), 5);
        assert_eq!(a.iter().map(|r| r[0]).collect::<Vec<_>>(), vec![-1.0, -1.0, 0.0, 1.0, 1.0]);
        assert!(a.iter().all(|r| r[1] == 0.3));
        assert_eq!(a.iter().map(|r| r[2]).collect::<Vec<_>>(), vec![-1.0, -1.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn returns_equal_the_summed_rewards_of_the_same_batch_stepped_by_hand() {
        let n_steps = 30;
        let b = track_batch(reachable_reference([0.0, -1.0, -1.0], n_steps));
        let mut p = TrajoptProblem::new(&b, 0, 2).unwrap();
        let x: Vec<f64> = (0..12).map(|i| ((i * 7) % 5) as f64 / 4.0).collect();
        let got = p.returns(std::slice::from_ref(&x)).unwrap()[0];
        let mut one = b.resized(1).unwrap();
        let (d, w) = (one.obs_len(), one.info_len());
        let mut obs = vec![0.0f32; d];
        let spec = EpisodeSpec::nominal(0);
        one.reset(0, spec, &mut obs).unwrap();
        let (mut r, mut te, mut tr, mut info) = (vec![0.0], vec![false], vec![false], vec![0.0; w]);
        let mut want = 0.0;
        for a in knot_actions(&x, 2, n_steps) {
            one.step(&a, None, &mut obs, &mut r, &mut te, &mut tr, &mut info).unwrap();
            want += r[0];
        }
        assert_eq!(got.to_bits(), want.to_bits());
        // A population evaluates each member as it would alone.
        let y = vec![0.25; 12];
        let both = p.returns(&[y.clone(), x.clone()]).unwrap();
        assert_eq!(both[1].to_bits(), want.to_bits());
        assert_eq!(both[0].to_bits(), p.returns(&[y]).unwrap()[0].to_bits());
    }

    #[test]
    fn optimizer_is_deterministic_and_approaches_a_reachable_reference() {
        let n_steps = 20;
        let b = track_batch(reachable_reference([-0.6, -1.0, -1.0], n_steps));
        let mut p = TrajoptProblem::new(&b, 0, 1).unwrap();
        let truth = p.returns(&[vec![0.5, -0.6, 0.5, -1.0, 0.5, -1.0]]).unwrap()[0];
        let zero = p.returns(&[vec![0.5, 0.0, 0.5, -1.0, 0.5, -1.0]]).unwrap()[0];
        let opts = DeOptions { population: 8, generations: 8, seed: 3, ..DeOptions::default() };
        let a = p.optimize([-1.0; 3], [1.0; 3], &opts, 2, 1.0, &mut |_, _| true).unwrap();
        let b2 = p.optimize([-1.0; 3], [1.0; 3], &opts, 2, 1.0, &mut |_, _| true).unwrap();
        assert_eq!(a, b2);
        assert_eq!(a.evaluations, 2 * 8 * 9);
        assert_eq!(a.restart_returns.len(), 2);
        assert_eq!(a.best_return, a.restart_returns.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        assert!(a.history.windows(2).all(|w| w[1] >= w[0]));
        // It closes most of the gap between a do-nothing torque and the control that made the path.
        assert!(a.best_return > zero + 0.8 * (truth - zero), "{} vs zero {zero}, truth {truth}", a.best_return);
        assert_eq!(a.actions, knot_actions(&a.best_x, 1, n_steps));
    }

    #[test]
    fn bad_settings_are_rejected() {
        let b = track_batch(vec![[0.0; 5]; 11]);
        let err = |r: Result<TrajoptProblem, InputError>| r.err().expect("an error").to_string();
        assert!(err(TrajoptProblem::new(&b, 0, 0)).contains("knots"));
        assert!(err(TrajoptProblem::new(&b, 1, 4)).contains("reference"));
        let mut p = TrajoptProblem::new(&b, 0, 2).unwrap();
        let opts = DeOptions { population: 4, generations: 1, ..DeOptions::default() };
        let e = p.optimize([-2.0, -1.0, -1.0], [1.0; 3], &opts, 1, 1.0, &mut |_, _| true).unwrap_err();
        assert!(e.to_string().contains("bounds[0]"));
        assert!(p.optimize([-1.0; 3], [1.0; 3], &opts, 0, 1.0, &mut |_, _| true).is_err());
    }

    #[test]
    fn a_zero_residual_is_the_base_to_the_bit_and_others_are_clipped_inside_the_box() {
        // A raw box: torque ±1e-4 N·m, GG [0, 0.4], HG [0, 0.1]; 0.4 and 0.1 are no f32.
        let (lo, hi) = ([-1e-4, 0.0, 0.0], [1e-4, 0.4, 0.1]);
        let width = [2e-4, 0.4, 0.1];
        let inner: [(f32, f32); 3] = std::array::from_fn(|c| inner_f32(lo[c], hi[c]));
        for c in 0..3 {
            assert!(inner[c].0 as f64 >= lo[c] && inner[c].1 as f64 <= hi[c]);
            assert!(inner[c].1.next_up() as f64 > hi[c]);
        }
        // Base values inside, on and beyond the box (the env clips those itself).
        let base = vec![[3e-5f32, 0.123, 0.05], [2e-4, 0.7, -0.2], [-1e-4, 0.4, 0.1]];
        let zero = vec![0.2, 0.9, 0.0, -0.0, 0.5, 0.5, 0.0, 0.0, 0.1, 0.7, 0.0, 0.0];
        assert_eq!(residual_actions(&base, &zero, 2, width, inner), base);
        // A residual of +1 (the whole width) and -1 saturate an inside action at the f32 interior.
        let up = vec![0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0];
        let down: Vec<f64> = up.iter().enumerate().map(|(i, v)| if i % 4 < 2 { *v } else { -v }).collect();
        for a in residual_actions(&base[..1], &up, 2, width, inner) {
            assert_eq!(a, [inner[0].1, inner[1].1, inner[2].1]);
        }
        for a in residual_actions(&base[..1], &down, 2, width, inner) {
            assert_eq!(a, [inner[0].0, inner[1].0, inner[2].0]);
        }
        // A small residual adds its fraction of the width.
        let small = vec![0.0, 1.0, 0.1, 0.1, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -0.25, -0.25];
        let a = residual_actions(&base[..1], &small, 2, width, inner)[0];
        assert_eq!(a, [(3e-5f32 as f64 + 2e-5) as f32, 0.123, (0.05f32 as f64 - 0.025) as f32]);
    }

    #[test]
    fn residual_mode_never_returns_less_than_its_base_and_improves_a_poor_one() {
        let n_steps = 20;
        let b = track_batch(reachable_reference([-0.6, -1.0, -1.0], n_steps));
        // A poor base: half the torque that made the path.
        let base = vec![[-0.3f32, -1.0, -1.0]; n_steps];
        let mut p = TrajoptProblem::with_base(&b, 0, 2, base.clone()).unwrap();
        let mut plain = TrajoptProblem::new(&b, 0, 2).unwrap();
        let zero = vec![0.0; 12];
        assert_eq!(p.actions(&zero), base);
        let base_return = p.returns(std::slice::from_ref(&zero)).unwrap()[0];
        let want = plain.returns(&[vec![0.0, 1.0, -0.3, -0.3, 0.0, 1.0, -1.0, -1.0, 0.0, 1.0, -1.0, -1.0]]).unwrap();
        assert_eq!(base_return.to_bits(), want[0].to_bits(), "the zero residual rolls the base out");
        let opts = DeOptions { population: 8, generations: 6, seed: 5, ..DeOptions::default() };
        let a = p.optimize([-0.5; 3], [0.5; 3], &opts, 2, 0.2, &mut |_, _| true).unwrap();
        assert!(a.restart_returns.iter().all(|r| *r >= base_return), "{:?} vs {base_return}", a.restart_returns);
        assert_eq!(a.base_return, Some(base_return));
        assert_eq!(a.evaluations, 1 + 2 * 8 * 7);
        assert!(a.history[0] >= base_return);
        assert!(a.best_return > base_return, "it improves a poor base: {} vs {base_return}", a.best_return);
        assert_eq!(a.actions, p.actions(&a.best_x));
        assert_eq!(p.returns(std::slice::from_ref(&a.best_x)).unwrap()[0].to_bits(), a.best_return.to_bits());
        assert_eq!(a, p.optimize([-0.5; 3], [0.5; 3], &opts, 2, 0.2, &mut |_, _| true).unwrap());
        // Residual bounds must hold the base; the base must have one finite action per step.
        assert!(p.optimize([0.1, -0.5, -0.5], [0.5; 3], &opts, 1, 0.2, &mut |_, _| true).is_err());
        assert!(p.optimize([-0.5; 3], [0.5; 3], &opts, 1, 0.0, &mut |_, _| true).is_err());
        let err = |r: Result<TrajoptProblem, InputError>| r.err().expect("an error").to_string();
        assert!(err(TrajoptProblem::with_base(&b, 0, 2, base[1..].to_vec())).contains("base"));
        let mut bad = base.clone();
        bad[3][1] = f32::NAN;
        assert!(err(TrajoptProblem::with_base(&b, 0, 2, bad)).contains("base[3]"));
    }

    #[test]
    fn the_zero_residual_is_in_every_initial_population() {
        // The base is the control that made the path: wide random residuals all score worse, so
        // with no generations each restart returns the base itself, to the bit.
        let n_steps = 20;
        let b = track_batch(reachable_reference([-0.6, -1.0, -1.0], n_steps));
        let base = vec![[-0.6f32, -1.0, -1.0]; n_steps];
        let mut p = TrajoptProblem::with_base(&b, 0, 3, base.clone()).unwrap();
        let opts = DeOptions { population: 6, generations: 0, seed: 2, ..DeOptions::default() };
        let a = p.optimize([-1.0; 3], [1.0; 3], &opts, 3, 1.0, &mut |_, _| true).unwrap();
        let base_return = a.base_return.unwrap();
        assert!(a.restart_returns.iter().all(|r| r.to_bits() == base_return.to_bits()), "{:?}", a.restart_returns);
        assert_eq!(a.actions, base);
    }

    #[test]
    fn residual_mode_runs_in_the_raw_action_space() {
        let n_steps = 15;
        let norm = track_batch(reachable_reference([-0.6, -1.0, -1.0], n_steps));
        let mut cfg = norm.config().clone();
        cfg.action_mode = ActionMode::Raw;
        let model = Model::preset("mallett-2001").unwrap();
        let reference = norm.reference(0).unwrap().clone();
        let raw = EnvBatch::new(cfg, vec![model], vec![reference], 1, None).unwrap();
        assert!(TrajoptProblem::new(&raw, 0, 2).err().unwrap().to_string().contains("normalized"));
        let base = vec![[-3e-5f32, 0.0, 0.0]; n_steps];
        let mut p = TrajoptProblem::with_base(&raw, 0, 1, base.clone()).unwrap();
        let zero = vec![0.0; 6];
        let base_return = p.returns(std::slice::from_ref(&zero)).unwrap()[0];
        let opts = DeOptions { population: 6, generations: 4, seed: 1, ..DeOptions::default() };
        let a = p.optimize([-1.0; 3], [1.0; 3], &opts, 1, 0.3, &mut |_, _| true).unwrap();
        assert!(a.best_return >= base_return);
        assert!(a.actions.iter().all(|r| r[0].abs() as f64 <= 1e-4 && r[1] >= 0.0 && r[2] >= 0.0));
    }
}
