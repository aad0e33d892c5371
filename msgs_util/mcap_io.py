"""MCAP recording and reading in rosbag2's conventions, without ROS.

Files written by ``McapRecorder`` follow what rosbag2 Jazzy's MCAP storage
plugin writes, so ``ros2 bag info/play``, Foxglove and ``rosbags`` read them:

* header profile ``ros2``; one schema per type, named ``pkg/msg/Type``,
  encoding ``ros2msg``, data = the complete definition (``msg_defs.full_text``);
* one channel per topic, message encoding ``cdr``, metadata
  ``offered_qos_profiles`` (a YAML string, QoS enums as strings as in bag
  version 9) and ``topic_type_hash`` (RIHS01);
* messages with ``log_time`` (receive time) and ``publish_time`` in ns since
  the epoch and a per-channel sequence number;
* chunked (default 256 KiB, uncompressed, chunk CRCs on), with a message index
  per chunk; a ``rosbag2`` metadata record with ``serialized_metadata`` (bag
  metadata version 9) and the summary (statistics, indexes) are written on close.

Crash safety: every finished chunk is flushed to the file at once, and the
chunk in progress is closed at least every ``flush_every_s`` seconds, so after
``kill -9`` at most the last ``chunk_size`` bytes / ``flush_every_s`` seconds
are lost.  ``read_messages`` reads a file without summary (or cut in the
middle of a record) by scanning it record by record and stops cleanly at the
first incomplete or corrupt record.
"""
from __future__ import annotations

import io
import os
import struct
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple

import numpy as np

from . import msg_defs
from .packing import (
    MSG_TYPE, VIBRATION_TOPIC, Chunk, MessageError, StreamChecker,
    chunk_from_cdr, chunk_to_cdr, decode_float64_multiarray_cdr, unpack_chunk,
)

__all__ = [
    "McapError", "McapRecorder", "RecordedMessage", "RawMessage", "ScanInfo",
    "qos_profile_yaml", "read_raw", "read_messages", "read_chunks", "load_stream",
    "scan", "bag_info", "bench_record", "write_metadata_yaml", "recover", "LIVE_FS", "LIVE_CHUNK",
]

MCAP_MAGIC = b"\x89MCAP0\r\n"
LIBRARY = "rotor_hht msgs_util (python mcap)"
LIVE_FS = 5270.4            # samples/s of one rotor
LIVE_CHUNK = 90             # samples per vibration message
_INFINITE = (9223372036, 854775807)    # RMW_DURATION_INFINITE as rosbag2 writes it


class McapError(ValueError):
    """A recording that cannot be used: names the file and what is wrong."""


# --------------------------------------------------------------------------- QoS YAML

def qos_profile_yaml(reliability: str = "reliable", durability: str = "volatile",
                     history: str = "keep_last", depth: int = 10,
                     liveliness: str = "automatic") -> str:
    """One offered QoS profile in the YAML form rosbag2 (yaml-cpp) writes to ``offered_qos_profiles``."""
    for name, val, allowed in (("reliability", reliability, ("reliable", "best_effort", "system_default")),
                               ("durability", durability, ("volatile", "transient_local", "system_default")),
                               ("history", history, ("keep_last", "keep_all", "system_default", "unknown")),
                               ("liveliness", liveliness, ("automatic", "manual_by_topic", "system_default"))):
        if val not in allowed:
            raise ValueError(f"QoS {name}={val!r}; allowed: {', '.join(allowed)}")
    s, ns = _INFINITE
    inf = f"\n    sec: {s}\n    nsec: {ns}"
    return (f"- history: {history}\n  depth: {int(depth)}\n  reliability: {reliability}\n"
            f"  durability: {durability}\n  deadline:{inf}\n  lifespan:{inf}\n"
            f"  liveliness: {liveliness}\n  liveliness_lease_duration:{inf}\n"
            f"  avoid_ros_namespace_conventions: false")


# --------------------------------------------------------------------------- writing

