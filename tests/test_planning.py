"""Trajectory optimisation (tailsitter/planning): the solver against problems whose optimum is
known, the pitch-plane model against the trim solver and against MuJoCo, bounds, determinism
and the cache."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numba
import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import lsq_linear

from tailsitter import params as vehicle
from tailsitter.aero import native_strips
from tailsitter.aero.sections import section_curves
from tailsitter.aero.segments import SegmentModel
from tailsitter.aero.trim import steady_flights, trim_level_flight
from tailsitter.errors import InputError
from tailsitter.paths import Climb, Hover, LongitudinalPath, Transition, figure7_path
from tailsitter.planning import cache, ilqr
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.plan import Plan, TrackerWeights, alpha_forms, tracking_gains
from tailsitter.planning.problem import (
    CLOCK_RAMP_S,
    TransitionWindow,
    build_problem,
    guide_guess,
    transition_windows,
)
from tailsitter.planning.settings import BackTerms, PlannerSettings
from tailsitter.plant.simulator import Simulator
from tailsitter.policies import starting_guess_shape
from tailsitter.scenario import load_scenario
from tailsitter.state import Command, InitialState

DT = 0.1  # the test double integrator's knot, s


@numba.njit(cache=False)  # type: ignore[untyped-decorator]
def double_integrator(
    s: NDArray[np.float64], u: NDArray[np.float64], d: NDArray[np.float64], out: NDArray[np.float64]
) -> None:
    """x'' = a, the acceleration command a carried in the state and ramped by u over the knot
    (exact: x gains v dt + a dt^2 / 2 + u dt^2 / 6, v gains a dt + u dt / 2)."""
    a = s[2]
    out[0] = s[0] + s[1] * DT + 0.5 * a * DT * DT + u[0] * DT * DT / 6.0
    out[1] = s[1] + a * DT + 0.5 * u[0] * DT
    out[2] = a + u[0]


def _linear_map(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The double integrator's (A, B) of one knot (the exact map above)."""
    a = np.array([[1.0, DT, 0.5 * DT * DT], [0.0, 1.0, DT], [0.0, 0.0, 1.0]])
    b = np.array([[DT * DT / 6.0], [0.5 * DT], [1.0]])
    return a, b


def _double_integrator_problem(n: int) -> tuple[NDArray[np.float64], ilqr.Cost]:
    x0 = np.array([1.0, 0.0, 0.0])
    w = np.zeros((n + 1, 3))
    w[:, 0] = 1.0
    w[n, :] = 10.0
    return x0, ilqr.Cost(np.zeros((n + 1, 3)), w, np.full((n, 1), 0.5))


def test_ilqr_meets_the_riccati_optimum_of_a_linear_quadratic_problem() -> None:
    n = 50
    x0, cost = _double_integrator_problem(n)
    unbounded = ilqr.Bounds((2,), (-1e9,), (1e9,), (1e9,))
    solution = ilqr.solve(
        double_integrator, np.zeros(1), x0, np.zeros((n + 1, 3)), np.zeros((n, 1)), cost, unbounded
    )
    # The discrete Riccati recursion, P_N = W_N, P_k = W_k + A'PA - A'PB (R + B'PB)^-1 B'PA.
    a, b = _linear_map(n)
    p = np.diag(cost.weights[n])
    for k in range(n - 1, -1, -1):
        gain = np.linalg.solve(np.array([[0.5]]) + b.T @ p @ b, b.T @ p @ a)
        p = a.T @ p @ a - a.T @ p @ b @ gain + (np.diag(cost.weights[k]) if k >= 1 else 0.0)
    assert solution.cost == pytest.approx(float(x0 @ p @ x0), rel=1e-12)


def test_ilqr_meets_the_bounded_least_squares_optimum() -> None:
    """Steps bounded, the commands free: a bounded linear least-squares problem, which scipy's
    lsq_linear (a trust-region reflective method, not ours) solves to its optimum."""
    n = 40
    x0, cost = _double_integrator_problem(n)
    bounded = ilqr.Bounds((2,), (-1e9,), (1e9,), (0.05,))
    solution = ilqr.solve(
        double_integrator,
        np.zeros(1),
        x0,
        np.zeros((n + 1, 3)),
        np.zeros((n, 1)),
        cost,
        bounded,
        iterations=200,
    )
    a, b = _linear_map(n)
    # States x_k = A^k x0 + sum_j A^(k-1-j) B u_j, stacked with their weights.
    rows, offsets = [], []
    for k in range(1, n + 1):
        block = np.zeros((3, n))
        for j in range(k):
            block[:, j : j + 1] = np.linalg.matrix_power(a, k - 1 - j) @ b
        scale = np.sqrt(cost.weights[k])[:, None]
        rows.append(scale * block)
        offsets.append(scale[:, 0] * (np.linalg.matrix_power(a, k) @ x0))
    m = np.vstack([*rows, np.sqrt(0.5) * np.eye(n)])
    c = np.concatenate([*offsets, np.zeros(n)])
    best = lsq_linear(m, -c, bounds=(-0.05, 0.05), tol=1e-14, lsmr_tol="auto", max_iter=5000)
    optimum = float(np.sum((m @ best.x + c) ** 2))
    assert np.abs(solution.controls).max() <= 0.05 + 1e-15
    # Both are within solver tolerances of the same convex optimum.
    assert solution.cost == pytest.approx(optimum, rel=1e-7)


@numba.njit(cache=False)  # type: ignore[untyped-decorator]
def timed_double_integrator(
    s: NDArray[np.float64], u: NDArray[np.float64], d: NDArray[np.float64], out: NDArray[np.float64]
) -> None:
    """The double integrator above with a path's clock in s[3], its rate's excess in s[4]
    ramped by u[1] (pitch_plane.timed_knot's rule)."""
    double_integrator(s, u, d, out)
    out[3] = s[3] + DT * (1.0 + s[4] + 0.5 * u[1])
    out[4] = s[4] + u[1]


