//! The parameter file: serde types, presets and validation.
//!
//! Units are SI and named in every field (`length_m`, `mass_kg`, `torque_n_m`). Bodies are named:
//! `"ground"` is the head frame (the fixed upper jaw), every other name is a segment's `name`.
//! A point fixed in a body is given in that body's frame: `x` along the segment axis from its
//! proximal joint, `y` perpendicular to it, counter-clockwise (dorsal when the segment points
//! anterior). Angles are counter-clockwise positive, in radians.
//!
//! Validation collects the first fault and names its dotted field path and the bound it broke
//! (`segment[1].mass_kg = -1: must be > 0`).

use serde::{Deserialize, Serialize};

use crate::error::ParameterError;

/// The whole plant: chain, muscles, limits, initial state and the default open-loop strike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Whole-animal body mass the set describes (informational; used by isometric scaling).
    #[serde(default)]
    pub body_mass_kg: Option<f64>,
    #[serde(default)]
    pub gravity: GravityParams,
    #[serde(rename = "segment")]
    pub segments: Vec<SegmentParams>,
    #[serde(rename = "muscle", default)]
    pub muscles: Vec<MuscleParams>,
    #[serde(rename = "limit", default)]
    pub limits: Vec<LimitParams>,
    /// The buccal cavity: bone outlines the tongue's capsules cannot enter (none: no mouth, the
    /// 2001 model). See [`BoneParams`].
    #[serde(rename = "bone", default, skip_serializing_if = "Vec::is_empty")]
    pub bones: Vec<BoneParams>,
    /// The contact law between tongue capsules and bone; required when there are bones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactParams>,
    /// The hyobranchium: a schedule that moves a muscle's origin (the hyoglossus) in the head
    /// frame. None: the origin is fixed, as in the 2001 model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hyoid: Option<HyoidParams>,
    pub initial: InitialParams,
    #[serde(default)]
    pub strike: StrikeParams,
    /// Free-form provenance notes (sources, tags); not used by the model.
    #[serde(default)]
    pub notes: Vec<String>,
}

/// Gravity is a flag, off by default: the paper never mentions it (DESIGN §2.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityParams {
    #[serde(default)]
    pub enabled: bool,
    /// Gravity vector in the head frame (default: `[0, -9.81]`, head level).
    #[serde(default = "default_gravity_vector")]
    pub vector_m_s2: [f64; 2],
}

fn default_gravity_vector() -> [f64; 2] {
    [0.0, -9.81]
}

impl Default for GravityParams {
    fn default() -> Self {
        Self { enabled: false, vector_m_s2: default_gravity_vector() }
    }
}

/// One rigid segment. Give the moment of inertia about the centre of mass directly
/// (`inertia_kg_m2`) or the shape it is computed from (`shape`), not both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentParams {
    pub name: String,
    pub length_m: f64,
    pub mass_kg: f64,
    /// Centre of mass along the segment axis, from the proximal joint.
    pub com_along_m: f64,
    /// Centre of mass perpendicular to the axis (counter-clockwise positive).
    #[serde(default)]
    pub com_perp_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<Shape>,
    /// Radius of the segment's contact capsule (default: the cylinder's radius for a cylinder,
    /// none otherwise; a segment without a radius takes part in no contact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capsule_radius_m: Option<f64>,
    /// A length coordinate (a prismatic joint in series with the revolute one) and the tissue
    /// that resists it. None: the segment is rigid, as in the 2001 model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial: Option<AxialParams>,
}

/// A soft segment's axial degree of freedom and its tissue (docs/model.md §8). The segment is a
/// muscular hydrostat: mass and volume stay constant as it changes length, so with stretch
/// `λ = ℓ/length_m` it thins to radius `r/√λ`; its centre of mass, muscle attachments and the
/// axial second moment of its mass follow `λ`. `length_m` and the cylinder radius of `shape`
/// describe the segment at the reference length (where the rest of the file's geometry holds).
///
/// The tissue is a Kelvin–Voigt element in engineering strain about `rest_length_m`, with the
/// cross-section at rest `A = π r² · length_m / rest_length_m`:
/// `F = E·A·(ℓ − ℓ_rest)/ℓ_rest + η·A·ℓ̇/ℓ_rest` (tension positive); the length limits are
/// unilateral stops (spring–damper, damping ramped in over `stop_damping_ramp_m`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxialParams {
    /// Young's modulus of the tissue (leopard frog tongue ≈ 4.2 kPa: Noel et al. 2017, Noel & Hu
    /// 2018, via notes/anatomy.md).
    pub youngs_modulus_pa: f64,
    /// Viscosity of the Kelvin–Voigt dashpot (stress per strain rate).
    #[serde(default)]
    pub viscosity_pa_s: f64,
    /// Length at which the tissue carries no force (default: `length_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_length_m: Option<f64>,
    /// Hard limits of the segment length (unilateral stops), 0 < min < max.
    pub min_length_m: f64,
    pub max_length_m: f64,
    #[serde(default = "default_stop_stiffness")]
    pub stop_stiffness_n_per_m: f64,
    #[serde(default = "default_stop_damping")]
    pub stop_damping_n_s_per_m: f64,
    #[serde(default = "default_stop_ramp")]
    pub stop_damping_ramp_m: f64,
}

fn default_stop_stiffness() -> f64 {
    200.0
}
fn default_stop_damping() -> f64 {
    0.05
}
fn default_stop_ramp() -> f64 {
    1e-5
}

impl AxialParams {
    pub fn rest_length(&self, seg: &SegmentParams) -> f64 {
        self.rest_length_m.unwrap_or(seg.length_m)
    }
}

/// Shapes whose moment of inertia about the centre of mass is computed from mass and length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// A wedge (triangle) along its length: m·L²/18 (the paper's jaw).
    Wedge,
    /// A solid cylinder of radius r along its length: m·(3r² + L²)/12 (the paper's tongue).
    Cylinder { radius_m: f64 },
    /// A thin uniform rod: m·L²/12.
    Rod,
}

impl Shape {
    pub fn inertia_about_com_kg_m2(&self, mass_kg: f64, length_m: f64) -> f64 {
        match *self {
            Shape::Wedge => mass_kg * length_m * length_m / 18.0,
            Shape::Cylinder { radius_m } => mass_kg * (3.0 * radius_m * radius_m + length_m * length_m) / 12.0,
            Shape::Rod => mass_kg * length_m * length_m / 12.0,
        }
    }
}

impl SegmentParams {
    /// Radius of the segment's contact capsule: `capsule_radius_m`, else a cylinder's radius.
    pub fn capsule_radius(&self) -> Option<f64> {
        match (self.capsule_radius_m, self.shape) {
            (Some(r), _) => Some(r),
            (None, Some(Shape::Cylinder { radius_m })) => Some(radius_m),
            _ => None,
        }
    }

    /// The moment of inertia about the centre of mass, from `inertia_kg_m2` or `shape`.
    pub fn inertia_about_com_kg_m2(&self) -> f64 {
        match (self.inertia_kg_m2, self.shape) {
            (Some(i), _) => i,
            (None, Some(s)) => s.inertia_about_com_kg_m2(self.mass_kg, self.length_m),
            (None, None) => f64::NAN,
        }
    }
}

/// A point fixed in a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Attachment {
    /// `"ground"` or a segment name.
    pub body: String,
    pub point_m: [f64; 2],
}

/// Which side of the chord a conditional via point must lie on to be part of the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Counter-clockwise of the chord from the previous path point to the next one.
    Left,
    Right,
}

