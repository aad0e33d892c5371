"""Figures are written and hold the expected panels; the CLI subcommands run on synthetic data."""
from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import LogNorm

try:
    import hht_monitor_node  # noqa: F401
except ModuleNotFoundError:          # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hht_monitor_node.analysis import analyze_arrays
from hht_monitor_node.figures import (
    FOUR_PANEL_AXES,
    campbell_crossings,
    campbell_figure,
    four_panel_figure,
    orbit_figure,
)
from hht_monitor_node.recordings import load_npz
from rotor_hht import cli_monitor as cli

FR = 14.64
FS = 360 * FR
PNG = b"\x89PNG\r\n\x1a\n"


def _signals(n=1440):
    t = np.arange(n) / FS
    th = 2 * np.pi * FR * t
    y = -1e-4 + 2e-5 * np.cos(th) + 5e-6 * np.cos(2 * th + 0.5)
    z = 2e-5 * np.sin(th)
    tor = 1e-6 * np.cos(th) + 4e-7 * np.exp(-30 * np.mod(t, 1 / FR)) * np.sin(2 * np.pi * 95.5 * t)
    return {"time_s": t, "shaft_angle_deg": np.arange(n, dtype=float), "lateral_y_m": y, "lateral_z_m": z,
            "torsional_rad": tor, "contact": np.zeros(n, bool), "crack_open_fraction": np.zeros(n)}


def _is_png(path: Path) -> bool:
    return path.is_file() and path.stat().st_size > 10_000 and path.read_bytes()[:8] == PNG


def test_four_panel_figure(tmp_path):
    s = _signals()
    out = tmp_path / "four.png"
    fig = four_panel_figure(s["lateral_y_m"], FS, FR, out, unit="m", title="test")
    assert _is_png(out)
    assert len(fig.axes) == FOUR_PANEL_AXES == 5
    wave, fft, ifp, hhs, _cbar = fig.axes
    assert wave.get_xlabel() == "shaft angle (degrees)" and wave.get_xlim() == (0.0, 1439.0)
    assert "µm" in wave.get_ylabel()
    assert "orders of rotation" in fft.get_xlabel()
    labels = {t.get_text() for t in fft.texts}
    assert {"1X", "2X"} <= labels and "3X" not in labels
    assert ifp.get_ylabel() == hhs.get_ylabel() == "normalised frequency f / fs"
    assert len(ifp.get_lines()) >= 1
    mesh = hhs.collections[0]
    assert mesh.get_cmap().name == "Greys" and isinstance(mesh.norm, LogNorm)


def test_orbit_and_campbell_figures(tmp_path):
    s = _signals()
    fig = orbit_figure(s["lateral_y_m"], s["lateral_z_m"], tmp_path / "orbit.png", clearance=1.07e-4)
    assert _is_png(tmp_path / "orbit.png") and len(fig.axes) == 1
    assert fig.axes[0].get_xlabel() == "horizontal z (µm)"
    speeds = np.linspace(0, 60, 13)
    freqs = np.c_[43.92 - 0.1 * speeds, 43.92 + 0.1 * speeds, np.full(13, 95.5)]
    fig = campbell_figure(speeds, freqs, ["backward 1", "forward 1", "torsional 1"], tmp_path / "campbell.png",
                          operating_speed_hz=14.64, orders=(1, 2, 3))
    assert _is_png(tmp_path / "campbell.png") and len(fig.axes) == 1
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    for name in ("backward 1", "forward 1", "torsional 1", "1X (order line)", "2X (order line)", "3X (order line)"):
        assert name in lines, name
    styles = {lines[n].get_linestyle() for n in ("backward 1", "forward 1", "torsional 1")}
    assert len(styles) == 3, "forward, backward and torsional modes have distinct line styles"
    np.testing.assert_allclose(lines["1X (order line)"].get_ydata(), lines["1X (order line)"].get_xdata())
    assert ax.get_xlabel() == "shaft speed (Hz)" and ax.get_ylabel() == "natural frequency (Hz)"
    texts = [t.get_text().replace("\n", " ") for t in ax.texts]
    # 1X meets the forward mode 43.92 + 0.1 s at s = 43.92 / 0.9 and the backward one at 43.92 / 1.1
    assert any(t.startswith(f"critical speed {43.92 / 1.1:.2f} Hz") for t in texts), texts
    assert any(t.startswith(f"critical speed {43.92 / 0.9:.2f} Hz") for t in texts), texts
    assert any("operating" in t and "14.64" in t for t in texts)
    assert fig.legends and not ax.get_legend(), "the legend sits outside the axes"
    with pytest.raises(ValueError, match="labels"):
        campbell_figure(speeds, freqs, ["one"], tmp_path / "bad.png")
    # forward and backward 1 that coincide on the drawing (0.004 Hz apart) share one end label naming both
    same = np.c_[np.full(13, 43.908), np.full(13, 43.904), np.full(13, 95.5)]
    fig = campbell_figure(speeds, same, ["forward 1", "backward 1", "torsional 1"], tmp_path / "same.png")
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any(t.startswith("forward 1, backward 1") and "43.908, 43.904 Hz" in t for t in texts), texts
    assert not any(t in ("forward 1", "backward 1") for t in texts)


