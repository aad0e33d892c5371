"""``rotor-hht bench-fleet --rotors N --seconds S [--processes K] [--json]``: many rotors monitored live
by one process (or K).

Three kinds of process in one private network namespace (the command re-executes itself under
``unshare -n`` when needed; :mod:`rotor_hht.netns`):

* **the player** (:mod:`rotor_hht.fleet_player`): the N streams of the reference bags
  (``bags/paper_<case>.mcap``, the cases in turn: healthy, crack, rub, crack_rub, healthy ...), rotor
  k on ``/r<k>/rotor/vibration``, at 1x, rotor k starting k/N of a window after rotor 1 so that
  the windows end spread evenly over the window period; each bag looped (continued indices) to
  ``S`` seconds rounded up to whole windows;
* **the monitors**: ``hht_monitor_node --namespaces /r1,...`` (:mod:`hht_monitor_node.fleet`: one
  ``HhtMonitorNode`` per namespace in one executor) with the fleet settings ``publish_image:=false``
  and ``hhs_figure_period_s:=0.0`` (``--full``: the single-rotor defaults), no recording; one
  process for all N rotors, or with ``--processes K`` K processes, rotor k in process k mod K (a
  plant's server runs one per core: each process is one Python thread);
* **this process**: listens to the N fault topics (:mod:`rotor_hht.fleet_listener`).

Figures (JSON keys): ``rotors``; ``windows_expected`` (N x whole windows played) and
``windows_decided`` (fault messages of a window received); ``windows_wrong`` (decided otherwise
than the bag's case); ``samples_lost`` (samples played less samples the monitors counted, plus
the samples they counted missing); ``latency_p50_ms`` / ``latency_p99_ms`` / ``latency_max_ms``
from the publication of the chunk holding a window's last sample (the player's wall clock) to
the arrival of its fault message here (the same clock); ``window_ms`` (1440 samples);
``cpu`` per process (share of one core: CPU time / wall time from 1 s after the start of play to
its end, ``/proc/<pid>/stat``; ``monitor`` is the monitor processes' sum, and with K > 1
``monitor_1`` .. ``monitor_K`` each); ``monitor_cpu_ms_per_window`` (the monitor processes' CPU time
over that span / the windows decided in it) and ``rotors_per_core`` (window length / that: how many
rotors one core of this machine keeps up with, monitor processes alone); ``processes`` (K);
``load`` (``os.getloadavg`` before and after: the machine may be shared); ``met`` (every window decided, none lost, p99 within one window).
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from rotor_hht.cli_checks import CliError

__all__ = ["register", "bench", "format_report", "CASES"]

CASES = ("healthy", "crack", "rub", "crack_rub")
WINDOW_SAMPLES = 1440
FS = 5270.4


def _bags_dir() -> Path:
    for base in (Path(__file__).resolve().parents[2], Path.cwd()):
        if all((base / "bags" / f"paper_{c}.mcap").is_file() for c in CASES):
            return base / "bags"
    raise CliError("bags/paper_<case>.mcap not found (run bench-fleet from the source tree or a directory holding "
                   "bags/)")


def _percentile(v: list[float], q: float) -> float | None:
    if not v:
        return None
    s = sorted(v)
    return s[min(len(s) - 1, max(0, math.ceil(q * len(s)) - 1))]


def _lines(proc, out: list) -> None:
    for line in proc.stdout:
        out.append((time.monotonic(), line.strip()))


def bench(rotors: int, seconds: float, executor: str = "poll", full: bool = False, processes: int = 1) -> dict:
    from rotor_hht import fleet_listener as FL
    from rotor_hht.listener_node import proc_cpu_s

    bags = _bags_dir()
    namespaces = [f"/r{k}" for k in range(1, rotors + 1)]
    cases = [CASES[k % len(CASES)] for k in range(rotors)]
    windows = max(1, math.ceil(seconds * FS / WINDOW_SAMPLES))
    window_s = WINDOW_SAMPLES / FS
    load0 = os.getloadavg()
    tmp = Path(tempfile.mkdtemp(prefix="rotor_hht-fleet-"))
    spec = {"streams": [{"namespace": ns, "bag": str(bags / f"paper_{c}.mcap"), "delay_s": k * window_s / rotors}
                        for k, (ns, c) in enumerate(zip(namespaces, cases))],
            "samples": windows * WINDOW_SAMPLES, "log": str(tmp / "play_log.json"), "wait_s": 120.0}
    (tmp / "spec.json").write_text(json.dumps(spec))
    params = [] if full else ["-p", "publish_image:=false", "-p", "hhs_figure_period_s:=0.0"]
    names = ["monitor"] if processes == 1 else [f"monitor_{j}" for j in range(1, processes + 1)]
    logs = {m: open(tmp / f"{m}.log", "w") for m in names}
    monitors = {m: subprocess.Popen([sys.executable, "-m", "hht_monitor_node", "--namespaces",
                                     ",".join(namespaces[j::processes]), "--executor", executor, "--ros-args",
                                     *params], stdout=logs[m], stderr=subprocess.STDOUT)
                for j, m in enumerate(names)}

    def ended() -> str | None:
        return next((m for m, p in monitors.items() if p.poll() is not None), None)
    FL.init()
    listener = FL.FaultListener(namespaces)
    if not FL.spin_until(listener, lambda: listener.matched() or ended() is not None, timeout_s=300.0):
        for p in monitors.values():
            p.kill()
        raise RuntimeError(f"the monitors' fault topics did not appear within 300 s; see {tmp}/monitor*.log")
    player = subprocess.Popen([sys.executable, "-m", "rotor_hht.fleet_player", str(tmp / "spec.json")],
                              stdout=subprocess.PIPE, stderr=open(tmp / "player.log", "w"), text=True)
    said: list = []
    threading.Thread(target=_lines, args=(player, said), daemon=True).start()
    pids = {**{m: p.pid for m, p in monitors.items()}, "player": player.pid, "listener": os.getpid()}
    samples: list = []            # (monotonic, {process: cpu s})
    t_play = None
    try:
        while player.poll() is None:
            listener.spin_for(0.25)
            if t_play is None and said and said[0][1].startswith("PLAYING"):
                t_play = said[0][0]
            if t_play is not None and time.monotonic() > t_play + 1.0:
                cpu = {k: proc_cpu_s(p) for k, p in pids.items()}
                if all(v is not None for v in cpu.values()):
                    samples.append((time.time_ns(), cpu))
            if ended() is not None:
                m = ended()
                raise RuntimeError(f"the monitor process {m} ended early (rc {monitors[m].returncode}); "
                                   f"see {tmp}/{m}.log")
        expected = windows * rotors
        FL.spin_until(listener, lambda: _decided(listener) >= expected, timeout_s=5.0)
    finally:
        for p in monitors.values():
            p.send_signal(signal.SIGTERM)
        codes = []
        for p in monitors.values():
            try:
                codes.append(p.wait(20))
            except subprocess.TimeoutExpired:
                p.kill()
                codes.append(p.wait())
        if player.poll() is None:
            player.kill()
        listener.close()
        FL.shutdown()
        for f in logs.values():
            f.close()
    if player.returncode != 0:
        raise RuntimeError(f"the player failed (rc {player.returncode}); see {tmp}/player.log")
    log = json.loads(Path(spec["log"]).read_text())
    out = _figures(listener.heard, log, cases, windows, samples, names)
    out.update(rotors=rotors, processes=processes, seconds=round(windows * window_s, 3), window_ms=round(window_s * 1e3, 3),
               executor=executor, monitor_parameters="single-rotor defaults" if full else
               "publish_image false, hhs_figure_period_s 0, no recording",
               monitor_exit_code=next((c for c in codes if c != 0), 0), monitor_exit_codes=codes,
               load={"before": [round(v, 2) for v in load0], "after": [round(v, 2) for v in os.getloadavg()]},
               cores=os.cpu_count(), logs=str(tmp))
    p99 = out["latency_p99_ms"]
    out["met"] = {"every_window_decided": out["windows_decided"] == out["windows_expected"],
                  "no_sample_lost": out["samples_lost"] == 0,
                  "p99_within_window": p99 is not None and p99 <= out["window_ms"]}
    return out


def _decided(listener) -> int:
    return sum(sum(1 for _, text in v if '"window":null' not in text) for v in listener.heard.values())


def _figures(heard: dict, log: dict, cases: list[str], windows: int, samples: list, monitors: list[str]) -> dict:
    import bisect

    lat, decided, wrong, lost, per_rotor = [], 0, 0, 0, {}
    for (ns, msgs), case in zip(heard.items(), cases):
        ends, pub = log[ns]["last_index"], log[ns]["published_ns"]
        played = ends[-1] + 1 if ends else 0
        seen, last_counts = set(), None
        for t_ns, text in msgs:
            d = json.loads(text)
            if d.get("window") is None or d["window"] in seen:
                continue
            seen.add(d["window"])
            last_counts = d.get("counts") or last_counts
            k = bisect.bisect_left(ends, int(d["last_index"]))
            if k < len(pub):
                lat.append((t_ns - pub[k]) * 1e-6)
            wrong += d["fault"] != case
        decided += len(seen)
        got = (last_counts or {}).get("samples_received", 0)
        missing = (last_counts or {}).get("missing_samples", 0)
        lost_here = max(0, played - got) + missing
        lost += lost_here
        per_rotor[ns] = {"case": case, "windows_decided": len(seen), "samples_played": played,
                         "samples_counted": got, "samples_lost": lost_here}
    cpu, per_window = {}, None
    if len(samples) >= 2:
        (ta, ca), (tb, cb) = samples[0], samples[-1]
        cpu = {k: round((cb[k] - ca[k]) / ((tb - ta) * 1e-9), 4) for k in ca}
        spent = sum(cb[m] - ca[m] for m in monitors)
        if len(monitors) > 1:
            cpu = {"monitor": round(spent / ((tb - ta) * 1e-9), 4), **cpu}
        n = sum(1 for msgs in heard.values() for t, text in msgs if ta <= t <= tb and '"window":null' not in text)
        per_window = spent * 1e3 / n if n else None
    return {"windows_expected": windows * len(heard), "windows_decided": decided, "windows_wrong": wrong,
            "samples_lost": lost, "latency_p50_ms": _r(_percentile(lat, 0.5)),
            "latency_p99_ms": _r(_percentile(lat, 0.99)), "latency_max_ms": _r(max(lat) if lat else None),
            "latency_windows": len(lat), "cpu": cpu, "monitor_cpu_ms_per_window": _r(per_window),
            "rotors_per_core": _r(WINDOW_SAMPLES / FS * 1e3 / per_window) if per_window else None,
            "per_rotor": per_rotor}


def _r(v):
    return None if v is None else round(v, 2)


def format_report(r: dict) -> str:
    ok = lambda x: "ok" if x else "MISSED"  # noqa: E731
    m, cpu = r["met"], r["cpu"]
    return "\n".join([
        f"rotor-hht bench-fleet: {r['rotors']} rotors, {r['seconds']:g} s at 1x, "
        f"{'one monitor process' if r['processes'] == 1 else str(r['processes']) + ' monitor processes'} "
        f"({r['executor']} executor; {r['monitor_parameters']}); {r['cores']} cores, load "
        f"{' '.join(f'{v:g}' for v in r['load']['before'])} -> {' '.join(f'{v:g}' for v in r['load']['after'])}",
        f"  windows decided {r['windows_decided']} of {r['windows_expected']} ({ok(m['every_window_decided'])}), "
        f"decided otherwise than the bag's case {r['windows_wrong']}",
        f"  samples lost {r['samples_lost']} ({ok(m['no_sample_lost'])})",
        f"  latency, window's last chunk published -> its fault message here: p50 {r['latency_p50_ms']} ms, "
        f"p99 {r['latency_p99_ms']} ms, max {r['latency_max_ms']} ms (window {r['window_ms']} ms: "
        f"{ok(m['p99_within_window'])})",
        "  CPU (share of one core): " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in cpu.items())
        + (f"; monitors per rotor {100 * cpu['monitor'] / r['rotors']:.2f} %" if "monitor" in cpu else ""),
        f"  monitor CPU per decided window {r['monitor_cpu_ms_per_window']} ms: {r['rotors_per_core']} rotors per core",
    ])


def _cmd(args) -> int:
    if not 1 <= args.rotors <= 1000:
        raise CliError(f"--rotors = {args.rotors} is invalid: allowed an integer in [1, 1000]")
    if not (math.isfinite(args.seconds) and 0 < args.seconds <= 86400):
        raise CliError(f"--seconds = {args.seconds} is invalid: allowed a number of seconds in (0, 86400]")
    if not 1 <= args.processes <= min(args.rotors, 64):
        raise CliError(f"--processes = {args.processes} is invalid: allowed an integer in [1, {min(args.rotors, 64)}] "
                       "(at most one process per rotor)")
    from rotor_hht.netns import ensure_netns

    argv = [sys.executable, "-m", "rotor_hht.cli", "bench-fleet", "--rotors", str(args.rotors), "--seconds",
            repr(args.seconds), "--executor", args.executor, "--processes", str(args.processes)] + \
        (["--full"] if args.full else []) + \
        (["--json"] if args.json else [])
    rc = ensure_netns(argv)
    if rc is not None:
        return rc
    r = bench(args.rotors, args.seconds, args.executor, args.full, args.processes)
    print(json.dumps(r, indent=2) if args.json else format_report(r))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("bench-fleet", help="many rotors monitored live by one process (windows, loss, "
                              "latency, CPU)",
                              description="Play N reference recordings live at 1x (one player process, each in its "
                              "own namespace, time-shifted) to one monitor process holding N monitor nodes (or K processes "
                              "sharing them), and "
                              "measure decided windows, lost samples, latency and CPU per process.")
    p.add_argument("--rotors", type=int, default=10, metavar="N", help="rotors (default 10)")
    p.add_argument("--seconds", type=float, default=30.0, metavar="S",
                   help="seconds of every stream, rounded up to whole windows (default 30)")
    p.add_argument("--executor", choices=("poll", "single"), default="poll",
                   help="the monitor process's executor (default poll)")
    p.add_argument("--processes", type=int, default=1, metavar="K",
                   help="monitor processes, the rotors shared out in turn (default 1)")
    p.add_argument("--full", action="store_true",
                   help="the monitors with the single-rotor defaults (HHS image and figure published)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(func=_cmd)
