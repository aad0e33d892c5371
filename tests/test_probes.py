"""Probe geometry (msgs_util.probes): the probes' angles and the rotation, the transform to the rotor frame,
and the geometry carried by recordings into the monitor (pipeline, analysis, fault JSON, diagnostics).

Known answers: a probe at angle a (deg from vertical up, clockwise seen from the drive end) reads
p = r_up cos a + r_right sin a; the rotor frame is y = up, z = right for a shaft turning cw (seen
from the drive end), z = left for ccw; a forward orbit there is y + j z = A exp(+j theta).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hht_monitor_node.orders import whirl_components
from msgs_util.probes import DEFAULT_NOTE, METADATA_NAME, ProbeGeometry

BAGS = Path(__file__).resolve().parents[1] / "bags"
THETA = np.deg2rad(np.arange(1440.0))                    # four revolutions, one sample per degree


def _orbit():
    """A forward 1X orbit with a little forward 2X and backward 3X, in the rotor frame (unit amplitude)."""
    q = np.exp(1j * (THETA + 0.3)) + 0.2 * np.exp(2j * THETA) + 0.05 * np.exp(-3j * THETA)
    return q.real.copy(), q.imag.copy()


def _probe_readings(y, z, angles, rotation):
    """What probes at ``angles`` read of the rotor-frame motion (y, z) of a shaft turning ``rotation``:
    the displacement's up and right (seen from the drive end) components along each probe's direction."""
    up, right = y, (z if rotation == "cw" else -z)
    return [up * math.cos(math.radians(a)) + right * math.sin(math.radians(a)) for a in angles]


@pytest.mark.parametrize("angles, rotation", [((45.0, -45.0), "cw"), ((45.0, -45.0), "ccw"), ((0.0, 90.0), "ccw"),
                                              ((-45.0, 45.0), "cw"), ((30.0, 130.0), "ccw"), ((0.0, 270.0), "cw"),
                                              ((10.0, 180.0 - 10.0), "cw")])
def test_a_forward_orbit_measured_by_probes_comes_back(angles, rotation):
    y, z = _orbit()
    p1, p2 = _probe_readings(y, z, angles, rotation)
    gy, gz = ProbeGeometry(angles, rotation).to_rotor_frame(p1, p2)
    np.testing.assert_allclose(gy, y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(gz, z, rtol=0, atol=1e-12)
    fwd, bwd = whirl_components(gy, gz, THETA, (1, 2, 3))
    np.testing.assert_allclose(np.abs(fwd), [1.0, 0.2, 0.0], atol=1e-12)          # forward 1X, 2X
    np.testing.assert_allclose(np.abs(bwd), [0.0, 0.0, 0.05], atol=1e-12)         # backward 3X


def test_a_second_probe_mounted_the_other_way_whirls_forward_with_its_geometry():
    """Simulator-like probes, but the second one on the viewer's left (-90 deg): as recorded the orbit
    whirls backward (a misdiagnosis waiting to happen); with its geometry forward again."""
    y, z = _orbit()
    p1, p2 = _probe_readings(y, z, (0.0, -90.0), "cw")
    np.testing.assert_allclose(p2, -z, atol=1e-15)
    fwd, bwd = whirl_components(p1, p2, THETA, (1,))
    assert abs(bwd[0]) == pytest.approx(1.0, abs=1e-12) and abs(fwd[0]) < 1e-12     # backward as recorded
    gy, gz = ProbeGeometry((0.0, -90.0), "cw").to_rotor_frame(p1, p2)
    fwd, bwd = whirl_components(gy, gz, THETA, (1,))
    assert abs(fwd[0]) == pytest.approx(1.0, abs=1e-12) and abs(bwd[0]) < 1e-12
    np.testing.assert_array_equal(gz, -p2)               # axis-aligned angles: exact, no round-off


def test_the_default_geometry_is_the_identity():
    a, b = np.random.default_rng(0).standard_normal((2, 100))
    g = ProbeGeometry()
    assert g.is_default and g.angles_deg == (0.0, 90.0) and g.rotation == "cw"
    y, z = g.to_rotor_frame(a, b)
    assert y is a and z is b                             # the arrays themselves, untouched
    d = {"lateral_y_m": a, "lateral_z_m": b}
    assert g.to_rotor_frame_dict(d, "lateral_y_m", "lateral_z_m") is d
    assert ProbeGeometry((0.0,)).is_default and not ProbeGeometry((0.0, 90.0), "ccw").is_default


def test_one_probe_stays_a_single_probe():
    a = np.arange(5.0)
    g = ProbeGeometry((45.0,), "ccw")
    y, z = g.to_rotor_frame(a)
    assert y is a and z is None and g.n_probes == 1
    with pytest.raises(ValueError, match="probe_angles_deg"):
        g.to_rotor_frame(a, a)                           # two probes need two angles


def test_the_matrix_and_the_zone_probes_of_45_degree_probes():
    s = math.sqrt(0.5)
    np.testing.assert_allclose(ProbeGeometry((45.0, -45.0)).matrix(), [[s, s], [s, -s]], atol=1e-15)
    np.testing.assert_allclose(ProbeGeometry((45.0, -45.0), "ccw").matrix(), [[s, s], [-s, s]], atol=1e-15)
    assert ProbeGeometry((45.0, -45.0), "ccw").zone_probes() == (("Y", -45.0), ("Z", 45.0))


@pytest.mark.parametrize("angles", [(0.0, 5.0), (0.0, 180.0), (10.0, 185.0), (0.0, 175.0), (30.0, -145.0),
                                    (0.0, 360.0), (0.0, 90.0, 180.0), (), (float("nan"), 90.0), (0.0, 400.0),
                                    ("a", 1.0), (True, 90.0)])
def test_ill_conditioned_or_bad_angles_are_refused_naming_the_field(angles):
    with pytest.raises(ValueError, match=r"^probe_angles_deg = .* is invalid: allowed"):
        ProbeGeometry(angles)


def test_the_separation_limit_and_the_rotation():
    ProbeGeometry((0.0, 10.0))
    ProbeGeometry((0.0, 170.0))
    ProbeGeometry((0.0, -10.0))
    with pytest.raises(ValueError, match=r"^rotation = 'left' is invalid: allowed one of 'cw', 'ccw'"):
        ProbeGeometry((0.0, 90.0), "left")


def test_metadata_and_npz_forms():
    g = ProbeGeometry((45.0, -45.0), "ccw")
    meta = g.to_metadata()
    assert meta["probe_angles_deg"] == "45.0,-45.0" and meta["rotation"] == "ccw" and "drive end" in meta["convention"]
    assert ProbeGeometry.from_metadata(meta) == g
    with pytest.raises(ValueError, match=r"rotor_hht.probes.probe_angles_deg = '45.0,45.0' is invalid"):
        ProbeGeometry.from_metadata({"probe_angles_deg": "45.0,45.0"})
    arr = g.npz_arrays()
    assert arr["probe_angles_deg"].tolist() == [45.0, -45.0] and str(arr["probe_rotation"]) == "ccw"


# --------------------------------------------------------------------------- the simulator's rotation sense

def test_the_simulators_orbit_whirls_forward_in_its_own_frame():
    """The default geometry is the simulator's frame: its healthy unbalance orbit (m e w^2 (cos wt, sin wt) on
    (y, z)) turns y -> z with the shaft angle, forward, with no backward 1X."""
    from hht_monitor_node.orders import shaft_angle_rad
    from hht_monitor_node.recordings import load_mcap
    arrays, _fs, f_rot = load_mcap(BAGS / "paper_healthy.mcap")
    assert f_rot == pytest.approx(14.64, rel=1e-9)                                    # the angle increases
    th = shaft_angle_rad(arrays["shaft_angle_deg"][:1440])
    fwd, bwd = whirl_components(arrays["lateral_y_m"][:1440], arrays["lateral_z_m"][:1440], th, (1,))
    assert abs(fwd[0]) == pytest.approx(1.087e-6, rel=2e-3) and abs(bwd[0]) < 1e-6 * abs(fwd[0])


# --------------------------------------------------------------------------- the monitor

@pytest.fixture(scope="module")
def healthy():
    """Eight revolutions of the recorded healthy case and the pipeline's results on them."""
    from _sim import recorded_arrays

    from hht_monitor_node.pipeline import run_arrays
    a, fs = recorded_arrays("healthy", 8)
    a = {k: a[k] for k in ("time_s", "shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad")}
    results, _ = run_arrays(a, fs)
    assert len(results) == 2
    return a, fs, results


