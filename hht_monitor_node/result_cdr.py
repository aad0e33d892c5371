"""CDR of the monitor's three result types, as rmw_fastrtps and mcap_ros2 write them.

``encode_result(type_name, fields)`` serializes a ``std_msgs/msg/String``,
``diagnostic_msgs/msg/DiagnosticArray`` or ``sensor_msgs/msg/Image`` given as the message fields
:mod:`hht_monitor_node.messages` builds: the one encoder of what the node publishes (rclpy
publishes the bytes as they are), records, and what ``rotor-hht analyze`` writes to its results
MCAP. Little-endian XCDR1; byte-identical to mcap_ros2's generic encoder and, but for the content
of the alignment padding (zeros here), to rclpy's own serialization (tests/test_offline.py,
tests/test_result_cdr.py).
"""
from __future__ import annotations

import struct

from .messages import DIAGNOSTIC_ARRAY_TYPE, IMAGE_TYPE, STRING_TYPE

__all__ = ["encode_result"]

_U32 = struct.Struct("<I")
_I32 = struct.Struct("<i")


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
