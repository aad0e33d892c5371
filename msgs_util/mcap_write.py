"""MCAP recording in rosbag2 conventions, without ROS.

Files written by ``McapRecorder`` follow what rosbag2 Jazzy's MCAP storage
plugin writes, so ``ros2 bag info/play``, Foxglove and ``rosbags`` read them:

* header profile ``ros2``; one schema per type, named ``pkg/msg/Type``,
  encoding ``ros2msg``, data = the complete definition (``msg_defs.full_text``);
* one channel per topic, message encoding ``cdr``, metadata
  ``offered_qos_profiles`` (a YAML string, QoS enums as strings as in bag
  version 9) and ``topic_type_hash`` (RIHS01);
* messages with ``log_time`` (receive time) and ``publish_time`` in ns since
  the epoch and a per-channel sequence number;
* chunked (default 256 KiB), with a message index per chunk; a ``rosbag2``
  metadata record with ``serialized_metadata`` (bag metadata version 9) and the
  summary (statistics, indexes) are written on close.

Crash safety: every finished chunk is flushed to the file at once, and the
chunk in progress is closed at least every ``flush_every_s`` seconds, so after
``kill -9`` at most the last ``chunk_size`` bytes / ``flush_every_s`` seconds
are lost (:func:`msgs_util.mcap_read.recover` rewrites such a file).
"""
from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from msgs_util.cdr import chunk_to_cdr
from msgs_util.chunk import Chunk, unpack_chunk
from msgs_util.topics import MSG_TYPE, resolve

from . import msg_defs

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

        ``schema_text`` is needed only for a type not embedded in ``msg_defs``. A relative
        ``topic`` (``rotor/vibration``) is recorded resolved in the root namespace
        (``/rotor/vibration``): recordings hold fully qualified names, as rosbag2's.
        """
        topic = resolve(topic)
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

    def add_metadata(self, name: str, data: dict) -> None:
        """An MCAP metadata record ``name`` (a map of strings), e.g. ``rotor_hht.probes``; written where the
        file stands (before the first message when called right after opening: readers of a cut file find it)."""
        with self._lock:
            self._check_open()
            self._w.add_metadata(str(name), {str(k): str(v) for k, v in data.items()})
            self._sync()

    # -- writing
    def add_raw(self, topic: str, type_name: str, cdr_bytes: bytes, log_time_ns: int,
                publish_time_ns: int | None = None, sequence: int | None = None) -> None:
        """Write already serialized CDR bytes (e.g. from an rclpy ``raw=True`` subscription) as is."""
        topic = resolve(topic)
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
        topic = resolve(topic)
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
