"""``frogtongue/TongueTrack-v0``: track a recorded (or synthetic) strike with the jaw–tongue plant."""

from __future__ import annotations

from typing import Any, Optional

from ._core import track_setup
from .base import FrogtongueEnv

__all__ = ["TongueTrackEnv"]


class TongueTrackEnv(FrogtongueEnv):
    """
    ## Description

    The planar jaw–tongue plant of Mallett et al. (2001) — a lower jaw and three tongue segments
    (Kane's method), genioglossus (GG) and hyoglossus (HG) Hill-type muscles with activation
    dynamics, torque at the jaw joint — must reproduce a reference strike: a trial of the shipped
    synthetic reference set of its plant family (``frogtongue.load_trials(family=...)``, 3 individuals × 3 trials: v1 tracks the mouth plant's set, v0 the 2001 model's) or any trial
    set given as ``trials``. Every control step the agent sets the jaw torque and the neural
    excitation of both muscles; it is scored on how closely the tongue tip, the jaw tip and the
    gape follow the reference at that instant. Each trial is tracked with the plant preset of its
    individual (``L-1``, ``L-2``, ``L-3``) unless ``plant`` is given. The physics (RK4 substeps
    on the episode's absolute time grid), the observation, the reward and the termination are
    computed in Rust.

    Units are SI. Frame: head-fixed, origin at the jaw joint, +x anterior, +y dorsal, angles
    counter-clockwise; gape = −(jaw angle); a negative jaw torque opens the mouth.

    ## Action Space

    ``Box(-1, 1, (3,), float32)`` (``action_mode="normalized"``, the default), or with
    ``action_mode="raw"`` a box in physical units for EMG replay:

    | Num | Action         | Min | Max | Raw min  | Raw max | Raw unit |
    |-----|----------------|-----|-----|----------|---------|----------|
    | 0   | jaw torque     | -1  | 1   | -T_max   | T_max   | N·m      |
    | 1   | GG excitation  | -1  | 1   | 0        | e_max   | 1        |
    | 2   | HG excitation  | -1  | 1   | 0        | e_max   | 1        |

    Normalized actions map linearly: torque = a₀·T_max (``max_jaw_torque_n_m``), excitation =
    (a + 1)/2 · e_max (``max_excitation``, default 1 for both muscles), so **−1 is a silent
    muscle and 0 is half of e_max**: a "passive" or "zero" controller must send ``[0, -1, -1]``,
    not zeros. Actions outside the box are clipped to it
    (both modes), then the excitations drive the activation dynamics dA/dt = (C − A)(k₁C + k₂);
    nothing sets an activation directly. The applied (clipped) values are in ``info``. A NaN
    action raises ``ValueError`` naming the entry. Beware HG: it is ~45× stronger than GG, and
    an HG excitation above about 0.05 (normalized action above −0.9) while the tongue
    protracts rips the mouth open or stops the tongue flip (DESIGN §2.7): ``max_excitation``
    below 1 spends the action range on the excitations a strike uses, and a policy at action 0
    then starts near the EMG levels (``agents/configs`` train the 2001 model with ``(0.4, 0.1)``,
    TongueTrack-v1 with ``(0.4, 0.04)``: its fitted strikes keep HG below 0.015).

    ## Observation Space

    ``Box(low, high, (37,), float32)`` with the default two lookaheads (5 more entries per
    lookahead). Min/Max symbols: ``F`` = the largest float32 (no physical bound; Gymnasium's
    checker warns on infinite bounds, and the observation is always finite), ``w`` =
    ``max_speed_rad_s`` (a faster joint counts as divergence), ``Lj`` = jaw length and ``R`` =
    jaw plus tongue length (the largest over the plants in use, +1 ppm), ``ref_min``/``ref_max``
    = the range of that series over the references. ``env.unwrapped.observation_structure``
    maps names to indices and ``env.unwrapped.obs_dict()`` gives the observation by name.

    | Num | Name                     | Description                                      | Min     | Max     | Unit           |
    |-----|--------------------------|--------------------------------------------------|---------|---------|----------------|
    | 0   | q_jaw                    | jaw angle from +x (relative joint angle q[0])    | -F      | F       | rad            |
    | 1   | q_tongue1                | tongue segment 1 relative to the jaw             | -F      | F       | rad            |
    | 2   | q_tongue2                | tongue segment 2 relative to segment 1           | -F      | F       | rad            |
    | 3   | q_tongue3                | tongue segment 3 relative to segment 2           | -F      | F       | rad            |
    | 4   | u_jaw                    | rate of q[0]                                     | -w      | w       | rad/s          |
    | 5   | u_tongue1                | rate of q[1]                                     | -w      | w       | rad/s          |
    | 6   | u_tongue2                | rate of q[2]                                     | -w      | w       | rad/s          |
    | 7   | u_tongue3                | rate of q[3]                                     | -w      | w       | rad/s          |
    | 8   | activation_gg            | GG activation                                    | 0       | 1       | 1              |
    | 9   | activation_hg            | HG activation                                    | 0       | 1       | 1              |
    | 10  | norm_length_gg           | GG length over its optimal length                | 0       | F       | L/L_opt        |
    | 11  | norm_length_hg           | HG length over its optimal length                | 0       | F       | L/L_opt        |
    | 12  | norm_velocity_gg         | GG shortening velocity over Vmax·L_opt           | -F      | F       | V/(Vmax L_opt) |
    | 13  | norm_velocity_hg         | HG shortening velocity over Vmax·L_opt           | -F      | F       | V/(Vmax L_opt) |
    | 14  | norm_force_gg            | GG force over its maximum isometric force F0     | 0       | F       | F/F0           |
    | 15  | norm_force_hg            | HG force over F0                                 | 0       | F       | F/F0           |
    | 16  | gape                     | gape angle, −q[0]                                | -F      | F       | rad            |
    | 17  | jaw_tip_x                | lower-jaw tip                                    | -Lj     | Lj      | m              |
    | 18  | jaw_tip_y                | lower-jaw tip                                    | -Lj     | Lj      | m              |
    | 19  | tongue_tip_x             | tongue tip                                       | -R      | R       | m              |
    | 20  | tongue_tip_y             | tongue tip                                       | -R      | R       | m              |
    | 21  | target_gape              | reference gape now                               | ref_min | ref_max | rad            |
    | 22  | target_jaw_tip_x         | reference jaw tip now                            | ref_min | ref_max | m              |
    | 23  | target_jaw_tip_y         | reference jaw tip now                            | ref_min | ref_max | m              |
    | 24  | target_tongue_tip_x      | reference tongue tip now                         | ref_min | ref_max | m              |
    | 25  | target_tongue_tip_y      | reference tongue tip now                         | ref_min | ref_max | m              |
    | 26  | target_gape_plus_10      | reference gape 10 control steps ahead            | ref_min | ref_max | rad            |
    | 27  | target_jaw_tip_x_plus_10 | reference jaw tip 10 steps ahead                 | ref_min | ref_max | m              |
    | 28  | target_jaw_tip_y_plus_10 | reference jaw tip 10 steps ahead                 | ref_min | ref_max | m              |
    | 29  | target_tongue_tip_x_plus_10 | reference tongue tip 10 steps ahead           | ref_min | ref_max | m              |
    | 30  | target_tongue_tip_y_plus_10 | reference tongue tip 10 steps ahead           | ref_min | ref_max | m              |
    | 31  | target_gape_plus_20      | reference gape 20 control steps ahead            | ref_min | ref_max | rad            |
    | 32  | target_jaw_tip_x_plus_20 | reference jaw tip 20 steps ahead                 | ref_min | ref_max | m              |
    | 33  | target_jaw_tip_y_plus_20 | reference jaw tip 20 steps ahead                 | ref_min | ref_max | m              |
    | 34  | target_tongue_tip_x_plus_20 | reference tongue tip 20 steps ahead           | ref_min | ref_max | m              |
    | 35  | target_tongue_tip_y_plus_20 | reference tongue tip 20 steps ahead           | ref_min | ref_max | m              |
    | 36  | phase                    | control steps taken / episode length             | 0       | 1       | t/T            |

    **Soft plants.** A plant with soft segments (``plant="litoria-caerulea-soft"``, or any plant
    with ``axial`` segments) appends, after the last entry above (D = 37 entries), the current
    length of each soft segment and then each one's rate, in segment order (ns = the number of
    soft segments; j = 0..ns−1); a rigid plant's observation is exactly the table above. The tip
    entries move with the segment lengths, and ``R`` (and ``Lj``) count each soft segment at
    ``2·Lmax`` (``Lmax`` = its ``axial.max_length_m``): a longer soft segment counts as divergence.

    | Num        | Name                    | Description                                  | Min     | Max     | Unit           |
    |------------|-------------------------|----------------------------------------------|---------|---------|----------------|
    | D + j      | length_<segment>        | current length of soft segment j             | 0       | 2·Lmax  | m              |
    | D + ns + j | length_rate_<segment>   | its rate of change, lengthening positive     | -F      | F       | m/s            |

    Lookaheads beyond the end of the reference repeat its last sample. Velocities are in SI
    units (never multiplied by the time step).

    ## Rewards

    reward = ``reward_tongue + reward_jaw + reward_gape + reward_effort + reward_torque``,
    evaluated after the step against the reference at the new time:

    - ``reward_tongue`` = −``tongue_weight`` · (tongue-tip error / 1 cm)²
    - ``reward_jaw`` = −``jaw_weight`` · (jaw-tip error / 1 cm)²
    - ``reward_gape`` = −``gape_weight`` · (gape error / 1 rad)²
    - ``reward_effort`` = −``effort_weight`` · (e_GG² + e_HG²), applied excitations in [0, 1]
    - ``reward_torque`` = −``torque_weight`` · (torque / T_max)²

    Each term is in ``info`` already weighted (a Python float) and their sum, left to right, is
    exactly the reward. ``info`` also holds ``tongue_tip_error_m``, ``jaw_tip_error_m``,
    ``gape_error_rad`` (tracking errors in physical units), the applied ``excitation_gg``,
    ``excitation_hg`` and ``jaw_torque_n_m``, ``sim_time_s`` and ``diverged``.

    ## Starting State

    The plant's rest posture (mouth closed, tongue folded back on the mouth floor, at rest,
    activations at their floor) at the trial's first frame time, plus the optional noise
    ``initial_angle_noise_rad`` / ``initial_rate_noise_rad_s`` (uniform, each joint, angles then
    clamped into the joint limits). Reset draws, from the env's RNG: the trial (uniformly, or
    ``options={"trial": id_or_index}``), then the domain randomization (``muscle_strength_range``:
    each muscle's F0 multiplier; ``segment_mass_range``: each segment's mass and inertia
    multiplier), then the posture noise. The reset ``info`` holds ``trial_id`` and ``sim_time_s``.

    A soft plant starts at its segments' reference lengths (``length_m``), at rest; the posture
    noise and the domain randomization are as for a rigid one (``segment_mass_range`` scales a soft
    segment's mass, and its inertia follows).

    ## Episode End

    - Truncation: at the end of the reference (its last frame), i.e. after
      ⌊duration / control_dt_s⌋ steps (250 for the shipped trials at 1 ms); the phase is in the
      observation. With ``terminate_at_reference_end=True`` this ends the episode with
      ``terminated`` instead. No ``TimeLimit`` wrapper is registered: the env ends itself.
    - Termination: the plant diverged (a non-finite state or a joint faster than
      ``max_speed_rad_s``; possible only with custom parameter sets). The step that diverges is
      undone — observation and reward come from the last good state — and ``info["diverged"]``
      is True.
    - A soft plant also diverges when a soft segment grows longer than twice its
      ``axial.max_length_m``.

    ## Arguments

    | Parameter                  | Type                     | Default          | Description |
    |----------------------------|--------------------------|------------------|-------------|
    | trials                     | None, path, Trial, list  | `None`           | trials to track; None: the shipped synthetic reference set of `plant_family` (v1: synth v2, mouth plant; v0: synth v1, 2001 model) |
    | plant                      | None, str, Plant, dict   | `None`           | one plant for every trial (preset name, TOML path, Plant, dict); None: each trial's individual preset of `plant_family` |
    | plant_family               | str                      | `"litoria-caerulea"` | presets used when `plant` is None: "litoria-caerulea" (the mouth plant; v1) or "mallett-2001" (the 2001 model; v0) |
    | control_dt_s               | float                    | `0.001`          | control step (s); 1/120 gives the video rate |
    | physics_substeps           | int                      | `10`             | RK4 substeps per control step (0.1 ms each by default) |
    | action_mode                | str                      | `"normalized"`   | "normalized" (Box(−1, 1)) or "raw" (N·m and excitation 0..1) |
    | max_jaw_torque_n_m         | float                    | `0.0001`         | T_max: jaw torque at action ±1 and the raw torque bound (N·m; 1000 dyn·cm) |
    | max_excitation             | (float, float)           | `(1.0, 1.0)`     | e_max of (GG, HG), each in (0, 1]: the excitation at action +1 and the raw bound |
    | tongue_weight              | float                    | `1.0`            | weight of the squared tongue-tip error (per cm²) |
    | jaw_weight                 | float                    | `1.0`            | weight of the squared jaw-tip error (per cm²) |
    | gape_weight                | float                    | `1.0`            | weight of the squared gape error (per rad²) |
    | effort_weight              | float                    | `0.01`           | weight of the summed squared excitations |
    | torque_weight              | float                    | `0.01`           | weight of the squared normalized jaw torque |
    | lookahead_s                | tuple of float           | `(0.01, 0.02)`   | future reference samples in the observation (s; multiples of control_dt_s) |
    | terminate_at_reference_end | bool                     | `False`          | end with terminated instead of truncated at the reference's end |
    | muscle_strength_range      | (float, float)           | `(1.0, 1.0)`     | domain randomization: each muscle's F0 multiplier, uniform |
    | segment_mass_range         | (float, float)           | `(1.0, 1.0)`     | domain randomization: each segment's mass (and inertia) multiplier, uniform |
    | initial_angle_noise_rad    | float                    | `0.0`            | uniform noise on each initial joint angle (rad) |
    | initial_rate_noise_rad_s   | float                    | `0.0`            | uniform noise on each initial joint rate (rad/s) |
    | max_speed_rad_s            | float                    | `100000.0`       | a joint rate above this counts as divergence |
    | render_mode                | None or str              | `None`           | None or "rgb_array" ("human" through gymnasium.make) |
    | render_width               | int                      | `480`            | frame width (pixels) |
    | render_height              | int                      | `360`            | frame height (pixels) |

    ## Version History

    - v1: the plant with the mouth (bone contacts, moving hyoid; preset family "litoria-caerulea").
    - v0: initial release (frogtongue 0.1), on the 2001 model (preset family "mallett-2001").
    """

    def __init__(
        self,
        trials: Any = None,
        plant: Any = None,
        plant_family: str = "litoria-caerulea",
        control_dt_s: float = 0.001,
        physics_substeps: int = 10,
        action_mode: str = "normalized",
        max_jaw_torque_n_m: float = 0.0001,
        max_excitation: tuple = (1.0, 1.0),
        tongue_weight: float = 1.0,
        jaw_weight: float = 1.0,
        gape_weight: float = 1.0,
        effort_weight: float = 0.01,
        torque_weight: float = 0.01,
        lookahead_s: tuple = (0.01, 0.02),
        terminate_at_reference_end: bool = False,
        muscle_strength_range: tuple = (1.0, 1.0),
        segment_mass_range: tuple = (1.0, 1.0),
        initial_angle_noise_rad: float = 0.0,
        initial_rate_noise_rad_s: float = 0.0,
        max_speed_rad_s: float = 100000.0,
        render_mode: Optional[str] = None,
        render_width: int = 480,
        render_height: int = 360,
    ) -> None:
        kwargs = dict(
            trials=trials, plant=plant, plant_family=plant_family, control_dt_s=control_dt_s,
            physics_substeps=physics_substeps,
            action_mode=action_mode, max_jaw_torque_n_m=max_jaw_torque_n_m, max_excitation=max_excitation, tongue_weight=tongue_weight,
            jaw_weight=jaw_weight, gape_weight=gape_weight, effort_weight=effort_weight,
            torque_weight=torque_weight, lookahead_s=tuple(lookahead_s),
            terminate_at_reference_end=terminate_at_reference_end, muscle_strength_range=muscle_strength_range,
            segment_mass_range=segment_mass_range, initial_angle_noise_rad=initial_angle_noise_rad,
            initial_rate_noise_rad_s=initial_rate_noise_rad_s, max_speed_rad_s=max_speed_rad_s,
        )
        super().__init__(track_setup(kwargs), kwargs, render_mode, render_width, render_height)

    @property
    def trial_ids(self) -> list:
        """The ids of the trials this env tracks (``options={"trial": id}`` picks one)."""
        return self._setup.trial_ids

    @property
    def trial(self):
        """The :class:`~frogtongue.Trial` of the current episode."""
        return self._setup.trials[self._driver.trial_of_env[0]]

    def reference(self) -> dict:
        """The current episode's reference on the control grid: ``time_s`` and the five series."""
        import numpy as np

        i = self._driver.trial_of_env[0]
        t0 = self._setup.reference_start_s[i]
        tg = self._setup.reference_targets[i]
        out = {"time_s": t0 + self.control_dt_s * np.arange(len(tg))}
        out.update({k: tg[:, j].copy() for j, k in enumerate(("gape_rad", "jaw_tip_x_m", "jaw_tip_y_m",
                                                               "tongue_tip_x_m", "tongue_tip_y_m"))})
        return out
