"""Fitting the paper's open-loop model to a trial (Mallett et al. 2001, Table 1).

The open-loop drive: one opening and one closing jaw torque pulse (magnitude, onset) and, per
muscle, the trial's processed EMG C(t) times a scale factor. :func:`fit_trial` finds
T_o, t_o, T_c, t_c and the scale factors by seeded differential evolution in Rust (the whole
population of rollouts evaluated in parallel, GIL released), maximizing the mean r² of gape,
jaw tip x, y and tongue tip x, y with a small RMSE term (see ``frogtongue::fit`` and
``docs/fitting.md`` for the objective and why).

Bounds default to the paper's ranges (T_o 345-585 dyn·cm, t_o 0.4-10 ms, T_c 271-549 dyn·cm,
t_c 15-35 ms) and EMG scale factors in [0, 1]; ``bounds="wide"`` widens them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _checks, _native
from .errors import InputError
from .metrics import SERIES
from .plant import Plant
from .result import SimulationResult
from .trial import Trial
from .units import dyn_cm_to_n_m, n_m_to_dyn_cm

__all__ = ["PAPER_BOUNDS", "WIDE_BOUNDS", "FitResult", "fit_trial", "evaluate", "excitation_from_trial", "plant_for_trial"]

#: The paper's fitted ranges (torques in dyn·cm as printed, times in s) and our scale bounds.
PAPER_BOUNDS = {
    "opening_torque_dyn_cm": (345.0, 585.0),
    "opening_onset_s": (0.0004, 0.010),
    "closing_torque_dyn_cm": (271.0, 549.0),
    "closing_onset_s": (0.015, 0.035),
    "scale": (0.0, 1.0),
}
#: Wider bounds, for trials outside the paper's ranges.
WIDE_BOUNDS = {
    "opening_torque_dyn_cm": (100.0, 1200.0),
    "opening_onset_s": (0.0, 0.020),
    "closing_torque_dyn_cm": (100.0, 1200.0),
    "closing_onset_s": (0.005, 0.060),
    "scale": (0.0, 3.0),
}


#: The generator of the 2001 model's reference set (``data/trials-mallett-2001``).
SYNTH_V1 = "frogtongue.synth v1"
#: The generator of the mouth plant's reference set (``data/trials``, the default).
SYNTH_V2 = "frogtongue.synth v2"
#: Generator -> the plant family that made its trials (and fits them by default).
GENERATOR_FAMILIES = {SYNTH_V1: "mallett-2001", SYNTH_V2: "litoria-caerulea"}


def trial_family(trial: Trial) -> str:
    """The plant family a trial is fitted with by default: the family that made it for the
    shipped sets (``frogtongue.synth v1``: ``"mallett-2001"``, the 2001 model;
    ``frogtongue.synth v2``: ``"litoria-caerulea"``, the mouth plant), else the default family
    (``"litoria-caerulea"``)."""
    prov = getattr(trial, "provenance", None) or {}
    gen = prov.get("generator") if isinstance(prov, Mapping) else None
    return GENERATOR_FAMILIES.get(gen, "litoria-caerulea") if isinstance(gen, str) else "litoria-caerulea"


def plant_for_trial(trial: Trial, family: Optional[str] = None) -> Plant:
    """The preset of the trial's individual (L-1, L-2, L-3) in ``family`` (default:
    :func:`trial_family`), else that family's base preset."""
    from .plant import family_preset

    return Plant.preset(family_preset(trial.individual, family or trial_family(trial)))


