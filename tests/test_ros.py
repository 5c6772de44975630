"""The ROS 2 node (issue 44): ``repro ros`` in its own process, asked by a real rclpy client.

DDS stays on this machine: shared memory only and discovery on localhost, for the node and the
client alike, on a domain of this test's own. The node plans with the shipped general model on
LiteRT (named: ``auto`` depends on the CPU), with A* as its fallback, so that what is checked is
the node (frames, metres, unknown cells, refusals, a new map), not the network's quality.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from oracle import dijkstra_costs, is_legal_path

from repro.core.world import MapGeometry
from tests.conftest import ROOT

rclpy = pytest.importorskip("rclpy", reason="ROS 2 is the ros extra (the Makefile's .venv installs it)")

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped  # noqa: E402
from nav_msgs.msg import OccupancyGrid, Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

RESOLUTION, ORIGIN = 0.1, (1.0, -2.0)
# Image order (row 0 at the top). A wall across the middle with a gap of unknown cells (u): the
# shortcut a planner must not take; the known way runs round the wall's right end.
FIRST = [
    "................",
    "................",
    "................",
    "................",
    "######uu#######.",
    "................",
    "................",
    "................",
]
# The second map: the gap known free, the way round closed, so only a planner that took the
# new map can pass.
SECOND = [row.replace("u", ".") if "u" in row else row for row in FIRST]
SECOND[4] = SECOND[4][:-1] + "#"
START, GOAL = (1, 2), (6, 3)  # cells (row, col)


def local_dds(domain: int) -> dict:
    return {
        "ROS_DOMAIN_ID": str(domain),
        "FASTDDS_BUILTIN_TRANSPORTS": "SHM",
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }


def occupancy(rows) -> OccupancyGrid:
    values = np.array([[{"#": 100, "u": -1, ".": 0}[ch] for ch in row] for row in rows], np.int8)
    message = OccupancyGrid()
    message.header.frame_id = "map"
    message.info.resolution = RESOLUTION
    message.info.height, message.info.width = values.shape
    message.info.origin.position.x, message.info.origin.position.y = ORIGIN
    message.info.origin.orientation.w = 1.0
    message.data = values[::-1].ravel().tolist()  # row 0 of the data is at the origin: the bottom
    return message


def known(rows) -> np.ndarray:
    """Obstacles and unknown cells as obstacles (the node's default)."""
    return np.array([[ch != "." for ch in row] for row in rows], np.uint8)


def pose(cell, geometry: MapGeometry, frame: str = "map") -> PoseStamped:
    message = PoseStamped()
    message.header.frame_id = frame
    message.pose.position.x, message.pose.position.y = geometry.to_world(cell)
    message.pose.orientation.w = 1.0
    return message


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """The node in a subprocess, and a client node in this process, on one local domain."""
    domain = 1 + os.getpid() % 100
    saved = {k: os.environ.get(k) for k in local_dds(domain)}
    os.environ.update(local_dds(domain))
    log = tmp_path_factory.mktemp("ros") / "node.log"
    params = ["-p", "runtime:=litert", "-p", "fallback:=astar"]
    command = [sys.executable, "-m", "repro", "ros", "--ros-args", *params]
    with open(log, "w") as out:
        node = subprocess.Popen(command, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, env=os.environ)
    time.sleep(1.0)
    if node.poll() is not None:
        pytest.fail(f"repro ros exited {node.returncode}:\n{log.read_text()}")
    rclpy.init(domain_id=domain)
    client_node = rclpy.create_node("repro_test_client")
    try:
        yield node, client_node, log
    finally:
        client_node.destroy_node()
        rclpy.shutdown()
        if node.poll() is None:
            node.kill()
        for k, v in saved.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)


def publish_map(client_node, rows):
    """Publish ``rows`` (or a ready ``OccupancyGrid``) latched on 'map'."""
    latched = QoSProfile(
        depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
    )
    publisher = client_node.create_publisher(OccupancyGrid, "map", latched)
    publisher.publish(rows if isinstance(rows, OccupancyGrid) else occupancy(rows))
    return publisher


def request(client_node, client, start, goal, geometry, timeout=30.0, goal_yaw=0.0) -> Path:
    call = GetPlan.Request()
    call.start, call.goal = pose(start, geometry), pose(goal, geometry)
    call.goal.pose.orientation.z, call.goal.pose.orientation.w = (
        math.sin(goal_yaw / 2),
        math.cos(goal_yaw / 2),
    )
    future = client.call_async(call)
    rclpy.spin_until_future_complete(client_node, future, timeout_sec=timeout)
    assert future.done(), "make_plan did not answer"
    return future.result().plan