/// A via point. With `wrap` set it is conditional: it joins the path only while it lies on the
/// given side of the straight chord, which is how a muscle wraps over a bony edge (HG over the
/// symphysis once the tongue is everted). Path length stays continuous across the switch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViaPoint {
    pub body: String,
    pub point_m: [f64; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap: Option<Side>,
}

/// An insertion head carrying `share` of the muscle force (shares sum to 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Insertion {
    pub body: String,
    pub point_m: [f64; 2],
    pub share: f64,
}

/// Active force–length curve ISOM(x), x = L_M / L_opt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceLength {
    /// `Ap·x² + Bp·x + Cp` on `[Pt1, Pt2]`, 0 outside, floored at 0 [paper: names; proposed: form].
    Parabola { ap: f64, bp: f64, cp: f64, pt1: f64, pt2: f64 },
    /// `exp(-(x - 1)² / gamma)` (Thelen 2003, gamma = 0.45).
    Gaussian { gamma: f64 },
}

/// Force–velocity curve ISOT(v), v = V_M / (Vmax·L_opt), shortening positive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceVelocity {
    /// Hill's hyperbola `(1 - v)/(1 + v/A)` for shortening (≥ 0) and the FitzHugh-type
    /// lengthening branch `B - (B - 1)(1 + v)/(1 - C·v/A)` [paper: names A, B, C; proposed: form].
    HillFitzhugh { a: f64, b: f64, c: f64 },
    /// ISOT ≡ 1 (no force–velocity effect; an ablation).
    Isometric,
}

/// Parallel elastic element F_PE / F0 as a function of x = L_M / L_opt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Passive {
    /// `exp(Ppo·(x - Lpo)) - 1` for x > Lpo, else 0 [paper: names; proposed: form].
    Exponential { ppo: f64, lpo: f64 },
    /// Thelen 2003: `(exp(k_pe·(x - 1)/strain0) - 1)/(exp(k_pe) - 1)` for x > 1, else 0.
    Thelen2003 { k_pe: f64, strain_at_one_norm_force: f64 },
    /// No passive force.
    None,
}

/// Damping element F_D = β·(a or 1)·F0·v_len, v_len = lengthening velocity / (Vmax·L_opt).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damping {
    pub beta: f64,
    /// Scale by activation (default true): an unscaled damper on a slack HG stops the flip.
    #[serde(default = "yes")]
    pub scaled_by_activation: bool,
}

fn yes() -> bool {
    true
}

/// Excitation → activation dynamics. The input is floored at `a_min` before the ODE, so the
/// activation never falls below `a_min` and the right-hand side stays smooth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Activation {
    /// `dA/dt = (C - A)(k1·C + k2)` [paper: k1, k2, Amin; proposed: form (Pandy's)].
    TwoRate { k1_per_s: f64, k2_per_s: f64, a_min: f64 },
    /// `dA/dt = (C - A)/tau`, tau = tau_act if C > A else tau_deact (Winters).
    Winters { tau_act_s: f64, tau_deact_s: f64, a_min: f64 },
}

impl Activation {
    pub fn a_min(&self) -> f64 {
        match *self {
            Activation::TwoRate { a_min, .. } | Activation::Winters { a_min, .. } => a_min,
        }
    }
}

/// A Hill-type muscle on a straight-line path (rigid, very short tendon [paper]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleParams {
    pub name: String,
    /// Physiological cross-sectional area.
    pub pcsa_m2: f64,
    /// Maximum isometric stress σ; F0 = pcsa_m2 · specific_tension_pa.
    pub specific_tension_pa: f64,
    pub optimal_length_m: f64,
    /// Vmax in optimal lengths per second.
    pub max_velocity_lopt_per_s: f64,
    #[serde(default)]
    pub pennation_rad: f64,
    pub origin: Attachment,
    #[serde(default)]
    pub via: Vec<ViaPoint>,
    pub insertion: Vec<Insertion>,
    pub force_length: ForceLength,
    pub force_velocity: ForceVelocity,
    pub passive: Passive,
    pub damping: Damping,
    pub activation: Activation,
}

impl MuscleParams {
    pub fn max_isometric_force_n(&self) -> f64 {
        self.pcsa_m2 * self.specific_tension_pa
    }
}

/// A stiff unilateral spring–damper on a joint angle [proposed: not in the paper].
/// The restoring torque is `max(0, k·δ + c·min(1, δ/δ_ramp)·δ̇)` with δ the penetration: it
/// never pulls and is continuous at contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitParams {
    /// The segment whose joint (with its parent) is limited.
    pub joint: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper_rad: Option<f64>,
    pub stiffness_n_m_per_rad: f64,
    pub damping_n_m_s_per_rad: f64,
    /// Penetration over which the damping ramps in (default 1e-3 rad), keeping the torque
    /// continuous at contact.
    #[serde(default = "default_ramp")]
    pub damping_ramp_rad: f64,
}

fn default_ramp() -> f64 {
    1e-3
}

/// A bone of the buccal cavity: a closed, simple polygon fixed in `body` (`"ground"` for the
/// palate and skull, the jaw segment for the lower jaw and buccal floor), in that body's frame.
/// Vertices may be listed in either orientation; the region inside is bone. Tongue capsules are
/// pushed out of it by the [`ContactParams`] law; a capsule is never tested against the bone its
/// own segment is hinged to (the tongue's attachment at the symphysis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoneParams {
    pub name: String,
    pub body: String,
    pub outline_m: Vec<[f64; 2]>,
}

/// Smooth dissipative contact between a tongue capsule and bone [proposed]: Hunt & Crossley
/// (1975), normal force `F_n = k·δⁿ·(1 + 3/2·c·δ̇)` (never pulling) for penetration δ, with
/// `k = force_at_reference_depth_n / reference_depth_mⁿ`, and regularized Coulomb friction
/// `F_t = −μ·F_n·v_t/√(v_t² + v_s²)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// The normal force at penetration `reference_depth_m` (sets k with the exponent).
    pub force_at_reference_depth_n: f64,
    pub reference_depth_m: f64,
    /// n in k·δⁿ: 1 (linear) to 3; 1.5 is Hertz's sphere-on-plane.
    pub exponent: f64,
    /// Hunt–Crossley c (s/m): the restitution loss per unit impact speed.
    pub damping_s_per_m: f64,
    /// Coulomb μ on wet mucosa.
    pub friction_coefficient: f64,
    /// v_s: slip speed over which friction ramps up to μ·F_n (keeps it smooth at v_t = 0).
    pub friction_velocity_m_s: f64,
}

/// One keyframe of the hyoid schedule: the muscle origin's offset from its rest point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HyoidKeyframe {
    pub time_s: f64,
    /// Offset in the head frame (+x anterior = protraction, −x = retraction).
    pub offset_m: [f64; 2],
}

/// The hyobranchium moving a muscle's origin on a schedule (protraction, then retraction by
/// the sternohyoideus; Gans & Gorniak 1982). The offset is held at the first keyframe before it
/// and at the last after it, and eased between keyframes by the smoothstep 3s² − 2s³ (continuous
/// velocity, zero at every keyframe).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HyoidParams {
    /// The muscle whose origin rides on the hyoid (its origin must be a `"ground"` point).
    pub muscle: String,
    pub keyframes: Vec<HyoidKeyframe>,
}

/// Initial state. Speeds default to 0, activations to each muscle's `a_min`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialParams {
    /// Relative joint angles (q_1 = jaw from +x, q_i = segment i relative to segment i−1).
    pub q_rad: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_rad_s: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation: Option<Vec<f64>>,
}

