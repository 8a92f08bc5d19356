//! The search that calibrated `rana-pipiens`'s default strike (docs/model.md §8) over the numbers
//! of [`rana::Calibration`] (the jaw pulses, the GG burst's end, the HG burst, the hyoid's
//! schedule and the tissue viscosity; E = 4.2 kPa stays Noel et al. 2017's), each candidate built
//! by `examples/species/rana.rs`, rounded to the digits of a parameter file, and measured with
//! `soft::strike_metrics` and the capture-cycle checks of `examples/species/cycle.rs` over 300 ms.
//!
//! The targets: the species' (peak tongue length 120-140 % of rest, Noel et al. 2017, reached
//! under its own momentum: after the tip has passed over the symphysis, while it is out, and at
//! most 10 ms (HG_LAG_MS) into the hyoglossus burst; the genioglossus shortens it first; tip acceleration
//! below 500 g), the mouth's capture cycle (peak gape 35-60° at 40-80 ms, protraction 5-15 mm,
//! the tip back behind the jaw tip before the mouth shuts, shut with the tongue inside by 185 ms
//! and still at 300 ms, no tongue point deeper than 0.2 mm into bone; litoria's gape timing,
//! peak by 70 ms and shut after 100 ms, is not asked of the leopard frog, which catches an insect
//! in under 70 ms, Noel et al. 2017), one gape cycle, and the path of Nishikawa & Gans 1996 (the tip never more than
//! 60° below the jaw tip once over the symphysis, one excursion), each tightened by a margin. The
//! score is the sum of squared, scaled violations (0: every target met with margin), and a
//! candidate scores the **worst** of its rounded numbers and of ROBUST-sized changes of its
//! strength numbers (default ROBUST=0.03: the opening and closing torques and the HG level each
//! × (1 ± 0.03), one at a time), so a calibration that ships is not a knife's edge.
//!
//! * `cargo run --release -p frogtongue --example calibrate_rana -- de GENERATIONS SEED POPULATION`:
//!   differential evolution over the whole box, the start one member of its first population;
//! * `-- SECONDS SEED`: a (1+1) evolution strategy from the start;
//! * `-- eval`: the shipped preset, the strike before this search and the start, each scored;
//! * `-- toml`: the start's plant as a parameter file.
//!
//! The start is START=before (the strike the preset had before this search), START=FILE (a
//! previous run's "x =" line) or the shipped preset's numbers;
//! SHOW_VARIANTS=1 prints every variant's measures.
#[path = "species/cycle.rs"]
mod cycle;
#[path = "species/rana.rs"]
mod rana;
#[path = "species/search.rs"]
mod search;

use frogtongue::{Model, PlantParams};
use rana::Calibration;

/// How many numbers are searched.
const NP: usize = 17;
/// Lower and upper bounds of each searched number, in `to_vec` order.
const BOUNDS: [(f64, f64); NP] = [
    (1.0, 10.0),     // viscosity_pa_s
    (400.0, 1500.0), // opening_dyn_cm
    (0.0, 6.0),      // opening_onset_ms
    (10.0, 80.0),    // opening_duration_ms
    (300.0, 2000.0), // closing_dyn_cm
    (15.0, 80.0),    // closing_onset_ms
    (60.0, 290.0),   // closing_duration_ms
    (-5.0, 20.0),    // gg_offset_ms
    (20.0, 150.0),   // hg_onset_ms
    (40.0, 250.0),   // hg_offset_ms
    (0.02, 0.6),     // hg_level
    (5.0, 80.0),     // hyoid t1
    (10.0, 120.0),   // hyoid t2
    (30.0, 180.0),   // hyoid t3
    (60.0, 280.0),   // hyoid t4
    (0.0, 4.0),      // hyoid_forward_mm
    (0.0, 10.0),     // hyoid_back_mm
];
/// How long a candidate strike is measured: past the 250 ms of the species tests, so a mouth
/// that opens again after it has shut counts.
const DURATION_S: f64 = 0.30;

fn to_vec(c: &Calibration) -> [f64; NP] {
    let h = c.hyoid_times_ms;
    [
        c.viscosity_pa_s,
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
    ]
}

fn from_vec(x: &[f64; NP]) -> Calibration {
    Calibration {
        viscosity_pa_s: x[0],
        opening_dyn_cm: x[1],
        opening_onset_ms: x[2],
        opening_duration_ms: Some(x[3]),
        closing_dyn_cm: x[4],
        closing_onset_ms: x[5],
        closing_duration_ms: x[6],
        gg_offset_ms: x[7],
        hg_onset_ms: x[8],
        hg_offset_ms: x[9],
        hg_level: x[10],
        hyoid_times_ms: [x[11], x[12], x[13], x[14]],
        hyoid_forward_mm: x[15],
        hyoid_back_mm: x[16],
    }
}

