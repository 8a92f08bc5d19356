"""TongueTrack-v0: the Gymnasium contract, seeding, state, actions, rewards, episode end."""

import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import frogtongue
from frogtongue.envs import TongueTrackEnv

ENV_ID = "frogtongue/TongueTrack-v0"
PASSIVE = np.array([0.0, -1.0, -1.0], dtype=np.float32)


def rollout(env, actions, seed=None, options=None):
    """(obs list, reward list, term, trunc, info list) of one episode under `actions`."""
    obs, info = env.reset(seed=seed, options=options)
    out = ([obs], [], [], [], [info])
    for a in actions:
        o, r, te, tr, inf = env.step(a)
        for lst, v in zip(out, (o, r, te, tr, inf)):
            lst.append(v)
        if te or tr:
            break
    return out


def same(a, b):
    """Bit-for-bit equality of nested rollout data."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return type(b) is float and np.float64(a).tobytes() == np.float64(b).tobytes()
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def random_actions():
    return np.random.default_rng(4).uniform(-1.3, 1.3, (400, 3)).astype(np.float32)


def test_registered_quietly_on_import_and_registration_is_idempotent():
    code = ("import warnings; warnings.simplefilter('error'); import frogtongue, gymnasium; "
            "frogtongue.envs.register_envs(); import importlib; importlib.reload(frogtongue.envs); "
            "frogtongue.envs.register_envs(); "
            "print(sorted(k for k in gymnasium.registry if k.startswith('frogtongue/')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stderr == ""
    assert out.stdout.strip() == ("['frogtongue/PreyCapture-v0', 'frogtongue/PreyStrike-v0', 'frogtongue/PreyStrike-v1', "
                                  "'frogtongue/TongueTrack-v0', 'frogtongue/TongueTrack-v1']")
    spec = gym.spec(ENV_ID)
    assert spec.vector_entry_point == "frogtongue.envs.vector:TongueTrackVectorEnv"


def test_gymnasium_check_env_passes_without_warnings():
    from gymnasium.utils.env_checker import check_env

    # filterwarnings=error: any checker warning fails the test.
    check_env(gym.make(ENV_ID).unwrapped)


def test_sb3_check_env_passes_without_warnings():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    check_env(gym.make(ENV_ID).unwrapped)


def test_spaces_are_the_documented_float32_boxes():
    env = gym.make(ENV_ID)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (37,)
    assert np.isfinite(env.observation_space.low).all() and np.isfinite(env.observation_space.high).all()
    raw = gym.make(ENV_ID, action_mode="raw", max_jaw_torque_n_m=5e-5)
    assert raw.action_space.low.tolist() == [np.float32(-5e-5), 0.0, 0.0]
    assert raw.action_space.high.tolist() == [np.float32(5e-5), 1.0, 1.0]


def test_same_seed_gives_bit_identical_episodes(random_actions):
    a = rollout(gym.make(ENV_ID), random_actions, seed=123)
    b = rollout(gym.make(ENV_ID), random_actions, seed=123)
    assert same(a, b)
    c = rollout(gym.make(ENV_ID), random_actions, seed=124)
    assert c[4][0]["trial_id"] != a[4][0]["trial_id"] or not same(a, c)


def test_reset_seed_then_reset_is_reproducible(random_actions):
    def two_episodes():
        env = gym.make(ENV_ID, muscle_strength_range=(0.8, 1.2), initial_angle_noise_rad=0.02)
        first = rollout(env, random_actions[:50], seed=9)
        second = rollout(env, random_actions[:50])  # no seed: continues the RNG
        return first, second

    (f1, s1), (f2, s2) = two_episodes(), two_episodes()
    assert same(f1, f2) and same(s1, s2)
    assert not same(f1[0], s1[0])


def test_pickling_mid_episode_continues_identically(random_actions):
    env = gym.make(ENV_ID, segment_mass_range=(0.9, 1.1))
    env.reset(seed=5)
    for a in random_actions[:37]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for a in random_actions[37:120]:
        assert same(env.step(a), clone.step(a))
    # The RNG travels too: the next unseeded episode is the same.
    assert same(rollout(env, random_actions[:30]), rollout(clone, random_actions[:30]))


def test_get_state_set_state_round_trip(random_actions):
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=2)
    for a in random_actions[:60]:
        env.step(a)
    snap = env.get_state()
    obs_here = env.obs_dict()
    branch_a = [env.step(a) for a in random_actions[60:100]]
    obs = env.set_state(snap)
    assert np.array_equal(obs, np.array(list(obs_here.values()), dtype=np.float32))
    branch_b = [env.step(a) for a in random_actions[60:100]]
    assert same(branch_a, branch_b)
    # A fresh env restores the snapshot too (same configuration).
    other = gym.make(ENV_ID).unwrapped
    other.reset(seed=99)
    other.set_state(snap)
    assert same([other.step(a) for a in random_actions[60:100]], branch_a)
    with pytest.raises(ValueError, match="state"):
        bad = dict(snap, y=snap["y"][:-1])
        other.set_state(bad)


@pytest.mark.parametrize("j", [0, 1, 2])
def test_nan_action_raises_value_error_naming_the_index(j):
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    a = PASSIVE.copy()
    a[j] = np.nan
    with pytest.raises(ValueError, match=rf"action\[{j}\]"):
        env.step(a)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(4, np.float32))


def test_out_of_range_actions_are_clipped_exactly():
    big = np.array([[5.0, -7.0, 3.0], [-np.inf, np.inf, -2.0]], dtype=np.float32)
    clipped = np.clip(big, -1.0, 1.0)
    a = rollout(gym.make(ENV_ID), list(big) * 20, seed=1)
    b = rollout(gym.make(ENV_ID), list(clipped) * 20, seed=1)
    assert same(a, b)
    info = b[4][1]
    assert info["excitation_gg"] == 0.0 and info["excitation_hg"] == 1.0
    assert info["jaw_torque_n_m"] == 1e-4
    assert b[4][2]["jaw_torque_n_m"] == -1e-4 and b[4][2]["excitation_gg"] == 1.0


def test_passive_action_sends_the_bottom_of_the_excitation_range():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    _, _, _, _, info = env.step(PASSIVE)
    assert info["excitation_gg"] == 0.0 and info["excitation_hg"] == 0.0 and info["jaw_torque_n_m"] == 0.0
    _, _, _, _, info = env.step(np.zeros(3, np.float32))
    assert info["excitation_gg"] == 0.5 and info["excitation_hg"] == 0.5


def test_max_excitation_rescales_normalized_actions_and_bounds_raw_ones():
    env = gym.make(ENV_ID, max_excitation=(0.4, 0.1))
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.0, 0.0, 1.0], np.float32))
    assert info["excitation_gg"] == 0.2 and info["excitation_hg"] == 0.1
    _, _, _, _, info = env.step(PASSIVE)
    assert info["excitation_gg"] == 0.0 and info["excitation_hg"] == 0.0
    raw = gym.make(ENV_ID, action_mode="raw", max_excitation=(0.4, 0.1))
    assert raw.action_space.high[1:].tolist() == [np.float32(0.4), np.float32(0.1)]
    raw.reset(seed=0)
    _, _, _, _, info = raw.step(np.array([0.0, 0.9, 0.05], np.float32))
    assert info["excitation_gg"] == 0.4 and info["excitation_hg"] == float(np.float32(0.05))
    # The default full range gives the same episode as before the option existed.
    a = rollout(gym.make(ENV_ID), [np.array([0.3, -0.2, -0.9], np.float32)] * 30, seed=3)
    b = rollout(gym.make(ENV_ID, max_excitation=(1.0, 1.0)), [np.array([0.3, -0.2, -0.9], np.float32)] * 30, seed=3)
    assert same(a, b)


def test_reward_is_exactly_the_sum_of_its_weighted_terms(random_actions):
    env = gym.make(ENV_ID, tongue_weight=2.0, jaw_weight=0.5, gape_weight=3.0, effort_weight=0.2,
                   torque_weight=0.3)
    terms = env.unwrapped.reward_terms
    assert terms == ("reward_tongue", "reward_jaw", "reward_gape", "reward_effort", "reward_torque")
    env.reset(seed=3)
    for a in random_actions[:100]:
        _, r, _, _, info = env.step(a)
        assert type(r) is float
        assert all(type(info[k]) is float for k in terms)
        assert sum(info[k] for k in terms) == r
        # The terms are the documented formulas of the physical errors.
        assert info["reward_tongue"] == pytest.approx(-2.0 * (info["tongue_tip_error_m"] / 0.01) ** 2, rel=1e-12)
        assert info["reward_jaw"] == pytest.approx(-0.5 * (info["jaw_tip_error_m"] / 0.01) ** 2, rel=1e-12)
        assert info["reward_gape"] == pytest.approx(-3.0 * info["gape_error_rad"] ** 2, rel=1e-12)
        e = info["excitation_gg"] ** 2 + info["excitation_hg"] ** 2
        assert info["reward_effort"] == pytest.approx(-0.2 * e, rel=1e-12, abs=0)
        assert info["reward_torque"] == pytest.approx(-0.3 * (info["jaw_torque_n_m"] / 1e-4) ** 2, rel=1e-12)
        assert type(info["diverged"]) is bool and info["diverged"] is False


def test_tracking_error_is_measured_against_the_trial_at_the_current_time():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0, options={"trial": "L-1_t2"})
    ref = env.reference()
    trial = env.trial
    assert trial.id == "L-1_t2"
    # The reference on the control grid interpolates the trial's frames (bridging gaps).
    ok = np.isfinite(trial.tongue_tip_xy_m[:, 0])
    assert np.array_equal(ref["tongue_tip_x_m"], np.interp(ref["time_s"], trial.time_s[ok], trial.tongue_tip_xy_m[ok, 0]))
    assert ref["time_s"][0] == trial.time_s[0] and ref["time_s"][-1] == pytest.approx(trial.time_s[-1], abs=1e-9)
    for k in range(1, 80):
        obs, _, _, _, info = env.step(PASSIVE)
        d = env.obs_dict()
        tip = np.array([d["tongue_tip_x"], d["tongue_tip_y"]])
        target = np.array([ref["tongue_tip_x_m"][k], ref["tongue_tip_y_m"][k]])
        assert info["tongue_tip_error_m"] == pytest.approx(np.hypot(*(tip - target)), abs=1e-7)
        assert d["target_tongue_tip_x"] == np.float32(ref["tongue_tip_x_m"][k])
        assert d["target_gape_plus_20"] == np.float32(ref["gape_rad"][min(k + 20, len(ref["gape_rad"]) - 1)])
        assert info["sim_time_s"] == pytest.approx(ref["time_s"][k], abs=1e-12)


def test_episode_truncates_at_the_reference_end_or_terminates_if_asked():
    for terminate in (False, True):
        env = gym.make(ENV_ID, terminate_at_reference_end=terminate)
        obs, info = env.reset(seed=0)
        trial = env.unwrapped.trial
        n = int(np.floor((trial.time_s[-1] - trial.time_s[0]) / 0.001 + 1e-9))
        phase = env.unwrapped.observation_structure["phase"]
        for k in range(1, n + 1):
            obs, r, te, tr, info = env.step(PASSIVE)
            assert obs[phase] == np.float32(k / n)
            if k < n:
                assert not te and not tr
        assert (te, tr) == ((True, False) if terminate else (False, True))


def test_trial_option_and_unknown_options():
    env = gym.make(ENV_ID)
    ids = env.unwrapped.trial_ids
    assert len(ids) == 9
    for k, tid in enumerate(ids):
        assert env.reset(seed=0, options={"trial": tid})[1]["trial_id"] == tid
        assert env.reset(options={"trial": k})[1]["trial_id"] == tid
    with pytest.raises(ValueError, match="unknown trial"):
        env.reset(options={"trial": "nope"})
    with pytest.raises(ValueError, match="unknown keys"):
        env.reset(options={"colour": 1})


def test_each_trial_is_tracked_with_its_individuals_preset():
    env = gym.make(ENV_ID).unwrapped
    for tid in ("L-1_t1", "L-3_t2"):
        env.reset(seed=0, options={"trial": tid})
        # v0 runs the 2001 model's family: L-1 -> mallett-2001-L-1.
        want = frogtongue.family_preset(tid.split("_")[0], "mallett-2001")
        assert env.plant.to_dict() == frogtongue.Plant.preset(want).to_dict()
    env = gym.make(ENV_ID, plant="litoria-caerulea").unwrapped
    env.reset(seed=0, options={"trial": "L-1_t1"})
    assert env.plant.name == "litoria-caerulea"


def test_trials_kwarg_takes_trial_objects_and_folders(tmp_path):
    trials = frogtongue.load_trials()
    env = gym.make(ENV_ID, trials=trials[:2])
    assert env.unwrapped.trial_ids == [trials[0].id, trials[1].id]
    frogtongue.write_trial(trials[4], tmp_path / "one")
    env = gym.make(ENV_ID, trials=tmp_path / "one")
    assert env.unwrapped.trial_ids == [trials[4].id]
    env = gym.make(ENV_ID, trials=tmp_path)
    assert env.unwrapped.trial_ids == [trials[4].id]


def test_raw_held_actions_reproduce_plant_simulate_bit_for_bit():
    # The env steps on the rollout's absolute grid: a held raw action is an open-loop strike
    # with constant inputs, and grid-aligned samples agree exactly.
    tau, c_gg, c_hg = (float(np.float32(v)) for v in (-4e-5, 0.3, 0.02))
    env = gym.make(ENV_ID, action_mode="raw", plant="litoria-caerulea").unwrapped
    env.reset(seed=0, options={"trial": "L-2_t1"})
    t0 = env.trial.time_s[0]
    k_steps = 60
    for _ in range(k_steps):
        env.step(np.array([tau, c_gg, c_hg], np.float32))
    y = np.array(env.get_state()["y"])
    plant = frogtongue.Plant.preset("litoria-caerulea")
    r = plant.simulate((k_steps + 5) * 0.001, pulses=[{"onset_s": t0 - 1.0, "torque_n_m": tau}],
                       excitation={"gg": c_gg, "hg": c_hg}, start_time_s=t0, dt_s=0.001 / 10,
                       output_rate_hz=1000.0)
    assert r.time_s[k_steps] == pytest.approx(t0 + k_steps * 0.001, abs=1e-15)
    assert np.array_equal(r.q[k_steps], y[:4])
    assert np.array_equal(r.u[k_steps], y[4:8])
    assert np.array_equal(r.activation[k_steps], y[8:])


def test_excitation_goes_through_the_activation_dynamics():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    s = env.observation_structure
    a_prev = env.obs_dict()["activation_gg"]
    for _ in range(5):
        obs, *_ = env.step(np.array([0.0, 1.0, -1.0], np.float32))
        a = obs[s["activation_gg"]]
        assert a_prev < a < 1.0  # rises with a finite rate, never jumps to the excitation
        a_prev = a


def test_random_action_fuzzing_never_diverges_at_default_parameters():
    # Uniform, bang-bang and held-extreme actions over every shipped trial's plant.
    env = gym.make_vec(ENV_ID, num_envs=16)
    obs, _ = env.reset(seed=2024)
    space = env.single_observation_space
    rng = np.random.default_rng(7)
    for k in range(250 * 6):
        kind = (k // 250) % 3
        if kind == 0:
            a = rng.uniform(-1, 1, (16, 3))
        elif kind == 1:
            a = rng.choice([-1.0, 1.0], (16, 3))
        elif k % 25 == 0:
            a = rng.choice([-1.0, 1.0], (16, 3))
        obs, r, te, tr, info = env.step(a)
        assert not info["diverged"].any()
        assert np.isfinite(r).all() and not te.any()
        assert all(o in space for o in obs)


def test_custom_diverging_parameters_terminate_with_diverged_flag():
    d = frogtongue.Plant.preset().to_dict()
    d["segment"][3]["mass_kg"] = 1e-12  # far too stiff for the 0.1 ms step
    env = gym.make(ENV_ID, plant=d)
    env.reset(seed=0)
    for _ in range(250):
        obs, r, te, tr, info = env.step(np.array([-1.0, 1.0, 1.0], np.float32))
        assert np.isfinite(obs).all() and np.isfinite(r) and obs in env.observation_space
        if te:
            break
    assert te and not tr and info["diverged"] is True


def test_domain_randomization_changes_the_plant_per_episode():
    env = gym.make(ENV_ID, muscle_strength_range=(0.5, 1.5), segment_mass_range=(0.8, 1.2),
                   plant="litoria-caerulea").unwrapped
    base = frogtongue.Plant.preset()
    forces, masses = set(), set()
    for k in range(4):
        env.reset(seed=k)
        p = env.plant
        f = p.max_isometric_force_n
        assert all(0.5 * base.max_isometric_force_n[m] <= f[m] <= 1.5 * base.max_isometric_force_n[m] for m in f)
        forces.add(f["hg"])
        masses.add(p.segments[0]["mass_kg"])
    assert len(forces) == 4 and len(masses) == 4


def test_initial_posture_noise_stays_inside_the_joint_limits():
    env = gym.make(ENV_ID, initial_angle_noise_rad=0.3, initial_rate_noise_rad_s=2.0).unwrapped
    for k in range(10):
        env.reset(seed=k)
        q = np.array(env.get_state()["y"][:4])
        assert -np.pi / 2 <= q[0] <= 0.0 and -np.pi / 2 <= q[1] <= np.pi and abs(q[2]) <= 0.6


def test_bad_arguments_name_the_argument():
    for kw, match in [({"control_dt_s": 0.0}, "control_dt_s"), ({"physics_substeps": 0}, "physics_substeps"),
                      ({"action_mode": "x"}, "action_mode"), ({"tongue_weight": -1}, "tongue_weight"),
                      ({"lookahead_s": (0.0015,)}, "lookahead_s"), ({"plant": "no-such"}, "plant"),
                      ({"muscle_strength_range": (1.2, 0.8)}, "muscle_strength_range"),
                      ({"max_excitation": (0.5, 0.0)}, r"max_excitation\[1\]"),
                      ({"max_excitation": (1.5, 0.5)}, r"max_excitation\[0\]"),
                      ({"max_excitation": 0.5}, "max_excitation"),
                      ({"render_mode": "human"}, "render_mode")]:
        with pytest.raises(ValueError, match=match):
            TongueTrackEnv(**kw)


def test_step_before_reset_is_an_error():
    with pytest.raises(gym.error.ResetNeeded):
        TongueTrackEnv().step(PASSIVE)
