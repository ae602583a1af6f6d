"""The papers' exercises (seed 000 ``parallel``, seed 001 ``smc``): ids and ordering, every
part grades its own key correct and a wrong answer not, the lecture variant's keys against
the numbers the papers print, the student's render without keys, Japanese texts without
English, and the API listing and grading them."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterator
from itertools import count
from typing import Any

import numpy as np
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services.exercises import related_scenarios
from exercises.bank import PAPERS, Exercise, Part, get_exercise, list_exercises
from exercises.bank import parallel as bank_parallel
from exercises.bank import smc as bank_smc
from exercises.bank.equations import PAPER_EQUATIONS
from exercises.kinds import (
    ChoiceAnswer,
    MatrixAnswer,
    NumberAnswer,
    NumberSetAnswer,
    TrueFalseAnswer,
)
from sims import list_scenarios
from sims.design import sliding_mode as sm
from sims.design.parallel_rotary import smallest_singular_value
from sims.params import Text
from sims.plants.parallel_rotary import TABLE5
from sims.scenarios.smc import filter_response

PAPER_IDS = ["ex-parallel.1", "ex-parallel.2", "ex-smc.1", "ex-smc.2", "ex-smc.3"]
STUDENTS = ("s0001", "s0042", "b1234567", "x")


def _papers() -> list[Exercise]:
    return [ex for ex in list_exercises() if ex.paper is not None]


def _num(x: complex) -> str:
    z = complex(x)
    if z.imag == 0:
        return repr(z.real)
    return f"{z.real!r}{'+' if z.imag > 0 else '-'}{abs(z.imag)!r}j"


def answer_of(part: Part, key: Any) -> str:
    """The key written as a student would type it."""
    kind = part.kind
    if isinstance(kind, TrueFalseAnswer):
        return "true" if key else "false"
    if isinstance(kind, ChoiceAnswer):
        return key if isinstance(key, str) else ", ".join(key)
    if isinstance(kind, NumberSetAnswer):
        return ", ".join(_num(x) for x in key)
    if isinstance(kind, MatrixAnswer):
        M = np.atleast_2d(np.asarray(key, float))
        return "[" + "; ".join(", ".join(_num(x) for x in row) for row in M) + "]"
    assert isinstance(kind, NumberAnswer), type(kind)
    return _num(key)


def wrong_of(part: Part, key: Any) -> str:
    """An answer that must not be correct (a sign or a factor off)."""
    kind = part.kind
    if isinstance(kind, TrueFalseAnswer):
        return "false" if key else "true"
    if isinstance(kind, ChoiceAnswer):
        return next(c for c in kind.choices if c != key)
    if isinstance(kind, NumberSetAnswer):
        return ", ".join(_num(2 * x) for x in key)
    if isinstance(kind, MatrixAnswer):
        M = -np.atleast_2d(np.asarray(key, float))
        return "[" + "; ".join(", ".join(_num(x) for x in row) for row in M) + "]"
    return _num(-2 * float(key) if key else 1.0)


# ------------------------------------------------------------------------------ the form


def test_the_papers_exercises_exist_after_the_chapters() -> None:
    exs = list_exercises()
    ids = [ex.id for ex in exs]
    assert [ex.id for ex in _papers()] == PAPER_IDS
    # every chapter's exercise first, then the papers in the order of PAPERS
    assert ids[-len(PAPER_IDS):] == PAPER_IDS
    assert all(ex.chapter is not None for ex in exs[:-len(PAPER_IDS)])
    assert PAPERS == ("parallel", "smc")
    for ex in _papers():
        assert ex.chapter is None and ex.paper in PAPERS
        assert re.fullmatch(rf"ex-{ex.paper}\.{ex.number}", ex.id)
        assert get_exercise(ex.id) is ex
        assert ex.source.startswith("paper 00")
        assert ex.title.ja and ex.title.en and ex.statement.ja and ex.statement.en
        assert ex.parts and len({p.id for p in ex.parts}) == len(ex.parts)
        assert ex.variants is not None and ex.lecture_variant
    # the chapters' ids are untouched
    assert ids[:3] == ["ex1.1", "ex1.2", "ex1.3"] and "ex16.7" in ids


def test_an_exercise_has_a_chapter_or_a_paper() -> None:
    base = dict(number=1, title=Text("題", "title"), statement=Text("問", "question"),
                parts=(), source="test")
    with pytest.raises(ValueError):
        Exercise(chapter=None, **base)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Exercise(chapter=3, paper="smc", **base)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Exercise(chapter=None, paper="nosuchpaper", **base)  # type: ignore[arg-type]
    ex = Exercise(chapter=None, paper="smc", **base)  # type: ignore[arg-type]
    assert ex.id == "ex-smc.1" and ex.sort_key > Exercise(chapter=16, **base).sort_key


def test_scenario_links_are_the_papers() -> None:
    known = {sc.id: sc for sc in list_scenarios()}
    for ex in _papers():
        linked = [s["id"] for s in related_scenarios(ex)]
        assert linked, ex.id
        for sid in linked:
            assert sid.startswith(f"{ex.paper}-") and known[sid].chapter is None
    # no list of its own: every scenario of the paper
    assert [s["id"] for s in related_scenarios(get_exercise("ex-parallel.2"))] == [
        sid for sid in known if sid.startswith("parallel-")]
    assert [s["id"] for s in related_scenarios(get_exercise("ex-smc.3"))] == ["smc-fig6"]


# ---------------------------------------------------------------------------- grading


def _variants(ex: Exercise) -> list[dict[str, float]]:
    return [ex.variant_for(None), *(ex.variant_for(s) for s in STUDENTS)]


@pytest.mark.parametrize("ex_id", PAPER_IDS)
def test_every_part_grades_its_key_correct_and_a_wrong_answer_not(ex_id: str) -> None:
    ex = get_exercise(ex_id)
    for v in _variants(ex):
        for part in ex.parts:
            key = part.key(v)
            good = ex.grade(part.id, answer_of(part, key), v)
            assert good.verdict == "correct", (ex_id, part.id, v, key, good)
            assert good.score == part.kind.max_score
            bad = ex.grade(part.id, wrong_of(part, key), v)
            assert bad.verdict != "correct" and bad.score < part.kind.max_score, (
                ex_id, part.id, v, bad)


def test_variants_differ_per_student_and_are_stable() -> None:
    for ex in _papers():
        seen = {tuple(sorted(ex.variant_for(s).items())) for s in STUDENTS}
        assert len(seen) > 1, ex.id
        assert ex.variant_for("s0001") == ex.variant_for("s0001")


# ----------------------------------------------------------------- the papers' numbers


def test_lecture_variant_of_smc_1_is_the_printed_hyperplane() -> None:
    ex = get_exercise("ex-smc.1")
    v = ex.variant_for(None)
    assert tuple(v[k] for k in ("q1", "q2", "q3", "q4", "q5")) == (0.05, 0.25, 4.0, 0.0, 1.0)
    S = ex.part("S").key(v)
    assert np.round(S[0], 3).tolist() == list(bank_smc.PRINTED_S)
    # the printed S (three decimals) is graded correct, a typo in one entry is not
    printed = "[" + ", ".join(f"{x:.3f}" for x in bank_smc.PRINTED_S) + "]"
    assert ex.grade("S", printed, v).verdict == "correct"
    assert ex.grade("S", printed.replace("10.456", "10.546"), v).verdict != "correct"
    poles = np.array(ex.part("poles").key(v))
    assert len(poles) == 4 and np.all(poles.real < 0)  # the sliding motion is stable


def test_smc_1_from_the_statement_matrices_is_within_tolerance() -> None:
    # a student who uses the five significant digits the statement shows gets a key
    # within the tolerance (for every variant drawn)
    A, B, _ = sm.augmented_model()
    A5 = np.array([[float(f"{x:.5g}") for x in row] for row in A])
    B5 = np.array([[float(f"{x:.5g}") for x in row] for row in B])
    ex = get_exercise("ex-smc.1")
    for v in _variants(ex):
        Q = np.diag([v[k] for k in ("q1", "q2", "q3", "q4", "q5")])
        S5, _, _ = sm.switching_hyperplane(A5, B5, Q)
        answer = "[" + ", ".join(_num(x) for x in S5[0]) + "]"
        assert ex.grade("S", answer, v).verdict == "correct", v


def test_smc_2_is_the_bound_of_sec_5_1() -> None:
    ex = get_exercise("ex-smc.2")
    v = ex.variant_for(None)
    rho = ex.part("rho").key(v)
    # ρ = (R/(K_g K_m)) κ with the printed R = 2.6, K_g = 70, K_m = 0.00767, κ = 0.5
    assert rho == pytest.approx(2.6 / (70 * 0.00767) * 0.5, rel=1e-12)
    assert ex.part("enough").key(v) is True  # the paper's ρ̄ = 5 exceeds it
    assert ex.part("term").key(v) == pytest.approx(-5 * 0.1 / (0.1 + 0.1), rel=1e-12)
    # both answers of the true/false part occur among the students
    drawn = {ex.part("enough").key(ex.variant_for(f"s{i:04d}")) for i in range(40)}
    assert drawn == {True, False}


def test_smc_3_is_the_filter_of_fig_6() -> None:
    ex = get_exercise("ex-smc.3")
    v = ex.variant_for(None)
    assert ex.part("corners").key(v) == pytest.approx([1.0, 10.0], rel=1e-9)
    assert ex.part("mid").key(v) == pytest.approx(1.0, rel=1e-12)  # a_lp k_lp = 1
    peak = ex.part("peak").key(v)
    omega = np.logspace(-3, 4, 200001)
    assert peak == pytest.approx(float(np.abs(filter_response(omega, 0.1, 10.0, 1.0, 1.0))
                                       .max()), rel=1e-6)
    assert peak == pytest.approx(10 * 0.1 / 1.1, rel=1e-6)  # k a/(1 + a) for T_1 = T_2
    for s in STUDENTS:
        w = ex.variant_for(s)
        a, k = w["a_lp"], w["k_lp"]
        assert ex.part("peak").key(w) == pytest.approx(k * a / (1 + a), rel=1e-6)


def test_parallel_1_identical_rods_lose_controllability() -> None:
    ex = get_exercise("ex-parallel.1")
    v = ex.variant_for(None)
    assert v == {"m1": TABLE5.m_p1, "l1": TABLE5.l_p1, "m2": TABLE5.m_p2, "l2": TABLE5.l_p2}
    # fig. 10: σ_min vanishes when the rods are the same; table 5 as it is stays controllable
    assert ex.part("cond").key(v) == "a"
    assert bank_parallel.uncontrollable_changes() == ("a",)
    assert smallest_singular_value(TABLE5) > 1e-2
    identical = dataclasses.replace(TABLE5, m_p2=TABLE5.m_p1, l_p2=TABLE5.l_p1,
                                    J_p2=TABLE5.J_p1, b_p2=TABLE5.b_p1)
    assert smallest_singular_value(identical) < 1e-10
    # uniform rods: ω = √(3g/(4l)) whatever the mass; without friction equal ω ⇔ singular
    for s in (None, *STUDENTS, *(f"s{i:04d}" for i in range(30))):
        w = ex.variant_for(s)
        w1, w2 = ex.part("w1").key(w), ex.part("w2").key(w)
        assert w1 == pytest.approx(np.sqrt(3 * 9.8 / (4 * w["l1"])), rel=1e-12)
        assert w2 == pytest.approx(np.sqrt(3 * 9.8 / (4 * w["l2"])), rel=1e-12)
        sv = smallest_singular_value(bank_parallel.rods(w, friction=False))
        assert sv < 1e-9 or sv > 1e-2, (w, sv)  # a clear gap around RANK_TOL
        assert ex.part("ctrb").key(w) is (w["l1"] != w["l2"])


def test_parallel_2_is_table_5s_motor() -> None:
    ex = get_exercise("ex-parallel.2")
    v = ex.variant_for(None)
    assert v == {"R_a": 0.165, "K_T": 19.5e-3, "K_E": 0.1179, "n": 5.0}
    assert ex.part("t_a").key(v) == pytest.approx(25 * 19.5e-3 * 0.1179 / 0.165, rel=1e-12)
    assert ex.part("t_b").key(v) == pytest.approx(5 * 19.5e-3 / 0.165, rel=1e-12)
    assert ex.part("damping").key(v) == pytest.approx(
        5.32e-2 + 25 * 19.5e-3 * 0.1179 / 0.165, rel=1e-12)


# ----------------------------------------------------------------------------- texts

_ASCII_WORD = re.compile(r"[A-Za-z]{4,}")


def _english_words(ja: str) -> list[str]:
    """ASCII words of ≥ 4 letters outside ``$…$`` TeX (the symbols and units are shorter)."""
    return _ASCII_WORD.findall(re.sub(r"\$[^$]*\$", " ", ja))


def test_japanese_texts_have_no_english() -> None:
    for ex in _papers():
        for s in (None, *STUDENTS):
            r = ex.render(ex.variant_for(s))
            texts = [r["title"]["ja"], r["statement"]["ja"],
                     *(p["prompt"]["ja"] for p in r["parts"])]
            for text in texts:
                assert not _english_words(text), (ex.id, text, _english_words(text))
                assert text.count("$") % 2 == 0, (ex.id, text)
                assert not re.search(r"\{[a-z_]+\}", re.sub(r"\$[^$]*\$", "", text)), text
            # the placeholders are filled in both languages
            for lang in ("ja", "en"):
                assert not re.search(r"(?<![A-Za-z\\^_}])\{(" + "|".join(
                    ex.variant_for(s)) + r")\}", r["statement"][lang]), (ex.id, lang)


def test_paper_equations_are_well_formed() -> None:
    assert set(PAPER_EQUATIONS) == set(PAPERS)
    for paper, eqs in PAPER_EQUATIONS.items():
        for n, e in eqs.items():
            assert e.number == n and re.fullmatch(r"\d+", n), (paper, n)
            for tex in (e.tex, *e.where):
                assert tex and "$" not in tex
                assert tex.count("{") - tex.count("\\{") == tex.count("}") - tex.count("\\}")
    for ex in _papers():
        assert all(e in PAPER_EQUATIONS[ex.paper].values() for e in ex.equations), ex.id


def test_render_never_contains_a_key() -> None:
    for ex in _papers():
        for s in (None, *STUDENTS):
            v = ex.variant_for(s)
            out = ex.render(v)
            assert set(out) == {"id", "chapter", "number", "title", "source", "statement",
                                "variant", "parts", "paper"}
            assert out["paper"] == ex.paper and out["chapter"] is None
            text = repr(out)
            for part, rendered in zip(ex.parts, out["parts"], strict=True):
                assert set(rendered) - {"id", "prompt", "kind", "max_score"} <= {
                    "choices", "multiple"}
                key = part.key(v)
                if isinstance(part.kind, (NumberAnswer, MatrixAnswer, NumberSetAnswer)):
                    flat = np.ravel(np.asarray(key, complex))
                    for x in np.concatenate([flat.real, flat.imag]):
                        short = f"{x:.4g}".lstrip("-").replace(".", "").lstrip("0")
                        if len(short) == 4 and x not in v.values():  # not a round number
                            for digits in (f"{x:.4g}", f"{x:.6g}", repr(float(x))):
                                assert digits not in text, (ex.id, part.id, digits)


# ------------------------------------------------------------------------------- API

_ids = count(1)


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory, database_url: str | None
        ) -> Iterator[FastAPI]:
    settings = Settings(data_dir=tmp_path_factory.mktemp("papers_data"), workers=1,
                        batch_workers=1, warm_scenarios=(), login_rate=1000, submit_rate=1000,
                        database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        yield application


def _student(app: FastAPI) -> tuple[TestClient, str]:
    c = TestClient(app)
    sid = f"p{next(_ids):04d}"
    r = c.post("/api/auth/register", json={"course_code": "DEMO", "password": "pass word 1 ok",
                                           "student_id": sid})
    assert r.status_code == 201, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c, sid


def test_api_lists_the_papers_exercises_last(app: FastAPI) -> None:
    c, _ = _student(app)
    items = c.get("/api/exercises").json()
    assert [e["id"] for e in items][-len(PAPER_IDS):] == PAPER_IDS
    for e in items[-len(PAPER_IDS):]:
        assert e["chapter"] is None and e["paper"] == e["id"][3:].split(".")[0]
        assert e["scenarios"] and all(s.startswith(f"{e['paper']}-") for s in e["scenarios"])
    # a chapter's exercise keeps its fields (no paper key)
    first = items[0]
    assert first["id"] == "ex1.1" and "paper" not in first and first["chapter"] == 1


def test_api_detail_and_grading(app: FastAPI) -> None:
    c, sid = _student(app)
    ex = get_exercise("ex-smc.1")
    r = c.get("/api/exercises/ex-smc.1")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["paper"] == "smc" and body["chapter"] is None
    assert [e["number"] for e in body["equations"]] == ["8", "14", "15", "18"]
    assert [s["id"] for s in body["scenarios"]] == ["smc-fig2"]
    v = ex.variant_for(sid)
    assert body["variant"] == v
    key = ex.part("S").key(v)
    for x in key[0][:4]:
        assert f"{x:.4g}" not in r.text  # the key is not in what the student gets
    res = c.post("/api/exercises/ex-smc.1/submit",
                 json={"answers": {"S": answer_of(ex.part("S"), key), "poles": "1, 2, 3, 4"}})
    assert res.status_code == 200, res.text
    out = res.json()["results"]
    assert out["S"]["verdict"] == "correct" and out["poles"]["verdict"] == "incorrect"
    best = next(e for e in c.get("/api/exercises").json() if e["id"] == "ex-smc.1")
    assert best["best_score"] == 1.0 and best["attempts"] == 1
    # a choice part over the API, and the unknown paper id is a 404
    ex1 = get_exercise("ex-parallel.1")
    res = c.post("/api/exercises/ex-parallel.1/submit", json={"answers": {"cond": "a"}})
    assert res.json()["results"]["cond"]["verdict"] == "correct"
    assert ex1.part("cond").kind.choices == ("a", "b", "c", "d")
    assert c.get("/api/exercises/ex-nosuch.1").status_code == 404