def _as_probes(a, angles, rotation):
    p1, p2 = _probe_readings(a["lateral_y_m"], a["lateral_z_m"], angles, rotation)
    return {**a, "lateral_y_m": p1, "lateral_z_m": p2}


def test_the_pipeline_turns_the_probes_before_the_features(healthy):
    from hht_monitor_node.pipeline import run_arrays
    a, fs, ref = healthy
    p = _as_probes(a, (45.0, -45.0), "cw")
    wrong, _ = run_arrays(p, fs)                                          # the simulator's frame assumed
    right, _ = run_arrays(p, fs, probes=ProbeGeometry((45.0, -45.0), "cw"))
    for r0, rw, rr in zip(ref, wrong, right):
        assert r0.features["lat_1x_backward"] < 1e-9
        assert rw.features["lat_1x_backward"] > 0.99          # the mirrored view whirls backward: |Q-1| >= |Q+1|
        assert rr.features["lat_1x_backward"] < 1e-9 and rr.decision == r0.decision == "healthy"
        assert rr.features["lat_2x_whirl"] == pytest.approx(r0.features["lat_2x_whirl"], rel=1e-6, abs=1e-12)
        assert rr.probes == {"probe_angles_deg": [45.0, -45.0], "rotation": "cw", "default": False}
        assert r0.probes["default"] is True
        # S_pp along each probe: the peak-to-peak of what the probe itself reads
        k = slice(rr.first_index, rr.last_index + 1)
        assert rr.zones["probes"]["Y"]["s_pp_um"] == pytest.approx(np.ptp(p["lateral_y_m"][k]) * 1e6, rel=1e-9)
        assert rr.zones["probes"]["Z"]["s_pp_um"] == pytest.approx(np.ptp(p["lateral_z_m"][k]) * 1e6, rel=1e-9)
        assert rr.zones["probes"]["Z"]["angle_deg"] == -45.0


