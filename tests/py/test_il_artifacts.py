"""hapticsim.il.artifacts: model files are read without unpickling anything (issue 11 §1)."""

from __future__ import annotations

import base64
import io
import json
import pickle
import re
import struct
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


# ------------------------------------------------------------------------------------- normaliser files
def test_one_normaliser_schema_records_clip_and_epsilon(tmp_path):
    from stable_baselines3.common.vec_env import VecNormalize

    from hapticsim.il.artifacts import NORMALISER_FORMAT, ObsRMS, load_obs_rms, load_vec_normalize, save_vec_normalize

    rms = ObsRMS(mean=np.arange(3.0), var=np.full(3, 4.0), count=9.0, clip_obs=2.5, epsilon=1e-4)
    path = rms.save(tmp_path / "obs_rms.npz")
    with np.load(path, allow_pickle=False) as z:
        assert sorted(z.files) == ["clip_obs", "epsilon", "format", "obs_count", "obs_mean", "obs_var"]
        assert int(z["format"]) == NORMALISER_FORMAT
    back = load_obs_rms(tmp_path)
    assert (back.count, back.clip_obs, back.epsilon) == (9.0, 2.5, 1e-4)
    np.testing.assert_array_equal(back.mean, rms.mean)

    venv = VecNormalize(PipeInsertionVecEnv(2, obs_mode="position"), norm_reward=False, clip_obs=3.0, epsilon=1e-6)
    venv.obs_rms.mean = np.array([1.0, 2.0])
    venv.obs_rms.var = np.array([3.0, 4.0])
    venv.obs_rms.count = 17.0
    venv.returns = np.array([0.5, -0.5])
    saved = save_vec_normalize(venv, tmp_path / "vecnormalize.npz")
    rms2 = load_obs_rms(saved)  # the same schema: evaluation reads training's file
    assert (rms2.clip_obs, rms2.epsilon, rms2.count) == (3.0, 1e-6, 17.0)
    other = VecNormalize(PipeInsertionVecEnv(2, obs_mode="position"), norm_reward=False)
    load_vec_normalize(other, saved)
    assert (other.clip_obs, other.epsilon, other.obs_rms.count) == (3.0, 1e-6, 17.0)
    np.testing.assert_array_equal(other.returns, [0.5, -0.5])
    np.testing.assert_array_equal(other.obs_rms.var, [3.0, 4.0])
    wrong = VecNormalize(PipeInsertionVecEnv(2, obs_mode="force"), norm_reward=False)
    with pytest.raises(ArtifactError, match=r"vecnormalize\.npz: statistics of 2 observation values"):
        load_vec_normalize(wrong, saved)
    with pytest.raises(ArtifactError, match="a training normaliser file needs"):
        load_vec_normalize(other, path)


def test_normaliser_files_written_before_the_schema_still_load(tmp_path):
    from hapticsim.il.artifacts import load_obs_rms

    np.savez(tmp_path / "obs_rms.npz", mean=np.zeros(2), var=np.ones(2), count=np.float64(3))
    old = load_obs_rms(tmp_path / "obs_rms.npz")
    assert (old.count, old.clip_obs, old.epsilon) == (3.0, 5.0, 1e-8)
    np.savez(tmp_path / "vecnormalize.npz", obs_mean=np.zeros(2), obs_var=np.ones(2), obs_count=np.float64(4),
             ret_mean=np.float64(0), ret_var=np.float64(1), ret_count=np.float64(1), returns=np.zeros(2))
    old = load_obs_rms(tmp_path / "vecnormalize.npz")
    assert (old.count, old.clip_obs, old.epsilon) == (4.0, 5.0, 1e-8)


