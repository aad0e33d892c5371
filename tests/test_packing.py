"""Wire format: pack/unpack round trips, validation, CDR, StreamChecker."""
from __future__ import annotations

import copy
import math
import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import msgs_util  # noqa: F401
except ModuleNotFoundError:          # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from msgs_util import msg_defs
from msgs_util.cdr import chunk_from_cdr, chunk_to_cdr, decode_float64_multiarray_cdr
from msgs_util.chunk import (
    GROUND_TRUTH_CHANNELS,
    VIBRATION_CHANNELS,
    Chunk,
    MessageError,
    ground_truth_chunk,
    pack_chunk,
    parse_channel_label,
    parse_sample_label,
    to_ros,
    unpack_chunk,
    vibration_chunk,
)
from msgs_util.stream_check import StreamChecker, keyphasor_indices
from msgs_util.topics import MSG_TYPE

FS = 5270.4


def make_vib(first=0, n=90, fs=FS, seed=0, t0=None):
    rng = np.random.default_rng(seed + first)
    ang = (first + np.arange(n)) * 1.0
    return vibration_chunk(fs, first, first / fs if t0 is None else t0, shaft_angle=ang,
                           lateral_y=rng.normal(size=n) * 1e-5, lateral_z=rng.normal(size=n) * 1e-5,
                           torsional=rng.normal(size=n) * 1e-4)


def make_gt(first=0, n=90):
    rng = np.random.default_rng(first)
    return ground_truth_chunk(FS, first, first / FS, contact=(rng.random(n) > 0.7).astype(float),
                              crack_open_fraction=rng.random(n), penetration=rng.random(n) * 1e-6,
                              normal_force=rng.random(n) * 100)


# --------------------------------------------------------------------------- round trips

def test_labels_are_the_documented_ones():
    d = pack_chunk(make_vib(first=900))
    dim = d["layout"]["dim"]
    assert dim[0] == {"label": "sample;v=1;fs=5270.4;stream=vibration", "size": 90, "stride": 540}
    assert dim[1] == {"label": "channel;sample_index[1],time[s],shaft_angle[deg],lateral_y[m],"
                               "lateral_z[m],torsional[rad]", "size": 6, "stride": 6}
    assert d["layout"]["data_offset"] == 0
    table = np.frombuffer(d["data"], dtype=np.float64).reshape(90, 6)
    assert np.array_equal(table[:, 0], np.arange(900, 990))
    assert table[0, 1] == 900 / FS


@pytest.mark.parametrize("maker", [make_vib, make_gt])
def test_pack_unpack_bitwise(maker):
    c = maker(first=123_456_789)
    c.data[3, 1] = np.nan            # signal channels may carry NaN (sensor dropout)
    c.data[4, 0] = -0.0
    u = unpack_chunk(pack_chunk(c))
    assert u.equals(c)
    assert u.data.tobytes() == c.data.tobytes()
    assert u.channels == c.channels and u.units == c.units and u.meta == c.meta
    assert pack_chunk(u)["data"].tobytes() == pack_chunk(c)["data"].tobytes()


def test_fs_text_round_trips_exactly():
    for fs in (5270.4, 1 / 3, 2.0 ** -20, 123456.789012345678, 1e300):
        c = make_vib(fs=fs, n=5, t0=0.0)
        fs2, _ = parse_sample_label(pack_chunk(c)["layout"]["dim"][0]["label"])
        assert fs2 == fs and math.copysign(1, fs2) == 1


def test_large_index_exact():
    first = 2 ** 53 - 100
    c = make_vib(first=first, n=100, t0=1.0)
    assert unpack_chunk(pack_chunk(c)).first_index == first
    with pytest.raises(MessageError) as e:
        make_vib(first=first, n=101, t0=1.0)
    assert e.value.field == "Chunk.first_index"


class _Attr:
    def __init__(self, **kw):
        self.__dict__.update(kw)


def test_unpack_attribute_object_and_list_data():
    c = make_vib(first=90)
    d = pack_chunk(c)
    obj = _Attr(layout=_Attr(dim=[_Attr(**x) for x in d["layout"]["dim"]], data_offset=0),
                data=list(d["data"]))
    assert unpack_chunk(obj).equals(c)


