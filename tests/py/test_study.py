"""`hapticsim-train reproduce --preset smoke` runs end to end and writes every table and figure."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from hapticsim.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_reproduce_smoke_writes_every_table_and_figure(tmp_path: Path) -> None:
    code = main(["reproduce", "--preset", "smoke", "--config", str(ROOT / "configs" / "paper.yaml"),
                 "--out", str(tmp_path), "--workers", "1"])
    assert code == 0
    out = tmp_path / "smoke"
    for n, stem in ((2, "force_condition1"), (3, "visual_condition1"), (4, "force_condition2"),
                    (5, "visual_condition2")):
        for ext in ("csv", "md"):
            table = out / f"table{n}_{stem}.{ext}"
            assert table.exists() and table.stat().st_size > 0, table
    for fig in ("fig6_reward_curves", "fig7_group_distribution", "fig8_lengths_condition1",
                "fig9_lengths_condition2"):
        with Image.open(out / f"{fig}.png") as im:
            assert im.size[0] > 200 and im.size[1] > 200
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["runs"]) == {"force_1", "visual_1", "rl", "force_baseline", "visual_baseline"}
    for run in summary["runs"].values():
        assert 0.0 <= run["success_c1"] <= 1.0 and 0.0 <= run["success_c2"] <= 1.0
        assert run["deterministic"] is False  # paper.yaml: ML-Agents' default, sampled actions
    assert len(list((out / "demos" / "force").glob("*.hsdemo"))) == 1
    assert (out / "runs" / "force_1" / "final_model.zip").exists()


def test_reproduce_smoke_with_the_guided_config(tmp_path: Path) -> None:
    """configs/guided.yaml: every run observes the lateral layout, the force runs are initialised by
    behavioural cloning, the visual runs use their own behavior without pretraining; the preset reaches
    every behavior; --distance-obs overrides the configuration's layout."""
    from hapticsim.eval.evaluate import load_policy
    from hapticsim.il.config import load_config
    from hapticsim.study import PRESETS, _preset_config

    assert main(["reproduce", "--preset", "smoke", "--config", str(ROOT / "configs" / "guided.yaml"),
                 "--out", str(tmp_path), "--workers", "1"]) == 0
    out = tmp_path / "smoke"
    config = load_config(out / "config.yaml")
    assert config.hapticsim.distance_obs == "lateral" and config.guidance.bc_pretrain_updates == 1000
    dims = {run: load_policy(out / "runs" / run).obs_dim for run in ("force_1", "visual_1", "rl")}
    assert dims == {"force_1": 9, "visual_1": 259, "rl": 3}
    from hapticsim.il.train import find_checkpoints

    used = {}
    for run in ("force_1", "visual_1", "rl", "force_baseline", "visual_baseline"):
        manifest = json.loads((find_checkpoints(out / "runs" / run)[-1][1] / "manifest.json").read_text())
        used[run] = (manifest["behavior"], manifest["bc_pretrain_updates"])
    assert used == {"force_1": ("PipeInsertion", 1000), "visual_1": ("PipeInsertionVisual", 0),
                    "rl": ("PipeInsertion", 0), "force_baseline": ("PipeInsertion", 0),
                    "visual_baseline": ("PipeInsertionVisual", 0)}
    smoke = PRESETS["smoke"]
    for settings in (*config.behaviors.values(), config.default_settings):
        assert settings is not None and settings.max_steps == smoke.total_steps
        assert settings.hyperparameters.buffer_size == smoke.buffer_size
    # --distance-obs reaches the configuration every run is trained and evaluated with.
    guided = load_config(ROOT / "configs" / "guided.yaml")
    assert _preset_config(guided, PRESETS["smoke"], "scalar").hapticsim.distance_obs == "scalar"
    assert _preset_config(guided, PRESETS["smoke"]).hapticsim.distance_obs == "lateral"
    with pytest.raises(SystemExit):
        main(["reproduce", "--preset", "smoke", "--distance-obs", "vector"])


def test_reproduce_rejects_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["reproduce", "--preset", "huge"])
    assert main(["reproduce", "--preset", "smoke", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert "workers" in capsys.readouterr().err
