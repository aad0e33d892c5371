"""``rotor-hht bench-ros``: speed of the two ROS 2 nodes, live (a command that prints figures, not a test).

Both nodes run as separate processes (``rotor_sim_node`` with the reduced model,
``hht_monitor_node`` with its defaults) inside a private network namespace with only
loopback (the command re-executes itself under ``unshare -n`` when needed). This
process listens to ``/rotor/vibration`` (publish time and index of every chunk; real-time run only) and
``/diagnostics`` (publish time and last sample of every analysed window).

1. **Real time** (``real_time_factor`` 1, ``--seconds``): CPU use of each node =
   process CPU time (``/proc/<pid>/stat``, user + system) / wall time, over the
   stream after its first second (model building and imports excluded); target for
   the simulator <= 25 % of one core. Zero loss: the monitor's sample accounting.
   Latency: from the publish time of the chunk holding a window's last sample to
   the publish time of that window's diagnostics (DDS source timestamps, one clock),
   median and 95th percentile; target median <= 50 ms.
2. **Fast** (``--fast-rtf`` 10, ``--fast-seconds``): does the monitor keep up? At every
   simulator diagnostics (1 Hz), backlog = newest sample index published - last sample
   index analysed by then. Kept up: every window analysed, the backlog does not grow
   (least-squares slope < 1 % of the input sample rate) and the monitor's own latency
   (chunk published -> diagnostics published) stays bounded (median of the last third
   of the windows < 100 ms).

The helpers (:func:`ensure_netns`, :class:`LiveRun`, :func:`proc_cpu_s`,
:func:`proc_rss_mb`) also serve ``scripts/soak.py``.
"""
from __future__ import annotations

import bisect
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["register", "bench", "format_report", "ensure_netns", "LiveRun", "proc_cpu_s", "proc_rss_mb"]

FAULT_STATUS = "hht_monitor: rotor fault"
STREAM_STATUS = "hht_monitor: input stream"
_CLK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


# --------------------------------------------------------------------------- namespace, /proc

def ensure_netns(argv: list[str]) -> int | None:
    """None inside a private network namespace; else re-execute ``argv`` in one
    (:func:`rotor_sim_node.ros_cli.ensure_netns`)."""
    from rotor_sim_node.ros_cli import ensure_netns as _ensure
    return _ensure(argv)


def proc_cpu_s(pid: int) -> float | None:
    """User + system CPU time of a process, s (None if it is gone)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            parts = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(parts[11]) + int(parts[12])) / _CLK          # fields 14, 15: utime, stime


def proc_rss_mb(pid: int) -> float | None:
    """Resident set size of a process, MB (None if it is gone)."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


# --------------------------------------------------------------------------- one live run

