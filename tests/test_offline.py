"""Offline analysis of MCAP recordings: the same results as the pipeline fed directly, whatever the
chunking; gaps, duplicates, bad messages and truncated files handled as the pipeline handles them."""
from __future__ import annotations

import json

import numpy as np
import pytest
from _sim import recorded_arrays

from hht_monitor_node.analyze_mcap import analyze_mcap
from hht_monitor_node.messages import STREAM_STATUS_NAME
from hht_monitor_node.offline import results_path, run_mcap
from hht_monitor_node.pipeline import MonitorPipeline, arrays_to_chunks, run_arrays
from hht_monitor_node.recordings import load_mcap
from msgs_util.cdr import chunk_to_cdr
from msgs_util.mcap_read import read_messages
from msgs_util.mcap_write import McapRecorder
from msgs_util.topics import (
    DIAGNOSTICS_TOPIC,
    FAULT_TOPIC,
    HHS_TOPIC,
    MSG_TYPE,
    VIBRATION_TOPIC,
    resolve,  # noqa: E402
)
from msgs_util.topics import FAULT_STATUS as STATUS_NAME
from msgs_util.topics import RESULT_TOPICS as RESULT_TYPES

# as recorded in the root namespace
FAULT_TOPIC, HHS_TOPIC, VIBRATION_TOPIC = resolve(FAULT_TOPIC), resolve(HHS_TOPIC), resolve(VIBRATION_TOPIC)
RESULT_TYPES = {resolve(t): v for t, v in RESULT_TYPES.items()}
from rotor_hht.benchmarks.offline_bench import bench_offline

REVS = 16          # four windows
PAPER_TORSIONAL_HZ = 95.35      # a torsional natural frequency a user gives (the modal value of this rotor)
T0_NS = 1_767_225_600 * 10**9


@pytest.fixture(scope="module")
def crack_rub():
    """The recorded crack_rub (the same bits on any machine)."""
    return recorded_arrays("crack_rub", REVS)


@pytest.fixture(scope="module")
def reference(crack_rub):
    arrays, fs = crack_rub
    return run_arrays(arrays, fs, chunk_size=90)          # the node's default: torsional_hz estimated


def _write(path, chunks, *, extra=None):
    """Record chunks (file order = list order) as the live recorder would, log time = chunk end."""
    with McapRecorder(path) as rec:
        for k, c in enumerate(chunks):
            if isinstance(c, bytes):
                rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, c, T0_NS + k)
                continue
            rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, chunk_to_cdr(c), T0_NS + int(round((c.t0 + c.n / c.fs) * 1e9)))
            if extra:
                extra(rec, c)
    return path


def _key(results):
    return [(r.index, r.first_index, r.last_index, r.decision, r.window_decision, r.level, r.scores, r.features,
             r.hhs.tobytes()) for r in results]


def _discarded(pipe):
    return [(e.window, e.detail.rsplit(": ", 1)[-1]) for e in pipe.events if e.kind == "window_discarded"]


@pytest.fixture(scope="module")
def recording(tmp_path_factory, crack_rub):
    arrays, fs = crack_rub
    return _write(tmp_path_factory.mktemp("rec") / "crack_rub.mcap", arrays_to_chunks(arrays, fs, chunk_size=90))


def test_offline_equals_run_arrays_on_the_same_samples(recording, reference, crack_rub):
    run = run_mcap(recording)
    assert [r.index for r in run.results] == [0, 1, 2, 3]
    assert _key(run.results) == _key(reference[0])
    assert all(r.decision == "crack_rub" for r in run.results)
    assert run.pipeline.event_counts == {} and not run.truncated and run.messages == 64
    # each result is logged at the time of the message that completed its window (chunk 16 k + 15)
    chunks = arrays_to_chunks(*crack_rub, chunk_size=90)
    assert run.log_times == [T0_NS + int(round((c.t0 + c.n / c.fs) * 1e9)) for c in chunks[15::16]]


@pytest.mark.parametrize("size", [1, 37, 1440, 1441])
def test_chunk_size_does_not_matter(tmp_path, crack_rub, reference, size):
    arrays, fs = crack_rub
    path = _write(tmp_path / f"c{size}.mcap", arrays_to_chunks(arrays, fs, chunk_size=size))
    assert _key(run_mcap(path).results) == _key(reference[0])


def _feed(chunks, **kw):
    pipe = MonitorPipeline(**kw)
    out = []
    for c in chunks:
        out.extend(pipe.feed(c))
    return out, pipe


