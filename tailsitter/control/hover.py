"""Hover position control, Eqs. 28-29, altitude by throttle, and the hover policy.

Desired attitude (Eq. 28): ``eta_d = eta_c (x) eta_v``, with ``eta_c = eta_cv (x) eta_cp``
(Eq. 29) tilting the nose off the vertical about horizontal axes:

- position term: axis ``z x (x - xd, y - yd, 0)``, angle ``k3 ||e_p||``;
- velocity term: axis ``z x (v_n, v_e, 0)``, angle ``k4 ||v||``.

Decisions the paper leaves open, made here and pinned by tests:

- **Inertial axes.** The corrections must rotate about INERTIAL horizontal axes. Read
  literally with this package's product (``compose(b, a)`` = a, then b about the axes a
  produced), Eq. 28 would apply eta_c about the vertical attitude's body axes: right for a
  north error (body y is east), but an east error would turn the aircraft about its own
  vertical fuselage, i.e. roll it in place. So the factors are swapped:
  ``eta_d = compose(eta_v(heading), eta_c)`` applies eta_c about the NED axes, after eta_v.
- **One rotation vector.** Both corrections are rotations about horizontal axes; their
  product (Eq. 29) equals the rotation about the sum of their rotation vectors up to a
  second-order turn about the vertical. We use the sum, so that the tilt limit bounds the
  total tilt exactly and no spurious yaw appears.
- **Velocity error and acceleration feed-forward.** The velocity term uses the inertial
  velocity minus the reference's (zero for a waypoint held), not body velocities: in hover
  body (w, v) are (north, east). A moving reference also gets the tilt its acceleration
  needs, ``z x (-a_ref / g)`` (a tilt phi = z x u accelerates the vehicle at -g u), and the
  altitude loop adds the reference's vertical acceleration; both are zero at a waypoint,
  where the loops are exactly the paper's.
- **Tilt limit.** The paper has none. The position term's angle is capped at the tilt limit
  and so is the total: far from the target the aircraft flies toward it at about
  ``tilt_limit / k4`` m/s (where the velocity term cancels the capped position term), and
  the PD takes over within ``tilt_limit / k3`` m of it.
- **Altitude by throttle** (the paper: "assuming altitude can be controlled from throttle"):
  ``T = m (g + a) / cos(tilt)`` with ``a = kp e + ki int(e) + kd e'`` on the altitude error,
  the integral frozen while the throttle is saturated in the error's direction and capped;
  ``throttle = sqrt(T / T_max)`` (Eq. 1), clipped to the throttle limits.
- **On the ground.** While the reference altitude is at or below the standing height (the
  centre of mass above the trailing-edge tips the aircraft stands on) and the aircraft is
  within ``LANDED_MARGIN_M`` of it, the motor is cut and the altitude integral cleared:
  that is how a flight ends landed and how it waits for take-off.

Gain design (small angles, attitude loop fast): a tilt ``phi`` accelerates the vehicle
horizontally at ``g phi``, so ``e'' = -g (k3 e + k4 e')`` and ``k3 = w^2 / g``,
``k4 = 2 zeta w / g``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from tailsitter import quaternion as quat
from tailsitter import schema
from tailsitter.control.attitude import AttitudeController, AttitudeGains, ControlPower, mix_elevons
from tailsitter.errors import FieldError
from tailsitter.params import VehicleParams
from tailsitter.state import Command, VehicleState
from tailsitter.waypoints import HoverReference, WaypointSchedule

DOWN = np.array([0.0, 0.0, 1.0])
LANDED_MARGIN_M = 0.05  # above the standing height: touchdown, not hovering low


@dataclasses.dataclass(frozen=True)
class PositionGains:
    """Eq. 29's k3 and k4 and the tilt limit."""

    k3_rad_per_m: float = schema.spec(gt=0.0)
    k4_rad_per_m_s: float = schema.spec(gt=0.0)
    tilt_limit_rad: float = schema.spec(gt=0.0, lt=math.pi / 2)

    @classmethod
    def pole_placement(
        cls,
        gravity_m_s2: float,
        natural_frequency_rad_s: float,
        damping_ratio: float,
        tilt_limit_rad: float,
    ) -> PositionGains:
        """``k3 = w^2 / g``, ``k4 = 2 zeta w / g``."""
        w = natural_frequency_rad_s
        return cls(w * w / gravity_m_s2, 2 * damping_ratio * w / gravity_m_s2, tilt_limit_rad)