def test_a_one_probe_geometry_on_two_probes_discards_the_windows_naming_it(healthy):
    from hht_monitor_node.pipeline import run_arrays
    a, fs, _ = healthy
    res, pipe = run_arrays(a, fs, probes=ProbeGeometry((45.0,)))
    assert res == [] and pipe.n_discarded == 2
    assert any("probe_angles_deg" in e.detail for e in pipe.events if e.kind == "error")


def test_fault_json_and_diagnostics_carry_the_geometry(healthy):
    from hht_monitor_node import messages as M
    from hht_monitor_node.pipeline import run_arrays
    a, fs, ref = healthy
    res, _ = run_arrays(_as_probes(a, (45.0, -45.0), "ccw"), fs, probes=ProbeGeometry((45.0, -45.0), "ccw"))
    f = json.loads(M.fault_fields(res[0])["data"])
    assert f["probes"] == {"probe_angles_deg": [45.0, -45.0], "rotation": "ccw", "default": False}
    v = {kv["key"]: kv["value"] for kv in M.window_status(res[0])["values"]}
    assert v["probe_angles_deg"] == "45, -45" and v["rotation"] == "ccw" and v["probe_geometry"] == "given"
    v0 = {kv["key"]: kv["value"] for kv in M.window_status(ref[0])["values"]}
    assert v0["probe_angles_deg"] == "0, 90" and v0["probe_geometry"] == "default (the simulator's frame)"


def test_analyze_arrays_and_npz_carry_the_geometry(tmp_path, healthy):
    from hht_monitor_node.analysis import analyze_arrays
    from hht_monitor_node.recordings import load_recording, recording_probes, resolve_probes
    a, fs, ref = healthy
    g = ProbeGeometry((30.0, 120.0), "ccw")
    path = tmp_path / "plant.npz"
    np.savez(path, **_as_probes(a, g.angles_deg, g.rotation), **g.npz_arrays())
    assert recording_probes(path) == g
    arrays, fs2, f_rot = load_recording(path)
    assert "probe_angles_deg" not in arrays and "probe_rotation" not in arrays
    geom, info = resolve_probes(path)
    assert geom == g and info["source"] == "recording" and info["default"] is False
    rep = analyze_arrays(arrays, fs2, f_rot, figures=False, probes=geom, probes_info=info)
    assert [d["decision"] for d in rep["decisions"]] == [r.decision for r in ref]
    assert rep["probes"]["probe_angles_deg"] == [30.0, 120.0] and rep["probes"]["rotation"] == "ccw"
    # the "vertical" channel of the summary is the rotor frame's: its 1X is the simulator's
    one = [p for p in rep["channels"]["lateral_y_m"]["windows"][0]["fft_orders"] if p["label"] == "1X"][0]
    sim = analyze_arrays(a, fs, f_rot, figures=False)
    one_sim = [p for p in sim["channels"]["lateral_y_m"]["windows"][0]["fft_orders"] if p["label"] == "1X"][0]
    assert one["amplitude"] == pytest.approx(one_sim["amplitude"], rel=1e-9)
    np.savez(tmp_path / "bare.npz", **a)
    geom, info = resolve_probes(tmp_path / "bare.npz")
    assert geom.is_default and info["source"] == "default" and info["note"] == DEFAULT_NOTE
    geom, info = resolve_probes(tmp_path / "bare.npz", None, "ccw")
    assert geom == ProbeGeometry((0.0, 90.0), "ccw") and info["source"] == "option"


