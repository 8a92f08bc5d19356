//! The search that calibrated `bufo-marinus`'s default strike (docs/model.md §8) over the numbers
//! of [`bufo::Calibration`], each candidate built by `examples/species/bufo.rs` and measured with
//! `soft::strike_metrics` and the capture-cycle checks of `tests/species.rs` over 250 ms × r.
//! The score is the sum of squared, scaled target violations (0: every target met with margin).
//!
//! * `cargo run --release -p frogtongue --example calibrate_bufo -- de GENERATIONS SEED POPULATION`:
//!   a global search, differential evolution (`frogtongue::fit::de_maximize_from`, best/1/bin)
//!   over the whole box, the start one member of its first population;
//! * `-- SECONDS SEED`: a local (1+1) evolution strategy with the 1/5 success rule from the start;
//! * `-- eval` scores the two candidates of `examples/species/bufo.rs`, `-- toml` prints the
//!   start's plant as a parameter file (for `soft_strike`).
//!
//! The start is START=FILE (the 20 numbers of a previous run's "x =" line) or
//! `bufo::CALIBRATION`. Both searches print the best as the 20 numbers and as a Rust literal.
#[path = "species/bufo.rs"]
mod bufo;

use bufo::Calibration;
use frogtongue::{simulate, Model, OpenLoop, SimOptions};
use rand::{RngExt, SeedableRng};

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
];
/// How many numbers are searched.
const NP: usize = 20;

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
    }
}

