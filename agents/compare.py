"""Learned controllers vs the paper's open-loop EMG control on held-out trials.

    python -m agents.compare [--quick] [--out DIR] [--seeds N | --seed-list 3,4] [--load DIR|pretrained] [--jobs J]
        [--ppo-steps N] [--ppo-eval-freq N] [--ppo-trial-steps N] [--sac-steps N] [--ppo-config FILE]
        [--sac-config FILE] [--train-trials a,b] [--controllers a,b] [--prey-controllers a,b]
        [--prey-ppo-steps N] [--prey-episodes N] [--fresh-trials N] [--fit-cache DIR]

Task: ``frogtongue/TongueTrack-v1`` (:data:`agents.train.TRACK`, the plant with a mouth) on the
mouth plant's reference set, then a ``frogtongue/PreyCapture-v0`` block (:data:`agents.train.PREY`,
fresh prey, success = the prey inside the closed mouth).

Controllers: ``random`` (uniform actions), ``zero`` (torque 0, both muscles at the bottom of
their excitation range: action ``[0, -1, -1]``, DESIGN §2.7), ``openloop`` (the paper's model:
torque pulses + scaled EMG C(t) fitted per held-out trial with the Rust fitter, seed = run seed,
replayed through ``action_mode="raw"``), ``trajopt`` (free-form open-loop inputs optimized per
held-out trial on the env's own reward, in Rust: :mod:`frogtongue.trajopt`, seed = run seed, as
residual profiles added to the open-loop fit's inputs of the same trial and seed, so it never
scores below the ``openloop`` row's replay),
``ppo`` (trained on :data:`PPO_TRAIN_TRIALS`, the training trials and 18 more synthesized by the
set's generator, one policy per seed, the best of its deterministic evaluations on those trials
kept), ``sac`` (trained on the training trials, one policy per seed, final policy evaluated
deterministically), ``ppo_trial`` (PPO trained on the held-out trial itself, one policy per trial
and seed, the best of its deterministic evaluations on that trial kept: the footing of ``openloop``
and ``trajopt``, :data:`PER_TRIAL`); on request ``tqc`` and ``crossq`` (sb3-contrib). Split of the
shipped set: train on trials 1-2 of each individual (L-1_t1, L-1_t2, L-2_t1, L-2_t2, L-3_t1,
L-3_t2), evaluate on the held-out trial 3 of each (L-1_t3, L-2_t3, L-3_t3).

A **fresh-draw block** beside the table plays the controllers that need no solve on the trial
itself (``random``, ``zero`` and the learned rows, :func:`fresh_controllers`) on trials none of
them trained on or was chosen with: ``fresh_trials`` more trials of each held-out trial's
individual, numbered from :data:`FRESH_FIRST` (past every pool a training set is drawn from), made
by the reference set's own generator. Three held-out trials are few; its 150 (by default) say how
the rows carry over to the typical strike, and how often a run loses it (``lost``: a return below
:data:`agents.diagnose.LOST_RETURN`).

Metrics per controller × trial × seed: episode return (default weights), r² and RMSE of the five
series against the *observed* trial at its frame times (:mod:`frogtongue.metrics`), tongue-tip
RMSE (Euclidean, mm), muscle effort (mean over steps of e_GG² + e_HG²), success (tongue-tip RMSE
below 2 mm), the deepest tongue penetration into bone (``info["penetration_m"]``, mm) and the
return normalized by the zero controller's. The table gives mean and 95 % CI (Student t over
the seeds of the per-seed mean over trials); :mod:`agents.stats` adds rliable's IQM with
stratified-bootstrap CIs and a performance profile, :mod:`agents.excitations` the learned
bursts' timing against the fitted EMG.

Writes into DIR: ``results.csv``, ``fresh_results.csv``, ``prey_results.csv``, ``excitations.csv``,
``results.json``, ``table.md``, ``paths.png``, ``excitations.png``, ``excitation_timing.png``,
``performance_profile.png``, ``strike_openloop.gif``, ``strike_ppo.gif``, ``command.txt`` (the
exact command and package versions) and ``policies/{ppo,sac}_s{seed}/`` (``ppo``'s kept policy in
its ``best/``), ``policies/ppo_trial_{trial}_s{seed}/`` (the kept policy in its ``best/``),
``policies/prey_ppo_s{seed}/`` (reload with ``--load``; ``--load pretrained``: agents/pretrained)
and ``fits/`` (the open-loop fits per trial and seed as JSON, reused by later runs given the same
``--fit-cache``; a residual PPO config, :mod:`agents.residual`, trains on its training trials' fits and
acts on the held-out trial's, the ``openloop`` row's).
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import math
import os
import pathlib
import platform
import sys
import time
from typing import Optional, Sequence, Union

import numpy as np
from frogtongue.fit import DEFAULT_GENERATIONS, DEFAULT_POLISH_EVALUATIONS, DEFAULT_POPULATION, DEFAULT_RESTARTS

from .coverage import DEFAULT_POOL
from .diagnose import LOST_RETURN
from .train import (BEST_DIR, EVAL_TRIALS, PREY, TRACK, TRAIN_TRIALS, WHOLE_STRIKE_TRAIN_TRIALS, LoadedPolicy,
                    train, trials_by_id)

CONTROLLERS = ("random", "zero", "openloop", "trajopt", "ppo", "ppo_trial", "sac")
#: PPO trained on each held-out trial itself: the ``ppo`` entry of agents/configs/ppo.yml with its
#: own budget (``ppo_trial_steps``), one policy per trial and seed, and the one kept is the best of
#: the deterministic evaluations on that trial every ``ppo_trial_eval_freq`` env steps
#: (agents.train.BEST_DIR). The footing of the ``openloop`` and ``trajopt`` rows, which are inverse
#: solutions on the held-out trial too; ``ppo`` never sees it (docs/policies.md).
PER_TRIAL = ("ppo_trial",)
#: The ``ppo`` row's training trials (agents.train.WHOLE_STRIKE_TRAIN_TRIALS: the six of the split and 18
#: synthesized, chosen to cover each individual's strikes, the way back included, agents.coverage); it is
#: evaluated on them every ``ppo_eval_freq`` env steps and the best policy is kept
#: (never chosen on the held-out trials). The other learned rows train on agents.train.TRAIN_TRIALS and
#: keep their final policy. ``--train-trials`` sets every row's.
PPO_TRAIN_TRIALS = WHOLE_STRIKE_TRAIN_TRIALS
#: The rows of the PreyCapture-v0 block (fresh prey per episode; no reference trial, so no open-loop fit).
#: SAC is not among the defaults (it does not learn TongueTrack at the main job's budget, docs/policies.md,
#: and the block would double the main job's training time); ``--prey-controllers random,zero,ppo,sac``.
PREY_CONTROLLERS = ("random", "zero", "ppo")
#: Every controller the block can have.
PREY_ALLOWED = PREY_CONTROLLERS + ("sac",)
#: Learned rows beyond the default table, for ablations (``--controllers zero,sac,tqc,crossq``):
#: sb3-contrib's TQC and CrossQ, configs in agents/configs/{tqc,crossq}.yml.
OPTIONAL_CONTROLLERS = ("tqc", "crossq")
#: The controllers trained with RL (one policy per algorithm and seed, per task).
LEARNED = ("ppo", "sac") + OPTIONAL_CONTROLLERS
#: The rows that solve for each trial they play (an open-loop fit, a trajectory optimization, a policy
#: trained on it): they have no row in the fresh-draw block, whose trials would each need a solve.
PER_TRIAL_SOLVES = ("openloop", "trajopt") + PER_TRIAL
#: The fresh-draw block's first trial number: past agents.coverage.DEFAULT_POOL (t4-t60), which
#: every training and selection set is drawn from (t1-t3 ship), so no row has trained on or was
#: chosen with a fresh trial (:func:`fresh_trial_ids`; ``run`` refuses training trials among them).
FRESH_FIRST = DEFAULT_POOL.stop
SERIES = ("gape", "jaw_x", "jaw_y", "tongue_x", "tongue_y")
SUCCESS_TONGUE_RMSE_M = 0.002
#: Env arguments of a trained policy that evaluation keeps: they map actions to inputs and change no reward.
ACTION_KWARGS = ("max_excitation",)
#: ... those that shape what the policy observes (the reference samples ahead, ``lookahead_s``): its
#: network's input is built for them, and they change no reward either ...
OBSERVATION_KWARGS = ("lookahead_s",)
#: ... and the plant (a preset name or file, ``plant=``): a sweep's plant axis evaluates on the plant it trains on.
EVAL_KWARGS = ACTION_KWARGS + OBSERVATION_KWARGS + ("plant",)
#: The columns of ``results.csv``, in order (a sweep appends its own: variant, algo, env, plant).
FIELDS = ["controller", "trial", "seed", "return"] + [f"r2_{k}" for k in SERIES] + [f"rmse_{k}" for k in SERIES] \
    + ["rmse_tongue_mm", "effort", "success", "penetration_mm", "norm_return"]
BUDGETS = {
    # The open-loop fit: `frogtongue fit`'s own defaults (frogtongue.fit.DEFAULT_*).
    "default": {"ppo_steps": 1_200_000, "ppo_eval_freq": 25_000, "ppo_trial_steps": 600_000,
                "ppo_trial_eval_freq": 10_000, "sac_steps": 100_000, "fit_population": DEFAULT_POPULATION,
                "fit_generations": DEFAULT_GENERATIONS, "fit_restarts": DEFAULT_RESTARTS,
                "fit_polish": DEFAULT_POLISH_EVALUATIONS, "trajopt_knots": 8, "trajopt_population": 16,
                "trajopt_generations": 121, "trajopt_restarts": 2, "trajopt_residual": 0.05,
                "trajopt_init_spread": 1.0, "gif_frames": 60,
                "prey_ppo_steps": 200_000, "prey_sac_steps": 20_000, "prey_episodes": 10, "prey_seeds": 3,
                "tqc_steps": 20_000, "crossq_steps": 20_000, "prey_tqc_steps": 20_000, "prey_crossq_steps": 20_000,
                "fresh_trials": 50},
    "quick": {"ppo_steps": 4_000, "ppo_eval_freq": 2_000, "ppo_trial_steps": 2_000, "ppo_trial_eval_freq": 500,
              "sac_steps": 800,
              "fit_population": 8, "fit_generations": 2, "fit_restarts": 1,
              "fit_polish": 0, "trajopt_knots": 2, "trajopt_population": 4, "trajopt_generations": 1,
              "trajopt_restarts": 1, "trajopt_residual": 0.05, "trajopt_init_spread": 1.0, "gif_frames": 8,
              "prey_ppo_steps": 2_000, "prey_sac_steps": 800, "prey_episodes": 2, "prey_seeds": 2, "tqc_steps": 800,
              "crossq_steps": 800, "prey_tqc_steps": 800, "prey_crossq_steps": 800, "fresh_trials": 1},
}
#: The rliable IQM table's scores (agents.stats): normalized return and tongue RMSE.
IQM_KEYS = ("norm_return", "rmse_tongue_mm")
IQM_LABELS = {"norm_return": "IQM norm. return", "rmse_tongue_mm": "IQM tongue RMSE mm"}
IQM_FMTS = {"norm_return": "{:.3f}", "rmse_tongue_mm": "{:.2f}"}
COLORS = {"random": "0.6", "zero": "C7", "openloop": "C1", "trajopt": "C4", "ppo": "C0", "ppo_trial": "C9",
          "sac": "C2"}
QUICK_OVERRIDES = {"ppo": {"n_steps": 250, "batch_size": 250, "n_epochs": 2},
                   "sac": {"learning_starts": 400, "batch_size": 64}, "tqc": {"learning_starts": 400, "batch_size": 64},
                   "crossq": {"learning_starts": 400, "batch_size": 64}}
# Student t 0.975 quantiles, df = 1..30.
_T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
         2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
         2.045, 2.042]


class _Zero:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.array([0.0, -1.0, -1.0], np.float32), None


class _Random:
    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(-1.0, 1.0, 3).astype(np.float32), None


def sent_actions(policy, trial, env_id: str = TRACK, action_mode: str = "raw") -> tuple:
    """The actions ``policy`` sends in one episode on ``trial`` (``(n_steps, 3)`` float32, as sent)
    and the episode's return, in an env of ``action_mode`` with the default reward."""
    import gymnasium as gym

    env = gym.make(env_id, trials=[trial], action_mode=action_mode, **eval_env_kwargs(policy))
    obs, _ = env.reset(seed=0)
    acts, ret, done = [], 0.0, False
    while not done:
        a, _ = policy.predict(obs, deterministic=True)
        a = np.asarray(a, np.float32).reshape(3)
        acts.append(a)
        obs, r, term, trunc, _ = env.step(a)
        ret += float(r)
        done = term or trunc
    env.close()
    return np.stack(acts), ret


