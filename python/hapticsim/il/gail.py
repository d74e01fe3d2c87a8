"""GAIL reward signal with Unity ML-Agents semantics (PyTorch, CPU).

Correspondence with ML-Agents (``mlagents/trainers/torch_entities/components/reward_providers/
gail_reward_provider.py``, ``GAILRewardProvider`` and ``DiscriminatorNetwork``):

==========================================  ==================================================================
ML-Agents                                   here
==========================================  ==================================================================
``GAILSettings`` (strength, gamma,          constructor arguments of :class:`GAILRewardSignal`
learning_rate, use_actions,
network_settings.hidden_units/num_layers/
normalize)
``DiscriminatorNetwork.EPSILON = 1e-7``     ``epsilon`` (:data:`EPSILON`)
``gradient_penalty_weight = 10.0``          ``gradient_penalty_weight``
``NetworkBody`` + ``LinearEncoder``         :class:`DiscriminatorNetwork`: normaliser, ``num_layers`` Linear
                                            layers of ``hidden_units`` with Swish (Kaiming-normal, gain 1,
                                            zero bias), estimator Linear(hidden, 1) Xavier-uniform x 0.2,
                                            sigmoid; D = 1 means *expert*
``Normalizer`` (running mean/variance,      :class:`RunningNormalizer` (same update formula, same clamp)
clamp +-5)
``compute_loss``                            :func:`discriminator_loss` + weight x :func:`gradient_penalty`
``compute_gradient_magnitude``              :meth:`GAILRewardSignal.compute_gradient_penalty`
``evaluate``                                :meth:`GAILRewardSignal.reward` (:func:`gail_reward`)
``update`` (one Adam step on a policy       :meth:`GAILRewardSignal.update` /
minibatch + an equal-size expert batch)     :meth:`GAILRewardSignal.update_from_policy_batch`
``demo_buffer.sample_mini_batch``           :meth:`GAILRewardSignal.sample_expert` (uniform, with replacement)
``reward_signal.strength`` (applied by      ``strength`` (applied inside :meth:`GAILRewardSignal.reward`)
the trainer to ``evaluate``'s output)
==========================================  ==================================================================

Where this differs from ML-Agents, and why:

* **done flags**: ML-Agents appends the episode ``done`` flag to the action input when ``use_actions`` is on.
  Here this is opt-in (``use_dones=True``, then ``dones`` must be passed to :meth:`reward` /
  :meth:`update`): SB3's rollout buffer stores ``episode_starts``, not per-step dones, so the default keeps
  the PPO wiring simple, and the paper states an 11 = 8 + 3 input (state and action, no done flag) for the
  force group. With ``use_dones=True`` the input and the gradient-penalty interpolation are exactly
  ML-Agents'.
* **normalisation**: ML-Agents' discriminator has its *own* normaliser, active only when the signal's
  ``network_settings.normalize`` is true (ML-Agents' default is false), updated from each *expert* batch in
  ``update``; the policy's normaliser is not involved. Here ``normalize`` defaults to true (hapticsim's
  observations mix newtons and metres; ``make_guided_ppo`` passes the signal's ``network_settings.normalize``,
  which the shipped ``paper.yaml`` sets) and the discriminator's own normaliser is updated from the *policy*
  minibatch given to :meth:`update` by default (``normalize_from="policy"``); ``"expert"`` (ML-Agents),
  ``"both"`` and ``"manual"`` (only :meth:`update_normalizer`) can be chosen. Why not ML-Agents': the
  gradient penalty acts on the raw observation, so normalising by the (narrow) expert spread multiplies the
  raw-space gradient by 1/std_expert and the penalty then keeps the discriminator nearly flat, while
  policy samples far from the expert hit the +-5 clamp. On the test's synthetic set (8-D Gaussian expert,
  std ~0.15, against uniform policy samples) the held-out AUC after 300 steps is 0.98 with the policy
  normaliser, 0.92 without normalisation and 0.85 with the expert normaliser. In a PPO update with several
  epochs each policy sample is folded in once per epoch; this weights samples equally and does not bias
  the statistics. Actions and dones are not normalised (as ML-Agents).
* **gradient penalty**: as ML-Agents, the two-sided WGAN-GP form ``mean((sqrt(|grad|^2 + eps) - 1)^2)`` of
  the sigmoid estimate D, summed over the batch, differentiated w.r.t. the raw (un-normalised) observation
  interpolated per *element* between the policy and the expert batch. ML-Agents takes the gradient w.r.t.
  the first observation tensor only (``autograd.grad(...)[0]``), even when actions are fed; that is the
  default here too, and ``gradient_penalty_on_actions=True`` also includes the action (and done) part.
  With ``use_actions`` the observation-only form pulls the observation gradient to norm 1 even where only
  the action is informative, which slows learning from the action (test: AUC 0.66 against 0.86 after 400
  steps). Note that a constant network has zero gradient and therefore a penalty of ``(sqrt(eps) - 1)^2 ~ 1``, not
  0: the penalty pulls the gradient norm towards 1.
* VAIL (``use_vail``) and visual observations are not implemented (the paper uses neither).
* Randomness (initialisation, interpolation, expert sampling) comes from the signal's own seeded
  generators, which :meth:`state_dict` saves, so a resumed run continues identically.

Speed (issue 15; the math is the one above): the demonstrations are held as tensors from the start and
:meth:`GAILRewardSignal.update_from_policy_batch` indexes them with the same numpy draw as
:meth:`~GAILRewardSignal.sample_expert`; the discriminator step's loss, gradient penalty and parameter
gradients are written out by hand (:func:`discriminator_step_gradients`: the policy, expert and
interpolated rows in one forward pass, the penalty's double backward as two explicit chains, no autograd
graph); Swish is torch's fused ``silu``; Adam is the fused implementation (stepped by
:func:`hapticsim.il.optim.fused_adam_step`); the statistics are read back in one transfer;
:meth:`~GAILRewardSignal.reward` (called once per rollout on the whole buffer) runs under
``torch.inference_mode``. These only reorder floating-point work: ``tests/py/test_il_gail_bc.py`` compares
the hand-written gradients with autograd's (float tolerance, several network shapes and input options)
and parameters, statistics and rewards with the straightforward implementation (within 1e-6 after 25
steps). What is left of the step is the matrix products of the 256-unit layers (about 100 M
multiply-adds for a 128-sample minibatch: forward, the input-gradient chain, its reverse and the ordinary
backward pass), which no rewriting removes.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from torch import nn

from hapticsim.il.optim import fused_adam_step

EPSILON = 1e-7
"""ML-Agents' ``DiscriminatorNetwork.EPSILON``."""

