"""Train an SB3 controller on a frogtongue env.

    python -m agents.train --algo ppo --env frogtongue/TongueTrack-v1 [--timesteps N] [--seed S]
        [--out DIR] [--train-trials L-1_t1,...] [--eval-trials L-1_t3,...] [--config FILE]

Hyperparameters come from ``agents/configs/{algo}.yml`` (RL-Zoo format, one entry per env id),
including RL-Zoo's ``env_kwargs`` (passed to the training and eval envs and saved in
``train.json``, so evaluation rebuilds the same action mapping) and one key of our own,
``action_init``: the policy's initial mean action in the env's normalized action space (the
last layer's weights are shrunk 100× and its bias set so the untrained policy sends that action
whatever it observes; PPO/A2C: the mean itself, SAC: atanh of it, before the tanh squash).
``[0, -1, -1]`` starts at the passive plant (no torque, both muscles silent) instead of SB3's
default mean 0, which is half of each muscle's excitation range and an HG strong enough to stop
the tongue flip: exploring from there PPO never finds the strike (docs/policies.md).
The env is the native SB3 VecEnv (:class:`frogtongue.sb3.FrogtongueSB3VecEnv`) under VecMonitor
and VecNormalize; the VecNormalize statistics are saved beside the policy (``vecnormalize.pkl``
next to ``model.zip``). Checkpoints go to ``DIR/checkpoints``, an EvalCallback on the eval
trials (TongueTrack, by default the held-out ones; each played once per evaluation, one env per
trial: :class:`agents.callbacks.EvalEachTrial`) or fresh prey (PreyStrike; every ``--eval-freq``
env steps, by default a quarter of the run) writes ``DIR/evaluations.npz``, and the best policy
with the VecNormalize statistics of its own moment as ``DIR/best/`` (a folder that
:class:`LoadedPolicy` and ``agents.evaluate`` load; :class:`agents.callbacks.SaveBestPolicy`); logs
are CSV (``DIR/progress.csv``) plus TensorBoard when tensorboard is installed; a progress bar is
shown when tqdm and rich are installed. CPU only.
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import json
import os
import pathlib
import shutil
from typing import Optional, Sequence

import numpy as np

#: The main tasks, on the plant with a mouth: tracking (the comparison's table) and the whole capture.
TRACK = "frogtongue/TongueTrack-v1"
PREY = "frogtongue/PreyCapture-v0"
#: The 2001 model's tasks (kept bit for bit; their configs stay in agents/configs).
TRACK_V0 = "frogtongue/TongueTrack-v0"
PREY_V0 = "frogtongue/PreyStrike-v0"
#: Every env id agents.train has hyperparameters for.
ENVS = (TRACK, PREY, TRACK_V0, PREY_V0, "frogtongue/PreyStrike-v1")
CONFIG_DIR = pathlib.Path(__file__).resolve().parent / "configs"
#: The default split of the shipped set: trials 1 and 2 of each individual train, trial 3 is held out.
TRAIN_TRIALS = ("L-1_t1", "L-1_t2", "L-2_t1", "L-2_t2", "L-3_t1", "L-3_t2")
EVAL_TRIALS = ("L-1_t3", "L-2_t3", "L-3_t3")
#: The split's training trials and trials 4-9 of each individual (synthesized by the set's generator,
#: frogtongue.synth v2; :func:`trials_by_id`), trial by trial: 24 trials, the ``ppo`` row's former training set
#: (agents.compare; docs/policies.md, "More training trials").
AUGMENTED_TRAIN_TRIALS = TRAIN_TRIALS + tuple(f"L-{i}_t{j}" for j in range(4, 10) for i in (1, 2, 3))
#: The split's training trials and 6 more per individual chosen from its trials 4-60 (synthesized) to
#: cover its strikes: farthest-point selection on peak gape, the tongue tip's reach, depth and timing
#: (:func:`agents.coverage.coverage_trials` at its defaults, which tests/test_coverage.py checks), trial
#: by trial: 24 trials, the ``ppo`` row's training set before :data:`WHOLE_STRIKE_TRAIN_TRIALS`
#: (docs/policies.md, "Training trials that cover the strikes").
COVERAGE_TRAIN_TRIALS = TRAIN_TRIALS + (
    "L-1_t50", "L-2_t20", "L-3_t55", "L-1_t16", "L-2_t55", "L-3_t38", "L-1_t17", "L-2_t53", "L-3_t47",
    "L-1_t4", "L-2_t18", "L-3_t26", "L-1_t19", "L-2_t46", "L-3_t43", "L-1_t54", "L-2_t59", "L-3_t41")
#: The same selection on the whole strike, the way back included
#: (:func:`agents.coverage.coverage_trials` with ``features=agents.coverage.whole_strike_features``: also
#: when the tongue tip is back within half its excursion and when the mouth has half closed; checked by
#: tests/test_coverage.py), trial by trial: 24 trials (docs/policies.md, "Covering the way back").
WHOLE_STRIKE_TRAIN_TRIALS = TRAIN_TRIALS + (
    "L-1_t50", "L-2_t20", "L-3_t55", "L-1_t49", "L-2_t53", "L-3_t24", "L-1_t38", "L-2_t33", "L-3_t20",
    "L-1_t17", "L-2_t15", "L-3_t7", "L-1_t41", "L-2_t43", "L-3_t50", "L-1_t53", "L-2_t11", "L-3_t51")
ALGOS = ("ppo", "sac", "tqc", "crossq")
#: Off-policy algorithms with a tanh-squashed Gaussian actor (SAC and its sb3-contrib relatives).
SAC_LIKE = ("sac", "tqc", "crossq")


def algo_class(algo: str):
    """The SB3 class of ``algo``: PPO and SAC from stable-baselines3, TQC and CrossQ from sb3-contrib."""
    if algo in ("tqc", "crossq"):
        import sb3_contrib

        return {"tqc": sb3_contrib.TQC, "crossq": sb3_contrib.CrossQ}[algo]
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def _actor_class(algo: str):
    """The class of the acting network a small export keeps (:func:`export_small`)."""
    if algo == "ppo":
        from stable_baselines3.common.policies import ActorCriticPolicy

        return ActorCriticPolicy
    if algo == "sac":
        from stable_baselines3.sac.policies import Actor
    elif algo == "tqc":
        from sb3_contrib.tqc.policies import Actor
    else:
        from sb3_contrib.crossq.policies import Actor
    return Actor


def is_tracking(env_id: str) -> bool:
    """Whether ``env_id`` is a tracking task (any version of ``frogtongue/TongueTrack``): it takes
    ``trials=`` and is scored against them; other tasks (PreyStrike) draw their own episodes."""
    return env_id.split("/")[-1].startswith("TongueTrack-")


def load_config(algo: str, env_id: str, path: Optional[str] = None) -> dict:
    """The RL-Zoo entry for ``env_id`` in ``path`` (default ``agents/configs/{algo}.yml``)."""
    import yaml

    with open(path or CONFIG_DIR / f"{algo}.yml", encoding="utf-8") as fh:
        cfg = yaml.safe_load(fh)
    if env_id not in cfg:
        raise KeyError(f"no hyperparameters for {env_id!r} in {path or CONFIG_DIR / f'{algo}.yml'}")
    return dict(cfg[env_id])


def trial_family(env_id: str = TRACK) -> Optional[str]:
    """The reference set a tracking env is scored on: the 2001 model's (``"mallett-2001"``,
    frogtongue.synth v1, data/trials-mallett-2001) for the ``-v0`` ids, else the default set of the
    mouth plant (None: frogtongue.synth v2, data/trials)."""
    return "mallett-2001" if env_id.endswith("-v0") else None


def trials_by_id(ids: Sequence[str], env_id: str = TRACK) -> list:
    """The trials ``ids`` of the reference set ``env_id`` tracks (:func:`trial_family`).

    The shipped ones, and more from the set's own generator: an id of a shipped individual with a
    trial number past its shipped ones (``L-1_t4`` when ``L-1_t1..t3`` ship) is that trial made by
    :func:`frogtongue.synth.synthesize_trial` with the set's generator version and seed, so more
    training trials can be drawn without touching the held-out ones (docs/policies.md).
    """
    import frogtongue

    family = trial_family(env_id)
    have = {t.id: t for t in frogtongue.load_trials(family=family)}
    shipped: dict = {}
    for t in have:
        ind, _, k = t.rpartition("_t")
        shipped[ind] = max(shipped.get(ind, 0), int(k) if k.isdigit() else 0)
    out, missing = [], []
    for i in ids:
        ind, sep, k = i.rpartition("_t")
        if i in have:
            out.append(have[i])
        elif sep and k.isdigit() and ind in shipped and int(k) > shipped[ind]:
            out.append(_synthesized(i, family))
        else:
            missing.append(i)
    if missing:
        raise KeyError(f"unknown trial(s) {missing}; shipped: {sorted(have)} (and later trials of those individuals, "
                       f"synthesized)")
    return out


@functools.lru_cache(maxsize=None)
def _synthesized(trial_id: str, family: Optional[str]):
    from frogtongue import synth

    version = "v1" if family == "mallett-2001" else synth.DEFAULT_VERSION
    return synth.synthesize_trial(trial_id, synth.DEFAULT_SEED, version=version).trial


def env_kwargs(env_id: str, trials: Optional[Sequence[str]], extra: Optional[dict] = None) -> dict:
    kw = dict(extra or {})
    if is_tracking(env_id) and trials:
        kw["trials"] = trials_by_id(trials, env_id)
    return kw


def make_venv(env_id: str, n_envs: int, seed: int, trials=None, normalize: bool = True, training: bool = True,
              extra_kwargs: Optional[dict] = None, num_threads: Optional[int] = None, residual=None,
              restarts: Optional[dict] = None):
    """The training (or eval) VecEnv: the native batch under VecMonitor (+ VecNormalize).

    ``residual``: ``(spec, bases)`` (:func:`agents.residual.parse_spec`, ``{trial id: raw actions}``)
    makes the batch raw-action and wraps it in :class:`agents.residual.ResidualVecEnv` (below VecMonitor).
    ``restarts``: :func:`agents.restarts.parse_spec`'s settings wrap the batch in
    :class:`agents.restarts.OwnStateRestarts` (below VecMonitor), seeded with ``seed``.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from frogtongue.sb3 import FrogtongueSB3VecEnv

    kw = env_kwargs(env_id, trials, extra_kwargs)
    if residual is None:
        inner = FrogtongueSB3VecEnv(env_id, num_envs=n_envs, num_threads=num_threads, **kw)
    else:
        from .residual import ResidualMap, ResidualVecEnv, raw_bounds

        spec, bases = residual
        inner = FrogtongueSB3VecEnv(env_id, num_envs=n_envs, num_threads=num_threads, action_mode="raw", **kw)
        low, high = raw_bounds(kw)
        inner = ResidualVecEnv(inner, ResidualMap(bases, low, high, spec["scale"], spec["observe_base"]))
    if restarts is not None:
        if residual is not None:
            raise ValueError("own_state_restarts: not with a residual policy (its bases are indexed from rest)")
        from .restarts import OwnStateRestarts

        inner = OwnStateRestarts(inner, restarts, seed)
    venv = VecMonitor(inner)
    venv.seed(seed)
    if normalize:
        venv = VecNormalize(venv, training=training, norm_obs=True, norm_reward=training, gamma=0.99)
    return venv


