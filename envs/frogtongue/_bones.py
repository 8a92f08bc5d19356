"""The mouth's bones for pictures: outlines in the head frame and where the tongue touches them.

A plant's ``[[bone]]`` tables (``plant.to_dict()["bone"]``) give closed outlines fixed in a body:
``"ground"`` (the skull and palate, already in the head frame) or a segment (the mandible, in that
segment's frame: x along it from its proximal joint, y perpendicular). :class:`Bones` puts them in
the head frame from the joint positions alone (a segment's absolute angle is the direction from
its proximal to its distal joint), so it works on a :class:`~frogtongue.SimulationResult`'s
``joint_xy_m`` and on an env's native ``geometry`` alike.

:meth:`Bones.contacts` finds, per bone, the tongue capsules that touch it — a capsule (the axis of
a segment inflated by its radius) whose axis comes closer to the outline than the radius — and
the point of the outline nearest each one. It tests the same pairs as the core's contact model
(docs/model.md §7: capsules of segments hinged distally of the bone's body, except the one hinged
to it), so a capsule shown touching is one whose Hunt–Crossley depth is positive. This is for
drawing only: the forces themselves come from the core (``SimulationResult.contact_force_n``).
Plants without bones (``mallett-2001``) give an empty :class:`Bones`, and every picture of them
stays as it was. A soft segment thins as it stretches (radius ``r/√stretch`` at constant volume,
as in the core's contact model): :meth:`Bones.contacts` and :meth:`Bones.scene` take the
per-segment factor as ``thinning``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

__all__ = ["Bones", "capsule_outline"]


def capsule_outline(a: Any, b: Any, radius: float, n: int = 10) -> np.ndarray:
    """A closed outline (2n+2, 2) of the capsule of axis ``a``–``b`` and ``radius``: the shape a
    tongue segment has in the contact model, for drawing it to scale in data coordinates."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = b - a
    phi = float(np.arctan2(d[1], d[0])) if np.any(d) else 0.0
    s = np.linspace(-np.pi / 2, np.pi / 2, n + 1)
    cap_b = b + radius * np.stack([np.cos(phi + s), np.sin(phi + s)], axis=1)
    cap_a = a + radius * np.stack([np.cos(phi + np.pi + s), np.sin(phi + np.pi + s)], axis=1)
    return np.vstack([cap_b, cap_a])


