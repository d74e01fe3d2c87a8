"""One training run of the study (``hapticsim-train train``): checkpoints, ``--resume``, TensorBoard, reward curve.

Groups (the paper's variants, Sec. 5.1), see :data:`GROUPS`: ``force`` and ``visual`` learn from
demonstrations (GAIL + BC + PPO, as configured), ``rl`` is PPO on position observations without
demonstrations, ``force-baseline`` and ``visual-baseline`` are PPO only on the groups' observations.

Output folder (``out_dir``)::

    tb/                          TensorBoard event files + progress*.csv (SB3 logger, "tensorboard" + "csv")
    episodes.csv                 one row per finished episode: step, reward, length, success (Fig. 6)
    checkpoints/step-000000128/  one complete checkpoint (see below); only the last keep_checkpoints are kept
    final_model.zip              the trained model (SB3's own zip format, ``model.save``)
    final_vecnormalize.npz       its input-normalisation statistics (absent without normalize; schema:
                                 hapticsim.il.artifacts)

A checkpoint holds: ``model.zip`` (SB3's own zip format written by ``model.save``; resume reads only its
``policy.pth`` and ``policy.optimizer.pth`` members, plain ``torch.save`` state dicts, with
``torch.load(weights_only=True)``: nothing is unpickled), ``vecnormalize.npz`` (the normaliser's statistics,
clip and epsilon: :mod:`hapticsim.il.artifacts`' schema),
``gail.pt`` / ``bc.pt`` (the signals' ``state_dict``: tensors, numbers and plain dicts, read with
``weights_only=True``), ``rng.pt`` (torch's global generator state), ``state.json`` (step counters, numpy's
and Python's global RNG states, and the rollout in progress, below) and ``manifest.json`` (format, step, seed,
group, number of environments, total steps, the configuration). A checkpoint is written to a temporary
folder and renamed when complete, so a run killed while writing one leaves the previous ones intact.

**Exact resume, episodes part-way included.** Checkpoints are taken at rollout boundaries (the first boundary
at or after each multiple of ``checkpoint_interval``), and the episodes running there go on: ``state.json``'s
``rollout`` holds the VecEnv's state (``PipeInsertionVecEnv.get_state()``: every C++ task state part-way
through its episode, the start generators), the last observation and episode-start flags the next rollout
starts from, VecNormalize's last raw observations (its statistics and return accumulators are in
``vecnormalize.npz``), the GAE trajectory counters (``time_horizon``), the success window SB3 logs, and this
callback's running episode rewards and lengths. All JSON (floats written with ``repr``, read back exactly). With
the global, GAIL and BC generators, the optimiser states and the counters restored too, a resumed run follows
the uninterrupted one step for step: ``tests/py/test_il_train.py`` and ``tests/py/test_il_train_midepisode.py``
kill a run with SIGKILL, resume it and find the final policy parameters equal to an uninterrupted run's (within
1e-6; bit-identical on one thread in our runs) and the same ``episodes.csv``. On resume ``episodes.csv`` is cut
back to the checkpoint's step (rows written after it by the killed run are dropped).

Checkpoints of format 1 (before the rollout state was stored) were taken under the earlier convention that
every environment starts a fresh episode at each checkpoint boundary. They still resume, with a
:class:`OldCheckpointWarning`: the environments start fresh episodes at that checkpoint, as the run that wrote
it did there, so the resumed run continues the old run's training exactly at the boundary; from then on it
follows this version (no cuts at later checkpoints), so it is not step for step the run the old version would
have gone on to make. Refusing them would throw away long runs for a difference that matters only to
bit-for-bit comparisons.

The reward curve records the environment (extrinsic) reward summed over each episode, as ML-Agents'
``Environment/Cumulative Reward``; GAIL rewards are not included.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import random
import shutil
import sys
import warnings
import zipfile
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger, make_output_format
from stable_baselines3.common.vec_env import VecNormalize

from hapticsim.envs.vec_env import PipeInsertionVecEnv
from hapticsim.errors import ArtifactError, UsageError
from hapticsim.il.artifacts import (
    find_checkpoints,
    load_vec_normalize,
    read_json_text,
    read_manifest,
    read_state_dict,
    read_torch,
    save_vec_normalize,
)
from hapticsim.il.config import StudyConfig, TrainerSettings, dump_config
from hapticsim.il.devices import DEFAULT_TORCH_THREADS, check_torch_threads, resolve_device
from hapticsim.il.devices import torch_threads as _torch_threads
from hapticsim.il.env_factory_6d import make_vec_env, training_env_config
from hapticsim.il.factory import make_guided_ppo
from hapticsim.il.guided_ppo import GuidedPPO
from hapticsim.il.optim import defer_dynamo_import

__all__ = ["GROUPS", "DamagedCheckpointWarning", "Group", "OldCheckpointWarning", "RunResult", "find_checkpoints",
           "train_run"]

CHECKPOINT_FORMAT = 2  # 2: state.json holds the rollout in progress (mid-episode resume); 1: fresh episodes
EPISODE_FIELDS = ("step", "reward", "length", "success")


@dataclass(frozen=True)
class Group:
    """One variant of the study: its observations and whether it learns from demonstrations (GAIL + BC)."""

    obs_mode: str
    demos: bool


GROUPS: dict[str, Group] = {  # keys: hapticsim.il.config.GROUP_NAMES
    "force": Group("force", True),
    "visual": Group("visual", True),
    "rl": Group("position", False),
    "force-baseline": Group("force", False),
    "visual-baseline": Group("visual", False),
}


@dataclass
class RunResult:
    out_dir: Path
    final_model_path: Path
    checkpoints: list[Path] = field(default_factory=list)
    reward_curve_path: Path = Path()


# --------------------------------------------------------------------------------------------- checkpoints
def _vec_normalize(model: GuidedPPO) -> VecNormalize | None:
    return model.get_vec_normalize_env()


def _global_rng_state() -> dict[str, Any]:
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    version, internal, gauss_next = random.getstate()
    return {"numpy": [kind, np.asarray(keys).tolist(), int(pos), int(has_gauss), float(cached)],
            "python": [version, list(internal), gauss_next]}


def _set_global_rng_state(state: dict[str, Any]) -> None:
    kind, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((kind, np.asarray(keys, dtype=np.uint32), pos, has_gauss, cached))
    version, internal, gauss_next = state["python"]
    random.setstate((version, tuple(internal), gauss_next))


_ARRAY_DTYPES = ("float32", "float64", "bool", "int64", "int32")


def _array_json(a: Any) -> dict[str, Any]:
    """An array as JSON: dtype, shape and the values (floats with repr, so they read back exactly)."""
    arr = np.asarray(a)
    if arr.dtype.name not in _ARRAY_DTYPES:
        raise TypeError(f"cannot store a {arr.dtype} array in a checkpoint")
    return {"dtype": arr.dtype.name, "shape": list(arr.shape), "values": arr.ravel().tolist()}


def _array_from_json(value: Any, name: str) -> np.ndarray:
    if not isinstance(value, dict) or any(k not in value for k in ("dtype", "shape", "values")):
        raise ValueError(f"{name}: expected an object with dtype, shape, values")
    if value["dtype"] not in _ARRAY_DTYPES:
        raise ValueError(f"{name}: dtype {value['dtype']!r} is not one of {list(_ARRAY_DTYPES)}")
    out: np.ndarray = np.asarray(value["values"], dtype=value["dtype"]).reshape(value["shape"])
    return out


def _rollout_state(model: GuidedPPO, venv: PipeInsertionVecEnv, ep_reward: np.ndarray, ep_length: np.ndarray
                   ) -> dict[str, Any]:
    """Everything the next rollout starts from besides the model: the episodes part-way (module docstring)."""
    vn = _vec_normalize(model)
    steps = model._trajectory_steps
    assert model._last_obs is not None and model._last_episode_starts is not None, "called within learn()"
    assert model.ep_success_buffer is not None and model.ep_info_buffer is not None
    return {
        "venv": venv.get_state(),
        "last_obs": _array_json(model._last_obs),
        "last_episode_starts": _array_json(model._last_episode_starts),
        "last_original_obs": None if model._last_original_obs is None else _array_json(model._last_original_obs),
        "vec_normalize_old_obs": None if vn is None else _array_json(vn.old_obs),
        "vec_normalize_old_reward": None if vn is None else _array_json(vn.old_reward),
        "trajectory_steps": None if steps is None else _array_json(steps),
        "episode_reward": _array_json(ep_reward), "episode_length": _array_json(ep_length),
        "ep_success_buffer": [bool(x) for x in model.ep_success_buffer],
        "ep_info_buffer": [{str(k): float(v) for k, v in info.items()} for info in model.ep_info_buffer],
    }


def _apply_rollout_state(model: GuidedPPO, venv: PipeInsertionVecEnv, rollout: dict[str, Any]
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Put :func:`_rollout_state`'s dict back; returns the callback's episode rewards and lengths. Raises
    ValueError/KeyError/TypeError when it does not fit (the caller reports the checkpoint)."""
    venv.set_state(rollout["venv"])
    n = venv.num_envs
    last_obs = _array_from_json(rollout["last_obs"], "rollout.last_obs")
    if last_obs.shape != (n, *(venv.observation_space.shape or ())):
        raise ValueError(f"rollout.last_obs: shape {last_obs.shape} does not fit {n} environments")
    starts = _array_from_json(rollout["last_episode_starts"], "rollout.last_episode_starts")
    ep_reward = _array_from_json(rollout["episode_reward"], "rollout.episode_reward")
    ep_length = _array_from_json(rollout["episode_length"], "rollout.episode_length")
    for name, a in (("last_episode_starts", starts), ("episode_reward", ep_reward), ("episode_length", ep_length)):
        if a.shape != (n,):
            raise ValueError(f"rollout.{name}: shape {a.shape}, expected ({n},)")
    vn = _vec_normalize(model)
    if (vn is None) != (rollout["vec_normalize_old_obs"] is None):
        raise ValueError("rollout: VecNormalize state present in one of the checkpoint and the run only")
    if vn is not None:
        vn.old_obs = _array_from_json(rollout["vec_normalize_old_obs"], "rollout.vec_normalize_old_obs")
        vn.old_reward = _array_from_json(rollout["vec_normalize_old_reward"], "rollout.vec_normalize_old_reward")
    original = rollout["last_original_obs"]
    steps = rollout["trajectory_steps"]
    model._last_obs = last_obs
    model._last_episode_starts = starts
    model._last_original_obs = None if original is None else _array_from_json(original, "rollout.last_original_obs")
    model._trajectory_steps = None if steps is None else _array_from_json(steps, "rollout.trajectory_steps")
    window = model._stats_window_size
    model.ep_success_buffer = deque((bool(x) for x in rollout["ep_success_buffer"]), maxlen=window)
    model.ep_info_buffer = deque((dict(x) for x in rollout["ep_info_buffer"]), maxlen=window)
    return ep_reward.astype(np.float64), ep_length.astype(np.int64)


