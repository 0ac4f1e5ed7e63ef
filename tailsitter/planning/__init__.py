"""Trajectory optimisation of a path's transitions on the full-envelope model (``tailsitter plan``).

:func:`plan_path` plans every transition of a longitudinal path for a vehicle: the window
(:mod:`.problem`), the optimisation on the pitch-plane model (:mod:`.pitch_plane`,
:mod:`.ilqr`, :mod:`.planner`), the tracker's gains (:mod:`.plan`), each cached on disk
(:mod:`.cache`). Pure of MuJoCo: the dynamics are the plant's compiled strips.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from tailsitter.aero.segments import SegmentModel
from tailsitter.params import VehicleParams
from tailsitter.paths import LongitudinalPath
from tailsitter.planning import cache
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.pitch_plane import PitchPlane
from tailsitter.planning.plan import Plan, TrackerWeights, tracking_gains
from tailsitter.planning.planner import Progress, solve_transition
from tailsitter.planning.problem import TransitionWindow, transition_windows
from tailsitter.planning.settings import PlannerSettings

__all__ = [
    "Plan",
    "PlannerSettings",
    "TrackerWeights",
    "TransitionWindow",
    "plan_path",
    "plan_window",
    "transition_windows",
]


def plan_window(
    params: VehicleParams,
    aero: SegmentModel,
    path: LongitudinalPath,
    window: TransitionWindow,
    settings: PlannerSettings,
    tracker: TrackerWeights,
    control_s: float,
    progress: Progress | None = None,
    flight: tuple[NDArray[np.float64], float] | None = None,
) -> Plan:
    """Plan one transition (no cache); ``flight``: see :func:`.planner.solve_transition`."""
    began = time.perf_counter()
    model = PitchPlane.from_vehicle(params, aero, settings.knot_s, settings.substeps)
    solved = solve_transition(model, path, window, settings, progress, flight)
    # The vehicle's states and commands (under free timing the clock's columns are the
    # planner's, not the vehicle's).
    states, controls = solved.states[:, : pp.N_STATE], solved.controls[:, : pp.N_CONTROL]
    nominal, gains = tracking_gains(
        model, states, controls, settings.knot_s, control_s, tracker, window.forward
    )
    times = solved.problem.times_s
    control_times = times[0] + control_s * np.arange(nominal.shape[0])
    reference = solved.problem.path_at(solved.states)
    info = {
        "stages": [list(s) for s in solved.stages],
        "kept": solved.kept,
        "planning_s": time.perf_counter() - began,
        "max_thrust_n": params.max_thrust_n,
        "elevator_limit_rad": params.elevons.deflection_limit_rad,
        "aileron_reserve": settings.aileron_reserve,
        "thrust_min": settings.thrust_min,
        "knot_s": settings.knot_s,
        "control_s": control_s,
    }
    if solved.problem.free_timing:
        info["clock_offset_s"] = float(np.abs(solved.states[:, pp.CLOCK] - times).max())
    return Plan(window, times, np.ascontiguousarray(states), reference, control_times, nominal, gains, info)


def plan_path(
    params: VehicleParams,
    aero: SegmentModel,
    section: Mapping[str, object],
    path: LongitudinalPath,
    settings: PlannerSettings,
    tracker: TrackerWeights,
    control_s: float,
    *,
    folder: Path | None = None,
    use_cache: bool = True,
    progress: Callable[[TransitionWindow, str, int, float], None] | None = None,
    flight: Callable[[PitchPlane, float], tuple[NDArray[np.float64], float]] | None = None,
    guess: Mapping[str, object] | None = None,
    directions: tuple[bool, ...] = (True, False),
    until_s: float = math.inf,
) -> tuple[Plan, ...]:
    """Every transition of ``path`` whose window starts before ``until_s`` (a run's duration:
    a transition it does not reach is not planned) planned, from the cache where a plan of the same
    fingerprint exists (``section``: the section curves' name and Reynolds number, for it).
    ``flight(model, duration_s)``: a flight of the path on the pitch-plane model, the starting
    guess of the transitions back (flown once, and only if one of them is planned), ``guess``
    what shapes it (for the fingerprint); ``directions``: which transitions to plan (True:
    the tip-overs, False: the transitions back)."""
    plans = []
    flown: tuple[NDArray[np.float64], float] | None = None
    if not settings.transition_back.starts_from_flight:  # nothing to fly, nothing to key on
        flight, guess = None, None
    windows = tuple(
        w for w in transition_windows(path, settings) if w.forward in directions and w.start_s < until_s
    )
    for window in windows:
        key = cache.fingerprint(
            params,
            dict(section),
            path,
            window,
            settings,
            tracker,
            control_s,
            None if window.forward else guess,
        )
        plan = cache.load(key, folder) if use_cache else None
        if plan is not None:
            plan.info["from_cache"] = True
        else:

            def tick(stage: str, iteration: int, value: float, window: TransitionWindow = window) -> None:
                if progress is not None:
                    progress(window, stage, iteration, value)

            if flight is not None and not window.forward and flown is None:
                if progress is not None:
                    progress(window, "fly the starting guess", 0, 0.0)
                model = PitchPlane.from_vehicle(params, aero, settings.knot_s, settings.substeps)
                flown = flight(model, max(w.end_s for w in windows) + 1.0)
            plan = plan_window(params, aero, path, window, settings, tracker, control_s, tick, flown)
            plan.info["fingerprint"] = key
            if use_cache:
                cache.store(key, plan, folder)
        plans.append(plan)
    return tuple(plans)
