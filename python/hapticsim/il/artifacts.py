"""A training run's files, read and written without pickle: models, normaliser statistics, checkpoints.

This module sits below training (:mod:`hapticsim.il.train`), export (:mod:`hapticsim.il.export`) and
evaluation (:mod:`hapticsim.eval`): they all read and write the run folder through it.

**Models.** A model zip is stable-baselines3's format (``model.save``): a ``data`` member (JSON whose
non-JSON values are cloudpickled under ``":serialized:"`` keys) and ``policy.pth`` (a ``torch.save``'d state
dict). SB3's ``load`` unpickles the ``":serialized:"`` entries, so a crafted zip runs code when loaded.
:func:`load_model` never does: it reads ``policy.pth`` with ``torch.load(weights_only=True)`` (tensors only),
takes the network's layer sizes from the tensors' shapes, reads only the plain-JSON parts of ``data``
(never a ``":serialized:"`` entry), checks all of it against the run's manifest when there is one (the
layers of ``network_settings``, the observation length of ``env_config``), and rebuilds the policy
(:class:`~hapticsim.il.policy.MultiHeadActorCriticPolicy`) from that description.
"""

from __future__ import annotations

import io
import json
import os
import pickle  # only for its exception type: torch.load(weights_only=True) raises UnpicklingError
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion import observation_space
from hapticsim.errors import ArtifactError
from hapticsim.il.config import load_config
from hapticsim.il.trainer import MultiHeadActorCriticPolicy

__all__ = ["InferenceModel", "PolicySpec", "find_manifest", "load_model", "policy_spec", "read_manifest"]

MANIFEST_FILE = "manifest.json"
# Bound on what one member of a model zip may expand to (a policy of 1e8 float32 parameters is 0.4 GB).
MAX_MEMBER_BYTES = 1 << 30
# Activation classes a model's ``data`` may name (as SB3 writes them: str(class)); nothing else is built.
_ACTIVATIONS: dict[str, type[nn.Module]] = {
    str(cls): cls for cls in (nn.Tanh, nn.ReLU, nn.SiLU, nn.ELU, nn.LeakyReLU, nn.GELU, nn.Sigmoid, nn.Softplus,
                              nn.Mish, nn.Hardswish, nn.Identity)
}
# The action space of every hapticsim task (envs.pipe_insertion, envs.vec_env): Box(-1, 1, (3,)).
ACTION_LOW, ACTION_HIGH = -1.0, 1.0


# --------------------------------------------------------------------------------------------- manifests
def read_manifest(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A checkpoint's ``manifest.json`` as a mapping; :class:`ArtifactError` naming the file if it is empty,
    not JSON or not a JSON object."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ArtifactError(f"{path}: not a manifest (not UTF-8 text: {exc.reason})") from None
    if not text.strip():
        raise ArtifactError(f"{path}: the manifest is empty")
    try:
        manifest = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ArtifactError(f"{path}: the manifest is not valid JSON ({_short(exc)})") from None
    if not isinstance(manifest, dict):
        raise ArtifactError(f"{path}: the manifest must be a JSON object, got {type(manifest).__name__}")
    return manifest


def find_manifest(model_path: str | os.PathLike[str]) -> Path | None:
    """The manifest of the run that wrote ``model_path``: the one beside it (a checkpoint's ``model.zip``),
    else the newest checkpoint's in its folder (``final_model.zip`` is a copy of the newest checkpoint's
    model); None when there is none."""
    parent = Path(model_path).parent
    if (parent / MANIFEST_FILE).is_file():
        return parent / MANIFEST_FILE
    found = sorted((parent / "checkpoints").glob(f"step-*/{MANIFEST_FILE}"))
    found = [p for p in found if not p.parent.name.endswith(".tmp")]
    return found[-1] if found else None


def _short(exc: BaseException, limit: int = 200) -> str:
    text = str(exc) or type(exc).__name__
    return text if len(text) <= limit else text[:limit] + "..."


# --------------------------------------------------------------------------------------------- models
@dataclass(frozen=True)
class PolicySpec:
    """What rebuilds a policy network: read from tensor shapes and plain JSON, never from a pickle."""

    obs_dim: int
    act_dim: int
    pi: tuple[int, ...]
    vf: tuple[int, ...]
    n_value_heads: int
    activation: type[nn.Module]
    share_features_extractor: bool = True


class InferenceModel:
    """A trained policy for inference: what evaluation and export use of an SB3 model (``policy``,
    ``observation_space``, ``action_space``, ``device``, ``predict``), without the algorithm."""

    def __init__(self, policy: Any, path: Path | None = None) -> None:
        self.policy = policy
        self.path = path
        self.observation_space = policy.observation_space
        self.action_space = policy.action_space
        self.device = policy.device

    def predict(self, observation: np.ndarray, deterministic: bool = False) -> tuple[np.ndarray, None]:
        """SB3's ``predict``: actions for an observation batch, clipped to the action space."""
        actions, _ = self.policy.predict(observation, deterministic=deterministic)
        return np.asarray(actions), None


def _read_member(z: zipfile.ZipFile, name: str, path: Path) -> bytes:
    try:
        info = z.getinfo(name)
    except KeyError:
        raise ArtifactError(f"{path}: not a model zip (no {name!r} member)") from None
    if info.file_size > MAX_MEMBER_BYTES:
        raise ArtifactError(f"{path}: member {name!r} expands to {info.file_size} bytes (limit {MAX_MEMBER_BYTES})")
    try:
        return z.read(name)
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, NotImplementedError) as exc:
        raise ArtifactError(f"{path}: member {name!r} cannot be read ({_short(exc)})") from None


