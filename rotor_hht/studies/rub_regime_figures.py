"""Figures of the rub-regime maps: bifurcation diagrams and periodicity maps (matplotlib, Agg).

* ``bifurcation_<map>.png``: the Poincare samples of the vertical disc displacement
  (one per revolution, every recorded revolution) against the map's x parameter;
  one panel per value of the map's y parameter. One dot per revolution: a
  period-p point shows p dots, a non-periodic one a vertical smear.
* ``periodicity_<map>.png``: the period (1, 2, 3, 4, 5-8, none) on the (x, y) grid
  and, beside it, the 1/2X / 1X ratio of the vertical response, with the 5 % line.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["DOC_FIGURES", "LABELS", "axis_value", "bifurcation", "draw_all", "equivalence", "finish_map", "periodicity",
           "preset_response"]

LABELS = {
    "rub.offset_y_m": ("stator offset above the bearing line [um]", 1e6),
    "damping.ratio": ("damping ratio zeta [%]", 100.0),
    "rub.contact_damping_n_s_m": ("contact damping c_s [N s/m]", 1.0),
    "speed_hz": ("speed [Hz]", 1.0),
    "rub.clearance_m": ("clearance [um]", 1e6),
    "interference_m": ("nominal interference of the rub-free orbit [um]", 1e6),
    "integration.steps_per_degree": ("steps per degree", 1.0),
}

PERIOD_CLASSES = [(1, "1", "#3b75af"), (2, "2", "#d62728"), (3, "3", "#9467bd"), (4, "4", "#ff7f0e"),
                  (5, "5-8", "#e6c229"), (0, "none <= 8", "#bbbbbb"), (-1, "error", "#000000")]


def axis_value(rec: dict, name: str):
    if name == "interference_m":
        return rec["interference_m"]
    from rotor_hht.studies.rub_regime import BASE
    ch = rec["point"]["changes"]
    return ch.get(name, BASE.get(name))


def _scaled(name, v):
    return v * LABELS.get(name, (name, 1.0))[1]


def _label(name):
    return LABELS.get(name, (name, 1.0))[0]


def _pclass(rec) -> int:
    if "error" in rec:
        return -1
    p = rec["period"]
    return min(5, p)


def bifurcation(recs: list[dict], x: str, y: str | None, title: str, path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    groups = sorted({axis_value(r, y) for r in recs}) if y else [None]
    fig, axes = plt.subplots(len(groups), 1, figsize=(8, 1.9 * len(groups) + 0.8), sharex=True, squeeze=False)
    for ax, g in zip(axes[:, 0], groups):
        sel = [r for r in recs if (y is None or axis_value(r, y) == g) and "error" not in r]
        for r in sel:
            pts = np.asarray(r["poincare_y_m"]) * 1e6
            col = {c: k for c, _, k in PERIOD_CLASSES}[_pclass(r)]
            ax.plot(np.full(len(pts), _scaled(x, axis_value(r, x))), pts, ".", ms=1.6, color=col)
        if y:
            ax.set_title(f"{_label(y)} = {_scaled(y, g):g}", fontsize=8, loc="left")
        ax.set_ylabel("y at 0 deg [um]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(_label(x))
    handles = [plt.Line2D([], [], ls="", marker="o", color=c, label=f"period {t}") for _, t, c in PERIOD_CLASSES[:-1]]
    fig.legend(handles=handles, loc="upper right", fontsize=7, ncol=6)
    fig.suptitle(title, fontsize=9, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def periodicity(recs: list[dict], x: str, y: str, title: str, path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    xs = sorted({axis_value(r, x) for r in recs})
    ys = sorted({axis_value(r, y) for r in recs})
    P = np.full((len(ys), len(xs)), np.nan)
    H = np.full((len(ys), len(xs)), np.nan)
    order = [c for c, _, _ in PERIOD_CLASSES]
    for r in recs:
        i, j = ys.index(axis_value(r, y)), xs.index(axis_value(r, x))
        P[i, j] = order.index(_pclass(r))
        if "error" not in r:
            H[i, j] = 100 * r["half_x_ratio"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.2))
    cmap = ListedColormap([c for _, _, c in PERIOD_CLASSES])
    X = [_scaled(x, v) for v in xs]
    Y = np.arange(len(ys))
    m = a1.pcolormesh(X, Y, P, cmap=cmap, norm=BoundaryNorm(np.arange(len(order) + 1) - 0.5, len(order)),
                      shading="nearest")
    cb = fig.colorbar(m, ax=a1, ticks=range(len(order)))
    cb.ax.set_yticklabels([f"period {t}" for _, t, _ in PERIOD_CLASSES], fontsize=7)
    m2 = a2.pcolormesh(X, Y, H, cmap="magma", vmin=0, vmax=max(10.0, np.nanmax(H) if np.isfinite(H).any() else 10),
                       shading="nearest")
    fig.colorbar(m2, ax=a2, label="1/2X / 1X [%]")
    if np.isfinite(H).any() and len(xs) > 1 and len(ys) > 1:
        a2.contour(X, Y, np.nan_to_num(H), levels=[5.0], colors="cyan", linewidths=0.8)
    return finish_map(plt, fig, (a1, a2), ("period of the vertical response (revolutions)",
                                           "1/2X / 1X of the vertical response (cyan: 5 %)"),
                      x, y, ys, title, path, dpi=110, title_size=9)


def finish_map(plt, fig, axes, titles, x: str, y: str, ys, title: str, path, *, dpi: int = 100,
               title_size: int = 8) -> Path:
    """Label the panels of a map over fields ``x`` and ``y`` (rows ``ys``), title the figure, save it to
    ``path`` and close it; the path."""
    for a, t in zip(axes, titles):
        a.set_xlabel(_label(x))
        a.set_yticks(np.arange(len(ys)))
        a.set_yticklabels([f"{_scaled(y, v):g}" for v in ys], fontsize=7)
        a.set_ylabel(_label(y))
        a.set_title(t, fontsize=title_size)
    fig.suptitle(title, fontsize=9, x=0.02, ha="left")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


#: The figures docs/rub_regime.md shows: (kind, map).
DOC_FIGURES = [
    ("periodicity", "offset_zeta_rayleigh"), ("bifurcation", "offset_zeta_rayleigh"),
    ("bifurcation", "offset_fine_zeta"), ("periodicity", "offset_zeta_bubble"),
    ("periodicity", "offset_zeta_island"), ("periodicity", "island_static"),
    ("periodicity", "offset_zeta_modal"), ("periodicity", "offset_cs_z2"), ("periodicity", "offset_cs_z035"),
    ("periodicity", "offset_speed_z2"), ("periodicity", "offset_speed_z035"),
]


def draw_all(data_dir, fig_dir, names, every: bool = False) -> list[Path]:
    """The figures of the maps in ``names`` with stored records: DOC_FIGURES (all kinds if ``every``),
    and the equivalence figure when its three maps are stored."""
    from rotor_hht.studies.rub_regime import MAP_TITLES, load_map, map_points
    data_dir, fig_dir = Path(data_dir), Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = []
    for n in names:
        spec = map_points(n)
        recs = load_map(data_dir / f"{n}.jsonl")
        if not recs or spec.get("figure", True) is False:
            continue
        title = f"{n}: {MAP_TITLES.get(n, '')}"
        x, y = spec.get("plot_x", spec["x"]), spec["y"]
        if every or ("bifurcation", n) in DOC_FIGURES:
            out.append(bifurcation(recs, x, y, title, fig_dir / f"bifurcation_{n}.png"))
        if y and (every or ("periodicity", n) in DOC_FIGURES):
            out.append(periodicity(recs, x, y, title, fig_dir / f"periodicity_{n}.png"))
    eq = [(n, load_map(data_dir / f"{n}.jsonl")) for n in EQUIVALENCE]
    if all(r for _, r in eq) and any(n in names for n in EQUIVALENCE):
        out.append(equivalence(eq, fig_dir / "equivalence_offset_clearance_gravity.png"))
    return out


EQUIVALENCE = ("offset_z035", "clearance_z035", "gravity_full_z035")


def equivalence(maps: list, path) -> Path:
    """Poincare samples against the nominal interference for maps that reach it by different fields."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(maps), 1, figsize=(8, 2.2 * len(maps) + 0.6), sharex=True, squeeze=False)
    colours = {c: k for c, _, k in PERIOD_CLASSES}
    for ax, (name, recs) in zip(axes[:, 0], maps):
        for r in recs:
            if "error" in r:
                continue
            pts = (np.asarray(r["poincare_y_m"]) - r["y_mean_m"]) * 1e6
            ax.plot(np.full(len(pts), r["interference_m"] * 1e6), pts, ".", ms=1.6, color=colours[_pclass(r)])
        ax.set_title(name, fontsize=8, loc="left")
        ax.set_ylabel("y(0) - mean y [um]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(_label("interference_m"))
    fig.suptitle("same interference by stator offset, clearance or gravity model + offset: same regime",
                 fontsize=9, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def preset_response(path, revolutions: int = 8) -> Path:
    """The preset's rub case (full order): two consecutive revolutions over each other, the vertical
    and torsional order spectra (half orders marked), the contacts; one figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rotor_hht.studies.rub_waveform import order_amplitudes
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run
    res = run(preset("paper", "rub"), revolutions, model="full")
    y = (res.lateral_y_m - res.lateral_y_m.mean()) * 1e6
    rev = y.reshape(-1, 360)
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.4))
    deg = np.arange(360)
    for k, (st, lab) in enumerate((("-", "revolution n"), ("--", "revolution n + 1"), (":", "revolution n + 2"))):
        ax[0, 0].plot(deg, rev[-3 + k], st, lw=1.0, label=lab)
    c = res.contact.reshape(-1, 360)
    for k, col in ((-3, "C0"), (-2, "C1")):
        idx = np.flatnonzero(c[k])
        ax[0, 0].plot(idx, np.full(len(idx), rev[-3:].min() - 0.05 * (k + 4)), "|", color=col, ms=6)
    ax[0, 0].set_xlabel("shaft angle [deg]")
    ax[0, 0].set_ylabel("y - mean [um]")
    ax[0, 0].set_title("vertical disc response: n and n + 2 coincide, n + 1 differs (ticks: contact)", fontsize=8)
    ax[0, 0].legend(fontsize=7)
    for a, sig, name, unit in ((ax[0, 1], res.lateral_y_m, "vertical", "m"),
                               (ax[1, 0], res.torsional_rad, "torsional", "rad")):
        o, amp = order_amplitudes(sig)
        sel = o <= 10
        a.semilogy(o[sel], amp[sel] + 1e-30, ".-", lw=0.6, ms=3)
        half = (np.abs((o * 2) % 2 - 1) < 1e-9) & sel
        a.semilogy(o[half], amp[half], "o", mfc="none", color="C3", ms=5, label="half orders")
        a.set_xlabel("order (X)")
        a.set_ylabel(f"amplitude [{unit}]")
        a.set_title(f"{name} order spectrum over {revolutions} revolutions", fontsize=8)
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    for a, sig in ((ax[0, 1], res.lateral_y_m), (ax[1, 0], res.torsional_rad)):
        a.set_ylim(np.max(order_amplitudes(sig)[1]) * 1e-5, None)
    t = res.torsional_rad.reshape(-1, 360) * 1e6
    ax[1, 1].plot(np.arange(720), np.concatenate(t[-2:]), lw=0.8)
    ax[1, 1].set_xlabel("shaft angle over two revolutions [deg]")
    ax[1, 1].set_ylabel("twist [urad]")
    ax[1, 1].set_title("torsional response: the ring at f_t = 6.51X, excited in alternate patterns", fontsize=8)
    fig.suptitle("paper preset, rub case (full order, paper step): period-2", fontsize=9, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
