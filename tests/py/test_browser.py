"""The viewer and the teleoperation page in a real browser: Debian's headless Chromium driven by selenium.

One Chromium (SwiftShader WebGL) serves every test of the module. Each test serves a page from this
process (viser on 127.0.0.1, a free port), loads it and checks on the server what the page did. Projections
use the camera the page itself reports (viser's per-client camera: pose, vertical fov, canvas size), so a
pixel check tests that the scene was drawn where that camera puts it. With ``HAPTICSIM_SCREENSHOT_DIR`` set,
the first test also saves its screenshot there as ``teleop.png`` (README's docs/teleop.png, quantised to 64
colours).

What cannot be automated headless, and is not: none of the checks needs a person, but the "scripted hand"
of the full insertion moves the gizmo by mouse drags along its axis arrows (as a person would), a few
drags per phase, not the continuous motion of a hand.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar

import numpy as np
import pytest
from live_fixtures import free_port
from live_fixtures import wait_for as live_wait_for

CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")


def _require_browser() -> None:
    missing = [name for name, path in (("chromium", CHROMIUM), ("chromedriver", CHROMEDRIVER)) if path is None]
    try:
        import selenium  # noqa: F401
        import viser  # noqa: F401
    except ImportError as err:
        missing.append(str(err))
    if missing:
        message = f"browser tests need {missing} (bash scripts/setup.sh installs them)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)


T = TypeVar("T")


def wait_for(predicate: Callable[[], T], timeout_s: float = 20.0, what: str = "condition") -> T:
    """live_fixtures.wait_for with the page's longer timeout and a 50 ms poll (each poll asks the browser)."""
    return live_wait_for(predicate, timeout_s=timeout_s, what=what, poll_s=0.05)


@pytest.fixture(scope="module")
def driver() -> Iterator[object]:
    _require_browser()
    from selenium import webdriver

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--window-size=900,640", "--force-device-scale-factor=1"):
        options.add_argument(arg)
    d = webdriver.Chrome(options=options, service=webdriver.ChromeService(executable_path=CHROMEDRIVER))
    d.set_page_load_timeout(180)  # a loaded CI machine renders SwiftShader slowly
    yield d
    d.quit()


class Page:
    """A served page loaded in the browser, with the client's camera for projections."""

    def __init__(self, driver: object, server: object, url: str) -> None:
        self.driver = driver
        self.server = server
        driver.get(url)  # type: ignore[attr-defined]
        self.client = wait_for(lambda: next(iter(server.get_clients().values()), None), what="a client")  # type: ignore[attr-defined]
        wait_for(lambda: self._camera_ready(), what="the client's camera")
        wait_for(lambda: self.canvas_rect()["width"] > 100, what="the canvas")

    def _camera_ready(self) -> bool:
        try:
            return self.client.camera.image_height > 0  # type: ignore[attr-defined]
        except AssertionError:
            return False

    def canvas_rect(self) -> dict:
        return self.driver.execute_script(  # type: ignore[attr-defined]
            "const c = document.querySelector('canvas'); if (!c) return {width: 0};"
            "const r = c.getBoundingClientRect(); return {x: r.x, y: r.y, width: r.width, height: r.height};")

    def project(self, point_world: np.ndarray) -> tuple[float, float]:
        """Page pixel (x, y) of a world point through the client's camera (OpenCV convention)."""
        import viser.transforms as vtf

        cam = self.client.camera  # type: ignore[attr-defined]
        R = vtf.SO3(np.asarray(cam.wxyz)).as_matrix()
        p = R.T @ (np.asarray(point_world, dtype=np.float64) - np.asarray(cam.position))
        assert p[2] > 0, "point behind the camera"
        rect = self.canvas_rect()
        f = 0.5 * rect["height"] / np.tan(0.5 * cam.fov)
        return rect["x"] + rect["width"] / 2 + f * p[0] / p[2], rect["y"] + rect["height"] / 2 + f * p[1] / p[2]

    def screenshot(self) -> np.ndarray:
        from io import BytesIO

        from PIL import Image

        png = self.driver.get_screenshot_as_png()  # type: ignore[attr-defined]
        return np.asarray(Image.open(BytesIO(png)).convert("RGB")).astype(int)

    def click_button(self, label: str) -> None:
        from selenium.webdriver.common.by import By

        button = self.driver.find_element(By.XPATH, f"//button[normalize-space()='{label}']")  # type: ignore[attr-defined]
        button.click()

    def drag(self, start_xy: tuple[float, float], delta_xy: tuple[float, float], steps: int = 4) -> None:
        from selenium.webdriver.common.action_chains import ActionChains
        from selenium.webdriver.common.actions.action_builder import ActionBuilder
        from selenium.webdriver.common.actions.pointer_input import PointerInput

        # A drag whose end would leave the viewport is shortened along its own direction (WebDriver refuses
        # moves outside it); the callers correct what remains in their next drag.
        width, height = self.driver.execute_script("return [window.innerWidth, window.innerHeight]")
        scale = 1.0
        for start, delta, size in ((start_xy[0], delta_xy[0], width), (start_xy[1], delta_xy[1], height)):
            end = start + delta
            if delta != 0.0 and (end < 2.0 or end > size - 3.0):
                limit = 2.0 if end < 2.0 else size - 3.0
                scale = min(scale, max(0.0, (limit - start) / delta))
        delta_xy = (delta_xy[0] * scale, delta_xy[1] * scale)
        mouse = PointerInput("mouse", "mouse")
        builder = ActionBuilder(self.driver, mouse=mouse, duration=30)
        builder.pointer_action.move_to_location(int(round(start_xy[0])), int(round(start_xy[1])))
        builder.pointer_action.pointer_down()
        for k in range(1, steps + 1):
            builder.pointer_action.move_to_location(int(round(start_xy[0] + delta_xy[0] * k / steps)),
                                                    int(round(start_xy[1] + delta_xy[1] * k / steps)))
        builder.pointer_action.pointer_up()
        builder.perform()
        ActionChains(self.driver).reset_actions()  # type: ignore[arg-type]


