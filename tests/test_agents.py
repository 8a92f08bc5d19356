"""agents/: the open-loop EMG policy, a deterministic PPO smoke test, the comparison harness."""

import csv
import json
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

import gymnasium as gym  # noqa: E402

from frogtongue.fit import fit_trial, simulate_fit  # noqa: E402

from agents.compare import _Zero, rollout  # noqa: E402
from agents.openloop import OpenLoopEMGPolicy  # noqa: E402
from agents.train import PREY, TRACK, TRACK_V0, LoadedPolicy, load_config, make_venv, set_initial_action, train, \
    trials_by_id  # noqa: E402


@pytest.mark.parametrize("tid", ["L-1_t3", "L-2_t3"])
def test_openloop_policy_reproduces_simulate(tid):
    # On the 2001 model (TongueTrack-v0 and its v1 set). On the mouth plant the bone contacts
    # amplify the step-hold difference (docs/policies.md measures it), so no such bound holds there.
    tr = trials_by_id([tid], TRACK_V0)[0]
    # A tiny fit of the rand/1/bin DE (the fitter's default before best/1/bin), whose strike moves
    # the tongue > 5 mm on both trials; this test is about the policy, not the optimizer.
    fit = fit_trial(tr, population=12, generations=4, restarts=1, polish_evaluations=0, seed=0, strategy="rand1bin",
                    mutation=0.7, crossover=0.9, progress=False)
    pol = OpenLoopEMGPolicy(fit, tr)
    env = gym.make(TRACK_V0, trials=[tr], action_mode="raw")
    s = env.unwrapped.observation_structure
    obs, info = env.reset(seed=0)
    t, tip, jaw, gape, done = [info["sim_time_s"]], [obs[[s["tongue_tip_x"], s["tongue_tip_y"]]]], \
        [obs[[s["jaw_tip_x"], s["jaw_tip_y"]]]], [obs[s["gape"]]], False
    n = 0
    while not done:
        action, _ = pol.predict(obs)
        assert np.array_equal(action, pol.actions[n])  # the step index is read from the phase
        obs, _, term, trunc, info = env.step(action)
        done = term or trunc
        n += 1
        t.append(info["sim_time_s"])
        tip.append(obs[[s["tongue_tip_x"], s["tongue_tip_y"]]])
        jaw.append(obs[[s["jaw_tip_x"], s["jaw_tip_y"]]])
        gape.append(obs[s["gape"]])
    assert n == pol.n_steps == 250
    sim = simulate_fit(fit, tr)  # the same pulses and scaled C(t), evaluated at every RK4 stage
    assert np.allclose(sim.time_s, np.asarray(t), atol=1e-12)
    # Tolerance: the env holds each input over its 1 ms step (the policy sends the step mean),
    # simulate evaluates it continuously; float32 observations add < 1e-8 m.
    assert np.max(np.abs(np.asarray(tip) - sim.tongue_tip_xy_m)) < 5e-4
    assert np.max(np.abs(np.asarray(jaw) - sim.jaw_tip_xy_m)) < 5e-4
    assert np.max(np.abs(np.asarray(gape) - sim.gape_rad)) < 0.02
    # and the inputs move the plant: the tongue tip travels more than 5 mm
    assert np.ptp(sim.tongue_tip_xy_m[:, 0]) > 0.005


def test_configs_load():
    for algo in ("ppo", "sac"):
        for env_id in (TRACK, PREY, "frogtongue/TongueTrack-v0", "frogtongue/PreyStrike-v0"):
            cfg = load_config(algo, env_id)
            # no device key: RL Zoo passes --device to the algorithm itself (agents.train: cpu)
            assert "device" not in cfg and cfg["normalize"] is True
    # the initial action rides in RL Zoo's own callback format, which agents.train reads
    from agents.train import _env_extras

    base = load_config("ppo", "frogtongue/TongueTrack-v0")
    assert _env_extras(dict(base)) == ({"max_excitation": [0.4, 0.1]}, [0.0, -1.0, -1.0], [])
    assert _env_extras(dict(base, action_init=[0.5, -1.0, -1.0]))[1] == [0.5, -1.0, -1.0]  # our key wins
    with pytest.raises(ValueError, match="callback: agents.train runs only"):
        _env_extras(dict(base, callback=["rl_zoo3.callbacks.ParallelTrainCallback"]))
    # each ablation (docs/policies.md) is ppo.yml minus exactly the keys it names
    dropped = {"ppo_no_action_init": {"callback"}, "ppo_no_max_excitation": {"env_kwargs"},
               "ppo_neither": {"callback", "env_kwargs"}}
    for name, keys in dropped.items():
        cfg = load_config("ppo", "frogtongue/TongueTrack-v0", str(ROOT / "agents" / "configs" / "ablations" / f"{name}.yml"))
        assert set(base) - set(cfg) == keys and all(cfg[k] == base[k] for k in cfg), name
    sac = load_config("sac", "frogtongue/TongueTrack-v0")
    cfg = load_config("sac", "frogtongue/TongueTrack-v0", str(ROOT / "agents" / "configs" / "ablations" / "sac_default_ent_coef.yml"))
    assert set(sac) - set(cfg) == {"ent_coef"} and all(cfg[k] == sac[k] for k in cfg)
    prey = load_config("ppo", "frogtongue/PreyStrike-v0")
    cfg = load_config("ppo", "frogtongue/PreyStrike-v0", str(ROOT / "agents" / "configs" / "ablations" / "ppo_neither.yml"))
    assert set(prey) - set(cfg) == {"callback", "env_kwargs"} and all(cfg[k] == prey[k] for k in cfg)


