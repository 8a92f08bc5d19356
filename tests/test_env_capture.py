"""PreyCapture-v0: the contract, adhesion and pull-off, the catch brought into the closed mouth."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import frogtongue
from frogtongue import Plant

ENV_ID = "frogtongue/PreyCapture-v0"


def default_strike_actions(plant: Plant, n_steps: int, dt: float = 1e-3) -> np.ndarray:
    """The preset's default open-loop strike as raw actions, one per control step (each input's
    value at the step's start: torque pulses and excitation bursts are held constant)."""
    d = plant.to_dict()
    jaw = d["strike"]["jaw"]
    t = np.arange(n_steps) * dt
    open_end = jaw["closing_onset_s"]
    close_end = jaw["closing_onset_s"] + jaw["closing_duration_s"]
    tau = np.where((t >= jaw["opening_onset_s"]) & (t < open_end), -jaw["opening_torque_n_m"], 0.0)
    tau = np.where((t >= open_end) & (t < close_end), jaw["closing_torque_n_m"], tau)
    acts = np.zeros((n_steps, 3))
    acts[:, 0] = tau
    for e in d["strike"]["excitation"]:
        col = 1 if e["muscle"] == "gg" else 2
        for b in e["bursts"]:
            acts[:, col] += np.where((t >= b["onset_s"]) & (t < b["offset_s"]), e["scale"] * b["level"], 0.0)
    return acts.astype(np.float32)


def test_passes_the_gymnasium_checker():
    env = gym.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)


def test_passes_the_sb3_checker():
    from stable_baselines3.common.env_checker import check_env as sb3_check

    sb3_check(gym.make(ENV_ID).unwrapped, warn=True)


def test_reward_terms_sum_exactly_and_info_names_the_contact_outputs():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    terms = env.unwrapped.reward_terms
    assert terms == ("reward_distance", "reward_adhesion", "reward_success", "reward_effort", "reward_torque")
    rng = np.random.default_rng(1)
    for _ in range(60):
        _, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert r == sum(info[k] for k in terms)
        for k in ("contact_force_n", "penetration_m", "holding_force_n", "adhered", "prey_home_distance_m"):
            assert k in info
        assert info["penetration_m"] < 2e-4
        if term or trunc:
            break


def test_same_seed_same_episode_and_pickling_round_trips():
    def run(env, seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        out = [obs]
        for _ in range(40):
            obs, r, *_ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            out.append(obs)
        return np.array(out)

    a, b = gym.make(ENV_ID), gym.make(ENV_ID)
    assert np.array_equal(run(a, 5), run(b, 5))
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=2)
    env.step(np.zeros(3, np.float32))
    clone = pickle.loads(pickle.dumps(env))
    act = np.array([0.5, -0.5, -1.0], np.float32)
    assert np.array_equal(env.step(act)[0], clone.step(act)[0])


def test_vector_env_rows_equal_single_envs():
    n = 3
    v = gym.make_vec(ENV_ID, num_envs=n)
    singles = [gym.make(ENV_ID) for _ in range(n)]
    obs, _ = v.reset(seed=11)
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=11 + i)
        assert np.array_equal(o, obs[i])
    rng = np.random.default_rng(4)
    for _ in range(30):
        acts = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        obs, rew, *_ = v.step(acts)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(acts[i])
            assert np.array_equal(o, obs[i]) and r == rew[i]


def test_the_default_strike_catches_a_prey_on_its_path_and_brings_it_into_the_closed_mouth():
    # The preset's own capture cycle, replayed as raw actions, with the prey placed where its
    # tongue tip passes at full reach: the prey adheres, rides back over the symphysis, and the
    # episode ends in success with the mouth shut.
    plant = Plant.preset()
    r = plant.simulate(0.25, start_time_s=0.0, output_rate_hz=1000.0)
    i_reach = int(np.argmax(r.tongue_tip_xy_m[:, 0]))
    prey = tuple(r.tongue_tip_xy_m[i_reach])
    env = gym.make(ENV_ID, action_mode="raw", prey_distance_range_m=(0.02, 0.03), prey_angle_range_rad=(-0.8, 0.3))
    env.reset(seed=0, options={"prey_xy_m": prey, "prey_mass_kg": 1e-5})
    caught = False
    for a in default_strike_actions(plant, 250):
        _, _, term, trunc, info = env.step(a)
        caught = caught or info["adhered"]
        if term or trunc:
            break
    assert caught, "the pad never touched the prey"
    assert info["is_success"], info


def test_a_weak_adhesive_lets_the_prey_tear_off():
    plant = Plant.preset()
    r = plant.simulate(0.25, start_time_s=0.0, output_rate_hz=1000.0)
    prey = tuple(r.tongue_tip_xy_m[int(np.argmax(r.tongue_tip_xy_m[:, 0]))])
    env = gym.make(ENV_ID, action_mode="raw", pull_off_force_n=1e-6, prey_distance_range_m=(0.02, 0.03),
                   prey_angle_range_rad=(-0.8, 0.3))
    env.reset(seed=0, options={"prey_xy_m": prey, "prey_mass_kg": 1e-5})
    adhered = []
    for a in default_strike_actions(plant, 250):
        _, _, term, trunc, info = env.step(a)
        adhered.append(info["adhered"])
        if term or trunc:
            break
    assert not info["is_success"]
    assert sum(adhered) < 5, "with a 1 µN adhesive the prey cannot stay on the pad"


def test_bad_capture_arguments_are_rejected():
    with pytest.raises(frogtongue.ParameterError, match="prey_mass_range_kg"):
        gym.make(ENV_ID, prey_mass_range_kg=(0.001, 0.05))  # heavier than the 30 g frog
    with pytest.raises(frogtongue.InputError, match="mouth"):
        gym.make(ENV_ID, plant="mallett-2001")
    with pytest.raises(frogtongue.InputError, match="pull_off_force_n"):
        gym.make(ENV_ID, pull_off_force_n=-1.0)
    env = gym.make(ENV_ID)
    with pytest.raises(frogtongue.ParameterError, match="prey_mass_kg"):
        env.reset(seed=0, options={"prey_mass_kg": 1.0})
