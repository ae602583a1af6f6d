"""Lecture ch. 1 scenarios (being added)."""

SCENARIOS: tuple = ()
