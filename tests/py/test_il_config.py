"""The study configuration loader: ML-Agents trainer YAML + hapticsim section (issue 5, section 2)."""

from __future__ import annotations

import dataclasses
import re
import textwrap
import warnings
from pathlib import Path

import pytest

from hapticsim.envs.config import EnvConfig
from hapticsim.il.config import (
    GROUP_NAMES,
    BehavioralCloningSettings,
    ConfigError,
    GAILSettings,
    GroupGuidance,
    GuidanceSettings,
    NetworkSettings,
    PPOHyperparameters,
    RewardSignalSettings,
    StudyConfig,
    TrainerSettings,
    UnsupportedConfigWarning,
    dump_config,
    load_config,
    load_config_text,
)

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "python" / "hapticsim" / "configs" / "paper.yaml"

# Like the PPO example of ML-Agents' docs/Training-Configuration-File.md / config/ppo/*.yaml, with
# default_settings (numbers written the ML-Agents way, 3.0e-4 and 5.0e5, and the bare 3e-4 / 5e5 too).
ML_AGENTS_YAML = """\
default_settings:
  trainer_type: ppo
  hyperparameters:
    batch_size: 64
    buffer_size: 12000
    learning_rate: 3e-4
  summary_freq: 12000
  keep_checkpoints: 3

behaviors:
  3DBall:
    trainer_type: ppo
    hyperparameters:
      batch_size: 64
      buffer_size: 12000
      learning_rate: 3.0e-4
      beta: 0.001
      epsilon: 0.2
      lambd: 0.99
      num_epoch: 3
      learning_rate_schedule: linear
    network_settings:
      normalize: true
      hidden_units: 128
      num_layers: 2
      vis_encode_type: simple
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    max_steps: 5e5
    time_horizon: 1000
  Walker:
    trainer_type: ppo
    hyperparameters:
      learning_rate_schedule: constant
    max_steps: 1.0e6
"""

# As written by mlagents-learn to results/<run-id>/configuration.yaml (release 20): every key explicit.
ML_AGENTS_DUMPED = """\
default_settings: null
behaviors:
  Pyramids:
    trainer_type: ppo
    hyperparameters:
      batch_size: 128
      buffer_size: 2048
      learning_rate: 0.0003
      beta: 0.01
      epsilon: 0.2
      lambd: 0.95
      num_epoch: 3
      shared_critic: false
      learning_rate_schedule: linear
      beta_schedule: linear
      epsilon_schedule: linear
    network_settings:
      normalize: false
      hidden_units: 512
      num_layers: 2
      vis_encode_type: simple
      memory: null
      goal_conditioning_type: hyper
      deterministic: false
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
        network_settings:
          normalize: false
          hidden_units: 128
          num_layers: 2
          vis_encode_type: simple
          memory: null
          goal_conditioning_type: hyper
          deterministic: false
    init_path: null
    keep_checkpoints: 5
    checkpoint_interval: 500000
    max_steps: 1000000
    time_horizon: 128
    summary_freq: 30000
    threaded: false
    self_play: null
    behavioral_cloning: null
env_settings:
  env_path: ./Pyramids
  num_envs: 1
engine_settings:
  no_graphics: true
environment_parameters: null
checkpoint_settings:
  run_id: Pyramids1
torch_settings:
  device: null
debug: false
"""

MINIMAL = """\
behaviors:
  PipeInsertion:
    trainer_type: ppo
    hyperparameters:
      batch_size: 128
      buffer_size: 2048
"""


def _load_quiet(text_or_path: str | Path) -> StudyConfig:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnsupportedConfigWarning)
        return load_config(text_or_path)


def _with(extra: str, under: str = "behaviors.PipeInsertion") -> str:
    """MINIMAL plus ``extra`` (YAML) nested at the dotted path ``under`` (created if needed)."""
    lines = MINIMAL.splitlines()
    depth = 0
    parts = under.split(".")
    out: list[str] = []
    i = 0
    for part in parts:  # find or create each level
        key = "  " * depth + part + ":"
        while i < len(lines) and lines[i] != key:
            out.append(lines[i])
            i += 1
        if i == len(lines):
            out.append(key)
        else:
            out.append(lines[i])
            i += 1
        depth += 1
    out.append(textwrap.indent(textwrap.dedent(extra).strip("\n"), "  " * depth))
    out.extend(lines[i:])
    return "\n".join(out) + "\n"


def _error(text: str) -> str:
    with pytest.raises(ConfigError) as info:
        _load_quiet(text)
    return str(info.value)


# --------------------------------------------------------------------------------------------- paper.yaml


