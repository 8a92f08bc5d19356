"""The ``frogtongue`` command line.

``frogtongue strike``  simulate a strike (the preset's default open-loop drive), print its summary
                       table and write a PNG of the paths.
``frogtongue params``  show or export a parameter set as TOML.
``frogtongue trials list``     table of the trials in a folder (default: the shipped reference set).
``frogtongue trials show ID``  summary of one trial and a PNG of its kinematics and EMG stages.
``frogtongue synth``   regenerate the synthetic reference set (default: into the package data folder)
                       and print its calibration table.
``frogtongue reproduce``  run the paper's experiments (DESIGN §5); report.md, CSVs and PNGs.
``frogtongue animate``    an animated GIF of a strike (default, or a trial's fitted strike).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Optional, Sequence

import numpy as np

from .errors import FrogtongueError
from .plant import PRESETS, Plant
from .result import SimulationResult
from .trial import REFERENCE_FOLDERS


def _load_plant(args: argparse.Namespace) -> Plant:
    if getattr(args, "params", None):
        return Plant.from_toml(args.params)
    return Plant.preset(args.preset)


def summary_table(result: SimulationResult, title: str) -> str:
    s = result.summary()
    ms = lambda v: "n/a" if math.isnan(v) else f"{v * 1e3:.1f}"  # noqa: E731
    rows = [
        ("peak gape", f"{s['peak_gape_deg']:.1f}", "deg"),
        ("time of peak gape", ms(s["peak_gape_time_s"]), "ms"),
        ("mouth closed again at", ms(s["closed_time_s"]), "ms"),
        ("tongue reach beyond resting jaw tip", f"{s['tongue_reach_m'] * 1e3:.1f}", "mm"),
        ("time of maximum reach", ms(s["tongue_reach_time_s"]), "ms"),
        ("peak GG force", f"{result.muscle('gg', 'muscle_force_n').max() * 1e3:.2f}", "mN")
        if "gg" in result.muscle_names else None,
        ("peak HG force", f"{result.muscle('hg', 'muscle_force_n').max() * 1e3:.2f}", "mN")
        if "hg" in result.muscle_names else None,
    ]
    rows = [r for r in rows if r is not None]
    w = max(len(r[0]) for r in rows)
    lines = [title, "-" * (w + 18)]
    lines += [f"{name:<{w}}  {value:>9} {unit}" for name, value, unit in rows]
    return "\n".join(lines)


def plot_strike(result: SimulationResult, path: str, title: str, plant: Optional[Plant] = None) -> dict:
    """Write the strike figure (gape; jaw-tip and tongue paths; excitation and activation) to
    ``path``. With a ``plant`` that has a mouth the paths panel draws the head as bone (the skull
    and palate; the lower jaw at the sketched instants, filled at the last sample with the tongue
    as its capsules) and marks, in teal, the bone points touched at every sample with a contact
    force > 0. Returns ``{"bones": names drawn, "contact_samples": samples with a contact}``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_ms = result.time_s * 1e3
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    ax = axes[0]
    ax.plot(t_ms, result.gape_deg, color="k")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("gape (deg)")
    ax.set_title("gape angle")
    ax = axes[1]
    jaw = result.jaw_tip_xy_m * 1e3
    tip = result.tongue_tip_xy_m * 1e3
    ax.plot(jaw[:, 0], jaw[:, 1], "o-", ms=3, label="lower-jaw tip")
    ax.plot(tip[:, 0], tip[:, 1], "s-", ms=3, label="tongue tip")
    joints = result.joint_xy_m * 1e3
    sketched = range(0, result.n_samples, max(1, result.n_samples // 8))
    for i in sketched:
        ax.plot(joints[i, :, 0], joints[i, :, 1], color="0.6", lw=1)
    drawn = _strike_bones(ax, result, plant, sketched) if plant is not None else {"bones": [], "contact_samples": 0}
    if not drawn["bones"]:
        ax.plot([0, jaw[0, 0]], [0, 0], color="k", lw=3, label="upper jaw")
    ax.set_aspect("equal")
    ax.set_xlabel("x, anterior (mm)")
    ax.set_ylabel("y, dorsal (mm)")
    ax.set_title("paths (jaw joint at origin)")
    ax.legend(fontsize=8)
    ax = axes[2]
    for j, name in enumerate(result.muscle_names):
        ax.plot(t_ms, result.activation[:, j], label=f"{name} activation")
        ax.plot(t_ms, result.excitation[:, j], "--", label=f"{name} excitation C(t)")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("(0..1)")
    ax.set_title("neural input and activation")
    ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return drawn


def _strike_bones(ax, result: SimulationResult, plant: Plant, sketched: Sequence[int]) -> dict:
    """The bones of :func:`plot_strike`'s paths panel (mm); nothing for a plant without bones."""
    from matplotlib.patches import Polygon

    from ._bones import Bones, capsule_outline
    from .animate import BONE_FACE, BONE_LINE, CONTACT_COLOUR, TONGUE_COLOUR, bone_scene, segment_stretch

    bones = Bones.of(plant)
    if not len(bones):
        return {"bones": [], "contact_samples": 0}
    last = result.n_samples - 1
    stretch = segment_stretch(result, plant)  # a soft tongue's capsules thin as they stretch
    end = bone_scene(result, bones, last, stretch)
    for k, poly in enumerate(end["bone_outlines_m"]):
        ax.add_patch(Polygon(np.asarray(poly) * 1e3, closed=True, facecolor=BONE_FACE, edgecolor=BONE_LINE, lw=0.8,
                             zorder=0.5, label="bone (last sample)" if k == 0 else None))
    for i in sketched:  # the moving bones at the sketched instants, as outlines
        for body, poly in zip(bones.bodies, bones.world(result.joint_xy_m[i])):
            if body >= 0:
                xy = np.vstack([poly, poly[:1]]) * 1e3
                ax.plot(xy[:, 0], xy[:, 1], color=BONE_LINE, lw=0.5, alpha=0.5, zorder=0.6)
    # the tongue at the last sample as the capsules the contact model uses
    jp = result.joint_xy_m[last]
    radii = bones.radii if stretch is None else bones.radii_at(1.0 / np.sqrt(stretch[last]))
    for k, (a, b) in enumerate(zip(jp[1:-1], jp[2:]), start=1):
        r = radii[k] if k < len(radii) else None
        if r:
            ax.add_patch(Polygon(capsule_outline(a, b, r) * 1e3, closed=True, facecolor=TONGUE_COLOUR, alpha=0.6,
                                 edgecolor="none", zorder=0.7, label="tongue (last sample)" if k == 1 else None))
    force = np.asarray(result.get("contact_force_n", np.zeros((result.n_samples, len(bones)))))
    touched = np.flatnonzero((force > 0.0).any(axis=1)) if force.ndim == 2 else np.array([], dtype=int)
    pts = [p for i in touched for hits in bone_scene(result, bones, int(i), stretch)["bone_contacts_m"] for p in hits]
    if pts:
        xy = np.asarray(pts) * 1e3
        ax.plot(xy[:, 0], xy[:, 1], ".", color=CONTACT_COLOUR, ms=3, zorder=5, label="contact (F > 0)")
    return {"bones": list(bones.names), "contact_samples": int(touched.size)}


def cmd_strike(args: argparse.Namespace) -> int:
    plant = _load_plant(args)
    result = plant.simulate(args.duration, output_rate_hz=args.output_rate, dt_s=args.dt)
    title = f"{plant.name}: default open-loop strike, {args.duration * 1e3:.0f} ms, RK4 dt = {args.dt * 1e3:g} ms"
    print(summary_table(result, title))
    os.makedirs(args.out, exist_ok=True)
    png = os.path.join(args.out, "strike.png")
    plot_strike(result, png, title, plant=plant)
    print(f"\nwrote {png}")
    return 0


def cmd_params(args: argparse.Namespace) -> int:
    plant = _load_plant(args)
    text = plant.to_toml()
    if args.output:
        with open(args.output, "w", encoding="utf-8") as fh:
            fh.write(text)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(text)
    return 0


def _load_set(folder: Optional[str], family: Optional[str] = None) -> list:
    """The trials of ``folder``, else the shipped reference set of plant ``family`` (default the
    mouth plant's, frogtongue.synth v2)."""
    from .errors import InputError
    from .trial import load_trials

    if folder and family:
        raise InputError("--family: give --folder or --family, not both", argument="family")
    return load_trials(folder) if folder else load_trials(family=family)


def _find_trial(trial_id: str, folder: Optional[str], family: Optional[str] = None):
    from .errors import InputError

    trials = _load_set(folder, family)
    for tr in trials:
        if tr.id == trial_id:
            return tr
    where = folder or f"the {family or 'litoria-caerulea'} reference set"
    raise InputError(f"id: no trial {trial_id!r} in {where} "
                     f"(have: {', '.join(t.id for t in trials)})", argument="id")


def _emg_label(trial) -> str:
    if not trial.emg:
        return "-"
    return ",".join(trial.emg_channels) + ("" if trial.emg_kind == "raw" else " (envelope)")


def trials_table(trials) -> str:
    """One line per trial: id, individual, mass, frames, duration, EMG channels, provenance."""
    head = ("id", "individual", "mass (g)", "frames", "duration (ms)", "EMG", "provenance")
    rows = [(t.id, t.individual, f"{t.body_mass_g:g}", str(t.n_frames), f"{t.duration_s * 1e3:.1f}",
             _emg_label(t),
             t.provenance_kind) for t in trials]
    widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    fmt = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa: E731
    return "\n".join([fmt(head), "  ".join("-" * w for w in widths)] + [fmt(r) for r in rows])


def trial_summary(trial) -> str:
    gape = trial.gape_deg
    tip_x = trial.tongue_tip_xy_m[:, 0]
    lines = [
        f"trial {trial.id}: {trial.species}, individual {trial.individual}, {trial.body_mass_g:g} g",
        f"  folder            {trial.path}" if trial.path is not None else None,
        f"  frames            {trial.n_frames} at {trial.frame_rate_hz:g} Hz, "
        f"{trial.time_s[0] * 1e3:.1f} .. {trial.time_s[-1] * 1e3:.1f} ms",
    ]
    for name, fld in (("gape", trial.gape_rad), ("jaw tip", trial.jaw_tip_xy_m), ("tongue tip", trial.tongue_tip_xy_m),
                      ("upper-jaw tip", trial.upper_jaw_tip_xy_m), ("prey", trial.prey_xy_m)):
        if fld is not None:
            gaps = int(np.isnan(fld).any(axis=1).sum()) if fld.ndim == 2 else int(np.isnan(fld).sum())
            lines.append(f"  {name:<17} {trial.n_frames - gaps} frames digitized, {gaps} missing")
    if np.isfinite(gape).any():
        i = int(np.nanargmax(gape))
        lines.append(f"  peak gape         {gape[i]:.1f} deg at {trial.time_s[i] * 1e3:.1f} ms")
    if np.isfinite(tip_x).any():
        i = int(np.nanargmax(tip_x))
        lines.append(f"  max tongue tip x  {tip_x[i] * 1e3:.2f} mm at {trial.time_s[i] * 1e3:.1f} ms")
    if trial.emg:
        lines.append(f"  EMG               {', '.join(trial.emg_channels)} ({trial.emg_kind}), "
                     f"{trial.emg_time_s.size} samples at {trial.emg_rate_hz:g} Hz, "
                     f"{trial.emg_time_s[0] * 1e3:.1f} .. {trial.emg_time_s[-1] * 1e3:.1f} ms")
    else:
        lines.append("  EMG               none")
    prov = trial.provenance
    desc = prov["kind"]
    if "generator" in prov:
        desc += f", generator {prov['generator']}"
    if "seed" in prov:
        desc += f", seed {prov['seed']}"
    lines.append(f"  provenance        {desc}")
    if prov.get("notes"):
        lines.append(f"  notes             {' '.join(str(prov['notes']).split())}")
    return "\n".join(line for line in lines if line is not None)


def _emg_stages(trial) -> tuple:
    """(stages per channel, note). Stages are lists of (label, time_s, values); processed with
    ``frogtongue.emg.process`` when that module exists and the EMG is raw, raw traces otherwise."""
    stages = {}
    if trial.emg_kind == "envelope":
        return {m: [("envelope", trial.emg_time_s, v)] for m, v in trial.emg.items()}, "processed envelopes"
    try:
        from . import emg as emg_module
    except ImportError:
        emg_module = None
    if emg_module is None:
        return {m: [("raw (V)", trial.emg_time_s, v)] for m, v in trial.emg.items()}, \
            "raw EMG only (frogtongue.emg is not available)"
    names = ("raw", "bandpassed", "rectified", "baseline_subtracted", "envelope", "normalized")
    try:
        for m, raw in trial.emg.items():
            p = emg_module.process(raw, trial.emg_rate_hz)
            t_raw = trial.emg_time_s
            t_p = np.asarray(p.time_s, dtype=float)
            t_p = t_p - t_p[0] + t_raw[0]  # processed series start with the raw record
            stages[m] = []
            for name in names:
                v = np.asarray(getattr(p, name), dtype=float)
                if v.size == t_raw.size:
                    t = t_raw
                elif v.size == t_p.size:
                    t = t_p
                else:  # resampled onto some other clock: spread over the record
                    t = np.linspace(t_raw[0], t_raw[-1], v.size)
                stages[m].append((name, t, v))
    except (FrogtongueError, ValueError) as exc:
        return {m: [("raw (V)", trial.emg_time_s, v)] for m, v in trial.emg.items()}, \
            f"raw EMG only (processing failed: {exc})"
    return stages, "EMG stages from frogtongue.emg.process"


def plot_trial(trial, path: str) -> str:
    """Kinematic series (and EMG stages, if any) of ``trial`` as a PNG; returns a note on the EMG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stages, note = _emg_stages(trial) if trial.emg else ({}, "no EMG")
    n_rows = 1 + len(stages)
    fig, axes = plt.subplots(n_rows, 3, figsize=(15, 3.8 * n_rows), squeeze=False)
    t_ms = trial.time_s * 1e3
    ax = axes[0, 0]
    ax.plot(t_ms, trial.gape_deg, "o-", ms=3, color="k")
    ax.set(xlabel="time (ms)", ylabel="gape (deg)", title="gape angle")
    ax = axes[0, 1]
    for label, xy, mk in (("jaw tip", trial.jaw_tip_xy_m, "o"), ("tongue tip", trial.tongue_tip_xy_m, "s")):
        ax.plot(t_ms, xy[:, 0] * 1e3, mk + "-", ms=3, label=f"{label} x")
        ax.plot(t_ms, xy[:, 1] * 1e3, mk + "--", ms=3, label=f"{label} y")
    ax.set(xlabel="time (ms)", ylabel="position (mm)", title="tip coordinates")
    ax.legend(fontsize=8)
    ax = axes[0, 2]
    for label, xy, mk in (("lower-jaw tip", trial.jaw_tip_xy_m, "o"), ("tongue tip", trial.tongue_tip_xy_m, "s"),
                          ("upper-jaw tip", trial.upper_jaw_tip_xy_m, "^"), ("prey", trial.prey_xy_m, "x")):
        if xy is not None:
            ax.plot(xy[:, 0] * 1e3, xy[:, 1] * 1e3, mk + "-", ms=3, label=label)
    ax.plot([0], [0], "k+", ms=10, label="jaw joint")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x, anterior (mm)", ylabel="y, dorsal (mm)", title="paths")
    ax.legend(fontsize=8)
    groups = (("raw", "bandpassed", "raw (V)"), ("rectified", "baseline_subtracted", "envelope"), ("normalized",))
    ylabels = ("V", "(0..1)" if trial.emg_kind == "envelope" else "V", "(0..1)")
    for r, (muscle, series) in enumerate(stages.items(), start=1):
        by_name = {name: (t, v) for name, t, v in series}
        for c, group in enumerate(groups):
            ax = axes[r, c]
            drawn = False
            for name in group:
                if name in by_name:
                    t, v = by_name[name]
                    ax.plot(t * 1e3, v, lw=0.8, label=name)
                    drawn = True
            if drawn:
                ax.set(xlabel="time (ms)", ylabel=ylabels[c], title=f"{muscle} EMG")
                ax.legend(fontsize=8)
            else:
                ax.set_axis_off()
    fig.suptitle(f"trial {trial.id} ({trial.provenance_kind}): {trial.species}, {trial.individual}; {note}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return note


def cmd_trials_list(args: argparse.Namespace) -> int:
    trials = _load_set(args.folder, args.family)
    if not args.folder:
        from .trial import reference_folder

        gens = sorted({str(t.provenance.get("generator", "-")) for t in trials})
        fam = args.family or "litoria-caerulea"
        print(f"the shipped synthetic reference set of plant family {fam} ({', '.join(gens)}): "
              f"{reference_folder(fam)}\n")
    print(trials_table(trials))
    return 0


def cmd_trials_show(args: argparse.Namespace) -> int:
    trial = _find_trial(args.id, args.folder, args.family)
    print(trial_summary(trial))
    os.makedirs(args.out, exist_ok=True)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in trial.id)
    png = os.path.join(args.out, f"trial-{safe}.png")
    note = plot_trial(trial, png)
    print(f"\nwrote {png} ({note})")
    return 0


def _trial_arg(spec: str, folder: Optional[str] = None, family: Optional[str] = None):
    """A trial folder path, or the id of a trial in ``folder`` (default: the shipped set of
    ``family``, the mouth plant's unless given)."""
    from .trial import load_trial

    if os.path.isdir(spec):
        return load_trial(spec)
    return _find_trial(spec, folder, family)


def cmd_fit(args: argparse.Namespace) -> int:
    from . import fit

    trial = _trial_arg(args.trial, args.folder, args.family)
    if args.params:
        plant, source = Plant.from_toml(args.params), f"--params {args.params}"
    elif args.preset:
        plant, source = Plant.preset(args.preset), f"--preset {args.preset}"
    else:
        plant, source = fit.plant_for_trial(trial), fit.plant_source(trial)[2]
    print(f"plant: {plant.name} ({source})")
    res = fit.fit_trial(trial, plant, bounds="wide" if args.wide else "paper", population=args.population,
                        generations=args.generations, restarts=args.restarts, polish_evaluations=args.polish,
                        seed=args.seed, dt_s=args.dt,
                        closing_duration_s=args.closing_duration, progress=not args.quiet)
    res.settings["plant_source"] = source
    print(fit.TABLE_HEADER)
    print(res.table_row())
    print("RMSE: " + ", ".join(
        f"{k} {v:.4g} {'rad' if k == 'gape' else 'm'}" if v is not None else f"{k} n/a" for k, v in res.rmse.items()))
    print("restarts: " + ", ".join(f"{r['score']:.4f}" + (" (best)" if r["restart"] == res.best_restart else "")
                                    for r in res.restarts))
    print(f"score {res.score:.4f} after {res.evaluations} rollouts in {res.elapsed_s:.1f} s (plant {plant.name}, seed {args.seed})")
    os.makedirs(args.out, exist_ok=True)
    res.to_json(os.path.join(args.out, "fit.json"))
    png = os.path.join(args.out, "fit.png")
    fit.plot_fit(res, trial, png, plant)
    print(f"wrote {os.path.join(args.out, 'fit.json')} and {png}")
    return 0


def cmd_synth(args: argparse.Namespace) -> int:
    from . import synth
    from .trial import load_trials, reference_folder

    spec = synth.VERSIONS[args.version]
    out = args.out if args.out else str(reference_folder(spec["family"]))
    synth.generate_set(out, seed=args.seed, force=args.force, version=args.version)  # FileExistsError without --force
    trials = [t for t in load_trials(out) if t.id in synth.TRIAL_IDS]
    print(f"wrote {len(trials)} synthetic trials ({spec['generator']}, plant family {spec['family']}, "
          f"seed {args.seed}) to {out}\n")
    print(synth.calibration_table(trials))
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from . import experiments
    from .trial import load_trials

    t0 = time.perf_counter()
    trials = load_trials(args.trials) if args.trials else None
    families = experiments.PLANT_FAMILIES if args.plant == "both" else (args.plant,)
    pop, gens = experiments.QUICK_BUDGET if args.quick else experiments.FULL_BUDGET
    print(f"frogtongue reproduce: Mallett et al. (2001) experiments (DESIGN §5) on {' and '.join(families)}, "
          f"fits {pop}x{gens}, seed {args.seed}\n")
    by_family = experiments.run_plants(families, quick=args.quick, seed=args.seed, trials=trials,
                                       echo=lambda s: print(s + ("" if " side by side: " in s else "\n")))
    settings = {"quick": args.quick, "seed": args.seed, "fit budget": f"{pop}x{gens}",
                "trials": args.trials or "each plant's shipped synthetic reference set",
                "runtime": f"{time.perf_counter() - t0:.1f} s"}
    paths = experiments.write_reports(by_family, args.out, settings=settings)
    print("\n" + experiments.side_by_side_table(by_family))
    # Experiment 5 again on the soft tongue, beside the rigid plants' verdicts.
    soft = experiments.tongue_shortening_soft()
    print("\n<" + experiments.SOFT_PLANT + "> " + soft.console())
    rigid = " | ".join(f"{f} {o.verdict.upper()}" for f, v in by_family.items() for o in v if o.number == 5)
    print(f"[5] rigid vs soft tongue: {rigid} | {experiments.SOFT_PLANT} {soft.verdict.upper()}")
    paths += experiments.write_report([soft], os.path.join(args.out, experiments.SOFT_PLANT),
                                      settings={**settings, "plant": experiments.SOFT_PLANT})
    n = sum(len(v) for v in by_family.values())
    print(f"\nwrote {len(paths)} files to {args.out} (report.md; per plant a folder with report.md, CSVs and PNGs; "
          f"{n} experiments) in {time.perf_counter() - t0:.1f} s")
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from . import animate as anim
    from . import fit as fitmod

    fitted = anim.fit_from_json(args.fit) if args.fit else None
    family = args.family
    if (family is None and not args.folder and fitted is not None
            and str(fitted.settings.get("plant", "")).startswith("mallett-2001")):
        family = "mallett-2001"  # a fit made with the 2001 model: its trial is in the v1 set
    trial = None
    if args.trial:
        trial = _trial_arg(args.trial, args.folder, family)
    elif fitted is not None:
        trial = _trial_arg(fitted.trial_id, args.folder, family)
    if args.params:
        plant = Plant.from_toml(args.params)
    elif args.preset:
        plant = Plant.preset(args.preset)
    elif fitted is not None and fitted.settings.get("plant") in PRESETS:
        plant = Plant.preset(fitted.settings["plant"])
    elif trial is not None:
        plant = fitmod.plant_for_trial(trial)
    else:
        plant = Plant.preset()
    if trial is not None:
        result = anim.strike_for_trial(trial, plant, fit=fitted)
        title = f"{trial.id}: {'fitted' if fitted is not None else 'default'} strike ({plant.name})"
    else:
        result = plant.simulate(args.duration, output_rate_hz=1000.0)
        title = f"{plant.name}: default strike"
    info = anim.animate(result, args.out, trial=trial, plant=plant, fps=args.fps, max_frames=args.frames,
                        size_px=(args.width, args.height), muscles=not args.no_muscles, title=title)
    print(anim.describe(info))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="frogtongue", description="Frog jaw-tongue strike simulator (Mallett et al. 2001).")
    sub = p.add_subparsers(dest="command", required=True)

    def plant_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--preset", default="litoria-caerulea", choices=PRESETS, help="shipped parameter set")
        sp.add_argument("--params", help="a TOML parameter file (overrides --preset)")

    def family_arg(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--family", choices=list(REFERENCE_FOLDERS),
                        help="the shipped synthetic reference set of this plant family: litoria-caerulea (default; "
                             "frogtongue.synth v2, the mouth plant) or mallett-2001 (frogtongue.synth v1, the 2001 model)")

    s = sub.add_parser("strike", help="simulate the default strike, print a summary, plot the paths")
    plant_args(s)
    s.add_argument("--duration", type=float, default=0.2, help="seconds (default 0.2)")
    s.add_argument("--dt", type=float, default=1e-4, help="RK4 physics step in seconds (default 1e-4)")
    s.add_argument("--output-rate", type=float, default=1000.0, help="output samples per second (default 1000)")
    s.add_argument("--out", default="out", help="folder for strike.png (default ./out)")
    s.set_defaults(func=cmd_strike)

    s = sub.add_parser("params", help="print or export a parameter set as TOML")
    plant_args(s)
    s.add_argument("--output", "-o", help="write to this file instead of stdout")
    s.set_defaults(func=cmd_params)

    s = sub.add_parser("trials", help="list or show strike trials (DESIGN §4)")
    tsub = s.add_subparsers(dest="trials_command", required=True)
    folder_help = "folder of trial folders (default: the shipped reference set of --family)"
    t = tsub.add_parser("list", help="table of the trials in a folder")
    t.add_argument("--folder", help=folder_help)
    family_arg(t)
    t.set_defaults(func=cmd_trials_list)
    t = tsub.add_parser("show", help="summary of one trial and a PNG of its kinematics and EMG")
    t.add_argument("id", help="trial id")
    t.add_argument("--folder", help=folder_help)
    family_arg(t)
    t.add_argument("--out", default="out", help="folder for trial-ID.png (default ./out)")
    t.set_defaults(func=cmd_trials_show)

    from . import fit as fit_defaults

    s = sub.add_parser("fit", help="fit the open-loop model (torque pulses, EMG scales) to a trial")
    s.add_argument("trial", help="a trial folder, or the id of a shipped trial (see `frogtongue trials list`)")
    s.add_argument("--out", required=True, help="folder for fit.json and fit.png")
    s.add_argument("--folder", help="look the id up in this trial set instead of the shipped one")
    family_arg(s)
    s.add_argument("--preset", choices=PRESETS, help="plant preset (default: the family's base preset scaled to the "
                                                     "trial's body_mass_g as its L-presets are; the L-preset itself "
                                                     "when its mass is the trial's)")
    s.add_argument("--params", help="a TOML parameter file for the plant")
    s.add_argument("--wide", action="store_true", help="wider bounds than the paper's ranges")
    s.add_argument("--population", type=int, default=fit_defaults.DEFAULT_POPULATION,
                   help=f"differential-evolution population (default {fit_defaults.DEFAULT_POPULATION})")
    s.add_argument("--generations", type=int, default=fit_defaults.DEFAULT_GENERATIONS,
                   help=f"generations per restart (default {fit_defaults.DEFAULT_GENERATIONS})")
    s.add_argument("--restarts", type=int, default=fit_defaults.DEFAULT_RESTARTS,
                   help=f"independent seeded DE runs, best kept (default {fit_defaults.DEFAULT_RESTARTS})")
    s.add_argument("--polish", type=int, default=fit_defaults.DEFAULT_POLISH_EVALUATIONS,
                   help="rollouts of the polish: 8 members from each of the best 3 runs continued as a small "
                        "JADE DE for a fifth of it each, then the one that scored highest for the rest (default "
                        f"{fit_defaults.DEFAULT_POLISH_EVALUATIONS}; 0: none)")
    s.add_argument("--seed", type=int, default=0, help="optimizer seed (default 0)")
    s.add_argument("--dt", type=float, default=1e-4, help="RK4 physics step, s (default 1e-4)")
    s.add_argument("--closing-duration", type=float, default=None,
                   help="closing pulse duration, s (default: held to the end of the trial)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_fit)

    from .synth import DEFAULT_SEED, DEFAULT_VERSION, VERSIONS

    s = sub.add_parser("synth", help="regenerate a synthetic reference set (docs/data.md)")
    s.add_argument("--version", choices=list(VERSIONS), default=DEFAULT_VERSION,
                   help=f"generator version (default {DEFAULT_VERSION}): v2 = the mouth plant (litoria-caerulea), "
                        "v1 = the 2001 model (mallett-2001)")
    s.add_argument("--out", help="folder for the trial folders (default: the version's package data folder, "
                                 "frogtongue/data/trials for v2, frogtongue/data/trials-mallett-2001 for v1)")
    s.add_argument("--seed", type=int, default=DEFAULT_SEED,
                   help=f"master seed (default {DEFAULT_SEED}: the shipped set)")
    s.add_argument("--force", action="store_true", help="replace existing trial files")
    s.set_defaults(func=cmd_synth)

    s = sub.add_parser("reproduce", help="run every experiment of the paper (DESIGN §5) and write a report folder")
    s.add_argument("--out", default="out/reproduce", help="report folder (default ./out/reproduce)")
    s.add_argument("--quick", action="store_true", help="tiny fit budget (8x3): the whole run in seconds")
    s.add_argument("--seed", type=int, default=0, help="seed of the fits and the perturbations (default 0)")
    s.add_argument("--trials", help="folder of trials for Table 1 of every plant (default: each plant's own shipped "
                                    "synthetic reference set)")
    s.add_argument("--plant", choices=["both", "mallett-2001", "litoria-caerulea"], default="both",
                   help="run on both plants side by side (default), or on one")
    s.set_defaults(func=cmd_reproduce)

    s = sub.add_parser("animate", help="write an animated GIF of a strike (optionally over a trial's points)")
    s.add_argument("--out", required=True, help="the GIF file to write")
    s.add_argument("--preset", choices=PRESETS, help="plant preset (default: the fit's or the trial's, else the default)")
    s.add_argument("--params", help="a TOML parameter file for the plant")
    s.add_argument("--trial", help="a trial folder or the id of a shipped trial: overlay its observed points")
    s.add_argument("--folder", help="look trial ids up in this trial set instead of the shipped one")
    family_arg(s)
    s.add_argument("--fit", help="a fit.json from `frogtongue fit`: animate the fitted strike (of --trial or its own trial)")
    s.add_argument("--duration", type=float, default=0.2, help="seconds, without a trial (default 0.2)")
    s.add_argument("--fps", type=float, default=20.0, help="frames per second of the GIF (default 20)")
    s.add_argument("--frames", type=int, default=80, help="at most this many frames (default 80)")
    s.add_argument("--width", type=int, default=320, help="pixels (default 320)")
    s.add_argument("--height", type=int, default=240, help="pixels (default 240)")
    s.add_argument("--no-muscles", action="store_true", help="do not draw the muscle lines")
    s.set_defaults(func=cmd_animate)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (FrogtongueError, OSError) as exc:
        print(f"frogtongue: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
