"""Every class of bad input to the non-ROS commands: exit 2, one line on stderr naming the option or
file, its value and what is allowed, no traceback, and nothing partial written."""
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from rotor_hht.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _fails(argv, capsys, *needles):
    """Run the CLI; assert exit 2, a single 'error:' line without a traceback, holding every needle."""
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if "warning:" not in ln]
    assert len(lines) == 1 and "error:" in lines[0], err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


@pytest.fixture
def files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bin.yaml").write_bytes(b"\x00\x01\x02\xff binary")
    (tmp_path / "latin1.yaml").write_bytes(b"speed_hz: 14.64 # \xe9\n")
    (tmp_path / "empty.yaml").write_text("# only a comment\n\n")
    (tmp_path / "unknown.yaml").write_text("shaft:\n  bogus_m: 1.0\n")
    (tmp_path / "fast.yaml").write_text("speed_hz: 1000000.0\n")
    (tmp_path / "syntax.yaml").write_text("shaft: [1, 2\n")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    return tmp_path


# ----------------------------------------------------------------------------- configuration files
@pytest.mark.parametrize("argv,needles", [
    (["modal", "--config", "bin.yaml"], ["--config", "bin.yaml", "binary", "allowed"]),
    (["modal", "--config", "latin1.yaml"], ["--config", "latin1.yaml", "UTF-8", "allowed"]),
    (["simulate", "--config", "missing.yaml", "--out", "x.npz"], ["--config", "missing.yaml", "no such file"]),
    (["config", "--config", "adir"], ["--config", "adir", "folder", "allowed a file"]),
    (["config", "--config", "empty.yaml"], ["--config", "empty.yaml", "empty", "allowed"]),
    (["config", "--config", "unknown.yaml"], ["shaft.bogus_m", "allowed"]),
    (["config", "--config", "syntax.yaml"], ["syntax.yaml", "not valid YAML", "line 1"]),
    (["modal", "--config", "list.yaml"], ["[1, 2]", "allowed a mapping"]),
    (["config", "--config", "empty.yaml", "--case", "crack"], ["--case", "crack", "--config", "allowed"]),
    (["figures", "--config", "bin.yaml"], ["--config", "bin.yaml", "binary"]),
    (["bench", "--config", "empty.yaml"], ["--config", "empty.yaml", "empty"]),
    (["analyze", "x.npz", "--config", "unknown.yaml"], ["FILE", "x.npz", "no such file"]),
])
def test_bad_config_file(argv, needles, files, capsys):
    _fails(argv, capsys, *needles)


# ----------------------------------------------------------------------------- numbers out of range
@pytest.mark.parametrize("argv,needles", [
    (["modal", "--speed", "nan"], ["--speed", "'nan'", "allowed a finite number"]),
    (["modal", "--speed", "-1"], ["--speed", "'-1'", ">= 0 and <= 200"]),
    (["modal", "--speed", "1e6"], ["--speed", "'1e6'", "<= 200"]),
    (["modal", "--campbell-max-frequency-hz", "-1"], ["--campbell-max-frequency-hz", "'-1'", "> 0"]),
    (["modal", "--max-hz", "0"], ["--max-hz", "'0'", "> 0"]),
    (["modal", "--campbell-max-speed-hz", "inf"], ["--campbell-max-speed-hz", "'inf'", "finite"]),
    (["bench", "--repeats", "0"], ["--repeats", "'0'", "from 1 to"]),
    (["bench-hht", "--repeats", "-3"], ["--repeats", "'-3'", "from 1 to"]),
    (["bench-mcap", "--seconds", "0"], ["--seconds", "'0'", ">= 1"]),
    (["bench-offline", "--repeats", "0"], ["--repeats", "'0'", "from 1 to"]),
    (["bench-offline", "--seconds", "nan"], ["--seconds", "'nan'", "finite"]),
    (["bench-fleet", "--rotors", "4", "--processes", "5"], ["--processes = 5", "[1, 4]", "one process per rotor"]),
    (["bench-fleet", "--processes", "0"], ["--processes = 0", "[1, 10]"]),
    (["evaluate", "--windows", "0"], ["--windows", "'0'", "from 1 to 100"]),
    (["evaluate", "--workers", "x"], ["--workers", "'x'"]),
    (["analyze", str(ROOT / "bags" / "paper_rub.mcap"), "--workers", "0", "--out-dir", "an"],
     ["workers = 0 is invalid", "[1, 64]"]),
    (["analyze", "r.npz", "--revolutions", "0"], ["--revolutions", "'0'", "from 1 to 1000"]),
    (["analyze", "r.npz", "--torsional-hz", "-5"], ["--torsional-hz", "'-5'", "> 0"]),
    (["analyze", "r.mcap", "--figure-windows", "-2"], ["--figure-windows", "'-2'", ">= 0 or -1"]),
    (["bag", "report", "r.mcap", "--figure-windows", "-1"], ["--figure-windows", "'-1'", ">= 0"]),
])
def test_bad_number(argv, needles, files, capsys):
    _fails(argv, capsys, *needles)


