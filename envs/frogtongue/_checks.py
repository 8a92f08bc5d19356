"""Argument checks of the whole Python side, and how its error messages write values.

Every public function of ``frogtongue`` checks its arguments with these before it calls the native
core, so a bad argument gets the same words wherever it is passed:

* messages read ``"name: what is wrong, got VALUE"``, and :func:`plain` writes ``VALUE`` as a
  person would (``-99.0``, ``nan``, ``(1.2, 0.8)``), never a numpy repr such as
  ``np.float64(-99.0)``;
* a NaN or an infinity is always reported as ``must be finite``;
* the error is :class:`frogtongue.InputError` unless a caller passes another class of the
  ``frogtongue`` tree (the trial loader raises :class:`~frogtongue.TrialFormatError` itself and
  uses only :func:`plain`).
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Callable, Optional

import numpy as np

from .errors import InputError

__all__ = ["plain", "number", "integer", "pair", "value_range", "array", "is_real", "to_builtin", "first_nonfinite"]

Error = Callable[[str], Exception]


def plain(value: Any) -> str:
    """``value`` as it should read in a message: numbers as Python writes floats and ints
    (numpy scalars and 0-d arrays unwrapped), sequences element by element, the rest by ``repr``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return repr(value)
    if isinstance(value, float):
        return repr(value)  # 0.1, -99.0, nan, inf, 1e+300
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, tuple):
        inner = ", ".join(plain(v) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    if isinstance(value, list):
        return "[" + ", ".join(plain(v) for v in value) + "]"
    if isinstance(value, np.ndarray):
        if value.size > 8:
            return f"array of shape {value.shape}"
        return "[" + ", ".join(plain(v) for v in value.tolist()) + "]"
    return repr(value)


def is_real(value: Any) -> bool:
    """A real number: int, float, numpy real scalar or 0-d real array (not a bool, not a string)."""
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    if isinstance(value, (bool, np.bool_)):
        return False
    return isinstance(value, (numbers.Real, np.integer, np.floating))


def number(name: str, value: Any, *, positive: bool = False, nonneg: bool = False,
           error: Error = InputError) -> float:
    """A finite real number as a float (``positive``: > 0, ``nonneg``: >= 0)."""
    if not is_real(value):
        raise error(f"{name}: expected a real number, got {plain(value)}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        raise error(f"{name}: must be finite, got {plain(value)}") from None
    if not math.isfinite(v):
        raise error(f"{name}: must be finite, got {plain(v)}")
    if positive and v <= 0:
        raise error(f"{name}: must be > 0, got {plain(v)}")
    if nonneg and v < 0:
        raise error(f"{name}: must be >= 0, got {plain(v)}")
    return v


def integer(name: str, value: Any, *, minimum: Optional[int] = None, whole_floats: bool = False,
            error: Error = InputError) -> int:
    """An integer (not a bool), at least ``minimum``; ``whole_floats`` also accepts ``3.0``."""
    want = "an integer" if minimum is None else f"an integer >= {minimum}"
    if isinstance(value, (bool, np.bool_)):
        raise error(f"{name}: expected {want}, got {plain(value)}")
    if isinstance(value, (numbers.Integral, np.integer)):
        n = int(value)
    elif whole_floats and is_real(value) and math.isfinite(float(value)) and float(value).is_integer():
        n = int(float(value))
    else:
        raise error(f"{name}: expected {want}, got {plain(value)}")
    if minimum is not None and n < minimum:
        raise error(f"{name}: must be {want}, got {n}")
    return n


def pair(name: str, value: Any, what: str = "a (low, high) pair", error: Error = InputError) -> tuple:
    """Two items (unchecked) from a sequence of length 2."""
    if isinstance(value, (str, bytes)) or isinstance(value, np.ndarray) and value.ndim != 1:
        raise error(f"{name}: expected {what}, got {plain(value)}")
    try:
        a, b = value
    except (TypeError, ValueError):
        raise error(f"{name}: expected {what}, got {plain(value)}") from None
    return a, b


def value_range(name: str, value: Any, *, positive: bool = False, error: Error = InputError) -> tuple:
    """A ``(low, high)`` pair of finite numbers with low <= high (``positive``: low > 0)."""
    lo, hi = pair(name, value, error=error)
    lo, hi = number(f"{name}[0]", lo, error=error), number(f"{name}[1]", hi, error=error)
    if lo > hi:
        raise error(f"{name}: low {plain(lo)} > high {plain(hi)}")
    if positive and lo <= 0:
        raise error(f"{name}: must be > 0, got {plain((lo, hi))}")
    return (lo, hi)


def array(name: str, value: Any, *, ndim: int = 1, length: Optional[int] = None, allow_nan: bool = False,
          allow_empty: bool = False, error: Error = InputError) -> np.ndarray:
    """A C-contiguous float64 array of ``ndim`` dimensions (first axis ``length`` if given).

    Every entry must be finite; ``allow_nan`` lets NaN through (a gap) but still refuses ±inf.
    """
    if value is None or isinstance(value, (str, bytes)):
        raise error(f"{name}: expected an array of numbers, got {plain(value)}")
    try:
        raw = np.asarray(value)
        complex_ = np.iscomplexobj(raw)
        arr = None if complex_ else np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise error(f"{name}: cannot be read as numbers ({exc})") from None
    if arr is None:
        raise error(f"{name}: expected real numbers, got dtype {raw.dtype}")
    if arr.ndim != ndim:
        raise error(f"{name}: expected a {ndim}-D array, got shape {arr.shape}")
    if arr.size == 0 and not allow_empty:
        raise error(f"{name}: is empty")
    if length is not None and arr.shape[0] != length:
        raise error(f"{name}: expected {length} values, got {arr.shape[0]}")
    bad = np.isinf(arr) if allow_nan else ~np.isfinite(arr)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        index = where[0] if ndim == 1 else list(where)
        if allow_nan:
            raise error(f"{name}: entry {plain(index)} is {plain(arr[where])}: infinite values are not allowed "
                        "(must be finite; NaN marks a gap)")
        raise error(f"{name}: entry {plain(index)} is {plain(arr[where])}; must be finite")
    return np.ascontiguousarray(arr)


def to_builtin(value: Any) -> Any:
    """``json.dumps``' ``default``: numpy scalars and arrays as Python numbers and lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} {plain(value)} is not a number, string, list or dict")


def first_nonfinite(tree: Any, path: str = "") -> Optional[tuple]:
    """``(path, value)`` of the first NaN, infinity or int beyond the float range in nested
    dicts and lists (numpy arrays and scalars included), the path dotted as parameter fields are
    (``segment[1].mass_kg``); None when every number is finite."""
    if isinstance(tree, np.ndarray):
        tree = tree.tolist()
    if isinstance(tree, dict):
        for k, v in tree.items():
            hit = first_nonfinite(v, f"{path}.{k}" if path else str(k))
            if hit is not None:
                return hit
    elif isinstance(tree, (list, tuple)):
        for i, v in enumerate(tree):
            hit = first_nonfinite(v, f"{path}[{i}]")
            if hit is not None:
                return hit
    elif is_real(tree):
        try:
            ok = math.isfinite(float(tree))
        except OverflowError:
            ok = False
        if not ok:
            return (path, tree)
    return None
