"""Lecture ch. 13 scenarios (being added)."""

SCENARIOS: tuple = ()
