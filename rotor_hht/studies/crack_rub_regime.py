"""Maps of the crack_rub case's steady regime over the parameters the paper leaves open.

    python -m rotor_hht.studies.crack_rub_regime --out DIR [--maps a,b] [--workers 1] [--figures DIR]
        [--fragility preset|light] [--verify FIELD=VALUE,...]

The paper's crack+rub response is period-1 ("harmonics of 1X order exist in the
response") and the rotor touches the stator over 60-290 deg of every revolution.
These maps run the paper's ``crack_rub`` case over the fields the rub maps of
:mod:`rotor_hht.studies.rub_regime` vary (lateral damping ratio and form, contact
damping, stator offset, speed +-5 %), with that module's machinery: the same point
runner (``evaluate_point``: reduced model, warm-up of 10 first-mode time constants,
32 steady revolutions), the same resumable JSON-lines store (``run_map``) and the
same summary fields, plus the contact arcs of every revolution
(:func:`rotor_hht.studies.rub_waveform.contact_arcs`).
The torsional ratio stays at the preset's 2 % (with the crack the lateral motion
depends on it). ``crack_rub_joint_*`` maps hold the rub and the crack_rub case at
the same settings, to answer whether one setting gives both paper regimes;
``--verify`` runs both cases at a setting with both models at 1, 2 and 4 times the
paper's step count; ``--fragility`` measures how narrow and how stable a setting's
motions are (window map, unbalance disturbances, the chunk size from rest, scaled
starts). docs/rub_regime.md ("The crack_rub case") shows and explains the results.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from rotor_hht.studies import rub_regime as rr
from rotor_hht.studies.rub_waveform import contact_arcs, contact_envelope

__all__ = ["CRACK_RUB_MAPS", "CRACK_RUB_TITLES", "FRAGILITY_MAPS", "MIN_ARC_DEG", "draw",
           "fragility_report", "joint_figure", "joint_report", "long_arc_period1", "main", "paper_like",
           "summarise_crack_rub", "torsion_decay", "verify_report"]

#: shortest contact arc (deg) of a paper-like crack_rub revolution (the paper: 60-290 deg, 230 deg)
MIN_ARC_DEG = 150
#: the crack_rub maps keep the preset's torsional ratio (with the crack the lateral motion depends on it)
FIXED = {"damping.torsional_ratio": 0.02}
#: offsets of the broad maps [m]: from a few short bounces per revolution (the cracked orbit, about
#: 12 um in radius, first touches the stator at about -11 um) to permanent contact (from 2.3-2.8 um)
OFFSETS = rr._um(-4.0, 3.0, 0.1)


def _in_contact_every_rev(r: dict) -> bool:
    return "error" not in r and r["revolutions_in_contact"] == len(r["poincare_y_m"])


def long_arc_period1(r: dict, min_arc: float = MIN_ARC_DEG) -> bool:
    """Period-1, touching in every revolution, the longest contact span of every revolution at
    least ``min_arc`` degrees but not the whole revolution (short bounces beside it allowed)."""
    return (_in_contact_every_rev(r) and r["period"] == 1 and r["longest_arc_deg"][0] >= min_arc
            and r["longest_arc_deg"][1] < 360)


def paper_like(r: dict, min_arc: float = MIN_ARC_DEG) -> bool:
    """The paper's crack_rub: period-1, ONE contact span per revolution, at least ``min_arc`` deg long
    and shorter than the whole revolution (the rotor leaves the stator every revolution)."""
    return long_arc_period1(r, min_arc) and r["spans_per_rev"] == [1, 1]


def _cr(xname, xs, yname=None, ys=(None,), fixed=None, **opts):
    return rr._grid(xname, xs, yname, ys, fixed={**FIXED, **(fixed or {})}, case="crack_rub", **opts)


def _joint(xname, xs, yname, ys, fixed=None):
    """The rub and the crack_rub case on one grid (same fields, torsional ratio 2 % for both)."""
    spec = _cr(xname, xs, yname, ys, fixed)
    spec["points"] = [{**p, "case": c} for c in ("rub", "crack_rub") for p in spec["points"]]
    return spec


#: Rayleigh ratios: the rub maps' ZETAS and the higher ratios of their offset_zeta_high
ZETAS_WIDE = rr.ZETAS + [0.04, 0.05, 0.06]

CRACK_RUB_MAPS = {
    # stator offset x lateral Rayleigh damping ratio, and the same with modal damping
    "crack_rub_offset_zeta_rayleigh": lambda: _cr("rub.offset_y_m", OFFSETS, "damping.ratio", ZETAS_WIDE),
    "crack_rub_offset_zeta_modal": lambda: _cr("rub.offset_y_m", OFFSETS, "damping.ratio", rr.ZETAS,
                                               fixed={"damping.form": "modal"}),
    # contact damping x offset at the light preset's 0.35 % and at 2 %
    "crack_rub_offset_cs_z035": lambda: _cr("rub.offset_y_m", OFFSETS, "rub.contact_damping_n_s_m", rr.CS,
                                            fixed={"damping.ratio": 0.0035}),
    "crack_rub_offset_cs_z2": lambda: _cr("rub.offset_y_m", OFFSETS, "rub.contact_damping_n_s_m", rr.CS,
                                          fixed={"damping.ratio": 0.02}),
    # speed within +-5 % of 14.64 Hz x offset (0.2 um steps) at 0.35 % and 2 %
    "crack_rub_offset_speed_z035": lambda: _cr("rub.offset_y_m", OFFSETS[::2], "speed_hz", rr.SPEEDS,
                                               fixed={"damping.ratio": 0.0035}),
    "crack_rub_offset_speed_z2": lambda: _cr("rub.offset_y_m", OFFSETS[::2], "speed_hz", rr.SPEEDS,
                                             fixed={"damping.ratio": 0.02}),
    # both cases where the rub case reaches its target (rub_regime: the island, the end of the first
    # period-doubling bubble, -4 and -5 % speed) and where crack_rub has its long arcs (1.5-2.1 um;
    # from 2 um the rub case is in contact for more than half the revolution)
    "crack_rub_joint_island": lambda: _joint("rub.offset_y_m", rr._um(0.59, 0.63, 0.0025), "damping.ratio",
                                             [0.003, 0.00325, 0.0035, 0.00375, 0.004]),
    "crack_rub_joint_bubble": lambda: _joint("rub.offset_y_m", rr._um(0.70, 0.80, 0.005), "damping.ratio",
                                             [0.02, 0.0225, 0.025, 0.0275, 0.03, 0.035]),
    "crack_rub_joint_speed_z2": lambda: _joint("rub.offset_y_m", rr._um(0.70, 0.85, 0.01), "speed_hz",
                                               rr.SPEEDS[:3], fixed={"damping.ratio": 0.02}),
    "crack_rub_joint_speed_z035": lambda: _joint("rub.offset_y_m", rr._um(0.60, 0.80, 0.01), "speed_hz",
                                                 rr.SPEEDS[:3], fixed={"damping.ratio": 0.0035}),
    "crack_rub_joint_long_arc": lambda: _joint("rub.offset_y_m", rr._um(1.50, 2.10, 0.02), "damping.ratio",
                                               [0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.06]),
}

CRACK_RUB_TITLES = {
    "crack_rub_offset_zeta_rayleigh": "crack_rub: stator offset x Rayleigh damping ratio (reduced model)",
    "crack_rub_offset_zeta_modal": "crack_rub: stator offset x modal damping ratio (reduced model)",
    "crack_rub_offset_cs_z035": "crack_rub: stator offset x contact damping c_s, zeta = 0.35 % (reduced model)",
    "crack_rub_offset_cs_z2": "crack_rub: stator offset x contact damping c_s, zeta = 2 % (reduced model)",
    "crack_rub_offset_speed_z035": "crack_rub: stator offset x speed (+-5 %), zeta = 0.35 % (reduced model)",
    "crack_rub_offset_speed_z2": "crack_rub: stator offset x speed (+-5 %), zeta = 2 % (reduced model)",
    "crack_rub_joint_island": "rub and crack_rub over the rub case's period-2 island (reduced model)",
    "crack_rub_joint_bubble": "rub and crack_rub over the end of the first period-doubling bubble (reduced model)",
    "crack_rub_joint_speed_z2": "rub and crack_rub at -5 to -3 % speed, zeta = 2 % (reduced model)",
    "crack_rub_joint_speed_z035": "rub and crack_rub at -5 to -3 % speed, zeta = 0.35 % (reduced model)",
    "crack_rub_joint_long_arc": "rub and crack_rub where crack_rub has long contact arcs (reduced model)",
    "preset_window": "rub and crack_rub around the preset (zeta 3.3 %, 0.752 um), in 1 nm and 0.1 % steps (reduced model)",
}


def _describe(r: dict) -> str:
    ch = {k: v for k, v in r["point"].get("changes", {}).items() if k not in FIXED}
    settings = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in ch.items())
    return (f"{settings}: period {r['period']}, spans/rev {r['spans_per_rev']}, longest arc "
            f"{r['longest_arc_deg']} deg (last rev {r['arc_last_deg']}), first-last contact "
            f"{contact_envelope(r['spans_deg'][-1])}, contact {100 * r['contact_fraction']:.1f} %, "
            f"1/2X {100 * r['half_x_ratio']:.2f} %")


def summarise_crack_rub(name: str, recs: list[dict]) -> str:
    """Counts of the period classes, the paper-like and long-arc period-1 points, the longest arc."""
    ok = [r for r in recs if "error" not in r]
    per = [r["period"] for r in ok]
    pl = [r for r in ok if paper_like(r)]
    la = [r for r in ok if long_arc_period1(r)]
    p1 = [r for r in ok if r["period"] == 1 and _in_contact_every_rev(r) and r["longest_arc_deg"][1] < 360]
    lines = [f"{name}: {len(recs)} points; period 1: {per.count(1)}, 2: {per.count(2)}, 3-8: "
             f"{sum(1 for p in per if p > 2)}, none <= 8: {per.count(0)}, errors: {len(recs) - len(ok)}; "
             f"permanent contact: {sum(1 for r in ok if r['contact_fraction'] == 1.0)}; long-arc period-1 "
             f"(>= {MIN_ARC_DEG} deg): {len(la)}; paper-like (one span): {len(pl)}"]
    if p1:
        best = max(p1, key=lambda r: (r["longest_arc_deg"][0], -r["spans_per_rev"][1]))
        lines.append("    longest arc with period-1: " + _describe(best))
    if la:
        env = np.array([contact_envelope(r["spans_deg"][-1]) for r in la])
        lines.append(f"    long-arc period-1 points: {min(r['spans_per_rev'][0] for r in la)}-"
                     f"{max(r['spans_per_rev'][1] for r in la)} spans per revolution, longest "
                     f"{min(r['longest_arc_deg'][0] for r in la)}-{max(r['longest_arc_deg'][0] for r in la)} deg, "
                     f"first contact at {env[:, 0].min()}-{env[:, 0].max()} deg, last at "
                     f"{env[:, 1].min()}-{env[:, 1].max()} deg")
    lines += ["    paper-like: " + _describe(r) for r in pl]
    return "\n".join(lines)


def joint_report(name: str, recs: list[dict]) -> str:
    """Settings of a joint map at which the rub case meets its target (rr.qualifies) and crack_rub is
    paper-like, or failing that long-arc period-1."""
    by = {}
    for r in recs:
        by.setdefault(rr.record_key(r["point"].get("changes", {})), {})[r["point"].get("case", "rub")] = r
    pairs = [(d["rub"], d["crack_rub"]) for d in by.values() if "rub" in d and "crack_rub" in d]
    q = [(a, b) for a, b in pairs if rr.qualifies(a)]
    lines = [f"{name}: {len(pairs)} settings; rub reaches its target at {len(q)}; of these crack_rub is "
             f"paper-like at {sum(paper_like(b) for _, b in q)}, long-arc period-1 at "
             f"{sum(long_arc_period1(b) for _, b in q)}, period-1 at {sum(b.get('period') == 1 for _, b in q)}"]
    q.sort(key=lambda ab: (not long_arc_period1(ab[1]), ab[1]["period"] != 1))
    for a, b in q[:8]:
        lines.append(f"    rub 1/2X {100 * a['half_x_ratio']:.1f} %; crack_rub " + _describe(b))
    if len(q) > 8:
        lines.append(f"    ... and {len(q) - 8} more")
    return "\n".join(lines)


def _classes(r: dict) -> int:
    """0 paper-like, 1 long-arc period-1, 2 other period-1, 3 permanent contact, 4 period-2, 5 period 3-8,
    6 none <= 8, 7 error."""
    if "error" in r:
        return 7
    if r["contact_fraction"] == 1.0:
        return 3
    if r["period"] == 1:
        return 0 if paper_like(r) else 1 if long_arc_period1(r) else 2
    return 4 if r["period"] == 2 else 5 if r["period"] > 2 else 6


CLASSES = [("paper-like", "#2ca02c"), (f"period 1, arc >= {MIN_ARC_DEG} deg + bounces", "#98df8a"),
           ("period 1, shorter", "#3b75af"), ("permanent contact", "#17becf"), ("period 2", "#d62728"),
           ("period 3-8", "#ff7f0e"), ("none <= 8", "#bbbbbb"), ("error", "#000000")]


def _plot_grid(recs: list[dict], x: str, y: str):
    """(plt, ys, X, Y, cell): the grid's y values, x in plot units, y indices, record -> (row, column)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rotor_hht.studies.rub_regime_figures import _scaled, axis_value
    xs = sorted({axis_value(r, x) for r in recs})
    ys = sorted({axis_value(r, y) for r in recs})
    return (plt, ys, [_scaled(x, v) for v in xs], np.arange(len(ys)),
            lambda r: (ys.index(axis_value(r, y)), xs.index(axis_value(r, x))))


