//! `frogtongue._native` EMG functions: Butterworth design, zero-phase filtering and the EMG
//! pipeline of `frogtongue::emg`. Private interface: `frogtongue.emg` validates the arguments'
//! types and shapes and calls these. Inputs are copied into Rust, the GIL is released while
//! filtering, core errors become `frogtongue.errors.InputError` and panics `InternalError`.

use frogtongue::emg::{self, BandType, EmgOptions};
use frogtongue::InputError;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{detached, guarded};

fn to_vec(a: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_slice().map(|s| s.to_vec()).unwrap_or_else(|_| a.as_array().to_vec())
}

fn order_arg(argument: &str, order: i64) -> Result<usize, InputError> {
    if order < 1 {
        return Err(InputError::new(argument, format!("must be an integer >= 1, got {order}")));
    }
    usize::try_from(order).map_err(|_| InputError::new(argument, format!("{order} is too large")))
}

fn sos_arg(sos: &PyReadonlyArray2<'_, f64>) -> Result<Vec<[f64; 6]>, InputError> {
    let view = sos.as_array();
    let shape = view.shape();
    if shape[1] != 6 {
        return Err(InputError::new(
            "sos",
            format!("must have shape (n_sections, 6), got ({}, {})", shape[0], shape[1]),
        ));
    }
    Ok(view.rows().into_iter().map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]]).collect())
}

type BaPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// `(b, a)` of a digital Butterworth filter (`scipy.signal.butter(order, cutoff_hz, btype,
/// fs=rate_hz)`).
#[pyfunction]
fn emg_butter<'py>(
    py: Python<'py>,
    order: i64,
    cutoff_hz: Vec<f64>,
    rate_hz: f64,
    btype: &str,
) -> PyResult<BaPair<'py>> {
    let (b, a) = guarded(py, || {
        let bt = BandType::parse(btype)?;
        Ok(emg::butter_ba(order_arg("order", order)?, &cutoff_hz, rate_hz, bt)?)
    })?;
    Ok((b.into_pyarray(py), a.into_pyarray(py)))
}

/// Second-order sections `(n_sections, 6)` of the same filter.
#[pyfunction]
fn emg_butter_sos<'py>(
    py: Python<'py>,
    order: i64,
    cutoff_hz: Vec<f64>,
    rate_hz: f64,
    btype: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let sos = guarded(py, || {
        let bt = BandType::parse(btype)?;
        Ok(emg::butter_sos(order_arg("order", order)?, &cutoff_hz, rate_hz, bt)?)
    })?;
    let n = sos.len();
    sos.into_iter().flatten().collect::<Vec<f64>>().into_pyarray(py).reshape([n, 6])
}

/// `scipy.signal.filtfilt(b, a, x)` with its defaults.
#[pyfunction]
fn emg_filtfilt<'py>(
    py: Python<'py>,
    b: PyReadonlyArray1<'py, f64>,
    a: PyReadonlyArray1<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (b, a, x) = (to_vec(&b), to_vec(&a), to_vec(&x));
    Ok(detached(py, "emg_filtfilt", || emg::filtfilt(&b, &a, &x))?.into_pyarray(py))
}

/// `scipy.signal.sosfiltfilt(sos, x)` with its defaults.
#[pyfunction]
fn emg_sosfiltfilt<'py>(
    py: Python<'py>,
    sos: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let sos = guarded(py, || Ok(sos_arg(&sos)?))?;
    let x = to_vec(&x);
    Ok(detached(py, "emg_sosfiltfilt", || emg::sosfiltfilt(&sos, &x))?.into_pyarray(py))
}

/// The EMG pipeline; returns every stage in a dict.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (raw, rate_hz, band_hz, band_order, lowpass_hz, lowpass_order, start_s, baseline_window_s, out_rate_hz, allow_silent))]
fn emg_process<'py>(
    py: Python<'py>,
    raw: PyReadonlyArray1<'py, f64>,
    rate_hz: f64,
    band_hz: (f64, f64),
    band_order: i64,
    lowpass_hz: f64,
    lowpass_order: i64,
    start_s: f64,
    baseline_window_s: Option<(f64, f64)>,
    out_rate_hz: Option<f64>,
    allow_silent: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let raw = to_vec(&raw);
    let opts = guarded(py, || {
        Ok(EmgOptions {
            band_hz,
            band_order: order_arg("band_order", band_order)?,
            lowpass_hz,
            lowpass_order: order_arg("lowpass_order", lowpass_order)?,
            start_s,
            baseline_window_s,
            out_rate_hz,
            allow_silent,
        })
    })?;
    let r = detached(py, "emg_process", || emg::process(&raw, rate_hz, &opts))?;
    let out = PyDict::new(py);
    out.set_item("time_s", r.time_s.into_pyarray(py))?;
    out.set_item("bandpassed", r.bandpassed.into_pyarray(py))?;
    out.set_item("rectified", r.rectified.into_pyarray(py))?;
    out.set_item("baseline", r.baseline)?;
    out.set_item("baseline_window_s", r.baseline_window_s)?;
    out.set_item("baseline_samples", r.baseline_samples)?;
    out.set_item("baseline_subtracted", r.baseline_subtracted.into_pyarray(py))?;
    out.set_item("envelope", r.envelope.into_pyarray(py))?;
    out.set_item("envelope_peak", r.envelope_peak)?;
    out.set_item("normalized", r.normalized.into_pyarray(py))?;
    out.set_item("silent", r.silent)?;
    if opts.out_rate_hz.is_some() {
        out.set_item("resampled_time_s", r.resampled_time_s.into_pyarray(py))?;
        out.set_item("resampled", r.resampled.into_pyarray(py))?;
    }
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(emg_butter, m)?)?;
    m.add_function(wrap_pyfunction!(emg_butter_sos, m)?)?;
    m.add_function(wrap_pyfunction!(emg_filtfilt, m)?)?;
    m.add_function(wrap_pyfunction!(emg_sosfiltfilt, m)?)?;
    m.add_function(wrap_pyfunction!(emg_process, m)?)?;
    Ok(())
}