def _restart_counts(venv) -> dict:
    """The snapshots taken and restarts made by the :class:`agents.restarts.OwnStateRestarts` in ``venv``."""
    from .restarts import OwnStateRestarts

    v = venv
    while not isinstance(v, OwnStateRestarts):
        v = v.venv
    return {"snapshots": v.snapshots, "restarts": v.restarts}


class LinearSchedule:
    """RL Zoo's ``lin_<value>`` schedule: ``value`` times SB3's progress remaining (1 at the start,
    0 at the end of training). A class rather than a closure, so a saved model unpickles anywhere."""

    def __init__(self, initial: float):
        self.initial = float(initial)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial

    def __repr__(self) -> str:
        return f"lin_{self.initial:g}"


#: The SB3 arguments that take an RL-Zoo ``lin_<value>`` schedule (as rl_zoo3's ExperimentManager).
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


def _schedule(key: str, value):
    """``lin_<float>`` (RL Zoo's linear schedule) as a :class:`LinearSchedule`; other values unchanged."""
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            return LinearSchedule(float(value[4:]))
        except ValueError:
            raise ValueError(f"{key}: a linear schedule is lin_<number>, got {value!r}") from None
    if isinstance(value, str):  # PyYAML reads 1e-3 (no dot) as a string
        try:
            return float(value)
        except ValueError:
            raise ValueError(f"{key}: a number or lin_<number>, got {value!r}") from None
    return value


