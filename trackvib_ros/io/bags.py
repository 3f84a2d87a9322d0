"""rosbag2-compatible bags (MCAP or sqlite3) through rosbags, with the trackvib typestore.

Reading takes a bag directory, a lone ``.mcap`` (no metadata.yaml needed) or a ``.db3``;
unreadable input raises BagError naming the file. Writing makes a rosbag2 directory
(metadata.yaml + MCAP, zstd-compressed chunks by default) that ros2 bag, rosbags and
Foxglove read, with the full message definitions embedded.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.serde import SerdeError
from rosbags.rosbag2.writer import CompressionFormat, CompressionMode

from ..core.blocks import Block
from ..core.errors import TrackvibError
from .messages import BLOCK_TYPE, block_from_msg, block_to_rosbags
from .typestore import typestore


class BagError(TrackvibError):
    """A bag that cannot be read or written; the message names the file."""


def read_messages(path: str | Path, topics: list[str] | None = None) -> Iterator[tuple]:
    """(topic, msgtype, log time ns, raw CDR bytes, connection) in log-time order.

    ROS 1 bags (``.bag``) are read too; their messages are converted to CDR. Errors name
    the file and how many messages were read before it (the position in the log).
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    ts = typestore()
    ros1 = path.is_file() and path.suffix == ".bag"
    k, last_t = 0, None
    try:
        with AnyReader([path], default_typestore=ts) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in topics]
            for conn, t, raw in reader.messages(connections=conns):
                if ros1:
                    raw = ts.ros1_to_cdr(raw, conn.msgtype)
                k, last_t = k + 1, t
                yield conn.topic, conn.msgtype, t, raw, conn
    except (AnyReaderError, OSError, ValueError, KeyError, SerdeError) as exc:
        where = f" after {k} messages (last log time {last_t} ns)" if k else ""
        raise _bag_error(path, exc, where) from None


def read_blocks(path: str | Path, topics: list[str] | None = None) -> Iterator[tuple[str, Block]]:
    """(topic, Block) for every trackvib AccelerationBlock in the bag."""
    ts = typestore()
    for topic, msgtype, _, raw, _ in read_messages(path, topics):
        if msgtype == BLOCK_TYPE:
            yield topic, block_from_msg(ts.deserialize_cdr(raw, msgtype))


class BagWriter:
    """Write serialised messages to a new rosbag2 bag directory (MCAP by default)."""

    def __init__(self, path: str | Path, storage: str = "mcap", compression: str = "zstd"):
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path}: exists already (a bag is never overwritten)")
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self._writer = Writer(self.path, version=9, storage_plugin=plugin)
        if compression == "zstd":
            self._writer.set_compression(CompressionMode.STORAGE if storage == "mcap"
                                         else CompressionMode.FILE, CompressionFormat.ZSTD)
        elif compression != "none":
            raise BagError(f"compression must be 'zstd' or 'none', got {compression!r}")
        self._writer.open()
        self._conns: dict[str, object] = {}
        self.count = 0

    def add_topic(self, topic: str, msgtype: str, qos=()) -> None:
        if topic not in self._conns:
            self._conns[topic] = self._writer.add_connection(
                topic, msgtype, typestore=typestore(), offered_qos_profiles=list(qos))

    def write(self, topic: str, timestamp_ns: int, raw: bytes) -> None:
        self._writer.write(self._conns[topic], int(timestamp_ns), raw)
        self.count += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_blocks(path: str | Path, topic: str, blocks, compression: str = "zstd") -> int:
    """Write core Blocks as AccelerationBlock messages (log time = block stamp)."""
    ts = typestore()
    with BagWriter(path, compression=compression) as w:
        w.add_topic(topic, BLOCK_TYPE)
        for b in blocks:
            w.write(topic, b.stamp_ns, bytes(ts.serialize_cdr(block_to_rosbags(b), BLOCK_TYPE)))
        return w.count


def bag_info(path: str | Path) -> dict:
    """What ``ros2 bag info`` shows: files, storage, duration, start/end, per-topic counts,
    types, serialization format and offered QoS. Raises BagError naming the file."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    if path.is_file() and path.stat().st_size == 0:
        raise BagError(f"{path}: empty file (0 bytes)")
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            counts: dict[int, int] = {}
            for conn in reader.connections:
                counts[conn.id] = int(conn.msgcount)
            topics = []
            for conn in reader.connections:
                ext = getattr(conn, "ext", None)
                topics.append({"topic": conn.topic, "type": conn.msgtype,
                               "count": counts[conn.id],
                               "serialization_format": getattr(ext, "serialization_format", "cdr"),
                               "offered_qos_profiles": _qos_text(getattr(ext,
                                                                         "offered_qos_profiles", ""))})
            start, end = reader.start_time, reader.end_time
        files = [str(f) for f in (sorted(path.glob("*.mcap")) + sorted(path.glob("*.db3"))
                                  if path.is_dir() else [path])]
        storage = "mcap" if any(f.endswith(".mcap") for f in files) else "sqlite3"
    except (AnyReaderError, OSError, ValueError, KeyError) as exc:
        raise _bag_error(path, exc) from None
    total = sum(t["count"] for t in topics)
    empty = total == 0
    return {"path": str(path), "files": files, "storage": storage,
            "messages": total, "topics": sorted(topics, key=lambda t: t["topic"]),
            "start_ns": None if empty else int(start), "end_ns": None if empty else int(end),
            "duration_s": 0.0 if empty else (int(end) - int(start)) * 1e-9}


def _bag_error(path: Path, exc: Exception, where: str = "") -> BagError:
    """BagError naming the file, the position reached and, for a file, its size in bytes
    (a truncated MCAP fails at its end: the offset is the file size)."""
    size = f" [file of {path.stat().st_size} bytes]" if path.is_file() else ""
    return BagError(f"{path}: {exc}{where}{size}")


def _qos_text(qos) -> str:
    if isinstance(qos, str):
        return qos
    return "; ".join(str(q) for q in qos) if qos else ""
