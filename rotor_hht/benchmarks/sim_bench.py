"""Speed benchmark of the simulator (``rotor-hht bench``): a command that prints figures, not a test.

Per case and model: the real-time factor (simulated seconds per wall-clock
second) at the configured step on one core, after warm-up and compilation; the
reduced model's RMS difference from the full order over four steady
revolutions (relative to the RMS of the full order's dynamic part); for cases
that rub, the largest difference in the per-revolution contact windows. A motion
that is not periodic (crack_rub at the paper preset) is compared by statistics
of 32 revolutions instead, as no two integrations of it follow one trajectory. Also
the peak memory of a 100-revolution batch run and the time a fresh process
needs to its first sample (compiled code cached).
"""
from __future__ import annotations

import os
import platform
import subprocess
import sys
import time

import numpy as np

from rotor_sim_node.model.config import CASES, RotorConfig, preset
from rotor_sim_node.model.newmark import make_integrator
from rotor_sim_node.model.simulate import run

from ..studies.rub_waveform import order_amplitudes, period

__all__ = ["bench", "format_report", "contact_windows", "cpu_name"]

_CHANNELS = ("lateral_y_m", "lateral_z_m", "torsional_rad")


def _one_core() -> None:
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass
    try:
        import numba
        numba.set_num_threads(1)
    except Exception:
        pass


