"""Streaming replay: memory does not grow with the bag. A 300 MB bag played for a fraction
of a second stays within a bound far below its size (it read the whole bag into memory
before: 791 MB to publish 6 messages of a 628 MB bag)."""
import subprocess
import sys

import numpy as np
import pytest

from trackvib_ros.core.blocks import Block, Channel, Location
from trackvib_ros.io.bags import write_blocks

pytest.importorskip("rclpy")

MEASURE = """
import resource, subprocess, sys
r = subprocess.run(sys.argv[1:], capture_output=True, text=True)
print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, r.stdout.strip(),
      r.stderr.strip()[-300:])
"""
BOUND_MB = 250


@pytest.mark.slow
def test_replay_of_a_large_bag_stays_small(tmp_path, child_env):
    n, fs = 65536, 65536.0
    ch = tuple(Channel(f"c{i}", Location.RAIL_FOOT) for i in range(4))
    x = np.random.default_rng(0).normal(size=(4, n)).astype(np.float32)
    bag = tmp_path / "big"
    write_blocks(bag, "/big/accel", (Block("big", k, 10**18 + k * 10**9, fs, ch, x)
                                     for k in range(300)), compression="none")
    size_mb = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
    assert size_mb > 300
    out = subprocess.run([sys.executable, "-c", MEASURE, sys.executable, "-m",
                          "trackvib_ros.cli.main", "replay", str(bag), "--playback-until",
                          "2.5", "--rate", "100"], capture_output=True, text=True,
                         timeout=300, env=child_env)
    rc, rss_kb, *rest = out.stdout.split(maxsplit=2)
    assert rc == "0", out.stdout + out.stderr
    assert "published 3 messages" in rest[0]
    assert int(rss_kb) / 1024 < BOUND_MB, f"{int(rss_kb) / 1024:.0f} MB for a {size_mb:.0f} MB bag"
