"""Where numba caches the compiled kernels: one directory per version of the sims sources.

numba invalidates a cached function only when *its own* file changes, but a controller
kernel embeds the blocks it calls (``sims/blocks.py``): after an edit of a block the old
kernel would still be loaded, and a green test run would reflect old code. So the cache
lives in a directory named by a hash of every ``sims`` source file (plus the Python and
numba versions): any change to any kernel's dependency selects a fresh, empty directory and
everything recompiles. The directory is per user, outside the source tree:

``$CONTROL_LAB_CACHE_DIR`` (or ``$NUMBA_CACHE_DIR``, or ``$XDG_CACHE_HOME/control-lab``,
or ``~/.cache/control-lab``) ``/numba/<py>-<numba>-<hash>/``

Only the newest :data:`KEEP` versions are kept. ``make clean`` removes the whole root.
This module must be imported before any ``@njit(cache=True)`` decorator runs: numba reads
``config.CACHE_DIR`` when a cached function is created.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numba
from numba.core import config

KEEP = 4  # versions of the sources whose kernels stay cached
PACKAGE = Path(__file__).resolve().parent


def sources_digest(package: Path = PACKAGE) -> str:
    """SHA-256 over the relative path and bytes of every ``.py`` file under ``package``."""
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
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


def cache_dir(package: Path = PACKAGE) -> Path:
    """The numba cache directory of this version of the sources."""
    tag = (f"py{sys.version_info.major}{sys.version_info.minor}-numba{numba.__version__}-"
           f"{sources_digest(package)[:16]}")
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