def test_paper_yaml_has_table_1_values() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnsupportedConfigWarning)  # the paper uses only supported keys
        config = load_config(PAPER)
    assert config.source == PAPER.resolve()
    assert list(config.behaviors) == ["PipeInsertion"]
    b = config.behavior()
    assert b is config.behavior("PipeInsertion")
    assert b.trainer_type == "ppo"
    h = b.hyperparameters
    assert (h.batch_size, h.buffer_size, h.num_epoch) == (128, 2048, 3)
    assert h.learning_rate == pytest.approx(3e-4) and h.learning_rate_schedule == "linear"
    assert (h.beta, h.epsilon, h.lambd) == (pytest.approx(5e-3), 0.2, 0.95)
    assert (h.beta_schedule, h.epsilon_schedule) == ("linear", "linear")
    n = b.network_settings
    assert (n.hidden_units, n.num_layers, n.normalize, n.vis_encode_type, n.memory) == (128, 2, True, "simple", None)
    assert set(b.reward_signals) == {"extrinsic", "gail"}
    ext, gail = b.reward_signals["extrinsic"], b.reward_signals["gail"]
    assert type(ext) is RewardSignalSettings and (ext.strength, ext.gamma) == (1.0, 0.99)
    assert isinstance(gail, GAILSettings)
    assert (gail.strength, gail.gamma, gail.demo_path, gail.use_actions, gail.use_vail) == (
        0.01, 0.99, "demos/", True, False)
    assert (gail.network_settings.hidden_units, gail.network_settings.num_layers) == (256, 2)
    assert gail.network_settings.normalize is True
    bc = b.behavioral_cloning
    assert bc is not None
    assert (bc.demo_path, bc.strength, bc.steps, bc.samples_per_update) == ("demos/", 1.0, 10000, 0)
    assert (b.max_steps, b.time_horizon, b.summary_freq, b.keep_checkpoints) == (5_000_000, 64, 12000, 5)
    assert (b.threaded, b.init_path) == (False, None)
    env = config.hapticsim
    assert isinstance(env, EnvConfig)
    assert (env.obs_mode, env.condition, env.max_episode_steps) == ("force", 1, 10000)


def test_guided_yaml_is_the_paper_yaml_with_four_changes() -> None:
    """configs/guided.yaml: the lateral layout, DIL pretraining and constant BC for the force group, the
    paper's settings for the visual group (its header lists exactly these)."""
    paper, guided = load_config(PAPER), load_config(PAPER.parent / "guided.yaml")
    assert paper.guidance == GuidanceSettings(bc_pretrain_updates=0) and paper.hapticsim.distance_obs == "scalar"
    assert guided.guidance == GuidanceSettings(bc_pretrain_updates=1000, groups={
        "visual": GroupGuidance(behavior="PipeInsertionVisual", bc_pretrain_updates=0),
        "visual-baseline": GroupGuidance(behavior="PipeInsertionVisual")})
    assert guided.hapticsim == dataclasses.replace(paper.hapticsim, distance_obs="lateral")
    b = paper.behavior()
    assert guided.default_settings == b
    expected = dataclasses.replace(b, behavioral_cloning=dataclasses.replace(b.behavioral_cloning, steps=0,
                                                                             batch_size=32))
    assert guided.behaviors == {"PipeInsertion": expected, "PipeInsertionVisual": b}
    behaviors = {g: guided.group_behavior(g) for g in GROUP_NAMES}
    assert behaviors == {"force": "PipeInsertion", "rl": "PipeInsertion", "force-baseline": "PipeInsertion",
                         "visual": "PipeInsertionVisual", "visual-baseline": "PipeInsertionVisual"}
    assert {g: guided.guidance.pretrain_updates(g) for g in ("force", "visual")} == {"force": 1000, "visual": 0}


def test_guidance_section() -> None:
    config = load_config(MINIMAL + "guidance:\n  bc_pretrain_updates: 50\n")
    assert config.guidance.bc_pretrain_updates == 50
    assert load_config(dump_config(config)) == config
    assert load_config(MINIMAL).guidance == GuidanceSettings()
    assert _error(MINIMAL + "guidance:\n  bc_pretrain_updates: -1\n") == (
        "guidance.bc_pretrain_updates: must be non-negative, got -1")
    assert _error(MINIMAL + "guidance:\n  bc_pretrain_updates: many\n") == (
        "guidance.bc_pretrain_updates: expected an integer, got 'many'")
    assert _error(MINIMAL + "guidance:\n  pretrain: 5\n").startswith("guidance.pretrain: unknown key")