def test_v1_noise_ablations_differ_from_ppo_yml_only_in_what_their_names_say():
    """``ablations/ppo_v1_*.yml`` (docs/policies.md, "PPO on the mouth plant"): each is ppo.yml's
    TongueTrack-v1 entry with the HG range ``hgNN`` (0.NN; ``hg10``: 0.1), ``stdNN`` the initial
    log std (-N.N), ``lrN`` the learning rate (N e-4; none: 1e-3), ``w128`` 128-unit layers and
    ``ns1k`` 1,000 steps per env and update (batch 500); ``wNNN`` alone NNN-unit layers at the
    default entry; ``linNe-M`` a learning rate decaying linearly from N e-M; ``lookA_B_..`` the
    reference lookaheads A, B, .. ms in the observation (``_restarts``: and training restarts from the
    policy's own failed retractions at :data:`agents.restarts.DEFAULTS`, as ``restarts`` alone); ``dr10`` domain
    randomization (F0 ± 10 %, masses ± 5 %); ``gsde_stdNN`` gSDE at log std -N.N; ``schedAB_CD`` the
    log std annealed from -A.B to -C.D; ``ctrl2ms`` a 2 ms control step in training; ``torqueNN`` the jaw
    torque's reward weight 0.NN in training; ``avgSS_DD`` the
    saved policy an average of the late updates (after 0.SS of the run, decay 0.DD); ``former`` the
    entry before the change."""
    import re

    import yaml

    base = load_config("ppo", TRACK)
    files = sorted((ROOT / "agents" / "configs" / "ablations").glob("ppo_v1_*.yml"))
    assert len(files) >= 10
    for f in files:
        assert list(yaml.safe_load(f.read_text())) == [TRACK], f.name
        cfg = load_config("ppo", TRACK, str(f))
        name = f.stem[len("ppo_v1_"):]
        if name == "former":
            want = dict(base, env_kwargs={"max_excitation": [0.4, 0.1]}, learning_rate=0.001,
                        policy_kwargs=base["policy_kwargs"].replace(_log_std(base), "log_std_init=-1.0"))
            assert cfg == want, f.name
            continue
        look = re.fullmatch(r"look(\d+(?:_\d+)*)(_restarts)?", name)
        if look:  # the observation's reference lookaheads, in ms
            want = dict(base, env_kwargs=dict(base["env_kwargs"], lookahead_s=[int(v) / 1000 for v in look[1].split("_")]))
            if look[2]:
                from agents.restarts import DEFAULTS

                want["own_state_restarts"] = DEFAULTS
            assert cfg == want, f.name
            continue
        if name == "restarts":  # training restarts from the policy's own failed retractions
            from agents.restarts import DEFAULTS

            assert cfg == dict(base, own_state_restarts=DEFAULTS), f.name
            continue
        if name == "dr10":  # domain randomization: F0 x U(0.9, 1.1), segment masses x U(0.95, 1.05)
            want = dict(base, env_kwargs=dict(base["env_kwargs"], muscle_strength_range=[0.9, 1.1],
                                              segment_mass_range=[0.95, 1.05]))
            assert cfg == want, f.name
            continue
        gsde = re.fullmatch(r"gsde_std(\d)(\d)", name)
        if gsde:  # gSDE, the noise weights resampled every 250 steps (one episode), log std -N.N
            pk = base["policy_kwargs"].replace(_log_std(base), f"log_std_init=-{gsde[1]}.{gsde[2]}")
            assert cfg == dict(base, policy_kwargs=pk, use_sde=True, sde_sample_freq=250), f.name
            continue
        sched = re.fullmatch(r"sched(\d)(\d)_(\d)(\d)", name)
        if sched:  # the log std annealed from -A.B to -C.D (agents.callbacks.LogStdSchedule)
            start, end = -float(f"{sched[1]}.{sched[2]}"), -float(f"{sched[3]}.{sched[4]}")
            assert _log_std(base) == f"log_std_init={start}", f.name
            want = dict(base, callback=base["callback"] + [{"agents.callbacks.LogStdSchedule": {"start": start,
                                                                                                "end": end}}])
            assert cfg == want, f.name
            continue
        avg = re.fullmatch(r"avg(\d\d)_(\d\d)", name)
        if avg:  # the saved policy: an EMA (decay 0.DD) of the updates after 0.SS of the run
            want = dict(base, callback=base["callback"] + [{"agents.callbacks.PolicyAverage": {
                "start": int(avg[1]) / 100, "decay": int(avg[2]) / 100}}])
            assert cfg == want, f.name
            continue
        torque = re.fullmatch(r"torque(\d\d)", name)
        if torque:  # in training, the jaw torque's reward weight 0.NN (the env's default 0.01)
            want = dict(base, env_kwargs=dict(base["env_kwargs"], torque_weight=int(torque[1]) / 100))
            assert cfg == want, f.name
            continue
        if name == "ctrl2ms":  # trained at a 2 ms control step (20 substeps of 0.1 ms)
            want = dict(base, env_kwargs=dict(base["env_kwargs"], control_dt_s=0.002, physics_substeps=20))
            assert cfg == want, f.name
            continue
        width = re.fullmatch(r"w(\d+)", name)
        if width:  # N-unit layers for the policy and the value function (64 in ppo.yml)
            n = int(width[1])
            pk = base["policy_kwargs"].replace("pi=[64, 64], vf=[64, 64]", f"pi=[{n}, {n}], vf=[{n}, {n}]")
            assert pk != base["policy_kwargs"] and cfg == dict(base, policy_kwargs=pk), f.name
            continue
        lin = re.fullmatch(r"lin(\d)e-(\d)", name)
        if lin:  # the learning rate decays linearly from N e-M (RL Zoo's lin_ schedule)
            assert cfg == dict(base, learning_rate=f"lin_{float(f'{lin[1]}e-{lin[2]}'):g}"), f.name
            continue
        m = re.fullmatch(r"hg(\d\d)_std(\d+)(?:_lr(\d))?(_w128)?(_ns1k)?", name)
        assert m, f.name
        hg = 0.1 if m[1] == "10" else int(m[1]) / 100
        std = -float(m[2][0] + "." + (m[2][1:] or "0"))
        pk = base["policy_kwargs"].replace(_log_std(base), f"log_std_init={std}")
        if m[4]:
            pk = pk.replace("pi=[64, 64], vf=[64, 64]", "pi=[128, 128], vf=[128, 128]")
        want = dict(base, env_kwargs={"max_excitation": [0.4, hg]}, policy_kwargs=pk,
                    learning_rate=float(f"{m[3]}e-4") if m[3] else 0.001)
        if m[5]:
            want.update(n_steps=1000, batch_size=500)
        assert cfg == want, f.name


def test_sac_v1_former_is_sac_yml_but_for_hg_range_and_budget():
    """``ablations/sac_v1_former.yml``: sac.yml's TongueTrack-v1 entry before HG's range was narrowed
    to [0, 0.04] and its budget raised to 100,000 env steps (docs/policies.md, "SAC: what was tried")."""
    base = load_config("sac", TRACK)
    cfg = load_config("sac", TRACK, str(ROOT / "agents" / "configs" / "ablations" / "sac_v1_former.yml"))
    assert base["env_kwargs"] == {"max_excitation": [0.4, 0.04]} and base["n_timesteps"] == 100_000
    assert cfg == dict(base, env_kwargs={"max_excitation": [0.4, 0.1]}, n_timesteps=40_000)


def _log_std(cfg: dict) -> str:
    import re

    return re.search(r"log_std_init=-?[\d.]+", cfg["policy_kwargs"])[0]