class LiveRun:
    """rotor_sim_node + hht_monitor_node as processes; this process listens and samples /proc.

    >>> run = LiveRun("crack_rub", seconds=20, rtf=1.0)
    >>> run.run(on_sample=None)     # blocks until the stream ended and the monitor drained
    >>> run.summary()
    """

    def __init__(self, case: str = "crack_rub", seconds: float = 20.0, rtf: float = 1.0, *,
                 monitor_args: tuple = (), sample_period_s: float = 0.25, model: str = "reduced",
                 watch_chunks: bool = True):
        self.case, self.seconds, self.rtf, self.model = case, float(seconds), float(rtf), model
        self.watch_chunks = watch_chunks      # subscribe to /rotor/vibration here too (costs CPU at 10x)
        self.monitor_args = list(monitor_args)
        self.sample_period_s = sample_period_s
        self.fs = None
        self.chunks = []            # (first index, last index, source ns, receive monotonic)
        self.windows = []           # dict per analysed window (from the rotor-fault status)
        self.stream_values = {}
        self.fault_values = {}
        self.samples = []           # (monotonic, sim cpu s, mon cpu s, sim rss MB, mon rss MB)
        self.sim_points = []        # (monotonic, next sample index) from the simulator's diagnostics
        self.sim_values = []        # their key-values
        self.t_first = self.t_last = None
        self.logs = {}

    # -- callbacks
    def _on_chunk(self, data: bytes, info) -> None:
        from msgs_util.packing import chunk_from_cdr

        c = chunk_from_cdr(data)
        now = time.monotonic()
        self.fs = c.fs
        self.t_first = self.t_first or now
        self.t_last = now
        self.chunks.append((c.first_index, c.end_index - 1, int(info["source_timestamp"]), now))

    def _on_diag(self, msg, info) -> None:
        now = time.monotonic()
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if st.name == FAULT_STATUS:
                self.fault_values = values
                if "last_sample" in values and values.get("decision") not in ("stale", "none"):
                    last = int(values["last_sample"])
                    if not self.windows or self.windows[-1]["last_sample"] != last:
                        self.windows.append({"last_sample": last, "window": int(values["window"]),
                                             "decision": values["decision"], "source_ns": int(info["source_timestamp"]),
                                             "received": now,
                                             "processing_ms": float(values["processing_ms"]),
                                             "monitor_latency_ms": _float(values.get("latency_ms"))})
            elif st.name == STREAM_STATUS:
                self.stream_values = values
            elif st.name == "rotor_sim: realtime" and "next_sample_index" in values:
                self.fs = float(values["sample_rate_hz"])
                idx = int(values["next_sample_index"])
                if int(values.get("samples_published", 0)) > 0:
                    if not self.watch_chunks:          # else the chunks seen here give the times
                        if not self.sim_points:
                            self.t_first = now
                        if not self.sim_points or idx > self.sim_points[-1][1]:
                            self.t_last = now
                    self.sim_points.append((now, idx))
                    self.sim_values.append(values)

    def _newest_index(self) -> int:
        """Index of the newest sample published (from the chunks seen here, else the simulator's diagnostics)."""
        if self.chunks:
            return self.chunks[-1][1]
        return self.sim_points[-1][1] - 1 if self.sim_points else -1

    # -- the run
    def run(self, on_sample=None, startup_timeout: float = 180.0) -> "LiveRun":
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from std_msgs.msg import Float64MultiArray

        from hht_monitor_node.node import CHUNK_QOS

        log_dir = Path(tempfile.mkdtemp(prefix="rotor_hht-bench-"))
        rclpy.init()
        node = rclpy.create_node("rotor_hht_bench")
        if self.watch_chunks:
            node.create_subscription(Float64MultiArray, "/rotor/vibration", self._on_chunk, CHUNK_QOS, raw=True)
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)
        procs = {}
        try:
            for name, cmd in (
                    ("monitor", [sys.executable, "-m", "hht_monitor_node.node", "--ros-args", *self.monitor_args]),
                    ("sim", [sys.executable, "-m", "rotor_sim_node.node", "--ros-args", "-p", f"case:={self.case}",
                             "-p", f"model:={self.model}", "-p", f"duration_s:={self.seconds}",
                             "-p", f"real_time_factor:={self.rtf}",
                             "-p", f"wait_for_subscribers:={2 if self.watch_chunks else 1}"])):
                self.logs[name] = log_dir / f"{name}.log"
                procs[name] = subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                                               stderr=open(self.logs[name], "wb"))  # noqa: SIM115
            self.pids = {n: p.pid for n, p in procs.items()}
            sim, mon = procs["sim"], procs["monitor"]
            deadline = time.monotonic() + startup_timeout
            while self._newest_index() < 0 and sim.poll() is None and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            next_sample = 0.0
            end = time.monotonic() + self.seconds / self.rtf + 120.0
            n_win = None
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.01)
                now = time.monotonic()
                if now >= next_sample:
                    next_sample = now + self.sample_period_s
                    s = (now, proc_cpu_s(sim.pid), proc_cpu_s(mon.pid), proc_rss_mb(sim.pid), proc_rss_mb(mon.pid))
                    self.samples.append(s)
                    if on_sample is not None:
                        on_sample(self, s)
                if mon.poll() is not None:
                    break
                if sim.poll() is not None:
                    if n_win is None:
                        n_win = int(math.ceil(self.seconds * (self.fs or 1) - 1e-6)) // self._window_samples()
                        drain_end = now + 15.0
                    if len(self.windows) >= n_win and self.stream_values.get("samples_received") == str(
                            self._newest_index() + 1) or now > drain_end:
                        break
            self.t_end = time.monotonic()
            self.rc = {n: p.poll() for n, p in procs.items()}
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.terminate()
            for p in procs.values():
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
            node.destroy_node()
            rclpy.try_shutdown()
        return self

    def _window_samples(self) -> int:
        revs = 4
        for i, a in enumerate(self.monitor_args):
            if a.startswith("revolutions:="):
                revs = int(a.split("=", 1)[1])
        return 360 * revs

    # -- figures
    def cpu_share(self, which: int, skip_s: float = 1.0) -> float | None:
        """CPU time / wall time of the sim (1) or the monitor (2) over the stream after ``skip_s``."""
        if self.t_first is None:
            return None
        pts = [s for s in self.samples if self.t_first + skip_s <= s[0] <= (self.t_last or s[0])
               and s[which] is not None]
        if len(pts) < 2 or pts[-1][0] - pts[0][0] <= 0:
            return None
        return (pts[-1][which] - pts[0][which]) / (pts[-1][0] - pts[0][0])

    def last_rss(self, which: int) -> float | None:
        """Last RSS sample (MB) of the sim (3) or the monitor (4) while it ran."""
        v = [s[which] for s in self.samples if s[which] is not None]
        return v[-1] if v else None

    def latencies_ms(self) -> list[float]:
        """Chunk (holding the window's last sample) published -> window diagnostics published, ms."""
        ends = [c[1] for c in self.chunks]
        out = []
        for w in self.windows:
            i = bisect.bisect_left(ends, w["last_sample"])
            if i < len(self.chunks) and self.chunks[i][0] <= w["last_sample"] <= self.chunks[i][1]:
                out.append((w["source_ns"] - self.chunks[i][2]) * 1e-6)
        return out

    def backlog(self) -> dict:
        """Samples published (the simulator's diagnostics, 1 Hz) but not yet analysed (the last window whose
        diagnostics had arrived by then), over the stream."""
        ends = [w["received"] for w in self.windows]
        pts = []
        for t, idx in self.sim_points:
            k = bisect.bisect_right(ends, t)
            if k and self.t_first < t <= self.t_last:
                pts.append((t, idx - (self.windows[k - 1]["last_sample"] + 1)))
        if len(pts) < 6:
            return {"n": len(pts)}
        t = [p[0] - pts[0][0] for p in pts]
        b = [p[1] for p in pts]
        tm, bm = statistics.fmean(t), statistics.fmean(b)
        den = sum((x - tm) ** 2 for x in t)
        slope = sum((x - tm) * (y - bm) for x, y in zip(t, b)) / den if den > 0 else 0.0
        third = len(b) // 3
        return {"n": len(pts), "median_samples": statistics.median(b), "max_samples": max(b),
                "first_third_mean": statistics.fmean(b[:third]), "last_third_mean": statistics.fmean(b[-third:]),
                "slope_samples_per_s": slope}

    def latency_trend(self) -> dict:
        """The monitor's own latency per window (ms): first and last third, slope over the run."""
        pts = [(w["received"], w["monitor_latency_ms"]) for w in self.windows if w["monitor_latency_ms"] is not None]
        if len(pts) < 6:
            return {"n": len(pts)}
        third = len(pts) // 3
        t = [p[0] - pts[0][0] for p in pts]
        v = [p[1] for p in pts]
        tm, vm = statistics.fmean(t), statistics.fmean(v)
        den = sum((x - tm) ** 2 for x in t)
        return {"n": len(pts), "first_third_median": statistics.median(v[:third]),
                "last_third_median": statistics.median(v[-third:]),
                "slope_ms_per_s": sum((x - tm) * (y - vm) for x, y in zip(t, v)) / den if den > 0 else 0.0}

    def series(self, every_s: float = 1.0) -> list:
        """[t s, monitor latency ms, window] about every ``every_s`` (for --json)."""
        out, nxt = [], -1.0
        t0 = self.windows[0]["received"] if self.windows else 0.0
        for w in self.windows:
            if w["received"] - t0 >= nxt:
                nxt = w["received"] - t0 + every_s
                out.append([round(w["received"] - t0, 3), w["monitor_latency_ms"], w["window"]])
        return out

    def summary(self) -> dict:
        fs = self.fs or 5270.4
        expected = int(math.ceil(self.seconds * fs - 1e-6))
        lat = sorted(self.latencies_ms())
        mid = self.sim_values[1:-1]                 # whole 1 s periods while streaming
        ach = [float(v["achieved_real_time_factor"]) for v in mid if "achieved_real_time_factor" in v]
        load = [float(v["compute_load"]) for v in mid if "compute_load" in v]
        published = self._newest_index() + 1
        if self.watch_chunks:
            span = (self.t_last - self.t_first) if self.t_first and self.t_last else None
            achieved = (published / fs) / span if span else None
        else:
            pts = [p for p in self.sim_points if p[0] <= (self.t_last or 0)]
            achieved = ((pts[-1][1] - pts[0][1]) / fs / (pts[-1][0] - pts[0][0])
                        if len(pts) >= 2 and pts[-1][0] > pts[0][0] else None)
        sv = self.stream_values
        lost = {k: int(sv.get(k, -1)) for k in ("gaps", "missing_samples", "duplicate_samples", "out_of_order_samples")}
        out = {
            "case": self.case, "seconds": self.seconds, "real_time_factor": self.rtf, "fs": fs,
            "achieved_rtf": achieved,
            "samples_expected": expected, "samples_published": published,
            "monitor_samples_received": int(sv.get("samples_received", -1)),
            "monitor_windows_analysed": int(sv.get("windows_analysed", -1)), "windows_expected": expected // 1440,
            "monitor_events_total": int(sv.get("events_total", -1)), "monitor_loss": lost,
            "zero_loss": int(sv.get("samples_received", -1)) == expected and not any(lost.values()),
            "sim_cpu": self.cpu_share(1), "monitor_cpu": self.cpu_share(2),
            "latency_ms": {"n": len(lat), "median": statistics.median(lat) if lat else None,
                           "p95": lat[int(0.95 * (len(lat) - 1))] if lat else None,
                           "max": lat[-1] if lat else None},
            "monitor_latency_ms": _stats([w["monitor_latency_ms"] for w in self.windows
                                          if w["monitor_latency_ms"] is not None]),
            "processing_ms_median": statistics.median([w["processing_ms"] for w in self.windows]) if self.windows else None,
            "decisions": sorted({w["decision"] for w in self.windows}),
            "drain_s": (self.windows[-1]["received"] - self.t_last) if self.windows and self.t_last
            and self.watch_chunks else None,
            "sim_reported": {"achieved_rtf_median": statistics.median(ach) if ach else None,
                             "slips": int(self.sim_values[-1].get("slips", 0)) if self.sim_values else None,
                             "compute_load_median": statistics.median(load) if load else None},
            "backlog": self.backlog(),
            "monitor_latency_trend": self.latency_trend(),
            "series": self.series(),
            "rss_mb": {"sim": self.last_rss(3), "monitor": self.last_rss(4)},
            "rc": self.rc,
        }
        return out


