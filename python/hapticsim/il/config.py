"""Study configuration: Unity ML-Agents trainer YAML (release 20+ ``behaviors:`` format) plus a ``hapticsim:`` section.

An ML-Agents trainer configuration file is accepted as is::

    behaviors:
      PipeInsertion:
        trainer_type: ppo
        hyperparameters: {batch_size: 128, buffer_size: 2048, learning_rate: 3.0e-4, ...}
        network_settings: {hidden_units: 128, num_layers: 2, normalize: true}
        reward_signals:
          extrinsic: {strength: 1.0, gamma: 0.99}
          gail: {strength: 0.01, gamma: 0.99, demo_path: demos/, use_actions: true}
        behavioral_cloning: {demo_path: demos/, strength: 1.0, steps: 10000}
        max_steps: 5000000
    hapticsim:            # EnvConfig fields (hapticsim.envs.config), SI units
      obs_mode: force
      condition: 1
    guidance:             # hapticsim's extension (GuidanceSettings): DIL initialisation before PPO
      bc_pretrain_updates: 0

The dataclasses below carry ML-Agents' key names and ML-Agents' defaults. Defaults are those of
``ml-agents/mlagents/trainers/settings.py`` (release 20+, the plugin-based one with
``check_hyperparam_schedules`` and ``even_checkpoints``) and ``mlagents/trainers/ppo/optimizer_torch.py``
(``PPOSettings``), which agree with ``docs/Training-Configuration-File.md``; each default cites its origin.
The paper's values are not defaults: they live in ``configs/paper.yaml``.

Semantics kept from ML-Agents:

- ``default_settings:`` is validated as a full ``TrainerSettings`` and its values (all fields, defaults
  included) are deep-merged under every behavior, as ``TrainerSettings.structure`` does.
- ``beta_schedule`` and ``epsilon_schedule`` default to ``learning_rate_schedule`` (``check_hyperparam_schedules``).
- ``even_checkpoints: true`` sets ``checkpoint_interval = int(max_steps / keep_checkpoints)``.
- The deprecated reward-signal ``encoding_size`` sets ``network_settings.hidden_units`` when
  ``network_settings`` is not given.
- Numbers written ``3e-4`` / ``5e6`` (YAML 1.2 floats, which PyYAML reads as strings) are read as floats;
  an integral float (``5.0e6``) is accepted for an integer key, as ML-Agents' ``int(float(max_steps))``.

Stricter than ML-Agents: unknown keys, ill-typed values and out-of-range values raise :class:`ConfigError`
naming the key's full path (``behaviors.PipeInsertion.hyperparameters.batch_size: ...``); only ``ppo`` is
implemented. Keys that ML-Agents accepts but hapticsim does not implement (``memory``, ``use_vail``,
``threaded``, ``init_path``, the curiosity and rnd reward signals, ``self_play``, the run-level sections
``env_settings`` / ``engine_settings`` / ``checkpoint_settings`` / ``torch_settings`` /
``environment_parameters`` / ``debug``, ...) are accepted and named in an :class:`UnsupportedConfigWarning`.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import difflib
import math
import os
import re
import types
import typing
import warnings
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import yaml

from hapticsim.envs.config import EnvConfig

__all__ = [
    "BehavioralCloningSettings",
    "ConfigError",
    "GAILSettings",
    "GROUP_NAMES",
    "GroupGuidance",
    "GuidanceSettings",
    "MemorySettings",
    "NetworkSettings",
    "PPOHyperparameters",
    "RewardSignalSettings",
    "StudyConfig",
    "TrainerSettings",
    "UnsupportedConfigWarning",
    "dump_config",
    "load_config",
]


class ConfigError(ValueError):
    """A configuration value is refused; ``path`` is the key's dotted path (``behaviors.X.max_steps``)."""

    def __init__(self, path: str, message: str) -> None:
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)


class UnsupportedConfigWarning(UserWarning):
    """A key ML-Agents accepts but hapticsim does not implement (it is accepted and has no effect)."""


