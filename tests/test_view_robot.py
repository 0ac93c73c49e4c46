"""The robot of a run with joints.csv in the viewer: its meshes, posed by forward kinematics at
the slider's tick (without a browser; tests/test_browser.py loads the page)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from viewing_run import short_run, talos_run

pytest.importorskip("viser")
pin = pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")


@pytest.fixture(scope="module")
def talos_dir(tmp_path_factory):
    return talos_run(tmp_path_factory)


@pytest.fixture(scope="module")
def viewer(talos_dir):
    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.viewer import RunViewer, open_server, stop_server

    server = open_server("127.0.0.1", 0)
    view = RunViewer(load_run_data(talos_dir), server)
    yield view
    view.close()
    stop_server(server)


def _wait_for_tick(viewer, tick: int) -> None:
    deadline = time.monotonic() + 10
    while viewer.current != tick and time.monotonic() < deadline:
        time.sleep(0.02)
    assert viewer.current == tick


def _fk(talos_dir, tick: int, frame: str):
    """The frame's world pose from joints.csv row ``tick``, by the run's own robot model."""
    from vhwalkgen.robot import load_robot

    robot = load_robot("talos")
    model = robot.model
    header = (talos_dir / "joints.csv").read_text().splitlines()[0].split(",")
    rows = np.loadtxt(talos_dir / "joints.csv", delimiter=",", skiprows=1)
    assert header[8:] == list(robot.description.joints.names)
    q = rows[tick, 1:]  # base pose (x, y, z, qx, qy, qz, qw) then the joints in the URDF's order
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    placement = data.oMf[model.getFrameId(frame)]
    x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
    return placement.translation.copy(), np.array([w, x, y, z]), len(rows)


def _same_rotation(a, b) -> float:
    return 1.0 - abs(float(np.dot(a, b)))  # q and -q are the same rotation


def test_robot_meshes_are_in_the_scene(viewer, talos_dir):
    robot = viewer.robot
    assert robot is not None and viewer.robot_error == ""
    assert robot.ticks == viewer.data.log.size
    # Every link with visual geometry is a node, with its meshes (Talos: 52 visuals, STL and primitives).
    for link in ("base_link", "torso_2_link", "leg_left_6_link", "leg_right_4_link", "arm_left_4_link"):
        assert f"/robot/{link}" in robot.handles
    assert len(robot.meshes) >= 45
    names = {mesh.name for mesh in robot.meshes}
    assert any(n.startswith("/robot/leg_left_4_link/") for n in names)
    vertices = sum(len(mesh.vertices) for mesh in robot.meshes)
    assert vertices > 10_000  # the model package's meshes, not placeholder boxes
    assert "/robot/left_sole_link" in robot.handles and "/robot/right_sole_link" in robot.handles


def test_slider_poses_the_robot_by_forward_kinematics(viewer, talos_dir):
    sole = viewer.robot.handles["/robot/left_sole_link"]
    knee = viewer.robot.handles["/robot/leg_right_4_link"]
    poses = {}
    for tick in (0, 150, 399):
        viewer.slider.value = tick * viewer.data.tick  # as the page's slider does
        _wait_for_tick(viewer, tick)
        poses[tick] = (np.array(sole.position), np.array(sole.wxyz), np.array(knee.position))
        position, wxyz, rows = _fk(talos_dir, tick, "left_sole_link")
        assert rows == viewer.data.log.size
        np.testing.assert_allclose(poses[tick][0], position, atol=1e-6)
        assert _same_rotation(poses[tick][1], wxyz) < 1e-6
        knee_position, _, _ = _fk(talos_dir, tick, "leg_right_4_link")
        np.testing.assert_allclose(poses[tick][2], knee_position, atol=1e-6)
    # The robot walked: the left sole moved forward between the first and the last tick.
    assert poses[399][0][0] - poses[0][0][0] > 0.1
    assert np.linalg.norm(poses[150][2] - poses[0][2]) > 0.01


def test_play_moves_the_robot(viewer):
    viewer.set_time(0.0)
    _wait_for_tick(viewer, 0)
    base = viewer.robot.handles["/robot/base_link"]
    start = np.array(base.position)
    viewer.toggle()
    try:
        deadline = time.monotonic() + 10
        while viewer.current < 40 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        if viewer.playing:
            viewer.toggle()
    time.sleep(0.1)
    tick = viewer.current
    assert tick >= 40
    np.testing.assert_allclose(np.array(base.position), viewer.robot.positions[tick, 0], atol=1e-9)
    assert np.linalg.norm(np.array(base.position) - start) > 1e-3
    viewer.show_robot.value = False
    deadline = time.monotonic() + 5
    while viewer.robot.visible and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not viewer.robot.visible
    viewer.show_robot.value = True


def test_runs_without_joints_have_no_robot(tmp_path_factory):
    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.viewer import RunViewer, open_server, stop_server

    server = open_server("127.0.0.1", 0)
    view = RunViewer(load_run_data(short_run(tmp_path_factory)), server)
    try:
        assert view.robot is None and view.robot_error == ""
        assert not view.show_robot.visible
    finally:
        view.close()
        stop_server(server)


def test_an_unreadable_joints_file_leaves_the_rest(talos_dir, tmp_path, capsys):
    import shutil

    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.viewer import RunViewer, open_server, stop_server

    broken = tmp_path / "broken"
    shutil.copytree(talos_dir, broken)
    (broken / "joints.csv").write_text("t,x\n0,1\n")
    server = open_server("127.0.0.1", 0)
    view = RunViewer(load_run_data(broken), server)
    try:
        assert view.robot is None and view.robot_error.startswith("robot not drawn: ")
        assert "robot not drawn" in capsys.readouterr().err
    finally:
        view.close()
        stop_server(server)