def _pixel(img: np.ndarray, xy: tuple[float, float], r: int = 2) -> np.ndarray:
    x, y = int(round(xy[0])), int(round(xy[1]))
    return img[y - r:y + r + 1, x - r:x + r + 1].reshape(-1, 3).mean(axis=0)


@pytest.fixture(scope="module")
def teleop(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[object, object, object]]:
    """One teleoperation page (condition 1, real time) for the module's tests, which run in order."""
    _require_browser()
    from hapticsim.dci.teleop import TeleopSession
    from hapticsim.envs import EnvConfig
    from hapticsim.viewer.app import start_server
    from hapticsim.viewer.teleop_app import TeleopApp

    # 2 minutes per episode (the default 20 s is a person's; this hand is slow selenium on a loaded machine)
    session = TeleopSession(EnvConfig(max_episode_steps=6000), condition=1,
                            out_dir=tmp_path_factory.mktemp("teleop") / "demos", seed=0, realtime=True)
    server, url = start_server("127.0.0.1", free_port(), log=lambda _: None)
    app = TeleopApp(server, session, draw_hz=25.0)  # fewer redraws: SwiftShader renders on the CPU
    session.start()
    app.start()
    try:
        yield session, app, (server, url)
    finally:
        app.close()
        session.close()
        server.stop()


@pytest.fixture(scope="module")
def page(driver, teleop) -> Page:
    session, app, (server, url) = teleop
    p = Page(driver, server, url)
    wait_for(lambda: app.draws > 5 and app.heartbeats > 5, what="drawing and heartbeats")
    return p


def test_page_loads_and_the_scene_renders_where_the_camera_puts_it(driver, teleop, page) -> None:
    session, app, _ = teleop
    time.sleep(1.5)  # let the client render the scene it received
    img = page.screenshot()
    frame = session.frame()
    g = app.drawer.geometry
    T = frame.T_world_outer
    cam = np.asarray(page.client.camera.position)
    # a point on each pipe's surface facing the camera, half-way along the part in view
    def surface(axis_point: np.ndarray, radius: float) -> np.ndarray:
        towards = cam - axis_point
        towards[0] = 0.0
        return axis_point + radius * towards / np.linalg.norm(towards)

    outer_xy = page.project(surface(T[:3, :3] @ np.array([0.35 * g.outer_length_m, 0, 0]) + T[:3, 3],
                                    g.outer_surface_radius_m))
    inner_axis = frame.tip_position_m + np.array([-0.15, 0.0, 0.0])
    inner_xy = page.project(surface(inner_axis, g.inner_outer_radius_m))
    outer_rgb, inner_rgb = _pixel(img, outer_xy), _pixel(img, inner_xy)
    rect = page.canvas_rect()
    empty_xy = (rect["x"] + 30, rect["y"] + rect["height"] - 120)  # lower left: nothing drawn there
    empty_rgb = _pixel(img, empty_xy)
    assert np.all(empty_rgb > 235), f"background at {empty_xy}: {empty_rgb}"
    assert outer_rgb.max() < 235 and np.ptp(outer_rgb) < 40, f"outer pipe (grey) at {outer_xy}: {outer_rgb}"
    assert inner_rgb[2] > inner_rgb[0] + 60 and inner_rgb[2] > inner_rgb[1] + 30, \
        f"inner pipe (blue) at {inner_xy}: {inner_rgb}"
    shot_dir = os.environ.get("HAPTICSIM_SCREENSHOT_DIR")
    if shot_dir:
        Path(shot_dir).mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(Path(shot_dir) / "teleop.png"))


