"""A soft tongue everywhere a plant goes (issue 11, item 5): every env and its vector env on
``litoria-caerulea-soft`` (checkers, observation with the segment lengths and rates, seeded
determinism, pickling, SB3), the pictures at the current lengths with the segments thinned, and
``fit`` on the soft plant."""

import json
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import frogtongue as ft
from frogtongue import animate as an
from frogtongue._bones import Bones
from frogtongue.cli import main
from frogtongue.render import TONGUE

SOFT = "litoria-caerulea-soft"
IDS = ["frogtongue/TongueTrack-v1", "frogtongue/PreyStrike-v1", "frogtongue/PreyCapture-v0"]
SOFT_NAMES = ["tongue1", "tongue2", "tongue3"]
MAX_LENGTH_M = [0.006, 0.0075, 0.0075]


def make(env_id, **kw):
    return gym.make(env_id, plant=SOFT, **kw)


@pytest.mark.parametrize("env_id", IDS)
def test_every_env_passes_the_gymnasium_checker_on_the_soft_plant(env_id):
    env = make(env_id, render_mode="rgb_array", render_width=96, render_height=72)
    check_env(env.unwrapped)


@pytest.mark.parametrize("env_id", IDS)
def test_every_env_passes_the_sb3_checker_on_the_soft_plant(env_id):
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(make(env_id).unwrapped)


@pytest.mark.parametrize("env_id", IDS)
def test_the_observation_appends_the_lengths_and_rates_and_the_rigid_part_keeps_its_layout(env_id):
    soft, rigid = make(env_id).unwrapped, gym.make(env_id).unwrapped
    d = rigid.observation_space.shape[0]
    assert soft.observation_space.shape == (d + 6,)
    names = list(soft.observation_structure)
    assert names[:d] == list(rigid.observation_structure)
    assert names[d:] == [f"length_{s}" for s in SOFT_NAMES] + [f"length_rate_{s}" for s in SOFT_NAMES]
    np.testing.assert_array_equal(soft.observation_space.high[d:d + 3], np.float32(2 * np.array(MAX_LENGTH_M)))
    assert [e[1] for e in soft._driver.obs_layout[d:]] == ["m"] * 3 + ["m/s"] * 3
    soft.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(40):
        obs, *_ = soft.step(rng.uniform(-1, 1, 3).astype(np.float32))
    y = np.array(soft.get_state()["y"])
    np.testing.assert_array_equal(obs[d:], y[10:16].astype(np.float32))
    assert np.any(obs[d + 3:] != 0.0)  # the lengths moved
    assert soft.observation_space.contains(obs)


def test_the_tip_in_the_observation_moves_with_the_segment_lengths():
    env = make("frogtongue/PreyStrike-v1").unwrapped
    env.reset(seed=0)
    st = env.get_state()
    st["y"][:4] = [-0.7, 0.4, 0.0, 0.0]  # mouth open, tongue straight out
    obs0 = env.set_state(st).copy()
    st["y"][10:13] = [1.3 * v for v in st["y"][10:13]]
    obs1 = env.set_state(st)
    ix = env.observation_structure["tongue_tip_x"]
    theta = np.cumsum(st["y"][:4])
    lengths = [0.021] + st["y"][10:13]
    tip = np.sum(np.array(lengths)[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1), axis=0)
    np.testing.assert_allclose(obs1[ix:ix + 2], tip, atol=1e-7)
    assert obs1[ix] - obs0[ix] == pytest.approx(0.3 * 0.014 * np.cos(-0.3), abs=1e-6)


