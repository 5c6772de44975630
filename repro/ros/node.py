"""``repro_planner``: the one planner (``repro.core.planner``) serving a robot's map over ROS 2.

In the caller's namespace it

- subscribes ``map`` (``nav_msgs/OccupancyGrid``, transient local, as map_server publishes it):
  occupied from the ``occupied_thresh`` parameter (0-100, default 65), -1 unknown an obstacle
  unless ``unknown_is_free``; row 0 of the data is at the origin, the bottom of the picture;
- serves ``make_plan`` (``nav_msgs/srv/GetPlan``): start and goal poses in the map frame, the
  path in metres (cell centres) in the map's frame; an empty path, with a log line saying why,
  for a start or goal off the map, on an obstacle, or unreachable;
- subscribes ``goal_pose`` (``geometry_msgs/PoseStamped``, RViz's "2D Goal Pose") and plans from
  the last ``initialpose`` (``PoseWithCovarianceStamped``), publishing the path on ``plan``.

The model is opened once, at start, from the parameters (``model``, ``mode``, ``symmetries``,
``runtime``, ``threads``, ``corner_rule``, ``fallback``); a new map replaces the old for the next
request. SIGINT and SIGTERM end it cleanly: exit 130 and 0.
"""

from __future__ import annotations

import math
import signal
import sys
import threading

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from repro.core.budget import DEFAULT_BUDGET
from repro.core.choose import DEFAULT_READING
from repro.core.world import OCCUPIED_PERCENT, MapGeometry, headings, occupancy_grid, yaw_of
from repro.files import InputError

RCLError = rclpy_implementation.RCLError  # what rclpy.init raises on arguments rcl cannot parse
NAME = "repro_planner"
PARAMETERS = {
    "model": "",  # a file or a shipped model's name; "": plan's default (the general model)
    "mode": "auto",
    "symmetries": 1,
    "views": DEFAULT_READING,  # how several views are read (repro.core.choose): "best" or "mean"
    "runtime": "auto",
    "threads": 1,
    "corner_rule": "paper",
    "fallback": "",  # "astar": A*'s path where the network's is not found
    "budget": DEFAULT_BUDGET,  # seconds a plan may take (repro.core.budget); 0: no bound
    "queue_depth": 100,  # make_plan requests held while one is planned (rclpy's default: 10)
    "occupied_thresh": OCCUPIED_PERCENT,
    "unknown_is_free": False,
}


OCCUPANCY_FORM = "an occupancy value 0-100 (map_server's occupied_thresh 0.65 is 65)"


def check_settings(settings: dict) -> dict:
    """The parameters' values checked at start, each wrong one refused in one line."""
    from repro.config import MODES, SYMMETRY_COUNTS, VIEW_READINGS

    for name in ("occupied_thresh", "budget"):  # a NaN passes every comparison below
        if not math.isfinite(settings[name]):
            raise InputError(f"parameter {name} must be a finite number, got {settings[name]}")
    if settings["corner_rule"] not in ("paper", "none"):  # the node's words, not the CLI's
        raise InputError(
            "parameter corner_rule must be paper (the paper's rule) or none (no corner cutting), "
            f"got {settings['corner_rule']!r}"
        )
    if settings["mode"] not in MODES:
        raise InputError(f"parameter mode must be one of {', '.join(MODES)}, got {settings['mode']!r}")
    threshold = settings["occupied_thresh"]
    if not 0 <= threshold <= 100:
        raise InputError(f"parameter occupied_thresh must be {OCCUPANCY_FORM}, got {threshold}")
    if settings["budget"] < 0:
        raise InputError(
            f"parameter budget is seconds a plan may take (0: no bound), got {settings['budget']}"
        )
    if settings["queue_depth"] < 1:
        raise InputError(f"parameter queue_depth must be at least 1, got {settings['queue_depth']}")
    if settings["threads"] < 1:
        raise InputError(f"parameter threads must be at least 1, got {settings['threads']}")
    if settings["symmetries"] not in SYMMETRY_COUNTS:
        raise InputError(f"parameter symmetries must be one of {', '.join(map(str, SYMMETRY_COUNTS))}")
    if settings["views"] not in VIEW_READINGS:
        raise InputError(
            f"parameter views must be one of {', '.join(VIEW_READINGS)}, got {settings['views']!r}"
        )
    return settings


