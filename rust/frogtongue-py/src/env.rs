//! Binding of the batched environment core (`frogtongue::batch`): `frogtongue.envs` builds a
//! `NativeEnvBatch` with `env_batch_new` and drives it through preallocated numpy buffers.
//!
//! The buffers (`actions`, `active`, `obs`, `reward`, `terminated`, `truncated`, `info`) are numpy
//! arrays owned by the batch and handed out without copying: Python writes the actions into
//! `actions`, calls `step`, and reads the results in place. Every step runs with the GIL
//! released; the plants are stepped in parallel with rayon.

use std::collections::HashMap;

use frogtongue::batch::{
    ActionMode, CaptureTask, EnvBatch, EnvConfig, EnvState, EpisodeSpec, PreyTask, Reference, Task, TrackTask,
    ACTION_LEN,
};
use frogtongue::fit::DeOptions;
use frogtongue::trajopt::TrajoptProblem;
use frogtongue::{Error, InputError};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{detached, guarded, NativePlant};

/// N plants with their observation, reward and termination computed in Rust.
#[pyclass(module = "frogtongue._native")]
pub(crate) struct NativeEnvBatch {
    batch: EnvBatch,
    actions: Py<PyArray2<f32>>,
    active: Py<PyArray1<bool>>,
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    info: Py<PyArray2<f64>>,
}

fn err(py: Python<'_>, e: impl Into<Error>) -> PyErr {
    let e: Error = e.into();
    guarded(py, move || Err::<(), Error>(e)).unwrap_err()
}

fn take(weights: &mut HashMap<String, f64>, key: &str) -> Result<f64, InputError> {
    weights.remove(key).ok_or_else(|| InputError::new(key, "missing"))
}

/// Build a batch. `task` is "track", "prey" or "capture"; `weights` holds the task's reward
/// weights by name (and, for "capture", `pull_off_force_n` and `closed_gape_rad`); `references`
/// are (start_time_s, targets (K, 5), model index) for "track".
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (plants, task, n_envs, physics_dt_s, n_substeps, action_mode, max_jaw_torque_n_m, max_excitation, max_speed_rad_s,
                    weights, lookahead_steps, terminate_at_end, contact_radius_m, episode_steps, start_time_s,
                    prey_box_m, references, num_threads=None))]
