"""``trackvib run``: the whole live suite in one process (mirrors launch/trackvib.launch.py)."""
from __future__ import annotations

import sys


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run the live suite (ingest, spectral, corrugation, twin, "
                                   "alerts) in one process")
    p.add_argument("--params", help="ROS parameter YAML file for every node (config/trackvib.yaml)")
    p.add_argument("--namespace", default="/trackvib/station",
                   help="namespace of the station's topics (default /trackvib/station)")
    p.add_argument("--executor", choices=["single", "multi", "events"], default="single",
                   help="rclpy executor (single-threaded by default; see README)")
    p.add_argument("ros_args", nargs="*", help="extra arguments after --ros-args")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..ros.suite import make_suite, run_process

    def show(alert, station):
        print(f"[{station}] {alert.kind} sev {alert.severity} {alert.source}: {alert.reason}",
              flush=True)

    ros_args = ["--ros-args"] + (["--params-file", args.params] if args.params else []) + \
        list(args.ros_args)
    return run_process(lambda: make_suite(args.namespace, on_alert=show), "trackvib run",
                       [sys.argv[0], *ros_args], args.executor)
