"""``python -m app [--host H] [--port P] [--data-dir D]``: serve Control Lab with uvicorn."""

from __future__ import annotations

import argparse
from pathlib import Path

import uvicorn

from .config import Settings
from .main import create_app


def main(argv: list[str] | None = None) -> None:
    """Parse flags (falling back to ``CONTROL_LAB_*`` variables) and run the server.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m app", description=__doc__)
    parser.add_argument("--host", help="interface to listen on (CONTROL_LAB_HOST, 127.0.0.1)")
    parser.add_argument("--port", type=int, help="port (CONTROL_LAB_PORT, 8000)")
    parser.add_argument("--data-dir", type=Path, help="data directory (CONTROL_LAB_DATA, ./data)")
    args = parser.parse_args(argv)
    settings = Settings.from_env(host=args.host, port=args.port, data_dir=args.data_dir)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    uvicorn.run(create_app(settings), host=settings.host, port=settings.port)


if __name__ == "__main__":
    main()
