"""Fitting the paper's open-loop model to a trial (Mallett et al. 2001, Table 1).

The open-loop drive: one opening and one closing jaw torque pulse (magnitude, onset) and, per
muscle, the trial's processed EMG C(t) times a scale factor. :func:`fit_trial` finds
T_o, t_o, T_c, t_c and the scale factors by seeded differential evolution in Rust (the whole
population of rollouts evaluated in parallel, GIL released), maximizing the mean r² of gape,
jaw tip x, y and tongue tip x, y with a small RMSE term (see ``frogtongue::fit`` and
``docs/fitting.md`` for the objective and why).

Bounds default to the paper's ranges (T_o 345-585 dyn·cm, t_o 0.4-10 ms, T_c 271-549 dyn·cm,
t_c 15-35 ms) and EMG scale factors in [0, 1]; ``bounds="wide"`` widens them.

Restarts: :func:`fit_trial` runs ``restarts`` independent seeded DE runs (default
:data:`DEFAULT_RESTARTS`) and keeps the best by the objective; every run's score is in
``FitResult.restarts`` and fit.json. The plant: :func:`plant_for_trial` scales the family's
base preset to the trial's ``body_mass_g`` by the family's scaling rule (the rule its L-presets
are made with), using the individual's preset itself when its body mass is the trial's.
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

__all__ = ["PAPER_BOUNDS", "WIDE_BOUNDS", "DEFAULT_RESTARTS", "DEFAULT_POPULATION", "DEFAULT_GENERATIONS", "DEFAULT_POLISH_EVALUATIONS",
           "FitResult",
           "fit_trial", "evaluate", "excitation_from_trial", "plant_for_trial", "plant_source"]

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


#: The default budget and settings of :func:`fit_trial` and ``frogtongue fit``: 3 restarts of a
#: 32 × 30 best/1/bin differential evolution (F dithered in 0.5-1 per generation, CR 0.7, as
#: scipy's), then the polish, 1,560 rollouts of JADE's current-to-pbest/1/bin on 8 members taken
#: from a run's best, by successive halving: each of the 3 runs gets a first stage of 296
#: rollouts (0.19 of the polish), the one that scores highest after it the remaining 672
#: (4,536 rollouts in all; docs/fitting.md gives its run time, what it finds and the other
#: splits of the same budget measured).
DEFAULT_RESTARTS = 3
DEFAULT_POPULATION = 32
DEFAULT_GENERATIONS = 30
DEFAULT_POLISH_EVALUATIONS = 1560
DEFAULT_POLISH_MEMBERS = 8
DEFAULT_STRATEGY = "best1bin"
DEFAULT_MUTATION = (0.5, 1.0)
DEFAULT_CROSSOVER = 0.7
DEFAULT_POLISH_STRATEGY: Optional[str] = "currenttopbest1bin"
DEFAULT_POLISH_RUNS = 3
#: No race of the restarts and uniform initial populations by default: both were measured against
#: the default and did not beat it (docs/fitting.md, "A race of the restarts, and Latin-hypercube
#: starts").
DEFAULT_RACE_GENERATIONS = 0
DEFAULT_RACE_KEEP = 0
DEFAULT_LATIN_HYPERCUBE = False
#: Each polished run's first stage, as a fraction of ``polish_evaluations`` (when
#: ``polish_first_stage`` is not given).
DEFAULT_POLISH_FIRST_STAGE_FRACTION = 0.19

#: How each family's individuals are scaled from its base preset (``frogtongue::params``): the
#: mouth plant with dynamic similarity (timing ∝ length), the 2001 model isometrically.
FAMILY_SCALING = {"litoria-caerulea": "dynamic", "mallett-2001": "isometric"}


def _same_mass(a_kg: Optional[float], b_kg: float) -> bool:
    return a_kg is not None and abs(a_kg - b_kg) <= 1e-9 * max(abs(a_kg), abs(b_kg))


def plant_source(trial: Trial, family: Optional[str] = None) -> tuple:
    """``(preset name, body mass in kg to scale it to or None, why)``: what
    :func:`plant_for_trial` builds for ``trial``."""
    from .plant import family_preset

    fam = family or trial_family(trial)
    mass_kg = float(trial.body_mass_g) * 1e-3
    name = family_preset(trial.individual, fam)
    if name != fam:
        own = Plant.preset(name).to_dict().get("body_mass_kg")
        if _same_mass(own, mass_kg):
            return name, None, f"preset {name}: individual {trial.individual}, {trial.body_mass_g:g} g as the trial"
    base = Plant.preset(fam).to_dict().get("body_mass_kg")
    if _same_mass(base, mass_kg):
        return fam, None, f"preset {fam}: {trial.body_mass_g:g} g as the trial"
    rule = FAMILY_SCALING[fam]
    return fam, mass_kg, (f"preset {fam} ({base * 1e3:g} g) scaled to the trial's {trial.body_mass_g:g} g "
                          f"({rule} similarity, as its L-presets)")


def plant_for_trial(trial: Trial, family: Optional[str] = None) -> Plant:
    """The plant a trial is fitted with in ``family`` (default: :func:`trial_family`): the
    preset of the trial's individual (L-1, L-2, L-3) when its body mass is the trial's
    ``body_mass_g``, else the family's base preset scaled to ``body_mass_g`` by the rule the
    family's L-presets are made with (:data:`FAMILY_SCALING`; :meth:`Plant.scaled_to_body_mass`)."""
    name, mass_kg, _why = plant_source(trial, family)
    plant = Plant.preset(name)
    if mass_kg is None:
        return plant
    fam = family or trial_family(trial)
    return plant.scaled_to_body_mass(mass_kg, dynamic=FAMILY_SCALING[fam] == "dynamic",
                                     name=f"{name} scaled to {trial.body_mass_g:g} g")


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
    #: One dict per restart: ``restart``, ``seed``, ``score``, ``r2``, ``rmse``, ``evaluations``, ``x``.
    restarts: list = dataclasses.field(default_factory=list)
    #: Which restart won (index into ``restarts``).
    best_restart: int = 0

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
                "evaluations": self.evaluations, "elapsed_s": self.elapsed_s, "restarts": self.restarts,
                "best_restart": self.best_restart}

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
              population: int = DEFAULT_POPULATION, generations: int = DEFAULT_GENERATIONS,
              restarts: int = DEFAULT_RESTARTS, polish_evaluations: int = DEFAULT_POLISH_EVALUATIONS,
              seed: int = 0, mutation: Union[float, Sequence[float]] = DEFAULT_MUTATION,
              crossover: float = DEFAULT_CROSSOVER, strategy: str = DEFAULT_STRATEGY,
              polish_members: int = DEFAULT_POLISH_MEMBERS, polish_strategy: Optional[str] = DEFAULT_POLISH_STRATEGY,
              polish_runs: int = DEFAULT_POLISH_RUNS, polish_first_stage: Optional[int] = None,
              race_generations: int = DEFAULT_RACE_GENERATIONS, race_keep: int = DEFAULT_RACE_KEEP,
              latin_hypercube: bool = DEFAULT_LATIN_HYPERCUBE,
              dt_s: float = 1e-4, closing_duration_s: Optional[float] = None,
              weights: Optional[Mapping[str, float]] = None, rmse_weight: float = 0.1, lowpass_hz: float = 5.0,
              progress: bool = True) -> FitResult:
    """Fit T_o, t_o, T_c, t_c and the EMG scale factors to ``trial`` (deterministic for a seed).

    ``restarts`` independent DE runs (restart 0 seeded ``seed``, so ``restarts=1,
    polish_evaluations=0`` is one plain run); the best by the objective is polished (its best
    ``polish_members`` members continue as a small DE (``polish_strategy``, default the runs'
    ``strategy``) for up to ``polish_evaluations`` rollouts) and returned; every run's score is in
    ``.restarts``. With ``polish_runs`` > 1 the polish is a successive halving: each of the best
    ``polish_runs`` runs is polished for ``polish_first_stage`` rollouts (default
    :data:`DEFAULT_POLISH_FIRST_STAGE_FRACTION` of ``polish_evaluations``), the one that scores
    highest after it for the rest, and ``best_restart`` is that run (each polished run's
    ``first_stage_score`` is in ``.restarts``). ``strategy`` is ``"best1bin"``,
    ``"rand1bin"`` or ``"currenttopbest1bin"`` (JADE, ``frogtongue::fit::DeStrategy``); ``mutation`` a fixed F or a ``(low, high)`` range drawn per generation.
    ``race_generations`` > 0 races the runs (``frogtongue::fit::RaceOptions``): each run first gets
    that many generations, then only the best ``race_keep`` go on to ``generations``.
    ``latin_hypercube`` starts each run from a Latin-hypercube population instead of a uniform one. The plant defaults to :func:`plant_for_trial` (scaled to the trial's body mass)."""
    restarts = _checks.integer("restarts", restarts, minimum=1)
    race_generations = _checks.integer("race_generations", race_generations, minimum=0)
    race_keep = _checks.integer("race_keep", race_keep, minimum=1 if race_generations else 0)
    polish_evaluations = _checks.integer("polish_evaluations", polish_evaluations, minimum=0)
    polish_members = _checks.integer("polish_members", polish_members, minimum=4)
    polish_runs = _checks.integer("polish_runs", polish_runs, minimum=1)
    if polish_first_stage is None:
        polish_first_stage = int(polish_evaluations * DEFAULT_POLISH_FIRST_STAGE_FRACTION) if polish_runs > 1 else 0
    polish_first_stage = _checks.integer("polish_first_stage", polish_first_stage, minimum=0)
    if isinstance(mutation, (int, float)):
        f_lo = f_hi = float(mutation)
    else:
        m = [float(v) for v in mutation]
        if len(m) != 2:
            raise InputError(f"mutation: a number or a (low, high) dither range, got {_checks.plain(mutation)}")
        f_lo, f_hi = m
    why = None
    if plant is None:
        plant = plant_for_trial(trial)
        why = plant_source(trial)[2]
    muscles, t, series, starts, rates, values = _problem_args(trial, plant, lowpass_hz)
    lo, hi, b = _resolve_bounds(bounds, muscles)
    w = [1.0] * 5 if weights is None else [float(weights.get(k, 0.0)) for k in SERIES]
    t0 = time.perf_counter()
    out = _native.fit_open_loop(plant._native, t, series, starts, rates, values, lo, hi, int(population),
                                int(generations), int(seed), f_lo, float(crossover), float(dt_s),
                                closing_duration_s, float(rmse_weight), w, _Progress(f"fit {trial.id}", progress),
                                restarts, polish_evaluations, f_hi, strategy, polish_members, polish_strategy,
                                polish_runs, polish_first_stage, race_generations, race_keep,
                                bool(latin_hypercube))
    elapsed = time.perf_counter() - t0
    settings = {"plant": plant.name, "plant_source": why or "given", "bounds": {k: list(v) for k, v in b.items()},
                "population": population, "generations": generations, "restarts": restarts,
                "polish_evaluations": polish_evaluations, "best_restart_score": out["best_restart_score"], "seed": seed,
                "mutation": f_lo if f_lo == f_hi else [f_lo, f_hi], "crossover": crossover, "strategy": strategy,
                "polish_members": polish_members, "polish_strategy": polish_strategy or strategy,
                "polish_runs": polish_runs, "polish_first_stage": polish_first_stage,
                "race_generations": race_generations, "race_keep": race_keep, "latin_hypercube": bool(latin_hypercube),
                "dt_s": dt_s, "closing_duration_s": closing_duration_s, "weights": dict(zip(SERIES, w)),
                "rmse_weight": rmse_weight, "lowpass_hz": lowpass_hz,
                "optimizer": f"differential evolution {strategy} (F {f_lo:g}" + (f"-{f_hi:g} dithered" if f_hi > f_lo else "")
                             + f", CR {crossover:g}), independent seeded restarts"
                             + (" from Latin-hypercube populations" if latin_hypercube else "")
                             + (f" raced (the best {race_keep} go on after {race_generations} generations)"
                                if 0 < race_generations < generations and race_keep < restarts else "")
                             + ", then the polish: "
                             f"{polish_members} members from a run's best continued as a small {polish_strategy or strategy} "
                             "population" + (f", first {polish_first_stage} rollouts for each of the best {polish_runs} runs, "
                                             "then the rest for the one that scored highest" if polish_runs > 1 else
                                             " for the best run")}
    runs = [{"restart": int(r["restart"]), "seed": int(r["seed"]), "score": r["score"],
             "r2": dict(zip(SERIES, r["r2"])), "rmse": dict(zip(SERIES, r["rmse"])),
             "evaluations": int(r["evaluations"]), "x": list(r["x"]),
             "first_stage_score": r["first_stage_score"], "continued_seed": r["continued_seed"]}
            for r in out["restarts"]]
    return FitResult(trial_id=trial.id, x=list(out["x"]), muscles=muscles, score=out["score"],
                     r2=dict(zip(SERIES, out["r2"])), rmse=dict(zip(SERIES, out["rmse"])), history=list(out["history"]),
                     evaluations=int(out["evaluations"]), elapsed_s=elapsed, settings=settings, restarts=runs,
                     best_restart=int(out["best_restart"]))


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