def test_mcap_metadata_is_found_before_the_first_message_and_in_a_cut_file(tmp_path):
    from hht_monitor_node.recordings import recording_probes
    from msgs_util.importers import Recording, write_mcap
    n = 2000
    rec = Recording(fs=5270.4, channels={"shaft_angle": np.arange(n, dtype=float), "lateral_y": np.zeros(n),
                                         "lateral_z": np.zeros(n)}, probes=ProbeGeometry((45.0, -45.0), "ccw"))
    path = tmp_path / "r.mcap"
    write_mcap(rec, path, compression="none")
    assert recording_probes(path) == ProbeGeometry((45.0, -45.0), "ccw")
    raw = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(raw[: len(raw) // 2])                 # no summary: the record before the messages is read
    assert recording_probes(cut) == ProbeGeometry((45.0, -45.0), "ccw")
    from msgs_util.mcap_read import scan
    assert METADATA_NAME in scan(path).metadata
    rec.probes = None
    write_mcap(rec, tmp_path / "none.mcap")
    assert recording_probes(tmp_path / "none.mcap") is None
    assert recording_probes(BAGS / "paper_crack.mcap") is None


def test_node_parameters_are_declared_with_the_geometry():
    from hht_monitor_node import params as P
    s = P.SPECS["probe_angles_deg"]
    assert s.default == [0.0, 90.0] and not s.read_only and "drive end" in s.description
    r = P.SPECS["rotation"]
    assert r.default == "cw" and r.choices == ("cw", "ccw") and not r.read_only
    assert "probe_angles_deg" in P.DOUBLE_ARRAYS and P.probes_from({}) == ProbeGeometry()
    assert P.probes_from({"probe_angles_deg": [45.0, -45.0], "rotation": "ccw"}) == ProbeGeometry((45.0, -45.0), "ccw")
    with pytest.raises(ValueError, match="^probe_angles_deg = "):
        P.probes_from({"probe_angles_deg": [0.0, 3.0]})
    with pytest.raises(ValueError, match="^rotation = "):
        P.probes_from({"rotation": "up"})
    assert "probe_angles_deg:" in P.params_yaml() and "rotation: cw" in P.params_yaml()


# --------------------------------------------------------------------------- the node (ROS 2, private netns)

@pytest.fixture(scope="module")
def ros_run():
    from ros_harness import run_scenario
    out = run_scenario("probes", timeout=240)
    assert "RESULT" in out["_stdout"], out["_stderr"][-3000:]
    return out


@pytest.mark.ros
def test_node_probe_parameters_descriptors_and_run_time_changes(ros_run):
    r = ros_run
    assert r["services"] and r["alive"] and r["rc"] == 0, r["_stderr"][-3000:]
    d = r["desc"]
    assert not d["probe_angles_deg"]["read_only"] and "drive end" in d["probe_angles_deg"]["description"]
    assert not d["rotation"]["read_only"] and "ccw" in d["rotation"]["description"]
    assert r["start"] == {"probe_angles_deg": [45.0, -45.0], "rotation": "cw"}, "[45, -45] taken as doubles"
    # windows 0-2 with the probes' geometry: the forward orbit is forward
    assert [f["window"] for f in r["first"]] == [0, 1, 2]
    for f in r["first"]:
        assert f["probes"] == {"probe_angles_deg": [45.0, -45.0], "rotation": "cw", "default": False}
        assert f["backward"] < 0.01
    v = r["first_diag"]
    assert v["probe_angles_deg"] == "45, -45" and v["rotation"] == "cw" and v["probe_geometry"] == "given"
    # bad values refused with the reason, the geometry unchanged
    for key in ("set_parallel", "set_three"):
        ok, reason = r[key]
        assert not ok and "probe_angles_deg" in reason and "parallel" in reason, (key, reason)
    ok, reason = r["set_rotation_bad"]
    assert not ok and "rotation = 'left' is invalid" in reason
    assert not r["set_type"][0]
    assert r["after_bad"] == {"probe_angles_deg": [45.0, -45.0], "rotation": "cw"}
    assert r["set_default"] == [True, ""] and r["set_rotation"][0]
    # windows 3-5 in the simulator's frame: the 45-degree pair is a mirror image, the orbit backward
    assert [f["window"] for f in r["second"]] == [3, 4, 5]
    for f in r["second"]:
        assert f["probes"] == {"probe_angles_deg": [0.0, 90.0], "rotation": "cw", "default": True}
        assert f["backward"] > 0.99                          # |Q-1| >= |Q+1|
    assert r["second_diag"]["probe_geometry"] == "default (the simulator's frame)"
    assert "Traceback" not in r["_stderr"]


@pytest.mark.ros
@pytest.mark.parametrize("ros_args, message", [
    (["-p", "probe_angles_deg:=[0.0, 3.0]"], "probe_angles_deg = [0.0, 3.0] is invalid"),
    (["-p", "probe_angles_deg:=[0.0, 90.0, 180.0]"], "probe_angles_deg"),
    (["-p", "rotation:=left"], "rotation = 'left' is invalid"),
])
def test_node_refuses_a_bad_geometry_at_start_up(ros_args, message):
    import sys

    from ros_harness import run_in_netns
    r = run_in_netns([sys.executable, "-m", "hht_monitor_node.node", "--ros-args", *ros_args], timeout=60)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr
    line = [ln for ln in r.stderr.splitlines() if "hht_monitor_node: error" in ln]
    assert line and message in line[0], r.stderr[-2000:]


def test_the_parallel_offline_path_turns_the_probes_as_the_serial_one(tmp_path):
    """Worker processes compute the windows of the turned channels: the results equal the serial path's."""
    from _sim import recorded_arrays

    from hht_monitor_node.offline import run_mcap
    from msgs_util.importers import Recording, write_mcap
    a, fs = recorded_arrays("crack_rub", 13)
    g = ProbeGeometry((45.0, -45.0), "ccw")
    p1, p2 = _probe_readings(a["lateral_y_m"], a["lateral_z_m"], g.angles_deg, g.rotation)
    path = tmp_path / "p.mcap"
    write_mcap(Recording(fs=fs, channels={"shaft_angle": a["shaft_angle_deg"], "lateral_y": p1, "lateral_z": p2,
                                          "torsional": a["torsional_rad"]}, probes=g), path)
    serial = run_mcap(path, workers=1, probes=g)
    parallel = run_mcap(path, workers=2, probes=g)
    assert len(serial.results) == 3 and parallel.precomputed == 3
    for x, y in zip(serial.results, parallel.results):
        assert x.features == y.features and x.decision == y.decision and x.probes == y.probes == g.as_dict()


def test_an_archive_uses_each_files_geometry_or_the_override(tmp_path):
    """An elliptic 1X orbit (1e-5 m vertical, 3e-6 m horizontal) seen by probes at +45 / -45 deg: with the
    file's geometry the archive's lateral_y 1X is the vertical 1e-5 m; overridden with the simulator's frame
    it is what the +45 deg probe reads, sqrt((1 + 0.09) / 2) x 1e-5 m."""
    import pyarrow.parquet as pq

    from rotor_hht.studies.archive import analyze_archive
    k = np.arange(12 * 360, dtype=np.float64)
    th = np.deg2rad(k)
    rng = np.random.default_rng(5)
    y = 1e-5 * np.cos(th) + 1e-9 * rng.standard_normal(k.size)
    z = 3e-6 * np.sin(th) + 1e-9 * rng.standard_normal(k.size)
    g = ProbeGeometry((45.0, -45.0), "cw")
    p1, p2 = _probe_readings(y, z, g.angles_deg, g.rotation)
    path = tmp_path / "plant" / "ellipse.npz"
    path.parent.mkdir()
    np.savez(path, time_s=k / 5270.4, shaft_angle_deg=k, lateral_y_m=p1, lateral_z_m=p2, **g.npz_arrays())
    for out, kw, expected in ((tmp_path / "own", {}, 1e-5),
                              (tmp_path / "over", {"probe_angles": (0.0, 90.0), "rotation": "cw"},
                               math.sqrt(1.09 / 2) * 1e-5)):
        summary = analyze_archive([path], out, workers=0, progress=False, log=None, **kw)
        assert summary["files_failed"] == 0 and summary["windows"] == 3, summary
        rows = pq.read_table(summary["table"]).to_pylist()
        assert [r["lateral_y_1X"] for r in rows] == pytest.approx([expected] * 3, rel=1e-3)
