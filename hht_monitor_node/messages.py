"""Monitor results as plain ROS 2 message fields: no rclpy, usable live and offline.

    from hht_monitor_node.messages import (diagnostics_fields, fault_fields, hhs_image_fields,
                                           pipeline_counts, to_ros)
    for r in pipeline.feed(chunk):                                  # WindowResult
        counts = pipeline_counts(pipeline)
        diag = diagnostics_fields(r, stamp_ns, hardware_id="rotor", counts=counts)
        fault = fault_fields(r, counts=counts)                      # {"data": "<JSON>"}
        image = hhs_image_fields(r, stamp_ns)
        rec.add(DIAGNOSTICS_TOPIC, DIAGNOSTIC_ARRAY_TYPE, diag, stamp_ns)   # msgs_util.mcap_write.McapRecorder
        pub.publish(encode_result(DIAGNOSTIC_ARRAY_TYPE, diag))   # rclpy publishes CDR bytes (result_cdr)
        msg = to_ros(diag, DiagnosticArray)                         # or: the generated class, filled

Every ``*_fields`` function returns the fields of one message as nested dicts and
lists of plain Python values (``int``, ``float``, ``str``, ``bytes``), in the form
``McapRecorder.add`` encodes (mcap_ros2's convention: a ``byte`` field such as
``DiagnosticStatus.level`` is an ``int``; ``uint8[]`` data is ``bytes``).
:func:`hht_monitor_node.result_cdr.encode_result` serializes them (what the node publishes and
records, and what the offline analysis writes: identical messages for identical samples);
:func:`to_ros` turns the same dicts into instances of the generated rclpy classes.

Messages (the stable API; keys are only ever added)
----------------------------------------------------
``diagnostic_msgs/msg/DiagnosticArray`` on ``/diagnostics``
    :func:`diagnostics_fields` (one window), :func:`waiting_diagnostics_fields`
    (no window yet), :func:`stale_diagnostics_fields` (no data for a while):
    two statuses,

    * :data:`STATUS_NAME` ``"hht_monitor_node: rotor fault"`` (``<node name>: <rotor> fault``,
      diagnostic_updater's naming with the rotor, ``node_name=`` and ``hardware_id=``): level OK / WARN / ERROR
      from the decision (healthy / one fault / crack_rub), STALE (3) before any data
      and when no data arrives; key-values :data:`WINDOW_KEYS` (decision, scores, evidence, window,
      samples, processing time ...) plus the counts (:func:`pipeline_counts`);
    * :data:`STREAM_STATUS_NAME` ``"hht_monitor_node: rotor input stream"``: WARN while
      recent anomalies of the input (gap, duplicate, out_of_order, nan,
      fs_changed, malformed, window_discarded ...) are being reported, naming
      them in the message and in ``event.<n>`` key-values; OK otherwise; STALE
      with the rotor-fault status.
``std_msgs/msg/String`` on ``hht_monitor/fault`` (relative to the node's namespace)
    :func:`fault_fields`: ``{"data": json}``; :func:`fault_summary` gives the
    object: ``time_s`` (end of the window: time of its last sample + 1/fs),
    ``fault`` (the decision), ``confidence``, ``level``, ``window_decision``,
    ``scores``, ``fired``, ``evidence``, ``window``, ``first_index``,
    ``last_index``, ``t0``, ``fs``, ``f_rot``, ``processing_ms``, ``features``,
    ``events`` (those since the previous window), ``hhs`` (the image's axes),
    ``orders`` (tracked 1/2X .. 3X amplitude and phase per channel), ``zones`` (shaft-vibration
    zone, S_pp in um, limits), ``probes`` (the probe geometry used), and ``counts`` when given. NaN / inf become ``null`` (strict JSON);
    when the input stopped, :func:`stale_fault_fields` (``fault`` ``stale``, no current decision).
``sensor_msgs/msg/Image`` on ``hht_monitor/hhs``
    :func:`hhs_image_fields`: ``rgb8``, one column per HHS time bin (left = window
    start), one row per frequency bin (top row = highest frequency), colour =
    ``colormap`` of ``10 log10(energy)`` over ``dynamic_range_db`` below the
    window's maximum (black where the energy is 0). :func:`hhs_rgb` is the array.

Confidence (:func:`confidence`): for each fault, the score when it is decided
present, else 1 - score; the smallest of the two. 1 = both scores far from the
decision, 0.5 = on the threshold (the hysteresis can hold a fault whose score
has fallen below 0.5: the confidence is then below 0.5).
"""
from __future__ import annotations