def test_a_gap_in_the_recording_discards_the_same_window_as_the_pipeline(tmp_path, crack_rub, reference):
    arrays, fs = crack_rub
    chunks = [c for i, c in enumerate(arrays_to_chunks(arrays, fs, chunk_size=90)) if i != 20]   # window 1
    direct, pipe = _feed(chunks)
    path = _write(tmp_path / "gap.mcap", chunks)
    run = run_mcap(path)
    assert _key(run.results) == _key(direct) == _key([reference[0][i] for i in (0, 2, 3)])
    assert _discarded(run.pipeline) == _discarded(pipe) == [(1, "gap")]
    rep = analyze_mcap(path, None, figures=False, summary=False)
    assert [w["index"] for w in rep["windows"]] == [0, 2, 3]
    assert [(d["window"], d["reason"]) for d in rep["discarded"]] == [(1, "gap")]
    assert rep["stream"]["gaps"] == 1 and rep["stream"]["missing"] == [[1800, 90]]
    assert [e["kind"] for e in rep["windows"][1]["events"]] == ["gap", "window_discarded"]


def test_duplicates_and_reordering_in_file_order(tmp_path, crack_rub):
    arrays, fs = crack_rub
    chunks = arrays_to_chunks(arrays, fs, chunk_size=90)
    seq = chunks[:21] + [chunks[20]] + chunks[21:40] + [chunks[41], chunks[40]] + chunks[42:]
    direct, pipe = _feed(seq)
    run = run_mcap(_write(tmp_path / "dup.mcap", seq))
    assert [r.index for r in run.results] == [0, 3] and _key(run.results) == _key(direct)
    assert _discarded(run.pipeline) == _discarded(pipe) == [(1, "duplicate"), (2, "gap")]


def test_a_bad_message_is_reported_and_skipped_as_the_node_does(tmp_path, crack_rub, reference):
    arrays, fs = crack_rub
    chunks = arrays_to_chunks(arrays, fs, chunk_size=90)
    bad = bytearray(chunk_to_cdr(chunks[0]))
    bad[30:40] = b"xxxxxxxxxx"                                   # breaks the layout label
    path = _write(tmp_path / "bad.mcap", [bytes(bad), b"\x00\x01", *chunks])
    run = run_mcap(path)
    assert [e["kind"] for e in run.malformed] == ["malformed", "malformed"]
    assert "malformed" not in run.pipeline.event_counts           # never fed, as in the node
    assert _key(run.results) == _key(reference[0])
    assert run.counts()["malformed_messages"] == 2
    rep = analyze_mcap(path, tmp_path / "out", figures=False, summary=False)
    assert rep["events"] == {"malformed": 2} and len(rep["malformed"]) == 2
    # the node publishes a state diagnostics after each, input-stream status WARN
    diag = [m.msg for m in read_messages(rep["results_mcap"], DIAGNOSTICS_TOPIC)]
    assert len(diag) == 2 + 4
    stream = [s for s in diag[0].status if s.name == STREAM_STATUS_NAME][0]
    assert stream.level == 1 and "malformed" in stream.message


def test_a_different_torsional_frequency_is_the_nodes_parameter(recording, crack_rub):
    arrays, fs = crack_rub
    ref, _ = run_arrays(arrays, fs, chunk_size=90, torsional_hz=PAPER_TORSIONAL_HZ)
    assert _key(run_mcap(recording, torsional_hz=PAPER_TORSIONAL_HZ).results) == _key(ref)


def test_truncated_recording(tmp_path, crack_rub, reference, capsys):
    arrays, fs = crack_rub
    full = _write(tmp_path / "full.mcap", arrays_to_chunks(arrays, fs, chunk_size=90))
    # a recording cut by kill -9: small MCAP chunks, the last one incomplete
    cut = tmp_path / "cut.mcap"
    with McapRecorder(cut, chunk_size=16 * 1024) as rec:
        for c in arrays_to_chunks(arrays, fs, chunk_size=90):
            rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, chunk_to_cdr(c), T0_NS + c.first_index)
    data = cut.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.6)])
    run = run_mcap(cut)
    assert run.truncated and 0 < len(run.results) < 4
    assert _key(run.results) == _key(reference[0][: len(run.results)])
    rep = analyze_mcap(cut, tmp_path / "out", figures=False)
    assert rep["truncated"] and rep["stop_reason"] and "recording cut" in rep["note"]
    assert rep["pending_samples"] == rep["stream"]["samples"] - 1440 * rep["n_windows"]
    from rotor_hht.cli import main
    assert main(["analyze", str(cut), "--out-dir", str(tmp_path / "cli"), "--no-figures"]) == 1
    assert "truncated" in capsys.readouterr().err
    assert main(["analyze", str(full), "--out-dir", str(tmp_path / "cli"), "--no-figures"]) == 0


