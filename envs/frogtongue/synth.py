"""The synthetic reference sets: a documented generator of *Litoria caerulea*-like strike trials.

No measured Litoria data ship with Mallett et al. (2001), so frogtongue ships **synthetic**
reference sets (DESIGN §4): 3 individuals (``L-1``, ``L-2``, ``L-3``) × 3 trials, ids ``L-1_t1`` ...
``L-3_t3``, one set per plant family and generator version:

* **v2** (``frogtongue.synth v2``, the default): the plant with the mouth (family
  ``litoria-caerulea``, presets L-1..L-3), in ``frogtongue/data/trials``; the tongue returns
  into the mouth before it shuts (:class:`SynthParamsV2` says what v2 changes);
* **v1** (``frogtongue.synth v1``): the 2001 model (family ``mallett-2001``, presets
  mallett-2001-L-1..3), in ``frogtongue/data/trials-mallett-2001``; the tongue ends outside.

Every file of them says "synthetic". This module is the generator; ``docs/data.md`` describes the
model and every parameter, and each set is regenerated, bit for bit, with::

    frogtongue synth --force                 # v2 = generate_set(seed=DEFAULT_SEED, version="v2")
    frogtongue synth --version v1 --force    # v1 = generate_set(seed=DEFAULT_SEED, version="v1")

The rest of this docstring describes v1; v2 is the same code path with the differences listed
in :class:`SynthParamsV2`.

What the generator adds to the open-loop model (so that fitting that model to these trials gives
informative, not perfect, r²):

* **Smooth jaw-muscle torque bursts** instead of rectangular pulses: the depressor mandibulae (dm)
  opens the jaw with a raised-cosine burst (rise, plateau, fall) of negative torque; the adductor
  mandibulae posterior longus (ampl) closes it with a later, slower-rising positive burst that
  sags a little and is held to the end of the record, so the mouth stays shut. Both enter the
  plant as a sampled ``jaw_torque`` series.
* **Trial-to-trial recruitment variation**: every burst's amplitude, onset and durations are drawn
  per trial (truncated normal jitter around the nominal values).
* **Individual differences** on top of the isometrically scaled presets: segment masses, muscle
  PCSA and jaw-muscle strength of each individual are changed by a few per cent (drawn once per
  individual and shared by its trials); the nominal jaw torques scale with body mass as
  m^(5/3), like the jaw's moment of inertia under isometric scaling.
* **Tongue-muscle drive from the gg/hg envelopes**: the genioglossus gets a low-level burst before
  and at mouth opening, the hyoglossus a late, weak one (DESIGN §2.7: HG much above C ≈ 0.05
  during protraction rips the mouth open).
* **Digitizing noise at 120 Hz** on every digitized point and a gape computed from the noisy
  points; a few dropped frames (empty cells).
* **Raw EMG at 10 kHz** for gg, hg, dm and ampl, synthesized from the burst envelopes: band-limited
  Gaussian noise (a stand-in for summed motor-unit activity) multiplied by the envelope and a
  per-electrode gain, plus amplifier noise and mains hum, quantized by a 12-bit A/D.

Every trial is simulated noise-free first and checked against acceptance windows (a frog-like
strike: peak gape, its time, the closing time, the mouth staying shut, the tongue flipping out and
never passing through the skull or the mandible); a draw that misses is redrawn from the same
seeded stream (the number of attempts is recorded). This selection matters: the plant has no
tongue–palate contact and no retraction control, so after the flip many draws swing the tongue
under the jaw or over the snout, and none brings it back inside a closing mouth. The accepted
trials end with the tongue still out in front of the shut mouth, a limit of the model (docs/data.md).

Randomness comes only from numpy's PCG64, seeded per individual and per trial from the master seed
and the id (no wall clock, no dict order), so regeneration is bit-identical.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Mapping, Optional, Sequence, Union

import numpy as np

from .errors import InputError
from .plant import Plant
from .trial import EMG_CSV, KINEMATICS_CSV, TRIAL_TOML, Trial, _toml_table, load_trial, reference_folder

__all__ = [
    "GENERATOR",
    "GENERATOR_V2",
    "DEFAULT_SEED",
    "DEFAULT_VERSION",
    "VERSIONS",
    "INDIVIDUALS",
    "INDIVIDUALS_V2",
    "TRIAL_IDS",
    "SynthParams",
    "SynthParamsV2",
    "default_params",
    "version_of_generator",
    "trial_windows",
    "mouth_calibration",
    "WINDOWS_V2",
    "SHUT_GAPE_DEG",
    "SynthTrial",
    "burst",
    "synthesize_trial",
    "generate_set",
    "write_synth_trial",
    "calibration",
    "meets_windows",
    "trial_calibration",
    "calibration_table",
    "WINDOWS",
    "CLOSED_GAPE_DEG",
]

#: Name and version of the v1 generator (the 2001 model), written to every v1 trial's
#: ``provenance.generator``; :data:`GENERATOR_V2` is the mouth plant's.
GENERATOR = "frogtongue.synth v1"
#: Name and version of the v2 generator (the plant with the mouth, family litoria-caerulea).
GENERATOR_V2 = "frogtongue.synth v2"
#: The master seed of the shipped sets (v1 and v2).
DEFAULT_SEED = 2001
#: Individual id -> (plant preset, body mass in g) [paper: the mass range; the presets are scaled].
#: The v1 set was made with the 2001 model (no mouth): its individuals are mallett-2001-L-1..3.
INDIVIDUALS = {"L-1": ("mallett-2001-L-1", 20.3), "L-2": ("mallett-2001-L-2", 29.0), "L-3": ("mallett-2001-L-3", 37.9)}
#: The v2 set's individuals: the mouth plant's scaled presets L-1..L-3 (family litoria-caerulea).
INDIVIDUALS_V2 = {"L-1": ("L-1", 20.3), "L-2": ("L-2", 29.0), "L-3": ("L-3", 37.9)}
TRIALS_PER_INDIVIDUAL = 3
#: The ids of the shipped set, in order.
TRIAL_IDS = tuple(f"{ind}_t{k}" for ind in INDIVIDUALS for k in range(1, TRIALS_PER_INDIVIDUAL + 1))
SPECIES = "Litoria caerulea"
#: A frame with gape at or below this (deg) counts as "mouth shut" in :func:`calibration`.
CLOSED_GAPE_DEG = 2.0
#: The calibration windows every shipped trial meets *as written* (noisy 120 Hz frames; DESIGN §2.6
#: targets): name -> (low, high), both inclusive. See :func:`calibration` for the definitions.
WINDOWS = {
    "peak_gape_deg": (35.0, 60.0),
    "peak_gape_time_s": (0.040, 0.070),
    "closed_time_s": (0.100, 0.200),
    "max_gape_after_closed_deg": (-10.0, 4.0),
    "max_gape_before_opening_deg": (-10.0, 2.0),
    "tongue_reach_mm": (5.0, 16.0),
}
#: A frame with gape at or below this (deg) counts as "mouth shut" in :func:`mouth_calibration`
#: (the mouth plant's target: gape <= 1 deg with the tongue inside).
SHUT_GAPE_DEG = 1.0
#: The v2 calibration windows (the mouth plant's capture cycle, issue 10): every v2 trial meets
#: them as written. The first five are :data:`WINDOWS`' (reach 5-15 mm instead of 5-16 mm); the
#: rest are defined in :func:`mouth_calibration`.
WINDOWS_V2 = {
    "peak_gape_deg": (35.0, 60.0),
    "peak_gape_time_s": (0.040, 0.070),
    "max_gape_before_opening_deg": (-10.0, 2.0),
    "tongue_reach_mm": (5.0, 15.0),
    "shut_time_s": (0.100, 0.250),
    "max_gape_after_shut_deg": (-10.0, 4.0),
    "retraction_lead_s": (0.0, 0.250),
    "tip_outside_frames_after_shut": (0.0, 0.0),
    "max_tip_x_after_shut_mm": (-30.0, 0.0),
}
#: "Inside the mouth" (:func:`mouth_calibration`): the tip at most this far below the lower jaw's
#: line (the buccal floor is 1.5 mm below it at 30 g, and the tip is the tongue's axis, a tongue
#: radius above the floor), and below this y in the head frame (the palate vault is 2.3-2.6 mm up).
INSIDE_BELOW_JAW_LINE_MM = 1.0
INSIDE_MAX_Y_MM = 3.0

PathLike = Union[str, os.PathLike]

# Purposes of the independent random streams (part of the seed derivation; never reorder).
_STREAM_INDIVIDUAL = 1
_STREAM_DRIVE = 2
_STREAM_DIGITIZING = 3
_STREAM_EMG = 4
_EMG_ORDER = ("gg", "hg", "dm", "ampl")


@dataclass(frozen=True)
class SynthParams:
    """Every parameter of the generator (SI units in the names; nominal values for a trial).

    Jitter: a value with ``*_cv`` is drawn as nominal × (1 + cv·z), one with ``*_sd_s`` as
    nominal + sd·z, with z standard normal truncated to [−2, 2]. Torques are given for the
    reference body mass and scale as (m / reference_mass_g)^torque_mass_exponent.
    These are the v1 generator's parameters (the 2001 model); :class:`SynthParamsV2` are v2's.
    """

    #: The generator version these parameters belong to (not a field: not written to files).
    VERSION: ClassVar[str] = "v1"

    # -- clocks -----------------------------------------------------------------------------
    frame_rate_hz: float = 120.0           # video fields per second [paper]
    first_frame: int = -3                  # frames k / frame_rate_hz for k = first_frame .. last_frame
    last_frame: int = 27                   # (-25 ms .. 225 ms: a 25 ms lead, 250 ms in all)
    emg_rate_hz: float = 10_000.0          # A/D rate [paper]
    emg_start_s: float = -0.1              # EMG record [emg_start_s, emg_end_s); the first 50 ms are
    emg_end_s: float = 0.25                # quiet (the baseline window of frogtongue.emg)
    sim_start_s: float = -0.05             # the plant starts at rest here
    sim_dt_s: float = 1e-4                 # RK4 step
    drive_rate_hz: float = 10_000.0        # rate of the jaw-torque and excitation series
    # -- jaw torques ------------------------------------------------------------------------
    reference_mass_g: float = 30.0
    torque_mass_exponent: float = 5.0 / 3.0  # isometric: jaw inertia ~ m^(5/3)
    dm_torque_n_m: float = 5.7e-5          # peak opening torque (570 dyn·cm at 30 g)
    dm_torque_cv: float = 0.08
    dm_rise_s: float = 0.008               # onset at t = 0 (defines time 0)
    dm_plateau_s: float = 0.015
    dm_fall_s: float = 0.015
    dm_duration_cv: float = 0.12           # each of rise, plateau, fall
    ampl_torque_n_m: float = 6.2e-5        # peak closing torque (620 dyn·cm at 30 g)
    ampl_torque_cv: float = 0.08
    ampl_onset_s: float = 0.030
    ampl_onset_sd_s: float = 0.003
    ampl_rise_s: float = 0.025
    ampl_rise_cv: float = 0.15
    ampl_sag: float = 0.2                  # the plateau declines linearly by this fraction
    ampl_hold_until_s: float = 0.27        # end of the plateau (after the record: the mouth stays shut)
    ampl_fall_s: float = 0.03
    emd_s: float = 0.008                   # electromechanical delay: dm/ampl EMG leads the torque
    emd_sd_s: float = 0.0015
    # -- tongue-muscle excitation C(t) ------------------------------------------------------
    gg_level: float = 0.3
    gg_level_cv: float = 0.2
    gg_onset_s: float = -0.015
    gg_onset_sd_s: float = 0.003
    gg_rise_s: float = 0.005
    gg_plateau_s: float = 0.012
    gg_fall_s: float = 0.01
    gg_duration_cv: float = 0.15
    hg_level: float = 0.03
    hg_level_cv: float = 0.2
    hg_onset_s: float = 0.07
    hg_onset_sd_s: float = 0.005
    hg_rise_s: float = 0.01
    hg_plateau_s: float = 0.06
    hg_fall_s: float = 0.02
    hg_duration_cv: float = 0.15
    # -- individuals ------------------------------------------------------------------------
    segment_mass_cv: float = 0.03          # each segment's mass (inertia follows its shape)
    pcsa_cv: float = 0.05                  # gg and hg PCSA, independently
    strength_cv: float = 0.05              # dm and ampl torque of the individual
    # -- digitizing -------------------------------------------------------------------------
    digitizing_noise_mm: float = 0.15      # sd per coordinate per point per frame
    position_decimals: int = 3             # mm written with 3 decimals (1 µm), gape with 2 (0.01°)
    gape_decimals: int = 2
    dropped_frames: Mapping = field(default_factory=lambda: {"L-1_t2": [13], "L-3_t3": [17, 18]})
    # frame indices (0 = the first row) with every point missing
    # -- EMG --------------------------------------------------------------------------------
    emg_band_hz: tuple = (100.0, 2000.0)   # pass band of the motor-unit noise (windowed-sinc FIR)
    emg_fir_taps: int = 201
    emg_gain_v: Mapping = field(default_factory=lambda: {"gg": 0.25, "hg": 0.3, "dm": 0.5, "ampl": 0.4})
    # RMS after the x1000 amplifier at the nominal peak of the channel's drive
    emg_gain_cv: float = 0.2              # per individual and channel (electrode placement)
    emg_noise_v: float = 0.01              # RMS amplifier/electrode noise after gain (10 µV at the electrode)
    emg_hum_v: float = 0.004               # 60 Hz mains hum amplitude after gain
    emg_hum_hz: float = 60.0
    adc_bits: int = 12
    adc_range_v: float = 5.12              # ±5.12 V: LSB = 2.5 mV
    # -- acceptance of a draw (noise-free trial, 120 Hz frames; inside WINDOWS, with margins) --
    accept_peak_gape_deg: tuple = (36.0, 58.0)
    accept_peak_gape_time_s: tuple = (0.045, 0.0675)
    accept_closed_time_s: tuple = (0.105, 0.19)   # first frame after the peak with gape <= CLOSED_GAPE_DEG
    accept_max_gape_after_closed_deg: float = 2.5  # the mouth stays shut to the end of the record
    accept_tongue_reach_mm: tuple = (5.5, 15.5)   # max tongue-tip x beyond the resting jaw tip
    skull_margin_mm: float = 2.0           # the tongue tip never passes this far into the skull or mandible
    accept_max_tongue_y_mm: float = 3.0    # nor rises above this (no tongue pointing up in front of the face)
    max_attempts: int = 400                # draws of the drive per trial
    max_noise_attempts: int = 50           # draws of the digitizing noise per accepted drive

    def to_dict(self) -> dict:
        """The parameters as plain data (for ``provenance.parameters``), in field order."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Mapping):
                v = {str(k): (list(x) if isinstance(x, (list, tuple)) else x) for k, x in sorted(v.items())}
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        return out


