"""Batch studies the way a TA works (issue 17): log sampling and grid shorthands drawn by
one implementation (sims.sampling) in process and on the server, rows that carry notes,
design values and units, metric names that say what they measure (old names kept as
aliases), every mistake of a request reported at once with a "did you mean"."""

from __future__ import annotations

import asyncio
import csv
import io
import math
from pathlib import Path
from typing import Any

import app_support
import numpy as np
import pytest
from async_support import run_async
from fastapi.testclient import TestClient

from app.schemas import BatchRequest
from app.services import worker
from app.services.batch import (
    SPEC_VERSION,
    BatchService,
    describe_units,
    plan_batch,
    points,
    results_csv,
)
from app.services.store import Store
from sims import ParamError, get_scenario
from sims.params import did_you_mean
from sims.sampling import grid_values, sample_points
from sims.sampling import points as sims_points

SHORT = 2.0


# ------------------------------------------------------------------ seeded points


#: points of seeded jobs computed with the code of before issue 17: a stored job resumes
#: exactly these
OLD_POINTS = [
    ({"mode": "samples", "seed": 1, "n": 3,
      "samples": {"T_f": {"min": 0.1, "max": 1.0, "kind": "float"}}},
     [{"T_f": 0.5606394622302311}, {"T_f": 0.9554173266933418},
      {"T_f": 0.22974365144767037}]),
    ({"mode": "samples", "seed": 42, "n": 3,
      "samples": {"T_f": {"min": 0.1, "max": 1.0, "kind": "float"},
                  "N": {"min": 1, "max": 9, "kind": "int"},
                  "T": {"min": 0.01, "max": 0.2, "kind": "float"}}},
     [{"T_f": 0.796560443700367, "N": 1, "T": 0.19536824681098364},
      {"T_f": 0.4949905957768471, "N": 7, "T": 0.15461654337816708},
      {"T_f": 0.8727381279202442, "N": 2, "T": 0.15935221800262123}]),
    ({"mode": "grid", "grid": {"a": [1, 2], "b": [3.0, 4.0, 5.0]}},
     [{"a": 1, "b": 3.0}, {"a": 1, "b": 4.0}, {"a": 1, "b": 5.0}, {"a": 2, "b": 3.0},
      {"a": 2, "b": 4.0}, {"a": 2, "b": 5.0}]),
]


@pytest.mark.parametrize("spec, expected", OLD_POINTS)
def test_old_seeded_jobs_draw_their_old_points(spec: dict[str, Any],
                                               expected: list[dict[str, Any]]) -> None:
    assert points(spec) == expected  # the server's
    assert sims_points(spec) == expected  # the same function in process
    # a spec of this version (with "log": false) draws the same
    if spec["mode"] == "samples":
        new = {**spec, "samples": {k: {**v, "log": False} for k, v in spec["samples"].items()}}
        assert sims_points(new) == expected


def test_log_sampling_stays_in_its_range_and_is_log_uniform() -> None:
    spec = {"T_f": {"min": 0.01, "max": 10.0, "log": True}}
    pts = sample_points(spec, 4000, seed=5)
    values = np.array([p["T_f"] for p in pts])
    assert values.min() >= 0.01 and values.max() <= 10.0
    # log-uniform: a quarter of the decades below 0.0562 (10^-1.25), the median at 0.316
    assert abs(np.mean(values < 10 ** -1.25) - 0.25) < 0.03
    assert abs(np.median(values) - math.sqrt(0.01 * 10.0)) / math.sqrt(0.1) < 0.1
    assert sample_points(spec, 4000, seed=5) == pts  # reproducible
    assert sample_points(spec, 10, seed=6) != pts[:10]


def test_log_sampling_of_integers_draws_every_integer_of_the_range() -> None:
    pts = sample_points({"N": {"min": 1, "max": 9, "kind": "int", "log": True}}, 3000,
                        seed=2)
    values = [p["N"] for p in pts]
    assert all(isinstance(v, int) for v in values) and set(values) == set(range(1, 10))
    # P(k) ∝ log((k + 1)/k): 1 drawn about log 2 / log 10 = 30 % of the time, 9 about 4.6 %
    assert abs(values.count(1) / 3000 - math.log10(2)) < 0.03
    assert abs(values.count(9) / 3000 - math.log10(10 / 9)) < 0.015


