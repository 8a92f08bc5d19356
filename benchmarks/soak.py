"""Soak test: many random-action episodes over every environment and preset, single and vectorized,
with domain randomization at its documented extremes; counts crashes, divergences and memory.

    python benchmarks/soak.py                       # 100 000 episodes (docs/benchmarks.md)
    python benchmarks/soak.py --episodes 2000       # a quick check
    python benchmarks/soak.py --json out/soak.json  # also write the report as JSON

What it covers. Every Gymnasium id starting with ``frogtongue/`` (from the registry, so new
environments join automatically) × every preset in ``frogtongue.PRESETS`` (passed as ``plant=``
where the environment takes one) × {a single env from ``gymnasium.make``, a native vector env from
``gymnasium.make_vec``}. Every env is built with the randomization extremes of docs/envs.md
("Domain randomization"): ``muscle_strength_range=(0.5, 2.0)``, ``segment_mass_range=(0.5, 2.0)``,
``initial_angle_noise_rad=0.3``, ``initial_rate_noise_rad_s=10.0`` (each passed only where the
constructor takes it). Actions are drawn per step from a seeded generator: uniform in the action
box, or (one episode in four) bang-bang at its corners.

What it counts.

* ``episodes``: finished episodes (terminated or truncated).
* ``divergences``: episodes that ended with ``info["diverged"]``, each with its env, preset and
  the randomization drawn at reset (``get_state()["spec"]``: muscle strength and segment mass
  multipliers, initial angle and rate offsets). Divergence is a reported outcome, not a crash.
* ``crashes``: any exception from ``reset`` or ``step``, or a non-finite observation or reward;
  must be 0.
* resident memory (``VmRSS``) after the first combination (warm-up: imports, the first envs) and
  at the end, and its growth over the run.

The same ``--seed`` gives the same episodes (everything random comes from seeded generators).
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import platform
import sys
import time
import traceback
from pathlib import Path

import gymnasium as gym
import numpy as np

import frogtongue

#: The domain-randomization extremes documented in docs/envs.md ("Domain randomization").
EXTREMES = {
    "muscle_strength_range": (0.5, 2.0),
    "segment_mass_range": (0.5, 2.0),
    "initial_angle_noise_rad": 0.3,
    "initial_rate_noise_rad_s": 10.0,
}


def rss_mib() -> float:
    """Resident set size of this process (MiB), from /proc (Linux) or the peak from getrusage."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0 if sys.platform == "darwin" else 1024.0)


def env_ids() -> list:
    return sorted(i for i in gym.registry if i.startswith("frogtongue/"))


def constructor_kwargs(env_id: str) -> set:
    """The keyword arguments the env's class accepts."""
    entry = gym.spec(env_id).entry_point
    if isinstance(entry, str):
        module, _, name = entry.partition(":")
        entry = getattr(__import__(module, fromlist=[name]), name)
    return set(inspect.signature(entry).parameters)


def env_kwargs(env_id: str, preset: str) -> dict:
    accepted = constructor_kwargs(env_id)
    kw = {k: v for k, v in EXTREMES.items() if k in accepted}
    if "plant" in accepted:
        kw["plant"] = preset
    return kw


def needs_mouth(env_id: str) -> bool:
    """Envs whose task needs a plant with a mouth (they refuse the 2001 model by design)."""
    return "PreyCapture" in env_id


def combinations() -> list:
    """(env id, preset or None) for every env and preset (None once for an env without ``plant``);
    an env that needs a mouth gets only the presets that have one."""
    out = []
    for env_id in env_ids():
        if "plant" in constructor_kwargs(env_id):
            presets = [p for p in frogtongue.PRESETS
                       if not needs_mouth(env_id) or frogtongue.Plant.preset(p).to_dict().get("bone")]
            out += [(env_id, p) for p in presets]
        else:
            out.append((env_id, None))
    return out


def episode_actions(rng: np.random.Generator, low: np.ndarray, high: np.ndarray, bang: bool, size=None):
    shape = low.shape if size is None else (size,) + low.shape
    if bang:
        return np.where(rng.random(shape) < 0.5, low, high).astype(np.float32)
    return rng.uniform(low, high, shape).astype(np.float32)


class Tally:
    def __init__(self) -> None:
        self.episodes = 0
        self.steps = 0
        self.divergences: list = []
        self.crashes: list = []

    def crash(self, where: str, exc: BaseException | None = None, what: str = "") -> None:
        text = what or "".join(traceback.format_exception_only(type(exc), exc)).strip()
        self.crashes.append({"where": where, "error": text[-2000:]})

    def diverged(self, env_id, preset, mode, state: dict) -> None:
        spec = state.get("spec", {})
        self.divergences.append({"env": env_id, "preset": preset, "mode": mode, "step": state.get("step"),
                                 "muscle_strength": spec.get("muscle_strength"),
                                 "segment_mass": spec.get("segment_mass"),
                                 "q_offset_rad": spec.get("q_offset_rad"),
                                 "u_offset_rad_s": spec.get("u_offset_rad_s"),
                                 **({"prey_xy_m": spec.get("prey_xy_m")} if "prey" in env_id.lower() else {})})


def run_single(env_id, preset, n_episodes, seed, tally: Tally) -> None:
    where = f"{env_id} [{preset}] single"
    env = gym.make(env_id, disable_env_checker=True, **env_kwargs(env_id, preset))
    rng = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    try:
        for ep in range(n_episodes):
            try:
                obs, _ = env.reset(seed=seed + ep)
                bang = rng.random() < 0.25
                while True:
                    obs, reward, terminated, truncated, info = env.step(episode_actions(rng, low, high, bang))
                    tally.steps += 1
                    if not (np.isfinite(obs).all() and math.isfinite(reward)):
                        tally.crash(where, what=f"non-finite observation or reward at episode {ep}")
                        break
                    if terminated or truncated:
                        tally.episodes += 1
                        if info.get("diverged"):
                            tally.diverged(env_id, preset, "single", env.unwrapped.get_state())
                        break
            except Exception as exc:  # noqa: BLE001 - counting crashes is the point
                tally.crash(where, exc)
    finally:
        env.close()