def test_mcap_ros2_encoder_matches_fast_cdr():
    from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic
    text = msg_defs.full_text(MSG_TYPE)
    enc = serialize_dynamic(MSG_TYPE, text)[MSG_TYPE]
    dec = generate_dynamic(MSG_TYPE, text)[MSG_TYPE]
    for c in (make_vib(first=7, n=1), make_vib(first=90, n=90), make_gt(first=5, n=33)):
        fast = chunk_to_cdr(c)
        assert enc(pack_chunk(c)) == fast            # byte-identical
        assert unpack_chunk(dec(fast)).equals(c)     # decoded by mcap_ros2
        assert chunk_from_cdr(fast).equals(c)        # decoded by the fast path


def test_rclpy_message_class_round_trip():
    std_msgs = pytest.importorskip("std_msgs.msg")
    serialization = pytest.importorskip("rclpy.serialization")
    c = make_vib(first=4500)
    msg = to_ros(c, std_msgs.Float64MultiArray)
    assert isinstance(msg, std_msgs.Float64MultiArray)
    assert isinstance(msg.layout.dim[0], std_msgs.MultiArrayDimension)
    assert unpack_chunk(msg).equals(c)
    # an existing instance is filled too
    m2 = std_msgs.Float64MultiArray()
    assert to_ros(c, m2) is m2 and unpack_chunk(m2).equals(c)
    # CDR bytes: rclpy (rmw_fastrtps) <-> fast path (padding bytes may differ, content must not)
    ros_bytes = serialization.serialize_message(msg)
    fast = chunk_to_cdr(c)
    assert len(ros_bytes) == len(fast)
    assert chunk_from_cdr(ros_bytes).equals(c)
    back = serialization.deserialize_message(fast, std_msgs.Float64MultiArray)
    assert unpack_chunk(back).equals(c)
    assert np.frombuffer(back.data, dtype=np.float64).tobytes() == c.wire_array().tobytes()


def test_chunk_helpers():
    c = make_vib(first=10, n=4)
    assert c.channels == VIBRATION_CHANNELS and c.n == 4 and c.end_index == 14
    assert np.array_equal(c.sample_index, [10, 11, 12, 13])
    assert np.array_equal(c.column("shaft_angle"), c.data[:, 0])
    assert np.array_equal(c.column("time"), c.time)
    with pytest.raises(KeyError):
        c.column("nope")
    assert make_gt().channels == GROUND_TRUTH_CHANNELS


def test_keyphasor_unwrapped_and_wrapped():
    idx = np.arange(1000, 1000 + 800)
    ang = np.arange(800) * 1.0 + 350.0            # unwrapped, revs start at 360, 720, 1080
    assert list(keyphasor_indices(idx, ang)) == [1010, 1370, 1730]
    assert list(keyphasor_indices(idx, np.mod(ang, 360.0))) == [1010, 1370, 1730]


# --------------------------------------------------------------------------- validation

def _good():
    return pack_chunk(make_vib(first=180, n=10))


def _mut(fn):
    d = copy.deepcopy(_good())
    fn(d)
    return d


def _set_table(d, i, j, v):
    t = np.frombuffer(d["data"], dtype=np.float64).reshape(10, 6).copy()
    t[i, j] = v
    d["data"] = t.ravel().tolist()


def _dim(i, key, v):
    def f(d):
        d["layout"]["dim"][i][key] = v
    return f


