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
    hapticsim:            # EnvConfig fields (hapticsim.envs.config), SI units; task: 6d and the 6-DOF-only keys
                          # (hapticsim.il.env_factory_6d) for the 6-DOF task
      obs_mode: force
      condition: 1
    guidance:             # hapticsim's extension (GuidanceSettings): DIL initialisation before PPO
      bc_pretrain_updates: 0
    study:                # hapticsim's extension (StudySettings): how each run of a study is run
      num_cpus: 1         # CPUs (torch threads) per run; reproduce --cpus-per-run overrides it

The dataclasses below carry ML-Agents' key names and ML-Agents' defaults. Defaults are those of
``ml-agents/mlagents/trainers/settings.py`` (release 20+, the plugin-based one with
``check_hyperparam_schedules`` and ``even_checkpoints``) and ``mlagents/trainers/ppo/optimizer_torch.py``
(``PPOSettings``), which agree with ``docs/Training-Configuration-File.md``; each default cites its origin.
The paper's values are not defaults: they live in the shipped ``paper`` configuration
(``python/hapticsim/configs/paper.yaml``).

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

Hostile files: the YAML is read with a SafeLoader (no Python tags) that bounds the file's size, its nesting
depth, its aliases and its size with aliases expanded (``MAX_*``), so a "billion laughs" file is refused
before it expands; values in messages are shortened (:func:`~hapticsim.il.structure.short_repr`).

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
from hapticsim.il.env_factory_6d import check_task, split_task, task_section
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
    StudySettings,
    TrainerSettings,
)
from hapticsim.il.structure import (
    ConfigError,
    UnsupportedConfigWarning,
    at_key,
    build,
    config_error,
    did_you_mean,
    key_name,
    short_repr,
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
    "StudySettings",
    "TRAINER_TYPES_ML_AGENTS",
    "TrainerSettings",
    "UnsupportedConfigWarning",
    "dump_config",
    "load_config",
    "load_config_text",
]


# ---------------------------------------------------------------------------------------------------------
# YAML


# Bounds on what a configuration may expand to. ML-Agents' own files have a few hundred nodes, no aliases
# and a nesting depth under 10; "billion laughs" (nested aliases) expands exponentially without them.
MAX_CONFIG_BYTES = 1 << 20
MAX_DEPTH = 50
MAX_ALIASES = 1000
MAX_NODES = 100_000  # nodes of the document with every alias expanded


class ConfigLimitError(yaml.MarkedYAMLError):  # type: ignore[misc, unused-ignore]  # yaml: no stubs
    """The YAML is refused before it is built: too deep, too many aliases, or too large once expanded."""


class _Loader(yaml.SafeLoader):  # type: ignore[misc, unused-ignore]
    """SafeLoader reading YAML 1.2 floats without a dot (``3e-4``, ``5e6``) as floats; duplicate keys refused;
    nesting depth, alias uses and the alias-expanded size bounded (``MAX_*``) while the document is composed,
    before any value is built."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise ConfigLimitError(problem=f"more than {MAX_ALIASES} aliases (*name)",
                                       problem_mark=self.peek_event().start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise ConfigLimitError(problem=f"nested deeper than {MAX_DEPTH} levels",
                                       problem_mark=self.peek_event().start_mark)
            return super().compose_node(parent, index)  # type: ignore[no-any-return, unused-ignore]
        finally:
            self._depth -= 1

    def compose_document(self) -> yaml.Node:
        node = super().compose_document()
        _check_expanded_size(node)
        _check_keys(node)
        return node  # type: ignore[no-any-return, unused-ignore]

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # "<<: *anchor": its keys may be overridden here
                continue
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                mark = key_node.start_mark
                raise ConfigError("", f"duplicate key {short_repr(key)} (line {mark.line + 1}, column "
                                  f"{mark.column + 1})")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)  # type: ignore[no-any-return, unused-ignore]


def _one_line(exc: yaml.YAMLError) -> str:
    """A YAML error as one line: what is wrong and where (PyYAML's own text quotes the line below it)."""
    if isinstance(exc, yaml.MarkedYAMLError):
        what = "; ".join(str(p) for p in (exc.context, exc.problem) if p)
        mark = exc.problem_mark or exc.context_mark
        if mark is not None:
            what += f" (line {mark.line + 1}, column {mark.column + 1})"
        return what
    return " ".join(str(exc).split())[:300]


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check_expanded_size(root: yaml.Node) -> None:
    """Refuse a document whose alias-expanded node count exceeds MAX_NODES, or that refers to itself (an
    alias inside its own anchor). Each distinct node is visited once: linear in the composed document."""
    size: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    open_nodes: set[int] = set()
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            open_nodes.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in _children(node))
            if size[key] > MAX_NODES:
                raise ConfigLimitError(problem=f"more than {MAX_NODES} values once its aliases are expanded",
                                       problem_mark=node.start_mark)
            continue
        if key in size:
            continue
        if key in open_nodes:
            raise ConfigLimitError(problem="an alias refers to the node that contains it", problem_mark=node.start_mark)
        open_nodes.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in size)


