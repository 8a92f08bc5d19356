"""How far the open-loop policy's env replay strays from the fit's own simulation, per plant.

    python benchmarks/openloop_replay.py [--trials L-1_t3,L-2_t3] [--budgets 12x4,24x20]

For each held-out trial and fit budget (DE population × generations, seed 0): fit the trial
(:func:`frogtongue.fit.fit_trial`), step :class:`agents.openloop.OpenLoopEMGPolicy` through
TongueTrack (``action_mode="raw"``; v0 on the 2001 model's set, v1 on the mouth plant's) and
print the largest tongue-tip and gape difference from :func:`frogtongue.fit.simulate_fit`, and
the tongue tip's x travel (whether the fit found the flip). docs/policies.md quotes it.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import warnings

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def replay_error(env_id: str, tid: str, population: int, generations: int) -> tuple:
    import gymnasium as gym

    from agents.openloop import OpenLoopEMGPolicy
    from agents.train import trials_by_id
    from frogtongue.fit import fit_trial, simulate_fit

    tr = trials_by_id([tid], env_id)[0]
    fit = fit_trial(tr, population=population, generations=generations, seed=0, progress=False)
    pol = OpenLoopEMGPolicy(fit, tr)
    env = gym.make(env_id, trials=[tr], action_mode="raw")
    s = env.unwrapped.observation_structure
    obs, _ = env.reset(seed=0)
    tip, gape, done = [obs[[s["tongue_tip_x"], s["tongue_tip_y"]]]], [obs[s["gape"]]], False
    while not done:
        obs, _, term, trunc, _ = env.step(pol.predict(obs)[0])
        done = term or trunc
        tip.append(obs[[s["tongue_tip_x"], s["tongue_tip_y"]]])
        gape.append(obs[s["gape"]])
    sim = simulate_fit(fit, tr)
    return (float(np.max(np.abs(np.asarray(tip) - sim.tongue_tip_xy_m))),
            float(np.max(np.abs(np.asarray(gape) - sim.gape_rad))), float(np.ptp(sim.tongue_tip_xy_m[:, 0])))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--trials", default="L-1_t3,L-2_t3")
    p.add_argument("--budgets", default="12x4,24x20")
    a = p.parse_args(argv)
    warnings.filterwarnings("ignore", message=".*is out of date", category=DeprecationWarning)
    print("| env | trial | fit pop × gen | max tongue-tip diff mm | max gape diff rad | tongue x travel mm |")
    print("|---|---|---|---|---|---|")
    for env_id in ("frogtongue/TongueTrack-v0", "frogtongue/TongueTrack-v1"):
        for tid in a.trials.split(","):
            for b in a.budgets.split(","):
                pop, gen = (int(v) for v in b.split("x"))
                d_tip, d_gape, travel = replay_error(env_id, tid, pop, gen)
                print(f"| {env_id.split('/')[1]} | {tid} | {pop} × {gen} | {d_tip * 1e3:.2f} | {d_gape:.3f} | "
                      f"{travel * 1e3:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
