"""A transition of a path as an optimal-control problem on the pitch-plane model.

:func:`transition_windows` finds the transitions of a :class:`~tailsitter.paths.LongitudinalPath`
(its ``transition`` segments, and each ``transition_back`` with the ``pull_up`` before it, as
:func:`tailsitter.paths.figure8_windows` joins them), each widened by the settings' lead and
trail. :func:`build_problem` turns one into the arrays of :mod:`tailsitter.planning.ilqr`: the
path sampled at the knots (positions and velocities, fixed timing; with free timing also
tabled for the plan's own clock, :func:`_with_free_timing`), the steady flight the
window starts in (its first state) and ends in (the terminal target), the costs per knot, the
commands' bounds, and the starting guess's pitch guide (the pitch ramped on the path's own
smoothstep between the two steady flights over the transition itself).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailsitter.paths import LongitudinalPath
from tailsitter.planning import ilqr
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.settings import PlannerSettings

# Pitch guesses for the steady flight a window starts or ends in: nose up slower than this, on
# the wing faster (the corridor's branches: tailsitter/aero/corridor.py).
WING_SPEED_M_S = 6.5
WING_PITCH_GUESS_RAD = 0.1


@dataclasses.dataclass(frozen=True)
class TransitionWindow:
    """One transition: ``forward`` (vertical to wing-borne) or back; its segments' span and
    the planned window around it, s."""

    forward: bool
    segment_start_s: float
    segment_end_s: float
    start_s: float
    end_s: float

    @property
    def name(self) -> str:
        return "transition" if self.forward else "transition_back"


def transition_windows(path: LongitudinalPath, settings: PlannerSettings) -> tuple[TransitionWindow, ...]:
    """Every transition of ``path``, in time order, each within the path's duration."""
    windows: list[TransitionWindow] = []
    spans = path.segment_spans()
    for i, (kind, start, end) in enumerate(spans):
        if kind == "transition":
            forward = True
        elif kind == "transition_back":
            forward = False
            if i > 0 and spans[i - 1][0] == "pull_up":
                start = spans[i - 1][1]
        else:
            continue
        windows.append(
            TransitionWindow(
                forward=forward,
                segment_start_s=start,
                segment_end_s=end,
                start_s=max(start - settings.lead_s, 0.0),
                end_s=min(end + settings.trail_s, path.duration_s),
            )
        )
    return tuple(windows)


def steady_on_path(model: pp.PitchPlane, path: LongitudinalPath, time_s: float) -> NDArray[np.float64]:
    """The steady straight flight at the path's velocity at ``time_s``, at its position."""
    sample = path.sample(time_s)
    vx, vz = sample.velocity_m_s
    speed = math.hypot(vx, vz)
    gamma = math.atan2(vz, vx) if speed > 0.0 else 0.5 * math.pi
    guess = WING_PITCH_GUESS_RAD + gamma if speed >= WING_SPEED_M_S else 0.5 * math.pi
    state = model.steady(speed, gamma, guess)
    state[pp.X], state[pp.Z] = sample.position_m
    return state


@dataclasses.dataclass(frozen=True)
class Problem:
    """The arrays of one transition's optimal-control problem (see the module notes)."""

    window: TransitionWindow
    times_s: NDArray[np.float64]
    start: NDArray[np.float64]
    end: NDArray[np.float64]
    reference: NDArray[np.float64]
    weights: NDArray[np.float64]
    control_weights: NDArray[np.float64]
    stall: NDArray[np.float64]
    bounds: ilqr.Bounds
    guide_pitch_rad: NDArray[np.float64]
    tolerance_m: NDArray[np.float64]  # (N+1, 2): each knot's (x, z) tolerance, m
    guide_height_m: NDArray[np.float64]  # (N+1,): the guide's height above the path, m
    # Free timing (empty clock: the timing fixed): ilqr.Cost's clock and path_table.
    clock: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    path_table: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 1)))

    @property
    def free_timing(self) -> bool:
        return bool(self.clock.shape[0] > 0)

    @property
    def knot(self) -> Any:
        """The knot map: the pitch plane's, with the path's clock carried along under free timing."""
        return pp.timed_knot if self.free_timing else pp.knot

    def path_at(self, states: NDArray[np.float64]) -> NDArray[np.float64]:
        """The path's (x, z) each knot is measured against, m: at the knot's time, or under
        free timing at the states' own clock (the last knot on time: its end state)."""
        reference = self.reference[:, [pp.X, pp.Z]].copy()
        if self.free_timing:
            t = self.path_table[:, 0]
            clock = states[:-1, pp.CLOCK]
            for column, index in ((0, pp.X), (1, pp.Z)):
                table_column = list(self.clock[1:]).index(index) + 1
                reference[:-1, column] = np.interp(clock, t, self.path_table[:, table_column])
        return reference

    def errors_m(self, states: NDArray[np.float64]) -> NDArray[np.float64]:
        """(x, z) error to the path at every knot (see :meth:`path_at`), m."""
        errors: NDArray[np.float64] = states[:, [pp.X, pp.Z]] - self.path_at(states)
        return errors

    def worst_ratio(self, states: NDArray[np.float64]) -> float:
        """The largest error to the path against its knot's tolerance,
        ``max_k max(|e_x| / t_x, |e_z| / t_z)`` (see PlannerSettings)."""
        errors = np.abs(self.errors_m(states))
        return float((errors / self.tolerance_m).max())

    def cost(self, position_scale: NDArray[np.float64] | None = None, guide_weight: float = 0.0) -> ilqr.Cost:
        """The cost, the position weights scaled per knot and the pitch pulled toward the guide."""
        weights = self.weights.copy()
        reference = self.reference.copy()
        if position_scale is not None:
            weights[:, pp.X] *= position_scale
            weights[:, pp.Z] *= position_scale
        if guide_weight > 0.0:
            reference[:-1, pp.PITCH] = self.guide_pitch_rad[:-1]
            reference[:, pp.Z] += self.guide_height_m
            weights[:-1, pp.PITCH] += guide_weight * (self.times_s[1] - self.times_s[0])
        return ilqr.Cost(
            reference,
            weights,
            self.control_weights,
            stall=self.stall,
            clock=self.clock,
            path_table=self.path_table,
        )

    def tracking_cost(self, states: NDArray[np.float64]) -> ilqr.Cost:
        """A cost of following ``states`` (positions, velocities, pitch and its rate), for the
        pass that turns a flight sampled at the knots into a rollout of the model."""
        dt = float(self.times_s[1] - self.times_s[0])
        weights = np.zeros(states.shape)
        weights[:, : pp.N_STATE] = np.array(TRACKING_WEIGHTS) * dt
        return ilqr.Cost(states.copy(), weights, self.control_weights, stall=self.stall)


