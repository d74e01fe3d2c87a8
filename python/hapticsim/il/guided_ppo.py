"""The algorithm: :class:`GuidedPPO`, PPO + GAIL + BC with ML-Agents semantics on stable-baselines3.

Part of :mod:`hapticsim.il.trainer` (its module docstring describes the whole trainer).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, unwrap_vec_normalize

from hapticsim.il.bc import BehavioralCloning
from hapticsim.il.gail import GAILRewardSignal
from hapticsim.il.optim import fused_adam_step
from hapticsim.il.policy import (
    MlpLayers,
    MultiHeadActorCriticPolicy,
    UncheckedDiagGaussianDistribution,
    mlp_actor_layers,
    mlp_backward,
    mlp_critic_layers,
    mlp_forward,
)
from hapticsim.il.rollout import MultiSignalRolloutBuffer, RolloutRecorder, check_time_horizon, gae, trajectory_cuts

__all__ = ["GuidedPPO", "LinearDecay", "ppo_minibatch_gradients"]

_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # as torch's Normal writes it


class LinearDecay:
    """SB3 schedule ``end + (start - end) * progress_remaining`` (picklable); constant when ``start == end``."""

    def __init__(self, start: float, end: float) -> None:
        self.start, self.end = float(start), float(end)

    def __call__(self, progress_remaining: float) -> float:
        return self.end + (self.start - self.end) * float(progress_remaining)

    def __repr__(self) -> str:
        return f"LinearDecay({self.start}, {self.end})"


@torch.no_grad()
def ppo_minibatch_gradients(actor: MlpLayers, critic: MlpLayers, log_std: torch.nn.Parameter, obs: torch.Tensor,
                            actions: torch.Tensor, old_log_prob: torch.Tensor, advantages: torch.Tensor,
                            returns: torch.Tensor, clip_range: float, ent_coef: float, vf_coef: float
                            ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One PPO minibatch's loss (SB3's ``PPO.train``: clipped surrogate, per-signal squared value errors
    summed, entropy bonus; ``advantages`` already normalised, no value clipping) for a Gaussian policy with
    plain MLP actor and critic, and its gradients written out by hand into the parameters' ``.grad``
    (replaced). Returns (loss, statistics row ``[policy_loss, value_loss, *per-signal value losses,
    entropy_loss, clip_fraction, approx_kl]``, approx_kl), all detached.

    The same arithmetic as building the loss with SB3's ``evaluate_actions`` and calling ``backward()``,
    operation for operation where it matters, so that the gradients come out bit for bit as autograd's
    (``tests/py/test_il_trainer.py`` compares a short run with the autograd trainer): with
    ``r = exp(log_prob - old)`` the surrogate's derivative is ``adv`` where the unclipped term is the
    smaller, ``adv`` inside the clip range only where the clipped one is, half of each on a tie
    (``torch.min``'s rule); ``d log_prob / d mean = (a - mean) / var``; ``log_std``'s gradient sums the
    entropy's, the log-probability's ``-log std`` and its variance term's in autograd's order.
    """
    n = obs.shape[0]
    x = obs.float()
    mean, actor_cache = mlp_forward(actor, x)
    values, critic_cache = mlp_forward(critic, x)  # (B, K)
    std = torch.ones_like(mean) * log_std.exp()
    var = std**2
    diff = actions - mean
    log_scale = std.log()
    log_prob = (-(diff**2) / (2 * var) - log_scale - _LOG_SQRT_2PI).sum(dim=1)
    entropy = (0.5 + 0.5 * math.log(2 * math.pi) + log_scale).sum(dim=1)
    log_ratio = log_prob - old_log_prob
    ratio = torch.exp(log_ratio)
    clipped = torch.clamp(ratio, 1.0 - clip_range, 1.0 + clip_range)
    plain_term, clipped_term = advantages * ratio, advantages * clipped
    surrogate = torch.min(plain_term, clipped_term)
    policy_loss = -surrogate.mean()
    per_signal = ((returns - values) ** 2).mean(dim=0)
    value_loss = per_signal.sum()
    entropy_loss = -torch.mean(entropy)
    loss = policy_loss + ent_coef * entropy_loss + vf_coef * value_loss
    # d loss / d ratio through torch.min (ties: half to each) and the clamp (its mask, bounds included)
    inside = (ratio >= 1.0 - clip_range) & (ratio <= 1.0 + clip_range)
    to_plain = torch.where(plain_term < clipped_term, 1.0, torch.where(plain_term == clipped_term, 0.5, 0.0))
    d_ratio = advantages * (to_plain + (1.0 - to_plain) * inside) * (-1.0 / n)
    d_log_prob = (d_ratio * ratio).unsqueeze(1)
    # the log-probability's backward as autograd runs it (same operations, same order: the same bits):
    # -(a - mean)^2 / (2 var) to the mean; d loss / d std accumulated as autograd does (the entropy's log,
    # log_prob's log, then its variance term), then through std = ones * exp(log_std)
    g = d_log_prob.expand_as(mean)
    t1, t2 = -(diff**2), 2 * var
    grad_mean = -((-(g / t2)) * (2.0 * diff))
    from_entropy = (torch.tensor(-ent_coef, dtype=mean.dtype, device=mean.device) / n).expand_as(mean) / std
    grad_std = (from_entropy + (-g) / std) + ((-g) * ((t1 / t2) / t2)) * 2 * (2.0 * std)
    log_std.grad = (grad_std * torch.ones_like(mean)).sum(0) * log_std.exp()
    mlp_backward(actor, actor_cache, grad_mean)
    vf = torch.tensor(vf_coef, dtype=values.dtype, device=values.device)
    mlp_backward(critic, critic_cache, -((vf / n).expand_as(values) * (2.0 * (returns - values))))
    approx_kl = torch.mean(ratio - 1.0 - log_ratio)
    row = torch.cat([torch.stack([policy_loss, value_loss]), per_signal,
                     torch.stack([entropy_loss, torch.mean((torch.abs(ratio - 1.0) > clip_range).float()),
                                  approx_kl])])
    return loss, row, approx_kl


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

    Speed (issue 15; what is computed is unchanged, ``tests/py/test_il_trainer.py`` compares a short run with
    the straightforward trainer): the policy's optimiser is Adam's fused implementation (SB3's default
    Adam and eps otherwise; unless ``policy_kwargs`` names an optimiser), stepped by
    :func:`~hapticsim.il.optim.fused_adam_step`; collection runs the actor alone
    (:meth:`MultiHeadActorCriticPolicy.actions_only`: the values SB3 would store are recomputed in one
    batch afterwards); for plain MLP actor and critic (the trainer's policy) each minibatch's loss and
    gradients are written out by hand (:func:`ppo_minibatch_gradients`, bit for bit autograd's) instead of
    building and walking a graph; the minibatch statistics are read back once per update.
    """

    def __init__(self, policy: Any = MultiHeadActorCriticPolicy, env: Any = None, *,
                 extrinsic_strength: float = 1.0, gail: GAILRewardSignal | None = None,
                 bc_demos: tuple[np.ndarray, np.ndarray] | None = None, bc_kwargs: dict[str, Any] | None = None,
                 ent_coef_final: float | None = None, max_grad_norm: float | None = None,
                 time_horizon: int | None = None, policy_kwargs: dict[str, Any] | None = None,
                 **kwargs: Any) -> None:
        if time_horizon is not None:
            check_time_horizon(time_horizon)
        self.time_horizon = time_horizon
        self._trajectory_steps: np.ndarray | None = None  # per environment, across rollouts
        self.extrinsic_strength = float(extrinsic_strength)
        self.gail = gail
        n_signals = 1 + (gail is not None)
        self.signal_names = ["extrinsic"] + (["gail"] if gail is not None else [])
        policy_kwargs = dict(policy_kwargs or {})
        # Adam's fused kernel (one operation for all parameters instead of SB3's single-tensor loop, with
        # SB3's eps): the same update, rounded differently (~1e-7); only where SB3's default Adam is used
        self._fused_adam = policy_kwargs.get("optimizer_class", torch.optim.Adam) is torch.optim.Adam and \
            "optimizer_kwargs" not in policy_kwargs
        if self._fused_adam:
            policy_kwargs["optimizer_kwargs"] = {"eps": 1e-5, "fused": True}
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
                obs_transform=cast(Callable[[np.ndarray], np.ndarray], vec_norm.normalize_obs) if vec_norm is not None
                else None, **(bc_kwargs or {}))

    def set_parameters(self, *args: Any, **kwargs: Any) -> None:
        super().set_parameters(*args, **kwargs)
        if self._fused_adam:  # an optimiser state saved with another Adam implementation carries its flags
            for group in self.policy.optimizer.param_groups:
                group["fused"], group["foreach"] = True, None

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
            rms = vec_norm.obs_rms
            assert isinstance(rms, RunningMeanStd), "Box observations: one normaliser"
            rms.mean = demo.mean(axis=0)
            rms.var = np.where(var > 0.0, var, 1.0)
            rms.count = float(demo.shape[0])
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
        shape = self.observation_space.shape
        assert shape is not None, "GuidedPPO needs a Box observation space"
        flat = obs.reshape(-1, *shape)
        with torch.no_grad():
            obs_t = self.policy.obs_to_tensor(flat)[0]
            assert isinstance(obs_t, torch.Tensor)
            if isinstance(self.policy, MultiHeadActorCriticPolicy):
                v = self.policy.all_values(obs_t)
            else:
                v = self.policy.predict_values(obs_t)
        return v.cpu().numpy().astype(np.float32).reshape(*obs.shape[:-len(shape)], -1)

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer,
                         n_rollout_steps: int) -> bool:
        recorder = RolloutRecorder(env)
        # the per-step values SB3 stores are replaced by _recompute_advantages' batched ones: the actor alone
        if isinstance(self.policy, MultiHeadActorCriticPolicy):
            with self.policy.actions_only():
                complete = super().collect_rollouts(recorder, callback, rollout_buffer,  # type: ignore[arg-type]
                                                    n_rollout_steps)
        else:
            complete = super().collect_rollouts(recorder, callback, rollout_buffer, n_rollout_steps)  # type: ignore[arg-type]
        if not complete:
            return False
        assert isinstance(rollout_buffer, MultiSignalRolloutBuffer)
        self._recompute_advantages(rollout_buffer, recorder)
        return True

    def _recompute_advantages(self, buf: MultiSignalRolloutBuffer, rec: RolloutRecorder) -> None:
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
    def _by_hand_layers(self, clip_range_vf: float | None
                        ) -> tuple[MlpLayers, MlpLayers, torch.nn.Parameter] | None:
        """(actor, critic, log_std) when the minibatch step can use :func:`ppo_minibatch_gradients`: a
        :class:`MultiHeadActorCriticPolicy` with the unchecked Gaussian, plain MLP actor and critic on Box
        observations and actions, no value clipping; None (autograd, SB3's ``evaluate_actions``) otherwise."""
        policy = self.policy
        if not isinstance(policy, MultiHeadActorCriticPolicy) or clip_range_vf is not None or \
                type(policy.action_dist) is not UncheckedDiagGaussianDistribution or \
                not isinstance(self.action_space, spaces.Box):
            return None
        actor, critic = mlp_actor_layers(policy), mlp_critic_layers(policy)
        if actor is None or critic is None:
            return None
        return actor, critic, policy.log_std

    def _step_policy(self, params: list[torch.nn.Parameter]) -> None:
        """The optimiser step on the gradients in ``.grad`` (clipped to ``max_grad_norm`` when finite)."""
        if np.isfinite(self.max_grad_norm):
            torch.nn.utils.clip_grad_norm_(params, self.max_grad_norm)
        fused_adam_step(self.policy.optimizer)  # optimizer.step() unless fused Adam

    def _update_gail(self, batch: Any, add: Callable[[str, float], None]) -> None:
        """The discriminator's step on this minibatch (ML-Agents: the reward signals update once per
        minibatch)."""
        if self.gail is not None:
            acts = batch.actions.cpu().numpy() if self.gail.use_actions else None
            for key, value in self.gail.update_from_policy_batch(batch.raw_observations, acts).items():
                add(f"gail/{key}", value)

    def train(self) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        progress = self._current_progress_remaining
        clip_range = float(self.clip_range(progress))  # type: ignore[operator]
        clip_range_vf = None if self.clip_range_vf is None else float(self.clip_range_vf(progress))  # type: ignore[operator]
        ent_coef = float(self.ent_coef_schedule(progress))
        multi = self.policy if isinstance(self.policy, MultiHeadActorCriticPolicy) else None
        buf = self.rollout_buffer
        assert isinstance(buf, MultiSignalRolloutBuffer)
        stats: dict[str, list[float]] = {}

        def add(name: str, value: float) -> None:
            stats.setdefault(name, []).append(float(value))

        # per-minibatch statistics as tensors, read back once after the epochs
        names = ["policy_gradient_loss", "value_loss", *(f"value_loss_{n}" for n in self.signal_names),
                 "entropy_loss", "clip_fraction", "approx_kl"]
        rows: list[torch.Tensor] = []
        losses: list[torch.Tensor] = []
        params = list(self.policy.parameters())
        by_hand = self._by_hand_layers(clip_range_vf)
        stop = False
        for _ in range(self.n_epochs):
            for batch in buf.get(self.batch_size):
                if by_hand is not None:
                    adv = batch.advantages
                    if self.normalize_advantage and adv.numel() > 1:
                        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                    loss, row, approx_kl_t = ppo_minibatch_gradients(
                        *by_hand, batch.observations, batch.actions, batch.old_log_prob, adv, batch.signal_returns,
                        clip_range, ent_coef, self.vf_coef)
                    rows.append(row)
                    if self.target_kl is not None and float(approx_kl_t.item()) > 1.5 * self.target_kl:
                        stop = True
                        break
                    self._step_policy(params)
                    losses.append(loss)
                    self._update_gail(batch, add)
                    continue
                actions = batch.actions
                if isinstance(self.action_space, spaces.Discrete):
                    actions = actions.long().flatten()
                if multi is not None:
                    values, log_prob, entropy = multi.evaluate_actions_all(batch.observations, actions)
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
                    approx_kl_t = torch.mean(ratio - 1.0 - log_ratio)
                    rows.append(torch.cat([torch.stack([policy_loss, value_loss]), per_signal,
                                           torch.stack([entropy_loss,
                                                        torch.mean((torch.abs(ratio - 1.0) > clip_range).float()),
                                                        approx_kl_t])]).detach())
                if self.target_kl is not None and float(approx_kl_t.item()) > 1.5 * self.target_kl:
                    stop = True
                    break
                for param in params:  # zero_grad(set_to_none=True) without its overhead
                    param.grad = None
                loss.backward()
                self._step_policy(params)
                losses.append(loss.detach())
                self._update_gail(batch, add)
            self._n_updates += 1
            if stop:
                break
        ppo_stats: dict[str, list[float]] = {}
        if rows:  # float64 means of the float32 values, as np.mean of the per-minibatch floats
            for name, mean in zip(names, torch.stack(rows).double().mean(dim=0).tolist(), strict=True):
                ppo_stats[name] = [mean]
        if losses:
            ppo_stats["loss"] = [float(torch.stack(losses).double().mean().item())]
        stats = {**ppo_stats, **stats}

        if self.bc is not None:
            bc_stats = self.bc.update(self.num_timesteps)
            for key in ("loss", "learning_rate"):
                self.logger.record(f"bc/{key}", bc_stats[key])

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
