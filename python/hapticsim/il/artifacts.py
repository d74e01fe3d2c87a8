"""A training run's files, read without unpickling anything: models, normaliser statistics, checkpoints.

This module sits below training (:mod:`hapticsim.il.train`), export (:mod:`hapticsim.il.export`) and
evaluation (:mod:`hapticsim.eval`): they all read and write the run folder through it.

**Models.** A model zip is stable-baselines3's format (``model.save``): a ``data`` member (JSON whose
non-JSON values are cloudpickled under ``":serialized:"`` keys) and ``policy.pth`` (a ``torch.save``'d state
dict). SB3's ``load`` unpickles the ``":serialized:"`` entries, so a crafted zip runs code when loaded.
:func:`load_model` never does: it reads ``policy.pth`` with ``torch.load(weights_only=True)`` (tensors only),
takes the network's layer sizes from the tensors' shapes, reads only the plain-JSON parts of ``data``
(never a ``":serialized:"`` entry), checks all of it against the run's manifest when there is one (the
layers of ``network_settings``, the observation length of ``env_config``), and rebuilds the policy
(:class:`~hapticsim.il.policy.MultiHeadActorCriticPolicy`) from that description. Training still writes
SB3's format (``model.save``), so a user's own runs load with SB3 as well.

**Normaliser statistics** (SB3 ``VecNormalize`` semantics: ``clip((obs - mean) / sqrt(var + epsilon),
-clip_obs, clip_obs)``): one ``.npz`` schema (``np.load(allow_pickle=False)``), written by
:meth:`ObsRMS.save` (``obs_rms.npz``) and by training (``checkpoints/*/vecnormalize.npz``,
``final_vecnormalize.npz``)::

    format      int, NORMALISER_FORMAT (1)
    obs_mean    (obs_dim,) float64        obs_var (obs_dim,) float64        obs_count float64
    clip_obs    float64                   epsilon float64
    ret_mean, ret_var, ret_count, returns  the return statistics (training's files only; needed to resume)

Files written before this schema still load: ``obs_rms.npz`` with ``mean``/``var``/``count`` (and optional
``clip_obs``/``epsilon``), and training's files without ``clip_obs``/``epsilon``, which then take the values
training always used, 5 (ML-Agents' clamp, :func:`~hapticsim.il.trainer.make_guided_ppo`) and 1e-8 (SB3's).

**Checkpoints**: :func:`find_checkpoints` lists a run folder's complete checkpoints
(``checkpoints/step-NNNNNNNNN/`` with a ``manifest.json``; :mod:`hapticsim.il.train` writes them).
"""

from __future__ import annotations

import io
import json
import math
import os
import pickle  # only for its exception type: torch.load(weights_only=True) raises UnpicklingError
import struct
import warnings
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecNormalize
from torch import nn

from hapticsim.errors import ArtifactError, HapticsimError
from hapticsim.il.config import load_config_text
from hapticsim.il.devices import resolve_device
from hapticsim.il.env_factory_6d import env_config_from_dict, observation_space_for
from hapticsim.il.policy import MultiHeadActorCriticPolicy

__all__ = [
    "NORMALISER_FORMAT",
    "OBS_RMS_FILE",
    "OBS_RMS_FILES",
    "InferenceModel",
    "ObsRMS",
    "PolicySpec",
    "find_checkpoints",
    "find_manifest",
    "find_model",
    "load_model",
    "load_obs_rms",
    "load_vec_normalize",
    "policy_spec",
    "read_json_text",
    "read_manifest",
    "read_state_dict",
    "read_torch",
    "run_deterministic",
    "save_vec_normalize",
]

MANIFEST_FILE = "manifest.json"
NORMALISER_FORMAT = 1
OBS_RMS_FILE = "obs_rms.npz"
# looked up in this order in the model's directory (the last two are written by hapticsim.il.train)
OBS_RMS_FILES = (OBS_RMS_FILE, "final_vecnormalize.npz", "vecnormalize.npz")
# what files without clip_obs/epsilon were written with (make_guided_ppo's VecNormalize; SB3's epsilon)
LEGACY_CLIP_OBS, LEGACY_EPSILON = 5.0, 1e-8
# Bound on what one member of a model zip may expand to (a policy of 1e8 float32 parameters is 0.4 GB).
MAX_MEMBER_BYTES = 1 << 30
MAX_PARAMETERS = MAX_MEMBER_BYTES // 4  # what a member of that size holds as float32
MAX_NORMALISER_BYTES = 64 << 20
MAX_JSON_BYTES = 16 << 20  # a manifest holds a configuration's text; state.json the generators' states
# Activation classes a model's ``data`` may name (as SB3 writes them: str(class)); nothing else is built.
_ACTIVATIONS: dict[str, type[nn.Module]] = {
    str(cls): cls for cls in (nn.Tanh, nn.ReLU, nn.SiLU, nn.ELU, nn.LeakyReLU, nn.GELU, nn.Sigmoid, nn.Softplus,
                              nn.Mish, nn.Hardswish, nn.Identity)
}
# The action space of every hapticsim task (envs.pipe_insertion, envs.vec_env): Box(-1, 1, (3,)).
ACTION_LOW, ACTION_HIGH = -1.0, 1.0


