"""The run folder's plans, the report, the MCAP export, the view command and the live viewer
(without a browser: tests/test_browser.py loads the pages)."""

from __future__ import annotations

import json
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

from vhwalkgen.cli import main
from vhwalkgen.errors import ConfigError
from viewing_run import HOSTILE, NAME, short_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return short_run(tmp_path_factory)


def test_plans_are_kept_per_tick(run_dir):
    from vhwalkgen.run_folder import load_run
    from vhwalkgen.sim.plans import PlanRecord

    log, summary = load_run(run_dir)
    plans = PlanRecord.read(run_dir / "plans.npz")
    h = summary["scenario"]["horizon"]
    assert plans.com.shape == (log.size, h["steps"], 3) and plans.com.dtype == np.float32
    assert plans.feet.shape == (log.size, h["phases"], 2, 3)
    np.testing.assert_allclose(plans.t, log["t"])
    assert plans.dt == pytest.approx(h["dt"])
    # The plan's first preview step (t + dt) is where the COM is one dt later, to a few cm.
    k = round(h["dt"] / (log["t"][1] - log["t"][0]))
    com = np.column_stack([log["com_x"], log["com_y"], log["com_z"]])
    assert np.abs(plans.com[:-k, 0] - com[k:]).max() < 0.03
    # The planned footholds of the first phase are the feet standing now.
    standing = log["support"] == "double"
    feet = np.stack([np.column_stack([log[f"{s}_x"], log[f"{s}_y"]]) for s in ("left", "right")], axis=1)
    assert np.abs(plans.feet[standing, 0, :, :2] - feet[standing]).max() < 1e-3


def test_plans_file_refuses_other_files(tmp_path):
    from vhwalkgen.sim.plans import PlanRecord

    (tmp_path / "plans.npz").write_text("not an npz")
    with pytest.raises(ConfigError, match="plans file"):
        PlanRecord.read(tmp_path / "plans.npz")


def test_scene_geometry(run_dir):
    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.scene import planned_footholds, pushes, support_regions

    data = load_run_data(run_dir)
    regions = support_regions(data)
    assert [r.support for r in regions][:2] == ["double", "right"]  # first swing: left
    assert sum(r.last - r.first + 1 for r in regions) == data.log.size
    single = regions[1]
    assert len(single.outline) == 4
    np.testing.assert_allclose(np.ptp(single.outline[:, 0]), 0.2, atol=1e-9)  # the +-0.1 m box
    assert len(regions[0].outline) >= 4  # the hull of both feet's boxes
    assert np.ptp(regions[0].outline[:, 1]) > 0.35
    (push,) = pushes(data)
    assert push.start == 1.5 and push.vector[1] > 0
    assert len(planned_footholds(data.summary)) == 2 + 13


def test_report_is_self_contained_and_escapes_scenario_text(run_dir, tmp_path):
    out = tmp_path / "r.html"
    assert main(["report", str(run_dir), "-o", str(out)]) == 0
    text = out.read_text()
    assert not re.search(r"<script[^>]*\bsrc=", text), "every script inline"
    assert not re.search(r"<link[^>]*\bhref=", text)
    assert "<script>window.__pwned" not in text and 'onerror="window' not in text
    assert "&lt;script&gt;window.__pwned = 1&lt;/script&gt;" in text
    assert "<b>short</b>" not in text and "&lt;b&gt;short&lt;/b&gt;" in text
    for title in ("COM in 3D", "COM per axis", "ZMP vs the support region", "footholds planned", "tick time"):
        assert title in text
    assert "Paper Sim 1 (C++, i7-4770)" in text  # the Table II rows
    assert "verdict: completed" in text  # summary.json's outcome


def test_report_default_path_compare_and_outcome(run_dir, tmp_path):
    import shutil

    other = tmp_path / "other"
    shutil.copytree(run_dir, other)
    summary = json.loads((other / "summary.json").read_text())
    summary["outcome"] = {"verdict": "walked <i>fine</i>", "reasons": ["a", "b"]}
    (other / "summary.json").write_text(json.dumps(summary))
    assert main(["report", str(other), "--compare", str(run_dir)]) == 0
    text = (other / "report.html").read_text()
    assert "--runs:2" in text
    assert "walked &lt;i&gt;fine&lt;/i&gt;" in text and "verdict" in text
    assert 'id="fig-com3d-0"' in text and 'id="fig-com3d-1"' in text