@dataclass(frozen=True)
class SynthParamsV2(SynthParams):
    """The v2 generator's parameters: the plant with the mouth (family ``litoria-caerulea``).

    Every :class:`SynthParams` field, some with new nominal values (marked *v2*), and the fields
    below the line, which v1 does not have. The code path is v1's; what differs:

    * the individuals are the mouth plant's scaled presets L-1..L-3 (:data:`INDIVIDUALS_V2`),
      whose bones, contacts and moving hyoid bring the tongue back into the mouth;
    * the drive follows the presets' dynamic similarity: burst onsets and durations scale with
      (m / reference_mass_g)^time_mass_exponent (the presets' time scale, length ~ m^(1/3)) and
      torques with m^1 (``torque_mass_exponent``), so it stays in step with each individual's
      hyoid schedule;
    * the hyoglossus burst is the mouth preset's retraction burst (C = 0.08 from 70 ms);
    * a draw is accepted only as a capture cycle (:func:`mouth_calibration`): tip behind the jaw
      tip before the mouth shuts (gape <= 1 deg), the tongue inside the shut mouth to the end of
      the record, and no tongue point more than ``accept_max_penetration_mm`` into bone;
    * the prey, once touched, is digitized on the tongue tip until the tip passes behind the jaw
      tip (inside the mouth it is hidden).
    """

    VERSION: ClassVar[str] = "v2"

    torque_mass_exponent: float = 1.0        # v2: dynamic similarity, torque ~ m (the presets' scaling)
    dm_torque_n_m: float = 5.5e-5            # v2: the mouth preset's opening torque (550 dyn·cm at 30 g)
    dm_rise_s: float = 0.004                 # v2: a near-rectangular opening burst, 2-30 ms like the preset's
    dm_plateau_s: float = 0.022              # v2
    dm_fall_s: float = 0.004                 # v2
    ampl_torque_n_m: float = 4.5e-5          # v2: 450 dyn·cm (the preset: 410, rectangular)
    ampl_rise_s: float = 0.010               # v2
    gg_level: float = 0.2                    # v2: the mouth preset's GG burst (C = 0.2, -10..+5 ms)
    gg_onset_s: float = -0.012               # v2
    gg_rise_s: float = 0.003                 # v2
    gg_fall_s: float = 0.003                 # v2
    hg_level: float = 0.08                   # v2: the mouth preset's retraction burst
    hg_plateau_s: float = 0.07               # v2
    accept_tongue_reach_mm: tuple = (5.5, 14.5)  # v2: inside the 5-15 mm target
    # -- v2 only ----------------------------------------------------------------------------
    time_mass_exponent: float = 1.0 / 3.0    # burst times ~ (m / reference_mass_g)^(1/3)
    accept_shut_time_s: tuple = (0.105, 0.24)     # first frame after the peak with gape <= SHUT_GAPE_DEG
    accept_max_gape_after_shut_deg: float = 3.0   # the mouth stays (nearly) shut to the end of the record
    accept_retraction_lead_s: float = 1.0 / 120.0  # the tip is behind the jaw tip >= 1 frame before shutting
    accept_max_tip_x_after_shut_mm: float = -1.0   # the tip stays inside, >= 1 mm behind the resting jaw tip
    accept_max_penetration_mm: float = 0.2   # no tongue point deeper into bone or buccal floor (any RK4 sample)
    prey_follows_tongue: bool = True         # the adhered prey is digitized on the tip until it is inside