def cells_of(path: Path, geometry: MapGeometry) -> list:
    return [geometry.to_cell(p.pose.position.x, p.pose.position.y) for p in path.poses]


def wait_for_map(client_node, client, geometry, log, rows_wanted, deadline=30.0):
    """Ask until the node's log says it took the map of ``rows_wanted`` (a latched map arrives
    in its own time)."""
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        if log.read_text().count("map 16x8 cells") >= rows_wanted:
            return
        rclpy.spin_once(client_node, timeout_sec=0.2)
    pytest.fail(f"the node took no map:\n{log.read_text()}")


def test_the_node_plans_on_a_published_map_in_metres_and_keeps_serving(session):
    node, client_node, log = session
    geometry = MapGeometry(RESOLUTION, *ORIGIN, len(FIRST), len(FIRST[0]))
    client = client_node.create_client(GetPlan, "make_plan")
    assert client.wait_for_service(timeout_sec=60), log.read_text()
    first = publish_map(client_node, FIRST)
    wait_for_map(client_node, client, geometry, log, 1)

    plan = request(client_node, client, START, GOAL, geometry)
    print(f"make_plan {START} -> {GOAL} (cells), {len(plan.poses)} poses in frame {plan.header.frame_id}:")
    print([(round(p.pose.position.x, 3), round(p.pose.position.y, 3)) for p in plan.poses])
    assert plan.header.frame_id == "map" and plan.poses
    for p in plan.poses:  # cell centres in metres
        col = (p.pose.position.x - ORIGIN[0]) / RESOLUTION - 0.5
        row_from_bottom = (p.pose.position.y - ORIGIN[1]) / RESOLUTION - 0.5
        assert abs(col - round(col)) < 1e-6 and abs(row_from_bottom - round(row_from_bottom)) < 1e-6
    cells = cells_of(plan, geometry)
    grid = known(FIRST)
    assert is_legal_path(grid, cells, START, GOAL)  # through known free cells only
    length = sum(math.dist(a, b) for a, b in zip(cells, cells[1:]))
    optimum = dijkstra_costs(grid, START)[GOAL]
    through_unknown = dijkstra_costs(known([row.replace("u", ".") for row in FIRST]), START)[GOAL]
    assert length >= optimum - 1e-9 > through_unknown  # the unknown shortcut is not taken

    # A goal off the map, and one on an obstacle: empty paths, and the node serves on.
    off = request(client_node, client, START, (0, 40), MapGeometry(RESOLUTION, *ORIGIN, 8, 64))
    wall = request(client_node, client, START, (4, 0), geometry)
    assert not off.poses and not wall.poses
    assert request(client_node, client, START, GOAL, geometry).poses
    text = log.read_text()
    assert "no plan: goal" in text and "lies off the map" in text and "is on an obstacle" in text

    # Each pose faces along the path (nav2's planners do so), the last the goal's own way.
    turned = request(client_node, client, START, GOAL, geometry, goal_yaw=math.pi / 2)
    points = [(p.pose.position.x, p.pose.position.y) for p in turned.poses]
    for (a, b), p in zip(zip(points, points[1:]), turned.poses):
        yaw = 2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)
        assert abs(math.remainder(yaw - math.atan2(b[1] - a[1], b[0] - a[0]), 2 * math.pi)) < 1e-6
    last = turned.poses[-1].pose.orientation
    assert abs(last.z - math.sin(math.pi / 4)) < 1e-6 and abs(last.w - math.cos(math.pi / 4)) < 1e-6

    # A new map replaces the old: the way round is closed, the gap open.
    publish_map(client_node, SECOND)
    wait_for_map(client_node, client, geometry, log, 2)
    cells = cells_of(request(client_node, client, START, GOAL, geometry), geometry)
    assert is_legal_path(known(SECOND), cells, START, GOAL)

    # A refused map is not planned on as the old one: an empty path, and the reason in the log,
    # until a good map comes.
    broken = occupancy(FIRST)
    broken.info.resolution = 0.0
    publish_map(client_node, broken)
    end = time.monotonic() + 30
    while "map refused" not in log.read_text() and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.2)
    assert not request(client_node, client, START, GOAL, geometry).poses
    assert "no map: the last one was refused" in log.read_text()
    # a NaN in the origin passes every comparison: refused by name (issue 66)
    nan = occupancy(FIRST)
    nan.info.origin.orientation.w = float("nan")
    publish_map(client_node, nan)
    end = time.monotonic() + 30
    while log.read_text().count("map refused") < 2 and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.2)
    assert "the map's orientation w is nan, not a finite number" in log.read_text()
    assert not request(client_node, client, START, GOAL, geometry).poses
    publish_map(client_node, SECOND)
    wait_for_map(client_node, client, geometry, log, 3)
    assert request(client_node, client, START, GOAL, geometry).poses
    # a map past the window: its route graph is built when it arrives (issue 64), and used
    wide = [row * 3 for row in SECOND]  # 48 x 8 cells
    publish_map(client_node, wide)
    end = time.monotonic() + 30
    while "route graph:" not in log.read_text() and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.2)
    assert "map 48x8 cells" in log.read_text() and "clusters of 10, built in" in log.read_text()
    far = MapGeometry(RESOLUTION, *ORIGIN, 8, 48)
    cells = cells_of(request(client_node, client, (1, 2), (6, 44), far), far)
    assert is_legal_path(known(wide), cells, (1, 2), (6, 44))
    assert "plan (1, 2) -> (6, 44):" in log.read_text() and "(fcn, route graph)" in log.read_text()
    # a refused map drops the graph with its map: the same wide map again builds it again
    broken = occupancy(wide)
    broken.info.resolution = 0.0
    publish_map(client_node, broken)
    end = time.monotonic() + 30
    while log.read_text().count("map refused") < 3 and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.2)
    publish_map(client_node, wide)
    end = time.monotonic() + 30
    while log.read_text().count("route graph:") < 2 and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.2)
    assert log.read_text().count("clusters of 10, built in") == 2 and ", kept" not in log.read_text()
    del first