@pytest.mark.parametrize("env_id", IDS)
def test_vector_env_equals_single_envs_and_stays_in_its_space(env_id):
    n, seed = 3, 17
    kw = dict(segment_mass_range=(0.9, 1.1), muscle_strength_range=(0.9, 1.1), initial_angle_noise_rad=0.02,
              initial_rate_noise_rad_s=1.0)
    v = gym.make_vec(env_id, num_envs=n, plant=SOFT, **kw)
    singles = [make(env_id, **kw) for _ in range(n)]
    obs, _ = v.reset(seed=seed)
    for i, e in enumerate(singles):
        assert e.reset(seed=seed + i)[0].tobytes() == obs[i].tobytes()
    rng = np.random.default_rng(2)
    for _ in range(60):
        acts = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        obs, rew, term, trunc, _ = v.step(acts)
        assert v.observation_space.contains(obs)
        for i, e in enumerate(singles):
            o, r, te, tr, _ = e.step(acts[i])
            assert o.tobytes() == obs[i].tobytes() and r == rew[i]
            if te or tr:
                break
        if term.any() or trunc.any():
            break


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episode_and_pickling_round_trips(env_id):
    def run(env, seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        out = [obs]
        for _ in range(30):
            out.append(env.step(rng.uniform(-1, 1, 3).astype(np.float32))[0])
        return np.array(out)

    assert run(make(env_id), 5).tobytes() == run(make(env_id), 5).tobytes()
    env = make(env_id).unwrapped
    env.reset(seed=2)
    for _ in range(10):
        env.step(np.array([-0.8, 0.3, -1.0], np.float32))
    clone = pickle.loads(pickle.dumps(env))
    act = np.array([0.5, -0.5, -1.0], np.float32)
    for _ in range(5):
        assert env.step(act)[0].tobytes() == clone.step(act)[0].tobytes()


def test_sb3_vec_env_on_the_soft_plant():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from frogtongue.sb3 import FrogtongueSB3VecEnv

    env_id = "frogtongue/PreyStrike-v1"
    a = FrogtongueSB3VecEnv(env_id, num_envs=2, plant=SOFT, episode_duration_s=0.03)
    b = DummyVecEnv([lambda: make(env_id, episode_duration_s=0.03) for _ in range(2)])
    assert a.observation_space == b.observation_space
    a.seed(3)
    b.seed(3)
    assert a.reset().tobytes() == b.reset().tobytes()
    rng = np.random.default_rng(0)
    for _ in range(45):  # across an autoreset
        act = rng.uniform(-1, 1, (2, 3)).astype(np.float32)
        oa, ra, da, _ = a.step(act)
        ob, rb, db, _ = b.step(act)
        assert oa.tobytes() == ob.tobytes() and ra.tobytes() == rb.tobytes() and (da == db).all()


def test_a_soft_capture_strike_catches_the_prey_and_the_prey_loads_the_tip():
    """The soft preset's default strike replayed as raw actions catches a prey placed on the
    tip's path; the prey then rides at the (stretching) tip."""
    from test_env_capture import default_strike_actions

    plant = ft.Plant.preset(SOFT)
    r = plant.simulate(0.25, start_time_s=0.0, output_rate_hz=1000.0)
    prey = tuple(r.tongue_tip_xy_m[int(np.argmax(r.tongue_tip_xy_m[:, 0]))])
    env = make("frogtongue/PreyCapture-v0", action_mode="raw", prey_distance_range_m=(0.02, 0.035),
               prey_angle_range_rad=(-0.8, 0.3))
    env.reset(seed=0, options={"prey_xy_m": prey, "prey_mass_kg": 1e-5})
    structure = env.unwrapped.observation_structure
    ix = structure["tongue_tip_x"]
    adhered = 0
    for a in default_strike_actions(plant, 250):
        obs, _, term, trunc, info = env.step(a)
        if info["adhered"]:
            adhered += 1
            assert np.hypot(info["prey_x_m"] - obs[ix], info["prey_y_m"] - obs[ix + 1]) < 1e-6
            loaded = env.unwrapped.plant
            assert loaded.name.endswith("kg prey") and loaded.segments[-1]["mass_kg"] == pytest.approx(8e-5 + 1e-5)
        if term or trunc:
            break
    assert adhered > 0 and not info["diverged"]


@pytest.mark.parametrize("env_id", IDS)
def test_random_and_extreme_actions_never_diverge_the_soft_preset(env_id):
    """16 randomized plants, 600 steps each of random, bang-bang and two held-extreme actions:
    no divergence, every observation inside the space, the lengths near their stops at most."""
    v = gym.make_vec(env_id, num_envs=16, plant=SOFT, initial_angle_noise_rad=0.05, initial_rate_noise_rad_s=2.0,
                     segment_mass_range=(0.8, 1.2), muscle_strength_range=(0.8, 1.2))
    v.reset(seed=0)
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(600):
        mode = (k // 150) % 4
        if mode == 0:
            a = rng.uniform(-1, 1, (16, 3))
        elif mode == 1:
            a = rng.choice([-1.0, 1.0], (16, 3))
        else:
            a = np.tile([-1.0, 1.0, 1.0] if mode == 2 else [1.0, -1.0, 1.0], (16, 1))
        obs, _, _, _, info = v.step(a.astype(np.float32))
        assert not info["diverged"].any() and v.observation_space.contains(obs)
        worst = max(worst, float((obs[:, -6:-3] / np.array(MAX_LENGTH_M)).max()))
    assert worst < 1.2  # far below the divergence bound of 2


def test_trajopt_on_the_soft_plant_returns_the_env_return_of_its_replay():
    from frogtongue import trajopt

    trial = next(t for t in ft.load_trials() if t.id == "L-2_t1")
    env = gym.make("frogtongue/TongueTrack-v1", plant=SOFT, trials=[trial])
    res = trajopt.optimize(env, knots=2, population=6, generations=2, restarts=1, seed=1)
    obs, _ = env.reset(seed=0)
    ret, done, policy = 0.0, False, res.policy()
    while not done:
        obs, r, term, trunc, _ = env.step(policy.predict(obs)[0])
        ret += float(r)
        done = term or trunc
    assert np.isfinite(res.episode_return) and ret == res.episode_return


# -- pictures ------------------------------------------------------------------------------------

def _everted(env, stretch):
    """Set the env's soft plant to the mouth open, the tongue straight out, each segment at
    ``stretch`` times its reference length; the prey well away from the tongue."""
    st = env.get_state()
    st["y"][:4] = [-0.7, 0.4, 0.0, 0.0]
    st["y"][4:8] = [0.0] * 4
    st["y"][10:16] = [stretch * v for v in (0.004, 0.005, 0.005)] + [0.0] * 3
    env.set_state(st)
    return env.render()


def _tongue_pixels(frame, colour, tol=60):
    return np.abs(frame.astype(int) - np.asarray(colour)).sum(axis=2) <= tol


def test_env_frames_draw_the_tongue_at_its_length_and_thinned():
    env = make("frogtongue/PreyStrike-v1", render_mode="rgb_array").unwrapped
    env.reset(seed=0, options={"prey_xy_m": (0.023, 0.0)})
    rest, long = _everted(env, 1.0), _everted(env, 1.3)
    scene = env._driver.scene(0)
    np.testing.assert_allclose(scene["segment_thinning"][1:], 1 / np.sqrt(1.3))
    cols_rest = np.flatnonzero(_tongue_pixels(rest, TONGUE).any(axis=0))
    cols_long = np.flatnonzero(_tongue_pixels(long, TONGUE).any(axis=0))
    px_per_m = 480 / (1.75 * scene["reach_m"])
    # the tip moves out by 30 % of the 14 mm tongue along the tongue's direction (-0.3 rad)
    grown = (cols_long.max() - cols_rest.max()) / px_per_m
    assert grown == pytest.approx(0.3 * 0.014 * np.cos(0.3), abs=0.4e-3)
    # thinner: across the last segment at 3/4 of its length, the tongue's run of pixels shrinks
    # by about 1/sqrt(1.3) of its 3 mm diameter (over the cosine of its 0.3 rad slope)
    def run_at(frame, xy_m):
        x = int((xy_m[0] + 0.45 * scene["reach_m"]) * px_per_m)
        return _tongue_pixels(frame, TONGUE)[:, x].sum()

    def at_three_quarters(stretch):
        th = np.cumsum([-0.7, 0.4])
        p = 0.021 * np.array([np.cos(th[0]), np.sin(th[0])])
        return p + stretch * 0.01075 * np.array([np.cos(th[1]), np.sin(th[1])])

    thin = (run_at(rest, at_three_quarters(1.0)) - run_at(long, at_three_quarters(1.3))) / px_per_m
    assert thin == pytest.approx(0.003 * (1 - 1 / np.sqrt(1.3)) / np.cos(0.3), abs=0.25e-3)


def _stretched_result(plant, stretch):
    """Two samples of a hand-made result: the tongue straight out of the open mouth, at its
    reference lengths and at ``stretch`` times them."""
    theta = np.cumsum([-0.7, 0.4, 0.0, 0.0])
    joints, lengths = [], []
    for lam in (1.0, stretch):
        ls = np.array([0.021, 0.004 * lam, 0.005 * lam, 0.005 * lam])
        steps = ls[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1)
        joints.append(np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]))
        lengths.append(ls[1:])
    arrays = {"time_s": np.array([0.0, 0.01]), "joint_xy_m": np.array(joints), "gape_deg": np.array([40.1, 40.1]),
              "theta_rad": np.array([theta, theta]), "soft_length_m": np.array(lengths)}
    return ft.SimulationResult(arrays, segment_names=plant.segment_names, muscle_names=plant.muscle_names)


