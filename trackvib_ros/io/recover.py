"""Rebuild a bag whose writer died (SIGKILL, power loss): read every complete record of the
MCAP file(s) sequentially (no summary or footer needed) and write them to a new bag.

Schemas, channels (topic, type, offered QoS from the channel metadata) and messages are read
with the mcap library's StreamReader until the first incomplete or corrupt record; what
follows is lost (at most the writer's open chunk, see BagWriter). A chunk whose CRC-32 does
not match its records (bags written by trackvib carry chunk CRCs; a CRC of 0 means "not
computed", as rosbags writes) is skipped whole and reported, the chunks after it are read.
Types not in the trackvib typestore (ROS 2 Jazzy standard types + trackvib_msgs) are
skipped and counted.
"""
from __future__ import annotations

import io
import shutil
import tempfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2.metadata import parse_qos

from .bags import BagError, BagWriter, TopicError, bag_info, read_messages
from .typestore import typestore


def _mcap_files(src: Path) -> list[Path]:
    if src.is_file():
        return [src]
    if src.is_dir():
        files = sorted(p for p in src.rglob("*.mcap"))
        if files:
            return files
    raise BagError(f"{src}: no MCAP file to recover")


@dataclass
class ChunkIntegrity:
    """What the chunk CRCs of one MCAP file say: chunks read, those with a CRC, and the
    corrupt ones as (first byte, last byte, messages skipped)."""

    file: str
    chunks: int = 0
    with_crc: int = 0
    corrupt: list = field(default_factory=list)

    @property
    def text(self) -> str:
        if self.corrupt:
            where = ", ".join(f"bytes {a}-{b} ({n} messages)" for a, b, n in self.corrupt)
            return f"{len(self.corrupt)} of {self.chunks} chunks fail their CRC: {where}"
        if self.chunks and self.with_crc == self.chunks:
            return f"all {self.chunks} chunk CRCs verified"
        if self.with_crc:
            return (f"{self.with_crc} of {self.chunks} chunk CRCs verified; the others have "
                    "none")
        return ("no chunk CRCs (CRC 0: not computed by its writer), so damage inside a chunk "
                "cannot be detected" if self.chunks else "no chunks")


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "":
        return bytes(chunk.data)
    if chunk.compression == "zstd":
        import zstandard
        return zstandard.ZstdDecompressor().decompress(chunk.data,
                                                       max_output_size=chunk.uncompressed_size)
    if chunk.compression == "lz4":
        import lz4.frame
        return lz4.frame.decompress(chunk.data)
    raise ValueError(f"unknown chunk compression {chunk.compression!r}")


def _chunk_records(data: bytes) -> list:
    """The records inside a chunk (a chunk holds records, not a whole file: no footer, so
    the reader ends at EndOfFile)."""
    out = []
    try:
        for rec in StreamReader(io.BytesIO(data), skip_magic=True).records:
            out.append(rec)
    except EndOfFile:
        pass
    return out


def _records(f: Path, stop: list, integrity: ChunkIntegrity | None = None,
             open_chunks: bool = True):
    """Every complete record of the MCAP file ``f`` with chunks opened; a chunk failing its
    CRC is left out (and noted in ``integrity``); where reading stopped goes to ``stop``.
    ``open_chunks=False`` (the integrity check alone): chunks are decompressed and their
    CRC checked, but their records are parsed only to count the messages of a bad one."""
    with open(f, "rb") as fh:
        try:
            reader = StreamReader(fh, skip_magic=False, emit_chunks=True)
            start = fh.tell()
            for rec in reader.records:
                end = fh.tell()
                if not isinstance(rec, Chunk):
                    yield rec
                    start = end
                    continue
                if integrity is not None:
                    integrity.chunks += 1
                    integrity.with_crc += rec.uncompressed_crc != 0
                try:
                    data = _decompress(rec)
                    crc_ok = not rec.uncompressed_crc or zlib.crc32(data) == rec.uncompressed_crc
                    inner = _chunk_records(data) if open_chunks or not crc_ok else []
                except Exception:   # noqa: BLE001 - a chunk that does not decompress
                    if integrity is not None:
                        integrity.corrupt.append((start, end, "?"))
                    start = end
                    continue
                if not crc_ok:
                    if integrity is not None:
                        integrity.corrupt.append(
                            (start, end, sum(isinstance(r, Message) for r in inner)))
                    start = end
                    continue
                yield from inner
                start = end
        except Exception as exc:   # noqa: BLE001 - any decode failure ends the file
            stop.append(f"{type(exc).__name__}: {exc} at byte {fh.tell()}")


