"""The experiments of Mallett et al. (2001), SIMULATION RESULTS (DESIGN §5), as code.

Each experiment is a function returning an :class:`Outcome`: the paper's statement, what we
measured, a verdict (``"agrees"``, ``"partly"`` or ``"disagrees"``) computed from the numbers
against thresholds stated in :attr:`Outcome.criterion`, a table (one CSV) and a plot (one PNG).
Nothing is hard-coded: every verdict follows from a simulation or fit run here.

=========================  =====================================================================
function                   experiment
=========================  =====================================================================
:func:`table1`             fit the open-loop model to every trial; r² per series and the ranges
:func:`gg_sensitivity`     scale the genioglossus input 0..100; tongue-tip path change
:func:`closing_removed`    drop the closing torque pulse; jaw and tongue path deviations
:func:`momentum_transfer`  the tongue's protraction drive about the symphysis: jaw vs GG
:func:`tongue_shortening`  no initial GG shortening: peak gape and an accordion index
:func:`dynamic_stability`  perturbed initial posture and speeds; does protraction still happen?
=========================  =====================================================================

:func:`run_all` runs them on one plant family and :func:`write_report` writes ``report.md``, the
CSVs and PNGs; :func:`run_plants` runs them on both plants (:data:`PLANT_FAMILIES`: the 2001
model and the mouth plant, each Table 1 on its own reference set) and :func:`write_reports`
writes one report per plant and the verdicts side by side (``frogtongue reproduce``).
Definitions and the measured outcomes: ``docs/experiments.md``.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import time
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from .metrics import SERIES
from .plant import Plant
from .result import SimulationResult

__all__ = [
    "Outcome",
    "VERDICTS",
    "NEGLIGIBLE_FRACTION",
    "PAPER_R2_RANGES",
    "RANGE_TOLERANCE",
    "GG_SCALES",
    "protraction_window",
    "path_change",
    "tongue_inertia_about_symphysis",
    "momentum_terms",
    "table1",
    "gg_sensitivity",
    "closing_removed",
    "momentum_transfer",
    "tongue_shortening",
    "dynamic_stability",
    "run_all",
    "run_plants",
    "PLANT_FAMILIES",
    "side_by_side_table",
    "write_report",
    "write_reports",
    "summary_table",
]

VERDICTS = ("agrees", "partly", "disagrees")

#: A tongue-tip (or jaw-tip) path change is "negligible" when its RMS distance to the reference
#: path stays under this fraction of the reference path's own RMS excursion from its start over
#: the same window. Why 15 %: it is the tolerance the test suite already uses for "nearly
#: unchanged" (tests/test_physics.py), it is ~100x the numerical floor (halving the RK4 step moves
#: the tip by ~0.02 mm RMS, measured in :func:`gg_sensitivity`), and the paper's tongue-tip r²
#: vary from 0.01 to 0.99, so no finer resolution of "a path" can be read from it.
NEGLIGIBLE_FRACTION = 0.15

#: The paper's ranges of r² (Table 1 as summarised in the text).
PAPER_R2_RANGES = {"gape": (0.84, 0.99), "jaw_x": (0.52, 0.99), "jaw_y": (0.85, 0.99),
                   "tongue_x": (0.01, 0.97), "tongue_y": (0.11, 0.99)}
#: How far (in r²) our range's ends may lie from the paper's for "agrees": the paper's ranges come
#: from 2-3 trials of each of 3 frogs, so their ends are uncertain by about this much.
RANGE_TOLERANCE = 0.15
SERIES_LABELS = {"gape": "gape", "jaw_x": "jaw x", "jaw_y": "jaw y", "tongue_x": "tongue x", "tongue_y": "tongue y"}

#: The genioglossus scale factors swept (the paper: 0..100).
GG_SCALES = (0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)

DURATION_S = 0.2
RATE_HZ = 1000.0


# --------------------------------------------------------------------------------------------
# The outcome record
# --------------------------------------------------------------------------------------------

@dataclasses.dataclass
class Outcome:
    """One experiment's result.

    ``rows`` is the CSV table (a list of dicts with the same keys); ``details`` the headline
    numbers; ``claims`` the paper's sub-statements, each ``(statement, measured, verdict)``.
    """

    key: str
    number: int
    title: str
    paper: str
    definition: str
    criterion: str
    measured: str
    verdict: str
    rows: list
    details: dict
    claims: list = dataclasses.field(default_factory=list)
    elapsed_s: float = 0.0
    plotter: Optional[Callable[[str], None]] = dataclasses.field(default=None, repr=False)

    def plot(self, path: str) -> None:
        """Write this experiment's PNG."""
        if self.plotter is None:
            raise ValueError(f"{self.key}: no plot")
        self.plotter(path)

    def write_csv(self, path: str) -> None:
        if not self.rows:
            raise ValueError(f"{self.key}: no rows")
        keys = list(self.rows[0])
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=keys, lineterminator="\n")
            w.writeheader()
            for row in self.rows:
                w.writerow({k: _csv_value(row.get(k)) for k in keys})

    def console(self) -> str:
        lines = [f"[{self.number}] {self.title}",
                 f"    paper:    {self.paper}",
                 f"    measured: {self.measured}"]
        for statement, measured, verdict in self.claims:
            lines.append(f"      - {statement}: {measured} -> {verdict}")
        lines.append(f"    verdict:  {self.verdict.upper()}  ({self.elapsed_s:.1f} s)")
        return "\n".join(lines)


def _csv_value(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(float(v)) else repr(float(v))
    if v is None:
        return ""
    return v


def _combine(verdicts: Sequence[str]) -> str:
    if all(v == "agrees" for v in verdicts):
        return "agrees"
    if all(v == "disagrees" for v in verdicts):
        return "disagrees"
    return "partly"


def _yes(ok: bool) -> str:
    return "agrees" if ok else "disagrees"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# --------------------------------------------------------------------------------------------
# Shared measurements
# --------------------------------------------------------------------------------------------

#: The paper's experiments run on the 2001 model unless a plant is given.
PAPER_PRESET = "mallett-2001"


#: The two plants ``frogtongue reproduce`` runs the experiments on, in order: the 2001 model (the
#: paper's) and the plant with the mouth (the default). Each Table 1 fits its own reference set.
PLANT_FAMILIES = ("mallett-2001", "litoria-caerulea")


def _default_plant(plant: Optional[Plant]) -> Plant:
    return plant if plant is not None else Plant.preset(PAPER_PRESET)


def _has_mouth(plant: Plant) -> bool:
    return bool(plant.to_dict().get("bone"))


def _strike(plant: Plant, **kw) -> SimulationResult:
    kw.setdefault("output_rate_hz", RATE_HZ)
    return plant.simulate(kw.pop("duration_s", DURATION_S), **kw)


def protraction_window(result: SimulationResult) -> tuple:
    """``(t_open, t_reach)``: the first sample with an opening (negative) jaw torque, and the time
    of the tongue tip's maximum anterior reach (largest x) after it."""
    t = result.time_s
    opening = np.flatnonzero(result.jaw_torque_n_m < 0.0)
    t_open = float(t[opening[0]]) if opening.size else float(t[0])
    after = t >= t_open
    tip_x = np.where(after, result.tongue_tip_xy_m[:, 0], -np.inf)
    return t_open, float(t[int(np.argmax(tip_x))])


def _window(result: SimulationResult, t0: float, t1: float) -> np.ndarray:
    t = result.time_s
    return (t >= t0 - 1e-12) & (t <= t1 + 1e-12)


def path_change(path: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> dict:
    """RMS and maximum distance between two (N, 2) paths on ``mask``, and the reference path's RMS
    excursion from its first point there (all in m)."""
    d = np.linalg.norm(path[mask] - reference[mask], axis=1)
    ref = reference[mask]
    excursion = float(np.sqrt(np.mean(np.sum((ref - ref[0]) ** 2, axis=1))))
    rms = float(np.sqrt(np.mean(d ** 2)))
    return {"rms_m": rms, "max_m": float(np.max(d)), "excursion_m": excursion,
            "relative": rms / excursion if excursion > 0 else float("inf")}


def _tongue_masses(plant: Plant) -> tuple:
    segs = plant.segments[1:]
    return (np.array([s["mass_kg"] for s in segs]), np.array([s["inertia_kg_m2"] for s in segs]))


def tongue_inertia_about_symphysis(result: SimulationResult, plant: Plant) -> np.ndarray:
    """Moment of inertia (kg·m²) of the tongue segments about the moving symphysis, per sample."""
    m, inertia = _tongue_masses(plant)
    s = result.jaw_tip_xy_m
    com = result.com_xy_m[:, 1:, :]
    return (inertia[None, :] + m[None, :] * np.sum((com - s[:, None, :]) ** 2, axis=2)).sum(axis=1)


def tongue_length(result: SimulationResult) -> np.ndarray:
    """End-to-end length of the tongue (symphysis to tip), m."""
    return np.linalg.norm(result.tongue_tip_xy_m - result.jaw_tip_xy_m, axis=1)


def _cumtrapz(f: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(t))])


