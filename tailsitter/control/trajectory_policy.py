"""The trajectory policy: Sec. IV's generator flying the 6-DOF plant through the quaternion loop.

Each tick :class:`TrajectoryController` reads the state in the path's vertical plane, asks a
generator of :mod:`tailsitter.control.trajectory` for thrust and pitch (the paper's point
mass, or the plant's own strip model with the flight regimes of
:class:`TransitionManeuvers`), turns the pitch into Eq. 47's quaternion with a cross-track
bank (:class:`LateralGains`), and closes the attitude loop of Eqs. 25-27.
:func:`figure7_controller` is the tuned policy of the 6-DOF Fig. 7 flight. Frames and units
are those of :mod:`tailsitter.control.trajectory` (x along the heading, z up, m, s, rad).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from tailsitter import quaternion as quat
from tailsitter import schema
from tailsitter.aero.sections import SectionCurves
from tailsitter.aero.segments import SegmentModel, control_moments
from tailsitter.control.attitude import AttitudeController, AttitudeGains, ControlPower, mix_elevons
from tailsitter.control.trajectory import (
    PointMass,
    TrajectoryGains,
    ab_terms,
    angle_of_attack,
    consistent_command,
    desired_quaternion,
    strip_command,
    trimmed_loads,
)
from tailsitter.errors import FieldError
from tailsitter.params import VehicleParams
from tailsitter.paths import LongitudinalPath, PathSample, figure7_path, rejoin
from tailsitter.state import Command, VehicleState


@dataclasses.dataclass(frozen=True)
class LateralGains:
    """Cross-track hold: a bank (level flight) or sideways tilt (hover) about the path axis.

    Either way the lift or thrust, about m g, tilts by phi and accelerates the vehicle across
    the path at about g phi, so ``k = w^2 / g`` and ``kv = 2 zeta w / g`` (rad per m and per
    m/s), like Eq. 29's k3 and k4.
    """

    k_rad_per_m: float
    kv_rad_per_m_s: float
    limit_rad: float

    @classmethod
    def pole_placement(
        cls, gravity_m_s2: float, natural_frequency_rad_s: float, damping_ratio: float, limit_rad: float
    ) -> LateralGains:
        w = natural_frequency_rad_s
        return cls(w * w / gravity_m_s2, 2.0 * damping_ratio * w / gravity_m_s2, limit_rad)


HOVER_PITCH_RAD = 0.5 * math.pi  # nose up
REST_SPEED_M_S = 0.05  # a path slower than this along x has come to rest
INTEGRAL_LIMIT_M_S2 = 2.0  # the nose-up integral's authority per axis (the altitude PID's cap)
PULL_UP_EXIT_MARGIN_M_S = 0.5  # the pull-up ends this close above its end speed (it bleeds to it)
STOP_LOOKAHEAD_S = 120.0  # how far ahead the path is searched for its next stop

# The flight regimes of the 6-DOF policy (:class:`TransitionManeuvers`); telemetry ``mode`` is
# the index in this tuple.
MODES = ("vertical", "tip_over", "wing", "pull_up", "landed")


@dataclasses.dataclass(frozen=True)
class TransitionManeuvers:
    """How the 6-DOF policy gets between nose-up and wing-borne flight, and its envelope.

    Why manoeuvres at all: between ~3 and ~7.5 m/s the Pogo of ``models/pogo.toml`` has no
    trimmed level flight. Its wing is stalled there whatever the pitch (it lifts its weight
    at attached angles only above the trimmed stall speed, 7.6 m/s: trimmed CL peaks at 10 deg
    of alpha), the stalled wing's centre of pressure lies 15-20 cm behind the CM, and holding
    its nose-down moment takes nose-up elevon whose force, 13 N per N m (Eq. 13 against
    Eq. 14), pushes the vehicle belly-ward harder than the wing drags it: there is no pitch
    at which force and moment both balance (at 4 m/s the moment-trimmed vehicle accelerates
    at 7.7 m/s^2 or more whatever its pitch and thrust). Eqs. 43-46 cannot be inverted there,
    so the policy does not try: it crosses that speed band in about a second, as a pilot
    tips a tailsitter over, and rejoins the generator on either side.

    - ``vertical``: nose up (hover, climb, descent) under the generator, tilt within
      ``tilt_limit_deg`` of vertical, position errors closed at most at
      ``hover_closing_speed_m_s`` (translating belly- or back-first above ~2 m/s the wing's
      moment outgrows the elevons).
    - ``tip_over``: once the path moves forward faster than ``tip_over_start_speed_m_s`` and
      accelerates, the pitch ramps down at ``tip_over_rate_rad_s`` to ``tip_over_pitch_deg``
      (no lower than the elevons can trim with ``trim_margin`` of their throw) while the thrust
      holds the height, until the airspeed reaches ``wing_speed_m_s``.
    - ``wing``: the generator, the angle of attack within ``alpha_limit_deg`` of the flight
      path (below the trimmed-lift maximum: no stall), the pitch above
      ``wing_pitch_floor_deg`` (no dive) and the airspeed above ``speed_floor_m_s`` whatever
      the along-track error.
    - ``pull_up``: when the path decelerates to rest and its stopping point is
      ``pull_up_distance_m`` ahead, the wing pulls up at ``alpha_limit_deg`` (the pitch
      rising at most at ``pull_up_rate_rad_s``) into a vertical climb, the thrust holding the
      entry speed until the flight path is ``pull_up_keep_deg`` above the horizon, then
      bleeding it to ``pull_up_end_speed_m_s``; then (pitch within ``alpha_limit_deg`` of
      vertical, speed within :data:`PULL_UP_EXIT_MARGIN_M_S` of the end speed) ``vertical``
      again, hovering where the pull-up ended until the path is at rest and rejoining it over
      ``rejoin_s`` (:func:`rejoin`; its peak rate stays below the descent speed where
      hovering stays stable). The path's next stop is looked for :data:`STOP_LOOKAHEAD_S` ahead.
    - ``landed``: on the ground (no higher than ``touchdown_height_m`` above the start) while
      the path, within ``landing_height_m`` of the ground, is not climbing: the vehicle
      stands, nose up, motor off, until the path climbs away (the take-off of Fig. 7, whose
      first seconds hover at ground level, starts here too). Without it the position loop
      slides the feet and tips the vehicle over on touching down early.
    """

    tip_over_start_speed_m_s: float = schema.spec(0.5, gt=0.0)
    wing_speed_m_s: float = schema.spec(9.0, gt=0.0)
    tip_over_rate_rad_s: float = schema.spec(1.25, gt=0.0, le=10.0)
    tip_over_pitch_deg: float = schema.spec(8.6, ge=-30.0, lt=90.0)
    alpha_limit_deg: float = schema.spec(9.0, gt=0.0, lt=90.0)
    wing_pitch_floor_deg: float = schema.spec(-10.0, ge=-90.0, le=0.0)
    speed_floor_m_s: float = schema.spec(9.0, gt=0.0)
    pull_up_distance_m: float = schema.spec(18.0, gt=0.0)
    pull_up_rate_rad_s: float = schema.spec(1.0, gt=0.0, le=10.0)
    pull_up_keep_deg: float = schema.spec(60.0, ge=0.0, lt=90.0)
    pull_up_end_speed_m_s: float = schema.spec(3.0, gt=0.0)
    tilt_limit_deg: float = schema.spec(15.0, gt=0.0, lt=90.0)
    hover_closing_speed_m_s: float = schema.spec(1.0, gt=0.0)
    rejoin_s: float = schema.spec(120.0, gt=0.0)
    trim_margin: float = schema.spec(0.8, gt=0.0, le=1.0)
    touchdown_height_m: float = schema.spec(0.05, ge=0.0)
    landing_height_m: float = schema.spec(2.0, ge=0.0)

    def __post_init__(self) -> None:
        if not self.speed_floor_m_s >= self.wing_speed_m_s > self.pull_up_end_speed_m_s:
            raise FieldError(
                "wing_speed_m_s", "need speed_floor_m_s >= wing_speed_m_s > pull_up_end_speed_m_s"
            )

    # Angles are given in degrees (as everywhere in a scenario file); the policy uses radians.
    @property
    def tip_over_pitch_rad(self) -> float:
        return math.radians(self.tip_over_pitch_deg)

    @property
    def alpha_limit_rad(self) -> float:
        return math.radians(self.alpha_limit_deg)

    @property
    def wing_pitch_floor_rad(self) -> float:
        return math.radians(self.wing_pitch_floor_deg)

    @property
    def pull_up_keep_rad(self) -> float:
        return math.radians(self.pull_up_keep_deg)

    @property
    def tilt_limit_rad(self) -> float:
        return math.radians(self.tilt_limit_deg)


class TrajectoryController:
    """Policy: a longitudinal path through Eqs. 43-47 into the quaternion attitude loop.

    The path's plane is vertical through the start position, its x axis along ``heading_rad``
    (azimuth clockwise from north), z up from the start altitude. Each tick: the state in that
    plane (along-track x, height z, their rates, the pitch theta of the nose above the horizon
    in the plane), the thrust and pitch command of Eqs. 43-46, the desired attitude of Eq. 47
    turned to the heading, a cross-track correction about the path's x axis
    (:class:`LateralGains`; the paper's generator is longitudinal only), the attitude loop
    (Eqs. 25-27, optionally with integral action) and the elevon mixer. Throttle is
    ``sqrt(T / T_max)`` (Eq. 1).

    Two generators:

    - ``aero=None``: the paper's, :func:`consistent_command` on the point mass ``model``.
    - ``aero`` given (the plant's strip model): :func:`strip_command`, Eqs. 43-46 with the
      plant's own trimmed loads, the flight regimes of ``transitions``
      (:class:`TransitionManeuvers`; ``hover_gains`` nose up, ``gains`` wing-borne), and an
      attitude loop made uniform over the envelope: its gains scaled by the design control
      effectiveness over the present one (:func:`tailsitter.aero.segments.control_moments`,
      within ``gain_scale_limits``: the elevons work 5-8 times harder at 10 m/s than in hover),
      the elevator cancelling the aerodynamic pitching moment at the measured state (the loop
      then places the poles of a rigid body), the aileron the propeller's torque, and the
      command's pitch rate fed forward. The pitch command moves at most at
      ``pitch_rate_limit_rad_s`` outside the manoeuvres.
    """

    def __init__(
        self,
        params: VehicleParams,
        path: LongitudinalPath,
        model: PointMass,
        gains: TrajectoryGains,
        attitude: AttitudeGains,
        lateral: LateralGains,
        *,
        heading_rad: float = 0.0,
        rate_hz: float = 100.0,
        attitude_ki: tuple[float, float, float] = (0.0, 0.0, 0.0),
        aero: SegmentModel | None = None,
        hover_gains: TrajectoryGains | None = None,
        transitions: TransitionManeuvers | None = None,
        pitch_rate_limit_rad_s: float = math.inf,
        gain_scale_limits: tuple[float, float] = (0.1, 3.0),
        power: ControlPower | None = None,
    ):
        if gains.ki_per_s3 != 0.0:
            raise ValueError("integral action is nose up only: give it in hover_gains, not gains")
        self.path = path
        self.model = model
        self.gains = gains
        self.lateral = lateral
        self.heading_rad = heading_rad
        self.aero = aero
        self.transitions = TransitionManeuvers() if transitions is None else transitions
        nose_up = gains if hover_gains is None else hover_gains
        self.hover_gains = dataclasses.replace(
            nose_up,
            closing_speed_limit_m_s=min(
                nose_up.closing_speed_limit_m_s, self.transitions.hover_closing_speed_m_s
            ),
        )
        self.pitch_rate_limit_rad_s = pitch_rate_limit_rad_s
        self.gain_scale_limits = gain_scale_limits
        if power is None:
            power = (
                ControlPower.hover_model(params) if aero is None else ControlPower.full_model(params, aero)
            )
        self.attitude = AttitudeController(params, attitude, ki=attitude_ki, dt_s=1.0 / rate_hz, power=power)
        self._rate_hz = rate_hz
        self._max_thrust = params.max_thrust_n
        self._limit = params.elevons.deflection_limit_rad
        self._design_effectiveness = power.effectiveness
        prop = params.propeller
        # Eqs. 1-2: the propeller's reaction torque on the airframe per newton of thrust, N m/N.
        self._torque_per_thrust = (
            -prop.spin_direction * prop.torque_coefficient * prop.diameter_m / prop.thrust_coefficient
        )
        self._along = (math.cos(heading_rad), math.sin(heading_rad))
        self._origin: tuple[float, float, float] | None = None
        self.reset()

    @property
    def rate_hz(self) -> float:
        return self._rate_hz

    def reset(self) -> None:
        self.attitude.reset()
        self._origin = None
        self._pitch_guess = HOVER_PITCH_RAD  # where the next root search starts
        self._pitch_out = HOVER_PITCH_RAD  # the (rate-limited) command of the last tick
        self._last_step = 0.0
        self._thrust = self.model.mass_kg * self.model.gravity_m_s2
        self._mode = "vertical"
        self._integrated_mode = self._mode  # the regime the attitude integral belongs to
        self._entry_speed = 0.0
        self._stop_x: float | None = None
        self._hold: tuple[float, float] | None = None
        self._rejoin: tuple[tuple[float, float], float] | None = None
        self._error_integral = (0.0, 0.0)  # nose up: the integral of (x, z) - reference, m s
        self._achieved = True  # the last command did what the generator asked (no clamp)
        self._telemetry: dict[str, float] = {}

    def telemetry(self) -> Mapping[str, float]:
        return self._telemetry

    def act(self, time_s: float, state: VehicleState) -> Command:
        c, s = self._along
        north, east, down = state.position_ned_m.tolist()
        if self._origin is None:  # the path starts where the first tick finds the vehicle
            self._origin = (north, east, down)
        n0, e0, d0 = self._origin
        vn, ve, vd = state.velocity_ned_m_s.tolist()
        x = (north - n0) * c + (east - e0) * s
        y = -(north - n0) * s + (east - e0) * c  # cross-track, right of the path positive
        z = d0 - down
        x_dot, y_dot, z_dot = vn * c + ve * s, -vn * s + ve * c, -vd
        nose = quat.body_to_ned(state.attitude)[:, 0]
        pitch = math.atan2(-nose[2], nose[0] * c + nose[1] * s)
        on_path = self.path.sample(time_s)  # the path itself, sampled once per tick
        if self.aero is not None:  # the regime first: it decides the reference (hold, rejoin)
            self._next_mode(on_path, (x, z), math.hypot(x_dot, z_dot))
        reference = self._reference(on_path)
        extra: dict[str, float] = {}
        scales: tuple[float, float, float] | None = None
        feedforward: tuple[float, float, float] | None = None
        if self.aero is None:
            command = consistent_command(
                self.model, self.gains, (x, z), (x_dot, z_dot), reference, self._pitch_guess
            )
            pitch_root, thrust_cmd, alpha = command.pitch_command_rad, command.thrust_n, command.alpha_rad
            self._pitch_guess = pitch_root
        else:
            pitch_root, thrust_cmd, scales, feedforward, extra = self._strip_policy(
                state, reference, (x, z), (x_dot, z_dot)
            )
            alpha = angle_of_attack(pitch_root, x_dot, z_dot)
        # Rate-limit the command the attitude loop sees (the manoeuvres are ramps already).
        manoeuvre = self._mode in ("tip_over", "pull_up")
        limit = (math.inf if manoeuvre else self.pitch_rate_limit_rad_s) / self._rate_hz
        step = min(max(pitch_root - self._pitch_out, -limit), limit)
        self._pitch_out += step
        pitch_cmd = self._pitch_out
        pitch_rate = step * self._rate_hz if self.aero is not None else 0.0
        lat = self.lateral
        bank = -(lat.k_rad_per_m * y + lat.kv_rad_per_m_s * y_dot)
        bank = min(max(bank, -lat.limit_rad), lat.limit_rad)
        # The bank turns about the path's (inertial, horizontal) x axis, after Eq. 47's attitude.
        desired = quat.compose(
            desired_quaternion(pitch_cmd, self.heading_rad),
            quat.from_axis_angle((c, s, 0.0), bank),
        )
        # The integral (the servos' sag under the wing-borne hinge loads) works wing-borne only,
        # from zero at each regime change: it must not carry one regime's trim into the next.
        if self.aero is not None and self._mode != self._integrated_mode:
            self.attitude.reset()
            self._integrated_mode = self._mode
        # Eq. 47's attitude pitches about body y, so the command's pitch rate is q.
        out = self.attitude(
            state,
            desired,
            channel_scales=scales,
            feedforward_rad=feedforward,
            desired_rates_rad_s=(0.0, pitch_rate, 0.0),
            integrate=self.aero is None or self._mode == "wing",
        )
        left, right = mix_elevons(out.delta_a_rad, out.delta_e_rad, self._limit)
        rudder = out.delta_r_rad
        if self._mode == "landed":
            # Standing, motor off, the surfaces have no slipstream to work in; held neutral,
            # their servos do not rock the airframe on its feet (their reaction would).
            left = right = rudder = 0.0
        throttle = min(math.sqrt(max(thrust_cmd, 0.0) / self._max_thrust), 1.0)
        # Commands and errors are the path's (what Fig. 7 plots); the reference the generator
        # tracks (the path, or after a pull-up its hold and rejoin) is x_ref_m, z_ref_m.
        xp, zp = on_path.position_m
        xd, zd = reference.position_m
        self._telemetry = {
            "x_m": x,
            "x_cmd_m": xp,
            "z_m": z,
            "z_cmd_m": zp,
            "x_error_m": x - xp,
            "z_error_m": z - zp,
            "x_ref_m": xd,
            "z_ref_m": zd,
            "cross_track_m": y,
            "pitch_rad": pitch,
            "pitch_cmd_rad": pitch_cmd,
            "pitch_root_rad": pitch_root,
            "thrust_cmd_n": thrust_cmd,
            "alpha_model_rad": alpha,
            "bank_cmd_rad": bank,
            **out.telemetry(),
            "throttle_cmd": throttle,
            **extra,
        }
        return Command(throttle, left, right, rudder)

    def _reference(self, on_path: PathSample) -> PathSample:
        """The path, or, after a pull-up, where it ended (while the path still slides on), then
        the path again through :func:`rejoin`."""
        reference, time_s = on_path, on_path.time_s
        if self._hold is not None:
            if abs(reference.velocity_m_s[0]) > REST_SPEED_M_S:
                return PathSample(time_s, self._hold, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
            px, pz = reference.position_m
            self._rejoin = ((self._hold[0] - px, self._hold[1] - pz), time_s)
            self._hold = None
        if self._rejoin is not None:
            reference = rejoin(reference, self._rejoin[0], self._rejoin[1], self.transitions.rejoin_s)
        return reference

    def _next_mode(self, path: PathSample, position: tuple[float, float], speed: float) -> None:
        """The regime changes of :class:`TransitionManeuvers` (on the path itself, not a rejoin)."""
        ts = self.transitions
        time_s = path.time_s
        forward, accel = path.velocity_m_s[0], path.acceleration_m_s2[0]
        on_ground = position[1] <= ts.touchdown_height_m and path.velocity_m_s[1] <= 0.0
        if self._mode == "vertical" and on_ground and path.position_m[1] <= ts.landing_height_m:
            self._mode = "landed"  # down near the path's end (or its start): stand, motor off
        elif self._mode == "landed":
            if path.velocity_m_s[1] > 0.0:
                self._mode = "vertical"  # the path climbs away: take off
                self._pitch_guess = self._pitch_out = HOVER_PITCH_RAD
        elif self._mode == "vertical":
            if forward > ts.tip_over_start_speed_m_s and accel > 0.0 and speed < ts.wing_speed_m_s:
                self._mode = "tip_over"
        elif self._mode == "tip_over":
            if speed >= ts.wing_speed_m_s:
                self._mode = "wing"
                self._pitch_guess = self._pitch_out
        elif self._mode == "wing":
            if accel >= 0.0:
                self._stop_x = None  # not decelerating (any more): no stop to aim the pull-up at
            else:
                if self._stop_x is None:
                    self._stop_x = self._stop_position(time_s)
                if self._stop_x - position[0] <= ts.pull_up_distance_m:
                    self._mode = "pull_up"
                    self._entry_speed = speed
        elif (
            self._pitch_out >= HOVER_PITCH_RAD - ts.alpha_limit_rad
            and speed <= ts.pull_up_end_speed_m_s + PULL_UP_EXIT_MARGIN_M_S
        ):
            self._mode = "vertical"  # the pull-up has ended in a slow vertical climb
            self._pitch_guess = self._pitch_out
            self._stop_x = None
            self._hold = position

    def _stop_position(self, time_s: float) -> float:
        """Where the path next comes to rest along x, m (sampled ahead every 0.1 s)."""
        t, end = time_s, time_s + STOP_LOOKAHEAD_S
        while t < end:
            sample = self.path.sample(t)
            if abs(sample.velocity_m_s[0]) < REST_SPEED_M_S:
                return sample.position_m[0]
            t += 0.1
        return self.path.sample(end).position_m[0]

    def _strip_policy(
        self,
        state: VehicleState,
        reference: PathSample,
        position: tuple[float, float],
        velocity: tuple[float, float],
    ) -> tuple[float, float, tuple[float, float, float], tuple[float, float, float], dict[str, float]]:
        """Pitch root and thrust of the present regime, the attitude loop's gain scales and
        feed-forward, and telemetry."""
        aero = self.aero
        assert aero is not None  # only called with the strip model
        ts = self.transitions
        m, g = self.model.mass_kg, self.model.gravity_m_s2
        x_dot, z_dot = velocity
        speed = math.hypot(x_dot, z_dot)
        gamma = math.atan2(z_dot, x_dot)
        known = self._nose_up_integral(position, reference)
        # The attitude loop's inputs: the moment and control power at the measured state.
        left, right, rudder = state.elevon_left_rad, state.elevon_right_rad, state.rudder_rad
        moments, b, _ = control_moments(
            aero, state.body_velocity_m_s.tolist(), (0.0, 0.0, 0.0), state.thrust_n, (left, right, rudder)
        )
        # The elevator and aileron that cancel the pitching and rolling moments at the measured
        # state (the rolling one with the propeller's reaction: the swirl takes most of it back).
        cancel_e = 0.5 * (left + right) - moments[1] / b[1] if b[1] < 0.0 else 0.0
        roll = moments[0] + self._torque_per_thrust * state.thrust_n
        cancel_a = 0.5 * (right - left) - roll / b[0] if b[0] < 0.0 else 0.0
        consistent = True
        trim = moment = 0.0
        if self._mode == "landed":
            pitch_root, thrust = HOVER_PITCH_RAD, 0.0
            self._pitch_guess = pitch_root
        elif self._mode == "tip_over":
            target = max(self._pitch_out - ts.tip_over_rate_rad_s / self._rate_hz, ts.tip_over_pitch_rad)
            pitch_root = self._trimmable(self._pitch_out, target, x_dot, z_dot)
            _, b_term = ab_terms(g, 0.0, 0.0, self.gains, position, velocity, reference)
            fx, fz, trim, moment = trimmed_loads(aero, pitch_root, x_dot, z_dot, self._thrust, self._limit)
            up = fx * math.sin(pitch_root) - fz * math.cos(pitch_root)
            # The thrust holds the height (Eq. 44's vertical demand); the speed is what it gives.
            thrust = (-m * b_term - up) / max(math.sin(pitch_root), 0.1)
            self._pitch_guess = pitch_root
        elif self._mode == "pull_up":
            up_rate = ts.pull_up_rate_rad_s / self._rate_hz
            target = min(self._pitch_out + up_rate, gamma + ts.alpha_limit_rad, HOVER_PITCH_RAD)
            pitch_root = max(target, self._pitch_out - up_rate)
            fx, fz, trim, moment = trimmed_loads(aero, pitch_root, x_dot, z_dot, self._thrust, self._limit)
            keep = ts.pull_up_keep_rad
            bled = min(max((gamma - keep) / (HOVER_PITCH_RAD - keep), 0.0), 1.0)
            hold = self._entry_speed + bled * (ts.pull_up_end_speed_m_s - self._entry_speed)
            # The thrust holds the speed along the nose: T + Fx - m g sin(theta) = m a.
            thrust = m * self.gains.kd_per_s * (hold - speed) + m * g * math.sin(pitch_root) - fx
            self._pitch_guess = pitch_root
        else:
            wing = self._mode == "wing"
            if wing:
                bounds = (
                    max(gamma - ts.alpha_limit_rad, ts.wing_pitch_floor_rad),
                    gamma + ts.alpha_limit_rad,
                )
                floor = self.gains.kd_per_s * (ts.speed_floor_m_s - speed)  # a first-order speed floor
            else:
                bounds = (HOVER_PITCH_RAD - ts.tilt_limit_rad, HOVER_PITCH_RAD + ts.tilt_limit_rad)
                floor = -math.inf
            strip = strip_command(
                aero,
                m,
                g,
                self.gains if wing else self.hover_gains,
                position,
                velocity,
                reference,
                self._pitch_guess,
                self._thrust,
                elevator_limit_rad=self._limit,
                # Nose up the elevons' force is left to the feedback: with it, no root is
                # continuous in hover (the force dwarfs the wing's at a few m/s).
                elevator_force_share=1.0 if wing else 0.0,
                first_step_rad=max(2.0 * abs(self._last_step), 1e-3),
                pitch_bounds_rad=bounds,
                forward_accel_floor_m_s2=floor,
                known_force_n=known,
            )
            self._last_step = strip.pitch_command_rad - self._pitch_guess
            pitch_root, thrust = strip.pitch_command_rad, strip.thrust_n
            trim, moment, consistent = strip.elevator_trim_rad, strip.pitching_moment_n_m, strip.consistent
            self._pitch_guess = pitch_root
        thrust_cmd = min(max(thrust, 0.0), self._max_thrust)
        self._thrust = thrust_cmd
        self._achieved = consistent and thrust_cmd == thrust
        lo, hi = self.gain_scale_limits
        scales = (
            min(max(self._design_effectiveness[0] / b[0], lo), hi) if b[0] < 0.0 else hi,
            min(max(self._design_effectiveness[1] / b[1], lo), hi) if b[1] < 0.0 else hi,
            min(max(self._design_effectiveness[2] / b[2], lo), hi) if b[2] > 0.0 else hi,
        )
        feedforward = (
            cancel_a,
            cancel_e,
            0.0,  # the fins' weathervane stability is kept
        )
        extra = {
            "mode": float(MODES.index(self._mode)),
            "integral_accel_x_m_s2": known[0] / m,
            "integral_accel_z_m_s2": known[1] / m,
            "elevator_trim_rad": trim,
            "pitching_moment_n_m": moment,
            "consistent": float(consistent),
            "elevator_feedforward_rad": feedforward[1],
            "effectiveness_a": b[0],
            "effectiveness_e": b[1],
            "effectiveness_r": b[2],
        }
        return pitch_root, thrust_cmd, scales, feedforward, extra

    def _nose_up_integral(self, position: tuple[float, float], reference: PathSample) -> tuple[float, float]:
        """The nose-up position loop's integral action as a force, N (``hover_gains.ki_per_s3``).

        Integrates the error to the working reference at the control period, nose up only
        (reset in every other regime, like the attitude integral: one regime's bias is not
        another's), each axis's acceleration capped at :data:`INTEGRAL_LIMIT_M_S2`. Anti-windup
        as the altitude PID's: nothing is integrated while the last command could not do what
        was asked (thrust clamped at 0 or T_max, or no consistent pitch within the tilt limit),
        nor on an axis whose position term is clipped to the closing speed (the error is then
        being closed as fast as allowed). The force ``m ki E`` goes to :func:`strip_command` as
        known, so that thrust and pitch make it up.
        """
        gains = self.hover_gains
        ki = gains.ki_per_s3
        if self._mode != "vertical" or ki == 0.0:
            self._error_integral = (0.0, 0.0)
            return (0.0, 0.0)
        ix, iz = self._error_integral
        if self._achieved:
            cap = INTEGRAL_LIMIT_M_S2 / ki
            dt = 1.0 / self._rate_hz
            closing = gains.closing_speed_limit_m_s * gains.kd_per_s / gains.kp_per_s2  # clip's error, m
            (x, z), (xd, zd) = position, reference.position_m
            if abs(x - xd) < closing:
                ix = min(max(ix + (x - xd) * dt, -cap), cap)
            if abs(z - zd) < closing:
                iz = min(max(iz + (z - zd) * dt, -cap), cap)
        self._error_integral = (ix, iz)
        m = self.model.mass_kg
        return (m * ki * ix, m * ki * iz)

    def _trimmable(self, start_rad: float, target_rad: float, x_dot: float, z_dot: float) -> float:
        """The pitch nearest ``target_rad`` on the way from ``start_rad`` that the elevons trim
        within ``trim_margin`` of their throw (bisection; ``start_rad`` if even that cannot be)."""
        aero = self.aero
        assert aero is not None
        limit = self.transitions.trim_margin * self._limit

        def trimmable(theta: float) -> bool:
            _, _, _, left_over = trimmed_loads(aero, theta, x_dot, z_dot, self._thrust, limit)
            return abs(left_over) < 1e-3

        if trimmable(target_rad):
            return target_rad
        if not trimmable(start_rad):
            return start_rad
        good, bad = start_rad, target_rad
        for _ in range(8):
            mid = 0.5 * (good + bad)
            if trimmable(mid):
                good = mid
            else:
                bad = mid
        return good


def figure7_controller(
    params: VehicleParams,
    section: SectionCurves,
    *,
    path: LongitudinalPath | None = None,
    heading_rad: float = 0.0,
    rate_hz: float = 100.0,
) -> TrajectoryController:
    """The 6-DOF Fig. 7 flight's policy: the strip-model generator, its gains and regimes.

    Gains, and why:

    - Attitude (Eqs. 25-27): poles at (10, 10, 16) rad/s, damping 0.8, placed at hover thrust
      and kept there over the envelope by the effectiveness schedule. Roll and pitch at 10 rad/s
      sit well above the generator (2.4 rad/s) and below the servos (50 rad/s lag, 6 rad/s
      slew); yaw at 16 rad/s because in hover a sideways drift sets the fins' slipstream strips
      at an angle and their side force leans the nose into the drift (a pendulum mode near
      6 rad/s). Integral action on the elevator only, wing-borne only (``ki = k1 / 2`` per
      second, a PI zero at 0.5 rad/s, reset at every regime change): the cancellation of the
      measured pitching moment leaves no aerodynamic moment to integrate, but the servos sag
      under the elevons' hinge loads (1.5 mrad in the cruise), and with the elevons 5 times
      as effective as in hover the scheduled gain turns that into a 0.4 deg pitch lag and
      0.65 m of lost height. Nose up, and in the manoeuvres, an integrator wound up.
    - Wing-borne (Eq. 42): kp = 1.44 /s^2, kd = 2.4 /s (1.2 rad/s, critically damped), the
      position term closing at most at 2 m/s. The point mass's 6.25 and 5 oscillate in 6-DOF.
    - Nose up: kp = 0.64, kd = 1.6 (0.8 rad/s). The elevons' force makes the hover position
      loop non-minimum phase: tilting by theta'' takes a moment whose elevon force pushes the
      vehicle by ``eps theta''`` the other way, ``eps = (13 N per N m) I / m = 0.65 m``,
      a right-half-plane zero at ``sqrt(g / eps) = 3.9 rad/s`` that bounds the velocity loop
      (kd) to well below it; at 2.4 /s the descent settled into a 2 Hz limit cycle. Integral
      action ki = 0.1 /s^3 (error poles -1.10, -0.25 +- 0.17j rad/s): without it a plant 10%
      lighter than the model hovers 0.1 g / kp = 1.5 m above the path and never lands.
    - Pitch command rate at most 1.5 rad/s outside the manoeuvres (the attitude loop follows it
      with 0.16 s of lag, fed forward); lateral hold at 0.8 rad/s, damping 0.9, bank or tilt at
      most 20 deg.

    ``path`` defaults to :func:`tailsitter.paths.figure7_path`.
    """
    g = params.environment.gravity_m_s2
    aero = SegmentModel.from_vehicle(params, section)
    power = ControlPower.full_model(params, aero)
    attitude = AttitudeGains.pole_placement(params, (10.0, 10.0, 16.0), (0.8, 0.8, 0.8), power=power)
    return TrajectoryController(
        params,
        figure7_path() if path is None else path,
        PointMass.from_vehicle(params, section),
        TrajectoryGains(kp_per_s2=1.44, kd_per_s=2.4, closing_speed_limit_m_s=2.0),
        attitude,
        LateralGains.pole_placement(g, 0.8, 0.9, math.radians(20.0)),
        heading_rad=heading_rad,
        rate_hz=rate_hz,
        aero=aero,
        hover_gains=TrajectoryGains(kp_per_s2=0.64, kd_per_s=1.6, ki_per_s3=0.1),
        transitions=TransitionManeuvers(),
        pitch_rate_limit_rad_s=1.5,
        attitude_ki=(0.0, 0.5 * attitude.k1[1], 0.0),
        power=power,
    )