@pytest.mark.parametrize("arrays, message", [
    ({"obs_mean": np.zeros(2)}, r"lacks \['obs_var'\]"),
    ({"mean": np.zeros(2), "var": np.ones(3)}, "differ in shape"),
    ({"mean": np.zeros(2), "var": -np.ones(2)}, "variance >= 0"),
    ({"mean": np.array(["a", "b"]), "var": np.ones(2)}, "expected a 1-D array of numbers"),
    ({"mean": np.zeros(2), "var": np.ones(2), "clip_obs": np.float64(np.inf)}, "clip_obs must be finite"),
    ({"mean": np.zeros(2), "var": np.ones(2), "format": np.int64(99)}, "normaliser format 99"),
])
def test_bad_normaliser_files_are_refused_naming_the_file(tmp_path, arrays, message):
    from hapticsim.il.artifacts import load_obs_rms

    np.savez(tmp_path / "obs_rms.npz", **arrays)
    with pytest.raises(ArtifactError, match=rf"obs_rms\.npz: .*{message}"):
        load_obs_rms(tmp_path)
    (tmp_path / "obs_rms.npz").write_bytes(b"garbage")
    with pytest.raises(ArtifactError, match=r"obs_rms\.npz: not a normaliser file"):
        load_obs_rms(tmp_path)


def test_object_arrays_are_not_unpickled(tmp_path):
    from hapticsim.il.artifacts import load_obs_rms

    marker = tmp_path / "pwned"
    np.savez(tmp_path / "obs_rms.npz", mean=np.array([_CreatesFile(marker)], dtype=object), var=np.ones(1))
    with pytest.raises(ArtifactError, match="not a normaliser file"):
        load_obs_rms(tmp_path)
    assert not marker.exists()


def test_il_does_not_import_eval():
    """Artefacts sit below training, export and evaluation: importing il (all of it) loads no eval module."""
    import subprocess
    import sys

    code = ("import sys, hapticsim.il.artifacts, hapticsim.il.export, hapticsim.il.train, hapticsim.il.trainer, "
            "hapticsim.il.config; print(sorted(m for m in sys.modules if m.startswith('hapticsim.eval')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_damaged_manifest_is_an_error_naming_it(model, tmp_path):
    from hapticsim.il.artifacts import run_deterministic

    run = _run(tmp_path, model)
    ckpt = run / "checkpoints" / "step-000000064"
    ckpt.mkdir(parents=True)
    for text, message in (("", "the manifest is empty"), ("{", "the manifest is not valid JSON"),
                          ("[1, 2]", "the manifest must be a JSON object, got list"),
                          ('{"config": 5}', "config: expected the configuration's YAML text"),
                          ('{"config": "behaviors: {P: {}}", "env_config": {"obs_mode": "smell"}}',
                           "env_config: obs_mode: expected one of")):
        (ckpt / "manifest.json").write_text(text)
        pattern = rf"^{re.escape(str(ckpt / 'manifest.json'))}: {re.escape(message)}"
        if "env_config" not in text:
            with pytest.raises(ArtifactError, match=pattern):
                run_deterministic(run / "final_model.zip")
        with pytest.raises(ArtifactError, match=pattern):
            load_policy(run)


def test_device_of_a_loaded_policy_is_checked(model, tmp_path):
    from hapticsim.errors import DeviceError

    run = _run(tmp_path, model)
    with pytest.raises(DeviceError, match="device: 'bogus' is not a torch device"):
        load_policy(run, device="bogus")


def test_truncated_or_corrupted_files_give_only_the_projects_error(model, tmp_path):
    """Every prefix length and a sweep of byte flips of a model zip and a normaliser file: either it loads,
    or ArtifactError; never another exception."""
    from hapticsim.il.artifacts import ObsRMS, load_obs_rms

    run = _run(tmp_path, model)
    path = run / "final_model.zip"
    original = path.read_bytes()
    rms_path = ObsRMS(mean=np.zeros(2), var=np.ones(2)).save(tmp_path / "rms.npz")
    rms_bytes = rms_path.read_bytes()
    rng = np.random.default_rng(0)
    cases = [(path, original[:n]) for n in np.linspace(0, len(original) - 1, 40).astype(int)]
    for _ in range(40):
        flipped = bytearray(original)
        flipped[rng.integers(len(flipped))] ^= 1 << int(rng.integers(8))
        cases.append((path, bytes(flipped)))
    cases += [(rms_path, rms_bytes[:n]) for n in np.linspace(0, len(rms_bytes) - 1, 20).astype(int)]
    for target, data in cases:
        target.write_bytes(data)
        try:
            load_model(target) if target == path else load_obs_rms(target)
        except ArtifactError:
            pass


def test_corrupted_compressed_members_are_the_projects_error(model, tmp_path):
    """Deflated members with flipped bytes (zlib errors, bad CRCs): ArtifactError, never another exception."""
    from hapticsim.il.artifacts import load_obs_rms

    run = _run(tmp_path, model)
    path = run / "final_model.zip"
    with zipfile.ZipFile(path) as z:
        members = {name: z.read(name) for name in z.namelist()}
    npz = {"obs_mean.npy": bytes(range(256)) * 20, "obs_var.npy": bytes(5000)}
    rng = np.random.default_rng(1)
    refused = 0
    for target, entries in ((path, members), (tmp_path / "obs_rms.npz", npz)):
        for _ in range(10):
            with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as z:
                for name, data in entries.items():
                    z.writestr(name, data)
            raw = bytearray(target.read_bytes())
            for i in rng.integers(40, len(raw) - 200, size=8):
                raw[i] ^= 0xFF
            target.write_bytes(bytes(raw))
            try:
                load_model(target) if target == path else load_obs_rms(target)
            except ArtifactError:
                refused += 1
    assert refused >= 18


def test_a_normaliser_zip_bomb_is_refused_before_it_expands(tmp_path):
    from hapticsim.il.artifacts import load_obs_rms

    path = tmp_path / "obs_rms.npz"
    header = b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (16777216,), }"
    header += b" " * (127 - len(header)) + b"\n"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        with z.open("obs_mean.npy", "w") as fh:
            fh.write(header)
            for _ in range(128):
                fh.write(bytes(1 << 20))  # 128 MiB of zeros: about 130 kB deflated
        z.writestr("obs_var.npy", header)
    assert path.stat().st_size < 1 << 20
    with pytest.raises(ArtifactError, match=r"obs_rms\.npz: expands to \d+ bytes"):
        load_obs_rms(path)
    np.save(tmp_path / "plain.npy", np.zeros(3))
    with pytest.raises(ArtifactError, match="not an .npz archive"):
        load_obs_rms(tmp_path / "plain.npy")