import array
import importlib
import json
import math
from typing import Any, Iterable, Mapping

import numpy as np

from msgs_util.topics import (  # noqa: F401
    DIAGNOSTIC_ARRAY_TYPE,
    DIAGNOSTICS_TOPIC,
    FAULT_TASK,
    FAULT_TOPIC,
    HHS_TOPIC,
    IMAGE_TYPE,
    MONITOR_NODE,
    STREAM_TASK,
    STRING_TYPE,
    VIBRATION_TOPIC,
    status_name,
)
from msgs_util.topics import FAULT_STATUS as STATUS_NAME  # noqa: F401
from msgs_util.topics import STREAM_STATUS as STREAM_STATUS_NAME  # noqa: F401

from .event_hold import event_dict, is_quiet_event

__all__ = [
    "STATUS_NAME", "STREAM_STATUS_NAME", "DIAGNOSTICS_TOPIC", "FAULT_TOPIC", "HHS_TOPIC",
    "DIAGNOSTIC_ARRAY_TYPE", "STRING_TYPE", "IMAGE_TYPE", "OK", "WARN", "ERROR", "STALE", "LEVEL_NAMES",
    "LEVEL_BYTES", "WINDOW_KEYS", "time_fields", "json_safe", "confidence", "fault_summary",
    "fault_fields", "stale_fault_fields", "pipeline_counts", "window_status", "waiting_status", "stale_status", "stream_status",
    "diagnostic_array", "diagnostics_fields", "waiting_diagnostics_fields", "stale_diagnostics_fields",
    "to_ros", "event_text", "header_fields",
]


#: diagnostic_msgs/DiagnosticStatus levels
OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}
LEVEL_BYTES = {v: k for k, v in LEVEL_NAMES.items()}

#: key-values of the rotor-fault status of a window, in this order (then the evidence, then the counts)
WINDOW_KEYS = ("decision", "window_decision", "mode", "note", "confidence", "score.crack", "score.rub", "fired", "window",
               "first_sample", "last_sample", "window_start_s", "window_end_s", "speed_hz", "sample_rate_hz",
               "torsional_hz", "processing_ms", "latency_ms", "probe_angles_deg", "rotation", "probe_geometry",
               "reason", "contact_evidence", "novelty", "baseline_change")



# --------------------------------------------------------------------------- small helpers

def time_fields(t_ns: int) -> dict:
    """``builtin_interfaces/Time`` fields of a time in ns (e.g. ``time.time_ns()``)."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return {"sec": int(sec), "nanosec": int(nsec)}


def header_fields(t_ns: int, frame_id: str = "") -> dict:
    return {"stamp": time_fields(t_ns), "frame_id": str(frame_id)}


def json_safe(obj: Any) -> Any:
    """``obj`` with numpy scalars / arrays as Python values and NaN / inf as None (strict JSON)."""
    t = type(obj)                                   # the plain types first (most of a report), as below
    if t is float:
        return obj if math.isfinite(obj) else None
    if t is str or t is int or t is bool or obj is None:
        return obj
    if t is dict:
        return {k if type(k) is str else str(k): json_safe(v) for k, v in obj.items()}
    if t is list or t is tuple:
        return [json_safe(v) for v in obj]
    return _json_safe_other(obj)


def _json_safe_other(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)


def _fmt(v: Any) -> str:
    """Value text of a diagnostic key-value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(map(_fmt, v))
    return str(v)


def _kv(pairs: Iterable[tuple[str, Any]]) -> list[dict]:
    return [{"key": str(k), "value": _fmt(v)} for k, v in pairs]


def _status(level: int, message: str, hardware_id: str, values: list[dict], name: str = STATUS_NAME) -> dict:
    return {"level": int(level), "name": name, "message": message, "hardware_id": str(hardware_id),
            "values": values}


def _faults(result) -> dict:
    d = result.decision
    return {"crack": d in ("crack", "crack_rub"), "rub": d in ("rub", "crack_rub")}


