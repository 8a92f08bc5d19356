//! Binding of the open-loop fitter (`frogtongue::fit`): Python builds the arrays, Rust runs the
//! whole differential evolution with the GIL released, re-acquiring it only to report progress.

use frogtongue::actuation::{ExcitationSource, SampledSignal};
use frogtongue::fit::{
    fit_de_raced_restarts, race_seed, restart_seed, DeOptions, DeStrategy, Evaluation, FitProblem, Observed,
    PolishOptions, RaceOptions,
};
use frogtongue::{Error, InputError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{detached, guarded, NativePlant};

#[allow(clippy::too_many_arguments)]
fn problem(
    plant: &NativePlant,
    time_s: Vec<f64>,
    series: Vec<Vec<f64>>,
    exc_start_s: Vec<f64>,
    exc_rate_hz: Vec<f64>,
    exc_values: Vec<Vec<f64>>,
    dt_s: f64,
    closing_duration_s: Option<f64>,
    rmse_weight: f64,
    weights: Vec<f64>,
) -> Result<FitProblem, Error> {
    let m = plant.model.n_muscles();
    if exc_start_s.len() != m || exc_rate_hz.len() != m || exc_values.len() != m {
        return Err(InputError::new("excitation", format!("expected one series per muscle ({m})")).into());
    }
    let excitation = (0..m)
        .map(|j| {
            let name = &plant.model.muscles[j].name;
            let v = exc_values[j].clone();
            if let Some(i) = v.iter().position(|x| *x < 0.0) {
                return Err(InputError::new(format!("excitation[{name:?}]"), format!("sample {i} is {} < 0", v[i])));
            }
            Ok(ExcitationSource::Sampled(SampledSignal::new(
                &format!("excitation[{name:?}]"),
                exc_start_s[j],
                exc_rate_hz[j],
                v,
            )?))
        })
        .collect::<Result<Vec<_>, InputError>>()?;
    if series.len() != 5 {
        return Err(InputError::new("series", format!("expected 5 series, got {}", series.len())).into());
    }
    let series: [Vec<f64>; 5] = std::array::from_fn(|k| series[k].clone());
    let mut p = FitProblem::new(plant.model.clone(), excitation, Observed { time_s, series })?;
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(InputError::new("dt_s", format!("must be > 0, got {dt_s}")).into());
    }
    if let Some(d) = closing_duration_s {
        if !(d.is_finite() && d >= 0.0) {
            return Err(InputError::new("closing_duration_s", format!("must be >= 0, got {d}")).into());
        }
    }
    if weights.len() != 5 || weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || weights.iter().sum::<f64>() <= 0.0
    {
        return Err(InputError::new("weights", "need 5 finite non-negative weights with a positive sum").into());
    }
    if !(rmse_weight.is_finite() && rmse_weight >= 0.0) {
        return Err(InputError::new("rmse_weight", format!("must be >= 0, got {rmse_weight}")).into());
    }
    p.dt_s = dt_s;
    p.closing_duration_s = closing_duration_s;
    p.rmse_weight = rmse_weight;
    p.weights = std::array::from_fn(|k| weights[k]);
    Ok(p)
}

fn evaluation_dict<'py>(py: Python<'py>, e: &Evaluation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("score", e.score)?;
    d.set_item("r2", e.r2.to_vec())?;
    d.set_item("rmse", e.rmse.to_vec())?;
    d.set_item("diverged", e.diverged)?;
    Ok(d)
}

/// Score one parameter vector `x = [T_o, t_o, T_c, t_c, scales...]` on an observed strike.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (plant, time_s, series, exc_start_s, exc_rate_hz, exc_values, x, dt_s, closing_duration_s, rmse_weight, weights))]
fn evaluate_open_loop<'py>(
    py: Python<'py>,
    plant: PyRef<'py, NativePlant>,
    time_s: Vec<f64>,
    series: Vec<Vec<f64>>,
    exc_start_s: Vec<f64>,
    exc_rate_hz: Vec<f64>,
    exc_values: Vec<Vec<f64>>,
    x: Vec<f64>,
    dt_s: f64,
    closing_duration_s: Option<f64>,
    rmse_weight: f64,
    weights: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = guarded(py, || {
        problem(
            &plant,
            time_s,
            series,
            exc_start_s,
            exc_rate_hz,
            exc_values,
            dt_s,
            closing_duration_s,
            rmse_weight,
            weights,
        )
    })?;
    let e = guarded(py, || {
        if x.len() != p.n_params() || x.iter().any(|v| !v.is_finite()) {
            return Err(
                InputError::new("x", format!("expected {} finite parameters, got {:?}", p.n_params(), x)).into()
            );
        }
        Ok(())
    })
    .and_then(|_| detached(py, "evaluate_open_loop", || Ok::<_, Error>(p.evaluate(&x))))?;
    evaluation_dict(py, &e)
}

