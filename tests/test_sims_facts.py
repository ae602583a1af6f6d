"""Every numeric lecture fact declared by a scenario holds for the computed value."""

import pytest

from sims import list_scenarios
from sims.facts import check

NUMERIC = [(sc.id, f.id) for sc in list_scenarios() for f in sc.facts
           if f.key and f.value is not None]


@pytest.mark.parametrize("scenario_id,fact_id", NUMERIC)
def test_numeric_fact_holds(scenario_id, fact_id):
    (result,) = [c for c in check(scenario_id) if c.fact.id == fact_id]
    assert result.ok, (result.fact.text.en, result.fact.value, result.computed)


def test_there_are_numeric_facts_for_every_chapter():
    chapters = {sc.chapter for sc in list_scenarios() for f in sc.facts if f.value is not None}
    assert {4, 5} <= chapters
