"""Steady straight flight with the full-envelope model: every equilibrium at a speed and climb.

Wings level, not rotating, at airspeed V along a flight path ``gamma`` above the horizon
(still air), the body velocity is ``(V cos alpha, 0, V sin alpha)`` with alpha the angle of
attack of the body x axis over the flight path (that of the wing outside the propeller jet)
and the pitch ``theta = alpha + gamma``. Thrust T acts along x. The forces and the pitching
moment in body axes balance:

    Fx_aero + T - m g sin(theta) = 0
    Fz_aero + m g cos(theta)     = 0
    My_aero                      = 0       (the elevons trim it)

with the loads of :func:`tailsitter.aero.segments.segment_wrench` (the jet over the inner
strips included, both elevons at ``delta_e``): this is the equilibrium the 6-DOF simulation
flies. There can be several (the same speed flown nose high on the thrust, or on the wing),
so :func:`steady_flights` finds them all: at each alpha of a grid it solves the last two
equations for delta_e (the loads are affine in it: exactly, from two evaluations) and the
first for T (a fixed point: the thrust changes the loads only through the jet, weakly), and
brackets the roots of what is left of the second, refining each by regula falsi. At rest
(V = 0) the only equilibrium is nose up, ``theta = 90 deg``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from tailsitter.aero.segments import SegmentModel, segment_wrench
from tailsitter.params import VehicleParams
from tailsitter.roots import illinois_step

ALPHA_GRID_RAD = (math.radians(-20.0), math.radians(120.0), math.radians(1.5))  # from, to, step
ELEVATOR_STEP_RAD = 0.01  # the loads are affine in the deflection: any step gives the slope
THRUST_TOLERANCE_N = 1e-10  # the thrust's fixed point
ALPHA_TOLERANCE_RAD = 1e-10  # the roots' refinement
_ZERO = (0.0, 0.0, 0.0)


@dataclasses.dataclass(frozen=True, slots=True)
class SteadyFlight:
    """One equilibrium: speed (m/s), flight path and angle of attack (rad), thrust (N), both
    elevons' deflection (rad, trailing edge down positive) and the aerodynamic force across
    (lift, up from the path) and along (drag, back along it) the flight path, N."""

    speed_m_s: float
    flight_path_rad: float
    alpha_rad: float
    thrust_n: float
    delta_e_rad: float
    lift_n: float
    drag_n: float

    @property
    def pitch_rad(self) -> float:
        """The nose above the horizon: alpha + gamma, rad."""
        return self.alpha_rad + self.flight_path_rad


def _balance(
    params: VehicleParams, model: SegmentModel, speed: float, gamma: float, alpha: float
) -> tuple[float, float, float, tuple[float, ...]]:
    """At ``alpha``: the thrust and elevator that balance Fx and My, what is left of the z
    balance (N), and the wrench there."""
    w = params.weight_n
    theta = alpha + gamma
    velocity = (speed * math.cos(alpha), 0.0, speed * math.sin(alpha))
    step = (ELEVATOR_STEP_RAD, ELEVATOR_STEP_RAD, 0.0)

    def excess(thrust: float) -> float:
        """What the thrust falls short of the x balance with the elevator trimming My, N."""
        base = segment_wrench(model, velocity, _ZERO, _ZERO, thrust, _ZERO)
        moved = segment_wrench(model, velocity, _ZERO, _ZERO, thrust, step)
        slope = (moved[4] - base[4]) / ELEVATOR_STEP_RAD
        k = -base[4] / slope / ELEVATOR_STEP_RAD if slope != 0.0 else 0.0  # delta_e in steps
        return w * math.sin(theta) - (base[0] + k * (moved[0] - base[0])) - thrust

    # The thrust moves the loads only through the jet, weakly: secant steps from the fixed
    # point's first one converge in a few.
    t0 = w * math.sin(theta)
    e0 = excess(t0)
    t1 = t0 + e0
    for _ in range(30):
        e1 = excess(t1)
        if abs(e1) <= THRUST_TOLERANCE_N or e1 == e0:
            break
        move = -e1 * (t1 - t0) / (e1 - e0)
        t0, e0, t1 = t1, e1, t1 + min(max(move, -2.0 * abs(e1)), 2.0 * abs(e1))  # no leaps
    thrust = t1
    base = segment_wrench(model, velocity, _ZERO, _ZERO, thrust, _ZERO)
    moved = segment_wrench(model, velocity, _ZERO, _ZERO, thrust, step)
    slope = (moved[4] - base[4]) / ELEVATOR_STEP_RAD
    k = -base[4] / slope / ELEVATOR_STEP_RAD if slope != 0.0 else 0.0
    wrench = tuple(b + k * (m - b) for b, m in zip(base, moved, strict=True))
    return wrench[2] + w * math.cos(theta), thrust, k * ELEVATOR_STEP_RAD, wrench


def _flight(
    params: VehicleParams, model: SegmentModel, speed: float, gamma: float, alpha: float
) -> SteadyFlight:
    _, thrust, delta_e, (fx, _, fz, *_) = _balance(params, model, speed, gamma, alpha)
    # The aerodynamic force resolved along (drag) and across (lift) the flight path.
    c, s = math.cos(alpha), math.sin(alpha)
    return SteadyFlight(speed, gamma, alpha, thrust, delta_e, fx * s - fz * c, -(fx * c + fz * s))


def _refine(residual: Callable[[float], float], a: float, fa: float, b: float, fb: float) -> float:
    """The root of ``residual`` bracketed by [a, b] (Illinois regula falsi)."""
    side = 0
    c = b
    for _ in range(60):
        if fb == 0.0 or abs(b - a) <= ALPHA_TOLERANCE_RAD:
            return b
        c = (fa * b - fb * a) / (fa - fb)
        fc = residual(c)
        if fc == 0.0:
            return c
        a, fa, b, fb, side = illinois_step(a, fa, b, fb, side, c, fc)
        if abs(b - a) <= ALPHA_TOLERANCE_RAD:
            break
    return c


def steady_flights(
    params: VehicleParams,
    model: SegmentModel,
    speed_m_s: float,
    flight_path_rad: float = 0.0,
    *,
    alpha_grid_rad: tuple[float, float, float] = ALPHA_GRID_RAD,
) -> tuple[SteadyFlight, ...]:
    """Every equilibrium at ``speed_m_s`` on ``flight_path_rad`` with alpha on the grid's span,
    in order of alpha; thrust and deflection as the balance needs them (not limited: the
    caller judges them against the vehicle's limits), but for roots that would need the
    elevons beyond 90 deg (where they lose their grip, the affine flap model means nothing)."""
    if speed_m_s < 0.0:
        raise ValueError(f"the speed must be >= 0, got {speed_m_s}")
    if speed_m_s == 0.0:
        return (_flight(params, model, 0.0, flight_path_rad, 0.5 * math.pi - flight_path_rad),)
    lo, hi, step = alpha_grid_rad
    n = max(1, round((hi - lo) / step))
    flights = []
    a0, r0 = lo, _balance(params, model, speed_m_s, flight_path_rad, lo)[0]
    for i in range(1, n + 1):
        a1 = lo + (hi - lo) * i / n
        r1 = _balance(params, model, speed_m_s, flight_path_rad, a1)[0]
        if r1 == 0.0 or (r0 > 0.0) != (r1 > 0.0):
            alpha = _refine(
                lambda a: _balance(params, model, speed_m_s, flight_path_rad, a)[0], a0, r0, a1, r1
            )
            flight = _flight(params, model, speed_m_s, flight_path_rad, alpha)
            if abs(flight.delta_e_rad) < 0.5 * math.pi:
                flights.append(flight)
        a0, r0 = a1, r1
    return tuple(flights)


def trim_level_flight(params: VehicleParams, model: SegmentModel, speed_m_s: float) -> SteadyFlight:
    """The wing-borne level flight at ``speed_m_s``: the equilibrium at the lowest positive
    angle of attack; raises ValueError if there is none."""
    for flight in steady_flights(params, model, speed_m_s):
        if flight.alpha_rad > 0.0:
            return flight
    raise ValueError(f"no level flight at {speed_m_s} m/s with a positive angle of attack")
