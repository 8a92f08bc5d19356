//! The soft-tongue calibration numbers of a preset's default strike (docs/model.md §8): tongue
//! length against its rest length (shortest before the tip passes over the symphysis, longest
//! overall), reach, peak tongue-tip acceleration and peak gape.
//! Run: `cargo run --release -p frogtongue --example soft_strike -- bufo-marinus [file.toml]`.
use frogtongue::{simulate, Model, OpenLoop, PlantParams, SimOptions};

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "litoria-caerulea".into());
    let params = match std::env::args().nth(2) {
        Some(path) => PlantParams::from_toml_str(&std::fs::read_to_string(path).expect("read")).expect("params"),
        None => PlantParams::preset(&name).expect("preset"),
    };
    let model = Model::new(params).expect("model");
    let m = frogtongue::soft::strike_metrics(&model, 0.25).expect("simulate");
    println!("{}: {m:#?}", model.params.name);
    if std::env::var("SOFT_TRACE").is_ok() {
        let mut inputs = OpenLoop::default_strike(&model.params);
        let mut opts = SimOptions::new(model.params.strike.start_time_s, 0.25);
        opts.output_rate_hz = 200.0;
        let t = simulate(&model, &mut inputs, &model.initial_state(), &opts).expect("simulate");
        for i in 0..t.len() {
            let l: f64 = t.row(&t.soft_length_m, i).iter().sum();
            let tip = t.row(&t.tongue_tip_xy_m, i);
            println!(
                "t={:6.1} ms gape={:5.1} len={:5.2} mm tip=({:5.1},{:5.1}) mm lengths={:?} depth={:?}",
                t.time_s[i] * 1e3,
                t.gape_deg[i],
                l * 1e3,
                tip[0] * 1e3,
                tip[1] * 1e3,
                t.row(&t.soft_length_m, i).iter().map(|v| (v * 1e4).round() / 10.0).collect::<Vec<_>>(),
                t.row(&t.contact_depth_m, i).iter().map(|v| (v * 1e5).round() / 100.0).collect::<Vec<_>>(),
            );
        }
    }
}
