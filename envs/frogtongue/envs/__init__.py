"""Gymnasium environments on the frogtongue plant (DESIGN §6).

``import frogtongue`` registers them (quietly, once):

* ``frogtongue/TongueTrack-v1`` — track a reference strike (:class:`TongueTrackEnv`);
* ``frogtongue/PreyStrike-v1`` — touch a prey at a random reachable point (:class:`PreyStrikeEnv`);

* ``frogtongue/PreyCapture-v0`` — catch a prey on the pad and bring it into the closed mouth
  (:class:`PreyCaptureEnv`);

all on the plant with a mouth (preset family ``litoria-caerulea``). The ``-v0`` ids are the same
tasks on the 2001 model (``mallett-2001``), kept so results made with them stay reproducible.

Each id's ``vector_entry_point`` is a native vector env (``gymnasium.make_vec(id, num_envs=N)``:
:class:`TongueTrackVectorEnv`, :class:`PreyStrikeVectorEnv`); ``frogtongue.sb3`` adapts the same
batch to stable-baselines3. ``docs/envs.md`` has the full description.
"""

from __future__ import annotations

from .prey_capture import PreyCaptureEnv
from .prey_strike import PreyStrikeEnv
from .tongue_track import TongueTrackEnv
from .vector import FrogtongueVectorEnv, PreyCaptureVectorEnv, PreyStrikeVectorEnv, TongueTrackVectorEnv

__all__ = ["TongueTrackEnv", "PreyStrikeEnv", "PreyCaptureEnv", "FrogtongueVectorEnv", "TongueTrackVectorEnv",
           "PreyStrikeVectorEnv", "PreyCaptureVectorEnv", "register_envs", "ENV_IDS"]

_TRACK = ("frogtongue.envs.tongue_track:TongueTrackEnv", "frogtongue.envs.vector:TongueTrackVectorEnv")
_PREY = ("frogtongue.envs.prey_strike:PreyStrikeEnv", "frogtongue.envs.vector:PreyStrikeVectorEnv")
_CAPTURE = ("frogtongue.envs.prey_capture:PreyCaptureEnv", "frogtongue.envs.vector:PreyCaptureVectorEnv")
#: id -> (entry point, vector entry point, plant family)
_REGISTRY = {
    "frogtongue/TongueTrack-v0": (*_TRACK, "mallett-2001"),
    "frogtongue/PreyStrike-v0": (*_PREY, "mallett-2001"),
    "frogtongue/TongueTrack-v1": (*_TRACK, "litoria-caerulea"),
    "frogtongue/PreyStrike-v1": (*_PREY, "litoria-caerulea"),
    "frogtongue/PreyCapture-v0": (*_CAPTURE, "litoria-caerulea"),
}
ENV_IDS = tuple(_REGISTRY)


def register_envs() -> None:
    """Register the environments with Gymnasium (idempotent, silent)."""
    import gymnasium

    for env_id, (entry, vector_entry, family) in _REGISTRY.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=entry, vector_entry_point=vector_entry,
                           kwargs={"plant_family": family})