TRACKING_WEIGHTS = (20.0, 20.0, 2.0, 2.0, 20.0, 1.0, 0.0, 0.0, 0.0, 0.0)  # per second, a flight's states


def build_problem(
    model: pp.PitchPlane, path: LongitudinalPath, window: TransitionWindow, settings: PlannerSettings
) -> Problem:
    """The problem of ``window`` on ``model`` (the model's knot is the settings')."""
    dt = settings.knot_s
    n = round((window.end_s - window.start_s) / dt)
    times = window.start_s + dt * np.arange(n + 1)
    start = steady_on_path(model, path, float(times[0]))
    end = steady_on_path(model, path, float(times[-1]))
    sampled = path.sample_arrays(times)
    reference = np.zeros((n + 1, pp.N_STATE))
    reference[:, pp.X], reference[:, pp.Z] = sampled["x_m"], sampled["z_m"]
    reference[:, pp.X_DOT], reference[:, pp.Z_DOT] = sampled["x_dot_m_s"], sampled["z_dot_m_s"]
    reference[-1, pp.X_DOT : pp.PHYSICAL] = end[pp.X_DOT : pp.PHYSICAL]
    weights = np.zeros((n + 1, pp.N_STATE))
    weights[:, pp.X] = weights[:, pp.Z] = settings.position_weight * dt
    weights[:, pp.X_DOT] = weights[:, pp.Z_DOT] = settings.velocity_weight * dt
    weights[:, pp.PITCH_RATE] = settings.pitch_rate_weight * dt
    weights[-1, : pp.PHYSICAL] += settings.end_weight
    # The commands' rates: (step / dt)^2 per second, over the knot's dt.
    control_weights = np.full((n, pp.N_CONTROL), settings.command_rate_terms(window.forward) / dt)
    stall_alpha_deg, stall_weight, (low, high) = settings.stall_terms(window.forward)
    stall = np.array(
        [pp.PITCH, pp.X_DOT, pp.Z_DOT, math.radians(stall_alpha_deg), low, high, stall_weight * dt]
    )
    elevator = model.elevator_limit_rad * (1.0 - settings.aileron_reserve)
    bounds = ilqr.Bounds(
        command_index=(pp.THRUST_CMD, pp.ELEVATOR_CMD),
        low=(settings.thrust_min, -elevator),
        high=(settings.thrust_max, elevator),
        step=(settings.thrust_rate_per_s * dt, settings.rate_fraction * model.servo_rate_limit_rad_s * dt),
    )
    span = max(window.segment_end_s - window.segment_start_s, dt)
    f = np.clip((times - window.segment_start_s) / span, 0.0, 1.0)
    blend = f * f * f * (10.0 - 15.0 * f + 6.0 * f * f)
    guide = start[pp.PITCH] + (end[pp.PITCH] - start[pp.PITCH]) * blend
    own, other = settings.tolerances_m(window.forward)
    inside = np.zeros(times.shape, dtype=bool)
    for kind, seg_start, seg_end in path.segment_spans():
        if kind == window.name:
            inside |= (times >= seg_start) & (times <= seg_end)
    tolerance = np.where(inside[:, None], np.array(own), np.array(other))
    height = settings.guide_height_m(window.forward) * np.sin(math.pi * f) ** 2
    problem = Problem(
        window,
        times,
        start,
        end,
        reference,
        weights,
        control_weights,
        stall,
        bounds,
        guide,
        tolerance,
        height,
    )
    rate = settings.free_timing(window.forward)
    return _with_free_timing(problem, path, rate, settings) if rate > 0.0 else problem