class PlannerNode(Node):
    def __init__(self):
        super().__init__(NAME)
        for name, default in PARAMETERS.items():
            try:
                self.declare_parameter(name, default)
            except ParameterException:  # a value of another type: rclpy's traceback, one line here
                kind = {
                    bool: "true or false",
                    int: "a whole number",
                    float: "a number with a point (30.0)",
                    str: "a name",
                }[type(default)]
                kind = OCCUPANCY_FORM if name == "occupied_thresh" else kind
                raise InputError(f"parameter {name} must be {kind} (default {default!r})") from None
        self.settings = check_settings({name: self.get_parameter(name).value for name in PARAMETERS})
        self.planner = self._open()  # once: every map and request after uses it
        # read once, at start: a change at run time is refused in words, never silently ignored
        self.add_on_set_parameters_callback(self._on_set_parameters)
        latched = QoSProfile(
            depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
        )
        self.grid = self.geometry = self.frame = self.refused = None
        self.initial = None
        self.create_subscription(OccupancyGrid, "map", self.on_map, latched)
        self.create_subscription(PoseWithCovarianceStamped, "initialpose", self.on_initial_pose, 10)
        self.create_subscription(PoseStamped, "goal_pose", self.on_goal_pose, 10)
        self.publisher = self.create_publisher(Path, "plan", 10)
        # a burst of requests waits in the queue (rclpy's default keeps 10 and drops the rest)
        requests = QoSProfile(depth=int(self.settings["queue_depth"]), reliability=ReliabilityPolicy.RELIABLE)
        self.create_service(GetPlan, "make_plan", self.on_make_plan, qos_profile=requests)
        self.get_logger().info(f"ready: {self._describe()}")

    def _on_set_parameters(self, parameters):
        names = ", ".join(p.name for p in parameters)
        reason = f"{names}: the node reads its parameters once, at start; restart it with the new value"
        self.get_logger().warning(f"parameter change refused: {reason}")
        return SetParametersResult(successful=False, reason=reason)

    def _describe(self) -> str:
        s = self.settings
        return f"model {self.planner.predictor.name}, mode {s['mode']}, corner rule {s['corner_rule']}"

    def _open(self):
        from repro.api import open_model
        from repro.core.planner import Planner, PlanOptions

        s = self.settings
        options = PlanOptions(
            mode=s["mode"],
            symmetries=int(s["symmetries"]),
            views=s["views"],
            movement=s["corner_rule"],
            fallback=s["fallback"] or None,
            budget=float(s["budget"]) or None,
        )
        # no shape: a name picks its resizable file, and the default is the general model's
        predictor = open_model(s["model"] or None, (0, 0), int(s["threads"]), s["runtime"])
        if predictor.dims == 3:  # refused at start, not on the first request (issue 66)
            raise InputError(
                f"parameter model: {predictor.name} plans 3D maps, and the node plans on 2D "
                "occupancy grids: give a 2D model (the default is fcn_20_general)"
            )
        return Planner(predictor, options)

    def on_map(self, message: OccupancyGrid) -> None:
        info = message.info
        try:
            q, p = info.origin.orientation, info.origin.position
            fields = {"resolution": info.resolution, "origin x": p.x, "origin y": p.y, "origin z": p.z}
            fields.update({f"orientation {k}": getattr(q, k) for k in "xyzw"})
            for name, value in fields.items():  # a NaN passes every comparison below (issue 66)
                if not math.isfinite(value):
                    raise InputError(f"the map's {name} is {value}, not a finite number")
            if abs(yaw_of(q.x, q.y, q.z, q.w)) > 1e-9:
                raise InputError("a map rotated in its frame (non-zero yaw) is not read")
            values = np.asarray(message.data, np.int16).reshape(info.height, info.width)[::-1]
            unknown = "free" if self.settings["unknown_is_free"] else "obstacle"
            grid, unknown_cells = occupancy_grid(values, int(self.settings["occupied_thresh"]), unknown)
            geometry = MapGeometry(
                info.resolution, info.origin.position.x, info.origin.position.y, *grid.shape
            )
        except (InputError, ValueError) as error:
            self.get_logger().error(f"map refused: {error}")
            # the previous map is forgotten, and its route graph with it: planning on it would
            # cross the new map's walls
            self.grid, self.refused = None, str(error)
            self.planner.graphs.clear()
            return
        self.planner.graphs.clear()  # one map at a time: the last map's graph goes with it
        self.grid, self.geometry, self.frame = grid, geometry, message.header.frame_id or "map"
        self.refused = None
        self.get_logger().info(
            f"map {grid.shape[1]}x{grid.shape[0]} cells of {info.resolution:g} m in frame {self.frame}, "
            f"{int(unknown_cells.sum())} unknown (planned as {unknown})"
        )
        # the map's costly structure once, now, so that each request after is cheap (nav2's
        # planner server does the same): the windows' route graph, where its plans use one
        from repro.core.budget import Budget, OverBudget, running

        builds = self.planner.graphs.builds
        try:
            with running(Budget(None, self.planner.cancel)):  # a stopping node stops building
                graph = self.planner.prepare(grid)
        except OverBudget as error:
            self.get_logger().warning(f"route graph: not built, {error}")
            return
        if graph is not None:  # built now: the map before, and its graph, were dropped above
            how = f"built in {graph.seconds:.2f} s" if self.planner.graphs.builds > builds else "kept"
            self.get_logger().info(
                f"route graph: {len(graph.cells)} entrance cells in clusters of {graph.cluster}, {how}"
            )

    def plan(self, start_pose, goal_pose) -> Path:
        """The path between two poses of the map frame; empty, with a log line, where there is none."""
        path = Path()
        path.header.frame_id = self.frame or "map"
        path.header.stamp = self.get_clock().now().to_msg()
        if self.grid is None:
            if self.refused:
                self.get_logger().warning(f"no map: the last one was refused ({self.refused})")
            else:
                self.get_logger().warning("no plan: no map received yet on 'map'")
            return path
        try:
            start = self._cell(start_pose, "start")
            goal = self._cell(goal_pose, "goal")
            result = self.planner.plan(self.grid, [start], goal)
        except InputError as error:
            self.get_logger().warning(f"no plan: {error}")
            return path
        found = result.paths[0]
        if not found.found:
            why = "the goal is unreachable" if found.unreachable else "the network missed it"
            why = f"the plan stopped, {found.reason}" if found.reason else why
            self.get_logger().warning(f"no plan from {start} to {goal}: {why}")
            return path
        points = self.geometry.path_to_world(found.path)
        for (x, y), yaw in zip(points, headings(points), strict=True):
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = x, y
            # along the path, as nav2's planners give it; the goal keeps its own orientation
            pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            path.poses.append(pose)
        path.poses[-1].pose.orientation = goal_pose.pose.orientation
        self.get_logger().info(
            f"plan {start} -> {goal}: {len(found.path) - 1} steps, "
            f"{found.length * self.geometry.resolution:.3f} m ({found.source}"
            + (f", route {found.route})" if found.route else ")")
            + (
                f": the fallback, as {found.reason or 'the network missed it'}"
                if found.source == "astar"
                else ""
            )
        )
        return path

    def _cell(self, pose, name: str):
        frame = pose.header.frame_id
        if frame and frame != self.frame:
            raise InputError(f"{name} is in frame {frame!r}, the map in {self.frame!r}")
        p = pose.pose.position
        return self.geometry.to_cell(float(p.x), float(p.y), name)

    def on_make_plan(self, request, response):
        response.plan = self.plan(request.start, request.goal)
        return response

    def on_initial_pose(self, message: PoseWithCovarianceStamped) -> None:
        pose = PoseStamped()
        pose.header, pose.pose = message.header, message.pose.pose
        self.initial = pose

    def on_goal_pose(self, message: PoseStamped) -> None:
        if self.initial is None:
            self.get_logger().warning("no plan: no start yet (publish one on 'initialpose')")
            return
        self.publisher.publish(self.plan(self.initial, message))


def run(ros_args: list[str]) -> int:
    """Start the node, serve until SIGINT (exit 130) or SIGTERM (exit 0)."""
    stopped = {}

    cancel = threading.Event()  # set by a signal: a plan in flight ends at its next pass

    def stop(number, frame):
        stopped["signal"] = number
        cancel.set()

    from repro.core.runtime import silenced

    try:
        with silenced(2):  # rcl logs "Failed to parse global arguments" too: the one line is below
            rclpy.init(args=["repro", *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:  # rcl's own parse of --ros-args: a bad -p rule, a missing params file
        said = str(error).split("failed to initialize rcl: ", 1)[-1].split(". Error:", 1)[0]
        print(f"error: the ROS arguments: {said}", file=sys.stderr)
        return 2
    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            node = PlannerNode()
        except InputError as error:  # a bad parameter: one line, as every stage says it
            print(f"error: {error}", file=sys.stderr)
            return 2
        node.planner.cancel = cancel
        while not stopped and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        for number, handler in previous.items():
            signal.signal(number, handler)
    return 130 if stopped.get("signal") == signal.SIGINT else 0