/// The numbers of the shipped preset (read back from it).
fn shipped() -> Calibration {
    let p = PlantParams::preset("rana-pipiens").expect("rana-pipiens");
    let jaw = p.strike.jaw.as_ref().unwrap();
    let burst = |m: &str| p.strike.excitations.iter().find(|e| e.muscle == m).unwrap().bursts[0];
    let (gg, hg) = (burst("gg"), burst("hg"));
    let k = &p.hyoid.as_ref().unwrap().keyframes;
    Calibration {
        viscosity_pa_s: p.segments[1].axial.as_ref().unwrap().viscosity_pa_s,
        opening_dyn_cm: jaw.opening_torque_n_m * 1e7,
        opening_onset_ms: jaw.opening_onset_s * 1e3,
        opening_duration_ms: jaw.opening_duration_s.map(|d| d * 1e3),
        closing_dyn_cm: jaw.closing_torque_n_m * 1e7,
        closing_onset_ms: jaw.closing_onset_s * 1e3,
        closing_duration_ms: jaw.closing_duration_s.unwrap() * 1e3,
        gg_offset_ms: gg.offset_s * 1e3,
        hg_onset_ms: hg.onset_s * 1e3,
        hg_offset_ms: hg.offset_s * 1e3,
        hg_level: hg.level,
        hyoid_times_ms: [k[1].time_s, k[2].time_s, k[3].time_s, k[4].time_s].map(|t| t * 1e3),
        hyoid_forward_mm: k[1].offset_m[0] * 1e3,
        hyoid_back_mm: -k[3].offset_m[0] * 1e3,
    }
}

/// How far into the hyoglossus burst the longest tongue may come: HG_LAG_MS, default 10 ms.
fn hg_lag_s() -> f64 {
    std::env::var("HG_LAG_MS").map_or(10.0, |v| v.parse().expect("HG_LAG_MS")) * 1e-3
}

/// The score of one plant (lower is better; 0 meets every target with margin) and its description.
fn score_plant(model: &Model, hg_onset_s: f64) -> search::Scored {
    let Ok(m) = frogtongue::soft::strike_metrics(model, DURATION_S) else { return (1e9, "diverged".into()) };
    let Some(cc) = cycle::capture_cycle(model, DURATION_S, 1.0) else { return (1e9, "diverged".into()) };
    let band = |x: f64, lo: f64, hi: f64, s: f64| ((lo - x).max(0.0) + (x - hi).max(0.0)) / s;
    let flag = |bad: bool| f64::from(bad);
    let mut terms = vec![
        // The species: 120-140 % (Noel et al. 2017), under its own momentum.
        band(m.peak_length, 1.23, 1.37, 0.01),
        // (NaN-safe: a tip that never passes over the symphysis fails.)
        flag(m.peak_length_s.partial_cmp(&m.passes_symphysis_s) != Some(std::cmp::Ordering::Greater)),
        (m.peak_length_s - hg_onset_s - hg_lag_s()).max(0.0) / 0.005,
        (m.min_length_before_symphysis - 0.985).max(0.0) / 0.005,
        // The mouth: no bone crossed, the capture cycle's gape and reach.
        (m.max_depth_m - 0.15e-3).max(0.0) / 0.02e-3,
        band(m.peak_gape_deg, 37.0, 58.0, 1.0),
        band(m.peak_gape_s, 0.040, 0.080, 0.002),
        band(m.protraction_m, 0.006, 0.014, 0.001),
        // A tongue that never passes over the symphysis is no strike at all (worse than any whip).
        if m.passes_symphysis_s.is_nan() { 30.0 } else { 0.0 },
        (-cc.min_tip_x_m).max(0.0) / 2e-3,
        // A fling, not a blow: the tip's peak acceleration (second differences at 0.1 ms, which
        // count every knock on bone) below 500 g; the shipped strike before this search: 277 g.
        (m.peak_tip_acceleration_g - 500.0).max(0.0) / 100.0,
        // The path: no whip under the head, one excursion, one gape cycle.
        (cc.steepest_deg - 50.0).max(0.0) / 5.0,
        cc.second_excursion_m / 1e-3,
        (cc.reopen_deg - 5.0).max(0.0) / 2.0,
        (cc.open_after_shut_deg - 2.0).max(0.0) / 1.0,
    ];
    match cc.shut_s {
        None => terms.push(5.0 + cc.end_gape_deg / 5.0),
        Some(ts) => {
            terms.push(band(ts, 0.090, 0.185, 0.005));
            terms.push(if cc.back_s.is_some_and(|tb| tb < ts) { 0.0 } else { 1.0 + cc.tip_ahead_at_shut_m / 1e-3 });
            // Stretched while out: the longest tongue comes before the tip is back behind the jaw tip.
            terms.push(cc.back_s.map_or(1.0, |tb| (m.peak_length_s - tb).max(0.0) / 0.002));
            terms.push(cc.outside_at_shut_m / 0.5e-3);
        }
    }
    terms.push(if m.shut_inside_s.is_finite() {
        band(m.shut_inside_s, 0.090, 0.185, 0.005) + flag(m.peak_length_s >= m.shut_inside_s)
    } else {
        3.0
    });
    terms.push(if m.inside_at_end { 0.0 } else { 1.0 + cc.end_gape_deg.max(0.0) / 5.0 + cc.outside_at_end_m / 1e-3 });
    let s: f64 = terms.iter().map(|t| t * t).sum();
    let d = format!(
        "peak {:.3} at {:.1} ms (passes {:.1}, HG {:.1}) | min {:.3} at {:.1} | gape {:.1} at {:.1} reopen {:.1} after shut {:.1} | \
         protr {:.1} mm min tip x {:.1} mm | steepest {:.0} deg again {:.1} mm | depth {:.3} mm | shut {:?} inside {:.1} back {:?} \
         out@shut {:.2} mm | inside_at_end {} | acc {:.0} g | terms {:?}",
        m.peak_length,
        m.peak_length_s * 1e3,
        m.passes_symphysis_s * 1e3,
        hg_onset_s * 1e3,
        m.min_length_before_symphysis,
        m.min_length_s * 1e3,
        m.peak_gape_deg,
        m.peak_gape_s * 1e3,
        cc.reopen_deg,
        cc.open_after_shut_deg,
        m.protraction_m * 1e3,
        cc.min_tip_x_m * 1e3,
        cc.steepest_deg,
        cc.second_excursion_m * 1e3,
        m.max_depth_m * 1e3,
        cc.shut_s.map(|t| (t * 1e4).round() / 10.0),
        m.shut_inside_s * 1e3,
        cc.back_s.map(|t| (t * 1e4).round() / 10.0),
        cc.outside_at_shut_m * 1e3,
        m.inside_at_end,
        m.peak_tip_acceleration_g,
        terms.iter().map(|t| (t * 100.0).round() / 100.0).collect::<Vec<_>>(),
    );
    (s, d)
}