#: Generator version -> (generator name, plant family, individuals, parameter class, calibration
#: windows, folder under ``frogtongue/data``). v2 is the default (the mouth plant).
VERSIONS = {
    "v1": {"generator": GENERATOR, "family": "mallett-2001", "individuals": INDIVIDUALS,
           "params": SynthParams, "windows": WINDOWS, "folder": "trials-mallett-2001"},
    "v2": {"generator": GENERATOR_V2, "family": "litoria-caerulea", "individuals": INDIVIDUALS_V2,
           "params": SynthParamsV2, "windows": WINDOWS_V2, "folder": "trials"},
}
DEFAULT_VERSION = "v2"


def _version(version: Optional[str]) -> dict:
    v = DEFAULT_VERSION if version is None else version
    if v not in VERSIONS:
        raise InputError(f"version: {v!r} is not one of {', '.join(VERSIONS)}", argument="version")
    return VERSIONS[v]


def default_params(version: Optional[str] = None) -> SynthParams:
    """The shipped parameters of a generator version (default :data:`DEFAULT_VERSION`)."""
    return _version(version)["params"]()


def version_of_generator(generator: Optional[str]) -> Optional[str]:
    """``"v1"``/``"v2"`` for a ``provenance.generator`` string of this module, else None."""
    return next((k for k, v in VERSIONS.items() if v["generator"] == generator), None)


def trial_windows(trial: Trial) -> dict:
    """The calibration windows a trial is checked against: its generator version's (v1's
    :data:`WINDOWS` for a trial this module did not make)."""
    prov = trial.provenance if isinstance(trial.provenance, Mapping) else {}
    return VERSIONS[version_of_generator(prov.get("generator")) or "v1"]["windows"]


@dataclass
class SynthTrial:
    """One generated trial: the :class:`~frogtongue.Trial` as written (rounded), the noise-free
    simulation it came from and the drawn parameters."""

    trial: Trial
    truth: dict          # the drawn parameters (also in ``provenance.truth``)
    clean: dict          # noise-free series at the frame times: gape_deg, jaw/tongue tip xy (mm)
    attempts: int
    params: SynthParams
    written: dict        # the exact values written: gape_deg, points_mm, EMG counts


# ------------------------------------------------------------------------------------------------
# Shapes and random draws
# ------------------------------------------------------------------------------------------------

def burst(t: np.ndarray, onset_s: float, rise_s: float, plateau_s: float, fall_s: float,
          sag: float = 0.0) -> np.ndarray:
    """A smooth burst of peak 1: raised-cosine rise over ``rise_s`` from ``onset_s``, a plateau
    that declines linearly from 1 to ``1 - sag`` over ``plateau_s``, a raised-cosine fall to 0 over
    ``fall_s``; exactly 0 outside. Continuous with a continuous slope at every joint except the
    plateau's constant slope when ``sag > 0``."""
    t = np.asarray(t, dtype=np.float64)
    y = np.zeros_like(t)
    t1, t2, t3 = onset_s + rise_s, onset_s + rise_s + plateau_s, onset_s + rise_s + plateau_s + fall_s
    a = (t >= onset_s) & (t < t1)
    y[a] = 0.5 - 0.5 * np.cos(np.pi * (t[a] - onset_s) / rise_s)
    b = (t >= t1) & (t < t2)
    y[b] = 1.0 - sag * (t[b] - t1) / plateau_s
    c = (t >= t2) & (t < t3)
    y[c] = (1.0 - sag) * (0.5 + 0.5 * np.cos(np.pi * (t[c] - t2) / fall_s))
    return y


def _rng(seed: int, stream: int, key: str) -> np.random.Generator:
    """A PCG64 generator for one purpose and one id, derived from the master seed only."""
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence(entropy=int(seed), spawn_key=(stream,) + tuple(key.encode("utf-8")))))


def _z(rng: np.random.Generator) -> float:
    """A standard normal truncated to [-2, 2] (clipped)."""
    return float(np.clip(rng.standard_normal(), -2.0, 2.0))


def _parse_id(trial_id: str) -> tuple:
    ind, sep, k = trial_id.rpartition("_t")
    if not sep or ind not in INDIVIDUALS or not k.isdigit():
        raise InputError(f"trial_id: expected '<individual>_t<k>' with individual in {list(INDIVIDUALS)}, "
                         f"got {trial_id!r}", argument="trial_id")
    return ind, int(k)


