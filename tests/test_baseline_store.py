"""A stored per-machine baseline: written by ``rotor-hht analyze --save-baseline``, read by ``--baseline``,
the ``--config`` file's and the node's ``baseline_file``. A window is compared with it from the first; the
change is the closed form RMS((z - m) / max(s, SIGMA_MIN)); bad files are one error naming the field."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hht_monitor_node.baseline import SIGMA_MIN, Baseline, load_baseline, save_baseline
from hht_monitor_node.detector import Detector, DetectorConfig
from hht_monitor_node.features import window_features
from hht_monitor_node.params import detector_config_from
from rotor_hht.cli import main

ROOT = Path(__file__).resolve().parents[1]
FS, F_ROT, N = 5270.4, 14.64, 1440


def _lateral_window(seed: int, a2: float = 0.0):
    """A forward 1X orbit (+ an optional forward 2X of amplitude a2) with a little noise, one sample per degree."""
    th = np.deg2rad(np.arange(N, dtype=float))
    rng = np.random.default_rng(seed)
    y = 1e-5 * np.cos(th) + a2 * np.cos(2 * th) + 3e-8 * rng.standard_normal(N)
    z = 1e-5 * np.sin(th) + a2 * np.sin(2 * th) + 3e-8 * rng.standard_normal(N)
    return window_features(y, z, None, FS, F_ROT)


def test_a_stored_baseline_gives_the_closed_form_change_from_the_first_window():
    cfg = DetectorConfig()
    f = _lateral_window(1)
    nm = cfg.novelty["lateral"]
    z = nm.z(f)
    mean = z.copy()
    mean[0] += 2.0 * 0.5                     # feature 0 moved by 2 of its std (0.5)
    std = np.full(z.size, 0.1)               # below SIGMA_MIN: the floor applies to the others
    std[0] = 0.5
    stored = {"mode": "lateral", "features": list(nm.features), "windows": 8,
              "mean": [float(x) for x in mean], "std": [float(x) for x in std]}
    d = Detector(DetectorConfig(baseline=stored)).update(f)
    assert d.baseline["state"] == "ready" and d.baseline["source"] == "stored"
    assert d.baseline["change"] == pytest.approx(math.sqrt(4.0 / z.size), abs=1e-3)   # one feature 2 std off
    assert d.baseline["largest"] == nm.features[0] and d.baseline["largest_change"] == pytest.approx(-2.0, abs=0.01)
    stored["mean"][1] += 3 * SIGMA_MIN                                                    # 3 floors off
    d = Detector(DetectorConfig(baseline=stored)).update(f)
    assert d.baseline["change"] == pytest.approx(math.sqrt((4.0 + 9.0) / z.size), abs=1e-3)


def test_save_then_load_is_the_baseline_and_a_learning_detector_agrees_after_learning(tmp_path):
    learn = Detector(DetectorConfig(baseline_windows=4))
    for s in range(4):
        learn.update(_lateral_window(s))
    path = save_baseline(learn.baseline, tmp_path / "b.json")
    data = json.loads(path.read_text())
    assert data["mode"] == "lateral" and data["windows"] == 4 and len(data["mean"]) == len(data["features"])
    assert not list(tmp_path.glob(".*tmp"))                              # nothing left of the temporary file
    stored = Detector(detector_config_from({"baseline_file": str(path)}))
    f = _lateral_window(10, a2=3e-6)                                      # a 2X appears
    a, b = learn.update(f).baseline, stored.update(f).baseline
    assert a["source"] == "learned" and b["source"] == "stored"
    assert b["change"] == pytest.approx(a["change"], rel=1e-4) and b["largest"] == a["largest"]
    assert b["change"] > 3.0                                              # far beyond the baseline's scatter (~1)


@pytest.mark.parametrize("content, needle", [
    ("not json", "JSONDecodeError"),
    ("[1, 2]", "a mapping with mode, features, mean and std"),
    ('{"mode": "lateral", "features": ["a"], "mean": [0.0, 1.0], "std": [1.0]}', "baseline.mean/std"),
    ('{"mode": "lateral", "features": ["a"], "mean": [NaN], "std": [1.0]}', "baseline.mean/std"),
    ('{"mode": "lateral", "features": ["a"], "mean": [0.0], "std": [1.0], "windows": 0}', "baseline.windows"),
])
def test_a_bad_baseline_file_is_one_error_naming_it(tmp_path, content, needle):
    p = tmp_path / "b.json"
    p.write_text(content)
    with pytest.raises(ValueError, match="baseline_file") as exc:
        load_baseline(p)
    assert needle in str(exc.value)
    with pytest.raises(ValueError, match="baseline_file"):
        load_baseline(tmp_path / "missing.json")


def test_a_baseline_of_other_features_is_refused():
    nm = DetectorConfig().novelty["lateral"]
    other = {"mode": "lateral", "features": list(nm.features[:-1]), "mean": [0.0] * (len(nm.features) - 1),
             "std": [1.0] * (len(nm.features) - 1)}
    with pytest.raises(ValueError, match="baseline.features"):
        DetectorConfig(baseline=other)
    with pytest.raises(ValueError, match="baseline.mode"):
        DetectorConfig(baseline={**other, "mode": "sideways"})
    Baseline.from_dict({**other, "features": list(nm.features), "mean": [0.0] * len(nm.features),
                        "std": [1.0] * len(nm.features)})


def test_analyze_saves_a_baseline_and_starts_another_run_from_it(tmp_path, capsys):
    b = tmp_path / "healthy.json"
    assert main(["analyze", str(ROOT / "bags" / "paper_healthy.mcap"), "--out-dir", str(tmp_path / "h"), "--json",
                 "--no-figures", "--no-summary", "--save-baseline", str(b)]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["baseline"]["state"] == "ready" and rep["baseline"]["source"] == "learned"
    assert json.loads(b.read_text())["mean"] == rep["baseline"]["mean"]
    for bag, far in (("paper_healthy.mcap", False), ("paper_crack.mcap", True)):
        assert main(["analyze", str(ROOT / "bags" / bag), "--out-dir", str(tmp_path / bag), "--json", "--no-figures",
                     "--no-summary", "--baseline", str(b)]) == 0
        rep = json.loads(capsys.readouterr().out)
        base = [w["baseline"] for w in rep["windows"]]
        assert base and all(x["state"] == "ready" and x["source"] == "stored" for x in base)   # from window 0
        change = float(np.median([x["change"] for x in base]))
        assert (change > 5.0) if far else (change < 2.0), (bag, change)
    cfg = tmp_path / "mon.yaml"                                # the same through --config's baseline_file
    cfg.write_text(f"baseline_file: {b}\n")
    assert main(["analyze", str(ROOT / "bags" / "paper_crack.mcap"), "--out-dir", str(tmp_path / "c"), "--json",
                 "--no-figures", "--no-summary", "--config", str(cfg)]) == 0
    assert json.loads(capsys.readouterr().out)["windows"][0]["baseline"]["source"] == "stored"


def _fails(argv, capsys, *needles):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, err
    for n in needles:
        assert n in err, (n, err)


def test_baseline_options_bad_input(tmp_path, capsys):
    bag = str(ROOT / "bags" / "paper_healthy.mcap")
    _fails(["analyze", bag, "--out-dir", str(tmp_path / "a"), "--baseline", str(tmp_path / "none.json")], capsys,
           "--baseline", "none.json")
    _fails(["analyze", bag, "--out-dir", str(tmp_path / "a"), "--save-baseline", str(tmp_path / "b.txt")], capsys,
           "--save-baseline", ".json")
    _fails(["analyze", str(ROOT / "bags"), "--out-dir", str(tmp_path / "a"), "--save-baseline",
            str(tmp_path / "b.json")], capsys, "--save-baseline", "one recording")
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(f"baseline_file: {tmp_path / 'none.json'}\n")
    _fails(["analyze", bag, "--out-dir", str(tmp_path / "a"), "--config", str(cfg)], capsys, "baseline_file")
    # fewer decided windows than the baseline needs: no file, one error
    few = tmp_path / "few.yaml"
    few.write_text("detector:\n  baseline_windows: 1000\n")
    _fails(["analyze", bag, "--out-dir", str(tmp_path / "f"), "--no-figures", "--config", str(few),
            "--save-baseline", str(tmp_path / "few.json")], capsys, "--save-baseline", "learning")
    assert not (tmp_path / "few.json").exists()


# --------------------------------------------------------------------------- the node (ROS 2, private netns)

@pytest.mark.ros
def test_the_node_starts_from_a_stored_baseline_and_refuses_a_bad_one(tmp_path, capsys):
    from ros_harness import run_scenario
    good, bad = tmp_path / "healthy.json", tmp_path / "bad.json"
    assert main(["analyze", str(ROOT / "bags" / "paper_healthy.mcap"), "--out-dir", str(tmp_path / "h"),
                 "--no-figures", "--no-summary", "--save-baseline", str(good)]) == 0
    capsys.readouterr()
    bad.write_text('{"mode": "lateral"}')
    r = run_scenario("baseline", good, bad, timeout=240)
    assert r["bad_rc"] == 2 and "baseline_file" in r["bad_err"] and "Traceback" not in r["bad_err"], r["bad_err"]
    assert r["alive"] and r["rc"] == 0, r["_stderr"][-3000:]
    assert [f["window"] for f in r["faults"]] == [0, 1]
    for f in r["faults"]:                     # compared with the stored baseline from the first window
        b = f["baseline"]
        assert f["mode"] == "lateral" and b["state"] == "ready" and b["source"] == "stored", f
        assert isinstance(b["change"], float) and math.isfinite(b["change"]), f
    assert r["diag"]["baseline_change"] not in ("off", "none") and float(r["diag"]["baseline_change"]) >= 0
