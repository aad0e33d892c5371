"""An analysis report as JSON text a person can read and a program parses fast.

``json.dumps(..., indent=...)`` runs the pure-Python encoder (the C one serves only
``indent=None``) and spent as long on the report of a minute of data as the analysis of a tenth
of it. Here every top-level key is one line and every element of a top-level list (a window, a
discarded window) one line of its own, each encoded by the C encoder: one window per line is
also what ``grep`` and a diff want. The text is strict JSON (``allow_nan=False``: pass the
report through :func:`hht_monitor_node.messages.json_safe` first) and ``json.loads`` gives back
the same object as for ``json.dumps``.
"""
from __future__ import annotations

import json
from typing import Any

__all__ = ["report_json_text"]

_ENC = json.JSONEncoder(allow_nan=False)


def report_json_text(report: Any) -> str:
    """``report`` (a JSON-ready dict) as JSON text: a line per top-level key and per list element."""
    if not isinstance(report, dict):
        return _ENC.encode(report) + "\n"
    if not report:
        return "{}\n"
    lines = []
    for k, v in report.items():
        key = _ENC.encode(str(k))
        if isinstance(v, list) and v:
            items = ",\n  ".join(_ENC.encode(x) for x in v)
            lines.append(f" {key}: [\n  {items}\n ]")
        else:
            lines.append(f" {key}: {_ENC.encode(v)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
