"""agents/residual.py: residual PPO on the open-loop EMG fit (the arithmetic, the wrappers, training)."""

import json
import pathlib
import pickle
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

import gymnasium as gym  # noqa: E402

from agents.compare import evaluate_one  # noqa: E402
from agents.openloop import OpenLoopEMGPolicy  # noqa: E402
from agents.residual import (ResidualEnv, ResidualMap, ResidualPolicy, ResidualVecEnv, base_actions,  # noqa: E402
                             cached_fit, parse_spec, raw_bounds)
from agents.train import TRACK, LoadedPolicy, load_config, train, trials_by_id  # noqa: E402

#: A tiny fit (a test of the residual, not of the optimizer); the bases need not be good.
TINY_FIT = {"population": 8, "generations": 2, "restarts": 1, "polish_evaluations": 0}


class _Const:
    """A policy that always sends ``a`` (the residual, in [-1, 1]^3)."""

    env_kwargs: dict = {}

    def __init__(self, a) -> None:
        self.a = np.asarray(a, np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs)
        return (np.broadcast_to(self.a, obs.shape[:-1] + (3,)).copy(), None)


@pytest.fixture(scope="module")
def fit_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("fits")


def test_the_residual_arithmetic():
    low, high = raw_bounds()
    assert low.tolist() == [np.float32(-1e-4), 0.0, 0.0] and high.tolist() == [np.float32(1e-4), 1.0, 1.0]
    base = np.array([[5e-5, 0.3, 0.0], [-9.9e-5, 0.99, 0.02]], np.float32)
    m = ResidualMap({"t": base}, low, high, 0.05, observe_base=True)
    for k in (0, 1):
        assert m.action("t", k, [0.0, 0.0, 0.0]).tobytes() == base[k].tobytes()  # zero residual: the base, to the bit
    # +-1 moves each channel by 5 % of its range (torque 2e-4 N.m wide, excitations 1), then the box clips
    assert np.allclose(m.action("t", 0, [1.0, 1.0, 1.0]), [6e-5, 0.35, 0.05], rtol=1e-6)
    assert np.allclose(m.action("t", 1, [-1.0, 1.0, -1.0]), [-1e-4, 1.0, 0.0], rtol=1e-6)
    assert np.allclose(m.action("t", 0, [7.0, -7.0, 0.0]), m.action("t", 0, [1.0, -1.0, 0.0]))  # residual clipped
    assert m.action("t", 99, [0, 0, 0]).tobytes() == base[1].tobytes()  # past the end: the last base action
    assert np.allclose(m.extra_obs("t", 0), [0.5, -0.4, -1.0])
    assert ResidualMap({"t": base}, low, high, 0.05, observe_base=False).extra_obs("t", 0).size == 0
    with pytest.raises(KeyError, match="no base action sequence for trial 'u'"):
        m.action("u", 0, [0, 0, 0])
    assert parse_spec(None) is None
    assert parse_spec({"scale": 0.1}) == {"scale": [0.1, 0.1, 0.1], "observe_base": False, "fit": parse_spec({})["fit"]}
    assert parse_spec({"scale": [0.01, 0.02, 0.0]})["scale"] == [0.01, 0.02, 0.0]
    for bad in (0.0, [0.1, 0.1], [0.1, 2.0, 0.1], "big", [0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match=r"residual.scale: .* each in \[0, 1\] and not all 0"):
            parse_spec({"scale": bad})
    # one fraction per channel: HG's residual can be kept far smaller than the torque's
    m3 = ResidualMap({"t": base}, low, high, [0.05, 0.01, 0.001], observe_base=False)
    assert np.allclose(m3.action("t", 0, [1.0, 1.0, 1.0]), [6e-5, 0.31, 0.001], rtol=1e-6)
    with pytest.raises(ValueError, match="unknown key"):
        parse_spec({"scale": 0.1, "obs": True})
    with pytest.raises(ValueError, match="residual.fit: unknown setting 'pop'"):
        parse_spec({"scale": 0.1, "fit": {"pop": 3}})


def test_a_cached_fit_replays_the_same_actions(fit_cache):
    tr = trials_by_id(["L-2_t3"])[0]
    first = cached_fit(tr, 1, TINY_FIT, fit_cache)
    assert len(list(pathlib.Path(fit_cache).glob("L-2_t3_s1_*.json"))) == 1
    again = cached_fit(tr, 1, TINY_FIT, fit_cache)  # read back from the JSON file
    assert again.x == first.x and again.settings == first.settings
    fresh = OpenLoopEMGPolicy(cached_fit(tr, 1, TINY_FIT), tr).actions  # no cache: refitted
    assert OpenLoopEMGPolicy(again, tr).actions.tobytes() == fresh.tobytes()


def test_zero_residual_reproduces_the_openloop_row_exactly(fit_cache):
    """The residual policy with a zero residual is the open-loop fit's replay, to the bit: the same
    row of results.csv (agents.compare.evaluate_one) and the same steps through both wrappers."""
    tr = trials_by_id(["L-1_t3"])[0]
    ol = OpenLoopEMGPolicy(cached_fit(tr, 0, TINY_FIT, fit_cache), tr)
    row_ol, ro_ol = evaluate_one("openloop", ol, tr, 0, raw=True)
    for observe in (False, True):
        zero = ResidualPolicy(_Const([0, 0, 0]), ol.actions, 0.05, observe)
        row, ro = evaluate_one("openloop", zero, tr, 0, raw=True)
        assert row == row_ol
        assert ro["inputs"].tobytes() == ro_ol["inputs"].tobytes()
    # a nonzero residual changes the inputs (and so the row)
    row_r, _ = evaluate_one("x", ResidualPolicy(_Const([0.5, 0.0, 0.0]), ol.actions, 0.05, True), tr, 0, raw=True)
    assert row_r["return"] != row_ol["return"]
    # the Gymnasium wrapper and the SB3 VecEnv wrapper step the same plant as the raw env
    low, high = raw_bounds()
    m = ResidualMap({tr.id: ol.actions}, low, high, 0.05, observe_base=True)
    env = ResidualEnv(gym.make(TRACK, trials=[tr], action_mode="raw"), m)
    from frogtongue.sb3 import FrogtongueSB3VecEnv

    venv = ResidualVecEnv(FrogtongueSB3VecEnv(TRACK, num_envs=2, trials=[tr], action_mode="raw"), m)
    venv.seed(0)
    vobs = venv.reset()
    obs, _ = env.reset(seed=0)
    assert env.observation_space.shape == venv.observation_space.shape == (obs.size,) == (37 + 3,)
    assert vobs[0].tobytes() == obs.tobytes()
    ret, vret, n, done = 0.0, np.zeros(2), 0, False
    while not done:
        assert np.array_equal(obs[-3:], m.extra_obs(tr.id, n))
        obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        vobs, vr, vdone, vinfo = venv.step(np.zeros((2, 3), np.float32))
        assert info["jaw_torque_n_m"] == ro_ol["inputs"][n, 0] and info["excitation_hg"] == ro_ol["inputs"][n, 2]
        ret += float(r)
        vret += vr
        n += 1
        done = term or trunc
        assert bool(vdone[0]) == done
        if not done:
            assert vobs[0].tobytes() == obs.tobytes()
    assert ret == row_ol["return"] and n == 250
    assert vinfo[0]["terminal_observation"].tobytes() == obs.tobytes()
    assert np.allclose(vret, ret, rtol=1e-5)  # the VecEnv's rewards are float32
    # after SB3's same-step reset the next episode starts at step 0 of the base again
    assert np.array_equal(vobs[0][-3:], m.extra_obs(tr.id, 0))
    # picklable as the other wrappers: a copy steps the same
    env.reset(seed=0)
    env.step(np.array([0.3, -0.2, 0.1], np.float32))
    twin = pickle.loads(pickle.dumps(env))
    a = np.array([-0.4, 0.5, 0.2], np.float32)
    assert env.step(a)[0].tobytes() == twin.step(a)[0].tobytes()


def test_training_a_residual_policy_saves_its_bases_and_evaluates_on_them(tmp_path, fit_cache):
    from agents.evaluate import evaluate

    cfg = load_config("ppo", TRACK, str(ROOT / "agents" / "configs" / "ablations" / "ppo_residual.yml"))
    assert parse_spec(cfg["residual"]) == {"scale": [0.0025, 0.01, 0.0005], "observe_base": True,
                                           "fit": parse_spec({})["fit"]}
    train("ppo", timesteps=512, seed=0, out=str(tmp_path), train_trials=["L-1_t1", "L-2_t1"],
          eval_trials=["L-1_t3"], checkpoints=False, progress_bar=False, eval_freq=0, config_entry=cfg,
          overrides=dict(n_steps=64, batch_size=64, n_epochs=1), fit_cache=str(fit_cache), residual_fit=TINY_FIT)
    saved = json.loads((tmp_path / "train.json").read_text())
    assert saved["residual"] == {"scale": [0.0025, 0.01, 0.0005], "observe_base": True, "fit": TINY_FIT}
    assert saved["residual_fit_seed"] == 0 and "max_excitation" not in saved["env_kwargs"]
    pol = LoadedPolicy(tmp_path)
    bases = pol.saved_bases()
    want = base_actions(trials_by_id(["L-1_t1", "L-2_t1", "L-1_t3"]), 0, TINY_FIT, fit_cache)
    assert set(bases) == set(want) and all(bases[k].tobytes() == want[k].tobytes() for k in want)
    res = evaluate(tmp_path, episodes=2, seed=0, trials=["L-1_t3"])
    assert res["rows"][0]["return"] == res["rows"][1]["return"]  # deterministic, no randomization
    tr = trials_by_id(["L-1_t3"])[0]
    row, ro = evaluate_one("ppo", pol.on_base(bases["L-1_t3"]), tr, 0, raw=True)
    assert row["return"] == res["rows"][0]["return"]
    # the applied inputs stay within the residual's bound of the base (0.25 %, 1 %, 0.05 % of the range)
    width = np.array([2e-4, 1.0, 1.0])
    assert np.all(np.abs(ro["inputs"] - bases["L-1_t3"]) <= np.array([0.0025, 0.01, 0.0005]) * width + 1e-7)
    with pytest.raises(ValueError, match="residual policy with base actions for"):
        evaluate(tmp_path, episodes=1, trials=["L-3_t3"])
    # the small export carries the held-out trials' bases and acts the same
    from agents.train import export_small

    export_small(tmp_path, tmp_path / "small")
    small = LoadedPolicy(tmp_path / "small")
    assert set(small.saved_bases()) == {"L-1_t3"}
    assert evaluate(tmp_path / "small", episodes=1, seed=0, trials=["L-1_t3"])["rows"][0]["return"] == row["return"]


def test_compare_scores_a_residual_ppo_row_on_the_openloop_rows_fits(tmp_path):
    """agents.compare with a residual PPO config: the policy trains on its training trials' fits and
    is scored on each held-out trial's fit, the one the openloop row replays (the shared fit cache).
    At the ppo row's former protocol, where the residual rows of docs/policies.md were measured (the
    split's six training trials, the final policy)."""
    from agents.compare import main
    from agents.train import TRAIN_TRIALS

    out = tmp_path / "run"
    cfg = str(ROOT / "agents" / "configs" / "ablations" / "ppo_residual_noobs.yml")
    assert main(["--quick", "--seeds", "1", "--controllers", "zero,openloop,ppo", "--prey-controllers", "",
                 "--ppo-config", cfg, "--jobs", "1", "--ppo-eval-freq", "0", "--train-trials", ",".join(TRAIN_TRIALS),
                 "--out", str(out)]) == 0
    data = json.loads((out / "results.json").read_text())
    assert {r["controller"] for r in data["rows"]} == {"zero", "openloop", "ppo"}
    fits = sorted(p.name.split("_s")[0] for p in (out / "fits").glob("*.json"))
    assert fits == sorted(["L-1_t1", "L-1_t2", "L-2_t1", "L-2_t2", "L-3_t1", "L-3_t2", "L-1_t3", "L-2_t3", "L-3_t3"])
    pol = LoadedPolicy(out / "policies" / "ppo_s0")
    assert pol.residual["fit"] == {"population": 8, "generations": 2, "restarts": 1, "polish_evaluations": 0}
    saved = pol.saved_bases()
    ret = {(r["controller"], r["trial"]): r["return"] for r in data["rows"]}
    for tr in trials_by_id(["L-1_t3", "L-2_t3", "L-3_t3"]):
        ol = OpenLoopEMGPolicy(cached_fit(tr, 0, pol.residual["fit"], out / "fits"), tr)
        assert saved[tr.id].tobytes() == ol.actions.tobytes()  # trained beside the very fit it is scored on
        row, _ = evaluate_one("ppo", pol.on_base(ol.actions), tr, 0, raw=True)
        assert row["return"] == ret[("ppo", tr.id)]
        assert evaluate_one("openloop", ol, tr, 0, raw=True)[0]["return"] == ret[("openloop", tr.id)]


def test_residual_ablation_configs_differ_from_ppo_yml_only_where_they_say():
    """Each residual config is ppo.yml's TongueTrack-v1 entry as it was when they were measured
    (``ablations/ppo_v1_former.yml``) with raw actions (no max_excitation), a zero initial residual and
    its ``residual`` entry (``_lr``: and the learning rate, ``_lowstd``: the initial exploration noise):
    the ablation's only axes."""
    base = load_config("ppo", TRACK, str(ROOT / "agents" / "configs" / "ablations" / "ppo_v1_former.yml"))
    want = {"ppo_residual": ([0.0025, 0.01, 0.0005], True), "ppo_residual_noobs": ([0.0025, 0.01, 0.0005], False),
            "ppo_residual_small": ([0.001, 0.005, 0.0002], True), "ppo_residual_s05": ([0.05] * 3, True),
            "ppo_residual_lr": ([0.0025, 0.01, 0.0005], True), "ppo_residual_lowstd": ([0.0025, 0.01, 0.0005], False)}
    for name, (scale, observe) in want.items():
        cfg = load_config("ppo", TRACK, str(ROOT / "agents" / "configs" / "ablations" / f"{name}.yml"))
        spec = parse_spec(cfg.pop("residual"))
        assert spec["scale"] == scale and spec["observe_base"] is observe, name
        assert cfg.pop("callback") == [{"agents.callbacks.InitialAction": {"action": [0.0, 0.0, 0.0]}}], name
        lr = cfg.pop("learning_rate")
        assert lr == (0.0003 if name == "ppo_residual_lr" else base["learning_rate"]), name
        pk = cfg.pop("policy_kwargs")
        assert pk == (base["policy_kwargs"].replace("log_std_init=-1.0", "log_std_init=-2.0")
                      if name == "ppo_residual_lowstd" else base["policy_kwargs"]), name
        assert cfg == {k: v for k, v in base.items()
                       if k not in ("env_kwargs", "callback", "learning_rate", "policy_kwargs")}, name
