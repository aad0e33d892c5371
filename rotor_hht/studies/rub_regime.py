"""Maps of the rub case's steady regime over the parameters the paper leaves open.

    python -m rotor_hht.studies.regimes --out DIR [--maps a,b] [--workers 2] [--figures DIR]

Each map is a grid of points; each point is the paper's ``rub`` case with a few
fields changed (stator offset, damping ratio and form, contact damping, speed,
clearance, gravity model), run by ``simulate.run`` from the default initial state
(static sag plus the linear unbalance response) for a warm-up of
``max(min_warm, n_tau / (zeta w_1))`` (``n_tau`` damping time constants of the
first bending mode), then ``revolutions`` steady revolutions, summarised by
``rub_waveform.summary`` (Poincare samples, period, 1/2X over 1X, contact). The
points run on ``rotor_hht.engine.run_batches`` (Dask LocalCluster, ``--workers``)
and are appended to ``DIR/<map>.jsonl`` as they finish, so a run can be resumed.

The mapped fields are always set explicitly (``BASE``), so a map does not depend
on the preset it is used to choose; a map that varies ``damping.ratio`` applies it
to the torsional motion too unless it sets ``damping.torsional_ratio`` (the lateral
rub motion does not depend on the latter). Maps run the reduced model;
``preset_numerics`` (``light_numerics``: the same for ``paper_light_damping``) re-runs
the preset with the full order, at 2x and 4x the step count, with other mode counts and
from rest. ``--cases`` prints the four paper cases at a preset (``--preset``),
``--basin`` which attractor scaled starts reach. The crack_rub maps of
:mod:`rotor_hht.studies.crack_rub_regime` are maps of this study too (it registers
them: ``register_maps``, ``all_maps``); :mod:`rotor_hht.studies.regimes` is the command line of both.
docs/rub_regime.md shows and explains the results.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["BASE", "BUBBLE", "LIGHT", "MAPS", "all_maps", "register_maps", "MAP_TITLES", "PRESET", "basin_scan", "evaluate_batch", "evaluate_point",
           "format_point", "interference_m", "load_map", "map_points", "record_key", "paper_cases_report", "qualifies",
           "run_map", "statistics_report", "summarise", "warmup_revolutions"]

#: Mapped fields at their values of the earlier preset (the paper's stated values where it gives any).
BASE = {
    "damping.form": "rayleigh",
    "damping.ratio": 0.02,
    "rub.offset_y_m": 0.5e-6,
    "rub.contact_damping_n_s_m": 0.0,
    "rub.clearance_m": 1.07e-4,
    "speed_hz": 14.64,
    "gravity.model": "disc",
}

F1_HZ = 43.9          # first bending natural frequency (time constant of the warm-up)


def _cfg(point: dict):
    from rotor_sim_node.model.config import preset
    ch = dict(BASE)
    ch.update(point.get("changes", {}))
    # the maps vary one ratio for all motion unless a point sets the torsional one (the lateral
    # rub motion does not depend on it: torsion does not act back on it)
    ch.setdefault("damping.torsional_ratio", ch["damping.ratio"])
    ch["integration.steps_per_degree"] = int(point.get("steps_per_degree", 50))
    cfg = preset("paper", point.get("case", "rub")).replace(**ch)
    return cfg.replace(**{"integration.warmup_revolutions": float(warmup_revolutions(cfg, point))})


def _zeta_at(cfg, f_hz: float) -> float:
    d = cfg.damping
    if d.form == "modal":
        return d.ratio
    a, b = d.coefficients()
    w = 2 * math.pi * f_hz
    return a / (2 * w) + b * w / 2


def warmup_revolutions(cfg, point: dict | None = None) -> int:
    """max(min_warm, n_tau time constants 1/(zeta w_1) of the first bending mode), in revolutions."""
    point = point or {}
    n_tau = float(point.get("n_tau", 10.0))
    min_warm = int(point.get("min_warm", 60))
    z = _zeta_at(cfg, F1_HZ)
    tau_rev = cfg.speed_hz / (z * 2 * math.pi * F1_HZ) if z > 0 else math.inf
    return int(min(2000, max(min_warm, math.ceil(n_tau * tau_rev))))


def interference_m(cfg) -> float:
    """Nominal interference: largest e_r - clearance of the rub-free linear steady orbit (static sag
    plus the unbalance response), > 0 when that orbit would cross the stator. One number that puts
    offset, clearance and gravity model on one axis (for the rub case, where the rotor is linear)."""
    from rotor_sim_node.model.assembly import V, W, assemble
    s = assemble(cfg)
    d = cfg.disc.node
    iv, iw = s.index(d, V), s.index(d, W)
    q0 = np.linalg.solve(s.K, s.F_gravity)
    w = 2 * math.pi * cfg.speed_hz
    F = np.zeros(s.n, dtype=complex)
    me = cfg.disc.mass_kg * cfg.unbalance.eccentricity_m * w * w * np.exp(1j * math.radians(cfg.unbalance.phase_deg))
    F[iv], F[iw] = me, -1j * me
    X = np.linalg.solve(s.K - w * w * s.M + 1j * w * s.damping_matrix(w), F)
    th = np.linspace(0, 2 * math.pi, 3601)
    y = q0[iv] + (X[iv] * np.exp(1j * th)).real - cfg.rub.offset_y_m
    z = q0[iw] + (X[iw] * np.exp(1j * th)).real - cfg.rub.offset_z_m
    return float(np.max(np.hypot(y, z)) - cfg.rub.clearance_m)


def evaluate_point(point: dict) -> dict:
    """Run one point and summarise it; errors (divergence) are recorded, not raised."""
    import time

    from rotor_hht.studies.rub_waveform import summary
    from rotor_sim_node.model.simulate import run
    t0 = time.perf_counter()
    cfg = _cfg(point)
    rec = {"point": point, "warmup_revolutions": cfg.integration.warmup_revolutions}
    try:
        res = run(cfg, int(point.get("revolutions", 32)), model=point.get("model", "reduced"),
                  initial=point.get("initial", "steady"))
        rec.update(summary(res))
        from rotor_hht.studies.rub_waveform import contact_arcs
        rec.update(contact_arcs(res.contact))
    except Exception as exc:          # noqa: BLE001 - a diverged point is a result of the map
        rec["error"] = f"{type(exc).__name__}: {exc}"
    rec["interference_m"] = interference_m(cfg)
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def evaluate_batch(points: list) -> list:
    """Engine task: evaluate a batch of points (module level, pickled to the workers)."""
    return [evaluate_point(p) for p in points]


def _grid(xname, xs, yname=None, ys=(None,), fixed=None, plot_x=None, **opts):
    pts = []
    for yv in ys:
        for xv in xs:
            ch = dict(fixed or {})
            ch[xname] = float(xv) if not isinstance(xv, str) else xv
            if yname is not None:
                ch[yname] = float(yv) if not isinstance(yv, str) else yv
            pts.append({"changes": ch, **opts})
    return {"x": xname, "y": yname, "plot_x": plot_x or xname, "points": pts}


def _um(a, b, step):
    return [round(v, 4) * 1e-6 for v in np.arange(a, b + step / 2, step)]


ZETAS = [0.0025, 0.0035, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03]
#: contact damping c_s [N s/m]; c_s / (2 sqrt(k_s m_disc)) = 0, 1.1, 2.7, 5.5, 11, 22 %
CS = [0.0, 1000.0, 2500.0, 5000.0, 10000.0, 20000.0]
#: speeds within +-5 % of the paper's 14.64 Hz
SPEEDS = [round(14.64 * (1 + k / 100), 4) for k in range(-5, 6)]


def map_points(name: str) -> dict:
    """The points of a named map (rub maps and crack_rub_regime's): {"x": field, "y": field or None, "points": [...]}."""
    maps = all_maps()
    if name not in maps:
        raise ValueError(f"map = {name!r} is invalid: allowed one of " + ", ".join(maps))
    return maps[name]()


#: maps of studies built on this one, by name (:func:`register_maps`; crack_rub_regime adds its own)
_REGISTERED: dict = {}


def register_maps(maps: dict) -> None:
    """Make the maps of a study built on this one (name -> points function) known to :func:`map_points`
    and :func:`run_map` (the crack_rub study registers its maps when it is imported)."""
    clash = set(maps) & set(MAPS)
    if clash:
        raise ValueError(f"maps = {sorted(clash)!r} are invalid: allowed names that no rub map has")
    _REGISTERED.update(maps)


def all_maps() -> dict:
    """MAPS and the registered maps (those of :mod:`rotor_hht.studies.crack_rub_regime` once imported)."""
    return {**MAPS, **_REGISTERED}


MAPS = {
    # stator offset x Rayleigh damping ratio (the first look)
    "offset_zeta_rayleigh": lambda: _grid("rub.offset_y_m", _um(0.0, 2.6, 0.05), "damping.ratio", ZETAS),
    # the same with modal damping (every mode zeta)
    "offset_zeta_modal": lambda: _grid("rub.offset_y_m", _um(0.0, 2.6, 0.05), "damping.ratio", ZETAS,
                                       fixed={"damping.form": "modal"}),
    # finer offsets around the first period doubling
    "offset_fine_zeta": lambda: _grid("rub.offset_y_m", _um(0.40, 0.90, 0.01), "damping.ratio", ZETAS),
    # contact damping x offset at zeta = 2 % and 1 %
    "offset_cs_z2": lambda: _grid("rub.offset_y_m", _um(0.0, 2.6, 0.05), "rub.contact_damping_n_s_m", CS,
                                  fixed={"damping.ratio": 0.02}),
    "offset_cs_z1": lambda: _grid("rub.offset_y_m", _um(0.0, 2.6, 0.05), "rub.contact_damping_n_s_m", CS,
                                  fixed={"damping.ratio": 0.01}),
    # the period-doubling branch at higher damping, and the period-2 island at low damping
    "offset_zeta_high": lambda: _grid("rub.offset_y_m", _um(0.60, 1.20, 0.01), "damping.ratio",
                                      [0.025, 0.03, 0.035, 0.04, 0.05, 0.06]),
    "offset_zeta_island": lambda: _grid("rub.offset_y_m", _um(0.56, 0.68, 0.005), "damping.ratio",
                                        [0.003, 0.00325, 0.0035, 0.00375, 0.004]),
    # speed within +-5 % of 14.64 Hz x offset
    "offset_speed_z2": lambda: _grid("rub.offset_y_m", _um(0.3, 1.6, 0.025), "speed_hz", SPEEDS,
                                     fixed={"damping.ratio": 0.02}),
    "offset_speed_z035": lambda: _grid("rub.offset_y_m", _um(0.45, 0.85, 0.01), "speed_hz", SPEEDS,
                                       fixed={"damping.ratio": 0.0035}),
    # the first period-doubling bubble, finely
    "offset_zeta_bubble": lambda: _grid("rub.offset_y_m", _um(0.70, 0.80, 0.0025), "damping.ratio",
                                        [0.02, 0.0225, 0.025, 0.0275, 0.03, 0.035, 0.04]),
    "offset_cs_z035": lambda: _grid("rub.offset_y_m", _um(0.50, 0.75, 0.01), "rub.contact_damping_n_s_m", CS,
                                    fixed={"damping.ratio": 0.0035}),
    # coexistence: the island started from rest at the static equilibrium instead of the unbalance orbit
    "island_static": lambda: _grid("rub.offset_y_m", _um(0.56, 0.68, 0.005), "damping.ratio",
                                   [0.003, 0.00325, 0.0035, 0.00375, 0.004], initial="static"),
    # the same interference reached by the clearance and by the gravity model instead of the offset
    "clearance_z035": lambda: _grid("rub.clearance_m", [1.07e-4 - o + PRESET_OFFSET for o in _um(0.40, 0.90, 0.01)],
                                    fixed={"damping.ratio": 0.0035, "rub.offset_y_m": PRESET_OFFSET},
                                    plot_x="interference_m"),
    "gravity_full_z035": lambda: _grid("rub.offset_y_m", [o + _full_gravity_shift() for o in _um(0.40, 0.90, 0.01)],
                                       fixed={"damping.ratio": 0.0035, "gravity.model": "full"},
                                       plot_x="interference_m"),
    "offset_z035": lambda: _grid("rub.offset_y_m", _um(0.40, 0.90, 0.01), fixed={"damping.ratio": 0.0035},
                                 plot_x="interference_m"),
    # the crack_rub case over the rub case's island
    "crack_rub_island": lambda: _grid("rub.offset_y_m", _um(0.59, 0.63, 0.005), "damping.ratio",
                                      [0.003, 0.00325, 0.0035, 0.00375, 0.004], case="crack_rub",
                                      fixed={"damping.torsional_ratio": 0.02}),
    # the preset under the model order, the step, the mode count and the start
    "preset_numerics": lambda: {"x": "variant", "y": None, "figure": False, "points": _preset_variants()},
    # the same for the lightly damped preset (the island)
    "light_numerics": lambda: {"x": "variant", "y": None, "figure": False, "points": _preset_variants(LIGHT)},
    # the same for the best point of the first period-doubling bubble (the alternative regime)
    "bubble_numerics": lambda: {"x": "variant", "y": None, "figure": False,
                                "points": _preset_variants(BUBBLE, static=False, modes=False)},
}

def _choice(name: str) -> dict:
    """The fields a preset (rotor_sim_node.model.config.PRESETS) chose from the maps."""
    from rotor_sim_node.model.config import preset
    c = preset(name, "rub")
    return {"damping.ratio": c.damping.ratio, "damping.torsional_ratio": c.damping.torsional_ratio,
            "rub.offset_y_m": c.rub.offset_y_m}


#: The preset's choice (the ``paper`` preset); the numerics map runs exactly these.
PRESET = _choice("paper")
#: The lightly damped preset's (``paper_light_damping``: the island), which the 0.35 % maps are about.
LIGHT = _choice("paper_light_damping")
PRESET_OFFSET = LIGHT["rub.offset_y_m"]
#: The best point of the first period-doubling bubble (offset_zeta_bubble).
BUBBLE = {"damping.ratio": 0.025, "rub.offset_y_m": 0.76e-6}


def _full_gravity_shift() -> float:
    """Static disc deflection with the full self-weight minus that with the disc weight (< 0: lower)."""
    from rotor_sim_node.model.assembly import V, assemble
    from rotor_sim_node.model.config import preset
    ys = []
    for g in ("full", "disc"):
        s = assemble(preset("paper", "rub").replace(**{"gravity.model": g}))
        ys.append(np.linalg.solve(s.K, s.F_gravity)[s.index(s.cfg.disc.node, V)])
    return float(ys[0] - ys[1])


def _preset_variants(changes: dict | None = None, static: bool = True, modes: bool = True) -> list[dict]:
    changes = dict(PRESET if changes is None else changes)
    pts = []
    for model in ("reduced", "full"):
        for spd in (50, 100, 200):
            pts.append({"changes": dict(changes), "model": model, "steps_per_degree": spd})
    for nm in (8, 16, 24) if modes else ():
        pts.append({"changes": {**changes, "integration.n_modes": nm}, "model": "reduced"})
    for model in ("reduced", "full") if static else ():
        pts.append({"changes": dict(changes), "model": model, "initial": "static"})
    return pts


MAP_TITLES = {
    "offset_zeta_rayleigh": "stator offset x Rayleigh damping ratio (reduced model, paper step)",
    "offset_zeta_modal": "stator offset x modal damping ratio (reduced model, paper step)",
    "offset_fine_zeta": "stator offset (0.01 um steps) x Rayleigh damping ratio (reduced model)",
    "offset_zeta_high": "stator offset x Rayleigh damping ratio 2.5-6 % (reduced model)",
    "offset_zeta_island": "stator offset x Rayleigh damping ratio 0.3-0.4 % (reduced model)",
    "offset_speed_z2": "stator offset x speed (+-5 %), Rayleigh zeta = 2 % (reduced model)",
    "offset_speed_z035": "stator offset x speed (+-5 %), Rayleigh zeta = 0.35 % (reduced model)",
    "offset_zeta_bubble": "the first period-doubling bubble: stator offset (2.5 nm steps) x zeta (reduced model)",
    "offset_cs_z035": "stator offset x contact damping c_s, Rayleigh zeta = 0.35 % (reduced model)",
    "island_static": "the island of offset_zeta_island started from rest (static equilibrium)",
    "clearance_z035": "clearance instead of the offset (zeta = 0.35 %, reduced model)",
    "gravity_full_z035": "full self-weight, stator lowered by the extra sag (zeta = 0.35 %, reduced model)",
    "offset_z035": "stator offset, zeta = 0.35 % (reduced model)",
    "crack_rub_island": "the crack_rub case over the rub island: stator offset x zeta (reduced model)",
    "bubble_numerics": "the bubble point (zeta 2.5 %, 0.76 um): model order and step",
    "preset_numerics": "the preset: model order, step, modes kept, initial state",
    "light_numerics": "the lightly damped preset: model order, step, modes kept, initial state",
    "offset_cs_z2": "stator offset x contact damping c_s, Rayleigh zeta = 2 % (reduced model)",
    "offset_cs_z1": "stator offset x contact damping c_s, Rayleigh zeta = 1 % (reduced model)",
}


def qualifies(r: dict, min_half_x: float = 0.05) -> bool:
    """The rub target: period-2, 1/2X >= 5 % of 1X, touching in every revolution for less than half of it."""
    return ("error" not in r and r["period"] == 2 and r["half_x_ratio"] >= min_half_x
            and r["revolutions_in_contact"] == len(r["poincare_y_m"]) and r["contact_fraction"] < 0.5)


def summarise(name: str, recs: list[dict]) -> str:
    """Counts of the period classes of one map and the points that reach the target."""
    per = [r.get("period", -1) if "error" not in r else -1 for r in recs]
    q = [r for r in recs if qualifies(r)]
    lines = [f"{name}: {len(recs)} points; period 1: {per.count(1)}, 2: {per.count(2)}, 3-8: "
             f"{sum(1 for p in per if p > 2)}, none <= 8: {per.count(0)}, errors: {per.count(-1)}; "
             f"period-2 with 1/2X >= 5 %: {len(q)}"]
    for r in q:
        ch = r["point"].get("changes", {})
        lines.append("    " + ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                                        for k, v in ch.items())
                     + f": 1/2X {100 * r['half_x_ratio']:.1f} %, contact {100 * r['contact_fraction']:.1f} %")
    return "\n".join(lines)