def test_guidance_groups_pick_a_behavior_and_a_pretraining_count() -> None:
    two = MINIMAL + "  Visual:\n    trainer_type: ppo\n    max_steps: 7\n"
    config = load_config(two + "guidance:\n  bc_pretrain_updates: 50\n  groups:\n"
                         "    visual: {behavior: Visual, bc_pretrain_updates: 0}\n    rl: {bc_pretrain_updates: 3}\n")
    assert config.group_behavior("visual") == "Visual" and config.group_settings("visual").max_steps == 7
    assert config.group_behavior("force") == "PipeInsertion"  # unlisted: the first behavior
    assert config.group_settings("force") is config.behaviors["PipeInsertion"]
    assert [config.guidance.pretrain_updates(g) for g in ("force", "visual", "rl")] == [50, 0, 3]
    assert load_config(dump_config(config)) == config
    with pytest.raises(ValueError, match="group: expected one of"):
        config.group_behavior("vision")
    # only default_settings: no behavior name; a group mapped to an unlisted name gets default_settings
    only_defaults = load_config("default_settings:\n  trainer_type: ppo\n  max_steps: 9\n"
                                "guidance:\n  groups:\n    force: {behavior: Anything}\n")
    assert only_defaults.group_behavior("rl") is None and only_defaults.group_settings("rl").max_steps == 9
    assert only_defaults.group_settings("force").max_steps == 9
    assert _error(two + "guidance:\n  groups:\n    visul: {behavior: Visual}\n") == (
        "guidance.groups.visul: unknown group (did you mean visual?)")
    assert _error(two + "guidance:\n  groups:\n    visual: {behavior: Visaul}\n") == (
        "guidance.groups.visual.behavior: unknown behavior (did you mean Visual?)")
    assert _error(two + "guidance:\n  groups:\n    visual: {bc_pretrain_updates: -2}\n") == (
        "guidance.groups.visual.bc_pretrain_updates: must be non-negative, got -2")
    assert _error(two + "guidance:\n  groups:\n    visual: {pretrain: 2}\n").startswith(
        "guidance.groups.visual.pretrain: unknown key")
    assert _error(two + "guidance:\n  groups: [visual]\n") == (
        "guidance.groups: expected a mapping, got ['visual']")


def test_group_names_are_the_trainers_groups() -> None:
    from hapticsim.il.train import GROUPS

    assert tuple(GROUPS) == GROUP_NAMES


def test_paper_yaml_comments_cite_the_paper() -> None:
    text = PAPER.read_text()
    assert "Table 1" in text and "Sec. 4" in text
    assert re.search(r"256.*inconsistent|inconsistent.*256", text)


# ------------------------------------------------------------------------------------ plain ML-Agents YAML


def test_plain_ml_agents_yaml_with_default_settings() -> None:
    config = load_config(ML_AGENTS_YAML)
    assert config.source is None
    assert set(config.behaviors) == {"3DBall", "Walker"}
    ball = config.behavior("3DBall")
    assert ball.hyperparameters.learning_rate == pytest.approx(3e-4)
    assert (ball.hyperparameters.beta, ball.hyperparameters.lambd) == (0.001, 0.99)
    assert ball.max_steps == 500_000 and isinstance(ball.max_steps, int)  # "5e5" read as a number
    assert ball.keep_checkpoints == 5  # the behavior overrides default_settings
    assert ball.summary_freq == 12000  # from default_settings
    assert ball.network_settings.normalize is True
    walker = config.behavior("Walker")
    # default_settings merged under the behavior, field by field (ML-Agents' deep_update_dict)
    assert (walker.hyperparameters.batch_size, walker.hyperparameters.buffer_size) == (64, 12000)
    assert walker.hyperparameters.learning_rate_schedule == "constant"
    assert walker.keep_checkpoints == 3 and walker.max_steps == 1_000_000
    assert walker.network_settings.normalize is False  # ML-Agents' default
    assert config.hapticsim == EnvConfig()  # no hapticsim: section -> EnvConfig defaults
    assert config.default_settings is not None and config.behavior("Unlisted") is config.default_settings
    with pytest.raises(ConfigError, match="several behaviors"):
        config.behavior()


def test_ml_agents_dumped_configuration_loads_and_warns_about_run_sections() -> None:
    with pytest.warns(UnsupportedConfigWarning) as record:
        config = load_config(ML_AGENTS_DUMPED)
    messages = [str(w.message) for w in record]
    joined = "\n".join(messages)
    for key in ("env_settings.env_path", "env_settings.num_envs", "engine_settings.no_graphics",
                "checkpoint_settings.run_id", "torch_settings.device"):
        assert key in joined
    assert "environment_parameters" not in joined and "debug" not in joined  # null / false: nothing ignored
    b = config.behavior()
    assert (b.hyperparameters.batch_size, b.network_settings.hidden_units, b.time_horizon) == (128, 512, 128)