def trajopt_policy(trial, budget: dict, seed: int, base_policy, env_id: str = TRACK):
    """The best open-loop control of ``trial`` found by :func:`frogtongue.trajopt.optimize` on
    ``env_id`` (default reward, raw actions) with ``budget``'s trajopt settings: free-knot residual
    profiles (within ±``trajopt_residual`` of each channel's action range) added to the inputs
    ``base_policy`` (the open-loop EMG fit of the same trial and seed) sends, so its return is never
    below that replay's. A replayable policy; ``policy.result`` is the optimizer's result,
    ``policy.cpu_s`` its process CPU time."""
    import gymnasium as gym

    from frogtongue import trajopt

    base, _ = sent_actions(base_policy, trial, env_id)
    env = gym.make(env_id, trials=[trial], action_mode="raw")
    w = float(budget["trajopt_residual"])
    c0 = time.process_time()
    res = trajopt.optimize(env, knots=budget["trajopt_knots"], population=budget["trajopt_population"],
                           generations=budget["trajopt_generations"], restarts=budget["trajopt_restarts"], seed=seed,
                           lower=(-w, -w, -w), upper=(w, w, w), base=base,
                           init_spread=budget["trajopt_init_spread"])
    cpu = time.process_time() - c0
    env.close()
    pol = res.policy()
    pol.result, pol.cpu_s = res, cpu
    return pol


def eval_env_kwargs(policy) -> dict:
    """Of a policy's training ``env_kwargs``, those evaluation keeps (:data:`EVAL_KWARGS`)."""
    own = dict(getattr(policy, "env_kwargs", None) or {})
    return {k: v for k, v in own.items() if k in EVAL_KWARGS}


