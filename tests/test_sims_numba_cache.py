"""The numba kernel cache follows the sources: editing a block recompiles its users.

numba alone would reuse a cached controller kernel after a change to a block it embeds
(its own file did not change), so a green run could reflect old code. ``sims._numba_cache``
keys the cache directory by a hash of every sims source a kernel can depend on; this test
edits the saturation block in a temporary copy of the package and shows that fig5.10 (IP
control with v_0 saturated at v_max, (5.17)) changes, with the cache left as it is.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sims import _numba_cache

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys
import sims
from sims import _numba_cache
r = sims.run("fig5.10", max_points=10)
print(json.dumps({"cache": str(_numba_cache.CACHE_DIR), "file": sims.__file__,
                  "max_abs_u": r.metrics["max_abs_u"], "overshoot": r.metrics["overshoot_pct"]}))
"""


def _probe(pkg_root: Path, cache_root: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(pkg_root), "CONTROL_LAB_CACHE_DIR": str(cache_root)}
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, cwd=pkg_root, check=True,
                         capture_output=True, text=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_digest_follows_what_kernels_can_depend_on(tmp_path: Path) -> None:
    pkg = tmp_path / "sims"
    shutil.copytree(ROOT / "sims", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    before = _numba_cache.sources_digest(pkg)
    assert before == _numba_cache.sources_digest(ROOT / "sims")
    names = {p.relative_to(pkg).as_posix() for p in _numba_cache.kernel_sources(pkg)}
    # the kernels' own modules and the plain modules whose globals they freeze
    assert {"blocks.py", "engine.py", "controllers/imc.py", "params.py"} <= names
    assert "metrics.py" not in names and "scenarios/ch5.py" not in names
    # a design-formula edit recompiles nothing ...
    simc = pkg / "design" / "simc.py"
    simc.write_text(simc.read_text() + "\n# not a kernel\n")
    assert _numba_cache.sources_digest(pkg) == before
    # ... any edit of a kernel's dependency, a comment included, recompiles
    blocks = pkg / "blocks.py"
    blocks.write_text(blocks.read_text() + "\n# a comment is a change too\n")
    assert _numba_cache.sources_digest(pkg) != before


def test_cache_is_outside_the_source_tree() -> None:
    assert ROOT not in Path(_numba_cache.CACHE_DIR).parents
    assert not list((ROOT / "sims").rglob("*.nbi")), "stale in-tree numba cache"


@pytest.mark.slow
def test_editing_a_block_changes_the_dependent_scenario(tmp_path: Path) -> None:
    pkg_root = tmp_path / "copy"
    shutil.copytree(ROOT / "sims", pkg_root / "sims",
                    ignore=shutil.ignore_patterns("__pycache__"))
    cache_root = tmp_path / "cache"  # shared by both runs and never cleared
    first = _probe(pkg_root, cache_root)
    assert Path(first["file"]).is_relative_to(pkg_root)
    assert first["max_abs_u"] == pytest.approx(0.015, rel=1e-9)  # v_max of (5.17)

    blocks = pkg_root / "sims" / "blocks.py"
    src = blocks.read_text()
    clamp = "    if x > a:\n        return a\n"
    assert src.count(clamp) == 1
    blocks.write_text(src.replace(clamp, "    if x > a:\n        return 2.0 * a\n"))

    second = _probe(pkg_root, cache_root)
    assert second["cache"] != first["cache"]
    assert Path(first["cache"]).is_dir()  # the old kernels are still there, unused
    assert second["max_abs_u"] == pytest.approx(0.030, rel=1e-9)
    assert second["overshoot"] != first["overshoot"]