def test_ml_agents_defaults() -> None:
    """Defaults are ML-Agents' (settings.py / PPOSettings, release 20+), not the paper's."""
    t = TrainerSettings()
    assert t.trainer_type == "ppo"
    assert (t.max_steps, t.time_horizon, t.summary_freq, t.keep_checkpoints, t.checkpoint_interval) == (
        500_000, 64, 50_000, 5, 500_000)
    assert (t.threaded, t.init_path, t.behavioral_cloning, t.even_checkpoints) == (False, None, None, False)
    assert list(t.reward_signals) == ["extrinsic"]
    h = t.hyperparameters
    assert (h.batch_size, h.buffer_size, h.learning_rate, h.beta, h.epsilon, h.lambd, h.num_epoch) == (
        1024, 10240, 3e-4, 5e-3, 0.2, 0.95, 3)
    assert (h.learning_rate_schedule, h.beta_schedule, h.epsilon_schedule) == ("linear",) * 3
    assert PPOHyperparameters(learning_rate_schedule="constant").beta_schedule == "constant"
    n = NetworkSettings()
    assert (n.normalize, n.hidden_units, n.num_layers, n.vis_encode_type, n.memory) == (False, 128, 2, "simple", None)
    g = GAILSettings(demo_path="d")
    assert (g.strength, g.gamma, g.learning_rate, g.use_actions, g.use_vail, g.encoding_size) == (
        1.0, 0.99, 3e-4, False, False, None)
    bc = BehavioralCloningSettings(demo_path="d")
    assert (bc.strength, bc.steps, bc.samples_per_update, bc.num_epoch, bc.batch_size) == (1.0, 0, 0, None, None)


def test_ml_agents_semantics() -> None:
    c = load_config(_with("max_steps: 1000\nkeep_checkpoints: 4\neven_checkpoints: true"))
    assert c.behavior().checkpoint_interval == 250
    c = load_config(_with("learning_rate_schedule: constant\nbeta_schedule: linear",
                          under="behaviors.PipeInsertion.hyperparameters"))
    h = c.behavior().hyperparameters
    assert (h.beta_schedule, h.epsilon_schedule) == ("linear", "constant")
    c = load_config(_with("reward_signals:\n  gail: {demo_path: d, encoding_size: 64}"))
    assert c.behavior().reward_signals["gail"].network_settings.hidden_units == 64  # deprecated encoding_size
    assert list(c.behavior().reward_signals) == ["gail"]


def test_file_path_as_string(tmp_path: Path) -> None:
    p = tmp_path / "run.yml"
    p.write_text(MINIMAL)
    assert load_config(str(p)).source == p.resolve()
    assert load_config(p) == load_config(MINIMAL)
    with pytest.raises(FileNotFoundError):
        load_config(str(tmp_path / "missing.yaml"))


def test_config_text_is_never_a_file_name(tmp_path: Path) -> None:
    """load_config_text (a run manifest's embedded configuration) reads the string as YAML, never as a path."""
    p = tmp_path / "run.yml"
    p.write_text(MINIMAL)
    assert load_config_text(MINIMAL) == load_config(p)
    for name in (str(p), str(tmp_path / "missing.yaml"), "/etc/hostname"):
        with pytest.raises(ConfigError, match="the configuration must be a mapping of sections"):
            load_config_text(name)
    with pytest.raises(ConfigError, match="expected the configuration's YAML text, got PosixPath"):
        load_config_text(p)  # type: ignore[arg-type]