def test_results_mcap_has_the_live_topics(tmp_path, recording, reference):
    from hht_monitor_node import messages as M
    from hht_monitor_node.hhs_image import hhs_rgb
    rep = analyze_mcap(recording, tmp_path, figures=False, summary=False)
    rp = results_path(recording, tmp_path)
    assert rep["results_mcap"] == str(rp) and rp.name == "crack_rub.results.mcap"
    assert rep["results_topics"] == {DIAGNOSTICS_TOPIC: 4, FAULT_TOPIC: 4, HHS_TOPIC: 4}
    msgs = list(read_messages(rp))
    assert {m.topic: m.type_name for m in msgs} == RESULT_TYPES
    run = run_mcap(recording)
    ref = reference[0]
    faults = [json.loads(m.msg.data) for m in msgs if m.topic == FAULT_TOPIC]
    # exactly the node's messages (hht_monitor_node.messages), built from the same results and counts
    want = [json.loads(M.fault_fields(r, counts=o.counts, hardware_id="rotor", latency_s=None)["data"])
            for r, o in zip(ref, run.outputs)]
    assert faults[-1]["counts"]["windows_analysed"] == 4 and faults[-1]["counts"]["malformed_messages"] == 0
    for a, b in zip(faults, want):
        a.pop("processing_ms"), b.pop("processing_ms")           # timing of the two runs
        assert a == b
    assert [(f["window"], f["fault"], f["scores"]) for f in faults] == \
        [(r.index, r.decision, {k: round(v, 4) for k, v in r.scores.items()}) for r in ref]
    assert all("evidence" in f and "features" in f for f in faults)
    diags = [m for m in msgs if m.topic == DIAGNOSTICS_TOPIC]
    st = diags[0].msg.status[0]
    assert st.name == STATUS_NAME and st.level == 2 and st.hardware_id == "rotor"
    values = {kv.key: kv.value for kv in st.values}
    assert values["decision"] == "crack_rub" and values["window"] == "0"
    assert diags[0].msg.status[1].name == STREAM_STATUS_NAME and diags[0].msg.status[1].level == 0
    img = [m.msg for m in msgs if m.topic == HHS_TOPIC][0]
    assert (img.height, img.width, img.encoding, img.step) == (100, 180, "rgb8", 540)
    assert bytes(img.data) == hhs_rgb(ref[0].hhs).tobytes()
    # the log times are those of the completing vibration messages
    assert [m.log_time_ns for m in msgs if m.topic == FAULT_TOPIC] == run.log_times
    # and the independent reader agrees
    from pathlib import Path

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    with AnyReader([Path(rp)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        assert {c.topic: c.msgtype for c in r.connections} == RESULT_TYPES
        decoded = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages() if c.topic == FAULT_TOPIC]
        qos = {c.topic: c.ext.offered_qos_profiles[0] for c in r.connections}
    assert [json.loads(m.data)["fault"] for m in decoded] == ["crack_rub"] * 4
    assert qos[FAULT_TOPIC].durability.name == "TRANSIENT_LOCAL" and qos[FAULT_TOPIC].depth == 1


def test_no_hhs_option(tmp_path, recording):
    rep = analyze_mcap(recording, tmp_path, figures=False, summary=False, hhs=False)
    assert rep["results_topics"] == {DIAGNOSTICS_TOPIC: 4, FAULT_TOPIC: 4}


def test_cli_analyze_json_per_window(tmp_path, recording, reference, capsys):
    from rotor_hht.cli import main
    out = tmp_path / "out"
    assert main(["analyze", str(recording), "--out-dir", str(out), "--json", "--figure-windows", "1"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["n_windows"] == 4 and rep["majority"] == "crack_rub" and rep["decisions"] == {"crack_rub": 4}
    for w, r in zip(rep["windows"], reference[0]):
        assert (w["index"], w["decision"], w["level"]) == (r.index, r.decision, r.level)
        assert w["scores"] == {k: round(v, 4) for k, v in r.scores.items()}
        assert set(w["evidence"]) == {"crack", "rub"} and w["fired"]
        assert set(w["channels"]) == {"lateral_y_m", "lateral_z_m", "torsional_rad"}
        for ch in w["channels"].values():       # unbalance (lateral) and the crack (torsion) give a 1X line
            assert ch["imfs"] and "1X" in [o["label"] for o in ch["fft_orders"]]
    figs = sorted(p.name for p in out.glob("*.png"))
    assert figs == ["crack_rub_w0_lateral_y_m.png", "crack_rub_w0_lateral_z_m.png", "crack_rub_w0_orbit.png",
                    "crack_rub_w0_torsional_rad.png"]
    assert (out / "crack_rub.results.mcap").is_file()
    assert json.loads((out / "analysis.json").read_text())["windows"][0]["decision"] == "crack_rub"


def test_cli_analyze_text_and_errors(tmp_path, recording, capsys):
    from rotor_hht.cli import main
    assert main(["analyze", str(recording), "--out-dir", str(tmp_path), "--no-figures", "--no-summary"]) == 0
    text = capsys.readouterr().out
    assert "window   3 [4320..5759]" in text and "majority crack_rub" in text
    assert main(["analyze", str(tmp_path / "missing.mcap"), "--out-dir", str(tmp_path)]) == 2
    assert "no such file" in capsys.readouterr().err
    other = tmp_path / "other.mcap"
    with McapRecorder(other) as rec:
        rec.add("/chatter", "std_msgs/msg/String", {"data": "hi"}, T0_NS)
    assert main(["analyze", str(other), "--out-dir", str(tmp_path)]) == 2
    assert "no messages on topic 'rotor/vibration'" in capsys.readouterr().err


def test_max_windows_stops_early(recording, reference):
    run = run_mcap(recording, max_windows=2)
    assert _key(run.results) == _key(reference[0][:2]) and run.messages == 32


def test_mcap_loader_for_the_array_analysis(tmp_path, crack_rub):
    from hht_monitor_node.recordings import load_recording
    arrays, fs = crack_rub
    chunks = [c for i, c in enumerate(arrays_to_chunks(arrays, fs, chunk_size=90)) if i != 3]
    path = _write(tmp_path / "gap.mcap", chunks)
    got, fs2, f_rot = load_recording(path)
    assert set(got) == set(load_mcap(path)[0]) >= {"shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad"}
    assert fs2 == fs and f_rot == pytest.approx(14.64, rel=1e-9)
    assert got["lateral_y_m"].size == arrays["lateral_y_m"].size
    assert np.isnan(got["lateral_y_m"][270:360]).all()
    keep = np.ones(got["lateral_y_m"].size, dtype=bool)
    keep[270:360] = False
    assert np.array_equal(got["lateral_y_m"][keep], arrays["lateral_y_m"][keep])


def test_bench_offline_reports_the_rate(tmp_path, recording):
    r = bench_offline(recording, repeats=1, summary=False)
    assert r["windows"] == 4 and r["data_s"] == pytest.approx(5760 / 5270.4)
    # the rates themselves are speed figures (rotor-hht bench-offline), not asserted: decoding alone is
    # part of the pipeline, so it is faster than the whole
    assert r["decode_x_realtime"] > r["pipeline_x_realtime"] > 0.0
    assert "cores" in r["machine"] and len(r["load_average"]) == 3
    assert set(r["met"]) == {"serial_x_realtime", "window_ms", "workers_faster_than_serial"}
    assert r["met"]["serial_x_realtime"] == (r["pipeline_serial_x_realtime"] >= r["target_x_realtime"] == 40.0)
    assert r["ok"] == all(r["met"].values())


def test_bench_offline_finds_the_reference_bag_of_its_source_tree(tmp_path, monkeypatch):
    """Without a file, bench-offline times the crack_rub bag of the tree the module lies in (the checkout,
    which holds bags/ beside rotor_hht/), whatever the working directory."""
    from pathlib import Path

    from rotor_hht.benchmarks import offline_bench
    root = Path(__file__).resolve().parents[1]
    monkeypatch.setattr(offline_bench, "__file__", str(root / "rotor_hht" / "benchmarks" / "offline_bench.py"))
    monkeypatch.chdir(tmp_path)
    assert offline_bench._default_bench_recording(tmp_path) == root / "bags" / "paper_crack_rub.mcap"


def test_fast_result_encoder_matches_mcap_ros2(recording):
    from mcap_ros2._dynamic import serialize_dynamic

    from hht_monitor_node import messages as M
    from hht_monitor_node.results_mcap import encode_result, output_messages
    from msgs_util import msg_defs
    enc = {t: serialize_dynamic(t, msg_defs.full_text(t))[t] for t in set(RESULT_TYPES.values())}
    run = run_mcap(recording)
    cases = [m for o in run.outputs for m in output_messages(o)]
    cases += [(DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, M.stale_diagnostics_fields(123, None, hardware_id="rötor")),
              (DIAGNOSTICS_TOPIC, M.DIAGNOSTIC_ARRAY_TYPE, M.waiting_diagnostics_fields(5, message="")),
              (FAULT_TOPIC, M.STRING_TYPE, {"data": ""}),
              (HHS_TOPIC, M.IMAGE_TYPE, {"header": {"stamp": {"sec": -1, "nanosec": 7}, "frame_id": "x"},
                                         "height": 1, "width": 3, "encoding": "rgb8", "is_bigendian": 0,
                                         "step": 9, "data": bytes(range(9))})]
    for _, t, fields_ in cases:
        assert encode_result(t, fields_) == bytes(enc[t](fields_)), t
    with pytest.raises(ValueError, match="type_name"):
        encode_result("std_msgs/msg/Int32", {"data": 1})
