"""The monitor's tunables are declared once (hht_monitor_node.tunables): the dataclass validation, the
node's parameter specs (ROS descriptors, --help) and the table of docs/detector.md all come from the
field's declaration, so they cannot drift."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from hht_monitor_node.detector import DetectorConfig
from hht_monitor_node.features import FeatureConfig
from hht_monitor_node.params import SPECS, detector_config_from, parameter_table_markdown
from hht_monitor_node.tunables import check_fields, field_specs, tunable, tunable_fields
from hht_monitor_node.zones import ZoneLimits, limits_from_params
from msgs_util.errors import allowed_text

ROOT = Path(__file__).resolve().parents[1]
DECLARED = ((DetectorConfig, "detector.", "DetectorConfig."), (FeatureConfig, "detector.features.", "FeatureConfig."),
            (ZoneLimits, "zones.", "zones."))


def _build(prefix: str, name: str, value):
    """The settings of the node with one parameter set: what the node builds from its parameters."""
    if prefix == "zones.":
        return limits_from_params({prefix + name: value})
    return detector_config_from({prefix + name: value})


@pytest.mark.parametrize("cls, prefix, owner", DECLARED)
def test_each_parameter_is_its_fields_declaration(cls, prefix, owner):
    """Every tunable field is a parameter with the field's default, range, run-time flag and text, and
    nothing else of the dataclass is one."""
    fields = tunable_fields(cls)
    assert fields and {f.name for f in fields} == {n[len(prefix):] for n in SPECS if n.startswith(prefix)
                                                   and "." not in n[len(prefix):]}
    for f in fields:
        s, m = SPECS[prefix + f.name], f.metadata
        assert s.default == f.default and type(s.default) is type(f.default)
        assert s.read_only is (not m["runtime"]) and (s.open_lo, s.open_hi) == (m["lo_open"], m["hi_open"])
        assert s.range[0] == m["lo"] and (s.range[1] == m["hi"] or (m["hi"] is None and s.range[1] == math.inf))
        assert m["description"] in s.description and (not m["unit"] or s.description.endswith(f"[{m['unit']}]"))


@pytest.mark.parametrize("cls, prefix, owner", DECLARED)
def test_a_value_outside_the_declared_range_is_refused_naming_it(cls, prefix, owner):
    """Just outside each declared bound (the bound itself when open, else the next double or integer)
    and for a value of the wrong kind the dataclass refuses the value with one error naming the field,
    the value and the declared range in words; the node's parameters reach the same check."""
    for f in tunable_fields(cls):
        m, kind = f.metadata, type(f.default)
        bad = [True, math.nan, math.inf, "1"] + ([f.default + 0.5] if kind is int else [])
        if m["lo"] is not None:
            bad.append(m["lo"] if m["lo_open"] else (m["lo"] - 1 if kind is int else math.nextafter(m["lo"], -math.inf)))
        if m["hi"] is not None:
            bad.append(m["hi"] if m["hi_open"] else (m["hi"] + 1 if kind is int else math.nextafter(m["hi"], math.inf)))
        for v in bad:
            with pytest.raises(ValueError) as e:
                cls(**{f.name: v})
            assert str(e.value) == f"{owner}{f.name} = {v!r} is invalid: allowed {allowed_text(m, kind)}"
        v = bad[-1]
        with pytest.raises(ValueError, match=f"^{owner}{f.name} = "):
            _build(prefix, f.name, v)


def test_the_allowed_text_of_a_range():
    assert allowed_text({"lo": 0.0, "hi": 0.5, "lo_open": True, "hi_open": False}, float) == \
        "a finite number in (0, 0.5]"
    assert allowed_text({"lo": 1, "hi": 100, "lo_open": False, "hi_open": False}, int) == "an integer in [1, 100]"
    assert allowed_text({"lo": 0.0, "hi": None, "lo_open": True, "hi_open": False}, float) == "a finite number > 0"
    assert allowed_text({"lo": None, "hi": 2.0, "lo_open": False, "hi_open": True}, float) == "a finite number < 2"


def test_a_declaration_makes_validation_and_spec_of_a_new_dataclass():
    """The helpers on a dataclass of their own: what is declared is what is checked and published."""
    @dataclasses.dataclass(frozen=True)
    class Knobs:
        gain: float = tunable(2.0, "a gain", "V/V", lo=0.0, hi=10.0, lo_open=True)
        count: int = tunable(3, "a count", lo=1, runtime=False)
        label: str = "not a tunable"

        def __post_init__(self):
            check_fields(self, "Knobs.")

    assert [f.name for f in tunable_fields(Knobs)] == ["gain", "count"]
    gain, count = field_specs(Knobs, "knobs.", "test")
    assert (gain.name, gain.default, gain.description, gain.range, gain.read_only, gain.open_lo) == \
        ("knobs.gain", 2.0, "test: a gain [V/V]", (0.0, 10.0), False, True)
    assert (count.range, count.read_only, count.allowed) == ((1, 2**31 - 1), True, "[1, 2.14748e+09]")
    Knobs(gain=10, count=1)
    for kw, msg in (({"gain": 0.0}, "Knobs.gain = 0.0 is invalid: allowed a finite number in (0, 10]"),
                    ({"gain": 10.5}, "Knobs.gain = 10.5 is invalid: allowed a finite number in (0, 10]"),
                    ({"count": 0}, "Knobs.count = 0 is invalid: allowed an integer >= 1"),
                    ({"count": 2.0}, "Knobs.count = 2.0 is invalid: allowed an integer >= 1")):
        with pytest.raises(ValueError) as e:
            Knobs(**kw)
        assert str(e.value) == msg


def test_the_docs_table_is_the_generated_one():
    table = parameter_table_markdown()
    assert table in (ROOT / "docs" / "detector.md").read_text(encoding="utf-8")
    rows = table.splitlines()[2:]
    assert len(rows) == len(SPECS) and all(f"`{n}`" in r for n, r in zip(SPECS, rows))
    assert "| `detector.features.tn_band` | `0.12` | (0, 0.5] | yes |" in table
    assert "| `zones.n_min_rpm` | `1000.0` | (0, inf) | no |" in table and table.count("[r/min]") == 2


def test_the_node_prints_the_table():
    pytest.importorskip("rclpy")
    import contextlib
    import io

    from hht_monitor_node.node import main
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["hht_monitor_node", "--params-table"]) == 0
    assert out.getvalue() == parameter_table_markdown() + "\n"