@pytest.mark.parametrize("algo", ["ppo", "sac", "sac_gsde", "tqc", "crossq"])
def test_action_init_makes_the_untrained_policy_send_that_action(algo):
    if algo in ("tqc", "crossq"):
        pytest.importorskip("sb3_contrib")
    from agents.train import algo_class

    venv = make_venv("frogtongue/TongueTrack-v0", 2, 0, ["L-1_t1"], normalize=False)
    kw = {"use_sde": True} if algo == "sac_gsde" else {}
    model = algo_class(algo.split("_")[0])("MlpPolicy", venv, seed=0, device="cpu", **kw)
    target = np.array([0.3, -1.0, -1.0], np.float32)
    set_initial_action(model, target)
    want = target if algo == "ppo" else np.tanh(np.arctanh(np.clip(target, -0.95, 0.95)))  # SAC: tanh squash
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, 3.0, (64,) + venv.observation_space.shape).astype(np.float32)
    act, _ = model.predict(obs, deterministic=True)
    assert np.max(np.abs(act - want)) < 0.05, act[:3]
    # without it SB3 starts near 0: half of each muscle's excitation range
    fresh = algo_class(algo.split("_")[0])("MlpPolicy", venv, seed=0, device="cpu", **kw)
    assert np.max(np.abs(fresh.predict(obs, deterministic=True)[0][:, 1:] - want[1:])) > 0.3
    with pytest.raises(ValueError, match="action_init"):
        set_initial_action(model, [0.0, -1.0])
    venv.close()


def test_training_saves_env_kwargs_and_evaluation_applies_only_the_action_mapping(tmp_path):
    tr = trials_by_id(["L-1_t1"])[0]
    train("ppo", timesteps=500, seed=0, out=str(tmp_path), train_trials=["L-1_t1"], eval_trials=["L-1_t1"],
                 checkpoints=False, progress_bar=False, eval_freq=0,
                 overrides=dict(n_steps=64, batch_size=64, n_epochs=1, action_init=[0.0, 0.0, 1.0],
                                env_kwargs={"max_excitation": (0.3, 0.05), "muscle_strength_range": (0.5, 0.6),
                                            "lookahead_s": (0.005, 0.01, 0.03)}))
    saved = json.loads((tmp_path / "train.json").read_text())
    assert saved["env_kwargs"]["max_excitation"] == [0.3, 0.05] and saved["action_init"] == [0.0, 0.0, 1.0]
    pol = LoadedPolicy(tmp_path)
    assert pol.model.observation_space.shape == (42,)  # three lookaheads: evaluation must build the same
    ro = rollout(pol, tr, seed=0)
    assert np.all(ro["inputs"][:, 1] <= 0.3) and np.all(ro["inputs"][:, 2] <= 0.05)
    assert np.max(ro["inputs"][:, 2]) > 0.04  # the policy still asks for (nearly) all of HG's range
    # the randomization it trained with is not applied at evaluation: same plant as any controller
    import gymnasium as gym

    env = gym.make(TRACK, trials=[tr], max_excitation=(0.3, 0.05), lookahead_s=(0.005, 0.01, 0.03))
    obs, _ = env.reset(seed=0)
    assert sum(episode_rewards(pol, env, obs)) == ro["return"]
    with pytest.raises(ValueError, match="action_init"):
        train("ppo", timesteps=64, out=str(tmp_path / "bad"), checkpoints=False, progress_bar=False, eval_freq=0,
              overrides=dict(n_steps=64, batch_size=64, action_init=[0.0, -2.0, -1.0]))


def test_lin_schedules_are_rl_zoos_and_survive_save_and_load(tmp_path):
    """``lin_<value>`` for learning_rate / clip_range (RL Zoo's linear schedule): value times the
    progress remaining; a malformed string names its key; a model trained with one saves, records
    the schedule in train.json and loads again."""
    from agents.train import LinearSchedule, _hyper

    *_, hyper = _hyper({"learning_rate": "lin_0.001", "clip_range": "lin_0.2", "n_epochs": 3})
    lr, clip = hyper["learning_rate"], hyper["clip_range"]
    assert isinstance(lr, LinearSchedule) and isinstance(clip, LinearSchedule) and hyper["n_epochs"] == 3
    assert (lr(1.0), lr(0.25), lr(0.0)) == (0.001, 0.00025, 0.0) and clip(0.5) == 0.1
    with pytest.raises(ValueError, match="learning_rate.*lin_x"):
        _hyper({"learning_rate": "lin_x"})
    with pytest.raises(ValueError, match="clip_range.*const_0.2"):
        _hyper({"clip_range": "const_0.2"})
    assert _hyper({"learning_rate": "1e-3"})[-1]["learning_rate"] == 0.001  # PyYAML's reading of 1e-3
    train("ppo", timesteps=128, seed=0, out=str(tmp_path), train_trials=["L-1_t1"], eval_trials=["L-1_t1"],
          checkpoints=False, progress_bar=False, eval_freq=0,
          overrides=dict(n_steps=64, batch_size=64, n_epochs=1, learning_rate="lin_0.001"))
    saved = json.loads((tmp_path / "train.json").read_text())
    assert saved["hyperparameters"]["learning_rate"] == "lin_0.001"
    pol = LoadedPolicy(tmp_path)
    assert isinstance(pol.model.learning_rate, LinearSchedule) and pol.model.learning_rate.initial == 0.001
    action, _ = pol.predict(np.zeros(pol.model.observation_space.shape, np.float32), deterministic=True)
    assert np.all(np.isfinite(action))


def test_log_std_schedule_sets_the_noise_before_every_rollout_and_is_recorded(tmp_path, monkeypatch):
    """``agents.callbacks.LogStdSchedule`` (a config's RL-Zoo ``callback`` item): PPO's log std is
    taken out of the optimization and set to start + (end - start) * (timesteps done / total) before
    each rollout; train.json records it; a bad item or a gSDE policy is refused."""
    import torch

    from agents.callbacks import LogStdSchedule
    from agents.train import _env_extras

    entry = load_config("ppo", TRACK)
    entry["callback"] = entry["callback"] + [{"agents.callbacks.LogStdSchedule": {"start": -1.5, "end": -3.5}}]
    _, init, made = _env_extras(dict(entry))
    assert init == [0.0, -1.0, -1.0] and [type(c) for c in made] == [LogStdSchedule]
    assert made[0].kwargs == {"start": -1.5, "end": -3.5}
    with pytest.raises(TypeError):
        _env_extras(dict(entry, callback=[{"agents.callbacks.LogStdSchedule": {"start": -1.5}}]))
    with pytest.raises(ValueError, match="finite"):
        LogStdSchedule(start=float("nan"), end=-3.0)
    seen = []
    real = LogStdSchedule._on_rollout_start

    def spy(self):
        real(self)
        seen.append((self.model.num_timesteps, self.model.policy.log_std.detach().clone(),
                     self.model.policy.log_std.requires_grad))

    monkeypatch.setattr(LogStdSchedule, "_on_rollout_start", spy)
    train("ppo", timesteps=256, seed=0, out=str(tmp_path), train_trials=["L-1_t1"], eval_trials=["L-1_t1"],
          checkpoints=False, progress_bar=False, eval_freq=0, config_entry=entry,
          overrides=dict(n_steps=16, batch_size=64, n_epochs=1))
    # 8 envs x 16 steps per rollout: rollouts start at 0 and 128 of the 256 timesteps
    assert [n for n, *_ in seen] == [0, 128]
    for n, v, grad in seen:
        assert torch.equal(v, torch.full_like(v, -1.5 + (-3.5 + 1.5) * n / 256)) and not grad, (n, v, grad)
    saved = json.loads((tmp_path / "train.json").read_text())
    assert saved["callbacks"] == [{"agents.callbacks.LogStdSchedule": {"start": -1.5, "end": -3.5}}]
    from stable_baselines3 import PPO

    gsde = PPO("MlpPolicy", "Pendulum-v1", use_sde=True, n_steps=8, batch_size=8, device="cpu")
    with pytest.raises(ValueError, match="state-independent log_std"):
        gsde.learn(8, callback=LogStdSchedule(start=-1.0, end=-2.0))