# What the readers below this module (zipfile and zlib, numpy's .npy header parser, torch's zip reader and
# weights-only unpickler) raise on damaged or hostile bytes: an encrypted or unsupported zip member
# (RuntimeError, NotImplementedError), a truncated pickle (struct.error, EOFError, IndexError), a pickle
# naming a missing memo entry (KeyError), a header that is not a literal (ValueError, SyntaxError) ...
READER_ERRORS: tuple[type[Exception], ...] = (
    OSError, EOFError, ValueError, TypeError, KeyError, IndexError, AttributeError, RuntimeError,
    NotImplementedError, RecursionError, OverflowError, SyntaxError, struct.error, zlib.error,
    zipfile.BadZipFile, pickle.UnpicklingError)


@contextmanager
def refused_as_artifact(what: str) -> Iterator[None]:
    """Turn what a low-level reader raises inside the block (:data:`READER_ERRORS`) into an
    :class:`ArtifactError` reading ``"<what> (<reason>)"``; ``what`` names the file. The project's own errors
    pass through unchanged. The one place the readers' exceptions are mapped: a damaged file cannot escape as
    another exception type."""
    try:
        yield
    except HapticsimError:
        raise
    except READER_ERRORS as exc:
        reason = _short(exc)
        if isinstance(exc, (LookupError, struct.error)):  # "0", "pop from empty list": say what it was
            name = "struct.error" if isinstance(exc, struct.error) else type(exc).__name__
            reason = f"damaged data: {name} {reason}"
        raise ArtifactError(f"{what} ({reason})") from None


# --------------------------------------------------------------------------------------------- manifests


