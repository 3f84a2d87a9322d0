"""Rebuild a bag whose writer died (SIGKILL, power loss): read every complete record of the
MCAP file(s) sequentially (no summary or footer needed) and write them to a new bag.

Schemas, channels (topic, type, offered QoS from the channel metadata) and messages are read
with the mcap library's StreamReader until the first incomplete or corrupt record; what
follows is lost (at most the writer's open chunk, see BagWriter). Types not in the trackvib
typestore (ROS 2 Jazzy standard types + trackvib_msgs) are skipped and counted.
"""
from __future__ import annotations

from pathlib import Path

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2.metadata import parse_qos

from .bags import BagError, BagWriter
from .typestore import typestore


def _mcap_files(src: Path) -> list[Path]:
    if src.is_file():
        return [src]
    if src.is_dir():
        files = sorted(p for p in src.rglob("*.mcap"))
        if files:
            return files
    raise BagError(f"{src}: no MCAP file to recover")


def recover(src: str | Path, dst: str | Path, compression: str = "zstd") -> dict:
    """Recover ``src`` (a bag folder or .mcap) into the new bag ``dst``; returns a summary."""
    src, dst = Path(src), Path(dst)
    known = typestore().types
    summary = {"source": str(src), "output": str(dst), "files": [], "messages": 0,
               "skipped_types": {}}
    with BagWriter(dst, compression=compression) as out:
        for f in _mcap_files(src):
            schemas, channels, n, stop = {}, {}, 0, None
            with open(f, "rb") as fh:
                try:
                    for rec in StreamReader(fh, skip_magic=False).records:
                        if isinstance(rec, Schema):
                            schemas[rec.id] = rec.name
                        elif isinstance(rec, Channel):
                            channels[rec.id] = rec
                        elif isinstance(rec, Message):
                            ch = channels.get(rec.channel_id)
                            msgtype = schemas.get(ch.schema_id) if ch else None
                            if msgtype not in known:
                                key = str(msgtype)
                                summary["skipped_types"][key] = \
                                    summary["skipped_types"].get(key, 0) + 1
                                continue
                            qos = parse_qos(ch.metadata.get("offered_qos_profiles", "") or [])
                            out.add_topic(ch.topic, msgtype, qos)
                            out.write(ch.topic, rec.log_time, rec.data)
                            n += 1
                except Exception as exc:   # noqa: BLE001 - any decode failure ends the file
                    stop = f"{type(exc).__name__}: {exc} at byte {fh.tell()}"
            summary["files"].append({"file": str(f), "messages": n, "stopped": stop,
                                     "size_bytes": f.stat().st_size})
            summary["messages"] += n
    return summary
