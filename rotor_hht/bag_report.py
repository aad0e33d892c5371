"""``rotor-hht bag report FILE.mcap --out DIR``: what a recording holds and what the monitor decided.

    rep = bag_report("run.mcap", "out/report")     # dict (JSON-ready); files in out/report

Writes into ``DIR``:

* ``<name>.info.txt`` / ``<name>.info.json``: the ``bag info`` of the file (topics, counts,
  duration, sample rate, gaps; complete or truncated);
* ``<name>_decisions.png``: the decisions over time (class, and the crack / rub scores when
  known), taken from the recording's own ``/hht_monitor/fault`` JSON messages if it has any,
  else from its ``/diagnostics`` status ``hht_monitor: rotor fault``, else by running the
  monitor pipeline offline on its ``/rotor/vibration`` chunks
  (:func:`hht_monitor_node.offline.analyze_mcap`);
* ``<name>_w<k>_<channel>.png``: the four-panel figures (waveform, FFT, IF, HHS) of the first
  analysed window(s), and the orbit (needs ``/rotor/vibration``);
* ``<name>.report.json`` / ``<name>.report.txt``: all of it.

Top layer: it reads with msgs_util and runs the offline pipeline and figures of hht_monitor_node.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from hht_monitor_node.detector import DECISIONS
from msgs_util.bag_info import bag_info, format_info
from msgs_util.mcap_read import ScanInfo, read_messages
from msgs_util.mcap_write import McapError
from msgs_util.topics import (
    DIAGNOSTICS_TOPIC,
    FAULT_STATUS,
    FAULT_TASK,
    FAULT_TOPIC,
    VIBRATION_TOPIC,
    is_status,
    topic_matches,
)

__all__ = ["bag_report", "format_info", "recorded_decisions", "decisions_figure", "format_report",
           "FAULT_TOPIC", "DIAGNOSTICS_TOPIC", "STATUS_NAME", "CLASSES"]

STATUS_NAME = FAULT_STATUS
#: every decision a window can get (the four classes and unknown)
CLASSES = DECISIONS
_LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _int(v):
    f = _num(v)
    return int(f) if f is not None and f.is_integer() else None


def _from_fault_json(text: str) -> dict | None:
    try:
        obj = json.loads(text)
    except (TypeError, ValueError):
        return None
    if not isinstance(obj, dict):
        return None
    dec = obj.get("decision", obj.get("fault"))
    if dec not in CLASSES:
        return None
    scores = obj.get("scores") if isinstance(obj.get("scores"), dict) else {}
    return {"window": _int(obj.get("index", obj.get("window"))), "t0": _num(obj.get("t0", obj.get("time_s"))),
            "decision": dec, "level": obj.get("level"), "window_decision": obj.get("window_decision"),
            "scores": {k: _num(v) for k, v in scores.items()},
            "first_index": _int(obj.get("first_index")), "last_index": _int(obj.get("last_index"))}


def _from_status(st) -> dict | None:
    name = getattr(st, "name", "")
    if name != STATUS_NAME and not is_status(name, FAULT_TASK):      # not the input-stream status
        return None
    values = {getattr(kv, "key", ""): getattr(kv, "value", "") for kv in getattr(st, "values", [])}
    level = getattr(st, "level", None)
    if isinstance(level, (bytes, bytearray)):
        level = level[0] if level else None
    dec = values.get("decision")
    if dec not in CLASSES:
        dec = {0: "healthy", 2: "crack_rub"}.get(level)      # WARN alone does not say which fault
    if dec is None:
        return None
    scores = {k.split(".", 1)[1] if "." in k else k[len("score_"):]: _num(v) for k, v in values.items()
              if k.startswith(("score.", "score_"))}
    return {"window": _int(values.get("window", values.get("index"))),
            "t0": _num(values.get("window_start_s", values.get("t0_s", values.get("t0")))), "decision": dec,
            "level": _LEVEL_NAMES.get(level, str(level)), "window_decision": values.get("window_decision"),
            "scores": scores, "first_index": _int(values.get("first_sample", values.get("first_index"))),
            "last_index": _int(values.get("last_sample", values.get("last_index")))}


def recorded_decisions(path, info: ScanInfo | None = None) -> tuple[str | None, list[dict]]:
    """The monitor's decisions recorded in the file: ``(source topic, [decision dicts])``.

    ``/hht_monitor/fault`` (JSON) if it has any, else ``/diagnostics`` (the ``hht_monitor``
    status); ``(None, [])`` when neither holds a decision. Each dict: ``log_time_ns``,
    ``window``, ``t0``, ``decision``, ``level``, ``window_decision``, ``scores``,
    ``first_index``, ``last_index`` (None when the message does not say). A window's status
    repeated by the node between windows is taken once.
    """
    found: dict[str, list] = {FAULT_TOPIC: [], DIAGNOSTICS_TOPIC: []}
    seen: dict[str, set] = {FAULT_TOPIC: set(), DIAGNOSTICS_TOPIC: set()}

    def add(topic, d, t):
        # the node repeats the last window's status between windows (periodic / state diagnostics)
        if d is None or (d["window"] is not None and d["window"] in seen[topic]):
            return
        if d["window"] is not None:
            seen[topic].add(d["window"])
        found[topic].append({"log_time_ns": t, **d})

    names: set = set()                           # the recorded (resolved) fault topics
    for m in read_messages(path, [FAULT_TOPIC, DIAGNOSTICS_TOPIC], info):
        if topic_matches(FAULT_TOPIC, m.topic):
            names.add(m.topic)
            add(FAULT_TOPIC, _from_fault_json(getattr(m.msg, "data", "")), m.log_time_ns)
        else:
            for st in getattr(m.msg, "status", []):
                add(DIAGNOSTICS_TOPIC, _from_status(st), m.log_time_ns)
    for topic in (FAULT_TOPIC, DIAGNOSTICS_TOPIC):
        if found[topic]:
            if topic == FAULT_TOPIC and len(names) == 1:
                topic = names.pop()
            return topic, found[topic if topic == DIAGNOSTICS_TOPIC else FAULT_TOPIC]
    return None, []


# --------------------------------------------------------------------------- the plot

def decisions_figure(decisions: list[dict], out, *, title: str = "", source: str = "") -> Path:
    """Decision class (and crack / rub scores when known) against time; PNG to ``out``.

    The time axis is the window's sample time ``t0`` when every decision has it,
    else the log time from the first decision.
    """
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    use_t0 = bool(decisions) and all(d.get("t0") is not None for d in decisions)
    if use_t0:
        t = [d["t0"] for d in decisions]
        xlabel = "time of the window's first sample (s, stream time)"
    else:
        base = decisions[0]["log_time_ns"] if decisions else 0
        t = [(d["log_time_ns"] - base) * 1e-9 for d in decisions]
        xlabel = "log time from the first decision (s)"
    y = [CLASSES.index(d["decision"]) for d in decisions]
    has_scores = any(d.get("scores") for d in decisions)
    fig = Figure(figsize=(10, 6.4 if has_scores else 3.6), layout="constrained")
    axs = fig.subplots(2 if has_scores else 1, 1, sharex=True, squeeze=False)[:, 0]
    ax = axs[0]
    colours = {"healthy": "tab:green", "crack": "tab:orange", "rub": "tab:blue", "crack_rub": "tab:red",
               "unknown": "tab:purple"}
    if decisions:
        ax.step(t, y, where="post", color="0.6", lw=0.8)
        for cls in CLASSES:
            sel = [(ti, yi) for ti, yi, d in zip(t, y, decisions) if d["decision"] == cls]
            if sel:
                ax.scatter([s[0] for s in sel], [s[1] for s in sel], color=colours[cls], s=28, zorder=3,
                           label=f"{cls} ({len(sel)})")
        ax.legend(fontsize=8, loc="upper left", ncol=5)
    else:
        ax.text(0.5, 0.5, "no decisions", ha="center", va="center", transform=ax.transAxes)
    ax.set_yticks(range(len(CLASSES)), CLASSES)
    ax.set_ylim(-0.5, len(CLASSES) - 0.5)
    ax.set_ylabel("decision")
    ax.set_title(f"decisions ({source})" if source else "decisions", fontsize=10)
    ax.grid(alpha=0.3)
    if has_scores:
        ax2 = axs[1]
        for fault, c in (("crack", "tab:orange"), ("rub", "tab:blue")):
            pts = [(ti, d["scores"].get(fault)) for ti, d in zip(t, decisions) if d.get("scores")]
            pts = [p for p in pts if p[1] is not None]
            if pts:
                ax2.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=c, ms=3.5, lw=1, label=f"{fault} score")
        ax2.axhline(0.5, color="k", lw=0.8, ls="--", label="decide 0.5")
        ax2.set_ylim(-0.02, 1.02)
        ax2.set_ylabel("score")
        ax2.legend(fontsize=8, loc="lower left", ncol=3)
        ax2.grid(alpha=0.3)
    axs[-1].set_xlabel(xlabel)
    if title:
        fig.suptitle(title, fontsize=12)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    return out


# --------------------------------------------------------------------------- the report

def _offline_decisions(windows: list[dict]) -> list[dict]:
    return [{"log_time_ns": w["log_time_ns"], "window": w["index"], "t0": w["t0"], "decision": w["decision"],
             "level": w["level"], "window_decision": w["window_decision"], "scores": w["scores"],
             "first_index": w["first_index"], "last_index": w["last_index"]} for w in windows]


def bag_report(path, out_dir, *, decisions: str = "auto", figures: bool = True, figure_windows: int = 1) -> dict:
    """Write the report files of ``path`` into ``out_dir``; return the report dict.

    ``decisions``: "auto" (recorded if present, else offline), "recorded" or "offline".
    ``figure_windows``: four-panel figures of the first N analysed windows.
    """
    if decisions not in ("auto", "recorded", "offline"):
        raise ValueError(f"decisions = {decisions!r} is invalid: allowed auto, recorded, offline")
    out = Path(out_dir)
    info = bag_info(path)
    src = Path(info["path"])
    stem = src.stem
    out.mkdir(parents=True, exist_ok=True)
    rep = {"source": src.name, "path": str(src), "info": info, "decisions_source": None, "decisions": [],
           "counts": {}, "majority": None, "offline": None, "figures": [], "files": {}, "notes": []}
    if not info["complete"]:
        rep["notes"].append(f"recording incomplete ({info['stop_reason']}): reported up to its last complete "
                            "MCAP chunk (rotor-hht bag recover makes a closed copy)")
    topic, recorded = (None, []) if decisions == "offline" else recorded_decisions(path)
    has_vib = any(topic_matches(VIBRATION_TOPIC, t) for t in info["topics"])
    if decisions == "recorded" and not recorded:
        raise McapError(f"{src}: no monitor decisions recorded (no {FAULT_TOPIC} JSON, no {STATUS_NAME!r} "
                        f"status on {DIAGNOSTICS_TOPIC})")
    offline = None
    if has_vib and (not recorded or figures):
        from hht_monitor_node.analyze_mcap import analyze_mcap
        n_fig = max(0, int(figure_windows))
        offline = analyze_mcap(path, out, figures=figures and n_fig > 0, figure_windows=n_fig,
                               summary=False, results=False, write_json=False,
                               max_windows=None if not recorded else max(1, n_fig))
        rep["figures"] = list(offline["figures"])
        rep["offline"] = {k: offline[k] for k in ("n_windows", "n_discarded", "decisions", "majority", "discarded",
                                                  "events", "pending_samples", "stopped_after")}
    if recorded:
        rep["decisions_source"] = f"recorded {topic}"
        rep["decisions"] = recorded
    elif offline is not None:
        rep["decisions_source"] = "offline pipeline (hht_monitor_node.offline)"
        rep["decisions"] = _offline_decisions(offline["windows"])
    else:
        rep["notes"].append(f"no decisions: no monitor messages and no {VIBRATION_TOPIC} to analyse")
    for d in rep["decisions"]:
        rep["counts"][d["decision"]] = rep["counts"].get(d["decision"], 0) + 1
    if rep["counts"]:
        rep["majority"] = max(rep["counts"], key=lambda k: rep["counts"][k])
    fig = decisions_figure(rep["decisions"], out / f"{stem}_decisions.png", title=src.name,
                           source=rep["decisions_source"] or "none")
    rep["figures"].insert(0, str(fig))
    info_txt = out / f"{stem}.info.txt"
    info_txt.write_text(format_info(info) + "\n", encoding="utf-8")
    info_json = out / f"{stem}.info.json"
    info_json.write_text(json.dumps(info, indent=2, default=str) + "\n", encoding="utf-8")
    rep["files"] = {"info_txt": str(info_txt), "info_json": str(info_json),
                    "report_json": str(out / f"{stem}.report.json"), "report_txt": str(out / f"{stem}.report.txt")}
    (out / f"{stem}.report.txt").write_text(format_report(rep) + "\n", encoding="utf-8")
    (out / f"{stem}.report.json").write_text(json.dumps(rep, indent=1, default=str) + "\n", encoding="utf-8")
    return rep


def format_report(rep: dict) -> str:
    """Text of :func:`bag_report`: the bag info, then the decisions."""
    lines = [format_info(rep["info"]), "", f"Decisions ({rep['decisions_source'] or 'none'}):"]
    for d in rep["decisions"]:
        when = f"t0 {d['t0']:.3f} s" if d.get("t0") is not None else f"log {d['log_time_ns']}"
        sc = d.get("scores") or {}
        scores = ", ".join(f"{k} {v:.2f}" for k, v in sc.items() if v is not None)
        win = "" if d.get("window") is None else f"window {d['window']:>3} "
        lines.append(f"  {win}{when}: {d['decision']:<9} {d.get('level') or '':<5} {scores}")
    counts = ", ".join(f"{k} {v}" for k, v in sorted(rep["counts"].items())) or "none"
    lines.append(f"  {len(rep['decisions'])} decision(s): {counts}; majority {rep['majority']}")
    off = rep.get("offline")
    if off and off.get("discarded"):
        for x in off["discarded"]:
            lines.append(f"  window {x['window']} discarded by the pipeline: {x['reason']}")
    for n in rep["notes"]:
        lines.append("note: " + n)
    lines.append("Figures:")
    lines.extend(f"  {f}" for f in rep["figures"])
    return "\n".join(lines)
