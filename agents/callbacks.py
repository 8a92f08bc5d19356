"""SB3 callbacks named in the RL-Zoo configs (``callback:`` entries), for ``rl_zoo3.train`` and us.

``agents/configs/*.yml`` carry the policy's initial action as RL Zoo's own ``callback`` entry::

    callback:
      - agents.callbacks.InitialAction: {action: [0.0, -1.0, -1.0]}

so ``python -m rl_zoo3.train --conf-file agents/configs/ppo.yml`` (run from the repository root,
where ``agents`` imports) starts from the same action as ``agents.train``, which reads the entry
itself (``agents.train._env_extras``).
"""

from __future__ import annotations

from typing import Sequence

from stable_baselines3.common.callbacks import BaseCallback

from .train import set_initial_action

__all__ = ["InitialAction"]


class InitialAction(BaseCallback):
    """Apply :func:`agents.train.set_initial_action` when training starts.

    :func:`agents.train.train` applies it right after building the model instead; nothing
    touches the weights in between, so both start from the same policy.
    """

    def __init__(self, action: Sequence[float], verbose: int = 0) -> None:
        super().__init__(verbose)
        self.action = [float(v) for v in action]
        if not all(-1.0 <= v <= 1.0 for v in self.action):
            raise ValueError(f"action_init: every entry must be in [-1, 1], got {self.action}")

    def _on_training_start(self) -> None:
        if self.model.num_timesteps == 0:  # a fresh model, not a continued run
            set_initial_action(self.model, self.action)

    def _on_step(self) -> bool:
        return True
