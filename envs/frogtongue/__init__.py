"""frogtongue: a fast, verified simulator of the frog jaw–tongue strike.

The model is the planar forward-dynamic jaw–tongue model of Mallett, Yamaguchi, Birch &
Nishikawa (2001) for *Litoria caerulea*, on a Rust core. Start with::

    import frogtongue
    plant = frogtongue.Plant.preset()          # "litoria-caerulea"
    result = plant.simulate(0.2)               # the preset's default open-loop strike
    result.gape_deg, result.tongue_tip_xy_m
"""

from __future__ import annotations

from . import units
from . import emg
from ._native import __version__ as _native_version
from . import metrics
from .errors import (FrogtongueError, InputError, InternalError, ParameterError, SimulationDiverged,
                     TrialFormatError)
from .plant import DEFAULT_FAMILY, FAMILIES, PRESETS, Plant, family_preset
from .result import SimulationResult
from .trial import Trial, load_trial, load_trials, write_trial
from .envs import register_envs as _register_envs

_register_envs()

__version__ = _native_version

__all__ = [
    "Plant",
    "PRESETS",
    "FAMILIES",
    "DEFAULT_FAMILY",
    "family_preset",
    "SimulationResult",
    "FrogtongueError",
    "ParameterError",
    "InputError",
    "SimulationDiverged",
    "InternalError",
    "units",
    "emg",
    "__version__",
    "Trial",
    "load_trial",
    "load_trials",
    "write_trial",
    "TrialFormatError",
    "metrics",
]
