"""Mutation testing of the core: does the suite notice a small deliberate bug?

Run with ``make mutation`` (or ``.venv/bin/python bench/mutation.py --jobs 2``). Each
*mutant* is the project with one small change in one core module — an operator swapped, a
comparison loosened, a constant moved, an ``abs`` dropped — and it is *killed* when the
tests of that module fail. Writes ``bench/results/mutation-<date>.json``:
``{"killed": n, "total": m, "survivors": [...], ...}``.

How it works
------------
* Targets (:data:`TARGETS`) name a file, optionally the functions to mutate, and the
  tests that must notice. Python files are mutated on the AST (one node per mutant, the
  file re-written by ``ast.unparse``); C++ files token by token.
* Every worker has its own copy of the committed tree (``git archive HEAD``, or ``--rev``:
  work in progress is not what is measured) in a temporary directory and its own numba
  cache root, runs ``pytest -x`` (or ``make``) there with ``PYTHONPATH`` pointing at the
  copy, and puts the original file back after each mutant.
* Test selection: for a Python file without numba kernels the target's tests run once
  under coverage with per-test contexts (pytest-cov), and each mutant runs only the tests
  that execute its lines (all of them when a line runs at import time; none — a survivor —
  when no test executes it). ``--no-select`` runs every test for every mutant.
* A mutant is killed when the tests fail or exceed ``--timeout-factor`` × the baseline
  time (at least 60 s; for a selection, of the selected tests, timed per test in the
  coverage run, +30 s), or when its tests need more than 6 GiB; it survives when they
  pass. For a target marked ``warm`` a mutant
  of a file of numba kernels first compiles every scenario's kernels, without that limit
  (a slow compilation on a busy machine is not a hang), and is killed if that fails.
  ``--retry-timeouts`` runs the mutants that timed out once more with 4× the limit: a
  timeout that was only the machine's load then shows as what it is.
* Survivors that cannot be killed (equivalent mutants: a change no observable behaviour
  can show) are explained in ``bench/mutation_explained.json`` by mutant id; the report
  lists every survivor with its explanation or ``null``.

Mutant ids are ``<file>::<function>::<operator>::<source of the node>#<n>`` (``n`` counts
equal ids in that function), so they survive edits elsewhere in the file.

Benchmarks and mutation runs are never part of ``make test``; this script only reports.
"""

from __future__ import annotations

import argparse
import ast
import concurrent.futures as cf
import copy
import dataclasses
import datetime as dt
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
EXPLAINED = ROOT / "bench" / "mutation_explained.json"
RESULTS = ROOT / "bench" / "results"

# ------------------------------------------------------------------ what is mutated

def _tests(pattern: str) -> list[str]:
    return sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob(pattern))


# Python targets without numba kernels run only the tests that execute the mutated lines
# (coverage selection, see the module docstring): their lists can be generous.
LECTURE_TESTS = ["tests/test_sims_facts.py", *_tests("test_sims_lecture_ch*.py")]
EXERCISE_TESTS = _tests("test_exercises_ch*.py")
GRADING_TESTS = [*_tests("test_grading_*.py"), *EXERCISE_TESTS]
ACCOUNT_TESTS = ["tests/test_accounts_service.py", "tests/test_auth.py",
                 "tests/test_exercises_api.py", "tests/test_gradebook.py"]
KERNEL_TESTS = ("tests/test_sims_blocks.py", "tests/test_controller_steps.py",
                "tests/test_controller_cards.py", "tests/test_sims_controller_builders.py",
                "tests/test_sims_engine.py", "tests/test_sims_pendulum_loop.py",
                "tests/test_sims_state_feedback_step.py")


@dataclass(frozen=True)
class Target:
    """One file to mutate and the tests that must notice."""

    name: str
    path: str
    tests: tuple[str, ...]
    functions: tuple[str, ...] = ()  # qualified names; empty: every function in the file
    kind: str = "python"  # "python" or "cpp"
    warm: bool = False  # compile every scenario's kernels before a kernel mutant's tests
    # run the tests with NUMBA_DISABLE_JIT=1: the kernels' own source, interpreted (a
    # mutated kernel would otherwise recompile every kernel, ~25 s a mutant), and visible
    # to coverage, so each mutant runs only the tests that execute its lines
    interpreted: bool = False


TARGETS: tuple[Target, ...] = (
    # design formulas
    *(Target(f"design.{p.stem}", str(p.relative_to(ROOT)),
             (*_tests("test_sims_*.py"), *EXERCISE_TESTS))
      for p in sorted((ROOT / "sims" / "design").glob("*.py")) if p.stem != "__init__"),
    # controller steps and blocks
    # (numba kernels, run interpreted, so the lists are the focused unit tests:
    # tests/test_controller_steps.py compares each step with the firmware's bit for bit on
    # thousands of random inputs, test_sims_blocks.py the blocks with closed forms)
    *(Target(f"controllers.{p.stem}", str(p.relative_to(ROOT)), KERNEL_TESTS,
             interpreted=True)
      for p in sorted((ROOT / "sims" / "controllers").glob("*.py"))
      if p.stem not in ("__init__", "card", "cards")),
    Target("blocks", "sims/blocks.py", KERNEL_TESTS, interpreted=True),
    Target("metrics", "sims/metrics.py", ("tests/test_sims_metrics.py",
                                          "tests/test_sims_metrics_edges.py", *LECTURE_TESTS,
                                          "tests/test_sims_robustness.py")),
    # the compiled passes of the metrics (run interpreted, against their numpy oracle)
    Target("metric_passes", "sims/_metric_passes.py",
           ("tests/test_sims_metrics_passes.py", "tests/test_sims_metrics.py",
            "tests/test_sims_metrics_edges.py"), interpreted=True),
    # parser and grader
    Target("parser", "exercises/parser.py", tuple(GRADING_TESTS)),
    Target("grading", "exercises/grading.py", tuple(GRADING_TESTS)),
    # auth / CSRF
    Target("accounts", "app/services/accounts.py", tuple(ACCOUNT_TESTS)),
    Target("auth_router", "app/routers/auth.py", tuple(ACCOUNT_TESTS),
           functions=("client_ip", "rate_limit", "current_user", "instructor",
                      "check_origin", "_login_session", "register", "login", "logout")),
    # leases
    Target("leases", "app/routers/hardware.py", ("tests/test_hardware_api.py",),
           functions=("_check_lease", "_control", "disconnect", "run", "stop", "arm",
                      "estop")),
    # framing: the Python side and the firmware core
    Target("framing.py", "hardware/protocol.py",
           ("tests/test_hardware_core.py", "tests/test_virtual_device.py",
            "tests/test_hardware_api.py"),
           functions=("crc16", "cobs_encode", "cobs_decode", "encode_frame",
                      "FrameParser.feed", "FrameParser._decode")),
    Target("framing.cpp", "hardware/firmware/core/framing.cpp", ("make:hardware test",),
           kind="cpp"),
)