# ---------------------------------------------------------------------------------------------------------
# Path context: the dotted path of the mapping being built, so that errors and warnings raised in the
# dataclasses' __post_init__ name the full key path. Outside load_config it is empty (relative paths).

_PATH: ContextVar[tuple[str, ...]] = ContextVar("hapticsim_il_config_path", default=())


def _path(key: str = "") -> str:
    parts = _PATH.get()
    return ".".join((*parts, key) if key else parts)


@contextlib.contextmanager
def _at(key: str) -> Iterator[None]:
    token = _PATH.set((*_PATH.get(), key))
    try:
        yield
    finally:
        _PATH.reset(token)


def _error(key: str, message: str) -> ConfigError:
    return ConfigError(_path(key), message)


def _unsupported(key: str, why: str) -> None:
    warnings.warn(f"{_path(key)}: {why}", UnsupportedConfigWarning, stacklevel=3)


def _did_you_mean(key: str, allowed: typing.Iterable[str]) -> str:
    allowed = list(allowed)
    close = difflib.get_close_matches(key, allowed, n=1)
    if close:
        return f"unknown key (did you mean {close[0]}?)"
    return f"unknown key (expected one of: {', '.join(allowed)})"


# ---------------------------------------------------------------------------------------------------------
# Value checks used by the dataclasses (they raise with the field's path).


