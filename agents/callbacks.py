"""SB3 callbacks named in the RL-Zoo configs (``callback:`` entries), for ``rl_zoo3.train`` and us.

``agents/configs/*.yml`` carry the policy's initial action as RL Zoo's own ``callback`` entry::

    callback:
      - agents.callbacks.InitialAction: {action: [0.0, -1.0, -1.0]}

so ``python -m rl_zoo3.train --conf-file agents/configs/ppo.yml`` (run from the repository root,
where ``agents`` imports) starts from the same action as ``agents.train``, which reads the entry
itself (``agents.train._env_extras``).
"""

from __future__ import annotations

import math
import pathlib
from typing import Sequence

from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from .train import set_initial_action

__all__ = ["EvalEachTrial", "InitialAction", "LogStdSchedule", "PolicyAverage", "SaveBestPolicy"]


def _progress(model) -> float:
    """The fraction of the run's timesteps done, in [0, 1]."""
    total = max(int(getattr(model, "_total_timesteps", 0)), 1)
    return min(max(model.num_timesteps / total, 0.0), 1.0)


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


class LogStdSchedule(BaseCallback):
    """Anneal a Gaussian policy's state-independent log std linearly from ``start`` to ``end``.

    PPO's ``log_std`` is a trained parameter, but on TongueTrack it hardly moves: the exploration
    noise stays near its initial value over a run (``train/std`` in ``progress.csv``). This
    callback takes ``log_std`` out of the optimization and sets it before every rollout to
    ``start + (end - start) * f``, ``f`` the fraction of the run's timesteps done (0 at the first
    rollout, clipped at 1), to test whether less noise late in training lets PPO learn the last
    millimetres (measured: it does not, docs/policies.md). Deterministic evaluation (the mean
    action) does not read it.
    """

    def __init__(self, start: float, end: float, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.start, self.end = float(start), float(end)
        self.kwargs = {"start": self.start, "end": self.end}  # recorded in train.json
        if not (math.isfinite(self.start) and math.isfinite(self.end)):
            raise ValueError(f"LogStdSchedule: start and end must be finite, got {start!r}, {end!r}")

    def _log_std(self):
        log_std = getattr(self.model.policy, "log_std", None)
        if log_std is None or getattr(self.model, "use_sde", False):
            raise ValueError("LogStdSchedule: needs a policy with a state-independent log_std (PPO/A2C without gSDE)")
        return log_std

    def value(self) -> float:
        """The log std for the next rollout."""
        return self.start + (self.end - self.start) * _progress(self.model)

    def _on_training_start(self) -> None:
        self._log_std().requires_grad_(False)

    def _on_rollout_start(self) -> None:
        import torch

        with torch.no_grad():
            self._log_std().fill_(self.value())

    def _on_step(self) -> bool:
        return True


class PolicyAverage(BaseCallback):
    """Finish training with an exponential moving average of the policy's parameters.

    After each update past ``start`` (a fraction of the run's timesteps) every parameter of the
    policy (actor and critic) is averaged into ``avg = decay * avg + (1 - decay) * param``; when
    training ends the averages replace the parameters, so the saved model is the average of the
    last updates (an effective window of about 1 / (1 - decay) of them) rather than the last one.
    Floating-point buffers follow the same rule; the optimizer state is left as it is.
    """

    def __init__(self, start: float = 0.5, decay: float = 0.9, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.start, self.decay = float(start), float(decay)
        if not 0.0 <= self.start < 1.0:
            raise ValueError(f"PolicyAverage: start must be in [0, 1), got {start!r}")
        if not 0.0 <= self.decay < 1.0:
            raise ValueError(f"PolicyAverage: decay must be in [0, 1), got {decay!r}")
        self.kwargs = {"start": self.start, "decay": self.decay}  # recorded in train.json
        self.averaged = 0  # updates averaged so far
        self._avg = None

    def _accumulate(self) -> None:
        import torch

        if _progress(self.model) <= self.start:
            return
        state = self.model.policy.state_dict()
        with torch.no_grad():
            if self._avg is None:
                self._avg = {k: v.detach().clone() for k, v in state.items()}
            else:
                for k, v in state.items():
                    if v.is_floating_point():
                        self._avg[k].mul_(self.decay).add_(v.detach(), alpha=1.0 - self.decay)
        self.averaged += 1

    def _on_rollout_start(self) -> None:  # the policy has just been updated (not before the first rollout)
        if self.model.num_timesteps > 0:
            self._accumulate()

    def _on_training_end(self) -> None:
        self._accumulate()  # the last update
        if self._avg is not None:
            self.model.policy.load_state_dict(self._avg)

    def _on_step(self) -> bool:
        return True


class SaveBestPolicy(BaseCallback):
    """An ``EvalCallback``'s ``callback_on_new_best``: save the new best policy as a folder that
    :class:`agents.train.LoadedPolicy` (and so ``agents.evaluate``) loads like a run's own.

    SB3's ``best_model_save_path`` writes ``best_model.zip`` alone, but a policy trained under
    ``VecNormalize`` acts on observations normalized by the statistics of its own time, which
    keep moving after it was saved. This writes ``folder/model.zip`` with the training
    ``VecNormalize`` statistics of the same moment (``folder/vecnormalize.pkl``, when the env
    normalizes), and keeps the step count and evaluation return of each new best in
    :attr:`history` (``agents.train`` writes ``folder/train.json`` from it at the end).
    """

    def __init__(self, folder, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.folder = pathlib.Path(folder)
        #: ``(timesteps, mean evaluation return)`` of every new best, in order.
        self.history: list = []

    def _on_step(self) -> bool:
        self.folder.mkdir(parents=True, exist_ok=True)
        self.model.save(self.folder / "model.zip")
        norm = self.model.get_vec_normalize_env()
        if norm is not None:
            norm.save(str(self.folder / "vecnormalize.pkl"))
        self.history.append((int(self.model.num_timesteps), float(self.parent.best_mean_reward)))
        return True


class EvalEachTrial(EvalCallback):
    """SB3's ``EvalCallback`` on a tracking env of one env per trial: every evaluation plays each of
    ``trial_ids`` exactly once, env i trial i, all in one batch.

    A plain ``EvalCallback`` on a one-env TongueTrack draws the trial of each evaluation episode at
    random (with replacement: 24 episodes on 24 trials leave about a third of them out, and other
    ones at every evaluation). Here the evaluation is the same set every time. ``eval_env`` is the
    eval VecEnv (VecNormalize/VecMonitor/... over a :class:`frogtongue.sb3.FrogtongueSB3VecEnv` of
    ``len(trial_ids)`` envs); before each evaluation the trials are set as the innermost env's
    reset options (``{"trial": id}``), which SB3's ``evaluate_policy`` applies at its reset.
    """

    def __init__(self, eval_env, trial_ids: Sequence[str], **kwargs) -> None:
        trial_ids = list(trial_ids)
        if eval_env.num_envs != len(trial_ids):
            raise ValueError(f"EvalEachTrial: {len(trial_ids)} trials need as many envs, got {eval_env.num_envs}")
        super().__init__(eval_env, n_eval_episodes=len(trial_ids), **kwargs)
        self.trial_ids = trial_ids
        inner = eval_env
        while hasattr(inner, "venv"):
            inner = inner.venv
        self._inner = inner

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self._inner.set_options([{"trial": t} for t in self.trial_ids])
        return super()._on_step()
