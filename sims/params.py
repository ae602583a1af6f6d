"""Tunable parameters of a scenario and their validation.

Every number a user can send is declared here with its lecture default, its allowed
range and its unit, so the API, the UI and the batch runner validate against one source.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .poles import as_complex, conjugate_closed


@dataclass(frozen=True)
class Text:
    """A short text in Japanese (first) and English."""

    ja: str
    en: str

    def to_dict(self) -> dict[str, str]:
        return {"ja": self.ja, "en": self.en}


@dataclass(frozen=True)
class Param:
    """One tunable parameter.

    Parameters
    ----------
    name : str
        The lecture's symbol in ASCII (``T_f``, ``v_max``).
    value : float | int | bool | str
        Lecture default.
    min, max : float, optional
        Inclusive allowed range for ``float``/``int`` kinds.
    unit : str
        Unit shown beside the input (``"s"``, ``"m/s"``, ``""``).
    label : Text
        What the parameter is, ja/en.
    kind : {"float", "int", "bool", "choice", "poles", "diag"}
        Wire kind per ``api.md``. A ``poles`` value is a list of ``count`` complex
        numbers ``[re, im]``, closed under conjugation, with real parts in
        ``[min, max]`` and ``|im| <= imag_max``. A ``diag`` value is the diagonal of a
        weight matrix (``Q`` of (8.13)): ``count`` numbers in ``[min, max]``.
    choices : tuple of str, optional
        Allowed values for ``choice``.
    choice_labels : mapping of str to Text, optional
        What each choice value means, ja/en (every value of a ``choice`` needs one).
    source : str
        Equation or figure the default comes from, e.g. ``"(5.24)"``.
    step : float, optional
        Suggested slider step for the UI.
    log : bool
        Whether the UI slider should move on a log scale.
    count : int
        Number of poles of a ``poles`` parameter (the number of states they place), or of
        entries of a ``diag`` one.
    imag_max : float, optional
        Largest ``|im|`` of a ``poles`` parameter.
    entries : tuple of str
        What each entry of a ``diag`` weighs (the state's symbols, ``("q", "x_i")``).
    log_min : float, optional
        Smallest positive value of a log slider whose ``min`` is 0 (a ``diag`` weight
        may be 0: the slider's left end).
    """

    name: str
    value: Any
    min: float | None = None
    max: float | None = None
    unit: str = ""
    label: Text = field(default_factory=lambda: Text("", ""))
    kind: str = "float"
    choices: tuple[str, ...] = ()
    source: str = ""
    step: float | None = None
    log: bool = False
    choice_labels: Mapping[str, Text] = field(default_factory=dict)
    count: int = 0
    imag_max: float | None = None
    entries: tuple[str, ...] = ()
    log_min: float | None = None

    def __post_init__(self) -> None:
        if self.kind == "diag" and (len(self.entries) != self.count
                                    or len(self.value) != self.count):
            raise ValueError(f"param {self.name}: a diag needs count entries and values")
        unknown = set(self.choice_labels) - set(self.choices)
        if unknown:
            raise ValueError(f"param {self.name}: labels of unknown choices {sorted(unknown)}")

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "name": self.name,
            "value": self.value,
            "unit": self.unit,
            "label": self.label.to_dict(),
            "kind": self.kind,
        }
        if self.kind in ("float", "int"):
            out["min"] = self.min
            out["max"] = self.max
            if self.step is not None:
                out["step"] = self.step
            out["log"] = self.log
        if self.kind == "poles":
            out.update(min=self.min, max=self.max, count=self.count, imag_max=self.imag_max)
        if self.kind == "diag":
            out.update(min=self.min, max=self.max, count=self.count, log=self.log,
                       entries=list(self.entries))
            if self.log_min is not None:
                out["log_min"] = self.log_min
        if self.kind == "choice":
            out["choices"] = list(self.choices)
            out["choice_labels"] = {c: self.choice_labels[c].to_dict() for c in self.choices
                                    if c in self.choice_labels}
        if self.source:
            out["source"] = self.source
        return out

    def coerce(self, raw: Any, loc: str) -> Any:
        """Return ``raw`` converted to this parameter's kind, or raise ParamError."""
        allowed = self.allowed()
        if self.kind == "bool":
            if isinstance(raw, bool):
                return raw
            raise ParamError([_err(loc, raw, "must be true or false", allowed)])
        if self.kind == "choice":
            if isinstance(raw, str) and raw in self.choices:
                return raw
            raise ParamError([_err(loc, raw, f"must be one of {list(self.choices)}", allowed)])
        if self.kind == "poles":
            return self._coerce_poles(raw, loc, allowed)
        if self.kind == "diag":
            return self._coerce_diag(raw, loc, allowed)
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ParamError([_err(loc, raw, "must be a number", allowed)])
        value = float(raw)
        if not math.isfinite(value):
            raise ParamError([_err(loc, raw, "must be a finite number", allowed)])
        if self.kind == "int":
            if value != int(value):
                raise ParamError([_err(loc, raw, "must be an integer", allowed)])
            value = int(value)
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        if not lo <= value <= hi:
            raise ParamError(
                [_err(loc, raw, f"must be between {self.min} and {self.max} {self.unit}".rstrip(),
                      allowed)]
            )
        return value

    def _coerce_poles(self, raw: Any, loc: str, allowed: dict[str, Any]) -> list[list[float]]:
        """``raw`` as ``[[re, im], …]``: a list of ``count`` numbers or pairs of numbers."""
        def number(x: Any) -> bool:
            return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)

        shape = "must be a list of complex numbers [re, im]"
        if not isinstance(raw, (list, tuple)):
            raise ParamError([_err(loc, raw, shape, allowed)])
        pairs: list[list[float]] = []
        for item in raw:
            if number(item):
                pairs.append([float(item), 0.0])
            elif (isinstance(item, (list, tuple)) and len(item) == 2
                  and all(number(x) for x in item)):
                pairs.append([float(item[0]), float(item[1])])
            else:
                raise ParamError([_err(loc, raw, f"{shape}; {item!r} is not one", allowed)])
        if len(pairs) != self.count:
            raise ParamError([_err(loc, raw, f"must have exactly {self.count} poles, not "
                                             f"{len(pairs)}", allowed)])
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        im_max = math.inf if self.imag_max is None else self.imag_max
        for re, im in pairs:
            if not (lo <= re <= hi and abs(im) <= im_max):
                raise ParamError([_err(
                    loc, raw, f"has the pole {re:g}{im:+g}j: real parts must be between "
                              f"{self.min} and {self.max} {self.unit}, |imaginary parts| at "
                              f"most {self.imag_max} {self.unit}".rstrip(), allowed)])
        if not conjugate_closed(as_complex(pairs)):
            raise ParamError([_err(loc, raw, "must pair every complex pole with its "
                                             "conjugate (re, −im)", allowed)])
        return pairs

    def _coerce_diag(self, raw: Any, loc: str, allowed: dict[str, Any]) -> list[float]:
        """``raw`` as a list of ``count`` numbers in ``[min, max]``."""
        if not isinstance(raw, (list, tuple)) or not all(
                not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)
                for x in raw):
            raise ParamError([_err(loc, raw, "must be a list of numbers (the diagonal)",
                                   allowed)])
        if len(raw) != self.count:
            raise ParamError([_err(loc, raw, f"must have exactly {self.count} entries "
                                             f"({', '.join(self.entries)}), not {len(raw)}",
                                   allowed)])
        lo = -math.inf if self.min is None else self.min
        hi = math.inf if self.max is None else self.max
        for name, x in zip(self.entries, raw, strict=True):
            if not lo <= x <= hi:
                raise ParamError([_err(loc, raw, f"has the entry {name} = {x:g}: every entry "
                                                 f"must be between {self.min} and {self.max}",
                                       allowed)])
        return [float(x) for x in raw]

    def allowed(self) -> dict[str, Any]:
        if self.kind == "diag":
            return {"count": self.count, "min": self.min, "max": self.max,
                    "entries": list(self.entries), "unit": self.unit}
        if self.kind == "poles":
            return {"count": self.count, "min": self.min, "max": self.max,
                    "imag_max": self.imag_max, "unit": self.unit, "conjugate_pairs": True}
        if self.kind in ("float", "int"):
            return {"min": self.min, "max": self.max, "unit": self.unit}
        if self.kind == "choice":
            return {"choices": list(self.choices)}
        return {"type": "bool"}


