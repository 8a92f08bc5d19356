"""Sweep scaling: the same Ray Tune sweep with one and with two Ray workers (CPUs) on this machine.

    python benchmarks/bench_sweep.py [--sweep agents/configs/sweeps/scaling.yml] [--workers 1,2] [--out DIR]

Each run starts a local Ray with ``--num-cpus W`` (the sweep's trials take one CPU each, so W
trials run at once), runs the sweep into a fresh folder ``DIR/w{W}`` and shuts Ray down. The
table gives the wall clock of the whole run (Ray start and shutdown included: what a user
waits), the mean time one trial spent training and evaluating (grows when trials share cores
or memory bandwidth), and the speed-up over the first row. The result rows of every run are
checked to be identical (a sweep's numbers do not depend on how many workers ran it).
"""

from __future__ import annotations

import argparse
import csv
import os
import pathlib
import platform
import shutil
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    from agents.sweep import run_sweep

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sweep", default=str(ROOT / "agents" / "configs" / "sweeps" / "scaling.yml"))
    p.add_argument("--workers", default="1,2", help="comma-separated CPU counts for the local Ray")
    p.add_argument("--out", default="out/bench_sweep")
    a = p.parse_args(argv)
    workers = [int(w) for w in a.workers.split(",") if w]
    out = pathlib.Path(a.out)
    load_before = os.getloadavg()[0]
    rows, results = [], {}
    for w in workers:
        folder = out / f"w{w}"
        shutil.rmtree(folder, ignore_errors=True)  # a fresh sweep, not a resume
        t0 = time.perf_counter()
        res = run_sweep(a.sweep, str(folder), num_cpus=w, verbose=False)
        wall = time.perf_counter() - t0
        if res["status"] != "complete" or res["failed"]:
            raise SystemExit(f"the sweep with {w} worker(s) did not complete: {res['status']}, {res['failed']}")
        per_trial = [m["train_eval_s"] for m in res["trials"].values()]
        rows.append((w, len(per_trial), wall, sum(per_trial) / len(per_trial)))
        with open(folder / "results.csv", newline="", encoding="utf-8") as fh:
            results[w] = [{k: r[k] for k in ("controller", "trial", "seed", "return")} for r in csv.DictReader(fh)]
    same = all(results[w] == results[workers[0]] for w in workers)
    print(f"{platform.node()}: {os.cpu_count()} CPUs, {platform.python_implementation()} {platform.python_version()}; "
          f"sweep {a.sweep}")
    print("| Ray workers (CPUs) | trials | wall clock s | train+eval s per trial | speed-up |")
    print("|---|---|---|---|---|")
    for w, n, wall, pt in rows:
        print(f"| {w} | {n} | {wall:.1f} | {pt:.1f} | {rows[0][2] / wall:.2f}x |")
    print(f"result rows identical across worker counts: {same}")
    load_after = os.getloadavg()[0]
    busy = max(load_before, load_after) > (os.cpu_count() or 1)
    print(f"1-minute load average before / after: {load_before:.2f} / {load_after:.2f}"
          + (" (above the CPU count: other processes were competing for the cores)" if busy else ""))
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