def test_sampling_refuses_what_it_cannot_draw() -> None:
    with pytest.raises(ValueError, match="min > 0"):
        sample_points({"T_f": {"min": 0.0, "max": 1.0, "log": True}}, 3, seed=1)
    with pytest.raises(ValueError, match="exceeds"):
        sample_points({"T_f": {"min": 2.0, "max": 1.0}}, 3, seed=1)


# ------------------------------------------------------------------ shorthands


def test_grid_shorthands_expand_from_end_to_end() -> None:
    assert grid_values([0.1, 0.5]) == [0.1, 0.5]
    assert grid_values({"linspace": [0.0, 1.0, 5]}) == [0.0, 0.25, 0.5, 0.75, 1.0]
    log = grid_values({"logspace": [0.01, 10.0, 4]})  # the values, not exponents
    assert log == pytest.approx([0.01, 0.1, 1.0, 10.0]) and log[0] == 0.01 and log[-1] == 10.0
    assert grid_values({"logspace": [0.3, 0.3, 1]}) == [0.3]
    assert grid_values({"linspace": [1.0, 0.0, 3]}) == [1.0, 0.5, 0.0]  # descending
    # ends exact even where geomspace would round (they are checked against the range)
    for a, b, n in ((0.01, 10.0, 7), (0.3, 7.0, 13), (1e-4, 1.0, 9)):
        v = grid_values({"logspace": [a, b, n]})
        assert v[0] == a and v[-1] == b and len(v) == n


@pytest.mark.parametrize("spec, loc, words", [
    ({"linspace": [0.1, 1.0, 0]}, ["grid", "T_f", "linspace", 2], "at least 1"),
    ({"linspace": [0.1, 1.0, 6000]}, ["grid", "T_f", "linspace", 2], "at most 5000"),
    ({"linspace": [0.1, 1.0, 2.5]}, ["grid", "T_f", "linspace", 2], "integer"),
    ({"linspace": ["0.1", 1.0, 3]}, ["grid", "T_f", "linspace", 0], "finite number"),
    ({"logspace": [0.0, 1.0, 3]}, ["grid", "T_f", "logspace", 0], "not exponents"),
    ({"logspace": [0.1, 1.0]}, ["grid", "T_f", "logspace"], "[a, b, n]"),
    ({"lnspace": [0.1, 1.0, 3]}, ["grid", "T_f", "lnspace"], "did you mean 'linspace'"),
    ({"linspace": [0.1, 1.0, 3], "logspace": [0.1, 1.0, 3]}, ["grid", "T_f"], "exactly one"),
])
def test_bad_shorthands_are_named(spec: dict[str, Any], loc: list[Any], words: str) -> None:
    with pytest.raises(ParamError) as exc:
        grid_values(spec, max_n=5000, loc=["grid", "T_f"])
    [entry] = exc.value.errors
    assert entry["loc"] == loc and entry["field"] == "T_f" and words in entry["msg"], entry


# ------------------------------------------------------------------ validation


@pytest.fixture(scope="module")
def cart_metrics() -> list[str]:
    return worker.metric_names("fig5.14")


def _plan(body: dict[str, Any], names: list[str] | None) -> dict[str, Any]:
    req = BatchRequest.model_validate({"scenario": "fig5.14", **body})
    return plan_batch(req, get_scenario("fig5.14"), 5000, names)


def _errors(body: dict[str, Any], names: list[str] | None) -> list[dict[str, Any]]:
    with pytest.raises(ParamError) as exc:
        _plan(body, names)
    return exc.value.errors


THREE_MISTAKES = {"params": {"T": -5.0},
                  "samples": {"T_f": {"min": 0.0, "max": 1.0, "log": True}}, "n": 5,
                  "metrics": ["overshot_pct", "settling_time"]}


def test_three_mistakes_are_named_at_once(cart_metrics: list[str]) -> None:
    errors = _errors(THREE_MISTAKES, cart_metrics)
    by_loc = {tuple(e["loc"]): e for e in errors}
    assert set(by_loc) == {("params", "T"), ("samples", "T_f", "min"),
                           ("metrics", "overshot_pct")}, errors
    assert by_loc["params", "T"]["allowed"] == {"min": 0.0001, "max": 10.0, "unit": "s"}
    log = by_loc["samples", "T_f", "min"]
    assert "log sampling" in log["msg"] and "0.01 … 10.0 s" in log["msg"]
    assert log["allowed"]["exclusive_min"] == 0 and log["allowed"]["max"] == 10.0
    metric = by_loc["metrics", "overshot_pct"]
    assert "did you mean 'overshoot_pct'?" in metric["msg"]
    assert metric["allowed"]["did_you_mean"] == "overshoot_pct"
    assert "max_abs_input" in metric["allowed"]["known"]