def _hyper(cfg: dict) -> tuple:
    cfg = dict(cfg)
    for key in SCHEDULE_KEYS:
        if key in cfg:
            cfg[key] = _schedule(key, cfg[key])
    n_envs = int(cfg.pop("n_envs", 8))
    n_timesteps = int(float(cfg.pop("n_timesteps", 100_000)))
    normalize = bool(cfg.pop("normalize", True))
    policy = cfg.pop("policy", "MlpPolicy")
    if isinstance(cfg.get("policy_kwargs"), str):
        cfg["policy_kwargs"] = eval(cfg["policy_kwargs"], {"dict": dict})  # RL-Zoo convention
    cfg.setdefault("device", "cpu")
    return n_envs, n_timesteps, normalize, policy, cfg


#: The RL-Zoo ``callback`` entry that carries the initial action (``{INITIAL_ACTION: {action: [...]}}``).
INITIAL_ACTION = "agents.callbacks.InitialAction"


#: The other callbacks a config may name (RL-Zoo's ``{name: kwargs}``), run by agents.train as by RL Zoo.
CONFIG_CALLBACKS = ("agents.callbacks.LogStdSchedule", "agents.callbacks.PolicyAverage")


def _config_callbacks(entry) -> tuple:
    """``(action, callbacks)`` of an RL-Zoo ``callback`` entry: the InitialAction item's ``action``
    (or None) and instances of the :data:`CONFIG_CALLBACKS` items.

    RL Zoo's format: one callback or a list, each a dotted class name or ``{name: kwargs}``.
    agents.train runs no other callback from a config, so any other name is an error.
    """
    from . import callbacks as cb

    items = entry if isinstance(entry, list) else [entry]
    action, made = None, []
    for item in items:
        name, kwargs = (next(iter(item.items())) if isinstance(item, dict) and len(item) == 1 else (item, {}))
        if name in CONFIG_CALLBACKS:
            if not isinstance(kwargs, dict):
                raise ValueError(f"callback: {name} takes keyword arguments, got {kwargs!r}")
            made.append(getattr(cb, name.rsplit(".", 1)[1])(**kwargs))
            continue
        if name != INITIAL_ACTION:
            raise ValueError(f"callback: agents.train runs only {(INITIAL_ACTION,) + CONFIG_CALLBACKS} from a config, "
                             f"got {item!r}")
        if not isinstance(kwargs, dict) or set(kwargs) != {"action"}:
            raise ValueError(f"callback: {INITIAL_ACTION} takes exactly one argument, action; got {kwargs!r}")
        action = kwargs["action"]
    return action, made


