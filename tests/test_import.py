"""rotor-hht import: CSV and WAV recordings to MCAP; the round trip gives the original's decisions."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from msgs_util.importers import ImportError_, ImportSpec, keyphasor_angle, read_csv, read_wav, write_mcap


@pytest.fixture(scope="module")
def original():
    """Paper crack_rub as recorded in bags/ (the same bits on any machine as a
    recording), 3 windows at 30 dB, starting 10 samples before a revolution (the keyphasor's first pulse),
    and the monitor's decisions on it."""
    from _sim import recorded_arrays

    from hht_monitor_node.pipeline import run_arrays
    from rotor_hht.studies.space_cases import noisy_channels
    arrays, fs = recorded_arrays("crack_rub", 14)
    a = {k: np.asarray(arrays[k])[350:] for k in ("shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad")}
    a["shaft_angle_deg"] = a["shaft_angle_deg"] - 360.0
    a.update(noisy_channels(a, 30.0, np.random.default_rng(3)))
    results, _ = run_arrays(a, fs)
    assert len(results) == 3
    return a, fs, [(r.index, r.window_decision, r.decision) for r in results], results


def _decisions(path):
    from hht_monitor_node.offline import run_mcap
    run = run_mcap(path, workers=1)
    return [(r.index, r.window_decision, r.decision) for r in run.results], run.results


def _pulse(angle_deg):
    return (np.mod(angle_deg, 360.0) < 20.0).astype(float) * 5.0      # a 5 V notch 20 degrees wide


def _write_csv(path, header, cols):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in zip(*cols):
            w.writerow([repr(float(v)) for v in row])


def test_keyphasor_angle_of_a_known_speed():
    fs, f = 1000.0, 7.3
    t = np.arange(5000) / fs
    true = 360.0 * f * t + 100.0                      # the notch passes at angle 0 mod 360
    ang, first, last = keyphasor_angle(_pulse(true), fs)
    ref = true[first:last + 1] - 360.0 * np.ceil(true[0] / 360.0)
    # the edge is interpolated between samples: the angle is right to within one sample's rotation
    assert np.max(np.abs(ang - ref)) <= 360.0 * f / fs + 1e-9
    assert ang.size == last - first + 1 and 0 < first < fs / f


def test_csv_with_angle_and_units_gives_the_same_decisions(tmp_path, original):
    a, fs, ref, ref_results = original
    p = tmp_path / "run.csv"
    _write_csv(p, ["y_um", "z_um", "twist_deg", "angle_rad"],
               [a["lateral_y_m"] * 1e6, a["lateral_z_m"] * 1e6, np.rad2deg(a["torsional_rad"]),
                np.deg2rad(a["shaft_angle_deg"])])
    rec = read_csv(p, ImportSpec(lateral_y="y_um", lateral_z="z_um", torsional="twist_deg", shaft_angle="angle_rad",
                                 lateral_unit="um", torsional_unit="deg", angle_unit="rad", sample_rate_hz=fs))
    out = tmp_path / "run.mcap"
    info = write_mcap(rec, out)
    assert info["channels"] == ["shaft_angle", "lateral_y", "lateral_z", "torsional"] and info["samples"] == a[
        "lateral_y_m"].size
    got, res = _decisions(out)
    assert [g[1:] for g in got] == [r[1:] for r in ref]
    for x, y in zip(res, ref_results):
        assert x.scores == pytest.approx(y.scores, abs=0.01)          # EMD sifting amplifies rounding


def test_a_wrapped_angle_column_is_unwrapped(tmp_path, original):
    a, fs, _, _ = original
    p = tmp_path / "w.csv"
    _write_csv(p, ["y", "ang"], [a["lateral_y_m"], np.mod(a["shaft_angle_deg"], 360.0)])
    rec = read_csv(p, ImportSpec(lateral_y="y", shaft_angle="ang", sample_rate_hz=fs))
    d = rec.channels["shaft_angle"] - a["shaft_angle_deg"]
    assert np.allclose(d, d[0], atol=1e-9) and d[0] % 360.0 == pytest.approx(0.0, abs=1e-9)


def test_csv_with_keyphasor_and_time_column(tmp_path, original):
    a, fs, ref, _ = original
    p = tmp_path / "kp.csv"
    t = np.arange(a["lateral_y_m"].size) / fs
    _write_csv(p, ["t", "x", "y", "tor", "kp"], [t, a["lateral_y_m"] * 1e3, a["lateral_z_m"] * 1e3,
                                                 a["torsional_rad"], _pulse(a["shaft_angle_deg"])])
    rec = read_csv(p, ImportSpec(lateral_y="x", lateral_z="y", torsional="tor", keyphasor="kp", time="t",
                                 lateral_unit="mm"))
    # the 10 samples before the first pulse and those after the last are dropped; the angle starts half a
    # sample after the pulse's interpolated edge
    assert rec.dropped >= 10 and rec.channels["shaft_angle"][0] == pytest.approx(0.5, abs=1e-6)
    assert rec.fs == pytest.approx(fs, rel=1e-9)
    got, _ = _decisions(write_mcap(rec, tmp_path / "kp.mcap")["path"])
    assert [g[1:] for g in got] == [r[1:] for r in ref]


@pytest.mark.parametrize("dtype", ["float32", "int16"])
def test_wav_with_keyphasor_gives_the_same_decisions(tmp_path, original, dtype):
    from scipy.io import wavfile
    a, fs, ref, _ = original
    lat_fs = 1.2 * max(np.abs(a["lateral_y_m"]).max(), np.abs(a["lateral_z_m"]).max()) / 25.4e-6     # in mil
    tor_fs = 1.2 * np.abs(a["torsional_rad"]).max()
    x = np.column_stack([a["lateral_y_m"] / 25.4e-6 / lat_fs, a["lateral_z_m"] / 25.4e-6 / lat_fs,
                         a["torsional_rad"] / tor_fs, _pulse(a["shaft_angle_deg"]) / 5.0 * 0.9])
    x = x.astype(np.float32) if dtype == "float32" else np.round(x * 32767).astype(np.int16)
    p = tmp_path / f"run_{dtype}.wav"
    wavfile.write(p, int(round(fs)) if abs(fs - round(fs)) < 1e-9 else int(fs), x)
    rate = wavfile.read(p)[0]
    rec = read_wav(p, ImportSpec(lateral_y="0", lateral_z="1", torsional="2", keyphasor="3", lateral_unit="mil",
                                 lateral_scale=lat_fs, torsional_scale=tor_fs))
    assert rec.fs == rate
    got, _ = _decisions(write_mcap(rec, tmp_path / f"run_{dtype}.mcap")["path"])
    # the WAV header holds an integer rate (5270 Hz for 5270.4 Hz): the decisions do not depend on it
    assert [g[2] for g in got] == [r[2] for r in ref]                  # the held decisions
    assert [g[1:] for g in got] == [r[1:] for r in ref]


def test_lateral_only_import(tmp_path, original):
    a, fs, _, _ = original
    p = tmp_path / "lat.csv"
    _write_csv(p, ["x", "kp"], [a["lateral_y_m"], _pulse(a["shaft_angle_deg"])])
    rec = read_csv(p, ImportSpec(lateral_y="x", keyphasor="kp", sample_rate_hz=fs))
    assert set(rec.channels) == {"shaft_angle", "lateral_y"}
    got, res = _decisions(write_mcap(rec, tmp_path / "lat.mcap")["path"])
    assert len(got) == 3 and all(r.mode == "one_probe" for r in res)


def test_clear_errors(tmp_path, original):
    a, fs, _, _ = original
    p = tmp_path / "e.csv"
    _write_csv(p, ["x", "kp", "t"], [a["lateral_y_m"][:2000], _pulse(a["shaft_angle_deg"][:2000]),
                                    np.arange(2000) / fs])
    with pytest.raises(ImportError_, match=r"lateral_y = 'nope' is invalid: allowed a column of e.csv: it has x, kp, t"):
        read_csv(p, ImportSpec(lateral_y="nope", keyphasor="kp", sample_rate_hz=fs))
    with pytest.raises(ImportError_, match=r"lateral_unit = 'inch' is invalid: allowed m, mm, um, mil"):
        ImportSpec(lateral_y="x", keyphasor="kp", lateral_unit="inch")
    with pytest.raises(ImportError_, match=r"sample_rate_hz = 1000.0 is invalid: allowed the rate of the time column"):
        read_csv(p, ImportSpec(lateral_y="x", keyphasor="kp", time="t", sample_rate_hz=1000.0))
    with pytest.raises(ImportError_, match=r"sample_rate_hz = 50.0 is invalid: allowed a rate with at least 8 samples"):
        read_csv(_every(tmp_path, a, 60), ImportSpec(lateral_y="x", keyphasor="kp", sample_rate_hz=50.0))
    with pytest.raises(ImportError_, match=r"sample_rate_hz = None is invalid: allowed a sample rate in Hz or a time"):
        read_csv(p, ImportSpec(lateral_y="x", keyphasor="kp"))
    with pytest.raises(ImportError_, match=r"shaft_angle / keyphasor"):
        ImportSpec(lateral_y="x")


def _every(tmp_path, a, k):
    """Every k-th sample: 360 / k samples per revolution."""
    p = tmp_path / "coarse.csv"
    _write_csv(p, ["x", "kp"], [a["lateral_y_m"][::k], (np.mod(a["shaft_angle_deg"][::k], 360.0) < 90.0) * 1.0])
    return p


def test_non_uniform_time_is_refused(tmp_path):
    p = tmp_path / "t.csv"
    t = np.arange(400) / 1000.0
    t[200:] += 0.0005
    _write_csv(p, ["t", "x", "a"], [t, np.sin(t), np.mod(360 * 10 * t, 360)])
    with pytest.raises(ImportError_, match=r"time = 'step .* at row 200 .*uniform sampling"):
        read_csv(p, ImportSpec(lateral_y="x", shaft_angle="a", time="t"))


def test_cli_import(tmp_path, original, capsys):
    from msgs_util.mcap_read import load_stream
    from rotor_hht.cli import main
    a, fs, _, _ = original
    p = tmp_path / "c.csv"
    _write_csv(p, ["y", "z", "kp"], [a["lateral_y_m"] * 1e6, a["lateral_z_m"] * 1e6, _pulse(a["shaft_angle_deg"])])
    out = tmp_path / "c.mcap"
    assert main(["import", str(p), "--out", str(out), "--lateral-y", "y", "--lateral-z", "z", "--keyphasor", "kp",
                 "--lateral-unit", "um", "--sample-rate", repr(fs), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    # the recording starts 10 samples (degrees) before the first of 13 pulses and ends 359 after the last: the
    # samples kept are 10..4329 of 4690, the 12 whole revolutions from the first pulse to the last
    n = a["lateral_y_m"].size
    assert n == 14 * 360 - 350
    assert info["channels"] == ["shaft_angle", "lateral_y", "lateral_z"]
    assert info["samples"] == 12 * 360 and info["dropped_samples"] == n - 12 * 360 == 370
    s = load_stream(out)
    d = s["data"]
    assert s["units"]["lateral_y"] == s["units"]["lateral_z"] == "m" and s["fs"] == pytest.approx(fs, rel=1e-12)
    np.testing.assert_array_equal(d["sample_index"], np.arange(12 * 360))
    # the original samples, um in the file -> m in the recording
    np.testing.assert_allclose(d["lateral_y"], a["lateral_y_m"][10:4330], rtol=1e-14, atol=0)
    np.testing.assert_allclose(d["lateral_z"], a["lateral_z_m"][10:4330], rtol=1e-14, atol=0)
    # the pulse's edge lies half a sample before sample 10 (0 V -> 5 V, mid level 2.5 V): the angle starts at
    # 0.5 deg there and advances one degree a sample; the time counts from the first sample of the file
    np.testing.assert_allclose(d["shaft_angle"], 0.5 + np.arange(12 * 360), rtol=0, atol=1e-9)
    np.testing.assert_allclose(d["time"], (10 + np.arange(12 * 360)) / fs, rtol=1e-12)
    assert main(["import", str(p), "--out", str(out), "--lateral-y", "missing", "--keyphasor", "kp",
                 "--sample-rate", "5000"]) == 2
    assert "lateral_y = 'missing' is invalid" in capsys.readouterr().err


# --------------------------------------------------------------------------- probe geometry (msgs_util.probes)

def _at_probes(a, angles, rotation):
    """What probes at ``angles`` (deg from vertical up, clockwise seen from the drive end) read of the
    rotor-frame motion (lateral_y up, lateral_z 90 deg in the direction of rotation)."""
    import math
    up, right = a["lateral_y_m"], a["lateral_z_m"] * (1.0 if rotation == "cw" else -1.0)
    return [up * math.cos(math.radians(x)) + right * math.sin(math.radians(x)) for x in angles]


def test_probe_geometry_import_mcap_analyze_round_trip(tmp_path, original, capsys):
    """A plant with its probes 45 deg right and left of vertical, the shaft turning ccw: imported with its
    geometry, the analysis reads it from the MCAP and gives the decisions of the rotor-frame original;
    imported without, the analysis says it assumed the simulator's frame."""
    from msgs_util.probes import DEFAULT_NOTE
    from rotor_hht.cli import main
    a, fs, ref, ref_results = original
    p1, p2 = _at_probes(a, (45.0, -45.0), "ccw")
    p = tmp_path / "plant.csv"
    _write_csv(p, ["x_um", "y_um", "twist", "angle"], [p1 * 1e6, p2 * 1e6, a["torsional_rad"], a["shaft_angle_deg"]])
    base = ["import", str(p), "--lateral-y", "x_um", "--lateral-z", "y_um", "--torsional", "twist", "--angle", "angle",
            "--lateral-unit", "um", "--sample-rate", repr(fs)]
    out = tmp_path / "plant.mcap"
    assert main(base + ["--out", str(out), "--probe-angles", "45,-45", "--rotation", "ccw", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["probes"] == {"probe_angles_deg": [45.0, -45.0], "rotation": "ccw", "default": False}
    assert main(["analyze", str(out), "--out-dir", str(tmp_path / "a"), "--json", "--no-figures",
                 "--workers", "1"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["probes"]["source"] == "recording" and rep["probes"]["probe_angles_deg"] == [45.0, -45.0]
    assert rep["probes"]["rotation"] == "ccw" and rep["probes"]["default"] is False
    assert [(w["index"], w["window_decision"], w["decision"]) for w in rep["windows"]] == ref
    for w, r in zip(rep["windows"], ref_results):
        assert w["scores"] == pytest.approx(r.scores, abs=0.01)
        assert w["probes"] == info["probes"]                         # the window's own record, as in the fault JSON
    saved = json.loads((tmp_path / "a" / "analysis.json").read_text())
    assert saved["probes"]["note"] == "probe geometry: from the recording (probes at 45, -45 deg, rotation ccw)"
    # the same file, the geometry overridden on the command line: used, and said so
    assert main(["analyze", str(out), "--out-dir", str(tmp_path / "b"), "--json", "--no-figures", "--no-summary",
                 "--workers", "1", "--probe-angles=-45,45", "--rotation", "cw"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["probes"]["source"] == "option" and rep["probes"]["probe_angles_deg"] == [-45.0, 45.0]
    assert rep["probes"]["recorded"]["rotation"] == "ccw"
    # without a geometry: nothing in the recording, the simulator's default assumed, and the report says so
    bare = tmp_path / "bare.mcap"
    assert main(base + ["--out", str(bare)]) == 0
    assert "no probe geometry given" in capsys.readouterr().out
    assert main(["analyze", str(bare), "--out-dir", str(tmp_path / "c"), "--no-figures", "--no-summary",
                 "--workers", "1"]) == 0
    text = capsys.readouterr().out
    assert DEFAULT_NOTE in text
    saved = json.loads((tmp_path / "c" / "analysis.json").read_text())
    assert saved["probes"]["source"] == "default" and saved["probes"]["default"] is True
    assert saved["probes"]["probe_angles_deg"] == [0.0, 90.0] and saved["probes"]["rotation"] == "cw"
    # read in the simulator's frame the mirrored 45-degree probes whirl backward at 1X
    assert all(w["features"]["lat_1x_backward"] > 0.5 for w in saved["windows"])


def test_one_probe_import_records_its_angle(tmp_path, original):
    from hht_monitor_node.recordings import recording_probes
    from msgs_util.probes import ProbeGeometry
    from rotor_hht.cli import main
    a, fs, _, _ = original
    p = tmp_path / "one.csv"
    _write_csv(p, ["x", "angle"], [_at_probes(a, (30.0,), "cw")[0], a["shaft_angle_deg"]])
    out = tmp_path / "one.mcap"
    assert main(["import", str(p), "--out", str(out), "--lateral-y", "x", "--angle", "angle", "--sample-rate",
                 repr(fs), "--probe-angles", "30", "--rotation", "ccw"]) == 0
    assert recording_probes(out) == ProbeGeometry((30.0,), "ccw")
    with pytest.raises(ImportError_, match="probe_angles_deg"):
        ImportSpec(lateral_y="x", shaft_angle="a", probes=ProbeGeometry((30.0, 120.0)))


@pytest.mark.parametrize("extra, message", [
    (["--probe-angles", "45"], "--probe-angles = '45' is invalid: allowed 2 angle(s), one per lateral probe"),
    (["--probe-angles", "0,5"], "--probe-angles = '0,5' is invalid: allowed one or two finite probe angles"),
    (["--probe-angles", "0,180"], "--probe-angles = '0,180' is invalid"),
    (["--probe-angles", "45,x"], "--probe-angles = '45,x' is invalid: allowed A1 or A1,A2"),
    (["--probe-angles", "1,2,3"], "--probe-angles = '1,2,3' is invalid"),
    (["--rotation", "left"], "--rotation = 'left' is invalid: allowed one of 'cw', 'ccw'"),
])
def test_cli_probe_errors(tmp_path, original, capsys, extra, message):
    from rotor_hht.cli import main
    a, fs, _, _ = original
    p = tmp_path / "e.csv"
    _write_csv(p, ["y", "z", "angle"], [a["lateral_y_m"][:800], a["lateral_z_m"][:800], a["shaft_angle_deg"][:800]])
    out = tmp_path / "e.mcap"
    assert main(["import", str(p), "--out", str(out), "--lateral-y", "y", "--lateral-z", "z", "--angle", "angle",
                 "--sample-rate", repr(fs), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rotor-hht: error: ") and message in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("extra, message", [
    (["--rotation", "up"], "--rotation = 'up' is invalid"),
    (["--probe-angles=10,15"], "--probe-angles = '10,15' is invalid"),
])
def test_cli_analyze_probe_errors(tmp_path, capsys, extra, message):
    from pathlib import Path

    from rotor_hht.cli import main
    bag = Path(__file__).resolve().parents[1] / "bags" / "paper_healthy.mcap"
    assert main(["analyze", str(bag), "--out-dir", str(tmp_path / "x"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rotor-hht: error: ") and message in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()                 # refused before anything is written
