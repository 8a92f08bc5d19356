//! Batched closed-loop plants: the core of the Gymnasium environments (DESIGN §6).
//!
//! An [`EnvBatch`] holds N independent plants. Each control step maps one action per plant to
//! held inputs (jaw torque, GG and HG excitation), advances the plant by `n_substeps` RK4
//! substeps with [`Stepper`] on the episode's absolute grid `t_origin + k·dt`, and writes the
//! observation, the reward and its terms, and the termination flags into caller-owned buffers.
//! Plants are stepped in parallel with rayon; each plant's arithmetic depends only on its own
//! state, so a batch of N gives, bit for bit, the results of N batches of one.
//!
//! Everything random (which reference, domain randomization draws, initial-posture noise, prey
//! position) is decided by the caller and handed over in an [`EpisodeSpec`]: the batch itself is
//! deterministic.
//!
//! Actions are clipped to their box, then mapped; the excitations always pass through the
//! activation dynamics (an action can never set an activation directly). A plant whose state
//! diverges (non-finite or faster than `max_speed_rad_s`) is put back to its last good state and
//! flagged, so the observation and reward stay finite.
//!
//! A plant with soft segments ([`crate::soft`]) runs the same way on its soft kinematics (the
//! tip moves with the segment lengths); its observation appends the segment lengths and their
//! rates, and a segment longer than [`SOFT_LENGTH_BOUND`] times its `max_length_m` also counts as
//! divergence (which bounds the lengths and tip positions in the observation).

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::actuation::HeldInputs;
use crate::chain::{cross, Kinematics};
use crate::error::{Error, InputError, ParameterError};
use crate::model::{Forces, Model, Scratch};
use crate::sim::Stepper;

/// Number of action components: `[jaw torque, GG excitation, HG excitation]`.
pub const ACTION_LEN: usize = 3;
/// Length unit of the squared position errors and of the distance reward: errors are measured
/// in centimetres (1 cm = 0.01 m), so a 1 cm error costs `weight` per step.
pub const ERROR_SCALE_M: f64 = 0.01;
/// The bound of observation entries the physics does not bound: the largest float32.
pub const UNBOUNDED: f64 = f32::MAX as f64;
/// A soft segment longer than this multiple of its `max_length_m` counts as divergence (its
/// length stop would be strained by a whole `max_length_m`): the bound of the observed lengths.
pub const SOFT_LENGTH_BOUND: f64 = 2.0;

/// How actions map to plant inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// Box(−1, 1): torque = a₀·T_max, excitation = (a + 1)/2 · e_max (linear; −1 is silent).
    Normalized,
    /// Physical units: torque in N·m within ±T_max, excitation in [0, e_max].
    Raw,
}

/// Tracking task (TongueTrack): follow a reference strike.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackTask {
    pub tongue_weight: f64,
    pub jaw_weight: f64,
    pub gape_weight: f64,
    pub effort_weight: f64,
    pub torque_weight: f64,
    /// Future reference samples in the observation, in control steps after the current one.
    pub lookahead_steps: Vec<usize>,
    /// End the episode with `terminated` (instead of `truncated`) at the reference's end.
    pub terminate_at_end: bool,
}

/// Prey-capture task (PreyStrike): bring the tongue tip to a prey.
#[derive(Debug, Clone, PartialEq)]
pub struct PreyTask {
    pub distance_weight: f64,
    pub success_bonus: f64,
    pub effort_weight: f64,
    pub torque_weight: f64,
    pub contact_radius_m: f64,
    /// Episode length in control steps.
    pub episode_steps: usize,
    /// Episode start time (s).
    pub start_time_s: f64,
    /// The region prey are drawn from, `[x_min, x_max, y_min, y_max]` (m): the observation's
    /// bounds, and every prey position given at reset must lie in it.
    pub prey_box_m: [f64; 4],
}

/// Prey-capture task (PreyCapture): catch a prey on the tongue pad and bring it into the closed
/// mouth. The prey adheres on contact (the pad within `prey.contact_radius_m`) and then rides at
/// the tongue tip, loading it with its mass (the last segment carries it as a point mass); it
/// tears off when holding it needs more than `pull_off_force_n` (checked every control step with
/// the tip's acceleration), and flies on ballistically until the pad touches it again.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureTask {
    /// Region, episode length, pad radius, distance and effort weights, success bonus.
    pub prey: PreyTask,
    /// Reward on the step the prey first adheres.
    pub adhesion_bonus: f64,
    /// The adhesive's pull-off force (N).
    pub pull_off_force_n: f64,
    /// The mouth counts as closed at gape ≤ this (rad).
    pub closed_gape_rad: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    Track(TrackTask),
    Prey(PreyTask),
    Capture(CaptureTask),
}

impl Task {
    /// The prey part of a prey task.
    fn prey(&self) -> Option<&PreyTask> {
        match self {
            Task::Prey(p) => Some(p),
            Task::Capture(c) => Some(&c.prey),
            Task::Track(_) => None,
        }
    }
}

/// Fixed configuration shared by every plant of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    /// RK4 substep (s); the control step is `n_substeps · physics_dt_s`.
    pub physics_dt_s: f64,
    pub n_substeps: usize,
    pub action_mode: ActionMode,
    /// T_max (N·m): the jaw torque at action ±1 (normalized) and the raw torque bound.
    pub max_jaw_torque_n_m: f64,
    /// e_max per action muscle `[GG, HG]`, in (0, 1]: the excitation at action +1 (normalized)
    /// and the raw upper bound. Below 1 it gives the policy a finer grip on a strong muscle
    /// (HG is ~45× GG) without changing the plant; `[1, 1]` is the full range.
    pub max_excitation: [f64; 2],
    pub max_speed_rad_s: f64,
    pub task: Task,
}

impl EnvConfig {
    pub fn control_dt_s(&self) -> f64 {
        self.physics_dt_s * self.n_substeps as f64
    }

    pub fn validate(&self) -> Result<(), InputError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(InputError::new(name, format!("must be > 0 and finite, got {v}")))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(InputError::new(name, format!("must be >= 0 and finite, got {v}")))
            }
        };
        pos("physics_dt_s", self.physics_dt_s)?;
        if self.n_substeps == 0 {
            return Err(InputError::new("physics_substeps", "must be >= 1"));
        }
        pos("max_jaw_torque_n_m", self.max_jaw_torque_n_m)?;
        for (j, &e) in self.max_excitation.iter().enumerate() {
            if !(e > 0.0 && e <= 1.0) {
                return Err(InputError::new(format!("max_excitation[{j}]"), format!("must be in (0, 1], got {e}")));
            }
        }
        pos("max_speed_rad_s", self.max_speed_rad_s)?;
        match &self.task {
            Task::Track(t) => {
                nonneg("tongue_weight", t.tongue_weight)?;
                nonneg("jaw_weight", t.jaw_weight)?;
                nonneg("gape_weight", t.gape_weight)?;
                nonneg("effort_weight", t.effort_weight)?;
                nonneg("torque_weight", t.torque_weight)?;
                if t.lookahead_steps.contains(&0) {
                    return Err(InputError::new("lookahead_s", "every lookahead must be at least one control step"));
                }
            }
            Task::Prey(_) | Task::Capture(_) => {
                let p = self.task.prey().expect("a prey task");
                if let Task::Capture(c) = &self.task {
                    nonneg("adhesion_bonus", c.adhesion_bonus)?;
                    pos("pull_off_force_n", c.pull_off_force_n)?;
                    pos("closed_gape_rad", c.closed_gape_rad)?;
                }
                nonneg("distance_weight", p.distance_weight)?;
                nonneg("success_bonus", p.success_bonus)?;
                nonneg("effort_weight", p.effort_weight)?;
                nonneg("torque_weight", p.torque_weight)?;
                pos("contact_radius_m", p.contact_radius_m)?;
                if p.episode_steps == 0 {
                    return Err(InputError::new("episode_duration_s", "must be at least one control step"));
                }
                if !p.start_time_s.is_finite() {
                    return Err(InputError::new("start_time_s", "must be finite"));
                }
                let b = p.prey_box_m;
                if !(b.iter().all(|v| v.is_finite()) && b[0] <= b[1] && b[2] <= b[3]) {
                    return Err(InputError::new(
                        "prey_box_m",
                        format!("must be finite with x_min <= x_max, y_min <= y_max, got {b:?}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Names of the columns of the info buffer, in order. Reward terms come first and are named
    /// `reward_*`; the reward is their sum in this order.
    pub fn info_names(&self) -> &'static [&'static str] {
        match self.task {
            Task::Track(_) => &TRACK_INFO,
            Task::Prey(_) => &PREY_INFO,
            Task::Capture(_) => &CAPTURE_INFO,
        }
    }

    /// How many leading info columns are reward terms.
    pub fn n_reward_terms(&self) -> usize {
        match self.task {
            Task::Track(_) => 5,
            Task::Prey(_) => 4,
            Task::Capture(_) => 5,
        }
    }
}

const CAPTURE_INFO: [&str; 20] = [
    "reward_distance",
    "reward_adhesion",
    "reward_success",
    "reward_effort",
    "reward_torque",
    "distance_m",
    "prey_home_distance_m",
    "prey_x_m",
    "prey_y_m",
    "adhered",
    "holding_force_n",
    "contact_force_n",
    "penetration_m",
    "excitation_gg",
    "excitation_hg",
    "jaw_torque_n_m",
    "gape_rad",
    "sim_time_s",
    "is_success",
    "diverged",
];

const TRACK_INFO: [&str; 15] = [
    "reward_tongue",
    "reward_jaw",
    "reward_gape",
    "reward_effort",
    "reward_torque",
    "tongue_tip_error_m",
    "jaw_tip_error_m",
    "gape_error_rad",
    "excitation_gg",
    "excitation_hg",
    "jaw_torque_n_m",
    "sim_time_s",
    "diverged",
    "contact_force_n",
    "penetration_m",
];

const PREY_INFO: [&str; 13] = [
    "reward_distance",
    "reward_success",
    "reward_effort",
    "reward_torque",
    "distance_m",
    "excitation_gg",
    "excitation_hg",
    "jaw_torque_n_m",
    "sim_time_s",
    "is_success",
    "diverged",
    "contact_force_n",
    "penetration_m",
];

/// A reference strike resampled on the control grid: row k is the target at `start_time_s +
/// k·control_dt`, k = 0..=n_steps, as `[gape_rad, jaw_x_m, jaw_y_m, tongue_x_m, tongue_y_m]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    pub start_time_s: f64,
    pub targets: Vec<[f64; 5]>,
    /// Index of the base model this reference is tracked with.
    pub model: usize,
}

impl Reference {
    pub fn n_steps(&self) -> usize {
        self.targets.len() - 1
    }
}

/// Everything that is drawn at reset, and so all a saved state needs besides the plant state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Track: index of the reference. Prey: index of the base model.
    pub reference: usize,
    /// Prey position (m); unused by the tracking task.
    pub prey_xy_m: [f64; 2],
    /// Multipliers of each muscle's maximum isometric force (empty: nominal).
    pub muscle_strength: Vec<f64>,
    /// Multipliers of each segment's mass and inertia (empty: nominal).
    pub segment_mass: Vec<f64>,
    /// Added to the initial joint angles, then clamped into each joint's limit range (empty: none).
    pub q_offset_rad: Vec<f64>,
    /// Added to the initial joint rates (empty: none).
    pub u_offset_rad_s: Vec<f64>,
    /// Capture: the prey's mass (kg; > 0 and below the frog's body mass). Unused otherwise.
    #[serde(default)]
    pub prey_mass_kg: f64,
}

impl EpisodeSpec {
    /// No randomization: reference (or base model) `reference`, the nominal plant and initial
    /// state, the prey at the origin with no mass.
    pub fn nominal(reference: usize) -> Self {
        Self {
            reference,
            prey_xy_m: [0.0, 0.0],
            muscle_strength: vec![],
            segment_mass: vec![],
            q_offset_rad: vec![],
            u_offset_rad_s: vec![],
            prey_mass_kg: 0.0,
        }
    }
}

/// Where the prey is in a capture episode.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PreyState {
    /// Riding on the tongue pad.
    pub adhered: bool,
    /// Has adhered at least once this episode.
    pub caught: bool,
    pub xy_m: [f64; 2],
    /// Velocity while free (m/s).
    pub v_m_s: [f64; 2],
    /// Torn off and still within the pad's reach: it must get clear before it can adhere again.
    #[serde(default)]
    pub near_after_tear: bool,
}

/// A complete, restorable snapshot of one plant's episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    pub version: u32,
    pub spec: EpisodeSpec,
    /// `[q, u, activation]`.
    pub y: Vec<f64>,
    /// Physics grid index since the episode start.
    pub k: u64,
    /// Control steps taken.
    pub step: usize,
    pub diverged: bool,
    /// Capture: the prey (absent in older snapshots and other tasks).
    #[serde(default)]
    pub prey: PreyState,
}