/// The paper's jaw actuation: one opening and one closing torque pulse [paper], magnitudes
/// positive. Opening acts clockwise (gape grows), closing counter-clockwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JawPulsePair {
    pub opening_torque_n_m: f64,
    pub opening_onset_s: f64,
    /// Default: the opening pulse lasts until the closing onset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening_duration_s: Option<f64>,
    pub closing_torque_n_m: f64,
    pub closing_onset_s: f64,
    /// Default: the closing pulse lasts until the mouth is shut (gape ≤ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closing_duration_s: Option<f64>,
}

/// A rectangular torque pulse on the jaw, signed counter-clockwise (negative opens the mouth).
/// It ends after `duration_s`, or (with `until_closed`) once the mouth is shut, whichever is first;
/// with neither it lasts to the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseParams {
    pub onset_s: f64,
    pub torque_n_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    #[serde(default)]
    pub until_closed: bool,
}

impl JawPulsePair {
    /// The pair as a general pulse list.
    pub fn to_pulses(&self) -> Vec<PulseParams> {
        vec![
            PulseParams {
                onset_s: self.opening_onset_s,
                torque_n_m: -self.opening_torque_n_m,
                duration_s: Some(self.opening_duration_s.unwrap_or(self.closing_onset_s - self.opening_onset_s)),
                until_closed: false,
            },
            PulseParams {
                onset_s: self.closing_onset_s,
                torque_n_m: self.closing_torque_n_m,
                duration_s: self.closing_duration_s,
                until_closed: self.closing_duration_s.is_none(),
            },
        ]
    }
}

/// A rectangular excitation burst.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Burst {
    pub onset_s: f64,
    pub offset_s: f64,
    pub level: f64,
}

/// A muscle's default neural input C(t) = scale · Σ bursts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcitationParams {
    pub muscle: String,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub bursts: Vec<Burst>,
}

fn one() -> f64 {
    1.0
}

/// The preset's default open-loop strike: what `simulate(duration)` runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StrikeParams {
    /// Time of the first output sample; time 0 is the start of mouth opening.
    #[serde(default)]
    pub start_time_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaw: Option<JawPulsePair>,
    #[serde(rename = "pulse", default, skip_serializing_if = "Vec::is_empty")]
    pub pulses: Vec<PulseParams>,
    #[serde(rename = "excitation", default)]
    pub excitations: Vec<ExcitationParams>,
}

impl StrikeParams {
    /// The paper pair (if any) followed by the general pulses.
    pub fn all_pulses(&self) -> Vec<PulseParams> {
        let mut out = self.jaw.as_ref().map(JawPulsePair::to_pulses).unwrap_or_default();
        out.extend(self.pulses.iter().cloned());
        out
    }
}

/// Names of the shipped presets.
///
/// `litoria-caerulea` (the default, with a mouth and a moving hyoid) and its isometric scalings
/// `L-1`..`L-3`; `mallett-2001` (the 2001 model: no mouth, fixed hyoid — bit for bit the plant
/// that was the default before the mouth) and its scalings `mallett-2001-L-1`..`-L-3`.
pub const PRESET_NAMES: [&str; 8] = [
    "litoria-caerulea",
    "L-1",
    "L-2",
    "L-3",
    "mallett-2001",
    "mallett-2001-L-1",
    "mallett-2001-L-2",
    "mallett-2001-L-3",
];

/// The presets with soft tongue segments (docs/model.md §8), loaded by [`PlantParams::preset`]
/// like the others. Kept apart from [`PRESET_NAMES`] (the rigid plants) so that code and tests
/// written for the rigid state layout keep iterating that list.
pub const SOFT_PRESET_NAMES: [&str; 3] = ["litoria-caerulea-soft", "rana-pipiens", "bufo-marinus"];

/// Every shipped preset: the rigid ones, then the soft ones.
pub fn all_preset_names() -> Vec<&'static str> {
    PRESET_NAMES.iter().chain(SOFT_PRESET_NAMES.iter()).copied().collect()
}

const PRESET_LITORIA_SOFT: &str = include_str!("../presets/litoria-caerulea-soft.toml");
const PRESET_RANA: &str = include_str!("../presets/rana-pipiens.toml");
const PRESET_BUFO: &str = include_str!("../presets/bufo-marinus.toml");

const PRESET_DEFAULT: &str = include_str!("../presets/litoria-caerulea.toml");
const PRESET_L1: &str = include_str!("../presets/L-1.toml");
const PRESET_L2: &str = include_str!("../presets/L-2.toml");
const PRESET_L3: &str = include_str!("../presets/L-3.toml");
const PRESET_MALLETT: &str = include_str!("../presets/mallett-2001.toml");
const PRESET_MALLETT_L1: &str = include_str!("../presets/mallett-2001-L-1.toml");
const PRESET_MALLETT_L2: &str = include_str!("../presets/mallett-2001-L-2.toml");
const PRESET_MALLETT_L3: &str = include_str!("../presets/mallett-2001-L-3.toml");

impl PlantParams {
    /// A shipped preset by name (see [`PRESET_NAMES`]).
    pub fn preset(name: &str) -> Result<Self, ParameterError> {
        let text = match name {
            "litoria-caerulea" => PRESET_DEFAULT,
            "L-1" => PRESET_L1,
            "L-2" => PRESET_L2,
            "L-3" => PRESET_L3,
            "mallett-2001" => PRESET_MALLETT,
            "mallett-2001-L-1" => PRESET_MALLETT_L1,
            "mallett-2001-L-2" => PRESET_MALLETT_L2,
            "mallett-2001-L-3" => PRESET_MALLETT_L3,
            "litoria-caerulea-soft" => PRESET_LITORIA_SOFT,
            "rana-pipiens" => PRESET_RANA,
            "bufo-marinus" => PRESET_BUFO,
            _ => {
                return Err(ParameterError::UnknownPreset {
                    name: name.to_string(),
                    available: all_preset_names().join(", "),
                })
            }
        };
        Self::from_toml_str(text)
    }

