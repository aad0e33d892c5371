"""The labelled case space and its evaluation: design, labels from the simulation, metrics, engine, CLI."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rotor_hht.studies.metrics import auc, balanced_accuracy, confusion_matrix, recall, roc_curve
from rotor_hht.studies.space_cases import (
    KINDS,
    RANGES,
    add_noise,
    make_space_cases,
    rotor_config,
    simulate_space_case,
    warmup_revolutions,
    with_noise,
)
from rotor_hht.studies.space_confounders import Confounders


def test_cases_are_seeded_balanced_and_in_range():
    a = make_space_cases(40, 7)
    assert a == make_space_cases(40, 7)
    assert a[:12] == make_space_cases(12, 7)                 # a case does not depend on how many are drawn
    assert a != make_space_cases(40, 8)
    assert [c.design for c in a[:8]] == list(KINDS) * 2
    for c in a:
        for name in ("length_m", "diameter_m", "disc_mass_kg", "speed_ratio", "unbalance_factor"):
            lo, hi = RANGES[name]
            assert lo <= getattr(c, name) <= hi, name
        assert (c.crack_depth == 0.0) == ("crack" not in c.design)
        assert c.crack_depth == 0.0 or 0.1 <= c.crack_depth <= 0.45
        assert (c.rub_margin < 0) == ("rub" in c.design) and 0.02 <= abs(c.rub_margin) <= 1.5


def test_each_rotor_gets_its_own_modes_and_damping():
    c = make_space_cases(1, 3)[0]
    cfg, f_c, f_t = rotor_config(c)
    # the paper rotor's 43.9 / 95.35 Hz scale with the geometry: EI / L^3 and GJ / L against the disc
    assert cfg.speed_hz == pytest.approx(c.speed_ratio * f_c)
    assert cfg.damping.f1_hz == f_c and cfg.damping.f2_hz == f_t and f_t > f_c
    assert cfg.disc.polar_inertia_kg_m2 == pytest.approx(c.disc_mass_kg * 0.09 ** 2 / 2)
    paper = type(c)(**{**c.as_dict(), "length_m": 0.7, "diameter_m": 0.025, "disc_mass_kg": 6.0,
                       "confounders": Confounders()})               # the paper's rigid bearings
    _, f_c0, f_t0 = rotor_config(paper)
    assert f_c0 == pytest.approx(43.9, abs=0.05) and f_t0 == pytest.approx(95.35, abs=0.05)
    assert warmup_revolutions(0.45) == 18 and warmup_revolutions(0.2) == 8


def test_labels_come_from_the_simulation():
    cases = make_space_cases(4, 3)
    rub = simulate_space_case(cases[2], windows=1)          # drawn to rub
    free = simulate_space_case(cases[0], windows=1)         # drawn not to
    assert rub["clearance_m"] < rub["excursion_m"] and free["clearance_m"] > free["excursion_m"]
    assert rub["truth"] == ["rub"] and rub["contact_fraction"][0] > 0
    assert free["truth"] == ["healthy"] and free["contact_fraction"] == [0.0]
    assert rub["lateral_y_m"].size == 1440 and rub["shaft_angle_deg"][0] == 0.0
    # noise: the stated SNR on a channel with signal; a silent torsional channel becomes white noise
    n = with_noise(free, 30.0)
    e = n["lateral_y_m"] - free["lateral_y_m"]
    assert 10 * np.log10(np.var(free["lateral_y_m"]) / np.var(e)) == pytest.approx(30.0, abs=0.5)
    assert np.std(free["torsional_rad"]) < 1e-15 < np.std(n["torsional_rad"])
    assert abs(np.corrcoef(n["torsional_rad"][:-1], n["torsional_rad"][1:])[0, 1]) < 0.1


def test_noise_has_the_requested_snr():
    rng = np.random.default_rng(0)
    x = 1e-4 + 1e-6 * np.sin(np.arange(20000) * 0.01)
    y = add_noise(x, 20.0, rng)
    assert 10 * np.log10(np.var(x) / np.var(y - x)) == pytest.approx(20.0, abs=0.3)


def test_metrics_known_answers():
    truth = ["healthy", "healthy", "crack", "rub", "crack_rub", "crack_rub", "rub"]
    pred = ["healthy", "crack", "crack", "rub", None, "rub", "unknown"]
    cm = confusion_matrix(truth, pred)
    assert cm.shape == (4, 6) and cm.sum() == 7 and cm[0, 1] == 1 and cm[3, 5] == 1 and cm[3, 2] == 1
    assert cm[2, 4] == 1                                              # an honest unknown is counted apart
    assert balanced_accuracy(cm) == pytest.approx((0.5 + 1 + 0.5 + 0) / 4)
    assert recall(cm)["crack_rub"] == 0.0
    fpr, tpr, thr = roc_curve([1, 1, 0, 0], [0.9, 0.8, 0.3, 0.1])
    assert auc(fpr, tpr) == 1.0 and fpr[0] == 0.0 and tpr[-1] == 1.0
    fpr, tpr, _ = roc_curve([1, 0, 1, 0], [0.9, 0.8, 0.3, 0.1])       # one pair in four swapped
    assert auc(fpr, tpr) == pytest.approx(0.75)
    fpr, tpr, _ = roc_curve([1, 0, 1, 0], [0.5, 0.5, 0.5, 0.5])       # ties: the diagonal
    assert auc(fpr, tpr) == pytest.approx(0.5)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    from rotor_hht.studies.evaluate import run_space
    cache = tmp_path_factory.mktemp("ev") / "cases.jsonl"
    return run_space(4, 5, snrs=(30.0,), workers=0, cache=cache), cache


def test_the_default_path_decides_and_scores(tiny):
    from rotor_hht.studies.evaluate import format_report, summarize
    records, _ = tiny
    assert [r["case"]["index"] for r in records] == [0, 1, 2, 3]
    w = records[2]["windows"][0]
    assert set(w) >= {"full", "lateral", "one_probe_torsional", "one_probe"}
    assert w["lateral"]["note"] == "torsional channel absent: lateral rules only"
    rep = summarize(records)
    m = rep["levels"]["30"]["full"]
    assert m["n_windows"] == 8 and np.array(m["confusion"]).sum() == 8
    assert 0.75 <= m["balanced_accuracy"] <= 1.0
    text = format_report(rep)
    assert "balanced accuracy" in text and "lateral only" in text
    json.dumps(rep)


def test_records_are_cached_and_reproducible(tiny, tmp_path, monkeypatch):
    from threadpoolctl import threadpool_limits

    import rotor_hht.studies.evaluate as ev
    from rotor_hht.studies.space_cases import make_space_cases
    records, cache = tiny
    # a case run directly (no engine, no cache) gives the record the engine stored
    with threadpool_limits(limits=1):        # as every engine task runs (BLAS may sum in another order)
        fresh = ev.evaluate_case(make_space_cases(2, 5)[1], snrs=(30.0,))
    assert [w["full"] for w in fresh["windows"]] == [w["full"] for w in records[1]["windows"]]
    assert [w["lateral"] for w in fresh["windows"]] == [w["lateral"] for w in records[1]["windows"]]
    # the cache is used: with every simulation counted, a run over the complete cache simulates nothing
    real, simulated = ev.simulate_space_case, []

    def counted(case, **kw):
        simulated.append(case.index)
        return real(case, **kw)
    monkeypatch.setattr(ev, "simulate_space_case", counted)
    again = ev.run_space(4, 5, snrs=(30.0,), workers=0, cache=cache)
    assert simulated == [] and again == records
    # a cache without case 2 runs case 2 alone, appends it, and that run gives the stored record
    part = tmp_path / "part.jsonl"
    kept = [ln for ln in cache.read_text(encoding="utf-8").splitlines() if json.loads(ln)["case"]["index"] != 2]
    assert len(kept) == 3
    part.write_text("\n".join(kept) + "\n", encoding="utf-8")
    redone = ev.run_space(4, 5, snrs=(30.0,), workers=0, cache=part)
    assert simulated == [2]
    assert [r["case"]["index"] for r in redone] == [0, 1, 2, 3]
    assert [w["full"] for w in redone[2]["windows"]] == [w["full"] for w in records[2]["windows"]]
    assert sorted(ev.load_records(part)) == [0, 1, 2, 3]


def test_two_workers_give_the_serial_records(tiny):
    """The evaluation on a local Dask cluster (as ``rotor-hht evaluate --workers 2``) equals the serial run."""
    from rotor_hht.studies.evaluate import run_space
    records, _ = tiny
    par = run_space(2, 5, snrs=(30.0,), workers=2, batch_size=1)
    strip = lambda recs: [{k: v for k, v in r.items() if k != "seconds"} for r in recs]  # noqa: E731
    assert strip(par) == strip(records[:2])


def test_tuning_features_are_the_pipelines(tiny):
    """case_features (the tuning table) computes what the pipeline computes for the same window."""
    from hht_monitor_node.pipeline import MonitorPipeline, run_arrays
    from rotor_hht.studies.evaluate import case_features
    from rotor_hht.studies.space_cases import make_space_cases
    c = make_space_cases(3, 5)[2]
    rec = case_features(c, snrs=(30.0,), windows=1)
    sim = with_noise(simulate_space_case(c, windows=1), 30.0)
    res, _ = run_arrays({k: sim[k] for k in ("shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad")},
                        sim["fs"], pipeline=MonitorPipeline())
    got = rec["windows"][0]["features"]
    ref = res[0].features
    for k, v in got.items():
        if isinstance(v, float) or v is None:
            r = ref[k]
            assert (v is None and not math.isfinite(r)) or v == pytest.approx(r, rel=1e-9, abs=1e-12), k
        else:
            assert v == ref[k], k


def test_fitting_recovers_a_known_logistic_model():
    from rotor_hht.studies.tune_detector import fit_logistic
    rng = np.random.default_rng(0)
    Z = rng.standard_normal((20000, 2))
    p = 1 / (1 + np.exp(-(0.5 + 2.0 * Z[:, 0] - 1.0 * Z[:, 1])))
    y = (rng.random(20000) < p).astype(float)
    w, b = fit_logistic(Z, y, lam=0.0)
    assert w == pytest.approx([2.0, -1.0], abs=0.08) and b == pytest.approx(0.5, abs=0.05)


def test_cli_evaluate_json(tmp_path, capsys):
    from rotor_hht.cli import main
    assert main(["evaluate", "--cases", "2", "--seed", "5", "--snr", "30", "--workers", "0", "--no-design",
                 "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["n_cases"] == 2 and d["levels"]["30"]["full"]["n_windows"] == 4
    assert (tmp_path / "cases_seed5.jsonl").is_file() and (tmp_path / "report_seed5.json").is_file()


def test_cli_evaluate_rejects_bad_arguments(tmp_path, capsys):
    from rotor_hht.cli import main
    assert main(["evaluate", "--cases", "0", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert "n_cases = 0 is invalid" in capsys.readouterr().err
    assert main(["evaluate", "--cases", "1", "--workers", "-1", "--out", str(tmp_path)]) == 2
    assert "workers = -1 is invalid" in capsys.readouterr().err
    assert main(["evaluate", "--snr", "x", "--out", str(tmp_path)]) == 2
    assert "--snr = 'x' is invalid" in capsys.readouterr().err
