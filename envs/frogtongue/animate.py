"""Animated GIFs of a strike: the jaw and tongue segments of any :class:`SimulationResult`.

:func:`animate` draws, per frame, the fixed upper jaw, the lower jaw and the tongue segments
(from ``joint_xy_m``), optionally the muscle lines (needs the ``plant`` for their attachment
points; line weight follows activation) and, when a ``trial`` is given, its observed jaw-tip and
tongue-tip points at the nearest video field. A ``plant`` with a mouth is drawn as bone instead of
the two jaw lines: the skull and palate and the lower jaw as their outlines (ivory), the tongue
as capsules of its own radius, and a bone whose contact force is > 0
(``SimulationResult.contact_force_n``) outlined in teal with a dot where the tongue touches it. Rendering uses matplotlib's Agg backend and its
Pillow writer (no display). GIFs stay small: 320×240 pixels and at most 80 frames by default.

A soft tongue (a plant with axial coordinates, whose result has ``soft_length_m``) is drawn at
its current segment lengths (the joints move with them, and so do the muscles' attachment points
on a stretched segment), each capsule thinned to ``r/√stretch`` at constant volume
(:func:`segment_stretch`), so the stretch and the thinning are visible.

``frogtongue animate`` is the command-line front end (default strike; a trial's points; a fitted
strike from a ``fit.json``).
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from ._bones import Bones, capsule_outline
from .errors import InputError
from .result import SimulationResult

__all__ = ["animate", "muscle_paths", "bone_scene", "segment_stretch", "frame_indices", "fit_from_json",
           "strike_for_trial"]

#: Matplotlib colours of the bones (as frogtongue.render's BONE, BONE_EDGE and CONTACT) and tongue.
BONE_FACE, BONE_LINE, CONTACT_COLOUR, TONGUE_COLOUR = "#e8dcc0", "#968064", "#00aaaa", "#d66078"


def frame_indices(n_samples: int, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` sample indices spread evenly over ``n_samples`` (first and last kept)."""
    if n_samples < 1:
        raise InputError("result: has no samples")
    if max_frames < 1:
        raise InputError(f"max_frames: must be >= 1, got {max_frames}")
    k = min(int(max_frames), int(n_samples))
    return np.unique(np.round(np.linspace(0, n_samples - 1, k)).astype(int))


def segment_stretch(result: SimulationResult, plant) -> Optional[np.ndarray]:
    """Per sample and segment (N, n), the stretch ℓ/L of a soft segment (current length over its
    reference ``length_m``; 1 for a rigid segment), or None for a rigid plant. The radius factor
    of the constant-volume segment is ``1/√stretch``."""
    if plant is None or not getattr(plant, "n_soft", 0) or "soft_length_m" not in result:
        return None
    names = list(plant.segment_names)
    ref = np.array([s["length_m"] for s in plant.to_dict()["segment"]], dtype=float)
    out = np.ones((result.n_samples, len(names)))
    for j, name in enumerate(plant.soft_segment_names):
        k = names.index(name)
        out[:, k] = np.asarray(result.soft_length_m)[:, j] / ref[k]
    return out


def _point_xy(result: SimulationResult, seg_index: dict, body: str, point: Sequence[float],
              stretch: Optional[np.ndarray] = None) -> np.ndarray:
    """World (N, 2) positions of a body-fixed point over every sample (a point of a soft segment
    sits at ``stretch·x`` along it)."""
    p = np.asarray(point, dtype=float)
    if body == "ground":
        return np.broadcast_to(p, (result.n_samples, 2)).copy()
    i = seg_index[body]
    th = result.theta_rad[:, i]
    c, s = np.cos(th), np.sin(th)
    base = result.joint_xy_m[:, i, :]
    x = p[0] if stretch is None else p[0] * stretch[:, i]
    return np.stack([base[:, 0] + c * x - s * p[1], base[:, 1] + s * x + c * p[1]], axis=1)