def format_point(r: dict) -> str:
    """One line: the point's settings, period, mismatches, 1/2X, contact fraction and last spans."""
    pt = r["point"]
    ch = {k: v for k, v in pt.get("changes", {}).items() if k not in PRESET or PRESET[k] != v}
    head = (f"{pt.get('model', 'reduced'):7s} steps/deg {pt.get('steps_per_degree', 50):3d} "
            f"start {pt.get('initial', 'steady'):6s} {ch or ''}")
    if "error" in r:
        return f"{head}: {r['error']}"
    return (f"{head}: period {r['period']}, 1 rev apart {r['mismatch'][0]:.3g}, 2 revs apart "
            f"{r['mismatch'][1]:.2g} (of the rms), 1/2X {100 * r['half_x_ratio']:.2f} % of 1X, contact "
            f"{100 * r['contact_fraction']:.2f} %, spans {r['spans_deg']}")


def load_map(path) -> list[dict]:
    """The records of a ``.jsonl`` map file (one JSON object a line)."""
    path = Path(path)
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def record_key(point: dict) -> str:
    return json.dumps(point, sort_keys=True)


def run_map(name: str, out_dir, workers: int | None = 2, progress: bool = True) -> list[dict]:
    """Evaluate the points of map ``name`` not yet in ``out_dir/name.jsonl``; returns all its records."""
    from rotor_hht.engine import run_batches
    spec = map_points(name)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.jsonl"
    done = {record_key(r["point"]) for r in load_map(path)}
    todo = [p for p in spec["points"] if record_key(p) not in done]
    if todo:
        with path.open("a", encoding="utf-8") as fh:
            def store(first, recs):
                for r in recs:
                    fh.write(json.dumps(r) + "\n")
                fh.flush()
            run_batches(evaluate_batch, todo, workers=workers, batch_size=max(1, min(8, len(todo) // 8 or 1)),
                        progress=progress, desc=name, on_batch=store)
    want = {record_key(p) for p in spec["points"]}
    return [r for r in load_map(path) if record_key(r["point"]) in want]


def paper_cases_report(revolutions: int = 16, model: str = "full", name: str = "paper") -> str:
    """The four paper cases at the preset ``name`` (its warm-up): period, orders, contact; one line each."""
    from rotor_hht.studies.rub_waveform import contact_spans, order_amplitudes, period
    from rotor_sim_node.model.config import CASES, preset
    from rotor_sim_node.model.simulate import run
    lines = []
    for case in CASES:
        res = run(preset(name, case), revolutions, model=model)
        o, a = order_amplitudes(res.lateral_y_m)
        ot, at = order_amplitudes(res.torsional_rad)

        def rel(orders, amp, ks):
            one = amp[np.argmin(np.abs(orders - 1.0))]
            return ", ".join(f"{k:g}X {amp[np.argmin(np.abs(orders - k))] / one:.3f}" if one > 0 else f"{k:g}X -"
                             for k in ks)
        line = (f"{case}: period {period(res.lateral_y_m)}; vertical (of 1X = {a[revolutions] * 1e6:.3f} um): "
                f"{rel(o, a, (0.5, 2, 3, 4))}; torsion (of 1X): {rel(ot, at, (0.5, 2, 3, 6, 6.5, 7))}; "
                f"contact {100 * res.contact.mean():.1f} % of the samples")
        if res.contact.any():
            line += f"; spans of the last two revolutions {contact_spans(res.contact)[-2:]}"
        lines.append(line)
    return "\n".join(lines)


def statistics_report(case: str = "crack_rub", revolutions: int = 32, name: str = "paper") -> str:
    """Full order vs reduced model, statistically, for a case that is not periodic: trajectories
    separate whatever the model, so compare contact share and angles, RMS and order lines."""
    from rotor_hht.studies.rub_waveform import order_amplitudes
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run
    lines = [f"{case} ({name}), {revolutions} revolutions after the preset's warm-up, full vs reduced:"]
    for model in ("full", "reduced"):
        r = run(preset(name, case), revolutions, model=model)
        o, a = order_amplitudes(r.lateral_y_m)
        ang = np.flatnonzero(r.contact) % 360
        lo, hi = np.percentile(ang, [5, 95]) if len(ang) else (np.nan, np.nan)
        lines.append(f"  {model:7s}: contact {100 * r.contact.mean():.1f} % (5-95 % of the contact angles "
                     f"{lo:.0f}-{hi:.0f} deg), y rms {np.std(r.lateral_y_m) * 1e6:.3f} um, torsion rms "
                     f"{np.std(r.torsional_rad):.3g} rad, vertical 1X/2X/3X {a[revolutions] * 1e6:.3f}/"
                     f"{a[2 * revolutions] * 1e6:.3f}/{a[3 * revolutions] * 1e6:.3f} um")
    return "\n".join(lines)


BASIN_SCALES = (0.0, 0.25, 0.5, 0.8, 0.9, 0.94, 0.96, 0.98, 1.0, 1.02, 1.04, 1.06, 1.1, 1.25, 1.5, 2.0)


def _basin_batch(items: list) -> list:
    """Engine task: (changes, scale, warm, revolutions) -> (period, 1/2X) from the scaled start."""
    from rotor_hht.studies.rub_waveform import half_x_ratio, period
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.newmark import ReducedIntegrator
    out = []
    for changes, sc, warm, revs in items:
        it = ReducedIntegrator(preset("paper", "rub").replace(**changes), "steady")
        it._set_state(sc * it.physical_state())
        it.advance(360 * warm)
        y = it.advance(360 * revs)[:, 0]
        out.append((period(y), half_x_ratio(y)))
    return out


def basin_scan(changes: dict | None = None, scales=BASIN_SCALES, warm: int = 120, revolutions: int = 16,
               workers: int | None = 2) -> str:
    """Which attractor the rub case (the preset, or the preset with ``changes``) reaches from scaled
    starts (reduced model, on the engine's single-threaded workers): the default start's dynamic part
    (unbalance orbit about the static sag) times s; s = 0 is rest, s = 1 the default."""
    from rotor_hht.engine import run_batches
    items = [(dict(changes or {}), float(sc), warm, revolutions) for sc in scales]
    res = run_batches(_basin_batch, items, workers=workers, batch_size=1)
    out = [f"basin scan {changes or 'at the preset'}:"]
    out += [f"  start x {sc:g}: period {p}, 1/2X {100 * h:.2f} %" for sc, (p, h) in zip(scales, res)]
    return "\n".join(out)
