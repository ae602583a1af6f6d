"""A scenario page draws its result against the lecture's own (the reference overlaid).

That every scenario page opens, draws and logs no JS error is checked where every page is
loaded anyway: the layout sweep (English) and the Japanese walk, on both screens
(``browser_layout.scenario_layout_problems``).
"""

from __future__ import annotations

import pytest
from browser_support import BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS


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