def cpu_name() -> str:
    """The processor model from /proc/cpuinfo (else what platform knows)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _rtf(cfg: RotorConfig, model: str, repeats: int, samples: int = 72) -> dict:
    """Real-time factor over ``repeats`` segments of ``samples`` samples: best and median.

    The best segment is the machine's speed without interference from other processes
    (a 2-core machine is rarely idle); the median shows what a loaded machine gives.
    """
    integ = make_integrator(cfg, model)
    integ.advance(36)                   # compile (or load from cache) and settle
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        integ.advance(samples)
        times.append(time.perf_counter() - t0)
    sim = samples / cfg.sample_rate_hz
    return {"best": sim / min(times), "median": sim / float(np.median(times))}


def contact_windows(contact: np.ndarray) -> list:
    """Per revolution (360 samples): (first, last) contact angle in degrees, or None."""
    out = []
    for r in range(len(contact) // 360):
        idx = np.nonzero(contact[r * 360:(r + 1) * 360])[0]
        out.append((int(idx[0]), int(idx[-1])) if len(idx) else None)
    return out


def _window_diff(a, b) -> float | None:
    d = 0.0
    for x, y in zip(a, b):
        if (x is None) != (y is None):
            return float("inf")
        if x is not None:
            d = max(d, abs(x[0] - y[0]), abs(x[1] - y[1]))
    return d


#: revolutions of each model's steady run in the accuracy check
ACCURACY_REVS = 32
#: relative change of the stator offset of the full-order reference run of a non-periodic case
PERTURBATION = 1e-9


def _stats(res) -> dict:
    """What stays comparable when trajectories do not (a motion that is not periodic)."""
    y = res.lateral_y_m
    spans = [w for w in contact_windows(res.contact) if w is not None]
    o, a = order_amplitudes(y)
    return {"contact_fraction": float(np.mean(res.contact)),
            "contact_range_deg": [min(w[0] for w in spans), max(w[1] for w in spans)] if spans else None,
            "y_rms_dynamic_m": float(np.sqrt(np.mean((y - y.mean()) ** 2))),
            "one_x_m": float(a[np.argmin(np.abs(o - 1.0))])}


def _accuracy(cfg: RotorConfig) -> dict:
    """Reduced against full order after the same warm-up.

    Periodic motion (every case but a non-periodic rub): RMS difference over the first four
    steady revolutions and the per-revolution contact windows. Motion that is not periodic
    (``rub_waveform.period`` of the full order's y = 0 over ACCURACY_REVS revolutions)
    separates from any other integration of it, so the figures are statistics of the
    ACCURACY_REVS revolutions: contact fraction, contact range, y RMS and the 1X line, with
    the spread of the same statistics between the full order and the full order with the
    stator offset changed by PERTURBATION (what sampling a non-periodic motion over
    ACCURACY_REVS revolutions gives by itself).
    """
    full = run(cfg, ACCURACY_REVS, model="full")
    red = run(cfg, ACCURACY_REVS, model="reduced")
    n4 = 4 * 360
    err = {}
    for ch in _CHANNELS:
        a, b = getattr(full, ch)[:n4], getattr(red, ch)[:n4]
        scale = np.sqrt(np.mean((a - a.mean()) ** 2))
        if scale > 0:
            err[ch] = float(np.sqrt(np.mean((a - b) ** 2)) / scale)
    p = period(full.lateral_y_m)
    out = {"rms_error": err, "period_full": p, "period_reduced": period(red.lateral_y_m)}
    if cfg.rub.enabled:
        wf, wr = contact_windows(full.contact[:n4]), contact_windows(red.contact[:n4])
        out["contact_windows_full_deg"] = wf
        out["contact_windows_reduced_deg"] = wr
        out["contact_window_max_diff_deg"] = _window_diff(wf, wr)
    if p == 0:
        out["statistics_full"] = _stats(full)
        out["statistics_reduced"] = _stats(red)
        # the yardstick: the same full-order model with the stator offset changed in the 9th digit
        bumped = cfg.replace(**{"rub.offset_y_m": cfg.rub.offset_y_m * (1.0 + PERTURBATION)})
        out["statistics_full_perturbed"] = _stats(run(bumped, ACCURACY_REVS, model="full"))
    return out


_CHILD = r"""
import resource, sys, time
t0 = time.perf_counter()
from rotor_sim_node.model.config import preset
from rotor_sim_node.model.simulate import Stream, run


def own_peak_mb():
    # this process's own peak: VmHWM belongs to the address space exec made; ru_maxrss is kept
    # across fork and exec on Linux, so it would report the benchmark parent's RSS if larger
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            hwm = [ln for ln in fh if ln.startswith("VmHWM:")]
        return int(hwm[0].split()[1]) / 1024.0
    except (OSError, IndexError, ValueError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


mode = sys.argv[1]
if mode == "start":
    cfg = preset("paper", "crack_rub").replace(**{"integration.warmup_revolutions": 0})
    s = Stream(cfg, model="reduced")
    s.next(1)
    print(time.perf_counter() - t0)
elif mode == "imports":                  # the peak of the imports alone (what the tests check against)
    print(own_peak_mb())
else:
    run(preset("paper", "crack_rub"), 100, model="full")
    print(own_peak_mb())
"""


def _child(mode: str) -> float:
    out = subprocess.run([sys.executable, "-c", _CHILD, mode], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def bench(cases=CASES, cfg: RotorConfig | None = None, repeats: int = 40, memory: bool = True) -> dict:
    """Measure; returns a JSON-ready dict (see module docstring)."""
    _one_core()
    report = {"machine": {"cpu": cpu_name(), "python": platform.python_version(),
                          "cores_used": 1, "cpu_count": os.cpu_count()},
              "cases": {}}
    for case in cases:
        c = cfg if cfg is not None else preset("paper", case)
        entry = {"dt_s": c.dt_s, "steps_per_degree": c.integration.steps_per_degree,
                 "n_modes": c.integration.n_modes}
        entry["full_rtf"] = _rtf(c, "full", repeats)
        entry["reduced_rtf"] = _rtf(c, "reduced", repeats)
        entry.update(_accuracy(c))
        report["cases"][case if cfg is None else "config"] = entry
        if cfg is not None:
            break
    _child("start")                      # make sure the compiled code is cached
    report["start_to_first_sample_s"] = _child("start")
    if memory:
        report["peak_memory_100_rev_full_mb"] = _child("memory")
    return report


def format_report(r: dict) -> str:
    lines = [f"rotor-hht bench on {r['machine']['cpu']} (1 core of {r['machine']['cpu_count']}), "
             f"Python {r['machine']['python']}",
             "real-time factor, best (median) of short segments; reduced-model error: RMS difference "
             "from the full order over 4 steady revolutions / RMS of the full order's dynamic part "
             "(period of each model's y over 32 revolutions; 0 = not periodic)",
             f"{'case':10s} {'full x RT':>14s} {'reduced x RT':>15s}  reduced error"]
    for case, e in r["cases"].items():
        fu, re_ = e["full_rtf"], e["reduced_rtf"]
        speed = f"{case:10s} {fu['best']:6.2f} ({fu['median']:5.2f}) {re_['best']:7.2f} ({re_['median']:5.2f})  "
        if "statistics_full" in e:
            st = (e["statistics_full"], e["statistics_reduced"], e["statistics_full_perturbed"])
            rng = lambda x: "-" if x is None else f"{x[0]}-{x[1]}"  # noqa: E731
            lines.append(speed + f"not periodic: statistics of {ACCURACY_REVS} revolutions, "
                         f"full / reduced / full with the offset x (1 + {PERTURBATION:g}):")
            joined = lambda key, k, fmt: " / ".join(format(x[key] * k, fmt) for x in st)  # noqa: E731
            lines.append(f"{'':10s} contact {joined('contact_fraction', 100, '.1f')} % of samples, over "
                         f"{' / '.join(rng(x['contact_range_deg']) for x in st)} deg, "
                         f"y RMS {joined('y_rms_dynamic_m', 1e6, '.3f')} um, 1X {joined('one_x_m', 1e6, '.3f')} um")
            continue
        err = ", ".join(f"{k.rsplit('_', 1)[0]} {v * 100:.2g}%" for k, v in e["rms_error"].items())
        lines.append(speed + f"{err} (period {e['period_full']} / {e['period_reduced']})")
        if "contact_window_max_diff_deg" in e:
            lines.append(f"{'':10s} contact windows (deg, per rev): full {e['contact_windows_full_deg']}")
            lines.append(f"{'':10s} reduced {e['contact_windows_reduced_deg']}; "
                         f"max difference {e['contact_window_max_diff_deg']:g} deg")
    lines.append(f"start to first sample (compiled code cached): {r['start_to_first_sample_s']:.2f} s")
    if "peak_memory_100_rev_full_mb" in r:
        lines.append(f"peak memory of a 100-revolution full-order run: {r['peak_memory_100_rev_full_mb']:.0f} MB")
    return "\n".join(lines)
