"""Where numba caches the compiled kernels: one directory per version of the sims sources.

numba invalidates a cached function only when *its own* file changes, but a controller
kernel embeds the blocks it calls (``sims/blocks.py``): after an edit of a block the old
kernel would still be loaded, and a green test run would reflect old code. So the cache
lives in a directory named by a hash of every ``sims`` source a kernel can depend on (the
modules that import numba and everything of sims they import; plus the Python and numba
versions): any change to a kernel's dependency selects a fresh, empty directory and
everything recompiles, while an edit of a design formula or a scenario recompiles
nothing. The directory is per user, outside the source tree:

``$CONTROL_LAB_CACHE_DIR`` (or ``$NUMBA_CACHE_DIR``, or ``$XDG_CACHE_HOME/control-lab``,
or ``~/.cache/control-lab``) ``/numba/<py>-<numba>-<hash>/``

Only the newest :data:`KEEP` versions are kept. ``make clean`` removes the whole root.
This module must be imported before any ``@njit(cache=True)`` decorator runs: numba reads
``config.CACHE_DIR`` when a cached function is created.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numba
from numba.core import config

KEEP = 4  # versions of the sources whose kernels stay cached
PACKAGE = Path(__file__).resolve().parent


def _imports(path: Path, package: Path) -> set[Path]:
    """The files of ``package`` that ``path`` imports (relative or ``sims.``-absolute)."""
    tree = ast.parse(path.read_bytes())
    here = path.parent.relative_to(package).parts
    out: set[Path] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(here[: len(here) - node.level + 1])
            elif (node.module or "").split(".")[0] == package.name:
                base = []
                node = ast.ImportFrom(module=".".join((node.module or "").split(".")[1:]),
                                      names=node.names, level=0)
            else:
                continue
            parts = base + [p for p in (node.module or "").split(".") if p]
            candidates = [parts] + [parts + [a.name] for a in node.names]
        elif isinstance(node, ast.Import):
            candidates = [a.name.split(".")[1:] for a in node.names
                          if a.name.split(".")[0] == package.name]
        else:
            continue
        for parts in candidates:
            for i in range(len(parts) + 1):  # the packages on the way run their __init__
                stem = package.joinpath(*parts[:i])
                for f in (stem / "__init__.py", stem.with_suffix(".py")):
                    if i and f.is_file():
                        out.add(f)
    return out


def _imports_numba(path: Path) -> bool:
    src = path.read_bytes()
    if b"numba" not in src:  # cheap first: most modules never mention it
        return False
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "numba"
                                                for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and not node.level and (
                (node.module or "").split(".")[0] == "numba"):
            return True
    return False


def kernel_sources(package: Path = PACKAGE) -> list[Path]:
    """Files a compiled kernel can depend on: every module that imports numba, and the
    sims modules those import, transitively (a kernel freezes the globals it reads, so a
    constant in an imported module counts too)."""
    files = [p for p in package.rglob("*.py") if "__pycache__" not in p.parts]
    todo = [p for p in files if p.name != "_numba_cache.py" and _imports_numba(p)]
    seen: set[Path] = set()
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(_imports(f, package) - seen)
    return sorted(seen)


def sources_digest(package: Path = PACKAGE) -> str:
    """SHA-256 over the relative path and bytes of every file of :func:`kernel_sources`."""
    h = hashlib.sha256()
    for path in kernel_sources(package):
        h.update(path.relative_to(package).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def cache_root() -> Path:
    """The per-user root of Control Lab's caches (see the module docstring)."""
    for var in ("CONTROL_LAB_CACHE_DIR", "NUMBA_CACHE_DIR"):
        if os.environ.get(var):
            return Path(os.environ[var]).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "control-lab"


def _stamps(package: Path) -> str:
    """A hash of every source file's path, size and mtime: cheap (no file is read)."""
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        if "__pycache__" not in path.parts:
            st = path.stat()
            h.update(f"{path.relative_to(package).as_posix()}:{st.st_size}:"
                     f"{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def _digest(package: Path) -> str:
    """:func:`sources_digest`, remembered per :func:`_stamps` (parsing ~100 files costs
    ~0.1–0.2 s at every import otherwise)."""
    memo = cache_root() / "numba" / "digests.json"
    key = _stamps(package)
    try:
        known = json.loads(memo.read_text())
    except (OSError, ValueError):
        known = {}
    if isinstance(known, dict) and isinstance(known.get(key), str):
        return known[key]
    digest = sources_digest(package)
    try:
        memo.parent.mkdir(parents=True, exist_ok=True)
        known = dict(list(known.items())[-63:]) if isinstance(known, dict) else {}
        known[key] = digest
        tmp = memo.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(known))
        os.replace(tmp, memo)
    except OSError:
        pass  # a read-only cache root: compute it every time
    return digest


def cache_dir(package: Path = PACKAGE) -> Path:
    """The numba cache directory of this version of the sources."""
    tag = (f"py{sys.version_info.major}{sys.version_info.minor}-numba{numba.__version__}-"
           f"{_digest(package)[:16]}")
    return cache_root() / "numba" / tag


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-probe"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def _prune(current: Path) -> None:
    """Drop all but the :data:`KEEP` most recently used source versions."""
    try:
        versions = sorted((p for p in current.parent.iterdir() if p.is_dir()),
                          key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in versions[KEEP:]:
        if old != current:
            shutil.rmtree(old, ignore_errors=True)  # another process may be pruning too


def install() -> Path:
    """Point numba's cache at :func:`cache_dir` (a temp dir if that is not writable)."""
    path = cache_dir()
    if not _writable(path):
        path = Path(tempfile.gettempdir()) / f"control-lab-{os.getuid()}" / path.name
        path.mkdir(parents=True, exist_ok=True)
    os.utime(path)  # "recently used", for pruning
    config.CACHE_DIR = str(path)
    _prune(path)
    return path


CACHE_DIR = install()