def read_state_dict(data: bytes, where: str, device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
    """A ``torch.save``'d state dict read with ``weights_only=True`` (tensors, numbers, plain containers:
    nothing else is unpickled); :class:`ArtifactError` naming ``where`` otherwise."""
    try:
        state = torch.load(io.BytesIO(data), map_location=device, weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, TypeError, AttributeError,
            zipfile.BadZipFile) as exc:
        raise ArtifactError(f"{where}: not a plain state dict of tensors ({_short(exc)})") from None
    if not isinstance(state, Mapping) or not all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                                 for k, v in state.items()):
        raise ArtifactError(f"{where}: expected a mapping of parameter names to tensors")
    return dict(state)


def _plain(value: Any) -> Any:
    """A ``data`` entry's plain-JSON part: SB3 stores a non-JSON value as a dict with ``":serialized:"`` (a
    pickle, never decoded here) and copies of its JSON-serialisable attributes; only those copies are kept."""
    if isinstance(value, dict):
        return {k: v for k, v in value.items() if not (isinstance(k, str) and k.startswith(":"))}
    return value


def _layers(state: Mapping[str, torch.Tensor], prefix: str, where: str) -> tuple[list[int], int]:
    """Hidden layer widths of the Sequential of Linear layers under ``prefix``, and its input width (-1: none)."""
    weights: dict[int, torch.Tensor] = {}
    for key, value in state.items():
        if key.startswith(prefix) and key.endswith(".weight"):
            index = key[len(prefix):-len(".weight")]
            if not index.isdigit() or value.dim() != 2:
                raise ArtifactError(f"{where}: unexpected parameter {key!r} {tuple(value.shape)}")
            weights[int(index)] = value
    ordered = [weights[i] for i in sorted(weights)]
    return [int(w.shape[0]) for w in ordered], (int(ordered[0].shape[1]) if ordered else -1)


def _shape_of(state: Mapping[str, torch.Tensor], key: str, dims: int, where: str) -> tuple[int, ...]:
    if key not in state:
        raise ArtifactError(f"{where}: no parameter {key!r} (not an actor-critic policy of hapticsim/SB3)")
    shape = tuple(int(s) for s in state[key].shape)
    if len(shape) != dims:
        raise ArtifactError(f"{where}: parameter {key!r} has shape {shape}, expected {dims} dimensions")
    return shape


def policy_spec(state: Mapping[str, torch.Tensor], data: Mapping[str, Any], where: str) -> PolicySpec:
    """The network described by a policy state dict and the plain-JSON entries of a model's ``data``."""
    if data.get("use_sde"):
        raise ArtifactError(f"{where}: gSDE policies are not supported")
    kwargs = _plain(data.get("policy_kwargs", {}))
    if not isinstance(kwargs, dict):
        raise ArtifactError(f"{where}: policy_kwargs must be a mapping")
    if kwargs.get("squash_output"):
        raise ArtifactError(f"{where}: squashed-output policies are not supported")
    extractor = kwargs.get("features_extractor_class")
    if extractor is not None and "FlattenExtractor" not in str(extractor):
        raise ArtifactError(f"{where}: features extractor {str(extractor)[:100]!r} is not supported (only "
                            "SB3's FlattenExtractor)")
    activation_name = kwargs.get("activation_fn")
    if activation_name is None:
        activation: type[nn.Module] = nn.Tanh  # SB3 ActorCriticPolicy's default
    elif activation_name in _ACTIVATIONS:
        activation = _ACTIVATIONS[str(activation_name)]
    else:
        raise ArtifactError(f"{where}: activation {str(activation_name)[:100]!r} is not one of the supported "
                            f"({', '.join(c.__name__ for c in _ACTIVATIONS.values())})")
    share = kwargs.get("share_features_extractor", True)
    pi, pi_in = _layers(state, "mlp_extractor.policy_net.", where)
    vf, vf_in = _layers(state, "mlp_extractor.value_net.", where)
    act_dim, latent_pi = _shape_of(state, "action_net.weight", 2, where)
    heads, latent_vf = _shape_of(state, "value_net.weight", 2, where)
    (log_std_dim,) = _shape_of(state, "log_std", 1, where)
    obs_dim = pi_in if pi_in > 0 else (vf_in if vf_in > 0 else latent_pi)
    if (pi and pi[-1] != latent_pi) or (vf and vf[-1] != latent_vf) or log_std_dim != act_dim:
        raise ArtifactError(f"{where}: the policy's parameter shapes do not fit together")
    return PolicySpec(obs_dim=obs_dim, act_dim=act_dim, pi=tuple(pi), vf=tuple(vf), n_value_heads=heads,
                      activation=activation, share_features_extractor=bool(share))