def test_goal_pose_plans_from_the_initial_pose_and_publishes_the_path(session):
    node, client_node, log = session
    geometry = MapGeometry(RESOLUTION, *ORIGIN, len(FIRST), len(FIRST[0]))
    received = []
    client_node.create_subscription(Path, "plan", received.append, 10)
    initial = client_node.create_publisher(PoseWithCovarianceStamped, "initialpose", 10)
    goal = client_node.create_publisher(PoseStamped, "goal_pose", 10)
    start_pose = PoseWithCovarianceStamped()
    start_pose.header.frame_id = "map"
    start_pose.pose.pose = pose(START, geometry).pose
    end = time.monotonic() + 30
    while not received and time.monotonic() < end:
        initial.publish(start_pose)
        rclpy.spin_once(client_node, timeout_sec=0.2)
        goal.publish(pose(GOAL, geometry))
        rclpy.spin_once(client_node, timeout_sec=0.5)
    assert received, log.read_text()
    cells = cells_of(received[-1], geometry)
    assert cells[0] == START and cells[-1] == GOAL


def test_a_burst_of_25_requests_is_answered_every_one(session):
    node, client_node, log = session
    geometry = MapGeometry(RESOLUTION, *ORIGIN, len(FIRST), len(FIRST[0]))
    # the client's own queue holds the burst too: a writer keeps only its last `depth` requests
    deep = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    client = client_node.create_client(GetPlan, "make_plan", qos_profile=deep)
    assert client.wait_for_service(timeout_sec=30)
    futures = []
    for _ in range(25):
        call = GetPlan.Request()
        call.start, call.goal = pose(START, geometry), pose(GOAL, geometry)
        futures.append(client.call_async(call))
    end = time.monotonic() + 60
    while not all(f.done() for f in futures) and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.1)
    assert sum(f.done() for f in futures) == 25
    assert all(f.result().plan.poses for f in futures)


def test_a_parameter_change_at_run_time_is_refused_in_words(session):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    node, client_node, log = session
    client = client_node.create_client(SetParameters, "/repro_planner/set_parameters")
    assert client.wait_for_service(timeout_sec=30)
    call = SetParameters.Request()
    value = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=8)
    call.parameters = [Parameter(name="symmetries", value=value)]
    future = client.call_async(call)
    rclpy.spin_until_future_complete(client_node, future, timeout_sec=30)
    result = future.result().results[0]
    assert not result.successful and "reads its parameters once, at start" in result.reason
    assert "parameter change refused: symmetries" in log.read_text()


