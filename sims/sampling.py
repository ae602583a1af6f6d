"""The run points of a batch study: grids, their shorthands, seeded random samples.

This is the one implementation of a batch's points: the server (``POST /api/batch``,
:mod:`app.services.batch`) stores a job's normalized request and draws its points with
:func:`points`, and a study can draw the very same points in process::

    >>> from sims.sampling import points
    >>> plan = {"mode": "samples", "n": 3, "seed": 1,
    ...         "samples": {"T_f": {"min": 0.1, "max": 1.0}}}
    >>> [round(p["T_f"], 6) for p in points(plan)]
    [0.560639, 0.955417, 0.229744]

(``GET /api/batch/{job}`` returns a job's normalized request as ``plan``:
``points(status["plan"])`` are its points, in run order.)

A grid value per parameter is a list, or a shorthand whose ends are the parameter's
values themselves (not exponents)::

    >>> grid_values({"logspace": [0.1, 10.0, 3]})
    [0.1, 1.0, 10.0]
    >>> grid_values({"linspace": [0.0, 1.0, 5]})
    [0.0, 0.25, 0.5, 0.75, 1.0]

Random samples come from ``numpy.random.default_rng(seed)``, one column per parameter
in the order the parameters are given, each column drawn in one call. A uniform column
is ``rng.uniform(min, max, n)`` (``rng.integers(min, max, n, endpoint=True)`` for an
integer parameter) — exactly what the server has drawn since batch jobs exist, so a job
stored before log sampling came reproduces (and resumes) its old points. A log-uniform
column (``"log": true``) is ``exp(rng.uniform(log min, log max, n))``; an integer one
``floor(exp(rng.uniform(log min, log(max + 1), n)))`` (``P(k) ∝ log((k + 1)/k)``); both
need ``min > 0`` and are clipped to ``[min, max]`` against rounding.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .params import ParamError, did_you_mean

#: the grid shorthands: ``{"linspace": [a, b, n]}`` (n evenly spaced values from a to b)
#: and ``{"logspace": [a, b, n]}`` (n values evenly spaced in log from a to b, a, b > 0)
SHORTHANDS = ("linspace", "logspace")


def _error(loc: Sequence[Any], value: Any, msg: str, allowed: dict[str, Any] | None = None,
           field: str | None = None) -> dict[str, Any]:
    """An error entry in the shape of :class:`~sims.params.ParamError`'s."""
    dotted = ".".join(str(p) for p in loc)
    if field is None:
        field = next((str(p) for p in reversed(loc) if isinstance(p, str)), dotted)
    return {"loc": list(loc), "field": field, "value": value,
            "msg": f"{dotted}: {msg}" if dotted else msg, "allowed": allowed or {},
            "type": "value_error"}


def _number(x: Any) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)


def _count(x: Any) -> bool:
    return not isinstance(x, bool) and isinstance(x, int)


def grid_values(spec: Sequence[Any] | Mapping[str, Any], max_n: int | None = None,
                loc: Sequence[Any] = ("grid",)) -> list[Any]:
    """The values of one grid parameter: a list as it is, or a shorthand expanded.

    Parameters
    ----------
    spec : list or mapping
        A list of values (returned unchanged, unchecked: the scenario's parameter checks
        them), or ``{"linspace": [a, b, n]}`` / ``{"logspace": [a, b, n]}``. ``a`` and
        ``b`` are the first and last values themselves — also for ``logspace``, where
        they are not exponents (``[0.1, 10, 3]`` is 0.1, 1, 10) and must be > 0; ``n``
        is how many values (an integer ≥ 1; ``n = 1`` is ``[a]``). ``a > b`` gives a
        descending grid. The ends are exactly ``a`` and ``b``.
    max_n : int, optional
        Most values a shorthand may ask for (the most runs of a job).
    loc : sequence
        Where ``spec`` is in the request, for the error entries (``["grid", "T_f"]``).

    Returns
    -------
    list
        The values, in order (floats for a shorthand).

    Raises
    ------
    ParamError
        A shorthand that is not exactly one of :data:`SHORTHANDS` with ``[a, b, n]``
        (numbers, ``n`` an integer in ``1…max_n``, ``a, b > 0`` for ``logspace``); every
        mistake is one entry naming its place (``grid.T_f.logspace``).
    """
    if not isinstance(spec, Mapping):
        return list(spec)
    loc = list(loc)
    # every entry's field is the parameter's name (the last name of ``loc``), its loc
    # goes on to the shorthand's key and index: grid.T_f.logspace.2
    name = next((str(p) for p in reversed(loc) if isinstance(p, str)), None)
    errors: list[dict[str, Any]] = []

    def _entry(where: Sequence[Any], value: Any, msg: str,
               allowed: dict[str, Any] | None = None) -> dict[str, Any]:
        return _error(where, value, msg, allowed, name)

    shape = {"shorthands": [f'{{"{k}": [a, b, n]}}' for k in SHORTHANDS]}
    unknown = [k for k in spec if k not in SHORTHANDS]
    for key in unknown:
        near = did_you_mean(str(key), SHORTHANDS)
        hint = f"; did you mean {near!r}?" if near else ""
        errors.append(_entry([*loc, str(key)], spec[key], f"is not a grid shorthand "
                             f"(known: {list(SHORTHANDS)}){hint}",
                             {**shape, "known": list(SHORTHANDS), "did_you_mean": near}))
    kinds = [k for k in SHORTHANDS if k in spec]
    if len(kinds) != 1:
        if not unknown:
            errors.append(_entry(loc, dict(spec), "a grid shorthand names exactly one of "
                                 f"{list(SHORTHANDS)}", shape))
        raise ParamError(errors)
    kind = kinds[0]
    where = [*loc, kind]
    args = spec[kind]
    if not isinstance(args, (list, tuple)) or len(args) != 3:
        errors.append(_entry(where, args, "must be [a, b, n]: the first value, the last "
                             "value and how many values", shape))
        raise ParamError(errors)
    a, b, n = args
    for i, end in ((0, a), (1, b)):
        if not _number(end):
            errors.append(_entry([*where, i], end, f"{end!r} must be a finite number "
                                 f"(the {'first' if i == 0 else 'last'} value)"))
        elif kind == "logspace" and end <= 0:
            errors.append(_entry([*where, i], end, f"{end!r} must be > 0: the ends of a "
                                 "logspace are the values themselves (not exponents), "
                                 "evenly spaced in log", {"exclusive_min": 0}))
    bounds = {"min": 1, **({"max": max_n} if max_n is not None else {})}
    if not _count(n):
        errors.append(_entry([*where, 2], n, f"{n!r} must be an integer (how many values)",
                             bounds))
    elif n < 1:
        errors.append(_entry([*where, 2], n, f"{n} values: must be at least 1", bounds))
    elif max_n is not None and n > max_n:
        errors.append(_entry([*where, 2], n, f"{n} values: at most {max_n} runs are "
                             "allowed per job", bounds))
    if errors:
        raise ParamError(errors)
    a, b = float(a), float(b)
    values = np.geomspace(a, b, n) if kind == "logspace" else np.linspace(a, b, n)
    out = [float(v) for v in values]
    out[0] = a
    if n > 1:
        out[-1] = b
    return out


