"""Export the deterministic actor of a PPO/GuidedPPO model to ONNX.

The exported graph maps a raw observation batch ``obs`` (float32, (N, obs_dim), dynamic N) to
``actions`` (float32, (N, act_dim)): the observation normalisation (``(obs - mean) / sqrt(var + eps)``
clipped to +-clip_obs, SB3 ``VecNormalize`` semantics) folded in as constants when ``obs_rms`` is given,
the actor MLP, the mean action of the Gaussian (SB3 ``deterministic=True``), and the clip to the action
space bounds that SB3's ``predict`` applies for Box actions. Exported with the TorchScript-based
``torch.onnx.export`` (``dynamo=False``), opset 17. :func:`check_onnx` compares onnxruntime with SB3's
own ``predict`` (an independent reference path) on random observations.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hapticsim.errors import ArtifactError
from hapticsim.il.artifacts import ObsRMS, find_model, load_model, load_obs_rms

OPSET = 17


class DeterministicActor(nn.Module):
    """obs -> clip(action_net(mlp_actor(features(normalise(obs)))), low, high)."""

    low: torch.Tensor  # buffers (register_buffer), declared for the type checker
    high: torch.Tensor
    mean: torch.Tensor
    inv_std: torch.Tensor

    def __init__(self, policy: Any, obs_rms: ObsRMS | None = None) -> None:
        super().__init__()
        if getattr(policy, "squash_output", False) or getattr(policy, "use_sde", False):
            raise ArtifactError("export supports Gaussian policies without gSDE/squashing only")
        self.features_extractor = policy.pi_features_extractor
        self.mlp_extractor = policy.mlp_extractor
        self.action_net = policy.action_net
        space = policy.action_space
        self.register_buffer("low", torch.as_tensor(np.asarray(space.low, dtype=np.float32)))
        self.register_buffer("high", torch.as_tensor(np.asarray(space.high, dtype=np.float32)))
        self.normalize = obs_rms is not None
        if obs_rms is not None:
            self.register_buffer("mean", torch.as_tensor(np.asarray(obs_rms.mean, dtype=np.float32)))
            inv_std = 1.0 / np.sqrt(np.asarray(obs_rms.var, dtype=np.float64) + obs_rms.epsilon)
            self.register_buffer("inv_std", torch.as_tensor(inv_std.astype(np.float32)))
            self.clip_obs = float(obs_rms.clip_obs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs.float()
        if self.normalize:
            x = torch.clamp((x - self.mean) * self.inv_std, -self.clip_obs, self.clip_obs)
        features = self.features_extractor(x)
        latent_pi = self.mlp_extractor.forward_actor(features)
        return torch.maximum(torch.minimum(self.action_net(latent_pi), self.high), self.low)


def _resolve(model_path_or_model: Any, obs_rms: ObsRMS | str | os.PathLike[str] | None,
             device: str = "cpu") -> tuple[Any, ObsRMS | None]:
    if isinstance(model_path_or_model, (str, os.PathLike)):
        path = find_model(model_path_or_model)
        model = load_model(path, device=device)
        if obs_rms is None:
            obs_rms = load_obs_rms(path.parent)
            if obs_rms is None and Path(model_path_or_model).is_dir():
                obs_rms = load_obs_rms(model_path_or_model)
    else:
        model = model_path_or_model
    if obs_rms is not None and not isinstance(obs_rms, ObsRMS):
        obs_rms = load_obs_rms(obs_rms)
    return model, obs_rms


def export_onnx(model_path_or_model: Any, out_path: str | os.PathLike[str],
                obs_rms: ObsRMS | str | os.PathLike[str] | None = None) -> Path:
    """Write the deterministic actor (normalisation folded in) to ``out_path`` as ONNX; returns the path.

    A path argument loads the model (run directory or zip) and, when ``obs_rms`` is None, the
    ``obs_rms.npz`` beside it."""
    model, rms = _resolve(model_path_or_model, obs_rms)
    policy = model.policy
    policy.set_training_mode(False)
    actor = DeterministicActor(policy, rms).to("cpu").eval()
    obs_dim = int(np.prod(model.observation_space.shape))
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    dummy = torch.zeros(1, obs_dim, dtype=torch.float32)
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the TorchScript exporter (no onnxscript needed)
        torch.onnx.export(actor, (dummy,), str(out), input_names=["obs"], output_names=["actions"],
                          dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}}, opset_version=OPSET,
                          dynamo=False)
    policy.to(model.device)
    return out


def sample_observations(obs_dim: int, n: int, seed: int, obs_rms: ObsRMS | None) -> np.ndarray:
    """Test observations: around the normaliser's mean with 3x its spread (so clipping is exercised)."""
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((n, obs_dim)) * 3.0
    if obs_rms is None:
        return z.astype(np.float32)
    sampled: np.ndarray = (obs_rms.mean + z * np.sqrt(obs_rms.var + obs_rms.epsilon)).astype(np.float32)
    return sampled


def check_onnx(model: Any, onnx_path: str | os.PathLike[str], n: int = 1000, seed: int = 0,
               obs_rms: ObsRMS | str | os.PathLike[str] | None = None) -> float:
    """Max |onnxruntime - SB3 predict(normalise(obs), deterministic=True)| over ``n`` random observations."""
    import onnxruntime as ort

    model, rms = _resolve(model, obs_rms)
    obs_dim = int(np.prod(model.observation_space.shape))
    obs = sample_observations(obs_dim, n, seed, rms)
    x = rms.normalize(obs) if rms is not None else obs
    expected, _ = model.predict(x, deterministic=True)
    session = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    (got,) = session.run(["actions"], {"obs": obs})
    return float(np.max(np.abs(np.asarray(got, dtype=np.float64) - np.asarray(expected, dtype=np.float64))))