# ------------------------------------------------------------------------------------------------
# Individuals and drives
# ------------------------------------------------------------------------------------------------

def _individual(ind: str, seed: int, p: SynthParams) -> tuple:
    """(plant, drawn factors) of one individual: the preset with a few per cent of variation."""
    spec = VERSIONS[p.VERSION]
    preset, mass_g = spec["individuals"][ind]
    rng = _rng(seed, _STREAM_INDIVIDUAL, ind)
    d = Plant.preset(preset).to_dict()
    mass_f = [1.0 + p.segment_mass_cv * _z(rng) for _ in d["segment"]]
    for seg, f in zip(d["segment"], mass_f):
        seg["mass_kg"] = seg["mass_kg"] * f
    pcsa_f = {}
    for m in d["muscle"]:
        pcsa_f[m["name"]] = 1.0 + p.pcsa_cv * _z(rng)
        m["pcsa_m2"] = m["pcsa_m2"] * pcsa_f[m["name"]]
    strength = {"dm": 1.0 + p.strength_cv * _z(rng), "ampl": 1.0 + p.strength_cv * _z(rng)}
    electrode = {m: float(math.exp(p.emg_gain_cv * _z(rng))) for m in _EMG_ORDER}
    d["name"] = f"{ind} (synthetic individual)"
    d["description"] = (f"Synthetic individual {ind}: the {preset} preset with segment masses and muscle "
                        f"PCSA changed by a few per cent ({spec['generator']})")
    plant = Plant.from_dict(d)
    scale = (mass_g / p.reference_mass_g) ** p.torque_mass_exponent
    factors = {
        "segment_mass_factor": dict(zip([s["name"] for s in d["segment"]], mass_f)),
        "pcsa_factor": pcsa_f,
        "strength_factor": strength,
        "emg_electrode_factor": electrode,
        "torque_mass_scale": scale,
        "jaw_length_m": float(d["segment"][0]["length_m"]),
    }
    if isinstance(p, SynthParamsV2):  # v2 only (v1's provenance keeps its keys)
        factors["time_scale"] = (mass_g / p.reference_mass_g) ** p.time_mass_exponent
    return plant, factors


def _draw_drive(rng: np.random.Generator, p: SynthParams, ind_factors: Mapping) -> dict:
    """One trial's burst parameters. The number and order of draws is fixed."""
    s = ind_factors["torque_mass_scale"]
    st = ind_factors["strength_factor"]
    ts = ind_factors.get("time_scale", 1.0)  # v2: the individual's time scale; v1: exactly 1
    dm = {
        "torque_n_m": p.dm_torque_n_m * s * st["dm"] * (1.0 + p.dm_torque_cv * _z(rng)),
        "onset_s": 0.0,
        "rise_s": ts * p.dm_rise_s * (1.0 + p.dm_duration_cv * _z(rng)),
        "plateau_s": ts * p.dm_plateau_s * (1.0 + p.dm_duration_cv * _z(rng)),
        "fall_s": ts * p.dm_fall_s * (1.0 + p.dm_duration_cv * _z(rng)),
        "sag": 0.0,
    }
    ampl_onset = ts * (p.ampl_onset_s + p.ampl_onset_sd_s * _z(rng))
    ampl_rise = ts * p.ampl_rise_s * (1.0 + p.ampl_rise_cv * _z(rng))
    ampl = {
        "torque_n_m": p.ampl_torque_n_m * s * st["ampl"] * (1.0 + p.ampl_torque_cv * _z(rng)),
        "onset_s": ampl_onset,
        "rise_s": ampl_rise,
        "plateau_s": p.ampl_hold_until_s - ampl_onset - ampl_rise,
        "fall_s": ts * p.ampl_fall_s,
        "sag": p.ampl_sag,
    }
    emd = {"dm": ts * (p.emd_s + p.emd_sd_s * _z(rng)), "ampl": ts * (p.emd_s + p.emd_sd_s * _z(rng))}
    gg = {
        "level": p.gg_level * (1.0 + p.gg_level_cv * _z(rng)),
        "onset_s": ts * (p.gg_onset_s + p.gg_onset_sd_s * _z(rng)),
        "rise_s": ts * p.gg_rise_s * (1.0 + p.gg_duration_cv * _z(rng)),
        "plateau_s": ts * p.gg_plateau_s * (1.0 + p.gg_duration_cv * _z(rng)),
        "fall_s": ts * p.gg_fall_s * (1.0 + p.gg_duration_cv * _z(rng)),
        "sag": 0.0,
    }
    hg = {
        "level": p.hg_level * (1.0 + p.hg_level_cv * _z(rng)),
        "onset_s": ts * (p.hg_onset_s + p.hg_onset_sd_s * _z(rng)),
        "rise_s": ts * p.hg_rise_s * (1.0 + p.hg_duration_cv * _z(rng)),
        "plateau_s": ts * p.hg_plateau_s * (1.0 + p.hg_duration_cv * _z(rng)),
        "fall_s": ts * p.hg_fall_s * (1.0 + p.hg_duration_cv * _z(rng)),
        "sag": 0.0,
    }
    return {"dm": dm, "ampl": ampl, "gg": gg, "hg": hg, "emd_s": emd}


def _shape(t: np.ndarray, b: Mapping, shift_s: float = 0.0) -> np.ndarray:
    return burst(t, b["onset_s"] - shift_s, b["rise_s"], b["plateau_s"], b["fall_s"], b["sag"])


def _time_decimals(rate_hz: float) -> int:
    """Decimals that write a clock at ``rate_hz`` exactly (10 kHz: 4), else 6 (1 µs)."""
    d = max(0, math.ceil(math.log10(rate_hz)))
    return d if (10 ** d / rate_hz).is_integer() and d <= 6 else 6


def _frame_times(p: SynthParams) -> np.ndarray:
    """Frame times as written: k / frame_rate_hz rounded to :func:`_time_decimals`."""
    t = np.arange(p.first_frame, p.last_frame + 1, dtype=np.float64) / p.frame_rate_hz
    return np.round(t, _time_decimals(p.frame_rate_hz))


def _drive_times(p: SynthParams) -> np.ndarray:
    end = max(p.emg_end_s, p.last_frame / p.frame_rate_hz) + 0.01
    n = int(round((end - p.emg_start_s) * p.drive_rate_hz)) + 1
    return p.emg_start_s + np.arange(n) / p.drive_rate_hz