def read_json_text(path: Path, what: str) -> str:
    """The UTF-8 text of a run's JSON file (at most MAX_JSON_BYTES); ArtifactError naming it otherwise, and
    the OSError of a missing file."""
    with open(path, "rb") as fh:
        raw = fh.read(MAX_JSON_BYTES + 1)
    if len(raw) > MAX_JSON_BYTES:
        raise ArtifactError(f"{path}: larger than {MAX_JSON_BYTES} bytes, not a {what}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ArtifactError(f"{path}: not a {what} (not UTF-8 text: {exc.reason})") from None


def read_manifest(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A checkpoint's ``manifest.json`` as a mapping; :class:`ArtifactError` naming the file if it is empty,
    not JSON or not a JSON object."""
    path = Path(path)
    text = read_json_text(path, "manifest")
    if not text.strip():
        raise ArtifactError(f"{path}: the manifest is empty")
    try:
        manifest = json.loads(text)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError; an integer of over 4300 digits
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


def find_checkpoints(out_dir: str | os.PathLike[str]) -> list[tuple[int, Path]]:
    """Complete checkpoints of a run folder, (step, folder), oldest first: the ``checkpoints/step-N`` folders
    holding a ``manifest.json`` (written last, in a ``.tmp`` folder renamed when complete). The step is the
    folder's name; the files inside are read (and checked) only when the checkpoint is loaded."""
    root = Path(out_dir) / "checkpoints"
    found = []
    if root.is_dir():
        for d in root.iterdir():
            step = d.name[len("step-"):]
            if d.name.startswith("step-") and step.isdigit() and d.is_dir() and (d / MANIFEST_FILE).is_file():
                found.append((int(step), d))
    return sorted(found)


def run_deterministic(model_path: str | os.PathLike[str]) -> bool | None:
    """``network_settings.deterministic`` of the run that wrote ``model_path`` (its manifest,
    :func:`find_manifest`); None when there is no manifest."""
    path = find_manifest(model_path)
    if path is None:
        return None
    return bool(_manifest_settings(read_manifest(path), path).network_settings.deterministic)


def _manifest_settings(manifest: Mapping[str, Any], path: Path) -> Any:
    """The trainer settings the run of ``manifest`` trained with (its ``config`` and ``behavior``/``group``)."""
    text = manifest.get("config")
    if not isinstance(text, str):
        raise ArtifactError(f"{path}: config: expected the configuration's YAML text")
    try:
        config = load_config_text(text)  # text only: a manifest cannot make hapticsim read a file
        name = manifest.get("behavior")
        if name is not None:
            if not isinstance(name, str):
                raise ArtifactError(f"{path}: behavior: expected a behavior name, got {_short_value(name)}")
            return config.behavior(name)
        group = manifest.get("group")
        if not isinstance(group, str):
            raise ArtifactError(f"{path}: group: expected a group name, got {_short_value(group)}")
        return config.group_settings(group)
    except ArtifactError:
        raise
    except ValueError as exc:
        raise ArtifactError(f"{path}: config: {_short(exc)}") from None


def _short(exc: BaseException, limit: int = 200) -> str:
    """An exception's message as one line of at most ``limit`` characters (torch's are several lines)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= limit else text[:limit] + "..."


def _short_value(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:80] + "..."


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


def check_member_sizes(info: zipfile.ZipInfo, path: Path, limit: int) -> None:
    """Refuse a zip member that expands beyond ``limit`` bytes, or claims more compressed bytes than the whole
    archive holds (damaged: zipfile would allocate a buffer of the claimed size to read it)."""
    if info.file_size > limit:
        raise ArtifactError(f"{path}: member {info.filename!r} expands to {info.file_size} bytes (limit {limit})")
    archive_bytes = path.stat().st_size
    if info.compress_size > archive_bytes:
        raise ArtifactError(f"{path}: member {info.filename!r} claims {info.compress_size} compressed bytes, the "
                            f"file has {archive_bytes} (damaged)")


def _read_member(z: zipfile.ZipFile, name: str, path: Path) -> bytes:
    try:
        info = z.getinfo(name)
    except KeyError:
        raise ArtifactError(f"{path}: not a model zip (no {name!r} member)") from None
    check_member_sizes(info, path, MAX_MEMBER_BYTES)
    with refused_as_artifact(f"{path}: member {name!r} cannot be read"):
        return z.read(name)


def read_torch(data: bytes | Path, where: str, device: str | torch.device = "cpu") -> Any:
    """What ``torch.save`` wrote, read with ``weights_only=True`` (tensors, numbers, strings and plain
    containers: nothing else is unpickled); :class:`ArtifactError` naming ``where`` otherwise."""
    if isinstance(data, Path):
        if not data.is_file():
            raise ArtifactError(f"{where}: missing")
        if data.stat().st_size > MAX_MEMBER_BYTES:
            raise ArtifactError(f"{where}: larger than {MAX_MEMBER_BYTES} bytes")
    with refused_as_artifact(f"{where}: not a plain state dict of tensors"), warnings.catch_warnings():
        # a damaged file's protocol byte: torch warns, then refuses it (an ArtifactError, which says enough)
        warnings.filterwarnings("ignore", message="Detected pickle protocol", category=UserWarning)
        return torch.load(data if isinstance(data, Path) else io.BytesIO(data), map_location=device,
                          weights_only=True)


def read_state_dict(data: bytes, where: str, device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
    """A module's state dict (names to tensors) read with :func:`read_torch`."""
    state = read_torch(data, where, device)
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
    parameters = sum(t.numel() for t in state.values())  # a stride-0 view can claim far more than its file
    if parameters > MAX_PARAMETERS:
        raise ArtifactError(f"{where}: {parameters} parameters, more than the {MAX_PARAMETERS} a policy may have")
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
    elif isinstance(activation_name, str) and activation_name in _ACTIVATIONS:
        activation = _ACTIVATIONS[activation_name]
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
        env = env_config_from_dict(manifest["env_config"]) if "env_config" in manifest else None
    except (TypeError, ValueError) as exc:
        raise ArtifactError(f"{manifest_path}: env_config: {_short(exc)}") from None
    if "config" in manifest:
        settings = _manifest_settings(manifest, manifest_path)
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
    return observation_space_for(env)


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
    raw = _read_member(z, "data", path)
    try:
        data = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError) as exc:  # not UTF-8, not JSON, an integer of over 4300 digits
        raise ArtifactError(f"{path}: its 'data' member is not JSON ({_short(exc)})") from None
    if not isinstance(data, dict):
        raise ArtifactError(f"{path}: its 'data' member must be a JSON object")
    return data


def load_model(model_path: str | os.PathLike[str], device: str = "cpu") -> InferenceModel:
    """The policy of an SB3 ``PPO``/``GuidedPPO`` zip for inference, loaded without unpickling anything
    (module docstring); :class:`ArtifactError` naming the file when it cannot be used."""
    device = resolve_device(device)
    path = Path(model_path)
    with refused_as_artifact(f"{path}: not a model zip"):
        with zipfile.ZipFile(path) as z:
            data = _data_json(z, path)
            state = read_state_dict(_read_member(z, "policy.pth", path), f"{path}: policy.pth")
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



def find_model(run_dir_or_model_path: str | os.PathLike[str]) -> Path:
    """The model zip: the path itself, or in a run directory ``final_model.zip``/``model.zip``/``policy.zip``,
    else the newest zip in it, else the newest below it (a run without a final model: its newest
    checkpoint's)."""
    p = Path(run_dir_or_model_path)
    if p.is_file():
        return p
    if not p.is_dir():
        if p.with_suffix(".zip").is_file():
            return p.with_suffix(".zip")
        raise ArtifactError(f"{p}: no such model file or run directory")
    for name in ("final_model.zip", "model.zip", "policy.zip"):
        if (p / name).is_file():
            return p / name
    zips = sorted(p.glob("*.zip"), key=lambda z: z.stat().st_mtime)
    if not zips:
        zips = sorted(p.rglob("*.zip"), key=lambda z: z.stat().st_mtime)
    if not zips:
        raise ArtifactError(f"{p}: no model .zip in the run directory")
    return zips[-1]


# --------------------------------------------------------------------------------------------- normaliser
@dataclass
class ObsRMS:
    """Observation normaliser statistics (SB3 ``VecNormalize`` semantics; the file schema: module docstring)."""

    mean: np.ndarray
    var: np.ndarray
    count: float = 1.0
    clip_obs: float = LEGACY_CLIP_OBS
    epsilon: float = LEGACY_EPSILON

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        x = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        clipped: np.ndarray = np.clip(x, -self.clip_obs, self.clip_obs).astype(np.float32)
        return clipped

    def arrays(self) -> dict[str, Any]:
        """The schema's observation entries."""
        return {"format": np.int64(NORMALISER_FORMAT), "obs_mean": np.asarray(self.mean, dtype=np.float64),
                "obs_var": np.asarray(self.var, dtype=np.float64), "obs_count": np.float64(self.count),
                "clip_obs": np.float64(self.clip_obs), "epsilon": np.float64(self.epsilon)}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the statistics to ``path`` (an ``.npz``; the name is kept as given)."""
        path = Path(path)
        with open(path, "wb") as fh:  # a file object: np.savez would append .npz to another suffix
            np.savez(fh, **self.arrays())
        return path

    @staticmethod
    def load(path: str | os.PathLike[str]) -> ObsRMS:
        """The statistics of a normaliser file (the schema or an older one); :class:`ArtifactError` naming the
        file when it is damaged or its values cannot be statistics."""
        return _read_normaliser(Path(path))[0]


def _read_normaliser(path: Path) -> tuple[ObsRMS, dict[str, np.ndarray]]:
    """The observation statistics and every array of a normaliser file (the return statistics, if any)."""
    with refused_as_artifact(f"{path}: not a normaliser file"):
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise ArtifactError(f"{path}: not a normaliser file (an .npy array, not an .npz archive)")
        with loaded as z:
            assert z.zip is not None  # open until the with block ends
            expanded = sum(int(info.file_size) for info in z.zip.infolist())
            if expanded > MAX_NORMALISER_BYTES:
                raise ArtifactError(f"{path}: expands to {expanded} bytes (a normaliser file holds a few "
                                    f"vectors; limit {MAX_NORMALISER_BYTES})")
            for info in z.zip.infolist():
                check_member_sizes(info, path, MAX_NORMALISER_BYTES)
            arrays = {key: np.asarray(z[key]) for key in z.files}
    version = arrays.get("format")
    if version is not None and (version.shape != () or version.dtype.kind not in "iu"
                                or int(version) != NORMALISER_FORMAT):
        raise ArtifactError(f"{path}: normaliser format {_short_value(version.tolist())}, this hapticsim reads "
                            f"{NORMALISER_FORMAT}")
    prefix = "obs_" if "obs_mean" in arrays else ""  # "": obs_rms.npz as written before the schema
    missing = [prefix + k for k in ("mean", "var") if prefix + k not in arrays]
    if missing:
        raise ArtifactError(f"{path}: normaliser file lacks {missing}")

    def scalar(key: str, default: float) -> float:
        value = arrays.get(key)
        if value is None:
            return default
        if value.shape != () or value.dtype.kind not in "fiu":
            raise ArtifactError(f"{path}: {key}: expected a number, got an array of shape {value.shape}")
        return float(value)

    mean, var = arrays[prefix + "mean"], arrays[prefix + "var"]
    for key, value in ((prefix + "mean", mean), (prefix + "var", var)):
        if value.dtype.kind not in "fiu" or value.ndim != 1:
            raise ArtifactError(f"{path}: {key}: expected a 1-D array of numbers, got {value.dtype} {value.shape}")
    if mean.shape != var.shape:
        raise ArtifactError(f"{path}: mean {mean.shape} and variance {var.shape} differ in shape")
    rms = ObsRMS(mean=mean.astype(np.float64), var=var.astype(np.float64), count=scalar(prefix + "count", 1.0),
                 clip_obs=scalar("clip_obs", LEGACY_CLIP_OBS), epsilon=scalar("epsilon", LEGACY_EPSILON))
    if not (np.all(np.isfinite(rms.mean)) and np.all(np.isfinite(rms.var)) and np.all(rms.var >= 0.0)):
        raise ArtifactError(f"{path}: the mean and variance must be finite and the variance >= 0")
    if not (math.isfinite(rms.count) and rms.count > 0 and math.isfinite(rms.clip_obs) and rms.clip_obs > 0
            and math.isfinite(rms.epsilon) and rms.epsilon >= 0):
        raise ArtifactError(f"{path}: count and clip_obs must be finite and > 0, epsilon finite and >= 0 (got "
                            f"{rms.count!r}, {rms.clip_obs!r}, {rms.epsilon!r})")
    return rms, arrays


def load_obs_rms(path: str | os.PathLike[str] | None) -> ObsRMS | None:
    """The statistics in ``path`` (a file, or a directory holding one of OBS_RMS_FILES); None where there are
    none."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        candidates = [p / name for name in OBS_RMS_FILES if (p / name).is_file()]
        if not candidates:
            return None
        p = candidates[0]
    return ObsRMS.load(p) if p.is_file() else None


def _box_rms(vn: VecNormalize) -> RunningMeanStd:
    """The observation statistics of a VecNormalize over Box observations (hapticsim's; SB3 keeps a dict of
    them for Dict observations)."""
    if not isinstance(vn.obs_rms, RunningMeanStd):
        raise TypeError("normaliser files hold the statistics of Box observations, not of Dict ones")
    return vn.obs_rms


def save_vec_normalize(vn: VecNormalize, path: str | os.PathLike[str]) -> Path:
    """A ``VecNormalize``'s statistics (observations and returns) in the normaliser schema."""
    obs = _box_rms(vn)
    rms = ObsRMS(mean=obs.mean, var=obs.var, count=float(obs.count), clip_obs=float(vn.clip_obs),
                 epsilon=float(vn.epsilon))
    path = Path(path)
    with open(path, "wb") as fh:
        np.savez(fh, **rms.arrays(), ret_mean=np.asarray(vn.ret_rms.mean, dtype=np.float64),
                 ret_var=np.asarray(vn.ret_rms.var, dtype=np.float64), ret_count=np.float64(vn.ret_rms.count),
                 returns=np.asarray(vn.returns, dtype=np.float64))
    return path


def load_vec_normalize(vn: VecNormalize, path: str | os.PathLike[str]) -> None:
    """Restore a ``VecNormalize``'s statistics (clip and epsilon included) from a training normaliser file;
    :class:`ArtifactError` naming the file when it does not fit ``vn``."""
    path = Path(path)
    rms, arrays = _read_normaliser(path)
    missing = [k for k in ("ret_mean", "ret_var", "ret_count", "returns") if k not in arrays]
    if missing:
        raise ArtifactError(f"{path}: a training normaliser file needs {missing}")
    obs = _box_rms(vn)
    if rms.mean.shape != np.shape(obs.mean):
        raise ArtifactError(f"{path}: statistics of {rms.mean.shape[0]} observation values, the environment has "
                            f"{np.shape(obs.mean)}")
    returns = arrays["returns"]
    if returns.shape != np.shape(vn.returns):
        raise ArtifactError(f"{path}: returns of shape {returns.shape}, the environment has {np.shape(vn.returns)}")
    obs.mean = rms.mean.copy()
    obs.var = rms.var.copy()
    obs.count = rms.count
    vn.ret_rms.mean = arrays["ret_mean"].astype(np.float64)
    vn.ret_rms.var = arrays["ret_var"].astype(np.float64)
    vn.ret_rms.count = float(arrays["ret_count"])
    vn.returns = returns.astype(np.float64)
    vn.clip_obs = rms.clip_obs
    vn.epsilon = rms.epsilon
