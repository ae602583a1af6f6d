"""Control Lab simulation library: plants, blocks, designs, controllers, scenarios.

Runs without the web app::

    from sims import run
    r = run("fig5.14", T_f=0.3)
    r.metrics["overshoot_pct"]
"""

# first: numba's kernel cache is keyed by these sources before any kernel is defined
from . import _numba_cache  # noqa: F401, I001
from .params import ParamError
from .runner import RunResult, run
from .scenarios import get_scenario, list_scenarios

__all__ = ["ParamError", "RunResult", "get_scenario", "list_scenarios", "run"]
