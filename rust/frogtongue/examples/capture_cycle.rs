//! The capture-cycle calibration numbers of a plant's default strike (docs/model.md §7): peak
//! gape and its time, tongue reach past the resting jaw tip, when the tip is back behind the jaw
//! tip, when the mouth shuts (gape ≤ 1°) and whether the tongue is inside then, and the deepest
//! geometric penetration of any tongue capsule into bone over the run (sampled every 0.5 ms).
//!
//! `cargo run --release --example capture_cycle -- [PRESET | FILE.toml ...]`; `-v` prints the path,
//! `--individuals` also runs each plant scaled to the L-1, L-2, L-3 body masses (20.3, 29, 37.9 g).
use frogtongue::{simulate, Model, OpenLoop, PlantParams, SimOptions};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let verbose = args.iter().any(|a| a == "-v");
    let individuals = args.iter().any(|a| a == "--individuals");
    let names: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    let names: Vec<String> =
        if names.is_empty() { vec!["litoria-caerulea".into()] } else { names.into_iter().cloned().collect() };
    for name in names {
        let params = if name.ends_with(".toml") {
            PlantParams::from_toml_str(&std::fs::read_to_string(&name).expect("read")).expect("valid file")
        } else {
            PlantParams::preset(&name).expect("preset")
        };
        let mut plants = vec![(name.clone(), params.clone())];
        if individuals {
            for (ind, g) in [("L-1", 20.3), ("L-2", 29.0), ("L-3", 37.9)] {
                plants.push((
                    format!("{name}@{ind}"),
                    params.scaled_dynamically_to_body_mass(g * 1e-3, ind).expect("scaling"),
                ));
            }
        }
        for (name, params) in plants {
            report(&name, params, verbose);
        }
    }
}

fn report(name: &str, params: PlantParams, verbose: bool) {
    {
        let model = Model::new(params).expect("model");
        let mut inputs = OpenLoop::default_strike(&model.params);
        let mut opts = SimOptions::new(model.params.strike.start_time_s, 0.30);
        opts.output_rate_hz = 2000.0;
        let traj = match simulate(&model, &mut inputs, &model.initial_state(), &opts) {
            Ok(t) => t,
            Err(e) => {
                println!("{name}: {e}");
                return;
            }
        };
        let n = model.n_segments();
        let jaw_len = model.chain.segments[0].length_m;
        let (mut peak, mut t_peak) = (0.0f64, 0.0);
        let mut reach = f64::NEG_INFINITY;
        let mut worst = 0.0f64;
        let mut kin = frogtongue::chain::Kinematics::new(n);
        let mut scratch = model.scratch();
        for i in 0..traj.len() {
            if traj.gape_deg[i] > peak {
                peak = traj.gape_deg[i];
                t_peak = traj.time_s[i];
            }
            reach = reach.max(traj.row(&traj.tongue_tip_xy_m, i)[0] - jaw_len);
            if let Some(m) = &model.mouth {
                if model.soft.is_some() {
                    // A soft plant's geometry needs its segment lengths too.
                    let q: Vec<f64> =
                        traj.row(&traj.q, i).iter().chain(traj.row(&traj.soft_length_m, i)).copied().collect();
                    let u: Vec<f64> =
                        traj.row(&traj.u, i).iter().chain(traj.row(&traj.soft_length_rate_m_s, i)).copied().collect();
                    model.coordinate_kinematics(&q, &u, &mut scratch);
                    worst = worst.max(m.deepest_penetration_m(&scratch.kin, 1e-4));
                } else {
                    model.chain.kinematics(traj.row(&traj.q, i), traj.row(&traj.u, i), &mut kin);
                    worst = worst.max(m.deepest_penetration_m(&kin, 1e-4));
                }
            }
        }
        // After the peak: first time the tip is behind the jaw tip, first time the mouth shuts.
        let after = |pred: &dyn Fn(usize) -> bool| {
            (0..traj.len()).find(|&i| traj.time_s[i] > t_peak && pred(i)).map(|i| traj.time_s[i])
        };
        let t_back = after(&|i| traj.row(&traj.tongue_tip_xy_m, i)[0] < traj.row(&traj.jaw_tip_xy_m, i)[0]);
        let t_shut = after(&|i| traj.gape_deg[i] <= 1.0);
        // Inside: every tongue joint behind the resting jaw tip when the mouth shuts.
        let inside = t_shut.map(|ts| {
            let i = traj.time_s.iter().position(|&t| t == ts).unwrap();
            let j = traj.row(&traj.joint_xy_m, i);
            (2..=n).all(|p| j[2 * p] < jaw_len + 1e-4)
        });
        let end = traj.len() - 1;
        let ms = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{:.1}", t * 1e3));
        println!(
            "{name}: peak {peak:.1} deg at {:.1} ms | reach {:.1} mm | tip back {} ms | shut {} ms, inside {:?} | \
             end gape {:.2} deg tip ({:.1}, {:.1}) mm | max depth {:.3} mm | max contact {:.3} N",
            t_peak * 1e3,
            reach * 1e3,
            ms(t_back),
            ms(t_shut),
            inside,
            traj.gape_deg[end],
            traj.row(&traj.tongue_tip_xy_m, end)[0] * 1e3,
            traj.row(&traj.tongue_tip_xy_m, end)[1] * 1e3,
            worst * 1e3,
            traj.contact_force_n.iter().cloned().fold(0.0, f64::max),
        );
        if verbose {
            for i in (0..traj.len()).step_by(20) {
                let tip = traj.row(&traj.tongue_tip_xy_m, i);
                let q = traj.row(&traj.q, i);
                let f = traj.row(&traj.muscle_force_n, i);
                let c = traj.row(&traj.contact_force_n, i);
                println!(
                    "  t={:6.1} gape={:6.2} tip=({:6.2},{:6.2}) q=[{:5.2} {:5.2} {:5.2} {:5.2}] F=[{:.4} {:.4}] C={:?}",
                    traj.time_s[i] * 1e3,
                    traj.gape_deg[i],
                    tip[0] * 1e3,
                    tip[1] * 1e3,
                    q[0],
                    q[1],
                    q[2],
                    q[3],
                    f[0],
                    f[1],
                    c.iter().map(|v| (v * 1e3).round() / 1e3).collect::<Vec<_>>()
                );
            }
        }
    }
}
