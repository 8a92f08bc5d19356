//! The search that calibrated `bufo-marinus`'s default strike (docs/model.md §8) over the numbers
//! of [`bufo::Calibration`], each candidate built by `examples/species/bufo.rs` and measured with
//! `soft::strike_metrics` and the capture-cycle checks of `examples/species/cycle.rs` over
//! 250 ms × r. The score is the sum of squared, scaled target violations (0: every target met
//! with margin); a candidate is scored on its numbers rounded to a parameter file's digits, and
//! with ROBUST=f (default 0) by the worst of them and of its jaw torques and HG level changed by
//! ±f, one at a time.
//!
//! * `cargo run --release -p frogtongue --example calibrate_bufo -- de GENERATIONS SEED POPULATION`:
//!   a global search, differential evolution (`frogtongue::fit::de_maximize_from`, best/1/bin)
//!   over the whole box, the start one member of its first population;
//! * `-- SECONDS SEED`: a local (1+1) evolution strategy with the 1/5 success rule from the start;
//! * `-- eval` scores the shipped preset as loaded, [`bufo::SHIPPED`] rounded and with its
//!   variants, and the two earlier candidates of `examples/species/bufo.rs` as they stand;
//! * `-- toml` prints the start's plant, rounded, as the preset file (with START unset: the
//!   shipped presets/bufo-marinus.toml, byte for byte).
//!
//! The start is START=FILE (the 21 numbers of a previous run's "x =" line) or
//! [`bufo::SHIPPED`]. Both searches print the best as the 21 numbers and, rounded, as a Rust
//! literal. SHOW_VARIANTS=1 prints every variant's measures.
#[path = "species/bufo.rs"]
mod bufo;
#[path = "species/cycle.rs"]
mod cycle;
#[path = "species/search.rs"]
mod search;

use bufo::Calibration;
use cycle::capture_cycle;
use frogtongue::Model;

/// Lower and upper bounds of each searched number, in `to_vec` order.
const BOUNDS: [(f64, f64); NP] = [
    (200.0, 3000.0), // youngs_modulus_pa
    (0.2, 10.0),     // viscosity_pa_s
    (1.8, 2.6),      // max_stretch
    (1.3, 3.0),      // hg_lpo
    (400.0, 1500.0), // opening_dyn_cm
    (0.0, 6.0),      // opening_onset_ms
    (10.0, 150.0),   // opening_duration_ms
    (300.0, 4000.0), // closing_dyn_cm
    (20.0, 120.0),   // closing_onset_ms
    (60.0, 400.0),   // closing_duration_ms
    (-5.0, 30.0),    // gg_offset_ms
    (20.0, 180.0),   // hg_onset_ms
    (40.0, 260.0),   // hg_offset_ms
    (0.02, 0.6),     // hg_level
    (5.0, 80.0),     // hyoid t1
    (5.0, 120.0),    // hyoid t2
    (20.0, 200.0),   // hyoid t3
    (40.0, 300.0),   // hyoid t4
    (0.0, 5.0),      // hyoid_forward_mm
    (0.0, 20.0),     // hyoid_back_mm
    (-90.0, 60.0),   // symphysis_lower_deg
];
/// How many numbers are searched.
const NP: usize = 21;

fn to_vec(c: &Calibration) -> [f64; NP] {
    let h = c.hyoid_times_ms;
    [
        c.youngs_modulus_pa,
        c.viscosity_pa_s,
        c.max_stretch,
        c.hg_lpo,
        c.opening_dyn_cm,
        c.opening_onset_ms,
        c.opening_duration_ms.unwrap_or(c.closing_onset_ms - c.opening_onset_ms),
        c.closing_dyn_cm,
        c.closing_onset_ms,
        c.closing_duration_ms,
        c.gg_offset_ms,
        c.hg_onset_ms,
        c.hg_offset_ms,
        c.hg_level,
        h[0],
        h[1],
        h[2],
        h[3],
        c.hyoid_forward_mm,
        c.hyoid_back_mm,
        c.symphysis_lower_deg,
    ]
}

fn from_vec(x: &[f64; NP]) -> Calibration {
    Calibration {
        youngs_modulus_pa: x[0],
        viscosity_pa_s: x[1],
        max_stretch: x[2],
        hg_lpo: x[3],
        opening_dyn_cm: x[4],
        opening_onset_ms: x[5],
        opening_duration_ms: Some(x[6]),
        closing_dyn_cm: x[7],
        closing_onset_ms: x[8],
        closing_duration_ms: x[9],
        gg_offset_ms: x[10],
        hg_onset_ms: x[11],
        hg_offset_ms: x[12],
        hg_level: x[13],
        hyoid_times_ms: [x[14], x[15], x[16], x[17]],
        hyoid_forward_mm: x[18],
        hyoid_back_mm: x[19],
        symphysis_lower_deg: x[20],
    }
}

