"""The one event hold of the input-stream status (hht_monitor_node.event_hold), used by the node and by the
offline replay: a known sequence of pipeline events and window decisions in, the known held and
released events out."""
from __future__ import annotations

from collections import Counter, deque

import numpy as np

from hht_monitor_node.event_hold import EventHold, is_quiet_event, loud
from hht_monitor_node.pipeline import MonitorPipeline, PipelineEvent
from msgs_util.chunk import vibration_chunk


class _Events:
    """What EventHold reads of a pipeline: the event history (the last ``keep``) and the counts."""

    def __init__(self, keep: int = 100):
        self.events: deque = deque(maxlen=keep)
        self.event_counts: Counter = Counter()

    def emit(self, kind: str, detail: str = "", window=None) -> None:
        self.events.append(PipelineEvent(kind, 0, 1, detail, window))
        self.event_counts[kind] += 1


def _kinds(events) -> list[str]:
    return [e["kind"] + (f" {e['window']}" if e.get("window") is not None else "") for e in events]


def test_a_known_sequence_is_held_for_hold_and_released_in_order():
    pipe = _Events()
    hold = EventHold(pipe, hold=5.0)
    # t = 0: the first window starts mid-stream (quiet) and a gap discards window 1 (loud)
    pipe.emit("window_discarded", "window 0 discarded: incomplete", window=0)
    pipe.emit("gap", "samples 100..189 missing")
    pipe.emit("window_discarded", "window 1 discarded: gap", window=1)
    new = hold.take_new(pipe, 0.0)
    assert _kinds(new) == ["window_discarded 0", "gap", "window_discarded 1"]
    assert [is_quiet_event(e) for e in new] == [True, False, False] and loud(new)
    assert hold.take_new(pipe, 1.0) == []                                  # nothing new: nothing taken twice
    # t = 2: an undecodable message (the caller's own event); t = 3: window 2 decided, no event
    hold.add(2.0, {"kind": "malformed", "first_index": None, "count": 0, "detail": "x", "window": None})
    assert hold.take_new(pipe, 3.0) == []
    # t = 4: window 3 discarded by NaN
    pipe.emit("nan", "signal not finite")
    pipe.emit("window_discarded", "window 3 discarded: nan", window=3)
    assert _kinds(hold.take_new(pipe, 4.0)) == ["nan", "window_discarded 3"]
    every = ["window_discarded 0", "gap", "window_discarded 1", "malformed", "nan", "window_discarded 3"]
    assert _kinds(hold.held(4.0)) == every
    assert _kinds(hold.held(5.0)) == every                                 # 5 s after t = 0: still held
    assert _kinds(hold.held(5.5)) == every[3:]                             # those of t = 0 released
    assert _kinds(hold.held(7.0)) == every[3:]
    assert _kinds(hold.held(7.25)) == every[4:]                            # the malformed message's too
    assert loud(hold.held(9.0)) and _kinds(hold.held(9.0)) == every[4:]       # held to 4 + 5 s
    assert hold.held(9.001) == []                                          # all released
    # the hold may change at run time (the node's event_hold_s parameter)
    pipe.emit("duplicate", "samples 5..9 again")
    hold.take_new(pipe, 10.0)
    hold.hold = 1.0
    assert _kinds(hold.held(11.0)) == ["duplicate"] and hold.held(11.5) == []
    assert not loud([{"kind": "window_discarded", "detail": "window 9 discarded: incomplete"}])


def test_events_before_the_hold_more_than_the_history_and_the_cap():
    pipe = _Events(keep=3)
    pipe.emit("gap")
    pipe.emit("gap")
    hold = EventHold(pipe, hold=10)                     # the two events before it are not its
    for kind in ("nan", "duplicate", "out_of_order", "fs_changed", "angle"):
        pipe.emit(kind)
    assert _kinds(hold.take_new(pipe, 1)) == ["out_of_order", "fs_changed", "angle"]   # 5 new, 3 kept
    capped = EventHold(_Events(), hold=10, maxlen=2)
    for i in range(3):
        capped.add(i, {"kind": f"e{i}"})
    assert _kinds(capped.held(2)) == ["e1", "e2"]      # the oldest dropped first


def test_integer_nanoseconds_release_exactly_at_the_hold():
    """The offline replay's clock: log times in ns, the hold in ns, compared exactly."""
    pipe = _Events()
    hold = EventHold(pipe, hold=5_000_000_000)
    pipe.emit("gap")
    hold.take_new(pipe, 1_767_225_600_000_000_001)
    assert _kinds(hold.held(1_767_225_605_000_000_001)) == ["gap"]
    assert hold.held(1_767_225_605_000_000_002) == []


def test_the_pipelines_events_of_a_stream_with_a_gap():
    """A real pipeline at one sample per degree, chunks of 90 samples from sample 100 (inside window 0:
    windows are 1440 samples), chunk 30 (samples 2800..2889) lost; the clock is the chunk's number.
    Window 0 ends in chunk 14 (sample 1439) started mid-window: incomplete (quiet); the gap is seen
    with chunk 31 and discards window 1 (loud); window 2 began after the gap at 2890: incomplete at
    its end in chunk 46; window 3 ends in chunk 62 and is decided."""
    fs, n_chunk = 360 * 14.64, 90
    pipe = MonitorPipeline()
    hold = EventHold(pipe, hold=5.0)
    taken, decided, noisy = [], [], []
    for i in range(70):
        if i == 30:
            continue
        k = np.arange(100 + n_chunk * i, 100 + n_chunk * (i + 1))
        rad = np.radians(k)
        res = pipe.feed(vibration_chunk(fs, int(k[0]), k[0] / fs, shaft_angle=(k % 360).astype(float),
                                        lateral_y=1e-5 * np.cos(rad), lateral_z=1e-5 * np.sin(rad),
                                        torsional=np.zeros(n_chunk)))
        new = hold.take_new(pipe, float(i))
        taken += [(i, e["kind"], e["window"], e["detail"]) for e in new]
        decided += [(i, r.index) for r in res]
        noisy += [i] if loud(new) else []
    assert taken == [(14, "window_discarded", 0, "window 0 discarded: incomplete"),
                     (31, "gap", None, "samples 2800..2889 missing"),
                     (31, "window_discarded", 1, "window 1 discarded: gap"),
                     (46, "window_discarded", 2, "window 2 discarded: incomplete")]
    assert decided == [(62, 3)] and noisy == [31]
    assert _kinds(hold.held(19.0)) == ["window_discarded 0", "gap", "window_discarded 1", "window_discarded 2"]
    assert _kinds(hold.held(36.0)) == ["gap", "window_discarded 1", "window_discarded 2"]
    assert _kinds(hold.held(51.0)) == ["window_discarded 2"] and hold.held(51.5) == []