def test_mcap_export_holds_every_tick(run_dir, tmp_path):
    from mcap.reader import make_reader

    from vhwalkgen.run_folder import load_run

    log, _ = load_run(run_dir)
    out = tmp_path / "run.mcap"
    assert main(["export", str(run_dir), "--mcap", str(out)]) == 0
    per_topic: dict[str, list] = {}
    schemas = {}
    with open(out, "rb") as handle:
        for schema, channel, message in make_reader(handle).iter_messages():
            per_topic.setdefault(channel.topic, []).append(message)
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
    assert schemas["/scene/now"] == ("foxglove.SceneUpdate", "jsonschema", "json")
    assert schemas["/tf"][0] == "foxglove.FrameTransform"
    assert schemas["/com/pose"][0] == "foxglove.PoseInFrame"
    expected = np.round(log["t"] * 1e9).astype(np.int64)
    for topic in ("/scene/now", "/tf", "/com/pose", "/metrics"):
        times = np.array([m.log_time for m in per_topic[topic]])
        np.testing.assert_array_equal(times, expected, err_msg=topic)
    metrics = [json.loads(m.data) for m in per_topic["/metrics"]]
    np.testing.assert_allclose([m["com"]["x"] for m in metrics], log["com_x"])
    assert [m["tick"] for m in metrics] == list(range(log.size))
    static = json.loads(per_topic["/scene/static"][0].data)
    ids = {e["id"]: e for e in static["entities"]}
    terrain = ids["terrain"]["triangles"][0]
    assert len(terrain["indices"]) % 3 == 0 and max(terrain["indices"]) < len(terrain["points"])
    assert len(ids["pushes"]["arrows"]) == 1
    now = json.loads(per_topic["/scene/now"][5].data)["entities"][0]
    assert len(now["spheres"]) == 2 + 2 * 5 and len(now["cubes"]) == 2  # COM, ZMP, planned feet; feet
    assert json.loads(per_topic["/summary"][0].data)["scenario"]["name"] == NAME


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_view_port_in_use_is_one_line_and_exit_2(run_dir, capsys):
    pytest.importorskip("viser")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["view", str(run_dir), "--port", str(port)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: --port: got {port}; expected a free port on 127.0.0.1 (this one is in use)"]


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGINT])
def test_view_prints_its_url_at_once_serves_and_stops_cleanly(run_dir, stop):
    pytest.importorskip("viser")
    port = _free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "vhwalkgen.cli", "view", str(run_dir), "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = process.stdout.readline()  # a pipe: printed and flushed before serving on
        assert first.startswith(f"listening on http://127.0.0.1:{port}/"), first
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=60) as response:
            assert response.status == 200 and b"<html" in response.read(2000).lower()
        process.send_signal(stop)
        out, err = process.communicate(timeout=60)  # generous: a loaded 2-core machine
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, err
    assert out.rstrip().endswith("viewer stopped")
    assert "Traceback" not in err


def test_live_viewer_update_is_cheap_and_draws(tmp_path):
    pytest.importorskip("viser")
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.loop import closed_loop
    from vhwalkgen.viz.live import LiveViewer
    from vhwalkgen.viz.viewer import PortInUseError

    scenario = load_scenario("paper-sim1")
    controller, plant = closed_loop(scenario)
    with LiveViewer(controller, port=0, rate=50.0) as viewer:
        port = int(viewer.url.rsplit(":", 1)[1].strip("/"))
        with pytest.raises(PortInUseError):
            LiveViewer(controller, port=port)
        for i in range(300):
            t = i * scenario.tick
            outcome = controller.tick(t, plant.state)
            viewer.update(t, plant.state, outcome)
            plant.advance(outcome.jerk)
            time.sleep(0.001)
        cost = viewer.cost()
        with urllib.request.urlopen(viewer.url, timeout=10) as response:
            assert response.status == 200
    assert cost["calls"] == 300 and cost["redraws"] >= 3
    assert cost["median_us"] < 100  # appends the COM to the trail, nothing more
    assert viewer._process.returncode == 0


@pytest.mark.parametrize(
    ("module", "function", "extra"),
    [
        ("viser", "vhwalkgen.viz.viewer:require_viser", "view"),
        ("plotly", "vhwalkgen.viz.report:require_plotly", "report"),
        ("mcap", "vhwalkgen.io.mcap_export:require_mcap", "mcap"),
    ],
)
def test_missing_extras_are_explained(monkeypatch, module, function, extra):
    import importlib

    for name in list(sys.modules):
        if name == module or name.startswith(module + "."):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)
    module_name, attr = function.split(":")
    with pytest.raises(ConfigError, match=rf"the {extra} extra: pip install 'vhwalkgen\[{extra}\]'"):
        getattr(importlib.import_module(module_name), attr)()


def test_hostile_scenario_text_is_kept_verbatim(run_dir):
    from vhwalkgen.run_folder import load_run_data

    data = load_run_data(run_dir)
    assert data.description == HOSTILE and data.name == NAME


def test_older_run_folders_without_plans_still_export_and_report(run_dir, tmp_path):
    import shutil

    from mcap.reader import make_reader

    old = tmp_path / "old"
    shutil.copytree(run_dir, old)
    (old / "plans.npz").unlink()
    assert main(["export", str(old), "--mcap", str(old / "run.mcap")]) == 0
    with open(old / "run.mcap", "rb") as handle:
        now = [json.loads(m.data) for _, c, m in make_reader(handle).iter_messages(topics=["/scene/now"])]
    assert len(now[0]["entities"][0]["spheres"]) == 2  # COM and ZMP, no horizon
    assert main(["report", str(old)]) == 0
