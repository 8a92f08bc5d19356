//! Open-loop rollouts: integrate the plant from an initial state under given inputs and record
//! the observables at a fixed output rate.
//!
//! RK4 runs on a fixed grid `t_start + k·dt` whatever the output rate (outputs between grid
//! points are cubic-Hermite interpolated from the step's end states and derivatives, which is
//! as accurate as the step itself), so changing the output rate never changes the trajectory.
//! Dormand–Prince lands exactly on each output time and on every input discontinuity the
//! inputs announce (pulse and burst edges), so tight tolerances never step across a jump. Every accepted step is checked: a
//! non-finite state or one moving faster than `max_speed_rad_s` stops the run with
//! [`SimulationError::Diverged`], carrying the time and the state.

use crate::actuation::Inputs;
use crate::error::{InputError, SimulationError};
use crate::integrator::{hermite, Dopri5, Rk4};
use crate::model::{Model, Scratch};
use crate::observables::Trajectory;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical fixed-step RK4 with step `dt_s`.
    Rk4 { dt_s: f64 },
    /// Adaptive Dormand–Prince 5(4).
    Dopri5 { rtol: f64, atol: f64, initial_step_s: f64, max_step_s: f64, min_step_s: f64 },
}

impl Integrator {
    pub const DEFAULT_DT_S: f64 = 1e-4;
    pub fn rk4(dt_s: f64) -> Self {
        Integrator::Rk4 { dt_s }
    }
    pub fn dopri5(rtol: f64, atol: f64) -> Self {
        Integrator::Dopri5 { rtol, atol, initial_step_s: 1e-5, max_step_s: 1e-3, min_step_s: 1e-12 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    pub start_time_s: f64,
    pub duration_s: f64,
    pub integrator: Integrator,
    pub output_rate_hz: f64,
    /// Any joint rate above this (rad/s) counts as divergence.
    pub max_speed_rad_s: f64,
}

impl SimOptions {
    pub const DEFAULT_OUTPUT_RATE_HZ: f64 = 120.0;
    pub const DEFAULT_MAX_SPEED_RAD_S: f64 = 1e5;
    /// The most RK4 steps (`duration_s / dt_s`) or output samples one rollout may ask for, and
    /// the most Dormand–Prince step attempts it may take: a step far too small for the
    /// duration is refused at once instead of running for hours.
    pub const MAX_STEPS: f64 = 5e7;

    pub fn new(start_time_s: f64, duration_s: f64) -> Self {
        Self {
            start_time_s,
            duration_s,
            integrator: Integrator::rk4(Integrator::DEFAULT_DT_S),
            output_rate_hz: Self::DEFAULT_OUTPUT_RATE_HZ,
            max_speed_rad_s: Self::DEFAULT_MAX_SPEED_RAD_S,
        }
    }

    pub fn validate(&self) -> Result<(), InputError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(InputError::new(name, format!("must be > 0 and finite, got {v}")))
            }
        };
        if !self.start_time_s.is_finite() {
            return Err(InputError::new("start_time_s", format!("must be finite, got {}", self.start_time_s)));
        }
        pos("duration_s", self.duration_s)?;
        pos("output_rate_hz", self.output_rate_hz)?;
        pos("max_speed_rad_s", self.max_speed_rad_s)?;
        match self.integrator {
            Integrator::Rk4 { dt_s } => {
                pos("dt_s", dt_s)?;
                let n_steps = self.duration_s / dt_s;
                if n_steps > Self::MAX_STEPS {
                    return Err(InputError::new(
                        "dt_s",
                        format!(
                            "{dt_s} s takes {n_steps:.3e} steps over {} s, more than {:.0e}",
                            self.duration_s,
                            Self::MAX_STEPS
                        ),
                    ));
                }
                if dt_s > self.duration_s {
                    return Err(InputError::new(
                        "dt_s",
                        format!("{dt_s} s exceeds the duration {} s", self.duration_s),
                    ));
                }
            }
            Integrator::Dopri5 { rtol, atol, initial_step_s, max_step_s, min_step_s } => {
                pos("rtol", rtol)?;
                pos("atol", atol)?;
                pos("initial_step_s", initial_step_s)?;
                pos("max_step_s", max_step_s)?;
                pos("min_step_s", min_step_s)?;
            }
        }
        let n_out = (self.duration_s * self.output_rate_hz).floor();
        if n_out > Self::MAX_STEPS {
            return Err(InputError::new("output_rate_hz", format!("{n_out} output samples is too many")));
        }
        Ok(())
    }

    fn n_outputs(&self) -> usize {
        (self.duration_s * self.output_rate_hz * (1.0 + 1e-12) + 1e-9).floor() as usize + 1
    }

    fn output_time(&self, j: usize) -> f64 {
        self.start_time_s + j as f64 / self.output_rate_hz
    }
}

