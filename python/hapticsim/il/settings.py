"""The study configuration's schema: Unity ML-Agents' trainer settings (``behaviors:``, ``default_settings:``)
and hapticsim's ``guidance:`` section, as dataclasses with ML-Agents' key names and defaults.

:mod:`hapticsim.il.config` describes the file and reads it; :mod:`hapticsim.il.structure` converts plain
values into these classes. Each default cites its origin in ML-Agents (release 20+ ``settings.py``,
``ppo/optimizer_torch.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hapticsim.envs.config import EnvConfig
from hapticsim.errors import UsageError
from hapticsim.il.env_factory_6d import Task6DSettings
from hapticsim.il.structure import (
    ConfigError,
    at_key,
    build,
    check_at_most,
    check_choice,
    check_finite,
    check_non_negative,
    check_positive,
    check_unit_interval,
    coerce_fields,
    config_error,
    did_you_mean,
    key_name,
    short_repr,
    warn_unsupported,
)

__all__ = [
    "BehavioralCloningSettings",
    "CONDITIONING_TYPES",
    "ENCODER_TYPES",
    "GAILSettings",
    "GROUP_NAMES",
    "GroupGuidance",
    "GuidanceSettings",
    "MAX_BUFFER_SIZE",
    "MAX_HIDDEN_UNITS",
    "MAX_NUM_LAYERS",
    "MemorySettings",
    "NetworkSettings",
    "PPOHyperparameters",
    "REWARD_SIGNAL_TYPES",
    "REWARD_SIGNALS_UNSUPPORTED",
    "RUN_SECTIONS_UNSUPPORTED",
    "RewardSignalSettings",
    "SCHEDULES",
    "StudyConfig",
    "StudySettings",
    "TRAINER_TYPES_ML_AGENTS",
    "TrainerSettings",
]


# Sanity bounds on sizes (a configuration is a file someone may send): a 4096-wide layer is 64 MB of float32
# weights (ML-Agents' examples use 32-512); a buffer of 2^20 visual observations (259 floats) is 1 GB, twice
# that with the raw copy GAIL needs (ML-Agents' examples use up to ~400k steps).
MAX_HIDDEN_UNITS = 4096
MAX_NUM_LAYERS = 32
MAX_BUFFER_SIZE = 1 << 20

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
        coerce_fields(self)
        check_positive(self, "sequence_length")
        check_positive(self, "memory_size")
        if self.memory_size % 2:  # ML-Agents' _check_valid_memory_size
            raise config_error("memory_size", f"must be divisible by 2, got {self.memory_size}")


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
        coerce_fields(self)
        check_positive(self, "hidden_units")
        check_at_most(self, "hidden_units", MAX_HIDDEN_UNITS, "a layer of that width would not fit in memory")
        check_positive(self, "num_layers")
        check_at_most(self, "num_layers", MAX_NUM_LAYERS, "far deeper than any ML-Agents network")
        check_choice(self, "vis_encode_type", ENCODER_TYPES)
        check_choice(self, "goal_conditioning_type", CONDITIONING_TYPES)
        if self.vis_encode_type != "simple":
            warn_unsupported("vis_encode_type", f"{short_repr(self.vis_encode_type)} is accepted but not "
                             "supported by hapticsim (observations are vectors; no visual encoder is built)")
        if self.memory is not None:
            warn_unsupported("memory", "accepted but not supported by hapticsim (no recurrent policy; ignored)")
        if self.goal_conditioning_type != "hyper":
            warn_unsupported("goal_conditioning_type", "accepted but not supported by hapticsim (no goal "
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
        coerce_fields(self)
        if self.beta_schedule is None:
            self.beta_schedule = self.learning_rate_schedule
        if self.epsilon_schedule is None:
            self.epsilon_schedule = self.learning_rate_schedule
        for name in ("learning_rate", "beta", "epsilon", "lambd"):
            check_finite(self, name)
        check_positive(self, "batch_size")
        check_at_most(self, "batch_size", MAX_BUFFER_SIZE, "the largest buffer")
        check_positive(self, "buffer_size")
        check_at_most(self, "buffer_size", MAX_BUFFER_SIZE, "the rollout buffer would not fit in memory")
        if self.batch_size > self.buffer_size:
            raise config_error("batch_size", f"must not exceed buffer_size ({self.buffer_size}), got {self.batch_size}")
        check_positive(self, "learning_rate")
        check_non_negative(self, "beta")
        check_unit_interval(self, "epsilon")
        check_unit_interval(self, "lambd")
        check_positive(self, "num_epoch")
        for name in ("learning_rate_schedule", "beta_schedule", "epsilon_schedule"):
            check_choice(self, name, SCHEDULES)
        if self.shared_critic:
            warn_unsupported("shared_critic", "accepted but not supported by hapticsim (ignored)")


@dataclass
class RewardSignalSettings:
    """``reward_signals.extrinsic`` (and the common part of every reward signal)."""

    gamma: float = 0.99  # settings.py RewardSignalSettings
    strength: float = 1.0  # settings.py RewardSignalSettings
    network_settings: NetworkSettings = field(default_factory=NetworkSettings)  # settings.py

    def __post_init__(self) -> None:
        coerce_fields(self)
        self._check()

    def _check(self) -> None:
        check_finite(self, "gamma")
        check_finite(self, "strength")
        check_unit_interval(self, "gamma")
        check_non_negative(self, "strength")


@dataclass
class GAILSettings(RewardSignalSettings):
    """``reward_signals.gail``. ``demo_path`` is required, as in ML-Agents (``attr.ib(kw_only=True)``)."""

    learning_rate: float = 3e-4  # settings.py GAILSettings
    encoding_size: int | None = None  # settings.py GAILSettings (deprecated there: use network_settings)
    use_actions: bool = False  # settings.py GAILSettings
    use_vail: bool = False  # settings.py GAILSettings
    demo_path: str = field(kw_only=True)  # required, no default (settings.py)

    def __post_init__(self) -> None:
        coerce_fields(self)
        self._check()
        check_finite(self, "learning_rate")
        check_positive(self, "learning_rate")
        if self.encoding_size is not None:
            check_positive(self, "encoding_size")
        if not self.demo_path:
            raise config_error("demo_path", "must not be empty")
        if self.use_vail:
            warn_unsupported("use_vail", "accepted but not supported by hapticsim (plain GAIL discriminator is used)")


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
        coerce_fields(self)
        if not self.demo_path:
            raise config_error("demo_path", "must not be empty")
        check_finite(self, "strength")
        check_non_negative(self, "steps")
        check_non_negative(self, "strength")
        check_non_negative(self, "samples_per_update")
        if self.num_epoch is not None:
            check_positive(self, "num_epoch")
        if self.batch_size is not None:
            check_positive(self, "batch_size")
            check_at_most(self, "batch_size", MAX_BUFFER_SIZE, "larger than any demonstration set")


def _default_reward_signals() -> dict[str, RewardSignalSettings]:
    return {"extrinsic": RewardSignalSettings()}  # settings.py TrainerSettings.reward_signals factory


REWARD_SIGNAL_TYPES: dict[str, type[RewardSignalSettings]] = {"extrinsic": RewardSignalSettings, "gail": GAILSettings}
REWARD_SIGNALS_UNSUPPORTED: tuple[str, ...] = ("curiosity", "rnd")  # ML-Agents RewardSignalType, ignored here


def _reward_signals(value: Any, key: str) -> dict[str, RewardSignalSettings]:
    with at_key(key):
        if not isinstance(value, Mapping):
            raise config_error("", f"expected a mapping, got {short_repr(value)}")
        signals: dict[str, RewardSignalSettings] = {}
        for name, raw in value.items():
            if isinstance(raw, RewardSignalSettings):
                signals[name] = raw
                continue
            if name in REWARD_SIGNALS_UNSUPPORTED:
                warn_unsupported(name, "reward signal accepted but not supported by hapticsim (only extrinsic and "
                                 "gail; ignored)")
                continue
            if name not in REWARD_SIGNAL_TYPES:
                known = [*REWARD_SIGNAL_TYPES, *REWARD_SIGNALS_UNSUPPORTED]
                raise config_error(str(name), did_you_mean(str(name), known).replace("unknown key",
                                                                                     "unknown reward signal"))
            with at_key(name):
                if (isinstance(raw, Mapping) and raw.get("encoding_size") is not None
                        and "network_settings" not in raw):
                    # settings.py RewardSignalSettings.structure: deprecated encoding_size -> hidden_units
                    raw = {**raw, "network_settings": {"hidden_units": raw["encoding_size"]}}
                signals[name] = build(REWARD_SIGNAL_TYPES[name], raw)
        return signals


@dataclass
class TrainerSettings:
    """One entry of ``behaviors:`` (or ``default_settings:``)."""

    trainer_type: str = "ppo"  # settings.py TrainerSettings; docs: "(default = ppo)"; only ppo here
    hyperparameters: PPOHyperparameters = field(default_factory=PPOHyperparameters)
    network_settings: NetworkSettings = field(default_factory=NetworkSettings)
    reward_signals: dict[str, RewardSignalSettings] = field(default_factory=_default_reward_signals,
                                                            metadata={"structure": _reward_signals})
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

    @classmethod
    def check_raw(cls, data: Mapping[str, Any]) -> None:
        """Before the hyperparameters are converted: SAC/POCA ones would otherwise be reported as unknown PPO
        keys."""
        if "trainer_type" in data:
            _check_trainer_type(data["trainer_type"])

    def __post_init__(self) -> None:
        _check_trainer_type(self.trainer_type)
        coerce_fields(self)
        for name in ("max_steps", "time_horizon", "summary_freq", "keep_checkpoints", "checkpoint_interval"):
            check_positive(self, name)
        if self.even_checkpoints:  # settings.py TrainerSettings._set_checkpoint_interval
            self.checkpoint_interval = max(1, int(self.max_steps / self.keep_checkpoints))
        if self.threaded:
            warn_unsupported("threaded", "accepted but not supported by hapticsim (updates never overlap "
                             "environment steps; ignored)")
        if self.init_path is not None:
            warn_unsupported("init_path", "accepted but not supported by hapticsim (ignored; use "
                             "hapticsim-train --resume)")
        if self.self_play is not None:
            warn_unsupported("self_play", "accepted but not supported by hapticsim (single agent; ignored)")


def _check_trainer_type(value: Any) -> None:
    if not isinstance(value, str):
        raise config_error("trainer_type", f"expected a string, got {short_repr(value)}")
    if value != "ppo":
        kind = "an ML-Agents trainer hapticsim does not implement" if value in TRAINER_TYPES_ML_AGENTS else "unknown"
        raise config_error("trainer_type", f"only 'ppo' is implemented by hapticsim, got {short_repr(value)} "
                           f"({kind})")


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
        coerce_fields(self)
        if self.bc_pretrain_updates is not None:
            check_non_negative(self, "bc_pretrain_updates")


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
        coerce_fields(self)
        check_non_negative(self, "bc_pretrain_updates")
        for group in self.groups:
            if group not in GROUP_NAMES:
                raise config_error(f"groups.{key_name(group)}", did_you_mean(group, GROUP_NAMES).replace("unknown key",
                                                                                               "unknown group"))

    def pretrain_updates(self, group: str) -> int:
        """The DIL pretraining updates of ``group``'s runs."""
        override = self.groups.get(group, GroupGuidance()).bc_pretrain_updates
        return self.bc_pretrain_updates if override is None else override


