# Type stubs of the private native module (checked against the built module by tests).
from typing import Optional, Sequence, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "NativePlant",
    "NativeEnvBatch",
    "_panic_for_tests",
    "emg_butter",
    "emg_butter_sos",
    "emg_filtfilt",
    "emg_sosfiltfilt",
    "emg_process",
    "env_batch_new",
    "fit_open_loop",
    "evaluate_open_loop",
    "__version__",
]
__version__: str

# Test-only: panics inside the binding's guards (tests/test_ffi_safety.py). Not part of the API.
def _panic_for_tests(where_: str) -> None: ...

@final
class NativePlant:
    @staticmethod
    def preset(name: str) -> NativePlant: ...
    @staticmethod
    def from_toml_str(text: str) -> NativePlant: ...
    @staticmethod
    def from_json_str(text: str) -> NativePlant: ...
    @staticmethod
    def preset_names() -> list[str]: ...
    def scaled_to_body_mass(self, body_mass_kg: float, name: str, dynamic: bool) -> NativePlant: ...
    def to_json_str(self) -> str: ...
    def to_toml_str(self) -> str: ...
    @property
    def n_segments(self) -> int: ...
    @property
    def n_muscles(self) -> int: ...
    @property
    def n_soft(self) -> int: ...
    @property
    def n_coordinates(self) -> int: ...
    @property
    def soft_segment_names(self) -> list[str]: ...
    @property
    def segment_names(self) -> list[str]: ...
    @property
    def muscle_names(self) -> list[str]: ...
    def segments(self) -> list[dict[str, object]]: ...
    @property
    def gravity_m_s2(self) -> tuple[float, float]: ...
    @property
    def max_isometric_force_n(self) -> list[float]: ...
    def initial_state(self) -> npt.NDArray[np.float64]: ...
    def mass_matrix(self, q: Sequence[float]) -> npt.NDArray[np.float64]: ...
    def rigid_body_accelerations(
        self, q: Sequence[float], u: Sequence[float], tau: Sequence[float]
    ) -> npt.NDArray[np.float64]: ...
    def time_default_rollouts(
        self, duration_s: float, dt_s: float, output_rate_hz: float, repeats: int
    ) -> list[float]: ...
    def simulate(
        self,
        duration_s: float,
        start_time_s: Optional[float],
        dt_s: float,
        integrator: str,
        rtol: float,
        atol: float,
        output_rate_hz: float,
        max_speed_rad_s: float,
        initial_state: Optional[Sequence[float]],
        pulses: Optional[Sequence[tuple[float, float, Optional[float], bool]]],
        jaw_torque: Optional[npt.NDArray[np.float64]],
        jaw_torque_rate_hz: float,
        jaw_torque_start_s: float,
        exc_kind: Sequence[str],
        exc_value: Sequence[float],
        exc_series: Sequence[Optional[npt.NDArray[np.float64]]],
        exc_rate_hz: Sequence[float],
        exc_start_s: Sequence[float],
        exc_scale: Sequence[Optional[float]],
    ) -> dict[str, npt.NDArray[np.float64]]: ...

