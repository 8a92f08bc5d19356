"""Score a saved policy (``agents.train`` output folder) on fresh episodes.

    python -m agents.evaluate DIR [--episodes N] [--seed S] [--trials L-1_t3,...] [--json FILE]
    python -m agents.evaluate --pretrained NAME [...]    # a small policy shipped in agents/pretrained
    python -m agents.evaluate --pretrained list          # their names

The env is the one the policy was trained on (``train.json``), with its default reward and no
randomization; of the training ``env_kwargs`` only the action mapping (``max_excitation``), the
observation's reference lookaheads (``lookahead_s``) and the plant (``plant``, set by a sweep's
plant axis) are kept, as in :mod:`agents.compare`. A
residual policy (:mod:`agents.residual`) acts on the open-loop fit of each trial saved beside it
(``residual_bases.npz``: its training and eval trials), so only those trials can be scored.
TongueTrack: each episode tracks one of ``--trials``, cycled (default :func:`default_trials`: the
policy's own eval trials in its ``train.json`` when they are held out from its training or it trained
on one trial alone -- a ``ppo_trial`` policy's --, else the split's held-out ones);
PreyStrike and PreyCapture: each episode draws a fresh prey (reset seed ``S + episode``). Prints
mean ± 95 % CI (Student t over episodes) of the return, the success rate (PreyStrike: contact;
PreyCapture: the prey inside the closed mouth; TongueTrack: tongue-tip RMSE below 2 mm at the
reference's frames, see :func:`agents.compare.score`), the episode length and the deepest
tongue penetration into bone (``info["penetration_m"]``, mm).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Optional, Sequence

import numpy as np

from .compare import PRETRAINED_DIR, ci95, eval_env_kwargs, rollout, score
from .train import ENVS, EVAL_TRIALS, LoadedPolicy, is_tracking, trials_by_id


def pretrained_names() -> list:
    """The small policies shipped in agents/pretrained (folder names, e.g. ``ppo_s0``, ``prey_ppo_s0``)."""
    if not PRETRAINED_DIR.is_dir():
        return []
    return sorted(p.name for p in PRETRAINED_DIR.iterdir() if (p / "train.json").exists())


def pretrained(name: str) -> pathlib.Path:
    """The folder of the shipped policy ``name`` (a ``KeyError`` naming the shipped ones if unknown)."""
    if name not in pretrained_names():
        raise KeyError(f"no pretrained policy {name!r}; shipped: {', '.join(pretrained_names()) or 'none'}")
    return PRETRAINED_DIR / name


def default_trials(meta: dict) -> list:
    """A tracking policy's default trials, from its ``train.json`` (``meta``): its eval trials when none
    of them is a training trial, or when it trained on one trial alone (a ``ppo_trial`` policy); else
    agents.train.EVAL_TRIALS, the split's held-out trials (e.g. the ``ppo`` row's policy, kept by its
    evaluations on its 24 training trials)."""
    ev, tr = list(meta.get("eval_trials") or []), list(meta.get("train_trials") or [])
    if ev and (not set(ev) & set(tr) or len(tr) == 1):
        return ev
    return list(EVAL_TRIALS)


def evaluate(folder, episodes: int = 30, seed: int = 0, trials: Optional[Sequence[str]] = None) -> dict:
    """Run ``episodes`` deterministic episodes of the saved policy; per-episode rows and a summary."""
    import gymnasium as gym

    import frogtongue  # noqa: F401  (registers the env ids)

    folder = pathlib.Path(folder)
    meta = json.loads((folder / "train.json").read_text(encoding="utf-8"))
    env_id = meta["env"]
    if episodes < 1:
        raise ValueError(f"episodes: must be >= 1, got {episodes}")
    if env_id not in ENVS:
        raise ValueError(f"train.json env: expected one of {ENVS}, got {env_id!r}")
    policy = LoadedPolicy(folder, meta.get("algo"))
    rows = []
    if is_tracking(env_id):
        tr_list = trials_by_id(list(trials or default_trials(meta)), env_id)
        # A residual policy acts on each trial's open-loop fit, saved beside it (no refit).
        bases = policy.saved_bases() if policy.residual else {}
        missing = [t.id for t in tr_list if policy.residual and t.id not in bases]
        if missing:
            raise ValueError(f"trials: {folder} is a residual policy with base actions for {sorted(bases)} only, "
                             f"not {missing}")
        for k in range(episodes):
            tr = tr_list[k % len(tr_list)]
            pol = policy.on_base(bases[tr.id]) if policy.residual else policy
            ro = rollout(pol, tr, seed=seed + k, env_id=env_id, raw=bool(policy.residual))
            sc = score(ro, tr)
            rows.append({"episode": k, "trial": tr.id, "return": ro["return"], "success": sc["success"],
                         "length": len(ro["inputs"]), "r2_gape": sc["r2_gape"], "rmse_tongue_mm": sc["rmse_tongue_mm"],
                         "penetration_mm": sc["penetration_mm"]})
    else:
        env = gym.make(env_id, **eval_env_kwargs(policy))
        for k in range(episodes):
            obs, info = env.reset(seed=seed + k)
            prey = (info["prey_x_m"], info["prey_y_m"])
            ret, n, done, pen = 0.0, 0, False, 0.0
            while not done:
                action, _ = policy.predict(obs, deterministic=True)
                obs, r, term, trunc, info = env.step(np.asarray(action, np.float32).reshape(3))
                ret += float(r)
                n += 1
                pen = max(pen, float(info.get("penetration_m", 0.0)))
                done = term or trunc
            rows.append({"episode": k, "prey_x_m": prey[0], "prey_y_m": prey[1], "return": ret,
                         "success": float(bool(info["is_success"])), "length": n, "penetration_mm": pen * 1e3})
        env.close()
    summary = {}
    for key in ("return", "success", "length"):
        m, h = ci95([r[key] for r in rows])
        summary[key] = {"mean": m, "ci95": h}
    summary["penetration_mm"] = {"max": float(max(r["penetration_mm"] for r in rows))}
    return {"policy": str(folder), "env": env_id, "algo": meta.get("algo"), "episodes": episodes, "seed": seed,
            "summary": summary, "rows": rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.evaluate", description=__doc__.split("\n")[0])
    p.add_argument("folder", nargs="?", default=None,
                   help="an agents.train output folder (model.zip, vecnormalize.pkl, train.json)")
    p.add_argument("--pretrained", default=None, metavar="NAME",
                   help="a small policy shipped in agents/pretrained instead of DIR ('list': their names)")
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--trials", default=None,
                   help="TongueTrack: trials to cycle through (default: the policy's eval trials in its train.json "
                        "when they are held out from its training or it trained on one trial alone, "
                        f"else {','.join(EVAL_TRIALS)})")
    p.add_argument("--json", default=None, help="also write every episode and the summary here")
    a = p.parse_args(argv)
    if a.episodes < 1:
        p.error("--episodes: must be >= 1")
    if a.pretrained == "list":
        print("\n".join(pretrained_names()))
        return 0
    if (a.folder is None) == (a.pretrained is None):
        p.error("give a policy folder or --pretrained NAME (one of them)")
    if a.pretrained is not None:
        try:
            folder = pretrained(a.pretrained)
        except KeyError as exc:
            p.error(f"--pretrained: {exc.args[0]}")
    else:
        folder = pathlib.Path(a.folder)
    res = evaluate(folder, a.episodes, a.seed, [t for t in (a.trials or "").split(",") if t] or None)
    s = res["summary"]

    def cell(d, fmt):
        return fmt.format(d["mean"]) + (" ± " + fmt.format(d["ci95"]) if np.isfinite(d["ci95"]) else "")

    print(f"{res['algo']} on {res['env']}: {a.episodes} episodes from seed {a.seed} (mean ± 95 % CI)")
    print("| return | success | length | max penetration mm |\n|---|---|---|---|")
    print(f"| {cell(s['return'], '{:.1f}')} | {cell(s['success'], '{:.2f}')} | {cell(s['length'], '{:.1f}')} "
          f"| {s['penetration_mm']['max']:.3f} |")
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(res, indent=2, default=float) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