def _summary_definitions(f: Path) -> tuple[dict, dict]:
    """Schemas (id -> name) and channels of the file's summary section, which repeats them
    outside the chunks: a corrupt first chunk then does not take the definitions with it.
    ({}, {}) when the file has no readable summary (truncated)."""
    from mcap.reader import make_reader

    try:
        with open(f, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except Exception:   # noqa: BLE001 - no summary: the stream's own definitions serve
        return {}, {}
    if summary is None:
        return {}, {}
    return ({k: v.name for k, v in summary.schemas.items()}, dict(summary.channels))


def _messages(f: Path, stop: list, integrity: ChunkIntegrity | None = None):
    """(message type, channel record, message record) of every complete, intact message
    record of the MCAP file ``f``; where reading stopped is appended to ``stop``."""
    schemas, channels = _summary_definitions(f)
    for rec in _records(f, stop, integrity):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec.name
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            yield (schemas.get(ch.schema_id) if ch else None), ch, rec


def check_integrity(src: str | Path) -> list[ChunkIntegrity]:
    """The chunk CRC check of every MCAP file of ``src`` (reads and decompresses them)."""
    out = []
    for f in _mcap_files(Path(src)):
        report = ChunkIntegrity(str(f))
        for _ in _records(f, [], report, open_chunks=False):
            pass
        out.append(report)
    return out


def recover(src: str | Path, dst: str | Path, compression: str = "zstd") -> dict:
    """Recover ``src`` (a bag folder or .mcap) into the new bag ``dst``; returns a summary."""
    src, dst = Path(src), Path(dst)
    known = typestore().types
    summary = {"source": str(src), "output": str(dst), "files": [], "messages": 0,
               "skipped_types": {}}
    with BagWriter(dst, compression=compression) as out:
        for f in _mcap_files(src):
            n, stop = 0, []
            integrity = ChunkIntegrity(str(f))
            for msgtype, ch, rec in _messages(f, stop, integrity):
                if msgtype not in known:
                    key = str(msgtype)
                    summary["skipped_types"][key] = summary["skipped_types"].get(key, 0) + 1
                    continue
                qos = parse_qos(ch.metadata.get("offered_qos_profiles", "") or [])
                out.add_topic(ch.topic, msgtype, qos)
                out.write(ch.topic, rec.log_time, rec.data)
                n += 1
            summary["files"].append({"file": str(f), "messages": n,
                                     "stopped": stop[0] if stop else None,
                                     "size_bytes": f.stat().st_size,
                                     "corrupt_chunks": integrity.corrupt,
                                     "integrity": integrity.text})
            summary["messages"] += n
    if summary["messages"] == 0 and all(f["stopped"] for f in summary["files"]):
        shutil.rmtree(dst, ignore_errors=True)
        first = summary["files"][0]
        raise BagError(f"{first['file']}: no MCAP record could be read ({first['stopped']}): "
                       "not an MCAP file, or damaged from its start")
    return summary


def count_readable(src: str | Path) -> int:
    """Messages of known types in the complete records of the MCAP file(s) of ``src``,
    read as ``recover`` reads them, without writing anything (0 when none)."""
    known = typestore().types
    try:
        files = _mcap_files(Path(src))
    except BagError:
        return 0
    return sum(msgtype in known for f in files for msgtype, _, _ in _messages(f, []))


def _damage_note(summary: dict) -> str:
    parts = [f"{Path(f['file']).name} damaged at byte {_byte(f['stopped'])} of "
             f"{f['size_bytes']}" for f in summary["files"] if f["stopped"]]
    parts += [f"{Path(f['file']).name}: {f['integrity']}, skipped" for f in summary["files"]
              if f.get("corrupt_chunks")]
    return "; ".join(parts) + f": read the intact records ({summary['messages']} messages)"


def _byte(stopped: str) -> str:
    return stopped.rsplit("at byte ", 1)[-1] if "at byte " in stopped else "?"


def _is_mcap(path: Path) -> bool:
    return path.suffix == ".mcap" or (path.is_dir() and any(path.rglob("*.mcap")))


def read_messages_tolerant(path: str | Path, topics: list[str] | None = None,
                           notes: list[str] | None = None) -> Iterator[tuple]:
    """``read_messages``, but a damaged MCAP bag (truncated, a corrupt record) is read up to
    its last good record (the recover logic), with a note appended to ``notes`` saying where
    it is damaged; messages already yielded are not yielded again."""
    path = Path(path)
    k = 0
    error: BagError | None = None
    corrupt = False
    if _is_mcap(path):
        try:
            corrupt = any(r.corrupt for r in check_integrity(path))
        except BagError:
            corrupt = False
    if not corrupt:
        try:
            for m in read_messages(path, topics):
                k += 1
                yield m
            return
        except TopicError:
            raise
        except BagError as first:
            if not _is_mcap(path):
                raise
            error = first
    with tempfile.TemporaryDirectory(prefix="trackvib-recover-") as tmp:
        try:
            summary = recover(path, Path(tmp) / "bag")
        except BagError as exc:
            raise (error or exc) from None
        if notes is not None:
            notes.append(_damage_note(summary))
        for i, m in enumerate(read_messages(Path(tmp) / "bag", topics)):
            if i >= k:
                yield m


def bag_info_tolerant(path: str | Path) -> dict:
    """``bag_info``; for a damaged MCAP bag, the information of what can be read of it, with
    ``damaged`` saying where (the file's own index is then not trusted)."""
    try:
        return {**bag_info(path), "damaged": ""}
    except BagError as error:
        path = Path(path)
        if not path.exists() or not _is_mcap(path) or \
                (path.is_file() and path.stat().st_size == 0):
            raise
        with tempfile.TemporaryDirectory(prefix="trackvib-recover-") as tmp:
            try:
                summary = recover(path, Path(tmp) / "bag")
            except BagError:
                raise error from None
            info = bag_info(Path(tmp) / "bag")
        files = [f["file"] for f in summary["files"]]
        return {**info, "path": str(path), "files": files, "damaged": _damage_note(summary)}
