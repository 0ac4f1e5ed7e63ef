"""The INDI loops' target flights (issue 19), each with its tolerance justified: the robustness
sweep's first runs and its worst vehicles, the turbulence sweep's first seeds, the span gust
with no air data, the full-model Fig. 4 path, on the estimate, and the Re 1.6e5 wing's back
transition. The whole sweeps are measured by hand (README: the commands and figures)."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest

from tailsitter import VehicleParams
from tailsitter import quaternion as quat
from tailsitter.plant.simulator import Simulator
from tailsitter.runner import RunResult, run
from tailsitter.scenario import load_scenario
from tailsitter.sweep.driver import run_sweep
from tailsitter.sweep.local import LocalBackend
from tailsitter.sweep.spec import load_sweep

INDI = ['controller.inner="indi"']
FULL_FIG4 = ["simulation.aero=full", "simulation.duration_s=50"]


def _cm(aft_m: float, inertia: float, mass: float, thrust: float = 1.0) -> list[str]:
    """The sweep's keys for one vehicle: the CM moved aft, the inertia, mass and C_T scaled."""
    i = (0.0018 * inertia, 0.017 * inertia, 0.017 * inertia)
    return [
        f"model_error.overrides.propeller.x_m={0.30 + aft_m}",
        f"model_error.overrides.wing.trailing_edge_x_m={-0.38 + aft_m}",
        f"model_error.overrides.tail.trailing_edge_x_m={-0.38 + aft_m}",
        f"model_error.overrides.mass.inertia_kg_m2=[{i[0]}, {i[1]}, {i[2]}]",
        f"model_error.overrides.mass.mass_kg={0.35 * mass}",
        f"model_error.overrides.propeller.thrust_coefficient={0.105 * thrust}",
    ]


def _landed_standing(result: RunResult, params: VehicleParams) -> None:
    """As the other flights land: at the standing height within 1 cm (the plant's: a CM moved
    changes it), upright within 1 deg, the motor cut."""
    c = result.columns
    assert result.status == "ok", result.message
    assert c["altitude_m"][-1] == pytest.approx(Simulator.standing_height(params), abs=0.01)
    q = np.array([c[f"attitude_eta{k}"][-1] for k in (1, 2, 3, 4)])
    assert math.acos(min(-quat.body_to_ned(q)[2, 0], 1.0)) < math.radians(1.0)
    assert c["throttle_cmd"][-1] == 0.0


def test_the_robustness_sweeps_first_runs_all_land(tmp_path: Path) -> None:
    """hover_robustness_indi's first 40 runs (its vehicles are hover_robustness's: run i is the
    same draw): all land. Measured over all 1,000: 1,000 ok; the paper's loop 682. Compiled,
    about 1 s a flight."""
    sweep = load_sweep("hover_robustness_indi", runs=40)
    result = run_sweep(sweep, tmp_path / "out", LocalBackend(1, threads=2), plot=False, stream=io.StringIO())
    assert [row["status"] for row in result.rows] == ["ok"] * 40


@pytest.mark.parametrize(
    ("vehicle", "rms_m"),
    [
        # The worst lever (CM 4.7 cm aft, inertia +20%, mass -20%: 4.0 times the model's), the
        # one the levers were sized for: measured 0.132 m.
        (_cm(0.047, 1.2, 0.8), 0.18),
        # ... on a propeller 20% weaker: the incremental thrust holds the altitude (0.135 m).
        (_cm(0.047, 1.2, 0.8, 0.8), 0.18),
        # The smallest (CM forward, inertia -20%, mass +20%: 0.42 of the model's), the levers
        # over-compensating tenfold: measured 0.189 m.
        (_cm(-0.047, 0.8, 1.2), 0.25),
        # Heavy on a weak propeller: 1.2 times its weight, the climb thrust-limited (0.574 m).
        (_cm(-0.047, 0.8, 1.2, 0.8), 0.7),
    ],
)
def test_the_sweeps_corners_land(vehicle: list[str], rms_m: float) -> None:
    """The corners of hover_robustness's box the sweep's draws rarely reach: each lands
    standing, its position error RMS within 30% above the measured (a margin for the next
    change's rounding, not for a different flight)."""
    scenario = load_scenario("fig4_hover", [*INDI, *vehicle])
    result = run(scenario, None)
    _landed_standing(result, scenario.plant_params())
    assert result.summary["tracking"]["position_error_m"]["rms"] < rms_m
    assert result.summary["loop_backend"] == "native"


def test_the_turbulence_sweeps_first_seeds_all_land(tmp_path: Path) -> None:
    """hover_turbulence_seeds_indi's first 4 runs (their own turbulence, sensor noise and mean
    wind of 0.5-2 m/s): all land. Measured over all 100: see the README."""
    sweep = load_sweep("hover_turbulence_seeds_indi", runs=4)
    result = run_sweep(sweep, tmp_path / "out", LocalBackend(1, threads=2), plot=False, stream=io.StringIO())
    assert [row["status"] for row in result.rows] == ["ok"] * 4


