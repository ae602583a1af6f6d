"""Lecture ch. 3 scenarios (being added)."""

SCENARIOS: tuple = ()
