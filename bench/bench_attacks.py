"""``/api/health`` latency during each denial-of-service attack of issue 14 (item 3).

Run (starts its own server on a free port with the product's default limits)::

    .venv/bin/python bench/bench_attacks.py [--repeats 3]

Writes ``bench/results/attacks-<date>.json``: per attack, what the server answered and the
health probe's latency (median, p99, max, in ms; a probe every 25 ms while the attack
runs), next to the ``idle`` baseline measured in the same run — the machine is shared, so
the ratio of an attack's p99 to the idle p99 is what to compare across machines. The
target of the issue: p99 < 200 ms during every attack.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import json
import os
import platform
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import attacks  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    rounds: list[list[dict]] = []
    with attacks.serve() as base:
        for _ in range(args.repeats):
            reports = [asyncio.run(attacks.measure(base, a)) for a in attacks.ATTACKS]
            rounds.append([r.summary() for r in reports])
            for r in reports:
                s = r.summary()
                print(f"{s['attack']:>24}: health p99 {s['health_ms']['p99']} ms "
                      f"(max {s['health_ms']['max']}), {s['outcome']}")
    out = {"date": dt.date.today().isoformat(), "machine": {
        "platform": platform.platform(), "cpus": os.cpu_count(),
        "python": platform.python_version()}, "rounds": rounds}
    path = RESULTS / f"attacks-{dt.date.today().isoformat()}.json"
    path.write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n")
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