/// Score a calibration as given (lower is better; 0 meets every target with margin) and describe it.
fn score_one(c: &Calibration) -> (f64, String) {
    let v = to_vec(c);
    // Ordered times: bursts and hyoid keyframes.
    if v[12] < v[11] + 5.0 || !(v[14] < v[15] && v[15] < v[16] && v[16] < v[17]) {
        return (1e9, "unordered".into());
    }
    let Ok(model) = Model::new(bufo::build(c)) else { return (1e9, "invalid".into()) };
    score_model(&model, c.hg_onset_ms)
}

/// Score a plant's default strike (`hg_onset_ms`: its HG burst's onset at the 30 g size).
fn score_model(model: &Model, hg_onset_ms: f64) -> (f64, String) {
    let r = bufo::time_factor();
    let duration = bufo::duration_s();
    let Ok(m) = frogtongue::soft::strike_metrics(model, duration) else { return (1e9, "diverged".into()) };
    let cc = match capture_cycle(model, duration, r) {
        Some(cc) => cc,
        None => return (1e9, "diverged".into()),
    };
    let band = |x: f64, lo: f64, hi: f64, s: f64| ((lo - x).max(0.0) + (x - hi).max(0.0)) / s;
    let mut terms = vec![
        band(m.peak_length, 1.64, 1.96, 0.03),
        band(m.protraction_m, 0.0175, 0.0235, 0.001),
        (40.0 - m.peak_tip_acceleration_g).max(0.0) / 5.0 + (m.peak_tip_acceleration_g - 500.0).max(0.0) / 50.0,
        (m.min_length_before_symphysis - 0.96).max(0.0) / 0.005 + f64::from(m.min_length_s >= m.passes_symphysis_s),
        // Inertial: the longest tongue comes after the tip has passed over the symphysis.
        f64::from(m.peak_length_s.partial_cmp(&m.passes_symphysis_s) != Some(std::cmp::Ordering::Greater)),
        (m.max_depth_m - 0.15e-3).max(0.0) / 0.02e-3,
        // A frog's capture cycle, not any path that ends inside: about the mouth's peak gape
        // target (35-60°, angles unchanged by the scaling) and the tongue kept in front of the jaw
        // joint (it flips forward over the symphysis; it does not swing round under the head).
        band(m.peak_gape_deg, 36.0, 63.0, 2.0),
        band(m.peak_gape_s, 0.040 * r, 0.070 * r, 0.005),
        (-cc.min_tip_x_m).max(0.0) / 2e-3,
        // Straight from mouth to prey and back (Nishikawa & Gans 1996: relative to the head the
        // tip runs straight from the mouth to the prey): no whip under the head, one excursion.
        (cc.steepest_deg - 60.0).max(0.0) / 5.0,
        cc.second_excursion_m / 1e-3,
        // One gape cycle: after its peak the mouth does not open again by more than 5° (before
        // it shuts), nor by more than 2° after it has shut.
        (cc.reopen_deg - 5.0).max(0.0) / 2.0,
        (cc.open_after_shut_deg - 2.0).max(0.0) / 1.0,
        // Elongation under its own momentum: the longest tongue comes before the hyoglossus
        // burst starts (so the stretch is the fling's, not a recoil from a hyoglossus squeeze).
        (m.peak_length_s - hg_onset_ms * r * 1e-3).max(0.0) / 0.005,
    ];
    match cc.shut_s {
        None => terms.push(5.0 + cc.end_gape_deg / 5.0),
        Some(ts) => {
            terms.push(band(ts, 0.105 * r, 0.235 * r, 0.01));
            // Preferably nearer the 130-280 ms gape cycles of Nishikawa & Cannatella 1991.
            terms.push((ts - 0.28).max(0.0) / 0.1);
            terms.push(if cc.back_s.is_some_and(|tb| tb < ts) { 0.0 } else { 1.0 + cc.tip_ahead_at_shut_m / 1e-3 });
            terms.push(cc.outside_at_shut_m / 0.5e-3);
        }
    }
    terms.push(if m.inside_at_end { 0.0 } else { 1.0 + cc.end_gape_deg.max(0.0) / 5.0 + cc.outside_at_end_m / 1e-3 });
    // LENIENT=1: without the single-gape-cycle, peak-gape-time and peak-before-HG terms.
    if std::env::var("LENIENT").is_ok() {
        for k in [7, 11, 13] {
            terms[k] = 0.0;
        }
    }
    let s: f64 = terms.iter().map(|t| t * t).sum();
    let d = format!(
        "gape {:.1} at {:.1} reopen {:.1} after shut {:.1} | min tip x {:.1} mm steepest {:.0} deg again {:.1} mm | peak {:.3} at {:.1} ms | protr {:.1} mm | acc {:.0} g | min {:.3} at {:.1} (passes {:.1}) | depth {:.3} mm | \
         shut {:?} back {:?} out@shut {:.1} mm | inside_at_end {} end gape {:.1} | terms {:?}",
        m.peak_gape_deg,
        m.peak_gape_s * 1e3,
        cc.reopen_deg,
        cc.open_after_shut_deg,
        cc.min_tip_x_m * 1e3,
        cc.steepest_deg,
        cc.second_excursion_m * 1e3,
        m.peak_length,
        m.peak_length_s * 1e3,
        m.protraction_m * 1e3,
        m.peak_tip_acceleration_g,
        m.min_length_before_symphysis,
        m.min_length_s * 1e3,
        m.passes_symphysis_s * 1e3,
        m.max_depth_m * 1e3,
        cc.shut_s.map(|t| (t * 1e4).round() / 10.0),
        cc.back_s.map(|t| (t * 1e4).round() / 10.0),
        cc.outside_at_shut_m * 1e3,
        m.inside_at_end,
        cc.end_gape_deg,
        terms.iter().map(|t| (t * 100.0).round() / 100.0).collect::<Vec<_>>(),
    );
    (s, d)
}

