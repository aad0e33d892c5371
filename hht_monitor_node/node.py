"""``hht_monitor_node``: the Hilbert-Huang rotor monitor as a ROS 2 node (a thin adapter).

Raw CDR chunks of ``rotor/vibration`` -> ``msgs_util.cdr.chunk_from_cdr`` ->
:class:`~hht_monitor_node.pipeline.MonitorPipeline` (windows of ``revolutions``
revolutions by shaft angle, the probes turned into the rotor frame with ``probe_angles_deg`` /
``rotation`` (:mod:`msgs_util.probes`), HHT, features, detector) -> messages built by
:mod:`hht_monitor_node.messages`. No analysis here.

Topics:

Topic names are relative to the node's namespace (``/r1/rotor/vibration`` in ``/r1``), except
``/diagnostics``.

* in ``rotor/vibration`` (``std_msgs/Float64MultiArray``, a raw subscription with the
  simulator's profile :data:`CHUNK_QOS`: RELIABLE, KEEP_LAST 1000, VOLATILE); with
  ``record_input`` also ``rotor/ground_truth``, recorded alongside the results.
* out ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) after every window and every
  ``diagnostics_period_s``, hardware_id the ``rotor_id`` parameter (default: the namespace):
  ``<node name>: rotor fault`` (OK healthy, WARN crack or rub, ERROR both, STALE before any
  data and when no data came for ``stale_timeout_s``; the message and the key-values ``mode`` /
  ``note`` say which channels decided, e.g. "torsional channel absent: lateral rules only"; the
  torsional natural frequency is estimated from the data unless ``torsional_hz`` gives one) and
  ``<node name>: input stream`` (WARN for ``event_hold_s`` after a gap, duplicate,
  out-of-order chunk, NaN, sample-rate change, malformed message or discarded window,
  naming it), and ``<node name>: <rotor> shaft vibration`` (zone A-D of the window's
  peak-to-peak shaft displacement against speed-dependent boundaries, OK / WARN at the alarm /
  ERROR at the trip level: :mod:`hht_monitor_node.zones`, parameters ``zones.*``). Key-values:
  see :mod:`hht_monitor_node.messages`.
* out ``hht_monitor/fault`` (``std_msgs/String`` JSON per window: ``time_s``, ``fault``,
  ``confidence``, scores, evidence, window ...; RELIABLE, TRANSIENT_LOCAL, depth 1: a late
  joiner gets the current state -- ``"fault": "stale"`` once the input stopped -- the history is in the recording).
* out ``hht_monitor/hhs`` (``sensor_msgs/Image`` rgb8: the HHS of the last window, one pixel per
  bin), if ``publish_image``; ``hht_monitor/hhs_figure`` (rgb8 640 x 400: the same HHS drawn with
  axes, shaft orders and colour bar, :mod:`hht_monitor_node.hhs_figure`) every
  ``hhs_figure_period_s``.

Bad input never stops the node: the pipeline discards the affected window and reports;
a message that is not a valid chunk is reported and skipped. With ``record`` set the
node writes what it publishes (and, with ``record_input``, what it receives) to that
MCAP file and closes it (summary included) on SIGINT / SIGTERM.

``python -m hht_monitor_node.node --help`` lists the parameters; ``--params-yaml``
prints a ``--params-file`` with every default, ``--params-table`` the table of docs/detector.md.
"""
from __future__ import annotations

import math
import sys
import time
from collections import deque

import rcl_interfaces.msg as rcl_msg
import rclpy
import rclpy.executors  # noqa: F401  (run_node: ExternalShutdownException)
import rclpy.qos
import rclpy.signals  # noqa: F401
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.impl import implementation_singleton  # noqa: F401  (run_node: RCLError)
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image
from std_msgs.msg import Float64MultiArray, String

from hht_monitor_node import messages as M
from hht_monitor_node import params as P
from hht_monitor_node.event_hold import EventHold, is_quiet_event, loud
from hht_monitor_node.hhs_image import hhs_image_fields, hhs_rgb
from hht_monitor_node.params import ParamSpec, detector_config_from, param_specs, params_yaml  # noqa: F401
from hht_monitor_node.pipeline import MonitorPipeline
from hht_monitor_node.result_cdr import encode_result
from hht_monitor_node.zones import limits_from_params, zone_status
from msgs_util import topics
from msgs_util.cdr import chunk_from_cdr
from msgs_util.probes import METADATA_NAME as PROBES_METADATA
from msgs_util.signals import run_node, split_ros_args
from msgs_util.topics import GROUND_TRUTH_TOPIC, MSG_TYPE, VIBRATION_TOPIC

