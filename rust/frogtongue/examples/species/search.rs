//! The two searches of the species calibrations (`examples/calibrate_bufo.rs`,
//! `examples/calibrate_rana.rs`), over a box of numbers with a score to minimize (0: every
//! target met with margin) that also describes the candidate:
//! * [`de`]: a global search, best/1/bin differential evolution (`frogtongue::fit::de_maximize_from`;
//!   F dithered 0.5-1, CR 0.7) over the whole box, the start one member of its first population;
//! * [`local`]: a (1+1) evolution strategy from the start with the 1/5 success rule.
//!
//! Both are deterministic for a seed (every random number is drawn on the main thread; rayon
//! evaluates DE's candidates) and print their progress and the best as an `x = [...]` line,
//! which `START=FILE` reads back ([`start_from_env`]).
use rand::{RngExt, SeedableRng};

/// A candidate's score (lower is better) and its description.
pub type Scored = (f64, String);

/// START=FILE: the numbers in FILE (a previous run's "x =" line); else `default`.
pub fn start_from_env(default: Vec<f64>) -> Vec<f64> {
    match std::env::var("START") {
        Ok(path) => {
            let text = std::fs::read_to_string(path).expect("START file");
            let v: Vec<f64> = text.split([',', ' ', '[', ']', '\n']).filter_map(|w| w.parse().ok()).collect();
            assert_eq!(v.len(), default.len(), "START: expected {} numbers", default.len());
            v
        }
        Err(_) => default,
    }
}

/// The worst score over `variants` of a candidate (the first is the candidate itself, whose
/// description is kept), described as "… | worst of N variants S"; SHOW_VARIANTS=1 prints every
/// variant's score and description.
pub fn worst_of<C>(variants: &[C], score: impl Fn(&C) -> Scored) -> Scored {
    let (mut worst, mut nominal) = (0.0f64, String::new());
    for (i, v) in variants.iter().enumerate() {
        let (s, d) = score(v);
        if std::env::var("SHOW_VARIANTS").is_ok() {
            println!("  variant {i}: {s:.4} {d}");
        }
        if i == 0 {
            nominal = d;
        }
        worst = worst.max(s);
    }
    (worst, format!("{nominal} | worst of {} variants {worst:.4}", variants.len()))
}

/// Differential evolution for `generations` after the first population of `population` (the
/// start and uniform draws); stops early at a score of 0. Returns the best numbers.
pub fn de(
    bounds: &[(f64, f64)],
    x0: &[f64],
    score: &(dyn Fn(&[f64]) -> Scored + Sync),
    generations: usize,
    seed: u64,
    population: usize,
) -> Vec<f64> {
    use frogtongue::fit::{de_maximize_from, DeOptions, DeStart, DeStrategy};
    use rayon::prelude::*;
    let lower: Vec<f64> = bounds.iter().map(|b| b.0).collect();
    let upper: Vec<f64> = bounds.iter().map(|b| b.1).collect();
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
            xs.push(bounds.iter().map(|&(lo, hi)| lo + rng.random::<f64>() * (hi - lo)).collect());
        }
        xs
    };
    let mut evaluate_all = |xs: &[Vec<f64>]| -> Vec<Scored> { xs.par_iter().map(|x| score(x)).collect() };
    let mut best_seen = f64::INFINITY;
    let out = de_maximize_from(
        &lower,
        &upper,
        &opts,
        DeStart::Drawn(&mut draw),
        &mut evaluate_all,
        &|e: &Scored| -e.0,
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
    out.best_x
}

/// A (1+1) evolution strategy for `seconds` from `x0`: each step perturbs one random number and
/// each other with probability 0.3 by a Gaussian (a sum of 12 uniforms) of `sigma` × the bound's
/// width, sigma × 1.5 on success and × 0.9^(1/4) on failure (the 1/5 rule), not below
/// SIGMA_FLOOR (default 0.01). FREEZE=i,j,... holds those numbers at their start values. Stops
/// early at a score of 0, and after EVALS evaluations if that is set (a budget that does not
/// depend on the machine's speed, so a run is repeatable). Returns the best numbers.
pub fn local(bounds: &[(f64, f64)], x0: &[f64], score: &dyn Fn(&[f64]) -> Scored, seconds: f64, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let np = bounds.len();
    let mut best = x0.to_vec();
    let frozen: Vec<usize> =
        std::env::var("FREEZE").map_or(vec![], |v| v.split(',').map(|w| w.trim().parse().expect("FREEZE")).collect());
    let free: Vec<usize> = (0..np).filter(|i| !frozen.contains(i)).collect();
    let (mut best_s, d) = score(&best);
    println!("start: {best_s:.4} {d}");
    let mut sigma = 0.08;
    let floor: f64 = std::env::var("SIGMA_FLOOR").map_or(0.01, |v| v.parse().unwrap());
    let start = std::time::Instant::now();
    let mut evals = 0usize;
    let budget: usize = std::env::var("EVALS").map_or(usize::MAX, |v| v.parse().expect("EVALS"));
    while start.elapsed().as_secs_f64() < seconds && evals < budget {
        let mut x = best.clone();
        let k = free[rng.random_range(0..free.len())];
        for (i, xi) in x.iter_mut().enumerate() {
            if !frozen.contains(&i) && (i == k || rng.random::<f64>() < 0.3) {
                let (lo, hi) = bounds[i];
                let g: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
                *xi = (*xi + g * sigma * (hi - lo)).clamp(lo, hi);
            }
        }
        let (s, d) = score(&x);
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
    println!("best {best_s:.4} after {evals} evaluations:\n  x = {best:?}");
    best
}
