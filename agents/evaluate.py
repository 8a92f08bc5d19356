"""Score a saved policy (``agents.train`` output folder) on fresh episodes.

    python -m agents.evaluate DIR [--episodes N] [--seed S] [--trials L-1_t3,...] [--json FILE]

The env is the one the policy was trained on (``train.json``), with its default reward and no
randomization; of the training ``env_kwargs`` only the action mapping (``max_excitation``) and
the plant (``plant``, set by a sweep's plant axis) are kept, as in :mod:`agents.compare`.
TongueTrack: each episode tracks one of ``--trials`` (default: the held-out trials, cycled);
PreyStrike: each episode draws a fresh prey (reset seed ``S + episode``). Prints mean ± 95 % CI (Student t over episodes) of the return, the success
rate (PreyStrike: contact; TongueTrack: tongue-tip RMSE below 2 mm at the reference's frames,
see :func:`agents.compare.score`) and the episode length.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Optional, Sequence

import numpy as np

from .compare import ci95, eval_env_kwargs, rollout, score
from .train import EVAL_TRIALS, PREY, TRACK, LoadedPolicy, trials_by_id


def evaluate(folder, episodes: int = 30, seed: int = 0, trials: Optional[Sequence[str]] = None) -> dict:
    """Run ``episodes`` deterministic episodes of the saved policy; per-episode rows and a summary."""
    import gymnasium as gym

    import frogtongue  # noqa: F401  (registers the env ids)

    folder = pathlib.Path(folder)
    meta = json.loads((folder / "train.json").read_text(encoding="utf-8"))
    env_id = meta["env"]
    if episodes < 1:
        raise ValueError(f"episodes: must be >= 1, got {episodes}")
    policy = LoadedPolicy(folder, meta.get("algo"))
    rows = []
    if env_id == TRACK:
        tr_list = trials_by_id(list(trials or EVAL_TRIALS))
        for k in range(episodes):
            tr = tr_list[k % len(tr_list)]
            ro = rollout(policy, tr, seed=seed + k)
            sc = score(ro, tr)
            rows.append({"episode": k, "trial": tr.id, "return": ro["return"], "success": sc["success"],
                         "length": len(ro["inputs"]), "r2_gape": sc["r2_gape"], "rmse_tongue_mm": sc["rmse_tongue_mm"]})
    elif env_id == PREY:
        env = gym.make(PREY, **eval_env_kwargs(policy))
        for k in range(episodes):
            obs, info = env.reset(seed=seed + k)
            prey = (info["prey_x_m"], info["prey_y_m"])
            ret, n, done = 0.0, 0, False
            while not done:
                action, _ = policy.predict(obs, deterministic=True)
                obs, r, term, trunc, info = env.step(np.asarray(action, np.float32).reshape(3))
                ret += float(r)
                n += 1
                done = term or trunc
            rows.append({"episode": k, "prey_x_m": prey[0], "prey_y_m": prey[1], "return": ret,
                         "success": float(bool(info["is_success"])), "length": n})
        env.close()
    else:
        raise ValueError(f"train.json env: expected {TRACK!r} or {PREY!r}, got {env_id!r}")
    summary = {}
    for key in ("return", "success", "length"):
        m, h = ci95([r[key] for r in rows])
        summary[key] = {"mean": m, "ci95": h}
    return {"policy": str(folder), "env": env_id, "algo": meta.get("algo"), "episodes": episodes, "seed": seed,
            "summary": summary, "rows": rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.evaluate", description=__doc__.split("\n")[0])
    p.add_argument("folder", help="an agents.train output folder (model.zip, vecnormalize.pkl, train.json)")
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--trials", default=",".join(EVAL_TRIALS), help="TongueTrack: trials to cycle through")
    p.add_argument("--json", default=None, help="also write every episode and the summary here")
    a = p.parse_args(argv)
    if a.episodes < 1:
        p.error("--episodes: must be >= 1")
    res = evaluate(a.folder, a.episodes, a.seed, [t for t in a.trials.split(",") if t])
    s = res["summary"]

    def cell(d, fmt):
        return fmt.format(d["mean"]) + (" ± " + fmt.format(d["ci95"]) if np.isfinite(d["ci95"]) else "")

    print(f"{res['algo']} on {res['env']}: {a.episodes} episodes from seed {a.seed} (mean ± 95 % CI)")
    print("| return | success | length |\n|---|---|---|")
    print(f"| {cell(s['return'], '{:.1f}')} | {cell(s['success'], '{:.2f}')} | {cell(s['length'], '{:.1f}')} |")
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(res, indent=2, default=float) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
