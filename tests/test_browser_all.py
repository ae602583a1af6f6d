"""Every scenario page opens, draws its result against the lecture and logs no JS errors."""

from __future__ import annotations

import json
import urllib.request

import pytest
from browser_support import BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS


def _ids(base: str) -> list[str]:
    with urllib.request.urlopen(f"{base}/api/scenarios", timeout=10) as r:
        return [sc["id"] for sc in json.loads(r.read())]


def test_every_scenario_page_draws(server, page):
    ids = _ids(server)
    assert len(ids) >= 30
    failures = []
    for sid in ids:
        page.js_errors.clear()
        page.goto(f"{server}/scenario.html?id={sid}")
        try:
            page.wait_for_function(
                "() => document.querySelector('[data-testid=status]')?.dataset.state"
                " === 'ready'", timeout=RESULT_TIMEOUT)
        except Exception as exc:  # noqa: BLE001 - collect and report every page
            failures.append(f"{sid}: not ready ({type(exc).__name__})")
            continue
        drawn = page.evaluate(
            "() => [...document.querySelectorAll('.js-plotly-plot')]"
            ".map(d => (d.data || []).length).reduce((a, b) => a + b, 0)")
        if drawn == 0:
            failures.append(f"{sid}: no traces drawn")
        if page.js_errors:
            failures.append(f"{sid}: {page.js_errors}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("sid", ["fig2.4", "fig14.6"])
def test_lecture_reference_is_overlaid(server, page, sid):
    page.goto(f"{server}/scenario.html?id={sid}")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=status]')?.dataset.state === 'ready'",
        timeout=RESULT_TIMEOUT)
    roles = page.evaluate(
        "() => [...document.querySelectorAll('[data-testid=plot-main]')]"
        ".flatMap(d => (d.data || []).map(t => (t.meta || {}).role))")
    assert "current" in roles and "reference" in roles, roles