def _check_against_manifest(spec: PolicySpec, manifest_path: Path) -> spaces.Box | None:
    """Check ``spec`` against the run's manifest (``network_settings`` layers, ``env_config`` observation
    length, make_guided_ppo's SiLU); return the run's observation space."""
    manifest = read_manifest(manifest_path)
    try:
        env = EnvConfig(**manifest["env_config"]) if "env_config" in manifest else None
    except (TypeError, ValueError) as exc:
        raise ArtifactError(f"{manifest_path}: env_config: {_short(exc)}") from None
    if "config" in manifest:
        if not isinstance(manifest["config"], str):
            raise ArtifactError(f"{manifest_path}: config: expected the configuration's YAML text")
        try:
            config = load_config(manifest["config"])
            name = manifest.get("behavior")
            settings = config.behavior(name) if name is not None else config.group_settings(manifest["group"])
        except (KeyError, ValueError) as exc:
            raise ArtifactError(f"{manifest_path}: config: {_short(exc)}") from None
        net = settings.network_settings
        expected = (net.hidden_units,) * net.num_layers
        if spec.pi != expected or spec.vf != expected:
            raise ArtifactError(f"{manifest_path}: the model's layers (actor {list(spec.pi)}, critic {list(spec.vf)}) "
                                f"are not the run's network_settings ({net.num_layers} x {net.hidden_units})")
        if spec.activation is not nn.SiLU:
            raise ArtifactError(f"{manifest_path}: the model's activation {spec.activation.__name__} is not the "
                                "run's (SiLU)")
    if env is None:
        return None
    if env.obs_dim != spec.obs_dim:
        raise ArtifactError(f"{manifest_path}: the model takes {spec.obs_dim} observation values, the run's "
                            f"env_config {env.obs_dim} ({env.obs_mode}, {env.distance_obs})")
    return observation_space(env)


def _floats(text: Any) -> list[float] | None:
    """The numbers of an array's str() (``'[-1. -1. -1.]'``) as SB3 copies it into ``data``; None if not one."""
    if not isinstance(text, str) or len(text) > 10_000:
        return None
    try:
        return [float(v) for v in text.strip().strip("[]").split()]
    except ValueError:
        return None


def _data_json(z: zipfile.ZipFile, path: Path) -> dict[str, Any]:
    if "data" not in z.namelist():
        return {}
    try:
        data = json.loads(_read_member(z, "data", path).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ArtifactError(f"{path}: its 'data' member is not JSON ({_short(exc)})") from None
    if not isinstance(data, dict):
        raise ArtifactError(f"{path}: its 'data' member must be a JSON object")
    return data


def load_model(model_path: str | os.PathLike[str], device: str = "cpu") -> InferenceModel:
    """The policy of an SB3 ``PPO``/``GuidedPPO`` zip for inference, loaded without unpickling anything
    (module docstring); :class:`ArtifactError` naming the file when it cannot be used."""
    path = Path(model_path)
    try:
        with zipfile.ZipFile(path) as z:
            data = _data_json(z, path)
            state = read_state_dict(_read_member(z, "policy.pth", path), f"{path}: policy.pth")
    except zipfile.BadZipFile as exc:
        raise ArtifactError(f"{path}: not a model zip ({_short(exc)})") from None
    spec = policy_spec(state, data, f"{path}: policy.pth")
    manifest = find_manifest(path)
    obs_space = _check_against_manifest(spec, manifest) if manifest is not None else None
    if obs_space is None:
        obs_space = spaces.Box(-np.inf, np.inf, (spec.obs_dim,), dtype=np.float32)
    act_space = spaces.Box(ACTION_LOW, ACTION_HIGH, (spec.act_dim,), dtype=np.float32)
    saved = _plain(data.get("action_space", {}))
    if isinstance(saved, dict) and "_shape" in saved and list(saved["_shape"]) != [spec.act_dim]:
        raise ArtifactError(f"{path}: action space of shape {saved['_shape']}, the policy has {spec.act_dim}")
    if isinstance(saved, dict) and (_floats(saved.get("low")) not in (None, [ACTION_LOW] * spec.act_dim)
                                    or _floats(saved.get("high")) not in (None, [ACTION_HIGH] * spec.act_dim)):
        raise ArtifactError(f"{path}: the model's action space ({str(saved.get('low'))[:40]} to "
                            f"{str(saved.get('high'))[:40]}) is not hapticsim's [-1, 1]")
    with torch.random.fork_rng(devices=[]):  # building the network draws initial weights: keep the caller's RNG
        policy = MultiHeadActorCriticPolicy(
            obs_space, act_space, lambda _: 0.0, net_arch={"pi": list(spec.pi), "vf": list(spec.vf)},
            activation_fn=spec.activation, n_value_heads=spec.n_value_heads, ortho_init=False,
            share_features_extractor=spec.share_features_extractor)
    try:
        policy.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        raise ArtifactError(f"{path}: policy.pth does not fit the network it describes ({_short(exc)})") from None
    policy = policy.to(device)
    policy.set_training_mode(False)
    return InferenceModel(policy, path)

