"""A side view of the jaw–tongue plant drawn on the CPU with numpy (no OpenGL, no extra packages).

:func:`draw_frame` rasterizes one scene into a ``uint8`` RGB array ``(height, width, 3)``: the head
outline (the fixed upper jaw and cranium), the lower jaw and the tongue segments, both muscles
coloured by activation (blue = silent, red = fully active), the prey, the reference tongue-tip
path (grey dots) with the current target (orange ring), the recent tongue-tip trail, and two
activation bars (GG left, HG right) in the lower-left corner. Shapes are anti-aliased by coverage.

A plant with a mouth (``[[bone]]`` outlines) is drawn as bone instead of the stylized head: the
skull and palate and the lower jaw as their outlines (ivory, :data:`BONE`), the tongue segments
as the capsules of their own radius that the contact model uses, and a bone that a capsule
touches outlined in :data:`CONTACT` (teal) with a dot at each touching point. Without bone keys
in the scene (``mallett-2001``) the frame is the same as before the mouth existed, byte for byte.

The view is fixed in the head frame (origin at the jaw joint, +x anterior to the right, +y
dorsal up) and scaled to the chain's reach, so frames of one episode line up for video. A soft
tongue is drawn at its current segment lengths, each segment thinned at constant volume.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

__all__ = ["draw_frame", "activation_colour", "BONE", "CONTACT"]

BACKGROUND = (246, 244, 238)
HEAD = (196, 178, 150)
HEAD_EDGE = (120, 100, 80)
JAW = (170, 140, 110)
TONGUE = (214, 96, 120)
PREY = (40, 90, 40)
TARGET = (240, 150, 30)
TARGET_TRAIL = (150, 150, 150)
TIP_TRAIL = (236, 170, 185)
EYE = (40, 40, 40)
#: Bone (skull, palate, lower jaw) of a plant with a mouth, its outline, and a touched bone's.
BONE = (232, 220, 192)
BONE_EDGE = (150, 128, 100)
CONTACT = (0, 170, 170)

#: The head outline in units of the jaw length, head frame (x anterior, y dorsal).
_HEAD_OUTLINE = np.array([
    (-0.45, -0.05), (-0.45, 0.35), (-0.30, 0.62), (0.05, 0.72), (0.40, 0.66), (0.70, 0.45),
    (0.92, 0.20), (1.02, 0.06), (1.02, 0.0), (0.0, 0.0), (-0.10, -0.05),
])


def activation_colour(a: float) -> tuple:
    """Blue (a = 0) through purple to red (a = 1)."""
    a = float(min(max(a, 0.0), 1.0))
    return (int(40 + 215 * a), int(70 * (1 - a) + 30 * a), int(230 * (1 - a) + 30 * a))


_BACKDROPS: dict = {}


def _backdrop(width: int, height: int, reach_m: float, jaw_len: float) -> np.ndarray:
    """The static part of a frame (background, head outline, eye), cached per geometry."""
    key = (width, height, reach_m, jaw_len)
    img = _BACKDROPS.get(key)
    if img is None:
        cv = _Canvas(width, height, reach_m)
        unit = cv.scale * reach_m / 35.0
        cv.polygon(_HEAD_OUTLINE * jaw_len, HEAD)
        outline = [tuple(p) for p in _HEAD_OUTLINE * jaw_len]
        cv.polyline(outline + [outline[0]], 0.35 * unit, HEAD_EDGE)
        cv.circle((0.32 * jaw_len, 0.45 * jaw_len), 1.6 * unit, EYE)
        img = cv.img
        if len(_BACKDROPS) > 16:
            _BACKDROPS.clear()
        _BACKDROPS[key] = img
    return img


class _Canvas:
    def __init__(self, width: int, height: int, reach_m: float, backdrop: "np.ndarray | None" = None) -> None:
        self.w, self.h = int(width), int(height)
        if backdrop is not None:
            self.img = backdrop.copy()
        else:
            self.img = np.empty((self.h, self.w, 3), dtype=np.float32)
            self.img[:] = BACKGROUND
        span_x = 1.75 * reach_m
        self.scale = self.w / span_x  # pixels per metre
        self.x0 = -0.45 * reach_m  # world x at the left edge
        self.y_mid = -0.1 * reach_m  # world y at the vertical centre

    def px(self, p) -> tuple:
        x, y = float(p[0]), float(p[1])
        return ((x - self.x0) * self.scale, self.h / 2 - (y - self.y_mid) * self.scale)

    def _blend(self, ys: slice, xs: slice, cov: np.ndarray, colour) -> None:
        cov = cov[..., None]
        region = self.img[ys, xs]
        region *= 1.0 - cov
        region += cov * np.asarray(colour, dtype=np.float32)

    def capsule(self, a, b, radius_px: float, colour) -> None:
        (ax, ay), (bx, by) = self.px(a), self.px(b)
        r = max(radius_px, 0.5)
        x_lo, x_hi = int(max(min(ax, bx) - r - 1, 0)), int(min(max(ax, bx) + r + 2, self.w))
        y_lo, y_hi = int(max(min(ay, by) - r - 1, 0)), int(min(max(ay, by) + r + 2, self.h))
        if x_lo >= x_hi or y_lo >= y_hi:
            return
        gx, gy = np.meshgrid(np.arange(x_lo, x_hi) + 0.5, np.arange(y_lo, y_hi) + 0.5)
        dx, dy = bx - ax, by - ay
        L2 = dx * dx + dy * dy
        t = np.zeros_like(gx) if L2 == 0 else np.clip(((gx - ax) * dx + (gy - ay) * dy) / L2, 0.0, 1.0)
        d = np.hypot(gx - (ax + t * dx), gy - (ay + t * dy))
        cov = np.clip(r + 0.5 - d, 0.0, 1.0)
        self._blend(slice(y_lo, y_hi), slice(x_lo, x_hi), cov, colour)

    def polyline(self, pts: Sequence, radius_px: float, colour) -> None:
        for a, b in zip(pts[:-1], pts[1:]):
            self.capsule(a, b, radius_px, colour)

    def circle(self, c, radius_px: float, colour) -> None:
        self.capsule(c, c, radius_px, colour)

    def ring(self, c, radius_px: float, width_px: float, colour) -> None:
        cx, cy = self.px(c)
        r = radius_px + width_px
        x_lo, x_hi = int(max(cx - r - 1, 0)), int(min(cx + r + 2, self.w))
        y_lo, y_hi = int(max(cy - r - 1, 0)), int(min(cy + r + 2, self.h))
        if x_lo >= x_hi or y_lo >= y_hi:
            return
        gx, gy = np.meshgrid(np.arange(x_lo, x_hi) + 0.5, np.arange(y_lo, y_hi) + 0.5)
        d = np.abs(np.hypot(gx - cx, gy - cy) - radius_px)
        cov = np.clip(width_px / 2 + 0.5 - d, 0.0, 1.0)
        self._blend(slice(y_lo, y_hi), slice(x_lo, x_hi), cov, colour)

    def polygon(self, pts: np.ndarray, colour) -> None:
        p = np.array([self.px(q) for q in pts])
        x_lo, x_hi = int(max(p[:, 0].min() - 1, 0)), int(min(p[:, 0].max() + 2, self.w))
        y_lo, y_hi = int(max(p[:, 1].min() - 1, 0)), int(min(p[:, 1].max() + 2, self.h))
        if x_lo >= x_hi or y_lo >= y_hi:
            return
        gx, gy = np.meshgrid(np.arange(x_lo, x_hi) + 0.5, np.arange(y_lo, y_hi) + 0.5)
        inside = np.zeros(gx.shape, dtype=bool)
        for (x1, y1), (x2, y2) in zip(p, np.roll(p, -1, axis=0)):
            crosses = (y1 > gy) != (y2 > gy)
            with np.errstate(divide="ignore", invalid="ignore"):
                x_at = x1 + (gy - y1) * (x2 - x1) / (y2 - y1)
            inside ^= crosses & (gx < x_at)
        self._blend(slice(y_lo, y_hi), slice(x_lo, x_hi), inside.astype(np.float32), colour)

    def rect(self, x_lo: int, y_lo: int, x_hi: int, y_hi: int, colour) -> None:
        x_lo, x_hi = max(x_lo, 0), min(x_hi, self.w)
        y_lo, y_hi = max(y_lo, 0), min(y_hi, self.h)
        if x_lo < x_hi and y_lo < y_hi:
            self.img[y_lo:y_hi, x_lo:x_hi] = colour

    def frame(self) -> np.ndarray:
        return np.clip(self.img + 0.5, 0, 255).astype(np.uint8)


def _draw_mouth(cv: _Canvas, scene: Mapping, joints: np.ndarray, bones: list, unit: float) -> None:
    """Bones, the eye, the jaw joint and the tongue capsules, then the bones' outlines (over the
    tongue, so that a tongue crossing bone would show the line through it) and the contacts."""
    contacts = list(scene.get("bone_contacts_m") or ())
    contacts += [()] * (len(bones) - len(contacts))
    for poly in bones:
        cv.polygon(poly, BONE)
    eye = scene.get("eye_xy_m")
    if eye is not None:
        cv.circle(eye, 1.6 * unit, EYE)
    cv.circle(joints[0], 1.0 * unit, HEAD_EDGE)
    radii = list(scene.get("capsule_radius_m") or ())
    for k, (a, b) in enumerate(zip(joints[1:-1], joints[2:])):
        r = radii[k] if k < len(radii) else None
        cv.capsule(a, b, float(r) * cv.scale if r else 1.0 * unit, TONGUE)
    for poly, hits in zip(bones, contacts):
        ring = [tuple(p) for p in poly] + [tuple(poly[0])]
        cv.polyline(ring, (0.5 if len(hits) else 0.2) * unit, CONTACT if len(hits) else BONE_EDGE)
    for hits in contacts:
        for pt in hits:
            cv.circle(pt, 0.9 * unit, CONTACT)


def draw_frame(scene: Mapping, width: int = 480, height: int = 360) -> np.ndarray:
    """Rasterize one scene into a ``(height, width, 3)`` ``uint8`` RGB frame.

    ``scene`` keys: ``joint_xy_m`` (jaw joint, symphysis, tongue joints, tip), ``muscle_paths``
    (per muscle, per head, a polyline), ``activation`` and ``muscle_names`` (same order),
    ``reach_m`` (the view's scale); optional ``prey_xy_m`` and ``contact_radius_m``,
    ``target_trail`` (reference tongue-tip points), ``target_now``, ``target_jaw_now`` and
    ``tip_trail`` (past tongue-tip points).

    A plant with a mouth adds ``bone_outlines_m`` (per bone, its outline in the head frame),
    ``bone_contacts_m`` (per bone, the outline points where a tongue capsule touches it; empty =
    untouched), ``capsule_radius_m`` (per tongue segment) and ``eye_xy_m``: see
    :meth:`frogtongue._bones.Bones.scene`, which makes them.

    A soft plant adds ``segment_thinning`` (per segment, its radius factor 1/√stretch): the joints
    already carry the segments' current lengths, and ``capsule_radius_m`` (made by ``Bones.scene``
    with the same factors) or, without bones, the drawn tongue width is thinned by it.
    """
    joints = np.asarray(scene["joint_xy_m"], dtype=float)
    reach = float(scene["reach_m"])
    bones = [np.asarray(p, dtype=float) for p in (scene.get("bone_outlines_m") or ())]
    if bones:
        cv = _Canvas(width, height, reach)
    else:
        jaw_len = round(float(np.hypot(*(joints[1] - joints[0]))), 9)
        cv = _Canvas(width, height, reach, _backdrop(int(width), int(height), reach, jaw_len))
    unit = cv.scale * reach / 35.0  # pixels per "millimetre" of a ~35 mm chain

    for pt in scene.get("target_trail", ())[::4]:
        cv.circle(pt, 0.45 * unit, TARGET_TRAIL)
    trail = list(scene.get("tip_trail", ()))
    if len(trail) > 1:
        cv.polyline(trail[-80:], 0.35 * unit, TIP_TRAIL)

    if bones:
        _draw_mouth(cv, scene, joints, bones, unit)
    else:
        cv.capsule(joints[0], joints[1], 1.3 * unit, JAW)
        cv.circle(joints[0], 1.0 * unit, HEAD_EDGE)
        thin = scene.get("segment_thinning")
        for k, (a, b) in enumerate(zip(joints[1:-1], joints[2:]), start=1):
            cv.capsule(a, b, 1.0 * unit * (float(thin[k]) if thin is not None else 1.0), TONGUE)

    for heads, act in zip(scene["muscle_paths"], scene["activation"]):
        colour = activation_colour(act)
        for pts in heads:
            cv.polyline([tuple(p) for p in pts], 0.45 * unit, colour)

    if "prey_xy_m" in scene:
        r = float(scene.get("contact_radius_m", 0.0015))
        cv.circle(scene["prey_xy_m"], max(r * cv.scale, 1.5), PREY)
    if "target_now" in scene:
        cv.ring(scene["target_now"], 1.6 * unit, 0.6 * unit, TARGET)
    if "target_jaw_now" in scene:
        cv.ring(scene["target_jaw_now"], 1.2 * unit, 0.5 * unit, TARGET)

    # Activation bars: GG then HG, in the lower-left corner, full height = activation 1.
    bar_h, bar_w, pad = int(0.25 * cv.h), max(int(0.02 * cv.w), 3), max(int(0.02 * cv.w), 3)
    for k, act in enumerate(scene["activation"][:2]):
        x = pad + k * (bar_w + pad)
        cv.rect(x, cv.h - pad - bar_h, x + bar_w, cv.h - pad, (220, 220, 220))
        fill = int(round(min(max(float(act), 0.0), 1.0) * bar_h))
        cv.rect(x, cv.h - pad - fill, x + bar_w, cv.h - pad, activation_colour(act))
    return cv.frame()
