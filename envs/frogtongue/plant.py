"""The plant: a validated, immutable jaw–tongue model and its open-loop rollouts.

Units are SI and named in every field; the frame is head-fixed with the origin at the jaw
joint, +x anterior, +y dorsal, angles counter-clockwise positive. Joint coordinates ``q`` are
relative angles (``q[0]`` the jaw from +x, ``q[i]`` segment i relative to segment i-1); the gape
is ``-q[0]``. A torque on the jaw is counter-clockwise positive, so a negative torque opens the
mouth. See ``docs/model.md`` for every equation.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _checks, _native
from .errors import InputError, ParameterError
from .result import SimulationResult

__all__ = ["Plant", "PRESETS", "FAMILIES", "DEFAULT_FAMILY", "family_preset"]

PRESETS: tuple = tuple(_native.NativePlant.preset_names())
#: Plant families: a base preset and the prefix of its scaled individuals (L-1, L-2, L-3).
#: ``litoria-caerulea`` (the default) has the mouth and the moving hyoid; ``mallett-2001`` is the
#: 2001 model (no mouth, fixed hyoid), kept bit for bit.
FAMILIES: dict = {"litoria-caerulea": "", "mallett-2001": "mallett-2001-"}
DEFAULT_FAMILY = "litoria-caerulea"


def family_preset(individual: Optional[str], family: str = DEFAULT_FAMILY) -> str:
    """The preset of ``individual`` (``"L-1"``..``"L-3"``) in ``family``, or the family's base
    preset when the family has no such individual (or ``individual`` is None)."""
    if family not in FAMILIES:
        raise InputError(f"plant_family: {family!r} is not one of {', '.join(FAMILIES)}")
    name = f"{FAMILIES[family]}{individual}" if individual else None
    return name if name in PRESETS and name not in FAMILIES else family

ArrayLike = Union[Sequence[float], np.ndarray]


def _vector(name: str, value: Any, length: Optional[int] = None) -> np.ndarray:
    return _checks.array(name, value, ndim=1, length=length)


_number = _checks.number


def _pulse_tuples(pulses: Any) -> list:
    """Accept a list of pulse dicts, or the paper's opening/closing pair as one dict."""
    if isinstance(pulses, Mapping):
        if "opening_torque_n_m" not in pulses:
            raise InputError("pulses: a dict must be the paper pair (opening_torque_n_m, opening_onset_s, "
                             "closing_torque_n_m, closing_onset_s[, opening_duration_s, closing_duration_s])")
        o_on = _number("pulses.opening_onset_s", pulses["opening_onset_s"])
        c_on = _number("pulses.closing_onset_s", pulses["closing_onset_s"])
        o_dur = pulses.get("opening_duration_s")
        c_dur = pulses.get("closing_duration_s")
        return [
            (o_on, -_number("pulses.opening_torque_n_m", pulses["opening_torque_n_m"]),
             _number("pulses.opening_duration_s", o_dur) if o_dur is not None else c_on - o_on, False),
            (c_on, _number("pulses.closing_torque_n_m", pulses["closing_torque_n_m"]),
             _number("pulses.closing_duration_s", c_dur) if c_dur is not None else None, c_dur is None),
        ]
    out = []
    for i, p in enumerate(pulses):
        if not isinstance(p, Mapping):
            raise InputError(f"pulses[{i}]: expected a dict with onset_s, torque_n_m[, duration_s, until_closed]")
        unknown = set(p) - {"onset_s", "torque_n_m", "duration_s", "until_closed"}
        if unknown:
            raise InputError(f"pulses[{i}]: unknown keys {sorted(unknown)}")
        if "onset_s" not in p or "torque_n_m" not in p:
            raise InputError(f"pulses[{i}]: onset_s and torque_n_m are required")
        dur = p.get("duration_s")
        out.append((
            _number(f"pulses[{i}].onset_s", p["onset_s"]),
            _number(f"pulses[{i}].torque_n_m", p["torque_n_m"]),
            None if dur is None else _number(f"pulses[{i}].duration_s", dur),
            bool(p.get("until_closed", False)),
        ))
    return out


