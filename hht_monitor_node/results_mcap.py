"""The monitor's results as ROS messages and as a results MCAP, without ROS.

``output_messages`` turns one pipeline output into the node's ``/hht_monitor/fault``
(``std_msgs/msg/String``), ``/diagnostics`` and ``/hht_monitor/hhs`` messages (built by
:mod:`hht_monitor_node.messages`); ``encode_result`` serializes them to CDR (a small
encoder for these three types: strings, key-value arrays, image bytes); and
``write_results_mcap`` records an offline run's results at the log time of the vibration
message that caused each.
"""
from __future__ import annotations

import struct
from pathlib import Path

from hht_monitor_node.offline import OfflineRun, Output
from msgs_util.mcap_write import McapRecorder, qos_profile_yaml
from msgs_util.topics import FAULT_QOS

from .hhs_image import hhs_image_fields
from .messages import (
    DIAGNOSTIC_ARRAY_TYPE,
    IMAGE_TYPE,
    STRING_TYPE,
)
from .pipeline import WindowResult

_U32 = struct.Struct("<I")
_I32 = struct.Struct("<i")




# --------------------------------------------------------------------------- results as messages

def output_messages(out: Output, *, hhs: bool = True, hardware_id: str = "rotor", colormap: str = "viridis",
                    dynamic_range_db: float = 60.0) -> list[tuple[str, str, dict]]:
    """``[(topic, type, message fields)]`` the node publishes for one :class:`Output`
    (:mod:`hht_monitor_node.messages`, as ``HhtMonitorNode._publish_window`` / ``_publish_state``)."""
    from . import messages as M
    ns = out.log_time_ns
    if out.result is not None:
        r = out.result
        msgs = [(M.FAULT_TOPIC, M.STRING_TYPE, M.fault_fields(r, counts=out.counts, hardware_id=hardware_id,
                                                              latency_s=None)),
                (M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE,
                 M.diagnostics_fields(r, ns, hardware_id=hardware_id, counts=out.counts,
                                      recent_events=out.recent_events, latency_s=None))]
        if hhs:
            msgs.append((M.HHS_TOPIC, M.IMAGE_TYPE, hhs_image_fields(r, ns, colormap=colormap,
                                                                       dynamic_range_db=dynamic_range_db)))
        return msgs
    if out.last is None:
        d = M.waiting_diagnostics_fields(ns, hardware_id=hardware_id, counts=out.counts,
                                         recent_events=out.recent_events, message="filling the first window")
    else:
        d = M.diagnostic_array([M.window_status(out.last, hardware_id=hardware_id, counts=out.counts),
                                M.stream_status(out.recent_events, hardware_id=hardware_id, counts=out.counts)], ns)
    return [(M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, d)]


def result_messages(r: WindowResult, stamp_ns: int, with_hhs: bool = True, **kw) -> dict:
    """``{topic: message fields}`` of one window result (no counts, no recent events)."""
    return {t: f for t, _, f in output_messages(Output(int(stamp_ns), r, {}, list(r.events)), hhs=with_hhs, **kw)}


class _Cdr:
    """Little-endian CDR (XCDR1, as rmw_fastrtps and mcap_ros2 write it) of the three result types;
    byte-identical to mcap_ros2's generic encoder (tests/test_offline.py checks), without its per-field dispatch."""

    def __init__(self):
        self.parts = [b"\x00\x01\x00\x00"]
        self.pos = 0                                     # offset in the body (alignment base)

    def _align(self, n: int) -> None:
        pad = (-self.pos) % n
        if pad:
            self.parts.append(b"\x00" * pad)
            self.pos += pad

    def u32(self, v: int) -> None:
        self._align(4)
        self.parts.append(_U32.pack(v & 0xFFFFFFFF))
        self.pos += 4

    def i32(self, v: int) -> None:
        self._align(4)
        self.parts.append(_I32.pack(v))
        self.pos += 4

    def u8(self, v: int) -> None:
        self.parts.append(bytes((v & 0xFF,)))
        self.pos += 1

    def string(self, v: str) -> None:
        b = str(v).encode("utf-8") + b"\x00"
        self.u32(len(b))
        self.parts.append(b)
        self.pos += len(b)

    def raw(self, b: bytes) -> None:
        self.parts.append(b)
        self.pos += len(b)

    def header(self, h: dict) -> None:
        self.i32(int(h["stamp"]["sec"]))
        self.u32(int(h["stamp"]["nanosec"]))
        self.string(h["frame_id"])

    def bytes(self) -> bytes:
        return b"".join(self.parts)


def encode_result(type_name: str, fields_: dict) -> bytes:
    """CDR of a ``DiagnosticArray``, ``String`` or ``Image`` given as message fields (messages.py form)."""
    c = _Cdr()
    if type_name == STRING_TYPE:
        c.string(fields_["data"])
    elif type_name == DIAGNOSTIC_ARRAY_TYPE:
        c.header(fields_["header"])
        c.u32(len(fields_["status"]))
        for st in fields_["status"]:
            c.u8(int(st["level"]))
            c.string(st["name"])
            c.string(st["message"])
            c.string(st["hardware_id"])
            c.u32(len(st["values"]))
            for kv in st["values"]:
                c.string(kv["key"])
                c.string(kv["value"])
    elif type_name == IMAGE_TYPE:
        c.header(fields_["header"])
        c.u32(int(fields_["height"]))
        c.u32(int(fields_["width"]))
        c.string(fields_["encoding"])
        c.u8(int(fields_["is_bigendian"]))
        c.u32(int(fields_["step"]))
        data = bytes(fields_["data"])
        c.u32(len(data))
        c.raw(data)
    else:
        raise ValueError(f"type_name = {type_name!r} is invalid: allowed {STRING_TYPE}, {DIAGNOSTIC_ARRAY_TYPE}, "
                         f"{IMAGE_TYPE}")
    return c.bytes()


def write_results_mcap(path, run: OfflineRun, *, hhs: bool = True, compression: str = "zstd",
                       hardware_id: str = "rotor", colormap: str = "viridis", dynamic_range_db: float = 60.0) -> dict:
    """Write what the node publishes for ``run`` (``/hht_monitor/fault``, ``/diagnostics``, and with
    ``hhs`` ``/hht_monitor/hhs``) to ``path``, each at the ``log_time`` of the vibration message that
    caused it, with the node's offered QoS (as its ``record`` parameter writes them); return the
    message count per topic."""
    from . import messages as M
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with McapRecorder(path, compression=compression, flush_every_s=None) as rec:
        reg = [(M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, qos_profile_yaml(depth=10)),
               (M.FAULT_TOPIC, M.STRING_TYPE, qos_profile_yaml(durability="transient_local", depth=FAULT_QOS.depth))]
        if hhs:
            reg.append((M.HHS_TOPIC, M.IMAGE_TYPE, qos_profile_yaml(depth=10)))
        for topic, tname, q in reg:
            rec.register_topic(topic, tname, qos_profiles=q)
        for out in run.outputs:
            for topic, tname, fields_ in output_messages(out, hhs=hhs, hardware_id=hardware_id, colormap=colormap,
                                                         dynamic_range_db=dynamic_range_db):
                rec.add_raw(topic, tname, encode_result(tname, fields_), out.log_time_ns)
        return rec.topic_counts()