def _simulate(plant: Plant, drive: Mapping, p: SynthParams):
    td = _drive_times(p)
    torque = (-drive["dm"]["torque_n_m"] * _shape(td, drive["dm"])
              + drive["ampl"]["torque_n_m"] * _shape(td, drive["ampl"]))
    exc = {m: drive[m]["level"] * _shape(td, drive[m]) for m in ("gg", "hg")}
    n_lead = int(round((p.first_frame / p.frame_rate_hz - p.sim_start_s) * p.frame_rate_hz))
    if n_lead < 0 or abs(p.sim_start_s * p.frame_rate_hz - round(p.sim_start_s * p.frame_rate_hz)) > 1e-9:
        raise InputError("sim_start_s: must be a frame time at or before the first frame", argument="sim_start_s")
    duration = (p.last_frame / p.frame_rate_hz) - p.sim_start_s
    r = plant.simulate(duration, pulses=[], jaw_torque=torque, jaw_torque_rate_hz=p.drive_rate_hz,
                       jaw_torque_start_s=float(td[0]), excitation=exc, excitation_rate_hz=p.drive_rate_hz,
                       excitation_start_s=float(td[0]), start_time_s=p.sim_start_s, dt_s=p.sim_dt_s,
                       output_rate_hz=p.frame_rate_hz)
    n = p.last_frame - p.first_frame + 1
    if r.n_samples != n_lead + n:
        raise InputError(f"sim: expected {n_lead + n} output frames, got {r.n_samples}", argument="sim")
    sl = slice(n_lead, n_lead + n)
    out = {
        "gape_deg": np.degrees(np.asarray(r.gape_rad[sl])),
        "jaw_tip_mm": np.asarray(r.jaw_tip_xy_m[sl]) * 1e3,
        "tongue_tip_mm": np.asarray(r.tongue_tip_xy_m[sl]) * 1e3,
    }
    if isinstance(p, SynthParamsV2):
        # The deepest tongue point in bone or buccal floor at every RK4 step (the same run,
        # sampled at the physics rate), for the v2 acceptance.
        fine = plant.simulate(duration, pulses=[], jaw_torque=torque, jaw_torque_rate_hz=p.drive_rate_hz,
                              jaw_torque_start_s=float(td[0]), excitation=exc, excitation_rate_hz=p.drive_rate_hz,
                              excitation_start_s=float(td[0]), start_time_s=p.sim_start_s, dt_s=p.sim_dt_s,
                              output_rate_hz=1.0 / p.sim_dt_s)
        depth = np.asarray(fine["contact_depth_m"])
        out["max_penetration_mm"] = float(np.max(depth)) * 1e3 if depth.size else 0.0
    return out


# ------------------------------------------------------------------------------------------------
# Calibration
# ------------------------------------------------------------------------------------------------

def calibration(time_s: np.ndarray, gape_deg: np.ndarray, tongue_tip_mm: np.ndarray, jaw_length_mm: float,
                closed_gape_deg: float = CLOSED_GAPE_DEG) -> dict:
    """The headline numbers of a strike, from frames (NaN gaps allowed).

    ``peak_gape_deg`` and ``peak_gape_time_s`` (the frame of the largest gape);
    ``max_gape_before_opening_deg``, the largest gape at t <= 0; ``closed_time_s``, the first
    frame after the peak with gape <= ``closed_gape_deg`` (NaN if none) and
    ``max_gape_after_closed_deg``, the largest gape from then on to the end; ``tongue_reach_mm``,
    the largest tongue-tip x while the mouth is open (up to the closing frame) minus
    ``jaw_length_mm`` (the resting jaw tip), and its time ``tongue_reach_time_s``; and three
    plausibility numbers: ``max_tongue_y_mm``, the highest tongue-tip y of any frame,
    ``max_tongue_y_behind_snout_mm``, the highest tongue-tip y while the tip
    is behind the snout (x < jaw length: y > 0 there is inside the skull), and
    ``min_tongue_y_under_jaw_mm``, the lowest tip position relative to the lower jaw's line while
    the tip lies along it (0 < along-jaw coordinate < jaw length: below 0 is through the
    mandible). The last two are -inf / +inf when their condition never holds.
    """
    t = np.asarray(time_s, dtype=np.float64)
    g = np.asarray(gape_deg, dtype=np.float64)
    tip = np.asarray(tongue_tip_mm, dtype=np.float64)
    i_pk = int(np.nanargmax(g))
    after = np.flatnonzero((t > t[i_pk]) & (g <= closed_gape_deg))
    closed = float(t[after[0]]) if after.size else float("nan")
    later = g[after[0]:] if after.size else np.array([np.nan])
    open_x = np.where(t <= closed, tip[:, 0], np.nan) if after.size else tip[:, 0]
    i_reach = int(np.nanargmax(open_x))
    with np.errstate(invalid="ignore"):
        behind = tip[:, 0] < jaw_length_mm
        gr = np.radians(g)
        along = tip[:, 0] * np.cos(gr) - tip[:, 1] * np.sin(gr)      # jaw frame: x along the jaw
        above = tip[:, 0] * np.sin(gr) + tip[:, 1] * np.cos(gr)      # y dorsal of the jaw line
        on_jaw = (along > 0) & (along < jaw_length_mm)
    return {
        "peak_gape_deg": float(g[i_pk]),
        "peak_gape_time_s": float(t[i_pk]),
        "max_gape_before_opening_deg": float(np.nanmax(np.where(t <= 0, g, -np.inf))),
        "closed_time_s": closed,
        "max_gape_after_closed_deg": float(np.nanmax(later)) if np.isfinite(later).any() else float("nan"),
        "tongue_reach_mm": float(tip[i_reach, 0] - jaw_length_mm),
        "tongue_reach_time_s": float(t[i_reach]),
        "max_tongue_y_mm": float(np.nanmax(tip[:, 1])),
        "max_tongue_y_behind_snout_mm": float(np.max(np.where(behind, tip[:, 1], -np.inf))),
        "min_tongue_y_under_jaw_mm": float(np.min(np.where(on_jaw, above, np.inf))),
    }


def mouth_calibration(time_s: np.ndarray, gape_deg: np.ndarray, tongue_tip_mm: np.ndarray, jaw_length_mm: float,
                      reach_time_s: float, shut_gape_deg: float = SHUT_GAPE_DEG) -> dict:
    """The capture-cycle numbers of a strike on the mouth plant (v2), from frames (NaN gaps allowed).

    A frame has the tongue tip **inside the mouth** when, in the lower jaw's frame, the tip lies
    along the jaw (0 < along-jaw coordinate < ``jaw_length_mm``: behind the jaw tip) and no more
    than :data:`INSIDE_BELOW_JAW_LINE_MM` below its line (not under the jaw), and it is below
    :data:`INSIDE_MAX_Y_MM` in the head frame (under the palate).

    ``shut_time_s``, the first frame after the peak gape with gape <= ``shut_gape_deg`` (NaN if
    none), and ``max_gape_after_shut_deg``, the largest gape from then on; ``retracted_time_s``,
    the first frame after ``reach_time_s`` (the reach frame of :func:`calibration`) with the tip
    inside (NaN if none) and ``retraction_lead_s = shut_time_s - retracted_time_s`` (>= 0: the
    tip was back inside before the mouth shut); ``tip_outside_frames_after_shut``, the number of
    frames from the shutting frame to the end with the tip not inside (gaps skipped; NaN if the
    mouth never shuts), and ``max_tip_x_after_shut_mm``, the largest tip x minus
    ``jaw_length_mm`` then (< 0: behind the jaw tip)."""
    t = np.asarray(time_s, dtype=np.float64)
    g = np.asarray(gape_deg, dtype=np.float64)
    tip = np.asarray(tongue_tip_mm, dtype=np.float64)
    nan = float("nan")
    i_pk = int(np.nanargmax(g))
    with np.errstate(invalid="ignore"):
        gr = np.radians(g)
        along = tip[:, 0] * np.cos(gr) - tip[:, 1] * np.sin(gr)
        above = tip[:, 0] * np.sin(gr) + tip[:, 1] * np.cos(gr)
        inside = (along > 0) & (along < jaw_length_mm) & (above > -INSIDE_BELOW_JAW_LINE_MM) & (tip[:, 1] < INSIDE_MAX_Y_MM)
        seen = np.isfinite(tip).all(axis=1) & np.isfinite(g)
        after = np.flatnonzero((t > t[i_pk]) & (g <= shut_gape_deg))
        back = np.flatnonzero((t > reach_time_s) & inside)
    shut = float(t[after[0]]) if after.size else nan
    retracted = float(t[back[0]]) if back.size else nan
    if after.size:
        tail = slice(int(after[0]), None)
        later = float(np.nanmax(g[tail]))
        outside = float(np.sum(seen[tail] & ~inside[tail]))
        x = tip[tail, 0] - jaw_length_mm
        tip_x = float(np.nanmax(x)) if np.isfinite(x).any() else nan
    else:
        later = outside = tip_x = nan
    return {
        "shut_time_s": shut,
        "max_gape_after_shut_deg": later,
        "retracted_time_s": retracted,
        "retraction_lead_s": shut - retracted,
        "tip_outside_frames_after_shut": outside,
        "max_tip_x_after_shut_mm": tip_x,
    }