# ------------------------------------------------------------------ mutation operators

BINOP_SWAPS: dict[type, type] = {
    ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
    ast.FloorDiv: ast.Div, ast.Mod: ast.FloorDiv, ast.Pow: ast.Mult,
    ast.BitAnd: ast.BitOr, ast.BitOr: ast.BitAnd, ast.BitXor: ast.BitOr,
    ast.LShift: ast.RShift, ast.RShift: ast.LShift,
}
CMP_SWAPS: dict[type, type] = {
    ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is,
    ast.In: ast.NotIn, ast.NotIn: ast.In,
}
CALL_SWAPS = {"min": "max", "max": "min", "floor": "ceil", "ceil": "floor",
              "any": "all", "all": "any", "amin": "amax", "amax": "amin",
              "argmin": "argmax", "argmax": "argmin", "nanmax": "nanmin",
              "nanmin": "nanmax", "isclose": None}
DROP_CALLS = {"abs", "fabs", "round"}  # f(x) -> x


@dataclass
class Mutant:
    """One change: where, what, and how it ended."""

    id: str
    target: str
    path: str
    line: int
    operator: str
    original: str
    mutated: str
    end_line: int = 0  # last source line of the mutated node (0: same as line)
    status: str = "pending"  # killed | survived | timeout | error
    seconds: float = 0.0
    detail: str = ""
    explanation: str | None = None
    source: str = field(default="", repr=False)  # the whole mutated file
    commit: str = field(default="", repr=False)  # of the tree it was run on (merging)


def _skip_ids(tree: ast.AST) -> set[int]:
    """Nodes never mutated: docstrings, annotations, decorators, f-strings, messages."""
    skip: set[int] = set()

    def mark(node: ast.AST | None) -> None:
        if node is not None:
            for n in ast.walk(node):
                skip.add(id(n))

    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            for d in node.decorator_list:
                mark(d)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                mark(node.returns)
                for a in [*node.args.args, *node.args.kwonlyargs, *node.args.posonlyargs,
                          node.args.vararg, node.args.kwarg]:
                    if a is not None:
                        mark(a.annotation)
        if isinstance(node, ast.AnnAssign):
            mark(node.annotation)
        if isinstance(node, ast.JoinedStr):
            mark(node)
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            mark(node)  # docstrings and bare strings
        if isinstance(node, ast.Raise):
            mark(node)  # which exception is raised is tested; its message text is not
    return skip


def _functions(tree: ast.Module) -> list[tuple[str, ast.AST]]:
    """(qualified name, node) of every function, methods as ``Class.method``."""
    out: list[tuple[str, ast.AST]] = []

    def visit(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                out.append((prefix + node.name, node))
                visit(node.body, prefix + node.name + ".")
            elif isinstance(node, ast.ClassDef):
                visit(node.body, prefix + node.name + ".")

    visit(tree.body, "")
    return out


def _sites(node: ast.AST) -> list[tuple[str, Any]]:
    """The mutations possible at one node: ``(operator name, how)``."""
    out: list[tuple[str, Any]] = []
    if isinstance(node, (ast.BinOp, ast.AugAssign)) and type(node.op) in BINOP_SWAPS:
        out.append((f"{type(node.op).__name__}->{BINOP_SWAPS[type(node.op)].__name__}",
                    ("op", BINOP_SWAPS[type(node.op)])))
    elif isinstance(node, ast.Compare):
        for i, op in enumerate(node.ops):
            if type(op) in CMP_SWAPS:
                out.append((f"{type(op).__name__}->{CMP_SWAPS[type(op)].__name__}",
                            ("cmp", i, CMP_SWAPS[type(op)])))
    elif isinstance(node, ast.BoolOp):
        new = ast.Or if isinstance(node.op, ast.And) else ast.And
        out.append((f"{type(node.op).__name__}->{new.__name__}", ("bool", new)))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.Not, ast.USub)):
        out.append((f"drop {type(node.op).__name__}", ("unary",)))
    elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
        out.append(("number+1", ("const", node.value + 1)))
    elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
        out.append(("not bool", ("const", not node.value)))
    elif isinstance(node, ast.Call):
        name = (node.func.attr if isinstance(node.func, ast.Attribute)
                else node.func.id if isinstance(node.func, ast.Name) else "")
        if CALL_SWAPS.get(name):
            out.append((f"{name}->{CALL_SWAPS[name]}", ("call", CALL_SWAPS[name])))
        if name in DROP_CALLS and len(node.args) == 1 and not node.keywords:
            out.append((f"drop {name}()", ("dropcall",)))
    elif isinstance(node, ast.Break):
        out.append(("break->continue", ("stmt", ast.Continue)))
    elif isinstance(node, ast.Continue):
        out.append(("continue->break", ("stmt", ast.Break)))
    return out


def _apply(node: ast.AST, how: Any) -> ast.AST:
    """A mutated copy of ``node`` (returned; the caller puts it in place)."""
    kind = how[0]
    new = copy.copy(node)
    if kind == "op":
        new.op = how[1]()
    elif kind == "cmp":
        new.ops = list(node.ops)
        new.ops[how[1]] = how[2]()
    elif kind == "bool":
        new.op = how[1]()
    elif kind == "unary":
        return node.operand
    elif kind == "const":
        new.value = how[1]
    elif kind == "call":
        new.func = copy.copy(node.func)
        if isinstance(new.func, ast.Attribute):
            new.func.attr = how[1]
        else:
            new.func.id = how[1]
    elif kind == "dropcall":
        return node.args[0]
    elif kind == "stmt":
        return ast.copy_location(how[1](), node)
    return new


