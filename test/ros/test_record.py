"""`trackvib record` of a live topic: every block back from the bag (rosbags and the mcap
library) equal to what was published, schemas and offered QoS embedded; SIGINT closes it."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
from mcap.reader import make_reader  # noqa: E402

from trackvib_ros.io.bags import read_blocks, read_messages  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
from publish_blocks import make_blocks  # noqa: E402

HELPER = Path(__file__).parent / "helpers" / "publish_blocks.py"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_record_a_live_topic(tmp_path, child_env, sig):
    out = tmp_path / "rec"
    topic = f"/test/rec_{int(sig)}"
    rec = subprocess.Popen([sys.executable, "-m", "trackvib_ros.cli.main", "record", "-o",
                            str(out), "--topics", topic], env=child_env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)
    pub = subprocess.run([sys.executable, str(HELPER), topic, "20", "4", "4096", "3", "2"],
                         env=child_env, timeout=90)
    assert pub.returncode == 0
    rec.send_signal(sig)
    stdout, stderr = rec.communicate(timeout=30)
    assert rec.returncode == 0, stderr
    assert "recorded 20 messages" in stdout
    got = [b for _, b in read_blocks(out)]
    want = make_blocks(20, 4, 4096, 3)
    assert len(got) == 20 and all(g == w for g, w in zip(got, want))
    mcap_file = next(out.glob("*.mcap"))
    with open(mcap_file, "rb") as f:
        summary = make_reader(f).get_summary()
    schema = next(iter(summary.schemas.values()))
    assert schema.encoding == "ros2msg" and "MSG: trackvib_msgs/ChannelInfo" in schema.data.decode()
    chan = next(iter(summary.channels.values()))
    assert chan.message_encoding == "cdr" and "offered_qos_profiles" in chan.metadata
    assert "reliability: 1" in chan.metadata["offered_qos_profiles"] or \
        "reliable" in chan.metadata["offered_qos_profiles"].lower()
    assert summary.statistics.message_count == 20
    assert (out / "metadata.yaml").is_file()
    assert len(list(read_messages(mcap_file))) == 20   # the lone file reads too