/// Check a state after an accepted step.
pub fn check_state(model: &Model, t: f64, y: &[f64], max_speed_rad_s: f64) -> Result<(), SimulationError> {
    let n = model.n_segments();
    let diverged = |reason: String| SimulationError::Diverged { time_s: t, reason, state: y.to_vec() };
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(diverged(format!("state entry {i} is {}", y[i])));
    }
    if let Some(i) = y[n..2 * n].iter().position(|v| v.abs() > max_speed_rad_s) {
        return Err(diverged(format!("joint {i} rate {} rad/s exceeds {max_speed_rad_s} rad/s", y[n + i])));
    }
    let l0 = 2 * n + model.n_muscles();
    if let Some(j) = y[l0..l0 + model.n_soft()].iter().position(|l| *l <= 0.0) {
        return Err(diverged(format!("soft segment {j} length {} m is not positive", y[l0 + j])));
    }
    Ok(())
}

/// Integrate from `y0` and record the observables. `inputs` is reset-free: pass fresh inputs.
pub fn simulate<I: Inputs + ?Sized>(
    model: &Model,
    inputs: &mut I,
    y0: &[f64],
    opts: &SimOptions,
) -> Result<Trajectory, SimulationError> {
    opts.validate()?;
    model.check_state("initial_state", y0)?;
    let len = model.state_len();
    let mut s = model.scratch();
    let mut obs_scratch = model.scratch();
    let n_out = opts.n_outputs();
    let mut traj = Trajectory::new(model, n_out);
    let t0 = opts.start_time_s;
    let t_end = t0 + opts.duration_s;
    let mut y = y0.to_vec();
    let mut f = vec![0.0; len];
    model.derivative(t0, &y, inputs, &mut s, &mut f);
    traj.record(model, t0, &y, inputs, &mut obs_scratch);
    let mut next_out = 1;
    let mut y_prev = vec![0.0; len];
    let mut f_prev = vec![0.0; len];
    let mut y_out = vec![0.0; len];
    match opts.integrator {
        Integrator::Rk4 { dt_s } => {
            let mut rk = Rk4::new(len);
            let ratio = opts.duration_s / dt_s;
            let n_steps =
                if (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0) { ratio.round() } else { ratio.ceil() } as u64;
            let mut t = t0;
            for k in 0..n_steps {
                let t_next = if k + 1 == n_steps { t_end } else { t0 + (k + 1) as f64 * dt_s };
                let h = t_next - t;
                y_prev.copy_from_slice(&y);
                f_prev.copy_from_slice(&f);
                let mut f_end = std::mem::take(&mut f);
                rk.step(model, inputs, &mut s, t, h, &mut y, &f_prev, &mut f_end);
                f = f_end;
                check_state(model, t_next, &y, opts.max_speed_rad_s)?;
                if inputs.end_of_step(t_next, Model::gape_rad(&y)) {
                    model.derivative(t_next, &y, inputs, &mut s, &mut f);
                }
                while next_out < n_out {
                    let to = opts.output_time(next_out);
                    if to > t_next + 1e-12 * dt_s {
                        break;
                    }
                    let sfrac = ((to - t) / h).clamp(0.0, 1.0);
                    // An output time on a grid point takes the grid state itself, bit for bit.
                    if sfrac > 1.0 - 1e-9 {
                        y_out.copy_from_slice(&y);
                    } else if sfrac < 1e-9 {
                        y_out.copy_from_slice(&y_prev);
                    } else {
                        hermite(&y_prev, &f_prev, &y, &f, h, sfrac, &mut y_out);
                    }
                    traj.record(model, to, &y_out, inputs, &mut obs_scratch);
                    next_out += 1;
                }
                t = t_next;
            }
        }
        Integrator::Dopri5 { rtol, atol, initial_step_s, max_step_s, min_step_s } => {
            let mut dp = Dopri5::new(len, rtol, atol);
            let mut y_new = vec![0.0; len];
            let mut f_new = vec![0.0; len];
            let mut t = t0;
            let mut h = initial_step_s.min(max_step_s);
            let mut steps: u64 = 0;
            while next_out < n_out || t < t_end {
                let out_target = if next_out < n_out { opts.output_time(next_out).min(t_end) } else { t_end };
                // Land on input discontinuities instead of stepping across them.
                let breakpoint = inputs.next_breakpoint_after(t);
                let target = out_target.min(breakpoint);
                let at_output = target == out_target;
                let at_jump = target == breakpoint;
                let remaining = target - t;
                if remaining <= 1e-15 * t.abs().max(1.0) {
                    if !at_output {
                        t = target;
                        continue;
                    }
                    if next_out < n_out {
                        traj.record(model, target, &y, inputs, &mut obs_scratch);
                        next_out += 1;
                        continue;
                    }
                    break;
                }
                let h_try = h.min(max_step_s).min(remaining);
                let ends_on_jump = h_try == remaining && at_jump;
                let t_last = if ends_on_jump { target.next_down() } else { t + h_try };
                let att = dp.attempt(model, inputs, &mut s, t, h_try, t_last, &y, &f, &mut y_new, &mut f_new);
                steps += 1;
                if steps as f64 > SimOptions::MAX_STEPS {
                    return Err(SimulationError::StepSizeUnderflow { time_s: t, step_s: h_try, state: y.clone() });
                }
                if !att.accepted {
                    h = att.h_next;
                    if h < min_step_s {
                        return Err(SimulationError::StepSizeUnderflow { time_s: t, step_s: h, state: y.clone() });
                    }
                    continue;
                }
                let landed = h_try == remaining;
                t = if landed { target } else { t + h_try };
                std::mem::swap(&mut y, &mut y_new);
                std::mem::swap(&mut f, &mut f_new);
                check_state(model, t, &y, opts.max_speed_rad_s)?;
                if inputs.end_of_step(t, Model::gape_rad(&y)) || ends_on_jump {
                    // The inputs jumped here: the next step starts from their right limit.
                    model.derivative(t, &y, inputs, &mut s, &mut f);
                }
                // Keep the controller's suggestion unless the step was clipped to land.
                if !landed || att.h_next < h {
                    h = att.h_next;
                }
                if landed && at_output && next_out < n_out {
                    traj.record(model, t, &y, inputs, &mut obs_scratch);
                    next_out += 1;
                }
            }
        }
    }
    Ok(traj)
}

