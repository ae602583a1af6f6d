"""Lecture ch. 2 scenarios (being added)."""

SCENARIOS: tuple = ()
