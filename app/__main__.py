"""``python -m app [--host H] [--port P] [--data-dir D] [--dask-scheduler tcp://H:P]``: serve
Control Lab with uvicorn."""

from __future__ import annotations

import os

# The server runs in parallel across processes (simulation workers, batch, grading): a
# threaded BLAS inside each would only fight over the cores (ms of wake-ups per small
# product). Set before numpy is imported here or in any child process.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import uvicorn  # noqa: E402

from .config import Settings  # noqa: E402
from .edge import MAX_WEBSOCKET_MESSAGE  # noqa: E402
from .main import create_app  # noqa: E402


def proxy_options(settings: Settings) -> dict[str, Any]:
    """uvicorn's proxy-header options for ``settings``.

    uvicorn by default believes ``X-Forwarded-For`` from 127.0.0.1: behind a local proxy
    that passes the header on (or any local process) a client could send a new address
    per request and so escape the per-address login limits. Here no proxy is believed
    unless ``forwarded_allow_ips`` names it; then uvicorn takes the last address in the
    header that is not one of those proxies.
    """
    trusted = (settings.forwarded_allow_ips or "").strip()
    return {"proxy_headers": bool(trusted), "forwarded_allow_ips": trusted or None}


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
    parser.add_argument("--dask-scheduler", metavar="tcp://HOST:PORT",
                        help="run batch sweeps on this Dask scheduler's workers "
                             "(CONTROL_LAB_DASK_SCHEDULER; default: the local batch pool)")
    parser.add_argument("--forwarded-allow-ips", metavar="IP[,NET…]",
                        help="reverse proxies whose X-Forwarded-For is believed "
                             "(CONTROL_LAB_FORWARDED_ALLOW_IPS; default: none)")
    args = parser.parse_args(argv)
    settings = Settings.from_env(host=args.host, port=args.port, data_dir=args.data_dir,
                                 dask_scheduler=args.dask_scheduler,
                                 forwarded_allow_ips=args.forwarded_allow_ips)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    # no permessage-deflate: it would compress every websocket message on the one event
    # loop; live tuning deflates its large results in the workers instead (app.routers.tune).
    # A client's websocket message above the app's limit closes its socket (1009) before
    # it is buffered whole.
    uvicorn.run(create_app(settings), host=settings.host, port=settings.port,
                ws_per_message_deflate=False, ws_max_size=MAX_WEBSOCKET_MESSAGE,
                **proxy_options(settings))


if __name__ == "__main__":
    main()