def test_campbell_crossings_of_straight_lines():
    """Order line k s meets the mode a + b s at s = a / (k - b), exactly for straight lines."""
    speeds = np.linspace(0, 60, 7)
    freqs = np.c_[40.0 + 0.2 * speeds, np.full(7, 95.5)]
    got = campbell_crossings(speeds, freqs, ["forward 1", "torsional 1"], orders=(1, 2, 3))
    want = sorted([(1, "forward 1", 40 / 0.8), (2, "forward 1", 40 / 1.8), (3, "forward 1", 40 / 2.8),
                   (2, "torsional 1", 95.5 / 2), (3, "torsional 1", 95.5 / 3)], key=lambda w: w[2])
    assert [(c["order"], c["mode"]) for c in got] == [(float(k), m) for k, m, _ in want]
    np.testing.assert_allclose([c["speed_hz"] for c in got], [w[2] for w in want], rtol=1e-12)
    np.testing.assert_allclose([c["frequency_hz"] for c in got], [w[0] * w[2] for w in want], rtol=1e-12)


def _run(argv) -> int:
    from rotor_hht.cli import main  # the real entry point: its error handling included
    return main(argv)


def test_analyze_cli_on_a_synthetic_npz(tmp_path, capsys):
    s = _signals(2 * 1440 + 100)                                      # two windows and a remainder
    path = tmp_path / "rec.npz"
    np.savez(path, sample_rate_hz=FS, speed_hz=FR, **s)
    assert _run(["analyze", str(path), "--out-dir", str(tmp_path / "out"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["window_samples"] == 1440 and report["n_windows"] == 2 and report["unused_samples"] == 100
    assert set(report["channels"]) == {"lateral_y_m", "lateral_z_m", "torsional_rad"}
    assert report["warnings"] == []
    for i, w in enumerate(report["channels"]["lateral_y_m"]["windows"]):
        assert w["decision"] is not None and w["decision"] == report["decisions"][i]["decision"]
        assert [p["label"] for p in w["fft_orders"]] == ["1X", "2X"]
        top = max(w["imfs"], key=lambda m: m["energy_share"])
        assert 0.9 * FR < top["mean_if_hz"] < 1.6 * FR
        assert sum(m["energy_share"] for m in w["imfs"]) == pytest.approx(1.0, abs=1e-3)
    assert [p["label"] for p in report["channels"]["lateral_z_m"]["windows"][0]["fft_orders"]] == ["1X"]
    for f in report["figures"]:
        assert _is_png(Path(f))
    assert json.loads((tmp_path / "out" / "analysis.json").read_text()) == report


def test_analyze_cli_calls_pure_unbalance_healthy(tmp_path, capsys):
    """A circular 1X orbit (unbalance only, no 2X) with a torsional sensor that sees only its noise (a healthy
    rotor does not twist) is healthy. (With a 1X twist it would be unknown: the tuning space has no healthy rotor
    that twists, docs/detector.md.)"""
    n = 2 * 1440
    t = np.arange(n) / FS
    th = 2 * np.pi * FR * t
    path = tmp_path / "unbalance.npz"
    np.savez(path, sample_rate_hz=FS, speed_hz=FR, time_s=t, shaft_angle_deg=np.arange(n, dtype=float),
             lateral_y_m=-1e-4 + 2e-5 * np.cos(th), lateral_z_m=2e-5 * np.sin(th),
             torsional_rad=1e-9 * np.random.default_rng(3).standard_normal(n))
    assert _run(["analyze", str(path), "--out-dir", str(tmp_path / "out"), "--no-figures", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [d["decision"] for d in report["decisions"]] == ["healthy", "healthy"]
    assert all(v < 0.5 for d in report["decisions"] for v in d["scores"].values())


def test_npz_without_rates_derives_them(tmp_path):
    path = tmp_path / "rec.npz"
    np.savez(path, **_signals())
    arrays, fs, f_rot = load_npz(path)
    assert fs == pytest.approx(FS) and f_rot == pytest.approx(FR)


def test_analyze_rejects_a_short_recording():
    with pytest.raises(ValueError, match="1440 samples"):
        analyze_arrays(_signals(1000), FS, FR, None)


def test_analyze_cli_reports_bad_files(tmp_path, capsys):
    assert _run(["analyze", str(tmp_path / "missing.npz"), "--out-dir", str(tmp_path)]) == 2
    assert "missing.npz" in capsys.readouterr().err


def _fake_run(cfg):
    s = _signals()
    return SimpleNamespace(sample_rate_hz=FS, config=cfg, **s)


def test_figures_cli_writes_the_seven_figures(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "_simulate", _fake_run)
    assert _run(["figures", "--preset", "paper", "--out-dir", str(tmp_path)]) == 0
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == sorted(f"{c}_{v}.png" for c, v in cli.PAPER_FIGURES) and len(names) == 7
    assert all(_is_png(tmp_path / n) for n in names)


def test_figures_cli_from_a_config_file(tmp_path, monkeypatch):
    from rotor_sim_node.model.config import dump_yaml, preset
    cfg = tmp_path / "mine.yaml"
    cfg.write_text(dump_yaml(preset("paper", "crack")), encoding="utf-8")
    monkeypatch.setattr(cli, "_simulate", _fake_run)
    assert _run(["figures", "--config", str(cfg), "--out-dir", str(tmp_path / "o")]) == 0
    assert sorted(p.name for p in (tmp_path / "o").glob("*.png")) == ["mine_torsional.png", "mine_vertical.png"]


def test_bench_cli_json(capsys):
    assert _run(["bench-hht", "--repeats", "2", "--cpu", "-1", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["window_samples"] == 1440 and r["repeats"] == 2
    assert r["window_s"] == pytest.approx(1440 / FS, abs=1e-5)        # four revolutions at 14.64 Hz: 273.2 ms
    assert 0 < r["min_ms"] <= r["median_ms"] <= r["p90_ms"]            # order statistics of the timings
    assert r["headroom"] == pytest.approx((1440 / FS) / (r["median_ms"] * 1e-3), rel=0.01)