def test_sigterm_during_a_long_plan_ends_the_node_within_a_second_cleanly(session):
    node, client_node, log = session
    # 1200 x 1200 cells, one long wall with its gap at one end: seconds of building the map's
    # route graph when it arrives (issue 64), then of the plan the request asks for
    wall = ["." * 1200] * 600 + ["#" * 1198 + ".."] + ["." * 1200] * 599
    publisher = publish_map(client_node, wall)
    geometry = MapGeometry(RESOLUTION, *ORIGIN, 1200, 1200)
    client = client_node.create_client(GetPlan, "make_plan")
    call = GetPlan.Request()
    call.start, call.goal = pose((0, 0), geometry), pose((1199, 0), geometry)
    client.call_async(call)  # it waits behind the map's graph, or plans on it
    end = time.monotonic() + 60
    while "map 1200x1200 cells" not in log.read_text() and time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.1)
    end = time.monotonic() + 0.5  # the graph is under way
    while time.monotonic() < end:
        rclpy.spin_once(client_node, timeout_sec=0.1)
    clock = time.monotonic()
    node.send_signal(signal.SIGTERM)
    assert node.wait(timeout=30) == 0
    waited = time.monotonic() - clock
    client_node.destroy_publisher(publisher)
    text = log.read_text()
    # cut at its next pass, no A* after it; or, where the request waits behind it, the map's
    # route graph is cut in its building (issue 64: the node builds it when the map arrives)
    assert "the plan stopped, cancelled" in text or "route graph: not built, cancelled" in text
    assert waited < 1.0, f"the node took {waited:.1f} s to stop"
    print(log.read_text())  # the node's own log of the requests above (pytest -s shows it)
    assert "Traceback" not in log.read_text()


@pytest.mark.parametrize(
    "param, message",
    [
        ("threads:=abc", "parameter threads must be a whole number"),
        ("threads:=1.5", "parameter threads must be a whole number"),
        ("symmetries:=eight", "parameter symmetries must be a whole number"),
        ("unknown_is_free:=maybe", "parameter unknown_is_free must be true or false"),
        ("occupied_thresh:=0.65", "map_server's occupied_thresh 0.65 is 65"),
        ("occupied_thresh:=150", "got 150"),
        ("symmetries:=3", "parameter symmetries must be one of 1, 4, 8"),
        ("model:=", "Couldn't parse parameter override rule: '-p model:='"),
        ("model:=fcn3d_10", "plans 3D maps, and the node plans on 2D occupancy grids"),
        ("corner_rule:=any", "parameter corner_rule must be paper (the paper's rule) or none"),
        ("mode:=fast", "parameter mode must be one of auto, single, windows, got 'fast'"),
        ("budget:=.nan", "parameter budget must be a finite number"),
        ("--params-file", "Couldn't parse params file"),
    ],
)
def test_a_bad_parameter_is_one_line_and_exit_2(param, message, tmp_path):
    env = {**os.environ, **local_dds(150 + os.getpid() % 50)}
    argv = ["--params-file", str(tmp_path / "missing.yaml")] if param == "--params-file" else ["-p", param]
    command = [sys.executable, "-m", "repro", "ros", "--ros-args", *argv]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, env=env, timeout=60)
    assert done.returncode == 2, done.stderr[-1500:]
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_a_plan_past_its_budget_logs_the_fallbacks_path_and_why(session, tmp_path):
    _, client_node, _ = session
    log = tmp_path / "late.log"
    params = ["-p", "runtime:=litert", "-p", "fallback:=astar", "-p", "budget:=0.000001"]
    command = [sys.executable, "-m", "repro", "ros", "--ros-args", *params, "-r", "__ns:=/late"]
    with open(log, "w") as out:
        node = subprocess.Popen(command, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, env=os.environ)
    try:
        latched = QoSProfile(
            depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
        )
        publisher = client_node.create_publisher(OccupancyGrid, "/late/map", latched)
        publisher.publish(occupancy(FIRST))
        client = client_node.create_client(GetPlan, "/late/make_plan")
        assert client.wait_for_service(timeout_sec=60), log.read_text()
        end = time.monotonic() + 30
        while "map 16x8 cells" not in log.read_text() and time.monotonic() < end:
            rclpy.spin_once(client_node, timeout_sec=0.2)
        geometry = MapGeometry(RESOLUTION, *ORIGIN, len(FIRST), len(FIRST[0]))
        assert request(client_node, client, START, GOAL, geometry).poses  # A*'s, within the call
        # robot.md promises the reason on the fallback's log line (issue 66)
        assert "(astar): the fallback, as past the time budget of 1e-06 s" in log.read_text()
        client_node.destroy_publisher(publisher)
    finally:
        node.kill()