ML_AGENTS_STAT_NAMES: dict[str, str] = {
    "discriminator_loss": "Losses/GAIL Loss",
    "policy_estimate": "Policy/GAIL Policy Estimate",
    "expert_estimate": "Policy/GAIL Expert Estimate",
    "gradient_penalty_loss": "Policy/GAIL Grad Mag Loss",
}
"""TensorBoard tag ML-Agents uses for each statistic returned by :meth:`GAILRewardSignal.update`."""

NORMALIZE_FROM = ("policy", "expert", "both", "manual")


def gail_reward(d: np.ndarray | torch.Tensor | float, strength: float = 1.0,
                epsilon: float = EPSILON) -> np.ndarray:
    """GAIL reward ``-log(1 - D (1 - eps)) * strength`` for discriminator estimates ``d`` in [0, 1].

    ML-Agents: ``GAILRewardProvider.evaluate`` (times ``strength``, which the ML-Agents trainer applies).
    Returns float32 numpy, the shape of ``d``.
    """
    if isinstance(d, torch.Tensor):
        d = d.detach().cpu().numpy()
    d64 = np.asarray(d, dtype=np.float64)
    return (-np.log1p(-d64 * (1.0 - epsilon)) * strength).astype(np.float32)


def discriminator_loss(expert_estimate: torch.Tensor, policy_estimate: torch.Tensor,
                       epsilon: float = EPSILON) -> torch.Tensor:
    """``-mean[log(D(expert) + eps) + log(1 - D(policy) + eps)]`` (ML-Agents ``compute_loss``, without GP)."""
    return -(torch.log(expert_estimate + epsilon) + torch.log(1.0 - policy_estimate + epsilon)).mean()


def gradient_penalty(gradients: torch.Tensor, epsilon: float = EPSILON) -> torch.Tensor:
    """``mean_i (sqrt(sum_j g_ij^2 + eps) - 1)^2`` over rows of ``gradients`` (ML-Agents' safe-norm form).

    Non-negative; ~0 for unit-norm rows; ``(sqrt(eps) - 1)^2`` for zero rows (a constant discriminator).
    """
    g = gradients.reshape(gradients.shape[0], -1)
    safe_norm = torch.sqrt(torch.sum(g**2, dim=1) + epsilon)
    return torch.mean((safe_norm - 1.0) ** 2)


class Swish(nn.Module):
    """``x * sigmoid(x)`` (ML-Agents ``layers.Swish``), as torch's fused ``silu`` kernel (one operation forward,
    one backward, instead of the product's three; it rounds differently, at the float epsilon)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return nn.functional.silu(x)


class RunningNormalizer(nn.Module):
    """Running mean/variance normaliser, ML-Agents ``networks.Normalizer``.

    State: ``steps`` (starts at 1), ``mean`` (zeros), ``var_sum`` (ones, a running sum of squared
    deviations). ``forward`` returns ``clamp((x - mean) / sqrt(var_sum / steps), -5, 5)``.
    """

    steps: torch.Tensor  # buffers (register_buffer), declared for the type checker
    mean: torch.Tensor
    var_sum: torch.Tensor

    def __init__(self, size: int) -> None:
        super().__init__()
        self.register_buffer("steps", torch.tensor(1.0, dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("var_sum", torch.ones(size, dtype=torch.float64))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold a batch ``x`` of shape (N, size) into the statistics (ML-Agents' batched Welford step)."""
        x = x.to(torch.float64)
        total = self.steps + x.shape[0]
        to_old = x - self.mean
        new_mean = self.mean + (to_old / total).sum(0)
        to_new = x - new_mean
        self.var_sum.add_((to_new * to_old).sum(0))
        self.mean.copy_(new_mean)
        self.steps.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        std = torch.sqrt(self.var_sum / self.steps).to(x.dtype)
        return torch.clamp((x - self.mean.to(x.dtype)) / std, -5.0, 5.0)