#: "Finds the flip": the fitted tongue tip's peak excursion (largest distance from where it
#: starts) is within this factor of the observed trial's, and the tongue tip's x and y paths
#: have at least these r². A missed flip (the tongue stays in while the jaw opens and closes on
#: time) scores excursion ratios mostly of 0.3-0.55, or tongue r² far below; the mouth plant's fits
#: that do flip reach 0.6-0.95 of the synthetic trials' excursion (their generator adds what the
#: open-loop model lacks, docs/data.md) with tongue x r² > 0.98.
FLIP_EXCURSION_RATIO = (0.55, 1.45)
FLIP_MIN_R2_TONGUE_X = 0.95
FLIP_MIN_R2_TONGUE_Y = 0.85


def tongue_excursion_series_m(tongue_tip_xy_m) -> np.ndarray:
    """Distance of each tongue tip position from the first (m), over rows without gaps (the caller
    drops them: every row must be finite)."""
    p = np.asarray(tongue_tip_xy_m, dtype=float)
    return np.hypot(p[:, 0] - p[0, 0], p[:, 1] - p[0, 1])


def tongue_excursion_m(tongue_tip_xy_m) -> float:
    """Peak distance of the tongue tip from its first position (m; digitizing gaps skipped)."""
    p = np.asarray(tongue_tip_xy_m, dtype=float)
    ok = np.all(np.isfinite(p), axis=1)
    p = p[ok]
    return float(np.max(tongue_excursion_series_m(p))) if len(p) else float("nan")