/// The score of a calibration as it ships (rounded): the worst over the rounded numbers and
/// their ROBUST-sized changes. The description is the rounded numbers' own.
fn score(c: &Calibration) -> search::Scored {
    let v = to_vec(c);
    // Ordered times: bursts and hyoid keyframes.
    if v[9] < v[8] + 5.0 || !(v[11] < v[12] && v[12] < v[13] && v[13] < v[14]) {
        return (1e9, "unordered".into());
    }
    let c = rana::rounded(c);
    let robust: f64 = std::env::var("ROBUST").map_or(0.03, |v| v.parse().expect("ROBUST"));
    let mut variants = vec![c];
    if robust > 0.0 {
        for f in [1.0 - robust, 1.0 + robust] {
            variants.push(Calibration { opening_dyn_cm: c.opening_dyn_cm * f, ..c });
            variants.push(Calibration { closing_dyn_cm: c.closing_dyn_cm * f, ..c });
            variants.push(Calibration { hg_level: c.hg_level * f, ..c });
        }
    }
    search::worst_of(&variants, |v| match Model::new(rana::build(v)) {
        Ok(model) => score_plant(&model, v.hg_onset_ms * 1e-3),
        Err(_) => (1e9, "invalid".into()),
    })
}

fn score_x(x: &[f64]) -> search::Scored {
    score(&from_vec(x.try_into().expect("NP numbers")))
}

/// The start: START=before (the strike before this search, [`rana::BEFORE`]), START=FILE or the
/// shipped preset's numbers.
fn start() -> [f64; NP] {
    if std::env::var("START").is_ok_and(|v| v == "before") {
        return to_vec(&rana::BEFORE);
    }
    search::start_from_env(to_vec(&shipped()).to_vec()).try_into().expect("NP numbers")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("eval") => {
            let model = Model::preset("rana-pipiens").unwrap();
            let hg = shipped().hg_onset_ms * 1e-3;
            let (s, d) = score_plant(&model, hg);
            println!("shipped preset (as loaded): score {s:.4}\n{d}");
            for (name, c) in [("shipped, rounded + variants", shipped()), ("BEFORE", rana::BEFORE)] {
                let (s, d) = score(&c);
                println!("{name}: score {s:.4}\n{d}");
            }
            if std::env::var("START").is_ok() {
                let (s, d) = score(&from_vec(&start()));
                println!("START: score {s:.4}\n{d}\n{:#?}", rana::rounded(&from_vec(&start())));
            }
        }
        Some("toml") => print!("{}", rana::build(&rana::rounded(&from_vec(&start()))).to_toml_string()),
        Some("de") => {
            let generations: usize = args.get(1).map_or(150, |a| a.parse().expect("GENERATIONS"));
            let seed: u64 = args.get(2).map_or(1, |a| a.parse().expect("SEED"));
            let population: usize = args.get(3).map_or(40, |a| a.parse().expect("POPULATION"));
            let best = search::de(&BOUNDS, &start(), &score_x, generations, seed, population);
            println!("{:#?}", rana::rounded(&from_vec(best[..].try_into().expect("NP numbers"))));
        }
        _ => {
            let seconds: f64 = args.first().map_or(600.0, |a| a.parse().expect("SECONDS"));
            let seed: u64 = args.get(1).map_or(1, |a| a.parse().expect("SEED"));
            let best = search::local(&BOUNDS, &start(), &score_x, seconds, seed);
            println!("{:#?}", rana::rounded(&from_vec(best[..].try_into().expect("NP numbers"))));
        }
    }
}