const STATE_VERSION: u32 = 1;

/// What the renderer needs: joint positions and muscle polylines.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Jaw joint, symphysis, tongue joints and tip: (n + 1) points.
    pub joint_xy_m: Vec<[f64; 2]>,
    /// Per muscle, per head: origin, the via points in the path, insertion.
    pub muscle_paths: Vec<Vec<Vec<[f64; 2]>>>,
    pub activation: Vec<f64>,
    /// Per segment, the radius factor 1/√stretch of a soft segment at constant volume (1 for a
    /// rigid one); empty for a rigid plant.
    pub segment_thinning: Vec<f64>,
}

/// Kinematics of the full state `y` of `model` into `kin`: the soft kinematics (lengths and
/// their rates from the state) for a plant with soft segments, else the rigid chain's.
fn state_kinematics(model: &Model, y: &[f64], kin: &mut Kinematics) {
    let n = model.n_segments();
    match &model.soft {
        Some(soft) => {
            let (l0, ns) = (2 * n + model.n_muscles(), soft.len());
            soft.kinematics(&model.chain, &y[..n], &y[n..2 * n], &y[l0..l0 + ns], &y[l0 + ns..l0 + 2 * ns], kin);
        }
        None => model.chain.kinematics(&y[..n], &y[n..2 * n], kin),
    }
}

/// The largest length a soft segment may have in an environment (m): [`SOFT_LENGTH_BOUND`] ×
/// its `max_length_m`.
fn length_bound_m(ax: &crate::soft::Axial) -> f64 {
    SOFT_LENGTH_BOUND * ax.max_length_m
}

/// The first soft segment of state `y` longer than its environment bound, with its length
/// (None for a rigid plant).
fn beyond_length_bound(model: &Model, y: &[f64]) -> Option<(usize, f64)> {
    let soft = model.soft.as_ref()?;
    let l0 = 2 * model.n_segments() + model.n_muscles();
    soft.axial.iter().zip(&y[l0..l0 + soft.len()]).position(|(ax, &l)| l > length_bound_m(ax)).map(|j| (j, y[l0 + j]))
}

struct Slot {
    spec: EpisodeSpec,
    model: Arc<Model>,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    k: u64,
    step: usize,
    n_steps: usize,
    t_origin: f64,
    held: HeldInputs,
    stepper: Stepper,
    obs_scratch: Scratch,
    diverged: bool,
    ready: bool,
    /// Index of the action columns' muscles (GG, HG) in the model.
    muscle_of_action: [usize; 2],
    /// Capture: the prey, the episode's plant without and with the prey on the pad, the resting
    /// tongue-tip position (where the prey is brought), and mass-matrix work buffers.
    prey: PreyState,
    model_free: Arc<Model>,
    model_loaded: Option<Arc<Model>>,
    home_m: [f64; 2],
    mass_a: Vec<f64>,
    mass_b: Vec<f64>,
    rhs: Vec<f64>,
}

impl Slot {
    /// A slot that has not been reset yet, on `model`.
    fn fresh(model: &Arc<Model>, muscle_of_action: [usize; 2]) -> Self {
        let (nc, m) = (model.n_coordinates(), model.n_muscles());
        Slot {
            spec: EpisodeSpec::nominal(0),
            y: model.initial_state(),
            y_prev: model.initial_state(),
            k: 0,
            step: 0,
            n_steps: 1,
            t_origin: 0.0,
            held: HeldInputs { jaw_torque_n_m: 0.0, excitation: vec![0.0; m] },
            stepper: Stepper::new(model),
            obs_scratch: model.scratch(),
            diverged: false,
            ready: false,
            muscle_of_action,
            model: model.clone(),
            prey: PreyState::default(),
            model_free: model.clone(),
            model_loaded: None,
            home_m: [0.0, 0.0],
            mass_a: vec![0.0; nc * nc],
            mass_b: vec![0.0; nc * nc],
            rhs: vec![0.0; nc],
        }
    }
}

/// Per-step output rows of one plant.
struct Out<'a> {
    obs: &'a mut [f32],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    info: &'a mut [f64],
}

/// N plants stepped together.
pub struct EnvBatch {
    cfg: Arc<EnvConfig>,
    base_models: Vec<Arc<Model>>,
    references: Vec<Arc<Reference>>,
    slots: Vec<Slot>,
    obs_len: usize,
    pool: Option<rayon::ThreadPool>,
}

fn action_muscles(model: &Model) -> Result<[usize; 2], ParameterError> {
    let find = |name: &str| {
        model.muscles.iter().position(|m| m.name == name).ok_or_else(|| {
            ParameterError::invalid(
                "muscle",
                format!("the environments need muscles named \"gg\" and \"hg\"; missing {name:?}"),
            )
        })
    };
    if model.n_muscles() != 2 {
        return Err(ParameterError::invalid(
            "muscle",
            format!("the environments need exactly 2 muscles (gg, hg), got {}", model.n_muscles()),
        ));
    }
    Ok([find("gg")?, find("hg")?])
}

