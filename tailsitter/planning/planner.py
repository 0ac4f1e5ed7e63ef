"""Planning one transition: the starting guesses, the solves, the minimax rounds, the tracker's gains.

Why iLQR (:mod:`tailsitter.planning.ilqr`) and not collocation with a general NLP solver: the
dynamics are the plant's own compiled strips, a black box to any symbolic tool (CasADi would
need a third copy of the aerodynamics, or callbacks: tried, minutes per solve and gigabytes);
iLQR needs only the knot map and its finite-difference Jacobians, runs compiled end to end,
and hands the tracker its time-varying LQR gains as a by-product of the same Riccati pass.
Sequential convex programming (a trust region and OSQP over the same linearisations) was
tried too: it converges as surely but ten times slower per iteration.

The landscape is hard: the Pogo crosses the corridor's gap at the edge of its elevator's
authority, where the stalled outer wing makes the dynamics sharply nonlinear. So each plan
starts from a guide (:func:`~tailsitter.planning.problem.guide_guess`) and solves a
continuation in which the pitch is first pulled toward it and then let go
(``guide_weights``), then re-weighs the position cost toward the largest errors
(``minimax_rounds``). Deterministic: no random guess, a fixed order of solves, and the
solver's parallel derivatives write disjoint rows.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from tailsitter.paths import LongitudinalPath
from tailsitter.planning import ilqr
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.problem import Problem, TransitionWindow, build_problem, guide_guess, with_clock
from tailsitter.planning.settings import PlannerSettings
from tailsitter.planning.warm_start import knots_from_flight

Progress = Callable[[str, int, float], None]  # (stage, iteration, cost)
MIN_ERROR_M = 0.05  # the minimax weights' floor: errors below this count as this


@dataclasses.dataclass(frozen=True)
class Solved:
    """A solved transition: the problem, the optimised knots, the stages' costs."""

    problem: Problem
    states: NDArray[np.float64]
    controls: NDArray[np.float64]
    stages: tuple[tuple[str, int, float, str], ...]  # (stage, iterations, cost, why it stopped)
    kept: str = ""  # the stage whose trajectory this is (the best against the tolerances)

    def errors_m(self) -> NDArray[np.float64]:
        """(x, z) error to the path at every knot (under free timing at the plan's clock), m."""
        return self.problem.errors_m(self.states)


def minimax_scale(errors_m: NDArray[np.float64], power: float, knot_s: float) -> NDArray[np.float64]:
    """Position weights leaning toward the largest errors: ``(e / e_max)^(p - 2)`` per knot
    (an iteratively re-weighted least squares step toward the L^p norm, large p toward the
    worst error), smoothed over half a second so that the cost stays smooth in time, and
    normalised to a mean of one."""
    e = np.maximum(np.hypot(errors_m[:, 0], errors_m[:, 1]), MIN_ERROR_M)
    raw = (e / e.max()) ** (power - 2.0)
    width = max(round(0.5 / knot_s), 1)
    kernel = np.ones(width) / width
    smooth = np.convolve(raw, kernel, mode="same")
    scale: NDArray[np.float64] = smooth * (smooth.size / smooth.sum())
    return scale


def solve_transition(
    model: pp.PitchPlane,
    path: LongitudinalPath,
    window: TransitionWindow,
    settings: PlannerSettings,
    progress: Progress | None = None,
    flight: tuple[NDArray[np.float64], float] | None = None,
) -> Solved:
    """The plan of one transition (see the module notes). ``flight``: another policy's flight
    of the path on the pitch-plane model (states at its control rate from t = 0, and that
    rate, :func:`tailsitter.planning.warm_start.fly_policy`), the starting guess of a
    transition back: first tracked (a pass of the solver toward it, which makes it a rollout
    of the model), then optimised, with no guide."""
    model = model.with_knot(settings.knot_s, settings.substeps)
    problem = build_problem(model, path, window, settings)
    warm = flight is not None and not window.forward and settings.transition_back.starts_from_flight
    if warm:
        assert flight is not None
        step = problem.bounds.step[: pp.N_CONTROL]
        states, controls = knots_from_flight(flight[0], flight[1], problem.times_s, step)
        low, high = problem.bounds.low[1], problem.bounds.high[1]
        states[:, pp.ELEVATOR_CMD] = np.clip(states[:, pp.ELEVATOR_CMD], low, high)
        if problem.free_timing:
            states, controls = with_clock(problem, states, controls)
        states[0] = problem.start
    else:
        states, controls = guide_guess(problem)
    feasible = False
    stages: list[tuple[str, int, float, str]] = []

    def run(stage: str, cost: ilqr.Cost, iterations: int | None = None) -> None:
        nonlocal states, controls, feasible

        def tick(iteration: int, value: float) -> None:
            if progress is not None:
                progress(stage, iteration, value)

        solution = ilqr.solve(
            problem.knot,
            model.dynamics,
            problem.start,
            states,
            controls,
            cost,
            problem.bounds,
            iterations=settings.iterations if iterations is None else iterations,
            tolerance=settings.tolerance,
            feasible=feasible,
            progress=tick,
            final_gains=False,  # the tracker's gains come from plan.tracking_gains
        )
        states, controls, feasible = solution.states, solution.controls, True
        stages.append((stage, len(solution.history), solution.cost, solution.stopped))

    if warm:
        run("track the flight", problem.tracking_cost(states), iterations=1)
        run("path", problem.cost())
    else:
        for weight in settings.guide_weights:
            run(f"guide {weight:g}", problem.cost(guide_weight=weight))
    best = (problem.worst_ratio(states), stages[-1][0], states, controls)
    for r in range(settings.minimax_rounds):
        errors = problem.errors_m(states)
        run(f"minimax {r + 1}", problem.cost(minimax_scale(errors, settings.minimax_power, settings.knot_s)))
        ratio = problem.worst_ratio(states)
        if ratio < best[0]:  # ties keep the earlier round
            best = (ratio, stages[-1][0], states, controls)
    _, kept, states, controls = best
    return Solved(problem, states, controls, tuple(stages), kept)
