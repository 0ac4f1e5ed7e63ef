"""Batches (tailsitter.batch): copies flown in lockstep are their single runs, bit for bit,
whatever happens to the others."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailsitter import batch
from tailsitter.batch import copy_scenarios, run_batch
from tailsitter.control import native_hover
from tailsitter.control.native_hover import CompiledHover
from tailsitter.errors import InputError
from tailsitter.runner import run
from tailsitter.scenario import Scenario, load_scenario
from tailsitter.state import Command


def _same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


def test_a_batch_of_one_is_the_run() -> None:
    """fig4_hover's first 6 s (take-off and climb), position for position and every column."""
    scenario = load_scenario("fig4_hover", ["simulation.duration_s=6"])
    batch = run_batch(scenario, 1, keep_columns=True)
    single = run(scenario, None)
    assert batch.columns is not None
    assert _same(batch.columns[0], single.columns)
    assert batch.summaries[0]["status"] == single.status == "ok"
    assert batch.summaries[0]["tracking"] == single.summary["tracking"]
    assert batch.steps_per_s > 0.0


def test_sixteen_seeds_are_sixteen_runs() -> None:
    """attitude_recovery draws its start from the seed: 16 copies (seeds 0-15) on 2 threads
    are the 16 single runs, and they do differ from each other."""
    scenario = load_scenario("attitude_recovery", ["simulation.duration_s=1"])
    batch = run_batch(scenario, 16, seeds=list(range(16)), threads=2, keep_columns=True)
    assert batch.columns is not None
    for seed in range(16):
        single = run(load_scenario("attitude_recovery", ["simulation.duration_s=1"], seed=seed), None)
        assert _same(batch.columns[seed], single.columns), seed
        assert batch.summaries[seed]["seed"] == seed
    assert not np.array_equal(batch.columns[0]["attitude_eta1"], batch.columns[1]["attitude_eta1"])


def test_a_copy_that_diverges_ends_alone() -> None:
    """Copy 1 starts spinning at 150 rad/s (past the monitor's 100): diverged at t = 0, its
    status says so; copies 0 and 2 are their single runs bit for bit."""
    scenario = load_scenario("fig4_hover", ["simulation.duration_s=3"])
    spin = {
        "initial.on_ground": False,
        "initial.altitude_m": 5.0,
        "initial.body_rates_rad_s": [150.0, 0.0, 0.0],
    }
    batch = run_batch(scenario, 3, seeds=[0, 0, 0], overrides=[{}, spin, {}], keep_columns=True)
    assert batch.columns is not None
    assert [s["status"] for s in batch.summaries] == ["ok", "diverged", "ok"]
    assert "body rate 150 rad/s exceeds 100 rad/s at t = 0.00 s" in batch.summaries[1]["message"]
    single = run(scenario, None)
    assert _same(batch.columns[0], single.columns)
    assert _same(batch.columns[2], single.columns)
    assert len(batch.columns[1]["time_s"]) == 1


def test_full_envelope_copies_share_the_compiled_kernel() -> None:
    """Two gust_rejection copies with their gusts from other sides, stepped in parallel under
    one installed kernel (each model carrying its own numbers): each is its single run."""
    base = ["simulation.duration_s=1.5"]
    scenario = load_scenario("gust_rejection", base)
    gusts = [
        {
            "wind.gusts": [
                {"start_s": 0.2, "velocity_ned_m_s": v, "length_m": 2.0, "penetration_speed_m_s": 5.0}
            ]
        }
        for v in ([3.0, 0.0, 0.0], [0.0, 0.0, -3.0])
    ]
    batch = run_batch(scenario, 2, seeds=[0, 0], overrides=gusts, threads=2, keep_columns=True)
    assert batch.columns is not None
    for i, gust in enumerate(("[3.0, 0.0, 0.0]", "[0.0, 0.0, -3.0]")):
        sets = [
            *base,
            f"wind.gusts=[{{start_s = 0.2, velocity_ned_m_s = {gust}, length_m = 2.0, "
            "penetration_speed_m_s = 5.0}]",
        ]
        single = run(load_scenario("gust_rejection", sets), None)
        assert _same(batch.columns[i], single.columns), i
    assert not np.array_equal(batch.columns[0]["north_m"], batch.columns[1]["north_m"])


def test_bad_overrides_name_the_copy_and_the_key() -> None:
    scenario = load_scenario("fig4_hover")
    with pytest.raises(InputError, match=r"^overrides\[1\]: simulation\.durration_s: unknown key"):
        copy_scenarios(scenario, 2, overrides=[{}, {"simulation.durration_s": 3.0}])
    with pytest.raises(InputError, match=r"^overrides\[0\]: simulation\.duration_s: expected a number > 0"):
        copy_scenarios(scenario, 1, overrides=[{"simulation.duration_s": -1.0}])
    with pytest.raises(ValueError, match="2 seeds for 3 copies"):
        copy_scenarios(scenario, 3, seeds=[1, 2])


@pytest.mark.parametrize("backend", ["native", "python"])
def test_a_bad_command_ends_its_copy_alone(monkeypatch: pytest.MonkeyPatch, backend: str) -> None:
    """Copy 1's controller turns out NaN commands from its first tick (compiled loop, or the
    Python lockstep loop): it alone is diverged, with the Simulator's own words; the others are
    their single runs."""
    sets = ["simulation.duration_s=2", f"simulation.backend={backend}"]
    started = batch._start

    def spoiled(scenario: Scenario) -> batch._Copy:
        copy = started(scenario)
        if scenario.simulation.seed == 1:
            if isinstance(copy.policy, CompiledHover):
                copy.policy._params[native_hover.K3] = math.nan  # what the compiled loop reads
            nan = Command(math.nan, math.nan, math.nan, math.nan)
            copy.command = nan
            copy.policy.act = lambda time_s, state: nan  # type: ignore[method-assign]
        return copy

    monkeypatch.setattr(batch, "_start", spoiled)
    result = run_batch(load_scenario("fig4_hover", sets), 3, seeds=[0, 1, 2], keep_columns=True)
    assert result.columns is not None
    assert [s["status"] for s in result.summaries] == ["ok", "diverged", "ok"]
    assert result.summaries[1]["message"].startswith("non-finite command")
    single = run(load_scenario("fig4_hover", sets), None)
    assert _same(result.columns[0], single.columns)
