"""Learned excitations vs the fitted EMG, quantified (issue 12 point 7).

For each learned controller, seed and held-out trial, from the applied excitations of its
TongueTrack rollout (``info["excitation_gg"]``, ``info["excitation_hg"]``, one per 1 ms step):

- **mouth opening** ``t_open``: the first step at which the rollout's own gape exceeds 10 % of
  its peak (no opening: a peak gape under 5°, and no timing);
- **burst**: the contiguous run of steps around the excitation's peak where it stays at or above
  ``BURST_FRACTION`` (25 %) of the peak above the episode's minimum; onset, offset and peak time
  in ms relative to ``t_open`` (no burst: a peak under ``MIN_PEAK`` excitation above the minimum);
- **cross-correlation** with the open-loop fit of the same trial and seed (the EMG C(t) × its
  fitted scale, as applied by the ``openloop`` row): the Pearson correlation of the two 1 ms
  series at lags within ±``MAX_LAG_MS``, its peak ``xcorr_r`` and the lag ``xcorr_lag_ms`` at
  which it peaks (positive: the learned burst comes later), and ``r0`` at lag 0.

The fitted EMG's own timings (the ``openloop`` row, relative to its own rollout's opening) are
the reference. Per seed the values are averaged over the held-out trials that have them; cells
are mean ± 95 % Student t CI over seeds (:func:`agents.compare.ci95`).
"""

from __future__ import annotations

import pathlib
from typing import Optional, Sequence

import numpy as np

MUSCLES = ("gg", "hg")
OPEN_FRACTION = 0.10
MIN_PEAK_GAPE_RAD = np.deg2rad(5.0)
BURST_FRACTION = 0.25
MIN_PEAK = 1e-3
MAX_LAG_MS = 50
KEYS = ("onset_ms", "peak_ms", "offset_ms", "xcorr_r", "xcorr_lag_ms", "r0")


def mouth_opening_s(time_s: np.ndarray, gape_rad: np.ndarray) -> float:
    """First time the gape exceeds ``OPEN_FRACTION`` of its peak; NaN if the mouth never opens."""
    g = np.asarray(gape_rad, float)
    peak = float(np.max(g))
    if not np.isfinite(peak) or peak < MIN_PEAK_GAPE_RAD:
        return float("nan")
    return float(np.asarray(time_s, float)[int(np.argmax(g >= OPEN_FRACTION * peak))])


def burst(time_s: np.ndarray, e: np.ndarray) -> dict:
    """Onset, peak and offset time (s) of the main burst of ``e`` (NaN if there is none)."""
    e = np.asarray(e, float)
    base = float(np.min(e))
    k = int(np.argmax(e))
    height = float(e[k]) - base
    if height < MIN_PEAK:
        return {"onset_s": float("nan"), "peak_s": float("nan"), "offset_s": float("nan")}
    on = e >= base + BURST_FRACTION * height
    i = k
    while i > 0 and on[i - 1]:
        i -= 1
    j = k
    while j < e.size - 1 and on[j + 1]:
        j += 1
    t = np.asarray(time_s, float)
    return {"onset_s": float(t[i]), "peak_s": float(t[k]), "offset_s": float(t[j])}


