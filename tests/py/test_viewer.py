"""The viewer without a browser: frames, sources, scene geometry, the panel, the server and the CLI wiring."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from live_fixtures import free_port

from hapticsim import _core
from hapticsim.envs import EnvConfig
from hapticsim.render import ARROW_M_PER_N, ARROW_MAX_M
from hapticsim.viewer.frames import TICK_STAT_FIELDS, field, tick_stats_dict
from hapticsim.viewer.panel import ForceTrace, status_markdown
from hapticsim.viewer.scene import arrow_vector_m, force_arrows, magnitude_colour, ray_segments, tube_mesh
from hapticsim.viewer.sources import DemoSource, scripted_source


@pytest.fixture(scope="module")
def demo_file(tmp_path_factory: pytest.TempPathFactory):
    from hapticsim.dci.collect import collect

    # seed 3: an operator that touches the rim (3 steps end in contact)
    return collect(tmp_path_factory.mktemp("demos"), demos=1, condition=1, seed=3, progress=False)[0]


def test_field_reads_dicts_and_attribute_results() -> None:
    class Result:
        success = True

    assert field({"success": True}, "success") and field(Result(), "success")
    assert field({}, "missing", 3) == 3 and field(Result(), "missing", 3) == 3
    assert tick_stats_dict({"ticks": 4, "overruns": 0, "other": 1}) == {"ticks": 4, "overruns": 0}
    # The bound TickStats: its period fields under the demonstration meta's names, every field present.
    stats = _core.HapticLoop(_core.PipeInsertionTask(_core.PipeScene())).stats
    d = tick_stats_dict(stats)
    assert set(d) == set(TICK_STAT_FIELDS)
    assert d["p99_us"] == stats.p99_period_us and d["median_us"] == stats.median_period_us


def test_tube_mesh_is_closed_and_spans_its_radii() -> None:
    v, f = tube_mesh(0.05, 0.06, -0.8, 0.0, segments=16)
    r = np.linalg.norm(v[:, 1:], axis=1)
    assert np.allclose(np.sort(np.unique(np.round(r, 6))), [0.05, 0.06])
    assert v[:, 0].min() == pytest.approx(-0.8) and v[:, 0].max() == 0.0
    assert f.shape == (16 * 8, 3) and f.max() == len(v) - 1
    edges: dict[tuple[int, int], int] = {}
    for tri in f:  # closed, consistently oriented surface: every directed edge once, its reverse once
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edges[(int(a), int(b))] = edges.get((int(a), int(b)), 0) + 1
    assert all(n == 1 for n in edges.values()) and all((b, a) in edges for a, b in edges)
    with pytest.raises(ValueError, match="tube_mesh"):
        tube_mesh(0.06, 0.05, 0.0, 1.0)


def test_arrows_scale_and_colour_by_magnitude() -> None:
    np.testing.assert_allclose(arrow_vector_m([3.0, 0.0, 4.0]), [0.6 * 5 * ARROW_M_PER_N, 0, 0.8 * 5 * ARROW_M_PER_N])
    assert np.linalg.norm(arrow_vector_m([0.0, 500.0, 0.0])) == pytest.approx(ARROW_MAX_M)
    assert np.all(arrow_vector_m(np.zeros(3)) == 0.0)
    base = (170, 0, 200)
    assert magnitude_colour(base, 50.0, 50.0) == base and magnitude_colour(base, 500.0, 50.0) == base
    pale, mid = magnitude_colour(base, 0.0, 50.0), magnitude_colour(base, 25.0, 50.0)
    assert all(p >= m >= b for p, m, b in zip(pale, mid, base, strict=True)) and pale != mid


def test_demo_source_replays_the_file_exactly_and_seeks(demo_file) -> None:
    from hapticsim.demos import read_demonstration

    demo = read_demonstration(demo_file)
    src = DemoSource(demo, with_rays=True)
    assert src.replay_max_error == 0.0 and src.length == demo.length + 1 and src.seekable
    a = demo.arrays
    last = src.seek(src.length - 1)
    np.testing.assert_array_equal(last.tip_position_m, a["handle_pose_world"][-1][:3, 3])
    assert last.success == demo.success and last.depth_m == a["depth_m"][-1]
    assert src.next() is last  # stays on the last frame
    first = src.reset()
    assert first.step == 0 and src.index == 0 and first.visual_rays is not None
    np.testing.assert_array_equal(first.visual_rays, a["visual"][0])
    contact = [f for f in src.frames if f.in_collision]
    assert contact and all(len(f.contact_points_world_m) == 1 for f in contact)
    assert any(np.linalg.norm(f.feedback_force_n) > 0 for f in contact)
    with pytest.raises(ValueError, match="index"):
        src.seek(src.length)


def test_scripted_source_inserts_and_starts_the_next_episode() -> None:
    src = scripted_source(EnvConfig(condition=1), seed=2)
    src.hold_steps = 3
    frames = [src.reset()]
    while not frames[-1].done:
        frames.append(src.next())
    assert frames[-1].success and len(frames) < 400
    held = [src.next() for _ in range(3)]
    assert all(f is frames[-1] for f in held)  # the last frame stays a moment, then the next episode
    nxt = src.next()
    assert nxt.step == 0 and src.episode == 1 and not np.array_equal(nxt.tip_position_m, frames[0].tip_position_m)


def test_policy_source_feeds_the_policy_its_observations_and_noise_when_sampling() -> None:
    from hapticsim.viewer.sources import PolicySource

    seen: list[tuple[int, ...]] = []

    def mean_policy(obs: np.ndarray) -> np.ndarray:
        seen.append(obs.shape)
        return np.array([[1.0, 0.0, 0.0]])

    src = PolicySource(mean_policy, EnvConfig(condition="fixed"), seed=0)
    first = src.reset()
    frames = [src.next() for _ in range(5)]
    assert seen == [(1, 8)] * 5 and frames[-1].tip_position_m[0] > first.tip_position_m[0]
    noises: list[np.ndarray] = []

    def sampling_policy(obs: np.ndarray, noise: np.ndarray) -> np.ndarray:
        noises.append(noise)
        return np.zeros((1, 3))

    sampling_policy.deterministic = False  # type: ignore[attr-defined]
    src = PolicySource(sampling_policy, EnvConfig(condition=1, obs_mode="visual"), seed=5)
    src.reset()
    src.next()
    src.next()
    assert len(noises) == 2 and noises[0].shape == (1, 3) and not np.array_equal(noises[0], noises[1])
    again = PolicySource(sampling_policy, EnvConfig(condition=1, obs_mode="visual"), seed=5)
    again.reset()
    again.next()
    np.testing.assert_array_equal(noises[2], noises[0])  # seeded per episode


def test_rays_reach_their_hits(demo_file) -> None:
    import hapticsim._core as core
    from hapticsim.demos import read_demonstration

    frame = DemoSource(read_demonstration(demo_file), with_rays=True).frames[0]
    dirs = np.asarray(core.RayCaster.visual_ray_directions(core.VisualSensorParams()))
    segs, colours = ray_segments(frame, dirs, 1.5)
    assert segs.shape == (64, 2, 3) and colours.shape == (64, 2, 3)
    hit = frame.visual_rays[:, 0] > 0.5
    np.testing.assert_allclose(np.linalg.norm(segs[hit, 1] - segs[hit, 0], axis=1), frame.visual_rays[hit, 3])


def test_panel_text_and_force_trace(demo_file) -> None:
    from hapticsim.demos import read_demonstration

    src = DemoSource(read_demonstration(demo_file))
    frame = next(f for f in src.frames if f.in_collision)
    text = status_markdown(frame, {"speed": "2x"})
    for needle in ("depth", "distance", "**in contact**", "δ_coll / δ_mov", "‖F_normal‖", "overruns", "2x"):
        assert needle in text
    # A real-time loop's statistics also say how its thread was scheduled.
    stats = {"ticks": 40, "periods": 39, "median_us": 1000.0, "p99_us": 1100.0, "realtime_priority_applied": True}
    assert "| loop scheduling | SCHED_FIFO |" in status_markdown(dataclasses.replace(frame, tick_stats=stats))
    stats["realtime_priority_applied"] = False
    assert "| loop scheduling | normal |" in status_markdown(dataclasses.replace(frame, tick_stats=stats))
    trace = ForceTrace(window_s=1.0)
    for f in src.frames:
        trace.add(f)
    t, n, fr = trace.arrays()
    assert t[-1] - t[0] <= 1.0 + 1e-9 and len(t) == len(n) == len(fr) > 10
    assert n[-1] == pytest.approx(src.frames[-1].normal_force_magnitude_n)
    trace.add(src.frames[0])  # back in time: a new trace
    assert len(trace.arrays()[0]) == 2


def test_scene_drawer_and_playback_on_a_real_server(demo_file) -> None:
    from hapticsim.demos import read_demonstration
    from hapticsim.viewer.app import PlaybackApp, start_server

    logs: list[str] = []
    server, url = start_server("127.0.0.1", free_port(), log=logs.append)
    try:
        assert url.startswith("http://127.0.0.1:") and not logs
        src = DemoSource(read_demonstration(demo_file))
        app = PlaybackApp(server, src, playing=False)
        assert app.slider is not None and app.slider.max == src.length - 1
        app.request_step()
        frame = app.advance(3)
        assert frame is src.frames[3] and app.slider.value == 3
        contact = next(i for i, f in enumerate(src.frames) if f.in_collision)
        app.slider.value = contact  # as the page's slider does
        app._on_slider(None)
        assert app.frame is src.frames[contact] and app.drawer.contacts[0].visible
        assert {k for k, h in app.drawer.arrows.items() if h.visible} >= {"normal", "feedback"}
        np.testing.assert_allclose(app.drawer.inner.position, src.frames[contact].tip_position_m, atol=1e-6)
        assert [a.kind for a in force_arrows(src.frames[0])] == []
    finally:
        server.stop()
    logs.clear()
    server, url = start_server("0.0.0.0", free_port(), log=logs.append)
    server.stop()
    assert logs and "anyone who can reach port" in logs[0] and url.startswith("http://127.0.0.1:")


def test_cli_registers_view_and_teleop(tmp_path) -> None:
    from hapticsim.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["view", "--demo", "x.hsdemo"])
    assert args.host == "127.0.0.1" and args.port == 8080 and args.func.__name__ == "run_view"
    args = parser.parse_args(["teleop", "--condition", "2", "--out", str(tmp_path), "--port", "9000"])
    assert args.func.__name__ == "run_teleop" and args.condition == "2" and args.port == 9000
    with pytest.raises(SystemExit):
        parser.parse_args(["view"])  # one of --demo, --run, --scripted
    with pytest.raises(SystemExit):
        parser.parse_args(["view", "--demo", "a", "--scripted"])


def test_cli_view_serves_a_demo_for_a_while(demo_file, capsys) -> None:
    from hapticsim.cli import main

    port = free_port()
    assert main(["view", "--demo", str(demo_file), "--port", str(port), "--duration", "0.5", "--speed", "8"]) == 0
    assert f"http://127.0.0.1:{port}" in capsys.readouterr().out
    assert main(["view", "--scripted", "--speed", "9"]) == 2


def test_cli_teleop_serves_with_a_device_bridge(tmp_path, capsys) -> None:
    from hapticsim.cli import main

    port, device_port = free_port(), free_port()
    assert main(["teleop", "--out", str(tmp_path), "--port", str(port), "--device-port", str(device_port),
                 "--duration", "0.5"]) == 0
    out = capsys.readouterr().out
    assert f"http://127.0.0.1:{port}" in out and f"udp://127.0.0.1:{device_port}" in out


def test_cli_view_plays_a_saved_policy(tmp_path, capsys) -> None:
    from stable_baselines3 import PPO

    from hapticsim.cli import main
    from hapticsim.envs import PipeInsertionEnv

    PPO("MlpPolicy", PipeInsertionEnv(obs_mode="force"), n_steps=64, batch_size=64, seed=0).save(tmp_path / "model")
    port = free_port()
    assert main(["view", "--run", str(tmp_path / "model.zip"), "--port", str(port), "--duration", "0.5",
                 "--deterministic", "--condition", "2"]) == 0
    assert f"http://127.0.0.1:{port}" in capsys.readouterr().out


@pytest.fixture(scope="module")
def demo_file_6d(tmp_path_factory: pytest.TempPathFactory):
    from hapticsim.dci.collect import collect

    return collect(tmp_path_factory.mktemp("demos6d"), demos=1, condition=1, seed=0, progress=False, task="6d")[0]


def test_a_6dof_demonstration_replays_exactly_with_the_pipe_tilted(demo_file_6d) -> None:
    from hapticsim.demos import read_demonstration

    demo = read_demonstration(demo_file_6d)
    assert demo.task == "6d"
    src = DemoSource(demo)
    assert src.replay_max_error == 0.0 and src.length == demo.length + 1
    start = demo.start_state()
    first = src.seek(0)
    # The drawn pipe is the recorded start pose: tip and rotation of T_world_inner, tilted off the world axes.
    np.testing.assert_array_equal(first.tip_position_m, start.T_world_inner[:3, 3])
    np.testing.assert_allclose(first.R_world_inner, start.T_world_inner[:3, :3], atol=1e-12)
    assert first.tilt_rad is not None and 0.0 < first.tilt_rad <= np.radians(3.0) + 1e-9
    for f in src.frames:
        assert f.R_world_inner is not None and f.contact_torque_n_m is not None
        np.testing.assert_allclose(f.R_world_inner.T @ f.R_world_inner, np.eye(3), atol=1e-9)
    last = src.seek(src.length - 1)
    assert last.done and last.success == demo.success
    text = status_markdown(last)
    assert "tilt from the bore axis" in text and "contact torque" in text
    with pytest.raises(ValueError, match="--rays: the 6-DOF task has no visual sensor"):
        DemoSource(demo, with_rays=True)


def test_the_6dof_scripted_source_inserts_and_resets_its_controller() -> None:
    from hapticsim.envs.pipe_insertion_6d import Env6DConfig

    src = scripted_source(Env6DConfig(condition=1), seed=0)
    frame = src.reset()
    assert frame.R_world_inner is not None
    for _ in range(2000):
        frame = src.next()
        if frame.done:
            break
    assert frame.done and frame.success, "the 6-DOF scripted controller inserts from seed 0"


def test_a_6dof_frame_draws_the_tilt_and_every_contact_point(demo_file_6d) -> None:
    from hapticsim.demos import read_demonstration
    from hapticsim.viewer.app import PlaybackApp, start_server

    server, _ = start_server("127.0.0.1", free_port(), log=lambda _: None)
    try:
        src = DemoSource(read_demonstration(demo_file_6d))
        app = PlaybackApp(server, src, playing=False)
        frame = app.advance(0)
        expected = np.asarray(viser_wxyz(frame.R_world_inner))
        assert np.allclose(app.drawer.inner.wxyz, expected, atol=1e-9) or np.allclose(app.drawer.inner.wxyz,
                                                                                       -expected, atol=1e-9)
        two = dataclasses.replace(frame, contact_points_world_m=np.array([[0.0, 0.06, 0.0], [0.1, -0.06, 0.0]]))
        app.drawer.draw(two)
        assert [c.visible for c in app.drawer.contacts] == [True, True, False, False]
        np.testing.assert_allclose(app.drawer.contacts[1].position, [0.1, -0.06, 0.0])
    finally:
        server.stop()


def viser_wxyz(R: np.ndarray) -> tuple[float, ...]:
    import viser.transforms as vtf

    return tuple(float(v) for v in vtf.SO3.from_matrix(R).wxyz)


def test_cli_view_serves_a_6dof_demo_and_the_6dof_scripted_controller(demo_file_6d, capsys) -> None:
    from hapticsim.cli import main

    assert main(["view", "--demo", str(demo_file_6d), "--port", str(free_port()), "--duration", "0.3"]) == 0
    assert main(["view", "--scripted", "--task", "6d", "--port", str(free_port()), "--duration", "0.3"]) == 0
    out = capsys.readouterr()
    assert out.out.count("open http://127.0.0.1:") == 2 and "note:" not in out.err  # replayed exactly
    assert main(["view", "--scripted", "--task", "6d", "--rays", "--port", str(free_port())]) == 2
    assert "--rays: the 6-DOF task has no visual sensor" in capsys.readouterr().err
