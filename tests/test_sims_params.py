"""Validation: every bad field is named with its value and allowed range."""

import pytest

from sims import ParamError, get_scenario, run
from sims.params import Param, Text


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


# ---------------------------------------------------------------- poles (api.md kind)


def _poles_param(count: int = 4):
    return Param("poles", [[-5.0, 0.0]] * count, -50.0, 5.0, "1/s",
                 Text("極", "poles"), kind="poles", count=count, imag_max=40.0)


def test_poles_take_pairs_and_reals_and_keep_conjugates_paired() -> None:
    p = _poles_param()
    assert p.coerce([-5, -5.0, [-1, 2], [-1, -2]], "params.poles") == \
        [[-5.0, 0.0], [-5.0, 0.0], [-1.0, 2.0], [-1.0, -2.0]]
    assert p.coerce([[-6.22, 0], [-6.22, 0], [-5, 0], [-5, 0]], "params.poles")[0] == \
        [-6.22, 0.0]
    d = p.to_dict()
    assert (d["kind"], d["count"], d["min"], d["max"], d["imag_max"]) == \
        ("poles", 4, -50.0, 5.0, 40.0)


@pytest.mark.parametrize("raw, says", [
    ([-5, -5, [-1, 2], [-1, 2]], "must pair every complex pole with its conjugate"),
    ([-5, -5, [-1, 2]], "must have exactly 4 poles, not 3"),
    ([-5, -5, -5, -5, -5], "must have exactly 4 poles, not 5"),
    ("-5,-5", "must be a list of complex numbers"),
    ([-5, -5, -5, [1, True]], "[1, True] is not one"),
    ([-5, -5, -5, [1, 2, 3]], "is not one"),
    ([-5, -5, -5, float("nan")], "is not one"),
    ([-5, -5, -5, 6], "real parts must be between -50.0 and 5.0 1/s"),
    ([-5, -5, [-1, 41], [-1, -41]], "|imaginary parts| at most 40.0"),
])
def test_bad_poles_name_the_field_and_the_rule(raw, says) -> None:
    with pytest.raises(ParamError) as err:
        _poles_param().coerce(raw, "params.poles")
    (e,) = err.value.errors
    assert e["field"] == "poles" and e["loc"] == ["params", "poles"]
    assert says in e["msg"]
    assert e["allowed"] == {"count": 4, "min": -50.0, "max": 5.0, "imag_max": 40.0,
                            "unit": "1/s", "conjugate_pairs": True}


# ----------------------------------------------------------------- diag (api.md kind)


def _diag_param():
    return Param("Q", [0.0, 0.0, 1.0], 0.0, 1e4, "", Text("重み", "weights"), kind="diag",
                 count=3, entries=("q", "r", "x_i"), log=True, log_min=1e-4)


def test_a_diag_takes_count_numbers_and_says_its_entries() -> None:
    p = _diag_param()
    assert p.coerce([0, 2.5, 1e4], "params.Q") == [0.0, 2.5, 1e4]
    d = p.to_dict()
    assert (d["kind"], d["count"], d["min"], d["max"], d["log"], d["log_min"], d["entries"]) \
        == ("diag", 3, 0.0, 1e4, True, 1e-4, ["q", "r", "x_i"])


@pytest.mark.parametrize("raw, says", [
    ([1.0, 2.0], "must have exactly 3 entries (q, r, x_i), not 2"),
    ([1.0, -0.5, 2.0], "has the entry r = -0.5: every entry must be between 0.0 and 10000.0"),
    ([1.0, 2.0, 2e4], "has the entry x_i = 20000"),
    ([1.0, True, 2.0], "must be a list of numbers"),
    ([1.0, float("nan"), 2.0], "must be a list of numbers"),
    ("diag(1, 2, 3)", "must be a list of numbers"),
])
def test_a_bad_diag_names_the_field_and_the_rule(raw, says) -> None:
    with pytest.raises(ParamError) as err:
        _diag_param().coerce(raw, "params.Q")
    (e,) = err.value.errors
    assert e["field"] == "Q" and says in e["msg"]
    assert e["allowed"] == {"count": 3, "min": 0.0, "max": 1e4, "entries": ["q", "r", "x_i"],
                            "unit": ""}


def test_a_diag_needs_as_many_entries_as_values() -> None:
    with pytest.raises(ValueError, match="count entries"):
        Param("Q", [1.0, 2.0], 0.0, 1.0, kind="diag", count=2, entries=("q",))