def _class_panel(fig, a, X, Y, grid, colours, names) -> None:
    from matplotlib.colors import BoundaryNorm, ListedColormap
    m = a.pcolormesh(X, Y, grid, cmap=ListedColormap(colours),
                     norm=BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours)), shading="nearest")
    fig.colorbar(m, ax=a, ticks=range(len(colours))).ax.set_yticklabels(names, fontsize=7)


def _finish(plt, fig, axes, titles, x, y, ys, title, path) -> Path:
    from rotor_hht.studies.rub_regime_figures import finish_map
    return finish_map(plt, fig, axes, titles, x, y, ys, title, path)


def figure(recs: list[dict], x: str, y: str, title: str, path) -> Path:
    """Three panels over the (x, y) grid: the class (period, arc), the contact spans per revolution
    (largest over the recorded revolutions) and the longest contact arc (shortest over them)."""
    plt, ys, X, Y, cell = _plot_grid(recs, x, y)
    grids = np.full((3, len(ys), len(X)), np.nan)
    for r in recs:
        i, j = cell(r)
        grids[0, i, j] = _classes(r)
        if "error" not in r:
            grids[1, i, j], grids[2, i, j] = r["spans_per_rev"][1], r["longest_arc_deg"][0]
    fig, axes = plt.subplots(1, 3, figsize=(17, 4.6))
    _class_panel(fig, axes[0], X, Y, grids[0], [c for _, c in CLASSES], [t for t, _ in CLASSES])
    m1 = axes[1].pcolormesh(X, Y, grids[1], cmap="viridis", vmin=0, vmax=max(10, np.nanmax(grids[1])),
                            shading="nearest")
    fig.colorbar(m1, ax=axes[1], label="contact spans per revolution")
    m2 = axes[2].pcolormesh(X, Y, grids[2], cmap="magma", vmin=0, vmax=360, shading="nearest")
    fig.colorbar(m2, ax=axes[2], label="longest contact arc [deg]")
    return _finish(plt, fig, axes, ("class: period, contact arc", "contact spans per revolution (most of the "
                                    "32 revolutions)", "longest contact arc per revolution (least of the 32)"),
                   x, y, ys, title, path)


