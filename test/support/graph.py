"""Shared harness of the in-process ROS tests: nodes and a probe node in a fresh context
and one single-threaded executor (real rclpy), with the spin loops the tests need."""
import json
import subprocess
import sys
import time

import rclpy

from support.wait import LineReader, WaitTimeout
from trackvib_ros.ros.suite import OUTPUT_TOPICS, make_executor, make_suite, output_qos

#: the node name of each publisher helper (support.publish_*), for the start handshake
PUBLISHER_NODES = {"support.publish_passes": "pass_publisher",
                   "support.publish_imu": "imu_publisher",
                   "support.publish_blocks": "block_publisher"}


def params_args(tmp_path, cfg: dict) -> list:
    """rclpy init args applying ``cfg`` to every node (a parameter file in tmp_path)."""
    pfile = tmp_path / "params.yaml"
    pfile.write_text(json.dumps({"/**": {"ros__parameters": cfg}}))
    return ["t", "--ros-args", "--params-file", str(pfile)]


def start_publisher(args: list, env: dict, topic: str, probe, spin_once,
                    node_name: str | None = None, timeout_s: float = 120.0,
                    go_not_before: float = 0.0) -> subprocess.Popen:
    """Start the publisher helper ``python -m args...`` and hold it at its start handshake
    (support.child_publisher) until both sides matched: the helper saw a subscriber and
    ``probe`` (a node of the subscribing context, spun by ``spin_once()``) sees the
    helper's writer (node ``node_name``) on ``topic``; then, not before the monotonic time
    ``go_not_before`` (s), let it publish. The process's stdout lines are in ``proc.out``
    (a support.wait.LineReader)."""
    name = node_name or PUBLISHER_NODES[args[0]]
    proc = subprocess.Popen([sys.executable, "-m", *map(str, args)],
                            env={**env, "TRACKVIB_TEST_GO": "stdin"},
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    proc.out = LineReader(proc.stdout)

    def matched() -> bool:
        proc.out.text()
        return "matched" in proc.out.lines and any(
            i.node_name == name for i in probe.get_publishers_info_by_topic(topic))

    deadline = time.monotonic() + timeout_s
    while not matched() and proc.poll() is None and time.monotonic() < deadline:
        spin_once()
    if not matched():
        proc.kill()
        raise WaitTimeout(f"publisher {name} on {topic}: no match within {timeout_s:g} s "
                          f"(exit {proc.wait()}; stdout {proc.out.text(5)!r})")
    while time.monotonic() < go_not_before:
        spin_once()
    proc.stdin.write("go\n")
    proc.stdin.flush()
    return proc


def published(proc) -> int | None:
    """The count a publisher helper printed when every message was acknowledged (None
    before that)."""
    proc.out.text()
    for line in reversed(proc.out.lines):
        if line.startswith("published "):
            return int(line.split()[1])
    return None


class Graph:
    def __init__(self, args=("t",), probe: str = "probe", executor: str = "single"):
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx, args=list(args))
        self.nodes = []
        self.probe = rclpy.create_node(probe, context=self.ctx)
        self.ex = make_executor(executor, self.ctx)
        self.ex.add_node(self.probe)

    def add(self, *nodes):
        for n in nodes:
            self.nodes.append(n)
            self.ex.add_node(n)
        return nodes

    def collect(self, cls, topic: str, qos, transform=None) -> list:
        """A list that fills with the messages (or transform(message)) on ``topic``."""
        got = []
        self.probe.create_subscription(
            cls, topic, got.append if transform is None else lambda m: got.append(transform(m)),
            qos)
        return got

    def collect_outputs(self, namespace: str, names: dict[str, str]) -> dict[str, list]:
        """{key: list filling with the messages of suite output topic name} for
        ``names`` = {key: output name (ros.suite.OUTPUT_TOPICS)}."""
        return {key: self.collect(OUTPUT_TOPICS[name][0], f"{namespace}/{name}",
                                  output_qos(name)) for key, name in names.items()}

    def spin_for(self, seconds: float, step: float = 0.02) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=step)

    def spin_until(self, done, timeout_s: float, step: float = 0.02) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if done():
                return True
            self.ex.spin_once(timeout_sec=step)
        return done()

    def spin_while_running(self, proc, timeout_s: float = 60.0, extra_s: float = 0.5,
                           step: float = 0.01) -> int:
        """Spin until the child process ``proc`` exits, then ``extra_s`` more; its code."""
        self.spin_until(lambda: proc.poll() is not None, timeout_s, step)
        self.spin_for(extra_s, step)
        return proc.wait(timeout=10)

    def run_trackvib(self, args: list, env: dict, timeout_s: float = 30.0) -> int:
        """Run ``trackvib <args>`` as a child process, spinning this graph until it exits
        and 0.5 s more, then close the graph; the child's exit code."""
        proc = subprocess.Popen([sys.executable, "-m", "trackvib_ros.cli.main", *args], env=env)
        try:
            self.spin_while_running(proc, timeout_s, 0.5, 0.005)
        finally:
            proc.wait(timeout=10)
            self.close()
        return proc.returncode

    def start_publisher(self, args: list, env: dict, topic: str, node_name: str | None = None,
                        timeout_s: float = 120.0, go_not_before: float = 0.0
                        ) -> subprocess.Popen:
        """start_publisher with this graph's probe and executor."""
        return start_publisher(args, env, topic, self.probe,
                               lambda: self.ex.spin_once(timeout_sec=0.02), node_name, timeout_s,
                               go_not_before)

    def close(self) -> None:
        self.ex.shutdown()
        for n in [*self.nodes, self.probe]:
            n.destroy_node()
        self.ctx.try_shutdown()


def suite_graph(tmp_path, namespace: str, cfg: dict, probe: str = "probe",
                executor: str = "single") -> Graph:
    """The five suite nodes under ``namespace`` with ``cfg`` applied, and a probe."""
    g = Graph(params_args(tmp_path, cfg), probe, executor)
    g.add(*make_suite(namespace, context=g.ctx))
    return g