/// Score a calibration (lower is better; 0 meets every target with margin) and describe it.
fn score(c: &Calibration) -> (f64, String) {
    let v = to_vec(c);
    // Ordered times: bursts and hyoid keyframes.
    if v[12] < v[11] + 5.0 || !(v[14] < v[15] && v[15] < v[16] && v[16] < v[17]) {
        return (1e9, "unordered".into());
    }
    let p = bufo::build(c);
    let r = bufo::time_factor();
    let Ok(model) = Model::new(p) else { return (1e9, "invalid".into()) };
    let duration = bufo::duration_s();
    let Ok(m) = frogtongue::soft::strike_metrics(&model, duration) else { return (1e9, "diverged".into()) };
    let cc = match capture_cycle(&model, duration) {
        Some(cc) => cc,
        None => return (1e9, "diverged".into()),
    };
    let band = |x: f64, lo: f64, hi: f64, s: f64| ((lo - x).max(0.0) + (x - hi).max(0.0)) / s;
    let mut terms = vec![
        band(m.peak_length, 1.64, 1.96, 0.03),
        band(m.protraction_m, 0.0175, 0.0235, 0.001),
        (40.0 - m.peak_tip_acceleration_g).max(0.0) / 5.0,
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
        (m.peak_length_s - c.hg_onset_ms * r * 1e-3).max(0.0) / 0.005,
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

struct Cycle {
    shut_s: Option<f64>,
    back_s: Option<f64>,
    tip_ahead_at_shut_m: f64,
    outside_at_shut_m: f64,
    outside_at_end_m: f64,
    end_gape_deg: f64,
    min_tip_x_m: f64,
    /// The steepest the tip hangs below the jaw tip while it is out (degrees below the head's x
    /// axis of the line jaw tip -> tongue tip, over the samples from the tip's first pass over the
    /// symphysis to the mouth's first shutting with the two more than 5 mm × r apart; 180° is
    /// straight back): the tip runs out toward the prey, it does not whip down under the head.
    steepest_deg: f64,
    /// How far (m) the tip goes out again past 30 % of its peak protraction after it has once
    /// come back inside 15 % (0: one excursion).
    second_excursion_m: f64,
    reopen_deg: f64,
    open_after_shut_deg: f64,
}

/// The mouth issue's capture-cycle checks (as `tests/test_mouth.py` and `tests/species.rs`):
/// after the peak gape, the first time the mouth shuts (gape ≤ 1°) and the first time the tip is
/// behind the jaw tip; how far the tongue joints are outside the mouth then and at the end.
fn capture_cycle(model: &Model, duration: f64) -> Option<Cycle> {
    let mut inputs = OpenLoop::default_strike(&model.params);
    let mut opts = SimOptions::new(model.params.strike.start_time_s, duration);
    opts.output_rate_hz = 2000.0;
    let t = simulate(model, &mut inputs, &model.initial_state(), &opts).ok()?;
    let n = model.n_segments();
    let jaw_len = model.params.segments[0].length_m;
    let y_max = 3e-3 * bufo::time_factor();
    let i_peak = (0..t.len()).max_by(|&a, &b| t.gape_deg[a].total_cmp(&t.gape_deg[b]))?;
    let outside = |i: usize| -> f64 {
        let j = t.row(&t.joint_xy_m, i);
        (2..=n).map(|p| (j[2 * p] - jaw_len).max(0.0) + (j[2 * p + 1].abs() - y_max).max(0.0)).sum()
    };
    let shut = (i_peak + 1..t.len()).find(|&i| t.gape_deg[i] <= 1.0);
    let back = (i_peak + 1..t.len()).find(|&i| t.row(&t.tongue_tip_xy_m, i)[0] < t.row(&t.jaw_tip_xy_m, i)[0]);
    let end = t.len() - 1;
    let (mut low, mut reopen) = (f64::INFINITY, 0.0f64);
    for i in i_peak..shut.unwrap_or(end) {
        low = low.min(t.gape_deg[i]);
        reopen = reopen.max(t.gape_deg[i] - low);
    }
    let open_after_shut_deg = shut.map_or(0.0, |k| t.gape_deg[k..].iter().copied().fold(0.0, f64::max));
    let r = bufo::time_factor();
    let protr: Vec<f64> = (0..t.len()).map(|i| t.row(&t.tongue_tip_xy_m, i)[0] - jaw_len).collect();
    let i_max = (0..t.len()).max_by(|&a, &b| protr[a].total_cmp(&protr[b]))?;
    let limit = 0.3 * protr[i_max].max(0.0);
    // Excursions: out past `limit`, back in below half of it.
    let (mut out, mut excursions, mut second_excursion_m) = (false, 0, 0.0f64);
    for &p in &protr {
        if !out && p > limit {
            out = true;
            excursions += 1;
        } else if out && p < 0.5 * limit {
            out = false;
        }
        if out && excursions > 1 {
            second_excursion_m = second_excursion_m.max(p - limit);
        }
    }
    let passes = (0..t.len()).find(|&i| {
        let (tip, th) = (t.row(&t.tongue_tip_xy_m, i), t.row(&t.theta_rad, i)[0]);
        tip[0] * th.cos() + tip[1] * th.sin() > jaw_len
    });
    let steepest_deg = (passes.unwrap_or(t.len())..shut.unwrap_or(t.len()))
        .filter_map(|i| {
            let (tip, jt) = (t.row(&t.tongue_tip_xy_m, i), t.row(&t.jaw_tip_xy_m, i));
            let (dx, dy) = (tip[0] - jt[0], tip[1] - jt[1]);
            ((dx * dx + dy * dy).sqrt() > 5e-3 * r).then(|| (-dy).atan2(dx).to_degrees())
        })
        .fold(f64::NEG_INFINITY, f64::max);
    Some(Cycle {
        steepest_deg,
        second_excursion_m,
        reopen_deg: reopen,
        open_after_shut_deg,
        shut_s: shut.map(|i| t.time_s[i]),
        back_s: back.map(|i| t.time_s[i]),
        tip_ahead_at_shut_m: shut
            .map_or(0.0, |i| (t.row(&t.tongue_tip_xy_m, i)[0] - t.row(&t.jaw_tip_xy_m, i)[0]).max(0.0)),
        outside_at_shut_m: shut.map_or(0.0, outside),
        outside_at_end_m: outside(end),
        end_gape_deg: t.gape_deg[end],
        min_tip_x_m: (0..t.len()).map(|i| t.row(&t.tongue_tip_xy_m, i)[0]).fold(f64::INFINITY, f64::min),
    })
}

/// START=FILE: the 20 numbers in FILE (a previous run's "x =" line); else `bufo::CALIBRATION`.
fn start() -> [f64; NP] {
    match std::env::var("START") {
        Ok(path) => {
            let text = std::fs::read_to_string(path).expect("START file");
            let v: Vec<f64> = text.split([',', ' ', '[', ']', '\n']).filter_map(|w| w.parse().ok()).collect();
            v.try_into().expect("20 numbers")
        }
        Err(_) => to_vec(&bufo::CALIBRATION),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().is_some_and(|a| a == "eval") {
        for (name, c) in [("CALIBRATION", bufo::CALIBRATION), ("WITHOUT_PATH_TERMS", bufo::WITHOUT_PATH_TERMS)] {
            let (s, d) = score(&c);
            println!("{name}: score {s:.4}\n{d}");
        }
        return;
    }
    if args.first().is_some_and(|a| a == "toml") {
        // The plant of START (or `bufo::CALIBRATION`) as a parameter file, for soft_strike.
        let c = from_vec(&start());
        print!("{}", bufo::build(&c).to_toml_string());
        return;
    }
    if args.first().is_some_and(|a| a == "de") {
        let generations: usize = args.get(1).map_or(200, |a| a.parse().expect("GENERATIONS"));
        let seed: u64 = args.get(2).map_or(1, |a| a.parse().expect("SEED"));
        let population: usize = args.get(3).map_or(60, |a| a.parse().expect("POPULATION"));
        de_search(generations, seed, population);
        return;
    }
    let seconds: f64 = args.first().map_or(600.0, |a| a.parse().expect("SECONDS"));
    let seed: u64 = args.get(1).map_or(1, |a| a.parse().expect("SEED"));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut best = start();
    // FREEZE=i,j,...: hold these numbers (indices into BOUNDS) at their start values.
    let frozen: Vec<usize> =
        std::env::var("FREEZE").map_or(vec![], |v| v.split(',').map(|w| w.trim().parse().expect("FREEZE")).collect());
    let free: Vec<usize> = (0..NP).filter(|i| !frozen.contains(i)).collect();
    let (mut best_s, d) = score(&from_vec(&best));
    println!("start: {best_s:.4} {d}");
    let mut sigma = 0.08;
    let floor: f64 = std::env::var("SIGMA_FLOOR").map_or(0.01, |v| v.parse().unwrap()); // fraction of each bound's width
    let start = std::time::Instant::now();
    let mut evals = 0usize;
    while start.elapsed().as_secs_f64() < seconds {
        let mut x = best;
        // Perturb a random subset (at least one number).
        let k = free[rng.random_range(0..free.len())];
        for (i, xi) in x.iter_mut().enumerate() {
            if !frozen.contains(&i) && (i == k || rng.random::<f64>() < 0.3) {
                let (lo, hi) = BOUNDS[i];
                let g: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
                *xi = (*xi + g * sigma * (hi - lo)).clamp(lo, hi);
            }
        }
        let (s, d) = score(&from_vec(&x));
        evals += 1;
        if s < best_s {
            best = x;
            best_s = s;
            sigma = (sigma * 1.5).min(0.3);
            println!("[{:.0} s, {evals}] {best_s:.4} sigma {sigma:.3} {d}", start.elapsed().as_secs_f64());
            println!("  x = {best:?}");
            if best_s == 0.0 {
                break;
            }
        } else {
            sigma = (sigma * 0.9f64.powf(0.25)).max(floor);
        }
    }
    println!("best {best_s:.4} after {evals} evaluations:\n  x = {best:?}\n{:#?}", from_vec(&best));
}

/// `de GENERATIONS SEED POPULATION`: a global search, best/1/bin differential evolution (F
/// dithered 0.5-1, CR 0.7) over the whole box for GENERATIONS generations after the first
/// population, the start (START or [`bufo::CALIBRATION`]) one member of it; deterministic for a
/// seed (every random number is drawn on the main thread; rayon evaluates the candidates).
fn de_search(generations: usize, seed: u64, population: usize) {
    use frogtongue::fit::{de_maximize_from, DeOptions, DeStart, DeStrategy};
    use rayon::prelude::*;
    let lower: Vec<f64> = BOUNDS.iter().map(|b| b.0).collect();
    let upper: Vec<f64> = BOUNDS.iter().map(|b| b.1).collect();
    let x0 = start();
    let opts = DeOptions {
        population,
        generations,
        seed,
        mutation: 0.5,
        crossover: 0.7,
        mutation_max: 1.0,
        strategy: DeStrategy::Best1Bin,
    };
    let t0 = std::time::Instant::now();
    let mut draw = |rng: &mut rand_chacha::ChaCha8Rng| {
        let mut xs = vec![x0.to_vec()];
        while xs.len() < population {
            xs.push(BOUNDS.iter().map(|&(lo, hi)| lo + rng.random::<f64>() * (hi - lo)).collect());
        }
        xs
    };
    let mut evaluate_all = |xs: &[Vec<f64>]| -> Vec<(f64, String)> {
        xs.par_iter().map(|x| score(&from_vec(&x[..].try_into().unwrap()))).collect()
    };
    let mut best_seen = f64::INFINITY;
    let out = de_maximize_from(
        &lower,
        &upper,
        &opts,
        DeStart::Drawn(&mut draw),
        &mut evaluate_all,
        &|e: &(f64, String)| -e.0,
        &mut |g, best| {
            if -best < best_seen {
                best_seen = -best;
                println!("[{:.0} s, gen {g}] {:.4}", t0.elapsed().as_secs_f64(), -best);
            }
            -best > 0.0
        },
    )
    .expect("de");
    println!("best {:.4} after {} evaluations:\n{}\n  x = {:?}", out.best.0, out.evaluations, out.best.1, out.best_x);
    let x: [f64; NP] = out.best_x[..].try_into().expect("NP numbers");
    println!("{:#?}", from_vec(&x));
}