def _write_checkpoint(model: GuidedPPO, venv: PipeInsertionVecEnv, out_dir: Path, manifest: dict[str, Any],
                      keep: int, ep_reward: np.ndarray, ep_length: np.ndarray) -> Path:
    step = int(model.num_timesteps)
    root = out_dir / "checkpoints"
    final = root / f"step-{step:09d}"
    tmp = root / f"step-{step:09d}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / "model.zip", exclude=["gail", "bc", "_trajectory_steps"])  # those are in state.json
    vn = _vec_normalize(model)
    if vn is not None:
        save_vec_normalize(vn, tmp / "vecnormalize.npz")
    if model.gail is not None:
        torch.save(model.gail.state_dict(), tmp / "gail.pt")
    if model.bc is not None:
        torch.save(model.bc.state_dict(), tmp / "bc.pt")
    torch.save({"torch": torch.get_rng_state()}, tmp / "rng.pt")
    state = {"num_timesteps": step, "n_updates": int(model._n_updates), "episode_num": int(model._episode_num),
             "global_rng": _global_rng_state(), "env_rngs": [g.bit_generator.state for g in venv._rngs],
             "rollout": _rollout_state(model, venv, ep_reward, ep_length)}
    (tmp / "state.json").write_text(json.dumps(state))
    (tmp / "manifest.json").write_text(json.dumps({**manifest, "step": step}, indent=2, sort_keys=True))
    shutil.rmtree(final, ignore_errors=True)
    os.replace(tmp, final)
    for _, old in find_checkpoints(out_dir)[:-keep]:
        shutil.rmtree(old, ignore_errors=True)
    return final


