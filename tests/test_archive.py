"""``rotor-hht analyze DIR|GLOB``: an archive of recordings through the monitor on the study engine
(rotor_hht/studies/archive.py). Known answers: the reference bags read their case in all 12 windows
(bags/README.md), so the table must hold 12 rows per bag with that decision; a file that is no recording
is one error row, never a crash; a second run analyses nothing and gives the same table; the Dask engine
gives the serial run's rows."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BAGS = ROOT / "bags"


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rotor_hht.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    src = tmp_path_factory.mktemp("plant")
    shutil.copy(BAGS / "paper_healthy.mcap", src / "m1_healthy.mcap")
    (src / "unit2").mkdir()
    shutil.copy(BAGS / "paper_rub.mcap", src / "unit2" / "m2_rub.mcap")
    (src / "unit2" / "m2_rub.results.mcap").write_bytes(b"an output of analyze, not a recording")
    (src / "broken.mcap").write_bytes(b"junk")
    return src


def _table(out):
    import pyarrow.parquet as pq
    return pq.read_table(out / "table.parquet").to_pylist()


def test_a_folder_is_analysed_file_by_file_and_window_by_window(archive, tmp_path):
    out = tmp_path / "out"
    r = _cli("analyze", archive, "--out-dir", out, "--workers", "0")
    assert r.returncode == 1, r.stderr            # one file could not be analysed: said, not hidden
    rows = _table(out)
    by = {}
    for x in rows:
        by.setdefault(x["file"], []).append(x)
    assert set(by) == {"m1_healthy.mcap", "m2_rub.mcap", "broken.mcap"}      # *.results.mcap left out
    for name, case in (("m1_healthy.mcap", "healthy"), ("m2_rub.mcap", "rub")):
        w = by[name]
        assert [x["window"] for x in w] == list(range(12))
        assert [x["first_index"] for x in w] == [1440 * k for k in range(12)]
        assert {x["decision"] for x in w} == {x["window_decision"] for x in w} == {case}
        assert all(x["error"] is None and x["zone"] == "A" for x in w)
        assert all(0.0 <= x["score_crack"] <= 1.0 and 0.0 <= x["score_rub"] <= 1.0 for x in w)
        # the healthy rotor's unbalance orbit: 1X of 1.087 um in both probes (docs/model.md)
        if case == "healthy":
            assert all(x["lateral_y_1X"] == pytest.approx(1.087e-6, rel=2e-3) for x in w)
    (bad,) = by["broken.mcap"]
    assert bad["window"] == -1 and "not an MCAP file" in bad["error"]
    s = json.loads((out / "summary.json").read_text())
    assert (s["files"], s["files_failed"], s["windows"]) == (3, 1, 24)
    assert s["decisions"] == {"healthy": 12, "rub": 12}
    assert "broken.mcap" in r.stdout and "24 window(s)" in r.stdout

    again = _cli("analyze", archive, "--out-dir", out, "--workers", "0")
    assert "3 from the store, 0 to analyse" in again.stdout
    assert _table(out) == rows


def test_a_glob_on_a_local_dask_cluster_gives_the_serial_rows(archive, tmp_path):
    serial, dask = tmp_path / "serial", tmp_path / "dask"
    assert _cli("analyze", f"{archive}/**/m*.mcap", "--out-dir", serial, "--workers", "0").returncode == 0
    r = _cli("analyze", f"{archive}/**/m*.mcap", "--out-dir", dask, "--workers", "1")
    assert r.returncode == 0, r.stderr
    key = ("file", "window", "decision", "score_crack", "score_rub", "lateral_y_1X")
    assert [tuple(x[k] for k in key) for x in _table(dask)] == [tuple(x[k] for k in key) for x in _table(serial)]


def test_what_is_an_archive(tmp_path):
    from rotor_hht.studies.archive import archive_files, is_archive
    bag = tmp_path / "rosbag2"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    assert is_archive(str(tmp_path / "*.mcap")) and is_archive(str(tmp_path))
    assert not is_archive(str(bag)) and not is_archive(str(BAGS / "paper_rub.mcap"))
    with pytest.raises(ValueError, match="names at least one recording"):
        archive_files(str(tmp_path / "*.mcap"))
    r = _cli("analyze", str(tmp_path / "none-*.mcap"), "--out-dir", tmp_path / "o")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "at least one recording" in r.stderr


def test_the_monitor_settings_of_a_config_file_are_taken_and_keyed(archive, tmp_path):
    """--config goes to every file, and what the monitor discards is a row with its reason, not a gap:
    2-revolution windows (too short for the detector) give 24 discarded rows per bag, each a 720-sample
    range; the same folder with other settings is refused (exit 2), not mixed."""
    cfg = tmp_path / "monitor.yaml"
    cfg.write_text("/**:\n  ros__parameters:\n    revolutions: 2\n    detector:\n      enter: 0.65\n")
    out = tmp_path / "out"
    r = _cli("analyze", f"{archive}/m1_healthy.mcap*", "--out-dir", out, "--workers", "0", "--config", cfg)
    assert r.returncode == 0, r.stderr
    rows = _table(out)
    assert [x["first_index"] for x in rows] == [720 * k for k in range(24)]
    assert all(x["decision"] is None and x["error"].startswith("discarded: ") for x in rows)
    s = json.loads((out / "summary.json").read_text())
    assert (s["files_failed"], s["windows"], s["discarded"]) == (0, 0, 24)
    again = _cli("analyze", f"{archive}/m1_healthy.mcap*", "--out-dir", out, "--workers", "0")
    assert again.returncode == 2 and "different" in again.stderr and "Traceback" not in again.stderr