def _gif_frames(path):
    from PIL import Image

    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB")))
    return out


def test_animation_draws_the_tongue_at_its_length_and_thinned(tmp_path):
    plant = ft.Plant.preset(SOFT)
    res = _stretched_result(plant, 1.3)
    st = an.segment_stretch(res, plant)
    np.testing.assert_allclose(st[1], [1.0, 1.3, 1.3, 1.3])
    path = tmp_path / "s.gif"
    an.animate(res, path, plant=plant, muscles=False, size_px=(640, 480))
    rest, long = _gif_frames(path)
    colour = tuple(int(an.TONGUE_COLOUR[k:k + 2], 16) for k in (1, 3, 5))
    m_rest, m_long = _tongue_pixels(rest, colour), _tongue_pixels(long, colour)
    cols_rest, cols_long = np.flatnonzero(m_rest.any(axis=0)), np.flatnonzero(m_long.any(axis=0))
    assert cols_long.max() > cols_rest.max() + 10  # the tip moved out
    # the area of the capsules grows about as length × radius = √1.3 (constant volume), not as 1.3
    ratio = m_long.sum() / m_rest.sum()
    assert 1.03 < ratio < 1.15, ratio  # unthinned it would be about 1.25


def test_drawn_muscle_lines_of_the_soft_plant_have_its_muscle_lengths():
    """The attachment points on stretched segments move with the stretch: the polylines give the
    core's muscle path lengths over a soft strike."""
    plant = ft.Plant.preset(SOFT)
    r = plant.simulate(0.12, output_rate_hz=500.0)
    assert np.ptp(r.soft_length_m) > 1e-3
    paths = an.muscle_paths(r, plant)
    for j, m in enumerate(plant.to_dict()["muscle"]):
        length = sum(ins["share"] * np.linalg.norm(np.diff(h, axis=1), axis=2).sum(axis=1)
                     for ins, h in zip(m["insertion"], paths[m["name"]]))
        np.testing.assert_allclose(length, r.muscle_length_m[:, j], rtol=0, atol=1e-12)