def test_new_episode_changes_the_start_and_record_save_writes_a_demo(driver, teleop, page) -> None:
    from hapticsim.demos import read_demonstration

    session, app, _ = teleop
    seed0, tip0 = session.status().episode_seed, session.frame().tip_position_m.copy()
    page.click_button("New episode")
    wait_for(lambda: session.status().episode_seed != seed0, what="a new episode")
    assert not np.array_equal(session.frame().tip_position_m, tip0)  # condition 1: another start
    page.click_button("Record")
    wait_for(lambda: session.status().recording, what="recording")
    time.sleep(0.5)
    assert session.waiting_for_input  # the episode starts with the operator's first move
    drag_gizmo_axis(page, app, axis=2, distance_m=0.03)
    wait_for(lambda: session.frame().step >= 5, what="five steps")
    saved = session.status().saved
    page.click_button("Save")
    wait_for(lambda: session.status().saved == saved + 1, what="a saved demonstration")
    demo = read_demonstration(session.saved[-1])
    assert demo.length >= 5 and demo.meta["operator_style"] == "human"
    np.testing.assert_array_equal(demo.replay("force"), demo.observations("force", include_final=True))
    wait_for(lambda: f"saved: {saved + 1}" in driver.page_source, what="the saved count in the page")


def _gizmo_arrow(page: Page, app: object, axis: int, along: float = 0.75) -> tuple[float, float]:
    """Page pixel of a point on the gizmo's `axis` arrow (`along` of its length from the centre)."""
    p = np.asarray(app.gizmo.position, dtype=np.float64)  # type: ignore[attr-defined]
    e = np.zeros(3)
    e[axis] = app.gizmo.scale * along  # type: ignore[attr-defined]
    return page.project(p + e)


def drag_gizmo_axis(page: Page, app: object, axis: int, distance_m: float) -> None:
    """Drag the gizmo's `axis` arrow by `distance_m` (world), as a person would with the mouse."""
    start = _gizmo_arrow(page, app, axis)
    p = np.asarray(app.gizmo.position, dtype=np.float64)  # type: ignore[attr-defined]
    e = np.zeros(3)
    e[axis] = app.gizmo.scale * 0.75 + distance_m  # type: ignore[attr-defined]
    end = page.project(p + e)
    page.drag(start, (end[0] - start[0], end[1] - start[1]))


def test_mouse_drag_of_the_gizmo_moves_the_handle_that_way(driver, teleop, page) -> None:
    session, app, _ = teleop
    page.click_button("New episode")
    time.sleep(1.0)
    tip0 = session.frame().tip_position_m.copy()
    updates0 = app.gizmo_updates
    drag_gizmo_axis(page, app, axis=2, distance_m=0.05)  # up
    wait_for(lambda: app.gizmo_updates > updates0, what="gizmo updates from the page")
    target = session.target_m
    assert target[2] - tip0[2] > 0.02 and abs(target[0] - tip0[0]) < 0.01 and abs(target[1] - tip0[1]) < 0.01
    wait_for(lambda: session.frame().tip_position_m[2] - tip0[2] > 0.5 * (target[2] - tip0[2]),
             timeout_s=5.0, what="the handle following the drag upwards")
    moved = session.frame().tip_position_m - tip0
    assert moved[2] > 0.01 and abs(moved[0]) < 0.005 and abs(moved[1]) < 0.005


def look_from(page: Page, position: np.ndarray, look_at: np.ndarray) -> None:
    """Move the page's camera (as a person orbits the view) and wait until the page reports it."""
    cam = page.client.camera  # type: ignore[attr-defined]
    cam.up_direction = (0.0, 0.0, 1.0)
    cam.position = tuple(float(x) for x in position)
    cam.look_at = tuple(float(x) for x in look_at)
    wait_for(lambda: np.allclose(cam.position, position, atol=1e-4), what="the page's camera")
    time.sleep(0.5)