BAD = {
    "no layout": (lambda d: d.pop("layout"), "layout"),
    "no dim": (lambda d: d["layout"].pop("dim"), "layout.dim"),
    "one dim": (lambda d: d["layout"]["dim"].pop(), "layout.dim"),
    "three dims": (lambda d: d["layout"]["dim"].append({"label": "x", "size": 1, "stride": 1}), "layout.dim"),
    "no data": (lambda d: d.pop("data"), "data"),
    "data_offset": (lambda d: d["layout"].__setitem__("data_offset", 8), "layout.data_offset"),
    "dim0 label missing": (lambda d: d["layout"]["dim"][0].pop("label"), "layout.dim[0].label"),
    "dim0 label prefix": (_dim(0, "label", "samples;v=1;fs=5270.4"), "layout.dim[0].label"),
    "unknown version": (_dim(0, "label", "sample;v=2;fs=5270.4"), "layout.dim[0].label"),
    "no version": (_dim(0, "label", "sample;fs=5270.4"), "layout.dim[0].label"),
    "no fs": (_dim(0, "label", "sample;v=1"), "layout.dim[0].label"),
    "fs zero": (_dim(0, "label", "sample;v=1;fs=0"), "layout.dim[0].label"),
    "fs nan": (_dim(0, "label", "sample;v=1;fs=nan"), "layout.dim[0].label"),
    "fs inf": (_dim(0, "label", "sample;v=1;fs=inf"), "layout.dim[0].label"),
    "fs text": (_dim(0, "label", "sample;v=1;fs=fast"), "layout.dim[0].label"),
    "dup key": (_dim(0, "label", "sample;v=1;fs=1;fs=2"), "layout.dim[0].label"),
    "label not str": (_dim(0, "label", 5), "layout.dim[0].label"),
    "dim1 label prefix": (_dim(1, "label", "sample_index[1],time[s],a[m]"), "layout.dim[1].label"),
    "no index column": (_dim(1, "label", "channel;time[s],a[m],b[m],c[m],d[m],e[m]"), "layout.dim[1].label"),
    "bad column": (_dim(1, "label", "channel;sample_index[1],time[s],a[m],b,c[m],d[m]"), "layout.dim[1].label"),
    "dup column": (_dim(1, "label", "channel;sample_index[1],time[s],a[m],a[m],c[m],d[m]"), "layout.dim[1].label"),
    "channel count mismatch": (_dim(1, "label", "channel;sample_index[1],time[s],a[m],b[m],c[m]"),
                               "layout.dim[1].size"),
    "dim1 size": (_dim(1, "size", 7), "layout.dim[1].size"),
    "dim1 stride": (_dim(1, "stride", 1), "layout.dim[1].stride"),
    "dim0 stride": (_dim(0, "stride", 10), "layout.dim[0].stride"),
    "dim0 size zero": (_dim(0, "size", 0), "layout.dim[0].size"),
    "dim0 size negative": (_dim(0, "size", -1), "layout.dim[0].size"),
    "dim0 size float": (_dim(0, "size", 10.0), "layout.dim[0].size"),
    "data short": (lambda d: d.__setitem__("data", list(d["data"])[:-1]), "data"),
    "data long": (lambda d: d.__setitem__("data", list(d["data"]) + [0.0]), "data"),
    "data not numeric": (lambda d: d.__setitem__("data", ["x"] * 60), "data"),
    "data bytes": (lambda d: d.__setitem__("data", b"\0" * 480), "data"),
    "index nan": (lambda d: _set_table(d, 3, 0, np.nan), "data[18] (sample_index of row 3)"),
    "index inf": (lambda d: _set_table(d, 0, 0, np.inf), "data[0] (sample_index of row 0)"),
    "index fraction": (lambda d: _set_table(d, 0, 0, 0.5), "data[0] (sample_index of row 0)"),
    "index negative": (lambda d: _set_table(d, 0, 0, -1.0), "data[0] (sample_index of row 0)"),
    "index not consecutive": (lambda d: _set_table(d, 5, 0, 999.0), "data[30] (sample_index of row 5)"),
    "time nan": (lambda d: _set_table(d, 2, 1, np.nan), "data[13] (time of row 2)"),
    "time inf": (lambda d: _set_table(d, 0, 1, -np.inf), "data[1] (time of row 0)"),
    "time inconsistent": (lambda d: _set_table(d, 4, 1, 99.0), "data[25] (time of row 4)"),
}