TIMED_STATES = (pp.X, pp.Z, pp.X_DOT, pp.Z_DOT)  # measured against the path at the clock
CLOCK_RAMP_S = 1.0  # the clock's rate goes from 0 to its bound in this long at least


def _with_free_timing(
    problem: Problem, path: LongitudinalPath, rate: float, settings: PlannerSettings
) -> Problem:
    """``problem`` with the path's clock as two more states and its rate's step as a third
    control (:func:`~tailsitter.planning.pitch_plane.timed_knot`): the clock starts on time,
    its rate within ``+-rate`` of real time, reaching it in at least
    ``CLOCK_RAMP_S``; the position and velocity measured against the path at the clock
    (``TIMED_STATES``, the velocity the path's own, not scaled by the clock's rate); the
    window ends on time (``end_weight`` on the clock and on its rate); the rate's steps weighed
    as the commands' are."""
    times, dt = problem.times_s, settings.knot_s

    def widen(a: NDArray[np.float64], *extra: NDArray[np.float64] | float) -> NDArray[np.float64]:
        columns = [np.broadcast_to(np.asarray(e, dtype=np.float64), a.shape[:-1]) for e in extra]
        return np.concatenate([a, np.stack(columns, axis=-1)], axis=-1)

    reference = widen(problem.reference, times, 0.0)
    weights = widen(problem.weights, 0.0, 0.0)
    weights[-1, pp.CLOCK] = weights[-1, pp.CLOCK_RATE] = settings.end_weight
    control_weights = widen(problem.control_weights, problem.control_weights[:, 0])
    b = problem.bounds
    bounds = ilqr.Bounds(
        command_index=(*b.command_index, pp.CLOCK_RATE),
        low=(*b.low, -rate),
        high=(*b.high, rate),
        step=(*b.step, rate * dt / CLOCK_RAMP_S),
    )
    # The path sampled past the window as far as the clock can run, on a grid of half a knot.
    span = times[-1] - times[0]
    first = max(times[0] - rate * span - dt, 0.0)
    last = min(times[-1] + rate * span + dt, path.duration_s)
    grid = np.linspace(first, last, round((last - first) / (0.5 * dt)) + 1)
    sampled = path.sample_arrays(grid)
    table = np.column_stack([grid, *(sampled[name] for name in ("x_m", "z_m", "x_dot_m_s", "z_dot_m_s"))])
    return dataclasses.replace(
        problem,
        start=np.concatenate([problem.start, [times[0], 0.0]]),
        end=np.concatenate([problem.end, [times[-1], 0.0]]),
        reference=reference,
        weights=weights,
        control_weights=control_weights,
        bounds=bounds,
        clock=np.array((pp.CLOCK, *TIMED_STATES), dtype=np.int64),
        path_table=table,
    )


def with_clock(
    problem: Problem, states: NDArray[np.float64], controls: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Knot states and steps of the pitch plane (a flight on time) with free timing's clock
    appended: each knot's own time, no excess rate, no step of it."""
    clock = np.column_stack([problem.times_s, np.zeros(problem.times_s.size)])
    steps = np.zeros((controls.shape[0], 1))
    return np.concatenate([states, clock], axis=1), np.concatenate([controls, steps], axis=1)


def guide_guess(problem: Problem) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A starting guess along the guide: the path's motion (raised by the guide's height) with
    the pitch, thrust and elevator blended from the first steady flight to the last; not a
    rollout (solve it with ``feasible=False``)."""
    start, end = problem.start, problem.end
    span = end[pp.PITCH] - start[pp.PITCH]
    blend = (
        (problem.guide_pitch_rad - start[pp.PITCH]) / span if span != 0.0 else np.zeros_like(problem.times_s)
    )
    states = problem.reference.copy()
    states[:, pp.Z] += problem.guide_height_m
    states[:, pp.Z_DOT] += np.gradient(problem.guide_height_m, problem.times_s)
    states[:, pp.PITCH] = problem.guide_pitch_rad
    for i in (pp.THRUST, pp.ELEVATOR):
        states[:, i] = start[i] + (end[i] - start[i]) * blend
    states[:, pp.THRUST_CMD], states[:, pp.ELEVATOR_CMD] = states[:, pp.THRUST], states[:, pp.ELEVATOR]
    states[:, pp.PITCH_RATE] = np.gradient(states[:, pp.PITCH], problem.times_s)
    states[0] = start
    controls = np.diff(states[:, list(problem.bounds.command_index)], axis=0)
    step = np.array(problem.bounds.step)
    return states, np.clip(controls, -step, step)
