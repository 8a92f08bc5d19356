//! Inputs to the plant: jaw torque pulses and signals, and the muscles' neural input C(t).
//!
//! The simulator asks an [`Inputs`] for the jaw torque and each muscle's excitation at every
//! stage time of the integrator; [`OpenLoop`] is the paper's open-loop drive (pulses plus
//! scaled C(t) series), [`HeldInputs`] holds values constant, as a control step does in RL.

use crate::error::InputError;
use crate::params::{Burst, PlantParams, PulseParams};

/// What drives the plant. `excitation` may exceed 1 (the paper scaled GG up to 100).
pub trait Inputs {
    /// Torque on the jaw, counter-clockwise positive (negative opens the mouth).
    fn jaw_torque_n_m(&self, t_s: f64) -> f64;
    /// Neural input C(t) of muscle `muscle` (before the activation dynamics).
    fn excitation(&self, t_s: f64, muscle: usize) -> f64;
    /// Called at the end of every accepted step with the gape angle; returns true if the
    /// inputs changed discontinuously (a latched pulse ended).
    fn end_of_step(&mut self, _t_s: f64, _gape_rad: f64) -> bool {
        false
    }
    /// The first time after `t_s` at which the inputs jump (a pulse or burst edge); the
    /// adaptive integrator lands there instead of stepping across. Default: none.
    fn next_breakpoint_after(&self, _t_s: f64) -> f64 {
        f64::INFINITY
    }
}

/// A uniformly sampled series, linearly interpolated and held at its end values outside.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledSignal {
    pub start_s: f64,
    pub rate_hz: f64,
    pub values: Vec<f64>,
}

impl SampledSignal {
    pub fn new(argument: &str, start_s: f64, rate_hz: f64, values: Vec<f64>) -> Result<Self, InputError> {
        if values.is_empty() {
            return Err(InputError::new(argument, "the series is empty"));
        }
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(InputError::new(argument, format!("sample rate must be > 0 and finite, got {rate_hz}")));
        }
        if !start_s.is_finite() {
            return Err(InputError::new(argument, format!("start time must be finite, got {start_s}")));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(InputError::new(argument, format!("sample {i} is {}; must be finite", values[i])));
        }
        Ok(Self { start_s, rate_hz, values })
    }

    #[inline]
    pub fn value(&self, t_s: f64) -> f64 {
        let x = (t_s - self.start_s) * self.rate_hz;
        let last = self.values.len() - 1;
        if x <= 0.0 {
            return self.values[0];
        }
        // x > 0 here, so truncation is the floor (and avoids a libm call on baseline x86-64).
        let idx = x as usize;
        if idx >= last {
            return self.values[last];
        }
        let f = x - idx as f64;
        self.values[idx] * (1.0 - f) + self.values[idx + 1] * f
    }
}

/// One muscle's open-loop neural input: `scale · source(t)`.
#[derive(Debug, Clone, PartialEq)]
pub enum ExcitationSource {
    Silent,
    Constant(f64),
    Bursts(Vec<Burst>),
    Sampled(SampledSignal),
}

impl ExcitationSource {
    #[inline]
    fn value(&self, t_s: f64) -> f64 {
        match self {
            ExcitationSource::Silent => 0.0,
            ExcitationSource::Constant(c) => *c,
            ExcitationSource::Bursts(b) => {
                b.iter().filter(|b| t_s >= b.onset_s && t_s < b.offset_s).map(|b| b.level).sum()
            }
            ExcitationSource::Sampled(s) => s.value(t_s),
        }
    }
}

/// A jaw torque pulse (see [`PulseParams`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Pulse {
    pub onset_s: f64,
    pub torque_n_m: f64,
    pub end_s: f64,
    pub until_closed: bool,
}

impl From<&PulseParams> for Pulse {
    fn from(p: &PulseParams) -> Self {
        Self {
            onset_s: p.onset_s,
            torque_n_m: p.torque_n_m,
            end_s: p.duration_s.map_or(f64::INFINITY, |d| p.onset_s + d),
            until_closed: p.until_closed,
        }
    }
}

/// The open-loop drive: jaw pulses, an optional sampled jaw torque, and per-muscle C(t).
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoop {
    pub pulses: Vec<Pulse>,
    /// Latched once an `until_closed` pulse has seen the mouth shut.
    pub ended: Vec<bool>,
    pub jaw_torque: Option<SampledSignal>,
    pub excitation: Vec<ExcitationSource>,
    pub scale: Vec<f64>,
    /// Gape at or below which the mouth counts as shut (rad).
    pub closed_gape_rad: f64,
}

impl OpenLoop {
    /// No pulses, every muscle silent.
    pub fn silent(n_muscles: usize) -> Self {
        Self {
            pulses: Vec::new(),
            ended: Vec::new(),
            jaw_torque: None,
            excitation: vec![ExcitationSource::Silent; n_muscles],
            scale: vec![1.0; n_muscles],
            closed_gape_rad: 0.0,
        }
    }