fn env_batch_new(
    py: Python<'_>,
    plants: Vec<PyRef<'_, NativePlant>>,
    task: &str,
    n_envs: usize,
    physics_dt_s: f64,
    n_substeps: usize,
    action_mode: &str,
    max_jaw_torque_n_m: f64,
    max_excitation: [f64; 2],
    max_speed_rad_s: f64,
    weights: HashMap<String, f64>,
    lookahead_steps: Vec<usize>,
    terminate_at_end: bool,
    contact_radius_m: f64,
    episode_steps: usize,
    start_time_s: f64,
    prey_box_m: [f64; 4],
    references: Vec<(f64, PyReadonlyArray2<'_, f64>, usize)>,
    num_threads: Option<usize>,
) -> PyResult<NativeEnvBatch> {
    let models: Vec<_> = plants.iter().map(|p| p.model.clone()).collect();
    let mut refs = Vec::with_capacity(references.len());
    for (i, (t0, arr, model)) in references.iter().enumerate() {
        let a = arr.as_array();
        if a.ncols() != 5 {
            return Err(err(
                py,
                InputError::new(format!("reference[{i}]"), format!("targets must have 5 columns, got {}", a.ncols())),
            ));
        }
        let targets = a.rows().into_iter().map(|r| [r[0], r[1], r[2], r[3], r[4]]).collect();
        refs.push(Reference { start_time_s: *t0, targets, model: *model });
    }
    let batch = guarded(py, move || {
        let mut w = weights;
        let mode = match action_mode {
            "normalized" => ActionMode::Normalized,
            "raw" => ActionMode::Raw,
            other => {
                return Err(
                    InputError::new("action_mode", format!("must be \"normalized\" or \"raw\", got {other:?}")).into()
                )
            }
        };
        let task = match task {
            "track" => Task::Track(TrackTask {
                tongue_weight: take(&mut w, "tongue_weight")?,
                jaw_weight: take(&mut w, "jaw_weight")?,
                gape_weight: take(&mut w, "gape_weight")?,
                effort_weight: take(&mut w, "effort_weight")?,
                torque_weight: take(&mut w, "torque_weight")?,
                lookahead_steps,
                terminate_at_end,
            }),
            "prey" | "capture" => {
                let prey = PreyTask {
                    distance_weight: take(&mut w, "distance_weight")?,
                    success_bonus: take(&mut w, "success_bonus")?,
                    effort_weight: take(&mut w, "effort_weight")?,
                    torque_weight: take(&mut w, "torque_weight")?,
                    contact_radius_m,
                    episode_steps,
                    start_time_s,
                    prey_box_m,
                };
                if task == "prey" {
                    Task::Prey(prey)
                } else {
                    Task::Capture(CaptureTask {
                        prey,
                        adhesion_bonus: take(&mut w, "adhesion_bonus")?,
                        pull_off_force_n: take(&mut w, "pull_off_force_n")?,
                        closed_gape_rad: take(&mut w, "closed_gape_rad")?,
                    })
                }
            }
            other => {
                return Err(InputError::new(
                    "task",
                    format!("must be \"track\", \"prey\" or \"capture\", got {other:?}"),
                )
                .into())
            }
        };
        if let Some(k) = w.keys().next() {
            return Err(InputError::new(k.clone(), "is not a weight of this task").into());
        }
        let cfg = EnvConfig {
            physics_dt_s,
            n_substeps,
            action_mode: mode,
            max_jaw_torque_n_m,
            max_excitation,
            max_speed_rad_s,
            task,
        };
        EnvBatch::new(cfg, models, refs, n_envs, num_threads)
    })?;
    let (n, d, w) = (batch.n_envs(), batch.obs_len(), batch.info_len());
    Ok(NativeEnvBatch {
        actions: PyArray2::zeros(py, [n, ACTION_LEN], false).unbind(),
        active: PyArray1::from_vec(py, vec![true; n]).unbind(),
        obs: PyArray2::zeros(py, [n, d], false).unbind(),
        reward: PyArray1::zeros(py, [n], false).unbind(),
        terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
        truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
        info: PyArray2::zeros(py, [n, w], false).unbind(),
        batch,
    })
}

fn opt_vec(v: Option<Vec<f64>>) -> Vec<f64> {
    v.unwrap_or_default()
}

#[pymethods]
impl NativeEnvBatch {
    #[getter]
    fn num_envs(&self) -> usize {
        self.batch.n_envs()
    }
    #[getter]
    fn obs_len(&self) -> usize {
        self.batch.obs_len()
    }
    #[getter]
    fn control_dt_s(&self) -> f64 {
        self.batch.config().control_dt_s()
    }
    #[getter]
    fn info_names(&self) -> Vec<&'static str> {
        self.batch.config().info_names().to_vec()
    }
    #[getter]
    fn n_reward_terms(&self) -> usize {
        self.batch.config().n_reward_terms()
    }
    /// (name, unit, low, high) per observation entry.
    fn obs_layout(&self) -> Vec<(String, &'static str, f64, f64)> {
        self.batch.obs_layout()
    }

    // The shared buffers (the same numpy objects on every access).
    #[getter]
    fn actions(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.actions.clone_ref(py)
    }
    #[getter]
    fn active(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.active.clone_ref(py)
    }
    #[getter]
    fn obs(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.obs.clone_ref(py)
    }
    #[getter]
    fn reward(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.reward.clone_ref(py)
    }
    #[getter]
    fn terminated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.terminated.clone_ref(py)
    }
    #[getter]
    fn truncated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.truncated.clone_ref(py)
    }
    #[getter]
    fn info(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.info.clone_ref(py)
    }

    /// Start a new episode of env `i` (writes `obs[i]`). Empty or None lists mean nominal.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (i, reference, prey_xy_m, muscle_strength=None, segment_mass=None, q_offset_rad=None, u_offset_rad_s=None, prey_mass_kg=0.0))]
    fn reset(
        &mut self,
        py: Python<'_>,
        i: usize,
        reference: usize,
        prey_xy_m: [f64; 2],
        muscle_strength: Option<Vec<f64>>,
        segment_mass: Option<Vec<f64>>,
        q_offset_rad: Option<Vec<f64>>,
        u_offset_rad_s: Option<Vec<f64>>,
        prey_mass_kg: f64,
    ) -> PyResult<()> {
        let spec = EpisodeSpec {
            reference,
            prey_xy_m,
            muscle_strength: opt_vec(muscle_strength),
            segment_mass: opt_vec(segment_mass),
            q_offset_rad: opt_vec(q_offset_rad),
            u_offset_rad_s: opt_vec(u_offset_rad_s),
            prey_mass_kg,
        };
        let d = self.batch.obs_len();
        let obs = self.obs.bind(py);
        let mut view = obs.readwrite();
        let row = view.as_slice_mut().map_err(|e| err(py, InputError::new("obs", e.to_string())))?;
        if i >= self.batch.n_envs() {
            return Err(err(
                py,
                InputError::new("index", format!("env {i} out of range (num_envs = {})", self.batch.n_envs())),
            ));
        }
        let batch = &mut self.batch;
        guarded(py, || batch.reset(i, spec, &mut row[i * d..(i + 1) * d]))
    }

    /// One control step of every env (or of those flagged in `active` when `masked`), from the
    /// actions in `actions`; results land in the buffers. The GIL is released.
    #[pyo3(signature = (masked=false))]
    fn step(&mut self, py: Python<'_>, masked: bool) -> PyResult<()> {
        let actions = self.actions.bind(py).readonly();
        let active = self.active.bind(py).readonly();
        let mut obs = self.obs.bind(py).readwrite();
        let mut reward = self.reward.bind(py).readwrite();
        let mut term = self.terminated.bind(py).readwrite();
        let mut trunc = self.truncated.bind(py).readwrite();
        let mut info = self.info.bind(py).readwrite();
        let bad = |e: numpy::AsSliceError| err(py, InputError::new("buffers", e.to_string()));
        let a = actions.as_slice().map_err(bad)?;
        let act = active.as_slice().map_err(bad)?;
        let o = obs.as_slice_mut().map_err(bad)?;
        let r = reward.as_slice_mut().map_err(bad)?;
        let te = term.as_slice_mut().map_err(bad)?;
        let tr = trunc.as_slice_mut().map_err(bad)?;
        let inf = info.as_slice_mut().map_err(bad)?;
        let batch = &mut self.batch;
        detached(py, "step", || batch.step(a, if masked { Some(act) } else { None }, o, r, te, tr, inf))
    }

    /// A restorable snapshot of env `i` as JSON text (exact: floats round-trip).
    fn get_state(&self, py: Python<'_>, i: usize) -> PyResult<String> {
        guarded(py, || {
            let st = self.batch.get_state(i)?;
            serde_json::to_string(&st).map_err(|e| InputError::new("state", e.to_string()).into())
        })
    }

    /// Restore env `i` from [`get_state`] text (writes `obs[i]`).
    fn set_state(&mut self, py: Python<'_>, i: usize, state: &str) -> PyResult<()> {
        let st: EnvState = serde_json::from_str(state).map_err(|e| err(py, InputError::new("state", e.to_string())))?;
        if i >= self.batch.n_envs() {
            return Err(err(py, InputError::new("index", format!("env {i} out of range"))));
        }
        let d = self.batch.obs_len();
        let obs = self.obs.bind(py);
        let mut view = obs.readwrite();
        let row = view.as_slice_mut().map_err(|e| err(py, InputError::new("obs", e.to_string())))?;
        let batch = &mut self.batch;
        guarded(py, || batch.set_state(i, st, &mut row[i * d..(i + 1) * d]))
    }

    /// The plant env `i` runs in its current episode (domain-randomized or a base model).
    fn episode_plant(&self, py: Python<'_>, i: usize) -> PyResult<NativePlant> {
        if i >= self.batch.n_envs() {
            return Err(err(py, InputError::new("index", format!("env {i} out of range"))));
        }
        Ok(NativePlant { model: self.batch.model(i).clone() })
    }

    /// The best open-loop control of reference `reference` (`frogtongue::trajopt`): per action
    /// channel `knots` free knots, piecewise linear over the episode, within `lower`..`upper`
    /// (normalized actions; with `base`, an `(n_steps, 3)` action sequence in this batch's action
    /// space, residuals added to it, as fractions of each channel's action-box width), maximizing
    /// this batch's episode return by differential evolution with `restarts` seeded runs (with a
    /// base: the zero residual and members within `init_spread` of the bounds to start); a
    /// population is one batch of envs stepped in parallel with the GIL released.
    /// `progress(generation, total, best_return)` is called per generation.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (reference, knots, lower, upper, population, generations, seed, mutation, crossover, restarts, progress=None, base=None, init_spread=1.0))]
    fn trajopt<'py>(
        &self,
        py: Python<'py>,
        reference: usize,
        knots: usize,
        lower: [f64; 3],
        upper: [f64; 3],
        population: usize,
        generations: usize,
        seed: u64,
        mutation: f64,
        crossover: f64,
        restarts: usize,
        progress: Option<Py<PyAny>>,
        base: Option<PyReadonlyArray2<'py, f32>>,
        init_spread: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let base: Option<Vec<[f32; ACTION_LEN]>> = match &base {
            None => None,
            Some(a) => {
                let view = a.as_array();
                if view.shape()[1] != ACTION_LEN {
                    let msg = format!("must have shape (n_steps, {ACTION_LEN}), got {:?}", view.shape());
                    return Err(err(py, InputError::new("base", msg)));
                }
                Some(view.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
            }
        };
        let mut problem = guarded(py, || {
            Ok(match base {
                None => TrajoptProblem::new(&self.batch, reference, knots)?,
                Some(b) => TrajoptProblem::with_base(&self.batch, reference, knots, b)?,
            })
        })?;
        let opts = DeOptions::rand1bin(population, generations, seed, mutation, crossover);
        let total = restarts.max(1) * (generations + 1) - 1;
        let mut callback_error: Option<PyErr> = None;
        let outcome = detached(py, "trajopt", || {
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
            problem.optimize(lower, upper, &opts, restarts, init_spread, &mut report)
        });
        if let Some(e) = callback_error {
            return Err(e);
        }
        let o = outcome?;
        let d = PyDict::new(py);
        d.set_item("x", o.best_x)?;
        d.set_item("return", o.best_return)?;
        let flat: Vec<f32> = o.actions.iter().flatten().copied().collect();
        let n = o.actions.len();
        d.set_item("actions", PyArray1::from_vec(py, flat).reshape([n, ACTION_LEN])?)?;
        d.set_item("history", o.history)?;
        d.set_item("restart_returns", o.restart_returns)?;
        d.set_item("evaluations", o.evaluations)?;
        d.set_item("base_return", o.base_return)?;
        Ok(d)
    }

    /// Joint positions, muscle paths (per muscle, per head, a polyline) and activations of env
    /// `i`, for drawing; a soft plant adds `segment_thinning` (per segment, its radius factor).
    fn geometry<'py>(&mut self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        if i >= self.batch.n_envs() {
            return Err(err(py, InputError::new("index", format!("env {i} out of range"))));
        }
        let batch = &mut self.batch;
        let g = guarded(py, || Ok(batch.geometry(i)))?;
        let d = PyDict::new(py);
        d.set_item("joint_xy_m", g.joint_xy_m.iter().map(|p| p.to_vec()).collect::<Vec<_>>())?;
        let muscles = PyList::empty(py);
        for heads in &g.muscle_paths {
            let hl = PyList::empty(py);
            for pts in heads {
                hl.append(pts.iter().map(|p| p.to_vec()).collect::<Vec<_>>())?;
            }
            muscles.append(hl)?;
        }
        d.set_item("muscle_paths", muscles)?;
        d.set_item("activation", g.activation)?;
        if !g.segment_thinning.is_empty() {
            // A soft plant: each segment's radius factor 1/√stretch (1 for a rigid segment).
            d.set_item("segment_thinning", g.segment_thinning)?;
        }
        let names: Vec<String> = self.batch.model(i).muscles.iter().map(|m| m.name.clone()).collect();
        d.set_item("muscle_names", names)?;
        Ok(d)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeEnvBatch>()?;
    m.add_function(wrap_pyfunction!(env_batch_new, m)?)?;
    Ok(())
}