def excitation_from_trial(trial: Trial, muscles: Sequence[str], *, lowpass_hz: float = 5.0,
                          out_rate_hz: float = 1000.0) -> dict:
    """Normalized C(t) per muscle from the trial's EMG: ``{name: (start_s, rate_hz, values)}``.

    Raw channels go through :func:`frogtongue.emg.process` (band-pass 300-3000 Hz, rectify,
    baseline, low-pass ``lowpass_hz``, normalize); envelope channels are normalized to their
    maximum. A muscle without a channel is silent.
    """
    from . import emg

    out = {}
    for name in muscles:
        if trial.emg is None or name not in trial.emg:
            out[name] = (0.0, out_rate_hz, np.zeros(2))
            continue
        x = np.asarray(trial.emg[name], dtype=float)
        t = np.asarray(trial.emg_time_s, dtype=float)
        if getattr(trial, "emg_kind", "raw") == "envelope":
            peak = float(np.max(x)) if x.size else 0.0
            values = np.clip(x, 0.0, None) / peak if peak > 0 else np.zeros_like(x)
            out[name] = (float(t[0]), float(trial.emg_rate_hz), values)
        else:
            p = emg.process(x, float(trial.emg_rate_hz), lowpass_hz=lowpass_hz, start_s=float(t[0]),
                            out_rate_hz=out_rate_hz)
            out[name] = (float(p.resampled_time_s[0]), float(out_rate_hz), np.asarray(p.resampled))
    return out


def _observed(trial: Trial) -> tuple:
    g = np.asarray(trial.gape_rad, dtype=float)
    j = np.asarray(trial.jaw_tip_xy_m, dtype=float)
    k = np.asarray(trial.tongue_tip_xy_m, dtype=float)
    return np.asarray(trial.time_s, dtype=float).tolist(), [g.tolist(), j[:, 0].tolist(), j[:, 1].tolist(),
                                                            k[:, 0].tolist(), k[:, 1].tolist()]


def _resolve_bounds(bounds: Union[str, Mapping[str, Any]], muscles: Sequence[str]) -> tuple:
    if isinstance(bounds, str):
        if bounds not in ("paper", "wide"):
            raise InputError(f"bounds: 'paper', 'wide' or a dict, got {_checks.plain(bounds)}")
        b = dict(PAPER_BOUNDS if bounds == "paper" else WIDE_BOUNDS)
    else:
        b = dict(PAPER_BOUNDS)
        unknown = set(bounds) - set(PAPER_BOUNDS) - {f"scale_{m}" for m in muscles}
        if unknown:
            raise InputError(f"bounds: unknown keys {sorted(unknown)}")
        b.update(bounds)
    lo = [dyn_cm_to_n_m(b["opening_torque_dyn_cm"][0]), b["opening_onset_s"][0],
          dyn_cm_to_n_m(b["closing_torque_dyn_cm"][0]), b["closing_onset_s"][0]]
    hi = [dyn_cm_to_n_m(b["opening_torque_dyn_cm"][1]), b["opening_onset_s"][1],
          dyn_cm_to_n_m(b["closing_torque_dyn_cm"][1]), b["closing_onset_s"][1]]
    for m in muscles:
        s = b.get(f"scale_{m}", b["scale"])
        lo.append(float(s[0]))
        hi.append(float(s[1]))
    return lo, hi, b


@dataclasses.dataclass
class FitResult:
    """A fitted open-loop strike. ``params`` in SI and the paper's units; metrics per series."""

    trial_id: str
    x: list
    muscles: list
    score: float
    r2: dict
    rmse: dict
    history: list
    evaluations: int
    elapsed_s: float
    settings: dict

    @property
    def params(self) -> dict:
        p = {
            "opening_torque_n_m": self.x[0], "opening_onset_s": self.x[1],
            "closing_torque_n_m": self.x[2], "closing_onset_s": self.x[3],
            "opening_torque_dyn_cm": n_m_to_dyn_cm(self.x[0]), "closing_torque_dyn_cm": n_m_to_dyn_cm(self.x[2]),
        }
        for m, s in zip(self.muscles, self.x[4:]):
            p[f"scale_{m}"] = s
        return p

    def pulses(self) -> dict:
        """The fitted torque pair in :meth:`frogtongue.Plant.simulate`'s ``pulses=`` form."""
        d = {"opening_torque_n_m": self.x[0], "opening_onset_s": self.x[1],
             "closing_torque_n_m": self.x[2], "closing_onset_s": self.x[3]}
        cd = self.settings.get("closing_duration_s")
        # None = held to the end of the trial, as in the fit.
        d["closing_duration_s"] = cd if cd is not None else 1e3
        return d

    def to_dict(self) -> dict:
        return {"trial": self.trial_id, "score": self.score, "r2": self.r2, "rmse": self.rmse,
                "params": self.params, "settings": self.settings, "history": self.history,
                "evaluations": self.evaluations, "elapsed_s": self.elapsed_s}

    def to_json(self, path) -> None:
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(self.to_dict(), fh, indent=2, allow_nan=False, default=_json_default)
            fh.write("\n")

    def table_row(self) -> str:
        p = self.params
        r = " ".join(f"{self.r2[k]:6.3f}" if self.r2[k] is not None else "   n/a" for k in SERIES)
        return (f"{self.trial_id:<10} {r}   T_o {p['opening_torque_dyn_cm']:5.0f} t_o {p['opening_onset_s'] * 1e3:5.2f} ms  "
                f"T_c {p['closing_torque_dyn_cm']:5.0f} t_c {p['closing_onset_s'] * 1e3:5.2f} ms  "
                + " ".join(f"{m} {s:.3f}" for m, s in zip(self.muscles, self.x[4:])))


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(type(v))