def rollout(policy, trial, seed: int, raw: bool = False, env_id: str = TRACK) -> dict:
    """One tracking episode (``env_id``, default TongueTrack) on ``trial``: return, the paths and
    the applied inputs per step.

    Every controller meets the same env (default reward, no randomization); of a policy's own
    training ``env_kwargs`` only those of :data:`EVAL_KWARGS` are applied (the action mapping
    it learned, the observation it was built for and the plant it was trained for, which change
    no reward term).
    """
    import gymnasium as gym

    env = gym.make(env_id, trials=[trial], action_mode="raw" if raw else "normalized", **eval_env_kwargs(policy))
    s = env.unwrapped.observation_structure
    idx = [s[k] for k in ("gape", "jaw_tip_x", "jaw_tip_y", "tongue_tip_x", "tongue_tip_y")]
    obs, info = env.reset(seed=seed)
    t, paths, inputs, ret, done, pen = [info["sim_time_s"]], [obs[idx].astype(float)], [], 0.0, False, 0.0
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, r, term, trunc, info = env.step(np.asarray(action, np.float32).reshape(3))
        ret += float(r)
        done = term or trunc
        pen = max(pen, float(info.get("penetration_m", 0.0)))
        t.append(info["sim_time_s"])
        paths.append(obs[idx].astype(float))
        inputs.append((info["jaw_torque_n_m"], info["excitation_gg"], info["excitation_hg"]))
    env.close()
    p = np.asarray(paths)
    return {"time_s": np.asarray(t), "gape_rad": p[:, 0], "jaw_tip_xy_m": p[:, 1:3], "tongue_tip_xy_m": p[:, 3:5],
            "inputs": np.asarray(inputs), "return": ret, "penetration_m": pen}


def score(ro: dict, trial) -> dict:
    """r² and RMSE per series against the observed trial, tongue-tip RMSE, effort, success."""
    from frogtongue import metrics
    from frogtongue.errors import InputError

    tt = np.asarray(trial.time_s, dtype=float)
    keep = (tt >= ro["time_s"][0]) & (tt <= ro["time_s"][-1])
    sim = {"gape": ro["gape_rad"], "jaw_x": ro["jaw_tip_xy_m"][:, 0], "jaw_y": ro["jaw_tip_xy_m"][:, 1],
           "tongue_x": ro["tongue_tip_xy_m"][:, 0], "tongue_y": ro["tongue_tip_xy_m"][:, 1]}
    obs = {"gape": np.asarray(trial.gape_rad, float), "jaw_x": np.asarray(trial.jaw_tip_xy_m, float)[:, 0],
           "jaw_y": np.asarray(trial.jaw_tip_xy_m, float)[:, 1],
           "tongue_x": np.asarray(trial.tongue_tip_xy_m, float)[:, 0],
           "tongue_y": np.asarray(trial.tongue_tip_xy_m, float)[:, 1]}
    out = {}
    interp = {}
    for k in SERIES:
        interp[k] = np.interp(tt[keep], ro["time_s"], sim[k])
        for name, fn in (("r2", metrics.r2), ("rmse", metrics.rmse)):
            try:
                out[f"{name}_{k}"] = float(fn(interp[k], obs[k][keep]))
            except InputError:  # e.g. a constant simulated series (r² undefined)
                out[f"{name}_{k}"] = float("nan")
    d2 = (interp["tongue_x"] - obs["tongue_x"][keep]) ** 2 + (interp["tongue_y"] - obs["tongue_y"][keep]) ** 2
    tongue_rmse = float(np.sqrt(np.nanmean(d2)))
    exc = ro["inputs"][:, 1:3]
    out.update({"rmse_tongue_mm": tongue_rmse * 1e3, "effort": float(np.mean(np.sum(exc ** 2, axis=1))),
                "success": float(tongue_rmse < SUCCESS_TONGUE_RMSE_M),
                "penetration_mm": float(ro.get("penetration_m", float("nan"))) * 1e3})
    return out


def evaluate_one(controller: str, policy, trial, seed: int, raw: bool = False, env_id: str = TRACK) -> tuple:
    """One row of ``results.csv`` (controller, trial, seed, return, :func:`score`) and its rollout."""
    ro = rollout(policy, trial, seed=seed, raw=raw, env_id=env_id)
    return {"controller": controller, "trial": trial.id, "seed": seed, "return": ro["return"], **score(ro, trial)}, ro


def prey_episodes(controller: str, policy, seed: int, episodes: int, env_id: str = PREY) -> list:
    """Rows of the PreyCapture block: ``episodes`` fresh prey (reset seed ``seed * 1000 + k``, the same
    prey for every controller of a seed), each: return, success (``is_success``: the prey inside the
    closed mouth), caught (the prey adhered at some step), length, effort (mean of e_GG² + e_HG²) and
    the deepest tongue penetration into bone (``info["penetration_m"]``, mm). The env keeps the
    policy's action mapping (:func:`eval_env_kwargs`), the default reward and no randomization."""
    import gymnasium as gym

    env = gym.make(env_id, **eval_env_kwargs(policy))
    rows = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed * 1000 + k)
        row = {"controller": controller, "trial": f"prey_{k}", "seed": seed, "prey_x_m": info["prey_x_m"],
               "prey_y_m": info["prey_y_m"], "prey_mass_kg": info.get("prey_mass_kg", float("nan"))}
        ret, exc, pen, caught, n, done = 0.0, [], 0.0, False, 0, False
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(np.asarray(action, np.float32).reshape(3))
            ret += float(r)
            n += 1
            exc.append((info["excitation_gg"], info["excitation_hg"]))
            pen = max(pen, float(info["penetration_m"]))
            caught = caught or bool(info["adhered"])
            done = term or trunc
        e = np.asarray(exc, float)
        row.update({"return": ret, "success": float(bool(info["is_success"])), "caught": float(caught), "length": n,
                    "effort": float(np.mean(np.sum(e ** 2, axis=1))), "penetration_mm": pen * 1e3})
        rows.append(row)
    env.close()
    return rows


def ci95(values) -> tuple:
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return float("nan"), float("nan")
    if v.size == 1:
        return float(v[0]), float("nan")
    t = _T975[v.size - 2] if v.size - 1 <= 30 else 1.96
    return float(v.mean()), float(t * v.std(ddof=1) / math.sqrt(v.size))


TABLE_COLS = [("return", "return", "{:.1f}"), ("r2_gape", "r² gape", "{:.3f}"), ("r2_jaw_x", "r² jaw x", "{:.3f}"),
              ("r2_jaw_y", "r² jaw y", "{:.3f}"), ("r2_tongue_x", "r² tng x", "{:.3f}"),
              ("r2_tongue_y", "r² tng y", "{:.3f}"), ("rmse_tongue_mm", "tongue RMSE mm", "{:.2f}"),
              ("effort", "effort", "{:.3f}"), ("success", "success", "{:.2f}"),
              ("penetration_mm", "max penetration mm", "{:.3f}")]
#: Columns summarized by their maximum over every row (no CI): the deepest tongue penetration into
#: bone of any episode (issue 10's bound is 0.2 mm).
MAX_COLS = ("penetration_mm",)


#: The PreyCapture-v0 block's columns (per episode; the per-seed mean over episodes, then mean ± CI).
PREY_COLS = [("return", "return", "{:.1f}"), ("success", "success", "{:.2f}"), ("caught", "caught", "{:.2f}"),
             ("length", "episode steps", "{:.1f}"), ("effort", "effort", "{:.3f}"),
             ("penetration_mm", "max penetration mm", "{:.3f}")]
PREY_FIELDS = ["controller", "trial", "seed", "prey_x_m", "prey_y_m", "prey_mass_kg"] + [k for k, _, _ in PREY_COLS]
_TABLE_COL = {col[0]: col for col in TABLE_COLS}
#: The fresh-draw block's columns (per-seed mean over its trials, then mean ± CI over seeds): the
#: table's own, less the jaw and effort, plus ``lost``, the fraction of runs whose return is below
#: agents.diagnose.LOST_RETURN.
FRESH_COLS = [_TABLE_COL[k] for k in ("return", "r2_gape", "r2_tongue_x", "r2_tongue_y", "rmse_tongue_mm", "success")] \
    + [("lost", "lost", "{:.3f}"), _TABLE_COL["penetration_mm"]]