def _calibration(p: SynthParams, time_s: np.ndarray, gape_deg: np.ndarray, tongue_tip_mm: np.ndarray,
                 jaw_length_mm: float) -> dict:
    """:func:`calibration`, and for v2 also :func:`mouth_calibration`."""
    c = calibration(time_s, gape_deg, tongue_tip_mm, jaw_length_mm)
    if isinstance(p, SynthParamsV2):
        c.update(mouth_calibration(time_s, gape_deg, tongue_tip_mm, jaw_length_mm, c["tongue_reach_time_s"]))
    return c


def _within(v: float, lo_hi: Sequence) -> bool:
    return bool(np.isfinite(v) and lo_hi[0] <= v <= lo_hi[1])


def _accepts(c: Mapping, p: SynthParams) -> bool:
    """Whether a noise-free draw is a frog-like strike (the stricter internal windows)."""
    if isinstance(p, SynthParamsV2):
        return (_within(c["peak_gape_deg"], p.accept_peak_gape_deg)
                and _within(c["peak_gape_time_s"], p.accept_peak_gape_time_s)
                and _within(c["tongue_reach_mm"], p.accept_tongue_reach_mm)
                and _within(c["shut_time_s"], p.accept_shut_time_s)
                and c["max_gape_after_shut_deg"] <= p.accept_max_gape_after_shut_deg
                and c["retraction_lead_s"] >= p.accept_retraction_lead_s - 1e-9
                and c["tip_outside_frames_after_shut"] == 0
                and c["max_tip_x_after_shut_mm"] <= p.accept_max_tip_x_after_shut_mm
                and c["max_tongue_y_mm"] <= p.accept_max_tongue_y_mm
                and c["max_penetration_mm"] <= p.accept_max_penetration_mm)
    return (_within(c["peak_gape_deg"], p.accept_peak_gape_deg)
            and _within(c["peak_gape_time_s"], p.accept_peak_gape_time_s)
            and _within(c["closed_time_s"], p.accept_closed_time_s)
            and c["max_gape_after_closed_deg"] <= p.accept_max_gape_after_closed_deg
            and _within(c["tongue_reach_mm"], p.accept_tongue_reach_mm)
            and c["max_tongue_y_behind_snout_mm"] < p.skull_margin_mm
            and c["min_tongue_y_under_jaw_mm"] > -p.skull_margin_mm
            and c["max_tongue_y_mm"] <= p.accept_max_tongue_y_mm)


def trial_calibration(trial: Trial, mouth: Optional[bool] = None) -> dict:
    """:func:`calibration` of a trial as recorded (gaps skipped); the resting jaw tip is the mean
    digitized upper-jaw tip x (or, without one, the first digitized lower-jaw tip's distance from
    the joint). With ``mouth`` (default: for v2 trials) also :func:`mouth_calibration`."""
    if trial.upper_jaw_tip_xy_m is not None and np.isfinite(trial.upper_jaw_tip_xy_m[:, 0]).any():
        jaw_len_mm = float(np.nanmean(trial.upper_jaw_tip_xy_m[:, 0])) * 1e3
    else:
        ok = np.isfinite(trial.jaw_tip_xy_m).all(axis=1)
        jaw_len_mm = float(np.hypot(*trial.jaw_tip_xy_m[ok][0])) * 1e3
    c = calibration(trial.time_s, trial.gape_deg, trial.tongue_tip_xy_m * 1e3, jaw_len_mm)
    if mouth is None:
        mouth = trial_windows(trial) is WINDOWS_V2
    if mouth:
        c.update(mouth_calibration(trial.time_s, trial.gape_deg, trial.tongue_tip_xy_m * 1e3, jaw_len_mm,
                                   c["tongue_reach_time_s"]))
    return c


def meets_windows(c: Mapping, windows: Optional[Mapping] = None) -> list:
    """The names of the ``windows`` (default :data:`WINDOWS`, v1's; :data:`WINDOWS_V2` for the
    mouth set, see :func:`trial_windows`) that calibration numbers ``c`` miss (empty: all met)."""
    w = WINDOWS if windows is None else windows
    return [k for k, lo_hi in w.items() if not _within(c[k], lo_hi)]


def calibration_table(trials: Optional[Sequence[Trial]] = None) -> str:
    """A text table of :func:`trial_calibration` for ``trials`` (default: the shipped set,
    :func:`frogtongue.load_trials`), with the drawn peak torques where the provenance has them.
    When every trial is a v2 (mouth plant) trial, the capture-cycle columns of
    :func:`mouth_calibration` replace v1's "shut at"/"max after"."""
    if trials is None:
        from .trial import load_trials

        trials = load_trials()
    trials = list(trials)
    mouth = bool(trials) and all(trial_windows(tr) is WINDOWS_V2 for tr in trials)
    if mouth:
        head = ("id", "mass (g)", "peak gape (deg)", "at (ms)", "reach (mm)", "at (ms)", "tip back inside at (ms)",
                "shut <= 1 deg at (ms)", "max after (deg)", "tip x after shut (mm)", "penetration (mm)",
                "dm peak (dyn cm)", "ampl peak (dyn cm)")
    else:
        head = ("id", "mass (g)", "peak gape (deg)", "at (ms)", "shut at (ms)", "max after (deg)",
                "reach (mm)", "at (ms)", "dm peak (dyn cm)", "ampl peak (dyn cm)")
    rows = []
    for tr in trials:
        c = trial_calibration(tr)
        truth = tr.provenance.get("truth", {})
        drive = truth.get("drive", {})
        dyn = lambda m: f"{drive[m]['torque_n_m'] * 1e7:.0f}" if m in drive else "-"  # noqa: E731
        if mouth:
            pen = truth.get("calibration_noise_free", {}).get("max_penetration_mm")
            rows.append((tr.id, f"{tr.body_mass_g:g}", f"{c['peak_gape_deg']:.1f}", f"{c['peak_gape_time_s'] * 1e3:.1f}",
                         f"{c['tongue_reach_mm']:.1f}", f"{c['tongue_reach_time_s'] * 1e3:.1f}",
                         f"{c['retracted_time_s'] * 1e3:.1f}", f"{c['shut_time_s'] * 1e3:.1f}",
                         f"{c['max_gape_after_shut_deg']:.1f}", f"{c['max_tip_x_after_shut_mm']:.1f}",
                         "-" if pen is None else f"{pen:.3f}", dyn("dm"), dyn("ampl")))
        else:
            rows.append((tr.id, f"{tr.body_mass_g:g}", f"{c['peak_gape_deg']:.1f}", f"{c['peak_gape_time_s'] * 1e3:.1f}",
                         f"{c['closed_time_s'] * 1e3:.1f}", f"{c['max_gape_after_closed_deg']:.1f}",
                         f"{c['tongue_reach_mm']:.1f}", f"{c['tongue_reach_time_s'] * 1e3:.1f}", dyn("dm"), dyn("ampl")))
    widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    fmt = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"  # noqa: E731
    return "\n".join([fmt(head), "|" + "|".join("-" * (w + 2) for w in widths) + "|"] + [fmt(r) for r in rows])


# ------------------------------------------------------------------------------------------------
# EMG
# ------------------------------------------------------------------------------------------------