/// Scratch-reusing single-step driver for closed-loop use (an RL control step): advance `y` by
/// `n_substeps` RK4 steps on the grid `t_origin + k·dt_s`, exactly the grid (and step sizes,
/// `h = t_{k+1} − t_k`) that [`simulate`] uses, so held inputs reproduce a rollout bit for bit.
#[derive(Debug, Clone)]
pub struct Stepper {
    rk: Rk4,
    s: Scratch,
    f: Vec<f64>,
    f_end: Vec<f64>,
}

impl Stepper {
    pub fn new(model: &Model) -> Self {
        let len = model.state_len();
        Self { rk: Rk4::new(len), s: model.scratch(), f: vec![0.0; len], f_end: vec![0.0; len] }
    }

    /// Advance `y` from grid point `*k` by `n_substeps` steps, checking each; `*k` is advanced.
    #[allow(clippy::too_many_arguments)]
    pub fn advance<I: Inputs + ?Sized>(
        &mut self,
        model: &Model,
        inputs: &mut I,
        t_origin: f64,
        k: &mut u64,
        y: &mut [f64],
        dt_s: f64,
        n_substeps: usize,
        max_speed_rad_s: f64,
    ) -> Result<(), SimulationError> {
        // The inputs may have changed since the last call (a new action): start from a fresh
        // derivative, then reuse each step's end derivative as the next k1, as `simulate` does.
        model.derivative(t_origin + *k as f64 * dt_s, y, inputs, &mut self.s, &mut self.f);
        for _ in 0..n_substeps {
            let t = t_origin + *k as f64 * dt_s;
            let t_next = t_origin + (*k + 1) as f64 * dt_s;
            self.rk.step(model, inputs, &mut self.s, t, t_next - t, y, &self.f, &mut self.f_end);
            std::mem::swap(&mut self.f, &mut self.f_end);
            check_state(model, t_next, y, max_speed_rad_s)?;
            *k += 1;
            if inputs.end_of_step(t_next, Model::gape_rad(y)) {
                model.derivative(t_next, y, inputs, &mut self.s, &mut self.f);
            }
        }
        Ok(())
    }

