"""``rotor_sim_node``: the streaming rotor simulator as a ROS 2 node (a thin adapter).

Parameters -> :class:`~rotor_sim_node.model.config.RotorConfig` -> the streaming
stepper (``rotor_sim_node.model.simulate.Stream``) -> messages. No physics here.

Topics (wire format: ``msgs_util.chunk``, ``std_msgs/msg/Float64MultiArray``):

* ``rotor/vibration``: shaft angle, lateral y / z, torsion; ``chunk_samples`` per message, each stamped
  with the clock's time of its first sample (``stamp``: the simulated time when publishing /clock).
* ``rotor/ground_truth``: contact, crack open fraction, penetration, normal force.
* ``/clock`` (``publish_clock``): the simulation time after each chunk.
* ``/diagnostics``: status ``<node name>: <rotor_id> realtime`` (``rotor_sim_node: r1 realtime``),
  hardware_id the ``rotor_id`` parameter (default: the namespace, or ``rotor``); STALE until the first sample is out, WARN when behind real time;
  published every second and at once when its level changes. Its message and the value
  ``period_revolutions`` say which attractor the motion is on: the period of y, z and the twist
  over the last 16 revolutions (``rotor_sim_node.model.periodicity``; 0 not periodic, empty not
  known yet), so a run-time change of the clearance or the unbalance shows its effect.

The chunk topics are relative: started in namespace ``/r1`` (``--ros-args -r __ns:=/r1``)
the node publishes ``/r1/rotor/vibration``; ``/diagnostics`` and ``/clock`` are absolute.

QoS of the two chunk topics (:data:`CHUNK_QOS`): the sensor-data profile
(``qos_profile_sensor_data``: KEEP_LAST 5, BEST_EFFORT, VOLATILE) may drop
samples, and no sample may be lost, so the node publishes RELIABLE with a
KEEP_LAST depth of 1000 chunks (about 17 s at 1X = 14.64 Hz, 90 samples a
chunk), VOLATILE. A RELIABLE writer matches both RELIABLE and BEST_EFFORT
readers; a subscriber that must not lose samples uses the same profile.
With ``real_time_factor`` 0 the node runs as fast as the readers acknowledge:
every depth/4 chunks it waits (``wait_for_all_acked``, at most 2 s) so that a
slow subscriber does not fall out of the history.

Parameters: every config field (dotted names, see ``rotor_sim_node.params``),
read-only except speed_hz, rub.clearance_m and unbalance.*, which are applied
to the running stream; plus the node's own (``case``, ``model``, ``rotor_id``,
``real_time_factor``, ``chunk_samples``, ``publish_clock``, ``duration_s``,
``wait_for_subscribers``, ``max_lag_s``, ``output_rate_hz``, ``max_accel_hz_s``). A change of
``speed_hz`` is a ramp at ``max_accel_hz_s`` at the fixed rate ``output_rate_hz``
(``rotor_sim_node.model.speed_stream``; docs/runup.md). ``python -m rotor_sim_node.node --help``
lists them.
"""
from __future__ import annotations

import importlib
import math
import sys
import time
from typing import Callable

import rcl_interfaces.msg as rcl_msg
import rclpy
import rclpy.executors  # noqa: F401  (run_node: ExternalShutdownException)
import rclpy.qos
import rclpy.signals  # noqa: F401
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.impl import implementation_singleton  # noqa: F401  (run_node: RCLError)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from msgs_util import topics
from msgs_util.cdr import chunk_to_cdr
from msgs_util.signals import run_node, split_ros_args
from msgs_util.topics import GROUND_TRUTH_TOPIC, VIBRATION_TOPIC
from rotor_sim_node.chunks import stream_to_chunks
from rotor_sim_node.model.config import ConfigError, RotorConfig, preset
from rotor_sim_node.model.periodicity import MAX_PERIOD, SAMPLES_PER_REV, PeriodTracker, rim_motion
from rotor_sim_node.params import (
    MODELS,
    RUNTIME,
    all_specs,
    config_from_params,
    node_specs,
)

__all__ = ["RotorSimNode", "CHUNK_QOS", "main", "STATUS_NAME"]

STATUS_NAME = topics.REALTIME_STATUS
_TICK_S = 0.005            # pacing timer period at real_time_factor > 0
_BUDGET_S = 0.1            # at most this much wall time of stepping per timer callback
_OWN = frozenset(s.name for s in node_specs())
_MODEL_NAMES = tuple(s.name for s in all_specs() if s.name not in _OWN)
_DOUBLES = frozenset(s.name for s in all_specs() if isinstance(s.default, float))

