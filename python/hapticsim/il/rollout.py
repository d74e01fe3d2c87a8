"""The rollout side of :class:`~hapticsim.il.guided_ppo.GuidedPPO`: the per-signal rollout buffer, GAE(lambda)
with ML-Agents' ``time_horizon`` trajectory cuts, and the recording proxy of the environment.

Part of :mod:`hapticsim.il.trainer` (its module docstring describes the whole trainer).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecNormalize, unwrap_vec_normalize

__all__ = ["BatchRunningMeanStd", "MultiSignalRolloutBuffer", "MultiSignalRolloutBufferSamples", "RolloutRecorder",
           "TrainingVecNormalize", "check_time_horizon", "gae", "trajectory_cuts"]


class BatchRunningMeanStd(RunningMeanStd):
    """SB3's ``RunningMeanStd`` whose ``update`` computes a float32 (N, D) batch's mean and variance with the
    ufunc calls ``np.mean`` and ``np.var`` make (numpy's ``_methods._mean`` and ``_var``: sums over the rows,
    division by the ``intp`` count into the float32 result, squared deviations from the kept-dims mean), so
    the same bits, without their Python layers (about half of the normaliser's cost per vector step); then
    SB3's ``update_from_moments``. Anything else goes to SB3's ``update``."""

    def update(self, arr: np.ndarray) -> None:
        if not (type(arr) is np.ndarray and arr.ndim == 2 and arr.dtype == np.float32 and arr.shape[0] > 0):
            super().update(arr)
            return
        count = np.intp(arr.shape[0])
        mean = np.add.reduce(arr, axis=0, keepdims=True)  # np.mean's sums and division (np.var's centre too)
        np.true_divide(mean, count, out=mean, casting="unsafe")
        dev = arr - mean
        np.multiply(dev, dev, out=dev)
        var = np.add.reduce(dev, axis=0)
        np.true_divide(var, count, out=var, casting="unsafe")
        self.update_from_moments(mean[0], var, arr.shape[0])


class TrainingVecNormalize(VecNormalize):
    """SB3's ``VecNormalize`` with less work per step, the same observations and statistics.

    ``normalize_obs`` skips the defensive deep copy of an array (the normalisation builds a new array
    anyway); with ``norm_reward=False`` the discounted-return statistics (``returns``, ``ret_rms``), which
    only reward normalisation reads, are not updated: they keep their initial values; the observation
    statistics are a :class:`BatchRunningMeanStd` (the same values as SB3's). Everything else is SB3's code.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        old: Any = self.obs_rms
        if type(old) is RunningMeanStd:  # Box observations (a dict of them otherwise: left as SB3 builds it)
            rms = BatchRunningMeanStd(shape=old.mean.shape)
            rms.mean, rms.var, rms.count = old.mean, old.var, old.count
            self.obs_rms = rms  # type: ignore[assignment]  # as SB3 assigns it (declared from its dict branch)

    def normalize_obs(self, obs: Any) -> Any:
        if self.norm_obs and isinstance(obs, np.ndarray) and isinstance(self.obs_rms, RunningMeanStd):
            return self._normalize_obs(obs, self.obs_rms).astype(np.float32)
        return super().normalize_obs(obs)

    def _update_reward(self, reward: np.ndarray) -> None:
        if self.norm_reward:
            super()._update_reward(reward)


class MultiSignalRolloutBufferSamples(NamedTuple):
    observations: torch.Tensor
    actions: torch.Tensor
    old_values: torch.Tensor
    old_log_prob: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    raw_observations: np.ndarray  # numpy: for the GAIL discriminator
    old_signal_values: torch.Tensor  # (B, K)
    signal_returns: torch.Tensor  # (B, K)


class MultiSignalRolloutBuffer(RolloutBuffer):
    """SB3 ``RolloutBuffer`` plus per-signal arrays, filled by :meth:`GuidedPPO.collect_rollouts`.

    Before :meth:`get` (shape (n_steps, n_envs, ...)): ``raw_observations``; ``signal_rewards`` (the rewards
    given to GAE, truncation bootstrap included), ``signal_raw_rewards`` (without it), ``signal_values``,
    ``signal_advantages``, ``signal_returns`` (n_steps, n_envs, K); ``signal_last_values`` (n_envs, K) and
    ``last_dones`` (n_envs,) for the final bootstrap; ``truncations``: (step, env, terminal_obs) tuples.
    ``advantages``, ``returns``, ``values`` and ``rewards`` hold the sums over the signals.
    """

    def __init__(self, *args: Any, n_signals: int = 1, **kwargs: Any) -> None:
        self.n_signals = int(n_signals)
        super().__init__(*args, **kwargs)

    def reset(self) -> None:
        super().reset()
        t, e, k = self.buffer_size, self.n_envs, self.n_signals
        self.raw_observations = np.zeros_like(self.observations)
        self.signal_rewards = np.zeros((t, e, k), dtype=np.float32)
        self.signal_raw_rewards = np.zeros((t, e, k), dtype=np.float32)
        self.signal_values = np.zeros((t, e, k), dtype=np.float32)
        self.signal_advantages = np.zeros((t, e, k), dtype=np.float32)
        self.signal_returns = np.zeros((t, e, k), dtype=np.float32)
        self.signal_last_values = np.zeros((e, k), dtype=np.float32)
        self.last_dones = np.zeros(e, dtype=np.float32)
        self.truncations: list[tuple[int, int, np.ndarray]] = []

    def get(self, batch_size: int | None = None) -> Any:
        if not self.generator_ready:
            for name in ("raw_observations", "signal_values", "signal_returns"):
                self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
        yield from super().get(batch_size)

    # SB3's fields first, so positional use is unchanged (a NamedTuple cannot subclass RolloutBufferSamples)
    def _get_samples(self, batch_inds: np.ndarray,  # type: ignore[override]
                     env: Any = None) -> MultiSignalRolloutBufferSamples:
        base = super()._get_samples(batch_inds, env)
        return MultiSignalRolloutBufferSamples(
            *base, raw_observations=self.raw_observations[batch_inds],
            old_signal_values=self.to_torch(self.signal_values[batch_inds]),
            signal_returns=self.to_torch(self.signal_returns[batch_inds]))


def check_time_horizon(time_horizon: Any) -> None:
    if isinstance(time_horizon, bool) or not isinstance(time_horizon, int) or time_horizon < 1:
        raise ValueError(f"time_horizon: expected an integer >= 1, got {time_horizon!r}")


def trajectory_cuts(episode_starts: np.ndarray, steps: np.ndarray, time_horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """ML-Agents' ``time_horizon`` trajectories: ``cuts[t, e] = 1`` where environment ``e``'s trajectory ends
    after step ``t`` because it holds ``time_horizon`` steps (``AgentProcessor``: emitted at
    ``time_horizon`` steps or at the episode's end). ``steps`` (E,) is each environment's trajectory length
    before the rollout; returns ``(cuts (T, E) float32, steps after the rollout)``. An episode start
    (``episode_starts[t, e]``) begins a new trajectory."""
    check_time_horizon(time_horizon)
    count = np.asarray(steps, dtype=np.int64).copy()
    cuts = np.zeros(episode_starts.shape, dtype=np.float32)
    for t in range(episode_starts.shape[0]):
        count[episode_starts[t] > 0] = 0
        count += 1
        full = count >= time_horizon
        cuts[t] = full
        count[full] = 0
    return cuts, count


def gae(rewards: np.ndarray, values: np.ndarray, episode_starts: np.ndarray, last_values: np.ndarray,
        last_dones: np.ndarray, gamma: float, gae_lambda: float, cuts: np.ndarray | None = None) -> np.ndarray:
    """GAE(lambda) advantages of one reward signal, SB3's convention (shapes (T, E); last_* (E,)).

    ``cuts`` (T, E): 1 where a trajectory ends after step t without the episode ending
    (:func:`trajectory_cuts`): that step's advantage is its TD error bootstrapped with the next value, and
    the recursion does not reach back across the cut."""
    t_len = rewards.shape[0]
    adv = np.zeros_like(rewards, dtype=np.float32)
    last = np.zeros(rewards.shape[1], dtype=np.float32)
    for t in reversed(range(t_len)):
        if t == t_len - 1:
            non_terminal = 1.0 - last_dones.astype(np.float32)
            next_values = last_values
        else:
            non_terminal = 1.0 - episode_starts[t + 1]
            next_values = values[t + 1]
        delta = rewards[t] + gamma * next_values * non_terminal - values[t]
        keep = non_terminal if cuts is None else non_terminal * (1.0 - cuts[t])
        last = delta + gamma * gae_lambda * keep * last
        adv[t] = last
    return adv


class RolloutRecorder:
    """Duck-typed VecEnv proxy for SB3's ``collect_rollouts``: records what the buffer does not keep."""

    def __init__(self, env: VecEnv) -> None:
        self.env = env
        self.num_envs = env.num_envs
        self.vec_normalize: VecNormalize | None = unwrap_vec_normalize(env)
        self.rewards: list[np.ndarray] = []
        self.raw_obs: list[np.ndarray] = []
        self.dones: list[np.ndarray] = []
        self.truncations: list[tuple[int, int, np.ndarray]] = []

    def step(self, actions: np.ndarray) -> Any:
        if self.vec_normalize is not None:  # get_original_obs() without its deep copy: one copy, here
            self.raw_obs.append(np.array(self.vec_normalize.old_obs, dtype=np.float32))
        obs, rewards, dones, infos = self.env.step(actions)
        t = len(self.rewards)
        self.rewards.append(np.asarray(rewards, dtype=np.float32).copy())
        self.dones.append(np.asarray(dones, dtype=np.float32).copy())
        for i, done in enumerate(dones):
            term = infos[i].get("terminal_observation")
            if done and term is not None and infos[i].get("TimeLimit.truncated", False):
                self.truncations.append((t, i, np.asarray(term).copy()))
        return obs, rewards, dones, infos