def python_mutants(target: Target, src: str) -> list[Mutant]:
    """Every mutant of one Python target (its source ``src``), in file order."""
    tree = ast.parse(src)
    skip = _skip_ids(tree)
    funcs = _functions(tree)
    wanted = [(q, f) for q, f in funcs if not target.functions or q in target.functions]
    if target.functions:
        missing = set(target.functions) - {q for q, _ in funcs}
        if missing:
            raise SystemExit(f"{target.name}: no function(s) {sorted(missing)} in "
                             f"{target.path}")
    inner = {id(n) for q, f in funcs for n in ast.walk(f) if n is not f}
    out: list[Mutant] = []
    seen: dict[str, int] = {}
    for qual, func in wanted:
        # a nested function is mutated as its own entry, not twice
        nested = {id(n) for q, f in funcs if q.startswith(qual + ".") for n in ast.walk(f)}
        for node in ast.walk(func):
            if id(node) in skip or id(node) in nested or (node is func):
                continue
            if id(node) not in inner:
                continue
            for opname, how in _sites(node):
                segment = ast.get_source_segment(src, node) or ast.unparse(node)
                segment = " ".join(segment.split())[:80]
                base = f"{target.path}::{qual}::{opname}::{segment}"
                seen[base] = seen.get(base, 0) + 1
                mutated_node = _apply(node, how)
                out.append(Mutant(
                    id=f"{base}#{seen[base]}", target=target.name, path=target.path,
                    line=getattr(node, "lineno", 0),
                    end_line=getattr(node, "end_lineno", None) or getattr(node, "lineno", 0),
                    operator=opname, original=segment,
                    mutated=" ".join(ast.unparse(mutated_node).split())[:80],
                    source=_mutated_source(tree, node, mutated_node)))
    return out


def _mutated_source(tree: ast.Module, node: ast.AST, replacement: ast.AST) -> str:
    """The module's source with ``node`` replaced (the tree itself is left unchanged)."""
    # swap the node in its parent, unparse, swap it back
    parents = [(p, f, v) for p in ast.walk(tree) for f, v in ast.iter_fields(p)
               if v is node or (isinstance(v, list) and any(x is node for x in v))]
    for parent, fname, value in parents:
        if value is node:
            setattr(parent, fname, replacement)
        else:
            setattr(parent, fname, [replacement if x is node else x for x in value])
    try:
        text = ast.unparse(ast.fix_missing_locations(tree))
    finally:
        for parent, fname, value in parents:
            setattr(parent, fname, value)
    return text + "\n"


# C++: token-level mutations outside comments and preprocessor lines
_CPP_TOKEN = re.compile(r"==|!=|<=|>=|&&|\|\||\+\+|--|<<=|>>=|<<|>>|\+=|-=|\^=|&=|\|="
                        r"|(?<![\w.])\d+[uU]?(?![\w.])|[-+*/%<>&|^]")
_CPP_SWAPS = {"==": "!=", "!=": "==", "<=": "<", ">=": ">", "&&": "||", "||": "&&",
              "++": "--", "--": "++", "<<": ">>", ">>": "<<", "+=": "-=", "-=": "+=",
              "^=": "|=", "&=": "|=", "|=": "&=", "+": "-", "-": "+", "*": "/", "/": "*",
              "%": "/", "&": "|", "|": "&", "^": "|"}


def _blank_comments(text: str) -> str:
    """``text`` with comments and preprocessor lines replaced by spaces (same offsets)."""
    out = list(text)
    i, n = 0, len(text)
    while i < n:
        if text.startswith("//", i) or (text[i] == "#" and (i == 0 or text[i - 1] == "\n")):
            j = text.find("\n", i)
            j = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i)
            j = n if j < 0 else j + 2
        elif text[i] in "\"'":  # string and char literals
            j = i + 1
            while j < n and text[j] != text[i]:
                j += 2 if text[j] == "\\" else 1
            j += 1
        else:
            i += 1
            continue
        for k in range(i, min(j, n)):
            if out[k] != "\n":
                out[k] = " "
        i = j
    return "".join(out)


def cpp_mutants(target: Target, text: str) -> list[Mutant]:
    """Token mutants of a C++ file (``<``/``>`` only where they are not template brackets)."""
    code = _blank_comments(text)
    out: list[Mutant] = []
    seen: dict[str, int] = {}
    for m in _CPP_TOKEN.finditer(code):
        tok = m.group()
        line_start = code.rfind("\n", 0, m.start()) + 1
        line_end = code.find("\n", m.end())
        line = code[line_start:line_end if line_end >= 0 else len(code)]
        if tok.rstrip("uU").isdigit():
            digits = tok.rstrip("uU")
            new = str(int(digits) + 1) + tok[len(digits):]
        elif tok in ("<", ">"):
            if re.search(r"(template|_cast|std::\w+|array|span)\s*<", line):
                continue  # template brackets on this line: too easy to mistake
            new = tok + "="
        elif tok in _CPP_SWAPS:
            new = _CPP_SWAPS[tok]
        else:
            continue
        src = text[:m.start()] + new + text[m.end():]
        lineno = text.count("\n", 0, m.start()) + 1
        segment = " ".join(line.split())[:80]
        base = f"{target.path}::L{lineno}::{tok}->{new}::{segment}"
        seen[base] = seen.get(base, 0) + 1
        mutated_line = src[line_start:src.find("\n", line_start)]
        out.append(Mutant(id=f"{base}#{seen[base]}", target=target.name, path=target.path,
                          line=lineno, operator=f"{tok}->{new}", original=segment,
                          mutated=" ".join(mutated_line.split())[:80], source=src))
    return out


# ------------------------------------------------------------------ running them