def momentum_terms(result: SimulationResult, plant: Plant) -> dict:
    """The tongue's angular-momentum balance about the moving symphysis S, per sample (N·m):

    dH_T/dt = limit + Σ_muscles M_j + D_jaw,  D_jaw = −m_T (c_T − S) × a_S

    ``limit`` is the symphysis joint-limit torque, ``M_j`` muscle j's generalized force on the
    symphysis coordinate (its moment about S), ``D_jaw`` the inertial drive of the accelerating
    symphysis (``a_S`` from the jaw's angle, rate and the differentiated rate). On a plant with a
    mouth (bones) the tongue-bone contact forces add a term ``contact``: their generalized force on
    the symphysis coordinate, i.e. their moment about S. Also returns
    ``H`` (kg·m²/s), ``t`` and the integrated residual ``H − H_0 − ∫ rhs dt``.
    """
    m, _ = _tongue_masses(plant)
    m_t = float(m.sum())
    t = result.time_s
    theta, omega = result.theta_rad[:, 0], result.omega_rad_s[:, 0]
    alpha = np.gradient(omega, t)
    jaw_len = plant.segments[0]["length_m"]
    a_s = jaw_len * np.stack([-np.sin(theta) * alpha - np.cos(theta) * omega ** 2,
                              np.cos(theta) * alpha - np.sin(theta) * omega ** 2], axis=1)
    c_t = (result.com_xy_m[:, 1:, :] * m[None, :, None]).sum(axis=1) / m_t
    rel = c_t - result.jaw_tip_xy_m
    terms = {"jaw": -m_t * (rel[:, 0] * a_s[:, 1] - rel[:, 1] * a_s[:, 0]),
             "limit": np.asarray(result.limit_torque_n_m[:, 1], dtype=float)}
    for j, name in enumerate(result.muscle_names):
        terms[name] = np.asarray(result.muscle_generalized_force_n_m[:, j, 1], dtype=float)
    if _has_mouth(plant) and "contact_generalized_force_n_m" in result:
        terms["contact"] = np.asarray(result.contact_generalized_force_n_m[:, 1], dtype=float)
    h = np.asarray(result.angular_momentum_tongue_symphysis_kg_m2_s, dtype=float)
    rhs = sum(terms.values())
    return {"t": t, "H": h, "terms": terms, "rhs": rhs, "residual": (h - h[0]) - _cumtrapz(rhs, t)}


def _momentum_run(plant: Plant, **kw) -> SimulationResult:
    """A strike at the resolution the balance needs: RK4 at 10 µs, 100 kHz output."""
    return _strike(plant, dt_s=1e-5, output_rate_hz=1e5, **kw)


def _decompose(result: SimulationResult, plant: Plant) -> dict:
    """Protracting impulses over the protraction window (see :func:`momentum_transfer`)."""
    mt = momentum_terms(result, plant)
    t0, t1 = protraction_window(result)
    w = _window(result, t0, t1)
    t = mt["t"][w]
    out = {"t_open_s": t0, "t_reach_s": t1, "protracting": {}, "net": {}}
    for name, f in mt["terms"].items():
        out["protracting"][name] = float(np.trapezoid(np.clip(-f[w], 0.0, None), t))
        out["net"][name] = float(np.trapezoid(-f[w], t))
    h = mt["H"][w]
    res = mt["residual"][w] - mt["residual"][w][0]
    out["delta_h"] = float(h[-1] - h[0])
    out["residual_rel"] = float(np.max(np.abs(res)) / max(np.max(np.abs(h - h[0])), 1e-300))
    j_jaw, j_gg = out["protracting"]["jaw"], out["protracting"].get("gg", 0.0)
    out["share_jaw"] = j_jaw / (j_jaw + j_gg) if j_jaw + j_gg > 0 else float("nan")
    out["series"] = mt
    out["mask"] = w
    return out


# --------------------------------------------------------------------------------------------
# (1) Table 1
# --------------------------------------------------------------------------------------------