impl EnvBatch {
    /// A batch of `n_envs` plants. `base_models` must share the chain size and muscles; the
    /// tracking task needs at least one reference, whose `model` indexes `base_models`.
    /// `num_threads`: a private rayon pool of that size, else the global pool.
    pub fn new(
        cfg: EnvConfig,
        base_models: Vec<Model>,
        references: Vec<Reference>,
        n_envs: usize,
        num_threads: Option<usize>,
    ) -> Result<Self, Error> {
        cfg.validate()?;
        if n_envs == 0 {
            return Err(InputError::new("num_envs", "must be >= 1").into());
        }
        let first = base_models.first().ok_or_else(|| InputError::new("plant", "no plant model given"))?;
        let (n, m) = (first.n_segments(), first.n_muscles());
        let soft_layout = |md: &Model| md.soft.as_ref().map(|s| s.index.clone());
        for model in &base_models {
            action_muscles(model)?;
            if model.n_segments() != n || model.n_muscles() != m || soft_layout(model) != soft_layout(first) {
                return Err(InputError::new(
                    "plant",
                    "every plant of a batch must have the same segments (soft ones alike) and muscles",
                )
                .into());
            }
        }
        match &cfg.task {
            Task::Track(_) => {
                if references.is_empty() {
                    return Err(InputError::new("trials", "the tracking task needs at least one reference").into());
                }
                for (i, r) in references.iter().enumerate() {
                    let arg = format!("reference[{i}]");
                    if r.targets.len() < 2 {
                        return Err(InputError::new(arg, "needs at least two control-grid samples").into());
                    }
                    if r.model >= base_models.len() {
                        return Err(InputError::new(arg, format!("model index {} out of range", r.model)).into());
                    }
                    if !r.start_time_s.is_finite() {
                        return Err(InputError::new(arg, "start time must be finite").into());
                    }
                    if let Some(row) = r.targets.iter().position(|t| t.iter().any(|v| !v.is_finite())) {
                        return Err(InputError::new(arg, format!("target row {row} is not finite")).into());
                    }
                }
            }
            Task::Prey(_) => {}
            Task::Capture(_) => {
                for (i, md) in base_models.iter().enumerate() {
                    if md.mouth.is_none() {
                        return Err(InputError::new(
                            "plant",
                            format!(
                                "the capture task needs a plant with a mouth; plant {i} ({}) has no bones",
                                md.params.name
                            ),
                        )
                        .into());
                    }
                }
            }
        }
        let obs_len = Self::obs_len_for(&cfg, n, m, first.n_soft());
        let base_models: Vec<Arc<Model>> = base_models.into_iter().map(Arc::new).collect();
        let references: Vec<Arc<Reference>> = references.into_iter().map(Arc::new).collect();
        let model = base_models[0].clone();
        let muscle_of_action = action_muscles(&model)?;
        let slots = (0..n_envs).map(|_| Slot::fresh(&model, muscle_of_action)).collect();
        let pool = match num_threads {
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| InputError::new("num_threads", e.to_string()))?,
            ),
            None => None,
        };
        Ok(Self { cfg: Arc::new(cfg), base_models, references, slots, obs_len, pool })
    }

    /// A batch of `n_envs` fresh (not yet reset) plants with this batch's configuration, base
    /// plants and references (shared, not copied), stepped on the global rayon pool. Plants are
    /// independent, so its episodes are, bit for bit, those of this batch.
    pub fn resized(&self, n_envs: usize) -> Result<Self, InputError> {
        if n_envs == 0 {
            return Err(InputError::new("num_envs", "must be >= 1"));
        }
        let model = self.base_models[0].clone();
        let muscle_of_action = action_muscles(&model).map_err(|e| InputError::new("plant", e.to_string()))?;
        let slots = (0..n_envs).map(|_| Slot::fresh(&model, muscle_of_action)).collect();
        Ok(Self {
            cfg: self.cfg.clone(),
            base_models: self.base_models.clone(),
            references: self.references.clone(),
            slots,
            obs_len: self.obs_len,
            pool: None,
        })
    }

    /// The tracking task's reference `i`.
    pub fn reference(&self, i: usize) -> Option<&Reference> {
        self.references.get(i).map(|r| r.as_ref())
    }

    fn obs_len_for(cfg: &EnvConfig, n: usize, m: usize, n_soft: usize) -> usize {
        let plant = 2 * n + 4 * m + 5;
        plant
            + match &cfg.task {
                Task::Track(t) => 5 * (1 + t.lookahead_steps.len()) + 1,
                Task::Prey(_) => 5,
                Task::Capture(_) => 6,
            }
            + 2 * n_soft
    }

    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    pub fn n_envs(&self) -> usize {
        self.slots.len()
    }
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }
    pub fn info_len(&self) -> usize {
        self.cfg.info_names().len()
    }
    pub fn base_model(&self, i: usize) -> &Model {
        &self.base_models[i]
    }
    pub fn n_references(&self) -> usize {
        self.references.len()
    }

    /// The model plant `i` runs in its current episode (randomized or a base model).
    pub fn model(&self, i: usize) -> &Model {
        &self.slots[i].model
    }

    /// Observation entries: (name, unit, low, high), in order. Bounds are true bounds: the
    /// tips lie within the chain's reach, joint rates within `max_speed_rad_s` (faster counts as
    /// divergence), activations in [0, 1], targets within the references' range, the phase in
    /// [0, 1]. Entries the physics does not bound get ±[`UNBOUNDED`] (the largest float32: any
    /// finite observation lies inside; Gymnasium's checker warns on infinite bounds).
    ///
    /// A plant with soft segments appends, after the task's entries, each soft segment's length
    /// `length_<segment>` (m, in (0, [`SOFT_LENGTH_BOUND`]·`max_length_m`]: longer counts as
    /// divergence), then each one's rate `length_rate_<segment>` (m/s, lengthening positive), in
    /// the order of the segments; its reach takes each soft segment at that bound.
    pub fn obs_layout(&self) -> Vec<(String, &'static str, f64, f64)> {
        let model = &self.base_models[0];
        let n = model.n_segments();
        let big = UNBOUNDED;
        let mut reach = 0.0f64;
        let mut jaw_len = 0.0f64;
        let mut a_hi = 1.0f64;
        // A segment's longest length in an environment: its own (rigid) or its soft bound.
        let seg_len = |md: &Model, i: usize| match md.soft.as_ref().and_then(|s| s.index[i].map(|j| &s.axial[j])) {
            Some(ax) => length_bound_m(ax),
            None => md.chain.segments[i].length_m,
        };
        for md in &self.base_models {
            reach = reach.max((0..md.n_segments()).map(|i| seg_len(md, i)).sum::<f64>());
            jaw_len = jaw_len.max(seg_len(md, 0));
            if let Some(a) = &md.params.initial.activation {
                a_hi = a.iter().fold(a_hi, |x, v| x.max(*v));
            }
        }
        // Rounding in the kinematics may put a fully stretched tip an ulp beyond the reach.
        let (reach, jaw_len) = (reach * (1.0 + 1e-6), jaw_len * (1.0 + 1e-6));
        let w = self.cfg.max_speed_rad_s;
        let seg_names: Vec<String> = model.params.segments.iter().map(|s| s.name.clone()).collect();
        let mut out: Vec<(String, &'static str, f64, f64)> = Vec::with_capacity(self.obs_len);
        for s in &seg_names {
            out.push((format!("q_{s}"), "rad", -big, big));
        }
        for s in &seg_names {
            out.push((format!("u_{s}"), "rad/s", -w, w));
        }
        let names = ["gg", "hg"];
        for mname in names {
            out.push((format!("activation_{mname}"), "1", 0.0, a_hi));
        }
        for mname in names {
            out.push((format!("norm_length_{mname}"), "L/L_opt", 0.0, big));
        }
        for mname in names {
            out.push((format!("norm_velocity_{mname}"), "V/(Vmax L_opt)", -big, big));
        }
        for mname in names {
            out.push((format!("norm_force_{mname}"), "F/F0", 0.0, big));
        }
        out.push(("gape".into(), "rad", -big, big));
        out.push(("jaw_tip_x".into(), "m", -jaw_len, jaw_len));
        out.push(("jaw_tip_y".into(), "m", -jaw_len, jaw_len));
        out.push(("tongue_tip_x".into(), "m", -reach, reach));
        out.push(("tongue_tip_y".into(), "m", -reach, reach));
        debug_assert_eq!(out.len(), 2 * n + 13);
        match &self.cfg.task {
            Task::Track(t) => {
                let mut lo = [f64::INFINITY; 5];
                let mut hi = [f64::NEG_INFINITY; 5];
                for r in &self.references {
                    for row in &r.targets {
                        for c in 0..5 {
                            lo[c] = lo[c].min(row[c]);
                            hi[c] = hi[c].max(row[c]);
                        }
                    }
                }
                let block = |out: &mut Vec<(String, &'static str, f64, f64)>, suffix: String| {
                    let names = [
                        "target_gape",
                        "target_jaw_tip_x",
                        "target_jaw_tip_y",
                        "target_tongue_tip_x",
                        "target_tongue_tip_y",
                    ];
                    let units = ["rad", "m", "m", "m", "m"];
                    for c in 0..5 {
                        out.push((format!("{}{suffix}", names[c]), units[c], lo[c], hi[c]));
                    }
                };
                block(&mut out, String::new());
                for l in &t.lookahead_steps {
                    block(&mut out, format!("_plus_{l}"));
                }
                out.push(("phase".into(), "t/T", 0.0, 1.0));
            }
            Task::Prey(p) => {
                let b = p.prey_box_m;
                out.push(("prey_x".into(), "m", b[0], b[1]));
                out.push(("prey_y".into(), "m", b[2], b[3]));
                out.push(("prey_minus_tip_x".into(), "m", b[0] - reach, b[1] + reach));
                out.push(("prey_minus_tip_y".into(), "m", b[2] - reach, b[3] + reach));
                out.push(("phase".into(), "t/T", 0.0, 1.0));
            }
            Task::Capture(_) => {
                // A torn-off prey flies on, so its position is not bounded by the region.
                out.push(("prey_x".into(), "m", -big, big));
                out.push(("prey_y".into(), "m", -big, big));
                out.push(("prey_minus_tip_x".into(), "m", -big, big));
                out.push(("prey_minus_tip_y".into(), "m", -big, big));
                out.push(("adhered".into(), "1", 0.0, 1.0));
                out.push(("phase".into(), "t/T", 0.0, 1.0));
            }
        }
        if let Some(soft) = &model.soft {
            for (j, ax) in soft.axial.iter().enumerate() {
                let hi = self
                    .base_models
                    .iter()
                    .map(|md| length_bound_m(&md.soft.as_ref().expect("same soft layout").axial[j]))
                    .fold(0.0, f64::max);
                out.push((format!("length_{}", seg_names[ax.segment]), "m", 0.0, hi));
            }
            for ax in &soft.axial {
                out.push((format!("length_rate_{}", seg_names[ax.segment]), "m/s", -big, big));
            }
        }
        debug_assert_eq!(out.len(), self.obs_len);
        out
    }

    /// Start a new episode for plant `i` and write its first observation into `obs` (one row).
    pub fn reset(&mut self, i: usize, spec: EpisodeSpec, obs: &mut [f32]) -> Result<(), Error> {
        if i >= self.slots.len() {
            return Err(
                InputError::new("index", format!("env {i} out of range (num_envs = {})", self.slots.len())).into()
            );
        }
        let (model, t_origin, n_steps) = self.episode_model(&spec)?;
        let y = Self::initial_state(&model, &spec)?;
        self.check_speeds(&y, model.n_segments())?;
        let loaded = self.loaded_model(&model, &spec)?;
        let prey = PreyState {
            adhered: false,
            caught: false,
            xy_m: spec.prey_xy_m,
            v_m_s: [0.0, 0.0],
            near_after_tear: false,
        };
        let state = EnvState { version: STATE_VERSION, spec, y, k: 0, step: 0, diverged: false, prey };
        self.install(i, model, loaded, t_origin, n_steps, state);
        self.write_obs(i, obs);
        Ok(())
    }

    fn episode_model(&self, spec: &EpisodeSpec) -> Result<(Arc<Model>, f64, usize), Error> {
        let (base, t_origin, n_steps) = match &self.cfg.task {
            Task::Track(_) => {
                let r = self.references.get(spec.reference).ok_or_else(|| {
                    InputError::new(
                        "reference",
                        format!("index {} out of range ({} references)", spec.reference, self.references.len()),
                    )
                })?;
                (r.model, r.start_time_s, r.n_steps())
            }
            Task::Prey(_) | Task::Capture(_) => {
                let p = self.cfg.task.prey().expect("a prey task");
                if spec.reference >= self.base_models.len() {
                    return Err(
                        InputError::new("reference", format!("model index {} out of range", spec.reference)).into()
                    );
                }
                let [x, y] = spec.prey_xy_m;
                let b = p.prey_box_m;
                if !(x >= b[0] && x <= b[1] && y >= b[2] && y <= b[3]) {
                    return Err(InputError::new(
                        "prey_xy_m",
                        format!("{:?} lies outside the prey region {b:?}", spec.prey_xy_m),
                    )
                    .into());
                }
                (spec.reference, p.start_time_s, p.episode_steps)
            }
        };
        let base = &self.base_models[base];
        let (n, m) = (base.n_segments(), base.n_muscles());
        let check = |name: &str, v: &[f64], len: usize, positive: bool| -> Result<(), InputError> {
            if !v.is_empty() && v.len() != len {
                return Err(InputError::new(name, format!("expected {len} values or none, got {}", v.len())));
            }
            if let Some(j) = v.iter().position(|x| !x.is_finite() || (positive && *x <= 0.0)) {
                let what = if positive && v[j].is_finite() { "> 0" } else { "finite" };
                return Err(InputError::new(name, format!("entry {j} is {}; must be {what}", v[j])));
            }
            Ok(())
        };
        check("muscle_strength", &spec.muscle_strength, m, true)?;
        check("segment_mass", &spec.segment_mass, n, true)?;
        check("q_offset_rad", &spec.q_offset_rad, n, false)?;
        check("u_offset_rad_s", &spec.u_offset_rad_s, n, false)?;
        let nominal = spec.muscle_strength.iter().all(|&s| s == 1.0) && spec.segment_mass.iter().all(|&s| s == 1.0);
        if nominal {
            return Ok((base.clone(), t_origin, n_steps));
        }
        let mut p = base.params.clone();
        for (mp, s) in p.muscles.iter_mut().zip(&spec.muscle_strength) {
            mp.pcsa_m2 *= s;
        }
        for (sp, s) in p.segments.iter_mut().zip(&spec.segment_mass) {
            sp.mass_kg *= s;
            if let Some(inertia) = sp.inertia_kg_m2.as_mut() {
                *inertia *= s;
            }
        }
        Ok((Arc::new(Model::new(p)?), t_origin, n_steps))
    }

    /// Capture: the episode's plant with the prey on the pad — the last segment carrying the
    /// prey as a point mass at its tip (mass, centre of mass and inertia combined).
    ///
    /// A soft last segment carries it at its (moving) tip, the point at `length_m` of the
    /// reference segment: the combined mass deforms by the same affine map, so the hydrostat's
    /// inertia rule ([`crate::soft`]) holds with the combined axial second moment about the new
    /// centre of mass, `J_a + m(a − a')² + m_p(L − a')²` (the prey on the axis adds no radial
    /// moment). The parameter file cannot state that moment, so the loaded model's axial data
    /// are set directly; its `params` give the combined mass and centre of mass.
    fn loaded_model(&self, model: &Model, spec: &EpisodeSpec) -> Result<Option<Arc<Model>>, Error> {
        if !matches!(self.cfg.task, Task::Capture(_)) {
            return Ok(None);
        }
        let mp = spec.prey_mass_kg;
        let frog = model.params.body_mass_kg.unwrap_or(f64::INFINITY);
        if !(mp.is_finite() && mp > 0.0 && mp < frog) {
            return Err(ParameterError::out_of_range(
                "prey_mass_kg",
                mp,
                format!("> 0 and below the frog's body mass ({frog} kg)"),
            )
            .into());
        }
        let mut p = model.params.clone();
        p.name = format!("{} carrying a {mp} kg prey", p.name);
        let last = p.segments.len() - 1;
        if let Some((soft, j)) = model.soft.as_ref().and_then(|s| s.index[last].map(|j| (s, j))) {
            let seg = &mut p.segments[last];
            let (m, l, ca) = (seg.mass_kg, seg.length_m, seg.com_along_m);
            let mt = m + mp;
            let na = (m * ca + mp * l) / mt;
            seg.mass_kg = mt;
            seg.com_along_m = na;
            let mut loaded = Model::new(p)?;
            let ax = &mut loaded.soft.as_mut().expect("the same soft segments").axial[j];
            let base = &soft.axial[j];
            ax.j_axial_kg_m2 = base.j_axial_kg_m2 + m * (ca - na).powi(2) + mp * (l - na).powi(2);
            ax.j_radial_kg_m2 = base.j_radial_kg_m2;
            return Ok(Some(Arc::new(loaded)));
        }
        let seg = p.segments.last_mut().expect("a chain has segments");
        let (m, l, ca, cp) = (seg.mass_kg, seg.length_m, seg.com_along_m, seg.com_perp_m);
        let i_com = seg.inertia_about_com_kg_m2();
        let mt = m + mp;
        let (na, np) = ((m * ca + mp * l) / mt, m * cp / mt);
        let inertia = i_com + m * ((ca - na).powi(2) + (cp - np).powi(2)) + mp * ((l - na).powi(2) + np * np);
        seg.capsule_radius_m = seg.capsule_radius();
        seg.shape = None;
        seg.mass_kg = mt;
        seg.com_along_m = na;
        seg.com_perp_m = np;
        seg.inertia_kg_m2 = Some(inertia);
        Ok(Some(Arc::new(Model::new(p)?)))
    }

    fn initial_state(model: &Model, spec: &EpisodeSpec) -> Result<Vec<f64>, Error> {
        let n = model.n_segments();
        let rest = model.initial_state();
        let mut y = rest.clone();
        let offset = |y: &mut Vec<f64>, scale: f64| {
            for (j, dq) in spec.q_offset_rad.iter().enumerate() {
                let mut q = rest[j] + scale * dq;
                for l in model.limits.iter().filter(|l| l.joint == j) {
                    q = q.clamp(l.lower_rad, l.upper_rad);
                }
                y[j] = q;
            }
        };
        offset(&mut y, 1.0);
        // With a mouth, posture noise must not start the tongue inside bone: the offsets are
        // halved (at most 20 times, then dropped) until no capsule is deeper than 0.05 mm.
        if let (Some(mouth), false) = (&model.mouth, spec.q_offset_rad.is_empty()) {
            let mut kin = crate::chain::Kinematics::new(n);
            let mut cs = mouth.scratch(n);
            let mut g = vec![0.0; n];
            let zeros = vec![0.0; n];
            let mut scale = 1.0;
            for _ in 0..=20 {
                match &model.soft {
                    // At the initial lengths, at rest (the rates do not move the capsules).
                    Some(soft) => {
                        let l0 = 2 * n + model.n_muscles();
                        let len = &y[l0..l0 + soft.len()];
                        soft.kinematics(&model.chain, &y[..n], &zeros, len, &zeros[..soft.len()], &mut kin);
                    }
                    None => model.chain.kinematics(&y[..n], &zeros, &mut kin),
                }
                mouth.apply(&kin, &zeros, &mut cs, &mut g);
                if cs.bone_depth_m.iter().all(|&d| d <= 5e-5) {
                    break;
                }
                scale *= 0.5;
                offset(&mut y, if scale < 1e-6 { 0.0 } else { scale });
            }
        }
        for (j, du) in spec.u_offset_rad_s.iter().enumerate() {
            y[n + j] += du;
        }
        model.check_state("initial_state", &y)?;
        Ok(y)
    }

    fn check_speeds(&self, y: &[f64], n: usize) -> Result<(), InputError> {
        let w = self.cfg.max_speed_rad_s;
        if let Some(j) = y[n..2 * n].iter().position(|u| u.abs() > w) {
            return Err(InputError::new(
                "state",
                format!("joint rate {j} = {} rad/s exceeds max_speed_rad_s = {w}", y[n + j]),
            ));
        }
        Ok(())
    }

    fn install(
        &mut self,
        i: usize,
        model: Arc<Model>,
        loaded: Option<Arc<Model>>,
        t_origin: f64,
        n_steps: usize,
        state: EnvState,
    ) {
        let slot = &mut self.slots[i];
        // The resting tongue tip (where a caught prey is brought) of this episode's plant.
        let n = model.n_segments();
        let y0 = model.initial_state();
        if model.state_len() != slot.model.state_len() {
            slot.obs_scratch = model.scratch();
        }
        state_kinematics(&model, &y0, &mut slot.obs_scratch.kin);
        let home = slot.obs_scratch.kin.joint_m[n];
        slot.home_m = [home.x, home.y];
        slot.prey = state.prey;
        slot.model_free = model.clone();
        let model = match (&loaded, state.prey.adhered) {
            (Some(l), true) => l.clone(),
            _ => model,
        };
        slot.model_loaded = loaded;
        if model.state_len() != slot.model.state_len() {
            slot.stepper = Stepper::new(&model);
            let nc = model.n_coordinates();
            (slot.mass_a, slot.mass_b, slot.rhs) = (vec![0.0; nc * nc], vec![0.0; nc * nc], vec![0.0; nc]);
        }
        slot.muscle_of_action = action_muscles(&model).expect("checked for the base models");
        slot.model = model;
        slot.spec = state.spec;
        slot.y_prev.clone_from(&state.y);
        slot.y = state.y;
        slot.k = state.k;
        slot.step = state.step;
        slot.diverged = state.diverged;
        slot.t_origin = t_origin;
        slot.n_steps = n_steps;
        slot.held.jaw_torque_n_m = 0.0;
        slot.held.excitation.iter_mut().for_each(|e| *e = 0.0);
        slot.ready = true;
    }

    /// A snapshot of plant `i` (restorable with [`EnvBatch::set_state`]).
    pub fn get_state(&self, i: usize) -> Result<EnvState, InputError> {
        let slot = self.slots.get(i).ok_or_else(|| InputError::new("index", format!("env {i} out of range")))?;
        if !slot.ready {
            return Err(InputError::new("state", "the environment has not been reset"));
        }
        Ok(EnvState {
            version: STATE_VERSION,
            spec: slot.spec.clone(),
            y: slot.y.clone(),
            k: slot.k,
            step: slot.step,
            diverged: slot.diverged,
            prey: slot.prey,
        })
    }

    /// Restore plant `i` from a snapshot and write its observation.
    pub fn set_state(&mut self, i: usize, state: EnvState, obs: &mut [f32]) -> Result<(), Error> {
        if i >= self.slots.len() {
            return Err(InputError::new("index", format!("env {i} out of range")).into());
        }
        if state.version != STATE_VERSION {
            return Err(InputError::new(
                "state",
                format!("version {} is not supported (expected {STATE_VERSION})", state.version),
            )
            .into());
        }
        let (model, t_origin, n_steps) = self.episode_model(&state.spec)?;
        if state.y.len() != model.state_len() {
            return Err(InputError::new(
                "state",
                format!("y has {} values, the plant needs {}", state.y.len(), model.state_len()),
            )
            .into());
        }
        if let Some(j) = state.y.iter().position(|v| !v.is_finite()) {
            return Err(InputError::new("state", format!("y[{j}] is {}; must be finite", state.y[j])).into());
        }
        self.check_speeds(&state.y, model.n_segments())?;
        if model.soft.is_some() {
            let l0 = 2 * model.n_segments() + model.n_muscles();
            if let Some(j) = state.y[l0..l0 + model.n_soft()].iter().position(|&l| l <= 0.0) {
                return Err(InputError::new(
                    "state",
                    format!("soft segment {j} length {} m is not positive", state.y[l0 + j]),
                )
                .into());
            }
            if let Some((j, l)) = beyond_length_bound(&model, &state.y) {
                return Err(InputError::new(
                    "state",
                    format!("soft segment {j} length {l} m exceeds {SOFT_LENGTH_BOUND} × its max_length_m"),
                )
                .into());
            }
        }
        let per_step = self.cfg.n_substeps as u64;
        if state.k != state.step as u64 * per_step {
            return Err(InputError::new(
                "state",
                format!("k = {} does not match step = {} × {per_step} substeps", state.k, state.step),
            )
            .into());
        }
        let loaded = self.loaded_model(&model, &state.spec)?;
        if state.prey.adhered && loaded.is_none() {
            return Err(InputError::new("state", "an adhered prey needs the capture task").into());
        }
        self.install(i, model, loaded, t_origin, n_steps, state);
        self.write_obs(i, obs);
        Ok(())
    }

    /// Check an action buffer (`n_envs × 3`): NaN in a row that will be stepped is an error
    /// naming the entry.
    fn check_actions(&self, actions: &[f32], active: Option<&[bool]>) -> Result<(), InputError> {
        let need = self.slots.len() * ACTION_LEN;
        if actions.len() != need {
            return Err(InputError::new(
                "action",
                format!("expected {need} values ({} envs × {ACTION_LEN}), got {}", self.slots.len(), actions.len()),
            ));
        }
        let stepped = |p: usize| active.is_none_or(|a| a[p / ACTION_LEN]);
        if let Some(p) = (0..actions.len()).find(|&p| actions[p].is_nan() && stepped(p)) {
            let (i, j) = (p / ACTION_LEN, p % ACTION_LEN);
            let what = ["jaw torque", "GG excitation", "HG excitation"][j];
            let msg = if self.slots.len() == 1 {
                format!("action[{j}] ({what}) is NaN")
            } else {
                format!("actions[{i}, {j}] (env {i}, {what}) is NaN")
            };
            return Err(InputError::new("action", msg));
        }
        if let Some(i) = (0..self.slots.len()).find(|&i| !self.slots[i].ready && active.is_none_or(|a| a[i])) {
            return Err(InputError::new("reset", format!("env {i} must be reset before it is stepped")));
        }
        Ok(())
    }

    /// One control step of every plant whose `active` flag is set (all when `active` is None).
    /// Inactive plants and their output rows are left untouched. Buffers are row-major:
    /// `actions` n×3, `obs` n×obs_len, `info` n×info_len.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        actions: &[f32],
        active: Option<&[bool]>,
        obs: &mut [f32],
        reward: &mut [f64],
        terminated: &mut [bool],
        truncated: &mut [bool],
        info: &mut [f64],
    ) -> Result<(), InputError> {
        let n = self.slots.len();
        if let Some(a) = active {
            if a.len() != n {
                return Err(InputError::new("active", format!("expected {n} flags, got {}", a.len())));
            }
        }
        self.check_actions(actions, active)?;
        let (d, w) = (self.obs_len, self.info_len());
        if obs.len() != n * d
            || reward.len() != n
            || terminated.len() != n
            || truncated.len() != n
            || info.len() != n * w
        {
            return Err(InputError::new("buffers", "output buffers do not match the batch size"));
        }
        let cfg: &EnvConfig = &self.cfg;
        let refs = &self.references;
        type Item<'a> = (
            ((((((usize, &'a mut Slot), &'a [f32]), &'a mut [f32]), &'a mut f64), &'a mut bool), &'a mut bool),
            &'a mut [f64],
        );
        let run = |item: Item<'_>| {
            let (((((((i, slot), act), obs), reward), term), trunc), info) = item;
            if active.is_some_and(|a| !a[i]) {
                return;
            }
            let out = Out { obs, reward, terminated: term, truncated: trunc, info };
            step_slot(cfg, refs, slot, act, out);
        };
        let slots = &mut self.slots;
        if n == 1 {
            run((
                (
                    (((((0, &mut slots[0]), actions), &mut obs[..]), &mut reward[0]), &mut terminated[0]),
                    &mut truncated[0],
                ),
                &mut info[..],
            ));
            return Ok(());
        }
        let mut par = move || {
            slots
                .par_iter_mut()
                .enumerate()
                .zip(actions.par_chunks(ACTION_LEN))
                .zip(obs.par_chunks_mut(d))
                .zip(reward.par_iter_mut())
                .zip(terminated.par_iter_mut())
                .zip(truncated.par_iter_mut())
                .zip(info.par_chunks_mut(w))
                .with_max_len(1)
                .for_each(run)
        };
        match &self.pool {
            Some(pool) => pool.install(par),
            None => par(),
        }
        Ok(())
    }

    /// Write plant `i`'s observation at its current state into `obs` (one row).
    pub fn write_obs(&mut self, i: usize, obs: &mut [f32]) {
        let cfg: &EnvConfig = &self.cfg;
        let refs = &self.references;
        let slot = &mut self.slots[i];
        write_observation(cfg, refs, slot, obs);
    }

    /// Joint positions and muscle paths of plant `i` (for rendering).
    pub fn geometry(&mut self, i: usize) -> Geometry {
        let slot = &mut self.slots[i];
        let model = &slot.model;
        let n = model.n_segments();
        let s = &mut slot.obs_scratch;
        state_kinematics(model, &slot.y, &mut s.kin);
        let k = &s.kin;
        let joint_xy_m = k.joint_m.iter().map(|p| [p.x, p.y]).collect();
        // The hyoid's offset at the plant's current time moves its muscle's origin.
        let t = slot.t_origin + slot.k as f64 * self.cfg.physics_dt_s;
        let hyoid = model.hyoid.as_ref().map(|h| (h.muscle, h.offset(t).0));
        let muscle_paths = model
            .muscles
            .iter()
            .enumerate()
            .map(|(j, mus)| {
                let mut origin = k.point(mus.origin.body, mus.origin.local_m);
                if let Some((hm, d)) = hyoid {
                    if hm == j {
                        origin += d;
                    }
                }
                mus.heads
                    .iter()
                    .map(|head| {
                        let ins = k.point(head.insertion.body, head.insertion.local_m);
                        let mut pts = vec![[origin.x, origin.y]];
                        let mut prev = origin;
                        for (j, via) in mus.via.iter().enumerate() {
                            let here = k.point(via.body, via.local_m);
                            if let Some(side) = via.wrap {
                                let next = mus.via.get(j + 1).map_or(ins, |v| k.point(v.body, v.local_m));
                                let c = cross(next - prev, here - prev);
                                let on_side = match side {
                                    crate::params::Side::Left => c > 0.0,
                                    crate::params::Side::Right => c < 0.0,
                                };
                                if !on_side {
                                    continue;
                                }
                            }
                            pts.push([here.x, here.y]);
                            prev = here;
                        }
                        pts.push([ins.x, ins.y]);
                        pts
                    })
                    .collect()
            })
            .collect();
        let activation = slot.y[2 * n..2 * n + model.n_muscles()].to_vec();
        let segment_thinning = if model.soft.is_some() { k.thinning.clone() } else { vec![] };
        Geometry { joint_xy_m, muscle_paths, activation, segment_thinning }
    }
}

