"""Offline analysis with a worker pool (``run_mcap(..., workers=N)``) gives bitwise the serial
path's results: every WindowResult field, the events, counters and the node's outputs."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from hht_monitor_node.analyze_mcap import analyze_mcap
from hht_monitor_node.offline import run_mcap
from hht_monitor_node.results_mcap import encode_result, output_messages
from msgs_util.mcap_read import read_raw
from msgs_util.mcap_write import McapRecorder
from msgs_util.topics import (
    MSG_TYPE,
    VIBRATION_TOPIC,
    resolve,  # noqa: E402
)

VIBRATION_TOPIC = resolve(VIBRATION_TOPIC)        # as recorded in the root namespace

BAGS = sorted((Path(__file__).resolve().parent.parent / "bags").glob("*.mcap"))


def _field(v):
    """Comparable form: arrays by their bytes; NaN (a feature a window cannot form) equal to NaN."""
    if isinstance(v, np.ndarray):
        return ("ndarray", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, dict):
        return {k: _field(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return type(v)(_field(x) for x in v)
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    return v


def _result_key(r):
    """Every field but the timing (processing_s differs from run to run anyway)."""
    return [(f.name, _field(getattr(r, f.name))) for f in dataclasses.fields(r) if f.name != "processing_s"]


def _outputs_key(run):
    keys = []
    for o in run.outputs:
        for r in (o.result, o.last):
            if r is not None:
                r.processing_s = 0.0
        msgs = [(t, encode_result(tn, f)) for t, tn, f in output_messages(o)]
        keys.append((o.log_time_ns, o.counts, o.recent_events, None if o.result is None else o.result.index,
                     None if o.last is None else o.last.index, msgs))
    return keys


def _assert_same(serial, parallel):
    assert len(serial.results) == len(parallel.results)
    for a, b in zip(serial.results, parallel.results):
        assert _result_key(a) == _result_key(b)
    assert serial.log_times == parallel.log_times
    ps, pp = serial.pipeline, parallel.pipeline
    assert list(ps.events) == list(pp.events) and ps.event_counts == pp.event_counts
    assert (ps.n_results, ps.n_discarded, ps.pending_samples) == (pp.n_results, pp.n_discarded, pp.pending_samples)
    assert ps.checker.report() == pp.checker.report()
    assert repr(vars(ps.detector)) == repr(vars(pp.detector))          # the hysteresis state
    assert (serial.messages, serial.malformed, serial.first_log_ns, serial.last_log_ns) == \
        (parallel.messages, parallel.malformed, parallel.first_log_ns, parallel.last_log_ns)
    assert (serial.info.complete, serial.info.truncated, serial.info.stop_reason) == \
        (parallel.info.complete, parallel.info.truncated, parallel.info.stop_reason)
    assert _outputs_key(serial) == _outputs_key(parallel)


@pytest.mark.parametrize("bag", BAGS, ids=[b.stem for b in BAGS])
def test_reference_bags_parallel_equals_serial(bag):
    serial = run_mcap(bag, workers=1)
    parallel = run_mcap(bag, workers=2)
    assert serial.workers == 1 and serial.precomputed == 0
    assert parallel.workers == 2 and parallel.precomputed == len(parallel.results) == 12
    _assert_same(serial, parallel)


@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    """crack_rub with a missing chunk (window 1), a malformed message, a duplicated chunk (window 5)."""
    src = [m for m in read_raw(BAGS[0].parent / "paper_crack_rub.mcap", VIBRATION_TOPIC)]
    path = tmp_path_factory.mktemp("damaged") / "damaged.mcap"
    with McapRecorder(path) as rec:
        for k, m in enumerate(src):
            if k == 20:
                continue                                         # a gap
            if k == 40:
                bad = bytearray(m.data)
                bad[30:40] = b"xxxxxxxxxx"
                rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, bytes(bad), m.log_time_ns)
            rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, m.data, m.log_time_ns)
            if k == 85:
                rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, src[83].data, m.log_time_ns)   # late duplicate
    return path


def test_gap_malformed_and_duplicate_parallel_equals_serial(damaged):
    serial = run_mcap(damaged, workers=1)
    parallel = run_mcap(damaged, workers=2)
    assert len(serial.malformed) == 1 and serial.pipeline.event_counts["gap"] == 1
    discarded = [e.window for e in serial.pipeline.events if e.kind == "window_discarded"]
    assert 1 in discarded and 5 in discarded and len(serial.results) == 12 - len(discarded)
    assert parallel.precomputed == len(parallel.results)
    _assert_same(serial, parallel)


def test_keep_samples_and_reports_equal(damaged, tmp_path):
    reps = [analyze_mcap(damaged, tmp_path / f"w{w}", figures=False, summary=True, workers=w) for w in (1, 2)]
    for rep in reps:
        rep.pop("timing")
        rep["results_mcap"] = None
        for w in rep["windows"]:
            w.pop("processing_s")
    assert reps[0] == reps[1]


def test_errors_in_the_workers_are_the_serial_errors():
    """compute_features raising (here: a bad HHT option) discards each window the same way."""
    serial = run_mcap(BAGS[0], workers=1, hht_options={"method": "bogus"})
    parallel = run_mcap(BAGS[0], workers=2, hht_options={"method": "bogus"})
    assert serial.results == [] and serial.pipeline.event_counts["error"] == 12
    _assert_same(serial, parallel)


def test_a_given_pipeline_and_max_windows(tmp_path):
    from hht_monitor_node.pipeline import MonitorPipeline
    serial = run_mcap(BAGS[0], pipeline=MonitorPipeline(torsional_hz=95.35), workers=1)
    parallel = run_mcap(BAGS[0], pipeline=MonitorPipeline(torsional_hz=95.35), workers=2)
    assert parallel.precomputed == 12
    _assert_same(serial, parallel)
    short = run_mcap(BAGS[0], workers=2, max_windows=3)         # stops at the same message: serial
    assert short.workers == 1 and [r.index for r in short.results] == [r.index for r in serial.results[:3]]


@pytest.mark.parametrize("bad", [0, -1, 65, 1.5, "2", True, None])
def test_workers_validation(bad):
    with pytest.raises(ValueError, match=r"workers = .* is invalid"):
        run_mcap(BAGS[0], workers=bad)
    with pytest.raises(ValueError, match="workers"):
        analyze_mcap(BAGS[0], None, figures=False, summary=False, workers=bad)


def test_cli_workers_option(tmp_path, capsys):
    from rotor_hht.cli import main
    assert main(["analyze", str(BAGS[0]), "--out-dir", str(tmp_path), "--no-figures", "--workers", "0"]) == 2
    assert "workers = 0 is invalid: allowed an integer in [1, 64]" in capsys.readouterr().err
    assert main(["analyze", str(BAGS[0]), "--out-dir", str(tmp_path), "--no-figures", "--no-summary"]) == 0


def _die(*_args):
    import os
    os._exit(3)                                                   # a worker killed mid-window


@pytest.mark.skipif("fork" not in __import__("multiprocessing").get_all_start_methods(),
                    reason="the workers inherit the patch only when forked")
def test_a_worker_that_dies_leaves_the_serial_results(monkeypatch):
    """Workers that end without answering: the pipeline computes those windows itself, with the serial result."""
    import hht_monitor_node.feature_pool as fp
    monkeypatch.setattr(fp, "_window_features", _die)             # the forked workers inherit it
    serial = run_mcap(BAGS[0], workers=1)
    parallel = run_mcap(BAGS[0], workers=2)
    assert parallel.precomputed == 0 and len(parallel.results) == 12
    _assert_same(serial, parallel)