@pytest.mark.parametrize("text, message", [
    ('behaviors:\n  P:\n    "a\\nb": 1\n', "behaviors.P.'a\\nb': unknown key"),
    ('behaviors:\n  "P\\nQ": 1\n', "behaviors.'P\\nQ': expected a mapping, got 1"),
    ('"x\\ny": 1\n', "'x\\ny': unknown key"),
    ('behaviors:\n  P:\n    reward_signals:\n      "a\\rb": {}\n', "behaviors.P.reward_signals.'a\\rb': unknown"),
    ('behaviors:\n  P: {}\nguidance:\n  groups:\n    "a\\nb": {}\n', "guidance.groups.'a\\nb': unknown group"),
    ('behaviors:\n  P: {}\nhapticsim:\n  "a\\u2028b": 1\n', "hapticsim.'a\\u2028b': unknown key"),
], ids=["behavior-key", "behavior-name", "section", "reward-signal", "group", "env-key"])
def test_keys_with_line_breaks_are_escaped_in_one_line_messages(text: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(text)
    assert str(info.value).startswith(message) and len(str(info.value).splitlines()) == 1


@pytest.mark.parametrize("text, message", [
    ("? - \n", r"^a key must be a string, got a sequence \(line 1, column 3\)$"),
    ("? {}\n", r"^a key must be a string, got a mapping \(line 1, column 3\)$"),
    ("behaviors:\n  ? [x]\n  : 1\n", r"^behaviors: a key must be a string, got a sequence \(line 2, column 5\)$"),
    ("1: 2\n", r"^a key must be a string, got '1' \(a YAML int\) \(line 1, column 1\)$"),
    ("behaviors:\n  P:\n    hyperparameters: {null: 1}\n",
     r"^behaviors\.P\.hyperparameters: a key must be a string, got 'null' \(a YAML null\)"),
    ("a: &a {? [1] : 2}\nbehaviors:\n  P:\n    <<: *a\n", r"^a: a key must be a string, got a sequence"),
    ("behaviors:\n  - {true: 1}\n", r"^behaviors\[0\]: a key must be a string, got 'true' \(a YAML bool\)"),
], ids=["sequence", "mapping", "behavior-sequence", "int", "null", "merged", "in-a-list"])
def test_non_string_keys_are_refused_naming_their_path(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_config(text)
    (tmp_path / "c.yaml").write_text(text)
    with pytest.raises(ConfigError, match=re.escape(str(tmp_path / "c.yaml")) + ": " + message.lstrip("^")):
        load_config(tmp_path / "c.yaml")


# ---------------------------------------------------------------------------------------- refused configs


def test_unknown_key_full_path_and_suggestion() -> None:
    msg = _error(MINIMAL.replace("batch_size: 128", "batch_sze: 128"))
    assert msg == "behaviors.PipeInsertion.hyperparameters.batch_sze: unknown key (did you mean batch_size?)"
    assert _error(_with("max_step: 10")) == "behaviors.PipeInsertion.max_step: unknown key (did you mean max_steps?)"
    assert "network_settings.hiden_units: unknown key (did you mean hidden_units?)" in _error(
        _with("hiden_units: 64", under="behaviors.PipeInsertion.network_settings"))
    assert _error("behavior:\n  X: {}\n").startswith("behavior: unknown key (did you mean behaviors?)")
    msg = _error(_with("reward_signals:\n  extrinsic:\n    strenght: 1.0"))
    assert msg == "behaviors.PipeInsertion.reward_signals.extrinsic.strenght: unknown key (did you mean strength?)"
    msg = _error(_with("reward_signals:\n  giel: {demo_path: d}"))
    assert msg.startswith("behaviors.PipeInsertion.reward_signals.giel: unknown reward signal (did you mean gail?)")
    msg = _error(MINIMAL + "default_settings:\n  hyperparameters: {bufer_size: 10}\n")
    assert msg == "default_settings.hyperparameters.bufer_size: unknown key (did you mean buffer_size?)"
    msg = _error(MINIMAL + "hapticsim:\n  obs_mod: force\n")
    assert msg == "hapticsim.obs_mod: unknown key (did you mean obs_mode?)"
    msg = _error(_with("xyzzy: 1"))
    assert msg.startswith("behaviors.PipeInsertion.xyzzy: unknown key (expected one of: trainer_type, ")


def test_ill_typed_values_path_and_type() -> None:
    msg = _error(_with("learning_rate: fast", under="behaviors.PipeInsertion.hyperparameters"))
    assert msg == "behaviors.PipeInsertion.hyperparameters.learning_rate: expected a number, got 'fast'"
    assert _error(_with("max_steps: 1.5")) == "behaviors.PipeInsertion.max_steps: expected an integer, got 1.5"
    assert _error(_with("max_steps: true")) == "behaviors.PipeInsertion.max_steps: expected an integer, got True"
    msg = _error(_with("normalize: 'yes please'", under="behaviors.PipeInsertion.network_settings"))
    assert msg == "behaviors.PipeInsertion.network_settings.normalize: expected true or false, got 'yes please'"
    msg = _error("behaviors:\n  P:\n    hyperparameters: 5\n")
    assert msg == "behaviors.P.hyperparameters: expected a mapping, got 5"
    msg = _error(_with("reward_signals:\n  gail: {demo_path: 3}"))
    assert msg == "behaviors.PipeInsertion.reward_signals.gail.demo_path: expected a string, got 3"
    msg = _error(_with("reward_signals:\n  gail: {strength: 0.01}"))
    assert msg == "behaviors.PipeInsertion.reward_signals.gail.demo_path: required key is missing"
    msg = _error(_with("behavioral_cloning: {strength: 1.0}"))
    assert msg == "behaviors.PipeInsertion.behavioral_cloning.demo_path: required key is missing"
    assert _error("behaviors:\n  X: 3\n") == "behaviors.X: expected a mapping, got 3"
    assert "duplicate key 'batch_size'" in _error(MINIMAL + "      batch_size: 64\n")


def test_out_of_range_values() -> None:
    msg = _error(MINIMAL.replace("batch_size: 128", "batch_size: 4096"))
    assert msg == "behaviors.PipeInsertion.hyperparameters.batch_size: must not exceed buffer_size (2048), got 4096"
    assert _error(MINIMAL.replace("buffer_size: 2048", "buffer_size: 0")).startswith(
        "behaviors.PipeInsertion.hyperparameters.buffer_size: must be positive")
    hp = "behaviors.PipeInsertion.hyperparameters"
    assert _error(_with("lambd: 1.5", under=hp)) == f"{hp}.lambd: must be in (0, 1], got 1.5"
    assert _error(_with("lambd: 0", under=hp)) == f"{hp}.lambd: must be in (0, 1], got 0.0"
    assert _error(_with("learning_rate: -1.0e-4", under=hp)).startswith(f"{hp}.learning_rate: must be positive")
    assert _error(_with("learning_rate: .nan", under=hp)).startswith(f"{hp}.learning_rate: must be finite")
    assert _error(_with("learning_rate_schedule: cosine", under=hp)) == (
        f"{hp}.learning_rate_schedule: expected one of linear, constant, got 'cosine'")
    assert _error(_with("num_epoch: 0", under=hp)).startswith(f"{hp}.num_epoch: must be positive")
    assert _error(_with("reward_signals:\n  extrinsic: {gamma: 1.01}")) == (
        "behaviors.PipeInsertion.reward_signals.extrinsic.gamma: must be in (0, 1], got 1.01")
    assert _error(_with("time_horizon: -5")).startswith("behaviors.PipeInsertion.time_horizon: must be positive")
    assert _error(_with("hidden_units: 0", under="behaviors.PipeInsertion.network_settings")).startswith(
        "behaviors.PipeInsertion.network_settings.hidden_units: must be positive")
    assert _error(_with("vis_encode_type: vit", under="behaviors.PipeInsertion.network_settings")).startswith(
        "behaviors.PipeInsertion.network_settings.vis_encode_type: expected one of simple, ")
    msg = _error(MINIMAL.replace("trainer_type: ppo", "trainer_type: sac"))
    assert msg.startswith("behaviors.PipeInsertion.trainer_type: only 'ppo' is implemented by hapticsim, got 'sac'")
    sac = "behaviors:\n  X:\n    trainer_type: sac\n    hyperparameters: {tau: 0.005}\n"
    assert _error(sac).startswith("behaviors.X.trainer_type: only 'ppo'")  # not "tau: unknown key"
    assert _error("{}").startswith("behaviors: no behavior is configured")


def test_errors_are_value_errors() -> None:
    with pytest.raises(ValueError, match=r"^behaviors\.PipeInsertion\.max_steps: must be positive"):
        _load_quiet(_with("max_steps: 0"))
    with pytest.raises(ConfigError) as info:
        PPOHyperparameters(batch_size=256, buffer_size=128)  # direct construction: relative path
    assert info.value.path == "batch_size"


# ------------------------------------------------------------------------------- accepted, not supported


@pytest.mark.parametrize(
    ("extra", "under", "key"),
    [
        ("memory: {sequence_length: 32, memory_size: 64}", "behaviors.PipeInsertion.network_settings",
         "behaviors.PipeInsertion.network_settings.memory"),
        ("vis_encode_type: nature_cnn", "behaviors.PipeInsertion.network_settings",
         "behaviors.PipeInsertion.network_settings.vis_encode_type"),
        ("threaded: true", "behaviors.PipeInsertion", "behaviors.PipeInsertion.threaded"),
        ("init_path: results/old", "behaviors.PipeInsertion", "behaviors.PipeInsertion.init_path"),
        ("reward_signals:\n  gail: {demo_path: d, use_vail: true}", "behaviors.PipeInsertion",
         "behaviors.PipeInsertion.reward_signals.gail.use_vail"),
        ("reward_signals:\n  curiosity: {strength: 0.02, gamma: 0.99}", "behaviors.PipeInsertion",
         "behaviors.PipeInsertion.reward_signals.curiosity"),
        ("reward_signals:\n  rnd: {strength: 0.01}", "behaviors.PipeInsertion",
         "behaviors.PipeInsertion.reward_signals.rnd"),
        ("self_play: {window: 10}", "behaviors.PipeInsertion", "behaviors.PipeInsertion.self_play"),
        ("framework: pytorch", "behaviors.PipeInsertion", "behaviors.PipeInsertion.framework"),
    ],
)
def test_unsupported_keys_warn_naming_the_key(extra: str, under: str, key: str) -> None:
    with pytest.warns(UnsupportedConfigWarning) as record:
        config = load_config(_with(extra, under=under))
    assert any(str(w.message).startswith(f"{key}: ") for w in record), [str(w.message) for w in record]
    assert "curiosity" not in config.behavior().reward_signals and "rnd" not in config.behavior().reward_signals


def test_run_sections_warn_naming_each_key() -> None:
    text = MINIMAL + "env_settings:\n  env_path: Build/Pipe\n  base_port: 5005\ntorch_settings:\n  device: cpu\n"
    with pytest.warns(UnsupportedConfigWarning) as record:
        load_config(text)
    messages = [str(w.message) for w in record]
    assert any("env_settings.env_path" in m and "env_settings.base_port" in m for m in messages)
    assert any("torch_settings.device" in m for m in messages)
    with pytest.warns(UnsupportedConfigWarning, match=r"^debug: accepted but not supported"):
        load_config(MINIMAL + "debug: true\n")


def test_supported_config_does_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_config(MINIMAL)
        load_config(dump_config(_load_quiet(PAPER)))


# ------------------------------------------------------------------------------------------- round trip


def test_round_trip() -> None:
    for text in (PAPER, ML_AGENTS_YAML, ML_AGENTS_DUMPED, MINIMAL):
        config = _load_quiet(text)
        dumped = dump_config(config)
        again = _load_quiet(dumped)
        assert again == config
        assert dump_config(again) == dumped
    built = StudyConfig(
        behaviors={"A": TrainerSettings(
            hyperparameters=PPOHyperparameters(batch_size=32, buffer_size=64, learning_rate=1e-5),
            reward_signals={"extrinsic": RewardSignalSettings(gamma=0.9),
                            "gail": GAILSettings(demo_path="x.npz", strength=0.5, encoding_size=16)},
            behavioral_cloning=BehavioralCloningSettings(demo_path="x.npz", num_epoch=2, batch_size=16))},
        hapticsim=EnvConfig(obs_mode="visual", condition="fixed", max_action_force_n=25.0),
    )
    assert load_config(dump_config(built)) == built


# ------------------------------------------------------------------------------------- hapticsim section


def test_hapticsim_section_builds_env_config() -> None:
    text = MINIMAL + textwrap.dedent("""\
        hapticsim:
          obs_mode: visual
          condition: 2
          decision_period_ticks: 10
          max_episode_steps: 500
          max_action_force_n: 40
          friction_coefficient: 0.5
        """)
    env = load_config(text).hapticsim
    assert env == EnvConfig(obs_mode="visual", condition=2, decision_period_ticks=10, max_episode_steps=500,
                            max_action_force_n=40.0, friction_coefficient=0.5)
    assert isinstance(env.max_action_force_n, float)
    assert load_config(MINIMAL + "hapticsim:\n  condition: fixed\n").hapticsim.condition == "fixed"
    assert load_config(MINIMAL + "hapticsim:\n  distance_obs: lateral\n").hapticsim.distance_obs == "lateral"
    assert load_config(MINIMAL + "hapticsim:\n  condition: '1'\n").hapticsim.condition == 1


def test_hapticsim_section_bad_values() -> None:
    msg = _error(MINIMAL + "hapticsim:\n  obs_mode: pixels\n")
    assert msg.startswith("hapticsim.obs_mode: expected one of ['force', 'position', 'visual'], got 'pixels'")
    assert _error(MINIMAL + "hapticsim:\n  distance_obs: vector\n") == (
        "hapticsim.distance_obs: expected one of ['lateral', 'scalar'], got 'vector'")
    assert _error(MINIMAL + "hapticsim:\n  condition: 3\n") == (
        "hapticsim.condition: expected one of 'fixed', 1, 2, got 3")
    assert _error(MINIMAL + "hapticsim:\n  max_episode_steps: ten\n") == (
        "hapticsim.max_episode_steps: expected an integer, got 'ten'")
    assert _error(MINIMAL + "hapticsim:\n  dt_s: .inf\n").startswith("hapticsim.dt_s: must be finite")
    assert _error(MINIMAL + "hapticsim: [force]\n") == "hapticsim: expected a mapping, got ['force']"


# ------------------------------------------------------------------------------- hostile files (issue 11)
BILLION_LAUGHS = """\
a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
behaviors: *i
"""


def test_alias_bomb_is_refused_before_it_expands(tmp_path: Path) -> None:
    path = tmp_path / "laughs.yaml"
    path.write_text(BILLION_LAUGHS)
    assert len(BILLION_LAUGHS) < 400
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert msg.startswith(f"{path.resolve()}: YAML refused: more than 100000 values once its aliases are expanded")
    assert len(msg) < 400
    many = "x: &x [1]\nbehaviors: {P: {}}\nlist: [" + ", ".join(["*x"] * 1001) + "]\n"
    assert "YAML refused: more than 1000 aliases" in _error(many)
    assert "YAML refused: an alias refers to the node that contains it" in _error("behaviors: &b {P: *b}\n")


def test_aliases_within_the_bounds_still_work() -> None:
    text = ("default_settings: &d\n  hyperparameters: &h {batch_size: 32, buffer_size: 64}\n"
            "behaviors:\n  A: {hyperparameters: *h}\n  B:\n    <<: *d\n    max_steps: 10\n")
    c = _load_quiet(text)
    assert c.behaviors["A"].hyperparameters.batch_size == 32 and c.behaviors["B"].max_steps == 10


def test_values_in_messages_are_shortened() -> None:
    msg = _error("behaviors: [" + ", ".join(str(k) for k in range(50_000)) + "]\n")
    assert msg.startswith("behaviors: expected a mapping of behavior names, got [0, 1, 2, 3, 4, 5, ...]")
    msg = _error(_with("learning_rate: " + "f" * 100_000, under="behaviors.PipeInsertion.hyperparameters"))
    assert msg.startswith("behaviors.PipeInsertion.hyperparameters.learning_rate: expected a number, got 'ffff")
    assert len(msg) < 200 and "..." in msg
    deep = "behaviors:\n  P:\n    max_steps: " + "[" * 40 + "]" * 40 + "\n"
    assert len(_error(deep)) < 200
    msg = _error(_with("k" * 1000 + ": 1"))
    assert len(msg) < 400 and msg.startswith("behaviors.PipeInsertion.kkkk")
    msg = _error("behaviors:\n  P: {\n")
    assert msg.startswith("invalid YAML: ") and "\n" not in msg and "(line 3, column 1)" in msg


@pytest.mark.parametrize("depth", [60, 100_000])
def test_deep_nesting_is_the_loaders_own_error(tmp_path: Path, depth: int) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("behaviors: " + "[" * depth + "]" * depth + "\n")
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path.resolve()))}: YAML refused: nested deeper than 50 "):
        load_config(path)
    block = "behaviors:\n" + "".join("  " * k + f"k{k}:\n" for k in range(1, 80)) + "  " * 80 + "v: 1\n"
    with pytest.raises(ConfigError, match="nested deeper than 50 levels"):
        load_config(block)