def flip_check(fit: FitResult, trial: Trial, plant: Optional[Plant] = None) -> dict:
    """Whether the fitted strike flips the tongue out as the trial does: ``found`` when the peak
    tongue excursion ratio (fitted / observed) lies in :data:`FLIP_EXCURSION_RATIO`, tongue x
    r² >= :data:`FLIP_MIN_R2_TONGUE_X` and tongue y r² >= :data:`FLIP_MIN_R2_TONGUE_Y`."""
    sim = simulate_fit(fit, trial, plant, output_rate_hz=float(trial.frame_rate_hz))
    ratio = tongue_excursion_m(sim.tongue_tip_xy_m) / tongue_excursion_m(trial.tongue_tip_xy_m)
    r2x, r2y = fit.r2.get("tongue_x"), fit.r2.get("tongue_y")
    lo, hi = FLIP_EXCURSION_RATIO
    found = bool(lo <= ratio <= hi and r2x is not None and r2x >= FLIP_MIN_R2_TONGUE_X
                 and r2y is not None and r2y >= FLIP_MIN_R2_TONGUE_Y)
    return {"found": found, "excursion_ratio": float(ratio), "r2_tongue_x": r2x, "r2_tongue_y": r2y}


def objective(trial: Trial, plant: Optional[Plant] = None, *, dt_s: float = 1e-4,
              closing_duration_s: Optional[float] = None, rmse_weight: float = 0.1,
              lowpass_hz: float = 5.0) -> tuple:
    """``(score(x), lower, upper)``: the fit's objective as a Python function of the parameter
    vector (the trial's EMG processed once) and the paper bounds, for outside optimizers (e.g.
    ``scipy.optimize.differential_evolution``; benchmarks/fit_restarts.py)."""
    plant = plant or plant_for_trial(trial)
    muscles, t, series, starts, rates, values = _problem_args(trial, plant, lowpass_hz)
    lo, hi, _b = _resolve_bounds("paper", muscles)
    native = plant._native

    def score(x) -> float:
        out = _native.evaluate_open_loop(native, t, series, starts, rates, values, [float(v) for v in x],
                                         float(dt_s), closing_duration_s, float(rmse_weight), [1.0] * 5)
        return float(out["score"])

    return score, lo, hi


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
