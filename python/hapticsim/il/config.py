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

Modules: :mod:`hapticsim.il.settings` (the schema), :mod:`hapticsim.il.structure` (the converter and
:class:`ConfigError`); this one reads the YAML. Their public names are re-exported here.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import os
import re
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from hapticsim.envs.config import EnvConfig
from hapticsim.il.settings import (
    CONDITIONING_TYPES,
    ENCODER_TYPES,
    GROUP_NAMES,
    REWARD_SIGNAL_TYPES,
    REWARD_SIGNALS_UNSUPPORTED,
    RUN_SECTIONS_UNSUPPORTED,
    SCHEDULES,
    TRAINER_TYPES_ML_AGENTS,
    BehavioralCloningSettings,
    GAILSettings,
    GroupGuidance,
    GuidanceSettings,
    MemorySettings,
    NetworkSettings,
    PPOHyperparameters,
    RewardSignalSettings,
    StudyConfig,
    TrainerSettings,
)
from hapticsim.il.structure import (
    ConfigError,
    UnsupportedConfigWarning,
    at_key,
    build,
    config_error,
    did_you_mean,
    warn_unsupported,
)

__all__ = [
    "BehavioralCloningSettings",
    "CONDITIONING_TYPES",
    "ConfigError",
    "ENCODER_TYPES",
    "GAILSettings",
    "GROUP_NAMES",
    "GroupGuidance",
    "GuidanceSettings",
    "MemorySettings",
    "NetworkSettings",
    "PPOHyperparameters",
    "REWARD_SIGNAL_TYPES",
    "REWARD_SIGNALS_UNSUPPORTED",
    "RUN_SECTIONS_UNSUPPORTED",
    "RewardSignalSettings",
    "SCHEDULES",
    "StudyConfig",
    "TRAINER_TYPES_ML_AGENTS",
    "TrainerSettings",
    "UnsupportedConfigWarning",
    "dump_config",
    "load_config",
]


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
        with at_key(name) if name else contextlib.nullcontext():
            warn_unsupported("framework", "deprecated ML-Agents key, accepted and ignored")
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
            raise ConfigError(str(key), did_you_mean(str(key), allowed))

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
        with at_key("default_settings"):
            default_settings = build(TrainerSettings, _drop_framework(raw_default, ""))

    raw_behaviors = data.get("behaviors")
    if raw_behaviors is None:
        raw_behaviors = {}
    if not isinstance(raw_behaviors, Mapping):
        raise ConfigError("behaviors", f"expected a mapping of behavior names, got {raw_behaviors!r}")
    if not raw_behaviors and default_settings is None:
        raise ConfigError("behaviors", "no behavior is configured (give behaviors: <name>: ... or default_settings:)")
    behaviors: dict[str, TrainerSettings] = {}
    with at_key("behaviors"):
        for name, raw in raw_behaviors.items():
            if not isinstance(name, str):
                raise config_error(str(name), "behavior names must be strings")
            if not isinstance(raw, Mapping):
                raise config_error(name, f"expected a mapping, got {raw!r}")
            raw = _drop_framework(raw, name)
            if default_settings is not None:  # settings.py TrainerSettings.structure: defaults under the behavior
                merged = _settings_dict(default_settings)
                _deep_update(merged, raw)
                raw = merged
            with at_key(name):
                behaviors[name] = build(TrainerSettings, raw)

    raw_env = data.get("hapticsim")
    with at_key("hapticsim"):
        env = build(EnvConfig, raw_env if raw_env is not None else {})
    raw_guidance = data.get("guidance")
    with at_key("guidance"):
        guidance = build(GuidanceSettings, raw_guidance if raw_guidance is not None else {})
    if default_settings is None:  # with default_settings, ML-Agents gives an unlisted behavior those
        for group, override in guidance.groups.items():
            if override.behavior is not None and override.behavior not in behaviors:
                raise ConfigError(f"guidance.groups.{group}.behavior",
                                  did_you_mean(override.behavior, behaviors).replace("unknown key",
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