def test_every_unknown_name_gets_a_did_you_mean(cart_metrics: list[str]) -> None:
    errors = _errors({"grid": {"T_ff": [0.1], "omga": {"linspace": [0.1, 1.0, 3]}},
                      "params": {"vmax": 0.1}, "plant": {"dead_zon": 0.1},
                      "metrics": ["max_abs_inpt"]}, cart_metrics)
    near = {e["field"]: e["allowed"].get("did_you_mean") for e in errors}
    assert near == {"T_ff": "T_f", "omga": "omega", "vmax": "v_max", "dead_zon": "dead_zone",
                    "max_abs_inpt": "max_abs_input"}, errors
    for e in errors:
        assert f"did you mean {near[e['field']]!r}?" in e["msg"], e
    # nothing close: no suggestion, the known names still listed
    [e] = _errors({"grid": {"T_f": [0.1]}, "metrics": ["zzzz"]}, cart_metrics)
    assert e["allowed"]["did_you_mean"] is None and "did you mean" not in e["msg"]
    assert did_you_mean("t_f", ["T_f", "T"]) == "T_f"


def test_shorthand_and_range_mistakes_come_together(cart_metrics: list[str]) -> None:
    errors = _errors({"grid": {"T_f": {"logspace": [0.001, 1.0, 4]},
                               "T": {"linspace": [0.01, 0.1, 0]},
                               "omega": {"logspace": [-1.0, 1.0, 3]}},
                      "duration": -1.0}, cart_metrics)
    locs = [tuple(e["loc"]) for e in errors]
    assert ("duration",) in locs
    assert ("grid", "T_f", "logspace", 0) in locs  # 0.001 is below T_f's 0.01
    assert ("grid", "T", "linspace", 2) in locs and ("grid", "omega", "logspace", 0) in locs
    assert len(errors) == 4, errors


def test_n_and_run_cap(cart_metrics: list[str]) -> None:
    [e] = _errors({"samples": {"T_f": {"min": 0.1, "max": 1.0}}, "n": 6000}, cart_metrics)
    assert e["field"] == "n" and e["allowed"] == {"max": 5000}
    [e] = _errors({"grid": {"T_f": {"logspace": [0.1, 1.0, 100]},
                            "T": {"linspace": [0.01, 0.1, 100]}}}, cart_metrics)
    assert e["field"] == "grid" and e["value"] == 10_000


def test_the_plan_is_normalized(cart_metrics: list[str]) -> None:
    spec = _plan({"grid": {"T_f": {"logspace": [0.1, 10.0, 3]}, "T": [0.05]},
                  "metrics": ["max_abs_u"]}, cart_metrics)  # the alias is accepted
    assert spec["grid"] == {"T_f": [0.1, pytest.approx(1.0), 10.0], "T": [0.05]}
    assert spec["version"] == SPEC_VERSION and spec["param_names"] == ["T_f", "T"]
    spec = _plan({"samples": {"T_f": {"min": 0.1, "max": 1.0, "log": True},
                              "v_max": {"min": 0.01, "max": 0.1}}, "n": 4, "seed": 9}, None)
    assert spec["samples"] == {"T_f": {"min": 0.1, "max": 1.0, "kind": "float", "log": True},
                               "v_max": {"min": 0.01, "max": 0.1, "kind": "float",
                                         "log": False}}
    assert points(spec) == sample_points(spec["samples"], 4, 9)


# ------------------------------------------------------------------ rows, units, alias


def test_rows_carry_notes_design_and_the_renamed_metric() -> None:
    [row] = worker.run_batch_chunk("fig5.14", [{"T_f": 0.3}], None, None, SHORT,
                                   ["settling_time", "max_abs_input", "max_abs_u"])
    assert row["metrics"]["settling_time"] is None
    assert row["metric_notes"] == {
        "settling_time": "step at t=0.001 s: did not settle within ±2 % before the next step"}
    assert row["metric_notes_i18n"]["settling_time"]["id"] == "metrics.step_not_settled"
    # max |v_0| (the scenario's input signal), under the new name and the old one as asked
    assert row["metrics"]["max_abs_input"] == row["metrics"]["max_abs_u"] == 0.015
    assert row["design"] == {"F_1": 2.0, "T": 0.5, "T_f": 0.3,
                             "K_a": pytest.approx(0.7439, abs=1e-4)}
    [every] = worker.run_batch_chunk("fig5.14", [{"T_f": 0.3}], None, None, SHORT, None)
    assert "max_abs_input" in every["metrics"] and "max_abs_u" not in every["metrics"]
    assert set(every["metric_notes"]) == {"settling_time"}


