"""Flying a planned transition: the plan's commands with time-varying LQR around them.

:class:`PlanTracker` reads the 6-DOF state in the path's plane (the pitch-plane state of
:mod:`tailsitter.planning.pitch_plane`: along-track x and height z from the path's origin,
their rates, the pitch of the nose above the horizon in the plane, the body pitch rate q, the
thrust after the motor lag over the maximum thrust, and the mean of the two elevons), and
commands the thrust fraction and the elevator ``c = c_plan(t) + K(t) (x - x_plan(t))`` with
the plan's nominal and gains at the control tick (:func:`tailsitter.planning.plan.tracking_gains`).
Roll, yaw and the cross-track stay with the trajectory policy's own loops; the elevons mix
this elevator with the roll loop's aileron (:func:`tailsitter.control.attitude.mix_elevons`).

Two terms of the tick, both :class:`~tailsitter.planning.plan.TrackerWeights` (which says
why): the takeover is bumpless, ``e(t) = x - x_plan(t) - e_0 exp(-(t - t_0) / tau)`` with
``e_0`` the error met at the window's first tick ``t_0`` and ``tau = takeover_s``; and on a
transition back the stall guard adds ``g s(V) max(0, alpha - alpha_g)`` rad to the pitch
error, ``alpha = theta - atan2(z', x')`` the wing's angle of attack in still air (the plan's
own, Eqs. 34-35 of the paper), ``s`` the smoothstep of the airspeed ``V`` (m/s) between
``stall_guard_speeds_m_s``, ``alpha_g = stall_guard_deg`` and ``g = stall_guard_gain``
(rad of pitch error per rad of angle of attack); and on a transition back an elevator asked
for past the throw ``delta_max`` asks for thrust instead, ``T += k_T max(0, |delta| -
delta_max)`` (thrust fraction, ``k_T = saturation_thrust_gain`` per rad): the jet's dynamic
pressure over the elevons goes with the thrust (Eq. 3).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from tailsitter import vectors
from tailsitter.control.trajectory import airspeed, angle_of_attack
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.plan import Plan, TrackerWeights, speed_fade


@dataclasses.dataclass(frozen=True)
class TrackedCommand:
    """The tracker's output: thrust fraction (of the maximum, throttle squared) and elevator (rad)."""

    thrust_fraction: float
    elevator_rad: float
    nominal: NDArray[np.float64]  # the plan's state at the tick


class PlanTracker:
    """TVLQR around one :class:`~tailsitter.planning.plan.Plan` (see the module notes)."""

    def __init__(self, plan: Plan, elevator_limit_rad: float, weights: TrackerWeights | None = None):
        self.plan = plan
        self._limit = elevator_limit_rad
        self._weights = TrackerWeights() if weights is None else weights
        # The plan's own lower bound on the thrust (its gains are undefined below it, Eq. 3).
        self._thrust_min = float(plan.info.get("thrust_min", 0.0))
        self._takeover: tuple[float, NDArray[np.float64]] | None = None

    def reset(self) -> None:
        """Forget the takeover (a new flight takes over afresh)."""
        self._takeover = None

    def command(self, time_s: float, state: Sequence[float] | NDArray[np.float64]) -> TrackedCommand:
        """The commands at ``time_s`` for the physical pitch-plane ``state`` (8 values)."""
        plan = self.plan
        i = plan.tick(time_s)
        nominal = plan.nominal[i]
        measured = np.asarray(state, dtype=np.float64)[: pp.PHYSICAL]
        error = measured - nominal[: pp.PHYSICAL]
        error = self._faded(time_s, error)
        if not plan.window.forward:
            error[pp.PITCH] += self.stall_guard_rad(measured)
        feedback = vectors.mat_vec(plan.gains[i], error)  # K (x - x_plan), never in the BLAS's order
        thrust = float(nominal[pp.THRUST_CMD]) + float(feedback[0])
        elevator = float(nominal[pp.ELEVATOR_CMD]) + float(feedback[1])
        if not plan.window.forward:
            thrust += self._weights.saturation_thrust_gain * max(abs(elevator) - self._limit, 0.0)
        thrust = min(max(thrust, self._thrust_min), 1.0)
        elevator = min(max(elevator, -self._limit), self._limit)
        return TrackedCommand(thrust, elevator, nominal)

    def stall_guard_rad(self, state: NDArray[np.float64]) -> float:
        """The guard's addition to the pitch error at the physical ``state``, rad (module notes)."""
        w = self._weights
        vx, vz = float(state[pp.X_DOT]), float(state[pp.Z_DOT])
        excess = angle_of_attack(float(state[pp.PITCH]), vx, vz) - math.radians(w.stall_guard_deg)
        if excess <= 0.0 or w.stall_guard_gain == 0.0:
            return 0.0
        return w.stall_guard_gain * speed_fade(airspeed(vx, vz), w.stall_guard_speeds_m_s) * excess

    def _faded(self, time_s: float, error: NDArray[np.float64]) -> NDArray[np.float64]:
        """The error less the takeover's, fading (module notes)."""
        if self._takeover is None:
            self._takeover = (time_s, error.copy())
        tau = self._weights.takeover_s
        if tau == 0.0:
            return error
        start_s, first = self._takeover
        return error - first * math.exp(-(time_s - start_s) / tau)