def table1(trials: Optional[Sequence] = None, *, population: int = 32, generations: int = 40, seed: int = 0,
           progress: bool = False, family: Optional[str] = None) -> Outcome:
    """Fit :func:`frogtongue.fit.fit_trial` to every trial (each with its individual's preset) and
    tabulate r² per series beside the paper's ranges.

    ``trials`` default: the shipped reference set of ``family`` (or, without a family, the default
    set: the mouth plant's). Each trial is fitted with its individual's preset in ``family``
    (default: :func:`frogtongue.fit.trial_family`, the family that made a shipped trial).

    Verdict, per series (r² rounded to 2 decimals, as printed): *agrees* if our min–max range
    overlaps the paper's and both ends lie within :data:`RANGE_TOLERANCE` of the paper's ends;
    *partly* if the ranges only overlap; *disagrees* if they are disjoint. Two
    orderings the paper states are checked too: the tongue tip is predicted less well than gape and
    jaw (median tongue r² < median gape/jaw r²), and tongue y better than tongue x (medians).
    """
    from . import fit as fitmod
    from .trial import load_trials

    t_start = time.perf_counter()
    if trials is None:
        trials = load_trials() if family is None else load_trials(family=family)
    trials = list(trials)
    fits = []
    for tr in trials:
        plant = fitmod.plant_for_trial(tr, family)
        # One plain rand/1/bin DE run (F 0.7, CR 0.9; no restarts, no polish): the budget and
        # algorithm docs/experiments.md reports (frogtongue fit's defaults moved on since).
        fits.append((tr, plant, fitmod.fit_trial(tr, plant, population=population, generations=generations,
                                                 restarts=1, polish_evaluations=0, strategy="rand1bin", mutation=0.7,
                                                 crossover=0.9, seed=seed, progress=progress)))
    rows = []
    for tr, plant, f in fits:
        p = f.params
        row = {"trial": tr.id, "individual": tr.individual, "plant": plant.name}
        for k in SERIES:
            row[f"r2_{k}"] = f.r2[k]
        row["rmse_gape_deg"] = math.degrees(f.rmse["gape"]) if f.rmse["gape"] is not None else None
        for k in SERIES[1:]:
            row[f"rmse_{k}_mm"] = f.rmse[k] * 1e3 if f.rmse[k] is not None else None
        row.update({"opening_torque_dyn_cm": p["opening_torque_dyn_cm"], "opening_onset_ms": p["opening_onset_s"] * 1e3,
                    "closing_torque_dyn_cm": p["closing_torque_dyn_cm"], "closing_onset_ms": p["closing_onset_s"] * 1e3})
        for m in f.muscles:
            row[f"scale_{m}"] = p[f"scale_{m}"]
        row.update({"score": f.score, "evaluations": f.evaluations, "fit_s": f.elapsed_s})
        rows.append(row)

    ranges = {}
    claims = []
    verdicts = []
    for k in SERIES:
        v = np.array([r[f"r2_{k}"] for r in rows if r[f"r2_{k}"] is not None], dtype=float)
        lo, hi = PAPER_R2_RANGES[k]
        if v.size == 0:
            ranges[k] = (float("nan"), float("nan"), float("nan"))
            verdict = "disagrees"
        else:
            mn, mx, med = float(v.min()), float(v.max()), float(np.median(v))
            ranges[k] = (mn, mx, med)
            a, b = round(mn, 2), round(mx, 2)  # compared as the paper prints them
            overlap = a <= hi and b >= lo
            close = abs(a - lo) <= RANGE_TOLERANCE and abs(b - hi) <= RANGE_TOLERANCE
            verdict = "agrees" if overlap and close else ("partly" if overlap else "disagrees")
        verdicts.append(verdict)
        claims.append((f"{SERIES_LABELS[k]} r² {lo:.2f}–{hi:.2f}",
                       f"{ranges[k][0]:.2f}–{ranges[k][1]:.2f} (median {ranges[k][2]:.2f})", verdict))
    med = {k: ranges[k][2] for k in SERIES}
    jaw_med = float(np.nanmedian([r[f"r2_{k}"] for r in rows for k in ("gape", "jaw_x", "jaw_y")
                                  if r[f"r2_{k}"] is not None] or [np.nan]))
    tng_med = float(np.nanmedian([r[f"r2_{k}"] for r in rows for k in ("tongue_x", "tongue_y")
                                  if r[f"r2_{k}"] is not None] or [np.nan]))
    c2 = _yes(tng_med < jaw_med)
    c3 = _yes(med["tongue_y"] > med["tongue_x"])
    claims.append(("tongue tip predicted less well than gape and jaw",
                   f"median r² tongue {tng_med:.2f} vs gape/jaw {jaw_med:.2f}", c2))
    claims.append(("tongue y predicted better than tongue x",
                   f"median r² y {med['tongue_y']:.2f} vs x {med['tongue_x']:.2f}", c3))
    verdicts += [c2, c3]
    verdict = _combine(verdicts)
    measured = ", ".join(f"{SERIES_LABELS[k]} {ranges[k][0]:.2f}–{ranges[k][1]:.2f}" for k in SERIES) + \
        f" over {len(rows)} trials (budget {population}×{generations})"
    details = {"ranges": ranges, "population": population, "generations": generations, "seed": seed,
               "n_trials": len(rows), "synthetic": all(getattr(tr, "is_synthetic", False) for tr in trials)}

    def plotter(path: str) -> None:
        plt = _plt()
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [1.3, 1]})
        ax = axes[0]
        for i, k in enumerate(SERIES):
            lo, hi = PAPER_R2_RANGES[k]
            ax.add_patch(plt.Rectangle((i - 0.32, lo), 0.64, hi - lo, color="0.85", zorder=0,
                                       label="paper's range" if i == 0 else None))
            v = [r[f"r2_{k}"] for r in rows]
            xs = i + np.linspace(-0.2, 0.2, max(len(v), 1))
            for x, y, r in zip(xs, v, rows):
                if y is not None:
                    ax.plot(x, y, "o", ms=5, color={"L-1": "C0", "L-2": "C1", "L-3": "C2"}.get(r["individual"], "C3"))
        for ind, c in (("L-1", "C0"), ("L-2", "C1"), ("L-3", "C2")):
            ax.plot([], [], "o", color=c, label=ind)
        ax.set_xticks(range(len(SERIES)), [SERIES_LABELS[k] for k in SERIES])
        ax.set_ylim(min(-0.05, min((r[f"r2_{k}"] for r in rows for k in SERIES if r[f"r2_{k}"] is not None),
                                   default=0.0) - 0.05), 1.02)
        ax.set_ylabel("r²")
        ax.set_title("r² per series and trial (grey: the paper's range)")
        ax.legend(fontsize=8, loc="lower left")
        ax = axes[1]
        to = [r["opening_torque_dyn_cm"] for r in rows]
        tc = [r["closing_torque_dyn_cm"] for r in rows]
        ax.add_patch(plt.Rectangle((345, 271), 585 - 345, 549 - 271, color="0.85", zorder=0, label="paper's ranges"))
        ax.scatter(to, tc, c=[{"L-1": "C0", "L-2": "C1", "L-3": "C2"}.get(r["individual"], "C3") for r in rows])
        for r in rows:
            ax.annotate(r["trial"], (r["opening_torque_dyn_cm"], r["closing_torque_dyn_cm"]), fontsize=7)
        ax.set_xlabel("opening torque T_o (dyn·cm)")
        ax.set_ylabel("closing torque T_c (dyn·cm)")
        ax.set_title("fitted torques")
        ax.legend(fontsize=8)
        fig.suptitle(f"(1) Table 1: open-loop fits, DE {population}×{generations}, seed {seed}")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)

    return Outcome(
        key="table1", number=1, title="Table 1: open-loop fits per trial",
        paper="r² gape 0.84–0.99, jaw x 0.52–0.99, jaw y 0.85–0.99, tongue x 0.01–0.97, tongue y 0.11–0.99; "
              "tongue predicted less well than the jaw, and y better than x",
        definition="fit_trial (T_o, t_o, T_c, t_c, EMG scales; DE, paper bounds) on every trial with its "
                   "individual's preset; r² (Pearson, 120 Hz) per series",
        criterion=f"per series: agrees if our r² range overlaps the paper's and both ends are within "
                  f"{RANGE_TOLERANCE:g} of the paper's, partly if they only overlap, disagrees if disjoint; plus the "
                  "two orderings (medians)",
        measured=measured, verdict=verdict, rows=rows, details=details, claims=claims,
        elapsed_s=time.perf_counter() - t_start, plotter=plotter)


# --------------------------------------------------------------------------------------------
# (2) Genioglossus sensitivity
# --------------------------------------------------------------------------------------------

