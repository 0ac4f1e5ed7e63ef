"""The Ray backend (tailsitter.sweep.ray_backend) on a local Ray of 2 CPUs: the same rows as
the local backend, bit for bit. Skipped where Ray is not installed (the extra `cluster`)."""

from __future__ import annotations

import importlib
import io
import math
import os
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest

from tailsitter.cli import main
from tailsitter.scenario import Scenario
from tailsitter.sweep import LocalBackend, RayBackend, load_sweep, run_sweep
from tailsitter.sweep import work as sweep_work
from tailsitter.sweep.results import Row
from tailsitter.sweep.sampling import Job
from tailsitter.sweep.work import Outcome

ray = pytest.importorskip("ray")

# Six 2 s take-offs, a grid point and a draw each (as tests/test_sweep.py's, another mix).
SWEEP = """
description = "six short Fig. 4 take-offs: three tilt limits, the flown inertia varied"
scenario = "fig4_hover"
runs = 6
seed = 21

[set]
simulation.duration_s = 2.0

[[parameters]]
key = "controller.position.tilt_limit_deg"
distribution = "grid"
values = [15.0, 20.0, 25.0]

[[parameters]]
name = "inertia_scale"
key = "model_error.overrides.mass.inertia_kg_m2"
distribution = "log_uniform"
low = 0.8
high = 1.25
relative = "scale"
"""


def test_an_address_nothing_answers_at_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Port 9 (discard) on this machine: refused at once (ray.init would wait minutes), exit 2,
    no folder made. Before the Ray fixture: a running Ray would be used instead."""
    if ray.is_initialized():
        pytest.skip("a Ray is running in this process: the backend would use it")
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP, encoding="utf-8")
    out = tmp_path / "out"
    args = ["sweep", str(path), "--backend", "ray", "--address", "127.0.0.1:9", "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err == "tailsitter: --address: 127.0.0.1:9: no Ray cluster answers there (Connection refused)\n"
    assert not out.exists()


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    # This module's functions go to the workers by value: they cannot import a test module.
    importlib.import_module("ray.cloudpickle").register_pickle_by_value(sys.modules[__name__])
    ray.init(num_cpus=2, include_dashboard=False)
    try:
        yield
    finally:
        ray.shutdown()


def _same_rows(a: Sequence[Row], b: Sequence[Row]) -> bool:
    """Equal value for value (NaN equal to NaN), the wall time aside."""
    if [set(r) - {"wall_time_s"} for r in a] != [set(r) - {"wall_time_s"} for r in b]:
        return False
    return all(
        x[k] == y[k] or (isinstance(x[k], float) and math.isnan(x[k]) and math.isnan(y[k]))
        for x, y in zip(a, b, strict=True)
        for k in x
        if k != "wall_time_s"
    )


def test_ray_gives_the_local_rows(local_ray: None, tmp_path: Path) -> None:
    """The same sweep on Ray's two workers (chunks sized for its 2 CPUs, in any order) and in
    this process: the same rows; Ray's left running, as the caller started it."""
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP, encoding="utf-8")
    sweep = load_sweep(path)
    local = run_sweep(sweep, tmp_path / "local", LocalBackend(1), stream=io.StringIO(), plot=False)
    remote = run_sweep(sweep, tmp_path / "ray", RayBackend(), stream=io.StringIO(), plot=False)
    assert remote.complete
    assert remote.report["backend"] == "ray"
    assert [r["status"] for r in remote.rows] == ["ok"] * 6
    assert [r["controller.position.tilt_limit_deg"] for r in remote.rows] == [15.0, 20.0, 25.0] * 2
    assert _same_rows(remote.rows, local.rows)
    assert ray.is_initialized()


def _faulty_task(base: Scenario, jobs: Sequence[Job], threads: int) -> list[Outcome]:
    """A unit of work whose worker dies on any task holding run 1 and that raises (its own
    Python exception: Ray's RayTaskError) on any holding run 4."""
    indices = {j.index for j in jobs}
    if 1 in indices:
        os._exit(3)
    if 4 in indices:
        raise RuntimeError("a fault\nof the task")
    return sweep_work.run_chunk(base, jobs, threads)


def test_on_ray_a_dead_worker_and_a_tasks_exception_are_told_apart(local_ray: None, tmp_path: Path) -> None:
    """Six runs, one per task on the 2 CPUs. Run 1's worker dies, in its chunk and alone: an
    error row saying the worker died (Ray's WorkerCrashedError). Run 4's task raises, in its
    chunk and alone: an error row with its exception, not a dead worker. No run is lost; the
    other four are the local rows."""
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP, encoding="utf-8")
    sweep = load_sweep(path)
    local = run_sweep(sweep, tmp_path / "local", LocalBackend(1), stream=io.StringIO(), plot=False)
    remote = run_sweep(
        sweep, tmp_path / "ray", RayBackend(fly=_faulty_task), stream=io.StringIO(), plot=False
    )
    assert remote.lost == 0
    assert remote.complete
    died, raised = remote.rows[1], remote.rows[4]
    assert died["status"] == "error"
    assert died["message"].startswith("worker died: WorkerCrashedError: ")
    assert died["message"].endswith("flying this run alone after its chunk failed too (not flown again)")
    assert (raised["status"], raised["message"]) == ("error", "RuntimeError: a fault of the task")
    others = [0, 2, 3, 5]
    assert _same_rows([remote.rows[i] for i in others], [local.rows[i] for i in others])
