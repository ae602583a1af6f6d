"""Which devices can run a scenario: the ``hardware`` field of the scenario summaries.

``{"runnable": bool, "virtual": ["virtual:cart", ...]}``: whether a real device with the
firmware this app ships runs the scenario at its default parameters, and which virtual
devices' ports do. Computed by :func:`hardware.upload.support` (the same
:func:`~hardware.upload.build_upload` a run goes through, against
:func:`~hardware.upload.firmware_hello`), once per scenario and process: building every
scenario takes about a second with a warm numba cache, so callers in the event loop run
:func:`all_scenarios_hardware` in a thread.
"""

from __future__ import annotations

import logging
import threading
from typing import Any

from hardware.upload import support

from .service import VIRTUAL_PREFIX

log = logging.getLogger(__name__)

_cache: dict[str, tuple[bool, tuple[str, ...]]] = {}
_lock = threading.Lock()


def scenario_hardware(scenario_id: str) -> dict[str, Any]:
    """The ``hardware`` field of one scenario (``scenario_id`` is a scenario's own id)."""
    with _lock:
        hit = _cache.get(scenario_id)
    if hit is None:
        try:
            real, kinds = support(scenario_id)
        except Exception:  # noqa: BLE001 - a broken scenario must not hide the others
            log.exception("cannot decide whether scenario %s runs on a device", scenario_id)
            real, kinds = False, []
        hit = (real, tuple(VIRTUAL_PREFIX + k for k in kinds))
        with _lock:
            _cache[scenario_id] = hit
    return {"runnable": hit[0], "virtual": list(hit[1])}


def all_scenarios_hardware(scenario_ids: list[str]) -> dict[str, dict[str, Any]]:
    """:func:`scenario_hardware` of each id."""
    return {sid: scenario_hardware(sid) for sid in scenario_ids}
