"""The planned transitions flown in 6-DOF MuJoCo (``controller.transition = "planned"``).

``fig7_transition_6dof`` with both of its transitions planned (tailsitter/planning: iLQR on
the pitch-plane model, tracked by TVLQR; the tip-over until the plan is on the wing, then the
wing-borne regime). The plans are computed once for the session into a fresh cache folder (a
few minutes: the planner's own test of speed is benchmarks/bench_planning.py) and every
flight here reuses them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from tailsitter import runner
from tailsitter.control.policy import Policy
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.plan import Plan
from tailsitter.plant.simulator import Simulator
from tailsitter.policies import transition_plans
from tailsitter.runner import run
from tailsitter.scenario import Scenario, load_scenario
from tailsitter.state import Command, VehicleState

PLANNED = ['controller.transition="planned"']


@pytest.fixture(scope="module")
def plan_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A cache folder of this module's own, both transitions planned into it once."""
    folder = tmp_path_factory.mktemp("plans")
    patch = pytest.MonkeyPatch()
    patch.setenv("TAILSITTER_CACHE_DIR", str(folder))
    scenario = load_scenario("fig7_transition_6dof", PLANNED)
    transition_plans(scenario, scenario.vehicle_params())
    yield folder
    patch.undo()


@pytest.fixture(scope="module")
def plans(plan_cache: Path) -> tuple[Plan, Plan]:
    """(the tip-over, the transition back)."""
    scenario = load_scenario("fig7_transition_6dof", PLANNED)
    tip_over, back = transition_plans(scenario, scenario.vehicle_params())
    assert tip_over.info.get("from_cache") is True  # planned once, by the fixture
    assert back.info.get("from_cache") is True
    assert (tip_over.window.forward, back.window.forward) == (True, False)
    return tip_over, back


@pytest.fixture(scope="module")
def tip_over(plans: tuple[Plan, Plan]) -> Plan:
    return plans[0]


def _segments(summary: dict[str, Any]) -> dict[str, tuple[float, float]]:
    """Each segment's worst |x| and |z| error, keyed "name@start"."""
    return {
        f"{s['name']}@{s['start_s']:g}": (s["x_error_m"]["max"], s["z_error_m"]["max"])
        for s in summary["tracking"]["segments"]
    }


def _fly(overrides: list[str], duration_s: float | None = None) -> tuple[Scenario, Any]:
    scenario = load_scenario("fig7_transition_6dof", [*PLANNED, *overrides])
    if duration_s is not None:
        scenario = dataclasses.replace(
            scenario, simulation=dataclasses.replace(scenario.simulation, duration_s=duration_s)
        )
    return scenario, run(scenario, out_dir=None)


@pytest.mark.parametrize("which", [0, 1], ids=["tip_over", "transition_back"])
def test_the_plan_keeps_its_bounds(plans: tuple[Plan, Plan], which: int) -> None:
    """Every knot's commands within their ranges (the elevator within the throw less the
    aileron's reserve, the thrust within its fractions) and their steps within the rates."""
    plan = plans[which]
    s = plan.knot_states
    throw = float(plan.info["elevator_limit_rad"]) * (1.0 - float(plan.info["aileron_reserve"]))
    assert np.abs(s[:, pp.ELEVATOR_CMD]).max() <= throw + 1e-12
    assert s[:, pp.THRUST_CMD].min() >= float(plan.info["thrust_min"]) - 1e-12
    assert s[:, pp.THRUST_CMD].max() <= 1.0 + 1e-12
    steps = np.abs(np.diff(s[:, [pp.THRUST_CMD, pp.ELEVATOR_CMD]], axis=0))
    knot = float(plan.info["knot_s"])
    settings = load_scenario("fig7_transition_6dof").controller.planner
    assert steps[:, 0].max() <= settings.thrust_rate_per_s * knot + 1e-12
    assert steps[:, 1].max() <= settings.rate_fraction * 6.16 * knot + 1e-12  # HS-55: 6.16 rad/s