def confidence(result) -> float:
    """How clearly the window's scores support its decision, in [0, 1] (see the module notes); 0 for unknown
    (no class is claimed)."""
    if result.decision == "unknown":
        return 0.0
    present = _faults(result)
    c = 1.0
    for f, on in present.items():
        s = float(result.scores.get(f, 0.0))
        s = min(1.0, max(0.0, s)) if math.isfinite(s) else 0.0
        c = min(c, s if on else 1.0 - s)
    return c


def event_text(e) -> str:
    """One line naming a :class:`~hht_monitor_node.pipeline.PipelineEvent` (or its dict)."""
    d = e if isinstance(e, Mapping) else e.as_dict()
    where = "" if d.get("first_index") is None else f" at sample {d['first_index']}"
    count = f" ({d['count']} samples)" if d.get("count") else ""
    detail = f": {d['detail']}" if d.get("detail") else ""
    return f"{d.get('kind', '?')}{where}{count}{detail}"


def pipeline_counts(pipeline, **extra) -> dict:
    """Counters of a :class:`~hht_monitor_node.pipeline.MonitorPipeline` (and ``extra``) as a flat dict.

    Keys: ``samples_received``, ``chunks_received``, ``first_sample_index``,
    ``next_sample_index``, ``gaps``, ``missing_samples``, ``duplicate_samples``,
    ``out_of_order_samples``, ``fs_changes``, ``windows_analysed``,
    ``windows_discarded``, ``pending_samples``, ``events_total``, ``events.<kind>``
    for every kind seen; then ``extra`` (e.g. ``malformed_messages``).
    """
    ch = pipeline.checker
    out = {"samples_received": ch.n_samples, "chunks_received": ch.n_chunks,
           "first_sample_index": ch.first_index if ch.first_index is not None else -1,
           "next_sample_index": ch.next_index if ch.next_index is not None else -1,
           "gaps": ch.n_gaps, "missing_samples": ch.n_missing, "duplicate_samples": ch.n_duplicate_samples,
           "out_of_order_samples": ch.n_late_samples, "fs_changes": ch.n_fs_changes,
           "windows_analysed": pipeline.n_results, "windows_discarded": pipeline.n_discarded,
           "pending_samples": pipeline.pending_samples,
           "events_total": int(sum(pipeline.event_counts.values()))}
    for kind in sorted(pipeline.event_counts):
        out[f"events.{kind}"] = int(pipeline.event_counts[kind])
    out.update(extra)
    return out


# --------------------------------------------------------------------------- /hht_monitor/fault

def _hhs_axes(result) -> dict:
    edges = np.asarray(result.hhs_freq_edges_hz, dtype=float)
    t = np.asarray(result.hhs_time_s, dtype=float)
    return {"shape": [int(s) for s in np.shape(result.hhs)], "f_min_hz": float(edges[0]) if edges.size else 0.0,
            "f_max_hz": float(edges[-1]) if edges.size else 0.0, "n_freq": int(max(edges.size - 1, 0)),
            "n_time": int(t.size), "t_first_s": float(t[0]) if t.size else 0.0,
            "t_last_s": float(t[-1]) if t.size else 0.0, "channel": "lateral_y",
            "energy_max": float(np.max(result.hhs)) if np.size(result.hhs) else 0.0}


def fault_summary(result, *, counts: Mapping | None = None, hardware_id: str | None = None,
                  latency_s: float | None = None) -> dict:
    """The JSON object of ``/hht_monitor/fault`` for one :class:`~hht_monitor_node.pipeline.WindowResult`."""
    d = {
        "time_s": round(result.t0 + result.n / result.fs, 6),
        "fault": result.decision,
        "confidence": round(confidence(result), 4),
        "level": result.level,
        "window_decision": result.window_decision,
        "mode": getattr(result, "mode", "full"),
        "note": getattr(result, "note", ""),
        "scores": {k: round(float(v), 4) for k, v in result.scores.items()},
        "fired": [f"{f}:{e['feature']}" for f in result.evidence for e in result.evidence[f] if e.get("fired")],
        "evidence": result.evidence,
        "window": result.index,
        "first_index": result.first_index,
        "last_index": result.last_index,
        "t0": result.t0,
        "fs": result.fs,
        "f_rot": result.f_rot,
        "processing_ms": round(result.processing_s * 1e3, 3),
        "features": result.features,
        "events": [event_dict(e) for e in result.events],
        "hhs": _hhs_axes(result),
        "orders": getattr(result, "orders", {}),
        "zones": getattr(result, "zones", {}),
        "probes": getattr(result, "probes", {}),
        "reason": getattr(result, "reason", ""),
        "contact": list(getattr(result, "contact", ())),
        "novelty": getattr(result, "novelty", None),
        "baseline": getattr(result, "baseline", None),
    }
    if latency_s is not None:
        d["latency_ms"] = round(latency_s * 1e3, 3)
    if hardware_id is not None:
        d["hardware_id"] = hardware_id
    if counts is not None:
        d["counts"] = dict(counts)
    return json_safe(d)


