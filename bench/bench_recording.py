"""Recording throughput of large acceleration blocks (205 KB: 32 ch x 1600 samples float32),
against writing the same pre-serialised messages with rosbags alone in the same run
(uncompressed, so that the writer and not zstd is measured).

Rows: trackvib's BagWriter alone (its per-chunk flush and time-bounded chunks included),
and the live recorder (another process publishes reliably as fast as DDS takes it; this
process subscribes with serialised callbacks and writes), each as MB/s and messages/s.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .harness import Row

ROOT = Path(__file__).resolve().parents[1]



def _raw_block() -> bytes:
    from trackvib_ros.core.blocks import Block, Channel, Location
    from trackvib_ros.io.messages import BLOCK_TYPE, block_to_rosbags
    from trackvib_ros.io.typestore import typestore

    ch = tuple(Channel(f"c{k}", Location.RAIL_FOOT) for k in range(32))
    x = np.random.default_rng(0).standard_normal((32, 1600)).astype(np.float32)
    return bytes(typestore().serialize_cdr(block_to_rosbags(Block("b", 0, 10**18, 16000.0, ch,
                                                                  x)), BLOCK_TYPE))


def _bare(path: Path, raw: bytes, n: int) -> float:
    from rosbags.rosbag2 import Writer

    from trackvib_ros.io.messages import BLOCK_TYPE
    from trackvib_ros.io.typestore import typestore

    t0 = time.perf_counter()
    w = Writer(path, version=9)
    w.open()
    c = w.add_connection("/b", BLOCK_TYPE, typestore=typestore())
    for k in range(n):
        w.write(c, 10**18 + k, raw)
    w.close()
    return time.perf_counter() - t0


def _ours(path: Path, raw: bytes, n: int) -> float:
    from trackvib_ros.io.bags import BagWriter
    from trackvib_ros.io.messages import BLOCK_TYPE

    t0 = time.perf_counter()
    with BagWriter(path, compression="none") as w:
        w.add_topic("/b", BLOCK_TYPE)
        for k in range(n):
            w.write("/b", 10**18 + k, raw)
    return time.perf_counter() - t0


def _live(path: Path, n: int) -> tuple[float, int]:
    import rclpy

    from trackvib_ros.ros.recorder import Recorder

    topic = "/bench/rec_blocks"
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, args=["bench"])
    node = rclpy.create_node("rec_bench", context=ctx)
    rec = Recorder(node, path, [topic], "none", depth=200)
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    proc = subprocess.Popen([sys.executable, "-m", "bench.publisher", topic, str(n), "32",
                             "1600", "0", "200"], env=os.environ, cwd=ROOT)
    first = last = None
    try:
        deadline = time.monotonic() + 120
        while rec.received < n and time.monotonic() < deadline and proc.poll() is None \
                and not (last and time.monotonic() - last > 2.0):   # the stream has ended
            if not rec.subscriptions:
                rec.discover()
            before = rec.received
            ex.spin_once(timeout_sec=0.05)
            if rec.received and first is None:
                first = time.monotonic()
            if rec.received != before:
                last = time.monotonic()
    finally:
        rec.close()
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
        proc.wait(timeout=60)
    got = rec.received
    # rate over messages 2..n (the first arrival starts the clock)
    return ((last - first) / max(1, got - 1) * got if got > 1 else float("nan")), got


def run(quick: bool) -> list[Row]:
    raw = _raw_block()
    mb = len(raw) / 1e6
    n = 300 if quick else 600
    tmp = Path(tempfile.mkdtemp())
    bare, ours = [], []
    try:
        # interleaved, each file deleted at once: the disk's write-back throttling (GBs of
        # dirty pages) must not favour whichever writer runs first
        for k in range(3):
            for fn, acc in ((_bare, bare), (_ours, ours)):
                acc.append(fn(tmp / f"{fn.__name__}{k}", raw, n))
                shutil.rmtree(tmp / f"{fn.__name__}{k}")
        bare, ours = min(bare), min(ours)
        n_live = 500 if quick else 2000
        live, got = _live(tmp / "live", n_live)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    base = n * mb / bare
    case = f"{n} blocks of {len(raw) / 1e3:.0f} KB, uncompressed"
    return [Row("recording", f"BagWriter alone, {case}", n * mb / ours, "MB/s",
                "bare rosbags Writer", base),
            Row("recording", f"BagWriter alone, {case}: messages", n / ours, "messages/s",
                "bare rosbags Writer", n / bare),
            Row("recording", f"live recorder (DDS from another process, publisher faster "
                f"than it takes, keep-last 200), {len(raw) / 1e3:.0f} KB blocks: {got} of {n_live} "
                "taken", got * mb / live, "MB/s", "bare rosbags Writer", base),
            Row("recording", "live recorder: messages", got / live, "messages/s",
                "bare rosbags Writer", n / bare)]
