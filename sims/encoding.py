"""One JSON encoding for every path: runs, batch rows, hardware records, websockets.

The convention, everywhere: NaN and ±inf are ``null`` (a metric that does not apply, a
limit that is not set, a diverged sample); numpy arrays and scalars are JSON arrays and
numbers; complex numbers are ``[re, im]``. Plotted signals go on the wire as float32 — a
plot cannot show more than 7 digits, and the reply is half as long — while metrics,
design values and facts keep every digit of float64.

:func:`dumps` gives the bytes (orjson: ~20x the stdlib on a 50 k-sample run) and is what
the app sends; :func:`clean` gives the same value as plain Python objects (what
``RunResult.to_dict()`` returns to Python users and tests).

Examples
--------
>>> import math, numpy as np
>>> dumps({"overshoot_pct": math.nan, "y": plot_array(np.array([0.1, math.inf]))})
b'{"overshoot_pct":null,"y":[0.1,null]}'
>>> clean({"pole": complex(-2, 1), "gain": np.float64(0.5)})
{'pole': [-2.0, 1.0], 'gain': 0.5}
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import orjson

_OPTIONS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS


def _default(value: Any) -> Any:
    """What orjson does not know natively."""
    if isinstance(value, complex):
        return [value.real, value.imag]
    if isinstance(value, np.ndarray):  # non-contiguous or of an unsupported dtype
        if np.iscomplexobj(value):
            return np.stack([value.real, value.imag], axis=-1)
        return np.ascontiguousarray(value, dtype=float)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    raise TypeError(f"not JSON-encodable: {type(value).__name__}")


def dumps(value: Any) -> bytes:
    """``value`` as JSON bytes under the module's convention (NaN/inf → null)."""
    return orjson.dumps(value, default=_default, option=_OPTIONS)


def plot_array(a: Any) -> np.ndarray:
    """A signal as it goes on the wire: a contiguous float32 array."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64), dtype=np.float32)


def clean(value: Any) -> Any:
    """``value`` as plain Python objects under the module's convention."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return clean(np.stack([value.real, value.imag], axis=-1))
        return clean(value.tolist())
    if isinstance(value, complex):
        return [clean(value.real), clean(value.imag)]
    if isinstance(value, np.generic):
        return clean(value.item())
    if isinstance(value, dict):
        return {(k if isinstance(k, str) else str(k)): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [clean(v) for v in value]
    return value
