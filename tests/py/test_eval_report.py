"""Evaluation (Tables 2-5 statistics) and the report's tables and figures."""

from __future__ import annotations

import csv
import math
import re

import numpy as np
import pytest
import torch

from hapticsim.controllers import scripted_action
from hapticsim.envs import EnvConfig
from hapticsim.eval import EvalResult, evaluate_policy, report

torch.set_num_threads(1)


class ScriptedBatchPolicy:
    """The privileged scripted controller over a PipeInsertionVecEnv (attached through ``env_hook``)."""

    def __init__(self) -> None:
        self.venv = None
        self.calls = 0

    def attach(self, venv) -> None:
        self.venv = venv

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        assert self.venv is not None
        self.calls += 1
        out = np.zeros((len(obs), 3))
        for i in range(len(obs)):
            s = self.venv.batch.state(i)
            T = np.asarray(s.T_world_outer)
            tip = T[:3, :3].T @ (np.asarray(s.position_m) - T[:3, 3])
            normal = obs[i, :3] if self.venv.config.obs_mode == "force" else np.asarray(s.previous_normal_force_n)
            out[i] = scripted_action(tip, normal, T[:3, :3], self.venv.scene.radial_clearance_m,
                                     self.venv.config.max_action_force_n)
        return out


def test_zero_policy_never_succeeds():
    cfg = EnvConfig(obs_mode="position", max_episode_steps=40)
    r = evaluate_policy(lambda o: np.zeros((len(o), 3)), cfg, condition=1, trials=4, num_envs=3)
    assert (r.trials, r.successes, r.lengths_success) == (4, 0, [])
    assert math.isnan(r.mean_length) and math.isnan(r.stderr_length)


def test_scripted_controller_succeeds_and_statistics_are_right():
    cfg = EnvConfig(obs_mode="force", max_episode_steps=600)
    policy = ScriptedBatchPolicy()
    r = evaluate_policy(policy, cfg, condition=1, trials=5, seed=3, num_envs=3, env_hook=policy.attach)
    assert r.trials == 5 and r.condition == 1
    assert r.successes == len(r.lengths_success) >= 4
    lengths = np.asarray(r.lengths_success, dtype=float)
    assert np.all((lengths >= 1) & (lengths <= 600))
    assert r.mean_length == pytest.approx(lengths.mean())
    assert r.stderr_length == pytest.approx(lengths.std(ddof=1) / np.sqrt(lengths.size))
    # trial k starts from reset(seed=seed + k): the same lengths whatever the number of environments
    policy2 = ScriptedBatchPolicy()
    r2 = evaluate_policy(policy2, cfg, condition=1, trials=5, seed=3, num_envs=5, env_hook=policy2.attach)
    assert sorted(r2.lengths_success) == sorted(r.lengths_success)


class NoisyScriptedPolicy(ScriptedBatchPolicy):
    """The scripted controller plus 15 N of the evaluation's noise per axis: a sampling policy."""

    deterministic = False

    def __call__(self, obs: np.ndarray, noise: np.ndarray) -> np.ndarray:  # type: ignore[override]
        assert noise.shape == (len(obs), 3)
        self.noise.append(noise)
        return super().__call__(obs) + 15.0 * noise / self.venv.config.max_action_force_n

    def __init__(self) -> None:
        super().__init__()
        self.noise: list[np.ndarray] = []


def test_sampling_policy_gets_per_trial_noise():
    """A sampling policy gets standard-normal noise from one generator per trial: the same result whatever
    the number of environments, another one than without noise."""
    cfg = EnvConfig(obs_mode="force", max_episode_steps=600)
    results = []
    for num_envs in (3, 5):
        policy = NoisyScriptedPolicy()
        results.append(evaluate_policy(policy, cfg, condition=1, trials=5, seed=3, num_envs=num_envs,
                                       env_hook=policy.attach))
    assert sorted(results[0].lengths_success) == sorted(results[1].lengths_success)
    noise = np.concatenate(policy.noise)
    assert abs(noise.mean()) < 0.1 and abs(noise.std() - 1.0) < 0.1
    plain = ScriptedBatchPolicy()
    r = evaluate_policy(plain, cfg, condition=1, trials=5, seed=3, num_envs=5, env_hook=plain.attach)
    assert sorted(r.lengths_success) != sorted(results[1].lengths_success)
    with pytest.raises(ValueError, match="seed: a sampling policy needs an integer seed >= 0, got -1"):
        evaluate_policy(NoisyScriptedPolicy(), cfg, condition=1, trials=1, seed=-1)