def _err(loc: str, value: Any, msg: str, allowed: dict[str, Any]) -> dict[str, Any]:
    field_name = loc.split(".")[-1]
    return {
        "loc": loc.split("."),
        "field": field_name,
        "value": value if _jsonable(value) else repr(value),
        "msg": f"{loc}: {value!r} {msg}",
        "allowed": allowed,
    }


def _jsonable(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    return isinstance(value, (int, str, bool, type(None)))


class ParamError(ValueError):
    """Invalid user input: carries one entry per bad field.

    Each entry has ``loc`` (path such as ``["params", "T_f"]``), ``field``, ``value``,
    ``msg`` (names field, value and range) and ``allowed`` (the range or choices).
    """

    def __init__(self, errors: list[dict[str, Any]]):
        self.errors = errors
        super().__init__("; ".join(e["msg"] for e in errors))


def did_you_mean(name: str, known: Iterable[str]) -> str | None:
    """The known name closest to a misspelled ``name`` (``difflib``), or None.

    >>> did_you_mean("overshot_pct", ["overshoot_pct", "rise_time"])
    'overshoot_pct'
    >>> did_you_mean("t_f", ["T_f", "T"])
    'T_f'
    """
    names = [str(k) for k in known]
    by_lower: dict[str, str] = {}
    for k in names:
        by_lower.setdefault(k.lower(), k)
    if name.lower() in by_lower:
        return by_lower[name.lower()]
    near = difflib.get_close_matches(name.lower(), list(by_lower), n=1, cutoff=0.6)
    return by_lower[near[0]] if near else None


def unknown_name(kind: str, name: str, known: Iterable[str]) -> tuple[str, dict[str, Any]]:
    """The message and ``allowed`` of an unknown ``name``: ``is not <kind>; did you mean
    'T_f'? known: [...]`` and ``{"known": [...], "did_you_mean": "T_f" or None}``."""
    names = sorted(str(k) for k in known)
    near = did_you_mean(name, names)
    hint = f"did you mean {near!r}? " if near else ""
    return (f"is not {kind}; {hint}known: {names}",
            {"known": names, "did_you_mean": near})


MAX_UNKNOWN_REPORTED = 10  # more unknown fields than this are reported as one error


def validate(
    specs: tuple[Param, ...], given: dict[str, Any] | None, section: str
) -> dict[str, Any]:
    """Merge ``given`` over the defaults of ``specs``, validating every field.

    Raises
    ------
    ParamError
        Listing every unknown or invalid field of ``given`` (more than
        :data:`MAX_UNKNOWN_REPORTED` unknown fields: one error naming the first of them).
    """
    by_name = {p.name: p for p in specs}
    values = {p.name: p.value for p in specs}
    errors: list[dict[str, Any]] = []
    if given is None:
        return values
    if not isinstance(given, dict):
        raise ParamError([_err(section, given, "must be an object", {})])
    unknown = [k for k in given if k not in by_name]
    if len(unknown) > MAX_UNKNOWN_REPORTED:  # one error, not one (with the known list) each
        first = ", ".join(map(str, unknown[:MAX_UNKNOWN_REPORTED]))
        raise ParamError([_err(section, f"{len(given)} fields",
                               f"has {len(unknown)} fields that are not parameters of this "
                               f"scenario (first: {first}); known: {sorted(by_name)}",
                               {"known": sorted(by_name)})])
    for key, raw in given.items():
        loc = f"{section}.{key}"
        spec = by_name.get(key)
        if spec is None:
            msg, allowed = unknown_name("a parameter of this scenario", str(key), by_name)
            errors.append(_err(loc, raw, msg, allowed))
            continue
        try:
            values[key] = spec.coerce(raw, loc)
        except ParamError as exc:
            errors.extend(exc.errors)
    if errors:
        raise ParamError(errors)
    return values
