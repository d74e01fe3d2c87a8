"""Gymnasium environments: ``gymnasium.make("hapticsim/PipeInsertion-v0", obs_mode=..., condition=...)``, and the
6-DOF task ``gymnasium.make("hapticsim/PipeInsertion6D-v0", condition=...)`` (a tilting pipe, issue 13 §4).
Their batched SB3 VecEnvs: :mod:`hapticsim.envs.vec_env` and :mod:`hapticsim.envs.vec_env_6d` (not imported
here: they import SB3).

``import hapticsim`` (or ``import hapticsim.envs``) registers the id; without the import, Gymnasium's own
form ``gymnasium.make("hapticsim.envs:hapticsim/PipeInsertion-v0")`` imports this module first.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import WrapperSpec

from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion import PipeInsertionEnv
from hapticsim.envs.pipe_insertion_6d import Env6DConfig, PipeInsertion6DEnv
from hapticsim.envs.start_states import Start, sample_start

ENV_ID = "hapticsim/PipeInsertion-v0"
ENV_ID_6D = "hapticsim/PipeInsertion6D-v0"


class EpisodeLimitSync(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray], gym.utils.RecordConstructorArgs):
    """Gives ``gym.make(ENV_ID, max_episode_steps=N)``'s N to the environment itself.

    Gymnasium takes ``max_episode_steps`` out of ``make``'s keywords for its ``TimeLimit`` wrapper, so the
    environment would never see it: it would still truncate at its own ``EnvConfig.max_episode_steps`` and
    normalise Eq. 11 by that MaxStep. The registration applies this pass-through wrapper after the
    ``TimeLimit``; it sets the environment's episode length (truncation and MaxStep) to the ``TimeLimit``'s.
    Without ``max_episode_steps`` (or with -1) there is no ``TimeLimit`` and the configuration's value holds.
    """

    def __init__(self, env: gym.Env[np.ndarray, np.ndarray]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        spec = env.spec
        limit = spec.max_episode_steps if spec is not None else None
        base: Any = env.unwrapped
        if (limit is not None and isinstance(base, (PipeInsertionEnv, PipeInsertion6DEnv))
                and limit != base.config.max_episode_steps):
            base.set_max_episode_steps(limit)


def register_envs() -> None:
    """Register hapticsim/PipeInsertion-v0 and hapticsim/PipeInsertion6D-v0 (idempotent; runs on ``import hapticsim``).

    Registered without a ``max_episode_steps`` of its own: the environment truncates its episodes itself
    (``EnvConfig.max_episode_steps``, 1000 by default), and :class:`EpisodeLimitSync` hands it the value of
    ``gym.make(..., max_episode_steps=N)``."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="hapticsim.envs.pipe_insertion:PipeInsertionEnv", max_episode_steps=None,
                     additional_wrappers=(WrapperSpec("EpisodeLimitSync", "hapticsim.envs:EpisodeLimitSync", {}),))
    if ENV_ID_6D not in gym.registry:
        gym.register(id=ENV_ID_6D, entry_point="hapticsim.envs.pipe_insertion_6d:PipeInsertion6DEnv",
                     max_episode_steps=None,
                     additional_wrappers=(WrapperSpec("EpisodeLimitSync", "hapticsim.envs:EpisodeLimitSync", {}),))


register_envs()

__all__ = ["ENV_ID", "ENV_ID_6D", "Env6DConfig", "EnvConfig", "EpisodeLimitSync", "PipeInsertion6DEnv",
           "PipeInsertionEnv", "Start", "register_envs", "sample_start"]
