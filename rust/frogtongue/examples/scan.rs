//! Scratch: summary metrics of a strike for a parameter file given on the command line.
use frogtongue::{simulate, Model, OpenLoop, PlantParams, SimOptions};

fn main() {
    let path = std::env::args().nth(1).expect("toml path");
    let text = std::fs::read_to_string(path).unwrap();
    let p = PlantParams::from_toml_str(&text).unwrap();
    let model = Model::new(p).unwrap();
    let mut tips: Vec<Vec<f64>> = Vec::new();
    for (label, silent) in [("default", false), ("gg0", true)] {
        let mut inputs = OpenLoop::default_strike(&model.params);
        if silent {
            inputs.excitation[0] = frogtongue::ExcitationSource::Silent;
        }
        let mut opts = SimOptions::new(model.params.strike.start_time_s, 0.25);
        opts.output_rate_hz = 1000.0;
        let traj = match simulate(&model, &mut inputs, &model.initial_state(), &opts) {
            Ok(t) => t,
            Err(e) => {
                println!("{label}: {e}");
                continue;
            }
        };
        let (mut pk, mut tpk) = (0.0, 0.0);
        let mut closed = f64::NAN;
        let mut max_gape_after = 0.0f64;
        let mut reach = f64::NEG_INFINITY;
        let mut t_reach = 0.0;
        for i in 0..traj.len() {
            let t = traj.time_s[i];
            if traj.gape_deg[i] > pk {
                pk = traj.gape_deg[i];
                tpk = t;
            }
            if t > tpk && pk > 5.0 && closed.is_nan() && traj.gape_deg[i] <= 0.5 {
                closed = t;
            }
            if !closed.is_nan() {
                max_gape_after = max_gape_after.max(traj.gape_deg[i]);
            }
            let x = traj.row(&traj.tongue_tip_xy_m, i)[0];
            if x > reach && t <= 0.1 {
                reach = x;
                t_reach = t;
            }
        }
        let sel: Vec<f64> = (0..traj.len())
            .filter(|&i| traj.time_s[i] >= 0.0 && traj.time_s[i] <= 0.1)
            .flat_map(|i| traj.row(&traj.tongue_tip_xy_m, i).to_vec())
            .collect();
        tips.push(sel);
        let last = traj.len() - 1;
        let tip = traj.row(&traj.tongue_tip_xy_m, last);
        println!(
            "{label}: peak gape {pk:.1} deg at {:.0} ms; closed at {:.0} ms; reopen max {max_gape_after:.1} deg; reach {:.1} mm beyond jaw tip at {:.0} ms; final tip ({:.1},{:.1}) mm",
            tpk * 1e3,
            closed * 1e3,
            (reach - 0.021 * model.chain.segments[0].length_m / 0.021) * 1e3,
            t_reach * 1e3,
            tip[0] * 1e3,
            tip[1] * 1e3
        );
    }
    if tips.len() == 2 {
        let n = tips[0].len() / 2;
        let d: f64 = (0..n)
            .map(|i| (tips[0][2 * i] - tips[1][2 * i]).powi(2) + (tips[0][2 * i + 1] - tips[1][2 * i + 1]).powi(2))
            .sum::<f64>()
            / n as f64;
        println!("rms tip path change gg default vs 0 (0-100 ms): {:.2} mm", d.sqrt() * 1e3);
    }
}
