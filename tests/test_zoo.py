"""RL Baselines3 Zoo as-is on our config: ``python -m rl_zoo3.train`` trains, and its Optuna tuning
(``-optimize``) runs trials, at a tiny budget. Run as the user would, in a subprocess from the
repository root (so ``agents.callbacks.InitialAction`` named in the YAML imports)."""

import csv
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.train import TRACK  # noqa: E402  (the env id every test here uses)

NAME = TRACK.replace("/", "-")  # RL Zoo's folder and file name for the env id

#: The command of docs/scaling.md as it stands; the tests add only a budget, a seed and a log folder.
ZOO = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", TRACK, "--gym-packages", "frogtongue",
       "--conf-file", "agents/configs/ppo.yml"]


def zoo(args, tmp_path) -> str:
    proc = subprocess.run(ZOO + ["--log-folder", str(tmp_path / "logs")] + args, cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def test_rl_zoo_trains_with_our_config_and_initial_action(tmp_path):
    from stable_baselines3 import PPO

    out = zoo(["-n", "512", "--seed", "0", "--eval-freq", "-1",
               "-params", "n_envs:2", "n_steps:128", "batch_size:64", "n_epochs:1"], tmp_path)
    assert "env_kwargs={'max_excitation': [0.4, 0.04]}" in out  # our env_kwargs reached the env
    (run,) = (tmp_path / "logs" / "ppo").glob(f"{NAME}_*")
    model = PPO.load(run / f"{NAME}.zip", device="cpu")
    assert (run / NAME / "vecnormalize.pkl").exists()  # normalize: true
    # The InitialAction callback ran: after 4 small gradient steps the mean action is still the
    # passive [0, -1, -1] wherever the (normalized) observation is, not SB3's initial 0.
    obs = np.random.default_rng(0).normal(0.0, 1.0, (32,) + model.observation_space.shape).astype(np.float32)
    act, _ = model.predict(obs, deterministic=True)
    assert np.max(np.abs(act - np.array([0.0, -1.0, -1.0]))) < 0.15, act[:3]


def test_rl_zoo_optuna_tuning_runs_trials(tmp_path):
    # The random sampler is seeded by --seed; seed 2 draws two cheap PPO settings
    # (n_steps 32 with batch 32 x 1 epoch, and batch 64 x 10 epochs), so this takes seconds.
    out = zoo(["-optimize", "--n-trials", "2", "--n-jobs", "1", "--sampler", "random", "--pruner", "none",
               "--seed", "2", "-n", "1000", "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots",
               "-params", "n_envs:2"], tmp_path)
    assert "Number of finished trials:  2" in out
    (report,) = (tmp_path / "logs" / "ppo").glob(f"report_{NAME}_2-trials-1000-random-none_*.csv")
    with open(report, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and {r["state"] for r in rows} == {"COMPLETE"}
    values = [float(r["value"]) for r in rows]
    assert all(-2000.0 < v < 0.0 for v in values), values  # episode returns of TongueTrack