def _positive(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if value <= 0:
        raise _error(name, f"must be positive, got {value!r}")


def _non_negative(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if value < 0:
        raise _error(name, f"must be non-negative, got {value!r}")


def _unit_interval(obj: object, name: str) -> None:
    """(0, 1]: discount factors, GAE lambda, PPO clip epsilon."""
    value = getattr(obj, name)
    if not 0.0 < value <= 1.0:
        raise _error(name, f"must be in (0, 1], got {value!r}")


def _finite(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if isinstance(value, float) and not math.isfinite(value):
        raise _error(name, f"must be finite, got {value!r}")


def _choice(obj: object, name: str, choices: tuple[str, ...], note: str = "") -> None:
    value = getattr(obj, name)
    if value not in choices:
        raise _error(name, f"expected one of {', '.join(choices)}{note}, got {value!r}")


SCHEDULES: tuple[str, ...] = ("linear", "constant")  # ML-Agents ScheduleType
ENCODER_TYPES: tuple[str, ...] = ("simple", "nature_cnn", "resnet", "match3", "fully_connected")  # EncoderType
CONDITIONING_TYPES: tuple[str, ...] = ("hyper", "none")  # ML-Agents ConditioningType
TRAINER_TYPES_ML_AGENTS: tuple[str, ...] = ("ppo", "sac", "poca")
RUN_SECTIONS_UNSUPPORTED: tuple[str, ...] = (
    "env_settings", "engine_settings", "checkpoint_settings", "torch_settings", "environment_parameters", "debug",
)


# ---------------------------------------------------------------------------------------------------------
# Settings dataclasses (field names = ML-Agents keys).


@dataclass
class MemorySettings:
    """``network_settings.memory`` (recurrent policy). Accepted, not supported by hapticsim."""

    sequence_length: int = 64  # settings.py NetworkSettings.MemorySettings
    memory_size: int = 128  # settings.py NetworkSettings.MemorySettings

    def __post_init__(self) -> None:
        _coerce(self)
        _positive(self, "sequence_length")
        _positive(self, "memory_size")
        if self.memory_size % 2:  # ML-Agents' _check_valid_memory_size
            raise _error("memory_size", f"must be divisible by 2, got {self.memory_size}")


@dataclass
class NetworkSettings:
    """``network_settings`` of a behavior or of a reward signal."""

    normalize: bool = False  # settings.py NetworkSettings; docs: "(default = false)"
    hidden_units: int = 128  # settings.py; docs: "(default = 128)"
    num_layers: int = 2  # settings.py; docs: "(default = 2)"
    vis_encode_type: str = "simple"  # settings.py EncoderType.SIMPLE; docs: "(default = simple)"
    memory: MemorySettings | None = None  # settings.py
    goal_conditioning_type: str = "hyper"  # settings.py ConditioningType.HYPER
    # settings.py: parser default of --deterministic (False). Evaluation takes the policy's mean action when
    # true and samples otherwise (hapticsim.eval.load_policy); training always samples (PPO explores).
    deterministic: bool = False

    def __post_init__(self) -> None:
        _coerce(self)
        _positive(self, "hidden_units")
        _positive(self, "num_layers")
        _choice(self, "vis_encode_type", ENCODER_TYPES)
        _choice(self, "goal_conditioning_type", CONDITIONING_TYPES)
        if self.vis_encode_type != "simple":
            _unsupported("vis_encode_type", f"{self.vis_encode_type!r} is accepted but not supported by hapticsim "
                         "(observations are vectors; no visual encoder is built)")
        if self.memory is not None:
            _unsupported("memory", "accepted but not supported by hapticsim (no recurrent policy; ignored)")
        if self.goal_conditioning_type != "hyper":
            _unsupported("goal_conditioning_type", "accepted but not supported by hapticsim (no goal "
                         "observations; ignored)")


@dataclass
class PPOHyperparameters:
    """``hyperparameters`` for ``trainer_type: ppo``."""

    batch_size: int = 1024  # settings.py HyperparamSettings (OnPolicyHyperparamSettings)
    buffer_size: int = 10240  # settings.py HyperparamSettings; docs: "(default = 10240 for PPO)"
    learning_rate: float = 3.0e-4  # settings.py HyperparamSettings; docs: "(default = 3e-4)"
    beta: float = 5.0e-3  # ppo/optimizer_torch.py PPOSettings
    epsilon: float = 0.2  # PPOSettings
    lambd: float = 0.95  # PPOSettings
    num_epoch: int = 3  # PPOSettings
    learning_rate_schedule: str = "linear"  # PPOSettings; docs: "(default = linear for PPO)"
    # None: follow learning_rate_schedule (settings.py check_hyperparam_schedules; PPOSettings' own default
    # "linear" equals learning_rate_schedule's default). After construction always a string.
    beta_schedule: str | None = None
    epsilon_schedule: str | None = None
    shared_critic: bool = False  # PPOSettings

    def __post_init__(self) -> None:
        _coerce(self)
        if self.beta_schedule is None:
            self.beta_schedule = self.learning_rate_schedule
        if self.epsilon_schedule is None:
            self.epsilon_schedule = self.learning_rate_schedule
        for name in ("learning_rate", "beta", "epsilon", "lambd"):
            _finite(self, name)
        _positive(self, "batch_size")
        _positive(self, "buffer_size")
        if self.batch_size > self.buffer_size:
            raise _error("batch_size", f"must not exceed buffer_size ({self.buffer_size}), got {self.batch_size}")
        _positive(self, "learning_rate")
        _non_negative(self, "beta")
        _unit_interval(self, "epsilon")
        _unit_interval(self, "lambd")
        _positive(self, "num_epoch")
        for name in ("learning_rate_schedule", "beta_schedule", "epsilon_schedule"):
            _choice(self, name, SCHEDULES)
        if self.shared_critic:
            _unsupported("shared_critic", "accepted but not supported by hapticsim (ignored)")


@dataclass
class RewardSignalSettings:
    """``reward_signals.extrinsic`` (and the common part of every reward signal)."""

    gamma: float = 0.99  # settings.py RewardSignalSettings
    strength: float = 1.0  # settings.py RewardSignalSettings
    network_settings: NetworkSettings = field(default_factory=NetworkSettings)  # settings.py

    def __post_init__(self) -> None:
        _coerce(self)
        self._check()

    def _check(self) -> None:
        _finite(self, "gamma")
        _finite(self, "strength")
        _unit_interval(self, "gamma")
        _non_negative(self, "strength")


@dataclass
class GAILSettings(RewardSignalSettings):
    """``reward_signals.gail``. ``demo_path`` is required, as in ML-Agents (``attr.ib(kw_only=True)``)."""

    learning_rate: float = 3e-4  # settings.py GAILSettings
    encoding_size: int | None = None  # settings.py GAILSettings (deprecated there: use network_settings)
    use_actions: bool = False  # settings.py GAILSettings
    use_vail: bool = False  # settings.py GAILSettings
    demo_path: str = field(kw_only=True)  # required, no default (settings.py)

    def __post_init__(self) -> None:
        _coerce(self)
        self._check()
        _finite(self, "learning_rate")
        _positive(self, "learning_rate")
        if self.encoding_size is not None:
            _positive(self, "encoding_size")
        if not self.demo_path:
            raise _error("demo_path", "must not be empty")
        if self.use_vail:
            _unsupported("use_vail", "accepted but not supported by hapticsim (plain GAIL discriminator is used)")


@dataclass
class BehavioralCloningSettings:
    """``behavioral_cloning``. ``steps: 0`` means constant strength throughout training (ML-Agents)."""

    demo_path: str  # required, no default (settings.py BehavioralCloningSettings)
    steps: int = 0  # settings.py BehavioralCloningSettings
    strength: float = 1.0  # settings.py
    samples_per_update: int = 0  # settings.py; 0 = all demonstrations every update
    num_epoch: int | None = None  # settings.py; None = the PPO num_epoch
    batch_size: int | None = None  # settings.py; None = the PPO batch_size

    def __post_init__(self) -> None:
        _coerce(self)
        if not self.demo_path:
            raise _error("demo_path", "must not be empty")
        _finite(self, "strength")
        _non_negative(self, "steps")
        _non_negative(self, "strength")
        _non_negative(self, "samples_per_update")
        if self.num_epoch is not None:
            _positive(self, "num_epoch")
        if self.batch_size is not None:
            _positive(self, "batch_size")


def _default_reward_signals() -> dict[str, RewardSignalSettings]:
    return {"extrinsic": RewardSignalSettings()}  # settings.py TrainerSettings.reward_signals factory


REWARD_SIGNAL_TYPES: dict[str, type[RewardSignalSettings]] = {"extrinsic": RewardSignalSettings, "gail": GAILSettings}
REWARD_SIGNALS_UNSUPPORTED: tuple[str, ...] = ("curiosity", "rnd")  # ML-Agents RewardSignalType, ignored here


@dataclass
class TrainerSettings:
    """One entry of ``behaviors:`` (or ``default_settings:``)."""

    trainer_type: str = "ppo"  # settings.py TrainerSettings; docs: "(default = ppo)"; only ppo here
    hyperparameters: PPOHyperparameters = field(default_factory=PPOHyperparameters)
    network_settings: NetworkSettings = field(default_factory=NetworkSettings)
    reward_signals: dict[str, RewardSignalSettings] = field(default_factory=_default_reward_signals)
    behavioral_cloning: BehavioralCloningSettings | None = None  # settings.py
    max_steps: int = 500000  # settings.py; docs: "(default = 500000)"
    time_horizon: int = 64  # settings.py; docs: "(default = 64)"
    summary_freq: int = 50000  # settings.py; docs: "(default = 50000)"
    keep_checkpoints: int = 5  # settings.py; docs: "(default = 5)"
    checkpoint_interval: int = 500000  # settings.py; docs: "(default = 500000)"
    even_checkpoints: bool = False  # settings.py (release 20+): checkpoint_interval = max_steps / keep_checkpoints
    threaded: bool = False  # settings.py (release 20+: False; older docs said true)
    init_path: str | None = None  # settings.py
    self_play: dict[str, Any] | None = None  # settings.py SelfPlaySettings; accepted, not supported

    def __post_init__(self) -> None:
        _check_trainer_type(self.trainer_type)
        _coerce(self)
        for name in ("max_steps", "time_horizon", "summary_freq", "keep_checkpoints", "checkpoint_interval"):
            _positive(self, name)
        if self.even_checkpoints:  # settings.py TrainerSettings._set_checkpoint_interval
            self.checkpoint_interval = max(1, int(self.max_steps / self.keep_checkpoints))
        if self.threaded:
            _unsupported("threaded", "accepted but not supported by hapticsim (updates never overlap "
                         "environment steps; ignored)")
        if self.init_path is not None:
            _unsupported("init_path", "accepted but not supported by hapticsim (ignored; use hapticsim-train "
                         "--resume)")
        if self.self_play is not None:
            _unsupported("self_play", "accepted but not supported by hapticsim (single agent; ignored)")


def _check_trainer_type(value: Any) -> None:
    if not isinstance(value, str):
        raise _error("trainer_type", f"expected a string, got {value!r}")
    if value != "ppo":
        kind = "an ML-Agents trainer hapticsim does not implement" if value in TRAINER_TYPES_ML_AGENTS else "unknown"
        raise _error("trainer_type", f"only 'ppo' is implemented by hapticsim, got {value!r} ({kind})")


GROUP_NAMES = ("force", "visual", "rl", "force-baseline", "visual-baseline")
"""The study's variants (``hapticsim.il.train.GROUPS``), the keys of ``guidance.groups``."""


@dataclass
class GroupGuidance:
    """``guidance.groups.<group>``: one group's overrides of the ``guidance:`` defaults.

    ``behavior``: the ``behaviors:`` entry whose settings the group's runs use (as an ML-Agents agent
    type has its own behavior name); None (the default) is the first behavior listed.
    ``bc_pretrain_updates``: None (the default) keeps ``guidance.bc_pretrain_updates``.
    """

    behavior: str | None = None
    bc_pretrain_updates: int | None = None

    def __post_init__(self) -> None:
        _coerce(self)
        if self.bc_pretrain_updates is not None:
            _non_negative(self, "bc_pretrain_updates")


@dataclass
class GuidanceSettings:
    """``guidance:``, hapticsim's extension of the ML-Agents learner (not an ML-Agents section).

    ``bc_pretrain_updates``: behavioural-cloning updates (each ``behavioral_cloning.num_epoch`` epochs over
    the demonstrations at BC's initial learning rate) run before the first rollout of a run that learns
    from demonstrations, after seeding the policy's observation normaliser with the demonstrations'
    statistics. This is the paper's "first initialized using deep imitation learning (DIL) and then further
    refined with deep reinforcement learning" (Sec. 5.1) as a separate phase; 0 (the default) is
    ML-Agents' behaviour, where BC only runs inline after each PPO update.

    ``groups``: per-group overrides (:class:`GroupGuidance`), keyed by the group names of
    :data:`GROUP_NAMES`; a group not listed uses the first behavior and ``bc_pretrain_updates``.
    """

    bc_pretrain_updates: int = 0
    groups: dict[str, GroupGuidance] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _coerce(self)
        _non_negative(self, "bc_pretrain_updates")
        for group in self.groups:
            if group not in GROUP_NAMES:
                raise _error(f"groups.{group}", _did_you_mean(group, GROUP_NAMES).replace("unknown key",
                                                                                          "unknown group"))

    def pretrain_updates(self, group: str) -> int:
        """The DIL pretraining updates of ``group``'s runs."""
        override = self.groups.get(group, GroupGuidance()).bc_pretrain_updates
        return self.bc_pretrain_updates if override is None else override


@dataclass
class StudyConfig:
    """A loaded configuration: ML-Agents behaviors, the environment (``hapticsim:``) and hapticsim's
    ``guidance:`` extension."""

    behaviors: dict[str, TrainerSettings] = field(default_factory=dict)
    hapticsim: EnvConfig = field(default_factory=EnvConfig)
    guidance: GuidanceSettings = field(default_factory=GuidanceSettings)
    source: Path | None = field(default=None, compare=False)  # the file it was read from, if any
    default_settings: TrainerSettings | None = None  # ML-Agents' default_settings (already merged into behaviors)

    def group_behavior(self, group: str) -> str | None:
        """The behavior name ``group``'s runs use: ``guidance.groups.<group>.behavior`` if given, else the
        first behavior listed (None when only ``default_settings`` are given)."""
        if group not in GROUP_NAMES:
            raise ValueError(f"group: expected one of {', '.join(GROUP_NAMES)}, got {group!r}")
        name = self.guidance.groups.get(group, GroupGuidance()).behavior
        if name is None and self.behaviors:
            name = next(iter(self.behaviors))
        return name

    def group_settings(self, group: str) -> TrainerSettings:
        """The trainer settings of ``group``'s runs (:meth:`group_behavior`)."""
        return self.behavior(self.group_behavior(group))

    def behavior(self, name: str | None = None) -> TrainerSettings:
        """The settings of behavior ``name``; with ``name=None`` the only behavior.

        As in ML-Agents, a behavior not listed gets ``default_settings`` when those are given.
        """
        if name is None:
            if len(self.behaviors) == 1:
                return next(iter(self.behaviors.values()))
            if not self.behaviors and self.default_settings is not None:
                return self.default_settings
            if not self.behaviors:
                raise ConfigError("behaviors", "no behavior is configured")
            raise ConfigError("behaviors", f"several behaviors are configured ({', '.join(self.behaviors)}); "
                              "name one")
        if name in self.behaviors:
            return self.behaviors[name]
        if self.default_settings is not None:
            return self.default_settings
        raise ConfigError(f"behaviors.{name}", _did_you_mean(name, self.behaviors).replace(
            "unknown key", "unknown behavior"))


# ---------------------------------------------------------------------------------------------------------
# Conversion from plain YAML values (type checks by the dataclasses' annotations).

_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _type_name(tp: Any) -> str:
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    if tp in names:
        return names[tp]
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return getattr(tp, "__name__", str(tp))


def _convert(tp: Any, value: Any, key: str) -> Any:
    """``value`` checked (and converted, for numbers and nested mappings) against annotation ``tp``."""
    origin = typing.get_origin(tp)
    if origin is Union or origin is types.UnionType:
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return _convert(options[0], value, key)
        for option in options:  # several scalar options (EnvConfig.condition: str | int): first exact match
            if isinstance(value, option) and not (option is int and isinstance(value, bool)):
                return value
        raise _error(key, f"expected {' or '.join(_type_name(o) for o in options)}, got {value!r}")
    if origin is dict:
        _, value_type = typing.get_args(tp)
        if value_type is RewardSignalSettings:
            return _reward_signals(value, key)
        if dataclasses.is_dataclass(value_type):  # guidance.groups: {name: GroupGuidance}
            if not isinstance(value, Mapping):
                raise _error(key, f"expected a mapping, got {value!r}")
            with _at(key):
                return {str(k): _convert(value_type, v, str(k)) for k, v in value.items()}
        if value_type is Any:
            if not isinstance(value, Mapping):
                raise _error(key, f"expected a mapping, got {value!r}")
            return dict(value)
        raise TypeError(f"unsupported annotation {tp!r}")  # pragma: no cover (schema error)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        with _at(key):
            return _build(tp, value)
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif tp is str:
        if isinstance(value, str):
            return value
    else:  # pragma: no cover (schema error)
        raise TypeError(f"unsupported annotation {tp!r}")
    raise _error(key, f"expected {_type_name(tp)}, got {value!r}")


def _coerce(obj: Any) -> None:
    """Check and convert every field of a dataclass instance in place (idempotent)."""
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        setattr(obj, f.name, _convert(hints[f.name], getattr(obj, f.name), f.name))


def _build(cls: type, data: Any) -> Any:
    """Instance of dataclass ``cls`` from mapping ``data`` (the path context names ``data``'s key)."""
    if not isinstance(data, Mapping):
        raise _error("", f"expected a mapping, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if not isinstance(key, str):
            raise _error(str(key), "keys must be strings")
        if key not in fields:
            raise _error(key, _did_you_mean(key, fields))
    for name, f in fields.items():
        if name not in data and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise _error(name, "required key is missing")
    if cls is TrainerSettings and "trainer_type" in data:
        # before the hyperparameters: SAC/POCA ones would otherwise be reported as unknown PPO keys
        _check_trainer_type(data["trainer_type"])
    hints = _hints(cls)
    kwargs = {name: _convert(hints[name], data[name], name) for name in fields if name in data}
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as exc:  # EnvConfig.validate: "field: message"
        name, sep, rest = str(exc).partition(": ")
        if sep and name in fields:
            raise _error(name, rest) from None
        raise _error("", str(exc)) from None


def _reward_signals(value: Any, key: str) -> dict[str, RewardSignalSettings]:
    with _at(key):
        if not isinstance(value, Mapping):
            raise _error("", f"expected a mapping, got {value!r}")
        signals: dict[str, RewardSignalSettings] = {}
        for name, raw in value.items():
            if isinstance(raw, RewardSignalSettings):
                signals[name] = raw
                continue
            if name in REWARD_SIGNALS_UNSUPPORTED:
                _unsupported(name, "reward signal accepted but not supported by hapticsim (only extrinsic and gail; "
                             "ignored)")
                continue
            if name not in REWARD_SIGNAL_TYPES:
                raise _error(str(name), _did_you_mean(str(name), [*REWARD_SIGNAL_TYPES, *REWARD_SIGNALS_UNSUPPORTED])
                             .replace("unknown key", "unknown reward signal"))
            with _at(name):
                if (isinstance(raw, Mapping) and raw.get("encoding_size") is not None
                        and "network_settings" not in raw):
                    # settings.py RewardSignalSettings.structure: deprecated encoding_size -> hidden_units
                    raw = {**raw, "network_settings": {"hidden_units": raw["encoding_size"]}}
                signals[name] = _build(REWARD_SIGNAL_TYPES[name], raw)
        return signals


# ---------------------------------------------------------------------------------------------------------
# YAML


class _Loader(yaml.SafeLoader):
    """SafeLoader reading YAML 1.2 floats without a dot (``3e-4``, ``5e6``) as floats; duplicate keys refused."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                mark = key_node.start_mark
                raise ConfigError("", f"duplicate key {key!r} (line {mark.line + 1}, column {mark.column + 1})")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _deep_update(base: dict[str, Any], update: Mapping[str, Any]) -> None:
    """settings.py deep_update_dict: nested mappings merged, everything else replaced."""
    for key, value in update.items():
        if key in base and isinstance(base[key], dict) and isinstance(value, Mapping):
            _deep_update(base[key], value)
        else:
            base[key] = copy.deepcopy(value)


def _settings_dict(settings: TrainerSettings) -> dict[str, Any]:
    return dataclasses.asdict(settings)


def _is_file(text: str) -> bool:
    try:
        return Path(text).is_file()
    except (OSError, ValueError):  # not a possible file name (too long, NUL byte)
        return False


def _read(path_or_text: str | os.PathLike[str]) -> tuple[str, Path | None]:
    if isinstance(path_or_text, os.PathLike):
        path = Path(path_or_text)
    elif "\n" not in path_or_text and (path_or_text.endswith((".yaml", ".yml")) or _is_file(path_or_text)):
        path = Path(path_or_text)
    else:
        return path_or_text, None
    return path.read_text(encoding="utf-8"), path.resolve()


def _drop_framework(raw: Any, name: str) -> Any:
    """ML-Agents drops the deprecated ``framework`` key with a warning (settings.py TrainerSettings.structure)."""
    if isinstance(raw, Mapping) and "framework" in raw:
        with _at(name) if name else contextlib.nullcontext():
            _unsupported("framework", "deprecated ML-Agents key, accepted and ignored")
        raw = {k: v for k, v in raw.items() if k != "framework"}
    return raw


def load_config(path_or_text: str | os.PathLike[str]) -> StudyConfig:
    """Read a study configuration from a file (a ``Path``, or a string naming a file) or from YAML text.

    Raises :class:`ConfigError` (a ``ValueError``) naming the offending key's path; warns with
    :class:`UnsupportedConfigWarning` for keys accepted but not supported.
    """
    text, source = _read(path_or_text)
    try:
        data = yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        where = f"{source}: " if source else ""
        raise ConfigError("", f"{where}invalid YAML: {exc}") from None
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError("", f"the configuration must be a mapping of sections, got {data!r}")
    allowed = ("behaviors", "default_settings", "hapticsim", "guidance", *RUN_SECTIONS_UNSUPPORTED)
    for key in data:
        if key not in allowed:
            raise ConfigError(str(key), _did_you_mean(str(key), allowed))

    for section in RUN_SECTIONS_UNSUPPORTED:
        value = data.get(section)
        if not value:  # absent, null, empty, debug: false
            continue
        keys = [f"{section}.{k}" for k in value] if isinstance(value, Mapping) else [section]
        warnings.warn(f"{', '.join(keys)}: accepted but not supported by hapticsim (ignored)",
                      UnsupportedConfigWarning, stacklevel=2)

    default_settings: TrainerSettings | None = None
    raw_default = data.get("default_settings")
    if raw_default is not None:
        with _at("default_settings"):
            default_settings = _build(TrainerSettings, _drop_framework(raw_default, ""))

    raw_behaviors = data.get("behaviors")
    if raw_behaviors is None:
        raw_behaviors = {}
    if not isinstance(raw_behaviors, Mapping):
        raise ConfigError("behaviors", f"expected a mapping of behavior names, got {raw_behaviors!r}")
    if not raw_behaviors and default_settings is None:
        raise ConfigError("behaviors", "no behavior is configured (give behaviors: <name>: ... or default_settings:)")
    behaviors: dict[str, TrainerSettings] = {}
    with _at("behaviors"):
        for name, raw in raw_behaviors.items():
            if not isinstance(name, str):
                raise _error(str(name), "behavior names must be strings")
            if not isinstance(raw, Mapping):
                raise _error(name, f"expected a mapping, got {raw!r}")
            raw = _drop_framework(raw, name)
            if default_settings is not None:  # settings.py TrainerSettings.structure: defaults under the behavior
                merged = _settings_dict(default_settings)
                _deep_update(merged, raw)
                raw = merged
            with _at(name):
                behaviors[name] = _build(TrainerSettings, raw)

    raw_env = data.get("hapticsim")
    with _at("hapticsim"):
        env = _build(EnvConfig, raw_env if raw_env is not None else {})
    raw_guidance = data.get("guidance")
    with _at("guidance"):
        guidance = _build(GuidanceSettings, raw_guidance if raw_guidance is not None else {})
    if default_settings is None:  # with default_settings, ML-Agents gives an unlisted behavior those
        for group, override in guidance.groups.items():
            if override.behavior is not None and override.behavior not in behaviors:
                raise ConfigError(f"guidance.groups.{group}.behavior",
                                  _did_you_mean(override.behavior, behaviors).replace("unknown key",
                                                                                      "unknown behavior"))
    return StudyConfig(behaviors=behaviors, hapticsim=env, guidance=guidance, source=source,
                       default_settings=default_settings)


def dump_config(config: StudyConfig) -> str:
    """YAML text of ``config`` with every value explicit; ``load_config(dump_config(c)) == c``."""
    data: dict[str, Any] = {}
    if config.default_settings is not None:
        data["default_settings"] = _settings_dict(config.default_settings)
    data["behaviors"] = {name: _settings_dict(s) for name, s in config.behaviors.items()}
    data["hapticsim"] = config.hapticsim.to_dict()
    data["guidance"] = dataclasses.asdict(config.guidance)
    header = ("# hapticsim study configuration (ML-Agents trainer format + hapticsim and guidance sections), "
              "written by dump_config\n")
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
