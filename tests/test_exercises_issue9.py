"""Issue 9, exercise side: cited lecture equations under the statement, links to the
scenarios, and what the API sends for them (never a key, never the equation to derive)."""

from __future__ import annotations

import re
from collections.abc import Iterator
from itertools import count

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services.exercises import related_scenarios
from exercises.bank import get_exercise, list_exercises
from exercises.bank.equations import LECTURE_EQUATIONS
from sims import list_scenarios

NUM = r"\((\d+\.\d+)\)"
# the clauses that name what an exercise asks for ("(2.5), (2.6) 式となることを示せ")
ASKS = (r"((?:\(\d+\.\d+\)(?:\s*式)?(?:\s*(?:,|及び|、)\s*)?)+)(?:式)?\s*(?:を導出せよ|"
        r"となることを示せ|に変換されることを示せ|を確認せよ|の特性方程式|の安定性条件|"
        r"に示される|の\s*\$F_\\rho\$\s*を導出)")
# cited in a title or a part's prompt, yet given (what the exercise works with)
GIVEN_IN_TITLE_OR_PROMPT = {
    "ex5.3": {"5.15"},  # "(5.15) の F_0, F_1 のときの伝達関数": the gains are given
    "ex8.2": {"8.4"},  # "(8.4) 式のブロック線図": draw the diagram of the given (8.4)
    "ex10.2": {"10.5"},  # "座標変換 (10.5)": the transform is given
    "ex15.6": {"15.25"},  # "(15.25) のすべての根": the characteristic equation is given
}


def asked(ex) -> set[str]:
    """Equation numbers an exercise asks for: in its title, its parts' prompts, and the
    "derive / show / check" clauses of its statement."""
    out = set(re.findall(NUM, ex.title.ja))
    for p in ex.parts:
        out |= set(re.findall(NUM, p.prompt.ja))
    for m in re.finditer(ASKS, ex.statement.ja):
        out |= set(re.findall(NUM, m.group(1)))
    return out - GIVEN_IN_TITLE_OR_PROMPT.get(ex.id, set())


def inline(statement: str) -> set[str]:
    """Numbers the statement shows itself: ``$…$ (3.1)`` or ``(3.6) 式 $…$``."""
    out = set()
    for m in re.finditer(NUM, statement):
        before, after = statement[:m.start()].rstrip(), statement[m.end():]
        if before.endswith("$") or re.match(
                r"(?:\s*,\s*\(\d+\.\d+\))*\s*(?:式)?\s*(?:の|、|,)?\s*(?:すなわち)?\s*\$", after):
            out.add(m.group(1))
    return out


def test_cited_equations_are_given_never_asked() -> None:
    for ex in list_exercises():
        shown = {e.number for e in ex.equations}
        assert not shown & asked(ex), (ex.id, shown & asked(ex))


def test_every_cited_equation_is_visible() -> None:
    # a number the statement cites is shown (inline or under it) or is what it asks for
    for ex in list_exercises():
        cited = set(re.findall(NUM, ex.statement.ja))
        shown = {e.number for e in ex.equations}
        missing = cited - shown - asked(ex) - inline(ex.statement.ja)
        assert not missing, (ex.id, sorted(missing))


def test_issue_example_ex3_2() -> None:
    # "(3.2), (3.5) 式を代入し": both are shown, with G_1, G_2 and f(s) that they use
    ex = get_exercise("ex3.2")
    by = {e.number: e for e in ex.equations}
    assert {"3.2", "3.5"} <= set(by)
    assert by["3.2"].tex == r"G(s) = G_1(s)G_2(s)"
    assert by["3.2"].where == (r"G_1(s) = \frac{k}{Ts + 1}, \quad G_2(s) = e^{-Ls}",)
    assert by["3.5"].tex == r"K(s) = f(s)G_1(s)^{-1}"
    assert "3.9" not in by  # what it asks to derive


def test_equation_tex_is_well_formed() -> None:
    for n, e in LECTURE_EQUATIONS.items():
        assert e.number == n and re.fullmatch(r"\d+\.\d+", n)
        for tex in (e.tex, *e.where):
            assert tex and "$" not in tex and "quad (" not in tex, n
            depth = 0
            for i, ch in enumerate(tex):
                if ch == "{" and tex[i - 1:i] != "\\":
                    depth += 1
                elif ch == "}" and tex[i - 1:i] != "\\":
                    depth -= 1
                assert depth >= 0, n
            assert depth == 0, n
            assert tex.count(r"\begin{") == tex.count(r"\end{"), n


