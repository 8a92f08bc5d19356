//! The capture-cycle measures that the species calibrations (`examples/calibrate_bufo.rs`,
//! `examples/calibrate_rana.rs`) score beside `soft::strike_metrics`: the mouth issue's checks
//! (as `tests/test_mouth.py` and `tests/species.rs`) and the path of the tongue tip relative to
//! the head (Nishikawa & Gans 1996: it runs straight from the mouth to the prey and back).
use frogtongue::{simulate, Model, OpenLoop, SimOptions};

/// What a default strike does after its peak gape, and how its tongue tip runs.
pub struct Cycle {
    /// After the peak gape: the first time the mouth is shut (gape ≤ 1°), and the first time
    /// the tongue tip is behind the jaw tip.
    pub shut_s: Option<f64>,
    pub back_s: Option<f64>,
    /// How far the tip is in front of the jaw tip when the mouth shuts (0 if behind or never shut).
    pub tip_ahead_at_shut_m: f64,
    /// Summed distances of the tongue joints outside the mouth (in front of the resting jaw tip,
    /// or more than 3 mm × r above or below the jaw line) when it shuts and at the end.
    pub outside_at_shut_m: f64,
    pub outside_at_end_m: f64,
    pub end_gape_deg: f64,
    /// The tip's least x in the head frame (negative: behind the jaw joint).
    pub min_tip_x_m: f64,
    /// The steepest the tip hangs below the jaw tip while it is out (degrees below the head's x
    /// axis of the line jaw tip -> tongue tip, over the samples from the tip's first pass over the
    /// symphysis to the mouth's first shutting with the two more than 5 mm × r apart; 180° is
    /// straight back): the tip runs out toward the prey, it does not whip down under the head.
    pub steepest_deg: f64,
    /// How far (m) the tip goes out again past 30 % of its peak protraction after it has once
    /// come back inside 15 % (0: one excursion).
    pub second_excursion_m: f64,
    /// Largest reopening of the mouth after its peak gape and before it shuts (from the lowest
    /// gape so far), and the widest gape after it has shut.
    pub reopen_deg: f64,
    pub open_after_shut_deg: f64,
}

/// The capture cycle of `model`'s default strike over `duration` (sampled at 2 kHz); `r` scales
/// the lengths of the checks (the dynamic-similarity factor of a scaled plant, 1 at 30 g). None
/// if the strike diverges.
pub fn capture_cycle(model: &Model, duration: f64, r: f64) -> Option<Cycle> {
    let mut inputs = OpenLoop::default_strike(&model.params);
    let mut opts = SimOptions::new(model.params.strike.start_time_s, duration);
    opts.output_rate_hz = 2000.0;
    let t = simulate(model, &mut inputs, &model.initial_state(), &opts).ok()?;
    let n = model.n_segments();
    let jaw_len = model.params.segments[0].length_m;
    let y_max = 3e-3 * r;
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