def test_insertion_driven_through_the_page_succeeds_saves_and_replays(driver, teleop, page) -> None:
    from hapticsim.demos import read_demonstration

    session, app, _ = teleop
    saved = session.status().saved
    page.click_button("Record")
    wait_for(lambda: session.status().recording, what="recording")
    T = session.frame().T_world_outer
    mouth = T[:3, 3]
    pad = session.env.config.pad_depth_m
    # The scripted hand aligns the target with the bore axis 3 cm in front of the mouth, looking down the
    # axis from behind the gizmo (y and z are then the screen's axes; drags corrected until within 1 mm),
    # then looks from the side and pushes the target past the pad along x.
    standoff = mouth + np.array([-0.03, 0.0, 0.0])
    for _ in range(8):  # drags cut short at the viewport's edge need more rounds
        gizmo = np.asarray(app.gizmo.position, dtype=np.float64)
        look_from(page, gizmo + np.array([-0.3, 0.0, 0.01]), gizmo + np.array([0.3, 0.0, 0.0]))
        error = standoff - gizmo
        if np.max(np.abs(error[1:])) < 1e-3:
            break
        for ax in (1, 2):
            if abs(error[ax]) >= 7e-4:  # about a pixel at this distance
                drag_gizmo_axis(page, app, ax, float(error[ax]))
                time.sleep(0.2)
    error = standoff - np.asarray(app.gizmo.position)
    assert np.max(np.abs(error[1:])) < 2e-3, f"gizmo not aligned with the bore: {error}"
    wait_for(lambda: np.max(np.abs(session.frame().tip_position_m[1:] - np.asarray(app.gizmo.position)[1:])) < 1e-3,
             timeout_s=10.0, what="the handle aligned with the target")
    look_from(page, mouth + np.array([0.1, -0.9, 0.3]), mouth + np.array([0.1, 0.0, 0.0]))
    drag_gizmo_axis(page, app, 0, float(pad + 0.05 - (np.asarray(app.gizmo.position) - mouth)[0]))
    try:
        wait_for(lambda: session.frame().success, timeout_s=15.0, what="success")
    except AssertionError:
        f = session.frame()
        raise AssertionError(f"no success: gizmo {np.asarray(app.gizmo.position)}, tip {f.tip_position_m}, "
                             f"contact {f.in_collision}, done {f.done}, step {f.step}") from None
    wait_for(lambda: "SUCCESS" in driver.page_source, what="the success banner")
    page.click_button("Save")
    wait_for(lambda: session.status().saved == saved + 1, what="the saved demonstration")
    demo = read_demonstration(session.saved[-1])
    assert demo.success and demo.meta["input"] == "browser-gizmo"
    np.testing.assert_array_equal(demo.replay("force"), demo.observations("force", include_final=True))


def test_closing_the_page_drops_the_coupling_force_to_zero_within_100_ms(driver, teleop, page) -> None:
    """Last in the module: it closes the page. Checked on the session's log of every step's lease gain:
    no step that starts more than hold + fade (75 ms) after the page's last answered ping pushes, so the
    coupling force is zero from at most one 20 ms step later (95 ms)."""
    session, app, _ = teleop
    page.click_button("New episode")
    time.sleep(0.5)
    tip = np.asarray(session.frame().tip_position_m)
    look_from(page, tip + np.array([0.1, -0.9, 0.3]), tip)
    drag_gizmo_axis(page, app, axis=2, distance_m=0.25)  # far up: the handle needs a second to get there
    wait_for(lambda: np.linalg.norm(session.status().coupling_force_n) > 10.0, what="a pulling coupling")
    driver.get("about:blank")  # the tab goes away; the browser stops answering the pings soon after
    wait_for(lambda: time.monotonic() - app.last_heartbeat_at > 0.5, timeout_s=10.0, what="the page to go")
    last = app.last_heartbeat_at
    hold = session.coupling.hold_s + session.coupling.fade_s
    after = [(t - last, g) for t, g in list(session.lease_log) if t > last]
    assert after and all(g == 0.0 for dt, g in after if dt >= hold), after[:10]
    first_zero = next(dt for dt, g in after if g == 0.0)
    assert first_zero <= hold + session.step_period_s + 0.05, first_zero  # + a loaded machine's scheduling
    assert np.linalg.norm(session.status().coupling_force_n) == 0.0
    tip = session.frame().tip_position_m.copy()
    time.sleep(0.3)
    assert np.linalg.norm(session.frame().tip_position_m - tip) < 0.02  # nothing pulls it any more
