"""REST API: health, scenario list/detail, runs, validation errors, timeouts."""

from __future__ import annotations

from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app

FIG5 = ["fig5.3", "fig5.6", "fig5.8", "fig5.10", "fig5.12", "fig5.14"]
SHORT = {"duration": 2.0, "max_points": 50}


def run(client: TestClient, sid: str, **body: Any) -> Any:
    return client.post(f"/api/scenarios/{sid}/run", json=body)


def assert_names(resp: Any, *fields: str) -> list[dict[str, Any]]:
    """A 422 whose entries name each of ``fields`` (field, value, msg)."""
    assert resp.status_code == 422, resp.text
    detail = resp.json()["detail"]
    assert isinstance(detail, list) and detail
    for entry in detail:
        assert {"loc", "field", "value", "msg"} <= set(entry)
    named = {e["field"] for e in detail}
    for f in fields:
        assert f in named, (f, detail)
    return detail


def test_health(client: TestClient) -> None:
    body = client.get("/api/health").json()
    assert body["status"] == "ok"
    assert body["version"]
    assert body["scenarios"] >= len(FIG5)


def test_scenario_list(client: TestClient) -> None:
    items = client.get("/api/scenarios").json()
    by_id = {s["id"]: s for s in items}
    for sid in FIG5:
        s = by_id[sid]
        assert s["params"] and {"name", "value", "kind", "label"} <= set(s["params"][0])
        assert s["signals"] and s["dt"] > 0 and s["duration"] > 0
    t_f = next(p for p in by_id["fig5.14"]["params"] if p["name"] == "T_f")
    assert t_f["min"] < t_f["value"] < t_f["max"]


def test_scenario_detail(client: TestClient) -> None:
    d = client.get("/api/scenarios/fig5.14").json()
    assert d["id"] == "fig5.14"
    assert d["description"]["en"] and d["description"]["ja"]
    assert isinstance(d["facts"], list) and d["facts"]
    assert d["plant_params"] and d["signal_info"]


def test_figure_alias_resolves(client: TestClient) -> None:
    multi = [s for s in client.get("/api/scenarios").json() if len(s["figures"]) > 1]
    assert multi, "fig4.12 draws figs. 4.12 and 4.13"
    sc = multi[0]
    assert client.get("/api/scenarios/fig4.13").json()["id"] == "fig4.12"
    alias = f"fig{sc['figures'][-1]}"
    assert alias != sc["id"]
    assert client.get(f"/api/scenarios/{alias}").json()["id"] == sc["id"]


def test_unknown_scenario_404(client: TestClient) -> None:
    for resp in (client.get("/api/scenarios/fig99.1"), run(client, "fig99.1", **SHORT)):
        assert resp.status_code == 404
        assert "fig99.1" in resp.json()["detail"]


def test_run_keys_and_reference(client: TestClient) -> None:
    resp = run(client, "fig5.14", params={"T_f": 0.3}, with_reference=True, **SHORT)
    assert resp.status_code == 200, resp.text
    body = resp.json()
    for key in ("scenario", "params", "design", "t", "signals", "metrics", "diverged_at",
                "reference"):
        assert key in body
    assert body["scenario"] == "fig5.14"
    assert body["params"]["T_f"] == 0.3
    assert 0 < len(body["t"]) <= 50
    assert all(len(v) == len(body["t"]) for v in body["signals"].values())
    assert {"r", "y"} <= set(body["signals"])
    assert body["metrics"]["stable"] is True
    assert "F_1" in body["design"] and body["design"]["closed_loop_poles"]
    assert all(len(p) == 2 for p in body["design"]["closed_loop_poles"])
    ref = body["reference"]
    assert {"params", "t", "signals", "metrics"} <= set(ref)
    assert ref["params"]["T_f"] != 0.3


def test_run_without_reference_and_empty_body(client: TestClient) -> None:
    body = run(client, "fig5.14", **SHORT).json()
    assert "reference" not in body
    resp = client.post("/api/scenarios/fig5.14/run")
    assert resp.status_code == 200
    assert resp.json()["duration"] == client.get("/api/scenarios/fig5.14").json()["duration"]


