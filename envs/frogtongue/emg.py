"""EMG processing: Butterworth filters, zero-phase filtering and the paper's envelope pipeline.

Mallett et al. (2001) turned raw EMG into the neural input C(t) of the activation dynamics as
follows: sampled at 10 kHz, band-pass 300–3000 Hz, rectified, mean baseline noise subtracted,
low-pass at 3–7 Hz, normalized to its maximum (0..1), then resampled to the simulation clock
(DESIGN §4; ``docs/model.md``, "EMG pipeline"). :func:`process` does exactly that and keeps
every stage so that each can be plotted::

    import frogtongue
    emg = frogtongue.emg.process(raw_v, 10_000.0, start_s=-0.05, out_rate_hz=1000.0)
    emg.time_s, emg.bandpassed, emg.envelope, emg.normalized     # one value per raw sample
    emg.resampled_time_s, emg.resampled                          # C(t) on the 1 kHz clock

The building blocks are public and equal their scipy counterparts (the tests pin them):

- :func:`butter` = ``scipy.signal.butter(order, cutoff_hz, btype, fs=rate_hz)`` (``(b, a)``);
- :func:`butter_sos`: the same filter as second-order sections;
- :func:`filtfilt` = ``scipy.signal.filtfilt(b, a, x)`` with its defaults;
- :func:`sosfiltfilt` = ``scipy.signal.sosfiltfilt(sos, x)`` with its defaults.

All numerics run in the Rust core (``frogtongue::emg``); this module validates arguments and
packages results. Every bad argument raises :class:`frogtongue.InputError` (a ``ValueError``)
whose ``argument`` names it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Optional, Sequence, Union

import numpy as np

from . import _checks, _native
from .errors import InputError

__all__ = [
    "butter",
    "butter_sos",
    "filtfilt",
    "sosfiltfilt",
    "process",
    "ProcessedEmg",
    "PAPER_RATE_HZ",
    "PAPER_BAND_HZ",
    "PAPER_LOWPASS_RANGE_HZ",
    "DEFAULT_BASELINE_S",
]

#: The paper's A/D rate (Hz).
PAPER_RATE_HZ: float = 10_000.0
#: The paper's band-pass (Hz).
PAPER_BAND_HZ: tuple = (300.0, 3000.0)
#: The paper's range for the envelope low-pass cutoff (Hz). :func:`process` accepts any cutoff
#: in (0, rate_hz / 2) and does not enforce this range.
PAPER_LOWPASS_RANGE_HZ: tuple = (3.0, 7.0)
#: Default baseline window: the first 50 ms of the record (s).
DEFAULT_BASELINE_S: float = 0.05

ArrayLike = Union[Sequence[float], np.ndarray]


# ----------------------------------------------------------------------------------------------
# argument checks (the Rust core re-checks values: finiteness, ranges)
# ----------------------------------------------------------------------------------------------


def _array(name: str, value: Any, ndim: int) -> np.ndarray:
    return _checks.array(name, value, ndim=ndim)


_number = _checks.number


def _order(name: str, value: Any) -> int:
    return _checks.integer(name, value, minimum=1, whole_floats=True)


def _cutoffs(value: Any) -> list:
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if _checks.is_real(value):
        return [_number("cutoff_hz", value)]
    arr = _array("cutoff_hz", value, 1)
    if arr.size > 2:
        raise InputError(f"cutoff_hz: expected one frequency or a (low, high) pair, got {arr.size} values")
    return [float(v) for v in arr]


def _btype(value: Any) -> str:
    if not isinstance(value, str):
        raise InputError(f"btype: expected a string such as 'lowpass', got {_checks.plain(value)}")
    return value


# ----------------------------------------------------------------------------------------------
# filters
# ----------------------------------------------------------------------------------------------


def butter(order: int, cutoff_hz: Union[float, Sequence[float]], rate_hz: float,
           btype: str = "lowpass") -> tuple:
    """A digital Butterworth filter as transfer-function coefficients ``(b, a)``.

    Equal to ``scipy.signal.butter(order, cutoff_hz, btype, fs=rate_hz)``, computed the same way
    (analog prototype, prewarping, lp2lp/lp2hp/lp2bp/lp2bs in zero–pole–gain form, bilinear
    transform, polynomial expansion).

    Args:
        order: the prototype order N >= 1 (band types give 2N poles, as in scipy).
        cutoff_hz: the -3 dB frequency (low/high-pass) or the band edges ``(low, high)``
            (band-pass/stop), each strictly between 0 and ``rate_hz / 2``.
        rate_hz: the sampling rate (Hz).
        btype: ``"lowpass"``, ``"highpass"``, ``"bandpass"`` or ``"bandstop"``, or scipy's
            aliases (``"low"``, ``"high"``, ``"band"``, ``"stop"``, ``"lp"``, ``"bp"``, ...).

    Returns:
        ``(b, a)``: float64 arrays, highest power of z⁻¹ last, ``a[0] == 1``.

    A low cutoff relative to the rate (a few hertz at 10 kHz) makes ``(b, a)`` badly
    conditioned: filter such signals with :func:`butter_sos` and :func:`sosfiltfilt`.
    """
    b, a = _native.emg_butter(_order("order", order), _cutoffs(cutoff_hz), _number("rate_hz", rate_hz),
                              _btype(btype))
    return b, a


def butter_sos(order: int, cutoff_hz: Union[float, Sequence[float]], rate_hz: float,
               btype: str = "lowpass") -> np.ndarray:
    """The filter of :func:`butter` as second-order sections, shape ``(n_sections, 6)``.

    Each row is ``[b0, b1, b2, 1, a1, a2]``. The product of the sections is the transfer
    function of ``scipy.signal.butter(..., output="sos")``; poles are paired with their nearest
    zeros as scipy's ``pairing="nearest"`` does, though ties may be broken differently, so the
    rows need not equal scipy's one for one.
    """
    return _native.emg_butter_sos(_order("order", order), _cutoffs(cutoff_hz), _number("rate_hz", rate_hz),
                                  _btype(btype))


def filtfilt(b: ArrayLike, a: ArrayLike, x: ArrayLike) -> np.ndarray:
    """Zero-phase filtering: ``scipy.signal.filtfilt(b, a, x)`` with its defaults.

    The signal is extended at both ends by an odd reflection of ``padlen = 3 * max(len(a),
    len(b))`` samples, filtered forward from the steady state of its first sample
    (``lfilter_zi`` times that sample), then backward likewise, and the padding is removed.
    The magnitude response is that of the filter squared (−6 dB at a Butterworth cutoff); the
    phase is zero.

    Raises:
        InputError: empty or non-finite ``b``, ``a`` or ``x``; ``a[0] == 0``; ``x`` not longer
            than ``padlen``; not 1-D.
    """
    return _native.emg_filtfilt(_array("b", b, 1), _array("a", a, 1), _array("x", x, 1))


def sosfiltfilt(sos: ArrayLike, x: ArrayLike) -> np.ndarray:
    """Zero-phase filtering with second-order sections: ``scipy.signal.sosfiltfilt(sos, x)``.

    As :func:`filtfilt`, with ``padlen = 3 * (2 * n_sections + 1 - k)``, ``k`` the number of
    first-order sections (scipy's rule), and every ``sos[:, 3]`` equal to 1.
    """
    sos_arr = _array("sos", sos, 2)
    if sos_arr.shape[1] != 6:
        raise InputError(f"sos: expected shape (n_sections, 6), got {sos_arr.shape}")
    return _native.emg_sosfiltfilt(sos_arr, _array("x", x, 1))


# ----------------------------------------------------------------------------------------------
# the pipeline
# ----------------------------------------------------------------------------------------------


def _frozen(a: Optional[np.ndarray]) -> Optional[np.ndarray]:
    if a is not None:
        a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ProcessedEmg:
    """Every stage of :func:`process`, each a read-only float64 array (V unless noted).

    ==========================  ======  ============================================================
    field                       shape   meaning
    ==========================  ======  ============================================================
    ``time_s``                  (N,)    sample times, ``start_s + i / rate_hz`` (s)
    ``raw``                     (N,)    the input
    ``bandpassed``              (N,)    zero-phase Butterworth band-pass of ``raw``
    ``rectified``               (N,)    ``abs(bandpassed)``
    ``baseline``                scalar  mean of ``rectified`` over ``baseline_window_s``
    ``baseline_subtracted``     (N,)    ``max(rectified - baseline, 0)``
    ``envelope``                (N,)    zero-phase Butterworth low-pass of ``baseline_subtracted``
                                        (it may dip slightly below 0 where the signal drops)
    ``normalized``              (N,)    C(t) = ``max(envelope, 0) / envelope_peak``, in [0, 1]
    ``resampled_time_s``        (M,)    the clock ``k / out_rate_hz`` inside the record (s), or None
    ``resampled``               (M,)    C(t) on that clock (linear interpolation), or None
    ==========================  ======  ============================================================

    Scalars: ``envelope_peak`` (max of ``envelope``), ``silent`` (True when the envelope peak is
    at most 1e-12 of max ``|raw|``: nothing above the noise floor; then ``normalized`` and
    ``resampled`` are all zero), ``baseline_samples``, and the settings used.
    """

    time_s: np.ndarray
    raw: np.ndarray
    bandpassed: np.ndarray
    rectified: np.ndarray
    baseline: float
    baseline_subtracted: np.ndarray
    envelope: np.ndarray
    normalized: np.ndarray
    resampled_time_s: Optional[np.ndarray]
    resampled: Optional[np.ndarray]
    envelope_peak: float
    silent: bool
    rate_hz: float
    out_rate_hz: Optional[float]
    band_hz: tuple
    band_order: int
    lowpass_hz: float
    lowpass_order: int
    baseline_window_s: tuple
    baseline_samples: int
    STAGES: ClassVar[tuple] = ("raw", "bandpassed", "rectified", "baseline_subtracted", "envelope", "normalized")

    def stages(self) -> dict:
        """The per-sample stages in pipeline order, ``{name: array}`` (for plotting against
        ``time_s``)."""
        return {name: getattr(self, name) for name in self.STAGES}

    def __repr__(self) -> str:
        t = self.time_s
        extra = f", resampled at {self.out_rate_hz} Hz ({self.resampled.size} samples)" if self.resampled is not None else ""
        return (f"ProcessedEmg({t.size} samples at {self.rate_hz} Hz, {t[0]:.4f}..{t[-1]:.4f} s, "
                f"baseline {self.baseline:.3g} V, envelope peak {self.envelope_peak:.3g} V"
                f"{', SILENT' if self.silent else ''}{extra})")


def process(
    raw: ArrayLike,
    rate_hz: float,
    *,
    band_hz: Sequence[float] = PAPER_BAND_HZ,
    band_order: int = 4,
    lowpass_hz: float = 5.0,
    lowpass_order: int = 4,
    baseline_window_s: Union[float, Sequence[float]] = DEFAULT_BASELINE_S,
    start_s: float = 0.0,
    out_rate_hz: Optional[float] = None,
    on_silent: Literal["zero", "raise"] = "zero",
) -> ProcessedEmg:
    """Raw EMG (V) to the neural input C(t), keeping every stage.

    1. **Band-pass** ``band_hz`` (paper: 300–3000 Hz), Butterworth of order ``band_order``
       (scipy's N: 2N poles), applied forward and backward (zero phase).
    2. **Rectify**: ``abs``.
    3. **Baseline**: the mean of the rectified signal over ``baseline_window_s`` is subtracted
       and the result floored at 0. A float ``w`` means the first ``w`` seconds of the record,
       ``[start_s, start_s + w)``; a pair ``(t0, t1)`` means the samples with
       ``t0 <= time_s < t1``. Default: the first 50 ms, which must be before the burst.
    4. **Envelope**: Butterworth low-pass at ``lowpass_hz`` of order ``lowpass_order``, forward
       and backward. The paper gives 3–7 Hz (:data:`PAPER_LOWPASS_RANGE_HZ`); any cutoff in
       (0, rate_hz / 2) is accepted.
    5. **Normalize**: C(t) = ``max(envelope, 0) / max(envelope)``, in [0, 1].
    6. **Resample** (with ``out_rate_hz``): C(t) linearly interpolated onto ``t_k = k /
       out_rate_hz`` for every integer k with ``t_k`` inside the record, so the clock contains
       t = 0 (the start of mouth opening) like the simulation's. The envelope holds nothing
       above a few times ``lowpass_hz``, so this does not alias; ``out_rate_hz`` must exceed
       ``2 * lowpass_hz``.

    Both filters run as second-order sections (:func:`butter_sos` + :func:`sosfiltfilt`; equal
    to ``scipy.signal.sosfiltfilt`` to ~1e-12), because the ``(b, a)`` form of a few-hertz
    low-pass at 10 kHz loses about 5 significant digits. Default orders are our choice (the
    paper gives none): 4 for the band-pass (8 poles) and 4 for the low-pass; forward–backward
    filtering squares the magnitude response, so each cutoff is at −6 dB.

    A **silent** channel (no activity: the envelope peak is at most 1e-12 of max ``|raw|``, e.g.
    an all-zero or constant record) gives C(t) = 0 everywhere and ``silent=True`` with
    ``on_silent="zero"`` (the default), or raises :class:`InputError` with ``on_silent="raise"``.
    No stage is ever NaN.

    Args:
        raw: 1-D raw EMG (V), uniformly sampled at ``rate_hz`` (paper: 10 kHz).
        rate_hz: the sampling rate (Hz).
        start_s: the time of ``raw[0]`` on the trial clock (s; 0 = start of mouth opening).
        out_rate_hz: rate of the resampled C(t) (Hz), or None for no resampling.

    Raises:
        InputError: non-finite, empty or not 1-D ``raw``; a record too short for the filters'
            padding; cutoffs at or above the Nyquist frequency; orders < 1; an empty baseline
            window; ``out_rate_hz <= 2 * lowpass_hz``; a silent channel with
            ``on_silent="raise"``.
    """
    raw_arr = _array("raw", raw, 1)
    rate = _number("rate_hz", rate_hz)
    start = _number("start_s", start_s)
    band_lo, band_hi = _checks.pair("band_hz", band_hz, "a (low, high) pair in Hz")
    band = (_number("band_hz", band_lo), _number("band_hz", band_hi))
    low = _number("lowpass_hz", lowpass_hz)
    if _checks.is_real(baseline_window_s):
        w = _number("baseline_window_s", baseline_window_s)
        if w <= 0:
            raise InputError(f"baseline_window_s: a window length must be > 0, got {_checks.plain(w)}")
        window = (start, start + w)
    else:
        t0, t1 = _checks.pair("baseline_window_s", baseline_window_s, "a length (s) or a (t0, t1) pair")
        window = (_number("baseline_window_s", t0), _number("baseline_window_s", t1))
    out_rate = None if out_rate_hz is None else _number("out_rate_hz", out_rate_hz)
    if on_silent not in ("zero", "raise"):
        raise InputError(f"on_silent: must be 'zero' or 'raise', got {_checks.plain(on_silent)}")
    n_band = _order("band_order", band_order)
    n_low = _order("lowpass_order", lowpass_order)

    d = _native.emg_process(raw_arr, rate, band, n_band, low, n_low, start, window, out_rate, on_silent == "zero")
    return ProcessedEmg(
        time_s=_frozen(d["time_s"]),
        raw=_frozen(raw_arr.copy()),
        bandpassed=_frozen(d["bandpassed"]),
        rectified=_frozen(d["rectified"]),
        baseline=float(d["baseline"]),
        baseline_subtracted=_frozen(d["baseline_subtracted"]),
        envelope=_frozen(d["envelope"]),
        normalized=_frozen(d["normalized"]),
        resampled_time_s=_frozen(d.get("resampled_time_s")),
        resampled=_frozen(d.get("resampled")),
        envelope_peak=float(d["envelope_peak"]),
        silent=bool(d["silent"]),
        rate_hz=rate,
        out_rate_hz=out_rate,
        band_hz=band,
        band_order=n_band,
        lowpass_hz=low,
        lowpass_order=n_low,
        baseline_window_s=tuple(d["baseline_window_s"]),
        baseline_samples=int(d["baseline_samples"]),
    )