def run_vector(env_id, preset, n_episodes, num_envs, seed, tally: Tally) -> None:
    where = f"{env_id} [{preset}] vector({num_envs})"
    envs = gym.make_vec(env_id, num_envs=num_envs, **env_kwargs(env_id, preset))
    rng = np.random.default_rng(seed)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    try:
        envs.reset(seed=seed)
        bang = rng.random(num_envs) < 0.25
        done_here = 0
        while done_here < n_episodes:
            a = np.where(bang[:, None], episode_actions(rng, low, high, True, num_envs),
                         episode_actions(rng, low, high, False, num_envs))
            try:
                obs, reward, terminated, truncated, info = envs.step(a)
            except Exception as exc:  # noqa: BLE001
                tally.crash(where, exc)
                envs.reset(seed=int(rng.integers(2**31)))
                continue
            tally.steps += num_envs
            if not (np.isfinite(obs).all() and np.isfinite(reward).all()):
                tally.crash(where, what="non-finite observation or reward")
            ended = np.flatnonzero(terminated | truncated)
            for i in ended:
                tally.episodes += 1
                done_here += 1
                if info["diverged"][i]:
                    tally.diverged(env_id, preset, f"vector({num_envs})", envs.get_state(int(i)))
            bang[ended] = rng.random(ended.size) < 0.25
    finally:
        envs.close()


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=100_000, help="total episodes (default 100000)")
    ap.add_argument("--single-share", type=float, default=0.05,
                    help="share of the episodes run on single envs (default 0.05; the rest vectorized)")
    ap.add_argument("--num-envs", type=int, default=64, help="envs per vector env (default 64)")
    ap.add_argument("--rounds", type=int, default=4,
                    help="passes over every combination (default 4): memory after each shows any growth")
    ap.add_argument("--seed", type=int, default=2001)
    ap.add_argument("--json", type=Path, default=None, help="also write the report here")
    args = ap.parse_args(argv)

    combos = combinations()
    per_combo = math.ceil(args.episodes / (len(combos) * args.rounds))
    n_single = max(1, round(per_combo * args.single_share))
    n_vector = max(1, per_combo - n_single)
    print(f"soak: {len(combos)} env x preset combinations x {args.rounds} rounds, {n_single} single + "
          f"{n_vector} vectorized episodes each", flush=True)
    # Warm-up (not counted): every combination once, so imports, caches and the allocator's
    # pools exist before the memory baseline is taken.
    warm = Tally()
    for k, (env_id, preset) in enumerate(combos):
        run_single(env_id, preset, 1, args.seed - 1 - k, warm)
        run_vector(env_id, preset, 1, args.num_envs, args.seed - 1 - k, warm)
    rss_start = rss_mib()
    print(f"  warm-up: {warm.episodes} episodes, {len(warm.crashes)} crashes, RSS {rss_start:.1f} MiB", flush=True)
    tally = Tally()
    tally.crashes += warm.crashes
    rss_rounds = []
    t0 = time.perf_counter()
    for rnd in range(args.rounds):
        for k, (env_id, preset) in enumerate(combos):
            t = time.perf_counter()
            before = tally.episodes
            base = args.seed + 100_000 * rnd + 1000 * k
            run_single(env_id, preset, n_single, base, tally)
            run_vector(env_id, preset, n_vector, args.num_envs, base + 500, tally)
            print(f"  round {rnd + 1} {env_id:28s} {str(preset):18s} {tally.episodes - before:6d} episodes in "
                  f"{time.perf_counter() - t:6.1f} s   divergences {len(tally.divergences):5d}   "
                  f"crashes {len(tally.crashes)}   RSS {rss_mib():7.1f} MiB", flush=True)
        rss_rounds.append(round(rss_mib(), 1))
    wall = time.perf_counter() - t0
    rss_end = rss_mib()
    report = {
        "command": "python benchmarks/soak.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "episodes": tally.episodes,
        "env_steps": tally.steps,
        "wall_s": round(wall, 1),
        "ms_per_episode": round(1e3 * wall / max(tally.episodes, 1), 3),
        "combinations": [f"{e} [{p}]" for e, p in combos],
        "randomization": EXTREMES,
        "divergences": len(tally.divergences),
        "divergence_details": tally.divergences,
        "crashes": len(tally.crashes),
        "crash_details": tally.crashes,
        "rss_after_warmup_mib": round(rss_start, 1),
        "rss_after_each_round_mib": rss_rounds,
        "rss_end_mib": round(rss_end, 1),
        "rss_growth_mib": round(rss_end - rss_start, 1),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
                   f"frogtongue {frogtongue.__version__}",
    }
    print(f"episodes {report['episodes']}  env steps {report['env_steps']}  wall {report['wall_s']} s "
          f"({report['ms_per_episode']} ms/episode)")
    print(f"divergences {report['divergences']}  crashes {report['crashes']}")
    print(f"RSS after warm-up {report['rss_after_warmup_mib']} MiB, after each round {rss_rounds} MiB, "
          f"at end {report['rss_end_mib']} MiB (growth {report['rss_growth_mib']} MiB)")
    for d in tally.divergences[:10]:
        print("  diverged:", json.dumps(d))
    for c in tally.crashes[:10]:
        print("  CRASH:", json.dumps(c))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    return report


if __name__ == "__main__":
    r = main()
    sys.exit(1 if r["crashes"] else 0)