def test_the_timed_stage_terms_gradient_is_the_costs() -> None:
    """Free timing's stage cost, measured against a tabled path at the state's clock: its
    gradient matches central differences of the cost itself (inside a grid interval, where
    the linear table is smooth), including the clock's column, -2 W e r'(tau)."""
    grid = np.linspace(0.0, 2.0, 41)
    table = np.column_stack([grid, np.sin(grid), grid**2])  # two timed states
    clock = np.array([2, 0, 1], dtype=np.int64)  # clock in x[2], timing x[0] and x[1]
    reference, weights = np.zeros((3, 3)), np.array([[3.0, 5.0, 0.0]] * 3)

    def cost(x: NDArray[np.float64]) -> float:
        g, h = np.zeros(3), np.zeros((3, 3))
        value: float = ilqr.stage_terms(0.0, x, 1, reference, weights, clock, table, g, h, False)
        return value

    x = np.array([0.3, 0.9, 1.0125])  # the clock mid-interval (1.0 + 0.0125)
    gx, hxx = np.zeros(3), np.zeros((3, 3))
    ilqr.stage_terms(0.0, x, 1, reference, weights, clock, table, gx, hxx, True)
    # The cost by hand: r = the table interpolated at tau = 1.0125.
    r0 = np.interp(x[2], grid, table[:, 1])
    r1 = np.interp(x[2], grid, table[:, 2])
    assert cost(x) == pytest.approx(3.0 * (x[0] - r0) ** 2 + 5.0 * (x[1] - r1) ** 2, rel=1e-14)
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1e-6
        assert gx[i] == pytest.approx((cost(x + e) - cost(x - e)) / 2e-6, rel=1e-6, abs=1e-9)
    # The last knot is never timed (the window ends on the path's own time).
    last = ilqr.stage_terms(0.0, x, 2, reference, weights, clock, table, gx, hxx, False)
    assert last == pytest.approx(3.0 * 0.3**2 + 5.0 * 0.9**2, rel=1e-14)


