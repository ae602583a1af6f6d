"""The UI dictionaries (frontend/i18n/*.js): every key in one area, in both languages."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

FRONTEND = Path(__file__).resolve().parents[1] / "frontend"
KEY = re.compile(r'^\s{4}"([^"]+)":', re.M)


def _areas() -> dict[str, dict[str, list[str]]]:
    out = {}
    for f in sorted((FRONTEND / "i18n").glob("*.js")):
        text = f.read_text(encoding="utf-8")
        ja, en = text.split("\n  en: {", 1)
        out[f.stem] = {"ja": KEY.findall(ja), "en": KEY.findall(en)}
    return out


def test_every_area_is_merged() -> None:
    main = (FRONTEND / "i18n.js").read_text(encoding="utf-8")
    for area in _areas():
        assert f'from "./i18n/{area}.js"' in main, area


def test_both_languages_have_the_same_keys() -> None:
    for area, keys in _areas().items():
        assert sorted(keys["ja"]) == sorted(keys["en"]), area
        assert len(set(keys["ja"])) == len(keys["ja"]), f"{area}: a key twice"


def test_a_key_belongs_to_one_area() -> None:
    seen: dict[str, str] = {}
    for area, keys in _areas().items():
        for k in keys["ja"]:
            assert k not in seen, f"{k!r} in {seen.get(k)} and {area}"
            seen[k] = area


@pytest.mark.skipif(shutil.which("node") is None, reason="node not installed")
def test_every_dictionary_loads() -> None:
    """Each module parses and merges (a syntax error would blank every page)."""
    script = ("import { STRINGS } from './frontend/i18n.js';"
              "console.log(Object.keys(STRINGS.ja).length, Object.keys(STRINGS.en).length);")
    out = subprocess.run(["node", "--input-type=module", "-e", script], cwd=FRONTEND.parent,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    n_ja, n_en = map(int, out.stdout.split())
    assert n_ja == n_en == sum(len(k["ja"]) for k in _areas().values())