    /// Parse and validate TOML text. Schema errors name the field path.
    pub fn from_toml_str(text: &str) -> Result<Self, ParameterError> {
        let de = toml::Deserializer::parse(text).map_err(|e| ParameterError::Syntax {
            field: String::from("<toml>"),
            message: e.to_string().trim().to_string(),
        })?;
        let params: Self = serde_path_to_error::deserialize(de).map_err(|e| ParameterError::Syntax {
            field: e.path().to_string(),
            message: e.inner().to_string().trim().to_string(),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// Parse and validate JSON text (the dict round trip from Python goes through JSON).
    /// Parse JSON (the `Plant.from_dict` path). Messages name the field path only: the text is
    /// generated, so serde_json's "at line 1 column 273" would point at nothing the user wrote.
    pub fn from_json_str(text: &str) -> Result<Self, ParameterError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let params: Self = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let message = e.inner().to_string();
            let message = match message.rfind(" at line ") {
                Some(k) if message[k..].contains(" column ") => message[..k].to_string(),
                _ => message,
            };
            ParameterError::Syntax { field: e.path().to_string(), message }
        })?;
        params.validate()?;
        Ok(params)
    }

    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("plant parameters always serialize to TOML")
    }

    pub fn to_json_string(&self) -> String {
        serde_json::to_string(self).expect("plant parameters always serialize to JSON")
    }

    /// Index of a body by name: 0 for `"ground"`, i + 1 for segment i.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        if name == "ground" {
            return Some(0);
        }
        self.segments.iter().position(|s| s.name == name).map(|i| i + 1)
    }

    pub fn muscle_index(&self, name: &str) -> Option<usize> {
        self.muscles.iter().position(|m| m.name == name)
    }

    /// Effective gravity: the configured vector when enabled, else zero.
    pub fn gravity_m_s2(&self) -> [f64; 2] {
        if self.gravity.enabled {
            self.gravity.vector_m_s2
        } else {
            [0.0, 0.0]
        }
    }

    /// Isometric scaling to another body mass: lengths ∝ r, masses ∝ r³, inertias ∝ r⁵,
    /// forces ∝ r² (PCSA), torques ∝ r³ (force × moment arm), with r = (m_new/m_old)^(1/3).
    /// Times, angles and normalized curve shapes are unchanged.
    pub fn scaled_to_body_mass(&self, body_mass_kg: f64, name: &str) -> Result<Self, ParameterError> {
        self.scaled(body_mass_kg, name, false)
    }

    /// [`PlantParams::scaled_to_body_mass`] with dynamic similarity: geometrically similar
    /// animals with the same muscle stress move on a time scale ∝ length (Hill 1950: torque ∝ r³
    /// over inertia ∝ r⁵ gives angular accelerations ∝ r⁻²), so the strike's timing — pulse and
    /// burst onsets and durations, hyoid keyframes, the start time — scales by r too, and joint
    /// damping by r⁴ (torque × time). Activation time constants stay (muscle physiology). The
    /// mouth plants' individuals L-1..L-3 are scaled this way, so one capture cycle fits every size.
    pub fn scaled_dynamically_to_body_mass(&self, body_mass_kg: f64, name: &str) -> Result<Self, ParameterError> {
        self.scaled(body_mass_kg, name, true)
    }

    fn scaled(&self, body_mass_kg: f64, name: &str, dynamic: bool) -> Result<Self, ParameterError> {
        let base = self.body_mass_kg.ok_or_else(|| {
            ParameterError::invalid("body_mass_kg", "needed to scale the parameter set to another body mass")
        })?;
        if !(body_mass_kg.is_finite() && body_mass_kg > 0.0) {
            return Err(ParameterError::out_of_range("body_mass_kg", body_mass_kg, "> 0"));
        }
        let r = (body_mass_kg / base).cbrt();
        let (r2, r3, r5) = (r * r, r * r * r, r.powi(5));
        let mut p = self.clone();
        p.name = name.to_string();
        p.body_mass_kg = Some(body_mass_kg);
        for s in &mut p.segments {
            s.length_m *= r;
            s.mass_kg *= r3;
            s.com_along_m *= r;
            s.com_perp_m *= r;
            if let Some(i) = s.inertia_kg_m2.as_mut() {
                *i *= r5;
            }
            if let Some(Shape::Cylinder { radius_m }) = s.shape.as_mut() {
                *radius_m *= r;
            }
            // Soft tissue: the same modulus (stress), lengths ∝ r, stop springs ∝ r (force ∝ r²
            // over length ∝ r); dampers keep force ∝ r² at the scaled speeds (∝ r, or ∝ 1 when
            // time scales by r too).
            if let Some(ax) = s.axial.as_mut() {
                let t = if dynamic { r } else { 1.0 };
                ax.rest_length_m = ax.rest_length_m.map(|l| l * r);
                ax.min_length_m *= r;
                ax.max_length_m *= r;
                ax.viscosity_pa_s *= t;
                ax.stop_stiffness_n_per_m *= r;
                ax.stop_damping_n_s_per_m *= r * t;
                ax.stop_damping_ramp_m *= r;
            }
        }
        for m in &mut p.muscles {
            m.pcsa_m2 *= r2;
            m.optimal_length_m *= r;
            m.origin.point_m = m.origin.point_m.map(|v| v * r);
            for v in &mut m.via {
                v.point_m = v.point_m.map(|x| x * r);
            }
            for i in &mut m.insertion {
                i.point_m = i.point_m.map(|x| x * r);
            }
        }
        for s in &mut p.segments {
            if let Some(r_c) = s.capsule_radius_m.as_mut() {
                *r_c *= r;
            }
        }
        for b in &mut p.bones {
            for v in &mut b.outline_m {
                *v = v.map(|x| x * r);
            }
        }
        // Contact: forces scale like areas, depths like lengths (the same law at every size).
        if let Some(c) = p.contact.as_mut() {
            c.force_at_reference_depth_n *= r2;
            c.reference_depth_m *= r;
        }
        if let Some(h) = p.hyoid.as_mut() {
            for kf in &mut h.keyframes {
                kf.offset_m = kf.offset_m.map(|x| x * r);
            }
        }
        // Limit stiffness is a torque per radian: it scales like the torques.
        for l in &mut p.limits {
            l.stiffness_n_m_per_rad *= r3;
            l.damping_n_m_s_per_rad *= r5; // torque·time per rad ∝ inertia / time
        }
        if let Some(j) = p.strike.jaw.as_mut() {
            j.opening_torque_n_m *= r3;
            j.closing_torque_n_m *= r3;
        }
        for pulse in &mut p.strike.pulses {
            pulse.torque_n_m *= r3;
        }
        if dynamic {
            let t = r;
            for l in &mut p.limits {
                l.damping_n_m_s_per_rad *= t / r; // r⁵ above → r⁴ = torque·time per rad
            }
            p.strike.start_time_s *= t;
            if let Some(j) = p.strike.jaw.as_mut() {
                j.opening_onset_s *= t;
                j.closing_onset_s *= t;
                j.opening_duration_s = j.opening_duration_s.map(|d| d * t);
                j.closing_duration_s = j.closing_duration_s.map(|d| d * t);
            }
            for pulse in &mut p.strike.pulses {
                pulse.onset_s *= t;
                pulse.duration_s = pulse.duration_s.map(|d| d * t);
            }
            for e in &mut p.strike.excitations {
                for b in &mut e.bursts {
                    b.onset_s *= t;
                    b.offset_s *= t;
                }
            }
            if let Some(h) = p.hyoid.as_mut() {
                for kf in &mut h.keyframes {
                    kf.time_s *= t;
                }
            }
        }
        p.validate()?;
        Ok(p)
    }

    /// Check every number and reference. The first fault found is returned.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let n = self.segments.len();
        if n == 0 {
            return Err(ParameterError::invalid("segment", "at least one segment is required"));
        }
        if self.name.trim().is_empty() {
            return Err(ParameterError::invalid("name", "must not be empty"));
        }
        if let Some(m) = self.body_mass_kg {
            positive("body_mass_kg", m)?;
        }
        for (k, g) in self.gravity.vector_m_s2.iter().enumerate() {
            finite(&format!("gravity.vector_m_s2[{k}]"), *g)?;
        }
        let mut names: Vec<&str> = Vec::new();
        for (i, s) in self.segments.iter().enumerate() {
            let f = |x: &str| format!("segment[{i}].{x}");
            if s.name.is_empty() || s.name == "ground" {
                return Err(ParameterError::invalid(f("name"), "must be non-empty and not \"ground\""));
            }
            if names.contains(&s.name.as_str()) {
                return Err(ParameterError::invalid(f("name"), format!("duplicate segment name {:?}", s.name)));
            }
            names.push(&s.name);
            positive(&f("length_m"), s.length_m)?;
            positive(&f("mass_kg"), s.mass_kg)?;
            finite(&f("com_along_m"), s.com_along_m)?;
            finite(&f("com_perp_m"), s.com_perp_m)?;
            match (s.inertia_kg_m2, s.shape) {
                (Some(_), Some(_)) => {
                    return Err(ParameterError::invalid(f("inertia_kg_m2"), "give inertia_kg_m2 or shape, not both"))
                }
                (None, None) => return Err(ParameterError::invalid(f("inertia_kg_m2"), "give inertia_kg_m2 or shape")),
                (Some(inertia), None) => positive(&f("inertia_kg_m2"), inertia)?,
                (None, Some(Shape::Cylinder { radius_m })) => positive(&f("shape.radius_m"), radius_m)?,
                (None, Some(_)) => {}
            }
            if let Some(ax) = &s.axial {
                self.validate_axial(i, s, ax)?;
            }
        }
        let mut muscle_names: Vec<&str> = Vec::new();
        for (i, m) in self.muscles.iter().enumerate() {
            let f = |x: &str| format!("muscle[{i}].{x}");
            if m.name.is_empty() || muscle_names.contains(&m.name.as_str()) {
                return Err(ParameterError::invalid(
                    f("name"),
                    format!("must be non-empty and unique, got {:?}", m.name),
                ));
            }
            muscle_names.push(&m.name);
            positive(&f("pcsa_m2"), m.pcsa_m2)?;
            positive(&f("specific_tension_pa"), m.specific_tension_pa)?;
            positive(&f("optimal_length_m"), m.optimal_length_m)?;
            positive(&f("max_velocity_lopt_per_s"), m.max_velocity_lopt_per_s)?;
            in_range(&f("pennation_rad"), m.pennation_rad, 0.0, std::f64::consts::FRAC_PI_2, "in [0, pi/2)", true)?;
            self.check_body(&f("origin.body"), &m.origin.body)?;
            check_point(&f("origin.point_m"), m.origin.point_m)?;
            for (j, v) in m.via.iter().enumerate() {
                self.check_body(&f(&format!("via[{j}].body")), &v.body)?;
                check_point(&f(&format!("via[{j}].point_m")), v.point_m)?;
            }
            if m.insertion.is_empty() {
                return Err(ParameterError::invalid(f("insertion"), "at least one insertion head is required"));
            }
            let mut share_sum = 0.0;
            for (j, ins) in m.insertion.iter().enumerate() {
                self.check_body(&f(&format!("insertion[{j}].body")), &ins.body)?;
                check_point(&f(&format!("insertion[{j}].point_m")), ins.point_m)?;
                positive(&f(&format!("insertion[{j}].share")), ins.share)?;
                share_sum += ins.share;
            }
            if (share_sum - 1.0).abs() > 1e-9 {
                return Err(ParameterError::out_of_range(f("insertion[].share"), share_sum, "summing to 1"));
            }
            match m.force_length {
                ForceLength::Parabola { ap, bp, cp, pt1, pt2 } => {
                    finite(&f("force_length.ap"), ap)?;
                    finite(&f("force_length.bp"), bp)?;
                    finite(&f("force_length.cp"), cp)?;
                    positive(&f("force_length.pt1"), pt1)?;
                    finite(&f("force_length.pt2"), pt2)?;
                    if pt1 >= pt2 {
                        return Err(ParameterError::out_of_range(
                            f("force_length.pt1"),
                            pt1,
                            format!("< force_length.pt2 = {pt2}"),
                        ));
                    }
                }
                ForceLength::Gaussian { gamma } => positive(&f("force_length.gamma"), gamma)?,
            }
            if let ForceVelocity::HillFitzhugh { a, b, c } = m.force_velocity {
                positive(&f("force_velocity.a"), a)?;
                in_range(&f("force_velocity.b"), b, 1.0, f64::INFINITY, ">= 1", false)?;
                positive(&f("force_velocity.c"), c)?;
            }
            match m.passive {
                Passive::Exponential { ppo, lpo } => {
                    positive(&f("passive.ppo"), ppo)?;
                    positive(&f("passive.lpo"), lpo)?;
                }
                Passive::Thelen2003 { k_pe, strain_at_one_norm_force } => {
                    positive(&f("passive.k_pe"), k_pe)?;
                    positive(&f("passive.strain_at_one_norm_force"), strain_at_one_norm_force)?;
                }
                Passive::None => {}
            }
            in_range(&f("damping.beta"), m.damping.beta, 0.0, f64::INFINITY, ">= 0", false)?;
            match m.activation {
                Activation::TwoRate { k1_per_s, k2_per_s, a_min } => {
                    in_range(&f("activation.k1_per_s"), k1_per_s, 0.0, f64::INFINITY, ">= 0", false)?;
                    positive(&f("activation.k2_per_s"), k2_per_s)?;
                    in_range(&f("activation.a_min"), a_min, 0.0, 1.0, "in [0, 1)", true)?;
                }
                Activation::Winters { tau_act_s, tau_deact_s, a_min } => {
                    positive(&f("activation.tau_act_s"), tau_act_s)?;
                    positive(&f("activation.tau_deact_s"), tau_deact_s)?;
                    in_range(&f("activation.a_min"), a_min, 0.0, 1.0, "in [0, 1)", true)?;
                }
            }
        }
        for (i, l) in self.limits.iter().enumerate() {
            let f = |x: &str| format!("limit[{i}].{x}");
            if self.body_index(&l.joint).is_none_or(|b| b == 0) {
                return Err(ParameterError::invalid(
                    f("joint"),
                    format!("no segment named {:?} (segments: {})", l.joint, self.segment_names()),
                ));
            }
            if l.lower_rad.is_none() && l.upper_rad.is_none() {
                return Err(ParameterError::invalid(f("lower_rad"), "give lower_rad, upper_rad or both"));
            }
            if let Some(lo) = l.lower_rad {
                finite(&f("lower_rad"), lo)?;
            }
            if let Some(hi) = l.upper_rad {
                finite(&f("upper_rad"), hi)?;
                if let Some(lo) = l.lower_rad {
                    if lo >= hi {
                        return Err(ParameterError::out_of_range(f("lower_rad"), lo, format!("< upper_rad = {hi}")));
                    }
                }
            }
            positive(&f("stiffness_n_m_per_rad"), l.stiffness_n_m_per_rad)?;
            in_range(&f("damping_n_m_s_per_rad"), l.damping_n_m_s_per_rad, 0.0, f64::INFINITY, ">= 0", false)?;
            positive(&f("damping_ramp_rad"), l.damping_ramp_rad)?;
        }
        for (i, s) in self.segments.iter().enumerate() {
            if let Some(r) = s.capsule_radius_m {
                positive(&format!("segment[{i}].capsule_radius_m"), r)?;
            }
        }
        self.validate_mouth()?;
        self.validate_hyoid()?;
        if self.initial.q_rad.len() != n {
            return Err(ParameterError::invalid(
                "initial.q_rad",
                format!("has {} entries, the chain has {n} segments", self.initial.q_rad.len()),
            ));
        }
        for (k, q) in self.initial.q_rad.iter().enumerate() {
            finite(&format!("initial.q_rad[{k}]"), *q)?;
        }
        if let Some(u) = &self.initial.u_rad_s {
            if u.len() != n {
                return Err(ParameterError::invalid(
                    "initial.u_rad_s",
                    format!("has {} entries, the chain has {n} segments", u.len()),
                ));
            }
            for (k, v) in u.iter().enumerate() {
                finite(&format!("initial.u_rad_s[{k}]"), *v)?;
            }
        }
        if let Some(a) = &self.initial.activation {
            if a.len() != self.muscles.len() {
                return Err(ParameterError::invalid(
                    "initial.activation",
                    format!("has {} entries, there are {} muscles", a.len(), self.muscles.len()),
                ));
            }
            for (k, (v, m)) in a.iter().zip(&self.muscles).enumerate() {
                in_range(
                    &format!("initial.activation[{k}]"),
                    *v,
                    m.activation.a_min(),
                    f64::INFINITY,
                    &format!(">= a_min = {}", m.activation.a_min()),
                    false,
                )?;
            }
        }
        finite("strike.start_time_s", self.strike.start_time_s)?;
        if let Some(j) = &self.strike.jaw {
            in_range("strike.jaw.opening_torque_n_m", j.opening_torque_n_m, 0.0, f64::INFINITY, ">= 0", false)?;
            in_range("strike.jaw.closing_torque_n_m", j.closing_torque_n_m, 0.0, f64::INFINITY, ">= 0", false)?;
            finite("strike.jaw.opening_onset_s", j.opening_onset_s)?;
            finite("strike.jaw.closing_onset_s", j.closing_onset_s)?;
            if j.closing_onset_s < j.opening_onset_s {
                return Err(ParameterError::out_of_range(
                    "strike.jaw.closing_onset_s",
                    j.closing_onset_s,
                    format!(">= opening_onset_s = {}", j.opening_onset_s),
                ));
            }
            if let Some(d) = j.opening_duration_s {
                in_range("strike.jaw.opening_duration_s", d, 0.0, f64::INFINITY, ">= 0", false)?;
            }
            if let Some(d) = j.closing_duration_s {
                in_range("strike.jaw.closing_duration_s", d, 0.0, f64::INFINITY, ">= 0", false)?;
            }
        }
        for (i, p) in self.strike.pulses.iter().enumerate() {
            validate_pulse(&format!("strike.pulse[{i}]"), p)?;
        }
        for (i, e) in self.strike.excitations.iter().enumerate() {
            let f = |x: &str| format!("strike.excitation[{i}].{x}");
            if self.muscle_index(&e.muscle).is_none() {
                return Err(ParameterError::invalid(
                    f("muscle"),
                    format!("no muscle named {:?} (muscles: {})", e.muscle, self.muscle_names()),
                ));
            }
            in_range(&f("scale"), e.scale, 0.0, f64::INFINITY, ">= 0", false)?;
            for (j, b) in e.bursts.iter().enumerate() {
                finite(&f(&format!("bursts[{j}].onset_s")), b.onset_s)?;
                finite(&f(&format!("bursts[{j}].offset_s")), b.offset_s)?;
                if b.offset_s < b.onset_s {
                    return Err(ParameterError::out_of_range(
                        f(&format!("bursts[{j}].offset_s")),
                        b.offset_s,
                        format!(">= onset_s = {}", b.onset_s),
                    ));
                }
                in_range(&f(&format!("bursts[{j}].level")), b.level, 0.0, f64::INFINITY, ">= 0", false)?;
            }
        }
        Ok(())
    }

    fn validate_mouth(&self) -> Result<(), ParameterError> {
        let mut names: Vec<&str> = Vec::new();
        for (i, b) in self.bones.iter().enumerate() {
            let f = |x: &str| format!("bone[{i}].{x}");
            if b.name.is_empty() || names.contains(&b.name.as_str()) {
                return Err(ParameterError::invalid(
                    f("name"),
                    format!("must be non-empty and unique, got {:?}", b.name),
                ));
            }
            names.push(&b.name);
            self.check_body(&f("body"), &b.body)?;
            let pts = &b.outline_m;
            if pts.len() < 3 {
                return Err(ParameterError::invalid(
                    f("outline_m"),
                    format!("a closed outline needs at least 3 vertices, got {}", pts.len()),
                ));
            }
            for (k, v) in pts.iter().enumerate() {
                check_point(&f(&format!("outline_m[{k}]")), *v)?;
            }
            check_simple_polygon(&f("outline_m"), pts)?;
        }
        match (&self.contact, self.bones.is_empty()) {
            (None, false) => {
                return Err(ParameterError::invalid(
                    "contact",
                    "bones need a [contact] law (force, depth, exponent, ...)",
                ))
            }
            (Some(c), _) => {
                positive("contact.force_at_reference_depth_n", c.force_at_reference_depth_n)?;
                positive("contact.reference_depth_m", c.reference_depth_m)?;
                in_range("contact.exponent", c.exponent, 1.0, 3.0, "in [1, 3]", false)?;
                in_range("contact.damping_s_per_m", c.damping_s_per_m, 0.0, f64::INFINITY, ">= 0 and finite", false)?;
                finite("contact.damping_s_per_m", c.damping_s_per_m)?;
                in_range("contact.friction_coefficient", c.friction_coefficient, 0.0, 10.0, "in [0, 10]", false)?;
                positive("contact.friction_velocity_m_s", c.friction_velocity_m_s)?;
            }
            (None, true) => {}
        }
        Ok(())
    }

    fn validate_axial(&self, i: usize, s: &SegmentParams, ax: &AxialParams) -> Result<(), ParameterError> {
        let f = |x: &str| format!("segment[{i}].axial.{x}");
        if !matches!(s.shape, Some(Shape::Cylinder { .. })) || s.inertia_kg_m2.is_some() {
            return Err(ParameterError::invalid(
                format!("segment[{i}].shape"),
                "a soft segment needs shape = { kind = \"cylinder\", radius_m = ... } (its cross-section and inertia)",
            ));
        }
        if s.com_perp_m != 0.0 {
            return Err(ParameterError::out_of_range(
                format!("segment[{i}].com_perp_m"),
                s.com_perp_m,
                "0 for a soft segment",
            ));
        }
        positive(&f("youngs_modulus_pa"), ax.youngs_modulus_pa)?;
        in_range(&f("viscosity_pa_s"), ax.viscosity_pa_s, 0.0, f64::INFINITY, ">= 0 and finite", false)?;
        positive(&f("min_length_m"), ax.min_length_m)?;
        finite(&f("max_length_m"), ax.max_length_m)?;
        if ax.max_length_m <= ax.min_length_m {
            return Err(ParameterError::out_of_range(
                f("max_length_m"),
                ax.max_length_m,
                format!("> min_length_m = {}", ax.min_length_m),
            ));
        }
        let (lo, hi) = (ax.min_length_m, ax.max_length_m);
        if let Some(r) = ax.rest_length_m {
            in_range(
                &f("rest_length_m"),
                r,
                lo,
                hi,
                &format!("in [min_length_m, max_length_m] = [{lo}, {hi}]"),
                false,
            )?;
        }
        in_range(
            &format!("segment[{i}].length_m"),
            s.length_m,
            lo,
            hi,
            &format!("in [axial.min_length_m, axial.max_length_m] = [{lo}, {hi}] for a soft segment"),
            false,
        )?;
        positive(&f("stop_stiffness_n_per_m"), ax.stop_stiffness_n_per_m)?;
        in_range(
            &f("stop_damping_n_s_per_m"),
            ax.stop_damping_n_s_per_m,
            0.0,
            f64::INFINITY,
            ">= 0 and finite",
            false,
        )?;
        positive(&f("stop_damping_ramp_m"), ax.stop_damping_ramp_m)?;
        for (b, bone) in self.bones.iter().enumerate() {
            if self.body_index(&bone.body).is_some_and(|k| k > i) {
                return Err(ParameterError::invalid(
                    format!("bone[{b}].body"),
                    format!("bones ride on rigid bodies proximal to every soft segment (segment {i} is soft)"),
                ));
            }
        }
        Ok(())
    }

    /// Indices of the segments with an axial coordinate, in order.
    pub fn soft_segments(&self) -> Vec<usize> {
        self.segments.iter().enumerate().filter(|(_, s)| s.axial.is_some()).map(|(i, _)| i).collect()
    }

    fn validate_hyoid(&self) -> Result<(), ParameterError> {
        let Some(h) = &self.hyoid else { return Ok(()) };
        let Some(m) = self.muscle_index(&h.muscle) else {
            return Err(ParameterError::invalid(
                "hyoid.muscle",
                format!("no muscle named {:?} (muscles: {})", h.muscle, self.muscle_names()),
            ));
        };
        if self.muscles[m].origin.body != "ground" {
            return Err(ParameterError::invalid(
                "hyoid.muscle",
                format!(
                    "the hyoid moves a head-frame origin; muscle {:?} originates on {:?}, not \"ground\"",
                    h.muscle, self.muscles[m].origin.body
                ),
            ));
        }
        if h.keyframes.is_empty() {
            return Err(ParameterError::invalid("hyoid.keyframes", "at least one keyframe is required"));
        }
        for (k, kf) in h.keyframes.iter().enumerate() {
            finite(&format!("hyoid.keyframes[{k}].time_s"), kf.time_s)?;
            check_point(&format!("hyoid.keyframes[{k}].offset_m"), kf.offset_m)?;
            for (j, v) in kf.offset_m.iter().enumerate() {
                in_range(&format!("hyoid.keyframes[{k}].offset_m[{j}]"), *v, -0.1, 0.1, "in [-0.1, 0.1] m", false)?;
            }
            if k > 0 && kf.time_s <= h.keyframes[k - 1].time_s {
                return Err(ParameterError::out_of_range(
                    format!("hyoid.keyframes[{k}].time_s"),
                    kf.time_s,
                    format!("> keyframes[{}].time_s = {}", k - 1, h.keyframes[k - 1].time_s),
                ));
            }
        }
        Ok(())
    }

    fn check_body(&self, field: &str, name: &str) -> Result<(), ParameterError> {
        if self.body_index(name).is_none() {
            return Err(ParameterError::invalid(
                field,
                format!("no body named {name:?} (bodies: ground, {})", self.segment_names()),
            ));
        }
        Ok(())
    }

    fn segment_names(&self) -> String {
        self.segments.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
    }

    fn muscle_names(&self) -> String {
        self.muscles.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ")
    }
}

