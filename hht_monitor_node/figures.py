"""Figures as PNG (matplotlib, Agg, no pyplot state): the paper's four-panel view, orbit, Campbell.

``four_panel_figure`` draws, for one channel over four revolutions, the views
of Patel & Darpe (2009): (a) waveform against shaft angle, (b) FFT amplitude
against rotation order with the orders found marked, (c) instantaneous
frequency of the IMFs against shaft angle and (d) the Hilbert-Huang spectrum
(darker = more energy, log scale). Frequencies read as f / fs on the left, as
the paper plots them, and in orders of rotation on the right.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .hht import HHTResult, fft_spectrum, fft_window_for, hht, spectral_peaks  # noqa: E402
from .hht._checks import check_rate, check_signal  # noqa: E402

__all__ = ["four_panel_figure", "orbit_figure", "campbell_figure", "campbell_crossings", "choose_f_max", "scaled_unit", "save_figure",
           "FOUR_PANEL_AXES"]

FOUR_PANEL_AXES = 5          # waveform, FFT, IF, HHS and the HHS colour bar
_PREFIXES = {"m": ((1.0, "m"), (1e-3, "mm"), (1e-6, "µm"), (1e-9, "nm")),
             "rad": ((1.0, "rad"), (1e-3, "mrad"), (1e-6, "µrad"))}
_DPI = 110


def scaled_unit(x, unit: str) -> tuple[float, str]:
    """A display factor and unit (m -> µm, rad -> mrad, ...) for values like ``x``."""
    if unit not in _PREFIXES:
        return 1.0, unit
    peak = float(np.max(np.abs(x))) if np.size(x) else 0.0
    for factor, name in _PREFIXES[unit]:
        if peak >= factor:
            return 1.0 / factor, name
    factor, name = _PREFIXES[unit][-1]
    return 1.0 / factor, name


def _weighted_quantile(v: np.ndarray, w: np.ndarray, q: float) -> float:
    order = np.argsort(v)
    c = np.cumsum(w[order])
    return float(v[order][min(np.searchsorted(c, q * c[-1]), v.size - 1)])


def choose_f_max(result: HHTResult, f_rot: float, *, min_share: float = 0.01) -> float:
    """Upper frequency for the IF and HHS panels: 1.3 x the highest energy-weighted 95th
    percentile IF (weights a^2, interior) of the IMFs holding >= ``min_share`` of the energy;
    at least 6X, at most fs / 2, rounded up to a whole order."""
    top = 6.0 * f_rot
    share = result.energy_share
    for i in np.nonzero(share >= min_share)[0]:
        f = result.frequency[i, result.interior]
        w = result.amplitude[i, result.interior] ** 2
        if f.size and w.sum() > 0:
            top = max(top, 1.3 * _weighted_quantile(f, w, 0.95))
    top = min(top, result.fs / 2.0)
    return min(np.ceil(top / f_rot) * f_rot, result.fs / 2.0)


def save_figure(fig: Figure, out) -> Figure:
    """Write ``fig`` to ``out`` (its folder created) at the figures' resolution; return it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=_DPI)
    return fig


