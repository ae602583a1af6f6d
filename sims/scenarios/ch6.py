"""Lecture ch. 6 scenarios (being added)."""

SCENARIOS: tuple = ()