def _env_extras(cfg: dict) -> tuple:
    """Pop ``env_kwargs``, the initial action and RL-Zoo's ``callback`` (not SB3 arguments) from an entry:
    ``(env_kwargs, initial action or None, the other config callbacks)``.

    The initial action is the ``action`` of the :class:`agents.callbacks.InitialAction` entry (RL-Zoo
    format, so ``python -m rl_zoo3.train`` runs the same file) or our own key ``action_init``
    (an override, which wins).
    """
    extra = cfg.pop("env_kwargs", None) or {}
    if isinstance(extra, str):
        extra = eval(extra, {"dict": dict})  # RL-Zoo convention
    if "trials" in extra:
        raise ValueError("env_kwargs: give trials with --train-trials/--eval-trials, not in the config")
    from_callback, made = _config_callbacks(cfg.pop("callback")) if cfg.get("callback") else (None, [])
    init = cfg.pop("action_init", None)
    init = from_callback if init is None else init
    if init is not None:
        init = [float(v) for v in init]
        if not all(-1.0 <= v <= 1.0 for v in init):
            raise ValueError(f"action_init: every entry must be in [-1, 1], got {init}")
    return dict(extra), init, made


def set_initial_action(model, action: Sequence[float]) -> None:
    """Make the untrained policy's mean action ``action`` (normalized) whatever it observes.

    The last layer of the actor gets 1/100 of its weights (so the observation barely moves the
    mean at first; gradients still flow) and the bias that gives ``action``: the mean itself for
    PPO's Gaussian, atanh of it for SAC's (TQC's, CrossQ's) tanh-squashed Gaussian (clipped to
    ±0.95 so the squash stays trainable).
    """
    import torch

    a = np.asarray(action, dtype=np.float32)
    if a.shape != model.action_space.shape:
        raise ValueError(f"action_init: expected {model.action_space.shape[0]} entries, got {a.size}")
    policy = model.policy
    if hasattr(policy, "action_net"):  # PPO / A2C
        layer, bias = policy.action_net, a
    elif hasattr(policy, "actor") and hasattr(policy.actor, "mu"):  # SAC
        layer, bias = policy.actor.mu, np.arctanh(np.clip(a, -0.95, 0.95))
        if isinstance(layer, torch.nn.Sequential):  # gSDE: Linear then Hardtanh(±clip_mean)
            layer = layer[0]
    else:
        raise ValueError(f"action_init: unsupported policy {type(policy).__name__}")
    with torch.no_grad():
        layer.weight.mul_(0.01)
        layer.bias.copy_(torch.as_tensor(bias, dtype=layer.bias.dtype))
    if hasattr(policy, "actor_target"):  # keep SAC's target actor (if any) in step
        policy.actor_target.load_state_dict(policy.actor.state_dict())


