"""The actor-critic policy with one value head per reward signal (ML-Agents' ``TorchPPOOptimizer`` critic).

Part of :mod:`hapticsim.il.trainer` (its module docstring describes the whole trainer).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

import torch
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn
from torch.distributions import Normal

__all__ = ["ACTIVATION_BACKWARD", "ACTIVATION_FORWARD", "MlpLayers", "MultiHeadActorCriticPolicy",
           "UncheckedDiagGaussianDistribution", "mlp_actor_layers", "mlp_backward", "mlp_critic_layers", "mlp_forward"]

_Self = TypeVar("_Self", bound="UncheckedDiagGaussianDistribution")
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # as torch's Normal.log_prob writes it


# activation -> its backward from (upstream gradient, pre-activation input, output): autograd's own kernels
ACTIVATION_BACKWARD: dict[type[nn.Module], Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]] = {
    nn.SiLU: lambda grad, z, _h: torch.ops.aten.silu_backward(grad, z),
    nn.Tanh: lambda grad, _z, h: torch.ops.aten.tanh_backward(grad, h),
    nn.ReLU: lambda grad, _z, h: torch.ops.aten.threshold_backward(grad, h, 0),
}


def mlp_actor_layers(policy: ActorCriticPolicy) -> tuple[list[nn.Linear], list[nn.Module]] | None:
    """The actor of an SB3 ``ActorCriticPolicy`` as (linear layers, activations) when it is a plain MLP on flat
    observations: a ``FlattenExtractor`` over a 1-D Box, ``mlp_extractor.policy_net`` a ``Sequential`` of
    (Linear, activation) pairs with SiLU, Tanh or ReLU, ``action_net`` a Linear and SB3's own
    ``get_distribution``; the last linear layer is ``action_net``. None for anything else."""
    shape = policy.observation_space.shape
    if not isinstance(policy.pi_features_extractor, FlattenExtractor) or shape is None or len(shape) != 1:
        return None
    if type(policy).get_distribution is not ActorCriticPolicy.get_distribution:
        return None
    net = policy.mlp_extractor.policy_net
    if not isinstance(net, nn.Sequential) or len(net) % 2 or not isinstance(policy.action_net, nn.Linear):
        return None
    modules = list(net)
    linears, activations = modules[0::2], modules[1::2]
    if not all(type(m) is nn.Linear and m.bias is not None for m in linears) or \
            not all(type(a) in ACTIVATION_BACKWARD for a in activations) or policy.action_net.bias is None:
        return None
    return [*linears, policy.action_net], activations  # type: ignore[list-item]


def mlp_critic_layers(policy: ActorCriticPolicy) -> tuple[list[nn.Linear], list[nn.Module]] | None:
    """The critic as (linear layers, activations) under the conditions of :func:`mlp_actor_layers` (a
    ``FlattenExtractor`` over a 1-D Box, shared or not: it has no parameters), ``mlp_extractor.value_net`` a
    ``Sequential`` of (Linear, activation) pairs and ``value_net`` a Linear (its last layer). None otherwise."""
    shape = policy.observation_space.shape
    if not isinstance(policy.vf_features_extractor, FlattenExtractor) or shape is None or len(shape) != 1:
        return None
    net = policy.mlp_extractor.value_net
    if not isinstance(net, nn.Sequential) or len(net) % 2 or not isinstance(policy.value_net, nn.Linear):
        return None
    modules = list(net)
    linears, activations = modules[0::2], modules[1::2]
    if not all(type(m) is nn.Linear and m.bias is not None for m in linears) or \
            not all(type(a) in ACTIVATION_BACKWARD for a in activations) or policy.value_net.bias is None:
        return None
    return [*linears, policy.value_net], activations  # type: ignore[list-item]


MlpLayers = tuple[list[nn.Linear], list[nn.Module]]
"""(linear layers, activations between them) of a plain MLP: ``len(linears) == len(activations) + 1``."""


def mlp_forward(layers: MlpLayers, x: torch.Tensor) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """The MLP's output for ``x`` and what :func:`mlp_backward` needs: each layer's input and each hidden
    layer's pre-activation and output (the modules' own forward, as functions)."""
    linears, activations = layers
    cache: list[torch.Tensor] = []
    h = x
    for linear, activation in zip(linears[:-1], activations, strict=True):
        z = nn.functional.linear(h, linear.weight, linear.bias)
        out = ACTIVATION_FORWARD[type(activation)](z)
        cache += [h, z, out]
        h = out
    cache.append(h)
    return nn.functional.linear(h, linears[-1].weight, linears[-1].bias), cache


def mlp_backward(layers: MlpLayers, cache: list[torch.Tensor], grad_out: torch.Tensor) -> None:
    """Backpropagate ``grad_out`` (the gradient of a loss w.r.t. :func:`mlp_forward`'s output) into the layers'
    ``.grad`` (replaced, as after ``zero_grad(set_to_none=True)``), with autograd's own activation kernels;
    no gradient w.r.t. the input."""
    linears, activations = layers
    head = linears[-1]
    h = cache[-1]
    head.weight.grad = grad_out.t().mm(h)
    head.bias.grad = grad_out.sum(0)
    upstream = grad_out.mm(head.weight)
    for i in range(len(activations) - 1, -1, -1):
        inputs, z, out = cache[3 * i], cache[3 * i + 1], cache[3 * i + 2]
        dz = ACTIVATION_BACKWARD[type(activations[i])](upstream, z, out)
        linears[i].weight.grad = dz.t().mm(inputs)
        linears[i].bias.grad = dz.sum(0)
        if i > 0:
            upstream = dz.mm(linears[i].weight)


# the same activations as functions (what the modules' forward calls)
ACTIVATION_FORWARD: dict[type[nn.Module], Callable[[torch.Tensor], torch.Tensor]] = {
    nn.SiLU: nn.functional.silu, nn.Tanh: torch.tanh, nn.ReLU: torch.relu,
}


class UncheckedDiagGaussianDistribution(DiagGaussianDistribution):
    """SB3's ``DiagGaussianDistribution`` whose ``Normal`` skips torch's argument validation.

    The same operations on the same tensors (so the same samples, log-probabilities and entropies, bit for
    bit); only the checks are gone, which cost more than the arithmetic on a small batch: the mean comes
    from a linear layer and the standard deviation from ``exp``, finite by construction (a NaN still
    propagates into the losses instead of raising here).
    """

    def proba_distribution(self: _Self, mean_actions: torch.Tensor, log_std: torch.Tensor) -> _Self:
        action_std = torch.ones_like(mean_actions) * log_std.exp()
        self.distribution = Normal(mean_actions, action_std, validate_args=False)
        return self


class MultiHeadActorCriticPolicy(ActorCriticPolicy):
    """SB3 ``ActorCriticPolicy`` whose ``value_net`` outputs ``n_value_heads`` columns (one per reward signal).

    ``forward``, ``predict_values`` and ``evaluate_actions`` return the *sum* of the heads (one column, so
    SB3's own code paths keep working); :meth:`all_values` and :meth:`evaluate_actions_all` return all
    columns. With ``n_value_heads=1`` it computes exactly what SB3's policy does.

    Speed (issue 15): a Gaussian policy's distribution is :class:`UncheckedDiagGaussianDistribution`; inside
    :meth:`actions_only` ``forward`` runs the actor alone and returns zero values (for a trainer that
    recomputes the values of the whole rollout in one batch afterwards, as ``GuidedPPO`` does).
    """

    def __init__(self, *args: Any, n_value_heads: int = 1, **kwargs: Any) -> None:
        if n_value_heads < 1:
            raise ValueError("n_value_heads must be >= 1")
        self.n_value_heads = int(n_value_heads)
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        self._values_in_forward = True
        self._actor_mlp: tuple[list[nn.Linear], list[nn.Module]] | None = None
        if type(self.action_dist) is DiagGaussianDistribution:  # built by SB3's __init__, before _build
            self.action_dist = UncheckedDiagGaussianDistribution(self.action_dist.action_dim)
        super()._build(lr_schedule)
        if self.n_value_heads == 1:
            return
        self.value_net = nn.Linear(self.mlp_extractor.latent_dim_vf, self.n_value_heads)
        if self.ortho_init:
            self.value_net.apply(lambda m: self.init_weights(m, gain=1.0))
        # as SB3's own _build: optimizer_class is typed type[Optimizer], whose __init__ takes no lr
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),  # type: ignore[call-arg]
                                              **self.optimizer_kwargs)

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

    @contextmanager
    def actions_only(self) -> Iterator[None]:
        """Within the block ``forward`` skips the critic and returns zeros as values (the actions and their
        log-probabilities are unchanged, from the same random draws)."""
        previous, self._values_in_forward = self._values_in_forward, False
        unchecked = type(self.action_dist) is UncheckedDiagGaussianDistribution
        self._actor_mlp = mlp_actor_layers(self) if unchecked else None  # looked up once per block
        try:
            yield
        finally:
            self._values_in_forward = previous

    def forward(self, obs: torch.Tensor, deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        if self._values_in_forward:
            actions, values, log_prob = super().forward(obs, deterministic)
            return actions, values.sum(dim=-1, keepdim=True), log_prob
        mlp = self._actor_mlp
        if mlp is not None:
            # the actor's layers as functions (no module calls), then Normal(mean, std).rsample() and its
            # log_prob summed over the action, written out: the same operations in the same order, so the
            # same draws and bits, without the distribution objects
            h = obs.float()  # SB3's preprocess_obs for a Box; flattening a (batch, features) tensor is a no-op
            linears, activations = mlp
            for linear, activation in zip(linears[:-1], activations, strict=True):
                h = ACTIVATION_FORWARD[type(activation)](nn.functional.linear(h, linear.weight, linear.bias))
            mean = nn.functional.linear(h, linears[-1].weight, linears[-1].bias)
            std = torch.ones_like(mean) * self.log_std.exp()
            actions = mean if deterministic else \
                mean + torch.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_() * std
            log_prob = (-((actions - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI).sum(dim=1)
        else:
            features = self.extract_features(obs, self.pi_features_extractor)
            assert isinstance(features, torch.Tensor), "Box observations: one flat features tensor"
            distribution = self._get_action_dist_from_latent(self.mlp_extractor.forward_actor(features))
            actions = distribution.get_actions(deterministic=deterministic)
            log_prob = distribution.log_prob(actions)
        values = torch.zeros((actions.shape[0], 1), dtype=log_prob.dtype, device=log_prob.device)
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob  # type: ignore[misc]

    def predict_values(self, obs: Any) -> torch.Tensor:
        return super().predict_values(obs).sum(dim=-1, keepdim=True)

    def evaluate_actions(self, obs: Any, actions: torch.Tensor
                         ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        values, log_prob, entropy = super().evaluate_actions(obs, actions)
        return values.sum(dim=-1, keepdim=True), log_prob, entropy