def test_policy_average_saves_the_moving_average_of_the_late_updates(tmp_path, monkeypatch):
    """``agents.callbacks.PolicyAverage``: every update past ``start`` of the run is averaged in
    (avg = decay * avg + (1 - decay) * param); the saved policy is the average; bad arguments fail."""
    import torch

    from agents.callbacks import PolicyAverage

    for bad in (dict(start=1.0), dict(start=-0.1), dict(decay=1.0), dict(decay=-0.5)):
        with pytest.raises(ValueError, match="PolicyAverage"):
            PolicyAverage(**bad)
    snaps = []
    real = PolicyAverage._accumulate

    def spy(self):
        snaps.append((self.model.num_timesteps, {k: v.detach().clone() for k, v in self.model.policy.state_dict().items()}))
        real(self)

    monkeypatch.setattr(PolicyAverage, "_accumulate", spy)
    entry = load_config("ppo", TRACK)
    entry["callback"] = entry["callback"] + [{"agents.callbacks.PolicyAverage": {"start": 0.5, "decay": 0.9}}]
    train("ppo", timesteps=512, seed=0, out=str(tmp_path), train_trials=["L-1_t1"], eval_trials=["L-1_t1"],
          checkpoints=False, progress_bar=False, eval_freq=0, config_entry=entry,
          overrides=dict(n_steps=16, batch_size=64, n_epochs=1))
    # 8 envs x 16 steps: updates after 128, 256, 384 and 512 timesteps; past half the run: the last two
    assert [n for n, _ in snaps] == [128, 256, 384, 512]
    p3, p4 = snaps[2][1], snaps[3][1]
    saved = LoadedPolicy(tmp_path).model.policy.state_dict()
    key = "action_net.weight"
    want = p3[key].clone().mul_(0.9).add_(p4[key], alpha=0.1)
    assert torch.equal(saved[key], want)
    assert not torch.equal(p3[key], p4[key])  # the updates moved it, so the average is not either one
    assert json.loads((tmp_path / "train.json").read_text())["callbacks"] == [
        {"agents.callbacks.PolicyAverage": {"start": 0.5, "decay": 0.9}}]


def test_train_cli_gives_the_native_batch_the_threads_it_is_told_and_refuses_fewer_than_one(monkeypatch, capsys):
    import agents.train as train_mod

    seen = {}
    monkeypatch.setattr(train_mod, "train", lambda *a, **k: seen.update(k) or {"out": "x"})
    assert train_mod.main(["--num-threads", "1", "--timesteps", "10", "--no-progress"]) == 0
    assert seen["num_threads"] == 1
    seen.clear()
    assert train_mod.main(["--timesteps", "10", "--no-progress"]) == 0
    assert seen["num_threads"] is None  # all cores, as before
    with pytest.raises(SystemExit):
        train_mod.main(["--num-threads", "0"])
    assert "--num-threads: must be >= 1, got 0" in capsys.readouterr().err


def test_later_trials_of_shipped_individuals_are_synthesized_by_the_sets_own_generator():
    """``trials_by_id`` (``--train-trials``): shipped ids load, ``L-2_t4`` (past L-2's shipped
    t1..t3) is the set's generator's trial 4 (same seed and version: v2 for -v1, v1 for -v0), and
    an unknown individual or a malformed id fails naming it."""
    from frogtongue import synth

    shipped, later = trials_by_id(["L-1_t3", "L-2_t4"])
    assert shipped.id == "L-1_t3" and later.id == "L-2_t4"
    assert later.provenance["generator"] == "frogtongue.synth v2"
    again = synth.synthesize_trial("L-2_t4").trial
    assert np.array_equal(later.tongue_tip_xy_m, again.tongue_tip_xy_m, equal_nan=True)
    assert np.array_equal(later.gape_rad, again.gape_rad, equal_nan=True)
    # ... and differs from the shipped trials of that individual
    assert not any(np.array_equal(later.gape_rad, t.gape_rad, equal_nan=True)
                   for t in trials_by_id(["L-2_t1", "L-2_t2", "L-2_t3"]))
    (v0,) = trials_by_id(["L-2_t4"], "frogtongue/TongueTrack-v0")
    assert v0.provenance["generator"] == "frogtongue.synth v1"
    for bad in ("L-9_t1", "L-1_tx", "L-1"):
        with pytest.raises(KeyError, match=bad):
            trials_by_id([bad])