def test_a_pi_row_carries_its_gains() -> None:
    [row] = worker.run_batch_chunk("fig3.4", [{"T_c": 2.0}], None, None, None,
                                   ["overshoot_pct"])
    assert {"K_P", "T_I", "T_c"} <= set(row["design"])
    assert all(isinstance(v, (int, float, bool)) for v in row["design"].values())
    assert "margins" not in row["design"] and "closed_loop_poles" not in row["design"]


def test_units_describe_the_rows() -> None:
    cart = describe_units("fig5.14")
    assert cart["units"]["max_abs_input"] == "m/s"  # v_0, not the driver voltage u (V)
    assert cart["units"]["settling_time"] == "s" and cart["units"]["iae"] == "m·s"
    assert "max_abs_u" not in cart["units"] and "steps" not in cart["units"]
    assert cart["design_units"]["F_1"] == "1/s" and cart["design_units"]["T_f"] == "s"
    assert "closed_loop_poles" not in cart["design_units"]
    asked = describe_units("fig5.14", ["max_abs_u", "overshoot_pct"])
    assert asked["units"] == {"max_abs_u": "m/s", "overshoot_pct": "%", "stable": ""}
    assert describe_units("fig14.13")["units"]["max_abs_input"] == "V"
    assert "max_abs_u" in describe_units("fig5.14", legacy=True)["units"]


def test_the_label_says_which_signal_is_the_input() -> None:
    label = get_scenario("fig5.14").metric_info()["max_abs_u"]["label"]
    assert label["en"] == "largest input magnitude (velocity command v_0)"
    assert "v_0" in label["ja"]


def test_the_csv_has_design_columns_and_notes() -> None:
    spec = {"param_names": ["T_f"], "metrics": ["settling_time"]}
    rows = [{"params": {"T_f": 0.3}, "metrics": {"settling_time": None, "stable": True},
             "metric_notes": {"settling_time": "did not settle"},
             "design": {"T_f": 0.3, "K_a": 0.74}},
            {"params": {"T_f": 1.0}, "metrics": {"settling_time": 4.0, "stable": True},
             "metric_notes": {}, "design": {"T_f": 1.0, "K_a": 0.74}},
            {"params": {"T_f": 2.0}, "metrics": {"stable": None}, "error": "boom"}]
    table = list(csv.reader(io.StringIO(results_csv(spec, rows))))
    assert table[0] == ["T_f", "settling_time", "stable", "design.T_f", "design.K_a", "notes",
                        "error"]
    assert table[1] == ["0.3", "", "True", "0.3", "0.74", "settling_time: did not settle", ""]
    assert table[3][-1] == "boom" and table[3][-2] == ""


# ------------------------------------------------------------------ the store, old jobs


class ThreadEngine:
    """The batch chunks in a thread of this process (no pool)."""

    name = "thread"

    async def capacity(self) -> int:
        return 1

    async def run_chunk(self, scenario_id: str, pts: list[dict[str, Any]], fixed: Any,
                        plant: Any, duration: Any, metrics: Any, timeout: float
                        ) -> list[dict[str, Any]]:
        return await asyncio.to_thread(worker.run_batch_chunk, scenario_id, pts, fixed,
                                       plant, duration, metrics)

    async def close(self) -> None:
        pass


def test_an_old_job_resumes_with_its_old_names_and_points(tmp_path: Path) -> None:
    store = Store(f"sqlite:///{tmp_path / 'old.db'}")
    old_spec, old_points = OLD_POINTS[0]
    # a job stored before issue 17: no version, every metric, one row done (no notes)
    spec = {**old_spec, "scenario": "fig5.14", "params": {}, "plant": {}, "duration": SHORT,
            "metrics": None, "param_names": ["T_f"], "owner": ""}
    store.create_job("old", "fig5.14", spec, 3)
    store.add_results("old", [(0, old_points[0], {"max_abs_u": 0.015, "stable": True}, None)])

    async def resume() -> None:
        svc = BatchService(ThreadEngine(), store)  # type: ignore[arg-type]
        assert await svc.resume_unfinished() == 1
        await svc.wait()

    try:
        run_async(resume())
        job = store.get_job("old")
        assert job is not None and job["status"] == "done"
        rows = store.results("old")
        assert [r["params"] for r in rows] == old_points
        assert rows[0]["metric_notes"] == {} and rows[0]["design"] == {}  # an old row
        for r in rows[1:]:
            assert "max_abs_u" in r["metrics"] and "max_abs_input" not in r["metrics"]
            assert r["design"]["T_f"] == r["params"]["T_f"]
    finally:
        store.close()


