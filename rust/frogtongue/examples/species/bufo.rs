//! `bufo-marinus` strikes for `examples/calibrate_bufo.rs` (docs/model.md §8): a calibration is
//! applied to `litoria-caerulea-soft` (times in ms and torques in dyn·cm at the 30 g size), which
//! is then scaled to a 150 g toad by dynamic similarity
//! (`PlantParams::scaled_dynamically_to_body_mass`: lengths × r, masses × r³, torques × r³,
//! times × r, r = (150/30)^(1/3) = 1.710). The shipped presets/bufo-marinus.toml is [`preset`]
//! of [`SHIPPED`] (`calibrate_bufo -- toml` prints it); [`CALIBRATION`] and
//! [`WITHOUT_PATH_TERMS`] are the best of earlier searches, kept for the record.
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
    /// The lower limit (degrees) of the tongue's joint at the symphysis, tongue1 relative to the
    /// jaw: how far the flipped tongue may fold down past the line of the mandible
    /// (litoria-caerulea-soft's: −90°, the tongue may hang at right angles to the jaw).
    pub symphysis_lower_deg: f64,
}

/// The shipped strike (presets/bufo-marinus.toml): a (1+1) evolution strategy of
/// `calibrate_bufo` from [`WITHOUT_PATH_TERMS`] with the symphysis limit freed (docs/model.md §8
/// gives the stages), rounded by [`rounded`].
pub const SHIPPED: Calibration = Calibration {
    youngs_modulus_pa: 205.0,
    viscosity_pa_s: 3.39,
    max_stretch: 2.11,
    hg_lpo: 1.4,
    opening_dyn_cm: 1238.0,
    opening_onset_ms: 0.7,
    opening_duration_ms: Some(22.9),
    closing_dyn_cm: 745.0,
    closing_onset_ms: 23.0,
    closing_duration_ms: 282.2,
    gg_offset_ms: -1.7,
    hg_onset_ms: 76.2,
    hg_offset_ms: 149.2,
    hg_level: 0.47,
    hyoid_times_ms: [8.5, 63.7, 93.3, 263.7],
    hyoid_forward_mm: 4.91,
    hyoid_back_mm: 5.62,
    symphysis_lower_deg: 26.2,
};

/// The best of the first search with every capture-cycle term (`calibrate_bufo -- de 205 11 60`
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
    symphysis_lower_deg: -90.0,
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
    symphysis_lower_deg: -90.0,
};

/// `c` rounded to the digits of a parameter file at the 30 g size: E to 1 Pa; viscosity, the
/// stop, HG's lpo and the hyoid distances to 0.01; torques to 1 dyn·cm; times to 0.1 ms; the HG
/// level to 0.001; the symphysis limit to 0.1°.
pub fn rounded(c: &Calibration) -> Calibration {
    // x rounded to 1/per (per an integer, so the result is the double nearest the decimal).
    let to = |x: f64, per: f64| (x * per).round() / per;
    let ms = |x: f64| to(x, 10.0);
    Calibration {
        youngs_modulus_pa: to(c.youngs_modulus_pa, 1.0),
        viscosity_pa_s: to(c.viscosity_pa_s, 100.0),
        max_stretch: to(c.max_stretch, 100.0),
        hg_lpo: to(c.hg_lpo, 100.0),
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
        symphysis_lower_deg: to(c.symphysis_lower_deg, 10.0),
    }
}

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
    let tongue1 = p.limits.iter_mut().find(|l| l.joint == p.segments[1].name).expect("the symphysis limit");
    tongue1.lower_rad = Some(c.symphysis_lower_deg.to_radians());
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

/// The header of presets/bufo-marinus.toml (`calibrate_bufo -- toml` prints it before the plant).
pub const PRESET_HEADER: &str = "\
# The inertial elongator Bufo marinus (cane toad; docs/model.md §8). Built from litoria-caerulea-soft
# (chain, muscles, mouth, hyoid) scaled to a 150 g toad [proposed: cane toads are far larger than
# the 30 g tree frog] with dynamic similarity, r = (150/30)^(1/3) = 1.710
# (PlantParams::scaled_dynamically_to_body_mass, the rule of the L-presets, docs/model.md §4.3 and
# §7.4: lengths x r, masses x r^3, torques x r^3, times x r), then calibrated: a very soft tongue,
# a tongue root that cannot fold under the mandible, a fast mouth opening that flings the tongue,
# the hyoglossus and the hyoid that pull it back into the shut mouth. Its default strike shortens
# the tongue first, then stretches it under its own momentum to ~163 % of its rest length (target
# 160-200 %, Noel et al. 2017; Noel & Hu 2018) and 1.7 cm past the jaw tip (~2 cm, Nishikawa &
# Cannatella 1991), and ends with the tongue inside the shut mouth. Generated by
# `cargo run --release -p frogtongue --example calibrate_bufo -- toml` from bufo::SHIPPED
# (examples/species/bufo.rs); do not edit by hand. SI units throughout; the field name carries the unit.
";

/// The shipped plant of a calibration: [`build`] with the preset's description and notes.
pub fn preset(c: &Calibration) -> PlantParams {
    let mut p = build(c);
    p.description = "Bufo marinus, the inertial elongator (150 g): a very soft tongue flung out by a fast mouth \
                     opening stretches to 160-200 % of its rest length, reaches ~2 cm and comes back into the shut \
                     mouth (litoria-caerulea-soft scaled, calibrated strike, see docs/model.md §8)"
        .into();
    p.notes = vec![
        "geometry, masses, muscles, limits, mouth, hyoid: litoria-caerulea-soft scaled to 150 g by dynamic similarity \
         (lengths x r, masses x r^3, torques x r^3, times x r, r = 1.710) [proposed body mass]"
            .into(),
        format!(
            "soft tongue: E = {} Pa [calibrated; far below the leopard frog's 4.2 kPa, Noel et al. 2017], \
             eta = {} Pa*s x r [calibrated], lengths 0.5-{} L [calibrated]",
            c.youngs_modulus_pa, c.viscosity_pa_s, c.max_stretch
        ),
        format!(
            "the tongue root cannot fold under the mandible: tongue1's lower limit {} deg (litoria: -90) [calibrated]",
            c.symphysis_lower_deg
        ),
        format!("HG passive lpo = {} [calibrated] (litoria: 1.3)", c.hg_lpo),
        "default strike (jaw pulses, GG burst end, HG burst, hyoid schedule) [calibrated: peak length \
         160-200 %, reach ~2 cm, tip > 30 g, two phases (Nishikawa & Gans 1996), back in the shut mouth; \
         examples/calibrate_bufo.rs]"
            .into(),
    ];
    p
}