def test_422_out_of_range_names_range(client: TestClient) -> None:
    [entry] = assert_names(run(client, "fig5.14", params={"T_f": -1}, **SHORT), "T_f")
    assert entry["value"] == -1
    assert entry["allowed"]["min"] == 0.01 and entry["allowed"]["max"] == 10.0
    assert "0.01" in entry["msg"] and "10" in entry["msg"] and "T_f" in entry["msg"]


@pytest.mark.parametrize(("body", "field"), [
    ({"params": {"T_f": "fast"}}, "T_f"),            # wrong type
    ({"params": {"T_x": 1.0}}, "T_x"),               # unknown param
    ({"plant": {"friction_x": 1.0}}, "friction_x"),  # unknown plant setting
    ({"plant": {"dead_zone": 5.0}}, "dead_zone"),    # plant out of range
    ({"duration": -3.0}, "duration"),                # bad duration
    ({"duration": "long"}, "duration"),              # duration of the wrong type
    ({"max_points": 3}, "max_points"),               # bad max_points
    ({"max_points": 2.5}, "max_points"),             # max_points not an integer
    ({"params": [1, 2]}, "params"),                  # params not an object
    ({"params": "T_f=1"}, "params"),
    ({"with_reference": "yes"}, "with_reference"),
    ({"bogus": 1}, "bogus"),                         # unknown top-level field
])
def test_422_each_field_kind(client: TestClient, body: dict[str, Any], field: str) -> None:
    detail = assert_names(run(client, "fig5.14", **body), field)
    assert any(field in e["msg"] for e in detail)


def test_422_lists_every_bad_field(client: TestClient) -> None:
    resp = run(client, "fig5.14", params={"T_f": 0, "T": 99}, plant={"nope": 1}, duration=1e9)
    assert_names(resp, "T_f", "T", "nope", "duration")


def test_unstable_design_is_not_an_error(client: TestClient) -> None:
    resp = run(client, "fig5.3", params={"T": 0.0001}, duration=5.0, max_points=50)
    assert resp.status_code == 200, resp.text
    body = resp.json()
    assert body["metrics"]["stable"] is False
    assert body["diverged_at"] is not None and body["diverged_at"] > 0
    # nothing broke: the server still simulates
    again = run(client, "fig5.3", **SHORT)
    assert again.status_code == 200 and again.json()["metrics"]["stable"] is True
    assert client.get("/api/health").json()["status"] == "ok"


def test_vendor_plotly_served_locally(client: TestClient) -> None:
    """plotly.js comes from this server: the cartesian bundle every page with plots loads."""
    resp = client.get("/vendor/plotly/plotly-cartesian.min.js")
    assert resp.status_code == 200
    assert "javascript" in resp.headers["content-type"]
    assert b"plotly.js (cartesian - minified) v4." in resp.content[:200]
    for page in ("/scenario.html", "/hardware.html", "/lab/demo.html"):
        assert '<script src="/vendor/plotly/plotly-cartesian.min.js"' in client.get(page).text


def test_frontend_mounted_after_api(client: TestClient, app_settings: Settings) -> None:
    assert (app_settings.frontend_dir / "index.html").is_file()
    resp = client.get("/")
    assert resp.status_code == 200 and "html" in resp.headers["content-type"]
    assert client.get("/api/health").json()["status"] == "ok"


@pytest.mark.slow
def test_timeout_504_and_pool_replaced(tmp_path: Any) -> None:
    # a cold worker (spawn + import + JIT) cannot answer within 50 ms
    settings = Settings(data_dir=tmp_path, workers=1, batch_workers=1, run_timeout=0.05,
                        warm_scenarios=())
    with TestClient(create_app(settings)) as c:
        pool = c.app.state.pool
        resp = run(c, "fig5.3", **SHORT)
        assert resp.status_code == 504
        assert "time limit" in resp.json()["detail"]
        assert pool.replacements == 1
        pool.timeout = 60.0
        resp = run(c, "fig5.3", **SHORT)
        assert resp.status_code == 200, resp.text
