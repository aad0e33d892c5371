"""The monitor pipeline: windows by shaft angle, bad data reported (never raised), chunk-size independence."""
from __future__ import annotations

import numpy as np
import pytest
from _sim import recorded_arrays, simulate_arrays

from hht_monitor_node.features import FEATURE_KEYS
from hht_monitor_node.pipeline import (
    MonitorPipeline,
    WindowResult,
    arrays_to_chunks,
    run_arrays,
)
from msgs_util.chunk import Chunk, pack_chunk, vibration_chunk

REVS = 16          # four windows


def _sim(case: str, revolutions: int = REVS):
    return simulate_arrays(case, revolutions)


@pytest.fixture(scope="module")
def crack_rub():
    """The recorded crack_rub (the same bits on any machine)."""
    return recorded_arrays("crack_rub", REVS)


@pytest.fixture(scope="module")
def reference(crack_rub):
    arrays, fs = crack_rub
    results, pipe = run_arrays(arrays, fs, chunk_size=90)
    return results, pipe


def _feed(chunks, **kw) -> tuple[list, MonitorPipeline]:
    pipe = MonitorPipeline(**kw)
    out = []
    for c in chunks:
        out.extend(pipe.feed(c))
    return out, pipe


def test_one_result_per_window_with_the_right_decision(reference):
    results, pipe = reference
    assert [r.index for r in results] == [0, 1, 2, 3]
    assert [(r.first_index, r.last_index) for r in results] == [(1440 * k, 1440 * k + 1439) for k in range(4)]
    for r in results:
        assert isinstance(r, WindowResult) and r.n == 1440
        assert r.decision == "crack_rub" and r.level == "ERROR"
        assert r.fs == pytest.approx(5270.4) and r.f_rot == pytest.approx(14.64, rel=1e-9)
        assert r.hhs.ndim == 2 and r.hhs.shape == (180, 100) and np.all(np.isfinite(r.hhs)) and r.hhs.sum() > 0
        assert r.hhs_freq_edges_hz.size == 101 and r.hhs_freq_edges_hz[-1] == pytest.approx(20 * 14.64)
        assert r.processing_s > 0 and r.events == []
        assert set(FEATURE_KEYS) <= set(r.features)
    assert pipe.event_counts == {} and pipe.n_results == 4 and pipe.pending_samples == 0


@pytest.mark.parametrize("case", ["healthy", "crack", "rub"])
def test_other_paper_cases(case):
    arrays, fs = _sim(case, 8)
    results, _ = run_arrays(arrays, fs, chunk_size=90)
    assert [r.decision for r in results] == [case, case]


def _key(results):
    return [(r.index, r.first_index, r.last_index, r.decision, r.window_decision, r.scores, r.features,
             r.hhs.tobytes()) for r in results]


@pytest.mark.parametrize("size", [37, 1440, 1, 1441])
def test_chunk_size_does_not_change_the_results(crack_rub, reference, size):
    arrays, fs = crack_rub
    results, _ = run_arrays(arrays, fs, chunk_size=size)
    assert _key(results) == _key(reference[0])


def _chunks(crack_rub, size=90):
    arrays, fs = crack_rub
    return arrays_to_chunks(arrays, fs, chunk_size=size)


def _discarded(pipe):
    return [(e.window, e.detail.rsplit(": ", 1)[-1]) for e in pipe.events if e.kind == "window_discarded"]


def test_gap_discards_exactly_the_affected_window(crack_rub, reference):
    chunks = _chunks(crack_rub)
    out, pipe = _feed(c for i, c in enumerate(chunks) if i != 20)     # samples 1800..1889 (window 1)
    assert [r.index for r in out] == [0, 2, 3]
    assert _key(out) == _key([reference[0][i] for i in (0, 2, 3)])
    assert pipe.event_counts["gap"] == 1 and _discarded(pipe) == [(1, "gap")]
    assert [e.kind for e in out[1].events] == ["gap", "window_discarded"]   # reported with the next result


def test_gap_across_a_boundary_discards_both_windows(crack_rub):
    chunks = _chunks(crack_rub)
    out, pipe = _feed(c for i, c in enumerate(chunks) if i not in (15, 16))   # samples 1350..1529
    assert [r.index for r in out] == [2, 3]
    assert _discarded(pipe) == [(0, "gap"), (1, "incomplete")]


def test_gap_ending_on_a_boundary_keeps_the_next_window(crack_rub):
    chunks = _chunks(crack_rub)
    out, pipe = _feed(c for i, c in enumerate(chunks) if not 16 <= i < 32)     # all of window 1 missing
    assert [r.index for r in out] == [0, 2, 3] and pipe.event_counts["gap"] == 1
    assert _discarded(pipe) == []


def test_duplicate_discards_exactly_the_affected_window(crack_rub, reference):
    chunks = _chunks(crack_rub)
    seq = chunks[:21] + [chunks[20]] + chunks[21:]
    out, pipe = _feed(seq)
    assert [r.index for r in out] == [0, 2, 3]
    assert pipe.event_counts["duplicate"] == 1 and _discarded(pipe) == [(1, "duplicate")]
    assert _key(out) == _key([reference[0][i] for i in (0, 2, 3)])