class DamagedCheckpointWarning(UserWarning):
    """``--resume`` found a checkpoint it cannot read and resumes from an earlier one."""


class OldCheckpointWarning(UserWarning):
    """``--resume`` continues from a format-1 checkpoint: fresh episodes there (module docstring)."""


@dataclass
class _Checkpoint:
    """A checkpoint's files, read and checked (nothing unpickled) before any of it is applied to a model."""

    path: Path
    manifest: dict[str, Any]
    policy: dict[str, torch.Tensor]
    optimizer: Any
    gail: Any
    bc: Any
    torch_rng: torch.Tensor
    state: dict[str, Any]


def _read_checkpoint(model: GuidedPPO, ckpt: Path) -> _Checkpoint:
    """Every file of ``ckpt`` that resuming ``model`` needs; ArtifactError naming the file that is missing
    or damaged."""
    manifest = read_manifest(ckpt / "manifest.json")
    zip_path = ckpt / "model.zip"
    try:
        with zipfile.ZipFile(zip_path) as z:
            names = set(z.namelist())
            for member in ("policy.pth", "policy.optimizer.pth"):
                if member not in names:
                    raise ArtifactError(f"{zip_path}: no {member!r} member")
            policy = read_state_dict(z.read("policy.pth"), f"{zip_path}: policy.pth", model.device)
            optimizer = read_torch(z.read("policy.optimizer.pth"), f"{zip_path}: policy.optimizer.pth", model.device)
    except FileNotFoundError:
        raise ArtifactError(f"{zip_path}: missing") from None
    except (zipfile.BadZipFile, EOFError, OSError) as exc:
        raise ArtifactError(f"{zip_path}: not a readable zip ({exc})") from None
    gail = read_torch(ckpt / "gail.pt", str(ckpt / "gail.pt")) if model.gail is not None else None
    bc = read_torch(ckpt / "bc.pt", str(ckpt / "bc.pt")) if model.bc is not None else None
    rng = read_torch(ckpt / "rng.pt", str(ckpt / "rng.pt"))
    if not isinstance(rng, dict) or not isinstance(rng.get("torch"), torch.Tensor):
        raise ArtifactError(f"{ckpt / 'rng.pt'}: expected {{'torch': <generator state>}}")
    state_path = ckpt / "state.json"
    try:
        state = json.loads(read_json_text(state_path, "checkpoint state"))
    except FileNotFoundError:
        raise ArtifactError(f"{state_path}: missing") from None
    except ArtifactError:
        raise
    except (OSError, ValueError, RecursionError) as exc:  # ValueError: JSONDecodeError, huge integers
        raise ArtifactError(f"{state_path}: not valid JSON ({str(exc)[:200]})") from None
    keys: tuple[str, ...] = ("num_timesteps", "n_updates", "episode_num", "global_rng", "env_rngs")
    if manifest.get("format", 1) != 1:
        keys = (*keys, "rollout")  # format 2 on: the rollout in progress
    if not isinstance(state, dict) or any(k not in state for k in keys):
        raise ArtifactError(f"{state_path}: expected an object with {', '.join(keys)}")
    return _Checkpoint(ckpt, manifest, policy, optimizer, gail, bc, rng["torch"], state)