/// Validate one jaw pulse (also used for pulses passed to `simulate`).
pub fn validate_pulse(prefix: &str, p: &PulseParams) -> Result<(), ParameterError> {
    finite(&format!("{prefix}.onset_s"), p.onset_s)?;
    finite(&format!("{prefix}.torque_n_m"), p.torque_n_m)?;
    if let Some(d) = p.duration_s {
        in_range(&format!("{prefix}.duration_s"), d, 0.0, f64::INFINITY, ">= 0", false)?;
    }
    Ok(())
}

// Every parameter is a finite number: a NaN or an infinity is reported as "must be finite"
// whatever the field's other bound, a finite value outside its range with that bound.
fn finite(field: &str, v: f64) -> Result<(), ParameterError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ParameterError::out_of_range(field, v, "finite"))
    }
}

fn positive(field: &str, v: f64) -> Result<(), ParameterError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ParameterError::out_of_range(field, v, "> 0"))
    }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64, bound: &str, open_hi: bool) -> Result<(), ParameterError> {
    finite(field, v)?;
    if v >= lo && if open_hi { v < hi } else { v <= hi } {
        Ok(())
    } else {
        Err(ParameterError::out_of_range(field, v, bound))
    }
}

/// A closed polygon must be simple: no zero-length edge, no two edges that cross or touch
/// except adjacent ones at their shared vertex, and a non-zero area.
fn check_simple_polygon(field: &str, pts: &[[f64; 2]]) -> Result<(), ParameterError> {
    let n = pts.len();
    let v = |i: usize| pts[i % n];
    let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let scale = pts.iter().flat_map(|p| p.iter()).fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let eps = 1e-12 * scale;
    for i in 0..n {
        let e = sub(v(i + 1), v(i));
        if e[0].hypot(e[1]) <= eps {
            return Err(ParameterError::invalid(
                format!("{field}[{}]", (i + 1) % n),
                format!("repeats vertex {i}: every edge must have a length"),
            ));
        }
    }
    // Segment intersection with an orientation test (touching counts as crossing).
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let o = cross(sub(b, a), sub(c, a));
        if o.abs() <= eps * scale {
            0.0
        } else {
            o.signum()
        }
    };
    let on_seg = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        c[0] >= a[0].min(b[0]) - eps
            && c[0] <= a[0].max(b[0]) + eps
            && c[1] >= a[1].min(b[1]) - eps
            && c[1] <= a[1].max(b[1]) + eps
    };
    let meet = |p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]| {
        let (o1, o2, o3, o4) = (orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2));
        (o1 != o2 && o3 != o4)
            || (o1 == 0.0 && on_seg(p1, p2, q1))
            || (o2 == 0.0 && on_seg(p1, p2, q2))
            || (o3 == 0.0 && on_seg(q1, q2, p1))
            || (o4 == 0.0 && on_seg(q1, q2, p2))
    };
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (a1, a2, b1, b2) = (v(i), v(i + 1), v(j), v(j + 1));
            if adjacent {
                // Adjacent edges share one vertex; they must not fold back onto each other.
                let (shared, p, q) = if j == i + 1 { (a2, a1, b2) } else { (a1, a2, b1) };
                let (d1, d2) = (sub(p, shared), sub(q, shared));
                let folded = cross(d1, d2).abs() <= eps * scale && d1[0] * d2[0] + d1[1] * d2[1] > 0.0;
                if folded {
                    return Err(ParameterError::invalid(
                        format!("{field}[{}]", j % n),
                        format!("edges {i} and {j} fold back onto each other: the outline must be a simple polygon"),
                    ));
                }
            } else if meet(a1, a2, b1, b2) {
                return Err(ParameterError::invalid(
                    field.to_string(),
                    format!("edges {i} and {j} cross: the outline must be a simple polygon (it crosses itself)"),
                ));
            }
        }
    }
    let area2: f64 = (0..n).map(|i| cross(v(i), v(i + 1))).sum();
    if area2.abs() <= eps * scale {
        return Err(ParameterError::invalid(field.to_string(), "encloses no area"));
    }
    Ok(())
}