def test_oversized_or_binary_manifests_are_refused(model, tmp_path):
    from hapticsim.il.artifacts import read_manifest

    path = tmp_path / "manifest.json"
    path.write_bytes(b'{"a": "' + b"x" * (17 << 20) + b'"}')
    with pytest.raises(ArtifactError, match=r"manifest\.json: larger than 16777216 bytes"):
        read_manifest(path)
    path.write_bytes(b"\xff\xfe{}")
    with pytest.raises(ArtifactError, match="not UTF-8 text"):
        read_manifest(path)
    path.write_text('{"step": ' + "9" * 5000 + "}")
    with pytest.raises(ArtifactError, match="not valid JSON"):
        read_manifest(path)
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ArtifactError, match="not valid JSON"):
        read_manifest(path)


def test_shapes_that_claim_more_than_the_file_holds_are_refused(model, tmp_path):
    """A stride-0 view saves one number but claims a 100000 x 100000 layer: refused before anything is built."""
    run = _run(tmp_path, model)
    state = {k: v.clone() for k, v in model.policy.state_dict().items()}
    state["mlp_extractor.policy_net.0.weight"] = torch.zeros(1).expand(100_000, 100_000)
    buf = io.BytesIO()
    torch.save(state, buf)
    assert len(buf.getvalue()) < 1 << 20
    _rewrite(run / "final_model.zip", {"policy.pth": buf.getvalue()})
    with pytest.raises(ArtifactError, match=r"policy\.pth: \d+ parameters, more than the 268435456"):
        load_model(run / "final_model.zip")
    with zipfile.ZipFile(run / "final_model.zip") as z:
        data = json.loads(z.read("data"))
    data["policy_kwargs"]["activation_fn"] = ["not", "hashable"]
    state["mlp_extractor.policy_net.0.weight"] = model.policy.state_dict()["mlp_extractor.policy_net.0.weight"]
    buf = io.BytesIO()
    torch.save(state, buf)
    _rewrite(run / "final_model.zip", {"data": json.dumps(data).encode(), "policy.pth": buf.getvalue()})
    with pytest.raises(ArtifactError, match="is not one of the supported"):
        load_model(run / "final_model.zip")


