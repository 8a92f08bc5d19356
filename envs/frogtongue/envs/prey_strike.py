"""``frogtongue/PreyStrike-v0``: strike at a prey placed at a random reachable point."""

from __future__ import annotations

from typing import Any, Optional

from ._core import prey_setup
from .base import FrogtongueEnv

__all__ = ["PreyStrikeEnv"]


class PreyStrikeEnv(FrogtongueEnv):
    """
    ## Description

    The jaw–tongue plant of Mallett et al. (2001) (see ``TongueTrack-v0``) must touch a prey with
    its tongue tip. Each episode places the prey at a random point of an annular sector in front
    of the mouth, centred on the jaw joint (by default 23–29 mm from it, 0–40° below the jaw
    line): a region the plant's own open-loop strikes pass through (``tests/test_env_prey.py``
    replays one into every corner of it). The task goes beyond the paper; it asks for what a
    frog does — open, flip the tongue out on the jaw's momentum, aim it. Physics, observation,
    reward and termination are computed in Rust.

    Units are SI. Frame: head-fixed, origin at the jaw joint, +x anterior, +y dorsal, angles
    counter-clockwise; gape = −(jaw angle); a negative jaw torque opens the mouth.

    ## Action Space

    As ``TongueTrack-v0``: ``Box(-1, 1, (3,), float32)`` (``action_mode="normalized"``) or a box
    in physical units (``action_mode="raw"``):

    | Num | Action         | Min | Max | Raw min  | Raw max | Raw unit |
    |-----|----------------|-----|-----|----------|---------|----------|
    | 0   | jaw torque     | -1  | 1   | -T_max   | T_max   | N·m      |
    | 1   | GG excitation  | -1  | 1   | 0        | e_max   | 1        |
    | 2   | HG excitation  | -1  | 1   | 0        | e_max   | 1        |

    torque = a₀·T_max, excitation = (a + 1)/2 · e_max (``max_excitation``, default 1):
    **−1 is a silent muscle**, 0 is half of e_max,
    so a "passive" controller sends ``[0, -1, -1]``. Actions are clipped to the box, then the
    excitations drive the activation dynamics (nothing bypasses them); NaN raises ``ValueError``
    naming the entry. HG excitation above about 0.05 (action above −0.9) during protraction rips
    the mouth open or stops the tongue flip (DESIGN §2.7).

    ## Observation Space

    ``Box(low, high, (26,), float32)``. Symbols as ``TongueTrack-v0``: ``F`` = the largest
    float32 (no physical bound), ``w`` = ``max_speed_rad_s``, ``Lj`` = jaw length, ``R`` = jaw
    plus tongue length (+1 ppm); ``box`` = the bounding box of the prey sector (±1 nm).

    | Num | Name              | Description                                    | Min     | Max     | Unit           |
    |-----|-------------------|------------------------------------------------|---------|---------|----------------|
    | 0   | q_jaw             | jaw angle from +x (relative joint angle q[0])  | -F      | F       | rad            |
    | 1   | q_tongue1         | tongue segment 1 relative to the jaw           | -F      | F       | rad            |
    | 2   | q_tongue2         | tongue segment 2 relative to segment 1         | -F      | F       | rad            |
    | 3   | q_tongue3         | tongue segment 3 relative to segment 2         | -F      | F       | rad            |
    | 4   | u_jaw             | rate of q[0]                                   | -w      | w       | rad/s          |
    | 5   | u_tongue1         | rate of q[1]                                   | -w      | w       | rad/s          |
    | 6   | u_tongue2         | rate of q[2]                                   | -w      | w       | rad/s          |
    | 7   | u_tongue3         | rate of q[3]                                   | -w      | w       | rad/s          |
    | 8   | activation_gg     | GG activation                                  | 0       | 1       | 1              |
    | 9   | activation_hg     | HG activation                                  | 0       | 1       | 1              |
    | 10  | norm_length_gg    | GG length over its optimal length              | 0       | F       | L/L_opt        |
    | 11  | norm_length_hg    | HG length over its optimal length              | 0       | F       | L/L_opt        |
    | 12  | norm_velocity_gg  | GG shortening velocity over Vmax·L_opt         | -F      | F       | V/(Vmax L_opt) |
    | 13  | norm_velocity_hg  | HG shortening velocity over Vmax·L_opt         | -F      | F       | V/(Vmax L_opt) |
    | 14  | norm_force_gg     | GG force over its maximum isometric force F0   | 0       | F       | F/F0           |
    | 15  | norm_force_hg     | HG force over F0                               | 0       | F       | F/F0           |
    | 16  | gape              | gape angle, −q[0]                              | -F      | F       | rad            |
    | 17  | jaw_tip_x         | lower-jaw tip                                  | -Lj     | Lj      | m              |
    | 18  | jaw_tip_y         | lower-jaw tip                                  | -Lj     | Lj      | m              |
    | 19  | tongue_tip_x      | tongue tip                                     | -R      | R       | m              |
    | 20  | tongue_tip_y      | tongue tip                                     | -R      | R       | m              |
    | 21  | prey_x            | prey position                                  | box     | box     | m              |
    | 22  | prey_y            | prey position                                  | box     | box     | m              |
    | 23  | prey_minus_tip_x  | prey − tongue tip                              | box-R   | box+R   | m              |
    | 24  | prey_minus_tip_y  | prey − tongue tip                              | box-R   | box+R   | m              |
    | 25  | phase             | control steps taken / episode length           | 0       | 1       | t/T            |

    **Soft plants.** A plant with soft segments (``plant="litoria-caerulea-soft"``, or any plant
    with ``axial`` segments) appends, after the last entry above (D = 26 entries), the current
    length of each soft segment and then each one's rate, in segment order (ns = the number of
    soft segments; j = 0..ns−1); a rigid plant's observation is exactly the table above. The tip
    entries move with the segment lengths, and ``R`` (and ``Lj``) count each soft segment at
    ``2·Lmax`` (``Lmax`` = its ``axial.max_length_m``): a longer soft segment counts as divergence.

    | Num        | Name                    | Description                                  | Min     | Max     | Unit           |
    |------------|-------------------------|----------------------------------------------|---------|---------|----------------|
    | D + j      | length_<segment>        | current length of soft segment j             | 0       | 2·Lmax  | m              |
    | D + ns + j | length_rate_<segment>   | its rate of change, lengthening positive     | -F      | F       | m/s            |

    ## Rewards

    reward = ``reward_distance + reward_success + reward_effort + reward_torque``, after the step:

    - ``reward_distance`` = −``distance_weight`` · (tip-to-prey distance / 1 cm) (shaped, linear)
    - ``reward_success`` = ``success_bonus`` on the step the tip touches the prey, else 0
    - ``reward_effort`` = −``effort_weight`` · (e_GG² + e_HG²), applied excitations in [0, 1]
    - ``reward_torque`` = −``torque_weight`` · (torque / T_max)²

    The weighted terms are in ``info`` (Python floats) and sum, left to right, exactly to the
    reward. ``info`` also holds ``distance_m``, ``is_success`` (read by SB3's ``EvalCallback``),
    the applied ``excitation_gg``, ``excitation_hg``, ``jaw_torque_n_m``, ``sim_time_s`` and
    ``diverged``.

    ## Starting State

    The rest posture (mouth closed, tongue on the mouth floor, at rest) at t = 0 s, plus the
    optional ``initial_angle_noise_rad`` / ``initial_rate_noise_rad_s`` noise. Reset draws, from
    the env's RNG: the prey (uniform over the sector's area: radius² uniform in
    ``prey_distance_range_m``², angle uniform in ``prey_angle_range_rad``; or
    ``options={"prey_xy_m": (x, y)}`` inside the sector's bounding box), then the domain
    randomization and posture noise as ``TongueTrack-v0``. The reset ``info`` holds
    ``prey_x_m``, ``prey_y_m`` and ``sim_time_s``.

    A soft plant starts at its segments' reference lengths (``length_m``), at rest; the posture
    noise and the domain randomization are as for a rigid one (``segment_mass_range`` scales a soft
    segment's mass, and its inertia follows).

    ## Episode End

    - Termination: the tongue tip comes within ``contact_radius_m`` of the prey
      (``is_success``), or the plant diverged (custom parameter sets only; the step is undone and
      ``info["diverged"]`` is True).
    - Truncation: after ``episode_duration_s`` (150 steps at the defaults); the phase is in the
      observation. The env ends itself (no ``TimeLimit`` wrapper is registered).
    - A soft plant also diverges when a soft segment grows longer than twice its
      ``axial.max_length_m``.

    ## Arguments

    | Parameter                  | Type                     | Default          | Description |
    |----------------------------|--------------------------|------------------|-------------|
    | plant                      | None, str, Plant, dict   | `None`           | preset name, TOML path, Plant or parameter dict; None: the base preset of `plant_family` |
    | plant_family               | str                      | `"litoria-caerulea"` | presets used when `plant` is None: "litoria-caerulea" (the mouth plant; v1) or "mallett-2001" (the 2001 model; v0) |
    | control_dt_s               | float                    | `0.001`          | control step (s) |
    | physics_substeps           | int                      | `10`             | RK4 substeps per control step |
    | action_mode                | str                      | `"normalized"`   | "normalized" (Box(−1, 1)) or "raw" (N·m and excitation 0..1) |
    | max_jaw_torque_n_m         | float                    | `0.0001`         | T_max: jaw torque at action ±1 and the raw torque bound (N·m) |
    | max_excitation             | (float, float)           | `(1.0, 1.0)`     | e_max of (GG, HG), each in (0, 1]: the excitation at action +1 and the raw bound |
    | episode_duration_s         | float                    | `0.15`           | episode length (s) |
    | distance_weight            | float                    | `1.0`            | weight of the tip-to-prey distance (per cm) |
    | success_bonus              | float                    | `10.0`           | reward on contact |
    | effort_weight              | float                    | `0.01`           | weight of the summed squared excitations |
    | torque_weight              | float                    | `0.01`           | weight of the squared normalized jaw torque |
    | contact_radius_m           | float                    | `0.002`          | tip-to-prey distance that counts as contact (m) |
    | prey_distance_range_m      | (float, float)           | `(0.023, 0.029)` | prey distance from the jaw joint (m) |
    | prey_angle_range_rad       | (float, float)           | `(-0.7, 0.0)`    | prey direction from +x, counter-clockwise (rad) |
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
        plant: Any = None,
        plant_family: str = "litoria-caerulea",
        control_dt_s: float = 0.001,
        physics_substeps: int = 10,
        action_mode: str = "normalized",
        max_jaw_torque_n_m: float = 0.0001,
        max_excitation: tuple = (1.0, 1.0),
        episode_duration_s: float = 0.15,
        distance_weight: float = 1.0,
        success_bonus: float = 10.0,
        effort_weight: float = 0.01,
        torque_weight: float = 0.01,
        contact_radius_m: float = 0.002,
        prey_distance_range_m: tuple = (0.023, 0.029),
        prey_angle_range_rad: tuple = (-0.7, 0.0),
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
            plant=plant, plant_family=plant_family, control_dt_s=control_dt_s, physics_substeps=physics_substeps,
            action_mode=action_mode,
            max_jaw_torque_n_m=max_jaw_torque_n_m, max_excitation=max_excitation, episode_duration_s=episode_duration_s,
            distance_weight=distance_weight, success_bonus=success_bonus, effort_weight=effort_weight,
            torque_weight=torque_weight, contact_radius_m=contact_radius_m,
            prey_distance_range_m=prey_distance_range_m, prey_angle_range_rad=prey_angle_range_rad,
            muscle_strength_range=muscle_strength_range, segment_mass_range=segment_mass_range,
            initial_angle_noise_rad=initial_angle_noise_rad, initial_rate_noise_rad_s=initial_rate_noise_rad_s,
            max_speed_rad_s=max_speed_rad_s,
        )
        super().__init__(prey_setup(kwargs), kwargs, render_mode, render_width, render_height)

    @property
    def prey_xy_m(self) -> tuple:
        """The current episode's prey position (m)."""
        return tuple(self.get_state()["spec"]["prey_xy_m"])
