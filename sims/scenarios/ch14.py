"""Lecture ch. 14 scenarios (being added)."""

SCENARIOS: tuple = ()