def gg_sensitivity(plant: Optional[Plant] = None, scales: Sequence[float] = GG_SCALES, *,
                   large_scale: float = 10.0) -> Outcome:
    """Scale the GG input of the default strike (``excitation_scale={"gg": s}``) and measure the
    tongue-tip path change against the scale-1 path over the protraction window of the scale-1
    strike (mouth opening to maximum anterior reach).

    Claims checked: (a) at s = 0 the change is negligible; (b) for every 0 < s < 10 it is
    negligible; (c) for every s ≥ 10 it is not (large GG drive moves the tongue, "hard to control").
    "Negligible": RMS change < :data:`NEGLIGIBLE_FRACTION` × the scale-1 path's RMS excursion.
    """
    t_start = time.perf_counter()
    plant = _default_plant(plant)
    base = _strike(plant)
    t0, t1 = protraction_window(base)
    w = _window(base, t0, t1)
    jaw_len = float(np.hypot(*base.jaw_tip_xy_m[0]))
    gg_peak = float(np.max(base.muscle("gg", "excitation")))
    # the numerical floor: halving the physics step
    fine = _strike(plant, dt_s=5e-5)
    floor = path_change(fine.tongue_tip_xy_m, base.tongue_tip_xy_m, w)
    runs, rows = {}, []
    threshold = NEGLIGIBLE_FRACTION * path_change(base.tongue_tip_xy_m, base.tongue_tip_xy_m, w)["excursion_m"]
    for s in scales:
        r = base if s == 1.0 else _strike(plant, excitation_scale={"gg": float(s)})
        runs[float(s)] = r
        c = path_change(r.tongue_tip_xy_m, base.tongue_tip_xy_m, w)
        summ = r.summary()
        rows.append({"gg_scale": float(s), "peak_excitation": float(np.max(r.muscle("gg", "excitation"))),
                     "peak_gg_force_mn": float(np.max(r.muscle("gg", "muscle_force_n"))) * 1e3,
                     "tip_rms_change_mm": c["rms_m"] * 1e3, "tip_max_change_mm": c["max_m"] * 1e3,
                     "relative_change": c["relative"], "negligible": bool(c["rms_m"] < threshold),
                     "reach_mm": summ["tongue_reach_m"] * 1e3, "peak_gape_deg": summ["peak_gape_deg"]})
    by = {r["gg_scale"]: r for r in rows}
    small = [r for r in rows if 0.0 < r["gg_scale"] < large_scale]
    large = [r for r in rows if r["gg_scale"] >= large_scale]
    first = next((r["gg_scale"] for r in rows if r["gg_scale"] > 0 and not r["negligible"]), float("nan"))
    ca = _yes(0.0 in by and by[0.0]["negligible"])
    cb = _yes(all(r["negligible"] for r in small))
    cc = _yes(bool(large) and all(not r["negligible"] for r in large))
    thr_mm = threshold * 1e3
    zero = by.get(0.0)
    claims = [
        ("unchanged at scale 0", f"RMS change {zero['tip_rms_change_mm']:.2f} mm vs threshold {thr_mm:.2f} mm"
         if zero else "not run", ca),
        (f"negligible below {large_scale:g}",
         f"first non-negligible scale {first:g} (peak C = {first * gg_peak:.2g})" if math.isfinite(first)
         else "all negligible", cb),
        (f"large drive (≥ {large_scale:g}) moves the tongue / hard to control",
         "RMS change " + ", ".join(f"{r['tip_rms_change_mm']:.1f}" for r in large) + " mm; reach "
         + ", ".join(f"{r['reach_mm']:.1f}" for r in large) + " mm", cc),
    ]
    verdict = _combine([ca, cb, cc])
    measured = (f"tip path RMS change (mm) at s = " + ", ".join(f"{r['gg_scale']:g}: {r['tip_rms_change_mm']:.2f}"
                                                                 for r in rows)
                + f"; negligible < {thr_mm:.2f} mm; first non-negligible s = {first:g}")
    details = {"threshold_mm": thr_mm, "excursion_mm": threshold / NEGLIGIBLE_FRACTION * 1e3,
               "first_non_negligible_scale": first, "numerical_floor_rms_mm": floor["rms_m"] * 1e3,
               "window_s": (t0, t1), "gg_peak_excitation_at_scale_1": gg_peak, "by_scale": by}

    def plotter(path: str) -> None:
        plt = _plt()
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
        ax = axes[0]
        pos = [r for r in rows if r["gg_scale"] > 0]
        ax.plot([r["gg_scale"] for r in pos], [r["tip_rms_change_mm"] for r in pos], "o-", label="RMS change")
        ax.plot([r["gg_scale"] for r in pos], [r["tip_max_change_mm"] for r in pos], "s--", label="max change")
        if zero:
            ax.axhline(zero["tip_rms_change_mm"], color="C2", ls=":", label=f"scale 0: RMS {zero['tip_rms_change_mm']:.2f} mm")
        ax.axhline(thr_mm, color="k", lw=0.8, label=f"negligible < {thr_mm:.2f} mm")
        ax.axvline(large_scale, color="0.5", ls="--", lw=0.8, label=f"paper: negligible below {large_scale:g}")
        ax.set_xscale("log")
        ax.set_xlabel("GG excitation scale factor (log)")
        ax.set_ylabel("tongue-tip path change (mm)")
        ax.set_title(f"path change vs the scale-1 path, {t0 * 1e3:.0f}–{t1 * 1e3:.0f} ms")
        ax.legend(fontsize=8)
        ax = axes[1]
        cmap = plt.get_cmap("viridis")
        for i, (s, r) in enumerate(runs.items()):
            m = _window(r, t0, t1)
            tip = r.tongue_tip_xy_m[m] * 1e3
            ax.plot(tip[:, 0], tip[:, 1], color=cmap(i / max(len(runs) - 1, 1)), lw=2.2 if s == 1.0 else 1.0,
                    label=f"s = {s:g}")
        ax.axvline(jaw_len * 1e3, color="0.6", ls=":", lw=0.8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x, anterior (mm)")
        ax.set_ylabel("y, dorsal (mm)")
        ax.set_title("tongue-tip paths (dotted: resting jaw tip)")
        ax.legend(fontsize=7, ncol=2)
        fig.suptitle("(2) genioglossus sensitivity")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)

    return Outcome(
        key="gg_sensitivity", number=2, title="Genioglossus sensitivity (GG scale 0..100)",
        paper="GG has a negligible effect on the tongue-tip path below a scale of 10; unchanged at 0; when high "
              "enough to matter the movement is hard to control",
        definition="default strike with excitation_scale gg = s; RMS and max distance of the tongue-tip path to "
                   f"the s = 1 path over {t0 * 1e3:.0f}–{t1 * 1e3:.0f} ms (opening to maximum reach)",
        criterion=f"negligible: RMS change < {NEGLIGIBLE_FRACTION:.0%} of the s = 1 path's RMS excursion "
                  f"(= {thr_mm:.2f} mm; numerical floor {floor['rms_m'] * 1e3:.3f} mm); verdict over the 3 claims",
        measured=measured, verdict=verdict, rows=rows, details=details, claims=claims,
        elapsed_s=time.perf_counter() - t_start, plotter=plotter)


# --------------------------------------------------------------------------------------------
# (3) Closing torque removed
# --------------------------------------------------------------------------------------------

