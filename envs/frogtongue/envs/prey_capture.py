"""``frogtongue/PreyCapture-v0``: catch a prey on the tongue pad and bring it into the closed mouth."""

from __future__ import annotations

from typing import Any, Optional

from ._core import capture_setup
from .base import FrogtongueEnv

__all__ = ["PreyCaptureEnv"]


class PreyCaptureEnv(FrogtongueEnv):
    """
    ## Description

    The whole capture on the plant with a mouth (preset family ``litoria-caerulea``: bone
    contacts, the moving hyoid; docs/model.md §7): open the mouth, flip the tongue out, touch
    the prey with the pad, and bring the prey back into the closed mouth. Each episode places
    the prey at rest at a random point of an annular sector in front of the mouth (by default
    24–27 mm from the jaw joint, 0–30° below the jaw line, where the default strike's tip
    passes). When the tongue tip comes within ``contact_radius_m`` of it the prey **adheres**: a
    perfectly inelastic catch (generalized momentum conserved), after which it rides at the tip
    and loads the last tongue segment with its mass (the default range, 5–20 mg, is what the
    preset's open-loop strike still brings in; a 30 mg prey — a third of the tongue tip's own
    mass — already jams it open, a harder task for learned control). Holding it takes the force
    m·|a_tip − g|; above ``pull_off_force_n`` (default 1.4 × the frog's body weight, the horned
    frog's measured maximum, Kleinteich & Gorb 2014) it tears off and flies on ballistically,
    until the pad touches it again (checked every control step). Physics, prey, observation,
    reward and termination are computed in Rust.

    Units are SI. Frame: head-fixed, origin at the jaw joint, +x anterior, +y dorsal, angles
    counter-clockwise; gape = −(jaw angle); a negative jaw torque opens the mouth.

    ## Action Space

    As ``TongueTrack-v1``: ``Box(-1, 1, (3,), float32)`` (``action_mode="normalized"``) or a box
    in physical units (``action_mode="raw"``):

    | Num | Action         | Min | Max | Raw min  | Raw max | Raw unit |
    |-----|----------------|-----|-----|----------|---------|----------|
    | 0   | jaw torque     | -1  | 1   | -T_max   | T_max   | N·m      |
    | 1   | GG excitation  | -1  | 1   | 0        | e_max   | 1        |
    | 2   | HG excitation  | -1  | 1   | 0        | e_max   | 1        |

    torque = a₀·T_max, excitation = (a + 1)/2 · e_max: **−1 is a silent muscle**, so a
    "passive" controller sends ``[0, -1, -1]``. Actions are clipped to the box, then the
    excitations drive the activation dynamics; NaN raises ``ValueError`` naming the entry.

    ## Observation Space

    ``Box(low, high, (27,), float32)``. ``F`` = the largest float32 (no physical bound), ``w`` =
    ``max_speed_rad_s``, ``Lj`` = jaw length, ``R`` = jaw plus tongue length (+1 ppm). A prey that
    tore off flies on, so its position has no bound.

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
    | 21  | prey_x            | prey position (at the tip while adhered)       | -F      | F       | m              |
    | 22  | prey_y            | prey position                                  | -F      | F       | m              |
    | 23  | prey_minus_tip_x  | prey − tongue tip                              | -F      | F       | m              |
    | 24  | prey_minus_tip_y  | prey − tongue tip                              | -F      | F       | m              |
    | 25  | adhered           | 1 while the prey rides on the pad, else 0      | 0       | 1       | 1              |
    | 26  | phase             | control steps taken / episode length           | 0       | 1       | t/T            |

    **Soft plants.** A plant with soft segments (``plant="litoria-caerulea-soft"``, or any plant
    with ``axial`` segments) appends, after the last entry above (D = 27 entries), the current
    length of each soft segment and then each one's rate, in segment order (ns = the number of
    soft segments; j = 0..ns−1); a rigid plant's observation is exactly the table above. The tip
    entries move with the segment lengths, and ``R`` (and ``Lj``) count each soft segment at
    ``2·Lmax`` (``Lmax`` = its ``axial.max_length_m``): a longer soft segment counts as divergence.
    On a soft last segment an adhered prey rides at its moving tip, a point mass joined to it.

    | Num        | Name                    | Description                                  | Min     | Max     | Unit           |
    |------------|-------------------------|----------------------------------------------|---------|---------|----------------|
    | D + j      | length_<segment>        | current length of soft segment j             | 0       | 2·Lmax  | m              |
    | D + ns + j | length_rate_<segment>   | its rate of change, lengthening positive     | -F      | F       | m/s            |

    ## Rewards

    reward = ``reward_distance + reward_adhesion + reward_success + reward_effort +
    reward_torque``, after the step (``home`` = the resting tongue tip inside the mouth):

    - ``reward_distance`` = −``distance_weight`` · (tip-to-prey distance while the prey is free,
      plus its distance from home) / 1 cm — continuous at the catch, where the first part is 0
    - ``reward_adhesion`` = ``adhesion_bonus`` on the step the prey first adheres, else 0
    - ``reward_success`` = ``success_bonus`` on the step of success, else 0
    - ``reward_effort`` = −``effort_weight`` · (e_GG² + e_HG²), applied excitations in [0, 1]
    - ``reward_torque`` = −``torque_weight`` · (torque / T_max)²

    The weighted terms are in ``info`` and sum, left to right, exactly to the reward. ``info``
    also holds ``distance_m`` (tip to prey), ``prey_home_distance_m``, ``prey_x_m``,
    ``prey_y_m``, ``adhered``, ``holding_force_n`` (0 unless adhered), ``contact_force_n`` (summed
    normal force of the tongue on bone), ``penetration_m`` (deepest capsule penetration into
    bone), ``excitation_gg``, ``excitation_hg``, ``jaw_torque_n_m``, ``gape_rad``, ``sim_time_s``,
    ``is_success`` and ``diverged``.

    ## Starting State

    The rest posture (mouth closed, tongue on the mouth floor, at rest) at t = 0 s, plus the
    optional posture noise. Reset draws, from the env's RNG: the prey position (uniform over the
    sector's area, or ``options={"prey_xy_m": (x, y)}`` inside its bounding box), the prey mass
    (uniform in ``prey_mass_range_kg``, or ``options={"prey_mass_kg": m}``), then the domain
    randomization and posture noise. The reset ``info`` holds ``prey_x_m``, ``prey_y_m``,
    ``prey_mass_kg`` and ``sim_time_s``.

    A soft plant starts at its segments' reference lengths (``length_m``), at rest; the posture
    noise and the domain randomization are as for a rigid one (``segment_mass_range`` scales a soft
    segment's mass, and its inertia follows).

    ## Episode End

    - Termination: success — the prey adhered, the tongue tip (carrying it) behind the lower-jaw
      tip, and the gape at most ``closed_gape_deg``: the prey is inside the closed mouth
      (``is_success``); or the plant diverged (the step is undone, ``info["diverged"]`` True).
    - Truncation: after ``episode_duration_s`` (250 steps at the defaults). The env ends itself.
    - A soft plant also diverges when a soft segment grows longer than twice its
      ``axial.max_length_m``.

    ## Arguments

    | Parameter                  | Type                     | Default          | Description |
    |----------------------------|--------------------------|------------------|-------------|
    | plant                      | None, str, Plant, dict   | `None`           | a plant with a mouth (preset name, TOML path, Plant or dict); None: the base preset of `plant_family` |
    | plant_family               | str                      | `"litoria-caerulea"` | presets used when `plant` is None (the family must have a mouth) |
    | control_dt_s               | float                    | `0.001`          | control step (s) |
    | physics_substeps           | int                      | `10`             | RK4 substeps per control step |
    | action_mode                | str                      | `"normalized"`   | "normalized" (Box(−1, 1)) or "raw" (N·m and excitation 0..1) |
    | max_jaw_torque_n_m         | float                    | `0.0001`         | T_max: jaw torque at action ±1 and the raw torque bound (N·m) |
    | max_excitation             | (float, float)           | `(1.0, 1.0)`     | e_max of (GG, HG), each in (0, 1]: the excitation at action +1 and the raw bound |
    | episode_duration_s         | float                    | `0.25`           | episode length (s) |
    | distance_weight            | float                    | `1.0`            | weight of the reach and carry distances (per cm) |
    | adhesion_bonus             | float                    | `5.0`            | reward when the prey first adheres |
    | success_bonus              | float                    | `20.0`           | reward when the prey is inside the closed mouth |
    | effort_weight              | float                    | `0.01`           | weight of the summed squared excitations |
    | torque_weight              | float                    | `0.01`           | weight of the squared normalized jaw torque |
    | contact_radius_m           | float                    | `0.002`          | tip-to-prey distance at which the prey adheres (m) |
    | prey_distance_range_m      | (float, float)           | `(0.024, 0.027)` | prey distance from the jaw joint (m) |
    | prey_angle_range_rad       | (float, float)           | `(-0.5, 0.0)`    | prey direction from +x, counter-clockwise (rad) |
    | prey_mass_range_kg         | (float, float)           | `(5e-06, 2e-05)` | prey mass, uniform (kg; a 5–20 mg fly); must stay below the frog's mass |
    | pull_off_force_n           | None or float            | `None`           | adhesive pull-off force (N); None: 1.4 × the frog's body weight (Kleinteich & Gorb 2014) |
    | closed_gape_deg            | float                    | `1.0`            | the mouth counts as closed at a gape of at most this (deg) |
    | muscle_strength_range      | (float, float)           | `(1.0, 1.0)`     | domain randomization: each muscle's F0 multiplier, uniform |
    | segment_mass_range         | (float, float)           | `(1.0, 1.0)`     | domain randomization: each segment's mass (and inertia) multiplier, uniform |
    | initial_angle_noise_rad    | float                    | `0.0`            | uniform noise on each initial joint angle (rad) |
    | initial_rate_noise_rad_s   | float                    | `0.0`            | uniform noise on each initial joint rate (rad/s) |
    | max_speed_rad_s            | float                    | `100000.0`       | a joint rate above this counts as divergence |
    | render_mode                | None or str              | `None`           | None or "rgb_array" ("human" through gymnasium.make) |
    | render_width               | int                      | `480`            | frame width (pixels) |
    | render_height              | int                      | `360`            | frame height (pixels) |

    ## Version History

    - v0: initial release, on the plant with a mouth (preset family "litoria-caerulea").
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
        episode_duration_s: float = 0.25,
        distance_weight: float = 1.0,
        adhesion_bonus: float = 5.0,
        success_bonus: float = 20.0,
        effort_weight: float = 0.01,
        torque_weight: float = 0.01,
        contact_radius_m: float = 0.002,
        prey_distance_range_m: tuple = (0.024, 0.027),
        prey_angle_range_rad: tuple = (-0.5, 0.0),
        prey_mass_range_kg: tuple = (5e-06, 2e-05),
        pull_off_force_n: Optional[float] = None,
        closed_gape_deg: float = 1.0,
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
            action_mode=action_mode, max_jaw_torque_n_m=max_jaw_torque_n_m, max_excitation=max_excitation,
            episode_duration_s=episode_duration_s, distance_weight=distance_weight, adhesion_bonus=adhesion_bonus,
            success_bonus=success_bonus, effort_weight=effort_weight, torque_weight=torque_weight,
            contact_radius_m=contact_radius_m, prey_distance_range_m=prey_distance_range_m,
            prey_angle_range_rad=prey_angle_range_rad, prey_mass_range_kg=prey_mass_range_kg,
            pull_off_force_n=pull_off_force_n, closed_gape_deg=closed_gape_deg,
            muscle_strength_range=muscle_strength_range, segment_mass_range=segment_mass_range,
            initial_angle_noise_rad=initial_angle_noise_rad, initial_rate_noise_rad_s=initial_rate_noise_rad_s,
            max_speed_rad_s=max_speed_rad_s,
        )
        super().__init__(capture_setup(kwargs), kwargs, render_mode, render_width, render_height)

    @property
    def prey_xy_m(self) -> tuple:
        """Where the prey is now (m)."""
        return tuple(self.get_state()["prey"]["xy_m"])