#: Profile of /rotor/vibration and /rotor/ground_truth (see the module docstring).
_MATCH_GRACE_S = 1.0      # see RotorSimNode._ready

CHUNK_QOS = topics.CHUNK_QOS.to_rclpy(rclpy.qos)


def _default_stream(cfg: RotorConfig, model: str, output_rate_hz: float = 0.0, max_accel_hz_s: float = 0.0):
    """The model's stepper: speed changes ramp at a fixed output rate (``speed_stream.make_stream``)."""
    from rotor_sim_node.model.speed_stream import make_stream

    return make_stream(cfg, model, output_rate_hz=output_rate_hz, max_accel_hz_s=max_accel_hz_s)


def _warmup(stream) -> None:
    """Compile (or load from numba's cache) the kernels before the timer starts."""
    fn = getattr(stream, "warmup", None)
    if callable(fn):
        fn()
        return
    if type(stream).__module__ != "rotor_sim_node.model.simulate":
        return
    for name in ("rotor_sim_node.model.simulate", "rotor_sim_node.model._kernels",
                 "rotor_sim_node.model._crack_kernels"):
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        if callable(getattr(mod, "warmup", None)):
            mod.warmup()


try:
    from rotor_sim_node.model.simulate import SimulationDiverged as _Diverged
except ImportError:   # pragma: no cover - older model packages
    class _Diverged(Exception):
        pass


def _duration(seconds: float) -> Duration:
    return Duration(nanoseconds=int(seconds * 1e9))


