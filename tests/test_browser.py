"""The report and the viewer in a real browser: headless Chromium (Debian's package) with WebGL on
SwiftShader, the network cut to 127.0.0.1 (tests/browser.py). Skipped, with the reason, when
there is no chromium; `make test` installs it first when run as root."""

from __future__ import annotations

import contextlib
import time

import numpy as np
import pytest

from browser import Browser, pixel_spread, skip_reason
from viewing_run import HOSTILE, NAME, short_run, talos_run

pytestmark = pytest.mark.skipif(skip_reason() is not None, reason=skip_reason() or "")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return short_run(tmp_path_factory)


@pytest.fixture(scope="module")
def browser():
    b = Browser(800, 600)
    yield b
    b.close()


def _only_local(urls: list[str], allowed: tuple[str, ...]) -> list[str]:
    return [u[:120] for u in urls if not u.startswith(allowed)]


def test_report_in_the_browser(run_dir, browser, tmp_path):
    from vhwalkgen.viz.report import write_report

    path = write_report(run_dir, tmp_path / "report.html")
    page = browser.new_page()
    try:
        page.navigate(path.as_uri(), timeout=60)
        page.wait_for("document.querySelectorAll('.js-plotly-plot .main-svg').length >= 6", 60)
        titles = page.evaluate("Array.from(document.querySelectorAll('.gtitle')).map(e => e.textContent)")
        assert len(titles) == 6
        for expected in (
            "COM in 3D",
            "COM per axis",
            "ZMP vs the support region",
            "footholds planned",
            "COM height",
            "tick time",
        ):
            assert sum(expected in t for t in titles) == 1, (expected, titles)
        assert all(t.startswith(NAME) for t in titles)  # the markup in the name shows as text
        # The scenario's markup is text on the page, and none of it ran.
        assert page.evaluate("String(window.__pwned)") == "undefined"
        assert HOSTILE in page.evaluate("document.body.innerText")
        assert page.evaluate("document.querySelectorAll('img, b, i').length") == 0
        # Each trace is drawn (the COM's line has points; the push is marked).
        assert page.evaluate("document.getElementById('fig-com-0').data.length") >= 6
        assert "push 0.15 m/s at 1.5 s" in page.evaluate("document.getElementById('fig-zmp-0').innerText")
        pixels = page.screenshot()
        (tmp_path / "report.png").write_bytes(page.last_png)
        assert pixel_spread(pixels) > 10, "blank screenshot"
        page.pump(0.5)
        assert page.console_errors() == []
        assert _only_local(page.requested_urls(), ("file://", "data:")) == []
    finally:
        page.close()


@contextlib.contextmanager
def _viewer_page(browser, folder):
    """A RunViewer of ``folder`` on a free port and a page that has loaded it: ``(viewer, page, url)``."""
    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.viewer import RunViewer, open_server, stop_server, url_of

    server = open_server("127.0.0.1", 0)
    viewer = RunViewer(load_run_data(folder), server)
    page = browser.new_page()
    try:
        url = url_of(server)
        page.navigate(url, timeout=60)
        page.wait_for(
            "document.querySelector('canvas') !== null && document.querySelector('[role=slider]') !== null",
            60,
        )
        yield viewer, page, url
        page.pump(0.5)
        assert page.console_errors() == []
        assert _only_local(page.requested_urls(), (url, "data:", f"blob:{url}")) == []
    finally:
        page.close()
        viewer.close()
        stop_server(server)


def _readout_shows(page, text: str, timeout: float) -> None:
    page.wait_for(
        f"Array.from(document.querySelectorAll('textarea')).some(e => e.value.includes('{text}'))", timeout
    )


def _slide_to_the_end(page, viewer, tmp_path, name: str, settle: float):
    """Press End on the focused slider, as a person would; the screenshots before and after."""
    before = page.screenshot()
    (tmp_path / f"{name}_start.png").write_bytes(page.last_png)
    assert pixel_spread(before) > 10, "blank screenshot"
    page.evaluate("document.querySelector('[role=slider]').focus()")
    for kind in ("keyDown", "keyUp"):
        page.send(
            "Input.dispatchKeyEvent", {"type": kind, "key": "End", "code": "End", "windowsVirtualKeyCode": 35}
        )
    deadline = time.monotonic() + 20
    while viewer.current == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert viewer.current == viewer.data.log.size - 1
    _readout_shows(page, "tick 399/399", 20)
    time.sleep(settle)
    after = page.screenshot()
    (tmp_path / f"{name}_end.png").write_bytes(page.last_png)
    assert np.abs(after.astype(float) - before.astype(float)).mean() > 0.05, "the scene did not change"