@dataclasses.dataclass(frozen=True)
class AltitudeGains:
    """PID on the altitude error in acceleration units: m/s^2 per m, per m s, per m/s."""

    kp_per_s2: float = schema.spec(ge=0.0)
    ki_per_s3: float = schema.spec(ge=0.0)
    kd_per_s: float = schema.spec(ge=0.0)
    integral_limit_m_s2: float = schema.spec(2.0, ge=0.0)
    throttle_min: float = schema.spec(0.0, ge=0.0, lt=1.0)
    throttle_max: float = schema.spec(1.0, gt=0.0, le=1.0)

    def __post_init__(self) -> None:
        if self.throttle_max <= self.throttle_min:
            raise FieldError("throttle_max", "must exceed throttle_min")


def position_correction(
    gains: PositionGains,
    position_error_m: NDArray[np.float64],
    velocity_error_m_s: NDArray[np.float64],
    feedforward_m_s2: NDArray[np.float64] | None = None,
    gravity_m_s2: float = 9.81,
) -> NDArray[np.float64]:
    """The correction eta_c of Eq. 29 as a rotation vector in NED (rad), tilt-limited.

    ``z x (k3 e_p)`` with its angle capped at the tilt limit, plus ``z x (k4 e_v)`` and the
    feed-forward ``z x (-a_ref / g)``, the sum capped at the tilt limit. Only the horizontal
    components count.
    """
    ep = np.array([position_error_m[0], position_error_m[1], 0.0])
    ev = np.array([velocity_error_m_s[0], velocity_error_m_s[1], 0.0])
    phi_p = np.cross(DOWN, ep) * gains.k3_rad_per_m
    angle_p = float(np.linalg.norm(phi_p))
    if angle_p > gains.tilt_limit_rad:
        phi_p *= gains.tilt_limit_rad / angle_p
    phi = phi_p + np.cross(DOWN, ev) * gains.k4_rad_per_m_s
    if feedforward_m_s2 is not None:
        a = np.array([feedforward_m_s2[0], feedforward_m_s2[1], 0.0])
        phi += np.cross(DOWN, -a / gravity_m_s2)
    angle = float(np.linalg.norm(phi))
    if angle > gains.tilt_limit_rad:
        phi *= gains.tilt_limit_rad / angle
    return phi


def desired_attitude(correction: NDArray[np.float64], heading_rad: float) -> NDArray[np.float64]:
    """Eq. 28 about inertial axes: eta_v at the heading, then the correction about NED axes."""
    return quat.compose(quat.vertical(heading_rad), quat.from_rotation_vector(correction))


def tilt_of(attitude: NDArray[np.float64]) -> float:
    """Angle between the nose (body x) and straight up, rad."""
    nose_down_component = quat.body_to_ned(attitude)[2, 0]
    return math.acos(min(max(-nose_down_component, -1.0), 1.0))