/// The score of a calibration as it would ship: the worst over its numbers rounded
/// ([`bufo::rounded`]) and ROBUST-sized changes of its strength numbers (ROBUST, default 0: the
/// opening and closing torques and the HG level each × (1 ± ROBUST), one at a time). The
/// description is the rounded numbers' own; SHOW_VARIANTS=1 prints every variant's.
fn score(c: &Calibration) -> (f64, String) {
    let c = bufo::rounded(c);
    let robust: f64 = std::env::var("ROBUST").map_or(0.0, |v| v.parse().expect("ROBUST"));
    let mut variants = vec![c];
    if robust > 0.0 {
        for f in [1.0 - robust, 1.0 + robust] {
            variants.push(Calibration { opening_dyn_cm: c.opening_dyn_cm * f, ..c });
            variants.push(Calibration { closing_dyn_cm: c.closing_dyn_cm * f, ..c });
            variants.push(Calibration { hg_level: c.hg_level * f, ..c });
        }
    }
    search::worst_of(&variants, score_one)
}

/// The start: START=FILE (a previous run's "x =" line) or [`bufo::SHIPPED`].
fn start() -> [f64; NP] {
    search::start_from_env(to_vec(&bufo::SHIPPED).to_vec()).try_into().expect("21 numbers")
}

/// The score of a searched vector.
fn score_x(x: &[f64]) -> search::Scored {
    score(&from_vec(x.try_into().expect("NP numbers")))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().is_some_and(|a| a == "eval") {
        let model = Model::preset("bufo-marinus").expect("bufo-marinus");
        let (s, d) = score_model(&model, bufo::SHIPPED.hg_onset_ms);
        println!("shipped preset (as loaded): score {s:.4}\n{d}");
        let (s, d) = score(&bufo::SHIPPED);
        println!("SHIPPED, rounded + variants: score {s:.4}\n{d}");
        for (name, c) in [("CALIBRATION", bufo::CALIBRATION), ("WITHOUT_PATH_TERMS", bufo::WITHOUT_PATH_TERMS)] {
            let (s, d) = score_one(&c);
            println!("{name}: score {s:.4}\n{d}");
        }
        if std::env::var("START").is_ok() {
            let (s, d) = score(&from_vec(&start()));
            println!("START (rounded): score {s:.4}\n{d}\n{:#?}", bufo::rounded(&from_vec(&start())));
        }
        return;
    }
    if args.first().is_some_and(|a| a == "toml") {
        // The plant of START (or `bufo::SHIPPED`), rounded, as a parameter file.
        let c = bufo::rounded(&from_vec(&start()));
        print!("{}{}", bufo::PRESET_HEADER, bufo::preset(&c).to_toml_string());
        return;
    }
    if args.first().is_some_and(|a| a == "de") {
        let generations: usize = args.get(1).map_or(200, |a| a.parse().expect("GENERATIONS"));
        let seed: u64 = args.get(2).map_or(1, |a| a.parse().expect("SEED"));
        let population: usize = args.get(3).map_or(60, |a| a.parse().expect("POPULATION"));
        let best = search::de(&BOUNDS, &start(), &score_x, generations, seed, population);
        println!("{:#?}", bufo::rounded(&from_vec(best[..].try_into().expect("NP numbers"))));
        return;
    }
    let seconds: f64 = args.first().map_or(600.0, |a| a.parse().expect("SECONDS"));
    let seed: u64 = args.get(1).map_or(1, |a| a.parse().expect("SEED"));
    let best = search::local(&BOUNDS, &start(), &score_x, seconds, seed);
    println!("{:#?}", from_vec(best[..].try_into().expect("NP numbers")));
}