def _times_ok_by_the_rule(tt, fs):
    """The documented time rule, row by row in Python: |time[k] - (time[0] + k/fs)| <= 1e-6/fs + 8 eps max(|ideal|, 1)."""
    eps = np.finfo(np.float64).eps
    for k, t in enumerate(tt):
        ideal = tt[0] + k / fs
        if not math.isfinite(t) or abs(t - ideal) > 1e-6 / fs + 8 * eps * max(abs(ideal), 1.0):
            return False
    return True


@pytest.mark.parametrize("t0", [0.0, 3.0, 1.0e5, 4.0e7])
def test_time_tolerance_at_its_edge_as_the_rule_says(t0):
    """Times off by just under / just over the per-row tolerance, at times where 8 eps |t| is below and
    above the 1e-6/fs part: unpack_chunk accepts exactly the chunks the row-by-row rule accepts (its few
    array operations are a sufficient test; the exact one decides the rest)."""
    n = 90
    eps = np.finfo(np.float64).eps
    for k_bad in (1, 45, 89):
        for factor in (0.25, 0.9, 0.999, 1.001, 1.5, 4.0):
            d = pack_chunk(make_vib(first=7, n=n, t0=t0))
            table = np.frombuffer(d["data"], dtype=np.float64).reshape(n, -1).copy()
            ideal = table[0, 1] + k_bad / FS
            tol = 1e-6 / FS + 8 * eps * max(abs(ideal), 1.0)
            table[k_bad, 1] = ideal + factor * tol
            d["data"] = table.ravel().tolist()
            expect_ok = _times_ok_by_the_rule(table[:, 1], FS)
            if expect_ok:
                got = unpack_chunk(d)
                assert got.first_index == 7 and got.t0 == table[0, 1]
            else:
                with pytest.raises(MessageError) as e:
                    unpack_chunk(d)
                assert e.value.field == f"data[{k_bad * table.shape[1] + 1}] (time of row {k_bad})"


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_raises_message_error_naming_field(case):
    mutate, field = BAD[case]
    with pytest.raises(MessageError) as e:
        unpack_chunk(_mut(mutate))
    assert isinstance(e.value, ValueError)
    assert e.value.field == field, str(e.value)
    text = str(e.value)
    assert text.startswith(field) and "allowed:" in text and "got" in text


#: the malformed cases a Float64MultiArray's CDR bytes can carry (every field present, sizes unsigned, data floats)
CDR_BAD = sorted(k for k in BAD if k not in {
    "no layout", "no dim", "no data", "dim0 label missing", "label not str", "dim0 size negative",
    "dim0 size float", "data not numeric", "data bytes"})


@pytest.mark.parametrize("case", CDR_BAD)
def test_malformed_cdr_bytes_name_the_same_field(case):
    """chunk_from_cdr reads the fields straight from the bytes (not through a message object): each malformed
    message, serialized by mcap_ros2's encoder, is refused naming the field unpack_chunk names."""
    from mcap_ros2._dynamic import serialize_dynamic
    enc = serialize_dynamic(MSG_TYPE, msg_defs.full_text(MSG_TYPE))[MSG_TYPE]
    mutate, field = BAD[case]
    d = _mut(mutate)
    d["data"] = [float(v) for v in d["data"]]
    with pytest.raises(MessageError) as e:
        chunk_from_cdr(enc(d))
    assert e.value.field == field, str(e.value)


def test_unknown_version_message_names_both():
    with pytest.raises(MessageError) as e:
        unpack_chunk(_mut(_dim(0, "label", "sample;v=7;fs=5270.4")))
    assert "v=7" in str(e.value) and "v=1" in str(e.value)


def test_truncated_cdr_raises_message_error():
    b = chunk_to_cdr(make_vib(n=10))
    for cut in (0, 3, 10, 60, len(b) - 1):
        with pytest.raises(MessageError) as e:
            chunk_from_cdr(b[:cut])
        assert e.value.field.startswith("cdr")
    with pytest.raises(MessageError):
        decode_float64_multiarray_cdr(b"\x07\x07\x00\x00" + b[4:])