class DiscriminatorNetwork(nn.Module):
    """D(obs[, action, done]) in (0, 1), 1 = expert. ML-Agents ``DiscriminatorNetwork`` without VAIL.

    ``obs`` is normalised (when ``normalize``) then concatenated with the un-normalised ``extra`` input
    (actions, and dones when used), then ``num_layers`` x (Linear(hidden_units) + Swish), then
    Linear(hidden_units, 1) + sigmoid.
    """

    def __init__(self, obs_dim: int, extra_dim: int, hidden_units: int, num_layers: int, normalize: bool,
                 generator: torch.Generator) -> None:
        super().__init__()
        if num_layers < 1 or hidden_units < 1:
            raise ValueError("num_layers and hidden_units must be >= 1")
        self.obs_dim = obs_dim
        self.extra_dim = extra_dim
        self.normalizer: RunningNormalizer | None = RunningNormalizer(obs_dim) if normalize else None
        layers: list[nn.Module] = []
        width = obs_dim + extra_dim
        for _ in range(num_layers):
            linear = nn.Linear(width, hidden_units)
            # ML-Agents linear_layer(KaimingHeNormal, gain 1.0): kaiming_normal_(nonlinearity="linear"), zero bias.
            nn.init.kaiming_normal_(linear.weight, nonlinearity="linear", generator=generator)
            nn.init.zeros_(linear.bias)
            layers += [linear, Swish()]
            width = hidden_units
        self.encoder = nn.Sequential(*layers)
        self.estimator = nn.Linear(hidden_units, 1)
        # ML-Agents linear_layer(hidden, 1, kernel_gain=0.2): Xavier-uniform x 0.2, zero bias.
        nn.init.xavier_uniform_(self.estimator.weight, generator=generator)
        with torch.no_grad():
            self.estimator.weight.mul_(0.2)
        nn.init.zeros_(self.estimator.bias)

    @property
    def input_width(self) -> int:
        """Width of the first linear layer's input."""
        first = self.encoder[0]
        assert isinstance(first, nn.Linear)
        return first.in_features

    def forward(self, obs: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        """Estimate D of shape (N,) for raw observations ``obs`` (N, obs_dim) and ``extra`` (N, extra_dim)."""
        x = self.normalizer(obs) if self.normalizer is not None else obs
        if self.extra_dim:
            if extra is None:
                raise ValueError("this discriminator needs an action (and done) input")
            x = torch.cat([x, extra], dim=1)
        return torch.sigmoid(self.estimator(self.encoder(x))).squeeze(-1)


def _silu_derivatives(z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """First and second derivative of ``silu(z) = z sigmoid(z)``: ``s (1 + z (1 - s))`` and
    ``s (1 - s) (2 + z (1 - 2 s))`` with ``s = sigmoid(z)``."""
    s = torch.sigmoid(z)
    one_minus = 1.0 - s
    first = s * (1.0 + z * one_minus)
    second = s * one_minus * (2.0 + z * (1.0 - 2.0 * s))
    return first, second


@torch.no_grad()
def discriminator_step_gradients(network: DiscriminatorNetwork, p_obs: torch.Tensor, p_extra: torch.Tensor | None,
                                 e_obs: torch.Tensor, e_extra: torch.Tensor | None, interp_obs: torch.Tensor | None,
                                 interp_extra: torch.Tensor | None, penalty_weight: float, epsilon: float = EPSILON,
                                 penalty_on_extra: bool = False) -> torch.Tensor:
    """One discriminator step's loss ``discriminator_loss + penalty_weight x gradient_penalty`` (ML-Agents
    ``compute_loss``) and its gradients, written out by hand into the parameters' ``.grad`` (replaced, as
    ``zero_grad(set_to_none=True)`` then ``backward()``). Returns the float32 tensor (total loss,
    discriminator loss, mean policy estimate, mean expert estimate, unweighted gradient penalty).

    ``interp_*`` are :meth:`GAILRewardSignal.interpolate`'s inputs (None: no penalty, its statistic 0). The
    policy, expert and interpolated rows go through the network as one batch (rows are independent). With
    the layers ``z_l = a_{l-1} W_l^T + b_l``, ``a_l = silu(z_l)``, ``y = a_L w^T + b``, ``D = sigmoid(y)``,
    the penalty's input gradient of an interpolated row is the backward chain ``u_L = D (1 - D) w``,
    ``delta_l = u_l * silu'(z_l)``, ``u_{l-1} = delta_l W_l``, then ``g = u_0`` (its observation part
    through the normaliser's clamp mask and ``1 / std``; the extra part only with ``penalty_on_extra``).
    The penalty's parameter gradients walk that chain back (the weights appear in both chains, and
    ``silu''`` and ``sigmoid''`` enter where the chain's factors depend on ``z_l`` and ``y``), then join the
    loss's ordinary backward pass over all rows. The same arithmetic as autograd's double backward up to
    float rounding (``tests/py/test_il_gail_bc.py`` compares both), without building or walking a graph:
    on the 2 x 256 discriminator of a 128-sample minibatch autograd's bookkeeping cost more than the
    matrix products.
    """
    linears = [m for m in network.encoder if isinstance(m, nn.Linear)]
    head = network.estimator
    n = p_obs.shape[0]
    penalty = interp_obs is not None and penalty_weight > 0.0
    obs_parts = [p_obs, e_obs] + ([interp_obs] if penalty and interp_obs is not None else [])
    obs = torch.cat(obs_parts)
    norm = network.normalizer
    inside = None
    inv_std = None
    if norm is not None:
        std = torch.sqrt(norm.var_sum / norm.steps).to(obs.dtype)
        scaled = (obs - norm.mean.to(obs.dtype)) / std
        x = torch.clamp(scaled, -5.0, 5.0)
        if penalty:
            inside = (scaled[2 * n:] >= -5.0) & (scaled[2 * n:] <= 5.0)  # clamp's gradient mask (bounds included)
            inv_std = 1.0 / std
    else:
        x = obs
    if network.extra_dim:
        extras = [p_extra, e_extra] + ([interp_extra] if penalty else [])
        if any(e is None for e in extras):
            raise ValueError("this discriminator needs an action (and done) input")
        x = torch.cat([x, torch.cat(extras)], dim=1)  # type: ignore[arg-type]
    # forward over all rows
    inputs: list[torch.Tensor] = []
    pre: list[torch.Tensor] = []
    h = x
    for linear in linears:
        inputs.append(h)
        z = nn.functional.linear(h, linear.weight, linear.bias)
        pre.append(z)
        h = nn.functional.silu(z)
    y = nn.functional.linear(h, head.weight, head.bias)  # (rows, 1)
    d = torch.sigmoid(y)
    d_policy, d_expert = d[:n, 0], d[n:2 * n, 0]
    d_loss = -(torch.log(d_expert + epsilon) + torch.log(1.0 - d_policy + epsilon)).mean()
    # dL/dD of the loss rows, then dD/dy
    grad_d = torch.cat([1.0 / (1.0 - d_policy + epsilon), -1.0 / (d_expert + epsilon)]) / n
    grad_y_loss = torch.ops.aten.sigmoid_backward(grad_d.unsqueeze(1), d[:2 * n])
    weights = [lin.weight for lin in linears]
    n_layers = len(linears)
    second: list[torch.Tensor | None] = [None] * n_layers  # the penalty's extra term at each z_l (interp rows)
    chain_grads: list[torch.Tensor | None] = [None] * (n_layers + 1)  # the penalty's weight gradients via the chain
    gp = torch.zeros((), dtype=d_loss.dtype, device=d_loss.device)
    if penalty:
        rows = slice(2 * n, 3 * n)
        d_i = d[rows]
        s1 = d_i * (1.0 - d_i)  # dD/dy, (n, 1)
        derivs = [_silu_derivatives(z[rows]) for z in pre]
        # the input gradient g: u_L = s1 w, delta_l = u_l * silu'(z_l), u_{l-1} = delta_l W_l
        u = [torch.empty(0)] * (n_layers + 1)
        delta = [torch.empty(0)] * n_layers
        u[n_layers] = s1 * head.weight
        for k in range(n_layers - 1, -1, -1):  # layer index k = l - 1
            delta[k] = u[k + 1] * derivs[k][0]
            u[k] = delta[k].mm(weights[k])
        g_in = u[0]
        obs_dim = network.obs_dim
        g_obs = g_in[:, :obs_dim]
        if inside is not None and inv_std is not None:
            g_obs = g_obs * inv_std * inside
        g = torch.cat([g_obs, g_in[:, obs_dim:]], dim=1) if penalty_on_extra else g_obs
        norm_g = torch.sqrt(torch.sum(g**2, dim=1) + epsilon)
        gp = torch.mean((norm_g - 1.0) ** 2)
        grad_g = g * ((norm_g - 1.0) / norm_g * (2.0 * penalty_weight / n)).unsqueeze(1)
        grad_u = torch.zeros_like(g_in)  # d(weight x gp) / d u_0
        grad_obs = grad_g[:, :obs_dim]
        if inside is not None and inv_std is not None:
            grad_obs = grad_obs * inv_std * inside
        grad_u[:, :obs_dim] = grad_obs
        if penalty_on_extra:
            grad_u[:, obs_dim:] = grad_g[:, obs_dim:]
        # walk the chain back: u_{l-1} = delta_l W_l, delta_l = u_l * silu'(z_l), u_L = s1 w
        for k in range(n_layers):
            chain_grads[k] = delta[k].t().mm(grad_u)  # d/dW_l of u_{l-1} = delta_l W_l
            grad_delta = grad_u.mm(weights[k].t())
            first_k, second_k = derivs[k]
            second[k] = grad_delta * u[k + 1] * second_k
            grad_u = grad_delta * first_k  # now d/d u_l
        chain_grads[n_layers] = (s1 * grad_u).sum(0, keepdim=True)  # d/dw of u_L = s1 w
        grad_s1 = (grad_u * head.weight).sum(1, keepdim=True)
        grad_y = torch.cat([grad_y_loss, grad_s1 * s1 * (1.0 - 2.0 * d_i)])  # d s1 / dy = s1 (1 - 2 D)
    else:
        grad_y = grad_y_loss
    # the ordinary backward pass over all rows, the penalty's terms joined in
    extra_w = chain_grads[n_layers]
    head.weight.grad = grad_y.t().mm(h) if extra_w is None else torch.addmm(extra_w, grad_y.t(), h)
    head.bias.grad = grad_y.sum(0)
    upstream = grad_y.mm(head.weight)
    for k in range(n_layers - 1, -1, -1):
        grad_z = torch.ops.aten.silu_backward(upstream, pre[k])
        extra_z = second[k]
        if extra_z is not None:
            grad_z[2 * n:] += extra_z
        chain = chain_grads[k]
        linears[k].weight.grad = grad_z.t().mm(inputs[k]) if chain is None else torch.addmm(chain, grad_z.t(),
                                                                                            inputs[k])
        linears[k].bias.grad = grad_z.sum(0)
        if k > 0:
            upstream = grad_z.mm(weights[k])
    total = d_loss + penalty_weight * gp if penalty else d_loss
    return torch.stack([total, d_loss, d_policy.mean(), d_expert.mean(), gp])


class ExpertBatch(NamedTuple):
    """A random batch of demonstration samples; ``dones`` is all-zero when no expert dones are stored."""

    obs: np.ndarray
    actions: np.ndarray
    dones: np.ndarray


class GAILRewardSignal:
    """GAIL reward signal: an ML-Agents ``GAILRewardProvider`` for a stable-baselines3 PPO.

    Usage from a ``PPO.train`` override: compute ``reward(obs, actions)`` for the rollout (added to the
    extrinsic reward with its own ``gamma``), then call :meth:`update_from_policy_batch` (or
    :meth:`sample_expert` + :meth:`update`) once per PPO minibatch.

    Args:
        obs_dim: observation width (flat vector observations).
        action_dim: action width (continuous actions).
        expert_obs: demonstration observations, shape (N, obs_dim).
        expert_actions: demonstration actions, shape (N, action_dim); needed when ``use_actions``.
        use_actions: feed the action to the discriminator (ML-Agents ``use_actions``, default false).
        hidden_units, num_layers: the discriminator MLP (ML-Agents ``network_settings``).
        learning_rate: the discriminator's own Adam learning rate (ML-Agents ``learning_rate``, 3e-4).
        strength: reward scale (ML-Agents ``strength``).
        gamma: discount of this signal's returns, for the PPO wiring (ML-Agents ``gamma``); not used here.
        gradient_penalty_weight: weight of the gradient penalty (ML-Agents 10.0; 0 disables it).
        epsilon: ML-Agents ``EPSILON``.
        normalize: normalise observations with a running mean/variance inside the discriminator.
        normalize_from: which samples update the normaliser in :meth:`update`: ``"policy"`` (default),
            ``"expert"`` (ML-Agents), ``"both"``, or ``"manual"`` (only :meth:`update_normalizer`).
        use_dones: also feed the done flag (ML-Agents does when ``use_actions``); see the module docstring.
        expert_dones: demonstration done flags, shape (N,); required when ``use_dones``.
        gradient_penalty_on_actions: include the action (and done) input in the gradient norm (ML-Agents:
            observation only).
        seed: seeds the initialisation, the interpolation noise and :meth:`update_from_policy_batch`'s
            expert sampling.
        device: torch device (CPU is what is tested).
    """

    def __init__(self, obs_dim: int, action_dim: int, expert_obs: np.ndarray, expert_actions: np.ndarray | None = None,
                 *, use_actions: bool = False, hidden_units: int = 128, num_layers: int = 2,
                 learning_rate: float = 3e-4, strength: float = 1.0, gamma: float = 0.99,
                 gradient_penalty_weight: float = 10.0, epsilon: float = EPSILON, normalize: bool = True,
                 normalize_from: str = "policy", use_dones: bool = False, expert_dones: np.ndarray | None = None,
                 gradient_penalty_on_actions: bool = False, seed: int = 0, device: str | torch.device = "cpu") -> None:
        if normalize_from not in NORMALIZE_FROM:
            raise ValueError(f"normalize_from must be one of {NORMALIZE_FROM}, got {normalize_from!r}")
        if use_dones and not use_actions:
            raise ValueError("use_dones requires use_actions (ML-Agents feeds dones with the actions)")
        self.obs_dim = int(obs_dim)
        self.action_dim = int(action_dim)
        self.use_actions = bool(use_actions)
        self.use_dones = bool(use_dones)
        self.strength = float(strength)
        self.gamma = float(gamma)
        self.learning_rate = float(learning_rate)
        self.gradient_penalty_weight = float(gradient_penalty_weight)
        self.epsilon = float(epsilon)
        self.normalize_from = normalize_from
        self.gradient_penalty_on_actions = bool(gradient_penalty_on_actions)
        self.ignore_done = False  # ML-Agents GAILRewardProvider._ignore_done, for the PPO wiring
        self.device = torch.device(device)

        self.expert_obs = self._check_obs(expert_obs, "expert_obs")
        n = self.expert_obs.shape[0]
        if n == 0:
            raise ValueError("expert_obs is empty")
        if expert_actions is None:
            if self.use_actions:
                raise ValueError("use_actions needs expert_actions")
            self.expert_actions = np.zeros((n, self.action_dim), dtype=np.float32)
        else:
            self.expert_actions = self._check_actions(expert_actions, "expert_actions")
            if self.expert_actions.shape[0] != n:
                raise ValueError("expert_obs and expert_actions differ in length")
        if expert_dones is None:
            if self.use_dones:
                raise ValueError("use_dones needs expert_dones")
            self.expert_dones = np.zeros(n, dtype=np.float32)
        else:
            self.expert_dones = self._check_dones(expert_dones, n, "expert_dones")

        self._torch_gen = torch.Generator(device="cpu").manual_seed(int(seed))
        self._np_rng = np.random.default_rng(int(seed))
        extra_dim = (self.action_dim + (1 if self.use_dones else 0)) if self.use_actions else 0
        self.discriminator = DiscriminatorNetwork(self.obs_dim, extra_dim, int(hidden_units), int(num_layers),
                                                  bool(normalize), self._torch_gen).to(self.device)
        self._parameters = list(self.discriminator.parameters())
        self.optimizer = torch.optim.Adam(self._parameters, lr=self.learning_rate, fused=True)
        # the demonstrations as tensors once (update_from_policy_batch indexes them)
        self._expert_obs_t = self._tensor(self.expert_obs)
        self._expert_extra_t = self._extra(n, self.expert_actions, self.expert_dones, "expert")

    # ----------------------------------------------------------------------------------------- inputs
    def _check_obs(self, obs: np.ndarray, name: str) -> np.ndarray:
        a = np.asarray(obs, dtype=np.float32)
        if a.ndim < 1 or a.shape[-1] != self.obs_dim:
            raise ValueError(f"{name} must end in obs_dim={self.obs_dim}, got shape {a.shape}")
        a = a.reshape(-1, self.obs_dim)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} has non-finite values")
        return a

    def _check_actions(self, actions: np.ndarray, name: str) -> np.ndarray:
        a = np.asarray(actions, dtype=np.float32)
        if a.ndim < 1 or a.shape[-1] != self.action_dim:
            raise ValueError(f"{name} must end in action_dim={self.action_dim}, got shape {a.shape}")
        a = a.reshape(-1, self.action_dim)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} has non-finite values")
        return a

    @staticmethod
    def _check_dones(dones: np.ndarray, n: int, name: str) -> np.ndarray:
        d = np.asarray(dones, dtype=np.float32).reshape(-1)
        if d.shape[0] != n:
            raise ValueError(f"{name} has {d.shape[0]} entries, expected {n}")
        return d

    def _tensor(self, a: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(a, dtype=torch.float32, device=self.device)

    def _extra(self, n: int, actions: np.ndarray | None, dones: np.ndarray | None, who: str) -> torch.Tensor | None:
        """The un-normalised action (+ done) input, or None without ``use_actions``."""
        if not self.use_actions:
            return None
        if actions is None:
            raise ValueError(f"use_actions needs {who} actions")
        a = self._check_actions(actions, f"{who} actions")
        if a.shape[0] != n:
            raise ValueError(f"{who} observations and actions differ in length")
        parts = [self._tensor(a)]
        if self.use_dones:
            if dones is None:
                raise ValueError(f"use_dones needs {who} dones")
            parts.append(self._tensor(self._check_dones(dones, n, f"{who} dones")).unsqueeze(1))
        return torch.cat(parts, dim=1)

    # ----------------------------------------------------------------------------------------- inference
    def estimate(self, obs: np.ndarray, actions: np.ndarray | None = None,
                 dones: np.ndarray | None = None) -> np.ndarray:
        """Discriminator estimates D in (0, 1) (1 = expert-like), float32, shape ``obs.shape[:-1]``."""
        lead = np.shape(obs)[:-1]
        o = self._check_obs(obs, "obs")
        extra = self._extra(o.shape[0], actions, dones, "policy")
        with torch.inference_mode():
            d = self.discriminator(self._tensor(o), extra)
            return np.asarray(d.cpu().numpy(), dtype=np.float32).reshape(lead)

    def reward(self, obs: np.ndarray, actions: np.ndarray | None = None,
               dones: np.ndarray | None = None) -> np.ndarray:
        """GAIL reward ``-log(1 - D (1 - eps)) * strength`` (no grad), float32, shape ``obs.shape[:-1]``.

        ``obs`` (..., obs_dim) and ``actions`` (..., action_dim) may carry leading dimensions, e.g. an SB3
        rollout buffer's (n_steps, n_envs, dim). ``actions`` is ignored without ``use_actions``.
        """
        return gail_reward(self.estimate(obs, actions, dones), self.strength, self.epsilon)

    # ----------------------------------------------------------------------------------------- training
    def update_normalizer(self, obs: np.ndarray) -> None:
        """Fold raw observations (..., obs_dim) into the discriminator's normaliser (no-op without one)."""
        norm = self.discriminator.normalizer
        if norm is not None:
            norm.update(self._tensor(self._check_obs(obs, "obs")))

    def sample_expert(self, rng: np.random.Generator, batch_size: int) -> ExpertBatch:
        """``batch_size`` demonstration samples drawn uniformly with replacement (ML-Agents
        ``sample_mini_batch``)."""
        idx = rng.integers(0, self.expert_obs.shape[0], size=int(batch_size))
        return ExpertBatch(self.expert_obs[idx], self.expert_actions[idx], self.expert_dones[idx])

    def interpolate(self, policy_obs: torch.Tensor, expert_obs: torch.Tensor, policy_extra: torch.Tensor | None = None,
                    expert_extra: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The gradient penalty's inputs: each element ``u * policy + (1 - u) * expert`` with its own
        u ~ U(0, 1) from the signal's generator (the observation first, then the action + done input when
        ``use_actions``), detached (ML-Agents ``compute_gradient_magnitude``)."""
        u = torch.rand(policy_obs.shape, generator=self._torch_gen).to(self.device)
        interp_obs = (u * policy_obs + (1.0 - u) * expert_obs).detach()
        interp_extra = None
        if self.use_actions:
            assert policy_extra is not None and expert_extra is not None
            v = torch.rand(policy_extra.shape, generator=self._torch_gen).to(self.device)
            interp_extra = (v * policy_extra + (1.0 - v) * expert_extra).detach()
        return interp_obs, interp_extra

    def compute_gradient_penalty(self, policy_obs: torch.Tensor, expert_obs: torch.Tensor,
                                 policy_extra: torch.Tensor | None = None,
                                 expert_extra: torch.Tensor | None = None) -> torch.Tensor:
        """ML-Agents ``compute_gradient_magnitude`` on tensors (raw observations, action+done inputs), through
        autograd.

        The inputs are :meth:`interpolate`'s; the gradient of ``sum D`` w.r.t. the interpolated observation
        (and the action input when ``gradient_penalty_on_actions``) goes into :func:`gradient_penalty`.
        Keeps the graph (create_graph) so the penalty can be minimised. (:meth:`update` computes the same
        penalty and its parameter gradients by hand: :func:`discriminator_step_gradients`.)
        """
        interp_obs, interp_extra = self.interpolate(policy_obs, expert_obs, policy_extra, expert_extra)
        interp_obs.requires_grad_(True)
        inputs = [interp_obs]
        if interp_extra is not None:
            interp_extra.requires_grad_(True)
            if self.gradient_penalty_on_actions:
                inputs.append(interp_extra)
        total = self.discriminator(interp_obs, interp_extra).sum()
        grads = torch.autograd.grad(total, inputs, create_graph=True)
        return gradient_penalty(torch.cat(grads, dim=1), self.epsilon)

    def update(self, policy_obs: np.ndarray, policy_actions: np.ndarray | None, expert_obs: np.ndarray,
               expert_actions: np.ndarray | None, policy_dones: np.ndarray | None = None,
               expert_dones: np.ndarray | None = None) -> dict[str, float]:
        """ONE discriminator Adam step on a policy minibatch and an equal-size expert batch.

        Returns ``loss`` (total: discriminator loss + weight x gradient penalty), ``discriminator_loss``,
        ``policy_estimate`` and ``expert_estimate`` (mean D), ``gradient_penalty`` (unweighted) and
        ``gradient_penalty_loss`` (weighted, ML-Agents' "GAIL Grad Mag Loss").
        """
        po = self._check_obs(policy_obs, "policy_obs")
        eo = self._check_obs(expert_obs, "expert_obs")
        if po.shape[0] != eo.shape[0] or po.shape[0] == 0:
            raise ValueError(f"policy and expert batches must have the same non-zero size, got "
                             f"{po.shape[0]} and {eo.shape[0]}")
        p_extra = self._extra(po.shape[0], policy_actions, policy_dones, "policy")
        e_extra = self._extra(eo.shape[0], expert_actions, expert_dones, "expert")
        return self._update(self._tensor(po), p_extra, self._tensor(eo), e_extra)

    def _update_normalizer_from(self, p_obs: torch.Tensor, e_obs: torch.Tensor) -> None:
        norm = self.discriminator.normalizer
        if norm is not None:
            if self.normalize_from in ("expert", "both"):
                norm.update(e_obs)
            if self.normalize_from in ("policy", "both"):
                norm.update(p_obs)

    def autograd_gradients(self, p_obs: torch.Tensor, p_extra: torch.Tensor | None, e_obs: torch.Tensor,
                           e_extra: torch.Tensor | None) -> torch.Tensor:
        """The step's loss terms and gradients through autograd (the gradient penalty by double backward),
        into the parameters' ``.grad`` (replaced); the normaliser is not updated. Returns
        :func:`discriminator_step_gradients`' statistics tensor; the reference for it (tests)."""
        if not self.discriminator.training:
            self.discriminator.train()
        n = p_obs.shape[0]
        both_extra = None if p_extra is None or e_extra is None else torch.cat([p_extra, e_extra])
        estimates = self.discriminator(torch.cat([p_obs, e_obs]), both_extra)
        policy_estimate, expert_estimate = estimates[:n], estimates[n:]
        d_loss = discriminator_loss(expert_estimate, policy_estimate, self.epsilon)
        total = d_loss
        gp = torch.zeros((), dtype=d_loss.dtype, device=d_loss.device)
        if self.gradient_penalty_weight > 0.0:
            gp = self.compute_gradient_penalty(p_obs, e_obs, p_extra, e_extra)
            total = d_loss + self.gradient_penalty_weight * gp
        for param in self._parameters:  # zero_grad(set_to_none=True) without its per-call overhead
            param.grad = None
        total.backward()
        with torch.no_grad():
            return torch.stack([total, d_loss, policy_estimate.mean(), expert_estimate.mean(), gp])

    def _update(self, p_obs: torch.Tensor, p_extra: torch.Tensor | None, e_obs: torch.Tensor,
                e_extra: torch.Tensor | None) -> dict[str, float]:
        """:meth:`update` on checked tensors: the normaliser's update, :meth:`interpolate`'s draw (when the
        penalty is on), the loss and gradients by hand (:func:`discriminator_step_gradients`: the policy,
        expert and interpolated rows in one pass, no autograd graph), one fused Adam step; the statistics
        are read back in one transfer."""
        self._update_normalizer_from(p_obs, e_obs)
        interp_obs = interp_extra = None
        if self.gradient_penalty_weight > 0.0:
            interp_obs, interp_extra = self.interpolate(p_obs, e_obs, p_extra, e_extra)
        values = discriminator_step_gradients(
            self.discriminator, p_obs, p_extra, e_obs, e_extra, interp_obs, interp_extra,
            self.gradient_penalty_weight, self.epsilon, self.gradient_penalty_on_actions).tolist()
        fused_adam_step(self.optimizer)
        loss, d_value, p_mean, e_mean, gp_value = (float(v) for v in values)
        return {
            "loss": loss,
            "discriminator_loss": d_value,
            "policy_estimate": p_mean,
            "expert_estimate": e_mean,
            "gradient_penalty": gp_value,
            "gradient_penalty_loss": self.gradient_penalty_weight * gp_value,
        }

    def update_from_policy_batch(self, policy_obs: np.ndarray, policy_actions: np.ndarray | None = None,
                                 policy_dones: np.ndarray | None = None,
                                 rng: np.random.Generator | None = None) -> dict[str, float]:
        """:meth:`update` with an equal-size expert batch from :meth:`sample_expert` (ML-Agents ``update``).

        ``rng`` defaults to the signal's own seeded generator (saved by :meth:`state_dict`).
        """
        po = self._check_obs(policy_obs, "policy_obs")
        n = po.shape[0]
        if n == 0:
            raise ValueError("the policy batch is empty")
        p_extra = self._extra(n, policy_actions, policy_dones, "policy")
        # sample_expert's draw, indexing the demonstrations already held as tensors
        idx = torch.from_numpy((self._np_rng if rng is None else rng).integers(0, self.expert_obs.shape[0], size=n))
        e_obs = self._expert_obs_t[idx.to(self.device)]
        e_extra = None if self._expert_extra_t is None else self._expert_extra_t[idx.to(self.device)]
        return self._update(self._tensor(po), p_extra, e_obs, e_extra)

    # ----------------------------------------------------------------------------------------- checkpoints
    def state_dict(self) -> dict[str, Any]:
        """Discriminator (with normaliser), optimizer and RNG states; ``torch.save``-able."""
        return {
            "discriminator": self.discriminator.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "torch_generator": self._torch_gen.get_state(),
            "numpy_rng": self._np_rng.bit_generator.state,
            "config": {"obs_dim": self.obs_dim, "action_dim": self.action_dim, "use_actions": self.use_actions,
                       "use_dones": self.use_dones},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` into a signal built with the same shapes and settings."""
        cfg = state.get("config", {})
        mine = {"obs_dim": self.obs_dim, "action_dim": self.action_dim, "use_actions": self.use_actions,
                "use_dones": self.use_dones}
        for key, value in cfg.items():
            if mine.get(key) != value:
                raise ValueError(f"checkpoint has {key}={value!r}, this signal {mine.get(key)!r}")
        self.discriminator.load_state_dict(state["discriminator"])
        self.optimizer.load_state_dict(state["optimizer"])
        for group in self.optimizer.param_groups:  # a checkpoint saved with another Adam implementation
            group["fused"], group["foreach"] = True, None
        self._torch_gen.set_state(state["torch_generator"])
        self._np_rng.bit_generator.state = state["numpy_rng"]