def test_action_selection_follows_the_run_configuration(tmp_path):
    """run_deterministic reads network_settings.deterministic of the behavior the run trained with."""
    import json

    from hapticsim.eval.evaluate import run_deterministic

    yaml_text = ("behaviors:\n  A:\n    network_settings: {deterministic: true}\n"
                 "  B:\n    network_settings: {deterministic: false}\n")
    ckpt = tmp_path / "run" / "checkpoints" / "step-000000064"
    ckpt.mkdir(parents=True)
    model = tmp_path / "run" / "final_model.zip"
    assert run_deterministic(model) is None  # no manifest
    for behavior, group, expected in (("A", "force", True), ("B", "force", False), (None, "visual", True)):
        (ckpt / "manifest.json").write_text(json.dumps({"config": yaml_text, "group": group, "behavior": behavior}))
        assert run_deterministic(model) is expected  # (None: the group's behavior, the first listed)
        assert run_deterministic(ckpt / "model.zip") is expected


def test_result_from_lengths():
    r = EvalResult.from_lengths(2, 10, [10, 20, 30])
    assert (r.successes, r.mean_length) == (3, 20.0)
    assert r.stderr_length == pytest.approx(10.0 / np.sqrt(3))
    assert r.success_rate == 0.3
    one = EvalResult.from_lengths(1, 5, [7])
    assert one.stderr_length == 0.0 and one.mean_length == 7.0


def _synthetic():
    rng = np.random.default_rng(0)
    group_of = {"rl": "rl_baseline", "force_base": "force-baseline", "visual_base": "visual_baseline"}
    group_of.update({f"force_{k}": "force" for k in (1, 2, 10)})
    group_of.update({f"visual_{k}": "visual" for k in (1, 2)})
    results, curves = {}, {}
    for n, run in enumerate(group_of):
        results[run] = {c: EvalResult.from_lengths(c, 100, list(rng.integers(50, 400, size=10 * n + c)))
                        for c in (1, 2)}
        steps = np.arange(0, 5000, 50)
        curves[run] = (steps, np.tanh(steps / (1000.0 + 300 * n)) + 0.05 * rng.standard_normal(steps.size))
    return results, group_of, curves


def test_tables_shape_and_values(tmp_path):
    results, group_of, _ = _synthetic()
    written = report.write_tables(results, group_of, tmp_path)
    assert sorted(written) == [2, 3, 4, 5]
    for number, (group, condition, _) in report.TABLES.items():
        csv_path, md_path = written[number]
        rows = list(csv.reader(csv_path.open()))
        n_runs = 3 if group == "force" else 2
        assert [row[0] for row in rows] == ["Trial", "Run", "Successes", "Mean", "STD err"]
        assert all(len(row) == 1 + 2 + n_runs for row in rows)
        assert rows[0][1:] == ["RL", "Base"] + [str(k) for k in range(1, n_runs + 1)]
        expected_runs = ["rl", f"{group}_base"] + [f"{group}_{k}" for k in ((1, 2, 10) if group == "force" else (1, 2))]
        assert rows[1][1:] == expected_runs  # natural order: force_10 after force_2
        for col, run in enumerate(expected_runs, start=1):
            r = results[run][condition]
            assert int(rows[2][col]) == r.successes
            assert float(rows[3][col]) == pytest.approx(r.mean_length, abs=0.05)
            assert float(rows[4][col]) == pytest.approx(r.stderr_length, abs=0.005)
        md = md_path.read_text()
        assert f"Table {number}." in md and md.count("\n|") == 6
    long_rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert len(long_rows) == 2 * len(results)