def muscle_paths(result: SimulationResult, plant) -> dict:
    """``{muscle: [head polyline (N, k, 2), ...]}``: origin, the included via points, insertion.

    Conditional (wrap) via points follow docs/model.md §2.4: a ``left`` point is included iff it
    lies counter-clockwise of the chord from the last included point to the next listed point.
    """
    seg_index = {name: i for i, name in enumerate(plant.segment_names)}
    d = plant.to_dict()
    hyoid_muscle = d.get("hyoid", {}).get("muscle")
    st = segment_stretch(result, plant)
    out = {}
    for m in d.get("muscle", []):
        origin = _point_xy(result, seg_index, m["origin"]["body"], m["origin"]["point_m"], st)
        if m["name"] == hyoid_muscle:  # the hyoid carries this origin (docs/model.md §7)
            origin = origin + result.hyoid_offset_m
        vias = [(v.get("wrap"), _point_xy(result, seg_index, v["body"], v["point_m"], st)) for v in m.get("via", [])]
        heads = []
        for ins in m["insertion"]:
            end = _point_xy(result, seg_index, ins["body"], ins["point_m"], st)
            n = result.n_samples
            pts = [origin]
            prev = origin.copy()
            for j, (wrap, v) in enumerate(vias):
                nxt = vias[j + 1][1] if j + 1 < len(vias) else end
                if wrap in ("left", "right"):
                    a, b = nxt - prev, v - prev
                    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
                    inc = cross > 0 if wrap == "left" else cross < 0
                else:
                    inc = np.ones(n, dtype=bool)
                # an excluded point is drawn on top of the previous one (a zero-length span)
                pts.append(np.where(inc[:, None], v, prev))
                prev = np.where(inc[:, None], v, prev)
            pts.append(end)
            heads.append(np.stack(pts, axis=1))
        out[m["name"]] = heads
    return out


def bone_scene(result: SimulationResult, bones: Bones, i: int, stretch: Optional[np.ndarray] = None) -> dict:
    """The bones of sample ``i`` (:meth:`frogtongue._bones.Bones.scene`): outlines in the head frame,
    and a bone touched where its ``contact_force_n`` is > 0 (where the result has no contact
    forces, where a capsule comes closer than its radius). ``stretch`` (:func:`segment_stretch`)
    thins a soft tongue's capsules."""
    force = result.get("contact_force_n")
    on = None if force is None or np.shape(force)[1:] != (len(bones),) else np.asarray(force)[i] > 0.0
    thin = None if stretch is None else 1.0 / np.sqrt(stretch[i])
    return bones.scene(result.joint_xy_m[i], in_contact=on, thinning=thin)


