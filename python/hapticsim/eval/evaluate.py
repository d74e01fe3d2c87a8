"""Policy evaluation as in the paper's Tables 2-5: randomized trials per start-state condition.

:func:`evaluate_policy` runs ``trials`` episodes of one condition on the batched
:class:`~hapticsim.envs.vec_env.PipeInsertionVecEnv` with a ``policy_fn(obs_batch) -> actions`` and returns
an :class:`EvalResult`: the number of successes, the episode lengths (policy steps) of the successful
trials, their mean and the standard error of that mean (sample std, ddof=1, / sqrt(n)).

Trial ``k`` (0-based) is the episode that starts from ``reset(seed=seed + k)``, so a result does not
depend on ``num_envs``: trials run in waves of ``num_envs`` environments, each wave seeded with
``seed + first_trial``; an environment that finished its trial keeps stepping (auto-reset) until the wave
is done, and those extra steps are ignored. A stochastic policy (``policy_fn.deterministic`` false, as a
:class:`LoadedPolicy` that samples) is called as ``policy_fn(obs, noise)`` with standard-normal noise
drawn for trial ``k`` from its own generator ``numpy.random.default_rng((seed, k))``, so a stochastic
result does not depend on ``num_envs`` either.

Action selection follows ML-Agents: its policies sample their Gaussian unless ``--deterministic`` /
``network_settings.deterministic`` (the Python side, "``dist.mean`` for continuous action space") or a
behaviour's ``DeterministicInference`` (Unity's inference) is set, all false by default. :func:`load_policy`
therefore samples by default and reads ``deterministic`` from the run's configuration (its checkpoint
manifest) when there is one; ``deterministic=True`` takes the Gaussian's mean.

:func:`load_policy` loads the policy of an SB3 ``PPO``/:class:`~hapticsim.il.trainer.GuidedPPO` zip (or a run
directory holding one) without unpickling anything (:func:`hapticsim.il.artifacts.load_model`), and the
observation normaliser statistics saved next to it (:class:`~hapticsim.il.artifacts.ObsRMS`: ``obs_rms.npz``,
or training's ``final_vecnormalize.npz``/``vecnormalize.npz``);
no file means no normalisation.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, cast

import numpy as np

from hapticsim import _core
from hapticsim.envs.config import DISTANCE_OBS, OBS_MODES, EnvConfig
from hapticsim.envs.start_states import normalize_condition
from hapticsim.errors import ArtifactError, UsageError
from hapticsim.il.artifacts import (
    OBS_RMS_FILE,
    OBS_RMS_FILES,
    ObsRMS,
    find_model,
    load_model,
    load_obs_rms,
    run_deterministic,
)
from hapticsim.il.env_factory_6d import Task6DConfig

__all__ = ["OBS_DIM_TO_LAYOUT", "OBS_RMS_FILE", "OBS_RMS_FILES", "EvalResult", "LoadedPolicy", "ObsRMS", "PolicyFn",
           "SamplingPolicyFn", "evaluate_policy", "find_model", "load_model", "load_obs_rms", "load_policy",
           "run_deterministic"]


class PolicyFn(Protocol):
    """A deterministic policy: ``policy_fn(obs)`` maps a (num_envs, obs_dim) observation batch to (num_envs, 3)
    actions. A plain function is one; so is an object whose ``deterministic`` attribute is true."""

    def __call__(self, obs: np.ndarray, /) -> np.ndarray: ...


class SamplingPolicyFn(Protocol):
    """A policy that samples: ``deterministic`` is false and ``policy_fn(obs, noise)`` also gets a
    (num_envs, 3) standard-normal noise batch, drawn by the caller (one generator per trial), that it turns
    into its sample (:class:`LoadedPolicy`: ``mean + std * noise``)."""

    deterministic: bool

    def __call__(self, obs: np.ndarray, noise: np.ndarray, /) -> np.ndarray: ...

# observation length -> (obs_mode, distance_obs), from the core (the six lengths are distinct: tested)
OBS_DIM_TO_LAYOUT = {int(_core.observation_dim(OBS_MODES[m], DISTANCE_OBS[d])): (m, d)
                     for m in OBS_MODES for d in DISTANCE_OBS}


# --------------------------------------------------------------------------------------------- results
@dataclass
class EvalResult:
    condition: str | int
    trials: int
    successes: int
    lengths_success: list[int] = field(default_factory=list)
    mean_length: float = math.nan
    stderr_length: float = math.nan

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else math.nan

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @staticmethod
    def from_lengths(condition: str | int, trials: int, lengths_success: list[int]) -> EvalResult:
        """Build a result from the successful trials' lengths (mean; stderr = std(ddof=1)/sqrt(n))."""
        lengths = [int(v) for v in lengths_success]
        n = len(lengths)
        mean = float(np.mean(lengths)) if n else math.nan
        stderr = float(np.std(lengths, ddof=1) / math.sqrt(n)) if n > 1 else (0.0 if n == 1 else math.nan)
        return EvalResult(condition=condition, trials=int(trials), successes=n, lengths_success=lengths,
                          mean_length=mean, stderr_length=stderr)