def _bandpass_fir(p: SynthParams) -> np.ndarray:
    """A Hamming-windowed-sinc band-pass FIR (odd length) scaled to unit energy (sum h² = 1), so
    unit white noise comes out with unit variance."""
    n = int(p.emg_fir_taps)
    if n < 3 or n % 2 == 0:
        raise InputError("emg_fir_taps: must be odd and >= 3", argument="emg_fir_taps")
    lo, hi = (f / p.emg_rate_hz for f in p.emg_band_hz)
    k = np.arange(n) - (n - 1) / 2
    h = 2 * hi * np.sinc(2 * hi * k) - 2 * lo * np.sinc(2 * lo * k)
    h *= np.hamming(n)
    return h / math.sqrt(float(np.sum(h * h)))


def _emg(rng: np.random.Generator, drive: Mapping, nominal_peak: Mapping, electrode: Mapping,
         p: SynthParams) -> tuple:
    """(time_s, {muscle: counts}) of the raw record; volts = counts × LSB."""
    n = int(round((p.emg_end_s - p.emg_start_s) * p.emg_rate_hz))
    t = np.round(p.emg_start_s + np.arange(n) / p.emg_rate_hz, _time_decimals(p.emg_rate_hz))
    h = _bandpass_fir(p)
    lsb = _lsb(p)
    top = 2 ** (p.adc_bits - 1)
    counts = {}
    for m in _EMG_ORDER:
        if m in ("dm", "ampl"):
            env = drive[m]["torque_n_m"] / nominal_peak[m] * _shape(t, drive[m], shift_s=drive["emd_s"][m])
        else:
            env = drive[m]["level"] / nominal_peak[m] * _shape(t, drive[m])
        white = rng.standard_normal(n + h.size - 1)
        mu = np.convolve(white, h, mode="valid")          # unit-variance band-limited noise
        noise = p.emg_noise_v * rng.standard_normal(n)
        hum = p.emg_hum_v * np.sin(2 * np.pi * p.emg_hum_hz * t + 2 * np.pi * rng.random())
        volts = p.emg_gain_v[m] * electrode[m] * env * mu + noise + hum
        counts[m] = np.clip(np.rint(volts / lsb), -top, top - 1).astype(np.int64)
    return t, counts


# ------------------------------------------------------------------------------------------------
# One trial
# ------------------------------------------------------------------------------------------------

def synthesize_trial(trial_id: str, seed: int = DEFAULT_SEED, params: Optional[SynthParams] = None, *,
                     version: Optional[str] = None) -> SynthTrial:
    """Generate one trial in memory (see the module docstring).

    The generator version is that of ``params`` (:class:`SynthParams`: v1, :class:`SynthParamsV2`:
    v2); without ``params``, ``version``'s shipped parameters (default :data:`DEFAULT_VERSION`).

    1. The individual: its preset with a few per cent of variation (stream 1, keyed by the
       individual's id, so its three trials share it).
    2. The drive: burst parameters are drawn (stream 2) and the plant is simulated noise-free until
       a draw meets the acceptance windows of ``params``.
    3. The digitized points: noise is drawn (stream 3) until the noisy trial, as written, meets
       :data:`WINDOWS` (practically always the first draw); the drive is never redrawn for the
       noise, so ``digitizing_noise_mm = 0`` gives the same trial without digitizing noise.
    4. The raw EMG (stream 4).
    """
    p = default_params(version) if params is None else params
    if version is not None and p.VERSION != version:
        raise InputError(f"version: {version!r} does not match the {p.VERSION} parameters given", argument="version")
    spec = VERSIONS[p.VERSION]
    generator = spec["generator"]
    seed = int(seed)
    ind, _k = _parse_id(trial_id)
    plant, ind_factors = _individual(ind, seed, p)
    jaw_len_mm = ind_factors["jaw_length_m"] * 1e3
    t_frames = _frame_times(p)

    rng = _rng(seed, _STREAM_DRIVE, trial_id)
    for attempt in range(1, p.max_attempts + 1):
        drive = _draw_drive(rng, p, ind_factors)
        clean = _simulate(plant, drive, p)
        cal = _calibration(p, t_frames, clean["gape_deg"], clean["tongue_tip_mm"], jaw_len_mm)
        if "max_penetration_mm" in clean:
            cal["max_penetration_mm"] = clean["max_penetration_mm"]
        if _accepts(cal, p):
            break
    else:
        raise InputError(f"params: {trial_id}: no draw met the acceptance windows in {p.max_attempts} attempts",
                         argument="params")

    # Digitized points (mm): independent noise on every coordinate, rounded as written; the gape
    # is computed from the rounded noisy upper- and lower-jaw tips.
    n = t_frames.size
    rng_d = _rng(seed, _STREAM_DIGITIZING, trial_id)
    i_contact = int(np.flatnonzero(t_frames == cal["tongue_reach_time_s"])[0])  # the flip's furthest frame
    exact = {"jaw_tip": clean["jaw_tip_mm"], "tongue_tip": clean["tongue_tip_mm"],
             "upper_jaw_tip": np.tile([jaw_len_mm, 0.0], (n, 1)),
             "prey": np.tile(clean["tongue_tip_mm"][i_contact], (n, 1))}
    for noise_attempt in range(1, p.max_noise_attempts + 1):
        points = {name: np.round(xy + p.digitizing_noise_mm * rng_d.standard_normal((n, 2)), p.position_decimals)
                  for name, xy in exact.items()}
        if getattr(p, "prey_follows_tongue", False):
            # v2: the prey adheres to the tongue pad and rides on the tip (same digitizing noise as
            # the tip's point, drawn independently) until the tip is behind the jaw tip: inside.
            inside = np.flatnonzero((t_frames > t_frames[i_contact]) & (clean["tongue_tip_mm"][:, 0] < jaw_len_mm))
            end = int(inside[0]) if inside.size else n
            points["prey"][i_contact + 1:end] = points["tongue_tip"][i_contact + 1:end] + np.round(
                p.digitizing_noise_mm * rng_d.standard_normal((end - i_contact - 1, 2)), p.position_decimals)
            points["prey"][end:] = np.nan
        else:
            points["prey"][i_contact + 1:] = np.nan  # carried off by the tongue: no longer digitized
        for frame in p.dropped_frames.get(trial_id, ()):
            for xy in points.values():
                xy[int(frame)] = np.nan
        u, j = points["upper_jaw_tip"], points["jaw_tip"]
        gape = np.round(np.degrees(np.arctan2(u[:, 1], u[:, 0]) - np.arctan2(j[:, 1], j[:, 0])), p.gape_decimals)
        recorded = _calibration(p, t_frames, gape, points["tongue_tip"], float(np.nanmean(u[:, 0])))
        if not meets_windows(recorded, spec["windows"]):
            break
    else:
        raise InputError(f"params: {trial_id}: the noisy trial missed WINDOWS {p.max_noise_attempts} times "
                         "(is digitizing_noise_mm too large?)", argument="params")

    # EMG: amplitudes relative to the individual's nominal drive peak (recruitment shows in volts).
    s = ind_factors["torque_mass_scale"]
    st = ind_factors["strength_factor"]
    nominal = {"dm": p.dm_torque_n_m * s * st["dm"], "ampl": p.ampl_torque_n_m * s * st["ampl"],
               "gg": p.gg_level, "hg": p.hg_level}
    t_emg, counts = _emg(_rng(seed, _STREAM_EMG, trial_id), drive, nominal, ind_factors["emg_electrode_factor"], p)
    lsb = _lsb(p)

    truth = {"attempts": attempt, "noise_attempts": noise_attempt, "individual": _plain(ind_factors),
             "drive": _plain(drive), "calibration_noise_free": _plain(cal), "calibration_recorded": _plain(recorded),
             "prey_contact_frame": i_contact}
    provenance = {
        "kind": "synthetic",
        "generator": generator,
        "seed": seed,
        "notes": (f"SYNTHETIC trial, not measured data: generated by {generator} (frogtongue/synth.py, "
                  "docs/data.md) by simulating the scaled preset of this individual, with a few per cent of "
                  "per-individual parameter changes, driven by smooth dm/ampl jaw-torque bursts and gg/hg "
                  "excitation with trial-to-trial jitter; "
                  f"{p.digitizing_noise_mm:g} mm digitizing noise on every point (gape computed from the noisy "
                  "jaw tips); raw EMG synthesized from the burst envelopes. Time 0 is the onset of the opening "
                  "(dm) torque. The prey is placed where the noise-free tongue tip is at maximum reach and is "
                  + ("not digitized after that contact frame. " if p.VERSION == "v1" else
                     "then digitized on the tongue tip it adheres to until the tip is back behind the jaw tip. "
                     f"The plant is the mouth plant ({spec['family']}): bones, tongue-bone contacts and the moving "
                     "hyoid bring the tongue back into the mouth. ")
                  + "[provenance.truth] holds the drawn values. "
                  + ("Regenerate: frogtongue synth --force" if p.VERSION == "v1" else
                     f"Regenerate: frogtongue synth --version {p.VERSION} --force")),
        "parameters": p.to_dict(),
        "truth": truth,
    }
    trial = Trial(
        id=trial_id, species=SPECIES, individual=ind, body_mass_g=spec["individuals"][ind][1],
        frame_rate_hz=p.frame_rate_hz, time_s=t_frames, gape_rad=np.radians(gape),
        jaw_tip_xy_m=points["jaw_tip"] * 1e-3, tongue_tip_xy_m=points["tongue_tip"] * 1e-3,
        upper_jaw_tip_xy_m=points["upper_jaw_tip"] * 1e-3, prey_xy_m=points["prey"] * 1e-3,
        emg={m: counts[m] * lsb for m in _EMG_ORDER}, emg_time_s=t_emg, emg_rate_hz=p.emg_rate_hz,
        emg_kind="raw", provenance=provenance,
    )
    return SynthTrial(trial=trial, truth=truth, attempts=attempt, params=p,
                      written={"gape_deg": gape, "points_mm": points, "counts": counts},
                      clean={"time_s": t_frames, "gape_deg": clean["gape_deg"],
                             "jaw_tip_mm": clean["jaw_tip_mm"], "tongue_tip_mm": clean["tongue_tip_mm"]})