__all__ = ["HhtMonitorNode", "CHUNK_QOS", "FAULT_QOS", "ParamSpec", "param_specs", "detector_config_from",
           "params_yaml", "main"]

#: Subscription profile of the chunk topics: the simulator's publisher profile (RELIABLE,
#: KEEP_LAST 1000 chunks = ~17 s at 14.64 Hz, VOLATILE), so that no sample is dropped.
CHUNK_QOS = topics.CHUNK_QOS.to_rclpy(rclpy.qos)
#: hht_monitor/fault: a late subscriber gets the current decision (depth 1), nothing older.
FAULT_QOS = topics.FAULT_QOS.to_rclpy(rclpy.qos)
DEFAULT_QOS = topics.DEFAULT_QOS.to_rclpy(rclpy.qos)
_TICK_S = 0.1             # stale / periodic-diagnostics / recorder-flush timer
INF = math.inf


# --------------------------------------------------------------------------- parameters

def _describe(spec):
    return spec.to_descriptor(rcl_msg)


# --------------------------------------------------------------------------- the node

class HhtMonitorNode(Node):
    """Parameters, subscription, messages and diagnostics around a :class:`MonitorPipeline`.

    ``qos`` is the subscription profile of the chunk topics (default :data:`CHUNK_QOS`).
    """

    def __init__(self, *, qos=None, node_name: str = "hht_monitor_node", **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        self._coerce_overrides()
        for s in param_specs():
            self.declare_parameter(s.name, s.default, _describe(s))
        p = {n: self.get_parameter(n).value for n in P.SPECS}
        det = detector_config_from({n: p[n] for n in (*P.DETECTOR, "baseline_file")})   # a stored baseline is read here
        hhs_rgb([[1.0]], colormap=p["image_colormap"])          # validates the colormap name
        self.hardware_id = str(p["rotor_id"]) or topics.default_rotor_id(self.get_namespace())
        self.stale_timeout_s = float(p["stale_timeout_s"])
        self.event_hold_s = float(p["event_hold_s"])
        self.period_s = float(p["diagnostics_period_s"])
        self.publish_image = bool(p["publish_image"])
        self.colormap = str(p["image_colormap"])
        self.db_range = float(p["image_dynamic_range_db"])
        self.figure_period_s = float(p["hhs_figure_period_s"])
        self._last_figure = -math.inf
        mode = str(p["channel_mode"])
        if mode not in P.CHANNEL_MODES:
            raise ValueError(f"channel_mode = {mode!r} is invalid: allowed one of {', '.join(P.CHANNEL_MODES)}")
        self.pipe = MonitorPipeline(det, revolutions=int(p["revolutions"]),
                                    torsional_hz=float(p["torsional_hz"]) or None,
                                    channels=P.CHANNEL_MODES[mode] or None,
                                    hhs_max_order=float(p["hhs_max_order"]), hhs_n_freq=int(p["hhs_n_freq"]),
                                    hhs_time_bin=int(p["hhs_time_bin"]), probes=P.probes_from(p),
                                    zone_limits=limits_from_params({n: v for n, v in p.items()
                                                                    if n.startswith("zones.")}))
        self.recorder = None
        self.record_path = str(p["record"])
        self.record_hhs = bool(p["record_hhs"])
        self.record_input = bool(p["record_input"]) and bool(self.record_path)
        if self.record_path:
            from msgs_util.mcap_write import McapRecorder

            self.recorder = McapRecorder(self.record_path)       # + the probe geometry at start (for analyze)
            self.recorder.add_metadata(PROBES_METADATA, self.pipe.probes.to_metadata())

        qos = qos or CHUNK_QOS
        self.pub_diag = self.create_publisher(DiagnosticArray, M.DIAGNOSTICS_TOPIC, DEFAULT_QOS)
        self.pub_fault = self.create_publisher(String, M.FAULT_TOPIC, FAULT_QOS)
        self.pub_hhs = self.create_publisher(Image, M.HHS_TOPIC, DEFAULT_QOS)
        self.pub_figure = self.create_publisher(Image, topics.HHS_FIGURE_TOPIC, DEFAULT_QOS)
        self.sub = self.create_subscription(Float64MultiArray, VIBRATION_TOPIC, self._on_chunk, qos, raw=True)
        self.sub_truth = None
        if self.record_input:
            self.sub_truth = self.create_subscription(Float64MultiArray, GROUND_TRUTH_TOPIC, self._on_truth, qos,
                                                      raw=True)
        #: the resolved names (namespace and remapping applied): what is recorded
        self.names = {M.DIAGNOSTICS_TOPIC: self.pub_diag.topic_name, M.FAULT_TOPIC: self.pub_fault.topic_name,
                      M.HHS_TOPIC: self.pub_hhs.topic_name, topics.HHS_FIGURE_TOPIC: self.pub_figure.topic_name,
                      VIBRATION_TOPIC: self.sub.topic_name,
                      GROUND_TRUTH_TOPIC: topics.resolve(GROUND_TRUTH_TOPIC, self.get_namespace())
                      if self.sub_truth is None else self.sub_truth.topic_name}
        self.vib_topic = self.names[VIBRATION_TOPIC]
        if self.recorder is not None:
            from msgs_util.mcap_write import qos_profile_yaml

            reg = [(M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, qos_profile_yaml(depth=10)),
                   (M.FAULT_TOPIC, M.STRING_TYPE, qos_profile_yaml(durability="transient_local",
                                                                  depth=topics.FAULT_QOS.depth))]
            if self.record_hhs:
                reg.append((M.HHS_TOPIC, M.IMAGE_TYPE, qos_profile_yaml(depth=10)))
                if self.figure_period_s > 0:
                    reg.append((topics.HHS_FIGURE_TOPIC, M.IMAGE_TYPE, qos_profile_yaml(depth=10)))
            if self.record_input:
                reg += [(t, MSG_TYPE, qos_profile_yaml(depth=1000)) for t in (VIBRATION_TOPIC, GROUND_TRUTH_TOPIC)]
            for topic, type_name, q in reg:
                self.recorder.register_topic(self.names[topic], type_name, qos_profiles=q)

        self.n_malformed = 0
        self.latencies = deque(maxlen=1000)        # s, chunk source timestamp -> diagnostics
        self.busy_s = 0.0                          # wall time spent in the chunk callback
        #: the input-stream status' events, held event_hold_s of wall time (steady clock)
        self.held_events = EventHold(self.pipe, self.event_hold_s)
        self._last_result = None
        self._last_rx: float | None = None
        self._t_start = time.monotonic()
        self._last_pub = 0.0
        self._stale = False

        self.add_pre_set_parameters_callback(self._coerce_params)
        self.add_on_set_parameters_callback(self._validate_params)
        self.add_post_set_parameters_callback(self._apply_params)
        # staleness is wall time: on the steady clock, so that it fires when /clock stops (use_sim_time)
        self.create_timer(_TICK_S, self._on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"monitoring {self.vib_topic} as {self.hardware_id}: windows of {self.pipe.revolutions} revolutions, torsional "
            f"natural frequency {'estimated from the data' if self.pipe.torsional_hz is None else f'{self.pipe.torsional_hz:g} Hz'}"
            f", channels {mode}, {self.pipe.probes.text()}"
            + (f", baseline from {p['baseline_file']}" if p["baseline_file"] else "")
            + (f", recording to {self.record_path}" if self.recorder else ""))

    # ------------------------------------------------------------------ parameters

    def _coerce_overrides(self) -> None:
        """``-p stale_timeout_s:=3`` (an integer) for a double parameter is taken as 3.0 (likewise
        ``[20, 500]`` for a double array)."""
        overrides = getattr(self, "_parameter_overrides", None)
        if isinstance(overrides, dict):
            for name in list(overrides):
                overrides[name] = _coerce(overrides[name])

    def _coerce_params(self, params):
        return [_coerce(q) for q in params]

    def _validate_params(self, params):
        changes = {q.name: q.value for q in params}
        if "image_colormap" in changes:
            try:
                hhs_rgb([[1.0]], colormap=str(changes["image_colormap"]))
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if P.PROBES & changes.keys():
            try:
                P.probes_from({**{n: self.get_parameter(n).value for n in P.PROBES}, **changes})
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        det = {n: v for n, v in changes.items() if n in P.DETECTOR}
        if det:
            values = {n: self.get_parameter(n).value for n in P.DETECTOR}
            values.update(det)
            try:
                detector_config_from(values)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_params(self, params):
        changes = {q.name: q.value for q in params}
        if any(n in P.DETECTOR for n in changes):
            cfg = detector_config_from({n: self.get_parameter(n).value for n in P.DETECTOR})
            self.pipe.config = cfg                 # features of the next window
            self.pipe.detector.config = cfg        # thresholds; the hysteresis state is kept
            self.get_logger().info("detector: " + ", ".join(f"{k}={v}" for k, v in changes.items()
                                                             if k in P.DETECTOR))
        if P.PROBES & changes.keys():              # the next window is turned with the new geometry
            self.pipe.probes = P.probes_from({n: self.get_parameter(n).value for n in P.PROBES})
        if "rotor_id" in changes:
            self.hardware_id = str(changes["rotor_id"]) or topics.default_rotor_id(self.get_namespace())
        if "event_hold_s" in changes:
            self.held_events.hold = self.event_hold_s = float(changes["event_hold_s"])
        for name, attr, conv in (("stale_timeout_s", "stale_timeout_s", float), ("publish_image", "publish_image", bool),
                                 ("image_colormap", "colormap", str), ("image_dynamic_range_db", "db_range", float),
                                 ("hhs_figure_period_s", "figure_period_s", float)):
            if name in changes:
                setattr(self, attr, conv(changes[name]))

    # ------------------------------------------------------------------ input

    def _on_truth(self, data: bytes, info) -> None:
        if self.recorder is not None:
            self.recorder.add_raw(self.names[GROUND_TRUTH_TOPIC], MSG_TYPE, data, time.time_ns(), _source_ns(info))

    def _on_chunk(self, data: bytes, info) -> None:
        """Raw CDR of one chunk; ``info`` (rclpy MessageInfo) has its source timestamp (latency)."""
        t0 = time.perf_counter()
        self._last_rx = time.monotonic()
        src_ns = _source_ns(info)
        if self._stale:
            self._stale = False
            self.get_logger().info(f"data on {self.vib_topic} again")
        if self.recorder is not None and self.record_input:
            self.recorder.add_raw(self.vib_topic, MSG_TYPE, data, time.time_ns(), src_ns)
        try:
            chunk = chunk_from_cdr(data)
        except Exception as exc:  # noqa: BLE001 - any undecodable message is reported, never raised
            self.n_malformed += 1
            e = {"kind": "malformed", "first_index": None, "count": 0,
                 "detail": f"not a valid chunk ({len(data)} bytes): {str(exc)[:300]}", "window": None}
            self.held_events.add(time.monotonic(), e)
            self._warn([e])
            self._publish_state()
            self.busy_s += time.perf_counter() - t0
            return
        results = self.pipe.feed(chunk)
        loud = self._collect_events()
        for r in results:
            self._publish_window(r, src_ns)
        if loud and not results:
            self._publish_state()
        self.busy_s += time.perf_counter() - t0

    def _warn(self, events) -> bool:
        """Log the events that make the input-stream status WARN; True if there is one."""
        for e in events:
            if not is_quiet_event(e):
                self.get_logger().warning(f"input: {M.event_text(e)}", throttle_duration_sec=1.0)
        return loud(events)

    def _collect_events(self) -> bool:
        """Hold the pipeline's new events; True if any makes the stream status WARN."""
        return self._warn(self.held_events.take_new(self.pipe, time.monotonic()))

    def _recent_events(self) -> list:
        return self.held_events.held(time.monotonic())

    def counts(self) -> dict:
        lat = sorted(self.latencies)
        return M.pipeline_counts(self.pipe, malformed_messages=self.n_malformed,
                                 latency_median_ms=round(lat[len(lat) // 2] * 1e3, 3) if lat else "n/a")

    # ------------------------------------------------------------------ output

    def _stamp_ns(self) -> int:
        """Header stamps: the node's clock (ROS time: /clock with use_sim_time)."""
        return self.get_clock().now().nanoseconds

    def _publish_window(self, r, src_ns: int | None) -> None:
        now_ns, stamp_ns = time.time_ns(), self._stamp_ns()     # receive (log) time, header stamp
        latency = (now_ns - src_ns) * 1e-9 if src_ns else None
        if latency is not None:
            self.latencies.append(latency)
        counts = self.counts()
        self._last_result = r
        self._last_fault = {"time_s": round(r.t0 + r.n / r.fs, 6), "fault": r.decision, "window": r.index,
                            "confidence": round(M.confidence(r), 4)}
        self._send(self.pub_fault, M.FAULT_TOPIC, M.STRING_TYPE,
                   M.fault_fields(r, counts=counts, hardware_id=self.hardware_id, latency_s=latency), now_ns)
        self._send(self.pub_diag, M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE,
                   self._with_zone(M.diagnostics_fields(r, stamp_ns, hardware_id=self.hardware_id, counts=counts,
                                                        recent_events=self._recent_events(), latency_s=latency,
                                                        node_name=self.get_name()), r),
                   now_ns)
        if self.publish_image or (self.recorder is not None and self.record_hhs):
            self._send(self.pub_hhs if self.publish_image else None, M.HHS_TOPIC, M.IMAGE_TYPE,
                       hhs_image_fields(r, stamp_ns, colormap=self.colormap, dynamic_range_db=self.db_range),
                       now_ns, record=self.record_hhs)
        if self.figure_period_s > 0 and time.monotonic() - self._last_figure >= self.figure_period_s:
            self._last_figure = time.monotonic()
            self._publish_figure(r, now_ns, stamp_ns)
        self._last_pub = time.monotonic()

    def _with_zone(self, d: dict, r) -> dict:
        """Add the window's shaft-vibration status (zone, S_pp in um, limits: zones.zone_status)."""
        if getattr(r, "zones", None):
            d["status"].append(zone_status(r.zones, hardware_id=self.hardware_id,
                                           status=topics.status_name(self.get_name(), topics.ZONE_TASK,
                                                                   self.hardware_id)))
        return d

    def _publish_figure(self, r, now_ns: int, stamp_ns: int) -> None:
        from hht_monitor_node.hhs_figure import hhs_figure_rgb

        rgb = hhs_figure_rgb(r, colormap=self.colormap, dynamic_range_db=self.db_range,
                             title=f"{self.hardware_id}: HHS lateral y, window {r.index}: {r.decision}")
        h, w = rgb.shape[:2]
        fields = {"header": {"stamp": M.time_fields(stamp_ns), "frame_id": "hht_monitor_hhs"},
                  "height": h, "width": w, "encoding": "rgb8", "is_bigendian": 0, "step": 3 * w,
                  "data": rgb.tobytes()}
        self._send(self.pub_figure, topics.HHS_FIGURE_TOPIC, M.IMAGE_TYPE, fields, now_ns, record=self.record_hhs)

    def _send(self, pub, topic: str, type_name: str, fields_: dict, now_ns: int, *, record: bool = True) -> None:
        """Publish ``fields_`` (``pub`` None: only record) as the CDR bytes the results MCAP holds too
        (:func:`~hht_monitor_node.result_cdr.encode_result`; rclpy publishes bytes as they are)."""
        data = encode_result(type_name, fields_)
        if pub is not None:
            pub.publish(data)
        if record and self.recorder is not None:
            self.recorder.add_raw(self.names[topic], type_name, data, now_ns)

    def _publish_state(self) -> None:
        """Diagnostics between windows: STALE, waiting, or the last window again (current counts)."""
        now_ns, stamp_ns = time.time_ns(), self._stamp_ns()
        counts = self.counts()
        name = self.get_name()
        if self._stale:
            silent = None if self._last_rx is None else time.monotonic() - self._last_rx
            last = None if self._last_result is None else M.window_status(self._last_result,
                                                                          hardware_id=self.hardware_id)
            d = M.stale_diagnostics_fields(stamp_ns, silent, hardware_id=self.hardware_id, counts=counts, last=last,
                                           node_name=name, topic=self.vib_topic)
        elif self._last_result is None:
            none_yet = self._last_rx is None
            msg = f"no data yet on {self.vib_topic}" if none_yet else \
                f"filling the first window ({self.pipe.pending_samples} samples)"
            d = M.waiting_diagnostics_fields(stamp_ns, hardware_id=self.hardware_id, counts=counts,
                                             recent_events=self._recent_events(), message=msg, node_name=name,
                                             level=M.STALE if none_yet else M.OK)
        else:
            d = self._with_zone(M.diagnostic_array(
                [M.window_status(self._last_result, hardware_id=self.hardware_id, counts=counts, node_name=name),
                 M.stream_status(self._recent_events(), hardware_id=self.hardware_id, counts=counts,
                                 node_name=name)], stamp_ns), self._last_result)
        self._send(self.pub_diag, M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, d, now_ns)
        self._last_pub = time.monotonic()

    def _on_timer(self) -> None:
        now = time.monotonic()
        ref = self._last_rx if self._last_rx is not None else self._t_start
        if not self._stale and now - ref > self.stale_timeout_s:
            self._stale = True
            self.get_logger().warning(f"no data on {self.vib_topic} for {now - ref:.1f} s: diagnostics STALE")
            self._publish_state()
            if self._last_rx is not None:     # the decision so far is no longer current: say so on the fault topic
                self._send(self.pub_fault, M.FAULT_TOPIC, M.STRING_TYPE, M.stale_fault_fields(
                    now - ref, getattr(self, "_last_fault", None), hardware_id=self.hardware_id, topic=self.vib_topic,
                    stamp_s=round(self._stamp_ns() * 1e-9, 9)), time.time_ns())
        elif now - self._last_pub >= self.period_s:
            self._publish_state()
        if self.recorder is not None:
            self.recorder.flush()

    def close(self) -> None:
        """The node's own cleanup (``run_node`` calls it before ``destroy_node``): the recording closed
        (summary written), the final counts logged; idempotent."""
        rec, self.recorder = self.recorder, None
        if rec is not None:
            rec.close()
            self._say(f"recorded {rec.message_count} messages to {self.record_path}")
        if not getattr(self, "_closed", False):
            self._closed = True
            c = self.counts()
            self._say(f"{c['windows_analysed']} windows analysed, {c['windows_discarded']} discarded, "
                      f"{c['samples_received']} samples, {c['events_total']} events, {self.n_malformed} malformed "
                      f"messages; median latency {c['latency_median_ms']} ms")

    def _say(self, text: str) -> None:
        """Log; after a signal shut the context down (no /rosout any more) on stderr."""
        if self.context.ok():
            self.get_logger().info(text)
        else:
            print(f"[INFO] [{self.get_name()}]: {text}", file=sys.stderr, flush=True)

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def _coerce(q: Parameter) -> Parameter:
    if q.name in P.DOUBLES and q.type_ == Parameter.Type.INTEGER:
        return Parameter(q.name, Parameter.Type.DOUBLE, float(q.value))
    if q.name in P.DOUBLE_ARRAYS and q.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(q.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in q.value])
    return q


def _source_ns(info) -> int | None:
    if isinstance(info, dict):
        v = info.get("source_timestamp")
        return int(v) if v else None
    return None


# --------------------------------------------------------------------------- main

def _usage() -> str:
    lines = ["usage: hht_monitor_node [--params-yaml | --params-table] [--ros-args [--params-file FILE.yaml] "
             "[-p NAME:=VALUE ...]]", "", __doc__.split("\n\n")[0], "",
             "  --params-yaml   print a params file with every default and exit",
             "  --params-table  print the parameters as a Markdown table (docs/detector.md) and exit",
             "", "parameters (default; constraints):"]
    for s in param_specs():
        lines.append(f"  {s.name} ({s.default!r}; {s.constraints})")
        lines.append(f"      {s.description}")
    return "\n".join(lines)


class _BadParameter(ValueError):
    """A parameter the node cannot start with (raised only while it is built)."""


def _make_node() -> HhtMonitorNode:
    try:
        return HhtMonitorNode()
    except (ValueError, ParameterException) as exc:     # McapError (record path) is a ValueError too
        raise _BadParameter(str(exc)) from None


def main(args=None) -> int:
    """Jazzy pattern (``msgs_util.signals.run_node``): init, node, spin, bounded clean shutdown on Ctrl-C /
    SIGTERM (the recording is closed first). Returns the exit code."""
    argv = list(sys.argv if args is None else args)
    own, _ = split_ros_args(argv)
    if any(a in ("-h", "--help") for a in own):
        print(_usage())
        return 0
    if "--params-yaml" in own:
        print(params_yaml(), end="")
        return 0
    if "--params-table" in own:
        print(P.parameter_table_markdown())
        return 0
    return run_node(rclpy, _make_node, prog="hht_monitor_node", argv=argv,
                    errors={_BadParameter: (2, "invalid parameter")})


if __name__ == "__main__":
    sys.exit(main())