FRESH_FIELDS = FIELDS + ["lost"]


def fresh_trial_ids(per_individual: int, eval_trials: Sequence[str] = EVAL_TRIALS, first: int = FRESH_FIRST) -> list:
    """The fresh-draw block's trial ids: ``per_individual`` trials of each individual of
    ``eval_trials`` (in their order), numbered from ``first``, individual by individual
    (``L-1_t61, L-1_t62, ..., L-2_t61, ...``); :func:`agents.train.trials_by_id` makes them."""
    n = int(per_individual)
    if n < 0:
        raise ValueError(f"fresh_trials: must be >= 0, got {per_individual}")
    individuals = []
    for tid in eval_trials:
        ind, sep, k = tid.rpartition("_t")
        if not sep or not k.isdigit():
            raise ValueError(f"eval_trials: trial ids like 'L-1_t3', got {tid!r}")
        if ind not in individuals:
            individuals.append(ind)
    return [f"{ind}_t{k}" for ind in individuals for k in range(first, first + n)]


def fresh_controllers(controllers) -> list:
    """The controllers of ``controllers`` the fresh-draw block plays: all but :data:`PER_TRIAL_SOLVES`."""
    return [c for c in controllers if c not in PER_TRIAL_SOLVES]


def summarize(rows: list, controllers, cols=None) -> dict:
    """Per controller and column of ``cols`` (default :data:`TABLE_COLS`): mean ± 95 % CI over seeds
    of the per-seed mean over rows (:data:`MAX_COLS`: the maximum over every row)."""
    cols = TABLE_COLS if cols is None else cols
    summary = {}
    nan = float("nan")
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        seeds = sorted({r["seed"] for r in mine})
        summary[c] = {}
        for key, _, _ in cols:
            vals = [float(r.get(key, nan)) for r in mine]
            if key in MAX_COLS:
                m = float(np.nanmax(vals)) if np.any(np.isfinite(vals)) else nan
                summary[c][key] = {"mean": m, "ci95": nan, "n_seeds": len(seeds), "max": m}
                continue
            per_seed = [np.nanmean([r.get(key, nan) for r in mine if r["seed"] == s]) if any(
                np.isfinite(r.get(key, nan)) for r in mine if r["seed"] == s) else float("nan") for s in seeds]
            m, h = ci95(per_seed)
            summary[c][key] = {"mean": m, "ci95": h, "n_seeds": len(seeds)}
    return summary


def format_table(summary: dict, cols=None) -> str:
    def cell(d, fmt):
        if not np.isfinite(d["mean"]):
            return "n/a"
        return fmt.format(d["mean"]) + (" ± " + fmt.format(d["ci95"]) if np.isfinite(d["ci95"]) else "")

    cols = TABLE_COLS if cols is None else cols
    head = "| controller | " + " | ".join(lab for _, lab, _ in cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 1)]
    for c, s in summary.items():
        lines.append(f"| {c} | " + " | ".join(cell(s[k], f) for k, _, f in cols) + " |")
    return "\n".join(lines)


def _versions() -> dict:
    import importlib.metadata as md

    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for p in ("frogtongue", "numpy", "gymnasium", "stable-baselines3", "torch", "matplotlib", "pyyaml", "pillow"):
        try:
            out[p] = md.version(p)
        except md.PackageNotFoundError:
            out[p] = None
    return out


def _plots(out: pathlib.Path, trials, rollouts: dict, controllers) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = dict(COLORS)
    others = [c for c in controllers if c not in colors]  # a sweep's variants
    colors.update({c: f"C{(3 + i) % 10}" for i, c in enumerate(others)})
    learned = [c for c in controllers if c not in ("random", "zero")]
    fig, axes = plt.subplots(len(trials), 2, figsize=(10, 3.6 * len(trials)), squeeze=False)
    for i, tr in enumerate(trials):
        for j, (key, lab) in enumerate((("tongue_tip_xy_m", "tongue tip"), ("jaw_tip_xy_m", "jaw tip"))):
            ax = axes[i, j]
            o = np.asarray(getattr(tr, key)) * 1e3
            ax.plot(o[:, 0], o[:, 1], "o", ms=3, color="k", label="observed")
            for c in controllers:
                ro = rollouts.get((c, tr.id))
                if ro is not None:
                    ax.plot(ro[key][:, 0] * 1e3, ro[key][:, 1] * 1e3, "-", color=colors[c], label=c)
            ax.set_title(f"{tr.id} (held out): {lab} path, seed 0")
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("y (mm)")
            ax.set_aspect("equal", adjustable="datalim")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "paths.png", dpi=90)
    plt.close(fig)

    fig, axes = plt.subplots(len(trials), 3, figsize=(14, 3.2 * len(trials)), squeeze=False)
    for i, tr in enumerate(trials):
        for j, lab in enumerate(("jaw torque (dyn·cm)", "GG excitation", "HG excitation")):
            ax = axes[i, j]
            for c in learned:
                ro = rollouts.get((c, tr.id))
                if ro is None:
                    continue
                y = ro["inputs"][:, j] * (1e7 if j == 0 else 1.0)
                name = "EMG C(t) × scale (open-loop fit)" if c == "openloop" and j else c
                ax.plot(ro["time_s"][1:] * 1e3, y, color=colors[c], label=name)
            ax.set_title(f"{tr.id}: {lab}")
            ax.set_xlabel("time (ms)")
    axes[0, 1].legend(fontsize=8)
    fig.suptitle("learned excitations vs the EMG-derived C(t) (seed 0)")
    fig.tight_layout()
    fig.savefig(out / "excitations.png", dpi=90)
    plt.close(fig)


def write_outputs(outp: pathlib.Path, rows: list, controllers, settings: dict, header: str, *, trials=None,
                  rollouts: Optional[dict] = None, fields: Sequence[str] = FIELDS, notes: str = "") -> tuple:
    """Write the comparison's files into ``outp``; returns ``(summary, table)``.

    ``results.csv`` (one row per controller × trial × seed, columns ``fields``), ``results.json``
    (``settings``, the :func:`summarize` statistics and every row), ``table.md`` (``header``, the
    table, then ``notes``), ``command.txt`` (``settings["command"]`` and package versions) and,
    given the tracked ``trials`` and the seed-0 ``rollouts`` ({(controller, trial id): rollout}),
    ``paths.png`` and ``excitations.png``. :mod:`agents.compare` and :mod:`agents.sweep` both
    write through here, so their outputs read the same way.
    """
    from .stats import add_normalized_return

    outp.mkdir(parents=True, exist_ok=True)
    add_normalized_return(rows)  # the same column whoever writes (NaN without a zero controller's rows)
    summary = summarize(rows, controllers)
    table = format_table(summary)
    with open(outp / "results.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fields))
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in fields})
    if trials and rollouts:
        _plots(outp, trials, rollouts, controllers)
    (outp / "results.json").write_text(json.dumps({"settings": settings, "summary": summary, "rows": rows}, indent=2,
                                                  default=float) + "\n", encoding="utf-8")
    (outp / "table.md").write_text(header + "\n\n" + table + "\n" + (f"\n{notes.rstrip()}\n" if notes else ""),
                                   encoding="utf-8")
    with open(outp / "command.txt", "w", encoding="utf-8") as fh:
        fh.write(settings["command"] + "\n\n")
        for k, v in settings["versions"].items():
            fh.write(f"{k}: {v}\n")
        fh.write(f"date_utc: {settings['date_utc']}\nelapsed_s: {settings['elapsed_s']:.1f}\n")
    return summary, table


