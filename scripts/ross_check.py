"""Check the HHT monitor against an independent simulator, ROSS (ross-rotordynamics).

    /tmp/rossvenv/bin/python scripts/ross_check.py --out-dir out/ross_check          # simulate + analyse
    /tmp/rossvenv/bin/python scripts/ross_check.py --out-dir out/ross_check --skip-sim   # analyse again
    /tmp/rossvenv/bin/python scripts/ross_check.py --out-dir DIR --cases rub_light,crack_mayes_0.4

Runs in a venv with ROSS (Python >= 3.13, ``pip install ross-rotordynamics``); imports nothing of
this project. It builds in ROSS a rotor close to the project's paper rotor (steel shaft 0.7 m x 25 mm
in 14 Timoshenko elements, 6 kg disc at mid-span, I_p 24.28e-3 / I_d 12.14e-3 kg m^2, Rayleigh
damping 3.3 % at 43.9 and 95.4 Hz), simulates the lateral time response at the disc with ROSS's own
fault models (``Rotor.run_time_response``, ``ross.faults.Crack``, ``ross.faults.Rubbing``,
``ross.faults.MisalignmentFlex``) and writes one ``.npz`` per case as ``rotor-hht analyze`` reads it
(docs/ross_check.md):

* ``time_s``, ``shaft_angle_deg`` (0 at the first sample, one sample per shaft degree),
  ``lateral_y_m`` (vertical up), ``lateral_z_m`` (90 deg from it in the sense of rotation, so forward
  whirl is y -> z), no torsional channel; ``probe_angles_deg`` = [0, 90] and ``probe_rotation`` = cw
  (the rotor frame itself: the geometry the monitor assumes for the project simulator's files);
* ROSS's frame: x horizontal, y vertical up (gravity -y), z the shaft axis from node 0 to node 14;
  the shaft turns x -> y (checked below and in the output ``frame_check``). So
  ``lateral_y = y_ross``, ``lateral_z = -x_ross``.

Then every file goes through the project's monitor from the project's venv (``.venv`` of the
repository; ``--project-python`` to change), noise-free and with seeded white noise at 30 dB SNR per
channel (relative to its mean-removed RMS): an archive run (``rotor-hht analyze DIR --workers 1``:
``table.parquet``, ``summary.json``) and, for the features and reasons (``rotor-hht analyze FILE.npz
--json`` does not write them), the same pipeline per file (``hht_monitor_node.pipeline.run_arrays`` on
``load_recording``, as ``rotor-hht analyze`` runs it); the decisions of both are compared.
``DIR/results_TAG.json`` and ``DIR/results_TAG.md`` collect the table (``--tag``, ``--project-root``:
the monitor's sources, e.g. an export of a commit).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

# --------------------------------------------------------------------------- the rotor (the paper's)
SHAFT_L_M = 0.7
SHAFT_D_M = 0.025
N_EL = 14
DISC_NODE = 7
DISC_M_KG = 6.0
DISC_IP = 24.28e-3
DISC_ID = 12.14e-3
E_PA = 2.08e11
RHO = 7850.0
POISSON = 0.3
ZETA = 0.033                      # Rayleigh, as the project's paper preset: 3.3 % at f1 and f2
F1_HZ, F2_HZ = 43.9, 95.4
K_RIGID = 1e9                     # "rigid" pinned bearings (no moment stiffness), N/m
K_ANISO_V, K_ANISO_H = 1.0e6, 2.5e5   # anisotropic bearings, vertical : horizontal = 4 : 1 (each bearing)
ECC_M = 10.597e-6                 # the paper preset's unbalance eccentricity of the disc
UNB_KGM = DISC_M_KG * ECC_M
WARMUP_S = 2.0                    # >= 12 time constants of the slowest mode at 3.3 %
KEEP_REV = 20                     # five windows of four revolutions
SNR_DB = 30.0

# case: name, truth, kind, speed, bearings, ROSS model and its parameters, sub-steps per degree
CASES = [
    dict(name="healthy_iso_10.00Hz", truth="healthy", kind="healthy", f=10.0, bearings="iso"),
    dict(name="healthy_iso_14.64Hz", truth="healthy", kind="healthy", f=14.64, bearings="iso"),
    dict(name="healthy_iso_20.00Hz", truth="healthy", kind="healthy", f=20.0, bearings="iso"),
    dict(name="healthy_aniso_14.64Hz", truth="healthy", kind="healthy", f=14.64, bearings="aniso"),
    dict(name="healthy_aniso_20.00Hz", truth="healthy", kind="healthy", f=20.0, bearings="aniso"),
    dict(name="healthy_aniso_between", truth="healthy", kind="healthy", f=None, bearings="aniso"),
    dict(name="crack_mayes_0.2", truth="crack", kind="crack", f=14.64, bearings="iso",
         crack_model="Mayes", depth_ratio=0.2, sub=4),
    dict(name="crack_mayes_0.4", truth="crack", kind="crack", f=14.64, bearings="iso",
         crack_model="Mayes", depth_ratio=0.4, sub=4),
    dict(name="crack_gasch_0.4", truth="crack", kind="crack", f=14.64, bearings="iso",
         crack_model="Gasch", depth_ratio=0.4, sub=4),
    dict(name="rub_light", truth="rub", kind="rub", f=14.64, bearings="iso", margin=0.3, sub=8),
    dict(name="rub_heavy", truth="rub", kind="rub", f=14.64, bearings="iso", margin=1.5, sub=8),
    dict(name="misalign_flex_parallel", truth="healthy (misalignment)", kind="misalignment", f=14.64,
         bearings="iso", mis_type="parallel"),
    dict(name="misalign_flex_combined", truth="healthy (misalignment)", kind="misalignment", f=14.64,
         bearings="iso", mis_type="combined"),
]
CRACK_ELEMENT = 6                 # nodes 6-7: the element next to the disc, drive-end side
CRACK_MODES = 12                  # pseudo-modal reduction, as ROSS's crack examples: the full model's
                                  # explicit (lagged) crack force diverges at a/D 0.4 (local element modes)
RUB_ELEMENT = DISC_NODE           # ROSS applies the contact at the element's left node: the disc node
RUB_K = 5e7                       # contact stiffness, N/m
RUB_C = 20.0                      # contact damping, N s/m
RUB_MU = 0.2                      # friction coefficient (the project's)
MIS = dict(n=0, mis_distance_x=2e-4, mis_distance_y=2e-4, mis_angle=5 * np.pi / 180, radial_stiffness=40e3,
           bending_stiffness=38e3)   # ROSS's own example values, at the drive-end element


def _ross():
    warnings.filterwarnings("ignore")
    import contextlib
    import io
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        import ross as rs  # its thermodynamics dependency prints a REFPROP notice on import
    return rs


def build_rotor(rs, bearings: str):
    steel = rs.Material(name="steel_rotor_hht", rho=RHO, E=E_PA, Poisson=POISSON)
    le = SHAFT_L_M / N_EL
    shaft = [rs.ShaftElement(le, idl=0.0, odl=SHAFT_D_M, material=steel, shear_effects=True, rotary_inertia=True,
                             gyroscopic=True) for _ in range(N_EL)]
    disc = rs.DiskElement(n=DISC_NODE, m=DISC_M_KG, Id=DISC_ID, Ip=DISC_IP)
    if bearings == "iso":
        kx = ky = K_RIGID
    else:
        kx, ky = K_ANISO_H, K_ANISO_V   # ROSS x horizontal, y vertical
    brg = [rs.BearingElement(n=0, kxx=kx, kyy=ky, cxx=0.0, cyy=0.0),
           rs.BearingElement(n=N_EL, kxx=kx, kyy=ky, cxx=0.0, cyy=0.0)]
    w1, w2 = 2 * np.pi * F1_HZ, 2 * np.pi * F2_HZ
    alpha = 2 * ZETA * w1 * w2 / (w1 + w2)
    beta = 2 * ZETA / (w1 + w2)
    return rs.Rotor(shaft, [disc], brg, alpha=alpha, beta=beta)


def lateral_modes(rotor, speed_rad_s: float = 0.0, n: int = 4) -> list[float]:
    m = rotor.run_modal(speed=speed_rad_s, num_modes=16)
    return [float(x) for x in np.sort(m.wn / 2 / np.pi)[:n]]


def frame_check(rs) -> dict:
    """Which way ROSS's shaft turns in its (x, y): the branch of the second mode that the disc's
    gyroscopic moment stiffens with speed is the forward whirl (physics, not ROSS's label); the sense
    of its orbit in (x, y) from the eigenvector: x y' - y x' ~ Im(u_x conj(u_y)) > 0 for x -> y."""
    rotor = build_rotor(rs, "iso")
    out = {}
    for sp in (0.0, 2 * np.pi * 200):
        m = rotor.run_modal(speed=sp, num_modes=16)
        out[sp] = m
    m0, m1 = out[0.0], out[2 * np.pi * 200]
    f0 = np.sort(m0.wn / 2 / np.pi)
    second = f0[2]                                  # the second bending pair at rest (~294 Hz)
    wn1 = m1.wn / 2 / np.pi
    ev = m1.evectors
    nd = rotor.ndof
    res = {"second_pair_at_rest_hz": float(second), "branches_at_200hz": []}
    for i in np.argsort(wn1):
        f = float(wn1[i])
        if not (0.5 * second < f < 1.6 * second):
            continue
        u = ev[:nd, i]
        node = 3                                      # the disc tilts; the mid-span node is still in mode 2
        ux, uy = u[node * 6 + 0], u[node * 6 + 1]
        lam = m1.evalues[i]
        sgn = np.sign(np.imag(lam)) or 1.0           # motion Re(u exp(lam t)): the sense follows Im(lam)
        sense = float(np.sign(np.imag(ux * np.conj(uy))) * sgn)
        res["branches_at_200hz"].append({"f_hz": f, "rises_with_speed": bool(f > second),
                                         "orbit_sense_xy": "x->y" if sense > 0 else "y->x",
                                         "ross_label": str(m1.whirl_direction()[i])})
    rising = [b for b in res["branches_at_200hz"] if b["rises_with_speed"]]
    res["forward_whirl_in_ross_xy"] = rising[0]["orbit_sense_xy"] if rising else "undetermined"
    res["unbalance_force"] = "ROSS unbalance_force_over_time: Fx = m e w^2 cos(wt + phase), Fy = m e w^2 sin(wt + phase)"
    return res


def orbit_sense(a, b) -> float:
    """> 0 when the orbit (a, b) turns a -> b (mean of a b' - b a')."""
    a = a - a.mean()
    b = b - b.mean()
    return float(np.mean(a * np.gradient(b) - b * np.gradient(a)))


def between_speed(rs) -> float:
    """A speed between the anisotropic rotor's horizontal and vertical first criticals (backward 1X)."""
    modes = lateral_modes(build_rotor(rs, "aniso"), 0.0, 2)
    return round(float(np.sqrt(modes[0] * modes[1])), 2)


def simulate(rs, case: dict) -> tuple[dict, dict]:
    """(arrays of the .npz, ground truth / parameters)"""
    from ross.faults import Crack, MisalignmentFlex, Rubbing
    f = case["f"]
    sub = int(case.get("sub", 1))
    w = 2 * np.pi * f
    rotor = build_rotor(rs, case["bearings"])
    n_warm = int(np.ceil(WARMUP_S * f))
    n_tot = n_warm + KEEP_REV
    dt = 1.0 / (360.0 * f * sub)
    t = np.arange(n_tot * 360 * sub + 1) * dt
    node, mag, ph = [DISC_NODE], [UNB_KGM], [0.0]
    info = {"speed_hz": f, "bearings": case["bearings"], "unbalance_kg_m": UNB_KGM, "warmup_revolutions": n_warm,
            "kept_revolutions": KEEP_REV, "dt_s": dt, "substeps_per_degree": sub,
            "lateral_modes_at_rest_hz": lateral_modes(rotor, 0.0, 4)}
    fault = None
    t0 = time.time()
    with _quiet():
        if case["kind"] == "healthy":
            F = rotor.unbalance_force_over_time(node, mag, ph, w, t)
            res = rotor.run_time_response(w, F.T, t, method="newmark", weight=True)
            info["ross_model"] = "Rotor.run_time_response (unbalance_force_over_time, weight=True, newmark)"
        elif case["kind"] == "crack":
            fault = Crack(rotor, n=CRACK_ELEMENT, depth_ratio=case["depth_ratio"], crack_model=case["crack_model"])
            res = fault.run(node, mag, ph, w, t, model_reduction={"num_modes": CRACK_MODES})
            info["ross_model"] = (f"ross.faults.Crack(n={CRACK_ELEMENT}, depth_ratio={case['depth_ratio']}, "
                                  f"crack_model={case['crack_model']!r}).run (Rotor.run_crack; weight included; "
                                  f"model_reduction={{'num_modes': {CRACK_MODES}}}, pseudo-modal)")
        elif case["kind"] == "rub":
            sag, amp = case["_sag_amp"]
            dist = sag + amp * (1.0 - case["margin"])
            fault = Rubbing(rotor, n=RUB_ELEMENT, distance=dist, contact_stiffness=RUB_K, contact_damping=RUB_C,
                            friction_coeff=RUB_MU, torque=False)
            res = fault.run(node, mag, ph, w, t, weight=True)
            info["ross_model"] = (f"ross.faults.Rubbing(n={RUB_ELEMENT}, distance={dist:.4e}, contact_stiffness="
                                  f"{RUB_K:g}, contact_damping={RUB_C:g}, friction_coeff={RUB_MU:g}, torque=False)"
                                  ".run (Rotor.run_rubbing; weight=True)")
            info.update(rub_distance_m=dist, static_sag_m=sag, orbit_1x_m=amp, margin=case["margin"])
        elif case["kind"] == "misalignment":
            fault = MisalignmentFlex(rotor, mis_type=case["mis_type"], **MIS)
            res = fault.run(node, mag, ph, w, t, method="newmark", weight=True)
            info["ross_model"] = (f"ross.faults.MisalignmentFlex(mis_type={case['mis_type']!r}, "
                                  + ", ".join(f"{k}={v:g}" for k, v in MIS.items()) + ").run (Rotor.run_misalignment, "
                                  "coupling='flex'; weight=True)")
        else:
            raise ValueError(case["kind"])
    info["sim_s"] = round(time.time() - t0, 1)
    y = np.asarray(res.yout)
    if not np.all(np.isfinite(y)):
        raise RuntimeError(f"{case['name']}: ROSS response not finite")
    i0 = n_warm * 360 * sub
    idx = i0 + np.arange(KEEP_REV * 360) * sub
    x_r = y[idx, DISC_NODE * 6 + 0]
    y_r = y[idx, DISC_NODE * 6 + 1]
    n = idx.size
    fs = 360.0 * f
    arrays = {"time_s": np.arange(n) / fs, "shaft_angle_deg": np.arange(n, dtype=float),
              "lateral_y_m": y_r.copy(), "lateral_z_m": -x_r,
              "probe_angles_deg": np.array([0.0, 90.0]), "probe_rotation": np.asarray("cw")}
    info["orbit_sense_ross_xy"] = "x->y" if orbit_sense(x_r, y_r) > 0 else "y->x"
    info["orbit_sense_rotor_frame"] = "y->z (forward)" if orbit_sense(arrays["lateral_y_m"],
                                                                     arrays["lateral_z_m"]) > 0 else "z->y (backward)"
    info["mean_y_m"] = float(y_r.mean())
    info["pp_y_m"] = float(np.ptp(y_r))
    info["pp_z_m"] = float(np.ptp(x_r))
    # the transient left: the first kept revolution against the last (periodic motion: ~0)
    r0, r1 = y_r[:360], y_r[-360:]
    info["rev_first_last_diff_rel"] = float(np.max(np.abs(r0 - r1)) / max(np.ptp(y_r), 1e-30))
    if case["kind"] == "rub":
        fr = fault.forces[DISC_NODE * 6: DISC_NODE * 6 + 2][:, i0:]
        contact = np.any(fr != 0, axis=0)
        per_rev = contact[: KEEP_REV * 360 * sub].reshape(KEEP_REV, 360 * sub)
        starts = np.sum(np.diff(per_rev.astype(int), axis=1) == 1, axis=1) + per_rev[:, 0]
        info["contact_share"] = float(contact.mean())
        info["contacts_per_rev"] = [int(s) for s in starts]
        info["contact_revs"] = int(np.sum(per_rev.any(axis=1)))
        fn = np.hypot(fr[0], fr[1])
        info["max_contact_force_n"] = float(fn.max())
    return arrays, info


class _quiet:
    """ROSS prints 'Running direct method' on stdout; keep the log readable."""
    def __enter__(self):
        import contextlib
        import io
        self._c = contextlib.ExitStack()
        self._c.enter_context(contextlib.redirect_stdout(io.StringIO()))
        return self

    def __exit__(self, *a):
        self._c.close()
        return False


def add_noise(arrays: dict, snr_db: float, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    out = dict(arrays)
    for k in ("lateral_y_m", "lateral_z_m"):
        x = arrays[k]
        rms = float(np.std(x))          # dynamic RMS (mean removed)
        out[k] = x + rng.standard_normal(x.size) * rms * 10 ** (-snr_db / 20)
    return out


# --------------------------------------------------------------------------- the project's monitor

HELPER = r"""
import json, sys
from pathlib import Path
import pyarrow.parquet as pq
from hht_monitor_node.pipeline import run_arrays
from hht_monitor_node.recordings import load_recording, resolve_probes
npz_dir, archive = Path(sys.argv[1]), Path(sys.argv[2])
table = pq.read_table(archive / "table.parquet").to_pylist() if (archive / "table.parquet").exists() else []
out = {}
for f in sorted(npz_dir.glob("*.npz")):
    arrays, fs, f_rot = load_recording(f)
    probes, _ = resolve_probes(f, None, None)
    res, pipe = run_arrays(arrays, fs, revolutions=4, torsional_hz=None, detector_config=None, probes=probes)
    ws = []
    for r in res:
        d = r.as_dict()
        ws.append({k: d.get(k) for k in ("index", "first_index", "decision", "window_decision", "level", "mode",
                                         "scores", "fired", "reason", "contact", "novelty", "features")})
    disc = [{"window": e.window, "detail": e.detail} for e in pipe.events if e.kind == "window_discarded"]
    rows = sorted((r for r in table if Path(r["file"]).stem == f.stem), key=lambda r: r["window"])
    out[f.stem] = {"windows": ws, "discarded": disc,
                   "archive": [{"window": r["window"], "decision": r["decision"],
                                "window_decision": r["window_decision"], "error": r["error"]} for r in rows]}
print(json.dumps(out, default=float))
"""


def run_monitor(py: str, npz_dir: Path, out: Path, root: Path = REPO) -> dict:
    """The archive run (rotor-hht analyze DIR: table.parquet, summary.json) and, for the features and
    reasons, the same pipeline (hht_monitor_node.pipeline.run_arrays, as rotor-hht analyze FILE.npz
    runs it) per file; both in the project's venv."""
    env = dict(os.environ, PYTHONPATH=str(root))
    out.mkdir(parents=True, exist_ok=True)
    cmd = [py, "-m", "rotor_hht.cli", "analyze", str(npz_dir), "--out-dir", str(out / "archive"), "--workers", "1"]
    p = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)
    (out / "archive.log").write_text(p.stdout + p.stderr)
    q = subprocess.run([py, "-c", HELPER, str(npz_dir), str(out / "archive")], cwd=root, env=env,
                       capture_output=True, text=True)
    if q.returncode != 0:
        raise RuntimeError(f"monitor helper failed: {q.stderr[-3000:]}")
    files = json.loads(q.stdout)
    (out / "windows.json").write_text(json.dumps(files, indent=1))
    summary = {}
    sj = out / "archive" / "summary.json"
    if sj.exists():
        summary = json.loads(sj.read_text())
    return {"archive_rc": p.returncode, "archive_summary": summary, "files": files}


FEATURES = ("lat_2x_1x", "lat_2x_whirl", "lat_2x_major", "lat_2x_roundness", "lat_comb_snr", "lat_subharmonic_snr",
            "lat_1x_backward", "lat_3x_1x", "lat_high_share")
CLASSES = ("healthy", "crack", "rub", "crack_rub", "unknown")


def _windows(rep: dict) -> list[dict]:
    """Per window: the window's own decision, the held one, reason, scores, features."""
    out = []
    arch = {r["window"]: r for r in rep.get("archive", [])}
    for d in rep.get("windows") or []:
        feats = d.get("features") or {}
        a = arch.get(d["index"], {})
        out.append({"window": d["index"], "decision": d.get("window_decision"), "held": d.get("decision"),
                    "archive_window_decision": a.get("window_decision"), "reason": d.get("reason") or None,
                    "scores": d.get("scores"), "contact": d.get("contact"), "fired": d.get("fired"),
                    "novelty": d.get("novelty"), "features": {k: feats.get(k) for k in FEATURES}})
    for d in rep.get("discarded") or []:
        out.append({"window": d.get("window"), "decision": None, "reason": d.get("detail"), "features": {}})
    return out


def collect(out_dir: Path, infos: dict, runs: dict) -> dict:
    table = []
    for name, info in infos.items():
        row = {"case": name, "truth": info["truth"], "ross_model": info.get("ross_model"), "info": info}
        for level, run in runs.items():
            rep = run["files"].get(name)
            if rep is None or "error" in rep:
                row[level] = {"error": (rep or {}).get("error", "not analysed")}
                continue
            ws = _windows(rep)
            counts = {c: 0 for c in CLASSES}
            counts["none"] = 0
            for w in ws:
                counts[w["decision"] if w["decision"] in counts else "none"] += 1
            same = all(w.get("archive_window_decision") == w["decision"] for w in ws if w["decision"] is not None)
            row[level] = {"counts": counts, "windows": ws, "archive_agrees": same and len(rep.get("archive", [])) == len(ws)}
        table.append(row)
    return {"rows": table}


def _ok(truth: str, dec: str | None) -> bool:
    if truth.startswith("healthy (") :
        return dec in ("healthy", "unknown")
    return dec == truth


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def monitor_version(root: Path) -> dict:
    """The monitor's sources: the commit and whether the work tree had changes to the monitor."""
    def git(*args):
        q = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
        return q.stdout.strip() if q.returncode == 0 else None
    head = git("rev-parse", "HEAD")
    diff = git("diff", "HEAD", "--", "hht_monitor_node", "msgs_util", "rotor_hht")
    import hashlib
    return {"root": str(root), "commit": head, "monitor_changes_uncommitted": bool(diff) if head else None,
            "uncommitted_diff_sha256": hashlib.sha256(diff.encode()).hexdigest()[:16] if diff else None}


def write_markdown(out_dir: Path, res: dict, frame: dict, version: str, tag: str = "worktree") -> None:
    mon = res.get("monitor") or {}
    lines = [f"ROSS {version}; forward whirl in ROSS's (x, y): {frame.get('forward_whirl_in_ross_xy')}; monitor {tag}: "
             f"{json.dumps(mon)}", "",
             "| case | truth | noise-free h/c/r/cr/u | 30 dB h/c/r/cr/u |", "| --- | --- | --- | --- |"]
    for r in res["rows"]:
        cells = []
        for lv in ("clean", "snr30"):
            c = r.get(lv, {}).get("counts")
            cells.append("error" if c is None else "/".join(str(c[k]) for k in CLASSES) + (f" (+{c['none']} none)" if c["none"] else ""))
        lines.append(f"| {r['case']} | {r['truth']} | {cells[0]} | {cells[1]} |")
    lines += ["", "Wrong or unknown windows:", ""]
    lines.append("| case | level | window | decision | reason | " + " | ".join(FEATURES) + " |")
    lines.append("| --- | --- | --- | --- | --- | " + " | ".join("---" for _ in FEATURES) + " |")
    for r in res["rows"]:
        for lv in ("clean", "snr30"):
            for w in r.get(lv, {}).get("windows", []):
                if _ok(r["truth"], w["decision"]) and w["decision"] != "unknown":
                    continue
                lines.append(f"| {r['case']} | {lv} | {w['window']} | {w['decision']} | {w.get('reason') or '-'} | "
                             + " | ".join(_fmt(w['features'].get(k)) for k in FEATURES) + " |")
    lines += ["", "Feature medians per case (noise-free / 30 dB):", "",
              "| case | " + " | ".join(FEATURES) + " |", "| --- | " + " | ".join("---" for _ in FEATURES) + " |"]
    for r in res["rows"]:
        cells = []
        for k in FEATURES:
            vs = []
            for lv in ("clean", "snr30"):
                xs = [w["features"].get(k) for w in r.get(lv, {}).get("windows", []) if w["features"].get(k) is not None]
                vs.append(_fmt(float(np.median(xs))) if xs else "-")
            cells.append(" / ".join(vs))
        lines.append(f"| {r['case']} | " + " | ".join(cells) + " |")
    (out_dir / f"results_{tag}.md").write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", required=True, type=Path)
    ap.add_argument("--cases", default=None, help="comma-separated case names (default all)")
    ap.add_argument("--skip-sim", action="store_true", help="analyse the .npz already in OUT-DIR")
    ap.add_argument("--skip-analysis", action="store_true", help="simulate only")
    ap.add_argument("--project-python", default=str(REPO / ".venv" / "bin" / "python"))
    ap.add_argument("--project-root", type=Path, default=REPO,
                    help="the monitor's sources (PYTHONPATH; default this repository's work tree), e.g. an export of "
                         "a commit: git archive HEAD | tar -x -C /tmp/head")
    ap.add_argument("--tag", default="worktree", help="name of this monitor run (DIR/monitor/TAG, DIR/results_TAG.*)")
    ap.add_argument("--seed", type=int, default=30)
    a = ap.parse_args(argv)
    out = a.out_dir.resolve()
    clean, noisy = out / "npz" / "clean", out / "npz" / "snr30"
    clean.mkdir(parents=True, exist_ok=True)
    noisy.mkdir(parents=True, exist_ok=True)
    rs = _ross()
    import ross
    version = getattr(ross, "__version__", "?")
    cases = CASES if a.cases is None else [c for c in CASES if c["name"] in a.cases.split(",")]
    info_path = out / "cases.json"
    infos = json.loads(info_path.read_text()) if info_path.exists() else {}
    frame_path = out / "frame_check.json"
    if not a.skip_sim:
        frame = frame_check(rs)
        frame_path.write_text(json.dumps(frame, indent=1))
        print(f"ROSS {version}: forward whirl in ROSS's (x, y): {frame['forward_whirl_in_ross_xy']}", flush=True)
        fb = None
        sag_amp = None
        for i, c in enumerate(CASES):
            if c not in cases:
                continue
            c = dict(c)
            if a.cases is None and c["name"] in infos and (clean / f"{c['name']}.npz").exists():
                continue                     # done in an earlier run (give --cases to redo one)
            if c["f"] is None:
                fb = fb or between_speed(rs)
                c["f"] = fb
            if c["kind"] == "rub":
                if sag_amp is None:          # the rub-free orbit at the disc: static sag and 1X radius
                    arr, _ = simulate(rs, dict(name="ref", kind="healthy", f=c["f"], bearings=c["bearings"]))
                    yy, zz = arr["lateral_y_m"], arr["lateral_z_m"]
                    r = np.hypot(yy, zz)
                    sag_amp = (float(abs(yy.mean())), float(r.max() - abs(yy.mean())))
                c["_sag_amp"] = sag_amp
            arr, info = simulate(rs, c)
            info["truth"] = c["truth"]
            np.savez(clean / f"{c['name']}.npz", **arr)
            np.savez(noisy / f"{c['name']}.npz", **add_noise(arr, SNR_DB, a.seed * 1000 + i))
            infos[c["name"]] = info
            info_path.write_text(json.dumps(infos, indent=1))
            extra = ""
            if c["kind"] == "rub":
                extra = (f", contact {100 * info['contact_share']:.1f} %, contacts/rev {info['contacts_per_rev'][:4]}, "
                         f"Fmax {info['max_contact_force_n']:.1f} N")
            print(f"{c['name']}: f {c['f']} Hz, {info['sim_s']} s, pp y {info['pp_y_m'] * 1e6:.3f} um, "
                  f"pp z {info['pp_z_m'] * 1e6:.3f} um, sense {info['orbit_sense_rotor_frame']}, "
                  f"rev drift {info['rev_first_last_diff_rel']:.1e}{extra}", flush=True)
    frame = json.loads(frame_path.read_text()) if frame_path.exists() else {}
    if a.skip_analysis:
        return 0
    runs = {}
    for lv, d in (("clean", clean), ("snr30", noisy)):
        runs[lv] = run_monitor(a.project_python, d, out / "monitor" / a.tag / lv, a.project_root.resolve())
        print(f"monitor {lv}: archive rc {runs[lv]['archive_rc']}", flush=True)
    res = collect(out, {k: v for k, v in infos.items()}, runs)
    res["ross_version"] = version
    res["frame_check"] = frame
    res["monitor"] = monitor_version(a.project_root.resolve())
    (out / f"results_{a.tag}.json").write_text(json.dumps(res, indent=1, default=str))
    write_markdown(out, res, frame, version, a.tag)
    print((out / f"results_{a.tag}.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