def _copy_tree(dest: Path, rev: str) -> None:
    """The committed tree at ``rev`` (not the work tree: work in progress is not tested)."""
    archive = subprocess.run(["git", "archive", "--format=tar", rev], cwd=ROOT, check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)


PYTEST_ARGS = ["-x", "-q", "-p", "no:cacheprovider", "--no-header",
               "-W", "ignore::DeprecationWarning"]
PYTEST = [sys.executable, "-m", "pytest", *PYTEST_ARGS]


def _command(target: Target, workdir: Path, selection: list[str] | None = None) -> list[str]:
    """The target's test command; ``selection``: only these pytest node ids."""
    if target.tests[0].startswith("make:"):
        return ["make", "-s", "-C", target.tests[0][5:].split()[0],
                *target.tests[0][5:].split()[1:]]
    if selection is not None:
        args = workdir / ".mutation-selection.txt"
        args.write_text("\n".join(selection) + "\n")
        return [*PYTEST, f"@{args}"]
    tests = [t for t in target.tests if (workdir / t.split("::")[0]).exists()]
    return [*PYTEST, *tests]


#: compile every kernel every scenario uses (one short run each) — see Worker.run
WARM_KERNELS = [sys.executable, "-c",
                "import sims\n"
                "for sc in sims.list_scenarios():\n"
                "    sims.run(sc.id, max_points=10, duration=None if sc.kind != 'time' "
                "else max(10 * sc.dt, min(sc.duration, 1.0)))\n"]
WARM_TIMEOUT = 1800.0  # s


def _kernel_file(source: str) -> bool:
    return "njit" in source


def _coverable(target: Target, workdir: Path) -> bool:
    """Whether line coverage can tell which tests run a line of the target: not for a file
    of numba kernels (compiled code is invisible to coverage) unless the target runs
    interpreted, nor for C++."""
    return target.kind == "python" and (
        target.interpreted or "njit" not in (workdir / target.path).read_text())


_COVERAGE: dict[tuple[tuple[str, ...], str, bool], tuple[Any, float]] = {}
#: seconds of each test (setup + call + teardown) in the coverage baselines, by
#: (interpreted, node id): a mutant's time limit scales with the tests it runs
_DURATIONS: dict[tuple[bool, str], float] = {}
_DURATION_LINE = re.compile(r"^([0-9.]+)s (?:setup|call|teardown) +(\S.*)$")


def _line_tests(target: Target, workdir: Path) -> tuple[dict[int, set[str]], float]:
    """Run the target's tests once under coverage with per-test contexts: for every line of
    the target file the pytest node ids that execute it (``""``: only at import time).

    One run serves every target with the same tests in the same directory (the design
    modules, say); it is also the target's baseline: its time sets the timeout.
    """
    from coverage import CoverageData

    folder = str(Path(target.path).parent)
    key = (target.tests, folder, target.interpreted)
    if key not in _COVERAGE:
        data_file = workdir / f".mutation-coverage-{len(_COVERAGE)}"
        tests = [t for t in target.tests if (workdir / t.split("::")[0]).exists()]
        cmd = [*PYTEST, f"--cov={folder}", "--cov-context=test", "--cov-report=",
               "--durations=0", "--durations-min=0", *tests]
        env = {**_env(workdir, target.interpreted), "COVERAGE_FILE": str(data_file)}
        t0 = time.perf_counter()
        p = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
        took = time.perf_counter() - t0
        if p.returncode != 0:
            tail = " | ".join((p.stdout + p.stderr).strip().splitlines()[-3:])
            raise SystemExit(f"baseline of {target.name} fails under coverage: {tail}")
        for line in p.stdout.splitlines():
            m = _DURATION_LINE.match(line.strip())
            if m:
                k = (target.interpreted, m.group(2).strip())
                _DURATIONS[k] = _DURATIONS.get(k, 0.0) + float(m.group(1))
        data = CoverageData(str(data_file))
        data.read()
        _COVERAGE[key] = (data, took)
    data, took = _COVERAGE[key]
    path = str((workdir / target.path).resolve())
    by_line = data.contexts_by_lineno(path) if path in data.measured_files() else {}
    out: dict[int, set[str]] = {}
    for line, contexts in by_line.items():
        out[line] = {c.rsplit("|", 1)[0] if c else "" for c in contexts}
    return out, took