def _lsb(p: SynthParams) -> float:
    """The A/D step (V): full range / 2^bits."""
    return 2.0 * p.adc_range_v / 2 ** p.adc_bits


def _plain(v: Any) -> Any:
    """numpy scalars -> Python numbers, recursively (for TOML)."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


# ------------------------------------------------------------------------------------------------
# Writing
# ------------------------------------------------------------------------------------------------

def _fixed(v: float, decimals: int) -> str:
    return "" if math.isnan(v) else f"{v:.{decimals}f}"


def _lsb_decimals(lsb: float) -> int:
    """The fewest decimals that write the A/D step exactly (2.5 mV: 4), at most 12."""
    return next((d for d in range(13) if float(f"{lsb:.{d}f}") == lsb), 12)


def _counts_str(c: int, lsb: float, decimals: int) -> str:
    """c × lsb in volts with ``decimals`` decimals, trailing zeros stripped ("0" for zero)."""
    s = f"{c * lsb:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if s in ("", "-0") else s


def write_synth_trial(st: SynthTrial, folder: PathLike, *, force: bool = False) -> Path:
    """Write one generated trial as a DESIGN §4 folder in mm/deg (the exact column names of the
    format), then load it back to validate it."""
    tr = st.trial
    p = st.params
    written = st.written
    folder = Path(folder)
    ours = [folder / n for n in (TRIAL_TOML, KINEMATICS_CSV, EMG_CSV)]
    if not force and any(x.exists() for x in ours):
        raise FileExistsError(f"{folder} already holds a trial (use --force / force=True to replace it)")
    folder.mkdir(parents=True, exist_ok=True)

    meta = {"id": tr.id, "species": tr.species, "individual": tr.individual, "body_mass_g": tr.body_mass_g,
            "frame_rate_hz": tr.frame_rate_hz, "emg_rate_hz": tr.emg_rate_hz, "provenance": tr.provenance}
    lines: list = [f"# SYNTHETIC trial made by {VERSIONS[p.VERSION]['generator']} (frogtongue/synth.py, docs/data.md); "
                   "not measured."]
    _toml_table(meta, [], lines)
    (folder / TRIAL_TOML).write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")

    pts = written["points_mm"]
    dp, dg, dt = p.position_decimals, p.gape_decimals, _time_decimals(p.frame_rate_hz)
    header = ["time_s", "gape_deg"]
    cols = [[f"{t:.{dt}f}" for t in tr.time_s], [_fixed(v, dg) for v in written["gape_deg"]]]
    for name in ("jaw_tip", "tongue_tip", "upper_jaw_tip", "prey"):
        for c, axis in (("x", 0), ("y", 1)):
            header.append(f"{name}_{c}_mm")
            cols.append([_fixed(v, dp) for v in pts[name][:, axis]])
    with open(folder / KINEMATICS_CSV, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(",".join(header) + "\n")
        for row in zip(*cols):
            fh.write(",".join(row) + "\n")

    lsb = _lsb(p)
    dv, dt = _lsb_decimals(lsb), _time_decimals(p.emg_rate_hz)
    counts = written["counts"]
    with open(folder / EMG_CSV, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(",".join(["time_s"] + [f"{m}_v" for m in _EMG_ORDER]) + "\n")
        cols = [[f"{t:.{dt}f}" for t in tr.emg_time_s]]
        cols += [[_counts_str(int(c), lsb, dv) for c in counts[m]] for m in _EMG_ORDER]
        for row in zip(*cols):
            fh.write(",".join(row) + "\n")
    load_trial(folder)  # never ship a folder the loader rejects
    return folder


def generate_set(out: Optional[PathLike] = None, *, seed: int = DEFAULT_SEED, force: bool = False,
                 params: Optional[SynthParams] = None, version: Optional[str] = None) -> list:
    """Generate the 9 trials into ``out`` (default: the version's package data folder,
    :func:`frogtongue.trial.reference_folder` of its plant family: ``data/trials`` for v2,
    ``data/trials-mallett-2001`` for v1), one subfolder per id; returns the :class:`SynthTrial`
    objects. The version is that of ``params``, else ``version`` (default :data:`DEFAULT_VERSION`).
    Existing trial files are replaced only with ``force``."""
    p = default_params(version) if params is None else params
    if version is not None and p.VERSION != version:
        raise InputError(f"version: {version!r} does not match the {p.VERSION} parameters given", argument="version")
    root = reference_folder(VERSIONS[p.VERSION]["family"]) if out is None else Path(out)
    if not force:
        for tid in TRIAL_IDS:
            if any((root / tid / n).exists() for n in (TRIAL_TOML, KINEMATICS_CSV, EMG_CSV)):
                raise FileExistsError(f"{root / tid} already holds a trial (use --force to replace the set)")
    made = []
    for tid in TRIAL_IDS:
        st = synthesize_trial(tid, seed, p)
        write_synth_trial(st, root / tid, force=force)
        made.append(st)
    return made