def _closest_on_segments(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Closest points on segments ``a[k]``–``b[k]`` to points ``p[k]`` (broadcast), and distances."""
    e = b - a
    ee = np.einsum("...i,...i->...", e, e)
    t = np.einsum("...i,...i->...", p - a, e) / np.where(ee > 0.0, ee, 1.0)
    c = a + e * np.clip(t, 0.0, 1.0)[..., None]
    r = p - c
    return c, np.hypot(r[..., 0], r[..., 1])


def _inside(poly: np.ndarray, p: np.ndarray) -> bool:
    """Whether point ``p`` lies inside the closed polygon (even-odd rule)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    crosses = (a[:, 1] > p[1]) != (b[:, 1] > p[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[:, 0] + (p[1] - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (p[0] < x_at)) % 2)


def capsule_contact(poly: np.ndarray, p: np.ndarray, q: np.ndarray, radius: float) -> Tuple[float, np.ndarray]:
    """Depth (m; > 0 = touching) of the capsule of axis ``p``–``q`` into polygon ``poly``, and the
    point of the outline nearest the axis (where a picture marks the contact).

    The depth is ``radius − distance(axis, outline)`` with the axis outside the bone, and
    ``radius + distance`` with an end of it inside.
    """
    a, b = poly, np.roll(poly, -1, axis=0)
    # endpoints of the axis against every edge, and every vertex against the axis
    cp, dp = _closest_on_segments(np.broadcast_to(p, a.shape), a, b)
    cq, dq = _closest_on_segments(np.broadcast_to(q, a.shape), a, b)
    _, dv = _closest_on_segments(a, np.broadcast_to(p, a.shape), np.broadcast_to(q, a.shape))
    cands = [(dp, cp), (dq, cq), (dv, a)]
    # the axis crossing an edge: distance 0 at the crossing
    d, e = q - p, b - a
    den = d[0] * e[:, 1] - d[1] * e[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = ((a[:, 0] - p[0]) * e[:, 1] - (a[:, 1] - p[1]) * e[:, 0]) / den
        u = ((a[:, 0] - p[0]) * d[1] - (a[:, 1] - p[1]) * d[0]) / den
    hit = (den != 0.0) & (s >= 0.0) & (s <= 1.0) & (u >= 0.0) & (u <= 1.0)
    cands.append((np.where(hit, 0.0, np.inf), a + e * np.where(hit, u, 0.0)[:, None]))
    dist = np.concatenate([c[0] for c in cands])
    pts = np.concatenate([c[1] for c in cands])
    k = int(np.argmin(dist))
    inside = dist[k] > 0.0 and (_inside(poly, p) or _inside(poly, q))
    return float(radius + dist[k] if inside else radius - dist[k]), pts[k].copy()


@dataclass(frozen=True)
class Bones:
    """The bone outlines of one plant and the tongue capsules tested against each."""

    names: Tuple[str, ...] = ()
    #: Per bone, the index of its body's segment (-1 = ground, the head frame).
    bodies: Tuple[int, ...] = ()
    #: Per bone, its outline (k, 2) in its body's frame (m).
    outlines: Tuple[np.ndarray, ...] = ()
    #: Per segment, its capsule radius (m) or None (no capsule: the jaw).
    radii: Tuple[Optional[float], ...] = ()
    #: Per bone, the segments whose capsules can touch it.
    pairs: Tuple[Tuple[int, ...], ...] = ()

    @classmethod
    def of(cls, plant: Any) -> "Bones":
        """The bones of a :class:`~frogtongue.Plant` (or of its ``to_dict()``)."""
        d = plant if isinstance(plant, dict) else plant.to_dict()
        segs = d.get("segment", [])
        seg = {s["name"]: k for k, s in enumerate(segs)}
        radii = tuple(_radius(s) for s in segs)
        names, bodies, outlines, pairs = [], [], [], []
        for b in d.get("bone", []) or []:
            body = -1 if b["body"] == "ground" else seg[b["body"]]
            names.append(str(b["name"]))
            bodies.append(body)
            outlines.append(np.asarray(b["outline_m"], dtype=float).reshape(-1, 2))
            # as the core: capsules hinged distally of the bone's body, not the one hinged to it
            pairs.append(tuple(i for i, r in enumerate(radii) if r is not None and i > body + 1))
        return cls(tuple(names), tuple(bodies), tuple(outlines), radii, tuple(pairs))

    def __len__(self) -> int:
        return len(self.names)

    def world(self, joint_xy: Any) -> List[np.ndarray]:
        """Every outline (k, 2) in the head frame for one posture ``joint_xy`` (n+1, 2)."""
        j = np.asarray(joint_xy, dtype=float)
        out = []
        for body, pts in zip(self.bodies, self.outlines):
            if body < 0:
                out.append(pts.copy())
                continue
            dx, dy = j[body + 1] - j[body]
            L = float(np.hypot(dx, dy))
            c, s = (1.0, 0.0) if L == 0.0 else (dx / L, dy / L)
            out.append(j[body] + pts @ np.array([[c, s], [-s, c]]))
        return out

    def radii_at(self, thinning: Optional[Sequence[float]] = None) -> Tuple[Optional[float], ...]:
        """Per segment, its capsule radius (m) with the segment's ``thinning`` factor applied
        (None: the radii as given)."""
        if thinning is None:
            return self.radii
        return tuple(None if r is None else float(r) * float(f) for r, f in zip(self.radii, thinning))

    def contacts(self, joint_xy: Any, world: Optional[Sequence[np.ndarray]] = None,
                 thinning: Optional[Sequence[float]] = None) -> List[List[Tuple[float, np.ndarray]]]:
        """Per bone, ``(depth_m, point)`` of every capsule touching it (depth > 0), point = the
        nearest point of the outline; ``world`` = :meth:`world` of the same posture if at hand;
        ``thinning``: per segment, the radius factor of a soft segment (:meth:`radii_at`)."""
        j = np.asarray(joint_xy, dtype=float)
        polys = self.world(j) if world is None else world
        radii = self.radii_at(thinning)
        out: List[List[Tuple[float, np.ndarray]]] = []
        for poly, pair in zip(polys, self.pairs):
            hits = []
            for i in pair:
                depth, pt = capsule_contact(poly, j[i], j[i + 1], float(radii[i]))  # type: ignore[arg-type]
                if depth > 0.0:
                    hits.append((depth, pt))
            out.append(hits)
        return out

    def scene(self, joint_xy: Any, in_contact: Optional[Sequence[bool]] = None,
              thinning: Optional[Sequence[float]] = None) -> dict:
        """The ``draw_frame`` scene keys of the bones at one posture (empty without bones).

        ``in_contact`` (per bone; e.g. ``contact_force_n > 0`` of a result) decides which bones
        are drawn touched; without it the geometric test of :meth:`contacts` does. Either way the
        markers sit at the outline points nearest the touching capsules. ``thinning`` (per
        segment, a soft segment's radius factor) thins the capsules, ``capsule_radius_m`` included.
        """
        if not self.names:
            return {}
        j = np.asarray(joint_xy, dtype=float)
        polys = self.world(j)
        hits = self.contacts(j, polys, thinning)
        if in_contact is not None:
            # a force without a geometric hit (a depth below rounding) still marks its bone, at
            # the outline point nearest its deepest capsule
            hits = [(h or self._deepest(poly, j, pair, thinning)) if on else []
                    for h, on, poly, pair in zip(hits, in_contact, polys, self.pairs)]
        return {
            "bone_outlines_m": [p.tolist() for p in polys],
            "bone_contacts_m": [[tuple(pt.tolist()) for _, pt in h] for h in hits],
            "capsule_radius_m": [r for r in self.radii_at(thinning)[1:]],
            "eye_xy_m": self.eye_xy_m(),
        }

    def eye_xy_m(self) -> Optional[tuple]:
        """Where a picture puts the eye: the area centroid of the largest head-fixed bone."""
        best, where = 0.0, None
        for body, pts in zip(self.bodies, self.outlines):
            if body >= 0 or len(pts) < 3:
                continue
            x, y = pts[:, 0], pts[:, 1]
            xn, yn = np.roll(x, -1), np.roll(y, -1)
            cr = x * yn - xn * y
            area = 0.5 * cr.sum()
            if abs(area) > best:
                best = abs(area)
                where = (float(((x + xn) * cr).sum() / (6 * area)), float(((y + yn) * cr).sum() / (6 * area)))
        return where

    def _deepest(self, poly: np.ndarray, j: np.ndarray, pair: Sequence[int],
                 thinning: Optional[Sequence[float]] = None) -> List[Tuple[float, np.ndarray]]:
        """``[(depth, point)]`` of the capsule of ``pair`` deepest into ``poly`` (none: [])."""
        radii = self.radii_at(thinning)
        found = [capsule_contact(poly, j[i], j[i + 1], float(radii[i])) for i in pair]  # type: ignore[arg-type]
        return [max(found, key=lambda f: f[0])] if found else []


def _radius(seg: dict) -> Optional[float]:
    r = seg.get("capsule_radius_m")
    if r is None:
        r = (seg.get("shape") or {}).get("radius_m")
    return None if r is None else float(r)