def test_checkpoint_selection_scores_every_checkpoint_and_picks_by_training_return(tmp_path, capsys):
    """benchmarks/checkpoint_selection.py (docs/policies.md): each checkpoint and the final policy
    scored on the training and held-out trials; the pick is the best training return."""
    import importlib.util

    from agents.compare import rollout

    folder = tmp_path / "policies" / "ppo_s0"
    train("ppo", timesteps=512, seed=0, out=str(folder), progress_bar=False, eval_freq=0, n_envs=2,
          overrides=dict(n_steps=64, batch_size=64, n_epochs=1))
    spec = importlib.util.spec_from_file_location("checkpoint_selection", ROOT / "benchmarks" / "checkpoint_selection.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    steps = [c[0] for c in mod.candidates(folder, "ppo")]
    assert steps == [128, 256, 384, 512, -1]
    assert mod.main([str(tmp_path / "policies"), "--seeds", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [ln.split() for ln in lines[1:6]]
    assert [r[1] for r in rows] == ["128", "256", "384", "512", "final"]
    best = max(rows, key=lambda r: float(r[2]))
    assert f"steps {'final' if best[1] == 'final' else best[1]})" in lines[-2]
    # the final row is the final policy's own held-out mean return
    final = LoadedPolicy(folder)
    want = np.mean([rollout(final, t, seed=0)["return"] for t in trials_by_id(["L-1_t3", "L-2_t3", "L-3_t3"])])
    assert float(rows[-1][3]) == pytest.approx(want, abs=0.05)


def test_every_evaluation_plays_each_eval_trial_once_in_order(tmp_path):
    """The EvalCallback of a tracking run (agents.callbacks.EvalEachTrial) plays each eval trial
    exactly once per evaluation, env i trial i: the evaluation that kept DIR/best scored, trial by
    trial, what that policy replays on each (a plain one-env EvalCallback draws the trial of each
    episode at random, with replacement)."""
    from agents.train import BEST_DIR

    out = tmp_path / "run"
    ids = ["L-1_t3", "L-2_t3", "L-3_t3", "L-1_t1"]
    train("ppo", timesteps=1024, seed=0, out=str(out), train_trials=["L-1_t3"], eval_trials=ids,
          eval_freq=256, checkpoints=False, progress_bar=False, n_envs=2,
          overrides=dict(n_steps=64, batch_size=64, n_epochs=2))
    ev = np.load(out / "evaluations.npz")
    assert ev["results"].shape[1] == len(ids)
    k = int(np.argmax(ev["results"].mean(axis=1)))
    record = json.loads((out / BEST_DIR / "train.json").read_text())["best"]
    assert record["timesteps"] == int(ev["timesteps"][k]) and record["eval_trials"] == ids
    policy = LoadedPolicy(out / BEST_DIR)
    replays = [rollout(policy, tr, seed=0)["return"] for tr in trials_by_id(ids)]
    assert len(set(np.round(replays, 3))) == len(ids)  # the trials score apart, so the order is pinned
    np.testing.assert_allclose(ev["results"][k], replays, rtol=1e-5, atol=1e-3)


def test_best_policy_is_saved_with_the_normalization_of_its_own_moment_and_replays_its_eval_return(tmp_path):
    """DIR/best (agents.train.BEST_DIR): each new best of the evaluations saved with the training
    VecNormalize statistics of that moment, so the loaded folder acts as the evaluated policy did
    (its return replays the EvalCallback's, which sums float32 rewards), not as the final
    statistics would make it act; ``train.json`` there records every new best."""
    from agents.train import BEST_DIR

    out = tmp_path / "run"
    train("ppo", timesteps=1024, seed=0, out=str(out), train_trials=["L-1_t3"], eval_trials=["L-1_t3"],
          eval_freq=256, checkpoints=False, progress_bar=False, n_envs=2,
          overrides=dict(n_steps=64, batch_size=64, n_epochs=2))
    best = out / BEST_DIR
    assert not (out / "best_model.zip").exists()  # SB3's copy without its statistics is not written
    meta = json.loads((best / "train.json").read_text())
    record = meta["best"]
    ev = np.load(out / "evaluations.npz")
    returns = ev["results"].ravel()
    assert record["eval_return"] == pytest.approx(float(np.max(returns)), abs=1e-4)
    assert record["timesteps"] == int(ev["timesteps"][int(np.argmax(returns))])
    # every entry of the history is a strict improvement, in step order
    hist = record["history"]
    assert [h[0] for h in hist] == sorted(h[0] for h in hist) and all(b[1] > a[1] for a, b in zip(hist, hist[1:]))
    assert meta["model"].endswith(f"{BEST_DIR}/model.zip") and meta["env_kwargs"] == json.loads(
        (out / "train.json").read_text())["env_kwargs"]
    (trial,) = trials_by_id(["L-1_t3"])
    replay = rollout(LoadedPolicy(best), trial, seed=0)["return"]
    assert replay == pytest.approx(record["eval_return"], rel=1e-5, abs=1e-3)
    if record["timesteps"] != 1024:  # a best before the end: the final statistics would act otherwise
        import pickle
        with open(best / "vecnormalize.pkl", "rb") as fh, open(out / "vecnormalize.pkl", "rb") as gh:
            assert not np.array_equal(pickle.load(fh).obs_rms.mean, pickle.load(gh).obs_rms.mean)


def episode_rewards(pol, env, obs):
    """Rewards of one episode of ``pol`` in ``env`` (from ``obs``)."""
    done = False
    while not done:
        action, _ = pol.predict(obs, deterministic=True)
        obs, r, term, trunc, _ = env.step(np.asarray(action, np.float32).reshape(3))
        done = term or trunc
        yield float(r)


def test_ppo_smoke_beats_zero_on_training_trial(tmp_path):
    tr = trials_by_id(["L-2_t1"])[0]
    # ppo.yml's former TongueTrack-v1 entry (passive action_init, HG range 0.1, log_std -1): at 32k
    # steps its seeds 0-3 reach -66..-280 here against -424 for zero, so the margin absorbs torch's
    # CPU-dependent rounding. The shipped entry (HG 0.04, log_std -1.5) learns later, not in 32k
    # steps (-208..-616 on seeds 0-3; docs/policies.md, "PPO on the mouth plant").
    former = str(ROOT / "agents" / "configs" / "ablations" / "ppo_v1_former.yml")
    train("ppo", timesteps=32_000, seed=0, out=str(tmp_path), train_trials=["L-2_t1"], eval_trials=["L-2_t1"],
          checkpoints=False, progress_bar=False, eval_freq=0, config=former)
    assert (tmp_path / "model.zip").exists() and (tmp_path / "vecnormalize.pkl").exists()
    learned = rollout(LoadedPolicy(tmp_path), tr, seed=0)["return"]
    zero = rollout(_Zero(), tr, seed=0)["return"]
    assert learned > zero + 50.0, (learned, zero)


def test_compare_quick_writes_every_artifact(tmp_path):
    from agents.compare import main

    out = tmp_path / "run"
    assert main(["--quick", "--seeds", "2", "--out", str(out)]) == 0
    for name in ("results.csv", "results.json", "table.md", "paths.png", "excitations.png", "strike_openloop.gif",
                 "strike_ppo.gif", "command.txt", "performance_profile.png", "excitation_timing.png", "excitations.csv",
                 "prey_results.csv"):
        assert (out / name).stat().st_size > 0, name
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    need = {"controller", "trial", "seed", "return", "r2_gape", "r2_jaw_x", "r2_jaw_y", "r2_tongue_x", "r2_tongue_y",
            "effort"}
    assert need <= set(rows[0])
    assert len(rows) == 7 * 3 * 2
    assert {r["controller"] for r in rows} == {"random", "zero", "openloop", "trajopt", "ppo", "ppo_trial", "sac"}
    assert {r["trial"] for r in rows} == {"L-1_t3", "L-2_t3", "L-3_t3"}
    data = json.loads((out / "results.json").read_text())
    assert set(data["summary"]) == {"random", "zero", "openloop", "trajopt", "ppo", "ppo_trial", "sac"}
    # ppo_trial: one PPO policy per held-out trial and seed, trained and evaluated on that trial alone; the
    # row is the best of its evaluations there (its best/ folder), so it replays that evaluation's return
    for r in (r for r in rows if r["controller"] == "ppo_trial"):
        folder = out / "policies" / f"ppo_trial_{r['trial']}_s{r['seed']}"
        meta = json.loads((folder / "best" / "train.json").read_text())
        assert meta["train_trials"] == meta["eval_trials"] == [r["trial"]] and meta["seed"] == int(r["seed"])
        assert float(r["return"]) == pytest.approx(meta["best"]["eval_return"], rel=1e-5, abs=1e-3)
    assert "ppo_trial: PPO 2000 env steps on each held-out trial itself" in (out / "table.md").read_text()
    # the ppo row trains on the 24 whole-strike coverage trials and is the best of its evaluations on them
    # (best/), never chosen on the held-out trials; sac keeps its final policy (its evaluations were on the
    # held-out trials)
    from agents.compare import PPO_TRAIN_TRIALS, kept_policy_source
    from agents.train import EVAL_TRIALS, TRAIN_TRIALS, WHOLE_STRIKE_TRAIN_TRIALS

    assert PPO_TRAIN_TRIALS == WHOLE_STRIKE_TRAIN_TRIALS and len(set(PPO_TRAIN_TRIALS)) == 24
    assert set(TRAIN_TRIALS) < set(PPO_TRAIN_TRIALS) and not set(EVAL_TRIALS) & set(PPO_TRAIN_TRIALS)
    for s in (0, 1):
        ppo_dir, sac_dir = out / "policies" / f"ppo_s{s}", out / "policies" / f"sac_s{s}"
        meta = json.loads((ppo_dir / "best" / "train.json").read_text())
        assert meta["train_trials"] == meta["eval_trials"] == list(PPO_TRAIN_TRIALS)
        assert meta["best"]["eval_trials"] == list(PPO_TRAIN_TRIALS)
        assert kept_policy_source(ppo_dir) == ppo_dir / "best"
        assert (sac_dir / "best").is_dir() and kept_policy_source(sac_dir) == sac_dir
        assert json.loads((sac_dir / "train.json").read_text())["train_trials"] == list(TRAIN_TRIALS)
    assert data["settings"]["train_trials"] == {"ppo": list(PPO_TRAIN_TRIALS), "sac": list(TRAIN_TRIALS)}
    assert ("PPO 4000 env steps per seed on 24 trials (L-1_t1 … L-3_t51), the best of evaluations on them every "
            "2000 kept / SAC 800 env steps per seed on L-1_t1, L-1_t2") in (out / "table.md").read_text()
    assert "python -m agents.compare --quick" in (out / "command.txt").read_text()
    # trajopt is the open-loop fit plus a residual: it never returns less than the openloop row's replay
    ret = {(r["controller"], r["trial"], r["seed"]): r["return"] for r in data["rows"]}
    assert len(data["trajopt"]) == 3 * 2
    for run in data["trajopt"]:
        assert run["base_return"] == ret[("openloop", run["trial"], run["seed"])]
        assert run["return"] == ret[("trajopt", run["trial"], run["seed"])] >= run["base_return"]
    # issue 10: the deepest tongue penetration into bone of every episode is a column, its maximum a table cell
    assert all(float(r["penetration_mm"]) >= 0.0 for r in rows)
    assert data["summary"]["ppo"]["penetration_mm"]["max"] == max(float(r["penetration_mm"]) for r in rows
                                                                  if r["controller"] == "ppo")
    # rliable: IQM inside its stratified-bootstrap CI; the zero controller is the normalization's 0
    for key in ("norm_return", "rmse_tongue_mm"):
        for c, d in data["iqm"][key].items():
            assert d["ci_low"] <= d["iqm"] <= d["ci_high"], (key, c, d)
    assert data["iqm"]["norm_return"]["zero"]["iqm"] == 0.0
    # the PreyCapture block: every controller on the same fresh prey per seed
    with open(out / "prey_results.csv", newline="") as fh:
        prey = list(csv.DictReader(fh))
    assert len(prey) == 3 * 2 * 2 and {r["controller"] for r in prey} == {"random", "zero", "ppo"}
    assert len({(r["prey_x_m"], r["prey_y_m"]) for r in prey if r["seed"] == "0"}) == 2
    assert set(data["prey"]["summary"]) == {"random", "zero", "ppo"}
    # the learned-excitation timings: a row per learned controller x muscle x trial x seed
    assert len(data["excitations"]["rows"]) == 5 * 2 * 3 * 2  # openloop, trajopt, ppo, ppo_trial, sac
    # the fresh-draw block: the rows that need no solve on the trial, on t61 of each individual (--quick: 1),
    # each run the rollout of the row's own kept policy there; lost = return below LOST_RETURN
    from agents.compare import rollout
    from agents.diagnose import LOST_RETURN
    from agents.train import trials_by_id

    with open(out / "fresh_results.csv", newline="") as fh:
        fresh = list(csv.DictReader(fh))
    assert len(fresh) == 4 * 3 * 2 and {r["controller"] for r in fresh} == {"random", "zero", "ppo", "sac"}
    assert {r["trial"] for r in fresh} == {"L-1_t61", "L-2_t61", "L-3_t61"} == set(data["fresh"]["trials"])
    assert all(float(r["lost"]) == float(float(r["return"]) < LOST_RETURN) for r in fresh)
    l2 = trials_by_id(["L-2_t61"])[0]
    for c, s in (("ppo", 1), ("sac", 0)):
        row = next(r for r in fresh if (r["controller"], r["trial"], r["seed"]) == (c, "L-2_t61", str(s)))
        pol = LoadedPolicy(kept_policy_source(out / "policies" / f"{c}_s{s}"))
        assert float(row["return"]) == pytest.approx(rollout(pol, l2, seed=s)["return"], rel=1e-12)
    assert set(data["fresh"]["summary"]) == {"random", "zero", "ppo", "sac"}
    assert data["fresh"]["summary"]["zero"]["lost"]["mean"] == np.mean([float(r["lost"]) for r in fresh
                                                                          if r["controller"] == "zero"])
    assert data["fresh"]["iqm"]["norm_return"]["zero"]["iqm"] == 0.0
    assert "fresh draws, trials t61 of each individual (3 trials" in (out / "table.md").read_text()
    # reloading the saved policies gives the same learned rows
    out2 = tmp_path / "reload"
    assert main(["--quick", "--seeds", "2", "--out", str(out2), "--load", str(out / "policies"),
                 "--controllers", "ppo,ppo_trial,sac"]) == 0
    with open(out2 / "results.csv", newline="") as fh:
        again = list(csv.DictReader(fh))
    first = [r for r in rows if r["controller"] in ("ppo", "ppo_trial", "sac")]
    key = lambda r: (r["controller"], r["trial"], r["seed"])  # noqa: E731
    assert sorted(map(key, again)) == sorted(map(key, first))
    assert {key(r): r["return"] for r in again} == {key(r): r["return"] for r in first}
    with open(out2 / "prey_results.csv", newline="") as fh:
        prey_again = list(csv.DictReader(fh))
    assert {key(r): r["return"] for r in prey_again} == {key(r): r["return"] for r in prey if r["controller"] == "ppo"}
    with open(out2 / "fresh_results.csv", newline="") as fh:  # ppo_trial solves per trial: no fresh row
        assert {key(r): r["return"] for r in csv.DictReader(fh)} == {key(r): r["return"] for r in fresh
                                                                    if r["controller"] in ("ppo", "sac")}
    # the small export (acting network + observation statistics) rebuilds the same learned rows
    from agents.export import export_all

    sizes = export_all(out / "policies", tmp_path / "small")
    assert set(sizes) == {f"{a}_s{s}" for a in ("ppo", "sac", "prey_ppo") for s in (0, 1)} | {
        f"ppo_trial_{t}_s{s}" for t in ("L-1_t3", "L-2_t3", "L-3_t3") for s in (0, 1)}
    assert all(sum(files.values()) < 100_000 for files in sizes.values()), sizes
    out4 = tmp_path / "small_run"
    assert main(["--quick", "--seeds", "2", "--out", str(out4), "--load", str(tmp_path / "small"),
                 "--controllers", "ppo,ppo_trial,sac"]) == 0
    with open(out4 / "results.csv", newline="") as fh:
        assert {key(r): r["return"] for r in csv.DictReader(fh)} == {key(r): r["return"] for r in first}
    with open(out4 / "prey_results.csv", newline="") as fh:
        assert {key(r): r["return"] for r in csv.DictReader(fh)} == {key(r): r["return"] for r in prey_again}
    # TensorBoard and CSV logs beside each policy
    assert list((out / "policies" / "ppo_s0").glob("events.out.tfevents.*"))
    assert (out / "policies" / "ppo_s0" / "progress.csv").stat().st_size > 0
    # training in one process gives the same policies as the parallel workers
    out3 = tmp_path / "serial"
    assert main(["--quick", "--seeds", "2", "--out", str(out3), "--controllers", "ppo", "--prey-controllers", "",
                 "--jobs", "1"]) == 0
    with open(out3 / "results.csv", newline="") as fh:
        serial = list(csv.DictReader(fh))
    assert {key(r): r["return"] for r in serial} == {key(r): r["return"] for r in rows if r["controller"] == "ppo"}
    # --seed-list trains and evaluates only the seeds named: seed 1 alone gives seed 1's rows
    out5 = tmp_path / "seed1"
    assert main(["--quick", "--seed-list", "1", "--out", str(out5), "--controllers", "ppo", "--prey-controllers", "",
                 "--jobs", "1"]) == 0
    with open(out5 / "results.csv", newline="") as fh:
        only = list(csv.DictReader(fh))
    assert {key(r): r["return"] for r in only} == {key(r): r["return"] for r in serial if r["seed"] == "1"}
    assert sorted(p.name for p in (out5 / "policies").iterdir()) == ["ppo_s1"]
    assert json.loads((out5 / "results.json").read_text())["settings"]["seeds"] == [1]
    assert "seed 1;" in (out5 / "table.md").read_text()


def test_fresh_draws_lie_past_every_trial_a_row_trains_or_is_chosen_on():
    from agents.compare import FRESH_FIRST, PER_TRIAL_SOLVES, fresh_controllers, fresh_trial_ids
    from agents.coverage import DEFAULT_POOL
    from agents.train import AUGMENTED_TRAIN_TRIALS, COVERAGE_TRAIN_TRIALS, EVAL_TRIALS, WHOLE_STRIKE_TRAIN_TRIALS

    assert FRESH_FIRST == DEFAULT_POOL.stop == 61
    for ids in (AUGMENTED_TRAIN_TRIALS, COVERAGE_TRAIN_TRIALS, WHOLE_STRIKE_TRAIN_TRIALS, EVAL_TRIALS):
        assert max(int(t.rpartition("_t")[2]) for t in ids) < FRESH_FIRST
    assert fresh_trial_ids(2) == ["L-1_t61", "L-1_t62", "L-2_t61", "L-2_t62", "L-3_t61", "L-3_t62"]
    assert fresh_trial_ids(0) == [] and len(fresh_trial_ids(50)) == 150
    assert fresh_trial_ids(1, ["L-3_t3", "L-3_t2", "L-1_t3"], first=70) == ["L-3_t70", "L-1_t70"]
    with pytest.raises(ValueError, match="fresh_trials"):
        fresh_trial_ids(-1)
    assert fresh_controllers(("random", "zero", "openloop", "trajopt", "ppo", "ppo_trial", "sac")) == [
        "random", "zero", "ppo", "sac"]
    assert set(PER_TRIAL_SOLVES) == {"openloop", "trajopt", "ppo_trial"}


@pytest.mark.parametrize("kw", [{"train_trials": ["L-1_t1", "L-2_t61"]}, {"eval_trials": ["L-1_t3", "L-1_t61"]}])
def test_compare_refuses_a_fresh_trial_among_the_trials_it_trains_or_holds_out(tmp_path, kw):
    from agents.compare import run

    with pytest.raises(ValueError, match="fresh-draw trials"):
        run(str(tmp_path / "x"), quick=True, seeds=1, controllers=("zero", "ppo"), prey_controllers=(),
            verbose=False, **kw)
    assert not (tmp_path / "x" / "policies").exists()  # refused before anything trained


def test_compare_refuses_a_loaded_policy_that_has_seen_a_fresh_trial(tmp_path):
    from agents.compare import run

    train("ppo", TRACK, timesteps=256, seed=0, out=str(tmp_path / "pol" / "ppo_s0"), train_trials=["L-1_t1", "L-3_t61"],
          eval_trials=["L-1_t1"], checkpoints=False, progress_bar=False, eval_freq=0,
          overrides=dict(n_steps=32, batch_size=64, n_epochs=1))
    kw = dict(quick=True, seeds=1, load=str(tmp_path / "pol"), controllers=("zero", "ppo"), prey_controllers=(),
              verbose=False)
    with pytest.raises(ValueError, match=r"trained or evaluated on the fresh-draw trials \['L-3_t61'\]"):
        run(str(tmp_path / "a"), **kw)
    res = run(str(tmp_path / "b"), budget={"fresh_trials": 0}, **kw)  # without the block it compares
    assert res["fresh_rows"] == [] and len(res["rows"]) == 2 * 3


def test_a_runs_best_policy_is_kept_only_when_it_was_chosen_on_its_own_training_trials(tmp_path):
    """kept_policy_source: ``best/`` of a run evaluated on its training trials (ppo, ppo_trial); the
    final policy of a run whose evaluations were on other (held-out) trials, of a PreyCapture run
    (no trials) and of a run interrupted before it wrote ``best/train.json``."""
    from agents.compare import kept_policy_source

    def run(name, train_trials, eval_trials, finished=True):
        folder = tmp_path / name
        (folder / "best").mkdir(parents=True)
        if finished:
            meta = {"train_trials": train_trials, "eval_trials": eval_trials}
            (folder / "best" / "train.json").write_text(json.dumps(meta))
        return folder

    six, held = ["L-1_t1", "L-2_t1", "L-3_t1", "L-1_t2", "L-2_t2", "L-3_t2"], ["L-1_t3", "L-2_t3", "L-3_t3"]
    assert kept_policy_source(run("ppo", six, six)) == tmp_path / "ppo" / "best"
    assert kept_policy_source(run("ppo_trial", ["L-2_t3"], ["L-2_t3"])) == tmp_path / "ppo_trial" / "best"
    assert kept_policy_source(run("sac", six, held)) == tmp_path / "sac"
    assert kept_policy_source(run("some", six, six[:2] + held[:1])) == tmp_path / "some"
    assert kept_policy_source(run("prey", [], [])) == tmp_path / "prey"
    assert kept_policy_source(run("cut", six, six, finished=False)) == tmp_path / "cut"
    assert kept_policy_source(tmp_path / "export") == tmp_path / "export"


def test_evaluate_defaults_to_held_out_trials_unless_the_policy_was_made_for_one_trial():
    """A policy scored by default on the trials it was selected on would flatter it: the ppo row's,
    kept by its evaluations on its 24 training trials, defaults to the split's held-out trials; a
    policy evaluated on held-out trials keeps those; a ppo_trial policy (one trial, trained and
    evaluated there) plays its own trial."""
    from agents.evaluate import default_trials
    from agents.train import COVERAGE_TRAIN_TRIALS, EVAL_TRIALS, TRAIN_TRIALS

    aug = list(COVERAGE_TRAIN_TRIALS)
    assert default_trials({"train_trials": aug, "eval_trials": aug}) == list(EVAL_TRIALS)
    assert default_trials({"train_trials": list(TRAIN_TRIALS), "eval_trials": ["L-2_t3"]}) == ["L-2_t3"]
    assert default_trials({"train_trials": ["L-1_t3"], "eval_trials": ["L-1_t3"]}) == ["L-1_t3"]
    assert default_trials({"train_trials": list(TRAIN_TRIALS)}) == list(EVAL_TRIALS)


@pytest.mark.parametrize("env_id", [PREY, TRACK, "frogtongue/PreyStrike-v0", "frogtongue/TongueTrack-v0"])
def test_evaluate_scores_a_saved_policy_on_fresh_episodes(tmp_path, env_id, capsys):
    from agents.evaluate import evaluate, main

    train("ppo", env_id, timesteps=256, seed=0, out=str(tmp_path), train_trials=["L-1_t1"], eval_trials=["L-1_t1"],
          checkpoints=False, progress_bar=False, eval_freq=0, overrides=dict(n_steps=32, batch_size=64, n_epochs=1))
    res = evaluate(tmp_path, episodes=4, seed=7, trials=["L-1_t3", "L-2_t3"])
    assert res["env"] == env_id and len(res["rows"]) == 4
    assert all(r["success"] in (0.0, 1.0) and r["length"] >= 1 for r in res["rows"])
    if "TongueTrack" in env_id:
        assert [r["trial"] for r in res["rows"]] == ["L-1_t3", "L-2_t3", "L-1_t3", "L-2_t3"]
    else:  # a fresh prey per episode
        assert len({(r["prey_x_m"], r["prey_y_m"]) for r in res["rows"]}) == 4
    m = np.mean([r["return"] for r in res["rows"]])
    assert res["summary"]["return"]["mean"] == pytest.approx(m)
    assert evaluate(tmp_path, episodes=4, seed=7, trials=["L-1_t3", "L-2_t3"])["rows"] == res["rows"]  # deterministic
    assert main([str(tmp_path), "--episodes", "2", "--json", str(tmp_path / "e.json")]) == 0
    assert "| return | success | length | max penetration mm |" in capsys.readouterr().out
    assert json.loads((tmp_path / "e.json").read_text())["episodes"] == 2


def test_pretrained_policies_are_small_and_evaluate_without_training(tmp_path, capsys):
    """The shipped policies (agents/pretrained, exported from the main job's run): every learned row
    of the table, tens of kB each, and ``agents.evaluate --pretrained`` scores one with no training."""
    from agents.compare import PRETRAINED_DIR
    from agents.evaluate import main, pretrained_names

    names = pretrained_names()
    assert set(names) == {f"{a}_s{s}" for a in ("ppo", "sac") for s in range(5)} | {f"prey_ppo_s{s}" for s in range(3)} \
        | {f"ppo_trial_{t}_s{s}" for t in ("L-1_t3", "L-2_t3", "L-3_t3") for s in range(5)}
    for n in names:
        files = {p.name: p.stat().st_size for p in (PRETRAINED_DIR / n).iterdir()}
        assert set(files) == {"policy.pt", "obs_norm.npz", "train.json"}, (n, files)  # no optimizer, buffer, critic
        assert sum(files.values()) < 100_000, (n, files)
    expected = json.loads((PRETRAINED_DIR / "expected.json").read_text())
    for n in ("ppo_s0", "prey_ppo_s0", "ppo_trial_L-2_t3_s0"):
        assert main(["--pretrained", n, "--episodes", "1", "--json", str(tmp_path / f"{n}.json")]) == 0
        row = json.loads((tmp_path / f"{n}.json").read_text())["rows"][0]
        got = row["return"]
        if n.startswith("ppo_trial"):  # played on its own trial (its train.json's eval trials), not the first held-out one
            assert row["trial"] == "L-2_t3"
        # the main job's own number for this policy and episode (torch's CPU kernels may move the last digits)
        assert got == pytest.approx(expected[n], rel=1e-3), (n, got, expected[n])
    assert "| return | success | length |" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--pretrained", "no_such_policy"])