def closing_removed(plant: Optional[Plant] = None) -> Outcome:
    """The default strike with the closing pulse dropped (only the opening pulse, same magnitude,
    onset and duration). Deviations of the jaw-tip and tongue-tip paths from the default strike
    over the whole run after opening; whether the mouth closes; and the jaw's protracting drive on
    the tongue (as in :func:`momentum_transfer`) with and without closing.

    Verdict: each path "deviates" if its RMS change exceeds :data:`NEGLIGIBLE_FRACTION` of the
    default path's RMS excursion; agrees if both deviate, partly if one, disagrees if neither.
    """
    t_start = time.perf_counter()
    plant = _default_plant(plant)
    jaw = plant.to_dict()["strike"]["jaw"]
    o_dur = jaw.get("opening_duration_s") or (jaw["closing_onset_s"] - jaw["opening_onset_s"])
    opening_only = [{"onset_s": jaw["opening_onset_s"], "torque_n_m": -jaw["opening_torque_n_m"], "duration_s": o_dur}]
    base = _strike(plant)
    nocl = _strike(plant, pulses=opening_only)
    t0, t1 = protraction_window(base)
    w_all = _window(base, t0, float(base.time_s[-1]))
    w_pro = _window(base, t0, t1)
    jaw_c = path_change(nocl.jaw_tip_xy_m, base.jaw_tip_xy_m, w_all)
    tip_c = path_change(nocl.tongue_tip_xy_m, base.tongue_tip_xy_m, w_all)
    tip_p = path_change(nocl.tongue_tip_xy_m, base.tongue_tip_xy_m, w_pro)
    dec_b = _decompose(_momentum_run(plant), plant)
    dec_n = _decompose(_momentum_run(plant, pulses=opening_only), plant)
    rows = []
    for name, r, dec in (("default (opening + closing)", base, dec_b), ("closing pulse removed", nocl, dec_n)):
        s = r.summary()
        rows.append({"condition": name, "peak_gape_deg": s["peak_gape_deg"], "peak_gape_time_ms": s["peak_gape_time_s"] * 1e3,
                     "mouth_closes": bool(math.isfinite(s["closed_time_s"])), "closed_time_ms": s["closed_time_s"] * 1e3,
                     "final_gape_deg": float(r.gape_deg[-1]), "reach_mm": s["tongue_reach_m"] * 1e3,
                     "reach_time_ms": s["tongue_reach_time_s"] * 1e3,
                     "jaw_protracting_impulse_n_m_s": dec["protracting"]["jaw"]})
    rows[0].update({"jaw_tip_rms_change_mm": 0.0, "tongue_tip_rms_change_mm": 0.0, "tongue_tip_rms_change_protraction_mm": 0.0})
    rows[1].update({"jaw_tip_rms_change_mm": jaw_c["rms_m"] * 1e3, "tongue_tip_rms_change_mm": tip_c["rms_m"] * 1e3,
                    "tongue_tip_rms_change_protraction_mm": tip_p["rms_m"] * 1e3})
    ratio = dec_n["protracting"]["jaw"] / dec_b["protracting"]["jaw"]
    jaw_dev = jaw_c["relative"] > NEGLIGIBLE_FRACTION
    tip_dev = tip_c["relative"] > NEGLIGIBLE_FRACTION
    claims = [
        ("jaw path deviates", f"RMS {jaw_c['rms_m'] * 1e3:.1f} mm = {jaw_c['relative']:.0%} of its excursion; peak gape "
         f"{rows[0]['peak_gape_deg']:.0f}° → {rows[1]['peak_gape_deg']:.0f}°, mouth closes: {rows[1]['mouth_closes']}",
         _yes(jaw_dev)),
        ("tongue path deviates", f"RMS {tip_c['rms_m'] * 1e3:.1f} mm = {tip_c['relative']:.0%} of its excursion "
         f"({tip_p['rms_m'] * 1e3:.2f} mm during protraction); reach {rows[0]['reach_mm']:.1f} → {rows[1]['reach_mm']:.1f} mm",
         _yes(tip_dev)),
        ("(mechanism, not in the verdict) braking adds to the jaw's protracting drive on the tongue",
         f"J_jaw without / with closing = {ratio:.3f} (each over its own opening → max reach)", _yes(ratio < 0.9)),
    ]
    verdict = "agrees" if jaw_dev and tip_dev else ("partly" if jaw_dev or tip_dev else "disagrees")
    measured = (f"peak gape {rows[0]['peak_gape_deg']:.1f}° → {rows[1]['peak_gape_deg']:.1f}°, mouth closes "
                f"{rows[0]['mouth_closes']} → {rows[1]['mouth_closes']}; jaw-tip RMS change {jaw_c['rms_m'] * 1e3:.1f} mm, "
                f"tongue-tip {tip_c['rms_m'] * 1e3:.1f} mm (whole run), {tip_p['rms_m'] * 1e3:.2f} mm (protraction)")
    details = {"jaw": jaw_c, "tongue": tip_c, "tongue_protraction": tip_p,
               "jaw_drive_ratio": ratio}

    def plotter(path: str) -> None:
        plt = _plt()
        fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
        for r, lab, st in ((base, "default", "-"), (nocl, "closing removed", "--")):
            axes[0].plot(r.time_s * 1e3, r.gape_deg, st, label=lab)
            axes[1].plot(r.jaw_tip_xy_m[:, 0] * 1e3, r.jaw_tip_xy_m[:, 1] * 1e3, st, label=lab)
            axes[2].plot(r.tongue_tip_xy_m[:, 0] * 1e3, r.tongue_tip_xy_m[:, 1] * 1e3, st, label=lab)
        axes[0].set(xlabel="time (ms)", ylabel="gape (deg)", title="gape")
        axes[1].set(xlabel="x (mm)", ylabel="y (mm)", title=f"jaw-tip path (RMS change {jaw_c['rms_m'] * 1e3:.1f} mm)")
        axes[2].set(xlabel="x (mm)", ylabel="y (mm)", title=f"tongue-tip path (RMS change {tip_c['rms_m'] * 1e3:.1f} mm)")
        for ax in axes[1:]:
            ax.set_aspect("equal", adjustable="datalim")
        for ax in axes:
            ax.legend(fontsize=8)
        fig.suptitle("(3) closing torque removed")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)

    return Outcome(
        key="closing_removed", number=3, title="Closing torque removed",
        paper="without the closing torque both jaw and tongue paths deviate significantly (braking shapes the gape "
              "profile; the change in jaw acceleration helps propel the tongue)",
        definition="default strike with pulses = the opening pulse only; RMS distance of the jaw-tip and tongue-tip "
                   "paths to the default strike's from mouth opening to the end of the run (200 ms)",
        criterion=f"a path deviates if its RMS change > {NEGLIGIBLE_FRACTION:.0%} of the default path's RMS excursion; "
                  "agrees if both deviate, partly if one",
        measured=measured, verdict=verdict, rows=rows, details=details, claims=claims,
        elapsed_s=time.perf_counter() - t_start, plotter=plotter)


# --------------------------------------------------------------------------------------------
# (4) Momentum transfer
# --------------------------------------------------------------------------------------------

def momentum_transfer(plant: Optional[Plant] = None, *, residual_tolerance: float = 0.01,
                      share_threshold: float = 0.9) -> Outcome:
    """Share of the tongue's protraction drive about the moving symphysis S from the jaw vs GG.

    From the balance of :func:`momentum_terms`, over the protraction window [mouth opening,
    maximum anterior reach]: the tongue flips clockwise, so a protracting moment is negative;
    J_x = ∫ max(0, −M_x) dt for the jaw's inertial drive (x = jaw) and GG's moment (x = gg);
    share_jaw = J_jaw / (J_jaw + J_GG). Agrees if share_jaw > 0.9 and the balance closes (the
    integrated residual < 1 % of the largest momentum change).
    """
    t_start = time.perf_counter()
    plant = _default_plant(plant)
    r = _momentum_run(plant)
    dec = _decompose(r, plant)
    rows = []
    for name in dec["protracting"]:
        rows.append({"term": {"jaw": "jaw inertial drive -m_T (c_T-S) x a_S", "limit": "symphysis limit torque",
                          "contact": "tongue-bone contact moment about S"}.get(
            name, f"muscle {name} moment about S"), "key": name,
            "protracting_impulse_n_m_s": dec["protracting"][name], "net_protracting_impulse_n_m_s": dec["net"][name]})
    rows.append({"term": "sum of net terms", "key": "sum", "protracting_impulse_n_m_s": float("nan"),
                 "net_protracting_impulse_n_m_s": sum(dec["net"].values())})
    rows.append({"term": "-(H_T(t_reach) - H_T(t_open))", "key": "delta_h", "protracting_impulse_n_m_s": float("nan"),
                 "net_protracting_impulse_n_m_s": -dec["delta_h"]})
    share = dec["share_jaw"]
    closes = dec["residual_rel"] < residual_tolerance
    claims = [("> 90 % of the protraction drive from the jaw", f"share_jaw = {share:.1%} (J_jaw {dec['protracting']['jaw']:.3g}, "
               f"J_GG {dec['protracting'].get('gg', 0.0):.3g} N·m·s)", _yes(share > share_threshold)),
              ("(check) the momentum balance closes", f"residual {dec['residual_rel']:.2e} of max |ΔH|", _yes(closes))]
    verdict = "agrees" if share > share_threshold and closes else ("partly" if share > share_threshold else "disagrees")
    measured = (f"share_jaw = {share:.1%} over {dec['t_open_s'] * 1e3:.0f}–{dec['t_reach_s'] * 1e3:.0f} ms; GG's net "
                f"protracting impulse {dec['net'].get('gg', 0.0):+.2e} N·m·s (negative: GG retracts about S); "
                f"balance residual {dec['residual_rel']:.1e}")
    details = {k: v for k, v in dec.items() if k not in ("series", "mask")}

    def plotter(path: str) -> None:
        plt = _plt()
        mt, w = dec["series"], dec["mask"]
        t = mt["t"][w]
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
        ax = axes[0]
        for name, f in mt["terms"].items():
            ax.plot(t * 1e3, -f[w] * 1e6, label=f"{name}")
        ax.axhline(0, color="k", lw=0.5)
        ax.set(xlabel="time (ms)", ylabel="protracting moment about S (µN·m)", title="terms of dH_T/dt (sign: + protracts)")
        ax.legend(fontsize=8)
        ax = axes[1]
        for name, f in mt["terms"].items():
            ax.plot(t * 1e3, _cumtrapz(-f[w], t) * 1e9, label=f"∫ {name}")
        ax.plot(t * 1e3, -(mt["H"][w] - mt["H"][w][0]) * 1e9, "k--", lw=2, label="−ΔH_T")
        ax.set(xlabel="time (ms)", ylabel="impulse (nN·m·s)",
               title=f"share_jaw {share:.1%}, residual {dec['residual_rel']:.1e}")
        ax.legend(fontsize=8)
        fig.suptitle("(4) momentum transfer to the tongue about the symphysis")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)

    return Outcome(
        key="momentum_transfer", number=4, title="Momentum transfer: jaw vs genioglossus",
        paper="more than 90 % of the force of tongue protraction comes from angular momentum transferred from the "
              "opening jaws, less than 10 % from GG",
        definition="balance dH_T/dt = limit + Σ M_muscle + D_jaw about the moving symphysis; over opening → max reach, "
                   "J_x = ∫ max(0, −M_x) dt; share_jaw = J_jaw / (J_jaw + J_GG)",
        criterion=f"agrees if share_jaw > {share_threshold:.0%} and the integrated residual < {residual_tolerance:.0%} "
                  "of max |ΔH_T|",
        measured=measured, verdict=verdict, rows=rows, details=details, claims=claims,
        elapsed_s=time.perf_counter() - t_start, plotter=plotter)


