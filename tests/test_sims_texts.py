"""Every text a scenario page shows comes from the server in Japanese and English.

Labels of metrics, design keys, panels, choices and methods (``GET /api/scenarios/{id}``),
and every note a run returns (message ids with ja/en texts), for every scenario driven
through its presets and edge parameters. Japanese texts carry no English words (runs of
four or more ASCII letters) except the symbols and units of :data:`ASCII_OK`; English
texts carry no Japanese.
"""

from __future__ import annotations

import re
from typing import Any

import orjson
import pytest

from sims.messages import MESSAGES, Message, from_english, message
from sims.runner import run

#: ASCII words a Japanese text may contain: lecture symbols, abbreviations, units, names
ASCII_OK = frozenset({"SIMC", "Arduino"})
_ASCII_WORD = re.compile(r"[A-Za-z]{4,}")
_JAPANESE = re.compile(r"[\u3040-\u30ff\u3400-\u4dbf\u4e00-\u9fff\uff00-\uffef]")


def english_words(ja: str) -> list[str]:
    """Runs of ≥ 4 ASCII letters in a Japanese text that are not in :data:`ASCII_OK`."""
    return [w for w in _ASCII_WORD.findall(ja) if w not in ASCII_OK]


def assert_texts(where: str, text: Any) -> None:
    """``text`` is ``{"ja", "en"}``, both non-empty, each in its own language."""
    assert isinstance(text, dict) and set(text) >= {"ja", "en"}, (where, text)
    ja, en = text["ja"], text["en"]
    assert isinstance(ja, str) and ja.strip(), (where, text)
    assert isinstance(en, str) and en.strip(), (where, text)
    assert not english_words(ja), (where, ja, english_words(ja))
    assert not _JAPANESE.search(en), (where, en)


# ------------------------------------------------------------------------------- messages


def test_english_word_check() -> None:
    assert english_words("整定時間 (±2 %)") == []
    assert english_words("SIMC 法の K_P") == []
    assert english_words("steps: 最後のステップ") == ["steps"]


@pytest.mark.parametrize("msg_id", sorted(MESSAGES))
def test_every_message_has_both_texts(msg_id: str) -> None:
    spec = MESSAGES[msg_id]
    params = {name: 12.3456 for name in re.findall(r"{(\w+)", spec.en)}
    assert set(params) == set(re.findall(r"{(\w+)", spec.ja)), msg_id
    m = Message(msg_id, params)
    assert_texts(msg_id, m.to_dict())


@pytest.mark.parametrize("msg_id", sorted(k for k, v in MESSAGES.items() if "{" in v.en))
def test_numbers_read_the_same_in_both_languages(msg_id: str) -> None:
    names = re.findall(r"{(\w+)", MESSAGES[msg_id].en)
    m = Message(msg_id, dict.fromkeys(names, 0.00512345))
    shown = re.findall(r"\d[\d.e+-]*", m.en)
    for number in shown:
        assert number in m.ja, (msg_id, number, m.ja)


def test_message_wire_form() -> None:
    m = message("metrics.diverged", t=0.0051234)
    assert m.to_dict() == {"id": "metrics.diverged", "en": "simulation diverged at t=0.005123 s",
                           "ja": "t = 0.005123 s でシミュレーションが発散した",
                           "params": {"t": 0.0051234}}
    assert message("metrics.sampled_loop_unstable").to_dict().keys() == {"id", "ja", "en"}
    with pytest.raises(KeyError):
        message("metrics.no_such_note")
    with pytest.raises(KeyError):
        message("metrics.diverged")  # its parameter is missing


def test_from_english_finds_the_parameterless_message_of_an_area() -> None:
    assert from_english("fewer than two samples", "identification").id == \
        "identification.too_few_samples"
    assert from_english("fewer than two samples", "metrics").id == "metrics.too_few_samples"
    with pytest.raises(KeyError):
        from_english("no such text", "identification")