def test_read_curve_and_figures(tmp_path):
    results, group_of, curves = _synthetic()
    path = tmp_path / "episodes.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["step", "reward", "length", "success"])
        for s, r in zip(*curves["force_1"], strict=True):
            w.writerow([int(s), r, 10, 1])
    step, reward = report.read_curve(path)
    np.testing.assert_allclose(step, curves["force_1"][0])
    np.testing.assert_allclose(reward, curves["force_1"][1])
    curves["force_1"] = path  # a path is accepted too
    np.testing.assert_allclose(report.running_mean(np.array([1.0, 3.0, 5.0, 7.0]), 2), [1.0, 2.0, 4.0, 6.0])
    grid, mean, q25, q75 = report.group_band([(np.array([0.0, 10.0]), np.array([0.0, 1.0])),
                                              (np.array([0.0, 10.0]), np.array([1.0, 2.0]))], points=3)
    np.testing.assert_allclose(mean, [0.5, 1.0, 1.5])
    assert np.all(q25 <= mean) and np.all(mean <= q75)

    import matplotlib.image as mpimg

    written = report.write_figures(curves, results, group_of, tmp_path)
    assert sorted(written) == [6, 7, 8, 9]
    for p in written.values():
        assert p.stat().st_size > 10_000
        img = mpimg.imread(p)[..., :3]
        assert img.shape[0] > 200 and img.shape[1] > 300
        assert img.std() > 0.05  # not blank
        # not only the axes' greys: coloured curves or boxes are drawn
        assert (np.ptp(img, axis=-1) > 0.3).mean() > 0.001


def test_cli_evaluate_writes_tables(tmp_path, capsys):
    from hapticsim.cli import main
    from hapticsim.envs.vec_env import PipeInsertionVecEnv
    from hapticsim.eval import ObsRMS
    from hapticsim.il.trainer import GuidedPPO

    model = GuidedPPO(env=PipeInsertionVecEnv(2, obs_mode="position"), n_steps=8, batch_size=8, seed=0,
                      policy_kwargs={"net_arch": [8]})
    run = tmp_path / "rl_run"
    run.mkdir()
    model.save(run / "final_model.zip")
    ObsRMS(mean=np.zeros(2), var=np.ones(2)).save(run / "obs_rms.npz")
    cfg = tmp_path / "study.yaml"
    cfg.write_text("behaviors:\n  PipeInsertion:\n    trainer_type: ppo\nhapticsim:\n  max_episode_steps: 15\n")
    out = tmp_path / "results"
    assert main(["evaluate", str(run), "--condition", "1", "2", "--trials", "3", "--num-envs", "2",
                 "--config", str(cfg), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert re.search(r"rl_run\s+1\s+0/3", text) and re.search(r"rl_run\s+2\s+0/3", text)
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["run"], r["group"], r["condition"], r["trials"], r["successes"]) for r in rows] == [
        ("rl_run", "rl", "1", "3", "0"), ("rl_run", "rl", "2", "3", "0")]
    for name in ("table2_force_condition1", "table3_visual_condition1", "table4_force_condition2",
                 "table5_visual_condition2"):
        assert (out / f"{name}.csv").is_file() and (out / f"{name}.md").is_file()
    assert list(csv.reader((out / "table2_force_condition1.csv").open()))[1] == ["Run", "rl_run"]
    assert "actions: rl_run sampled" in text  # no run configuration: ML-Agents' default
    assert main(["evaluate", str(run), "--condition", "1", "--trials", "2", "--num-envs", "2", "--config", str(cfg),
                 "--deterministic", "--out", str(out)]) == 0
    assert "actions: rl_run mean" in capsys.readouterr().out


def test_observation_length_names_the_layout():
    """load_policy infers the environment layout from the model's observation length: every layout's
    length is listed, once (six distinct lengths)."""
    from hapticsim.eval.evaluate import OBS_DIM_TO_LAYOUT

    expected = {8: ("force", "scalar"), 258: ("visual", "scalar"), 2: ("position", "scalar"),
                9: ("force", "lateral"), 259: ("visual", "lateral"), 3: ("position", "lateral")}
    assert OBS_DIM_TO_LAYOUT == expected