TABLE_HEADER = (f"{'trial':<10} {'gape':>6} {'jaw x':>6} {'jaw y':>6} {'tng x':>6} {'tng y':>6}   fitted parameters "
                "(torques dyn·cm, as the paper prints them)")


class _Progress:
    def __init__(self, label: str, enabled: bool) -> None:
        self.label, self.enabled, self.t0 = label, enabled, time.perf_counter()

    def __call__(self, generation: int, total: int, best: float) -> None:
        if not self.enabled:
            return
        width = 30
        done = int(width * generation / max(total, 1))
        sys.stderr.write(f"\r{self.label} [{'#' * done}{'.' * (width - done)}] {generation}/{total} "
                         f"best {best:.4f} {time.perf_counter() - self.t0:5.1f} s")
        if generation >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _problem_args(trial: Trial, plant: Plant, lowpass_hz: float) -> tuple:
    muscles = plant.muscle_names
    exc = excitation_from_trial(trial, muscles, lowpass_hz=lowpass_hz)
    t, series = _observed(trial)
    return muscles, t, series, [exc[m][0] for m in muscles], [exc[m][1] for m in muscles], \
        [np.asarray(exc[m][2], dtype=float).tolist() for m in muscles]


def fit_trial(trial: Trial, plant: Optional[Plant] = None, *, bounds: Union[str, Mapping[str, Any]] = "paper",
              population: int = 32, generations: int = 40, seed: int = 0, mutation: float = 0.7,
              crossover: float = 0.9, dt_s: float = 1e-4, closing_duration_s: Optional[float] = None,
              weights: Optional[Mapping[str, float]] = None, rmse_weight: float = 0.1, lowpass_hz: float = 5.0,
              progress: bool = True) -> FitResult:
    """Fit T_o, t_o, T_c, t_c and the EMG scale factors to ``trial`` (deterministic for a seed)."""
    plant = plant or plant_for_trial(trial)
    muscles, t, series, starts, rates, values = _problem_args(trial, plant, lowpass_hz)
    lo, hi, b = _resolve_bounds(bounds, muscles)
    w = [1.0] * 5 if weights is None else [float(weights.get(k, 0.0)) for k in SERIES]
    t0 = time.perf_counter()
    out = _native.fit_open_loop(plant._native, t, series, starts, rates, values, lo, hi, int(population),
                                int(generations), int(seed), float(mutation), float(crossover), float(dt_s),
                                closing_duration_s, float(rmse_weight), w, _Progress(f"fit {trial.id}", progress))
    elapsed = time.perf_counter() - t0
    settings = {"plant": plant.name, "bounds": {k: list(v) for k, v in b.items()}, "population": population,
                "generations": generations, "seed": seed, "mutation": mutation, "crossover": crossover,
                "dt_s": dt_s, "closing_duration_s": closing_duration_s, "weights": dict(zip(SERIES, w)),
                "rmse_weight": rmse_weight, "lowpass_hz": lowpass_hz, "optimizer": "differential evolution rand/1/bin"}
    return FitResult(trial_id=trial.id, x=list(out["x"]), muscles=muscles, score=out["score"],
                     r2=dict(zip(SERIES, out["r2"])), rmse=dict(zip(SERIES, out["rmse"])), history=list(out["history"]),
                     evaluations=int(out["evaluations"]), elapsed_s=elapsed, settings=settings)