def test_step_fit_notes_all_have_messages() -> None:
    """The step fit of sims.design.calibration writes English only: each of its reasons
    is the English text of an identification message (ch. 1 and ch. 14 translate it)."""
    import numpy as np

    from sims.design import calibration as cal

    t = np.linspace(0.0, 10.0, 101)
    fits = [cal.step_fit(t[:1], t[:1], 1.0), cal.step_fit(t, np.ones_like(t), 0.0),
            cal.step_fit(t, np.ones_like(t), 1.0),
            cal.step_fit(t, np.concatenate([[0.0], np.full(100, -1.0)]), 1.0, tail=0.0)]
    reasons = {why for fit in fits for why in fit.notes.values()}
    assert len(reasons) >= 3
    for why in reasons:
        assert from_english(why, "identification").en == why


# ----------------------------------------------------------------------- notes of runs

#: (scenario, params, plant, duration): presets and edge parameters that make every note
EDGE_RUNS: list[tuple[str, dict[str, Any], dict[str, Any], float | None]] = [
    ("fig5.14", {"T": 1e-4}, {}, None),  # sampled loop unstable, last step cut short
    ("fig5.3", {"T": 1e-4}, {}, None),  # diverges
    ("fig5.14", {}, {}, 1.0),  # no rise, no settling within the step
    ("fig5.14", {}, {}, 0.02),  # too short to be stepwise
    ("fig5.3", {}, {"preset": "apparatus"}, None),
    ("fig3.7", {"t_d": 0.0}, {}, None),  # disturbance before any step
    ("fig3.7", {"t_d": 100.0}, {}, None),  # the run ends before the disturbance
    ("fig3.7", {"t_d": 30.0, "d": 2.0}, {}, 30.5),  # no recovery before the end
    ("fig13.7", {"t_d": 10.0}, {}, None),
    ("fig14.5", {"du": 0.0}, {}, None),  # no reference step; k, T_63 not identified
    ("fig6.4", {}, {}, 5.0),  # identification: the run ends before 10 s
    ("fig4.7", {}, {}, 0.02),  # identification: too short for a stop
    ("fig14.6", {}, {"preset": "apparatus"}, None),
]


def _notes_of(d: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    out = [(f"metric_notes_i18n.{k}", v) for k, v in d["metric_notes_i18n"].items()]
    out += [(f"design.identification_notes_i18n.{k}", v)
            for k, v in d["design"].get("identification_notes_i18n", {}).items()]
    return out


@pytest.mark.parametrize(("sid", "params", "plant", "duration"), EDGE_RUNS)
def test_every_note_of_a_run_has_an_id_and_both_texts(sid: str, params: dict[str, Any],
                                                       plant: dict[str, Any],
                                                       duration: float | None) -> None:
    r = run(sid, params=params, plant=plant, duration=duration, max_points=20)
    d = orjson.loads(r.to_json())
    assert d.keys() == r.to_dict().keys()  # the same fields in both encodings
    assert set(d["metric_notes_i18n"]) == set(d["metric_notes"]), d["metric_notes"]
    for k, note in d["metric_notes_i18n"].items():
        assert note["en"] == d["metric_notes"][k]  # the documented English is unchanged
    ident = d["design"].get("identification_notes", {})
    ident_i18n = d["design"].get("identification_notes_i18n", {})
    assert set(ident) == set(ident_i18n)
    for k, note in ident_i18n.items():
        assert note["en"] == ident[k]
    for where, note in _notes_of(d):
        assert note["id"] in MESSAGES, (where, note)
        assert_texts(where, note)
        params_ = note.get("params", {})
        assert Message(note["id"], params_).to_dict() == note
    null = [k for k, v in d["metrics"].items() if v is None]
    assert set(null) <= set(d["metric_notes_i18n"])


def test_edge_runs_reach_the_notes_they_are_for() -> None:
    seen: set[str] = set()
    for sid, params, plant, duration in EDGE_RUNS:
        d = run(sid, params=params, plant=plant, duration=duration, max_points=20).to_dict()
        seen |= {note["id"] for _, note in _notes_of(d)}
    # the notes no scenario can produce (guards inside the metrics and the fits)
    unreachable = {"metrics.too_few_samples", "metrics.input_not_finite",
                   "metrics.step_zero_size", "identification.too_few_samples",
                   "identification.never_63", "identification.no_input",
                   "identification.pump_in_dead_zone"}
    assert seen == set(MESSAGES) - unreachable, (set(MESSAGES) - unreachable) ^ seen
