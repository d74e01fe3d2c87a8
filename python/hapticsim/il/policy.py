"""The actor-critic policy with one value head per reward signal (ML-Agents' ``TorchPPOOptimizer`` critic).

Part of :mod:`hapticsim.il.trainer` (its module docstring describes the whole trainer).
"""

from __future__ import annotations

from typing import Any

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

__all__ = ["MultiHeadActorCriticPolicy"]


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