def _result_from_rollout(ro: dict, plant):
    """A SimulationResult of a controller's inputs, replayed through ``Plant.simulate`` for animation."""
    t0 = float(ro["time_s"][0])
    inp = ro["inputs"]
    return plant.simulate(len(inp) * 1e-3, start_time_s=t0, jaw_torque=inp[:, 0], jaw_torque_rate_hz=1000.0,
                          jaw_torque_start_s=t0, excitation={m: inp[:, 1 + j] for j, m in enumerate(plant.muscle_names)},
                          excitation_rate_hz=1000.0, excitation_start_s=t0, output_rate_hz=500.0)


def _train_job(job: dict) -> tuple:
    """One training run (returns its policy folder's name, e.g. ``ppo_s0``); module level for worker processes."""
    t0 = time.perf_counter()
    train(**job)
    return pathlib.Path(job["out"]).name, job["seed"], time.perf_counter() - t0


def train_all(jobs: list, n_jobs: int, log) -> None:
    """Run the training jobs, ``n_jobs`` at a time in worker processes (1: in this process).

    Each job is seeded and single-threaded (torch on one thread, the native batch on one thread
    when run in parallel), so the saved policies do not depend on ``n_jobs``.
    """
    if n_jobs <= 1 or len(jobs) <= 1:
        for job in jobs:
            name, _seed, dt = _train_job(job)
            log(f"trained {name}: {job['timesteps']} steps in {dt:.1f} s")
        return
    import concurrent.futures as cf
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # no fork after torch / rayon thread pools exist
    with cf.ProcessPoolExecutor(max_workers=n_jobs, mp_context=ctx) as pool:
        futures = [pool.submit(_train_job, dict(job, num_threads=1)) for job in jobs]
        for f in cf.as_completed(futures):
            name, _seed, dt = f.result()
            log(f"trained {name} in {dt:.1f} s (worker)")


