"""Lateral-only and one-probe monitoring: the pipeline decides from what the stream carries and says so."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hht_monitor_node import messages as M
from hht_monitor_node.detector import classify_window
from hht_monitor_node.features import compute_features, drop_torsional
from hht_monitor_node.pipeline import MonitorPipeline, run_arrays

NOTE = "torsional channel absent: lateral rules only"


@pytest.fixture(scope="module")
def rub():
    """The paper's rub case (periodic: period 2, the same orbit on any machine) at 30 dB: lateral-only it reads
    rub in every window of the reference bag (bags/README.md)."""
    from _sim import simulate_arrays

    from rotor_hht.studies.space_cases import noisy_channels
    a, fs = simulate_arrays("rub", 8)
    a = dict(a)
    a.update(noisy_channels(a, 30.0, np.random.default_rng(2)))
    return a, fs


def test_a_stream_without_torsion_is_decided_from_the_lateral_rules(rub):
    a, fs = rub
    lateral = {k: v for k, v in a.items() if k != "torsional_rad"}
    results, pipe = run_arrays(lateral, fs)
    assert len(results) == 2 and pipe.n_discarded == 0
    for r in results:
        assert r.mode == "lateral" and r.note == NOTE and r.decision == "rub"
        assert "torsional" not in r.features["channels"] and "tors_ring_share" not in r.features
        d = r.as_dict()
        assert d["note"] == NOTE
        fault = json.loads(M.fault_fields(r)["data"])
        assert fault["note"] == NOTE and fault["mode"] == "lateral"
        st = M.window_status(r)
        assert st["message"].endswith(NOTE)
        assert {kv["key"]: kv["value"] for kv in st["values"]}["note"] == NOTE


def test_leaving_the_torsional_channel_out_equals_dropping_its_features(rub):
    """The evaluation's lateral-only decision (drop_torsional of the full features) is the pipeline's."""
    a, fs = rub
    full, _ = run_arrays(a, fs)
    lat, _ = run_arrays(a, fs, channels={"torsional": None})
    for f, g in zip(full, lat):
        d = classify_window(drop_torsional(f.features))
        assert (d.window_decision, d.scores, d.mode, d.note) == (g.window_decision, g.scores, g.mode, g.note)
        assert {k: v for k, v in drop_torsional(f.features).items() if k != "burst_angles_deg"} == {
            k: v for k, v in g.features.items() if k != "burst_angles_deg"}


def test_one_probe(rub):
    a, fs = rub
    one = {k: a[k] for k in ("shaft_angle_deg", "lateral_y_m", "torsional_rad")}
    results, _ = run_arrays(one, fs)
    assert [r.mode for r in results] == ["one_probe_torsional"] * 2
    assert "lat_2x_whirl" not in results[0].features and results[0].note.startswith("one lateral probe")
    one.pop("torsional_rad")
    results, _ = run_arrays(one, fs)
    assert [r.mode for r in results] == ["one_probe"] * 2 and "torsional channel absent" in results[0].note


def test_a_channel_that_disappears_discards_the_window_it_changes_in(rub):
    from hht_monitor_node.pipeline import arrays_to_chunks
    a, fs = rub
    full = arrays_to_chunks(a, fs, chunk_size=90)
    lat = arrays_to_chunks({k: v for k, v in a.items() if k != "torsional_rad"}, fs, chunk_size=90)
    pipe = MonitorPipeline()
    out = []
    for i in range(len(full)):
        out += pipe.feed(full[i] if i < 20 else lat[i])          # torsion lost inside window 1
    assert [(r.index, r.mode) for r in out] == [(0, "full")]
    assert pipe.event_counts["channels_changed"] == 1
    assert [e.detail for e in pipe.events if e.kind == "window_discarded"] == ["window 1 discarded: channels_changed"]


def test_features_of_the_lateral_channels_do_not_see_the_torsional_one(rub):
    a, fs = rub
    sl = slice(0, 1440)
    args = (a["lateral_y_m"][sl], a["lateral_z_m"][sl])
    f, _ = compute_features(*args, a["torsional_rad"][sl], fs, 14.64, shaft_angle_deg=a["shaft_angle_deg"][sl])
    g, _ = compute_features(*args, 5 * a["torsional_rad"][sl][::-1], fs, 14.64,
                            shaft_angle_deg=a["shaft_angle_deg"][sl])
    assert drop_torsional(f) == drop_torsional(g)


def test_the_nodes_channel_mode_leaves_channels_out(rub, tmp_path):
    """hht_monitor_node's channel_mode (hht_monitor_node.params): 'lateral' ignores a torsional channel the
    stream carries, and says so; an unknown mode is one clear error (analyze --config checks it too)."""
    from hht_monitor_node.params import CHANNEL_MODES, SPECS
    from rotor_hht.cli_checks import CliError
    from rotor_hht.monitor_config import load_monitor_params
    a, fs = rub
    spec = SPECS["channel_mode"]
    assert spec.default == "auto" and spec.read_only and set(spec.choices) == set(CHANNEL_MODES)
    results, _ = run_arrays(a, fs, channels=CHANNEL_MODES["lateral"])
    lateral, _ = run_arrays({k: v for k, v in a.items() if k != "torsional_rad"}, fs)
    assert [(r.mode, r.note, r.scores) for r in results] == [(r.mode, r.note, r.scores) for r in lateral]
    one, _ = run_arrays(a, fs, channels=CHANNEL_MODES["one_probe"])
    assert {r.mode for r in one} == {"one_probe"}
    p = tmp_path / "m.yaml"
    p.write_text("channel_mode: sideways\n")
    with pytest.raises(CliError, match=r"channel_mode = 'sideways' is invalid: allowed one of 'auto'"):
        load_monitor_params(p)