# EMG (frogtongue.emg validates the arguments and calls these).
def emg_butter(
    order: int, cutoff_hz: Sequence[float], rate_hz: float, btype: str
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def emg_butter_sos(
    order: int, cutoff_hz: Sequence[float], rate_hz: float, btype: str
) -> npt.NDArray[np.float64]: ...
def emg_filtfilt(
    b: npt.NDArray[np.float64], a: npt.NDArray[np.float64], x: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]: ...
def emg_sosfiltfilt(sos: npt.NDArray[np.float64], x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
def emg_process(
    raw: npt.NDArray[np.float64],
    rate_hz: float,
    band_hz: tuple[float, float],
    band_order: int,
    lowpass_hz: float,
    lowpass_order: int,
    start_s: float,
    baseline_window_s: Optional[tuple[float, float]],
    out_rate_hz: Optional[float],
    allow_silent: bool,
) -> dict[str, object]: ...

# Open-loop fitting (frogtongue.fit builds the arguments).
def fit_open_loop(
    plant: NativePlant,
    time_s: Sequence[float],
    series: Sequence[Sequence[float]],
    exc_start_s: Sequence[float],
    exc_rate_hz: Sequence[float],
    exc_values: Sequence[Sequence[float]],
    lower: Sequence[float],
    upper: Sequence[float],
    population: int,
    generations: int,
    seed: int,
    mutation: float,
    crossover: float,
    dt_s: float,
    closing_duration_s: Optional[float],
    rmse_weight: float,
    weights: Sequence[float],
    progress: Optional[object] = None,
    restarts: int = 1,
    polish_evaluations: int = 0,
    mutation_max: Optional[float] = None,
    strategy: str = "rand1bin",
    polish_members: int = 8,
    polish_strategy: Optional[str] = None,
    polish_runs: int = 1,
    polish_first_stage: int = 0,
    race_generations: int = 0,
    race_keep: int = 0,
    latin_hypercube: bool = False,
) -> dict[str, object]: ...
def evaluate_open_loop(
    plant: NativePlant,
    time_s: Sequence[float],
    series: Sequence[Sequence[float]],
    exc_start_s: Sequence[float],
    exc_rate_hz: Sequence[float],
    exc_values: Sequence[Sequence[float]],
    x: Sequence[float],
    dt_s: float,
    closing_duration_s: Optional[float],
    rmse_weight: float,
    weights: Sequence[float],
) -> dict[str, object]: ...

# Batched environments (frogtongue.envs builds the arguments; see rust/frogtongue-py/src/env.rs).
@final
class NativeEnvBatch:
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_len(self) -> int: ...
    @property
    def control_dt_s(self) -> float: ...
    @property
    def info_names(self) -> list[str]: ...
    @property
    def n_reward_terms(self) -> int: ...
    def obs_layout(self) -> list[tuple[str, str, float, float]]: ...
    @property
    def actions(self) -> npt.NDArray[np.float32]: ...
    @property
    def active(self) -> npt.NDArray[np.bool_]: ...
    @property
    def obs(self) -> npt.NDArray[np.float32]: ...
    @property
    def reward(self) -> npt.NDArray[np.float64]: ...
    @property
    def terminated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def truncated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def info(self) -> npt.NDArray[np.float64]: ...
    def reset(
        self,
        i: int,
        reference: int,
        prey_xy_m: tuple[float, float],
        muscle_strength: Optional[Sequence[float]] = None,
        segment_mass: Optional[Sequence[float]] = None,
        q_offset_rad: Optional[Sequence[float]] = None,
        u_offset_rad_s: Optional[Sequence[float]] = None,
        prey_mass_kg: float = 0.0,
    ) -> None: ...
    def step(self, masked: bool = False) -> None: ...
    def get_state(self, i: int) -> str: ...
    def set_state(self, i: int, state: str) -> None: ...
    def episode_plant(self, i: int) -> NativePlant: ...
    def trajopt(
        self,
        reference: int,
        knots: int,
        lower: Sequence[float],
        upper: Sequence[float],
        population: int,
        generations: int,
        seed: int,
        mutation: float,
        crossover: float,
        restarts: int,
        progress: Optional[object] = None,
        base: Optional[npt.NDArray[np.float32]] = None,
        init_spread: float = 1.0,
    ) -> dict[str, object]: ...
    def geometry(self, i: int) -> dict[str, object]: ...

def env_batch_new(
    plants: Sequence[NativePlant],
    task: str,
    n_envs: int,
    physics_dt_s: float,
    n_substeps: int,
    action_mode: str,
    max_jaw_torque_n_m: float,
    max_excitation: tuple[float, float],
    max_speed_rad_s: float,
    weights: dict[str, float],
    lookahead_steps: Sequence[int],
    terminate_at_end: bool,
    contact_radius_m: float,
    episode_steps: int,
    start_time_s: float,
    prey_box_m: tuple[float, float, float, float],
    references: Sequence[tuple[float, npt.NDArray[np.float64], int]],
    num_threads: Optional[int] = None,
) -> NativeEnvBatch: ...