def test_oversized_and_binary_files_are_refused(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (2 << 20))
    with pytest.raises(ConfigError, match=r"big\.yaml: larger than 1048576 bytes"):
        load_config(big)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"behaviors: \xff\xfe\n")
    with pytest.raises(ConfigError, match=r"binary\.yaml: not UTF-8 text"):
        load_config(binary)
    folder = tmp_path / "dir.yaml"
    folder.mkdir()
    with pytest.raises(IsADirectoryError):  # an OSError naming the file
        load_config(folder)


@pytest.mark.parametrize(("extra", "under", "message"), [
    ("hidden_units: 100000000", "behaviors.PipeInsertion.network_settings",
     "behaviors.PipeInsertion.network_settings.hidden_units: must be at most 4096 (a layer of that width would not "
     "fit in memory), got 100000000"),
    ("num_layers: 100000", "behaviors.PipeInsertion.network_settings",
     "behaviors.PipeInsertion.network_settings.num_layers: must be at most 32 (far deeper than any ML-Agents "
     "network), got 100000"),
    ("reward_signals:\n  gail: {demo_path: d, network_settings: {hidden_units: 5000}}", "behaviors.PipeInsertion",
     "behaviors.PipeInsertion.reward_signals.gail.network_settings.hidden_units: must be at most 4096"),
    ("behavioral_cloning: {demo_path: d, batch_size: 2000000}", "behaviors.PipeInsertion",
     "behaviors.PipeInsertion.behavioral_cloning.batch_size: must be at most 1048576"),
])
def test_absurd_sizes_are_refused_with_a_bound(extra: str, under: str, message: str) -> None:
    assert _error(_with(extra, under=under)).startswith(message)


def test_absurd_buffer_and_batch_sizes_name_their_own_bound() -> None:
    assert _error(MINIMAL.replace("buffer_size: 2048", "buffer_size: 1000000000")) == (
        "behaviors.PipeInsertion.hyperparameters.buffer_size: must be at most 1048576 (the rollout buffer would not "
        "fit in memory), got 1000000000")
    text = MINIMAL.replace("batch_size: 128", "batch_size: 2000000000").replace("buffer_size: 2048",
                                                                                  "buffer_size: 2000000000")
    assert _error(text).startswith("behaviors.PipeInsertion.hyperparameters.batch_size: must be at most 1048576")