# --------------------------------------------------------------------------------------------
# (5) Tongue shortening
# --------------------------------------------------------------------------------------------

def tongue_shortening(plant: Optional[Plant] = None, *, gape_fraction: float = 0.9,
                      accordion_margin: float = 0.05, probe_scale: float = 5.0) -> Outcome:
    """With vs without initial GG shortening.

    "Without": GG silent before and at opening (``excitation_scale={"gg": 0}``; the default GG
    burst spans −10..+5 ms, so this removes exactly the initial contraction and nothing else,
    and leaves the muscle model untouched). A probe with a stronger initial GG (scale
    ``probe_scale``) is reported beside them. Measured: tongue shortening at opening
    (end-to-end length / straight length), the tongue's moment of inertia about S at opening,
    peak gape, and the accordion index = 1 − min(end-to-end length) / straight length over the
    protraction window, with the largest internal joint angle.

    Verdict: "fails to open fully" if peak gape without < ``gape_fraction`` × with; "accordions"
    if the accordion index without exceeds with by > ``accordion_margin``; agrees if both,
    partly if one, disagrees if neither.
    """
    t_start = time.perf_counter()
    plant = _default_plant(plant)
    straight = float(sum(s["length_m"] for s in plant.segments[1:]))
    variants = (("with GG (default)", {}), ("GG silent before/at opening", {"excitation_scale": {"gg": 0.0}}),
                (f"probe: initial GG x{probe_scale:g}", {"excitation_scale": {"gg": float(probe_scale)}}))
    rows, runs = [], {}
    for name, kw in variants:
        r = _strike(plant, **kw)
        runs[name] = r
        t0, t1 = protraction_window(r)
        w = _window(r, t0, t1)
        i_open = int(np.flatnonzero(w)[0])
        length = tongue_length(r)
        inertia = tongue_inertia_about_symphysis(r, plant)
        internal = np.abs(r.q[:, 2:])
        s = r.summary()
        rows.append({"variant": name, "length_at_opening_rel": float(length[i_open] / straight),
                     "inertia_at_opening_kg_m2": float(inertia[i_open]), "peak_gape_deg": s["peak_gape_deg"],
                     "accordion_index": float(1.0 - np.min(length[w]) / straight),
                     "max_internal_angle_deg": float(np.degrees(np.max(internal[w]))) if internal.size else 0.0,
                     "reach_mm": s["tongue_reach_m"] * 1e3,
                     "flipped": bool(np.min(r.theta_rad[w, 1]) < math.pi / 2)})
    with_, without = rows[0], rows[1]
    fails = without["peak_gape_deg"] < gape_fraction * with_["peak_gape_deg"]
    accordions = without["accordion_index"] - with_["accordion_index"] > accordion_margin
    claims = [("the mouth fails to open fully", f"peak gape {with_['peak_gape_deg']:.1f}° with vs "
               f"{without['peak_gape_deg']:.1f}° without", _yes(fails)),
              ("the tongue accordions instead of unfolding", f"accordion index {with_['accordion_index']:.3f} with vs "
               f"{without['accordion_index']:.3f} without; flips over the symphysis without GG: {without['flipped']}",
               _yes(accordions)),
              ("(mechanism) GG shortens the tongue before opening", f"length at opening {with_['length_at_opening_rel']:.3f} "
               f"(with) vs {without['length_at_opening_rel']:.3f} (without) of straight", "n/a")]
    verdict = "agrees" if fails and accordions else ("partly" if fails or accordions else "disagrees")
    measured = (f"peak gape {with_['peak_gape_deg']:.1f}° (with) vs {without['peak_gape_deg']:.1f}° (without); accordion "
                f"index {with_['accordion_index']:.3f} vs {without['accordion_index']:.3f}; tongue length at opening "
                f"{with_['length_at_opening_rel']:.3f} vs {without['length_at_opening_rel']:.3f} of straight")
    details = {"straight_length_m": straight, "rows": rows}

    def plotter(path: str) -> None:
        plt = _plt()
        fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
        for (name, r), st in zip(runs.items(), ("-", "--", ":")):
            t = r.time_s * 1e3
            axes[0].plot(t, r.gape_deg, st, label=name)
            axes[1].plot(t, tongue_length(r) / straight, st, label=name)
            axes[2].plot(t, tongue_inertia_about_symphysis(r, plant) * 1e9, st, label=name)
        axes[0].set(xlabel="time (ms)", ylabel="gape (deg)", title="gape")
        axes[1].set(xlabel="time (ms)", ylabel="end-to-end / straight length", title="tongue length (accordion)")
        axes[2].set(xlabel="time (ms)", ylabel="I_S (1e-9 kg·m²)", title="tongue inertia about the symphysis")
        for ax in axes:
            ax.legend(fontsize=8)
        fig.suptitle("(5) tongue shortening by GG before opening")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)

    return Outcome(
        key="tongue_shortening", number=5, title="Tongue shortening (initial GG contraction)",
        paper="if the tongue does not shorten initially (GG), its moment of inertia is too large: the mouth fails "
              "to open completely and the tongue accordions onto itself instead of unfolding",
        definition="default strike vs GG silent before/at opening (scale 0); accordion index = 1 − min end-to-end "
                   "tongue length / straight length over opening → max reach",
        criterion=f"fails to open fully: peak gape without < {gape_fraction:.0%} of with; accordions: index rises by "
                  f"> {accordion_margin:g}; agrees if both, partly if one",
        measured=measured, verdict=verdict, rows=rows, details=details, claims=claims,
        elapsed_s=time.perf_counter() - t_start, plotter=plotter)


SOFT_PLANT = "litoria-caerulea-soft"


def tongue_shortening_soft(plant: Optional[Plant] = None, **kw) -> Outcome:
    """Experiment (5) on a soft tongue (default the mechanical puller :data:`SOFT_PLANT`, whose
    genioglossus really shortens its segments): the same strikes and the same verdict rule as
    :func:`tongue_shortening`, reported under its own key beside the rigid plant's. Besides the
    end-to-end length it records the summed segment length at opening (``segments_at_opening_rel``)
    and the shortest summed length before the tip passes the symphysis (``min_segments_rel``)."""
    plant = plant if plant is not None else Plant.preset(SOFT_PLANT)
    o = tongue_shortening(plant, **kw)
    rest = float(sum(s["length_m"] for s in plant.segments[1:]))
    variants = ({}, {"excitation_scale": {"gg": 0.0}}, {"excitation_scale": {"gg": float(kw.get("probe_scale", 5.0))}})
    for row, v in zip(o.rows, variants):
        r = _strike(plant, **v)
        total = r.soft_length_m.sum(axis=1) if plant.n_soft else np.full(r.n_samples, rest)
        t0, t1 = protraction_window(r)
        i_open = int(np.flatnonzero(_window(r, t0, t1))[0])
        jaw_len = plant.segments[0]["length_m"]
        along = r.tongue_tip_xy_m[:, 0] * np.cos(r.theta_rad[:, 0]) + r.tongue_tip_xy_m[:, 1] * np.sin(r.theta_rad[:, 0])
        passed = np.flatnonzero(along > jaw_len)
        before = slice(0, int(passed[0]) if passed.size else r.n_samples)
        row["segments_at_opening_rel"] = float(total[i_open] / rest)
        row["min_segments_rel"] = float(total[before].min() / rest)
    with_, without = o.rows[0], o.rows[1]
    o.claims.append(("(mechanism, soft) GG shortens the tongue segments before the tip passes the symphysis",
                     f"shortest summed segment length {with_['min_segments_rel']:.3f} (with) vs "
                     f"{without['min_segments_rel']:.3f} (without) of rest", "n/a"))
    o.key, o.title = "tongue_shortening_soft", f"Tongue shortening on the soft tongue ({plant.name})"
    o.measured += (f"; summed segment length: shortest before the symphysis {with_['min_segments_rel']:.3f} (with) vs "
                   f"{without['min_segments_rel']:.3f} (without) of rest")
    return o


