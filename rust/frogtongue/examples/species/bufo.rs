//! Candidate `bufo-marinus` strikes for `examples/calibrate_bufo.rs` (docs/model.md §8): a
//! calibration is applied to `litoria-caerulea-soft` (times in ms and torques in dyn·cm at the
//! 30 g size), which is then scaled to a 150 g toad by dynamic similarity
//! (`PlantParams::scaled_dynamically_to_body_mass`: lengths × r, masses × r³, torques × r³,
//! times × r, r = (150/30)^(1/3) = 1.710). The shipped presets/bufo-marinus.toml is not built
//! from these: neither candidate below meets every target (docs/model.md §8).
use frogtongue::params::{Burst, HyoidKeyframe, Passive};
use frogtongue::PlantParams;

/// The body mass of the toad [proposed: cane toads are far larger than the 30 g tree frog].
pub const BODY_MASS_KG: f64 = 0.150;

/// The calibrated numbers, at the 30 g size before the scaling (times in ms, torques in dyn·cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Tongue tissue: Young's modulus (Pa), viscosity before the × r of the scaling (Pa·s), and
    /// the upper length stop as a multiple of each segment's rest length.
    pub youngs_modulus_pa: f64,
    pub viscosity_pa_s: f64,
    pub max_stretch: f64,
    /// The hyoglossus' passive curve: length (× L_opt) where it reaches its ppo.
    pub hg_lpo: f64,
    pub opening_dyn_cm: f64,
    pub opening_onset_ms: f64,
    /// None: the opening pulse lasts until the closing onset.
    pub opening_duration_ms: Option<f64>,
    pub closing_dyn_cm: f64,
    pub closing_onset_ms: f64,
    pub closing_duration_ms: f64,
    /// Genioglossus at full excitation from litoria's −10 ms to this time.
    pub gg_offset_ms: f64,
    pub hg_onset_ms: f64,
    pub hg_offset_ms: f64,
    pub hg_level: f64,
    /// Hyoid keyframe times (ms; litoria's: 30, 60, 100, 220): forward reached, forward held
    /// until, fully retracted, home.
    pub hyoid_times_ms: [f64; 4],
    /// Hyoid protraction and retraction (mm, litoria's: 2 forward, 6 back).
    pub hyoid_forward_mm: f64,
    pub hyoid_back_mm: f64,
}

/// The best of the search with every capture-cycle term (`calibrate_bufo -- de 205 11 60`
/// from the numbers of the search's first version, 12,360 candidates, 25 min on one core): a
/// frog's cycle (one gape cycle, one excursion, the tip never more than 60° below the jaw tip,
/// the tongue back in the shut mouth), but a peak tongue length of 152 %, 13.7 mm of
/// protraction and 0.21 mm into bone, short of the elongation, reach and depth targets.
pub const CALIBRATION: Calibration = Calibration {
    youngs_modulus_pa: 627.8117137220995,
    viscosity_pa_s: 7.365378921074498,
    max_stretch: 2.5649898236647926,
    hg_lpo: 1.4013501163236453,
    opening_dyn_cm: 1486.557618419094,
    opening_onset_ms: 2.340324543235733,
    opening_duration_ms: Some(149.55141310936366),
    closing_dyn_cm: 2726.9092742059893,
    closing_onset_ms: 20.34543205073771,
    closing_duration_ms: 268.32764207175506,
    gg_offset_ms: 4.063614391857027,
    hg_onset_ms: 179.9781392620356,
    hg_offset_ms: 238.14564240877087,
    hg_level: 0.027995765321839675,
    hyoid_times_ms: [6.147063243739872, 12.13923362294552, 64.3502604310471, 208.00146852283802],
    hyoid_forward_mm: 0.45573320710990567,
    hyoid_back_mm: 19.591364452117794,
};

