"""hht_monitor_node.messages: WindowResult -> DiagnosticArray / String JSON / Image fields (no ROS needed)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from _orbit_window import orbit_window  # tests/ is on sys.path (conftest.py)

from hht_monitor_node import hhs_image as H
from hht_monitor_node import messages as M
from hht_monitor_node.event_hold import is_quiet_event
from hht_monitor_node.pipeline import MonitorPipeline, PipelineEvent, WindowResult
from msgs_util.chunk import vibration_chunk

FS = 5270.4


def _evidence(crack: float, rub: float) -> dict:
    return {"crack": [{"feature": "lat_2x_whirl", "value": crack, "threshold": 0.07, "ratio": crack / 0.07,
                       "evidence": 0.9, "fired": crack >= 0.07}],
            "rub": [{"feature": "tors_tn_share", "value": rub, "threshold": 0.08, "ratio": rub / 0.08,
                     "evidence": 0.1, "fired": rub >= 0.08}]}


def _result(decision="crack", scores=None, events=(), hhs=None) -> WindowResult:
    from hht_monitor_node.detector import LEVELS
    hhs = np.zeros((180, 100)) if hhs is None else hhs
    return WindowResult(index=7, first_index=7 * 1440, last_index=8 * 1440 - 1, t0=7 * 1440 / FS, fs=FS, f_rot=14.64,
                        decision=decision, level=LEVELS[decision], window_decision=decision,
                        scores=scores or {"crack": 0.9, "rub": 0.2}, evidence=_evidence(0.2, 0.01),
                        features={"torsional_hz": 95.35, "lat_2x_whirl": 0.2, "odd": float("nan"),
                                  "burst_angles_deg": [10.0, 200.0], "tors_tn_source": "config"},
                        hhs=hhs, hhs_freq_edges_hz=np.linspace(0, 20 * 14.64, 101),
                        hhs_time_s=(np.arange(180) + 0.5) * 8 / FS, processing_s=0.0123, events=list(events))


@pytest.fixture(scope="module")
def piped():
    """A real WindowResult and its pipeline: 8 revolutions of a 1X + 2X orbit."""
    return orbit_window()


def _values(status: dict) -> dict:
    return {kv["key"]: kv["value"] for kv in status["values"]}


# --------------------------------------------------------------------------- diagnostics

@pytest.mark.parametrize("decision, level", [("healthy", 0), ("crack", 1), ("rub", 1), ("crack_rub", 2)])
def test_level_follows_the_decision(decision, level):
    d = M.diagnostics_fields(_result(decision), 1_500_000_000_123, hardware_id="rig")
    fault, stream = d["status"]
    # <node name>: <rotor> <task> (diagnostic_updater's naming, the rotor keeping two rotors apart)
    assert fault["name"] == "hht_monitor_node: rig fault" and stream["name"] == "hht_monitor_node: rig input stream"
    assert M.STATUS_NAME == "hht_monitor_node: rotor fault" and M.STREAM_STATUS_NAME == "hht_monitor_node: rotor input stream"
    renamed = M.diagnostics_fields(_result(decision), 0, hardware_id="r2", node_name="monitor_b")["status"]
    assert [s["name"] for s in renamed] == ["monitor_b: r2 fault", "monitor_b: r2 input stream"]
    assert fault["level"] == level and fault["hardware_id"] == "rig" and stream["level"] == M.OK
    assert d["header"]["stamp"] == {"sec": 1500, "nanosec": 123}
    assert fault["message"].startswith(decision)


def test_window_status_key_values(piped):
    r, pipe = piped
    counts = M.pipeline_counts(pipe, malformed_messages=0)
    st = M.window_status(r, hardware_id="rig", counts=counts, latency_s=0.0125)
    keys = [kv["key"] for kv in st["values"]]
    assert keys[:len(M.WINDOW_KEYS)] == list(M.WINDOW_KEYS)
    v = _values(st)
    assert v["decision"] == r.decision and v["window"] == str(r.index)
    assert v["first_sample"] == "1440" and v["last_sample"] == "2879" and v["latency_ms"] == "12.5"
    assert float(v["score.crack"]) == pytest.approx(r.scores["crack"], abs=1e-4)
    assert any(k.startswith("evidence.crack.") for k in keys) and any(k.startswith("evidence.rub.") for k in keys)
    assert v["samples_received"] == "2880" and v["windows_analysed"] == "2" and v["gaps"] == "0"
    assert v["malformed_messages"] == "0" and v["events_total"] == "0"
    assert all(isinstance(kv["value"], str) for kv in st["values"])


def test_stream_status_names_the_events():
    evs = [PipelineEvent("gap", 100, 90, "samples 100..189 missing"),
           PipelineEvent("window_discarded", 0, 1350, "window 0 discarded: gap", window=0),
           {"kind": "malformed", "first_index": None, "count": 0, "detail": "not a valid chunk", "window": None}]
    st = M.stream_status(evs, hardware_id="rig", counts={"gaps": 1})
    assert st["level"] == M.WARN
    assert "gap" in st["message"] and "malformed" in st["message"] and "window_discarded" in st["message"]
    v = _values(st)
    assert v["recent_kinds"] == "gap, window_discarded, malformed" and v["gaps"] == "1"
    assert v["event.0"] == "gap at sample 100 (90 samples): samples 100..189 missing"
    assert v["event.2"] == "malformed: not a valid chunk"


def test_an_incomplete_first_window_is_not_a_warning():
    e = PipelineEvent("window_discarded", 500, 940, "window 0 discarded: incomplete", window=0)
    assert is_quiet_event(e)
    st = M.stream_status([e])
    assert st["level"] == M.OK and "incomplete" in st["message"]
    assert M.stream_status([])["message"] == "contiguous"


def test_stale_and_waiting():
    last = M.window_status(_result("rub"), hardware_id="rig")
    d = M.stale_diagnostics_fields(10**9, 3.25, hardware_id="rig", counts={"samples_received": 5}, last=last)
    fault, stream = d["status"]
    assert fault["level"] == M.STALE == 3 and stream["level"] == M.STALE
    assert fault["message"] == "no data on rotor/vibration for 3.2 s"
    v = _values(fault)
    assert v["decision"] == "stale" and v["last_decision"] == "rub" and v["last_window"] == "7"
    assert v["samples_received"] == "5"
    assert M.stale_status(None, topic="/r1/rotor/vibration")["message"] == "no data received on /r1/rotor/vibration"
    w = M.waiting_diagnostics_fields(0, hardware_id="rig", message="filling")
    assert [s["level"] for s in w["status"]] == [M.OK, M.OK] and w["status"][0]["message"] == "filling"
    w = M.waiting_diagnostics_fields(0, hardware_id="rig", message="no data yet", level=M.STALE)
    assert [s["level"] for s in w["status"]] == [M.STALE, M.STALE]       # REP-107: STALE before any data


# --------------------------------------------------------------------------- fault JSON

def test_fault_json(piped):
    r, pipe = piped
    f = M.fault_fields(r, counts=M.pipeline_counts(pipe), hardware_id="rig", latency_s=0.02)
    obj = json.loads(f["data"])
    for key in ("time_s", "fault", "confidence", "level", "window_decision", "scores", "fired", "evidence",
                "window", "first_index", "last_index", "t0", "fs", "f_rot", "processing_ms", "features",
                "events", "hhs", "counts", "hardware_id", "latency_ms"):
        assert key in obj, key
    assert obj["fault"] == r.decision and obj["window"] == 1
    assert obj["time_s"] == pytest.approx(2880 / FS, abs=1e-6)
    assert obj["hhs"]["shape"] == [180, 100] and obj["hhs"]["f_max_hz"] == pytest.approx(20 * 14.64)
    assert obj["latency_ms"] == 20.0 and obj["counts"]["samples_received"] == 2880


def test_fault_json_is_strict():
    r = _result(events=[PipelineEvent("nan", 3, 1, "signal not finite")])
    text = M.fault_fields(r)["data"]
    obj = json.loads(text)                                 # NaN would not be valid JSON
    assert "NaN" not in text and obj["features"]["odd"] is None
    assert obj["features"]["burst_angles_deg"] == [10.0, 200.0]
    assert obj["events"] == [{"kind": "nan", "first_index": 3, "count": 1, "detail": "signal not finite",
                              "window": None}]
    assert M.json_safe({"a": np.float32(1.5), "b": np.arange(2), "c": np.inf, "d": (np.bool_(True),)}) == \
        {"a": 1.5, "b": [0, 1], "c": None, "d": [True]}


@pytest.mark.parametrize("decision, scores, expected", [
    ("healthy", {"crack": 0.0, "rub": 0.0}, 1.0),
    ("healthy", {"crack": 0.3, "rub": 0.1}, 0.7),
    ("crack", {"crack": 0.9, "rub": 0.2}, 0.8),
    ("crack_rub", {"crack": 0.88, "rub": 0.99}, 0.88),
    ("rub", {"crack": 0.0, "rub": 0.45}, 0.45),           # held by the hysteresis below 0.5
])
def test_confidence(decision, scores, expected):
    assert M.confidence(_result(decision, scores)) == pytest.approx(expected)


# --------------------------------------------------------------------------- HHS image

def test_hhs_rgb_orientation_and_scale():
    e = np.zeros((180, 100))
    e[5, 0] = 1.0            # lowest frequency bin, early: bottom-left
    e[170, 99] = 1e-3        # highest bin, late, 30 dB down: top-right
    e[90, 50] = 1e-9         # 90 dB down: below the range, the colormap's bottom colour
    rgb = H.hhs_rgb(e, colormap="viridis", dynamic_range_db=60.0)
    assert rgb.shape == (100, 180, 3) and rgb.dtype == np.uint8
    lut = H._lut("viridis")
    assert (rgb[99, 5] == lut[255]).all()
    assert (rgb[0, 170] == lut[128]).all()
    assert (rgb[49, 90] == lut[0]).all()
    mask = np.ones((100, 180), bool)
    mask[99, 5] = mask[0, 170] = mask[49, 90] = False
    assert not rgb[mask].any(), "zero energy is black"
    assert not H.hhs_rgb(np.zeros((4, 3))).any()
    with pytest.raises(ValueError, match="colormap"):
        H.hhs_rgb(e, colormap="no_such_map")
    with pytest.raises(ValueError, match="dynamic_range_db"):
        H.hhs_rgb(e, dynamic_range_db=0)
    with pytest.raises(ValueError, match="2-D"):
        H.hhs_rgb(np.zeros(5))


def test_hhs_image_fields(piped):
    r, _ = piped
    im = H.hhs_image_fields(r, 42, colormap="inferno")
    assert im["encoding"] == "rgb8" and (im["height"], im["width"]) == (100, 180)
    assert im["step"] == 540 and len(im["data"]) == 540 * 100 and isinstance(im["data"], bytes)
    assert im["header"]["stamp"] == {"sec": 0, "nanosec": 42} and im["is_bigendian"] == 0
    assert any(im["data"]), "a real window's HHS is not all black"


# --------------------------------------------------------------------------- MCAP and message classes

def test_fields_write_to_mcap_and_read_back_with_rosbags(piped, tmp_path):
    from msgs_util.mcap_read import read_messages
    from msgs_util.mcap_write import McapRecorder
    rosbags = pytest.importorskip("rosbags.highlevel")
    from rosbags.typesys import Stores, get_typestore

    r, pipe = piped
    path = tmp_path / "results.mcap"
    diag = M.diagnostics_fields(r, 10**18, hardware_id="rig", counts=M.pipeline_counts(pipe))
    fault = M.fault_fields(r)
    image = H.hhs_image_fields(r, 10**18)
    with McapRecorder(path) as rec:
        rec.add(M.DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, diag, 10**18)
        rec.add(M.FAULT_TOPIC, M.STRING_TYPE, fault, 10**18 + 1)
        rec.add(M.HHS_TOPIC, M.IMAGE_TYPE, image, 10**18 + 2)
    # relative names are recorded resolved in the root namespace
    assert [t for t, *_ in read_messages(path)] == ["/diagnostics", "/hht_monitor/fault", "/hht_monitor/hhs"]
    with rosbags.AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        got = {c.topic.lstrip("/"): reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    got[M.DIAGNOSTICS_TOPIC] = got["diagnostics"]
    st = got[M.DIAGNOSTICS_TOPIC].status
    assert [s.name for s in st] == ["hht_monitor_node: rig fault", "hht_monitor_node: rig input stream"]
    assert st[0].level == M.LEVEL_BYTES[r.level] and st[0].hardware_id == "rig"
    assert [(kv.key, kv.value) for kv in st[0].values] == [(kv["key"], kv["value"]) for kv in diag["status"][0]["values"]]
    assert json.loads(got[M.FAULT_TOPIC].data) == json.loads(fault["data"])
    img = got[M.HHS_TOPIC]
    assert (img.height, img.width, img.encoding, img.step) == (100, 180, "rgb8", 540)
    assert bytes(img.data) == image["data"]


def test_to_ros_fills_generated_classes(piped):
    msg_pkg = pytest.importorskip("diagnostic_msgs.msg")
    sensor = pytest.importorskip("sensor_msgs.msg")
    std = pytest.importorskip("std_msgs.msg")
    r, _ = piped
    d = M.to_ros(M.diagnostics_fields(r, 3 * 10**9 + 5, hardware_id="rig"), msg_pkg.DiagnosticArray)
    assert d.header.stamp.sec == 3 and d.header.stamp.nanosec == 5
    assert d.status[0].level == bytes([M.LEVEL_BYTES[r.level]]) and d.status[0].name == "hht_monitor_node: rig fault"
    assert isinstance(d.status[0].values[0], msg_pkg.KeyValue) and d.status[0].values[0].key == "decision"
    im = M.to_ros(H.hhs_image_fields(r, 0), sensor.Image)
    assert im.width == 180 and len(im.data) == 54000 and im.encoding == "rgb8"
    s = M.to_ros(M.fault_fields(r), std.String)
    assert json.loads(s.data)["fault"] == r.decision
    with pytest.raises(ValueError, match="no field"):
        M.to_ros({"bogus": 1}, std.String)


def test_pipeline_counts_after_bad_data():
    pipe = MonitorPipeline()
    k = np.arange(0, 90, dtype=float)
    c = vibration_chunk(FS, 0, 0.0, shaft_angle=k, lateral_y=k * 0, lateral_z=k * 0, torsional=k * 0)
    c2 = vibration_chunk(FS, 180, 180 / FS, shaft_angle=k + 180, lateral_y=k * 0, lateral_z=k * 0, torsional=k * 0)
    pipe.feed(c)
    pipe.feed(c2)
    counts = M.pipeline_counts(pipe, malformed_messages=2)
    assert counts["gaps"] == 1 and counts["missing_samples"] == 90 and counts["events.gap"] == 1
    assert counts["samples_received"] == 180 and counts["next_sample_index"] == 270
    assert counts["malformed_messages"] == 2 and counts["events_total"] >= 1
    assert not math.isnan(counts["pending_samples"])


def test_lateral_only_status_carries_the_note():
    """A stream without a torsional channel: the rotor-fault status (message and key-values) and the
    fault JSON say "torsional channel absent: lateral rules only"."""
    from msgs_util.chunk import Chunk
    pipe = MonitorPipeline()
    out = []
    for i in range(32):
        k = np.arange(i * 90, (i + 1) * 90, dtype=float)
        th = np.deg2rad(k)
        rng = np.random.default_rng(i)
        data = np.column_stack([k, 1e-5 * np.cos(th) + 2e-6 * np.cos(2 * th) + 1e-8 * rng.standard_normal(90),
                                1e-5 * np.sin(th) + 1e-8 * rng.standard_normal(90)])
        out.extend(pipe.feed(Chunk(("shaft_angle", "lateral_y", "lateral_z"), ("deg", "m", "m"), FS, i * 90,
                                   i * 90 / FS, data, {"stream": "vibration"})))
    assert len(out) == 2
    r = out[-1]
    note = "torsional channel absent: lateral rules only"
    assert r.mode == "lateral" and r.note == note
    st = M.window_status(r, hardware_id="r1")
    assert st["name"] == "hht_monitor_node: r1 fault"
    assert note in st["message"]
    v = _values(st)
    assert v["mode"] == "lateral" and v["note"] == note
    assert v["torsional_hz"].startswith("n/a")
    f = M.fault_summary(r, hardware_id="r1")
    assert f["mode"] == "lateral" and f["note"] == note
