//! `frogtongue._native`: the thin pyo3 binding of the frogtongue core.
//!
//! It only converts types and errors: inputs are copied into Rust first, the GIL is released
//! for every rollout, every core error becomes one exception of the `frogtongue.errors` tree,
//! and a panic (a bug) is caught and reported as `frogtongue.InternalError`, never pyo3's
//! `PanicException` (a `BaseException`) and never an abort. Every call into the core goes through
//! [`guarded`] (GIL held) or [`detached`] (GIL released); [`internal_error`] is the one place a
//! panic becomes a Python exception.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

mod emg;
mod env;
mod fit;

use frogtongue::actuation::{ExcitationSource, OpenLoop, SampledSignal};
use frogtongue::params::{validate_pulse, PlantParams, PulseParams};
use frogtongue::{simulate, Error, InputError, Integrator, Model, SimOptions, SimulationError};
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Build an exception instance of `frogtongue.errors.<class>` with extra attributes.
pub(crate) fn py_exception(py: Python<'_>, class: &str, message: String, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let module = py.import("frogtongue.errors")?;
        let cls = module.getattr(class)?;
        let exc = cls.call1((message.clone(),))?;
        for (k, v) in attrs {
            exc.setattr(*k, v.bind(py))?;
        }
        Ok(PyErr::from_value(exc))
    };
    build().unwrap_or_else(|e| e)
}

fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
    match e {
        Error::Parameter(p) => {
            let field = p.field().to_string();
            py_exception(
                py,
                "ParameterError",
                p.to_string(),
                &[("field", field.into_pyobject(py).unwrap().into_any().unbind())],
            )
        }
        Error::Input(i) | Error::Simulation(SimulationError::Input(i)) => input_error(py, i),
        Error::Simulation(SimulationError::Diverged { time_s, reason, state }) => {
            diverged(py, format!("simulation diverged at t = {time_s} s: {reason}"), time_s, state)
        }
        Error::Simulation(SimulationError::StepSizeUnderflow { time_s, step_s, state }) => {
            diverged(py, format!("adaptive step size underflow at t = {time_s} s (step {step_s} s)"), time_s, state)
        }
    }
}

/// `SimulationDiverged` carrying where it happened.
fn diverged(py: Python<'_>, message: String, time_s: f64, state: Vec<f64>) -> PyErr {
    let state = state.into_pyarray(py).into_any().unbind();
    py_exception(
        py,
        "SimulationDiverged",
        message,
        &[("time_s", time_s.into_pyobject(py).unwrap().into_any().unbind()), ("state", state)],
    )
}

fn input_error(py: Python<'_>, i: InputError) -> PyErr {
    let arg = i.argument.clone();
    py_exception(py, "InputError", i.to_string(), &[("argument", arg.into_pyobject(py).unwrap().into_any().unbind())])
}

/// The one place a caught panic becomes a Python exception: `frogtongue.errors.InternalError`
/// naming the binding call and the panic message.
pub(crate) fn internal_error(py: Python<'_>, during: &str, panic: Box<dyn Any + Send>) -> PyErr {
    let what = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    py_exception(
        py,
        "InternalError",
        format!("internal error in the native core during {during} (please report): {what}"),
        &[],
    )
}

/// Run `f` with the GIL held and panics caught: a core error becomes its `frogtongue` exception,
/// a panic (a bug) `InternalError`.
pub(crate) fn guarded<T>(py: Python<'_>, f: impl FnOnce() -> Result<T, Error>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_pyerr(py, e)),
        Err(panic) => Err(internal_error(py, "a native call", panic)),
    }
}

/// Run `f` with the GIL released and panics caught (also those of rayon workers, which rayon
/// re-raises on this thread), as [`guarded`] does.
pub(crate) fn detached<T: Send, E: Into<Error> + Send>(
    py: Python<'_>,
    during: &str,
    f: impl FnOnce() -> Result<T, E> + Send,
) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_pyerr(py, e.into())),
        Err(panic) => Err(internal_error(py, during, panic)),
    }
}

/// Test-only (`tests/test_ffi_safety.py`): panic inside the binding's guards, so a test can check
/// that a panic surfaces as `frogtongue.InternalError` and leaves the interpreter running.
/// `where_` is `"guarded"` (GIL held) or `"detached"` (GIL released). Not part of the API.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>, where_: &str) -> PyResult<()> {
    match where_ {
        "guarded" => guarded(py, || -> Result<(), Error> { panic!("deliberate test panic (guarded)") }),
        "detached" => {
            detached(py, "_panic_for_tests", || -> Result<(), Error> { panic!("deliberate test panic (detached)") })
        }
        other => Err(input_error(py, InputError::new("where_", format!("unknown panic site {other:?}")))),
    }
}