    pub fn scratch(&mut self) -> &mut Scratch {
        &mut self.s
    }

    /// dy/dt at the state the last [`Stepper::advance`] ended on.
    pub fn last_derivative(&self) -> &[f64] {
        &self.f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::{ExcitationSource, HeldInputs, OpenLoop};
    use crate::params::PulseParams;

    #[test]
    fn stepper_reproduces_the_rollout_bit_for_bit() {
        // Held inputs through the closed-loop Stepper must follow exactly the same grid and
        // arithmetic as an open-loop rollout with the same constant inputs.
        let model = Model::preset("litoria-caerulea").unwrap();
        let (tau, c) = (-4.0e-5, [0.3, 0.02]);
        let mut ol = OpenLoop::silent(2);
        ol.set_pulses(&[PulseParams { onset_s: -1.0, torque_n_m: tau, duration_s: None, until_closed: false }]);
        ol.excitation = c.iter().map(|&v| ExcitationSource::Constant(v)).collect();
        let mut opts = SimOptions::new(0.0, 0.05);
        opts.output_rate_hz = 20.0; // samples at 0 and 50 ms fall on the grid
        let y0 = model.initial_state();
        let traj = simulate(&model, &mut ol, &y0, &opts).unwrap();
        let mut held = HeldInputs { jaw_torque_n_m: tau, excitation: c.to_vec() };
        let mut stepper = Stepper::new(&model);
        let (mut k, mut y) = (0u64, y0.clone());
        for _ in 0..50 {
            // 50 control steps of 10 substeps, as an RL env would take them.
            stepper.advance(&model, &mut held, 0.0, &mut k, &mut y, 1e-4, 10, 1e5).unwrap();
        }
        assert_eq!(k, 500);
        let last = traj.len() - 1;
        assert_eq!(traj.row(&traj.q, last), &y[..4]);
        assert_eq!(traj.row(&traj.u, last), &y[4..8]);
        assert_eq!(traj.row(&traj.activation, last), &y[8..]);
    }

    #[test]
    fn a_step_far_too_small_for_the_duration_is_refused_at_once() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let mut opts = SimOptions::new(0.0, 2e-3);
        for dt_s in [f64::MIN_POSITIVE, 1e-12, 2e-3 / 6e7] {
            opts.integrator = Integrator::rk4(dt_s);
            let err = simulate(&model, &mut OpenLoop::silent(2), &model.initial_state(), &opts).unwrap_err();
            match err {
                SimulationError::Input(e) => {
                    assert_eq!(e.argument, "dt_s");
                    assert!(e.to_string().contains("steps over"), "{e}");
                }
                other => panic!("expected an input error, got {other:?}"),
            }
        }
        // at the cap itself the run is allowed (checked on validation only: 5e7 steps is long)
        opts.integrator = Integrator::rk4(2e-3 / 5e7);
        assert!(opts.validate().is_ok());
    }

    #[test]
    fn diverging_run_reports_time_and_state() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let mut ol = OpenLoop::silent(2);
        ol.set_pulses(&[PulseParams { onset_s: 0.0, torque_n_m: -10.0, duration_s: None, until_closed: false }]);
        let err = simulate(&model, &mut ol, &model.initial_state(), &SimOptions::new(0.0, 0.1)).unwrap_err();
        match err {
            SimulationError::Diverged { time_s, state, .. } => {
                assert!(time_s > 0.0 && time_s <= 0.1);
                assert_eq!(state.len(), model.state_len());
            }
            other => panic!("expected Diverged, got {other:?}"),
        }
    }
}