/// Fit the open-loop model by seeded differential evolution with `restarts` independent runs
/// and a small-population DE polish of the best (see `frogtongue::fit`); the polished best's result
/// plus `restarts`, one dict per run.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (plant, time_s, series, exc_start_s, exc_rate_hz, exc_values, lower, upper, population, generations,
                    seed, mutation, crossover, dt_s, closing_duration_s, rmse_weight, weights, progress=None, restarts=1,
                    polish_evaluations=0, mutation_max=None, strategy="rand1bin", polish_members=8, polish_strategy=None, polish_runs=1, polish_first_stage=0,
                    race_generations=0, race_keep=0, latin_hypercube=false))]
fn fit_open_loop<'py>(
    py: Python<'py>,
    plant: PyRef<'py, NativePlant>,
    time_s: Vec<f64>,
    series: Vec<Vec<f64>>,
    exc_start_s: Vec<f64>,
    exc_rate_hz: Vec<f64>,
    exc_values: Vec<Vec<f64>>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    population: usize,
    generations: usize,
    seed: u64,
    mutation: f64,
    crossover: f64,
    dt_s: f64,
    closing_duration_s: Option<f64>,
    rmse_weight: f64,
    weights: Vec<f64>,
    progress: Option<Py<PyAny>>,
    restarts: usize,
    polish_evaluations: usize,
    mutation_max: Option<f64>,
    strategy: &str,
    polish_members: usize,
    polish_strategy: Option<&str>,
    polish_runs: usize,
    polish_first_stage: usize,
    race_generations: usize,
    race_keep: usize,
    latin_hypercube: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let p = guarded(py, || {
        problem(
            &plant,
            time_s,
            series,
            exc_start_s,
            exc_rate_hz,
            exc_values,
            dt_s,
            closing_duration_s,
            rmse_weight,
            weights,
        )
    })?;
    let strategy = guarded(py, || parse_strategy("strategy", strategy))?;
    let polish_strategy = match polish_strategy {
        Some(name) => Some(guarded(py, || parse_strategy("polish_strategy", name))?),
        None => None,
    };
    let mutation_max = mutation_max.unwrap_or(mutation);
    let opts = DeOptions { population, generations, seed, mutation, crossover, mutation_max, strategy };
    let polish_opts = PolishOptions {
        evaluations: polish_evaluations,
        members: polish_members,
        strategy: polish_strategy,
        runs: polish_runs,
        first_stage: polish_first_stage,
    };
    let mut callback_error: Option<PyErr> = None;
    // Progress calls count generations over all restarts and the polish: 0 ..= total.
    let race = RaceOptions { generations: race_generations, keep: race_keep, latin_hypercube };
    let total = (race.progress_steps(restarts.max(1), generations) + polish_opts.progress_steps(restarts.max(1)))
        .saturating_sub(1);
    let outcome = detached(py, "fit_open_loop", || {
        let mut report = |generation: usize, best: f64| -> bool {
            let Some(cb) = &progress else { return true };
            Python::attach(|py| match cb.call1(py, (generation, total, best)) {
                Ok(_) => true,
                Err(e) => {
                    callback_error = Some(e);
                    false
                }
            })
        };
        fit_de_raced_restarts(&p, &lower, &upper, &opts, restarts, &race, &polish_opts, &mut report)
    });
    if let Some(e) = callback_error {
        return Err(e);
    }
    let outcome = outcome?;
    let best = outcome.best_run();
    let d = evaluation_dict(py, &best.best)?;
    d.set_item("x", best.best_x.clone())?;
    d.set_item("history", best.history.clone())?;
    d.set_item("evaluations", outcome.evaluations())?;
    d.set_item("best_restart", outcome.best)?;
    d.set_item("best_restart_score", outcome.runs[outcome.best].best.score)?;
    let runs = PyList::empty(py);
    for (r, run) in outcome.runs.iter().enumerate() {
        let e = evaluation_dict(py, &run.best)?;
        e.set_item("restart", r)?;
        e.set_item("seed", restart_seed(seed, r))?;
        e.set_item("x", run.best_x.clone())?;
        e.set_item("evaluations", run.evaluations)?;
        e.set_item("first_stage_score", outcome.first_stage_scores.get(r).copied().flatten())?;
        let continued = race.cuts(restarts, generations) && run.history.len() > race_generations + 1;
        e.set_item("continued_seed", if continued { Some(race_seed(seed, r)) } else { None })?;
        runs.append(e)?;
    }
    d.set_item("restarts", runs)?;
    Ok(d)
}

fn parse_strategy(field: &str, name: &str) -> Result<DeStrategy, Error> {
    match name {
        "rand1bin" => Ok(DeStrategy::Rand1Bin),
        "best1bin" => Ok(DeStrategy::Best1Bin),
        "currenttopbest1bin" => Ok(DeStrategy::CurrentToPBest1Bin),
        other => {
            Err(InputError::new(field, format!("'rand1bin', 'best1bin' or 'currenttopbest1bin', got {other:?}")).into())
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fit_open_loop, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_open_loop, m)?)?;
    Ok(())
}
