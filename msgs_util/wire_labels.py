"""The label grammar of the rotor_hht wire format, and its error.

``layout.dim[0].label`` (``"sample;v=1;fs=<fs>[;key=value...]"``, with the ``stamp`` key's
``<sec>.<nanosec>``) and ``layout.dim[1].label`` (``"channel;sample_index[1],time[s],<name>[<unit>],..."``):
formatting and parsing, and :class:`MessageError`, which names the field, the value found and what
is allowed. The chunk itself (rows, columns, packing) is :mod:`msgs_util.chunk`; the grammar and the
rules are documented in ``msgs_util/README.md``.
"""
from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

WIRE_VERSION = 1
INDEX_COLUMN = ("sample_index", "1")
TIME_COLUMN = ("time", "s")

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_UNIT_RE = re.compile(r"^[A-Za-z0-9_/*^.%+\-]+$")
_KEY_RE = re.compile(r"^[a-z][a-z0-9_]*$")
_VALUE_RE = re.compile(r"^[^;=\s]+$")
_COLUMN_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\[([A-Za-z0-9_/*^.%+\-]+)\]$")
_STAMP_RE = re.compile(r"^(\d+)\.(\d{9})$")          # meta "stamp": <sec>.<nanosec, 9 digits>

SAMPLE_DIM = "sample"
CHANNEL_DIM = "channel"


class MessageError(ValueError):
    """A message (or a Chunk) that does not follow the wire format.

    ``field`` names the offending field (``"layout.dim[0].label"``), ``value``
    is what was found, ``allowed`` what is allowed.
    """

    def __init__(self, field: str, value: Any, allowed: str, detail: str = ""):
        self.field = field
        self.value = value
        self.allowed = allowed
        shown = repr(value)
        if len(shown) > 200:
            shown = shown[:197] + "..."
        msg = f"{field}: got {shown}; allowed: {allowed}"
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)


# --------------------------------------------------------------------------- labels

def _format_fs(fs: float) -> str:
    return repr(float(fs))          # shortest text that round-trips exactly


def format_sample_label(fs: float, meta: Mapping[str, str] | None = None) -> str:
    """``"sample;v=1;fs=5270.4[;key=value...]"``."""
    parts = [SAMPLE_DIM, f"v={WIRE_VERSION}", f"fs={_format_fs(fs)}"]
    for k, v in (meta or {}).items():
        parts.append(f"{k}={v}")
    return ";".join(parts)


def parse_sample_label(label: Any, field: str = "layout.dim[0].label") -> tuple[float, dict[str, str]]:
    """Parse dim[0].label -> (fs, meta). Raises MessageError."""
    grammar = f"'{SAMPLE_DIM};v={WIRE_VERSION};fs=<positive finite float>[;key=value...]'"
    if not isinstance(label, str):
        raise MessageError(field, label, f"a string {grammar}")
    parts = label.split(";")
    if parts[0] != SAMPLE_DIM:
        raise MessageError(field, label, f"a label starting with '{SAMPLE_DIM};' ({grammar})")
    kv: dict[str, str] = {}
    for p in parts[1:]:
        k, sep, v = p.partition("=")
        if not sep or not _KEY_RE.match(k) or not _VALUE_RE.match(v):
            raise MessageError(field, label, grammar, f"bad item {p!r}")
        if k in kv:
            raise MessageError(field, label, grammar, f"key {k!r} repeated")
        kv[k] = v
    if "v" not in kv:
        raise MessageError(field, label, grammar, "version key 'v' missing")
    if kv["v"] != str(WIRE_VERSION):
        raise MessageError(field, f"v={kv['v']}", f"v={WIRE_VERSION} (the only wire version known)",
                           "unknown wire format version")
    if "fs" not in kv:
        raise MessageError(field, label, grammar, "sample rate key 'fs' missing")
    try:
        fs = float(kv["fs"])
    except ValueError:
        fs = float("nan")
    if not (math.isfinite(fs) and fs > 0):
        raise MessageError(field, f"fs={kv['fs']}", "fs=<positive finite float>, e.g. fs=5270.4")
    meta = {k: v for k, v in kv.items() if k not in ("v", "fs")}
    return fs, meta


def format_stamp(t_ns: int) -> str:
    """``meta["stamp"]`` text of a time in ns: ``<sec>.<nanosec>`` (9 digits), e.g. ``1700000000.000000123``."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return f"{sec}.{nsec:09d}"


def parse_stamp(text: str, field: str = "layout.dim[0].label") -> int:
    """:func:`format_stamp` back to ns; MessageError for anything else."""
    m = _STAMP_RE.match(text) if isinstance(text, str) else None
    if m is None:
        raise MessageError(field, f"stamp={text}", "stamp=<sec>.<nanosec, 9 digits>, e.g. stamp=1700000000.000000123")
    return int(m.group(1)) * 1_000_000_000 + int(m.group(2))


def format_channel_label(channels: Iterable[str], units: Iterable[str]) -> str:
    """``"channel;sample_index[1],time[s],<name>[<unit>],..."``."""
    cols = [INDEX_COLUMN, TIME_COLUMN, *zip(channels, units)]
    return CHANNEL_DIM + ";" + ",".join(f"{n}[{u}]" for n, u in cols)


def parse_channel_label(label: Any, field: str = "layout.dim[1].label") -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Parse dim[1].label -> (signal channel names, units), without the two index/time columns."""
    grammar = (f"'{CHANNEL_DIM};sample_index[1],time[s],<name>[<unit>],...' with names "
               "[A-Za-z_][A-Za-z0-9_]*, units [A-Za-z0-9_/*^.%+-]+")
    if not isinstance(label, str):
        raise MessageError(field, label, f"a string {grammar}")
    head, sep, body = label.partition(";")
    if head != CHANNEL_DIM or not sep:
        raise MessageError(field, label, f"a label starting with '{CHANNEL_DIM};' ({grammar})")
    names, units = [], []
    for item in body.split(","):
        m = _COLUMN_RE.match(item)
        if not m:
            raise MessageError(field, label, grammar, f"bad column {item!r}")
        names.append(m.group(1))
        units.append(m.group(2))
    if len(names) < 2 or (names[0], units[0]) != INDEX_COLUMN or (names[1], units[1]) != TIME_COLUMN:
        raise MessageError(field, label, "first two columns 'sample_index[1],time[s]'")
    if len(set(names)) != len(names):
        raise MessageError(field, label, "unique column names")
    if len(names) < 3:
        raise MessageError(field, label, "at least one signal column after sample_index and time")
    return tuple(names[2:]), tuple(units[2:])
