"""ONNX export of the deterministic actor: onnxruntime equals torch within 1e-5 (normalisation and clipping)."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch

pytest.importorskip("onnx")
ort = pytest.importorskip("onnxruntime")

from hapticsim.cli import main  # noqa: E402
from hapticsim.envs.vec_env import PipeInsertionVecEnv  # noqa: E402
from hapticsim.eval import ObsRMS, load_obs_rms, load_policy  # noqa: E402
from hapticsim.il.export import check_onnx, export_onnx, sample_observations  # noqa: E402
from hapticsim.il.trainer import GuidedPPO  # noqa: E402

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def model_and_rms():
    env = PipeInsertionVecEnv(2, obs_mode="force")
    model = GuidedPPO(env=env, n_steps=8, batch_size=8, seed=0, device="cpu",
                      policy_kwargs={"net_arch": [32, 32], "activation_fn": torch.nn.SiLU})
    with torch.no_grad():  # large actions so that the [-1, 1] clip is exercised
        model.policy.action_net.weight.mul_(300.0)
    rng = np.random.default_rng(1)
    rms = ObsRMS(mean=rng.normal(size=8) * 5, var=rng.uniform(0.2, 9.0, size=8), count=123.0, clip_obs=5.0,
                 epsilon=1e-8)
    return model, rms


def _ort_actions(path, obs):
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    return session.run(["actions"], {"obs": obs})[0]


def test_onnx_equals_torch_with_normalisation_and_clipping(model_and_rms, tmp_path):
    model, rms = model_and_rms
    path = export_onnx(model, tmp_path / "policy.onnx", obs_rms=rms)
    obs = sample_observations(8, 1000, 0, rms)
    x = rms.normalize(obs)
    assert np.mean(np.abs(x) == rms.clip_obs) > 0.05  # the observation clip is exercised
    expected, _ = model.predict(x, deterministic=True)
    assert 0.05 < np.mean(np.abs(expected) == 1.0) < 0.95  # the action clip is exercised, not everywhere
    got = _ort_actions(path, obs)
    assert got.shape == (1000, 3) and got.dtype == np.float32
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-5)
    assert check_onnx(model, path, n=1000, seed=0, obs_rms=rms) <= 1e-5
    # without the normaliser folded in, the exported actor differs: it is really part of the graph
    plain = export_onnx(model, tmp_path / "plain.onnx")
    assert np.max(np.abs(_ort_actions(plain, obs) - expected)) > 1e-2
    assert check_onnx(model, plain, n=1000, seed=0) <= 1e-5


def _saved_run(tmp_path, model, rms):
    """A run directory as hapticsim-train leaves one, without a configuration: model and normaliser."""
    run = tmp_path / "run"
    run.mkdir()
    model.save(run / "final_model.zip", exclude=["gail", "bc"])
    rms.save(run / "obs_rms.npz")
    return run


def test_saved_model_round_trip_and_cli(model_and_rms, tmp_path, capsys):
    model, rms = model_and_rms
    run = _saved_run(tmp_path, model, rms)
    loaded = load_obs_rms(run)
    np.testing.assert_array_equal(loaded.mean, rms.mean)
    policy = load_policy(run, deterministic=True)
    obs = sample_observations(8, 50, 3, rms)
    np.testing.assert_array_equal(policy(obs), model.predict(rms.normalize(obs), deterministic=True)[0])

    out = tmp_path / "cli.onnx"
    assert main(["export", str(run), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    match = re.search(r"max \|onnxruntime - torch\| over 1000 observations: (\S+)", text)
    assert match and float(match.group(1)) <= 1e-5 and "folded in" in text
    np.testing.assert_allclose(_ort_actions(out, obs), policy(obs), rtol=0, atol=1e-5)


def test_loaded_policy_samples_by_default(model_and_rms, tmp_path):
    """Without a run configuration load_policy samples, as ML-Agents does: mean + std * noise, clipped to
    the action space; zero noise is the mean action."""
    model, rms = model_and_rms
    run = _saved_run(tmp_path, model, rms)
    policy = load_policy(run)
    assert policy.deterministic is False
    obs = sample_observations(8, 50, 3, rms)
    with pytest.raises(ValueError, match="needs noise"):
        policy(obs)
    with pytest.raises(ValueError, match=r"noise: expected \(50, 3\), got \(50, 2\)"):
        policy(obs, np.zeros((50, 2)))
    mean = model.predict(rms.normalize(obs), deterministic=True)[0]
    np.testing.assert_allclose(policy(obs, np.zeros((50, 3))), mean, rtol=0, atol=1e-6)
    noise = np.random.default_rng(0).standard_normal((50, 3))
    with torch.no_grad():
        x = torch.as_tensor(rms.normalize(obs))
        raw_mean = model.policy.action_net(model.policy.mlp_extractor.forward_actor(
            model.policy.extract_features(x, model.policy.pi_features_extractor))).numpy()
        std = model.policy.log_std.exp().numpy()
    expected = np.clip(raw_mean + std * noise, -1.0, 1.0)
    got = policy(obs, noise)
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-6)
    assert np.abs(got - mean).max() > 1e-3


def test_train_module_normaliser_file_is_read(tmp_path):
    np.savez(tmp_path / "final_vecnormalize.npz", obs_mean=np.arange(3.0), obs_var=np.ones(3) * 4,
             obs_count=np.float64(7), ret_mean=np.float64(0), ret_var=np.float64(1), ret_count=np.float64(1),
             returns=np.zeros(2))
    rms = load_obs_rms(tmp_path)
    assert rms is not None and rms.count == 7.0 and rms.clip_obs == 5.0
    np.testing.assert_allclose(rms.normalize(np.array([[2.0, 1.0, 100.0]])), [[1.0, 0.0, 5.0]], atol=1e-6)
    assert load_obs_rms(tmp_path / "missing") is None
