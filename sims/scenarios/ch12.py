"""Lecture ch. 12 scenarios (being added)."""

SCENARIOS: tuple = ()
