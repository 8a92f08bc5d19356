"""How much the learned rows move when torch runs other CPU kernels (issue 12 point 6).

    python benchmarks/cpu_kernels.py [--seeds 2] [--ppo-steps 60000] [--sac-steps 10000] [--out out/cpu_kernels]

Runs ``python -m agents.compare --controllers zero,ppo,sac --prey-controllers ""`` once per
``ATEN_CPU_CAPABILITY`` this CPU supports (``default``, ``avx2``, ``avx512``), each in a fresh
process (torch reads the variable at start-up; the capability it really used is printed), and
reports per capability the mean return of each learned controller and, against the first
capability, the largest difference of any (controller, trial, seed) return. Training is
seeded, on one torch thread, and the native env batch is bit-identical on any thread count, so
whatever differs comes from torch's CPU kernels (vectorized float reductions in another order):
a stand-in for the same run on another CPU model. Prints a markdown table; writes
``OUT/cpu_kernels.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def supported() -> list:
    flags = set()
    try:
        for line in open("/proc/cpuinfo", encoding="utf-8"):
            if line.startswith("flags"):
                flags |= set(line.split(":", 1)[1].split())
    except OSError:
        pass
    caps = ["default"]
    if "avx2" in flags:
        caps.append("avx2")
    if {"avx512f", "avx512bw", "avx512vl", "avx512dq"} <= flags:
        caps.append("avx512")
    return caps


def capability(env: dict) -> str:
    code = "import torch; print(torch.backends.cpu.get_cpu_capability())"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True).stdout.strip()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--ppo-steps", type=int, default=60_000)
    p.add_argument("--sac-steps", type=int, default=10_000)
    p.add_argument("--out", default="out/cpu_kernels")
    a = p.parse_args(argv)
    out = pathlib.Path(a.out)
    results = {}
    for cap in supported():
        env = dict(os.environ, ATEN_CPU_CAPABILITY=cap)
        used = capability(env)
        run_dir = out / cap
        cmd = [sys.executable, "-m", "agents.compare", "--controllers", "zero,ppo,sac", "--prey-controllers", "",
               "--seeds", str(a.seeds), "--ppo-steps", str(a.ppo_steps), "--sac-steps", str(a.sac_steps),
               "--out", str(run_dir)]
        print(f"ATEN_CPU_CAPABILITY={cap} (torch uses {used}): {' '.join(cmd[1:])}", file=sys.stderr, flush=True)
        subprocess.run(cmd, env=env, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        with open(run_dir / "results.csv", newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.DictReader(fh) if r["controller"] in ("ppo", "sac")]
        results[cap] = {"torch_capability": used,
                        "returns": {f"{r['controller']} {r['trial']} s{r['seed']}": float(r["return"]) for r in rows}}
    caps = list(results)
    base = results[caps[0]]["returns"]
    lines = ["| ATEN_CPU_CAPABILITY | torch uses | PPO mean return | SAC mean return | max abs diff vs "
             f"{caps[0]} (any run) | runs identical to {caps[0]} |", "|---|---|---|---|---|---|"]
    for cap in caps:
        ret = results[cap]["returns"]
        mean = {c: sum(v for k, v in ret.items() if k.startswith(c)) / max(1, sum(k.startswith(c) for k in ret))
                for c in ("ppo", "sac")}
        diff = max(abs(ret[k] - base[k]) for k in base)
        same = sum(ret[k] == base[k] for k in base)
        lines.append(f"| {cap} | {results[cap]['torch_capability']} | {mean['ppo']:.2f} | {mean['sac']:.2f} | "
                     f"{diff:.3g} | {same}/{len(base)} |")
    table = "\n".join(lines)
    print(table)
    (out / "cpu_kernels.json").write_text(json.dumps({"settings": vars(a), "results": results, "table": table},
                                                     indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