def test_free_timing_follows_a_path_too_fast_for_the_vehicle() -> None:
    """A path that accelerates at 1.5 m/s^2, a vehicle bounded to 1: on the path's timing it
    falls behind, t^2 / 4 m by t; with its own clock it can stay on the path, the clock
    running at sqrt(1 / 1.5) = 0.816 of real time or slower (x = a t^2 / 2 on the path's
    0.75 tau^2 needs a = 1.5 (tau')^2 <= 1). So with the clock's rate free within +-0.3 the
    position error at the clock vanishes and the vehicle keeps a <= 1."""
    n = 60
    times = DT * np.arange(n + 1)
    grid = np.linspace(0.0, 8.0, 801)
    table = np.column_stack([grid, 0.75 * grid**2])
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    w = np.zeros((n + 1, 5))
    w[:, 0] = 10.0 * DT
    reference = np.zeros((n + 1, 5))
    reference[:, 0], reference[:, 3] = 0.75 * times**2, times
    control_weights = np.full((n, 2), 1e-3)
    fixed = ilqr.Cost(reference, w, control_weights)
    timed = ilqr.Cost(reference, w, control_weights, clock=np.array([3, 0], dtype=np.int64), path_table=table)
    bounds = ilqr.Bounds((2, 4), (-1.0, -0.3), (1.0, 0.3), (0.2, 0.03))
    guess_x, guess_u = np.tile(x0, (n + 1, 1)), np.zeros((n, 2))
    on_time = ilqr.solve(
        timed_double_integrator, np.zeros(1), x0, guess_x, guess_u, fixed, bounds, iterations=100
    )
    free = ilqr.solve(
        timed_double_integrator, np.zeros(1), x0, guess_x, guess_u, timed, bounds, iterations=200
    )
    for solution in (on_time, free):  # the bounds hold
        assert np.abs(solution.states[:, 2]).max() <= 1.0 + 1e-12
        assert np.abs(solution.states[:, 4]).max() <= 0.3 + 1e-12
    late = slice(n // 2, n)  # past the ramps of the start
    behind = on_time.states[late, 0] - 0.75 * times[late] ** 2
    on_path = free.states[late, 0] - 0.75 * free.states[late, 3] ** 2
    # On time the vehicle trails by about t^2 / 4 (1.5 - 1 of acceleration), 0.56-2.2 m here.
    assert behind.max() < -0.5
    # On its clock it stays within 2 cm: the ramps of the first knots are all it misses.
    assert np.abs(on_path).max() < 0.02
    # The clock's mean rate there: the acceleration bound's, sqrt(1 / 1.5) (the rate moves
    # knot to knot by its step about that mean; 1% is a tenth of the bound's margin).
    rate = (free.states[n, 3] - free.states[n // 2, 3]) / (times[n] - times[n // 2])
    assert rate == pytest.approx(math.sqrt(1.0 / 1.5), rel=0.01)
    assert free.states[late, 2].mean() == pytest.approx(1.0, abs=0.01)  # on the bound


@pytest.fixture(scope="module")
def pogo() -> tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane]:
    params = vehicle.load_vehicle("pogo")
    aero = SegmentModel.from_vehicle(params, section_curves("naca0012", reynolds=3.6e5))
    return params, aero, pp.PitchPlane.from_vehicle(params, aero)


def test_steady_flight_is_the_trim_solvers(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """The pitch-plane model's steady flight at 10 m/s is aero.trim's (another solver, on the
    Python strips): pitch, thrust and elevator."""
    params, aero, model = pogo
    mine = model.steady(10.0, 0.0, 0.1)
    theirs = trim_level_flight(params, aero, 10.0)
    assert mine[pp.PITCH] == pytest.approx(theirs.pitch_rad, abs=1e-8)
    assert mine[pp.THRUST] * model.max_thrust_n == pytest.approx(theirs.thrust_n, abs=1e-8)
    assert mine[pp.ELEVATOR] == pytest.approx(theirs.delta_e_rad, abs=1e-8)
    # Nose up at rest: the hover thrust of aero.trim's vertical equilibrium.
    hover = model.steady(0.0, 0.5 * math.pi, 0.5 * math.pi)
    (rest,) = steady_flights(params, aero, 0.0, 0.5 * math.pi)
    assert hover[pp.THRUST] * model.max_thrust_n == pytest.approx(rest.thrust_n, rel=1e-9)


def test_the_dynamics_carry_the_plants_packed_strips_field_for_field() -> None:
    """pitch_plane.Dynamics repeats PackedStrips' fields after its constants (numba's parallel
    linearisation takes no nested tuple): a field added to one and not the other would shift
    every array handed to the strip kernel."""
    assert pp.Dynamics._fields == ("constants", *native_strips.PackedStrips._fields)


def test_the_lags_are_exact(pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane]) -> None:
    """y' = (a + b t - y) / tau: a step (b = 0) from y0 is a + (y0 - a) exp(-t / tau), a ramp
    from its steady lag (y0 = a - b tau) stays tau behind it."""
    assert pp.lag(0.0, 1.0, 0.0, 0.02, 0.02) == pytest.approx(1.0 - math.exp(-1.0), rel=1e-15)
    assert pp.lag(1.0 - 0.5 * 0.05, 1.0, 0.5, 0.3, 0.05) == pytest.approx(1.0 + 0.5 * (0.3 - 0.05), rel=1e-15)


def test_the_knot_is_accurate_at_its_default_substeps(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """One knot in the default 4 RK4 substeps against 256: within 5e-3 (m, m/s, rad, rad/s) at
    states that move every mode (cruise pitched up and rotating, and nose high in the
    corridor's gap with both commands stepping), and 4 times closer again at 16 substeps. Not a
    clean fourth order: the strip loads are only piecewise smooth (kinks where the jet's or a
    flap's momentum bound starts to bind, and at the flap's stall), and RK4 loses its order
    across a kink."""
    _, _, model = pogo
    for pitch, rate, steps in ((0.05, 0.3, (0.0, -0.02)), (0.6, 1.0, (0.05, -0.2))):
        s = model.steady(10.0, 0.0, 0.1)
        s[pp.PITCH] += pitch
        s[pp.PITCH_RATE] = rate
        ends = [model.with_knot(0.05, n).step(s, np.array(steps)) for n in (4, 16, 256)]
        default = np.abs(ends[0][:6] - ends[2][:6]).max()
        finer = np.abs(ends[1][:6] - ends[2][:6]).max()
        assert default < 5e-3
        assert finer < default / 4.0


def _hop_problem(
    model: pp.PitchPlane, settings: PlannerSettings
) -> tuple[ilqr.Cost, ilqr.Bounds, NDArray[np.float64], int]:
    """A small planning problem: hover, then 1 m along x and back up 0.5 m in 4 s."""
    n = 80
    start = model.steady(0.0, 0.5 * math.pi, 0.5 * math.pi)
    reference = np.tile(start, (n + 1, 1))
    t = np.linspace(0.0, 1.0, n + 1)
    blend = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    reference[:, pp.X] = blend
    reference[:, pp.Z] = 0.5 * blend
    weights = np.zeros((n + 1, pp.N_STATE))
    weights[:, [pp.X, pp.Z]] = 1.0
    weights[-1, : pp.PHYSICAL] += 100.0
    reference[-1, pp.X_DOT :] = start[pp.X_DOT :]
    dt = model.knot_s
    bounds = ilqr.Bounds(
        (pp.THRUST_CMD, pp.ELEVATOR_CMD),
        (0.2, -0.02),
        (0.8, 0.02),
        (settings.thrust_rate_per_s * dt, 2.0 * dt),
    )
    cost = ilqr.Cost(reference, weights, np.full((n, 2), 10.0))
    return cost, bounds, start, n


def test_bounds_hold_at_every_knot(pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane]) -> None:
    """The commands stay within their ranges and move at most a step a knot (here tight enough
    to bind: the elevator at +-0.02 rad, 2 rad/s), whatever the optimiser asks."""
    _, _, model = pogo
    cost, bounds, start, n = _hop_problem(model, PlannerSettings())
    guess = np.tile(start, (n + 1, 1))
    solution = ilqr.solve(
        pp.knot, model.dynamics, start, guess, np.zeros((n, 2)), cost, bounds, iterations=30
    )
    commands = solution.states[:, [pp.THRUST_CMD, pp.ELEVATOR_CMD]]
    assert np.all(commands >= np.array(bounds.low) - 1e-12)
    assert np.all(commands <= np.array(bounds.high) + 1e-12)
    assert np.all(np.abs(solution.controls) <= np.array(bounds.step) + 1e-12)
    assert np.abs(commands[:, 1]).max() == pytest.approx(0.02)  # the bound binds somewhere
    # And the states are the rollout of those controls.
    again = np.zeros_like(solution.states)
    ilqr.rollout(pp.knot, model.dynamics, start, solution.controls, again)
    assert np.array_equal(again, solution.states)


def test_solving_twice_gives_the_same_bits(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    _, _, model = pogo
    cost, bounds, start, n = _hop_problem(model, PlannerSettings())
    guess = np.tile(start, (n + 1, 1))
    runs = [
        ilqr.solve(pp.knot, model.dynamics, start, guess, np.zeros((n, 2)), cost, bounds, iterations=15)
        for _ in range(2)
    ]
    assert runs[0].states.view(np.uint64).tolist() == runs[1].states.view(np.uint64).tolist()
    assert runs[0].gains.view(np.uint64).tolist() == runs[1].gains.view(np.uint64).tolist()


def test_the_windows_are_the_paths_transitions() -> None:
    settings = PlannerSettings()
    tip_over, back = transition_windows(figure7_path(), settings)
    assert (tip_over.forward, tip_over.segment_start_s, tip_over.segment_end_s) == (True, 87.0, 103.0)
    assert (tip_over.start_s, tip_over.end_s) == (87.0 - settings.lead_s, 103.0 + settings.trail_s)
    # The transition back starts with the pull-up before it (163 s), as figure8_windows joins them.
    assert (back.forward, back.segment_start_s, back.segment_end_s) == (False, 163.0, 177.0)


def test_each_knot_is_weighed_against_its_segments_tolerance(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """The knots of the transition's own segment carry ``segment_tolerance_m``, the rest of
    the window ``other_tolerance_m``; the worst ratio is ``max(|e_x| / t_x, |e_z| / t_z)``
    over the knots. By hand: a state 0.3 m ahead and 0.2 m high at a knot of the tip-over
    (tolerances 1.0 / 0.5) is 0.4 of it, the same error in the hover before it (0.5 / 0.5)
    0.6; the reference itself is 0."""
    _, _, model = pogo
    path = LongitudinalPath(
        (
            Hover(duration_s=2.0),
            Climb(rate_m_s=0.5, height_m=5.0, ramp_s=2.0),
            Transition(speed_m_s=10.0, duration_s=8.0),
        )
    )
    (window,) = transition_windows(path, PlannerSettings())
    problem = build_problem(model, path, window, PlannerSettings())
    inside = (problem.times_s >= window.segment_start_s) & (problem.times_s <= window.segment_end_s)
    assert inside.any()
    assert not inside.all()
    assert np.array_equal(problem.tolerance_m[inside], np.tile([1.0, 0.5], (inside.sum(), 1)))
    assert np.array_equal(problem.tolerance_m[~inside], np.tile([0.5, 0.5], ((~inside).sum(), 1)))
    states = problem.reference.copy()
    assert problem.worst_ratio(states) == 0.0
    k_in, k_out = int(np.argmax(inside)), int(np.argmin(inside))
    states[k_in, pp.X] += 0.3
    states[k_in, pp.Z] += 0.2
    assert problem.worst_ratio(states) == pytest.approx(0.4, rel=1e-12)
    states[k_out, pp.X] -= 0.3
    states[k_out, pp.Z] -= 0.2
    assert problem.worst_ratio(states) == pytest.approx(0.6, rel=1e-12)
    back = BackTerms(segment_tolerance_m=(3.0, 5.0))
    assert PlannerSettings(transition_back=back).tolerances_m(False) == ((3.0, 5.0), (0.5, 0.5))


def test_the_fingerprint_follows_vehicle_path_and_settings(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    params, _, _ = pogo
    path = LongitudinalPath(
        (
            Hover(duration_s=2.0),
            Climb(rate_m_s=0.5, height_m=5.0, ramp_s=2.0),
            Transition(speed_m_s=10.0, duration_s=8.0),
        )
    )
    window = TransitionWindow(True, 12.0, 20.0, 9.0, 25.0)
    section = {"sections": "naca0012", "reynolds": 3.6e5}
    settings, tracker = PlannerSettings(), TrackerWeights()

    def key(**change: object) -> str:
        args: dict[str, object] = {
            "vehicle": params,
            "section": section,
            "path": path,
            "window": window,
            "settings": settings,
            "tracker": tracker,
            "control_s": 0.01,
        }
        args.update(change)
        return cache.fingerprint(**args)  # type: ignore[arg-type]

    base = key()
    assert key() == base
    heavier = vehicle.with_overrides(params, {"mass.mass_kg": 0.36}, "test")
    other_path = LongitudinalPath((*path.segments[:2], Transition(speed_m_s=11.0, duration_s=8.0)))
    changed = {
        key(vehicle=heavier),
        key(path=other_path),
        key(section={"sections": "naca0012", "reynolds": 1.6e5}),
        key(settings=dataclasses.replace(settings, aileron_reserve=0.2)),
        key(settings=dataclasses.replace(settings, transition_back=BackTerms(stall_alpha_deg=7.0))),
        key(tracker=dataclasses.replace(tracker, position=10.0)),
        key(control_s=0.02),
    }
    assert base not in changed
    assert len(changed) == 7
    # The tracker's tick-only keys (the takeover, the stall guard) shape no plan and no gain.
    tick_only = dataclasses.replace(
        tracker, takeover_s=0.0, stall_guard_deg=12.0, stall_guard_speeds_m_s=(3.0, 4.0), stall_guard_gain=0.0
    )
    assert key(tracker=tick_only) == base
    assert set(TrackerWeights.TICK_ONLY) < {f.name for f in dataclasses.fields(TrackerWeights)}


def test_the_flown_starting_guess_is_fingerprinted_by_what_flies_it() -> None:
    """A transition back starts from today's policy flown on the model, so its plan's key
    follows every key of that policy (the inner loop among them: an INDI run once cached its
    plan under the model loop's key) and not the planner's, the tracker's or the choice of
    dash or plan (the guess is the dash either way)."""
    base = starting_guess_shape(load_scenario("fig7_transition_6dof"))
    for change in (
        'controller.inner="indi"',
        "controller.attitude.natural_frequency_rad_s=[9.0, 9.0, 6.0]",
        "controller.rate_hz=200.0",
    ):
        assert starting_guess_shape(load_scenario("fig7_transition_6dof", [change])) != base, change
    for change in (
        "controller.tracker.stall_guard_deg=9.0",
        "controller.planner.minimax_rounds=2",
        'controller.transition="dash"',
    ):
        assert starting_guess_shape(load_scenario("fig7_transition_6dof", [change])) == base, change


def test_a_transition_back_has_its_own_stall_terms(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """The tip-over's problem carries the planner's stall terms, the transition back's its
    own (``[controller.planner.transition_back]``, see BackTerms for why): the angle in
    radians, the fading speeds, the weight per knot (the cost is per second)."""
    _, _, model = pogo
    settings = PlannerSettings(transition_back=BackTerms(stall_alpha_deg=7.5, stall_weight=3.0e5))
    tip_over, back = transition_windows(figure7_path(), settings)
    dt = settings.knot_s
    for window, (alpha_deg, weight, speeds) in (
        (tip_over, (9.0, 5000.0, (4.0, 7.0))),
        (back, (7.5, 3.0e5, (3.0, 5.0))),
    ):
        stall = build_problem(model, figure7_path(), window, settings).stall
        assert stall[3] == pytest.approx(math.radians(alpha_deg), rel=1e-15)
        assert (stall[4], stall[5]) == speeds
        assert stall[6] == pytest.approx(weight * dt, rel=1e-15)


def test_the_transition_backs_stall_terms_are_checked_in_a_scenario() -> None:
    scenario = load_scenario(
        "fig7_transition_6dof", ["controller.planner.transition_back.stall_alpha_deg=7.0"]
    )
    assert scenario.controller.planner.transition_back.stall_alpha_deg == 7.0
    with pytest.raises(InputError, match=r"controller\.planner\.transition_back\.stall_speeds_m_s"):
        load_scenario(
            "fig7_transition_6dof", ["controller.planner.transition_back.stall_speeds_m_s=[5.0, 3.0]"]
        )


@pytest.mark.parametrize(
    ("guess", "sign"), [("flight", 0.0), ("flare", 0.0), ("zoom", 1.0), ("descent", -1.0)]
)
def test_a_transition_backs_guide_rises_or_dips_by_its_height(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane], guess: str, sign: float
) -> None:
    """The guide of a zoom stands ``guess_height_m`` above the path at the middle of the
    pull-up and transition back (a half sine: sin^2(pi / 2) = 1), a descent's as far below,
    a flare's on it, and nothing outside the two segments; the guess starts along it, and
    the guided cost's reference is raised by it. A tip-over's guide is never raised."""
    _, _, model = pogo
    settings = PlannerSettings(transition_back=BackTerms(guess=guess, guess_height_m=2.5))  # type: ignore[arg-type]
    tip_over, back = transition_windows(figure7_path(), settings)
    assert not build_problem(model, figure7_path(), tip_over, settings).guide_height_m.any()
    problem = build_problem(model, figure7_path(), back, settings)
    t, height = problem.times_s, problem.guide_height_m
    middle = np.argmin(np.abs(t - 0.5 * (back.segment_start_s + back.segment_end_s)))
    # The knots are 0.05 s apart, so the middle knot is within 0.025 s of the crest:
    # 1 - sin^2 is at most (pi 0.025 / 14)^2 there, under 1e-4.
    assert height[middle] == pytest.approx(2.5 * sign, abs=1e-4)
    outside = (t <= back.segment_start_s) | (t >= back.segment_end_s)
    assert np.abs(height[outside]).max() < 1e-12
    states, _ = guide_guess(problem)
    assert np.allclose(states[1:, pp.Z], problem.reference[1:, pp.Z] + height[1:], rtol=0.0, atol=1e-12)
    guided = problem.cost(guide_weight=1.0).reference[:, pp.Z]
    assert np.array_equal(guided, problem.reference[:, pp.Z] + height)
    assert np.array_equal(problem.cost().reference[:, pp.Z], problem.reference[:, pp.Z])


def test_free_timing_adds_the_paths_clock_to_the_problem(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """Free timing's problem: the pitch plane's states and the clock's two after them, the
    clock starting and ending on time, its rate bounded by ``free_timing_rate`` and reached
    in CLOCK_RAMP_S, the path tabled as far as the clock can run; its knot map is the pitch
    plane's with the clock gaining dt (1 + rate + step / 2). With the rate at 0 the problem is
    the fixed timing's, unchanged."""
    _, _, model = pogo
    tip_over, _ = transition_windows(figure7_path(), PlannerSettings())
    fixed = build_problem(model, figure7_path(), tip_over, PlannerSettings())
    assert not fixed.free_timing
    assert fixed.knot is pp.knot
    settings = PlannerSettings(free_timing_rate=0.3)
    timed = build_problem(model, figure7_path(), tip_over, settings)
    assert timed.free_timing
    assert timed.knot is pp.timed_knot
    assert timed.start.shape == (pp.N_STATE + 2,)
    assert (timed.start[pp.CLOCK], timed.end[pp.CLOCK]) == (tip_over.start_s, tip_over.end_s)
    assert np.array_equal(timed.reference[:, : pp.N_STATE], fixed.reference)
    assert timed.bounds.command_index[-1] == pp.CLOCK_RATE
    assert (timed.bounds.low[-1], timed.bounds.high[-1]) == (-0.3, 0.3)
    assert timed.bounds.step[-1] == pytest.approx(0.3 * settings.knot_s / CLOCK_RAMP_S, rel=1e-15)
    span = tip_over.end_s - tip_over.start_s
    assert timed.path_table[0, 0] <= tip_over.start_s - 0.3 * span or timed.path_table[0, 0] == 0.0
    assert timed.path_table[-1, 0] >= tip_over.end_s + 0.3 * span
    state = timed.start.copy()
    state[pp.CLOCK_RATE] = 0.1
    step = np.array([0.01, 0.002, 0.004])
    out, plain = np.empty(pp.N_STATE + 2), np.empty(pp.N_STATE)
    pp.timed_knot(state, step, model.dynamics, out)
    pp.knot(state[: pp.N_STATE].copy(), step[:2].copy(), model.dynamics, plain)
    assert np.array_equal(out[: pp.N_STATE], plain)
    dt = model.knot_s
    assert out[pp.CLOCK] == state[pp.CLOCK] + dt * (1.0 + 0.1 + 0.5 * 0.004)
    assert out[pp.CLOCK_RATE] == 0.1 + 0.004
    # Each direction has its own: a tip-over's key leaves the transitions back on time.
    _, back = transition_windows(figure7_path(), settings)
    assert not build_problem(model, figure7_path(), back, settings).free_timing
    back_only = PlannerSettings(transition_back=BackTerms(free_timing_rate=0.2))
    assert build_problem(model, figure7_path(), back, back_only).bounds.high[-1] == 0.2
    assert not build_problem(model, figure7_path(), tip_over, back_only).free_timing


def test_a_transition_backs_guess_is_checked_in_a_scenario() -> None:
    with pytest.raises(InputError, match=r"controller\.planner\.transition_back\.guess"):
        load_scenario("fig7_transition_6dof", ['controller.planner.transition_back.guess="loop"'])
    with pytest.raises(InputError, match=r"controller\.planner\.transition_back\.guess_height_m"):
        load_scenario("fig7_transition_6dof", ["controller.planner.transition_back.guess_height_m=0"])


def _tiny_plan() -> Plan:
    window = TransitionWindow(True, 1.0, 2.0, 0.0, 3.0)
    knots = np.linspace(0.0, 3.0, 4)
    states = np.arange(4 * pp.N_STATE, dtype=float).reshape(4, pp.N_STATE) / 7.0
    ticks = np.linspace(0.0, 3.0, 7)
    return Plan(
        window,
        knots,
        states,
        states[:, :2] + 0.5,
        ticks,
        np.repeat(states, 2, axis=0)[:7],
        np.ones((7, 2, pp.PHYSICAL)) / 3.0,
        {"max_thrust_n": 6.0, "stages": [["guide 0", 3, 1.5, "converged"]]},
    )


def test_a_plan_survives_the_cache(tmp_path: Path) -> None:
    plan = _tiny_plan()
    assert cache.store("abc", plan, tmp_path) == tmp_path / "abc.npz"
    back = cache.load("abc", tmp_path)
    assert back is not None
    for name in ("knot_times_s", "knot_states", "reference_m", "control_times_s", "nominal", "gains"):
        assert np.array_equal(getattr(back, name), getattr(plan, name))
    assert back.window == plan.window
    assert back.info == plan.info
    assert cache.load("missing", tmp_path) is None
    (tmp_path / "broken.npz").write_bytes(b"not a plan")
    assert cache.load("broken", tmp_path) is None  # planned again, not a crash


def test_a_plans_predicted_error_is_its_worst_distance_to_the_path() -> None:
    plan = _tiny_plan()
    # Every knot is 0.5 m off the path in x and z: the worst is 0.5 m.
    assert plan.predicted_errors_m() == pytest.approx((0.5, 0.5))


@pytest.mark.parametrize(("speed", "position_m", "pitch_deg"), [(10.0, 0.03, 1.0), (0.0, 0.001, 0.3)])
def test_the_pitch_plane_follows_mujoco_under_the_same_commands(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
    speed: float,
    position_m: float,
    pitch_deg: float,
) -> None:
    """The 6-DOF plant and the pitch-plane model, both from steady flight (level at 10 m/s, or
    the hover), under the same commands (the trim, then an elevator doublet of 3 deg each way
    and a thrust step of half again): over 0.5 s the position agrees within 3 cm and the pitch
    within 1 deg in the cruise, 1 mm and 0.3 deg in the hover. What differs, measured: in the
    cruise the servos sag under the elevons' hinge loads (MuJoCo's PID servo holds the surface
    1.4 mrad off its setpoint, 5 mN m of pitch at 10 m/s: 0.02 rad/s of pitch rate within
    0.1 s, 0.8 deg of pitch by 0.5 s); everywhere the propeller torque's roll (0.1 rad/s here,
    the aileron held at zero: out of the plane), the servo's second pole and MuJoCo's 1 ms
    implicit-fast integration."""
    params, aero, model = pogo
    trim = model.steady(speed, 0.0 if speed else 0.5 * math.pi, 0.1 if speed else 0.5 * math.pi)
    half = 0.5 * float(trim[pp.PITCH])
    initial = InitialState(
        position_ned_m=(0.0, 0.0, -100.0),
        velocity_ned_m_s=(speed, 0.0, 0.0),
        attitude=(0.0, math.sin(half), 0.0, math.cos(half)),
        throttle=math.sqrt(trim[pp.THRUST]),
        surfaces_rad=(trim[pp.ELEVATOR], trim[pp.ELEVATOR], 0.0),
        on_ground=False,
    )
    sim = Simulator(params, aero="full", initial=initial, section=aero.section)
    tick = model.with_knot(0.01, 1)
    s = trim.copy()
    s[pp.Z] = 100.0
    worst_position = worst_pitch = 0.0
    for k in range(50):
        doublet = 0.05 if 10 <= k < 20 else (-0.05 if 20 <= k < 30 else 0.0)
        fraction = trim[pp.THRUST] * (1.5 if k >= 30 else 1.0)
        elevator = float(trim[pp.ELEVATOR]) + doublet
        state = sim.step(Command(math.sqrt(fraction), elevator, elevator, 0.0), n_steps=10)
        s[pp.THRUST_CMD], s[pp.ELEVATOR_CMD] = fraction, elevator
        s = tick.step(s, np.zeros(2))
        north, _, down = state.position_ned_m.tolist()
        pitch = 2.0 * math.atan2(float(state.attitude[1]), float(state.attitude[3]))
        worst_position = max(worst_position, abs(north - s[pp.X]), abs(-down - s[pp.Z]))
        worst_pitch = max(worst_pitch, abs(pitch - s[pp.PITCH]))
    assert worst_position < position_m
    assert math.degrees(worst_pitch) < pitch_deg


def test_the_tracker_is_the_plan_plus_its_gain_times_the_error() -> None:
    """c = c_plan(t) + K(t) (x - x_plan(t)), by hand at one tick: gains of 1/3 on every
    state, the state 0.3 above the nominal in each of the eight, so each command moves by
    8 * 0.3 / 3 = 0.8 (clamped to its range: thrust to 1, the elevator to the throw)."""
    from tailsitter.control.planned import PlanTracker

    plan = _tiny_plan()
    abrupt = TrackerWeights(takeover_s=0.0)  # no fading of the first tick's error (next test)
    tracker = PlanTracker(plan, elevator_limit_rad=10.0, weights=abrupt)
    i = plan.tick(1.0)
    nominal = plan.nominal[i]
    out = tracker.command(1.0, nominal[: pp.PHYSICAL] + 0.3)
    assert out.thrust_fraction == min(nominal[pp.THRUST_CMD] + 0.8, 1.0)
    assert out.elevator_rad == pytest.approx(nominal[pp.ELEVATOR_CMD] + 0.8, rel=1e-15)
    clamped = PlanTracker(plan, elevator_limit_rad=0.5, weights=abrupt)
    assert clamped.command(1.0, nominal[: pp.PHYSICAL] + 0.3).elevator_rad == 0.5


def test_the_takeover_is_bumpless() -> None:
    """The error met at the first tick fades out with ``takeover_s`` (1 s): at that tick the
    commands are the plan's own, a second later the same 0.3 error moves each command by
    0.8 (1 - 1/e) (the gains of 1/3 on eight states, as above), and after reset() the next
    tick is a takeover again."""
    from tailsitter.control.planned import PlanTracker

    plan = _tiny_plan()
    tracker = PlanTracker(plan, elevator_limit_rad=10.0)
    assert TrackerWeights().takeover_s == 1.0  # the default this test flies
    first = plan.nominal[plan.tick(1.0)]
    out = tracker.command(1.0, first[: pp.PHYSICAL] + 0.3)
    assert out.elevator_rad == first[pp.ELEVATOR_CMD]
    later = plan.nominal[plan.tick(2.0)]
    out = tracker.command(2.0, later[: pp.PHYSICAL] + 0.3)
    assert out.elevator_rad == pytest.approx(later[pp.ELEVATOR_CMD] + 0.8 * (1.0 - math.exp(-1.0)), rel=1e-14)
    tracker.reset()
    assert tracker.command(2.0, later[: pp.PHYSICAL] + 0.3).elevator_rad == later[pp.ELEVATOR_CMD]


@pytest.mark.parametrize(
    ("speed", "alpha_deg", "fade"),
    [(8.0, 12.0, 1.0), (6.0, 12.0, 0.5), (8.0, 8.4, 0.0), (4.0, 30.0, 0.0)],
)
def test_the_stall_guard_noses_a_transition_back_down(speed: float, alpha_deg: float, fade: float) -> None:
    """On a transition back the angle of attack past the guard's 8.5 deg, times its gain of 4
    and the smoothstep of the airspeed between 5 and 7 m/s (1 at 8 m/s, 1/2 at 6, 0 at 4), is
    added to the pitch error: with the gains of 1/3, the elevator moves by 4 fade (alpha -
    8.5 deg) / 3 against the same state on a tip-over, which has no guard. Level flight, so the
    angle of attack is the pitch."""
    from tailsitter.control.planned import PlanTracker

    abrupt = TrackerWeights(takeover_s=0.0)
    tip_over = _tiny_plan()
    back = dataclasses.replace(tip_over, window=dataclasses.replace(tip_over.window, forward=False))
    state = tip_over.nominal[tip_over.tick(1.0)][: pp.PHYSICAL].copy()
    state[pp.X_DOT], state[pp.Z_DOT], state[pp.PITCH] = speed, 0.0, math.radians(alpha_deg)
    forward = PlanTracker(tip_over, 10.0, abrupt).command(1.0, state).elevator_rad
    guarded = PlanTracker(back, 10.0, abrupt).command(1.0, state).elevator_rad
    expected = 4.0 * fade * math.radians(alpha_deg - 8.5) / 3.0
    assert guarded - forward == pytest.approx(expected, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["nose_down", "nose_up"])
def test_a_transition_back_asks_for_thrust_past_the_elevators_throw(sign: float) -> None:
    """On a transition back, the elevator the gains ask for past the throw, times
    ``saturation_thrust_gain`` (3 per rad), is added to the thrust fraction, either way.
    By hand: the plan's thrust 0.2 and elevator 0, gains of 1/3 on the eight states, each
    off by 0.1 sign: both commands move by sign 0.8 / 3; with a throw of 0.1 rad the
    elevator asks 0.8 / 3 - 0.1 past it, so the thrust is 0.2 + sign 0.8 / 3 + 3 (0.8 / 3 -
    0.1). A tip-over has no such term, and within the throw a transition back has none."""
    from tailsitter.control.planned import PlanTracker

    abrupt = TrackerWeights(takeover_s=0.0)
    assert abrupt.saturation_thrust_gain == 3.0  # the default this test derives with
    plan = _tiny_plan()
    nominal = plan.nominal.copy()
    nominal[:, pp.THRUST_CMD], nominal[:, pp.ELEVATOR_CMD] = 0.2, 0.0
    tip_over = dataclasses.replace(plan, nominal=nominal)
    back = dataclasses.replace(tip_over, window=dataclasses.replace(plan.window, forward=False))
    state = nominal[tip_over.tick(1.0)][: pp.PHYSICAL] + sign * 0.1
    move = 0.8 / 3.0
    out = PlanTracker(back, 0.1, abrupt).command(1.0, state)
    assert out.elevator_rad == sign * 0.1  # clipped to the throw
    assert out.thrust_fraction == pytest.approx(0.2 + sign * move + 3.0 * (move - 0.1), rel=1e-14)
    forward = PlanTracker(tip_over, 0.1, abrupt).command(1.0, state)
    assert forward.thrust_fraction == pytest.approx(max(0.2 + sign * move, 0.0), rel=1e-14, abs=0.0)
    within = PlanTracker(back, 10.0, abrupt).command(1.0, state)
    assert within.thrust_fraction == PlanTracker(tip_over, 10.0, abrupt).command(1.0, state).thrust_fraction


def test_pitch_first_mixing_serves_the_elevator_within_the_throw() -> None:
    from tailsitter.control.attitude import mix_elevons, mix_elevons_pitch_first

    limit = 0.4
    # Elevator 0.35, aileron 0.1: the elevator kept whole, the aileron cut to the 0.05 left.
    left, right = mix_elevons_pitch_first(0.1, 0.35, limit)
    assert (left, right) == pytest.approx((0.30, 0.40))
    # Proportional mixing would have given the elevator up too: both scaled by 0.4 / 0.45.
    assert mix_elevons(0.1, 0.35, limit) == pytest.approx((0.25 * 0.4 / 0.45, 0.4))
    # Within the throw both mixers agree: left = de - da, right = de + da.
    assert mix_elevons_pitch_first(0.05, -0.1, limit) == pytest.approx(mix_elevons(0.05, -0.1, limit))
    # An elevator beyond the throw is clipped and leaves the aileron nothing.
    assert mix_elevons_pitch_first(0.1, -0.6, limit) == pytest.approx((-0.4, -0.4))


def test_the_tracker_riccati_reaches_the_infinite_horizon_gain() -> None:
    """Over a long horizon of a time-invariant system the first gain of the finite-horizon
    recursion is the stationary one, K = -(R + B'PB)^-1 B'PA with P from the discrete
    algebraic Riccati equation (scipy's solver, not ours)."""
    from scipy.linalg import solve_discrete_are

    rng = np.random.default_rng(3)
    a = np.eye(4) + 0.05 * rng.normal(size=(4, 4))
    b = 0.1 * rng.normal(size=(4, 2))
    q, r = np.diag([1.0, 2.0, 0.5, 0.1]), np.diag([0.3, 0.7])
    ticks = 3000

    def tiled(m: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.tile(m, (ticks, 1, 1))

    gains = ilqr.lqr_gains(tiled(a), tiled(b), tiled(q), r, q)
    p = solve_discrete_are(a, b, q, r)
    stationary = -np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    assert np.allclose(gains[0], stationary, rtol=1e-9, atol=1e-12)


def test_the_small_solve_is_gaussian_elimination() -> None:
    rng = np.random.default_rng(4)
    h = rng.normal(size=(5, 5)) + 5.0 * np.eye(5)
    rhs = rng.normal(size=(5, 3))
    assert np.allclose(ilqr.lin_solve(h, rhs), np.linalg.solve(h, rhs), rtol=1e-12, atol=1e-14)


def _knot_states(model: pp.PitchPlane) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """States that move every mode: cruise pitched up and rotating, pitched up harder with both
    commands stepping, and nose high at 3 m/s in the corridor's gap (the elevator ramping)."""
    cases = []
    for pitch, rate, steps in ((0.05, 0.3, (0.0, -0.02)), (0.6, 1.0, (0.05, -0.2))):
        s = model.steady(10.0, 0.0, 0.1)
        s[pp.PITCH] += pitch
        s[pp.PITCH_RATE] = rate
        cases.append((s, np.array(steps)))
    s = model.steady(0.0, 0.5 * math.pi, 0.5 * math.pi)
    s[pp.X_DOT], s[pp.PITCH], s[pp.PITCH_RATE] = 3.0, 1.1, -0.5
    s[pp.ELEVATOR], s[pp.ELEVATOR_CMD] = 0.25, 0.3
    cases.append((s, np.array([0.1, 0.1])))
    return cases


def test_a_rollouts_jacobians_need_not_evaluate_the_knot_again(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """Forward differences around a rollout take each knot's value from the next state
    (``rolled_out``): the same bits as evaluating it again."""
    _, _, model = pogo
    s, _ = _knot_states(model)[0]
    us = np.tile(np.array([0.01, -0.005]), (12, 1))
    xs = np.zeros((13, pp.N_STATE))
    ilqr.rollout(pp.knot, model.dynamics, s, us, xs)
    again = [
        (np.zeros((12, pp.N_STATE, pp.N_STATE)), np.zeros((12, pp.N_STATE, pp.N_CONTROL))) for _ in range(2)
    ]
    ilqr.linearize(pp.knot, model.dynamics, xs, us, *again[0], False)
    ilqr.linearize(pp.knot, model.dynamics, xs, us, *again[1], True)
    for first, second in zip(again[0], again[1], strict=True):
        assert first.view(np.uint64).tolist() == second.view(np.uint64).tolist()


def test_a_rollout_is_abandoned_only_past_its_limit(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """The line search's rollout stops once its partial cost passes the limit, and only then:
    a limit a millionth below the rollout's whole cost abandons it, one a millionth above (or
    infinite) lets it finish with the same states (every term of J is at least zero, so the
    partial cost never exceeds the whole)."""
    _, _, model = pogo
    settings = PlannerSettings()
    cost, bounds, start, n = _hop_problem(model, settings)
    arrays = cost.arrays()
    xs = np.tile(start, (n + 1, 1))
    us = np.zeros((n, 2))
    feedforward = np.full((n, 2), 0.01)
    gains = np.zeros((n, 2, pp.N_STATE))

    def roll(limit: float) -> tuple[bool, NDArray[np.float64], NDArray[np.float64]]:
        new_xs, new_us = np.zeros_like(xs), np.zeros_like(us)
        done = ilqr.forward(
            pp.knot, model.dynamics, start, xs, us, feedforward, gains, 1.0, *bounds.arrays(),
            new_xs, new_us, *arrays, limit,
        )  # fmt: skip
        return bool(done), new_xs, new_us

    done, whole_xs, whole_us = roll(math.inf)
    assert done
    whole = ilqr.total_cost(whole_xs, whole_us, *arrays)
    assert not roll(whole * (1.0 - 1e-6))[0]
    done, again, _ = roll(whole * (1.0 + 1e-6))
    assert done
    assert again.view(np.uint64).tolist() == whole_xs.view(np.uint64).tolist()


def _alpha(s: NDArray[np.float64]) -> float:
    return float(s[pp.PITCH] - math.atan2(s[pp.Z_DOT], s[pp.X_DOT]))


def test_the_angle_of_attack_form_is_the_squared_change_of_the_angle() -> None:
    """e' F e = f (alpha(x + e) - alpha(x))^2 to first order, alpha = theta - atan2(z', x')
    differenced directly (errors of 1e-6: the second-order remainder is 1e-6 of the term);
    the fade f the smoothstep of the speed between 4 and 6 m/s: 0 at 3 m/s, 1/2 at 5 m/s
    (the smoothstep's midpoint), 1 at 7 m/s; and nothing on the position, the lags' states."""
    rng = np.random.default_rng(7)
    for speed, fade in ((3.0, 0.0), (5.0, 0.5), (7.0, 1.0)):
        s = np.zeros(pp.N_STATE)
        s[pp.X_DOT], s[pp.Z_DOT], s[pp.PITCH] = speed * math.cos(-0.1), speed * math.sin(-0.1), 0.05
        (form,) = alpha_forms(s[np.newaxis], (4.0, 6.0))
        for _ in range(5):
            e = np.zeros(pp.N_STATE)
            e[: pp.PHYSICAL] = 1e-6 * rng.normal(size=pp.PHYSICAL)
            change = _alpha(s + e) - _alpha(s)
            expected = fade * change * change
            physical = e[: pp.PHYSICAL]
            assert float(physical @ form @ physical) == pytest.approx(expected, rel=1e-4, abs=1e-30)
        untouched = [pp.X, pp.Z, pp.PITCH_RATE, pp.THRUST, pp.ELEVATOR]
        assert not form[untouched].any()
        assert not form[:, untouched].any()


def test_only_a_tip_overs_tracker_weighs_the_angle_of_attack(
    pogo: tuple[vehicle.VehicleParams, SegmentModel, pp.PitchPlane],
) -> None:
    """In level flight at 8 m/s (the wing-borne end of a tip-over, or the start of a
    transition back): a transition back's gains are those without the angle-of-attack weight,
    bit for bit (TrackerWeights says why), a tip-over's are not. Without the weight the tracker
    answers a plant below the plan by pitching up and taking thrust off (trading speed for
    height: at the stall's edge, a stall); with it, by adding thrust, and pitching up less."""
    _, _, model = pogo
    glide = model.steady(8.0, 0.0, 0.1)
    knots = np.tile(glide, (21, 1))
    controls = np.zeros((20, pp.N_CONTROL))
    weights = TrackerWeights()

    def gains(w: TrackerWeights, forward: bool) -> NDArray[np.float64]:
        return tracking_gains(model, knots, controls, 0.05, 0.01, w, forward)[1]

    without = gains(dataclasses.replace(weights, alpha=0.0), True)
    back = gains(weights, False)
    tip_over = gains(weights, True)
    assert back.view(np.uint64).tolist() == without.view(np.uint64).tolist()
    assert not np.array_equal(tip_over, without)
    # command += K (x - x_plan): below the plan (a negative height error), at the window's start.
    assert without[0, 0, pp.Z] > 0.0 > tip_over[0, 0, pp.Z]  # thrust: off without, on with it
    assert without[0, 1, pp.Z] > tip_over[0, 1, pp.Z] > 0.0  # elevator: nose up (negative), less
