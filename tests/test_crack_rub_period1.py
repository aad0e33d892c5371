"""The paper's crack_rub at the preset (lateral zeta 3.3 %, stator 0.752 um up: docs/rub_regime.md) is
period-1 with a long contact arc in every revolution, as the paper describes it (its rub case, period-2,
is tests/test_rub_period2.py); the monitor decides both rub cases right in every window (periodic: the
same on any machine). The lightly damped preset is the same rotor with two fields changed."""
from __future__ import annotations

import pytest

from hht_monitor_node.pipeline import run_arrays
from rotor_hht.studies.rub_waveform import contact_spans, half_x_ratio
from rotor_sim_node.model.config import preset
from rotor_sim_node.model.periodicity import rim_motion, waveform_period
from rotor_sim_node.model.simulate import run

_MONITOR = ("time_s", "shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad")


def _run(case: str, steps: int = 50):
    cfg = preset("paper", case).replace(**{"integration.steps_per_degree": steps})
    r = run(cfg, 16, model="reduced")
    a = r.arrays()
    return a, r.sample_rate_hz, waveform_period(rim_motion(a["lateral_y_m"], a["lateral_z_m"], a["torsional_rad"],
                                                           cfg.disc.radius_m), common_scale=True)


def test_the_light_damping_preset_is_the_paper_rotor_with_two_fields_changed():
    a, b = preset("paper", "crack_rub"), preset("paper_light_damping", "crack_rub")
    assert (a.damping.ratio, a.rub.offset_y_m) == (0.033, 7.52e-7)
    assert (b.damping.ratio, b.rub.offset_y_m, b.damping.torsional_ratio) == (0.0035, 6.1e-7, a.damping.torsional_ratio)
    assert b.replace(**{"damping.ratio": a.damping.ratio, "rub.offset_y_m": a.rub.offset_y_m}) == a


@pytest.mark.parametrize("steps", [50, 100])
def test_crack_rub_is_period_1_with_a_long_arc_in_every_revolution(steps):
    a, fs, p = _run("crack_rub", steps)
    assert p == 1 and half_x_ratio(a["lateral_y_m"]) < 1e-3
    for spans in contact_spans(a["contact"]):
        first, last = spans[-1]
        assert last - first >= 140 and 60 <= spans[0][0] and last <= 300      # the paper: 60-290 deg
    assert a["contact"].mean() > 10 * _run("rub")[0]["contact"].mean()


@pytest.mark.parametrize("case", ["rub", "crack_rub"])
def test_the_monitor_decides_the_case_in_every_window(case):
    a, fs, _ = _run(case)
    results, _ = run_arrays({k: a[k] for k in _MONITOR}, fs)
    assert [r.decision for r in results] == [case] * 4 and [r.window_decision for r in results] == [case] * 4
