"""The node publishes and records its results as encode_result's CDR bytes: rclpy's own
deserializer (the generated type support, an independent implementation) reads them back as the
very message to_ros builds, for every kind the node sends, and rclpy's serializer gives the same
bytes but for the alignment padding (whose content CDR leaves open)."""
from __future__ import annotations

import pytest
from _orbit_window import orbit_window  # tests/ is on sys.path (conftest.py)

from hht_monitor_node import hhs_image as H
from hht_monitor_node import messages as M
from hht_monitor_node.result_cdr import encode_result

serialization = pytest.importorskip("rclpy.serialization")
diag = pytest.importorskip("diagnostic_msgs.msg")
sensor = pytest.importorskip("sensor_msgs.msg")
std = pytest.importorskip("std_msgs.msg")

FS = 5270.4
CLS = {M.STRING_TYPE: std.String, M.DIAGNOSTIC_ARRAY_TYPE: diag.DiagnosticArray, M.IMAGE_TYPE: sensor.Image}


@pytest.fixture(scope="module")
def result():
    """A real window: 8 revolutions of a 1X + 2X orbit with noise, through the monitor pipeline."""
    return orbit_window()


def _messages(r, pipe):
    counts = M.pipeline_counts(pipe, malformed_messages=2, latency_median_ms=3.25)
    ns = 1_700_000_123 * 10**9 + 456_789
    yield M.STRING_TYPE, M.fault_fields(r, counts=counts, hardware_id="pump-2 ä", latency_s=0.0123)
    yield M.STRING_TYPE, M.stale_fault_fields(12.5, {"fault": r.decision, "window": r.index, "confidence": 0.9},
                                              hardware_id="pump-2", stamp_s=3.5)
    yield M.DIAGNOSTIC_ARRAY_TYPE, M.diagnostics_fields(r, ns, hardware_id="rig", counts=counts,
                                                        recent_events=list(r.events), latency_s=0.0123)
    yield M.DIAGNOSTIC_ARRAY_TYPE, M.waiting_diagnostics_fields(ns, hardware_id="rig", counts=counts,
                                                                recent_events=[], message="filling the first window")
    yield M.IMAGE_TYPE, H.hhs_image_fields(r, ns)
    yield M.IMAGE_TYPE, {"header": M.header_fields(ns, "odd"), "height": 3, "width": 1, "encoding": "rgb8",
                         "is_bigendian": 0, "step": 3, "data": bytes(range(9))}


def test_rclpy_reads_the_bytes_as_the_message(result):
    r, pipe = result
    n = 0
    for type_name, fields_ in _messages(r, pipe):
        cls = CLS[type_name]
        expected = M.to_ros(fields_, cls)
        data = encode_result(type_name, fields_)
        assert serialization.deserialize_message(data, cls) == expected, type_name
        theirs = serialization.serialize_message(expected)
        assert len(theirs) == len(data), type_name
        assert serialization.deserialize_message(theirs, cls) == expected
        n += 1
    assert n == 6


def test_unknown_type_is_refused():
    with pytest.raises(ValueError, match="type_name"):
        encode_result("std_msgs/msg/Int32", {"data": 1})