class HoverController:
    """Waypoint hover: position (Eqs. 28-29) and altitude loops over the attitude loop (25-27)."""

    def __init__(
        self,
        params: VehicleParams,
        schedule: WaypointSchedule,
        position: PositionGains,
        altitude: AltitudeGains,
        attitude: AttitudeGains,
        *,
        rate_hz: float = 100.0,
        schedule_on_thrust: bool = False,
        power: ControlPower | None = None,
    ):
        self.params = params
        self.schedule = schedule
        self.position_gains = position
        self.altitude_gains = altitude
        self.attitude = AttitudeController(
            params, attitude, schedule_on_thrust=schedule_on_thrust, dt_s=1.0 / rate_hz, power=power
        )
        self._rate_hz = rate_hz
        self._dt = 1.0 / rate_hz
        self._mass = params.mass.mass_kg
        self._g = params.environment.gravity_m_s2
        self._max_thrust = params.max_thrust_n
        self._standing_height = -min(params.wing.trailing_edge_x_m, params.tail.trailing_edge_x_m)
        self._elevon_limit = params.elevons.deflection_limit_rad
        self.reset()

    @property
    def rate_hz(self) -> float:
        return self._rate_hz

    def reset(self) -> None:
        self._integral = 0.0
        self.attitude.reset()
        self._telemetry: dict[str, float] = {}

    def telemetry(self) -> Mapping[str, float]:
        return self._telemetry

    def altitude_command(self, ref: HoverReference) -> float:
        """The reference altitude, never below the standing height (where "0" means landed)."""
        return max(-float(ref.position_ned_m[2]), self._standing_height)

    def _throttle(self, ref: HoverReference, state: VehicleState) -> tuple[float, float]:
        """(throttle, commanded thrust in N) from the altitude loop."""
        g = self.altitude_gains
        wanted = -float(ref.position_ned_m[2])
        if wanted <= self._standing_height and state.altitude_m <= self._standing_height + LANDED_MARGIN_M:
            self._integral = 0.0
            return 0.0, 0.0
        error = wanted - state.altitude_m
        rate_error = -float(ref.velocity_ned_m_s[2]) + float(state.velocity_ned_m_s[2])
        feedforward = -float(ref.acceleration_ned_m_s2[2])
        accel = g.kp_per_s2 * error + g.kd_per_s * rate_error + self._integral + feedforward
        tilt = min(tilt_of(state.attitude), math.radians(80.0))  # no blow-up when tipped over
        thrust = self._mass * (self._g + accel) / math.cos(tilt)
        throttle = math.sqrt(max(thrust, 0.0) / self._max_thrust)
        clipped = min(max(throttle, g.throttle_min), g.throttle_max)
        saturated_up = throttle >= g.throttle_max and error > 0.0
        saturated_down = throttle <= g.throttle_min and error < 0.0
        if not (saturated_up or saturated_down):  # anti-windup: conditional integration
            self._integral += g.ki_per_s3 * error * self._dt
            cap = g.integral_limit_m_s2
            self._integral = min(max(self._integral, -cap), cap)
        return clipped, thrust

    def act(self, time_s: float, state: VehicleState) -> Command:
        ref = self.schedule.reference(time_s)
        position_error = state.position_ned_m - ref.position_ned_m
        velocity_error = state.velocity_ned_m_s - ref.velocity_ned_m_s
        phi = position_correction(
            self.position_gains, position_error, velocity_error, ref.acceleration_ned_m_s2, self._g
        )
        desired = desired_attitude(phi, ref.heading_rad)
        out = self.attitude(state, desired)
        left, right = mix_elevons(out.delta_a_rad, out.delta_e_rad, self._elevon_limit)
        throttle, thrust = self._throttle(ref, state)
        self._telemetry = {
            "north_cmd_m": float(ref.position_ned_m[0]),
            "east_cmd_m": float(ref.position_ned_m[1]),
            "altitude_cmd_m": self.altitude_command(ref),
            "heading_cmd_rad": ref.heading_rad,
            "tilt_cmd_rad": float(np.linalg.norm(phi)),
            **out.telemetry(),
            "throttle_cmd": throttle,
            "thrust_cmd_n": thrust,
            "gain_scale": out.gain_scale,
        }
        return Command(throttle, left, right, out.delta_r_rad)