def four_panel_figure(signal, fs: float, f_rot: float, out, *, unit: str = "m", title: str = "",
                      shaft_angle_deg=None, result: HHTResult | None = None,
                      f_max_hz: float | None = None, max_order: float | None = None,
                      min_share: float = 0.01, dynamic_range_db: float = 40.0,
                      ylabel: str | None = None) -> Figure:
    """Write the four-panel view of ``signal`` to ``out`` (PNG) and return the figure.

    Parameters
    ----------
    signal : array_like, 1-D
        One channel, normally four revolutions (1440 samples at 360 per revolution).
    fs, f_rot : float
        Sample rate and shaft speed, Hz.
    unit : str
        Unit of ``signal`` ("m" or "rad" get a readable prefix).
    shaft_angle_deg : array_like, optional
        Angle of each sample; default 360 f_rot t from 0.
    result : HHTResult, optional
        A precomputed ``hht(signal, fs)``.
    f_max_hz : float, optional
        Top of the IF and HHS panels (default :func:`choose_f_max`).
    max_order : float, optional
        Right end of the FFT panel in orders (default the larger of 10 and f_max / f_rot).
    min_share : float
        IMFs below this energy share are left out of the IF panel.
    dynamic_range_db : float
        HHS colour range below its maximum (energy, 10 log10).
    ylabel : str, optional
        Name of the quantity on the waveform axis (default from ``unit``).
    """
    x = check_signal(signal, "signal", min_len=8)
    fs = check_rate(fs, "fs")
    f_rot = check_rate(f_rot, "f_rot")
    r = result if result is not None else hht(x, fs)
    angle = (np.arange(x.size) * 360.0 * f_rot / fs if shaft_angle_deg is None
             else np.asarray(shaft_angle_deg, dtype=float) - float(np.asarray(shaft_angle_deg)[0]))
    k, uname = scaled_unit(x, unit)
    f_top = choose_f_max(r, f_rot, min_share=min_share) if f_max_hz is None else check_rate(f_max_hz, "f_max_hz")
    o_top = max(10.0, f_top / f_rot) if max_order is None else float(max_order)
    ang_max = float(angle[-1]) if angle.size else 1440.0

    fig = Figure(figsize=(12.5, 8.6), layout="constrained")
    axs = fig.subplots(2, 2)
    if title:
        fig.suptitle(title, fontsize=13)

    # (a) waveform
    ax = axs[0, 0]
    ax.plot(angle, x * k, color="k", lw=0.9)
    what = ylabel or {"m": "displacement", "rad": "twist"}.get(unit, "response")
    ax.set(xlim=(0, ang_max), xlabel="shaft angle (degrees)", ylabel=f"{what} ({uname})",
           title="(a) waveform")
    ax.set_xticks(np.arange(0, ang_max + 1, 360))
    ax.grid(alpha=0.3)

    # (b) FFT against order
    ax = axs[0, 1]
    window = fft_window_for(x.size, fs, f_rot)
    f, amp = fft_spectrum(x, fs, window=window)
    sel = (f > 0) & (f < o_top * f_rot)              # the mean is removed; nothing at or past the x-limit
    ax.vlines(f[sel] / f_rot, 0, amp[sel] * k, color="k", lw=1.2)
    peaks = [p for p in spectral_peaks(f, amp, f_rot, rel_threshold=0.05) if p.order <= o_top]
    peaks = sorted(peaks, key=lambda p: -p.amplitude)[:14]
    top = float(amp[sel].max() * k) if sel.any() else 1.0
    note = "" if window == "boxcar" else "Hann window; "
    ax.set(xlim=(0, o_top), ylim=(0, 1.3 * top if top > 0 else 1),
           xlabel="frequency (orders of rotation, f / f_rot)", ylabel=f"amplitude ({uname})",
           title=f"(b) FFT ({note}red: non-synchronous peaks)")
    ax.set_xticks(np.arange(0, o_top + 0.5, _tick_step(o_top)))
    sec = ax.secondary_xaxis("top", functions=(lambda o: o * f_rot, lambda h: h / f_rot))
    sec.set_xlabel("frequency (Hz)")
    ax.grid(alpha=0.3)
    ax_fft = ax

    # (c) instantaneous frequency of the IMFs
    ax = axs[1, 0]
    _edge_shading(ax, angle, r.interior, label="ends: Hilbert end effects")
    share = r.energy_share
    shown = [i for i in np.argsort(-share) if share[i] >= min_share][:6]
    for i in sorted(shown):
        a = r.amplitude[i]
        fi = np.where(a >= 0.05 * a.max(), r.frequency[i], np.nan) / fs
        ax.plot(angle, fi, lw=1.0, label=f"IMF {i + 1} ({100 * share[i]:.0f} %)")
    if not shown and (~np.asarray(r.interior, dtype=bool)).any():
        ax.legend(fontsize=8, loc="upper right")
    ax.set(xlim=(0, ang_max), ylim=(0, f_top / fs), xlabel="shaft angle (degrees)",
           ylabel="normalised frequency f / fs", title="(c) instantaneous frequency of the IMFs")
    ax.set_xticks(np.arange(0, ang_max + 1, 360))
    _order_axis(ax, fs, f_rot, f_top)
    if shown:
        ax.legend(fontsize=8, loc="upper right", title="IMF (energy share)", title_fontsize=8)
    ax.grid(alpha=0.3)

    # (d) Hilbert-Huang spectrum
    ax = axs[1, 1]
    step = max(1, x.size // 360)
    per_order = max(1, int(round(150 * f_rot / f_top)))       # bins centred on the orders
    df = f_rot / per_order
    n_bins = int(np.ceil(f_top / df))
    hs = r.spectrum(f_min=0.5 * df, f_max=(n_bins + 0.5) * df, n_freq=n_bins, time_bin=step)
    e = hs.energy * k * k
    vmax = float(e.max()) if e.size and e.max() > 0 else 1.0
    norm = LogNorm(vmin=vmax * 10 ** (-dynamic_range_db / 10), vmax=vmax, clip=True)
    t_edges = np.arange(hs.energy.shape[0] + 1) * step * 360.0 * f_rot / fs
    img = ax.pcolormesh(t_edges, hs.freq_edges_norm, np.ma.masked_less_equal(e, 0).T, cmap="Greys",
                        norm=norm, shading="flat", rasterized=True)
    ax.set(xlim=(0, ang_max), ylim=(0, f_top / fs), xlabel="shaft angle (degrees)",
           ylabel="normalised frequency f / fs", title="(d) Hilbert-Huang spectrum")
    ax.set_xticks(np.arange(0, ang_max + 1, 360))
    _order_axis(ax, fs, f_rot, f_top)
    cb = fig.colorbar(img, ax=ax, pad=0.02, fraction=0.05)
    cb.set_label(f"energy a²/2 per bin ({uname}²), log scale")
    # the FFT labels last, on the final layout (then frozen), so that their overlaps are measured right
    if not hasattr(fig.canvas, "get_renderer"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        FigureCanvasAgg(fig)
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    _label_peaks(fig, ax_fft, peaks, f / f_rot, amp * k, k)
    return save_figure(fig, out)


def _label_peaks(fig, ax, peaks, orders_axis, bars, k) -> None:
    """Name the FFT peaks without a label on a bar or on another label: the strongest first, each at its
    order (a synchronous peak over its bar; a non-synchronous one at its refined order between the
    bars, marked there by a red triangle), moved up a line at a time until clear, left out after three
    tries; kept inside the axes."""
    renderer = fig.canvas.get_renderer()
    x0, x1 = ax.get_xlim()
    taken = []
    # every bar taller than a twentieth of the highest is an obstacle (its line from 0 to its top)
    tall = np.flatnonzero((bars > 0.05 * bars.max()) & (orders_axis >= x0) & (orders_axis <= x1)) \
        if bars.size else np.array([], int)
    for p in peaks:
        xb = float(p.order)
        own = int(np.argmin(np.abs(orders_axis - xb)))             # the bar of the peak's bin
        text = p.label
        placed = None
        for lift, ha in [(lift, ha) for lift in range(4) for ha in ("center", "left", "right")]:
            a = ax.annotate(text, (xb, p.amplitude * k), xytext=({"center": 0, "left": -3, "right": 3}[ha],
                                                                  3 + 11 * lift), textcoords="offset points",
                            ha=ha, va="bottom", fontsize=8, color="k" if p.synchronous else "tab:red",
                            annotation_clip=True)
            bb = a.get_window_extent(renderer)
            if bb.x0 < ax.bbox.x0:                                  # at the left edge: start at the order
                a.set_ha("left")
                bb = a.get_window_extent(renderer)
            elif bb.x1 > ax.bbox.x1:
                a.set_ha("right")
                bb = a.get_window_extent(renderer)
            bb = bb.expanded(1.05, 1.1)
            hit = any(bb.overlaps(t) for t in taken)
            if not hit:
                for i in tall:
                    if i == own:
                        continue
                    (xd, yd0), (_, yd1) = ax.transData.transform([(orders_axis[i], 0.0), (orders_axis[i], bars[i])])
                    if bb.x0 <= xd <= bb.x1 and yd1 >= bb.y0:
                        hit = True
                        break
            if not hit and bb.x0 >= ax.bbox.x0 - 2 and bb.x1 <= ax.bbox.x1 + 2 and bb.y1 <= ax.bbox.y1:
                placed = bb
                break
            a.remove()
        if placed is not None:
            taken.append(placed)
            if not p.synchronous:
                ax.plot(xb, p.amplitude * k, "v", color="tab:red", ms=4, clip_on=True)


def _edge_shading(ax, angle, interior, label: str | None = None) -> None:
    out = ~np.asarray(interior, dtype=bool)
    if angle.size and out.any() and not out.all():
        lo = angle[np.argmax(~out)]
        hi = angle[len(out) - 1 - np.argmax(~out[::-1])]
        ax.axvspan(angle[0], lo, color="0.92", lw=0, label=label)
        ax.axvspan(hi, angle[-1], color="0.92", lw=0)


def _tick_step(n: float) -> int:
    return 1 if n <= 12 else 2 if n <= 24 else 5 if n <= 60 else 20


def _order_axis(ax, fs: float, f_rot: float, f_top: float) -> None:
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * fs / f_rot, lambda o: o * f_rot / fs))
    n = int(np.floor(f_top / f_rot))
    sec.set_yticks(np.arange(0, n + 1, _tick_step(n)))
    sec.set_ylabel("order of rotation (f / f_rot)")