def joint_figure(recs: list[dict], x: str, y: str, title: str, path) -> Path:
    """Two panels over the (x, y) grid of a joint map: the rub case's period (x: its target, period-2
    with 1/2X >= 5 % of 1X) and the crack_rub case's class, the same settings marked."""
    from rotor_hht.studies.rub_regime_figures import PERIOD_CLASSES, _pclass
    plt, ys, X, Y, cell = _plot_grid(recs, x, y)
    G = np.full((2, len(ys), len(X)), np.nan)
    target = []
    porder = [c for c, _, _ in PERIOD_CLASSES]
    for r in recs:
        i, j = cell(r)
        if r["point"].get("case") == "crack_rub":
            G[1, i, j] = _classes(r)
        else:
            G[0, i, j] = porder.index(_pclass(r))
            if rr.qualifies(r):
                target.append((X[j], i))
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.4))
    _class_panel(fig, axes[0], X, Y, G[0], [c for _, _, c in PERIOD_CLASSES],
                 [f"period {t}" if t[0].isdigit() else t for _, t, _ in PERIOD_CLASSES])
    _class_panel(fig, axes[1], X, Y, G[1], [c for _, c in CLASSES], [t for t, _ in CLASSES])
    for a in axes if target else ():
        a.plot(*zip(*target), "x", color="black", ms=5, mew=1.2)
    return _finish(plt, fig, axes, ("rub case: period (x: 1/2X >= 5 % of 1X, contact every revolution < 1/2 of it)",
                                    "crack_rub case at the same settings (x: the rub case's target)"),
                   x, y, ys, title, path)


