"""Administration commands of Control Lab.

``python -m app.cli create-instructor --username X [--password-file F] [--course DEMO]``
    Create an instructor (or reset an instructor's password). Without ``--password-file``
    the password is prompted twice without echo. The file's first line is the password.
``python -m app.cli regrade [--exercise ex7.4]``
    Grade stored attempts again after a key fix. Changed attempts get the new
    verdict/score and ``regraded_at``; the old verdict and score are kept in their
    ``history``. Hand-graded attempts and free-text parts are skipped.
``python -m app.cli migrate``
    ``alembic upgrade head`` (the server also does this at startup).
``python -m app.cli import-roster --course LAB1 --file roster.csv [--replace] [--mode M]``
    Add the student ids (and names) of a roster CSV to a course; ``--replace`` also takes
    ids missing from the file off it; ``--mode roster|approval|open`` sets who may
    register (docs/exercises-api.md, Identity).
``python -m app.cli reset-password --course LAB1 --student 24t0001``
    Give a student a temporary password (printed; valid 3 days, to be changed at the
    next login); the student's sessions end.

The database is the server's: ``--database-url``, ``--data-dir`` (before or after the
sub-command) or the ``CONTROL_LAB_*`` variables (see :mod:`app.config`).
"""

from __future__ import annotations

import argparse
import getpass
import sys
import time
from pathlib import Path

from .config import Settings
from .db import REGISTRATION_MODES, Database
from .services import identity
from .services.accounts import DEMO_CODE, AccountError, create_instructor, ensure_demo_course
from .services.exercises import regrade


def open_db(database_url: str | None = None, data_dir: Path | None = None) -> Database:
    """The migrated database of these settings (demo course ensured)."""
    settings = Settings.from_env(database_url=database_url, data_dir=data_dir)
    if not settings.database_url:
        Path(settings.data_dir).mkdir(parents=True, exist_ok=True)
    db = Database(settings.db_url)
    db.migrate()
    ensure_demo_course(db)
    return db


def _read_password(path: Path | None) -> str:
    if path is not None:
        lines = path.read_text(encoding="utf-8").splitlines()
        return lines[0] if lines else ""
    first = getpass.getpass("password: ")
    if first != getpass.getpass("again: "):
        raise SystemExit("passwords differ")
    return first


def _database_options(parser: argparse.ArgumentParser, default: object) -> None:
    parser.add_argument("--database-url", default=default,
                        help="SQLAlchemy URL (CONTROL_LAB_DATABASE_URL)")
    parser.add_argument("--data-dir", type=Path, default=default,
                        help="data directory (CONTROL_LAB_DATA)")


def build_parser() -> argparse.ArgumentParser:
    """The parser; ``--database-url``/``--data-dir`` go before or after the sub-command."""
    parser = argparse.ArgumentParser(prog="python -m app.cli", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    _database_options(parser, None)
    # the sub-parsers' copies default to SUPPRESS: an option given before the sub-command
    # is not overwritten by the sub-parser's default when it is absent after it
    common = argparse.ArgumentParser(add_help=False)
    _database_options(common, argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", required=True)
    ci = sub.add_parser("create-instructor", parents=[common],
                        help="create an instructor account")
    ci.add_argument("--username", required=True)
    ci.add_argument("--password-file", type=Path,
                    help="file whose first line is the password (default: prompt)")
    ci.add_argument("--course", default=DEMO_CODE, help="course join code (default DEMO)")
    ci.add_argument("--display-name", default="")
    rg = sub.add_parser("regrade", parents=[common], help="grade stored attempts again")
    rg.add_argument("--exercise", help="only this exercise, e.g. ex7.4")
    sub.add_parser("migrate", parents=[common], help="alembic upgrade head")
    ir = sub.add_parser("import-roster", parents=[common],
                        help="add a roster CSV's student ids to a course")
    ir.add_argument("--course", required=True, help="course join code")
    ir.add_argument("--file", type=Path, help="the CSV (id[,name] per line); none: only --mode")
    ir.add_argument("--replace", action="store_true", help="take ids not in the file off")
    ir.add_argument("--mode", choices=REGISTRATION_MODES, help="who may register")
    rp = sub.add_parser("reset-password", parents=[common],
                        help="a temporary password for a student")
    rp.add_argument("--course", required=True, help="the student's course join code")
    rp.add_argument("--student", required=True, help="student id")
    wm = sub.add_parser("warm", help="compile the scenarios' kernels into this machine's "
                                     "numba cache (e.g. once on each Dask worker machine)")
    wm.add_argument("scenarios", nargs="*", help="scenario ids (default: all)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "warm":  # no database: a worker machine may have none
        return warm(args.scenarios)

    db = open_db(args.database_url, args.data_dir)
    try:
        if args.command == "create-instructor":
            password = _read_password(args.password_file)
            try:
                uid = create_instructor(db, args.username, password, args.course,
                                        args.display_name)
            except AccountError as exc:
                print(f"error: {exc.message}", file=sys.stderr)
                return 1
            print(f"instructor {args.username!r} ready (user id {uid}, course {args.course})")
        elif args.command in ("import-roster", "reset-password"):
            return _identity(db, args)
        elif args.command == "regrade":
            counts = regrade(db, args.exercise)
            print(" ".join(f"{k}={v}" for k, v in counts.items()))
        else:
            print("database is at head")
    finally:
        db.close()
    return 0


def _identity(db: Database, args: argparse.Namespace) -> int:
    """``import-roster`` / ``reset-password`` as an administrator (any course)."""
    try:
        if args.command == "reset-password":
            temp, expires = identity.reset_password(db, None, args.course, args.student)
            until = expires.strftime("%Y-%m-%d %H:%M")
            print(f"temporary password of {args.student}: {temp} (until {until} UTC)")
            return 0
        if args.file is not None:
            out = identity.import_roster(db, None, args.course,
                                         args.file.read_text(encoding="utf-8-sig"),
                                         args.replace)
            print(" ".join(f"{k}={out[k]}" for k in ("added", "updated", "removed", "total")))
            for row in out["refused"]:
                print(f"line {row['line']}: {row['value']!r} refused ({row['reason']})",
                      file=sys.stderr)
        if args.mode:
            print(f"registration={identity.set_registration(db, None, args.course, args.mode)}")
    except AccountError as exc:
        print(f"error: {exc.message}", file=sys.stderr)
        return 1
    return 0


def warm(scenario_ids: list[str]) -> int:
    """Run each scenario once, briefly, so that numba compiles and caches its kernels."""
    from sims import _numba_cache, get_scenario

    from .services.worker import init_worker

    for sid in scenario_ids:
        try:
            get_scenario(sid)
        except KeyError:
            print(f"error: unknown scenario {sid!r}", file=sys.stderr)
            return 1
    t0 = time.perf_counter()
    init_worker(tuple(scenario_ids) or None)
    print(f"kernels cached in {_numba_cache.cache_dir()} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
