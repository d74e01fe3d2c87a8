"""hapticsim.il.artifacts: model files are read without unpickling anything (issue 11 §1)."""

from __future__ import annotations

import base64
import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from hapticsim.cli import main
from hapticsim.envs.vec_env import PipeInsertionVecEnv
from hapticsim.errors import ArtifactError, HapticsimError
from hapticsim.eval import load_policy
from hapticsim.il.artifacts import load_model
from hapticsim.il.trainer import GuidedPPO

torch.set_num_threads(1)


class _CreatesFile:
    """Unpickling this opens (creates) ``path``: the stand-in for arbitrary code in a crafted file."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):  # noqa: ANN204 - pickle protocol
        return (open, (str(self.path), "w"))


def _payload(marker: Path) -> str:
    return base64.b64encode(pickle.dumps(_CreatesFile(marker))).decode()


def _rewrite(zip_path: Path, replace: dict[str, bytes]) -> None:
    with zipfile.ZipFile(zip_path) as z:
        members = {name: z.read(name) for name in z.namelist()}
    members.update(replace)
    with zipfile.ZipFile(zip_path, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)


def _poison_data(zip_path: Path, marker: Path) -> dict:
    """Every ``":serialized:"`` entry of the zip's ``data`` JSON, and one more key, becomes the payload."""
    with zipfile.ZipFile(zip_path) as z:
        data = json.loads(z.read("data"))
    for value in data.values():
        if isinstance(value, dict) and ":serialized:" in value:
            value[":serialized:"] = _payload(marker)
    data["extra"] = {":type:": "<class 'object'>", ":serialized:": _payload(marker)}
    _rewrite(zip_path, {"data": json.dumps(data).encode()})
    return data


@pytest.fixture(scope="module")
def model():
    env = PipeInsertionVecEnv(2, obs_mode="position")
    return GuidedPPO(env=env, n_steps=8, batch_size=8, seed=0, device="cpu",
                     policy_kwargs={"net_arch": [16, 16], "activation_fn": torch.nn.SiLU})


def _run(tmp_path: Path, model, name: str = "final_model.zip") -> Path:
    run = tmp_path / "run"
    target = run / name
    target.parent.mkdir(parents=True)
    model.save(target)
    return run


def test_the_payload_really_runs_code_under_sb3(model, tmp_path):
    """The crafted entry is live: SB3's own decoding of ``data`` creates the marker (so the tests below,
    where it is not created, test the loader and not a dud)."""
    from stable_baselines3.common.save_util import json_to_data

    run = _run(tmp_path, model)
    marker = tmp_path / "pwned"
    data = _poison_data(run / "final_model.zip", marker)
    json_to_data(json.dumps(data))
    assert marker.exists()


@pytest.mark.parametrize("name", ["final_model.zip", "checkpoints/step-000000064/model.zip"])
def test_evaluate_and_export_never_unpickle_the_data_json(model, tmp_path, name):
    run = _run(tmp_path, model, name)
    marker = tmp_path / "pwned"
    _poison_data(run / name, marker)

    loaded = load_model(run / name)  # the weights are read safely, the pickles ignored
    obs = np.random.default_rng(0).standard_normal((20, 2)).astype(np.float32)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    policy = load_policy(run, deterministic=True)  # find_model picks the doctored checkpoint without a final model
    np.testing.assert_array_equal(policy(obs), model.predict(obs, deterministic=True)[0])
    cfg = tmp_path / "short.yaml"
    cfg.write_text("behaviors:\n  PipeInsertion:\n    trainer_type: ppo\nhapticsim:\n  max_episode_steps: 5\n")
    assert main(["evaluate", str(run), "--condition", "1", "--trials", "1", "--num-envs", "1", "--config", str(cfg),
                 "--out", str(tmp_path / "results")]) == 0
    pytest.importorskip("onnxruntime")
    from hapticsim.il.export import export_onnx

    export_onnx(run, tmp_path / "api.onnx")
    assert main(["export", str(run), "--out", str(tmp_path / "cli.onnx"), "--n", "10"]) == 0
    assert not marker.exists()


def _refused(args: list[str]) -> None:
    """The CLI refuses: a non-zero exit code, or the project's error raised to the caller."""
    try:
        rc = main(args)
    except HapticsimError:
        return
    assert rc != 0


def test_a_pickle_in_the_weights_is_refused(model, tmp_path):
    run = _run(tmp_path, model)
    marker = tmp_path / "pwned"
    buf = io.BytesIO()
    torch.save({"log_std": torch.zeros(3), "evil": _CreatesFile(marker)}, buf)
    _rewrite(run / "final_model.zip", {"policy.pth": buf.getvalue()})
    with pytest.raises(ArtifactError, match=r"final_model\.zip: policy\.pth: not a plain state dict of tensors"):
        load_model(run / "final_model.zip")
    with pytest.raises(ArtifactError, match="not a plain state dict"):
        load_policy(run)
    _refused(["evaluate", str(run), "--trials", "1", "--num-envs", "1", "--out", str(tmp_path / "results")])
    pytest.importorskip("onnxruntime")
    from hapticsim.il.export import export_onnx

    with pytest.raises(ArtifactError, match="not a plain state dict"):
        export_onnx(run, tmp_path / "api.onnx")
    _refused(["export", str(run), "--out", str(tmp_path / "cli.onnx")])
    assert not marker.exists()


def test_damaged_or_foreign_zips_are_refused_naming_the_file(model, tmp_path):
    run = _run(tmp_path, model)
    path = run / "final_model.zip"
    original = path.read_bytes()
    path.write_bytes(b"not a zip at all")
    with pytest.raises(ArtifactError, match=r"final_model\.zip: not a model zip"):
        load_model(path)
    path.write_bytes(original)
    _rewrite(path, {"policy.pth": b""})
    with pytest.raises(ArtifactError, match=r"final_model\.zip: policy\.pth"):
        load_model(path)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(ArtifactError, match=r"no 'policy\.pth' member"):
        load_model(path)
    path.write_bytes(original)
    with zipfile.ZipFile(path) as z:
        data = json.loads(z.read("data"))
    data["policy_kwargs"]["activation_fn"] = "<class 'os.system'>"
    _rewrite(path, {"data": json.dumps(data).encode()})
    with pytest.raises(ArtifactError, match="activation .* is not one of the supported"):
        load_model(path)


def test_the_policy_is_rebuilt_from_shapes_and_plain_json(model, tmp_path):
    """Layer sizes, activation, value heads and spaces come out as trained; the caller's RNG is untouched."""
    run = _run(tmp_path, model)
    torch.manual_seed(5)
    before = torch.get_rng_state()
    loaded = load_model(run / "final_model.zip")
    assert torch.equal(torch.get_rng_state(), before)
    assert loaded.observation_space.shape == (2,) and loaded.action_space.shape == (3,)
    np.testing.assert_array_equal(loaded.action_space.low, -1.0)
    layers = [m for m in loaded.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in layers] == [16, 16]
    assert any(isinstance(m, torch.nn.SiLU) for m in loaded.policy.mlp_extractor.policy_net)
    for key, value in model.policy.state_dict().items():
        assert torch.equal(loaded.policy.state_dict()[key], value), key