def fault_fields(result, **kw) -> dict:
    """``std_msgs/String`` fields: ``{"data": json.dumps(fault_summary(result, **kw))}``."""
    return {"data": json.dumps(fault_summary(result, **kw), allow_nan=False, separators=(",", ":"))}


def stale_fault_fields(silent_s: float, last: Mapping | None, *, hardware_id: str = "", topic: str = VIBRATION_TOPIC,
                       stamp_s: float | None = None) -> dict:
    """The fault topic's object when the input stopped: ``fault`` ``"stale"``, ``level`` STALE, ``silent_s``, ``message``,
    ``time_s`` and ``last_fault`` / ``last_window`` / ``last_confidence`` of ``last`` (the previous decision), ``stamp_s``."""
    last = last or {}
    d = {"time_s": last.get("time_s"), "fault": "stale", "confidence": 0.0, "level": "STALE", "stale": True,
         "window": None, "silent_s": round(float(silent_s), 3), "message": f"no data on {topic} for {silent_s:.1f} s",
         "last_fault": last.get("fault"), "last_window": last.get("window"),
         "last_confidence": last.get("confidence"), "hardware_id": hardware_id, "stamp_s": stamp_s}
    return {"data": json.dumps(json_safe(d), allow_nan=False, separators=(",", ":"))}


# --------------------------------------------------------------------------- /diagnostics

def _evidence_pairs(result) -> list[tuple[str, str]]:
    out = []
    for fault in ("crack", "rub"):
        for e in result.evidence.get(fault, []):
            v = e.get("value", 0.0)
            term = f", term {_fmt(e['contribution'])}" if "contribution" in e else ""
            out.append((f"evidence.{fault}.{e['feature']}",
                        f"{_fmt(v)} (reference {_fmt(e.get('threshold'))}{term}, evidence {_fmt(e.get('evidence'))}"
                        f"{', fired' if e.get('fired') else ''})"))
    return out


def window_status(result, *, hardware_id: str = "", counts: Mapping | None = None,
                  latency_s: float | None = None, node_name: str = MONITOR_NODE) -> dict:
    """The rotor-fault ``DiagnosticStatus`` of one window: level from the decision, :data:`WINDOW_KEYS`,
    ``evidence.<fault>.<feature>``, then ``counts``."""
    level = LEVEL_BYTES[result.level]
    conf = confidence(result)
    end_s = result.t0 + result.n / result.fs
    fired = [f"{f}:{e['feature']}" for f in result.evidence for e in result.evidence[f] if e.get("fired")]
    note = getattr(result, "note", "")
    pairs = [("decision", result.decision), ("window_decision", result.window_decision),
             ("mode", getattr(result, "mode", "full")), ("note", note or "none"),
             ("confidence", round(conf, 4)), ("score.crack", round(float(result.scores.get("crack", 0.0)), 4)),
             ("score.rub", round(float(result.scores.get("rub", 0.0)), 4)), ("fired", ", ".join(fired) or "none"),
             ("window", result.index), ("first_sample", result.first_index), ("last_sample", result.last_index),
             ("window_start_s", round(result.t0, 6)), ("window_end_s", round(end_s, 6)),
             ("speed_hz", result.f_rot), ("sample_rate_hz", result.fs),
             ("torsional_hz", result.features.get("torsional_hz", "n/a (no torsional channel)")),
             ("processing_ms", round(result.processing_s * 1e3, 3)),
             ("latency_ms", "n/a" if latency_s is None else round(latency_s * 1e3, 3))]
    pr = getattr(result, "probes", None) or {}
    pairs += [("probe_angles_deg", pr.get("probe_angles_deg", "n/a")), ("rotation", pr.get("rotation", "n/a")),
              ("probe_geometry", "default (the simulator's frame)" if pr.get("default", True) else "given")]
    reason = getattr(result, "reason", "")
    nov = getattr(result, "novelty", None)
    base = getattr(result, "baseline", None) or {}
    pairs += [("reason", reason or "none"), ("contact_evidence", "; ".join(getattr(result, "contact", ())) or "none"),
              ("novelty", "n/a (no novelty model)" if not nov else
               f"{_fmt(nov['distance'])} (limit {_fmt(nov['limit'])}, nearest {nov['nearest']})"),
              ("baseline_change", _fmt(base["change"]) if base.get("change") is not None else base.get("state", "off"))]
    pairs += _evidence_pairs(result)
    pairs += list((counts or {}).items())
    msg = (f"{result.decision} (crack {result.scores.get('crack', 0.0):.2f}, rub {result.scores.get('rub', 0.0):.2f}, "
           f"confidence {conf:.2f}; window {result.index})" + (f"; {note}" if note else "")
           + (f"; {reason}" if reason else ""))
    return _status(level, msg, hardware_id, _kv(pairs), name=status_name(node_name, FAULT_TASK, hardware_id))


