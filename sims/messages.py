"""Server notes with message ids: one table, both languages built from the same numbers.

Every note a run returns (why a metric is ``null``, why ``stable`` is false, why an
identification could not be read off the record) is a :class:`Message`: an id from
:data:`MESSAGES` and its parameters. Its English and Japanese texts are built from the
table, the parameters formatted once (the format declared with the id) so that both
languages show the same digits::

    >>> m = message("metrics.diverged", t=0.0051234)
    >>> m.en
    'simulation diverged at t=0.005123 s'
    >>> m.ja
    't = 0.005123 s でシミュレーションが発散した'

The English text of a note is the one the wire has always carried (``metric_notes``); the
id and both texts go in ``metric_notes_i18n`` (docs/api.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class MessageSpec:
    """One message id: its English and Japanese templates and how numbers are formatted.

    Parameters
    ----------
    id : str
        ``area.name`` (``metrics.diverged``).
    en, ja : str
        :meth:`str.format` templates naming the parameters (``{t}``).
    formats : mapping of str to str
        Format spec per parameter (``{"t": ".4g"}``); a number without one is ``g``.
    """

    id: str
    en: str
    ja: str
    formats: Mapping[str, str] = field(default_factory=dict)

    def render(self, params: Mapping[str, Any]) -> tuple[str, str]:
        """``(en, ja)`` with the parameters formatted once for both languages."""
        shown = {k: _format(v, self.formats.get(k, "g")) for k, v in params.items()}
        return self.en.format(**shown), self.ja.format(**shown)


def _format(value: Any, spec: str) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    return format(value, spec)


def _table(*specs: MessageSpec) -> dict[str, MessageSpec]:
    out: dict[str, MessageSpec] = {}
    for spec in specs:
        if spec.id in out:
            raise ValueError(f"duplicate message id {spec.id}")
        out[spec.id] = spec
    return out


_T3 = {"t": ".3g"}
_T4 = {"t": ".4g"}

#: every message a run can return, by id
MESSAGES: dict[str, MessageSpec] = _table(
    # ---------------------------------------------------------------- metrics (sims.metrics)
    MessageSpec("metrics.too_few_samples", "fewer than two samples",
                "サンプルが 2 点未満のため計算できない"),
    MessageSpec("metrics.input_not_finite", "the input has no finite sample",
                "入力に有限の値のサンプルが 1 つもない"),
    MessageSpec("metrics.run_ends_before_disturbance", "the run ends before the disturbance",
                "外乱が加わる前にシミュレーションが終わる"),
    MessageSpec("metrics.not_recovered",
                "did not recover to 10 % of the peak before the end",
                "終了までに偏差が外乱応答のピークの 10 % 以内に戻らなかった"),
    MessageSpec("metrics.disturbance_before_step",
                "the disturbance enters before any reference step can be measured",
                "目標値のステップ応答を測る前に外乱が加わる"),
    MessageSpec("metrics.reference_not_stepwise", "reference is not piecewise constant",
                "目標値が区分的に一定でない (ステップ応答として測れない)"),
    MessageSpec("metrics.last_step_cut_short",
                "last step at t={t} s cut short by the end of the run, not measured",
                "t = {t} s の最後のステップはシミュレーションの終了で途中までしかないため、"
                "測っていない", _T4),
    MessageSpec("metrics.step_zero_size", "step at t={t} s: zero step size",
                "t = {t} s のステップ: ステップの大きさが 0", _T3),
    MessageSpec("metrics.step_not_risen",
                "step at t={t} s: did not reach 90 % of the step within the segment",
                "t = {t} s のステップ: 次のステップまでにステップの大きさの 90 % に達しなかった"
                " (立ち上がり時間が定まらない)", _T3),
    MessageSpec("metrics.step_not_settled",
                "step at t={t} s: did not settle within ±2 % before the next step",
                "t = {t} s のステップ: 次のステップまでに ±2 % 以内に整定しなかった"
                " (整定時間が定まらない)", _T3),
    MessageSpec("metrics.no_reference_step", "no reference step in the run",
                "目標値のステップがない"),
    MessageSpec("metrics.diverged", "simulation diverged at t={t} s",
                "t = {t} s でシミュレーションが発散した", _T4),
    MessageSpec("metrics.sampled_loop_unstable",
                "a closed-loop pole of the sampled loop lies outside |z| < 1",
                "サンプル値制御系の閉ループ極が単位円 |z| < 1 の外にある (閉ループ系は不安定)"),
    # --------------------------------------- identification off a record (design.*_notes)
    MessageSpec("identification.too_few_samples", "fewer than two samples",
                "記録のサンプルが 2 点未満のため同定できない"),
    MessageSpec("identification.no_input_step",
                "no input step (Δu = 0): k = Δy/Δu is undefined",
                "入力のステップがない (Δu = 0) ため、k = Δy/Δu は定まらない"),
    MessageSpec("identification.no_level_change",
                "no level change in the record: no 63 % point to read",
                "記録に水位の変化がないため、63 % に達する時刻を読めない"),
    MessageSpec("identification.never_63",
                "the response never reaches 63 % of its final change",
                "応答が最終的な変化量の 63 % に達しない"),
    MessageSpec("identification.no_input", "no input in the record: nothing to fit",
                "記録に入力がないため、合わせる対象がない"),
    MessageSpec("identification.too_short_for_stop",
                "the run is shorter than the {n} samples a stop needs",
                "シミュレーションが停止の判定に必要な {n} サンプルより短い"),
    MessageSpec("identification.ends_before_10s",
                "the run ends before the 10 s that (6.24) reads",
                "(6.24) 式で読む 10 s より前にシミュレーションが終わる"),
    MessageSpec("identification.too_few_for_lag2", "fewer than four samples",
                "記録のサンプルが 4 点未満のため 2 次遅れを同定できない"),
    MessageSpec("identification.no_step_response",
                "the record shows no step response to fit",
                "記録に合わせるべきステップ応答がない"),
    MessageSpec("identification.pump_in_dead_zone",
                "no level at u_before: the pump is inside its dead zone, so there is no "
                "equilibrium to linearize at",
                "ステップ前の入力ではポンプが不感帯の中にあり水位が 0 になるため、"
                "線形化する平衡点がない"),
)


@dataclass(frozen=True)
class Message:
    """One note: a message id of :data:`MESSAGES` and its parameters."""

    id: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        spec = MESSAGES[self.id]  # KeyError: an id without texts
        spec.render(self.params)  # raises on a missing parameter

    @property
    def en(self) -> str:
        """The English text (what ``metric_notes`` carries)."""
        return MESSAGES[self.id].render(self.params)[0]

    @property
    def ja(self) -> str:
        """The Japanese text."""
        return MESSAGES[self.id].render(self.params)[1]

    def to_dict(self) -> dict[str, Any]:
        """``{"id", "ja", "en"}`` plus ``params`` when the message has any."""
        en, ja = MESSAGES[self.id].render(self.params)
        out: dict[str, Any] = {"id": self.id, "ja": ja, "en": en}
        if self.params:
            out["params"] = dict(self.params)
        return out


def message(message_id: str, **params: Any) -> Message:
    """The message ``message_id`` with ``params`` (``KeyError`` for an unknown id)."""
    return Message(message_id, params)


def from_english(text: str, area: str) -> Message:
    """The parameterless message of ``area`` whose English text is ``text``.

    For notes written by code that returns English only (the step fit of
    :mod:`sims.design.calibration`): ``from_english("fewer than two samples",
    "identification")``. ``KeyError`` when no message of that area has this text.
    """
    for spec in MESSAGES.values():
        if spec.id.startswith(area + ".") and "{" not in spec.en and spec.en == text:
            return Message(spec.id)
    raise KeyError(f"no {area} message reads {text!r}")


def notes_i18n(notes: Mapping[str, Message]) -> dict[str, dict[str, Any]]:
    """``{key: {"id", "ja", "en"}}`` of a dict of messages."""
    return {k: m.to_dict() for k, m in notes.items()}


def design_notes(name: str, notes: Mapping[str, Message]) -> dict[str, Any]:
    """The design entries of a set of notes: ``name`` (``{key: English}``, the wire's old
    form) and ``name + "_i18n"`` (``{key: {"id", "ja", "en"}}``)."""
    return {name: {k: m.en for k, m in notes.items()}, f"{name}_i18n": notes_i18n(notes)}
