"""The paper's rub is period-2 at the preset (lateral damping 3.3 %, stator 0.752 um above the bearing line):
checked on the preset with plain numpy, independent of the maps (docs/rub_regime.md).

Poincare samples: the vertical disc displacement once per revolution, at shaft
angle 0. Period-2 means that samples one revolution apart differ (by more than
1 % of the lateral RMS, the RMS of y - mean) while samples two revolutions apart
agree (within 0.1 %); the same holds for the whole waveform. The vertical FFT
over an even number of revolutions then has a line at 1/2X, 5.341 % of 1X with the full order
(docs/rub_regime.md, "Numerical evidence at the preset": the same at 50, 100 and 200 steps per degree;
the reduced model's 5.309 % is 0.6 % lower, whatever the number of modes kept).
Each is checked at the paper's step and with the step halved, and the reduced model (the
streaming node's) against the full order at the paper's step; the slow tests also quarter
the step and compare the reduced model at the finer steps.
"""
import numpy as np
import pytest

from rotor_sim_node.model.config import preset
from rotor_sim_node.model.simulate import run

REVS = 8
#: 1/2X / 1X of the vertical displacement at the preset, full order, docs/rub_regime.md (README.md: 5.3 %)
HALF_X_DOC = 0.05341
#: the reduced model against the full order: 0.6 % apart at the preset (the documented 5.309 and 5.341 %)
REDUCED_REL = 0.01
#: relative tolerance on it: the figure is quoted to four digits (0.05 %) and the paper step's own error
#: is below 0.1 % (test_half_x_is_the_documented_figure_at_the_paper_and_the_half_step): 0.5 % leaves
#: room for the shorter record here (8 revolutions after the preset's 100 of warm-up, against 32 after
#: 152) and for another CPU's last bits
HALF_X_REL = 0.005


def _run(steps_per_degree=50, model="full", revolutions=REVS):
    cfg = preset("paper", "rub").replace(**{"integration.steps_per_degree": steps_per_degree})
    return run(cfg, revolutions, model=model)


def _poincare_checks(res):
    y = res.lateral_y_m
    rms = np.sqrt(np.mean((y - y.mean()) ** 2))
    p = y[::360]                                      # shaft angle 0 of every revolution
    assert len(p) == REVS
    one = np.abs(p[1:] - p[:-1]) / rms
    two = np.abs(p[2:] - p[:-2]) / rms
    assert one.min() > 0.01, f"one revolution apart: min {one.min():.4f} of the lateral rms"
    assert two.max() < 0.001, f"two revolutions apart: max {two.max():.2e} of the lateral rms"
    rev = y.reshape(REVS, 360)
    assert np.max(np.abs(rev[1:] - rev[:-1])) > 0.1 * rms         # the waveform alternates ...
    assert np.max(np.abs(rev[2:] - rev[:-2])) < 0.001 * rms       # ... and repeats after two revolutions


def _half_x(res):
    y = res.lateral_y_m
    spec = np.abs(np.fft.rfft(y - y.mean()))
    assert len(y) == REVS * 360
    return spec[REVS // 2] / spec[REVS]               # bins REVS/2 and REVS: 1/2X and 1X


def _contact_every_revolution(res):
    per_rev = res.contact.reshape(-1, 360)
    assert per_rev.any(axis=1).all()                  # touches the stator in every revolution ...
    assert per_rev.mean() < 0.25                      # ... for only part of it


@pytest.fixture(scope="module")
def paper_step():
    return _run(50)


@pytest.fixture(scope="module")
def half_step():
    return _run(100)


def test_preset_is_period_2(paper_step):
    _poincare_checks(paper_step)
    _contact_every_revolution(paper_step)


def test_half_x_is_the_documented_figure_at_the_paper_and_the_half_step(paper_step, half_step):
    h1, h2 = _half_x(paper_step), _half_x(half_step)
    print(f"1/2X / 1X: {100 * h1:.4f} % at 50 steps per degree, {100 * h2:.4f} % at 100")
    # Newmark average acceleration is second order: the paper step's error is about 4/3 (h1 - h2), so
    # agreement within 0.1 % bounds it by 0.13 %, well inside the tolerance on the documented figure
    assert abs(h2 - h1) < 1e-3 * h1
    assert h1 == pytest.approx(HALF_X_DOC, rel=HALF_X_REL)
    assert h2 == pytest.approx(HALF_X_DOC, rel=HALF_X_REL)


def test_period_2_holds_when_the_step_is_halved(half_step):
    _poincare_checks(half_step)
    _contact_every_revolution(half_step)


def test_spans_hold_when_the_step_is_halved(paper_step, half_step):
    a, b = paper_step.contact.reshape(-1, 360), half_step.contact.reshape(-1, 360)
    for ra, rb in zip(a, b):
        ia, ib = np.flatnonzero(ra), np.flatnonzero(rb)
        assert abs(ia[0] - ib[0]) <= 2 and abs(ia[-1] - ib[-1]) <= 2


@pytest.mark.slow
def test_period_2_and_half_x_hold_when_the_step_is_quartered(paper_step):
    q = _run(200)
    _poincare_checks(q)
    assert abs(_half_x(q) - _half_x(paper_step)) < 1e-3 * _half_x(paper_step)
    assert _half_x(q) == pytest.approx(HALF_X_DOC, rel=HALF_X_REL)


@pytest.mark.parametrize("steps_per_degree", [50, pytest.param(100, marks=pytest.mark.slow),
                                              pytest.param(200, marks=pytest.mark.slow)])
def test_reduced_model_agrees_with_full_order(paper_step, steps_per_degree):
    red = _run(steps_per_degree, model="reduced")
    _poincare_checks(red)
    assert _half_x(red) == pytest.approx(HALF_X_DOC, rel=REDUCED_REL)     # the full order's figure within 1 %
    assert abs(_half_x(red) - _half_x(paper_step)) < REDUCED_REL * _half_x(paper_step)
    a, b = paper_step.contact.reshape(-1, 360), red.contact.reshape(-1, 360)
    for ra, rb in zip(a, b):
        ia, ib = np.flatnonzero(ra), np.flatnonzero(rb)
        assert abs(ia[0] - ib[0]) <= 2 and abs(ia[-1] - ib[-1]) <= 2