/// The best found without the two path terms (no 60° limit, excursions not counted; a
/// differential evolution `de` from the search's first version, refined by the (1+1) strategy,
/// rounded to four digits): 168 % before the hyoglossus burst, back in the shut mouth
/// at 385 ms, but the tongue whips down to 61 mm below the jaw line and is flung out a second time
/// (`calibrate_bufo -- eval` prints both).
pub const WITHOUT_PATH_TERMS: Calibration = Calibration {
    youngs_modulus_pa: 266.7,
    viscosity_pa_s: 2.513,
    max_stretch: 1.865,
    hg_lpo: 1.472,
    opening_dyn_cm: 1349.0,
    opening_onset_ms: 2.269,
    opening_duration_ms: Some(25.92),
    closing_dyn_cm: 546.8,
    closing_onset_ms: 23.62,
    closing_duration_ms: 357.7,
    gg_offset_ms: 2.673,
    hg_onset_ms: 95.93,
    hg_offset_ms: 184.8,
    hg_level: 0.5156,
    hyoid_times_ms: [27.83, 35.12, 110.9, 214.1],
    hyoid_forward_mm: 4.955,
    hyoid_back_mm: 3.79,
};

/// How long a candidate strike is measured (250 ms × r): a toad's capture cycle is slower than
/// the tree frog's by the time factor of dynamic similarity.
pub fn duration_s() -> f64 {
    0.25 * time_factor()
}

/// The dynamic-similarity factor r = (150 g / 30 g)^(1/3).
pub fn time_factor() -> f64 {
    (BODY_MASS_KG / PlantParams::preset("litoria-caerulea-soft").unwrap().body_mass_kg.unwrap()).cbrt()
}

/// The plant of a calibration.
pub fn build(c: &Calibration) -> PlantParams {
    let mut p = PlantParams::preset("litoria-caerulea-soft").expect("litoria-caerulea-soft");
    for s in &mut p.segments[1..] {
        let ax = s.axial.as_mut().expect("soft tongue segments");
        ax.youngs_modulus_pa = c.youngs_modulus_pa;
        ax.viscosity_pa_s = c.viscosity_pa_s;
        ax.max_length_m = c.max_stretch * s.length_m;
    }
    let hg = p.muscle_index("hg").unwrap();
    if let Passive::Exponential { lpo, .. } = &mut p.muscles[hg].passive {
        *lpo = c.hg_lpo;
    }
    let jaw = p.strike.jaw.as_mut().unwrap();
    jaw.opening_torque_n_m = c.opening_dyn_cm * 1e-7;
    jaw.opening_onset_s = c.opening_onset_ms * 1e-3;
    jaw.opening_duration_s = c.opening_duration_ms.map(|d| d * 1e-3);
    jaw.closing_torque_n_m = c.closing_dyn_cm * 1e-7;
    jaw.closing_onset_s = c.closing_onset_ms * 1e-3;
    jaw.closing_duration_s = Some(c.closing_duration_ms * 1e-3);
    for e in &mut p.strike.excitations {
        match e.muscle.as_str() {
            "gg" => e.bursts[0].offset_s = c.gg_offset_ms * 1e-3,
            "hg" => {
                e.bursts =
                    vec![Burst { onset_s: c.hg_onset_ms * 1e-3, offset_s: c.hg_offset_ms * 1e-3, level: c.hg_level }]
            }
            _ => {}
        }
    }
    let h = p.hyoid.as_mut().unwrap();
    let [t1, t2, t3, t4] = c.hyoid_times_ms.map(|t| t * 1e-3);
    let (fwd, back) = (c.hyoid_forward_mm * 1e-3, -c.hyoid_back_mm * 1e-3);
    h.keyframes = [(0.0, 0.0), (t1, fwd), (t2, fwd), (t3, back), (t4, 0.0)]
        .map(|(time_s, x)| HyoidKeyframe { time_s, offset_m: [x, 0.0] })
        .to_vec();
    let mut p = p.scaled_dynamically_to_body_mass(BODY_MASS_KG, "bufo-marinus").expect("scaling");
    p.description = "Bufo marinus candidate strike (examples/calibrate_bufo.rs): litoria-caerulea-soft, calibrated \
                     at 30 g and scaled to 150 g by dynamic similarity"
        .into();
    p
}
