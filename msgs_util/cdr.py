"""CDR encoding and decoding of chunk messages (``std_msgs/msg/Float64MultiArray``) as raw bytes.

``chunk_to_cdr``/``chunk_from_cdr`` encode and decode the serialized message
directly (numpy, no per-element Python), for raw subscriptions and recording.
The layout follows the OMG CDR rules rosidl uses: a 4-byte encapsulation
header, little-endian, 4-byte aligned strings and sequence lengths, 8-byte
aligned float64 data.
"""
from __future__ import annotations

import struct

import numpy as np

from msgs_util.chunk import Chunk, MessageError, _labels_and_sizes, check_data_offset, check_dim_count, chunk_from_fields

# --------------------------------------------------------------------------- CDR (raw bytes)

_CDR_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")


def _cdr_string(s: str, pos: int) -> tuple[bytes, int]:
    b = s.encode("utf-8") + b"\x00"
    return _U32.pack(len(b)) + b, pos + 4 + len(b)


def chunk_to_cdr(chunk: Chunk) -> bytes:
    """Serialized CDR (little endian, XCDR1 as rmw_fastrtps/rosbag2 write it) of ``pack_chunk(chunk)``.

    Byte-identical to what rclpy's ``serialize_message`` and mcap_ros2 produce, but numpy-fast.
    """
    l0, l1, n, c = _labels_and_sizes(chunk)
    parts = [_CDR_LE, _U32.pack(2)]
    pos = 4           # offset in the body after the dim count; CDR aligns relative to the body start
    for label, size, stride in ((l0, n, n * c), (l1, c, c)):
        pad = (-pos) % 4
        parts.append(b"\x00" * pad)
        pos += pad
        b, pos = _cdr_string(label, pos)
        parts.append(b)
        pad = (-pos) % 4
        parts.append(b"\x00" * pad + struct.pack("<II", size, stride))
        pos += pad + 8
    pad = (-pos) % 4
    parts.append(b"\x00" * pad + struct.pack("<II", 0, n * c))   # data_offset, len(data)
    pos += pad + 8
    pad = (-pos) % 8
    parts.append(b"\x00" * pad)
    parts.append(chunk.wire_array().astype("<f8", copy=False).tobytes())
    return b"".join(parts)


class _Obj:
    """Attribute bag for decoded messages (like mcap_ros2's decoded objects)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def __repr__(self):
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.__dict__.items())})"


_STRUCTS = {"<": (struct.Struct("<I"), struct.Struct("<II")), ">": (struct.Struct(">I"), struct.Struct(">II"))}


def _need(body, pos: int, k: int, what: str) -> None:
    if pos + k > len(body):
        raise MessageError(f"cdr.{what}", f"{len(body)} body bytes", f"at least {pos + k}", "truncated message")


def _decode(buf) -> tuple[list, int, np.ndarray]:
    """The fields of a Float64MultiArray's CDR bytes: [(label, size, stride) per dimension], data_offset,
    data (a numpy view of the bytes); MessageError where the bytes are not such a message."""
    mv = memoryview(buf)
    if len(mv) < 4:
        raise MessageError("cdr", f"{len(mv)} bytes", "a CDR encapsulation header of 4 bytes")
    kind = bytes(mv[:2])
    if kind == b"\x00\x01":
        endian = "<"
    elif kind == b"\x00\x00":
        endian = ">"
    else:
        raise MessageError("cdr.encapsulation", kind.hex(), "0001 (CDR_LE) or 0000 (CDR_BE)")
    u32, u32x2 = _STRUCTS[endian]
    body = mv[4:]
    _need(body, 0, 4, "layout.dim.length")
    ndim = u32.unpack_from(body, 0)[0]
    pos = 4
    if ndim > 64:
        raise MessageError("layout.dim", f"{ndim} dimensions", "a small number (corrupt message?)")
    dims = []
    for i in range(ndim):
        pos += (-pos) % 4
        _need(body, pos, 4, f"layout.dim[{i}].label")
        ln = u32.unpack_from(body, pos)[0]
        pos += 4
        _need(body, pos, ln, f"layout.dim[{i}].label")
        raw = bytes(body[pos:pos + ln])
        pos += ln
        label = raw[:-1].decode("utf-8", "replace") if raw.endswith(b"\x00") else raw.decode("utf-8", "replace")
        pos += (-pos) % 4
        _need(body, pos, 8, f"layout.dim[{i}].size")
        size, stride = u32x2.unpack_from(body, pos)
        pos += 8
        dims.append((label, size, stride))
    pos += (-pos) % 4
    _need(body, pos, 8, "layout.data_offset")
    data_offset, count = u32x2.unpack_from(body, pos)
    pos += 8
    if count:
        pos += (-pos) % 8
    _need(body, pos, 8 * count, "data")
    data = np.frombuffer(body, dtype=endian + "f8", count=count, offset=pos) if count else np.empty(0)
    return dims, data_offset, data


def decode_float64_multiarray_cdr(buf: bytes | memoryview) -> _Obj:
    """Decode CDR bytes of a Float64MultiArray into an attribute object (``data`` is a numpy view)."""
    dims, data_offset, data = _decode(buf)
    return _Obj(layout=_Obj(dim=[_Obj(label=lb, size=sz, stride=st) for lb, sz, st in dims],
                            data_offset=data_offset), data=data)


def chunk_from_cdr(buf: bytes | memoryview) -> Chunk:
    """``unpack_chunk`` of serialized CDR bytes (e.g. from a raw subscription or an MCAP message): the same
    checks in the same order, straight from the decoded fields (every size is an unsigned 32-bit integer
    by construction)."""
    dims, data_offset, data = _decode(buf)
    check_dim_count(len(dims))
    check_data_offset(data_offset)
    (l0, n, s0), (l1, c, s1) = dims
    return chunk_from_fields(l0, l1, n, c, s0, s1, data)