def sample_points(samples: Mapping[str, Mapping[str, Any]], n: int, seed: int
                  ) -> list[dict[str, Any]]:
    """``n`` seeded random points, the server's way.

    Parameters
    ----------
    samples : mapping
        Per parameter ``{"min", "max", "kind"?: "float" | "int", "log"?: bool}``
        (``kind`` default ``"float"``, ``log`` default false), in the order the columns
        are drawn. Bounds are inclusive; an ``int`` column draws integers.
    n : int
        How many points.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    list of dict
        ``[{param: value}, ...]``, ``n`` points (floats, or ints for an ``int`` column).

    Raises
    ------
    ValueError
        ``min > max``, a log column with ``min <= 0``, an unknown ``kind`` or ``n < 0``
        (the server reports these as named 422 entries before it draws).

    Examples
    --------
    >>> pts = sample_points({"T_f": {"min": 0.01, "max": 10.0, "log": True},
    ...                      "N": {"min": 1, "max": 9, "kind": "int"}}, n=2, seed=7)
    >>> [sorted(p) for p in pts]
    [['N', 'T_f'], ['N', 'T_f']]
    """
    n = int(n)
    if n < 0:
        raise ValueError(f"n = {n} must be at least 0")
    rng = np.random.default_rng(int(seed))
    columns: dict[str, list[Any]] = {}
    for key, r in samples.items():
        kind = r.get("kind", "float")
        log = bool(r.get("log", False))
        lo, hi = r["min"], r["max"]
        if kind not in ("float", "int"):
            raise ValueError(f"{key}: kind {kind!r} is neither 'float' nor 'int'")
        if lo > hi:
            raise ValueError(f"{key}: min {lo!r} exceeds max {hi!r}")
        if log and lo <= 0:
            raise ValueError(f"{key}: log sampling needs min > 0, not {lo!r}")
        if kind == "int":
            if log:
                ilo, ihi = int(lo), int(hi)
                drawn = np.floor(np.exp(rng.uniform(math.log(ilo), math.log(ihi + 1), n)))
                columns[key] = [int(v) for v in np.clip(drawn, ilo, ihi)]
            else:  # the draw of every job stored before log sampling: keep it as it is
                columns[key] = [int(v) for v in rng.integers(int(lo), int(hi), n,
                                                             endpoint=True)]
        elif log:
            drawn = np.exp(rng.uniform(math.log(lo), math.log(hi), n))
            columns[key] = [float(v) for v in np.clip(drawn, lo, hi)]
        else:  # likewise unchanged
            columns[key] = [float(v) for v in rng.uniform(lo, hi, n)]
    return [{k: columns[k][i] for k in columns} for i in range(n)]


def grid_points(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The cartesian product of a grid of values, the last parameter varying fastest."""
    keys = list(grid)
    return [dict(zip(keys, combo, strict=True))
            for combo in itertools.product(*(list(grid[k]) for k in keys))]


def points(spec: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The swept parameter values of every run of a batch job, in run order.

    Parameters
    ----------
    spec : mapping
        A normalized batch request (a job's ``plan``): ``{"mode": "grid", "grid":
        {param: [values]}}`` (shorthands are expanded too) or ``{"mode": "samples",
        "samples": {param: {"min", "max", "kind"?, "log"?}}, "n", "seed"}``.

    Returns
    -------
    list of dict
        One ``{param: value}`` per run.
    """
    if spec["mode"] == "grid":
        return grid_points({k: grid_values(v) for k, v in spec["grid"].items()})
    return sample_points(spec["samples"], int(spec["n"]), int(spec["seed"]))


__all__ = ["SHORTHANDS", "grid_points", "grid_values", "points", "sample_points"]
