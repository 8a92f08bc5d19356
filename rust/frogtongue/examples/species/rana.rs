//! `rana-pipiens`'s default strike as the numbers `examples/calibrate_rana.rs` searches
//! (docs/model.md §8): a calibration is applied to the shipped preset (its tissue E = 4.2 kPa,
//! Noel et al. 2017, its 0.5-1.5 L stops and everything but the strike stay), times in ms and
//! torques in dyn·cm as the paper prints them.
use frogtongue::params::{Burst, HyoidKeyframe};
use frogtongue::PlantParams;

/// The searched numbers (times in ms, torques in dyn·cm, distances in mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Tongue tissue viscosity (Pa·s) of every soft segment.
    pub viscosity_pa_s: f64,
    pub opening_dyn_cm: f64,
    pub opening_onset_ms: f64,
    /// None: the opening pulse lasts until the closing onset.
    pub opening_duration_ms: Option<f64>,
    pub closing_dyn_cm: f64,
    pub closing_onset_ms: f64,
    pub closing_duration_ms: f64,
    /// Genioglossus at full excitation from −10 ms to this time.
    pub gg_offset_ms: f64,
    pub hg_onset_ms: f64,
    pub hg_offset_ms: f64,
    pub hg_level: f64,
    /// Hyoid keyframe times: forward reached, forward held until, fully retracted, home.
    pub hyoid_times_ms: [f64; 4],
    /// Hyoid protraction and retraction.
    pub hyoid_forward_mm: f64,
    pub hyoid_back_mm: f64,
}

/// The strike `rana-pipiens` shipped with before this search (the first calibration's random
/// search): its tongue stretches to 128 % but swings down under the head and goes out twice
/// (docs/model.md §8).
pub const BEFORE: Calibration = Calibration {
    viscosity_pa_s: 5.0,
    opening_dyn_cm: 850.0,
    opening_onset_ms: 2.0,
    opening_duration_ms: None,
    closing_dyn_cm: 820.0,
    closing_onset_ms: 35.0,
    closing_duration_ms: 250.0,
    gg_offset_ms: 2.0,
    hg_onset_ms: 73.0,
    hg_offset_ms: 177.0,
    hg_level: 0.25,
    hyoid_times_ms: [32.4, 64.8, 108.0, 237.6],
    hyoid_forward_mm: 2.0,
    hyoid_back_mm: 6.0,
};

/// The calibration rounded to the digits a parameter file carries: torques to 1 dyn·cm, times to
/// 0.1 ms, the HG level to 0.001, hyoid distances to 0.01 mm, viscosity to 0.1 Pa·s. The search
/// scores the rounded numbers, so what it reports is what ships.
pub fn rounded(c: &Calibration) -> Calibration {
    // x rounded to 1/per (per an integer, so the result is the double nearest the decimal).
    let to = |x: f64, per: f64| (x * per).round() / per;
    let ms = |x: f64| to(x, 10.0);
    Calibration {
        viscosity_pa_s: to(c.viscosity_pa_s, 10.0),
        opening_dyn_cm: to(c.opening_dyn_cm, 1.0),
        opening_onset_ms: ms(c.opening_onset_ms),
        opening_duration_ms: c.opening_duration_ms.map(ms),
        closing_dyn_cm: to(c.closing_dyn_cm, 1.0),
        closing_onset_ms: ms(c.closing_onset_ms),
        closing_duration_ms: ms(c.closing_duration_ms),
        gg_offset_ms: ms(c.gg_offset_ms),
        hg_onset_ms: ms(c.hg_onset_ms),
        hg_offset_ms: ms(c.hg_offset_ms),
        hg_level: to(c.hg_level, 1000.0),
        hyoid_times_ms: c.hyoid_times_ms.map(ms),
        hyoid_forward_mm: to(c.hyoid_forward_mm, 100.0),
        hyoid_back_mm: to(c.hyoid_back_mm, 100.0),
    }
}

/// The plant of a calibration: the shipped `rana-pipiens` with the calibration's numbers, times
/// rounded to 0.1 ms and distances to 0.01 mm as they are converted to SI (an integer count of
/// the step over a power of ten: the double a parameter file spells, e.g. 0.0467, not
/// 46.7 × 1e-3 = 0.046700000000000005).
pub fn build(c: &Calibration) -> PlantParams {
    let to_s = |ms: f64| (ms * 10.0).round() / 1e4;
    let to_m = |mm: f64| (mm * 100.0).round() / 1e5;
    let mut p = PlantParams::preset("rana-pipiens").expect("rana-pipiens");
    for s in &mut p.segments[1..] {
        s.axial.as_mut().expect("soft tongue segments").viscosity_pa_s = c.viscosity_pa_s;
    }
    let jaw = p.strike.jaw.as_mut().unwrap();
    jaw.opening_torque_n_m = c.opening_dyn_cm / 1e7;
    jaw.opening_onset_s = to_s(c.opening_onset_ms);
    jaw.opening_duration_s = c.opening_duration_ms.map(to_s);
    jaw.closing_torque_n_m = c.closing_dyn_cm / 1e7;
    jaw.closing_onset_s = to_s(c.closing_onset_ms);
    jaw.closing_duration_s = Some(to_s(c.closing_duration_ms));
    for e in &mut p.strike.excitations {
        match e.muscle.as_str() {
            "gg" => e.bursts[0].offset_s = to_s(c.gg_offset_ms),
            "hg" => {
                e.bursts =
                    vec![Burst { onset_s: to_s(c.hg_onset_ms), offset_s: to_s(c.hg_offset_ms), level: c.hg_level }]
            }
            _ => {}
        }
    }
    let h = p.hyoid.as_mut().unwrap();
    let [t1, t2, t3, t4] = c.hyoid_times_ms.map(to_s);
    let (fwd, back) = (to_m(c.hyoid_forward_mm), -to_m(c.hyoid_back_mm));
    h.keyframes = [(0.0, 0.0), (t1, fwd), (t2, fwd), (t3, back), (t4, 0.0)]
        .map(|(time_s, x)| HyoidKeyframe { time_s, offset_m: [x, 0.0] })
        .to_vec();
    p
}
