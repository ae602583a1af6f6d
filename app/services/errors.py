"""Errors the services raise and the routers map to HTTP statuses."""

from __future__ import annotations


class ScenarioNotFoundError(LookupError):
    """No scenario answers to this id (HTTP 404)."""

    def __init__(self, scenario_id: str):
        self.scenario_id = scenario_id
        super().__init__(f"unknown scenario {scenario_id!r}")


class SimulationTimeoutError(TimeoutError):
    """A simulation exceeded its time limit (HTTP 504)."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        super().__init__(f"simulation exceeded the time limit of {seconds:g} s and was "
                         f"stopped; try a shorter duration")


class WorkerUnavailableError(RuntimeError):
    """The worker pool broke and the request could not be completed (HTTP 503)."""