fn check_len(argument: &str, v: &[f64], n: usize) -> Result<(), Error> {
    if v.len() != n {
        return Err(InputError::new(argument, format!("expected {n} values, got {}", v.len())).into());
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(InputError::new(argument, format!("entry {i} is {}; must be finite", v[i])).into());
    }
    Ok(())
}

/// One jaw pulse as `simulate` receives it: (onset_s, torque_n_m, duration_s or None, until_closed).
type PulseTuple = (f64, f64, Option<f64>, bool);

/// The native plant: an immutable validated model.
#[pyclass(module = "frogtongue._native", frozen)]
pub(crate) struct NativePlant {
    pub(crate) model: Model,
}

#[pymethods]
impl NativePlant {
    #[staticmethod]
    fn preset(py: Python<'_>, name: &str) -> PyResult<Self> {
        guarded(py, || Ok(Self { model: Model::preset(name)? }))
    }

    #[staticmethod]
    fn from_toml_str(py: Python<'_>, text: &str) -> PyResult<Self> {
        guarded(py, || Ok(Self { model: Model::new(PlantParams::from_toml_str(text)?)? }))
    }

    #[staticmethod]
    fn from_json_str(py: Python<'_>, text: &str) -> PyResult<Self> {
        guarded(py, || Ok(Self { model: Model::new(PlantParams::from_json_str(text)?)? }))
    }

    /// This plant scaled to another body mass: isometrically, or with dynamic similarity
    /// (timing ∝ length), the rules the L-presets are made with (`PlantParams::scaled*`).
    fn scaled_to_body_mass(&self, py: Python<'_>, body_mass_kg: f64, name: &str, dynamic: bool) -> PyResult<Self> {
        guarded(py, || {
            let p = &self.model.params;
            let scaled = if dynamic {
                p.scaled_dynamically_to_body_mass(body_mass_kg, name)?
            } else {
                p.scaled_to_body_mass(body_mass_kg, name)?
            };
            Ok(Self { model: Model::new(scaled)? })
        })
    }

