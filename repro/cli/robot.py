"""``repro ros``: the planner as a ROS 2 node (not in the paper; ``repro.ros.node``).

Each stage's options and its handler side by side; the handler is a thin shell over one
function of the pipeline.
"""

from __future__ import annotations

from repro.cli import stage


def _ros(args) -> int:
    from repro.ros.node import run

    ros_args = list(args.ros_args)
    if ros_args and ros_args[0] != "--ros-args":
        from repro.files import InputError

        raise InputError(f"repro ros takes ROS arguments after --ros-args, got {ros_args[0]!r}")
    return run(ros_args)


def add(sub) -> None:
    p = stage(
        sub,
        "ros",
        "the planner as a ROS 2 node (repro_planner: map, make_plan, goal_pose -> plan)",
        "Example: repro ros --ros-args -p model:=fcn_20_general -p corner_rule:=none -r __ns:=/robot1. "
        "Parameters: model, mode, symmetries, views, runtime, threads, corner_rule, fallback, "
        "budget (seconds), queue_depth, occupied_thresh (0-100), unknown_is_free. "
        "SIGINT exits 130, SIGTERM 0.",
    )
    p.add_argument("ros_args", nargs="*", help="--ros-args and ROS 2's own arguments after it")
    p.set_defaults(handler=_ros)