def test_scenario_links() -> None:
    known = {sc.id: sc for sc in list_scenarios()}
    chapters = {sc.chapter for sc in known.values()}
    for ex in list_exercises():
        assert set(ex.scenarios) <= set(known), ex.id
        linked = related_scenarios(ex)
        if ex.chapter in chapters:
            assert linked, ex.id  # every exercise of a simulated chapter links somewhere
        else:
            assert linked == [], ex.id
        for sc in linked:
            assert set(sc) == {"id", "chapter", "figures", "title"}
            assert sc["figures"] == list(known[sc["id"]].figures)
    assert [s["id"] for s in related_scenarios(get_exercise("ex1.1"))] == ["fig1.2"]
    # no list of its own: every scenario of the chapter
    assert [s["id"] for s in related_scenarios(get_exercise("ex2.1"))] == [
        sc.id for sc in known.values() if sc.chapter == 2]


# ------------------------------------------------------------------------------------ API

_ids = count(1)


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    settings = Settings(data_dir=tmp_path_factory.mktemp("issue9_data"), workers=1,
                        batch_workers=1, warm_scenarios=(), login_rate=1000, submit_rate=1000)
    application = create_app(settings)
    with TestClient(application):
        yield application


def _student(app: FastAPI) -> TestClient:
    c = TestClient(app)
    r = c.post("/api/auth/register", json={"course_code": "DEMO", "password": "pass word 1 ok",
                                           "student_id": f"i9s{next(_ids):04d}"})
    assert r.status_code == 201, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def test_api_detail_has_equations_and_scenarios(app: FastAPI) -> None:
    c = _student(app)
    body = c.get("/api/exercises/ex3.2").json()
    assert [e["number"] for e in body["equations"]] == ["3.2", "3.4", "3.5"]
    assert body["equations"][0] == {"number": "3.2", "tex": r"G(s) = G_1(s)G_2(s)",
                                    "where": [r"G_1(s) = \frac{k}{Ts + 1}, \quad G_2(s) = "
                                              r"e^{-Ls}"]}
    assert [s["id"] for s in body["scenarios"]] == ["fig3.4", "fig3.7"]
    assert body["scenarios"][0]["figures"] == ["3.4", "3.5"]
    assert set(body["scenarios"][0]["title"]) == {"ja", "en"}
    # an exercise without its own list links to its chapter's scenarios
    body = c.get("/api/exercises/ex15.1").json()
    assert [s["id"] for s in body["scenarios"]] == ["fig15.10", "fig15.14", "fig15.16",
                                                    "fig15.20", "fig15.22", "fig15.26"]
    # ch. 9's exercises link to its scenarios
    body = c.get("/api/exercises/ex9.3").json()
    assert [s["id"] for s in body["scenarios"]] == ["fig9.11", "fig9.13", "fig9.15",
                                                    "fig9.17"]  # both methods' observer
    # ch. 7's exercises link to its scenarios; ex7.4 cites no equation
    body = c.get("/api/exercises/ex7.4").json()
    assert [s["id"] for s in body["scenarios"]] == ["fig7.6", "fig7.8"]
    assert body["equations"] == []
    items = {e["id"]: e for e in c.get("/api/exercises").json()}
    assert items["ex1.1"]["scenarios"] == ["fig1.2"]
    assert items["ex7.4"]["scenarios"] == ["fig7.6", "fig7.8"]
    assert items["ex9.1"]["scenarios"] == ["fig9.11", "fig9.13"]  # method (1)'s model
    assert items["ex9.2"]["scenarios"] == ["fig9.15", "fig9.17"]  # method (2)'s
    assert items["ex15.5"]["scenarios"] == ["fig15.10", "fig15.14"]  # method (1)'s (15.25)
    assert items["ex15.3"]["scenarios"] == ["fig15.16", "fig15.20", "fig15.22", "fig15.26"]
    assert items["ex10.1"]["scenarios"] == ["fig10.6", "fig10.8", "fig10.10", "fig10.12"]


def test_api_ex4_1b_typo_feedback(app: FastAPI) -> None:
    c = _student(app)
    r = c.post("/api/exercises/ex4.1/submit", json={"answers": {"b": "F_v k/(1 + F_v k s)"}})
    res = r.json()["results"]["b"]
    assert res["verdict"] == "incorrect"
    assert "(4.13)" in res["feedback"]["ja"] and "誤植" in res["feedback"]["ja"]
    assert "typo" in res["feedback"]["en"]
    # the known slip's form is never sent (to a student who has not typed it)
    detail = _student(app).get("/api/exercises/ex4.1").text
    assert "1 + F_v k s" not in detail and "known_slips" not in detail


def test_api_equation_answers_with_factors(app: FastAPI) -> None:
    c = _student(app)
    r = c.post("/api/exercises/ex15.1/submit", json={"answers": {
        "theta": "L theta_dd + 2 L_d theta_d + g sin(theta) - r_dd cos(theta) = 0"}})
    assert r.json()["results"]["theta"]["verdict"] == "correct"
    r = c.post("/api/exercises/ex7.3/submit", json={"answers": {
        "a": "-[1+sqrt(1+rho), sqrt(2+2sqrt(1+rho))/omega_n]"}})
    assert r.json()["results"]["a"]["verdict"] == "correct"