@dataclass
class _Resumed:
    """Where a resume starts: the step, the checkpoint, and the callback's running episode sums (None for a
    format-1 checkpoint, whose episodes restart)."""

    step: int
    path: Path
    episode_reward: np.ndarray | None
    episode_length: np.ndarray | None


def _apply_checkpoint(model: GuidedPPO, venv: PipeInsertionVecEnv, ckpt: _Checkpoint) -> _Resumed:
    """Put a read checkpoint into ``model`` and ``venv``; ArtifactError when its contents do not fit them.
    A failure part-way leaves the model half restored: the caller then applies an earlier checkpoint, which
    sets every part again."""
    state = ckpt.state
    try:
        model.policy.load_state_dict(ckpt.policy)
        model.policy.optimizer.load_state_dict(ckpt.optimizer)
        vn = _vec_normalize(model)
        if vn is not None:
            load_vec_normalize(vn, ckpt.path / "vecnormalize.npz")
        if model.gail is not None:
            model.gail.load_state_dict(ckpt.gail)
        if model.bc is not None:
            model.bc.load_state_dict(ckpt.bc)
        model.num_timesteps = int(state["num_timesteps"])
        model._n_updates = int(state["n_updates"])
        model._episode_num = int(state["episode_num"])
        ep_reward = ep_length = None
        rollout = state.get("rollout")
        if rollout is not None:
            ep_reward, ep_length = _apply_rollout_state(model, venv, rollout)
        else:  # format 1: the environments start fresh episodes here (learn() resets them)
            for gen, s in zip(venv._rngs, state["env_rngs"], strict=True):
                gen.bit_generator.state = s
            venv._reset_seeds()  # the construction's env.seed(seed) applied to the first reset only
        _set_global_rng_state(state["global_rng"])
        torch.set_rng_state(ckpt.torch_rng)
    except ArtifactError:
        raise
    except (RuntimeError, ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
        raise ArtifactError(f"{ckpt.path}: does not fit this run ({str(exc)[:200]})") from None
    return _Resumed(model.num_timesteps, ckpt.path, ep_reward, ep_length)


RESUME_KEYS = ("seed", "group", "num_envs", "total_steps", "config")


def _resume(model: GuidedPPO, venv: PipeInsertionVecEnv, checkpoints: list[tuple[int, Path]],
            manifest: dict[str, Any]) -> _Resumed:
    """Restore the newest checkpoint that can be read, falling back to earlier ones with a
    :class:`DamagedCheckpointWarning` (the damaged ones are renamed ``*.damaged``, kept, not overwritten).
    A checkpoint made with other settings is refused (ValueError), not skipped."""
    damaged: list[tuple[Path, ArtifactError]] = []
    for _, path in reversed(checkpoints):
        try:
            ckpt = _read_checkpoint(model, path)
        except ArtifactError as exc:
            damaged.append((path, exc))
            continue
        for key in RESUME_KEYS:
            if ckpt.manifest.get(key) != manifest[key]:
                raise UsageError(f"--resume: the checkpoint in {path} was made with another {key} "
                                 f"({str(ckpt.manifest.get(key))[:200]!r}); resume with the run's own settings")
        try:
            resumed = _apply_checkpoint(model, venv, ckpt)
        except ArtifactError as exc:
            damaged.append((path, exc))
            continue
        for bad, reason in damaged:
            aside = bad.with_name(bad.name + ".damaged")
            n = 1
            while aside.exists():
                n += 1
                aside = bad.with_name(f"{bad.name}.damaged-{n}")
            os.replace(bad, aside)  # out of find_checkpoints' sight: never pruned nor overwritten
            warnings.warn(f"--resume: checkpoint {bad} is damaged ({reason}); resuming from the earlier {path.name}. "
                          f"The damaged one is kept as {aside.name}", DamagedCheckpointWarning, stacklevel=3)
        if resumed.episode_reward is None:
            warnings.warn(f"--resume: {path} is a format-{ckpt.manifest.get('format')} checkpoint without the "
                          "rollout state; the environments start fresh episodes there, as the run that wrote it did, "
                          "and later checkpoints keep episodes running (not step for step what that version would "
                          "have done next)", OldCheckpointWarning, stacklevel=3)
        return resumed
    reasons = "; ".join(str(exc) for _, exc in damaged)
    raise ArtifactError(f"--resume: no checkpoint in {checkpoints[-1][1].parent} can be read ({reasons})")


# --------------------------------------------------------------------------------------------- callback
class _Progress:
    def __init__(self, total: int, initial: int, summary_freq: int, enabled: bool) -> None:
        self.enabled = enabled
        self.summary_freq = summary_freq
        self.next_summary = (initial // summary_freq + 1) * summary_freq
        self.bar = None
        self.rewards: list[float] = []
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, initial=initial, unit="step", file=sys.stderr, dynamic_ncols=True)

    def write(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def update(self, step: int, finished_rewards: list[float]) -> None:
        if not self.enabled:
            return
        self.rewards.extend(finished_rewards)
        if self.bar is not None:
            if step > self.bar.total:  # the last rollout overshoots a total that is not a multiple of it
                self.bar.total = step
            self.bar.update(step - self.bar.n)
        if step >= self.next_summary:
            r = np.asarray(self.rewards)
            stats = (f"Mean Reward: {r.mean():.3f}. Std of Reward: {r.std():.3f}." if r.size
                     else "No episode was completed since last summary.")
            self.write(f"Step: {step}. {stats}")
            self.rewards = []
            self.next_summary = (step // self.summary_freq + 1) * self.summary_freq

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class _RunCallback(BaseCallback):
    """Episode rows, progress, and the checkpoints at rollout starts. ``episode_reward`` / ``episode_length``:
    the running sums of the episodes in progress (from the checkpoint a resume starts from; zeros otherwise)."""

    def __init__(self, venv: PipeInsertionVecEnv, out_dir: Path, start_step: int, interval: int, keep: int,
                 manifest: dict[str, Any], progress: _Progress, episode_reward: np.ndarray | None = None,
                 episode_length: np.ndarray | None = None) -> None:
        super().__init__()
        self.venv = venv
        self.out_dir = out_dir
        self.start_step = start_step
        self.interval = interval
        self.keep = keep
        self.manifest = manifest
        self.progress = progress
        self.next_checkpoint = (start_step // interval + 1) * interval
        self.ep_reward = np.zeros(venv.num_envs, dtype=np.float64)
        self.ep_length = np.zeros(venv.num_envs, dtype=np.int64)
        if episode_reward is not None and episode_length is not None:
            self.ep_reward[:] = episode_reward
            self.ep_length[:] = episode_length
        self.episodes = open(out_dir / "episodes.csv", "a", newline="")  # closed in close()
        self.writer = csv.writer(self.episodes)

    def _on_rollout_start(self) -> None:
        model = self.model
        if model.num_timesteps > self.start_step and model.num_timesteps >= self.next_checkpoint:
            self.checkpoint()  # the episodes in progress go on (module docstring)

    def checkpoint(self) -> Path:
        self.episodes.flush()
        assert isinstance(self.model, GuidedPPO)
        path = _write_checkpoint(self.model, self.venv, self.out_dir, self.manifest, self.keep, self.ep_reward,
                                 self.ep_length)
        self.next_checkpoint = (self.model.num_timesteps // self.interval + 1) * self.interval
        return path

    def _on_step(self) -> bool:
        rewards = np.asarray(self.locals["rewards"], dtype=np.float64)
        dones = np.asarray(self.locals["dones"])
        infos = self.locals["infos"]
        self.ep_reward += rewards
        self.ep_length += 1
        finished = []
        for i in np.flatnonzero(dones):
            self.writer.writerow([self.num_timesteps, repr(float(self.ep_reward[i])), int(self.ep_length[i]),
                                  int(bool(infos[i].get("is_success", False)))])
            finished.append(float(self.ep_reward[i]))
            self.ep_reward[i] = 0.0
            self.ep_length[i] = 0
        if finished:
            self.episodes.flush()
        self.progress.update(self.num_timesteps, finished)
        return True

    def close(self) -> None:
        self.episodes.close()


def _truncate_episodes(path: Path, step: int) -> None:
    """Keep the header and the rows of episodes that ended at or before ``step``."""
    if not path.is_file():
        return
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    kept = [r for r in rows[1:] if r and int(r[0]) <= step]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(EPISODE_FIELDS)
        w.writerows(kept)


# --------------------------------------------------------------------------------------------- the run
def _demo_list(demo_paths: Sequence[Path] | Path | str | None) -> list[Path] | Path | None:
    if demo_paths is None:
        return None
    if isinstance(demo_paths, (str, os.PathLike)):
        return Path(demo_paths)
    return [Path(p) for p in demo_paths]


def train_run(config: StudyConfig, group: str, demo_paths: Sequence[Path] | Path | None, seed: int, out_dir: Path,
              total_steps: int | None = None, num_envs: int = 4, resume: bool = False, progress: bool = True,
              device: str = "cpu", behavior: str | None = None,
              torch_threads: int | None = DEFAULT_TORCH_THREADS) -> RunResult:
    """Train one agent of ``group`` (see :data:`GROUPS`) for ``total_steps`` environment steps (default
    the behavior's ``max_steps``), writing TensorBoard logs, ``episodes.csv`` and checkpoints to ``out_dir``.
    ``behavior`` names the ``behaviors:`` entry to use; None is the group's (``StudyConfig.group_behavior``).

    ``resume=True`` continues from the newest complete checkpoint in ``out_dir`` (a fresh start when there
    is none); without it a folder that already has checkpoints is refused. The resumed run ends where the
    uninterrupted one would, episodes running at the checkpoint included (module docstring).

    ``torch_threads``: torch's intra-op threads during the run (default
    :data:`~hapticsim.il.devices.DEFAULT_TORCH_THREADS`, one, so that two runs on a 2-core machine do not
    oversubscribe it; None keeps the caller's setting), restored when the run returns; the manifest records
    the count used.
    """
    if torch_threads is not None:
        check_torch_threads(torch_threads)
    defer_dynamo_import()  # about 1 CPU s of start-up that a run does not need (hapticsim.il.optim)
    with _torch_threads(torch_threads) as threads:
        return _train_run(config, group, demo_paths, seed, out_dir, total_steps, num_envs, resume, progress, device,
                          behavior, threads)


def _train_run(config: StudyConfig, group: str, demo_paths: Sequence[Path] | Path | None, seed: int, out_dir: Path,
               total_steps: int | None, num_envs: int, resume: bool, progress: bool, device: str,
               behavior: str | None, threads: int) -> RunResult:
    if group not in GROUPS:
        raise UsageError(f"group: expected one of {', '.join(GROUPS)}, got {group!r}")
    device = resolve_device(device)  # before anything is built; the manifest records the device really used
    spec = GROUPS[group]
    behavior = config.group_behavior(group) if behavior is None else behavior
    settings: TrainerSettings = config.behavior(behavior)
    total = int(settings.max_steps if total_steps is None else total_steps)
    if total <= 0:
        raise UsageError(f"total_steps must be positive, got {total}")
    out_dir = Path(out_dir)
    env_config = training_env_config(config.task, dataclasses.replace(config.hapticsim, obs_mode=spec.obs_mode),
                                     config.task_6d)

    demo_obs = demo_actions = None
    if spec.demos:
        demos = _demo_list(demo_paths)
        if demos is None:
            raise UsageError(f"group {group!r} learns from demonstrations: give demonstration files or a "
                             "directory (--demos)")
        for p in [demos] if isinstance(demos, Path) else demos:
            if not p.exists():
                raise UsageError(f"group {group!r}: demonstration path {p} does not exist")
        from hapticsim.demos.format import load_pairs

        demo_obs, demo_actions = load_pairs(demos, obs_mode=spec.obs_mode, env_config=env_config)

    existing = find_checkpoints(out_dir)
    if existing and not resume:
        raise UsageError(f"{out_dir} already holds checkpoints (newest: step {existing[-1][0]}); use --resume to "
                         "continue that run, or another output folder")
    manifest = {"format": CHECKPOINT_FORMAT, "seed": int(seed), "group": group, "num_envs": int(num_envs),
                "total_steps": total, "device": device, "torch_threads": threads, "behavior": behavior,
                "config": dump_config(config),
                "env_config": env_config.to_dict(),
                "demos": None if demo_paths is None else [str(p) for p in (
                    [demo_paths] if isinstance(demo_paths, (str, os.PathLike)) else demo_paths)]}
    if existing:  # refuse other settings before building anything (the newest readable manifest decides)
        for _, path in reversed(existing):
            try:
                previous = read_manifest(path / "manifest.json")
            except ArtifactError:
                continue  # damaged: _resume warns about it
            for key in RESUME_KEYS:
                if previous.get(key) != manifest[key]:
                    raise UsageError(f"--resume: the checkpoint in {path} was made with another {key} "
                                     f"({str(previous.get(key))[:200]!r}); resume with the run's own settings")
            if previous.get("format", 1) not in (1, CHECKPOINT_FORMAT):
                raise UsageError(f"--resume: the checkpoint in {path} has format {previous.get('format')!r}; this "
                                 f"version of hapticsim reads formats 1 and {CHECKPOINT_FORMAT}")
            break

    venv = make_vec_env(num_envs, env_config)
    model = make_guided_ppo(venv, settings, demo_obs, demo_actions, seed, use_gail=spec.demos, use_bc=spec.demos,
                            device=device)
    pretrain = config.guidance.pretrain_updates(group) if model.bc is not None else 0
    manifest["bc_pretrain_updates"] = pretrain
    start = 0
    out_dir.mkdir(parents=True, exist_ok=True)
    episodes_path = out_dir / "episodes.csv"
    resumed: _Resumed | None = None
    if existing:
        resumed = _resume(model, venv, existing, manifest)
        start = resumed.step
        _truncate_episodes(episodes_path, start)
    else:
        with open(episodes_path, "w", newline="") as fh:
            csv.writer(fh).writerow(EPISODE_FIELDS)

    tb = out_dir / "tb"
    tb.mkdir(exist_ok=True)
    suffix = f"-resumed-{start}" if start else ""
    model.set_logger(Logger(str(tb), [make_output_format("csv", str(tb), suffix),
                                      make_output_format("tensorboard", str(tb))]))
    bar = _Progress(total, start, settings.summary_freq, progress)
    callback = _RunCallback(venv, out_dir, start, settings.checkpoint_interval, settings.keep_checkpoints,
                            manifest, bar, None if resumed is None else resumed.episode_reward,
                            None if resumed is None else resumed.episode_length)
    if start == 0 and pretrain > 0:
        stats = model.pretrain_bc(pretrain)
        bar.write(f"DIL initialisation: {pretrain} behavioural-cloning updates, final loss {stats['loss']:.4f}")
    try:
        if start < total:
            if start:
                bar.write(f"Resuming from step {start} ({None if resumed is None else resumed.path})")
            model.learn(total - start, callback=callback, log_interval=1, reset_num_timesteps=start == 0)
            model.logger.dump(model.num_timesteps)
            if not find_checkpoints(out_dir) or find_checkpoints(out_dir)[-1][0] != model.num_timesteps:
                callback.checkpoint()
    finally:
        callback.close()
        bar.close()
        model.logger.close()

    final = out_dir / "final_model.zip"
    newest = find_checkpoints(out_dir)[-1][1]
    shutil.copyfile(newest / "model.zip", final)
    if (newest / "vecnormalize.npz").is_file():
        shutil.copyfile(newest / "vecnormalize.npz", out_dir / "final_vecnormalize.npz")
    return RunResult(out_dir=out_dir, final_model_path=final, checkpoints=[p for _, p in find_checkpoints(out_dir)],
                     reward_curve_path=episodes_path)