def _env(workdir: Path, interpreted: bool = False) -> dict[str, str]:
    # one numba cache root for every worker: its directories are keyed by a hash of the
    # kernel sources (sims/_numba_cache.py), so a worker whose mutant changes a kernel
    # compiles into a directory of its own and the unmutated kernels compile once for all
    env = {**os.environ, "PYTHONPATH": str(workdir),
           "CONTROL_LAB_CACHE_DIR": str(workdir.parent / "numba-cache"),
           "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("NUMBA_DISABLE_JIT", None)
    if interpreted:
        env["NUMBA_DISABLE_JIT"] = "1"
    return env


def _run(cmd: list[str], workdir: Path, timeout: float,
         interpreted: bool = False) -> tuple[str, float, str]:
    import signal

    t0 = time.perf_counter()
    # a session of its own: at the timeout the whole group goes (make's test binary too,
    # which would otherwise spin on in the background)
    proc = subprocess.Popen(cmd, cwd=workdir, env=_env(workdir, interpreted),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return "timeout", time.perf_counter() - t0, ""
    took = time.perf_counter() - t0
    p = subprocess.CompletedProcess(cmd, proc.returncode, out, "")
    tail = (p.stdout + p.stderr).strip().splitlines()[-3:]
    if p.returncode == 0:
        return "survived", took, ""
    if p.returncode in (4, 5):  # usage error / no tests collected: the harness, not a kill
        return "error", took, " | ".join(tail)
    return "killed", took, " | ".join(tail)


# ------------------------------------------------------------------ the fork server

#: third-party modules a worker's fork server imports once (each mutant's tests then fork
#: from it and import only the project, fresh from the mutated copy)
PRELOAD_THIRD_PARTY = (
    "numpy", "scipy.linalg", "scipy.signal", "scipy.optimize", "scipy.integrate", "sympy",
    "numba", "control", "fastapi", "fastapi.testclient", "starlette", "sqlalchemy",
    "pydantic", "httpx", "alembic", "argon2", "orjson", "serial", "pytest", "_pytest.python",
    "playwright.sync_api",
)
#: project packages a server may import too, for a target outside them: ``sims`` (with
#: its compiled kernels) imports nothing of app/exercises/hardware (checked at start)
PRELOAD_PROJECT = ("sims", "sims.scenarios", "sims.controllers.cards")
PROJECT_PACKAGES = ("app", "exercises", "hardware", "sims", "bench", "tests")

FORK_SERVER = r'''
import json, os, sys, threading
preload, project = json.loads(sys.argv[1]), json.loads(sys.argv[2])
for name in preload:
    try:
        __import__(name)
    except ImportError:
        pass
allowed = {p.split(".")[0] for p in preload}
leaked = sorted({m.split(".")[0] for m in sys.modules} & (set(project) - allowed))
if leaked or threading.active_count() != 1:
    sys.exit(f"fork server: imported {leaked}, {threading.active_count()} threads")
channel = os.fdopen(os.dup(1), "w")
devnull = os.open(os.devnull, os.O_RDWR)
os.dup2(devnull, 1)
channel.write("ready\n"); channel.flush()
for line in sys.stdin:
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        os.setsid()  # its own process group: a timeout kills it and what it started
        # a mutant that makes memory grow without bound fails (MemoryError) at 6 GiB
        # instead of taking the machine down
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (6 << 30, 6 << 30))
        log = os.open(req["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(devnull, 0); os.dup2(log, 1); os.dup2(log, 2)
        code = 3
        try:
            import pytest
            code = int(pytest.main(req["args"]))
        finally:
            sys.stdout.flush(); sys.stderr.flush()
            os._exit(code)
    channel.write(json.dumps({"pid": pid}) + "\n"); channel.flush()
    _, status = os.waitpid(pid, 0)
    channel.write(json.dumps({"rc": os.waitstatus_to_exitcode(status)}) + "\n")
    channel.flush()
'''


class ForkServer:
    """A Python process that has imported the heavy third-party modules (and, for a target
    outside ``sims``, ``sims`` with its kernels) once; every test run forks from it.

    A forked child imports the project fresh from the worker's copy, so it sees the
    mutated file exactly as a new ``python -m pytest`` would, ~3–6 s sooner.
    """

    def __init__(self, workdir: Path, preload: tuple[str, ...],
                 interpreted: bool = False) -> None:
        self.workdir, self.preload, self.interpreted = workdir, preload, interpreted
        self.proc = subprocess.Popen(
            [sys.executable, "-c", FORK_SERVER, json.dumps(list(preload)),
             json.dumps(list(PROJECT_PACKAGES))],
            cwd=workdir, env=_env(workdir, interpreted), stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE)
        self._buffer = b""
        self.child: int | None = None
        line = self._readline(time.monotonic() + 300)
        if line != "ready":
            err = self.proc.stderr.read().decode() if self.proc.stderr else ""
            raise SystemExit(f"fork server did not start: {line!r} {err[-500:]}")

    def _readline(self, deadline: float) -> str | None:
        """One line of the server's channel, or None at the deadline."""
        import select

        fd = self.proc.stdout.fileno()  # type: ignore[union-attr]
        while b"\n" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([fd], [], [], left)
            if ready:
                chunk = os.read(fd, 65536)
                if not chunk:
                    return ""
                self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        return line.decode()

    def pytest(self, args: list[str], timeout: float) -> tuple[int | None, float, str]:
        """Run ``pytest.main(args)`` in a forked child: (exit code or None at the timeout,
        seconds, the last lines of its output)."""
        import signal

        log = self.workdir / ".mutation-pytest.log"
        t0 = time.perf_counter()
        self.proc.stdin.write((json.dumps({"args": args, "log": str(log)}) + "\n").encode())
        self.proc.stdin.flush()
        pid = json.loads(self._readline(time.monotonic() + 60) or "{}")["pid"]
        self.child = pid
        line = self._readline(time.monotonic() + timeout)
        self.child = None
        took = time.perf_counter() - t0
        code: int | None
        if line is None:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self._readline(time.monotonic() + 60)  # its exit status: stay in step
            code = None
        else:
            code = int(json.loads(line)["rc"])
        tail = log.read_text(errors="replace").strip().splitlines()[-3:] if log.exists() \
            else []
        return code, took, " | ".join(tail)

    def close(self) -> None:
        import signal

        if self.child is not None:  # a test run in its own session outlives the server
            try:
                os.killpg(self.child, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if self.proc.poll() is None:
            self.proc.stdin.close()  # type: ignore[union-attr]
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def _preload(target: Target) -> tuple[str, ...]:
    """What a target's fork server imports: never a module the mutant can change."""
    outside_sims = not target.path.startswith("sims/")
    return PRELOAD_THIRD_PARTY + (PRELOAD_PROJECT if outside_sims else ())


class Worker:
    """A private copy of the project where mutants are applied one at a time."""

    def __init__(self, index: int, base: Path, rev: str, fork: bool = True) -> None:
        self.dir = base / f"w{index}"
        self.dir.mkdir(parents=True)
        _copy_tree(self.dir, rev)
        self.fork = fork
        self.server: ForkServer | None = None

    def _server(self, target: Target) -> ForkServer:
        """The fork server for ``target``'s preload set (started on first use)."""
        preload = _preload(target)
        if self.server is None or (self.server.preload, self.server.interpreted) != (
                preload, target.interpreted):
            self.close()
            self.server = ForkServer(self.dir, preload, target.interpreted)
        return self.server

    def close(self) -> None:
        if self.server is not None:
            self.server.close()
            self.server = None

    def tests(self, target: Target, selection: list[str] | None,
              timeout: float) -> tuple[str, float, str]:
        """The target's tests (or ``selection``) on the copy as it is now: (status, s, tail)."""
        cmd = _command(target, self.dir, selection)
        if not (self.fork and cmd[:3] == PYTEST[:3]):
            return _run(cmd, self.dir, timeout, target.interpreted)
        code, took, tail = self._server(target).pytest(cmd[3:], timeout)
        log = self.dir / ".mutation-pytest.log"
        log_text = log.read_text(errors="replace") if log.exists() else ""
        if code is None:
            return "timeout", took, ""
        if code == 0:
            return "survived", took, ""
        if code == 5 or (code == 4 and "Error" not in log_text):
            # no tests collected / a usage error: the harness, not a kill (a mutant that
            # breaks the import of the conftest also ends in 4, with its traceback: killed)
            return "error", took, tail
        return "killed", took, tail

    def baseline(self, target: Target) -> float:
        status, took, detail = self.tests(target, None, 3600)
        if status != "survived":
            raise SystemExit(f"baseline of {target.name} fails in the copy: {detail}")
        return took

    def run(self, target: Target, mutant: Mutant, timeout: float,
            line_tests: dict[int, set[str]] | None = None, factor: float = 4.0) -> Mutant:
        """Apply ``mutant``, run the tests that execute its lines (all of the target's when
        ``line_tests`` is None or a line runs only at import), put the file back.

        ``timeout`` is the limit for all the target's tests; a selection gets ``factor``
        times its tests' baseline seconds (+30 s to start), at least 60 s, at most that."""
        selection: list[str] | None = None
        if line_tests is not None:
            ids: set[str] = set()
            lines = range(mutant.line, max(mutant.line, mutant.end_line) + 1)
            covered = [line_tests[ln] for ln in lines if ln in line_tests]
            for c in covered:
                ids |= c
            if not covered:
                mutant.status, mutant.detail = "survived", "no test executes this line"
                return mutant
            if "" not in ids:  # module-level code affects everything: all tests then
                # in the order of the target's test files: its own unit tests come first
                order = {f: i for i, f in enumerate(target.tests)}
                selection = sorted(ids, key=lambda n: (order.get(n.split("::")[0], 99), n))
                known = [_DURATIONS.get((target.interpreted, n)) for n in selection]
                if all(k is not None for k in known):
                    timeout = min(timeout, max(60.0 * factor / 4.0,
                                               factor * sum(known) + 30.0))  # type: ignore
        path = self.dir / mutant.path
        original = path.read_bytes()
        try:
            path.write_text(mutant.source)
            if target.warm and _kernel_file(mutant.source):
                # a mutated kernel recompiles every kernel (sims/_numba_cache.py): compile
                # them first, without the tests' time limit, so that a slow compilation on a
                # busy machine is never mistaken for a mutant that made the tests hang
                status, took, detail = _run(WARM_KERNELS, self.dir, WARM_TIMEOUT)
                if status != "survived":
                    mutant.status, mutant.seconds = status, took
                    mutant.detail = f"compiling the kernels: {detail}"
                    return mutant
            mutant.status, mutant.seconds, mutant.detail = self.tests(target, selection,
                                                                      timeout)
            if mutant.status == "timeout":
                mutant.detail = f"over {timeout:.0f} s"
        finally:
            path.write_bytes(original)
        return mutant


def _run_all(workers: list[Worker], target: Target, mutants: list[Mutant], timeout: float,
             line_tests: dict[int, set[str]] | None,
             on_done: Callable[[Mutant], None] | None = None,
             factor: float = 4.0) -> list[Mutant]:
    """Run ``mutants`` on the workers, one at a time each; print a mark per mutant and
    hand each to ``on_done`` as it finishes (a run killed half-way keeps what it did)."""
    done_list: list[Mutant] = []
    free = list(workers)
    with cf.ThreadPoolExecutor(len(workers)) as pool:
        pending: dict[cf.Future[Mutant], Worker] = {}
        queue = list(mutants)
        while queue or pending:
            while queue and free:
                w = free.pop()
                pending[pool.submit(w.run, target, queue.pop(0), timeout, line_tests,
                                    factor)] = w
            done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                m = fut.result()
                free.append(pending.pop(fut))
                done_list.append(m)
                if on_done is not None:
                    on_done(m)
                print({"killed": ".", "timeout": "t", "survived": "S", "error": "E"}[m.status],
                      end="", flush=True)
    return done_list


def collect(names: list[str] | None, rev: str) -> list[tuple[Target, list[Mutant]]]:
    """The targets selected by ``names`` and their mutants, from the tree at ``rev``."""
    out = []
    for t in TARGETS:
        if names and t.name not in names and not any(t.name.startswith(n + ".")
                                                     for n in names):
            continue
        src = subprocess.run(["git", "show", f"{rev}:{t.path}"], cwd=ROOT, check=True,
                             capture_output=True, text=True).stdout
        out.append((t, cpp_mutants(t, src) if t.kind == "cpp" else python_mutants(t, src)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", type=int, default=max(1, (os.cpu_count() or 2)))
    ap.add_argument("--only", nargs="*", help="target names (prefixes: design, controllers)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--timeout-factor", type=float, default=4.0)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--rev", default="HEAD", help="the commit whose tree is mutated")
    ap.add_argument("--tests", nargs="+", default=None,
                    help="run these tests instead of the targets' own (a quick survey)")
    ap.add_argument("--no-select", dest="select", action="store_false",
                    help="run every test of the target for every mutant (default: only the "
                         "tests whose coverage includes the mutated lines, for Python files "
                         "without numba kernels)")
    ap.add_argument("--no-fork", dest="fork", action="store_false",
                    help="start a new python for every test run (default: fork it from a "
                         "server that has imported the third-party modules once)")
    ap.add_argument("--retry-timeouts", action="store_true",
                    help="run the mutants that timed out again with 4x the time limit")
    ap.add_argument("--ids", type=Path, default=None,
                    help="run only the mutants whose ids are listed (one per line) in this "
                         "file, e.g. the survivors of an earlier run")
    ap.add_argument("--progress", type=Path, default=None,
                    help="append each mutant to this JSON-lines file as it finishes")
    ap.add_argument("--resume", type=Path, default=None,
                    help="a --progress file of an interrupted run: its finished mutants (of "
                         "an older commit: its kills, where the file is unchanged) are not "
                         "run again and go into this report")
    ap.add_argument("--readme", action="store_true",
                    help="with --merge: put the report's summary table into README.md")
    ap.add_argument("--merge", nargs="+", type=Path,
                    help="combine the reports of partial runs into one (no mutants run)")
    args = ap.parse_args()

    if args.merge:
        explained = json.loads(EXPLAINED.read_text()) if EXPLAINED.exists() else {}
        merged, seconds, parts = merge_parts(args.merge, args.rev)
        for m in merged:
            m.explanation = explained.get(m.id)
        out = report(merged, explained, seconds, args.out, _commit(args.rev), parts)
        if args.readme:
            update_readme(out)
        return
    plan = collect(args.only, args.rev)
    if args.tests:
        plan = [(dataclasses.replace(t, tests=tuple(args.tests)), ms) for t, ms in plan]
    if args.ids:
        wanted = {line.strip() for line in args.ids.read_text().splitlines() if line.strip()}
        plan = [(t, [m for m in ms if m.id in wanted]) for t, ms in plan]
        plan = [(t, ms) for t, ms in plan if ms]
    if args.list:
        for t, ms in plan:
            print(f"{t.name}: {len(ms)} mutants")
            for m in ms:
                print(f"  L{m.line:<5} {m.operator:<16} {m.original}  ->  {m.mutated}")
        print(f"total {sum(len(ms) for _, ms in plan)}")
        return
    explained: dict[str, str] = json.loads(EXPLAINED.read_text()) if EXPLAINED.exists() else {}
    commit = _commit(args.rev)
    resumed: list[Mutant] = []
    if args.resume and args.resume.exists():
        final = ("killed", "survived", "error") + (() if args.retry_timeouts else ("timeout",))
        unchanged: dict[tuple[str, str], bool] = {}

        def reusable(m: Mutant) -> bool:
            # the same commit: any verdict; an older one whose mutated file is unchanged:
            # a kill (tests added since can only kill more), survivors are run again
            if m.status not in final:
                return False
            if m.commit == commit:
                return True
            key = (m.path, m.commit)
            if key not in unchanged:
                unchanged[key] = bool(m.commit) and _unchanged(m.path, m.commit, commit)
            return unchanged[key] and m.status == "killed"

        done = {m.id: m for m in _read_progress(args.resume) if reusable(m)}
        resumed = [done[m.id] for _, ms in plan for m in ms if m.id in done]
        plan = [(t, [m for m in ms if m.id not in done]) for t, ms in plan]
        print(f"resumed {len(resumed)} finished mutants from {args.resume}", flush=True)

    def keep(m: Mutant) -> None:
        m.commit = commit
        if args.progress and m.status != "pending":
            with args.progress.open("a") as fh:
                row = {k: v for k, v in asdict(m).items() if k != "source"}
                fh.write(json.dumps(row | {"commit": commit}) + "\n")

    import signal

    # SIGTERM (kill, a CI timeout) ends the run through ``finally``: the workers' test runs
    # are killed and the copies removed, the progress file keeps what finished
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    started = time.time()
    base = Path(tempfile.mkdtemp(prefix="control-lab-mutation-"))
    results: list[Mutant] = []
    try:
        workers = [Worker(i, base, args.rev, fork=args.fork) for i in range(args.jobs)]
        baselines: dict[tuple[str, ...], float] = {}
        for target, mutants in plan:
            # one baseline (the copies are identical and share the numba cache): under
            # coverage for a target whose tests are selected, else a plain run; once per
            # test list
            line_tests = None
            if args.select and _coverable(target, workers[0].dir):
                line_tests, t_base = _line_tests(target, workers[0].dir)
            else:
                if target.tests not in baselines:
                    baselines[target.tests] = workers[0].baseline(target)
                t_base = baselines[target.tests]
            timeout = max(60.0, args.timeout_factor * t_base)
            print(f"{target.name}: {len(mutants)} mutants, baseline {t_base:.1f} s"
                  f"{', tests selected by coverage' if line_tests is not None else ''}",
                  flush=True)
            rounds = [(list(mutants), timeout)]
            while rounds:
                queue, limit = rounds.pop(0)
                retry_later = args.retry_timeouts and limit == timeout

                def keep_final(m: Mutant, retry_later: bool = retry_later) -> None:
                    # a first-round timeout that gets a retry is written after the retry
                    if not (retry_later and m.status == "timeout"):
                        keep(m)

                finished = _run_all(workers, target, queue, limit, line_tests,
                                    on_done=keep_final,
                                    factor=args.timeout_factor * limit / timeout)
                timed_out = [m for m in finished if m.status == "timeout"]
                if args.retry_timeouts and timed_out and limit == timeout:
                    print(f" (again with {4 * timeout:.0f} s: {len(timed_out)} timeouts)",
                          end="", flush=True)
                    for m in timed_out:
                        m.status = "pending"
                    rounds.append((timed_out, 4 * timeout))
                    finished = [m for m in finished if m.status != "pending"]
                for m in finished:
                    m.explanation = explained.get(m.id)
                    results.append(m)
            print(flush=True)
    finally:
        for w in locals().get("workers", []):
            w.close()
        shutil.rmtree(base, ignore_errors=True)
    for m in resumed:
        m.explanation = explained.get(m.id)
    report(resumed + results, explained, time.time() - started, args.out, commit)


def _commit(rev: str) -> str:
    return subprocess.run(["git", "rev-parse", rev], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout.strip()


def _read_progress(path: Path) -> list[Mutant]:
    """The mutants of a --progress file (the last line of an id wins), with their commit."""
    rows: dict[str, Mutant] = {}
    for line in path.read_text().splitlines():
        if line.strip():
            d = json.loads(line)
            commit = d.pop("commit", "")
            m = Mutant(**{k: v for k, v in d.items() if k in Mutant.__dataclass_fields__})
            m.commit = commit
            rows[m.id] = m
    return list(rows.values())


def _unchanged(path: str, old: str, new: str) -> bool:
    """Whether ``path`` is the same file at commits ``old`` and ``new``."""
    return subprocess.run(["git", "diff", "--quiet", old, new, "--", path],
                          cwd=ROOT).returncode == 0


def merge_parts(files: list[Path], rev: str) -> tuple[list[Mutant], float, list[dict]]:
    """Combine reports (.json) and progress files (.jsonl) of partial runs into one.

    A part may be of an older commit than ``rev`` only where the mutated file is the same
    at both (its mutants are then the same mutants); tests added since can only kill
    more, so an older part's survivors are conservative. The last part naming a mutant
    wins (a re-run of the survivors after new tests replaces the first verdict).
    """
    head = _commit(rev)
    merged: dict[str, Mutant] = {}
    seconds = 0.0
    parts: list[dict] = []
    for f in files:
        if f.suffix == ".jsonl":
            ms = _read_progress(f)
            seconds += sum(m.seconds for m in ms)
        else:
            part = json.loads(f.read_text())
            seconds += part["duration_s"]
            ms = [Mutant(**{k: v for k, v in m.items() if k in Mutant.__dataclass_fields__})
                  for m in part["mutants"]]
            for m in ms:  # a resumed mutant keeps the commit it was run on
                m.commit = m.commit or part["commit"]
        stale = sorted({m.path for m in ms if not _unchanged(m.path, m.commit, head)})
        if stale:
            raise SystemExit(f"{f}: {stale} changed since the part's commit: run them again")
        for m in ms:
            merged[m.id] = m
        parts.append({"file": f.name, "commits": sorted({m.commit for m in ms}),
                      "targets": sorted({m.target for m in ms}), "mutants": len(ms)})
    return list(merged.values()), seconds, parts


def report(results: list[Mutant], explained: dict[str, str], seconds: float,
           out: Path | None, commit: str, parts: list[dict] | None = None) -> Path:
    killed = [m for m in results if m.status in ("killed", "timeout")]
    survivors = [m for m in results if m.status == "survived"]
    errors = [m for m in results if m.status == "error"]
    total = len(killed) + len(survivors)
    by_target: dict[str, dict[str, int]] = {}
    for m in results:
        d = by_target.setdefault(m.target, {"killed": 0, "total": 0, "survived": 0})
        if m.status != "error":
            d["total"] += 1
        d["killed"] += m.status in ("killed", "timeout")
        d["survived"] += m.status == "survived"
    body: dict[str, Any] = {
        "date": dt.datetime.now().isoformat(timespec="seconds"),
        "tool": "bench/mutation.py (AST mutants of Python, token mutants of C++)",
        "commit": commit,
        # partial runs merged into this report: each mutated file is the same at their
        # commits as at ``commit`` (checked by merge_parts)
        "parts": parts or [],
        "machine": {"cpu": _cpu_name(),
                    "cores": os.cpu_count(), "python": platform.python_version(),
                    "platform": platform.platform()},
        "killed": len(killed),
        "total": total,
        "kill_rate": round(len(killed) / total, 4) if total else None,
        "timeouts": sum(m.status == "timeout" for m in results),
        "errors": [asdict(m) | {"source": None} for m in errors],
        "duration_s": round(seconds, 1),
        "by_target": by_target,
        "survivors": [{k: v for k, v in asdict(m).items() if k not in ("source", "status",
                                                                        "detail")}
                      for m in survivors],
        "unexplained_survivors": sum(m.explanation is None for m in survivors),
        "stale_explanations": sorted(set(explained) - {m.id for m in results}),
        # every mutant, so partial runs (--only) can be merged (--merge)
        "mutants": [{k: v for k, v in asdict(m).items() if k not in ("source", "detail")}
                    | {"commit": m.commit or commit} for m in results],
    }
    body["summary_markdown"] = summary_markdown(body)
    out = out or RESULTS / f"mutation-{dt.date.today().isoformat()}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(body, indent=1, ensure_ascii=False) + "\n")
    print(f"killed {len(killed)}/{total} ({100 * len(killed) / max(total, 1):.1f} %), "
          f"{len(survivors)} survivors ({body['unexplained_survivors']} unexplained), "
          f"{len(errors)} errors -> {out}")
    return out


def _cpu_name() -> str:
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_grading import _cpu_model  # the benchmarks' own reading of the CPU

    return _cpu_model()


def summary_markdown(body: dict[str, Any]) -> str:
    """The README's table of a report: per target and in all."""
    rows = ["| target | mutants | killed | survivors (all explained?) | kill rate |",
            "|---|---:|---:|---:|---:|"]
    explained = {m["id"] for m in body["survivors"] if m.get("explanation")}
    for name, d in sorted(body["by_target"].items()):
        surv = [m for m in body["survivors"] if m["target"] == name]
        ok = all(m["id"] in explained for m in surv)
        rows.append(f"| {name} | {d['total']} | {d['killed']} | {d['survived']} "
                    f"({'yes' if ok else '**no**'}) | "
                    f"{100 * d['killed'] / max(d['total'], 1):.1f} % |")
    rows.append(f"| **all** | {body['total']} | {body['killed']} | {len(body['survivors'])} "
                f"({body['unexplained_survivors']} unexplained) | "
                f"**{100 * (body['kill_rate'] or 0):.1f} %** |")
    return "\n".join(rows)


def update_readme(report_file: Path, readme: Path = ROOT / "README.md") -> None:
    """Put the summary of ``report_file`` between the README's mutation-summary markers."""
    body = json.loads(report_file.read_text())
    text = readme.read_text()
    start, end = "<!-- mutation-summary -->", "<!-- /mutation-summary -->"
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    when = body["date"].replace("T", " ")[:16]
    intro = (f"Run of {when} at commit `{body['commit'][:10]}` on "
             f"{body['machine']['cpu']} ({body['machine']['cores']} cores), "
             f"{body['duration_s'] / 3600:.1f} h of worker time "
             f"([`{report_file.name}`](bench/results/{report_file.name})); timeouts count "
             f"as killed ({body['timeouts']}), {len(body['errors'])} harness errors:")
    readme.write_text(f"{head}{start}\n{intro}\n\n{body['summary_markdown']}\n{end}{tail}")


if __name__ == "__main__":
    main()
