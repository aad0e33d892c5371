"""analysis.json text: the same object back as the standard encoder's, a line per window, strict."""
import json
import math

import pytest

from hht_monitor_node.report_json import report_json_text


def _report():
    return {"source": "a \"quoted\" ünïcode name", "n_windows": 3, "empty": [], "none": None,
            "stream": {"gaps": 0, "fs": 5270.4, "nested": {"x": [1, 2.5, -3e-12]}},
            "windows": [{"index": k, "decision": ["healthy", "crack", "unknown"][k],
                         "scores": {"crack": 0.1 * k, "rub": 1e-300}, "fired": [], "t": math.pi * k}
                        for k in range(3)],
            "numbers": [1, 2, 3], "flag": True}


def test_same_object_as_the_standard_encoder():
    r = _report()
    assert json.loads(report_json_text(r)) == json.loads(json.dumps(r, indent=1)) == r


def test_one_line_per_window_and_per_key():
    text = report_json_text(_report())
    lines = text.splitlines()
    win_lines = [ln for ln in lines if ln.lstrip().startswith('{"index"')]
    assert len(win_lines) == 3 and all(json.loads(ln.strip().rstrip(",")) for ln in win_lines)
    assert sum(1 for ln in lines if ln.startswith(' "')) == len(_report())      # a line per top-level key
    assert text.endswith("}\n")


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_not_finite_is_refused_not_written(bad):
    with pytest.raises(ValueError):
        report_json_text({"windows": [{"x": bad}]})


@pytest.mark.parametrize("obj", [{}, [], [1, {"a": 2}], "text", 4.5])
def test_edge_objects(obj):
    assert json.loads(report_json_text(obj)) == obj
