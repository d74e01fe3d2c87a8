"""The actor-critic policy with one value head per reward signal (ML-Agents' ``TorchPPOOptimizer`` critic).

Part of :mod:`hapticsim.il.trainer` (its module docstring describes the whole trainer).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

import torch
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn
from torch.distributions import Normal

__all__ = ["ACTIVATION_BACKWARD", "ACTIVATION_CODE", "ACTIVATION_FORWARD", "MlpLayers", "MultiHeadActorCriticPolicy",
           "UncheckedDiagGaussianDistribution", "activate", "activate_backward", "actor_sample", "mlp_activation_code",
           "mlp_actor_layers", "mlp_backward", "mlp_critic_layers", "mlp_forward", "torchscript"]

_Self = TypeVar("_Self", bound="UncheckedDiagGaussianDistribution")
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # as torch's Normal.log_prob writes it


# activation -> its backward from (upstream gradient, pre-activation input, output): autograd's own kernels
ACTIVATION_BACKWARD: dict[type[nn.Module], Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]] = {
    nn.SiLU: lambda grad, z, _h: torch.ops.aten.silu_backward(grad, z),
    nn.Tanh: lambda grad, _z, h: torch.ops.aten.tanh_backward(grad, h),
    nn.ReLU: lambda grad, _z, h: torch.ops.aten.threshold_backward(grad, h, 0),
}


def _plain_mlp(net: nn.Module, head: nn.Module) -> tuple[list[nn.Linear], list[nn.Module]] | None:
    """(linear layers, activations) when ``net`` is a ``Sequential`` of (Linear with bias, SiLU/Tanh/ReLU) pairs
    and ``head`` a Linear with bias (the last layer); None otherwise."""
    if not isinstance(net, nn.Sequential) or len(net) % 2 or not isinstance(head, nn.Linear) or head.bias is None:
        return None
    modules = list(net)
    linears, activations = modules[0::2], modules[1::2]
    if not all(type(m) is nn.Linear and m.bias is not None for m in linears) or \
            not all(type(a) in ACTIVATION_BACKWARD for a in activations):
        return None
    return [*linears, head], activations  # type: ignore[list-item]


def _flat_box(policy: ActorCriticPolicy, extractor: nn.Module) -> bool:
    shape = policy.observation_space.shape
    return isinstance(extractor, FlattenExtractor) and shape is not None and len(shape) == 1


def mlp_actor_layers(policy: ActorCriticPolicy) -> tuple[list[nn.Linear], list[nn.Module]] | None:
    """The actor of an SB3 ``ActorCriticPolicy`` as (linear layers, activations) when it is a plain MLP on flat
    observations: a ``FlattenExtractor`` over a 1-D Box, ``mlp_extractor.policy_net`` a ``Sequential`` of
    (Linear, activation) pairs with SiLU, Tanh or ReLU, ``action_net`` a Linear and SB3's own
    ``get_distribution``; the last linear layer is ``action_net``. None for anything else."""
    if not _flat_box(policy, policy.pi_features_extractor) or \
            type(policy).get_distribution is not ActorCriticPolicy.get_distribution:
        return None
    return _plain_mlp(policy.mlp_extractor.policy_net, policy.action_net)


def mlp_critic_layers(policy: ActorCriticPolicy) -> tuple[list[nn.Linear], list[nn.Module]] | None:
    """The critic as (linear layers, activations) under the conditions of :func:`mlp_actor_layers` (a
    ``FlattenExtractor`` over a 1-D Box, shared or not: it has no parameters), ``mlp_extractor.value_net`` a
    ``Sequential`` of (Linear, activation) pairs and ``value_net`` a Linear (its last layer). None otherwise."""
    if not _flat_box(policy, policy.vf_features_extractor):
        return None
    return _plain_mlp(policy.mlp_extractor.value_net, policy.value_net)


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
# ... and by the code the scripted functions take (:func:`actor_sample`, ``hapticsim.il.bc``)
ACTIVATION_CODE: dict[type[nn.Module], int] = {nn.SiLU: 0, nn.Tanh: 1, nn.ReLU: 2}

_F = TypeVar("_F", bound=Callable[..., Any])


@functools.cache
def torchscript(fn: _F) -> _F:
    """``fn`` compiled by TorchScript, once per process, at the first use (tens of milliseconds): the same aten
    operations, run from C++ without Python's per-operation dispatch, which on the learner's small tensors costs
    more than their arithmetic.

    ``torch.jit.script`` warns that it is deprecated (torch 2.13) in favour of ``torch.compile``, which would
    need a C++ compiler at run time and seconds of compilation per process; the warning is silenced here.
    Should a later torch refuse to script ``fn``, ``fn`` itself is returned: plain Python computing the same
    (the same operations and bits, without the speed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            return torch.jit.script(fn)  # type: ignore[no-any-return]
        except Exception:  # noqa: BLE001 - any scripting failure: the Python function computes the same
            return fn


def mlp_activation_code(layers: MlpLayers) -> int | None:
    """The :data:`ACTIVATION_CODE` of the MLP's hidden layers when they share one activation (0 without hidden
    layers), None when they mix them."""
    kinds = {type(a) for a in layers[1]}
    return None if len(kinds) > 1 else ACTIVATION_CODE[kinds.pop()] if kinds else 0


def activate(z: torch.Tensor, activation: int) -> torch.Tensor:
    """The hidden activation of :data:`ACTIVATION_CODE` ``activation`` (what the module's forward calls);
    scriptable."""
    if activation == 0:
        return torch.nn.functional.silu(z)
    if activation == 1:
        return torch.tanh(z)
    return torch.relu(z)


def activate_backward(upstream: torch.Tensor, z: torch.Tensor, h: torch.Tensor, activation: int) -> torch.Tensor:
    """:func:`activate`'s backward from the upstream gradient, its input ``z`` and output ``h`` (autograd's own
    kernels, as :data:`ACTIVATION_BACKWARD`); scriptable."""
    if activation == 0:
        dz: torch.Tensor = torch.ops.aten.silu_backward(upstream, z)
    elif activation == 1:
        dz = torch.ops.aten.tanh_backward(upstream, h)
    else:
        dz = torch.ops.aten.threshold_backward(upstream, h, 0)
    return dz


def actor_sample(obs: torch.Tensor, weights: list[torch.Tensor], biases: list[torch.Tensor], log_std: torch.Tensor,
                 activation: int, deterministic: bool, log_sqrt_2pi: float) -> tuple[torch.Tensor, torch.Tensor]:
    """A plain MLP Gaussian actor's action for each observation row and its log-probability summed over the
    action: the layers (``weights``/``biases``, the last one the mean's; hidden activation
    :data:`ACTIVATION_CODE` ``activation``), then ``Normal(mean, ones * exp(log_std)).rsample()`` (a standard
    normal draw from torch's global generator; the mean when ``deterministic``) and its ``log_prob`` written
    out as torch computes them: the same operations in the same order, so the same draws and bits as SB3's
    ``DiagGaussianDistribution``, without the distribution objects. Run scripted (:func:`torchscript`)."""
    h = obs.float()  # SB3's preprocess_obs for a Box; flattening a (batch, features) tensor is a no-op
    n_layers = len(weights)
    for i in range(n_layers - 1):
        h = activate(torch.nn.functional.linear(h, weights[i], biases[i]), activation)
    mean = torch.nn.functional.linear(h, weights[n_layers - 1], biases[n_layers - 1])
    std = torch.ones_like(mean) * log_std.exp()
    if deterministic:
        actions = mean
    else:
        actions = mean + torch.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_() * std
    log_prob = (-((actions - mean) ** 2) / (2 * std**2) - std.log() - log_sqrt_2pi).sum(dim=1)
    return actions, log_prob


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
    recomputes the values of the whole rollout in one batch afterwards, as ``GuidedPPO`` does); for a plain
    MLP actor with one activation type that forward is :func:`actor_sample`, scripted (the same draws and
    bits as SB3's distribution path, ``tests/py/test_il_trainer.py``).
    """

    def __init__(self, *args: Any, n_value_heads: int = 1, **kwargs: Any) -> None:
        if n_value_heads < 1:
            raise ValueError("n_value_heads must be >= 1")
        self.n_value_heads = int(n_value_heads)
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        self._values_in_forward = True
        self._actor_mlp: tuple[list[nn.Linear], list[nn.Module]] | None = None
        self._actor_args: tuple[list[torch.Tensor], list[torch.Tensor], int] | None = None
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
        code = None if self._actor_mlp is None else mlp_activation_code(self._actor_mlp)
        self._actor_args = None if self._actor_mlp is None or code is None else (
            [m.weight for m in self._actor_mlp[0]], [m.bias for m in self._actor_mlp[0]], code)
        try:
            yield
        finally:
            self._values_in_forward = previous

    def forward(self, obs: torch.Tensor, deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        if self._values_in_forward:
            actions, values, log_prob = super().forward(obs, deterministic)
            return actions, values.sum(dim=-1, keepdim=True), log_prob
        if self._actor_args is not None:  # scripted: the step's ~20 small operations without Python dispatch
            weights, biases, code = self._actor_args
            actions, log_prob = torchscript(actor_sample)(obs, weights, biases, self.log_std, code, deterministic,
                                                          _LOG_SQRT_2PI)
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