@pytest.mark.parametrize("revs,needles", [
    ("1e12", ["revolutions = 1000000000000.0", "<= 100000"]),
    ("nan", ["revolutions = nan", "finite"]),
    ("0", ["revolutions = 0.0", "> 0"]),
    ("-1", ["revolutions = -1.0", "> 0"]),
    ("0.301", ["revolutions = 0.301", "108.36 degrees", "whole number of degrees"]),
])
def test_bad_revolutions(revs, needles, files, capsys):
    _fails(["simulate", "--revolutions", revs, "--out", "x.npz"], capsys, *needles)
    assert not (files / "x.npz").exists()


def test_a_run_shorter_than_one_window_is_warned_about(files, capsys, monkeypatch):
    import rotor_sim_node.model.simulate as sim
    monkeypatch.setattr(sim, "run", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))   # stop there
    assert main(["simulate", "--revolutions", "0.3", "--out", "x.npz"]) == 130
    err = capsys.readouterr().err
    assert "warning: --revolutions 0.3 (108 samples) is shorter than one analysis window" in err
    assert "Traceback" not in err and not (files / "x.npz").exists()


@pytest.mark.parametrize("argv", [["modal", "--config", "fast.yaml"],
                                  ["simulate", "--config", "fast.yaml", "--out", "x.npz"]])
def test_speed_out_of_the_simulators_range(argv, files, capsys):
    _fails(argv, capsys, "speed_hz = 1000000.0", "(0, 200]")


# ----------------------------------------------------------------------------- output files and folders
@pytest.mark.parametrize("argv,needles", [
    (["simulate", "--out", "adir"], ["--out", "adir", "existing folder", ".npz"]),
    (["simulate", "--out", "afile/x.npz"], ["--out", "afile", "is a file, not a folder"]),
    (["simulate", "--out", "nowhere/deeper/x.npz"], ["--out", "nowhere/deeper", "does not exist"]),
    (["simulate", "--out", "x.txt"], ["--out", "x.txt", "allowed a file name ending in .npz"]),
    (["simulate", "--out", "x.npz", "--figure", "x.xyz"], ["--figure", "x.xyz", ".png"]),
    (["modal", "--campbell", "adir"], ["--campbell", "adir", "existing folder"]),
    (["modal", "--campbell", "camp"], ["--campbell", "camp", ".png"]),
    (["figures", "--out-dir", "afile"], ["--out-dir", "afile", "existing file", "allowed a folder"]),
    (["figures", "--out-dir", "afile/sub"], ["--out-dir", "afile", "is a file"]),
    (["bag", "recover", str(ROOT / "bags" / "paper_rub.mcap"), "adir"], ["OUTPUT", "adir", "existing folder"]),
    (["bag", "recover", str(ROOT / "bags" / "paper_rub.mcap"), "x.bag"], ["OUTPUT", "x.bag", ".mcap"]),
])
def test_bad_output(argv, needles, files, capsys):
    before = sorted(p.name for p in files.rglob("*"))
    _fails(argv, capsys, *needles)
    assert sorted(p.name for p in files.rglob("*")) == before          # nothing written, nothing created


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
def test_output_in_a_place_that_takes_no_files(files, capsys):
    _fails(["bag", "recover", str(ROOT / "bags" / "paper_rub.mcap"), "/proc/x.mcap"], capsys, "/proc/x.mcap",
           "cannot write")