class _TrackedFile:
    """A write-only stream that counts bytes (mcap's Writer calls write/tell/flush)."""

    def __init__(self, fh):
        self._fh = fh
        self.pos = 0

    def write(self, b) -> int:
        n = self._fh.write(b)
        self.pos += len(b)
        return n

    def tell(self) -> int:
        return self.pos

    def flush(self):
        self._fh.flush()

    def seekable(self) -> bool:
        return False


@dataclass
class _Topic:
    name: str
    type_name: str
    channel_id: int
    qos: str
    type_hash: str
    encoder: Any = None
    count: int = 0
    seq: int = 0


class McapRecorder:
    """Write a rosbag2-compatible MCAP file.

    >>> with McapRecorder("run.mcap") as rec:
    ...     rec.add("/rotor/vibration", "std_msgs/msg/Float64MultiArray", pack_chunk(c), t_ns)
    ...     rec.add_raw("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", cdr, t_ns)

    Thread-safe.  ``compression``: "none" (default, like rosbag2), "zstd" or "lz4".
    ``fsync=True`` also fsyncs after every flush (power-loss safety, slower).
    """

    def __init__(self, path, chunk_size: int = 256 * 1024, flush_every_s: float | None = 1.0,
                 compression: str = "none", fsync: bool = False, ros_distro: str = "jazzy"):
        from mcap.writer import CompressionType, Writer

        comp = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
        if compression not in comp:
            raise ValueError(f"compression={compression!r}; allowed: none, zstd, lz4")
        if chunk_size < 1024:
            raise ValueError(f"chunk_size={chunk_size}; allowed: >= 1024 bytes")
        self.path = Path(path)
        self.chunk_size = int(chunk_size)
        self.flush_every_s = flush_every_s
        self.compression = compression
        self.fsync = fsync
        self.ros_distro = ros_distro
        self._lock = threading.RLock()
        try:
            self._fh = open(self.path, "wb")
        except OSError as exc:
            raise McapError(f"{self.path}: cannot create the recording: {exc.strerror}") from None
        self._out = _TrackedFile(self._fh)
        self._w = Writer(self._out, chunk_size=self.chunk_size, compression=comp[compression],
                         enable_crcs=True)
        self._w.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._t_first: int | None = None
        self._t_last: int | None = None
        self._n = 0
        self._flushed_pos = -1
        self._durable = 0
        self._last_flush = time.monotonic()
        self._closed = False
        self._sync()

    # -- registration
    def register_topic(self, topic: str, type_name: str, qos_profiles: str | None = None,
                       schema_text: str | None = None) -> int:
        """Declare a topic (done automatically by the first add); returns the channel id.

        ``schema_text`` is needed only for a type not embedded in ``msg_defs``.
        """
        with self._lock:
            self._check_open()
            tname = msg_defs.normalize_type(type_name)
            t = self._topics.get(topic)
            if t is not None:
                if t.type_name != tname:
                    raise McapError(f"{self.path}: topic {topic!r} already recorded as {t.type_name}, "
                                    f"cannot add {tname}")
                return t.channel_id
            if tname not in self._schemas:
                if schema_text is None:
                    try:
                        schema_text = msg_defs.full_text(tname)
                    except KeyError as exc:
                        raise McapError(f"{self.path}: no message definition for {tname}: {exc.args[0]}; "
                                        "pass schema_text=") from None
                self._schemas[tname] = self._w.register_schema(tname, "ros2msg", schema_text.encode())
            th = msg_defs.type_hash(tname)
            qos = qos_profiles if qos_profiles is not None else qos_profile_yaml()
            cid = self._w.register_channel(topic, "cdr", self._schemas[tname],
                                           {"offered_qos_profiles": qos, "topic_type_hash": th})
            self._topics[topic] = _Topic(topic, tname, cid, qos, th)
            if self._out.pos != self._flushed_pos:       # registering closed a chunk
                self._sync()
            return cid

    # -- writing
    def add_raw(self, topic: str, type_name: str, cdr_bytes: bytes, log_time_ns: int,
                publish_time_ns: int | None = None, sequence: int | None = None) -> None:
        """Write already serialized CDR bytes (e.g. from an rclpy ``raw=True`` subscription) as is."""
        with self._lock:
            self.register_topic(topic, type_name)
            self._write(self._topics[topic], bytes(cdr_bytes), log_time_ns, publish_time_ns, sequence)

    def add(self, topic: str, type_name: str, msg: Any, log_time_ns: int,
            publish_time_ns: int | None = None, sequence: int | None = None) -> None:
        """Encode *msg* (a dict of fields, an attribute object, or a ``Chunk``) to CDR and write it.

        Float64MultiArray messages (and Chunks) take a numpy fast path; other
        types are encoded by mcap_ros2 from the schema text (fields looked up by
        name; byte/char fields take ints).  For rclpy message objects prefer
        ``add_raw(topic, type, rclpy.serialization.serialize_message(msg), t)``.
        """
        with self._lock:
            self.register_topic(topic, type_name)
            t = self._topics[topic]
            if isinstance(msg, Chunk):
                if t.type_name != MSG_TYPE:
                    raise McapError(f"{self.path}: a Chunk can only go to a {MSG_TYPE} topic, "
                                    f"{topic!r} is {t.type_name}")
                data = chunk_to_cdr(msg)
            elif t.type_name == MSG_TYPE and _looks_like_chunk_msg(msg):
                data = chunk_to_cdr(unpack_chunk(msg))
            else:
                if t.encoder is None:
                    from mcap_ros2._dynamic import serialize_dynamic
                    text = self._schema_text(t.type_name)
                    t.encoder = serialize_dynamic(t.type_name, text)[t.type_name]
                try:
                    data = t.encoder(msg)
                except Exception as exc:
                    raise McapError(f"{self.path}: cannot encode the message for {topic!r} as {t.type_name}: "
                                    f"{type(exc).__name__}: {exc} (fields are looked up by name; byte/char "
                                    "fields take ints here; or serialize yourself and use add_raw)") from None
            self._write(t, data, log_time_ns, publish_time_ns, sequence)

    def add_chunk(self, topic: str, chunk: Chunk, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Shorthand for ``add(topic, MSG_TYPE, chunk, ...)``."""
        self.add(topic, MSG_TYPE, chunk, log_time_ns, publish_time_ns)

    def _schema_text(self, tname: str) -> str:
        try:
            return msg_defs.full_text(tname)
        except KeyError:
            raise McapError(f"{self.path}: cannot encode {tname} (no embedded definition); use add_raw") from None

    def _write(self, t: _Topic, data: bytes, log_ns: int, pub_ns: int | None, seq: int | None):
        self._check_open()
        log_ns = int(log_ns)
        if log_ns < 0:
            raise McapError(f"{self.path}: log_time_ns={log_ns}; allowed: >= 0 ns since the epoch")
        pub = log_ns if pub_ns is None else int(pub_ns)
        t.seq = t.seq + 1 if seq is None else int(seq)
        self._w.add_message(t.channel_id, log_ns, data, pub, t.seq & 0xFFFFFFFF)
        t.count += 1
        self._n += 1
        self._t_first = log_ns if self._t_first is None else min(self._t_first, log_ns)
        self._t_last = log_ns if self._t_last is None else max(self._t_last, log_ns)
        if self._out.pos != self._flushed_pos:          # a chunk was completed: put it on disk now
            self._sync()
        elif self.flush_every_s is not None and time.monotonic() - self._last_flush >= self.flush_every_s:
            self.flush()

    def _sync(self):
        self._fh.flush()
        if self.fsync:
            os.fsync(self._fh.fileno())
        self._flushed_pos = self._out.pos
        self._durable = self._n          # every message so far is inside a finished, flushed chunk
        self._last_flush = time.monotonic()

    def flush(self) -> None:
        """Close the chunk in progress and flush it to the file."""
        with self._lock:
            if self._closed:
                return
            self._w.flush()
            self._sync()

    def _check_open(self):
        if self._closed:
            raise McapError(f"{self.path}: recorder already closed")

    # -- closing
    @property
    def message_count(self) -> int:
        """Messages added so far."""
        return self._n

    @property
    def durable_count(self) -> int:
        """Messages already handed to the OS in complete chunks (they survive ``kill -9``)."""
        return self._durable

    def topic_counts(self) -> dict[str, int]:
        return {k: t.count for k, t in self._topics.items()}

    def _bag_metadata_yaml(self) -> str:
        import yaml

        topics = [(t.name, t.type_name, t.qos, t.type_hash, t.count) for t in self._topics.values()]
        meta = _bag_metadata(topics, self._n, self._t_first, self._t_last, self.path.name, self.ros_distro)
        return yaml.safe_dump(meta, default_flow_style=False, sort_keys=False)

    def close(self) -> None:
        """Write the rosbag2 metadata record and the summary, and close the file."""
        with self._lock:
            if self._closed:
                return
            try:
                self._w.add_metadata("rosbag2", {"serialized_metadata": self._bag_metadata_yaml()})
                self._w.finish()
                self._sync()
            finally:
                self._closed = True
                self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _bag_metadata(topics, n: int, t_first: int | None, t_last: int | None, file_name: str,
                  ros_distro: str) -> dict:
    """rosbag2 BagMetadata (version 9) as a dict; topics: (name, type, qos_yaml, hash, count)."""
    import yaml

    start = t_first or 0
    dur = (t_last - t_first) if n and t_first is not None and t_last is not None else 0
    return {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": dur},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": n,
        "topics_with_message_count": [
            {"topic_metadata": {"name": name, "type": typ, "serialization_format": "cdr",
                                "offered_qos_profiles": (yaml.safe_load(qos) if qos else None) or [],
                                "type_description_hash": th},
             "message_count": count}
            for name, typ, qos, th, count in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": dur}, "message_count": n}],
        "custom_data": {},
        "ros_distro": ros_distro,
    }


def write_metadata_yaml(path) -> Path:
    """Write a rosbag2 ``metadata.yaml`` next to an MCAP file, making its directory a rosbag2 bag
    (for tools that want a bag directory).  Rebuilt from a scan, so it also works for a truncated file.
    """
    import yaml

    info = ScanInfo(str(path))
    counts: dict[str, int] = {}
    t0 = t1 = None
    n = 0
    for raw in read_raw(path, info=info):
        n += 1
        counts[raw.topic] = counts.get(raw.topic, 0) + 1
        t0 = raw.log_time_ns if t0 is None else min(t0, raw.log_time_ns)
        t1 = raw.log_time_ns if t1 is None else max(t1, raw.log_time_ns)
    p = Path(info.path)
    topics = [(name, ch["type"], ch["metadata"].get("offered_qos_profiles", ""),
               ch["metadata"].get("topic_type_hash", ""), counts.get(name, 0))
              for name, ch in info.channels.items()]
    distro = _metadata_distro(info.metadata) or "jazzy"
    meta = _bag_metadata(topics, n, t0, t1, p.name, distro)
    out = p.parent / "metadata.yaml"
    tmp = out.with_suffix(".yaml.tmp")
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": meta}, default_flow_style=False,
                                  sort_keys=False), encoding="utf-8")
    tmp.replace(out)
    return out


def recover(src, dst) -> ScanInfo:
    """Copy every complete message of *src* (e.g. a recording cut by ``kill -9``) into a new,
    properly closed file *dst* (schemas, QoS metadata, times and sequence numbers kept), so that
    tools needing a summary/footer (rosbags, ros2 bag) read it.  Returns the scan of *src*.
    """
    info = ScanInfo(str(src))
    if Path(src).resolve() == Path(dst).resolve():
        raise McapError(f"{src}: recover needs a different output file")
    with McapRecorder(dst) as rec:
        for raw in read_raw(src, info=info):
            if raw.topic not in rec._topics:
                ch = info.channels.get(raw.topic, {})
                rec.register_topic(raw.topic, raw.type_name, ch.get("metadata", {}).get("offered_qos_profiles"),
                                   schema_text=raw.schema_data.decode() if raw.schema_data else None)
            rec.add_raw(raw.topic, raw.type_name, raw.data, raw.log_time_ns, raw.publish_time_ns, raw.sequence)
    return info


def _looks_like_chunk_msg(msg: Any) -> bool:
    layout = msg.get("layout") if isinstance(msg, dict) else getattr(msg, "layout", None)
    if layout is None:
        return False
    dims = layout.get("dim") if isinstance(layout, dict) else getattr(layout, "dim", None)
    try:
        d0 = dims[0]
        label = d0.get("label") if isinstance(d0, dict) else getattr(d0, "label", "")
    except (TypeError, IndexError, KeyError):
        return False
    return isinstance(label, str) and label.startswith("sample;")


# --------------------------------------------------------------------------- reading

class RawMessage(NamedTuple):
    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes
    schema_encoding: str
    message_encoding: str
    schema_data: bytes


class RecordedMessage(NamedTuple):
    topic: str
    type_name: str
    log_time_ns: int
    msg: Any


@dataclass
class ScanInfo:
    """What a record-by-record scan found (filled while ``read_raw`` iterates)."""

    path: str
    profile: str = ""
    library: str = ""
    complete: bool = False          # footer and end magic reached
    has_summary: bool = False
    truncated: bool = False         # stopped at an incomplete / corrupt record
    stop_reason: str = ""
    chunks: int = 0
    bytes_read: int = 0
    metadata: dict = field(default_factory=dict)      # MCAP metadata records by name
    channels: dict = field(default_factory=dict)      # topic -> {"type", "encoding", "metadata"}


def _open_checked(path) -> tuple[Path, Any]:
    p = Path(path)
    if not p.exists():
        raise McapError(f"{p}: no such file")
    if p.is_dir():
        mc = sorted(p.glob("*.mcap"))
        if len(mc) == 1:
            p = mc[0]
        else:
            raise McapError(f"{p}: is a directory" + (f" with {len(mc)} .mcap files" if mc else " without .mcap file"))
    fh = open(p, "rb", buffering=1 << 20)
    magic = fh.read(8)
    if magic != MCAP_MAGIC:
        fh.close()
        what = "empty file" if not magic else f"starts with {magic[:8]!r}"
        raise McapError(f"{p}: not an MCAP file ({what}; expected magic {MCAP_MAGIC!r})")
    return p, fh


def read_raw(path, topics: Iterable[str] | str | None = None, info: ScanInfo | None = None,
             validate_crcs: bool = True) -> Iterator[RawMessage]:
    """Yield every message (undecoded) in file order; robust to truncated files.

    The file is scanned record by record (no summary needed).  A record cut
    by the end of the file, or a chunk whose CRC does not match, ends the scan
    cleanly; ``info.truncated`` then says so.
    """
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Chunk as McapChunk, Header, Message, Metadata, Schema
    from mcap.stream_reader import breakup_chunk

    p, fh = _open_checked(path)
    if isinstance(topics, str):
        topics = [topics]
    want = None if topics is None else set(topics)
    info = info if info is not None else ScanInfo(str(p))
    info.path = str(p)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}

    def handle(rec) -> Iterator[RawMessage]:
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
            sc = schemas.get(rec.schema_id)
            info.channels[rec.topic] = {"type": sc.name if sc else "", "encoding": rec.message_encoding,
                                        "metadata": dict(rec.metadata)}
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is None:
                raise McapError(f"{p}: message on unknown channel id {rec.channel_id}")
            if want is not None and ch.topic not in want:
                return
            sc = schemas.get(ch.schema_id)
            yield RawMessage(ch.topic, sc.name if sc else "", rec.log_time, rec.publish_time, rec.sequence,
                             rec.data, sc.encoding if sc else "", ch.message_encoding,
                             sc.data if sc else b"")

    reader = fh
    hdr = struct.Struct("<BQ")
    pos = 8
    try:
        while True:
            head = reader.read(9)
            if len(head) == 0:
                info.truncated, info.stop_reason = True, "end of file before footer (no summary)"
                break
            if len(head) < 9:
                info.truncated, info.stop_reason = True, f"record header cut at byte {pos}"
                break
            op, length = hdr.unpack(head)
            if op == Opcode.FOOTER:
                info.complete = True
                body = reader.read(length)
                tail = reader.read(8)
                if len(body) == length and len(body) >= 8 and struct.unpack_from("<Q", body)[0]:
                    info.has_summary = True
                if tail != MCAP_MAGIC:
                    info.complete, info.truncated = False, True
                    info.stop_reason = "footer without end magic"
                break
            if length > (1 << 34):
                info.truncated, info.stop_reason = True, f"implausible record length {length} at byte {pos}"
                break
            body = reader.read(length)
            if len(body) < length:
                info.truncated = True
                info.stop_reason = f"{_opname(op)} record cut at byte {pos} ({len(body)} of {length} bytes)"
                break
            pos += 9 + length
            info.bytes_read = pos
            stream = ReadDataStream(io.BytesIO(body))
            if op == Opcode.HEADER:
                h = Header.read(stream)
                info.profile, info.library = h.profile, h.library
            elif op == Opcode.SCHEMA:
                yield from handle(Schema.read(stream))
            elif op == Opcode.CHANNEL:
                yield from handle(Channel.read(stream))
            elif op == Opcode.MESSAGE:
                yield from handle(Message.read(stream, length))
            elif op == Opcode.CHUNK:
                ch = McapChunk.read(stream)
                try:
                    recs = breakup_chunk(ch, validate_crc=validate_crcs)
                except Exception as exc:          # CRC mismatch / corrupt compressed data
                    info.truncated, info.stop_reason = True, f"corrupt chunk at byte {pos - 9 - length}: {exc}"
                    break
                info.chunks += 1
                for r in recs:
                    yield from handle(r)
            elif op == Opcode.METADATA:
                m = Metadata.read(stream)
                info.metadata[m.name] = dict(m.metadata)
            elif op == Opcode.DATA_END:
                info.has_summary = False         # set again by the footer
            # indexes, statistics, attachments ...: skipped
    finally:
        fh.close()


def _opname(op: int) -> str:
    from mcap.opcode import Opcode
    try:
        return Opcode(op).name
    except ValueError:
        return f"opcode 0x{op:02x}"


_DECODERS: dict[tuple[str, bytes], Any] = {}


def _decoder(type_name: str, schema_data: bytes):
    key = (type_name, schema_data)
    dec = _DECODERS.get(key)
    if dec is None:
        if type_name == MSG_TYPE:
            dec = decode_float64_multiarray_cdr
        else:
            from mcap_ros2._dynamic import generate_dynamic
            dec = generate_dynamic(type_name, schema_data.decode())[type_name]
        _DECODERS[key] = dec
    return dec


def read_messages(path, topics: Iterable[str] | str | None = None,
                  info: ScanInfo | None = None) -> Iterator[RecordedMessage]:
    """Yield ``(topic, type_name, log_time_ns, decoded message)`` in file order.

    Messages are decoded from the schema stored in the file (mcap_ros2); a
    Float64MultiArray is decoded by a numpy fast path (same attribute layout,
    ``data`` is a read-only numpy array).  Works on truncated files (see ``read_raw``).
    """
    for raw in read_raw(path, topics, info):
        if raw.message_encoding != "cdr" or raw.schema_encoding != "ros2msg":
            raise McapError(f"{path}: topic {raw.topic!r} has message encoding {raw.message_encoding!r}, "
                            f"schema encoding {raw.schema_encoding!r}; only cdr / ros2msg are supported")
        try:
            msg = _decoder(raw.type_name, raw.schema_data)(raw.data)
        except Exception as exc:
            raise McapError(f"{path}: cannot decode a {raw.type_name} message on {raw.topic!r} "
                            f"at log time {raw.log_time_ns}: {exc}") from None
        yield RecordedMessage(raw.topic, raw.type_name, raw.log_time_ns, msg)


def read_chunks(path, topic: str = VIBRATION_TOPIC, info: ScanInfo | None = None) -> list[Chunk]:
    """All chunks recorded on *topic*, in file order (``unpack_chunk`` of each message)."""
    p = Path(path)
    out: list[Chunk] = []
    seen_types: dict[str, str] = {}
    info = info if info is not None else ScanInfo(str(p))
    for raw in read_raw(p, None, info):
        seen_types.setdefault(raw.topic, raw.type_name)
        if raw.topic != topic:
            continue
        if raw.type_name != MSG_TYPE:
            raise McapError(f"{p}: topic {topic!r} has type {raw.type_name}, expected {MSG_TYPE}")
        try:
            out.append(chunk_from_cdr(raw.data))
        except MessageError as exc:
            raise McapError(f"{p}: message {len(out)} on {topic!r} (log time {raw.log_time_ns}): {exc}") from None
    if topic not in seen_types:
        have = ", ".join(f"{k} ({v})" for k, v in sorted(seen_types.items())) or "no messages at all"
        raise McapError(f"{p}: no messages on topic {topic!r}; the file has: {have}")
    return out


def load_stream(path, topic: str = VIBRATION_TOPIC) -> dict:
    """Concatenate the chunks of *topic* into one array per channel, plus a gap report.

    Returns ``{"data": {"sample_index": int64[...], "time": ..., <channel>: ...},
    "units": {name: unit}, "fs": float (of the last chunk), "fs_values": [...],
    "report": StreamChecker.report(), "events": [StreamEvent...], "truncated": bool,
    "chunks": int}``.  Samples are sorted by index; duplicates keep the first copy.
    """
    info = ScanInfo(str(path))
    chunks = read_chunks(path, topic, info)
    chk = StreamChecker()
    for c in chunks:
        chk.feed(c)
    first = chunks[0]
    names = first.channels
    same = all(c.channels == names for c in chunks)
    if not same:
        raise McapError(f"{info.path}: channels of {topic!r} change during the recording "
                        f"({names} -> ...); load the parts separately with read_chunks")
    idx = np.concatenate([c.sample_index for c in chunks])
    tt = np.concatenate([c.time for c in chunks])
    vals = np.concatenate([c.data for c in chunks], axis=0)
    if chk.n_late_samples or chk.n_duplicate_samples:
        order = np.argsort(idx, kind="stable")
        idx, tt, vals = idx[order], tt[order], vals[order]
        keep = np.ones(idx.size, dtype=bool)
        keep[1:] = idx[1:] != idx[:-1]
        idx, tt, vals = idx[keep], tt[keep], vals[keep]
    data = {"sample_index": idx, "time": tt}
    for j, n in enumerate(names):
        data[n] = np.ascontiguousarray(vals[:, j])
    units = {"sample_index": "1", "time": "s", **dict(zip(names, first.units))}
    fs_values = sorted({c.fs for c in chunks})
    return {"data": data, "units": units, "fs": chunks[-1].fs, "fs_values": fs_values,
            "report": chk.report(), "events": list(chk.events), "truncated": info.truncated,
            "chunks": len(chunks), "meta": dict(first.meta)}


# --------------------------------------------------------------------------- info

def scan(path) -> ScanInfo:
    """Scan the whole file (no decoding) and return what was found."""
    info = ScanInfo(str(path))
    for _ in read_raw(path, info=info):
        pass
    return info


def bag_info(path) -> dict:
    """Topics, types, message counts, duration, and per vibration-like topic: sample rate and gaps."""
    info = ScanInfo(str(path))
    topics: dict[str, dict] = {}
    checkers: dict[str, StreamChecker] = {}
    t0 = t1 = None
    n = 0
    bad: dict[str, str] = {}
    for raw in read_raw(path, info=info):
        n += 1
        t0 = raw.log_time_ns if t0 is None else min(t0, raw.log_time_ns)
        t1 = raw.log_time_ns if t1 is None else max(t1, raw.log_time_ns)
        t = topics.setdefault(raw.topic, {"type": raw.type_name, "count": 0,
                                          "first_ns": raw.log_time_ns, "last_ns": raw.log_time_ns})
        t["count"] += 1
        t["last_ns"] = raw.log_time_ns
        if raw.type_name == MSG_TYPE and raw.topic not in bad:
            try:
                c = chunk_from_cdr(raw.data)
            except MessageError as exc:
                bad[raw.topic] = str(exc)
                checkers.pop(raw.topic, None)
                continue
            checkers.setdefault(raw.topic, StreamChecker()).feed(c)
    streams = {}
    for topic, chk in checkers.items():
        r = chk.report()
        r["channels"] = [f"{a}[{b}]" for a, b in zip(*chk.channels)] if chk.channels else []
        r["duration_s"] = (r["samples"] / r["fs"]) if r["fs"] else 0.0
        streams[topic] = r
    for topic, err in bad.items():
        streams[topic] = {"error": err}
    return {
        "path": info.path,
        "profile": info.profile,
        "library": info.library,
        "complete": info.complete,
        "has_summary": info.has_summary,
        "truncated": info.truncated,
        "stop_reason": info.stop_reason,
        "chunks": info.chunks,
        "bytes": os.path.getsize(info.path),
        "messages": n,
        "start_ns": t0,
        "end_ns": t1,
        "duration_s": ((t1 - t0) / 1e9) if n else 0.0,
        "topics": topics,
        "streams": streams,
        "ros_distro": _metadata_distro(info.metadata),
    }


def _metadata_distro(meta: dict) -> str | None:
    sm = meta.get("rosbag2", {}).get("serialized_metadata")
    if not sm:
        return None
    try:
        import yaml
        return (yaml.safe_load(sm) or {}).get("ros_distro")
    except Exception:
        return None


# --------------------------------------------------------------------------- benchmark

def bench_record(seconds_of_data: float = 60.0, path=None, chunk_samples: int = LIVE_CHUNK,
                 fs: float = LIVE_FS, compression: str = "none", verify: bool = True) -> dict:
    """Time recording *seconds_of_data* of one rotor's vibration stream (Chunk -> CDR -> MCAP).

    Returns rates, and ``x_realtime``: recorded data seconds per wall-clock second.
    """
    import tempfile

    n_msgs = max(1, int(round(seconds_of_data * fs / chunk_samples)))
    rng = np.random.default_rng(1)
    base = rng.normal(size=(chunk_samples, 4)) * np.array([1.0, 1e-5, 1e-5, 1e-4])
    tmpdir = None
    if path is None:
        tmpdir = tempfile.TemporaryDirectory()
        path = Path(tmpdir.name) / "bench.mcap"
    path = Path(path)
    try:
        t_start = time.perf_counter()
        with McapRecorder(path, compression=compression) as rec:
            for k in range(n_msgs):
                first = k * chunk_samples
                ang = (first + np.arange(chunk_samples)) * (360.0 * 14.64 / fs)
                data = base.copy()
                data[:, 0] = ang
                c = Chunk(("shaft_angle", "lateral_y", "lateral_z", "torsional"), ("deg", "m", "m", "rad"),
                          fs, first, first / fs, data, {"stream": "vibration"})
                rec.add_chunk(VIBRATION_TOPIC, c, 1_700_000_000_000_000_000 + int(first / fs * 1e9))
        t_write = time.perf_counter() - t_start
        size = path.stat().st_size
        result = {
            "seconds_of_data": n_msgs * chunk_samples / fs,
            "messages": n_msgs,
            "samples": n_msgs * chunk_samples,
            "channels_on_wire": 6,
            "bytes": size,
            "write_s": t_write,
            "msgs_per_s": n_msgs / t_write,
            "samples_per_s": n_msgs * chunk_samples / t_write,
            "x_realtime": (n_msgs * chunk_samples / fs) / t_write,
            "compression": compression,
        }
        if verify:
            t1 = time.perf_counter()
            st = load_stream(path, VIBRATION_TOPIC)
            t_read = time.perf_counter() - t1
            result["read_s"] = t_read
            result["read_x_realtime"] = result["seconds_of_data"] / t_read
            result["verified"] = bool(st["report"]["ok"] and st["data"]["sample_index"].size == result["samples"])
        return result
    finally:
        if tmpdir is not None:
            tmpdir.cleanup()