# --------------------------------------------------------------------------------------------
# (6) Dynamic stability
# --------------------------------------------------------------------------------------------

def _protracts(r: SimulationResult, jaw_len: float) -> tuple:
    """(flipped, reached, flipped_relative): the proximal tongue segment's absolute angle passes
    below π/2 (it points anterior of vertical, having flipped over the symphysis); the tip passes
    anterior to the resting jaw tip; the stricter relative symphysis angle below π/2."""
    flipped = bool(np.min(r.theta_rad[:, 1]) < math.pi / 2)
    reached = bool(np.max(r.tongue_tip_xy_m[:, 0]) > jaw_len)
    rel = bool(np.min(r.q[:, 1]) < math.pi / 2)
    return flipped, reached, rel


def dynamic_stability(plant: Optional[Plant] = None, *, n: int = 20, seed: int = 0, amplitude_deg: float = 3.0,
                      amplitude_rad_s: float = 3.0, sweep: Sequence[float] = (0.5, 2.0),
                      pass_fraction: float = 0.9) -> Outcome:
    """Perturb the initial posture and speeds of the default strike, open loop, and count the runs
    in which protraction still happens (the tongue flips over the symphysis — proximal segment's
    absolute angle below π/2 — and its tip passes anterior to the resting jaw tip).

    Perturbations (seeded, uniform): each joint angle ±``amplitude_deg`` (the jaw only opens, the
    symphysis only lifts off the floor: the closed jaw and the tongue on the mouth floor sit on
    their limits), each joint speed ±``amplitude_rad_s``. ``sweep`` repeats at those multiples of
    the amplitudes. Verdict at the main amplitude: agrees if the fraction ≥ ``pass_fraction``,
    partly if ≥ 0.5, else disagrees.
    """
    t_start = time.perf_counter()
    plant = _default_plant(plant)
    base = _strike(plant)
    jaw_len = float(np.hypot(*base.jaw_tip_xy_m[0]))
    q0 = plant.initial_state()[: plant.n_segments]
    nseg = plant.n_segments
    rows, paths = [], []
    fractions = {}
    for mult in (1.0,) + tuple(sweep):
        rng = np.random.default_rng([int(seed), int(round(mult * 1000))])
        ok = ok_rel = 0
        for k in range(n):
            dq = np.radians(rng.uniform(-1.0, 1.0, nseg) * amplitude_deg * mult)
            du = rng.uniform(-1.0, 1.0, nseg) * amplitude_rad_s * mult
            q = q0 + dq
            q[0] = q0[0] - abs(dq[0])
            if nseg > 1:
                q[1] = q0[1] - abs(dq[1])
            r = _strike(plant, initial_state={"q": q, "u": du})
            flipped, reached, rel = _protracts(r, jaw_len)
            s = r.summary()
            ok += flipped and reached
            ok_rel += rel and reached
            row = {"amplitude_multiple": mult, "run": k}
            row.update({f"dq{i}_deg": float(np.degrees(q[i] - q0[i])) for i in range(nseg)})
            row.update({f"du{i}_rad_s": float(du[i]) for i in range(nseg)})
            row.update({"peak_gape_deg": s["peak_gape_deg"], "reach_mm": s["tongue_reach_m"] * 1e3,
                        "min_tongue_angle_deg": float(np.degrees(np.min(r.theta_rad[:, 1]))),
                        "flipped": flipped, "reached": reached, "protracted": flipped and reached,
                        "flipped_relative": rel})
            rows.append(row)
            if mult == 1.0:
                paths.append(r.tongue_tip_xy_m.copy())
        fractions[mult] = (ok / n, ok_rel / n)
    frac, frac_rel = fractions[1.0]
    verdict = "agrees" if frac >= pass_fraction else ("partly" if frac >= 0.5 else "disagrees")
    peak_u = float(np.max(np.abs(base.u[:, 0])))
    measured = (f"protraction in {frac:.0%} of {n} runs at ±{amplitude_deg:g}°, ±{amplitude_rad_s:g} rad/s "
                f"(stricter relative-angle flip: {frac_rel:.0%}); "
                + ", ".join(f"×{m:g}: {f[0]:.0%}" for m, f in fractions.items() if m != 1.0))
    claims = [("open-loop protraction survives perturbation", f"{frac:.0%} of runs (threshold {pass_fraction:.0%})", verdict)]
    details = {"fractions": fractions, "n": n, "seed": seed, "peak_jaw_speed_rad_s": peak_u,
               "amplitude_deg": amplitude_deg, "amplitude_rad_s": amplitude_rad_s}

    def plotter(path: str) -> None:
        plt = _plt()
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
        ax = axes[0]
        main = [r for r in rows if r["amplitude_multiple"] == 1.0]
        for p, r in zip(paths, main):
            ax.plot(p[:, 0] * 1e3, p[:, 1] * 1e3, color="C0" if r["protracted"] else "C3", lw=0.8, alpha=0.7)
        ax.plot(base.tongue_tip_xy_m[:, 0] * 1e3, base.tongue_tip_xy_m[:, 1] * 1e3, "k", lw=2, label="unperturbed")
        ax.axvline(jaw_len * 1e3, color="0.5", ls=":", label="resting jaw tip")
        ax.plot([], [], color="C0", label="protracted")
        ax.plot([], [], color="C3", label="did not")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel="x (mm)", ylabel="y (mm)", title=f"tongue-tip paths, ±{amplitude_deg:g}°, ±{amplitude_rad_s:g} rad/s")
        ax.legend(fontsize=8)
        ax = axes[1]
        mults = sorted(fractions)
        ax.plot([m * amplitude_deg for m in mults], [fractions[m][0] for m in mults], "o-", label="flip (absolute) + reach")
        ax.plot([m * amplitude_deg for m in mults], [fractions[m][1] for m in mults], "s--", label="flip (relative) + reach")
        ax.axhline(pass_fraction, color="k", lw=0.8, label=f"threshold {pass_fraction:.0%}")
        ax.set(xlabel=f"amplitude A: ±A° on angles, ±{amplitude_rad_s / amplitude_deg:g}·A rad/s on speeds",
               ylabel="fraction protracted", ylim=(-0.05, 1.05), title=f"{n} seeded runs per amplitude")
        ax.legend(fontsize=8)
        fig.suptitle("(6) dynamic stability of open-loop protraction")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)

    return Outcome(
        key="dynamic_stability", number=6, title="Dynamic stability (perturbed initial state)",
        paper="tongue protraction is dynamically stable: it occurs without feedback as long as the elements start "
              "in the correct initial position",
        definition=f"{n} seeded perturbations of the initial angles (±{amplitude_deg:g}°) and speeds "
                   f"(±{amplitude_rad_s:g} rad/s; peak jaw speed {peak_u:.0f} rad/s); protraction = proximal tongue "
                   "segment past vertical and tip anterior to the resting jaw tip",
        criterion=f"agrees if ≥ {pass_fraction:.0%} of runs protract, partly if ≥ 50 %",
        measured=measured, verdict=verdict, rows=rows, details=details, claims=claims,
        elapsed_s=time.perf_counter() - t_start, plotter=plotter)


# --------------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------------

QUICK_BUDGET = (8, 3)
FULL_BUDGET = (32, 40)


def run_all(*, quick: bool = False, seed: int = 0, trials: Optional[Sequence] = None, plant: Optional[Plant] = None,
            progress: bool = False, echo: Optional[Callable[[str], None]] = None,
            family: str = PAPER_PRESET) -> list:
    """Run the six experiments (``quick``: fits with a 8×3 budget instead of 32×40).

    ``family`` (default the 2001 model, :data:`PAPER_PRESET`) picks the plant: experiments 2-6
    run on its base preset (unless ``plant`` is given) and Table 1 fits its own synthetic
    reference set (unless ``trials`` is given) with its individuals' presets."""
    pop, gens = QUICK_BUDGET if quick else FULL_BUDGET
    if plant is None:
        plant = Plant.preset(family)
    steps = [lambda: table1(trials, population=pop, generations=gens, seed=seed, progress=progress, family=family),
             lambda: gg_sensitivity(plant), lambda: closing_removed(plant), lambda: momentum_transfer(plant),
             lambda: tongue_shortening(plant), lambda: dynamic_stability(plant, seed=seed)]
    out = []
    for step in steps:
        o = step()
        out.append(o)
        if echo is not None:
            echo(o.console())
    return out