class Plant:
    """A validated jaw–tongue plant (immutable).

    Build one with :meth:`preset`, :meth:`from_toml` or :meth:`from_dict`; invalid parameters
    raise :class:`frogtongue.ParameterError` naming the field and the bound.
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_native.NativePlant") -> None:
        self._native = native

    # -- construction ------------------------------------------------------------------
    @classmethod
    def preset(cls, name: str = "litoria-caerulea") -> "Plant":
        """A shipped parameter set (:data:`PRESETS`): ``"litoria-caerulea"`` (default, ~30 g, with
        the mouth and moving hyoid) and its scaled individuals ``"L-1"``, ``"L-2"``, ``"L-3"``;
        ``"mallett-2001"`` (the 2001 model) and ``"mallett-2001-L-1"``..``"-L-3"``; with a soft
        tongue (docs/model.md §8) ``"litoria-caerulea-soft"`` (the mechanical puller) and the
        inertial elongators ``"rana-pipiens"`` and ``"bufo-marinus"``."""
        return cls(_native.NativePlant.preset(str(name)))

    def scaled_to_body_mass(self, body_mass_kg: float, *, dynamic: bool, name: Optional[str] = None) -> "Plant":
        """This plant scaled to ``body_mass_kg`` with r = (m / m₀)^(1/3): lengths ∝ r, masses ∝ r³,
        inertias ∝ r⁵, forces ∝ r², torques ∝ r³; with ``dynamic=True`` also the strike's timing
        (pulse and burst times, hyoid keyframes, start time) ∝ r and damping ∝ r⁴ — the rule the
        mouth plant's L-1..L-3 are made with (the 2001 model's are isometric). Needs the plant's
        ``body_mass_kg``; ``name`` defaults to ``"NAME scaled to M g"``."""
        m = _checks.number("body_mass_kg", body_mass_kg, positive=True, error=ParameterError)
        label = name if name is not None else f"{self.name} scaled to {m * 1e3:g} g"
        return Plant(self._native.scaled_to_body_mass(m, str(label), bool(dynamic)))

    @classmethod
    def from_toml(cls, path: Union[str, os.PathLike]) -> "Plant":
        """Load a TOML parameter file (same schema as the presets)."""
        with open(path, "r", encoding="utf-8") as fh:
            text = fh.read()
        return cls(_native.NativePlant.from_toml_str(text))

    @classmethod
    def from_toml_str(cls, text: str) -> "Plant":
        return cls(_native.NativePlant.from_toml_str(text))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Plant":
        """Build from a dict of the parameter schema (the inverse of :meth:`to_dict`)."""
        # JSON has no NaN or infinity: name the field here, before the native parser sees it.
        bad = _checks.first_nonfinite(d)
        if bad is not None:
            field, value = bad
            err = ParameterError(f"{field} = {_checks.plain(value)}: must be finite")
            err.field = field
            raise err
        try:
            text = json.dumps(d, allow_nan=False, default=_checks.to_builtin)
        except (TypeError, ValueError, RecursionError) as exc:
            raise ParameterError(f"<dict>: not serializable as parameters ({exc})") from None
        return cls(_native.NativePlant.from_json_str(text))

    def to_dict(self) -> dict:
        """The parameter set as plain Python data (round-trips through :meth:`from_dict`)."""
        return json.loads(self._native.to_json_str())

    def to_toml(self) -> str:
        return self._native.to_toml_str()

    def __getstate__(self) -> dict:
        return self.to_dict()

    def __setstate__(self, state: dict) -> None:
        object.__setattr__(self, "_native", _native.NativePlant.from_json_str(json.dumps(state)))

    def __repr__(self) -> str:
        return f"Plant(name={self.name!r}, n_segments={self.n_segments}, muscles={self.muscle_names})"

    # -- properties --------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.to_dict()["name"]

    @property
    def n_segments(self) -> int:
        return self._native.n_segments

    @property
    def n_muscles(self) -> int:
        return self._native.n_muscles

    @property
    def segment_names(self) -> list:
        return list(self._native.segment_names)

    @property
    def muscle_names(self) -> list:
        return list(self._native.muscle_names)

    @property
    def segments(self) -> list:
        """Per segment: ``name``, ``length_m``, ``mass_kg``, ``com_along_m``, ``com_perp_m``,
        ``inertia_kg_m2`` (about the centre of mass; computed from the shape where given)."""
        return list(self._native.segments())

    @property
    def gravity_m_s2(self) -> tuple:
        """Effective gravity ``(gx, gy)``: ``(0, 0)`` unless enabled in the parameters."""
        return tuple(self._native.gravity_m_s2)

    @property
    def max_isometric_force_n(self) -> dict:
        return dict(zip(self.muscle_names, self._native.max_isometric_force_n))

    @property
    def n_soft(self) -> int:
        """Number of soft segments (segments with a length coordinate; 0 for a rigid plant)."""
        return self._native.n_soft

    @property
    def soft_segment_names(self) -> list:
        """Names of the soft segments, in the order of their lengths in the state."""
        return list(self._native.soft_segment_names)

    @property
    def n_coordinates(self) -> int:
        """Generalized coordinates: the n joint angles, then the soft segments' lengths."""
        return self._native.n_coordinates

    @property
    def state_size(self) -> int:
        return 2 * self.n_segments + self.n_muscles + 2 * self.n_soft

    def initial_state(self) -> np.ndarray:
        """The preset's initial state ``[q, u, activation]``."""
        return np.asarray(self._native.initial_state())

    # -- dynamics ----------------------------------------------------------------------
    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """The mass matrix M(q) of the chain in relative coordinates (kg·m²; kg and kg·m in the rows
        and columns of soft lengths), (N, N) with N = :attr:`n_coordinates`: ``q`` holds the joint
        angles, then the soft segments' lengths (m)."""
        return np.asarray(self._native.mass_matrix(_vector("q", q, self.n_coordinates).tolist()))

    def rigid_body_accelerations(self, q: ArrayLike, u: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """u̇ (rad/s²) of the bare chain — no muscles, no limits — under gravity as configured
        and joint torques ``tau`` (N·m; ``tau[i]`` acts on segment i, its reaction on i-1). For a
        soft plant all three have :attr:`n_coordinates` entries: after the angles come the soft
        lengths (m), their rates (m/s) and axial force pairs (N, along the segment between its
        joints); the result ends with the length accelerations (m/s²)."""
        n = self.n_coordinates
        return np.asarray(self._native.rigid_body_accelerations(
            _vector("q", q, n).tolist(), _vector("u", u, n).tolist(), _vector("tau", tau, n).tolist()))

    def simulate(
        self,
        duration_s: float,
        *,
        pulses: Any = None,
        jaw_torque: Optional[ArrayLike] = None,
        jaw_torque_rate_hz: Optional[float] = None,
        jaw_torque_start_s: float = 0.0,
        excitation: Optional[Mapping[str, Any]] = None,
        excitation_rate_hz: Optional[float] = None,
        excitation_start_s: float = 0.0,
        excitation_scale: Optional[Mapping[str, float]] = None,
        initial_state: Any = None,
        start_time_s: Optional[float] = None,
        dt_s: float = 1e-4,
        integrator: str = "rk4",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        output_rate_hz: float = 120.0,
        max_speed_rad_s: float = 1e5,
    ) -> SimulationResult:
        """Run an open-loop strike in one native call (the GIL is released).

        Given only ``duration_s`` it runs the preset's default strike: its jaw pulses and
        excitation bursts, from its ``strike.start_time_s``.

        Parameters
        ----------
        duration_s : length of the run (s).
        pulses : jaw torque pulses replacing the preset's: a list of dicts
            ``{"onset_s", "torque_n_m" (signed, negative opens), "duration_s"?, "until_closed"?}``
            or the paper's pair ``{"opening_torque_n_m", "opening_onset_s", "closing_torque_n_m",
            "closing_onset_s", "opening_duration_s"?, "closing_duration_s"?}`` (magnitudes
            positive). ``[]`` for none.
        jaw_torque : an extra sampled jaw torque series (N·m) at ``jaw_torque_rate_hz`` from
            ``jaw_torque_start_s``, added to the pulses (linear interpolation, ends held).
        excitation : per-muscle neural input C(t) replacing the preset's: ``{name: value}`` with
            a 1-D array sampled at ``excitation_rate_hz`` from ``excitation_start_s``, a constant
            float, or ``None`` (silent). Muscles not named are silent.
        excitation_scale : ``{name: factor}`` multiplying C(t) (the paper's EMG scale factor; may
            exceed 1).
        initial_state : ``None`` (preset), a flat array ``[q, u, activation]``, or a dict with
            ``q`` and optionally ``u`` and ``activation``.
        start_time_s : time of the first sample (default: the preset's ``strike.start_time_s``).
        dt_s : physics step (RK4) or initial-step scale (dopri5). An RK4 run of more than
            5·10⁷ steps (``duration_s / dt_s``) is refused at once with an ``InputError`` on
            ``dt_s``; Dormand–Prince raises ``SimulationDiverged`` (step size underflow) after as
            many step attempts.
        integrator : ``"rk4"`` (fixed step, default) or ``"dopri5"`` (adaptive, ``rtol``/``atol``).
        output_rate_hz : rate of the recorded samples (default 120 Hz, the paper's video rate);
            more than 5·10⁷ samples over the run are refused likewise.
        max_speed_rad_s : a joint rate above this counts as divergence.

        Raises
        ------
        InputError : bad arguments (shapes, NaN, unknown muscle, ...).
        SimulationDiverged : the state became non-finite or too fast; ``time_s``/``state`` attached.
        """
        names = self.muscle_names
        m = len(names)
        duration_s = _number("duration_s", duration_s)
        start = None if start_time_s is None else _number("start_time_s", start_time_s)
        pulse_list = None if pulses is None else _pulse_tuples(pulses)
        jaw = None
        jaw_rate = 1.0
        if jaw_torque is not None:
            if jaw_torque_rate_hz is None:
                raise InputError("jaw_torque_rate_hz: required with jaw_torque")
            jaw = _vector("jaw_torque", jaw_torque)
            jaw_rate = _number("jaw_torque_rate_hz", jaw_torque_rate_hz)
        kinds = ["default"] * m
        values = [0.0] * m
        series: list = [None] * m
        rates = [1.0] * m
        starts = [_number("excitation_start_s", excitation_start_s)] * m
        scales: list = [None] * m
        if excitation is not None:
            if not isinstance(excitation, Mapping):
                raise InputError("excitation: expected a dict {muscle name: series | constant | None}")
            unknown = set(excitation) - set(names)
            if unknown:
                raise InputError(f"excitation: unknown muscle(s) {sorted(unknown)}; muscles: {names}")
            kinds = ["silent"] * m
            for j, name in enumerate(names):
                if name not in excitation or excitation[name] is None:
                    continue
                v = excitation[name]
                if np.ndim(v) == 0:
                    kinds[j] = "constant"
                    values[j] = _number(f"excitation[{name!r}]", v)
                else:
                    if excitation_rate_hz is None:
                        raise InputError("excitation_rate_hz: required when an excitation series is given")
                    kinds[j] = "series"
                    series[j] = _vector(f"excitation[{name!r}]", v)
                    rates[j] = _number("excitation_rate_hz", excitation_rate_hz)
        if excitation_scale is not None:
            unknown = set(excitation_scale) - set(names)
            if unknown:
                raise InputError(f"excitation_scale: unknown muscle(s) {sorted(unknown)}; muscles: {names}")
            for j, name in enumerate(names):
                if name in excitation_scale:
                    scales[j] = _number(f"excitation_scale[{name!r}]", excitation_scale[name])
        y0 = None
        if initial_state is not None:
            y0 = self._resolve_state(initial_state).tolist()
        if integrator not in ("rk4", "dopri5"):
            raise InputError(f"integrator: must be 'rk4' or 'dopri5', got {_checks.plain(integrator)}")
        arrays = self._native.simulate(
            duration_s, start, _number("dt_s", dt_s), integrator, _number("rtol", rtol), _number("atol", atol),
            _number("output_rate_hz", output_rate_hz), _number("max_speed_rad_s", max_speed_rad_s),
            y0, pulse_list, jaw, jaw_rate, _number("jaw_torque_start_s", jaw_torque_start_s),
            kinds, values, series, rates, starts, scales,
        )
        return SimulationResult(arrays, segment_names=self.segment_names, muscle_names=names)

    def _resolve_state(self, state: Any) -> np.ndarray:
        n, m = self.n_segments, self.n_muscles
        if isinstance(state, Mapping):
            unknown = set(state) - {"q", "u", "activation"}
            if unknown:
                raise InputError(f"initial_state: unknown keys {sorted(unknown)} (use q, u, activation)")
            if "q" not in state:
                raise InputError("initial_state: 'q' is required")
            base = self.initial_state()
            q = _vector("initial_state['q']", state["q"], n)
            u = _vector("initial_state['u']", state["u"], n) if "u" in state else np.zeros(n)
            a = (_vector("initial_state['activation']", state["activation"], m)
                 if "activation" in state and m else base[2 * n:2 * n + m])
            return np.concatenate([q, u, a, base[2 * n + m:]])
        return _vector("initial_state", state, self.state_size)