# ----------------------------------------------------------------------------- input files
@pytest.mark.parametrize("argv,needles", [
    (["bag", "info", "nosuch.mcap"], ["FILE", "nosuch.mcap", "no such file"]),
    (["bag", "info", "bin.yaml"], ["bin.yaml", "not an MCAP file"]),
    (["bag", "report", "nosuch.mcap"], ["FILE", "nosuch.mcap", "no such file"]),
    (["bag", "recover", "nosuch.mcap", "out.mcap"], ["FILE", "nosuch.mcap", "no such file"]),
    (["bag", "recover", "adir", "out.mcap"], ["FILE", "adir", "folder"]),
    (["analyze", "nosuch.npz"], ["FILE", "nosuch.npz", "no such file"]),
    (["analyze", "afile"], ["afile", "unsupported suffix", "allowed"]),
    (["analyze", "bin.yaml"], ["bin.yaml", "unsupported suffix"]),
    (["bench-offline", "nosuch.mcap"], ["FILE", "nosuch.mcap", "no such file"]),
])
def test_bad_input_file(argv, needles, files, capsys):
    _fails(argv, capsys, *needles)
    assert not (files / "out.mcap").exists()


def _foreign_mcap(path):
    """A valid MCAP that is not a ROS 2 recording (JSON messages, no ros2 profile)."""
    from mcap.writer import Writer
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="test")
        sid = w.register_schema(name="Point", encoding="jsonschema", data=b'{"type": "object"}')
        cid = w.register_channel(topic="/points", message_encoding="json", schema_id=sid)
        for i in range(5):
            w.add_message(channel_id=cid, log_time=i * 1000, publish_time=i * 1000, data=json.dumps({"x": i}).encode())
        w.finish()


def test_recover_of_a_foreign_mcap_leaves_nothing_behind(files, capsys):
    _foreign_mcap(files / "foreign.mcap")
    before = sorted(os.listdir(files))
    _fails(["bag", "recover", "foreign.mcap", "out.mcap"], capsys, "foreign.mcap", "not a ROS 2", "nothing written")
    assert sorted(os.listdir(files)) == before


def test_analyze_of_a_foreign_mcap(files, capsys):
    _foreign_mcap(files / "foreign.mcap")
    _fails(["analyze", "foreign.mcap", "--out-dir", "an", "--no-figures"], capsys, "foreign.mcap",
           "rotor/vibration", "/points")


# ----------------------------------------------------------------------------- recordings that analyze warns about
def _npz(path, n=2880, drop=(), cut=None, jump_at=None):
    fs, f = 5270.4, 14.64
    k = np.arange(n)
    t = k / fs
    if jump_at is not None:
        t[jump_at:] += 0.5
    arrays = {"time_s": t, "shaft_angle_deg": k * 1.0,
              "lateral_y_m": 1e-6 * np.cos(2 * np.pi * f * k / fs), "lateral_z_m": 1e-6 * np.sin(2 * np.pi * f * k / fs),
              "torsional_rad": 1e-6 * np.sin(2 * np.pi * 95.35 * k / fs)}
    for c in drop:
        arrays.pop(c)
    if cut is not None:
        arrays[cut] = arrays[cut][: n - 100]
    np.savez(path, sample_rate_hz=fs, speed_hz=f, **arrays)