def default_jobs() -> int:
    """Worker processes for training: the usable cores (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


#: The shipped small policies (``python -m agents.compare --load pretrained``; agents/pretrained/README.md).
PRETRAINED_DIR = pathlib.Path(__file__).resolve().parent / "pretrained"


def seed_list_of(seeds: Union[int, Sequence[int]]) -> list:
    """``N`` as seeds 0..N-1, or a sequence of distinct non-negative seeds as a list (order kept)."""
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise ValueError(f"seeds: at least 1, got {seeds}")
        return list(range(int(seeds)))
    out = [int(s) for s in seeds]
    if not out or any(s < 0 for s in out) or len(set(out)) != len(out):
        raise ValueError(f"seeds: a number, or distinct non-negative seeds, got {list(seeds)!r}")
    return out


def seeds_text(seed_list: Sequence[int]) -> str:
    """``5 seeds`` for seeds 0..4, else ``seeds 3, 4``."""
    if list(seed_list) == list(range(len(seed_list))):
        return f"{len(seed_list)} seeds"
    return "seed" + ("s " if len(seed_list) > 1 else " ") + ", ".join(map(str, seed_list))


def _seed_list_arg(text: str) -> list:
    """``--seed-list``: comma-separated seeds."""
    try:
        return seed_list_of([int(v) for v in text.split(",") if v.strip()])
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def policy_folder(root, algo: str, seed: int, task: str = "track") -> pathlib.Path:
    """Where a run keeps one policy: ``ROOT/{algo}_s{seed}`` (TongueTrack), ``ROOT/prey_{algo}_s{seed}`` (PreyCapture)."""
    return pathlib.Path(root) / (f"{algo}_s{seed}" if task == "track" else f"prey_{algo}_s{seed}")


def trial_policy_folder(root, trial_id: str, seed: int) -> pathlib.Path:
    """Where a run keeps a ``ppo_trial`` policy: ``ROOT/ppo_trial_{trial}_s{seed}``."""
    return pathlib.Path(root) / f"ppo_trial_{trial_id}_s{seed}"


def kept_policy_source(folder) -> pathlib.Path:
    """Where a run's evaluated policy is: the best of its evaluations (``FOLDER/best``,
    agents.train.BEST_DIR) when they were on its own training trials (a ``ppo_trial`` run, the
    ``ppo`` row's), so it was never chosen on the trials it is scored on; else the folder itself:
    the final policy, or an export that holds the kept one alone (agents/pretrained).
    :func:`run` and ``agents.export`` read it there."""
    folder = pathlib.Path(folder)
    best = folder / BEST_DIR
    if (best / "train.json").is_file():  # written when its run ends (an interrupted run has none)
        info = json.loads((best / "train.json").read_text(encoding="utf-8"))
        if info.get("eval_trials") and set(info["eval_trials"]) <= set(info.get("train_trials") or ()):
            return best
    return folder


def load_trial_policy(folder) -> LoadedPolicy:
    """A ``ppo_trial`` policy (from :func:`kept_policy_source`)."""
    return LoadedPolicy(kept_policy_source(folder), "ppo")


def _per_trial_text(b: dict, load) -> str:
    """The table header's words on the ``ppo_trial`` row (its budget, when this run trained it)."""
    if load:
        return "; ppo_trial: PPO trained on each held-out trial itself, the best of its evaluations there"
    return (f"; ppo_trial: PPO {b['ppo_trial_steps']} env steps on each held-out trial itself, the best of "
            f"evaluations there every {b['ppo_trial_eval_freq']}")


def _trained_text(b: dict, learned, trials_of: dict) -> str:
    """The table header's words on how the learned rows were trained (steps, trials, which policy is kept)."""
    parts = []
    for x in learned:
        trials = trials_of[x]
        on = f"{len(trials)} trials ({trials[0]} … {trials[-1]})" if len(trials) > 8 else ", ".join(trials)
        kept = f", the best of evaluations on them every {b['ppo_eval_freq']} kept" if x == "ppo" and \
            b["ppo_eval_freq"] else ""
        parts.append(f"{x.upper() if x != 'crossq' else 'CrossQ'} {b[x + '_steps']} env steps per seed on {on}{kept}")
    return " / ".join(parts)


def _load_root(load: str) -> pathlib.Path:
    return PRETRAINED_DIR if load == "pretrained" else pathlib.Path(load)


def run(out: str = "out/compare", *, quick: bool = False, seeds: Union[int, Sequence[int]] = 5,
        load: Optional[str] = None,
        controllers=CONTROLLERS, eval_trials=EVAL_TRIALS, train_trials: Optional[Sequence[str]] = None,
        budget: Optional[dict] = None,
        verbose: bool = True, argv=None, jobs: Optional[int] = None, configs: Optional[dict] = None,
        prey_controllers=PREY_CONTROLLERS, fit_cache: Optional[str] = None) -> dict:
    """Train (or ``load``: a folder of policies, or ``"pretrained"``), evaluate, write every artifact.

    The TongueTrack-v1 table (``controllers`` on ``eval_trials``), its rliable IQM table and
    performance profile, the learned-excitation timings (:mod:`agents.excitations`), the fresh-draw
    block (:func:`fresh_controllers` on budget ``fresh_trials`` fresh trials per individual,
    :func:`fresh_trial_ids`; 0: none) and the PreyCapture-v0 block (``prey_controllers`` on
    ``prey_episodes`` fresh prey per seed; empty: none).
    The open-loop fits (one per trial and seed, at ``budget``'s fit settings) are cached as JSON in
    ``fit_cache`` (default ``OUT/fits``); a residual policy trains on the fits of its training trials
    and is evaluated on the held-out trial's fit, the one the ``openloop`` row replays.

    ``train_trials``: every learned row's training trials (default: :data:`PPO_TRAIN_TRIALS` for
    ``ppo``, agents.train.TRAIN_TRIALS for the others). ``ppo`` keeps the best of its evaluations on
    its training trials every ``ppo_eval_freq`` env steps (0: the former protocol of the other rows,
    its final policy, its evaluations during training on ``eval_trials`` only logged).

    ``seeds``: N (seeds 0..N-1) or the seeds themselves (e.g. ``[3, 4]``: a sweep's missing seeds;
    each seed's policies, fits and rows are those of any run that has it). The PreyCapture block
    takes the first ``prey_seeds`` of them.
    """
    from frogtongue.animate import animate
    from frogtongue.fit import plant_for_trial, simulate_fit

    from . import excitations, stats
    from .openloop import OpenLoopEMGPolicy
    from .residual import cached_fit

    t_start = time.perf_counter()
    b = dict(BUDGETS["quick" if quick else "default"])
    b.update(budget or {})
    seed_list = seed_list_of(seeds)
    outp = pathlib.Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    trials = trials_by_id(eval_trials)
    log = (lambda *a: print(*a, file=sys.stderr, flush=True)) if verbose else (lambda *a: None)
    policies, train_jobs = {}, []
    learned = [a for a in LEARNED if a in controllers]
    prey_learned = [a for a in LEARNED if a in prey_controllers]
    root = _load_root(load) if load else outp / "policies"
    prey_seed_list = seed_list[:int(b["prey_seeds"])]
    folder_of = {(task, a, s): policy_folder(root, a, s, task) for task, algos, some in (("track", learned, seed_list),
                                                                                        ("prey", prey_learned,
                                                                                         prey_seed_list))
                 for a in algos for s in some}
    per_trial = [c for c in PER_TRIAL if c in controllers]
    trials_of = {a: list(train_trials if train_trials is not None else
                         PPO_TRAIN_TRIALS if a == "ppo" else TRAIN_TRIALS) for a in LEARNED}
    trial_folder_of = {(tid, s): trial_policy_folder(root, tid, s) for tid in (eval_trials if per_trial else ())
                       for s in seed_list}
    fresh_ids = fresh_trial_ids(b["fresh_trials"], eval_trials)
    for name, ids in [("eval_trials", eval_trials)] + [(f"{a}'s training trials", trials_of[a]) for a in learned]:
        seen = sorted(set(ids) & set(fresh_ids))
        if seen:
            raise ValueError(f"{name}: {seen} are fresh-draw trials (numbered from FRESH_FIRST = {FRESH_FIRST}); "
                             "the block measures trials no row has seen: train on the pool (agents.coverage."
                             "DEFAULT_POOL) or set fresh_trials to 0")
    fit_kw = {"population": b["fit_population"], "generations": b["fit_generations"], "restarts": b["fit_restarts"],
              "polish_evaluations": b["fit_polish"]}
    if fit_cache is None:
        fit_cache = str(outp / "fits")
    if not load:
        for (tid, s), folder in trial_folder_of.items():
            train_jobs.append(dict(algo="ppo", env_id=TRACK, timesteps=b["ppo_trial_steps"], seed=s, out=str(folder),
                                   train_trials=[tid], eval_trials=[tid], eval_freq=b["ppo_trial_eval_freq"],
                                   overrides=QUICK_OVERRIDES["ppo"] if quick else None, checkpoints=False,
                                   progress_bar=False, config=(configs or {}).get("ppo"), fit_cache=fit_cache,
                                   residual_fit=fit_kw))
        for (task, algo, s), folder in folder_of.items():
            steps = b[f"{algo}_steps"] if task == "track" else b[f"prey_{algo}_steps"]
            trained_on = trials_of[algo]
            keep_best = task == "track" and algo == "ppo" and b["ppo_eval_freq"] > 0
            evals = dict(eval_trials=trained_on, eval_freq=int(b["ppo_eval_freq"])) if keep_best else \
                dict(eval_trials=list(eval_trials))
            train_jobs.append(dict(algo=algo, env_id=TRACK if task == "track" else PREY, timesteps=steps, seed=s,
                                   out=str(folder), train_trials=trained_on, **evals,
                                   overrides=QUICK_OVERRIDES[algo] if quick else None, checkpoints=not quick,
                                   progress_bar=False, config=(configs or {}).get(algo), fit_cache=fit_cache,
                                   residual_fit=fit_kw))
        train_all(train_jobs, default_jobs() if jobs is None else int(jobs), log)
    for (task, algo, s), folder in folder_of.items():
        policies[(algo, s) if task == "track" else ("prey", algo, s)] = LoadedPolicy(kept_policy_source(folder), algo)
    for (tid, s), folder in trial_folder_of.items():
        policies[("ppo_trial", tid, s)] = load_trial_policy(folder)
    # The fresh-draw block's rows, checked before any evaluation: a loaded policy may have been
    # trained elsewhere, on any trials.
    fresh_skipped = []
    fresh_ctrl = fresh_controllers(controllers) if fresh_ids else []
    for c in [c for c in fresh_ctrl if c in LEARNED]:
        for s in seed_list:
            seen = sorted(set(policies[(c, s)].seen_trials) & set(fresh_ids))
            if seen:
                raise ValueError(f"{policies[(c, s)].folder}: trained or evaluated on the fresh-draw trials {seen}; "
                                 "set fresh_trials to 0 (--fresh-trials 0) to compare it")
        if any(policies[(c, s)].residual for s in seed_list):  # it acts on each trial's open-loop fit
            fresh_ctrl.remove(c)
            fresh_skipped.append(c)
    rows, rollouts, fits, all_rollouts, trajopt_runs = [], {}, {}, {}, []

    def fitted(tr, s):
        if (tr.id, s) not in fits:
            fits[(tr.id, s)] = cached_fit(tr, s, fit_kw, fit_cache)
        return fits[(tr.id, s)]

    for tr in trials:
        for s in seed_list:
            for c in controllers:
                if c == "random":
                    pol = _Random(s)
                elif c == "zero":
                    pol = _Zero()
                elif c == "openloop":
                    pol = OpenLoopEMGPolicy(fitted(tr, s), tr)
                elif c == "trajopt":
                    pol = trajopt_policy(tr, b, s, OpenLoopEMGPolicy(fitted(tr, s), tr))
                    res = pol.result
                    trajopt_runs.append({"trial": tr.id, "seed": s, "base_return": res.base_return,
                                         "return": res.episode_return, "restart_returns": res.restart_returns,
                                         "evaluations": res.evaluations, "wall_s": res.elapsed_s, "cpu_s": pol.cpu_s})
                    log(f"trajopt {tr.id} seed {s}: open-loop fit {res.base_return:.2f} -> {res.episode_return:.2f} "
                        f"({res.evaluations} rollouts, {res.elapsed_s:.1f} s wall, {pol.cpu_s:.1f} s CPU)")
                else:
                    pol = policies[("ppo_trial", tr.id, s) if c in PER_TRIAL else (c, s)]
                    if pol.residual:  # a residual policy acts on this trial's open-loop fit (the openloop row's)
                        pol = pol.on_base(OpenLoopEMGPolicy(fitted(tr, s), tr).actions)
                raw = c == "openloop" or getattr(pol, "action_mode", "normalized") == "raw"
                row, ro = evaluate_one(c, pol, tr, s, raw=raw)
                if s == 0:
                    rollouts[(c, tr.id)] = ro
                all_rollouts[(c, tr.id, s)] = ro
                rows.append(row)
        log(f"evaluated {tr.id}")
    stats.add_normalized_return(rows)
    fresh_rows = []
    if fresh_ids and fresh_ctrl:
        for tr in trials_by_id(fresh_ids):
            for s in seed_list:
                for c in fresh_ctrl:
                    pol = _Random(s) if c == "random" else _Zero() if c == "zero" else policies[(c, s)]
                    row, _ro = evaluate_one(c, pol, tr, s)
                    row["lost"] = float(row["return"] < LOST_RETURN)
                    fresh_rows.append(row)
        stats.add_normalized_return(fresh_rows)
        log(f"evaluated {len(fresh_ids)} fresh trials")
    fresh_summary = summarize(fresh_rows, fresh_ctrl, FRESH_COLS) if fresh_rows else {}
    fresh_iqm = stats.rliable_summary(fresh_rows, fresh_ctrl, fresh_ids, IQM_KEYS) if fresh_rows else {}
    iqm = stats.rliable_summary(rows, controllers, list(eval_trials), IQM_KEYS)
    exc_rows = excitations.excitation_rows(all_rollouts, [c for c in controllers if c not in ("random", "zero")])
    exc_summary = excitations.summarize(exc_rows)
    prey_rows = []
    for s in prey_seed_list:
        for c in prey_controllers:
            pol = _Random(s) if c == "random" else _Zero() if c == "zero" else policies[("prey", c, s)]
            prey_rows += prey_episodes(c, pol, s, b["prey_episodes"])
    if prey_controllers:
        log(f"evaluated {PREY}: {b['prey_episodes']} prey per seed")
    prey_summary = summarize(prey_rows, prey_controllers, PREY_COLS)
    prey_iqm = stats.episodes_summary(prey_rows, prey_controllers, ("return", "success"))
    gifs = []
    tr0 = trials[0]
    plant = plant_for_trial(tr0)
    if "openloop" in controllers and (tr0.id, 0) in fits:
        animate(simulate_fit(fits[(tr0.id, 0)], tr0, plant, output_rate_hz=500.0), outp / "strike_openloop.gif",
                trial=tr0, plant=plant, max_frames=b["gif_frames"], title=f"{tr0.id}: open-loop EMG fit")
        gifs.append("strike_openloop.gif")
    if ("ppo", tr0.id) in rollouts:
        animate(_result_from_rollout(rollouts[("ppo", tr0.id)], plant), outp / "strike_ppo.gif", trial=tr0,
                plant=plant, max_frames=b["gif_frames"], title=f"{tr0.id}: PPO (seed 0)")
        gifs.append("strike_ppo.gif")
    cmd = "python -m agents.compare " + " ".join(argv if argv is not None else sys.argv[1:])
    settings = {"command": cmd.strip(), "quick": quick, "load": load, "budget": b,
                "seeds": len(seed_list) if seed_list == list(range(len(seed_list))) else seed_list,
                "training_jobs": (default_jobs() if jobs is None else int(jobs)) if train_jobs else 0,
                "configs": {a: str((configs or {}).get(a) or f"agents/configs/{a}.yml")
                            for a in dict.fromkeys(learned + prey_learned + (["ppo"] if per_trial else []))},
                "env": TRACK, "prey_env": PREY, "prey_controllers": list(prey_controllers),
                "train_trials": {a: trials_of[a] for a in learned}, "eval_trials": list(eval_trials),
                "fresh_trials": fresh_ids, "fresh_controllers": fresh_ctrl if fresh_rows else [],
                "controllers": list(controllers),
                "success": f"tongue-tip RMSE < {SUCCESS_TONGUE_RMSE_M * 1e3:.0f} mm",
                "ci": "95 % Student t over seeds of the per-seed mean over held-out trials",
                "iqm": f"rliable IQM over seeds × trials, 95 % stratified bootstrap CI ({stats.REPS} resamples, "
                       f"seed {stats.BOOTSTRAP_SEED}); norm. return = 1 − R / R_zero per trial",
                "versions": _versions(), "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(),
                "elapsed_s": time.perf_counter() - t_start}
    trained = "loaded from " + (str(root) if load != "pretrained" else "agents/pretrained") if load else \
        _trained_text(b, learned, trials_of)
    header = (f"{TRACK}: held-out trials {', '.join(eval_trials)}; {seeds_text(seed_list)}; {trained}; "
              "open-loop fit DE "
              f"{b['fit_restarts']} restarts × pop {b['fit_population']} × {b['fit_generations']} generations + "
              f"{b['fit_polish']} polish rollouts; trajopt: the open-loop fit + residual of {b['trajopt_knots']} "
              f"free knots (±{b['trajopt_residual']:g} of the action range), {b['trajopt_restarts']} "
              f"restarts × pop {b['trajopt_population']} × {b['trajopt_generations']}"
              + (_per_trial_text(b, load) if per_trial else "") + "; mean ± 95 % CI")
    iqm_table = stats.format_iqm_table(iqm, IQM_LABELS, IQM_FMTS)
    exc_table = excitations.format_table(exc_summary)
    notes = (f"IQM over seeds × held-out trials [95 % stratified-bootstrap CI] (rliable, {stats.REPS} resamples):\n\n"
             f"{iqm_table}\n\nLearned excitations vs the fitted EMG (ms from mouth opening; mean ± 95 % CI over "
             f"seeds):\n\n{exc_table}\n")
    if fresh_rows:
        last = FRESH_FIRST + int(b["fresh_trials"]) - 1
        span = f"t{FRESH_FIRST}" + (f"–t{last}" if last > FRESH_FIRST else "")
        fresh_header = (f"{TRACK}: fresh draws, trials {span} of each individual ({len(fresh_ids)} trials, made by "
                        "the reference set's generator; no row trained on them or was chosen with them); the rows "
                        "that need no solve on the trial" + (f" ({', '.join(fresh_skipped)}: residual on each trial's "
                                                        "fit, not played)" if fresh_skipped else "")
                        + f"; lost = return below {LOST_RETURN:g}; mean ± 95 % CI over seeds")
        fresh_counts = ", ".join(f"{c} {int(sum(r['lost'] for r in fresh_rows if r['controller'] == c))}"
                                 for c in fresh_ctrl)
        notes += (f"\n{fresh_header}\n\n{format_table(fresh_summary, FRESH_COLS)}\n\nLost runs of "
                  f"{len(fresh_ids) * len(seed_list)} per row: {fresh_counts}.\n\nIQM over seeds × fresh trials "
                  f"[95 % stratified-bootstrap CI]:\n\n{stats.format_iqm_table(fresh_iqm, IQM_LABELS, IQM_FMTS)}\n")
    prey_header = prey_table = ""
    if prey_controllers:
        prey_trained = "" if load or not prey_learned else "; " + " / ".join(
            f"{x.upper() if x != 'crossq' else 'CrossQ'} {b['prey_' + x + '_steps']}" for x in prey_learned) \
            + " env steps per seed"
        prey_header = (f"{PREY}: {b['prey_episodes']} fresh prey per seed, {seeds_text(prey_seed_list)}"
                       f"{prey_trained}; mean ± 95 % CI over seeds")
        prey_table = format_table(prey_summary, PREY_COLS)
        prey_iqm_table = stats.format_iqm_table(prey_iqm, {"return": "IQM return", "success": "IQM success"},
                                                {"return": "{:.1f}", "success": "{:.2f}"})
        notes += f"\n{prey_header}\n\n{prey_table}\n\nIQM over seeds × episodes:\n\n{prey_iqm_table}\n"
    summary, table = write_outputs(outp, rows, controllers, settings, header, trials=trials, rollouts=rollouts,
                                   notes=notes)
    stats.performance_profile_plot(rows, controllers, list(eval_trials), outp / "performance_profile.png",
                                   colors=COLORS)
    excitations.plot({c: v for c, v in exc_summary.items()}, outp / "excitation_timing.png", colors=COLORS)
    for name, data, fields in (("excitations.csv", exc_rows, ["controller", "muscle", "trial", "seed",
                                                             *excitations.KEYS]),
                               ("fresh_results.csv", fresh_rows, FRESH_FIELDS),
                               ("prey_results.csv", prey_rows, PREY_FIELDS)):
        with open(outp / name, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            for r in data:
                w.writerow({k: r.get(k, "") for k in fields})
    data = json.loads((outp / "results.json").read_text(encoding="utf-8"))
    data.update(iqm=iqm, trajopt=trajopt_runs, excitations={"summary": exc_summary, "rows": exc_rows},
                fresh={"trials": fresh_ids, "summary": fresh_summary, "iqm": fresh_iqm, "rows": fresh_rows},
                prey={"summary": prey_summary, "iqm": prey_iqm, "rows": prey_rows})
    (outp / "results.json").write_text(json.dumps(data, indent=2, default=float) + "\n", encoding="utf-8")
    if verbose:
        print(header)
        print(table)
        print()
        print(notes)
        print(f"written to {outp}/ in {time.perf_counter() - t_start:.0f} s")
    return {"rows": rows, "summary": summary, "table": table, "settings": settings, "gifs": gifs, "iqm": iqm,
            "excitations": exc_summary, "prey_rows": prey_rows, "prey_summary": prey_summary, "prey_iqm": prey_iqm,
            "fresh_rows": fresh_rows, "fresh_summary": fresh_summary, "fresh_iqm": fresh_iqm}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="python -m agents.compare", description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="a tiny budget: the whole pipeline in well under a minute")
    p.add_argument("--out", default="out/compare")
    p.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    p.add_argument("--seed-list", type=_seed_list_arg, default=None,
                   help="these seeds instead of --seeds, comma-separated (e.g. 3,4: a sweep's missing seeds)")
    p.add_argument("--load", default=None,
                   help="a folder with {ppo,sac}_s{seed}/ and prey_{ppo,sac}_s{seed}/ policies (e.g. RUN/policies), "
                        "or 'pretrained' (the small policies shipped in agents/pretrained)")
    p.add_argument("--ppo-steps", type=int, default=None)
    p.add_argument("--ppo-eval-freq", type=int, default=None,
                   help="evaluate the ppo row's policy on its training trials every N env steps and keep the best "
                        "(default 25000; 0: keep its final policy, as the other rows do, logging evaluations on "
                        "the held-out trials)")
    p.add_argument("--ppo-trial-steps", type=int, default=None,
                   help="env steps of each ppo_trial policy (PPO on one held-out trial; default 600000)")
    p.add_argument("--sac-steps", type=int, default=None)
    p.add_argument("--prey-ppo-steps", type=int, default=None)
    p.add_argument("--prey-sac-steps", type=int, default=None)
    p.add_argument("--prey-episodes", type=int, default=None, help="fresh prey per seed in the PreyCapture block")
    p.add_argument("--fresh-trials", type=int, default=None,
                   help="fresh trials per individual in the fresh-draw block (default 50, --quick 1; 0: no block)")
    p.add_argument("--train-trials", default=None,
                   help="every tracking policy's training trials (comma-separated; later trials of a shipped "
                        "individual, e.g. L-1_t4, are synthesized by the set's generator; default: ppo on the 24 "
                        f"of agents.train.WHOLE_STRIKE_TRAIN_TRIALS, the others on {','.join(TRAIN_TRIALS)})")
    p.add_argument("--controllers", default=",".join(CONTROLLERS))
    p.add_argument("--prey-controllers", default=None,
                   help=f"rows of the {PREY} block (default: those of --controllers it has, of {PREY_CONTROLLERS}; "
                        "empty: no block)")
    p.add_argument("--ppo-config", default=None, help="RL-Zoo YAML for PPO (default agents/configs/ppo.yml)")
    p.add_argument("--sac-config", default=None, help="RL-Zoo YAML for SAC (default agents/configs/sac.yml)")
    p.add_argument("--tqc-config", default=None, help="RL-Zoo YAML for TQC (default agents/configs/tqc.yml)")
    p.add_argument("--crossq-config", default=None, help="RL-Zoo YAML for CrossQ (default agents/configs/crossq.yml)")
    p.add_argument("--fit-cache", default=None,
                   help="folder caching the open-loop fits per trial and seed as JSON (default OUT/fits); "
                        "runs with the same fit settings can share one")
    p.add_argument("--jobs", type=int, default=None,
                   help="training processes at once (default: the usable cores); results do not depend on it")
    a = p.parse_args(argv)
    if a.ppo_eval_freq is not None and a.ppo_eval_freq < 0:
        p.error("--ppo-eval-freq: must be >= 0")
    budget = {k: v for k, v in (("ppo_steps", a.ppo_steps), ("ppo_eval_freq", a.ppo_eval_freq),
                                ("ppo_trial_steps", a.ppo_trial_steps),
                                ("sac_steps", a.sac_steps),
                                ("prey_ppo_steps", a.prey_ppo_steps), ("prey_sac_steps", a.prey_sac_steps),
                                ("prey_episodes", a.prey_episodes), ("fresh_trials", a.fresh_trials)) if v is not None}
    ctrl = tuple(c for c in a.controllers.split(",") if c)
    bad = set(ctrl) - set(CONTROLLERS + OPTIONAL_CONTROLLERS)
    if bad:
        p.error(f"--controllers: unknown {sorted(bad)}; choose from {CONTROLLERS + OPTIONAL_CONTROLLERS}")
    prey_ctrl = tuple(c for c in a.prey_controllers.split(",") if c) if a.prey_controllers is not None else \
        tuple(c for c in ctrl if c in PREY_CONTROLLERS)
    bad = set(prey_ctrl) - set(PREY_ALLOWED + OPTIONAL_CONTROLLERS)
    if bad:
        p.error(f"--prey-controllers: unknown {sorted(bad)}; choose from {PREY_ALLOWED + OPTIONAL_CONTROLLERS}")
    if a.prey_episodes is not None and a.prey_episodes < 1:
        p.error("--prey-episodes: must be >= 1")
    if a.fresh_trials is not None and a.fresh_trials < 0:
        p.error("--fresh-trials: must be >= 0")
    if a.jobs is not None and a.jobs < 1:
        p.error("--jobs: must be >= 1")
    configs = {k: v for k, v in (("ppo", a.ppo_config), ("sac", a.sac_config), ("tqc", a.tqc_config),
                                 ("crossq", a.crossq_config)) if v}
    if a.seeds < 1:
        p.error("--seeds: must be >= 1")
    seeds = a.seed_list if a.seed_list is not None else a.seeds
    run(a.out, quick=a.quick, seeds=seeds, load=a.load, controllers=ctrl, budget=budget, argv=argv, jobs=a.jobs,
        configs=configs, prey_controllers=prey_ctrl, fit_cache=a.fit_cache,
        train_trials=None if a.train_trials is None else [t for t in a.train_trials.split(",") if t])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