def train(algo: str = "ppo", env_id: str = TRACK, *, timesteps: Optional[int] = None, seed: int = 0,
          out: str = "out/train", train_trials: Optional[Sequence[str]] = TRAIN_TRIALS,
          eval_trials: Optional[Sequence[str]] = EVAL_TRIALS, config: Optional[str] = None,
          overrides: Optional[dict] = None, n_envs: Optional[int] = None, eval_freq: Optional[int] = None,
          checkpoints: bool = True, progress_bar: Optional[bool] = None, verbose: int = 0,
          num_threads: Optional[int] = None, config_entry: Optional[dict] = None,
          fit_cache: Optional[str] = None, residual_fit: Optional[dict] = None) -> dict:
    """Train and save ``DIR/model.zip`` + ``DIR/vecnormalize.pkl``; returns paths and settings.

    ``num_threads``: threads of the native env batch (default: all cores); the result does not
    depend on it (the batch is bit-identical on any thread count; torch runs on one thread).
    ``config_entry``: the RL-Zoo entry itself (as :func:`load_config` returns it) instead of
    reading ``config``; :mod:`agents.sweep` ships entries to Ray workers this way.

    A ``residual`` entry (``{scale, observe_base, fit}``, :mod:`agents.residual`) trains a residual
    policy on the open-loop EMG fit of each episode's trial: the fits of the training and eval
    trials (fitter seed = ``seed``) are made first (cached in ``fit_cache`` when given), their raw
    actions saved as ``DIR/residual_bases.npz``, and the settings in ``train.json``;
    ``residual_fit`` (fit settings) replaces the entry's ``fit`` (agents.compare passes its own).
    """
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.logger import configure

    if algo not in ALGOS:
        raise ValueError(f"algo: one of {ALGOS}, got {algo!r}")
    torch.set_num_threads(1)
    cfg = dict(config_entry) if config_entry is not None else load_config(algo, env_id, config)
    cfg.update(overrides or {})
    extra, action_init, cfg_callbacks = _env_extras(cfg)
    from .residual import BASES_FILE, RESIDUAL_KEY, base_actions, fit_settings, parse_spec

    spec = parse_spec(cfg.pop(RESIDUAL_KEY, None))
    from .restarts import RESTARTS_KEY, parse_spec as parse_restarts

    restarts = parse_restarts(cfg.pop(RESTARTS_KEY, None))
    if restarts is not None and (spec is not None or not is_tracking(env_id)):
        raise ValueError(f"own_state_restarts: a tracking env without a residual, got {env_id!r}"
                         + (" with a residual" if spec is not None else ""))
    if spec is not None and residual_fit is not None:
        spec["fit"] = fit_settings(residual_fit)
    cfg_envs, cfg_steps, normalize, policy, hyper = _hyper(cfg)
    n_envs = n_envs or cfg_envs
    timesteps = int(timesteps or cfg_steps)
    if not is_tracking(env_id):
        if spec is not None:
            raise ValueError(f"residual: a residual on the open-loop fit needs a tracking env, got {env_id!r}")
        train_trials = eval_trials = None
    out_dir = pathlib.Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    res_train = res_eval = None
    if spec is not None:
        bases = base_actions(trials_by_id(list(dict.fromkeys(list(train_trials) + list(eval_trials or []))), env_id),
                             seed, spec["fit"], fit_cache)
        np.savez(out_dir / BASES_FILE, **bases)
        res_train = (spec, {k: bases[k] for k in train_trials})
        res_eval = (spec, {k: bases[k] for k in eval_trials or []})
    venv = make_venv(env_id, n_envs, seed, train_trials, normalize, extra_kwargs=extra, num_threads=num_threads,
                     residual=res_train, restarts=restarts)
    cls = algo_class(algo)
    model = cls(policy, venv, seed=seed, verbose=verbose, **hyper)
    if action_init is not None:
        set_initial_action(model, action_init)
    formats = ["csv"] + (["tensorboard"] if importlib.util.find_spec("tensorboard") else [])
    model.set_logger(configure(str(out_dir), formats))
    callbacks = list(cfg_callbacks)
    if checkpoints:
        callbacks.append(CheckpointCallback(save_freq=max(timesteps // (4 * n_envs), 1),
                                            save_path=str(out_dir / "checkpoints"), name_prefix=algo,
                                            save_vecnormalize=normalize))
    if eval_freq != 0:
        from .callbacks import EvalEachTrial, SaveBestPolicy

        save_best = SaveBestPolicy(out_dir / BEST_DIR)
        # No best_model_save_path: SaveBestPolicy writes the best policy (with its statistics);
        # SB3's own best_model.zip would be a second, less usable copy of it.
        eval_kw = dict(best_model_save_path=None, log_path=str(out_dir), deterministic=True, verbose=0,
                       eval_freq=max((eval_freq or timesteps // 4) // n_envs, 1), callback_on_new_best=save_best)
        # Tracking: one env per eval trial, each played once per evaluation; fresh prey: 5 episodes
        # on one env.
        eval_trials = list(dict.fromkeys(eval_trials)) if eval_trials else None
        # Evaluation plays from rest: with restarts, its env carries the same wrapper switched off
        # (SB3's sync_envs_normalization walks the two wrapper stacks side by side).
        off = dict(restarts, probability=0.0, snapshot_probability=0.0) if restarts is not None else None
        eval_env = make_venv(env_id, len(eval_trials) if eval_trials else 1, seed + 10_000, eval_trials, normalize,
                             training=False, extra_kwargs=extra, num_threads=1, residual=res_eval, restarts=off)
        callbacks.append(EvalEachTrial(eval_env, eval_trials, **eval_kw) if eval_trials
                         else EvalCallback(eval_env, n_eval_episodes=5, **eval_kw))
    if progress_bar is None:
        progress_bar = bool(importlib.util.find_spec("tqdm") and importlib.util.find_spec("rich"))
    if callbacks and normalize and eval_freq != 0:
        from stable_baselines3.common.callbacks import BaseCallback

        class _SyncNorm(BaseCallback):  # the eval env uses the training statistics
            def _on_step(self) -> bool:
                callbacks[-1].eval_env.obs_rms = venv.obs_rms
                return True

        callbacks.insert(0, _SyncNorm())
    model.learn(total_timesteps=timesteps, callback=callbacks or None, progress_bar=progress_bar)
    model.save(out_dir / "model.zip")
    if normalize:
        venv.save(str(out_dir / "vecnormalize.pkl"))
    info = {"algo": algo, "env": env_id, "timesteps": timesteps, "seed": seed, "n_envs": n_envs,
            "train_trials": list(train_trials or []), "eval_trials": list(eval_trials or []),
            "hyperparameters": {k: (repr(v) if k == "policy_kwargs" or isinstance(v, LinearSchedule) else v)
                                for k, v in hyper.items()},
            "env_kwargs": extra, "action_init": action_init, "residual": spec,
            "callbacks": [{f"{type(c).__module__}.{type(c).__name__}": c.kwargs} for c in cfg_callbacks],
            "residual_fit_seed": seed if spec is not None else None, "own_state_restarts": restarts,
            "own_state_restart_counts": _restart_counts(venv) if restarts is not None else None,
            "model": str(out_dir / "model.zip"), "vecnormalize": str(out_dir / "vecnormalize.pkl") if normalize else None}
    (out_dir / "train.json").write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    if eval_freq != 0 and save_best.history:
        steps, ret = save_best.history[-1]
        best = dict(info, model=str(out_dir / BEST_DIR / "model.zip"),
                    vecnormalize=str(out_dir / BEST_DIR / "vecnormalize.pkl") if normalize else None,
                    best={"timesteps": steps, "eval_return": ret, "eval_trials": info["eval_trials"],
                          "history": [list(h) for h in save_best.history]})
        (out_dir / BEST_DIR / "train.json").write_text(json.dumps(best, indent=2) + "\n", encoding="utf-8")
        if spec is not None:  # a residual policy acts on its bases: they go with it
            shutil.copy(out_dir / BASES_FILE, out_dir / BEST_DIR / BASES_FILE)
    model.logger.close()
    venv.close()
    if eval_freq != 0:
        eval_env.close()
    return info


#: Where :func:`train` keeps the best policy of its evaluations (``DIR/best``: ``model.zip``, its
#: ``vecnormalize.pkl`` of the same moment and ``train.json`` with a ``best`` record), a folder
#: :class:`LoadedPolicy` and ``agents.evaluate`` load like the run's own.
BEST_DIR = "best"

#: The files of a small exported policy (:func:`export_small`): the acting network alone and the
#: observation statistics, no optimizer state, critic or replay buffer.
SMALL_POLICY = "policy.pt"
SMALL_NORM = "obs_norm.npz"


class _ObsNorm:
    """VecNormalize's frozen observation normalization from its statistics (the same float operations)."""

    def __init__(self, mean, var, epsilon: float, clip_obs: float) -> None:
        self.mean, self.var = np.asarray(mean, np.float64), np.asarray(var, np.float64)
        self.epsilon, self.clip_obs = float(epsilon), float(clip_obs)

    def normalize_obs(self, obs):
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip_obs,
                       self.clip_obs).astype(np.float32)


class LoadedPolicy:
    """A saved SB3 policy with its frozen VecNormalize observation statistics: ``predict(obs)``.

    ``folder`` holds either an :func:`train` output (``model.zip``, ``vecnormalize.pkl``) or a small
    export of one (:func:`export_small`: ``policy.pt`` + ``obs_norm.npz``); both act the same, bit for bit.
    """

    def __init__(self, folder, algo: Optional[str] = None) -> None:
        import pickle

        folder = pathlib.Path(folder)
        meta = json.loads((folder / "train.json").read_text(encoding="utf-8")) if (folder / "train.json").exists() else {}
        algo = algo or meta.get("algo", "ppo")
        #: The env arguments the policy was trained with; evaluation (agents.compare, agents.evaluate)
        #: keeps those that map actions (``max_excitation``), not randomization or reward weights.
        self.env_kwargs = dict(meta.get("env_kwargs") or {})
        self.env_id = meta.get("env")
        #: A residual policy's settings (:mod:`agents.residual`: ``scale``, ``observe_base``, ``fit``), else None:
        #: its actions are residuals on the open-loop fit of the episode's trial (:meth:`on_base`).
        self.residual = meta.get("residual")
        #: The trials it trained on or was evaluated on in training (``train.json``'s ``train_trials`` and
        #: ``eval_trials``): agents.compare's fresh-draw block refuses a policy that has seen one of its trials.
        self.seen_trials = tuple(dict.fromkeys([*(meta.get("train_trials") or []), *(meta.get("eval_trials") or [])]))
        self.folder = folder
        self.norm = None
        if not (folder / "model.zip").exists() and (folder / SMALL_POLICY).exists():
            self.model = _actor_class(algo).load(str(folder / SMALL_POLICY), device="cpu")
            self.model.set_training_mode(False)
            if (folder / SMALL_NORM).exists():
                with np.load(folder / SMALL_NORM) as z:
                    self.norm = _ObsNorm(z["mean"], z["var"], float(z["epsilon"]), float(z["clip_obs"]))
            return
        self.model = algo_class(algo).load(folder / "model.zip", device="cpu")
        if (folder / "vecnormalize.pkl").exists():
            with open(folder / "vecnormalize.pkl", "rb") as fh:
                self.norm = pickle.load(fh)

    def on_base(self, base: np.ndarray):
        """This residual policy on one trial's base action sequence (raw, ``(n_steps, 3)``): a
        raw-action policy (:class:`agents.residual.ResidualPolicy`)."""
        from .residual import ResidualPolicy

        if not self.residual:
            raise ValueError(f"{self.folder}: not a residual policy (train.json has no residual settings)")
        return ResidualPolicy(self, base, self.residual["scale"], self.residual["observe_base"])

    def saved_bases(self) -> dict:
        """The base action sequences saved beside a residual policy (``residual_bases.npz``: the
        open-loop fits of its training and eval trials, fitter seed = the training seed)."""
        from .residual import BASES_FILE

        with np.load(self.folder / BASES_FILE) as z:
            return {k: z[k] for k in z.files}

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float32)
        if self.norm is not None:
            obs = self.norm.normalize_obs(obs)
        return self.model.predict(obs, deterministic=deterministic)


def export_small(src, dst) -> dict:
    """Write the acting part of the policy in ``src`` (an :func:`train` output) to ``dst``.

    ``policy.pt``: PPO's ActorCriticPolicy (SB3's ``policy.save``: weights and constructor
    arguments, no optimizer state) or SAC's actor alone (no critics, no replay buffer);
    ``obs_norm.npz``: the VecNormalize observation mean, variance, epsilon and clip;
    ``train.json``: the training settings (paths dropped). Returns the file sizes in bytes.
    """
    import pickle

    src, dst = pathlib.Path(src), pathlib.Path(dst)
    meta = json.loads((src / "train.json").read_text(encoding="utf-8"))
    algo = meta["algo"]
    model = algo_class(algo).load(src / "model.zip", device="cpu")
    dst.mkdir(parents=True, exist_ok=True)
    (model.policy if algo == "ppo" else model.actor).save(str(dst / SMALL_POLICY))
    if (src / "vecnormalize.pkl").exists():
        with open(src / "vecnormalize.pkl", "rb") as fh:
            vn = pickle.load(fh)
        np.savez(dst / SMALL_NORM, mean=vn.obs_rms.mean, var=vn.obs_rms.var, epsilon=np.float64(vn.epsilon),
                 clip_obs=np.float64(vn.clip_obs))
    from .residual import BASES_FILE

    if (src / BASES_FILE).exists():  # a residual policy's bases: only those of its eval trials travel
        with np.load(src / BASES_FILE) as z:
            keep = [k for k in (meta.get("eval_trials") or z.files) if k in z.files]
            np.savez(dst / BASES_FILE, **{k: z[k] for k in keep})
    small = {k: v for k, v in meta.items() if k not in ("model", "vecnormalize")}
    small["exported_from"] = str(src)
    (dst / "train.json").write_text(json.dumps(small, indent=2) + "\n", encoding="utf-8")
    return {p.name: p.stat().st_size for p in sorted(dst.iterdir())}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n")[0])
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--env", default=TRACK, choices=ENVS)
    p.add_argument("--timesteps", type=int, default=None, help="default: the config's n_timesteps")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, default=None)
    p.add_argument("--out", default=None, help="default: out/train/{algo}_{env}_s{seed}")
    p.add_argument("--config", default=None, help="an RL-Zoo YAML file (default agents/configs/{algo}.yml)")
    p.add_argument("--train-trials", default=",".join(TRAIN_TRIALS))
    p.add_argument("--eval-trials", default=",".join(EVAL_TRIALS))
    p.add_argument("--eval-freq", type=int, default=None,
                   help="env steps between evaluations on the eval trials (default: a quarter of the run; 0: none)")
    p.add_argument("--num-threads", type=int, default=None,
                   help="threads of the native env batch (default: all cores; the result does not depend on it). "
                        "Runs side by side: give each a share of the cores")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    if a.eval_freq is not None and a.eval_freq < 0:
        p.error(f"--eval-freq: must be >= 0, got {a.eval_freq}")
    if a.num_threads is not None and a.num_threads < 1:
        p.error(f"--num-threads: must be >= 1, got {a.num_threads}")
    out = a.out or os.path.join("out", "train", f"{a.algo}_{a.env.split('/')[-1]}_s{a.seed}")
    info = train(a.algo, a.env, timesteps=a.timesteps, seed=a.seed, out=out, config=a.config, n_envs=a.n_envs,
                 train_trials=[t for t in a.train_trials.split(",") if t],
                 eval_trials=[t for t in a.eval_trials.split(",") if t],
                 eval_freq=a.eval_freq, progress_bar=False if a.no_progress else None, verbose=0,
                 num_threads=a.num_threads)
    print(json.dumps(info, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