/// Map one action to held inputs (clip, then the linear map or the raw bounds).
#[inline]
fn apply_action(cfg: &EnvConfig, act: &[f32], muscles: [usize; 2], held: &mut HeldInputs) {
    let t_max = cfg.max_jaw_torque_n_m;
    let [m_gg, m_hg] = cfg.max_excitation;
    let a: [f64; 3] = [act[0] as f64, act[1] as f64, act[2] as f64];
    let (tau, e) = match cfg.action_mode {
        ActionMode::Normalized => {
            let c = a.map(|v| v.clamp(-1.0, 1.0));
            (c[0] * t_max, [(c[1] + 1.0) * 0.5 * m_gg, (c[2] + 1.0) * 0.5 * m_hg])
        }
        ActionMode::Raw => (a[0].clamp(-t_max, t_max), [a[1].clamp(0.0, m_gg), a[2].clamp(0.0, m_hg)]),
    };
    held.jaw_torque_n_m = tau;
    held.excitation[muscles[0]] = e[0];
    held.excitation[muscles[1]] = e[1];
}

fn step_slot(cfg: &EnvConfig, refs: &[Arc<Reference>], slot: &mut Slot, act: &[f32], out: Out<'_>) {
    apply_action(cfg, act, slot.muscle_of_action, &mut slot.held);
    slot.y_prev.copy_from_slice(&slot.y);
    let k_prev = slot.k;
    let advanced = slot.stepper.advance(
        &slot.model,
        &mut slot.held,
        slot.t_origin,
        &mut slot.k,
        &mut slot.y,
        cfg.physics_dt_s,
        cfg.n_substeps,
        cfg.max_speed_rad_s,
    );
    let diverged = advanced.is_err() || beyond_length_bound(&slot.model, &slot.y).is_some();
    if diverged {
        // Never hand out a broken state: go back to the last good one and end the episode.
        slot.y.copy_from_slice(&slot.y_prev);
        slot.k = k_prev + cfg.n_substeps as u64;
        slot.diverged = true;
    }
    slot.step += 1;
    let mut holding_force_n = 0.0;
    let mut newly_caught = false;
    if let (Task::Capture(c), false) = (&cfg.task, slot.diverged) {
        (holding_force_n, newly_caught) = update_prey(cfg, c, slot);
    }
    write_observation(cfg, refs, slot, out.obs);
    let s = &slot.obs_scratch; // holds the kinematics of the state just observed
    let contact_force_n: f64 = s.contact.bone_force_n.iter().sum();
    let penetration_m = s.contact.bone_depth_m.iter().fold(0.0f64, |a, &b| a.max(b));
    let n = slot.model.n_segments();
    let tip = s.kin.joint_m[n];
    let jaw_tip = s.kin.joint_m[1.min(n)];
    let gape = Model::gape_rad(&slot.y);
    let [g, h] = slot.muscle_of_action;
    let (e_gg, e_hg) = (slot.held.excitation[g], slot.held.excitation[h]);
    let tau = slot.held.jaw_torque_n_m;
    let t_now = slot.t_origin + slot.k as f64 * cfg.physics_dt_s;
    let at_end = slot.step >= slot.n_steps;
    let info = out.info;
    match &cfg.task {
        Task::Track(t) => {
            let target = refs[slot.spec.reference].targets[slot.step.min(slot.n_steps)];
            let e_tongue = ((tip.x - target[3]).powi(2) + (tip.y - target[4]).powi(2)).sqrt();
            let e_jaw = ((jaw_tip.x - target[1]).powi(2) + (jaw_tip.y - target[2]).powi(2)).sqrt();
            let e_gape = gape - target[0];
            let terms = [
                -t.tongue_weight * (e_tongue / ERROR_SCALE_M).powi(2),
                -t.jaw_weight * (e_jaw / ERROR_SCALE_M).powi(2),
                -t.gape_weight * e_gape * e_gape,
                -t.effort_weight * (e_gg * e_gg + e_hg * e_hg),
                -t.torque_weight * (tau / cfg.max_jaw_torque_n_m).powi(2),
            ];
            // Summed left to right from 0.0, as Python's sum() over the info terms does.
            *out.reward = terms.iter().fold(0.0, |acc, v| acc + v);
            info[..5].copy_from_slice(&terms);
            info[5] = e_tongue;
            info[6] = e_jaw;
            info[7] = e_gape.abs();
            info[8] = e_gg;
            info[9] = e_hg;
            info[10] = tau;
            info[11] = t_now;
            info[12] = if slot.diverged { 1.0 } else { 0.0 };
            info[13] = contact_force_n;
            info[14] = penetration_m;
            let end = at_end && !slot.diverged;
            *out.terminated = slot.diverged || (end && t.terminate_at_end);
            *out.truncated = end && !t.terminate_at_end;
        }
        Task::Prey(p) => {
            let d = ((tip.x - slot.spec.prey_xy_m[0]).powi(2) + (tip.y - slot.spec.prey_xy_m[1]).powi(2)).sqrt();
            let success = !slot.diverged && d <= p.contact_radius_m;
            let terms = [
                -p.distance_weight * d / ERROR_SCALE_M,
                if success { p.success_bonus } else { 0.0 },
                -p.effort_weight * (e_gg * e_gg + e_hg * e_hg),
                -p.torque_weight * (tau / cfg.max_jaw_torque_n_m).powi(2),
            ];
            *out.reward = terms.iter().fold(0.0, |acc, v| acc + v);
            info[..4].copy_from_slice(&terms);
            info[4] = d;
            info[5] = e_gg;
            info[6] = e_hg;
            info[7] = tau;
            info[8] = t_now;
            info[9] = if success { 1.0 } else { 0.0 };
            info[10] = if slot.diverged { 1.0 } else { 0.0 };
            info[11] = contact_force_n;
            info[12] = penetration_m;
            *out.terminated = slot.diverged || success;
            *out.truncated = !*out.terminated && at_end;
        }
        Task::Capture(c) => {
            let p = &c.prey;
            let [px, py] = slot.prey.xy_m;
            let d_tip = ((tip.x - px).powi(2) + (tip.y - py).powi(2)).sqrt();
            let d_home = ((px - slot.home_m[0]).powi(2) + (py - slot.home_m[1]).powi(2)).sqrt();
            let adhered = slot.prey.adhered;
            // Inside the closed mouth: carried on the pad behind the jaw tip with the mouth shut.
            let success = !slot.diverged && adhered && gape <= c.closed_gape_rad && px < jaw_tip.x;
            let reach_term = if adhered { 0.0 } else { d_tip };
            let terms = [
                -p.distance_weight * (reach_term + d_home) / ERROR_SCALE_M,
                if newly_caught { c.adhesion_bonus } else { 0.0 },
                if success { p.success_bonus } else { 0.0 },
                -p.effort_weight * (e_gg * e_gg + e_hg * e_hg),
                -p.torque_weight * (tau / cfg.max_jaw_torque_n_m).powi(2),
            ];
            *out.reward = terms.iter().fold(0.0, |acc, v| acc + v);
            info[..5].copy_from_slice(&terms);
            let flag = |b: bool| if b { 1.0 } else { 0.0 };
            let rest = [
                d_tip,
                d_home,
                px,
                py,
                flag(adhered),
                holding_force_n,
                contact_force_n,
                penetration_m,
                e_gg,
                e_hg,
                tau,
                gape,
                t_now,
                flag(success),
                flag(slot.diverged),
            ];
            info[5..20].copy_from_slice(&rest);
            *out.terminated = slot.diverged || success;
            *out.truncated = !*out.terminated && at_end;
        }
    }
}

