"""Behavioural cloning run inline with PPO, with Unity ML-Agents semantics (PyTorch, stable-baselines3).

Correspondence with ML-Agents (``mlagents/trainers/torch_entities/components/bc/module.py``, ``BCModule``):

=============================================  ===============================================================
ML-Agents                                      here
=============================================  ===============================================================
``BehavioralCloningSettings`` (strength,       constructor arguments of :class:`BehavioralCloning`
steps, samples_per_update, num_epoch,
batch_size)
``policy_learning_rate``, trainer's            ``ppo_learning_rate``, ``ppo_num_epoch``, ``ppo_batch_size``
``num_epoch`` / ``batch_size`` defaults
``Adam(policy.actor.parameters())`` with       :attr:`BehavioralCloning.optimizer` over :func:`actor_parameters`
lr = policy lr x strength                      (pi features extractor, ``mlp_extractor.policy_net``,
                                               ``action_net``, ``log_std``; never the value branch)
``DecayedValue(LINEAR, lr, 1e-10, steps)``     :meth:`BehavioralCloning.learning_rate_at`: linear to exactly 0
on ``policy.get_current_step()``               at ``steps`` on the ``current_env_step`` passed to ``update``;
                                               ``steps = 0`` keeps it constant (as ML-Agents)
``update()``: num_epoch x shuffled             :meth:`BehavioralCloning.update`
minibatches, ``samples_per_update = 0`` =
all demonstrations
continuous loss ``mse_loss(sampled action,     MSE between the reparameterised sample ``mu + sigma * xi`` of
expert action)``                               the SB3 Gaussian and the demonstration action
=============================================  ===============================================================

Where this differs from ML-Agents, and why:

* **learning-rate timing**: ML-Agents computes the decayed rate at the start of ``update`` but applies it
  only after the update's gradient steps, so each update runs with the previous update's rate. Here the
  rate for ``current_env_step`` is used for the update at that step (no one-update lag), it reaches exactly
  0 at ``steps`` (ML-Agents: 1e-10) and :meth:`update` is a no-op from then on (ML-Agents: once the rate is
  <= 1e-10).
* **samples_per_update smaller than the batch size**: ML-Agents computes ``samples_per_update //
  batch_size`` batches and treats 0 as "all demonstrations", so e.g. 20 samples with batch 128 clone on
  *everything*. Here the batch is shrunk to the sample count (one batch of 20). Otherwise the count per
  epoch is as ML-Agents: ``n = samples_per_update or N`` (at most N), batch ``min(batch_size, n)``,
  ``n // batch`` batches (a remainder is dropped), the demonstrations reshuffled every epoch.
* **action space**: ML-Agents' continuous policy acts in an unbounded space that the environment sees as
  ``clamp(a, -3, 3) / 3``, yet its BC compares the *raw* sample with the recorded action. SB3 Gaussian
  policies act in the unbounded space and SB3 clips to the Box bounds (no rescaling), so inside the bounds
  the raw and the environment action coincide. The default (``clip_actions=False``) compares the raw,
  unclipped sample, as ML-Agents' BC does, which keeps a gradient even when a sample overshoots;
  ``clip_actions=True`` clamps the sample to the action space's bounds first (zero gradient outside).
  Demonstration actions are used as recorded; they must be finite.
* **noise**: the reparameterised sample uses the module's own seeded ``torch.Generator`` (distributionally
  identical to ``Normal.rsample()``), so runs are reproducible and checkpointable without touching the
  global torch RNG.
* **observation normalisation**: ML-Agents' actor normalises inside the network. With SB3, normalisation
  usually lives outside the policy (``VecNormalize``); pass ``obs_transform`` (e.g.
  ``vec_normalize.normalize_obs``) and it is applied with the current statistics at update time, once per
  :meth:`~BehavioralCloning.update` to all demonstrations (it must act row by row and its statistics must
  not change during an update, as ``normalize_obs``'s do not: then this equals transforming each
  minibatch).

* Only ``DiagGaussianDistribution`` (continuous Box actions, no gSDE) is supported; no recurrent policies.

Speed (issue 15; the math is the one above): the demonstrations are converted to tensors once, each
update transforms them once and indexes minibatches with the permutation drawn from the same numpy
stream, the sample ``mu + exp(log_std) * xi`` is formed from the actor's mean without building a
``torch.distributions.Normal`` (SB3's ``get_distribution`` path is used when the policy overrides it), the
optimiser is Adam's fused implementation (one kernel for all parameters: it rounds differently from the
single-tensor loop, by about 1e-7 after a few updates, while ``foreach`` would be bit-identical but about
1.5x slower here), stepped by :func:`hapticsim.il.optim.fused_adam_step` (the same kernels without
``step()``'s Python bookkeeping), and the losses are read back once per update. For a plain MLP actor
(:func:`mlp_actor_layers`: SB3's ``MlpPolicy`` with SiLU, Tanh or ReLU, the trainer's policy) the
minibatch's gradients are written out by hand (:meth:`BehavioralCloning._mlp_gradients`: the forward pass,
then the chain rule with autograd's own activation kernels) instead of building and walking an autograd
graph, which on 32-sample minibatches costs more than the arithmetic. For such an actor on the CPU, with one
activation type and the fused Adam's state in place (from the second update on), a whole update's
minibatch steps run as one TorchScript call (:func:`_mlp_update_steps`: the same operations, Adam kernels
included, so the same bits as the step-by-step path, which ``use_scripted = False`` selects): the epochs'
permutations and the minibatches' noise are drawn first, in the same order from the same streams, and the
minibatches gathered in one indexing operation. ``tests/py/test_il_gail_bc.py`` checks the parameters against
the straightforward implementation (both paths) and the scripted update against the step-by-step one (bit for
bit).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy

from hapticsim.il.optim import fused_adam_state, fused_adam_step
from hapticsim.il.policy import (
    ACTIVATION_BACKWARD,
    activate,
    activate_backward,
    mlp_activation_code,
    mlp_actor_layers,
    torchscript,
)


def _mlp_update_steps(obs: torch.Tensor, target: torch.Tensor, xi: torch.Tensor, weights: list[torch.Tensor],
                      biases: list[torch.Tensor], log_std: torch.Tensor, activation: int, clip: bool,
                      low: torch.Tensor, high: torch.Tensor, exp_avgs: list[torch.Tensor],
                      exp_avg_sqs: list[torch.Tensor], steps: list[torch.Tensor], lr: float, beta1: float,
                      beta2: float, weight_decay: float, eps: float) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """A whole BC update's minibatch steps for a plain MLP actor, run as one TorchScript function
    (:func:`~hapticsim.il.policy.torchscript`): for each k, the minibatch ``obs[k]`` (already in the policy's
    space) with targets ``target[k]`` and noise ``xi[k]``, :meth:`BehavioralCloning._mlp_gradients`' forward
    pass, loss and chain rule (the same aten operations in the same order, so the same bits), then Adam's
    fused step with the kernels and arguments :func:`~hapticsim.il.optim.fused_adam_step` uses.
    ``weights``/``biases`` are the linear layers (the last is ``action_net``), the optimiser's parameters are
    ``[w0, b0, ..., w_last, b_last, log_std]`` in this order, ``activation`` an ``ACTIVATION_CODE``. Returns
    (the minibatch losses, the last minibatch's gradients in the parameters' order). Call under
    ``torch.no_grad()``.

    Why: each step is ~30 small tensor operations on 32-row tensors, whose Python dispatch cost more than
    their arithmetic; TorchScript runs the same operations from C++."""
    n_layers = len(weights)
    params: list[torch.Tensor] = []
    for i in range(n_layers):
        params.append(weights[i])
        params.append(biases[i])
    params.append(log_std)
    losses: list[torch.Tensor] = []
    grads: list[torch.Tensor] = []
    for k in range(obs.shape[0]):
        h = obs[k]
        inputs: list[torch.Tensor] = []
        pre: list[torch.Tensor] = []
        outs: list[torch.Tensor] = []
        for i in range(n_layers - 1):  # the hidden layers
            inputs.append(h)
            z = torch.nn.functional.linear(h, weights[i], biases[i])
            h = activate(z, activation)
            pre.append(z)
            outs.append(h)
        mean = torch.nn.functional.linear(h, weights[n_layers - 1], biases[n_layers - 1])
        std = log_std.exp()
        noise = xi[k]
        sampled = mean + std * noise
        inside = sampled
        if clip:
            inside = (sampled >= low) & (sampled <= high)  # clamp's gradient mask (bounds included)
            sampled = torch.clamp(sampled, low, high)
        t = target[k]
        diff = sampled - t
        losses.append(torch.nn.functional.mse_loss(sampled, t))
        grad = diff * (2.0 / diff.numel())  # d mean((s - a)^2) / d s
        if clip:
            grad = grad * inside
        grad_log_std = (grad * noise).sum(0) * std  # s = mean + exp(log_std) * xi
        reverse: list[torch.Tensor] = [grad.sum(0), grad.t().mm(h)]  # (bias, weight) gradients, head first
        upstream = grad.mm(weights[n_layers - 1])
        for i in range(n_layers - 2, -1, -1):
            dz = activate_backward(upstream, pre[i], outs[i], activation)
            reverse.append(dz.sum(0))
            reverse.append(dz.t().mm(inputs[i]))
            if i > 0:
                upstream = dz.mm(weights[i])
        grads = [reverse[len(reverse) - 1 - j] for j in range(len(reverse))]
        grads.append(grad_log_std)
        torch._foreach_add_(steps, 1)
        torch._fused_adam_(params, grads, exp_avgs, exp_avg_sqs, [], steps, amsgrad=False, lr=lr, beta1=beta1,
                           beta2=beta2, weight_decay=weight_decay, eps=eps, maximize=False, grad_scale=None,
                           found_inf=None)
    return torch.stack(losses), grads


def actor_parameters(policy: ActorCriticPolicy) -> list[torch.nn.Parameter]:
    """The parameters on the actor's path of an SB3 ``ActorCriticPolicy`` (ML-Agents ``policy.actor``).

    The policy's features extractor (``pi_features_extractor``; with ``share_features_extractor`` it is
    also the critic's, and empty for ``MlpPolicy``), ``mlp_extractor.policy_net``, ``action_net`` and
    ``log_std``. Never ``mlp_extractor.value_net`` nor ``value_net``.
    """
    modules: list[torch.nn.Module] = [policy.pi_features_extractor, policy.mlp_extractor.policy_net,
                                      policy.action_net]
    params: list[torch.nn.Parameter] = []
    seen: set[int] = set()
    for module in modules:
        for p in module.parameters():
            if id(p) not in seen:
                seen.add(id(p))
                params.append(p)
    log_std = getattr(policy, "log_std", None)
    if isinstance(log_std, torch.nn.Parameter) and id(log_std) not in seen:
        params.append(log_std)
    return params


class BehavioralCloning:
    """Inline behavioural cloning for an SB3 Gaussian ``ActorCriticPolicy`` (ML-Agents ``BCModule``).

    Call :meth:`update` after the PPO epochs of every update, with the trainer's environment-step count.

    Args:
        policy: the PPO policy (continuous ``Box`` actions, ``DiagGaussianDistribution``).
        demo_obs: demonstration observations, shape (N, *obs_shape), in the space the policy sees (or raw,
            with ``obs_transform``).
        demo_actions: demonstration actions, shape (N, action_dim).
        ppo_learning_rate: the PPO (initial) learning rate; BC's is this x ``strength``.
        strength: ML-Agents ``strength``.
        steps: environment steps over which the rate decays linearly to 0 (ML-Agents ``steps``; 0: constant).
        samples_per_update: demonstration samples per epoch (ML-Agents; 0: all).
        num_epoch: epochs per update (ML-Agents; None: ``ppo_num_epoch``).
        batch_size: minibatch size (ML-Agents; None: ``ppo_batch_size``).
        seed: seeds the shuffling and the sampling noise.
        ppo_num_epoch: the PPO trainer's ``num_epoch`` (default 3, the paper's Table 1).
        ppo_batch_size: the PPO trainer's ``batch_size`` (default 128, the paper's Table 1).
        clip_actions: clamp the sampled action to the action space bounds before the MSE.
        obs_transform: maps raw numpy demonstration observations to the policy's space (row by row, e.g.
            ``VecNormalize.normalize_obs``); applied to all demonstrations once per :meth:`update`.
    """

    def __init__(self, policy: ActorCriticPolicy, demo_obs: np.ndarray, demo_actions: np.ndarray,
                 ppo_learning_rate: float, strength: float = 1.0, steps: int = 10000, samples_per_update: int = 0,
                 num_epoch: int | None = None, batch_size: int | None = None, seed: int = 0, *,
                 ppo_num_epoch: int = 3, ppo_batch_size: int = 128, clip_actions: bool = False,
                 obs_transform: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        if not isinstance(policy.action_space, spaces.Box):
            raise TypeError("behavioural cloning needs continuous Box actions")
        if not isinstance(policy.action_dist, DiagGaussianDistribution):
            raise TypeError(f"only DiagGaussianDistribution is supported, got {type(policy.action_dist).__name__}")
        if steps < 0 or samples_per_update < 0:
            raise ValueError("steps and samples_per_update must be >= 0")
        self.policy = policy
        self.action_dim = int(np.prod(policy.action_space.shape))
        obs = np.asarray(demo_obs, dtype=np.float32)
        acts = np.asarray(demo_actions, dtype=np.float32)
        if obs.ndim < 1 or obs.shape[0] == 0:
            raise ValueError("no demonstrations")
        if acts.shape != (obs.shape[0], self.action_dim):
            raise ValueError(f"demo_actions must have shape ({obs.shape[0]}, {self.action_dim}), got {acts.shape}")
        if not (np.all(np.isfinite(obs)) and np.all(np.isfinite(acts))):
            raise ValueError("demonstrations have non-finite values")
        self.demo_obs = obs
        self.demo_actions = acts
        self._demo_obs_t = torch.as_tensor(obs, device=policy.device)
        self._demo_actions_t = torch.as_tensor(acts, device=policy.device)
        self.initial_learning_rate = float(ppo_learning_rate) * float(strength)
        self.steps = int(steps)
        self.samples_per_update = int(samples_per_update)
        self.num_epoch = int(num_epoch) if num_epoch else int(ppo_num_epoch)
        self.batch_size = int(batch_size) if batch_size else int(ppo_batch_size)
        if self.num_epoch < 1 or self.batch_size < 1:
            raise ValueError("num_epoch and batch_size must be >= 1")
        self.clip_actions = bool(clip_actions)
        self.obs_transform = obs_transform
        self.parameters = actor_parameters(policy)
        self.optimizer = torch.optim.Adam(self.parameters, lr=self.initial_learning_rate, fused=True)
        # SB3's get_distribution is mean = action_net(forward_actor(features)), std = exp(log_std): formed
        # directly (no Normal object) unless a subclass changes it.
        self._direct_mean = type(policy).get_distribution is ActorCriticPolicy.get_distribution
        # a plain MLP actor: the minibatch step's gradients written out (no autograd graph)
        self._mlp = mlp_actor_layers(policy)
        self.use_scripted = True  # the whole update in one scripted call (_scripted_update) where it applies
        self.current_learning_rate = self.initial_learning_rate
        self.has_updated = False
        self._rng = np.random.default_rng(int(seed))
        self._torch_gen = torch.Generator(device="cpu").manual_seed(int(seed))
        low = torch.as_tensor(policy.action_space.low, dtype=torch.float32).reshape(-1)
        high = torch.as_tensor(policy.action_space.high, dtype=torch.float32).reshape(-1)
        self._low, self._high = low.to(policy.device), high.to(policy.device)

    def learning_rate_at(self, current_env_step: int) -> float:
        """``initial x max(0, 1 - step / steps)``; constant when ``steps == 0`` (ML-Agents' schedule)."""
        if self.steps == 0:
            return self.initial_learning_rate
        return self.initial_learning_rate * max(0.0, 1.0 - float(current_env_step) / self.steps)

    def _batch_plan(self) -> tuple[int, int]:
        """(batch size, batches per epoch): ``n = samples_per_update or N`` (at most N), batch ``min(batch_size,
        n)``, ``n // batch`` batches (a remainder is dropped)."""
        n_demo = self.demo_obs.shape[0]
        n = n_demo if self.samples_per_update == 0 else min(self.samples_per_update, n_demo)
        b = min(self.batch_size, n)
        return b, n // b

    def _epoch_batches(self) -> torch.Tensor:
        """Index batches for one epoch, shape (batches, batch size): the demonstrations reshuffled with the
        numpy stream (one ``permutation`` per epoch)."""
        b, count = self._batch_plan()
        perm = self._rng.permutation(self.demo_obs.shape[0])[:count * b]
        return torch.from_numpy(perm.reshape(count, b)).to(self._demo_obs_t.device)

    def _transformed_obs(self) -> torch.Tensor:
        """All demonstration observations as the policy sees them now (``obs_transform`` applied once)."""
        if self.obs_transform is None:
            return self._demo_obs_t
        obs = np.asarray(self.obs_transform(self.demo_obs), dtype=np.float32)
        return torch.as_tensor(obs, device=self._demo_obs_t.device)

    def _sampled_actions(self, obs: torch.Tensor) -> torch.Tensor:
        """The reparameterised sample ``mu + sigma * xi`` (xi from the module's generator) for observations
        already in the policy's space, clamped to the bounds with ``clip_actions``."""
        policy = self.policy
        if self._direct_mean:
            features = policy.extract_features(obs, policy.pi_features_extractor)
            assert isinstance(features, torch.Tensor), "BC supports a shared flat features extractor"
            mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
            std = policy.log_std.exp()
        else:
            normal = policy.get_distribution(obs).distribution
            assert isinstance(normal, torch.distributions.Normal), "BC supports Gaussian (Box) policies"
            mean, std = normal.mean, normal.stddev
        xi = torch.randn(mean.shape, generator=self._torch_gen).to(mean.device)
        sampled = mean + std * xi
        if self.clip_actions:
            sampled = torch.clamp(sampled, self._low, self._high)
        return torch.as_tensor(sampled)

    @torch.no_grad()
    def _scripted_update(self, obs: torch.Tensor) -> tuple[torch.Tensor, int] | None:
        """The update's minibatch steps in one call of the scripted kernel (:func:`_mlp_update_steps`), when the
        actor is a plain MLP on the CPU, ``use_scripted`` is on and the optimiser is a plain fused Adam over
        exactly the kernel's parameters whose state exists (from the first step on): (the minibatch losses, the
        samples used). The same minibatches (the epochs' permutations drawn first, from the same stream) and
        noise (drawn per minibatch, as the step-by-step path does) as that path, and its bits. None otherwise."""
        if self._mlp is None or not self.use_scripted or obs.device.type != "cpu":
            return None
        linears = self._mlp[0]
        code = mlp_activation_code(self._mlp)
        if code is None:  # the kernel takes one activation for all hidden layers
            return None
        adam = fused_adam_state(self.optimizer)
        log_std = self.policy.log_std
        order = [t for linear in linears for t in (linear.weight, linear.bias)] + [log_std]
        if adam is None or len(adam.params) != len(order) or \
                any(p is not q for p, q in zip(adam.params, order, strict=True)):
            return None
        idx = torch.cat([self._epoch_batches() for _ in range(self.num_epoch)])  # (minibatches, batch size)
        shape = (idx.shape[1], self.action_dim)
        xi = torch.stack([torch.randn(shape, generator=self._torch_gen) for _ in range(idx.shape[0])])
        losses, grads = torchscript(_mlp_update_steps)(
            obs[idx], self._demo_actions_t[idx], xi, [linear.weight for linear in linears],
            [linear.bias for linear in linears], log_std, code,
            self.clip_actions, self._low, self._high, adam.exp_avgs, adam.exp_avg_sqs, adam.steps, adam.lr,
            adam.beta1, adam.beta2, adam.weight_decay, adam.eps)
        for p, grad in zip(order, grads, strict=True):  # as the step-by-step path leaves them
            p.grad = grad
        return losses, int(idx.numel())

    def _gradients(self, obs: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """One minibatch (observations in the policy's space): its loss, detached, and its gradients in the
        actor parameters' ``.grad`` (replaced, as ``zero_grad(set_to_none=True)`` then ``backward``)."""
        if self._mlp is not None:
            return self._mlp_gradients(obs, target)
        loss = torch.nn.functional.mse_loss(self._sampled_actions(obs), target)
        for param in self.parameters:  # zero_grad(set_to_none=True) without its per-call overhead
            param.grad = None
        loss.backward()
        return loss.detach()

    @torch.no_grad()
    def _mlp_gradients(self, obs: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """One minibatch's loss and gradients (into ``.grad``) for a plain MLP actor (:func:`mlp_actor_layers`),
        without autograd: the forward pass of :meth:`_sampled_actions` and the MSE, then the chain rule by
        hand with autograd's own backward kernels for the activations. The same arithmetic as
        ``loss.backward()`` up to float rounding (the order of a few sums); the noise is drawn as there."""
        assert self._mlp is not None
        linears, activations = self._mlp
        policy = self.policy
        inputs: list[torch.Tensor] = []
        pre: list[torch.Tensor] = []
        outs: list[torch.Tensor] = []
        h = obs
        for linear, activation in zip(linears[:-1], activations, strict=True):  # the hidden layers
            inputs.append(h)
            z = torch.nn.functional.linear(h, linear.weight, linear.bias)
            h = activation(z)
            pre.append(z)
            outs.append(h)
        head = linears[-1]
        mean = torch.nn.functional.linear(h, head.weight, head.bias)
        std = policy.log_std.exp()
        xi = torch.randn(mean.shape, generator=self._torch_gen).to(mean.device)
        sampled = mean + std * xi
        inside = None
        if self.clip_actions:
            inside = (sampled >= self._low) & (sampled <= self._high)  # clamp's gradient mask (bounds included)
            sampled = torch.clamp(sampled, self._low, self._high)
        diff = sampled - target
        loss = torch.nn.functional.mse_loss(sampled, target)
        grad = diff * (2.0 / diff.numel())  # d mean((s - a)^2) / d s
        if inside is not None:
            grad = grad * inside
        policy.log_std.grad = (grad * xi).sum(0) * std  # s = mean + exp(log_std) * xi
        head.weight.grad = grad.t().mm(h)
        head.bias.grad = grad.sum(0)
        upstream = grad.mm(head.weight)
        for i in range(len(activations) - 1, -1, -1):
            linear = linears[i]
            dz = ACTIVATION_BACKWARD[type(activations[i])](upstream, pre[i], outs[i])
            linear.weight.grad = dz.t().mm(inputs[i])
            linear.bias.grad = dz.sum(0)
            if i > 0:
                upstream = dz.mm(linear.weight)
        return loss

    def loss(self, obs: np.ndarray, actions: np.ndarray) -> torch.Tensor:
        """BC loss on one batch: MSE(mu + sigma * xi, action), xi ~ N(0, I) (ML-Agents continuous loss).

        ``obs`` are raw (``obs_transform`` is applied); draws the batch's noise from the module's generator.
        """
        if self.obs_transform is not None:
            obs = np.asarray(self.obs_transform(obs), dtype=np.float32)
        obs_t, _ = self.policy.obs_to_tensor(obs)
        assert isinstance(obs_t, torch.Tensor), "BC supports Box observations"
        sampled = self._sampled_actions(obs_t)
        target = torch.as_tensor(actions, dtype=torch.float32, device=sampled.device)
        return torch.nn.functional.mse_loss(sampled, target)

    def update(self, current_env_step: int) -> dict[str, float]:
        """One BC update: ``num_epoch`` epochs over shuffled demonstration minibatches.

        Returns ``loss`` (mean over the minibatches), ``learning_rate`` (the rate used; 0 and no change
        once ``current_env_step >= steps``), ``num_batches`` and ``num_samples`` (over all epochs).
        """
        lr = self.learning_rate_at(current_env_step)
        self.current_learning_rate = lr
        if lr <= 0.0:
            return {"loss": 0.0, "learning_rate": 0.0, "num_batches": 0.0, "num_samples": 0.0}
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        was_training = self.policy.training
        # set_training_mode walks every module (about 1 ms); when all are in training mode already it changes nothing
        switch = not all(m.training for m in self.policy.modules())
        if switch:
            self.policy.set_training_mode(True)
        losses: list[torch.Tensor] = []
        samples = 0
        try:
            obs = self._transformed_obs()
            scripted = self._scripted_update(obs)
            if scripted is not None:
                losses, samples = [scripted[0]], scripted[1]
            else:
                for _ in range(self.num_epoch):
                    for idx in self._epoch_batches():
                        losses.append(self._gradients(obs[idx], self._demo_actions_t[idx]))
                        fused_adam_step(self.optimizer)
                        samples += idx.shape[0]
        finally:
            if switch:
                self.policy.set_training_mode(was_training)
        self.has_updated = True
        count = sum(int(loss.numel()) for loss in losses)
        mean_loss = float(torch.cat([loss.reshape(-1) for loss in losses]).double().mean().item()) if count else 0.0
        return {"loss": mean_loss, "learning_rate": lr, "num_batches": float(count),
                "num_samples": float(samples)}

    def state_dict(self) -> dict[str, Any]:
        """Optimizer and RNG states (the policy's weights are checkpointed with the policy)."""
        return {"optimizer": self.optimizer.state_dict(), "numpy_rng": self._rng.bit_generator.state,
                "torch_generator": self._torch_gen.get_state(), "current_learning_rate": self.current_learning_rate,
                "has_updated": self.has_updated}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`."""
        self.optimizer.load_state_dict(state["optimizer"])
        for group in self.optimizer.param_groups:  # a checkpoint saved with another Adam implementation
            group["fused"], group["foreach"] = True, None
        self._rng.bit_generator.state = state["numpy_rng"]
        self._torch_gen.set_state(state["torch_generator"])
        self.current_learning_rate = float(state["current_learning_rate"])
        self.has_updated = bool(state["has_updated"])