#: The settings whose fragility --fragility reports: the preset (both cases, in the window the joint
#: maps found) and the lightly damped preset (rub only: the island).
SETTINGS = {"preset": (("rub", "crack_rub"), dict(rr.PRESET), "preset_window"),
            "light": (("rub",), dict(rr.LIGHT), "light_window")}
#: Both settings' neighbourhoods, finely: how wide their windows are.
FRAGILITY_MAPS = {
    "light_window": lambda: rr._grid("rub.offset_y_m", rr._um(0.59, 0.63, 0.0025), "damping.ratio",
                                      [0.003, 0.003125, 0.00325, 0.003375, 0.0035, 0.003625, 0.00375, 0.003875,
                                       0.004], fixed=FIXED),
    "preset_window": lambda: _joint("rub.offset_y_m", rr._um(0.745, 0.765, 0.001), "damping.ratio",
                                       [round(0.026 + 0.001 * k, 4) for k in range(11)]),
}
#: unbalance disturbances: the force x (1 + eps) for n revolutions, then back
KICKS = [(e, n) for e in (-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2) for n in (2, 4)]
#: how many samples (degrees) each advance() call integrates, from rest
CHUNKS = (1, 45, 90, 180, 360, 720, 1000, 3600)


def _advance(integ, samples: int, chunk: int = 360) -> np.ndarray:
    out, done = [], 0
    while done < samples:
        k = min(chunk, samples - done)
        out.append(integ.advance(k))
        done += k
    return np.concatenate(out)


