"""Format version 2: 6-DOF demonstrations (task "6d") recorded, read, replayed; version-1 files still load;
unknown versions and tasks refused; ``hapticsim-train collect --task 6d``."""

from __future__ import annotations

import dataclasses
import json
import struct
from pathlib import Path

import numpy as np
import pytest
from demo_fixtures import record_rollout

from hapticsim.cli import main
from hapticsim.dci.collect import collect
from hapticsim.dci.operator import OperatorStyle
from hapticsim.dci.operator_6d import SimulatedOperator6D
from hapticsim.dci.record_6d import quaternion_wxyz, run_demonstration_6d
from hapticsim.demos import DemoFormatError, codec, load_pairs, read_demonstration, write_demonstration
from hapticsim.envs import EnvConfig
from hapticsim.envs.pipe_insertion_6d import PipeInsertion6DEnv, rotation_about
from hapticsim.il.env_factory_6d import Task6DConfig


@pytest.fixture(scope="module")
def demos_6d(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two 6-DOF demonstrations from the collector: condition 1 and a poor operator in condition 2."""
    out = tmp_path_factory.mktemp("demos6d")
    one = collect(out / "c1", demos=1, condition=1, seed=3, task="6d", progress=False)
    two = collect(out / "c2", demos=1, condition=2, seed=5, task="6d", poor=[1], progress=False)
    return [*one, *two]


def _header(data: bytes) -> dict:
    header_len = struct.unpack_from("<Q", data, 14)[0]
    return dict(json.loads(data[22:22 + header_len]))


def test_6d_files_are_version_2_of_task_6d(demos_6d: list[Path]) -> None:
    for path in demos_6d:
        data = path.read_bytes()
        assert struct.unpack_from("<I", data, 10)[0] == 2
        header = _header(data)
        assert header["task"] == "6d" and header["version"] == 2
        demo = read_demonstration(path)
        assert demo.task == "6d" and demo.version == 2
        n = demo.length
        a = demo.arrays
        assert set(codec.ARRAY_SCHEMA_6D) <= set(a)
        assert a["action"].shape == (n, 6) and a["orientation_wxyz"].shape == (n + 1, 4)
        assert a["tip_position_m"].shape == (n + 1, 3) and a["contact_torque_n_m"].shape == (n + 1, 3)
        q = a["orientation_wxyz"]
        assert np.allclose(np.linalg.norm(q, axis=1), 1.0) and np.all(q[:, 0] >= 0)
        start = demo.meta["start"]  # the body holds its pose as centre of mass + quaternion: equal to rounding
        assert np.allclose(np.asarray(start["T_world_inner"])[:3, 3], a["tip_position_m"][0], rtol=0, atol=1e-12)
        assert np.array_equal(start["inner_tip_position_m"], np.asarray(start["T_world_inner"])[:3, 3])
        # the recorded start is tilted (up to 3 deg) and the tilt column is the observation's
        assert 0.0 < a["tilt_rad"][0] <= np.radians(3.0) + 1e-6
        assert demo.meta["success"] == bool(a["success"][-1])
        assert demo.meta["env_config"]["max_action_torque_n_m"] == 5.0
        assert np.array_equal(a["operator_torque_n_m"], a["action"][:, 3:] * 5.0)
        assert np.isnan(demo.summary()["peak_feedback_n"])  # no haptic device in the 6-DOF task
    assert read_demonstration(demos_6d[0]).success


def test_6d_demonstrations_replay_exactly(demos_6d: list[Path]) -> None:
    """Every observation layout of a recorded 6-DOF demonstration is what the environment gives when the
    recorded actions are replayed from the recorded start (bit for bit)."""
    for path in demos_6d:
        demo = read_demonstration(path)
        for obs_mode, dim in (("force", 14), ("position", 5)):
            for distance_obs, extra in (("scalar", 0), ("lateral", 1)):
                recorded = demo.observations(obs_mode, include_final=True, distance_obs=distance_obs)
                replayed = demo.replay(obs_mode, distance_obs=distance_obs)
                assert recorded.shape == (demo.length + 1, dim + extra)
                assert np.array_equal(replayed, recorded), (path.name, obs_mode, distance_obs)
        # and a tampered action does not
        tampered = dataclasses.replace(demo, arrays={**demo.arrays, "action": demo.arrays["action"] * 0.5})
        assert not np.array_equal(tampered.replay("force"), demo.observations("force", include_final=True))


def test_6d_pose_arrays_are_the_pipe_pose() -> None:
    env = PipeInsertion6DEnv(condition=2)
    operator = SimulatedOperator6D(OperatorStyle.sample(np.random.default_rng(1)), seed=1)
    arrays, meta = run_demonstration_6d(env, operator, seed=11)
    replay = PipeInsertion6DEnv(config=env.config)
    from hapticsim.envs.pipe_insertion_6d import Start6D

    replay.reset(options={"start": Start6D(np.asarray(meta["start"]["T_world_outer"]),
                                           np.asarray(meta["start"]["T_world_inner"]))})
    for i, action in enumerate(arrays["action"][:60]):
        T = replay.T_world_inner()
        assert np.array_equal(arrays["tip_position_m"][i], T[:3, 3])
        q = arrays["orientation_wxyz"][i]
        assert np.allclose(_rotation(q), T[:3, :3], atol=1e-12)
        assert np.array_equal(arrays["lateral_offset_m"][i], replay.tip_in_outer_frame()[1:3])
        replay.step(action)


def _rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_quaternion_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        axis = rng.normal(size=3)
        R = rotation_about(axis / np.linalg.norm(axis), float(rng.uniform(0, np.pi)))
        q = quaternion_wxyz(R)
        assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
        assert np.allclose(_rotation(q), R, atol=1e-12)
    assert np.array_equal(quaternion_wxyz(np.eye(3)), [1.0, 0.0, 0.0, 0.0])
    assert np.allclose(quaternion_wxyz(np.diag([1.0, -1.0, -1.0])), [0.0, 1.0, 0.0, 0.0])


def test_same_seed_gives_byte_identical_6d_files(tmp_path: Path, demos_6d: list[Path]) -> None:
    again = collect(tmp_path, demos=1, condition=1, seed=3, task="6d", progress=False)
    assert again[0].read_bytes() == demos_6d[0].read_bytes()
    other = collect(tmp_path / "other", demos=1, condition=1, seed=4, task="6d", progress=False)
    assert other[0].read_bytes() != demos_6d[0].read_bytes()


def test_6d_pairs_and_compatibility(demos_6d: list[Path]) -> None:
    demo = read_demonstration(demos_6d[0])
    obs, actions = load_pairs(demos_6d)
    lengths = [read_demonstration(p).length for p in demos_6d]
    assert obs.shape == (sum(lengths), 14) and actions.shape == (sum(lengths), 6)
    lateral = Task6DConfig(distance_obs="lateral")
    obs, actions = load_pairs(demos_6d[0], env_config=lateral)
    assert obs.shape == (demo.length, 15)
    assert np.array_equal(obs[:, 7:9], demo.arrays["lateral_offset_m"][:-1])
    obs, _ = load_pairs(demos_6d[0], env_config=Task6DConfig(obs_mode="position"))
    assert obs.shape == (demo.length, 5)
    assert demo.check_compatible(Task6DConfig(friction_coefficient=0.5)) == ["friction_coefficient"]
    with pytest.raises(ValueError, match="recorded on the 6-DOF task, the environment is the 3-DOF task"):
        load_pairs(demos_6d, env_config=EnvConfig())
    with pytest.raises(ValueError, match="pad_depth_m = 0.5 recorded, 0.45 in the environment"):
        demo.check_compatible(Task6DConfig(pad_depth_m=0.45))
    with pytest.raises(ValueError, match="max_action_torque_n_m"):
        demo.check_compatible(Task6DConfig(max_action_torque_n_m=2.0))
    with pytest.raises(ValueError, match="6-DOF demonstration has"):
        demo.observations("camera")
    # the visual layout: the rays cast from the recorded poses are the environment's (float32) observations
    visual = demo.observations("visual", include_final=True, distance_obs="lateral")
    assert visual.shape == (demo.length + 1, 262)
    assert np.array_equal(visual[:, 256:], demo.observations("position", include_final=True, distance_obs="lateral"))
    replayed = demo.replay("visual", distance_obs="lateral")
    rays, replayed_rays = visual[:, :256].reshape(-1, 64, 4), replayed[:, :256].reshape(-1, 64, 4)
    assert np.array_equal(rays[..., :3], replayed_rays[..., :3])  # what each ray hits
    np.testing.assert_allclose(rays[..., 3], replayed_rays[..., 3], rtol=0, atol=1e-6)  # where (m)
    assert (rays[..., 0] == 1.0).any()
    assert np.array_equal(replayed[:, 256:], visual[:, 256:])
    three_d = write_demonstration(demos_6d[0].parent / "three_d", *record_rollout(condition=1, seed=0))
    with pytest.raises(ValueError, match="recorded on the 3-DOF task, the environment is the 6-DOF task"):
        load_pairs(three_d, env_config=Task6DConfig())
    with pytest.raises(ValueError, match="demo_000.hsdemo: recorded on the 6-DOF task, the environment is the 3-DOF"):
        load_pairs([three_d, demos_6d[0]])  # without an environment: against the first one


def test_version_1_files_of_todays_writer_load_like_version_2(tmp_path: Path) -> None:
    """A real 3-DOF rollout written by the version-1 writer path loads with the same arrays and meta as its
    version-2 file; the two differ only in the preamble's version and the header's task."""
    arrays, meta = record_rollout(condition=2, seed=5, noise=0.2, bias_m=0.006)
    v1 = write_demonstration(tmp_path / "v1", arrays, meta, version=1)
    v2 = write_demonstration(tmp_path / "v2", arrays, meta)
    assert struct.unpack_from("<I", v1.read_bytes(), 10)[0] == 1
    assert "task" not in _header(v1.read_bytes()) and _header(v2.read_bytes())["task"] == "3d"
    old, new = read_demonstration(v1), read_demonstration(v2)
    assert (old.version, old.task, new.version, new.task) == (1, "3d", 2, "3d")
    assert old.meta == new.meta and set(old.arrays) == set(new.arrays)
    for name in old.arrays:
        assert old.arrays[name].tobytes() == new.arrays[name].tobytes(), name
    assert np.array_equal(old.replay("force"), old.observations("force", include_final=True))
    mixed_obs, mixed_actions = load_pairs([v1, v2])
    assert mixed_obs.shape == (2 * old.length, 8) and mixed_actions.shape == (2 * old.length, 3)
    h1 = _header(v1.read_bytes())
    h2 = {k: v for k, v in _header(v2.read_bytes()).items() if k != "task"}
    assert h1 == {**h2, "version": 1}
    with pytest.raises(DemoFormatError, match="format version 1 holds only 3-DOF demonstrations"):
        codec.encode_demonstration(arrays, meta, task="6d", version=1)


@pytest.mark.parametrize("version", [0, 3, 2**31])
def test_unknown_versions_are_refused_in_one_line(tmp_path: Path, version: int) -> None:
    data = bytearray(write_demonstration(tmp_path / "demo_000", *record_rollout(condition=1, seed=1, max_steps=5))
                     .read_bytes())
    struct.pack_into("<I", data, 10, version)
    path = tmp_path / "demo_000.hsdemo"
    path.write_bytes(bytes(data))
    with pytest.raises(DemoFormatError) as err:
        read_demonstration(path)
    message = str(err.value)
    assert "\n" not in message and message.startswith(str(path))
    assert f"unsupported format version {version}" in message and "reads versions 1, 2" in message
    with pytest.raises(DemoFormatError, match="format version 3 is not one of"):
        codec.encode_demonstration(*record_rollout(condition=1, seed=1, max_steps=5), version=3)


def _forge(header: dict, data: bytes, version: int) -> bytes:
    import hashlib

    header_len = struct.unpack_from("<Q", data, 14)[0]
    end = 22 + header_len
    body = data[end + (-end) % 64:-32]
    raw = json.dumps(header, sort_keys=True, separators=(",", ":")).encode()
    head = struct.pack("<10sIQ", codec.MAGIC, version, len(raw)) + raw
    out = head + b"\0" * ((-len(head)) % 64) + body
    return out + hashlib.sha256(out).digest()


def test_headers_of_the_wrong_version_or_task_are_refused(tmp_path: Path, demos_6d: list[Path]) -> None:
    data = demos_6d[0].read_bytes()
    header = _header(data)
    cases = [
        ({**header, "task": "9d"}, 2, "header task '9d' is not one of ['3d', '6d']"),
        ({k: v for k, v in header.items() if k != "task"}, 2, "missing ['task']"),
        ({**header, "version": 1}, 1, "unknown ['task']"),
        ({**header, "task": "3d"}, 2, "array 'action' has shape ("),  # not the 3-DOF schema
        ({**header, "task": 6}, 2, "header task 6 is not one of"),
    ]
    for i, (forged, version, words) in enumerate(cases):
        path = tmp_path / f"forged_{i}.hsdemo"
        path.write_bytes(_forge(forged, data, version))
        with pytest.raises(DemoFormatError, match="malformed header") as err:
            read_demonstration(path)
        assert words in str(err.value) and "\n" not in str(err.value), (words, str(err.value))
    path = tmp_path / "same.hsdemo"
    path.write_bytes(_forge(header, data, 2))
    assert path.read_bytes() == data  # the forger reproduces a real file: the refusals above are the changes
    meta = read_demonstration(demos_6d[0]).meta
    start = {k: v for k, v in meta["start"].items() if k != "T_world_inner"}
    with pytest.raises(DemoFormatError, match="must hold a finite 4x4 T_world_inner"):
        codec.encode_demonstration(read_demonstration(demos_6d[0]).arrays, {**meta, "start": start}, task="6d")


def test_collect_6d_keeps_its_files_and_refuses_another_task(tmp_path: Path, demos_6d: list[Path]) -> None:
    out = tmp_path / "demos"
    out.mkdir()
    (out / "demo_000.hsdemo").write_bytes(demos_6d[0].read_bytes())
    kept = collect(out, demos=1, condition=1, seed=3, task="6d", progress=False)
    assert kept[0].read_bytes() == demos_6d[0].read_bytes()
    with pytest.raises(ValueError, match="holds a demonstration of task '6d' but this collection records task '3d'"):
        collect(out, demos=1, condition=1, seed=3, progress=False)
    with pytest.raises(ValueError, match="obs_mode: the 6-DOF task has force and position observations"):
        collect(out, demos=1, task="6d", obs_mode="visual", progress=False)
    with pytest.raises(ValueError, match="task: expected one of"):
        collect(out, demos=1, task="2d", progress=False)


def test_cli_collect_task_6d(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demos"
    assert main(["collect", "--task", "6d", "--demos", "2", "--condition", "2", "--seed", "7", "--out", str(out),
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "2 demonstrations in" in text and "2/2 successful" in text
    demos = [read_demonstration(out / f"demo_{i:03d}.hsdemo") for i in range(2)]
    assert [d.task for d in demos] == ["6d", "6d"] and [d.meta["seed"] for d in demos] == [7, 8]
    assert all(d.meta["condition"] == 2 for d in demos)
    assert main(["demos", "show", str(out / "demo_000.hsdemo")]) == 0
    shown = capsys.readouterr().out
    assert "format version 2, task 6d" in shown and "seed 7, condition 2" in shown


def test_minari_export_of_6d_demonstrations(tmp_path: Path, demos_6d: list[Path]) -> None:
    pytest.importorskip("minari")
    from hapticsim.demos import export_minari

    dataset = export_minari(demos_6d[:1], "hapticsim/force6d-v0", data_path=tmp_path / "minari")
    demo = read_demonstration(demos_6d[0])
    assert dataset.total_episodes == 1 and dataset.total_steps == demo.length
    episode = next(dataset.iterate_episodes())
    assert episode.actions.shape == (demo.length, 6) and episode.observations.shape == (demo.length + 1, 14)
    assert np.array_equal(episode.observations, demo.observations("force", include_final=True).astype(np.float32))
    env = dataset.recover_environment()
    assert env.action_space.shape == (6,) and env.unwrapped.config.obs_mode == "force"
    with pytest.raises(ValueError, match="the 6-DOF environment observes the scalar distance only"):
        export_minari(demos_6d[:1], "hapticsim/force6d-v1", distance_obs="lateral", data_path=tmp_path / "minari")