def waiting_status(*, hardware_id: str = "", counts: Mapping | None = None, message: str = "",
                   node_name: str = MONITOR_NODE, level: int = OK) -> dict:
    """Rotor-fault status before the first window: nothing decided yet; ``level`` OK while the first
    window fills, STALE before any data came (REP-107: no data, no state)."""
    return _status(level, message or "waiting for the first complete window", hardware_id,
                   _kv([("decision", "none")] + list((counts or {}).items())), name=status_name(node_name, FAULT_TASK, hardware_id))


def stale_status(silent_s: float | None, *, hardware_id: str = "", counts: Mapping | None = None,
                 last: Mapping | None = None, topic: str = VIBRATION_TOPIC, node_name: str = MONITOR_NODE) -> dict:
    """Rotor-fault status when no data arrived for ``silent_s`` seconds (None: never): STALE.

    ``last`` is the previous window's status (its decision is repeated as ``last_decision``)."""
    if silent_s is None:
        msg = f"no data received on {topic}"
    else:
        msg = f"no data on {topic} for {silent_s:.1f} s"
    pairs = [("decision", "stale"), ("silent_s", "never received" if silent_s is None else round(silent_s, 3))]
    if last is not None:
        lv = {kv["key"]: kv["value"] for kv in last.get("values", [])}
        pairs += [("last_decision", lv.get("decision", "none")), ("last_window", lv.get("window", "none"))]
    pairs += list((counts or {}).items())
    return _status(STALE, msg, hardware_id, _kv(pairs), name=status_name(node_name, FAULT_TASK, hardware_id))


def stream_status(recent_events: Iterable = (), *, hardware_id: str = "", counts: Mapping | None = None,
                  stale: bool = False, max_listed: int = 8, node_name: str = MONITOR_NODE) -> dict:
    """The input-stream ``DiagnosticStatus``: WARN naming ``recent_events`` (PipelineEvents or dicts, e.g.
    those of the last few seconds), OK without any (or with only :data:`~hht_monitor_node.event_hold.QUIET_EVENTS`), STALE if ``stale``."""
    evs = [event_dict(e) for e in recent_events]
    loud = [e for e in evs if not is_quiet_event(e)]
    kinds: dict[str, int] = {}
    for e in loud:
        kinds[e["kind"]] = kinds.get(e["kind"], 0) + 1
    if stale:
        level, msg = STALE, "no data"
    elif loud:
        level = WARN
        msg = "input anomalies: " + ", ".join(f"{k} x{n}" if n > 1 else k for k, n in kinds.items())
    else:
        level, msg = OK, "contiguous" if not evs else "ok (" + "; ".join(event_text(e) for e in evs[-2:]) + ")"
    pairs: list[tuple[str, Any]] = [("recent_events", len(loud)), ("recent_kinds", ", ".join(kinds) or "none")]
    for i, e in enumerate(evs[-max_listed:]):
        pairs.append((f"event.{i}", event_text(e)))
    pairs += list((counts or {}).items())
    return _status(level, msg, hardware_id, _kv(pairs), name=status_name(node_name, STREAM_TASK, hardware_id))