# ------------------------------------------------------------------------------------------ evaluation
def evaluate_policy(policy_fn: PolicyFn | SamplingPolicyFn, env_config: EnvConfig | Task6DConfig | None = None,
                    condition: str | int = 1, trials: int = 100, seed: int = 0, num_envs: int = 10,
                    num_threads: int = 1, env_hook: Callable[[Any], None] | None = None) -> EvalResult:
    """Run ``trials`` episodes of ``condition`` with ``policy_fn`` and count successes.

    ``policy_fn`` gets the (num_envs, obs_dim) float32 observation batch and returns (num_envs, 3) actions;
    when ``policy_fn.deterministic`` is false it also gets a (num_envs, 3) standard-normal noise batch
    (module docstring: one generator per trial).
    ``env_hook``, if given, is called once with the :class:`PipeInsertionVecEnv` before the first step
    (for policies that need the environment itself, e.g. a privileged scripted controller in tests).
    """
    from hapticsim.il.env_factory_6d import make_vec_env

    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise UsageError(f"trials: expected an integer >= 1, got {trials!r}")
    if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
        raise UsageError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
    base = env_config if env_config is not None else EnvConfig()
    config = dataclasses.replace(base, condition=normalize_condition(condition))
    n = min(num_envs, trials)
    venv = make_vec_env(n, config, num_threads=num_threads)  # either task (hapticsim.il.env_factory_6d)
    if env_hook is not None:
        env_hook(venv)
    stochastic = not getattr(policy_fn, "deterministic", True)
    if stochastic and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise UsageError(f"seed: a sampling policy needs an integer seed >= 0, got {seed!r}")
    act_shape = venv.action_space.shape
    assert act_shape is not None
    act_dim = int(np.prod(act_shape))
    lengths_success: list[int] = []
    try:
        for first in range(0, trials, n):
            active = min(n, trials - first)
            venv.seed(seed + first)
            obs = np.asarray(venv.reset())
            rngs = [np.random.default_rng((seed, first + i)) for i in range(n)] if stochastic else []
            running = np.zeros(n, dtype=bool)
            running[:active] = True
            steps = np.zeros(n, dtype=np.int64)
            while running.any():
                if stochastic:
                    noise = np.stack([g.standard_normal(act_dim) for g in rngs])
                    raw = cast(SamplingPolicyFn, policy_fn)(obs, noise)
                else:
                    raw = cast(PolicyFn, policy_fn)(obs)
                actions = np.asarray(raw, dtype=np.float64).reshape(n, -1)
                next_obs, _, dones, infos = venv.step(actions)
                obs = np.asarray(next_obs)
                steps[running] += 1
                for i in np.flatnonzero(running & dones):
                    running[i] = False
                    if infos[i]["is_success"]:
                        lengths_success.append(int(steps[i]))
    finally:
        venv.close()
    return EvalResult.from_lengths(config.condition, trials, lengths_success)


# --------------------------------------------------------------------------------------------- loading
class LoadedPolicy:
    """``policy_fn(obs_batch[, noise]) -> actions``: normalise with ``obs_rms`` (if any), then the policy's
    Gaussian: its mean when ``deterministic``, else ``mean + std * noise`` (``noise``: standard normal, the
    shape of the actions), clipped to the action space as SB3's ``predict`` clips."""

    def __init__(self, model: Any, obs_rms: ObsRMS | None = None, path: Path | None = None,
                 deterministic: bool = True) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.path = path
        self.deterministic = bool(deterministic)
        self.obs_dim = int(np.prod(model.observation_space.shape))
        layout = OBS_DIM_TO_LAYOUT.get(self.obs_dim)
        self.obs_mode: str | None = layout[0] if layout else None
        self.distance_obs: str | None = layout[1] if layout else None

    def __call__(self, obs: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32)
        if self.obs_rms is not None:
            x = self.obs_rms.normalize(x)
        if self.deterministic:
            actions, _ = self.model.predict(x, deterministic=True)
            return np.asarray(actions)
        import torch

        if noise is None:
            raise ValueError("a sampling policy needs noise: standard normal, one row per observation")
        with torch.no_grad():
            dist = self.model.policy.get_distribution(self.model.policy.obs_to_tensor(x)[0]).distribution
            mean, std = dist.mean.cpu().numpy(), dist.stddev.cpu().numpy()
        noise = np.asarray(noise, dtype=np.float64)
        if noise.shape != mean.shape:
            raise ValueError(f"noise: expected {mean.shape}, got {noise.shape}")
        space = self.model.action_space
        sampled: np.ndarray = np.clip(mean + std * noise, space.low, space.high)
        return sampled


def load_policy(run_dir_or_model_path: str | os.PathLike[str], device: str = "cpu",
                deterministic: bool | None = None) -> LoadedPolicy:
    """A policy_fn from a model zip or run directory, with ``obs_rms.npz`` next to the zip (or in the run
    directory) applied; no file = no normalisation. ``deterministic``: None (the default) follows the
    run's ``network_settings.deterministic`` (ML-Agents' default false: sample), True takes the mean."""
    model_path = find_model(run_dir_or_model_path)
    model = load_model(model_path, device=device)
    model.policy.set_training_mode(False)
    rms = load_obs_rms(model_path.parent)
    if rms is None and Path(run_dir_or_model_path).is_dir():
        rms = load_obs_rms(run_dir_or_model_path)
    if rms is not None and rms.mean.shape != model.observation_space.shape:
        raise ArtifactError(f"{model_path.parent}: normaliser statistics of shape {rms.mean.shape}, the model "
                            f"{model_path.name} expects {model.observation_space.shape}")
    if deterministic is None:
        deterministic = bool(run_deterministic(model_path))
    return LoadedPolicy(model, rms, model_path, deterministic=deterministic)
