//! The species presets' calibration targets (issue 11 item 3, docs/model.md §8), each asserted
//! on the default strike's metrics (`soft::strike_metrics`, the numbers
//! `cargo run --release -p frogtongue --example soft_strike -- PRESET` prints).
use frogtongue::soft::{strike_metrics, StrikeMetrics};
use frogtongue::Model;

/// The default strike over 250 ms (the soft_strike example's duration).
fn metrics(name: &str) -> StrikeMetrics {
    metrics_over(name, 0.25)
}

fn metrics_over(name: &str, duration_s: f64) -> StrikeMetrics {
    let model = Model::preset(name).unwrap();
    strike_metrics(&model, duration_s).unwrap()
}

/// The mouth stays intact: no tongue point deeper than 0.2 mm into bone, and the mouth shut with
/// the tongue inside at the end of the strike (and first after the peak gape at `shut_by_s`).
fn assert_mouth_holds(m: &StrikeMetrics, shut_by_s: f64) {
    assert!(m.max_depth_m < 2e-4, "{m:?}");
    assert!(m.shut_inside_s.is_finite() && m.shut_inside_s < shut_by_s, "{m:?}");
    assert!(m.inside_at_end, "{m:?}");
}

#[test]
fn rana_pipiens_tongue_stretches_to_120_to_140_percent_under_its_own_momentum() {
    let m = metrics("rana-pipiens");
    // Noel et al. 2017: the leopard frog tongue extends to ~130 % of its length.
    assert!((1.20..=1.40).contains(&m.peak_length), "{m:?}");
    // Inertial: the peak comes while the tongue is out, after it has passed over the symphysis
    // and before the mouth has shut on it again.
    assert!(m.peak_length_s > m.passes_symphysis_s && m.peak_length_s < m.shut_inside_s, "{m:?}");
    assert_mouth_holds(&m, 0.20);
}

#[test]
fn bufo_marinus_shortens_first_then_stretches_to_160_to_200_percent_reaches_2_cm_and_comes_back_into_the_mouth() {
    // Over its capture cycle: 250 ms × r, r = (150 g / 30 g)^(1/3), the time factor of dynamic
    // similarity (docs/model.md §8).
    let m = metrics_over("bufo-marinus", 0.25 * 5f64.cbrt());
    // Noel et al. 2017: the cane toad tongue extends to ~180 % of its length.
    assert!((1.60..=2.00).contains(&m.peak_length), "{m:?}");
    // Nishikawa & Cannatella 1991: protraction ~2 cm in Bufo marinus (here within 25 %).
    assert!((0.015..=0.025).contains(&m.protraction_m), "{m:?}");
    // Nishikawa & Gans 1996: tip accelerations above 31 g.
    assert!(m.peak_tip_acceleration_g > 30.0, "{m:?}");
    // Their two phases: the tongue first shortens (at least 3 % before it passes over the
    // symphysis), then elongates under its own momentum after it has passed.
    assert!(m.min_length_before_symphysis < 0.97 && m.min_length_s < m.passes_symphysis_s, "{m:?}");
    assert!(m.peak_length_s > m.passes_symphysis_s, "{m:?}");
    // A capture cycle: no tongue point deeper than 0.2 mm into bone, and the mouth shut on the
    // tongue within the cycle's 250 ms × r, and still at its end.
    assert_mouth_holds(&m, 0.25 * 5f64.cbrt());
}

#[test]
fn the_mechanical_puller_stays_a_puller() {
    // litoria-caerulea-soft's tongue is pulled, not flung: it never stretches like the
    // elongators' (its GG shortening target is a soft.rs test).
    let m = metrics("litoria-caerulea-soft");
    assert!(m.peak_length < 1.15, "{m:?}");
    assert_mouth_holds(&m, 0.20);
}