def test_the_geometric_contact_of_the_thinned_capsules_agrees_with_the_core():
    plant = ft.Plant.preset(SOFT)
    r = plant.simulate(0.3, output_rate_hz=2000.0)
    bones = Bones.of(plant)
    thin = 1.0 / np.sqrt(an.segment_stretch(r, plant))
    geo = np.array([[bool(h) for h in bones.contacts(r.joint_xy_m[i], thinning=thin[i])] for i in range(r.n_samples)])
    force = r.contact_force_n
    assert (force > 0).any()
    differ = geo != (force > 0)
    assert np.all(r.contact_depth_m[differ] < 1e-7), (differ.sum(), r.contact_depth_m[differ].max(initial=0))


def test_cli_strike_and_animate_on_the_soft_plant(tmp_path, capsys):
    assert main(["strike", "--preset", SOFT, "--out", str(tmp_path), "--duration", "0.1"]) == 0
    assert (tmp_path / "strike.png").stat().st_size > 0
    gif = tmp_path / "a.gif"
    assert main(["animate", "--preset", SOFT, "--out", str(gif), "--frames", "4"]) == 0
    assert len(_gif_frames(gif)) == 4


# -- fit -----------------------------------------------------------------------------------------

def test_fit_on_the_soft_plant_gives_a_finite_fit(tmp_path, capsys):
    out = tmp_path / "fit"
    rc = main(["fit", "L-2_t1", "--preset", SOFT, "--out", str(out), "--population", "6", "--generations", "2",
               "--restarts", "1", "--polish", "0", "--quiet"])
    assert rc == 0
    d = json.loads((out / "fit.json").read_text())
    assert d["settings"]["plant"] == SOFT
    assert np.isfinite(d["score"]) and all(np.isfinite(v) for v in d["r2"].values())
    assert all(np.isfinite(float(v)) for v in d["params"].values())
    fitted = an.fit_from_json(out / "fit.json")
    trial = next(t for t in ft.load_trials() if t.id == "L-2_t1")
    res = an.strike_for_trial(trial, ft.Plant.preset(SOFT), fit=fitted)
    assert "soft_length_m" in res and np.all(np.isfinite(res.soft_length_m))