def xcorr(a: np.ndarray, b: np.ndarray, max_lag: int = MAX_LAG_MS) -> tuple:
    """(peak Pearson r, lag in samples at the peak, r at lag 0) of ``a`` against ``b``; ``a`` lagging is positive."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)

    def r(x, y):
        if x.size < 3 or np.std(x) == 0.0 or np.std(y) == 0.0:
            return float("nan")
        return float(np.corrcoef(x, y)[0, 1])

    best, lag = float("nan"), 0
    for d in range(-max_lag, max_lag + 1):
        x, y = (a[d:], b[: b.size - d]) if d >= 0 else (a[: a.size + d], b[-d:])
        v = r(x, y)
        if np.isfinite(v) and (not np.isfinite(best) or v > best):
            best, lag = v, d
    return best, lag, r(a, b)


def timings(ro: dict, reference: Optional[dict] = None) -> dict:
    """{muscle: {onset_ms, peak_ms, offset_ms, xcorr_r, xcorr_lag_ms, r0}} of one rollout.

    ``ro``: an :func:`agents.compare.rollout` (``time_s`` has one more entry than ``inputs``;
    input k is applied over step k, so it is timed at ``time_s[k]``); ``reference``: the open-loop
    rollout of the same trial and seed, whose excitations are the fitted EMG C(t) × scale.
    """
    t = np.asarray(ro["time_s"], float)[:-1]
    t_open = mouth_opening_s(np.asarray(ro["time_s"], float), ro["gape_rad"])
    out = {}
    for j, m in enumerate(MUSCLES):
        e = np.asarray(ro["inputs"], float)[:, 1 + j]
        b = burst(t, e)
        d = {k.replace("_s", "_ms"): (v - t_open) * 1e3 for k, v in b.items()}
        if reference is not None:
            c = np.asarray(reference["inputs"], float)[:, 1 + j]
            n = min(c.size, e.size)
            rr, lag, r0 = xcorr(e[:n], c[:n])
            d.update(xcorr_r=rr, xcorr_lag_ms=float(lag) if np.isfinite(rr) else float("nan"), r0=r0)
        else:
            d.update(xcorr_r=float("nan"), xcorr_lag_ms=float("nan"), r0=float("nan"))
        out[m] = d
    return out


def excitation_rows(rollouts: dict, controllers: Sequence[str], reference: str = "openloop") -> list:
    """One row per (controller, muscle, trial, seed) from ``rollouts`` {(controller, trial, seed): rollout}."""
    rows = []
    for (c, tid, s), ro in sorted(rollouts.items()):
        if c not in controllers:
            continue
        ref = rollouts.get((reference, tid, s)) if c != reference else None
        for m, d in timings(ro, ref).items():
            rows.append({"controller": c, "muscle": m, "trial": tid, "seed": s, **d})
    return rows


def summarize(rows: list) -> dict:
    """{controller: {muscle: {key: {mean, ci95, n_seeds}}}}: per-seed means over trials, then mean ± CI."""
    from .compare import ci95

    out = {}
    for c in dict.fromkeys(r["controller"] for r in rows):
        out[c] = {}
        for m in MUSCLES:
            mine = [r for r in rows if r["controller"] == c and r["muscle"] == m]
            seeds = sorted({r["seed"] for r in mine})
            out[c][m] = {}
            for k in KEYS:
                per_seed = []
                for s in seeds:
                    v = [r[k] for r in mine if r["seed"] == s and np.isfinite(r[k])]
                    per_seed.append(float(np.mean(v)) if v else float("nan"))
                mean, h = ci95(per_seed)
                out[c][m][k] = {"mean": mean, "ci95": h, "n_seeds": int(np.sum(np.isfinite(per_seed)))}
    return out


def format_table(summary: dict) -> str:
    labels = {"onset_ms": "onset ms", "peak_ms": "peak ms", "offset_ms": "offset ms", "xcorr_r": "xcorr r (peak)",
              "xcorr_lag_ms": "lag ms", "r0": "r at lag 0"}
    fmts = {"onset_ms": "{:.1f}", "peak_ms": "{:.1f}", "offset_ms": "{:.1f}", "xcorr_r": "{:.2f}",
            "xcorr_lag_ms": "{:.1f}", "r0": "{:.2f}"}

    def cell(d, f):
        if not np.isfinite(d["mean"]):
            return "n/a"
        return f.format(d["mean"]) + (" ± " + f.format(d["ci95"]) if np.isfinite(d["ci95"]) else "") \
            + ("" if d["n_seeds"] else "")

    lines = ["| controller | muscle | " + " | ".join(labels[k] for k in KEYS) + " | seeds |",
             "|" + "---|" * (len(KEYS) + 3)]
    for c, per in summary.items():
        for m in MUSCLES:
            n = max(per[m][k]["n_seeds"] for k in ("onset_ms",))
            label = "EMG C(t) × scale (openloop fit)" if c == "openloop" else c
            lines.append(f"| {label} | {m.upper()} | " + " | ".join(cell(per[m][k], fmts[k]) for k in KEYS)
                         + f" | {n} |")
    return "\n".join(lines)


def plot(summary: dict, path: pathlib.Path, colors: Optional[dict] = None) -> None:
    """Onset–offset bars with the peak marked (mean ± CI over seeds) per controller and muscle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 0.6 + 0.7 * max(len(summary), 2)), squeeze=False)
    for j, m in enumerate(MUSCLES):
        ax = axes[0, j]
        for i, (c, per) in enumerate(summary.items()):
            d = per[m]
            col = (colors or {}).get(c, f"C{i}")
            on, pk, off = (d[k]["mean"] for k in ("onset_ms", "peak_ms", "offset_ms"))
            if not np.isfinite(on):
                continue
            ax.plot([on, off], [i, i], "-", lw=6, color=col, alpha=0.5, solid_capstyle="butt")
            for k, mk in (("onset_ms", "|"), ("peak_ms", "o"), ("offset_ms", "|")):
                h = d[k]["ci95"]
                ax.errorbar(d[k]["mean"], i, xerr=h if np.isfinite(h) else None, fmt=mk, color=col, ms=8, capsize=3)
            r = d["xcorr_r"]["mean"]
            ax.text(max(off, pk) + 3, i, "" if not np.isfinite(r) else f"xcorr r={r:.2f}", va="center", fontsize=8)
        ax.axvline(0.0, color="k", lw=0.8, ls="--")
        ax.set_yticks(range(len(summary)))
        ax.set_yticklabels(["EMG fit" if c == "openloop" else c for c in summary])
        ax.set_xlabel("time from mouth opening (ms)")
        ax.set_title(f"{m.upper()} burst: onset – peak (o) – offset, mean ± 95 % CI over seeds", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