def _fragility_batch(items: list) -> list:
    """Engine task: (case, changes, kind, value, model) -> the class of 32 revolutions. ``kick``, value
    (eps, n): from the default start and the warm-up, the unbalance force x (1 + eps) for n revolutions,
    then the warm-up again; ``chunk``, value c: from rest, advanced c samples at a time."""
    from rotor_hht.studies.rub_waveform import half_x_ratio, period
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.newmark import make_integrator
    out = []
    for case, changes, kind, value, model in items:
        cfg = preset("paper", case).replace(**changes)
        warm = 360 * rr.warmup_revolutions(cfg)
        p0, chunk = None, 360
        if kind == "kick":
            integ = make_integrator(cfg, model, "steady")
            _advance(integ, warm)
            p0 = period(_advance(integ, 360 * 32)[:, 0])
            ub = integ.lf.unbalance.force
            integ.lf.unbalance.force = ub * (1 + value[0])
            _advance(integ, 360 * value[1])
            integ.lf.unbalance.force = ub
            _advance(integ, warm)
        else:
            integ, chunk = make_integrator(cfg, model, "static"), value
            _advance(integ, warm, chunk)
        o = _advance(integ, 360 * 32, chunk)
        out.append({"period": period(o[:, 0]), "half_x_ratio": half_x_ratio(o[:, 0]), "period_before": p0,
                    **contact_arcs(o[:, 3] > 0.5)})
    return out