_STR_TAG = "tag:yaml.org,2002:str"
_MERGE_TAG = "tag:yaml.org,2002:merge"


def _check_keys(root: yaml.Node) -> None:
    """Refuse a mapping key that is not a string (``? [x]``, ``? {}``, ``1:``, ``null:``): every key of a
    configuration is a name. ConfigError naming the mapping's dotted path and the key's line. Runs on the
    composed document, before anything is built (a sequence or mapping key is unhashable there); each
    distinct node is visited once (aliases are not expanded)."""
    seen: set[int] = set()
    stack: list[tuple[yaml.Node, str]] = [(root, "")]
    while stack:
        node, path = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        children: list[tuple[yaml.Node, str]] = []
        if isinstance(node, yaml.SequenceNode):
            children = [(child, f"{path}[{i}]") for i, child in enumerate(node.value)]
        elif isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                if key_node.tag == _MERGE_TAG:  # "<<: *anchor" or "<<: [*a, *b]": the keys merged in here
                    merged = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                    children.extend((m, path) for m in merged)
                    continue
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag != _STR_TAG:
                    if isinstance(key_node, yaml.ScalarNode):
                        got = f"{short_repr(key_node.value)} (a YAML {key_node.tag.rsplit(':', 1)[-1]})"
                    else:
                        got = "a sequence" if isinstance(key_node, yaml.SequenceNode) else "a mapping"
                    mark = key_node.start_mark
                    raise ConfigError(path, f"a key must be a string, got {got} (line {mark.line + 1}, column "
                                      f"{mark.column + 1})")
                segment = key_name(key_node.value)
                children.append((value_node, f"{path}.{segment}" if path else segment))
        stack.extend(reversed(children))  # depth first in document order: a shared node named where first seen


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
        if len(path_or_text) > MAX_CONFIG_BYTES:
            raise ConfigError("", f"the configuration text is longer than {MAX_CONFIG_BYTES} characters")
        return path_or_text, None
    with open(path, "rb") as fh:  # a missing file or a directory: OSError naming it
        raw = fh.read(MAX_CONFIG_BYTES + 1)
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError("", f"{path}: larger than {MAX_CONFIG_BYTES} bytes, not a configuration file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError("", f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return text, path.resolve()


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
    :class:`UnsupportedConfigWarning` for keys accepted but not supported. A string is read as a file name
    when it looks like one: configuration text from elsewhere (a run's manifest) goes to
    :func:`load_config_text`, which never reads a file.
    """
    text, source = _read(path_or_text)
    return _parse(text, source)


def load_config_text(text: str) -> StudyConfig:
    """Read a study configuration from YAML text only: the string is never taken for a file name (a run's
    manifest embeds its configuration; a manifest from elsewhere must not make hapticsim read a file).
    Otherwise as :func:`load_config`."""
    if not isinstance(text, str):
        raise ConfigError("", f"expected the configuration's YAML text, got {type(text).__name__}")
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError("", f"the configuration text is longer than {MAX_CONFIG_BYTES} characters")
    return _parse(text, None)


def _parse(text: str, source: Path | None) -> StudyConfig:
    """The configuration of YAML ``text`` (read from ``source``, named in messages, when not None)."""
    where = f"{source}: " if source else ""
    try:
        data = yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except ConfigLimitError as exc:
        raise ConfigError("", f"{where}YAML refused: {_one_line(exc)}") from None
    except yaml.YAMLError as exc:
        raise ConfigError("", f"{where}invalid YAML: {_one_line(exc)}") from None
    except ConfigError as exc:  # a duplicate or non-string key: "<file>: <key path>: <problem>"
        if where:
            raise ConfigError("", f"{where}{exc}") from None
        raise ConfigError(exc.path, exc.message) from None
    except RecursionError:  # the depth bound stops nesting first; this is the backstop
        raise ConfigError("", f"{where}YAML refused: nested too deeply") from None
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError("", f"the configuration must be a mapping of sections, got {short_repr(data)}")
    allowed = ("behaviors", "default_settings", "hapticsim", "guidance", "study", *RUN_SECTIONS_UNSUPPORTED)
    for key in data:
        if key not in allowed:
            raise ConfigError(key_name(key), did_you_mean(key, allowed))

    for section in RUN_SECTIONS_UNSUPPORTED:
        value = data.get(section)
        if not value:  # absent, null, empty, debug: false
            continue
        keys = [f"{section}.{k}" for k in value] if isinstance(value, Mapping) else [section]
        warnings.warn(f"{', '.join(keys)}: accepted but not supported by hapticsim (ignored)",
                      UnsupportedConfigWarning, stacklevel=3)

    default_settings: TrainerSettings | None = None
    raw_default = data.get("default_settings")
    if raw_default is not None:
        with at_key("default_settings"):
            default_settings = build(TrainerSettings, _drop_framework(raw_default, ""))

    raw_behaviors = data.get("behaviors")
    if raw_behaviors is None:
        raw_behaviors = {}
    if not isinstance(raw_behaviors, Mapping):
        raise ConfigError("behaviors", f"expected a mapping of behavior names, got {short_repr(raw_behaviors)}")
    if not raw_behaviors and default_settings is None:
        raise ConfigError("behaviors", "no behavior is configured (give behaviors: <name>: ... or default_settings:)")
    behaviors: dict[str, TrainerSettings] = {}
    with at_key("behaviors"):
        for name, raw in raw_behaviors.items():
            if not isinstance(name, str):
                raise config_error(str(name), "behavior names must be strings")
            if not isinstance(raw, Mapping):
                raise config_error(name, f"expected a mapping, got {short_repr(raw)}")
            raw = _drop_framework(raw, name)
            if default_settings is not None:  # settings.py TrainerSettings.structure: defaults under the behavior
                merged = _settings_dict(default_settings)
                _deep_update(merged, raw)
                raw = merged
            with at_key(name):
                behaviors[name] = build(TrainerSettings, raw)

    raw_env = data.get("hapticsim")
    with at_key("hapticsim"):
        task, raw_env, settings_6d = split_task(raw_env)  # task: 3d | 6d (hapticsim.il.env_factory_6d)
        env = build(EnvConfig, raw_env if raw_env is not None else {})
        check_task(task, env, settings_6d)
    raw_guidance = data.get("guidance")
    with at_key("guidance"):
        guidance = build(GuidanceSettings, raw_guidance if raw_guidance is not None else {})
    raw_study = data.get("study")
    with at_key("study"):
        study = build(StudySettings, raw_study if raw_study is not None else {})
    if default_settings is None:  # with default_settings, ML-Agents gives an unlisted behavior those
        for group, override in guidance.groups.items():
            if override.behavior is not None and override.behavior not in behaviors:
                raise ConfigError(f"guidance.groups.{group}.behavior",
                                  did_you_mean(override.behavior, behaviors).replace("unknown key",
                                                                                      "unknown behavior"))
    return StudyConfig(behaviors=behaviors, hapticsim=env, guidance=guidance, source=source,
                       default_settings=default_settings, task=task, task_6d=settings_6d, study=study)


def dump_config(config: StudyConfig) -> str:
    """YAML text of ``config`` with every value explicit; ``load_config(dump_config(c)) == c``."""
    data: dict[str, Any] = {}
    if config.default_settings is not None:
        data["default_settings"] = _settings_dict(config.default_settings)
    data["behaviors"] = {name: _settings_dict(s) for name, s in config.behaviors.items()}
    data["hapticsim"] = task_section(config.task, config.hapticsim, config.task_6d)
    data["guidance"] = dataclasses.asdict(config.guidance)
    if config.study != StudySettings():  # only when set: the text (so run ids) of other configurations unchanged
        data["study"] = dataclasses.asdict(config.study)
    header = ("# hapticsim study configuration (ML-Agents trainer format + hapticsim and guidance sections), "
              "written by dump_config\n")
    text: str = yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
    return header + text