def evaluate(trial: Trial, x: Sequence[float], plant: Optional[Plant] = None, *, dt_s: float = 1e-4,
             closing_duration_s: Optional[float] = None, weights: Optional[Mapping[str, float]] = None,
             rmse_weight: float = 0.1, lowpass_hz: float = 5.0) -> dict:
    """Score one parameter vector ``[T_o (N·m), t_o, T_c (N·m), t_c, scales...]`` on ``trial``."""
    plant = plant or plant_for_trial(trial)
    muscles, t, series, starts, rates, values = _problem_args(trial, plant, lowpass_hz)
    w = [1.0] * 5 if weights is None else [float(weights.get(k, 0.0)) for k in SERIES]
    out = _native.evaluate_open_loop(plant._native, t, series, starts, rates, values, [float(v) for v in x],
                                     float(dt_s), closing_duration_s, float(rmse_weight), w)
    return {"score": out["score"], "r2": dict(zip(SERIES, out["r2"])), "rmse": dict(zip(SERIES, out["rmse"])),
            "diverged": out["diverged"]}


def simulate_fit(fit: FitResult, trial: Trial, plant: Optional[Plant] = None, *, output_rate_hz: float = 1000.0
                 ) -> SimulationResult:
    """The fitted strike as a :class:`SimulationResult` over the trial's time span (same grid as the fit)."""
    plant = plant or plant_for_trial(trial)
    exc = excitation_from_trial(trial, fit.muscles, lowpass_hz=fit.settings.get("lowpass_hz", 5.0))
    rates = {exc[m][1] for m in fit.muscles}
    starts = {exc[m][0] for m in fit.muscles}
    if len(rates) != 1 or len(starts) != 1:
        raise InputError("excitation: the muscles' C(t) series must share one clock")
    t = np.asarray(trial.time_s, dtype=float)
    return plant.simulate(float(t[-1] - t[0]), start_time_s=float(t[0]), pulses=fit.pulses(),
                          excitation={m: exc[m][2] for m in fit.muscles}, excitation_rate_hz=rates.pop(),
                          excitation_start_s=starts.pop(), excitation_scale=dict(zip(fit.muscles, fit.x[4:])),
                          dt_s=fit.settings["dt_s"], output_rate_hz=output_rate_hz)


def plot_fit(fit: FitResult, trial: Trial, path, plant: Optional[Plant] = None) -> None:
    """Observed vs simulated series over time (the paper's Fig. 9 idea), written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sim = simulate_fit(fit, trial, plant)
    t_obs = np.asarray(trial.time_s) * 1e3
    t_sim = sim.time_s * 1e3
    obs = [np.degrees(trial.gape_rad), trial.jaw_tip_xy_m[:, 0] * 1e3, trial.jaw_tip_xy_m[:, 1] * 1e3,
           trial.tongue_tip_xy_m[:, 0] * 1e3, trial.tongue_tip_xy_m[:, 1] * 1e3]
    simd = [sim.gape_deg, sim.jaw_tip_xy_m[:, 0] * 1e3, sim.jaw_tip_xy_m[:, 1] * 1e3,
            sim.tongue_tip_xy_m[:, 0] * 1e3, sim.tongue_tip_xy_m[:, 1] * 1e3]
    labels = ["gape (deg)", "jaw tip x (mm)", "jaw tip y (mm)", "tongue tip x (mm)", "tongue tip y (mm)"]
    fig, axes = plt.subplots(1, 5, figsize=(20, 3.8))
    for ax, o, s, lab, key in zip(axes, obs, simd, labels, SERIES):
        ax.plot(t_obs, o, "o", ms=3, color="0.3", label="observed")
        ax.plot(t_sim, s, "-", color="C1", label="open-loop fit")
        r2 = fit.r2[key]
        ax.set_title(f"{lab}\nr² = {r2:.3f}" if r2 is not None else lab)
        ax.set_xlabel("time (ms)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{trial.id}: open-loop fit (score {fit.score:.3f})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