def test_the_span_gust_without_air_data(pogo: VehicleParams) -> None:
    """gust_rejection_span: 3 m/s along the span, the mean wind (none) known only. The INDI
    hold is pushed 0.215 m off at most (measured; the target is 1 m, the bound here 0.3 m),
    back within 5 cm by 30 s, and lands standing; the model loop, flown on the same air, loses
    the Pogo (the rudder's feedback alone runs out against the fins' moment; measured: falls at
    14.4 s). The external-force estimate is the gust's: westward (the air moves west) while the
    gust blows, peaking within its 4 s, back to nothing after it."""
    result = run(load_scenario("gust_rejection_span"), None)
    _landed_standing(result, pogo)
    c = result.columns
    t = c["time_s"]
    off = np.sqrt(
        (c["north_m"] - c["north_cmd_m"]) ** 2
        + (c["east_m"] - c["east_cmd_m"]) ** 2
        + (c["altitude_m"] - c["altitude_cmd_m"]) ** 2
    )
    during = (t >= 10.0) & (t <= 30.0)
    assert 0.1 < off[during].max() <= 0.3
    assert off[np.searchsorted(t, 30.0)] < 0.05
    gust = (t >= 10.0) & (t <= 14.0)
    east = c["ext_force_east_n"]
    assert east[gust].min() < -0.2  # a fraction of a newton on the fins, broadside
    assert t[gust][np.argmin(east[gust])] == pytest.approx(12.0, abs=0.6)  # the gust peaks at 12 s
    assert abs(east[np.searchsorted(t, 20.0)]) < 0.02
    model = run(
        load_scenario("gust_rejection_span", ['controller.inner="model"', "simulation.duration_s=20"]), None
    )
    assert model.status == "crashed"


def test_the_full_model_fig4_path() -> None:
    """Fig. 4's path in the full model (paced, edge-on), on the truth: RMS 0.130 m measured
    against the model loop's 0.21 (the target 0.15 m: the bound). The take-off's 0.46 m
    (the schedule asks for height while the motor is cut below the standing height, as the model
    loop's) stays the maximum."""
    result = run(load_scenario("fig4_hover", [*INDI, *FULL_FIG4]), None)
    assert result.status == "ok"
    error = result.summary["tracking"]["position_error_m"]
    assert 0.11 < error["rms"] < 0.15
    assert error["max"] < 0.5


def test_on_the_estimate() -> None:
    """The span gust flown on the sensors' estimate: its peak 0.274 m against the truth's 0.215
    (1.27 times; the target 1.3 times). The estimate's own position error (0.1-0.2 m, the GNSS's
    slow error) is in what is measured against the truth: the controller tracks the estimate
    closer than that (its error against the estimated position is the smaller)."""
    result = run(load_scenario("gust_rejection_span", ['controller.state_source="estimate"']), None)
    assert result.status == "ok"
    c = result.columns
    t = c["time_s"]
    during = (t >= 10.0) & (t <= 30.0)
    truth = np.sqrt((c["north_m"] - c["north_cmd_m"]) ** 2 + (c["east_m"] - c["east_cmd_m"]) ** 2)
    seen = np.sqrt((c["est_north_m"] - c["north_cmd_m"]) ** 2 + (c["est_east_m"] - c["east_cmd_m"]) ** 2)
    assert truth[during].max() < 1.3 * 0.215 + 0.01
    assert seen[during].max() < truth[during].max()


def test_the_low_reynolds_wing_keeps_its_height() -> None:
    """Fig. 7 on the Re 1.6e5 wing (lift peak at 9 deg) through the back transition and the hover
    after it (to 200 s), INDI with no integral. The model loop's moment cancellation feeds
    forward elevator for lift the stalled wing does not give and the Pogo dives 40 m (to 3.6 m
    above the ground, README); on INDI the attitude follows its command: within 13 m of the
    path's height (measured 12.3 m, in the back transition's zoom), never below 30 m above the
    ground (the path is at 32-55 m there), the cruise within 1 m (0.67 m low: the servos' sag,
    which the integral would take up; with it the same flight pulls up into a stall and falls
    at 186 s, the generator's back transition on this wing being on a knife's edge)."""
    sets = [*INDI, 'controller.transition="dash"', "model_error.reynolds=1.6e5", "simulation.duration_s=200"]
    result = run(
        load_scenario(
            "fig7_transition_6dof", [*sets, "controller.trajectory.attitude_integral_per_s=[0,0,0]"]
        ),
        None,
    )
    assert result.status == "ok", result.message
    c = result.columns
    t = c["time_s"]
    assert np.abs(c["z_error_m"]).max() < 13.0
    assert c["altitude_m"][t > 100.0].min() > 30.0
    level = (t > 103.0) & (t < 163.0)
    assert np.abs(c["z_error_m"][level]).max() < 1.0