def _stats(values) -> dict:
    v = sorted(values)
    return {"n": len(v), "median": statistics.median(v) if v else None,
            "p95": v[int(0.95 * (len(v) - 1))] if v else None, "max": v[-1] if v else None}


def _float(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


# --------------------------------------------------------------------------- the benchmark

def bench(case: str = "crack_rub", seconds: float = 20.0, fast_seconds: float = 120.0, fast_rtf: float = 10.0) -> dict:
    t0 = time.monotonic()
    rt = LiveRun(case, seconds, 1.0).run().summary()
    fast = LiveRun(case, fast_seconds, fast_rtf, watch_chunks=False).run().summary()
    b = fast["backlog"]
    lt = fast["monitor_latency_trend"]
    rate = fast["fs"] * (fast["achieved_rtf"] or fast_rtf)          # samples/s coming in
    growth = b.get("slope_samples_per_s", math.inf) / rate if b.get("n", 0) >= 6 else math.inf
    fast["backlog_growth_share"] = growth
    keeps_up = bool(fast["monitor_windows_analysed"] == fast["windows_expected"] and growth < 0.01
                    and (lt.get("last_third_median") or math.inf) < 100.0)
    from rotor_sim_node.bench import cpu_name
    return {"machine": {"cpu": cpu_name(), "cores": os.cpu_count(), "python": platform.python_version()},
            "real_time": rt, "fast": fast, "monitor_keeps_up": keeps_up,
            "targets": {"sim_cpu_max": 0.25, "latency_median_ms_max": 50.0},
            "met": {"sim_cpu": rt["sim_cpu"] is not None and rt["sim_cpu"] <= 0.25,
                    "latency": rt["latency_ms"]["median"] is not None and rt["latency_ms"]["median"] <= 50.0,
                    "keeps_up_10x": keeps_up, "zero_loss": rt["zero_loss"] and fast["zero_loss"]},
            "wall_s": time.monotonic() - t0}


def _pct(v) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _ms(v) -> str:
    return "n/a" if v is None else f"{v:.1f} ms"


def format_report(r: dict) -> str:
    rt, fa = r["real_time"], r["fast"]
    b = fa["backlog"]
    m = r["met"]
    ok = lambda x: "ok" if x else "MISSED"  # noqa: E731
    lines = [
        f"rotor-hht bench-ros: {rt['case']}, reduced model; {r['machine']['cpu']}, {r['machine']['cores']} cores",
        f"real time (x1, {rt['seconds']:g} s simulated, achieved x{rt['achieved_rtf']:.3f}):",
        f"  rotor_sim_node CPU   {_pct(rt['sim_cpu'])} of one core (target <= 25 %: {ok(m['sim_cpu'])})",
        f"  hht_monitor_node CPU {_pct(rt['monitor_cpu'])} of one core; window processing {_ms(rt['processing_ms_median'])} median",
        f"  samples {rt['monitor_samples_received']} of {rt['samples_expected']} at the monitor, "
        f"gaps/missing/duplicate/out-of-order {'/'.join(str(v) for v in rt['monitor_loss'].values())}; "
        f"windows {rt['monitor_windows_analysed']} of {rt['windows_expected']}; decisions {', '.join(rt['decisions'])}",
        f"  latency, window's last chunk published -> its diagnostics published: median {_ms(rt['latency_ms']['median'])}, "
        f"p95 {_ms(rt['latency_ms']['p95'])}, max {_ms(rt['latency_ms']['max'])} over {rt['latency_ms']['n']} windows "
        f"(target median <= 50 ms: {ok(m['latency'])}); as measured by the monitor: median "
        f"{_ms(rt['monitor_latency_ms']['median'])}",
        f"  RSS sim {rt['rss_mb']['sim'] or 0:.0f} MB, monitor {rt['rss_mb']['monitor'] or 0:.0f} MB",
        f"fast (x{fa['real_time_factor']:g} wanted, achieved x{fa['achieved_rtf']:.2f}, simulator's own figure "
        f"x{fa['sim_reported']['achieved_rtf_median'] or 0:.2f} median, {fa['sim_reported']['slips']} pacing slips; "
        f"{fa['seconds']:g} s simulated):",
        f"  hht_monitor_node CPU {_pct(fa['monitor_cpu'])}, rotor_sim_node CPU {_pct(fa['sim_cpu'])}",
        f"  windows {fa['monitor_windows_analysed']} of {fa['windows_expected']}; samples {fa['monitor_samples_received']} "
        f"of {fa['samples_expected']}; zero loss {fa['zero_loss']}",
    ]
    if b.get("n", 0) >= 6:
        lines.append(f"  backlog (published - analysed) median {b['median_samples']:.0f} samples "
                     f"({b['median_samples'] / fa['fs'] * 1e3:.0f} ms of data), max {b['max_samples']}, first third "
                     f"{b['first_third_mean']:.0f} -> last third {b['last_third_mean']:.0f}, slope "
                     f"{b['slope_samples_per_s']:+.1f} samples/s = {100 * fa['backlog_growth_share']:+.2f} % of the "
                     "input rate")
    lt = fa["monitor_latency_trend"]
    if lt.get("n", 0) >= 6:
        lines.append(f"  monitor latency first third {_ms(lt['first_third_median'])} -> last third "
                     f"{_ms(lt['last_third_median'])} (medians), slope {lt['slope_ms_per_s']:+.2f} ms/s")
    lines.append(f"  latency (measured by the monitor) median {_ms(fa['monitor_latency_ms']['median'])}, "
                 f"p95 {_ms(fa['monitor_latency_ms']['p95'])}")
    lines.append(f"  monitor keeps up with x{fa['real_time_factor']:g}: {'yes' if r['monitor_keeps_up'] else 'NO'} "
                 "(every window analysed, backlog growth < 1 % of the input rate, late latency median < 100 ms)")
    lines.append(f"({r['wall_s']:.0f} s wall)")
    return "\n".join(lines)


def _cmd(args) -> int:
    argv = [sys.executable, "-m", "rotor_sim_node.cli", "bench-ros", "--case", args.case, "--seconds", repr(args.seconds),
            "--fast-seconds", repr(args.fast_seconds), "--fast-rtf", repr(args.fast_rtf)] + (["--json"] if args.json else [])
    rc = ensure_netns(argv)
    if rc is not None:
        return rc
    r = bench(args.case, args.seconds, args.fast_seconds, args.fast_rtf)
    print(json.dumps(r, indent=2, default=str) if args.json else format_report(r))
    return 0


def register(subparsers) -> None:
    from rotor_sim_node.model.config import CASES

    p = subparsers.add_parser("bench-ros", help="speed of the live ROS 2 nodes (CPU, keeping up at 10x, latency)",
                              description="Run rotor_sim_node and hht_monitor_node live in a private network "
                              "namespace: CPU use at real time, whether the monitor keeps up at 10x real time, "
                              "and the latency from a window's last chunk to its diagnostics.")
    p.add_argument("--case", choices=CASES, default="crack_rub", help="paper case (default crack_rub)")
    p.add_argument("--seconds", type=float, default=20.0, metavar="S",
                   help="simulated seconds at real_time_factor 1 (default 20)")
    p.add_argument("--fast-seconds", type=float, default=120.0, metavar="S",
                   help="simulated seconds of the fast run (default 120)")
    p.add_argument("--fast-rtf", type=float, default=10.0, metavar="F", help="real_time_factor of the fast run (10)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(func=_cmd)