/// Capture: move the prey through one control step — it rides on the pad (and tears off if
/// holding it takes more than the pull-off force) or flies free (and adheres if the pad reaches
/// it). Returns the holding force (N) and whether the prey adhered for the first time.
fn update_prey(cfg: &EnvConfig, c: &CaptureTask, slot: &mut Slot) -> (f64, bool) {
    let n = slot.model.n_segments();
    let mp = slot.spec.prey_mass_kg;
    let g = slot.model.chain.gravity_m_s2;
    let (tip, v_tip, a_tip) =
        tip_motion(&slot.model, &slot.y, slot.stepper.last_derivative(), &mut slot.obs_scratch.kin);
    let mut holding = 0.0;
    let mut newly = false;
    if slot.prey.adhered {
        holding = ((a_tip - g) * mp).norm();
        if holding > c.pull_off_force_n {
            // Torn off: the prey leaves with the pad's velocity; the chain keeps its rates
            // (M_loaded·u = M_free·u + m·Jᵀ·v_tip, so momentum is conserved as it is).
            slot.prey.adhered = false;
            slot.prey.near_after_tear = true;
            slot.prey.v_m_s = [v_tip.x, v_tip.y];
            slot.model = slot.model_free.clone();
        }
        slot.prey.xy_m = [tip.x, tip.y];
    } else {
        let dt = cfg.control_dt_s();
        let v = [slot.prey.v_m_s[0] + g.x * dt, slot.prey.v_m_s[1] + g.y * dt];
        slot.prey.v_m_s = v;
        slot.prey.xy_m = [slot.prey.xy_m[0] + v[0] * dt, slot.prey.xy_m[1] + v[1] * dt];
        let d = ((tip.x - slot.prey.xy_m[0]).powi(2) + (tip.y - slot.prey.xy_m[1]).powi(2)).sqrt();
        if d > c.prey.contact_radius_m {
            slot.prey.near_after_tear = false;
        } else if !slot.prey.near_after_tear {
            if let Some(loaded) = slot.model_loaded.clone() {
                let vp = nalgebra::Vector2::new(v[0], v[1]);
                let caught = match &slot.model_free.soft {
                    None => capture_rigid(slot, &loaded, n, mp, tip, vp),
                    Some(_) => capture_soft(slot, &loaded, mp, tip, vp),
                };
                if caught {
                    slot.model = loaded;
                    slot.prey.adhered = true;
                    slot.prey.xy_m = [tip.x, tip.y];
                    slot.prey.v_m_s = [0.0, 0.0];
                    newly = !slot.prey.caught;
                    slot.prey.caught = true;
                }
            }
        }
    }
    (holding, newly)
}

