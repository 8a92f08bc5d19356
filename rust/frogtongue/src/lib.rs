//! # frogtongue
//!
//! A planar forward-dynamic model of the frog jaw–tongue strike after Mallett, Yamaguchi, Birch &
//! Nishikawa (2001): an n-segment serial chain (lower jaw + tongue segments) with equations of
//! motion from Kane's method, Hill-type genioglossus and hyoglossus muscles with first-order
//! activation dynamics, rectangular jaw torque pulses, and unilateral joint limits.
//!
//! Units are SI everywhere inside (m, kg, s, N, N·m, rad); [`units`] converts at the edges.
//! Frame: head-fixed, origin at the jaw joint, +x anterior, +y dorsal, counter-clockwise
//! positive. See `docs/model.md` for every equation and parameter.
//!
//! ```
//! use frogtongue::{Model, OpenLoop, SimOptions, simulate};
//! let model = Model::preset("litoria-caerulea").unwrap();
//! let mut inputs = OpenLoop::default_strike(&model.params);
//! let opts = SimOptions::new(model.params.strike.start_time_s, 0.2);
//! let traj = simulate(&model, &mut inputs, &model.initial_state(), &opts).unwrap();
//! let peak = traj.gape_deg.iter().cloned().fold(0.0, f64::max);
//! assert!(peak > 30.0);
//! ```

pub mod actuation;
pub mod batch;
pub mod chain;
pub mod contact;
pub mod emg;
pub mod error;
pub mod fit;
pub mod hyoid;
pub mod integrator;
pub mod linalg;
pub mod metrics;
pub mod model;
pub mod mouth;
pub mod muscle;
pub mod observables;
pub mod params;
pub mod sim;
pub mod soft;
pub mod soft_contact;
pub mod trajopt;
pub mod trig;
pub mod units;

pub use actuation::{ExcitationSource, HeldInputs, Inputs, OpenLoop, SampledSignal};
pub use error::{Error, InputError, ParameterError, SimulationError};
pub use model::{Forces, Model, Scratch};
pub use observables::Trajectory;
pub use params::PlantParams;
pub use sim::{simulate, Integrator, SimOptions, Stepper};