    #[staticmethod]
    fn preset_names() -> Vec<&'static str> {
        frogtongue::params::all_preset_names()
    }

    fn to_json_str(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || Ok(self.model.params.to_json_string()))
    }

    fn to_toml_str(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || Ok(self.model.params.to_toml_string()))
    }

    #[getter]
    fn n_segments(&self) -> usize {
        self.model.n_segments()
    }

    #[getter]
    fn n_muscles(&self) -> usize {
        self.model.n_muscles()
    }

    #[getter]
    fn segment_names(&self) -> Vec<String> {
        self.model.params.segments.iter().map(|s| s.name.clone()).collect()
    }

    #[getter]
    fn muscle_names(&self) -> Vec<String> {
        self.model.muscles.iter().map(|m| m.name.clone()).collect()
    }

    /// Resolved segment properties (inertia computed from the shape where given).
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for (p, s) in self.model.params.segments.iter().zip(&self.model.chain.segments) {
            let d = PyDict::new(py);
            d.set_item("name", &p.name)?;
            d.set_item("length_m", s.length_m)?;
            d.set_item("mass_kg", s.mass_kg)?;
            d.set_item("com_along_m", s.com_local_m.x)?;
            d.set_item("com_perp_m", s.com_local_m.y)?;
            d.set_item("inertia_kg_m2", s.inertia_kg_m2)?;
            out.append(d)?;
        }
        Ok(out)
    }

    #[getter]
    fn gravity_m_s2(&self) -> (f64, f64) {
        let g = self.model.chain.gravity_m_s2;
        (g.x, g.y)
    }

    #[getter]
    fn max_isometric_force_n(&self) -> Vec<f64> {
        self.model.muscles.iter().map(|m| m.max_isometric_force_n).collect()
    }

    fn initial_state<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.model.initial_state().into_pyarray(py)
    }

    /// Number of soft segments (axial coordinates).
    #[getter]
    fn n_soft(&self) -> usize {
        self.model.n_soft()
    }

    /// Number of generalized coordinates (joint angles, then soft lengths).
    #[getter]
    fn n_coordinates(&self) -> usize {
        self.model.n_coordinates()
    }

    /// Names of the soft segments, in state order.
    #[getter]
    fn soft_segment_names(&self) -> Vec<String> {
        self.model.params.soft_segments().iter().map(|&i| self.model.params.segments[i].name.clone()).collect()
    }

    fn mass_matrix<'py>(&self, py: Python<'py>, q: Vec<f64>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let n = self.model.n_coordinates();
        let m = guarded(py, || {
            check_len("q", &q, n)?;
            let mut s = self.model.scratch();
            Ok(self.model.mass_matrix(&q, &mut s))
        })?;
        m.into_pyarray(py).reshape([n, n])
    }

    fn rigid_body_accelerations<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        u: Vec<f64>,
        tau: Vec<f64>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let n = self.model.n_coordinates();
        let a = guarded(py, || {
            check_len("q", &q, n)?;
            check_len("u", &u, n)?;
            check_len("tau", &tau, n)?;
            let mut s = self.model.scratch();
            let a = self.model.rigid_body_accelerations(&q, &u, &tau, &mut s);
            if a.iter().any(|v| !v.is_finite()) {
                return Err(
                    InputError::new("q", "the mass matrix is not positive definite at this configuration").into()
                );
            }
            Ok(a)
        })?;
        Ok(a.into_pyarray(py))
    }

    /// Wall-clock seconds of `repeats` core rollouts of the default strike (no Python in the
    /// loop, GIL released): the baseline that `benchmarks/bench_plant.py` compares `simulate` to.
    fn time_default_rollouts(
        &self,
        py: Python<'_>,
        duration_s: f64,
        dt_s: f64,
        output_rate_hz: f64,
        repeats: usize,
    ) -> PyResult<Vec<f64>> {
        let model = &self.model;
        let mut opts = SimOptions::new(model.params.strike.start_time_s, duration_s);
        opts.integrator = Integrator::rk4(dt_s);
        opts.output_rate_hz = output_rate_hz;
        guarded(py, || Ok(opts.validate()?))?;
        let y0 = model.initial_state();
        detached(py, "time_default_rollouts", || {
            (0..repeats)
                .map(|_| {
                    let start = std::time::Instant::now();
                    let mut inputs = OpenLoop::default_strike(&model.params);
                    let traj = simulate(model, &mut inputs, &y0, &opts);
                    let dt = start.elapsed().as_secs_f64();
                    traj.map(|_| dt)
                })
                .collect::<Result<Vec<f64>, SimulationError>>()
        })
    }

    /// The full open-loop rollout (GIL released). Private interface: `frogtongue.Plant.simulate`
    /// builds these arguments.
    ///
    /// `pulses`: None for the preset's default pulses, else (onset_s, torque_n_m, duration_s or
    /// None, until_closed). Per muscle: `exc_kind` in {"default", "silent", "constant", "series"},
    /// `exc_value` (constant), `exc_series` (values), `exc_rate_hz`, `exc_start_s`, `exc_scale`
    /// (None keeps the preset's scale for "default", else 1).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (duration_s, start_time_s, dt_s, integrator, rtol, atol, output_rate_hz, max_speed_rad_s,
                        initial_state, pulses, jaw_torque, jaw_torque_rate_hz, jaw_torque_start_s,
                        exc_kind, exc_value, exc_series, exc_rate_hz, exc_start_s, exc_scale))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        duration_s: f64,
        start_time_s: Option<f64>,
        dt_s: f64,
        integrator: &str,
        rtol: f64,
        atol: f64,
        output_rate_hz: f64,
        max_speed_rad_s: f64,
        initial_state: Option<Vec<f64>>,
        pulses: Option<Vec<PulseTuple>>,
        jaw_torque: Option<PyReadonlyArray1<'py, f64>>,
        jaw_torque_rate_hz: f64,
        jaw_torque_start_s: f64,
        exc_kind: Vec<String>,
        exc_value: Vec<f64>,
        exc_series: Vec<Option<PyReadonlyArray1<'py, f64>>>,
        exc_rate_hz: Vec<f64>,
        exc_start_s: Vec<f64>,
        exc_scale: Vec<Option<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.model;
        let m = model.n_muscles();
        // Copy every input into Rust before releasing the GIL.
        let jaw_series: Option<Vec<f64>> =
            jaw_torque.map(|a| a.as_slice().map(|s| s.to_vec()).unwrap_or_else(|_| a.as_array().to_vec()));
        let series: Vec<Option<Vec<f64>>> = exc_series
            .into_iter()
            .map(|o| o.map(|a| a.as_slice().map(|s| s.to_vec()).unwrap_or_else(|_| a.as_array().to_vec())))
            .collect();
        let prepared = guarded(py, || {
            let lens =
                [exc_kind.len(), exc_value.len(), series.len(), exc_rate_hz.len(), exc_start_s.len(), exc_scale.len()];
            if lens.iter().any(|&l| l != m) {
                return Err(InputError::new(
                    "excitation",
                    format!("expected one entry per muscle ({m}), got {lens:?}"),
                )
                .into());
            }
            let mut inputs = OpenLoop::default_strike(&model.params);
            if let Some(p) = &pulses {
                let list: Vec<PulseParams> = p
                    .iter()
                    .map(|&(onset_s, torque_n_m, duration_s, until_closed)| PulseParams {
                        onset_s,
                        torque_n_m,
                        duration_s,
                        until_closed,
                    })
                    .collect();
                for (i, pp) in list.iter().enumerate() {
                    validate_pulse(&format!("pulses[{i}]"), pp)
                        .map_err(|e| InputError::new(format!("pulses[{i}]"), e.to_string()))?;
                }
                inputs.set_pulses(&list);
            }
            if let Some(v) = jaw_series {
                inputs.jaw_torque = Some(SampledSignal::new("jaw_torque", jaw_torque_start_s, jaw_torque_rate_hz, v)?);
            }
            for j in 0..m {
                let name = &model.muscles[j].name;
                let arg = format!("excitation[{name:?}]");
                let src = match exc_kind[j].as_str() {
                    "default" => inputs.excitation[j].clone(),
                    "silent" => ExcitationSource::Silent,
                    "constant" => {
                        let c = exc_value[j];
                        if !(c.is_finite() && c >= 0.0) {
                            return Err(InputError::new(arg, format!("must be finite and >= 0, got {c}")).into());
                        }
                        ExcitationSource::Constant(c)
                    }
                    "series" => {
                        let v = series[j].clone().ok_or_else(|| InputError::new(arg.clone(), "missing series"))?;
                        if let Some(i) = v.iter().position(|x| *x < 0.0) {
                            return Err(InputError::new(arg, format!("sample {i} is {} < 0", v[i])).into());
                        }
                        ExcitationSource::Sampled(SampledSignal::new(&arg, exc_start_s[j], exc_rate_hz[j], v)?)
                    }
                    other => return Err(InputError::new(arg, format!("unknown excitation kind {other:?}")).into()),
                };
                if let Some(sc) = exc_scale[j] {
                    if !(sc.is_finite() && sc >= 0.0) {
                        return Err(InputError::new(
                            format!("excitation_scale[{name:?}]"),
                            format!("must be finite and >= 0, got {sc}"),
                        )
                        .into());
                    }
                    inputs.scale[j] = sc;
                } else if exc_kind[j] != "default" {
                    inputs.scale[j] = 1.0;
                }
                inputs.excitation[j] = src;
            }
            let integ = match integrator {
                "rk4" => Integrator::rk4(dt_s),
                "dopri5" => {
                    let mut i = Integrator::dopri5(rtol, atol);
                    if let Integrator::Dopri5 { initial_step_s, max_step_s, .. } = &mut i {
                        *initial_step_s = dt_s.min(1e-5);
                        *max_step_s = (10.0 * dt_s).max(1e-4);
                    }
                    i
                }
                other => {
                    return Err(
                        InputError::new("integrator", format!("must be \"rk4\" or \"dopri5\", got {other:?}")).into()
                    )
                }
            };
            let mut opts = SimOptions::new(start_time_s.unwrap_or(model.params.strike.start_time_s), duration_s);
            opts.integrator = integ;
            opts.output_rate_hz = output_rate_hz;
            opts.max_speed_rad_s = max_speed_rad_s;
            opts.validate()?;
            let y0 = match initial_state {
                Some(y) => {
                    model.check_state("initial_state", &y)?;
                    y
                }
                None => model.initial_state(),
            };
            Ok((inputs, opts, y0))
        })?;
        let (mut inputs, opts, y0) = prepared;
        let traj = detached(py, "simulate", || simulate(model, &mut inputs, &y0, &opts))?;
        let out = PyDict::new(py);
        let n_samples = traj.len();
        for (name, shape, data) in traj.columns() {
            let mut full = vec![n_samples];
            full.extend(shape);
            let arr = data.to_vec().into_pyarray(py).reshape(full)?;
            out.set_item(name, arr)?;
        }
        Ok(out)
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativePlant>()?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    emg::register(m)?;
    env::register(m)?;
    fit::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