def orbit_figure(y, z, out, *, unit: str = "m", title: str = "", clearance: float | None = None,
                 stator_centre: tuple[float, float] = (0.0, 0.0)) -> Figure:
    """Orbit of the lateral pair: vertical ``y`` against horizontal ``z`` (from the bearing centre
    line). The view is zoomed on the orbit; the clearance circle of radius ``clearance`` about
    ``stator_centre`` (y, z) is drawn where it passes through that view."""
    yv = check_signal(y, "y", min_len=2)
    zv = check_signal(z, "z", min_len=2)
    if yv.size != zv.size:
        raise ValueError(f"y has {yv.size} samples but z has {zv.size}: allowed equal lengths")
    k, uname = scaled_unit(np.r_[yv, zv], unit)
    fig = Figure(figsize=(6.4, 6.2), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(zv * k, yv * k, color="k", lw=1.0, label="orbit")
    ax.plot(zv[0] * k, yv[0] * k, "o", color="tab:red", ms=5, label="start")
    i = min(len(zv) - 1, max(1, len(zv) // 90))
    ax.annotate("", xy=(zv[i] * k, yv[i] * k), xytext=(zv[0] * k, yv[0] * k),
                arrowprops={"arrowstyle": "->", "color": "tab:red"})
    half = 0.6 * max(np.ptp(yv), np.ptp(zv), 1e-3 * max(np.abs(yv).max(), np.abs(zv).max(), 1e-30))
    cz, cy = 0.5 * (zv.min() + zv.max()), 0.5 * (yv.min() + yv.max())
    ax.set_xlim((cz - half) * k, (cz + half) * k)             # a square view centred on the orbit
    ax.set_ylim((cy - half) * k, (cy + half) * k)
    if clearance:
        cy, cz = stator_centre
        th = np.linspace(0, 2 * np.pi, 20001)
        ax.plot((cz + clearance * np.cos(th)) * k, (cy + clearance * np.sin(th)) * k, "--", color="0.45",
                lw=1.2, label=f"stator (clearance {clearance * k:.3g} {uname})", scalex=False, scaley=False)
    ax.set_aspect("equal", adjustable="box")
    ax.set(xlabel=f"horizontal z ({uname})", ylabel=f"vertical y ({uname})", title=title or "orbit")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return save_figure(fig, out)


_KIND_STYLE = {"forward": "-", "backward": "--", "torsional": "-.", "axial": ":"}
_ORDER_STYLE = {0.5: ("tab:purple", "-."), 1.0: ("k", "-"), 2.0: ("tab:blue", "--"), 3.0: ("tab:red", ":")}


def campbell_crossings(speeds_hz, freqs_hz_2d, labels, orders=(1.0,)) -> list[dict]:
    """Where each order line k x speed crosses each mode curve (linear interpolation between the sampled
    speeds): dicts ``order``, ``mode`` (label), ``speed_hz``, ``frequency_hz``, sorted by speed."""
    s = np.asarray(speeds_hz, dtype=float)
    f = np.asarray(freqs_hz_2d, dtype=float).reshape(s.size, -1)
    out = []
    for k in orders:
        for j, name in enumerate(labels):
            g = f[:, j] - float(k) * s
            for i in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) <= 0):
                if g[i] == g[i + 1]:
                    continue
                if g[i + 1] == 0 and i + 2 < s.size:
                    continue                     # counted as the start of the next interval
                x = s[i] + (s[i + 1] - s[i]) * g[i] / (g[i] - g[i + 1])
                out.append({"order": float(k), "mode": name, "speed_hz": float(x), "frequency_hz": float(k * x)})
    return sorted(out, key=lambda c: c["speed_hz"])


def _spread(y, gap: float) -> np.ndarray:
    """Label positions near ``y`` at least ``gap`` apart (same order)."""
    order = np.argsort(y)
    out = np.asarray(y, dtype=float).copy()
    for a, b in zip(order[:-1], order[1:]):
        if out[b] - out[a] < gap:
            out[b] = out[a] + gap
    return out


def campbell_figure(speeds_hz, freqs_hz_2d, labels, out, *, title: str = "Campbell diagram",
                    operating_speed_hz: float | None = None, orders=(1.0,)) -> Figure:
    """Natural frequencies against shaft speed, one line per mode, the order lines k x speed, and the
    crossings marked.

    ``freqs_hz_2d`` has shape (n_speeds, n_modes); ``labels`` one name per mode (its first word,
    forward / backward / torsional / axial, picks the line style; colours tell the modes apart).
    Crossings of 1X with a lateral mode (the critical speeds) get a vertical line and their speed in
    Hz and r/min; every other crossing a marker and its order. The legend sits outside the axes.
    """
    s = check_signal(speeds_hz, "speeds_hz", min_len=1)
    f = np.asarray(freqs_hz_2d, dtype=float)
    if f.ndim == 1:
        f = f[:, None]
    if f.shape[0] != s.size:
        raise ValueError(f"freqs_hz_2d has shape {f.shape}: allowed ({s.size}, n_modes)")
    if not np.isfinite(f).all():
        raise ValueError("freqs_hz_2d contains NaN or inf: allowed finite frequencies in Hz")
    labels = list(labels)
    if len(labels) != f.shape[1]:
        raise ValueError(f"labels has {len(labels)} names: allowed one per mode ({f.shape[1]})")
    fig = Figure(figsize=(10.5, 6.4), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    colours = matplotlib.colormaps["tab10"].colors
    top = max(float(f.max()), float(s.max())) * 1.08
    # modes that coincide on the drawing (e.g. forward and backward 1 of a nearly isotropic rotor, 0.004 Hz
    # apart) share one end label naming both; the later one is drawn dashed over the first, so both show
    groups: list[list[int]] = []
    for j in range(f.shape[1]):
        for g in groups:
            if np.max(np.abs(f[:, j] - f[:, g[0]])) < 0.004 * top:
                g.append(j)
                break
        else:
            groups.append([j])
    ends = _spread(np.array([f[-1, g[0]] for g in groups]), 0.035 * top)     # end labels that do not overlap
    for j, name in enumerate(labels):
        ls = _KIND_STYLE.get(name.split()[0], "-")
        shared = next(g for g in groups if j in g)
        lw = 1.6 if j == shared[0] else 1.3
        ax.plot(s, f[:, j], ls=ls if j == shared[0] else (0, (4, 3)), marker="o" if s.size < 15 else None, ms=3,
                lw=lw, color=colours[j % len(colours)], label=name)
    for gi, g in enumerate(groups):
        text = (", ".join(labels[j] for j in g) + (f"\n({', '.join(f'{f[-1, j]:.3f}' for j in g)} Hz)"
                                                    if len(g) > 1 else ""))
        ax.annotate(text, (s[-1], f[-1, g[0]]), xytext=(s[-1], ends[gi]), textcoords="data", fontsize=7,
                    va="center", color=colours[g[0] % len(colours)], annotation_clip=False, ha="left")
    s_max = float(s.max())
    for i, o in enumerate(orders):
        col, ls = _ORDER_STYLE.get(float(o), ("0.3", "-"))
        ax.plot([0, s_max], [0, o * s_max], ls=ls, color=col, lw=1.1, label=f"{o:g}X (order line)")
        x_end = min(s_max, top / o)
        ax.annotate(f"{o:g}X", (x_end, o * x_end), xytext=(-14, -10 if x_end < s_max else 4),
                    textcoords="offset points", fontsize=9, color=col, fontweight="bold")
    lateral = {n for n in labels if n.split()[0] in ("forward", "backward")}
    crit_done = []
    for c in campbell_crossings(s, f, labels, orders):
        col, _ = _ORDER_STYLE.get(c["order"], ("0.3", "-"))
        ax.plot(c["speed_hz"], c["frequency_hz"], "o", mfc="none", mec=col, ms=7, mew=1.4)
        if c["order"] == 1.0 and c["mode"] in lateral:
            if any(abs(c["speed_hz"] - x) < 0.01 * x for x in crit_done):
                continue                           # forward and backward nearly together: one label
            crit_done.append(c["speed_hz"])
            ax.axvline(c["speed_hz"], color="0.4", lw=0.9, ls=(0, (5, 3)))
            # the label, without a background, in the widest gap between the curves at that speed
            at = np.sort(np.r_[0.0, top, [np.interp(c["speed_hz"], s, f[:, j]) for j in range(f.shape[1])],
                               [o * c["speed_hz"] for o in orders]])
            at = at[(at >= 0) & (at <= top)]
            gi = int(np.argmax(np.diff(at)))
            ax.annotate(f"critical speed\n{c['speed_hz']:.2f} Hz ({60 * c['speed_hz']:.0f} r/min)",
                        (c["speed_hz"], 0.5 * (at[gi] + at[gi + 1])), xytext=(3, 0), textcoords="offset points",
                        fontsize=8, rotation=90, va="center", ha="left", color="0.2")
        else:
            # below right of the crossing; up and to the left where the operating-speed line passes near it
            near = operating_speed_hz is not None and abs(c["speed_hz"] - operating_speed_hz) < 0.08 * float(s.max())
            ax.annotate(f"{c['order']:g}X: {c['speed_hz']:.1f} Hz", (c["speed_hz"], c["frequency_hz"]),
                        xytext=(-6, 5) if near else (6, -11), textcoords="offset points", fontsize=7, color=col,
                        ha="right" if near else "left")
    if operating_speed_hz is not None:
        ax.axvline(operating_speed_hz, color="tab:red", lw=1.6, ls=(0, (1, 1.5)),
                   label=f"operating speed {operating_speed_hz:g} Hz")
        ax.annotate(f"operating\n{operating_speed_hz:g} Hz", (operating_speed_hz, 0.98 * top), xytext=(4, 0),
                    textcoords="offset points", fontsize=8, va="top", color="tab:red")
    ax.set(xlim=(0, s_max), ylim=(0, top), xlabel="shaft speed (Hz)", ylabel="natural frequency (Hz)", title=title)
    sec = ax.secondary_xaxis("top", functions=(lambda hz: hz * 60.0, lambda rpm: rpm / 60.0))
    sec.set_xlabel("shaft speed (r/min)")
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=8,
               title="modes, orders (circles: crossings)", title_fontsize=8)
    return save_figure(fig, out)