def test_the_transition_back_keeps_its_wing_below_the_stall(plans: tuple[Plan, Plan]) -> None:
    """The transition back's wing below 9 deg of angle of attack wherever its stall term is
    fully weighted (faster than the upper fading speed, 5 m/s; the angle from the plan's own
    pitch and velocity). The term is a steep penalty from 7.5 deg, not a hard bound: the plan
    passes it by 0.33 deg in its dive at 171.5 s, where the position cost pulls hardest
    (measured 7.83 deg). 9 deg is the wing-borne regime's limit, which the dash's zoom holds
    in 6-DOF (the tracker's stall guard begins at 8.5);
    with the tip-over's stall terms the plan flew its zoom at 10.4 deg, and the flight rolled
    off (BackTerms)."""
    s = plans[1].knot_states
    speed = np.hypot(s[:, pp.X_DOT], s[:, pp.Z_DOT])
    alpha = s[:, pp.PITCH] - np.arctan2(s[:, pp.Z_DOT], s[:, pp.X_DOT])
    fast = speed >= 5.0
    assert fast.sum() > 100  # the cruise's end, the pull-up and the zoom: seconds of knots
    assert np.degrees(alpha[fast]).max() < 9.0, np.degrees(alpha[fast]).max()


def test_both_planned_transitions_fly_closer_to_the_path_and_land(plans: tuple[Plan, Plan]) -> None:
    """The whole 350 s flight against the dash's 3.59 / 1.30 m (tip-over) and 5.71 / 9.62 m
    (transition back; tests/test_transition_6dof.py), against issue 18's bounds:

    - the tip-over within 1.0 / 0.5 m (measured 0.77 / 0.49 m; its plan is the planner's
      third minimax round, the best against these bounds: the fourth flew 0.73 / 0.52 m);
    - the transition back within 3.0 / 5.0 m (measured 2.57 / 2.63 m), the hover after it
      within the same bounds (measured 0.30 / 0.17 m);
    - the transition back's tracker hands over at the first tick after the segment where its
      plan hovers (slower than 0.5 m/s, within 5 deg of vertical: 180.85 s), and from a
      second later to the descent the nose stays within 1 deg of vertical (measured 0.93
      deg; flown to the window's end, 184 s, the plan's last seconds wobbled by +-10 deg);
    - each flown within 0.1 m of its plan's prediction (measured: within 3 cm, the TVLQR
      holding both plans);
    - the climb, the cruise, the pull-up and the descent within 0.5 m (measured 0.01, 0.09,
      0.06 and 0.06 m; the pull-up, inside the transition back's window, flew 0.51 m with
      the planner's fourth round);
    - it lands standing (status ok: no crash, no hard touchdown)."""
    _, result = _fly([])
    assert result.status == "ok", result.message
    errors = _segments(result.summary)
    for key, plan, (bound_x, bound_z) in (
        ("transition@87", plans[0], (1.0, 0.5)),
        ("transition_back@167", plans[1], (3.0, 5.0)),
    ):
        x, z = errors[key]
        predicted_x, predicted_z = plan.predicted_errors_m()  # over the plan's whole window
        assert x <= bound_x, (key, x)
        assert z <= bound_z, (key, z)
        assert x <= predicted_x + 0.1, (key, x, predicted_x)
        assert z <= predicted_z + 0.1, (key, z, predicted_z)
    assert max(errors["hover@177"]) <= 3.0, errors["hover@177"]
    for key in ("climb@5", "level@103", "pull_up@163", "descent@186"):
        assert max(errors[key]) <= 0.5, (key, errors[key])

    back = plans[1]
    speed = np.hypot(back.nominal[:, pp.X_DOT], back.nominal[:, pp.Z_DOT])
    upright = np.abs(back.nominal[:, pp.PITCH] - 0.5 * math.pi) <= math.radians(5.0)
    after = back.control_times_s >= back.window.segment_end_s
    expected = float(back.control_times_s[np.nonzero(after & (speed < 0.5) & upright)[0][0]])
    assert back.window.segment_end_s < expected < back.window.end_s
    t, active = result.columns["time_s"], result.columns["plan_active"]
    handover = float(t[np.nonzero((t > back.window.start_s) & (active == 0.0))[0][0]])
    assert handover == pytest.approx(expected, abs=0.011)  # the first tick at or after it
    hover = (t >= handover + 1.0) & (t < 186.0)
    assert np.degrees(np.abs(result.columns["pitch_rad"][hover] - 0.5 * math.pi)).max() < 1.0


