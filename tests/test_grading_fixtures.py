"""The grader against established graders' own test rows (issue 18).

Rows: ``tests/fixtures/grader/*.json`` (STACK answer-test fixtures, PrairieLearn sympy
helper tests; sources and commits in ``tests/fixtures/grader/README.md``), loaded and run by
``tests/grader_fixtures.py``. Every in-scope row agrees with the source grader unless it is
a listed convention difference or a known fault of an issue-18 item; known faults are
listed (strict xfail: a fix makes the test fail until the row leaves the list; the list is
empty now).
Agreement by category and latency: ``bench/grading_fixtures.py``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import grader_fixtures as gf  # noqa: E402

ROWS = gf.in_scope()
_OUTCOMES: dict[str, gf.Outcome] = {}


def outcome(row: dict) -> gf.Outcome:
    """Each row graded once per session (several tests look at the same outcome)."""
    if row["id"] not in _OUTCOMES:
        _OUTCOMES[row["id"]] = gf.run_row(row)
    return _OUTCOMES[row["id"]]


def _param(row: dict) -> object:
    marks = []
    if row["id"] in gf.KNOWN_FAULTS:
        item, note = gf.KNOWN_FAULTS[row["id"]]
        # strict: a listed fault that agrees again fails, so the list cannot go stale
        marks.append(pytest.mark.xfail(reason=f"issue 18 item {item}: {note}", strict=True))
    return pytest.param(row, id=row["id"], marks=marks)


def test_sources_record_their_commit() -> None:
    for name, data in gf.load_sources().items():
        src = data["source"]
        assert re.fullmatch(r"[0-9a-f]{40}", src["commit"]), name
        assert src["commit"] in src["url"] and src["repository"] in src["url"], name
        assert data["rows"], name
        ids = [r["id"] for r in data["rows"]]
        assert len(ids) == len(set(ids)), f"{name}: duplicate row ids"


def test_fixture_files_are_the_translation_of_the_recorded_commits() -> None:
    """translate.py reproduces the files from the sources (when the git mirrors are here)."""
    git_dirs = {"stack_answertests.json": Path("/work/.mirror/maths+moodle-qtype_stack/repo"),
                "prairielearn_sympy.json": Path("/work/.mirror/PrairieLearn+PrairieLearn/repo")}
    if not all(p.is_dir() for p in git_dirs.values()):
        pytest.skip("source mirrors not available")
    commits = {n: d["source"]["commit"] for n, d in gf.load_sources().items()}
    for name, git_dir in git_dirs.items():
        ok = subprocess.run(["git", f"--git-dir={git_dir}", "cat-file", "-e",
                             f"{commits[name]}^{{commit}}"], capture_output=True)
        if ok.returncode != 0:
            pytest.skip(f"commit {commits[name]} not in the mirror {git_dir}")
    r = subprocess.run(
        [sys.executable, str(gf.FIXTURES / "translate.py"), "--check",
         "--stack-git", str(git_dirs["stack_answertests.json"]),
         "--stack-commit", commits["stack_answertests.json"],
         "--pl-git", str(git_dirs["prairielearn_sympy.json"]),
         "--pl-commit", commits["prairielearn_sympy.json"]],
        capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_rows_are_well_formed() -> None:
    rows = gf.load_rows()
    for r in rows:
        assert r["scope"] == "in" or (isinstance(r["scope"], str) and len(r["scope"]) > 8), r["id"]
        if r["scope"] == "in":
            assert r["expected"] in ("correct", "incorrect", "invalid"), r["id"]
            assert r["category"], r["id"]
    assert len(ROWS) > 300


def test_listed_rows_exist_and_are_in_scope() -> None:
    ids = {r["id"] for r in ROWS}
    for rid in (*gf.CONVENTIONS, *gf.KNOWN_FAULTS):
        assert rid in ids, f"{rid} is listed but is not an in-scope row"
    assert not set(gf.CONVENTIONS) & set(gf.KNOWN_FAULTS)
    for item, note in gf.KNOWN_FAULTS.values():
        assert item in gf.ITEMS and note


def test_every_key_parses() -> None:
    """A key that does not parse is a fixture error (of the translation or the loader)."""
    for r in ROWS:
        gf.key_of(r)
        gf.kind_of(r)


@pytest.mark.parametrize("row", [_param(r) for r in ROWS])
def test_agrees_with_source_grader(row: dict) -> None:
    o = outcome(row)
    assert not o.error, f"grade() raised: {o.error}"
    if row["id"] in gf.CONVENTIONS:
        return  # a deliberate difference (the reason is in CONVENTIONS)
    assert o.verdict == row["expected"], (
        f"{row['answer']!r} vs key {row['key']!r}: expected {row['expected']}, got "
        f"{o.raw_verdict} ({o.message})")


def test_no_row_raises() -> None:
    errors = [(r["id"], outcome(r).error) for r in ROWS if outcome(r).error]
    assert not errors


@pytest.mark.parametrize("row", [pytest.param(r, id=r["id"]) for r in ROWS
                                 if r["expected"] == "invalid"])
def test_malformed_rows_are_invalid_with_a_message(row: dict) -> None:
    o = outcome(row)
    assert o.verdict == "invalid", (row["answer"], o.raw_verdict, o.message)
    assert o.message.strip()


def test_report_known_faults() -> None:
    """Print the known faults by item, and the ones that agree now (to be removed)."""
    by_item: dict[int, list[str]] = {}
    fixed = []
    for rid, (item, _note) in gf.KNOWN_FAULTS.items():
        row = next(r for r in ROWS if r["id"] == rid)
        o = outcome(row)
        (fixed if o.agrees else by_item.setdefault(item, [])).append(rid)
    for item in sorted(by_item):
        print(f"issue 18 item {item} ({gf.ITEMS[item]}): {len(by_item[item])} rows")
    if fixed:
        print(f"known faults that agree now (remove from KNOWN_FAULTS): {', '.join(fixed)}")
