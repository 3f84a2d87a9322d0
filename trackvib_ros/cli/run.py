"""``trackvib run``: the whole live suite in one process (mirrors launch/trackvib.launch.py).

The parameter file is checked against the pipeline's schema before rclpy reads it (an
unknown or invalid parameter: exit 2, naming it). Anything from ``--ros-args`` on is
handed to rclpy as it is (``--ros-args --log-level debug``, remappings, enclaves).
"""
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
    p.epilog = "Anything from --ros-args on is handed to rclpy (e.g. --ros-args --log-level debug)."
    p.set_defaults(func=run)


def run(args) -> int:
    from ..io.params import load_station_config
    from ..ros.suite import make_suite, run_process

    from ..ros.names import check_namespace

    check_namespace(args.namespace)
    if args.params:
        load_station_config(args.params)          # ConfigError: exit 2 naming the key

    def show(alert, station):
        print(f"ALERT [{station}] {alert.severity.name:7s} {alert.kind.value:16s} "
              f"{alert.source}: {alert.reason}", flush=True)

    extra = list(getattr(args, "ros_args", []))
    if extra and extra[0] == "--ros-args":
        extra = extra[1:]
    ros_args = ["--ros-args"] + (["--params-file", args.params] if args.params else []) + extra
    return run_process(lambda: make_suite(args.namespace, on_alert=show), "trackvib run",
                       [sys.argv[0], *ros_args], args.executor)