fn check_point(field: &str, p: [f64; 2]) -> Result<(), ParameterError> {
    finite(&format!("{field}[0]"), p[0])?;
    finite(&format!("{field}[1]"), p[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default() -> PlantParams {
        PlantParams::preset("litoria-caerulea").unwrap()
    }

    #[test]
    fn mouth_presets_have_bones_contact_and_hyoid_and_the_2001_model_has_none() {
        for name in PRESET_NAMES {
            let p = PlantParams::preset(name).unwrap();
            let mouth = !name.starts_with("mallett-2001");
            assert_eq!(!p.bones.is_empty(), mouth, "{name}");
            assert_eq!(p.contact.is_some(), mouth, "{name}");
            assert_eq!(p.hyoid.is_some(), mouth, "{name}");
        }
    }

    #[test]
    fn bad_mouth_parameters_name_the_field_and_bound() {
        let mut p = default();
        p.contact.as_mut().unwrap().force_at_reference_depth_n = -1.0;
        assert_eq!(p.validate().unwrap_err().field(), "contact.force_at_reference_depth_n");
        let mut p = default();
        p.contact.as_mut().unwrap().exponent = 5.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), "contact.exponent");
        assert!(e.to_string().contains("[1, 3]"), "{e}");
        let mut p = default();
        p.contact = None;
        assert_eq!(p.validate().unwrap_err().field(), "contact");
        // A bow-tie outline crosses itself.
        let mut p = default();
        p.bones[0].outline_m = vec![[0.0, 0.0], [0.01, 0.01], [0.01, 0.0], [0.0, 0.01]];
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), "bone[0].outline_m");
        assert!(e.to_string().contains("crosses itself"), "{e}");
        let mut p = default();
        p.bones[1].outline_m.truncate(2);
        assert_eq!(p.validate().unwrap_err().field(), "bone[1].outline_m");
        let mut p = default();
        p.bones[1].body = "tongue9".into();
        assert_eq!(p.validate().unwrap_err().field(), "bone[1].body");
        let mut p = default();
        p.bones[0].outline_m[3] = [f64::NAN, 0.0];
        assert_eq!(p.validate().unwrap_err().field(), "bone[0].outline_m[3][0]");
    }

    #[test]
    fn bad_hyoid_parameters_name_the_field_and_bound() {
        let mut p = default();
        p.hyoid.as_mut().unwrap().keyframes[2].time_s = 0.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), "hyoid.keyframes[2].time_s");
        assert!(e.to_string().contains("> keyframes[1].time_s"), "{e}");
        let mut p = default();
        p.hyoid.as_mut().unwrap().muscle = "gg".into();
        assert_eq!(p.validate().unwrap_err().field(), "hyoid.muscle", "gg originates on the jaw");
        let mut p = default();
        p.hyoid.as_mut().unwrap().keyframes[1].offset_m = [0.5, 0.0];
        assert_eq!(p.validate().unwrap_err().field(), "hyoid.keyframes[1].offset_m[0]");
    }

    #[test]
    fn every_preset_loads_and_validates() {
        for name in PRESET_NAMES {
            let p = PlantParams::preset(name).unwrap();
            assert_eq!(p.name, name);
            assert_eq!(p.segments.len(), 4);
        }
    }

    #[test]
    fn default_preset_matches_design_table() {
        let p = default();
        let jaw = &p.segments[0];
        assert_eq!(jaw.length_m, 0.021);
        assert_eq!(jaw.mass_kg, 4.0e-4);
        // wedge: m L^2 / 18 = 9.8e-9 kg m^2 (DESIGN §2.6)
        assert!((jaw.inertia_about_com_kg_m2() - 9.8e-9).abs() < 1e-11);
        let hg = &p.muscles[p.muscle_index("hg").unwrap()];
        let gg = &p.muscles[p.muscle_index("gg").unwrap()];
        assert!((hg.max_isometric_force_n() - 0.40).abs() < 1e-12);
        // GG PCSA is HG/45 [paper]
        assert!((hg.pcsa_m2 / gg.pcsa_m2 - 45.0).abs() < 1e-9);
        assert!(!p.gravity.enabled);
        assert_eq!(p.gravity_m_s2(), [0.0, 0.0]);
    }

    #[test]
    fn shipped_individuals_are_scalings_of_their_family() {
        // The mouth family scales with dynamic similarity, the 2001 model isometrically.
        for (family, prefix, dynamic) in [("litoria-caerulea", "", true), ("mallett-2001", "mallett-2001-", false)] {
            let base = PlantParams::preset(family).unwrap();
            check_individuals(&base, prefix, dynamic);
        }
    }

    fn check_individuals(base: &PlantParams, prefix: &str, dynamic: bool) {
        for (ind, mass_g) in [("L-1", 20.3), ("L-2", 29.0), ("L-3", 37.9)] {
            let name = format!("{prefix}{ind}");
            let name = name.as_str();
            let shipped = PlantParams::preset(name).unwrap();
            let mut scaled = if dynamic {
                base.scaled_dynamically_to_body_mass(mass_g * 1e-3, name).unwrap()
            } else {
                base.scaled_to_body_mass(mass_g * 1e-3, name).unwrap()
            };
            // Only the prose differs (description, notes); every number must match.
            scaled.description = shipped.description.clone();
            scaled.notes = shipped.notes.clone();
            let (a, b) = (shipped.to_json_string(), scaled.to_json_string());
            let va: serde_json::Value = serde_json::from_str(&a).unwrap();
            let vb: serde_json::Value = serde_json::from_str(&b).unwrap();
            assert_json_close(&va, &vb, name);
        }
    }

    fn assert_json_close(a: &serde_json::Value, b: &serde_json::Value, path: &str) {
        use serde_json::Value::*;
        match (a, b) {
            (Number(x), Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!((x - y).abs() <= 1e-9 * x.abs().max(y.abs()), "{path}: {x} vs {y}");
            }
            (Array(x), Array(y)) => {
                assert_eq!(x.len(), y.len(), "{path}");
                for (i, (p, q)) in x.iter().zip(y).enumerate() {
                    assert_json_close(p, q, &format!("{path}[{i}]"));
                }
            }
            (Object(x), Object(y)) => {
                assert_eq!(x.len(), y.len(), "{path}: keys differ");
                for (k, v) in x {
                    assert_json_close(v, &y[k], &format!("{path}.{k}"));
                }
            }
            _ => assert_eq!(a, b, "{path}"),
        }
    }

    #[test]
    fn toml_and_json_round_trip() {
        let p = default();
        assert_eq!(PlantParams::from_toml_str(&p.to_toml_string()).unwrap(), p);
        assert_eq!(PlantParams::from_json_str(&p.to_json_string()).unwrap(), p);
    }

    #[test]
    fn negative_mass_names_field_and_bound() {
        let mut p = default();
        p.segments[1].mass_kg = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), "segment[1].mass_kg");
        assert!(e.to_string().contains("> 0"), "{e}");
    }

    #[test]
    fn zero_length_and_inertia_are_rejected() {
        let mut p = default();
        p.segments[2].length_m = 0.0;
        assert_eq!(p.validate().unwrap_err().field(), "segment[2].length_m");
        let mut p = default();
        p.segments[0].shape = None;
        p.segments[0].inertia_kg_m2 = Some(0.0);
        assert_eq!(p.validate().unwrap_err().field(), "segment[0].inertia_kg_m2");
    }

    #[test]
    fn pt1_not_below_pt2_is_rejected() {
        let mut p = default();
        p.muscles[0].force_length = ForceLength::Parabola { ap: -4.0, bp: 8.0, cp: -3.0, pt1: 1.5, pt2: 1.5 };
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), "muscle[0].force_length.pt1");
        assert!(e.to_string().contains("pt2"), "{e}");
    }

    #[test]
    fn insertion_on_missing_segment_is_rejected() {
        let mut p = default();
        p.muscles[1].insertion[0].body = "tongue9".into();
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), "muscle[1].insertion[0].body");
        assert!(e.to_string().contains("tongue9"), "{e}");
    }

    #[test]
    fn unknown_field_in_file_names_its_path() {
        let text = default().to_toml_string().replace("mass_kg = 0.0004", "mass_kg = 0.0004\nmas_kg = 1");
        let e = PlantParams::from_toml_str(&text).unwrap_err();
        assert!(e.field().starts_with("segment"), "{e:?}");
        assert!(e.to_string().contains("mas_kg"), "{e}");
    }

    #[test]
    fn wrong_type_in_file_names_its_path() {
        let text = default().to_toml_string().replacen("length_m = 0.021", "length_m = \"long\"", 1);
        let e = PlantParams::from_toml_str(&text).unwrap_err();
        assert_eq!(e.field(), "segment[0].length_m", "{e:?}");
    }

    #[test]
    fn unknown_preset_lists_the_available_ones() {
        let e = PlantParams::preset("bufo").unwrap_err();
        assert!(e.to_string().contains("litoria-caerulea"));
    }

    #[test]
    fn shares_must_sum_to_one() {
        let mut p = default();
        p.muscles[0].insertion[0].share = 0.7;
        assert!(p.validate().unwrap_err().field().contains("share"));
    }

    #[test]
    fn initial_state_length_must_match_chain() {
        let mut p = default();
        p.initial.q_rad.pop();
        assert_eq!(p.validate().unwrap_err().field(), "initial.q_rad");
    }

    #[test]
    fn nan_parameter_is_rejected() {
        let mut p = default();
        p.segments[0].com_along_m = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field(), "segment[0].com_along_m");
    }
}