def test_user_errors_are_the_projects_own_types(tmp_path):
    """What a user can get wrong raises a HapticsimError (still a ValueError), so the CLI prints it as one line."""
    from hapticsim.errors import UsageError
    from hapticsim.eval import evaluate_policy
    from hapticsim.il.config import ConfigError, load_config
    from hapticsim.il.train import train_run

    config = load_config("behaviors:\n  P: {}\n")
    with pytest.raises(UsageError, match="group: expected one of"):
        train_run(config, "nope", None, seed=0, out_dir=tmp_path / "run")
    with pytest.raises(UsageError, match="trials: expected an integer >= 1"):
        evaluate_policy(lambda o: np.zeros((len(o), 3)), trials=0)
    with pytest.raises(ConfigError) as info:
        load_config("behaviors: 3\n")
    assert isinstance(info.value, HapticsimError) and isinstance(info.value, ValueError)
    assert issubclass(ArtifactError, HapticsimError) and issubclass(UsageError, ValueError)


# Inputs the run-file fuzz tests (tests/py/test_fuzz_run_files.py) found escaping as other exception types.
def _npz_bytes(**arrays: np.ndarray) -> bytearray:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return bytearray(buffer.getvalue())


def _damaged_npz(at: int, value: int) -> bytes:
    raw = _npz_bytes(mean=np.zeros(3), var=np.ones(3))
    raw[at] = value
    return bytes(raw)


@pytest.mark.parametrize("raw, message", [
    (bytes(_npz_bytes(format=np.array("x"), mean=np.zeros(3), var=np.ones(3))), "normaliser format 'x'"),
    (bytes(_npz_bytes(format=np.array(np.nan), mean=np.zeros(3), var=np.ones(3))), "normaliser format nan"),
    (bytes(_npz_bytes(format=np.array(1.0), mean=np.zeros(3), var=np.ones(3))), "normaliser format 1.0"),
    (_damaged_npz(427, 1), "not a normaliser file .*encrypted"),  # the member's flags: encrypted (RuntimeError)
    (_damaged_npz(429, 99), "not a normaliser file .*compression method"),  # NotImplementedError
    (_damaged_npz(425, 64), "not a normaliser file .*zip file version"),  # NotImplementedError
], ids=["format-text", "format-nan", "format-float", "encrypted", "compression-99", "zip-version-6.4"])
def test_damaged_normaliser_zips_are_the_projects_error(tmp_path, raw, message):
    from hapticsim.il.artifacts import load_obs_rms

    (tmp_path / "obs_rms.npz").write_bytes(raw)
    with pytest.raises(ArtifactError, match=rf"^{re.escape(str(tmp_path / 'obs_rms.npz'))}: {message}"):
        load_obs_rms(tmp_path)


@pytest.mark.parametrize("member, reason", [
    (b"junk", r"struct\.error|UnpicklingError|invalid load key"),
    (b"\x80\x02h\x00.", "KeyError"),  # a memo entry that was never stored
    (b"\x80\x02(.", "IndexError"),  # a mark with nothing on the stack
], ids=["junk", "memo-get", "mark-stop"])
def test_damaged_policy_pickles_are_the_projects_error(tmp_path, member, reason):
    path = tmp_path / "model.zip"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("policy.pth", member)
    with pytest.raises(ArtifactError, match=rf"^{re.escape(str(path))}: policy\.pth: not a plain state dict of "
                                            rf"tensors \(.*({reason})") as info:
        load_model(path)
    assert "\n" not in str(info.value)


