"""Few-seed statistics of the comparison with ``rliable`` (Agarwal et al. 2021).

Beside the table's mean ± Student-t CI over seeds, :func:`rliable_summary` gives per controller
the interquartile mean (IQM) over every run × task score with a 95 % stratified-bootstrap CI
(runs resampled within each task, ``rliable.library.get_interval_estimates``) and
:func:`performance_profile_plot` draws the performance profile (fraction of runs scoring above τ,
with bootstrap bands). Scores:

- ``norm_return``: the episode return normalized per task by the zero controller's return on it,
  ``1 − R / R_zero`` (every reward term is ≤ 0, so 1 is perfect tracking and 0 the passive plant;
  the zero controller is deterministic, one value per task);
- ``rmse_tongue_mm``: the tongue-tip RMSE (lower is better);
- ``return`` and ``success`` for the PreyCapture block (one task, the episodes of a seed are its runs).

A "run" is one seed and a "task" one held-out trial (PreyCapture: one task, each episode a run),
as in rliable's score matrices of shape (runs, tasks). The bootstrap is seeded: same rows, same CIs.
"""

from __future__ import annotations

import pathlib
from typing import Optional, Sequence

import numpy as np

#: Bootstrap resamples and seed of every interval estimate here.
REPS = 2000
BOOTSTRAP_SEED = 0


def score_matrix(rows: list, controller: str, key: str, tasks: Sequence[str]) -> np.ndarray:
    """rliable's (runs = seeds, tasks) matrix of ``key`` for ``controller``; NaN where missing."""
    mine = [r for r in rows if r["controller"] == controller]
    seeds = sorted({r["seed"] for r in mine})
    m = np.full((len(seeds), len(tasks)), np.nan)
    for r in mine:
        if r["trial"] in tasks:
            m[seeds.index(r["seed"]), list(tasks).index(r["trial"])] = float(r[key])
    return m


def add_normalized_return(rows: list, zero: str = "zero") -> None:
    """Add ``norm_return`` = 1 − return / (zero controller's return on the same trial) to every row."""
    ref = {}
    for r in rows:
        if r["controller"] == zero:
            ref.setdefault(r["trial"], float(r["return"]))
    for r in rows:
        z = ref.get(r["trial"])
        r["norm_return"] = float("nan") if z is None or z == 0.0 else 1.0 - float(r["return"]) / z


def _interval_estimates(score_dict: dict, func) -> tuple:
    """``rliable.library.get_interval_estimates`` with a seeded bootstrap (:data:`BOOTSTRAP_SEED`).

    rliable 1.2's StratifiedBootstrap draws its resamples from NumPy's global generator
    (``np.random.choice`` in ``update_indices``) whatever ``random_state`` says, so the global
    generator is seeded here for the call and its state restored afterwards.
    """
    from rliable import library as rly

    state = np.random.get_state()
    np.random.seed(BOOTSTRAP_SEED)
    try:
        return rly.get_interval_estimates(score_dict, func, reps=REPS)
    finally:
        np.random.set_state(state)


def _iqm_ci(score_dict: dict) -> dict:
    from rliable import metrics

    clean = {c: m for c, m in score_dict.items() if m.size and np.all(np.isfinite(m))}
    if not clean:
        return {}
    point, ci = _interval_estimates(clean, lambda x: np.array([metrics.aggregate_iqm(x)]))
    return {c: {"iqm": float(point[c][0]), "ci_low": float(ci[c][0, 0]), "ci_high": float(ci[c][1, 0])} for c in clean}


def rliable_summary(rows: list, controllers: Sequence[str], tasks: Sequence[str], keys: Sequence[str]) -> dict:
    """{key: {controller: {"iqm", "ci_low", "ci_high"}}} over the (seeds, tasks) score matrices."""
    out = {}
    for key in keys:
        out[key] = _iqm_ci({c: score_matrix(rows, c, key, tasks) for c in controllers})
    return out


def episodes_summary(rows: list, controllers: Sequence[str], keys: Sequence[str]) -> dict:
    """As :func:`rliable_summary` for an env that draws its episodes (one task, each episode × seed a run)."""
    out = {}
    for key in keys:
        out[key] = _iqm_ci({c: np.asarray([[float(r[key])] for r in rows if r["controller"] == c]).reshape(-1, 1)
                            for c in controllers})
    return out


def format_iqm_table(stats: dict, labels: dict, fmts: dict) -> str:
    """A markdown table: one row per controller, one column per key, ``IQM [low, high]``."""
    keys = list(stats)
    ctrls = []
    for k in keys:
        ctrls += [c for c in stats[k] if c not in ctrls]
    lines = ["| controller | " + " | ".join(labels[k] for k in keys) + " |", "|" + "---|" * (len(keys) + 1)]
    for c in ctrls:
        cells = []
        for k in keys:
            d = stats[k].get(c)
            f = fmts[k]
            cells.append("n/a" if d is None else f"{f.format(d['iqm'])} [{f.format(d['ci_low'])}, {f.format(d['ci_high'])}]")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def performance_profile_plot(rows: list, controllers: Sequence[str], tasks: Sequence[str], path: pathlib.Path,
                             key: str = "norm_return", colors: Optional[dict] = None,
                             thresholds: Optional[np.ndarray] = None) -> None:
    """rliable's performance profile of ``key`` (fraction of runs × tasks scoring above τ) with 95 % bands."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import plot_utils

    score_dict = {c: score_matrix(rows, c, key, tasks) for c in controllers}
    score_dict = {c: m for c, m in score_dict.items() if m.size and np.all(np.isfinite(m))}
    if thresholds is None:
        thresholds = np.linspace(0.0, 1.0, 41)
    if not score_dict:
        return
    # rliable.library.create_performance_profile's score distributions, with the seeded bootstrap
    dist, dist_ci = _interval_estimates(score_dict, lambda x: rly.score_distributions(x, thresholds))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cols = {c: (colors or {}).get(c, f"C{i}") for i, c in enumerate(score_dict)}
    plot_utils.plot_performance_profiles(dist, thresholds, performance_profile_cis=dist_ci, colors=cols,
                                         xlabel=r"normalized return $\tau$ (1 − R/R$_{zero}$)", ax=ax)
    ax.legend([plt.Line2D([0], [0], color=cols[c]) for c in score_dict], list(score_dict), fontsize=8, loc="best")
    ax.set_title("performance profile over seeds × held-out trials (rliable, 95 % bootstrap bands)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