# ------------------------------------------------------------------ over HTTP


def wait_done(client: TestClient, job: str, timeout: float = 120.0) -> dict[str, Any]:
    return app_support.wait_done(client, job, timeout)


def test_three_mistakes_over_http(client: TestClient) -> None:
    resp = client.post("/api/batch", json={"scenario": "fig5.14", **THREE_MISTAKES})
    assert resp.status_code == 422, resp.text
    fields = {e["field"] for e in resp.json()["detail"]}
    assert fields == {"T", "min", "overshot_pct"}, resp.json()


def test_a_study_over_http_is_self_describing(client: TestClient) -> None:
    resp = client.post("/api/batch", json={
        "scenario": "fig5.14", "duration": SHORT,
        "grid": {"T_f": {"logspace": [0.3, 3.0, 3]}},
        "metrics": ["settling_time", "max_abs_input", "max_abs_u"]})
    assert resp.status_code == 202, resp.text
    assert resp.json()["total"] == 3
    body = wait_done(client, resp.json()["job"])
    assert body["status"] == "done", body
    assert [r["params"]["T_f"] for r in body["results"]] == pytest.approx([0.3, 0.9487, 3.0],
                                                                          abs=1e-4)
    first = body["results"][0]
    assert first["metrics"]["settling_time"] is None
    assert "did not settle" in first["metric_notes"]["settling_time"]
    assert first["metric_notes_i18n"]["settling_time"]["id"] == "metrics.step_not_settled"
    assert first["design"]["F_1"] == 2.0 and first["metrics"]["max_abs_input"] == 0.015
    assert body["units"] == {"settling_time": "s", "max_abs_input": "m/s",
                             "max_abs_u": "m/s", "stable": ""}
    assert body["design_units"]["K_a"] == "" and body["design_units"]["F_1"] == "1/s"
    assert sims_points(body["plan"]) == [r["params"] for r in body["results"]]
    assert "owner" not in body["plan"]
    text = client.get(f"/api/batch/{body['job']}/results.csv").text
    table = list(csv.reader(io.StringIO(text)))
    assert table[0] == ["T_f", "settling_time", "max_abs_input", "max_abs_u", "stable",
                        "design.F_1", "design.T", "design.T_f", "design.K_a", "notes"]
    assert table[1][-1].startswith("settling_time: step at t=0.001 s: did not settle")


def test_seeded_log_samples_reproduce_in_process(client: TestClient) -> None:
    resp = client.post("/api/batch", json={
        "scenario": "fig5.14", "duration": SHORT, "n": 4, "seed": 17,
        "samples": {"T_f": {"min": 0.05, "max": 5.0, "log": True}},
        "metrics": ["overshoot_pct"]})
    assert resp.status_code == 202, resp.text
    body = wait_done(client, resp.json()["job"])
    assert body["seed"] == 17 and body["plan"]["samples"]["T_f"]["log"] is True
    here = sample_points({"T_f": {"min": 0.05, "max": 5.0, "log": True}}, 4, 17)
    assert [r["params"] for r in body["results"]] == here


def test_the_listing_of_an_anonymous_client(client: TestClient) -> None:
    job = client.post("/api/batch", json={"scenario": "fig5.14", "duration": SHORT,
                                          "grid": {"T_f": [0.4]}}).json()["job"]
    listed = client.get("/api/batch", params={"limit": 3})
    assert listed.status_code == 200
    items = listed.json()
    assert 1 <= len(items) <= 3 and items[0]["job"] == job  # newest first
    assert set(items[0]) == {"job", "scenario", "status", "done", "total", "created_at",
                             "updated_at"}
    assert client.get("/api/batch", params={"limit": 101}).status_code == 422
    assert client.get("/api/batch", params={"limit": 0}).status_code == 422