def test_a_missing_model_zip_is_the_projects_error(tmp_path):
    with pytest.raises(ArtifactError, match=rf"^{re.escape(str(tmp_path / 'none.zip'))}: not a model zip"):
        load_model(tmp_path / "none.zip")


def _seed_manifest() -> dict:
    return json.loads((Path(__file__).resolve().parents[1] / "fuzz" / "corpus" / "manifest" / "seed_manifest.json")
                      .read_text())


@pytest.mark.parametrize("field, value, message", [
    ("behavior", [], "behavior: expected a behavior name, got []"),
    ("behavior", 1, "behavior: expected a behavior name, got 1"),
    ("behavior", True, "behavior: expected a behavior name, got True"),
    ("config", "missing.yaml", "config: the configuration must be a mapping of sections, got 'missing.yaml'"),
])
def test_ill_typed_manifest_fields_are_the_projects_error(tmp_path, field, value, message):
    from hapticsim.il.artifacts import run_deterministic

    (tmp_path / "manifest.json").write_text(json.dumps({**_seed_manifest(), field: value}))
    with pytest.raises(ArtifactError, match=rf"^{re.escape(str(tmp_path / 'manifest.json'))}: {re.escape(message)}$"):
        run_deterministic(tmp_path / "model.zip")


def test_a_manifests_config_is_never_read_as_a_file_name(tmp_path, monkeypatch):
    """A manifest's ``config`` is YAML text: one naming a file (a valid configuration, or a system file) must
    not make hapticsim open it."""
    from hapticsim.il.artifacts import run_deterministic

    config = tmp_path / "real.yaml"
    config.write_text("behaviors:\n  P:\n    network_settings: {deterministic: true}\n")
    opened = []
    real_open = open

    def spying_open(file, *args, **kwargs):
        opened.append(str(file))
        return real_open(file, *args, **kwargs)

    monkeypatch.setattr("builtins.open", spying_open)
    for name in (str(config), "/etc/hostname", "real.yaml"):
        monkeypatch.chdir(tmp_path)
        (tmp_path / "manifest.json").write_text(json.dumps({**_seed_manifest(), "config": name}))
        opened.clear()
        with pytest.raises(ArtifactError, match="config: the configuration must be a mapping of sections"):
            run_deterministic(tmp_path / "model.zip")
        assert opened == [str(tmp_path / "manifest.json")]


def _claiming_compressed_bytes(members: dict[str, bytes], claimed: int) -> bytes:
    """A stored zip whose central directory claims `claimed` compressed bytes for each member."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    raw = bytearray(buffer.getvalue())
    at = raw.find(b"PK\x01\x02")
    while at >= 0:
        struct.pack_into("<I", raw, at + 20, claimed)  # the central header's compressed size
        at = raw.find(b"PK\x01\x02", at + 4)
    return bytes(raw)


def test_a_member_claiming_more_bytes_than_the_zip_holds_is_refused_before_reading(tmp_path):
    """Found by the run-file fuzz test: zipfile reads a stored member with one read of its claimed compressed
    size, allocating that much (256 MiB here) however small the file."""
    import tracemalloc

    from hapticsim.il.artifacts import load_obs_rms

    model = tmp_path / "model.zip"
    model.write_bytes(_claiming_compressed_bytes({"data": b"[]"}, 0x10000002))
    normaliser = tmp_path / "obs_rms.npz"
    normaliser.write_bytes(_claiming_compressed_bytes({"mean.npy": b"x" * 8, "var.npy": b"x" * 8}, 0x10000002))
    tracemalloc.start()
    try:
        with pytest.raises(ArtifactError, match=rf"^{re.escape(str(model))}: member 'data' claims 268435458 "
                                                r"compressed bytes, the file has \d+ \(damaged\)$"):
            load_model(model)
        with pytest.raises(ArtifactError, match=rf"^{re.escape(str(normaliser))}: member 'mean.npy' claims"):
            load_obs_rms(normaliser)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 16 << 20
