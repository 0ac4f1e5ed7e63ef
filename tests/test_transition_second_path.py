"""The 6-DOF policy on a path it was not tuned on: ``transition_fast_6dof``.

The Fig. 7 policy (:func:`~tailsitter.control.trajectory_policy.figure7_controller`'s gains, in
the scenario file) flies a transition half as long as Fig. 7's (8 s) to a 12 m/s cruise at
20 m, a pull-up and a 6 s transition back, then the descent to the ground. The corridor's gaps
are crossed where this path crosses them, timed by the same plan; what is checked is what the
corridor allows: the paper's band nose up, the wing-borne band in cruise, the plan's own
offset plus the dash's overshoot in the forward transition, a zoom that never enters the gap
in the back transition, and a standing landing. One run (~70 s of wall time) for the module.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from tailsitter.control.regimes import MODES
from tailsitter.control.trajectory_policy import TrajectoryController
from tailsitter.policies import build_policy
from tailsitter.runner import RunResult, run
from tailsitter.scenario import load_scenario

SCENARIO = "transition_fast_6dof"
# Its transitions dashed (the scenario plans them: tests/test_transition_planned.py flies
# that), with the dashes' own success bounds, about 1.3 x what they fly.
DASH = [
    'controller.transition="dash"',
    "success.max_x_error_m=2.25",
    "success.max_z_error_m=11.0",
    "success.rms_x_error_m=0.3",
    "success.rms_z_error_m=1.75",
]


@pytest.fixture(scope="module")
def flight() -> tuple[RunResult, TrajectoryController]:
    scenario = load_scenario(SCENARIO, DASH)
    policy = build_policy(scenario, scenario.vehicle_params())
    assert isinstance(policy, TrajectoryController)
    return run(scenario, None), policy


def _segment_errors(flight: tuple[RunResult, TrajectoryController], kind: str) -> tuple[float, float]:
    """(max |x error|, max |z error|) against the path over every segment of ``kind``, m."""
    result, policy = flight
    c = result.columns
    t = c["time_s"]
    inside: NDArray[np.bool_] = np.zeros(t.size, dtype=bool)
    for name, t0, t1 in policy.path.segment_spans():
        if name == kind:
            inside |= (t >= t0) & (t < t1)
    return float(np.max(np.abs(c["x_error_m"][inside]))), float(np.max(np.abs(c["z_error_m"][inside])))


def test_flies_it_and_lands_standing(flight: tuple[RunResult, TrajectoryController]) -> None:
    result, policy = flight
    assert result.status == "ok", result.message
    assert result.summary["success"]["passed"], result.summary["success"]
    c = result.columns
    modes = c["mode"].astype(int)
    sequence = [MODES[m] for i, m in enumerate(modes) if i == 0 or m != modes[i - 1]]
    assert sequence == ["landed", "vertical", "tip_over", "wing", "pull_up", "vertical", "landed"]
    assert c["pitch_rad"][-1] == pytest.approx(math.pi / 2, abs=math.radians(1.0))  # on its tail
    assert c["thrust_cmd_n"][-1] == 0.0
    assert [k.forward for k in policy.reference.crossings] == [True, False]


def test_nose_up_and_cruise_in_their_bands(flight: tuple[RunResult, TrajectoryController]) -> None:
    """Climb and the last hover: the paper's +-0.1 m; the 12 m/s cruise and the pull-up into
    its climb: the wing-borne band, 0.5 m (test_transition_6dof derives it, the attitude loop's
    pitch lag over the lift slope and kp)."""
    x, z = _segment_errors(flight, "climb")
    assert max(x, z) <= 0.1
    for kind in ("level", "pull_up"):
        x, z = _segment_errors(flight, kind)
        assert max(x, z) <= 0.5


def test_the_forward_transition_is_the_plans(flight: tuple[RunResult, TrajectoryController]) -> None:
    """The dash is centred on the path's own crossing of the gap, and shorter here (the path
    crosses it in 1.6 s, the dash takes 0.9 s), so the planned offset is small; the error
    against the path is that plus the dash's overshoot of the wing-borne speed, 2 m, and the
    handover's sink, 1.5 m (as on Fig. 7's path)."""
    result, policy = flight
    c = result.columns
    forward = policy.reference.crossings[0]
    t = c["time_s"]
    inside = (t >= forward.window_s[0]) & (t <= forward.window_s[1])
    path_x = np.array([policy.path.sample(float(s)).position_m[0] for s in t[inside]])
    planned = float(np.max(np.abs(c["x_ref_m"][inside] - path_x)))
    x, z = _segment_errors(flight, "transition")
    assert x <= planned + 2.0
    assert z <= 1.5


def test_the_back_transition_zooms_and_rejoins(flight: tuple[RunResult, TrajectoryController]) -> None:
    """Back from the wing the vehicle zooms (up, never below the path by more than the wing-borne
    band) and hovers where the zoom ends; then it closes the height at the hover's closing
    speed and flies the descent and the landing in the paper's band."""
    result, policy = flight
    c = result.columns
    t = c["time_s"]
    back = policy.reference.crossings[1]
    spans = policy.path.segment_spans()
    descent = next((t0, t1) for kind, t0, t1 in spans if kind == "descent")
    after = (t >= back.start_s) & (t < descent[1])
    assert float(c["z_error_m"][after].min()) >= -0.5
    late = (t >= 0.5 * (descent[0] + descent[1])) & (t < descent[1])
    assert float(np.max(np.abs(c["z_error_m"][late]))) <= 0.1
    assert float(np.max(np.abs(c["x_error_m"][late]))) <= 0.2
    # The landing hover in the paper's band (the hover after the zoom is where its height is
    # closed, at the hover's 1 m/s).
    last = spans[-1]
    final = (t >= last[1] + 5.0) & (t <= last[2])
    assert float(np.max(np.abs(c["z_error_m"][final]))) <= 0.15