def test_analyze_with_unequal_channel_lengths_is_an_error(files, capsys):
    _npz(files / "r.npz", cut="torsional_rad")
    _fails(["analyze", "r.npz", "--out-dir", "an", "--no-figures"], capsys, "unequal lengths", "lateral_y_m 2880",
           "torsional_rad 2780")
    assert not (files / "an" / "analysis.json").exists()


def test_analyze_without_a_channel_says_why_there_is_no_decision(files, capsys):
    _npz(files / "r.npz", drop=("lateral_y_m",))
    assert main(["analyze", "r.npz", "--out-dir", "an", "--no-figures", "--json"]) == 0
    cap = capsys.readouterr()
    rep = json.loads(cap.out)
    assert [d["decision"] for d in rep["decisions"]] == [None, None]
    assert all("no lateral_y_m channel" in d["reason"] for d in rep["decisions"])
    assert re.search(r"warning: no detector decisions: the recording lacks lateral_y_m", cap.err)


def test_analyze_with_one_probe_decides_and_says_in_which_mode(files, capsys):
    _npz(files / "r.npz", drop=("lateral_z_m",))
    assert main(["analyze", "r.npz", "--out-dir", "an", "--no-figures", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    # 2880 samples at one per degree = 8 revolutions = 2 windows of four, and every one is decided: the
    # signal is a pure 1 um 1X (unbalance only, no 2X/3X of a crack, no sub-harmonic or clipping of a
    # rub) plus a steady torsional sine at the torsional natural frequency, in the mode of lateral_y +
    # torsional. The torsional tone is what the paper's rub shows, so the rub score is high; but nothing
    # shows contact (no comb, no half orders, no lateral ring), and the tuning space has no healthy rotor that
    # twists: the honest answer is unknown, with the reason, never rub
    assert len(rep["decisions"]) == 2
    for d in rep["decisions"]:
        assert d["decision"] == "unknown" and "without contact evidence" in d["reason"], d
        assert d["mode"] == "one_probe_torsional" and d["note"].startswith("one lateral probe"), d


def test_analyze_warns_about_a_jump_in_time(files, capsys):
    _npz(files / "r.npz", drop=("lateral_z_m",), jump_at=1000)
    assert main(["analyze", "r.npz", "--out-dir", "an", "--no-figures", "--json"]) == 0
    err = capsys.readouterr().err
    assert "warning: time_s is not evenly sampled" in err and "after sample 999" in err


# ----------------------------------------------------------------------------- divergence, deprecations, version
def test_divergence_names_the_static_sag_beyond_the_clearance(files, capsys):
    # stator 3 um above the bearing line: the 105.8 um static sag puts the disc 108.8 um from its centre,
    # beyond the 107 um clearance; a stiff stator and 2 steps per degree then blow up at once
    (files / "c.yaml").write_text("rub:\n  enabled: true\n  offset_y_m: 3.0e-6\n  stator_stiffness_n_m: 1.0e+14\n"
                                  "integration:\n  steps_per_degree: 2\n  warmup_revolutions: 0.0\n")
    line = _fails(["simulate", "--config", "c.yaml", "--revolutions", "1", "--out", "x.npz"], capsys,
                  "integration diverged", "likely cause: the static sag", "beyond the clearance",
                  "rub.clearance_m = 0.000107 m")
    assert re.search(r"= -?[0-9.e+-]+ m \(limit [0-9.e+-]+ m", line)       # metres compared with metres
    assert not (files / "x.npz").exists()


def test_deprecated_spelling_still_works_with_a_warning(files, capsys):
    """``bag report --out DIR``, the old spelling of ``--out-dir``, on a reference bag: exit 0, the
    deprecation warning, and the report in DIR (not in the default out/report)."""
    bag = ROOT / "bags" / "paper_healthy.mcap"
    rc = main(["bag", "report", str(bag), "--out", "rep", "--no-figures", "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "warning: --out is deprecated, use --out-dir" in cap.err and "error:" not in cap.err
    rep = json.loads(cap.out)
    assert Path(rep["files"]["report_json"]).resolve() == (files / "rep" / "paper_healthy.report.json").resolve()
    on_disk = json.loads((files / "rep" / "paper_healthy.report.json").read_text())
    # the healthy bag is 12 windows of four revolutions of the unbalance-only case (bags/README.md)
    assert on_disk["counts"] == {"healthy": 12}
    assert (files / "rep" / "paper_healthy.report.txt").is_file()
    assert not (files / "out").exists()


def test_version_is_the_package_version(capsys):
    import rotor_hht
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"rotor-hht {rotor_hht.__version__}"
    xml = (ROOT / "package.xml").read_text()
    assert f"<version>{rotor_hht.__version__}</version>" in xml


#: run, record and play (rotor_hht/cli_ros.py) are checked with the ROS tooling
_ROS_COMMANDS = ("run", "record", "play")


def test_every_option_has_help():
    import argparse

    from rotor_hht.cli import build_parser

    def walk(p, path):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sp in a.choices.items():
                    if name not in _ROS_COMMANDS:
                        yield from walk(sp, path + [name])
            elif a.option_strings and a.help != argparse.SUPPRESS:
                yield path, a
            elif not a.option_strings and a.help is None:
                yield path, a
    missing = [f"{' '.join(path)} {a.option_strings or a.dest}" for path, a in walk(build_parser(), ["rotor-hht"])
               if not a.help]
    assert missing == []


# ----------------------------------------------------------------------------- analyze --config (monitor parameters)
@pytest.mark.parametrize("text,needles", [
    ("/**:\n  ros__parameters:\n    torsional_hz: -3.0\n", ["torsional_hz = -3.0", "allowed [0, 1e+06]"]),
    ("/**:\n  ros__parameters:\n    revolutions: 2.5\n", ["revolutions = 2.5", "allowed an integer"]),
    ("/**:\n  ros__parameters:\n    detector:\n      bogus: 1.0\n", ["unknown parameter 'detector.bogus'"]),
    ("other_node:\n  ros__parameters:\n    revolutions: 2\n", ["other_node", "allowed"]),
    ("- 1\n- 2\n", ["holds list", "allowed a mapping"]),
])
def test_bad_monitor_parameters_file(text, needles, files, capsys):
    _npz(files / "r.npz")
    (files / "mon.yaml").write_text(text)
    _fails(["analyze", "r.npz", "--config", "mon.yaml", "--out-dir", "an", "--no-figures"], capsys,
           "--config = 'mon.yaml'", *needles)


def test_monitor_parameters_file_sets_the_window(files, capsys):
    _npz(files / "r.npz", drop=("lateral_z_m",))
    (files / "mon.yaml").write_text("hht_monitor_node:\n  ros__parameters:\n    revolutions: 2\n")
    assert main(["analyze", "r.npz", "--config", "mon.yaml", "--out-dir", "an", "--no-figures", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["revolutions_per_window"] == 2 and rep["window_samples"] == 720 and rep["n_windows"] == 4
    assert main(["analyze", "r.npz", "--config", "mon.yaml", "--revolutions", "4", "--out-dir", "an",
                 "--no-figures", "--json"]) == 0                      # the option wins over the file
    assert json.loads(capsys.readouterr().out)["window_samples"] == 1440


@pytest.mark.parametrize("make,needles", [
    (lambda p: p.write_bytes(b"garbage"), ["r.npz", "not a .npz archive"]),
    (lambda p: np.savez(p, lateral_y_m=np.array([object()] * 4, dtype=object)), ["r.npz", "cannot be read as .npz"]),
    (lambda p: np.savez(p, sample_rate_hz="abc", speed_hz=14.64, lateral_y_m=np.zeros(3000)),
     ["sample_rate_hz = 'abc'", "r.npz", "allowed a number"]),
    (lambda p: np.savez(p, sample_rate_hz=5270.4, speed_hz=14.64, lateral_y_m=np.full(3000, np.nan)),
     ["lateral_y_m", "nan", "allowed a finite"]),
])
def test_bad_npz_recording(make, needles, files, capsys):
    make(files / "r.npz")
    _fails(["analyze", "r.npz", "--out-dir", "an", "--no-figures"], capsys, *needles)


def test_damaged_npz_recording(files, capsys):
    _npz(files / "ok.npz")
    (files / "r.npz").write_bytes((files / "ok.npz").read_bytes()[:300])
    _fails(["analyze", "r.npz", "--out-dir", "an", "--no-figures"], capsys, "r.npz", "damaged .npz")


# ----------------------------------------------------------------------------- --set, --fields, YAML keys given twice
@pytest.mark.parametrize("argv", [
    ["modal", "--set", "foo.bar=1"],
    ["simulate", "--set", "foo.bar=1", "--out", "x.npz"],
    ["sweep", "--set", "foo.bar=1", "--vary", "speed_hz=10:12:2", "--out-dir", "sw"],
    ["config", "--set", "shaft=1"],
])
def test_set_of_a_field_that_does_not_exist(argv, files, capsys):
    before = sorted(p.name for p in files.rglob("*"))
    line = _fails(argv, capsys, "--set", "is not a configuration field", "rub.clearance_m", "config --fields")
    assert argv[2].split("=")[0] in line
    assert sorted(p.name for p in files.rglob("*")) == before


@pytest.mark.parametrize("value", ["1e400", "nan", "-inf"])
def test_set_of_a_number_that_is_not_finite(value, files, capsys):
    _fails(["config", "--set", f"speed_hz={value}"], capsys, f"speed_hz={value}", f"{value!r} is not a finite number",
           "allowed a finite number")


def test_fields_with_a_configuration_is_an_error_not_ignored(files, capsys):
    _fails(["config", "--fields", "--set", "speed_hz=1e400"], capsys, "--fields", "--set speed_hz=1e400",
           "allowed --fields alone")
    _fails(["config", "--fields", "--case", "rub"], capsys, "--fields", "--case rub")


def test_a_key_given_twice_in_a_configuration_file(files, capsys):
    (files / "dup.yaml").write_text("speed_hz: 10.0\nrub:\n  enabled: true\n  clearance_m: 1.0e-4\n"
                                    "  clearance_m: 2.0e-4\n")
    _fails(["config", "--config", "dup.yaml"], capsys, "dup.yaml", "'clearance_m' is given twice", "line 4",
           "line 5", "allowed each key once")
    (files / "mon.yaml").write_text("/**:\n  ros__parameters:\n    revolutions: 2\n    revolutions: 4\n")
    _npz(files / "r.npz")
    _fails(["analyze", "r.npz", "--config", "mon.yaml", "--out-dir", "an", "--no-figures"], capsys, "mon.yaml",
           "'revolutions' is given twice", "line 3", "line 4")
    assert not (files / "an").exists()


# ----------------------------------------------------------------------------- checks before any work
def test_evaluate_with_a_snr_that_is_not_finite_starts_nothing(files, capsys, monkeypatch):
    import rotor_hht.engine as engine
    monkeypatch.setattr(engine, "run_batches", lambda *a, **k: pytest.fail("a worker was started"))
    _fails(["evaluate", "--snr", "40,nan", "--n-cases", "1", "--out-dir", "ev"], capsys, "--snr", "'40,nan'",
           "finite")
    assert not (files / "ev").exists()
    from rotor_hht.studies.evaluate import run_space
    with pytest.raises(ValueError, match="snr_db = nan"):          # the library refuses it before the cache
        run_space(1, 2, snrs=(float("nan"),), workers=0, cache=files / "c.jsonl")
    assert not (files / "c.jsonl").exists()


def test_campbell_to_a_place_that_takes_no_files_fails_before_the_work(files, capsys, monkeypatch):
    import rotor_sim_node.model.modal as modal
    monkeypatch.setattr(modal, "natural_frequencies", lambda *a, **k: pytest.fail("the modal analysis ran"))
    _fails(["modal", "--campbell", "/proc/campbell.png"], capsys, "--campbell", "/proc/campbell.png",
           "cannot write a file")


def test_revolutions_that_round_to_zero_degrees_suggest_one_degree(files, capsys):
    line = _fails(["simulate", "--revolutions", "0.001", "--out", "x.npz"], capsys, "revolutions = 0.001",
                  "0.36 degrees", "e.g. 0.002777777778 (1 degree)")
    assert "e.g. 0 " not in line and not line.endswith("e.g. 0")


@pytest.mark.parametrize("argv", [
    ["evaluate", "--out-dir", "afile", "--n-cases", "1"],
    ["tune-detector", "--out-dir", "afile", "--n-cases", "1"],
    ["evaluate-onset", "--out-dir", "afile"],
    ["runup", "afile", "--out-dir", "afile"],
    ["sweep", "--vary", "speed_hz=10:12:2", "--out-dir", "afile"],
    ["evaluate", "--figures", "afile", "--n-cases", "1", "--out-dir", "ev"],
])
def test_out_dir_onto_an_existing_file(argv, files, capsys):
    before = sorted(p.name for p in files.rglob("*"))
    opt = "--figures" if "--figures" in argv else "--out-dir"
    line = _fails(argv, capsys, f"{opt} = 'afile'", "is an existing file", "allowed a folder")
    assert "File exists" not in line
    assert sorted(p.name for p in files.rglob("*")) == before


# ----------------------------------------------------------------------------- recordings named or read wrongly
def test_recover_into_a_place_that_takes_no_files_names_the_output(files, capsys):
    src = str(ROOT / "bags" / "paper_rub.mcap")
    line = _fails(["bag", "recover", src, "/proc/x.mcap"], capsys, "OUTPUT = '/proc/x.mcap'", "cannot write")
    assert src not in line and "not a ROS 2" not in line


@pytest.mark.parametrize("make,needles", [
    (lambda p: np.savez(p, a=np.array([{"x": 1}], dtype=object)), ["obj.npz", "numeric arrays", "'a'"]),
    (lambda p: p.write_bytes(b"garbage, not a zip"), ["obj.npz", "not a zip archive"]),
])
def test_runup_of_a_file_that_is_no_numeric_npz(make, needles, files, capsys):
    make(files / "obj.npz")
    line = _fails(["runup", "obj.npz", "--out-dir", "ru"], capsys, *needles)
    assert "allow_pickle" not in line and "pickle.load" not in line
    assert not (files / "ru").exists()


def test_runup_of_a_constant_speed_recording_is_an_error(files, capsys):
    _npz(files / "const.npz", n=3600)                  # ten revolutions at 14.64 Hz
    _fails(["runup", "const.npz", "--out-dir", "ru"], capsys, "const.npz", "14.64 .. 14.64 Hz",
           "allowed a run-up or coast-down", "at least 1 %", "rotor-hht analyze")
    assert not (files / "ru").exists()


def _csv(path, n):
    k = np.arange(n)
    path.write_text("y,z,angle\n" + "".join(f"{np.cos(np.radians(i)):.6f},{np.sin(np.radians(i)):.6f},{i % 360}\n"
                                            for i in k))


def test_analyze_of_a_recording_shorter_than_a_window_is_an_error_for_mcap_as_for_npz(files, capsys):
    _csv(files / "short.csv", 1000)                    # 1000 samples at one a degree: 2.8 revolutions
    assert main(["import", "short.csv", "--out", "short.mcap", "--lateral-y", "y", "--lateral-z", "z",
                 "--angle", "angle", "--sample-rate", "5270.4", "--lateral-unit", "um"]) == 0
    capsys.readouterr()
    _fails(["analyze", "short.mcap", "--out-dir", "an"], capsys, "short.mcap", "1000 vibration sample(s)",
           "allowed a recording of at least 4 revolutions")
    assert not (files / "an").exists()
    _npz(files / "short.npz", n=1000)
    _fails(["analyze", "short.npz", "--out-dir", "an2", "--no-figures"], capsys, "1000 samples",
           "allowed at least one window of 1440 samples")


def test_import_of_a_binary_file_named_csv_names_the_file(files, capsys):
    (files / "img.csv").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
    line = _fails(["import", "img.csv", "--out", "i.mcap", "--lateral-y", "a", "--angle", "b", "--sample-rate",
                   "1000"], capsys, "FILE = 'img.csv'", "not a UTF-8 text file", "PNG image", "allowed a CSV")
    assert "codec" not in line
    assert not (files / "i.mcap").exists()


# ----------------------------------------------------------------------------- file modes
@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002])
def test_atomically_written_files_get_the_umask_mode(mask, files):
    from rotor_hht.cli_checks import atomic_output
    old = os.umask(mask)
    try:
        with atomic_output(files / "a.npz") as tmp:
            np.savez(tmp, x=np.zeros(3))
        assert main(["bag", "recover", str(ROOT / "bags" / "paper_rub.mcap"), "r.mcap"]) == 0
    finally:
        os.umask(old)
    for name in ("a.npz", "r.mcap"):
        assert (files / name).stat().st_mode & 0o777 == 0o666 & ~mask, name


# ----------------------------------------------------------------------------- option names
def test_sweep_out_is_the_deprecated_spelling_of_out_dir(files, capsys):
    rc = main(["sweep", "--vary", "speed_hz=10:12:2", "--out", "afile"])
    err = capsys.readouterr().err
    assert rc == 2 and "warning: --out is deprecated, use --out-dir" in err
    assert "error: --out-dir = 'afile' is an existing file: allowed a folder" in err and "Traceback" not in err


def test_campbell_options_say_speed_and_frequency(files, capsys):
    from rotor_hht.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices["modal"]
    helps = {s: a.help for a in sub._actions for s in a.option_strings}
    assert "spin speed" in helps["--campbell-max-speed-hz"] and "natural frequency" in \
        helps["--campbell-max-frequency-hz"]
    _fails(["modal", "--campbell-max-speed-hz", "500"], capsys, "--campbell-max-speed-hz", "'500'", "<= 200")
    args = build_parser().parse_args(["modal", "--campbell-max", "30", "--campbell-max-hz", "300"])
    err = capsys.readouterr().err
    assert (args.campbell_max_speed, args.campbell_max_frequency) == (30.0, 300.0)
    assert "--campbell-max is deprecated, use --campbell-max-speed-hz" in err
    assert "--campbell-max-hz is deprecated, use --campbell-max-frequency-hz" in err


def test_evaluate_help_names_the_report_file_it_writes(capsys):
    assert main(["evaluate", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "report_seed<S>.json" in out and " report.json" not in out


# ----------------------------------------------------------------------------- command modules
@pytest.mark.parametrize("body, cause", [
    (None, "No module named 'rotor_hht_no_such_cli'"),                       # the module is not there
    ("import rotor_hht_missing_dependency\n", "No module named 'rotor_hht_missing_dependency'"),   # its import fails
])
def test_a_command_module_that_does_not_import_is_an_error_naming_it(tmp_path, monkeypatch, capsys, body, cause):
    """A command module that cannot be imported stops the command line with one line naming the module
    and the cause (exit 1), instead of the command silently missing from the list."""
    import rotor_hht.cli as cli
    if body is not None:
        (tmp_path / "rotor_hht_no_such_cli.py").write_text(body)
        monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(cli, "_MODULES", cli._MODULES + ("rotor_hht_no_such_cli",))
    monkeypatch.delenv("ROTOR_HHT_DEBUG", raising=False)
    with pytest.raises(cli.CommandModuleError, match="rotor_hht_no_such_cli"):
        cli.build_parser()
    assert main(["simulate", "--help"]) == 1
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert cap.out == "" and len(lines) == 1 and "Traceback" not in cap.err
    assert lines[0].startswith("rotor-hht: error: the command module rotor_hht_no_such_cli cannot be imported")
    assert cause in lines[0]
