"""The monitor's results as ROS messages and as a results MCAP, without ROS.

``output_messages`` turns one pipeline output into the node's ``/hht_monitor/fault``
(``std_msgs/msg/String``), ``/diagnostics`` and ``/hht_monitor/hhs`` messages (built by
:mod:`hht_monitor_node.messages`); :func:`~hht_monitor_node.result_cdr.encode_result` serializes
them to CDR, as the node does; and
``write_results_mcap`` records an offline run's results at the log time of the vibration
message that caused each.
"""
from __future__ import annotations

from pathlib import Path

from hht_monitor_node.offline import OfflineRun, Output
from msgs_util.mcap_write import McapRecorder, qos_profile_yaml
from msgs_util.topics import FAULT_QOS

from .hhs_image import hhs_image_fields
from .pipeline import WindowResult
from .result_cdr import encode_result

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