def diagnostic_array(statuses: Iterable[Mapping], stamp_ns: int, frame_id: str = "") -> dict:
    """``diagnostic_msgs/DiagnosticArray`` fields holding ``statuses``."""
    return {"header": header_fields(stamp_ns, frame_id), "status": [dict(s) for s in statuses]}


def diagnostics_fields(result, stamp_ns: int, *, hardware_id: str = "", counts: Mapping | None = None,
                       recent_events: Iterable | None = None, latency_s: float | None = None,
                       node_name: str = MONITOR_NODE) -> dict:
    """DiagnosticArray of one window: the rotor-fault status and the input-stream status.

    ``recent_events`` defaults to the events that came with the window (``result.events``)."""
    evs = result.events if recent_events is None else recent_events
    return diagnostic_array([window_status(result, hardware_id=hardware_id, counts=counts, latency_s=latency_s,
                                           node_name=node_name),
                             stream_status(evs, hardware_id=hardware_id, counts=counts, node_name=node_name)], stamp_ns)


def waiting_diagnostics_fields(stamp_ns: int, *, hardware_id: str = "", counts: Mapping | None = None,
                               recent_events: Iterable = (), message: str = "", node_name: str = MONITOR_NODE,
                               level: int = OK) -> dict:
    """DiagnosticArray before the first window (``level`` OK: data arriving; STALE: none yet, and the
    input-stream status STALE too)."""
    return diagnostic_array([waiting_status(hardware_id=hardware_id, counts=counts, message=message,
                                            node_name=node_name, level=level),
                             stream_status(recent_events, hardware_id=hardware_id, counts=counts,
                                           stale=level == STALE, node_name=node_name)], stamp_ns)


def stale_diagnostics_fields(stamp_ns: int, silent_s: float | None, *, hardware_id: str = "",
                             counts: Mapping | None = None, last: Mapping | None = None,
                             node_name: str = MONITOR_NODE, topic: str = VIBRATION_TOPIC) -> dict:
    """DiagnosticArray when no data arrives: both statuses STALE."""
    return diagnostic_array([stale_status(silent_s, hardware_id=hardware_id, counts=counts, last=last,
                                          node_name=node_name, topic=topic),
                             stream_status((), hardware_id=hardware_id, counts=counts, stale=True,
                                           node_name=node_name)], stamp_ns)


# --------------------------------------------------------------------------- rclpy classes

_CLASSES: dict[str, Any] = {}


def _msg_class(spec: str):
    """'diagnostic_msgs/DiagnosticStatus' (rosidl field type) -> the generated class (imported lazily)."""
    cls = _CLASSES.get(spec)
    if cls is None:
        pkg, name = spec.split("/")[0], spec.split("/")[-1]
        cls = _CLASSES[spec] = getattr(importlib.import_module(f"{pkg}.msg"), name)
    return cls


def to_ros(fields: Mapping, msg_cls):
    """An instance of the generated message class ``msg_cls`` (e.g. ``DiagnosticArray``) filled from
    ``fields`` (a dict as returned here; nested dicts and lists of dicts become nested messages;
    an ``int`` for a ``byte`` (rosidl ``octet``) field becomes ``bytes``). Duck-typed on ``get_fields_and_field_types``;
    rclpy itself is not imported."""
    msg = msg_cls() if isinstance(msg_cls, type) else msg_cls
    types = msg.get_fields_and_field_types()
    for name, value in fields.items():
        if name not in types:
            raise ValueError(f"{type(msg).__name__} has no field {name!r}: allowed {', '.join(types)}")
        t = types[name]
        if t in ("octet", "byte") and isinstance(value, int):
            value = bytes([value])
        elif t == "sequence<uint8>" and isinstance(value, (bytes, bytearray, memoryview)):
            value = array.array("B", value)          # fast path (the generated setter loops otherwise)
        elif t.startswith("sequence<") and "/" in t:
            inner = _msg_class(t[len("sequence<"):-1].split(",")[0])
            value = [to_ros(v, inner) if isinstance(v, Mapping) else v for v in value]
        elif "/" in t and isinstance(value, Mapping):
            value = to_ros(value, getattr(msg, name))
        setattr(msg, name, value)
    return msg