class RotorSimNode(Node):
    """Parameters, pacing, messages and diagnostics around a streaming stepper.

    ``stream_factory(cfg, model)`` builds the stepper (default: ``Stream``);
    ``qos`` is the profile of the chunk topics (default :data:`CHUNK_QOS`).
    """

    def __init__(self, *, stream_factory: Callable | None = None, qos=None,
                 node_name: str = "rotor_sim_node", **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        self._steady = RosClock(clock_type=ClockType.STEADY_TIME)   # pacing, 1 Hz diagnostics: whatever use_sim_time
        self._coerce_overrides()
        specs = {s.name: s for s in node_specs()}
        case = self.declare_parameter("case", "", specs["case"].to_descriptor(rcl_msg)).value
        base = preset("paper", case) if case else RotorConfig()
        for spec in all_specs(base):
            if spec.name != "case":
                self.declare_parameter(spec.name, spec.default, spec.to_descriptor(rcl_msg))
        model = self.get_parameter("model").value
        if model not in MODELS:
            raise ConfigError(f"model = {model!r} is invalid: allowed one of {', '.join(map(repr, MODELS))}")
        self.model = model
        self.config = config_from_params(self._model_values()).replace(**{"integration.model": model})
        self.rtf = float(self.get_parameter("real_time_factor").value)
        self.chunk_samples = int(self.get_parameter("chunk_samples").value)
        self.max_lag_s = float(self.get_parameter("max_lag_s").value)
        self.duration_s = float(self.get_parameter("duration_s").value)
        self.wait_for = int(self.get_parameter("wait_for_subscribers").value)
        self.rotor_id = str(self.get_parameter("rotor_id").value) or topics.default_rotor_id(self.get_namespace())
        self._diag_level = None          # level of the last published status
        # which attractor the motion is on: period (revolutions) of the disc's y, z and rim twist, last 16
        self.period = PeriodTracker(3, common_scale=True)

        t = time.monotonic()
        self.stream = stream_factory(self.config, model) if stream_factory else _default_stream(
            self.config, model, float(self.get_parameter("output_rate_hz").value),
            float(self.get_parameter("max_accel_hz_s").value))
        _warmup(self.stream)
        self.get_logger().info(
            f"{model} model ready in {time.monotonic() - t:.1f} s: speed {self.config.speed_hz} Hz, "
            f"fs {self.fs:g} Hz, crack {self.config.crack.enabled}, rub {self.config.rub.enabled}, "
            f"real_time_factor {self.rtf:g}")

        qos = qos or CHUNK_QOS
        self.pub_vib = self.create_publisher(Float64MultiArray, VIBRATION_TOPIC, qos)
        self.pub_truth = self.create_publisher(Float64MultiArray, GROUND_TRUTH_TOPIC, qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS_TOPIC, 10)
        self.pub_clock = (self.create_publisher(Clock, topics.CLOCK_TOPIC, 10)
                          if self.get_parameter("publish_clock").value else None)

        self.done = Future()          # completes after duration_s (if > 0)
        self.samples = 0
        self.chunks = 0
        self.slips = 0
        self.lag_s = 0.0
        self.busy_s = 0.0
        self._anchor = None           # (wall, sim time) the pacing counts from
        self._t_start = None          # sim time of the first published sample
        self._diag_prev = (time.monotonic(), self.stream.time_s, 0.0)
        self._timer = None
        self._finishing = None        # wall time the last chunk went out (duration_s > 0)
        self._unacked = 0             # chunks published at real_time_factor 0 since all were acknowledged
        self._ack_every = max(1, qos.depth // 4)

        self.add_pre_set_parameters_callback(self._coerce_params)
        self.add_on_set_parameters_callback(self._validate_params)
        self.add_post_set_parameters_callback(self._apply_params)
        self.create_timer(1.0, self._publish_diagnostics, clock=self._steady)
        self._start_timer()

    # ------------------------------------------------------------------ parameters

    @property
    def fs(self) -> float:
        """Sample rate of the stream (fixed, or 360 x speed for a stepper without ``sample_rate_hz``)."""
        return getattr(self.stream, "sample_rate_hz", None) or self.config.sample_rate_hz

    def _model_values(self) -> dict:
        return {n: self.get_parameter(n).value for n in _MODEL_NAMES}

    def _coerce_overrides(self) -> None:
        """``-p speed_hz:=15`` (an integer) for a double parameter is taken as 15.0."""
        overrides = getattr(self, "_parameter_overrides", None)
        if not isinstance(overrides, dict):
            return
        for name in _DOUBLES:
            p = overrides.get(name)
            if p is not None and p.type_ == Parameter.Type.INTEGER:
                overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(p.value))

    def _coerce_params(self, params):
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.name in _DOUBLES and p.type_ == Parameter.Type.INTEGER else p for p in params]

    def _validate_params(self, params):
        changes = {p.name: p.value for p in params if p.name in _MODEL_NAMES}
        for name in changes:
            if name not in RUNTIME:
                return SetParametersResult(successful=False,
                                           reason=f"{name} cannot change while the node runs (restart it)")
        if changes:
            try:
                self.config.replace(**changes)
                check = getattr(self.stream, "check_speed", None)
                if "speed_hz" in changes and callable(check):
                    check(changes["speed_hz"])
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_params(self, params):
        changes = {p.name: p.value for p in params}
        model = {k: v for k, v in changes.items() if k in RUNTIME}
        if model:
            self.config = self.config.replace(**model)
            if "speed_hz" in model:
                self.stream.set_speed(self.config.speed_hz)
            if "rub.clearance_m" in model:
                self.stream.set_clearance(self.config.rub.clearance_m)
            if "unbalance.eccentricity_m" in model or "unbalance.phase_deg" in model:
                self.stream.set_unbalance(self.config.unbalance.eccentricity_m, self.config.unbalance.phase_deg)
            self._anchor = None           # pace from here at the new sample rate
            self.get_logger().info("applied " + ", ".join(f"{k}={v}" for k, v in model.items()))
        if "rotor_id" in changes:
            self.rotor_id = str(changes["rotor_id"]) or topics.default_rotor_id(self.get_namespace())
        if "chunk_samples" in changes:
            self.chunk_samples = int(changes["chunk_samples"])
        if "max_lag_s" in changes:
            self.max_lag_s = float(changes["max_lag_s"])
        if "max_accel_hz_s" in changes and hasattr(self.stream, "max_accel_hz_s"):
            self.stream.max_accel_hz_s = float(changes["max_accel_hz_s"])     # the next speed change
        if "real_time_factor" in changes:
            was_zero = self.rtf == 0.0
            self.rtf = float(changes["real_time_factor"])
            self._anchor = None
            if was_zero != (self.rtf == 0.0):
                self._start_timer()

    # ------------------------------------------------------------------ stepping

    def _start_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(_TICK_S if self.rtf > 0 else 0.0, self._tick, clock=self._steady)

    def _ready(self) -> bool:
        """True once ``wait_for_subscribers`` readers are matched on /rotor/vibration.

        Discovery is not symmetric: the publisher can see a reader before that reader has
        matched the publisher (and a recorder's second topic may match a little later), and
        what is sent in between is lost to it. So sample 0 goes out only ``_MATCH_GRACE_S``
        after the readers are there.
        """
        if self._t_start is not None:
            return True
        if self.pub_vib.get_subscription_count() < self.wait_for:
            self._matched_at = None
            return False
        now = time.monotonic()
        if self.wait_for > 0:
            if getattr(self, "_matched_at", None) is None:
                self._matched_at = now
            if now - self._matched_at < _MATCH_GRACE_S:
                return False
        self._t_start = self.stream.time_s
        return True

    def _publish_chunk(self) -> None:
        n = self.chunk_samples
        if self.duration_s > 0:
            left = int(math.ceil((self._t_start + self.duration_s - self.stream.time_s) * self.fs - 1e-6))
            n = max(1, min(n, left))
        t = time.monotonic()
        out = self.stream.next(n)
        self.busy_s += time.monotonic() - t
        self._track_period(out)
        vib, truth = stream_to_chunks(out, self.fs, self._stamp_ns(float(out["time_s"][0])))
        self.pub_vib.publish(chunk_to_cdr(vib))
        self.pub_truth.publish(chunk_to_cdr(truth))
        if self.pub_clock is not None:
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(int(round(self.stream.time_s * 1e9)), 10**9)
            self.pub_clock.publish(msg)
        self.samples += vib.n
        self.chunks += 1

    def _stamp_ns(self, sim_t: float | None = None) -> int:
        """The clock's time of the sample at simulated time ``sim_t`` (None: now). Publishing /clock, this node
        is the clock: the simulated time itself. Else the node's clock: now, less the wall time since the
        sample was due by the pacing (real_time_factor > 0; at 0 a sample is due when computed)."""
        if self.pub_clock is not None:
            return int(round((self.stream.time_s if sim_t is None else sim_t) * 1e9))
        now = self.get_clock().now().nanoseconds
        if sim_t is None or self.rtf <= 0 or self._anchor is None:
            return now
        wall0, sim0 = self._anchor
        return now - int(round((time.monotonic() - (wall0 + (sim_t - sim0) / self.rtf)) * 1e9))

    def _track_period(self, out: dict) -> None:
        """Feed the period tracker while the samples are one per shaft degree (a constant speed whose
        360 x speed is the sample rate); forget the revolutions otherwise."""
        speed = float(getattr(self.stream, "speed_hz", self.config.speed_hz))
        if abs(self.fs - SAMPLES_PER_REV * speed) <= 1e-9 * self.fs and "torsional_rad" in out:
            self.period.feed(rim_motion(out["lateral_y_m"], out["lateral_z_m"], out["torsional_rad"],
                                        self.config.disc.radius_m))
        else:
            self.period.reset()

    def _period_text(self) -> str:
        p = self.period.period
        if p is None:
            return f"period: not known yet ({2 * MAX_PERIOD} revolutions at one sample per degree needed)"
        return f"period {p} revolution{'s' if p > 1 else ''}" if p else f"not periodic (no period <= {MAX_PERIOD})"

    def _finished(self) -> bool:
        """All samples with t < t_start + duration_s are out (the next one is at or after the end)."""
        return self.duration_s > 0 and self.stream.time_s >= self._t_start + self.duration_s - 1e-6 / self.fs

    def _finish(self) -> None:
        """After the last chunk: wait (spinning) until the readers acknowledged it, at most 5 s."""
        if self._finishing is None:
            self._finishing = time.monotonic()
            self.get_logger().info(f"published {self.samples} samples ({self.duration_s:g} s)")
        acked = all(p.wait_for_all_acked(_duration(0.0)) for p in (self.pub_vib, self.pub_truth))
        if acked or time.monotonic() - self._finishing > 5.0:
            if not acked:
                self.get_logger().warning("not every subscriber acknowledged the last chunks")
            self._publish_diagnostics()
            self.done.set_result(True)

    def _tick(self) -> None:
        if self.done.done() or not self._ready():
            return
        if self._finishing is not None:
            self._finish()
            return
        now = time.monotonic()
        if self._anchor is None:
            self._anchor = (now, self.stream.time_s)
        if self.rtf == 0.0:
            while time.monotonic() - now < _BUDGET_S / 2 and not self._finished():
                self._publish_chunk()
                self._unacked += 1
                if self._unacked >= self._ack_every:      # let the readers keep up (no sample lost)
                    self.pub_vib.wait_for_all_acked(_duration(2.0))
                    self._unacked = 0
            if self.pub_vib.wait_for_all_acked(_duration(0.0)):
                self._unacked = 0
            self.lag_s = 0.0
        else:
            wall0, sim0 = self._anchor
            while not self._finished():
                target = sim0 + (time.monotonic() - wall0) * self.rtf
                if self.stream.time_s + self.chunk_samples / self.fs > target + 1e-9:
                    break
                if time.monotonic() - now > _BUDGET_S:
                    break
                self._publish_chunk()
            target = sim0 + (time.monotonic() - wall0) * self.rtf
            self.lag_s = max(0.0, target - self.stream.time_s - self.chunk_samples / self.fs) / self.rtf
            if self.max_lag_s > 0 and self.lag_s > 4 * self.max_lag_s:
                self.slips += 1
                self.get_logger().warning(f"{self.lag_s:.2f} s behind real time: pacing reset "
                                          f"(slip {self.slips}; the samples stay contiguous)")
                self._anchor = None
        if self._finished():
            self._finish()
        if self._level() != self._diag_level:
            self._publish_diagnostics()          # on every change, besides the 1 Hz timer

    # ------------------------------------------------------------------ diagnostics

    def _level(self) -> int:
        if self._t_start is None:
            return DiagnosticStatus.STALE
        if self.rtf > 0 and self.max_lag_s > 0 and self.lag_s > self.max_lag_s:
            return DiagnosticStatus.WARN
        return DiagnosticStatus.OK

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        wall_prev, sim_prev, busy_prev = self._diag_prev
        dt = max(now - wall_prev, 1e-9)
        achieved = (self.stream.time_s - sim_prev) / dt
        load = (self.busy_s - busy_prev) / dt
        self._diag_prev = (now, self.stream.time_s, self.busy_s)
        st = DiagnosticStatus(name=topics.status_name(self.get_name(), topics.REALTIME_TASK, self.rotor_id),
                              hardware_id=self.rotor_id)
        st.level = self._level()
        self._diag_level = st.level
        if st.level == DiagnosticStatus.STALE:
            st.message = (f"no data yet: waiting for {self.wait_for} subscriber(s) of {self.pub_vib.topic_name} "
                          f"({self.pub_vib.get_subscription_count()} now)")
        elif st.level == DiagnosticStatus.WARN:
            st.message = f"behind real time by {self.lag_s:.3f} s (achieved x{achieved:.2f}, wanted x{self.rtf:g})"
        else:
            st.message = ("done" if self.done.done() else (
                "as fast as possible" if self.rtf == 0 else "keeping up with real time")) + "; " + self._period_text()
        values = {
            "real_time_factor": self.rtf, "achieved_real_time_factor": round(achieved, 4),
            "lag_s": round(self.lag_s, 4), "compute_load": round(load, 4), "slips": self.slips,
            "max_lag_s": self.max_lag_s,
            "samples_published": self.samples, "chunks_published": self.chunks,
            "next_sample_index": int(self.stream.sample_index), "sim_time_s": round(self.stream.time_s, 6),
            "sample_rate_hz": self.fs, "speed_hz": self.config.speed_hz,
            "speed_now_hz": round(float(getattr(self.stream, "speed_hz", self.config.speed_hz)), 6),
            "model": self.model,
            "subscribers": self.pub_vib.get_subscription_count(),
            # 0: not periodic (chaotic, quasi-periodic or a transient); empty: not known yet
            "period_revolutions": "" if self.period.period is None else self.period.period,
        }
        st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(self._stamp_ns(), 10**9)
        self.pub_diag.publish(msg)


def _usage() -> str:
    lines = ["usage: rotor_sim_node [--ros-args [--params-file FILE.yaml] [-p NAME:=VALUE ...]]", "",
             __doc__.split("\n\n")[0], "", "parameters (default; constraints):"]
    for s in all_specs():
        lines.append(f"  {s.name} ({s.default!r}; {s.constraints})")
        lines.append(f"      {s.description}")
    return "\n".join(lines)


def main(args=None, *, stream_factory: Callable | None = None) -> int:
    """Jazzy pattern (``msgs_util.signals.run_node``): init, node, spin, bounded clean shutdown on Ctrl-C /
    SIGTERM. Returns the exit code."""
    argv = list(sys.argv if args is None else args)
    if any(a in ("-h", "--help") for a in split_ros_args(argv)[0]):
        print(_usage())
        return 0
    return run_node(rclpy, lambda: RotorSimNode(stream_factory=stream_factory), prog="rotor_sim_node", argv=argv,
                    errors={ConfigError: (2, "invalid parameter"), ParameterException: (2, "invalid parameter"),
                            _Diverged: (1, "the simulation diverged")})


if __name__ == "__main__":
    sys.exit(main())
