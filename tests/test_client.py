"""The Python client (``app.client.Lab``, issue 17) against a running server and in process.

A TA's study from the README: a log-spaced grid with a progress bar into a DataFrame, seeded
random points reproduced in process row for row, a job cancelled, three mistakes of one
request named together. The server is a real ``python -m app`` (``server`` fixture).
"""

from __future__ import annotations

import uuid

import pytest

from app.client import Lab, LabError

PASSWORD = "client test pass 1"


@pytest.fixture()
def lab(server: str):
    with Lab(server) as client:
        client.register("DEMO", f"cl-{uuid.uuid4().hex[:8]}", PASSWORD)
        yield client


def test_a_log_grid_into_a_dataframe_with_progress(lab: Lab, capsys) -> None:
    job = lab.batch("fig5.14", grid={"T_f": {"logspace": [0.1, 2.0, 5]}},
                    metrics=["overshoot_pct", "settling_time"])
    assert job.total == 5
    df = job.wait(timeout=180).to_df()
    progress = capsys.readouterr().err
    assert f"batch {job.id[:8]}" in progress and "5/5" in progress  # the tqdm bar
    assert list(df["T_f"]) == pytest.approx([0.1, 0.1 * 20 ** 0.25, 0.1 * 20 ** 0.5,
                                             0.1 * 20 ** 0.75, 2.0])
    assert {"overshoot_pct", "settling_time", "stable"} <= set(df.columns)
    design = [c for c in df.columns if c.startswith("design.")]
    assert design, df.columns  # the design values of each run travel with it
    assert df.attrs["units"]["settling_time"] == "s"
    assert df.attrs["units"]["overshoot_pct"] == "%"
    assert lab.jobs()[0]["job"] == job.id  # newest first
    again = lab.job(job.id)
    assert again.total == 5 and again.rows() == job.rows()


def test_seeded_points_reproduce_in_process(lab: Lab) -> None:
    """The same request and seed in process give the server's rows exactly: one sampling
    implementation (sims.sampling), one row function (the worker's)."""
    request = {"samples": {"T_c": {"min": 0.3, "max": 5.0, "log": True},
                           "v_max": {"min": 0.1, "max": 0.5}},
               "n": 12, "metrics": ["overshoot_pct", "max_abs_u"]}
    remote = lab.batch("fig6.8", **request)
    assert isinstance(remote.seed, int)
    remote.wait(timeout=180, progress=False)
    with Lab(progress=False) as here:
        local = here.batch("fig6.8", seed=remote.seed, **request).wait(timeout=180)
    strip = [{k: r.get(k) for k in ("params", "metrics", "design", "error")}
             for r in remote.rows()]
    assert [{k: r.get(k) for k in ("params", "metrics", "design", "error")}
            for r in local.rows()] == strip
    t_c = [r["params"]["T_c"] for r in remote.rows()]
    assert all(0.3 <= v <= 5.0 for v in t_c) and len(set(t_c)) == 12


def test_cancel_keeps_what_ran(lab: Lab) -> None:
    job = lab.batch("fig5.14", samples={"T_f": {"min": 0.1, "max": 2.0}}, n=3000,
                    metrics=["overshoot_pct"])
    status = job.cancel()
    assert status["status"] == "cancelled"
    job.status()
    assert job.done and len(job.rows()) == job.status()["done"] < 3000
    assert len(job.to_df()) == len(job.rows())


@pytest.mark.parametrize("where", ["server", "in process"])
def test_three_mistakes_are_named_together(lab: Lab, where: str) -> None:
    """A bad parameter value, a misspelled metric and a log range through 0, in one
    request: one 422 naming all three, the metric with its "did you mean"."""
    client = lab if where == "server" else Lab(progress=False)
    with pytest.raises(LabError) as err:
        client.batch("fig5.14", params={"T": -1.0},
                     samples={"T_f": {"min": 0.0, "max": 1.0, "log": True}}, n=10,
                     metrics=["overshot_pct"])
    assert err.value.status == 422
    fields = {tuple(e["loc"][:2]) for e in err.value.detail}
    assert {("params", "T"), ("samples", "T_f"), ("metrics", "overshot_pct")} <= fields
    text = str(err.value)
    assert "did you mean" in text and "overshoot_pct" in text


def test_in_process_runs_like_the_server(lab: Lab) -> None:
    here = Lab(progress=False)
    a = here.run("fig5.14", params={"T_f": 0.3}, max_points=50)
    b = lab.run("fig5.14", params={"T_f": 0.3}, max_points=50)
    assert a["metrics"] == b["metrics"]
    with pytest.raises(LabError) as err:
        here.run("fig5.14", params={"T_f": -1})
    assert err.value.status == 422 and "T_f" in str(err.value)