def animate(result: SimulationResult, path, *, trial=None, plant=None, fps: float = 20.0, max_frames: int = 80,
            size_px: Sequence[int] = (320, 240), dpi: int = 80, muscles: bool = True,
            title: Optional[str] = None) -> dict:
    """Write ``result`` as an animated GIF to ``path``; returns ``{"path", "frames", "size_px"}``.

    ``trial``: overlay its observed jaw-tip and tongue-tip points (the video field nearest each
    frame's time, within half a field) and faint observed paths. ``plant``: draw the muscle lines
    (``muscles=True``), their width and colour following activation, and the plant's bones if it
    has a mouth; then the returned dict also has ``"bones"`` (their names) and
    ``"contact_frames"`` (how many frames show a bone touched). ``max_frames`` samples are spread
    evenly over the result.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    if fps <= 0:
        raise InputError(f"fps: must be positive, got {fps}")
    w_px, h_px = (int(v) for v in size_px)
    if w_px < 32 or h_px < 32:
        raise InputError(f"size_px: at least 32×32, got {w_px}×{h_px}")
    idx = frame_indices(result.n_samples, max_frames)
    t = result.time_s
    joints = np.asarray(result.joint_xy_m) * 1e3  # (N, n+1, 2) mm
    jaw_len_mm = float(np.hypot(*joints[0, 1]))
    mpaths = muscle_paths(result, plant) if (muscles and plant is not None) else {}
    bones = Bones.of(plant) if plant is not None else Bones()
    stretch = segment_stretch(result, plant)
    scenes = [bone_scene(result, bones, int(i), stretch) for i in idx] if len(bones) else []
    act = {name: result.muscle(name, "activation") for name in mpaths}

    obs = None
    if trial is not None:
        ot = np.asarray(trial.time_s, dtype=float)
        obs = {"t": ot, "jaw": np.asarray(trial.jaw_tip_xy_m) * 1e3, "tip": np.asarray(trial.tongue_tip_xy_m) * 1e3,
               "half": 0.5 / float(trial.frame_rate_hz)}

    pts = [joints[idx].reshape(-1, 2), np.array([[0.0, 0.0], [jaw_len_mm, 0.0]])]
    pts += [np.asarray(p) * 1e3 for sc in scenes for p in sc["bone_outlines_m"]]
    if obs is not None:
        for k in ("jaw", "tip"):
            v = obs[k][np.isfinite(obs[k]).all(axis=1)]
            if v.size:
                pts.append(v)
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = hi - lo
    pad = 0.08 * max(span.max(), 1.0)
    lo, hi = lo - pad, hi + pad
    # match the figure's aspect so that the equal-aspect plot fills it
    aspect = h_px / w_px
    cx, cy = (lo + hi) / 2
    wx, wy = hi - lo
    if wy / wx < aspect:
        wy = wx * aspect
    else:
        wx = wy / aspect

    fig = plt.figure(figsize=(w_px / dpi, h_px / dpi), dpi=dpi)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(cx - wx / 2, cx + wx / 2)
    ax.set_ylim(cy - wy / 2, cy + wy / 2)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if not scenes:
        ax.plot([0.0, jaw_len_mm], [0.0, 0.0], color="0.35", lw=4, solid_capstyle="round", zorder=2)
    ax.plot([0.0], [0.0], "o", color="k", ms=3, zorder=5)
    bone_patches, tongue_body, contact_dots = _mouth_artists(ax, bones, scenes, result)
    if obs is not None:
        for k, c in (("jaw", "C3"), ("tip", "C2")):
            ax.plot(obs[k][:, 0], obs[k][:, 1], ":", color=c, lw=0.8, alpha=0.6, zorder=1)
    (jaw_line,) = ax.plot([], [], color="C0", lw=3.5, solid_capstyle="round", zorder=3)
    (tongue_line,) = ax.plot([], [], "o-", color="C1", lw=1.0 if scenes else 2.5, ms=2.5, zorder=4)
    mlines = {}
    colors = {"gg": "C4", "hg": "C5"}
    for i, (name, heads) in enumerate(mpaths.items()):
        mlines[name] = [ax.plot([], [], "-", color=colors.get(name, f"C{6 + i}"), lw=1.0, zorder=3.5)[0] for _ in heads]
    obs_jaw = obs_tip = None
    if obs is not None:
        (obs_jaw,) = ax.plot([], [], "o", mfc="none", mec="C3", ms=6, mew=1.5, zorder=6)
        (obs_tip,) = ax.plot([], [], "s", mfc="none", mec="C2", ms=6, mew=1.5, zorder=6)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", ha="left", fontsize=7, family="monospace")
    if title:
        ax.text(0.98, 0.97, title, transform=ax.transAxes, va="top", ha="right", fontsize=6, color="0.3")

    def draw(k: int):
        i = int(idx[k])
        jp = joints[i]
        if scenes:
            sc = scenes[k]
            for (patch, edge), poly, hits in zip(bone_patches, sc["bone_outlines_m"], sc["bone_contacts_m"]):
                xy = np.asarray(poly) * 1e3
                patch.set_xy(xy)
                edge.set_data(np.append(xy[:, 0], xy[0, 0]), np.append(xy[:, 1], xy[0, 1]))
                edge.set_color(CONTACT_COLOUR if hits else BONE_LINE)
                edge.set_linewidth(1.6 if hits else 0.8)
            radii = sc["capsule_radius_m"]  # thinned for a soft tongue
            for k, ((patch, r), a, b) in enumerate(zip(tongue_body, jp[1:-1], jp[2:])):
                if stretch is not None and k < len(radii) and radii[k]:
                    r = 1e3 * float(radii[k])
                patch.set_xy(capsule_outline(a, b, r))
            dots = np.array([p for hits in sc["bone_contacts_m"] for p in hits]).reshape(-1, 2) * 1e3
            contact_dots.set_data(dots[:, 0], dots[:, 1])
        else:
            jaw_line.set_data(jp[:2, 0], jp[:2, 1])
        tongue_line.set_data(jp[1:, 0], jp[1:, 1])
        for name, lines in mlines.items():
            a = float(np.clip(act[name][i], 0.0, 1.0))
            for line, head in zip(lines, mpaths[name]):
                xy = head[i] * 1e3
                line.set_data(xy[:, 0], xy[:, 1])
                line.set_linewidth(0.6 + 2.4 * a)
                line.set_alpha(0.35 + 0.65 * a)
        if obs is not None:
            j = int(np.argmin(np.abs(obs["t"] - t[i])))
            near = abs(obs["t"][j] - t[i]) <= obs["half"] + 1e-12
            for line, key in ((obs_jaw, "jaw"), (obs_tip, "tip")):
                p = obs[key][j]
                if near and np.all(np.isfinite(p)):
                    line.set_data([p[0]], [p[1]])
                else:
                    line.set_data([], [])
        label.set_text(f"t {t[i] * 1e3:6.1f} ms\ngape {float(result.gape_deg[i]):5.1f}°")
        return []

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False, repeat=False)
    path = os.fspath(path)
    parent = os.path.dirname(os.path.abspath(path))
    os.makedirs(parent, exist_ok=True)
    try:
        anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    finally:
        plt.close(fig)
    info: dict = {"path": path, "frames": int(len(idx)), "size_px": (w_px, h_px)}
    if scenes:
        info["bones"] = list(bones.names)
        info["contact_frames"] = sum(1 for sc in scenes if any(sc["bone_contacts_m"]))
    return info


def _mouth_artists(ax, bones: Bones, scenes: list, result: SimulationResult) -> tuple:
    """The bones (a filled patch under the tongue and its outline over it, so a tongue crossing
    bone would show the line through it), the tongue's capsules (one patch per segment, of its
    radius) and the contact dots of :func:`animate` (nothing without bones)."""
    from matplotlib.patches import Polygon

    if not scenes:
        return [], [], None
    patches = []
    for poly, body in zip(scenes[0]["bone_outlines_m"], bones.bodies):
        patch = Polygon(np.asarray(poly) * 1e3, closed=True, facecolor=BONE_FACE, edgecolor="none",
                        zorder=2 if body < 0 else 2.5)
        ax.add_patch(patch)
        (edge,) = ax.plot([], [], color=BONE_LINE, lw=0.8, zorder=3.3)
        patches.append((patch, edge))
    eye = bones.eye_xy_m()
    if eye is not None:
        ax.plot([eye[0] * 1e3], [eye[1] * 1e3], "o", color="0.15", ms=4, zorder=2.6)
    tongue = []
    for k in range(1, result.joint_xy_m.shape[1] - 1):
        r = bones.radii[k] if k < len(bones.radii) else None
        patch = Polygon(np.zeros((3, 2)), closed=True, facecolor=TONGUE_COLOUR, edgecolor="none", zorder=3)
        ax.add_patch(patch)
        tongue.append((patch, 1e3 * r if r else 0.4))  # mm: the segment's capsule radius
    (dots,) = ax.plot([], [], "o", color=CONTACT_COLOUR, ms=3.5, zorder=6)
    return patches, tongue, dots


# --------------------------------------------------------------------------------------------
# Helpers for the command line
# --------------------------------------------------------------------------------------------

def fit_from_json(path) -> Any:
    """A :class:`frogtongue.fit.FitResult` back from the ``fit.json`` that ``frogtongue fit`` wrote."""
    from .fit import FitResult

    try:
        with open(path, "r", encoding="utf-8") as fh:
            d = json.load(fh)
        p = d["params"]
        muscles = [k[len("scale_"):] for k in p if k.startswith("scale_")]
        x = [float(p["opening_torque_n_m"]), float(p["opening_onset_s"]), float(p["closing_torque_n_m"]),
             float(p["closing_onset_s"])] + [float(p[f"scale_{m}"]) for m in muscles]
        return FitResult(trial_id=str(d["trial"]), x=x, muscles=muscles, score=float(d["score"]), r2=dict(d["r2"]),
                         rmse=dict(d["rmse"]), history=list(d.get("history", [])),
                         evaluations=int(d.get("evaluations", 0)), elapsed_s=float(d.get("elapsed_s", 0.0)),
                         settings=dict(d.get("settings", {})), restarts=list(d.get("restarts", [])),
                         best_restart=int(d.get("best_restart", 0)))
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: not a fit.json written by `frogtongue fit` ({exc!r})") from None


def strike_for_trial(trial, plant, *, fit=None, output_rate_hz: float = 1000.0) -> SimulationResult:
    """The fitted strike of ``trial`` (``fit`` given) or the plant's default strike over the
    trial's time span (from the earlier of the trial's first field and the preset's start)."""
    if fit is not None:
        from .fit import simulate_fit

        return simulate_fit(fit, trial, plant, output_rate_hz=output_rate_hz)
    start = float(plant.to_dict().get("strike", {}).get("start_time_s", 0.0))
    t = np.asarray(trial.time_s, dtype=float)
    start = min(start, float(t[0]))
    return plant.simulate(max(float(t[-1]) - start, 1e-3), start_time_s=start, output_rate_hz=output_rate_hz)


def describe(info: Mapping[str, Any]) -> str:
    size = info["size_px"]
    kb = os.path.getsize(info["path"]) / 1024.0
    return f"wrote {info['path']} ({info['frames']} frames, {size[0]}×{size[1]}, {kb:.0f} KiB)"