@pytest.mark.parametrize(
    "error",
    [
        "model_error.overrides.mass.mass_kg=0.315",
        "model_error.overrides.mass.mass_kg=0.385",
        "model_error.overrides.propeller.thrust_coefficient=0.0945",
    ],
    ids=["mass_minus_10pct", "mass_plus_10pct", "thrust_coefficient_minus_10pct"],
)
def test_the_planned_transitions_hold_a_plant_off_the_model(plans: tuple[Plan, Plan], error: str) -> None:
    """The nominal plans on a plant 10% lighter, 10% heavier, or with a propeller 10% weaker
    (``[model_error]``: the planner and the tracker keep the nominal vehicle), the whole
    flight: it lands standing (status ok), the tip-over within the issue's 1.5 m under model
    error (measured 0.76 / 0.65, 1.44 / 0.87 and 0.83 / 0.62 m), the transition back and the
    hover after it within the issue's 3.0 / 5.0 m (measured: the back 2.57 / 2.72, 2.55 /
    2.62 and 2.59 / 2.62 m, the hover after it 0.31 / 1.27 m at worst). What holds them, each
    measured without it (docs/planning.md): the tracker's angle-of-attack weight on the
    tip-over (without: the heavier plant crashed at 99.7 s), the transition back's stall bound
    at 7.5 deg (at 8: a stall in the zoom at 170 s), its tracker's stall guard from 8.5 deg
    (from 9: the heavier plant rolled off at 171.5 s) and the bumpless takeover (without:
    the takeover trips the guard, 164.8 s)."""
    _, result = _fly([error])
    assert result.status == "ok", result.message
    errors = _segments(result.summary)
    x, z = errors["transition@87"]
    assert x <= 1.5, x
    assert z <= 1.5, z
    for key in ("transition_back@167", "hover@177"):
        x, z = errors[key]
        assert x <= 3.0, (key, x)
        assert z <= 5.0, (key, z)


def test_the_planned_transitions_fly_hover_turbulences_light_air(plans: tuple[Plan, Plan]) -> None:
    """fig7 in ``hover_turbulence``'s own air (its [wind] table: 1 m/s at 6 m from the west,
    across the path, log shear, Dryden; seed 0, as written): the whole flight lands standing,
    the tip-over within the issue's 1.5 m (measured 0.74 / 1.16 m) and the transition back
    and the hover after it within 3.0 / 5.0 m (measured 2.59 / 2.90 and 0.39 / 0.61 m)."""
    scenario = load_scenario("fig7_transition_6dof", PLANNED)
    windy = dataclasses.replace(scenario, wind=load_scenario("hover_turbulence").wind)
    assert windy.wind.turbulence == "dryden"
    assert windy.wind.speed_6m_m_s == 1.0
    result = run(windy, out_dir=None)
    assert result.status == "ok", result.message
    errors = _segments(result.summary)
    assert max(errors["transition@87"]) <= 1.5, errors["transition@87"]
    for key in ("transition_back@167", "hover@177"):
        x, z = errors[key]
        assert x <= 3.0, (key, x)
        assert z <= 5.0, (key, z)


class _Kicked:
    """The policy, with the plant kicked once at ``time_s``: its velocity along the path's
    heading by ``speed_m_s`` and its attitude pitched nose up (toward the path's heading) by
    ``pitch_rad``, in MuJoCo's own state (qvel, qpos), so that the flight goes on from there."""

    def __init__(
        self, policy: Policy, sim: Simulator, time_s: float, kick: tuple[float, float], heading_rad: float
    ):
        self._policy, self._sim, self._at, self._kick = policy, sim, time_s, kick
        self._along = np.array([math.sin(heading_rad), math.cos(heading_rad), 0.0])  # ENU
        self._axis = np.array([math.cos(heading_rad), -math.sin(heading_rad), 0.0])  # along x up
        self._done = False

    def __getattr__(self, name: str) -> Any:
        return getattr(self._policy, name)

    def reset(self) -> None:
        self._done = False
        self._policy.reset()

    def act(self, time_s: float, state: VehicleState) -> Command:
        if not self._done and time_s >= self._at - 1e-9:
            self._done = True
            d, h = self._sim.data, self._sim.handles
            speed, pitch = self._kick
            d.qvel[h.root_qvel : h.root_qvel + 3] += speed * self._along
            turn, attitude = np.zeros(4), np.zeros(4)
            mujoco.mju_axisAngle2Quat(turn, self._axis, pitch)
            mujoco.mju_mulQuat(attitude, turn, d.qpos[h.root_qpos + 3 : h.root_qpos + 7].copy())
            d.qpos[h.root_qpos + 3 : h.root_qpos + 7] = attitude
            mujoco.mj_forward(self._sim.model, d)
        return self._policy.act(time_s, state)