@pytest.mark.parametrize("kwargs,field", [
    (dict(channels=()), "Chunk.channels"),
    (dict(channels=("time",)), "Chunk.channels"),
    (dict(channels=("a b",)), "Chunk.channels"),
    (dict(channels=("a", "a")), "Chunk.channels"),
    (dict(units=("m", "m")), "Chunk.units"),
    (dict(units=("m[",)), "Chunk.units"),
    (dict(fs=0.0), "Chunk.fs"),
    (dict(fs=float("nan")), "Chunk.fs"),
    (dict(first_index=-1), "Chunk.first_index"),
    (dict(first_index=1.5), "Chunk.first_index"),
    (dict(t0=float("inf")), "Chunk.t0"),
    (dict(data=np.zeros((3, 2))), "Chunk.data"),
    (dict(data=np.zeros((0, 1))), "Chunk.data"),
    (dict(meta={"fs": "1"}), "Chunk.meta"),
    (dict(meta={"k": "a;b"}), "Chunk.meta"),
])
def test_bad_chunk_construction(kwargs, field):
    base = dict(channels=("a",), units=("m",), fs=100.0, first_index=0, t0=0.0, data=np.zeros((3, 1)))
    base.update(kwargs)
    if "channels" in kwargs and "units" not in kwargs:
        base["units"] = ("m",) * len(kwargs["channels"])
        base["data"] = np.zeros((3, max(1, len(kwargs["channels"]))))
    with pytest.raises(MessageError) as e:
        Chunk(**base)
    assert e.value.field == field


def test_parse_channel_label():
    assert parse_channel_label("channel;sample_index[1],time[s],x[m/s^2]") == (("x",), ("m/s^2",))


# --------------------------------------------------------------------------- StreamChecker

def _feed(chunks):
    chk = StreamChecker()
    evs = [e for c in chunks for e in chk.feed(c)]
    return chk, evs


def test_checker_clean_stream():
    chk, evs = _feed([make_vib(first=k * 90) for k in range(20)])
    assert evs == [] and chk.report()["ok"] and chk.report()["samples"] == 1800
    assert chk.report()["last_index"] == 1799


def test_checker_gap():
    chunks = [make_vib(first=k * 90) for k in range(10)]
    del chunks[4]
    chk, evs = _feed(chunks)
    assert [(e.kind, e.first_index, e.count) for e in evs] == [("gap", 360, 90)]
    r = chk.report()
    assert not r["ok"] and r["gaps"] == 1 and r["missing"] == [[360, 90]] and r["missing_samples"] == 90


def test_checker_duplicate():
    chunks = [make_vib(first=k * 90) for k in range(5)]
    chk, evs = _feed(chunks[:3] + [chunks[2]] + chunks[3:])
    assert [(e.kind, e.first_index, e.count) for e in evs] == [("duplicate", 180, 90)]
    assert chk.report()["duplicate_samples"] == 90 and chk.report()["missing_samples"] == 0


def test_checker_reordering():
    chunks = [make_vib(first=k * 90) for k in range(6)]
    order = chunks[:2] + [chunks[3], chunks[2]] + chunks[4:]
    chk, evs = _feed(order)
    assert [(e.kind, e.first_index, e.count) for e in evs] == [("gap", 180, 90), ("out_of_order", 180, 90)]
    r = chk.report()
    assert r["missing"] == [] and r["out_of_order_samples"] == 90 and not r["ok"]


def test_checker_partial_overlap():
    a = make_vib(first=0, n=90)
    b = make_vib(first=45, n=90)          # 45 old + 45 new samples
    chk, evs = _feed([a, b])
    assert [(e.kind, e.first_index, e.count) for e in evs] == [("duplicate", 45, 45)]
    assert chk.next_index == 135


def test_checker_fs_change_and_channels_change():
    a = make_vib(first=0, n=90)
    b = make_vib(first=90, n=90, fs=6000.0, t0=90 / FS)
    c = make_gt(first=180)
    chk, evs = _feed([a, b, c])
    kinds = [e.kind for e in evs]
    assert kinds == ["fs_changed", "fs_changed", "channels_changed"]
    assert "5270.4 -> 6000.0" in evs[0].detail
    assert chk.report()["fs_changes"] == 2