    /// The preset's default strike.
    pub fn default_strike(p: &PlantParams) -> Self {
        let mut ol = Self::silent(p.muscles.len());
        ol.set_pulses(&p.strike.all_pulses());
        for e in &p.strike.excitations {
            let i = p.muscle_index(&e.muscle).expect("validated muscle name");
            ol.excitation[i] = ExcitationSource::Bursts(e.bursts.clone());
            ol.scale[i] = e.scale;
        }
        ol
    }

    pub fn set_pulses(&mut self, pulses: &[PulseParams]) {
        self.pulses = pulses.iter().map(Pulse::from).collect();
        self.ended = vec![false; self.pulses.len()];
    }

    /// Re-arm latched pulses (before a new run).
    pub fn reset(&mut self) {
        self.ended.iter_mut().for_each(|e| *e = false);
    }
}

impl Inputs for OpenLoop {
    #[inline]
    fn jaw_torque_n_m(&self, t_s: f64) -> f64 {
        let mut tau = self.jaw_torque.as_ref().map_or(0.0, |s| s.value(t_s));
        for (p, ended) in self.pulses.iter().zip(&self.ended) {
            if !ended && t_s >= p.onset_s && t_s < p.end_s {
                tau += p.torque_n_m;
            }
        }
        tau
    }

    #[inline]
    fn excitation(&self, t_s: f64, muscle: usize) -> f64 {
        self.scale[muscle] * self.excitation[muscle].value(t_s)
    }

    fn next_breakpoint_after(&self, t_s: f64) -> f64 {
        let mut next = f64::INFINITY;
        let mut consider = |x: f64| {
            if x > t_s && x < next {
                next = x;
            }
        };
        for p in &self.pulses {
            consider(p.onset_s);
            consider(p.end_s);
        }
        for e in &self.excitation {
            if let ExcitationSource::Bursts(bursts) = e {
                for b in bursts {
                    consider(b.onset_s);
                    consider(b.offset_s);
                }
            }
        }
        next
    }

    fn end_of_step(&mut self, t_s: f64, gape_rad: f64) -> bool {
        let mut changed = false;
        for (p, ended) in self.pulses.iter().zip(self.ended.iter_mut()) {
            if p.until_closed && !*ended && t_s >= p.onset_s && gape_rad <= self.closed_gape_rad {
                *ended = true;
                changed = true;
            }
        }
        changed
    }
}

/// Inputs held constant (one control step).
#[derive(Debug, Clone, PartialEq)]
pub struct HeldInputs {
    pub jaw_torque_n_m: f64,
    pub excitation: Vec<f64>,
}

impl Inputs for HeldInputs {
    #[inline]
    fn jaw_torque_n_m(&self, _t_s: f64) -> f64 {
        self.jaw_torque_n_m
    }
    #[inline]
    fn excitation(&self, _t_s: f64, muscle: usize) -> f64 {
        self.excitation[muscle]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_signal_interpolates_and_holds_ends() {
        let s = SampledSignal::new("x", 0.0, 10.0, vec![0.0, 1.0, 3.0]).unwrap();
        assert_eq!(s.value(-1.0), 0.0);
        assert!((s.value(0.05) - 0.5).abs() < 1e-12);
        assert!((s.value(0.15) - 2.0).abs() < 1e-12);
        assert_eq!(s.value(5.0), 3.0);
    }

    #[test]
    fn sampled_signal_rejects_bad_series() {
        assert!(SampledSignal::new("x", 0.0, 10.0, vec![]).is_err());
        assert!(SampledSignal::new("x", 0.0, 0.0, vec![1.0]).is_err());
        let e = SampledSignal::new("gg", 0.0, 1.0, vec![1.0, f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("sample 1"), "{e}");
    }

    #[test]
    fn breakpoints_are_the_pulse_and_burst_edges() {
        let p = PlantParams::preset("litoria-caerulea").unwrap();
        let ol = OpenLoop::default_strike(&p);
        assert_eq!(ol.next_breakpoint_after(-1.0), -0.010);
        assert_eq!(ol.next_breakpoint_after(0.0), 0.002);
        assert_eq!(ol.next_breakpoint_after(0.002), 0.005);
        assert_eq!(ol.next_breakpoint_after(10.0), f64::INFINITY);
    }

    #[test]
    fn closing_pulse_latches_off_when_the_mouth_shuts() {
        let mut p = PlantParams::preset("litoria-caerulea").unwrap();
        p.strike.jaw.as_mut().unwrap().closing_duration_s = None; // "until the mouth is shut"
        let mut ol = OpenLoop::default_strike(&p);
        let jaw = p.strike.jaw.clone().unwrap();
        assert!((ol.jaw_torque_n_m(0.01) + jaw.opening_torque_n_m).abs() < 1e-18);
        assert!((ol.jaw_torque_n_m(0.05) - jaw.closing_torque_n_m).abs() < 1e-18);
        assert!(!ol.end_of_step(0.05, 0.3));
        assert!(ol.end_of_step(0.09, -1e-4));
        assert_eq!(ol.jaw_torque_n_m(0.1), 0.0);
        ol.reset();
        assert!(ol.jaw_torque_n_m(0.1) > 0.0);
    }
}
