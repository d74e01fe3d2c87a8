"""Gymnasium environments: ``gymnasium.make("hapticsim/PipeInsertion-v0", obs_mode=..., condition=...)``."""

from __future__ import annotations

import gymnasium as gym

from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion import PipeInsertionEnv
from hapticsim.envs.start_states import Start, sample_start

ENV_ID = "hapticsim/PipeInsertion-v0"


def register_envs() -> None:
    """Register hapticsim/PipeInsertion-v0 (idempotent; also Gymnasium's plugin entry point)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="hapticsim.envs.pipe_insertion:PipeInsertionEnv")


register_envs()

__all__ = ["ENV_ID", "EnvConfig", "PipeInsertionEnv", "Start", "register_envs", "sample_start"]
