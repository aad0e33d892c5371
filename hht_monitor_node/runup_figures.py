"""Run-up / coast-down figures (PNG, matplotlib Agg): Bode, polar, waterfall, centreline, zones, HHS vs time,
and the set :func:`runup_figures` draws for a report.

Every axis carries its unit; speed axes read in Hz with r/min on a second axis; each order
has its own colour and line style (1X solid black, 2X dashed blue, 3X dotted red, 1/2X
dash-dot purple) and the legends sit outside the plotting area, so no curve is hidden.
The inputs are :mod:`hht_monitor_node.orders` and :mod:`hht_monitor_node.zones` results.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

from .figures import save_figure, scaled_unit  # noqa: E402
from .order_tracking import OrderTrack, hz_spectra, order_spectra  # noqa: E402
from .orders import CHANNEL_NAMES, order_label, unwrap_angle_deg, wrap_phase_deg  # noqa: E402

__all__ = ["ORDER_STYLES", "order_style", "bode_figure", "polar_figure", "waterfall_figure", "centreline_figure",
           "zone_figure", "hhs_time_figure", "runup_figures"]

ORDER_STYLES = {0.5: ("tab:purple", "-."), 1.0: ("k", "-"), 2.0: ("tab:blue", "--"), 3.0: ("tab:red", ":")}
_EXTRA = (("tab:green", "-"), ("tab:orange", "--"), ("tab:brown", ":"))


def order_style(k: float, i: int = 0) -> tuple[str, str]:
    """(colour, line style) of order k."""
    return ORDER_STYLES.get(float(k), _EXTRA[i % len(_EXTRA)])


def _rpm_axis(ax) -> None:
    sec = ax.secondary_xaxis("top", functions=(lambda hz: hz * 60.0, lambda rpm: rpm / 60.0))
    sec.set_xlabel("shaft speed (r/min)")


def _mark_criticals(ax, criticals, span, label: bool = True) -> None:
    """Vertical lines at the critical speeds inside ``span`` (Hz), labelled along the bottom."""
    for c in criticals or ():
        if not span[0] <= c["speed_hz"] <= span[1]:
            continue
        ax.axvline(c["speed_hz"], color="0.55", lw=0.9, ls=(0, (4, 3)))
        if label:
            ax.annotate(f"{c['label']} {c['speed_hz']:.2f} Hz", (c["speed_hz"], 0.02),
                        xycoords=("data", "axes fraction"),
                        xytext=(-3, 0), textcoords="offset points", ha="right", va="bottom", rotation=90, fontsize=7,
                        color="0.35")


#: the phase of an order is drawn only where its amplitude is at least this fraction of its own peak
PHASE_FLOOR = 0.01


def _phase_line(p_deg, amp, floor_value: float):
    """Phase wrapped to (-360, 0] with the line broken at the wraps, blank where the order's amplitude is
    below ``floor_value`` (there the phase is that of nothing: noise that wraps at random)."""
    p = wrap_phase_deg(p_deg)
    p = np.where(amp >= floor_value, p, np.nan)
    jump = np.abs(np.diff(p)) > 180.0
    p[1:][jump] = np.nan
    return p


def bode_figure(track: OrderTrack, channel: str, out, *, unit: str = "m", title: str = "", criticals=None,
                what: str = "displacement", negligible=(), non_synchronous=(), phase_floor: float = PHASE_FLOOR,
                method: str = "") -> Figure:
    """Amplitude (0-peak) and phase of every tracked order against speed, peaks marked.

    The phase of an order is drawn where its amplitude is at least ``phase_floor`` of its own peak;
    orders listed in ``negligible`` (labels) get no phase at all and say so in the legend.
    ``non_synchronous``: components that are no order ({frequency_hz, speed_hz: (lo, hi)}), shaded
    over the speeds where they ring. ``criticals``: optional list of dicts with ``speed_hz`` and
    ``label`` (e.g. from the model's Campbell diagram) drawn as vertical lines.
    """
    amp = track.amplitude[channel]
    k, uname = scaled_unit(amp, unit)
    sp = track.speed_hz
    fig = Figure(figsize=(10.5, 7.8), layout="constrained")
    ax_a, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    peaks = track.peaks(channel)
    span = (float(np.min(sp)), float(np.max(sp)))
    for j, x in enumerate(non_synchronous):
        lo, hi = x["speed_hz"]
        for ax in (ax_a, ax_p):
            ax.axvspan(lo, hi, color="tab:orange", alpha=0.12 + 0.06 * j, lw=0,
                       label=f"free vibration {x['frequency_hz']:.2f} Hz\nrings here (not an order)" if ax is ax_a else None)
    for i, o in enumerate(track.orders):
        col, ls = order_style(o, i)
        lab = order_label(o)
        neg = lab in negligible
        ax_a.plot(sp, amp[:, i] * k, color=col, ls=ls, lw=1.4, label=lab + (" (negligible)" if neg else ""))
        if not neg:
            top_i = float(np.max(amp[:, i]))
            ax_p.plot(sp, _phase_line(track.phase_deg[channel][:, i], amp[:, i], phase_floor * top_i), color=col,
                      ls=ls, lw=1.2)
        pk = peaks.get(lab)
        if pk and not neg and not pk["at_edge"] and pk["amplitude"] >= 0.05 * float(np.max(amp)):
            ax_a.plot(pk["speed_hz"], pk["amplitude"] * k, "o", color=col, ms=5)
            right = pk["speed_hz"] > span[0] + 0.7 * (span[1] - span[0])   # keep the note inside the axes
            ax_a.annotate(f"{lab} peak {pk['speed_hz']:.2f} Hz", (pk["speed_hz"], pk["amplitude"] * k),
                          xytext=(-6 if right else 6, 4), textcoords="offset points", fontsize=8, color=col,
                          ha="right" if right else "left")
    _mark_criticals(ax_a, criticals, span)
    _mark_criticals(ax_p, criticals, span, label=False)
    ax_a.set(ylabel=f"{what}, 0-peak ({uname})", title=title or f"Bode plot: {channel}", xlim=span)
    ax_a.set_ylim(bottom=0, top=float(np.max(amp)) * k * 1.12 or 1.0)
    ax_a.grid(alpha=0.3)
    _rpm_axis(ax_a)
    ax_p.set(xlabel="shaft speed (Hz)", ylabel="phase to keyphasor (deg, lag)", ylim=(-365, 5),
             yticks=np.arange(-360, 1, 90))
    ax_p.axhline(-90.0, color="0.6", lw=0.8, ls=":")
    ax_p.grid(alpha=0.3)
    ax_p.set_title(f"phase drawn where the order is at least {100 * phase_floor:g} % of its own peak", fontsize=8,
                   loc="left")
    fig.legend(*ax_a.get_legend_handles_labels(), loc="outside right upper", title="order", fontsize=8)
    if method:
        fig.supxlabel(method, fontsize=8)
    return save_figure(fig, out)


def polar_figure(track: OrderTrack, channel: str, out, *, order: float = 1.0, unit: str = "m", title: str = "",
                 n_labels: int = 12) -> Figure:
    """The ``order`` vector (amplitude, phase) against speed on polar axes, speeds written along it."""
    i = track.index(order)
    amp = track.amplitude[channel][:, i]
    ph = np.radians(track.phase_deg[channel][:, i])
    k, uname = scaled_unit(amp, unit)
    fig = Figure(figsize=(7.4, 7.4), layout="constrained")
    ax = fig.add_subplot(1, 1, 1, projection="polar")
    col, ls = order_style(order)
    ax.plot(ph, amp * k, color=col, ls=ls, lw=1.3)
    ax.plot(ph[0], amp[0] * k, "o", color="tab:green", ms=6, label=f"start, {track.speed_hz[0]:.1f} Hz")
    ax.plot(ph[-1], amp[-1] * k, "s", color="tab:red", ms=6, label=f"end, {track.speed_hz[-1]:.1f} Hz")
    # speed labels spaced along the curve (arc length in the plane), not by index, and none where the curve
    # crowds the centre (below 8 % of the largest radius) or closer than 6 % of it to a label already placed
    r = amp * k
    xy = np.c_[r * np.cos(ph), r * np.sin(ph)]
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
    marks = np.searchsorted(arc, np.linspace(0.0, arc[-1], 3 * n_labels)) if arc[-1] > 0 else np.array([0])
    rmax = float(np.max(r)) or 1.0
    placed = []
    for j in np.unique(np.clip(marks, 0, amp.size - 1)):
        if r[j] < 0.08 * rmax or any(np.hypot(*(xy[j] - q)) < 0.12 * rmax for q in placed) or len(placed) >= n_labels:
            continue
        placed.append(xy[j])
        ax.plot(ph[j], r[j], ".", color="0.3", ms=4)
        ax.annotate(f"{track.speed_hz[j]:.1f} Hz", (ph[j], r[j]), fontsize=7, xytext=(4, 4),
                    textcoords="offset points", color="0.2")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g} {uname}"))
    ax.set_rlabel_position(112.5)
    ax.set_title((title or f"Polar plot, {order_label(order)} of {channel}").replace("{unit}", uname), fontsize=10)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.08, -0.08), fontsize=8)
    fig.supxlabel(f"radius: {order_label(order)} amplitude, 0-peak ({uname})\nangle: phase to the keyphasor (deg; "
                  "counterclockwise positive, a lag turns clockwise)", fontsize=8)
    return save_figure(fig, out)


def waterfall_figure(orders_axis, speeds_o, spec_o, freq_hz, speeds_f, spec_f, out, *, unit: str = "m",
                     title: str = "", order_lines=(0.5, 1.0, 2.0, 3.0), max_order: float = 10.0,
                     dynamic_range_db: float = 50.0) -> Figure:
    """Waterfall as colour maps: amplitude against (order, speed) and against (frequency Hz, speed)."""
    k, uname = scaled_unit(np.r_[np.ravel(spec_o), np.ravel(spec_f)], unit)
    fig = Figure(figsize=(13.5, 6.2), layout="constrained")
    ax_o, ax_f = fig.subplots(1, 2)
    top = float(max(np.max(spec_o), np.max(spec_f)) * k) or 1.0
    norm = LogNorm(vmin=top * 10 ** (-dynamic_range_db / 20), vmax=top, clip=True)
    so = np.argsort(speeds_o)
    selo = orders_axis <= max_order
    img = ax_o.pcolormesh(orders_axis[selo], speeds_o[so], spec_o[so][:, selo] * k, shading="nearest", norm=norm,
                          cmap="magma_r", rasterized=True)
    for i, o in enumerate(order_lines):
        col, ls = order_style(o, i)
        ax_o.axvline(o, color=col, ls=ls, lw=0.9, alpha=0.8)
        ax_o.annotate(order_label(o), (o, 1.0), xycoords=("data", "axes fraction"), xytext=(2, 2),
                      textcoords="offset points", fontsize=8, color=col)
    ax_o.set(xlabel="frequency (orders of rotation)", ylabel="shaft speed (Hz)", title="waterfall in orders",
             xlim=(0, max_order))
    sf = np.argsort(speeds_f)
    img = ax_f.pcolormesh(freq_hz, speeds_f[sf], spec_f[sf] * k, shading="nearest", norm=norm, cmap="magma_r",
                          rasterized=True)
    s_line = np.array([np.min(speeds_f), np.max(speeds_f)])
    for i, o in enumerate(order_lines):
        col, ls = order_style(o, i)
        ax_f.plot(o * s_line, s_line, color=col, ls=ls, lw=0.9, alpha=0.8, label=order_label(o))
    # the frequency axis ends where the content does (above the colour scale's floor), at least at the
    # highest order line's top, rounded up to 10 Hz
    floor = top * 10 ** (-dynamic_range_db / 20)
    seen = np.flatnonzero(np.max(spec_f, axis=0) * k > 2.0 * floor)
    f_hi = max(float(freq_hz[seen[-1]]) if seen.size else 0.0, max(order_lines) * float(s_line[1])) * 1.1
    f_hi = min(float(freq_hz[-1]), 10.0 * np.ceil(f_hi / 10.0))
    ax_f.set(xlabel="frequency (Hz)", ylabel="shaft speed (Hz)", title="waterfall in Hz (lines: orders)",
             xlim=(0, f_hi), ylim=(float(s_line[0]), float(s_line[1])))
    for ax in (ax_o, ax_f):
        sec = ax.secondary_yaxis("right", functions=(lambda hz: hz * 60.0, lambda rpm: rpm / 60.0))
        sec.set_ylabel("shaft speed (r/min)")
    cb = fig.colorbar(img, ax=[ax_o, ax_f], location="right", pad=0.02, fraction=0.04)
    cb.set_label(f"amplitude, 0-peak ({uname}), log scale")
    if title:
        fig.suptitle(title)
    return save_figure(fig, out)


def centreline_figure(speed_hz, y_mean_m, z_mean_m, out, *, clearance_m: float | None = None,
                      stator_centre_m=(0.0, 0.0), title: str = "", note: str = "") -> Figure:
    """Average shaft position (per revolution) as the speed changes: left with the clearance circle
    when it is known (and the bearing line, +), right zoomed on the path."""
    y = np.asarray(y_mean_m, dtype=float)
    z = np.asarray(z_mean_m, dtype=float)
    ref = np.r_[y, z, [clearance_m + abs(stator_centre_m[0])] if clearance_m else []]
    k, uname = scaled_unit(ref, "m")
    fig = Figure(figsize=(12.5, 6.0), layout="constrained")
    ax_w, ax_z = fig.subplots(1, 2)
    for ax in (ax_w, ax_z):
        sc = ax.scatter(z * k, y * k, c=speed_hz, s=8, cmap="viridis")
        ax.set(xlabel=f"horizontal z ({uname})", ylabel=f"vertical y ({uname})")
        ax.grid(alpha=0.3)
    ax_w.plot(0, 0, "+", color="k", ms=10, label="bearing line")
    if clearance_m:
        th = np.linspace(0, 2 * np.pi, 721)
        cy, cz = stator_centre_m
        ax_w.plot((cz + clearance_m * np.cos(th)) * k, (cy + clearance_m * np.sin(th)) * k, "--", color="0.4", lw=1.2,
                  label=f"clearance circle, {clearance_m * 1e6:.3g} µm" + (f" ({note})" if note else ""))
        ax_w.plot(cz * k, cy * k, "x", color="0.4", ms=7, label="stator centre")
    ax_w.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    ax_w.set_aspect("equal", adjustable="datalim")
    ax_w.set_title("position in the clearance" if clearance_m else "position (no clearance known: none drawn)",
                   fontsize=10)
    ax_z.set_title("zoomed on the path", fontsize=10)
    ax_z.ticklabel_format(useOffset=False)
    cb = fig.colorbar(sc, ax=[ax_w, ax_z])
    cb.set_label("shaft speed (Hz)")
    fig.suptitle(title or "shaft centreline (mean position per revolution)")
    return save_figure(fig, out)


def zone_figure(zt: dict, out, *, title: str = "") -> Figure:
    """S_pp per probe against speed over the zone boundaries A/B, B/C, C/D (um) and the alarm / trip
    levels, on a logarithmic axis (the boundaries are k / sqrt(n): the zones keep their share of the
    height whatever the largest S_pp)."""
    sp = np.asarray(zt["speed_hz"], dtype=float)
    o = np.argsort(sp)
    sp = sp[o]
    lim = {kk: np.asarray(v, dtype=float)[o] for kk, v in zt["limits_um"].items()}
    fig = Figure(figsize=(10.5, 6.2), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    s_all = np.concatenate([np.asarray(v, dtype=float) for v in zt["s_pp_um"].values()])
    s_pos = s_all[s_all > 0]
    top = max(float(np.max(s_all)), float(np.max(lim["C/D"]))) * 1.6
    bottom = min(float(np.min(s_pos)) if s_pos.size else 1.0, float(np.min(lim["A/B"]))) / 1.6
    ax.fill_between(sp, bottom, lim["A/B"], color="#d9f0d3", lw=0)
    ax.fill_between(sp, lim["A/B"], lim["B/C"], color="#fff7bc", lw=0)
    ax.fill_between(sp, lim["B/C"], lim["C/D"], color="#fdd0a2", lw=0)
    ax.fill_between(sp, lim["C/D"], top, color="#fcbba1", lw=0)
    for name in ("A/B", "B/C", "C/D"):
        ax.plot(sp, lim[name], color="0.35", lw=0.8)
        ax.annotate(name, (sp[-1], lim[name][-1]), xytext=(3, 0), textcoords="offset points", fontsize=8, va="center")
    # ALARM / TRIP: thick, dashed, with markers, so that they stay visible where they lie on a boundary
    for key, base, col, mk in (("alarm", "B/C", "tab:orange", "v"), ("trip", "C/D", "tab:red", "^")):
        f = float(np.median(lim[key] / lim[base]))
        on = " (on the boundary)" if abs(f - 1.0) < 1e-9 else ""
        ax.plot(sp, lim[key], color=col, lw=2.0, ls=(0, (6, 3)), marker=mk, markevery=max(1, sp.size // 12), ms=5,
                label=f"{key.upper()} = {f:g} x {base}{on}")
    # zone names where the S_pp curves are lowest against the boundaries (the bands are flattest mid-run)
    s_max = np.max(np.stack([np.asarray(v, dtype=float)[o] for v in zt["s_pp_um"].values()]), axis=0)
    inner = slice(sp.size // 5, max(sp.size // 5 + 1, 4 * sp.size // 5))
    jz = inner.start + int(np.argmin((s_max / lim["A/B"])[inner]))
    mid = {"A": np.sqrt(max(bottom, s_max[jz] * 1.5) * lim["A/B"][jz]), "B": np.sqrt(lim["A/B"][jz] * lim["B/C"][jz]),
           "C": np.sqrt(lim["B/C"][jz] * lim["C/D"][jz]), "D": np.sqrt(lim["C/D"][jz] * top)}
    for z_, y_ in mid.items():
        ax.annotate(f"zone {z_}", (sp[jz], y_), ha="center", fontsize=8, color="0.25", va="center")
    styles = (("k", "-"), ("tab:blue", "--"), ("tab:green", "-."), ("tab:purple", ":"))
    for i, (name, v) in enumerate(zt["s_pp_um"].items()):
        col, ls = styles[i % len(styles)]
        ax.plot(sp, np.asarray(v, dtype=float)[o], color=col, ls=ls, lw=1.4, label=f"S_pp probe {name}")
    ax.set_yscale("log")
    ax.set(xlabel="shaft speed (Hz)", ylabel="peak-to-peak displacement S_pp (µm, log scale)", ylim=(bottom, top),
           xlim=(float(sp[0]), float(sp[-1])))
    ax.set_title((title or "shaft-vibration zones") + "\n" + zt.get("standard", ""), fontsize=10)
    ax.grid(alpha=0.3, which="both")
    _rpm_axis(ax)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=8)
    return save_figure(fig, out)


def hhs_time_figure(result, time_s, speed_hz, out, *, f_max_hz: float, unit: str = "m", title: str = "",
                    orders=(1.0, 2.0, 3.0), n_freq: int = 200, time_bin: int = 16,
                    dynamic_range_db: float = 40.0) -> Figure:
    """Hilbert-Huang spectrum of a whole run against time (s) and frequency (Hz), order lines k x speed(t)
    drawn over it, the speed on a second panel."""
    hs = result.spectrum(f_max=f_max_hz, n_freq=n_freq, time_bin=time_bin)
    e = hs.energy
    kk, uname = scaled_unit(result.signal, unit)
    e = e * kk * kk
    t0 = float(time_s[0])
    t_edges = t0 + np.arange(e.shape[0] + 1) * time_bin / result.fs
    vmax = float(e.max()) if e.size and e.max() > 0 else 1.0
    fig = Figure(figsize=(12, 7.4), layout="constrained")
    ax, ax_s = fig.subplots(2, 1, sharex=True, height_ratios=(4, 1))
    img = ax.pcolormesh(t_edges, hs.freq_edges_hz, np.ma.masked_less_equal(e, 0).T, cmap="Greys",
                        norm=LogNorm(vmin=vmax * 10 ** (-dynamic_range_db / 10), vmax=vmax, clip=True),
                        shading="flat", rasterized=True)
    t = np.asarray(time_s, dtype=float)
    s = np.asarray(speed_hz, dtype=float)
    for i, o in enumerate(orders):
        col, ls = order_style(o, i)
        ax.plot(t, o * s, color=col, ls=ls, lw=0.9, alpha=0.7, label=f"{order_label(o)} (k x speed)")
    ax.set(ylabel="frequency (Hz)", ylim=(0, f_max_hz), title=title or "Hilbert-Huang spectrum over the run")
    cb = fig.colorbar(img, ax=ax, pad=0.01)
    cb.set_label(f"energy a²/2 per bin ({uname}²), log scale")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9, title="order lines", title_fontsize=8)
    ax_s.plot(t, s, color="k", lw=1.0)
    ax_s.set(xlabel="time (s)", ylabel="speed (Hz)")
    ax_s.grid(alpha=0.3)
    return save_figure(fig, out)


def runup_figures(rec, tr, zt, segs, out: Path, clearance_m, centre, clr_note, hhs, criticals, criticals_note, revs,
             points_per_rev, report) -> list:
    """Draw the run-up figure set of :func:`hht_monitor_node.runup.analyze_runup` into ``out``; their paths."""
    from .figures import orbit_figure
    stem = Path(rec.get("source") or "run").stem
    paths = []
    crit_title = f" (critical speeds: {criticals_note})" if criticals and criticals_note else ""
    ot = report["order_tracking"]
    method = ("orders: Vold-Kalman filter, half-bandwidth " + ", ".join(f"{k} {v[0]:.2g}-{v[1]:.2g} Hz" for k, v in
                                                                       ot["bandwidth_hz"].items())
              + "; negligible: below 0.1 % of the largest order")
    for c in ("lateral_y_m", "lateral_z_m"):
        name, unit, _ = CHANNEL_NAMES[c]
        p = out / f"{stem}_bode_{c.split('_')[1]}.png"
        neg = [lab for lab, v in report["peaks"][c].items() if v.get("negligible")]
        ns = [x for x in report["non_synchronous"][c] if x["kind"] == "non-synchronous"]
        bode_figure(tr, c, p, unit=unit, criticals=criticals, negligible=neg, non_synchronous=ns, method=method,
                       title=f"{stem}: Bode plot, {name} (disc){crit_title}")
        paths.append(p)
    p = out / f"{stem}_polar_1x.png"
    polar_figure(tr, "lateral_y_m", p, order=1.0, title=f"{stem}: polar plot of 1X, vertical y (0-peak {{unit}}, deg)")
    paths.append(p)
    a, b = max(segs, key=lambda s: s[1] - s[0])
    t, ang, y = rec["time_s"][a:b], rec["shaft_angle_deg"][a:b], rec["lateral_y_m"][a:b]
    o_ax, o_sp, o_spec = order_spectra(t, ang, y, revs=revs, points_per_rev=points_per_rev)
    f_top = 10.0 * float(o_sp.max())
    dt = np.diff(t)
    if np.allclose(dt, dt[0], rtol=1e-6):             # one sample rate: Hann-windowed time blocks
        dur = float(t[-1] - t[0])
        f_axis, tb, spec_hz = hz_spectra(t, y, 1.0 / float(dt[0]), block_s=min(1.0, max(dur / 40.0, 8 * dt[0])),
                                         f_max_hz=f_top)
        sp_hz = np.interp(tb, tr.time_s, tr.speed_hz)
    else:                                             # the order spectra mapped to Hz (f = order x speed)
        f_axis = np.linspace(0.0, f_top, 400)
        spec_hz = np.nan_to_num(np.stack([np.interp(f_axis, o_sp[i] * o_ax, o_spec[i], right=np.nan)
                                          for i in range(o_sp.size)]))
        sp_hz = o_sp
    p = out / f"{stem}_waterfall.png"
    waterfall_figure(o_ax, o_sp, o_spec, f_axis, sp_hz, spec_hz, p,
                        title=f"{stem}: waterfall of the vertical response (blocks of {revs} revolutions)")
    paths.append(p)
    # centreline: mean position per revolution
    th = unwrap_angle_deg(ang)
    rev = np.floor(th / 360.0).astype(np.int64)
    cuts = np.flatnonzero(np.diff(rev)) + 1
    ym = np.array([y[s:e].mean() for s, e in zip(cuts[:-1], cuts[1:])])
    zz = rec["lateral_z_m"][a:b]
    zm = np.array([zz[s:e].mean() for s, e in zip(cuts[:-1], cuts[1:])])
    spm = np.array([(th[e] - th[s]) / 360.0 / (t[e] - t[s]) for s, e in zip(cuts[:-1], cuts[1:])])
    p = out / f"{stem}_centreline.png"
    c_clr, c_centre, c_note = clearance_m, centre, clr_note
    if not c_clr and rec.get("configured_clearance"):          # rub off: the configured clearance, said so
        c_clr, c_centre = rec["configured_clearance"]
        c_note = "of the configuration; rub off, no stator modelled"
    centreline_figure(spm, ym, zm, p, clearance_m=c_clr, stator_centre_m=c_centre, note=c_note,
                         title=f"{stem}: shaft centreline at the disc (mean per revolution)")
    paths.append(p)
    # orbit over two revolutions around the 1X peak of the vertical response
    pk = tr.peaks("lateral_y_m").get("1X")
    if pk is not None:
        j = int(np.argmin(np.abs(t - pk["time_s"])))
        r0 = math.floor(th[j] / 360.0) - 1
        sel = (th >= 360.0 * r0) & (th < 360.0 * (r0 + 2))
        if sel.sum() > 8:
            p = out / f"{stem}_orbit_1x_peak.png"
            orbit_figure(y[sel], zz[sel], p, clearance=clearance_m, stator_centre=centre,
                         title=f"{stem}: orbit at the 1X peak ({pk['speed_hz']:.2f} Hz, 2 revolutions)"
                               + (f"; clearance {clr_note}" if clearance_m else ""))
            paths.append(p)
    p = out / f"{stem}_zones.png"
    zone_figure(zt, p, title=f"{stem}: shaft vibration S_pp at the disc against the zone boundaries")
    paths.append(p)
    if hhs:
        p = _hhs_figure(t, y, rec.get("speed_hz"), th, out / f"{stem}_hhs_time.png", stem, a, b)
        if p is not None:
            paths.append(p)
    return [str(p) for p in paths]


def _hhs_figure(t, y, speed, th, path: Path, stem: str, a: int, b: int):
    """HHS of the vertical response over the run (decimated to ~12 x the top speed)."""
    from scipy.signal import decimate

    from .hht import hht
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-6):
        return None                                  # the HHT needs one sample rate
    fs = 1.0 / float(dt[0])
    sp = np.asarray(speed[a:b], dtype=float) if speed is not None else np.gradient(th, t) / 360.0
    f_max = min(0.5 * fs, 4.0 * float(sp.max()))
    q = max(1, int(fs // (3.0 * f_max)))
    x = y - y.mean()
    if q > 1:
        x = decimate(x, q, ftype="fir", zero_phase=True)
    while x.size > 60000:                            # keep the EMD of a long run to seconds
        x = decimate(x, 2, ftype="fir", zero_phase=True)
        q *= 2
    fs_d = fs / q
    f_max = min(f_max, 0.45 * fs_d)
    r = hht(x, fs_d)
    td = t[0] + np.arange(x.size) / fs_d
    hhs_time_figure(r, td, np.interp(td, t, sp), path, f_max_hz=f_max, unit="m",
                    time_bin=max(1, x.size // 600),
                    title=f"{stem}: Hilbert-Huang spectrum of the vertical response over the run")
    return path