def test_out_of_order_chunk_discards_its_window(crack_rub):
    chunks = _chunks(crack_rub)
    seq = chunks[:40] + [chunks[41], chunks[40]] + chunks[42:]          # both in window 2
    out, pipe = _feed(seq)
    assert [r.index for r in out] == [0, 1, 3]
    assert pipe.event_counts["gap"] == 1 and pipe.event_counts["out_of_order"] == 1
    assert _discarded(pipe) == [(2, "gap")]


def test_nan_discards_exactly_the_affected_window(crack_rub, reference):
    arrays, fs = crack_rub
    bad = dict(arrays)
    bad["lateral_y_m"] = arrays["lateral_y_m"].copy()
    bad["lateral_y_m"][3000] = np.nan                                    # window 2
    out, pipe = _feed(arrays_to_chunks(bad, fs, chunk_size=90))
    assert [r.index for r in out] == [0, 1, 3]
    assert _key(out) == _key([reference[0][i] for i in (0, 1, 3)])
    assert pipe.event_counts["nan"] == 1 and _discarded(pipe) == [(2, "nan")]


def test_nan_in_the_keyphasor_discards_its_window(crack_rub):
    arrays, fs = crack_rub
    bad = dict(arrays)
    bad["shaft_angle_deg"] = arrays["shaft_angle_deg"].copy()
    bad["shaft_angle_deg"][1500:1510] = np.nan
    out, pipe = _feed(arrays_to_chunks(bad, fs, chunk_size=90))
    assert [r.index for r in out] == [0, 2, 3] and _discarded(pipe) == [(1, "nan")]


def test_sample_rate_change_discards_exactly_the_affected_window():
    """A speed change inside window 1: fs changes (one sample per degree); windows 2, 3 use the new fs."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import Stream
    cfg = preset("paper", "rub").replace(**{"integration.model": "reduced"})
    s = Stream(cfg)
    out, pipe = [], MonitorPipeline()
    for i in range(64):
        if i == 20:
            s.set_speed(15.0)
        c = s.next(90)
        out += pipe.feed(vibration_chunk(s.sample_rate_hz, int(c["sample_index"][0]), float(c["time_s"][0]),
                                         shaft_angle=c["shaft_angle_deg"], lateral_y=c["lateral_y_m"],
                                         lateral_z=c["lateral_z_m"], torsional=c["torsional_rad"]))
    assert [r.index for r in out] == [0, 2, 3]
    assert out[0].fs == pytest.approx(5270.4) and out[1].fs == pytest.approx(5400.0)
    assert out[1].f_rot == pytest.approx(15.0) and out[1].n == 1440
    assert pipe.event_counts["fs_changed"] == 1 and _discarded(pipe) == [(1, "fs_changed")]


def test_wrapped_keyphasor_angle_gives_the_same_results(crack_rub, reference):
    arrays, fs = crack_rub
    wrapped = dict(arrays, shaft_angle_deg=np.mod(arrays["shaft_angle_deg"], 360.0))
    out, pipe = _feed(arrays_to_chunks(wrapped, fs, chunk_size=90))
    assert [(r.index, r.decision) for r in out] == [(r.index, r.decision) for r in reference[0]]
    for a, b in zip(out, reference[0]):
        assert a.scores == pytest.approx(b.scores, rel=1e-9)
    # and across a gap, the revolutions lost are recovered from the gap's length
    chunks = arrays_to_chunks(wrapped, fs, chunk_size=90)
    out, _ = _feed(c for i, c in enumerate(chunks) if not 16 <= i < 32)
    assert [r.index for r in out] == [0, 2, 3]


def test_stream_starting_inside_a_window(crack_rub):
    chunks = _chunks(crack_rub)
    out, pipe = _feed(chunks[5:])
    assert [r.index for r in out] == [1, 2, 3] and _discarded(pipe) == [(0, "incomplete")]


def test_bad_input_is_reported_never_raised(crack_rub):
    chunks = _chunks(crack_rub)
    pipe = MonitorPipeline()
    assert pipe.feed({"layout": "nonsense"}) == []
    assert pipe.feed(None) == []
    assert pipe.feed(Chunk(("shaft_angle",), ("deg",), 5270.4, 0, 0.0, np.zeros((5, 1)))) == []
    assert pipe.event_counts["malformed"] == 3
    out = []
    for c in chunks[:32]:
        out += pipe.feed(pack_chunk(c))                   # message dicts are accepted too
    assert [r.index for r in out] == [0, 1]


def test_results_as_dict_are_json_ready(reference):
    import json
    d = reference[0][0].as_dict()
    json.dumps(d)
    assert d["decision"] == "crack_rub" and d["hhs_shape"] == [180, 100] and "hhs" not in d
    assert len(json.loads(json.dumps(reference[0][0].as_dict(with_hhs=True)))["hhs"]) == 180


@pytest.mark.parametrize("kwargs, match", [({"revolutions": 0}, "revolutions = 0"),
                                           ({"torsional_hz": -5.0}, "torsional_hz = -5.0"),
                                           ({"detector_config": {}}, "detector_config = {}"),
                                           ({"channels": {"speed": "x"}}, "channels = "),
                                           ({"hhs_n_freq": 0}, "hhs_n_freq = 0")])
def test_bad_arguments_are_one_clear_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MonitorPipeline(**kwargs)
