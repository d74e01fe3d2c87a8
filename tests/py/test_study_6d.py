"""``reproduce`` on a ``task: 6d`` configuration: the demonstrations are the 6-DOF operator's (``.hsdemo`` format
version 2, task 6d), every group's runs train on them in the 6-DOF task (the visual groups included) and are
evaluated there."""

from __future__ import annotations

import json
from pathlib import Path

from hapticsim.cli import main
from hapticsim.configs import shipped_text
from hapticsim.demos import read_demonstration
from hapticsim.il.config import load_config
from hapticsim.il.train import find_checkpoints


def test_reproduce_smoke_on_a_6d_configuration(tmp_path: Path) -> None:
    text = shipped_text("guided").replace("\nhapticsim:", "\nhapticsim:\n  task: 6d\n  max_initial_tilt_rad: 0.04",
                                          1)
    config_path = tmp_path / "guided6d.yaml"
    config_path.write_text(text)
    assert load_config(config_path).task == "6d"
    assert main(["reproduce", "--preset", "smoke", "--config", str(config_path), "--out", str(tmp_path),
                 "--workers", "1"]) == 0
    out = tmp_path / "smoke"
    written = load_config(out / "config.yaml")
    assert written.task == "6d" and written.task_6d.max_initial_tilt_rad == 0.04
    demos = sorted((out / "demos").rglob("*.hsdemo"))
    assert [p.parent.name for p in demos] == ["force", "visual"]
    for path in demos:
        demo = read_demonstration(path)
        assert demo.version == 2 and demo.task == "6d" and demo.actions().shape[1] == 6
    summary = json.loads((out / "summary.json").read_text())
    dims = {"force_1": 15, "visual_1": 262, "rl": 6, "force_baseline": 15, "visual_baseline": 262}
    from hapticsim.eval.evaluate import load_policy

    for run, dim in dims.items():
        run_dir = out / "runs" / summary["runs"][run]["run_id"]
        manifest = json.loads((find_checkpoints(run_dir)[-1][1] / "manifest.json").read_text())
        env_config = manifest["env_config"]
        assert env_config["task"] == "6d" and env_config["max_initial_tilt_rad"] == 0.04, run
        assert load_policy(run_dir).obs_dim == dim and load_policy(run_dir).model.action_space.shape == (6,), run
        for c in (1, 2):
            assert 0.0 <= summary["runs"][run][f"success_c{c}"] <= 1.0
    for run in ("force_1", "visual_1"):  # trained on the 6-DOF demonstrations
        run_dir = out / "runs" / summary["runs"][run]["run_id"]
        manifest = json.loads((find_checkpoints(run_dir)[-1][1] / "manifest.json").read_text())
        assert Path(manifest["demos"][0]).resolve() in {p.resolve() for p in demos}, manifest.get("demos")