def run_plants(families: Sequence[str] = PLANT_FAMILIES, *, quick: bool = False, seed: int = 0,
               trials: Optional[Sequence] = None, progress: bool = False,
               echo: Optional[Callable[[str], None]] = None) -> dict:
    """:func:`run_all` on each plant family (default both, :data:`PLANT_FAMILIES`), one
    experiment at a time: ``{family: [Outcome, ...]}``. ``echo`` gets, per experiment, the
    outcome of every family one after the other (each headed by ``<family>``), then one line
    with the verdicts side by side. ``trials``, if
    given, replaces every family's own reference set (each trial still fitted with that family's
    presets)."""
    pop, gens = QUICK_BUDGET if quick else FULL_BUDGET
    out: dict = {f: [] for f in families}
    plants = {f: Plant.preset(f) for f in families}
    for k in range(6):
        for f in families:
            p = plants[f]
            o = [lambda: table1(trials, population=pop, generations=gens, seed=seed, progress=progress, family=f),
                 lambda: gg_sensitivity(p), lambda: closing_removed(p), lambda: momentum_transfer(p),
                 lambda: tongue_shortening(p), lambda: dynamic_stability(p, seed=seed)][k]()
            out[f].append(o)
            if echo is not None:
                echo(f"<{f}> " + o.console())
        if echo is not None:
            o = out[families[0]][k]
            echo(f"[{o.number}] side by side: " + " | ".join(f"{f} {out[f][k].verdict.upper()}" for f in families))
    return out


def side_by_side_table(by_family: Mapping[str, Sequence[Outcome]]) -> str:
    """The Markdown table of the verdicts of every plant family, side by side."""
    fams = list(by_family)
    lines = ["| # | experiment | " + " | ".join(f"{f} verdict" for f in fams) + " | changed |",
             "|---|---|" + "---|" * len(fams) + "---|"]
    first = by_family[fams[0]]
    for i, o in enumerate(first):
        vs = [by_family[f][i].verdict for f in fams]
        lines.append(f"| {o.number} | {o.title} | " + " | ".join(f"**{v}**" for v in vs) + " | "
                     + ("yes" if len(set(vs)) > 1 else "no") + " |")
    return "\n".join(lines)


def summary_table(outcomes: Sequence[Outcome]) -> str:
    """The Markdown table: experiment, the paper's statement, our measured outcome, verdict."""
    lines = ["| # | experiment | paper | measured | verdict |", "|---|---|---|---|---|"]
    for o in outcomes:
        lines.append(f"| {o.number} | {o.title} | {o.paper} | {o.measured} | **{o.verdict}** |")
    return "\n".join(lines)


def _md_table(rows: list, max_cols: int = 40) -> str:
    keys = list(rows[0])[:max_cols]

    def fmt(v: Any) -> str:
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, (float, np.floating)):
            v = float(v)
            if not math.isfinite(v):
                return "–"
            if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
                return f"{v:.3e}"
            return f"{v:.3f}"
        return "–" if v is None else str(v)

    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    out += ["| " + " | ".join(fmt(r.get(k)) for k in keys) + " |" for r in rows]
    return "\n".join(out)


def write_report(outcomes: Sequence[Outcome], out: str, *, settings: Optional[Mapping[str, Any]] = None) -> list:
    """Write ``report.md`` and one CSV and one PNG per experiment into ``out``; returns the paths."""
    os.makedirs(out, exist_ok=True)
    written = []
    settings = dict(settings or {})
    md = ["# frogtongue: reproduction of Mallett et al. (2001), SIMULATION RESULTS", "",
          "Every number below was measured by `frogtongue.experiments` in this run; verdicts follow from them and "
          "the thresholds stated per experiment. Definitions: `docs/experiments.md`.", ""]
    if settings:
        md.append("Settings: " + ", ".join(f"{k} = {v}" for k, v in settings.items()) + ".")
        md.append("")
    md += ["## Summary", "", summary_table(outcomes), ""]
    for o in outcomes:
        csv_name, png_name = f"{o.number}-{o.key}.csv", f"{o.number}-{o.key}.png"
        o.write_csv(os.path.join(out, csv_name))
        o.plot(os.path.join(out, png_name))
        written += [os.path.join(out, csv_name), os.path.join(out, png_name)]
        md += [f"## {o.number}. {o.title}", "",
               f"- **Paper:** {o.paper}.", f"- **Definition:** {o.definition}.", f"- **Criterion:** {o.criterion}.",
               f"- **Measured:** {o.measured}.", f"- **Verdict: {o.verdict}** ({o.elapsed_s:.1f} s).", ""]
        if o.claims:
            md += ["| claim | measured | verdict |", "|---|---|---|"]
            md += [f"| {c} | {m} | {v} |" for c, m, v in o.claims]
            md.append("")
        if o.key == "table1":
            ranges = o.details["ranges"]
            md += ["| | " + " | ".join(SERIES_LABELS[k] for k in SERIES) + " |", "|---|" + "---|" * len(SERIES),
                   "| ours (min–max) | " + " | ".join(f"{ranges[k][0]:.2f}–{ranges[k][1]:.2f}" for k in SERIES) + " |",
                   "| paper | " + " | ".join(f"{PAPER_R2_RANGES[k][0]:.2f}–{PAPER_R2_RANGES[k][1]:.2f}" for k in SERIES)
                   + " |", ""]
            if o.details.get("synthetic"):
                md += ["The trials are **synthetic** (DESIGN §4), not measured frogs: this compares how well the "
                       "open-loop model fits our synthetic set with how well it fitted the paper's frogs.", ""]
            if o.details.get("population", 0) * o.details.get("generations", 0) < 100:
                md += [f"Fit budget {o.details['population']}×{o.details['generations']} (`--quick`): these r² "
                       "measure the tiny optimizer budget more than the model.", ""]
        if o.key == "dynamic_stability":
            md += [f"Per-run rows: `{csv_name}`.", ""]
        else:
            md += [_md_table(o.rows), ""]
        md += [f"![{o.title}]({png_name})", "", f"Data: [`{csv_name}`]({csv_name}).", ""]
    path = os.path.join(out, "report.md")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(md))
    written.insert(0, path)
    return written


def write_reports(by_family: Mapping[str, Sequence[Outcome]], out: str, *,
                  settings: Optional[Mapping[str, Any]] = None) -> list:
    """One :func:`write_report` per plant family into ``out/<family>/`` and ``out/report.md``:
    the verdicts side by side, then each family's summary. Returns the paths."""
    os.makedirs(out, exist_ok=True)
    written = []
    settings = dict(settings or {})
    md = ["# frogtongue: the experiments of Mallett et al. (2001) on two plants", "",
          "Every number below was measured by `frogtongue.experiments` in this run. `mallett-2001` is the paper's "
          "model (no mouth); `litoria-caerulea` is the plant with the mouth (bones, tongue-bone contacts, moving "
          "hyoid). Table 1 fits each plant's own synthetic reference set. Definitions: `docs/experiments.md`.", ""]
    if settings:
        md += ["Settings: " + ", ".join(f"{k} = {v}" for k, v in settings.items()) + ".", ""]
    md += ["## Verdicts side by side", "", side_by_side_table(by_family), ""]
    for fam, outcomes in by_family.items():
        written += write_report(outcomes, os.path.join(out, fam), settings={**settings, "plant": fam})
        md += [f"## {fam}", "", f"Full report: [`{fam}/report.md`]({fam}/report.md).", "", summary_table(outcomes), ""]
    path = os.path.join(out, "report.md")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(md))
    written.insert(0, path)
    return written
