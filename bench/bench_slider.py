"""Slider feel of the scenario page: a parameter change → the plot repainted, in Chromium.

Run against a running server (``python -m app``)::

    .venv/bin/python bench/bench_slider.py [--base http://127.0.0.1:8000]

Writes ``bench/results/slider-<date>.json``. Drives ``scenario.html?id=fig5.14`` in Debian's
Chromium through Playwright (1440×900) and measures, in the page:

* **single change → repaint**: the slider of T_f is set and its ``input`` event fired; the
  time until the output plot shows the new run (its ``data-seq`` changes) and the next
  frame has been produced (``requestAnimationFrame`` + a task). One change at a time,
  the page idle in between. Targets: median ≤ 50 ms, p95 ≤ 100 ms.
* **continuous drag**: an ``input`` event on every animation frame for ``--drag-seconds``
  (the slider swept back and forth, as a hand drags it); counted: distinct runs drawn per
  second (target ≥ 20 frames/s), requests sent per second (at most one in flight, so at
  most one per answer), animation frames per second the page kept up, and the share of
  the main thread in long tasks (> 50 ms).

The machine is shared and loaded, so the same page also times references, interleaved with
the single changes so that they see the same load: the round trip of a trivial request
(``GET /api/health``), the round trip of the same run over HTTP (``POST …/run``, no
drawing), and the same repaint from the already drawn result (every plot redrawn,
``labScenario.repaintCached()``). The results hold the ratios of the latency to them.

Benchmarks never fail a test run: this script reports and exits 0 unless it crashes.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-quic"]
TARGET_MEDIAN_MS = 50.0
TARGET_P95_MS = 100.0
TARGET_DRAG_FPS = 20.0

SINGLE_JS = """async ([pos, name]) => {
  const slider = document.querySelector(`[data-testid=slider-${name}]`);
  const plot = document.querySelector('[data-testid=plot-main]');
  const before = plot.dataset.seq;
  const changed = new Promise((resolve) => {
    const mo = new MutationObserver(() => {
      if (plot.dataset.seq !== before) { mo.disconnect(); resolve(); }
    });
    mo.observe(plot, { attributes: true, attributeFilter: ['data-seq'] });
  });
  const t0 = performance.now();
  slider.value = String(pos);
  slider.dispatchEvent(new Event('input', { bubbles: true }));
  await changed;
  const drawn = performance.now() - t0;
  await new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0)));
  return { repaint: performance.now() - t0, drawn };
}"""

REFS_JS = """async ([name, value]) => {
  const out = {};
  let t0 = performance.now();
  await (await fetch('/api/health', { cache: 'no-store' })).json();
  out.health = performance.now() - t0;
  t0 = performance.now();
  const res = await fetch('/api/scenarios/fig5.14/run', { method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ params: { [name]: value }, plant: { preset: 'ideal' },
                           with_reference: false, max_points: 1500 }) });
  await res.json();
  out.run_http = performance.now() - t0;
  out.cached_repaint = await window.labScenario.repaintCached();
  return out;
}"""

IDLE_JS = """() => new Promise((resolve) => {
  const ok = () => document.querySelector('[data-testid=status]').dataset.state === 'ready'
    && !window.labScenario.state.tuner.busy();
  const poll = () => (ok() ? setTimeout(resolve, 60) : setTimeout(poll, 20));
  poll();
})"""

DRAG_JS = """async ([seconds, name]) => {
  const slider = document.querySelector(`[data-testid=slider-${name}]`);
  const plot = document.querySelector('[data-testid=plot-main]');
  const st = window.labScenario.state;
  let drawn = 0;
  const mo = new MutationObserver(() => { drawn += 1; });
  mo.observe(plot, { attributes: true, attributeFilter: ['data-seq'] });
  let longMs = 0;
  let po = null;
  try {
    po = new PerformanceObserver((list) => {
      for (const e of list.getEntries()) longMs += e.duration;
    });
    po.observe({ type: 'longtask', buffered: false });
  } catch (_) { po = null; }
  const sent0 = st.tuner.sent;
  const lo = Number(slider.min), hi = Number(slider.max);
  const mid = Math.round(lo + 0.55 * (hi - lo)), amp = Math.round(0.25 * (hi - lo));
  let frames = 0;
  const t0 = performance.now();
  await new Promise((resolve) => {
    const step = (now) => {
      const el = now - t0;
      if (el >= seconds * 1000) { resolve(); return; }
      frames += 1;
      // a hand sweeping the slider back and forth, about once a second
      slider.value = String(Math.round(mid + amp * Math.sin(2 * Math.PI * el / 1000)));
      slider.dispatchEvent(new Event('input', { bubbles: true }));
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  });
  const elapsed = (performance.now() - t0) / 1000;
  mo.disconnect();
  if (po) po.disconnect();
  return { seconds: elapsed, drawn, frames, requests: st.tuner.sent - sent0,
           long_task_ms: po ? longMs : null };
}"""


def _pct(samples: list[float], q: float) -> float:
    s = sorted(samples)
    if not s:
        return float("nan")
    k = (len(s) - 1) * q
    lo = int(k)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def _summary(samples: list[float]) -> dict[str, float]:
    return {"median_ms": statistics.median(samples), "p95_ms": _pct(samples, 0.95),
            "min_ms": min(samples), "max_ms": max(samples), "n": len(samples)}


def machine() -> dict[str, Any]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "loadavg_1_5_15": list(os.getloadavg())}


def run(base: str, changes: int, drag_seconds: float, drags: int, param: str,
        sid: str) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        context = browser.new_context(viewport={"width": 1440, "height": 900}, locale="ja-JP")
        page = context.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"{base}/scenario.html?id={sid}")
        page.wait_for_selector("[data-testid=status][data-state=ready]", timeout=120_000)
        page.evaluate(IDLE_JS)
        lo = int(page.get_attribute(f"[data-testid=slider-{param}]", "min"))
        hi = int(page.get_attribute(f"[data-testid=slider-{param}]", "max"))
        # warm-up: a few changes (JIT, caches), not recorded
        for k in range(3):
            page.evaluate(SINGLE_JS, [lo + (hi - lo) * (k + 2) // 8, param])
            page.evaluate(IDLE_JS)
        single, drawn, refs = [], [], {"health": [], "run_http": [], "cached_repaint": []}
        for i in range(changes):
            pos = lo + round((hi - lo) * (0.35 + 0.3 * ((i * 7) % 11) / 10))
            r = page.evaluate(SINGLE_JS, [pos, param])
            single.append(r["repaint"])
            drawn.append(r["drawn"])
            page.evaluate(IDLE_JS)
            value = page.evaluate(
                "(n) => window.labScenario.state.params.find((c) => c.name === n).value", param)
            ref = page.evaluate(REFS_JS, [param, value])
            for k, v in ref.items():
                refs[k].append(v)
            page.evaluate(IDLE_JS)
        drag_runs = []
        for _ in range(drags):
            drag_runs.append(page.evaluate(DRAG_JS, [drag_seconds, param]))
            page.evaluate(IDLE_JS)
        version = browser.version
        context.close()
        browser.close()

    total_s = sum(d["seconds"] for d in drag_runs)
    drag = {
        "runs": drag_runs,
        "repaints_per_s": sum(d["drawn"] for d in drag_runs) / total_s,
        "requests_per_s": sum(d["requests"] for d in drag_runs) / total_s,
        "input_frames_per_s": sum(d["frames"] for d in drag_runs) / total_s,
        "long_task_share": (sum(d["long_task_ms"] or 0 for d in drag_runs) / 1000 / total_s
                            if all(d["long_task_ms"] is not None for d in drag_runs) else None),
    }
    single_s = _summary(single)
    ref_s = {k: _summary(v) for k, v in refs.items()}
    return {
        "date": dt.datetime.now().isoformat(timespec="seconds"),
        "machine": machine(), "chromium": version, "base": base, "scenario": sid,
        "parameter": param,
        "single_change": {**single_s, "drawn": _summary(drawn), "samples_ms": single},
        "references": ref_s,
        "ratios": {
            "latency_over_cached_repaint": (single_s["median_ms"]
                                            / ref_s["cached_repaint"]["median_ms"]),
            "latency_over_run_http": single_s["median_ms"] / ref_s["run_http"]["median_ms"],
            "latency_over_health": single_s["median_ms"] / ref_s["health"]["median_ms"],
        },
        "drag": drag,
        "targets": {
            "median_ms": TARGET_MEDIAN_MS, "p95_ms": TARGET_P95_MS, "drag_fps": TARGET_DRAG_FPS,
            "median_met": single_s["median_ms"] <= TARGET_MEDIAN_MS,
            "p95_met": single_s["p95_ms"] <= TARGET_P95_MS,
            "drag_met": drag["repaints_per_s"] >= TARGET_DRAG_FPS,
        },
        "page_errors": errors,
    }


def _percent(share: float | None) -> float | None:
    """A share as a percentage with one decimal (None when not measured)."""
    return None if share is None else round(100 * share, 1)


#: a benchmark's server is a single-user install whose clients all come from 127.0.0.1: no
#: login for batch, and the per-address caps (websockets, runs) out of the way
BENCH_SERVER_ENV = {"CONTROL_LAB_ANONYMOUS_BATCH": "1", "CONTROL_LAB_BATCH_USER_JOBS": "100",
                    "CONTROL_LAB_BATCH_USER_RUNS": "1000000",
                    "CONTROL_LAB_WS_PER_CLIENT": "100000", "CONTROL_LAB_RUN_RATE": "100000",
                    "CONTROL_LAB_TUNE_PER_CLIENT": "100000"}


@contextlib.contextmanager
def _server(base: str | None, env: dict[str, str] | None = None) -> Iterator[str]:
    """``base``, or a ``python -m app`` of its own (temporary data dir, virtual device;
    ``env`` added to its environment), once its workers are warm."""
    if base:
        yield base
        return
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    with tempfile.TemporaryDirectory() as data:
        proc = subprocess.Popen([sys.executable, "-m", "app", "--port", str(port),
                                 "--data-dir", data], cwd=ROOT,
                                env={**os.environ, **BENCH_SERVER_ENV, **(env or {})},
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        url = f"http://127.0.0.1:{port}"
        try:
            deadline = time.monotonic() + 300
            while True:
                try:
                    with urllib.request.urlopen(f"{url}/api/health", timeout=5) as r:
                        if json.loads(r.read()).get("warm", True):
                            break
                except OSError:
                    pass
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise RuntimeError("the server did not start")
                time.sleep(0.5)
            yield url
        finally:
            proc.terminate()
            proc.wait(10)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default=None,
                    help="a running python -m app (default: start one on a free port)")
    ap.add_argument("--scenario", default="fig5.14")
    ap.add_argument("--param", default="T_f", help="the slider that is moved")
    ap.add_argument("--changes", type=int, default=40, help="single changes timed")
    ap.add_argument("--drag-seconds", type=float, default=4.0)
    ap.add_argument("--drags", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    with _server(args.base) as base:
        res = run(base.rstrip("/"), args.changes, args.drag_seconds, args.drags, args.param,
                  args.scenario)
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = args.out or RESULTS / f"slider-{dt.date.today().isoformat()}.json"
    out.write_text(json.dumps(res, indent=2) + "\n")
    s = res["single_change"]
    r = res["references"]
    d = res["drag"]
    print(f"single change → repaint: median {s['median_ms']:.1f} ms, p95 {s['p95_ms']:.1f} ms "
          f"(targets {TARGET_MEDIAN_MS:.0f}/{TARGET_P95_MS:.0f} ms)")
    print(f"  references (median): health {r['health']['median_ms']:.1f} ms, run over HTTP "
          f"{r['run_http']['median_ms']:.1f} ms, "
          f"cached repaint {r['cached_repaint']['median_ms']:.1f} ms")
    print(f"drag: {d['repaints_per_s']:.1f} repaints/s (target {TARGET_DRAG_FPS:.0f}), "
          f"{d['requests_per_s']:.1f} requests/s, {d['input_frames_per_s']:.1f} input frames/s, "
          f"long tasks {_percent(d['long_task_share'])} %")
    shown = out.relative_to(ROOT) if out.is_relative_to(ROOT) else out
    print(f"load average {res['machine']['loadavg_1_5_15']}; wrote {shown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
