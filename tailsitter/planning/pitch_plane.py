"""The vehicle in its path's vertical plane, for planning: the 6-DOF plant cut down to pitch.

The plane of Sec. IV: x along the path's heading, z up, the pitch theta of the nose above the
horizon (theta = pi/2 nose up, hover). Wings level, no sideslip, no roll or yaw: the state is
the paper's point mass (Eq. 30) with the rigid body's pitch, the motor and the servo added,

    m x'' = (T + Fx) cos(theta) + Fz sin(theta)                 (Eqs. 30, 33: thrust along the nose)
    m z'' = (T + Fx) sin(theta) - Fz cos(theta) - m g
    Iyy q' = My,  theta' = q                                    (the body's pitch; the paper's Eq. 31
                                                                 lag is the attitude loop's, not the
                                                                 vehicle's)
    tau' = (c_T - tau) / tau_m                                  (the motor: the MJCF's filterexact lag
                                                                 of the thrust fraction, T = tau T_max)
    delta' = (c_e - delta) / tau_s                              (the servo: MuJoCo's PID, kv/kp = tau_s)

with (Fx, Fz, My) the body-axis loads of the full-envelope strips at the body velocity
``u = x' cos(theta) + z' sin(theta)``, ``w = x' sin(theta) - z' cos(theta)`` (belly along
``(sin(theta), -cos(theta))``), pitch rate q, thrust T, both elevons at delta and the rudder
at zero: :func:`tailsitter.aero.native_strips.strip_loads`, the kernel the plant's own
``mjcb_control`` runs (no copy of the aerodynamics). Still air.

The commands (``c_T``, the thrust fraction, MuJoCo's ctrl of the thrust actuator, throttle
squared; ``c_e``, the elevator command, rad) are states too: over one knot of ``dt`` each
ramps linearly by the knot's control (its step), so the plan's commands are continuous and
piecewise linear, and bounds on them and on their rates are bounds on states and controls.
Over a knot the two lags are integrated exactly for their ramped inputs (a first-order lag
``y' = (a + b t - y) / tau`` from ``y0`` is ``a + b (t - tau) + (y0 - a + b tau) exp(-t/tau)``)
and the rigid body by classical RK4 in ``substeps`` steps.

Differences from the 6-DOF plant, measured in ``tests/test_planning.py`` (the plant's commands
replayed here): the servo's fast second pole (2,000 rad/s) and its rate limit (the plan keeps
to it), the setpoint's slew, the servos' sag under hinge loads, the surfaces' own inertia and
the out-of-plane motion (the propeller torque's roll, which the aileron trims).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from tailsitter.aero import native_strips
from tailsitter.aero.segments import SegmentModel
from tailsitter.params import VehicleParams
from tailsitter.roots import illinois_step

# The state's layout.
X, Z, X_DOT, Z_DOT, PITCH, PITCH_RATE, THRUST, ELEVATOR, THRUST_CMD, ELEVATOR_CMD = range(10)
STATE_NAMES = (
    "x_m",
    "z_m",
    "x_dot_m_s",
    "z_dot_m_s",
    "pitch_rad",
    "pitch_rate_rad_s",
    "thrust_fraction",
    "elevator_rad",
    "thrust_cmd_fraction",
    "elevator_cmd_rad",
)
N_STATE = len(STATE_NAMES)
N_CONTROL = 2  # the knot's steps of (thrust_cmd_fraction, elevator_cmd_rad)
PHYSICAL = 8  # the states the vehicle has (the rest are the commands)
# Free timing (timed_knot): the path's clock and its rate's excess over real time, after the rest.
CLOCK, CLOCK_RATE = N_STATE, N_STATE + 1

# The constants' layout (PitchPlane.constants).
C_MASS, C_GRAVITY, C_IYY, C_MAX_THRUST, C_MOTOR_TAU, C_SERVO_TAU, C_KNOT, C_SUBSTEPS = range(8)
N_CONSTANTS = 8

_njit = numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)


class Dynamics(NamedTuple):
    """Everything :func:`knot` reads: the constants and the packed strips, as float64 arrays.

    Flat, the fields of :class:`~tailsitter.aero.native_strips.PackedStrips` after the
    constants (built as ``Dynamics(constants, *packed)``): numba's parallel linearisation
    refuses a tuple nested in its arguments."""

    constants: NDArray[np.float64]
    rows: NDArray[np.float64]
    scalars: NDArray[np.float64]
    lift_knots: NDArray[np.float64]
    lift_coefficients: NDArray[np.float64]
    drag_knots: NDArray[np.float64]
    drag_coefficients: NDArray[np.float64]


@_njit  # type: ignore[untyped-decorator]
def plane_loads(
    d: Dynamics, x_dot: float, z_dot: float, pitch: float, q: float, thrust_n: float, elevator: float
) -> tuple[float, float, float]:
    """The strips' (Fx, Fz, My) in body axes at the plane's state, N and N m."""
    c, s = math.cos(pitch), math.sin(pitch)
    u = x_dot * c + z_dot * s
    w = x_dot * s - z_dot * c
    none = np.empty((0, 3))
    fx, _, fz, _, my, _ = native_strips.strip_loads(
        d.rows, d.scalars, d.lift_knots, d.lift_coefficients, d.drag_knots, d.drag_coefficients,
        u, 0.0, w, 0.0, q, 0.0, 0.0, 0.0, 0.0, thrust_n, elevator, elevator, 0.0, none,
    )  # fmt: skip
    return fx, fz, my


@_njit  # type: ignore[untyped-decorator]
def rigid_body(
    d: Dynamics, x_dot: float, z_dot: float, pitch: float, q: float, thrust: float, elevator: float
) -> tuple[float, float, float]:
    """(x'', z'', q') of the rigid body at a thrust fraction and elevator, m/s^2 and rad/s^2."""
    k = d.constants
    thrust_n = k[C_MAX_THRUST] * thrust
    fx, fz, my = plane_loads(d, x_dot, z_dot, pitch, q, thrust_n, elevator)
    c, s = math.cos(pitch), math.sin(pitch)
    along = thrust_n + fx
    x_acc = (along * c + fz * s) / k[C_MASS]
    z_acc = (along * s - fz * c) / k[C_MASS] - k[C_GRAVITY]
    return x_acc, z_acc, my / k[C_IYY]


@_njit  # type: ignore[untyped-decorator]
def lag(y0: float, start: float, slope: float, t: float, tau: float) -> float:
    """A first-order lag ``y' = (start + slope t - y) / tau`` from ``y0``, exactly, at ``t``."""
    return start + slope * (t - tau) + (y0 - start + slope * tau) * math.exp(-t / tau)


@_njit  # type: ignore[untyped-decorator]
def knot(s: NDArray[np.float64], u: NDArray[np.float64], d: Dynamics, out: NDArray[np.float64]) -> None:
    """The state one knot on from ``s`` under the steps ``u`` of the commands, into ``out``."""
    k = d.constants
    dt = k[C_KNOT]
    n = int(k[C_SUBSTEPS])
    h = dt / n
    tau_m, tau_s = k[C_MOTOR_TAU], k[C_SERVO_TAU]
    thrust0, elevator0 = s[THRUST], s[ELEVATOR]
    cmd_t, cmd_e = s[THRUST_CMD], s[ELEVATOR_CMD]
    slope_t, slope_e = u[0] / dt, u[1] / dt
    px, pz, vx, vz, th, q = s[X], s[Z], s[X_DOT], s[Z_DOT], s[PITCH], s[PITCH_RATE]
    for i in range(n):
        t0 = i * h
        tm, t1 = t0 + 0.5 * h, t0 + h
        ta0 = lag(thrust0, cmd_t, slope_t, t0, tau_m)
        tam = lag(thrust0, cmd_t, slope_t, tm, tau_m)
        ta1 = lag(thrust0, cmd_t, slope_t, t1, tau_m)
        de0 = lag(elevator0, cmd_e, slope_e, t0, tau_s)
        dem = lag(elevator0, cmd_e, slope_e, tm, tau_s)
        de1 = lag(elevator0, cmd_e, slope_e, t1, tau_s)
        # Classical RK4 on (x, z, x', z', theta, q).
        a1x, a1z, a1q = rigid_body(d, vx, vz, th, q, ta0, de0)
        v1x, v1z, w1 = vx, vz, q
        v2x, v2z, w2 = vx + 0.5 * h * a1x, vz + 0.5 * h * a1z, q + 0.5 * h * a1q
        a2x, a2z, a2q = rigid_body(d, v2x, v2z, th + 0.5 * h * w1, w2, tam, dem)
        v3x, v3z, w3 = vx + 0.5 * h * a2x, vz + 0.5 * h * a2z, q + 0.5 * h * a2q
        a3x, a3z, a3q = rigid_body(d, v3x, v3z, th + 0.5 * h * w2, w3, tam, dem)
        v4x, v4z, w4 = vx + h * a3x, vz + h * a3z, q + h * a3q
        a4x, a4z, a4q = rigid_body(d, v4x, v4z, th + h * w3, w4, ta1, de1)
        sixth = h / 6.0
        px += sixth * (v1x + 2.0 * v2x + 2.0 * v3x + v4x)
        pz += sixth * (v1z + 2.0 * v2z + 2.0 * v3z + v4z)
        th += sixth * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
        vx += sixth * (a1x + 2.0 * a2x + 2.0 * a3x + a4x)
        vz += sixth * (a1z + 2.0 * a2z + 2.0 * a3z + a4z)
        q += sixth * (a1q + 2.0 * a2q + 2.0 * a3q + a4q)
    out[X], out[Z], out[X_DOT], out[Z_DOT], out[PITCH], out[PITCH_RATE] = px, pz, vx, vz, th, q
    out[THRUST] = lag(thrust0, cmd_t, slope_t, dt, tau_m)
    out[ELEVATOR] = lag(elevator0, cmd_e, slope_e, dt, tau_s)
    out[THRUST_CMD] = cmd_t + u[0]
    out[ELEVATOR_CMD] = cmd_e + u[1]


@_njit  # type: ignore[untyped-decorator]
def timed_knot(s: NDArray[np.float64], u: NDArray[np.float64], d: Dynamics, out: NDArray[np.float64]) -> None:
    """:func:`knot` with the path's clock carried along (free timing): ``s[CLOCK]``, s, is
    where on the path's timing the vehicle is, and runs at ``1 + s[CLOCK_RATE]`` times real
    time; the rate is a command like the others, ramped over the knot by the third step
    ``u[2]``, so the clock gains ``dt (1 + rate + u[2] / 2)`` (exact for the ramp)."""
    knot(s, u, d, out)
    dt = d.constants[C_KNOT]
    out[CLOCK] = s[CLOCK] + dt * (1.0 + s[CLOCK_RATE] + 0.5 * u[2])
    out[CLOCK_RATE] = s[CLOCK_RATE] + u[2]


@dataclasses.dataclass(frozen=True)
class PitchPlane:
    """One vehicle's pitch-plane model: its numbers, the packed strips, the knot's length."""

    mass_kg: float
    gravity_m_s2: float
    pitch_inertia_kg_m2: float
    max_thrust_n: float
    motor_time_constant_s: float
    servo_time_constant_s: float
    servo_rate_limit_rad_s: float
    elevator_limit_rad: float
    knot_s: float
    substeps: int
    dynamics: Dynamics = dataclasses.field(repr=False, compare=False)

    @classmethod
    def from_vehicle(
        cls, params: VehicleParams, aero: SegmentModel, knot_s: float = 0.05, substeps: int = 4
    ) -> PitchPlane:
        """The plant's numbers: mass, Iyy about the CM (the composite, surfaces included, as the
        MJCF is built), Eq. 1's maximum thrust, the motor and servo lags and the servo's rate."""
        constants = np.zeros(N_CONSTANTS)
        constants[C_MASS] = params.mass.mass_kg
        constants[C_GRAVITY] = params.environment.gravity_m_s2
        constants[C_IYY] = params.mass.inertia_kg_m2[1]
        constants[C_MAX_THRUST] = params.max_thrust_n
        constants[C_MOTOR_TAU] = params.propeller.motor_time_constant_s
        constants[C_SERVO_TAU] = params.servo.time_constant_s
        constants[C_KNOT] = knot_s
        constants[C_SUBSTEPS] = float(substeps)
        packed = native_strips.pack(aero)
        return cls(
            mass_kg=params.mass.mass_kg,
            gravity_m_s2=params.environment.gravity_m_s2,
            pitch_inertia_kg_m2=params.mass.inertia_kg_m2[1],
            max_thrust_n=params.max_thrust_n,
            motor_time_constant_s=params.propeller.motor_time_constant_s,
            servo_time_constant_s=params.servo.time_constant_s,
            servo_rate_limit_rad_s=params.servo.rate_limit_rad_s,
            elevator_limit_rad=params.elevons.deflection_limit_rad,
            knot_s=knot_s,
            substeps=substeps,
            dynamics=Dynamics(constants, *packed),
        )

    def with_knot(self, knot_s: float, substeps: int) -> PitchPlane:
        """The same vehicle, another knot length and RK4 substeps."""
        constants = self.dynamics.constants.copy()
        constants[C_KNOT], constants[C_SUBSTEPS] = knot_s, float(substeps)
        return dataclasses.replace(
            self, knot_s=knot_s, substeps=substeps, dynamics=self.dynamics._replace(constants=constants)
        )

    def step(self, state: NDArray[np.float64], steps: NDArray[np.float64]) -> NDArray[np.float64]:
        """One knot from ``state`` under the command ``steps``."""
        out = np.empty(N_STATE)
        knot(np.asarray(state, dtype=np.float64), np.asarray(steps, dtype=np.float64), self.dynamics, out)
        return out

    def accelerations(self, state: NDArray[np.float64]) -> tuple[float, float, float]:
        """(x'', z'', q') at ``state``'s own thrust and elevator."""
        s = state
        result: tuple[float, float, float] = rigid_body(
            self.dynamics,
            float(s[X_DOT]),
            float(s[Z_DOT]),
            float(s[PITCH]),
            float(s[PITCH_RATE]),
            float(s[THRUST]),
            float(s[ELEVATOR]),
        )
        return result

    def steady(self, speed_m_s: float, flight_path_rad: float, pitch_guess_rad: float) -> NDArray[np.float64]:
        """A state of steady straight flight (the trim of :mod:`tailsitter.aero.trim` on this
        model): pitch, thrust and elevator with x'' = z'' = q' = 0 at the speed and flight path,
        by Newton's method from ``pitch_guess_rad``; the commands equal the states. Vertical
        flight (``|gamma| = pi/2`` or ``speed = 0``) is nose up with the elevator at zero (the
        vehicle is symmetric about its x-y plane). Raises ``ValueError`` without convergence."""
        state = np.zeros(N_STATE)
        state[X_DOT] = speed_m_s * math.cos(flight_path_rad)
        state[Z_DOT] = speed_m_s * math.sin(flight_path_rad)
        if speed_m_s == 0.0 or abs(abs(flight_path_rad) - 0.5 * math.pi) < 1e-12:
            state[X_DOT] = 0.0
            state[PITCH] = 0.5 * math.pi
            state[THRUST] = self._vertical_thrust(state)
        else:
            state[PITCH], state[THRUST], state[ELEVATOR] = self._trim(state, pitch_guess_rad)
        state[THRUST_CMD], state[ELEVATOR_CMD] = state[THRUST], state[ELEVATOR]
        return state

    def _vertical_thrust(self, state: NDArray[np.float64]) -> float:
        """The thrust fraction with z'' = 0 nose up (z'' rises with thrust: one root, bracketed)."""

        def excess(fraction: float) -> float:
            trial = state.copy()
            trial[THRUST] = fraction
            return self.accelerations(trial)[1]

        a, b = 0.0, 1.0
        fa, fb = excess(a), excess(b)
        if not (fa < 0.0 < fb):
            raise ValueError("no thrust holds this vertical flight")
        side, c = 0, a
        for _ in range(200):
            c = b - fb * (b - a) / (fb - fa)
            fc = excess(c)
            if fc == 0.0 or b - a < 1e-15:
                break
            a, fa, b, fb, side = illinois_step(a, fa, b, fb, side, c, fc)
        return float(c)

    def _trim(self, state: NDArray[np.float64], pitch_guess_rad: float) -> tuple[float, float, float]:
        """Newton on (pitch, thrust fraction, elevator) for x'' = z'' = q' = 0."""

        def residual(v: NDArray[np.float64]) -> NDArray[np.float64]:
            trial = state.copy()
            trial[PITCH], trial[THRUST], trial[ELEVATOR] = v
            return np.array(self.accelerations(trial))

        v = np.array([pitch_guess_rad, self.mass_kg * self.gravity_m_s2 / self.max_thrust_n * 0.2, 0.0])
        for _ in range(60):
            r = residual(v)
            if max(abs(r)) < 1e-12:
                return float(v[0]), float(v[1]), float(v[2])
            jac = np.empty((3, 3))
            for j in range(3):
                dv = np.zeros(3)
                dv[j] = 1e-7
                jac[:, j] = (residual(v + dv) - r) / 1e-7
            v = v - np.linalg.solve(jac, r)
        raise ValueError("no steady flight found from this pitch guess")
