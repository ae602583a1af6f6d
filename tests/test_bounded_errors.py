"""Oversized requests get one short error, found before any per-element work (issue 14).

Each attack of the issue's item 3 is sent: a grid of a million invalid values, 300 000
unknown parameters (REST and ``/ws/tune``), a samples dict of as many keys. The reply must
name the field and the allowed range and stay small; a reply listing many errors lists at
most ``MAX_ERRORS`` and counts the rest.
"""

from __future__ import annotations

import json

from fastapi.testclient import TestClient

from app.services.validation import MAX_ERRORS, capped_errors, error_entry
from sims.params import MAX_UNKNOWN_REPORTED


def test_a_million_value_grid_is_refused_before_it_is_read(client: TestClient) -> None:
    body = {"scenario": "fig5.14", "grid": {"T_f": ["bad"] * 1_000_000}}
    r = client.post("/api/batch", json=body)
    assert r.status_code == 413
    assert r.json()["detail"] == f"request body too large (at most {256 * 1024} bytes)"


def test_a_grid_over_the_run_limit_is_refused_by_its_size(client: TestClient) -> None:
    body = {"scenario": "fig5.14", "grid": {"T_f": ["bad"] * 6000}}
    r = client.post("/api/batch", json=body)
    assert r.status_code == 422
    assert len(r.content) < 2000, len(r.content)
    [err] = r.json()["detail"]
    assert err["field"] == "grid" and err["allowed"] == {"max": 5000}
    assert "6000 runs requested" in err["msg"]


def test_many_unknown_parameters_are_one_error(client: TestClient) -> None:
    params = {f"p{i}": 1 for i in range(5000)}  # ~50 KB: inside the 64 KiB body limit
    r = client.post("/api/scenarios/fig5.14/run", json={"params": params})
    assert r.status_code == 422
    assert len(r.content) < 4000, len(r.content)
    [err] = r.json()["detail"]
    assert "5000 fields that are not parameters" in err["msg"] and "T_f" in err["msg"]
    assert err["msg"].count(", p") == MAX_UNKNOWN_REPORTED - 1  # the first ones named
    with client.websocket_connect("/ws/tune") as ws:
        ws.send_text(json.dumps({"type": "run", "seq": 3, "scenario": "fig5.14",
                                 "params": params}))
        msg = ws.receive_json()
        assert msg["type"] == "error" and msg["seq"] == 3 and len(msg["detail"]) == 1


def test_a_few_unknown_parameters_are_still_listed_each(client: TestClient) -> None:
    r = client.post("/api/scenarios/fig5.14/run", json={"params": {"a": 1, "b": 2}})
    assert [e["field"] for e in r.json()["detail"]] == ["a", "b"]


def test_a_samples_dict_with_more_keys_than_parameters_is_one_error(client: TestClient
                                                                   ) -> None:
    samples = {f"p{i}": {"min": 0, "max": 1} for i in range(5000)}  # ~130 KB
    r = client.post("/api/batch", json={"scenario": "fig5.14", "samples": samples, "n": 5})
    assert r.status_code == 422
    assert len(r.content) < 2000
    [err] = r.json()["detail"]
    assert err["field"] == "samples" and "T_f" in err["allowed"]["known"]


def test_long_error_lists_are_capped_with_a_count() -> None:
    errors = [error_entry(["grid", "T_f", i], "bad", "must be a number") for i in range(120)]
    out = capped_errors(errors)
    assert len(out) == MAX_ERRORS + 1 and out[:MAX_ERRORS] == errors[:MAX_ERRORS]
    assert "70 more errors (120 in all" in out[-1]["msg"]
    assert capped_errors(errors[:3]) == errors[:3]


def test_a_grid_of_many_invalid_values_within_the_run_limit_lists_the_first(client: TestClient
                                                                           ) -> None:
    r = client.post("/api/batch", json={"scenario": "fig5.14", "grid": {"T_f": ["x"] * 4000}})
    assert r.status_code == 422
    detail = r.json()["detail"]
    assert len(detail) == MAX_ERRORS + 1 and "3950 more errors" in detail[-1]["msg"]
