//! Time integrators: fixed-step classical Runge–Kutta 4 (the default, reproducible grid) and
//! the adaptive embedded Dormand–Prince 5(4) for reference accuracy. Stage buffers are
//! allocated once per integrator; a step allocates nothing.

use crate::actuation::Inputs;
use crate::model::{Model, Scratch};

/// One RK4 step of size `h` from `(t, y)` with `f0 = f(t, y)` given (first-same-as-last
/// bookkeeping is the caller's: `f_end` receives f(t + h, y_new)).
#[derive(Debug, Clone)]
pub struct Rk4 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(len: usize) -> Self {
        Self { k2: vec![0.0; len], k3: vec![0.0; len], k4: vec![0.0; len], tmp: vec![0.0; len] }
    }

    /// Advance `y` in place; on return `f_end = f(t + h, y)`.
    #[allow(clippy::too_many_arguments)]
    pub fn step<I: Inputs + ?Sized>(
        &mut self,
        model: &Model,
        inputs: &I,
        s: &mut Scratch,
        t: f64,
        h: f64,
        y: &mut [f64],
        f0: &[f64],
        f_end: &mut [f64],
    ) {
        let half = 0.5 * h;
        for ((tmp, &yi), &fi) in self.tmp.iter_mut().zip(y.iter()).zip(f0) {
            *tmp = yi + half * fi;
        }
        // Stages 2 and 3 share the time t + h/2, stage 4 and f_end the time t + h: the inputs
        // are looked up once per time (identical values, half the lookups).
        model.load_inputs(t + half, inputs, s);
        model.derivative_loaded(&self.tmp, s, &mut self.k2);
        for ((tmp, &yi), &ki) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k2) {
            *tmp = yi + half * ki;
        }
        model.derivative_loaded(&self.tmp, s, &mut self.k3);
        for ((tmp, &yi), &ki) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k3) {
            *tmp = yi + h * ki;
        }
        model.load_inputs(t + h, inputs, s);
        model.derivative_loaded(&self.tmp, s, &mut self.k4);
        let sixth = h / 6.0;
        for i in 0..y.len() {
            y[i] += sixth * (f0[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        model.derivative_loaded(y, s, f_end);
    }
}

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Adaptive Dormand–Prince 5(4) with first-same-as-last.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    tmp: Vec<f64>,
    pub rtol: f64,
    pub atol: f64,
}

/// Outcome of one attempted adaptive step.
pub struct Attempt {
    pub accepted: bool,
    /// Suggested next step size.
    pub h_next: f64,
}

impl Dopri5 {
    pub fn new(len: usize, rtol: f64, atol: f64) -> Self {
        let v = || vec![0.0; len];
        Self { k2: v(), k3: v(), k4: v(), k5: v(), k6: v(), tmp: v(), rtol, atol }
    }

    /// Try a step of size `h`. If accepted, `y_new` holds the 5th-order solution and `f_new`
    /// f(t_last, y_new); `y` and `f0` are left untouched either way. `t_last` is the time at which
    /// the stages at the step's end are evaluated: `t + h`, or just below it when the step ends on
    /// an input discontinuity (so the whole step sees the inputs' left limit).
    #[allow(clippy::too_many_arguments)]
    pub fn attempt<I: Inputs + ?Sized>(
        &mut self,
        model: &Model,
        inputs: &I,
        s: &mut Scratch,
        t: f64,
        h: f64,
        t_last: f64,
        y: &[f64],
        f0: &[f64],
        y_new: &mut [f64],
        f_new: &mut [f64],
    ) -> Attempt {
        let len = y.len();
        for i in 0..len {
            self.tmp[i] = y[i] + h * A21 * f0[i];
        }
        model.derivative(t + C2 * h, &self.tmp, inputs, s, &mut self.k2);
        for i in 0..len {
            self.tmp[i] = y[i] + h * (A31 * f0[i] + A32 * self.k2[i]);
        }
        model.derivative(t + C3 * h, &self.tmp, inputs, s, &mut self.k3);
        for i in 0..len {
            self.tmp[i] = y[i] + h * (A41 * f0[i] + A42 * self.k2[i] + A43 * self.k3[i]);
        }
        model.derivative(t + C4 * h, &self.tmp, inputs, s, &mut self.k4);
        for i in 0..len {
            self.tmp[i] = y[i] + h * (A51 * f0[i] + A52 * self.k2[i] + A53 * self.k3[i] + A54 * self.k4[i]);
        }
        model.derivative(t + C5 * h, &self.tmp, inputs, s, &mut self.k5);
        for i in 0..len {
            self.tmp[i] =
                y[i] + h * (A61 * f0[i] + A62 * self.k2[i] + A63 * self.k3[i] + A64 * self.k4[i] + A65 * self.k5[i]);
        }
        // Stage 6 and f_new share the time t_last: one input lookup for both.
        model.load_inputs(t_last, inputs, s);
        model.derivative_loaded(&self.tmp, s, &mut self.k6);
        for i in 0..len {
            y_new[i] =
                y[i] + h * (A71 * f0[i] + A73 * self.k3[i] + A74 * self.k4[i] + A75 * self.k5[i] + A76 * self.k6[i]);
        }
        model.derivative_loaded(y_new, s, f_new);
        let mut err2 = 0.0;
        for i in 0..len {
            let e = h
                * (E1 * f0[i] + E3 * self.k3[i] + E4 * self.k4[i] + E5 * self.k5[i] + E6 * self.k6[i] + E7 * f_new[i]);
            let sc = self.atol + self.rtol * y[i].abs().max(y_new[i].abs());
            err2 += (e / sc) * (e / sc);
        }
        let err = (err2 / len as f64).sqrt();
        if !err.is_finite() {
            return Attempt { accepted: false, h_next: 0.2 * h };
        }
        let fac = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
        if err <= 1.0 {
            Attempt { accepted: true, h_next: h * fac }
        } else {
            Attempt { accepted: false, h_next: h * fac.min(1.0) }
        }
    }
}

/// Cubic Hermite interpolation between (y0, f0) at s = 0 and (y1, f1) at s = 1 over a step h.
#[inline]
pub fn hermite(y0: &[f64], f0: &[f64], y1: &[f64], f1: &[f64], h: f64, s: f64, out: &mut [f64]) {
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}