/// The tongue tip's position, velocity and acceleration at state `y` of `model`, whose
/// derivative is `dy`; leaves the state's kinematics in `kin`.
fn tip_motion(
    model: &Model,
    y: &[f64],
    dy: &[f64],
    kin: &mut Kinematics,
) -> (nalgebra::Vector2<f64>, nalgebra::Vector2<f64>, nalgebra::Vector2<f64>) {
    let n = model.n_segments();
    let (mut v_tip, mut a_tip) = (nalgebra::Vector2::zeros(), nalgebra::Vector2::zeros());
    let mut alpha = 0.0;
    match &model.soft {
        None => {
            model.chain.kinematics(&y[..n], &y[n..2 * n], kin);
            // Tip velocity and acceleration: Σ_k ω_k·perp(ℓ_k) and Σ_k [α_k·perp(ℓ_k) − ω_k²·ℓ_k],
            // with ℓ_k = p_{k+1} − p_k, ω_k and α_k the absolute angular velocity and acceleration.
            let du = &dy[n..2 * n];
            for (k, (&w, &duk)) in kin.omega_rad_s[..n].iter().zip(du).enumerate() {
                let l = kin.joint_m[k + 1] - kin.joint_m[k];
                alpha += duk;
                v_tip += crate::chain::perp(l) * w;
                a_tip += crate::chain::perp(l) * alpha - l * (w * w);
            }
        }
        Some(soft) => {
            state_kinematics(model, y, kin);
            // With ℓ_k = len_k·e_k: d/dt ℓ_k = v_k e_k + ω_k perp(ℓ_k), and
            // d²/dt² ℓ_k = a_k e_k + 2 v_k ω_k perp(e_k) + α_k perp(ℓ_k) − ω_k² ℓ_k, with v_k and
            // a_k the length's rate and acceleration (zero for a rigid segment).
            let (l0, ns) = (2 * n + model.n_muscles(), soft.len());
            for k in 0..n {
                let l = kin.joint_m[k + 1] - kin.joint_m[k];
                let e = nalgebra::Vector2::new(kin.cos[k], kin.sin[k]);
                let (w, v) = (kin.omega_rad_s[k], kin.length_rate_m_s[k]);
                let acc = soft.index[k].map_or(0.0, |j| dy[l0 + ns + j]);
                alpha += dy[n + k];
                v_tip += crate::chain::perp(l) * w + e * v;
                a_tip += crate::chain::perp(l) * alpha - l * (w * w) + crate::chain::perp(e) * (2.0 * v * w) + e * acc;
            }
        }
    }
    (kin.joint_m[n], v_tip, a_tip)
}

/// Perfectly inelastic capture on a rigid chain: generalized momentum is conserved,
/// u' = M_loaded⁻¹ (M_free·u + m·Jᵀ·v_prey), J the tip's Jacobian. Needs the free plant's
/// kinematics of the state in `slot.obs_scratch`; false (nothing changed) if the solve fails.
fn capture_rigid(
    slot: &mut Slot,
    loaded: &Model,
    n: usize,
    mp: f64,
    tip: nalgebra::Vector2<f64>,
    vp: nalgebra::Vector2<f64>,
) -> bool {
    let kin = &slot.obs_scratch.kin;
    let (q, u) = (&slot.y[..n], &slot.y[n..2 * n]);
    slot.model_free.chain.mass_matrix(kin, &mut slot.mass_a);
    for r in 0..n {
        let mu: f64 = (0..n).map(|s| slot.mass_a[r * n + s] * u[s]).sum();
        slot.rhs[r] = mu + mp * crate::chain::cross(tip - kin.joint_m[r], vp);
    }
    let kin2 = &mut slot.stepper.scratch().kin;
    loaded.chain.kinematics(q, u, kin2);
    loaded.chain.mass_matrix(kin2, &mut slot.mass_b);
    if crate::linalg::cholesky_solve_in_place(&mut slot.mass_b, &mut slot.rhs, n) {
        slot.y[n..2 * n].copy_from_slice(&slot.rhs);
        true
    } else {
        false
    }
}

/// [`capture_rigid`] on a chain with soft segments: the speeds are the joint rates and the
/// length rates, and the tip's Jacobian column of a length is its segment's axis (every soft
/// segment lies between the jaw joint and the tip).
fn capture_soft(
    slot: &mut Slot,
    loaded: &Model,
    mp: f64,
    tip: nalgebra::Vector2<f64>,
    vp: nalgebra::Vector2<f64>,
) -> bool {
    let free = slot.model_free.clone();
    let soft = free.soft.as_ref().expect("a soft plant");
    let (n, ns) = (free.n_segments(), soft.len());
    let (l0, nc) = (2 * n + free.n_muscles(), n + ns);
    let kin = &slot.obs_scratch.kin;
    let y = &slot.y;
    let speed = |i: usize| if i < n { y[n + i] } else { y[l0 + ns + i - n] };
    soft.mass_matrix(&free.chain, kin, &mut slot.mass_a);
    for r in 0..nc {
        let mu: f64 = (0..nc).map(|s| slot.mass_a[r * nc + s] * speed(s)).sum();
        let jt = if r < n {
            crate::chain::cross(tip - kin.joint_m[r], vp)
        } else {
            let k = soft.axial[r - n].segment;
            nalgebra::Vector2::new(kin.cos[k], kin.sin[k]).dot(&vp)
        };
        slot.rhs[r] = mu + mp * jt;
    }
    let kin2 = &mut slot.stepper.scratch().kin;
    state_kinematics(loaded, &slot.y, kin2);
    loaded.soft.as_ref().expect("a soft plant").mass_matrix(&loaded.chain, kin2, &mut slot.mass_b);
    if crate::linalg::cholesky_solve_in_place(&mut slot.mass_b, &mut slot.rhs, nc) {
        slot.y[n..2 * n].copy_from_slice(&slot.rhs[..n]);
        slot.y[l0 + ns..l0 + 2 * ns].copy_from_slice(&slot.rhs[n..nc]);
        true
    } else {
        false
    }
}