@pytest.mark.parametrize("speed", [0.3, -0.3], ids=["faster", "slower"])
@pytest.mark.parametrize("pitch_deg", [2.0, -2.0], ids=["nose_up", "nose_down"])
@pytest.mark.parametrize("segment", ["transition@87", "transition_back@167"])
def test_a_planned_transition_holds_a_start_off_the_plan(
    plans: tuple[Plan, Plan], monkeypatch: pytest.MonkeyPatch, segment: str, speed: float, pitch_deg: float
) -> None:
    """The plant kicked at a transition's start (87 s, 167 s) by +-0.3 m/s along the path and
    +-2 deg of pitch (the kick is seen in the recorded columns, pitch and speed moving by the
    amounts given): it stays in the air, the tip-over within the issue's 1.5 m (flown into the
    cruise), the transition back and the hover after it within 3.0 / 5.0 m and landing
    standing (the whole flight). Measured: the same figures as unkicked in all eight, 0.73 /
    0.52 m and 2.46 / 2.66 m; the TVLQR absorbs the kick before the dash (7 s later) and the
    zoom (2 s later)."""
    name, start = segment.split("@")
    kick_s = float(start)
    build = runner.build_flight

    def kicked(scenario: Scenario, params: Any) -> tuple[Simulator, Any]:
        sim, policy = build(scenario, params)
        heading = math.radians(scenario.reference.path_heading_deg)
        return sim, _Kicked(policy, sim, kick_s, (speed, math.radians(pitch_deg)), heading)

    monkeypatch.setattr(runner, "build_flight", kicked)
    _, result = _fly([], duration_s=140.0 if name == "transition" else None)
    assert result.status == "ok", result.message  # the whole flight: landed standing
    columns = result.columns
    i = int(np.searchsorted(columns["time_s"], kick_s))
    assert columns["pitch_rad"][i + 1] - columns["pitch_rad"][i - 1] == pytest.approx(
        math.radians(pitch_deg), abs=math.radians(0.1)
    )
    assert columns["v_north_m_s"][i + 1] - columns["v_north_m_s"][i - 1] == pytest.approx(speed, abs=0.03)
    errors = _segments(result.summary)
    x, z = errors[segment]
    if name == "transition":
        assert x <= 1.5, x
        assert z <= 1.5, z
    else:
        for x, z in (errors[segment], errors["hover@177"]):
            assert x <= 3.0, x
            assert z <= 5.0, z


def test_a_path_it_was_not_tuned_on_is_planned_too(plan_cache: Path) -> None:
    """transition_fast_6dof (an 8 s tip-over to 12 m/s, a 6 s transition back), both planned
    with the same settings (no constant chosen for the path) into this module's cache, against
    the dash's (tests/test_transition_second_path.py):

    - the tip-over within 1.0 / 0.8 m (measured 0.84 / 0.68 m; the dash 1.73 / 1.20 m);
    - the transition back within the dash's 1.57 m in x and 2.5 m in z (measured 1.23 /
      2.36 m; the dash 1.57 / 8.28 m) and the hover after it within 1.0 m (measured 0.24 /
      0.17 m; the dash 0.74 / 6.88 m);
    - it lands standing (status ok)."""
    result = run(load_scenario("transition_fast_6dof", PLANNED), out_dir=None)
    assert result.status == "ok", result.message
    errors = _segments(result.summary)
    x, z = errors["transition@43"]
    assert x <= 1.0, x
    assert z <= 0.8, z
    (back,) = (v for k, v in errors.items() if k.startswith("transition_back@"))
    assert back[0] <= 1.57, back
    assert back[1] <= 2.5, back
    (after,) = (v for k, v in errors.items() if k.startswith("hover@9"))
    assert max(after) <= 1.0, after
