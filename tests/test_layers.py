"""The layers import only downwards (docs/architecture.md): sims is the bottom."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# package -> the project packages it must never import
FORBIDDEN = {
    "sims": {"exercises", "hardware", "app"},
    "exercises": {"hardware", "app"},
    "hardware": {"app", "exercises"},
}


def _imported(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_no_upward_imports(package: str) -> None:
    bad = [(str(p.relative_to(ROOT)), sorted(_imported(p) & FORBIDDEN[package]))
           for p in sorted((ROOT / package).rglob("*.py")) if _imported(p) & FORBIDDEN[package]]
    assert not bad, bad
