"""Validation: every bad field is named with its value and allowed range."""

import pytest

from sims import ParamError, get_scenario, run


def _errors(**kw):
    with pytest.raises(ParamError) as exc:
        run("fig5.14", **kw)
    return exc.value.errors


def test_out_of_range_names_field_value_and_range():
    (err,) = _errors(params={"T_f": -1})
    assert err["field"] == "T_f" and err["value"] == -1
    assert err["allowed"] == {"min": 0.01, "max": 10.0, "unit": "s"}
    assert "T_f" in err["msg"] and "0.01" in err["msg"] and "10" in err["msg"]


@pytest.mark.parametrize("kw,field", [
    ({"params": {"T": 0}}, "T"),
    ({"params": {"T": "fast"}}, "T"),
    ({"params": {"T": float("nan")}}, "T"),
    ({"params": {"saturate": 1}}, "saturate"),
    ({"params": {"nope": 1}}, "nope"),
    ({"plant": {"dead_zone": 5}}, "dead_zone"),
    ({"plant": {"unknown": 0}}, "unknown"),
    ({"plant": {"preset": "mars"}}, "preset"),
    ({"duration": -1}, "duration"),
    ({"max_points": 1}, "max_points"),
])
def test_each_bad_field_is_reported(kw, field):
    errs = _errors(**kw)
    assert [e["field"] for e in errs] == [field]


def test_all_errors_reported_at_once():
    errs = _errors(params={"T": -1, "T_f": 99}, plant={"dead_zone": -1})
    assert {e["field"] for e in errs} == {"T", "T_f", "dead_zone"}


def test_aliases_resolve_to_their_scenario():
    assert get_scenario("fig4.13").id == "fig4.12"
    with pytest.raises(KeyError):
        get_scenario("fig99.1")