def torsion_decay(changes: dict | None = None, revolutions: int = 4) -> str:
    """The torsional ring of the preset's rub case (with ``changes``) left alone: after the warm-up the
    stator is moved away (no contact); the largest twist of each revolution over that of the one before."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.modal import natural_frequencies
    from rotor_sim_node.model.newmark import make_integrator
    cfg = preset("paper", "rub").replace(**(changes or {}))
    integ = make_integrator(cfg, "reduced", "steady")
    _advance(integ, 360 * rr.warmup_revolutions(cfg))
    integ.lf.rub.clearance = 1.0                 # clearance 1 m: the stator is never touched again
    tx = _advance(integ, 360 * revolutions)[:, 2].reshape(revolutions, 360)
    peaks = np.abs(tx).max(axis=1)
    z, f_t = cfg.damping.torsional_ratio, natural_frequencies(cfg)["torsional"][0]
    return (f"torsional ring after the last contact: one revolution leaves "
            f"{', '.join(f'{v:.3f}' for v in peaks[1:] / peaks[:-1])} of the amplitude; zeta {100 * z:g} % at "
            f"{f_t:.2f} Hz predicts exp(-2 pi zeta f_t / f) = {np.exp(-2 * np.pi * z * f_t / cfg.speed_hz):.3f}")


def _mark(r: dict) -> str:
    if r["point"].get("case", "rub") == "rub":
        return f"p{r['period']}{'*' if rr.qualifies(r) else ''}"
    return f"p{r['period']}{'+' if long_arc_period1(r) else ''}"


def fragility_report(out_dir, name: str = "preset", workers: int | None = 1, models=("reduced", "full")) -> str:
    """A setting of SETTINGS: its window (map), unbalance disturbances, the chunk size from rest, the
    rub case's scaled starts (rub_regime.basin_scan) and, for the preset, the torsional decay."""
    from rotor_hht.engine import run_batches
    cases, changes, window = SETTINGS[name]
    recs = rr.run_map(window, out_dir, workers=workers, progress=False)
    lines = [f"{name} {changes}; window map {window} ({len(recs)} points): * the rub target, + crack_rub long-arc "
             f"period-1"]
    for case in cases:
        for key, along in (("damping.ratio", "rub.offset_y_m"), ("rub.offset_y_m", "damping.ratio")):
            row = sorted((r for r in recs if r["point"].get("case", "rub") == case
                          and abs(r["point"]["changes"][key] - changes[key]) < 1e-12),
                         key=lambda r: r["point"]["changes"][along])
            lines.append(f"  {case} at {key} = {changes[key]:g}, along {along}: "
                         + ", ".join(f"{r['point']['changes'][along]:g} {_mark(r)}" for r in row))
    items = [(c, changes, "kick", k, m) for c in cases for m in models for k in KICKS]
    items += [(c, changes, "chunk", k, m) for c in cases for m in models for k in CHUNKS]
    for (case, _, kind, value, model), r in zip(items, run_batches(_fragility_batch, items, workers=workers,
                                                                   batch_size=1)):
        what = (f"unbalance x {1 + value[0]:g} for {value[1]} revolutions (period before: {r['period_before']})"
                if kind == "kick" else f"from rest, advanced {value} samples at a time")
        lines.append(f"  {case:9s} {model:7s} {what}: period {r['period']}, 1/2X {100 * r['half_x_ratio']:.2f} %, "
                     f"spans/rev {r['spans_per_rev']}, longest arc {r['longest_arc_deg']} deg")
    lines.append(rr.basin_scan(changes, workers=workers))
    lines.append(torsion_decay(changes))
    return "\n".join(lines)


def verify_points(changes: dict) -> list[dict]:
    """Both cases at ``changes``: reduced and full order, at the paper's step, half and a quarter of it."""
    return [{"case": case, "changes": {**FIXED, **changes}, "model": model, "steps_per_degree": spd}
            for case in ("rub", "crack_rub") for model in ("reduced", "full") for spd in (50, 100, 200)]