def test_viewer_in_the_browser(run_dir, browser, tmp_path):
    with _viewer_page(browser, run_dir) as (viewer, page, url):
        deadline = time.monotonic() + 30
        while not viewer.server.get_clients() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert viewer.server.get_clients(), "the page never connected"
        # The scenario's text is shown as text (in read-only fields), and none of it ran.
        fields = page.evaluate("Array.from(document.querySelectorAll('textarea, input')).map(e => e.value)")
        assert HOSTILE in fields and NAME in fields and "completed" in fields  # the verdict too
        assert page.evaluate("String(window.__pwned)") == "undefined"
        time.sleep(1.0)
        com_before = np.array(viewer.com_at(viewer.current))
        ball_before = np.array(viewer._scene.dynamic["com"].position)
        _slide_to_the_end(page, viewer, tmp_path, "viewer", settle=1.0)
        ball_after = np.array(viewer._scene.dynamic["com"].position)
        np.testing.assert_allclose(ball_after, viewer.com_at(viewer.current), atol=1e-6)
        assert np.linalg.norm(ball_after - ball_before) > 0.1  # the COM walked ~0.16 m in 2 s
        assert np.linalg.norm(ball_before - com_before) < 1e-6


def test_viewer_with_the_robot_in_the_browser(tmp_path_factory, browser, tmp_path):
    pytest.importorskip("pinocchio")
    pytest.importorskip("example_robot_data")
    with _viewer_page(browser, talos_run(tmp_path_factory)) as (viewer, page, url):
        assert viewer.robot is not None
        _readout_shows(page, "tick 0/399", 60)
        time.sleep(2.0)  # the meshes (about 160 000 triangles) reach the page
        _slide_to_the_end(page, viewer, tmp_path, "robot", settle=1.5)
        expected = viewer.robot.positions[-1, viewer.robot.links.index("/robot/left_sole_link")]
        deadline = time.monotonic() + 20  # the pose is set by the viewer's thread, after the readout
        while time.monotonic() < deadline:
            sole = np.array(viewer.robot.handles["/robot/left_sole_link"].position)
            if np.allclose(sole, expected, rtol=1e-7, atol=0.0):
                break
            time.sleep(0.05)
        np.testing.assert_allclose(sole, expected)


def test_live_viewer_in_the_browser(browser, tmp_path):
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.loop import closed_loop
    from vhwalkgen.viz.live import LiveViewer

    scenario = load_scenario("paper-sim1")
    controller, plant = closed_loop(scenario)
    page = browser.new_page()
    with LiveViewer(controller, port=0, rate=20.0) as viewer:
        try:
            page.navigate(viewer.url, timeout=60)
            page.wait_for("document.querySelector('canvas') !== null", 60)
            start = time.perf_counter()
            for i in range(300):  # 1.5 s, paced to real time
                t = i * scenario.tick
                outcome = controller.tick(t, plant.state)
                viewer.update(t, plant.state, outcome)
                plant.advance(outcome.jerk)
                time.sleep(max(0.0, start + t + scenario.tick - time.perf_counter()))
            # The frames reach the page: the readout shows a late tick.
            fields = "Array.from(document.querySelectorAll('textarea'))"
            page.wait_for(fields + r".some(e => /t = 1\.\d+ s/.test(e.value))", 30)
            time.sleep(0.5)
            pixels = page.screenshot()
            (tmp_path / "live.png").write_bytes(page.last_png)
            assert pixel_spread(pixels) > 10, "blank screenshot"
            page.pump(0.3)
            assert page.console_errors() == []
            url = viewer.url
            assert _only_local(page.requested_urls(), (url, "data:", f"blob:{url}")) == []
        finally:
            page.close()
    assert viewer.redraws >= 10