# A sanity bound on study.num_cpus: more torch threads than any node has only oversubscribes it, and Ray would
# never schedule a task asking for more CPUs than a node offers.
MAX_NUM_CPUS = 1024


@dataclass
class StudySettings:
    """``study:``, hapticsim's extension: how each run of a study (``hapticsim-train reproduce``,
    ``benchmarks/learning.py``) is run; not an ML-Agents section.

    ``num_cpus``: the CPUs of each training and evaluation run: its torch threads on the local pool and on
    Ray, and the CPUs its Ray task asks for (``--cpus-per-run`` overrides it). It is part of what determines a
    run's result: torch splits its reductions by thread, so the same run on 1 and on 2 threads ends with
    parameters that differ in their last bits (every group, already at the smoke preset's 512 steps). A run's
    id hashes the configuration text, so it changes with ``num_cpus``; :func:`hapticsim.il.config.dump_config`
    writes this section only when it differs from the defaults, so that the text, and every run id, of a
    configuration without it is what it was before the section existed.
    """

    num_cpus: int = 1

    def __post_init__(self) -> None:
        coerce_fields(self)
        check_positive(self, "num_cpus")
        check_at_most(self, "num_cpus", MAX_NUM_CPUS, "more threads than any node has")


@dataclass
class StudyConfig:
    """A loaded configuration: ML-Agents behaviors, the environment (``hapticsim:``) and hapticsim's
    ``guidance:`` and ``study:`` extensions."""

    behaviors: dict[str, TrainerSettings] = field(default_factory=dict)
    hapticsim: EnvConfig = field(default_factory=EnvConfig)
    guidance: GuidanceSettings = field(default_factory=GuidanceSettings)
    source: Path | None = field(default=None, compare=False)  # the file it was read from, if any
    default_settings: TrainerSettings | None = None  # ML-Agents' default_settings (already merged into behaviors)
    task: str = "3d"  # hapticsim.task: "3d" (the paper's task) | "6d" (hapticsim.il.env_factory_6d)
    study: StudySettings = field(default_factory=StudySettings)
    # the hapticsim: section's 6-DOF-only keys (task: 6d; their defaults otherwise)
    task_6d: Task6DSettings = field(default_factory=Task6DSettings)

    def group_behavior(self, group: str) -> str | None:
        """The behavior name ``group``'s runs use: ``guidance.groups.<group>.behavior`` if given, else the
        first behavior listed (None when only ``default_settings`` are given)."""
        if group not in GROUP_NAMES:
            raise UsageError(f"group: expected one of {', '.join(GROUP_NAMES)}, got {short_repr(group)}")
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
        raise ConfigError(f"behaviors.{name}", did_you_mean(name, self.behaviors).replace(
            "unknown key", "unknown behavior"))