def verify_report(changes: dict, workers: int | None = 1) -> str:
    """One line per case, model and step (verify_points): period, 1/2X, spans, the rub target, the class."""
    from rotor_hht.engine import run_batches
    lines = [f"verify {changes}:"]
    for r in run_batches(rr.evaluate_batch, verify_points(changes), workers=workers, batch_size=1):
        pt = r["point"]
        head = f"  {pt['case']:9s} {pt['model']:7s} steps/deg {pt['steps_per_degree']:3d}: "
        if "error" in r:
            lines.append(head + r["error"])
            continue
        lines.append(head + f"period {r['period']}, 2 revs apart {r['mismatch'][1]:.2g}, 1/2X "
                     f"{100 * r['half_x_ratio']:.2f} %, contact {100 * r['contact_fraction']:.1f} %, spans/rev "
                     f"{r['spans_per_rev']}, longest arc {r['longest_arc_deg']} deg, first-last contact "
                     f"{contact_envelope(r['spans_deg'][-1])}; rub target {rr.qualifies(r)}, "
                     f"class {CLASSES[_classes(r)][0]}")
    return "\n".join(lines)


def _records(name: str, out_dir) -> list[dict]:
    want = {rr.record_key(p) for p in rr.map_points(name)["points"]}
    return [r for r in rr.load_map(Path(out_dir) / f"{name}.jsonl") if rr.record_key(r["point"]) in want]


def draw(out_dir, fig_dir, names) -> list[Path]:
    """``crack_rub_<map>.png`` of the stored crack_rub and joint maps in ``names`` (a joint map, one
    holding both cases, gets joint_figure)."""
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = []
    for n in names:
        spec, recs = rr.map_points(n), _records(n, out_dir)
        cases = {r["point"].get("case", "rub") for r in recs}
        if recs and spec["y"] and "crack_rub" in cases:
            title = f"{n}: {CRACK_RUB_TITLES.get(n) or rr.MAP_TITLES.get(n, '')}"
            path = fig_dir / f"{n if n.startswith('crack_rub_') else 'crack_rub_' + n}.png"
            out.append((joint_figure if "rub" in cases else figure)(recs, spec["x"], spec["y"], title, path))
    return out


rr.register_maps({**CRACK_RUB_MAPS, **FRAGILITY_MAPS})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rotor_hht.studies.crack_rub_regime",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="directory of the map records (<map>.jsonl)")
    ap.add_argument("--maps", default=",".join(CRACK_RUB_MAPS), help="comma-separated map names (default: all)")
    ap.add_argument("--workers", type=int, default=1, help="Dask worker processes; 0 = serial (default 1)")
    ap.add_argument("--figures", default=None, help="also draw the figures into this directory")
    ap.add_argument("--no-run", action="store_true", help="only summarise and draw stored records")
    ap.add_argument("--fragility", action="append", default=[], choices=list(SETTINGS),
                    help="also print how fragile a setting is: window, disturbances, chunk size (repeatable)")
    ap.add_argument("--verify", action="append", default=[], metavar="FIELD=VALUE,...",
                    help="also run both cases at these settings with both models and both steps (repeatable)")
    args = ap.parse_args(argv)
    names = [n for n in args.maps.split(",") if n]
    for n in names:
        if n not in CRACK_RUB_MAPS:
            print(f"error: --maps: {n!r} is not a crack_rub map; allowed: {', '.join(CRACK_RUB_MAPS)}",
                  file=sys.stderr)
            return 2
    for n in names:
        if not args.no_run:
            rr.run_map(n, args.out, workers=args.workers)
        recs = _records(n, args.out)
        if recs:
            joint = {r["point"]["case"] for r in recs} == {"rub", "crack_rub"}
            print((joint_report if joint else summarise_crack_rub)(n, recs), flush=True)
    for v in args.verify:
        print(verify_report({k: float(x) for k, x in (kv.split("=") for kv in v.split(","))}, args.workers))
    for name in args.fragility:
        print(fragility_report(args.out, name, workers=args.workers), flush=True)
    if args.figures:
        for path in draw(args.out, args.figures, names + [SETTINGS[n][2] for n in args.fragility]):
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
