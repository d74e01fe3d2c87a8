"""PPO with GAIL and behavioural cloning, Unity ML-Agents semantics, on stable-baselines3 2.9.

:class:`GuidedPPO` extends :class:`stable_baselines3.PPO` at its hooks (no fork):

* **reward signals** (ML-Agents ``reward_signals``): ``extrinsic`` (environment reward x ``strength``, the
  algorithm's ``gamma``) and optionally ``gail`` (:class:`~hapticsim.il.gail.GAILRewardSignal`, its reward
  already includes its ``strength``, its own ``gamma``). As in ML-Agents' ``TorchPPOOptimizer`` each signal
  has its **own value head** (:class:`MultiHeadActorCriticPolicy`, one ``value_net`` column per signal), its
  own discounted returns and GAE(lambda) advantages with its own gamma; the PPO advantage is the **sum** of
  the per-signal advantages and the value loss the **sum** of the per-signal value losses. This is exact for
  unequal gammas (no single-head approximation).
* :meth:`GuidedPPO.collect_rollouts` calls SB3's collection through a recording proxy of the environment
  (raw rewards, truncations with their terminal observations, and, below a ``VecNormalize``, the raw
  observations), then recomputes: per-signal rewards, per-signal values of the buffer's observations with
  the current policy (the policy does not change during collection, so these are the values collection
  saw), the bootstrap values of the last observations, and per-signal GAE with SB3's episode-start
  handling. Truncated episodes (``TimeLimit.truncated``) are bootstrapped as SB3 does, per signal:
  ``r_k += gamma_k * V_k(terminal_obs)``. ML-Agents' ``time_horizon``: each environment's experience is
  cut into trajectories of at most ``time_horizon`` steps (counted from the episode's start, across
  rollouts, as ML-Agents' ``AgentProcessor`` does) and GAE does not look past a trajectory's end, which is
  bootstrapped with the value of the next observation (:func:`trajectory_cuts`, ``gae(cuts=...)``).
* :meth:`GuidedPPO.train` is its own loop over ``rollout_buffer.get(batch_size)``: clipped surrogate on the
  summed advantages normalised per minibatch, entropy bonus (ML-Agents ``beta``, decayed as ML-Agents'
  ``beta_schedule``), value loss summed over the signals (clipping optional via ``clip_range_vf``), and
  after each minibatch's optimiser step ONE discriminator step
  (:meth:`~hapticsim.il.gail.GAILRewardSignal.update_from_policy_batch`, equal-size expert batch). After
  the PPO epochs of each update :meth:`hapticsim.il.bc.BehavioralCloning.update` runs (when configured).
* Without GAIL the policy has one value head, the extrinsic reward is the environment reward x strength,
  and the update is SB3's PPO update (with ``max_grad_norm`` as given).

Input normalisation (ML-Agents ``network_settings.normalize``): :func:`make_guided_ppo` wraps the
environment in SB3's ``VecNormalize(norm_obs=True, norm_reward=False, clip_obs=5)`` (ML-Agents' normaliser
clamps to +-5); BC gets ``VecNormalize.normalize_obs`` as ``obs_transform`` (demonstrations are raw), and
the GAIL discriminator sees *raw* observations (taken from ``VecNormalize.get_original_obs`` during
collection) since it has its own normaliser, as in ML-Agents.

Differences from ML-Agents: a rollout's end (``n_steps`` per environment) also ends every trajectory,
bootstrapped, as in SB3; ML-Agents carries a trajectory over into the next buffer. The count carries over
here too, so the other cuts fall where ML-Agents' do. GAIL's ``ignore_done`` is not supported (False,
ML-Agents' current default); gradients are not clipped unless ``max_grad_norm`` is given (ML-Agents does
not clip); learning rate, epsilon and beta decay linearly over the ``learn`` call's ``total_timesteps``
(SB3 progress; pass ``max_steps`` to match ML-Agents) to 0, 0.1 and 1e-5 (ML-Agents' ``DecayedValue``
floors).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecEnv, VecNormalize, unwrap_vec_normalize
from torch import nn

from hapticsim.il.bc import BehavioralCloning
from hapticsim.il.config import GAILSettings, TrainerSettings
from hapticsim.il.gail import GAILRewardSignal


class LinearDecay:
    """SB3 schedule ``end + (start - end) * progress_remaining`` (picklable); constant when ``start == end``."""

    def __init__(self, start: float, end: float) -> None:
        self.start, self.end = float(start), float(end)

    def __call__(self, progress_remaining: float) -> float:
        return self.end + (self.start - self.end) * float(progress_remaining)

    def __repr__(self) -> str:
        return f"LinearDecay({self.start}, {self.end})"


# ------------------------------------------------------------------------------------------------- policy
class MultiHeadActorCriticPolicy(ActorCriticPolicy):
    """SB3 ``ActorCriticPolicy`` whose ``value_net`` outputs ``n_value_heads`` columns (one per reward signal).

    ``forward``, ``predict_values`` and ``evaluate_actions`` return the *sum* of the heads (one column, so
    SB3's own code paths keep working); :meth:`all_values` and :meth:`evaluate_actions_all` return all
    columns. With ``n_value_heads=1`` it is exactly SB3's policy.
    """

    def __init__(self, *args: Any, n_value_heads: int = 1, **kwargs: Any) -> None:
        if n_value_heads < 1:
            raise ValueError("n_value_heads must be >= 1")
        self.n_value_heads = int(n_value_heads)
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        if self.n_value_heads == 1:
            return
        self.value_net = nn.Linear(self.mlp_extractor.latent_dim_vf, self.n_value_heads)
        if self.ortho_init:
            self.value_net.apply(lambda m: self.init_weights(m, gain=1.0))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["n_value_heads"] = self.n_value_heads
        return data

    def all_values(self, obs: torch.Tensor) -> torch.Tensor:
        """Per-signal values, shape (N, n_value_heads)."""
        return ActorCriticPolicy.predict_values(self, obs)

    def evaluate_actions_all(self, obs: torch.Tensor, actions: torch.Tensor
                             ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """``evaluate_actions`` with per-signal values (N, n_value_heads)."""
        return ActorCriticPolicy.evaluate_actions(self, obs, actions)

    def forward(self, obs: torch.Tensor, deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        actions, values, log_prob = super().forward(obs, deterministic)
        return actions, values.sum(dim=-1, keepdim=True), log_prob

    def predict_values(self, obs: Any) -> torch.Tensor:
        return super().predict_values(obs).sum(dim=-1, keepdim=True)

    def evaluate_actions(self, obs: Any, actions: torch.Tensor
                         ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        values, log_prob, entropy = super().evaluate_actions(obs, actions)
        return values.sum(dim=-1, keepdim=True), log_prob, entropy


# ------------------------------------------------------------------------------------------------- buffer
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

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> MultiSignalRolloutBufferSamples:
        base = super()._get_samples(batch_inds, env)
        return MultiSignalRolloutBufferSamples(
            *base, raw_observations=self.raw_observations[batch_inds],
            old_signal_values=self.to_torch(self.signal_values[batch_inds]),
            signal_returns=self.to_torch(self.signal_returns[batch_inds]))


def _check_time_horizon(time_horizon: Any) -> None:
    if isinstance(time_horizon, bool) or not isinstance(time_horizon, int) or time_horizon < 1:
        raise ValueError(f"time_horizon: expected an integer >= 1, got {time_horizon!r}")


def trajectory_cuts(episode_starts: np.ndarray, steps: np.ndarray, time_horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """ML-Agents' ``time_horizon`` trajectories: ``cuts[t, e] = 1`` where environment ``e``'s trajectory ends
    after step ``t`` because it holds ``time_horizon`` steps (``AgentProcessor``: emitted at
    ``time_horizon`` steps or at the episode's end). ``steps`` (E,) is each environment's trajectory length
    before the rollout; returns ``(cuts (T, E) float32, steps after the rollout)``. An episode start
    (``episode_starts[t, e]``) begins a new trajectory."""
    _check_time_horizon(time_horizon)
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


class _RolloutRecorder:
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
        if self.vec_normalize is not None:
            self.raw_obs.append(np.asarray(self.vec_normalize.get_original_obs(), dtype=np.float32).copy())
        obs, rewards, dones, infos = self.env.step(actions)
        t = len(self.rewards)
        self.rewards.append(np.asarray(rewards, dtype=np.float32).copy())
        self.dones.append(np.asarray(dones, dtype=np.float32).copy())
        for i, done in enumerate(dones):
            term = infos[i].get("terminal_observation")
            if done and term is not None and infos[i].get("TimeLimit.truncated", False):
                self.truncations.append((t, i, np.asarray(term).copy()))
        return obs, rewards, dones, infos


# ------------------------------------------------------------------------------------------------- algorithm
class GuidedPPO(PPO):
    """PPO + GAIL + BC with ML-Agents semantics (see the module docstring).

    Args (besides :class:`stable_baselines3.PPO`'s; ``policy`` defaults to
    :class:`MultiHeadActorCriticPolicy`, ``max_grad_norm`` to None = no clipping):
        extrinsic_strength: the extrinsic signal's ``strength`` (its gamma is ``gamma``).
        gail: a :class:`GAILRewardSignal` (its ``gamma`` and ``strength`` are used), or None.
        bc_demos: (observations, actions) for behavioural cloning (raw when the env has a VecNormalize),
            or None for no BC.
        bc_kwargs: further :class:`BehavioralCloning` arguments (strength, steps, samples_per_update,
            num_epoch, batch_size, seed).
        ent_coef_final: beta at the end of training (linear decay; None: constant ``ent_coef``).
        time_horizon: ML-Agents' ``time_horizon`` (trajectory length for GAE; None: the whole rollout).
    """

    def __init__(self, policy: Any = MultiHeadActorCriticPolicy, env: Any = None, *,
                 extrinsic_strength: float = 1.0, gail: GAILRewardSignal | None = None,
                 bc_demos: tuple[np.ndarray, np.ndarray] | None = None, bc_kwargs: dict[str, Any] | None = None,
                 ent_coef_final: float | None = None, max_grad_norm: float | None = None,
                 time_horizon: int | None = None, policy_kwargs: dict[str, Any] | None = None,
                 **kwargs: Any) -> None:
        if time_horizon is not None:
            _check_time_horizon(time_horizon)
        self.time_horizon = time_horizon
        self._trajectory_steps: np.ndarray | None = None  # per environment, across rollouts
        self.extrinsic_strength = float(extrinsic_strength)
        self.gail = gail
        n_signals = 1 + (gail is not None)
        self.signal_names = ["extrinsic"] + (["gail"] if gail is not None else [])
        policy_kwargs = dict(policy_kwargs or {})
        if isinstance(policy, type) and issubclass(policy, MultiHeadActorCriticPolicy):
            policy_kwargs["n_value_heads"] = n_signals
        elif n_signals > 1:
            raise TypeError("GAIL needs a MultiHeadActorCriticPolicy (one value head per reward signal)")
        if "rollout_buffer_class" in kwargs:
            raise TypeError("GuidedPPO uses its own MultiSignalRolloutBuffer")
        self._ent_coef_final = ent_coef_final
        super().__init__(policy, env, policy_kwargs=policy_kwargs,
                         max_grad_norm=np.inf if max_grad_norm is None else max_grad_norm,
                         rollout_buffer_class=MultiSignalRolloutBuffer,
                         rollout_buffer_kwargs={"n_signals": n_signals}, **kwargs)
        start = float(self.ent_coef)
        self.ent_coef_schedule = LinearDecay(start, start if ent_coef_final is None else ent_coef_final)
        self.bc: BehavioralCloning | None = None
        if bc_demos is not None:
            vec_norm = unwrap_vec_normalize(self.env) if self.env is not None else None
            self.bc = BehavioralCloning(
                self.policy, bc_demos[0], bc_demos[1], ppo_learning_rate=float(self.lr_schedule(1.0)),
                ppo_num_epoch=self.n_epochs, ppo_batch_size=self.batch_size,
                obs_transform=vec_norm.normalize_obs if vec_norm is not None else None, **(bc_kwargs or {}))

    def pretrain_bc(self, updates: int) -> dict[str, float]:
        """DIL initialisation before the first rollout: seed the observation normaliser (when the env has a
        VecNormalize) with the demonstrations' statistics, then run ``updates`` BC updates at BC's initial
        learning rate. Returns the last update's statistics (``loss`` ...) plus ``updates``.

        The normaliser is seeded first because BC trains on normalised demonstrations: against the
        normaliser's blank start (mean 0, variance 1) the cloned policy would see other inputs as soon as
        the first rollout updates the statistics. Columns constant in the demonstrations keep variance 1.
        """
        if self.bc is None:
            raise ValueError("pretrain_bc: this model has no behavioural cloning (no demonstrations)")
        if isinstance(updates, bool) or not isinstance(updates, int) or updates < 0:
            raise ValueError(f"updates: expected an integer >= 0, got {updates!r}")
        if self.num_timesteps != 0:
            raise ValueError(f"pretrain_bc: only before training (the model has {self.num_timesteps} steps)")
        vec_norm = unwrap_vec_normalize(self.env) if self.env is not None else None
        if vec_norm is not None and vec_norm.norm_obs and updates > 0:
            demo = self.bc.demo_obs.astype(np.float64)
            var = demo.var(axis=0)
            vec_norm.obs_rms.mean = demo.mean(axis=0)
            vec_norm.obs_rms.var = np.where(var > 0.0, var, 1.0)
            vec_norm.obs_rms.count = float(demo.shape[0])
        stats: dict[str, float] = {"loss": float("nan")}
        for _ in range(updates):
            stats = self.bc.update(0)  # at environment step 0: BC's initial rate
        return {**stats, "updates": float(updates)}

    @property
    def gammas(self) -> list[float]:
        """Discount per reward signal, in ``signal_names`` order."""
        return [float(self.gamma)] + ([self.gail.gamma] if self.gail is not None else [])

    # ------------------------------------------------------------------------------------- rollouts
    def _values(self, obs: np.ndarray) -> np.ndarray:
        flat = obs.reshape(-1, *self.observation_space.shape)
        with torch.no_grad():
            obs_t = self.policy.obs_to_tensor(flat)[0]
            if isinstance(self.policy, MultiHeadActorCriticPolicy):
                v = self.policy.all_values(obs_t)
            else:
                v = self.policy.predict_values(obs_t)
        return v.cpu().numpy().astype(np.float32).reshape(*obs.shape[:-len(self.observation_space.shape)], -1)

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer,
                         n_rollout_steps: int) -> bool:
        recorder = _RolloutRecorder(env)
        if not super().collect_rollouts(recorder, callback, rollout_buffer, n_rollout_steps):  # type: ignore[arg-type]
            return False
        assert isinstance(rollout_buffer, MultiSignalRolloutBuffer)
        self._recompute_advantages(rollout_buffer, recorder)
        return True

    def _recompute_advantages(self, buf: MultiSignalRolloutBuffer, rec: _RolloutRecorder) -> None:
        t_len = buf.buffer_size
        assert len(rec.rewards) == t_len, "the rollout buffer and the recorded steps disagree"
        buf.raw_observations[...] = np.stack(rec.raw_obs) if rec.raw_obs else buf.observations
        raw = np.zeros((t_len, buf.n_envs, buf.n_signals), dtype=np.float32)
        raw[..., 0] = self.extrinsic_strength * np.stack(rec.rewards)
        if self.gail is not None:
            acts = buf.actions if self.gail.use_actions else None
            raw[..., 1] = self.gail.reward(buf.raw_observations, acts)
        buf.signal_raw_rewards[...] = raw
        values = self._values(buf.observations)
        gammas = np.asarray(self.gammas, dtype=np.float32)
        rewards = raw.copy()
        for t, i, term in rec.truncations:
            rewards[t, i] += gammas * self._values(term[None])[0]
        buf.truncations = rec.truncations
        buf.signal_rewards[...] = rewards
        buf.signal_values[...] = values
        assert self._last_obs is not None and self._last_episode_starts is not None
        buf.signal_last_values[...] = self._values(np.asarray(self._last_obs))
        buf.last_dones[...] = np.asarray(self._last_episode_starts, dtype=np.float32)
        cuts = None
        if self.time_horizon is not None:
            steps = self._trajectory_steps
            if steps is None or steps.shape != (buf.n_envs,):
                steps = np.zeros(buf.n_envs, dtype=np.int64)
            cuts, self._trajectory_steps = trajectory_cuts(buf.episode_starts, steps, self.time_horizon)
        for k, gamma in enumerate(self.gammas):
            buf.signal_advantages[..., k] = gae(rewards[..., k], values[..., k], buf.episode_starts,
                                                buf.signal_last_values[:, k], buf.last_dones, gamma, self.gae_lambda,
                                                cuts)
        buf.signal_returns[...] = buf.signal_advantages + values
        buf.advantages[...] = buf.signal_advantages.sum(-1)
        buf.returns[...] = buf.signal_returns.sum(-1)
        buf.values[...] = values.sum(-1)
        buf.rewards[...] = rewards.sum(-1)
        for k, name in enumerate(self.signal_names):
            self.logger.record(f"rewards/{name}_mean", float(raw[..., k].mean()))
            self.logger.record(f"rewards/{name}_value_estimate", float(values[..., k].mean()))

    # ------------------------------------------------------------------------------------- update
    def train(self) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        progress = self._current_progress_remaining
        clip_range = float(self.clip_range(progress))  # type: ignore[operator]
        clip_range_vf = None if self.clip_range_vf is None else float(self.clip_range_vf(progress))  # type: ignore[operator]
        ent_coef = float(self.ent_coef_schedule(progress))
        multi = isinstance(self.policy, MultiHeadActorCriticPolicy)
        stats: dict[str, list[float]] = {}

        def add(name: str, value: float) -> None:
            stats.setdefault(name, []).append(float(value))

        stop = False
        for _ in range(self.n_epochs):
            for batch in self.rollout_buffer.get(self.batch_size):
                actions = batch.actions
                if isinstance(self.action_space, spaces.Discrete):
                    actions = actions.long().flatten()
                if multi:
                    values, log_prob, entropy = self.policy.evaluate_actions_all(batch.observations, actions)
                    old_values, returns = batch.old_signal_values, batch.signal_returns
                else:
                    values, log_prob, entropy = self.policy.evaluate_actions(batch.observations, actions)
                    old_values, returns = batch.old_values[:, None], batch.returns[:, None]
                adv = batch.advantages
                if self.normalize_advantage and adv.numel() > 1:
                    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                log_ratio = log_prob - batch.old_log_prob
                ratio = torch.exp(log_ratio)
                surrogate = torch.min(adv * ratio, adv * torch.clamp(ratio, 1.0 - clip_range, 1.0 + clip_range))
                policy_loss = -surrogate.mean()
                if clip_range_vf is not None:
                    values = old_values + torch.clamp(values - old_values, -clip_range_vf, clip_range_vf)
                per_signal = ((returns - values) ** 2).mean(dim=0)  # (K,)
                value_loss = per_signal.sum()
                entropy_loss = -torch.mean(-log_prob) if entropy is None else -torch.mean(entropy)
                loss = policy_loss + ent_coef * entropy_loss + self.vf_coef * value_loss
                with torch.no_grad():
                    approx_kl = float(torch.mean(ratio - 1.0 - log_ratio).item())
                add("policy_gradient_loss", policy_loss.item())
                add("value_loss", value_loss.item())
                for k, name in enumerate(self.signal_names):
                    add(f"value_loss_{name}", per_signal[k].item())
                add("entropy_loss", entropy_loss.item())
                add("clip_fraction", torch.mean((torch.abs(ratio - 1.0) > clip_range).float()).item())
                add("approx_kl", approx_kl)
                if self.target_kl is not None and approx_kl > 1.5 * self.target_kl:
                    stop = True
                    break
                self.policy.optimizer.zero_grad()
                loss.backward()
                if np.isfinite(self.max_grad_norm):
                    torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
                add("loss", loss.item())
                if self.gail is not None:
                    acts = batch.actions.cpu().numpy() if self.gail.use_actions else None
                    for key, value in self.gail.update_from_policy_batch(batch.raw_observations, acts).items():
                        add(f"gail/{key}", value)
            self._n_updates += 1
            if stop:
                break

        if self.bc is not None:
            bc_stats = self.bc.update(self.num_timesteps)
            for key in ("loss", "learning_rate"):
                self.logger.record(f"bc/{key}", bc_stats[key])

        buf = self.rollout_buffer
        var = np.var(buf.returns)
        explained = float("nan") if var == 0 else float(1.0 - np.var(buf.returns - buf.values) / var)
        for name, values_ in stats.items():
            prefix = "" if name.startswith("gail/") else "train/"
            self.logger.record(prefix + name, float(np.mean(values_)))
        self.logger.record("train/explained_variance", explained)
        self.logger.record("train/clip_range", clip_range)
        self.logger.record("train/ent_coef", ent_coef)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", torch.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")


# ------------------------------------------------------------------------------------------------- factory
def make_guided_ppo(env: VecEnv, trainer_settings: TrainerSettings, demo_obs: np.ndarray | None,
                    demo_actions: np.ndarray | None, seed: int, use_gail: bool = True, use_bc: bool = True,
                    device: str = "cpu", **ppo_kwargs: Any) -> GuidedPPO:
    """A :class:`GuidedPPO` from ML-Agents trainer settings.

    Mapping: ``batch_size`` -> batch_size; ``buffer_size`` -> ``n_steps * n_envs`` (``n_steps = buffer_size
    // n_envs``, at least 1); ``num_epoch`` -> n_epochs; ``learning_rate`` + ``learning_rate_schedule``
    (linear: to 0; constant), ``epsilon`` (+ ``epsilon_schedule``, linear to 0.1) -> clip_range; ``lambd``
    -> gae_lambda; ``beta`` (+ ``beta_schedule``, linear to 1e-5) -> ent_coef; ``network_settings``
    hidden_units x num_layers -> separate actor and critic MLPs with Swish (SiLU) activations;
    ``normalize`` -> ``VecNormalize(norm_obs=True, norm_reward=False, clip_obs=5)`` around ``env`` (unless
    it already has one); ``reward_signals.extrinsic`` gamma/strength (absent: strength 0);
    ``reward_signals.gail`` (when ``use_gail``) -> :class:`GAILRewardSignal` (its ``network_settings``:
    hidden_units, num_layers, normalize); ``behavioral_cloning`` (when ``use_bc``) ->
    :class:`BehavioralCloning`; ``time_horizon`` -> ``time_horizon``. With both off (the baselines) this is
    plain PPO with one value head. ``ppo_kwargs`` override the resulting PPO arguments.
    """
    hp = trainer_settings.hyperparameters
    net = trainer_settings.network_settings
    if net.normalize and unwrap_vec_normalize(env) is None:
        env = VecNormalize(env, norm_obs=True, norm_reward=False, clip_obs=5.0)
    n_envs = env.num_envs
    n_steps = max(1, hp.buffer_size // n_envs)

    def schedule(value: float, end: float, name: str | None) -> float | LinearDecay:
        kind = name or hp.learning_rate_schedule
        return LinearDecay(value, end) if kind == "linear" else value

    signals = trainer_settings.reward_signals
    extrinsic = signals.get("extrinsic")
    gamma = extrinsic.gamma if extrinsic is not None else 0.99
    strength = extrinsic.strength if extrinsic is not None else 0.0
    gail_settings = signals.get("gail")
    gail = None
    if use_gail and gail_settings is not None:
        assert isinstance(gail_settings, GAILSettings)
        if demo_obs is None:
            raise ValueError("GAIL needs demonstrations (demo_obs, demo_actions)")
        obs_dim = int(np.prod(env.observation_space.shape))
        act_dim = int(np.prod(env.action_space.shape))
        gail = GAILRewardSignal(obs_dim, act_dim, np.asarray(demo_obs), None if demo_actions is None
                                else np.asarray(demo_actions), use_actions=gail_settings.use_actions,
                                hidden_units=gail_settings.network_settings.hidden_units,
                                num_layers=gail_settings.network_settings.num_layers,
                                normalize=gail_settings.network_settings.normalize,
                                learning_rate=gail_settings.learning_rate, strength=gail_settings.strength,
                                gamma=gail_settings.gamma, seed=seed, device=device)
    bc_demos = None
    bc_kwargs: dict[str, Any] = {}
    bc_settings = trainer_settings.behavioral_cloning
    if use_bc and bc_settings is not None:
        if demo_obs is None or demo_actions is None:
            raise ValueError("behavioural cloning needs demonstrations (demo_obs, demo_actions)")
        bc_demos = (np.asarray(demo_obs), np.asarray(demo_actions))
        bc_kwargs = {"strength": bc_settings.strength, "steps": bc_settings.steps,
                     "samples_per_update": bc_settings.samples_per_update, "num_epoch": bc_settings.num_epoch,
                     "batch_size": bc_settings.batch_size, "seed": seed}
    beta_linear = (hp.beta_schedule or hp.learning_rate_schedule) == "linear"
    arch = [net.hidden_units] * net.num_layers
    kwargs: dict[str, Any] = {
        "n_steps": n_steps, "batch_size": hp.batch_size, "n_epochs": hp.num_epoch,
        "learning_rate": schedule(hp.learning_rate, 0.0, hp.learning_rate_schedule),
        "clip_range": schedule(hp.epsilon, 0.1, hp.epsilon_schedule), "gae_lambda": hp.lambd,
        "ent_coef": hp.beta, "ent_coef_final": 1e-5 if beta_linear else None, "gamma": gamma, "vf_coef": 0.5,
        "policy_kwargs": {"net_arch": {"pi": arch, "vf": arch}, "activation_fn": nn.SiLU},
        "seed": seed, "device": device, "verbose": 0, "time_horizon": trainer_settings.time_horizon,
    }
    kwargs.update(ppo_kwargs)
    return GuidedPPO(MultiHeadActorCriticPolicy, env, extrinsic_strength=strength, gail=gail, bc_demos=bc_demos,
                     bc_kwargs=bc_kwargs, **kwargs)
