"""Each config field is declared once (dataclass field metadata); validation, ROS descriptors and
the README table come from it and agree with each other."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from msgs_util.errors import allowed_text
from msgs_util.param_spec import ParamSpec
from rotor_sim_node.model.config import (
    ConfigError,
    RotorConfig,
    field_specs,
    from_dict,
    parameter_table_markdown,
)
from rotor_sim_node.params import RUNTIME, model_specs, unflatten

ROOT = Path(__file__).resolve().parents[1]


def test_every_leaf_field_has_metadata():
    names = [n for n, *_ in field_specs()]
    assert len(names) == len(set(names)) and len(names) >= 40
    for name, _default, _kind, meta in field_specs():
        assert meta.get("description"), name


def _probe_values(spec: ParamSpec):
    """Values just inside and just outside each declared bound (None where there is no bound)."""
    lo, hi = spec.range
    step = 1 if isinstance(spec.default, int) else None
    out = []
    for bound, is_open, sign in ((lo, spec.open_lo, -1), (hi, spec.open_hi, +1)):
        if not math.isfinite(bound) or abs(bound) >= 2**31 - 1:
            continue
        if step:
            inside, outside = (bound - sign, bound) if is_open else (bound, bound + sign)
        else:
            edge = math.nextafter(bound, -sign * math.inf)
            inside, outside = (edge, bound) if is_open else (bound, math.nextafter(bound, sign * math.inf))
        out.append((inside, outside))
    return out


@pytest.mark.parametrize("spec", [s for s in model_specs() if s.range is not None], ids=lambda s: s.name)
def test_descriptor_range_is_exactly_what_validation_accepts(spec):
    """For every bounded field: the closed range published to ROS contains the value just inside each
    bound, which the config accepts, and excludes the value just outside, which it refuses."""
    lo, hi = spec.closed_range
    for inside, outside in _probe_values(spec):
        assert lo <= inside <= hi
        assert not (lo <= outside <= hi)
        values = {spec.name: inside}
        try:
            from_dict(unflatten(values))
        except ConfigError as exc:
            # only a cross-field rule may refuse it (beta vs gamma, disc node vs mesh), never its own range
            own = dict((n, (k, m)) for n, _d, k, m in field_specs())[spec.name]
            assert allowed_text(own[1], own[0]) not in str(exc), exc
        with pytest.raises(ConfigError, match=spec.name.replace(".", r"\.")):
            from_dict(unflatten({spec.name: outside}))


def test_runtime_flags_come_from_the_metadata():
    assert RUNTIME == {"speed_hz", "rub.clearance_m", "unbalance.eccentricity_m", "unbalance.phase_deg"}
    for s in model_specs():
        assert s.read_only == (s.name not in RUNTIME)


def test_non_finite_values_are_refused_everywhere():
    for name, default, kind, _meta in field_specs():
        if kind is float:
            with pytest.raises(ConfigError, match="finite"):
                from_dict(unflatten({name: math.nan}))


def test_readme_table_is_the_generated_one():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert parameter_table_markdown() in text


def test_defaults_are_valid_and_match_the_table():
    cfg = RotorConfig()
    table = parameter_table_markdown()
    for name, default, _kind, _meta in field_specs():
        assert f"| `{name}` | `{default!r}` |" in table
    assert cfg.speed_hz == 14.64
