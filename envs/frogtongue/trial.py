"""Strike trials: the on-disk format of DESIGN §4, its validating loader and an exact writer.

A trial is a folder holding

``trial.toml``
    ``id``, ``species``, ``individual`` (strings), ``body_mass_g``, ``frame_rate_hz`` (positive
    numbers), ``emg_rate_hz`` (required exactly when there is an ``emg.csv``) and a
    ``[provenance]`` table: ``kind = "measured"`` or ``"synthetic"``; a synthetic trial also names
    its ``generator`` (string) and ``seed`` (integer), and should list the generator's parameters
    (e.g. in ``[provenance.parameters]``); ``notes`` is free text. Every other key, top level or in
    ``[provenance]``, is kept (``Trial.extra``, ``Trial.provenance``) and written back.
``kinematics.csv``
    one row per video frame, every column named ``quantity_unit``. Required: ``time_s``,
    ``gape_deg``, ``jaw_tip_x_mm``, ``jaw_tip_y_mm``, ``tongue_tip_x_mm``, ``tongue_tip_y_mm``;
    optional: ``upper_jaw_tip_x_mm``, ``upper_jaw_tip_y_mm``, ``prey_x_mm``, ``prey_y_mm`` (x and y
    together). Lengths may be in ``mm``, ``cm`` or ``m`` and the gape in ``deg`` or ``rad``, chosen
    by the suffix (``jaw_tip_x_cm``, ``gape_rad``); everything is converted to SI (m, rad) on load.
    Jaw joint at the origin, +x anterior, +y dorsal; time 0 is the start of mouth opening (negative
    times are allowed). An empty cell is a missing value (a digitizing gap), carried as NaN; the
    time is never missing.
``emg.csv`` (optional)
    ``time_s`` and one column per recorded muscle (``gg``, ``hg``, ``dm``, ``ampl``): raw volts
    ``gg_v`` ... at ``emg_rate_hz``, or instead a processed, unitless envelope ``gg_env`` ...
    (one kind per file). No cell may be empty.

Validation. Every fault raises :class:`frogtongue.TrialFormatError` (a ``ValueError``) whose
message and attributes name the file, the column (CSV header or dotted TOML key) and the 1-based
data row (row 1 is the first line after the header): a missing file or required column, an
unknown column or unit suffix, a duplicated column, a ragged row, an unparsable number (``nan`` and
``inf`` are not numbers here; a gap is an empty cell), an empty time or EMG cell, a time that does
not strictly increase (duplicates included), fewer than 2 rows, a missing or mistyped
``trial.toml`` key, a bad provenance kind, a synthetic provenance without ``generator`` or
``seed``, and a rate that disagrees with its time column. **Rate tolerance**: the median sample
interval of ``time_s`` must lie within 1 % (:data:`RATE_TOLERANCE`) of ``1 / frame_rate_hz``
(``1 / emg_rate_hz`` for ``emg.csv``).

Writing. :func:`write_trial` writes SI columns (``gape_rad``, ``*_m``) with ``repr`` floats, so
``load_trial(write_trial(t, p)) == t`` exactly, gaps and metadata included. Other units
(``length_unit="mm"``, ``angle_unit="deg"``) are for people to read; they round-trip to about one
unit in the last place.
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Union

import numpy as np

from ._checks import plain
from .errors import InputError, TrialFormatError

__all__ = [
    "Trial",
    "load_trial",
    "load_trials",
    "write_trial",
    "reference_folder",
    "REFERENCE_FOLDERS",
    "RATE_TOLERANCE",
    "EMG_MUSCLES",
    "LENGTH_UNITS",
    "ANGLE_UNITS",
]

PathLike = Union[str, os.PathLike]

TRIAL_TOML = "trial.toml"
KINEMATICS_CSV = "kinematics.csv"
EMG_CSV = "emg.csv"

#: Relative tolerance between the median sample interval and 1 / rate.
RATE_TOLERANCE = 0.01
#: Muscles an ``emg.csv`` may carry: genioglossus, hyoglossus, depressor mandibulae, adductor
#: mandibulae.
EMG_MUSCLES = ("gg", "hg", "dm", "ampl")
#: Length suffix -> factor to metres.
LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
#: Angle suffix -> factor to radians.
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
_EMG_KINDS = {"v": "raw", "env": "envelope"}
_EMG_SUFFIX = {v: k for k, v in _EMG_KINDS.items()}

# Kinematic quantities: name -> (Trial field, component or None, unit table, required).
_POINTS = {
    "jaw_tip": ("jaw_tip_xy_m", True),
    "tongue_tip": ("tongue_tip_xy_m", True),
    "upper_jaw_tip": ("upper_jaw_tip_xy_m", False),
    "prey": ("prey_xy_m", False),
}
_KIN_QUANTITIES: dict = {"time": ("time_s", None, {"s": 1.0}, True),
                         "gape": ("gape_rad", None, ANGLE_UNITS, True)}
for _name, (_field, _req) in _POINTS.items():
    for _c, _axis in (("x", 0), ("y", 1)):
        _KIN_QUANTITIES[f"{_name}_{_c}"] = (_field, _axis, LENGTH_UNITS, _req)

_META_KEYS = ("id", "species", "individual", "body_mass_g", "frame_rate_hz", "emg_rate_hz", "provenance")
_PROVENANCE_KINDS = ("measured", "synthetic")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


# --------------------------------------------------------------------------------------------
# The Trial
# --------------------------------------------------------------------------------------------

@dataclass(eq=False, repr=False, kw_only=True)
class Trial:
    """One strike: kinematics (SI), optional EMG, and its metadata.

    Arrays are float64 numpy arrays, first axis = sample; NaN marks a digitizing gap.

    =======================  ========  ===================================================
    field                    shape     meaning (unit)
    =======================  ========  ===================================================
    ``time_s``               (N,)      frame times (s), strictly increasing, never NaN
    ``gape_rad``             (N,)      gape angle (rad); ``gape_deg`` is a view in degrees
    ``jaw_tip_xy_m``         (N, 2)    lower-jaw tip, jaw joint at the origin (m)
    ``tongue_tip_xy_m``      (N, 2)    tongue tip (m)
    ``upper_jaw_tip_xy_m``   (N, 2)    upper-jaw tip (m), or None
    ``prey_xy_m``            (N, 2)    prey (m), or None
    ``emg``                  {name: (M,)}  EMG per muscle (``"gg"``, ``"hg"``, ...), raw volts
                                       or a unitless envelope (``emg_kind``); ``{}`` if none
    ``emg_time_s``           (M,)      EMG sample times (s), or None without EMG
    =======================  ========  ===================================================

    Metadata: ``id``, ``species``, ``individual``, ``body_mass_g``, ``frame_rate_hz``,
    ``emg_rate_hz`` (None without EMG), ``emg_kind`` (``"raw"`` or ``"envelope"``; defaults to raw
    when EMG is given), ``provenance`` (the ``[provenance]`` table as a dict), ``extra`` (every
    other top-level ``trial.toml`` key) and ``path`` (the folder it was loaded from, or None).

    Construction validates like the loader (errors name the file the field is written to and the
    field). Equality compares everything except ``path``; NaN gaps compare equal.
    """

    id: str
    species: str
    individual: str
    body_mass_g: float
    frame_rate_hz: float
    time_s: np.ndarray
    gape_rad: np.ndarray
    jaw_tip_xy_m: np.ndarray
    tongue_tip_xy_m: np.ndarray
    provenance: dict
    upper_jaw_tip_xy_m: Optional[np.ndarray] = None
    prey_xy_m: Optional[np.ndarray] = None
    emg: dict = field(default_factory=dict)
    emg_time_s: Optional[np.ndarray] = None
    emg_rate_hz: Optional[float] = None
    emg_kind: Optional[str] = None
    extra: dict = field(default_factory=dict)
    path: Optional[Path] = None

    def __post_init__(self) -> None:
        meta = {"id": self.id, "species": self.species, "individual": self.individual,
                "body_mass_g": self.body_mass_g, "frame_rate_hz": self.frame_rate_hz,
                "provenance": self.provenance}
        if self.emg_rate_hz is not None:
            meta["emg_rate_hz"] = self.emg_rate_hz
        overlap = set(self.extra) & set(_META_KEYS)
        if overlap:
            raise TrialFormatError(f"extra may not hold a standard key ({sorted(overlap)[0]})",
                                   TRIAL_TOML, sorted(overlap)[0])
        m = _check_meta(meta, TRIAL_TOML, has_emg=bool(self.emg))
        self.body_mass_g = m["body_mass_g"]
        self.frame_rate_hz = m["frame_rate_hz"]
        self.emg_rate_hz = m.get("emg_rate_hz")
        self.provenance = dict(self.provenance)
        self.extra = dict(self.extra)
        if self.path is not None:
            self.path = Path(self.path)

        kf = KINEMATICS_CSV
        self.time_s = _array(self.time_s, (None,), kf, "time_s")
        n = self.time_s.size
        _check_time(self.time_s, kf, "time_s")
        _check_rate(self.time_s, self.frame_rate_hz, kf, "time_s", "frame_rate_hz")
        self.gape_rad = _array(self.gape_rad, (n,), kf, "gape_rad")
        for name in ("jaw_tip_xy_m", "tongue_tip_xy_m", "upper_jaw_tip_xy_m", "prey_xy_m"):
            value = getattr(self, name)
            if value is not None:
                setattr(self, name, _array(value, (n, 2), kf, name))
        for name in ("gape_rad", "jaw_tip_xy_m", "tongue_tip_xy_m", "upper_jaw_tip_xy_m", "prey_xy_m"):
            value = getattr(self, name)
            if value is not None and np.isinf(value).any():
                raise TrialFormatError("infinite value; must be finite (a gap is NaN)", kf, name,
                                       int(np.argwhere(np.isinf(value))[0][0]) + 1)

        ef = EMG_CSV
        if not self.emg:
            if self.emg_time_s is not None or self.emg_kind is not None:
                raise TrialFormatError("emg_time_s/emg_kind given without EMG channels", ef)
            self.emg = {}
            return
        if self.emg_kind is None:
            self.emg_kind = "raw"
        if self.emg_kind not in _EMG_SUFFIX:
            raise TrialFormatError(f"emg_kind must be 'raw' or 'envelope', got {self.emg_kind!r}", ef)
        if self.emg_time_s is None:
            raise TrialFormatError("EMG channels given without emg_time_s", ef, "time_s")
        self.emg_time_s = _array(self.emg_time_s, (None,), ef, "time_s")
        _check_time(self.emg_time_s, ef, "time_s")
        _check_rate(self.emg_time_s, self.emg_rate_hz, ef, "time_s", "emg_rate_hz")
        emg = {}
        for name, value in self.emg.items():
            if name not in EMG_MUSCLES:
                raise TrialFormatError(f"unknown muscle {name!r} (known: {', '.join(EMG_MUSCLES)})", ef, name)
            arr = _array(value, (self.emg_time_s.size,), ef, name)
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise TrialFormatError(f"EMG value {plain(arr[bad[0]])}; must be finite (EMG may not have gaps)", ef, name,
                                       int(bad[0]) + 1)
            emg[name] = arr
        self.emg = emg

    # -- conveniences ---------------------------------------------------------------------
    @property
    def gape_deg(self) -> np.ndarray:
        """The gape in degrees."""
        return np.degrees(self.gape_rad)

    @property
    def n_frames(self) -> int:
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last frame (s)."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def emg_channels(self) -> list:
        """The recorded muscles, in file order."""
        return list(self.emg)

    @property
    def provenance_kind(self) -> str:
        return str(self.provenance["kind"])

    @property
    def is_synthetic(self) -> bool:
        return self.provenance_kind == "synthetic"

    def kinematic_series(self) -> dict:
        """The five fitted series (DESIGN §3) by name: gape (rad), jaw_x/y, tongue_x/y (m)."""
        return {"gape": self.gape_rad, "jaw_x": self.jaw_tip_xy_m[:, 0], "jaw_y": self.jaw_tip_xy_m[:, 1],
                "tongue_x": self.tongue_tip_xy_m[:, 0], "tongue_y": self.tongue_tip_xy_m[:, 1]}

    def __repr__(self) -> str:
        emg = f", emg={self.emg_channels} ({self.emg_kind})" if self.emg else ""
        return (f"Trial(id={self.id!r}, individual={self.individual!r}, {self.n_frames} frames, "
                f"{self.time_s[0]:.4f}..{self.time_s[-1]:.4f} s{emg}, provenance={self.provenance_kind!r})")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trial):
            return NotImplemented
        scalars = ("id", "species", "individual", "body_mass_g", "frame_rate_hz", "emg_rate_hz",
                   "emg_kind", "provenance", "extra")
        if any(getattr(self, k) != getattr(other, k) for k in scalars):
            return False
        for k in ("time_s", "gape_rad", "jaw_tip_xy_m", "tongue_tip_xy_m", "upper_jaw_tip_xy_m",
                  "prey_xy_m", "emg_time_s"):
            if not _same(getattr(self, k), getattr(other, k)):
                return False
        if list(self.emg) != list(other.emg):
            return False
        return all(_same(self.emg[k], other.emg[k]) for k in self.emg)

    __hash__ = None  # type: ignore[assignment]


def _same(a: Optional[np.ndarray], b: Optional[np.ndarray]) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))


def _array(value: Any, shape: tuple, file: str, column: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TrialFormatError(f"cannot be read as numbers ({exc})", file, column) from None
    if arr.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise TrialFormatError(f"expected shape {want}, got {arr.shape}", file, column)
    return arr


# --------------------------------------------------------------------------------------------
# Checks shared by the loader and the constructor
# --------------------------------------------------------------------------------------------

def _check_time(t: np.ndarray, file: str, column: str) -> None:
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TrialFormatError(f"time is {plain(t[bad[0]])}; must be finite (time may never be missing)", file, column, int(bad[0]) + 1)
    if t.size < 2:
        raise TrialFormatError(f"need at least 2 rows, got {t.size}", file, column)
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        what = "duplicated" if steps[bad[0]] == 0 else "decreasing"
        raise TrialFormatError(f"{what} time {plain(t[i])} after {plain(t[i - 1])} (time must strictly increase)",
                               file, column, i + 1)


def _check_rate(t: np.ndarray, rate_hz: Optional[float], file: str, column: str, key: str) -> None:
    if rate_hz is None:
        raise TrialFormatError(f"{key} is required in {TRIAL_TOML} when there is an {file}", file, column)
    median = float(np.median(np.diff(t)))
    if abs(median * rate_hz - 1.0) > RATE_TOLERANCE:
        raise TrialFormatError(
            f"median sample interval {median:.6g} s disagrees with {key} = {rate_hz:g} in {TRIAL_TOML} "
            f"(1/{key} = {1.0 / rate_hz:.6g} s; tolerance {RATE_TOLERANCE:.0%})", file, column)


def _positive(meta: Mapping, key: str, file: str) -> float:
    v = meta[key]
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TrialFormatError(f"expected a number, got {plain(v)}", file, key)
    try:
        v = float(v)
    except OverflowError:  # a TOML integer beyond the float range
        raise TrialFormatError(f"must be finite, got {plain(v)}", file, key) from None
    if not math.isfinite(v):
        raise TrialFormatError(f"must be finite, got {plain(v)}", file, key)
    if not v > 0:
        raise TrialFormatError(f"must be a positive number, got {plain(v)}", file, key)
    return v


def _check_meta(meta: Mapping, file: str, has_emg: bool) -> dict:
    """Validate the standard trial.toml keys; returns them with numbers as floats."""
    out = dict(meta)
    for key in ("id", "species", "individual", "body_mass_g", "frame_rate_hz", "provenance"):
        if key not in meta:
            raise TrialFormatError(f"missing required key {key!r}", file, key)
    for key in ("id", "species", "individual"):
        if not isinstance(meta[key], str) or not meta[key].strip():
            raise TrialFormatError(f"expected a non-empty string, got {meta[key]!r}", file, key)
    out["body_mass_g"] = _positive(meta, "body_mass_g", file)
    out["frame_rate_hz"] = _positive(meta, "frame_rate_hz", file)
    if "emg_rate_hz" in meta and meta["emg_rate_hz"] is not None:
        if not has_emg:
            raise TrialFormatError(f"emg_rate_hz given but there is no {EMG_CSV}", file, "emg_rate_hz")
        out["emg_rate_hz"] = _positive(meta, "emg_rate_hz", file)
    elif has_emg:
        raise TrialFormatError(f"missing required key 'emg_rate_hz' (there is an {EMG_CSV})", file, "emg_rate_hz")
    prov = meta["provenance"]
    if not isinstance(prov, Mapping):
        raise TrialFormatError("provenance must be a table", file, "provenance")
    if "kind" not in prov:
        raise TrialFormatError("missing required key 'kind'", file, "provenance.kind")
    if prov["kind"] not in _PROVENANCE_KINDS:
        raise TrialFormatError(f"kind must be 'measured' or 'synthetic', got {prov['kind']!r}", file,
                               "provenance.kind")
    if prov["kind"] == "synthetic":
        if "generator" not in prov:
            raise TrialFormatError("a synthetic trial must name its generator", file, "provenance.generator")
        if not isinstance(prov["generator"], str) or not prov["generator"].strip():
            raise TrialFormatError(f"expected a non-empty string, got {prov['generator']!r}", file,
                                   "provenance.generator")
        if "seed" not in prov:
            raise TrialFormatError("a synthetic trial must record its seed", file, "provenance.seed")
    if "seed" in prov and (isinstance(prov["seed"], bool) or not isinstance(prov["seed"], (int, np.integer))):
        raise TrialFormatError(f"expected an integer, got {prov['seed']!r}", file, "provenance.seed")
    if "notes" in prov and not isinstance(prov["notes"], str):
        raise TrialFormatError(f"expected a string, got {prov['notes']!r}", file, "provenance.notes")
    if "parameters" in prov and not isinstance(prov["parameters"], Mapping):
        raise TrialFormatError("parameters must be a table", file, "provenance.parameters")
    return out


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------

def _read_csv(path: Path) -> tuple:
    """Header (stripped) and data rows (row number, stripped cells); blank lines are skipped."""
    if not path.is_file():
        raise TrialFormatError("missing file", str(path))
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TrialFormatError(f"not UTF-8 text ({exc})", str(path)) from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(reader)
    except StopIteration:
        raise TrialFormatError("empty file (no header)", str(path)) from None
    except csv.Error as exc:
        raise TrialFormatError(f"bad CSV ({exc})", str(path)) from None
    header = [h.strip() for h in header]
    rows = []
    try:
        for row_no, cells in enumerate(reader, start=1):
            if not cells or all(not c.strip() for c in cells) and len(cells) <= 1:
                continue
            if len(cells) != len(header):
                raise TrialFormatError(f"{len(cells)} cells, the header has {len(header)}", str(path), None, row_no)
            rows.append((row_no, [c.strip() for c in cells]))
    except csv.Error as exc:
        raise TrialFormatError(f"bad CSV ({exc})", str(path), None, reader.line_num - 1) from None
    if not rows:
        raise TrialFormatError("no data rows", str(path))
    for i, name in enumerate(header):
        if not name:
            raise TrialFormatError(f"empty column name (column {i + 1})", str(path), name)
        if name in header[:i]:
            raise TrialFormatError("duplicated column", str(path), name)
    return header, rows


def _parse_column(rows: list, j: int, file: str, column: str, allow_gaps: bool) -> np.ndarray:
    out = np.empty(len(rows))
    for i, (row_no, cells) in enumerate(rows):
        cell = cells[j]
        if not cell:
            if not allow_gaps:
                what = "time" if column == "time_s" else "an EMG value"
                raise TrialFormatError(f"empty cell: {what} may not be missing", file, column, row_no)
            out[i] = np.nan
        elif _NUMBER.fullmatch(cell):
            out[i] = float(cell)
            if math.isinf(out[i]):
                raise TrialFormatError(f"{cell!r} is beyond the float range; must be finite", file, column, row_no)
        else:
            word = cell.lower().lstrip("+-")
            hint = (" (must be finite; a missing value is an empty cell)" if word in ("nan", "inf", "infinity")
                    else " (a missing value is an empty cell)" if word in ("na", "null") else "")
            raise TrialFormatError(f"unparsable number {cell!r}{hint}", file, column, row_no)
    return out


def _split_unit(name: str) -> tuple:
    quantity, sep, unit = name.rpartition("_")
    return (quantity, unit) if sep else (name, "")


def _check_order(t: np.ndarray, rows: list, file: str) -> None:
    """_check_time with rows numbered as in the file (blank lines skipped)."""
    try:
        _check_time(t, file, "time_s")
    except TrialFormatError as exc:
        if exc.row is None:
            raise
        raise TrialFormatError(exc.reason, file, "time_s", rows[exc.row - 1][0]) from None


def _load_kinematics(path: Path, frame_rate_hz: float) -> dict:
    file = str(path)
    header, rows = _read_csv(path)
    columns: dict = {}  # quantity -> (index, header name, factor)
    for j, name in enumerate(header):
        quantity, unit = _split_unit(name)
        if quantity not in _KIN_QUANTITIES:
            raise TrialFormatError(
                "unknown column (known: time_s, gape_deg|rad, and {jaw_tip,tongue_tip,upper_jaw_tip,prey}"
                "_{x,y}_{mm,cm,m})", file, name)
        units = _KIN_QUANTITIES[quantity][2]
        if unit not in units:
            raise TrialFormatError(f"unknown unit suffix {unit!r} for {quantity} (use one of "
                                   f"{', '.join(units)})", file, name)
        if quantity in columns:
            raise TrialFormatError(f"{quantity} given twice (also as {columns[quantity][1]!r})", file, name)
        columns[quantity] = (j, name, units[unit])
    for quantity, (_f, _axis, _u, required) in _KIN_QUANTITIES.items():
        if required and quantity not in columns:
            default = {"time": "time_s", "gape": "gape_deg"}.get(quantity, f"{quantity}_mm")
            raise TrialFormatError("missing required column", file, default)
    for name in _POINTS:
        x, y = f"{name}_x", f"{name}_y"
        if (x in columns) != (y in columns):
            have, lack = (x, y) if x in columns else (y, x)
            raise TrialFormatError(f"{have} without {lack}", file, f"{lack}_mm")
    j, tname, _ = columns["time"]
    t = _parse_column(rows, j, file, tname, allow_gaps=False)
    _check_order(t, rows, file)
    _check_rate(t, frame_rate_hz, file, tname, "frame_rate_hz")
    out: dict = {"time_s": t}
    for quantity, (j, name, factor) in columns.items():
        if quantity == "time":
            continue
        fld, axis, _u, _r = _KIN_QUANTITIES[quantity]
        values = _parse_column(rows, j, file, name, allow_gaps=True)
        values = values if factor == 1.0 else values * factor
        if axis is None:
            out[fld] = values
        else:
            out.setdefault(fld, np.full((t.size, 2), np.nan))[:, axis] = values
    return out


def _load_emg(path: Path, emg_rate_hz: float) -> dict:
    file = str(path)
    header, rows = _read_csv(path)
    if "time_s" not in header:
        raise TrialFormatError("missing required column", file, "time_s")
    kinds = {}
    for name in header:
        if name == "time_s":
            continue
        muscle, suffix = _split_unit(name)
        if muscle not in EMG_MUSCLES:
            raise TrialFormatError(f"unknown column (EMG columns are {{{','.join(EMG_MUSCLES)}}}_v or _env)",
                                   file, name)
        if suffix not in _EMG_KINDS:
            raise TrialFormatError(f"unknown unit suffix {suffix!r} (use _v for raw volts, _env for an envelope)",
                                   file, name)
        if muscle in kinds:
            raise TrialFormatError(f"muscle {muscle!r} given twice", file, name)
        kinds[muscle] = (_EMG_KINDS[suffix], name)
    if not kinds:
        raise TrialFormatError("no EMG channel (expected gg_v, hg_v, dm_v, ampl_v or *_env)", file)
    first_kind, first_name = next(iter(kinds.values()))
    for kind, name in kinds.values():
        if kind != first_kind:
            raise TrialFormatError(f"mixes raw (_v) and envelope (_env) channels (also {first_name!r})", file, name)
    t = _parse_column(rows, header.index("time_s"), file, "time_s", allow_gaps=False)
    _check_order(t, rows, file)
    _check_rate(t, emg_rate_hz, file, "time_s", "emg_rate_hz")
    emg = {m: _parse_column(rows, header.index(name), file, name, allow_gaps=False) for m, (_k, name) in kinds.items()}
    return {"emg_time_s": t, "emg": emg, "emg_kind": first_kind}


def load_trial(path: PathLike) -> Trial:
    """Load and validate the trial folder ``path`` (see the module docstring for the format).

    Raises :class:`frogtongue.TrialFormatError` naming the file, column and row of any fault.
    """
    folder = Path(path)
    toml_path = folder / TRIAL_TOML
    if not toml_path.is_file():
        raise TrialFormatError("missing file" + ("" if folder.is_dir() else f" (no folder {folder})"), str(toml_path))
    try:
        with open(toml_path, "rb") as fh:
            meta = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise TrialFormatError(f"not valid TOML ({exc})", str(toml_path)) from None
    except UnicodeDecodeError as exc:
        raise TrialFormatError(f"not UTF-8 text ({exc})", str(toml_path)) from None
    emg_path = folder / EMG_CSV
    has_emg = emg_path.exists()
    checked = _check_meta(meta, str(toml_path), has_emg=has_emg)
    arrays = _load_kinematics(folder / KINEMATICS_CSV, checked["frame_rate_hz"])
    if has_emg:
        arrays.update(_load_emg(emg_path, checked["emg_rate_hz"]))
    extra = {k: v for k, v in meta.items() if k not in _META_KEYS}
    try:
        return Trial(id=meta["id"], species=meta["species"], individual=meta["individual"],
                     body_mass_g=checked["body_mass_g"], frame_rate_hz=checked["frame_rate_hz"],
                     emg_rate_hz=checked.get("emg_rate_hz"), provenance=meta["provenance"], extra=extra,
                     path=folder, **arrays)
    except TrialFormatError as exc:  # the loader checks first; this names the folder's file if not
        raise TrialFormatError(exc.reason, str(folder / exc.file) if exc.file else None, exc.column,
                               exc.row) from None


#: Plant family -> the folder of its shipped (synthetic) reference set under ``frogtongue/data``:
#: ``trials`` for the mouth plant (``frogtongue.synth v2``, the default), ``trials-mallett-2001``
#: for the 2001 model (``frogtongue.synth v1``).
REFERENCE_FOLDERS = {"litoria-caerulea": "trials", "mallett-2001": "trials-mallett-2001"}
DEFAULT_REFERENCE_FAMILY = "litoria-caerulea"


def reference_folder(family: Optional[str] = None) -> Path:
    """A shipped (synthetic) reference set, a package data folder: the one made with plant
    ``family`` (:data:`REFERENCE_FOLDERS`; default the mouth plant's, ``frogtongue/data/trials``;
    ``"mallett-2001"``: ``frogtongue/data/trials-mallett-2001``)."""
    fam = DEFAULT_REFERENCE_FAMILY if family is None else family
    if fam not in REFERENCE_FOLDERS:
        raise InputError(f"family: {fam!r} has no shipped reference set (have: {', '.join(REFERENCE_FOLDERS)})",
                         argument="family")
    return Path(__file__).resolve().parent / "data" / REFERENCE_FOLDERS[fam]


def load_trials(folder: Optional[PathLike] = None, *, family: Optional[str] = None) -> list:
    """Every trial in ``folder`` (each subfolder holding a ``trial.toml``), sorted by id.

    With no ``folder``, the shipped reference set of plant ``family`` (:func:`reference_folder`:
    by default the mouth plant's, ``frogtongue.synth v2``; ``family="mallett-2001"`` the 2001
    model's, ``frogtongue.synth v1``). Subfolders without a ``trial.toml`` are ignored; a folder
    with no trial, or two trials with one id, is an error.
    """
    if folder is not None and family is not None:
        raise InputError("family: give a folder or a family, not both", argument="family")
    root = (reference_folder(family) if family is not None else reference_folder()) if folder is None else Path(folder)
    what = "the shipped reference trial folder" if folder is None else "trial folder"
    if not root.is_dir():
        raise TrialFormatError(f"{what} does not exist", str(root))
    dirs = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")
                  and (p / TRIAL_TOML).is_file())
    if not dirs:
        raise TrialFormatError(f"{what} holds no trials (no subfolder with a {TRIAL_TOML})", str(root))
    trials = [load_trial(p) for p in dirs]
    seen: dict = {}
    for tr in trials:
        if tr.id in seen:
            raise TrialFormatError(f"trial id {tr.id!r} used twice (also in {seen[tr.id]})",
                                   str(tr.path / TRIAL_TOML), "id")
        seen[tr.id] = tr.path
    return sorted(trials, key=lambda tr: tr.id)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------

def _fmt(v: float) -> str:
    """Shortest string that reads back to the same double; NaN (a gap) is an empty cell."""
    return "" if math.isnan(v) else repr(float(v))


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch in "\b\t\n\f\r":
            out.append({"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}[ch])
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_str(k)


def _toml_value(v: Any) -> str:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)  # repr of inf/-inf is TOML already
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (_dt.datetime, _dt.date, _dt.time)):
        return v.isoformat()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_toml_key(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TrialFormatError(f"cannot write {type(v).__name__} {v!r} to TOML", TRIAL_TOML)


def _toml_table(d: Mapping, prefix: list, lines: list) -> None:
    for k, v in d.items():
        if not isinstance(v, Mapping):
            lines.append(f"{_toml_key(str(k))} = {_toml_value(v)}")
    for k, v in d.items():
        if isinstance(v, Mapping):
            lines.append("")
            lines.append("[" + ".".join(_toml_key(p) for p in prefix + [str(k)]) + "]")
            _toml_table(v, prefix + [str(k)], lines)


def _write_csv(path: Path, header: list, columns: list) -> None:
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for row in zip(*columns):
            w.writerow([_fmt(v) for v in row])


def write_trial(trial: Trial, path: PathLike, *, length_unit: str = "m", angle_unit: str = "rad",
                overwrite: bool = False) -> Path:
    """Write ``trial`` as a trial folder at ``path`` (created); returns the folder.

    In the default SI units (``length_unit="m"``, ``angle_unit="rad"``) every number is written
    with ``repr``, so ``load_trial(write_trial(t, p)) == t`` exactly (gaps, EMG, provenance and
    extra keys included). ``length_unit`` may be ``"mm"``/``"cm"`` and ``angle_unit`` ``"deg"`` for
    readable files; they read back to within about one unit in the last place. Existing trial
    files at ``path`` are replaced only with ``overwrite=True`` (a stale ``emg.csv`` is then
    removed when ``trial`` has no EMG).
    """
    if not isinstance(trial, Trial):
        raise TypeError(f"write_trial: expected a Trial, got {type(trial).__name__}")
    if length_unit not in LENGTH_UNITS:
        raise ValueError(f"length_unit: must be one of {list(LENGTH_UNITS)}, got {length_unit!r}")
    if angle_unit not in ANGLE_UNITS:
        raise ValueError(f"angle_unit: must be one of {list(ANGLE_UNITS)}, got {angle_unit!r}")
    folder = Path(path)
    ours = [folder / n for n in (TRIAL_TOML, KINEMATICS_CSV, EMG_CSV)]
    if not overwrite and any(p.exists() for p in ours):
        raise FileExistsError(f"{folder} already holds a trial (pass overwrite=True to replace it)")
    folder.mkdir(parents=True, exist_ok=True)

    meta: dict = {"id": trial.id, "species": trial.species, "individual": trial.individual,
                  "body_mass_g": trial.body_mass_g, "frame_rate_hz": trial.frame_rate_hz}
    if trial.emg_rate_hz is not None:
        meta["emg_rate_hz"] = trial.emg_rate_hz
    lines: list = []
    tables = {k: v for k, v in trial.extra.items() if isinstance(v, Mapping)}
    plain = {k: v for k, v in trial.extra.items() if not isinstance(v, Mapping)}
    _toml_table({**meta, **plain, "provenance": trial.provenance, **tables}, [], lines)
    text = "\n".join(lines).lstrip("\n") + "\n"
    tomllib.loads(text)  # never write a file we could not read back

    lf, af = LENGTH_UNITS[length_unit], ANGLE_UNITS[angle_unit]
    header = ["time_s", f"gape_{angle_unit}"]
    columns = [trial.time_s, trial.gape_rad if af == 1.0 else trial.gape_rad / af]
    for name, (fld, _req) in _POINTS.items():
        xy = getattr(trial, fld)
        if xy is None:
            continue
        for c, axis in (("x", 0), ("y", 1)):
            header.append(f"{name}_{c}_{length_unit}")
            columns.append(xy[:, axis] if lf == 1.0 else xy[:, axis] / lf)

    (folder / TRIAL_TOML).write_text(text, encoding="utf-8")
    _write_csv(folder / KINEMATICS_CSV, header, columns)
    if trial.emg:
        suffix = _EMG_SUFFIX[trial.emg_kind]
        _write_csv(folder / EMG_CSV, ["time_s"] + [f"{m}_{suffix}" for m in trial.emg],
                   [trial.emg_time_s] + list(trial.emg.values()))
    elif (folder / EMG_CSV).exists():
        (folder / EMG_CSV).unlink()
    return folder