/// The observation of `slot` at its current state; leaves the state's kinematics in
/// `slot.obs_scratch`.
fn write_observation(cfg: &EnvConfig, refs: &[Arc<Reference>], slot: &mut Slot, obs: &mut [f32]) {
    let model = &slot.model;
    let n = model.n_segments();
    let t = slot.t_origin + slot.k as f64 * cfg.physics_dt_s;
    let s = &mut slot.obs_scratch;
    model.forces(t, &slot.y, &slot.held, s, Forces::ALL);
    let mut j = 0;
    let mut put = |v: f64| {
        obs[j] = v as f32;
        j += 1;
    };
    for &v in &slot.y[..2 * n] {
        put(v);
    }
    let order = slot.muscle_of_action;
    for &mi in &order {
        put(slot.y[2 * n + mi]);
    }
    for &mi in &order {
        put(s.muscle[mi].length_m / model.muscles[mi].optimal_length_m);
    }
    for &mi in &order {
        put(-s.muscle[mi].velocity_m_s / model.muscles[mi].max_velocity_m_s);
    }
    for &mi in &order {
        put(s.muscle[mi].force_n / model.muscles[mi].max_isometric_force_n);
    }
    put(Model::gape_rad(&slot.y));
    let jaw_tip = s.kin.joint_m[1.min(n)];
    let tip = s.kin.joint_m[n];
    put(jaw_tip.x);
    put(jaw_tip.y);
    put(tip.x);
    put(tip.y);
    let phase = (slot.step as f64 / slot.n_steps as f64).min(1.0);
    match &cfg.task {
        Task::Track(task) => {
            let r = &refs[slot.spec.reference];
            let last = slot.n_steps;
            for v in r.targets[slot.step.min(last)] {
                put(v);
            }
            for &l in &task.lookahead_steps {
                for v in r.targets[(slot.step + l).min(last)] {
                    put(v);
                }
            }
            put(phase);
        }
        Task::Prey(_) => {
            let [px, py] = slot.spec.prey_xy_m;
            put(px);
            put(py);
            put(px - tip.x);
            put(py - tip.y);
            put(phase);
        }
        Task::Capture(_) => {
            let [px, py] = slot.prey.xy_m;
            put(px);
            put(py);
            put(px - tip.x);
            put(py - tip.y);
            put(if slot.prey.adhered { 1.0 } else { 0.0 });
            put(phase);
        }
    }
    if let Some(soft) = &model.soft {
        let l0 = 2 * n + model.n_muscles();
        for &v in &slot.y[l0..l0 + 2 * soft.len()] {
            put(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::{ExcitationSource, OpenLoop};
    use crate::observables::Trajectory;
    use crate::params::PulseParams;
    use crate::sim::{simulate, SimOptions};

    fn track_cfg() -> EnvConfig {
        EnvConfig {
            physics_dt_s: 1e-4,
            n_substeps: 10,
            action_mode: ActionMode::Normalized,
            max_jaw_torque_n_m: 1e-4,
            max_excitation: [1.0, 1.0],
            max_speed_rad_s: 1e5,
            task: Task::Track(TrackTask {
                tongue_weight: 1.0,
                jaw_weight: 1.0,
                gape_weight: 1.0,
                effort_weight: 0.1,
                torque_weight: 0.1,
                lookahead_steps: vec![10, 20],
                terminate_at_end: false,
            }),
        }
    }

    fn reference(n_steps: usize) -> Reference {
        Reference {
            start_time_s: -0.01,
            targets: (0..=n_steps).map(|k| [0.01 * k as f64, 0.02, 0.0, 0.006 + 1e-5 * k as f64, 0.0]).collect(),
            model: 0,
        }
    }

    fn spec() -> EpisodeSpec {
        EpisodeSpec::nominal(0)
    }

    struct Bufs {
        obs: Vec<f32>,
        reward: Vec<f64>,
        term: Vec<bool>,
        trunc: Vec<bool>,
        info: Vec<f64>,
    }

    fn bufs(b: &EnvBatch) -> Bufs {
        let n = b.n_envs();
        Bufs {
            obs: vec![0.0; n * b.obs_len()],
            reward: vec![0.0; n],
            term: vec![false; n],
            trunc: vec![false; n],
            info: vec![0.0; n * b.info_len()],
        }
    }

    fn step(b: &mut EnvBatch, bf: &mut Bufs, actions: &[f32]) {
        b.step(actions, None, &mut bf.obs, &mut bf.reward, &mut bf.term, &mut bf.trunc, &mut bf.info).unwrap();
    }

    #[test]
    fn max_excitation_scales_normalized_actions_and_bounds_raw_ones() {
        let model = Model::preset("litoria-caerulea").unwrap();
        for (mode, act, want) in [
            (ActionMode::Normalized, [0.0f32, 0.0, 1.0], [0.2, 0.1]),
            (ActionMode::Normalized, [0.0, -1.0, 3.0], [0.0, 0.1]),
            (ActionMode::Raw, [0.0, 0.9, 0.05], [0.4, 0.05f32 as f64]),
        ] {
            let mut cfg = track_cfg();
            cfg.action_mode = mode;
            cfg.max_excitation = [0.4, 0.1];
            let mut b = EnvBatch::new(cfg, vec![model.clone()], vec![reference(5)], 1, None).unwrap();
            let mut bf = bufs(&b);
            b.reset(0, spec(), &mut bf.obs).unwrap();
            step(&mut b, &mut bf, &act);
            assert_eq!([bf.info[8], bf.info[9]], want, "{mode:?} {act:?}");
        }
        for bad in [[0.0, 1.0], [1.0, 1.5], [f64::NAN, 1.0]] {
            let mut cfg = track_cfg();
            cfg.max_excitation = bad;
            let err = EnvBatch::new(cfg, vec![model.clone()], vec![reference(5)], 1, None).err().unwrap();
            let j = if bad[0] > 0.0 && bad[0] <= 1.0 { 1 } else { 0 };
            assert!(err.to_string().contains(&format!("max_excitation[{j}]")), "{err}");
        }
    }

    /// 50 steps of one held raw action in a TongueTrack batch of `model`, and the open-loop
    /// rollout with the same constant inputs on the same grid: (the env's state, its buffers,
    /// the rollout).
    fn held_raw_inputs_run(model: &Model) -> (EnvState, Bufs, Trajectory) {
        let mut cfg = track_cfg();
        cfg.action_mode = ActionMode::Raw;
        let mut b = EnvBatch::new(cfg, vec![model.clone()], vec![reference(50)], 1, None).unwrap();
        let mut bf = bufs(&b);
        b.reset(0, spec(), &mut bf.obs).unwrap();
        let (tau, c) = (-4.0e-5, [0.3, 0.02]);
        for _ in 0..50 {
            step(&mut b, &mut bf, &[tau as f32, c[0] as f32, c[1] as f32]);
        }
        let mut ol = OpenLoop::silent(2);
        ol.set_pulses(&[PulseParams {
            onset_s: -1.0,
            torque_n_m: tau as f32 as f64,
            duration_s: None,
            until_closed: false,
        }]);
        ol.excitation = c.iter().map(|&v| ExcitationSource::Constant(v as f32 as f64)).collect();
        let mut opts = SimOptions::new(-0.01, 0.05);
        opts.output_rate_hz = 20.0;
        let traj = simulate(model, &mut ol, &model.initial_state(), &opts).unwrap();
        (b.get_state(0).unwrap(), bf, traj)
    }

    #[test]
    fn raw_held_inputs_reproduce_simulate_bit_for_bit() {
        // A held raw action is the open-loop rollout with constant inputs on the same grid.
        let (st, bf, traj) = held_raw_inputs_run(&Model::preset("litoria-caerulea").unwrap());
        let last = traj.len() - 1;
        assert_eq!(traj.row(&traj.q, last), &st.y[..4]);
        assert_eq!(traj.row(&traj.activation, last), &st.y[8..]);
        assert!(bf.trunc[0] && !bf.term[0]);
    }

    #[test]
    fn a_batch_equals_its_plants_stepped_alone() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let n = 5;
        let mut big = EnvBatch::new(track_cfg(), vec![model.clone()], vec![reference(40)], n, None).unwrap();
        let mut bb = bufs(&big);
        let mut singles: Vec<EnvBatch> = (0..n)
            .map(|_| EnvBatch::new(track_cfg(), vec![model.clone()], vec![reference(40)], 1, None).unwrap())
            .collect();
        let mut sb: Vec<Bufs> = singles.iter().map(bufs).collect();
        for i in 0..n {
            let mut sp = spec();
            sp.muscle_strength = vec![1.0 + 0.05 * i as f64, 1.0];
            sp.q_offset_rad = vec![-0.01 * i as f64, 0.0, 0.0, 0.0];
            big.reset(i, sp.clone(), &mut bb.obs[i * big.obs_len()..(i + 1) * big.obs_len()]).unwrap();
            singles[i].reset(0, sp, &mut sb[i].obs).unwrap();
        }
        for k in 0..40 {
            let acts: Vec<f32> = (0..n * 3).map(|j| (((j * 7 + k * 13) % 17) as f32 / 8.0) - 1.0).collect();
            step(&mut big, &mut bb, &acts);
            for i in 0..n {
                step(&mut singles[i], &mut sb[i], &acts[i * 3..i * 3 + 3]);
                let d = big.obs_len();
                assert_eq!(&bb.obs[i * d..(i + 1) * d], &sb[i].obs[..]);
                assert_eq!(bb.reward[i].to_bits(), sb[i].reward[0].to_bits());
                let w = big.info_len();
                assert_eq!(&bb.info[i * w..(i + 1) * w], &sb[i].info[..]);
            }
        }
    }

    #[test]
    fn nan_action_is_an_error_naming_the_entry_and_changes_nothing() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let mut b = EnvBatch::new(track_cfg(), vec![model], vec![reference(10)], 2, None).unwrap();
        let mut bf = bufs(&b);
        let d = b.obs_len();
        b.reset(0, spec(), &mut bf.obs[..d]).unwrap();
        b.reset(1, spec(), &mut bf.obs[d..]).unwrap();
        let before = b.get_state(1).unwrap();
        let err = b
            .step(
                &[0.0, 0.0, 0.0, 0.0, f32::NAN, 0.0],
                None,
                &mut bf.obs,
                &mut bf.reward,
                &mut bf.term,
                &mut bf.trunc,
                &mut bf.info,
            )
            .unwrap_err();
        assert!(err.message.contains("actions[1, 1]"), "{err}");
        assert_eq!(b.get_state(1).unwrap(), before);
    }

    #[test]
    fn divergence_restores_the_last_good_state_and_terminates() {
        // A featherweight tongue tip makes the limits far too stiff for the 0.1 ms step.
        let mut p = crate::params::PlantParams::preset("litoria-caerulea").unwrap();
        p.segments[3].mass_kg = 1e-12;
        let model = Model::new(p).unwrap();
        let mut b = EnvBatch::new(track_cfg(), vec![model], vec![reference(100)], 1, None).unwrap();
        let mut bf = bufs(&b);
        b.reset(0, spec(), &mut bf.obs).unwrap();
        let mut hit = false;
        for _ in 0..100 {
            step(&mut b, &mut bf, &[-1.0, 1.0, 1.0]);
            assert!(bf.obs.iter().all(|v| v.is_finite()) && bf.reward[0].is_finite());
            if bf.term[0] {
                assert_eq!(bf.info[12], 1.0);
                hit = true;
                break;
            }
        }
        assert!(hit, "the featherweight plant was expected to diverge");
    }

    #[test]
    fn state_round_trip_continues_identically() {
        let model = Model::preset("litoria-caerulea").unwrap();
        let mut b = EnvBatch::new(track_cfg(), vec![model], vec![reference(30)], 1, None).unwrap();
        let mut bf = bufs(&b);
        b.reset(0, spec(), &mut bf.obs).unwrap();
        for _ in 0..10 {
            step(&mut b, &mut bf, &[-0.5, 0.2, -1.0]);
        }
        let snap = b.get_state(0).unwrap();
        let json = serde_json::to_string(&snap).unwrap();
        let mut seq_a = vec![];
        for _ in 0..10 {
            step(&mut b, &mut bf, &[0.3, -0.2, -0.9]);
            seq_a.push(bf.obs.clone());
        }
        b.set_state(0, serde_json::from_str(&json).unwrap(), &mut bf.obs).unwrap();
        for a in &seq_a {
            step(&mut b, &mut bf, &[0.3, -0.2, -0.9]);
            assert_eq!(&bf.obs, a);
        }
    }

    // -- plants with soft segments ------------------------------------------------------------

    fn soft() -> Model {
        Model::preset("litoria-caerulea-soft").unwrap()
    }

    fn capture_cfg() -> EnvConfig {
        let prey = PreyTask {
            distance_weight: 1.0,
            success_bonus: 10.0,
            effort_weight: 0.01,
            torque_weight: 0.01,
            contact_radius_m: 0.0015,
            episode_steps: 200,
            start_time_s: 0.0,
            prey_box_m: [0.0, 0.03, -0.02, 0.01],
        };
        EnvConfig {
            task: Task::Capture(CaptureTask {
                prey,
                adhesion_bonus: 1.0,
                pull_off_force_n: 0.4,
                closed_gape_rad: 0.05,
            }),
            ..track_cfg()
        }
    }

    /// Tongue-tip position of a soft plant's state computed from the angles and lengths alone.
    fn tip_of(model: &Model, y: &[f64]) -> [f64; 2] {
        let n = model.n_segments();
        let soft = model.soft.as_ref().unwrap();
        let l0 = 2 * n + model.n_muscles();
        let (mut th, mut p) = (0.0, [0.0, 0.0]);
        for k in 0..n {
            th += y[k];
            let l = soft.index[k].map_or(model.chain.segments[k].length_m, |j| y[l0 + j]);
            p = [p[0] + l * th.cos(), p[1] + l * th.sin()];
        }
        p
    }

    #[test]
    fn a_soft_plant_observes_its_lengths_and_rates_and_its_stretched_tip() {
        let model = soft();
        let rigid = Model::preset("litoria-caerulea").unwrap();
        let mut b = EnvBatch::new(capture_cfg(), vec![model.clone()], vec![], 1, None).unwrap();
        let br = EnvBatch::new(capture_cfg(), vec![rigid], vec![], 1, None).unwrap();
        assert_eq!(b.obs_len(), br.obs_len() + 6);
        let layout = b.obs_layout();
        let names: Vec<&str> = layout[br.obs_len()..].iter().map(|e| e.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "length_tongue1",
                "length_tongue2",
                "length_tongue3",
                "length_rate_tongue1",
                "length_rate_tongue2",
                "length_rate_tongue3"
            ]
        );
        assert_eq!(layout[br.obs_len()].3, 2.0 * 0.006);
        let mut bf = bufs(&b);
        let mut sp = spec();
        sp.prey_xy_m = [0.02, -0.005];
        sp.prey_mass_kg = 1e-4;
        b.reset(0, sp, &mut bf.obs).unwrap();
        // Stretch the tongue by 30 % and set the lengths moving: the tip follows the lengths.
        let mut st = b.get_state(0).unwrap();
        let l0 = 2 * 4 + 2;
        for j in 0..3 {
            st.y[l0 + j] *= 1.3;
            st.y[l0 + 3 + j] = 0.01 * (j as f64 + 1.0);
        }
        st.y[1] = 0.3 - std::f64::consts::PI; // tongue pointing forward out of the mouth
        b.set_state(0, st.clone(), &mut bf.obs).unwrap();
        let d = b.obs_len();
        for j in 0..6 {
            assert_eq!(bf.obs[d - 6 + j], st.y[l0 + j] as f32);
        }
        let tip = tip_of(&model, &st.y);
        let ti = layout.iter().position(|e| e.0 == "tongue_tip_x").unwrap();
        assert!((bf.obs[ti] as f64 - tip[0]).abs() < 1e-7 && (bf.obs[ti + 1] as f64 - tip[1]).abs() < 1e-7);
        for (j, e) in layout.iter().enumerate() {
            assert!(bf.obs[j] >= e.2 as f32 && bf.obs[j] <= e.3 as f32, "{} = {}", e.0, bf.obs[j]);
        }
        // The thinned segments are in the geometry.
        let g = b.geometry(0);
        assert!((g.segment_thinning[1] - 1.0 / 1.3f64.sqrt()).abs() < 1e-15, "{}", g.segment_thinning[1]);
        assert!((g.joint_xy_m[4][0] - tip[0]).abs() < 1e-15 && (g.joint_xy_m[4][1] - tip[1]).abs() < 1e-15);
    }

    #[test]
    fn a_batch_refuses_soft_and_rigid_plants_together() {
        let rigid = Model::preset("litoria-caerulea").unwrap();
        let err = EnvBatch::new(capture_cfg(), vec![soft(), rigid], vec![], 1, None).err().unwrap();
        assert!(err.to_string().contains("soft ones alike"), "{err}");
    }

    #[test]
    fn soft_held_raw_inputs_reproduce_simulate_bit_for_bit() {
        let (st, bf, traj) = held_raw_inputs_run(&soft());
        let last = traj.len() - 1;
        assert_eq!(traj.row(&traj.q, last), &st.y[..4]);
        assert_eq!(traj.row(&traj.soft_length_m, last), &st.y[10..13]);
        assert!(bf.info[12] == 0.0 && bf.trunc[0]);
        let total: f64 = st.y[10..13].iter().sum();
        assert!((total - 0.014).abs() > 1e-4, "the tongue changed length: {total}");
    }

    #[test]
    fn a_soft_segment_beyond_its_length_bound_diverges_and_is_restored() {
        let mut b = EnvBatch::new(track_cfg(), vec![soft()], vec![reference(20)], 1, None).unwrap();
        let mut bf = bufs(&b);
        b.reset(0, spec(), &mut bf.obs).unwrap();
        let mut st = b.get_state(0).unwrap();
        st.y[12] = 0.0074;
        st.y[15] = 80.0; // m/s: through the stop and past twice max_length_m within the step
        b.set_state(0, st.clone(), &mut bf.obs).unwrap();
        step(&mut b, &mut bf, &[0.0, -1.0, -1.0]);
        assert!(bf.term[0] && bf.info[12] == 1.0);
        assert_eq!(b.get_state(0).unwrap().y, st.y);
        let layout = b.obs_layout();
        for (j, e) in layout.iter().enumerate() {
            assert!(bf.obs[j] >= e.2 as f32 && bf.obs[j] <= e.3 as f32, "{} = {}", e.0, bf.obs[j]);
        }
        // A snapshot beyond the bound, or with a non-positive length, is refused.
        for (v, what) in [(0.0151, "exceeds"), (0.0, "not positive")] {
            let mut bad = st.clone();
            bad.y[12] = v;
            let e = b.set_state(0, bad, &mut bf.obs).unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
        }
    }

    /// A soft plant's state with everything moving (tongue out of the mouth, stretched).
    fn moving_soft_state(model: &Model) -> Vec<f64> {
        let mut y = model.initial_state();
        y[..4].copy_from_slice(&[-0.6, 0.4 - std::f64::consts::PI, 0.2, -0.1]);
        y[4..8].copy_from_slice(&[-20.0, 60.0, 15.0, -30.0]);
        y[10..13].copy_from_slice(&[0.0045, 0.0062, 0.0058]);
        y[13..16].copy_from_slice(&[0.3, -0.2, 0.5]);
        y
    }

    #[test]
    fn the_loaded_soft_tip_carries_the_prey_as_a_point_mass() {
        // Kinetic energy with the prey on the pad = the free plant's + ½ m_p |v_tip|², the
        // tip velocity from central differences of the tip along the motion.
        let model = soft();
        let b = EnvBatch::new(capture_cfg(), vec![model.clone()], vec![], 1, None).unwrap();
        let mp = 2e-4;
        let mut sp = spec();
        sp.prey_mass_kg = mp;
        let loaded = b.loaded_model(&model, &sp).unwrap().unwrap();
        let y = moving_soft_state(&model);
        let (q, u) = ([&y[..4], &y[10..13]].concat(), [&y[4..8], &y[13..16]].concat());
        let ke = |md: &Model| {
            let mut s = md.scratch();
            md.coordinate_kinematics(&q, &u, &mut s);
            md.kinetic_energy_j(&s)
        };
        let h = 1e-7;
        let shifted = |sign: f64| {
            let mut z = y.clone();
            for i in 0..4 {
                z[i] += sign * h * y[4 + i];
            }
            for j in 0..3 {
                z[10 + j] += sign * h * y[13 + j];
            }
            tip_of(&model, &z)
        };
        let (p, m) = (shifted(1.0), shifted(-1.0));
        let v2 = ((p[0] - m[0]) / (2.0 * h)).powi(2) + ((p[1] - m[1]) / (2.0 * h)).powi(2);
        let want = ke(&model) + 0.5 * mp * v2;
        assert!((ke(&loaded) - want).abs() < 1e-8 * want, "{} vs {want}", ke(&loaded));
    }

    #[test]
    fn soft_tip_motion_and_capture_conserve_what_they_must() {
        let model = soft();
        let mut b = EnvBatch::new(capture_cfg(), vec![model.clone()], vec![], 1, None).unwrap();
        let mut bf = bufs(&b);
        let mp = 2e-4;
        let mut sp = spec();
        sp.prey_xy_m = [0.02, -0.005];
        sp.prey_mass_kg = mp;
        b.reset(0, sp.clone(), &mut bf.obs).unwrap();
        let y = moving_soft_state(&model);
        let mut st = b.get_state(0).unwrap();
        st.y = y.clone();
        b.set_state(0, st, &mut bf.obs).unwrap();
        // Tip velocity and acceleration against central differences along the derivative.
        let slot = &mut b.slots[0];
        let mut dy = vec![0.0; y.len()];
        let mut s = model.scratch();
        model.derivative(0.0, &y, &slot.held, &mut s, &mut dy);
        let (tip, v_tip, a_tip) = tip_motion(&model, &y, &dy, &mut slot.obs_scratch.kin);
        let want = tip_of(&model, &y);
        assert!((tip.x - want[0]).abs() < 1e-15 && (tip.y - want[1]).abs() < 1e-15);
        let h = 1e-7;
        let along = |sign: f64| -> Vec<f64> { y.iter().zip(&dy).map(|(a, d)| a + sign * h * d).collect() };
        let (p1, m1) = (tip_of(&model, &along(1.0)), tip_of(&model, &along(-1.0)));
        let v_fd = nalgebra::Vector2::new((p1[0] - m1[0]) / (2.0 * h), (p1[1] - m1[1]) / (2.0 * h));
        assert!((v_tip - v_fd).norm() < 1e-6 * v_tip.norm(), "{v_tip:?} vs {v_fd:?}");
        // The acceleration: the velocity (which depends only on the state) along the derivative.
        let mut kin = model.scratch().kin;
        let v1 = tip_motion(&model, &along(1.0), &dy, &mut kin).1;
        let v0 = tip_motion(&model, &along(-1.0), &dy, &mut kin).1;
        let a_fd = (v1 - v0) / (2.0 * h);
        assert!((a_tip - a_fd).norm() < 1e-5 * a_tip.norm(), "{a_tip:?} vs {a_fd:?}");
        // Capture needs the free plant's kinematics of the state in the slot's scratch.
        tip_motion(&model, &slot.y, &dy, &mut slot.obs_scratch.kin);
        // Capture: angular momentum about the jaw joint (chain + prey) is conserved.
        let loaded = slot.model_loaded.clone().unwrap();
        let vp = nalgebra::Vector2::new(-0.3, 0.2);
        let h_of = |md: &Model, y: &[f64]| {
            let mut s = md.scratch();
            let q = [&y[..4], &y[10..13]].concat();
            let u = [&y[4..8], &y[13..16]].concat();
            md.coordinate_kinematics(&q, &u, &mut s);
            md.angular_momentum_about_jaw_joint(&s)
        };
        let before = h_of(&model, &slot.y) + mp * crate::chain::cross(tip, vp);
        assert!(capture_soft(slot, &loaded, mp, tip, vp));
        let after = h_of(&loaded, &slot.y);
        assert!((after - before).abs() < 1e-10 * before.abs(), "{before} -> {after}");
    }

    #[test]
    fn a_soft_capture_episode_runs_finite_and_within_its_bounds() {
        let mut b = EnvBatch::new(capture_cfg(), vec![soft()], vec![], 2, None).unwrap();
        let mut bf = bufs(&b);
        let d = b.obs_len();
        let layout = b.obs_layout();
        for i in 0..2 {
            let mut sp = spec();
            sp.prey_xy_m = [0.024, -0.004 * i as f64];
            sp.prey_mass_kg = 1e-4;
            sp.segment_mass = vec![1.0, 1.1, 0.9, 1.05];
            sp.q_offset_rad = vec![-0.02, 0.01, 0.0, 0.02];
            b.reset(i, sp, &mut bf.obs[i * d..(i + 1) * d]).unwrap();
        }
        for k in 0..200 {
            let phase = if k < 60 { [-1.0f32, 0.6, -1.0] } else { [1.0, -1.0, -0.8] };
            let acts: Vec<f32> = (0..2).flat_map(|_| phase).collect();
            step(&mut b, &mut bf, &acts);
            for (j, v) in bf.obs.iter().enumerate() {
                let e = &layout[j % d];
                assert!(v.is_finite() && *v >= e.2 as f32 && *v <= e.3 as f32, "{} = {v}", e.0);
            }
            if bf.term.iter().chain(&bf.trunc).all(|&t| t) {
                break;
            }
        }
    }
}
